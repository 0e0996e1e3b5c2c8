//! Writing a plan's output folder — `layout.json`, `layout.svg`, `layout.usda`,
//! `program.ngc` and `report.html` — as **one unit**: every file is rendered in memory
//! first, written under a temporary name, and only when all are complete are they renamed
//! into place together; outputs of an earlier run that this layout does not list are
//! removed, so a folder never mixes two runs. A failed run removes its temporary files and
//! leaves the folder as it was; so does a SIGINT, SIGTERM or SIGHUP, which waits for the
//! files being put in place (see [`crate::signals`]).
//!
//! Everything is drawn from the layout document (plus the bodies' meshes for the scene,
//! whose hashes the layout records), so `clampwise plan` and `clampwise report` write the
//! same bytes. Used by `clampwise plan` and by `clampwise batch`.

use std::path::{Path, PathBuf};

use crate::doc::job::OutputFile;
use crate::doc::layout::LayoutDoc;
use crate::signals::WriteSection;
use crate::{Error, Result};

use super::usd::SceneMesh;
use super::{html, svg, usd};

/// Suffix of the temporary names outputs are written under before they are put in place.
pub const TEMP_SUFFIX: &str = ".clampwise-tmp";

/// `ok` or `infeasible`.
pub fn status_name(feasible: bool) -> &'static str {
    if feasible {
        "ok"
    } else {
        "infeasible"
    }
}

/// What a run writes: the layout (whose `outputs` name the files), the gripper program's
/// text and the bodies' meshes for the scene.
#[derive(Debug, Clone, Copy)]
pub struct OutputSet<'a> {
    /// The layout document.
    pub layout: &'a LayoutDoc,
    /// The program text (written when the layout lists `program.ngc`).
    pub program: Option<&'a str>,
    /// Body meshes in the assembly frame, body order.
    pub meshes: &'a [SceneMesh],
}

/// Renders every output the layout lists, in memory, as (file name, text).
pub fn render_outputs(set: &OutputSet<'_>) -> Result<Vec<(&'static str, String)>> {
    let l = set.layout;
    let wants = |f: OutputFile| l.outputs.iter().any(|o| o == f.file_name());
    let mut files: Vec<(&'static str, String)> = Vec::new();
    if wants(OutputFile::LayoutSvg) {
        files.push((
            OutputFile::LayoutSvg.file_name(),
            svg::write_svg(&svg::svg_from_layout(l, svg::layout_info(l))),
        ));
    }
    if wants(OutputFile::LayoutUsda) {
        let scene = usd::usd_from_layout(l, set.meshes);
        files.push((OutputFile::LayoutUsda.file_name(), usd::write_usda(&scene)));
    }
    if wants(OutputFile::ProgramNgc) {
        let text = set.program.ok_or_else(|| {
            Error::numeric(
                "outputs",
                "the layout lists program.ngc but no program was planned",
            )
        })?;
        files.push((OutputFile::ProgramNgc.file_name(), text.to_string()));
    }
    // layout.json is always written: it is the record every other output is drawn from.
    files.push((OutputFile::LayoutJson.file_name(), l.to_json()?));
    if wants(OutputFile::ReportHtml) {
        files.push((OutputFile::ReportHtml.file_name(), html::render(l)?));
    }
    Ok(files)
}

/// Writes the outputs into `out` (created if missing) as one unit and returns the file
/// names written, sorted. The folder changes only inside a [`WriteSection`]: a SIGINT,
/// SIGTERM or SIGHUP waits until every file is in place, or its temporary file removed
/// (see [`crate::signals`]).
pub fn write_outputs(set: &OutputSet<'_>, out: &Path) -> Result<Vec<String>> {
    let files = render_outputs(set)?;
    let _section = WriteSection::enter();
    std::fs::create_dir_all(out).map_err(|e| Error::io(out, e))?;
    let temp = |name: &str| out.join(format!(".{name}{TEMP_SUFFIX}"));
    // Temporary names a killed run (SIGKILL) left behind.
    for f in OutputFile::ALL {
        let _ = std::fs::remove_file(temp(f.file_name()));
    }
    let mut written: Vec<PathBuf> = Vec::new();
    let cleanup = |written: &[PathBuf]| {
        for t in written {
            let _ = std::fs::remove_file(t);
        }
    };
    for (name, text) in &files {
        let t = temp(name);
        if let Err(e) = std::fs::write(&t, text) {
            cleanup(&written);
            let _ = std::fs::remove_file(&t);
            return Err(Error::io(&t, e));
        }
        written.push(t);
        crate::signals::test_write_pause();
    }
    // All complete: outputs of an earlier run that this one does not write go first, then
    // the new files are put in place.
    for f in OutputFile::ALL {
        let name = f.file_name();
        if !files.iter().any(|(n, _)| *n == name) {
            let stale = out.join(name);
            if stale.exists() {
                if let Err(e) = std::fs::remove_file(&stale) {
                    cleanup(&written);
                    return Err(Error::io(&stale, e));
                }
            }
        }
    }
    for (name, _) in &files {
        let dest = out.join(name);
        if let Err(e) = std::fs::rename(temp(name), &dest) {
            cleanup(&written);
            return Err(Error::io(&dest, e));
        }
    }
    let mut names: Vec<String> = files.iter().map(|(n, _)| n.to_string()).collect();
    names.sort();
    Ok(names)
}
