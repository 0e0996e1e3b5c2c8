//! Test shapes, as meshes and written as part files, shared by the integration tests and
//! the fixture benchmark (`benches/fixture.rs` includes this file with `#[path]`, and uses
//! only some of them).
#![allow(dead_code)]

use clampwise::part::primitive::cuboid_between;
use clampwise::part::TriMesh;
use nalgebra::Point3;

/// The axis-aligned box with corners `lo` and `hi` (its vertices are exactly these
/// coordinates).
pub fn block(lo: [f64; 3], hi: [f64; 3]) -> TriMesh {
    cuboid_between(Point3::from(lo), Point3::from(hi))
}

/// A wedge: bottom z = 0 over [0, l] × [0, w], top rising from z = h0 at x = 0 to
/// z = h0 + l·tan(beta) at x = l (a box's topology, corners listed around the bottom then
/// the top; the triangulation the two-finger and gait tests were written against).
pub fn wedge(l: f64, w: f64, h0: f64, beta: f64) -> TriMesh {
    let h1 = h0 + l * beta.tan();
    let v = |x: f64, y: f64, z: f64| Point3::new(x, y, z);
    TriMesh {
        vertices: vec![
            v(0., 0., 0.),
            v(l, 0., 0.),
            v(l, w, 0.),
            v(0., w, 0.),
            v(0., 0., h0),
            v(l, 0., h1),
            v(l, w, h1),
            v(0., w, h0),
        ],
        triangles: vec![
            [0, 2, 1],
            [0, 3, 2],
            [4, 5, 6],
            [4, 6, 7],
            [0, 1, 5],
            [0, 5, 4],
            [1, 2, 6],
            [1, 6, 5],
            [2, 3, 7],
            [2, 7, 6],
            [3, 0, 4],
            [3, 4, 7],
        ],
    }
}

/// A binary-free ASCII STL of an axis-aligned box (mm).
pub fn box_stl(lo: [f64; 3], hi: [f64; 3]) -> String {
    let v = |i: usize| {
        [
            if i & 1 == 0 { lo[0] } else { hi[0] },
            if i & 2 == 0 { lo[1] } else { hi[1] },
            if i & 4 == 0 { lo[2] } else { hi[2] },
        ]
    };
    // Outward-oriented quads (counter-clockwise seen from outside).
    let quads = [
        [0, 2, 3, 1],
        [4, 5, 7, 6],
        [0, 1, 5, 4],
        [2, 6, 7, 3],
        [0, 4, 6, 2],
        [1, 3, 7, 5],
    ];
    let mut s = String::from("solid box\n");
    for q in quads {
        for t in [[q[0], q[1], q[2]], [q[0], q[2], q[3]]] {
            s.push_str("  facet normal 0 0 0\n    outer loop\n");
            for i in t {
                let p = v(i);
                s.push_str(&format!("      vertex {} {} {}\n", p[0], p[1], p[2]));
            }
            s.push_str("    endloop\n  endfacet\n");
        }
    }
    s.push_str("endsolid box\n");
    s
}
