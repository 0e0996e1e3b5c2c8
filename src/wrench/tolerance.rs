//! The numerical tolerances of wrench-space computations, in one place: closure, the
//! polytope engine, the cover oracles, the hull, force distribution and the rank tests of
//! the locating analysis. Every one is relative — to the largest input (`max |w|`), to the
//! engine's scale `s = Σ_j max_{w ∈ G_j} |w|`, to the largest singular value, or to
//! `1 + |b|` for an offset `b` — so that a job in newtons and metres and one in millinewtons
//! and millimetres make the same decisions.
//!
//! Why the values differ where the concepts look alike:
//!
//! - **Interiority of the origin** is decided twice. The closure test solves an LP with an
//!   interior-point solver accurate to about 1e-9, so its margin [`LP_CLOSURE_MARGIN`] is
//!   1e-7 (a safety factor of 100 over the solver). The engine decides from dot products
//!   of input points, accurate to about 1e-15 relative, so [`INTERIOR_MARGIN`] can be
//!   1e-10: a grasp that closes by a margin between the two is in closure for the engine
//!   and "on the boundary" for the LP, and the LP's answer is the one reported as closure.
//! - **On a hyperplane**: the engine's [`FACET_EPS`] (1e-12 of the scale) is tight because
//!   its certified lower bound does not depend on it (only the surface's topology does);
//!   the cover's [`SEE_TOL`] (1e-9 of `1 + |b|`) decides which candidates see a facet,
//!   where a looser test only adds candidates to a sample.
//! - **Rank**: one threshold, [`RANK_TOL`], for every numerical rank — singular values of
//!   a grasp or locating matrix, of the bisense wrenches, of a force reduction, and the
//!   distance of a point to an affine span — each relative to the largest of its kind.

/// The closure LP's margin: a margin (or equilibrium distance) below
/// `LP_CLOSURE_MARGIN · max_i |w_i|` counts as zero. The interior-point LP solver is
/// accurate to about 1e-9, so this leaves a safety factor of 100.
pub const LP_CLOSURE_MARGIN: f64 = 1e-7;

/// The engine's interiority margin: the origin is interior only when every facet offset
/// exceeds `INTERIOR_MARGIN · s` (and `h_P(a) > 2·INTERIOR_MARGIN·s` in every direction
/// queried).
pub const INTERIOR_MARGIN: f64 = 1e-10;

/// The engine's facet test: a point is on (does not see) a facet when
/// `a·p − b ≤ FACET_EPS · s`.
pub const FACET_EPS: f64 = 1e-12;

/// The engine's initial simplex: a new point must leave the affine hull of the points
/// chosen by more than `AFFINE_EPS · s`.
pub const AFFINE_EPS: f64 = 1e-10;

/// The engine's fast facet normals: a normal obtained from its two parents' normals is
/// kept when `max a·v − min a·v` over the facet's vertices is at most `NORMAL_EPS · s`;
/// otherwise it is recomputed by orthogonalization.
pub const NORMAL_EPS: f64 = 1e-14;

/// The cover's visibility: a point lies beyond a hyperplane `a·x = b` (|a| = 1) when
/// `a·p > b + SEE_TOL·(1+|b|)` (for `U_F`, "the points of U seeing F", and the keys of
/// [`crate::measure::Target::key`]).
pub const SEE_TOL: f64 = 1e-9;

/// Numerical rank: a singular value below `RANK_TOL` times the largest counts as zero
/// (grasp and locating matrices, bisense wrenches, force reductions), and a point closer
/// than `RANK_TOL · scale` to an affine span does not extend it.
pub const RANK_TOL: f64 = 1e-9;

/// Support values `h_L(a)` at most this are treated as 0 by the cover oracles (the facet
/// does not constrain `L`).
pub const GAUGE_ZERO: f64 = 1e-12;

/// The convex hull's distance test: distances below `HULL_EPS · scale` count as zero, where
/// `scale` is the largest norm of an input point.
pub const HULL_EPS: f64 = 1e-10;

/// Force distribution: a coefficient below `FORCE_EPS · max_ij f_ij` is set to zero before
/// the reduction (whose rank test is [`RANK_TOL`]).
pub const FORCE_EPS: f64 = 1e-9;

/// Force distribution's LP accuracy: `α* ≤ 1 + FEASIBLE_EPS` is feasible.
pub const FEASIBLE_EPS: f64 = 1e-7;
