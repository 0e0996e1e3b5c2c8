//! FIND COVER, OPTIMAL COVER and the MaxScale variant (§4.2–4.3), and pruning.

use nalgebra::DVector;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::oracle::{
    BadFacet, BadFacetOracle, Gauge, OracleAnswer, EXACT_RECHECK_MAX_DIM, SEE_TOL,
};
use super::{
    finite, quality, size_bound, Candidates, CoverError, CoverOptions, CoverResult, RoundReport,
    QUALITY_SLACK,
};

/// MinCover (stop at the first cover of `ρ₀·L`) or MaxScale (run all iterations, keep
/// the best scale).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Mode {
    /// Find a cover of `target·L`.
    MinCover {
        /// `ρ₀`.
        target: f64,
    },
    /// Maximize the scale.
    MaxScale,
}

/// What one FIND COVER run produced.
#[derive(Debug, Clone, PartialEq)]
pub struct FindCoverOutcome {
    /// MinCover: the sample `R` that covers; MaxScale: the best sample seen. Ascending.
    pub cover: Option<Vec<usize>>,
    /// The oracle's quality of `cover` (MinCover: a lower bound ≥ target; MaxScale: exact).
    pub scale: f64,
    /// The candidates holding the oracle's certificate polytope (a sub-cover), ascending.
    pub certificate: Vec<usize>,
    /// Round statistics.
    pub report: RoundReport,
    /// The weights at the end of the round (relative).
    pub weights: Vec<f64>,
    /// The expected sample size `s` of the round.
    pub sample_size: f64,
}

/// Extra samples drawn with a round's final weights to form the pool of
/// [`refine`] (together with the cover `R` itself). Measured on the ℝ⁶ benchmark
/// (n = 10⁴): 16 samples reach the greedy baseline's size where 4 or 8 stay 1.3–1.5×
/// above it; the shortlist keeps the larger pool cheap.
pub const REFINE_SAMPLES: usize = 16;

/// Candidates evaluated per step of the greedy inside [`refine`]: the ones reaching
/// farthest beyond the current nearest facet ([`super::baselines::greedy_cover_shortlist`]).
/// 12 and 24 gave the same sizes on the ℝ⁶ benchmark; 12 costs half.
pub const REFINE_SHORTLIST: usize = 12;

/// The pool for [`refine`]: `cover` and [`REFINE_SAMPLES`] more samples drawn with the
/// round's final weights (the reweighted distribution of FIND COVER), ascending.
pub fn refine_pool(out: &FindCoverOutcome, cover: &[usize], rng: &mut ChaCha8Rng) -> Vec<usize> {
    let total: f64 = out.weights.iter().sum();
    let mut pool: Vec<usize> = cover.to_vec();
    if total > 0.0 {
        for _ in 0..REFINE_SAMPLES {
            pool.extend(sample(&out.weights, total, out.sample_size, rng));
        }
    }
    pool.sort_unstable();
    pool.dedup();
    pool
}

/// Weights kept below this are renormalized (only ratios matter).
const WEIGHT_RENORMALIZE: f64 = 1e200;

/// Slack (in log₂ units) of the early failure test of FIND COVER.
const EARLY_FAIL_SLACK: f64 = 1e-9;

/// The sum of the `c` largest entries of `w`.
fn top_sum(w: &[f64], c: usize) -> f64 {
    if c >= w.len() {
        return w.iter().sum();
    }
    let mut v = w.to_vec();
    let (_, _, hi) = v.select_nth_unstable_by(w.len() - c - 1, |a, b| a.total_cmp(b));
    hi.iter().sum()
}

/// Resampling attempts while `|R| > 4s` or `R` is empty.
const MAX_RESAMPLES: usize = 32;

/// Candidates (as a sorted list) having a wrench strictly beyond `facet`.
pub fn seeing(cands: &Candidates, facet: &BadFacet) -> Vec<usize> {
    let tol = SEE_TOL * (1.0 + facet.offset.abs());
    let sees = |i: &usize| {
        cands.groups[*i]
            .iter()
            .any(|p| facet.normal.dot(p) > facet.offset + tol)
    };
    if cands.len() >= super::oracle::PARALLEL_SCAN_MIN {
        use rayon::prelude::*;
        // An indexed parallel filter collects in index order: the same list as serially.
        (0..cands.len()).into_par_iter().filter(sees).collect()
    } else {
        (0..cands.len()).filter(sees).collect()
    }
}

/// FIND COVER for cover size `c` (see the module docs of [`super`]).
pub fn find_cover(
    cands: &Candidates,
    oracle: &dyn BadFacetOracle,
    c: usize,
    mode: Mode,
    opts: &CoverOptions,
    rng: &mut ChaCha8Rng,
) -> FindCoverOutcome {
    let n = cands.len();
    let d = cands.dim;
    let s = size_bound(c.max(2), d).max(1.0);
    let ratio = n as f64 / c as f64;
    let limit = if ratio > 1.0 {
        1 + (8.0 * c as f64 * ratio.log2()).ceil() as usize
    } else {
        1
    };
    let cap = 4 * limit + 16;
    let mut w = vec![1.0f64; n];
    let mut report = RoundReport {
        c,
        sample_size: s,
        limit,
        iterations: 0,
        successful_iterations: 0,
        found: false,
        failed_early: false,
    };
    let mut best: Option<(f64, Vec<usize>, Vec<usize>)> = None;
    // True weights are w · 2^log2_scale (renormalization keeps w finite).
    let mut log2_scale = 0.0f64;
    while report.successful_iterations < limit && report.iterations < cap {
        report.iterations += 1;
        let total: f64 = w.iter().sum();
        let r = sample(&w, total, s, rng);
        let pts = cands.points_of(&r);
        let owners = cands.owners_of(&r);
        let threshold = match mode {
            Mode::MinCover { target } => Some(target),
            Mode::MaxScale => None,
        };
        let answer = oracle.find_bad_facet(&pts, threshold);
        let certificate = |support: &[usize]| {
            let mut v: Vec<usize> = support.iter().map(|&i| owners[i]).collect();
            v.sort_unstable();
            v.dedup();
            v
        };
        let facet = match answer {
            OracleAnswer::Covered { lower, support } => {
                report.found = true;
                return FindCoverOutcome {
                    certificate: certificate(&support),
                    cover: Some(r),
                    scale: lower,
                    report,
                    weights: w,
                    sample_size: s,
                };
            }
            OracleAnswer::Bad { facet, support } => {
                if mode == Mode::MaxScale
                    && facet.lower.is_finite()
                    && best.as_ref().is_none_or(|b| facet.lower > b.0)
                {
                    best = Some((facet.lower, r.clone(), certificate(&support)));
                }
                facet
            }
        };
        if facet.normal.is_empty() {
            continue;
        }
        if let Mode::MinCover { target } = mode {
            // An unconfirmed hyperplane that target·L does not cross says nothing.
            if facet.key >= target {
                continue;
            }
        }
        let uf = seeing(cands, &facet);
        let wf: f64 = uf.iter().map(|&i| w[i]).sum();
        if !uf.is_empty() && wf <= total / (opts.k * c as f64) {
            for &i in &uf {
                w[i] *= 2.0;
            }
            report.successful_iterations += 1;
            if total > WEIGHT_RENORMALIZE {
                for x in w.iter_mut() {
                    *x /= total;
                }
                log2_scale += total.log2();
            }
            // Lemma 4.2.4's argument as an early failure test: every successful iteration
            // doubles a member of any cover C of size c (Lemma 4.2.2), so
            // w(C) ≥ c·2^{t/c}; if even the c heaviest candidates weigh less, no cover
            // of size c exists.
            if let Mode::MinCover { .. } = mode {
                let t = report.successful_iterations as f64;
                let top = top_sum(&w, c);
                if top.log2() + log2_scale < (c as f64).log2() + t / c as f64 - EARLY_FAIL_SLACK {
                    report.failed_early = true;
                    break;
                }
            }
        }
    }
    match best {
        Some((scale, cover, certificate)) if mode == Mode::MaxScale => {
            report.found = true;
            FindCoverOutcome {
                cover: Some(cover),
                scale,
                certificate,
                report,
                weights: w,
                sample_size: s,
            }
        }
        _ => FindCoverOutcome {
            cover: None,
            scale: f64::NEG_INFINITY,
            certificate: vec![],
            report,
            weights: w,
            sample_size: s,
        },
    }
}

/// Samples each candidate independently with `1 − (1 − w/W)^s`, resampling while the
/// sample is empty or larger than `4s`.
fn sample(w: &[f64], total: f64, s: f64, rng: &mut ChaCha8Rng) -> Vec<usize> {
    let probs: Vec<f64> = w
        .iter()
        .map(|&x| {
            let f = (x / total).min(1.0);
            if f >= 1.0 {
                1.0
            } else {
                -(s * (-f).ln_1p()).exp_m1()
            }
        })
        .collect();
    let mut r = Vec::new();
    for _ in 0..MAX_RESAMPLES {
        r.clear();
        for (i, &p) in probs.iter().enumerate() {
            if rng.random::<f64>() < p {
                r.push(i);
            }
        }
        if !r.is_empty() && (r.len() as f64) <= 4.0 * s {
            break;
        }
    }
    r
}

/// The cover sizes OPTIMAL COVER tries: `c₀`, then `⌈c₀·(5/4)^j⌉` for `j = 1, 2, …` (the
/// thesis's geometric sequence of ratio 5/4), without repeats, up to `n`. `c₀` is the
/// fewest candidates that can hold `d + 1` wrenches (a full-dimensional hull around the
/// origin needs `d + 1` points): `max(2, ⌈(d + 1)/m⌉)` with `m` the largest number of
/// wrenches of a candidate — `d + 1` for point candidates, where the thesis starts at
/// `c ≈ d` ("i = lg d", `c > d`).
pub fn cover_sizes(d: usize, n: usize, max_group: usize) -> Vec<usize> {
    let n = n.max(1);
    let c0 = (d + 1).div_ceil(max_group.max(1)).max(2);
    let mut out: Vec<usize> = Vec::new();
    let mut j = 0;
    loop {
        let c = ((c0 as f64) * 1.25f64.powi(j)).ceil() as usize;
        let c = c.min(n);
        if out.last() != Some(&c) {
            out.push(c);
        }
        if c >= n {
            break;
        }
        j += 1;
    }
    out
}

/// OPTIMAL COVER with pruning: see [`super::min_cover`].
pub fn optimal_cover(
    cands: &Candidates,
    gauge: &Gauge,
    oracle: &dyn BadFacetOracle,
    target: f64,
    opts: &CoverOptions,
) -> Result<CoverResult, CoverError> {
    let all: Vec<usize> = (0..cands.len()).collect();
    let mut rng = ChaCha8Rng::seed_from_u64(opts.seed);
    let mut result = CoverResult {
        found: false,
        indices: vec![],
        indices_before_pruning: vec![],
        quality: 0.0,
        quality_before_pruning: 0.0,
        quality_of_all: 0.0,
        c: 0,
        bound: 0.0,
        iterations: 0,
        successful_iterations: 0,
        rounds: vec![],
        seed: opts.seed,
    };
    // Does any cover exist? (One oracle call on all of U.)
    let all_pts = cands.points_of(&all);
    let u_answer = oracle.find_bad_facet(&all_pts, Some(target));
    if !matches!(u_answer, OracleAnswer::Covered { .. }) {
        result.quality_of_all = finite(u_answer.quality().max(0.0));
        return Ok(result);
    }
    // A certified lower bound (≥ target) for U; exact values on all of U are costly.
    result.quality_of_all = finite(u_answer.quality());
    let mut found: Option<(Vec<usize>, Vec<usize>, Vec<usize>)> = None;
    let max_group = cands.groups.iter().map(Vec::len).max().unwrap_or(1);
    for c in cover_sizes(cands.dim, cands.len(), max_group) {
        let out = find_cover(cands, oracle, c, Mode::MinCover { target }, opts, &mut rng);
        result.iterations += out.report.iterations;
        result.successful_iterations += out.report.successful_iterations;
        result.c = c;
        result.bound = size_bound(c, cands.dim);
        result.rounds.push(out.report.clone());
        if let Some(cover) = out.cover.clone() {
            let pool = refine_pool(&out, &cover, &mut rng);
            found = Some((cover, out.certificate, pool));
            break;
        }
    }
    // U itself covers: the fallback when every round ran out of iterations.
    let (cover, certificate, pool) =
        found.unwrap_or_else(|| (all.clone(), all.clone(), all.clone()));
    result.found = true;
    result.quality_before_pruning = quality(cands, &cover, gauge);
    result.indices = if opts.prune {
        let pruned = prune(cands, oracle, &certificate, target);
        refine(cands, oracle, &pool, target, pruned)
    } else {
        cover.clone()
    };
    result.indices_before_pruning = cover;
    result.quality = quality(cands, &result.indices, gauge);
    Ok(result)
}

/// MaxScale with pruning: see [`super::max_scale`].
pub fn max_scale_cover(
    cands: &Candidates,
    gauge: &Gauge,
    oracle: &dyn BadFacetOracle,
    size: usize,
    opts: &CoverOptions,
) -> Result<CoverResult, CoverError> {
    let all: Vec<usize> = (0..cands.len()).collect();
    let mut rng = ChaCha8Rng::seed_from_u64(opts.seed);
    let out = find_cover(cands, oracle, size, Mode::MaxScale, opts, &mut rng);
    let q_all = quality(cands, &all, gauge);
    let mut result = CoverResult {
        found: false,
        indices: vec![],
        indices_before_pruning: vec![],
        quality: 0.0,
        quality_before_pruning: 0.0,
        quality_of_all: finite(q_all.max(0.0)),
        c: size,
        bound: size_bound(size, cands.dim),
        iterations: out.report.iterations,
        successful_iterations: out.report.successful_iterations,
        rounds: vec![out.report.clone()],
        seed: opts.seed,
    };
    let Some(cover) = out.cover.clone() else {
        return Ok(result);
    };
    let pool = refine_pool(&out, &cover, &mut rng);
    result.found = out.scale > 0.0;
    result.quality_before_pruning = quality(cands, &cover, gauge);
    let keep =
        result.quality_before_pruning - QUALITY_SLACK * (1.0 + result.quality_before_pruning.abs());
    result.indices = if opts.prune && result.found {
        let pruned = prune(cands, oracle, &cover, keep);
        refine(cands, oracle, &pool, keep, pruned)
    } else {
        cover.clone()
    };
    result.indices_before_pruning = cover;
    result.quality = quality(cands, &result.indices, gauge);
    Ok(result)
}

/// Prunes the cover `start` of `target·L`: shrink to the oracle's certificate, then drop
/// candidates one at a time while the target still holds, the one whose removal keeps the
/// highest quality first (ties: lower index), pass after pass. In dimensions above
/// [`EXACT_RECHECK_MAX_DIM`] the ranking is skipped (ascending order, threshold checks
/// only). Returns an ascending list.
pub fn prune(
    cands: &Candidates,
    oracle: &dyn BadFacetOracle,
    start: &[usize],
    target: f64,
) -> Vec<usize> {
    let covers = |set: &[usize]| -> Option<Vec<usize>> {
        let pts = cands.points_of(set);
        let owners = cands.owners_of(set);
        match oracle.find_bad_facet(&pts, Some(target)) {
            OracleAnswer::Covered { support, .. } => {
                let mut v: Vec<usize> = support.iter().map(|&i| owners[i]).collect();
                v.sort_unstable();
                v.dedup();
                Some(v)
            }
            OracleAnswer::Bad { .. } => None,
        }
    };
    let mut set: Vec<usize> = start.to_vec();
    set.sort_unstable();
    set.dedup();
    let Some(cert) = covers(&set) else {
        return set;
    };
    set = cert;
    if cands.dim > EXACT_RECHECK_MAX_DIM {
        // Exact qualities cost seconds each in ℝ^{6k}: no ranking, only the early-stopping
        // threshold checks, candidates tried in ascending order, pass after pass.
        loop {
            let mut dropped = false;
            for i in set.clone() {
                if !set.contains(&i) {
                    continue;
                }
                let rest: Vec<usize> = set.iter().copied().filter(|&j| j != i).collect();
                if let Some(cert) = covers(&rest) {
                    set = cert;
                    dropped = true;
                }
            }
            if !dropped {
                return set;
            }
        }
    }
    loop {
        let without =
            |i: usize| -> Vec<usize> { set.iter().copied().filter(|&j| j != i).collect() };
        let mut ranked: Vec<(f64, usize)> = set
            .iter()
            .map(|&i| {
                let rest = without(i);
                let q = oracle.quality(&cands.points_of(&rest));
                (q, i)
            })
            .filter(|&(q, _)| q >= target)
            .collect();
        if ranked.is_empty() {
            break;
        }
        ranked.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
        let mut dropped = false;
        for (_, i) in ranked {
            if !set.contains(&i) {
                continue;
            }
            let rest: Vec<usize> = set.iter().copied().filter(|&j| j != i).collect();
            if let Some(cert) = covers(&rest) {
                set = cert;
                dropped = true;
            }
        }
        if !dropped {
            break;
        }
    }
    set
}

/// The second half of pruning: a greedy restricted to the pool (`R` and
/// [`REFINE_SAMPLES`] more weighted samples, a few hundred candidates instead of `n`),
/// evaluating per step only the [`REFINE_SHORTLIST`] candidates reaching farthest beyond
/// the nearest facet, itself pruned; the smaller of that and `pruned` is kept (ties:
/// `pruned`). Backward elimination alone stops at a set from which no single candidate
/// can go, often well above the greedy size. Skipped in dimensions above
/// [`EXACT_RECHECK_MAX_DIM`], where the exact qualities a greedy needs cost seconds each.
pub fn refine(
    cands: &Candidates,
    oracle: &dyn BadFacetOracle,
    pool: &[usize],
    target: f64,
    pruned: Vec<usize>,
) -> Vec<usize> {
    if cands.dim > EXACT_RECHECK_MAX_DIM {
        // The greedy needs exact qualities, seconds each in ℝ^{6k}.
        return pruned;
    }
    let sub = Candidates {
        dim: cands.dim,
        groups: pool.iter().map(|&i| cands.groups[i].clone()).collect(),
    };
    let g = super::baselines::greedy_cover_shortlist(
        &sub,
        oracle,
        Some(target),
        None,
        Some(REFINE_SHORTLIST),
    );
    if !g.reached || g.indices.len() >= pruned.len() {
        return pruned;
    }
    let gi: Vec<usize> = g.indices.iter().map(|&j| pool[j]).collect();
    let gp = prune(cands, oracle, &gi, target);
    if gp.len() < pruned.len() {
        gp
    } else {
        pruned
    }
}

/// The points of a candidate list as owned vectors (helper for callers outside the crate).
pub fn owned_points(cands: &Candidates, indices: &[usize]) -> Vec<DVector<f64>> {
    cands.points_of(indices).into_iter().cloned().collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cover_sizes_start_at_dimension() {
        let s = cover_sizes(6, 100, 1);
        assert_eq!(s[0], 7);
        assert!(s.windows(2).all(|w| w[0] < w[1]));
        assert_eq!(*s.last().unwrap(), 100);
        assert_eq!(cover_sizes(3, 2, 1), vec![2]);
        assert_eq!(cover_sizes(6, 100, 9)[0], 2);
        assert_eq!(top_sum(&[1.0, 5.0, 2.0, 4.0], 2), 9.0);
    }

    #[test]
    fn sampling_probabilities_give_expected_size() {
        let w = vec![1.0; 1000];
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let mut total = 0;
        for _ in 0..50 {
            total += sample(&w, 1000.0, 100.0, &mut rng).len();
        }
        let mean = total as f64 / 50.0;
        // E|R| = n (1 − (1 − 1/n)^s) ≈ 95.2 for n = 1000, s = 100.
        assert!((mean - 95.2).abs() < 5.0, "{mean}");
    }
}
