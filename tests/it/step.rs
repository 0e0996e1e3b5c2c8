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
    if !have_external("Open CASCADE (pip install cadquery-ocp)", have) {
        return None;
    }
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
        let o = clampwise(
            &[
                "plan",
                job.to_str().expect("utf-8"),
                "-o",
                out.to_str().expect("utf-8"),
                "--json",
            ],
            None,
        );
        let code = o.status.code();
        assert!(
            matches!(code, Some(0) | Some(1)),
            "{file}: {code:?} {}",
            stderr(&o)
        );
        let v: serde_json::Value = serde_json::from_str(&stdout(&o)).expect("json");
        let layout: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(out.join("layout.json")).expect("layout.json"),
        )
        .expect("layout json");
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
