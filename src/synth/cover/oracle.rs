//! FIND BAD FACET (§4.3): is `ρ₀·L ⊆ conv R`, and if not, a facet of `conv R` that `ρ₀·L`
//! crosses.
//!
//! Two oracles sit behind [`BadFacetOracle`]:
//!
//! - [`EngineOracle`] (the default, every `L`): the measures module's one polytope engine
//!   ([`crate::measure::engine`]), the expanding-polytope iteration of `ALGORITHMS.md`
//!   ("FIND BAD FACET without the hull of R"). It grows `Q ⊆ conv({0} ∪ R)` from support
//!   queries, always refining the facet `(a, b)` of `Q` with the smallest key
//!   `b / h_L(a)`. When that key reaches the threshold `ρ₀`, `Q` (hence `R`) holds
//!   `ρ₀·L`: a cover, certified by the points at `Q`'s vertices (the engine's vertex
//!   support). When the support query in direction `a` returns no point beyond the
//!   facet, the facet is a *confirmed* facet of `conv R` and its key is exactly
//!   `ρ_L(conv R)`. Only the part of `conv R` near that facet is built. A run stopped by
//!   a cap answers with its certified lower bound and the best supporting halfspace it
//!   queried. A polytope target without closure (task loads) goes to the LPs below.
//! - [`LpRayOracle`] (polytope `L` given by vertices, the thesis's own method, §4.3
//!   MinCover-P / MaxScale-P): one ray-shooting LP per vertex `q` of `L`, solved with
//!   Clarabel; the LP gives `λ_R(q) = max{λ : λq ∈ conv R}` and its dual the facet hit by
//!   the ray. It is the engine's twin in the tests.
//!
//! `L` is the measures module's [`Target`], the one name for "which set L" across measure,
//! cover and plan: the unit ball `h(a) = |a|`, the direct sum of one unit ball per body
//! `h(a) = Σⱼ |a_j|` (blocks of 3 or 6), or a polytope given by vertices whose directions
//! with `h(a) ≤ 0` constrain nothing (so `conv(V ∪ {0})` is covered). Any dimension.

use nalgebra::DVector;

pub use crate::measure::Target;
pub use crate::wrench::tolerance::{GAUGE_ZERO, RANK_TOL, SEE_TOL};

/// A hyperplane `normal·x = offset` (unit normal) with `conv R` on its negative side.
#[derive(Debug, Clone, PartialEq)]
pub struct BadFacet {
    /// Unit normal, pointing away from `conv R`.
    pub normal: DVector<f64>,
    /// Offset `h_R(normal)`.
    pub offset: f64,
    /// `offset / h_L(normal)`: the largest scale of `L` this hyperplane allows.
    pub key: f64,
    /// True when it is a confirmed facet of `conv R` spanned by `d` of its points; false for
    /// a supporting hyperplane of a degenerate (lower-dimensional) `R` or of a search that
    /// hit its facet budget.
    pub confirmed: bool,
    /// A certified lower bound on `ρ_L(conv R)` (equal to `key` when confirmed: `key` is then
    /// exactly `ρ_L(conv R)`; otherwise `key` is only an upper bound).
    pub lower: f64,
}

/// The answer of FIND BAD FACET.
#[derive(Debug, Clone, PartialEq)]
pub enum OracleAnswer {
    /// `threshold·L ⊆ conv R`; `lower ≥ threshold` is a proven lower bound on `ρ_L(conv R)`,
    /// and `support` lists (indices into `R`) points whose hull already holds it.
    Covered {
        /// Proven lower bound on `ρ_L(conv R)`.
        lower: f64,
        /// Indices of points of `R` whose convex hull holds `lower·L`.
        support: Vec<usize>,
    },
    /// A hyperplane of `conv R` that `threshold·L` crosses (or, with no threshold, the facet
    /// nearest in the `L`-target, whose key is `ρ_L(conv R)`). `support` as above (the
    /// vertices of the polytope built), used by pruning.
    Bad {
        /// The facet.
        facet: BadFacet,
        /// Indices of the points of `R` used.
        support: Vec<usize>,
    },
}

impl OracleAnswer {
    /// The answer for an empty `R` (no closure, no hyperplane): every key `−∞`.
    pub fn empty_sample() -> OracleAnswer {
        OracleAnswer::Bad {
            facet: BadFacet {
                normal: DVector::zeros(0),
                offset: f64::NEG_INFINITY,
                key: f64::NEG_INFINITY,
                confirmed: false,
                lower: f64::NEG_INFINITY,
            },
            support: vec![],
        }
    }

    /// The support of a cover (`Covered`), `None` for a bad facet.
    pub fn cover_support(self) -> Option<Vec<usize>> {
        match self {
            OracleAnswer::Covered { support, .. } => Some(support),
            OracleAnswer::Bad { .. } => None,
        }
    }

    /// A proven lower bound on `ρ_L(conv R)` (exact for a confirmed `Bad` answer).
    pub fn quality(&self) -> f64 {
        match self {
            OracleAnswer::Covered { lower, .. } => *lower,
            OracleAnswer::Bad { facet, .. } => facet.lower,
        }
    }
}

/// A FIND BAD FACET query an oracle could not answer: a solver it relies on failed (an
/// LP that did not reach an optimum, or one whose dual bounds nothing). The caller must
/// handle it — the covers and the selection pass it up as an error — never a silent
/// answer from another method.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("FIND BAD FACET ({routine}): {message}")]
pub struct OracleFailure {
    /// The routine that failed.
    pub routine: &'static str,
    /// What happened.
    pub message: String,
}

impl OracleFailure {
    /// A failure of `routine`.
    pub fn new(routine: &'static str, message: impl Into<String>) -> Self {
        OracleFailure {
            routine,
            message: message.into(),
        }
    }
}

impl From<OracleFailure> for crate::error::Error {
    fn from(f: OracleFailure) -> Self {
        crate::error::Error::numeric(f.routine, f.message)
    }
}

/// An oracle's answer or why it has none.
pub type OracleResult<T> = Result<T, OracleFailure>;

/// FIND BAD FACET for one target `L`: given the points of a sample `R` and a threshold
/// `ρ₀` (`None` for MaxScale: always return the nearest facet), answer as [`OracleAnswer`],
/// or an [`OracleFailure`] when a solver failed on the query.
pub trait BadFacetOracle: Sync {
    /// Runs the query on `points` (the points of `R`).
    fn find_bad_facet(
        &self,
        points: &[&DVector<f64>],
        threshold: Option<f64>,
    ) -> OracleResult<OracleAnswer>;
    /// The exact scale `ρ_L(conv points)` (no early stop), at most `+∞` for an unbounded
    /// target; used to recompute qualities from scratch.
    fn quality(&self, points: &[&DVector<f64>]) -> OracleResult<f64> {
        Ok(self.find_bad_facet(points, None)?.quality())
    }
    /// A quick refutation of `threshold·L ⊆ conv({0} ∪ R)`: a supporting halfspace of it
    /// whose key is below `threshold`, found from rays toward `toward` (the points just
    /// removed from `R` by a prune: the hull shrinks there), or `None` when the rays prove
    /// nothing — then [`Self::find_bad_facet`] answers. An answer is certified, so it is
    /// the one `find_bad_facet` would give up to the facet; the default proves nothing.
    fn refute(
        &self,
        points: &[&DVector<f64>],
        toward: &[&DVector<f64>],
        threshold: f64,
    ) -> Option<BadFacet> {
        let _ = (points, toward, threshold);
        None
    }
    /// Does `conv({0} ∪ R)` hold `threshold·L`? [`Self::refute`] first, then
    /// [`Self::find_bad_facet`]; the support of a cover as in [`OracleAnswer::Covered`].
    fn covers_without(
        &self,
        points: &[&DVector<f64>],
        removed: &[&DVector<f64>],
        threshold: f64,
    ) -> OracleResult<Option<Vec<usize>>> {
        if self.refute(points, removed, threshold).is_some() {
            return Ok(None);
        }
        Ok(self
            .find_bad_facet(points, Some(threshold))?
            .cover_support())
    }
}

/// Ray-shooting LPs per removed point in [`EngineOracle`]'s [`BadFacetOracle::refute`]
/// (the ray toward the point, then toward the points of `L` maximizing each dual found).
pub const REFUTE_STEPS: usize = 3;

/// Removed points whose rays [`EngineOracle`]'s [`BadFacetOracle::refute`] tries (the
/// first ones; on the 2-part plan of `benches/fixture.rs` 115 of its 126 refutations came
/// from the first five of a member's 45 wrenches).
pub const REFUTE_RAYS: usize = 5;

/// Point sets at least this large are scanned in parallel by the support queries of the
/// find cover's weighted-sample scans (rayon; the reduction keeps the first maximum, as
/// the serial scan).
pub const PARALLEL_SCAN_MIN: usize = 16_384;

/// The ray-shooting LP FIND BAD FACET for a polytope `L = conv(vertices ∪ {0})` (§4.3):
/// for each vertex `q`, `λ_R(q)` and the facet of `conv R` the ray `0q` leaves through.
/// An LP that fails is an [`OracleFailure`].
#[derive(Debug, Clone, PartialEq)]
pub struct LpRayOracle {
    /// Vertices of `L`.
    pub vertices: Vec<DVector<f64>>,
}

/// One ray-shooting query on the shooter's set `Q`: `λ_Q(q) = max{λ : λq ∈ conv({0} ∪ Q)}`
/// and the facet `(a, b)` the ray leaves through (unit `a`, `a·x ≤ b` on `conv({0} ∪ Q)`),
/// from the one ray-shooting LP ([`crate::measure::polytope::RayShooter`]). `λ` is
/// `b / (a·q)` with `b` evaluated exactly, so it is never above the true value by more
/// than the dual's error. An [`OracleFailure`] when the solver fails or its dual is zero
/// or not finite.
pub fn ray_shoot(
    sh: &mut crate::measure::polytope::RayShooter,
    q: &DVector<f64>,
) -> OracleResult<(f64, DVector<f64>, f64)> {
    const ROUTINE: &str = "ray-shooting LP";
    let shot = sh
        .shoot(q)
        .map_err(|e| OracleFailure::new(ROUTINE, e.to_string()))?;
    let n = DVector::from_column_slice(&shot.dual);
    let len = n.norm();
    if !(len.is_finite() && len > 0.0) {
        return Err(OracleFailure::new(
            ROUTINE,
            format!(
                "the dual is {} (no face of conv R to return)",
                if len.is_finite() {
                    "zero"
                } else {
                    "not finite"
                }
            ),
        ));
    }
    // The dual's sign convention: the normal is ±z; the face the ray leaves through has
    // a·q > 0.
    let n = if n.dot(q) < 0.0 { -n / len } else { n / len };
    let off = sh.set().support_value(n.as_slice()).max(0.0);
    let nq = n.dot(q);
    let lambda = if nq > GAUGE_ZERO {
        off / nq
    } else {
        shot.lambda
    };
    Ok((lambda, n, off))
}

impl BadFacetOracle for LpRayOracle {
    fn find_bad_facet(
        &self,
        points: &[&DVector<f64>],
        threshold: Option<f64>,
    ) -> OracleResult<OracleAnswer> {
        if points.is_empty() {
            // No LP to solve: the empty sample's answer (no closure).
            return Ok(OracleAnswer::empty_sample());
        }
        // The ray-shooting LP is over conv({0} ∪ R) already; one shooter lays out R once.
        let set = support_set(points);
        let mut sh = crate::measure::polytope::RayShooter::new(&set);
        let mut worst: Option<(f64, DVector<f64>, f64)> = None;
        for q in &self.vertices {
            if q.norm() <= GAUGE_ZERO {
                continue;
            }
            let (lambda, n, off) = ray_shoot(&mut sh, q)?;
            if worst.as_ref().is_none_or(|w| lambda < w.0) {
                worst = Some((lambda, n, off));
            }
            if let (Some(t), Some(w)) = (threshold, &worst) {
                if w.0 < t {
                    break;
                }
            }
        }
        let all: Vec<usize> = (0..points.len()).collect();
        Ok(match worst {
            None => OracleAnswer::Covered {
                lower: f64::INFINITY,
                support: all,
            },
            Some((lambda, n, off)) => {
                if threshold.is_some_and(|t| lambda >= t) {
                    OracleAnswer::Covered {
                        lower: lambda,
                        support: all,
                    }
                } else {
                    OracleAnswer::Bad {
                        facet: BadFacet {
                            normal: n,
                            offset: off,
                            key: lambda,
                            confirmed: true,
                            lower: lambda,
                        },
                        support: all,
                    }
                }
            }
        })
    }
}

/// FIND BAD FACET through the measures module's engine ([`crate::measure::engine::run`]):
/// the early stop at `ρ₀` (a cover, with the engine's certificate as support), the
/// early stop below `ρ₀` (a supporting halfspace `a·x ≤ h_R(a)` with `h_R(a)/h_L(a) < ρ₀`:
/// valid for Lemma 4.2.2), or the confirmed nearest facet of `conv({0} ∪ R)` in exact
/// mode; a run stopped by its gap or a cap answers with the best supporting halfspace it
/// queried (key: an upper bound; `lower`: the certified lower bound). When `R` is not in
/// closure, the engine's separating direction `a` (`a·p ≤ 0` on `R`) is the hyperplane
/// returned.
#[derive(Debug, Clone, PartialEq)]
pub struct EngineOracle {
    /// The target `L`.
    pub target: Target,
    /// The engine's stopping rule: exact by default; a relative gap trades the exactness of
    /// answers without a threshold for time (their lower bounds stay certified).
    pub tolerance: crate::measure::Tolerance,
}

impl EngineOracle {
    /// The exact oracle for `target`.
    pub fn new(target: Target) -> Self {
        EngineOracle {
            target,
            tolerance: crate::measure::Tolerance::default(),
        }
    }
}

/// `P = conv({0} ∪ points)` as the engine's support set (the oracles' one layout of `R`).
fn support_set(points: &[&DVector<f64>]) -> crate::measure::engine::SupportSet {
    let owned: Vec<DVector<f64>> = points.iter().map(|p| (*p).clone()).collect();
    crate::measure::engine::SupportSet::hull(&owned)
}

impl EngineOracle {
    /// [`BadFacetOracle::refute`] on `set`, the support set of the points.
    fn refute_on(
        &self,
        set: &crate::measure::engine::SupportSet,
        toward: &[&DVector<f64>],
        threshold: f64,
    ) -> Option<BadFacet> {
        use crate::measure::{polytope::RayShooter, sections::dual_ascent};
        if set.is_empty() {
            return None;
        }
        let d = set.dim();
        let target = &self.target;
        let mut sh = RayShooter::new(set);
        for w in toward.iter().filter(|w| w.len() == d).take(REFUTE_RAYS) {
            let mut below: Option<DVector<f64>> = None;
            let visit = |v: f64, y: &DVector<f64>| {
                if v < threshold {
                    below = Some(y.clone());
                }
                below.is_some()
            };
            // A failed LP proves nothing: the engine answers.
            dual_ascent(&mut sh, target, (*w).clone(), REFUTE_STEPS, visit).ok()?;
            if let Some(y) = below {
                let normal = &y / y.norm();
                let offset = set.support_value(normal.as_slice());
                return Some(BadFacet {
                    key: self.target.key(&normal, offset),
                    normal,
                    offset,
                    confirmed: false,
                    lower: 0.0,
                });
            }
        }
        None
    }

    /// [`BadFacetOracle::find_bad_facet`] on `set`, the support set of `points`.
    fn answer_on(
        &self,
        set: &crate::measure::engine::SupportSet,
        points: &[&DVector<f64>],
        threshold: Option<f64>,
    ) -> OracleResult<OracleAnswer> {
        use crate::measure::engine;
        let res = engine::run(set, &self.target, &self.tolerance, threshold);
        // The engine has no solver that can fail (it answers from support queries).
        if res.reached_threshold {
            return Ok(OracleAnswer::Covered {
                lower: res.bounds.lower,
                support: res.support,
            });
        }
        if let (false, Target::Polytope(vertices)) = (res.closure, &self.target) {
            // A load can be resisted without closure: `ρ_L` of a polytope is the smallest
            // ray-shooting value over its vertices, one LP each (§4.3).
            return LpRayOracle {
                vertices: vertices.clone(),
            }
            .find_bad_facet(points, threshold);
        }
        let all: Vec<usize> = (0..points.len()).collect();
        if !res.closure {
            let normal = res.separating.unwrap_or_else(|| {
                DVector::from_element(points.first().map_or(0, |p| p.len()), 0.0)
            });
            let offset = points.iter().map(|p| normal.dot(p)).fold(0.0, f64::max);
            return Ok(OracleAnswer::Bad {
                facet: BadFacet {
                    key: 0.0,
                    normal,
                    offset,
                    confirmed: false,
                    lower: 0.0,
                },
                support: all,
            });
        }
        if let (false, Some(a)) = (res.confirmed, &res.best_query) {
            // Stopped below ρ₀, on the gap or on a cap: the best supporting halfspace
            // queried is the hyperplane of `conv R` (no point of `R` beyond it).
            let offset = set.support_value(a.as_slice());
            return Ok(OracleAnswer::Bad {
                facet: BadFacet {
                    key: self.target.key(a, offset),
                    normal: a.clone(),
                    offset,
                    confirmed: false,
                    lower: res.bounds.lower,
                },
                support: res.support,
            });
        }
        Ok(match res.facet {
            Some(f) => OracleAnswer::Bad {
                facet: BadFacet {
                    key: if res.confirmed {
                        res.bounds.lower
                    } else {
                        res.bounds.upper
                    },
                    normal: f.normal,
                    offset: f.offset,
                    confirmed: res.confirmed,
                    lower: res.bounds.lower,
                },
                support: res.support,
            },
            None => OracleAnswer::Covered {
                lower: res.bounds.lower,
                support: all,
            },
        })
    }
}

impl BadFacetOracle for EngineOracle {
    /// Rays toward the target's points that maximize each removed point (for the ball, the
    /// point's direction), each followed by up to [`REFUTE_STEPS`] − 1 steps of the dual
    /// ascent of [`crate::measure::sections`]: a dual `y` with `h_R(y)/h_L(y) < threshold`,
    /// `h_R` evaluated exactly, refutes. A failed LP proves nothing (the engine answers).
    fn refute(
        &self,
        points: &[&DVector<f64>],
        toward: &[&DVector<f64>],
        threshold: f64,
    ) -> Option<BadFacet> {
        self.refute_on(&support_set(points), toward, threshold)
    }

    fn find_bad_facet(
        &self,
        points: &[&DVector<f64>],
        threshold: Option<f64>,
    ) -> OracleResult<OracleAnswer> {
        self.answer_on(&support_set(points), points, threshold)
    }

    /// As the default, with one support set for the refutation and the engine.
    fn covers_without(
        &self,
        points: &[&DVector<f64>],
        removed: &[&DVector<f64>],
        threshold: f64,
    ) -> OracleResult<Option<Vec<usize>>> {
        let set = support_set(points);
        if self.refute_on(&set, removed, threshold).is_some() {
            return Ok(None);
        }
        Ok(self
            .answer_on(&set, points, Some(threshold))?
            .cover_support())
    }
}

/// Dimensions up to this are recomputed exactly by [`measure_quality`]; above it the
/// engine stops once it certifies the quality claimed (ℝ^{6k}: exact values cost minutes).
pub const EXACT_RECHECK_MAX_DIM: usize = 6;

/// `ρ_L(conv({0} ∪ points))` recomputed from scratch by the measures module, exact in
/// dimensions ≤ [`EXACT_RECHECK_MAX_DIM`], 0 when not in closure.
///
/// For a polytope target (`task`) without closure the measures module's ray-shooting LP
/// ([`crate::measure::polytope::task_lp`]) gives the value, as in `clampwise measure`; an
/// LP that fails there is an [`OracleFailure`].
pub fn measure_quality(points: &[&DVector<f64>], target: &Target) -> OracleResult<f64> {
    Ok(recheck_quality(points, target, None)?.0)
}

/// As [`measure_quality`], and in dimensions above [`EXACT_RECHECK_MAX_DIM`] with a
/// claimed value `at_least`, the engine stops as soon as its certified lower bound reaches
/// `at_least`. Returns the value (a certified lower bound) and whether it is exact.
pub fn recheck_quality(
    points: &[&DVector<f64>],
    target: &Target,
    at_least: Option<f64>,
) -> OracleResult<(f64, bool)> {
    use crate::measure::{
        engine::SupportSet, largest_scale_points, largest_scale_points_until, polytope, Tolerance,
    };
    let owned: Vec<DVector<f64>> = points.iter().map(|p| (*p).clone()).collect();
    let dim = owned.first().map_or(0, |p| p.len());
    let tol = Tolerance::default();
    let res = match at_least {
        Some(t) if dim > EXACT_RECHECK_MAX_DIM && t > 0.0 => {
            largest_scale_points_until(&owned, target, &tol, t * (1.0 - 1e-9))
        }
        _ => largest_scale_points(&owned, target, &tol),
    };
    if let (false, Target::Polytope(vs)) = (res.closure, target) {
        if !owned.is_empty() {
            let v = polytope::task_lp(&SupportSet::hull(&owned), vs)
                .map_err(|e| OracleFailure::new("task LP", e.to_string()))?;
            return Ok((v, true));
        }
    }
    Ok((res.bounds.lower, res.bounds.exact && !res.reached_threshold))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::measure::ball::ball_by_enumeration;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn random_points(n: usize, d: usize, seed: u64) -> Vec<DVector<f64>> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        (0..n)
            .map(|_| {
                let v = DVector::from_fn(d, |_, _| rng.random_range(-1.0..1.0));
                v.normalize() * rng.random_range(0.5..1.0)
            })
            .collect()
    }

    #[test]
    fn ball_quality_matches_full_hull_twin() {
        for (d, n, seed) in [(3, 20, 1), (3, 60, 2), (6, 40, 3), (6, 80, 4)] {
            let pts = random_points(n, d, seed);
            let refs: Vec<&DVector<f64>> = pts.iter().collect();
            let want = ball_by_enumeration(&pts).unwrap();
            let got = EngineOracle::new(Target::Ball).quality(&refs).unwrap();
            assert!((got - want).abs() < 1e-7, "d={d} n={n}: {got} vs {want}");
        }
    }

    #[test]
    fn engine_oracle_answers_carry_their_certificates() {
        // ℝ³ and ℝ⁶ against the full hull: a cover's support holds the threshold, a bad
        // answer's hyperplane supports conv R and cuts the threshold, and without a
        // threshold the exact value is the hull's nearest facet.
        for (d, n, seed) in [(3, 40, 21), (6, 60, 22), (6, 120, 23)] {
            let pts = random_points(n, d, seed);
            let refs: Vec<&DVector<f64>> = pts.iter().collect();
            let rho = ball_by_enumeration(&pts).unwrap();
            let o = EngineOracle::new(Target::Ball);
            assert!((o.quality(&refs).unwrap() - rho).abs() < 1e-9 * rho.max(1.0));
            match o.find_bad_facet(&refs, Some(0.9 * rho)).unwrap() {
                OracleAnswer::Covered { lower, support } => {
                    assert!(lower >= 0.9 * rho && support.len() < n);
                    let sub: Vec<&DVector<f64>> = support.iter().map(|&i| refs[i]).collect();
                    // The hull twin: every facet of conv(support) is at least 0.9ρ away.
                    let owned: Vec<DVector<f64>> = sub.iter().map(|p| (*p).clone()).collect();
                    let sub_rho = ball_by_enumeration(&owned).unwrap();
                    assert!(sub_rho >= 0.9 * rho * (1.0 - 1e-9), "{sub_rho} < 0.9·{rho}");
                }
                other => panic!("expected a cover, got {other:?}"),
            }
            match o.find_bad_facet(&refs, Some(1.1 * rho)).unwrap() {
                OracleAnswer::Bad { facet, .. } => {
                    assert!(facet.key < 1.1 * rho && facet.lower <= rho * (1.0 + 1e-9));
                    assert!((facet.normal.norm() - 1.0).abs() < 1e-9);
                    for p in &pts {
                        assert!(facet.normal.dot(p) <= facet.offset + 1e-12);
                    }
                }
                other => panic!("expected a bad facet, got {other:?}"),
            }
        }
    }

    #[test]
    fn refutations_are_certified_and_agree_with_the_engine() {
        // As in a prune: remove one of the farthest points (a vertex of the hull) from a
        // random set in ℝ⁶ or ℝ¹² (ball and ball-k) and ask whether the rest still holds
        // a threshold near the whole set's value. Every refutation is a supporting
        // halfspace of the rest with key below the threshold, the exact value of the rest
        // is below it too, and the combined answer is the engine's.
        let (mut refuted, mut possible) = (0, 0);
        for (d, n, seed, target) in [
            (6, 40, 31, Target::Ball),
            (6, 40, 32, Target::BallPerBody { block: 3 }),
            (12, 40, 33, Target::Ball),
            (12, 40, 34, Target::BallPerBody { block: 6 }),
        ] {
            let pts = random_points(n, d, seed);
            let o = EngineOracle::new(target.clone());
            let all: Vec<&DVector<f64>> = pts.iter().collect();
            let rho_all = o.quality(&all).unwrap();
            let mut by_norm: Vec<usize> = (0..n).collect();
            by_norm.sort_by(|&a, &b| pts[b].norm().total_cmp(&pts[a].norm()));
            for &removed in &by_norm[..6] {
                let rest: Vec<&DVector<f64>> = pts
                    .iter()
                    .enumerate()
                    .filter(|(i, _)| *i != removed)
                    .map(|(_, p)| p)
                    .collect();
                let rho = o.quality(&rest).unwrap();
                for f in [0.9, 0.99, 1.0] {
                    let t = f * rho_all;
                    if rho < t {
                        possible += 1;
                    }
                    if let Some(facet) = o.refute(&rest, &[&pts[removed]], t) {
                        refuted += 1;
                        assert!(
                            facet.key < t && rho < t,
                            "{d} {target:?}: {facet:?} {rho} {t}"
                        );
                        assert!((facet.normal.norm() - 1.0).abs() < 1e-9);
                        for p in &rest {
                            assert!(facet.normal.dot(p) <= facet.offset + 1e-12);
                        }
                    }
                    let quick = o
                        .covers_without(&rest, &[&pts[removed]], t)
                        .unwrap()
                        .is_some();
                    let full = matches!(
                        o.find_bad_facet(&rest, Some(t)).unwrap(),
                        OracleAnswer::Covered { .. }
                    );
                    assert_eq!(quick, full, "{d} {target:?} {f}");
                }
            }
        }
        // Measured: 9 of the 19 thresholds the rest misses are refuted by the rays (the
        // others go to the engine).
        assert!(
            possible > 0 && 3 * refuted >= possible,
            "{refuted} of {possible}"
        );
    }

    #[test]
    fn lp_ray_twin_agrees_on_polytope_targets() {
        let pts = random_points(40, 3, 11);
        let refs: Vec<&DVector<f64>> = pts.iter().collect();
        let axes: Vec<DVector<f64>> = (0..6)
            .map(|i| {
                let mut v = DVector::zeros(3);
                v[i / 2] = if i % 2 == 0 { 0.3 } else { -0.3 };
                v
            })
            .collect();
        let lp = LpRayOracle {
            vertices: axes.clone(),
        }
        .quality(&refs)
        .unwrap();
        let epa = EngineOracle::new(Target::Polytope(axes))
            .quality(&refs)
            .unwrap();
        assert!((lp - epa).abs() < 1e-5, "{lp} vs {epa}");
    }

    #[test]
    fn not_in_closure_gives_negative_or_flat() {
        // All points on one side: origin outside.
        let pts: Vec<DVector<f64>> = random_points(20, 3, 5)
            .into_iter()
            .map(|mut p| {
                p[0] = p[0].abs() + 0.1;
                p
            })
            .collect();
        let refs: Vec<&DVector<f64>> = pts.iter().collect();
        assert!(EngineOracle::new(Target::Ball).quality(&refs).unwrap() <= 1e-12);
        // Coplanar points.
        let flat: Vec<DVector<f64>> = random_points(10, 3, 6)
            .into_iter()
            .map(|mut p| {
                p[2] = 0.0;
                p
            })
            .collect();
        let refs: Vec<&DVector<f64>> = flat.iter().collect();
        assert!(EngineOracle::new(Target::Ball).quality(&refs).unwrap() <= 1e-12);
    }

    #[test]
    fn the_engine_oracle_resists_a_load_without_closure_as_the_lps_do() {
        // A half-space of wrenches (first coordinate ≥ 0.1): no closure, but the load
        // direction +e₀ lies in the cone, so ρ_L is positive for L = conv{0, load}.
        for (d, seed) in [(3, 41), (6, 42), (6, 43)] {
            let pts: Vec<DVector<f64>> = random_points(30, d, seed)
                .into_iter()
                .map(|mut p| {
                    p[0] = p[0].abs() + 0.1;
                    p
                })
                .collect();
            let refs: Vec<&DVector<f64>> = pts.iter().collect();
            let mut load = DVector::zeros(d);
            load[0] = 1.0;
            load[1] = 0.3;
            let target = Target::Polytope(vec![load.clone()]);
            let engine = EngineOracle::new(target.clone());
            let q = engine.quality(&refs).unwrap();
            let lp = LpRayOracle {
                vertices: vec![load.clone()],
            }
            .quality(&refs)
            .unwrap();
            let recheck = measure_quality(&refs, &target).unwrap();
            assert!(q > 0.0, "{d} {seed}: {q}");
            assert!((q - lp).abs() <= 1e-9 * lp, "{d} {seed}: {q} vs {lp}");
            assert!(
                (q - recheck).abs() <= 1e-7 * q,
                "{d} {seed}: {q} vs {recheck}"
            );
            // With a threshold: covered just below the value, a bad facet just above it
            // whose key is the value.
            let below = engine.find_bad_facet(&refs, Some(0.99 * q)).unwrap();
            assert!(matches!(below, OracleAnswer::Covered { .. }), "{below:?}");
            match engine.find_bad_facet(&refs, Some(1.01 * q)).unwrap() {
                OracleAnswer::Bad { facet, .. } => {
                    assert!((facet.key - q).abs() <= 1e-9 * q);
                    // No point of R beyond the hyperplane.
                    assert!(pts
                        .iter()
                        .all(|p| facet.normal.dot(p) <= facet.offset + 1e-9));
                }
                a => panic!("{a:?}"),
            }
        }
    }
}
