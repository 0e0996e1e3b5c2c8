//! Generator of batch test inputs: small STL parts (boxes and triangular prisms of varied
//! sizes), deliberately broken part files, a cheap template job, and job documents (one
//! feasible, one infeasible). Shared by `tests/it/batch.rs` and `benches/batch.rs`.

#![allow(dead_code)]

use std::path::{Path, PathBuf};

/// The template job: a System 16 kit and a cheap search — 4 rotations, one translation
/// sample, the first resting face, 3-ray friction cones, a min-cover goal of quality 0.05
/// (MaxScale costs seconds per job; this costs about 0.1 s). Closure locating: these tests
/// are about the batch machinery, and many of the 30 mm parts are too small for a
/// deterministic layout on a 50 mm lattice (elements crowd), which `plan`'s own tests cover.
pub const TEMPLATE: &str = r#"# Batch template: the part's source is replaced by each part file.
format = "clampwise.job/1"
kit = "system16-metric"

[[parts]]
id = "part"
source = "replaced-by-batch.stl"

[mechanics]
units = "mm"
mu = 0.2
cone_points = 3

[goal]
kind = "min-cover"
quality = 0.05
seed = 7

[placement]
rotation_step = 90.0
translation_samples = 1
resting_face = 0

[fixturing]
locating = "closure"

[outputs]
files = ["layout.json", "layout.svg", "layout.usda", "report.html"]
"#;

/// A job document over `source` (relative to the job) with an inline pins-only kit and no
/// friction: nothing holds the part down, so `plan` finds it infeasible.
pub fn infeasible_job(source: &str) -> String {
    format!(
        r#"format = "clampwise.job/1"

[job]
name = "pins-only"

[[parts]]
id = "part"
source = "{source}"

[mechanics]
units = "mm"
mu = 0.0

[goal]
kind = "min-cover"
quality = 0.01

[placement]
rotation_step = 90.0
translation_samples = 1
resting_face = 0

[outputs]
files = ["layout.json", "report.html"]

[kit]
format = "clampwise.kit/1"
name = "pins-only"
description = "System 16 lattice with locator pins only"
units = "mm"

[kit.table]
pitch = 50.0
bore_diameter = 16.0
pattern = "grid"
extent = [6, 6]
thickness = 12.0
confirmed = false
note = "test kit"

[[kit.elements]]
id = "pin-d16-h20"
kind = "locator-pin"
description = "positioning pin"
shapes = [{{ shape = "cylinder", radius = 8.0, height = 20.0 }}]
contact = {{ kind = "round", radius = 8.0, z = [1.0, 20.0] }}
max_force = 5000.0
cost = 1.0
count = 12
confirmed = false
note = "test element"
"#
    )
}

/// A feasible job document over `source`: the template with that source.
pub fn feasible_job(source: &str) -> String {
    TEMPLATE.replace("replaced-by-batch.stl", source)
}

type Tri = [[f32; 3]; 3];

/// Binary STL bytes of triangles (normals left zero: the loader computes them).
pub fn stl_bytes(tris: &[Tri]) -> Vec<u8> {
    let mut b = vec![0u8; 80];
    b.extend_from_slice(&(tris.len() as u32).to_le_bytes());
    for t in tris {
        for _ in 0..3 {
            b.extend_from_slice(&0f32.to_le_bytes());
        }
        for v in t {
            for c in v {
                b.extend_from_slice(&c.to_le_bytes());
            }
        }
        b.extend_from_slice(&[0, 0]);
    }
    b
}

/// The 12 outward triangles of an axis-aligned box `[0,a]×[0,b]×[0,c]`.
pub fn box_tris(a: f32, b: f32, c: f32) -> Vec<Tri> {
    let v = |i: usize| -> [f32; 3] {
        [
            if i & 4 != 0 { a } else { 0.0 },
            if i & 2 != 0 { b } else { 0.0 },
            if i & 1 != 0 { c } else { 0.0 },
        ]
    };
    // Quads with outward (counter-clockwise seen from outside) vertex order.
    let quads = [
        [0, 1, 3, 2], // x = 0
        [4, 6, 7, 5], // x = a
        [0, 4, 5, 1], // y = 0
        [2, 3, 7, 6], // y = b
        [0, 2, 6, 4], // z = 0
        [1, 5, 7, 3], // z = c
    ];
    let mut t = Vec::new();
    for q in quads {
        t.push([v(q[0]), v(q[1]), v(q[2])]);
        t.push([v(q[0]), v(q[2]), v(q[3])]);
    }
    t
}

/// The 8 outward triangles of a right prism over the triangle (0,0), (a,0), (0,b), height c.
pub fn prism_tris(a: f32, b: f32, c: f32) -> Vec<Tri> {
    let p = [[0.0, 0.0], [a, 0.0], [0.0, b]];
    let lo = |i: usize| [p[i][0], p[i][1], 0.0];
    let hi = |i: usize| [p[i][0], p[i][1], c];
    let mut t = vec![[lo(0), lo(2), lo(1)], [hi(0), hi(1), hi(2)]];
    for i in 0..3 {
        let j = (i + 1) % 3;
        t.push([lo(i), lo(j), hi(j)]);
        t.push([lo(i), hi(j), hi(i)]);
    }
    t
}

/// The generated inputs.
pub struct Generated {
    /// The folder with every part file (good and broken).
    pub parts: PathBuf,
    /// The template job (in its own folder, outside `parts`).
    pub template: PathBuf,
    /// The good part files, sorted.
    pub good: Vec<PathBuf>,
    /// The broken part files, sorted, with what is wrong.
    pub broken: Vec<(PathBuf, &'static str)>,
}

/// Writes `n_good` good parts (alternating boxes and prisms of varied sizes, 30–110 mm long,
/// 25–75 mm wide, 8–30 mm high) and, when `broken`, four broken ones (NaN coordinate,
/// truncated, empty, not watertight) into `dir/parts`, and the template into
/// `dir/template/job.toml`.
pub fn generate(dir: &Path, n_good: usize, broken: bool) -> Generated {
    let parts = dir.join("parts");
    let tdir = dir.join("template");
    std::fs::create_dir_all(&parts).expect("parts dir");
    std::fs::create_dir_all(&tdir).expect("template dir");
    let template = tdir.join("job.toml");
    std::fs::write(&template, TEMPLATE).expect("template");
    let mut good = Vec::new();
    for i in 0..n_good {
        let a = 30.0 + ((i * 37) % 81) as f32;
        let b = 25.0 + ((i * 53) % 51) as f32;
        let c = 8.0 + ((i * 29) % 23) as f32;
        let (kind, tris) = if i % 2 == 0 {
            ("box", box_tris(a, b, c))
        } else {
            ("prism", prism_tris(a + 20.0, b + 20.0, c))
        };
        let p = parts.join(format!("{kind}-{i:03}.stl"));
        std::fs::write(&p, stl_bytes(&tris)).expect("part");
        good.push(p);
    }
    good.sort();
    let mut bad: Vec<(PathBuf, &'static str)> = Vec::new();
    if broken {
        let mut t = box_tris(40.0, 30.0, 10.0);
        t[3][1][2] = f32::NAN;
        let p = parts.join("broken-nan.stl");
        std::fs::write(&p, stl_bytes(&t)).expect("nan");
        bad.push((p, "NaN coordinate"));

        let full = stl_bytes(&box_tris(40.0, 30.0, 10.0));
        let p = parts.join("broken-truncated.stl");
        std::fs::write(&p, &full[..84 + 50 * 5 + 17]).expect("truncated");
        bad.push((p, "truncated"));

        let p = parts.join("broken-empty.stl");
        std::fs::write(&p, b"").expect("empty");
        bad.push((p, "empty"));

        let mut t = box_tris(40.0, 30.0, 10.0);
        t.truncate(10); // no top face
        let p = parts.join("broken-open.stl");
        std::fs::write(&p, stl_bytes(&t)).expect("open");
        bad.push((p, "not watertight"));
        bad.sort();
    }
    Generated {
        parts,
        template,
        good,
        broken: bad,
    }
}
