#![no_main]
//! STEP text → the part loader (parse, product tree, units, tessellation with its budgets:
//! 3 s of time here, so that a face that does not end is the loader's error, not a timeout).
#[path = "common.rs"]
mod common;

use libfuzzer_sys::fuzz_target;
use std::sync::Once;

static HOOK: Once = Once::new();

fuzz_target!(|data: &[u8]| {
    // libFuzzer's panic hook aborts on every panic, caught or not. Every face is
    // tessellated under `catch_unwind` on the loader's tessellation threads, which turns a
    // panic inside truck into a bad-input error naming the face (the STEP target's first
    // and fourth crashes: truck's tessellator indexing past a face boundary, and
    // truck-geometry underflowing a B-spline degree), so only panics there pass; any other
    // panic is a crash.
    HOOK.call_once(|| {
        let abort = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            if !clampwise::part::step::is_caught_tessellation_panic() {
                abort(info);
            }
        }));
    });
    // A time budget under libFuzzer's 10 s timeout: a face still tessellating at the
    // deadline is abandoned and the file is bad input (the target's second finding).
    let opts = clampwise::part::LoadOptions {
        step: clampwise::part::StepOptions {
            time_limit: std::time::Duration::from_secs(3),
            ..Default::default()
        },
        ..Default::default()
    };
    common::part_target("step", data, &opts)
});
