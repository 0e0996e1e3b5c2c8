//! Wrench space: contacts to wrenches (§1.2–1.5 of the thesis).
//!
//! The wrench of a unit force `f` at point `p` on body `i` is `[f, (p − m_i) × f / ℓ_i]`,
//! where `m_i` is the body's torque reference and `ℓ_i` its characteristic length
//! ([`BodyFrame`]). Planar contacts use `[f_x, f_y, ((p − m) × f)_z / ℓ]`. An assembly of
//! `k` bodies lives in ℝ^{6k} (ℝ^{3k} planar): body `i` owns the block
//! `[i·b, (i+1)·b)` with `b` = 6 (spatial) or 3 (planar). One code path serves both
//! dimensions: points and normals are 3-vectors (z = 0 in the plane) and [`Space`] picks
//! the components.
//!
//! ## Friction cones
//! A Coulomb contact with coefficient μ (half-angle φ = atan μ) is discretized as
//! **unit-magnitude forces** (§2.1.3), so that `conv{0, forces}` lies inside the true
//! set of unit forces and contains it scaled by the reported *loss factor*:
//! - planar: `N ≥ 2` unit forces at angles `−φ + 2φk/(N−1)` from the normal (both cone
//!   edges included); loss factor `cos(φ/(N−1))`;
//! - spatial: the normal, plus `K = max(1, round(φN/2π))` rings of `N` unit forces at polar
//!   angles `φj/K`, `j = 1..K` (ring `K` is the cone boundary); loss factor
//!   `cos(π/N)·cos(φ/(2K))`.
//!
//! Tangent basis of the spatial rays: with `e_j` the coordinate axis where `|n_j|` is
//! smallest (the first such axis on ties), `u = normalize(e_j − (e_j·n) n)` and
//! `v = n × u`; ray `k` of a ring at polar angle θ is `cos θ n + sin θ (cos(2πk/N) u +
//! sin(2πk/N) v)`. Rotating the rays about the normal changes figures slightly, so this
//! rule is fixed.
//!
//! [`ConeApprox::EdgesOnly`] is the §2.1.4 approximation (cone boundary rays only, as in
//! Ferrari–Canny): it underestimates the quality for large μ and is there for comparison.
//!
//! ## Soft fingers
//! A soft contact with torsion coefficient γ (a length: |τ_n| ≤ γ f_n) adds to every force
//! ray `f` the two wrenches with torque `(p − m) × f ± γ (f·n) n`. In the plane a soft
//! finger is a Coulomb point (the torsion axis lies in the plane).

pub mod bisense;
pub mod closure;
pub mod grasp;
pub mod tolerance;

use crate::limits::{MAX_CONE_POINTS, MAX_LEVER_RATIO};
use nalgebra::{DVector, Point3, Vector3};

use crate::part::{Body, Polygon, TriMesh};

/// Planar (ℝ³ per body) or spatial (ℝ⁶ per body) mechanics.
#[derive(
    Debug,
    Clone,
    Copy,
    PartialEq,
    Eq,
    Hash,
    serde::Serialize,
    serde::Deserialize,
    schemars::JsonSchema,
)]
#[serde(rename_all = "lowercase")]
pub enum Space {
    /// Planar parts: wrenches `[f_x, f_y, τ_z]`.
    Planar,
    /// Spatial parts: wrenches `[f, τ]`.
    Spatial,
}

impl Space {
    /// Dimension of one body's wrench block: 3 or 6.
    pub fn block_dim(self) -> usize {
        match self {
            Space::Planar => 3,
            Space::Spatial => 6,
        }
    }
}

/// How a contact transmits force.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(tag = "model", rename_all = "lowercase")]
pub enum ContactModel {
    /// Frictionless point: force along the inward normal only.
    Frictionless,
    /// Coulomb point contact with friction coefficient μ.
    Coulomb {
        /// Friction coefficient μ ≥ 0.
        mu: f64,
    },
    /// Soft finger: Coulomb friction plus torsion about the normal up to `torsion · f_n`.
    Soft {
        /// Friction coefficient μ ≥ 0.
        mu: f64,
        /// Torsion coefficient γ (metres): |τ_n| ≤ γ f_n.
        torsion: f64,
    },
}

impl ContactModel {
    /// The friction coefficient (0 for frictionless).
    pub fn mu(&self) -> f64 {
        match *self {
            ContactModel::Frictionless => 0.0,
            ContactModel::Coulomb { mu } | ContactModel::Soft { mu, .. } => mu,
        }
    }

    /// Name used in documents: `frictionless`, `coulomb`, `soft`.
    pub fn name(&self) -> &'static str {
        match self {
            ContactModel::Frictionless => "frictionless",
            ContactModel::Coulomb { .. } => "coulomb",
            ContactModel::Soft { .. } => "soft",
        }
    }
}

/// One contact: a point on body `body` with the inward unit normal (the direction of the
/// force the contact can push with), and, for a contact between two bodies, the body that
/// feels the reaction.
#[derive(Debug, Clone, PartialEq)]
pub struct Contact {
    /// Contact point (z = 0 for planar contacts).
    pub point: Point3<f64>,
    /// Inward unit normal of `body` at the point (z = 0 for planar contacts).
    pub normal: Vector3<f64>,
    /// Index of the body the force acts on.
    pub body: usize,
    /// For a body–body contact, the other body: it receives the opposite force at the
    /// same point, with its own torque reference.
    pub reaction_body: Option<usize>,
    /// Contact model.
    pub model: ContactModel,
}

impl Contact {
    /// A frictionless fixture contact on body 0.
    pub fn frictionless(point: Point3<f64>, normal: Vector3<f64>) -> Self {
        Contact {
            point,
            normal,
            body: 0,
            reaction_body: None,
            model: ContactModel::Frictionless,
        }
    }
}

/// Torque reference point and characteristic length of one body.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BodyFrame {
    /// The point torques are taken about (default: centre of mass).
    pub torque_reference: Point3<f64>,
    /// Length ℓ that divides torques so figures do not depend on the unit (default: the
    /// largest distance from the torque reference to a vertex). ℓ = 1 is the thesis.
    pub characteristic_length: f64,
}

impl BodyFrame {
    /// The frame at `torque_reference` with length `characteristic_length`; a length that
    /// is not positive (a single point) is replaced by 1, the thesis's literal choice.
    pub fn new(torque_reference: Point3<f64>, characteristic_length: f64) -> BodyFrame {
        BodyFrame {
            torque_reference,
            characteristic_length: if characteristic_length > 0.0 {
                characteristic_length
            } else {
                1.0
            },
        }
    }

    /// The default frame of a mesh: torque reference at its centre of mass, characteristic
    /// length the largest distance from it to a vertex.
    pub fn of_mesh(mesh: &TriMesh) -> BodyFrame {
        let c = mesh.mass_properties().center_of_mass;
        BodyFrame::new(c, mesh.max_distance_from(&c))
    }

    /// The default frame of a loaded body: its centre of mass and characteristic length as
    /// recorded when it was loaded (the same as [`BodyFrame::of_mesh`] of its mesh).
    pub fn of_body(body: &Body) -> BodyFrame {
        BodyFrame::new(body.center_of_mass, body.characteristic_length)
    }

    /// The default frame of a planar polygon: torque reference at its centroid (z = 0),
    /// characteristic length the largest distance from it to a vertex.
    pub fn of_polygon(polygon: &Polygon) -> BodyFrame {
        let c = polygon.centroid();
        let l = polygon
            .vertices()
            .iter()
            .map(|v| (v - c).norm())
            .fold(0.0, f64::max);
        BodyFrame::new(Point3::new(c.x, c.y, 0.0), l)
    }
}

impl Default for BodyFrame {
    fn default() -> Self {
        BodyFrame {
            torque_reference: Point3::origin(),
            characteristic_length: 1.0,
        }
    }
}

/// Which discretization of friction cones to use.
#[derive(
    Debug,
    Clone,
    Copy,
    PartialEq,
    Eq,
    Default,
    serde::Serialize,
    serde::Deserialize,
    schemars::JsonSchema,
)]
#[serde(rename_all = "kebab-case")]
pub enum ConeApprox {
    /// Unit-magnitude forces on the arc / cap (§2.1.3), the default.
    #[default]
    UnitForces,
    /// Cone boundary rays only (§2.1.4), for comparison.
    EdgesOnly,
}

/// Friction discretization settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrictionOptions {
    /// `N`: forces on the arc (planar) or rays per ring (spatial). At least 2 (planar) or
    /// 3 (spatial).
    pub cone_points: usize,
    /// Discretization method.
    pub approx: ConeApprox,
}

impl Default for FrictionOptions {
    fn default() -> Self {
        FrictionOptions {
            cone_points: 8,
            approx: ConeApprox::UnitForces,
        }
    }
}

/// The wrenches of a set of contacts, one list per contact, in ℝ^{b·k}.
#[derive(Debug, Clone, PartialEq)]
pub struct WrenchSystem {
    /// Planar or spatial.
    pub space: Space,
    /// Number of bodies `k`.
    pub bodies: usize,
    /// Dimension `b·k`.
    pub dim: usize,
    /// For each contact, its wrenches (one per force ray; one for a frictionless contact).
    pub contacts: Vec<Vec<DVector<f64>>>,
    /// The conservative loss factor of the friction discretization (1 when frictionless):
    /// the true feasible set contains the computed one, which contains the true one scaled
    /// by this factor.
    pub loss_factor: f64,
}

impl WrenchSystem {
    /// Builds the wrenches of `contacts`; `frames[i]` is body `i`'s frame.
    pub fn new(
        space: Space,
        contacts: &[Contact],
        frames: &[BodyFrame],
        friction: &FrictionOptions,
    ) -> Result<Self, WrenchError> {
        if frames.is_empty() {
            return Err(WrenchError::NoBodies);
        }
        for (i, f) in frames.iter().enumerate() {
            let finite_reference = f.torque_reference.coords.iter().all(|x| x.is_finite());
            let positive_length =
                f.characteristic_length.is_finite() && f.characteristic_length > 0.0;
            if !(positive_length && finite_reference) {
                return Err(WrenchError::BadFrame { body: i });
            }
        }
        let min_points = match space {
            Space::Planar => 2,
            Space::Spatial => 3,
        };
        if friction.cone_points < min_points {
            return Err(WrenchError::TooFewConePoints {
                got: friction.cone_points,
                min: min_points,
            });
        }
        if friction.cone_points > MAX_CONE_POINTS {
            return Err(WrenchError::TooManyConePoints {
                got: friction.cone_points,
            });
        }
        let b = space.block_dim();
        let k = frames.len();
        let mut out = Vec::with_capacity(contacts.len());
        let mut loss: f64 = 1.0;
        for (ci, c) in contacts.iter().enumerate() {
            check_contact(space, ci, c, k)?;
            for body in std::iter::once(c.body).chain(c.reaction_body) {
                let f = &frames[body];
                let ratio = (c.point - f.torque_reference).norm() / f.characteristic_length;
                if ratio.is_nan() || ratio > MAX_LEVER_RATIO {
                    return Err(WrenchError::LeverTooLong {
                        contact: ci,
                        body,
                        ratio,
                    });
                }
            }
            let n = c.normal / c.normal.norm();
            let (forces, l) = force_rays(space, &n, c.model.mu(), friction);
            loss = loss.min(l);
            let torsion = match (space, c.model) {
                (Space::Spatial, ContactModel::Soft { torsion, .. }) => Some(torsion),
                _ => None,
            };
            let mut ws = Vec::with_capacity(forces.len() * if torsion.is_some() { 2 } else { 1 });
            for f in &forces {
                let extras: Vec<Vector3<f64>> = match torsion {
                    Some(g) => {
                        let t = n * (g * f.dot(&n));
                        vec![t, -t]
                    }
                    None => vec![Vector3::zeros()],
                };
                for extra in extras {
                    let mut w = DVector::zeros(b * k);
                    write_block(space, &mut w, c.body, &c.point, f, &extra, &frames[c.body]);
                    if let Some(j) = c.reaction_body {
                        write_block(space, &mut w, j, &c.point, &(-f), &(-extra), &frames[j]);
                    }
                    ws.push(w);
                }
            }
            out.push(ws);
        }
        Ok(WrenchSystem {
            space,
            bodies: k,
            dim: b * k,
            contacts: out,
            loss_factor: loss,
        })
    }

    /// All wrenches of all contacts, in contact order.
    pub fn all_wrenches(&self) -> impl Iterator<Item = &DVector<f64>> {
        self.contacts.iter().flatten()
    }

    /// Total number of wrenches.
    pub fn len(&self) -> usize {
        self.contacts.iter().map(Vec::len).sum()
    }

    /// True when there are no contacts.
    pub fn is_empty(&self) -> bool {
        self.contacts.is_empty()
    }
}

/// The wrench of a unit force `f` at `p` for a body with frame `frame`, in that body's own
/// block only (dimension 3 or 6).
pub fn body_wrench(
    space: Space,
    p: &Point3<f64>,
    f: &Vector3<f64>,
    frame: &BodyFrame,
) -> DVector<f64> {
    let mut w = DVector::zeros(space.block_dim());
    write_block(space, &mut w, 0, p, f, &Vector3::zeros(), frame);
    w
}

fn write_block(
    space: Space,
    w: &mut DVector<f64>,
    body: usize,
    p: &Point3<f64>,
    f: &Vector3<f64>,
    extra_torque: &Vector3<f64>,
    frame: &BodyFrame,
) {
    let r = p - frame.torque_reference;
    let t = (r.cross(f) + extra_torque) / frame.characteristic_length;
    match space {
        Space::Planar => {
            let o = 3 * body;
            w[o] += f.x;
            w[o + 1] += f.y;
            w[o + 2] += t.z;
        }
        Space::Spatial => {
            let o = 6 * body;
            for a in 0..3 {
                w[o + a] += f[a];
                w[o + 3 + a] += t[a];
            }
        }
    }
}

fn check_contact(
    space: Space,
    index: usize,
    c: &Contact,
    bodies: usize,
) -> Result<(), WrenchError> {
    let finite = c
        .point
        .coords
        .iter()
        .chain(c.normal.iter())
        .all(|x| x.is_finite());
    if !finite {
        return Err(WrenchError::NotFinite { contact: index });
    }
    let len = c.normal.norm();
    if (len - 1.0).abs() > NORMAL_LENGTH_TOLERANCE {
        return Err(WrenchError::NormalNotUnit {
            contact: index,
            length: len,
        });
    }
    if space == Space::Planar && (c.normal.z != 0.0 || c.point.z != 0.0) {
        return Err(WrenchError::NotPlanar { contact: index });
    }
    if c.body >= bodies || c.reaction_body.is_some_and(|j| j >= bodies || j == c.body) {
        return Err(WrenchError::BadBody {
            contact: index,
            bodies,
        });
    }
    let mu = c.model.mu();
    let torsion_ok = match c.model {
        ContactModel::Soft { torsion, .. } => torsion.is_finite() && torsion >= 0.0,
        _ => true,
    };
    let mu_ok = mu.is_finite() && mu >= 0.0;
    if !(mu_ok && torsion_ok) {
        return Err(WrenchError::BadFriction { contact: index });
    }
    Ok(())
}

/// How far from 1 an input normal's length may be (it is normalized after the check).
pub const NORMAL_LENGTH_TOLERANCE: f64 = 1e-6;

/// The tangent basis `(u, v)` of the spatial friction rays at normal `n` (see module docs).
pub fn tangent_basis(n: &Vector3<f64>) -> (Vector3<f64>, Vector3<f64>) {
    let mut j = 0;
    for a in 1..3 {
        if n[a].abs() < n[j].abs() {
            j = a;
        }
    }
    let mut e = Vector3::zeros();
    e[j] = 1.0;
    let u = (e - n * e.dot(n)).normalize();
    let v = n.cross(&u);
    (u, v)
}

/// Unit force rays of one contact and the loss factor of the discretization.
pub fn force_rays(
    space: Space,
    n: &Vector3<f64>,
    mu: f64,
    opts: &FrictionOptions,
) -> (Vec<Vector3<f64>>, f64) {
    if mu == 0.0 {
        return (vec![*n], 1.0);
    }
    let phi = mu.atan();
    let big_n = opts.cone_points;
    match space {
        Space::Planar => {
            let t = Vector3::new(-n.y, n.x, 0.0);
            let ray = |a: f64| n * a.cos() + t * a.sin();
            match opts.approx {
                ConeApprox::EdgesOnly => (vec![ray(-phi), ray(phi)], phi.cos()),
                ConeApprox::UnitForces => {
                    let m = big_n - 1;
                    let rays = (0..big_n)
                        .map(|k| ray(-phi + 2.0 * phi * k as f64 / m as f64))
                        .collect();
                    (rays, (phi / m as f64).cos())
                }
            }
        }
        Space::Spatial => {
            let (u, v) = tangent_basis(n);
            let ring = |theta: f64| {
                (0..big_n).map(move |k| {
                    let a = 2.0 * std::f64::consts::PI * k as f64 / big_n as f64;
                    n * theta.cos() + (u * a.cos() + v * a.sin()) * theta.sin()
                })
            };
            let az = (std::f64::consts::PI / big_n as f64).cos();
            match opts.approx {
                ConeApprox::EdgesOnly => (ring(phi).collect(), az * phi.cos()),
                ConeApprox::UnitForces => {
                    let rings = ((phi * big_n as f64 / (2.0 * std::f64::consts::PI)).round()
                        as usize)
                        .max(1);
                    let mut rays = vec![*n];
                    for j in 1..=rings {
                        rays.extend(ring(phi * j as f64 / rings as f64));
                    }
                    (rays, az * (phi / (2.0 * rings as f64)).cos())
                }
            }
        }
    }
}

/// Why a set of contacts cannot be mapped to wrenches.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum WrenchError {
    /// No body frames were given.
    #[error("no bodies: at least one body frame is needed")]
    NoBodies,
    /// A body's torque reference is not finite or its characteristic length is not > 0.
    #[error("body {body}: torque reference must be finite and characteristic length > 0")]
    BadFrame {
        /// Body index.
        body: usize,
    },
    /// A contact has a NaN or infinite coordinate.
    #[error("contact {contact}: point or normal is not finite")]
    NotFinite {
        /// Contact index.
        contact: usize,
    },
    /// A contact normal is not of unit length.
    #[error("contact {contact}: normal has length {length}, expected 1 (normalize it)")]
    NormalNotUnit {
        /// Contact index.
        contact: usize,
        /// Its length.
        length: f64,
    },
    /// A planar contact has a z component.
    #[error("contact {contact}: planar contacts need z = 0 in point and normal")]
    NotPlanar {
        /// Contact index.
        contact: usize,
    },
    /// A contact's body index is out of range.
    #[error("contact {contact}: body index out of range (there are {bodies} bodies)")]
    BadBody {
        /// Contact index.
        contact: usize,
        /// Number of bodies.
        bodies: usize,
    },
    /// Negative or non-finite friction or torsion coefficient.
    #[error("contact {contact}: friction and torsion coefficients must be finite and ≥ 0")]
    BadFriction {
        /// Contact index.
        contact: usize,
    },
    /// More cone points than [`MAX_CONE_POINTS`].
    #[error(
        "cone_points = {got}: at most {MAX_CONE_POINTS} are allowed (bound of formats/limits.md)"
    )]
    TooManyConePoints {
        /// Given.
        got: usize,
    },
    /// A contact lies farther than [`MAX_LEVER_RATIO`] characteristic lengths from its
    /// body's torque reference.
    #[error("contact {contact} lies {ratio:.3e} characteristic lengths from body {body}'s torque reference; at most {MAX_LEVER_RATIO:e} are allowed (are the contacts and the part in the same unit? is characteristic_length too small?)")]
    LeverTooLong {
        /// Contact index.
        contact: usize,
        /// The body.
        body: usize,
        /// Distance over characteristic length.
        ratio: f64,
    },
    /// Too few cone points for the space.
    #[error("cone_points = {got}: at least {min} are needed")]
    TooFewConePoints {
        /// Given.
        got: usize,
        /// Needed.
        min: usize,
    },
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn planar_wrench_of_unit_force() {
        let c = Contact::frictionless(Point3::new(1.0, 0.0, 0.0), Vector3::new(0.0, 1.0, 0.0));
        let s = WrenchSystem::new(
            Space::Planar,
            &[c],
            &[BodyFrame::default()],
            &FrictionOptions::default(),
        )
        .unwrap();
        assert_eq!(s.contacts[0][0].as_slice(), &[0.0, 1.0, 1.0]);
    }

    #[test]
    fn reaction_fills_other_block_with_opposite_force() {
        let c = Contact {
            reaction_body: Some(1),
            ..Contact::frictionless(Point3::new(0.0, 0.0, 1.0), Vector3::new(1.0, 0.0, 0.0))
        };
        let frames = [BodyFrame::default(); 2];
        let s =
            WrenchSystem::new(Space::Spatial, &[c], &frames, &FrictionOptions::default()).unwrap();
        let w = &s.contacts[0][0];
        assert_eq!(s.dim, 12);
        for a in 0..6 {
            assert_eq!(w[a], -w[6 + a]);
        }
        assert_eq!(w[4], 1.0); // (0,0,1) × (1,0,0) = (0,1,0)
    }

    #[test]
    fn spatial_rays_are_unit_and_inside_cone() {
        let n = Vector3::new(0.3, -0.4, 0.866).normalize();
        let (rays, loss) = force_rays(Space::Spatial, &n, 0.5, &FrictionOptions::default());
        assert!(loss > 0.85 && loss < 1.0);
        for r in rays {
            assert!((r.norm() - 1.0).abs() < 1e-12);
            assert!(r.dot(&n) >= 0.5f64.atan().cos() - 1e-12);
        }
    }
}
