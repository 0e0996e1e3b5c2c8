//! The USD scene of a layout (`layout.usda`): a USD ASCII stage with Z up and metres, a
//! `/World` default prim, the table, each part as a Mesh under its own Xform, each
//! fixture element as Cylinder/Cube prims named after its kit entry, and each machining
//! keep-out as translucent Cube prims of purpose `guide` (shown by viewers that show
//! guides; an exact-boolean checker reads them like the solids).
//!
//! The writer takes plain data ([`UsdScene`]) so it can be fed from a layout document as
//! well as from the planner. Output is deterministic: prims in input order, names sanitized
//! and made unique in a fixed way, numbers printed by [`fmt_num`].

use std::collections::BTreeSet;
use std::fmt::Write as _;

use nalgebra::{Isometry3, Point3, Rotation3, Translation3, UnitQuaternion, Vector3};

use crate::doc::layout::{ElementSolid, KeepoutBoxDoc, LayoutComponent, LayoutDoc, LayoutPose};

/// A triangle mesh as the stage writes it: points (m) and counter-clockwise index triples.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SceneMesh {
    /// Points, m.
    pub points: Vec<[f64; 3]>,
    /// Triangles as indices into `points`.
    pub triangles: Vec<[u32; 3]>,
}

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
    pub mesh: SceneMesh,
    /// Part frame → table frame.
    pub pose: Isometry3<f64>,
    /// Display colour (RGB, 0..1); `None`: [`DEFAULT_PART_COLOR`].
    pub color: Option<[f64; 3]>,
    /// The bodies fastened into this part, in mesh order: when their triangle counts add
    /// up to the mesh's, each is written as its own Mesh prim (its name, its colour, else
    /// the part's) under the part's Xform instead of one `Mesh`.
    pub components: Vec<LayoutComponent>,
}

/// The display colour of a part whose file gives none.
pub const DEFAULT_PART_COLOR: [f64; 3] = [0.8, 0.55, 0.2];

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
    pub solids: Vec<ElementSolid>,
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
    /// The machining keep-outs.
    pub keepouts: Vec<UsdKeepout>,
}

/// A machining keep-out: its oriented boxes in the table frame.
#[derive(Debug, Clone, PartialEq)]
pub struct UsdKeepout {
    /// The operation's name (sanitized into the prim name).
    pub name: String,
    /// `(what, centre, axes, half extents)` per box, metres, table frame.
    pub boxes: Vec<KeepoutBoxDoc>,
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
    if !scene.keepouts.is_empty() {
        let _ = writeln!(s, "    def Xform \"KeepOuts\"");
        let _ = writeln!(s, "    {{");
        let mut names = Names(BTreeSet::new());
        for k in &scene.keepouts {
            for b in &k.boxes {
                let name = names.take(&format!("{}_{}", k.name, b.what));
                write_keepout_box(&mut s, &name, b);
            }
        }
        let _ = writeln!(s, "    }}");
    }
    let _ = writeln!(s, "}}");
    s
}

/// One keep-out box: a Cube of size 2 under a transform whose columns are the box's axes
/// scaled by its half extents, translated to its centre; purpose `guide`, translucent.
fn write_keepout_box(s: &mut String, name: &str, b: &KeepoutBoxDoc) {
    let mut rows = Vec::new();
    for (k, a) in b.axes.iter().enumerate() {
        let h = b.half[k];
        rows.push(format!(
            "({}, {}, {}, 0)",
            fmt_num(a[0] * h),
            fmt_num(a[1] * h),
            fmt_num(a[2] * h)
        ));
    }
    rows.push(format!(
        "({}, {}, {}, 1)",
        fmt_num(b.center[0]),
        fmt_num(b.center[1]),
        fmt_num(b.center[2])
    ));
    let _ = writeln!(s, "        def Cube \"{name}\" (");
    let _ = writeln!(
        s,
        "            doc = \"machining keep-out ({})\"",
        escape(&b.what)
    );
    let _ = writeln!(s, "        )");
    let _ = writeln!(s, "        {{");
    let _ = writeln!(s, "            double size = 2");
    let _ = writeln!(s, "            uniform token purpose = \"guide\"");
    let _ = writeln!(
        s,
        "            color3f[] primvars:displayColor = [(0.95, 0.75, 0.1)]"
    );
    let _ = writeln!(s, "            float[] primvars:displayOpacity = [0.3]");
    let _ = writeln!(
        s,
        "            matrix4d xformOp:transform = ( {} )",
        rows.join(", ")
    );
    let _ = writeln!(
        s,
        "            uniform token[] xformOpOrder = [\"xformOp:transform\"]"
    );
    let _ = writeln!(s, "        }}");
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
fn bore_discs(bores: &[[f64; 2]], r: f64, z: f64) -> SceneMesh {
    const SIDES: usize = 16;
    let mut m = SceneMesh::default();
    for b in bores {
        let base = m.points.len() as u32;
        m.points.push([b[0], b[1], z]);
        for k in 0..SIDES {
            let a = k as f64 * std::f64::consts::TAU / SIDES as f64;
            m.points.push([b[0] + r * a.cos(), b[1] + r * a.sin(), z]);
        }
        for k in 0..SIDES as u32 {
            m.triangles
                .push([base, base + 1 + k, base + 1 + (k + 1) % SIDES as u32]);
        }
    }
    m
}

fn write_mesh(s: &mut String, name: &str, m: &SceneMesh, ind: &str, color: Option<[f64; 3]>) {
    let _ = writeln!(s, "{ind}def Mesh \"{name}\"");
    let _ = writeln!(s, "{ind}{{");
    let (lo, hi) = match m.points.first() {
        Some(f) => m
            .points
            .iter()
            .fold((Point3::from(*f), Point3::from(*f)), |(lo, hi), p| {
                (
                    Point3::new(lo.x.min(p[0]), lo.y.min(p[1]), lo.z.min(p[2])),
                    Point3::new(hi.x.max(p[0]), hi.y.max(p[1]), hi.z.max(p[2])),
                )
            }),
        None => (Point3::origin(), Point3::origin()),
    };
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
    let pts: Vec<String> = m.points.iter().map(|p| v3(p[0], p[1], p[2])).collect();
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
    let valid = |c: Option<[f64; 3]>| c.filter(|c| c.iter().all(|x| (0.0..=1.0).contains(x)));
    let color = valid(p.color).unwrap_or(DEFAULT_PART_COLOR);
    let split = !p.components.is_empty()
        && p.components.iter().map(|c| c.triangles).sum::<usize>() == p.mesh.triangles.len();
    if split {
        let mut names = Names(BTreeSet::new());
        let mut at = 0;
        for c in &p.components {
            let sub = sub_mesh(&p.mesh, at, at + c.triangles);
            at += c.triangles;
            let name = names.take(&c.name);
            write_mesh(
                s,
                &name,
                &sub,
                "            ",
                Some(valid(c.color).unwrap_or(color)),
            );
        }
    } else {
        write_mesh(s, "Mesh", &p.mesh, "            ", Some(color));
    }
    let _ = writeln!(s, "        }}");
}

/// Triangles `lo..hi` of `m` with only the points they use (in first-use order).
fn sub_mesh(m: &SceneMesh, lo: usize, hi: usize) -> SceneMesh {
    let mut map = std::collections::HashMap::new();
    let mut out = SceneMesh::default();
    for t in &m.triangles[lo..hi] {
        let mut tri = [0u32; 3];
        for (k, &i) in t.iter().enumerate() {
            tri[k] = *map.entry(i).or_insert_with(|| {
                out.points.push(m.points[i as usize]);
                (out.points.len() - 1) as u32
            });
        }
        out.triangles.push(tri);
    }
    out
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
            ElementSolid::Cylinder {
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
            ElementSolid::Box { size, center } => {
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

/// A layout pose as an isometry (from its matrix when present, else xyz + rpy).
pub fn pose_of(p: &LayoutPose) -> Isometry3<f64> {
    if let Some(m) = &p.matrix {
        let r = Rotation3::from_matrix(&nalgebra::Matrix3::new(
            m[0][0], m[0][1], m[0][2], m[1][0], m[1][1], m[1][2], m[2][0], m[2][1], m[2][2],
        ));
        Isometry3::from_parts(
            Translation3::new(m[0][3], m[1][3], m[2][3]),
            UnitQuaternion::from_rotation_matrix(&r),
        )
    } else {
        Isometry3::from_parts(
            Translation3::new(p.xyz[0], p.xyz[1], p.xyz[2]),
            UnitQuaternion::from_euler_angles(p.rpy[0], p.rpy[1], p.rpy[2]),
        )
    }
}

/// The pose of a layout element: at its bore position, turned by its orientation.
pub fn element_pose(position: &[f64; 3], orientation_deg: f64) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(position[0], position[1], 0.0),
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), orientation_deg.to_radians()),
    )
}

/// Builds the stage from a layout document and the bodies' meshes (assembly frame, body
/// order, as hashed in [`crate::doc::layout::LayoutBody::mesh_sha256`]); the meshes are
/// posed by the layout's `placement`.
pub fn usd_from_layout(l: &LayoutDoc, meshes: &[SceneMesh]) -> UsdScene {
    let t = &l.table;
    let r = 0.5 * t.bore_diameter;
    let (lo, hi) = t.plate.map_or(([0.0, 0.0], [0.0, 0.0]), |p| (p[0], p[1]));
    let placement = l
        .placement
        .as_ref()
        .map_or_else(Isometry3::identity, pose_of);
    UsdScene {
        title: format!("{} — {}", l.job, l.kit),
        table: Some(UsdTable {
            lo,
            hi,
            thickness: t.thickness.unwrap_or(0.0),
            bores: t.bores.iter().map(|b| b.position).collect(),
            bore_radius: r,
        }),
        parts: l
            .bodies
            .iter()
            .zip(meshes)
            .map(|(b, m)| UsdPart {
                name: b.id.clone(),
                mesh: m.clone(),
                pose: placement,
                color: b.color,
                components: b.components.clone(),
            })
            .collect(),
        elements: l
            .elements
            .iter()
            .map(|e| UsdElement {
                name: e.kit_entry.clone(),
                kind: format!(
                    "{} in bore {}",
                    e.kind,
                    e.bore_label
                        .clone()
                        .unwrap_or_else(|| format!("{},{}", e.bore[0], e.bore[1]))
                ),
                pose: element_pose(&e.position, e.orientation_deg),
                solids: e.solids.clone(),
            })
            .collect(),
        keepouts: l
            .access
            .iter()
            .flat_map(|a| &a.keepouts)
            .map(|k| UsdKeepout {
                name: format!("keepout_{}", k.name),
                boxes: k.boxes.clone(),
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
