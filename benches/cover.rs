//! Randomized covers (chapter 4) against the greedy baseline on candidate sets sampled from
//! real part boundaries (a box and an L-bracket mesh built in code), frictional contacts
//! (μ = 0.5, 6 rays per ring: 7 wrenches per candidate), in ℝ⁶ (one body, n = 10³, 10⁴,
//! 10⁵) and ℝ¹² (two bodies, n = 10³, 3·10³, 10⁴). The target is half of the exact quality
//! of all of `U` (the engine's). The cover and the greedy baseline both run with the
//! engine oracle (the one polytope engine), the greedy's capped at
//! [`SCALE_TOLERANCE`]'s 40,000 facets as the selection's MaxScale questions are (the
//! cover module's former expanding oracle had a 20,000-facet budget), the greedy up to
//! n = 10⁴ in ℝ⁶ and n = 3·10³ in ℝ¹² (`greedy-all` runs it on every case). A timed harness
//! that prints one table row per case (the runs are seconds long, too long for criterion's
//! repeated sampling).
//!
//! `cargo bench --bench cover` runs every case; `-- quick` only the n = 10³ ones; `-- r6` /
//! `-- r12` select the space; `n=<N>` one size (any, in each space selected); `seed=<N>`
//! the cover's seed (default 1); `ours` skips the greedy; `greedy-all` runs the greedy on
//! every case.
//!
//! ## Measured (2026-12-24, one run each, 2 cores)
//!
//! `cargo bench --bench cover -- r6`, `-- r6 n=1000`, `-- quick` and `-- r12 n=3000`, the
//! greedy with the capped engine oracle (the ℝ⁶ n = 10⁴ row with the exact one, which
//! does not reach the cap there; the ℝ¹² n = 10⁴ row, without a greedy, is the morning's):
//!
//! | space | n | target | cover time s | size | before pruning | quality | greedy time s | greedy size | greedy quality | speed-up |
//! |---|---|---|---|---|---|---|---|---|---|---|
//! | ℝ⁶ | 1000 | 0.3156 | 0.08 | 6 | 25 | 0.3323 | 0.001 | 6 | 0.3382 | 0.01× |
//! | ℝ⁶ | 10000 | 0.3276 | 0.11 | 6 | 43 | 0.3398 | 0.87 | 7 | 0.3815 | 7.6× |
//! | ℝ⁶ | 100000 | 0.3352 | 0.32 | 6 | 26 | 0.3428 | - | - | - | - |
//! | ℝ¹² | 1000 | 0.1619 | 1.85 | 13 | 65 | 0.1621 | 7.44 | 12 | 0.1649 | 4.0× |
//! | ℝ¹² | 3000 | 0.1653 | 5.54 | 13 | 61 | 0.1654 | 108.70 | 15 | 0.1731 | 19.6× |
//! | ℝ¹² | 10000 | 0.1633 | 3.49 | 14 | 61 | 0.1634 | - | - | - | - |
//!
//! The greedy ratio in ℝ¹² (our size over the greedy's): 13/12 = 1.08 at n = 10³ and
//! 13/15 = 0.87 at n = 3·10³. In ℝ⁶ at n = 10³ the greedy with the engine oracle is faster
//! than the randomized cover (six exact engine runs on a few points each); from n = 10⁴ the
//! cover's sampling wins. With the former expanding oracle the greedy took 0.19 / 2.22 s in
//! ℝ⁶ and 35.77 / 256.67 s in ℝ¹² (sizes 6 / 8 and 12 / 18); the exact engine oracle ran
//! past 15 minutes at n = 3·10³ in ℝ¹², hence the cap. Above ℝ⁶ the pruning is backward
//! elimination only (no refine
//! greedy, no exchange); each drop is first tried as a certified refutation (rays toward
//! the removed candidate's wrenches, a few dual-ascent steps) before the engine's
//! threshold run, and the quality before pruning is computed beside the pruning.
//!
//! Against the 2026-12-13 table (then with the expanding oracle): ℝ⁶ 0.68 / 0.95 / 2.52 s
//! → 0.06 / 0.12 / 0.31 s with sizes 6 / 7 / 8 → 6 / 6 / 6; ℝ¹² n = 10³ 12.45 → 1.56 s,
//! n = 10⁴ 30.0 → 3.49 s. The ℝ¹² targets moved (0.1213 → 0.1619 at n = 10³): the old
//! "quality of U" was the expanding oracle's budget-capped lower bound, not the exact
//! value. Timings on this shared machine vary by up to 2× with the load.

use std::time::Instant;

use clampwise::fixture::plan::select::SCALE_TOLERANCE;
use clampwise::part::primitive::cuboid;
use clampwise::synth::cover::faces::{contact_candidates, l_bracket_mesh, sample_boundary};
use clampwise::synth::cover::oracle::recheck_quality;
use clampwise::synth::cover::{
    self, greedy_cover, Candidates, CoverMeasure, CoverOptions, EngineOracle, Target,
};
use clampwise::wrench::{BodyFrame, ContactModel, FrictionOptions};
use nalgebra::Vector3;

fn friction() -> FrictionOptions {
    FrictionOptions {
        cone_points: 6,
        ..FrictionOptions::default()
    }
}

fn one_body(n: usize, seed: u64) -> Candidates {
    let mesh = l_bracket_mesh();
    let frame = BodyFrame::of_mesh(&mesh);
    let pts: Vec<_> = sample_boundary(&mesh, n, seed)
        .into_iter()
        .map(|p| (0, p))
        .collect();
    contact_candidates(
        &pts,
        ContactModel::Coulomb { mu: 0.5 },
        &[frame],
        &friction(),
    )
    .expect("valid contacts")
}

fn two_bodies(n: usize, seed: u64) -> Candidates {
    let a = l_bracket_mesh();
    let b = cuboid(Vector3::new(3.0, 2.0, 1.0));
    let frames: [BodyFrame; 2] = [BodyFrame::of_mesh(&a), BodyFrame::of_mesh(&b)];
    let mut pts: Vec<_> = sample_boundary(&a, n / 2, seed)
        .into_iter()
        .map(|p| (0, p))
        .collect();
    pts.extend(
        sample_boundary(&b, n - n / 2, seed + 1)
            .into_iter()
            .map(|p| (1, p)),
    );
    contact_candidates(
        &pts,
        ContactModel::Coulomb { mu: 0.5 },
        &frames,
        &friction(),
    )
    .expect("valid contacts")
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let quick = args.iter().any(|a| a == "quick");
    let want = |space: &str| {
        !args.iter().any(|a| a == "r6" || a == "r12") || args.iter().any(|a| a == space)
    };
    let mut cases: Vec<(&str, usize)> = Vec::new();
    if want("r6") {
        cases.extend([("r6", 1_000), ("r6", 10_000), ("r6", 100_000)]);
    }
    if want("r12") {
        cases.extend([("r12", 1_000), ("r12", 3_000), ("r12", 10_000)]);
    }
    if quick {
        cases.retain(|c| c.1 <= 1_000);
    }
    if let Some(only) = args.iter().find_map(|a| a.strip_prefix("n=")) {
        // Any size, in each space selected.
        let only: usize = only.parse().expect("n=<number>");
        cases.dedup_by_key(|c| c.0);
        for c in cases.iter_mut() {
            c.1 = only;
        }
    }
    let ours_only = args.iter().any(|a| a == "ours");
    let greedy_all = args.iter().any(|a| a == "greedy-all");
    let seed: u64 = args
        .iter()
        .find_map(|a| a.strip_prefix("seed="))
        .map_or(1, |s| s.parse().expect("seed=<number>"));
    let oracle = match args.iter().find_map(|a| a.strip_prefix("oracle=")) {
        None | Some("engine") => cover::OracleKind::Engine,
        Some(o) => panic!("oracle=engine (the one oracle for the ball), not {o}"),
    };
    println!(
        "| space | n | target | cover time s | size | before pruning | quality | rounds (c) | iterations (successful) | greedy time s | greedy size | greedy quality | speed-up |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|---|");
    for (space, n) in cases {
        let cands = if space == "r6" {
            one_body(n, 1)
        } else {
            two_bodies(n, 1)
        };
        let all: Vec<usize> = (0..cands.len()).collect();
        let rho_u = cover::quality(&cands, &all, &Target::Ball).expect("the engine does not fail");
        let target = 0.5 * rho_u;
        let t0 = Instant::now();
        let r = cover::min_cover(
            &cands,
            &CoverMeasure::Ball,
            target,
            &CoverOptions {
                oracle,
                ..CoverOptions::with_seed(seed)
            },
        )
        .expect("valid request");
        let t_cover = t0.elapsed().as_secs_f64();
        let q = recheck_quality(&cands.points_of(&r.indices), &Target::Ball, Some(target))
            .expect("the ball needs no LP")
            .0;
        let greedy_max = if greedy_all {
            usize::MAX
        } else if space == "r6" {
            10_000
        } else {
            3_000
        };
        let (tg, gs, gq) = if n <= greedy_max && !ours_only {
            // Capped as the selection's MaxScale questions are: the exact engine's
            // answers on every growth step took more than 15 minutes at n = 3·10³ in ℝ¹².
            let o = EngineOracle {
                tolerance: SCALE_TOLERANCE,
                ..EngineOracle::new(Target::Ball)
            };
            let t1 = Instant::now();
            let g = greedy_cover(&cands, &o, Some(target), None)
                .expect("the engine oracle does not fail");
            let tg = t1.elapsed().as_secs_f64();
            let gq = recheck_quality(&cands.points_of(&g.indices), &Target::Ball, Some(target))
                .expect("the ball needs no LP")
                .0;
            (
                format!("{tg:.3}"),
                g.indices.len().to_string(),
                format!("{gq:.4}"),
            )
                .into()
        } else {
            None
        }
        .map_or(
            ("-".into(), "-".into(), "-".into()),
            |x: (String, String, String)| x,
        );
        let speedup = tg
            .parse::<f64>()
            .map_or("-".to_string(), |t| format!("{:.2}×", t / t_cover));
        let cs: Vec<String> = r.rounds.iter().map(|x| x.c.to_string()).collect();
        println!(
            "| ℝ{} | {n} | {target:.4} | {t_cover:.2} | {} | {} | {q:.4} | {} | {} ({}) | {tg} | {gs} | {gq} | {speedup} |",
            if space == "r6" { "⁶" } else { "¹²" },
            r.indices.len(),
            r.indices_before_pruning.len(),
            cs.join(","),
            r.iterations,
            r.successful_iterations,
        );
    }
}
