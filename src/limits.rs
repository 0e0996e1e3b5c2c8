//! Bounds on every count, size and number a user can set, with the reason for each.
//!
//! Each bound is checked where the value is read (document validation, command-line
//! flags, part loaders) and a value past it is bad input (exit 2) naming the field, the
//! value and the bound. `formats/limits.md` lists them for users; keep the two in step.
//!
//! The bounds are generous for real work and tight enough that no accepted input makes a
//! command run for minutes, exhaust memory, overflow the stack or lose precision to NaN.

use crate::error::{Error, Result};

/// Largest friction discretization (points on the arc / rays per ring). The loss factor
/// is already cos(π/64) = 0.9988 there; more points only multiply the wrenches.
pub const MAX_CONE_POINTS: usize = 64;
/// Largest `placement.translation_samples` (per lattice cell and axis): the placement
/// search grows with its square.
pub const MAX_TRANSLATION_SAMPLES: usize = 32;
/// Smallest `placement.rotation_step`, degrees (360 orientations per resting face).
pub const MIN_ROTATION_STEP_DEG: f64 = 1.0;
/// Largest number of bores along one axis of a table (`extent`); 256 × 256 bores at a
/// 50 mm pitch is a 12.8 m table.
pub const MAX_TABLE_EXTENT: u32 = 256;
/// Largest number of vertices of a planar profile (polygon document, DXF after flattening).
pub const MAX_POLYGON_VERTICES: usize = 100_000;
/// Largest number of edges of a polygon `grasp3` searches: its sweep is quadratic in the
/// edges (about 1.5 s at 1000 edges on a loaded two-core machine).
pub const MAX_GRASP3_EDGES: usize = 1_000;
/// Largest number of vertices of a planar profile `plan` reads (after its arcs are
/// flattened): the pin and clamp contact search grows with the edges (about 4 ms per
/// vertex on a loaded two-core machine, and its memory faster), so 1000 vertices plan in
/// about 5 s.
pub const MAX_PLAN_PROFILE_VERTICES: usize = 1_000;
/// Largest number of edge-pair tests of the polygon simplicity check (profiles whose
/// edges crowd into a few grid cells; real profiles need about 10 per edge).
pub const MAX_SIMPLICITY_TESTS: usize = 50_000_000;
/// Largest number of triangles of one part mesh (STL, OBJ, URDF meshes together).
pub const MAX_MESH_TRIANGLES: usize = 1_000_000;
/// Largest nesting of `[...]`, unary signs and indirect parameters in one NGC expression.
pub const MAX_NGC_NESTING: usize = 64;
/// Longest NGC line in characters: LinuxCNC's interpreter reads at most 255 (`LINELEN`).
pub const MAX_NGC_LINE_CHARS: usize = 255;
/// Deepest XML element nesting in a URDF file (a URDF needs 5: robot, link, collision,
/// geometry, mesh); deeper nesting is not URDF and would exhaust the parser's stack.
pub const MAX_URDF_XML_DEPTH: usize = 64;
/// Largest number of links in one URDF (each link is a body of the assembly).
pub const MAX_URDF_LINKS: usize = 10_000;
/// Largest magnitude of a coordinate (points, poses, pick positions), in the document's
/// length unit.
pub const MAX_ABS_COORDINATE: f64 = 1e9;
/// Largest ratio of a contact's distance from its body's torque reference to the body's
/// characteristic length: beyond it the torque rows of the wrenches outweigh the force
/// rows by more than the LP solvers' precision allows.
pub const MAX_LEVER_RATIO: f64 = 1e6;
/// Smallest characteristic length, in the document's length unit.
pub const MIN_CHARACTERISTIC_LENGTH: f64 = 1e-9;
/// Largest magnitude of a force (N) or torque (N·m) component of a load or wrench.
pub const MAX_ABS_LOAD: f64 = 1e9;
/// Largest mass of a part, kg.
pub const MAX_MASS_KG: f64 = 1e6;
/// Largest density, kg/m³ (osmium is 22 590).
pub const MAX_DENSITY: f64 = 1e5;
/// Largest friction coefficient: the cone's half-angle is then 89.4°, friction is
/// effectively unbounded, and larger values only spoil the cone's conditioning.
pub const MAX_MU: f64 = 100.0;
/// Largest quality target ρ₀ (`cover --quality`, `goal.quality` is at most 1).
pub const MAX_QUALITY: f64 = 1e6;
/// Smallest beam spacing of a gripper, mm (the reactive search steps by a fraction of it).
pub const MIN_BEAM_SPACING_MM: f64 = 0.01;
/// Largest length of a gripper setting (jaw opening, jaw length, beam spacing,
/// heights), mm.
pub const MAX_GRIPPER_LENGTH_MM: f64 = 10_000.0;
/// Largest magnitude of a starting angle (`theta0`), degrees.
pub const MAX_ABS_ANGLE_DEG: f64 = 3600.0;
/// Largest number of noisy trials of a reactive simulation (`--samples`).
pub const MAX_SAMPLES: usize = 10_000;
/// Largest number of elements of a `max-scale` goal or a `cover --size`.
pub const MAX_ELEMENTS: usize = 1_000;
/// Largest triangle budget of one STEP file (`--step-max-triangles`, a job part's
/// `step_max_triangles`): about 1.5 GB of meshes; the default is 4 000 000.
pub const MAX_STEP_TRIANGLES: usize = 20_000_000;
/// Largest time budget of one STEP file, seconds (`--step-time-limit`, a job part's
/// `step_time_limit`); the default is 60 s.
pub const MAX_STEP_TIME_LIMIT_S: f64 = 3600.0;
/// Largest dimension of a wrench set document (`dim`): 16 spatial bodies.
pub const MAX_WRENCH_DIM: usize = 96;

/// The hint every bound message ends with.
pub const LIMITS_HINT: &str = "(hint: the bounds and their reasons are in formats/limits.md)";

/// A number for messages: plain when moderate, in exponent form when very large or small
/// (`1e308`, not 309 digits).
pub fn num(x: f64) -> String {
    if x != 0.0 && x.is_finite() && !(1e-4..1e7).contains(&x.abs()) {
        format!("{x:e}")
    } else {
        format!("{x}")
    }
}

/// `None` when `x` is finite and in `[lo, hi]`; else what is wrong with it, naming the bound.
pub fn range_problem(x: f64, lo: f64, hi: f64) -> Option<String> {
    let range = format!("[{}, {}]", num(lo), num(hi));
    if x.is_nan() {
        Some(format!(
            "not a number; it must be a finite number in {range}"
        ))
    } else if !x.is_finite() {
        Some(format!("is {x}; it must be a finite number in {range}"))
    } else if x < lo || x > hi {
        Some(format!(
            "is {}; it must be in {range} {LIMITS_HINT}",
            num(x)
        ))
    } else {
        None
    }
}

/// `None` when `|x| ≤ max` (and finite); else what is wrong with it.
pub fn magnitude_problem(x: f64, max: f64) -> Option<String> {
    if x.is_nan() {
        Some("not a number".into())
    } else if !x.is_finite() {
        Some("not a finite number".into())
    } else if x.abs() > max {
        Some(format!(
            "is {}; its magnitude must be at most {} {LIMITS_HINT}",
            num(x),
            num(max)
        ))
    } else {
        None
    }
}

/// `None` when `n ≤ max`; else what is wrong with it.
pub fn count_problem(n: usize, max: usize) -> Option<String> {
    (n > max).then(|| format!("is {n}; at most {max} are allowed {LIMITS_HINT}"))
}

/// Checks a command-line number: a usage error (exit 2) naming the flag when `x` is not
/// finite or outside `[lo, hi]`.
pub fn flag_in_range(flag: &str, x: f64, lo: f64, hi: f64) -> Result<()> {
    match range_problem(x, lo, hi) {
        None => Ok(()),
        Some(m) => Err(Error::Usage(format!("{flag}: {m}"))),
    }
}

/// Checks a command-line count: a usage error naming the flag when `n` is outside `[lo, hi]`.
pub fn flag_count(flag: &str, n: usize, lo: usize, hi: usize) -> Result<()> {
    if n < lo || n > hi {
        Err(Error::Usage(format!(
            "{flag}: is {n}; it must be in {lo}..={hi} {LIMITS_HINT}"
        )))
    } else {
        Ok(())
    }
}

/// The number of worker threads to use for a requested `-j`: at most the machine's cores
/// (with a warning on stderr when capped), at least one.
pub fn cap_threads(requested: usize) -> usize {
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    if requested > cores {
        eprintln!(
            "warning: -j {requested} is more than the {cores} cores of this machine; using {cores}"
        );
        cores
    } else {
        requested.max(1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn range_problems_name_the_bound() {
        assert!(range_problem(1.0, 0.0, 2.0).is_none());
        assert!(range_problem(3.0, 0.0, 2.0).unwrap().contains("[0, 2]"));
        assert!(range_problem(f64::NAN, 0.0, 2.0)
            .unwrap()
            .starts_with("not a number"));
        let m = magnitude_problem(1e308, MAX_ABS_LOAD).unwrap();
        assert!(m.starts_with("is 1e308;") && m.contains("1e9"), "{m}");
        assert!(count_problem(65, MAX_CONE_POINTS).unwrap().contains("64"));
        assert!(flag_in_range("--mu", 1e308, 0.0, MAX_MU)
            .unwrap_err()
            .to_string()
            .starts_with("--mu: "));
        assert_eq!(cap_threads(0), 1);
        assert!(cap_threads(1_000_000) <= 1_000_000);
    }
}
