//! `clampwise grasp2`: two-finger frictional grasps of a convex polyhedron (thesis §1.4.1).

use super::Outcome;
use clampwise::part::LoadOptions;
use clampwise::synth::grasp2::{two_finger_grasps, Grasp2Options};
use clampwise::{Error, Result};
use std::path::PathBuf;

/// Arguments of `clampwise grasp2`.
#[derive(clap::Args)]
pub struct Args {
    /// The part: STEP, STL, OBJ or URDF of one convex body.
    part: PathBuf,
    /// Coulomb friction coefficient μ (> 0).
    #[arg(long)]
    mu: f64,
    /// Edges of the inscribed pyramid that replaces each friction cone.
    #[arg(long, default_value_t = 32)]
    cone_points: usize,
    /// Print exactly one JSON object on stdout.
    #[arg(long)]
    json: bool,
    #[command(flatten)]
    step: super::step_args::StepArgs,
}

/// What `clampwise grasp2 --json` prints.
#[derive(serde::Serialize)]
struct Grasp2Json<'a> {
    /// The part file.
    part: String,
    /// Length unit of the coordinates.
    units: &'static str,
    /// Friction coefficient.
    mu: f64,
    /// Points per friction cone.
    cone_points: usize,
    /// Friction half-angle, degrees.
    friction_angle_deg: f64,
    /// Cone angle lost to the inscribed pyramids, degrees.
    cone_loss_deg: f64,
    /// Whether any pair admits a grasp.
    found: bool,
    /// Number of pairs.
    count: usize,
    /// The faces of the part.
    faces: &'a [clampwise::synth::grasp2::Face],
    /// The face pairs that admit a grasp.
    pairs: &'a [clampwise::synth::grasp2::FacePair],
}

/// Runs `clampwise grasp2`.
pub fn run(args: Args) -> Result<Outcome> {
    use clampwise::limits;
    limits::flag_in_range("--mu", args.mu, 0.0, limits::MAX_MU)?;
    limits::flag_count(
        "--cone-points",
        args.cone_points,
        3,
        limits::MAX_CONE_POINTS,
    )?;
    let assembly = clampwise::part::load(
        &args.part,
        &LoadOptions {
            step: args.step.options(),
            ..LoadOptions::default()
        },
    )?;
    let body = match assembly.bodies.as_slice() {
        [b] => b,
        [] => return Err(Error::input(&args.part, "", "the part has no bodies")),
        many => {
            return Err(Error::input(
                &args.part,
                "",
                format!("grasp2 needs one convex body, the file has {}", many.len()),
            )
            .with_hint("export the single part to grasp as its own STL/OBJ"))
        }
    };
    let opts = Grasp2Options {
        mu: args.mu,
        cone_points: args.cone_points,
    };
    let res = two_finger_grasps(&body.mesh, &opts).map_err(|e| {
        Error::input(&args.part, format!("body \"{}\"", body.name), e.to_string())
            .with_hint("grasp2 works on convex polyhedra with planar faces")
    })?;
    if args.json {
        let v = Grasp2Json {
            part: args.part.display().to_string(),
            units: "m",
            mu: args.mu,
            cone_points: args.cone_points,
            friction_angle_deg: res.friction_angle_deg,
            cone_loss_deg: res.cone_loss_deg,
            found: !res.pairs.is_empty(),
            count: res.pairs.len(),
            faces: &res.faces,
            pairs: &res.pairs,
        };
        super::print_json(&super::json_object(&v)?)?;
    } else if res.pairs.is_empty() {
        println!(
            "no pair of the {} faces admits a two-finger grasp with mu = {} (friction angle {:.3}°)",
            res.faces.len(),
            args.mu,
            res.friction_angle_deg
        );
    } else {
        println!(
            "{} face pairs admit a two-finger grasp with mu = {} (friction angle {:.3}°, cone loss {:.4}°):",
            res.pairs.len(),
            args.mu,
            res.friction_angle_deg,
            res.cone_loss_deg
        );
        for p in &res.pairs {
            println!(
                "  faces {} and {}: tilt {:.3}°, regions cover {:.1}% and {:.1}%; fingers at ({:.6}, {:.6}, {:.6}) and ({:.6}, {:.6}, {:.6}) m, margin {:.3}°",
                p.faces[0],
                p.faces[1],
                p.tilt_deg,
                100.0 * p.coverage[0],
                100.0 * p.coverage[1],
                p.recommended[0][0],
                p.recommended[0][1],
                p.recommended[0][2],
                p.recommended[1][0],
                p.recommended[1][1],
                p.recommended[1][2],
                p.margin_deg
            );
        }
    }
    Ok(if res.pairs.is_empty() {
        Outcome::NoSolution
    } else {
        Outcome::Success
    })
}
