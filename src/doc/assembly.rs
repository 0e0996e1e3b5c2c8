//! The parts of a job loaded as one assembly: every part file read (URDF, meshes, planar
//! profiles extruded to prisms), posed in the assembly frame, with the bookkeeping the
//! planner needs (which bodies belong to which part, their masses and names).
//!
//! This is the file-reading end of `clampwise plan`; everything after it works on the
//! loaded [`JobAssembly`] and reads no files.

use std::path::Path;

use nalgebra::{Isometry3, Translation3, UnitQuaternion};

use super::job::{JobDoc, Pose};
use super::layout::{BodyInspection, PartInspection, ProfileInspection};
use crate::error::{Error, Result};
use crate::part::{Assembly, Body, GeometrySource, LoadOptions};
use crate::wrench::Space;

/// A job's parts as one assembly with its bookkeeping.
#[derive(Debug, Clone)]
pub struct JobAssembly {
    /// The bodies, in body order (contact `body` indices refer to it), in the assembly frame.
    pub assembly: Assembly,
    /// Per part: its body indices.
    pub part_bodies: Vec<Vec<usize>>,
    /// Per part: its pose in the assembly frame.
    pub part_poses: Vec<Isometry3<f64>>,
    /// Per body: mass in kg.
    pub masses: Vec<f64>,
    /// Per body: name (`part` for a one-body part, else `part/link`).
    pub names: Vec<String>,
    /// Per body: part index.
    pub owner: Vec<usize>,
    /// Per part: what was loaded from its file (the figures of `clampwise inspect`).
    pub inspections: Vec<PartInspection>,
}

impl JobAssembly {
    /// The first body of part `part` (the body a part-level load or contact refers to).
    pub fn first_body(&self, part: usize) -> Option<usize> {
        self.part_bodies.get(part).and_then(|v| v.first().copied())
    }
}

/// A job pose (`xyz` in job units, `rpy` in degrees) as an isometry in metres.
pub fn pose_of(p: Option<&Pose>, mpu: f64) -> Isometry3<f64> {
    match p {
        None => Isometry3::identity(),
        Some(p) => Isometry3::from_parts(
            Translation3::new(p.xyz[0] * mpu, p.xyz[1] * mpu, p.xyz[2] * mpu),
            UnitQuaternion::from_euler_angles(
                p.rpy[0].to_radians(),
                p.rpy[1].to_radians(),
                p.rpy[2].to_radians(),
            ),
        ),
    }
}

/// Loads every part of `job` (read from `file`; part paths are relative to its folder).
pub fn load_job_assembly(job: &JobDoc, file: &Path) -> Result<JobAssembly> {
    let dir = file.parent().unwrap_or(Path::new("."));
    let mpu = job.metres_per_unit();
    let mut out = JobAssembly {
        assembly: Assembly::default(),
        part_bodies: Vec::new(),
        part_poses: Vec::new(),
        masses: Vec::new(),
        names: Vec::new(),
        owner: Vec::new(),
        inspections: Vec::new(),
    };
    for (pi, spec) in job.parts.iter().enumerate() {
        let src = dir.join(&spec.source);
        let opts = LoadOptions {
            package_paths: spec
                .package_path
                .iter()
                .map(|(k, v)| (k.clone(), dir.join(v)))
                .collect(),
            // URDF lengths are metres by specification: no unit applies to them.
            units: (crate::part::load::extension(&src) != "urdf")
                .then(|| spec.units.unwrap_or(job.mechanics.units)),
            step: crate::part::StepOptions {
                tolerance: spec.step_tolerance.map(|t| t * mpu),
                max_triangles: spec
                    .step_max_triangles
                    .unwrap_or(crate::part::step::DEFAULT_MAX_TRIANGLES),
                time_limit: spec
                    .step_time_limit
                    .filter(|t| t.is_finite() && *t > 0.0)
                    .map_or(crate::part::step::DEFAULT_TIME_LIMIT, |t| {
                        std::time::Duration::from_secs_f64(
                            t.min(crate::limits::MAX_STEP_TIME_LIMIT_S),
                        )
                    }),
            },
            ..LoadOptions::default()
        };
        let (asm, inspection) = if job.space() == Space::Planar {
            let prof = crate::part::read_profile(&src, &opts)?;
            let p = &prof.polygon;
            // The planner's contact search grows with the outline's edges (and its memory
            // faster): past the bound it would run for minutes.
            let max = crate::limits::MAX_PLAN_PROFILE_VERTICES;
            if p.len() > max {
                return Err(Error::input(
                    &src,
                    "profile",
                    format!(
                        "the outline has {} vertices (arc segments flattened into chords); \
                         `plan` reads at most {max} (parts[{pi}] of {})",
                        p.len(),
                        file.display()
                    ),
                )
                .with_hint(
                    "simplify the outline in CAD (e.g. to a 0.05 mm chordal tolerance, fewer \
                     arc segments); the bounds are in formats/limits.md",
                ));
            }
            let inspection = PartInspection {
                kind: "profile".into(),
                units: prof.units.to_string(),
                bodies: Vec::new(),
                profile: Some(ProfileInspection {
                    vertices: p.vertices().iter().map(|v| [v.x, v.y]).collect(),
                    area: p.area(),
                    centroid: [p.centroid().x, p.centroid().y],
                    convex: p.is_convex(),
                }),
                warnings: prof.warnings.clone(),
            };
            let h = job
                .job
                .thickness
                .unwrap_or(super::job::DEFAULT_PLANAR_THICKNESS)
                * mpu;
            let mesh = crate::part::extrude::extrude(prof.polygon.vertices(), h);
            let mp = mesh.mass_properties();
            let cl = mesh.max_distance_from(&mp.center_of_mass);
            let asm = Assembly {
                bodies: vec![Body {
                    name: spec.id.clone(),
                    source: src.clone(),
                    mesh_files: Vec::new(),
                    geometry: GeometrySource::Profile,
                    mesh,
                    pose: Isometry3::identity(),
                    volume: mp.volume,
                    mass: None,
                    center_of_mass: mp.center_of_mass,
                    characteristic_length: cl,
                    watertight: true,
                    warnings: prof.warnings,
                    color: None,
                    components: Vec::new(),
                }],
                warnings: Vec::new(),
            };
            (asm, inspection)
        } else {
            let loaded = crate::part::load_with_info(&src, &opts)?;
            let kind = if crate::part::load::extension(&src) == "urdf" {
                "urdf"
            } else {
                "mesh"
            };
            let inspection = PartInspection {
                kind: kind.into(),
                units: loaded.input_units.to_string(),
                bodies: loaded.assembly.bodies.iter().map(inspect_body).collect(),
                profile: None,
                warnings: loaded.assembly.warnings.clone(),
            };
            (loaded.assembly, inspection)
        };
        let asm = if spec.rigid && asm.bodies.len() > 1 {
            fasten(spec.id.clone(), asm)
        } else {
            asm
        };
        out.inspections.push(inspection);
        let iso = pose_of(spec.pose.as_ref(), mpu);
        let total_volume: f64 = asm.bodies.iter().map(|b| b.volume.abs()).sum();
        let multi = asm.bodies.len() > 1;
        let mut idx = Vec::new();
        for mut b in asm.bodies {
            b.mesh = b.mesh.transformed(&iso);
            b.pose = iso * b.pose;
            b.center_of_mass = iso * b.center_of_mass;
            let mass = match spec.mass {
                Some(m) if total_volume > 0.0 => m * b.volume.abs() / total_volume,
                _ => b.mass.unwrap_or(job.mechanics.density * b.volume.abs()),
            };
            let name = if multi {
                format!("{}/{}", spec.id, b.name)
            } else {
                spec.id.clone()
            };
            idx.push(out.assembly.bodies.len());
            out.masses.push(mass);
            out.names.push(name);
            out.owner.push(pi);
            out.assembly.bodies.push(b);
        }
        out.assembly.warnings.extend(asm.warnings);
        out.part_bodies.push(idx);
        out.part_poses.push(iso);
    }
    if out.assembly.bodies.is_empty() {
        return Err(Error::input(file, "parts", "no bodies were loaded"));
    }
    Ok(out)
}

/// The bodies of a part fastened into one rigid body named `name`: the meshes side by
/// side (each closed, so volume and centre of mass add up), the mass when every body has
/// one, the colour of the largest body, the warnings of all.
fn fasten(name: String, asm: Assembly) -> Assembly {
    let meshes: Vec<crate::part::TriMesh> = asm.bodies.iter().map(|b| b.mesh.clone()).collect();
    let mesh = crate::part::TriMesh::merged(&meshes);
    let first = &asm.bodies[0];
    let mut files: Vec<std::path::PathBuf> = Vec::new();
    for f in asm.bodies.iter().flat_map(|b| b.mesh_files.iter()) {
        if !files.contains(f) {
            files.push(f.clone());
        }
    }
    let mut warnings: Vec<String> = asm
        .bodies
        .iter()
        .flat_map(|b| b.warnings.iter().map(|w| format!("{}: {w}", b.name)))
        .collect();
    warnings.push(format!(
        "{} bodies fastened into one rigid body (rigid = true): {}",
        asm.bodies.len(),
        asm.bodies
            .iter()
            .map(|b| b.name.as_str())
            .collect::<Vec<_>>()
            .join(", ")
    ));
    let color = asm
        .bodies
        .iter()
        .max_by(|a, b| a.volume.abs().total_cmp(&b.volume.abs()))
        .and_then(|b| b.color);
    let mass = asm.bodies.iter().map(|b| b.mass).sum::<Option<f64>>();
    let mut body = crate::part::load::make_body(
        name,
        first.source.clone(),
        files,
        first.geometry,
        mesh,
        Isometry3::identity(),
        asm.bodies.iter().all(|b| b.watertight),
        warnings,
    );
    body.mass = mass;
    body.color = color;
    body.components = asm
        .bodies
        .iter()
        .map(|b| crate::part::Component {
            name: b.name.clone(),
            triangles: b.mesh.triangles.len(),
            color: b.color,
        })
        .collect();
    Assembly {
        bodies: vec![body],
        warnings: asm.warnings,
    }
}

/// One loaded body as `clampwise inspect` reports it (in the part's own frame).
pub fn inspect_body(b: &Body) -> BodyInspection {
    BodyInspection {
        name: b.name.clone(),
        geometry: serde_json::to_value(b.geometry)
            .ok()
            .and_then(|v| v.as_str().map(str::to_string))
            .unwrap_or_default(),
        vertices: b.mesh.vertices.len(),
        faces: b.mesh.triangles.len(),
        volume: b.volume,
        center_of_mass: [b.center_of_mass.x, b.center_of_mass.y, b.center_of_mass.z],
        bbox: b
            .mesh
            .bounding_box()
            .map(|(lo, hi)| [[lo.x, lo.y, lo.z], [hi.x, hi.y, hi.z]]),
        characteristic_length: b.characteristic_length,
        watertight: b.watertight,
        mass: b.mass,
        color: b.color,
        warnings: b.warnings.clone(),
    }
}
