//! Issue 17: the gripper programs on a real controller. LinuxCNC (Debian `linuxcnc-uspace`)
//! runs headless with the simulated mill of `tests/linuxcnc/` — a test UI as its display and
//! a realtime HAL component (`clampwise_beams.comp`, built with `halcompile` from
//! `linuxcnc-uspace-dev`) that plays the beams from the part outline every servo period —
//! and must do what our simulator does: the same transitions (count and states), the same
//! final C and X/Y.
//!
//! Why this can be exact: our simulator reads the beams in control ticks counted from the
//! start of each probing move (every `linear_step` of travel or `angular_step` of turn), and
//! so does the component, for every tick the machine has passed since the last servo period
//! however fast it moves; at the first tick whose status differs it raises the probe and
//! holds that tick's pose on the joint feedback, so motion latches it as the probed position
//! (#5061–#5066), and the program returns there after every probe that tripped. So the
//! machine's stopping distance past the trip (feed × one servo period plus the deceleration)
//! never enters the next move, and the latency bound is zero ticks: final C and X/Y agree to
//! floating-point rounding ([`EXACT_MM`], [`EXACT_DEG`]) and the transition logs agree row for
//! row. (A user-space component, as before, tripped about 3 ms × feed late and skipped the
//! tick-sized back-and-forth near a valley: 20–75 % of the transitions.)

use crate::common::{clampwise, have_external, root, stderr};
use crate::gripper::random_polygon;
use clampwise::gripper::interp::{parse_trace, run_program, Program};
use clampwise::gripper::parallel_jaw::{home, Gripper, GripperConfig};
use clampwise::gripper::program::{
    gripper_program, GripperHeader, IoMap, PickSite, ProgramSettings,
};
use clampwise::part::Polygon;
use nalgebra::Vector2;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::collections::BTreeMap;
use std::path::Path;
use std::process::Command;
use std::time::{Duration, Instant};

/// Largest difference in the final X/Y (mm) between LinuxCNC and our simulator: both end
/// on the same control ticks, so only floating-point rounding (the trajectory planner's
/// segment end points, the probe latch through the kinematics) separates them.
const EXACT_MM: f64 = 1e-6;
/// Largest difference in the final C (degrees); see [`EXACT_MM`].
const EXACT_DEG: f64 = 1e-6;
/// Feeds of the test programs (mm/min, deg/min): high, so that the whole test is short. The
/// component reads every tick the machine passed, so a feed of several ticks per servo
/// period changes nothing but the stopping distance, which the program undoes.
const FEED_XY: f64 = 6000.0;
const FEED_C: f64 = 36000.0;
const FEED_Z: f64 = 20000.0;
/// Waits on the controller time out after this (s): a missed handshake fails fast.
const WAIT_TIMEOUT: f64 = 3.0;
/// The whole LinuxCNC run may take this long before it is killed.
const RUN_TIMEOUT: Duration = Duration::from_secs(1200);
/// LinuxCNC sessions tried when the test UI gives up waiting on HAL (see [`session`]).
const SESSIONS: usize = 2;
/// One LinuxCNC per machine: every run (and the build of the component, which installs it
/// into LinuxCNC's module folder) takes this lock (`flock`).
const LOCK: &str = "/tmp/clampwise-linuxcnc.lock";
/// The realtime HAL component of the harness (`tests/linuxcnc/`).
const COMPONENT: &str = "clampwise_beams.comp";

fn linuxcnc_available() -> bool {
    let ok = |c: &mut Command| c.output().is_ok_and(|o| o.status.success());
    ok(Command::new("sh").args([
        "-c",
        "command -v linuxcnc && command -v halrun && command -v halcompile && command -v flock",
    ])) && ok(Command::new("/usr/bin/python3").args(["-c", "import linuxcnc, hal"]))
}

/// What our simulator says a program does.
#[derive(Debug, Clone)]
struct Expected {
    /// Final X, Y (work, mm), C (degrees).
    end: [f64; 3],
    /// The transition log (numeric rows).
    trace: Vec<Vec<f64>>,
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
    // The programs run with the test's feeds (the examples' through `fast`).
    assert_eq!(
        (param("feed_xy"), param("feed_c"), param("feed_z")),
        (FEED_XY, FEED_C, FEED_Z),
        "{name}"
    );
    let p = out.final_pose;
    (
        Expected {
            end: [p.x, p.y, p.c],
            trace: parse_trace(&out.log.join("\n")),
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

/// The random profiles and the start orientations of each.
const RANDOM_PROFILES: usize = 12;
const ORIENTATIONS: usize = 3;

/// The gripper of the random programs: the default one with control ticks of D / 8 and
/// 0.2° (the examples keep the planner's D / 20 and 0.05°). Algorithm 1's back-and-forth
/// near a valley takes about one transition per tick, and LinuxCNC needs some 12 ms per
/// loop iteration (its `M66` reads wait for the motion queue), so coarser ticks keep the
/// 36 runs to a few minutes; the comparison is exact whatever the tick.
fn random_config() -> GripperConfig {
    let d = GripperConfig::default();
    GripperConfig {
        linear_step: d.beam_spacing / 8.0,
        angular_step: 0.2,
        ..d
    }
}

/// Where the random parts wait (mm). Off the work origin: LinuxCNC 2.9 once returned a
/// probed Y of 0 where the component latched −6.3·10⁻⁵ mm (one of some 12 000 trips, the
/// only one within 10⁻⁴ mm of zero; not traced further), so the parts stay clear of the
/// axes' zeros.
const PICK: PickSite = PickSite {
    x: 200.0,
    y: 150.0,
    z: 0.0,
};

/// 12 random profiles × 3 start orientations, programs written by `gripper_program`.
fn random_jobs() -> Vec<Job> {
    let mut rng = ChaCha8Rng::seed_from_u64(1717);
    let cfg = random_config();
    let mut jobs = Vec::new();
    for i in 0..RANDOM_PROFILES {
        let part = random_polygon(&mut rng, i % 3 != 0);
        let base = rng.random_range(0.0..360.0);
        for k in 0..ORIENTATIONS {
            let theta0 = base + 120.0 * k as f64;
            let log_file = format!("random-{i}-{k}.log");
            let settings = ProgramSettings {
                pick: PICK,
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
                simulate(&name, &gp.text, &part, (PICK.x, PICK.y), &IoMap::default());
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
    /// Runs of the program (LinuxCNC 2.9's "Queue is not empty after probing" race under
    /// load makes the UI run it again) and what ended the earlier ones.
    attempts: u32,
    retried_after: Vec<String>,
}

/// The component's jobs file (`clampwise_beams.comp`, `load_jobs`): numbers in Rust's
/// shortest round-trip form, which C's `strtod` reads back to the same `f64`.
fn jobs_file(jobs: &[Job]) -> String {
    let mut t = format!("clampwise-cnc-jobs 1 {}\n", jobs.len());
    for j in jobs {
        let c = &j.expected.config;
        let io = &j.expected.io;
        t += &format!(
            "{} {:?} {:?} {:?} {:?} {:?} {:?} {:?}\n",
            j.part_mm.len(),
            c.beam_spacing,
            c.beam_inset,
            c.jaw_length,
            c.max_width,
            c.min_width,
            c.linear_step,
            c.angular_step
        );
        t += &format!(
            "{} {} {} {} {} {} {} {} {} {}\n",
            io.open,
            io.close,
            io.close_until_change,
            io.width_out,
            io.a2,
            io.a1,
            io.b1,
            io.b2,
            io.changed,
            io.width_in
        );
        for p in &j.part_mm {
            t += &format!("{:?} {:?}\n", p.x, p.y);
        }
    }
    t
}

/// Runs every job in one LinuxCNC session (after building and installing the component,
/// under the same lock); returns the UI's results in job order and the session's seconds.
fn run_linuxcnc(dir: &Path, jobs: &[Job]) -> (Vec<CncResult>, f64) {
    let run = dir.join("cnc");
    std::fs::create_dir_all(&run).unwrap();
    for f in ["gripper.hal", "ui.py", "sim.tbl", COMPONENT] {
        std::fs::copy(root().join("tests/linuxcnc").join(f), run.join(f)).unwrap();
    }
    std::fs::write(run.join("sim.var"), "").unwrap();
    let components = run.join("jobs.txt");
    std::fs::write(&components, jobs_file(jobs)).unwrap();
    let ini = std::fs::read_to_string(root().join("tests/linuxcnc/gripper.ini")).unwrap();
    assert!(ini.contains("\nJOBS = jobs.txt\n"));
    let ini = ini.replace(
        "\nJOBS = jobs.txt\n",
        &format!("\nJOBS = {}\n", components.display()),
    );
    std::fs::write(run.join("gripper.ini"), ini).unwrap();
    let mut list = Vec::new();
    for (k, j) in jobs.iter().enumerate() {
        let program = format!("job-{k}.ngc");
        std::fs::write(run.join(&program), &j.text).unwrap();
        list.push(serde_json::json!({ "program": program, "log_file": j.log_file }));
    }
    let jobs_json = run.join("jobs.json");
    std::fs::write(&jobs_json, serde_json::json!({ "jobs": list }).to_string()).unwrap();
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
    for attempt in 1..=SESSIONS {
        match session(&run, &uid, &fifo, &jobs_json, &results, jobs.len()) {
            Ok(r) => return r,
            Err(why) if attempt < SESSIONS => {
                eprintln!("LinuxCNC session {attempt} ended early, starting it again: {why}")
            }
            Err(why) => panic!("LinuxCNC ended early in all {SESSIONS} sessions; the last: {why}"),
        }
    }
    unreachable!("SESSIONS is at least 1")
}

/// One LinuxCNC session over every job. `Err` when the test UI gave up waiting on HAL
/// (`timed out waiting for …`: on a heavily loaded machine halcmd or the servo thread can
/// stall for a minute) before any result was written: a harness failure, not a program's,
/// so [`run_linuxcnc`] starts a fresh session. Every other failure panics here.
fn session(
    run: &Path,
    uid: &str,
    fifo: &Path,
    jobs_json: &Path,
    results: &Path,
    count: usize,
) -> Result<(Vec<CncResult>, f64), String> {
    let _ = std::fs::remove_file(results);
    // The component is built once per run, under the lock: `halcompile --install` puts it
    // where uspace's `loadrt` looks (LinuxCNC's module folder; it refuses paths).
    let script = format!(
        "halcompile --install {COMPONENT} > halcompile.out 2>&1 || {{ cat halcompile.out; exit 97; }}; exec linuxcnc -r gripper.ini"
    );
    let mut child = Command::new("flock")
        .args([LOCK, "sh", "-c", &script])
        .current_dir(run)
        .env("RTAPI_UID", uid)
        .env("RTAPI_FIFO_PATH", fifo.join("rtapi.sock"))
        .env("CLAMPWISE_CNC_JOBS", jobs_json)
        .env("CLAMPWISE_CNC_RESULTS", results)
        .env("CLAMPWISE_CNC_JOB_TIMEOUT", "300")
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
    let err = std::fs::read_to_string(run.join("linuxcnc.err")).unwrap_or_default();
    match status {
        None => {
            // A killed run leaves HAL behind: unload it for the next one.
            let _ = Command::new("halrun")
                .arg("-U")
                .env("RTAPI_UID", uid)
                .env("RTAPI_FIFO_PATH", fifo.join("rtapi.sock"))
                .output();
            panic!("LinuxCNC did not finish within {RUN_TIMEOUT:?}:\n{said}\n{err}");
        }
        Some(s) if s.code() == Some(97) => {
            panic!("halcompile could not build {COMPONENT}:\n{said}")
        }
        Some(_) => {}
    }
    let secs = t.elapsed().as_secs_f64();
    eprintln!("LinuxCNC ran {count} programs in {secs:.1} s");
    let Ok(text) = std::fs::read_to_string(results) else {
        if said.contains("timed out waiting for") || err.contains("timed out waiting for") {
            return Err(format!("no results from the test UI:\n{said}\n{err}"));
        }
        panic!("no results from the test UI:\n{said}\n{err}");
    };
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    Ok((serde_json::from_value(v["jobs"].clone()).unwrap(), secs))
}

/// The transition logs compared row by row (state exactly, pose to [`EXACT_MM`] /
/// [`EXACT_DEG`]) and the final C and X/Y; returns the largest differences.
fn check(job: &Job, r: &CncResult) -> Result<(f64, f64), String> {
    let e = &job.expected;
    if !r.ok || !r.errors.is_empty() {
        return Err(format!(
            "did not run cleanly ({} attempt(s), earlier: {:?}): {:?}",
            r.attempts, r.retried_after, r.errors
        ));
    }
    if r.attempts > 1 {
        eprintln!(
            "{}: run again after LinuxCNC's probe race: {:?}",
            job.name, r.retried_after
        );
    }
    let trace = parse_trace(&r.log.join("\n"));
    eprintln!(
        "{}: {} transitions on LinuxCNC, {} simulated, {:.1} s",
        job.name,
        trace.len(),
        e.trace.len(),
        r.seconds
    );
    for (k, (a, b)) in trace.iter().zip(&e.trace).enumerate() {
        // Rows: n, x, y, orientation, width, state.
        let close = a.len() == 6
            && b.len() == 6
            && a[0] == b[0]
            && a[5] == b[5]
            && (a[1] - b[1]).abs() <= EXACT_MM
            && (a[2] - b[2]).abs() <= EXACT_MM
            && (a[3] - b[3]).abs() <= EXACT_DEG
            && (a[4] - b[4]).abs() <= EXACT_MM;
        if !close {
            return Err(format!(
                "transition {} differs: {a:?} on LinuxCNC, {b:?} simulated",
                k + 1
            ));
        }
    }
    if trace.len() != e.trace.len() {
        return Err(format!(
            "{} transitions on LinuxCNC, {} simulated",
            trace.len(),
            e.trace.len()
        ));
    }
    let dc = (r.end[3] - e.end[2]).abs();
    let dxy = ((r.end[0] - e.end[0]).powi(2) + (r.end[1] - e.end[1]).powi(2)).sqrt();
    if dc > EXACT_DEG || dc.is_nan() {
        return Err(format!(
            "final C {} vs {}: off by {dc:e}° > {EXACT_DEG:e}°",
            r.end[3], e.end[2]
        ));
    }
    if dxy > EXACT_MM || dxy.is_nan() {
        return Err(format!(
            "final X/Y ({}, {}) vs ({}, {}): off by {dxy:e} mm > {EXACT_MM:e} mm",
            r.end[0], r.end[1], e.end[0], e.end[1]
        ));
    }
    Ok((dc, dxy))
}

#[test]
fn linuxcnc_runs_the_gripper_programs_as_our_simulator_does() {
    if !have_external(
        "LinuxCNC with halcompile (apt-get install linuxcnc-uspace linuxcnc-uspace-dev)",
        linuxcnc_available(),
    ) {
        return;
    }
    // The run folder stays when the test fails (its logs say what LinuxCNC did), and with
    // CLAMPWISE_CNC_KEEP=1.
    let dir = std::env::temp_dir().join(format!("clampwise-cnc-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    eprintln!("LinuxCNC run folder: {}", dir.display());
    let mut jobs = example_jobs(&dir);
    jobs.extend(random_jobs());
    assert_eq!(jobs.len(), 2 + RANDOM_PROFILES * ORIENTATIONS);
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
                && out.log.len() < 2 * right.expected.trace.len().max(100);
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
    // To look into a failure: CLAMPWISE_CNC_ONLY=<part of a job's name> runs only the jobs
    // named so (and the flipped one).
    if let Ok(only) = std::env::var("CLAMPWISE_CNC_ONLY") {
        let n = jobs.len();
        let mut k = 0;
        jobs.retain(|j| {
            k += 1;
            k == n || j.name.contains(&only)
        });
    }
    let (results, secs) = run_linuxcnc(&dir, &jobs);
    assert_eq!(results.len(), jobs.len());
    let (mut worst_c, mut worst_xy, mut failures) = (0.0f64, 0.0f64, Vec::new());
    let mut transitions = 0;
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
                transitions += job.expected.trace.len();
            }
            Err(why) => failures.push(format!("{} ({:.1} s): {why}", job.name, r.seconds)),
        }
    }
    eprintln!(
        "LinuxCNC vs simulate on {} programs ({} transitions, all equal: {}) in {secs:.1} s: largest final C difference {worst_c:e}°, X/Y {worst_xy:e} mm",
        n - 1,
        transitions,
        failures.is_empty()
    );
    assert!(
        failures.is_empty(),
        "{}\n(run folder kept: {})",
        failures.join("\n"),
        dir.display()
    );
    if std::env::var_os("CLAMPWISE_CNC_KEEP").is_none() {
        let _ = std::fs::remove_dir_all(&dir);
    }
}
