//! URDF files as assemblies of rigid bodies.
//!
//! - Every link with geometry becomes a [`Body`](crate::part::body::Body); links without
//!   geometry are skipped with a note. `<collision>` geometry is preferred, `<visual>` is
//!   the fallback, and the body says which ([`GeometrySource`]). Several geometries of one
//!   link are merged into one mesh (their volumes add; overlapping geometries are counted
//!   twice).
//! - Geometry kinds: mesh (STL or OBJ, with `scale`; mesh files are in metres as URDF
//!   specifies), box, cylinder, sphere and capsule (tessellated, see [`Tessellation`]).
//! - Poses: URDF `rpy` is fixed-axis roll–pitch–yaw, `R = Rz(yaw)·Ry(pitch)·Rx(roll)`. The
//!   root link (the one that is no joint's child) is the assembly frame; each joint's origin
//!   composes onto its parent's pose. Joints that are not `fixed` are taken at position 0
//!   with a warning naming the joint.
//! - Mass and centre of mass come from `<inertial>` when it gives a positive mass (the
//!   centre of mass is the link pose times the inertial origin); otherwise from the mesh
//!   (uniform density). When both exist and the mesh is watertight, centres of mass farther
//!   apart than [`COM_AGREEMENT`] × the characteristic length give a warning.

use std::collections::{HashMap, HashSet, VecDeque};
use std::path::{Path, PathBuf};

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};

use super::body::{Assembly, GeometrySource};
use super::check;
use super::load::{make_body, read_mesh_file, LoadOptions, Loaded, OPEN_HINT};
use super::mesh::TriMesh;
use super::primitive::{self, Tessellation};
use super::resolve::{resolve_uri, SearchEnv};
use super::units::LengthUnit;
use crate::limits::{MAX_ABS_COORDINATE, MAX_MASS_KG, MAX_URDF_LINKS, MAX_URDF_XML_DEPTH};
use crate::{Error, Result};

/// Relative disagreement (of the characteristic length) between the `<inertial>` centre of
/// mass and the mesh's centroid above which a warning is given.
pub const COM_AGREEMENT: f64 = 0.01;

/// The pose of a URDF `<origin xyz rpy>`.
pub fn pose_from_xyz_rpy(xyz: [f64; 3], rpy: [f64; 3]) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(xyz[0], xyz[1], xyz[2]),
        UnitQuaternion::from_euler_angles(rpy[0], rpy[1], rpy[2]),
    )
}

fn pose_of(p: &urdf_rs::Pose) -> Isometry3<f64> {
    pose_from_xyz_rpy(p.xyz.0, p.rpy.0)
}

/// The 1-based line of the first occurrence of `needle` in `text`.
fn line_of(text: &str, needle: &str) -> Option<usize> {
    text.find(needle)
        .map(|i| text[..i].bytes().filter(|&b| b == b'\n').count() + 1)
}

fn link_place(text: &str, link: &str, detail: Option<&str>) -> String {
    let mut s = format!("link \"{link}\"");
    let line = detail
        .and_then(|d| line_of(text, d))
        .or_else(|| line_of(text, &format!("name=\"{link}\"")));
    if let Some(l) = line {
        s.push_str(&format!(" (line {l})"));
    }
    s
}

/// The 1-based line of the first `xmlns:xmlns` followed by `=`, anywhere in the text: a
/// declaration of the reserved prefix `xmlns`, which Namespaces in XML 1.0 (§3, "it MUST
/// NOT be declared") forbids and on which the URDF reader's XML layer (RustyXML 0.3)
/// panics instead of failing (found twice by the `urdf` fuzz target). Comments are not
/// exempt: what the XML layer reads as a comment depends on its own lexing of malformed
/// text (the second crash hid the attribute behind an unclosed `<!--` that the reader did
/// not take for one), and no URDF needs the text.
fn reserved_prefix_declaration(text: &str) -> Option<usize> {
    let mut from = 0;
    while let Some(k) = text[from..].find("xmlns:xmlns") {
        let at = from + k;
        from = at + "xmlns:xmlns".len();
        if text[from..].trim_start().starts_with('=') {
            return Some(text[..at].bytes().filter(|&b| b == b'\n').count() + 1);
        }
    }
    None
}

/// Finds the first tag-nesting error of an XML text: `(line, description)`. Only used to
/// place the parser's error, which does not say where it happened.
pub fn xml_nesting_error(text: &str) -> Option<(usize, String)> {
    let b = text.as_bytes();
    let mut i = 0;
    let mut line = 1;
    let mut stack: Vec<(String, usize)> = Vec::new();
    let skip_to = |i: usize, pat: &str| text[i..].find(pat).map(|k| i + k + pat.len());
    while i < b.len() {
        if b[i] == b'\n' {
            line += 1;
            i += 1;
            continue;
        }
        if b[i] != b'<' {
            i += 1;
            continue;
        }
        let start_line = line;
        let end = if text[i..].starts_with("<!--") {
            skip_to(i, "-->")
        } else if text[i..].starts_with("<![CDATA[") {
            skip_to(i, "]]>")
        } else if text[i..].starts_with("<?") {
            skip_to(i, "?>")
        } else {
            // A tag: find its '>' outside quotes.
            let mut k = i + 1;
            let mut quote = None;
            while k < b.len() {
                match (quote, b[k]) {
                    (None, b'"') | (None, b'\'') => quote = Some(b[k]),
                    (Some(q), c) if c == q => quote = None,
                    (None, b'>') => break,
                    _ => {}
                }
                k += 1;
            }
            if k >= b.len() {
                None
            } else {
                let inner = &text[i + 1..k];
                if inner.starts_with('!') {
                    // DOCTYPE and similar: ignore.
                } else if let Some(name) = inner.strip_prefix('/') {
                    let name = name.trim();
                    match stack.pop() {
                        Some((open, _)) if open == name => {}
                        Some((open, at)) => {
                            return Some((
                                start_line,
                                format!(
                                "closing tag </{name}> does not match <{open}> opened at line {at}"
                            ),
                            ))
                        }
                        None => {
                            return Some((
                                start_line,
                                format!("closing tag </{name}> without an opening tag"),
                            ))
                        }
                    }
                } else if !inner.ends_with('/') {
                    let name: String = inner
                        .chars()
                        .take_while(|c| !c.is_whitespace() && *c != '/')
                        .collect();
                    stack.push((name, start_line));
                }
                Some(k + 1)
            }
        };
        match end {
            Some(e) => {
                line += text[i..e].bytes().filter(|&c| c == b'\n').count();
                i = e;
            }
            None => {
                return Some((
                    start_line,
                    "unterminated markup (a '<' without its '>')".into(),
                ))
            }
        }
    }
    stack
        .pop()
        .map(|(open, at)| (at, format!("<{open}> is never closed")))
}

/// The line of the first element nested deeper than `max` levels, when there is one.
/// Comments, CDATA, processing instructions and declarations do not count.
fn xml_too_deep(text: &str, max: usize) -> Option<usize> {
    let b = text.as_bytes();
    let (mut i, mut line, mut depth) = (0, 1, 0usize);
    while i < b.len() {
        match b[i] {
            b'\n' => line += 1,
            b'<' => {
                let rest = &text[i..];
                let close = if rest.starts_with("<!--") {
                    "-->"
                } else if rest.starts_with("<![CDATA[") {
                    "]]>"
                } else if rest.starts_with("<?") {
                    "?>"
                } else {
                    ">"
                };
                let Some(k) = rest.find(close) else {
                    return None; // unterminated: the parser reports it
                };
                let tag = &rest[..k];
                line += tag.bytes().filter(|&c| c == b'\n').count();
                if close == ">" && !tag.starts_with("<!") {
                    if tag.starts_with("</") {
                        depth = depth.saturating_sub(1);
                    } else if !tag.ends_with('/') {
                        depth += 1;
                        if depth > max {
                            return Some(line);
                        }
                    }
                }
                i += k + close.len();
                continue;
            }
            _ => {}
        }
        i += 1;
    }
    None
}

/// Checks every number of the kinematic tree and the inertials: finite, and lengths
/// within [`MAX_ABS_COORDINATE`] metres (geometry sizes are checked with the geometry).
fn check_numbers(path: &Path, text: &str, robot: &urdf_rs::Robot) -> Result<()> {
    let bad = |v: &[f64]| {
        v.iter()
            .any(|x| !x.is_finite() || x.abs() > MAX_ABS_COORDINATE)
    };
    let hint = "write finite numbers (metres, radians) of magnitude at most 1e9";
    for j in &robot.joints {
        let o = &j.origin;
        if bad(&o.xyz.0) || bad(&o.rpy.0) {
            return Err(Error::input(
                path,
                format!("joint \"{}\" <origin>", j.name),
                format!(
                    "xyz {:?} rpy {:?}: not finite numbers of magnitude at most 1e9",
                    o.xyz.0, o.rpy.0
                ),
            )
            .with_hint(hint));
        }
    }
    for l in &robot.links {
        let origins = l
            .collision
            .iter()
            .map(|c| (&c.origin, "<collision>"))
            .chain(l.visual.iter().map(|v| (&v.origin, "<visual>")))
            .chain(std::iter::once((&l.inertial.origin, "<inertial>")));
        for (o, what) in origins {
            if bad(&o.xyz.0) || bad(&o.rpy.0) {
                return Err(Error::input(
                    path,
                    link_place(text, &l.name, Some(&format!("{what} <origin>"))),
                    format!(
                        "xyz {:?} rpy {:?}: not finite numbers of magnitude at most 1e9",
                        o.xyz.0, o.rpy.0
                    ),
                )
                .with_hint(hint));
            }
        }
        let m = l.inertial.mass.value;
        if !(m.is_finite() && (0.0..=MAX_MASS_KG).contains(&m)) {
            return Err(Error::input(
                path,
                link_place(text, &l.name, Some("<mass>")),
                format!("mass {m}: not a finite number in [0, {MAX_MASS_KG:e}] kg"),
            )
            .with_hint(hint));
        }
    }
    Ok(())
}

/// Loads a URDF file.
pub(crate) fn load_urdf(path: &Path, options: &LoadOptions) -> Result<Loaded> {
    if let Some(u) = options.units {
        if u != LengthUnit::Metre {
            return Err(Error::input(
                path,
                "",
                format!("URDF lengths are metres by specification; units `{u}` cannot apply"),
            )
            .with_hint("drop the units option for URDF parts; scale meshes with <mesh scale=\"0.001 0.001 0.001\"/>"));
        }
    }
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    if let Some(line) = xml_too_deep(&text, MAX_URDF_XML_DEPTH) {
        return Err(Error::input(
            path,
            format!("line {line}"),
            format!("XML elements nest deeper than {MAX_URDF_XML_DEPTH} levels (bound of formats/limits.md)"),
        )
        .with_hint("a URDF nests <robot>, <link>, <collision>, <geometry>, <mesh>: links are siblings joined by <joint> elements"));
    }
    if let Some(line) = reserved_prefix_declaration(&text) {
        return Err(Error::input(
            path,
            format!("line {line}"),
            "malformed URDF: the attribute xmlns:xmlns declares the reserved prefix `xmlns`, which XML namespaces forbid",
        )
        .with_hint("delete the xmlns:xmlns declaration, in a comment too (a xacro namespace is declared as xmlns:xacro=\"http://www.ros.org/wiki/xacro\")"));
    }
    let robot = urdf_rs::read_from_string(&text).map_err(|e| {
        let (place, detail) = match xml_nesting_error(&text) {
            Some((line, what)) => (format!("line {line}"), format!("{what} ({e})")),
            None => (String::new(), e.to_string()),
        };
        Error::input(path, place, format!("malformed URDF: {detail}")).with_hint(
            "the file must be well-formed XML with a <robot> root, <link> and <joint> elements",
        )
    })?;
    if robot.links.len() > MAX_URDF_LINKS {
        return Err(Error::input(
            path,
            "",
            format!(
                "{} links; at most {MAX_URDF_LINKS} are read (bound of formats/limits.md)",
                robot.links.len()
            ),
        )
        .with_hint("merge links joined by fixed joints into one mesh"));
    }
    check_numbers(path, &text, &robot)?;
    let urdf_dir = path.parent().unwrap_or(Path::new("")).to_path_buf();
    let env = options.env.clone().unwrap_or_else(SearchEnv::from_process);
    let mut assembly = Assembly::default();

    // The kinematic tree.
    let mut names = HashSet::new();
    for l in &robot.links {
        if !names.insert(l.name.as_str()) {
            return Err(Error::input(
                path,
                link_place(&text, &l.name, None),
                "two links have this name",
            ));
        }
    }
    let mut children: HashMap<&str, Vec<&urdf_rs::Joint>> = HashMap::new();
    let mut is_child = HashSet::new();
    for j in &robot.joints {
        for (role, l) in [("parent", &j.parent.link), ("child", &j.child.link)] {
            if !names.contains(l.as_str()) {
                return Err(Error::input(
                    path,
                    format!("joint \"{}\"", j.name),
                    format!("{role} link \"{l}\" does not exist"),
                ));
            }
        }
        if !is_child.insert(j.child.link.as_str()) {
            return Err(Error::input(
                path,
                format!("joint \"{}\"", j.name),
                format!("link \"{}\" is the child of two joints", j.child.link),
            ));
        }
        children.entry(j.parent.link.as_str()).or_default().push(j);
        if j.joint_type != urdf_rs::JointType::Fixed {
            assembly.warnings.push(format!(
                "joint \"{}\" is {} (not fixed): taken at position 0",
                j.name,
                format!("{:?}", j.joint_type).to_lowercase()
            ));
        }
    }
    let roots: Vec<&str> = robot
        .links
        .iter()
        .map(|l| l.name.as_str())
        .filter(|n| !is_child.contains(n))
        .collect();
    if roots.len() != 1 {
        return Err(Error::input(
            path,
            "",
            if roots.is_empty() {
                "no root link: the joints form a cycle or there are no links".to_string()
            } else {
                format!(
                    "{} root links ({}): the links must form one tree",
                    roots.len(),
                    roots.join(", ")
                )
            },
        )
        .with_hint("connect every link to the root through joints"));
    }
    let mut link_pose: HashMap<&str, Isometry3<f64>> = HashMap::new();
    link_pose.insert(roots[0], Isometry3::identity());
    let mut queue = VecDeque::from([roots[0]]);
    while let Some(l) = queue.pop_front() {
        let p = link_pose[l];
        for j in children.get(l).map(|v| v.as_slice()).unwrap_or(&[]) {
            let c = j.child.link.as_str();
            if link_pose.contains_key(c) {
                continue;
            }
            link_pose.insert(c, p * pose_of(&j.origin));
            queue.push_back(c);
        }
    }

    let mut open_links = Vec::new();
    for link in &robot.links {
        let Some(&pose) = link_pose.get(link.name.as_str()) else {
            return Err(Error::input(
                path,
                link_place(&text, &link.name, None),
                "link is not connected to the root (a joint cycle?)",
            ));
        };
        let (source, geoms): (GeometrySource, Vec<(&urdf_rs::Pose, &urdf_rs::Geometry)>) =
            if !link.collision.is_empty() {
                (
                    GeometrySource::Collision,
                    link.collision
                        .iter()
                        .map(|c| (&c.origin, &c.geometry))
                        .collect(),
                )
            } else if !link.visual.is_empty() {
                (
                    GeometrySource::Visual,
                    link.visual
                        .iter()
                        .map(|v| (&v.origin, &v.geometry))
                        .collect(),
                )
            } else {
                assembly
                    .warnings
                    .push(format!("link \"{}\" has no geometry: skipped", link.name));
                continue;
            };
        let mut merged = TriMesh::default();
        let mut warnings = Vec::new();
        let mut mesh_files = Vec::new();
        let mut watertight = true;
        if source == GeometrySource::Visual {
            warnings.push("no <collision> geometry: <visual> geometry used".to_string());
        }
        for (origin, geom) in geoms {
            let (local, what) = geometry_mesh(
                path,
                &text,
                &link.name,
                geom,
                &urdf_dir,
                options,
                &env,
                &mut mesh_files,
            )?;
            let placed = local.transformed(&(pose * pose_of(origin)));
            let (fixed, report) = check::repair(&placed);
            if fixed.triangles.is_empty() {
                return Err(Error::input(
                    path,
                    link_place(&text, &link.name, None),
                    format!("{what}: every triangle is degenerate (zero size?)"),
                ));
            }
            watertight &= report.watertight;
            for w in report.warnings() {
                warnings.push(format!("{what}: {w}"));
            }
            let base = merged.vertices.len() as u32;
            merged.vertices.extend(fixed.vertices);
            merged.triangles.extend(
                fixed
                    .triangles
                    .iter()
                    .map(|t| [t[0] + base, t[1] + base, t[2] + base]),
            );
        }
        if !watertight {
            open_links.push(link.name.clone());
        }
        let mut body = make_body(
            link.name.clone(),
            path.to_path_buf(),
            mesh_files,
            source,
            merged,
            pose,
            watertight,
            warnings,
        );
        let inertial = &link.inertial;
        if inertial.mass.value > 0.0 && inertial.mass.value.is_finite() {
            let com = pose * Point3::from(Vector3::from(inertial.origin.xyz.0));
            if body.watertight {
                let d = (com - body.center_of_mass).norm();
                let l = body.characteristic_length;
                if d > COM_AGREEMENT * l {
                    body.warnings.push(format!(
                        "<inertial> centre of mass is {:.3e} m from the mesh centroid ({:.1} % of the characteristic length): the mass is not uniform or the inertial block is wrong",
                        d,
                        100.0 * d / l.max(f64::MIN_POSITIVE)
                    ));
                }
            }
            body.mass = Some(inertial.mass.value);
            body.center_of_mass = com;
            body.characteristic_length = body.mesh.max_distance_from(&com);
        }
        assembly.bodies.push(body);
    }
    if !open_links.is_empty() && !options.allow_open {
        return Err(Error::input(
            path,
            link_place(&text, &open_links[0], None),
            format!(
                "mesh is not watertight (links not closed: {})",
                open_links
                    .iter()
                    .map(|l| format!("\"{l}\""))
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        )
        .with_hint(OPEN_HINT));
    }
    if assembly.bodies.is_empty() {
        return Err(Error::input(path, "", "no link has any geometry"));
    }
    Ok(Loaded {
        assembly,
        input_units: LengthUnit::Metre,
        units_defaulted: false,
        tessellation: options.tessellation,
        step: None,
    })
}

/// The mesh of one URDF geometry in the link's geometry frame (metres), and a short
/// description for warnings.
#[allow(clippy::too_many_arguments)]
fn geometry_mesh(
    path: &Path,
    text: &str,
    link: &str,
    geom: &urdf_rs::Geometry,
    urdf_dir: &Path,
    options: &LoadOptions,
    env: &SearchEnv,
    mesh_files: &mut Vec<PathBuf>,
) -> Result<(TriMesh, String)> {
    let t: Tessellation = options.tessellation;
    let positive = |what: &str, vals: &[f64]| -> Result<()> {
        if vals
            .iter()
            .all(|v| v.is_finite() && *v > 0.0 && *v <= MAX_ABS_COORDINATE)
        {
            Ok(())
        } else {
            Err(Error::input(
                path,
                link_place(text, link, None),
                format!("{what} dimensions must be positive finite numbers of at most 1e9 m, got {vals:?}"),
            ))
        }
    };
    Ok(match geom {
        urdf_rs::Geometry::Box { size } => {
            positive("box", &size.0)?;
            (primitive::cuboid(Vector3::from(size.0)), "box".to_string())
        }
        urdf_rs::Geometry::Cylinder { radius, length } => {
            positive("cylinder", &[*radius, *length])?;
            (primitive::cylinder(*radius, *length, t), "cylinder".into())
        }
        urdf_rs::Geometry::Capsule { radius, length } => {
            positive("capsule", &[*radius, *length])?;
            (primitive::capsule(*radius, *length, t), "capsule".into())
        }
        urdf_rs::Geometry::Sphere { radius } => {
            positive("sphere", &[*radius])?;
            (primitive::sphere(*radius, t), "sphere".into())
        }
        urdf_rs::Geometry::Mesh { filename, scale } => {
            let place = link_place(text, link, Some(&format!("\"{filename}\"")));
            let file =
                resolve_uri(filename, urdf_dir, &options.package_paths, env).map_err(|u| {
                    Error::input(
                        path,
                        place.clone(),
                        format!(
                            "cannot resolve \"{filename}\": package \"{}\" not found; searched: {}",
                            u.package,
                            u.searched.join("; ")
                        ),
                    )
                    .with_hint(format!(
                        "pass --package-path {}=DIR (the folder that holds the package's files)",
                        u.package
                    ))
                })?;
            if !file.is_file() {
                return Err(Error::input(
                    path,
                    place,
                    format!(
                        "mesh file {} not found (from \"{filename}\")",
                        file.display()
                    ),
                )
                .with_hint("check the filename; relative paths are relative to the URDF file"));
            }
            let raw = read_mesh_file(&file).map_err(|e| match e {
                Error::Input(mut ie) => {
                    ie.message = format!("{} (mesh of {place} in {})", ie.message, path.display());
                    Error::Input(ie)
                }
                other => other,
            })?;
            let s = scale.map(|s| s.0).unwrap_or([1.0, 1.0, 1.0]);
            if !s
                .iter()
                .all(|v| v.is_finite() && *v != 0.0 && v.abs() <= MAX_ABS_COORDINATE)
            {
                return Err(Error::input(
                    path,
                    place,
                    format!("mesh scale must be finite and non-zero, got {s:?}"),
                ));
            }
            mesh_files.push(file.clone());
            let mesh = TriMesh {
                vertices: raw
                    .vertices
                    .iter()
                    .map(|p| Point3::new(p.x * s[0], p.y * s[1], p.z * s[2]))
                    .collect(),
                triangles: raw.triangles,
            };
            (mesh, format!("mesh {}", file.display()))
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Matrix3;

    fn rx(a: f64) -> Matrix3<f64> {
        Matrix3::new(1., 0., 0., 0., a.cos(), -a.sin(), 0., a.sin(), a.cos())
    }
    fn ry(a: f64) -> Matrix3<f64> {
        Matrix3::new(a.cos(), 0., a.sin(), 0., 1., 0., -a.sin(), 0., a.cos())
    }
    fn rz(a: f64) -> Matrix3<f64> {
        Matrix3::new(a.cos(), -a.sin(), 0., a.sin(), a.cos(), 0., 0., 0., 1.)
    }

    #[test]
    fn a_declaration_of_the_reserved_xmlns_prefix_is_found_anywhere() {
        let t = "<robot name=\"r\">\n<link name=\"a\" xmlns:xmlns = \"x\"/>\n</robot>";
        assert_eq!(reserved_prefix_declaration(t), Some(2));
        // In a comment too: the second fuzz crash hid it behind an unclosed `<!--`.
        assert_eq!(
            reserved_prefix_declaration("<!-- xmlns:xmlns=\"x\" --><robot/>"),
            Some(1)
        );
        assert_eq!(
            reserved_prefix_declaration("<!-- ==\u{1}->\n<robot xmlns:xmlns=\"x\"/>"),
            Some(2)
        );
        assert_eq!(
            reserved_prefix_declaration("<robot name=\"xmlns:xmlns\"/>"),
            None
        );
        assert_eq!(
            reserved_prefix_declaration("<robot xmlns:xacro=\"http://www.ros.org/wiki/xacro\"/>"),
            None
        );
    }

    #[test]
    fn xml_nesting_errors_are_placed() {
        let t = "<?xml version=\"1.0\"?>\n<robot>\n <!-- <a> -->\n <link name=\"a>b\">\n <visual>\n </link>\n</robot>\n";
        let (line, what) = xml_nesting_error(t).unwrap();
        assert_eq!(line, 6, "{what}");
        assert!(
            what.contains("</link>") && what.contains("line 5"),
            "{what}"
        );
        assert_eq!(xml_nesting_error("<robot><link/></robot>"), None);
        assert_eq!(xml_nesting_error("<robot>\n<link>").unwrap().0, 2);
    }

    #[test]
    fn rpy_is_fixed_axis_roll_pitch_yaw() {
        let (r, p, y) = (0.3, -0.7, 1.9);
        let iso = pose_from_xyz_rpy([1.0, 2.0, 3.0], [r, p, y]);
        let want = rz(y) * ry(p) * rx(r);
        let got = iso.rotation.to_rotation_matrix().into_inner();
        assert!((got - want).norm() < 1e-12);
        assert_eq!(iso.translation.vector, Vector3::new(1.0, 2.0, 3.0));
        // Yaw of 90° maps x to y.
        let q = pose_from_xyz_rpy([0.0; 3], [0.0, 0.0, std::f64::consts::FRAC_PI_2]);
        assert!((q * Vector3::x() - Vector3::y()).norm() < 1e-12);
    }

    fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
        let p = dir.join(name);
        std::fs::write(&p, text).unwrap();
        p
    }

    #[test]
    fn fixed_joints_compose_poses() {
        let d = tempfile::tempdir().unwrap();
        let p = write(
            d.path(),
            "r.urdf",
            r#"<robot name="r">
  <link name="a"><collision><geometry><box size="1 1 1"/></geometry></collision></link>
  <link name="b"><collision><origin xyz="0 0 0.5"/><geometry><box size="1 2 1"/></geometry></collision></link>
  <link name="c"><visual><geometry><sphere radius="0.1"/></geometry></visual></link>
  <link name="empty"/>
  <joint name="ab" type="fixed"><parent link="a"/><child link="b"/><origin xyz="0 0 0.5" rpy="0 0 1.5707963267948966"/></joint>
  <joint name="bc" type="revolute"><parent link="b"/><child link="c"/><origin xyz="1 0 0"/><axis xyz="0 0 1"/><limit lower="0" upper="1" effort="1" velocity="1"/></joint>
  <joint name="ae" type="fixed"><parent link="a"/><child link="empty"/></joint>
</robot>"#,
        );
        let l = load_urdf(&p, &LoadOptions::default()).unwrap();
        let a = &l.assembly;
        assert_eq!(a.bodies.len(), 3);
        let b = &a.bodies[1];
        // b's box (1 x 2 x 1) turned by 90° about z and lifted to z = 0.5..1.5.
        let (lo, hi) = b.mesh.bounding_box().unwrap();
        assert!((lo - Point3::new(-1.0, -0.5, 0.5)).norm() < 1e-12, "{lo}");
        assert!((hi - Point3::new(1.0, 0.5, 1.5)).norm() < 1e-12, "{hi}");
        assert!((b.volume - 2.0).abs() < 1e-12);
        assert!((b.center_of_mass - Point3::new(0.0, 0.0, 1.0)).norm() < 1e-12);
        let c = &a.bodies[2];
        assert_eq!(c.geometry, GeometrySource::Visual);
        // c sits 1 m along b's x axis, which is the assembly's y axis.
        assert!((c.center_of_mass - Point3::new(0.0, 1.0, 0.5)).norm() < 1e-9);
        assert!(a.warnings.iter().any(|w| w.contains("\"bc\"")));
        assert!(a.warnings.iter().any(|w| w.contains("\"empty\"")));
    }

    #[test]
    fn inertial_com_is_used_and_disagreement_warned() {
        let d = tempfile::tempdir().unwrap();
        let p = write(
            d.path(),
            "r.urdf",
            r#"<robot name="r">
  <link name="a">
    <inertial><origin xyz="0.2 0 0"/><mass value="2"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial>
    <collision><geometry><box size="1 1 1"/></geometry></collision>
  </link>
</robot>"#,
        );
        let l = load_urdf(&p, &LoadOptions::default()).unwrap();
        let b = &l.assembly.bodies[0];
        assert_eq!(b.mass, Some(2.0));
        assert_eq!(b.center_of_mass, Point3::new(0.2, 0.0, 0.0));
        assert!(b.warnings.iter().any(|w| w.contains("centre of mass")));
    }
}
