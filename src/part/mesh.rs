//! Triangle meshes: the one geometry type later stages see.

use nalgebra::{Isometry3, Point3, Vector3};

/// An indexed triangle mesh in metres. Triangles are counter-clockwise seen from outside
/// (outward normals by the right-hand rule) once the mesh checks have run.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct TriMesh {
    /// Vertex positions.
    pub vertices: Vec<Point3<f64>>,
    /// Triangles as indices into `vertices`.
    pub triangles: Vec<[u32; 3]>,
}

/// Volume, centre of mass and inertia of a solid of uniform density 1.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MassProperties {
    /// Enclosed volume in m³.
    pub volume: f64,
    /// Centre of mass (volume centroid).
    pub center_of_mass: Point3<f64>,
}

impl TriMesh {
    /// One mesh holding all of `meshes` (vertices appended, triangles re-indexed).
    pub fn merged(meshes: &[TriMesh]) -> TriMesh {
        let mut out = TriMesh::default();
        for m in meshes {
            let o = out.vertices.len() as u32;
            out.vertices.extend(m.vertices.iter().copied());
            out.triangles
                .extend(m.triangles.iter().map(|t| [t[0] + o, t[1] + o, t[2] + o]));
        }
        out
    }

    /// The mesh moved by `pose`.
    pub fn transformed(&self, pose: &Isometry3<f64>) -> TriMesh {
        TriMesh {
            vertices: self.vertices.iter().map(|p| pose * p).collect(),
            triangles: self.triangles.clone(),
        }
    }

    /// Axis-aligned bounding box (min, max); `None` for an empty mesh.
    pub fn bounding_box(&self) -> Option<(Point3<f64>, Point3<f64>)> {
        let first = self.vertices.first()?;
        let (mut lo, mut hi) = (*first, *first);
        for p in &self.vertices {
            for k in 0..3 {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
        }
        Some((lo, hi))
    }

    /// The three corners of triangle `t`.
    pub fn triangle(&self, t: usize) -> [Point3<f64>; 3] {
        let [a, b, c] = self.triangles[t];
        [
            self.vertices[a as usize],
            self.vertices[b as usize],
            self.vertices[c as usize],
        ]
    }

    /// Outward unit normal of triangle `t` (zero vector for a degenerate triangle).
    pub fn triangle_normal(&self, t: usize) -> Vector3<f64> {
        let [a, b, c] = self.triangle(t);
        let n = (b - a).cross(&(c - a));
        let l = n.norm();
        if l > 0.0 {
            n / l
        } else {
            Vector3::zeros()
        }
    }

    /// Volume and centroid by the divergence theorem (signed tetrahedra from the origin).
    /// Exact for a closed, consistently oriented mesh.
    pub fn mass_properties(&self) -> MassProperties {
        // Shift to a local origin to reduce cancellation for meshes far from the origin.
        let o = self
            .vertices
            .first()
            .map(|p| p.coords)
            .unwrap_or_else(Vector3::zeros);
        let mut vol6 = 0.0;
        let mut c = Vector3::zeros();
        for t in &self.triangles {
            let a = self.vertices[t[0] as usize].coords - o;
            let b = self.vertices[t[1] as usize].coords - o;
            let d = self.vertices[t[2] as usize].coords - o;
            let v = a.dot(&b.cross(&d));
            vol6 += v;
            c += (a + b + d) * v;
        }
        let volume = vol6 / 6.0;
        let center = if vol6 != 0.0 {
            Point3::from(c / (4.0 * vol6) + o)
        } else {
            Point3::from(o)
        };
        MassProperties {
            volume,
            center_of_mass: center,
        }
    }

    /// The largest distance from `p` to a vertex (the characteristic length ℓ of DESIGN.md
    /// when `p` is the torque reference).
    pub fn max_distance_from(&self, p: &Point3<f64>) -> f64 {
        self.vertices
            .iter()
            .map(|v| (v - p).norm())
            .fold(0.0, f64::max)
    }
}
