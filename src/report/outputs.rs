//! Writing a plan's output folder: `layout.json`, `layout.svg`, `layout.usda`,
//! `program.ngc` and `report.html`, each through a temporary name renamed when complete.
//!
//! Used by `clampwise plan` and by `clampwise batch`, so both write the same bytes.

use std::path::Path;

use crate::doc::job::{JobDoc, OutputFile};
use crate::fixture::plan::Plan;
use crate::part::TriMesh;
use crate::{Error, Result};

use super::{gripper, html, svg, usd};

/// `ok` or `infeasible`.
pub fn status_name(feasible: bool) -> &'static str {
    if feasible {
        "ok"
    } else {
        "infeasible"
    }
}

/// Writes the outputs the job asks for into `out` (created if missing) and returns the
/// file names written, sorted. The layout's `outputs`, `gripper` and `warnings` are
/// completed before `layout.json` is written; the report is rendered last, from the
/// layout as written, so its figures are those of `layout.json`.
pub fn write_outputs(
    p: &mut Plan,
    job: &JobDoc,
    job_file: &Path,
    out: &Path,
) -> Result<Vec<String>> {
    std::fs::create_dir_all(out).map_err(|e| Error::io(out, e))?;
    let files = job.output_files();
    let wants = |f: OutputFile| files.contains(&f);
    let mut written: Vec<String> = files
        .iter()
        .filter(|f| **f != OutputFile::ProgramNgc)
        .map(|f| f.file_name().to_string())
        .collect();

    // The gripper program first: its result goes into the layout.
    let mut program_text = None;
    if wants(OutputFile::ProgramNgc) {
        match gripper::gripper_outputs(p, job, job_file)? {
            Some((text, result)) => {
                p.layout.gripper = Some(result);
                program_text = Some(text);
                written.push(OutputFile::ProgramNgc.file_name().to_string());
            }
            None => p
                .layout
                .warnings
                .push("program.ngc was not written: the layout is infeasible, there is no pose to place the part in".into()),
        }
    }
    written.sort();
    p.layout.outputs = written.clone();

    let title = format!("{} — {}", p.layout.job, p.kit.name);
    if wants(OutputFile::LayoutSvg) {
        svg::write_svg_file(&layout_svg(p, job, &title), &out.join("layout.svg"))?;
    }
    if wants(OutputFile::LayoutUsda) {
        let parts: Vec<(String, TriMesh, nalgebra::Isometry3<f64>)> = p
            .body_names
            .iter()
            .cloned()
            .zip(p.assembly_meshes.iter().cloned())
            .map(|(n, m)| (n, m, p.placement))
            .collect();
        let scene = usd::usd_from_fixture(&title, &p.kit, &p.lattice, &parts, &p.chosen);
        usd::write_usda_file(&scene, &out.join("layout.usda"))?;
    }
    if let Some(text) = program_text {
        crate::doc::common::write_atomic(&out.join("program.ngc"), &text)?;
    }
    // layout.json is always written: it is the record every other output is drawn from.
    p.layout.write(&out.join("layout.json"))?;
    if wants(OutputFile::ReportHtml) {
        let text = html::render(&p.layout, out)?;
        crate::doc::common::write_atomic(&out.join("report.html"), &text)?;
    }
    Ok(written)
}

/// The top-view drawing of a plan.
pub fn layout_svg(p: &Plan, job: &JobDoc, title: &str) -> svg::SvgLayout {
    let parts: Vec<(String, TriMesh)> = p
        .body_names
        .iter()
        .cloned()
        .zip(p.world_meshes.iter().cloned())
        .collect();
    let q = p.layout.quality.as_ref().map_or(0.0, |q| q.value);
    let info = vec![
        ("status".to_string(), status_name(p.feasible).to_string()),
        (
            "quality".to_string(),
            format!("{} = {q:.6}", job.mechanics.measure.name()),
        ),
        ("elements".to_string(), p.chosen.len().to_string()),
        ("seed".to_string(), p.layout.seed.to_string()),
    ];
    svg::svg_from_fixture(title, info, &p.kit, &p.lattice, &parts, &p.chosen)
}
