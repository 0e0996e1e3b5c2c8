//! STEP loading: parse, assembly structure, B-rep conversion and tessellation (coarse pass,
//! fine pass, welding and checks) of each sample file in `tests/data/step/`, at the default
//! chord tolerance.
//!
//! `cargo bench --bench step`. Every file is measured with flat sampling (ten samples of
//! one load each, after a one-second warm-up): `as1-oc-214` takes about 1.5 s a load, and
//! criterion's default linear sampling (1 + 2 + … + 10 loads) ran it for minutes. The
//! median per file is in `target/criterion/step load + tessellation/FILE/new/estimates.json`
//! (`median.point_estimate`, nanoseconds).

use std::hint::black_box;
use std::path::Path;
use std::time::Duration;

use clampwise::part::{self, LoadOptions};
use criterion::{criterion_group, criterion_main, Criterion, SamplingMode};

const FILES: &[&str] = &[
    "red_cube_blue_cylinder.step",
    "sg1-c5-214.stp",
    "io1-cm-214.stp",
    "dm1-id-214.stp",
    "abc-0000.step",
    "as1-oc-214.stp",
];

fn loading(c: &mut Criterion) {
    let mut g = c.benchmark_group("step load + tessellation");
    g.sample_size(10)
        .sampling_mode(SamplingMode::Flat)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(4));
    for f in FILES {
        let path = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("tests/data/step")
            .join(f);
        g.bench_function(*f, |b| {
            b.iter(|| part::load(black_box(&path), &LoadOptions::default()).unwrap())
        });
    }
    g.finish();
}

criterion_group!(benches, loading);
criterion_main!(benches);
