//! Optimal three-finger planar grasp: the O(n² log n) sweep against the O(n³) brute force
//! (thesis Theorem 3.3.2), on random star-shaped (non-convex) polygons.
//!
//! `cargo bench --bench grasp3`; set `GRASP3_BENCH_QUICK=1` for the smaller sizes only
//! (sweep and brute at 100 and 250, the sweep alone at 500 and 1000).
//!
//! The goals (issue 4): the sweep at least 30× faster than brute force at 500 vertices, and
//! the sweep's growth from 500 to 4000 vertices no steeper than n^2.3, i.e.
//! `ln(t4000 / t500) / ln 8 ≤ 2.3`. Every size first checks that both methods agree on ρ*.

use clampwise::part::Polygon;
use clampwise::synth::grasp3::{optimal_grasps, Grasp3Options, Method};
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use nalgebra::Vector2;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::f64::consts::PI;
use std::hint::black_box;
use std::time::Duration;

/// A random star-shaped polygon with `n` vertices (seeded, reproducible).
fn star(n: usize, seed: u64) -> Polygon {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut angles: Vec<f64> = (0..n).map(|_| rng.random_range(0.0..2.0 * PI)).collect();
    angles.sort_by(f64::total_cmp);
    let vs = angles
        .iter()
        .map(|&a| {
            let r = rng.random_range(5.0..10.0);
            Vector2::new(r * a.cos(), r * a.sin())
        })
        .collect();
    Polygon::new(vs).expect("star-shaped polygons are simple")
}

fn run(p: &Polygon, method: Method) -> f64 {
    let r = optimal_grasps(
        p,
        &Grasp3Options {
            method,
            ..Grasp3Options::default()
        },
    )
    .expect("grasp3");
    r.grasps.first().map(|g| g.rho).unwrap_or(0.0)
}

fn bench(c: &mut Criterion) {
    let quick = std::env::var("GRASP3_BENCH_QUICK").is_ok_and(|v| v == "1");
    let mut g = c.benchmark_group("grasp3");
    g.sample_size(10)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(2));
    let both: &[usize] = if quick {
        &[100, 250]
    } else {
        &[100, 250, 500, 1000]
    };
    let sweep_only: &[usize] = if quick { &[500, 1000] } else { &[2000, 4000] };
    for &n in both {
        let p = star(n, n as u64);
        assert_eq!(run(&p, Method::Sweep), run(&p, Method::Brute));
        g.bench_with_input(BenchmarkId::new("sweep", n), &p, |b, p| {
            b.iter(|| black_box(run(p, Method::Sweep)))
        });
        g.bench_with_input(BenchmarkId::new("brute", n), &p, |b, p| {
            b.iter(|| black_box(run(p, Method::Brute)))
        });
    }
    for &n in sweep_only {
        let p = star(n, n as u64);
        g.bench_with_input(BenchmarkId::new("sweep", n), &p, |b, p| {
            b.iter(|| black_box(run(p, Method::Sweep)))
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
