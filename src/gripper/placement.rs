//! The gripper program of a plan: acquisition of the gripped part by Algorithm 1 and its
//! placement at the planned pose (`program.ngc`), with the figures the report draws.
//!
//! # Frames and units
//! - The **work frame** of the program is the layout's table frame in millimetres: X/Y as
//!   in `layout.json` (× 1000), Z = 0 on the table top.
//! - The part waits at the **pick site** resting as it rests in the layout, but with its
//!   yaw taken out (its axes parallel to the table's): its origin at the job's
//!   `gripper.pick` X/Y and at the height it has in the layout. The gripper works in this
//!   *pick frame*; its cross-section at the jaw height is the planar part of Algorithm 1.
//! - The **placement** moves the part origin to the layout's X/Y/Z and turns it by the
//!   layout's yaw (C = acquired jaw orientation + yaw).
//! - Job lengths are in `mechanics.units`, the layout in metres, the gripper in millimetres.
//!
//! # What keeps the program from being written
//! A feasible layout gets no program, but a [`GripperProblem`] in the layout, when
//! - the gripper cannot grasp the part ([`crate::gripper::feasibility::refusal`]: wider than
//!   the jaws, smaller than the beams, a valley the beams cannot resolve),
//! - the simulated acquisition does not end in a grasp, or
//! - the held part, lifted to the safe height, runs into a fixture element on its straight
//!   `G0` from pick to place ([`crate::gripper::clearance`]): every element solid whose top
//!   is above the part's lowest point then, against the part's footprint seen from above.

use std::f64::consts::PI;
use std::path::Path;

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector2, Vector3};

use crate::doc::job::{BodyRef, Direction, GripperSpec, JobDoc};
use crate::doc::layout::{
    ElementSolid, GripperProblem, GripperProblemKind, GripperResult, GripperTraceRow,
    LayoutElement, LayoutPart, TransferHit,
};
use crate::gripper::clearance::{transfer_collisions, Obstacle, Transfer};
use crate::gripper::diameter::DiameterFunction;
use crate::gripper::feasibility::refusal;
use crate::gripper::parallel_jaw::{
    start_width, Ending, GripperConfig, DEFAULT_BEAM_SPACING, DEFAULT_JAW_LENGTH,
};
use crate::gripper::program::{
    gripper_program, num, IoMap, PickSite, PlaceTarget, ProgramSettings,
};
use crate::part::TriMesh;
use crate::{Error, Result};

/// Millimetres per metre (the layout is in metres, the gripper program in millimetres).
pub const MM_PER_M: f64 = 1000.0;
/// Default largest jaw opening as a multiple of the part's largest width at the jaw height.
pub const DEFAULT_OPENING_FACTOR: f64 = 1.5;
/// Default clearance (mm) of the held part's bottom, at the safe height, over the part's own
/// top and over the tallest element of the fixture.
pub const SAFE_CLEARANCE_MM: f64 = 20.0;
/// Samples of the diameter function over [0°, 180°) in the layout (every half degree).
pub const DIAMETER_SAMPLES: usize = 360;
/// Control ticks per beam spacing: a translation or a closing moves D / this per tick.
pub const TICKS_PER_BEAM_SPACING: f64 = 20.0;
/// Largest distance (mm) any point of the held part moves between two poses the transfer
/// check looks at ([`crate::gripper::clearance::transfer_collisions`]).
pub const TRANSFER_STEP_MM: f64 = 0.5;
/// Element solids are shrunk by this (mm) for the transfer check, so that an element that
/// only touches the placed part (a locator against its face) is not a collision; cylinders
/// become 32-gons containing the circle this much smaller.
pub const TOUCH_MM: f64 = 0.05;
/// Sides of the polygon a cylinder's footprint becomes.
const CYLINDER_SIDES: usize = 32;
/// Lengths in the layout are rounded to 1 / this (metres), as the planner rounds them.
const LENGTH_STEPS: f64 = 1e12;
/// Angles in the layout are rounded to 1 / this (degrees).
const ANGLE_STEPS: f64 = 1e9;

/// The planned layout as the gripper sees it: the parts placed on the table.
#[derive(Debug, Clone, Copy)]
pub struct PlacedParts<'a> {
    /// True when the layout is feasible (an infeasible layout has no pose to place in).
    pub feasible: bool,
    /// The layout's parts with their poses.
    pub parts: &'a [LayoutPart],
    /// Body meshes in the table frame (body order).
    pub world_meshes: &'a [TriMesh],
    /// The layout's elements (what the held part must clear on its way in).
    pub elements: &'a [LayoutElement],
}

/// What the gripper stage of a plan produced.
#[derive(Debug, Clone, PartialEq)]
pub enum GripperOutcome {
    /// The layout is infeasible: there is no pose to place the part in.
    NoPlacement,
    /// The program text and the layout's summary of it.
    Program(String, GripperResult),
    /// No program: the gripper cannot do it (recorded in the layout).
    Problem(GripperProblem),
}

/// The program text and its summary for the job's `[gripper]`, or why there is none (an
/// infeasible layout; a part the gripper cannot grasp; a transfer into the fixture).
pub fn gripper_outputs(
    placed: &PlacedParts<'_>,
    job: &JobDoc,
    job_file: &Path,
) -> Result<GripperOutcome> {
    let Some(spec) = &job.gripper else {
        return Err(Error::input(
            job_file,
            "outputs.files",
            "program.ngc needs a [gripper] section",
        )
        .with_hint("add a [gripper] section or leave program.ngc out of outputs.files"));
    };
    if !placed.feasible {
        return Ok(GripperOutcome::NoPlacement);
    }
    let units = job.mechanics.units;
    let unit_name = units.name();
    let mm_per_job = units.metres() * MM_PER_M;
    let bad = |field: &str, msg: String, hint: String| {
        Error::input(job_file, format!("gripper.{field}"), msg).with_hint(hint)
    };
    let in_job = |mm: f64| format!("{} {unit_name}", short(mm / mm_per_job));

    let lp = gripped_part(placed.parts, spec, job_file)?;
    let pose = &lp.pose;
    let origin = Vector3::from(pose.xyz);
    let yaw = pose.rpy[2];

    // The part at the pick site: yaw removed, origin over the work origin, same height.
    let unyaw = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), -yaw);
    let shift = unyaw * (-origin) + Vector3::new(0.0, 0.0, origin.z);
    let to_pick = Isometry3::from_parts(Translation3::from(shift), unyaw);
    let meshes: Vec<TriMesh> = lp
        .bodies
        .iter()
        .filter_map(|&b| placed.world_meshes.get(b))
        .map(|m| m.transformed(&to_pick))
        .collect();
    let (lo, hi) = height_range(&meshes).ok_or_else(|| {
        Error::input(
            job_file,
            "gripper.part",
            format!("part `{}` has no geometry", lp.id),
        )
    })?;

    // The cross-section at the jaw height.
    let jaw_z = match spec.jaw_height {
        Some(h) => h * mm_per_job / MM_PER_M,
        None => 0.5 * (lo + hi),
    };
    let span = format!(
        "the part spans {} .. {} above the table as it rests",
        in_job(lo * MM_PER_M),
        in_job(hi * MM_PER_M)
    );
    if !(jaw_z > lo && jaw_z < hi) {
        return Err(bad(
            "jaw_height",
            format!(
                "is {}: the jaws would not reach the part ({span})",
                in_job(jaw_z * MM_PER_M)
            ),
            "leave it out (the middle of the part's height) or give a height inside the part"
                .into(),
        ));
    }
    let section = meshes
        .iter()
        .flat_map(|m| m.cross_section(jaw_z))
        .max_by(|a, b| a.area().total_cmp(&b.area()))
        .ok_or_else(|| {
            bad(
                "jaw_height",
                format!(
                    "the plane {} above the table does not cut part `{}` in a closed outline ({span})",
                    in_job(jaw_z * MM_PER_M),
                    lp.id
                ),
                "choose a height where the part has a solid cross-section".into(),
            )
        })?;
    let mm: Vec<Vector2<f64>> = section.vertices().iter().map(|v| v * MM_PER_M).collect();
    let diam = DiameterFunction::new(&mm).ok_or_else(|| {
        bad(
            "jaw_height",
            "the cross-section there has no area".into(),
            "choose another height".into(),
        )
    })?;
    let dmax = diam
        .local_maxima()
        .iter()
        .map(|c| c.value)
        .fold(0.0, f64::max);

    // The gripper.
    let beam_spacing = spec
        .beam_spacing
        .map_or(DEFAULT_BEAM_SPACING, |b| b * mm_per_job);
    let mut cfg = GripperConfig {
        beam_spacing,
        linear_step: beam_spacing / TICKS_PER_BEAM_SPACING,
        ..GripperConfig::default()
    };
    let need = start_width(dmax, &cfg);
    // Jaws long enough for their beams to span the part in every orientation; defaults
    // rounded up to whole micrometres.
    let up = |mm: f64| (mm * MM_PER_M).ceil() / MM_PER_M;
    cfg.jaw_length = DEFAULT_JAW_LENGTH.max(up(need));
    cfg.max_width = spec
        .jaw_max_width
        .map_or(up((DEFAULT_OPENING_FACTOR * dmax).max(need)), |w| {
            w * mm_per_job
        });
    if let Some((field, msg)) = cfg.problems().into_iter().next() {
        let field = if field == "max_width" {
            "jaw_max_width"
        } else {
            field
        };
        return Err(bad(
            field,
            msg,
            "give a positive size in mechanics.units".into(),
        ));
    }
    if cfg.max_width < need {
        return Err(bad(
            "jaw_max_width",
            format!(
                "is {}: part `{}` is up to {} wide at the jaw height, and with both jaws' beams the jaws must open to {}",
                in_job(cfg.max_width),
                lp.id,
                in_job(dmax),
                in_job(need)
            ),
            format!(
                "leave it out (1.5 × the part's width) or give at least {}",
                in_job(need)
            ),
        ));
    }
    if let Some(r) = refusal(&mm, &cfg) {
        return Ok(GripperOutcome::Problem(GripperProblem {
            part: lp.id.clone(),
            kind: GripperProblemKind::Refused,
            reason: format!(
                "the gripper cannot grasp part `{}` at its cross-section {} above the table: {r}",
                lp.id,
                in_job(jaw_z * MM_PER_M)
            ),
            collisions: Vec::new(),
        }));
    }
    let io = IoMap::default()
        .with_overrides(&spec.io)
        .map_err(|problems| {
            let first = &problems[0];
            let more: Vec<String> = problems[1..]
                .iter()
                .map(|q| format!("{}: {}", q.place, q.message))
                .collect();
            let message = if more.is_empty() {
                first.message.clone()
            } else {
                format!("{} (also {})", first.message, more.join("; "))
            };
            Error::input(job_file, first.place.clone(), message).with_hint(format!(
                "signals are {}; lines 0–{}",
                IoMap::NAMES.join(", "),
                crate::gripper::program::MAX_IO_INDEX
            ))
        })?;

    // Heights (mm above the table) and the pick site.
    let top = hi * MM_PER_M;
    // By default the held part's bottom passes SAFE_CLEARANCE_MM over its own top and over
    // the tallest element of the fixture it goes into.
    let obstacles = obstacles(placed.elements);
    let tallest = obstacles.iter().map(|o| o.top).fold(top, f64::max);
    let safe_z = match spec.safe_height {
        Some(h) => h * mm_per_job,
        None => tallest + (jaw_z - lo) * MM_PER_M + SAFE_CLEARANCE_MM,
    };
    if safe_z <= top {
        return Err(bad(
            "safe_height",
            format!(
                "is {}, not above the top of the part at {}",
                in_job(safe_z),
                in_job(top)
            ),
            "leave it out (clear of the part when held) or give a greater height".into(),
        ));
    }
    let pick_xy = spec.pick.unwrap_or([0.0, 0.0]);
    let pick = PickSite {
        x: pick_xy[0] * mm_per_job,
        y: pick_xy[1] * mm_per_job,
        z: origin.z * MM_PER_M,
    };
    let place = PlaceTarget {
        x: origin.x,
        y: origin.y,
        orientation_deg: clean(yaw.to_degrees(), ANGLE_STEPS),
        z: origin.z,
    };
    let grip_height = (jaw_z - origin.z) * MM_PER_M;
    let direction = match spec.direction {
        Direction::Ccw => 1.0,
        Direction::Cw => -1.0,
    };
    let tilted = pose.rpy[0] != 0.0 || pose.rpy[1] != 0.0;
    let mut notes = vec![
        format!(
            "Part {}: gripped at its cross-section {} mm above the table, {} mm above the part origin.",
            lp.id,
            num(jaw_z * MM_PER_M),
            num(grip_height)
        ),
        format!(
            "Pick site: the part origin at X{} Y{} Z{}, resting as in the layout with its axes parallel to the table's{}.",
            num(pick.x),
            num(pick.y),
            num(pick.z),
            if tilted { " (turned onto its resting face)" } else { "" }
        ),
        format!(
            "Placement target: the pose of part {} in layout.json, origin and yaw.",
            lp.id
        ),
    ];
    if !tilted {
        let io_args: String = spec
            .io
            .iter()
            .map(|(name, line)| format!(" --io {name}={line}"))
            .collect();
        notes.push(format!(
            "Check: clampwise simulate program.ngc --part {} --section-z {} --beam-spacing {} --max-width {} --jaw-length {} --pick {},{}{io_args}",
            lp.source,
            num(jaw_z - origin.z),
            num(cfg.beam_spacing),
            num(cfg.max_width),
            num(cfg.jaw_length),
            num(pick.x),
            num(pick.y)
        ));
    }
    let settings = ProgramSettings {
        io,
        safe_z,
        grip_height,
        pick,
        part_name: lp.id.clone(),
        notes,
        ..ProgramSettings::default()
    };
    let gp = gripper_program(
        &section,
        MM_PER_M,
        &cfg,
        spec.theta0,
        direction,
        &settings,
        Some(&place),
    )?;
    if gp.run.ending != Ending::Stopped {
        return Ok(GripperOutcome::Problem(GripperProblem {
            part: lp.id.clone(),
            kind: GripperProblemKind::NoGrasp,
            reason: format!(
                "the simulated acquisition of part `{}` did not end in a grasp ({}) after {} transitions: the program would not pick the part",
                lp.id,
                ending_words(gp.run.ending),
                gp.run.transitions.len()
            ),
            collisions: Vec::new(),
        }));
    }

    // The transfer at the safe height: from the grasp to over the placement.
    let fp = gp.run.final_pose;
    let (gx, gy) = (fp.x - pick.x, fp.y - pick.y);
    let phi = place.orientation_deg.to_radians();
    let (tx, ty) = (origin.x * MM_PER_M, origin.y * MM_PER_M);
    let transfer = Transfer {
        from: Vector2::new(fp.x, fp.y),
        from_c: fp.c,
        to: Vector2::new(
            tx + gx * phi.cos() - gy * phi.sin(),
            ty + gx * phi.sin() + gy * phi.cos(),
        ),
        to_c: fp.c + place.orientation_deg,
        bottom: lo * MM_PER_M + (safe_z - jaw_z * MM_PER_M),
    };
    let footprint: Vec<Vector2<f64>> = meshes
        .iter()
        .flat_map(|m| m.vertices.iter())
        .map(|v| Vector2::new(v.x * MM_PER_M + pick.x, v.y * MM_PER_M + pick.y))
        .collect();
    let mut hits = transfer_collisions(&footprint, &transfer, &obstacles, TRANSFER_STEP_MM);
    // An element of several solids is hit once: where the first of them is.
    let mut seen = std::collections::BTreeSet::new();
    hits.retain(|h| seen.insert(h.id.clone()));
    if !hits.is_empty() {
        let tallest = obstacles
            .iter()
            .filter(|o| hits.iter().any(|h| h.id == o.id))
            .map(|o| o.top)
            .fold(f64::NEG_INFINITY, f64::max);
        let clear_z = tallest + (jaw_z - lo) * MM_PER_M;
        let names: Vec<String> = hits
            .iter()
            .map(|h| {
                format!(
                    "{} ({} above the part's bottom, {:.0} % of the way)",
                    h.id,
                    in_job(h.overlap_height),
                    100.0 * h.at
                )
            })
            .collect();
        return Ok(GripperOutcome::Problem(GripperProblem {
            part: lp.id.clone(),
            kind: GripperProblemKind::TransferCollision,
            reason: format!(
                "the held part `{}` runs into {} on its way from the pick site to the fixture at the safe height {} (its bottom at {}): raise gripper.safe_height above {}, or move gripper.pick",
                lp.id,
                names.join(", "),
                in_job(safe_z),
                in_job(transfer.bottom),
                in_job(clear_z)
            ),
            collisions: hits
                .iter()
                .map(|h| TransferHit {
                    element: h.id.clone(),
                    at: clean(h.at, ANGLE_STEPS),
                    centre: [m_of(h.centre.x), m_of(h.centre.y)],
                    overlap_height: m_of(h.overlap_height),
                })
                .collect(),
        }));
    }
    let result = summary(&gp.run, &diam, &cfg, &lp.id, spec, direction);
    Ok(GripperOutcome::Program(gp.text, result))
}

/// Millimetres to the layout's metres, rounded as the layout rounds lengths.
fn m_of(mm: f64) -> f64 {
    clean(mm / MM_PER_M, LENGTH_STEPS)
}

/// How a run ended, for a message.
fn ending_words(e: Ending) -> &'static str {
    match e {
        Ending::Stopped => "stopped in a grasp orientation",
        Ending::NoPart => "the jaws closed without a beam changing: no part between them",
        Ending::IterationLimit => "the iteration limit was reached",
        Ending::StepBudget => "the step budget was exhausted",
        Ending::Round => "the part is round at the jaws' height: no valley to stop in",
    }
}

/// The layout's elements as obstacles of the transfer (table frame, mm): each solid's
/// footprint, shrunk by [`TOUCH_MM`], with the height of its top.
pub fn obstacles(elements: &[LayoutElement]) -> Vec<Obstacle> {
    let mut out = Vec::new();
    for e in elements {
        let a = e.orientation_deg.to_radians();
        let (ca, sa) = (a.cos(), a.sin());
        let base = Vector2::new(e.position[0], e.position[1]) * MM_PER_M;
        let world = |x: f64, y: f64| base + Vector2::new(ca * x - sa * y, sa * x + ca * y);
        for s in &e.solids {
            let (footprint, top) = match *s {
                ElementSolid::Cylinder {
                    radius,
                    height,
                    center,
                } => {
                    let r = radius * MM_PER_M - TOUCH_MM;
                    if r <= 0.0 {
                        continue;
                    }
                    // A regular polygon whose inscribed circle has radius r.
                    let rv = r / (PI / CYLINDER_SIDES as f64).cos();
                    let (cx, cy) = (center[0] * MM_PER_M, center[1] * MM_PER_M);
                    let pts = (0..CYLINDER_SIDES)
                        .map(|k| {
                            let t = 2.0 * PI * k as f64 / CYLINDER_SIDES as f64;
                            world(cx + rv * t.cos(), cy + rv * t.sin())
                        })
                        .collect();
                    (pts, (center[2] + 0.5 * height) * MM_PER_M)
                }
                ElementSolid::Box { size, center } => {
                    let hx = 0.5 * size[0] * MM_PER_M - TOUCH_MM;
                    let hy = 0.5 * size[1] * MM_PER_M - TOUCH_MM;
                    if hx <= 0.0 || hy <= 0.0 {
                        continue;
                    }
                    let (cx, cy) = (center[0] * MM_PER_M, center[1] * MM_PER_M);
                    let pts = [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)]
                        .iter()
                        .map(|(sx, sy)| world(cx + sx * hx, cy + sy * hy))
                        .collect();
                    (pts, (center[2] + 0.5 * size[2]) * MM_PER_M)
                }
            };
            out.push(Obstacle {
                id: e.id.clone(),
                footprint,
                top: top + e.position[2] * MM_PER_M,
            });
        }
    }
    out
}

/// The layout part the gripper picks: `gripper.part` as a part id or a body index (the
/// part owning that body), the first part by default.
fn gripped_part<'a>(
    parts: &'a [LayoutPart],
    spec: &GripperSpec,
    job_file: &Path,
) -> Result<&'a LayoutPart> {
    let found = match &spec.part {
        None => parts.first(),
        Some(BodyRef::Id(id)) => parts.iter().find(|lp| &lp.id == id),
        Some(BodyRef::Index(i)) => parts.iter().find(|lp| lp.bodies.contains(i)),
    };
    found.ok_or_else(|| {
        let ids: Vec<&str> = parts.iter().map(|lp| lp.id.as_str()).collect();
        Error::input(job_file, "gripper.part", "names no part of the layout")
            .with_hint(format!("parts are: {}", ids.join(", ")))
    })
}

/// Lowest and highest z of the meshes.
fn height_range(meshes: &[TriMesh]) -> Option<(f64, f64)> {
    meshes
        .iter()
        .filter_map(TriMesh::bounding_box)
        .map(|(a, b)| (a.z, b.z))
        .reduce(|x, y| (x.0.min(y.0), x.1.max(y.1)))
}

/// The layout's gripper section from the direct run (work coordinates) and the exact
/// diameter function.
fn summary(
    run: &crate::gripper::parallel_jaw::Run,
    diam: &DiameterFunction,
    cfg: &GripperConfig,
    part: &str,
    spec: &GripperSpec,
    direction: f64,
) -> GripperResult {
    let m = |mm: f64| clean(mm / MM_PER_M, LENGTH_STEPS);
    let deg = |d: f64| clean(d, ANGLE_STEPS);
    let fp = run.final_pose;
    let final_deg = wrap_deg(fp.c);
    let half_turn: Vec<[f64; 2]> = (0..DIAMETER_SAMPLES)
        .map(|i| {
            let t = PI * i as f64 / DIAMETER_SAMPLES as f64;
            [deg(t.to_degrees()), m(diam.eval(t))]
        })
        .collect();
    let crit = |cs: Vec<crate::gripper::diameter::Critical>| -> Vec<[f64; 2]> {
        cs.into_iter()
            .filter(|c| c.theta < PI)
            .map(|c| [deg(c.theta.to_degrees()), m(c.value)])
            .collect()
    };
    // Thm 5.1.1: the valley of height D12 around the minimum the search reaches from θ0,
    // shifted by half turns (d has period π) next to the final orientation.
    let h = cfg.d12();
    let walk = diam.walk(spec.theta0.to_radians(), direction, h);
    let (lo, hi) = diam.valley(walk.minimum, h);
    let (lo, hi) = (lo.to_degrees(), hi.to_degrees());
    let k = ((final_deg - 0.5 * (lo + hi)) / 180.0).round();
    let valley = [deg(lo + 180.0 * k), deg(hi + 180.0 * k)];
    GripperResult {
        program: "program.ngc".into(),
        part: part.to_string(),
        final_orientation_deg: deg(final_deg),
        width: m(fp.w),
        theta0_deg: spec.theta0,
        direction: match spec.direction {
            Direction::Ccw => "ccw".into(),
            Direction::Cw => "cw".into(),
        },
        transitions: run.transitions.len(),
        diameter: half_turn,
        minima: crit(diam.local_minima()),
        maxima: crit(diam.local_maxima()),
        valley_deg: Some(valley),
        trace: run
            .transitions
            .iter()
            .map(|t| GripperTraceRow {
                x: m(t.x),
                y: m(t.y),
                orientation_deg: deg(t.c),
                width: m(t.w),
                state: t.state,
            })
            .collect(),
    }
}

/// An angle in degrees in [0, 360).
fn wrap_deg(c: f64) -> f64 {
    let w = c.rem_euclid(360.0);
    if w >= 360.0 - 1.0 / ANGLE_STEPS {
        0.0
    } else {
        w
    }
}

/// `x` rounded to a multiple of 1 / `steps`, never −0 (deterministic text).
fn clean(x: f64, steps: f64) -> f64 {
    let r = (x * steps).round() / steps;
    if r == 0.0 || !r.is_finite() {
        0.0
    } else {
        r
    }
}

/// A number for a message: at most six decimals, trailing zeros dropped.
fn short(v: f64) -> String {
    let s = format!("{v:.6}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" {
        "0".into()
    } else {
        s.into()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rounding_and_wrapping() {
        assert_eq!(clean(-1e-15, LENGTH_STEPS), 0.0);
        assert_eq!(wrap_deg(-90.0), 270.0);
        assert_eq!(wrap_deg(360.0 - 1e-12), 0.0);
        assert_eq!(short(12.5), "12.5");
        assert_eq!(short(-0.0000001), "0");
    }
}
