//! `clampwise cover`: randomized cover synthesis (MinCover / MaxScale, thesis chapter 4).
//!
//! INPUT is a wrench set (`clampwise.wrenches/1`: `{"dim", "points", "groups"?}`, one
//! candidate per group, or per point without groups) or a grasp document
//! (`clampwise.grasp/1`) whose contacts are the candidates (each contact's friction-cone
//! wrenches form one candidate).

use std::path::{Path, PathBuf};

use clampwise::doc::wrenches::{WrenchesDoc, WRENCHES_FORMAT};
use clampwise::synth::cover::{
    self, oracle::recheck_quality, Candidates, CoverMeasure, CoverOptions, CoverResult, OracleKind,
};
use clampwise::{Error, Result};
use nalgebra::DVector;
use serde::Serialize;

use super::Outcome;

/// Arguments of `clampwise cover`.
#[derive(clap::Args)]
#[command(group(clap::ArgGroup::new("goal").required(true).args(["quality", "size"])))]
pub struct Args {
    /// Wrench set (`clampwise.wrenches/1`) or grasp document (`clampwise.grasp/1`).
    input: PathBuf,
    /// MinCover: the quality ρ₀ the cover must reach.
    #[arg(long)]
    quality: Option<f64>,
    /// MaxScale: the cover size c to optimize for (the cover found has at most about
    /// 4cd ln c candidates before pruning).
    #[arg(long)]
    size: Option<usize>,
    /// The set L to scale: ball, ball-k, nasty (the candidates' own wrenches), task
    /// (the --load wrenches), axes.
    #[arg(long, default_value = "ball")]
    measure: String,
    /// A load wrench for `--measure task` (comma-separated, d numbers; repeat for more).
    #[arg(long = "load")]
    loads: Vec<String>,
    /// FIND BAD FACET implementation: engine (default; the measures module's polytope
    /// engine) or lp-ray (one LP per vertex of L; polytope measures).
    #[arg(long, default_value = "engine")]
    oracle: String,
    /// Seed of the random generator.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Print exactly one JSON object on stdout.
    #[arg(long)]
    json: bool,
}

/// The JSON output.
#[derive(Serialize)]
struct Output<'a> {
    mode: &'static str,
    found: bool,
    indices: &'a [usize],
    size: usize,
    size_before_pruning: usize,
    indices_before_pruning: &'a [usize],
    quality: f64,
    quality_exact: bool,
    quality_before_pruning: f64,
    quality_of_all: f64,
    target: Option<f64>,
    requested_size: Option<usize>,
    measure: &'a str,
    dim: usize,
    candidates: usize,
    c: usize,
    bound: f64,
    iterations: usize,
    successful_iterations: usize,
    rounds: &'a [cover::RoundReport],
    oracle: &'a str,
    seed: u64,
}

/// Runs `clampwise cover`.
pub fn run(args: Args) -> Result<Outcome> {
    use clampwise::limits;
    if let Some(q) = args.quality {
        if q <= 0.0 {
            return Err(clampwise::Error::Usage(format!(
                "--quality: is {q}; give a quality target > 0"
            )));
        }
        limits::flag_in_range("--quality", q, 0.0, limits::MAX_QUALITY)?;
    }
    if let Some(c) = args.size {
        limits::flag_count("--size", c, 1, limits::MAX_ELEMENTS)?;
    }
    let (cands, block, doc_loads) = read_candidates(&args.input)?;
    let file = args.input.display().to_string();
    let loads = parse_loads(&args.loads, cands.dim)?.or(doc_loads);
    let measure = match args.measure.as_str() {
        "ball" => CoverMeasure::Ball,
        "ball-k" => CoverMeasure::BallK { block },
        "nasty" => CoverMeasure::Nasty,
        "axes" => CoverMeasure::Axes,
        "task" => CoverMeasure::Task(loads.ok_or_else(|| {
            Error::Usage("--measure task needs load wrenches: --load fx,fy,... (repeatable)".into())
        })?),
        other => {
            return Err(Error::Usage(format!(
                "unknown measure {other:?}: use ball, ball-k, nasty, task or axes"
            )))
        }
    };
    let oracle = match args.oracle.as_str() {
        "engine" => OracleKind::Engine,
        "lp-ray" => OracleKind::LpRay,
        other => {
            return Err(Error::Usage(format!(
                "unknown oracle {other:?}: use engine or lp-ray"
            )))
        }
    };
    let opts = CoverOptions {
        seed: args.seed,
        oracle,
        ..CoverOptions::default()
    };
    // Bad candidates or parameters are the input's fault (exit 2); a failed solver is not
    // (exit 3).
    let usage = |e: cover::CoverError| match e {
        cover::CoverError::Oracle(f) => Error::from(f),
        e => Error::Usage(format!("{file}: {e}")),
    };
    let (mode, res): (&str, CoverResult) = match (args.quality, args.size) {
        (Some(q), None) => (
            "min-cover",
            cover::min_cover(&cands, &measure, q, &opts).map_err(usage)?,
        ),
        (None, Some(c)) => (
            "max-scale",
            cover::max_scale(&cands, &measure, c, &opts).map_err(usage)?,
        ),
        _ => {
            return Err(Error::Usage(
                "give exactly one of --quality R or --size C".into(),
            ))
        }
    };
    // Recompute the quality of the returned cover from scratch with the measures module.
    let target = measure.target(&cands).map_err(usage)?;
    let (quality, quality_exact) = if res.found {
        let (q, exact) =
            recheck_quality(&cands.points_of(&res.indices), &target, Some(res.quality))?;
        (cover::finite(q), exact)
    } else {
        (0.0, true)
    };
    let quality_before = if res.found {
        cover::finite(
            recheck_quality(
                &cands.points_of(&res.indices_before_pruning),
                &target,
                Some(res.quality_before_pruning),
            )?
            .0,
        )
    } else {
        0.0
    };
    let out = Output {
        mode,
        found: res.found,
        indices: &res.indices,
        size: res.indices.len(),
        size_before_pruning: res.indices_before_pruning.len(),
        indices_before_pruning: &res.indices_before_pruning,
        quality,
        quality_exact,
        quality_before_pruning: quality_before,
        quality_of_all: res.quality_of_all,
        target: args.quality,
        requested_size: args.size,
        measure: measure.name(),
        dim: cands.dim,
        candidates: cands.len(),
        c: res.c,
        bound: res.bound,
        iterations: res.iterations,
        successful_iterations: res.successful_iterations,
        rounds: &res.rounds,
        oracle: &args.oracle,
        seed: args.seed,
    };
    if args.json {
        super::print_json(&out)?;
    } else if res.found {
        println!(
            "{mode}: {} of {} candidates (before pruning {}), {} quality {quality:.6}",
            out.size, out.candidates, out.size_before_pruning, out.measure
        );
        println!("indices: {:?}", res.indices);
        println!(
            "FIND COVER: c = {}, bound 4cd ln c = {:.1}, {} iterations ({} successful), seed {}",
            res.c, res.bound, res.iterations, res.successful_iterations, args.seed
        );
    }
    if !res.found {
        let msg = match args.quality {
            Some(q) => format!(
                "no cover exists among these candidates: all {} together reach {} quality {:.6}, below the target {q}",
                cands.len(),
                measure.name(),
                res.quality_of_all
            ),
            None => format!(
                "no cover exists among these candidates: all {} together reach {} quality {:.6} (not in closure)",
                cands.len(),
                measure.name(),
                res.quality_of_all
            ),
        };
        if args.json {
            eprintln!("{msg}");
        } else {
            println!("{msg}");
        }
        return Ok(Outcome::NoSolution);
    }
    Ok(Outcome::Success)
}

fn parse_loads(loads: &[String], dim: usize) -> Result<Option<Vec<DVector<f64>>>> {
    if loads.is_empty() {
        return Ok(None);
    }
    let mut out = Vec::new();
    for (i, s) in loads.iter().enumerate() {
        let v: std::result::Result<Vec<f64>, _> =
            s.split(',').map(|x| x.trim().parse::<f64>()).collect();
        match v {
            Ok(v)
                if v.len() == dim
                    && v.iter().all(|x| {
                        x.is_finite() && x.abs() <= clampwise::limits::MAX_ABS_LOAD
                    }) =>
            {
                out.push(DVector::from_vec(v))
            }
            _ => {
                return Err(Error::Usage(format!(
                    "--load #{}: {s:?} must be {dim} comma-separated finite numbers of magnitude at most {:e}",
                    i + 1,
                    clampwise::limits::MAX_ABS_LOAD
                )))
            }
        }
    }
    Ok(Some(out))
}

type Loaded = (Candidates, usize, Option<Vec<DVector<f64>>>);

fn read_candidates(path: &Path) -> Result<Loaded> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    let value: serde_json::Value = serde_json::from_str(&text).map_err(|e| {
        Error::input(
            path,
            format!("line {}, column {}", e.line(), e.column()),
            e.to_string(),
        )
    })?;
    let is_wrenches = value.get("points").is_some()
        || value.get("format").and_then(|f| f.as_str()) == Some(WRENCHES_FORMAT);
    if is_wrenches {
        return read_wrenches(&text, path);
    }
    let doc = clampwise::doc::GraspDoc::from_json(&text, path)?;
    let sys = clampwise::wrench::grasp::Grasp::new(&doc, path, None)?.system;
    let block = sys.space.block_dim();
    let cands = Candidates::new(sys.dim, sys.contacts)
        .map_err(|e| Error::input(path, "contacts", e.to_string()))?;
    Ok((cands, block, None))
}

fn read_wrenches(text: &str, path: &Path) -> Result<Loaded> {
    let doc = WrenchesDoc::from_str(text, path)?;
    let groups: Vec<Vec<DVector<f64>>> = doc
        .candidates()
        .iter()
        .map(|g| {
            g.iter()
                .map(|&i| DVector::from_vec(doc.points[i].clone()))
                .collect()
        })
        .collect();
    let block = if doc.dim % 6 == 0 { 6 } else { 3 };
    let cands = Candidates::new(doc.dim, groups)
        .map_err(|e| Error::input(path, "points", e.to_string()))?;
    Ok((cands, block, None))
}
