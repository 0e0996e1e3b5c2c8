//! The USD scene of a layout (`layout.usda`): a USD ASCII stage with Z up and metres, a
//! `/World` default prim, the table, each part as a Mesh under its own Xform, and each
//! fixture element as Cylinder/Cube prims named after its kit entry.
//!
//! The writer takes plain data ([`UsdScene`]) so it can be fed from a layout document as
//! well as from the planner. Output is deterministic: prims in input order, names sanitized
//! and made unique in a fixed way, numbers printed by [`fmt_num`].

use std::collections::BTreeSet;
use std::fmt::Write as _;

use nalgebra::{Isometry3, Point3};

use crate::part::TriMesh;

/// The table: a plate with its top face at z = 0 and optional bores drawn as dark discs.
#[derive(Debug, Clone, PartialEq)]
pub struct UsdTable {
    /// Plate corner (min x, min y) on the table top.
    pub lo: [f64; 2],
    /// Plate corner (max x, max y).
    pub hi: [f64; 2],
    /// Plate thickness (the plate spans −thickness ≤ z ≤ 0).
    pub thickness: f64,
    /// Bore centres to draw (may be empty).
    pub bores: Vec<[f64; 2]>,
    /// Bore radius (for drawing).
    pub bore_radius: f64,
}

/// A part: its mesh in its own frame and its pose in the table frame.
#[derive(Debug, Clone, PartialEq)]
pub struct UsdPart {
    /// Name (sanitized into a prim name).
    pub name: String,
    /// The surface in the part's frame.
    pub mesh: TriMesh,
    /// Part frame → table frame.
    pub pose: Isometry3<f64>,
}

/// One solid of an element, in the element frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum UsdSolid {
    /// Upright cylinder (axis z) centred at `center`.
    Cylinder {
        /// Radius.
        radius: f64,
        /// Height.
        height: f64,
        /// Centre of the cylinder.
        center: [f64; 3],
    },
    /// Box of `size` centred at `center`.
    Box {
        /// Size along x, y, z.
        size: [f64; 3],
        /// Centre.
        center: [f64; 3],
    },
}

/// A fixture element: its kit entry's id (the prim name), pose and solids.
#[derive(Debug, Clone, PartialEq)]
pub struct UsdElement {
    /// The kit entry's id (sanitized into the prim name).
    pub name: String,
    /// The element kind (written as documentation).
    pub kind: String,
    /// Element frame → table frame.
    pub pose: Isometry3<f64>,
    /// Solids in the element frame.
    pub solids: Vec<UsdSolid>,
}

/// Everything the stage shows.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct UsdScene {
    /// Title written into the stage's `doc` metadata (e.g. the job name).
    pub title: String,
    /// The table.
    pub table: Option<UsdTable>,
    /// The parts.
    pub parts: Vec<UsdPart>,
    /// The fixture elements.
    pub elements: Vec<UsdElement>,
}

/// A number in USD text: rounded to 1e-12 (picometres), no negative zero, shortest
/// round-trip representation — the same value always prints the same way.
pub fn fmt_num(x: f64) -> String {
    if !x.is_finite() {
        return "0".into();
    }
    let r = (x * 1e12).round() / 1e12;
    if r == 0.0 {
        "0".into()
    } else {
        format!("{r}")
    }
}

/// A valid USD identifier from any text: letters, digits and `_`, not starting with a digit.
pub fn sanitize_identifier(s: &str) -> String {
    let mut out: String = s
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect();
    if out.is_empty() || out.starts_with(|c: char| c.is_ascii_digit()) {
        out.insert(0, '_');
    }
    out
}

/// Unique names among siblings: the first use keeps its name, later ones get `_2`, `_3`, ...
struct Names(BTreeSet<String>);

impl Names {
    fn take(&mut self, raw: &str) -> String {
        let base = sanitize_identifier(raw);
        let mut name = base.clone();
        let mut k = 2;
        while self.0.contains(&name) {
            name = format!("{base}_{k}");
            k += 1;
        }
        self.0.insert(name.clone());
        name
    }
}

fn v3(x: f64, y: f64, z: f64) -> String {
    format!("({}, {}, {})", fmt_num(x), fmt_num(y), fmt_num(z))
}

fn matrix(iso: &Isometry3<f64>) -> String {
    // USD matrices are row-major with row vectors: the translation is the last row.
    let m = iso.to_homogeneous();
    let mut rows = Vec::new();
    for r in 0..4 {
        let mut vals = Vec::new();
        for c in 0..4 {
            vals.push(fmt_num(m[(c, r)]));
        }
        rows.push(format!("({})", vals.join(", ")));
    }
    format!("( {} )", rows.join(", "))
}

fn escape(s: &str) -> String {
    s.replace('\\', "\\\\")
        .replace('"', "\\\"")
        .replace('\n', " ")
}

/// Writes the stage as USD ASCII text.
pub fn write_usda(scene: &UsdScene) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "#usda 1.0");
    let _ = writeln!(s, "(");
    let _ = writeln!(s, "    defaultPrim = \"World\"");
    let _ = writeln!(
        s,
        "    doc = \"{}\"",
        escape(&format!("clampwise {}: {}", crate::VERSION, scene.title))
    );
    let _ = writeln!(s, "    metersPerUnit = 1");
    let _ = writeln!(s, "    upAxis = \"Z\"");
    let _ = writeln!(s, ")");
    let _ = writeln!(s);
    let _ = writeln!(s, "def Xform \"World\"");
    let _ = writeln!(s, "{{");
    if let Some(t) = &scene.table {
        write_table(&mut s, t);
    }
    let _ = writeln!(s, "    def Xform \"Parts\"");
    let _ = writeln!(s, "    {{");
    let mut names = Names(BTreeSet::new());
    for p in &scene.parts {
        let name = names.take(&p.name);
        write_part(&mut s, &name, p);
    }
    let _ = writeln!(s, "    }}");
    let _ = writeln!(s, "    def Xform \"Elements\"");
    let _ = writeln!(s, "    {{");
    let mut names = Names(BTreeSet::new());
    for e in &scene.elements {
        let name = names.take(&e.name);
        write_element(&mut s, &name, e);
    }
    let _ = writeln!(s, "    }}");
    let _ = writeln!(s, "}}");
    s
}

fn write_table(s: &mut String, t: &UsdTable) {
    let (sx, sy) = (t.hi[0] - t.lo[0], t.hi[1] - t.lo[1]);
    let (cx, cy) = (0.5 * (t.lo[0] + t.hi[0]), 0.5 * (t.lo[1] + t.hi[1]));
    let _ = writeln!(s, "    def Xform \"Table\"");
    let _ = writeln!(s, "    {{");
    let _ = writeln!(s, "        def Cube \"Plate\"");
    let _ = writeln!(s, "        {{");
    let _ = writeln!(
        s,
        "            float3[] extent = [(-0.5, -0.5, -0.5), (0.5, 0.5, 0.5)]"
    );
    let _ = writeln!(
        s,
        "            color3f[] primvars:displayColor = [(0.55, 0.57, 0.6)]"
    );
    let _ = writeln!(s, "            double size = 1");
    let _ = writeln!(
        s,
        "            float3 xformOp:scale = {}",
        v3(sx, sy, t.thickness)
    );
    let _ = writeln!(
        s,
        "            double3 xformOp:translate = {}",
        v3(cx, cy, -0.5 * t.thickness)
    );
    let _ = writeln!(
        s,
        "            uniform token[] xformOpOrder = [\"xformOp:translate\", \"xformOp:scale\"]"
    );
    let _ = writeln!(s, "        }}");
    if !t.bores.is_empty() {
        // Bores as one mesh of flat discs just above the plate, so they show in a viewer.
        let mesh = bore_discs(&t.bores, t.bore_radius, 1e-5);
        write_mesh(s, "Bores", &mesh, "        ", Some([0.1, 0.1, 0.12]));
    }
    let _ = writeln!(s, "    }}");
}

/// Flat 16-gon discs at height `z` over the bore centres.
fn bore_discs(bores: &[[f64; 2]], r: f64, z: f64) -> TriMesh {
    const SIDES: usize = 16;
    let mut m = TriMesh::default();
    for b in bores {
        let base = m.vertices.len() as u32;
        m.vertices.push(Point3::new(b[0], b[1], z));
        for k in 0..SIDES {
            let a = k as f64 * std::f64::consts::TAU / SIDES as f64;
            m.vertices
                .push(Point3::new(b[0] + r * a.cos(), b[1] + r * a.sin(), z));
        }
        for k in 0..SIDES as u32 {
            m.triangles
                .push([base, base + 1 + k, base + 1 + (k + 1) % SIDES as u32]);
        }
    }
    m
}

fn write_mesh(s: &mut String, name: &str, m: &TriMesh, ind: &str, color: Option<[f64; 3]>) {
    let _ = writeln!(s, "{ind}def Mesh \"{name}\"");
    let _ = writeln!(s, "{ind}{{");
    let (lo, hi) = m
        .bounding_box()
        .unwrap_or((Point3::origin(), Point3::origin()));
    let _ = writeln!(
        s,
        "{ind}    float3[] extent = [{}, {}]",
        v3(lo.x, lo.y, lo.z),
        v3(hi.x, hi.y, hi.z)
    );
    let counts = vec!["3"; m.triangles.len()].join(", ");
    let _ = writeln!(s, "{ind}    int[] faceVertexCounts = [{counts}]");
    let idx: Vec<String> = m
        .triangles
        .iter()
        .flat_map(|t| t.iter().map(|i| i.to_string()))
        .collect();
    let _ = writeln!(s, "{ind}    int[] faceVertexIndices = [{}]", idx.join(", "));
    let pts: Vec<String> = m.vertices.iter().map(|p| v3(p.x, p.y, p.z)).collect();
    let _ = writeln!(s, "{ind}    point3f[] points = [{}]", pts.join(", "));
    if let Some(c) = color {
        let _ = writeln!(
            s,
            "{ind}    color3f[] primvars:displayColor = [{}]",
            v3(c[0], c[1], c[2])
        );
    }
    let _ = writeln!(s, "{ind}    uniform token subdivisionScheme = \"none\"");
    let _ = writeln!(s, "{ind}}}");
}

fn write_part(s: &mut String, name: &str, p: &UsdPart) {
    let _ = writeln!(s, "        def Xform \"{name}\"");
    let _ = writeln!(s, "        {{");
    let _ = writeln!(
        s,
        "            matrix4d xformOp:transform = {}",
        matrix(&p.pose)
    );
    let _ = writeln!(
        s,
        "            uniform token[] xformOpOrder = [\"xformOp:transform\"]"
    );
    write_mesh(s, "Mesh", &p.mesh, "            ", Some([0.8, 0.55, 0.2]));
    let _ = writeln!(s, "        }}");
}

fn write_element(s: &mut String, name: &str, e: &UsdElement) {
    let _ = writeln!(s, "        def Xform \"{name}\" (");
    let _ = writeln!(s, "            doc = \"{}\"", escape(&e.kind));
    let _ = writeln!(s, "        )");
    let _ = writeln!(s, "        {{");
    let _ = writeln!(
        s,
        "            matrix4d xformOp:transform = {}",
        matrix(&e.pose)
    );
    let _ = writeln!(
        s,
        "            uniform token[] xformOpOrder = [\"xformOp:transform\"]"
    );
    let color = if e.kind.contains("clamp") {
        "(0.75, 0.15, 0.12)"
    } else {
        "(0.15, 0.35, 0.75)"
    };
    for (k, solid) in e.solids.iter().enumerate() {
        match *solid {
            UsdSolid::Cylinder {
                radius,
                height,
                center,
            } => {
                let _ = writeln!(s, "            def Cylinder \"solid{k}\"");
                let _ = writeln!(s, "            {{");
                let _ = writeln!(s, "                uniform token axis = \"Z\"");
                let _ = writeln!(
                    s,
                    "                float3[] extent = [{}, {}]",
                    v3(-radius, -radius, -0.5 * height),
                    v3(radius, radius, 0.5 * height)
                );
                let _ = writeln!(s, "                double height = {}", fmt_num(height));
                let _ = writeln!(
                    s,
                    "                color3f[] primvars:displayColor = [{color}]"
                );
                let _ = writeln!(s, "                double radius = {}", fmt_num(radius));
                let _ = writeln!(
                    s,
                    "                double3 xformOp:translate = {}",
                    v3(center[0], center[1], center[2])
                );
                let _ = writeln!(
                    s,
                    "                uniform token[] xformOpOrder = [\"xformOp:translate\"]"
                );
                let _ = writeln!(s, "            }}");
            }
            UsdSolid::Box { size, center } => {
                let _ = writeln!(s, "            def Cube \"solid{k}\"");
                let _ = writeln!(s, "            {{");
                let _ = writeln!(
                    s,
                    "                float3[] extent = [(-0.5, -0.5, -0.5), (0.5, 0.5, 0.5)]"
                );
                let _ = writeln!(
                    s,
                    "                color3f[] primvars:displayColor = [{color}]"
                );
                let _ = writeln!(s, "                double size = 1");
                let _ = writeln!(
                    s,
                    "                float3 xformOp:scale = {}",
                    v3(size[0], size[1], size[2])
                );
                let _ = writeln!(
                    s,
                    "                double3 xformOp:translate = {}",
                    v3(center[0], center[1], center[2])
                );
                let _ = writeln!(
                    s,
                    "                uniform token[] xformOpOrder = [\"xformOp:translate\", \"xformOp:scale\"]"
                );
                let _ = writeln!(s, "            }}");
            }
        }
    }
    let _ = writeln!(s, "        }}");
}

/// Writes the stage to `path` through a temporary file renamed when complete.
pub fn write_usda_file(scene: &UsdScene, path: &std::path::Path) -> crate::Result<()> {
    crate::doc::common::write_atomic(path, &write_usda(scene))
}

/// The solids of a kit element as USD solids (element frame).
pub fn usd_solids(solids: &[crate::fixture::Solid]) -> Vec<UsdSolid> {
    solids
        .iter()
        .map(|s| match *s {
            crate::fixture::Solid::Cylinder {
                radius,
                height,
                offset,
                z0,
            } => UsdSolid::Cylinder {
                radius,
                height,
                center: [offset.x, offset.y, z0 + 0.5 * height],
            },
            crate::fixture::Solid::Box { half, center } => UsdSolid::Box {
                size: [2.0 * half.x, 2.0 * half.y, 2.0 * half.z],
                center: [center.x, center.y, center.z],
            },
        })
        .collect()
}

/// Builds the stage from the planner's data: the lattice (table and bores), the parts (mesh
/// in the part frame, pose in the table frame) and the chosen candidates.
pub fn usd_from_fixture(
    title: &str,
    kit: &crate::fixture::Kit,
    lattice: &crate::fixture::Lattice,
    parts: &[(String, TriMesh, Isometry3<f64>)],
    chosen: &[crate::fixture::Candidate],
) -> UsdScene {
    use crate::fixture::interference::{candidate_solids, element_pose};
    let (lo, hi) = lattice.plate();
    let bores = lattice
        .bores()
        .into_iter()
        .map(|b| {
            let p = lattice.position(b);
            [p.x, p.y]
        })
        .collect();
    UsdScene {
        title: title.to_string(),
        table: Some(UsdTable {
            lo: [lo.x, lo.y],
            hi: [hi.x, hi.y],
            thickness: lattice.thickness,
            bores,
            bore_radius: lattice.bore_radius,
        }),
        parts: parts
            .iter()
            .map(|(name, mesh, pose)| UsdPart {
                name: name.clone(),
                mesh: mesh.clone(),
                pose: *pose,
            })
            .collect(),
        elements: chosen
            .iter()
            .filter_map(|c| {
                let el = kit.elements.get(c.element)?;
                Some(UsdElement {
                    name: c.element_id.clone(),
                    kind: format!("{} in bore {}", c.kind.name(), c.bore.label()),
                    pose: element_pose(c),
                    solids: usd_solids(&candidate_solids(c, el)),
                })
            })
            .collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_print_the_same_way() {
        assert_eq!(fmt_num(-0.0), "0");
        assert_eq!(fmt_num(0.1 + 0.2), "0.3");
        assert_eq!(fmt_num(1e-13), "0");
        assert_eq!(fmt_num(f64::NAN), "0");
        assert_eq!(fmt_num(-2.5), "-2.5");
    }

    #[test]
    fn identifiers_are_valid_and_unique() {
        assert_eq!(sanitize_identifier("pin-d16-h20"), "pin_d16_h20");
        assert_eq!(sanitize_identifier("3jaw"), "_3jaw");
        assert_eq!(sanitize_identifier(""), "_");
        let mut n = Names(BTreeSet::new());
        assert_eq!(n.take("a b"), "a_b");
        assert_eq!(n.take("a-b"), "a_b_2");
        assert_eq!(n.take("a_b"), "a_b_3");
    }
}
