//! `clampwise simulate`: run a gripper program against a part.

use super::reactive::{parse_pair, pose_json, refuse, round9, GripperArgs, MM_PER_M};
use super::Outcome;
use clampwise::doc::common::write_atomic;
use clampwise::gripper::interp::{load_program, run_program};
use clampwise::gripper::parallel_jaw::{home, Gripper, Pose};
use clampwise::gripper::program::{GripperHeader, IoMap};
use clampwise::part::Polygon;
use clampwise::{Error, Result};
use nalgebra::Vector2;
use std::collections::BTreeMap;
use std::path::PathBuf;

/// Parses `NAME=LINE`.
fn parse_io(s: &str) -> std::result::Result<(String, u32), String> {
    let (name, line) = s
        .split_once('=')
        .ok_or_else(|| format!("expected `NAME=LINE`, got `{s}`"))?;
    let line = line
        .trim()
        .parse::<u32>()
        .map_err(|e| format!("`{line}`: {e}"))?;
    Ok((name.trim().to_string(), line))
}

/// Arguments of `clampwise simulate`.
#[derive(clap::Args)]
pub struct Args {
    /// The program (RS-274/NGC in clampwise's gripper dialect, see formats/program.md).
    program: PathBuf,
    /// The part: polygon JSON or DXF profile, or a mesh/URDF cut at `--section-z`.
    #[arg(long)]
    part: PathBuf,
    /// How the part actually lies: turned by this many degrees (CCW) about its origin.
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    theta0: f64,
    /// Work position of the part origin (mm), as `X,Y`.
    #[arg(long, value_parser = parse_pair, allow_hyphen_values = true)]
    pick: Option<(f64, f64)>,
    /// The gripper; a program that carries its gripper (a header of `#<gripper_…>`
    /// parameters) sets the geometry, and a flag that contradicts it is refused.
    #[command(flatten)]
    jaws: GripperArgs,
    /// Controller line of a signal, as `NAME=LINE` (repeatable; the job's `[gripper] io`;
    /// names as in formats/program.md).
    #[arg(long, value_parser = parse_io, value_name = "NAME=LINE")]
    io: Vec<(String, u32)>,
    /// Height of the cross-section of a mesh part (m, part frame).
    #[arg(long, allow_negative_numbers = true)]
    section_z: Option<f64>,
    #[command(flatten)]
    step: super::step_args::StepArgs,
    /// Write the program's transition log (its LOG lines) as CSV.
    #[arg(long)]
    trace: Option<PathBuf>,
    /// Print exactly one JSON object on stdout.
    #[arg(long)]
    json: bool,
}

/// Runs `clampwise simulate`.
pub fn run(args: Args) -> Result<Outcome> {
    use clampwise::limits;
    super::reactive::check_theta0(args.theta0)?;
    if let Some((x, y)) = args.pick {
        let m = limits::MAX_ABS_COORDINATE;
        limits::flag_in_range("--pick (x, mm)", x, -m, m)?;
        limits::flag_in_range("--pick (y, mm)", y, -m, m)?;
    }
    let part = clampwise::part::load_profile_or_section_with(
        &args.part,
        args.section_z,
        &args.step.options(),
    )?;
    let part = if args.theta0 != 0.0 {
        let (s, c) = args.theta0.to_radians().sin_cos();
        let vs: Vec<Vector2<f64>> = part
            .vertices()
            .iter()
            .map(|v| Vector2::new(c * v.x - s * v.y, s * v.x + c * v.y))
            .collect();
        Polygon::new(vs).map_err(|e| Error::input(&args.part, "", e.to_string()))?
    } else {
        part
    };
    let prog = load_program(&args.program)?;
    let header = GripperHeader::read(&prog)?;
    let file = args.program.display().to_string();
    let cfg = args
        .jaws
        .config(header.as_ref().map(|h| (&h.0, file.as_str())))?;
    let mm_per_unit = header.as_ref().map_or(MM_PER_M, |h| h.0.mm_per_part_unit);
    let mm: Vec<_> = part.vertices().iter().map(|v| v * mm_per_unit).collect();
    if let Some(o) = refuse(&args.part, &mm, &cfg, args.json)? {
        return Ok(o);
    }
    let overrides: BTreeMap<String, u32> = args.io.iter().cloned().collect();
    let io = IoMap::default()
        .with_overrides(&overrides)
        .map_err(|problems| {
            let msg: Vec<String> = problems
                .iter()
                .map(|p| {
                    format!(
                        "--io {}: {}",
                        p.place.trim_start_matches("gripper.io."),
                        p.message
                    )
                })
                .collect();
            Error::Usage(msg.join("; "))
        })?;
    // The part lies at the pick site; the simulator works in work coordinates (as the
    // direct run of `plan` does), and poses are reported relative to the part origin.
    let pick = args.pick.unwrap_or((0.0, 0.0));
    let mut g = Gripper::placed(
        &part,
        mm_per_unit,
        Vector2::new(pick.0, pick.1),
        cfg.clone(),
        home(&cfg),
    );
    let mut out = run_program(&prog, &mut g, &io, (0.0, 0.0))?;
    let from_pick = |p: &mut Pose| {
        p.x -= pick.0;
        p.y -= pick.1;
    };
    from_pick(&mut out.final_pose);
    if let Some(p) = out.grasp.as_mut() {
        from_pick(p);
    }
    if let Some(p) = &args.trace {
        let mut s = out.log.join("\n");
        s.push('\n');
        write_atomic(p, &s)?;
    }
    let param = |n: &str| out.parameters.iter().find(|p| p.0 == n).map(|p| p.1);
    let held = out.grasp.unwrap_or(out.final_pose);
    let transitions = out
        .log
        .iter()
        .filter(|l| l.split(',').all(|f| f.trim().parse::<f64>().is_ok()))
        .count();
    let stopped = out.grasp.is_some();
    let wrap = |c: f64| {
        let w = c.rem_euclid(360.0);
        if w >= 360.0 - 5e-10 {
            0.0
        } else {
            w
        }
    };
    if args.json {
        let v = serde_json::json!({
            "final_orientation_deg": round9(wrap(held.c)),
            "final_width": round9(held.w / MM_PER_M),
            "final_width_mm": round9(held.w),
            "final_center_mm": [round9(held.x), round9(held.y)],
            "transitions": transitions,
            "reversed": param("e8").is_some_and(|v| v >= 1.0),
            "stopped": stopped,
            "done": param("done"),
            "end_pose": pose_json(&out.final_pose),
            "end_z_mm": round9(out.final_z),
            "messages": out.messages,
            "blocks": out.blocks,
            "over_step_budget": out.over_budget,
            "gripper": {
                "beam_spacing_mm": cfg.beam_spacing,
                "beam_inset_mm": cfg.beam_inset,
                "jaw_length_mm": cfg.jaw_length,
                "max_width_mm": cfg.max_width,
                "from_program_header": header.is_some(),
            },
        });
        super::print_json(&v)?;
    } else {
        println!(
            "{}: {} blocks, {} transitions logged, {}",
            args.program.display(),
            out.blocks,
            transitions,
            if stopped { "part grasped" } else { "no grasp" }
        );
        println!(
            "grasp orientation {:.3}°, jaw opening {:.3} mm, centre ({:.3}, {:.3}) mm",
            wrap(held.c),
            held.w,
            held.x,
            held.y
        );
        for m in &out.messages {
            println!("message: {m}");
        }
    }
    Ok(if stopped {
        Outcome::Success
    } else {
        Outcome::NoSolution
    })
}
