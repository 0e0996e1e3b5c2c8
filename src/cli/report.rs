//! `clampwise report LAYOUT.json [-o FILE] [--json]`: rebuilds the review report
//! (`report.html`, beside the layout by default) from the layout document alone. The bytes
//! are those `clampwise plan` wrote, wherever the layout was copied.

use std::path::{Path, PathBuf};

use super::Outcome;
use clampwise::doc::layout::LayoutDoc;
use clampwise::report::html;
use clampwise::{Error, Result};

/// Arguments of `clampwise report`.
#[derive(clap::Args)]
pub struct Args {
    /// The layout document (`clampwise.layout/1`, as `clampwise plan` writes it).
    layout: PathBuf,
    /// Where to write the report (default: `report.html` beside the layout).
    #[arg(short = 'o', long = "out", value_name = "FILE")]
    out: Option<PathBuf>,
    /// Print exactly one JSON object on stdout.
    #[arg(long)]
    json: bool,
}

/// What `clampwise report --json` prints.
#[derive(serde::Serialize)]
struct ReportJson {
    /// The report written.
    report: String,
    /// Its size.
    bytes: usize,
    /// The layout's status.
    status: clampwise::doc::layout::LayoutStatus,
    /// The layout's headline quality.
    quality: Option<f64>,
}

/// Runs `clampwise report`.
pub fn run(args: Args) -> Result<Outcome> {
    if !args.layout.is_file() {
        return Err(Error::input(&args.layout, "", "file not found")
            .with_hint("give the layout.json that `clampwise plan` wrote"));
    }
    let doc = LayoutDoc::read(&args.layout)?;
    let dir = args
        .layout
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .map(Path::to_path_buf)
        .unwrap_or_else(|| PathBuf::from("."));
    let out = args.out.unwrap_or_else(|| dir.join("report.html"));
    let text = html::render(&doc)?;
    clampwise::doc::common::write_atomic(&out, &text)?;
    if args.json {
        super::print_json(&super::json_object(&ReportJson {
            report: out.display().to_string(),
            bytes: text.len(),
            status: doc.status,
            quality: doc.quality.as_ref().map(|q| q.value),
        })?)?;
    } else {
        println!(
            "wrote {} ({} bytes) from {}",
            out.display(),
            text.len(),
            args.layout.display()
        );
    }
    Ok(Outcome::Success)
}
