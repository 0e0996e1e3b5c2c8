//! `clampwise plan JOB.toml [-o OUTDIR] [--seed N] [--json]`: the main job.

use std::path::PathBuf;

use super::Outcome;
use clampwise::batch::scene_meshes;
use clampwise::doc::job::JobDoc;
use clampwise::fixture::plan::{plan, PlanOptions};
use clampwise::report::outputs::{status_name, write_outputs, OutputSet};
use clampwise::Result;

/// Arguments of `clampwise plan`.
#[derive(clap::Args)]
pub struct Args {
    /// The job document (`clampwise.job/1`, TOML).
    job: PathBuf,
    /// Output folder (default: the job's `outputs.dir`, else `out` beside the job file).
    #[arg(short = 'o', long = "out")]
    out: Option<PathBuf>,
    /// Seed of the randomized algorithms (overrides `goal.seed`).
    #[arg(long)]
    seed: Option<u64>,
    /// Print exactly one JSON object on stdout.
    #[arg(long)]
    json: bool,
    #[command(flatten)]
    step: super::step_args::StepBudgetArgs,
}

/// What `clampwise plan --json` prints.
#[derive(serde::Serialize)]
struct PlanJson<'a> {
    /// `feasible` or `infeasible`.
    status: &'static str,
    /// Why not, when infeasible.
    reason: &'a Option<String>,
    /// The headline quality (0 without a layout).
    quality: f64,
    /// Its certified bounds.
    quality_bounds: Option<[f64; 2]>,
    /// The measure's name.
    measure: &'static str,
    /// Elements chosen.
    elements: usize,
    /// Parts of the job.
    parts: usize,
    /// Bodies of the assembly.
    bodies: usize,
    /// Candidates screened.
    candidates: usize,
    /// Candidates dropped for interference.
    dropped_interference: usize,
    /// Dropped candidates by reason.
    dropped: &'a std::collections::BTreeMap<String, usize>,
    /// Twists the layout cannot stop.
    twists: &'a [clampwise::doc::layout::Twist],
    /// Warnings.
    warnings: &'a [String],
    /// Output files written, by name.
    outputs: std::collections::BTreeMap<String, String>,
    /// Seconds per stage.
    timings: std::collections::BTreeMap<String, f64>,
}

/// Runs `clampwise plan`.
pub fn run(args: Args) -> Result<Outcome> {
    let mut job = JobDoc::read(&args.job)?;
    args.step.overrides().apply(&mut job);
    let dir = args
        .job
        .parent()
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from("."));
    let out = match &args.out {
        Some(o) => o.clone(),
        None => dir.join(job.outputs.dir.as_deref().unwrap_or("out")),
    };
    let mut p = plan(
        &job,
        &args.job,
        &PlanOptions {
            seed: args.seed,
            layout_dir: Some(out.clone()),
        },
    )?;
    let t0 = std::time::Instant::now();
    let meshes = scene_meshes(&p.assembly_meshes);
    let set = OutputSet {
        layout: &p.layout,
        program: p.program.as_deref(),
        meshes: &meshes,
    };
    let written = write_outputs(&set, &out)?;
    p.timings
        .push(("outputs".into(), t0.elapsed().as_secs_f64()));

    let q = p.layout.quality.as_ref();
    let dropped: usize = p.layout.dropped.values().sum();
    if args.json {
        let v = PlanJson {
            status: status_name(p.feasible),
            reason: &p.layout.reason,
            quality: q.map_or(0.0, |q| q.value),
            quality_bounds: q.map(|q| [q.lower, q.upper]),
            measure: job.mechanics.measure.name(),
            elements: p.chosen.len(),
            parts: job.parts.len(),
            bodies: p.body_names.len(),
            candidates: p.layout.candidates,
            dropped_interference: dropped,
            dropped: &p.layout.dropped,
            twists: &p.layout.twists,
            warnings: &p.layout.warnings,
            outputs: written
                .iter()
                .map(|w| (w.clone(), out.join(w).display().to_string()))
                .collect(),
            timings: p.timings.iter().cloned().collect(),
        };
        super::print_json(&super::json_object(&v)?)?;
    } else {
        println!(
            "{}: {} — {} element(s) on {} for {} part(s) ({} bodies)",
            p.layout.job,
            status_name(p.feasible),
            p.chosen.len(),
            p.kit.name,
            job.parts.len(),
            p.body_names.len()
        );
        if let Some(q) = q {
            println!(
                "quality: {} = {:.6} (bounds [{:.6}, {:.6}], {}, force model {:?})",
                job.mechanics.measure.name(),
                q.value,
                q.lower,
                q.upper,
                if q.exact {
                    "exact".to_string()
                } else if q.upper > 0.0 && q.upper < 1e300 {
                    format!(
                        "certified, a relative gap of {:.1} %",
                        100.0 * (q.upper - q.lower) / q.upper
                    )
                } else {
                    "certified lower bound".to_string()
                },
                q.force_model
            );
        }
        if let Some(r) = &p.layout.reason {
            println!("reason: {r}");
        }
        for t in &p.layout.twists {
            println!("  body {} can move along {:?}", t.body, t.twist);
        }
        println!(
            "candidates: {} generated, {} dropped for interference",
            p.layout.candidates, dropped
        );
        for ft in &p.layout.force_targets {
            println!(
                "load {}: max utilization {:.3}{}",
                ft.load,
                ft.utilization,
                if ft.feasible {
                    ""
                } else {
                    " (exceeds a rating)"
                }
            );
        }
        for w in &p.layout.warnings {
            println!("warning: {w}");
        }
        for f in &written {
            println!("wrote {}", out.join(f).display());
        }
    }
    Ok(if p.feasible {
        Outcome::Success
    } else {
        Outcome::NoSolution
    })
}
