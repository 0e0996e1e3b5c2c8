//! `clampwise grasp3`: the optimal three-finger frictionless grasp of a planar polygon
//! (thesis §3.2–3.3).

use super::Outcome;
use clampwise::synth::grasp3::{
    optimal_grasps, FeasibleSegment, ForceModel, Grasp3Options, Grasp3Result, Method,
};
use clampwise::{Error, Result};
use std::path::{Path, PathBuf};

/// Arguments of `clampwise grasp3`.
#[derive(clap::Args)]
pub struct Args {
    /// The profile: polygon JSON (`clampwise.polygon/1`) or DXF; or a part (STL/OBJ/URDF),
    /// cut by the plane at `--z`.
    polygon: PathBuf,
    /// Report every optimal edge triple, not just one.
    #[arg(long)]
    all: bool,
    /// Force model for the reported quality: `sum` (ρ = cos(α_max/2)) or `max` (ρ = sin α_max).
    #[arg(long, value_enum, default_value = "sum")]
    force_model: ForceModel,
    /// Only these boundary pieces may carry fingers: a JSON list `[[edge, t0, t1], ...]`
    /// (fractions 0 ≤ t0 ≤ t1 ≤ 1 along edge `edge`, which runs from vertex `edge` to
    /// vertex `edge+1`), given inline or as the path of a file holding it.
    #[arg(long, value_name = "SEGMENTS")]
    feasible: Option<String>,
    /// Algorithm: the O(n² log n) arrangement sweep or the O(n³) enumeration.
    #[arg(long, value_enum, default_value = "sweep")]
    method: Method,
    /// Height (metres, part frame) of the cutting plane when POLYGON is a 3-D part; the
    /// middle of the part when absent.
    #[arg(long, value_name = "HEIGHT")]
    z: Option<f64>,
    /// Print exactly one JSON object on stdout.
    #[arg(long)]
    json: bool,
}

/// Parses `--feasible`: inline JSON or a file holding it.
fn parse_feasible(spec: &str) -> Result<Vec<FeasibleSegment>> {
    let trimmed = spec.trim_start();
    let (text, file) = if trimmed.starts_with('[') {
        (spec.to_string(), "--feasible".to_string())
    } else {
        let path = Path::new(spec);
        let text = std::fs::read_to_string(path).map_err(|e| Error::Io {
            path: path.to_path_buf(),
            source: e,
        })?;
        (text, spec.to_string())
    };
    let hint = "write a JSON list of [edge, t0, t1] triples, e.g. [[0, 0.1, 0.9], [2, 0, 1]]";
    let value: serde_json::Value = serde_json::from_str(&text).map_err(|e| {
        Error::input(&file, format!("line {}", e.line()), e.to_string()).with_hint(hint)
    })?;
    let list = value
        .as_array()
        .ok_or_else(|| Error::input(&file, "", "expected a JSON list").with_hint(hint))?;
    let mut out = Vec::with_capacity(list.len());
    for (k, item) in list.iter().enumerate() {
        let bad =
            || Error::input(&file, format!("[{k}]"), "expected [edge, t0, t1]").with_hint(hint);
        let a = item.as_array().ok_or_else(bad)?;
        if a.len() != 3 {
            return Err(bad());
        }
        let edge = a[0].as_u64().ok_or_else(bad)? as usize;
        let t0 = a[1].as_f64().ok_or_else(bad)?;
        let t1 = a[2].as_f64().ok_or_else(bad)?;
        out.push(FeasibleSegment { edge, t0, t1 });
    }
    Ok(out)
}

/// Runs `clampwise grasp3`.
pub fn run(args: Args) -> Result<Outcome> {
    let poly = clampwise::part::load_profile_or_section(&args.polygon, args.z)?;
    let feasible = match &args.feasible {
        Some(s) => Some(parse_feasible(s)?),
        None => None,
    };
    let opts = Grasp3Options {
        method: args.method,
        all: args.all,
        force_model: args.force_model,
        feasible,
    };
    let file = args
        .feasible
        .clone()
        .unwrap_or_else(|| args.polygon.display().to_string());
    let res = optimal_grasps(&poly, &opts).map_err(|e| Error::input(&file, "", e.to_string()))?;
    if args.json {
        print_json_result(&args, &opts, &res, poly.len())?;
    } else {
        print_human(&opts, &res, poly.len());
    }
    Ok(if res.grasps.is_empty() {
        Outcome::NoSolution
    } else {
        Outcome::Success
    })
}

fn print_json_result(
    args: &Args,
    opts: &Grasp3Options,
    res: &Grasp3Result,
    n: usize,
) -> Result<()> {
    let mut obj = serde_json::Map::new();
    obj.insert("polygon".into(), args.polygon.display().to_string().into());
    obj.insert("vertices".into(), n.into());
    obj.insert("units".into(), "m".into());
    obj.insert("method".into(), opts.method.name().into());
    obj.insert(
        "force_model".into(),
        match opts.force_model {
            ForceModel::Sum => "sum",
            ForceModel::Max => "max",
        }
        .into(),
    );
    obj.insert("found".into(), (!res.grasps.is_empty()).into());
    if let Some(r) = &res.reason {
        obj.insert("reason".into(), r.clone().into());
    }
    let to_value = |g: &clampwise::synth::grasp3::Grasp3| -> Result<serde_json::Value> {
        serde_json::to_value(g).map_err(|e| Error::Usage(format!("cannot serialize output: {e}")))
    };
    if let Some(g) = res.grasps.first() {
        // The first (with --all: lowest edge triple) grasp at the top level.
        if let serde_json::Value::Object(m) = to_value(g)? {
            for (k, v) in m {
                obj.insert(k, v);
            }
        }
    }
    if opts.all {
        obj.insert("count".into(), res.grasps.len().into());
        obj.insert(
            "grasps".into(),
            serde_json::Value::Array(res.grasps.iter().map(to_value).collect::<Result<_>>()?),
        );
    }
    super::print_json(&serde_json::Value::Object(obj))
}

fn print_human(opts: &Grasp3Options, res: &Grasp3Result, n: usize) {
    if res.grasps.is_empty() {
        println!(
            "no three-finger grasp of positive quality for this {n}-gon: {}",
            res.reason.as_deref().unwrap_or("no reason recorded")
        );
        return;
    }
    let g = &res.grasps[0];
    println!(
        "optimal three-finger grasp ({} method, {} force model): rho = {:.6} (rho_con = {:.6}, rho_max = {:.6}, alpha_max = {:.4}°)",
        opts.method.name(),
        match opts.force_model {
            ForceModel::Sum => "sum",
            ForceModel::Max => "max",
        },
        g.rho,
        g.rho_con,
        g.rho_max,
        g.alpha_max.to_degrees()
    );
    let shown = if opts.all { res.grasps.len() } else { 1 };
    if opts.all {
        println!("{} optimal edge triples", res.grasps.len());
    }
    for g in res.grasps.iter().take(shown) {
        println!(
            "  edges {:?}: contacts ({:.6}, {:.6}) ({:.6}, {:.6}) ({:.6}, {:.6}) m; normals meet at ({:.6}, {:.6}); {}",
            g.edges,
            g.contacts[0][0],
            g.contacts[0][1],
            g.contacts[1][0],
            g.contacts[1][1],
            g.contacts[2][0],
            g.contacts[2][1],
            g.concurrency_point[0],
            g.concurrency_point[1],
            if g.immobilizing {
                "immobilizing (Thm 3.3.1)"
            } else {
                "not immobilizing"
            }
        );
    }
}
