//! `clampwise measure`: the quality of a given grasp.
//!
//! A grasp that is not in force closure is a measurement, not an error: the value is 0,
//! `closure` is false, the exit code is 0, and the JSON carries a separating direction.
//! (The `task` measure may be positive without closure: loads such as gravity can be
//! resisted by a grasp that does not immobilize the part.)
//!
//! Coordinates of a grasp that names a part are in the part's loaded unit (metres).

use std::path::{Path, PathBuf};

use clampwise::doc::grasp::{ForceModelName, GraspDoc};
use clampwise::limits::MAX_ABS_LOAD;
use clampwise::measure::polytope::{
    boundary_wrenches, mesh_boundary_wrenches, polygon_boundary_wrenches,
};
use clampwise::measure::{self, ForceModel, MeasureKind, MeasureOptions, Tolerance};
use clampwise::wrench::grasp::{Grasp, GraspPart};
use clampwise::wrench::{ConeApprox, Space};
use clampwise::{Error, Result};
use nalgebra::{DVector, Point3, Vector3};
use serde_json::Value;

use super::{frames_json, point_json, OneOrMany, Outcome};

/// Arguments of `clampwise measure`.
#[derive(clap::Args)]
pub struct Args {
    /// The grasp document (`clampwise.grasp/1`, JSON). Not needed with `--batch`.
    grasp: Option<PathBuf>,
    /// Which measure.
    #[arg(long, value_enum, default_value = "ball")]
    measure: MeasureKind,
    /// Force model (default: the document's, else sum).
    #[arg(long, value_enum)]
    force_model: Option<ForceModelName>,
    /// The part (URDF, STL, OBJ, or a planar profile .json/.dxf), overriding the
    /// document's `part`: its boundary for `nasty`, default torque references and ℓ.
    #[arg(long)]
    part: Option<PathBuf>,
    /// Relative gap at which the engine may stop (default: exact). The result then
    /// carries certified lower and upper bounds.
    #[arg(long)]
    tolerance: Option<f64>,
    /// Load wrenches for `task`: a JSON file with an array of wrenches (or
    /// `{"loads": [...]}`), each per body block, torques in force × length units.
    #[arg(long)]
    loads: Option<PathBuf>,
    /// A load wrench for `task`, e.g. "0,0,-1,0,0,0" (repeatable).
    #[arg(long, allow_hyphen_values = true)]
    wrench: Vec<String>,
    /// Print exactly one JSON object on stdout.
    #[arg(long)]
    json: bool,
    /// Evaluate every grasp document of a JSON-lines file (one per line) in parallel;
    /// prints one JSON result per line, in order (a bad line gives an error object).
    #[arg(long)]
    batch: Option<PathBuf>,
}

/// Runs `clampwise measure`.
pub fn run(args: Args) -> Result<Outcome> {
    let kind = args.measure;
    if let Some(t) = args.tolerance {
        if !(0.0..1.0).contains(&t) {
            return Err(Error::Usage(format!(
                "--tolerance {t}: give a relative gap in [0, 1), e.g. 1e-3"
            )));
        }
    }
    let cli_loads = cli_loads(&args)?;
    if let Some(batch) = &args.batch {
        if args.grasp.is_some() {
            return Err(Error::Usage(
                "give either a grasp document or --batch FILE, not both".into(),
            ));
        }
        let loads = cli_loads.as_deref();
        return super::run_jsonl(batch, |doc, name, base| {
            Ok((
                evaluate(doc, name, base, &args, kind, loads)?,
                Outcome::Success,
            ))
        });
    }
    let Some(path) = &args.grasp else {
        return Err(Error::Usage(
            "missing grasp document (clampwise measure GRASP.json, or --batch FILE.jsonl)".into(),
        ));
    };
    let doc = GraspDoc::read(path)?;
    let base = path.parent().map(Path::to_path_buf).unwrap_or_default();
    let v = super::json_object(&evaluate(
        &doc,
        path,
        &base,
        &args,
        kind,
        cli_loads.as_deref(),
    )?)?;
    if args.json {
        super::print_json(&v)?;
    } else {
        print_human(&v);
    }
    Ok(Outcome::Success)
}

/// Loads from `--loads` and `--wrench`, raw (per block, torques not yet divided by ℓ).
fn cli_loads(args: &Args) -> Result<Option<Vec<Vec<f64>>>> {
    let mut out = Vec::new();
    if let Some(p) = &args.loads {
        let text = std::fs::read_to_string(p).map_err(|e| Error::io(p, e))?;
        let v: Value = serde_json::from_str(&text).map_err(|e| {
            Error::input(
                p,
                format!("line {}, column {}", e.line(), e.column()),
                e.to_string(),
            )
        })?;
        let arr = match &v {
            Value::Array(a) => a.clone(),
            Value::Object(o) => match o.get("loads") {
                Some(Value::Array(a)) => a.clone(),
                _ => {
                    return Err(Error::input(p, "loads", "missing array `loads`")
                        .with_hint("write [[fx, fy, fz, tx, ty, tz], ...] or {\"loads\": [...]}"))
                }
            },
            _ => return Err(Error::input(p, "", "expected an array of wrenches")),
        };
        for (i, w) in arr.iter().enumerate() {
            let nums: Option<Vec<f64>> = w
                .as_array()
                .map(|a| a.iter().map(|x| x.as_f64()).collect::<Option<Vec<f64>>>())
                .unwrap_or(None);
            match nums {
                Some(n) if n.iter().all(|x| x.is_finite() && x.abs() <= MAX_ABS_LOAD) => {
                    out.push(n)
                }
                _ => {
                    return Err(Error::input(
                        p,
                        format!("loads[{i}]"),
                        format!(
                            "not an array of finite numbers of magnitude at most {MAX_ABS_LOAD:e}"
                        ),
                    ))
                }
            }
        }
    }
    for (i, s) in args.wrench.iter().enumerate() {
        let n: std::result::Result<Vec<f64>, _> =
            s.split(',').map(|x| x.trim().parse::<f64>()).collect();
        match n {
            Ok(n) if n.iter().all(|x| x.is_finite() && x.abs() <= MAX_ABS_LOAD) => out.push(n),
            _ => {
                return Err(Error::Usage(format!(
                    "--wrench #{}: {s:?} is not a comma-separated list of finite numbers of magnitude at most {MAX_ABS_LOAD:e}",
                    i + 1
                )))
            }
        }
    }
    Ok(if out.is_empty() { None } else { Some(out) })
}

fn vec3(v: &[f64]) -> Vector3<f64> {
    Vector3::new(
        v.first().copied().unwrap_or(0.0),
        v.get(1).copied().unwrap_or(0.0),
        v.get(2).copied().unwrap_or(0.0),
    )
}

/// What `clampwise measure --json` prints.
#[derive(serde::Serialize)]
struct MeasureJson {
    /// The measure's name.
    measure: &'static str,
    /// The force model's name.
    force_model: &'static str,
    /// The value (the lower bound when not exact).
    value: f64,
    /// Certified lower bound.
    lower: f64,
    /// Certified upper bound.
    upper: f64,
    /// Relative gap between the bounds.
    gap: f64,
    /// Whether the bounds meet.
    exact: bool,
    /// Force closure.
    closure: bool,
    /// Torque reference(s).
    torque_reference: OneOrMany<Vec<f64>>,
    /// Characteristic length(s).
    characteristic_length: OneOrMany<f64>,
    /// Friction discretization loss factor.
    loss_factor: f64,
    /// Points per friction cone.
    cone_points: usize,
    /// Cone discretization.
    cone_approx: ConeApprox,
    /// Iterations of the engine.
    iterations: usize,
    /// How the value was computed.
    method: &'static str,
    /// Dimension of the wrench space.
    dim: usize,
    /// Number of bodies.
    bodies: usize,
    /// Number of contacts.
    contacts: usize,
    /// Number of wrenches.
    wrenches: usize,
    /// The optimal torque reference point(s) of the ellipsoid measure.
    #[serde(skip_serializing_if = "Option::is_none")]
    reference_point: Option<OneOrMany<Vec<f64>>>,
    /// A direction separating 0 from the wrenches when not in closure.
    #[serde(skip_serializing_if = "Option::is_none")]
    separating_direction: Option<Vec<f64>>,
}

/// Measures one grasp document; `base` resolves its relative part path.
fn evaluate(
    doc: &GraspDoc,
    file: &Path,
    base: &Path,
    args: &Args,
    kind: MeasureKind,
    cli_loads: Option<&[Vec<f64>]>,
) -> Result<MeasureJson> {
    let g = Grasp::load(doc, file, base, args.part.as_deref())?;
    for w in &g.warnings {
        eprintln!("warning: {w}");
    }
    let (sys, frames, friction, loaded) = (&g.system, &g.frames, &g.friction, &g.part);
    let model = ForceModel::of_grasp(doc, file, args.force_model)?;
    let b = doc.space.block_dim();
    let k = sys.bodies;
    let mut opts = MeasureOptions {
        model: Some(model),
        tolerance: args
            .tolerance
            .map(Tolerance::with_rel_gap)
            .unwrap_or_default(),
        ..MeasureOptions::default()
    };
    if kind == MeasureKind::Nasty {
        opts.boundary = Some(match &loaded {
            Some(GraspPart::Bodies(bs)) => {
                if bs.len() < k {
                    return Err(Error::input(
                        file,
                        "contacts",
                        format!("the grasp uses {k} bodies but the part has {}", bs.len()),
                    ));
                }
                (0..k)
                    .map(|i| mesh_boundary_wrenches(&bs[i].mesh, i, k, &frames[i]))
                    .collect()
            }
            Some(GraspPart::Profile(poly)) => {
                vec![polygon_boundary_wrenches(poly, 0, k, &frames[0])]
            }
            None => {
                let Some(bp) = &doc.boundary else {
                    return Err(Error::input(
                        file,
                        "part",
                        "the nasty measure needs the part's boundary",
                    )
                    .with_hint(
                        "give --part PART, a `part` in the document, or `boundary` points",
                    ));
                };
                let dim = if doc.space == Space::Planar { 2 } else { 3 };
                let mut per: Vec<Vec<(Point3<f64>, Vector3<f64>)>> = vec![Vec::new(); k];
                for (i, p) in bp.iter().enumerate() {
                    let ok = p.point.len() == dim
                        && p.normal.len() == dim
                        && p.point.iter().chain(&p.normal).all(|x| x.is_finite())
                        && p.body < k
                        && vec3(&p.normal).norm() > 0.0;
                    if !ok {
                        return Err(Error::input(
                            file,
                            format!("boundary[{i}]"),
                            format!("needs {dim} finite coordinates in point and normal (non-zero), and a body index below {k}"),
                        ));
                    }
                    per[p.body].push((Point3::from(vec3(&p.point)), vec3(&p.normal).normalize()));
                }
                per.iter()
                    .enumerate()
                    .map(|(i, pts)| boundary_wrenches(doc.space, pts, i, k, &frames[i]))
                    .collect()
            }
        });
    }
    if kind == MeasureKind::Task {
        let raw: Vec<Vec<f64>> = match (cli_loads, &doc.loads) {
            (Some(l), _) => l.to_vec(),
            (None, Some(l)) => l.clone(),
            _ => {
                return Err(
                    Error::input(file, "loads", "the task measure needs load wrenches").with_hint(
                        "give --loads FILE, --wrench \"fx,fy,...\" or `loads` in the document",
                    ),
                )
            }
        };
        let mut loads = Vec::with_capacity(raw.len());
        for (i, w) in raw.iter().enumerate() {
            if w.len() != b * k || !w.iter().all(|x| x.is_finite()) {
                return Err(Error::input(
                    file,
                    format!("loads[{i}]"),
                    format!(
                        "has {} components; this grasp needs {} finite numbers ({b} per body)",
                        w.len(),
                        b * k
                    ),
                ));
            }
            let mut v = DVector::from_column_slice(w);
            for (bi, fr) in frames.iter().enumerate() {
                let o = bi * b;
                let t0 = if b == 3 { 2 } else { 3 };
                for j in t0..b {
                    v[o + j] /= fr.characteristic_length;
                }
            }
            loads.push(v);
        }
        opts.loads = Some(loads);
    }
    let r = measure::measure(kind, sys, &opts).map_err(|e| match e {
        measure::MeasureError::Solver { .. } => Error::Numeric {
            routine: "measure",
            message: e.to_string(),
        },
        other => Error::input(file, "", other.to_string()),
    })?;
    for n in &r.notes {
        eprintln!("warning: {}: {n}", file.display());
    }
    let (torque_reference, characteristic_length) = frames_json(doc.space, frames);
    let reference_point = r.reference_offset.as_ref().map(|off| {
        OneOrMany::of(
            off.iter()
                .zip(frames)
                .map(|(c, f)| {
                    let cc = vec3(c) * f.characteristic_length;
                    point_json(doc.space, &(f.torque_reference + cc))
                })
                .collect(),
        )
    });
    Ok(MeasureJson {
        measure: kind.name(),
        force_model: r.force_model,
        value: r.bounds.value,
        lower: r.bounds.lower,
        upper: r.bounds.upper,
        gap: r.bounds.rel_gap(),
        exact: r.bounds.exact,
        closure: r.closure,
        torque_reference,
        characteristic_length,
        loss_factor: sys.loss_factor,
        cone_points: friction.cone_points,
        cone_approx: friction.approx,
        iterations: r.bounds.iterations,
        method: r.bounds.method,
        dim: sys.dim,
        bodies: sys.bodies,
        contacts: sys.contacts.len(),
        wrenches: sys.len(),
        reference_point,
        separating_direction: r.separating.as_ref().map(|s| s.as_slice().to_vec()),
    })
}

fn print_human(v: &Value) {
    let f = |k: &str| v.get(k).and_then(Value::as_f64).unwrap_or(0.0);
    println!(
        "{} ({}): {:.9}",
        v["measure"].as_str().unwrap_or(""),
        v["force_model"].as_str().unwrap_or(""),
        f("value")
    );
    if v["exact"].as_bool() == Some(true) {
        println!(
            "  exact (lower {:.12}, upper {:.12})",
            f("lower"),
            f("upper")
        );
    } else {
        println!(
            "  bounds: {:.9} ≤ value ≤ {:.9} (relative gap {:.2e})",
            f("lower"),
            f("upper"),
            f("gap")
        );
    }
    if v["closure"].as_bool() == Some(true) {
        println!("  force closure: yes");
    } else {
        println!("  force closure: NO (the part can move; measures needing closure are 0)");
    }
    println!(
        "  torque reference {}, characteristic length {}",
        v["torque_reference"], v["characteristic_length"]
    );
    if let Some(r) = v.get("reference_point") {
        println!("  optimal torque reference point {r}");
    }
    println!(
        "  friction loss factor {:.6} ({} cone points); {} iterations, {}",
        f("loss_factor"),
        v["cone_points"],
        v["iterations"],
        v["method"].as_str().unwrap_or("")
    );
}
