//! `clampwise plan` end to end on the example jobs: exit codes, and every written layout
//! re-verified independently from its flat `contacts` and `bodies` (closure and quality
//! recomputed with the measures code), element–part interference from the layout and the
//! meshes, and byte-identical outputs for the same job and seed.

use std::path::{Path, PathBuf};

use clampwise::doc::job::{JobDoc, MeasureName};
use clampwise::doc::layout::{LayoutDoc, LayoutStatus};
use clampwise::fixture::interference::{PartSet, ALLOWED_PENETRATION};
use clampwise::fixture::Kit;
use clampwise::measure::{measure, ForceModel, MeasureKind, MeasureOptions};
use clampwise::part::{LengthUnit, LoadOptions, TriMesh};
use clampwise::wrench::closure::{closure, ClosureOptions};
use clampwise::wrench::{FrictionOptions, Space, WrenchSystem};
use nalgebra::{Isometry3, Matrix4, Point3, Translation3, UnitQuaternion, Vector3};

use super::common::{clampwise, copy_files, root, stderr, stdout, usd_validate};
use super::shapes::{block_row_job_head, box_stl};

fn example(name: &str) -> PathBuf {
    root().join("examples").join(name).join("job.toml")
}

/// Plans `job` into a fresh temp dir; returns the dir, the exit code and the JSON summary.
fn run_plan(job: &Path, seed: Option<&str>) -> (tempfile::TempDir, i32, serde_json::Value) {
    let dir = tempfile::tempdir().expect("temp dir");
    let out = dir.path().to_str().expect("utf-8 path").to_string();
    let job_s = job.to_str().expect("utf-8 path");
    let mut args = vec!["plan", job_s, "-o", out.as_str(), "--json"];
    if let Some(s) = seed {
        args.extend(["--seed", s]);
    }
    let o = clampwise(&args, None);
    let code = o.status.code().unwrap_or(-1);
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap_or_else(|e| {
        panic!(
            "plan {job_s}: stdout is not JSON ({e}); stderr: {}",
            stderr(&o)
        )
    });
    (dir, code, v)
}

/// The meshes of the job's bodies placed as the layout says (world frame).
fn world_meshes(job_file: &Path, layout: &LayoutDoc) -> Vec<TriMesh> {
    let job = JobDoc::read(job_file).expect("job");
    let dir = job_file.parent().expect("job dir");
    let mpu = job.metres_per_unit();
    let mut out = vec![TriMesh::default(); layout.bodies.len()];
    for (pi, spec) in job.parts.iter().enumerate() {
        let lp = &layout.parts[pi];
        let m = lp.pose.matrix.expect("pose matrix");
        let mut h = Matrix4::zeros();
        for i in 0..4 {
            for j in 0..4 {
                h[(i, j)] = m[i][j];
            }
        }
        let rot = nalgebra::Rotation3::from_matrix(&h.fixed_view::<3, 3>(0, 0).into_owned());
        let part_pose = Isometry3::from_parts(
            Translation3::new(h[(0, 3)], h[(1, 3)], h[(2, 3)]),
            UnitQuaternion::from_rotation_matrix(&rot),
        );
        let src = dir.join(&spec.source);
        let local: Vec<TriMesh> = if layout.space == Space::Planar {
            let poly = clampwise::part::load_profile(&src).expect("profile");
            let t = job.job.thickness.unwrap_or(10.0) * mpu;
            vec![clampwise::part::extrude::extrude(poly.vertices(), t)]
        } else {
            let opts = LoadOptions {
                package_paths: spec
                    .package_path
                    .iter()
                    .map(|(k, v)| (k.clone(), dir.join(v)))
                    .collect(),
                units: (clampwise::part::load::extension(&src) != "urdf")
                    .then_some(LengthUnit::Millimetre),
                ..LoadOptions::default()
            };
            clampwise::part::load(&src, &opts)
                .expect("part")
                .bodies
                .into_iter()
                .map(|b| b.mesh)
                .collect()
        };
        // The job pose of the part is already in the layout's part pose.
        for (k, m) in local.into_iter().enumerate() {
            out[lp.bodies[k]] = m.transformed(&part_pose);
        }
    }
    out
}

/// Re-verifies a written layout from its flat contacts and bodies.
fn reverify(job_file: &Path, layout_file: &Path) -> LayoutDoc {
    let doc = LayoutDoc::read(layout_file).expect("layout.json reads and validates");
    let q = doc.quality.clone().expect("quality");
    let contacts = doc.to_contacts();
    let frames = doc.frames();
    assert_eq!(frames.len(), doc.bodies.len());
    let friction = FrictionOptions {
        cone_points: q.cone_points,
        ..FrictionOptions::default()
    };
    let sys = WrenchSystem::new(doc.space, &contacts, &frames, &friction).expect("wrenches");
    let cl = closure(&sys, &ClosureOptions::default()).expect("closure");
    match doc.status {
        LayoutStatus::Ok => {
            assert!(cl.in_closure, "an ok layout must be in force closure");
            let kind = MeasureKind::from_name(q.measure.name()).expect("measure");
            assert!(q.measure != MeasureName::Nasty && q.measure != MeasureName::Task);
            let r = measure(
                kind,
                &sys,
                &MeasureOptions {
                    model: Some(ForceModel::Sum),
                    tolerance: clampwise::fixture::plan::quality_tolerance(sys.dim),
                    ..MeasureOptions::default()
                },
            )
            .expect("measure");
            assert!(q.value > 0.0);
            assert!(
                (r.bounds.value - q.value).abs() <= 1e-6 * q.value.max(1e-9),
                "recomputed {} vs written {}",
                r.bounds.value,
                q.value
            );
            assert!(q.lower <= q.value * (1.0 + 1e-9) && q.value <= q.upper * (1.0 + 1e-9));
            // Every element contact is in the flat list with the element as source.
            for e in &doc.elements {
                assert!(doc.contacts.iter().any(|c| c.source == e.id), "{}", e.id);
            }
            // Frame-independent figures for every dimension, with consistent bounds.
            let el = doc.ellipsoid.as_ref().expect("ellipsoid figure");
            assert!(el.lower > 0.0 && el.lower <= el.value && el.value <= el.upper * (1.0 + 1e-9));
            assert_eq!(el.reference_points.len(), doc.bodies.len());
            let na = doc.nasty.as_ref().expect("nasty figure");
            assert!(na.lower > 0.0 && na.lower <= na.value && na.value <= na.upper * (1.0 + 1e-9));
            // The locating check is stated, with the wrench-space dimension.
            let loc = doc.locating.as_ref().expect("locating");
            assert_eq!(loc.dimension, sys.dim);
            assert!(loc.rank <= loc.dimension);
            assert_eq!(loc.locators_fix_position, loc.rank == loc.dimension);
            assert_eq!(
                loc.deterministic,
                loc.locators_fix_position && loc.clamps_toward_locators
            );
            // The trade-off curve holds the chosen layout's count, counts ascending.
            assert_eq!(doc.tradeoff_chosen, Some(doc.elements.len()));
            assert!(doc
                .tradeoff
                .iter()
                .any(|t| t.elements == doc.elements.len()));
            assert!(doc
                .tradeoff
                .windows(2)
                .all(|w| w[0].elements < w[1].elements));
            assert!(doc.tradeoff.iter().all(|t| t.quality > 0.0));
        }
        LayoutStatus::Infeasible => {
            assert!(!cl.in_closure || q.value < 1.0);
            // Every body the re-check finds movable has a twist in the document.
            if !cl.in_closure {
                for j in &cl.moving_bodies {
                    assert!(doc.twists.iter().any(|t| t.body == *j), "body {j} moves");
                }
            }
        }
    }
    // Force targets: each element's force within its rating exactly when the target says
    // so, and the utilization is the largest force / rating.
    for ft in &doc.force_targets {
        let mut util: f64 = 0.0;
        for f in &ft.forces {
            assert!(f.force >= -1e-9, "{}: negative force", f.element);
            let e = doc
                .elements
                .iter()
                .find(|e| e.id == f.element)
                .expect("force of a listed element");
            if let (Some(r), Some(u)) = (e.rated_force, f.utilization) {
                assert!((u - f.force / r).abs() <= 1e-9 * (1.0 + u), "{}", f.element);
                util = util.max(u);
            }
        }
        assert!(
            (util - ft.utilization).abs() <= 1e-9 * (1.0 + util),
            "{}",
            ft.load
        );
        if ft.feasible {
            assert!(ft.utilization <= 1.0 + 1e-9, "{}", ft.load);
        }
    }
    // No chosen element overlaps a part.
    let job = JobDoc::read(job_file).expect("job");
    let (_, kd) = job.load_kit(job_file).expect("kit");
    let kit = Kit::from_doc(&kd);
    let world = world_meshes(job_file, &doc);
    let parts = PartSet::new(&world).expect("part set");
    for e in &doc.elements {
        let el = kit.element(&e.kit_entry).expect("kit entry");
        let pose = Isometry3::from_parts(
            Translation3::new(e.position[0], e.position[1], 0.0),
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), e.orientation_deg.to_radians()),
        );
        for s in &el.solids {
            assert_eq!(
                parts.overlaps(&s.offset_by(-ALLOWED_PENETRATION), &pose),
                None,
                "element {} ({}) overlaps a part",
                e.id,
                e.kit_entry
            );
        }
        // Its contacts lie on the part surface it names (within a millimetre of a vertex's
        // bounding box, a cheap sanity check).
        for c in &e.contacts {
            let (lo, hi) = world[c.body].bounding_box().expect("bbox");
            let p = Point3::from(c.point);
            for k in 0..3 {
                assert!(p[k] >= lo[k] - 1e-3 && p[k] <= hi[k] + 1e-3);
            }
        }
    }
    doc
}

fn check_example(name: &str, expect_code: i32) -> LayoutDoc {
    let job = example(name);
    let (dir, code, v) = run_plan(&job, None);
    assert_eq!(code, expect_code, "{name}: {v}");
    let status = if expect_code == 0 { "ok" } else { "infeasible" };
    assert_eq!(v["status"], status, "{name}: {v}");
    for key in [
        "quality",
        "measure",
        "elements",
        "parts",
        "candidates",
        "dropped_interference",
        "outputs",
    ] {
        assert!(v.get(key).is_some(), "{name}: --json lacks {key}");
    }
    for f in ["layout.json", "layout.svg", "layout.usda"] {
        assert!(dir.path().join(f).is_file(), "{name}: {f} not written");
    }
    let doc = reverify(&job, &dir.path().join("layout.json"));
    assert_eq!(v["elements"].as_u64(), Some(doc.elements.len() as u64));
    doc
}

#[test]
fn bracket_plans_and_reverifies() {
    let doc = check_example("bracket", 0);
    assert!(!doc.elements.is_empty());
    assert!(doc.contacts.iter().any(|c| c.source == "table"));
    assert!(doc.force_targets.iter().any(|f| f.load == "face-milling"));
}

#[test]
fn three_part_assembly_plans_with_part_contacts() {
    // Plate + block seated in its pocket + key standing in the block's keyseat, located
    // deterministically (the default): the fixture locates the plate, the pocket and the
    // keyseat the upper parts.
    let doc = check_example("assembly", 0);
    assert_eq!(doc.bodies.len(), 3);
    // Face-to-face contacts: each seat gives its floor (4 corners) and its four walls (4
    // corners each). Pocket: floor z = 10 mm, walls up to the plate top at 15 mm, a
    // 30 x 50 mm rectangle. Keyseat: floor z = 27 mm, walls up to 35 mm, 16 x 16 mm.
    for (pair, floor, top, (a, b)) in [
        ([0, 1], 0.010, 0.015, (0.030, 0.050)),
        ([1, 2], 0.027, 0.035, (0.016, 0.016)),
    ] {
        let cs: Vec<_> = doc
            .part_contacts
            .iter()
            .filter(|c| c.bodies == pair)
            .collect();
        assert_eq!(cs.len(), 20, "{pair:?}: {:?}", doc.part_contacts);
        let floor_cs: Vec<_> = cs.iter().filter(|c| c.normal == [0.0, 0.0, -1.0]).collect();
        assert_eq!(floor_cs.len(), 4, "{pair:?}");
        for c in &floor_cs {
            assert!((c.point[2] - floor).abs() < 1e-9 && c.mu == 0.25);
        }
        let (x0, x1, y0, y1) =
            floor_cs
                .iter()
                .fold((1e9_f64, -1e9_f64, 1e9_f64, -1e9_f64), |m, c| {
                    (
                        m.0.min(c.point[0]),
                        m.1.max(c.point[0]),
                        m.2.min(c.point[1]),
                        m.3.max(c.point[1]),
                    )
                });
        let (dx, dy) = (x1 - x0, y1 - y0);
        assert!(
            (dx.min(dy) - a).abs() < 1e-9 && (dx.max(dy) - b).abs() < 1e-9,
            "{pair:?}: {dx} x {dy}"
        );
        for c in cs.iter().filter(|c| c.normal[2] == 0.0) {
            assert!(
                c.point[2] >= floor - 1e-9 && c.point[2] <= top + 1e-9,
                "{c:?}"
            );
        }
    }
    // Deterministic: full rank in ℝ^18, balanced clamps, frictionless form closure, the
    // plate located 3-2-1 style by the table and its elements.
    let l = doc.locating.as_ref().expect("locating");
    assert!(l.deterministic, "{:?}", l.note);
    assert_eq!((l.rank, l.dimension), (18, 18));
    assert_eq!(l.form_closure, Some(true));
    assert!(l.schemes[0].starts_with("body 0: 4-"), "{:?}", l.schemes);
    // Only the plate is touched from the table's side; a down clamp on the key presses the
    // stack together (nothing else reaches the upper parts' faces).
    for e in &doc.elements {
        for c in &e.contacts {
            assert!(
                c.body == 0 || (c.body == 2 && e.kind == "down-clamp"),
                "{e:?}"
            );
        }
    }
    assert!(doc
        .elements
        .iter()
        .any(|e| e.kind == "down-clamp" && e.contacts.iter().any(|c| c.body == 2)));
    assert!(doc.elements.len() <= 8);
    assert!(doc.twists.is_empty());
    // The parts go in plate, block, key and lift out along +z.
    let loading = doc.loading.as_ref().expect("loading");
    assert!(loading.clear);
    assert_eq!(loading.order, vec![0, 1, 2]);
}

#[test]
fn two_part_max_scale_in_r12_keeps_its_quality() {
    // A block on a plate (the fixture bench's 2-part job) with closure locating: ℝ¹², where
    // MaxScale's questions without a threshold go to the engine capped at
    // `select::SCALE_MAX_FACETS` facets. Measured 0.0857 (the former expanding oracle
    // 0.0853); the engine capped at 400 facets, whose lower bounds are near zero, ended at
    // 0.0407, and at 20,000 facets at 0.0812. The figure is exact in ℝ¹².
    let dir = tempfile::tempdir().expect("temp dir");
    let job_file = super::shapes::plate_and_block_job(
        dir.path(),
        "\n[fixturing]\nlocating = \"closure\"\n\n[outputs]\nfiles = [\"layout.json\"]\n",
    );
    let (out, code, v) = run_plan(&job_file, None);
    assert_eq!(code, 0, "{v}");
    let doc = reverify(&job_file, &out.path().join("layout.json"));
    assert_eq!(doc.bodies.len(), 2);
    assert!(doc.elements.len() <= 6, "{}", doc.elements.len());
    let q = doc.quality.clone().expect("quality");
    assert!(
        q.upper - q.lower <= 1e-9 * q.upper,
        "exact in ℝ¹²: [{}, {}]",
        q.lower,
        q.upper
    );
    assert!(q.value >= 0.08, "quality {} (measured 0.0857)", q.value);
}

#[test]
fn planar_rows_of_blocks_plan_within_the_kit() {
    // Three and four 40 × 30 mm blocks in a row, touching (planar: ℝ⁹ and ℝ¹², the
    // selection's `Split` oracle), held by MaxScale with 10 elements. The unconstrained
    // choice collides or exceeds the kit's counts; excluding the offenders and selecting
    // again had emptied the 4-block pool of closure (infeasible, although the whole pool
    // closes with quality 0.17) and left the 3-block row at 0.135 with 4 elements. The
    // repair fills the conflict-free part of the choice up from the pool: measured 0.2264
    // (6 elements) and 0.0835 (6 elements). With a collision-dropped member no longer
    // using up its entry's count, the 4-block repair alone reached 0.0443; the deeper
    // repair (when the reselection ends without reaching the goal, every conflicting
    // round repaired from other starts; drop-and-refill moves on the repair the placement
    // gives) reaches 0.1046 with 7 elements, and the 3-block row 0.2590. Five blocks (ℝ¹⁵, above `select::HIGH_DIM`: coarse cones, one placement,
    // bounds from the capped engine): [0.0744, 0.0862].
    for (blocks, least, part_mu) in [
        (3usize, 0.25, 0.3),
        (4, 0.1, 0.3),
        (5, 0.07, 0.3),
        (4, 0.0, 0.0),
    ] {
        let dir = tempfile::tempdir().expect("temp dir");
        let mut job = block_row_job_head(dir.path(), blocks);
        job.push_str(&format!(
            "[mechanics]\nunits = \"mm\"\nmu = 0.3\npart_mu = {part_mu:?}\nmeasure = \"ball\"\n\n\
             [goal]\nkind = \"max-scale\"\nelements = 10\nseed = 3\n\n\
             [fixturing]\nlocating = \"closure\"\n\n\
             [outputs]\nfiles = [\"layout.json\"]\n",
        ));
        let job_file = dir.path().join("job.toml");
        std::fs::write(&job_file, job).expect("write job");
        let (out, code, v) = run_plan(&job_file, None);
        if part_mu == 0.0 {
            // Without friction between the blocks the middle ones need elements above and
            // below: the candidates together hold the parts, but the exact search
            // (`select::fitting_closure`) proves that every set of them that does breaks
            // the kit's counts or clearances, and the reason says so.
            assert_eq!(code, 1, "{blocks} frictionless blocks: {v}");
            let doc = reverify(&job_file, &out.path().join("layout.json"));
            let why = doc.reason.clone().unwrap_or_default();
            assert!(
                why.contains("all the candidates of this placement together would hold them")
                    && why.contains("every set of them that does needs elements that collide"),
                "{why}"
            );
            continue;
        }
        assert_eq!(code, 0, "{blocks} blocks: {v}");
        let doc = reverify(&job_file, &out.path().join("layout.json"));
        assert_eq!(doc.bodies.len(), blocks);
        assert!(doc.elements.len() <= 10);
        let q = doc.quality.clone().expect("quality");
        if blocks <= 4 {
            assert!(q.exact, "{blocks} blocks: exact in ℝ^{}", 3 * blocks);
        }
        assert!(q.lower >= least, "{blocks} blocks: quality {}", q.lower);
        // The kit's counts hold.
        let jd = JobDoc::read(&job_file).expect("job");
        let (_, kd) = jd.load_kit(&job_file).expect("kit");
        let kit = Kit::from_doc(&kd);
        for e in &doc.elements {
            let el = kit.element(&e.kit_entry).expect("kit entry");
            let used = doc
                .elements
                .iter()
                .filter(|x| x.kit_entry == e.kit_entry)
                .count();
            assert!(
                el.count == 0 || used <= el.count as usize,
                "{blocks} blocks: {used} × {} of {}",
                e.kit_entry,
                el.count
            );
        }
    }
}

#[test]
fn four_part_assembly_plans_and_reverifies() {
    // A base plate with three blocks standing on it, four STL parts with poses: ℝ^24.
    // Closure locating: the blocks stand inside the plate's outline, where no element of
    // the kit reaches their sides, so only friction holds them (deterministic locating
    // would rightly call this infeasible).
    let dir = tempfile::tempdir().expect("temp dir");
    std::fs::write(
        dir.path().join("plate.stl"),
        box_stl([0.0, 0.0, 0.0], [150.0, 80.0, 10.0]),
    )
    .expect("write");
    std::fs::write(
        dir.path().join("block.stl"),
        box_stl([0.0, 0.0, 0.0], [30.0, 40.0, 20.0]),
    )
    .expect("write");
    let mut job = String::from(
        "format = \"clampwise.job/1\"\nkit = \"system16-metric\"\n\n[job]\nname = \"four\"\n\n\
         [[parts]]\nid = \"plate\"\nsource = \"plate.stl\"\n\n",
    );
    for (i, x) in [10.0, 60.0, 110.0].iter().enumerate() {
        job.push_str(&format!(
            "[[parts]]\nid = \"block{i}\"\nsource = \"block.stl\"\npose = {{ xyz = [{x}, 20.0, 10.0] }}\n\n"
        ));
    }
    job.push_str(
        "[mechanics]\nunits = \"mm\"\nmu = 0.25\npart_mu = 0.25\ncone_points = 4\nmeasure = \"ball-k\"\n\n\
         [goal]\nkind = \"max-scale\"\nelements = 6\nseed = 2\n\n\
         [placement]\nrotation_step = 90.0\ntranslation_samples = 1\n\n\
         [fixturing]\nlocating = \"closure\"\n\n\
         [outputs]\nfiles = [\"layout.json\"]\n",
    );
    let job_file = dir.path().join("job.toml");
    std::fs::write(&job_file, job).expect("write job");
    let (out, code, v) = run_plan(&job_file, None);
    assert_eq!(code, 0, "{v}");
    assert_eq!(v["parts"], 4);
    let doc = reverify(&job_file, &out.path().join("layout.json"));
    assert_eq!(doc.bodies.len(), 4);
    // Each block touches the plate on its 30 x 40 mm footprint: 4 corners each.
    for j in 1..4 {
        let n = doc
            .part_contacts
            .iter()
            .filter(|c| c.bodies == [0, j])
            .count();
        assert_eq!(n, 4, "plate-block{j}");
    }
    assert_eq!(doc.locating.as_ref().map(|l| l.dimension), Some(24));
    // Every block needs holding down: at least one element acts on each block.
    for j in 1..4 {
        assert!(
            doc.contacts
                .iter()
                .any(|c| c.body == j && c.source.starts_with('E')),
            "block{j} has no element: {:?}",
            doc.contacts
        );
    }
}

#[test]
fn planar_profile_plans() {
    let doc = check_example("profile", 0);
    assert_eq!(doc.space, Space::Planar);
    assert!(doc
        .contacts
        .iter()
        .all(|c| c.point[2] == 0.0 && c.normal[2] == 0.0));
}

#[test]
fn round_part_with_pins_only_is_infeasible() {
    let doc = check_example("infeasible", 1);
    assert_eq!(doc.status, LayoutStatus::Infeasible);
    // The reason says what the kit lacks, not just that nothing was selected.
    let reason = doc.reason.as_deref().unwrap_or_default();
    assert!(
        reason.contains("not located deterministically")
            && reason.contains("no clamp of the kit reaches the parts"),
        "{reason}"
    );
    assert!(!doc.twists.is_empty(), "the cylinder can still move");
}

fn folder_files(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .expect("read dir")
        .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

#[test]
fn same_job_and_seed_give_identical_bytes() {
    for name in ["bracket", "profile"] {
        let job = example(name);
        let (a, ca, _) = run_plan(&job, Some("7"));
        let (b, cb, _) = run_plan(&job, Some("7"));
        assert_eq!(ca, cb);
        let files = folder_files(a.path());
        assert_eq!(files, folder_files(b.path()), "{name}: same files");
        assert!(files.iter().any(|f| f == "layout.json"));
        assert!(!files.iter().any(|f| f.contains(".tmp")), "{files:?}");
        for f in &files {
            let x = std::fs::read(a.path().join(f)).expect("first");
            let y = std::fs::read(b.path().join(f)).expect("second");
            assert!(x == y, "{name}: {f} differs between two runs");
        }
        let doc = LayoutDoc::read(&a.path().join("layout.json")).expect("layout");
        for f in &doc.inputs {
            assert!(!f.path.starts_with('/'), "{name}: absolute path {}", f.path);
            let from = f.from_layout.as_deref().expect("path from the layout");
            assert!(!from.starts_with('/'), "{name}: absolute path {from}");
            assert!(
                a.path().join(from).is_file(),
                "{name}: {from} does not resolve from the layout's folder"
            );
        }
    }
}

#[test]
fn the_same_job_named_any_way_records_the_same_bytes() {
    // The profile example in folder `a` and a copy of it in `b` (issue 18: a relative run
    // recorded the kit as a bare file name that did not resolve from the job, a run from
    // the job's own folder an absolute path). Planned by a relative path, by its bare name
    // from its own folder, by an absolute path from `/`, by a `..` path from another
    // folder, and the copy: the same layout.json and report.html, byte for byte.
    let t = tempfile::tempdir().expect("temp dir");
    let src = root().join("examples/profile");
    copy_files(&src, &t.path().join("a"));
    copy_files(&src, &t.path().join("b"));
    std::fs::create_dir_all(t.path().join("elsewhere")).expect("mkdir");
    let abs = t.path().join("a/job.toml");
    let abs = abs.to_str().expect("utf-8");
    let variants: [(&str, PathBuf, &str); 5] = [
        ("relative", t.path().to_path_buf(), "a/job.toml"),
        ("bare name", t.path().join("a"), "job.toml"),
        ("absolute", PathBuf::from("/"), abs),
        (
            "another folder",
            t.path().join("elsewhere"),
            "../a/job.toml",
        ),
        ("a copy", t.path().to_path_buf(), "b/job.toml"),
    ];
    let mut first: Option<(Vec<u8>, Vec<u8>)> = None;
    for (what, cwd, job) in &variants {
        let o = clampwise(&["plan", job], Some(cwd));
        assert_eq!(o.status.code(), Some(0), "{what}: {}", stderr(&o));
        let job = cwd.join(job);
        let out = job.parent().expect("folder").join("out");
        let layout = std::fs::read(out.join("layout.json")).expect("layout");
        let report = std::fs::read(out.join("report.html")).expect("report");
        let doc = LayoutDoc::read(&out.join("layout.json")).expect("layout reads");
        for f in &doc.inputs {
            assert!(
                job.parent().expect("folder").join(&f.path).is_file(),
                "{what}: {} does not resolve from the job's folder",
                f.path
            );
            let from = f.from_layout.as_deref().expect("path from the layout");
            assert!(
                out.join(from).is_file(),
                "{what}: {from} does not resolve from the layout's folder"
            );
        }
        match &first {
            None => first = Some((layout, report)),
            Some((l, r)) => {
                assert!(
                    *l == layout,
                    "{what}: layout.json differs:\n{}",
                    String::from_utf8_lossy(&layout)
                );
                assert!(*r == report, "{what}: report.html differs");
            }
        }
    }
}

#[test]
fn planned_usd_stage_passes_usd_core_validators() {
    let (dir, code, _) = run_plan(&example("bracket"), None);
    assert_eq!(code, 0);
    let path = dir.path().join("layout.usda");
    assert!(path.is_file());
    // Asserts inside; `None` only when usd-core is missing and not required (skipped).
    usd_validate(&path, "assert UsdGeom.GetStageMetersPerUnit(stage) > 0");
}

#[test]
fn bad_job_exits_2() {
    let dir = tempfile::tempdir().expect("temp dir");
    let job = dir.path().join("job.toml");
    std::fs::write(
        &job,
        "format = \"clampwise.job/1\"\nkit = \"no-such-kit\"\n",
    )
    .expect("write");
    let o = clampwise(&["plan", job.to_str().expect("utf-8")], None);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
}

/// A one-box job in `dir` (mm): `size` of the box, `files` the outputs it asks for.
fn box_job(dir: &Path, size: [f64; 3], files: &str) -> PathBuf {
    std::fs::write(dir.join("box.stl"), box_stl([0.0, 0.0, 0.0], size)).expect("write stl");
    let job = format!(
        "format = \"clampwise.job/1\"\nkit = \"system16-metric\"\n\n[job]\nname = \"box\"\n\n\
         [[parts]]\nid = \"box\"\nsource = \"box.stl\"\n\n\
         [mechanics]\nunits = \"mm\"\nmu = 0.2\ncone_points = 4\n\n\
         [goal]\nkind = \"max-scale\"\nelements = 3\nseed = 1\n\n\
         [placement]\nrotation_step = 90.0\ntranslation_samples = 1\n\n\
         [outputs]\nfiles = [{files}]\n"
    );
    let file = dir.join("job.toml");
    std::fs::write(&file, job).expect("write job");
    file
}

#[test]
fn a_part_larger_than_the_table_is_infeasible_with_a_layout_not_an_error() {
    // 1.5 m: the System 16 plate is 1 m square, so no placement fits. A well-formed problem
    // without a solution: exit 1, and layout.json says why.
    let dir = tempfile::tempdir().expect("temp dir");
    let job = box_job(
        dir.path(),
        [1500.0, 1500.0, 20.0],
        "\"layout.json\", \"report.html\"",
    );
    let (out, code, v) = run_plan(&job, None);
    assert_eq!(code, 1, "{v}");
    assert_eq!(v["status"], "infeasible");
    let doc = LayoutDoc::read(&out.path().join("layout.json")).expect("layout");
    let reason = doc.reason.clone().unwrap_or_default();
    assert!(
        reason.contains("no placement of the assembly fits the table"),
        "{reason}"
    );
    assert!(doc.elements.is_empty());
    assert!(out.path().join("report.html").is_file());
}

#[test]
fn a_rerun_into_a_used_folder_leaves_only_its_own_outputs() {
    // A first run writes the drawing and the scene; a second asks only for layout.json:
    // the folder then holds one run's files, and no temporary names.
    let dir = tempfile::tempdir().expect("temp dir");
    let out = dir.path().join("out");
    let job = box_job(
        dir.path(),
        [120.0, 80.0, 40.0],
        "\"layout.json\", \"layout.svg\", \"layout.usda\", \"report.html\"",
    );
    let run = |job: &Path| {
        let o = clampwise(
            &[
                "plan",
                job.to_str().expect("utf-8"),
                "-o",
                out.to_str().expect("utf-8"),
            ],
            None,
        );
        o.status.code()
    };
    assert_eq!(run(&job), Some(0));
    for f in ["layout.json", "layout.svg", "layout.usda", "report.html"] {
        assert!(out.join(f).is_file(), "{f}");
    }
    let job = box_job(dir.path(), [120.0, 80.0, 40.0], "\"layout.json\"");
    assert_eq!(run(&job), Some(0));
    let mut names: Vec<String> = std::fs::read_dir(&out)
        .expect("out")
        .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(names, vec!["layout.json".to_string()]);
    let doc = LayoutDoc::read(&out.join("layout.json")).expect("layout");
    assert_eq!(doc.outputs, vec!["layout.json".to_string()]);
}

/// Two boxes stacked in one URDF (issue 18: `plan` once panicked in the measure engine on
/// such a stack for seeds 0 and 1). With a fixed and a revolute joint, every seed 0–9: the
/// plan finishes and reports a layout. Closure locating: the engine in ℝ^12 is what is
/// under test, and a flush stack of equal cubes needs a locator per body on each datum face.
#[test]
fn two_box_urdf_stack_plans() {
    let dir = tempfile::tempdir().expect("temp dir");
    for joint in ["fixed", "revolute"] {
        let extra = if joint == "revolute" {
            r#"<axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/>"#
        } else {
            ""
        };
        let urdf = format!(
            r#"<?xml version="1.0"?>
<robot name="stack">
  <link name="bottom"><collision><origin xyz="0 0 0.025" rpy="0 0 0"/><geometry><box size="0.05 0.05 0.05"/></geometry></collision></link>
  <link name="top"><collision><origin xyz="0 0 0.025" rpy="0 0 0"/><geometry><box size="0.05 0.05 0.05"/></geometry></collision></link>
  <joint name="b2t" type="{joint}"><parent link="bottom"/><child link="top"/><origin xyz="0 0 0.05" rpy="0 0 0"/>{extra}</joint>
</robot>
"#
        );
        std::fs::write(dir.path().join(format!("{joint}.urdf")), urdf).expect("write urdf");
        for seed in 0..10 {
            let job = format!(
                "format = \"clampwise.job/1\"\nkit = \"system16-metric\"\n\n[job]\nname = \"stack\"\n\n\
                 [[parts]]\nid = \"stack\"\nsource = \"{joint}.urdf\"\n\n\
                 [assembly]\ncontacts = \"auto\"\ntolerance = 0.05\n\n\
                 [mechanics]\nunits = \"mm\"\nmu = 0.25\npart_mu = 0.25\ncone_points = 4\nmeasure = \"ball-k\"\n\n\
                 [goal]\nkind = \"min-cover\"\nquality = 0.004\nseed = {seed}\n\n\
                 [placement]\nrotation_step = 90.0\ntranslation_samples = 1\n\n\
                 [fixturing]\nlocating = \"closure\"\n\n\
                 [outputs]\nfiles = [\"layout.json\"]\n"
            );
            let job_file = dir.path().join(format!("{joint}{seed}.toml"));
            std::fs::write(&job_file, job).expect("write job");
            let t = std::time::Instant::now();
            let (_out, code, v) = run_plan(&job_file, None);
            eprintln!(
                "two-box stack, {joint} joint, seed {seed}: {:?}",
                t.elapsed()
            );
            assert_eq!(code, 0, "{joint} joint, seed {seed}: {v}");
            assert_eq!(v["bodies"], 2, "{v}");
        }
    }
}

#[test]
fn a_max_scale_count_below_what_locating_needs_is_exceeded_with_a_warning() {
    // max-scale with 3 elements on a 120 × 80 × 40 mm box: deterministic locating (the
    // default) takes 2 locators and then the clamps that close them, 5 elements in all
    // (measured); the layout keeps them and its warnings say so. Closure locating plans
    // within the 3.
    let dir = tempfile::tempdir().expect("temp dir");
    let job = box_job(dir.path(), [120.0, 80.0, 40.0], "\"layout.json\"");
    let (out, code, v) = run_plan(&job, None);
    assert_eq!(code, 0, "{v}");
    let doc = LayoutDoc::read(&out.path().join("layout.json")).expect("layout");
    assert!(doc.locating.as_ref().is_some_and(|l| l.deterministic));
    assert!(doc.elements.len() > 3, "{} elements", doc.elements.len());
    let w = doc
        .warnings
        .iter()
        .find(|w| w.contains("more than [goal] elements = 3"))
        .unwrap_or_else(|| panic!("no warning: {:?}", doc.warnings));
    assert!(
        w.contains(&format!("the layout has {} elements", doc.elements.len())),
        "{w}"
    );
    let mut text = std::fs::read_to_string(&job).expect("job");
    text.push_str("\n[fixturing]\nlocating = \"closure\"\n");
    std::fs::write(&job, text).expect("write job");
    let (out, code, v) = run_plan(&job, None);
    assert_eq!(code, 0, "{v}");
    let doc = LayoutDoc::read(&out.path().join("layout.json")).expect("layout");
    assert!(doc.elements.len() <= 3, "{} elements", doc.elements.len());
    assert!(
        !doc.warnings.iter().any(|w| w.contains("more than [goal]")),
        "{:?}",
        doc.warnings
    );
}

#[test]
fn a_block_on_a_plate_is_not_located_on_any_placement_and_the_reason_says_so() {
    // The 2-part job with deterministic locating (the default): the block stands inside
    // the plate's outline, where no element reaches its sides, so its position along the
    // plate stays free on every placement. The selection walks down the placements past
    // those whose locators cannot reach full rank; the reason names the free body and says
    // that none of the placements searched does better.
    let dir = tempfile::tempdir().expect("temp dir");
    let job =
        super::shapes::plate_and_block_job(dir.path(), "\n[outputs]\nfiles = [\"layout.json\"]\n");
    let (out, code, v) = run_plan(&job, None);
    assert_eq!(code, 1, "{v}");
    let doc = LayoutDoc::read(&out.path().join("layout.json")).expect("layout");
    assert_eq!(doc.status, LayoutStatus::Infeasible);
    let why = doc.reason.clone().unwrap_or_default();
    assert!(
        why.contains("not located deterministically") && why.contains("block stays free along"),
        "{why}"
    );
    assert!(
        why.contains("placements searched do the locator candidates reach rank 12"),
        "{why}"
    );
}
