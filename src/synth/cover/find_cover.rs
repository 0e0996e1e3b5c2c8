//! FIND COVER, OPTIMAL COVER and the MaxScale variant (§4.2–4.3), and pruning.

use nalgebra::DVector;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::oracle::{
    BadFacet, BadFacetOracle, OracleAnswer, OracleResult, Target, EXACT_RECHECK_MAX_DIM, SEE_TOL,
};
use super::{
    finite, size_bound, Candidates, CoverError, CoverOptions, CoverResult, RoundReport,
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

/// Extra samples drawn with a round's final weights to form one pool of
/// [`refine`] (together with the cover `R` itself). Measured on the ℝ⁶ benchmark
/// (n = 10⁴, seeds 1–12, with [`exchange`]): 32 samples left every seed at most 8 where
/// 16 left one at 9; the shortlist keeps a larger pool cheap (a pool costs one linear
/// scan per greedy step).
pub const REFINE_SAMPLES: usize = 32;

/// Candidates evaluated per step of the greedy inside [`refine`]: the ones reaching
/// farthest beyond the current nearest facet ([`super::baselines::greedy_cover_shortlist`]).
/// 12 and 24 gave the same sizes on the ℝ⁶ benchmark; 12 costs half.
pub const REFINE_SHORTLIST: usize = 12;

/// Pools (greedy starts) [`polish`] tries, each of [`REFINE_SAMPLES`] samples. On the ℝ⁶
/// benchmark (n = 10⁴, seeds 1–12) the final pipeline (the smallest start, then one
/// exchange search) gives sizes 6–8, mean 6.6 (greedy: 6–8), in 0.7–1.2 s; an exchange
/// search on every start gave 6–7 but took 2–3.5 s, too close to the greedy's time.
pub const REFINE_STARTS: usize = 3;

/// Candidates of `U` tried per pair in [`exchange`]: the ones reaching farthest beyond
/// the nearest facet of the set without the pair.
pub const EXCHANGE_SHORTLIST: usize = 8;

/// Threshold oracle calls [`exchange`] may spend (a bound on its cost; the search stops
/// with the best set so far).
pub const EXCHANGE_MAX_CALLS: usize = 4_000;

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

/// [`REFINE_STARTS`] pools of [`refine_pool`], drawn one after the other.
pub fn refine_pools(
    out: &FindCoverOutcome,
    cover: &[usize],
    rng: &mut ChaCha8Rng,
) -> Vec<Vec<usize>> {
    (0..REFINE_STARTS)
        .map(|_| refine_pool(out, cover, rng))
        .collect()
}

/// All of pruning for a cover `start` of `target·L`: backward elimination ([`prune`]),
/// then for each pool a greedy over it ([`refine`]); the smallest of these sets (ties: the
/// earliest, backward elimination first) goes through the 2-for-1 [`exchange`] search.
/// Ascending.
pub fn polish(
    cands: &Candidates,
    oracle: &dyn BadFacetOracle,
    start: &[usize],
    pools: &[Vec<usize>],
    target: f64,
) -> OracleResult<Vec<usize>> {
    let pruned = prune(cands, oracle, start, target)?;
    let mut best = pruned.clone();
    for pool in pools {
        let r = refine(cands, oracle, pool, target, pruned.clone())?;
        if r.len() < best.len() {
            best = r;
        }
    }
    exchange(cands, oracle, target, best)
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
) -> OracleResult<FindCoverOutcome> {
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
    let mut last: Option<(Vec<usize>, OracleAnswer)> = None;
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
        // When s ≥ n nearly every sample is all of U: the same R gives the same answer
        // (the oracle is deterministic), so ask only when R changed.
        let answer = match &last {
            Some((lr, la)) if *lr == r => la.clone(),
            _ => {
                let a = oracle.find_bad_facet(&pts, threshold)?;
                last = Some((r.clone(), a.clone()));
                a
            }
        };
        let certificate = |support: &[usize]| {
            let mut v: Vec<usize> = support.iter().map(|&i| owners[i]).collect();
            v.sort_unstable();
            v.dedup();
            v
        };
        let facet = match answer {
            OracleAnswer::Covered { lower, support } => {
                report.found = true;
                return Ok(FindCoverOutcome {
                    certificate: certificate(&support),
                    cover: Some(r),
                    scale: lower,
                    report,
                    weights: w,
                    sample_size: s,
                });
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
    Ok(match best {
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
    })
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

/// A FIND COVER success: the sample `R`, the oracle's certificate, the refine pools.
type FoundCover = (Vec<usize>, Vec<usize>, Vec<Vec<usize>>);

/// OPTIMAL COVER with pruning: see [`super::min_cover`]. Every quality in the result is
/// `oracle`'s (the oracle's own target; `_target` is the same set, kept for the callers).
pub fn optimal_cover(
    cands: &Candidates,
    _target: &Target,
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
    let u_answer = oracle.find_bad_facet(&all_pts, Some(target))?;
    if !matches!(u_answer, OracleAnswer::Covered { .. }) {
        result.quality_of_all = finite(u_answer.quality().max(0.0));
        return Ok(result);
    }
    // A certified lower bound (≥ target) for U; exact values on all of U are costly.
    result.quality_of_all = finite(u_answer.quality());
    let mut found: Option<FoundCover> = None;
    let max_group = cands.groups.iter().map(Vec::len).max().unwrap_or(1);
    for c in cover_sizes(cands.dim, cands.len(), max_group) {
        let out = find_cover(cands, oracle, c, Mode::MinCover { target }, opts, &mut rng)?;
        result.iterations += out.report.iterations;
        result.successful_iterations += out.report.successful_iterations;
        result.c = c;
        result.bound = size_bound(c, cands.dim);
        result.rounds.push(out.report.clone());
        if let Some(cover) = out.cover.clone() {
            let pools = refine_pools(&out, &cover, &mut rng);
            found = Some((cover, out.certificate, pools));
            break;
        }
    }
    // U itself covers: the fallback when every round ran out of iterations.
    let (cover, certificate, pools) =
        found.unwrap_or_else(|| (all.clone(), all.clone(), vec![all.clone()]));
    result.found = true;
    // The quality before pruning only reports; it runs beside the pruning (seconds each
    // in ℝ^{6k}; the two are independent, so the result does not depend on the order).
    let (before, indices) = rayon::join(
        || oracle.quality(&cands.points_of(&cover)),
        || {
            if opts.prune {
                polish(cands, oracle, &certificate, &pools, target)
            } else {
                Ok(cover.clone())
            }
        },
    );
    result.quality_before_pruning = finite(before?);
    result.indices = indices?;
    result.indices_before_pruning = cover;
    result.quality = finite(oracle.quality(&cands.points_of(&result.indices))?);
    Ok(result)
}

/// MaxScale with pruning: see [`super::max_scale`]. Qualities are `oracle`'s, as in
/// [`optimal_cover`]. When the round's sample size `4cd ln c` reaches `n` (small pools:
/// 54 candidates in ℝ¹² for six elements), the cover is `U` itself, the best scale any
/// sample can have, and FIND COVER's iterations are skipped; pruning does the choosing.
pub fn max_scale_cover(
    cands: &Candidates,
    _target: &Target,
    oracle: &dyn BadFacetOracle,
    size: usize,
    opts: &CoverOptions,
) -> Result<CoverResult, CoverError> {
    let all: Vec<usize> = (0..cands.len()).collect();
    let mut rng = ChaCha8Rng::seed_from_u64(opts.seed);
    let q_all = finite(oracle.quality(&cands.points_of(&all))?);
    let s = size_bound(size.max(2), cands.dim).max(1.0);
    let out = if s >= cands.len() as f64 {
        // The round's samples have `s ≥ n` candidates: `U` itself is an admissible sample,
        // and none scales better (`conv R ⊆ conv U`), so the round is not run.
        FindCoverOutcome {
            cover: Some(all.clone()),
            scale: q_all,
            certificate: all.clone(),
            report: RoundReport {
                c: size,
                sample_size: s,
                limit: 0,
                iterations: 0,
                successful_iterations: 0,
                found: true,
                failed_early: false,
            },
            weights: vec![1.0; cands.len()],
            sample_size: s,
        }
    } else {
        find_cover(cands, oracle, size, Mode::MaxScale, opts, &mut rng)?
    };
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
    let pools = refine_pools(&out, &cover, &mut rng);
    result.found = out.scale > 0.0;
    result.quality_before_pruning = if cover.len() == all.len() {
        q_all
    } else {
        finite(oracle.quality(&cands.points_of(&cover))?)
    };
    let keep =
        result.quality_before_pruning - QUALITY_SLACK * (1.0 + result.quality_before_pruning.abs());
    result.indices = if opts.prune && result.found {
        polish(cands, oracle, &cover, &pools, keep)?
    } else {
        cover.clone()
    };
    result.indices_before_pruning = cover;
    result.quality = finite(oracle.quality(&cands.points_of(&result.indices))?);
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
) -> OracleResult<Vec<usize>> {
    // Does `set` cover, the candidates `removed` just taken out of it?
    let covers_without = |set: &[usize], removed: &[usize]| -> OracleResult<Option<Vec<usize>>> {
        let pts = cands.points_of(set);
        let owners = cands.owners_of(set);
        let Some(support) = oracle.covers_without(&pts, &cands.points_of(removed), target)? else {
            return Ok(None);
        };
        let mut v: Vec<usize> = support.iter().map(|&i| owners[i]).collect();
        v.sort_unstable();
        v.dedup();
        Ok(Some(v))
    };
    let covers = |set: &[usize]| covers_without(set, &[]);
    let mut set: Vec<usize> = start.to_vec();
    set.sort_unstable();
    set.dedup();
    let Some(cert) = covers(&set)? else {
        return Ok(set);
    };
    set = cert;
    // One pass: try dropping each member of `order` still in the set; true when one went.
    let drop_pass = |set: &mut Vec<usize>, order: &[usize]| -> OracleResult<bool> {
        let mut dropped = false;
        for &i in order {
            if !set.contains(&i) {
                continue;
            }
            let rest: Vec<usize> = set.iter().copied().filter(|&j| j != i).collect();
            if let Some(cert) = covers_without(&rest, &[i])? {
                *set = cert;
                dropped = true;
            }
        }
        Ok(dropped)
    };
    if cands.dim > EXACT_RECHECK_MAX_DIM {
        // Exact qualities cost seconds each in ℝ^{6k}: no ranking, only the early-stopping
        // threshold checks, candidates tried in ascending order, pass after pass.
        loop {
            let order = set.clone();
            if !drop_pass(&mut set, &order)? {
                return Ok(set);
            }
        }
    }
    loop {
        let without =
            |i: usize| -> Vec<usize> { set.iter().copied().filter(|&j| j != i).collect() };
        let mut ranked: Vec<(f64, usize)> = Vec::new();
        for &i in &set {
            let q = oracle.quality(&cands.points_of(&without(i)))?;
            if q >= target {
                ranked.push((q, i));
            }
        }
        if ranked.is_empty() {
            break;
        }
        ranked.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
        let order: Vec<usize> = ranked.into_iter().map(|(_, i)| i).collect();
        if !drop_pass(&mut set, &order)? {
            break;
        }
    }
    Ok(set)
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
) -> OracleResult<Vec<usize>> {
    if cands.dim > EXACT_RECHECK_MAX_DIM {
        // The greedy needs exact qualities, seconds each in ℝ^{6k}.
        return Ok(pruned);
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
    )?;
    if !g.reached || g.indices.len() >= pruned.len() {
        return Ok(pruned);
    }
    let gi: Vec<usize> = g.indices.iter().map(|&j| pool[j]).collect();
    let gp = prune(cands, oracle, &gi, target)?;
    Ok(if gp.len() < pruned.len() { gp } else { pruned })
}

/// The last step of pruning: a 2-for-1 exchange search. For each pair `{i, j}` of the
/// set (ascending), the set without the pair either still covers `target·L` (both go), or
/// the oracle's bad facet of it ranks the candidates of all of `U` by how far they reach
/// beyond it, and the [`EXCHANGE_SHORTLIST`] farthest are tried in its place; the first
/// that covers replaces the pair (the result shrunk to the oracle's certificate), and the
/// search restarts, until no pair can go or [`EXCHANGE_MAX_CALLS`] threshold calls are
/// spent. Backward elimination and the greedy both stop at sets from which no *single*
/// candidate can go; this escapes some of them at the price of a few hundred threshold
/// calls on sets of a handful of candidates. Skipped in dimensions above
/// [`EXACT_RECHECK_MAX_DIM`] (threshold calls there cost up to seconds). Deterministic;
/// returns an ascending list, never larger than `set`, covering `target·L` when `set` does.
pub fn exchange(
    cands: &Candidates,
    oracle: &dyn BadFacetOracle,
    target: f64,
    set: Vec<usize>,
) -> OracleResult<Vec<usize>> {
    if cands.dim > EXACT_RECHECK_MAX_DIM || set.len() < 2 {
        return Ok(set);
    }
    let mut set = set;
    set.sort_unstable();
    set.dedup();
    let calls = std::cell::Cell::new(0usize);
    let ask = |s: &[usize]| -> OracleResult<OracleAnswer> {
        calls.set(calls.get() + 1);
        oracle.find_bad_facet(&cands.points_of(s), Some(target))
    };
    let certificate = |s: &[usize], support: &[usize]| -> Vec<usize> {
        let owners = cands.owners_of(s);
        let mut v: Vec<usize> = support.iter().map(|&k| owners[k]).collect();
        v.sort_unstable();
        v.dedup();
        v
    };
    'restart: loop {
        for a in 0..set.len() {
            for b in a + 1..set.len() {
                if calls.get() >= EXCHANGE_MAX_CALLS {
                    return Ok(set);
                }
                let rest: Vec<usize> = set
                    .iter()
                    .enumerate()
                    .filter(|&(k, _)| k != a && k != b)
                    .map(|(_, &i)| i)
                    .collect();
                let facet = match ask(&rest)? {
                    OracleAnswer::Covered { support, .. } => {
                        set = certificate(&rest, &support);
                        continue 'restart;
                    }
                    OracleAnswer::Bad { facet, .. } => facet,
                };
                if facet.normal.len() != cands.dim {
                    continue;
                }
                for p in farthest_beyond(cands, &facet, &set, EXCHANGE_SHORTLIST) {
                    if calls.get() >= EXCHANGE_MAX_CALLS {
                        return Ok(set);
                    }
                    let mut with: Vec<usize> = rest.clone();
                    with.push(p);
                    with.sort_unstable();
                    if let OracleAnswer::Covered { support, .. } = ask(&with)? {
                        set = certificate(&with, &support);
                        continue 'restart;
                    }
                }
            }
        }
        return Ok(set);
    }
}

/// The `m` candidates outside `exclude` (ascending) reaching farthest beyond `facet`
/// (`max_p a·p − b > SEE_TOL`), farthest first (ties: lower index).
fn farthest_beyond(
    cands: &Candidates,
    facet: &BadFacet,
    exclude: &[usize],
    m: usize,
) -> Vec<usize> {
    let reach = |i: usize| -> (f64, usize) {
        let v = cands.groups[i]
            .iter()
            .map(|p| facet.normal.dot(p) - facet.offset)
            .fold(f64::NEG_INFINITY, f64::max);
        (v, i)
    };
    let keep = |&(v, i): &(f64, usize)| v > SEE_TOL && exclude.binary_search(&i).is_err();
    let mut ranked: Vec<(f64, usize)> = if cands.len() >= super::oracle::PARALLEL_SCAN_MIN {
        use rayon::prelude::*;
        (0..cands.len())
            .into_par_iter()
            .map(reach)
            .filter(keep)
            .collect()
    } else {
        (0..cands.len()).map(reach).filter(keep).collect()
    };
    let order = |x: &(f64, usize), y: &(f64, usize)| y.0.total_cmp(&x.0).then(x.1.cmp(&y.1));
    if ranked.len() > m && m > 0 {
        ranked.select_nth_unstable_by(m - 1, order);
        ranked.truncate(m);
    }
    ranked.sort_by(order);
    ranked.into_iter().map(|(_, i)| i).take(m).collect()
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

    /// Answers from the engine for its first `ok` queries, then fails.
    struct FailingOracle {
        ok: usize,
        calls: std::sync::atomic::AtomicUsize,
        inner: super::super::EngineOracle,
    }

    impl BadFacetOracle for FailingOracle {
        fn find_bad_facet(
            &self,
            points: &[&DVector<f64>],
            threshold: Option<f64>,
        ) -> OracleResult<OracleAnswer> {
            let k = self.calls.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
            if k >= self.ok {
                return Err(super::super::OracleFailure::new("test LP", "no optimum"));
            }
            self.inner.find_bad_facet(points, threshold)
        }
    }

    #[test]
    fn an_oracle_failure_reaches_the_caller_at_every_stage() {
        let pts = crate::measure::testing::random_points(&mut ChaCha8Rng::seed_from_u64(3), 40, 6);
        let cands = Candidates::from_points(6, pts).unwrap();
        let target = Target::Ball;
        let failing = |ok| FailingOracle {
            ok,
            calls: Default::default(),
            inner: super::super::EngineOracle::new(Target::Ball),
        };
        let all: Vec<usize> = (0..cands.len()).collect();
        let rho = super::super::quality(&cands, &all, &target).unwrap();
        assert!(rho > 0.0);
        let opts = CoverOptions::with_seed(1);
        // Fail at the first query, after the check of U, and deep in the pruning.
        let mut stages = 0;
        for ok in [0, 1, 5, 20, 60] {
            let o = failing(ok);
            let r = optimal_cover(&cands, &target, &o, 0.5 * rho, &opts);
            let o2 = failing(ok);
            let m = max_scale_cover(&cands, &target, &o2, 7, &opts);
            let o3 = failing(ok);
            let g = super::super::greedy_cover(&cands, &o3, Some(0.5 * rho), None);
            let calls = o.calls.load(std::sync::atomic::Ordering::SeqCst);
            if calls > ok {
                // The oracle failed: the run says so, never an answer.
                assert!(
                    matches!(r, Err(CoverError::Oracle(ref f)) if f.routine == "test LP"),
                    "{ok}: {r:?}"
                );
                stages += 1;
            } else {
                assert!(r.is_ok());
            }
            if o2.calls.load(std::sync::atomic::Ordering::SeqCst) > ok {
                assert!(matches!(m, Err(CoverError::Oracle(_))), "{ok}: {m:?}");
            }
            if o3.calls.load(std::sync::atomic::Ordering::SeqCst) > ok {
                assert!(g.is_err(), "{ok}");
            }
        }
        assert!(stages >= 4, "failures exercised at {stages} stages");
        let e: crate::error::Error = super::super::OracleFailure::new("test LP", "x").into();
        assert_eq!(e.exit_code(), 3);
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
