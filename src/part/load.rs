//! Loading part files: the entry point [`load`] dispatches on the file extension.
//!
//! - `.urdf`: every link with geometry becomes a body (see [`super::urdf`]); lengths are
//!   metres, as URDF specifies.
//! - `.step`, `.stp`: one body per placed solid instance of a STEP part or assembly, in
//!   the units the file declares (see [`super::step`]).
//! - `.stl`, `.obj`: one body. Bare mesh files carry no unit, so their unit is
//!   [`LoadOptions::units`], **millimetres by default** (what CAD exports); `inspect` states
//!   the unit used.
//!
//! Everything is converted to metres. Meshes go through [`super::check::repair`]; a mesh
//! that is not watertight is an error unless [`LoadOptions::allow_open`] is set (then it
//! loads with `watertight = false` and a warning, because its volume and centre of mass are
//! unreliable).

use std::path::{Path, PathBuf};

use nalgebra::Isometry3;

use super::body::{Assembly, Body, GeometrySource};
use super::check;
use super::mesh::TriMesh;
use super::meshio;
use super::primitive::Tessellation;
use super::resolve::SearchEnv;
use super::step::{StepInfo, StepOptions};
use super::units::LengthUnit;
use crate::limits::MAX_MESH_TRIANGLES;
use crate::{Error, Result};

/// How to load a part file.
#[derive(Debug, Clone, Default)]
pub struct LoadOptions {
    /// `package://NAME` roots given by the user (`--package-path NAME=DIR`), searched first.
    pub package_paths: Vec<(String, PathBuf)>,
    /// The unit of bare STL/OBJ/profile coordinates; `None` means the file's own declaration
    /// or, when it has none, millimetres. URDF is always metres.
    pub units: Option<LengthUnit>,
    /// Resolution of tessellated primitives.
    pub tessellation: Tessellation,
    /// Accept meshes that are not watertight (with a warning) instead of failing.
    pub allow_open: bool,
    /// `ROS_PACKAGE_PATH` / `AMENT_PREFIX_PATH`; `None` reads the process environment.
    pub env: Option<SearchEnv>,
    /// Tessellation tolerance and budgets of STEP files.
    pub step: StepOptions,
}

/// The default unit of bare mesh files (STL, OBJ) and of profiles that declare none.
pub const DEFAULT_MESH_UNITS: LengthUnit = LengthUnit::Millimetre;

/// What was loaded and how.
#[derive(Debug, Clone)]
pub struct Loaded {
    /// The bodies.
    pub assembly: Assembly,
    /// The unit of the input's coordinates (converted to metres).
    pub input_units: LengthUnit,
    /// Was `input_units` a default rather than declared or given?
    pub units_defaulted: bool,
    /// Tessellation of primitives.
    pub tessellation: Tessellation,
    /// What a STEP file held beside its bodies (product tree, units, tolerances).
    pub step: Option<StepInfo>,
}

/// Loads a part file (STEP, URDF, STL, OBJ) as an assembly of bodies in metres.
pub fn load(path: &Path, options: &LoadOptions) -> Result<Assembly> {
    load_with_info(path, options).map(|l| l.assembly)
}

/// Like [`load`], and says which unit and tessellation were used.
pub fn load_with_info(path: &Path, options: &LoadOptions) -> Result<Loaded> {
    match extension(path).as_str() {
        "urdf" => super::urdf::load_urdf(path, options),
        "stl" | "obj" => load_mesh_file(path, options),
        "step" | "stp" => load_step_file(path, options),
        other => Err(
            Error::input(path, "", format!("unknown part file type `.{other}`")).with_hint(
                "parts are .step, .stp, .urdf, .stl or .obj files; planar profiles are .json or .dxf",
            ),
        ),
    }
}

#[cfg(feature = "step")]
fn load_step_file(path: &Path, options: &LoadOptions) -> Result<Loaded> {
    if !path.is_file() {
        return Err(Error::input(path, "", "STEP file not found"));
    }
    super::step::load_step(path, options)
}

#[cfg(not(feature = "step"))]
fn load_step_file(path: &Path, _options: &LoadOptions) -> Result<Loaded> {
    Err(
        Error::input(path, "", "this clampwise was built without STEP support").with_hint(
            "build with the default features (the `step` feature), or convert the part to STL",
        ),
    )
}

/// File extensions (lower case) of STEP part files.
pub const STEP_EXTENSIONS: &[&str] = &["step", "stp"];

/// The lower-case extension of `path` (empty when it has none).
pub fn extension(path: &Path) -> String {
    path.extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default()
}

/// Reads a mesh file (STL or OBJ) as stored (file units, no checks).
pub fn read_mesh_file(path: &Path) -> Result<TriMesh> {
    if !path.is_file() {
        return Err(Error::input(path, "", "mesh file not found"));
    }
    let mesh = match extension(path).as_str() {
        "stl" => meshio::read_stl(path)?,
        "obj" => meshio::read_obj(path)?,
        other => {
            return Err(
                Error::input(path, "", format!("unsupported mesh format `.{other}`"))
                    .with_hint("convert the mesh to STL or OBJ"),
            )
        }
    };
    check_triangle_count(path, mesh.triangles.len())?;
    Ok(mesh)
}

/// Fails when a mesh has more than [`MAX_MESH_TRIANGLES`] triangles.
pub fn check_triangle_count(path: &Path, n: usize) -> Result<()> {
    if n > MAX_MESH_TRIANGLES {
        return Err(Error::input(
            path,
            "",
            format!("the mesh has {n} triangles; at most {MAX_MESH_TRIANGLES} are read (bound of formats/limits.md)"),
        )
        .with_hint("decimate the mesh (e.g. to 0.05 mm chordal tolerance) before loading it"));
    }
    Ok(())
}

/// How the lengths of a part file are read, for messages: URDF in metres, STEP in its
/// declared unit, bare meshes in millimetres unless told, profiles in their declared unit.
pub fn assumed_units_note(path: &Path) -> String {
    match extension(path).as_str() {
        "urdf" => "metres (URDF)".into(),
        "step" | "stp" => "the unit the STEP file declares".into(),
        "stl" | "obj" => format!(
            "{} (assumed: bare mesh files carry no unit)",
            DEFAULT_MESH_UNITS
        ),
        _ => format!("its declared unit ({DEFAULT_MESH_UNITS} when it declares none)"),
    }
}

/// Builds a body from a checked mesh (mass properties from the mesh).
#[allow(clippy::too_many_arguments)]
pub(crate) fn make_body(
    name: String,
    source: PathBuf,
    mesh_files: Vec<PathBuf>,
    geometry: GeometrySource,
    mesh: TriMesh,
    pose: Isometry3<f64>,
    watertight: bool,
    warnings: Vec<String>,
) -> Body {
    let mp = mesh.mass_properties();
    let volume = mp.volume;
    let center_of_mass = mp.center_of_mass;
    let characteristic_length = mesh.max_distance_from(&center_of_mass);
    let watertight = watertight && !mesh.triangles.is_empty();
    Body {
        name,
        source,
        mesh_files,
        geometry,
        mesh,
        pose,
        volume,
        mass: None,
        center_of_mass,
        characteristic_length,
        watertight,
        warnings,
        color: None,
        components: Vec::new(),
    }
}

/// The hint given when a mesh is open.
/// A closed mesh whose volume is below this share of its bounding box's diagonal cubed is
/// flat (faces back to back), not a solid.
const FLAT_VOLUME_SHARE: f64 = 1e-12;

pub(crate) const OPEN_HINT: &str = "repair the mesh (close its holes) in CAD, or pass --allow-open to load it anyway (its volume and centre of mass are then unreliable)";

fn load_mesh_file(path: &Path, options: &LoadOptions) -> Result<Loaded> {
    let units = options.units.unwrap_or(DEFAULT_MESH_UNITS);
    let raw = read_mesh_file(path)?;
    let s = units.metres();
    let scaled = TriMesh {
        vertices: raw.vertices.iter().map(|p| p * s).collect(),
        triangles: raw.triangles,
    };
    let (mesh, report) = check::repair(&scaled);
    if mesh.triangles.is_empty() {
        return Err(Error::input(
            path,
            "",
            "every triangle is degenerate: the mesh has no area",
        ));
    }
    if !report.watertight && !options.allow_open {
        return Err(Error::input(
            path,
            "",
            format!(
                "mesh is not watertight: {} edge{} not shared by exactly two triangles{}",
                report.bad_edges,
                if report.bad_edges == 1 {
                    " is"
                } else {
                    "s are"
                },
                if report.orientation_conflicts > 0 {
                    format!(
                        ", {} edges cannot be oriented",
                        report.orientation_conflicts
                    )
                } else {
                    String::new()
                }
            ),
        )
        .with_hint(OPEN_HINT));
    }
    if report.watertight {
        // A closed surface with no inside (two faces back to back) is no solid: no resting
        // face, no mass properties.
        let size = mesh.bounding_box().map_or(0.0, |(lo, hi)| (hi - lo).norm());
        let volume = mesh.mass_properties().volume;
        if volume.is_nan() || volume.abs() <= FLAT_VOLUME_SHARE * size.powi(3) {
            return Err(Error::input(
                path,
                "",
                format!(
                    "the closed mesh encloses no volume (its bounding box is {} m across): it is flat, not a solid",
                    crate::limits::num(size)
                ),
            )
            .with_hint("export the part as a solid (a closed surface around its material)"));
        }
    }
    let name = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "part".into());
    let body = make_body(
        name,
        path.to_path_buf(),
        vec![path.to_path_buf()],
        GeometrySource::Mesh,
        mesh,
        Isometry3::identity(),
        report.watertight,
        report.warnings(),
    );
    let mut assembly = Assembly::default();
    if options.units.is_none() {
        assembly.warnings.push(format!(
            "{} has no unit of its own: read as {} (pass --units mm|m|in to change)",
            path.display(),
            units
        ));
    }
    assembly.bodies.push(body);
    Ok(Loaded {
        assembly,
        input_units: units,
        units_defaulted: options.units.is_none(),
        tessellation: options.tessellation,
        step: None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn units_parse_and_convert() {
        assert_eq!("in".parse::<LengthUnit>().unwrap().metres(), 0.0254);
        assert_eq!("mm".parse::<LengthUnit>().unwrap(), LengthUnit::Millimetre);
        assert!("ft".parse::<LengthUnit>().is_err());
    }
}
