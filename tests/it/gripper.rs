//! The reactive gripper (issue 6): Thm 5.1.1 on random polygons, the CLI, the gripper
//! program (rs274 acceptance, our simulator agreeing with the direct run), bad programs.

use clampwise::gripper::diameter::DiameterFunction;
use clampwise::gripper::parallel_jaw::{
    default_start, run_algorithm1, Gripper, GripperConfig, RunOptions,
};
use clampwise::part::Polygon;
use nalgebra::Vector2;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::f64::consts::TAU;

/// A random polygon in metres, 15–50 mm across: convex (hull of random points) or
/// non-convex (a star-shaped polygon with random radii).
pub fn random_polygon(rng: &mut ChaCha8Rng, convex: bool) -> Polygon {
    let r = rng.random_range(0.008..0.025);
    if convex {
        loop {
            let pts: Vec<Vector2<f64>> = (0..rng.random_range(4..12))
                .map(|_| {
                    let a = rng.random_range(0.0..TAU);
                    let s = rng.random_range(0.3..1.0) * r;
                    Vector2::new(s * a.cos(), s * a.sin())
                })
                .collect();
            let h = clampwise::part::hull::convex_hull(&pts);
            if h.len() >= 3 {
                if let Ok(p) = Polygon::new(h) {
                    return p;
                }
            }
        }
    }
    loop {
        let k = rng.random_range(5..14);
        let mut angles: Vec<f64> = (0..k).map(|_| rng.random_range(0.0..TAU)).collect();
        angles.sort_by(f64::total_cmp);
        let pts: Vec<Vector2<f64>> = angles
            .iter()
            .map(|&a| {
                let s = rng.random_range(0.4..1.0) * r;
                Vector2::new(s * a.cos() + 0.003, s * a.sin() - 0.002)
            })
            .collect();
        if let Ok(p) = Polygon::new(pts) {
            if p.area() > 1e-6 {
                return p;
            }
        }
    }
}

/// The valley found by the idealised tracker at height h, or None when the prediction is
/// marginal (changes between h·0.85 and h·1.15, or the tracker never stops).
fn predicted_minimum(d: &DiameterFunction, theta0: f64, dir: f64, h: f64) -> Option<f64> {
    let w = d.walk(theta0, dir, h);
    w.stop?;
    for f in [0.85, 1.15] {
        let v = d.walk(theta0, dir, h * f);
        v.stop?;
        if (v.minimum - w.minimum).abs() > 1e-9 {
            return None;
        }
    }
    Some(w.minimum)
}

#[test]
fn theorem_5_1_1_on_random_polygons() {
    let mut rng = ChaCha8Rng::seed_from_u64(511);
    let cfg = GripperConfig::default();
    let h = cfg.d12();
    let tol_d = 0.1 * h + 4.0 * cfg.linear_step;
    let (mut checked, mut marginal) = (0, 0);
    let mut failures = Vec::new();
    for i in 0..240 {
        let convex = i % 2 == 0;
        let part = random_polygon(&mut rng, convex);
        let theta0_deg: f64 = rng.random_range(0.0..360.0);
        let dir = if rng.random_bool(0.5) { 1.0 } else { -1.0 };
        let mm: Vec<Vector2<f64>> = part.vertices().iter().map(|v| v * 1000.0).collect();
        let d = DiameterFunction::new(&mm).expect("polygon has area");
        let theta0 = theta0_deg.to_radians();
        let Some(star) = predicted_minimum(&d, theta0, dir, h) else {
            marginal += 1;
            continue;
        };
        let start = default_start(&part, 1000.0, &cfg, theta0_deg);
        let mut g = Gripper::new(&part, 1000.0, cfg.clone(), start);
        let opts = RunOptions {
            direction: dir,
            ..RunOptions::default()
        };
        let run = run_algorithm1(&mut g, &opts);
        checked += 1;
        let tf = run.final_pose.c.to_radians();
        let (lo, hi) = d.valley(star, h + tol_d);
        let slack = 1e-6;
        let ok = run.stopped()
            && tf >= lo - slack
            && tf <= hi + slack
            && d.eval(tf) <= d.eval(star) + h + tol_d;
        if !ok {
            failures.push(format!(
                "polygon {i} (convex {convex}) θ0 {theta0_deg:.3}° dir {dir}: ending {:?}, final {:.3}°, valley [{:.3}°, {:.3}°] around {:.3}°, d(final) {:.4} vs d* {:.4} + h {h}",
                run.ending,
                run.final_pose.c,
                lo.to_degrees(),
                hi.to_degrees(),
                star.to_degrees(),
                d.eval(tf),
                d.eval(star)
            ));
        }
    }
    eprintln!("Thm 5.1.1: {checked} runs checked, {marginal} marginal predictions skipped");
    assert!(
        checked >= 200,
        "only {checked} non-marginal cases ({marginal} marginal)"
    );
    assert!(
        failures.is_empty(),
        "{} of {checked} failed:\n{}",
        failures.len(),
        failures.join("\n")
    );
}

use crate::common::{clampwise, have_external, stderr, stdout};
use clampwise::gripper::interp::{parse_trace, run_program, Program};
use clampwise::gripper::parallel_jaw::{home, simulate_direct, trace_csv, Pose};
use clampwise::gripper::program::{write_program, IoMap, PlaceTarget, ProgramSettings};
use std::path::Path;

/// Direct trace and final pose, whether the direct run stopped, program trace and final pose.
type BothRuns = (Vec<Vec<f64>>, Pose, bool, Vec<Vec<f64>>, Option<Pose>);

/// Runs the direct simulation and the emitted program on the simulator; returns both
/// traces (numeric rows) and final poses.
fn direct_and_program(
    part: &Polygon,
    cfg: &GripperConfig,
    start: Pose,
    opts: &RunOptions,
) -> BothRuns {
    let run = simulate_direct(part, 1000.0, cfg.clone(), start, opts);
    let place = PlaceTarget {
        x: 0.2,
        y: 0.1,
        orientation_deg: 90.0,
        z: 0.02,
    };
    let text = write_program(
        cfg,
        start,
        opts,
        &ProgramSettings::default(),
        1000.0,
        Some(&place),
    )
    .expect("program");
    let prog = Program::parse("program.ngc", &text).expect("parse");
    let mut g = Gripper::new(part, 1000.0, cfg.clone(), home(cfg));
    let out = run_program(&prog, &mut g, &IoMap::default(), (0.0, 0.0)).expect("run");
    (
        parse_trace(&trace_csv(&run.transitions)),
        run.final_pose,
        run.stopped(),
        parse_trace(&out.log.join("\n")),
        out.grasp,
    )
}

fn assert_traces_agree(a: &[Vec<f64>], b: &[Vec<f64>], what: &str) {
    assert_eq!(
        a.len(),
        b.len(),
        "{what}: {} vs {} transitions",
        a.len(),
        b.len()
    );
    for (i, (ra, rb)) in a.iter().zip(b).enumerate() {
        assert_eq!(ra.len(), 6, "{what}: row {i}");
        assert_eq!(ra.len(), rb.len(), "{what}: row {i}");
        for (x, y) in ra.iter().zip(rb) {
            assert!(
                (x - y).abs() <= 1.5e-6,
                "{what}: transition {i}: {ra:?} vs {rb:?}"
            );
        }
    }
}

#[test]
fn simulated_program_agrees_with_direct_run_on_random_polygons() {
    let mut rng = ChaCha8Rng::seed_from_u64(66);
    let cfg = GripperConfig::default();
    for i in 0..24 {
        let part = random_polygon(&mut rng, i % 3 != 0);
        let theta0: f64 = rng.random_range(-180.0..180.0);
        let opts = RunOptions {
            direction: if i % 2 == 0 { -1.0 } else { 1.0 },
            ..RunOptions::default()
        };
        let mut start = default_start(&part, 1000.0, &cfg, theta0);
        start.x += rng.random_range(-3.0..3.0);
        start.y += rng.random_range(-3.0..3.0);
        let (ta, fa, stopped, tb, grasp) = direct_and_program(&part, &cfg, start, &opts);
        let what = format!("polygon {i}");
        assert_traces_agree(&ta, &tb, &what);
        assert_eq!(stopped, grasp.is_some(), "{what}");
        let g = grasp.expect("the program grasped");
        assert!(
            (g.c - fa.c).abs() < 1e-9 && (g.w - fa.w).abs() < 1e-9,
            "{what}: {g:?} vs {fa:?}"
        );
    }
}

#[test]
fn simulated_program_agrees_with_direct_run_under_noise() {
    let mut rng = ChaCha8Rng::seed_from_u64(67);
    for (i, virtual_beams) in [(0, false), (1, true), (2, false)] {
        let cfg = GripperConfig {
            noise: 0.02,
            hysteresis: 0.04,
            samples: 4,
            virtual_beams,
            seed: 9 + i,
            ..GripperConfig::default()
        };
        let part = random_polygon(&mut rng, true);
        let start = default_start(&part, 1000.0, &cfg, 10.0 * i as f64);
        let (ta, fa, _, tb, grasp) = direct_and_program(&part, &cfg, start, &RunOptions::default());
        assert_traces_agree(&ta, &tb, &format!("noisy run {i}"));
        if let Some(g) = grasp {
            assert!((g.c - fa.c).abs() < 1e-9 && (g.w - fa.w).abs() < 1e-9);
        }
    }
}

fn write_polygon(dir: &Path, name: &str, vs: &[[f64; 2]]) -> String {
    let p = dir.join(name);
    let doc = serde_json::json!({"format": "clampwise.polygon/1", "units": "mm", "vertices": vs});
    std::fs::write(&p, doc.to_string()).unwrap();
    p.display().to_string()
}

const PENTAGON: [[f64; 2]; 5] = [[0., 0.], [40., 0.], [50., 15.], [30., 30.], [5., 25.]];

#[test]
fn reactive_cli_json_trace_svg_and_simulate_agree() {
    let dir = tempfile::tempdir().unwrap();
    let part = write_polygon(dir.path(), "pentagon.json", &PENTAGON);
    let d = dir.path();
    let out = clampwise(
        &[
            "reactive",
            &part,
            "--theta0",
            "30",
            "--json",
            "--trace",
            "direct.csv",
            "--svg",
            "run.svg",
            "--emit",
            "program.ngc",
        ],
        Some(d),
    );
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let v: serde_json::Value = serde_json::from_str(&stdout(&out)).unwrap();
    for k in [
        "final_orientation_deg",
        "final_width",
        "transitions",
        "reversed",
        "stopped",
    ] {
        assert!(v.get(k).is_some(), "missing {k}: {v}");
    }
    assert_eq!(v["stopped"], true);
    assert_eq!(v["predicted"]["final_in_valley"], true);
    // The pentagon's narrowest width is 30 mm across the edge y = 0 ... 30 (θ = 90°/270°).
    let fo = v["final_orientation_deg"].as_f64().unwrap();
    assert!(
        (fo - 270.0).abs() < 15.0 || (fo - 90.0).abs() < 15.0,
        "{fo}"
    );
    let svg = std::fs::read_to_string(d.join("run.svg")).unwrap();
    assert!(svg.starts_with("<svg") && svg.contains("stroke-dasharray"));
    let sim = clampwise(
        &[
            "simulate",
            "program.ngc",
            "--part",
            &part,
            "--json",
            "--trace",
            "sim.csv",
        ],
        Some(d),
    );
    assert_eq!(sim.status.code(), Some(0), "{}", stderr(&sim));
    let s: serde_json::Value = serde_json::from_str(&stdout(&sim)).unwrap();
    assert_eq!(s["final_orientation_deg"], v["final_orientation_deg"]);
    assert_eq!(s["transitions"], v["transitions"]);
    assert_eq!(s["reversed"], v["reversed"]);
    assert!((s["final_width"].as_f64().unwrap() - v["final_width"].as_f64().unwrap()).abs() < 1e-9);
    let a = parse_trace(&std::fs::read_to_string(d.join("direct.csv")).unwrap());
    let b = parse_trace(&std::fs::read_to_string(d.join("sim.csv")).unwrap());
    assert!(a.len() > 10);
    assert_traces_agree(&a, &b, "pentagon");
    // Same input, same bytes.
    let again = clampwise(&["reactive", &part, "--theta0", "30", "--json"], Some(d));
    assert_eq!(stdout(&again), stdout(&out));
}

#[test]
fn reactive_without_a_part_between_the_jaws_has_no_solution() {
    let dir = tempfile::tempdir().unwrap();
    let part = write_polygon(dir.path(), "p.json", &PENTAGON);
    let out = clampwise(
        &["reactive", &part, "--offset", "200,0", "--json"],
        Some(dir.path()),
    );
    assert_eq!(out.status.code(), Some(1), "{}", stderr(&out));
    let v: serde_json::Value = serde_json::from_str(&stdout(&out)).unwrap();
    assert_eq!(v["stopped"], false);
    assert_eq!(v["ending"], "no_part");
}

fn rs274_available() -> bool {
    std::process::Command::new("rs274")
        .arg("-h")
        .stdin(std::process::Stdio::null())
        .output()
        .is_ok()
}

#[test]
fn rs274_accepts_the_emitted_program() {
    if !have_external("rs274 (apt-get install linuxcnc-uspace)", rs274_available()) {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let part = write_polygon(d, "p.json", &PENTAGON);
    let out = clampwise(
        &["reactive", &part, "--emit", "program.ngc", "--json"],
        Some(d),
    );
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    // With a placement target too (the planner's call).
    let cfg = GripperConfig::default();
    let poly = clampwise::part::load_profile(&d.join("p.json")).unwrap();
    let start = default_start(&poly, 1000.0, &cfg, 45.0);
    let place = PlaceTarget {
        x: 0.15,
        y: 0.075,
        orientation_deg: -30.0,
        z: 0.012,
    };
    let text = write_program(
        &cfg,
        start,
        &RunOptions::default(),
        &ProgramSettings::default(),
        1000.0,
        Some(&place),
    )
    .unwrap();
    std::fs::write(d.join("placed.ngc"), text).unwrap();
    for name in ["program.ngc", "placed.ngc"] {
        let r = std::process::Command::new("rs274")
            .arg("-g")
            .arg(name)
            .arg("out.canon")
            .current_dir(d)
            .stdin(std::process::Stdio::null())
            .output()
            .expect("run rs274");
        let canon = std::fs::read_to_string(d.join("out.canon")).unwrap_or_default();
        let all = format!(
            "{}{}",
            String::from_utf8_lossy(&r.stdout),
            String::from_utf8_lossy(&r.stderr)
        );
        assert_eq!(
            r.status.code(),
            Some(0),
            "{name}: rs274 said {all}\n{canon}"
        );
        assert!(
            !all.to_lowercase().contains("error") && !canon.contains("ERROR"),
            "{name}: {all}"
        );
        for call in [
            "STRAIGHT_TRAVERSE",
            "STRAIGHT_PROBE",
            "SET_AUX_OUTPUT_BIT",
            "LOGOPEN(",
            "LOG(",
            "LOGCLOSE(",
            "SELECT_PLANE(CANON_PLANE_XY)",
            "USE_LENGTH_UNITS(CANON_UNITS_MM)",
            "PROGRAM_END",
        ] {
            assert!(canon.contains(call), "{name}: no {call} in\n{canon}");
        }
    }
}

#[test]
fn bad_programs_give_line_and_column() {
    let dir = tempfile::tempdir().unwrap();
    let part = write_polygon(dir.path(), "p.json", &PENTAGON);
    let data = crate::common::root().join("tests/data/programs");
    for (file, place, words) in [
        (
            "unknown_word.ngc",
            "line 5, column 8",
            "unsupported word `U`",
        ),
        ("unbalanced.ngc", "line 4, column 1", "never closed"),
        ("missing_parameter.ngc", "line 4, column 6", "#<start_x>"),
        ("mismatched_endif.ngc", "line 4, column 1", "does not match"),
        ("user_mcode.ngc", "line 2, column 1", "M101"),
    ] {
        let path = data.join(file);
        let out = clampwise(
            &["simulate", path.to_str().unwrap(), "--part", &part],
            Some(dir.path()),
        );
        assert_eq!(out.status.code(), Some(2), "{file}: {}", stderr(&out));
        let e = stderr(&out);
        assert!(
            e.contains(file) && e.contains(place) && e.contains(words),
            "{file}: {e}"
        );
    }
}

use clampwise::gripper::three_finger::{run_three_finger, Convex};
use clampwise::gripper::two_finger::run_two_finger;

#[test]
fn three_finger_runs_end_in_klee_condition_with_decreasing_area() {
    let mut rng = ChaCha8Rng::seed_from_u64(521);
    for i in 0..60 {
        let part = random_polygon(&mut rng, true);
        let mm: Vec<Vector2<f64>> = part.vertices().iter().map(|v| v * 1000.0).collect();
        let poly = Convex::new(&mm).unwrap();
        let centre = part.centroid() * 1000.0;
        let gamma = rng.random_range(0.0..TAU);
        let r = run_three_finger(&poly, centre, gamma).expect("enclosing triangle");
        assert!(r.converged, "polygon {i}: ratios {:?}", r.ratios);
        // Klee: every side's midpoint touches the part.
        let scale = (r.triangle[1] - r.triangle[0]).norm();
        for k in 0..3 {
            let m = (r.triangle[k] + r.triangle[(k + 2) % 3]) * 0.5;
            let d = poly.boundary_distance(m);
            assert!(
                d < 1e-3 * scale,
                "polygon {i} side {k}: midpoint {d} mm from the boundary"
            );
        }
        // The triangle encloses the part.
        for v in &poly.v {
            for k in 0..3 {
                let a = r.triangle[(k + 2) % 3];
                let b = r.triangle[k];
                assert!(
                    (b - a).perp(&(v - a)) >= -1e-9 * scale * scale,
                    "polygon {i}: vertex outside"
                );
            }
        }
        for w in r.steps.windows(2) {
            assert!(
                w[1].area < w[0].area,
                "polygon {i}: area rose {} -> {}",
                w[0].area,
                w[1].area
            );
        }
    }
}

#[test]
fn two_finger_runs_end_on_a_double_normal() {
    let mut rng = ChaCha8Rng::seed_from_u64(524);
    for i in 0..60 {
        let part = random_polygon(&mut rng, true);
        let mm: Vec<Vector2<f64>> = part.vertices().iter().map(|v| v * 1000.0).collect();
        let poly = Convex::new(&mm).unwrap();
        let centre = part.centroid() * 1000.0;
        let r = run_two_finger(&poly, centre, rng.random_range(0.0..TAU)).expect("grasp");
        // Both normals on the line between the fingers: f0's normal cone holds the axis by
        // construction; the axis is along it; f1's normal is on it.
        let axis = (r.p0 - r.p1).normalize();
        let n0 = Vector2::new(r.alpha.cos(), r.alpha.sin());
        assert!(
            (axis - n0).norm() < 1e-9,
            "polygon {i}: axis {axis:?} vs normal {n0:?}"
        );
        assert!(
            r.f1_misalignment < 1e-6,
            "polygon {i}: f1 off by {}",
            r.f1_misalignment
        );
        assert!(poly.boundary_distance(r.p0) < 1e-9 && poly.boundary_distance(r.p1) < 1e-6);
    }
}

#[test]
fn reactive_cli_three_and_two_fingers() {
    let dir = tempfile::tempdir().unwrap();
    let part = write_polygon(dir.path(), "p.json", &PENTAGON);
    for (g, key) in [("three-finger", "converged"), ("two-finger", "distance_mm")] {
        let out = clampwise(
            &["reactive", &part, "--gripper", g, "--json"],
            Some(dir.path()),
        );
        assert_eq!(out.status.code(), Some(0), "{g}: {}", stderr(&out));
        let v: serde_json::Value = serde_json::from_str(&stdout(&out)).unwrap();
        assert!(v.get(key).is_some(), "{g}: {v}");
    }
}

// ---- The program `plan` writes (issue 6: the planner's gripper program) ----

/// A job with a `[gripper]` planned into a temporary folder: the folder, the job's folder,
/// `layout.json`, and the simulate options from the program's "Check" comment.
struct Planned {
    out: tempfile::TempDir,
    job_dir: std::path::PathBuf,
    layout: serde_json::Value,
    check: Vec<String>,
}

/// Plans `job` (a path) into a temporary folder; asserts exit 0 and that program.ngc is
/// written and listed in the layout.
fn plan_job(job: &Path) -> Planned {
    let out = tempfile::tempdir().unwrap();
    let o = clampwise(
        &[
            "plan",
            job.to_str().unwrap(),
            "-o",
            out.path().to_str().unwrap(),
        ],
        None,
    );
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}: {}",
        job.display(),
        stderr(&o)
    );
    let program = std::fs::read_to_string(out.path().join("program.ngc")).expect("program.ngc");
    let layout: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.path().join("layout.json")).unwrap())
            .unwrap();
    assert!(
        layout["outputs"]
            .as_array()
            .unwrap()
            .iter()
            .any(|f| f == "program.ngc"),
        "{}",
        layout["outputs"]
    );
    // The header's "Check:" line: the simulate options that match the job's gripper.
    let check = program
        .lines()
        .find_map(|l| l.strip_prefix("(Check: clampwise simulate program.ngc "))
        .expect("a Check comment")
        .trim_end_matches(')')
        .split_whitespace()
        .map(str::to_string)
        .collect();
    Planned {
        out,
        job_dir: job.parent().unwrap().to_path_buf(),
        layout,
        check,
    }
}

/// The simulate arguments of the Check line with the part path made absolute.
fn simulate_args(p: &Planned) -> Vec<String> {
    let mut args = vec!["simulate".to_string(), "program.ngc".to_string()];
    let mut it = p.check.iter();
    while let Some(a) = it.next() {
        args.push(a.clone());
        if a == "--part" {
            let part = it.next().expect("part path");
            args.push(p.job_dir.join(part).display().to_string());
        }
    }
    args
}

fn example_jobs() -> Vec<std::path::PathBuf> {
    let root = crate::common::root();
    ["bracket", "profile"]
        .iter()
        .map(|e| root.join("examples").join(e).join("job.toml"))
        .collect()
}

/// The profile example with the part turned 30° in the job, so that the planned pose has
/// a yaw and the placement turns the part.
fn turned_profile_job(dir: &Path) -> std::path::PathBuf {
    let src = crate::common::root().join("examples/profile");
    for f in ["profile.dxf", "profile.json"] {
        std::fs::copy(src.join(f), dir.join(f)).unwrap();
    }
    let text = std::fs::read_to_string(src.join("job.toml")).unwrap();
    let text = text.replace("rpy = [0.0, 0.0, 0.0]", "rpy = [0.0, 0.0, 30.0]");
    assert!(text.contains("rpy = [0.0, 0.0, 30.0]"));
    let job = dir.join("job.toml");
    std::fs::write(&job, text).unwrap();
    job
}

fn num_of(v: &serde_json::Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

/// Angle difference in degrees, in (−180, 180].
fn angle_diff(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(360.0);
    if d > 180.0 {
        d - 360.0
    } else {
        d
    }
}

#[test]
fn plan_writes_a_program_that_rs274_accepts() {
    if !have_external("rs274 (apt-get install linuxcnc-uspace)", rs274_available()) {
        return;
    }
    for job in example_jobs() {
        let p = plan_job(&job);
        let d = p.out.path();
        let r = std::process::Command::new("rs274")
            .args(["-g", "program.ngc", "out.canon"])
            .current_dir(d)
            .stdin(std::process::Stdio::null())
            .output()
            .expect("run rs274");
        let canon = std::fs::read_to_string(d.join("out.canon")).unwrap_or_default();
        let said = format!(
            "{}{}",
            String::from_utf8_lossy(&r.stdout),
            String::from_utf8_lossy(&r.stderr)
        );
        assert_eq!(
            r.status.code(),
            Some(0),
            "{}: rs274 said {said}\n{canon}",
            job.display()
        );
        assert!(!canon.contains("ERROR"), "{}: {canon}", job.display());
        for call in [
            "STRAIGHT_TRAVERSE",
            "STRAIGHT_PROBE",
            "SET_AUX_OUTPUT_BIT",
            "LOG(",
        ] {
            assert!(
                canon.contains(call),
                "{}: no {call} in\n{canon}",
                job.display()
            );
        }
    }
}

/// `simulate` of the planned program against the part file reaches the layout's final
/// orientation and width, its log agrees with the layout's trace transition by
/// transition, and the placement puts the part origin at the layout's pose.
fn check_planned_program(p: &Planned, what: &str) {
    let g = &p.layout["gripper"];
    assert_eq!(g["program"], "program.ngc", "{what}");
    let args = simulate_args(p);
    let mut argv: Vec<&str> = args.iter().map(String::as_str).collect();
    argv.extend(["--json", "--trace", "sim.csv"]);
    let o = clampwise(&argv, Some(p.out.path()));
    assert_eq!(o.status.code(), Some(0), "{what}: {}", stderr(&o));
    let s: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    assert_eq!(s["stopped"], true, "{what}");
    let fo = num_of(&g["final_orientation_deg"]);
    assert!(
        angle_diff(num_of(&s["final_orientation_deg"]), fo).abs() < 1e-6,
        "{what}: simulate {} vs layout {fo}",
        s["final_orientation_deg"]
    );
    assert!(
        (num_of(&s["final_width_mm"]) - 1000.0 * num_of(&g["width"])).abs() < 1e-6,
        "{what}: simulate {} mm vs layout {} m",
        s["final_width_mm"],
        g["width"]
    );
    assert_eq!(s["transitions"], g["transitions"], "{what}");

    // The trace, transition by transition (layout in m, the log in mm).
    let sim = parse_trace(&std::fs::read_to_string(p.out.path().join("sim.csv")).unwrap());
    let rows = g["trace"].as_array().unwrap();
    assert_eq!(sim.len(), rows.len(), "{what}");
    assert_eq!(rows.len() as u64, g["transitions"].as_u64().unwrap());
    assert!(rows.len() > 5, "{what}: only {} transitions", rows.len());
    for (i, (a, r)) in sim.iter().zip(rows).enumerate() {
        let b = [
            (i + 1) as f64,
            1000.0 * num_of(&r["x"]),
            1000.0 * num_of(&r["y"]),
            num_of(&r["orientation_deg"]),
            1000.0 * num_of(&r["width"]),
            num_of(&r["state"]),
        ];
        for (x, y) in a.iter().zip(b) {
            assert!(
                (x - y).abs() <= 1.5e-6,
                "{what}: transition {i}: {a:?} vs {b:?}"
            );
        }
    }

    // Placement: the gripper holds the part at the grasp pose (part frame at the pick
    // site); where it ends, the part origin is at the layout's pose.
    let pick = p
        .check
        .iter()
        .position(|a| a == "--pick")
        .map(|i| {
            let v: Vec<f64> = p.check[i + 1]
                .split(',')
                .map(|x| x.parse().unwrap())
                .collect();
            (v[0], v[1])
        })
        .unwrap_or((0.0, 0.0));
    let grasp = [
        num_of(&s["final_center_mm"][0]),
        num_of(&s["final_center_mm"][1]),
    ];
    let gc = num_of(&s["final_orientation_deg"]);
    let end = &s["end_pose"];
    let (ex, ey, ec) = (
        num_of(&end["x_mm"]) + pick.0,
        num_of(&end["y_mm"]) + pick.1,
        num_of(&end["orientation_deg"]),
    );
    let pose = &p.layout["parts"][0]["pose"];
    let yaw = num_of(&pose["rpy"][2]).to_degrees();
    let turn = ec - gc;
    assert!(
        angle_diff(turn, yaw).abs() < 1e-6,
        "{what}: turned {turn}° vs planned yaw {yaw}°"
    );
    let (sn, cs) = turn.to_radians().sin_cos();
    let ox = ex - (cs * grasp[0] - sn * grasp[1]);
    let oy = ey - (sn * grasp[0] + cs * grasp[1]);
    let (px, py) = (
        1000.0 * num_of(&pose["xyz"][0]),
        1000.0 * num_of(&pose["xyz"][1]),
    );
    assert!(
        (ox - px).abs() < 1e-5 && (oy - py).abs() < 1e-5,
        "{what}: part origin placed at ({ox}, {oy}) mm, planned ({px}, {py}) mm"
    );
    // The program text states the same target.
    let text = std::fs::read_to_string(p.out.path().join("program.ngc")).unwrap();
    let line = text
        .lines()
        .find(|l| l.trim_start().starts_with("G0 X[") && l.contains("#<gx>"))
        .expect("the placement move");
    let x0: f64 = line
        .split("X[")
        .nth(1)
        .unwrap()
        .split(' ')
        .next()
        .unwrap()
        .parse()
        .unwrap();
    let y0: f64 = line
        .split("Y[")
        .nth(1)
        .unwrap()
        .split(' ')
        .next()
        .unwrap()
        .parse()
        .unwrap();
    assert!(
        (x0 - px).abs() < 1e-6 && (y0 - py).abs() < 1e-6,
        "{what}: {line}"
    );
    assert!(
        line.contains(&format!(
            "C[#<gc> + {}]",
            clampwise::gripper::program::num(yaw)
        )) || angle_diff(
            line.split("C[#<gc> + ")
                .nth(1)
                .unwrap()
                .trim_end_matches(']')
                .parse::<f64>()
                .unwrap(),
            yaw
        )
        .abs()
            < 1e-6,
        "{what}: {line}"
    );
}

#[test]
fn planned_programs_simulate_to_the_layout_and_place_the_part_at_its_pose() {
    for job in example_jobs() {
        let p = plan_job(&job);
        check_planned_program(&p, &job.display().to_string());
    }
    // A planned pose with a yaw: the placement turns the part.
    let dir = tempfile::tempdir().unwrap();
    let job = turned_profile_job(dir.path());
    let p = plan_job(&job);
    let yaw = num_of(&p.layout["parts"][0]["pose"]["rpy"][2]).to_degrees();
    assert!(angle_diff(yaw, 0.0).abs() > 1.0, "yaw {yaw}");
    check_planned_program(&p, "turned profile");
}

#[test]
fn planned_gripper_section_matches_the_exact_diameter_function_and_thm_5_1_1() {
    let root = crate::common::root();
    let parts = [
        (
            "bracket",
            clampwise::part::load_profile_or_section(
                &root.join("examples/bracket/bracket.stl"),
                Some(0.03),
            )
            .unwrap(),
        ),
        (
            "profile",
            clampwise::part::load_profile(&root.join("examples/profile/profile.json")).unwrap(),
        ),
    ];
    for ((name, part), job) in parts.iter().zip(example_jobs()) {
        let p = plan_job(&job);
        let g = &p.layout["gripper"];
        let mm: Vec<Vector2<f64>> = part.vertices().iter().map(|v| v * 1000.0).collect();
        let d = DiameterFunction::new(&mm).unwrap();
        let samples = g["diameter"].as_array().unwrap();
        assert_eq!(samples.len(), 360, "{name}");
        for s in samples {
            let (t, v) = (num_of(&s[0]), num_of(&s[1]));
            assert!((0.0..180.0).contains(&t), "{name}: {t}");
            let exact = d.eval(t.to_radians()) / 1000.0;
            assert!((v - exact).abs() < 1e-9, "{name}: d({t}°) {v} vs {exact}");
        }
        let minima: Vec<f64> = d
            .local_minima()
            .iter()
            .filter(|c| c.theta < std::f64::consts::PI)
            .map(|c| c.theta.to_degrees())
            .collect();
        let got: Vec<f64> = g["minima"]
            .as_array()
            .unwrap()
            .iter()
            .map(|m| num_of(&m[0]))
            .collect();
        assert_eq!(minima.len(), got.len(), "{name}: {minima:?} vs {got:?}");
        for (a, b) in minima.iter().zip(&got) {
            assert!((a - b).abs() < 1e-6, "{name}: {minima:?} vs {got:?}");
        }
        assert!(!g["maxima"].as_array().unwrap().is_empty(), "{name}");
        // Thm 5.1.1: the search from θ0 stops in the valley of height D12 it predicts.
        let h = 1.6; // D12 of the examples' 0.8 mm beam spacing
        let tol = 0.1 * h + 4.0 * 0.8 / 20.0;
        let theta0 = num_of(&g["theta0_deg"]).to_radians();
        let dir = if g["direction"] == "ccw" { 1.0 } else { -1.0 };
        let walk = d.walk(theta0, dir, h);
        assert!(walk.stop.is_some(), "{name}");
        let (lo, hi) = d.valley(walk.minimum, h + tol);
        let f = num_of(&g["final_orientation_deg"]);
        let inside = (-3..=3).any(|k| {
            let t = (f + 180.0 * k as f64).to_radians();
            t >= lo - 1e-6 && t <= hi + 1e-6
        });
        assert!(
            inside,
            "{name}: final {f}° outside the valley [{}, {}]°",
            lo.to_degrees(),
            hi.to_degrees()
        );
        let v = g["valley_deg"].as_array().unwrap();
        assert!(num_of(&v[0]) < num_of(&v[1]), "{name}: {v:?}");
        assert!(
            num_of(&v[0]) - 1.0 < f && f < num_of(&v[1]) + 1.0,
            "{name}: valley {v:?} is not next to the final orientation {f}"
        );
    }
}

/// The bracket example with `gripper_lines` in place of its `[gripper]` section, in `dir`.
fn bracket_job_with(dir: &Path, gripper_lines: &str) -> std::path::PathBuf {
    let src = crate::common::root().join("examples/bracket");
    std::fs::copy(src.join("bracket.stl"), dir.join("bracket.stl")).unwrap();
    let text = std::fs::read_to_string(src.join("job.toml")).unwrap();
    let start = text.find("[gripper]").unwrap();
    let end = text.find("[outputs]").unwrap();
    let text = format!(
        "{}[gripper]\n{gripper_lines}\n\n{}",
        &text[..start],
        &text[end..]
    );
    let job = dir.join("job.toml");
    std::fs::write(&job, text).unwrap();
    job
}

#[test]
fn bad_gripper_settings_name_the_job_and_the_field() {
    let dir = tempfile::tempdir().unwrap();
    for (lines, place, words) in [
        ("jaw_max_width = 20.0", "gripper.jaw_max_width", "at least"),
        ("jaw_height = 500.0", "gripper.jaw_height", "spans"),
        (
            "safe_height = 35.0",
            "gripper.safe_height",
            "top of the part",
        ),
        ("io = { bogus = 1 }", "gripper.io.bogus", "unknown signal"),
        ("io = { a1 = 0 }", "gripper.io.a1", "also used"),
        ("part = \"nope\"", "gripper.part", ""),
    ] {
        let job = bracket_job_with(dir.path(), lines);
        let out = dir.path().join("out");
        let o = clampwise(
            &["plan", job.to_str().unwrap(), "-o", out.to_str().unwrap()],
            None,
        );
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{lines}: {e}");
        assert!(
            e.contains("job.toml") && e.contains(place) && e.contains(words),
            "{lines}: {e}"
        );
        assert!(!out.join("program.ngc").exists(), "{lines}");
    }
    // A good setting in another unit: the same gripper in metres.
    let job = bracket_job_with(
        dir.path(),
        "jaw_height = 30.0\nbeam_spacing = 0.8\ntheta0 = 20.0",
    );
    let mm = plan_job(&job);
    let text = std::fs::read_to_string(&job)
        .unwrap()
        .replace("units = \"mm\"", "units = \"m\"")
        .replace("jaw_height = 30.0", "jaw_height = 0.03")
        .replace("beam_spacing = 0.8", "beam_spacing = 0.0008")
        .replace("point = [20.0, 25.0, 10.0]", "point = [0.02, 0.025, 0.01]");
    let text = text.replace(
        "source = \"bracket.stl\"",
        "source = \"bracket.stl\"\nunits = \"mm\"",
    );
    std::fs::write(&job, text).unwrap();
    let m = plan_job(&job);
    for k in ["final_orientation_deg", "width", "transitions"] {
        assert_eq!(mm.layout["gripper"][k], m.layout["gripper"][k], "{k}");
    }
}

#[test]
fn an_infeasible_plan_writes_no_program() {
    let dir = tempfile::tempdir().unwrap();
    let src = crate::common::root().join("examples/infeasible");
    std::fs::copy(src.join("cylinder.stl"), dir.path().join("cylinder.stl")).unwrap();
    let text = std::fs::read_to_string(src.join("job.toml")).unwrap();
    let text = text.replace(
        "[goal]",
        "[gripper]\n\n[outputs]\nfiles = [\"layout.json\", \"program.ngc\"]\n\n[goal]",
    );
    std::fs::write(dir.path().join("job.toml"), text).unwrap();
    let out = dir.path().join("out");
    let o = clampwise(
        &["plan", "job.toml", "-o", out.to_str().unwrap()],
        Some(dir.path()),
    );
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(!out.join("program.ngc").exists());
    let layout: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("layout.json")).unwrap()).unwrap();
    assert!(layout.get("gripper").is_none());
    assert!(
        layout["warnings"]
            .as_array()
            .unwrap()
            .iter()
            .any(|w| w.as_str().unwrap_or("").contains("program.ngc")),
        "{}",
        layout["warnings"]
    );
}

#[test]
fn programs_with_a_pick_site_agree_with_their_direct_run_and_place_the_part() {
    use clampwise::gripper::program::{gripper_program, PickSite};
    let mut rng = ChaCha8Rng::seed_from_u64(606);
    let cfg = GripperConfig::default();
    for i in 0..12 {
        let part = random_polygon(&mut rng, i % 3 != 0);
        let pick = PickSite {
            x: rng.random_range(-300.0..300.0),
            y: rng.random_range(-300.0..300.0),
            z: rng.random_range(0.0..20.0),
        };
        let place = PlaceTarget {
            x: rng.random_range(0.1..0.6),
            y: rng.random_range(0.1..0.6),
            orientation_deg: rng.random_range(-180.0..180.0),
            z: pick.z / 1000.0,
        };
        let settings = ProgramSettings {
            pick,
            ..ProgramSettings::default()
        };
        let theta0 = rng.random_range(0.0..360.0);
        let dir = if i % 2 == 0 { 1.0 } else { -1.0 };
        let gp = gripper_program(&part, 1000.0, &cfg, theta0, dir, &settings, Some(&place))
            .expect("program");
        let prog = Program::parse("program.ngc", &gp.text).expect("parse");
        let mut g = Gripper::placed(
            &part,
            1000.0,
            Vector2::new(pick.x, pick.y),
            cfg.clone(),
            home(&cfg),
        );
        let out = run_program(&prog, &mut g, &IoMap::default(), (0.0, 0.0)).expect("run");
        let what = format!("polygon {i}");
        assert_traces_agree(
            &parse_trace(&trace_csv(&gp.run.transitions)),
            &parse_trace(&out.log.join("\n")),
            &what,
        );
        assert!(gp.run.stopped(), "{what}: {:?}", gp.run.ending);
        let held = out.grasp.expect("grasped");
        let fp = gp.run.final_pose;
        assert!(
            (held.c - fp.c).abs() < 1e-9 && (held.w - fp.w).abs() < 1e-9,
            "{what}: {held:?} vs {fp:?}"
        );
        // Where the program ends, the part origin is at the target, turned by its yaw.
        let end = out.final_pose;
        let turn = end.c - held.c;
        assert!((turn - place.orientation_deg).abs() < 1e-9, "{what}");
        let (gx, gy) = (held.x - pick.x, held.y - pick.y);
        let (s, c) = turn.to_radians().sin_cos();
        let ox = end.x - (c * gx - s * gy);
        let oy = end.y - (s * gx + c * gy);
        assert!(
            (ox - 1000.0 * place.x).abs() < 1e-6 && (oy - 1000.0 * place.y).abs() < 1e-6,
            "{what}: origin at ({ox}, {oy}) vs {place:?}"
        );
        assert!((out.final_z - settings.safe_z).abs() < 1e-9, "{what}");
    }
}
