//! Randomized covers (chapter 4) against the greedy baseline on candidate sets sampled from
//! real part boundaries (a box and an L-bracket mesh built in code), frictional contacts
//! (μ = 0.5, 6 rays per ring: 7 wrenches per candidate), in ℝ⁶ (one body, n = 10³, 10⁴,
//! 10⁵) and ℝ¹² (two bodies, n = 10³, 10⁴). The target is half of the quality all of `U`
//! reaches. The greedy baseline runs up to n = 10⁴ in ℝ⁶ and n = 10³ in ℝ¹² (`greedy-all`
//! runs it on every case). A timed harness that prints one table row per case (the runs
//! are seconds long, too long for criterion's repeated sampling).
//!
//! `cargo bench --bench cover` runs every case; `-- quick` only the n = 10³ ones; `-- r6` /
//! `-- r12` select the space; `n=<N>` one size; `seed=<N>` the cover's seed (default 1);
//! `ours` skips the greedy; `greedy-all` runs the greedy on every case.
//!
//! ## Measured (2026-12-13, 2 cores shared with two other engineers' builds and tests)
//!
//! `-- r6`, load average 3.7–3.8 (`uptime`):
//!
//! | space | n | target | cover time s | size | before pruning | quality | greedy time s | greedy size | greedy quality | speed-up |
//! |---|---|---|---|---|---|---|---|---|---|---|
//! | ℝ⁶ | 1000 | 0.3156 | 0.68 | 6 | 28 | 0.3185 | 1.65 | 6 | 0.3327 | 2.4× |
//! | ℝ⁶ | 10000 | 0.3276 | 0.95 | 7 | 43 | 0.3304 | 21.88 | 8 | 0.3774 | 23.1× |
//! | ℝ⁶ | 100000 | 0.3352 | 2.52 | 8 | 33 | 0.3655 | - | - | - | - |
//!
//! ℝ⁶, n = 10⁴, seeds 1–12 (`-- r6 n=10000 ours seed=S`): sizes 7 7 6 6 7 6 6 6 7 7 8 6
//! (mean 6.6, at most 8), 0.7–1.2 s each. The greedy gives 8 here; in the previous
//! session, before `hyperplane_through` changed its floating-point rounding, it gave 6 on
//! the same candidates, so the sizes are 1.0–1.33× the better of the two greedy runs.
//!
//! `-- r12`, load average 3.7 (19:24–19:27 UTC):
//!
//! | space | n | target | cover time s | size | before pruning | quality | greedy time s | greedy size | greedy quality | speed-up |
//! |---|---|---|---|---|---|---|---|---|---|---|
//! | ℝ¹² | 1000 | 0.1213 | 12.45 | 12 | 65 | 0.1230 | 120.73 | 10 | 0.1282 | 9.7× |
//! | ℝ¹² | 10000 | 0.1348 | 30.01 | 13 | 61 | 0.1368 | (≫ 595, not finished) | - | - | (≳ 20×, extrapolated) |
//!
//! Above ℝ⁶ the pruning is backward elimination only (no refine greedy, no exchange: a
//! threshold call costs up to seconds there), hence 1.2× the greedy's size at n = 10³.
//!
//! The greedy in ℝ¹² at n = 10⁴ did not finish within 595 s (load about 6, killed); its
//! work per step grows with the number of candidates beyond the nearest facet, so from the
//! n = 10³ figure it should take about 10× that (on the order of 10³ s). That row is an
//! extrapolation, not a measurement.
//!
//! Timings on this shared machine vary by 2× with the load: the same ℝ¹² n = 10⁴ run took
//! 31.6 s and 70.2 s minutes apart, the second during a concurrent build. The ℝ¹²
//! "regression" of the previous session (67 s → 133 s) is not reproduced: both ℝ¹² cases
//! find their cover in the first sample (c = 2, 1 iteration), and the time goes to the
//! all-of-`U` check and the threshold pruning, whose hot spot (46 %) was
//! `oracle::hyperplane_through`, now forward elimination plus back-substitution (a third
//! of the flops of the former Gauss–Jordan): 21.2 s → 9.0 s at n = 10³ under similar load.

use std::time::Instant;

use clampwise::part::primitive::cuboid;
use clampwise::synth::cover::faces::{contact_candidates, l_bracket_mesh, sample_boundary};
use clampwise::synth::cover::oracle::recheck_quality;
use clampwise::synth::cover::{
    self, greedy_cover, Candidates, CoverMeasure, CoverOptions, ExpandingOracle, Gauge,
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
        cases.extend([("r12", 1_000), ("r12", 10_000)]);
    }
    if quick {
        cases.retain(|c| c.1 <= 1_000);
    }
    if let Some(only) = args.iter().find_map(|a| a.strip_prefix("n=")) {
        let only: usize = only.parse().expect("n=<number>");
        cases.retain(|c| c.1 == only);
    }
    let ours_only = args.iter().any(|a| a == "ours");
    let greedy_all = args.iter().any(|a| a == "greedy-all");
    let seed: u64 = args
        .iter()
        .find_map(|a| a.strip_prefix("seed="))
        .map_or(1, |s| s.parse().expect("seed=<number>"));
    let oracle = match args.iter().find_map(|a| a.strip_prefix("oracle=")) {
        None | Some("engine") => cover::OracleKind::Engine,
        Some("expanding") => cover::OracleKind::Expanding,
        Some(o) => panic!("oracle=engine|expanding, not {o}"),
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
        let rho_u = cover::quality(&cands, &all, &Gauge::Ball).expect("the engine does not fail");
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
        let q = recheck_quality(&cands.points_of(&r.indices), &Gauge::Ball, Some(target))
            .expect("the ball needs no LP")
            .0;
        let greedy_max = if greedy_all {
            usize::MAX
        } else if space == "r6" {
            10_000
        } else {
            1_000
        };
        let (tg, gs, gq) = if n <= greedy_max && !ours_only {
            let o = ExpandingOracle::new(Gauge::Ball);
            let t1 = Instant::now();
            let g = greedy_cover(&cands, &o, Some(target), None)
                .expect("the expanding oracle does not fail");
            let tg = t1.elapsed().as_secs_f64();
            let gq = recheck_quality(&cands.points_of(&g.indices), &Gauge::Ball, Some(target))
                .expect("the ball needs no LP")
                .0;
            (
                format!("{tg:.2}"),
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
            .map_or("-".to_string(), |t| format!("{:.1}×", t / t_cover));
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
