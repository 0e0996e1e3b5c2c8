//! The planar convex hull (Andrew's monotone chain) with exact orientation predicates.
//!
//! The turn test is Shewchuk's adaptive-precision `orient2d` (the `robust` crate): the sign
//! of every turn is exact for any finite input, so the hull never depends on a tolerance.
//! Points exactly on a hull edge are left out. Points computed in floating point whose
//! straight edges carry rounding noise go through [`convex_outline`], which merges the
//! corners that are flat within a stated tolerance ([`FLAT_CORNER_TOLERANCE`]).

use nalgebra::{Point2, Vector2};

/// The sign of the turn `o → a → b`: positive counter-clockwise, negative clockwise, zero
/// exactly collinear (exact for finite coordinates).
pub fn orientation(o: Vector2<f64>, a: Vector2<f64>, b: Vector2<f64>) -> f64 {
    let c = |p: Vector2<f64>| robust::Coord { x: p.x, y: p.y };
    robust::orient2d(c(o), c(a), c(b))
}

/// The convex hull of `points`, counter-clockwise from the lowest-x (then lowest-y) point,
/// without collinear points. Non-finite points are ignored.
///
/// Returns fewer than three points when the input is degenerate (all points equal or
/// collinear): none, one point, or the two extreme points.
pub fn convex_hull(points: &[Vector2<f64>]) -> Vec<Vector2<f64>> {
    let mut pts: Vec<Vector2<f64>> = points
        .iter()
        .copied()
        .filter(|p| p.x.is_finite() && p.y.is_finite())
        .collect();
    pts.sort_by(|a, b| a.x.total_cmp(&b.x).then(a.y.total_cmp(&b.y)));
    pts.dedup();
    if pts.len() < 3 {
        return pts;
    }
    let mut lower: Vec<Vector2<f64>> = Vec::with_capacity(pts.len());
    for &p in &pts {
        while lower.len() >= 2
            && orientation(lower[lower.len() - 2], lower[lower.len() - 1], p) <= 0.0
        {
            lower.pop();
        }
        lower.push(p);
    }
    let mut upper: Vec<Vector2<f64>> = Vec::with_capacity(pts.len());
    for &p in pts.iter().rev() {
        while upper.len() >= 2
            && orientation(upper[upper.len() - 2], upper[upper.len() - 1], p) <= 0.0
        {
            upper.pop();
        }
        upper.push(p);
    }
    lower.pop();
    upper.pop();
    lower.extend(upper);
    if lower.len() == 2 && lower[0] == lower[1] {
        lower.pop();
    }
    lower
}

/// Corners of a measured outline turn by less than this: a corner is merged away when the
/// cross product of its two edges is at most `FLAT_CORNER_TOLERANCE × s²`, `s` the distance
/// between the outline's lexicographically first and last points.
pub const FLAT_CORNER_TOLERANCE: f64 = 1e-12;

/// The exact [`convex_hull`] of points given as `Point2`, with the corners that are flat
/// within [`FLAT_CORNER_TOLERANCE`] merged away: for points computed in floating point
/// (projected mesh vertices, footprints), whose straight edges carry rounding noise that the
/// exact hull would keep as corners.
pub fn convex_outline(points: &[Point2<f64>]) -> Vec<Point2<f64>> {
    let coords: Vec<Vector2<f64>> = points.iter().map(|p| p.coords).collect();
    merge_flat_corners(convex_hull(&coords), FLAT_CORNER_TOLERANCE)
        .into_iter()
        .map(Point2::from)
        .collect()
}

/// Removes, until none is left, the corners of a counter-clockwise convex polygon where the
/// cross product of the two edges is at most `tolerance × s²` (`s` as in
/// [`FLAT_CORNER_TOLERANCE`]). Fewer than three corners are returned as they are.
pub fn merge_flat_corners(mut poly: Vec<Vector2<f64>>, tolerance: f64) -> Vec<Vector2<f64>> {
    let lex = |a: &&Vector2<f64>, b: &&Vector2<f64>| a.x.total_cmp(&b.x).then(a.y.total_cmp(&b.y));
    let (Some(lo), Some(hi)) = (poly.iter().min_by(lex), poly.iter().max_by(lex)) else {
        return poly;
    };
    let s = (hi - lo).norm().max(1e-300);
    let eps = tolerance * s * s;
    loop {
        let n = poly.len();
        if n < 3 {
            return poly;
        }
        let flat = (0..n).find(|&i| {
            let (p, q, r) = (poly[(i + n - 1) % n], poly[i], poly[(i + 1) % n]);
            (q - p).perp(&(r - q)) <= eps
        });
        match flat {
            Some(i) => {
                poly.remove(i);
            }
            None => return poly,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn v(x: f64, y: f64) -> Vector2<f64> {
        Vector2::new(x, y)
    }

    #[test]
    fn square_with_interior_and_collinear_points() {
        let h = convex_hull(&[
            v(0., 0.),
            v(0.5, 0.),
            v(1., 0.),
            v(1., 1.),
            v(0.5, 0.5),
            v(0., 1.),
        ]);
        assert_eq!(h, vec![v(0., 0.), v(1., 0.), v(1., 1.), v(0., 1.)]);
    }

    #[test]
    fn collinear_and_repeated_points_give_the_extremes() {
        assert_eq!(
            convex_hull(&[v(2., 2.), v(0., 0.), v(1., 1.), v(0., 0.)]),
            vec![v(0., 0.), v(2., 2.)]
        );
        assert_eq!(convex_hull(&[v(1., 1.), v(1., 1.)]), vec![v(1., 1.)]);
        assert!(convex_hull(&[v(f64::NAN, 0.)]).is_empty());
    }

    #[test]
    fn outlines_merge_corners_flat_within_the_tolerance() {
        // A square whose bottom edge has a midpoint lifted by far less than rounding of the
        // coordinates could explain: the exact hull keeps it, the outline merges it.
        let p = |x: f64, y: f64| Point2::new(x, y);
        let pts = [p(0., 0.), p(0.5, -1e-14), p(1., 0.), p(1., 1.), p(0., 1.)];
        let coords: Vec<Vector2<f64>> = pts.iter().map(|q| q.coords).collect();
        assert_eq!(convex_hull(&coords).len(), 5);
        assert_eq!(
            convex_outline(&pts),
            vec![p(0., -0.), p(1., 0.), p(1., 1.), p(0., 1.)]
        );
        // A real corner stays.
        let pts = [p(0., 0.), p(0.5, -1e-3), p(1., 0.), p(1., 1.), p(0., 1.)];
        assert_eq!(convex_outline(&pts).len(), 5);
    }

    #[test]
    fn a_turn_below_rounding_is_decided_exactly() {
        // (0.5 + 2⁻⁵³·k, 0.5) for tiny k: the floating cross product of the naive test
        // rounds these turns to zero or the wrong sign; the exact predicate does not.
        let e = f64::EPSILON;
        let a = v(0.0, 0.0);
        let b = v(1.0, 1.0);
        let above = v(0.5, 0.5 + e);
        let below = v(0.5 + e, 0.5);
        assert!(orientation(a, b, above) > 0.0);
        assert!(orientation(a, b, below) < 0.0);
        assert_eq!(orientation(a, b, v(0.25, 0.25)), 0.0);
        // A point a hair outside the diagonal of the unit square's lower triangle is a corner.
        let h = convex_hull(&[a, v(1.0, 0.0), b, below]);
        assert_eq!(h.len(), 3, "{h:?}");
        let h = convex_hull(&[a, v(1.0, 0.0), b, above]);
        assert_eq!(h.len(), 4, "{h:?}");
    }
}
