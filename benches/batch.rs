//! Batch throughput in jobs per minute with 1 and 2 worker threads on the same inputs:
//! generated parts (boxes and prisms, `tests/it/batch/gen.rs`) planned with the cheap
//! template of the batch tests. A timed `harness = false` main (each run plans every job,
//! so a repeat would only measure `--resume`).
//!
//! `cargo bench --bench batch` (`BATCH_BENCH_JOBS=N` sets the number of parts, default 48).

#[path = "../tests/it/batch/gen.rs"]
mod gen;

use std::time::Instant;

use clampwise::batch::{inputs, run_batch, BatchOptions, JobStatus, Shard};

fn main() {
    let n: usize = std::env::var("BATCH_BENCH_JOBS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(48);
    let tmp = tempfile::tempdir().expect("tempdir");
    let g = gen::generate(tmp.path(), n, false);
    let all = inputs::expand(std::slice::from_ref(&g.parts), Some(&g.template)).expect("inputs");
    println!(
        "batch throughput: {} parts, template {} ({} cores available)",
        all.len(),
        g.template.display(),
        std::thread::available_parallelism().map_or(1, |c| c.get())
    );
    let mut rates = Vec::new();
    for threads in [1usize, 2] {
        let opts = BatchOptions {
            out: tmp.path().join(format!("out-j{threads}")),
            threads: Some(threads),
            template: Some(g.template.clone()),
            shard: Shard::ALL,
            resume: false,
            step_budget: Default::default(),
        };
        let t0 = Instant::now();
        let run = run_batch(&all, &opts, &|_| {}).expect("batch");
        let secs = t0.elapsed().as_secs_f64();
        let ok = run
            .results
            .iter()
            .filter(|r| r.row.status == JobStatus::Ok)
            .count();
        let rate = run.results.len() as f64 / secs * 60.0;
        rates.push(rate);
        println!(
            "batch -j {threads}: {} jobs ({ok} ok) in {secs:.2} s = {rate:.0} jobs/min",
            run.results.len()
        );
    }
    println!("speed-up -j 2 / -j 1: {:.2}", rates[1] / rates[0]);
}
