//! The diameter function of a planar part (§5.1.2): d(θ) is the length of the projection
//! of the part on a line at angle θ with the x-axis — the width of a parallel-jaw gripper
//! whose jaws close along θ.
//!
//! d depends only on the convex hull. Between two consecutive *breakpoints* (angles where
//! the extreme vertex in direction θ or θ + π changes, i.e. the outward normals of hull
//! edges and their opposites) a fixed antipodal vertex pair (i, j) is extreme, and
//! d(θ) = (v_i − v_j)·u(θ) = r cos(θ − φ), a sinusoid. Each piece is concave (|θ − φ| < 90°
//! on it), so local maxima lie inside pieces (at θ = φ: the antipodal pair is aligned with
//! θ) and local minima at breakpoints (one jaw flat against a hull edge).
//!
//! Angles are radians here, in [0, 2π); d has period π but we keep the full circle since
//! the gripper's orientation (which jaw is which) has period 2π.

use crate::part::hull::convex_hull;
use nalgebra::Vector2;
use std::f64::consts::{PI, TAU};

/// Two breakpoints closer than this (radians) are merged.
pub const BREAKPOINT_MERGE: f64 = 1e-12;
/// An angle this close (radians) to a piece boundary, moving towards it, is past it.
pub const BOUNDARY_SNAP: f64 = 1e-12;

/// One sinusoidal piece of the diameter function.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Piece {
    /// Start angle (radians); the piece is [start, end).
    pub start: f64,
    /// End angle (radians), greater than `start`.
    pub end: f64,
    /// Hull index of the vertex extreme in direction θ.
    pub top: usize,
    /// Hull index of the vertex extreme in direction θ + π.
    pub bottom: usize,
    /// `hull[top] − hull[bottom]`: d(θ) = e·u(θ) on the piece.
    pub e: Vector2<f64>,
}

impl Piece {
    /// d(θ) by this piece's formula.
    pub fn value(&self, theta: f64) -> f64 {
        self.e.x * theta.cos() + self.e.y * theta.sin()
    }

    /// d′(θ) by this piece's formula.
    pub fn slope(&self, theta: f64) -> f64 {
        -self.e.x * theta.sin() + self.e.y * theta.cos()
    }
}

/// A critical point of d.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Critical {
    /// Angle (radians, in [0, 2π)).
    pub theta: f64,
    /// d(θ) there.
    pub value: f64,
}

/// The result of the idealised tracker of Thm 5.1.1 (see [`DiameterFunction::walk`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Walk {
    /// Where the running minimum was attained (the bottom of the valley found), radians,
    /// unwrapped (may lie outside [0, 2π); it is reached from θ0 by the walk).
    pub minimum: f64,
    /// d at `minimum`.
    pub minimum_value: f64,
    /// Where the walk stopped (d rose `h` above the running minimum for the second time),
    /// unwrapped, or `None` when d never rises that much (within two full turns).
    pub stop: Option<f64>,
    /// Whether the direction was reversed (first rise by `h`).
    pub reversed: bool,
    /// Where the reversal happened, unwrapped.
    pub reversal: Option<f64>,
}

/// The exact diameter function of a planar point set (its convex hull).
#[derive(Debug, Clone)]
pub struct DiameterFunction {
    hull: Vec<Vector2<f64>>,
    pieces: Vec<Piece>,
}

/// Normalizes an angle to [0, 2π).
pub fn wrap(theta: f64) -> f64 {
    let t = theta.rem_euclid(TAU);
    if t >= TAU {
        0.0
    } else {
        t
    }
}

impl DiameterFunction {
    /// Builds d for the convex hull of `points`. Returns `None` when the hull has fewer
    /// than three vertices (no area).
    pub fn new(points: &[Vector2<f64>]) -> Option<Self> {
        let hull = convex_hull(points);
        let n = hull.len();
        if n < 3 {
            return None;
        }
        let mut bps: Vec<f64> = Vec::with_capacity(2 * n);
        for k in 0..n {
            let d = hull[(k + 1) % n] - hull[k];
            // Outward normal of a CCW edge: the direction turned clockwise.
            let a = wrap(f64::atan2(-d.x, d.y));
            bps.push(a);
            bps.push(wrap(a + PI));
        }
        bps.sort_by(f64::total_cmp);
        let mut merged: Vec<f64> = Vec::with_capacity(bps.len());
        for b in bps {
            if merged.last().is_none_or(|&l| b - l > BREAKPOINT_MERGE) {
                merged.push(b);
            }
        }
        if merged.len() > 1 && merged[0] + TAU - merged[merged.len() - 1] <= BREAKPOINT_MERGE {
            merged.pop();
        }
        let m = merged.len();
        let mut pieces = Vec::with_capacity(m);
        for i in 0..m {
            let start = merged[i];
            let end = if i + 1 < m {
                merged[i + 1]
            } else {
                merged[0] + TAU
            };
            let mid = 0.5 * (start + end);
            let u = Vector2::new(mid.cos(), mid.sin());
            let (mut top, mut bottom) = (0, 0);
            for (k, v) in hull.iter().enumerate() {
                if v.dot(&u) > hull[top].dot(&u) {
                    top = k;
                }
                if v.dot(&u) < hull[bottom].dot(&u) {
                    bottom = k;
                }
            }
            pieces.push(Piece {
                start,
                end,
                top,
                bottom,
                e: hull[top] - hull[bottom],
            });
        }
        Some(DiameterFunction { hull, pieces })
    }

    /// The convex hull used, counter-clockwise.
    pub fn hull(&self) -> &[Vector2<f64>] {
        &self.hull
    }

    /// The sinusoidal pieces, in increasing angle, covering one full turn starting at the
    /// first breakpoint.
    pub fn pieces(&self) -> &[Piece] {
        &self.pieces
    }

    /// d(θ): the width of the part along direction θ (radians).
    pub fn eval(&self, theta: f64) -> f64 {
        let u = Vector2::new(theta.cos(), theta.sin());
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for v in &self.hull {
            let p = v.dot(&u);
            lo = lo.min(p);
            hi = hi.max(p);
        }
        hi - lo
    }

    /// Index of the piece used when leaving θ in direction `dir` (+1 increasing, −1
    /// decreasing), and the piece's shift (multiple of 2π) so that
    /// `start + shift ≤ θ ≤ end + shift`.
    fn piece_at(&self, theta: f64, dir: f64) -> (usize, f64) {
        let n = self.pieces.len();
        let first = self.pieces[0].start;
        let mut shift = ((theta - first) / TAU).floor() * TAU;
        let t = theta - shift; // in [first, first + 2π) up to rounding
                               // Largest i with start_i <= t.
        let mut i = match self.pieces.binary_search_by(|p| p.start.total_cmp(&t)) {
            Ok(i) => i,
            Err(i) => i.saturating_sub(1),
        };
        // At (or within rounding of) the boundary in the direction of travel: the walk
        // leaves this piece, so use the neighbour.
        if dir > 0.0 {
            if self.pieces[i].end + shift - theta <= BOUNDARY_SNAP {
                if i + 1 == n {
                    i = 0;
                    shift += TAU;
                } else {
                    i += 1;
                }
            }
        } else if theta - (self.pieces[i].start + shift) <= BOUNDARY_SNAP {
            if i == 0 {
                i = n - 1;
                shift -= TAU;
            } else {
                i -= 1;
            }
        }
        (i, shift)
    }

    /// One-sided slope d′(θ±) in direction `dir` (the derivative with respect to θ, taken
    /// on the piece that θ moves into).
    pub fn slope(&self, theta: f64, dir: f64) -> f64 {
        let (i, _) = self.piece_at(theta, dir);
        self.pieces[i].slope(theta)
    }

    /// Local minima of d over one turn (at breakpoints where the slope changes from
    /// negative to positive), increasing in θ.
    pub fn local_minima(&self) -> Vec<Critical> {
        let n = self.pieces.len();
        let mut out = Vec::new();
        for i in 0..n {
            let p = &self.pieces[i];
            let prev = &self.pieces[(i + n - 1) % n];
            let t = p.start;
            if prev.slope(t) < 0.0 && p.slope(t) > 0.0 {
                out.push(Critical {
                    theta: wrap(t),
                    value: self.eval(t),
                });
            }
        }
        out.sort_by(|a, b| a.theta.total_cmp(&b.theta));
        out
    }

    /// Local maxima of d over one turn: inside pieces where the antipodal pair is aligned
    /// with θ, or at breakpoints where the slope changes from positive to negative.
    pub fn local_maxima(&self) -> Vec<Critical> {
        let n = self.pieces.len();
        let mut out = Vec::new();
        for i in 0..n {
            let p = &self.pieces[i];
            let prev = &self.pieces[(i + n - 1) % n];
            if prev.slope(p.start) > 0.0 && p.slope(p.start) < 0.0 {
                out.push(Critical {
                    theta: wrap(p.start),
                    value: self.eval(p.start),
                });
            }
            let phi = f64::atan2(p.e.y, p.e.x);
            for k in -1..=2 {
                let t = phi + k as f64 * TAU;
                if t > p.start && t < p.end {
                    out.push(Critical {
                        theta: wrap(t),
                        value: p.value(t),
                    });
                }
            }
        }
        out.sort_by(|a, b| a.theta.total_cmp(&b.theta));
        out
    }

    /// The first angle reached from `from` moving in direction `dir` (±1), no farther than
    /// `limit` radians, where `pred_above` is true: d(θ) ≥ `level` when `above`, else
    /// d(θ) < `level`. Exact per piece (roots of r cos(θ − φ) = level). Returns the angle
    /// unwrapped (from + dir·distance).
    pub fn first_crossing(
        &self,
        from: f64,
        dir: f64,
        level: f64,
        above: bool,
        limit: f64,
    ) -> Option<f64> {
        let hit = |v: f64| if above { v >= level } else { v < level };
        if hit(self.eval(from)) {
            return Some(from);
        }
        let mut theta = from;
        let mut walked = 0.0;
        let mut guard = 0;
        while walked < limit && guard < 8 * self.pieces.len() + 8 {
            guard += 1;
            let (i, shift) = self.piece_at(theta, dir);
            let p = self.pieces[i];
            let bound = if dir > 0.0 {
                p.end + shift
            } else {
                p.start + shift
            };
            let seg_end = if (bound - theta).abs() > limit - walked {
                theta + dir * (limit - walked)
            } else {
                bound
            };
            if let Some(t) = piece_crossing(&p, theta, seg_end, level, above) {
                if hit(p.value(t)) || hit(self.eval(t)) {
                    return Some(t);
                }
                // Tangent root or rounding: step just past it.
                let t2 = t + dir * 1e-12;
                if hit(self.eval(t2)) {
                    return Some(t2);
                }
            }
            if hit(self.eval(seg_end)) {
                return Some(seg_end);
            }
            walked += (seg_end - theta).abs();
            theta = seg_end;
        }
        None
    }

    /// The idealised tracker of Thm 5.1.1: start at θ0 with the running minimum m = d(θ0)
    /// (the gripper has closed on the part), move in `dir` (+1 counter-clockwise, −1
    /// clockwise), keep m = min d on the path, and when d rises `h` above m reverse (first
    /// time) or stop (second time). The stop lies on the boundary of the valley of height
    /// `h` around `minimum`. Stops after two full turns without a stop (`stop = None`).
    pub fn walk(&self, theta0: f64, dir: f64, h: f64) -> Walk {
        let mut dir = if dir < 0.0 { -1.0 } else { 1.0 };
        let mut theta = theta0;
        let mut m = self.eval(theta0);
        let mut argmin = theta0;
        let mut reversed = false;
        let mut reversal = None;
        let mut walked = 0.0;
        let limit = 2.0 * TAU;
        let mut guard = 0;
        while walked < limit && guard < 64 * self.pieces.len() + 64 {
            guard += 1;
            let (i, shift) = self.piece_at(theta, dir);
            let p = self.pieces[i];
            let bound = if dir > 0.0 {
                p.end + shift
            } else {
                p.start + shift
            };
            let d_here = self.eval(theta);
            if d_here < m {
                m = d_here;
                argmin = theta;
            }
            // On a concave piece the running minimum is constant until d drops below it, so
            // the first rise to m + h is a crossing of that level.
            let mut stop_at = None;
            if let Some(t) = piece_crossing(&p, theta, bound, m + h, true) {
                if t != theta || p.slope(theta) * dir > 0.0 {
                    stop_at = Some(t);
                }
            }
            if let Some(t) = stop_at {
                walked += (t - theta).abs();
                theta = t;
                if reversed {
                    return Walk {
                        minimum: argmin,
                        minimum_value: m,
                        stop: Some(t),
                        reversed,
                        reversal,
                    };
                }
                reversed = true;
                reversal = Some(t);
                dir = -dir;
                // Leave the crossing a hair so the next piece search moves on.
                continue;
            }
            walked += (bound - theta).abs();
            theta = bound;
            let d_end = self.eval(theta);
            if d_end < m {
                m = d_end;
                argmin = theta;
            }
        }
        Walk {
            minimum: argmin,
            minimum_value: m,
            stop: None,
            reversed,
            reversal,
        }
    }

    /// The valley of height `h` around the local minimum θ* (§5.1.2), as the interval of
    /// orientations reachable from θ* without d exceeding d(θ*) + h or dipping below d(θ*)
    /// (the thesis's bracket). Returned unwrapped as (lo, hi) with lo ≤ θ* ≤ hi; each side
    /// is limited to one full turn.
    pub fn valley(&self, theta_star: f64, h: f64) -> (f64, f64) {
        let d0 = self.eval(theta_star);
        let side = |dir: f64| {
            let up = self.first_crossing(theta_star, dir, d0 + h, true, TAU);
            let down = self.first_crossing(theta_star + dir * 1e-9, dir, d0 - 1e-12, false, TAU);
            let dist = |t: Option<f64>| t.map(|t| (t - theta_star).abs()).unwrap_or(TAU);
            theta_star + dir * dist(up).min(dist(down))
        };
        (side(-1.0), side(1.0))
    }
}

/// The first root of `p.value(θ) = level` on the segment from `a` to `b` (either order;
/// walking from a to b), if any, where d crosses `level` upward (`upward`) or downward in
/// the walking direction.
fn piece_crossing(p: &Piece, a: f64, b: f64, level: f64, upward: bool) -> Option<f64> {
    let r = p.e.norm();
    if r == 0.0 || level.abs() > r {
        return None;
    }
    let phi = f64::atan2(p.e.y, p.e.x);
    let delta = (level / r).clamp(-1.0, 1.0).acos();
    let (lo, hi) = if a <= b { (a, b) } else { (b, a) };
    let mut roots = Vec::new();
    for base in [phi - delta, phi + delta] {
        // All representatives base + 2πk inside [lo, hi].
        let k0 = ((lo - base) / TAU).ceil() as i64;
        let mut t = base + k0 as f64 * TAU;
        while t <= hi {
            roots.push(t);
            t += TAU;
        }
    }
    let dir = if b >= a { 1.0 } else { -1.0 };
    roots
        .into_iter()
        .filter(|&t| {
            let s = p.slope(t) * dir;
            if upward {
                s >= 0.0
            } else {
                s <= 0.0
            }
        })
        .min_by(|x, y| ((x - a).abs()).total_cmp(&(y - a).abs()))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rect(a: f64, b: f64) -> DiameterFunction {
        let v = |x: f64, y: f64| Vector2::new(x, y);
        DiameterFunction::new(&[v(0., 0.), v(a, 0.), v(a, b), v(0., b)]).unwrap()
    }

    #[test]
    fn rectangle_diameter_is_a_cos_plus_b_sin() {
        let d = rect(3.0, 1.0);
        for k in 0..360 {
            let t = (k as f64).to_radians();
            let want = 3.0 * t.cos().abs() + 1.0 * t.sin().abs();
            assert!((d.eval(t) - want).abs() < 1e-12);
            let (i, s) = d.piece_at(t, 1.0);
            assert!(
                (d.pieces[i].value(t) - want).abs() < 1e-12,
                "piece at {k} (shift {s})"
            );
        }
        let mins = d.local_minima();
        let degs: Vec<f64> = mins.iter().map(|c| c.theta.to_degrees()).collect();
        assert_eq!(mins.len(), 4, "{degs:?}");
        assert!((degs[0] - 0.0).abs() < 1e-9 && (degs[1] - 90.0).abs() < 1e-9);
        assert!((mins[1].value - 1.0).abs() < 1e-12 && (mins[0].value - 3.0).abs() < 1e-12);
        let maxs = d.local_maxima();
        assert_eq!(maxs.len(), 4);
        // The diagonal direction: atan(1/3).
        assert!((maxs[0].theta - (1.0f64 / 3.0).atan()).abs() < 1e-12);
        assert!((maxs[0].value - 10f64.sqrt()).abs() < 1e-12);
    }

    #[test]
    fn walk_descends_and_reverses() {
        let d = rect(3.0, 1.0);
        // From 60° going counter-clockwise the diameter decreases to the minimum at 90°;
        // the first rise by h after it reverses, the second (back past 90°) stops.
        let w = d.walk(60f64.to_radians(), 1.0, 0.1);
        assert!(w.reversed);
        assert!((w.minimum - PI / 2.0).abs() < 1e-12);
        let stop = w.stop.unwrap();
        assert!((d.eval(stop) - 1.1).abs() < 1e-9);
        assert!(
            stop < PI / 2.0,
            "stops on the other side of the valley: {stop}"
        );
        // From 60° clockwise the diameter first rises: reverse, then the same valley.
        let w2 = d.walk(60f64.to_radians(), -1.0, 0.1);
        assert!(w2.reversed);
        assert!((w2.minimum - PI / 2.0).abs() < 1e-12);
        assert!(w2.stop.unwrap() > PI / 2.0);
        let (lo, hi) = d.valley(PI / 2.0, 0.1);
        assert!(lo < stop + 1e-9 && stop - 1e-9 < hi);
        assert!((d.eval(lo) - 1.1).abs() < 1e-9 && (d.eval(hi) - 1.1).abs() < 1e-9);
    }

    /// The slow twin of `walk`: the same tracker on a fine sampling of d.
    fn walk_sampled(d: &DiameterFunction, theta0: f64, dir: f64, h: f64) -> (f64, Option<f64>) {
        let step = 1e-5;
        let (mut t, mut s, mut m, mut argmin, mut rev) =
            (theta0, dir, d.eval(theta0), theta0, false);
        for _ in 0..(4.0 * TAU / step) as usize {
            t += s * step;
            let v = d.eval(t);
            if v < m {
                m = v;
                argmin = t;
            }
            if v >= m + h {
                if rev {
                    return (argmin, Some(t));
                }
                rev = true;
                s = -s;
            }
        }
        (argmin, None)
    }

    #[test]
    fn walk_matches_its_sampled_twin_and_minima_are_minima() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        for _ in 0..20 {
            let pts: Vec<Vector2<f64>> = (0..rng.random_range(3..10))
                .map(|_| Vector2::new(rng.random_range(-20.0..20.0), rng.random_range(-20.0..20.0)))
                .collect();
            let Some(d) = DiameterFunction::new(&pts) else {
                continue;
            };
            for m in d.local_minima() {
                for e in [-1e-4, 1e-4] {
                    assert!(
                        d.eval(m.theta + e) > m.value,
                        "not a minimum at {}",
                        m.theta
                    );
                }
            }
            for m in d.local_maxima() {
                for e in [-1e-4, 1e-4] {
                    assert!(
                        d.eval(m.theta + e) < m.value,
                        "not a maximum at {}",
                        m.theta
                    );
                }
            }
            let theta0 = rng.random_range(0.0..TAU);
            let dir = if rng.random_bool(0.5) { 1.0 } else { -1.0 };
            let w = d.walk(theta0, dir, 1.6);
            let (amin, stop) = walk_sampled(&d, theta0, dir, 1.6);
            match (w.stop, stop) {
                (Some(a), Some(b)) => {
                    assert!((a - b).abs() < 1e-4, "stop {a} vs sampled {b}");
                    assert!(
                        (w.minimum - amin).abs() < 1e-4,
                        "minimum {} vs {amin}",
                        w.minimum
                    );
                }
                (None, None) => {}
                other => panic!("walk and its twin disagree: {other:?}"),
            }
        }
    }
}
