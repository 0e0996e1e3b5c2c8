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

/// The 2-part job of the fixture bench and the ℝ¹² plan test: a 30 × 50 × 25 mm block on a
/// 120 × 80 × 10 mm plate (`plate.stl`, `block.stl` written into `dir`), ball-k, max-scale
/// with 6 elements; `extra` is appended to the job (more sections). Returns the job file.
pub fn plate_and_block_job(dir: &std::path::Path, extra: &str) -> std::path::PathBuf {
    std::fs::write(
        dir.join("plate.stl"),
        box_stl([0.0, 0.0, 0.0], [120.0, 80.0, 10.0]),
    )
    .expect("write");
    std::fs::write(
        dir.join("block.stl"),
        box_stl([0.0, 0.0, 0.0], [30.0, 50.0, 25.0]),
    )
    .expect("write");
    let job = "format = \"clampwise.job/1\"\nkit = \"system16-metric\"\n\n\
        [[parts]]\nid = \"plate\"\nsource = \"plate.stl\"\n\n\
        [[parts]]\nid = \"block\"\nsource = \"block.stl\"\npose = { xyz = [45.0, 15.0, 10.0] }\n\n\
        [mechanics]\nmu = 0.25\npart_mu = 0.25\ncone_points = 4\nmeasure = \"ball-k\"\n\n\
        [goal]\nkind = \"max-scale\"\nelements = 6\nseed = 1\n\n\
        [placement]\nrotation_step = 30.0\ntranslation_samples = 3\n";
    let file = dir.join("job.toml");
    std::fs::write(&file, format!("{job}{extra}")).expect("write job");
    file
}

/// A planar job's head for `blocks` 40 × 30 mm blocks in a row, touching (`b0` at
/// x = 0–40 mm, `b1` at 40–80 mm, …): writes their polygon files into `dir` and returns the
/// `[job]` and `[[parts]]` tables (kit `system16-metric`, 8 mm thick); the caller appends
/// the mechanics, goal and fixturing.
pub fn block_row_job_head(dir: &std::path::Path, blocks: usize) -> String {
    let mut job = String::from(
        "format = \"clampwise.job/1\"\nkit = \"system16-metric\"\n\n\
         [job]\nname = \"row\"\nspace = \"planar\"\nthickness = 8.0\n\n",
    );
    for i in 0..blocks {
        let (x0, x1) = (40 * i, 40 * i + 40);
        std::fs::write(
            dir.join(format!("b{i}.json")),
            format!(
                "{{\"format\": \"clampwise.polygon/1\", \"units\": \"mm\", \"vertices\": \
                 [[{x0}, 0], [{x1}, 0], [{x1}, 30], [{x0}, 30]]}}"
            ),
        )
        .expect("write");
        job.push_str(&format!(
            "[[parts]]\nid = \"b{i}\"\nsource = \"b{i}.json\"\n\n"
        ));
    }
    job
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

/// The plate `[0, size.x] × [0, size.y] × [0, size.z]` with rectangular through holes
/// (`(lo, hi)` corners in the plate's xy), in the units given. Watertight: the top and
/// bottom are split on the grid of every hole edge (no T-junctions), and a wall stands on
/// each grid edge between material and a hole or the outside, facing out of the material.
pub fn plate_with_holes(size: [f64; 3], holes: &[([f64; 2], [f64; 2])]) -> TriMesh {
    let mut xs = vec![0.0, size[0]];
    let mut ys = vec![0.0, size[1]];
    for (lo, hi) in holes {
        xs.extend([lo[0], hi[0]]);
        ys.extend([lo[1], hi[1]]);
    }
    for v in [&mut xs, &mut ys] {
        v.sort_by(f64::total_cmp);
        v.dedup();
    }
    let (nx, ny) = (xs.len() - 1, ys.len() - 1);
    let solid = |i: isize, j: isize| -> bool {
        if i < 0 || j < 0 || i as usize >= nx || j as usize >= ny {
            return false;
        }
        let (cx, cy) = (
            0.5 * (xs[i as usize] + xs[i as usize + 1]),
            0.5 * (ys[j as usize] + ys[j as usize + 1]),
        );
        !holes
            .iter()
            .any(|(lo, hi)| cx > lo[0] && cx < hi[0] && cy > lo[1] && cy < hi[1])
    };
    // Vertex (i, j, top) of the grid.
    let vid = |i: usize, j: usize, top: usize| ((i * (ny + 1)) + j) * 2 + top;
    let mut vertices = Vec::with_capacity((nx + 1) * (ny + 1) * 2);
    for x in &xs {
        for y in &ys {
            vertices.push(Point3::new(*x, *y, 0.0));
            vertices.push(Point3::new(*x, *y, size[2]));
        }
    }
    let mut triangles: Vec<[usize; 3]> = Vec::new();
    for i in 0..nx {
        for j in 0..ny {
            let (ii, jj) = (i as isize, j as isize);
            if !solid(ii, jj) {
                continue;
            }
            let (a, b, c, d) = ((i, j), (i + 1, j), (i + 1, j + 1), (i, j + 1));
            let v = |p: (usize, usize), t: usize| vid(p.0, p.1, t);
            // Top counter-clockwise from above, bottom clockwise.
            triangles.push([v(a, 1), v(b, 1), v(c, 1)]);
            triangles.push([v(a, 1), v(c, 1), v(d, 1)]);
            triangles.push([v(a, 0), v(c, 0), v(b, 0)]);
            triangles.push([v(a, 0), v(d, 0), v(c, 0)]);
            // Walls, counter-clockwise seen from outside the material.
            let mut wall = |p: (usize, usize), q: (usize, usize)| {
                triangles.push([v(p, 0), v(q, 0), v(q, 1)]);
                triangles.push([v(p, 0), v(q, 1), v(p, 1)]);
            };
            if !solid(ii, jj - 1) {
                wall(a, b);
            }
            if !solid(ii + 1, jj) {
                wall(b, c);
            }
            if !solid(ii, jj + 1) {
                wall(c, d);
            }
            if !solid(ii - 1, jj) {
                wall(d, a);
            }
        }
    }
    // Drop the vertices no triangle uses (grid points inside holes).
    let mut map = vec![usize::MAX; vertices.len()];
    let mut kept = Vec::new();
    for t in &mut triangles {
        for k in t.iter_mut() {
            if map[*k] == usize::MAX {
                map[*k] = kept.len();
                kept.push(vertices[*k]);
            }
            *k = map[*k];
        }
    }
    TriMesh {
        vertices: kept,
        triangles: triangles.iter().map(|t| t.map(|k| k as u32)).collect(),
    }
}

/// An ASCII STL of `mesh` (its coordinates as they are).
pub fn mesh_stl(mesh: &TriMesh) -> String {
    let mut s = String::from("solid mesh\n");
    for t in &mesh.triangles {
        s.push_str("  facet normal 0 0 0\n    outer loop\n");
        for &k in t {
            let p = mesh.vertices[k as usize];
            s.push_str(&format!("      vertex {} {} {}\n", p.x, p.y, p.z));
        }
        s.push_str("    endloop\n  endfacet\n");
    }
    s.push_str("endsolid mesh\n");
    s
}
