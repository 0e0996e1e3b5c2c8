//! Theorem 3.3.2: the `O(n² log n)` walk over the cells of the slab-line arrangement.
//!
//! # The walk
//!
//! The lines of the arrangement are the two boundary lines of every (shrunk) slab. Every
//! cell of a line arrangement has at least one line on its boundary, so walking along each
//! line `L` and visiting, interval by interval, the cells that touch `L` visits every cell.
//! Along `L` (parametrized `o + t·u`) each slab `S` not parallel to `L` is active on one
//! open interval of `t` between its two crossings; the walk sorts these `2n` crossings
//! (`O(n log n)` per line, `O(n² log n)` in all) and updates the active set crossing by
//! crossing, exactly as the thesis moves from a cell to its neighbour. When several lines
//! cross `L` at one point (coincident lines from collinear vertices, concurrent lines) the
//! crossings have equal parameters and are processed **deletions first, then additions**
//! (§3.3.2), so every intermediate active set is a subset of a real cell's active set and
//! no spurious triple is ever seen. Slabs parallel to `L` never change along it; they are
//! never partners of `L`'s own normal in a positively spanning triple (a triple with two
//! parallel or opposite normals leaves a gap of at least π), so they are not tracked.
//!
//! Refinement used here (it keeps the bound and prunes most of the work): for a feasible
//! triple the common part `I` of its three slabs is a non-empty open convex polygon, and
//! each edge of `I` lies on a boundary line of one of the triple's own slabs, with `I` on
//! that slab's inner side. So it suffices to walk each line `L` on the inner side of its own
//! slab and to look only for triples that contain `L`'s own normal `q_L`. This allows two
//! filters, both conservative (with [`super::FILTER_SLACK`]): lines whose direction cannot
//! be in a triple better than the best found so far (ignoring the slabs) are skipped —
//! lines are walked best-first by that bound — and only slabs whose normals can partner
//! `q_L` in such a triple (their counter-clockwise or clockwise gap from `q_L` lies in
//! `[2π − 2α̃, α̃]`) are tracked.
//!
//! # The tests (§3.3.2)
//!
//! The active normals are kept in a `BTreeSet` ordered counter-clockwise from `q_L` (with a
//! count per direction, since parallel edges share a normal). The candidate values of
//! `α_max` — the thesis's candidate radii, one per pair of normals — are sorted once. When a
//! normal is added, the walk tests successively whether the active set has a triple with
//! `q_L` whose largest gap is at most the next smaller candidate: the *leftmost partner*
//! `LP` (the active normal farthest clockwise from `q_L` within that gap) and the
//! *rightmost partner* `RP` (farthest counter-clockwise) are found in `O(log n)`, and the
//! test succeeds iff the gap from `RP` to `LP` is within the candidate too. All but the last
//! test of an addition succeed and each candidate succeeds at most once overall, so the
//! tests cost `O(n² log n)` in all. A successful test at a candidate `λ` finds a triple
//! whose own largest gap `g ≤ λ` is a candidate too, and the tests at every candidate in
//! `[g, λ]` would succeed with the same partners, so the walk jumps straight to `g`: the
//! same optimum and the same triple as stepping one candidate at a time, with far fewer
//! tests.
//!
//! With `all` a second walk, knowing α*, enumerates at every addition each triple of the new
//! slab, `L`'s slab and an active slab whose gaps are all within α* + [`TIE_TOL`].

use super::{spans, Found, Problem, Raw, FILTER_SLACK, GAP_TOL, TIE_TOL};
use std::collections::{BTreeSet, HashSet};
use std::f64::consts::{PI, TAU};

/// The first index `k` in `[lo, hi)` with `pred(k)`, for a predicate that is monotone
/// false → true on `[lo, hi)`; `hi` if there is none.
#[inline]
fn first_true(mut lo: usize, mut hi: usize, pred: impl Fn(usize) -> bool) -> usize {
    while lo < hi {
        let mid = lo + (hi - lo) / 2;
        if pred(mid) {
            hi = mid;
        } else {
            lo = mid + 1;
        }
    }
    lo
}

/// The smallest largest-gap of a triple of directions containing rank `r`, over the
/// directions `ranks` (sorted, deduplicated), ignoring the slabs: a lower bound for every
/// line of direction `r`. `INFINITY` if no triple exists.
///
/// With the other directions in counter-clockwise order from `r` (`c_0, c_1, …`), a triple
/// `(r, c_i, c_j)`, `i < j`, has gaps `A = gap(r, c_i)`, `gap(c_i, c_j)` and `gap(c_j, r)`;
/// for fixed `i` the best `j` is where the two last gaps cross (a binary search, both are
/// monotone in `j`). Only `i` with `A` below the best value so far and
/// `(2π − A) / 2` not above it (plus [`FILTER_SLACK`]) can improve it, and a first guess at
/// `A ≈ 2π/3` makes that window small: `O(w log m)` for `w` directions in the window,
/// `O(m log m)` at worst.
pub(crate) fn direction_bound(prob: &Problem, r: u32, ranks: &[u32]) -> f64 {
    let len = ranks.len();
    let start = ranks.partition_point(|&x| x <= r);
    let present = start > 0 && ranks[start - 1] == r;
    // present ranks other than r, counter-clockwise from r: c(k) for k < p
    let p = if present { len - 1 } else { len };
    if p < 2 {
        return f64::INFINITY;
    }
    let c = |k: usize| ranks[(start + k) % len];
    let from_r = |k: usize| prob.gap(r, c(k));
    let h =
        |i: usize, j: usize| -> f64 { from_r(i).max(prob.gap(c(i), c(j))).max(prob.gap(c(j), r)) };
    // the best triple (r, c_i, c_j) for this i
    let best_for = |i: usize| -> f64 {
        let ci = c(i);
        let j = first_true(i + 1, p - 1, |j| prob.gap(ci, c(j)) >= prob.gap(c(j), r));
        let mut b = h(i, j);
        if j > i + 1 {
            b = b.min(h(i, j - 1));
        }
        b
    };
    // first guess: A closest to 2π/3
    let i0 = first_true(0, p - 1, |k| from_r(k) >= TAU / 3.0).min(p - 2);
    let mut best = best_for(i0);
    if i0 > 0 {
        best = best.min(best_for(i0 - 1));
    }
    // i with (2π − A)/2 > best + slack cannot improve (the other two gaps sum to 2π − A)
    let lo = first_true(0, p - 1, |k| (TAU - from_r(k)) * 0.5 <= best + FILTER_SLACK);
    for i in lo..p - 1 {
        if from_r(i) >= best {
            break;
        }
        best = best.min(best_for(i));
    }
    best
}

/// Order-preserving map of an `f64` to `u64` (for sorting crossings).
#[inline]
fn key(t: f64) -> u64 {
    let b = t.to_bits();
    if b >> 63 == 1 {
        !b
    } else {
        b | (1 << 63)
    }
}

/// Reusable state of one line walk.
struct Walk {
    /// (crossing key, kind << 31 | site); kind 0 = exit (sorted first), 1 = enter.
    events: Vec<(u64, u32)>,
    /// Active sites per position (position = counter-clockwise rank offset from `q_L`).
    members: Vec<Vec<u32>>,
    /// Active positions.
    active: BTreeSet<u32>,
}

/// Everything fixed during a solve.
struct Ctx<'a> {
    prob: &'a Problem,
    /// Sites by rank.
    by_rank: Vec<Vec<u32>>,
    /// Ranks that carry sites, ascending.
    ranks: Vec<u32>,
    /// Lower bound per rank (`direction_bound`).
    bound: Vec<f64>,
}

impl Ctx<'_> {
    fn m(&self) -> u32 {
        self.prob.m() as u32
    }

    fn rank_at(&self, rl: u32, pos: u32) -> u32 {
        (rl + pos) % self.m()
    }

    /// Smallest position `p ≥ from` (p < m) with `gap(rank(p), target) ≤ lvl`, where the
    /// predicate is monotone false → true along positions; `m` if none.
    fn first_cw_within(&self, rl: u32, from: u32, target: u32, lvl: f64) -> u32 {
        let (mut lo, mut hi) = (from, self.m());
        while lo < hi {
            let mid = lo + (hi - lo) / 2;
            if self.prob.gap(self.rank_at(rl, mid), target) <= lvl {
                hi = mid;
            } else {
                lo = mid + 1;
            }
        }
        lo
    }

    /// Largest position `p` in `[from, to]` with `gap(source, rank(p)) ≤ lvl` (monotone
    /// true → false); `None` if none.
    fn last_ccw_within(&self, rl: u32, source: u32, from: u32, to: u32, lvl: f64) -> Option<u32> {
        if from > to {
            return None;
        }
        let (mut lo, mut hi) = (from, to + 1); // first position where the predicate fails
        while lo < hi {
            let mid = lo + (hi - lo) / 2;
            if self.prob.gap(source, self.rank_at(rl, mid)) <= lvl {
                lo = mid + 1;
            } else {
                hi = mid;
            }
        }
        if lo == from {
            None
        } else {
            Some(lo - 1)
        }
    }

    /// Collects and sorts the crossings of the tracked slabs with line `(site, side)`;
    /// tracks slabs whose rank can partner `q_L` at level `lvl`.
    fn prepare_walk(&self, w: &mut Walk, site: usize, hi_side: bool, lvl: f64) {
        let prob = self.prob;
        let s = &prob.sites[site];
        let rl = s.rank;
        let m = self.m();
        let c = if hi_side { s.hi } else { s.lo };
        let o = s.d * c;
        let u = nalgebra::Vector2::new(-s.d.y, s.d.x);
        let low = TAU - 2.0 * lvl - FILTER_SLACK;
        let high = lvl + FILTER_SLACK;
        w.events.clear();
        // Positions (counter-clockwise offsets from q_L) whose counter-clockwise gap from q_L
        // (growing with the position) or clockwise gap to q_L (shrinking with it) lies in
        // [low, high]: two ranges, found by binary search.
        let (mu, mm) = (m as usize, m);
        let ccw = |pos: usize| prob.gap(rl, (rl + pos as u32) % mm);
        let cw = |pos: usize| prob.gap((rl + pos as u32) % mm, rl);
        let in_band = |g: f64| g >= low && g <= high;
        let a0 = first_true(1, mu, |p| ccw(p) >= low);
        let a1 = first_true(a0, mu, |p| ccw(p) > high);
        let b0 = first_true(1, mu, |p| cw(p) <= high);
        let b1 = first_true(b0, mu, |p| cw(p) < low);
        let positions = (a0..a1).chain((b0..b1).filter(|&p| !(a0..a1).contains(&p)));
        for pos in positions {
            let r = (rl + pos as u32) % mm;
            if self.by_rank[r as usize].is_empty() || !(in_band(ccw(pos)) || in_band(cw(pos))) {
                continue;
            }
            for &t in &self.by_rank[r as usize] {
                let st = &prob.sites[t as usize];
                let a = st.d.dot(&o);
                let b = st.d.dot(&u);
                if b.abs() < 1e-12 {
                    continue; // (nearly) parallel to L: never a partner of q_L
                }
                let t1 = (st.lo - a) / b;
                let t2 = (st.hi - a) / b;
                let (te, tx) = if t1 < t2 { (t1, t2) } else { (t2, t1) };
                if te >= tx || !te.is_finite() || !tx.is_finite() {
                    continue;
                }
                w.events.push((key(te), (1 << 31) | t));
                w.events.push((key(tx), t));
            }
        }
        w.events.sort_unstable();
    }
}

/// Runs the sweep; with `all`, every optimal triple.
pub(crate) fn solve(prob: &Problem, all: bool) -> Raw {
    let m = prob.m();
    let mut by_rank: Vec<Vec<u32>> = vec![Vec::new(); m];
    for (i, s) in prob.sites.iter().enumerate() {
        by_rank[s.rank as usize].push(i as u32);
    }
    let ranks: Vec<u32> = (0..m as u32)
        .filter(|&r| !by_rank[r as usize].is_empty())
        .collect();
    let mut bound = vec![f64::INFINITY; m];
    for &r in &ranks {
        bound[r as usize] = direction_bound(prob, r, &ranks);
    }
    let global = ranks
        .iter()
        .map(|&r| bound[r as usize])
        .fold(f64::INFINITY, f64::min);
    if !spans(global) {
        return Raw::default();
    }
    // Sorted candidate values of α_max (the thesis's sorted candidate radii), restricted to
    // the range that can matter: at least the best direction bound, below π − GAP_TOL. They
    // are generated in two bands — first up to a guess `u` of α* (random polygons have α*
    // close to the best direction bound), then, only if nothing was found, the rest — so
    // that the common case sorts a small fraction of the pairs. Pass 1 over a band finds
    // α* whenever α* lies in it, since α* is itself a candidate value.
    let lowest = global - FILTER_SLACK;
    let top = PI - GAP_TOL;
    let u = (global + 0.25 * (top - global)).min(top);
    let ctx = Ctx {
        prob,
        by_rank,
        ranks,
        bound,
    };
    // Lines best-first by their direction bound.
    let mut lines: Vec<usize> = (0..prob.sites.len()).collect();
    lines.sort_by(|&a, &b| {
        let (ba, bb) = (
            ctx.bound[prob.sites[a].rank as usize],
            ctx.bound[prob.sites[b].rank as usize],
        );
        ba.total_cmp(&bb).then(a.cmp(&b))
    });
    let mut w = Walk {
        events: Vec::new(),
        members: vec![Vec::new(); m],
        active: BTreeSet::new(),
    };
    // Pass 1: the optimum.
    let mut best: Option<usize> = None; // index into levels
    let mut best_triple: Option<[usize; 3]> = None;
    let mut levels: Vec<f64> = Vec::new();
    for (band_lo, band_hi) in [(lowest, u), (u, top)] {
        if band_lo >= band_hi {
            continue;
        }
        levels = candidate_levels(prob, &ctx.ranks, band_lo, band_hi);
        if levels.is_empty() {
            continue;
        }
        'lines: for &site in &lines {
            for hi_side in [false, true] {
                let next = match best {
                    Some(0) => break 'lines,
                    Some(k) => k - 1,
                    None => levels.len() - 1,
                };
                let need = levels[next];
                if ctx.bound[prob.sites[site].rank as usize] > need + FILTER_SLACK {
                    break 'lines;
                }
                ctx.prepare_walk(&mut w, site, hi_side, need);
                walk_optimum(&ctx, &mut w, site, &levels, &mut best, &mut best_triple);
            }
        }
        if best.is_some() {
            break;
        }
    }
    let (Some(k), Some(triple)) = (best, best_triple) else {
        return Raw::default();
    };
    let alpha = levels[k];
    if !all {
        return Raw {
            found: vec![Found {
                sites: triple,
                max_gap: prob.max_gap(triple.map(|s| prob.sites[s].rank)),
            }],
        };
    }
    // Pass 2: every triple with largest gap within TIE_TOL of α*.
    let alpha = alpha + TIE_TOL;
    let mut seen: HashSet<[usize; 3]> = HashSet::new();
    for &site in &lines {
        if ctx.bound[prob.sites[site].rank as usize] > alpha + FILTER_SLACK {
            break;
        }
        for hi_side in [false, true] {
            ctx.prepare_walk(&mut w, site, hi_side, alpha);
            walk_all(&ctx, &mut w, site, alpha, &mut seen);
        }
    }
    let mut triples: Vec<[usize; 3]> = seen.into_iter().collect();
    triples.sort_unstable();
    Raw {
        found: triples
            .into_iter()
            .map(|t| Found {
                sites: t,
                max_gap: prob.max_gap(t.map(|s| prob.sites[s].rank)),
            })
            .collect(),
    }
}

/// The candidate values of α_max in `[lo, hi)`: the counter-clockwise gaps between pairs of
/// directions carrying sites, sorted, without repeats. For each direction `a` the gaps to
/// the others grow counter-clockwise from `a`, so the pairs in the band are found by a binary
/// search and a scan: `O(m log m + K log K)` for `K` candidates.
fn candidate_levels(prob: &Problem, ranks: &[u32], lo: f64, hi: f64) -> Vec<f64> {
    let len = ranks.len();
    let mut cand: Vec<u64> = Vec::new();
    for (ia, &a) in ranks.iter().enumerate() {
        // the others counter-clockwise from a: ranks[(ia + 1 + k) % len], k < len − 1
        let b = |k: usize| ranks[(ia + 1 + k) % len];
        let first = first_true(0, len - 1, |k| prob.gap(a, b(k)) >= lo);
        for k in first..len - 1 {
            let g = prob.gap(a, b(k));
            if g >= hi {
                break;
            }
            if g >= lo {
                cand.push(g.to_bits()); // positive floats sort like their bits
            }
        }
    }
    cand.sort_unstable();
    cand.dedup();
    cand.into_iter().map(f64::from_bits).collect()
}

/// Applies one event; returns `Some(position)` for an addition.
#[inline]
fn apply(ctx: &Ctx, w: &mut Walk, rl: u32, ev: u32) -> Option<(u32, u32, bool)> {
    let enter = ev >> 31 == 1;
    let t = ev & 0x7fff_ffff;
    let r = ctx.prob.sites[t as usize].rank;
    let m = ctx.m();
    let pos = (r + m - rl) % m;
    let list = &mut w.members[pos as usize];
    if enter {
        list.push(t);
        let first = list.len() == 1;
        if first {
            w.active.insert(pos);
        }
        Some((pos, t, first))
    } else {
        if let Some(i) = list.iter().position(|&x| x == t) {
            list.swap_remove(i);
        }
        if list.is_empty() {
            w.active.remove(&pos);
        }
        None
    }
}

/// Pass 1 along one line: the successive tests at each addition.
fn walk_optimum(
    ctx: &Ctx,
    w: &mut Walk,
    site: usize,
    levels: &[f64],
    best: &mut Option<usize>,
    best_triple: &mut Option<[usize; 3]>,
) {
    let rl = ctx.prob.sites[site].rank;
    let m = ctx.m();
    // cached partner-range bounds for the level being tested
    let mut cached: Option<(usize, u32, u32)> = None;
    let events = std::mem::take(&mut w.events);
    for &(_, ev) in &events {
        let Some((_, _, first)) = apply(ctx, w, rl, ev) else {
            continue;
        };
        if !first {
            continue; // no new direction: no new direction triple
        }
        loop {
            let next = match *best {
                Some(0) => break,
                Some(k) => k - 1,
                None => levels.len() - 1,
            };
            let lvl = levels[next];
            let (p_lo, p_hi) = match cached {
                Some((k, a, b)) if k == next => (a, b),
                _ => {
                    let a = ctx.first_cw_within(rl, 1, rl, lvl);
                    let b = ctx.last_ccw_within(rl, rl, 1, m - 1, lvl).unwrap_or(0);
                    cached = Some((next, a, b));
                    (a, b)
                }
            };
            let lp = w.active.range(p_lo..).next().copied();
            let rp = if p_hi >= 1 {
                w.active.range(1..=p_hi).next_back().copied()
            } else {
                None
            };
            let (Some(lp), Some(rp)) = (lp, rp) else {
                break;
            };
            if rp >= lp || ctx.prob.gap(ctx.rank_at(rl, rp), ctx.rank_at(rl, lp)) > lvl {
                break;
            }
            // The triple (q_L, RP, LP) has largest gap g ≤ lvl, itself a candidate value. Every
            // level in [g, lvl] has the same partners RP and LP (none of the active normals
            // lies between their gaps and lvl), so the step-by-step tests would succeed down
            // to g with this same triple: jump there directly.
            let g = ctx
                .prob
                .max_gap([rl, ctx.rank_at(rl, rp), ctx.rank_at(rl, lp)]);
            let k = levels[..next].partition_point(|&x| x < g);
            *best = Some(if levels[k] == g { k } else { next });
            *best_triple = Some([
                site,
                w.members[rp as usize][0] as usize,
                w.members[lp as usize][0] as usize,
            ]);
        }
    }
    // the walk ends with every slab exited
    debug_assert!(w.active.is_empty());
    w.events = events;
}

/// Pass 2 along one line: every triple `(site, new, other)` with all gaps within `alpha`.
fn walk_all(ctx: &Ctx, w: &mut Walk, site: usize, alpha: f64, seen: &mut HashSet<[usize; 3]>) {
    let prob = ctx.prob;
    let rl = prob.sites[site].rank;
    let m = ctx.m();
    let p_lo = ctx.first_cw_within(rl, 1, rl, alpha);
    let p_hi = ctx.last_ccw_within(rl, rl, 1, m - 1, alpha).unwrap_or(0);
    let events = std::mem::take(&mut w.events);
    for &(_, ev) in &events {
        let Some((p, t, _)) = apply(ctx, w, rl, ev) else {
            continue;
        };
        let rp = ctx.rank_at(rl, p);
        let mut push = |other: u32| {
            let ranks = [rl, rp, prob.sites[other as usize].rank];
            if prob.max_gap(ranks) <= alpha {
                let mut tri = [site, t as usize, other as usize];
                tri.sort_unstable();
                seen.insert(tri);
            }
        };
        // new slab as the counter-clockwise partner y, other as x beyond it
        if p <= p_hi {
            let from = p_lo.max(p + 1);
            if let Some(to) = ctx.last_ccw_within(rl, rp, p + 1, m - 1, alpha) {
                if from <= to {
                    for &x in w.active.range(from..=to) {
                        for &o in &w.members[x as usize] {
                            push(o);
                        }
                    }
                }
            }
        }
        // new slab as the clockwise partner x, other as y before it
        if p >= p_lo && p > 1 {
            let from = ctx.first_cw_within(rl, 1, rp, alpha);
            let to = p_hi.min(p - 1);
            if from <= to {
                for &y in w.active.range(from..=to) {
                    for &o in &w.members[y as usize] {
                        push(o);
                    }
                }
            }
        }
    }
    w.events = events;
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::part::Polygon;
    use crate::synth::grasp3::prepare;
    use nalgebra::Vector2;

    #[test]
    fn key_preserves_order() {
        let xs = [-1e300, -2.0, -1e-300, -0.0, 0.0, 1e-300, 3.0, 1e300];
        for w in xs.windows(2) {
            assert!(key(w[0]) <= key(w[1]));
        }
    }

    /// The windowed bound equals the enumeration over every pair of partners, on random
    /// polygons (dense and sparse directions, parallel edges) and for subsets of ranks.
    #[test]
    fn direction_bound_matches_enumeration_on_random_polygons() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        for case in 0..60 {
            let n = rng.random_range(3..=40usize);
            let mut ang: Vec<f64> = (0..n).map(|_| rng.random_range(0.0..TAU)).collect();
            ang.sort_by(f64::total_cmp);
            let vs: Vec<Vector2<f64>> = ang
                .iter()
                .map(|&a| {
                    let r = rng.random_range(3.0..10.0);
                    let v = Vector2::new(r * a.cos(), r * a.sin());
                    if case % 2 == 0 {
                        v.map(f64::round)
                    } else {
                        v
                    }
                })
                .collect();
            let Ok(p) = Polygon::new(vs) else {
                continue;
            };
            let prob = prepare(&p, None).unwrap();
            let all: Vec<u32> = (0..prob.m() as u32).collect();
            let some: Vec<u32> = all.iter().copied().filter(|r| r % 3 != 1).collect();
            for ranks in [&all, &some] {
                for r in 0..prob.m() as u32 {
                    let mut slow = f64::INFINITY;
                    for &a in ranks.iter() {
                        for &b in ranks.iter() {
                            if a != r && b != r && a != b {
                                slow = slow.min(prob.max_gap([r, a, b]));
                            }
                        }
                    }
                    assert_eq!(direction_bound(&prob, r, ranks), slow, "case {case} r {r}");
                }
            }
        }
    }

    #[test]
    fn direction_bound_matches_enumeration() {
        let p = Polygon::new(
            [
                [0.0, 0.0],
                [4.0, 0.5],
                [5.0, 3.0],
                [2.0, 4.5],
                [-1.0, 3.0],
                [-0.5, 1.0],
            ]
            .iter()
            .map(|v| Vector2::new(v[0], v[1]))
            .collect(),
        )
        .unwrap();
        let prob = prepare(&p, None).unwrap();
        let ranks: Vec<u32> = (0..prob.m() as u32).collect();
        for &r in &ranks {
            let mut slow = f64::INFINITY;
            for &a in &ranks {
                for &b in &ranks {
                    if a != r && b != r && a != b {
                        slow = slow.min(prob.max_gap([r, a, b]));
                    }
                }
            }
            assert_eq!(direction_bound(&prob, r, &ranks), slow);
        }
    }
}
