//! The three-finger reactive algorithm of §5.2.1 (minimum-area enclosing triangle walk,
//! Klee's theorem) and its equilateral variant (§5.2.3), on convex polygons.
//!
//! A finger "at a boundary point" is in close proximity of it; its distance sensor keeps it
//! there while it follows the boundary and its angle sensor returns the tangent, given
//! here by the outward normal angle α of the supporting line at the finger. On a polygon
//! (the thesis's remark in §5.2.2) a finger at a vertex sees every normal between those of
//! the adjacent edges: following the boundary is *rolling* about the vertex (α changes,
//! the point stays) or *sliding* along an edge (α is the edge's normal, the point moves).

use crate::part::hull::convex_hull;
use nalgebra::Vector2;
use serde::Serialize;
use std::f64::consts::{PI, TAU};

/// Finger ratios within this of 1/2 count as "at the midpoint" (§5.2.2: accept a small error).
pub const RATIO_TOLERANCE: f64 = 1e-4;
/// First rolling step of a finger (radians).
pub const INITIAL_STEP: f64 = 0.05;
/// Rolling steps are halved down to this (radians): the sensors' resolution.
pub const MIN_STEP: f64 = 1e-9;
/// Phase 1 makes every angle between consecutive finger normals at most π minus this.
pub const PHASE1_MARGIN: f64 = 5.0 * PI / 180.0;
/// Safety limit on moves.
pub const MAX_MOVES: usize = 100_000;

/// A convex polygon with its support structure (CCW hull, outward edge normal angles).
#[derive(Debug, Clone)]
pub struct Convex {
    /// Hull vertices, counter-clockwise.
    pub v: Vec<Vector2<f64>>,
    /// Outward normal angle of edge k (from `v[k]` to `v[k+1]`), in [0, 2π).
    pub beta: Vec<f64>,
}

/// Unit vector at angle a.
pub fn dir(a: f64) -> Vector2<f64> {
    Vector2::new(a.cos(), a.sin())
}

/// Angle a − b normalized to (−π, π].
pub fn angle_diff(a: f64, b: f64) -> f64 {
    let mut d = (a - b).rem_euclid(TAU);
    if d > PI {
        d -= TAU;
    }
    d
}

/// Where a finger is: rolling at vertex `k` with normal angle `alpha` (inside the vertex's
/// normal cone), or on edge `k` (alpha = its normal) at parameter `t` ∈ [0, 1].
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub enum Contact {
    /// At a vertex.
    Vertex {
        /// Vertex index.
        k: usize,
        /// Normal angle (radians).
        alpha: f64,
    },
    /// On an edge.
    Edge {
        /// Edge index.
        k: usize,
        /// Position along the edge, 0 at its start vertex.
        t: f64,
    },
}

impl Convex {
    /// The convex hull of `points`; `None` if it has no area.
    pub fn new(points: &[Vector2<f64>]) -> Option<Convex> {
        let v = convex_hull(points);
        let n = v.len();
        if n < 3 {
            return None;
        }
        let beta = (0..n)
            .map(|k| {
                let d = v[(k + 1) % n] - v[k];
                f64::atan2(-d.x, d.y).rem_euclid(TAU)
            })
            .collect();
        Some(Convex { v, beta })
    }

    /// Number of vertices.
    pub fn len(&self) -> usize {
        self.v.len()
    }

    /// Always false (a hull has at least three vertices).
    pub fn is_empty(&self) -> bool {
        self.v.is_empty()
    }

    /// The normal cone of vertex k: (from, width) — normals from β_{k−1} CCW by `width`.
    pub fn cone(&self, k: usize) -> (f64, f64) {
        let n = self.len();
        let a = self.beta[(k + n - 1) % n];
        let w = (self.beta[k] - a).rem_euclid(TAU);
        (a, w)
    }

    /// The contact point.
    pub fn point(&self, c: &Contact) -> Vector2<f64> {
        let n = self.len();
        match *c {
            Contact::Vertex { k, .. } => self.v[k],
            Contact::Edge { k, t } => self.v[k] + (self.v[(k + 1) % n] - self.v[k]) * t,
        }
    }

    /// The normal angle the angle sensor reports.
    pub fn alpha(&self, c: &Contact) -> f64 {
        match *c {
            Contact::Vertex { alpha, .. } => alpha,
            Contact::Edge { k, .. } => self.beta[k],
        }
    }

    /// Support value h(α) = max v·u(α).
    pub fn support(&self, a: f64) -> f64 {
        let u = dir(a);
        self.v
            .iter()
            .map(|p| p.dot(&u))
            .fold(f64::NEG_INFINITY, f64::max)
    }

    /// Distance from a point to the polygon's boundary.
    pub fn boundary_distance(&self, p: Vector2<f64>) -> f64 {
        let n = self.len();
        (0..n)
            .map(|k| {
                let a = self.v[k];
                let b = self.v[(k + 1) % n];
                let d = b - a;
                let t = ((p - a).dot(&d) / d.norm_squared()).clamp(0.0, 1.0);
                (a + d * t - p).norm()
            })
            .fold(f64::INFINITY, f64::min)
    }

    /// Rolls/slides a contact along the boundary by `step` radians of normal rotation
    /// (`dir` +1 CCW, −1 CW), stopping at the first edge reached (the finger arrives on it).
    pub fn roll(&self, c: &Contact, dirn: f64, step: f64) -> Contact {
        let n = self.len();
        match *c {
            Contact::Vertex { k, alpha } => {
                let (from, w) = self.cone(k);
                let pos = (alpha - from).rem_euclid(TAU).min(w);
                let np = pos + dirn * step;
                if np >= w {
                    Contact::Edge { k, t: 0.0 }
                } else if np <= 0.0 {
                    Contact::Edge {
                        k: (k + n - 1) % n,
                        t: 1.0,
                    }
                } else {
                    Contact::Vertex {
                        k,
                        alpha: (from + np).rem_euclid(TAU),
                    }
                }
            }
            Contact::Edge { k, .. } => {
                // Slide to the end in the direction of motion, then roll.
                let v = if dirn > 0.0 { (k + 1) % n } else { k };
                let (from, w) = self.cone(v);
                let start = if dirn > 0.0 { 0.0 } else { w };
                let np = (start + dirn * step).clamp(0.0, w);
                if np >= w {
                    Contact::Edge { k: v, t: 0.0 }
                } else if np <= 0.0 {
                    Contact::Edge {
                        k: (v + n - 1) % n,
                        t: 1.0,
                    }
                } else {
                    Contact::Vertex {
                        k: v,
                        alpha: (from + np).rem_euclid(TAU),
                    }
                }
            }
        }
    }

    /// The contact of a finger approaching the centre `c` from direction `gamma` (a ray
    /// from far away towards c): the first boundary point it comes close to.
    pub fn approach(&self, c: Vector2<f64>, gamma: f64) -> Contact {
        let n = self.len();
        let u = dir(gamma);
        // The boundary point hit by the ray c + s·u, s from +∞ down: the exit point of the
        // ray from c (c inside the polygon).
        let mut best: Option<(f64, usize, f64)> = None;
        for k in 0..n {
            let a = self.v[k];
            let b = self.v[(k + 1) % n];
            let d = b - a;
            let den = u.perp(&d);
            if den.abs() < 1e-300 {
                continue;
            }
            let s = (a - c).perp(&d) / den;
            let t = (a - c).perp(&u) / den;
            if s >= 0.0 && (-1e-12..=1.0 + 1e-12).contains(&t) && best.is_none_or(|bb| s > bb.0) {
                best = Some((s, k, t.clamp(0.0, 1.0)));
            }
        }
        match best {
            Some((_, k, t)) => Contact::Edge { k, t },
            None => Contact::Vertex {
                k: 0,
                alpha: self.cone(0).0,
            },
        }
    }
}

/// Intersection of the lines n(a)·x = ha and n(b)·x = hb.
fn meet(a: f64, ha: f64, b: f64, hb: f64) -> Option<Vector2<f64>> {
    let (na, nb) = (dir(a), dir(b));
    let det = na.perp(&nb);
    if det.abs() < 1e-12 {
        return None;
    }
    Some(Vector2::new(
        (ha * nb.y - hb * na.y) / det,
        (na.x * hb - nb.x * ha) / det,
    ))
}

/// The triangle of three supporting lines at normal angles `alphas` (CCW order): its
/// vertices `V[i] = L_i ∩ L_{i+1}`, or `None` when it is unbounded (an angle between
/// consecutive normals of π or more).
pub fn triangle(poly: &Convex, alphas: [f64; 3]) -> Option<[Vector2<f64>; 3]> {
    for i in 0..3 {
        let g = (alphas[(i + 1) % 3] - alphas[i]).rem_euclid(TAU);
        if g <= 0.0 || g >= PI {
            return None;
        }
    }
    let h = alphas.map(|a| poly.support(a));
    let mut v = [Vector2::zeros(); 3];
    for i in 0..3 {
        v[i] = meet(alphas[i], h[i], alphas[(i + 1) % 3], h[(i + 1) % 3])?;
    }
    Some(v)
}

/// Area of a triangle.
pub fn area(t: &[Vector2<f64>; 3]) -> f64 {
    0.5 * (t[1] - t[0]).perp(&(t[2] - t[0])).abs()
}

/// One recorded configuration.
#[derive(Debug, Clone, Serialize)]
pub struct Step {
    /// Which finger moved.
    pub finger: usize,
    /// Triangle area after the move.
    pub area: f64,
    /// Finger normal angles (radians).
    pub alphas: [f64; 3],
}

/// The result of a three-finger run.
#[derive(Debug, Clone, Serialize)]
pub struct ThreeFingerRun {
    /// The final finger contacts.
    pub contacts: [Contact; 3],
    /// The final finger points (the side midpoints when converged).
    pub points: [Vector2<f64>; 3],
    /// The final triangle.
    pub triangle: [Vector2<f64>; 3],
    /// Its area.
    pub area: f64,
    /// For each side: largest segment / side length (1/2 at the midpoint).
    pub ratios: [f64; 3],
    /// Phase 1 moves.
    pub phase1_moves: usize,
    /// Every phase 2 move.
    pub steps: Vec<Step>,
    /// All ratios within [`RATIO_TOLERANCE`] of 1/2.
    pub converged: bool,
}

/// Side i of the triangle lies on L_i, between V[i−1] and V[i]. The finger's point on it:
/// its contact, or for an edge contact the point of the edge nearest the side's midpoint
/// (the finger slides there).
fn side_state(
    poly: &Convex,
    tri: &[Vector2<f64>; 3],
    c: &mut Contact,
    i: usize,
) -> (f64, Vector2<f64>, Vector2<f64>) {
    let a = tri[(i + 2) % 3];
    let b = tri[i];
    let mid = (a + b) * 0.5;
    if let Contact::Edge { k, t } = c {
        let n = poly.len();
        let p0 = poly.v[*k];
        let d = poly.v[(*k + 1) % n] - p0;
        *t = ((mid - p0).dot(&d) / d.norm_squared()).clamp(0.0, 1.0);
    }
    let p = poly.point(c);
    let len = (b - a).norm();
    let ratio = if len > 0.0 {
        (p - a).norm().max((p - b).norm()) / len
    } else {
        0.5
    };
    let far = if (p - a).norm() > (p - b).norm() {
        a
    } else {
        b
    };
    (ratio, p, far)
}

/// Runs the three-finger algorithm: phase 1 from fingers closing along three concurrent
/// lines at 120° through `centre` (the first at `gamma0`), phase 2 until every finger is at
/// its side's midpoint (Klee's condition).
pub fn run_three_finger(
    poly: &Convex,
    centre: Vector2<f64>,
    gamma0: f64,
) -> Option<ThreeFingerRun> {
    let mut cs: [Contact; 3] =
        [0, 1, 2].map(|i| poly.approach(centre, gamma0 + i as f64 * TAU / 3.0));
    // Phase 1: open every angle of π or more between consecutive normals by rolling the
    // two fingers next to it towards each other.
    let mut phase1 = 0;
    loop {
        let al = cs.map(|c| poly.alpha(&c));
        let gaps: Vec<f64> = (0..3)
            .map(|i| (al[(i + 1) % 3] - al[i]).rem_euclid(TAU))
            .collect();
        let (i, g) = gaps
            .iter()
            .copied()
            .enumerate()
            .fold((0, -1.0), |b, (i, g)| if g > b.1 { (i, g) } else { b });
        if g < PI - PHASE1_MARGIN && triangle(poly, al).is_some() {
            break;
        }
        phase1 += 1;
        if phase1 > MAX_MOVES {
            return None;
        }
        let step = (0.5 * (g - (PI - PHASE1_MARGIN)) + 1e-3).min(INITIAL_STEP);
        cs[i] = poly.roll(&cs[i], 1.0, step);
        let j = (i + 1) % 3;
        cs[j] = poly.roll(&cs[j], -1.0, step);
    }
    let mut steps = Vec::new();
    let mut step = [INITIAL_STEP; 3];
    let mut tri = triangle(poly, cs.map(|c| poly.alpha(&c)))?;
    let mut cur = area(&tri);
    let mut moves = 0;
    loop {
        let mut st = [(0.0, Vector2::zeros(), Vector2::zeros()); 3];
        for i in 0..3 {
            st[i] = side_state(poly, &tri, &mut cs[i], i);
        }
        let (i, worst) =
            (0..3)
                .map(|i| (i, st[i].0 - 0.5))
                .fold((0, -1.0), |b, x| if x.1 > b.1 { x } else { b });
        if worst <= RATIO_TOLERANCE || moves > MAX_MOVES {
            break;
        }
        // Move finger i along the boundary towards the farther end of its side.
        let (_, p, far) = st[i];
        let t = dir(poly.alpha(&cs[i]) + 0.5 * PI);
        let dirn = if (far - p).dot(&t) > 0.0 { 1.0 } else { -1.0 };
        let mut moved = false;
        while step[i] >= MIN_STEP {
            let cand = poly.roll(&cs[i], dirn, step[i]);
            let mut al = cs.map(|c| poly.alpha(&c));
            al[i] = poly.alpha(&cand);
            if let Some(nt) = triangle(poly, al) {
                let na = area(&nt);
                if na < cur {
                    step[i] = (2.0 * step[i]).min(INITIAL_STEP);
                    cs[i] = cand;
                    tri = nt;
                    cur = na;
                    moved = true;
                    break;
                }
            }
            step[i] *= 0.5;
        }
        moves += 1;
        if !moved {
            // At the sensors' resolution: accept this finger where it is.
            break;
        }
        steps.push(Step {
            finger: i,
            area: cur,
            alphas: cs.map(|c| poly.alpha(&c)),
        });
    }
    let mut ratios = [0.0; 3];
    let mut points = [Vector2::zeros(); 3];
    for i in 0..3 {
        let (r, p, _) = side_state(poly, &tri, &mut cs[i], i);
        ratios[i] = r;
        points[i] = p;
    }
    let converged = ratios.iter().all(|r| r - 0.5 <= RATIO_TOLERANCE);
    Some(ThreeFingerRun {
        contacts: cs,
        points,
        triangle: tri,
        area: cur,
        ratios,
        phase1_moves: phase1,
        steps,
        converged,
    })
}

/// The result of the equilateral variant.
#[derive(Debug, Clone, Serialize)]
pub struct EquilateralRun {
    /// Normal angle of finger 0 at the best triangle (radians); the others are +120°, +240°.
    pub alpha0: f64,
    /// The largest equilateral enclosing triangle found.
    pub triangle: [Vector2<f64>; 3],
    /// Its area.
    pub area: f64,
    /// The finger points (support points of the three sides).
    pub points: [Vector2<f64>; 3],
}

/// §5.2.3: fix f0 (normal `alpha0`), bring the others to normals 120° apart, then rotate all
/// three keeping 120° between normals until f0's normal has turned 120°, and go back to the
/// position of largest triangle area. `samples` positions are visited.
pub fn run_equilateral(poly: &Convex, alpha0: f64, samples: usize) -> Option<EquilateralRun> {
    let samples = samples.max(3);
    let mut best: Option<(f64, f64, [Vector2<f64>; 3])> = None;
    let n = poly.len();
    // The sweep visits the samples and every angle where a side's support vertex changes.
    let mut angles: Vec<f64> = (0..=samples)
        .map(|k| alpha0 + TAU / 3.0 * k as f64 / samples as f64)
        .collect();
    for k in 0..n {
        for j in 0..3 {
            let a = (poly.beta[k] - j as f64 * TAU / 3.0 - alpha0).rem_euclid(TAU);
            if a <= TAU / 3.0 {
                angles.push(alpha0 + a);
            }
        }
    }
    angles.sort_by(f64::total_cmp);
    for a in angles {
        let al = [a, a + TAU / 3.0, a + 2.0 * TAU / 3.0];
        if let Some(t) = triangle(poly, al) {
            let ar = area(&t);
            if best.is_none_or(|b| ar > b.1) {
                best = Some((a, ar, t));
            }
        }
    }
    let (a, ar, t) = best?;
    let points = [0, 1, 2].map(|j| {
        let u = dir(a + j as f64 * TAU / 3.0);
        let mut bi = 0;
        for (i, v) in poly.v.iter().enumerate() {
            if v.dot(&u) > poly.v[bi].dot(&u) {
                bi = i;
            }
        }
        poly.v[bi]
    });
    Some(EquilateralRun {
        alpha0: a.rem_euclid(TAU),
        triangle: t,
        area: ar,
        points,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn square_gives_a_klee_triangle() {
        let v = |x: f64, y: f64| Vector2::new(x, y);
        let sq = Convex::new(&[v(0., 0.), v(1., 0.), v(1., 1.), v(0., 1.)]).unwrap();
        let r = run_three_finger(&sq, v(0.5, 0.5), 0.3).unwrap();
        assert!(r.converged, "{:?}", r.ratios);
        // A locally minimal triangle around a unit square has area 2.
        assert!(r.area >= 2.0 - 1e-9, "{}", r.area);
        for i in 0..3 {
            let m = (r.triangle[i] + r.triangle[(i + 2) % 3]) * 0.5;
            assert!(sq.boundary_distance(m) < 1e-3);
        }
    }
}
