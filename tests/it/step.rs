//! STEP parts and assemblies: the six sample files of `tests/data/step/` (solid and instance
//! counts, closed bodies, volumes and assembly boxes against `SOURCES.md`), `inspect`, `plan`
//! and `batch` end to end, bad files that must fail fast by name, and Open CASCADE
//! (`cadquery-ocp`) as an independent reference for the volume of every body.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

use clampwise::part::{load_with_info, LoadOptions, Loaded, StepOptions};

use super::batch::gen::TEMPLATE;
use super::common::{clampwise, have_external, root, stderr, stdout};

fn data(name: &str) -> PathBuf {
    root().join("tests/data/step").join(name)
}

/// A row of `SOURCES.md`: solids, placed instances, exact volume (mm³), and the assembly
/// box (mm) where one is listed.
struct Expected {
    solids: usize,
    instances: usize,
    volume_mm3: f64,
    bbox_mm: Option<([f64; 3], [f64; 3])>,
}

fn numbers(s: &str) -> Vec<f64> {
    s.split(|c: char| !(c.is_ascii_digit() || c == '.' || c == '-'))
        .filter_map(|t| t.parse().ok())
        .collect()
}

/// Reads the expected figures of `file` from `tests/data/step/SOURCES.md`.
fn expected(file: &str) -> Expected {
    let text = std::fs::read_to_string(data("SOURCES.md")).expect("SOURCES.md");
    let stem = file.split('.').next().expect("stem");
    let row = text
        .lines()
        .find(|l| l.starts_with(&format!("| {file} ")))
        .unwrap_or_else(|| panic!("no SOURCES.md row for {file}"));
    let counts = row.split('|').nth(4).expect("counts column");
    let c = numbers(counts);
    let flat = text.replace('\n', " ");
    // The volume list: "... mm³, from Open CASCADE): abc-0000 3166280.1 (six solids); ..."
    let list_start = flat.find("from Open CASCADE):").expect("volume list");
    let list = &flat[list_start..];
    let at = list.find(&format!(" {stem} ")).expect("volume of the file") + stem.len() + 2;
    let volume_mm3 = numbers(&list[at..].chars().take(20).collect::<String>())[0];
    let bbox_mm = flat.find(&format!("{stem} (")).map(|i| {
        let tail: String = flat[i + stem.len()..].chars().take(60).collect();
        let v = numbers(&tail);
        ([v[0], v[1], v[2]], [v[3], v[4], v[5]])
    });
    Expected {
        solids: c[0] as usize,
        instances: c[1] as usize,
        volume_mm3,
        bbox_mm,
    }
}

fn load(file: &str) -> Loaded {
    load_with_info(&data(file), &LoadOptions::default()).unwrap_or_else(|e| panic!("{file}: {e}"))
}

/// Solid and instance counts, every body closed, the total volume within 0.5 % of the exact
/// one, and (for assemblies) the box of all bodies within 0.1 mm of Open CASCADE's.
fn check_sample(file: &str) -> Loaded {
    let want = expected(file);
    let l = load(file);
    let info = l.step.as_ref().expect("STEP info");
    assert_eq!(info.solids, want.solids, "{file}: solids");
    assert_eq!(l.assembly.bodies.len(), want.instances, "{file}: instances");
    for b in &l.assembly.bodies {
        assert!(b.watertight, "{file}: body {} is not closed", b.name);
        assert!(
            b.volume > 0.0,
            "{file}: body {} volume {}",
            b.name,
            b.volume
        );
    }
    let total_mm3: f64 = l.assembly.bodies.iter().map(|b| b.volume).sum::<f64>() * 1e9;
    let rel = (total_mm3 - want.volume_mm3).abs() / want.volume_mm3;
    assert!(
        rel < 0.005,
        "{file}: volume {total_mm3:.1} mm³ vs exact {} mm³ ({:.3} %)",
        want.volume_mm3,
        rel * 100.0
    );
    if let Some((lo, hi)) = want.bbox_mm {
        let mut blo = [f64::INFINITY; 3];
        let mut bhi = [f64::NEG_INFINITY; 3];
        for b in &l.assembly.bodies {
            let (a, z) = b.mesh.bounding_box().expect("box");
            for k in 0..3 {
                blo[k] = blo[k].min(a[k] * 1e3);
                bhi[k] = bhi[k].max(z[k] * 1e3);
            }
        }
        for k in 0..3 {
            assert!(
                (blo[k] - lo[k]).abs() < 0.1 && (bhi[k] - hi[k]).abs() < 0.1,
                "{file}: box {blo:?}..{bhi:?} mm vs {lo:?}..{hi:?} mm"
            );
        }
    }
    l
}

#[test]
fn step_abc_six_unassembled_solids_in_metres() {
    let l = check_sample("abc-0000.step");
    let info = l.step.as_ref().expect("info");
    assert_eq!(info.units.len(), 1, "{:?}", info.units);
    assert_eq!(info.units[0].metres, 1.0);
    assert_eq!(info.products.len(), 6, "six root products");
}

#[test]
fn step_io1_one_solid() {
    check_sample("io1-cm-214.stp");
}

#[test]
fn step_sg1_one_solid() {
    check_sample("sg1-c5-214.stp");
}

#[test]
fn step_red_cube_blue_cylinder_two_bodies() {
    let l = check_sample("red_cube_blue_cylinder.step");
    let mut v: Vec<f64> = l.assembly.bodies.iter().map(|b| b.volume * 1e9).collect();
    v.sort_by(f64::total_cmp);
    assert!((v[0] - 785.4).abs() / 785.4 < 0.005, "cylinder {}", v[0]);
    assert!((v[1] - 1000.0).abs() / 1000.0 < 0.005, "cube {}", v[1]);
}

#[test]
fn step_dm1_inch_assembly_of_seven_instances() {
    let l = check_sample("dm1-id-214.stp");
    let info = l.step.as_ref().expect("info");
    assert!(
        info.units
            .iter()
            .any(|u| u.name == "inch" && (u.metres - 0.0254).abs() < 1e-12),
        "{:?}",
        info.units
    );
    // Instances of one solid share its mesh: the same volume, different poses.
    let bolts: Vec<_> = l
        .assembly
        .bodies
        .iter()
        .filter(|b| b.name.starts_with("bolt"))
        .collect();
    assert_eq!(bolts.len(), 3);
    assert!((bolts[0].volume - bolts[1].volume).abs() < 1e-15);
    assert!((bolts[0].center_of_mass - bolts[1].center_of_mass).norm() > 1e-3);
}

#[test]
fn step_as1_assembly_of_eighteen_instances_with_paths() {
    let l = check_sample("as1-oc-214.stp");
    let names: Vec<&str> = l.assembly.bodies.iter().map(|b| b.name.as_str()).collect();
    let unique: std::collections::BTreeSet<&str> = names.iter().copied().collect();
    assert_eq!(unique.len(), names.len(), "names are unique: {names:?}");
    assert!(
        names.contains(&"l-bracket-assembly_1/nut-bolt-assembly_2/nut_3"),
        "{names:?}"
    );
    let info = l.step.as_ref().expect("info");
    assert_eq!(info.products.len(), 1);
    assert_eq!(info.products[0].product, "as1");
    // Colours: solid-level styles, RGB and pre-defined, shared by every instance.
    let color = |n: &str| body(&l, n).color;
    assert_eq!(color("plate_1"), Some([0.8, 1.0, 0.0]));
    assert_eq!(color("rod-assembly_1/rod_1"), Some([1.0, 0.5, 0.0]));
    for k in 1..=2 {
        let a = format!("l-bracket-assembly_{k}");
        assert_eq!(color(&format!("{a}/l-bracket_1")), Some([0.0, 1.0, 0.0]));
        for j in 1..=3 {
            let nb = format!("{a}/nut-bolt-assembly_{j}");
            assert_eq!(color(&format!("{nb}/bolt_1")), Some([0.0, 0.0, 1.0]));
            assert_eq!(color(&format!("{nb}/nut_3")), Some([1.0, 0.0, 0.0]));
        }
    }
}

fn body<'a>(l: &'a Loaded, name: &str) -> &'a clampwise::part::Body {
    l.assembly
        .bodies
        .iter()
        .find(|b| b.name == name)
        .unwrap_or_else(|| panic!("no body {name}"))
}

const RED_CUBE: [f64; 3] = [0.8666666746, 0.3215686381, 0.1568627506];
const BLUE_CYLINDER: [f64; 3] = [0.2313725501, 0.380392164, 0.7058823705];

fn close3(a: [f64; 3], b: [f64; 3]) -> bool {
    a.iter().zip(&b).all(|(x, y)| (x - y).abs() < 1e-9)
}

/// Colours from the files' presentation styles: per-face styles reduced to the body's
/// (red_cube_blue_cylinder styles its faces only), a solid style winning over face
/// overrides (io1: a yellow solid with two red faces), pre-defined colours (dm1).
#[test]
fn step_colours_from_presentation_styles() {
    let l = load("red_cube_blue_cylinder.step");
    let cube = body(&l, "red_cube").color.expect("cube colour");
    let cyl = body(&l, "blue_cylinder").color.expect("cylinder colour");
    assert!(close3(cube, RED_CUBE), "{cube:?}");
    assert!(close3(cyl, BLUE_CYLINDER), "{cyl:?}");
    assert!(
        cube[0] > cube[1] + 0.4 && cube[0] > cube[2] + 0.4,
        "red: {cube:?}"
    );
    assert!(
        cyl[2] > cyl[0] + 0.4 && cyl[2] > cyl[1] + 0.3,
        "blue: {cyl:?}"
    );
    let info = l.step.as_ref().expect("info");
    let colours: Vec<_> = info.bodies.iter().map(|b| b.color).collect();
    let bodies: Vec<_> = l.assembly.bodies.iter().map(|b| b.color).collect();
    assert_eq!(
        colours, bodies,
        "inspect's STEP rows carry the same colours"
    );

    let io1 = load("io1-cm-214.stp");
    assert_eq!(io1.assembly.bodies[0].color, Some([1.0, 1.0, 0.0]));

    let dm1 = load("dm1-id-214.stp");
    assert_eq!(body(&dm1, "l-bracket_2").color, Some([1.0, 0.0, 0.0]));
    for b in ["bolt_3", "bolt_4", "bolt_5"] {
        assert_eq!(body(&dm1, b).color, Some([1.0, 0.660000026226044, 0.0]));
    }
    for n in ["nut_6", "nut_7", "nut_8"] {
        assert_eq!(body(&dm1, n).color, Some([1.0, 0.330000013113022, 0.0]));
    }
}

/// The colours and names end to end: `plan` on red_cube_blue_cylinder writes each body's
/// colour to `layout.json`, the USD scene sets it as the mesh's `primvars:displayColor`
/// (read back with Pixar's usd-core), and the report — also when rebuilt from
/// `layout.json` alone — shows each body's name with a swatch.
#[test]
fn step_colours_reach_layout_scene_and_report() {
    let dir = tempfile::tempdir().expect("temp");
    let job = template_job(dir.path(), &data("red_cube_blue_cylinder.step"));
    let out = dir.path().join("out");
    let o = plan(&job, &out, false);
    assert!(
        matches!(o.status.code(), Some(0) | Some(1)),
        "{}",
        stderr(&o)
    );
    let layout = layout_json(&out);
    let color_of = |id: &str| -> [f64; 3] {
        let b = layout["bodies"]
            .as_array()
            .expect("bodies")
            .iter()
            .find(|b| b["id"] == id)
            .unwrap_or_else(|| panic!("no body {id}"));
        let c: Vec<f64> = b["color"]
            .as_array()
            .expect("color")
            .iter()
            .map(|x| x.as_f64().expect("number"))
            .collect();
        [c[0], c[1], c[2]]
    };
    assert!(close3(color_of("part/red_cube"), RED_CUBE));
    assert!(close3(color_of("part/blue_cylinder"), BLUE_CYLINDER));

    let usda = out.join("layout.usda");
    let check = format!(
        r#"
want = {{"/World/Parts/part_red_cube/Mesh": {RED_CUBE:?}, "/World/Parts/part_blue_cylinder/Mesh": {BLUE_CYLINDER:?}}}
for path, rgb in want.items():
    prim = stage.GetPrimAtPath(path)
    assert prim and prim.IsA(UsdGeom.Mesh), path
    c = UsdGeom.Mesh(prim).GetDisplayColorAttr().Get()
    assert len(c) == 1, (path, c)
    assert all(abs(c[0][k] - rgb[k]) < 1e-6 for k in range(3)), (path, c, rgb)
    print("COLOUR", path, tuple(c[0]))
"#
    );
    if let Some(text) = super::common::usd_validate(&usda, &check) {
        assert!(text.contains("errors 0"), "{text}");
        assert_eq!(text.matches("COLOUR").count(), 2, "{text}");
    }

    let only = dir.path().join("only");
    std::fs::create_dir(&only).expect("dir");
    std::fs::copy(out.join("layout.json"), only.join("layout.json")).expect("copy");
    let o = clampwise(
        &["report", only.join("layout.json").to_str().expect("utf-8")],
        None,
    );
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    for report in [out.join("report.html"), only.join("report.html")] {
        let html = std::fs::read_to_string(&report).expect("report");
        for (name, hex) in [
            ("part/red_cube", "#dd5228"),
            ("part/blue_cylinder", "#3b61b4"),
        ] {
            let row = html
                .split("<tr>")
                .find(|r| r.contains(&format!("<td>{name}</td>")) && r.contains("swatch"))
                .unwrap_or_else(|| panic!("{}: no body row for {name}", report.display()));
            assert!(row.contains(&format!("background:{hex}")), "{row}");
        }
    }
}

/// Runs a Python script that imports `cadquery-ocp` (printing `NO_OCP` when it cannot) on
/// `paths`; its stdout, or `None` when Open CASCADE is missing and not required.
fn run_occ(script: &str, paths: &[PathBuf]) -> Option<String> {
    let o = Command::new("python3")
        .arg("-c")
        .arg(script)
        .args(paths)
        .output();
    let text = o
        .as_ref()
        .map(|o| String::from_utf8_lossy(&o.stdout).into_owned())
        .unwrap_or_default();
    let have = o.as_ref().is_ok_and(|o| o.status.success()) && !text.starts_with("NO_OCP");
    have_external("Open CASCADE (pip install cadquery-ocp)", have).then_some(text)
}

/// Open CASCADE's exact volume of every solid of each file (sorted, mm³), from one Python
/// process (importing OCP takes seconds), or `None` when `cadquery-ocp` is missing and not
/// required.
fn occ_volumes(paths: &[PathBuf]) -> Option<Vec<Vec<f64>>> {
    let script = r#"
import sys
try:
    from OCP.STEPControl import STEPControl_Reader
    from OCP.TopExp import TopExp_Explorer
    from OCP.TopAbs import TopAbs_SOLID
    from OCP.GProp import GProp_GProps
    from OCP.BRepGProp import BRepGProp
    from OCP.IFSelect import IFSelect_RetDone
except ImportError:
    print("NO_OCP")
    sys.exit(0)
for path in sys.argv[1:]:
    print("FILE")
    r = STEPControl_Reader()
    assert r.ReadFile(path) == IFSelect_RetDone, "read failed: " + path
    r.TransferRoots()
    ex = TopExp_Explorer(r.OneShape(), TopAbs_SOLID)
    while ex.More():
        p = GProp_GProps()
        BRepGProp.VolumeProperties_s(ex.Current(), p)
        print(repr(p.Mass()))
        ex.Next()
"#;
    let text = run_occ(script, paths)?;
    let mut out: Vec<Vec<f64>> = Vec::new();
    for line in text.lines() {
        if line.trim() == "FILE" {
            out.push(Vec::new());
        } else if let Some(v) = out.last_mut() {
            v.push(line.trim().parse().expect("volume"));
        }
    }
    for v in &mut out {
        v.sort_by(f64::total_cmp);
    }
    assert_eq!(out.len(), paths.len(), "OCC output: {text}");
    Some(out)
}

#[test]
fn step_volume_of_every_body_matches_open_cascade() {
    let files = [
        "red_cube_blue_cylinder.step",
        "dm1-id-214.stp",
        "io1-cm-214.stp",
        "as1-oc-214.stp",
    ];
    let paths: Vec<PathBuf> = files.iter().map(|f| data(f)).collect();
    let Some(occ) = occ_volumes(&paths) else {
        return;
    };
    for (file, occ) in files.iter().zip(&occ) {
        let l = load(file);
        let info = l.step.as_ref().expect("info");
        // (volume mm³, bound mm³): every mesh point lies within the chord tolerance of the
        // exact surface, so |ΔV| ≤ area × tolerance.
        let mut ours: Vec<(f64, f64)> = l
            .assembly
            .bodies
            .iter()
            .zip(&info.bodies)
            .map(|(b, s)| {
                let area: f64 = (0..b.mesh.triangles.len())
                    .map(|t| {
                        let [p, q, r] = b.mesh.triangle(t);
                        0.5 * (q - p).cross(&(r - p)).norm()
                    })
                    .sum();
                (b.volume * 1e9, area * s.tolerance * 1e9)
            })
            .collect();
        ours.sort_by(|a, b| a.0.total_cmp(&b.0));
        assert_eq!(ours.len(), occ.len(), "{file}: bodies vs OCC solids");
        for ((a, bound), b) in ours.iter().zip(occ) {
            assert!(
                (a - b).abs() <= *bound,
                "{file}: body volume {a:.2} mm³ vs OCC {b:.2} mm³, more than area × chord = {bound:.2} mm³"
            );
        }
    }
}

#[test]
fn step_inspect_prints_product_tree_and_units() {
    let f = data("dm1-id-214.stp");
    let o = clampwise(&["inspect", f.to_str().expect("utf-8")], None);
    assert!(o.status.success(), "{}", stderr(&o));
    let s = stdout(&o);
    assert!(s.contains("length units: inch (= 0.0254 m)"), "{s}");
    assert!(s.contains("schema: AUTOMOTIVE_DESIGN"), "{s}");
    assert!(s.contains("bolt_3 (bolt)"), "{s}");
    let o = clampwise(&["inspect", f.to_str().expect("utf-8"), "--json"], None);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).expect("one JSON object");
    assert_eq!(v["kind"], "step");
    assert_eq!(v["bodies"].as_array().expect("bodies").len(), 7);
    assert_eq!(v["step"]["products"][0]["product"], "dm1");
    assert_eq!(
        v["step"]["products"][0]["children"]
            .as_array()
            .expect("children")
            .len(),
        7
    );
    let tol = v["step"]["bodies"][0]["tolerance"]
        .as_f64()
        .expect("tolerance");
    assert!(tol > 0.0 && tol <= 0.05e-3, "{tol}");
}

#[test]
fn step_tolerance_flag_is_used() {
    let f = data("red_cube_blue_cylinder.step");
    let run = |tol: &str| {
        let o = clampwise(
            &[
                "inspect",
                f.to_str().expect("utf-8"),
                "--json",
                "--step-tolerance",
                tol,
            ],
            None,
        );
        assert!(o.status.success(), "{}", stderr(&o));
        let v: serde_json::Value = serde_json::from_str(&stdout(&o)).expect("json");
        let faces: u64 = v["bodies"]
            .as_array()
            .expect("bodies")
            .iter()
            .map(|b| b["faces"].as_u64().expect("faces"))
            .sum();
        (
            v["step"]["bodies"][0]["tolerance"].as_f64().expect("tol"),
            faces,
        )
    };
    let (t_fine, n_fine) = run("0.002");
    let (t_coarse, n_coarse) = run("0.2");
    assert!((t_fine - 2e-6).abs() < 1e-12 && (t_coarse - 2e-4).abs() < 1e-12);
    assert!(
        n_fine > n_coarse,
        "finer chord, more triangles: {n_fine} vs {n_coarse}"
    );
}

/// Runs `clampwise plan JOB -o OUT` (with `--json`).
fn plan(job: &Path, out: &Path, json: bool) -> std::process::Output {
    let mut args = vec![
        "plan",
        job.to_str().expect("utf-8"),
        "-o",
        out.to_str().expect("utf-8"),
    ];
    if json {
        args.push("--json");
    }
    clampwise(&args, None)
}

/// `OUT/layout.json` as JSON.
fn layout_json(out: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(out.join("layout.json")).expect("layout.json"))
        .expect("layout json")
}

fn template_job(dir: &Path, source: &Path) -> PathBuf {
    let job = dir.join("job.toml");
    let text = TEMPLATE.replace(
        "replaced-by-batch.stl",
        &source.display().to_string().replace('\\', "/"),
    );
    std::fs::write(&job, text).expect("job");
    job
}

/// `plan` on a STEP part and on a STEP assembly: exit 0 (a layout) or 1 (no closure layout,
/// said plainly), a layout naming every body of the file.
#[test]
fn step_plan_part_and_assembly_end_to_end() {
    for (file, bodies) in [
        ("io1-cm-214.stp", 1usize),
        ("red_cube_blue_cylinder.step", 2),
    ] {
        let dir = tempfile::tempdir().expect("temp");
        let job = template_job(dir.path(), &data(file));
        let out = dir.path().join("out");
        let o = plan(&job, &out, true);
        let code = o.status.code();
        assert!(
            matches!(code, Some(0) | Some(1)),
            "{file}: {code:?} {}",
            stderr(&o)
        );
        let v: serde_json::Value = serde_json::from_str(&stdout(&o)).expect("json");
        let layout = layout_json(&out);
        assert_eq!(
            layout["bodies"].as_array().expect("bodies").len(),
            bodies,
            "{file}: {v}"
        );
    }
}

/// A broken STEP file (`name`) made from a good one by `edit`.
fn broken(dir: &Path, name: &str, from: &str, edit: impl Fn(&str) -> String) -> PathBuf {
    let text = std::fs::read_to_string(data(from)).expect("sample");
    let bad = edit(&text);
    assert_ne!(bad, text, "{name}: the edit changed nothing");
    let p = dir.join(name);
    std::fs::write(&p, bad).expect("write");
    p
}

fn truncated(t: &str) -> String {
    t[..t.len() * 3 / 5].to_string()
}

#[test]
fn step_batch_over_folder_with_one_broken_file() {
    let dir = tempfile::tempdir().expect("temp");
    let parts = dir.path().join("parts");
    std::fs::create_dir(&parts).expect("parts");
    std::fs::copy(data("io1-cm-214.stp"), parts.join("io1.stp")).expect("copy");
    std::fs::copy(data("sg1-c5-214.stp"), parts.join("sg1.stp")).expect("copy");
    broken(&parts, "cut.step", "red_cube_blue_cylinder.step", truncated);
    let template = dir.path().join("template.toml");
    std::fs::write(&template, TEMPLATE).expect("template");
    let out = dir.path().join("out");
    let o = clampwise(
        &[
            "batch",
            parts.to_str().expect("utf-8"),
            "--template",
            template.to_str().expect("utf-8"),
            "-o",
            out.to_str().expect("utf-8"),
            "--json",
        ],
        None,
    );
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).expect("json");
    let csv = std::fs::read_to_string(out.join("summary.csv")).expect("summary.csv");
    let rows: Vec<&str> = csv.lines().skip(1).collect();
    assert_eq!(rows.len(), 3, "{csv}");
    let cut = rows
        .iter()
        .find(|r| r.contains("cut.step"))
        .expect("cut row");
    let code = |r: &str| r.split(',').nth(3).map(str::to_string);
    assert_eq!(code(cut).as_deref(), Some("2"), "{cut}");
    assert!(cut.contains("truncated") && cut.contains("line "), "{cut}");
    for good in ["io1.stp", "sg1.stp"] {
        let r = rows.iter().find(|r| r.contains(good)).expect("row");
        assert!(
            matches!(code(r).as_deref(), Some("0") | Some("1")),
            "{good} planned: {r}\n{v}"
        );
    }
}

/// Runs `inspect` on a bad file: exit 2 within 10 s, nothing on stdout, the message names
/// the file and `place`.
fn assert_rejected(path: &Path, extra: &[&str], place: &str, what: &str) {
    let t0 = Instant::now();
    let mut args = vec!["inspect", path.to_str().expect("utf-8")];
    args.extend_from_slice(extra);
    let o = clampwise(&args, None);
    let took = t0.elapsed();
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{}: {err}", path.display());
    assert!(
        took < Duration::from_secs(10),
        "{}: took {took:?}",
        path.display()
    );
    assert!(stdout(&o).is_empty(), "no partial output: {}", stdout(&o));
    let name = path.file_name().expect("name").to_string_lossy();
    assert!(err.contains(name.as_ref()), "names the file: {err}");
    assert!(err.contains(place), "names `{place}`: {err}");
    assert!(err.contains(what), "says `{what}`: {err}");
}

#[test]
fn step_bad_inputs_exit_2_by_name_within_seconds() {
    let dir = tempfile::tempdir().expect("temp");
    let d = dir.path();
    let cube = "red_cube_blue_cylinder.step";
    let p = broken(d, "cut.step", cube, truncated);
    assert_rejected(&p, &[], "line ", "truncated");
    let p = broken(d, "ifc.step", cube, |t| {
        t.replace("AUTOMOTIVE_DESIGN", "IFC4")
    });
    assert_rejected(&p, &[], "FILE_SCHEMA", "IFC4");
    let p = broken(d, "dangling.step", cube, |t| {
        t.replace(
            "#54 = ADVANCED_FACE( '', ( #101, #102 ), #103",
            "#54 = ADVANCED_FACE( '', ( #101, #102 ), #99999",
        )
    });
    assert_rejected(&p, &[], "#54 ADVANCED_FACE (line 54)", "#99999");
    let p = broken(d, "syntax.step", cube, |t| {
        t.replacen("CARTESIAN_POINT( '', (", "CARTESIAN_POINT( '', ((", 1)
    });
    assert_rejected(&p, &[], "line ", "syntax error");
    // The cylinder's lower circle runs the wrong way: truck fills the whole surface.
    let p = broken(d, "mistrim.step", cube, |t| {
        t.replace(
            "#101 = FACE_OUTER_BOUND( '', #141, .T. );",
            "#101 = FACE_OUTER_BOUND( '', #141, .F. );",
        )
    });
    assert_rejected(&p, &[], "#54 ADVANCED_FACE (line 54)", "mis-trimmed");
    let p = data(cube);
    assert_rejected(&p, &["--step-max-triangles", "40"], "", "triangle budget");
    assert_rejected(&p, &["--step-time-limit", "0.000001"], "", "time budget");
}

#[test]
fn step_library_options_budget_and_open() {
    // Over budget through the library options as well: an error, not a panic.
    let opts = LoadOptions {
        step: StepOptions {
            max_triangles: 10,
            ..StepOptions::default()
        },
        ..LoadOptions::default()
    };
    let e = load_with_info(&data("io1-cm-214.stp"), &opts).expect_err("over budget");
    assert!(e.to_string().contains("triangle budget"), "{e}");
}

/// `plan` on a real STEP assembly, the shipped example `examples/step-assembly` (AS1, 18
/// placed solids, planned fastened with `rigid = true`): a feasible layout of one body,
/// located deterministically and free to lift out,
/// whose 18 components keep their instance names and colours in `layout.json`, as 18
/// coloured Mesh prims in the USD scene (read back with usd-core) and as rows of the
/// report.
#[test]
fn step_assembly_example_plans_feasible() {
    let dir = tempfile::tempdir().expect("temp");
    let out = dir.path().join("out");
    let job = root().join("examples/step-assembly/job.toml");
    let o = plan(&job, &out, true);
    assert_eq!(o.status.code(), Some(0), "{}\n{}", stdout(&o), stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).expect("json");
    assert_eq!(v["status"], "ok", "{v}");
    assert!(v["quality"].as_f64().expect("quality") >= 0.05, "{v}");
    let layout = layout_json(&out);
    assert_eq!(layout["status"], "ok");
    assert_eq!(
        layout["locating"]["deterministic"], true,
        "{}",
        layout["locating"]
    );
    assert_eq!(layout["locating"]["rank"], 6);
    assert_eq!(layout["loading"]["clear"], true);
    let bodies = layout["bodies"].as_array().expect("bodies");
    assert_eq!(bodies.len(), 1, "fastened into one body");
    assert_eq!(bodies[0]["id"], "as1");
    let comps = bodies[0]["components"].as_array().expect("components");
    assert_eq!(comps.len(), 18);
    let rgb = |c: &serde_json::Value| -> Vec<f64> {
        c["color"]
            .as_array()
            .expect("color")
            .iter()
            .map(|x| x.as_f64().expect("number"))
            .collect()
    };
    let by_name = |n: &str| {
        comps
            .iter()
            .find(|c| c["name"] == n)
            .unwrap_or_else(|| panic!("no component {n}"))
    };
    assert_eq!(rgb(by_name("plate_1")), vec![0.8, 1.0, 0.0]);
    assert_eq!(
        rgb(by_name("l-bracket-assembly_2/nut-bolt-assembly_3/bolt_1")),
        vec![0.0, 0.0, 1.0]
    );
    assert_eq!(rgb(by_name("rod-assembly_1/nut_2")), vec![1.0, 0.0, 0.0]);
    // The body's colour is its largest component's (the plate).
    assert_eq!(rgb(&bodies[0]), vec![0.8, 1.0, 0.0]);
    let check = r#"
parts = stage.GetPrimAtPath("/World/Parts/as1")
assert parts, "no /World/Parts/as1"
kids = [c for c in parts.GetChildren() if c.IsA(UsdGeom.Mesh)]
assert len(kids) == 18, len(kids)
cols = {c.GetName(): tuple(UsdGeom.Mesh(c).GetDisplayColorAttr().Get()[0]) for c in kids}
def near(a, b):
    return all(abs(x - y) < 1e-6 for x, y in zip(a, b))
assert near(cols["plate_1"], (0.8, 1.0, 0.0)), cols["plate_1"]
assert near(cols["rod_assembly_1_rod_1"], (1.0, 0.5, 0.0)), cols
assert near(cols["l_bracket_assembly_1_l_bracket_1"], (0.0, 1.0, 0.0)), cols
print("COMPONENTS", len(kids))
"#;
    if let Some(text) = super::common::usd_validate(&out.join("layout.usda"), check) {
        assert!(text.contains("errors 0"), "{text}");
        assert!(text.contains("COMPONENTS 18"), "{text}");
    }
    let html = std::fs::read_to_string(out.join("report.html")).expect("report");
    assert!(
        html.contains("↳ l-bracket-assembly_1/nut-bolt-assembly_2/nut_3")
            && html.contains("background:#ccff00"),
        "the report lists the components with their colours"
    );
}

/// The same kind of assembly planned body by body (dm1: a bracket, three bolts and three
/// nuts drawn with clearance) is infeasible, and the layout says why in plain words: which
/// bodies can still move, that the nuts touch nothing, and what would fix it.
#[test]
fn step_assembly_with_loose_nuts_says_why_it_is_infeasible() {
    let dir = tempfile::tempdir().expect("temp");
    let job = template_job(dir.path(), &data("dm1-id-214.stp"));
    let out = dir.path().join("out");
    let o = plan(&job, &out, true);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let layout = layout_json(&out);
    assert_eq!(layout["status"], "infeasible");
    let reason = layout["reason"].as_str().expect("reason");
    assert!(
        reason.contains("part/nut_6, part/nut_7, part/nut_8 touch nothing")
            && reason.contains("rigid = true"),
        "{reason}"
    );
    assert!(
        layout["twists"].as_array().expect("twists").len() >= 3,
        "a twist per loose body"
    );
}

/// The STEP budgets where a STEP file is loaded from the command line or a job: `plan` and
/// `batch` flags (overriding the job), the job's `parts[].step_max_triangles`, and flags of
/// `grasp2`/`reactive`; out-of-bound values exit 2 naming the flag or field.
#[test]
fn step_budgets_on_plan_batch_job_and_part_commands() {
    let dir = tempfile::tempdir().expect("temp");
    let cube = data("red_cube_blue_cylinder.step");
    let job = template_job(dir.path(), &cube);
    let job_s = job.to_str().expect("utf-8");
    let out = dir.path().join("out");
    let out_s = out.to_str().expect("utf-8");
    let over = |o: &std::process::Output, what: &str| {
        assert_eq!(o.status.code(), Some(2), "{what}: {}", stderr(o));
        let e = stderr(o);
        assert!(
            e.contains("red_cube_blue_cylinder.step") && e.contains("triangle budget"),
            "{what}: {e}"
        );
    };
    let o = clampwise(
        &["plan", job_s, "-o", out_s, "--step-max-triangles", "40"],
        None,
    );
    over(&o, "plan flag");
    assert!(!out.join("layout.json").exists(), "nothing half-written");
    // In the job.
    let text = std::fs::read_to_string(&job).expect("job");
    let budget_job = dir.path().join("budget.toml");
    std::fs::write(
        &budget_job,
        text.replace("id = \"part\"", "id = \"part\"\nstep_max_triangles = 40"),
    )
    .expect("write");
    let o = clampwise(
        &["plan", budget_job.to_str().expect("utf-8"), "-o", out_s],
        None,
    );
    over(&o, "job field");
    // The flag overrides the job's field.
    let o = clampwise(
        &[
            "plan",
            budget_job.to_str().expect("utf-8"),
            "-o",
            out_s,
            "--step-max-triangles",
            "100000",
        ],
        None,
    );
    assert!(
        matches!(o.status.code(), Some(0) | Some(1)),
        "{}",
        stderr(&o)
    );
    // Bounds of the job field and of the flags.
    let bad_job = dir.path().join("bad.toml");
    std::fs::write(
        &bad_job,
        text.replace(
            "id = \"part\"",
            "id = \"part\"\nstep_max_triangles = 0\nstep_time_limit = 7200.0",
        ),
    )
    .expect("write");
    let o = clampwise(
        &["plan", bad_job.to_str().expect("utf-8"), "-o", out_s],
        None,
    );
    assert_eq!(o.status.code(), Some(2));
    let e = stderr(&o);
    assert!(
        e.contains("parts[0].step_max_triangles") && e.contains("parts[0].step_time_limit"),
        "{e}"
    );
    let o = clampwise(&["plan", job_s, "--step-time-limit", "7200"], None);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--step-time-limit"), "{}", stderr(&o));
    // batch: the flag makes the file a failed row.
    let parts = dir.path().join("parts");
    std::fs::create_dir(&parts).expect("dir");
    std::fs::copy(&cube, parts.join("cube.step")).expect("copy");
    let template = dir.path().join("template.toml");
    std::fs::write(&template, TEMPLATE).expect("template");
    let bout = dir.path().join("bout");
    let o = clampwise(
        &[
            "batch",
            parts.to_str().expect("utf-8"),
            "--template",
            template.to_str().expect("utf-8"),
            "-o",
            bout.to_str().expect("utf-8"),
            "--step-max-triangles",
            "40",
        ],
        None,
    );
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let csv = std::fs::read_to_string(bout.join("summary.csv")).expect("summary.csv");
    assert!(csv.contains("triangle budget"), "{csv}");
    // Commands that load a part file directly.
    let o = clampwise(
        &[
            "grasp2",
            cube.to_str().expect("utf-8"),
            "--mu",
            "0.3",
            "--step-max-triangles",
            "40",
        ],
        None,
    );
    over(&o, "grasp2");
    let o = clampwise(
        &[
            "reactive",
            cube.to_str().expect("utf-8"),
            "--step-max-triangles",
            "40",
        ],
        None,
    );
    over(&o, "reactive");
}

/// Open CASCADE's colours (XCAF, through `cadquery-ocp`) per solid — the solid's colour,
/// else the colour most of its faces carry — as a set per file, against the loader's body
/// colours: the same colours, rounded to 0.001. Skipped when `cadquery-ocp` is missing and
/// not required.
#[test]
fn step_colours_match_open_cascade() {
    let files = [
        "red_cube_blue_cylinder.step",
        "io1-cm-214.stp",
        "dm1-id-214.stp",
        "sg1-c5-214.stp",
        "abc-0000.step",
        "as1-oc-214.stp",
    ];
    let script = r#"
import sys
try:
    from OCP.STEPCAFControl import STEPCAFControl_Reader
    from OCP.TDocStd import TDocStd_Document
    from OCP.TCollection import TCollection_ExtendedString
    from OCP.XCAFDoc import XCAFDoc_DocumentTool, XCAFDoc_ColorType
    from OCP.TDF import TDF_ChildIterator
    from OCP.Quantity import Quantity_Color, Quantity_TypeOfColor
    from OCP.TopExp import TopExp_Explorer
    from OCP.TopAbs import TopAbs_SOLID, TopAbs_FACE
except ImportError:
    print("NO_OCP")
    sys.exit(0)
KINDS = (XCAFDoc_ColorType.XCAFDoc_ColorSurf, XCAFDoc_ColorType.XCAFDoc_ColorGen)
def colour(ct, s):
    c = Quantity_Color()
    if any(ct.GetColor(s, t, c) for t in KINDS):
        return tuple(round(x, 3) for x in c.Values(Quantity_TypeOfColor.Quantity_TOC_sRGB))
    return None
for path in sys.argv[1:]:
    doc = TDocStd_Document(TCollection_ExtendedString("doc"))
    r = STEPCAFControl_Reader()
    r.SetColorMode(True)
    assert r.ReadFile(path) == 1, path
    assert r.Transfer(doc), path
    st = XCAFDoc_DocumentTool.ShapeTool_s(doc.Main())
    ct = XCAFDoc_DocumentTool.ColorTool_s(doc.Main())
    it = TDF_ChildIterator(st.BaseLabel(), True)
    found = set()
    while it.More():
        lab = it.Value()
        it.Next()
        if not st.IsShape_s(lab):
            continue
        ex = TopExp_Explorer(st.GetShape_s(lab), TopAbs_SOLID)
        while ex.More():
            s = ex.Current()
            ex.Next()
            c = colour(ct, s)
            if c is None:
                counts = {}
                fx = TopExp_Explorer(s, TopAbs_FACE)
                while fx.More():
                    k = colour(ct, fx.Current())
                    fx.Next()
                    if k is not None:
                        counts[k] = counts.get(k, 0) + 1
                c = max(counts, key=counts.get) if counts else None
            if c is not None:
                found.add(c)
    print("FILE " + " ".join("%.3f,%.3f,%.3f" % c for c in sorted(found)))
"#;
    let paths: Vec<PathBuf> = files.iter().map(|f| data(f)).collect();
    let Some(text) = run_occ(script, &paths) else {
        return;
    };
    let occ: Vec<&str> = text
        .lines()
        .filter_map(|l| l.strip_prefix("FILE"))
        .map(str::trim)
        .collect();
    assert_eq!(occ.len(), files.len(), "OCC output: {text}");
    for (f, want) in files.iter().zip(occ) {
        let l = load(f);
        let ours: std::collections::BTreeSet<String> = l
            .assembly
            .bodies
            .iter()
            .filter_map(|b| b.color)
            .map(|c| format!("{:.3},{:.3},{:.3}", c[0], c[1], c[2]))
            .collect();
        let theirs: std::collections::BTreeSet<String> =
            want.split_whitespace().map(str::to_string).collect();
        assert!(!theirs.is_empty(), "{f}: Open CASCADE found no colour");
        assert_eq!(ours, theirs, "{f}: our colours vs Open CASCADE's");
    }
}
