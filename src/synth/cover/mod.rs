//! Randomized cover synthesis (thesis chapter 4): MinCover-L and MaxScale-L.
//!
//! The candidates `U` are groups of wrenches in ℝ^d (d = 3, 6, 3k, 6k): a frictional
//! contact contributes all its cone wrenches as one choice, never split. A *cover* is a set
//! `C ⊆ U` of candidates with `ρ·L ⊆ conv C` (force model `sum`, §2.1), where `L` is the
//! unit ball (`ball`), one unit ball per body (`ball-k`), or a polytope (`nasty`, `task`,
//! `axes`), see [`CoverMeasure`].
//!
//! - [`min_cover`]: OPTIMAL COVER (§4.2): FIND COVER for `c = ⌈c₀·(5/4)^j⌉`, `j = 0, 1, …`
//!   (the thesis's `c = (5/4)^i` "from i = lg d"; `c₀` is the fewest candidates holding
//!   `d + 1` wrenches, see [`find_cover::cover_sizes`]), until one succeeds; then the cover
//!   is pruned. A round also stops, failed, as soon as the weights prove that no cover of
//!   size `c` exists (Lemma 4.2.4's counting argument, [`RoundReport::failed_early`]).
//! - [`max_scale`]: FIND COVER for the given `c` with the oracle always returning the
//!   nearest facet; the best scale seen over the run is kept (§4.3 MaxScale).
//! - FIND COVER ([`find_cover()`](find_cover::find_cover)): multiplicative reweighting. Each candidate is sampled with
//!   `Pr(p) = 1 − (1 − w_p/w(U))^s`, `s = 4cd ln c` (resampled while `|R| > 4s`); FIND BAD
//!   FACET ([`oracle`]) returns a facet `F` of `conv R` (`a·x ≤ b`); `U_F` = candidates
//!   with a wrench `p` with `a·p > b`; when `w(U_F) ≤ w(U)/(kc)` (k = [`K_THESIS`] = 2) the
//!   weights of `U_F` are doubled (a *successful* iteration). At most
//!   `I = 1 + ⌈8c lg(n/c)⌉` successful iterations (the pseudo-code's limit, twice
//!   Lemma 4.2.4's `4c lg(n/c)` for k = 2), and at most `4I + 16` iterations in all.
//! - Pruning ([`find_cover::prune`]): the cover is first shrunk to the candidates holding
//!   the vertices of the oracle's certificate polytope, then candidates are dropped one at a
//!   time while the target still holds, in the order "the one whose removal keeps the
//!   highest quality first" (ties: lower index), pass after pass until none can go. Then
//!   ([`find_cover::refine`], ℝ³ and ℝ⁶), for each of [`find_cover::REFINE_STARTS`]
//!   pools of `R` and [`find_cover::REFINE_SAMPLES`] more samples drawn with the round's
//!   final weights (a few thousand candidates, not `n`), a greedy is run on the pool,
//!   evaluating per step only the [`find_cover::REFINE_SHORTLIST`] candidates reaching
//!   farthest beyond the nearest facet, and pruned the same way; the smallest of these
//!   sets then goes through a 2-for-1 exchange search ([`find_cover::exchange`]: replace
//!   two members by one candidate of `U` while the target holds), see
//!   [`find_cover::polish`].
//! - Baselines ([`baselines`]): greedy from a closure seed, and the exhaustive minimum.
//! - Faces (§4.4, [`faces`]): candidates are whole triangles of a part's boundary.
//!
//! Every returned cover's quality is recomputed from scratch ([`quality`]) on the chosen
//! candidates' wrenches. Randomness comes from a seeded `ChaCha8Rng`: same input and seed,
//! same answer.

pub mod baselines;
pub mod faces;
pub mod find_cover;
pub mod oracle;

use nalgebra::DVector;
use serde::Serialize;

pub use baselines::{
    exhaustive_max_scale, exhaustive_min_cover, greedy_cover, greedy_cover_shortlist, GreedyResult,
};
pub use find_cover::{exchange, find_cover, polish, prune, FindCoverOutcome, Mode};
pub use oracle::{
    BadFacetOracle, EngineOracle, LpRayOracle, OracleAnswer, OracleFailure, OracleResult, Target,
};

/// The constant `k` of the success test `w(U_F) ≤ w(U)/(kc)`: the thesis's k = 2
/// (Lemma 4.2.3 holds for it with `d > 2`, `c > 43`; Lemma 4.2.4 then bounds the
/// successful iterations by `4c lg(n/c)`).
pub const K_THESIS: f64 = 2.0;

/// Relative slack when comparing a recomputed quality with the target it must reach.
pub const QUALITY_SLACK: f64 = 1e-9;

/// A set of candidates: wrenches in ℝ^dim, grouped (one group = one choice).
#[derive(Debug, Clone, PartialEq)]
pub struct Candidates {
    /// Dimension of the wrench space.
    pub dim: usize,
    /// The wrenches of each candidate.
    pub groups: Vec<Vec<DVector<f64>>>,
}

/// Why a candidate set or a request is unusable.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum CoverError {
    /// No candidates.
    #[error("no candidates")]
    Empty,
    /// A candidate has no wrench.
    #[error("candidate {0} has no wrenches")]
    EmptyGroup(usize),
    /// A wrench has the wrong length.
    #[error("candidate {candidate}: a wrench has {got} coordinates, expected {dim}")]
    Dimension {
        /// Candidate index.
        candidate: usize,
        /// Its length.
        got: usize,
        /// Expected.
        dim: usize,
    },
    /// A wrench has a NaN or infinite coordinate.
    #[error("candidate {0}: a wrench coordinate is not finite")]
    NotFinite(usize),
    /// Bad parameter (target, size, loads).
    #[error("{0}")]
    Parameter(String),
    /// The FIND BAD FACET oracle failed on a query (a solver failure, not bad input).
    #[error(transparent)]
    Oracle(#[from] OracleFailure),
}

impl Candidates {
    /// Validated candidates.
    pub fn new(dim: usize, groups: Vec<Vec<DVector<f64>>>) -> Result<Self, CoverError> {
        if groups.is_empty() || dim == 0 {
            return Err(CoverError::Empty);
        }
        for (i, g) in groups.iter().enumerate() {
            if g.is_empty() {
                return Err(CoverError::EmptyGroup(i));
            }
            for w in g {
                if w.len() != dim {
                    return Err(CoverError::Dimension {
                        candidate: i,
                        got: w.len(),
                        dim,
                    });
                }
                if !w.iter().all(|x| x.is_finite()) {
                    return Err(CoverError::NotFinite(i));
                }
            }
        }
        Ok(Candidates { dim, groups })
    }

    /// One candidate per point (frictionless contacts).
    pub fn from_points(dim: usize, points: Vec<DVector<f64>>) -> Result<Self, CoverError> {
        Self::new(dim, points.into_iter().map(|p| vec![p]).collect())
    }

    /// Number of candidates `n`.
    pub fn len(&self) -> usize {
        self.groups.len()
    }

    /// True when there are no candidates.
    pub fn is_empty(&self) -> bool {
        self.groups.is_empty()
    }

    /// The wrenches of the candidates `indices`, in order.
    pub fn points_of(&self, indices: &[usize]) -> Vec<&DVector<f64>> {
        indices
            .iter()
            .flat_map(|&i| self.groups[i].iter())
            .collect()
    }

    /// For each wrench of [`Self::points_of`]`(indices)`, the candidate it belongs to.
    pub fn owners_of(&self, indices: &[usize]) -> Vec<usize> {
        indices
            .iter()
            .flat_map(|&i| std::iter::repeat_n(i, self.groups[i].len()))
            .collect()
    }
}

/// The set `L` whose largest scale inside `conv C` is the quality.
#[derive(Debug, Clone, PartialEq)]
pub enum CoverMeasure {
    /// Unit ball (`ball`).
    Ball,
    /// One unit ball per body block (`ball-k`), blocks of `block` coordinates.
    BallK {
        /// 3 (planar) or 6 (spatial).
        block: usize,
    },
    /// `L` = the negated candidates' own wrenches (`nasty`: a nasty finger pushes on the
    /// part with a unit force at a sampled boundary point, and the grasp must push back,
    /// Meyer/Mishra, §2.1.1; the sign convention of [`crate::measure`]).
    Nasty,
    /// `L` = conv of the origin and the negated load wrenches (`task`: external wrenches
    /// acting on the part, resisted when the fingers can apply their negatives).
    Task(Vec<DVector<f64>>),
    /// `L` = conv of `±e_i` (unit force and torque along each axis of each body, `axes`).
    Axes,
}

impl CoverMeasure {
    /// The name used on the command line.
    pub fn name(&self) -> &'static str {
        match self {
            CoverMeasure::Ball => "ball",
            CoverMeasure::BallK { .. } => "ball-k",
            CoverMeasure::Nasty => "nasty",
            CoverMeasure::Task(_) => "task",
            CoverMeasure::Axes => "axes",
        }
    }

    /// The support-function description of `L` for these candidates.
    pub fn target(&self, cands: &Candidates) -> Result<Target, CoverError> {
        let d = cands.dim;
        Ok(match self {
            CoverMeasure::Ball => Target::Ball,
            CoverMeasure::BallK { block } => {
                if *block == 0 || d % block != 0 {
                    return Err(CoverError::Parameter(format!(
                        "ball-k: block size {block} does not divide the dimension {d}"
                    )));
                }
                Target::BallPerBody { block: *block }
            }
            CoverMeasure::Nasty => {
                Target::Polytope(cands.groups.iter().flatten().map(|p| -p).collect())
            }
            CoverMeasure::Task(loads) => {
                if loads.is_empty() {
                    return Err(CoverError::Parameter("task: no load wrenches given".into()));
                }
                for (i, l) in loads.iter().enumerate() {
                    if l.len() != d || !l.iter().all(|x| x.is_finite()) {
                        return Err(CoverError::Parameter(format!(
                            "task: load {i} must have {d} finite coordinates"
                        )));
                    }
                }
                Target::Polytope(loads.iter().map(|l| -l).collect())
            }
            CoverMeasure::Axes => Target::Polytope(
                (0..2 * d)
                    .map(|i| {
                        let mut v = DVector::zeros(d);
                        v[i / 2] = if i % 2 == 0 { 1.0 } else { -1.0 };
                        v
                    })
                    .collect(),
            ),
        })
    }
}

/// Which FIND BAD FACET implementation to use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum OracleKind {
    /// The measures module's polytope engine with its early stop and certified
    /// refutations (every measure; the default).
    #[default]
    Engine,
    /// One ray-shooting LP per vertex of `L` (polytope measures only; §4.3).
    LpRay,
}

/// Settings of the randomized search.
#[derive(Debug, Clone, PartialEq)]
pub struct CoverOptions {
    /// Seed of the `ChaCha8Rng`.
    pub seed: u64,
    /// FIND BAD FACET implementation.
    pub oracle: OracleKind,
    /// The success-test constant `k`.
    pub k: f64,
    /// Prune the cover found.
    pub prune: bool,
}

impl Default for CoverOptions {
    fn default() -> Self {
        CoverOptions {
            seed: 0,
            oracle: OracleKind::default(),
            k: K_THESIS,
            prune: true,
        }
    }
}

impl CoverOptions {
    /// Default options with this seed.
    pub fn with_seed(seed: u64) -> Self {
        CoverOptions {
            seed,
            ..Default::default()
        }
    }
}

/// The oracle for `target` under `kind`.
pub fn make_oracle(
    target: &Target,
    kind: OracleKind,
) -> Result<Box<dyn BadFacetOracle>, CoverError> {
    Ok(match (kind, target) {
        (OracleKind::Engine, g) => Box::new(EngineOracle::new(g.clone())),
        (OracleKind::LpRay, Target::Polytope(vs)) => Box::new(LpRayOracle {
            vertices: vs.clone(),
        }),
        (OracleKind::LpRay, _) => {
            return Err(CoverError::Parameter(
                "the LP ray-shooting oracle needs a polytope measure (nasty, task, axes)".into(),
            ))
        }
    })
}

/// One FIND COVER run inside OPTIMAL COVER.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RoundReport {
    /// The cover size `c` tried.
    pub c: usize,
    /// Expected sample size `s = 4cd ln c`.
    pub sample_size: f64,
    /// Limit `I` on successful iterations.
    pub limit: usize,
    /// Oracle calls.
    pub iterations: usize,
    /// Successful (reweighting) iterations.
    pub successful_iterations: usize,
    /// Whether this round found a cover.
    pub found: bool,
    /// True when the round stopped because the weights proved that no cover of size `c`
    /// exists (the counting argument of Lemma 4.2.4: a cover's total weight is at least
    /// `c·2^{t/c}` after `t` successful iterations, so the `c` heaviest candidates must
    /// weigh that much).
    pub failed_early: bool,
}

/// The answer of [`min_cover`] and [`max_scale`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CoverResult {
    /// True when a cover was found (MinCover: `quality ≥ target`; MaxScale: always, when
    /// the candidates reach closure at all).
    pub found: bool,
    /// Chosen candidates after pruning, ascending.
    pub indices: Vec<usize>,
    /// The cover as FIND COVER returned it (the sample `R`), ascending.
    pub indices_before_pruning: Vec<usize>,
    /// Quality of `indices`, recomputed from scratch by the oracle of the run (the
    /// command line re-checks it again with the measures module).
    pub quality: f64,
    /// Quality of `indices_before_pruning`, recomputed from scratch.
    pub quality_before_pruning: f64,
    /// The quality all of `U` reaches: exact when no cover exists (MinCover) and for
    /// MaxScale; when a cover exists, a certified lower bound (at least the target).
    pub quality_of_all: f64,
    /// `c` of the FIND COVER round that produced the cover.
    pub c: usize,
    /// The size bound `4cd ln c` of that round.
    pub bound: f64,
    /// Oracle calls over all rounds.
    pub iterations: usize,
    /// Successful iterations over all rounds.
    pub successful_iterations: usize,
    /// The FIND COVER rounds.
    pub rounds: Vec<RoundReport>,
    /// The seed used.
    pub seed: u64,
}

/// `ρ_L(conv C)` for the candidates `indices`, computed from scratch with the engine
/// (exact: the confirmed nearest facet). Non-closure gives a value ≤ 0; the result is
/// always finite (clamped to ±1e300).
pub fn quality(cands: &Candidates, indices: &[usize], target: &Target) -> OracleResult<f64> {
    let pts = cands.points_of(indices);
    Ok(finite(EngineOracle::new(target.clone()).quality(&pts)?))
}

/// Clamps ±∞ to ±1e300 (JSON has no infinities).
pub fn finite(x: f64) -> f64 {
    if x.is_nan() {
        0.0
    } else {
        x.clamp(-1e300, 1e300)
    }
}

/// `4cd ln c`, the expected sample size and the cover-size bound of FIND COVER.
pub fn size_bound(c: usize, d: usize) -> f64 {
    4.0 * c as f64 * d as f64 * (c as f64).ln()
}

/// MinCover-L (OPTIMAL COVER): a small set of candidates whose hull holds `target·L`.
/// When all of `U` does not reach `target`, `found` is false and `quality_of_all` says
/// what `U` reaches.
pub fn min_cover(
    cands: &Candidates,
    measure: &CoverMeasure,
    target: f64,
    opts: &CoverOptions,
) -> Result<CoverResult, CoverError> {
    if !(target.is_finite() && target > 0.0) {
        return Err(CoverError::Parameter(format!(
            "the quality target must be a finite number > 0 (got {target})"
        )));
    }
    let l_set = measure.target(cands)?;
    let oracle = make_oracle(&l_set, opts.oracle)?;
    find_cover::optimal_cover(cands, &l_set, oracle.as_ref(), target, opts)
}

/// MaxScale-L: the best quality found with FIND COVER for cover size `size` (the cover
/// returned has at most about `4cd ln c` candidates before pruning).
pub fn max_scale(
    cands: &Candidates,
    measure: &CoverMeasure,
    size: usize,
    opts: &CoverOptions,
) -> Result<CoverResult, CoverError> {
    if size == 0 {
        return Err(CoverError::Parameter(
            "the cover size must be at least 1".into(),
        ));
    }
    let target = measure.target(cands)?;
    let oracle = make_oracle(&target, opts.oracle)?;
    find_cover::max_scale_cover(cands, &target, oracle.as_ref(), size, opts)
}
