//! Certified bounds on `ρ_L(P)` in ℝ^{6k} from the sections of `P` by the body blocks, for
//! the targets that are direct sums over the blocks (`ball`, `ball-k`, an assembly's
//! `nasty`): polynomial work in 6-dimensional subspaces where the expanding polytope in
//! ℝ^{6k} stops at its caps.
//!
//! ## The lower bound
//! Let `V_j` be the coordinates of body block `j` and `L_j = L ∩ V_j` the target's part
//! there (the unit ball of `V_j` for `ball` and `ball-k`, the body's nasty polytope for
//! `nasty`). The *section* `P ∩ V_j` is a polytope of `V_j`; its largest scaling
//! `σ_j = max{λ : λ·L_j ⊆ P ∩ V_j}` is bracketed in `V_j` from ray-shooting LPs
//! ([`super::polytope::RayShooter`]) along directions of `V_j`: the engine
//! ([`super::engine`], exact in six dimensions) measures the hull `Y_j` of the projected
//! ray points, and the rays along the normals of its facets of smallest key
//! `b / h_{L_j}(a)` (toward the point of `L_j` that maximizes the normal) add points,
//! until the engine's value meets the LPs' dual bound on `σ_j` or a query budget ends.
//! The LP's forces, clipped and scaled into the force model, give
//! points `x ∈ P` exactly; `y = π_j(x)` differs from `x` by the off-block part `e`, at
//! most `ε` over all points. With `s > 0` a certified radius of a ball about the origin
//! inside `P` (the axis cross-polytope of [`super::cross`]), `P + ε·B ⊆ (1 + ε/s)·P`, so
//! `c·Y_j ⊆ P` for `c = s / (s + ε)` and `σ_j ≥ c · ρ_{L_j}(Y_j)` (the engine's certified
//! lower bound on the hull).
//!
//! A point `x = Σ_j x_j` of `λ·L` is the convex combination `Σ_j α_j (x_j / α_j)` (with
//! the origin, `Σ α_j ≤ 1`) of points `x_j / α_j ∈ σ_j·L_j ⊆ P` when `α_j ≥ |x_j|_j / σ_j`,
//! where `|·|_j` is the gauge of `L_j`. So
//! - `ball-k` and `nasty` (`Σ_j |x_j|_j ≤ … `, each `|x_j|_j ≤ λ`): `λ = 1 / Σ_j 1/σ_j`;
//! - `ball` (`Σ_j |x_j|² ≤ λ²`, Cauchy–Schwarz): `λ = 1 / √(Σ_j 1/σ_j²)`.
//!
//! The bound is tight when the limiting facets of `P` lie in one block; it loses at most a
//! factor `k` (`√k` for the ball) against `min_j σ_j`.
//!
//! What a tighter bound would take, measured outside the tree (2026-12-25, the 20 stacks
//! of `figures-stacks/after/ball-k/3`, ℝ¹⁸, 130 points each): `1/ρ` is the maximum of
//! `Σ_j |u_j|` over the polar `{u : w·u ≤ 1}`, a convex function over a polytope. Its
//! Shor semidefinite relaxation (a 37 × 37 moment matrix of `(1, u, v)`, `v` the blocks'
//! unit vectors) with the products of the polar's inequalities in pairs (8,515) and with
//! the blocks' balls (390 second-order cones), solved by Clarabel's semidefinite cone
//! from Python, would take the median gap from 14.3 % to 3.6 % (largest 21.8 % to
//! 14.4 %), at a median 29 s per stack and with the solver's value not yet certified.
//! Without the semidefinite cone (products only) the bound was looser than these
//! sections on the one stack tried (0.0242 against 0.0289), and cutting planes on the
//! smallest eigenvector converged slowly (30 rounds, 180 s, to within 0.3 % of the
//! semidefinite value on one stack). Clarabel's
//! semidefinite cone needs a BLAS/LAPACK provider, which the default build does not have.
//!
//! ## The upper bound
//! Every LP's dual is a supporting halfspace `y·x ≤ h_P(y)` of `P`, so
//! `ρ_L(P) ≤ h_P(y) / h_L(y)` with `h_P` evaluated exactly from the points. Besides the
//! section queries, a *dual ascent* looks for the worst direction of `L` itself: from a
//! point `z` of `L`, the ray toward `z` leaves `P` through the face with normal `y`; the
//! next `z` is the point of `L` that maximizes `y` (the ray-shooting gauge `γ_P` is convex,
//! so `γ_P(z') ≥ z'·y ≥ z·y = γ_P(z)`: the ascent climbs). It starts from the sections'
//! worst directions combined over the blocks with every sign pattern and from seeded
//! random points, so the result is reproducible.

use nalgebra::DVector;
use rand::{Rng, SeedableRng};

use super::ball::{target_argmax, target_support};
use super::cross::{self, AxisShots};
use super::engine::SupportSet;
use super::engine::{self, FACET_EPS};
use super::polytope::RayShooter;
use super::{Bounds, MeasureError, Target, Tolerance};

/// Name of the method in [`Bounds::method`].
pub const METHOD: &str = "block-sections";
/// Ray-shooting LPs per block section (a budget: the section's bound is certified
/// whenever it stops).
pub const MAX_SECTION_QUERIES: usize = 150;
/// Facets of the section's hull queried between two engine runs on it.
const QUERIES_PER_ROUND: usize = 2;
/// Facets whose key is within this factor of the smallest are queried in a round.
const COLLECT_FACTOR: f64 = 1.02;
/// Relative gap at which a section counts as solved.
const SECTION_REL_GAP: f64 = 1e-7;
/// Starting points of the dual ascent (the sign patterns of the sections' worst
/// directions first, then seeded random points).
pub const ASCENT_STARTS: usize = 12;
/// Steps of one ascent (each one LP); an ascent also ends when it stops improving.
pub const ASCENT_STEPS: usize = 20;
/// Seed of the ascent's random starting points.
const ASCENT_SEED: u64 = 0x5EC7_1045;

/// The part of the target in one block, in block coordinates of size `b`: the unit ball,
/// or the summand's vertices.
fn block_target(vertices: Option<&[Vec<f64>]>, b: usize) -> Target {
    match vertices {
        None => Target::Ball,
        Some(vs) => Target::Polytope(
            vs.iter()
                .filter(|v| v.len() == b)
                .map(|v| DVector::from_column_slice(v))
                .collect(),
        ),
    }
}

/// How the blocks' sections combine into a bound on the whole target.
#[derive(Clone, Copy, PartialEq)]
enum Combine {
    /// `1 / √(Σ 1/σ_j²)` (the ball).
    Quadratic,
    /// `1 / Σ 1/σ_j` (direct sums: ball-k, nasty).
    Harmonic,
}

/// One block's section.
struct Section {
    /// Certified lower bound on `σ_j` before the shrink `c` (from the projected points).
    lower: f64,
    /// The facet normal of the smallest key (block coordinates): the section's worst
    /// direction.
    worst: Vec<f64>,
    /// Largest off-block part of a point used.
    eps: f64,
}

/// Certified bounds on `ρ_L(P)` from the block sections (see the module docs), for
/// `Ball` and `BallPerBody` (every block of size `block`) and for a `PolytopeSum` whose
/// summands each lie in one block. `None` for other targets, for one block (the section
/// is `P` itself), or when some block's section does not enclose the origin along its
/// axes (then the bound would be 0; closure is the engine's and the axis rays' to decide).
pub fn section_bounds(
    set: &SupportSet,
    target: &Target,
    block: usize,
) -> Result<Option<Bounds>, MeasureError> {
    let mut sh = RayShooter::new(set);
    let axis = cross::axis_shots(&mut sh)?;
    section_bounds_from(&mut sh, &axis, target, block)
}

/// [`section_bounds`] from axis rays already shot on the shooter's set (the bounds count
/// only the LPs solved here).
pub fn section_bounds_from(
    sh: &mut RayShooter,
    axis: &AxisShots,
    target: &Target,
    block: usize,
) -> Result<Option<Bounds>, MeasureError> {
    let mut duals = Duals::default();
    section_bounds_into(sh, axis, target, block, ASCENT_STARTS, &mut duals)
}

/// [`section_bounds_from`] that also returns every LP dual direction `y` it bounded the
/// target with (each a supporting halfspace `y·x ≤ h_P(y)` of `P`, unnormalized): the
/// cuts of the ellipsoid figure's cutting planes ([`super::ellipsoid`]). The dual ascent
/// runs from at most `ascent_starts` starting points, never fewer than the sections' sign
/// patterns and the best direction (5 for three bodies).
pub fn section_bounds_and_duals(
    sh: &mut RayShooter,
    axis: &AxisShots,
    target: &Target,
    block: usize,
    ascent_starts: usize,
) -> Result<(Option<Bounds>, Vec<DVector<f64>>), MeasureError> {
    let mut duals = Duals {
        all: Some(Vec::new()),
        ..Duals::default()
    };
    let b = section_bounds_into(sh, axis, target, block, ascent_starts, &mut duals)?;
    Ok((b, duals.all.unwrap_or_default()))
}

/// The smallest upper bound `h_P(y)/h_L(y)` seen, its direction, and (when collecting)
/// every direction seen.
#[derive(Default)]
struct Duals {
    upper: Option<f64>,
    best: Option<DVector<f64>>,
    all: Option<Vec<DVector<f64>>>,
}

impl Duals {
    /// Keeps the smaller upper bound and its direction.
    fn keep(&mut self, u: Option<(f64, DVector<f64>)>) {
        if let Some((v, y)) = u {
            if let Some(all) = &mut self.all {
                all.push(y.clone());
            }
            if self.upper.is_none_or(|w| v < w) {
                self.upper = Some(v);
                self.best = Some(y);
            }
        }
    }
}

fn section_bounds_into(
    sh: &mut RayShooter,
    axis: &AxisShots,
    target: &Target,
    block: usize,
    ascent_starts: usize,
    duals: &mut Duals,
) -> Result<Option<Bounds>, MeasureError> {
    let set = sh.set();
    let d = set.dim();
    let (block, combine, parts) = match target {
        Target::Ball => (block, Combine::Quadratic, None),
        Target::BallPerBody { block } => (*block, Combine::Harmonic, None),
        Target::PolytopeSum(lists) => match summands_by_block(lists, block, d) {
            Some(p) => (block, Combine::Harmonic, Some(p)),
            None => return Ok(None),
        },
        Target::Polytope(_) => return Ok(None),
    };
    if block == 0 || d % block != 0 || d / block < 2 || set.is_empty() || axis.reach.len() != d {
        return Ok(None);
    }
    let k = d / block;
    let blocks: Vec<(usize, Target)> = match parts {
        None => (0..k).map(|j| (j, block_target(None, block))).collect(),
        Some(p) => p
            .into_iter()
            .map(|(j, vs)| (j, block_target(Some(&vs), block)))
            .collect(),
    };
    let lps_before = sh.lps();
    // The axis rays of every block: the sections' first points; their duals bound the
    // whole target.
    let mut axis_points: Vec<Vec<(Vec<f64>, f64)>> = vec![Vec::new(); k];
    for (n, (x, z)) in axis.points.iter().zip(&axis.duals).enumerate() {
        let q = cross::axis_direction(d, n);
        duals.keep(sh.dual_bound(z, &q, target));
        let j = n / 2 / block;
        axis_points[j].push(split(x, j, block));
    }
    // The ball radius `s` of the shrink.
    let s = axis.ball_radius();
    if s.is_nan() || s <= 0.0 {
        return Ok(None);
    }
    let mut sections = Vec::with_capacity(blocks.len());
    for (j, bt) in &blocks {
        let sec = section(sh, target, *j, block, bt, &axis_points[*j], duals)?;
        let Some(sec) = sec else {
            return Ok(None);
        };
        sections.push(sec);
    }
    let eps = sections.iter().map(|s| s.eps).fold(0.0, f64::max);
    let c = s / (s + eps);
    let sigma: Vec<f64> = sections.iter().map(|x| c * x.lower).collect();
    let lower = if sigma.iter().all(|&x| x > 0.0 && x.is_finite()) {
        match combine {
            Combine::Quadratic => 1.0 / sigma.iter().map(|x| 1.0 / (x * x)).sum::<f64>().sqrt(),
            Combine::Harmonic => 1.0 / sigma.iter().map(|x| 1.0 / x).sum::<f64>(),
        }
    } else {
        0.0
    };
    // Dual ascent over the whole target.
    let mut starts: Vec<DVector<f64>> = Vec::new();
    let worst: Vec<(usize, &[f64])> = blocks
        .iter()
        .zip(&sections)
        .map(|((j, _), s)| (*j, s.worst.as_slice()))
        .collect();
    let patterns = 1usize << worst.len().saturating_sub(1).min(4);
    for pattern in 0..patterns {
        let mut y = DVector::zeros(d);
        for (n, (j, w)) in worst.iter().enumerate() {
            let sgn = if n > 0 && pattern >> (n - 1) & 1 == 1 {
                -1.0
            } else {
                1.0
            };
            for (r, v) in w.iter().enumerate() {
                y[j * block + r] = sgn * v;
            }
        }
        starts.push(y);
    }
    if let Some(y) = duals.best.clone() {
        starts.push(y);
    }
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(ASCENT_SEED);
    while starts.len() < ascent_starts.max(patterns + 1) {
        starts.push(DVector::from_fn(d, |_, _| rng.random_range(-1.0..1.0)));
    }
    for start in starts {
        dual_ascent(sh, target, start, ASCENT_STEPS, |v, y| {
            duals.keep(Some((v, y.clone())));
            false
        })?;
    }
    Ok(Some(Bounds::new(
        lower,
        duals.upper.unwrap_or(f64::INFINITY),
        sh.lps() - lps_before,
        METHOD,
    )))
}

/// One dual ascent (see the module docs) from the direction `start`: the ray toward the
/// point of `L` maximizing the current direction, its dual `y` the next direction, at most
/// `steps` LPs. Each bound `h_P(y)/h_L(y)` goes to `visit` with its `y`; the ascent ends
/// when `visit` returns true, when a bound does not improve on the last, or when the
/// target's point degenerates (zero or not finite).
pub fn dual_ascent(
    sh: &mut RayShooter,
    target: &Target,
    start: DVector<f64>,
    steps: usize,
    mut visit: impl FnMut(f64, &DVector<f64>) -> bool,
) -> Result<(), MeasureError> {
    let mut y = start;
    let mut last = f64::INFINITY;
    for _ in 0..steps {
        let z = target_argmax(target, &y);
        if z.norm() == 0.0 || !z.iter().all(|v| v.is_finite()) {
            break;
        }
        let shot = sh.shoot(&z)?;
        let Some((v, ny)) = sh.dual_bound(&shot.dual, &z, target) else {
            break;
        };
        if visit(v, &ny) || v >= last * (1.0 - 1e-9) {
            break;
        }
        last = v;
        y = ny;
    }
    Ok(())
}

/// The block coordinates of `x` (block `j` of size `b`) and the norm of the rest.
fn split(x: &[f64], j: usize, b: usize) -> (Vec<f64>, f64) {
    let y = x[j * b..(j + 1) * b].to_vec();
    let e = x
        .iter()
        .enumerate()
        .filter(|(r, _)| r / b != j)
        .map(|(_, v)| v * v)
        .sum::<f64>()
        .sqrt();
    (y, e)
}

/// The summands of a `PolytopeSum`, each with the one block it lies in (its vertices in
/// block coordinates); `None` when a summand spans two blocks or two share one.
fn summands_by_block(
    lists: &[Vec<DVector<f64>>],
    block: usize,
    d: usize,
) -> Option<Vec<(usize, Vec<Vec<f64>>)>> {
    if block == 0 || d % block != 0 {
        return None;
    }
    let mut out: Vec<(usize, Vec<Vec<f64>>)> = Vec::new();
    for l in lists.iter().filter(|l| !l.is_empty()) {
        let mut owner = None;
        for v in l {
            if v.len() != d {
                return None;
            }
            for (r, x) in v.iter().enumerate() {
                if *x != 0.0 {
                    match owner {
                        None => owner = Some(r / block),
                        Some(o) if o != r / block => return None,
                        _ => {}
                    }
                }
            }
        }
        let j = owner?;
        if out.iter().any(|(o, _)| *o == j) {
            return None;
        }
        out.push((
            j,
            l.iter()
                .map(|v| v.as_slice()[j * block..(j + 1) * block].to_vec())
                .collect(),
        ));
    }
    out.sort_by_key(|(j, _)| *j);
    (!out.is_empty()).then_some(out)
}

/// The section of block `j`: grows the hull of projected ray points from the axis points
/// until the engine's value on it meets the dual bound or the budget ends. `None` when the
/// hull does not enclose the origin.
fn section(
    sh: &mut RayShooter,
    target: &Target,
    j: usize,
    b: usize,
    bt: &Target,
    axis: &[(Vec<f64>, f64)],
    duals: &mut Duals,
) -> Result<Option<Section>, MeasureError> {
    let d = sh.set().dim();
    let mut pts: Vec<DVector<f64>> = axis
        .iter()
        .map(|(y, _)| DVector::from_column_slice(y))
        .collect();
    let mut eps = axis.iter().map(|(_, e)| *e).fold(0.0, f64::max);
    let mut sec_upper = f64::INFINITY;
    let mut queries = 0;
    loop {
        let (res, normals) = engine::run_collect(
            &SupportSet::hull(&pts),
            bt,
            &Tolerance::default(),
            None,
            Some((COLLECT_FACTOR, QUERIES_PER_ROUND)),
        );
        if !res.closure {
            return Ok(None);
        }
        let lower = res.bounds.lower;
        let worst = res
            .facet
            .as_ref()
            .map(|f| f.normal.as_slice().to_vec())
            .or_else(|| normals.first().map(|n| n.as_slice().to_vec()))
            .unwrap_or_else(|| vec![0.0; b]);
        if !lower.is_finite()
            || (sec_upper.is_finite() && sec_upper - lower <= SECTION_REL_GAP * sec_upper)
            || queries >= MAX_SECTION_QUERIES
        {
            return Ok(Some(Section { lower, worst, eps }));
        }
        let mut added = 0;
        for normal in &normals {
            if queries >= MAX_SECTION_QUERIES {
                break;
            }
            let dir = target_argmax(bt, normal);
            let mut q = DVector::zeros(d);
            for (r, v) in dir.iter().enumerate() {
                q[j * b + r] = *v;
            }
            if q.norm() == 0.0 {
                continue;
            }
            queries += 1;
            let shot = sh.shoot(&q)?;
            if let Some((v, y)) = sh.dual_bound(&shot.dual, &q, target) {
                duals.keep(Some((v, y.clone())));
                let hj = target_support(bt, &y.rows(j * b, b).into_owned());
                if hj > 0.0 {
                    sec_upper = sec_upper.min(sh.set().support_value(y.as_slice()) / hj);
                }
            }
            let x = sh.point(&shot);
            let (y, e) = split(&x, j, b);
            let y = DVector::from_vec(y);
            // A point no farther along the normal than the hull's support adds nothing.
            let h = pts
                .iter()
                .map(|p| p.dot(normal))
                .fold(f64::NEG_INFINITY, f64::max);
            if normal.dot(&y) > h + FACET_EPS * (1.0 + h.abs()) {
                eps = eps.max(e);
                pts.push(y);
                added += 1;
            }
        }
        if added == 0 {
            return Ok(Some(Section { lower, worst, eps }));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::measure::testing::random_assembly;
    use crate::measure::Tolerance;
    use rand_chacha::ChaCha8Rng;

    fn axis_points(radii: &[f64], per: usize) -> Vec<DVector<f64>> {
        let d = radii.len() * per;
        let mut out = Vec::new();
        for i in 0..d {
            for s in [1.0, -1.0] {
                let mut e = DVector::zeros(d);
                e[i] = s * radii[i / per];
                out.push(e);
            }
        }
        out
    }

    #[test]
    fn a_cross_polytope_of_two_radii_is_exact() {
        // P = conv{±a e_i (block 0), ±b e_i (block 1)} in ℝ⁶ with blocks of 3: the facets
        // are s_i x_i / r_i = 1, so ρ_ball-k = 1/(√3/a + √3/b) and ρ_ball = 1/√(3/a² + 3/b²),
        // which the harmonic and quadratic combinations of the sections (a/√3, b/√3) meet.
        let (a, b) = (1.0, 0.25);
        let set = SupportSet::hull(&axis_points(&[a, b], 3));
        let r3 = 3f64.sqrt();
        let k = section_bounds(&set, &Target::BallPerBody { block: 3 }, 3)
            .unwrap()
            .unwrap();
        let exact_k = 1.0 / (r3 / a + r3 / b);
        assert!(
            (k.lower - exact_k).abs() < 1e-7 * exact_k,
            "{k:?} vs {exact_k}"
        );
        assert!(
            k.upper >= exact_k * (1.0 - 1e-9) && k.upper <= exact_k * (1.0 + 1e-6),
            "{k:?}"
        );
        let ball = section_bounds(&set, &Target::Ball, 3).unwrap().unwrap();
        let exact_b = 1.0 / (3.0 / (a * a) + 3.0 / (b * b)).sqrt();
        assert!(
            (ball.lower - exact_b).abs() < 1e-7 * exact_b,
            "{ball:?} vs {exact_b}"
        );
        assert!(ball.upper >= exact_b * (1.0 - 1e-9), "{ball:?}");
    }

    fn check(set: &SupportSet, target: &Target, b: usize, case: &str) -> bool {
        let exact = engine::run(set, target, &Tolerance::default(), None);
        if !exact.closure || !exact.bounds.exact {
            return false;
        }
        let rho = exact.bounds.value;
        let Some(s) = section_bounds(set, target, b).unwrap() else {
            return false;
        };
        assert!(
            s.lower <= rho * (1.0 + 1e-7) + 1e-12,
            "{case}: {s:?} vs {rho}"
        );
        assert!(s.upper >= rho * (1.0 - 1e-7), "{case}: {s:?} vs {rho}");
        assert!(s.lower > 0.0, "{case}: {s:?}");
        true
    }

    #[test]
    fn bounds_bracket_the_exact_value_in_r6_with_planar_blocks() {
        // Two planar bodies (blocks of 3): sum and max models, ball, ball-k and a direct
        // sum of one polytope per block; each bracket holds the engine's exact value.
        let mut rng = ChaCha8Rng::seed_from_u64(16);
        let mut checked = 0;
        for case in 0..60 {
            let pts = random_assembly(&mut rng, 2, 3, 14 + case % 7);
            let sets = [
                SupportSet::hull(&pts),
                SupportSet::minkowski(&pts.chunks(2).map(|c| c.to_vec()).collect::<Vec<_>>()),
            ];
            let sum = Target::PolytopeSum(
                (0..2)
                    .map(|j| {
                        (0..4)
                            .map(|_| {
                                let mut v = DVector::zeros(6);
                                for r in 0..3 {
                                    v[3 * j + r] = rng.random_range(-0.3..0.3);
                                }
                                v
                            })
                            .collect()
                    })
                    .collect(),
            );
            for (m, set) in sets.iter().enumerate() {
                for target in [Target::Ball, Target::BallPerBody { block: 3 }, sum.clone()] {
                    checked += usize::from(check(set, &target, 3, &format!("{case}/{m}")));
                }
            }
        }
        assert!(checked >= 150, "{checked}");
    }

    #[test]
    fn bounds_bracket_the_exact_value_in_r12() {
        // Two spatial bodies: the exact value from the engine (affordable in ℝ¹² for a few
        // dozen points) lies in every bracket.
        let mut rng = ChaCha8Rng::seed_from_u64(12);
        let mut checked = 0;
        for case in 0..16 {
            let pts = random_assembly(&mut rng, 2, 6, 26 + case % 5);
            let set = SupportSet::hull(&pts);
            for target in [Target::Ball, Target::BallPerBody { block: 6 }] {
                checked += usize::from(check(&set, &target, 6, &format!("{case}")));
            }
        }
        assert!(checked >= 20, "{checked}");
    }

    #[test]
    fn other_targets_and_one_block_give_none() {
        let set = SupportSet::hull(&axis_points(&[1.0], 6));
        assert!(section_bounds(&set, &Target::Ball, 6).unwrap().is_none());
        let set = SupportSet::hull(&axis_points(&[1.0, 2.0], 6));
        let poly = Target::Polytope(vec![DVector::from_element(12, 0.1)]);
        assert!(section_bounds(&set, &poly, 6).unwrap().is_none());
        // A summand across two blocks is not a direct sum over them.
        let mut v = DVector::zeros(12);
        v[0] = 0.1;
        v[7] = 0.1;
        let across = Target::PolytopeSum(vec![vec![v]]);
        assert!(section_bounds(&set, &across, 6).unwrap().is_none());
    }
}
