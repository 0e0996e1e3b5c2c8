//! `clampwise batch INPUTS... [-o OUTDIR] [-j N] [--template JOB.toml] [--shard I/N]
//! [--resume] [--json]` and `clampwise batch --merge SHARD_DIRS... -o OUTDIR`.

use std::path::PathBuf;
use std::sync::atomic::{AtomicUsize, Ordering};

use super::Outcome;
use clampwise::batch::{self, inputs, summary, BatchOptions, JobStatus, Shard};
use clampwise::error::Problem;
use clampwise::{Error, Result};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

const AFTER_HELP: &str = "\
Inputs: job documents (.toml), part files (.step .stp .urdf .stl .obj .dxf, planned with
--template; .gltf .glb .json when named explicitly), or folders (their files with those
extensions, sorted, not recursive). Each job writes OUTDIR/<name>/ (layout.json, layout.svg,
layout.usda, program.ngc, report.html as `clampwise plan` does, and batch.json); OUTDIR
gets summary.csv, summary.json, index.html, shard.json and timings.csv.

Exit codes (the worst job decides, as if each job ran as `clampwise plan`):
  0  every job is ok
  1  some job is infeasible (no layout reaches the goal), none failed
  2  some job failed on bad input (its row in summary.csv says why), or bad usage
     (then nothing ran and no summary is written)
  3  some job hit an internal failure (numerical failure or panic: a bug to report)

Shards: --shard I/N plans the inputs at positions p (0-based, sorted by path) with
p mod N = I-1; `clampwise batch --merge DIR1 DIR2 ... -o OUT` joins the shard folders into
the same files an unsharded run writes. Spec: formats/batch.md.";

/// Arguments of `clampwise batch`.
#[derive(clap::Args)]
#[command(after_help = AFTER_HELP)]
pub struct Args {
    /// Job documents, part files or folders (with --merge: the shards' output folders).
    #[arg(required = true, value_name = "INPUTS")]
    inputs: Vec<PathBuf>,
    /// Output folder.
    #[arg(short = 'o', long = "out", default_value = "batch-out")]
    out: PathBuf,
    /// Worker threads (default: the available cores).
    #[arg(short = 'j', long = "jobs", value_name = "N")]
    jobs: Option<usize>,
    /// Template job for part files: its one part's source is replaced by each part file.
    #[arg(long, value_name = "JOB.toml")]
    template: Option<PathBuf>,
    /// Run share I of N of the sorted inputs (1 ≤ I ≤ N).
    #[arg(long, value_name = "I/N")]
    shard: Option<Shard>,
    /// Skip jobs whose outputs exist and whose input hashes match their stamp.
    #[arg(long)]
    resume: bool,
    /// Join the output folders of shards (given as INPUTS) into OUTDIR.
    #[arg(long, conflicts_with_all = ["jobs", "template", "shard", "resume"])]
    merge: bool,
    /// Print exactly one JSON object on stdout.
    #[arg(long)]
    json: bool,
    #[command(flatten)]
    step: super::step_args::StepBudgetArgs,
}

/// The outcome for an exit code, with the failed rows as the error (exit 2 or 3).
fn outcome(code: i32, rows: &[summary::JobRow], out: &std::path::Path) -> Result<Outcome> {
    let failed: Vec<Problem> = rows
        .iter()
        .filter(|r| r.status == JobStatus::Error)
        .map(|r| Problem {
            place: r.input.clone(),
            message: r.message.clone(),
        })
        .collect();
    let where_ = out.join("summary.csv");
    match code {
        0 => Ok(Outcome::Success),
        1 => Ok(Outcome::NoSolution),
        3 => Err(Error::numeric(
            "batch",
            format!(
                "{} job(s) failed, some with an internal error (a bug to report); see {}",
                failed.len(),
                where_.display()
            ),
        )),
        _ => Err(Error::Invalid {
            file: where_.display().to_string(),
            problems: failed,
        }),
    }
}

/// Runs `clampwise batch`.
pub fn run(args: Args) -> Result<Outcome> {
    if args.merge {
        return run_merge(&args);
    }
    let shard = args.shard.unwrap_or(Shard::ALL);
    let all = inputs::expand(&args.inputs, args.template.as_deref())?;
    let mine = inputs::take_shard(&all, shard).len();
    let opts = BatchOptions {
        out: args.out.clone(),
        threads: args.jobs,
        template: args.template.clone(),
        shard,
        resume: args.resume,
        step_budget: args.step.overrides(),
    };

    let bar = ProgressBar::with_draw_target(Some(mine as u64), ProgressDrawTarget::stderr());
    bar.set_style(
        ProgressStyle::with_template(
            "{elapsed_precise} [{bar:30}] {pos}/{len} jobs, {msg}, {per_sec}, {eta} left",
        )
        .unwrap_or_else(|_| ProgressStyle::default_bar())
        .progress_chars("=> "),
    );
    bar.set_message("0 failed");
    let failed = AtomicUsize::new(0);
    let infeasible = AtomicUsize::new(0);
    let progress = |r: &batch::JobResult| {
        match r.row.status {
            JobStatus::Error => {
                failed.fetch_add(1, Ordering::Relaxed);
            }
            JobStatus::Infeasible => {
                infeasible.fetch_add(1, Ordering::Relaxed);
            }
            JobStatus::Ok => {}
        }
        bar.set_message(format!(
            "{} infeasible, {} failed",
            infeasible.load(Ordering::Relaxed),
            failed.load(Ordering::Relaxed)
        ));
        bar.inc(1);
    };
    let run = batch::run_batch(&all, &opts, &progress);
    bar.finish_and_clear();
    let run = run?;
    let rows = run.rows();
    let s = summary::Summary::new(rows.clone());
    let code = s.exit_code;

    if args.json {
        let file = |name: &str| args.out.join(name).display().to_string();
        super::print_json(&super::json_object(&BatchJson {
            out: args.out.display().to_string(),
            shard: shard.to_string(),
            inputs: run.total_inputs,
            jobs: s.jobs,
            ok: s.ok,
            infeasible: s.infeasible,
            error: s.error,
            planned: run.planned(),
            resumed: run.resumed(),
            threads: run.threads,
            seconds: run.seconds,
            exit_code: code,
            summary: SummaryFiles {
                csv: file("summary.csv"),
                json: file("summary.json"),
                index: file("index.html"),
            },
            failures: s
                .rows
                .iter()
                .filter(|r| r.status == JobStatus::Error)
                .map(|r| Failure {
                    input: &r.input,
                    code: r.code,
                    message: &r.message,
                })
                .collect(),
        })?)?;
    } else {
        println!(
            "batch {shard} of {} input(s): {} job(s), {} ok, {} infeasible, {} error(s); {} planned, {} resumed; {:.1} s on {} thread(s)",
            run.total_inputs,
            s.jobs,
            s.ok,
            s.infeasible,
            s.error,
            run.planned(),
            run.resumed(),
            run.seconds,
            run.threads
        );
        for r in s.rows.iter().filter(|r| r.status == JobStatus::Infeasible) {
            println!("infeasible: {}: {}", r.input, r.message);
        }
        for r in s.rows.iter().filter(|r| r.status == JobStatus::Error) {
            println!("error: {}: {}", r.input, r.message);
        }
        println!("wrote {}", args.out.join("summary.csv").display());
        println!("wrote {}", args.out.join("summary.json").display());
        println!("wrote {}", args.out.join("index.html").display());
    }
    outcome(code, &s.rows, &args.out)
}

/// What `clampwise batch --json` prints.
#[derive(serde::Serialize)]
struct BatchJson<'a> {
    /// The output folder.
    out: String,
    /// The shard run, `I/N`.
    shard: String,
    /// Inputs found.
    inputs: usize,
    /// Jobs of this shard.
    jobs: usize,
    /// Jobs planned with a layout.
    ok: usize,
    /// Jobs without a solution.
    infeasible: usize,
    /// Jobs that failed.
    error: usize,
    /// Jobs planned in this run.
    planned: usize,
    /// Jobs resumed from an earlier run.
    resumed: usize,
    /// Worker threads.
    threads: usize,
    /// Wall-clock seconds.
    seconds: f64,
    /// The run's exit code.
    exit_code: i32,
    /// The summary files.
    summary: SummaryFiles,
    /// The failed jobs.
    failures: Vec<Failure<'a>>,
}

/// The summary files of a batch run.
#[derive(serde::Serialize)]
struct SummaryFiles {
    /// `summary.csv`.
    csv: String,
    /// `summary.json`.
    json: String,
    /// `index.html`.
    index: String,
}

/// One failed job of a batch run.
#[derive(serde::Serialize)]
struct Failure<'a> {
    /// The input.
    input: &'a str,
    /// Its exit code.
    code: i32,
    /// What went wrong.
    message: &'a str,
}

/// What `clampwise batch --merge --json` prints.
#[derive(serde::Serialize)]
struct MergeJson {
    /// The output folder.
    out: String,
    /// Shards merged.
    shards: usize,
    /// Jobs in all.
    jobs: usize,
    /// Jobs planned with a layout.
    ok: usize,
    /// Jobs without a solution.
    infeasible: usize,
    /// Jobs that failed.
    error: usize,
    /// Job folders copied.
    copied: usize,
    /// The merged run's exit code.
    exit_code: i32,
}

/// `clampwise batch --merge SHARD_DIRS... -o OUTDIR`.
fn run_merge(args: &Args) -> Result<Outcome> {
    let m = summary::merge(&args.inputs, &args.out)?;
    let s = &m.summary;
    if args.json {
        super::print_json(&super::json_object(&MergeJson {
            out: args.out.display().to_string(),
            shards: args.inputs.len(),
            jobs: s.jobs,
            ok: s.ok,
            infeasible: s.infeasible,
            error: s.error,
            copied: m.copied,
            exit_code: s.exit_code,
        })?)?;
    } else {
        println!(
            "merged {} shard(s): {} job(s), {} ok, {} infeasible, {} error(s); {} job folder(s) copied",
            args.inputs.len(),
            s.jobs,
            s.ok,
            s.infeasible,
            s.error,
            m.copied
        );
        println!("wrote {}", args.out.join("summary.csv").display());
        println!("wrote {}", args.out.join("summary.json").display());
        println!("wrote {}", args.out.join("index.html").display());
    }
    outcome(s.exit_code, &s.rows, &args.out)
}
