//! Fixtures a shop would build (issue 14): deterministic locating of a block, machining
//! keep-outs checked from `layout.json` alone, clamp forces against the ratings.

use std::path::{Path, PathBuf};

use clampwise::doc::layout::{ElementSolid, LayoutDoc, LayoutStatus};

use super::common::{clampwise, stderr, stdout};
use super::shapes::{block_row_job_head, box_stl};

/// A 120 x 80 x 30 mm block job with `extra` TOML appended.
fn block_job(dir: &Path, extra: &str) -> PathBuf {
    std::fs::write(
        dir.join("block.stl"),
        box_stl([0.0, 0.0, 0.0], [120.0, 80.0, 30.0]),
    )
    .expect("write stl");
    let job = format!(
        "format = \"clampwise.job/1\"\nkit = \"system16-metric\"\n\n[job]\nname = \"block\"\n\n\
         [[parts]]\nid = \"block\"\nsource = \"block.stl\"\n\n\
         [mechanics]\nunits = \"mm\"\nmu = 0.2\ncone_points = 8\n\n\
         [goal]\nkind = \"min-cover\"\nquality = 0.01\nseed = 1\n\n\
         [placement]\nrotation_step = 90.0\ntranslation_samples = 2\n\n\
         [outputs]\nfiles = [\"layout.json\", \"layout.svg\", \"report.html\"]\n\n\
         [fixturing]\nlocating = \"deterministic\"\n{extra}"
    );
    let file = dir.join("job.toml");
    std::fs::write(&file, job).expect("write job");
    file
}

fn plan(job: &Path) -> (tempfile::TempDir, i32, LayoutDoc) {
    let out = tempfile::tempdir().expect("temp dir");
    let o = clampwise(
        &[
            "plan",
            job.to_str().unwrap(),
            "-o",
            out.path().to_str().unwrap(),
        ],
        None,
    );
    let code = o.status.code().unwrap_or(-1);
    let doc = LayoutDoc::read(&out.path().join("layout.json"))
        .unwrap_or_else(|e| panic!("no layout: {e}\n{}\n{}", stdout(&o), stderr(&o)));
    (out, code, doc)
}

#[test]
fn a_block_plans_to_three_two_one_with_clamps_toward_the_locators() {
    let dir = tempfile::tempdir().unwrap();
    let (out, code, doc) = plan(&block_job(dir.path(), ""));
    assert_eq!(code, 0, "{:?}", doc.reason);
    let l = doc.locating.as_ref().expect("locating");
    assert_eq!((l.rank, l.dimension), (6, 6));
    assert!(l.deterministic && l.clamps_toward_locators, "{:?}", l.note);
    assert_eq!(l.form_closure, Some(true));
    assert_eq!(l.clamps_over_support, Some(true));
    assert!(l.clamp_issues.is_empty(), "{:?}", l.clamp_issues);
    // Primary datum: the table under the bottom face; the secondary and tertiary datums
    // are two different side faces, at right angles.
    let datum = |d: &str| -> Vec<&str> {
        let mut v: Vec<&str> = l
            .locators
            .iter()
            .filter(|f| f.datum == d)
            .map(|f| f.face.as_str())
            .collect();
        v.dedup();
        v
    };
    assert_eq!(datum("primary"), vec!["-z"]);
    let (s, t) = (datum("secondary"), datum("tertiary"));
    assert_eq!((s.len(), t.len()), (1, 1), "{:?}", l.locators);
    assert_ne!(
        s[0].trim_start_matches(['+', '-']),
        t[0].trim_start_matches(['+', '-'])
    );
    assert!(
        l.locators.iter().filter(|f| f.datum == "primary").count() >= 3,
        "{:?}",
        l.schemes
    );
    // Every contact has its role; clamps are the elements of kind *-clamp.
    for c in &doc.contacts {
        let e = doc.elements.iter().find(|e| e.id == c.source);
        let want = if e.is_some_and(|e| e.kind.ends_with("-clamp")) {
            "clamp"
        } else {
            "locator"
        };
        assert_eq!(c.role.as_deref(), Some(want), "{}", c.source);
    }
    // Accuracy at the default features (the eight bounding-box corners), and the clamp
    // forces, recorded and shown.
    assert_eq!(l.feature_errors.len(), 8);
    for e in &l.feature_errors {
        assert!(e.worst_mm > 0.0 && e.rms_mm > 0.0 && e.rms_mm <= e.worst_mm);
        assert!(e.worst_mm < 1.0, "{e:?}");
    }
    let c = doc.clamping.as_ref().expect("clamping");
    assert!(c.feasible && c.safety_factor == 2.0);
    let ld = doc.loading.as_ref().expect("loading");
    assert!(ld.clear && ld.order == vec![0]);
    let html = std::fs::read_to_string(out.path().join("report.html")).unwrap();
    assert!(html.contains("id=\"locating\"") && html.contains("Datum faces"));
    let svg = std::fs::read_to_string(out.path().join("layout.svg")).unwrap();
    assert!(svg.contains("class=\"locator\""));
}

/// Does the table-frame box `lo..hi` meet an element's solid (its bounding box, a
/// superset of it: conservative)?
/// An oriented box: centre, axes (unit rows), half extents; table frame, metres.
type Obb = ([f64; 3], [[f64; 3]; 3], [f64; 3]);

/// Every element solid of the layout as an oriented box with its element's id (a cylinder
/// by its square prism: conservative).
fn element_boxes(doc: &LayoutDoc) -> Vec<(String, Obb)> {
    let mut v = Vec::new();
    for e in &doc.elements {
        let (c, s) = (
            e.orientation_deg.to_radians().cos(),
            e.orientation_deg.to_radians().sin(),
        );
        for sol in &e.solids {
            let (center, half) = match *sol {
                ElementSolid::Cylinder {
                    radius,
                    height,
                    center,
                } => (center, [radius, radius, 0.5 * height]),
                ElementSolid::Box { size, center } => {
                    (center, [0.5 * size[0], 0.5 * size[1], 0.5 * size[2]])
                }
            };
            let x = e.position[0] + c * center[0] - s * center[1];
            let y = e.position[1] + s * center[0] + c * center[1];
            v.push((
                e.id.clone(),
                (
                    [x, y, e.position[2] + center[2]],
                    [[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]],
                    half,
                ),
            ));
        }
    }
    v
}

/// Do two oriented boxes overlap (separating-axis test: the 3 + 3 face axes and the 9 edge
/// cross products)? Touching counts as apart.
fn boxes_overlap((ca, aa, ha): Obb, (cb, ab, hb): Obb) -> bool {
    let dot = |u: [f64; 3], w: [f64; 3]| u[0] * w[0] + u[1] * w[1] + u[2] * w[2];
    let cross = |u: [f64; 3], w: [f64; 3]| {
        [
            u[1] * w[2] - u[2] * w[1],
            u[2] * w[0] - u[0] * w[2],
            u[0] * w[1] - u[1] * w[0],
        ]
    };
    let d = [cb[0] - ca[0], cb[1] - ca[1], cb[2] - ca[2]];
    let mut axes: Vec<[f64; 3]> = aa.iter().chain(ab.iter()).copied().collect();
    for u in aa {
        for w in ab {
            let x = cross(u, w);
            if dot(x, x) > 1e-18 {
                axes.push(x);
            }
        }
    }
    axes.iter().all(|&l| {
        let ra: f64 = (0..3).map(|k| ha[k] * dot(aa[k], l).abs()).sum();
        let rb: f64 = (0..3).map(|k| hb[k] * dot(ab[k], l).abs()).sum();
        dot(d, l).abs() < ra + rb - 1e-12 * (1.0 + dot(l, l).sqrt())
    })
}

#[test]
fn a_keepout_over_the_clamp_forces_another_layout_checked_from_the_layout_alone() {
    let dir = tempfile::tempdir().unwrap();
    let (_o, code, first) = plan(&block_job(dir.path(), ""));
    assert_eq!(code, 0);
    // The region of the part (assembly frame, mm) under the first down clamp's pad.
    let pose = first.placement.as_ref().expect("placement");
    let down = first
        .elements
        .iter()
        .find(|e| e.kind == "down-clamp")
        .expect("a down clamp in the first layout");
    let pad = down.contacts[0].point;
    // Table → assembly frame: the placement is a turn about z and a shift.
    let t = pose.xyz;
    let yaw = pose.rpy[2];
    let (dx, dy) = (pad[0] - t[0], pad[1] - t[1]);
    let (ax, ay) = (
        yaw.cos() * dx + yaw.sin() * dy,
        -yaw.sin() * dx + yaw.cos() * dy,
    );
    let (ax, ay) = (ax * 1e3, ay * 1e3);
    let extra = format!(
        "\n[[machining]]\nname = \"mill-pocket\"\nregion = [[{}, {}, 30.0], [{}, {}, 30.0]]\ntool_diameter = 16.0\n",
        ax - 5.0,
        ay - 5.0,
        ax + 5.0,
        ay + 5.0
    );
    let dir2 = tempfile::tempdir().unwrap();
    let (_o2, code2, second) = plan(&block_job(dir2.path(), &extra));
    let access = second.access.as_ref().expect("access recorded");
    assert_eq!(access.keepouts.len(), 1);
    assert!(second.dropped.get("keep-out").copied().unwrap_or(0) >= 1);
    assert!(access.dropped >= 1);
    // From layout.json alone: no element's solid (as an oriented box) meets a keep-out box.
    for k in &access.keepouts {
        for b in &k.boxes {
            for (id, obb) in element_boxes(&second) {
                assert!(
                    !boxes_overlap(obb, (b.center, b.axes, b.half)),
                    "{id} enters the keep-out {}",
                    k.name
                );
            }
        }
    }
    assert_eq!(code2, 0, "{:?}", second.reason);
    {
        assert_eq!(second.status, LayoutStatus::Ok);
        assert_ne!(
            first
                .elements
                .iter()
                .map(|e| (e.kit_entry.clone(), e.bore))
                .collect::<Vec<_>>(),
            second
                .elements
                .iter()
                .map(|e| (e.kit_entry.clone(), e.bore))
                .collect::<Vec<_>>(),
            "the keep-out forces another layout"
        );
    }
}

#[test]
fn a_load_beyond_the_ratings_is_infeasible_naming_the_element() {
    let dir = tempfile::tempdir().unwrap();
    let extra = "\n[[mechanics.loads]]\nname = \"crash\"\nforce = [0.0, 0.0, 400000.0]\npoint = [60.0, 40.0, 30.0]\n";
    let (_o, code, doc) = plan(&block_job(dir.path(), extra));
    assert_eq!(code, 1, "{:?}", doc.reason);
    let reason = doc.reason.unwrap_or_default();
    let c = doc.clamping.as_ref().expect("clamping");
    assert!(!c.feasible);
    assert!(
        reason.contains("ratings") && reason.contains('E'),
        "{reason}"
    );
}

#[test]
fn locators_that_would_trap_the_part_on_unloading_are_not_chosen() {
    // Unloading sideways (+x, e.g. slid out toward the operator): a stop on the +x face
    // would trap the block, so the locating is built from the -x side; the check re-derives
    // it from the layout and the sweep along +x meets no element.
    let dir = tempfile::tempdir().unwrap();
    let job = block_job(dir.path(), "loading_direction = [1.0, 0.0, 0.0]\n");
    let (_o, code, doc) = plan(&job);
    let ld = doc.loading.as_ref().expect("loading");
    assert_eq!(ld.direction, [1.0, 0.0, 0.0]);
    for c in doc
        .contacts
        .iter()
        .filter(|c| c.role.as_deref() == Some("locator"))
    {
        assert!(
            c.normal[0] >= -1e-9,
            "{} traps the part: {:?}",
            c.source,
            c.normal
        );
    }
    assert_eq!(code, 0, "{:?}", doc.reason);
    assert!(ld.clear, "{:?}", ld.blocked);
    let l = doc.locating.as_ref().expect("locating");
    assert!(l.deterministic, "{:?}", l.note);
    // No locator on the +x face (the one the part leaves through).
    assert!(
        l.locators.iter().all(|f| f.face != "+x"),
        "{:?}",
        l.locators
    );
}

/// Runs `tests/exact/booleans.py` (usd-core + manifold3d) on a stage; `None` when the
/// checkers are missing and not required.
fn exact_booleans(usda: &Path, tolerance_mm3: f64) -> Option<(bool, String)> {
    let have = std::process::Command::new("python3")
        .args([
            "-c",
            "import manifold3d, numpy; from pxr import Usd, UsdGeom",
        ])
        .output()
        .is_ok_and(|o| o.status.success());
    if !super::common::have_external(
        "manifold3d and usd-core (pip install manifold3d usd-core numpy)",
        have,
    ) {
        return None;
    }
    let script = super::common::root().join("tests/exact/booleans.py");
    let out = std::process::Command::new("python3")
        .arg(script)
        .arg(usda)
        .arg(format!("{tolerance_mm3}"))
        .output()
        .expect("python3");
    let text =
        String::from_utf8_lossy(&out.stdout).to_string() + &String::from_utf8_lossy(&out.stderr);
    Some((out.status.success(), text))
}

/// Interference and keep-outs re-verified with exact booleans (issue 14): the
/// intersection volume of every chosen element's solid with every part and every keep-out,
/// from the meshes and solids the USD scene holds, is zero within 0.01 mm³ (the solids only
/// touch). The bracket has a milled face (a keep-out), the assembly three parts. The check
/// can fail: the bracket lifted 3 mm into its down clamp's arm overlaps it.
#[test]
fn exact_booleans_find_no_element_inside_a_part_or_keepout() {
    let root = super::common::root();
    for example in ["bracket", "assembly"] {
        let out = tempfile::tempdir().unwrap();
        let o = clampwise(
            &[
                "plan",
                root.join(format!("examples/{example}/job.toml"))
                    .to_str()
                    .unwrap(),
                "-o",
                out.path().to_str().unwrap(),
            ],
            None,
        );
        assert_eq!(o.status.code(), Some(0), "{}{}", stdout(&o), stderr(&o));
        let usda = out.path().join("layout.usda");
        let Some((ok, text)) = exact_booleans(&usda, 0.01) else {
            return;
        };
        assert!(ok, "{example}: {text}");
        let summary = text
            .lines()
            .find(|l| l.starts_with("parts "))
            .unwrap_or("")
            .to_string();
        let pairs: usize = summary
            .split_whitespace()
            .skip_while(|w| *w != "pairs")
            .nth(1)
            .and_then(|w| w.parse().ok())
            .unwrap_or(0);
        assert!(
            pairs >= 6,
            "{example}: every element against every part: {text}"
        );
        if example == "bracket" {
            assert!(summary.contains("keepouts 2"), "{summary}");
            // Negative control: lift the part 3 mm (into the down clamp's arm, which
            // presses its top).
            let stage = std::fs::read_to_string(&usda).unwrap();
            let at = stage.find("def Xform \"Parts\"").expect("parts");
            let rest = &stage[at..];
            let m = rest
                .find("matrix4d xformOp:transform = ")
                .expect("part transform");
            let line_end = rest[m..].find('\n').unwrap();
            let line = &rest[m..m + line_end];
            let last = line.rfind('(').unwrap();
            let nums: Vec<f64> = line[last + 1..]
                .trim_end_matches([')', ' '])
                .split(',')
                .map(|x| x.trim().parse().expect("number"))
                .collect();
            let moved = format!(
                "{}({}, {}, {}, {}) )",
                &line[..last],
                nums[0],
                nums[1],
                nums[2] + 0.003,
                nums[3]
            );
            let shifted = stage.replacen(line, &moved, 1);
            let bad = out.path().join("shifted.usda");
            std::fs::write(&bad, shifted).unwrap();
            let (ok, text) = exact_booleans(&bad, 0.01).expect("checker");
            assert!(
                !ok && text.contains("OVERLAP: /World/Elements/clamp_down_screw"),
                "{text}"
            );
        }
    }
}

/// A 200 × 100 × 20 mm plate (metres) at `(x0, y0)` with a 20 mm square through hole whose
/// +x and +y walls lie 8 mm from the bore at (0.2, 0.15): a Ø16 pin there touches both.
fn holed_plate(x0: f64, y0: f64) -> clampwise::part::TriMesh {
    let hole = ([0.188 - x0, 0.138 - y0], [0.208 - x0, 0.158 - y0]);
    let mut m = super::shapes::plate_with_holes([0.2, 0.1, 0.02], &[hole]);
    for v in &mut m.vertices {
        v.x += x0;
        v.y += y0;
    }
    m
}

#[test]
fn a_pin_in_a_hole_that_would_trap_the_part_is_caught_by_the_sweep_and_not_chosen() {
    use clampwise::doc::kit::{find_kit, ElementKind};
    use clampwise::fixture::candidates::{generate, CandidateOptions};
    use clampwise::fixture::loading::{trapping, PartSweep};
    use clampwise::fixture::{Kit, Lattice};
    use nalgebra::Vector3;

    // The part is slid out at an angle (+x and up, e.g. from under a bridge): the pin in
    // the hole's corner pushes the part along +x and +y — no normal points against the
    // removal (n·d = 0.6 and 0), so only the sweep sees that the hole's −x wall runs into
    // the pin after 4 mm.
    let tilted = Vector3::new(0.6, 0.0, 0.8);
    let (_, kdoc) = find_kit("system16-metric", None).expect("kit");
    let kit = Kit::from_doc(&kdoc);
    let lattice = Lattice::new(&kit.table);
    let part = holed_plate(0.1033, 0.1033);
    let cands = generate(
        &kit,
        &lattice,
        std::slice::from_ref(&part),
        &CandidateOptions::default(),
    );
    let in_hole: Vec<_> = cands
        .iter()
        .filter(|c| {
            c.kind == ElementKind::LocatorPin && {
                let p = lattice.position(c.bore);
                (p.x - 0.2).abs() < 1e-9 && (p.y - 0.15).abs() < 1e-9
            }
        })
        .collect();
    assert!(!in_hole.is_empty(), "no pin candidate in the hole");
    let up = PartSweep::new(std::slice::from_ref(&part), Vector3::z()).expect("sweep");
    let slid = PartSweep::new(&[part], tilted).expect("sweep");
    for c in &in_hole {
        let el = &kit.elements[c.element];
        let mut normals: Vec<[i64; 3]> = c
            .contacts
            .iter()
            .map(|x| [x.normal.x, x.normal.y, x.normal.z].map(|v| v.round() as i64))
            .collect();
        normals.sort_unstable();
        assert_eq!(normals, vec![[0, 1, 0], [1, 0, 0]], "{:?}", c.contacts);
        assert!(c
            .contacts
            .iter()
            .all(|x| x.normal.dot(&slid.direction()) >= 0.0));
        assert!(
            !trapping(&up, c, el).expect("sweep"),
            "lifting clears the pin"
        );
        assert!(
            trapping(&slid, c, el).expect("sweep"),
            "sliding out hits the pin"
        );
    }

    // The planner: lifting straight up, the pin in the hole is usable; slid out at the
    // angle, every candidate the sweep catches is dropped (counted in the layout) and the
    // part is located by others, the loading check clear.
    let dir = tempfile::tempdir().unwrap();
    let mut mm = holed_plate(0.0, 0.0);
    for v in &mut mm.vertices {
        v.coords *= 1e3;
    }
    std::fs::write(dir.path().join("holed.stl"), super::shapes::mesh_stl(&mm)).expect("write stl");
    for (name, d) in [("up", "[0.0, 0.0, 1.0]"), ("slid", "[0.6, 0.0, 0.8]")] {
        let job = format!(
            "format = \"clampwise.job/1\"\nkit = \"system16-metric\"\n\n[job]\nname = \"holed\"\n\n\
             [[parts]]\nid = \"plate\"\nsource = \"holed.stl\"\n\n\
             [mechanics]\nunits = \"mm\"\nmu = 0.2\ncone_points = 8\n\n\
             [goal]\nkind = \"min-cover\"\nquality = 0.01\nseed = 1\n\n\
             [placement]\nrotation_step = 90.0\ntranslation_samples = 1\nresting_face = [0.0, 0.0, -1.0]\n\n\
             [outputs]\nfiles = [\"layout.json\"]\n\n\
             [fixturing]\nlocating = \"deterministic\"\nloading_direction = {d}\n"
        );
        let file = dir.path().join(format!("{name}.toml"));
        std::fs::write(&file, job).expect("write job");
        let (_o, code, doc) = plan(&file);
        assert_eq!(code, 0, "{name}: {:?}", doc.reason);
        let ld = doc.loading.as_ref().expect("loading");
        assert!(ld.clear, "{name}: {:?}", ld.blocked);
        assert!(doc.locating.as_ref().is_some_and(|l| l.deterministic));
        let trapped = doc.dropped.get("loading-trap").copied();
        if name == "up" {
            assert_eq!(trapped, Some(0), "{name}");
        } else {
            assert!(trapped.is_some_and(|n| n > 0), "{name}: {:?}", doc.dropped);
        }
    }
}

/// A planar row of `blocks` touching 40 × 30 mm blocks in `dir` (μ = 0.3, the ball
/// measure), planned for max-scale with `elements` and deterministic locating: the job
/// file's path.
fn deterministic_row_job(dir: &Path, blocks: usize, elements: usize) -> PathBuf {
    let mut job = block_row_job_head(dir, blocks);
    job.push_str(&format!(
        "[mechanics]\nunits = \"mm\"\nmu = 0.3\nmeasure = \"ball\"\n\n\
         [goal]\nkind = \"max-scale\"\nelements = {elements}\nseed = 3\n\n\
         [fixturing]\nlocating = \"deterministic\"\n\n\
         [outputs]\nfiles = [\"layout.json\"]\n"
    ));
    let file = dir.join("job.toml");
    std::fs::write(&file, job).expect("write job");
    file
}

#[test]
fn a_row_of_blocks_is_located_through_its_part_contacts() {
    // Three, four and five 40 × 30 mm blocks in a row, touching (planar, ℝ⁹, ℝ¹², ℝ¹⁵),
    // with deterministic locating. No kit element can push an end block onto an end stop
    // from its own far side (the neighbour is there): the stop is loaded by the clamp at
    // the row's other end, through the part–part contacts. Before the locator pool counted
    // such a push, every locator set stopped one rank short (the row's length was left
    // free) and all three rows were infeasible; measured 0.2491 (3 blocks, 6 elements) and
    // 0.1804 (4 blocks, 7 elements). The 200 mm row's middle block is out of every
    // locator's reach on the 8 best placements; placements whose locators cannot reach
    // full rank no longer use up that count, and a later one gives [0.1294, 0.1613]
    // (6 elements).
    for (blocks, least) in [(3usize, 0.2), (4, 0.12), (5, 0.1)] {
        let dir = tempfile::tempdir().expect("temp dir");
        let (_out, code, doc) = plan(&deterministic_row_job(dir.path(), blocks, 10));
        assert_eq!(code, 0, "{blocks} blocks: {:?}", doc.reason);
        assert_eq!(doc.status, LayoutStatus::Ok);
        assert!(doc.elements.len() <= 10);
        let l = doc.locating.as_ref().expect("locating");
        assert_eq!((l.rank, l.dimension), (3 * blocks, 3 * blocks));
        assert!(l.deterministic && l.clamps_toward_locators, "{:?}", l.note);
        assert_eq!(l.form_closure, Some(true));
        let q = doc.quality.as_ref().expect("quality");
        assert!(q.lower >= least, "{blocks} blocks: quality {}", q.lower);
        // An element locates the row's length at one end block, and no clamp on that
        // block pushes along the row: its stop is loaded through the other blocks.
        let along = |c: &clampwise::doc::layout::FlatContact| c.normal[0].abs() > 0.9;
        let ends = [0, blocks - 1];
        let stop = doc.contacts.iter().find(|c| {
            c.source.starts_with('E')
                && c.role.as_deref() == Some("locator")
                && ends.contains(&c.body)
                && along(c)
        });
        let stop = stop.unwrap_or_else(|| panic!("{blocks} blocks: no end stop"));
        assert!(
            !doc.contacts
                .iter()
                .any(|c| c.role.as_deref() == Some("clamp") && c.body == stop.body && along(c)),
            "{blocks} blocks: a clamp pushes the stop's block along the row itself"
        );
        let other = ends.iter().find(|&&b| b != stop.body).copied().unwrap();
        assert!(
            doc.contacts
                .iter()
                .any(|c| c.role.as_deref() == Some("clamp")
                    && c.body == other
                    && along(c)
                    && c.normal[0] * stop.normal[0] < 0.0),
            "{blocks} blocks: no clamp pushes the row onto its end stop from block {other}"
        );
    }
}

#[test]
fn a_located_row_that_no_clamps_hold_says_so_and_names_the_kits_clamps() {
    // Six 40 × 30 mm blocks in a row (ℝ¹⁸), deterministic locating: plate locators and an
    // end stop fix every block's position, but the clamp positions those locators balance
    // do not, even all together, push the middle blocks onto them. The reason says that
    // (before, it was the closure mode's "no layout with this kit immobilizes every
    // part") and names the kit's clamp entries with their counts, what a user can change.
    let dir = tempfile::tempdir().expect("temp dir");
    let (_out, code, doc) = plan(&deterministic_row_job(dir.path(), 6, 12));
    assert_eq!(code, 1, "{:?}", doc.reason);
    assert_eq!(doc.status, LayoutStatus::Infeasible);
    let l = doc.locating.as_ref().expect("locating");
    assert_eq!((l.rank, l.dimension), (18, 18));
    let reason = doc.reason.as_deref().unwrap_or_default();
    assert!(
        reason.starts_with("the locators fix every part's position, but no clamps"),
        "{reason}"
    );
    assert!(reason.contains("can still move"), "{reason}");
    assert!(
        reason.contains("not even all the clamp positions these locators balance"),
        "{reason}"
    );
    assert!(
        reason.contains("the kit's clamps: clamp-side-screw × 4"),
        "{reason}"
    );
}
