//! Horizontal cross-sections of meshes, and vertical ray queries.
//!
//! [`TriMesh::section`] cuts a mesh by the plane `z = const` and returns a [`Section`]: the
//! boundary of the cut as [`Segment`]s with the part's outward normal (one per cut
//! triangle, in triangle order — what the fixture candidate generator walks), and the
//! segments chained into loops for drawings (outer loops counter-clockwise seen from +z,
//! holes clockwise; open chains of a non-closed mesh are kept as they are).
//! [`Section::outer`] and [`Section::holes`] return the closed loops as [`Polygon`]s
//! (counter-clockwise, as every polygon), and [`TriMesh::cross_section`] the outer ones.
//!
//! **Degenerate cuts.** A vertex lying exactly on the plane counts as above it (a symbolic
//! perturbation: the plane is taken infinitesimally below `z`). Every triangle then has
//! either no crossing edge or exactly two, the cut stays at the height asked for, and a
//! crossing edge with an end on the plane crosses at that vertex exactly. Cutting exactly at
//! a horizontal face gives the section just below it: the top face of a box gives its full
//! outline, the bottom face gives nothing.
//!
//! [`vertical_hits`] and [`mesh_contains`] answer the vertical ray queries of the candidate
//! generator and the interference checks.

use std::collections::HashMap;

use nalgebra::{Point2, Point3, Vector2};

use super::mesh::TriMesh;
use super::polygon::{signed_area, Polygon};

/// Points of a loop are dropped when the sine of the turn angle there is below this
/// (collinear) or when they are closer than this × the loop's size (duplicates).
pub const COLLINEAR_TOLERANCE: f64 = 1e-9;

/// Segment end points are the same point when chaining segments into loops if their
/// coordinates agree after rounding to `1 / CHAIN_KEYS_PER_METRE` (1 nm).
pub const CHAIN_KEYS_PER_METRE: f64 = 1e9;

/// Triangles whose normal has a horizontal part shorter than this are parallel to the
/// cutting plane and give no segment.
const HORIZONTAL_NORMAL: f64 = 1e-12;

/// One edge of a cross-section: from `a` to `b`, with the part's outward unit normal.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Segment {
    /// Start (the part is on the left when walking from `a` to `b`).
    pub a: Point2<f64>,
    /// End.
    pub b: Point2<f64>,
    /// Outward unit normal of the part in the plane.
    pub normal: Vector2<f64>,
}

impl Segment {
    /// Closest point of the segment to `p` and its parameter in [0, 1].
    pub fn closest(&self, p: Point2<f64>) -> (Point2<f64>, f64) {
        let d = self.b - self.a;
        let l2 = d.norm_squared();
        let t = if l2 > 0.0 {
            ((p - self.a).dot(&d) / l2).clamp(0.0, 1.0)
        } else {
            0.0
        };
        (self.a + d * t, t)
    }

    /// Length.
    pub fn length(&self) -> f64 {
        (self.b - self.a).norm()
    }
}

/// A horizontal cross-section of a mesh at height `z` (see the module documentation).
#[derive(Debug, Clone, PartialEq)]
pub struct Section {
    /// The height of the cut.
    pub z: f64,
    /// The boundary segments (counter-clockwise around material), in triangle order.
    pub segments: Vec<Segment>,
    /// The segments chained into loops (outer loops counter-clockwise, holes clockwise);
    /// open chains from a non-closed mesh are kept as they are.
    pub loops: Vec<Vec<Point2<f64>>>,
    /// Per loop: does it close?
    closed: Vec<bool>,
}

impl Section {
    /// Is the section empty (the plane misses the part)?
    pub fn is_empty(&self) -> bool {
        self.segments.is_empty()
    }

    /// Is `p` inside the material (even–odd rule over the segments)?
    pub fn contains(&self, p: Point2<f64>) -> bool {
        let mut inside = false;
        for s in &self.segments {
            let (a, b) = (s.a, s.b);
            if (a.y > p.y) != (b.y > p.y) {
                let x = a.x + (p.y - a.y) / (b.y - a.y) * (b.x - a.x);
                if x > p.x {
                    inside = !inside;
                }
            }
        }
        inside
    }

    /// The boundary point nearest to `p`: (point, distance, segment index).
    pub fn nearest(&self, p: Point2<f64>) -> Option<(Point2<f64>, f64, usize)> {
        let mut best: Option<(Point2<f64>, f64, usize)> = None;
        for (k, s) in self.segments.iter().enumerate() {
            let (q, _) = s.closest(p);
            let d = (q - p).norm();
            if best.is_none_or(|b| d < b.1) {
                best = Some((q, d, k));
            }
        }
        best
    }

    /// Bounding box of the section `(lo, hi)`.
    pub fn bounds(&self) -> Option<(Point2<f64>, Point2<f64>)> {
        let first = self.segments.first()?.a;
        let (mut lo, mut hi) = (first, first);
        for s in &self.segments {
            for q in [s.a, s.b] {
                lo = lo.inf(&q);
                hi = hi.sup(&q);
            }
        }
        Some((lo, hi))
    }

    /// The closed outer loops as polygons (counter-clockwise). Loops that do not close or
    /// that are not simple polygons are left out.
    pub fn outer(&self) -> Vec<Polygon> {
        self.polygons(true)
    }

    /// The closed hole loops as polygons (returned counter-clockwise, as polygons always
    /// are). Loops that do not close or that are not simple polygons are left out.
    pub fn holes(&self) -> Vec<Polygon> {
        self.polygons(false)
    }

    fn polygons(&self, outer: bool) -> Vec<Polygon> {
        self.loops
            .iter()
            .zip(&self.closed)
            .filter(|(_, &closed)| closed)
            .filter_map(|(lp, _)| {
                let pts = without_duplicates(lp.iter().map(|p| p.coords).collect());
                if pts.len() < 3 || (signed_area(&pts) > 0.0) != outer {
                    return None;
                }
                Polygon::new(pts).ok()
            })
            .collect()
    }
}

impl TriMesh {
    /// The outer loops of the cut by the plane `z`, as polygons (see the module
    /// documentation).
    pub fn cross_section(&self, z: f64) -> Vec<Polygon> {
        self.section(z).outer()
    }

    /// The cut by the plane `z` (see the module documentation).
    pub fn section(&self, z: f64) -> Section {
        let above: Vec<bool> = self.vertices.iter().map(|p| p.z >= z).collect();
        let mut segments = Vec::new();
        for (t, tri) in self.triangles.iter().enumerate() {
            let n3 = self.triangle_normal(t);
            let n2 = Vector2::new(n3.x, n3.y);
            let ln = n2.norm();
            if ln < HORIZONTAL_NORMAL {
                continue;
            }
            let mut pts: Vec<Point2<f64>> = Vec::with_capacity(2);
            for k in 0..3 {
                let (i, j) = (tri[k] as usize, tri[(k + 1) % 3] as usize);
                if above[i] != above[j] {
                    let (p, q) = (self.vertices[i], self.vertices[j]);
                    let (dp, dq) = (p.z - z, q.z - z);
                    let s = dp / (dp - dq);
                    pts.push(Point2::new(p.x + s * (q.x - p.x), p.y + s * (q.y - p.y)));
                }
            }
            if pts.len() != 2 {
                continue;
            }
            let normal = n2 / ln;
            // Walk with the material on the left: direction = z × n.
            let dir = Vector2::new(-normal.y, normal.x);
            let (a, b) = if (pts[1] - pts[0]).dot(&dir) >= 0.0 {
                (pts[0], pts[1])
            } else {
                (pts[1], pts[0])
            };
            if (b - a).norm() > 0.0 {
                segments.push(Segment { a, b, normal });
            }
        }
        let (loops, closed) = chain(&segments);
        Section {
            z,
            segments,
            loops,
            closed,
        }
    }
}

/// Chains segments into loops by matching end points (see [`CHAIN_KEYS_PER_METRE`]);
/// also says which loops close.
fn chain(segments: &[Segment]) -> (Vec<Vec<Point2<f64>>>, Vec<bool>) {
    let key = |p: Point2<f64>| {
        (
            (p.x * CHAIN_KEYS_PER_METRE).round() as i64,
            (p.y * CHAIN_KEYS_PER_METRE).round() as i64,
        )
    };
    let mut by_start: HashMap<(i64, i64), Vec<usize>> = HashMap::new();
    for (k, s) in segments.iter().enumerate() {
        by_start.entry(key(s.a)).or_default().push(k);
    }
    let mut used = vec![false; segments.len()];
    let mut loops = Vec::new();
    let mut closed = Vec::new();
    for start in 0..segments.len() {
        if used[start] {
            continue;
        }
        used[start] = true;
        let mut pts = vec![segments[start].a];
        let mut cur = start;
        loop {
            let end = segments[cur].b;
            let next = by_start
                .get(&key(end))
                .and_then(|v| v.iter().copied().find(|&k| !used[k]));
            match next {
                Some(k) => {
                    used[k] = true;
                    pts.push(segments[k].a);
                    cur = k;
                }
                None => {
                    let closes = key(end) == key(pts[0]);
                    if !closes {
                        pts.push(end);
                    }
                    closed.push(closes);
                    break;
                }
            }
        }
        loops.push(simplify(pts));
    }
    (loops, closed)
}

/// Drops vertices that lie on the line through their neighbours (from triangulated faces).
fn simplify(pts: Vec<Point2<f64>>) -> Vec<Point2<f64>> {
    if pts.len() < 4 {
        return pts;
    }
    let n = pts.len();
    let mut out = Vec::with_capacity(n);
    for k in 0..n {
        let (p, q, r) = (pts[(k + n - 1) % n], pts[k], pts[(k + 1) % n]);
        let cross = (q - p).perp(&(r - q));
        let scale = (q - p).norm() * (r - q).norm();
        if cross.abs() > COLLINEAR_TOLERANCE * scale.max(1e-30) || (q - p).dot(&(r - q)) < 0.0 {
            out.push(q);
        }
    }
    if out.len() < 3 {
        pts
    } else {
        out
    }
}

/// Removes points closer than [`COLLINEAR_TOLERANCE`] × the loop's size to the point before.
fn without_duplicates(pts: Vec<Vector2<f64>>) -> Vec<Vector2<f64>> {
    let size = pts
        .iter()
        .flat_map(|p| [p.x.abs(), p.y.abs()])
        .fold(0.0, f64::max)
        .max(f64::MIN_POSITIVE);
    let eps = COLLINEAR_TOLERANCE * size;
    let mut out: Vec<Vector2<f64>> = Vec::with_capacity(pts.len());
    for p in pts {
        if out.last().is_none_or(|q| (p - q).norm() > eps) {
            out.push(p);
        }
    }
    while out.len() > 1 && (out[0] - out[out.len() - 1]).norm() <= eps {
        out.pop();
    }
    out
}

/// Heights where the vertical line through `(x, y)` crosses the mesh, each with the z
/// component of the triangle's outward normal, sorted by height.
pub fn vertical_hits(mesh: &TriMesh, x: f64, y: f64) -> Vec<(f64, f64)> {
    let mut hits = Vec::new();
    for t in 0..mesh.triangles.len() {
        let [a, b, c] = mesh.triangle(t);
        let d = (b.x - a.x) * (c.y - a.y) - (c.x - a.x) * (b.y - a.y);
        if d.abs() < 1e-18 {
            continue;
        }
        let l1 = ((b.x - x) * (c.y - y) - (c.x - x) * (b.y - y)) / d;
        let l2 = ((c.x - x) * (a.y - y) - (a.x - x) * (c.y - y)) / d;
        let l3 = 1.0 - l1 - l2;
        if l1 >= 0.0 && l2 >= 0.0 && l3 >= 0.0 {
            let z = l1 * a.z + l2 * b.z + l3 * c.z;
            hits.push((z, mesh.triangle_normal(t).z));
        }
    }
    hits.sort_by(|p, q| p.0.total_cmp(&q.0));
    hits
}

/// Is `p` inside the closed mesh? (Parity of crossings of a vertical ray upward; the ray is
/// moved by a tiny irrational offset to avoid edges.)
pub fn mesh_contains(mesh: &TriMesh, p: &Point3<f64>) -> bool {
    let (x, y) = (p.x + 1.234_567e-10, p.y + 2.718_281e-10);
    let hits = vertical_hits(mesh, x, y);
    let above = hits.iter().filter(|h| h.0 > p.z).count();
    above % 2 == 1
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::part::check;
    use crate::part::primitive::{cuboid, cuboid_between, cylinder, Tessellation};
    use nalgebra::{Isometry3, Vector3};

    fn block() -> TriMesh {
        cuboid_between(Point3::new(0.0, 0.0, 0.0), Point3::new(2.0, 1.0, 1.0))
    }

    #[test]
    fn box_segments_have_outward_normals_and_answer_queries() {
        let s = block().section(0.5);
        assert_eq!(s.z, 0.5);
        assert_eq!(s.loops.len(), 1);
        assert_eq!(s.loops[0].len(), 4, "{:?}", s.loops);
        let area = signed_area(&s.loops[0].iter().map(|p| p.coords).collect::<Vec<_>>());
        assert!((area - 2.0).abs() < 1e-12, "area {area}");
        assert!(s.contains(Point2::new(1.0, 0.5)));
        assert!(!s.contains(Point2::new(3.0, 0.5)));
        for seg in &s.segments {
            let mid = nalgebra::center(&seg.a, &seg.b);
            assert!((mid - Point2::new(1.0, 0.5)).dot(&seg.normal) > 0.0);
        }
        let (q, d, _) = s.nearest(Point2::new(3.0, 0.5)).unwrap();
        assert!((d - 1.0).abs() < 1e-12 && (q.x - 2.0).abs() < 1e-12);
        assert_eq!(
            s.bounds(),
            Some((Point2::new(0.0, 0.0), Point2::new(2.0, 1.0)))
        );
    }

    #[test]
    fn vertices_exactly_on_the_plane_count_as_above() {
        // An octahedron with its four equator vertices exactly on z = 0: the cut goes
        // through those vertices (the crossing edges run from them down to the lower apex),
        // every segment ends exactly at a vertex, and the height is not moved.
        let v = |x: f64, y: f64, z: f64| Point3::new(x, y, z);
        let m = TriMesh {
            vertices: vec![
                v(1.0, 0.0, 0.0),
                v(0.0, 1.0, 0.0),
                v(-1.0, 0.0, 0.0),
                v(0.0, -1.0, 0.0),
                v(0.0, 0.0, 1.0),
                v(0.0, 0.0, -1.0),
            ],
            triangles: vec![
                [0, 1, 4],
                [1, 2, 4],
                [2, 3, 4],
                [3, 0, 4],
                [1, 0, 5],
                [2, 1, 5],
                [3, 2, 5],
                [0, 3, 5],
            ],
        };
        let s = m.section(0.0);
        assert_eq!(s.z, 0.0);
        assert_eq!(s.segments.len(), 4, "{:?}", s.segments);
        let corners = [
            v(1.0, 0.0, 0.0),
            v(0.0, 1.0, 0.0),
            v(-1.0, 0.0, 0.0),
            v(0.0, -1.0, 0.0),
        ];
        for seg in &s.segments {
            for p in [seg.a, seg.b] {
                assert!(corners.iter().any(|c| c.x == p.x && c.y == p.y), "{p:?}");
            }
        }
        let outer = s.outer();
        assert_eq!(outer.len(), 1);
        assert_eq!(outer[0].len(), 4);
        assert_eq!(outer[0].area(), 2.0);
        // At an apex the cut is a single point: no segment.
        assert!(m.section(1.0).is_empty());
        assert!(m.section(-1.0).is_empty());
        // A box cut exactly at its top face gives its outline, at its bottom face nothing.
        let b = block();
        assert_eq!(b.section(1.0).outer()[0].area(), 2.0);
        assert!(b.section(0.0).is_empty());
    }

    #[test]
    fn vertical_rays_and_containment() {
        let m = block();
        let h = vertical_hits(&m, 0.3, 0.4);
        assert_eq!(h.len(), 2);
        assert!(h[0].0.abs() < 1e-12 && h[0].1 < -0.99);
        assert!((h[1].0 - 1.0).abs() < 1e-12 && h[1].1 > 0.99);
        assert!(mesh_contains(&m, &Point3::new(1.0, 0.5, 0.5)));
        assert!(!mesh_contains(&m, &Point3::new(1.0, 0.5, 1.5)));
        assert!(!mesh_contains(&m, &Point3::new(3.0, 0.5, 0.5)));
    }

    #[test]
    fn box_section_is_its_rectangle() {
        let m =
            cuboid(Vector3::new(2.0, 1.0, 3.0)).transformed(&Isometry3::translation(1.0, 0.5, 1.5));
        let s = m.cross_section(1.0);
        assert_eq!(s.len(), 1);
        let p = &s[0];
        assert_eq!(p.len(), 4);
        assert!((p.area() - 2.0).abs() < 1e-12);
        assert!((p.centroid() - Vector2::new(1.0, 0.5)).norm() < 1e-12);
        // Exactly at the top face: the full outline; at the bottom face or outside: nothing.
        assert_eq!(m.cross_section(3.0).len(), 1);
        assert!(m.cross_section(0.0).is_empty());
        assert!(m.cross_section(5.0).is_empty());
    }

    #[test]
    fn welded_soup_box_section_merges_collinear_points() {
        // A box whose sides are split into many triangles still gives 4 corners.
        let b = cuboid(Vector3::new(1.0, 1.0, 1.0));
        let mut fine = TriMesh::default();
        for t in 0..b.triangles.len() {
            let [p, q, r] = b.triangle(t);
            // split each triangle into 4 by edge midpoints
            let (pq, qr, rp) = (
                (p + q.coords) / 2.0,
                (q + r.coords) / 2.0,
                (r + p.coords) / 2.0,
            );
            for tri in [[p, pq, rp], [pq, q, qr], [rp, qr, r], [pq, qr, rp]] {
                let k = fine.vertices.len() as u32;
                fine.vertices.extend(tri);
                fine.triangles.push([k, k + 1, k + 2]);
            }
        }
        let (m, r) = check::repair(&fine);
        assert!(r.watertight);
        let s = m.cross_section(0.1);
        assert_eq!(s.len(), 1);
        assert_eq!(s[0].len(), 4);
        assert!((s[0].area() - 1.0).abs() < 1e-12);
    }

    #[test]
    fn tube_section_has_a_hole() {
        // Two nested cylinders, the inner one inside out: a tube.
        let t = Tessellation {
            segments: 12,
            rings: 4,
        };
        let outer = cylinder(1.0, 1.0, t);
        let mut inner = cylinder(0.5, 1.0, t);
        for tri in &mut inner.triangles {
            tri.swap(1, 2);
        }
        let mut m = outer.clone();
        let base = m.vertices.len() as u32;
        m.vertices.extend(inner.vertices);
        m.triangles.extend(
            inner
                .triangles
                .iter()
                .map(|t| [t[0] + base, t[1] + base, t[2] + base]),
        );
        let s = m.section(0.0);
        assert_eq!(s.outer().len(), 1);
        assert_eq!(s.holes().len(), 1);
        assert_eq!(s.outer()[0].len(), 12);
        assert!(s.outer()[0].area() > s.holes()[0].area());
    }
}
