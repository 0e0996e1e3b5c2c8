//! Certified bounds on the `ball` and `ball-k` measures from the `2d` axis rays: polynomial
//! in any dimension, for ℝ^{6k} where the expanding polytope stops at its caps.
//!
//! ## The bound
//! For each axis `e_i` and sign `s`, the ray-shooting LP ([`polytope::ray_shot`]) gives
//! finger forces whose wrench `x_i^s` lies in `P` near `s·t_i^s·e_i`. Clipping the forces
//! to `f ≥ 0` and scaling each group's sum down to at most 1 puts `x_i^s` in `P` exactly
//! (up to the round-off of the sum), so the cross-polytope `Q' = conv{x_i^s}` lies in `P`.
//!
//! - *Lower.* Let `t_i^s = s·(x_i^s)_i` and `m_i = min(t_i^+, t_i^−)`. The exact cross
//!   polytope `Q = conv{s·t_i^s·e_i}` has the facets `a_s·x = 1` with `(a_s)_i = s_i/t_i^{s_i}`,
//!   so `ρ_L(Q) = 1 / max_s h_L(a_s)`: `1/√(Σ_i 1/m_i²)` for the ball and
//!   `1/Σ_j √(Σ_{i∈j} 1/m_i²)` for `ball-k` (blocks `j`). `Q'` is within Hausdorff distance
//!   `δ = max |x_i^s − s·t_i^s·e_i|` of `Q`, and both targets have `h_L(a) ≥ |a|`, so
//!   `ρ_L(Q') ≥ ρ_L(Q) − δ`: a certified lower bound, positive exactly when every axis
//!   ray leaves the origin (closure, up to `δ`). It loses at most a factor `√d` (ball).
//! - *Upper.* Every direction `a` gives `ρ_L(P) ≤ h_P(a)/h_L(a)`, with `h_P` evaluated
//!   exactly from the points; the LPs' duals (the faces of `P` the rays leave through) are
//!   the directions tried, both signs.
//!
//! The planner combines these with the engine's bounds (the larger lower, the smaller
//! upper), so a figure in ℝ^{24} is never "0 with closure".

use nalgebra::DVector;

use super::ball::target_support;
use super::engine::SupportSet;
use super::polytope::{self, RayShooter};
use super::{Bounds, MeasureError, Target};

/// Above this dimension the engine may give up before enclosing the origin (its caps),
/// so a "no closure" from it is re-checked with the axis rays.
pub const ENGINE_CLOSURE_DIM: usize = 6;

/// Name of the method in [`Bounds::method`].
pub const METHOD: &str = "axis-rays";

/// The `2d` axis rays of a support set, shot once: the points of `P` they reach and their
/// duals, shared by the axis-ray bounds ([`AxisShots::bounds`]) and the block sections
/// ([`super::sections`]).
#[derive(Debug, Clone)]
pub struct AxisShots {
    /// Per axis `i` and sign `s` (entry `2i` for `+`, `2i + 1` for `−`): the point `x_i^s`
    /// of `P` from the shot's clipped forces.
    pub points: Vec<Vec<f64>>,
    /// The shots' duals, in the same order.
    pub duals: Vec<Vec<f64>>,
    /// `m_i = min(t_i^+, t_i^−)`, the reach along each axis.
    pub reach: Vec<f64>,
    /// `δ = max |x_i^s − s·t_i^s·e_i|`, the largest off-axis part of a point.
    pub delta: f64,
}

/// The axis direction `s·e_i` of entry `n` of [`AxisShots`].
pub(super) fn axis_direction(d: usize, n: usize) -> DVector<f64> {
    let mut q = DVector::zeros(d);
    q[n / 2] = if n % 2 == 0 { 1.0 } else { -1.0 };
    q
}

/// Shoots the `2d` axis rays of the shooter's set (`2d` LPs).
pub fn axis_shots(sh: &mut RayShooter) -> Result<AxisShots, MeasureError> {
    let d = sh.set().dim();
    let mut out = AxisShots {
        points: Vec::with_capacity(2 * d),
        duals: Vec::with_capacity(2 * d),
        reach: vec![f64::INFINITY; d],
        delta: 0.0,
    };
    for n in 0..2 * d {
        let (i, s) = (n / 2, if n % 2 == 0 { 1.0 } else { -1.0 });
        let shot = sh.shoot(&axis_direction(d, n))?;
        let x = sh.point(&shot);
        let off = x
            .iter()
            .enumerate()
            .filter(|(r, _)| *r != i)
            .map(|(_, v)| v * v)
            .sum::<f64>()
            .sqrt();
        out.delta = out.delta.max(off);
        out.reach[i] = out.reach[i].min(s * x[i]);
        out.points.push(x);
        out.duals.push(shot.dual);
    }
    Ok(out)
}

impl AxisShots {
    /// The certified radius `1/√(Σ_i 1/m_i²) − δ` of a ball about the origin inside `P`
    /// (the ball's lower bound of the module docs); `0` when some axis ray does not leave
    /// the origin.
    pub fn ball_radius(&self) -> f64 {
        if self.reach.is_empty() || !self.reach.iter().all(|&m| m > 0.0) {
            return 0.0;
        }
        let h = self.reach.iter().map(|m| 1.0 / (m * m)).sum::<f64>().sqrt();
        (1.0 / h - self.delta).max(0.0)
    }

    /// Certified bounds on `ρ_L(P)` for `L` the ball or the ball per body (see the module
    /// docs); `None` for the polytope targets.
    pub fn bounds(&self, set: &SupportSet, target: &Target) -> Option<Bounds> {
        let block = match target {
            Target::Ball => None,
            Target::BallPerBody { block } => Some((*block).max(1)),
            Target::Polytope(_) | Target::PolytopeSum(_) => return None,
        };
        let d = self.reach.len();
        if d == 0 {
            return None;
        }
        let mut upper = f64::INFINITY;
        for z in &self.duals {
            for sign in [1.0, -1.0] {
                let a = DVector::from_iterator(d, z.iter().map(|v| sign * v));
                let h = target_support(target, &a);
                if h > 0.0 && h.is_finite() {
                    upper = upper.min(set.support_value(a.as_slice()) / h);
                }
            }
        }
        let lower = match block {
            None => self.ball_radius(),
            Some(b) if self.reach.iter().all(|&m| m > 0.0) => {
                let inv = |m: f64| 1.0 / (m * m);
                let h: f64 = self
                    .reach
                    .chunks(b)
                    .map(|c| c.iter().map(|&m| inv(m)).sum::<f64>().sqrt())
                    .sum();
                (1.0 / h - self.delta).max(0.0)
            }
            Some(_) => 0.0,
        };
        Some(Bounds::new(lower, upper, 2 * d, METHOD))
    }
}

/// Certified bounds on `ρ_L(P)` for `L` the ball or the ball per body (see the module
/// docs): [`axis_shots`] then [`AxisShots::bounds`]; `None` for the polytope targets
/// (their LP twin is exact: [`polytope::scale_by_lp`]).
pub fn axis_ray_bounds(set: &SupportSet, target: &Target) -> Result<Option<Bounds>, MeasureError> {
    if matches!(target, Target::Polytope(_) | Target::PolytopeSum(_)) || set.dim() == 0 {
        return Ok(None);
    }
    let shots = axis_shots(&mut RayShooter::new(set))?;
    Ok(shots.bounds(set, target))
}

/// A certified lower bound on `ρ_L(P)` for a direct sum `L = L_1 ⊕ … ⊕ L_k` of polytopes
/// given by vertices (the `nasty` target of an assembly): with `μ_j = max{λ : λ·L_j ⊆ P}`
/// from one ray-shooting LP per vertex ([`polytope::scale_by_lp`]), `L ⊆ k·conv(∪ L_j)`
/// (a sum of `k` points is `k` times their mean), so `(min_j μ_j / k)·L ⊆ P`. The LP
/// values are the solver's (to its tolerance, about 1e-9 relative). `None` for other
/// targets. Upper bound: none from this argument (`f64::INFINITY`).
pub fn summand_bounds(set: &SupportSet, target: &Target) -> Result<Option<Bounds>, MeasureError> {
    let Target::PolytopeSum(lists) = target else {
        return Ok(None);
    };
    let parts: Vec<&Vec<DVector<f64>>> = lists.iter().filter(|l| !l.is_empty()).collect();
    if parts.is_empty() {
        return Ok(None);
    }
    let mut mu = f64::INFINITY;
    let mut lps = 0;
    for l in &parts {
        mu = mu.min(polytope::scale_by_lp(set, l)?);
        lps += l.len();
    }
    let lower = if mu.is_finite() {
        mu / parts.len() as f64
    } else {
        0.0
    };
    Ok(Some(Bounds::new(lower, f64::INFINITY, lps, SUMMAND_METHOD)))
}

/// Name of the method of [`summand_bounds`] in [`Bounds::method`].
pub const SUMMAND_METHOD: &str = "summand-lps";

/// The engine's bounds tightened with [`axis_ray_bounds`]: the larger lower bound and the
/// smaller upper bound (both certified). The method names the engine's when it gave the
/// lower bound, else the LP bound's.
pub fn tighten(engine: Bounds, axis: Option<Bounds>) -> Bounds {
    let Some(a) = axis else {
        return engine;
    };
    let lower = engine.lower.max(a.lower);
    let upper = engine.upper.min(a.upper).max(lower);
    let method = if a.lower > engine.lower {
        a.method
    } else {
        engine.method
    };
    Bounds::new(lower, upper, engine.iterations + a.iterations, method)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::measure::testing::random_points;
    use crate::measure::{engine, Tolerance};
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn cross_polytope_gives_its_inradius() {
        // P = conv{±2 e_i} in ℝ⁴: ρ = 2/√4 = 1 for the ball; for ball-k with blocks of 2,
        // 1/(2·√(2/4)) = 1/√2.
        let d = 4;
        let pts: Vec<DVector<f64>> = (0..d)
            .flat_map(|i| {
                [2.0, -2.0].into_iter().map(move |s| {
                    let mut e = DVector::zeros(d);
                    e[i] = s;
                    e
                })
            })
            .collect();
        let set = SupportSet::hull(&pts);
        let b = axis_ray_bounds(&set, &Target::Ball).unwrap().unwrap();
        assert!((b.lower - 1.0).abs() < 1e-6, "{b:?}");
        // The rays leave through vertices, where the dual may be any normal of the
        // cone there (here e_i): a valid but loose upper bound.
        assert!(b.upper >= 1.0 - 1e-9 && b.upper <= 2.0 + 1e-9, "{b:?}");
        let k = axis_ray_bounds(&set, &Target::BallPerBody { block: 2 })
            .unwrap()
            .unwrap();
        assert!((k.lower - 0.5f64.sqrt()).abs() < 1e-6, "{k:?}");
    }

    #[test]
    fn bounds_bracket_the_exact_engine_value() {
        // Random grasps in ℝ⁶, sum and max models, ball and ball-k (blocks of 3): the
        // axis-ray bounds always bracket the engine's exact value, and the lower bound
        // is within the √d factor.
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        for case in 0..40 {
            let pts = random_points(&mut rng, 14 + case % 5, 6);
            let sets = [
                SupportSet::hull(&pts),
                SupportSet::minkowski(&pts.chunks(2).map(|c| c.to_vec()).collect::<Vec<_>>()),
            ];
            for set in &sets {
                for target in [Target::Ball, Target::BallPerBody { block: 3 }] {
                    let exact = engine::run(set, &target, &Tolerance::default(), None);
                    if !exact.closure {
                        continue;
                    }
                    let rho = exact.bounds.value;
                    let b = axis_ray_bounds(set, &target).unwrap().unwrap();
                    assert!(b.lower <= rho * (1.0 + 1e-7), "{case}: {b:?} vs {rho}");
                    assert!(b.upper >= rho * (1.0 - 1e-7), "{case}: {b:?} vs {rho}");
                    // √d for the ball; k·√block for ball-k (m_i ≥ ρ_k as ρ_k·e_i ∈ ρ_k·L).
                    let loss = match target {
                        Target::Ball => 6f64.sqrt(),
                        _ => 2.0 * 3f64.sqrt(),
                    };
                    assert!(b.lower >= rho / loss * 0.999 - 1e-9, "{case}: {b:?}");
                    let t = tighten(exact.bounds.clone(), Some(b));
                    assert!((t.lower - rho).abs() <= 1e-7 * rho, "{case}: {t:?}");
                    assert!(t.upper >= t.lower);
                }
            }
        }
    }

    #[test]
    fn summand_bound_is_below_the_engine_value() {
        // Two blocks of 3: L = L_1 ⊕ L_2, each a small simplex around its block's origin.
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let lists: Vec<Vec<DVector<f64>>> = (0..2)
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
            .collect();
        let target = Target::PolytopeSum(lists);
        let mut checked = 0;
        for _ in 0..20 {
            let pts = random_points(&mut rng, 16, 6);
            let set = SupportSet::hull(&pts);
            let exact = engine::run(&set, &target, &Tolerance::default(), None);
            if !exact.closure {
                continue;
            }
            let b = summand_bounds(&set, &target).unwrap().unwrap();
            assert!(b.lower > 0.0 && b.lower <= exact.bounds.value * (1.0 + 1e-7));
            checked += 1;
        }
        assert!(checked >= 5, "{checked}");
    }

    #[test]
    fn no_closure_gives_a_zero_lower_bound() {
        // All points in a half-space: some axis ray cannot leave the origin.
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let pts: Vec<DVector<f64>> = random_points(&mut rng, 20, 5)
            .into_iter()
            .map(|mut p| {
                p[0] = p[0].abs();
                p
            })
            .collect();
        let b = axis_ray_bounds(&SupportSet::hull(&pts), &Target::Ball)
            .unwrap()
            .unwrap();
        assert_eq!(b.lower, 0.0);
    }
}
