//! `clampwise gait`: where a free frictionless finger restores closure when finger I is
//! lifted (thesis §1.6.6, Lemma 1.6.2).

use super::Outcome;
use clampwise::doc::grasp::GraspDoc;
use clampwise::synth::gait::{cone_facets, restoring_regions, Element, GaitRegion};
use clampwise::wrench::closure::{closure, ClosureOptions};
use clampwise::wrench::grasp::{Grasp, GraspPart};
use clampwise::wrench::{Space, WrenchSystem};
use clampwise::{Error, Result};
use nalgebra::{Point3, Vector3};
use std::path::{Path, PathBuf};

/// Arguments of `clampwise gait`.
#[derive(clap::Args)]
pub struct Args {
    /// The grasp document (`clampwise.grasp/1`), one body.
    grasp: PathBuf,
    /// Index of the finger (contact) about to be lifted.
    #[arg(long, value_name = "I")]
    release: usize,
    /// The part: a polygon JSON / DXF profile (planar grasps) or a mesh / URDF (spatial).
    /// Default: the document's `part`, relative to the document.
    #[arg(long)]
    part: Option<PathBuf>,
    /// Print exactly one JSON object on stdout.
    #[arg(long)]
    json: bool,
}

/// What `clampwise gait --json` prints.
#[derive(serde::Serialize)]
struct GaitJson<'a> {
    /// The grasp document.
    grasp: String,
    /// The part file.
    part: String,
    /// Planar or spatial.
    space: Space,
    /// The finger lifted.
    release: usize,
    /// Whether the full grasp is in closure.
    grasp_in_closure: bool,
    /// Whether the grasp without the lifted finger is in closure.
    closure_without_finger: bool,
    /// Whether any restoring region was found.
    found: bool,
    /// Number of regions.
    count: usize,
    /// Where a free finger restores closure.
    regions: &'a [GaitRegion],
}

/// The boundary elements of the part: a profile's edges, or the triangles of its one body.
fn elements(part: &GraspPart, path: &Path) -> Result<Vec<Element>> {
    match part {
        GraspPart::Profile(poly) => Ok((0..poly.len())
            .map(|i| {
                let (a, b) = poly.edge(i);
                let nn = poly.inward_normal(i);
                Element {
                    index: i,
                    points: vec![Point3::new(a.x, a.y, 0.0), Point3::new(b.x, b.y, 0.0)],
                    normal: Vector3::new(nn.x, nn.y, 0.0),
                }
            })
            .collect()),
        GraspPart::Bodies(bodies) => {
            let [body] = bodies.as_slice() else {
                return Err(Error::input(
                    path,
                    "",
                    format!("gait needs one body, the part has {}", bodies.len()),
                ));
            };
            let m = &body.mesh;
            Ok((0..m.triangles.len())
                .filter_map(|t| {
                    let n = m.triangle_normal(t);
                    (n.norm() > 0.0).then(|| Element {
                        index: t,
                        points: m.triangle(t).to_vec(),
                        normal: -n,
                    })
                })
                .collect())
        }
    }
}

/// Runs `clampwise gait`.
pub fn run(args: Args) -> Result<Outcome> {
    let file = &args.grasp;
    let doc = GraspDoc::read(file)?;
    let problems = doc.problems();
    if !problems.is_empty() {
        return Err(Error::Invalid {
            file: file.display().to_string(),
            problems,
        });
    }
    if doc.body_count() != 1 {
        return Err(
            Error::input(file, "contacts", "gait works on a grasp of one body")
                .with_hint("use body 0 for every contact"),
        );
    }
    let contacts = doc.to_contacts(file)?;
    if args.release >= contacts.len() {
        return Err(Error::input(
            file,
            "contacts",
            format!(
                "--release {} but the grasp has contacts 0..{}",
                args.release,
                contacts.len().saturating_sub(1)
            ),
        ));
    }
    let part = match (&args.part, &doc.part) {
        (Some(p), _) => p.clone(),
        (None, Some(p)) => file.parent().unwrap_or(Path::new(".")).join(p),
        (None, None) => return Err(Error::Usage(
            "gait needs the part's boundary: give --part PART or set `part` in the grasp document"
                .into(),
        )),
    };
    let loaded = GraspPart::load(&part, doc.space)?;
    let els = elements(&loaded, &part)?;
    let g = Grasp::new(&doc, file, Some(loaded))?;
    let (full, frames, friction) = (&g.system, &g.frames, &g.friction);
    let wrench_err =
        |e: clampwise::wrench::WrenchError| Error::input(file, "contacts", e.to_string());
    let rest: Vec<_> = contacts
        .iter()
        .enumerate()
        .filter(|(i, _)| *i != args.release)
        .map(|(_, c)| c.clone())
        .collect();
    let rest_sys = WrenchSystem::new(doc.space, &rest, frames, friction).map_err(wrench_err)?;
    let copts = ClosureOptions {
        diagnose: false,
        ..ClosureOptions::default()
    };
    let full_closure = closure(full, &copts)?.in_closure;
    let rest_closure = if rest.is_empty() {
        false
    } else {
        closure(&rest_sys, &copts)?.in_closure
    };
    let regions: Vec<GaitRegion> = if rest_closure {
        // closure without finger I already: any point keeps it
        restoring_regions(doc.space, &[], &els, &frames[0])
    } else {
        let gens: Vec<_> = rest_sys.all_wrenches().cloned().collect();
        let facets =
            cone_facets(&gens, rest_sys.dim).map_err(|m| Error::input(file, "contacts", m))?;
        if facets.is_empty() {
            Vec::new() // the remaining wrenches span too little: −int pos S is empty
        } else {
            restoring_regions(doc.space, &facets, &els, &frames[0])
        }
    };
    if args.json {
        let v = GaitJson {
            grasp: file.display().to_string(),
            part: part.display().to_string(),
            space: doc.space,
            release: args.release,
            grasp_in_closure: full_closure,
            closure_without_finger: rest_closure,
            found: !regions.is_empty(),
            count: regions.len(),
            regions: &regions,
        };
        super::print_json(&super::json_object(&v)?)?;
    } else if rest_closure {
        println!(
            "the grasp is in closure without finger {}: the free finger may go anywhere",
            args.release
        );
    } else if regions.is_empty() {
        println!(
            "no single frictionless finger restores closure once finger {} is lifted",
            args.release
        );
    } else {
        println!(
            "{} regions where a free finger restores closure without finger {}:",
            regions.len(),
            args.release
        );
        let what = match doc.space {
            Space::Planar => "edge",
            Space::Spatial => "triangle",
        };
        for r in &regions {
            let pts: Vec<String> = r
                .points
                .iter()
                .map(|p| match doc.space {
                    Space::Planar => format!("({:.6}, {:.6})", p[0], p[1]),
                    Space::Spatial => format!("({:.6}, {:.6}, {:.6})", p[0], p[1], p[2]),
                })
                .collect();
            println!("  {what} {}: {}", r.element, pts.join(" "));
        }
    }
    Ok(if regions.is_empty() {
        Outcome::NoSolution
    } else {
        Outcome::Success
    })
}
