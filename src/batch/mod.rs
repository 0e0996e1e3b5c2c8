//! Batch fixture design over many jobs (`clampwise batch`): job documents or bare part files
//! planned with a template job, in parallel on a pool of threads, each job in its own output
//! folder; one bad job never stops the others. The specification is `formats/batch.md`.
//!
//! - [`inputs`]: folder expansion, stable names, shards;
//! - [`summary`]: the summary rows and files (`summary.csv`, `summary.json`, `index.html`),
//!   and `--merge`;
//! - this module: running the jobs ([`run_batch`]), the per-job stamp that `--resume`
//!   checks, and the exit code of a batch ([`exit_code`]).

pub mod inputs;
pub mod summary;

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};
use std::time::Instant;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::doc::common::sha256_file;
use crate::doc::job::JobDoc;
use crate::error::Problem;
use crate::fixture::plan::{plan, PlanOptions};
use crate::part::TriMesh;
use crate::report::outputs::{status_name, write_outputs, OutputSet};
use crate::report::usd::SceneMesh;
use crate::{Error, Result};

pub use inputs::{BatchInput, InputKind, Shard};
pub use summary::{JobRow, JobStatus};

/// The bodies' meshes as the scene writer takes them.
pub fn scene_meshes(meshes: &[TriMesh]) -> Vec<SceneMesh> {
    meshes
        .iter()
        .map(|m| SceneMesh {
            points: m.vertices.iter().map(|p| [p.x, p.y, p.z]).collect(),
            triangles: m.triangles.clone(),
        })
        .collect()
}

/// The per-job stamp that `--resume` checks, in the job's output folder.
pub const STAMP_FILE: &str = "batch.json";
/// Format tag of the stamp.
pub const STAMP_FORMAT: &str = "clampwise.batch-job/1";

/// Settings of a batch run.
#[derive(Debug, Clone)]
pub struct BatchOptions {
    /// The output folder; each job writes into `out/<name>/`.
    pub out: PathBuf,
    /// Worker threads (`None`: the available cores).
    pub threads: Option<usize>,
    /// The template job for bare part files.
    pub template: Option<PathBuf>,
    /// The share of the inputs to run.
    pub shard: Shard,
    /// Skip jobs whose stamp matches their inputs.
    pub resume: bool,
    /// STEP budgets set on every job's parts (`--step-max-triangles`, `--step-time-limit`).
    pub step_budget: crate::doc::job::StepBudgetOverride,
}

/// What happened to one job.
#[derive(Debug, Clone)]
pub struct JobResult {
    /// Its summary row.
    pub row: JobRow,
    /// Wall-clock seconds (planning and writing, or checking the stamp when resumed).
    pub seconds: f64,
    /// True when `--resume` found matching outputs and nothing was planned.
    pub resumed: bool,
}

/// What a batch run did.
#[derive(Debug, Clone)]
pub struct BatchRun {
    /// Every job of the shard, sorted by input path.
    pub results: Vec<JobResult>,
    /// Number of inputs of the whole batch (all shards).
    pub total_inputs: usize,
    /// The shard that ran.
    pub shard: Shard,
    /// Worker threads used.
    pub threads: usize,
    /// Wall-clock seconds of the whole run.
    pub seconds: f64,
}

impl BatchRun {
    /// Jobs that were planned (not resumed).
    pub fn planned(&self) -> usize {
        self.results.iter().filter(|r| !r.resumed).count()
    }

    /// Jobs skipped by `--resume`.
    pub fn resumed(&self) -> usize {
        self.results.iter().filter(|r| r.resumed).count()
    }

    /// The summary rows, sorted by input.
    pub fn rows(&self) -> Vec<JobRow> {
        self.results.iter().map(|r| r.row.clone()).collect()
    }
}

/// The exit code of a batch: the largest code any job would have given as a `clampwise
/// plan` of its own — 0 when every job is ok, 1 when some job is infeasible and none failed,
/// 2 when some job's input is bad (or could not be read or written), 3 when some job hit an
/// internal failure (a numerical failure or a panic: a bug to report).
pub fn exit_code(rows: &[JobRow]) -> i32 {
    rows.iter().map(|r| r.code).max().unwrap_or(0)
}

/// A template job read for bare part files.
#[derive(Debug, Clone)]
pub struct Template {
    /// The template file, absolute: relative paths in it (kit files, package paths) are
    /// resolved against its folder.
    pub path: PathBuf,
    /// The job, its one part still naming the template's own source.
    pub job: JobDoc,
}

impl Template {
    /// Reads and checks a template job: a complete job document with exactly one
    /// `[[parts]]`, whose `source` is replaced by each part file (so it need not exist).
    pub fn read(path: &Path) -> Result<Template> {
        let abs = std::fs::canonicalize(path).map_err(|e| Error::io(path, e))?;
        let text = crate::doc::common::read_text(&abs)?;
        let (doc, problems) = JobDoc::check_text(&text, &abs);
        let problems: Vec<Problem> = problems
            .into_iter()
            .filter(|p| !p.place.starts_with("parts[0].source"))
            .collect();
        if let Some(d) = doc.as_ref().filter(|d| d.parts.len() != 1) {
            return Err(Error::input(
                path,
                "parts",
                format!(
                    "a batch template has exactly one [[parts]] (this one has {}); its source is replaced by each part file",
                    d.parts.len()
                ),
            ));
        }
        match doc {
            Some(job) if problems.is_empty() => Ok(Template { path: abs, job }),
            _ => Err(Error::Invalid {
                file: path.display().to_string(),
                problems,
            }),
        }
    }

    /// The job for one part file: the template with the part's source (absolute, so it is
    /// found wherever the template is) and the batch name as the job's name, checked again.
    pub fn job_for(&self, part: &Path, name: &str) -> Result<JobDoc> {
        let abs = std::fs::canonicalize(part).map_err(|e| Error::io(part, e))?;
        let mut job = self.job.clone();
        job.parts[0].source = abs.to_string_lossy().into_owned();
        job.job.name = Some(name.to_string());
        let dir = self.path.parent().map(Path::to_path_buf);
        let problems = job.problems(dir.as_deref());
        if problems.is_empty() {
            Ok(job)
        } else {
            Err(Error::Invalid {
                file: format!("{} (template {})", part.display(), self.path.display()),
                problems,
            })
        }
    }
}

/// One input file of a job with its hash, as recorded in the stamp.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct StampFile {
    /// Absolute path.
    pub path: String,
    /// Lower-case hex SHA-256 of its bytes.
    pub sha256: String,
}

/// The stamp a finished job leaves in its folder (`batch.json`): what was planned from
/// which inputs. Written last, so a job interrupted while writing has none.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Stamp {
    /// `clampwise.batch-job/1`.
    pub format: String,
    /// Version of the tool that planned the job.
    pub version: String,
    /// The template (absolute path) when the input is a part file.
    pub template: Option<String>,
    /// Every input file of the job (job or template, parts, meshes, kit) with its hash.
    pub files: Vec<StampFile>,
    /// The files written.
    pub outputs: Vec<String>,
    /// The summary row.
    pub row: JobRow,
}

/// True when the stamp in `dir` says the job of `input` is done and still current: same
/// tool version, same template, same input, not an error, every output present and every
/// input file's hash unchanged.
pub fn stamp_matches(dir: &Path, input: &BatchInput, template: Option<&Template>) -> Option<Stamp> {
    let text = std::fs::read_to_string(dir.join(STAMP_FILE)).ok()?;
    let stamp: Stamp = serde_json::from_str(&text).ok()?;
    let template_path = template.map(|t| t.path.to_string_lossy().into_owned());
    let current = stamp.format == STAMP_FORMAT
        && stamp.version == env!("CARGO_PKG_VERSION")
        && stamp.row.input == input.key
        && stamp.row.name == input.name
        && stamp.row.status != JobStatus::Error
        && stamp.template == template_path.filter(|_| input.kind == InputKind::Part)
        && !stamp.files.is_empty()
        && stamp.outputs.iter().all(|o| dir.join(o).is_file())
        && stamp
            .files
            .iter()
            .all(|f| sha256_file(Path::new(&f.path)).is_ok_and(|h| h == f.sha256));
    current.then_some(stamp)
}

/// Plans one job and writes its outputs and stamp; errors are returned (the caller turns
/// them into rows).
fn plan_job(
    input: &BatchInput,
    template: Option<&Template>,
    dir: &Path,
    budget: &crate::doc::job::StepBudgetOverride,
) -> Result<(JobRow, Stamp)> {
    let (mut job, file) = match (input.kind, template) {
        (InputKind::Job, _) => (JobDoc::read(&input.path)?, input.path.clone()),
        (InputKind::Part, Some(t)) => (t.job_for(&input.path, &input.name)?, t.path.clone()),
        (InputKind::Part, None) => {
            return Err(Error::Usage(format!(
                "{} is a part file: give --template JOB.toml to plan it",
                input.key
            )))
        }
    };
    budget.apply(&mut job);
    // A stale stamp must not survive a failed rerun.
    let _ = std::fs::remove_file(dir.join(STAMP_FILE));
    let p = plan(
        &job,
        &file,
        &PlanOptions {
            seed: None,
            layout_dir: Some(dir.to_path_buf()),
        },
    )?;
    let meshes = scene_meshes(&p.assembly_meshes);
    let set = OutputSet {
        layout: &p.layout,
        program: p.program.as_deref(),
        meshes: &meshes,
    };
    let written = write_outputs(&set, dir)?;
    let q = p.layout.quality.as_ref().filter(|q| q.value.is_finite());
    let row = JobRow {
        input: input.key.clone(),
        name: input.name.clone(),
        status: if p.feasible {
            JobStatus::Ok
        } else {
            JobStatus::Infeasible
        },
        code: if p.feasible { 0 } else { 1 },
        quality: q.map(|q| q.value),
        measure: Some(job.mechanics.measure.name().to_string()),
        elements: Some(p.chosen.len()),
        candidates: Some(p.layout.candidates),
        report: written
            .iter()
            .any(|w| w == "report.html")
            .then(|| format!("{}/report.html", input.name)),
        message: p.layout.reason.clone().unwrap_or_default(),
    };
    debug_assert_eq!(status_name(p.feasible), row.status.name());
    // The inputs the planner hashed, resolved against the job's folder.
    let job_dir = file.parent().unwrap_or(Path::new("."));
    let job_dir = std::fs::canonicalize(job_dir).map_err(|e| Error::io(job_dir, e))?;
    let mut files: Vec<StampFile> = p
        .layout
        .inputs
        .iter()
        .map(|f| {
            let path = job_dir.join(&f.path);
            StampFile {
                path: std::fs::canonicalize(&path)
                    .unwrap_or(path)
                    .to_string_lossy()
                    .into_owned(),
                sha256: f.sha256.clone(),
            }
        })
        .collect();
    // The input itself, whatever the planner lists.
    let own = std::fs::canonicalize(&input.path).map_err(|e| Error::io(&input.path, e))?;
    let own = own.to_string_lossy().into_owned();
    if !files.iter().any(|f| f.path == own) {
        files.push(StampFile {
            sha256: sha256_file(&input.path)?,
            path: own,
        });
    }
    files.sort_by(|a, b| a.path.cmp(&b.path));
    let stamp = Stamp {
        format: STAMP_FORMAT.into(),
        version: env!("CARGO_PKG_VERSION").into(),
        template: template
            .filter(|_| input.kind == InputKind::Part)
            .map(|t| t.path.to_string_lossy().into_owned()),
        files,
        outputs: written,
        row: row.clone(),
    };
    crate::doc::common::write_atomic(
        &dir.join(STAMP_FILE),
        &crate::doc::common::to_json_pretty(&stamp)?,
    )?;
    Ok((row, stamp))
}

/// The text of a panic payload.
fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = payload.downcast_ref::<&str>() {
        (*s).to_string()
    } else if let Some(s) = payload.downcast_ref::<String>() {
        s.clone()
    } else {
        "unknown panic".to_string()
    }
}

/// Runs one job: resumes it when its stamp matches, else plans it; errors and panics
/// become error rows.
pub fn run_job(
    input: &BatchInput,
    template: Option<&Template>,
    out: &Path,
    resume: bool,
    budget: &crate::doc::job::StepBudgetOverride,
) -> JobResult {
    let t0 = Instant::now();
    let dir = out.join(&input.name);
    if resume {
        if let Some(stamp) = stamp_matches(&dir, input, template) {
            return JobResult {
                row: stamp.row,
                seconds: t0.elapsed().as_secs_f64(),
                resumed: true,
            };
        }
    }
    let result = catch_unwind(AssertUnwindSafe(|| plan_job(input, template, &dir, budget)));
    let row = match result {
        Ok(Ok((row, _))) => row,
        Ok(Err(e)) => JobRow::error(input, e.exit_code(), one_line(&e.to_string())),
        Err(payload) => JobRow::error(
            input,
            3,
            format!(
                "internal error (a bug to report): the planner panicked: {}",
                one_line(&panic_message(payload.as_ref()))
            ),
        ),
    };
    JobResult {
        row,
        seconds: t0.elapsed().as_secs_f64(),
        resumed: false,
    }
}

/// An error message on one line: the lines of a multi-problem message joined with `; `.
fn one_line(s: &str) -> String {
    s.lines()
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .collect::<Vec<_>>()
        .join("; ")
}

/// Runs the jobs of `opts.shard` of `inputs` (expanded and named by
/// [`inputs::expand`]) on a pool of `opts.threads` threads, calling `progress` after each
/// job (from the worker threads), then writes the summary files of the shard into
/// `opts.out`. Job failures are rows, not errors; an error here means the batch itself could
/// not run (a bad template, an unwritable output folder).
pub fn run_batch(
    inputs: &[BatchInput],
    opts: &BatchOptions,
    progress: &(dyn Fn(&JobResult) + Sync),
) -> Result<BatchRun> {
    let t0 = Instant::now();
    let template = match &opts.template {
        Some(t) => Some(Template::read(t)?),
        None => None,
    };
    if template.is_none() {
        if let Some(p) = inputs.iter().find(|i| i.kind == InputKind::Part) {
            return Err(Error::Usage(format!(
                "{} is a part file: give --template JOB.toml to plan part files",
                p.key
            )));
        }
    }
    let threads = match opts.threads {
        Some(0) => return Err(Error::Usage("-j 0: give at least one thread".into())),
        Some(n) => crate::limits::cap_threads(n),
        None => std::thread::available_parallelism().map_or(1, |n| n.get()),
    };
    std::fs::create_dir_all(&opts.out).map_err(|e| Error::io(&opts.out, e))?;
    let mine = inputs::take_shard(inputs, opts.shard);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| Error::Usage(format!("cannot start {threads} worker threads: {e}")))?;
    let results: Vec<JobResult> = pool.install(|| {
        mine.par_iter()
            .map(|input| {
                let r = run_job(
                    input,
                    template.as_ref(),
                    &opts.out,
                    opts.resume,
                    &opts.step_budget,
                );
                progress(&r);
                r
            })
            .collect()
    });
    let run = BatchRun {
        results,
        total_inputs: inputs.len(),
        shard: opts.shard,
        threads,
        seconds: t0.elapsed().as_secs_f64(),
    };
    let shard_info = summary::ShardInfo::new(inputs, opts.shard);
    summary::write_summary(&opts.out, &run.rows(), &shard_info)?;
    summary::write_timings(
        &opts.out,
        &run.results
            .iter()
            .map(summary::Timing::of)
            .collect::<Vec<_>>(),
    )?;
    Ok(run)
}
