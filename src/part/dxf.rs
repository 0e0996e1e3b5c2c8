//! A small reader for ASCII DXF: closed polylines as planar profiles.
//!
//! DXF is a list of (group code, value) line pairs. We read:
//! - the `HEADER` variable `$INSUNITS` (code 70): 1 = inches, 4 = millimetres, 6 = metres;
//!   0 or absent means unitless, read as millimetres with a warning (a units override wins);
//! - in `ENTITIES`: `LWPOLYLINE` (vertices from codes 10/20, bulge 42, closed when bit 1 of
//!   code 70 is set) and `POLYLINE` followed by `VERTEX` entities up to `SEQEND`.
//!
//! Bulges (arc segments) are flattened into chords at most [`ARC_STEP`] radians apart. An
//! open polyline whose last vertex equals its first counts as closed; other open
//! polylines, and other entities (LINE, ARC, ...), are ignored with a warning. When several
//! closed polylines are found, the one of largest area is the profile (the others are
//! holes or other parts; a warning says so). Binary DXF is not read.

use std::path::Path;

use nalgebra::Vector2;

use super::load::{LoadOptions, DEFAULT_MESH_UNITS};
use super::polygon::signed_area;
use super::profile::{polygon_from, Profile};
use super::units::LengthUnit;
use crate::{Error, Result};

/// Largest angle (radians) between consecutive points when an arc segment is flattened.
pub const ARC_STEP: f64 = std::f64::consts::PI / 18.0;

/// One group-code pair and the line of its code.
#[derive(Debug, Clone, PartialEq)]
pub struct Pair {
    /// The group code.
    pub code: i32,
    /// The value, trimmed.
    pub value: String,
    /// 1-based line of the code.
    pub line: usize,
}

/// Splits DXF text into group-code pairs.
pub fn parse_pairs(path: &Path, text: &str) -> Result<Vec<Pair>> {
    let lines: Vec<&str> = text.lines().collect();
    let mut pairs = Vec::with_capacity(lines.len() / 2);
    let mut i = 0;
    while i + 1 < lines.len() {
        let code_s = lines[i].trim();
        if code_s.is_empty() && i + 1 == lines.len() - 1 && lines[i + 1].trim().is_empty() {
            break;
        }
        let code = code_s.parse::<i32>().map_err(|_| {
            Error::input(
                path,
                format!("line {}", i + 1),
                format!("expected a DXF group code (an integer), found `{code_s}`"),
            )
            .with_hint("only ASCII DXF is read; save the drawing as ASCII DXF")
        })?;
        pairs.push(Pair {
            code,
            value: lines[i + 1].trim().to_string(),
            line: i + 1,
        });
        i += 2;
    }
    Ok(pairs)
}

/// A polyline found in the ENTITIES section.
#[derive(Debug, Clone, PartialEq)]
pub struct Polyline {
    /// `LWPOLYLINE` or `POLYLINE`.
    pub kind: &'static str,
    /// Line of the entity's start.
    pub line: usize,
    /// Closed flag (code 70 bit 1), or first vertex equal to last.
    pub closed: bool,
    /// Vertices and the bulge of the segment that starts at each.
    pub vertices: Vec<(Vector2<f64>, f64)>,
}

fn num(path: &Path, p: &Pair) -> Result<f64> {
    let v = p.value.parse::<f64>().map_err(|_| {
        Error::input(
            path,
            format!("line {}", p.line + 1),
            format!("group code {} needs a number, found `{}`", p.code, p.value),
        )
    })?;
    if !v.is_finite() {
        return Err(Error::input(
            path,
            format!("line {}", p.line + 1),
            format!("coordinate `{}` is not a finite number", p.value),
        ));
    }
    Ok(v)
}

fn int(path: &Path, p: &Pair) -> Result<i64> {
    p.value.parse::<i64>().map_err(|_| {
        Error::input(
            path,
            format!("line {}", p.line + 1),
            format!(
                "group code {} needs an integer, found `{}`",
                p.code, p.value
            ),
        )
    })
}

/// The `$INSUNITS` value and its line, when present.
pub fn insunits(path: &Path, pairs: &[Pair]) -> Result<Option<(i64, usize)>> {
    for (i, p) in pairs.iter().enumerate() {
        if p.code == 9 && p.value == "$INSUNITS" {
            if let Some(q) = pairs.get(i + 1).filter(|q| q.code == 70) {
                return Ok(Some((int(path, q)?, q.line)));
            }
        }
    }
    Ok(None)
}

/// Polylines of the ENTITIES section, and names of other entity kinds that were skipped.
pub fn polylines(path: &Path, pairs: &[Pair]) -> Result<(Vec<Polyline>, Vec<String>)> {
    let mut out = Vec::new();
    let mut skipped = Vec::new();
    // Find the ENTITIES section.
    let mut i = 0;
    let mut in_entities = false;
    while i < pairs.len() {
        let p = &pairs[i];
        if p.code == 0 && p.value == "SECTION" {
            in_entities = pairs
                .get(i + 1)
                .is_some_and(|q| q.code == 2 && q.value == "ENTITIES");
            i += 1;
            continue;
        }
        if p.code == 0 && p.value == "ENDSEC" {
            in_entities = false;
        }
        if !in_entities || p.code != 0 {
            i += 1;
            continue;
        }
        // An entity starts at i; its pairs run to the next code 0.
        let end = |from: usize| -> usize {
            (from + 1..pairs.len())
                .find(|&k| pairs[k].code == 0)
                .unwrap_or(pairs.len())
        };
        let e = end(i);
        match p.value.as_str() {
            "LWPOLYLINE" => {
                let mut pl = Polyline {
                    kind: "LWPOLYLINE",
                    line: p.line,
                    closed: false,
                    vertices: Vec::new(),
                };
                let mut pending_x: Option<f64> = None;
                for q in &pairs[i + 1..e] {
                    match q.code {
                        70 => pl.closed = int(path, q)? & 1 == 1,
                        10 => pending_x = Some(num(path, q)?),
                        20 => {
                            let x = pending_x.take().ok_or_else(|| {
                                Error::input(
                                    path,
                                    format!("line {}", q.line),
                                    "y coordinate (code 20) without an x (code 10)",
                                )
                            })?;
                            pl.vertices.push((Vector2::new(x, num(path, q)?), 0.0));
                        }
                        42 => {
                            if let Some(last) = pl.vertices.last_mut() {
                                last.1 = num(path, q)?;
                            }
                        }
                        _ => {}
                    }
                }
                out.push(pl);
                i = e;
            }
            "POLYLINE" => {
                let mut pl = Polyline {
                    kind: "POLYLINE",
                    line: p.line,
                    closed: false,
                    vertices: Vec::new(),
                };
                for q in &pairs[i + 1..e] {
                    if q.code == 70 {
                        pl.closed = int(path, q)? & 1 == 1;
                    }
                }
                let mut k = e;
                while k < pairs.len() && pairs[k].code == 0 && pairs[k].value == "VERTEX" {
                    let ve = end(k);
                    let (mut x, mut y, mut b) = (None, None, 0.0);
                    for q in &pairs[k + 1..ve] {
                        match q.code {
                            10 => x = Some(num(path, q)?),
                            20 => y = Some(num(path, q)?),
                            42 => b = num(path, q)?,
                            _ => {}
                        }
                    }
                    match (x, y) {
                        (Some(x), Some(y)) => pl.vertices.push((Vector2::new(x, y), b)),
                        _ => {
                            return Err(Error::input(
                                path,
                                format!("VERTEX at line {}", pairs[k].line),
                                "a vertex needs x (code 10) and y (code 20)",
                            ))
                        }
                    }
                    k = ve;
                }
                if k < pairs.len() && pairs[k].code == 0 && pairs[k].value == "SEQEND" {
                    k = end(k);
                } else {
                    return Err(Error::input(
                        path,
                        format!("POLYLINE at line {}", p.line),
                        "the vertex list does not end with SEQEND",
                    ));
                }
                out.push(pl);
                i = k;
            }
            "ENDSEC" => i += 1,
            other => {
                if !skipped.iter().any(|s| s == other) {
                    skipped.push(other.to_string());
                }
                i = e;
            }
        }
    }
    for pl in &mut out {
        if !pl.closed && pl.vertices.len() > 2 {
            let (a, b) = (pl.vertices[0].0, pl.vertices[pl.vertices.len() - 1].0);
            if a == b {
                pl.closed = true;
                pl.vertices.pop();
            }
        }
    }
    Ok((out, skipped))
}

/// The vertices of a closed polyline with its arc segments flattened.
pub fn flatten(pl: &Polyline) -> Vec<Vector2<f64>> {
    let n = pl.vertices.len();
    let mut pts = Vec::with_capacity(n);
    for i in 0..n {
        let (p1, bulge) = pl.vertices[i];
        pts.push(p1);
        let p2 = pl.vertices[(i + 1) % n].0;
        if bulge == 0.0 || p1 == p2 {
            continue;
        }
        let theta = 4.0 * bulge.atan();
        let c = p2 - p1;
        let d = c.norm();
        let u = c / d;
        let nrm = Vector2::new(-u.y, u.x);
        let center = (p1 + p2) / 2.0 + nrm * (d / 2.0) / (theta / 2.0).tan();
        let r = (p1 - center).norm();
        let a1 = (p1.y - center.y).atan2(p1.x - center.x);
        let steps = (theta.abs() / ARC_STEP - 1e-9).ceil().max(1.0) as usize;
        for k in 1..steps {
            let a = a1 + theta * k as f64 / steps as f64;
            pts.push(center + Vector2::new(a.cos(), a.sin()) * r);
        }
    }
    pts
}

/// Reads the profile of a DXF file.
pub(crate) fn read_dxf_profile(path: &Path, options: &LoadOptions) -> Result<Profile> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    let pairs = parse_pairs(path, &text)?;
    let mut warnings = Vec::new();
    let units = match (options.units, insunits(path, &pairs)?) {
        (Some(u), _) => u,
        (None, Some((1, _))) => LengthUnit::Inch,
        (None, Some((4, _))) => LengthUnit::Millimetre,
        (None, Some((6, _))) => LengthUnit::Metre,
        (None, None) | (None, Some((0, _))) => {
            warnings.push(format!(
                "the DXF declares no unit ($INSUNITS): coordinates read as {DEFAULT_MESH_UNITS}"
            ));
            DEFAULT_MESH_UNITS
        }
        (None, Some((v, line))) => return Err(Error::input(
            path,
            format!("line {line} ($INSUNITS)"),
            format!("unsupported drawing unit code {v}: this build reads 1 (in), 4 (mm), 6 (m)"),
        )
        .with_hint(
            "re-export the drawing in millimetres, metres or inches, or give the units explicitly",
        )),
    };
    let (pls, skipped) = polylines(path, &pairs)?;
    if !skipped.is_empty() {
        warnings.push(format!(
            "ignored entities: {} (only closed LWPOLYLINE/POLYLINE are read)",
            skipped.join(", ")
        ));
    }
    let open = pls.iter().filter(|p| !p.closed).count();
    if open > 0 {
        warnings.push(format!("ignored {open} open polyline(s)"));
    }
    let mut closed: Vec<(&Polyline, Vec<Vector2<f64>>)> = pls
        .iter()
        .filter(|p| p.closed)
        .map(|p| (p, flatten(p)))
        .collect();
    if closed.is_empty() {
        return Err(
            Error::input(path, "ENTITIES", "no closed polyline found").with_hint(
                "draw the outline as one closed LWPOLYLINE or POLYLINE (set its closed flag)",
            ),
        );
    }
    if closed
        .iter()
        .any(|(p, _)| p.vertices.iter().any(|v| v.1 != 0.0))
    {
        warnings.push(format!(
            "arc segments (bulges) flattened into chords at most {:.0}° apart",
            ARC_STEP.to_degrees()
        ));
    }
    closed.sort_by(|a, b| signed_area(&b.1).abs().total_cmp(&signed_area(&a.1).abs()));
    if closed.len() > 1 {
        warnings.push(format!(
            "{} closed polylines: the largest ({} at line {}) is the profile, the others (holes or other parts) are ignored",
            closed.len(),
            closed[0].0.kind,
            closed[0].0.line
        ));
    }
    let (pl, pts) = &closed[0];
    let place = format!("{} at line {}", pl.kind, pl.line);
    let polygon = polygon_from(path, &place, pts, units.metres(), &mut warnings)?;
    Ok(Profile {
        polygon,
        units,
        warnings,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dxf(body: &str, insunits: Option<i32>) -> String {
        let mut s = String::from("0\nSECTION\n2\nHEADER\n");
        if let Some(u) = insunits {
            s.push_str(&format!("9\n$INSUNITS\n70\n{u}\n"));
        }
        s.push_str("0\nENDSEC\n0\nSECTION\n2\nENTITIES\n");
        s.push_str(body);
        s.push_str("0\nENDSEC\n0\nEOF\n");
        s
    }

    fn lw(pts: &[(f64, f64)], closed: bool) -> String {
        let mut s = format!(
            "0\nLWPOLYLINE\n8\n0\n90\n{}\n70\n{}\n",
            pts.len(),
            if closed { 1 } else { 0 }
        );
        for (x, y) in pts {
            s.push_str(&format!("10\n{x}\n20\n{y}\n"));
        }
        s
    }

    fn read(text: &str) -> Result<Profile> {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("a.dxf");
        std::fs::write(&p, text).unwrap();
        read_dxf_profile(&p, &LoadOptions::default())
    }

    #[test]
    fn lwpolyline_in_mm() {
        let t = dxf(
            &lw(&[(0., 0.), (100., 0.), (100., 50.), (0., 50.)], true),
            Some(4),
        );
        let p = read(&t).unwrap();
        assert_eq!(p.units, LengthUnit::Millimetre);
        assert!((p.polygon.area() - 0.005).abs() < 1e-15);
        assert!(p.warnings.is_empty(), "{:?}", p.warnings);
    }

    #[test]
    fn polyline_vertex_seqend_in_inches() {
        let body = "0\nPOLYLINE\n8\n0\n66\n1\n70\n1\n0\nVERTEX\n10\n0\n20\n0\n0\nVERTEX\n10\n2\n20\n0\n0\nVERTEX\n10\n2\n20\n1\n0\nSEQEND\n";
        let p = read(&dxf(body, Some(1))).unwrap();
        assert_eq!(p.units, LengthUnit::Inch);
        assert!((p.polygon.area() - 0.0254 * 0.0254).abs() < 1e-15);
    }

    #[test]
    fn bulge_is_flattened_into_a_half_disc() {
        // (0,0) -> (2,0) with bulge 1 (a semicircle below the chord, clockwise... ) then back.
        let body = "0\nLWPOLYLINE\n90\n2\n70\n1\n10\n0\n20\n0\n42\n1\n10\n2\n20\n0\n42\n1\n";
        let p = read(&dxf(body, Some(6))).unwrap();
        // Two semicircles of radius 1: a full disc, flattened.
        let a = p.polygon.area();
        assert!(
            a < std::f64::consts::PI && a > 0.98 * std::f64::consts::PI,
            "{a}"
        );
        assert_eq!(p.polygon.len(), 36);
    }

    #[test]
    fn missing_units_warns_and_open_polylines_are_ignored() {
        let body =
            lw(&[(0., 0.), (1., 0.), (1., 1.)], false) + &lw(&[(0., 0.), (3., 0.), (0., 3.)], true);
        let p = read(&dxf(&body, None)).unwrap();
        assert_eq!(p.warnings.len(), 2, "{:?}", p.warnings);
        assert!((p.polygon.area() - 4.5e-6).abs() < 1e-15);
    }

    #[test]
    fn self_intersecting_names_the_entity_line() {
        let t = dxf(
            &lw(&[(0., 0.), (1., 1.), (1., 0.), (0., 1.)], true),
            Some(4),
        );
        let e = read(&t).unwrap_err().to_string();
        assert!(e.contains("LWPOLYLINE at line"), "{e}");
        assert!(e.contains("intersect"), "{e}");
    }

    #[test]
    fn no_closed_polyline_is_an_error() {
        let e = read(&dxf("0\nLINE\n10\n0\n20\n0\n11\n1\n21\n1\n", Some(4)))
            .unwrap_err()
            .to_string();
        assert!(e.contains("no closed polyline"), "{e}");
    }
}
