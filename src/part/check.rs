//! Mesh checks and repairs: finite coordinates, welding, degenerate triangles, watertightness,
//! consistent outward orientation.
//!
//! [`repair`] runs every check on a triangle soup or an indexed mesh and says what it did in
//! a [`MeshReport`]. The rules:
//! - a NaN or infinite coordinate is an error (the caller names the file and the place);
//! - vertices closer than [`WELD_RELATIVE_TOLERANCE`] × the bounding-box diagonal are welded
//!   (STL stores every triangle's corners separately);
//! - triangles with a repeated corner after welding, or with an area below
//!   [`DEGENERATE_RELATIVE_AREA`] × diagonal², are removed and counted;
//! - the mesh is watertight when every undirected edge is used by exactly two triangles;
//! - orientation is made consistent by a breadth-first walk over triangles that share an
//!   edge (a neighbour is flipped when it runs the shared edge the same way), then each
//!   connected shell is flipped when its signed volume is negative, so normals point out.

use std::collections::{HashMap, VecDeque};

use nalgebra::{Point3, Vector3};

use super::mesh::TriMesh;

/// Vertices closer than this fraction of the bounding-box diagonal are welded into one.
pub const WELD_RELATIVE_TOLERANCE: f64 = 1e-9;

/// Triangles with an area below this fraction of the squared bounding-box diagonal are
/// degenerate and removed.
pub const DEGENERATE_RELATIVE_AREA: f64 = 1e-14;

/// What the checks found and repaired.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct MeshReport {
    /// Vertices merged into others by welding.
    pub welded_vertices: usize,
    /// Degenerate (zero-area) triangles removed.
    pub degenerate_removed: usize,
    /// Triangles whose orientation was flipped to make the mesh consistent and outward.
    pub flipped: usize,
    /// Edges used by only one triangle (holes) or by more than two (non-manifold).
    pub bad_edges: usize,
    /// Edges whose two triangles still disagree after the repair (non-orientable surface).
    pub orientation_conflicts: usize,
    /// Every undirected edge is used by exactly two triangles.
    pub watertight: bool,
    /// Number of connected shells.
    pub shells: usize,
}

impl MeshReport {
    /// Human-readable warnings for what was found and repaired (empty when nothing was).
    pub fn warnings(&self) -> Vec<String> {
        let mut w = Vec::new();
        if self.degenerate_removed > 0 {
            w.push(format!(
                "removed {} degenerate (zero-area) triangle{}",
                self.degenerate_removed,
                plural(self.degenerate_removed)
            ));
        }
        if self.flipped > 0 {
            w.push(format!(
                "repaired orientation of {} triangle{}",
                self.flipped,
                plural(self.flipped)
            ));
        }
        if self.orientation_conflicts > 0 {
            w.push(format!(
                "{} edge{} could not be oriented consistently (non-orientable surface)",
                self.orientation_conflicts,
                plural(self.orientation_conflicts)
            ));
        }
        if !self.watertight {
            w.push(format!(
                "mesh is not watertight ({} edge{} not shared by exactly two triangles): its volume and centre of mass are unreliable",
                self.bad_edges,
                plural(self.bad_edges)
            ));
        }
        w
    }
}

fn plural(n: usize) -> &'static str {
    if n == 1 {
        ""
    } else {
        "s"
    }
}

/// Where a non-finite coordinate was found: triangle-soup or vertex index.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct NonFinite {
    /// Index of the offending vertex in the input list.
    pub vertex: usize,
}

/// Index of the first vertex with a NaN or infinite coordinate, if any.
pub fn first_non_finite(vertices: &[Point3<f64>]) -> Option<NonFinite> {
    vertices
        .iter()
        .position(|p| !(p.x.is_finite() && p.y.is_finite() && p.z.is_finite()))
        .map(|vertex| NonFinite { vertex })
}

/// Runs every check and repair on `mesh` (already free of NaN: see [`first_non_finite`]).
pub fn repair(mesh: &TriMesh) -> (TriMesh, MeshReport) {
    let mut report = MeshReport::default();
    let diag = match mesh.bounding_box() {
        Some((lo, hi)) => (hi - lo).norm(),
        None => 0.0,
    };
    let (vertices, remap) = weld(&mesh.vertices, WELD_RELATIVE_TOLERANCE * diag);
    report.welded_vertices = mesh.vertices.len() - vertices.len();
    let min_area = DEGENERATE_RELATIVE_AREA * diag * diag;
    let mut triangles = Vec::with_capacity(mesh.triangles.len());
    for t in &mesh.triangles {
        let [a, b, c] = [
            remap[t[0] as usize],
            remap[t[1] as usize],
            remap[t[2] as usize],
        ];
        let degenerate = a == b || b == c || a == c || {
            let (pa, pb, pc) = (
                vertices[a as usize],
                vertices[b as usize],
                vertices[c as usize],
            );
            0.5 * (pb - pa).cross(&(pc - pa)).norm() <= min_area
        };
        if degenerate {
            report.degenerate_removed += 1;
        } else {
            triangles.push([a, b, c]);
        }
    }
    // Drop vertices no triangle uses, keeping the order of the rest.
    let mut used = vec![u32::MAX; vertices.len()];
    let mut kept = Vec::new();
    for t in &mut triangles {
        for i in t.iter_mut() {
            if used[*i as usize] == u32::MAX {
                used[*i as usize] = kept.len() as u32;
                kept.push(vertices[*i as usize]);
            }
            *i = used[*i as usize];
        }
    }
    let mut out = TriMesh {
        vertices: kept,
        triangles,
    };
    orient(&mut out, &mut report);
    (out, report)
}

/// Welds the vertices of `mesh` closer than `tol` (absolute), keeping every triangle (a
/// triangle soup from a tessellator whose faces share edges becomes an indexed mesh).
pub(crate) fn weld_mesh(mesh: &TriMesh, tol: f64) -> TriMesh {
    let (vertices, remap) = weld(&mesh.vertices, tol);
    TriMesh {
        vertices,
        triangles: mesh
            .triangles
            .iter()
            .map(|t| {
                [
                    remap[t[0] as usize],
                    remap[t[1] as usize],
                    remap[t[2] as usize],
                ]
            })
            .collect(),
    }
}

/// Welds vertices closer than `tol` (grid hashing with neighbour cells). Returns the new
/// vertex list and, for each input vertex, its index in it.
fn weld(vertices: &[Point3<f64>], tol: f64) -> (Vec<Point3<f64>>, Vec<u32>) {
    let mut out: Vec<Point3<f64>> = Vec::with_capacity(vertices.len());
    let mut remap = Vec::with_capacity(vertices.len());
    if tol <= 0.0 {
        // Exact duplicates only (e.g. all vertices coincide).
        let mut seen: HashMap<[u64; 3], u32> = HashMap::new();
        for p in vertices {
            let key = [p.x.to_bits(), p.y.to_bits(), p.z.to_bits()];
            let id = *seen.entry(key).or_insert_with(|| {
                out.push(*p);
                (out.len() - 1) as u32
            });
            remap.push(id);
        }
        return (out, remap);
    }
    // Cells of size 2·tol: a point within `tol` of p lies in p's cell or in the neighbour on
    // the side of the nearer cell face along each axis (2 x 2 x 2 cells to search).
    let mut grid: HashMap<[i64; 3], Vec<u32>> = HashMap::with_capacity(vertices.len());
    for p in vertices {
        let cell = 2.0 * tol;
        let f = [p.x / cell, p.y / cell, p.z / cell];
        let c = [
            f[0].floor() as i64,
            f[1].floor() as i64,
            f[2].floor() as i64,
        ];
        let side: [i64; 3] =
            std::array::from_fn(|k| if f[k] - f[k].floor() < 0.5 { -1 } else { 1 });
        let mut found = None;
        'search: for m in 0..8 {
            let key = [
                c[0] + if m & 1 == 0 { 0 } else { side[0] },
                c[1] + if m & 2 == 0 { 0 } else { side[1] },
                c[2] + if m & 4 == 0 { 0 } else { side[2] },
            ];
            if let Some(list) = grid.get(&key) {
                for &i in list {
                    if (out[i as usize] - p).norm() <= tol {
                        found = Some(i);
                        break 'search;
                    }
                }
            }
        }
        let id = match found {
            Some(i) => i,
            None => {
                out.push(*p);
                let i = (out.len() - 1) as u32;
                grid.entry(c).or_default().push(i);
                i
            }
        };
        remap.push(id);
    }
    (out, remap)
}

fn edge_key(a: u32, b: u32) -> (u32, u32) {
    if a < b {
        (a, b)
    } else {
        (b, a)
    }
}

/// Does triangle `t` run the directed edge a→b?
fn runs(t: &[u32; 3], a: u32, b: u32) -> bool {
    (0..3).any(|k| t[k] == a && t[(k + 1) % 3] == b)
}

/// Makes the orientation consistent and outward; fills the topology fields of `report`.
fn orient(mesh: &mut TriMesh, report: &mut MeshReport) {
    let n = mesh.triangles.len();
    let mut edges: HashMap<(u32, u32), Vec<u32>> = HashMap::new();
    for (i, t) in mesh.triangles.iter().enumerate() {
        for k in 0..3 {
            edges
                .entry(edge_key(t[k], t[(k + 1) % 3]))
                .or_default()
                .push(i as u32);
        }
    }
    report.bad_edges = edges.values().filter(|v| v.len() != 2).count();
    report.watertight = report.bad_edges == 0 && n > 0;
    let original = mesh.triangles.clone();
    let mut shell = vec![usize::MAX; n];
    let mut shells = 0;
    for seed in 0..n {
        if shell[seed] != usize::MAX {
            continue;
        }
        let id = shells;
        shells += 1;
        shell[seed] = id;
        let mut queue = VecDeque::from([seed]);
        while let Some(i) = queue.pop_front() {
            let t = mesh.triangles[i];
            for k in 0..3 {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                let users = &edges[&edge_key(a, b)];
                if users.len() != 2 {
                    continue;
                }
                for &j in users {
                    let j = j as usize;
                    if j == i || shell[j] != usize::MAX {
                        continue;
                    }
                    shell[j] = id;
                    if runs(&mesh.triangles[j], a, b) {
                        mesh.triangles[j].swap(1, 2);
                    }
                    queue.push_back(j);
                }
            }
        }
    }
    report.shells = shells;
    // Flip each shell whose signed volume is negative.
    let o = mesh
        .vertices
        .first()
        .map(|p| p.coords)
        .unwrap_or_else(Vector3::zeros);
    let mut vol = vec![0.0; shells];
    for (i, t) in mesh.triangles.iter().enumerate() {
        let a = mesh.vertices[t[0] as usize].coords - o;
        let b = mesh.vertices[t[1] as usize].coords - o;
        let c = mesh.vertices[t[2] as usize].coords - o;
        vol[shell[i]] += a.dot(&b.cross(&c));
    }
    for (i, t) in mesh.triangles.iter_mut().enumerate() {
        if vol[shell[i]] < 0.0 {
            t.swap(1, 2);
        }
    }
    report.flipped = mesh
        .triangles
        .iter()
        .zip(&original)
        .filter(|(t, o)| !same_orientation(t, o))
        .count();
    report.orientation_conflicts = edges
        .iter()
        .filter(|(_, users)| users.len() == 2)
        .filter(|((a, b), users)| {
            let t0 = &mesh.triangles[users[0] as usize];
            let t1 = &mesh.triangles[users[1] as usize];
            runs(t0, *a, *b) == runs(t1, *a, *b)
        })
        .count();
    if report.orientation_conflicts > 0 {
        report.watertight = false;
    }
}

fn same_orientation(t: &[u32; 3], o: &[u32; 3]) -> bool {
    (0..3).any(|k| t[0] == o[k] && t[1] == o[(k + 1) % 3] && t[2] == o[(k + 2) % 3])
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::part::primitive;

    #[test]
    fn box_soup_is_welded_and_watertight() {
        let b = primitive::cuboid(Vector3::new(1.0, 2.0, 3.0));
        // Unweld into a soup as STL would store it.
        let mut soup = TriMesh::default();
        for t in 0..b.triangles.len() {
            for p in b.triangle(t) {
                soup.vertices.push(p);
            }
            let k = (3 * t) as u32;
            soup.triangles.push([k, k + 1, k + 2]);
        }
        let (m, r) = repair(&soup);
        assert_eq!(m.vertices.len(), 8);
        assert_eq!(r.welded_vertices, 36 - 8);
        assert!(r.watertight);
        assert_eq!(r.flipped, 0);
        assert!((m.mass_properties().volume - 6.0).abs() < 1e-12);
    }

    #[test]
    fn flipped_triangles_are_repaired_and_counted() {
        let mut b = primitive::cuboid(Vector3::new(1.0, 1.0, 1.0));
        b.triangles[0].swap(1, 2);
        b.triangles[5].swap(1, 2);
        let (m, r) = repair(&b);
        assert_eq!(r.flipped, 2);
        assert!(r.watertight);
        assert!(r
            .warnings()
            .iter()
            .any(|w| w.contains("repaired orientation of 2")));
        assert!((m.mass_properties().volume - 1.0).abs() < 1e-12);
    }

    #[test]
    fn inside_out_mesh_is_turned_outward() {
        let mut b = primitive::cuboid(Vector3::new(1.0, 1.0, 1.0));
        for t in &mut b.triangles {
            t.swap(1, 2);
        }
        let (m, r) = repair(&b);
        assert_eq!(r.flipped, 12);
        assert!((m.mass_properties().volume - 1.0).abs() < 1e-12);
    }

    #[test]
    fn open_mesh_and_degenerate_triangles_are_reported() {
        let mut b = primitive::cuboid(Vector3::new(1.0, 1.0, 1.0));
        b.triangles.pop();
        b.triangles.push([0, 0, 1]);
        let (m, r) = repair(&b);
        assert_eq!(r.degenerate_removed, 1);
        assert!(!r.watertight);
        assert_eq!(r.bad_edges, 3);
        assert_eq!(m.triangles.len(), 11);
        assert_eq!(r.warnings().len(), 2);
    }

    #[test]
    fn welding_merges_within_tolerance_across_cell_boundaries() {
        let tol = 1e-3;
        let pts: Vec<Point3<f64>> = vec![
            Point3::new(0.0019, 0.0, 0.0),
            Point3::new(0.0021, 0.0, 0.0), // 2e-4 away, across the cell boundary at 0.002
            Point3::new(0.0040, 0.0, 0.0), // 1.9e-3 away: separate
            Point3::new(0.00395, 0.0009, 0.0), // within tol of the previous one
        ];
        let (out, remap) = weld(&pts, tol);
        assert_eq!(out.len(), 2);
        assert_eq!(remap, vec![0, 0, 1, 1]);
    }

    #[test]
    fn non_finite_vertex_is_found() {
        let vs = vec![Point3::new(0.0, 0.0, 0.0), Point3::new(f64::NAN, 0.0, 0.0)];
        assert_eq!(first_non_finite(&vs), Some(NonFinite { vertex: 1 }));
    }
}
