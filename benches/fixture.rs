//! The geometric stages of the planner before selection, on a block, a tessellated cylinder
//! and an L-bracket on the System 16 kit: resting faces, placements (grid and
//! contact-generated), candidate generation, interference filtering and pairwise conflicts.
//! A timed harness printing one row per part (the stages are milliseconds to seconds long).
//!
//! Then the whole planner (`clampwise plan` without the command line) on a 1-part job (the
//! bracket example), a 2-part job (a plate with a block on it, generated here) and the
//! 3-part assembly example: candidates, elements, quality, and seconds per stage (loading,
//! contacts, placements, candidates, interference, selection, quality, figures, …,
//! outputs), each job twice: `locating = "closure"` and `"deterministic"` (locators, then
//! clamps; accuracy, clamp forces, loading). `cargo bench --bench fixture -- plan` runs only
//! this part.

use std::path::Path;
use std::time::Instant;

use clampwise::doc::job::{JobDoc, LocatingMode};
use clampwise::fixture::plan::{plan, PlanOptions};
use clampwise::report::outputs::{write_outputs, OutputSet};

use clampwise::doc::kit::find_kit;
use clampwise::fixture::candidates::{generate, CandidateOptions};
use clampwise::fixture::interference::{conflicts, filter, PartSet};
use clampwise::fixture::placement::{contact_placements, grid_placements, PlacementOptions};
use clampwise::fixture::resting::resting_faces;
use clampwise::fixture::{Kit, Lattice};
use clampwise::part::primitive::{cuboid, cylinder, Tessellation};
use clampwise::part::TriMesh;
use clampwise::synth::cover::faces::l_bracket_mesh;
use nalgebra::Vector3;

#[path = "../tests/it/shapes.rs"]
mod shapes;

fn ms(t: Instant) -> f64 {
    t.elapsed().as_secs_f64() * 1e3
}

fn run(name: &str, mesh: &TriMesh, kit: &Kit, lattice: &Lattice) {
    let com = mesh.mass_properties().center_of_mass;
    let t = Instant::now();
    let faces = resting_faces(&mesh.vertices, &com).expect("hull");
    let t_rest = ms(t);
    let rest = faces.iter().find(|f| f.stable).expect("a stable face");
    let opts = PlacementOptions {
        rotation_step: 15f64.to_radians(),
        translation_steps: 4,
        symmetry: kit.symmetry,
        ..PlacementOptions::default()
    };
    let t = Instant::now();
    let grid = grid_placements(lattice, rest, &opts);
    let rested = mesh.transformed(&rest.pose);
    let (lo, hi) = rested.bounding_box().expect("mesh");
    let _ = lo;
    let section = rested.section(0.5 * (0.001 + hi.z.min(0.02)));
    let contact = contact_placements(lattice, rest, &section, 0.008, &opts);
    let t_place = ms(t);
    let placements: Vec<_> = contact.iter().chain(grid.iter()).take(40).collect();
    let (mut n_cand, mut n_kept, mut n_conf) = (0usize, 0usize, 0usize);
    let (mut t_gen, mut t_int, mut t_conf) = (0.0, 0.0, 0.0);
    for pl in &placements {
        let placed = vec![mesh.transformed(&pl.pose)];
        let t = Instant::now();
        let cands = generate(kit, lattice, &placed, &CandidateOptions::default());
        t_gen += ms(t);
        n_cand += cands.len();
        let t = Instant::now();
        let parts = PartSet::new(&placed).expect("mesh");
        let (kept, _) = filter(cands, kit, lattice, &parts, &[]);
        t_int += ms(t);
        n_kept += kept.len();
        let t = Instant::now();
        n_conf += conflicts(&kept, kit).len();
        t_conf += ms(t);
    }
    let k = placements.len().max(1) as f64;
    println!(
        "{name:<10} {:>6} {:>8.2} {:>6} {:>6} {:>8.1} | per placement ({} tried): {:>6.1} cand {:>6.1} kept {:>7.1} conflicts | gen {:>7.2} ms  interference {:>7.2} ms  conflicts {:>8.2} ms",
        mesh.triangles.len(),
        t_rest,
        grid.len(),
        contact.len(),
        t_place,
        placements.len(),
        n_cand as f64 / k,
        n_kept as f64 / k,
        n_conf as f64 / k,
        t_gen / k,
        t_int / k,
        t_conf / k,
    );
}

fn plan_row(name: &str, file: &Path) {
    for mode in [LocatingMode::Closure, LocatingMode::Deterministic] {
        plan_row_in(name, file, mode);
    }
}

fn plan_row_in(name: &str, file: &Path, mode: LocatingMode) {
    let mut job = JobDoc::read(file).expect("job");
    job.fixturing.locating = mode;
    let name = format!(
        "{name} {}",
        match mode {
            LocatingMode::Closure => "closure",
            LocatingMode::Deterministic => "deterministic",
        }
    );
    let t = Instant::now();
    let mut p = plan(&job, file, &PlanOptions::default()).expect("plan");
    let out = tempfile::tempdir().expect("temp dir");
    let t_out = Instant::now();
    let meshes = clampwise::batch::scene_meshes(&p.assembly_meshes);
    let set = OutputSet {
        layout: &p.layout,
        program: p.program.as_deref(),
        meshes: &meshes,
    };
    write_outputs(&set, out.path()).expect("outputs");
    p.timings
        .push(("outputs".into(), t_out.elapsed().as_secs_f64()));
    let total = t.elapsed().as_secs_f64();
    let q = p.layout.quality.as_ref().map_or(0.0, |q| q.value);
    println!(
        "{name:<36} parts {} bodies {} candidates {:>4} dropped {:>3} elements {} {} quality {:.6} total {:.2} s",
        job.parts.len(),
        p.body_names.len(),
        p.layout.candidates,
        p.layout.dropped.values().sum::<usize>(),
        p.chosen.len(),
        if p.feasible { "ok" } else { "infeasible" },
        q,
        total
    );
    let stages: Vec<String> = p
        .timings
        .iter()
        .map(|(k, v)| format!("{k} {v:.3}"))
        .collect();
    println!("    stages (s): {}", stages.join(", "));
}

fn plan_bench() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    println!("plan: whole planner per job");
    plan_row("bracket (1 part)", &root.join("examples/bracket/job.toml"));
    let dir = tempfile::tempdir().expect("temp dir");
    let file = shapes::plate_and_block_job(dir.path(), "");
    plan_row("plate+block (2 parts)", &file);
    plan_row(
        "assembly (3 parts)",
        &root.join("examples/assembly/job.toml"),
    );
}

fn main() {
    if std::env::args().skip(1).any(|a| a == "plan") {
        plan_bench();
        return;
    }
    plan_bench();
    let (_, doc) = find_kit("system16-metric", None).expect("kit");
    let kit = Kit::from_doc(&doc);
    let lattice = Lattice::new(&kit.table);
    println!("part       tris  rest ms  grid  contact place ms");
    run(
        "block",
        &cuboid(Vector3::new(0.12, 0.08, 0.04)),
        &kit,
        &lattice,
    );
    run(
        "cylinder",
        &cylinder(
            0.05,
            0.04,
            Tessellation {
                segments: 32,
                rings: 2,
            },
        ),
        &kit,
        &lattice,
    );
    // the 3 × 3 × 2 unit L-bracket scaled to 240 × 240 × 160 mm
    let mut l = l_bracket_mesh();
    l.vertices.iter_mut().for_each(|v| v.coords *= 0.08);
    run("L-bracket", &l, &kit, &lattice);
}
