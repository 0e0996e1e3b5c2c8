//! Benchmarks of the measures engine against facet enumeration (the hull twin).
//!
//! `cargo bench --bench measures -- --warm-up-time 1 --measurement-time 3`
//!
//! - `ball-sum/{engine,hull}/n`: the residual radius of `n` contacts × 8 cone edges in ℝ⁶
//!   (n = 4, 8, 16), support-function engine vs. enumerating the hull's facets;
//! - `ball-assembly/{engine,engine-1e-3,engine-1e-2,hull}/k`: 2- and 3-body assemblies
//!   (ℝ¹², ℝ¹⁸), exact and with a certified relative gap (a case whose single run exceeds
//!   5 s of CPU is reported, not benchmarked); the hull only for k = 2 and only with
//!   `CLAMPWISE_BENCH_SLOW=1` (one run takes minutes);
//! - `ball-max/{engine,enumeration}/n`: the `max` model (Minkowski sum of the contacts'
//!   hulls) for n = 3..8, the engine vs. the hull of all `∏(m_i + 1)` Minkowski points
//!   (enumeration for n = 3, and n = 4 with `CLAMPWISE_BENCH_SLOW=1`; benchmarked when
//!   one run takes at most 2 s).
//!
//! - `figures/{before,after}/{ball,ball-k}/k`: the certified bounds of stacked assemblies
//!   (the `assembly` generator, k = 2, 3, 4: ℝ¹², ℝ¹⁸, ℝ²⁴) as the plan computes them: the
//!   engine at the plan's high-dimension tolerance tightened with the axis rays
//!   (`before`), and also with the block sections and the dual ascent
//!   (`after`, `measure::sections`); the probe prints the relative gap of each.
//!
//! - `figures-stacks/sections-vs-exact/{ball,ball-k}/2`: on 20 two-body stacks (ℝ¹²) the
//!   block sections' lower and upper bounds against the engine's exact value.
//!
//! - `figures-stacks/{before,after}/{ball,ball-k}/k`: the same on 20 random stacked
//!   assemblies each (a plate, blocks in its pockets, pins in the blocks, friction
//!   0.2–0.5: `tests/it/stacks.rs`) for k = 3 (ℝ¹⁸) and k = 4 (ℝ²⁴), probe only: each
//!   case's gap, then the median and largest gap and the CPU time per case; and
//!   `figures-stacks/after/ellipsoid/k`, the ellipsoid figure `measure` computes there.
//!
//! Measured 2026-12-24 (probes only, CPU per case): the engine's facet cap above ℝ¹²
//! lowered from 400,000 to 40,000 (`fixture::plan::HIGH_DIM_MAX_FACETS`) left every
//! `after` bound the same (generator k = 3, 4 and the medians and largest gaps of both
//! stack sets) and took ball-k from 1.26 to 0.24 s in ℝ¹⁸ and from 2.08 to 1.09 s in ℝ²⁴
//! (generator), the stacks from 1.31 to 0.55 s (ℝ¹⁸) and 2.24 to 1.66 s (ℝ²⁴). Gaps of the
//! `after` figures: generator ball / ball-k 2.2 % / 7.0 % (ℝ¹⁸), 6.1 % / 8.1 % (ℝ²⁴);
//! stacks median (largest) ball-k 15.0 % (21.8 %) in ℝ¹⁸, 10.8 % (21.5 %) in ℝ²⁴.
//! The ellipsoid figure of the stacks (one round of cutting planes on the block sections,
//! CPU per case): median (largest) gap 12.9 % (24.1 %) in ℝ¹⁸ at 0.53 s, 12.9 % (23.6 %)
//! in ℝ²⁴ at 1.33 s; before the SOCP retries (looser tolerance, then the nearest quarter
//! of the cuts) one stack in each set kept only the pure-force upper bound (69 %, 62 %).
//!
//! `figures-stacks/sections-vs-exact` (2026-12-24, 17 of the 20 stacks have an exact value
//! within the engine's caps): lower/exact median 0.870 (smallest 0.771) for the ball and
//! 0.845 (0.723) for ball-k, upper/exact median 1.0000 (largest 1.0125, 1.0209): the dual
//! ascent's upper bound is the exact value on most stacks, and the gap is the sections'
//! lower bound (the harmonic and quadratic combinations over the blocks).
//!
//! Before each case its value, bounds and number of support queries are printed to stderr
//! with the CPU time per run of this thread (load-independent, unlike criterion's wall
//! clock on a shared machine). These probes obey the benchmark filter (a case is probed
//! when its label contains the filter), and the `max` probes also run a few more seeds
//! (`ball-max/engine/n/seed-s`) so the figure is not one lucky grasp. With
//! `CLAMPWISE_BENCH_PROBE_ONLY=1` only the probes run (no criterion measurement).

#[path = "../tests/it/stacks.rs"]
mod stacks;

use std::hint::black_box;
use std::time::{Duration, Instant};

use clampwise::fixture::plan::quality_tolerance;
use clampwise::measure::ball::{ball_by_enumeration, minkowski_points};
use clampwise::measure::hull::ConvexHull;
use clampwise::measure::{
    cross, engine, largest_scale, sections, Bounds, EngineResult, ForceModel, SupportSet, Target,
    Tolerance,
};
use clampwise::wrench::{
    BodyFrame, ConeApprox, Contact, ContactModel, FrictionOptions, Space, WrenchSystem,
};
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use nalgebra::{DVector, Point3, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const EDGES: FrictionOptions = FrictionOptions {
    cone_points: 8,
    approx: ConeApprox::EdgesOnly,
};

fn box_contacts(rng: &mut ChaCha8Rng, n: usize, body: usize, mu: f64) -> Vec<Contact> {
    let h = [1.0, 0.7, 0.5];
    (0..n)
        .map(|i| {
            let face = if i < 6 { i } else { rng.random_range(0..6) };
            let axis = face / 2;
            let sign = if face % 2 == 0 { 1.0 } else { -1.0 };
            let mut p = [0.0; 3];
            for (k, pk) in p.iter_mut().enumerate() {
                *pk = rng.random_range(-h[k]..h[k]) * 0.9;
            }
            p[axis] = sign * h[axis];
            let mut nn = Vector3::zeros();
            nn[axis] = -sign;
            Contact {
                point: Point3::from(p),
                normal: nn,
                body,
                reaction_body: None,
                model: ContactModel::Coulomb { mu },
            }
        })
        .collect()
}

/// A spatial grasp of `n` contacts in closure.
fn grasp(n: usize, seed: u64) -> WrenchSystem {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    loop {
        let cs = box_contacts(&mut rng, n, 0, 0.5);
        let sys = WrenchSystem::new(Space::Spatial, &cs, &[BodyFrame::default()], &EDGES).unwrap();
        let r =
            largest_scale(&sys, &ForceModel::Sum, &Target::Ball, &Tolerance::default()).unwrap();
        if r.closure && r.bounds.value > 0.01 {
            return sys;
        }
    }
}

/// `k` boxes in a row, `per` fixture contacts each and one contact between neighbours.
fn assembly(k: usize, per: usize, seed: u64) -> WrenchSystem {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    loop {
        let mut cs = Vec::new();
        for b in 0..k {
            cs.extend(box_contacts(&mut rng, per, b, 0.5));
        }
        for b in 1..k {
            cs.push(Contact {
                point: Point3::new(1.0, 0.0, 0.0),
                normal: Vector3::new(-1.0, 0.0, 0.0),
                body: b,
                reaction_body: Some(b - 1),
                model: ContactModel::Coulomb { mu: 0.5 },
            });
        }
        let frames = vec![BodyFrame::default(); k];
        let sys = WrenchSystem::new(Space::Spatial, &cs, &frames, &EDGES).unwrap();
        let r = largest_scale(
            &sys,
            &ForceModel::Sum,
            &Target::Ball,
            &Tolerance::with_rel_gap(1e-2),
        )
        .unwrap();
        if r.closure && r.bounds.value > 0.005 {
            return sys;
        }
    }
}

fn points(sys: &WrenchSystem) -> Vec<DVector<f64>> {
    sys.all_wrenches().cloned().collect()
}

fn bench_sum(c: &mut Criterion) {
    let mut g = c.benchmark_group("ball-sum");
    g.sample_size(20);
    for n in [4usize, 8, 16] {
        if !wanted(&format!("ball-sum/engine/{n}")) && !wanted(&format!("ball-sum/hull/{n}")) {
            continue;
        }
        let sys = grasp(n, n as u64);
        let pts = points(&sys);
        probe(&format!("ball-sum/engine/{n}"), || {
            largest_scale(&sys, &ForceModel::Sum, &Target::Ball, &Tolerance::default()).unwrap()
        });
        if !probe_only() {
            g.bench_with_input(BenchmarkId::new("engine", n), &sys, |b, s| {
                b.iter(|| {
                    largest_scale(
                        black_box(s),
                        &ForceModel::Sum,
                        &Target::Ball,
                        &Tolerance::default(),
                    )
                    .unwrap()
                })
            });
        }
        probe_value(&format!("ball-sum/hull/{n}"), || {
            ball_by_enumeration(&pts).unwrap()
        });
        if !probe_only() {
            g.bench_with_input(BenchmarkId::new("hull", n), &pts, |b, p| {
                b.iter(|| ball_by_enumeration(black_box(p)).unwrap())
            });
        }
    }
    g.finish();
}

/// True when `CLAMPWISE_BENCH_SLOW=1`: also run the slow enumeration twins (the ℝ¹² hull
/// of the 2-body assembly, the 6561-point Minkowski hull of 4 contacts).
fn slow() -> bool {
    std::env::var_os("CLAMPWISE_BENCH_SLOW").is_some_and(|v| v == "1")
}

/// The benchmark filter: the first positional argument (criterion's own rule), skipping
/// the values of the options that take one.
fn filter() -> Option<String> {
    let with_value = [
        "--warm-up-time",
        "--measurement-time",
        "--sample-size",
        "--save-baseline",
        "--baseline",
        "--baseline-lenient",
        "--load-baseline",
        "--nresamples",
        "--noise-threshold",
        "--confidence-level",
        "--significance-level",
        "--plotting-backend",
        "--output-format",
        "--profile-time",
        "--color",
        "--format",
        "--logfile",
    ];
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        if a.starts_with('-') {
            if with_value.contains(&a.as_str()) {
                args.next();
            }
            continue;
        }
        return Some(a);
    }
    None
}

/// True when the case `label` is selected by the filter.
fn wanted(label: &str) -> bool {
    filter().is_none_or(|f| label.contains(&f))
}

/// True when `CLAMPWISE_BENCH_PROBE_ONLY=1`: probes only, no criterion measurement.
fn probe_only() -> bool {
    std::env::var_os("CLAMPWISE_BENCH_PROBE_ONLY").is_some_and(|v| v == "1")
}

/// CPU time consumed by this thread, in seconds: the first field of
/// `/proc/thread-self/schedstat` (nanoseconds on the CPU), else utime + stime from
/// `/proc/thread-self/stat` (clock ticks, assumed 100 Hz). `None` off Linux.
fn thread_cpu_seconds() -> Option<f64> {
    if let Ok(s) = std::fs::read_to_string("/proc/thread-self/schedstat") {
        if let Some(ns) = s
            .split_whitespace()
            .next()
            .and_then(|x| x.parse::<f64>().ok())
        {
            return Some(ns * 1e-9);
        }
    }
    let s = std::fs::read_to_string("/proc/thread-self/stat").ok()?;
    let rest = &s[s.rfind(')')? + 2..];
    let f: Vec<&str> = rest.split_whitespace().collect();
    let ut: f64 = f.get(11)?.parse().ok()?;
    let st: f64 = f.get(12)?.parse().ok()?;
    Some((ut + st) / 100.0)
}

/// One run of `f` and its CPU seconds on this thread (wall seconds where the thread
/// clock is not available).
fn cpu_once<T>(f: impl FnOnce() -> T) -> (T, f64) {
    let wall = Instant::now();
    let c0 = thread_cpu_seconds();
    let out = f();
    let spent = match (c0, thread_cpu_seconds()) {
        (Some(a), Some(z)) => z - a,
        _ => wall.elapsed().as_secs_f64(),
    };
    (out, spent)
}

/// CPU time per run of `f` (repeated until 0.3 s of CPU and 3 runs, or one run over 2 s):
/// unlike criterion's wall-clock figures it does not grow when other processes share
/// the cores. Falls back to wall time without `/proc`.
fn cpu_per_run<T>(f: impl Fn() -> T) -> (Duration, usize) {
    let now = thread_cpu_seconds;
    let wall = Instant::now();
    let c0 = now();
    let mut runs = 0usize;
    loop {
        black_box(f());
        runs += 1;
        let spent = match (c0, now()) {
            (Some(a), Some(b)) => b - a,
            _ => wall.elapsed().as_secs_f64(),
        };
        if (spent >= 0.3 && runs >= 3) || spent > 2.0 {
            return (Duration::from_secs_f64(spent / runs as f64), runs);
        }
    }
}

/// One run of an engine case printed before the measurement (queries = support
/// queries), with its CPU time per run. Returns the CPU time per run (zero when the
/// filter skips the case).
fn probe(label: &str, f: impl Fn() -> EngineResult) -> Duration {
    if !wanted(label) {
        return Duration::ZERO;
    }
    let r = f();
    let (cpu, runs) = cpu_per_run(&f);
    eprintln!(
        "{label}: value {:.9} bounds [{:.9}, {:.9}] exact {} queries {}; cpu {:.3} ms/run ({runs} runs)",
        r.bounds.value,
        r.bounds.lower,
        r.bounds.upper,
        r.bounds.exact,
        r.bounds.iterations,
        cpu.as_secs_f64() * 1e3
    );
    cpu
}

/// As [`probe`] for a facet-enumeration twin returning the value.
fn probe_value(label: &str, f: impl Fn() -> f64) -> Duration {
    if !wanted(label) {
        return Duration::ZERO;
    }
    let v = f();
    let (cpu, runs) = cpu_per_run(&f);
    eprintln!(
        "{label}: value {v:.9}; cpu {:.3} ms/run ({runs} runs)",
        cpu.as_secs_f64() * 1e3
    );
    cpu
}

fn bench_assembly(c: &mut Criterion) {
    let mut g = c.benchmark_group("ball-assembly");
    g.sample_size(10);
    for k in [2usize, 3] {
        let tols = [
            ("engine", Tolerance::default()),
            ("engine-1e-3", Tolerance::with_rel_gap(1e-3)),
            ("engine-1e-2", Tolerance::with_rel_gap(1e-2)),
        ];
        let label = |name: &str| format!("ball-assembly/{name}/{k}");
        let hull = k == 2 && slow() && wanted(&label("hull"));
        if !hull && !tols.iter().any(|(name, _)| wanted(&label(name))) {
            continue;
        }
        let sys = assembly(k, 4, 100 + k as u64);
        eprintln!(
            "ball-assembly/{k}: {} bodies, {} contacts, {} wrenches in R^{}",
            k,
            sys.contacts.len(),
            sys.all_wrenches().count(),
            sys.dim
        );
        for (name, tol) in tols {
            let once = probe(&label(name), || {
                largest_scale(&sys, &ForceModel::Sum, &Target::Ball, &tol).unwrap()
            });
            if once > Duration::from_secs(5) {
                eprintln!(
                    "ball-assembly/{name}/{k}: one run takes over 5 s of CPU, not benchmarked"
                );
                continue;
            }
            if probe_only() {
                continue;
            }
            g.bench_with_input(BenchmarkId::new(name, k), &sys, |b, s| {
                b.iter(|| {
                    largest_scale(black_box(s), &ForceModel::Sum, &Target::Ball, &tol).unwrap()
                })
            });
        }
        // The hull of 72 points in ℝ¹² runs for minutes: only with CLAMPWISE_BENCH_SLOW=1.
        if hull {
            let pts = points(&sys);
            probe_value(&label("hull"), || ball_by_enumeration(&pts).unwrap());
            if !probe_only() {
                g.bench_with_input(BenchmarkId::new("hull", k), &pts, |b, p| {
                    b.iter(|| ball_by_enumeration(black_box(p)).unwrap())
                });
            }
        }
    }
    g.finish();
}

/// Extra grasp seeds probed (not benchmarked) for the `max` model at each `n`.
const MAX_EXTRA_SEEDS: [u64; 4] = [2, 3, 4, 5];

fn bench_max(c: &mut Criterion) {
    let mut g = c.benchmark_group("ball-max");
    g.sample_size(10);
    for n in 3usize..=8 {
        let label = format!("ball-max/engine/{n}");
        if wanted(&label) {
            let sys = grasp(n, 1000 + n as u64);
            probe(&label, || {
                largest_scale(&sys, &ForceModel::Max, &Target::Ball, &Tolerance::default()).unwrap()
            });
            for s in MAX_EXTRA_SEEDS {
                let other = grasp(n, 1000 * s + n as u64);
                probe(&format!("{label}/seed-{s}"), || {
                    largest_scale(
                        &other,
                        &ForceModel::Max,
                        &Target::Ball,
                        &Tolerance::default(),
                    )
                    .unwrap()
                });
            }
            if !probe_only() {
                g.bench_with_input(BenchmarkId::new("engine", n), &sys, |b, s| {
                    b.iter(|| {
                        largest_scale(
                            black_box(s),
                            &ForceModel::Max,
                            &Target::Ball,
                            &Tolerance::default(),
                        )
                        .unwrap()
                    })
                });
            }
        }
        // The 6561-point hull of n = 4 takes long: only with CLAMPWISE_BENCH_SLOW=1.
        let label = format!("ball-max/enumeration/{n}");
        if (n == 3 || (n == 4 && slow())) && wanted(&label) {
            let sys = grasp(n, 1000 + n as u64);
            // ∏(m_i + 1) = 9^n Minkowski points: 729 for n = 3, 6561 for n = 4.
            let mink = minkowski_points(&sys.contacts);
            eprintln!("{label}: {} points", mink.len());
            let once = probe_value(&label, || ConvexHull::new(&mink).unwrap().min_offset());
            if once > Duration::from_secs(2) {
                eprintln!("{label}: one run takes over 2 s, not benchmarked");
                continue;
            }
            if !probe_only() {
                g.bench_with_input(BenchmarkId::new("enumeration", n), &mink, |b, p| {
                    b.iter(|| ConvexHull::new(black_box(p)).unwrap().min_offset())
                });
            }
        }
    }
    g.finish();
}

/// The figure's bounds as the plan computes them: the engine at the plan's tolerance and
/// the axis rays, and with `sections` also the block sections.
fn figure_bounds(set: &SupportSet, target: &Target, with_sections: bool) -> Bounds {
    let r = engine::run(set, target, &quality_tolerance(set.dim()), None);
    let mut b = cross::tighten(r.bounds, cross::axis_ray_bounds(set, target).unwrap());
    if with_sections {
        b = cross::tighten(b, sections::section_bounds(set, target, 6).unwrap());
    }
    b
}

fn bench_figures(c: &mut Criterion) {
    let mut g = c.benchmark_group("figures");
    g.sample_size(10);
    for k in [2usize, 3, 4] {
        let sys = assembly(k, 4, 100 + k as u64);
        let set = SupportSet::from_system(&sys, &ForceModel::Sum).unwrap();
        for (tname, target) in [
            ("ball", Target::Ball),
            ("ball-k", Target::BallPerBody { block: 6 }),
        ] {
            for (name, with) in [("before", false), ("after", true)] {
                let label = format!("figures/{name}/{tname}/{k}");
                if !wanted(&label) {
                    continue;
                }
                let b = figure_bounds(&set, &target, with);
                let (cpu, runs) = cpu_per_run(|| figure_bounds(&set, &target, with));
                eprintln!(
                    "{label}: R^{} bounds [{:.6}, {:.6}] gap {:.1} % ({}); cpu {:.3} s/run ({runs} runs)",
                    sys.dim,
                    b.lower,
                    b.upper,
                    100.0 * b.rel_gap(),
                    b.method,
                    cpu.as_secs_f64()
                );
                if probe_only() || cpu > Duration::from_secs(5) {
                    continue;
                }
                g.bench_function(BenchmarkId::new(format!("{name}/{tname}"), k), |bch| {
                    bch.iter(|| figure_bounds(black_box(&set), &target, with))
                });
            }
        }
    }
    g.finish();
}

/// Seeds of the stacked assemblies per body count.
const STACK_SEEDS: u64 = 20;

fn bench_stacks(_c: &mut Criterion) {
    stacks_sections_against_exact();
    for k in [3usize, 4] {
        stacks_ellipsoid(k);
        for (tname, target) in [
            ("ball", Target::Ball),
            ("ball-k", Target::BallPerBody { block: 6 }),
        ] {
            for (name, with) in [("before", false), ("after", true)] {
                let label = format!("figures-stacks/{name}/{tname}/{k}");
                if !wanted(&label) {
                    continue;
                }
                let mut gaps = Vec::new();
                let mut cpu = 0.0;
                for seed in 0..STACK_SEEDS {
                    let sys = stacks::stacked_assembly(seed, k);
                    let set = SupportSet::from_system(&sys, &ForceModel::Sum).unwrap();
                    let (b, spent) = cpu_once(|| figure_bounds(&set, &target, with));
                    cpu += spent;
                    eprintln!(
                        "{label}/seed-{seed}: R^{} bounds [{:.6}, {:.6}] gap {:.1} %; cpu {spent:.3} s",
                        sys.dim,
                        b.lower,
                        b.upper,
                        100.0 * b.rel_gap()
                    );
                    gaps.push(b.rel_gap());
                }
                print_gap_summary(&label, gaps, cpu);
            }
        }
    }
}

/// `figures-stacks/sections-vs-exact/{ball,ball-k}/2`: on 20 two-body stacks (ℝ¹², where
/// the engine's exact value is affordable) how far each side of the block sections'
/// bracket lies from the exact value: the lower bound's ratio `lower/ρ` and the upper
/// bound's `upper/ρ` (the loose side is the one to improve in ℝ^{18} and up).
fn stacks_sections_against_exact() {
    for (tname, target) in [
        ("ball", Target::Ball),
        ("ball-k", Target::BallPerBody { block: 6 }),
    ] {
        let label = format!("figures-stacks/sections-vs-exact/{tname}/2");
        if !wanted(&label) {
            continue;
        }
        let (mut low, mut up) = (Vec::new(), Vec::new());
        for seed in 0..STACK_SEEDS {
            let sys = stacks::stacked_assembly(seed, 2);
            let set = SupportSet::from_system(&sys, &ForceModel::Sum).unwrap();
            let exact = engine::run(&set, &target, &Tolerance::default(), None);
            if !(exact.closure && exact.bounds.exact) {
                eprintln!("{label}/seed-{seed}: no exact value ({:?})", exact.bounds);
                continue;
            }
            let v = exact.bounds.value;
            let b = sections::section_bounds(&set, &target, 6).unwrap().unwrap();
            eprintln!(
                "{label}/seed-{seed}: exact {v:.6}, sections [{:.6}, {:.6}]: lower/exact {:.3}, upper/exact {:.4}",
                b.lower,
                b.upper,
                b.lower / v,
                b.upper / v
            );
            low.push(b.lower / v);
            up.push(b.upper / v);
        }
        low.sort_by(f64::total_cmp);
        up.sort_by(f64::total_cmp);
        if let (Some(l), Some(u)) = (low.first(), up.last()) {
            eprintln!(
                "{label}: {} stacks, lower/exact median {:.3} (smallest {l:.3}), upper/exact median {:.4} (largest {u:.4})",
                low.len(),
                low[low.len() / 2],
                up[up.len() / 2]
            );
        }
    }
}

/// The median and largest relative gap of a set of stacks and their mean CPU time.
fn print_gap_summary(label: &str, mut gaps: Vec<f64>, cpu: f64) {
    gaps.sort_by(f64::total_cmp);
    eprintln!(
        "{label}: {} assemblies, median gap {:.1} %, largest {:.1} %, mean cpu {:.3} s",
        gaps.len(),
        100.0 * gaps[gaps.len() / 2],
        100.0 * gaps[gaps.len() - 1],
        cpu / gaps.len() as f64
    );
}

/// `figures-stacks/after/ellipsoid/k`: the ellipsoid figure of the 20 stacks as `measure`
/// and the plan compute it above ℝ¹² (`measure::ellipsoid::ellipsoid_high_dim`).
fn stacks_ellipsoid(k: usize) {
    let label = format!("figures-stacks/after/ellipsoid/{k}");
    if !wanted(&label) {
        return;
    }
    let mut gaps = Vec::new();
    let mut cpu = 0.0;
    for seed in 0..STACK_SEEDS {
        let sys = stacks::stacked_assembly(seed, k);
        let (r, spent) = cpu_once(|| {
            clampwise::measure::measure(
                clampwise::measure::MeasureKind::Ellipsoid,
                &sys,
                &clampwise::measure::MeasureOptions::default(),
            )
            .unwrap()
        });
        cpu += spent;
        let b = &r.bounds;
        eprintln!(
            "{label}/seed-{seed}: R^{} bounds [{:.6}, {:.6}] gap {:.1} % ({}); cpu {spent:.3} s",
            sys.dim,
            b.lower,
            b.upper,
            100.0 * b.rel_gap(),
            b.method
        );
        for n in &r.notes {
            eprintln!("{label}/seed-{seed}: note: {n}");
        }
        gaps.push(b.rel_gap());
    }
    print_gap_summary(&label, gaps, cpu);
}

criterion_group!(
    benches,
    bench_sum,
    bench_assembly,
    bench_max,
    bench_figures,
    bench_stacks
);
criterion_main!(benches);
