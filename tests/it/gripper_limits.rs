//! Issue 17: the program carries its gripper (a header `simulate` reads and checks flags
//! against), refusals instead of nonsense (each within a second), and the step budget.

use crate::common::{clampwise, stderr, stdout};
use crate::gripper::random_polygon;
use clampwise::gripper::feasibility::step_budget;
use clampwise::gripper::interp::Program;
use clampwise::gripper::parallel_jaw::{
    default_start, run_algorithm1, Ending, Gripper, GripperConfig, RunOptions,
};
use clampwise::gripper::program::{write_program, GripperHeader, ProgramSettings};
use nalgebra::Vector2;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::path::Path;
use std::time::{Duration, Instant};

/// The longest any refusal may take (the issue: "at once").
const AT_ONCE: Duration = Duration::from_secs(1);

fn polygon_file(dir: &Path, name: &str, units: &str, vs: &[[f64; 2]]) -> String {
    let p = dir.join(name);
    let doc = serde_json::json!({"format": "clampwise.polygon/1", "units": units, "vertices": vs});
    std::fs::write(&p, doc.to_string()).unwrap();
    p.display().to_string()
}

fn square(s: f64) -> Vec<[f64; 2]> {
    vec![[0.0, 0.0], [s, 0.0], [s, s], [0.0, s]]
}

/// Runs clampwise and returns (exit code, stdout, stderr, wall time).
fn timed(args: &[&str], dir: &Path) -> (Option<i32>, String, String, Duration) {
    let t = Instant::now();
    let o = clampwise(args, Some(dir));
    (o.status.code(), stdout(&o), stderr(&o), t.elapsed())
}

#[test]
fn a_part_wider_than_the_largest_opening_is_refused_at_once() {
    let dir = tempfile::tempdir().unwrap();
    let part = polygon_file(dir.path(), "wide.json", "mm", &square(120.0));
    let (code, out, err, t) = timed(
        &["reactive", &part, "--max-width", "60", "--json"],
        dir.path(),
    );
    assert_eq!(code, Some(1), "{out}{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["stopped"], false);
    assert_eq!(v["ending"], "refused");
    let reason = v["reason"].as_str().unwrap();
    assert!(
        reason.contains("120.000 mm wide") && reason.contains("largest opening of 60.000 mm"),
        "{reason}"
    );
    assert!(t < AT_ONCE, "took {t:?}");
    // The same part fits a wide enough gripper.
    let (code, out, err, _) = timed(
        &[
            "reactive",
            &part,
            "--max-width",
            "200",
            "--jaw-length",
            "200",
        ],
        dir.path(),
    );
    assert_eq!(code, Some(0), "{out}{err}");
}

#[test]
fn a_profile_in_metres_read_as_millimetres_is_refused_at_once() {
    // 90 mm meant, written in metres but declared as millimetres: a 0.09 mm part.
    let dir = tempfile::tempdir().unwrap();
    let part = polygon_file(dir.path(), "tiny.json", "mm", &square(0.09));
    let (code, out, err, t) = timed(&["reactive", &part], dir.path());
    assert_eq!(code, Some(1), "{out}{err}");
    assert!(
        out.contains("cannot grasp") && out.contains("below D12") && out.contains("other units"),
        "{out}"
    );
    assert!(t < AT_ONCE, "took {t:?}");
}

#[test]
fn a_beam_spacing_that_cannot_resolve_the_valley_is_refused_at_once() {
    // A 40-gon of radius 20 mm: its width varies by 0.06 mm, D12 is 1.6 mm.
    let dir = tempfile::tempdir().unwrap();
    let vs: Vec<[f64; 2]> = (0..40)
        .map(|k| {
            let a = std::f64::consts::TAU * k as f64 / 40.0;
            [20.0 * a.cos(), 20.0 * a.sin()]
        })
        .collect();
    let part = polygon_file(dir.path(), "round.json", "mm", &vs);
    let (code, out, err, t) = timed(&["reactive", &part], dir.path());
    assert_eq!(code, Some(1), "{out}{err}");
    assert!(out.contains("cannot resolve a valley"), "{out}");
    assert!(t < AT_ONCE, "took {t:?}");
    // Contradictory settings are bad input (exit 2), also at once.
    let (code, _, err, t) = timed(
        &["reactive", &part, "--max-width", "60", "--width", "70"],
        dir.path(),
    );
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("--width"), "{err}");
    assert!(t < AT_ONCE, "took {t:?}");
}

#[test]
fn the_program_carries_its_gripper_and_simulate_refuses_contradicting_flags() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let pentagon = [[0., 0.], [40., 0.], [50., 15.], [30., 30.], [5., 25.]];
    let part = polygon_file(d, "p.json", "mm", &pentagon);
    let gripper = [
        "--beam-spacing",
        "0.5",
        "--jaw-length",
        "90",
        "--max-width",
        "75",
        "--beam-inset",
        "1.5",
    ];
    let mut argv = vec![
        "reactive", &part, "--theta0", "20", "--json", "--emit", "p.ngc",
    ];
    argv.extend(gripper);
    let (code, out, err, _) = timed(&argv, d);
    assert_eq!(code, Some(0), "{err}");
    let direct: serde_json::Value = serde_json::from_str(&out).unwrap();
    let text = std::fs::read_to_string(d.join("p.ngc")).unwrap();
    for line in [
        "#<gripper_beam_spacing> = 0.500000",
        "#<gripper_jaw_length> = 90.000000",
        "#<gripper_max_width> = 75.000000",
        "#<gripper_beam_inset> = 1.500000",
        "#<gripper_linear_step> = 0.025000",
        "#<part_mm_per_unit> = 1000.000000",
    ] {
        assert!(text.contains(line), "no `{line}` in the program");
    }
    let header = GripperHeader::read(&Program::parse("p.ngc", &text).unwrap())
        .unwrap()
        .expect("a header");
    assert_eq!(header.0.beam_spacing, 0.5);
    // Without any flag, simulate uses the header and ends where the direct run ended.
    let (code, out, err, _) = timed(&["simulate", "p.ngc", "--part", &part, "--json"], d);
    assert_eq!(code, Some(0), "{err}");
    let sim: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(sim["gripper"]["from_program_header"], true);
    assert_eq!(
        sim["final_orientation_deg"],
        direct["final_orientation_deg"]
    );
    assert_eq!(sim["transitions"], direct["transitions"]);
    assert_eq!(sim["final_width_mm"], direct["final_width_mm"]);
    // The same values as flags agree with it.
    let mut same = vec!["simulate", "p.ngc", "--part", &part, "--json"];
    same.extend(gripper);
    let (code, out, err, _) = timed(&same, d);
    assert_eq!(code, Some(0), "{err}");
    let again: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(
        again["final_orientation_deg"],
        direct["final_orientation_deg"]
    );
    // A contradicting flag is refused at once, naming the flag and the header's value.
    for (flag, value, want) in [
        ("--beam-spacing", "0.8", "#<gripper_beam_spacing> = 0.5"),
        ("--jaw-length", "80", "#<gripper_jaw_length> = 90"),
        ("--max-width", "87", "#<gripper_max_width> = 75"),
        ("--beam-inset", "1", "#<gripper_beam_inset> = 1.5"),
    ] {
        let (code, _, err, t) = timed(&["simulate", "p.ngc", "--part", &part, flag, value], d);
        assert_eq!(code, Some(2), "{flag}: {err}");
        assert!(
            err.contains(&format!("{flag} {value} contradicts the program"))
                && err.contains(want)
                && err.contains("p.ngc"),
            "{flag}: {err}"
        );
        assert!(t < AT_ONCE, "{flag}: took {t:?}");
    }
}

#[test]
fn an_incomplete_gripper_header_names_the_file_and_line() {
    let dir = tempfile::tempdir().unwrap();
    let part = polygon_file(dir.path(), "p.json", "mm", &square(20.0));
    let prog = dir.path().join("partial.ngc");
    std::fs::write(&prog, "G21 G90\n#<gripper_beam_spacing> = 0.8\nM2\n").unwrap();
    let (code, _, err, _) = timed(
        &["simulate", prog.to_str().unwrap(), "--part", &part],
        dir.path(),
    );
    assert_eq!(code, Some(2), "{err}");
    assert!(
        err.contains("partial.ngc")
            && err.contains("line 2")
            && err.contains("#<gripper_max_width>"),
        "{err}"
    );
}

#[test]
fn an_endless_probing_program_stops_at_its_step_budget() {
    let dir = tempfile::tempdir().unwrap();
    let part = polygon_file(dir.path(), "p.json", "mm", &square(20.0));
    // Back and forth across empty space, forever: each probe is thousands of ticks and
    // never trips, so only the step budget ends it.
    let prog = dir.path().join("endless.ngc");
    std::fs::write(
        &prog,
        "G21 G17 G94 G90\nG0 X200 Y0 C0\no1 while [1]\n  G38.3 X300 F1000\n  G38.3 X200 F1000\no1 endwhile\nM2\n",
    )
    .unwrap();
    let (code, out, err, t) = timed(
        &["simulate", prog.to_str().unwrap(), "--part", &part],
        dir.path(),
    );
    assert_eq!(code, Some(1), "{out}{err}");
    assert!(
        out.contains("passed its step budget of") && out.contains("control ticks"),
        "{out}"
    );
    assert!(t < Duration::from_secs(5), "took {t:?}");
}

#[test]
fn direct_runs_stay_well_inside_their_step_budget_and_stop_at_it() {
    let mut rng = ChaCha8Rng::seed_from_u64(1717);
    let cfg = GripperConfig::default();
    let mut worst: f64 = 0.0;
    for i in 0..40 {
        let part = random_polygon(&mut rng, i % 2 == 0);
        let theta0 = rng.random_range(0.0..360.0);
        let start = default_start(&part, 1000.0, &cfg, theta0);
        let mut g = Gripper::new(&part, 1000.0, cfg.clone(), start);
        let budget = g.step_budget();
        let mm: Vec<Vector2<f64>> = part.vertices().iter().map(|v| v * 1000.0).collect();
        assert_eq!(budget, step_budget(&mm, &cfg));
        let run = run_algorithm1(&mut g, &RunOptions::default());
        assert!(run.stopped(), "polygon {i}: {:?}", run.ending);
        worst = worst.max(run.ticks as f64 / budget as f64);
        // The same run with a budget of a tenth of its ticks stops there, says so.
        let mut short = Gripper::new(&part, 1000.0, cfg.clone(), start);
        short.set_step_budget(run.ticks / 10);
        let cut = run_algorithm1(&mut short, &RunOptions::default());
        assert_eq!(cut.ending, Ending::StepBudget, "polygon {i}");
        assert!(
            cut.ticks <= run.ticks / 10 + 2,
            "polygon {i}: {}",
            cut.ticks
        );
    }
    eprintln!("largest fraction of the step budget used: {worst:.4}");
    assert!(worst < 0.25, "a run used {worst:.3} of its budget");
}

#[test]
fn programs_written_for_default_settings_carry_the_default_gripper() {
    let cfg = GripperConfig::default();
    let text = write_program(
        &cfg,
        clampwise::gripper::parallel_jaw::Pose {
            x: 0.0,
            y: 0.0,
            c: 0.0,
            w: 60.0,
        },
        &RunOptions::default(),
        &ProgramSettings::default(),
        1000.0,
        None,
    )
    .unwrap();
    let (h, _) = GripperHeader::read(&Program::parse("p.ngc", &text).unwrap())
        .unwrap()
        .expect("header");
    assert_eq!(h, GripperHeader::of(&cfg, 1000.0));
    let mut back = GripperConfig {
        beam_spacing: 3.0,
        ..cfg.clone()
    };
    h.apply(&mut back);
    assert_eq!(back, cfg);
}

#[test]
fn the_clearance_check_catches_a_transfer_path_that_hits_a_clamp() {
    use clampwise::gripper::clearance::{transfer_collisions, Obstacle, Transfer};
    let rect = |x0: f64, y0: f64, x1: f64, y1: f64| {
        vec![
            Vector2::new(x0, y0),
            Vector2::new(x1, y0),
            Vector2::new(x1, y1),
            Vector2::new(x0, y1),
        ]
    };
    // A 60 × 40 mm part gripped at the pick site (0, 0), placed at (400, 0) turned by 90°;
    // the fixture: a side clamp 40 mm tall half-way, and two pins at the place.
    let part = rect(-30.0, -20.0, 30.0, 20.0);
    let clamp = Obstacle {
        id: "clamp-1".into(),
        footprint: rect(190.0, -15.0, 215.0, 10.0),
        top: 40.0,
    };
    let pins: Vec<Obstacle> = [(-25.0, 0.0), (25.0, 35.0)]
        .iter()
        .enumerate()
        .map(|(i, (x, y))| Obstacle {
            id: format!("pin-{i}"),
            footprint: (0..12)
                .map(|k| {
                    let a = std::f64::consts::TAU * k as f64 / 12.0;
                    Vector2::new(400.0 + x + 4.0 * a.cos(), y + 4.0 * a.sin())
                })
                .collect(),
            top: 15.0,
        })
        .collect();
    let mut elements = vec![clamp.clone()];
    elements.extend(pins);
    let transfer = |bottom: f64| Transfer {
        from: Vector2::zeros(),
        from_c: 10.0,
        to: Vector2::new(400.0, 0.0),
        to_c: 100.0,
        bottom,
    };
    // The held part's bottom at 30 mm: the clamp (40 mm) is in the way, the pins are not.
    let hits = transfer_collisions(&part, &transfer(30.0), &elements, 1.0);
    assert_eq!(hits.len(), 1, "{hits:?}");
    assert_eq!(hits[0].id, "clamp-1");
    assert!((hits[0].overlap_height - 10.0).abs() < 1e-12);
    assert!(hits[0].at > 0.3 && hits[0].at < 0.6, "{:?}", hits[0]);
    // At a safe height above the clamp's top it clears.
    assert!(transfer_collisions(&part, &transfer(45.0), &elements, 1.0).is_empty());
    // Moved off the path (the part sweeps y in about [-36, 36]), the clamp is cleared too.
    let aside = Obstacle {
        footprint: clamp
            .footprint
            .iter()
            .map(|p| p + Vector2::new(0.0, 80.0))
            .collect(),
        ..clamp
    };
    assert!(transfer_collisions(&part, &transfer(30.0), &[aside], 1.0).is_empty());
}
