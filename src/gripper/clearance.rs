//! Does the held part clear the fixture on its way from pick to place?
//!
//! The program lifts the gripped part to the safe height, then moves X, Y and C together in
//! one straight `G0` to the placement pose (LinuxCNC interpolates all axes linearly), then
//! lowers it into the fixture. During that transfer the part's lowest point is at a fixed
//! height; every fixture element (pin, clamp, locator, support — or anything else standing
//! on the table) whose top is above it must stay out of the part's swept footprint.
//!
//! Plain data in, so the planner can call it with the layout's elements: convex footprints
//! (the element's outline seen from above, any vertex order) with the height of their top,
//! in one length unit throughout (the layout's metres, or millimetres), angles in degrees.
//! The sweep is covered by the convex hulls of the part at consecutive poses no further
//! apart than `step`, which contain the exact swept area of a translation and, for the
//! rotation, up to the chord error of `step`.

use crate::part::hull::convex_hull;
use nalgebra::{Rotation2, Vector2};
use serde::Serialize;

/// An element standing on the table, as the transfer sees it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Obstacle {
    /// Name for messages (the element's id in the layout).
    pub id: String,
    /// Its footprint: the outline seen from above (convex; the hull is used otherwise).
    pub footprint: Vec<Vector2<f64>>,
    /// Height of its top above the table.
    pub top: f64,
}

/// The transfer move: the gripper centre and orientation at the pick and at the place, and
/// the height of the held part's lowest point while it moves.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Transfer {
    /// Gripper centre when the part was gripped (work X/Y).
    pub from: Vector2<f64>,
    /// Gripper orientation C when gripped (degrees).
    pub from_c: f64,
    /// Gripper centre over the placement (work X/Y).
    pub to: Vector2<f64>,
    /// Gripper orientation C over the placement (degrees).
    pub to_c: f64,
    /// Height of the held part's lowest point during the move (same unit as the tops).
    pub bottom: f64,
}

/// An element the held part runs into.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Collision {
    /// The element's id.
    pub id: String,
    /// Where along the move it is first hit: 0 at the pick, 1 at the place.
    pub at: f64,
    /// The gripper centre there.
    pub centre: Vector2<f64>,
    /// How far the element's top reaches above the part's bottom.
    pub overlap_height: f64,
}

/// The elements the part (its outline `part` in work coordinates at the pick, when gripped)
/// runs into on the transfer, each once, in the order given; empty when it clears. `step`
/// is the largest distance any point of the part moves between two checked poses; a bad
/// `step` (not positive) is replaced by a hundredth of the part's size.
pub fn transfer_collisions(
    part: &[Vector2<f64>],
    transfer: &Transfer,
    obstacles: &[Obstacle],
    step: f64,
) -> Vec<Collision> {
    let hull = convex_hull(part);
    let tall: Vec<(&Obstacle, Vec<Vector2<f64>>)> = obstacles
        .iter()
        .filter(|o| o.top > transfer.bottom)
        .map(|o| (o, convex_hull(&o.footprint)))
        .filter(|(_, h)| !h.is_empty())
        .collect();
    if hull.is_empty() || tall.is_empty() {
        return Vec::new();
    }
    // Largest distance of the part from the gripper centre: bounds the rotation's motion.
    let reach = hull
        .iter()
        .map(|p| (p - transfer.from).norm())
        .fold(0.0, f64::max);
    let size = hull
        .iter()
        .flat_map(|p| hull.iter().map(move |q| (p - q).norm()))
        .fold(0.0, f64::max);
    let step = if step.is_finite() && step > 0.0 {
        step
    } else {
        (size / 100.0).max(f64::MIN_POSITIVE)
    };
    let turn = (transfer.to_c - transfer.from_c).to_radians();
    let travel = (transfer.to - transfer.from).norm() + reach * turn.abs();
    let n = ((travel / step).ceil() as usize).clamp(1, 1_000_000);
    let at = |t: f64| -> (Vector2<f64>, Vec<Vector2<f64>>) {
        let centre = transfer.from + (transfer.to - transfer.from) * t;
        let r = Rotation2::new(turn * t);
        let pts = hull
            .iter()
            .map(|p| centre + r * (p - transfer.from))
            .collect();
        (centre, pts)
    };
    let mut hits: Vec<Option<Collision>> = vec![None; tall.len()];
    let (_, mut prev) = at(0.0);
    for k in 0..=n {
        let t = k as f64 / n as f64;
        let (centre, pts) = at(t);
        let mut swept = prev.clone();
        swept.extend(pts.iter().copied());
        let swept = convex_hull(&swept);
        for (i, (o, foot)) in tall.iter().enumerate() {
            if hits[i].is_none() && convex_overlap(&swept, foot) {
                hits[i] = Some(Collision {
                    id: o.id.clone(),
                    at: t,
                    centre,
                    overlap_height: o.top - transfer.bottom,
                });
            }
        }
        prev = pts;
    }
    hits.into_iter().flatten().collect()
}

/// True when two convex polygons (vertex loops) share interior points (separating-axis
/// test on both polygons' edge normals; touching along an edge is not an overlap).
pub fn convex_overlap(a: &[Vector2<f64>], b: &[Vector2<f64>]) -> bool {
    let separated_by = |poly: &[Vector2<f64>]| {
        let m = poly.len();
        (0..m).any(|i| {
            let e = poly[(i + 1) % m] - poly[i];
            let n = Vector2::new(-e.y, e.x);
            if n.norm_squared() == 0.0 {
                return false;
            }
            let range = |q: &[Vector2<f64>]| {
                q.iter()
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
                        let s = n.dot(p);
                        (lo.min(s), hi.max(s))
                    })
            };
            let (alo, ahi) = range(a);
            let (blo, bhi) = range(b);
            ahi <= blo || bhi <= alo
        })
    };
    if a.is_empty() || b.is_empty() {
        return false;
    }
    !separated_by(a) && !separated_by(b)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rect(x0: f64, y0: f64, x1: f64, y1: f64) -> Vec<Vector2<f64>> {
        vec![
            Vector2::new(x0, y0),
            Vector2::new(x1, y0),
            Vector2::new(x1, y1),
            Vector2::new(x0, y1),
        ]
    }

    #[test]
    fn overlap_of_squares() {
        let a = rect(0.0, 0.0, 1.0, 1.0);
        assert!(convex_overlap(&a, &rect(0.5, 0.5, 2.0, 2.0)));
        assert!(!convex_overlap(&a, &rect(1.0, 0.0, 2.0, 1.0)), "touching");
        assert!(!convex_overlap(&a, &rect(2.0, 2.0, 3.0, 3.0)));
    }

    #[test]
    fn a_turn_in_place_sweeps_the_corners() {
        // A 100 × 10 bar turned 90° about its centre sweeps a disc of radius ~50: a post at
        // (30, 30) is hit although neither end pose touches it.
        let bar = rect(-50.0, -5.0, 50.0, 5.0);
        let post = Obstacle {
            id: "post".into(),
            footprint: rect(28.0, 28.0, 32.0, 32.0),
            top: 100.0,
        };
        let t = Transfer {
            from: Vector2::zeros(),
            from_c: 0.0,
            to: Vector2::zeros(),
            to_c: 90.0,
            bottom: 10.0,
        };
        let hits = transfer_collisions(&bar, &t, std::slice::from_ref(&post), 0.5);
        assert_eq!(hits.len(), 1);
        assert!(hits[0].at > 0.2 && hits[0].at < 0.8, "{:?}", hits[0]);
        assert!(!convex_overlap(&bar, &post.footprint));
    }
}
