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

use super::engine::SupportSet;
use super::polytope::{self, RayShot};
use super::{Bounds, MeasureError, Target};

/// Above this dimension the engine may give up before enclosing the origin (its caps),
/// so a "no closure" from it is re-checked with the axis rays.
pub const ENGINE_CLOSURE_DIM: usize = 6;

/// Name of the method in [`Bounds::method`].
pub const METHOD: &str = "axis-rays";

/// Certified bounds on `ρ_L(P)` for `L` the ball or the ball per body (see the module
/// docs); `None` for the polytope targets (their LP twin is exact:
/// [`polytope::scale_by_lp`]).
pub fn axis_ray_bounds(set: &SupportSet, target: &Target) -> Result<Option<Bounds>, MeasureError> {
    let block = match target {
        Target::Ball => None,
        Target::BallPerBody { block } => Some(*block),
        Target::Polytope(_) | Target::PolytopeSum(_) => return Ok(None),
    };
    let d = set.dim();
    if d == 0 {
        return Ok(None);
    }
    let groups = set.group_points();
    let h_l = |a: &[f64]| -> f64 {
        match block {
            None => a.iter().map(|x| x * x).sum::<f64>().sqrt(),
            Some(b) => a
                .chunks(b.max(1))
                .map(|c| c.iter().map(|x| x * x).sum::<f64>().sqrt())
                .sum(),
        }
    };
    let mut reach = vec![f64::INFINITY; d];
    let mut delta: f64 = 0.0;
    let mut upper = f64::INFINITY;
    for i in 0..d {
        for s in [1.0, -1.0] {
            let mut q = DVector::zeros(d);
            q[i] = s;
            let shot = polytope::ray_shot(set, &q)?;
            let x = point_in_p(&groups, &shot, d);
            let t = s * x[i];
            let mut off: f64 = 0.0;
            for (r, v) in x.iter().enumerate() {
                if r != i {
                    off += v * v;
                }
            }
            delta = delta.max(off.sqrt());
            reach[i] = reach[i].min(t);
            for sign in [1.0, -1.0] {
                let a: Vec<f64> = shot.dual.iter().map(|z| sign * z).collect();
                let h = h_l(&a);
                if h > 0.0 && h.is_finite() {
                    upper = upper.min(set.support_value(&a) / h);
                }
            }
        }
    }
    let lower = if reach.iter().all(|&m| m > 0.0) {
        let inv = |m: f64| 1.0 / (m * m);
        let h = match block {
            None => reach.iter().map(|&m| inv(m)).sum::<f64>().sqrt(),
            Some(b) => reach
                .chunks(b.max(1))
                .map(|c| c.iter().map(|&m| inv(m)).sum::<f64>().sqrt())
                .sum(),
        };
        (1.0 / h - delta).max(0.0)
    } else {
        0.0
    };
    Ok(Some(Bounds::new(lower, upper, 2 * d, METHOD)))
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

/// The bounds of [`axis_ray_bounds`] or [`summand_bounds`], whichever applies to `target`.
pub fn lp_bounds(set: &SupportSet, target: &Target) -> Result<Option<Bounds>, MeasureError> {
    match target {
        Target::PolytopeSum(_) => summand_bounds(set, target),
        _ => axis_ray_bounds(set, target),
    }
}

/// The wrench of the LP's forces after clipping to `f ≥ 0` and scaling each group's sum
/// to at most 1: a point of `P` (the forces are feasible for the force model).
pub(super) fn point_in_p(groups: &[Vec<DVector<f64>>], shot: &RayShot, d: usize) -> Vec<f64> {
    let mut x = vec![0.0; d];
    let mut k = 0;
    for g in groups {
        let f: Vec<f64> = shot.forces[k..k + g.len()]
            .iter()
            .map(|&v| if v.is_finite() { v.max(0.0) } else { 0.0 })
            .collect();
        k += g.len();
        let total: f64 = f.iter().sum();
        let scale = if total > 1.0 { 1.0 / total } else { 1.0 };
        for (w, fi) in g.iter().zip(&f) {
            for (r, xr) in x.iter_mut().enumerate() {
                *xr += fi * scale * w[r];
            }
        }
    }
    x
}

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
    use crate::measure::{engine, Tolerance};
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn random_points(rng: &mut ChaCha8Rng, n: usize, d: usize) -> Vec<DVector<f64>> {
        (0..n)
            .map(|_| DVector::from_fn(d, |_, _| rng.random_range(-1.0..1.0)))
            .collect()
    }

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
