//! `clampwise reactive`: simulate reactive grasping (chapter 5) and write the gripper
//! program.

use super::Outcome;
use clampwise::doc::common::write_atomic;
use clampwise::gripper::diameter::DiameterFunction;
use clampwise::gripper::feasibility::{refusal, step_budget};
use clampwise::gripper::parallel_jaw::{
    default_start, simulate_direct, trace_csv, Ending, GripperConfig, Pose, RunOptions,
};
use clampwise::gripper::program::{write_program, GripperHeader, ProgramSettings};
use clampwise::gripper::svg::run_svg;
use clampwise::{Error, Result};
use std::path::PathBuf;

/// Millimetres per metre: parts are loaded in metres, the gripper works in millimetres.
pub const MM_PER_M: f64 = 1000.0;
/// Control ticks per beam spacing without a program header: a translation or a close
/// moves D / this per tick (as `plan` writes programs).
pub const TICKS_PER_BEAM_SPACING: f64 = 20.0;
/// Tolerance (mm of diameter) added to D12 when checking the final orientation against the
/// valley predicted from the exact diameter function.
const VALLEY_TOLERANCE_STEPS: f64 = 4.0;

/// Which gripper to simulate.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum GripperKind {
    /// Parallel jaws with light beams (§5.1, Algorithm 1).
    ParallelJaw,
    /// Three fingers with distance and angle sensors (§5.2.1).
    ThreeFinger,
    /// Two fingers on an axis (§5.2.4).
    TwoFinger,
}

/// Initial rotation direction.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Dir {
    /// Clockwise (the thesis's initial direction).
    Cw,
    /// Counter-clockwise.
    Ccw,
}

/// Arguments of `clampwise reactive`.
#[derive(clap::Args)]
pub struct Args {
    /// The part: polygon JSON or DXF profile, or a mesh/URDF cut at `--section-z`.
    part: PathBuf,
    /// The gripper.
    #[arg(long, value_enum, default_value = "parallel-jaw")]
    gripper: GripperKind,
    /// Initial orientation: the jaws' closing direction, degrees CCW from the part's +x.
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    theta0: f64,
    /// Initial rotation direction.
    #[arg(long, value_enum, default_value = "cw")]
    direction: Dir,
    /// The gripper.
    #[command(flatten)]
    jaws: GripperArgs,
    /// Start offset of the gripper centre from the middle of the part (mm), as `DX,DY`.
    #[arg(long, value_parser = parse_pair, allow_hyphen_values = true)]
    offset: Option<(f64, f64)>,
    /// Start jaw opening (mm; default: the part's largest width plus the beams and 2 mm).
    #[arg(long)]
    width: Option<f64>,
    /// Height of the cross-section of a mesh part (m, part frame).
    #[arg(long, allow_negative_numbers = true)]
    section_z: Option<f64>,
    #[command(flatten)]
    step: super::step_args::StepArgs,
    /// Write the transition log as CSV.
    #[arg(long)]
    trace: Option<PathBuf>,
    /// Write an SVG of the run.
    #[arg(long)]
    svg: Option<PathBuf>,
    /// Write the gripper program (RS-274/NGC, LinuxCNC dialect).
    #[arg(long)]
    emit: Option<PathBuf>,
    /// Print exactly one JSON object on stdout.
    #[arg(long)]
    json: bool,
}

/// Parses `A,B` into two numbers.
pub fn parse_pair(s: &str) -> std::result::Result<(f64, f64), String> {
    let parts: Vec<&str> = s.split(',').collect();
    if parts.len() != 2 {
        return Err(format!("expected two numbers `A,B`, got `{s}`"));
    }
    let a = parts[0]
        .trim()
        .parse::<f64>()
        .map_err(|e| format!("`{}`: {e}", parts[0]))?;
    let b = parts[1]
        .trim()
        .parse::<f64>()
        .map_err(|e| format!("`{}`: {e}", parts[1]))?;
    if !a.is_finite() || !b.is_finite() {
        return Err("not finite".into());
    }
    Ok((a, b))
}

/// The parallel-jaw gripper's settings on the command line, shared by `reactive` and
/// `simulate` (flattened into both). Geometry flags are optional so that `simulate` can
/// tell a flag given from a default and check it against the program's header.
#[derive(clap::Args, Debug, Clone, Default)]
pub struct GripperArgs {
    /// Distance D between beams 1 and 2 on each jaw (mm); D12 = 2D [default: 0.8].
    #[arg(long)]
    pub beam_spacing: Option<f64>,
    /// Distance from a jaw face to its outer beam (mm) [default: 1].
    #[arg(long)]
    pub beam_inset: Option<f64>,
    /// Largest jaw opening (mm) [default: 87].
    #[arg(long)]
    pub max_width: Option<f64>,
    /// Jaw length (mm): the beams span it [default: 80].
    #[arg(long)]
    pub jaw_length: Option<f64>,
    /// Use one emitter/detector pair per jaw with two intensity thresholds.
    #[arg(long)]
    pub virtual_beams: bool,
    /// Standard deviation of the beam sensor noise (mm).
    #[arg(long, default_value_t = 0.0)]
    pub noise: f64,
    /// Hysteresis of the beam readings (mm; default twice the noise).
    #[arg(long)]
    pub hysteresis: Option<f64>,
    /// Readings averaged per control tick.
    #[arg(long, default_value_t = 1)]
    pub samples: usize,
    /// Seed of the noise.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
}

/// Relative tolerance within which a flag equals the program header's value.
const HEADER_MATCH: f64 = 1e-9;

impl GripperArgs {
    /// The gripper configuration: the flags over the defaults, or — for a program that
    /// carries its gripper — the header's geometry, with a usage error (exit 2) for every
    /// flag that contradicts it. Control ticks are D/20 without a header.
    pub fn config(&self, header: Option<(&GripperHeader, &str)>) -> Result<GripperConfig> {
        let mut cfg = GripperConfig {
            noise: self.noise,
            hysteresis: self.hysteresis.unwrap_or(2.0 * self.noise),
            samples: self.samples,
            seed: self.seed,
            ..GripperConfig::default()
        };
        let flags = [
            ("beam-spacing", self.beam_spacing, "gripper_beam_spacing"),
            ("beam-inset", self.beam_inset, "gripper_beam_inset"),
            ("max-width", self.max_width, "gripper_max_width"),
            ("jaw-length", self.jaw_length, "gripper_jaw_length"),
        ];
        match header {
            Some((h, file)) => {
                let theirs = [h.beam_spacing, h.beam_inset, h.max_width, h.jaw_length];
                let mut clash: Vec<String> = Vec::new();
                for ((flag, given, param), want) in flags.iter().zip(theirs) {
                    if let Some(v) = given {
                        let same = (v - want).abs() <= HEADER_MATCH * want.abs().max(1.0);
                        if !same {
                            clash.push(format!(
                                "--{flag} {v} contradicts the program, written for #<{param}> = {want} mm"
                            ));
                        }
                    }
                }
                if self.virtual_beams && !h.virtual_beams {
                    clash.push(
                        "--virtual-beams contradicts the program, written for #<gripper_virtual_beams> = 0"
                            .into(),
                    );
                }
                if !clash.is_empty() {
                    return Err(Error::Usage(format!(
                        "{file}: {}; leave these flags out (the program carries its gripper) or give its values",
                        clash.join("; ")
                    )));
                }
                h.apply(&mut cfg);
            }
            None => {
                cfg.beam_spacing = self.beam_spacing.unwrap_or(cfg.beam_spacing);
                cfg.beam_inset = self.beam_inset.unwrap_or(cfg.beam_inset);
                cfg.max_width = self.max_width.unwrap_or(cfg.max_width);
                cfg.jaw_length = self.jaw_length.unwrap_or(cfg.jaw_length);
                cfg.virtual_beams = self.virtual_beams;
                cfg.linear_step = cfg.beam_spacing / TICKS_PER_BEAM_SPACING;
            }
        }
        let problems = cfg.problems();
        if !problems.is_empty() {
            let msg: Vec<String> = problems
                .into_iter()
                .map(|(f, m)| format!("--{}: {m}", f.replace('_', "-")))
                .collect();
            return Err(Error::Usage(msg.join("; ")));
        }
        Ok(cfg)
    }
}

/// The refusal (exit 1, said plainly) when the gripper cannot grasp the part `mm` (mm).
pub fn refuse(
    part: &std::path::Path,
    mm: &[nalgebra::Vector2<f64>],
    cfg: &GripperConfig,
    json: bool,
) -> Result<Option<Outcome>> {
    let Some(r) = refusal(mm, cfg) else {
        return Ok(None);
    };
    let reason = format!("{}: cannot grasp: {r}", part.display());
    if json {
        super::print_json(&serde_json::json!({
            "stopped": false,
            "ending": "refused",
            "reason": reason,
        }))?;
    } else {
        println!("{reason}");
    }
    Ok(Some(Outcome::NoSolution))
}

/// Checks `--theta0` against [`clampwise::limits::MAX_ABS_ANGLE_DEG`] (shared with
/// `simulate`).
pub fn check_theta0(theta0: f64) -> Result<()> {
    use clampwise::limits::{flag_in_range, MAX_ABS_ANGLE_DEG};
    flag_in_range("--theta0", theta0, -MAX_ABS_ANGLE_DEG, MAX_ABS_ANGLE_DEG)
}

/// Runs `clampwise reactive`.
pub fn run(args: Args) -> Result<Outcome> {
    use clampwise::limits;
    check_theta0(args.theta0)?;
    if let Some((dx, dy)) = args.offset {
        let m = limits::MAX_GRIPPER_LENGTH_MM;
        limits::flag_in_range("--offset (x, mm)", dx, -m, m)?;
        limits::flag_in_range("--offset (y, mm)", dy, -m, m)?;
    }
    let part = clampwise::part::load_profile_or_section_with(
        &args.part,
        args.section_z,
        &args.step.options(),
    )?;
    match args.gripper {
        GripperKind::ParallelJaw => {}
        other => return run_fingers(&args, &part, other),
    }
    let cfg = args.jaws.config(None)?;
    let mut start = default_start(&part, MM_PER_M, &cfg, args.theta0);
    if let Some((dx, dy)) = args.offset {
        start.x += dx;
        start.y += dy;
    }
    if let Some(w) = args.width {
        if !(w.is_finite() && w > 0.0 && w <= cfg.max_width) {
            return Err(Error::Usage(format!(
                "--width must be in (0, {}] mm",
                cfg.max_width
            )));
        }
        start.w = w;
    }
    let mm: Vec<_> = part.vertices().iter().map(|v| v * MM_PER_M).collect();
    if let Some(o) = refuse(&args.part, &mm, &cfg, args.json)? {
        return Ok(o);
    }
    let opts = RunOptions {
        direction: if args.direction == Dir::Cw { -1.0 } else { 1.0 },
        ..RunOptions::default()
    };
    let run = simulate_direct(&part, MM_PER_M, cfg.clone(), start, &opts);

    // The exact prediction (Thm 5.1.1) from the diameter function.
    let d = DiameterFunction::new(&mm)
        .ok_or_else(|| Error::input(&args.part, "", "the part has no area"))?;
    let h = cfg.d12();
    let walk = d.walk(args.theta0.to_radians(), opts.direction, h);
    let tol = 0.1 * h + VALLEY_TOLERANCE_STEPS * cfg.linear_step;
    let (lo, hi) = d.valley(walk.minimum, h + tol);
    let tf = run.final_pose.c.to_radians();
    let in_valley = run.stopped() && tf >= lo - 1e-6 && tf <= hi + 1e-6;

    if let Some(p) = &args.trace {
        write_atomic(p, &trace_csv(&run.transitions))?;
    }
    if let Some(p) = &args.svg {
        write_atomic(p, &run_svg(&mm, &cfg, &run.transitions, 6))?;
    }
    if let Some(p) = &args.emit {
        let settings = ProgramSettings {
            part_name: args.part.display().to_string(),
            ..ProgramSettings::default()
        };
        let text = write_program(&cfg, start, &opts, &settings, MM_PER_M, None)?;
        write_atomic(p, &text)?;
    }
    let fp = run.final_pose;
    let wrap = |c: f64| {
        let w = c.rem_euclid(360.0);
        if w >= 360.0 - 5e-10 {
            0.0
        } else {
            w
        }
    };
    let ending = match run.ending {
        Ending::Stopped => "stopped",
        Ending::NoPart => "no_part",
        Ending::IterationLimit => "iteration_limit",
        Ending::StepBudget => "step_budget",
        Ending::Round => "round",
    };
    if args.json {
        let v = serde_json::json!({
            "gripper": "parallel-jaw",
            "final_orientation_deg": round9(wrap(fp.c)),
            "final_width": round9(fp.w / MM_PER_M),
            "final_width_mm": round9(fp.w),
            "final_center_mm": [round9(fp.x), round9(fp.y)],
            "transitions": run.transitions.len(),
            "reversed": run.reversed,
            "stopped": run.stopped(),
            "ending": ending,
            "forced_closes": run.forced_closes,
            "iterations": run.iterations,
            "ticks": run.ticks,
            "d12_mm": round9(h),
            "start": pose_json(&start),
            "predicted": {
                "minimum_deg": round9(wrap(walk.minimum.to_degrees())),
                "minimum_diameter_mm": round9(walk.minimum_value),
                "valley_deg": [round9(lo.to_degrees()), round9(hi.to_degrees())],
                "final_in_valley": in_valley,
            },
        });
        super::print_json(&v)?;
    } else {
        println!(
            "parallel-jaw run on {}: {} after {} transitions{}",
            args.part.display(),
            ending.replace('_', " "),
            run.transitions.len(),
            if run.reversed {
                " (direction reversed once)"
            } else {
                ""
            }
        );
        println!(
            "final orientation {:.3}°, jaw opening {:.3} mm, centre ({:.3}, {:.3}) mm",
            wrap(fp.c),
            fp.w,
            fp.x,
            fp.y
        );
        println!(
            "diameter function: nearest valley of height D12 = {:.3} mm around {:.3}° (d = {:.3} mm); final orientation {} it",
            h,
            wrap(walk.minimum.to_degrees()),
            walk.minimum_value,
            if in_valley { "inside" } else { "NOT inside" }
        );
    }
    Ok(if run.stopped() {
        Outcome::Success
    } else {
        if !args.json {
            println!("no grasp: {}", ending.replace('_', " "));
            if run.ending == Ending::StepBudget {
                println!(
                    "the simulation passed its step budget of {} control ticks (derived from the part's hull, the jaw opening and the control ticks) and was stopped",
                    step_budget(&mm, &cfg)
                );
            }
        }
        Outcome::NoSolution
    })
}

/// Rounds to 9 decimals for stable JSON.
pub fn round9(v: f64) -> f64 {
    let r = (v * 1e9).round() / 1e9;
    if r == 0.0 {
        0.0
    } else {
        r
    }
}

/// A pose as JSON (mm, degrees).
pub fn pose_json(p: &Pose) -> serde_json::Value {
    serde_json::json!({"x_mm": round9(p.x), "y_mm": round9(p.y), "orientation_deg": round9(p.c), "width_mm": round9(p.w)})
}

/// The three- and two-finger runs (§5.2), on the part's convex hull (mm).
fn run_fingers(args: &Args, part: &clampwise::part::Polygon, kind: GripperKind) -> Result<Outcome> {
    use clampwise::gripper::three_finger::{run_equilateral, run_three_finger, Convex};
    use clampwise::gripper::two_finger::run_two_finger;
    let mm: Vec<_> = part.vertices().iter().map(|v| v * MM_PER_M).collect();
    let poly =
        Convex::new(&mm).ok_or_else(|| Error::input(&args.part, "", "the part has no area"))?;
    let centre = part.centroid() * MM_PER_M;
    let convex = part.is_convex();
    let pt = |p: &nalgebra::Vector2<f64>| [round9(p.x), round9(p.y)];
    let gamma = args.theta0.to_radians();
    let (value, ok) = if kind == GripperKind::ThreeFinger {
        let r = run_three_finger(&poly, centre, gamma).ok_or_else(|| {
            Error::numeric("three-finger walk", "phase 1 found no enclosing triangle")
        })?;
        let decreasing = r.steps.windows(2).all(|w| w[1].area < w[0].area);
        let eq = run_equilateral(&poly, poly.alpha(&r.contacts[0]), 360);
        let v = serde_json::json!({
            "gripper": "three-finger",
            "convex_input": convex,
            "converged": r.converged,
            "area_mm2": round9(r.area),
            "triangle_mm": r.triangle.iter().map(pt).collect::<Vec<_>>(),
            "fingers_mm": r.points.iter().map(pt).collect::<Vec<_>>(),
            "ratios": r.ratios.iter().map(|x| round9(*x)).collect::<Vec<_>>(),
            "phase1_moves": r.phase1_moves,
            "steps": r.steps.len(),
            "area_decreasing": decreasing,
            "equilateral": eq.map(|e| serde_json::json!({
                "alpha0_deg": round9(e.alpha0.to_degrees()),
                "area_mm2": round9(e.area),
                "triangle_mm": e.triangle.iter().map(pt).collect::<Vec<_>>(),
                "fingers_mm": e.points.iter().map(pt).collect::<Vec<_>>(),
            })),
        });
        (v, r.converged)
    } else {
        let r = run_two_finger(&poly, centre, gamma).ok_or_else(|| {
            Error::numeric("two-finger walk", "no double normal found in a full turn")
        })?;
        let v = serde_json::json!({
            "gripper": "two-finger",
            "convex_input": convex,
            "f0_mm": pt(&r.p0),
            "f1_mm": pt(&r.p1),
            "axis_deg": round9(r.alpha.to_degrees().rem_euclid(360.0)),
            "distance_mm": round9(r.distance),
            "f1_misalignment_deg": round9(r.f1_misalignment.to_degrees()),
            "evaluations": r.evaluations,
        });
        (v, true)
    };
    if args.json {
        super::print_json(&value)?;
    } else {
        if !convex {
            println!("note: the part is not convex; the fingers follow its convex hull");
        }
        println!(
            "{}",
            serde_json::to_string_pretty(&value).unwrap_or_default()
        );
    }
    Ok(if ok {
        Outcome::Success
    } else {
        Outcome::NoSolution
    })
}
