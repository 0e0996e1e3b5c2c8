//! Two-finger frictional grasps of a convex polyhedron (thesis §1.4.1).
//!
//! Two point fingers with Coulomb friction `μ` (half-angle `φ = atan μ`) at `p ∈ F1` and
//! `q ∈ F2` grasp the part when the line `pq` lies in both friction cones: `q − p` within `φ`
//! of the inward normal `n1` of `F1`, and `p − q` within `φ` of `n2`. So `q − p ∈ K` with
//! `K = C1 ∩ (−C2)`, the lens of the two cones (non-empty iff the angle between `n1` and
//! `−n2` is at most `2φ`). The region where the first finger may go is
//! `Q1 = F1 ∩ (F2 − K)` — the face clipped by the other face's friction-cone sweep — and
//! symmetrically `Q2 = F2 ∩ (F1 + K)`. Every `p ∈ Q1` has a partner `q ∈ Q2` (and vice
//! versa), which is what the thesis's regions mean.
//!
//! The cones are replaced by inscribed pyramids with [`Grasp2Options::cone_points`] edges
//! (a conservative approximation: every reported grasp is valid for the true cones; the
//! regions may be slightly smaller than the exact spline-gons, by a loss of at most
//! `φ (1 − cos(π/N))` in cone angle). Then `K` is a polyhedral cone, `F2 − K` a polyhedron
//! whose facet normals are cross products of pairs of generator directions (edges of `F2`,
//! rays of `K`), and `Q1` is `F1` clipped by those facets' half-spaces.
//!
//! The recommended pair of a face pair has its line along the lens axis `a` (the bisector of
//! `n1` and `−n2`, the direction deepest inside both cones) and sits at the centre of the
//! part of `Q1` that sees `Q2` along `a`.

use crate::part::TriMesh;
use nalgebra::Vector3;
use serde::Serialize;

/// Two triangles are coplanar (one face) when their unit normals differ by less than this
/// and their plane offsets by less than this times the part's size.
pub const COPLANAR_TOL: f64 = 1e-7;

/// A vertex farther than this (times the part's size) outside a face plane makes the part
/// non-convex.
pub const CONVEX_TOL: f64 = 1e-7;

/// A region with area below this (times the part's size squared) counts as empty.
pub const AREA_TOL: f64 = 1e-12;

/// Options of [`two_finger_grasps`].
#[derive(Debug, Clone, Copy)]
pub struct Grasp2Options {
    /// Coulomb friction coefficient (> 0).
    pub mu: f64,
    /// Edges of the inscribed pyramid replacing each friction cone (≥ 3).
    pub cone_points: usize,
}

impl Default for Grasp2Options {
    fn default() -> Self {
        Grasp2Options {
            mu: 0.2,
            cone_points: 32,
        }
    }
}

/// A planar face of the polyhedron: merged coplanar triangles.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Face {
    /// Outward unit normal.
    pub normal: [f64; 3],
    /// The face polygon, counter-clockwise seen from outside.
    pub polygon: Vec<[f64; 3]>,
    /// The mesh triangles merged into it.
    pub triangles: Vec<usize>,
    /// Area.
    pub area: f64,
}

/// One pair of faces that admits a two-finger grasp.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FacePair {
    /// The two faces (indices into [`Grasp2Result::faces`]), ascending.
    pub faces: [usize; 2],
    /// Angle between the inward normal of the first face and the outward normal of the
    /// second (0 for parallel opposite faces), degrees.
    pub tilt_deg: f64,
    /// Where each finger may go: polygons on the two faces, part frame.
    pub regions: [Vec<[f64; 3]>; 2],
    /// Areas of the regions.
    pub region_areas: [f64; 2],
    /// Fraction of each face covered by its region.
    pub coverage: [f64; 2],
    /// The recommended finger points, one per face.
    pub recommended: [[f64; 3]; 2],
    /// Angle of the recommended line inside the nearer cone boundary, degrees (for the
    /// pyramids: the true cones have at least this margin).
    pub margin_deg: f64,
}

/// The answer of [`two_finger_grasps`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Grasp2Result {
    /// The faces of the part.
    pub faces: Vec<Face>,
    /// Every face pair that admits a grasp, sorted by face indices.
    pub pairs: Vec<FacePair>,
    /// Friction half-angle atan μ, degrees.
    pub friction_angle_deg: f64,
    /// Cone angle lost to the inscribed pyramids: `φ − atan(tan φ · cos(π/N))`, degrees.
    pub cone_loss_deg: f64,
}

/// Why a part cannot be used.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum Grasp2Error {
    /// μ not positive and finite, or too few cone points.
    #[error("{0}")]
    BadOption(String),
    /// The mesh is empty or degenerate.
    #[error("the part has no usable faces: {0}")]
    Degenerate(String),
    /// A vertex lies outside a face plane.
    #[error("the part is not convex: vertex {vertex} lies {distance:.3e} outside face {face}")]
    NotConvex {
        /// The vertex.
        vertex: usize,
        /// The face.
        face: usize,
        /// Distance outside.
        distance: f64,
    },
}

type V3 = Vector3<f64>;

/// Merges coplanar triangles into faces and checks convexity.
pub fn faces_of(mesh: &TriMesh) -> Result<Vec<Face>, Grasp2Error> {
    let (lo, hi) = mesh
        .bounding_box()
        .ok_or_else(|| Grasp2Error::Degenerate("no vertices".into()))?;
    let size = (hi - lo).norm().max(f64::MIN_POSITIVE);
    let mut groups: Vec<(V3, f64, Vec<usize>)> = Vec::new();
    for t in 0..mesh.triangles.len() {
        let n = mesh.triangle_normal(t);
        if n.norm() == 0.0 {
            continue;
        }
        let [a, _, _] = mesh.triangle(t);
        let d = n.dot(&a.coords);
        match groups
            .iter_mut()
            .find(|g| (g.0 - n).norm() < COPLANAR_TOL && (g.1 - d).abs() < COPLANAR_TOL * size)
        {
            Some(g) => g.2.push(t),
            None => groups.push((n, d, vec![t])),
        }
    }
    if groups.len() < 4 {
        return Err(Grasp2Error::Degenerate(format!(
            "{} planar faces (a solid needs at least 4)",
            groups.len()
        )));
    }
    let mut faces = Vec::with_capacity(groups.len());
    for (fi, (n, d, tris)) in groups.into_iter().enumerate() {
        for (vi, v) in mesh.vertices.iter().enumerate() {
            let out = n.dot(&v.coords) - d;
            if out > CONVEX_TOL * size {
                return Err(Grasp2Error::NotConvex {
                    vertex: vi,
                    face: fi,
                    distance: out,
                });
            }
        }
        let mut pts: Vec<V3> = Vec::new();
        for &t in &tris {
            for p in mesh.triangle(t) {
                pts.push(p.coords);
            }
        }
        let poly = convex_polygon(&pts, &n);
        let area = polygon_area(&poly, &n);
        faces.push(Face {
            normal: [n.x, n.y, n.z],
            polygon: poly.iter().map(|p| [p.x, p.y, p.z]).collect(),
            triangles: tris,
            area,
        });
    }
    Ok(faces)
}

/// An orthonormal basis (u, v) of the plane normal to `n` with u × v = n.
fn plane_basis(n: &V3) -> (V3, V3) {
    let k = if n.x.abs() <= n.y.abs() && n.x.abs() <= n.z.abs() {
        V3::x()
    } else if n.y.abs() <= n.z.abs() {
        V3::y()
    } else {
        V3::z()
    };
    let u = (k - n * n.dot(&k)).normalize();
    let v = n.cross(&u);
    (u, v)
}

/// Convex hull (counter-clockwise about `n`) of coplanar points.
fn convex_polygon(pts: &[V3], n: &V3) -> Vec<V3> {
    let (u, v) = plane_basis(n);
    let mut p2: Vec<(f64, f64, V3)> = pts.iter().map(|p| (p.dot(&u), p.dot(&v), *p)).collect();
    p2.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
    p2.dedup_by(|a, b| (a.0 - b.0).abs() < 1e-15 && (a.1 - b.1).abs() < 1e-15);
    if p2.len() < 3 {
        return p2.into_iter().map(|p| p.2).collect();
    }
    let cross = |o: &(f64, f64, V3), a: &(f64, f64, V3), b: &(f64, f64, V3)| {
        (a.0 - o.0) * (b.1 - o.1) - (a.1 - o.1) * (b.0 - o.0)
    };
    let mut hull: Vec<(f64, f64, V3)> = Vec::new();
    for pass in 0..2 {
        let start = hull.len();
        let iter: Box<dyn Iterator<Item = &(f64, f64, V3)>> = if pass == 0 {
            Box::new(p2.iter())
        } else {
            Box::new(p2.iter().rev())
        };
        for p in iter {
            while hull.len() >= start + 2
                && cross(&hull[hull.len() - 2], &hull[hull.len() - 1], p) <= 0.0
            {
                hull.pop();
            }
            hull.push(*p);
        }
        hull.pop();
    }
    hull.into_iter().map(|p| p.2).collect()
}

/// Area of a planar polygon with normal `n`.
fn polygon_area(poly: &[V3], n: &V3) -> f64 {
    if poly.len() < 3 {
        return 0.0;
    }
    let mut s = V3::zeros();
    for i in 0..poly.len() {
        s += poly[i].cross(&poly[(i + 1) % poly.len()]);
    }
    0.5 * s.dot(n).abs()
}

/// Area centroid of a planar polygon (vertex mean when degenerate).
fn polygon_centroid(poly: &[V3]) -> V3 {
    let mean = poly.iter().fold(V3::zeros(), |a, p| a + p) / poly.len().max(1) as f64;
    if poly.len() < 3 {
        return mean;
    }
    let o = poly[0];
    let mut a = 0.0;
    let mut c = V3::zeros();
    let mut nrm = V3::zeros();
    for i in 1..poly.len() - 1 {
        nrm += (poly[i] - o).cross(&(poly[i + 1] - o));
    }
    let l = nrm.norm();
    if l <= 0.0 {
        return mean;
    }
    let nrm = nrm / l;
    for i in 1..poly.len() - 1 {
        let w = (poly[i] - o).cross(&(poly[i + 1] - o)).dot(&nrm);
        a += w;
        c += (o + poly[i] + poly[i + 1]) * w;
    }
    if a.abs() < 1e-300 {
        mean
    } else {
        c / (3.0 * a)
    }
}

/// Clips a planar polygon by the half-space `h · x ≤ c`.
fn clip(poly: &[V3], h: &V3, c: f64) -> Vec<V3> {
    let mut out = Vec::with_capacity(poly.len() + 2);
    let n = poly.len();
    for i in 0..n {
        let p = poly[i];
        let q = poly[(i + 1) % n];
        let (fp, fq) = (c - h.dot(&p), c - h.dot(&q));
        if fp >= 0.0 {
            out.push(p);
        }
        if (fp >= 0.0) != (fq >= 0.0) {
            out.push(p + (q - p) * (fp / (fp - fq)));
        }
    }
    out
}

/// The rays of the inscribed pyramid of the cone of half-angle `phi` around unit `axis`.
fn pyramid(axis: &V3, phi: f64, n: usize) -> Vec<V3> {
    let (u, v) = plane_basis(axis);
    (0..n)
        .map(|k| {
            let a = std::f64::consts::TAU * k as f64 / n as f64;
            (axis * phi.cos() + (u * a.cos() + v * a.sin()) * phi.sin()).normalize()
        })
        .collect()
}

/// Inward half-space normals (h · x ≥ 0) of a pyramid given by its rays in order.
fn pyramid_halfspaces(rays: &[V3], axis: &V3) -> Vec<V3> {
    let n = rays.len();
    (0..n)
        .map(|k| {
            let h = rays[k].cross(&rays[(k + 1) % n]);
            if h.dot(axis) < 0.0 {
                -h
            } else {
                h
            }
        })
        .collect()
}

/// The rays of the lens `K = C1 ∩ (−C2)` (pyramids), or `None` if it has no interior.
fn lens_rays(n1: &V3, n2: &V3, phi: f64, np: usize) -> Option<(Vec<V3>, V3)> {
    let m2 = -n2;
    let a = n1 + m2;
    if a.norm() < 1e-12 {
        return None; // the faces face the same way
    }
    let a = a.normalize();
    let mut hs = pyramid_halfspaces(&pyramid(n1, phi, np), n1);
    hs.extend(pyramid_halfspaces(&pyramid(&m2, phi, np), &m2));
    // Section on the plane a·x = 1: start from a square containing the cap of radius φ
    // around a (every ray of K is within φ of a), clip by each half-space.
    let (u, v) = plane_basis(&a);
    let r = 2.0 * phi.tan() + 1.0;
    let mut sec: Vec<V3> = vec![
        a + (u + v) * r,
        a + (v - u) * r,
        a - (u + v) * r,
        a + (u - v) * r,
    ];
    for h in &hs {
        // h · x ≥ 0  ⇔  (−h) · x ≤ 0
        sec = clip(&sec, &(-h), 0.0);
        if sec.len() < 3 {
            return None;
        }
    }
    if polygon_area(&sec, &a) < 1e-14 {
        return None;
    }
    Some((sec.into_iter().map(|p| p.normalize()).collect(), a))
}

/// `Q = F ∩ (G + K)`: face `f` clipped by the polyhedron `G ⊕ K` (generators: vertices of
/// `g`, rays `k`). Its facet normals are cross products of generator directions.
fn region(f: &[V3], g: &[V3], k: &[V3]) -> Vec<V3> {
    let mut dirs: Vec<V3> = Vec::new();
    for i in 0..g.len() {
        dirs.push(g[(i + 1) % g.len()] - g[i]);
    }
    dirs.extend(k.iter().copied());
    let mut poly = f.to_vec();
    for i in 0..dirs.len() {
        for j in (i + 1)..dirs.len() {
            let h0 = dirs[i].cross(&dirs[j]);
            let l = h0.norm();
            if l < 1e-12 * dirs[i].norm() * dirs[j].norm() {
                continue;
            }
            let h0 = h0 / l;
            for h in [h0, -h0] {
                // valid supporting half-space of G ⊕ K only if h · ray ≤ 0 for every ray
                if k.iter().any(|r| h.dot(r) > 1e-12) {
                    continue;
                }
                let c = g.iter().map(|p| h.dot(p)).fold(f64::NEG_INFINITY, f64::max);
                poly = clip(&poly, &h, c);
                if poly.len() < 3 {
                    return Vec::new();
                }
            }
        }
    }
    poly
}

/// Every face pair of a convex polyhedron that admits a two-finger frictional grasp.
pub fn two_finger_grasps(
    mesh: &TriMesh,
    opts: &Grasp2Options,
) -> Result<Grasp2Result, Grasp2Error> {
    if !(opts.mu.is_finite() && opts.mu > 0.0) {
        return Err(Grasp2Error::BadOption(format!(
            "the friction coefficient must be positive and finite, got {}",
            opts.mu
        )));
    }
    if opts.cone_points < 3 {
        return Err(Grasp2Error::BadOption(format!(
            "a friction cone needs at least 3 edges, got {}",
            opts.cone_points
        )));
    }
    let faces = faces_of(mesh)?;
    let (lo, hi) = mesh
        .bounding_box()
        .ok_or_else(|| Grasp2Error::Degenerate("no vertices".into()))?;
    let size = (hi - lo).norm();
    let phi = opts.mu.atan();
    let polys: Vec<Vec<V3>> = faces
        .iter()
        .map(|f| {
            f.polygon
                .iter()
                .map(|p| V3::new(p[0], p[1], p[2]))
                .collect()
        })
        .collect();
    let normals: Vec<V3> = faces
        .iter()
        .map(|f| V3::new(f.normal[0], f.normal[1], f.normal[2]))
        .collect();
    let mut pairs = Vec::new();
    for i in 0..faces.len() {
        for j in (i + 1)..faces.len() {
            // inward normals
            let (n1, n2) = (-normals[i], -normals[j]);
            let Some((k, axis)) = lens_rays(&n1, &n2, phi, opts.cone_points) else {
                continue;
            };
            let mk: Vec<V3> = k.iter().map(|r| -r).collect();
            let q1 = region(&polys[i], &polys[j], &mk); // F1 ∩ (F2 − K)
            let q2 = region(&polys[j], &polys[i], &k); // F2 ∩ (F1 + K)
            let a1 = polygon_area(&q1, &normals[i]);
            let a2 = polygon_area(&q2, &normals[j]);
            let tiny = AREA_TOL * size * size;
            if a1 <= tiny || a2 <= tiny {
                continue;
            }
            let (p, q) = recommend(&q1, &q2, &normals[i], &normals[j], &axis);
            let d = (q - p).normalize();
            let ang = |x: &V3, y: &V3| x.dot(y).clamp(-1.0, 1.0).acos();
            let margin = (phi - ang(&d, &n1)).min(phi - ang(&(-d), &n2));
            let tilt = ang(&n1, &(-n2));
            pairs.push(FacePair {
                faces: [i, j],
                tilt_deg: tilt.to_degrees(),
                regions: [
                    q1.iter().map(|p| [p.x, p.y, p.z]).collect(),
                    q2.iter().map(|p| [p.x, p.y, p.z]).collect(),
                ],
                region_areas: [a1, a2],
                coverage: [a1 / faces[i].area, a2 / faces[j].area],
                recommended: [[p.x, p.y, p.z], [q.x, q.y, q.z]],
                margin_deg: margin.to_degrees(),
            });
        }
    }
    let n = opts.cone_points as f64;
    let loss = phi - (phi.tan() * (std::f64::consts::PI / n).cos()).atan();
    Ok(Grasp2Result {
        faces,
        pairs,
        friction_angle_deg: phi.to_degrees(),
        cone_loss_deg: loss.to_degrees(),
    })
}

/// The recommended pair: the line along the lens axis through the centre of the part of `Q1`
/// that sees `Q2` along the axis; if that part is empty, the two region centroids.
fn recommend(q1: &[V3], q2: &[V3], out1: &V3, out2: &V3, axis: &V3) -> (V3, V3) {
    let c1 = q1[0];
    // project Q2 onto plane 1 along the axis: x − t a with (x − t a − c1) · out1 = 0
    let den = axis.dot(out1);
    if den.abs() > 1e-12 {
        let proj: Vec<V3> = q2
            .iter()
            .map(|x| x - axis * ((x - c1).dot(out1) / den))
            .collect();
        // clip Q1 by the projected convex polygon (counter-clockwise about out1 or not)
        let mut part = q1.to_vec();
        let m = proj.len();
        let orient: f64 = {
            let mut s = V3::zeros();
            for i in 0..m {
                s += proj[i].cross(&proj[(i + 1) % m]);
            }
            s.dot(out1).signum()
        };
        for i in 0..m {
            let e = proj[(i + 1) % m] - proj[i];
            // inside is to the left of e about out1*orient
            let h = -(out1 * orient).cross(&e);
            part = clip(&part, &h, h.dot(&proj[i]));
            if part.len() < 3 {
                break;
            }
        }
        if part.len() >= 3 && polygon_area(&part, out1) > 0.0 {
            let p = polygon_centroid(&part);
            let den2 = axis.dot(out2);
            if den2.abs() > 1e-12 {
                let t = (q2[0] - p).dot(out2) / den2;
                return (p, p + axis * t);
            }
        }
    }
    (polygon_centroid(q1), polygon_centroid(q2))
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Point3;

    fn cube() -> TriMesh {
        crate::part::primitive::cuboid_between(Point3::origin(), Point3::new(1.0, 1.0, 1.0))
    }

    #[test]
    fn cube_faces_merge() {
        let f = faces_of(&cube()).unwrap();
        assert_eq!(f.len(), 6);
        for face in &f {
            assert_eq!(face.polygon.len(), 4);
            assert!((face.area - 1.0).abs() < 1e-12);
        }
    }

    #[test]
    fn lens_is_empty_for_perpendicular_faces() {
        assert!(lens_rays(&V3::z(), &V3::x(), 0.2f64.atan(), 16).is_none());
        assert!(lens_rays(&V3::z(), &(-V3::z()), 0.2f64.atan(), 16).is_some());
    }
}
