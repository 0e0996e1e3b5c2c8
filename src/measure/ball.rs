//! The `ball` and `ball-k` measures and the engine's public entry points, plus the slow
//! facet-enumeration twins used by tests and benchmarks.

use nalgebra::DVector;

use super::engine::{self, SupportSet};
use super::hull::{ConvexHull, HullError};
use super::{EngineResult, ForceModel, MeasureError, Target, Tolerance};
use crate::wrench::WrenchSystem;

/// The largest scaling of `target` inside the feasible wrench set of `sys` under `model`.
/// Fails only when `model` has groups that do not partition the contacts.
pub fn largest_scale(
    sys: &WrenchSystem,
    model: &ForceModel,
    target: &Target,
    tol: &Tolerance,
) -> Result<EngineResult, MeasureError> {
    let set = SupportSet::from_system(sys, model)?;
    Ok(engine::run(&set, target, tol, None))
}

/// The largest scaling of `target` inside `conv({0} ∪ points)` (when the origin is
/// interior this is `conv(points)`). Facet indices refer to `points`.
pub fn largest_scale_points(
    points: &[DVector<f64>],
    target: &Target,
    tol: &Tolerance,
) -> EngineResult {
    engine::run(&SupportSet::hull(points), target, tol, None)
}

/// As [`largest_scale_points`], with an early stop for cover algorithms: the run ends as
/// soon as the certified lower bound reaches `rho0` (`reached_threshold = true`: the
/// points are a cover of `rho0·L`, and `support` lists points whose hull already is),
/// or, when `ρ < rho0`, as soon as that is proven: by a supporting halfspace queried
/// along `best_query` with `h_P(a)/h_L(a) < rho0` (`below_threshold = true`), or by the
/// confirmed nearest facet met first (`confirmed = true`, `facet` is a true facet of
/// `conv(points)` with `offset / h_L(normal) < rho0`, spanned by
/// `facet.support_points`). When the tolerance stops the run first, neither holds and
/// the bounds say how far it got. Not in closure: `closure = false`, `separating` is a direction `a` with
/// `a·p ≤ 0` (within tolerance) for every point.
pub fn largest_scale_points_until(
    points: &[DVector<f64>],
    target: &Target,
    tol: &Tolerance,
    rho0: f64,
) -> EngineResult {
    engine::run(&SupportSet::hull(points), target, tol, Some(rho0))
}

/// Residual radius of `conv({0} ∪ points)` by facet enumeration (the slow twin): the
/// smallest facet offset of the hull, 0 when the origin is not interior.
pub fn ball_by_enumeration(points: &[DVector<f64>]) -> Result<f64, HullError> {
    let Some(d) = points.first().map(|p| p.len()) else {
        return Err(HullError::TooFewPoints);
    };
    let mut pts = points.to_vec();
    pts.push(DVector::zeros(d));
    let h = ConvexHull::new(&pts)?;
    Ok(h.min_offset().max(0.0))
}

/// The largest scaling of `target` in `conv({0} ∪ points)` by facet enumeration:
/// `min_F b_F / h_L(a_F)` over the hull's facets (0 when the origin is not interior).
pub fn scale_by_enumeration(points: &[DVector<f64>], target: &Target) -> Result<f64, HullError> {
    let Some(d) = points.first().map(|p| p.len()) else {
        return Err(HullError::TooFewPoints);
    };
    let mut pts = points.to_vec();
    pts.push(DVector::zeros(d));
    let h = ConvexHull::new(&pts)?;
    if !h.contains_origin_interior() {
        return Ok(0.0);
    }
    let mut best = f64::INFINITY;
    for f in &h.facets {
        let hl = target_support(target, &f.normal);
        if hl > 0.0 {
            best = best.min(f.offset / hl);
        }
    }
    Ok(best)
}

/// `h_L(u)` of a target (any `u`).
pub fn target_support(target: &Target, u: &DVector<f64>) -> f64 {
    match target {
        Target::Ball => u.norm(),
        Target::BallPerBody { block } => u
            .as_slice()
            .chunks((*block).max(1))
            .map(|c| c.iter().map(|x| x * x).sum::<f64>().sqrt())
            .sum(),
        Target::Polytope(vs) => vs
            .iter()
            .map(|v| v.dot(u))
            .fold(f64::NEG_INFINITY, f64::max),
        Target::PolytopeSum(ls) => ls
            .iter()
            .map(|vs| {
                vs.iter()
                    .map(|v| v.dot(u))
                    .fold(f64::NEG_INFINITY, f64::max)
                    .max(0.0)
            })
            .sum(),
    }
}

/// A point of `L` that maximizes `u` (a subgradient of `h_L` at `u`: the direction of the
/// ray that tests the face of `P` with normal `u`). A polytope target with no vertex on
/// the positive side of `u` gives the origin (`L` is taken with it, as in `h_L ≥ 0`
/// directions only).
pub fn target_argmax(target: &Target, u: &DVector<f64>) -> DVector<f64> {
    let argmax = |vs: &[DVector<f64>]| -> Option<DVector<f64>> {
        vs.iter()
            .filter(|v| v.len() == u.len())
            .max_by(|a, b| a.dot(u).total_cmp(&b.dot(u)))
            .filter(|v| v.dot(u) > 0.0)
            .cloned()
    };
    match target {
        Target::Ball => {
            let n = u.norm();
            if n > 0.0 {
                u / n
            } else {
                DVector::zeros(u.len())
            }
        }
        Target::BallPerBody { block } => {
            let mut z = u.clone();
            for c in z.as_mut_slice().chunks_mut((*block).max(1)) {
                let n = c.iter().map(|x| x * x).sum::<f64>().sqrt();
                if n > 0.0 {
                    c.iter_mut().for_each(|v| *v /= n);
                }
            }
            z
        }
        Target::Polytope(vs) => argmax(vs).unwrap_or_else(|| DVector::zeros(u.len())),
        Target::PolytopeSum(ls) => {
            let mut z = DVector::zeros(u.len());
            for l in ls {
                if let Some(v) = argmax(l) {
                    z += v;
                }
            }
            z
        }
    }
}

/// Every vertex candidate of the Minkowski sum `⊕_j conv({0} ∪ groups[j])`: all sums
/// choosing the origin or one point per group — `∏ (m_j + 1)` points. For tests and
/// benchmarks only (this is what GraspIt! enumerates).
pub fn minkowski_points(groups: &[Vec<DVector<f64>>]) -> Vec<DVector<f64>> {
    let d = groups.iter().flatten().next().map_or(0, |p| p.len());
    let mut acc = vec![DVector::zeros(d)];
    for g in groups {
        let mut next = Vec::with_capacity(acc.len() * (g.len() + 1));
        for a in &acc {
            next.push(a.clone());
            for p in g {
                next.push(a + p);
            }
        }
        acc = next;
    }
    acc
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::wrench::{BodyFrame, Contact, FrictionOptions, Space};
    use nalgebra::{Point3, Vector3};

    /// Three planar normals 120° apart through the origin: ρ = cos 60° = 0.5 (§3.2.1).
    #[test]
    fn three_normals_at_120_degrees() {
        let cs: Vec<Contact> = (0..3)
            .map(|k| {
                let t = 2.0 * std::f64::consts::PI * k as f64 / 3.0;
                let p = Point3::new(t.cos(), t.sin(), 0.0);
                Contact::frictionless(p, -p.coords)
            })
            .collect();
        let sys = WrenchSystem::new(
            Space::Planar,
            &cs,
            &[BodyFrame::default()],
            &FrictionOptions::default(),
        )
        .unwrap();
        // Torques are all zero, so P is flat: not in closure.
        let r =
            largest_scale(&sys, &ForceModel::Sum, &Target::Ball, &Tolerance::default()).unwrap();
        assert!(!r.closure);
        // In the force plane alone the triangle of normals has inradius cos 60°.
        let pts: Vec<DVector<f64>> = sys
            .all_wrenches()
            .map(|w| DVector::from_column_slice(&w.as_slice()[..2]))
            .collect();
        let r = largest_scale_points(&pts, &Target::Ball, &Tolerance::default());
        assert!((r.bounds.value - 0.5).abs() < 1e-12);
        assert!(r.confirmed);
    }

    #[test]
    fn engine_matches_enumeration_on_small_random_sets() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        for d in [2usize, 3, 4, 6] {
            for _ in 0..20 {
                let n = d + 1 + rng.random_range(0..12);
                let pts: Vec<DVector<f64>> = crate::measure::testing::random_points(&mut rng, n, d);
                let r = largest_scale_points(&pts, &Target::Ball, &Tolerance::default());
                let e = ball_by_enumeration(&pts).unwrap();
                assert!(
                    (r.bounds.value - e).abs() <= 1e-9 * e.max(1e-3),
                    "d={d} n={n}: engine {:?} vs hull {e}",
                    r.bounds
                );
                assert_eq!(r.closure, e > 1e-9, "d={d} n={n} e={e} {:?}", r.bounds);
            }
        }
    }

    #[test]
    fn minkowski_points_count() {
        let g = vec![
            vec![DVector::from_vec(vec![1.0, 0.0])],
            vec![
                DVector::from_vec(vec![0.0, 1.0]),
                DVector::from_vec(vec![1.0, 1.0]),
            ],
        ];
        assert_eq!(minkowski_points(&g).len(), 6);
        let _ = Vector3::<f64>::zeros();
    }
}
