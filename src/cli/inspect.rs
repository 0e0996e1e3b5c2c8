//! `clampwise inspect`: what was loaded from a part file.

use std::path::PathBuf;

use super::Outcome;
use clampwise::part::{self, LengthUnit, LoadOptions};
use clampwise::{Error, Result};

/// Arguments of `clampwise inspect`.
#[derive(clap::Args)]
pub struct Args {
    /// The part: a STEP, URDF, STL or OBJ file (or a planar profile: polygon JSON or DXF).
    part: PathBuf,
    /// Print exactly one JSON object on stdout.
    #[arg(long)]
    json: bool,
    /// Root folder of a `package://NAME` (repeatable), searched before ROS_PACKAGE_PATH,
    /// AMENT_PREFIX_PATH and the folders above the URDF.
    #[arg(long = "package-path", value_name = "NAME=DIR", value_parser = parse_package_path)]
    package_paths: Vec<(String, PathBuf)>,
    /// Unit of bare STL/OBJ/profile coordinates (default: the file's own, else mm).
    #[arg(long, value_name = "mm|m|in")]
    units: Option<LengthUnit>,
    /// Load meshes that are not watertight (with a warning) instead of failing.
    #[arg(long)]
    allow_open: bool,
    /// Points around each circle of tessellated cylinders, spheres and capsules.
    #[arg(long, default_value_t = 32, value_parser = clap::value_parser!(u32).range(3..=4096))]
    segments: u32,
    /// Latitude bands of tessellated spheres, pole to pole.
    #[arg(long, default_value_t = 16, value_parser = clap::value_parser!(u32).range(2..=4096))]
    rings: u32,
    #[command(flatten)]
    step: super::step_args::StepArgs,
}

fn parse_package_path(s: &str) -> std::result::Result<(String, PathBuf), String> {
    match s.split_once('=') {
        Some((n, d)) if !n.is_empty() && !d.is_empty() => Ok((n.to_string(), PathBuf::from(d))),
        _ => Err(format!("`{s}` is not NAME=DIR")),
    }
}

#[derive(serde::Serialize)]
struct BodyOut {
    name: String,
    source: String,
    geometry: part::GeometrySource,
    mesh_files: Vec<String>,
    vertices: usize,
    faces: usize,
    volume: f64,
    center_of_mass: [f64; 3],
    center_of_mass_source: &'static str,
    mesh_center_of_mass: [f64; 3],
    bbox_min: [f64; 3],
    bbox_max: [f64; 3],
    characteristic_length: f64,
    watertight: bool,
    mass: Option<f64>,
    pose: PoseOut,
    /// Colour from the file (STEP presentation styles), RGB 0..1.
    #[serde(skip_serializing_if = "Option::is_none")]
    color: Option<[f64; 3]>,
    warnings: Vec<String>,
}

#[derive(serde::Serialize)]
struct PoseOut {
    xyz: [f64; 3],
    rpy: [f64; 3],
}

#[derive(serde::Serialize)]
struct InspectOut {
    file: String,
    kind: &'static str,
    units: &'static str,
    input_units: LengthUnit,
    input_units_defaulted: bool,
    tessellation: part::Tessellation,
    bodies: Vec<BodyOut>,
    #[serde(skip_serializing_if = "Option::is_none")]
    profile: Option<ProfileOut>,
    /// STEP files: schema, units, product tree, tolerance per body.
    #[serde(skip_serializing_if = "Option::is_none")]
    step: Option<part::StepInfo>,
    warnings: Vec<String>,
}

#[derive(serde::Serialize)]
struct ProfileOut {
    vertices: Vec<[f64; 2]>,
    area: f64,
    centroid: [f64; 2],
    convex: bool,
}

fn arr(p: &nalgebra::Point3<f64>) -> [f64; 3] {
    [clean(p.x), clean(p.y), clean(p.z)]
}

/// Replaces -0.0 by 0.0 so the output reads well.
fn clean(v: f64) -> f64 {
    if v == 0.0 {
        0.0
    } else {
        v
    }
}

/// Runs `clampwise inspect`.
pub fn run(args: Args) -> Result<Outcome> {
    let options = LoadOptions {
        package_paths: args.package_paths.clone(),
        units: args.units,
        tessellation: part::Tessellation {
            segments: args.segments,
            rings: args.rings,
        },
        allow_open: args.allow_open,
        env: None,
        step: args.step.options(),
    };
    if !args.part.exists() {
        return Err(Error::input(&args.part, "", "file not found"));
    }
    let ext = part::load::extension(&args.part);
    let out = if ext == "json" || ext == "dxf" {
        let prof = part::read_profile(&args.part, &options)?;
        let p = &prof.polygon;
        InspectOut {
            file: args.part.display().to_string(),
            kind: "profile",
            units: "m",
            input_units: prof.units,
            input_units_defaulted: false,
            tessellation: options.tessellation,
            bodies: Vec::new(),
            profile: Some(ProfileOut {
                vertices: p
                    .vertices()
                    .iter()
                    .map(|v| [clean(v.x), clean(v.y)])
                    .collect(),
                area: p.area(),
                centroid: [clean(p.centroid().x), clean(p.centroid().y)],
                convex: p.is_convex(),
            }),
            step: None,
            warnings: prof.warnings,
        }
    } else {
        let loaded = part::load_with_info(&args.part, &options)?;
        let bodies = loaded
            .assembly
            .bodies
            .iter()
            .map(|b| {
                let (lo, hi) = b
                    .mesh
                    .bounding_box()
                    .unwrap_or((nalgebra::Point3::origin(), nalgebra::Point3::origin()));
                let (r, p, y) = b.pose.rotation.euler_angles();
                let t = b.pose.translation.vector;
                BodyOut {
                    name: b.name.clone(),
                    source: b.source.display().to_string(),
                    geometry: b.geometry,
                    mesh_files: b
                        .mesh_files
                        .iter()
                        .map(|f| f.display().to_string())
                        .collect(),
                    vertices: b.mesh.vertices.len(),
                    faces: b.mesh.triangles.len(),
                    volume: b.volume,
                    center_of_mass: arr(&b.center_of_mass),
                    center_of_mass_source: if b.mass.is_some() { "inertial" } else { "mesh" },
                    mesh_center_of_mass: arr(&b.mesh.mass_properties().center_of_mass),
                    bbox_min: arr(&lo),
                    bbox_max: arr(&hi),
                    characteristic_length: b.characteristic_length,
                    watertight: b.watertight,
                    mass: b.mass,
                    pose: PoseOut {
                        xyz: [clean(t.x), clean(t.y), clean(t.z)],
                        rpy: [clean(r), clean(p), clean(y)],
                    },
                    color: b.color,
                    warnings: b.warnings.clone(),
                }
            })
            .collect();
        InspectOut {
            file: args.part.display().to_string(),
            kind: match ext.as_str() {
                "urdf" => "urdf",
                "step" | "stp" => "step",
                _ => "mesh",
            },
            units: "m",
            input_units: loaded.input_units,
            input_units_defaulted: loaded.units_defaulted,
            tessellation: loaded.tessellation,
            bodies,
            profile: None,
            step: loaded.step,
            warnings: loaded.assembly.warnings,
        }
    };
    if args.json {
        super::print_json(&out)?;
    } else {
        print_human(&out);
    }
    for w in &out.warnings {
        eprintln!("warning: {w}");
    }
    Ok(Outcome::Success)
}

fn print_human(o: &InspectOut) {
    println!(
        "{} ({}): input units {}{}, reported in metres",
        o.file,
        o.kind,
        o.input_units,
        if o.input_units_defaulted {
            " (default for bare meshes; --units to change)"
        } else {
            ""
        }
    );
    if let Some(s) = &o.step {
        print_step(s, &o.bodies);
    }
    if let Some(p) = &o.profile {
        println!(
            "profile: {} vertices, area {:.6e} m², centroid ({:.6}, {:.6}) m, {}",
            p.vertices.len(),
            p.area,
            p.centroid[0],
            p.centroid[1],
            if p.convex { "convex" } else { "not convex" }
        );
        for (i, v) in p.vertices.iter().enumerate() {
            println!("  {i:>3}  {:>12.6}  {:>12.6}", v[0], v[1]);
        }
    } else {
        if o.step.is_none() {
            println!(
                "tessellation of primitives: {} segments, {} rings",
                o.tessellation.segments, o.tessellation.rings
            );
        }
        println!(
            "{:<24} {:<9} {:>7} {:>7} {:>12} {:>30} {:>9} {:>6}",
            "body",
            "geometry",
            "verts",
            "faces",
            "volume m³",
            "centre of mass (m)",
            "ℓ (m)",
            "closed"
        );
        for b in &o.bodies {
            println!(
                "{:<24} {:<9} {:>7} {:>7} {:>12.5e} {:>30} {:>9.4} {:>6}",
                b.name,
                format!("{:?}", b.geometry).to_lowercase(),
                b.vertices,
                b.faces,
                b.volume,
                format!(
                    "({:.4}, {:.4}, {:.4}){}",
                    b.center_of_mass[0],
                    b.center_of_mass[1],
                    b.center_of_mass[2],
                    if b.center_of_mass_source == "inertial" {
                        "*"
                    } else {
                        ""
                    }
                ),
                b.characteristic_length,
                if b.watertight { "yes" } else { "no" }
            );
        }
        for b in &o.bodies {
            println!(
                "  {}: bbox ({:.4}, {:.4}, {:.4}) .. ({:.4}, {:.4}, {:.4}) m{}",
                b.name,
                b.bbox_min[0],
                b.bbox_min[1],
                b.bbox_min[2],
                b.bbox_max[0],
                b.bbox_max[1],
                b.bbox_max[2],
                b.mass.map(|m| format!(", mass {m} kg")).unwrap_or_default()
            );
            for f in &b.mesh_files {
                println!("    mesh: {f}");
            }
            for w in &b.warnings {
                println!("    warning: {w}");
            }
        }
        if o.bodies
            .iter()
            .any(|b| b.center_of_mass_source == "inertial")
        {
            println!("* centre of mass from <inertial>");
        }
    }
}

/// The schema, units and product tree of a STEP file, with the chord tolerance of each body.
fn print_step(s: &part::StepInfo, bodies: &[BodyOut]) {
    println!("schema: {}", s.schema);
    let units: Vec<String> = s
        .units
        .iter()
        .map(|u| format!("{} (= {} m)", u.name, u.metres))
        .collect();
    println!("length units: {}", units.join(", "));
    println!(
        "{} solid(s), {} placed instance(s); product tree:",
        s.solids,
        s.bodies.len()
    );
    fn node(n: &part::step::ProductNode, depth: usize, s: &part::StepInfo, bodies: &[BodyOut]) {
        let indent = "  ".repeat(depth + 1);
        if n.name == n.product {
            println!("{indent}{}", n.name);
        } else {
            println!("{indent}{} ({})", n.name, n.product);
        }
        for &i in &n.bodies {
            if let (Some(b), Some(sb)) = (bodies.get(i), s.bodies.get(i)) {
                println!(
                    "{indent}  body {}: {}, chord {:.4} mm{}",
                    b.name,
                    sb.solid,
                    sb.tolerance * 1e3,
                    sb.color
                        .map(|c| format!(", colour {}", clampwise::doc::layout::hex_color(&c)))
                        .unwrap_or_default()
                );
            }
        }
        for c in &n.children {
            node(c, depth + 1, s, bodies);
        }
    }
    for r in &s.products {
        node(r, 0, s, bodies);
    }
}
