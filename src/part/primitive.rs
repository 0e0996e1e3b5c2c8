//! URDF primitives as closed, outward-oriented triangle meshes.
//!
//! Boxes are exact. Cylinders, spheres and capsules are surfaces of revolution about z,
//! tessellated at a stated [`Tessellation`]: `segments` points around each ring, and for
//! spheres `rings` bands from pole to pole (capsules use `rings` for their two hemispheres
//! together). Every ring polygon is inscribed in the true circle, so the volume is slightly
//! smaller than the true solid's; the polyhedron's own volume is what later stages use.

use std::f64::consts::PI;

use nalgebra::{Point3, Vector3};

use super::mesh::TriMesh;

/// Tessellation resolution of curved primitives (stated in `inspect` output).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Tessellation {
    /// Points around each circle (at least 3).
    pub segments: u32,
    /// Latitude bands of a sphere from pole to pole (at least 2).
    pub rings: u32,
}

impl Default for Tessellation {
    fn default() -> Self {
        Tessellation {
            segments: 32,
            rings: 16,
        }
    }
}

/// An axis-aligned box of the given full size, centred at the origin.
pub fn cuboid(size: Vector3<f64>) -> TriMesh {
    let h = size / 2.0;
    cuboid_between(Point3::from(-h), Point3::from(h))
}

/// The axis-aligned box with opposite corners `lo` and `hi` (its vertices are exactly these
/// coordinates).
pub fn cuboid_between(lo: Point3<f64>, hi: Point3<f64>) -> TriMesh {
    hexahedron(std::array::from_fn(|i| {
        Point3::new(
            if i & 1 == 0 { lo.x } else { hi.x },
            if i & 2 == 0 { lo.y } else { hi.y },
            if i & 4 == 0 { lo.z } else { hi.z },
        )
    }))
}

/// A hexahedron with a box's topology from its eight corners in box order: corner `i` is
/// at the high end of x when bit 0 of `i` is set, of y for bit 1, of z for bit 2. The
/// faces are planar only when the corners make them so (a box, a wedge with a sloped top);
/// each quad is split into two triangles, outward-oriented when the corners are in box
/// order.
pub fn hexahedron(corners: [Point3<f64>; 8]) -> TriMesh {
    let vertices = corners.to_vec();
    // Quads counter-clockwise seen from outside.
    let quads: [[u32; 4]; 6] = [
        [0, 2, 3, 1], // -z
        [4, 5, 7, 6], // +z
        [0, 1, 5, 4], // -y
        [2, 6, 7, 3], // +y
        [0, 4, 6, 2], // -x
        [1, 3, 7, 5], // +x
    ];
    let mut triangles = Vec::with_capacity(12);
    for q in quads {
        triangles.push([q[0], q[1], q[2]]);
        triangles.push([q[0], q[2], q[3]]);
    }
    TriMesh {
        vertices,
        triangles,
    }
}

/// A closed surface of revolution about z through the profile points `(radius, z)` listed
/// from top to bottom; the first and last must have radius 0 (the poles).
pub fn lathe(profile: &[(f64, f64)], segments: u32) -> TriMesh {
    let n = segments.max(3) as usize;
    let mut vertices = Vec::new();
    let mut ring_start = Vec::with_capacity(profile.len());
    for &(r, z) in profile {
        ring_start.push(vertices.len() as u32);
        if r == 0.0 {
            vertices.push(Point3::new(0.0, 0.0, z));
        } else {
            for k in 0..n {
                let phi = 2.0 * PI * k as f64 / n as f64;
                vertices.push(Point3::new(r * phi.cos(), r * phi.sin(), z));
            }
        }
    }
    let ring = |i: usize, k: usize| -> u32 {
        if profile[i].0 == 0.0 {
            ring_start[i]
        } else {
            ring_start[i] + (k % n) as u32
        }
    };
    let mut triangles = Vec::new();
    for i in 0..profile.len().saturating_sub(1) {
        let (top_pole, bottom_pole) = (profile[i].0 == 0.0, profile[i + 1].0 == 0.0);
        for k in 0..n {
            let (a, b) = (ring(i, k), ring(i, k + 1));
            let (c, d) = (ring(i + 1, k), ring(i + 1, k + 1));
            // Going down the profile, outward means (upper k, lower k, lower k+1).
            if !bottom_pole {
                triangles.push([a, c, d]);
            }
            if !top_pole {
                triangles.push([a, d, b]);
            }
            if top_pole && bottom_pole {
                break;
            }
        }
    }
    TriMesh {
        vertices,
        triangles,
    }
}

/// A cylinder of `radius` and `length` along z, centred at the origin (URDF convention).
pub fn cylinder(radius: f64, length: f64, t: Tessellation) -> TriMesh {
    let h = length / 2.0;
    lathe(
        &[(0.0, h), (radius, h), (radius, -h), (0.0, -h)],
        t.segments,
    )
}

/// The `(radius, z)` rings of a sphere of `radius` from the north to the south pole.
fn sphere_profile(
    radius: f64,
    rings: u32,
    offset_upper: f64,
    offset_lower: f64,
) -> Vec<(f64, f64)> {
    let m = rings.max(2) as usize;
    let mut p = Vec::with_capacity(m + 2);
    for i in 0..=m {
        let theta = PI * i as f64 / m as f64;
        let r = if i == 0 || i == m {
            0.0
        } else {
            radius * theta.sin()
        };
        let z = radius * theta.cos();
        if 2 * i < m {
            p.push((r, z + offset_upper));
        } else if 2 * i > m {
            p.push((r, z + offset_lower));
        } else {
            // The equator: once for a sphere, twice (top and bottom of the shaft) for a capsule.
            p.push((r, z + offset_upper));
            if offset_upper != offset_lower {
                p.push((r, z + offset_lower));
            }
        }
    }
    p
}

/// A sphere of `radius` centred at the origin (a UV sphere).
pub fn sphere(radius: f64, t: Tessellation) -> TriMesh {
    lathe(&sphere_profile(radius, even(t.rings), 0.0, 0.0), t.segments)
}

/// A capsule: a cylinder of `radius` and `length` along z with hemispherical ends.
pub fn capsule(radius: f64, length: f64, t: Tessellation) -> TriMesh {
    let h = length / 2.0;
    lathe(&sphere_profile(radius, even(t.rings), h, -h), t.segments)
}

fn even(rings: u32) -> u32 {
    let r = rings.max(2);
    r + r % 2
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::part::check;

    /// Volume of a stack of frusta with regular n-gon cross-sections (prismatoid formula),
    /// computed from the profile alone.
    fn polyhedron_volume(profile: &[(f64, f64)], n: u32) -> f64 {
        let area = |r: f64| 0.5 * n as f64 * r * r * (2.0 * PI / n as f64).sin();
        profile
            .windows(2)
            .map(|w| {
                let (a1, a2) = (area(w[0].0), area(w[1].0));
                (w[0].1 - w[1].1) / 3.0 * (a1 + a2 + (a1 * a2).sqrt())
            })
            .sum()
    }

    fn assert_closed(m: &TriMesh) {
        let (_, r) = check::repair(m);
        assert!(r.watertight, "{r:?}");
        assert_eq!(r.flipped, 0, "{r:?}");
        assert_eq!(r.degenerate_removed, 0);
    }

    #[test]
    fn box_volume_is_exact() {
        let m = cuboid(Vector3::new(0.1, 0.2, 0.3));
        assert_closed(&m);
        let mp = m.mass_properties();
        assert!((mp.volume - 0.006).abs() < 1e-15);
        assert!(mp.center_of_mass.coords.norm() < 1e-15);
    }

    #[test]
    fn cylinder_volume_is_the_prism_volume() {
        let t = Tessellation {
            segments: 24,
            rings: 8,
        };
        let m = cylinder(0.5, 2.0, t);
        assert_closed(&m);
        let exact = 0.5 * 24.0 * 0.25 * (2.0 * PI / 24.0).sin() * 2.0;
        let v = m.mass_properties().volume;
        assert!((v - exact).abs() < 1e-12 * exact, "{v} {exact}");
        // and close to the true cylinder
        assert!((v - PI * 0.25 * 2.0).abs() < 0.02 * v);
    }

    #[test]
    fn sphere_volume_is_the_polyhedron_volume() {
        let t = Tessellation::default();
        let m = sphere(1.5, t);
        assert_closed(&m);
        let exact = polyhedron_volume(&sphere_profile(1.5, t.rings, 0.0, 0.0), t.segments);
        let v = m.mass_properties().volume;
        assert!((v - exact).abs() < 1e-12 * exact, "{v} {exact}");
        let true_v = 4.0 / 3.0 * PI * 1.5f64.powi(3);
        assert!(v < true_v && v > 0.97 * true_v);
        assert!(m.mass_properties().center_of_mass.coords.norm() < 1e-12);
    }

    #[test]
    fn capsule_is_closed_with_the_expected_volume() {
        let t = Tessellation {
            segments: 16,
            rings: 7,
        };
        let m = capsule(0.2, 1.0, t);
        assert_closed(&m);
        let exact = polyhedron_volume(&sphere_profile(0.2, 8, 0.5, -0.5), 16);
        assert!((m.mass_properties().volume - exact).abs() < 1e-12 * exact);
    }
}
