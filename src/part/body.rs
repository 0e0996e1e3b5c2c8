//! Rigid bodies and assemblies as loaded from part files.

use std::path::PathBuf;

use nalgebra::{Isometry3, Point3};

use super::mesh::TriMesh;

/// Which geometry of a URDF link was used (the report says so).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum GeometrySource {
    /// The link's `<collision>` geometry.
    Collision,
    /// The link's `<visual>` geometry (no collision geometry was given).
    Visual,
    /// A mesh file loaded directly (STL, OBJ).
    Mesh,
    /// A planar profile extruded for display.
    Profile,
}

/// One rigid body of an assembly, placed in the assembly frame (metres).
#[derive(Debug, Clone)]
pub struct Body {
    /// Link or part name.
    pub name: String,
    /// The file the body came from (URDF, STL, ...).
    pub source: PathBuf,
    /// The mesh files the geometry came from (empty for primitives).
    pub mesh_files: Vec<PathBuf>,
    /// Which geometry was used.
    pub geometry: GeometrySource,
    /// The body's surface in the assembly frame.
    pub mesh: TriMesh,
    /// Pose of the body's own frame in the assembly frame.
    pub pose: Isometry3<f64>,
    /// Volume of the mesh in m³.
    pub volume: f64,
    /// Mass in kg when known (from `<inertial>`), else `None` (uniform density assumed).
    pub mass: Option<f64>,
    /// Centre of mass in the assembly frame (from `<inertial>` when given, else the mesh).
    pub center_of_mass: Point3<f64>,
    /// Largest distance from the centre of mass to a vertex.
    pub characteristic_length: f64,
    /// Is the mesh closed (every edge shared by exactly two triangles)?
    pub watertight: bool,
    /// Things the user should know about this body.
    pub warnings: Vec<String>,
    /// Display colour (RGB, each in 0..1) given by the part file (STEP presentation
    /// styles), `None` when it gives none.
    pub color: Option<[f64; 3]>,
    /// The bodies fastened into this one (a job part with `rigid = true`), in mesh order;
    /// empty for a body loaded as it is.
    pub components: Vec<Component>,
}

/// One of the bodies fastened into a rigid body: the mesh holds the components'
/// triangles one after the other, in this order.
#[derive(Debug, Clone, PartialEq)]
pub struct Component {
    /// The body's name as loaded (a STEP instance path, a URDF link).
    pub name: String,
    /// Its number of triangles in the fastened mesh.
    pub triangles: usize,
    /// Its display colour, when the file gives one.
    pub color: Option<[f64; 3]>,
}

/// A set of rigid bodies placed together (one part is an assembly of one body).
#[derive(Debug, Clone, Default)]
pub struct Assembly {
    /// The bodies, in file order.
    pub bodies: Vec<Body>,
    /// Warnings that concern the whole file (e.g. a movable joint taken at zero).
    pub warnings: Vec<String>,
}
