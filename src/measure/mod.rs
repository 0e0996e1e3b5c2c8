//! Grasp quality measures: ball, ball-k, nasty, task, axes and ellipsoid (chapter 2).
//!
//! Every measure has the form ρ(L) = max{λ ≥ 0 : λ·L ⊆ P}, where `P` is the feasible wrench
//! set of the grasp under a [`ForceModel`] and `L` is a [`Target`]. All of them are
//! computed by one engine ([`engine`]) that only needs the support functions of `P` and
//! `L`: an expanding polytope grows inside `P` from the origin towards the facet of `P`
//! that limits the scaling of `L`, so the hull of `P` (or the Minkowski sum of the `max`
//! model) is never enumerated. The engine returns certified [`Bounds`]: a lower bound
//! (from a polytope of support points inside `P`) and an upper bound (from the supporting
//! halfspaces of `P` it has queried). In ℝ³ and ℝ⁶ it runs until they meet (`exact`);
//! in ℝ^{6k} the caller may stop at a relative gap ([`Tolerance`]) and gets both bounds.
//!
//! ## Sign convention (resistible wrenches)
//! The feasible wrench set `P = W_χ` holds the wrenches the *fingers* can apply to the
//! part. An external wrench `v` acting on the part is resisted when the fingers can apply
//! `−v`, i.e. when `−v ∈ P` (the thesis's resistible set is `−W_χ`). So every target built
//! from external wrenches is **negated**: the `task` target is `conv{−v_j}` of the user's
//! loads, and the `nasty` target is `conv{−Γ(p, n(p))}` of the wrenches of unit inward
//! forces at the part's boundary points: a nasty finger *pushes* on the part with a unit
//! force along the inward normal, and the grasp must be able to push back. The ball and
//! the `axes` target are symmetric, so the sign does not matter for them.
//!
//! ## Not in closure
//! When the origin is not in the interior of `P` (no force closure), the ball, ball-k,
//! nasty and axes measures are 0; the result says `closure = false` and carries a
//! separating direction `a` with `h_P(a) ≈ 0` (a twist along which the part can move).
//! This is a measurement, not an error. The `task` measure is different: loads can be
//! resisted without closure (a part resting on supports resists gravity), so when the
//! grasp is not in closure the task measure is computed by one ray-shooting LP per load
//! ([`polytope::task_lp`]) and may be positive.
//!
//! ## High dimension
//! In ℝ^{6k} the engine may stop at its gap or iteration cap, or give up before it has
//! enclosed the origin. For `ball` and `ball-k` the bounds are then tightened with the
//! axis rays of [`cross`] (2d LPs, certified both ways), for an assembly's `nasty` with
//! one LP per boundary vertex ([`cross::summand_bounds`]); both also prove closure when
//! the engine could not.

pub mod ball;
pub mod cross;
pub mod ellipsoid;
pub mod engine;
pub mod forces;
pub mod hull;
mod named;
pub mod polytope;
pub mod sections;
#[cfg(test)]
pub(crate) mod testing;

use nalgebra::DVector;

use crate::wrench::tolerance::{GAUGE_ZERO, SEE_TOL};
use crate::wrench::WrenchSystem;

pub use ball::{largest_scale, largest_scale_points, largest_scale_points_until};
pub use engine::SupportSet;

/// How finger forces are bounded (§2.1).
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ForceModel {
    /// χ_con: all forces sum to at most 1. `P = conv({0} ∪ all wrenches)`.
    Sum,
    /// χ_max: each contact's force is at most 1. `P` is the Minkowski sum over contacts of
    /// `conv({0} ∪ the contact's wrenches)` (a zonotope when frictionless).
    Max,
    /// χ_hyb: forces sum to at most 1 within each group of contact indices. `P` is the
    /// Minkowski sum over groups of `conv({0} ∪ the group's wrenches)`. The groups must
    /// partition the contacts.
    Groups(Vec<Vec<usize>>),
}

impl ForceModel {
    /// Name used on the command line and in JSON: `sum`, `max`, `groups`.
    pub fn name(&self) -> &'static str {
        match self {
            ForceModel::Sum => "sum",
            ForceModel::Max => "max",
            ForceModel::Groups(_) => "groups",
        }
    }
}

/// The set `L` whose largest scaling inside `P` is measured.
#[derive(Debug, Clone, PartialEq)]
pub enum Target {
    /// The unit ball: `h_L(u) = |u|` (residual radius, Ferrari–Canny ε).
    Ball,
    /// The direct sum of one unit ball per body block of size `block` (3 or 6), §2.2:
    /// `h_L(u) = Σ_j |u_j|` over the blocks `u_j` of `u`.
    BallPerBody {
        /// Block size (3 planar, 6 spatial).
        block: usize,
    },
    /// A polytope given by its vertices: `h_L(u) = max_v u·v`. It need not contain the
    /// origin (a single load wrench is fine); directions with `h_L(u) ≤ 0` constrain
    /// nothing.
    Polytope(Vec<DVector<f64>>),
    /// The Minkowski sum of polytopes given by vertices: `h_L(u) = Σ_j max_{v ∈ V_j} u·v`.
    /// With each `V_j` in its own body block this is the direct sum of §2.2 (the nasty
    /// target of an assembly) without enumerating the product of vertex sets.
    PolytopeSum(Vec<Vec<DVector<f64>>>),
}

impl Target {
    /// The support function `h_L(u)` ([`ball::target_support`]).
    pub fn support(&self, u: &DVector<f64>) -> f64 {
        ball::target_support(self, u)
    }

    /// The scale `b / h_L(a)` of `L` that touches the hyperplane `a·x = b`: `+∞` when the
    /// hyperplane does not constrain `L` (`h_L(a) ≤` [`GAUGE_ZERO`], `b ≥ −`[`SEE_TOL`]),
    /// `−∞` when it cuts off the origin and does not constrain `L`.
    pub fn key(&self, a: &DVector<f64>, b: f64) -> f64 {
        let h = self.support(a);
        if h > GAUGE_ZERO {
            b / h
        } else if b >= -SEE_TOL {
            f64::INFINITY
        } else {
            f64::NEG_INFINITY
        }
    }
}

/// When the engine may stop.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tolerance {
    /// Stop when `(upper − lower) ≤ rel_gap · upper`. The default `1e-12` is *exact
    /// mode*: the engine then only stops when the support point in the direction of the
    /// nearest facet already lies on that facet (up to [`engine::FACET_EPS`]).
    pub rel_gap: f64,
    /// Cap on expansion steps (support queries). When reached, the bounds found so far
    /// are returned with `exact = false`.
    pub max_iterations: usize,
    /// Cap on the inner polytope's facets (at most [`engine::MAX_FACETS`], the default,
    /// which bounds the memory): when reached, as for `max_iterations`. The closure proof
    /// always runs to [`engine::MAX_FACETS`].
    pub max_facets: usize,
    /// When a cap stops the run before the gap is met, lower the upper bound by the local
    /// descent of the engine's step 4 (each direction it tries is a supporting halfspace,
    /// so the bound stays certified). On by default; off where the caller needs some
    /// supporting halfspace, not the tightest one found: the selection's MaxScale
    /// questions in ℝ¹² (`fixture::plan::select::SCALE_TOLERANCE`), where the descent's
    /// support queries cost more than the expansion and changed no choice on the 2-part
    /// job.
    pub refine_at_cap: bool,
}

impl Default for Tolerance {
    fn default() -> Self {
        Tolerance {
            rel_gap: 1e-12,
            max_iterations: 200_000,
            max_facets: engine::MAX_FACETS,
            refine_at_cap: true,
        }
    }
}

impl Tolerance {
    /// A tolerance with relative gap `rel_gap` and the default iteration cap.
    pub fn with_rel_gap(rel_gap: f64) -> Self {
        Tolerance {
            rel_gap,
            ..Tolerance::default()
        }
    }
}

/// Relative gap below which a result is called exact.
pub const EXACT_REL_GAP: f64 = 1e-9;

/// A measured value with how it was obtained.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Bounds {
    /// The reported value: the certified lower bound (`value = lower`).
    pub value: f64,
    /// Certified lower bound: `lower·L ⊆ P`.
    pub lower: f64,
    /// Certified upper bound: some supporting halfspace of `P` cuts `upper·L` (up to
    /// round-off).
    pub upper: f64,
    /// True when `upper − lower ≤ EXACT_REL_GAP · upper`.
    pub exact: bool,
    /// Support queries (engine) or cutting-plane rounds (ellipsoid) used.
    pub iterations: usize,
    /// How it was computed, e.g. `"expanding-polytope"`, `"socp-cutting-plane"`.
    pub method: &'static str,
}

impl Bounds {
    /// Bounds from a lower and an upper value (clamped so that `lower ≤ upper`).
    pub fn new(lower: f64, upper: f64, iterations: usize, method: &'static str) -> Self {
        let lower = if lower.is_finite() {
            lower.max(0.0)
        } else {
            0.0
        };
        let upper = if upper.is_finite() {
            upper.max(lower)
        } else {
            f64::MAX
        };
        Bounds {
            value: lower,
            lower,
            upper,
            exact: upper - lower <= EXACT_REL_GAP * upper.max(f64::MIN_POSITIVE),
            iterations,
            method,
        }
    }

    /// The relative gap `(upper − lower) / upper` (0 when both are 0).
    pub fn rel_gap(&self) -> f64 {
        if self.upper > 0.0 {
            (self.upper - self.lower) / self.upper
        } else {
            0.0
        }
    }
}

/// A facet `{x : normal·x ≤ offset}` of the expanding polytope (and, when confirmed, of
/// `P` itself).
#[derive(Debug, Clone, PartialEq)]
pub struct EngineFacet {
    /// Outward unit normal `a`.
    pub normal: DVector<f64>,
    /// Offset `b`. For a confirmed facet this is `h_P(a)` (the facet's hyperplane
    /// supports `P`); otherwise it is the smallest `a·v` over the facet's vertices.
    pub offset: f64,
    /// The input points spanning the facet. For a plain point set ([`ForceModel::Sum`] or
    /// [`largest_scale_points`]) these are indices into the point list (for a
    /// [`WrenchSystem`], into its wrenches in contact order, as [`WrenchSystem::all_wrenches`]
    /// yields them); for a Minkowski sum they are the indices of every wrench used by a
    /// vertex of the facet. Sorted, without duplicates.
    pub support_points: Vec<usize>,
    /// The coordinates of the facet's `d` vertices (points of `P`).
    pub vertices: Vec<DVector<f64>>,
}

/// What the engine found.
#[derive(Debug, Clone, PartialEq)]
pub struct EngineResult {
    /// The value with its certified bounds (0 when not in closure).
    pub bounds: Bounds,
    /// True when the origin is in the interior of `P` (force closure).
    pub closure: bool,
    /// The facet the engine stopped on: `offset / h_L(normal) = lower`. `None` when not
    /// in closure.
    pub facet: Option<EngineFacet>,
    /// True when `facet` is confirmed: the support point of `P` in its normal direction
    /// lies on it, so it is a true facet of `P`.
    pub confirmed: bool,
    /// When `0 ∉ int P`: a unit direction `a` with `h_P(a) ≈ 0`.
    pub separating: Option<DVector<f64>>,
    /// True when the run stopped early because `lower ≥ ρ₀` (see
    /// [`largest_scale_points_until`]).
    pub reached_threshold: bool,
    /// True when the run stopped early because `upper < ρ₀`: the value is proven below
    /// the threshold by the supporting halfspace along [`EngineResult::best_query`].
    pub below_threshold: bool,
    /// The queried unit direction `a` with the smallest `h_P(a)/h_L(a)`: the halfspace
    /// `{x : a·x ≤ h_P(a)}` holds `P`, and its ratio is `bounds.upper` unless a cap's
    /// refinement lowered that further. `None` when no direction was queried.
    pub best_query: Option<DVector<f64>>,
    /// The lower bound's certificate: the input points (indexed as
    /// [`EngineFacet::support_points`]) used by the vertices of the surface that proves
    /// `bounds.lower`, sorted. The hull of these points with the origin holds
    /// `lower·L`. Empty when not in closure.
    pub support: Vec<usize>,
}

/// Which measure to compute.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, clap::ValueEnum)]
pub enum MeasureKind {
    /// Residual radius (§2.1.1).
    Ball,
    /// Direct sum of unit balls per body (§2.2).
    BallK,
    /// Nasty finger: the part's own boundary wrench set (§2.1.1).
    Nasty,
    /// The user's load wrenches.
    Task,
    /// Unit force and torque along each axis of each body.
    Axes,
    /// Ball measure maximized over the torque reference point (§2.3).
    Ellipsoid,
}

impl MeasureKind {
    /// Name used on the command line and in JSON.
    pub fn name(self) -> &'static str {
        match self {
            MeasureKind::Ball => "ball",
            MeasureKind::BallK => "ball-k",
            MeasureKind::Nasty => "nasty",
            MeasureKind::Task => "task",
            MeasureKind::Axes => "axes",
            MeasureKind::Ellipsoid => "ellipsoid",
        }
    }

    /// Parses a command-line name.
    pub fn from_name(s: &str) -> Option<Self> {
        Some(match s {
            "ball" => MeasureKind::Ball,
            "ball-k" => MeasureKind::BallK,
            "nasty" => MeasureKind::Nasty,
            "task" => MeasureKind::Task,
            "axes" => MeasureKind::Axes,
            "ellipsoid" => MeasureKind::Ellipsoid,
            _ => return None,
        })
    }
}

/// Settings of [`measure`].
#[derive(Debug, Clone, PartialEq, Default)]
pub struct MeasureOptions {
    /// Force model (default [`ForceModel::Sum`]).
    pub model: Option<ForceModel>,
    /// Engine tolerance.
    pub tolerance: Tolerance,
    /// For `nasty`: the part's boundary wrenches `Γ(p, n)` of unit inward forces (not
    /// negated), one list per body, each in the full space ℝ^{b·k} (built with the same
    /// frames as the system, e.g. by [`polytope::boundary_wrenches`]).
    pub boundary: Option<Vec<Vec<DVector<f64>>>>,
    /// For `task`: the external load wrenches (not negated), in the full space.
    pub loads: Option<Vec<DVector<f64>>>,
}

/// A measure's value and how it was obtained.
#[derive(Debug, Clone, PartialEq)]
pub struct MeasureResult {
    /// Which measure.
    pub kind: MeasureKind,
    /// Force model name.
    pub force_model: &'static str,
    /// Value and bounds.
    pub bounds: Bounds,
    /// Force closure (0 in the interior of `P`).
    pub closure: bool,
    /// For `ellipsoid`: the optimal torque reference offset per body, as a displacement
    /// `c̃ = c / ℓ` of the reference point from the system's own torque reference, in
    /// characteristic lengths (2 coordinates planar, 3 spatial): the optimal reference
    /// point of body `i` is `m_i + ℓ_i · c̃_i`.
    pub reference_offset: Option<Vec<Vec<f64>>>,
    /// When not in closure: the separating direction.
    pub separating: Option<DVector<f64>>,
    /// The facet the engine stopped on (not for `ellipsoid`).
    pub facet: Option<EngineFacet>,
    /// What the caller should tell the user about how the figure was obtained (a failed
    /// LP whose bounds are missing from it).
    pub notes: Vec<String>,
}

/// Why a measure could not be computed (bad settings, not bad grasps).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum MeasureError {
    /// Groups do not partition the contacts.
    #[error("groups must partition the contacts: {0}")]
    BadGroups(String),
    /// A target or load has the wrong dimension or is not finite.
    #[error("{what}: {message}")]
    BadTarget {
        /// Which input.
        what: &'static str,
        /// What is wrong.
        message: String,
    },
    /// The measure needs input that was not given (boundary for nasty, loads for task).
    #[error("measure {measure} needs {needs}")]
    Missing {
        /// Measure name.
        measure: &'static str,
        /// What is missing.
        needs: &'static str,
    },
    /// The convex solver failed.
    #[error("solver failed in {routine}: {message}")]
    Solver {
        /// Routine.
        routine: &'static str,
        /// Status or message.
        message: String,
    },
}

/// Computes one measure of a wrench system (the command line's entry point).
pub fn measure(
    kind: MeasureKind,
    sys: &WrenchSystem,
    opts: &MeasureOptions,
) -> Result<MeasureResult, MeasureError> {
    let model = opts.model.clone().unwrap_or(ForceModel::Sum);
    let support = SupportSet::from_system(sys, &model)?;
    measure_on(kind, sys, &support, opts)
}

/// [`measure`] on `support`, the support set of `sys` under the options' force model.
fn measure_on(
    kind: MeasureKind,
    sys: &WrenchSystem,
    support: &SupportSet,
    opts: &MeasureOptions,
) -> Result<MeasureResult, MeasureError> {
    let model = opts.model.clone().unwrap_or(ForceModel::Sum);
    let dim = sys.dim;
    let block = sys.space.block_dim();
    let target = match kind {
        MeasureKind::Ball => Target::Ball,
        MeasureKind::BallK => Target::BallPerBody { block },
        MeasureKind::Axes => polytope::axes_target(dim),
        MeasureKind::Nasty => {
            let b = opts.boundary.as_ref().ok_or(MeasureError::Missing {
                measure: "nasty",
                needs: "the part's boundary (a part file, or boundary points in the grasp)",
            })?;
            polytope::nasty_target(b, dim)?
        }
        MeasureKind::Task => {
            let loads = opts.loads.as_ref().ok_or(MeasureError::Missing {
                measure: "task",
                needs: "load wrenches (--loads FILE or --wrench)",
            })?;
            polytope::task_target(loads, dim)?
        }
        MeasureKind::Ellipsoid if dim > ellipsoid::ENGINE_MAX_DIM => {
            return ellipsoid::ellipsoid_high_dim(sys, support, opts);
        }
        MeasureKind::Ellipsoid => {
            let r = ellipsoid::ellipsoid_measure(support, sys.space, sys.bodies, &opts.tolerance)?;
            return Ok(MeasureResult {
                kind,
                force_model: model.name(),
                bounds: r.bounds,
                closure: r.closure,
                reference_offset: Some(r.reference_offset),
                separating: r.separating,
                facet: None,
                notes: r.notes,
            });
        }
    };
    let mut res = engine::run(support, &target, &opts.tolerance, None);
    let mut notes = Vec::new();
    if matches!(
        kind,
        MeasureKind::Ball | MeasureKind::BallK | MeasureKind::Nasty
    ) && (!res.bounds.exact || (!res.closure && dim > cross::ENGINE_CLOSURE_DIM))
    {
        // The engine stopped at its gap or caps (ℝ^{6k}): tighten with the LP bounds. When
        // the engine gave up before enclosing the origin, a positive axis-ray lower bound
        // for the ball proves closure (a ball about the origin lies in P). A failed LP
        // keeps the engine's certified result and says so in the notes.
        match lp_bounds(support, &target, block) {
            Ok((Some(lp), ball_radius)) => {
                if res.closure {
                    res.bounds = cross::tighten(res.bounds, Some(lp));
                } else if lp.lower > 0.0 && (kind != MeasureKind::Nasty || ball_radius > 0.0) {
                    res.closure = true;
                    res.separating = None;
                    res.bounds = lp;
                }
            }
            Ok((None, _)) => {}
            Err(e) => notes.push(format!(
                "the LP bounds failed ({e}); the figure is the expanding polytope's alone"
            )),
        }
    }
    if kind == MeasureKind::Task && !res.closure {
        if let Target::Polytope(vs) = &target {
            let lp = polytope::task_lp(support, vs)?;
            res.bounds = Bounds::new(lp, lp, res.bounds.iterations, "ray-shooting-lp");
        }
    }
    Ok(MeasureResult {
        kind,
        force_model: model.name(),
        bounds: res.bounds,
        closure: res.closure,
        reference_offset: None,
        separating: res.separating,
        facet: res.facet,
        notes,
    })
}

/// The LP bounds on a target the engine did not close, and the axis rays' certified ball
/// radius (which proves closure): the axis rays shot once, then the axis-ray bounds and
/// the block sections ([`cross::AxisShots::bounds`], [`sections::section_bounds_from`])
/// for the ball targets, the summand LPs and the sections for an assembly's nasty target.
fn lp_bounds(
    set: &SupportSet,
    target: &Target,
    block: usize,
) -> Result<(Option<Bounds>, f64), MeasureError> {
    if set.dim() == 0 {
        return Ok((None, 0.0));
    }
    let mut shooter = polytope::RayShooter::new(set);
    let axis = cross::axis_shots(&mut shooter)?;
    let first = match target {
        Target::PolytopeSum(_) => cross::summand_bounds(set, target)?,
        _ => axis.bounds(set, target),
    };
    let sections = sections::section_bounds_from(&mut shooter, &axis, target, block)?;
    let merged = match (first, sections) {
        (Some(a), Some(s)) => Some(cross::tighten(s, Some(a))),
        (a, s) => a.or(s),
    };
    Ok((merged, axis.ball_radius()))
}
