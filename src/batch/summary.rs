//! The summary of a batch: one row per job in `summary.csv` and `summary.json`, an
//! `index.html` that links every report, `shard.json` (which share of which input list the
//! folder holds) and `timings.csv`; and `clampwise batch --merge`, which joins the folders
//! of several shards into one.
//!
//! The summary files hold no timings, dates or absolute output paths, so a merged set of
//! shards gives the same bytes as the unsharded run; timings go to `timings.csv`.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use super::inputs::{BatchInput, Shard};
use crate::doc::common::{to_json_pretty, write_atomic};
use crate::{Error, Result};

/// Format tag of `summary.json`.
pub const SUMMARY_FORMAT: &str = "clampwise.batch/1";
/// Format tag of `shard.json`.
pub const SHARD_FORMAT: &str = "clampwise.batch-shard/1";
/// The columns of `summary.csv`, in order.
pub const CSV_COLUMNS: &[&str] = &[
    "input",
    "name",
    "status",
    "code",
    "quality",
    "measure",
    "elements",
    "candidates",
    "report",
    "message",
];

/// The outcome of one job.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum JobStatus {
    /// A layout that immobilizes every part and reaches the goal.
    Ok,
    /// The job is well-formed but no layout reaches the goal.
    Infeasible,
    /// The job could not be planned (bad input, I/O, internal failure).
    Error,
}

impl JobStatus {
    /// `ok`, `infeasible` or `error`.
    pub fn name(self) -> &'static str {
        match self {
            JobStatus::Ok => "ok",
            JobStatus::Infeasible => "infeasible",
            JobStatus::Error => "error",
        }
    }
}

/// One row of the summary.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JobRow {
    /// The input path as given (folders expanded).
    pub input: String,
    /// The stable name: the job's folder in the output folder.
    pub name: String,
    /// The outcome.
    pub status: JobStatus,
    /// The exit code `clampwise plan` would give for this job: 0 ok, 1 infeasible, 2 bad
    /// input, 3 internal failure.
    pub code: i32,
    /// The quality figure of the layout, when one was computed.
    pub quality: Option<f64>,
    /// The measure of the quality figure.
    pub measure: Option<String>,
    /// Number of chosen fixture elements.
    pub elements: Option<usize>,
    /// Number of candidates considered.
    pub candidates: Option<usize>,
    /// Link to the job's report, relative to the output folder.
    pub report: Option<String>,
    /// Why the job is infeasible, or its error; empty when ok.
    pub message: String,
}

impl JobRow {
    /// The row of a job that failed with `message`.
    pub fn error(input: &BatchInput, code: i32, message: String) -> JobRow {
        JobRow {
            input: input.key.clone(),
            name: input.name.clone(),
            status: JobStatus::Error,
            code,
            quality: None,
            measure: None,
            elements: None,
            candidates: None,
            report: None,
            message,
        }
    }
}

/// `summary.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Summary {
    /// `clampwise.batch/1`.
    pub format: String,
    /// Number of jobs.
    pub jobs: usize,
    /// Jobs with status ok.
    pub ok: usize,
    /// Jobs with status infeasible.
    pub infeasible: usize,
    /// Jobs with status error.
    pub error: usize,
    /// The exit code of the batch (see [`super::exit_code`]).
    pub exit_code: i32,
    /// One row per job, sorted by input.
    pub rows: Vec<JobRow>,
}

impl Summary {
    /// The summary of `rows` (sorted here by input).
    pub fn new(mut rows: Vec<JobRow>) -> Summary {
        rows.sort_by(|a, b| a.input.cmp(&b.input));
        let count = |s: JobStatus| rows.iter().filter(|r| r.status == s).count();
        Summary {
            format: SUMMARY_FORMAT.into(),
            jobs: rows.len(),
            ok: count(JobStatus::Ok),
            infeasible: count(JobStatus::Infeasible),
            error: count(JobStatus::Error),
            exit_code: super::exit_code(&rows),
            rows,
        }
    }

    /// Reads `summary.json` from a batch output folder.
    pub fn read(dir: &Path) -> Result<Summary> {
        let path = dir.join("summary.json");
        let text = crate::doc::common::read_text(&path)?;
        let s: Summary =
            serde_json::from_str(&text).map_err(|e| crate::doc::common::json_error(&e, &path))?;
        crate::doc::common::check_format(Some(&s.format), SUMMARY_FORMAT, &path)?;
        Ok(s)
    }
}

/// `shard.json`: which share of which input list an output folder holds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ShardInfo {
    /// `clampwise.batch-shard/1`.
    pub format: String,
    /// This shard, counted from 1.
    pub index: usize,
    /// Number of shards.
    pub count: usize,
    /// Number of inputs of the whole batch.
    pub inputs: usize,
    /// SHA-256 of the whole sorted input list (one `input\tname` line each): shards of one
    /// batch agree on it.
    pub inputs_sha256: String,
}

impl ShardInfo {
    /// The record of `shard` of the full input list `inputs`.
    pub fn new(inputs: &[BatchInput], shard: Shard) -> ShardInfo {
        let mut h = Sha256::new();
        for i in inputs {
            h.update(i.key.as_bytes());
            h.update(b"\t");
            h.update(i.name.as_bytes());
            h.update(b"\n");
        }
        ShardInfo {
            format: SHARD_FORMAT.into(),
            index: shard.index,
            count: shard.count,
            inputs: inputs.len(),
            inputs_sha256: crate::doc::common::sha256_hex(&h.finalize()),
        }
    }

    /// Reads `shard.json` from a batch output folder.
    pub fn read(dir: &Path) -> Result<ShardInfo> {
        let path = dir.join("shard.json");
        let text = crate::doc::common::read_text(&path)?;
        let s: ShardInfo =
            serde_json::from_str(&text).map_err(|e| crate::doc::common::json_error(&e, &path))?;
        crate::doc::common::check_format(Some(&s.format), SHARD_FORMAT, &path)?;
        Ok(s)
    }
}

/// A CSV field (RFC 4180): quoted when it holds a comma, a quote or a line break.
fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

fn opt<T: ToString>(v: &Option<T>) -> String {
    v.as_ref().map(|x| x.to_string()).unwrap_or_default()
}

/// The text of `summary.csv`: a header line with [`CSV_COLUMNS`], then one line per row;
/// empty fields where a figure does not apply; `\n` line ends.
pub fn summary_csv(rows: &[JobRow]) -> String {
    let mut s = CSV_COLUMNS.join(",");
    s.push('\n');
    for r in rows {
        let fields = [
            r.input.clone(),
            r.name.clone(),
            r.status.name().to_string(),
            r.code.to_string(),
            opt(&r.quality),
            opt(&r.measure),
            opt(&r.elements),
            opt(&r.candidates),
            opt(&r.report),
            r.message.clone(),
        ];
        let line: Vec<String> = fields.iter().map(|f| csv_field(f)).collect();
        s.push_str(&line.join(","));
        s.push('\n');
    }
    s
}

/// Escapes text for HTML content and attribute values.
fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
        .replace('\'', "&#39;")
}

/// The text of `index.html`: a self-contained page (inline CSS, no scripts, no external
/// references) with the counts and one table row per job, linking its `report.html`.
pub fn index_html(summary: &Summary) -> String {
    let mut h = String::new();
    h.push_str("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n");
    h.push_str("<title>clampwise batch</title>\n<style>\n");
    h.push_str(
        "body{font-family:sans-serif;margin:2em;color:#222}\
         table{border-collapse:collapse;font-size:0.9em}\
         th,td{border:1px solid #bbb;padding:0.25em 0.6em;text-align:left;vertical-align:top}\
         th{background:#eee}td.num{text-align:right;font-variant-numeric:tabular-nums}\
         tr.ok td.status{color:#176317}tr.infeasible td.status{color:#8a5a00}\
         tr.error td.status{color:#a31515;font-weight:bold}\
         td.message{max-width:40em;word-break:break-word}\
         @media print{a{color:inherit;text-decoration:none}}\n",
    );
    h.push_str("</style>\n</head>\n<body>\n<h1>clampwise batch</h1>\n");
    h.push_str(&format!(
        "<p>{} job{}: {} ok, {} infeasible, {} error{}. Exit code {}.</p>\n",
        summary.jobs,
        if summary.jobs == 1 { "" } else { "s" },
        summary.ok,
        summary.infeasible,
        summary.error,
        if summary.error == 1 { "" } else { "s" },
        summary.exit_code
    ));
    h.push_str("<table>\n<thead><tr><th>job</th><th>input</th><th>status</th><th>quality</th><th>measure</th><th>elements</th><th>candidates</th><th>message</th></tr></thead>\n<tbody>\n");
    for r in &summary.rows {
        let job = match &r.report {
            Some(link) => format!("<a href=\"{}\">{}</a>", esc(link), esc(&r.name)),
            None => esc(&r.name),
        };
        h.push_str(&format!(
            "<tr class=\"{}\"><td>{}</td><td>{}</td><td class=\"status\">{}</td><td class=\"num\">{}</td><td>{}</td><td class=\"num\">{}</td><td class=\"num\">{}</td><td class=\"message\">{}</td></tr>\n",
            r.status.name(),
            job,
            esc(&r.input),
            r.status.name(),
            r.quality.map(|q| format!("{q:.6}")).unwrap_or_default(),
            esc(&opt(&r.measure)),
            opt(&r.elements),
            opt(&r.candidates),
            esc(&r.message)
        ));
    }
    h.push_str("</tbody>\n</table>\n</body>\n</html>\n");
    h
}

/// Writes `summary.csv`, `summary.json`, `index.html` and `shard.json` into `out`; a
/// SIGINT/SIGTERM/SIGHUP meanwhile waits until all four are written (see
/// [`crate::signals`]).
pub fn write_summary(out: &Path, rows: &[JobRow], shard: &ShardInfo) -> Result<Summary> {
    let summary = Summary::new(rows.to_vec());
    let _section = crate::signals::WriteSection::enter();
    write_atomic(&out.join("summary.csv"), &summary_csv(&summary.rows))?;
    write_atomic(&out.join("summary.json"), &to_json_pretty(&summary)?)?;
    write_atomic(&out.join("index.html"), &index_html(&summary))?;
    write_atomic(&out.join("shard.json"), &to_json_pretty(shard)?)?;
    Ok(summary)
}

/// One line of `timings.csv`.
#[derive(Debug, Clone, PartialEq)]
pub struct Timing {
    /// The input.
    pub input: String,
    /// Its name.
    pub name: String,
    /// Its outcome.
    pub status: JobStatus,
    /// True when resumed.
    pub resumed: bool,
    /// Wall-clock seconds.
    pub seconds: f64,
}

impl Timing {
    /// The timing of a job result.
    pub fn of(r: &super::JobResult) -> Timing {
        Timing {
            input: r.row.input.clone(),
            name: r.row.name.clone(),
            status: r.row.status,
            resumed: r.resumed,
            seconds: r.seconds,
        }
    }
}

/// Writes `timings.csv` (`input,name,status,resumed,seconds`, sorted by input) into `out`:
/// the only file of a batch whose bytes change from run to run.
pub fn write_timings(out: &Path, timings: &[Timing]) -> Result<()> {
    let mut t = timings.to_vec();
    t.sort_by(|a, b| a.input.cmp(&b.input));
    let mut s = String::from("input,name,status,resumed,seconds\n");
    for x in &t {
        s.push_str(&format!(
            "{},{},{},{},{:.3}\n",
            csv_field(&x.input),
            csv_field(&x.name),
            x.status.name(),
            x.resumed,
            x.seconds
        ));
    }
    write_atomic(&out.join("timings.csv"), &s)
}

/// Reads the lines of a `timings.csv` after its header (empty when it is missing).
fn timing_lines(dir: &Path) -> Vec<String> {
    std::fs::read_to_string(dir.join("timings.csv"))
        .map(|t| t.lines().skip(1).map(str::to_string).collect())
        .unwrap_or_default()
}

/// Copies the folder `from` to `to` recursively (files are overwritten).
fn copy_dir(from: &Path, to: &Path) -> Result<()> {
    std::fs::create_dir_all(to).map_err(|e| Error::io(to, e))?;
    let entries = std::fs::read_dir(from).map_err(|e| Error::io(from, e))?;
    let mut entries: Vec<PathBuf> = entries
        .map(|e| e.map(|e| e.path()).map_err(|e| Error::io(from, e)))
        .collect::<Result<_>>()?;
    entries.sort();
    for p in entries {
        let Some(name) = p.file_name() else { continue };
        let dest = to.join(name);
        if p.is_dir() {
            copy_dir(&p, &dest)?;
        } else {
            std::fs::copy(&p, &dest).map_err(|e| Error::io(&dest, e))?;
        }
    }
    Ok(())
}

/// What `--merge` did.
#[derive(Debug, Clone)]
pub struct Merged {
    /// The merged summary.
    pub summary: Summary,
    /// Job folders copied into the output folder.
    pub copied: usize,
}

/// Joins the output folders of the shards of one batch into `out`: checks that they are
/// shards 1…N of the same input list (each once), joins their rows (sorted by input),
/// copies every job folder into `out` (unless a shard folder *is* `out`), and writes the
/// summary files and `timings.csv`. The result equals, byte for byte, the summary files of
/// the batch run unsharded.
pub fn merge(shard_dirs: &[PathBuf], out: &Path) -> Result<Merged> {
    if shard_dirs.is_empty() {
        return Err(Error::Usage(
            "--merge: give the output folders of the shards".into(),
        ));
    }
    let mut infos = Vec::new();
    for d in shard_dirs {
        infos.push((d, ShardInfo::read(d)?, Summary::read(d)?));
    }
    let first = infos[0].1.clone();
    let mut seen = BTreeSet::new();
    for (d, info, _) in &infos {
        if info.count != first.count || info.inputs_sha256 != first.inputs_sha256 {
            return Err(Error::Usage(format!(
                "--merge: {} holds shard {}/{} of another batch than {} (shard {}/{}): the shards must come from the same command and inputs",
                d.display(),
                info.index,
                info.count,
                infos[0].0.display(),
                first.index,
                first.count
            )));
        }
        if !seen.insert(info.index) {
            return Err(Error::Usage(format!(
                "--merge: shard {}/{} is given twice (again in {})",
                info.index,
                info.count,
                d.display()
            )));
        }
    }
    let missing: Vec<String> = (1..=first.count)
        .filter(|i| !seen.contains(i))
        .map(|i| format!("{i}/{}", first.count))
        .collect();
    if !missing.is_empty() {
        return Err(Error::Usage(format!(
            "--merge: shard{} {} missing",
            if missing.len() == 1 { "" } else { "s" },
            missing.join(", ")
        )));
    }
    std::fs::create_dir_all(out).map_err(|e| Error::io(out, e))?;
    let out_abs = std::fs::canonicalize(out).map_err(|e| Error::io(out, e))?;
    let mut rows = Vec::new();
    let mut copied = 0;
    let mut timings = Vec::new();
    for (d, _, s) in &infos {
        let same = std::fs::canonicalize(d).is_ok_and(|a| a == out_abs);
        for r in &s.rows {
            let src = d.join(&r.name);
            if !same && src.is_dir() {
                copy_dir(&src, &out.join(&r.name))?;
                copied += 1;
            }
        }
        rows.extend(s.rows.iter().cloned());
        timings.extend(timing_lines(d));
    }
    let n_rows = rows.len();
    let names: BTreeSet<&str> = rows.iter().map(|r| r.input.as_str()).collect();
    if names.len() != n_rows || n_rows != first.inputs {
        return Err(Error::Usage(format!(
            "--merge: the shards hold {n_rows} rows for {} distinct inputs, but the batch has {} inputs",
            names.len(),
            first.inputs
        )));
    }
    let all = ShardInfo {
        index: 1,
        count: 1,
        ..first
    };
    let summary = write_summary(out, &rows, &all)?;
    timings.sort();
    let mut t = String::from("input,name,status,resumed,seconds\n");
    for l in timings {
        t.push_str(&l);
        t.push('\n');
    }
    write_atomic(&out.join("timings.csv"), &t)?;
    Ok(Merged { summary, copied })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(input: &str, status: JobStatus, code: i32, message: &str) -> JobRow {
        JobRow {
            input: input.into(),
            name: input.replace('/', "-"),
            status,
            code,
            quality: (status != JobStatus::Error).then_some(0.125),
            measure: Some("ball".into()),
            elements: Some(3),
            candidates: Some(40),
            report: Some(format!("{}/report.html", input.replace('/', "-"))),
            message: message.into(),
        }
    }

    #[test]
    fn csv_quotes_what_needs_quoting() {
        let rows = vec![row(
            "a/b.stl",
            JobStatus::Error,
            2,
            "b.stl: line 3: \"NaN\", bad",
        )];
        let csv = summary_csv(&rows);
        let lines: Vec<&str> = csv.lines().collect();
        assert_eq!(lines[0], CSV_COLUMNS.join(","));
        assert_eq!(
            lines[1],
            "a/b.stl,a-b.stl,error,2,,ball,3,40,a-b.stl/report.html,\"b.stl: line 3: \"\"NaN\"\", bad\""
        );
    }

    #[test]
    fn summary_counts_and_exit_code() {
        let s = Summary::new(vec![
            row("b", JobStatus::Infeasible, 1, "no layout"),
            row("a", JobStatus::Ok, 0, ""),
        ]);
        assert_eq!((s.jobs, s.ok, s.infeasible, s.error), (2, 1, 1, 0));
        assert_eq!(s.exit_code, 1);
        assert_eq!(s.rows[0].input, "a");
        let s = Summary::new(vec![row("c", JobStatus::Error, 3, "panic")]);
        assert_eq!(s.exit_code, 3);
        assert_eq!(Summary::new(vec![]).exit_code, 0);
    }

    #[test]
    fn index_escapes_and_links_reports() {
        let s = Summary::new(vec![row("x<y>", JobStatus::Ok, 0, "a & b")]);
        let h = index_html(&s);
        assert!(h.contains("x&lt;y&gt;"));
        assert!(h.contains("a &amp; b"));
        assert!(h.contains("href=\"x&lt;y&gt;/report.html\""));
        assert!(!h.contains("http"));
    }
}
