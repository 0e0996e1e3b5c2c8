//! STEP parts and assemblies (ISO 10303-21, AP203 / AP214 / AP242) as bodies in metres.
//!
//! `ruststep` parses the file, `truck-stepio` builds each face's B-rep, `truck-meshalgo`
//! tessellates it; the assembly structure, the instance names and the units are resolved
//! from the parse tree here (truck gives bare shells). One body per *placed instance* of a
//! solid, named by its instance path (`l-bracket-assembly_1/nut_3`; the product name for a
//! part that is not in an assembly), at its pose; a solid placed several times is
//! tessellated once. Several unassembled solids give several bodies at their own positions.
//!
//! **Chord tolerance** of a body (the largest distance between the mesh and the exact
//! surface): [`StepOptions::tolerance`] when given, else min([`CHORD_TOLERANCE_MAX`],
//! [`CHORD_TOLERANCE_RELATIVE`] × the body's bounding-box diagonal); never below
//! [`CHORD_TOLERANCE_MIN`]. A body whose mesh is not closed is tessellated again at ½ and ¼
//! of it, then fails unless [`super::LoadOptions::allow_open`].
//!
//! **Budgets** per file: [`StepOptions::max_triangles`] (estimated from a coarse pass before
//! the fine one, then counted) and [`StepOptions::time_limit`]; over either is an input
//! error (exit 2) within seconds, not an out-of-memory kill.
//!
//! **Colours**: each body gets one colour from the file's presentation styles when it has
//! any (the solid's style, else its shell's, else the colour most of its faces carry:
//! per-face colours are reduced to that one), carried to `layout.json`, the USD scene and
//! the report.
//!
//! Units: STEP files declare their own length unit per representation context; the
//! `units` load option (for bare meshes) does not apply to them.

use std::time::Duration;

/// Largest default chord tolerance: 0.05 mm.
pub const CHORD_TOLERANCE_MAX: f64 = 0.05e-3;
/// Default chord tolerance relative to the body's bounding-box diagonal.
pub const CHORD_TOLERANCE_RELATIVE: f64 = 1e-3;
/// Smallest chord tolerance, also for a given one: 0.001 mm.
pub const CHORD_TOLERANCE_MIN: f64 = 1e-6;
/// Default triangle budget per file (all bodies, every instance counted).
pub const DEFAULT_MAX_TRIANGLES: usize = 4_000_000;
/// Default time budget per file.
pub const DEFAULT_TIME_LIMIT: Duration = Duration::from_secs(60);
/// Each retry of an open body divides the chord tolerance by this, [`OPEN_RETRIES`] times.
pub const RETRY_DIVISOR: f64 = 2.0;
/// Retries of a body whose mesh is not closed.
pub const OPEN_RETRIES: usize = 2;

/// True when a panic on the current thread is one the STEP loader catches by design: every
/// face is tessellated under `catch_unwind` (on the tessellation pool's threads, or on the
/// caller's when the pool could not start), which turns a panic inside truck into a
/// bad-input error naming the face — the `step` fuzz target found truck's tessellator
/// indexing past malformed face boundaries and truck-geometry's B-spline code underflowing
/// a degree on a knot vector too short for it. A panic hook can stay silent on these (the
/// error that follows says what happened); every other panic is a bug and must print.
pub fn is_caught_tessellation_panic() -> bool {
    mesh::inside_caught_tessellation()
}

/// How STEP files are tessellated.
#[derive(Debug, Clone, PartialEq)]
pub struct StepOptions {
    /// Chord tolerance in metres; `None`: the rule in the module documentation.
    pub tolerance: Option<f64>,
    /// Triangle budget per file.
    pub max_triangles: usize,
    /// Time budget per file.
    pub time_limit: Duration,
}

impl Default for StepOptions {
    fn default() -> Self {
        StepOptions {
            tolerance: None,
            max_triangles: DEFAULT_MAX_TRIANGLES,
            time_limit: DEFAULT_TIME_LIMIT,
        }
    }
}

/// A length unit declared by a representation context of a STEP file.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct StepUnit {
    /// The unit as the file names it: `mm`, `cm`, `m`, `inch`, ...
    pub name: String,
    /// Metres per unit.
    pub metres: f64,
}

/// A node of a STEP file's product tree.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct ProductNode {
    /// The instance name (the product name for a root).
    pub name: String,
    /// The product name.
    pub product: String,
    /// Indices of the bodies this node places directly.
    pub bodies: Vec<usize>,
    /// Component instances.
    pub children: Vec<ProductNode>,
}

/// How one body of a STEP file was made.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct StepBody {
    /// The solid entity, e.g. `#35 MANIFOLD_SOLID_BREP`.
    pub solid: String,
    /// The product the solid belongs to.
    pub product: String,
    /// The chord tolerance used, metres.
    pub tolerance: f64,
    /// The body's colour (RGB, 0..1) from the file's presentation styles, when it has one
    /// (the solid's style, else its shell's, else the colour most of its faces carry).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub color: Option<[f64; 3]>,
}

/// What a STEP file held, beside its bodies.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct StepInfo {
    /// The `FILE_SCHEMA` name.
    pub schema: String,
    /// Every length unit of the representations used (converted to metres).
    pub units: Vec<StepUnit>,
    /// The product tree.
    pub products: Vec<ProductNode>,
    /// Distinct solids tessellated.
    pub solids: usize,
    /// Per body (same order as the assembly's bodies).
    pub bodies: Vec<StepBody>,
}

#[cfg(feature = "step")]
mod graph;
#[cfg(feature = "step")]
mod mesh;
#[cfg(feature = "step")]
mod style;
#[cfg(feature = "step")]
mod tree;

#[cfg(feature = "step")]
pub use graph::ACCEPTED_SCHEMAS;
#[cfg(feature = "step")]
pub use load_impl::load_step;

#[cfg(feature = "step")]
mod load_impl {
    use std::collections::BTreeMap;
    use std::path::Path;
    use std::sync::atomic::{AtomicUsize, Ordering};
    use std::time::Instant;

    use super::graph::Graph;
    use super::mesh::{self, Budget};
    use super::style::Styles;
    use super::tree::{Resolver, Solid};
    use super::*;
    use crate::part::body::{Assembly, GeometrySource};
    use crate::part::check;
    use crate::part::load::{make_body, LoadOptions, Loaded, OPEN_HINT};
    use crate::part::mesh::TriMesh;
    use crate::part::LengthUnit as Units;
    use crate::{Error, Result};

    struct Tessellated {
        mesh: TriMesh,
        tolerance: f64,
        watertight: bool,
        warnings: Vec<String>,
    }

    /// Loads a STEP file: one body per placed solid instance, in metres.
    pub fn load_step(path: &Path, options: &LoadOptions) -> Result<Loaded> {
        let started = Instant::now();
        let step = &options.step;
        let bytes = std::fs::read(path).map_err(|e| Error::Io {
            path: path.to_path_buf(),
            source: e,
        })?;
        let text = String::from_utf8_lossy(&bytes);
        let g = Graph::parse(path, &text)?;
        let structure = Resolver::new(&g).structure()?;
        let styles = Styles::read(&g);
        if structure.placed.is_empty() {
            return Err(Error::input(path, "", "the file holds no solid (no MANIFOLD_SOLID_BREP, BREP_WITH_VOIDS, FACETED_BREP, SHELL_BASED_SURFACE_MODEL or CLOSED_SHELL)")
                .with_hint("export the part as a solid (B-rep), not as wireframe or drawing"));
        }
        let mut table = truck_stepio::r#in::Table::default();
        for inst in g.instances() {
            // Entities truck cannot read are reported where a face needs them.
            let _ = table.push_instance(inst);
        }
        let budget = Budget {
            deadline: started + step.time_limit,
            started,
            max_triangles: step.max_triangles,
            triangles: AtomicUsize::new(0),
        };
        let mut cache: BTreeMap<u64, Tessellated> = BTreeMap::new();
        for p in &structure.placed {
            if let std::collections::btree_map::Entry::Vacant(e) = cache.entry(p.solid.id) {
                e.insert(tessellate_solid(&g, &table, &p.solid, options, &budget)?);
            }
        }
        let placed_triangles: usize = structure
            .placed
            .iter()
            .map(|p| cache[&p.solid.id].mesh.triangles.len())
            .sum();
        if placed_triangles > step.max_triangles {
            return Err(mesh::over_triangles(
                &g,
                placed_triangles,
                step.max_triangles,
            ));
        }
        let mut assembly = Assembly::default();
        assembly.warnings.extend(structure.warnings);
        assembly.warnings.extend(styles.warnings.iter().cloned());
        let mut bodies = Vec::new();
        let mut names: BTreeMap<String, usize> = BTreeMap::new();
        for p in &structure.placed {
            let t = &cache[&p.solid.id];
            let n = names.entry(p.name.clone()).or_insert(0);
            *n += 1;
            let name = if *n == 1 {
                p.name.clone()
            } else {
                format!("{}~{}", p.name, n)
            };
            let color = styles.of_solid(&g, &p.solid);
            let mut body = make_body(
                name,
                path.to_path_buf(),
                vec![path.to_path_buf()],
                GeometrySource::Mesh,
                t.mesh.transformed(&p.pose),
                p.pose,
                t.watertight,
                t.warnings.clone(),
            );
            body.color = color;
            assembly.bodies.push(body);
            bodies.push(StepBody {
                solid: format!("#{} {}", p.solid.id, g.type_name(p.solid.id)),
                product: p.product.clone(),
                tolerance: t.tolerance,
                color,
            });
        }
        let input_units = structure
            .units
            .first()
            .and_then(|u| {
                [Units::Millimetre, Units::Metre, Units::Inch]
                    .into_iter()
                    .find(|k| (k.metres() - u.metres).abs() <= 1e-12 * u.metres)
            })
            .unwrap_or(Units::Millimetre);
        if structure.units.len() > 1 {
            assembly.warnings.push(format!(
                "{}: representations use several length units ({}): each converted to metres",
                path.display(),
                structure
                    .units
                    .iter()
                    .map(|u| u.name.as_str())
                    .collect::<Vec<_>>()
                    .join(", ")
            ));
        }
        Ok(Loaded {
            assembly,
            input_units,
            units_defaulted: false,
            tessellation: options.tessellation,
            step: Some(StepInfo {
                schema: g.schema.clone(),
                units: structure.units,
                products: structure.roots,
                solids: cache.len(),
                bodies,
            }),
        })
    }

    fn chord_rule(step: &StepOptions, diag_m: f64) -> f64 {
        step.tolerance
            .unwrap_or_else(|| CHORD_TOLERANCE_MAX.min(CHORD_TOLERANCE_RELATIVE * diag_m))
            .max(CHORD_TOLERANCE_MIN)
    }

    fn tessellate_solid(
        g: &Graph,
        table: &truck_stepio::r#in::Table,
        solid: &Solid,
        options: &LoadOptions,
        budget: &Budget,
    ) -> Result<Tessellated> {
        let s = solid.metres;
        let faces = mesh::faces(table, g, solid)?;
        let vdiag = mesh::vertex_box(&faces)
            .map(|(lo, hi)| (hi - lo).norm())
            .filter(|d| *d > 0.0)
            .unwrap_or(1.0 / s * 0.01);
        // Coarse pass: the body's box for the tolerance rule, and the triangle estimate.
        let guess = chord_rule(&options.step, vdiag * s) / s;
        let coarse_tol = guess * mesh::COARSE_FACTOR;
        let coarse = mesh::tessellate(g, &faces, coarse_tol, budget, false)?;
        let diag_m = mesh::bbox(&coarse.vertices)
            .map(|(lo, hi)| (hi - lo).norm() * s)
            .unwrap_or(vdiag * s);
        let tol_m = chord_rule(&options.step, diag_m);
        let tol = tol_m / s;
        let estimate = (coarse.triangles.len() as f64 * (coarse_tol / tol).max(1.0)) as usize;
        let so_far = budget.triangles.load(Ordering::Relaxed);
        if so_far + estimate > budget.max_triangles {
            return Err(mesh::over_triangles(
                g,
                so_far + estimate,
                budget.max_triangles,
            ));
        }
        let mut tried = Vec::new();
        let mut t_m = tol_m;
        loop {
            let raw = mesh::tessellate(g, &faces, t_m / s, budget, true)?;
            let n_raw = raw.triangles.len();
            let metres = TriMesh {
                vertices: raw.vertices.iter().map(|p| p * s).collect(),
                triangles: raw.triangles,
            };
            if let Some(bad) = check::first_non_finite(&metres.vertices) {
                return Err(g.error(
                    solid.id,
                    format!("tessellation gave a non-finite vertex ({})", bad.vertex),
                ));
            }
            let welded = check::weld_mesh(&metres, 0.1 * t_m);
            let (mesh_m, report) = check::repair(&welded);
            tried.push(t_m);
            if report.watertight && !mesh_m.triangles.is_empty() {
                return Ok(Tessellated {
                    mesh: mesh_m,
                    tolerance: t_m,
                    watertight: true,
                    warnings: report.warnings(),
                });
            }
            if tried.len() > OPEN_RETRIES || t_m / RETRY_DIVISOR < CHORD_TOLERANCE_MIN {
                let at: Vec<String> = tried.iter().map(|t| format!("{:.4} mm", t * 1e3)).collect();
                let what = format!(
                    "the solid's mesh is not closed at chord tolerance {}: {} edges are not shared by exactly two triangles",
                    at.join(", "),
                    report.bad_edges
                );
                if !options.allow_open {
                    return Err(g.error(solid.id, what).with_hint(OPEN_HINT));
                }
                let mut warnings = report.warnings();
                warnings.push(format!("{}: {what}", g.place(solid.id)));
                return Ok(Tessellated {
                    mesh: mesh_m,
                    tolerance: t_m,
                    watertight: false,
                    warnings,
                });
            }
            budget.triangles.fetch_sub(n_raw, Ordering::Relaxed);
            t_m /= RETRY_DIVISOR;
        }
    }
}
