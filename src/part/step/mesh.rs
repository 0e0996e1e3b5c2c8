//! Tessellation of one solid, face by face, with the checks that keep a bad file from being
//! trusted or from running away:
//!
//! - each face is converted on its own (a one-face shell), so a face whose surface or edges
//!   truck cannot read is named (`#1234 ADVANCED_FACE`), never silently dropped;
//! - a coarse pass (chord [`COARSE_FACTOR`] × the target) gives the bounding box for the
//!   tolerance rule and an estimate of the triangle count at the target (triangles grow
//!   about as 1 / chord), checked against the budget *before* the fine pass;
//! - after each pass every face is checked for triangles that leave its own boundary
//!   (mis-trimmed faces: truck fills the whole parameter domain when a face's loops come out
//!   clockwise); the boundary of the face's mesh must lie on the face's edge polylines;
//! - the time budget is checked before every face, and a face still tessellating at the
//!   deadline is abandoned (truck runs on its own threads); the triangle budget is checked
//!   after every face.

use std::cell::Cell;
use std::collections::HashMap;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{mpsc, OnceLock};
use std::time::Instant;

use nalgebra::Point3;
use rayon::prelude::*;
use ruststep::ast::Name;
use ruststep::tables::PlaceHolder;
use truck_meshalgo::prelude::*;
use truck_stepio::r#in::{ShellHolder, Table};

use super::graph::{as_ref, as_refs, Graph};
use super::tree::Solid;
use crate::part::mesh::TriMesh;
use crate::{Error, Result};

/// The coarse pass runs at this multiple of the target chord tolerance.
pub const COARSE_FACTOR: f64 = 8.0;

/// The smallest chord tolerance handed to truck, in the file's own units (truck asserts
/// `tol ≥ 1e-6`).
const TRUCK_MIN_TOLERANCE: f64 = 2e-6;

/// A face is mis-trimmed when at least this many of its mesh-boundary vertices, and at
/// least [`MISTRIM_FRACTION`] of them, lie off its edge polylines.
const MISTRIM_MIN_VERTICES: usize = 3;
/// See [`MISTRIM_MIN_VERTICES`].
const MISTRIM_FRACTION: f64 = 0.05;
/// A mesh-boundary vertex is off the face's boundary when farther than this many chord
/// tolerances from every edge-polyline point.
const MISTRIM_DISTANCE: f64 = 10.0;

/// One face ready to tessellate.
pub(crate) struct Face {
    id: u64,
    shell: truck_topology::compress::CompressedShell<
        truck_stepio::r#in::alias::Point3,
        truck_stepio::r#in::alias::Curve3D,
        truck_stepio::r#in::alias::Surface,
    >,
    /// Flip the face's triangles (a void shell).
    flip: bool,
}

/// The budgets and clock of one file.
pub(crate) struct Budget {
    pub deadline: Instant,
    pub started: Instant,
    pub max_triangles: usize,
    pub triangles: AtomicUsize,
}

impl Budget {
    fn check_time(&self, g: &Graph, what: &str) -> Result<()> {
        if Instant::now() > self.deadline {
            return Err(self.over_time(g, what));
        }
        Ok(())
    }

    fn over_time(&self, g: &Graph, what: &str) -> Error {
        Error::input(
            &g.file,
            what,
            format!(
                "over the time budget: tessellation did not finish in {:.1} s",
                (self.deadline - self.started).as_secs_f64()
            ),
        )
        .with_hint("raise the budget (--step-time-limit; in a job: the part's step_time_limit), coarsen --step-tolerance, or repair the file in CAD")
    }
}

/// The threads truck tessellates on (as many as the machine has cores), apart from the
/// caller's: a face whose tessellation does not end (the `step` fuzz target found a
/// Delaunay refinement that ran for over ten minutes on a face one coordinate had pulled
/// 7 000 units away) is abandoned at the file's deadline instead of holding the caller,
/// and truck's own parallel loops never wait on caller threads blocked on a face. `None`
/// when the pool cannot be started: faces then run on the caller's thread, and the
/// deadline is only checked between them.
fn tessellation_pool() -> Option<&'static rayon::ThreadPool> {
    static POOL: OnceLock<Option<rayon::ThreadPool>> = OnceLock::new();
    POOL.get_or_init(|| {
        rayon::ThreadPoolBuilder::new()
            .thread_name(|i| format!("{POOL_THREAD_PREFIX}{i}"))
            .build()
            .ok()
    })
    .as_ref()
}

/// Names of the tessellation pool's threads start with this. The pool runs nothing but the
/// face jobs of [`tessellate_face`], each under `catch_unwind` (a panic in one of truck's own
/// parallel loops on another of the pool's threads comes back to the job that started it).
const POOL_THREAD_PREFIX: &str = "step-tessellation-";

thread_local! {
    /// Set while the current thread runs a face's tessellation under `catch_unwind`.
    static CATCHING: Cell<bool> = const { Cell::new(false) };
}

/// True on a thread of the tessellation pool, and on any thread while it tessellates a face
/// under `catch_unwind` (the pool-less fallback): a panic there becomes the face's
/// bad-input error.
pub(crate) fn inside_caught_tessellation() -> bool {
    CATCHING.with(Cell::get)
        || std::thread::current()
            .name()
            .is_some_and(|n| n.starts_with(POOL_THREAD_PREFIX))
}

/// A tessellated face: vertices (file units) and triangles.
struct FaceMesh {
    vertices: Vec<Point3<f64>>,
    triangles: Vec<[u32; 3]>,
}

/// Converts every face of a solid (one-face shells).
pub(crate) fn faces(table: &Table, g: &Graph, solid: &Solid) -> Result<Vec<Face>> {
    let mut out = Vec::new();
    for &(shell_id, sense) in &solid.shells {
        let shell = table.shell.get(&shell_id).ok_or_else(|| {
            g.error(shell_id, "this shell could not be read")
                .with_hint("the solid's shell must be a CLOSED_SHELL or OPEN_SHELL of faces")
        })?;
        for ph in &shell.cfs_faces {
            let PlaceHolder::Ref(Name::Entity(fid)) = ph else {
                return Err(g.error(shell_id, "a face written inline is not supported"));
            };
            let fid = *fid;
            let one = ShellHolder {
                label: String::new(),
                cfs_faces: vec![ph.clone()],
            };
            let face_entity = advanced_face(g, fid);
            let cs = table.to_compressed_shell(&one).map_err(|e| {
                g.error(face_entity, format!("the face could not be converted: {e}"))
            })?;
            if cs.faces.len() != 1 {
                let surf = g
                    .records(face_entity)
                    .first()
                    .and_then(|r| super::graph::params(r).get(2))
                    .and_then(as_ref);
                return Err(g
                    .error(
                        face_entity,
                        match surf {
                            Some(s) => format!(
                                "its surface {} could not be read (unsupported or invalid)",
                                g.place(s)
                            ),
                            None => "its surface could not be read".to_string(),
                        },
                    )
                    .with_hint("repair or simplify the face in CAD and export again"));
            }
            let expected = loop_edges(g, face_entity);
            let got: usize = cs.faces[0].boundaries.iter().map(Vec::len).sum();
            if got != expected {
                return Err(g
                    .error(
                        face_entity,
                        format!(
                            "{} of its {expected} boundary edges could not be read",
                            expected.saturating_sub(got)
                        ),
                    )
                    .with_hint("repair the face's edges in CAD and export again"));
            }
            out.push(Face {
                id: face_entity,
                shell: cs,
                flip: !sense,
            });
        }
    }
    if out.is_empty() {
        return Err(g.error(solid.id, "the solid has no faces"));
    }
    Ok(out)
}

/// The ADVANCED_FACE behind a face reference (an ORIENTED_FACE names its element).
fn advanced_face(g: &Graph, fid: u64) -> u64 {
    match g.part(fid, "ORIENTED_FACE") {
        Some(p) => p.iter().filter_map(as_ref).next().unwrap_or(fid),
        None => fid,
    }
}

/// Number of oriented edges in the edge loops of a face.
fn loop_edges(g: &Graph, face: u64) -> usize {
    let bounds = g
        .records(face)
        .first()
        .and_then(|r| super::graph::params(r).get(1))
        .map(as_refs)
        .unwrap_or_default();
    bounds
        .into_iter()
        .filter_map(|b| {
            let p = g.records(b).first().map(super::graph::params)?;
            let lp = p.get(1).and_then(as_ref)?;
            let e = g.part(lp, "EDGE_LOOP")?;
            Some(e.get(1).map(as_refs).unwrap_or_default().len())
        })
        .sum()
}

/// Axis-aligned box of the B-rep vertices of the faces (file units).
pub(crate) fn vertex_box(faces: &[Face]) -> Option<(Point3<f64>, Point3<f64>)> {
    let pts: Vec<Point3<f64>> = faces
        .iter()
        .flat_map(|f| f.shell.vertices.iter().map(|p| Point3::new(p.x, p.y, p.z)))
        .collect();
    bbox(&pts)
}

pub(crate) fn bbox(pts: &[Point3<f64>]) -> Option<(Point3<f64>, Point3<f64>)> {
    let first = pts.first()?;
    let (mut lo, mut hi) = (*first, *first);
    for p in pts {
        lo = lo.inf(p);
        hi = hi.sup(p);
    }
    Some((lo, hi))
}

fn tessellate_face(g: &Graph, face: &Face, tol: f64, budget: &Budget) -> Result<FaceMesh> {
    let tol = tol.max(TRUCK_MIN_TOLERANCE);
    let shell = face.shell.clone();
    let (tx, rx) = mpsc::channel();
    let job = move || {
        let run = || {
            let mut m = shell.triangulation(tol);
            if m.faces[0].surface.is_none() {
                m = shell.robust_triangulation(tol);
            }
            m
        };
        let outer = CATCHING.with(|c| c.replace(true));
        let meshed = std::panic::catch_unwind(std::panic::AssertUnwindSafe(run));
        CATCHING.with(|c| c.set(outer));
        let meshed = meshed.map_err(|e| {
            e.downcast_ref::<String>()
                .cloned()
                .or_else(|| e.downcast_ref::<&str>().map(|s| s.to_string()))
                .unwrap_or_default()
        });
        // The receiver is gone when the face was abandoned at the deadline.
        let _ = tx.send(meshed);
    };
    match tessellation_pool() {
        Some(pool) => pool.spawn(job),
        None => job(),
    }
    let waited = rx.recv_timeout(budget.deadline.saturating_duration_since(Instant::now()));
    let Ok(meshed) = waited else {
        return Err(budget.over_time(g, &g.place(face.id)));
    };
    let meshed = meshed.map_err(|msg| {
        g.error(face.id, format!("tessellation failed ({msg})"))
            .with_hint("repair the face in CAD and export again")
    })?;
    let f = &meshed.faces[0];
    let Some(poly) = &f.surface else {
        return Err(g
            .error(
                face.id,
                "the face could not be tessellated: its boundary does not lie on its surface",
            )
            .with_hint("repair the face's trimming curves in CAD and export again"));
    };
    let vertices: Vec<Point3<f64>> = poly
        .positions()
        .iter()
        .map(|p| Point3::new(p.x, p.y, p.z))
        .collect();
    let flip = !f.orientation ^ face.flip;
    let triangles: Vec<[u32; 3]> = poly
        .faces()
        .triangle_iter()
        .map(|t| {
            let [a, b, c] = [t[0].pos as u32, t[1].pos as u32, t[2].pos as u32];
            if flip {
                [a, c, b]
            } else {
                [a, b, c]
            }
        })
        .collect();
    let boundary: Vec<Point3<f64>> = meshed
        .edges
        .iter()
        .flat_map(|e| e.curve.0.iter().map(|p| Point3::new(p.x, p.y, p.z)))
        .collect();
    let off = off_boundary(&vertices, &triangles, &boundary, MISTRIM_DISTANCE * tol);
    if off.0 >= MISTRIM_MIN_VERTICES && off.0 as f64 >= MISTRIM_FRACTION * off.1 as f64 {
        return Err(g
            .error(
                face.id,
                format!(
                    "mis-trimmed face: {} of the {} boundary vertices of its triangles lie off the face's own edges (the triangles leave the face's boundary)",
                    off.0, off.1
                ),
            )
            .with_hint("repair the face's trimming loops in CAD (or heal the model) and export again"));
    }
    Ok(FaceMesh {
        vertices,
        triangles,
    })
}

/// (vertices on the mesh boundary that are off the edge polylines, all mesh-boundary
/// vertices). Vertices are first welded in 3-D so that seams and poles, where the parameter
/// domain meets itself, are not boundaries.
fn off_boundary(
    vertices: &[Point3<f64>],
    triangles: &[[u32; 3]],
    boundary: &[Point3<f64>],
    dist: f64,
) -> (usize, usize) {
    let weld = dist * 1e-3;
    let key = |p: &Point3<f64>, cell: f64| -> [i64; 3] {
        [
            (p.x / cell).floor() as i64,
            (p.y / cell).floor() as i64,
            (p.z / cell).floor() as i64,
        ]
    };
    // Weld by rounding to a fine grid (neighbour cells checked).
    let mut grid: HashMap<[i64; 3], Vec<u32>> = HashMap::new();
    let mut remap = Vec::with_capacity(vertices.len());
    let mut reps: Vec<Point3<f64>> = Vec::new();
    for p in vertices {
        let k = key(p, weld);
        let mut found = None;
        'n: for dx in -1..=1 {
            for dy in -1..=1 {
                for dz in -1..=1 {
                    if let Some(l) = grid.get(&[k[0] + dx, k[1] + dy, k[2] + dz]) {
                        for &i in l {
                            if (reps[i as usize] - p).norm() <= weld {
                                found = Some(i);
                                break 'n;
                            }
                        }
                    }
                }
            }
        }
        let i = found.unwrap_or_else(|| {
            reps.push(*p);
            let i = (reps.len() - 1) as u32;
            grid.entry(k).or_default().push(i);
            i
        });
        remap.push(i);
    }
    let mut edges: HashMap<(u32, u32), u32> = HashMap::new();
    for t in triangles {
        for k in 0..3 {
            let (a, b) = (remap[t[k] as usize], remap[t[(k + 1) % 3] as usize]);
            if a != b {
                *edges.entry((a.min(b), a.max(b))).or_default() += 1;
            }
        }
    }
    let mut on_boundary: Vec<u32> = edges
        .iter()
        .filter(|(_, &n)| n == 1)
        .flat_map(|(&(a, b), _)| [a, b])
        .collect();
    on_boundary.sort_unstable();
    on_boundary.dedup();
    let mut bgrid: HashMap<[i64; 3], Vec<usize>> = HashMap::new();
    for (i, p) in boundary.iter().enumerate() {
        bgrid.entry(key(p, dist)).or_default().push(i);
    }
    let near = |p: &Point3<f64>| {
        let k = key(p, dist);
        for dx in -1..=1 {
            for dy in -1..=1 {
                for dz in -1..=1 {
                    if let Some(l) = bgrid.get(&[k[0] + dx, k[1] + dy, k[2] + dz]) {
                        if l.iter().any(|&i| (boundary[i] - p).norm() <= dist) {
                            return true;
                        }
                    }
                }
            }
        }
        false
    };
    let off = on_boundary
        .iter()
        .filter(|&&i| !near(&reps[i as usize]))
        .count();
    (off, on_boundary.len())
}

/// Tessellates every face at chord `tol` (file units) in parallel, checking the budgets.
/// Returns the solid's triangle soup (file units).
pub(crate) fn tessellate(
    g: &Graph,
    faces: &[Face],
    tol: f64,
    budget: &Budget,
    count: bool,
) -> Result<TriMesh> {
    let meshes: Vec<FaceMesh> = faces
        .par_iter()
        .map(|f| {
            budget.check_time(g, &g.place(f.id))?;
            let m = tessellate_face(g, f, tol, budget)?;
            if count {
                let total = budget
                    .triangles
                    .fetch_add(m.triangles.len(), Ordering::Relaxed)
                    + m.triangles.len();
                if total > budget.max_triangles {
                    return Err(over_triangles(g, total, budget.max_triangles));
                }
            }
            Ok(m)
        })
        .collect::<Result<_>>()?;
    let mut out = TriMesh {
        vertices: Vec::new(),
        triangles: Vec::new(),
    };
    for m in meshes {
        let base = out.vertices.len() as u32;
        out.vertices.extend(m.vertices);
        out.triangles.extend(
            m.triangles
                .iter()
                .map(|t| [t[0] + base, t[1] + base, t[2] + base]),
        );
    }
    Ok(out)
}

/// The error of a file over its triangle budget.
pub(crate) fn over_triangles(g: &Graph, n: usize, max: usize) -> Error {
    Error::input(
        &g.file,
        "",
        format!("over the triangle budget: the tessellation needs about {n} triangles, more than the budget of {max}"),
    )
    .with_hint("coarsen --step-tolerance, raise --step-max-triangles (in a job: the part's step_tolerance, step_max_triangles), or simplify the part in CAD")
}
