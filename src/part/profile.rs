//! Planar profiles: the polygon document (`clampwise.polygon/1`) and closed DXF polylines.
//!
//! The polygon document is JSON:
//! `{"format": "clampwise.polygon/1", "units": "mm", "vertices": [[x, y], ...]}`;
//! `units` is `mm`, `m` or `in` (millimetres when absent, with a warning). Vertices should be
//! counter-clockwise; clockwise input is reversed with a warning. Coordinates are converted
//! to metres.

use std::path::Path;

use nalgebra::Vector2;

use super::load::{extension, LoadOptions, DEFAULT_MESH_UNITS};
use super::polygon::{Polygon, PolygonError};
use super::units::LengthUnit;
use crate::{Error, Result};

/// The format tag of the polygon document.
pub const POLYGON_FORMAT: &str = "clampwise.polygon/1";

/// The polygon document as stored (before conversion to metres).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct PolygonDoc {
    /// Always `clampwise.polygon/1`.
    pub format: String,
    /// Unit of the coordinates: `mm`, `m` or `in`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub units: Option<String>,
    /// Vertices `[x, y]`, counter-clockwise.
    pub vertices: Vec<[f64; 2]>,
}

/// A loaded planar profile and what the loader noticed.
#[derive(Debug, Clone, PartialEq)]
pub struct Profile {
    /// The polygon, counter-clockwise, metres.
    pub polygon: Polygon,
    /// The unit of the file's coordinates.
    pub units: LengthUnit,
    /// Things the user should know (default unit, reversed orientation, ignored entities).
    pub warnings: Vec<String>,
}

/// Loads a planar profile (polygon JSON or DXF) in metres.
pub fn load_profile(path: &Path) -> Result<Polygon> {
    read_profile(path, &LoadOptions::default()).map(|p| p.polygon)
}

/// Loads a planar profile with options (a units override) and returns the warnings too.
pub fn read_profile(path: &Path, options: &LoadOptions) -> Result<Profile> {
    match extension(path).as_str() {
        "json" => read_polygon_json(path, options),
        "dxf" => super::dxf::read_dxf_profile(path, options),
        other => Err(
            Error::input(path, "", format!("unknown profile file type `.{other}`"))
                .with_hint("planar profiles are polygon JSON (.json) or DXF (.dxf) files"),
        ),
    }
}

/// Builds a polygon from file coordinates times `scale`, mapping polygon errors to input
/// errors at `place` (vertex indices are those of `raw`).
pub(crate) fn polygon_from(
    path: &Path,
    place: &str,
    raw: &[Vector2<f64>],
    scale: f64,
    warnings: &mut Vec<String>,
) -> Result<Polygon> {
    let max = crate::limits::MAX_ABS_COORDINATE;
    if let Some(i) = raw.iter().position(|v| v.x.abs() > max || v.y.abs() > max) {
        return Err(Error::input(
            path,
            format!("{place}: vertex {i}"),
            format!(
                "coordinates ({}, {}) exceed the bound {max:e} in magnitude",
                crate::limits::num(raw[i].x),
                crate::limits::num(raw[i].y)
            ),
        )
        .with_hint("the bounds and their reasons are in formats/limits.md"));
    }
    let pts: Vec<Vector2<f64>> = raw.iter().map(|v| v * scale).collect();
    match Polygon::with_orientation(pts) {
        Ok((p, reversed)) => {
            if reversed {
                warnings.push("vertices were clockwise: reversed to counter-clockwise".into());
            }
            Ok(p)
        }
        Err(e) => {
            let (place, hint) = match &e {
                PolygonError::SelfIntersecting { a, b } => (
                    format!("{place}: edges {a} (vertices {a}-{}) and {b} (vertices {b}-{})", a + 1, b + 1),
                    "the outline must be a simple polygon: remove the crossing or split it into separate parts",
                ),
                PolygonError::NotFinite { index } => (
                    format!("{place}: vertex {index}"),
                    "every coordinate must be a finite number",
                ),
                PolygonError::TooManyVertices(_) | PolygonError::TooDense(_) => (
                    place.to_string(),
                    "simplify the profile (e.g. to 0.01 mm chordal tolerance)",
                ),
                _ => (place.to_string(), "give at least three distinct vertices enclosing an area"),
            };
            Err(Error::input(path, place, e.to_string()).with_hint(hint))
        }
    }
}

/// Converts a units string of a profile document.
pub(crate) fn parse_units(path: &Path, place: &str, s: &str) -> Result<LengthUnit> {
    s.parse::<LengthUnit>()
        .map_err(|m| Error::input(path, place, m).with_hint("use \"mm\", \"m\" or \"in\""))
}

fn read_polygon_json(path: &Path, options: &LoadOptions) -> Result<Profile> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    let value: serde_json::Value = serde_json::from_str(&text).map_err(|e| {
        Error::input(
            path,
            format!("line {}, column {}", e.line(), e.column()),
            format!("not valid JSON: {e}"),
        )
    })?;
    match value.get("format").and_then(|f| f.as_str()) {
        Some(POLYGON_FORMAT) => {}
        Some(other) => {
            return Err(Error::input(
                path,
                "format",
                format!("unknown format `{other}`: this build reads {POLYGON_FORMAT}"),
            ))
        }
        None => {
            return Err(Error::input(
                path,
                "format",
                format!("missing \"format\": expected \"{POLYGON_FORMAT}\""),
            ))
        }
    }
    let doc: PolygonDoc = serde_json::from_value(value)
        .map_err(|e| Error::input(path, "", format!("not a polygon document: {e}")))?;
    polygon_doc_to_profile(path, &doc, options)
}

/// Converts a polygon document (as read from `path`) to a profile in metres.
pub fn polygon_doc_to_profile(
    path: &Path,
    doc: &PolygonDoc,
    options: &LoadOptions,
) -> Result<Profile> {
    let mut warnings = Vec::new();
    let units = match (&options.units, &doc.units) {
        (Some(u), _) => *u,
        (None, Some(s)) => parse_units(path, "units", s)?,
        (None, None) => {
            warnings.push(format!(
                "no \"units\": coordinates read as {DEFAULT_MESH_UNITS}"
            ));
            DEFAULT_MESH_UNITS
        }
    };
    let raw: Vec<Vector2<f64>> = doc
        .vertices
        .iter()
        .map(|v| Vector2::new(v[0], v[1]))
        .collect();
    let polygon = polygon_from(path, "vertices", &raw, units.metres(), &mut warnings)?;
    Ok(Profile {
        polygon,
        units,
        warnings,
    })
}

/// A planar profile from a polygon file, or the cross-section of a mesh/URDF part at height
/// `z` (metres, in the part's frame; the middle of its height when `None`). For a section
/// with several outer loops the one of largest area is returned.
pub fn load_profile_or_section(path: &Path, z: Option<f64>) -> Result<Polygon> {
    load_profile_or_section_with(path, z, &super::StepOptions::default())
}

/// [`load_profile_or_section`] with the STEP tessellation options and budgets `step`.
pub fn load_profile_or_section_with(
    path: &Path,
    z: Option<f64>,
    step: &super::StepOptions,
) -> Result<Polygon> {
    match extension(path).as_str() {
        "json" | "dxf" => load_profile(path),
        _ => {
            let options = LoadOptions {
                allow_open: false,
                step: step.clone(),
                ..LoadOptions::default()
            };
            let assembly = super::load::load(path, &options)?;
            let meshes: Vec<super::mesh::TriMesh> =
                assembly.bodies.iter().map(|b| b.mesh.clone()).collect();
            let mesh = super::mesh::TriMesh::merged(&meshes);
            let (lo, hi) = mesh
                .bounding_box()
                .ok_or_else(|| Error::input(path, "", "the part has no geometry"))?;
            let z = z.unwrap_or(0.5 * (lo.z + hi.z));
            mesh.cross_section(z)
                .into_iter()
                .max_by(|a, b| a.area().total_cmp(&b.area()))
                .ok_or_else(|| {
                    Error::input(
                        path,
                        format!("z = {z} m"),
                        format!(
                            "the plane z = {z} m does not cut the part (it spans z = {} .. {} m)",
                            lo.z, hi.z
                        ),
                    )
                })
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn polygon_json_is_read_in_metres() {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("p.json");
        std::fs::write(
            &p,
            r#"{"format":"clampwise.polygon/1","units":"mm","vertices":[[0,0],[0,10],[20,10],[20,0]]}"#,
        )
        .unwrap();
        let prof = read_profile(&p, &LoadOptions::default()).unwrap();
        assert!((prof.polygon.area() - 2e-4).abs() < 1e-15);
        assert_eq!(prof.warnings.len(), 1, "{:?}", prof.warnings); // reversed
    }

    #[test]
    fn bracket_sections_through_base_pocket_and_wall() {
        let stl = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/bracket/bracket.stl");
        // z = 5 mm: the whole 80 x 50 base.
        let p = load_profile_or_section(&stl, Some(0.005)).unwrap();
        assert_eq!(p.len(), 4);
        assert!((p.area() - 0.080 * 0.050).abs() < 1e-12);
        // z = 8 mm: the base up to the step (65 x 50), with the pocket as a hole.
        let a = crate::part::load(&stl, &LoadOptions::default()).unwrap();
        let s = a.bodies[0].mesh.section(0.008);
        assert_eq!((s.outer().len(), s.holes().len()), (1, 1));
        assert!((s.outer()[0].area() - 0.065 * 0.050).abs() < 1e-12);
        assert!((s.holes()[0].area() - 0.025 * 0.020).abs() < 1e-12);
        // z = 37 mm: the wall, cut by its window into two 12 x 18 strips.
        let s = a.bodies[0].mesh.section(0.037);
        assert_eq!(s.outer().len(), 2);
        for o in &s.outer() {
            assert!((o.area() - 0.012 * 0.018).abs() < 1e-12);
        }
        // Default height: the middle (30 mm), the full wall section 12 x 50.
        let m = load_profile_or_section(&stl, None).unwrap();
        assert!((m.area() - 0.012 * 0.050).abs() < 1e-12);
    }

    #[test]
    fn unknown_version_names_the_known_one() {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("p.json");
        std::fs::write(&p, r#"{"format":"clampwise.polygon/9","vertices":[]}"#).unwrap();
        let e = load_profile(&p).unwrap_err().to_string();
        assert!(e.contains("clampwise.polygon/1"), "{e}");
    }
}
