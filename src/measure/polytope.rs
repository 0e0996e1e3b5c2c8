//! Polytope targets — `nasty`, `task`, `axes` — and the ray-shooting LP twin (§4.3).
//!
//! ## Sign convention
//! A *boundary wrench* `Γ(p, n)` is the wrench of a unit force along the part's inward
//! normal `n` at a boundary point `p`: what a nasty finger pushing on the part applies to
//! it. To resist it the grasp must apply `−Γ(p, n)`, so the nasty target is
//! `L = conv{−Γ(p, n)}`. For a polyhedral part the image of a face is the hull of the
//! images of its vertices (Cor. 1.3.2: the wrench map is affine on a face with a fixed
//! normal), so the vertices of every face with that face's normal span `L`. Likewise the
//! task target is `conv{−v_j}` of the user's load wrenches `v_j`.
//!
//! With a change of torque reference or characteristic length both `P` and `L` transform
//! by the same invertible linear map `M` (a shear, a scaling of the torque block), and
//! `λ·M·L ⊆ M·P ⇔ λ·L ⊆ P`: the nasty measure does not depend on either.

use nalgebra::{DVector, Point3, Vector3};

use super::engine::SupportSet;
use super::{MeasureError, Target};
use crate::part::{Polygon, TriMesh};
use crate::wrench::{body_wrench, BodyFrame, Space};

/// `L = conv{±e_k}`: unit force and unit (ℓ-scaled) torque along each axis of each body.
pub fn axes_target(dim: usize) -> Target {
    let mut vs = Vec::with_capacity(2 * dim);
    for k in 0..dim {
        for s in [1.0, -1.0] {
            let mut e = DVector::zeros(dim);
            e[k] = s;
            vs.push(e);
        }
    }
    Target::Polytope(vs)
}

fn check_vectors(what: &'static str, vs: &[DVector<f64>], dim: usize) -> Result<(), MeasureError> {
    for (i, v) in vs.iter().enumerate() {
        if v.len() != dim {
            return Err(MeasureError::BadTarget {
                what,
                message: format!("entry {i} has {} components, expected {dim}", v.len()),
            });
        }
        if !v.iter().all(|x| x.is_finite()) {
            return Err(MeasureError::BadTarget {
                what,
                message: format!("entry {i} is not finite"),
            });
        }
    }
    if vs.iter().all(|v| v.iter().all(|&x| x == 0.0)) {
        return Err(MeasureError::BadTarget {
            what,
            message: "no non-zero wrench given".into(),
        });
    }
    Ok(())
}

/// The nasty target from boundary wrenches (one list per body, not negated, each in the
/// full space of dimension `dim`): one body gives `conv{−Γ}`, several give the direct
/// sum over bodies (§2.2).
pub fn nasty_target(boundary: &[Vec<DVector<f64>>], dim: usize) -> Result<Target, MeasureError> {
    let lists: Vec<Vec<DVector<f64>>> = boundary
        .iter()
        .filter(|l| !l.is_empty())
        .map(|l| l.iter().map(|w| -w).collect())
        .collect();
    let all: Vec<DVector<f64>> = lists.iter().flatten().cloned().collect();
    check_vectors("boundary", &all, dim)?;
    Ok(if lists.len() == 1 {
        Target::Polytope(all)
    } else {
        Target::PolytopeSum(lists)
    })
}

/// The task target `conv{−v_j}` of load wrenches `v_j` (full space).
pub fn task_target(loads: &[DVector<f64>], dim: usize) -> Result<Target, MeasureError> {
    check_vectors("loads", loads, dim)?;
    Ok(Target::Polytope(loads.iter().map(|w| -w).collect()))
}

/// Embeds a block wrench of body `body` into ℝ^{b·k}.
fn embed(w: DVector<f64>, body: usize, bodies: usize) -> DVector<f64> {
    let b = w.len();
    let mut out = DVector::zeros(b * bodies);
    out.rows_mut(b * body, b).copy_from(&w);
    out
}

/// Sorts and removes duplicate wrenches (bitwise), so repeated face vertices count once.
fn dedup(mut ws: Vec<DVector<f64>>) -> Vec<DVector<f64>> {
    ws.sort_by(|a, b| {
        a.iter()
            .zip(b.iter())
            .map(|(x, y)| x.total_cmp(y))
            .find(|o| o.is_ne())
            .unwrap_or(std::cmp::Ordering::Equal)
    });
    ws.dedup();
    ws
}

/// Boundary wrenches `Γ(p, n)` of given boundary points with inward unit normals, for
/// body `body` of `bodies`, in the full space.
pub fn boundary_wrenches(
    space: Space,
    points: &[(Point3<f64>, Vector3<f64>)],
    body: usize,
    bodies: usize,
    frame: &BodyFrame,
) -> Vec<DVector<f64>> {
    dedup(
        points
            .iter()
            .filter(|(_, n)| n.norm() > 0.0)
            .map(|(p, n)| embed(body_wrench(space, p, &n.normalize(), frame), body, bodies))
            .collect(),
    )
}

/// Boundary wrenches of a closed triangle mesh (spatial): every triangle's corners with
/// the triangle's inward normal.
pub fn mesh_boundary_wrenches(
    mesh: &TriMesh,
    body: usize,
    bodies: usize,
    frame: &BodyFrame,
) -> Vec<DVector<f64>> {
    let mut pts = Vec::with_capacity(mesh.triangles.len() * 3);
    for t in 0..mesh.triangles.len() {
        let n = -mesh.triangle_normal(t);
        if n.norm() == 0.0 {
            continue;
        }
        for p in mesh.triangle(t) {
            pts.push((p, n));
        }
    }
    boundary_wrenches(Space::Spatial, &pts, body, bodies, frame)
}

/// Boundary wrenches of a planar polygon: both endpoints of every edge with the edge's
/// inward normal.
pub fn polygon_boundary_wrenches(
    poly: &Polygon,
    body: usize,
    bodies: usize,
    frame: &BodyFrame,
) -> Vec<DVector<f64>> {
    let mut pts = Vec::with_capacity(poly.len() * 2);
    for i in 0..poly.len() {
        let (a, b) = poly.edge(i);
        let n = poly.inward_normal(i);
        let n3 = Vector3::new(n.x, n.y, 0.0);
        pts.push((Point3::new(a.x, a.y, 0.0), n3));
        pts.push((Point3::new(b.x, b.y, 0.0), n3));
    }
    boundary_wrenches(Space::Planar, &pts, body, bodies, frame)
}

/// The ray-shooting LP `λ(q) = max{λ : λ·q ∈ P}` for each `q` in `vertices`, and their
/// minimum: the largest scaling of `conv(vertices)` inside `P` (for any `P` containing the
/// origin, in closure or not). The twin of the engine for polytope targets, and the task
/// measure without closure. A vertex `q = 0` constrains nothing.
pub fn scale_by_lp(set: &SupportSet, vertices: &[DVector<f64>]) -> Result<f64, MeasureError> {
    let mut shooter = RayShooter::new(set);
    let mut best = f64::INFINITY;
    for q in vertices {
        if q.iter().all(|&x| x == 0.0) {
            continue;
        }
        best = best.min(shooter.shoot(q)?.lambda);
    }
    Ok(if best.is_finite() { best } else { 0.0 })
}

/// The task measure when the grasp is not in closure (see [`scale_by_lp`]); `vertices`
/// are the target's vertices (already negated loads).
pub fn task_lp(set: &SupportSet, vertices: &[DVector<f64>]) -> Result<f64, MeasureError> {
    scale_by_lp(set, vertices)
}

pub use crate::wrench::closure::RayShot;

/// The ray-shooting LP `max{λ : λ·q ∈ P}` with its primal forces and dual: one shot of a
/// [`RayShooter`] (callers shooting many rays keep one shooter, which lays out the set's
/// groups once).
pub fn ray_shot(set: &SupportSet, q: &DVector<f64>) -> Result<RayShot, MeasureError> {
    RayShooter::new(set).shoot(q)
}

/// Ray shooting on one support set: the one LP of [`crate::wrench::closure::ray_shot`] on
/// the set's groups (laid out once), a failed solve as [`MeasureError::Solver`], the
/// shot's point of `P` and its dual's bound on a measure, and a count of the LPs solved.
pub struct RayShooter<'a> {
    set: &'a SupportSet,
    groups: Vec<Vec<DVector<f64>>>,
    lps: usize,
}

impl<'a> RayShooter<'a> {
    /// A shooter on `set`'s groups.
    pub fn new(set: &'a SupportSet) -> Self {
        RayShooter {
            set,
            groups: set.group_points(),
            lps: 0,
        }
    }

    /// The support set shot at.
    pub fn set(&self) -> &'a SupportSet {
        self.set
    }

    /// Ray-shooting LPs solved so far.
    pub fn lps(&self) -> usize {
        self.lps
    }

    /// `max{λ : λ·q ∈ P}` with the LP's forces and dual.
    pub fn shoot(&mut self, q: &DVector<f64>) -> Result<RayShot, MeasureError> {
        let refs: Vec<&[DVector<f64>]> = self.groups.iter().map(|g| g.as_slice()).collect();
        self.lps += 1;
        crate::wrench::closure::ray_shot(&refs, q).map_err(|e| MeasureError::Solver {
            routine: "ray-shooting LP",
            message: e.to_string(),
        })
    }

    /// The wrench of a shot's forces after clipping to `f ≥ 0` and scaling each group's
    /// sum to at most 1: a point of `P` exactly (the forces are feasible for the force
    /// model), up to the round-off of the sum.
    pub fn point(&self, shot: &RayShot) -> Vec<f64> {
        let mut x = vec![0.0; self.set.dim()];
        let mut k = 0;
        for g in &self.groups {
            let f: Vec<f64> = shot.forces[k..k + g.len()]
                .iter()
                .map(|&v| if v.is_finite() { v.max(0.0) } else { 0.0 })
                .collect();
            k += g.len();
            let total: f64 = f.iter().sum();
            let scale = if total > 1.0 { 1.0 / total } else { 1.0 };
            for (w, fi) in g.iter().zip(&f) {
                for (r, xr) in x.iter_mut().enumerate() {
                    *xr += fi * scale * w[r];
                }
            }
        }
        x
    }

    /// The upper bound `h_P(y) / h_L(y)` on `ρ_L(P)` from the dual `y` of a shot toward
    /// `q` ([`RayShot::dual`], signed so that `y·q ≥ 0`), with `h_P` evaluated exactly from
    /// the points, and `y`; `None` when it bounds nothing.
    pub fn dual_bound(
        &self,
        dual: &[f64],
        q: &DVector<f64>,
        target: &Target,
    ) -> Option<(f64, DVector<f64>)> {
        let mut y = DVector::from_column_slice(dual);
        if y.dot(q) < 0.0 {
            y = -y;
        }
        let hl = super::ball::target_support(target, &y);
        let hp = self.set.support_value(y.as_slice());
        (hl > 0.0 && hp.is_finite() && hl.is_finite()).then(|| (hp / hl, y))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::measure::engine;
    use crate::measure::Tolerance;

    #[test]
    fn lp_twin_matches_engine_for_axes_on_a_cross_polytope() {
        let pts: Vec<DVector<f64>> = (0..3)
            .flat_map(|k| {
                [2.0, -1.0].into_iter().map(move |s| {
                    let mut e = DVector::zeros(3);
                    e[k] = s;
                    e
                })
            })
            .collect();
        let set = SupportSet::hull(&pts);
        let t = axes_target(3);
        let r = engine::run(&set, &t, &Tolerance::default(), None);
        let Target::Polytope(vs) = &t else {
            unreachable!()
        };
        let lp = scale_by_lp(&set, vs).unwrap();
        assert!((r.bounds.value - 1.0).abs() < 1e-12, "{:?}", r.bounds);
        assert!((lp - 1.0).abs() < 1e-7, "{lp}");
    }

    #[test]
    fn task_without_closure_is_positive() {
        // A part resting on a support resists gravity without closure.
        let pts = vec![DVector::from_vec(vec![0.0, 1.0, 0.0])];
        let set = SupportSet::hull(&pts);
        let t = task_target(&[DVector::from_vec(vec![0.0, -0.5, 0.0])], 3).unwrap();
        let r = engine::run(&set, &t, &Tolerance::default(), None);
        assert!(!r.closure);
        let Target::Polytope(vs) = &t else {
            unreachable!()
        };
        let lp = task_lp(&set, vs).unwrap();
        assert!((lp - 2.0).abs() < 1e-7, "{lp}");
    }
}
