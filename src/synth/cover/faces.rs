//! Whole faces as candidates (§4.4), and candidate sets sampled from part boundaries.
//!
//! ## FIND COVER over faces
//! Instead of a fixed sample of boundary points, the candidates are the triangles of a
//! polyhedral part's boundary (frictionless contacts, the thesis's setting). The wrench of
//! a unit inward force at a point `p` of a triangle with inward normal `n` is affine in
//! `p`: `Γ(p) = [n, (p − m) × n / ℓ]`, so a triangle's wrench image is a triangle in
//! wrench space, and a hyperplane `a·w = b` of wrench space cuts a triangle along the line
//! `a_f·n − b + (n × a_τ)·(p − m)/ℓ = 0`. The algorithm keeps a list of *regions* (convex
//! polygons inside the triangles), starting with the triangles themselves:
//! - the sample `R` is `⌈s⌉` draws from the density `w·dA/W` on the boundary: a region
//!   with probability `w·A/W` (`A` its area, `W = Σ w·A`), then a uniform random point of
//!   it, so a region is in `R` with `Pr = 1 − (1 − w·A/W)^s` as in the thesis, and one
//!   drawn several times contributes several distinct contacts;
//! - FIND BAD FACET runs on the sampled contacts' wrenches as for points;
//! - `U_F` is the part of the regions beyond the bad facet's hyperplane: regions are split
//!   along the line, and `w(U_F) = Σ w·A` over the parts beyond it; on a successful
//!   iteration (`w(U_F) ≤ W/(kc)`) those parts' weights are doubled.
//!
//! The thesis leaves open how to pick the point of a region; a uniform random point is
//! used. (An earlier version took each sampled region's centroid: with `s` far above the
//! number of regions every region was sampled every time, so `R` was the same few
//! centroids, far from the edges and corners where the large torques are, and MaxScale
//! reached 0.150 on the L-bracket where a fixed sample of 80 boundary points reaches
//! 0.27–0.34; the random points reach about 0.515.) The limits on iterations are those of
//! FIND COVER for the number of triangles `n`. The cover found is pruned like any other
//! ([`super::find_cover::prune`]).
//!
//! ## Sampled boundaries
//! [`sample_boundary`] draws area-weighted points of a mesh's triangles (seeded), and
//! [`contact_candidates`] turns them into candidates (one per contact, with its friction
//! cone) — the fixed boundary sample the face version is compared with, and the input of
//! the benchmarks. [`l_bracket_mesh`] builds a test part in code (boxes are
//! [`crate::part::primitive::cuboid`]).

use nalgebra::{DVector, Point3, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

use super::find_cover::prune;
use super::oracle::{BadFacetOracle, OracleAnswer, OracleResult, SEE_TOL};
use super::{quality, size_bound, Candidates, CoverError, CoverOptions, Target};
use crate::part::mesh::TriMesh;
use crate::wrench::{BodyFrame, Contact, ContactModel, FrictionOptions, Space, WrenchSystem};

/// An L-bracket: the L-shaped profile `(0,0) (3,0) (3,1) (1,1) (1,3) (0,3)` (x, y) extruded
/// along z over `[0, 2]`, outward CCW triangles.
pub fn l_bracket_mesh() -> TriMesh {
    let profile = [
        (0.0, 0.0),
        (3.0, 0.0),
        (3.0, 1.0),
        (1.0, 1.0),
        (1.0, 3.0),
        (0.0, 3.0),
    ];
    let mut vertices = Vec::new();
    for z in [0.0, 2.0] {
        for &(x, y) in &profile {
            vertices.push(Point3::new(x, y, z));
        }
    }
    // Profile triangulation (CCW seen from +z): fan around the reflex vertex 3.
    let cap = [[0u32, 1, 2], [0, 2, 3], [0, 3, 5], [3, 4, 5]];
    let mut triangles = Vec::new();
    for t in cap {
        triangles.push([t[0], t[2], t[1]]); // bottom, seen from −z
        triangles.push([t[0] + 6, t[1] + 6, t[2] + 6]); // top
    }
    for i in 0..6u32 {
        let j = (i + 1) % 6;
        triangles.push([i, j, j + 6]);
        triangles.push([i, j + 6, i + 6]);
    }
    TriMesh {
        vertices,
        triangles,
    }
}

/// One sampled boundary point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BoundaryPoint {
    /// The point.
    pub point: Point3<f64>,
    /// Inward unit normal.
    pub normal: Vector3<f64>,
    /// Triangle it lies on.
    pub triangle: usize,
}

fn triangle_area(mesh: &TriMesh, t: usize) -> f64 {
    let [a, b, c] = mesh.triangle(t);
    0.5 * (b - a).cross(&(c - a)).norm()
}

/// `n` area-weighted random points of the mesh boundary (seeded; degenerate triangles are
/// never chosen).
pub fn sample_boundary(mesh: &TriMesh, n: usize, seed: u64) -> Vec<BoundaryPoint> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let areas: Vec<f64> = (0..mesh.triangles.len())
        .map(|t| triangle_area(mesh, t))
        .collect();
    let total: f64 = areas.iter().sum();
    let mut cum = Vec::with_capacity(areas.len());
    let mut acc = 0.0;
    for a in &areas {
        acc += a;
        cum.push(acc);
    }
    let mut out = Vec::with_capacity(n);
    if total.is_nan() || total <= 0.0 {
        return out;
    }
    for _ in 0..n {
        let x = rng.random::<f64>() * total;
        let t = cum.partition_point(|&c| c <= x).min(areas.len() - 1);
        let [a, b, c] = mesh.triangle(t);
        let (mut u, mut v) = (rng.random::<f64>(), rng.random::<f64>());
        if u + v > 1.0 {
            (u, v) = (1.0 - u, 1.0 - v);
        }
        let p = a + (b - a) * u + (c - a) * v;
        out.push(BoundaryPoint {
            point: p,
            normal: -mesh.triangle_normal(t),
            triangle: t,
        });
    }
    out
}

/// Candidates from boundary points of body `body` among `frames.len()` bodies: one per
/// point, with the friction cone of `model` (a frictional candidate is one group).
pub fn contact_candidates(
    points: &[(usize, BoundaryPoint)],
    model: ContactModel,
    frames: &[BodyFrame],
    friction: &FrictionOptions,
) -> Result<Candidates, CoverError> {
    let contacts: Vec<Contact> = points
        .iter()
        .map(|(body, p)| Contact {
            point: p.point,
            normal: p.normal,
            body: *body,
            reaction_body: None,
            model,
        })
        .collect();
    let sys = WrenchSystem::new(Space::Spatial, &contacts, frames, friction)
        .map_err(|e| CoverError::Parameter(e.to_string()))?;
    Candidates::new(sys.dim, sys.contacts)
}

/// A convex polygon inside one triangle, with its weight.
#[derive(Debug, Clone, PartialEq)]
struct Region {
    triangle: usize,
    polygon: Vec<Point3<f64>>,
    area: f64,
    weight: f64,
}

fn polygon_area(p: &[Point3<f64>]) -> f64 {
    if p.len() < 3 {
        return 0.0;
    }
    let mut s = Vector3::zeros();
    for i in 1..p.len() - 1 {
        s += (p[i] - p[0]).cross(&(p[i + 1] - p[0]));
    }
    0.5 * s.norm()
}

fn polygon_centroid(p: &[Point3<f64>]) -> Point3<f64> {
    let mut c = Vector3::zeros();
    let mut total = 0.0;
    for i in 1..p.len().saturating_sub(1) {
        let a = 0.5 * (p[i] - p[0]).cross(&(p[i + 1] - p[0])).norm();
        c += (p[0].coords + p[i].coords + p[i + 1].coords) / 3.0 * a;
        total += a;
    }
    if total > 0.0 {
        Point3::from(c / total)
    } else {
        let s: Vector3<f64> = p.iter().map(|q| q.coords).sum();
        Point3::from(s / p.len().max(1) as f64)
    }
}

/// Splits a convex polygon by the sign of the affine function `f`: (part with f > 0,
/// part with f ≤ 0).
fn split(
    poly: &[Point3<f64>],
    f: impl Fn(&Point3<f64>) -> f64,
) -> (Vec<Point3<f64>>, Vec<Point3<f64>>) {
    let mut pos = Vec::new();
    let mut neg = Vec::new();
    let m = poly.len();
    for i in 0..m {
        let (p, q) = (poly[i], poly[(i + 1) % m]);
        let (fp, fq) = (f(&p), f(&q));
        if fp > 0.0 {
            pos.push(p);
        } else {
            neg.push(p);
        }
        if (fp > 0.0) != (fq > 0.0) {
            let t = fp / (fp - fq);
            let x = p + (q - p) * t;
            pos.push(x);
            neg.push(x);
        }
    }
    (pos, neg)
}

/// A uniform random point of a convex polygon (fan triangles chosen by area).
fn point_in_polygon(poly: &[Point3<f64>], rng: &mut ChaCha8Rng) -> Point3<f64> {
    let fan: Vec<f64> = (1..poly.len().saturating_sub(1))
        .map(|i| 0.5 * (poly[i] - poly[0]).cross(&(poly[i + 1] - poly[0])).norm())
        .collect();
    let total: f64 = fan.iter().sum();
    if fan.is_empty() || total.is_nan() || total <= 0.0 {
        return polygon_centroid(poly);
    }
    let mut x = rng.random::<f64>() * total;
    let mut i = fan.len() - 1;
    for (j, a) in fan.iter().enumerate() {
        if x < *a {
            i = j;
            break;
        }
        x -= a;
    }
    let (a, b, c) = (poly[0], poly[i + 1], poly[i + 2]);
    let (mut u, mut v) = (rng.random::<f64>(), rng.random::<f64>());
    if u + v > 1.0 {
        (u, v) = (1.0 - u, 1.0 - v);
    }
    a + (b - a) * u + (c - a) * v
}

/// The sample `R` of one FIND COVER iteration over regions: `⌈s⌉` independent draws from
/// the density `w·dA / W` on the boundary (a region with probability `w·A/W`, then a
/// uniform point of it). This is the continuous form of the thesis's sampling: `s` draws
/// with replacement put a region into `R` with `Pr = 1 − (1 − w·A/W)^s`; a region drawn
/// several times contributes several distinct points, so `|R| = ⌈s⌉` points spread over the
/// faces, never only a handful of region representatives.
fn sample_points(
    regions: &[Region],
    mesh: &TriMesh,
    s: f64,
    rng: &mut ChaCha8Rng,
) -> Vec<PointNormal> {
    let mut cum = Vec::with_capacity(regions.len());
    let mut acc = 0.0;
    for r in regions {
        acc += r.weight * r.area;
        cum.push(acc);
    }
    if regions.is_empty() || acc.is_nan() || acc <= 0.0 {
        return vec![];
    }
    (0..s.ceil() as usize)
        .map(|_| {
            let x = rng.random::<f64>() * acc;
            let j = cum.partition_point(|&c| c <= x).min(regions.len() - 1);
            let r = &regions[j];
            (
                point_in_polygon(&r.polygon, rng),
                -mesh.triangle_normal(r.triangle),
            )
        })
        .collect()
}

/// A contact point with its inward normal.
type PointNormal = (Point3<f64>, Vector3<f64>);

/// The answer of [`face_cover`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FaceCoverResult {
    /// True when a cover of the target was found (MinCover), or a grasp in closure
    /// (MaxScale).
    pub found: bool,
    /// The contacts chosen (after pruning): point and inward normal.
    pub contacts: Vec<([f64; 3], [f64; 3])>,
    /// Number of contacts before pruning.
    pub size_before_pruning: usize,
    /// Quality of the pruned contacts, recomputed from scratch.
    pub quality: f64,
    /// Oracle calls.
    pub iterations: usize,
    /// Successful iterations.
    pub successful_iterations: usize,
    /// Regions at the end (triangles after the cuts).
    pub regions: usize,
}

/// FIND COVER over the faces of `mesh` (frictionless contacts, one body with `frame`):
/// `target = Some(ρ₀)` for MinCover at cover size `c`, `None` for MaxScale at size `c`.
pub fn face_cover(
    mesh: &TriMesh,
    frame: &BodyFrame,
    l_set: &Target,
    oracle: &dyn BadFacetOracle,
    c: usize,
    target: Option<f64>,
    opts: &CoverOptions,
) -> OracleResult<FaceCoverResult> {
    let k = opts.k;
    let mut rng = ChaCha8Rng::seed_from_u64(opts.seed);
    let d = 6;
    let n = mesh.triangles.len();
    let mut regions: Vec<Region> = (0..n)
        .filter_map(|t| {
            let a = triangle_area(mesh, t);
            (a > 0.0).then(|| Region {
                triangle: t,
                polygon: mesh.triangle(t).to_vec(),
                area: a,
                weight: 1.0,
            })
        })
        .collect();
    let s = size_bound(c.max(2), d).max(1.0);
    let ratio = n as f64 / c as f64;
    let limit = if ratio > 1.0 {
        1 + (8.0 * c as f64 * ratio.log2()).ceil() as usize
    } else {
        1
    };
    let cap = 4 * limit + 16;
    let wrench = |p: &Point3<f64>, nrm: &Vector3<f64>| -> DVector<f64> {
        let t = (p - frame.torque_reference).cross(nrm) / frame.characteristic_length;
        DVector::from_iterator(6, nrm.iter().chain(t.iter()).copied())
    };
    let (mut iterations, mut successful) = (0, 0);
    let mut best: Option<(f64, Vec<PointNormal>)> = None;
    while successful < limit && iterations < cap {
        iterations += 1;
        let total: f64 = regions.iter().map(|r| r.weight * r.area).sum();
        let chosen = sample_points(&regions, mesh, s, &mut rng);
        if chosen.is_empty() {
            continue;
        }
        let pts: Vec<DVector<f64>> = chosen.iter().map(|(p, n)| wrench(p, n)).collect();
        let refs: Vec<&DVector<f64>> = pts.iter().collect();
        let facet = match oracle.find_bad_facet(&refs, target)? {
            OracleAnswer::Covered { .. } => {
                best = Some((f64::INFINITY, chosen));
                break;
            }
            OracleAnswer::Bad { facet, .. } => {
                if target.is_none()
                    && facet.lower.is_finite()
                    && best.as_ref().is_none_or(|b| facet.lower > b.0)
                {
                    best = Some((facet.lower, chosen.clone()));
                }
                facet
            }
        };
        if facet.normal.len() != d {
            continue;
        }
        let af = Vector3::new(facet.normal[0], facet.normal[1], facet.normal[2]);
        let at = Vector3::new(facet.normal[3], facet.normal[4], facet.normal[5]);
        let tol = SEE_TOL * (1.0 + facet.offset.abs());
        // Split every region by the hyperplane; measure the weight beyond it.
        let mut next: Vec<(Region, bool)> = Vec::with_capacity(regions.len());
        let mut wf = 0.0;
        for r in &regions {
            let nrm = -mesh.triangle_normal(r.triangle);
            let g = nrm.cross(&at) / frame.characteristic_length;
            let c0 = af.dot(&nrm) - facet.offset - tol;
            let f = |p: &Point3<f64>| c0 + g.dot(&(p - frame.torque_reference));
            let (pos, neg) = split(&r.polygon, f);
            let (ap, an) = (polygon_area(&pos), polygon_area(&neg));
            if ap > 1e-12 * r.area && an > 1e-12 * r.area {
                wf += r.weight * ap;
                next.push((
                    Region {
                        polygon: pos,
                        area: ap,
                        ..r.clone()
                    },
                    true,
                ));
                next.push((
                    Region {
                        polygon: neg,
                        area: an,
                        ..r.clone()
                    },
                    false,
                ));
            } else if ap > an {
                wf += r.weight * r.area;
                next.push((r.clone(), true));
            } else {
                next.push((r.clone(), false));
            }
        }
        if wf > 0.0 && wf <= total / (k * c as f64) {
            successful += 1;
            regions = next
                .into_iter()
                .map(|(mut r, beyond)| {
                    if beyond {
                        r.weight *= 2.0;
                    }
                    r
                })
                .collect();
            let t: f64 = regions.iter().map(|r| r.weight * r.area).sum();
            if t > 1e200 {
                for r in regions.iter_mut() {
                    r.weight /= t;
                }
            }
        }
    }
    let n_regions = regions.len();
    let Some((_, contacts)) = best else {
        return Ok(FaceCoverResult {
            found: false,
            contacts: vec![],
            size_before_pruning: 0,
            quality: 0.0,
            iterations,
            successful_iterations: successful,
            regions: n_regions,
        });
    };
    // Prune as candidates.
    let cands = Candidates::new(
        d,
        contacts.iter().map(|(p, n)| vec![wrench(p, n)]).collect(),
    );
    let Ok(cands) = cands else {
        return Ok(FaceCoverResult {
            found: false,
            contacts: vec![],
            size_before_pruning: 0,
            quality: 0.0,
            iterations,
            successful_iterations: successful,
            regions: n_regions,
        });
    };
    let all: Vec<usize> = (0..cands.len()).collect();
    let q_all = quality(&cands, &all, l_set)?;
    let keep = match target {
        Some(t) => t,
        None => q_all - super::QUALITY_SLACK * (1.0 + q_all.abs()),
    };
    let found = q_all >= keep && q_all > 0.0;
    let kept = if found {
        prune(&cands, oracle, &all, keep)?
    } else {
        all
    };
    let q = quality(&cands, &kept, l_set)?;
    Ok(FaceCoverResult {
        found,
        size_before_pruning: contacts.len(),
        contacts: kept
            .iter()
            .map(|&i| {
                let (p, n) = contacts[i];
                ([p.x, p.y, p.z], [n.x, n.y, n.z])
            })
            .collect(),
        quality: super::finite(q),
        iterations,
        successful_iterations: successful,
        regions: n_regions,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::part::primitive::cuboid;
    use crate::synth::cover::EngineOracle;

    #[test]
    fn test_meshes_are_closed_and_outward() {
        for (m, vol) in [
            (cuboid(Vector3::new(2.0, 4.0, 6.0)), 48.0),
            (l_bracket_mesh(), 10.0),
        ] {
            let mp = m.mass_properties();
            assert!((mp.volume - vol).abs() < 1e-9, "{}", mp.volume);
        }
    }

    #[test]
    fn split_halves_a_square() {
        let sq = vec![
            Point3::new(0.0, 0.0, 0.0),
            Point3::new(1.0, 0.0, 0.0),
            Point3::new(1.0, 1.0, 0.0),
            Point3::new(0.0, 1.0, 0.0),
        ];
        let (p, n) = split(&sq, |q| q.x - 0.25);
        assert!((polygon_area(&p) - 0.75).abs() < 1e-12);
        assert!((polygon_area(&n) - 0.25).abs() < 1e-12);
        assert!((polygon_centroid(&p).x - 0.625).abs() < 1e-12);
    }

    #[test]
    fn faces_maxscale_finds_a_closure_grasp_of_a_box() {
        let mesh = cuboid(Vector3::new(2.0, 2.0, 2.0));
        let frame = BodyFrame::of_mesh(&mesh);
        let o = EngineOracle::new(Target::Ball);
        let r = face_cover(
            &mesh,
            &frame,
            &Target::Ball,
            &o,
            7,
            None,
            &CoverOptions::with_seed(1),
        )
        .expect("the engine oracle does not fail");
        assert!(r.found && r.quality > 0.0, "{r:?}");
        assert!(r.contacts.len() >= 7);
    }
}
