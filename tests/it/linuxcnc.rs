//! Issue 17: the gripper programs on a real controller. LinuxCNC (Debian `linuxcnc-uspace`)
//! runs headless with the simulated mill of `tests/linuxcnc/` — a test UI as its display and
//! a HAL component that plays the beams from the part outline — and must end where our
//! simulator ends: in the same final state, final C and X/Y within the latency bound.
//!
//! Transition counts are printed, not compared: the stops of LinuxCNC's probing moves lie up
//! to the latency past the simulator's (a control tick), and Algorithm 1's oscillation near
//! a valley (translations and forced closes of one tick each) then takes fewer, longer
//! steps — the runs measured here take 20–75 % of the simulator's transitions and still end
//! at the same grasp. Equal counts need a controller that stops within a tick (an RT HAL
//! component, which Debian's package cannot build without `linuxcnc-uspace-dev`).
//!
//! The latency bound: a probing move stops [`LATENCY_S`] after the beam status changes at
//! worst (the user-space component's cycle, two servo periods and the stop), so a stop lies
//! up to feed × latency past where the simulator stops, plus the simulator's own control
//! tick. Final C: within `feed_c × LATENCY_S + 2 × angular_step`; final X/Y: within
//! `feed_xy × LATENCY_S × XY_MOVES + 2 × linear_step` (errors of the last few translations
//! along different directions add up).

use crate::common::{clampwise, have_external, root, stderr};
use crate::gripper::random_polygon;
use clampwise::gripper::interp::{parse_trace, run_program, Program};
use clampwise::gripper::parallel_jaw::{home, Gripper, GripperConfig};
use clampwise::gripper::program::{gripper_program, GripperHeader, IoMap, ProgramSettings};
use clampwise::part::Polygon;
use nalgebra::Vector2;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::collections::BTreeMap;
use std::path::Path;
use std::process::Command;
use std::time::{Duration, Instant};

/// Worst delay from a beam change to the stop of a probing move (s): the component's cycle,
/// two servo periods and the stop take about 3 ms on an idle machine; the final C of runs on
/// a machine loaded to 18 on 2 cores was off by up to 17 ms × feed (after a run's last
/// probes, whose starts depend on the earlier stops).
const LATENCY_S: f64 = 0.025;
/// Translations whose overshoots may add up in the final X/Y.
const XY_MOVES: f64 = 4.0;
/// Feeds of the test programs (mm/min, deg/min): high, so that the whole test is short.
const FEED_XY: f64 = 1200.0;
const FEED_C: f64 = 3600.0;
const FEED_Z: f64 = 20000.0;
/// Waits on the controller time out after this (s): a missed handshake fails fast.
const WAIT_TIMEOUT: f64 = 3.0;
/// The whole LinuxCNC run may take this long before it is killed.
const RUN_TIMEOUT: Duration = Duration::from_secs(280);
/// One LinuxCNC per machine: every run takes this lock (`flock`).
const LOCK: &str = "/tmp/clampwise-linuxcnc.lock";

fn linuxcnc_available() -> bool {
    let ok = |c: &mut Command| c.output().is_ok_and(|o| o.status.success());
    ok(Command::new("sh").args([
        "-c",
        "command -v linuxcnc && command -v halrun && command -v flock",
    ])) && ok(Command::new("/usr/bin/python3").args(["-c", "import linuxcnc, hal"]))
}

/// What our simulator says a program does.
#[derive(Debug, Clone)]
struct Expected {
    /// Final X, Y (work, mm), C (degrees).
    end: [f64; 3],
    /// The transition log (numeric rows).
    trace: Vec<Vec<f64>>,
    /// Feeds the program probes with (mm/min, deg/min).
    feed_xy: f64,
    feed_c: f64,
    config: GripperConfig,
    /// The controller's I/O map.
    io: IoMap,
}

/// One program for LinuxCNC with the part the beams see.
struct Job {
    name: String,
    text: String,
    log_file: String,
    /// The part outline in work coordinates (mm).
    part_mm: Vec<Vector2<f64>>,
    expected: Expected,
}

/// Runs `text` on our simulator with the part (`part`, metres, origin at `pick` mm).
fn simulate(
    name: &str,
    text: &str,
    part: &Polygon,
    pick: (f64, f64),
    io: &IoMap,
) -> (Expected, Vec<Vector2<f64>>) {
    let prog = Program::parse(name, text).expect("parse");
    let (h, _) = GripperHeader::read(&prog)
        .unwrap()
        .expect("the program carries its gripper");
    let mut cfg = GripperConfig::default();
    h.apply(&mut cfg);
    let mut g = Gripper::placed(
        part,
        h.mm_per_part_unit,
        Vector2::new(pick.0, pick.1),
        cfg.clone(),
        home(&cfg),
    );
    let part_mm = g.part_mm().to_vec();
    let out = run_program(&prog, &mut g, io, (0.0, 0.0)).expect("simulate");
    assert!(
        out.grasp.is_some(),
        "{name}: our simulator does not grasp: {:?}",
        out.messages
    );
    let param = |n: &str| {
        out.parameters
            .iter()
            .find(|p| p.0 == n)
            .map(|p| p.1)
            .unwrap_or_else(|| panic!("{name}: no #<{n}>"))
    };
    let p = out.final_pose;
    (
        Expected {
            end: [p.x, p.y, p.c],
            trace: parse_trace(&out.log.join("\n")),
            feed_xy: param("feed_xy"),
            feed_c: param("feed_c"),
            config: cfg,
            io: io.clone(),
        },
        part_mm,
    )
}

/// Sets the program's feed and wait settings (its named parameters) to the test's.
fn fast(text: &str) -> String {
    text.lines()
        .map(|l| {
            let set = |name: &str, v: f64| format!("#<{name}> = {v}  (the LinuxCNC test's)");
            if l.starts_with("#<feed_xy> =") {
                set("feed_xy", FEED_XY)
            } else if l.starts_with("#<feed_c> =") {
                set("feed_c", FEED_C)
            } else if l.starts_with("#<feed_z> =") {
                set("feed_z", FEED_Z)
            } else {
                l.replace(" Q30.000000", &format!(" Q{WAIT_TIMEOUT}"))
            }
        })
        .collect::<Vec<_>>()
        .join("\n")
        + "\n"
}

/// The examples' programs, written by `clampwise plan`, with the test's feeds.
fn example_jobs(dir: &Path) -> Vec<Job> {
    let mut jobs = Vec::new();
    for ex in ["bracket", "profile"] {
        let out = dir.join(format!("plan-{ex}"));
        let job = root().join("examples").join(ex).join("job.toml");
        let o = clampwise(
            &["plan", job.to_str().unwrap(), "-o", out.to_str().unwrap()],
            None,
        );
        assert_eq!(o.status.code(), Some(0), "{ex}: {}", stderr(&o));
        let text = std::fs::read_to_string(out.join("program.ngc")).unwrap();
        // The header's Check line names the part file, the cut and the pick site.
        let check: Vec<&str> = text
            .lines()
            .find_map(|l| l.strip_prefix("(Check: clampwise simulate program.ngc "))
            .expect("a Check line")
            .trim_end_matches(')')
            .split_whitespace()
            .collect();
        let arg = |flag: &str| check[check.iter().position(|a| *a == flag).unwrap() + 1];
        let part_file = job.parent().unwrap().join(arg("--part"));
        let z: f64 = arg("--section-z").parse().unwrap();
        let pick: Vec<f64> = arg("--pick")
            .split(',')
            .map(|v| v.parse().unwrap())
            .collect();
        let part = clampwise::part::load_profile_or_section(&part_file, Some(z)).unwrap();
        let log_file = text
            .lines()
            .find_map(|l| l.strip_prefix("(LOGOPEN,"))
            .unwrap()
            .trim_end_matches(')')
            .to_string();
        let overrides: BTreeMap<String, u32> = check
            .windows(2)
            .filter(|w| w[0] == "--io")
            .map(|w| {
                let (k, v) = w[1].split_once('=').unwrap();
                (k.to_string(), v.parse().unwrap())
            })
            .collect();
        let io = IoMap::default().with_overrides(&overrides).unwrap();
        let text = fast(&text);
        let (expected, part_mm) = simulate(ex, &text, &part, (pick[0], pick[1]), &io);
        jobs.push(Job {
            name: format!("example {ex}"),
            text,
            log_file,
            part_mm,
            expected,
        });
    }
    jobs
}

/// Random programs LinuxCNC runs: at most this many, of the candidates (12 random profiles ×
/// 3 start orientations) whose simulated run has at most [`MAX_TRANSITIONS`] transitions —
/// LinuxCNC takes about 30 ms per loop iteration (its `M66` reads wait for the motion queue),
/// so a run of 2000 transitions takes a minute.
const MAX_RANDOM_RUNS: usize = 6;
/// See [`MAX_RANDOM_RUNS`].
const MAX_TRANSITIONS: usize = 450;

/// 12 random profiles × 3 start orientations, programs written by `gripper_program`.
fn random_jobs() -> Vec<Job> {
    let mut rng = ChaCha8Rng::seed_from_u64(1717);
    let cfg = GripperConfig::default();
    let mut jobs = Vec::new();
    for i in 0..12 {
        let part = random_polygon(&mut rng, i % 3 != 0);
        let base = rng.random_range(0.0..360.0);
        for k in 0..3 {
            let theta0 = base + 120.0 * k as f64;
            let log_file = format!("random-{i}-{k}.log");
            let settings = ProgramSettings {
                feed_xy: FEED_XY,
                feed_c: FEED_C,
                feed_z: FEED_Z,
                wait_timeout: WAIT_TIMEOUT,
                log_file: log_file.clone(),
                part_name: format!("random {i}"),
                ..ProgramSettings::default()
            };
            let dir = if (i + k) % 2 == 0 { -1.0 } else { 1.0 };
            let gp = gripper_program(&part, 1000.0, &cfg, theta0, dir, &settings, None)
                .expect("program");
            let name = format!("random {i} θ0 {theta0:.1}");
            let (expected, part_mm) =
                simulate(&name, &gp.text, &part, (0.0, 0.0), &IoMap::default());
            eprintln!("{name}: {} transitions simulated", expected.trace.len());
            if expected.trace.len() > MAX_TRANSITIONS || jobs.len() >= MAX_RANDOM_RUNS {
                continue;
            }
            jobs.push(Job {
                name,
                text: gp.text,
                log_file,
                part_mm,
                expected,
            });
        }
    }
    jobs
}

/// What LinuxCNC did with one job (from the test UI's results).
#[derive(Debug, serde::Deserialize)]
struct CncResult {
    ok: bool,
    /// X Y Z C at the end.
    #[serde(rename = "final")]
    end: [f64; 4],
    log: Vec<String>,
    errors: Vec<String>,
    seconds: f64,
}

/// Runs every job in one LinuxCNC session; returns the UI's results in job order.
fn run_linuxcnc(dir: &Path, jobs: &[Job]) -> Vec<CncResult> {
    let run = dir.join("cnc");
    std::fs::create_dir_all(&run).unwrap();
    for f in ["gripper.ini", "gripper.hal", "beams.py", "ui.py", "sim.tbl"] {
        std::fs::copy(root().join("tests/linuxcnc").join(f), run.join(f)).unwrap();
    }
    std::fs::write(run.join("sim.var"), "").unwrap();
    let mut list = Vec::new();
    for (k, j) in jobs.iter().enumerate() {
        let program = format!("job-{k}.ngc");
        std::fs::write(run.join(&program), &j.text).unwrap();
        let c = &j.expected.config;
        let io = &j.expected.io;
        list.push(serde_json::json!({
            "program": program,
            "io": {
                "open": io.open, "close": io.close, "close_until_change": io.close_until_change,
                "follow": io.follow, "width_out": io.width_out, "a2": io.a2, "a1": io.a1,
                "b1": io.b1, "b2": io.b2, "changed": io.changed, "width_in": io.width_in,
            },
            "log_file": j.log_file,
            "part_mm": j.part_mm.iter().map(|p| [p.x, p.y]).collect::<Vec<_>>(),
            "beam_spacing": c.beam_spacing,
            "beam_inset": c.beam_inset,
            "jaw_length": c.jaw_length,
            "max_width": c.max_width,
            "min_width": c.min_width,
            "linear_step": c.linear_step,
        }));
    }
    let jobs_file = run.join("jobs.json");
    std::fs::write(&jobs_file, serde_json::json!({ "jobs": list }).to_string()).unwrap();
    // RTAPI wants a non-zero uid and its socket in a folder that uid can write.
    let uid = String::from_utf8(Command::new("id").arg("-u").output().unwrap().stdout)
        .unwrap()
        .trim()
        .to_string();
    let uid = if uid == "0" { "65534".to_string() } else { uid };
    let fifo = run.join("rtapi");
    std::fs::create_dir_all(&fifo).unwrap();
    let _ = Command::new("chown")
        .args([&uid, fifo.to_str().unwrap()])
        .output();
    let _ = Command::new("chmod")
        .args(["a+rwx", run.to_str().unwrap()])
        .output();
    let results = run.join("results.json");
    let mut child = Command::new("flock")
        .args([LOCK, "linuxcnc", "-r", "gripper.ini"])
        .current_dir(&run)
        .env("RTAPI_UID", &uid)
        .env("RTAPI_FIFO_PATH", fifo.join("rtapi.sock"))
        .env("CLAMPWISE_CNC_JOBS", &jobs_file)
        .env("CLAMPWISE_CNC_RESULTS", &results)
        .env("CLAMPWISE_CNC_JOB_TIMEOUT", "120")
        .stdin(std::process::Stdio::null())
        .stdout(std::fs::File::create(run.join("linuxcnc.out")).unwrap())
        .stderr(std::fs::File::create(run.join("linuxcnc.err")).unwrap())
        .spawn()
        .expect("start linuxcnc");
    let t = Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break Some(s);
        }
        if t.elapsed() > RUN_TIMEOUT {
            let _ = child.kill();
            let _ = child.wait();
            break None;
        }
        std::thread::sleep(Duration::from_millis(100));
    };
    let said = std::fs::read_to_string(run.join("linuxcnc.out")).unwrap_or_default();
    if status.is_none() {
        // A killed run leaves HAL behind: unload it for the next one.
        let _ = Command::new("halrun")
            .arg("-U")
            .env("RTAPI_UID", &uid)
            .env("RTAPI_FIFO_PATH", fifo.join("rtapi.sock"))
            .output();
        panic!("LinuxCNC did not finish within {RUN_TIMEOUT:?}:\n{said}");
    }
    eprintln!(
        "LinuxCNC ran {} programs in {:.1} s",
        jobs.len(),
        t.elapsed().as_secs_f64()
    );
    let text = std::fs::read_to_string(&results)
        .unwrap_or_else(|_| panic!("no results from the test UI:\n{said}"));
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    serde_json::from_value(v["jobs"].clone()).unwrap()
}

/// Largest C and X/Y differences and the check against the latency bound.
fn check(job: &Job, r: &CncResult) -> Result<(f64, f64), String> {
    let e = &job.expected;
    if !r.ok || !r.errors.is_empty() {
        return Err(format!("did not run cleanly: {:?}", r.errors));
    }
    let trace = parse_trace(&r.log.join("\n"));
    eprintln!(
        "{}: {} transitions on LinuxCNC, {} simulated, {:.1} s",
        job.name,
        trace.len(),
        e.trace.len(),
        r.seconds
    );
    if trace.is_empty()
        || trace.last().and_then(|t| t.last()) != e.trace.last().and_then(|t| t.last())
    {
        return Err(format!(
            "the last state differs: {:?} vs {:?}",
            trace.last(),
            e.trace.last()
        ));
    }
    let dc = (r.end[3] - e.end[2]).abs();
    let dxy = ((r.end[0] - e.end[0]).powi(2) + (r.end[1] - e.end[1]).powi(2)).sqrt();
    let bound_c = e.feed_c / 60.0 * LATENCY_S + 2.0 * e.config.angular_step;
    let bound_xy = e.feed_xy / 60.0 * LATENCY_S * XY_MOVES + 2.0 * e.config.linear_step;
    if dc > bound_c {
        return Err(format!(
            "final C {} vs {}: off by {dc:.4}° > {bound_c:.4}°",
            r.end[3], e.end[2]
        ));
    }
    if dxy > bound_xy {
        return Err(format!(
            "final X/Y ({}, {}) vs ({}, {}): off by {dxy:.4} mm > {bound_xy:.4} mm",
            r.end[0], r.end[1], e.end[0], e.end[1]
        ));
    }
    Ok((dc, dxy))
}

/// The LinuxCNC comparison is timing-sensitive (a user-space HAL component trips about
/// feed × 1.5 ms late, more on a loaded machine: one run at load 5 ended the profile example
/// in another valley), so it runs only when asked: `CLAMPWISE_LINUXCNC=1`.
pub const LINUXCNC_OPT_IN: &str = "CLAMPWISE_LINUXCNC";

#[test]
fn linuxcnc_runs_the_gripper_programs_as_our_simulator_does() {
    if std::env::var_os(LINUXCNC_OPT_IN).is_none() {
        println!(
            "SKIPPED: the LinuxCNC comparison is timing-sensitive under load; set {LINUXCNC_OPT_IN}=1 to run it (on a quiet machine)"
        );
        return;
    }
    if !have_external(
        "LinuxCNC (apt-get install linuxcnc-uspace)",
        linuxcnc_available(),
    ) {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let mut jobs = example_jobs(dir.path());
    jobs.extend(random_jobs());
    assert!(
        jobs.len() >= 2 + 3,
        "too few short random runs: {}",
        jobs.len() - 2
    );
    // A deliberately wrong program: the C probe turns against the current direction. Its
    // expected result is the correct program's, so the check must fail on it. Of the random
    // jobs, the first whose flipped program our own simulator ends elsewhere.
    let flip = |t: &str| {
        t.replace(
            "G38.3 C[#5425 + #<dir> * #<turn>]",
            "G38.3 C[#5425 - #<dir> * #<turn>]",
        )
    };
    let wrong = jobs[2..]
        .iter()
        .find_map(|right| {
            let text = flip(&right.text);
            assert_ne!(text, right.text);
            let prog = Program::parse("wrong.ngc", &text).unwrap();
            let mut g = Gripper::placed(
                &Polygon::new(right.part_mm.iter().map(|p| p / 1000.0).collect()).unwrap(),
                1000.0,
                Vector2::zeros(),
                right.expected.config.clone(),
                home(&right.expected.config),
            );
            let out = run_program(&prog, &mut g, &right.expected.io, (0.0, 0.0)).ok()?;
            let apart = (out.final_pose.c - right.expected.end[2]).abs() > 5.0
                && out.log.len() < 2 * MAX_TRANSITIONS;
            apart.then(|| Job {
                name: format!("{} with the C probe flipped", right.name),
                text,
                log_file: right.log_file.clone(),
                part_mm: right.part_mm.clone(),
                expected: right.expected.clone(),
            })
        })
        .expect("a random job whose flipped program ends elsewhere");
    jobs.push(wrong);
    let results = run_linuxcnc(dir.path(), &jobs);
    assert_eq!(results.len(), jobs.len());
    let (mut worst_c, mut worst_xy, mut failures) = (0.0f64, 0.0f64, Vec::new());
    let n = jobs.len();
    for (k, (job, r)) in jobs.iter().zip(&results).enumerate() {
        let verdict = check(job, r);
        if k == n - 1 {
            assert!(
                verdict.is_err(),
                "{}: the check passed a wrong program ({:?})",
                job.name,
                verdict
            );
            eprintln!(
                "{}: fails the check as it must: {}",
                job.name,
                verdict.unwrap_err()
            );
            continue;
        }
        match verdict {
            Ok((dc, dxy)) => {
                worst_c = worst_c.max(dc);
                worst_xy = worst_xy.max(dxy);
            }
            Err(why) => failures.push(format!("{} ({:.1} s): {why}", job.name, r.seconds)),
        }
    }
    eprintln!(
        "LinuxCNC vs simulate on {} programs: largest final C difference {worst_c:.4}°, X/Y {worst_xy:.4} mm",
        n - 1
    );
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
