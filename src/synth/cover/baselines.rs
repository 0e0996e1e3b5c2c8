//! Baselines for the randomized covers: greedy and exhaustive.
//!
//! **Greedy** ([`greedy_cover`]): start from a *closure seed* and repeatedly add the
//! candidate that raises `ρ_L` most (ties: lower index), until the target quality is
//! reached (MinCover) or the size is reached (MaxScale). Only candidates with a wrench
//! beyond the current nearest facet `F` are evaluated: any other candidate leaves `F` a
//! supporting hyperplane, so it cannot raise `ρ_L` (an exact shortcut, not a heuristic).
//! Evaluations run in parallel (rayon); the choice is deterministic.
//!
//! The **closure seed** (GJK-style): start with the candidate holding the wrench of largest
//! norm (ties: lower index); while the origin is not strictly inside the hull of the seed,
//! take the hyperplane the oracle returns (the nearest facet, whose key is ≤ 0, or a
//! hyperplane containing a lower-dimensional seed) and add the candidate reaching farthest
//! beyond it (`max_p a·p − b`; the other side when nothing lies beyond). When no candidate
//! lies beyond, `U` is not in closure.
//!
//! **Exhaustive** ([`exhaustive_min_cover`], [`exhaustive_max_scale`]): all subsets by
//! increasing size, lexicographic order; for small inputs (n ≤ 20 or so).

use rayon::prelude::*;
use serde::Serialize;

use super::oracle::{BadFacet, BadFacetOracle, OracleAnswer, OracleResult};
use super::Candidates;

/// A nearest-facet key above this counts as force closure in the greedy seed.
pub const CLOSURE_KEY: f64 = 1e-10;

/// The answer of [`greedy_cover`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GreedyResult {
    /// Chosen candidates in the order they were added.
    pub order: Vec<usize>,
    /// The same, ascending.
    pub indices: Vec<usize>,
    /// Size of the closure seed (the first candidates of `order`).
    pub seed_size: usize,
    /// Quality reached.
    pub quality: f64,
    /// True when the target (quality or size) was reached.
    pub reached: bool,
    /// Number of quality evaluations.
    pub evaluations: usize,
}

fn beyond(cands: &Candidates, i: usize, f: &BadFacet) -> f64 {
    cands.groups[i]
        .iter()
        .map(|p| f.normal.dot(p) - f.offset)
        .fold(f64::NEG_INFINITY, f64::max)
}

/// The closure seed's first candidate among those `open` admits: the one reaching farthest
/// from the origin (ties: the lower index).
pub fn closure_seed(cands: &Candidates, open: impl Fn(usize) -> bool) -> Option<usize> {
    let mut pick: Option<(f64, usize)> = None;
    for (i, g) in cands.groups.iter().enumerate().filter(|(i, _)| open(*i)) {
        let m = g.iter().map(|p| p.norm()).fold(0.0, f64::max);
        if pick.is_none_or(|p| m > p.0) {
            pick = Some((m, i));
        }
    }
    pick.map(|p| p.1)
}

/// The closure seed's next candidate among those `open` admits while `conv R` does not
/// enclose the origin: the one reaching farthest beyond `facet`, or beyond its reverse when
/// none does and the hyperplane is not a confirmed facet (a degenerate `R` may be open on
/// both sides). Ties: the lower index.
pub fn farthest_beyond(
    cands: &Candidates,
    facet: &BadFacet,
    open: impl Fn(usize) -> bool,
) -> Option<usize> {
    let mut pick: Option<(f64, usize)> = None;
    for sign in [1.0, -1.0] {
        let f = BadFacet {
            normal: &facet.normal * sign,
            offset: facet.offset * sign,
            ..facet.clone()
        };
        for i in (0..cands.len()).filter(|&i| open(i)) {
            let v = beyond(cands, i, &f);
            if v > super::oracle::SEE_TOL && pick.is_none_or(|p| v > p.0) {
                pick = Some((v, i));
            }
        }
        if pick.is_some() || facet.confirmed {
            break;
        }
    }
    pick.map(|p| p.1)
}

/// The greedy cover from the closure seed. `target`: stop when the quality reaches it;
/// `max_size`: stop at this many candidates. At least one of them should be given.
pub fn greedy_cover(
    cands: &Candidates,
    oracle: &dyn BadFacetOracle,
    target: Option<f64>,
    max_size: Option<usize>,
) -> OracleResult<GreedyResult> {
    greedy_cover_shortlist(cands, oracle, target, max_size, None)
}

/// [`greedy_cover`] with an optional *shortlist*: in each growth step only the
/// `shortlist` candidates reaching farthest beyond the current nearest facet (ties: lower
/// index) are evaluated, instead of every candidate beyond it. With `None` this is the
/// standard greedy baseline; with `Some(m)` it is a heuristic (it may miss the candidate
/// that raises `ρ_L` most) used by the pruning of the randomized covers
/// ([`super::find_cover::refine`]), where it bounds a step to `m` evaluations.
pub fn greedy_cover_shortlist(
    cands: &Candidates,
    oracle: &dyn BadFacetOracle,
    target: Option<f64>,
    max_size: Option<usize>,
    shortlist: Option<usize>,
) -> OracleResult<GreedyResult> {
    let n = cands.len();
    let mut chosen = vec![false; n];
    let mut order: Vec<usize> = Vec::new();
    let mut evaluations = 0;
    let size_cap = max_size.unwrap_or(n).min(n);
    // Closure seed.
    let first = closure_seed(cands, |_| true).unwrap_or(0);
    order.push(first);
    chosen[first] = true;
    let mut answer = oracle.find_bad_facet(&cands.points_of(&order), None)?;
    evaluations += 1;
    let mut seed_size = 1;
    while let OracleAnswer::Bad { facet, .. } = &answer {
        if facet.key > CLOSURE_KEY || order.len() >= size_cap {
            break;
        }
        let Some(i) = farthest_beyond(cands, facet, |i| !chosen[i]) else {
            break;
        };
        order.push(i);
        chosen[i] = true;
        seed_size += 1;
        answer = oracle.find_bad_facet(&cands.points_of(&order), None)?;
        evaluations += 1;
    }
    // Greedy growth.
    loop {
        let q = answer.quality();
        if target.is_some_and(|t| q >= t) || order.len() >= size_cap {
            break;
        }
        let OracleAnswer::Bad { facet, .. } = &answer else {
            break;
        };
        let mut ranked: Vec<(f64, usize)> = (0..n)
            .filter(|&i| !chosen[i])
            .map(|i| (beyond(cands, i, facet), i))
            .filter(|&(v, _)| v > super::oracle::SEE_TOL)
            .collect();
        if let Some(m) = shortlist {
            if ranked.len() > m {
                ranked.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
                ranked.truncate(m.max(1));
            }
        }
        let useful: Vec<usize> = ranked.into_iter().map(|(_, i)| i).collect();
        if useful.is_empty() {
            break;
        }
        evaluations += useful.len();
        let scored: Vec<(f64, usize)> = useful
            .par_iter()
            .map(|&i| {
                let mut set = order.clone();
                set.push(i);
                Ok((oracle.quality(&cands.points_of(&set))?, i))
            })
            .collect::<OracleResult<_>>()?;
        let Some(&(bq, bi)) = scored
            .iter()
            .max_by(|a, b| a.0.total_cmp(&b.0).then(b.1.cmp(&a.1)))
        else {
            break;
        };
        if bq <= q {
            break;
        }
        order.push(bi);
        chosen[bi] = true;
        answer = oracle.find_bad_facet(&cands.points_of(&order), None)?;
        evaluations += 1;
    }
    let quality = super::finite(answer.quality());
    let mut indices = order.clone();
    indices.sort_unstable();
    Ok(GreedyResult {
        reached: match target {
            Some(t) => quality >= t,
            None => order.len() >= size_cap,
        },
        order,
        indices,
        seed_size,
        quality,
        evaluations,
    })
}

/// Calls `f` on every `k`-subset of `0..n` in lexicographic order until it returns true
/// (or fails); returns that subset.
fn first_subset<E>(
    n: usize,
    k: usize,
    mut f: impl FnMut(&[usize]) -> Result<bool, E>,
) -> Result<Option<Vec<usize>>, E> {
    if k > n {
        return Ok(None);
    }
    let mut idx: Vec<usize> = (0..k).collect();
    loop {
        if f(&idx)? {
            return Ok(Some(idx));
        }
        // Next combination: the rightmost index that can still move.
        let mut i = k;
        while i > 0 && idx[i - 1] == n - k + i - 1 {
            i -= 1;
        }
        if i == 0 {
            return Ok(None);
        }
        idx[i - 1] += 1;
        for j in i..k {
            idx[j] = idx[j - 1] + 1;
        }
    }
}

/// The exhaustive minimum cover of `target·L`: the first subset (by size, then
/// lexicographic) whose hull holds it; `None` when `U` does not.
pub fn exhaustive_min_cover(
    cands: &Candidates,
    oracle: &dyn BadFacetOracle,
    target: f64,
) -> OracleResult<Option<Vec<usize>>> {
    let n = cands.len();
    for k in 1..=n {
        let hit = first_subset(n, k, |s| {
            Ok(matches!(
                oracle.find_bad_facet(&cands.points_of(s), Some(target))?,
                OracleAnswer::Covered { .. }
            ))
        })?;
        if hit.is_some() {
            return Ok(hit);
        }
    }
    Ok(None)
}

/// The exhaustive MaxScale optimum `ρ*(size)`: the best subset of exactly `size`
/// candidates (the first one on ties) and its quality.
pub fn exhaustive_max_scale(
    cands: &Candidates,
    oracle: &dyn BadFacetOracle,
    size: usize,
) -> OracleResult<Option<(Vec<usize>, f64)>> {
    let mut best: Option<(Vec<usize>, f64)> = None;
    first_subset(cands.len(), size, |s| {
        let q = oracle.quality(&cands.points_of(s))?;
        if best.as_ref().is_none_or(|b| q > b.1) {
            best = Some((s.to_vec(), q));
        }
        Ok(false)
    })?;
    Ok(best)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn subsets_are_enumerated_in_order() {
        let mut seen = Vec::new();
        first_subset::<()>(4, 2, |s| {
            seen.push(s.to_vec());
            Ok(false)
        })
        .unwrap();
        assert_eq!(
            seen,
            vec![
                vec![0, 1],
                vec![0, 2],
                vec![0, 3],
                vec![1, 2],
                vec![1, 3],
                vec![2, 3]
            ]
        );
        let mut count = 0;
        first_subset::<()>(5, 5, |_| {
            count += 1;
            Ok(false)
        })
        .unwrap();
        assert_eq!(count, 1);
    }
}
