//! Random inputs shared by the measure tests (test builds only).

use nalgebra::DVector;
use rand::Rng;
use rand_chacha::ChaCha8Rng;

/// `n` points uniform in the cube `[−1, 1]^d`.
pub(crate) fn random_points(rng: &mut ChaCha8Rng, n: usize, d: usize) -> Vec<DVector<f64>> {
    (0..n)
        .map(|_| DVector::from_fn(d, |_, _| rng.random_range(-1.0..1.0)))
        .collect()
}

/// Random wrenches of `k` bodies with block `b`: each on one body or, half the time,
/// between two neighbours (a wrench in two blocks with opposite parts), as the contacts
/// of a stacked assembly.
pub(crate) fn random_assembly(
    rng: &mut ChaCha8Rng,
    k: usize,
    b: usize,
    n: usize,
) -> Vec<DVector<f64>> {
    (0..n)
        .map(|i| {
            let mut w = DVector::zeros(k * b);
            let j = i % k;
            for r in 0..b {
                w[j * b + r] = rng.random_range(-1.0..1.0);
            }
            if j + 1 < k && rng.random_bool(0.5) {
                for r in 0..b {
                    w[(j + 1) * b + r] = -w[j * b + r] * rng.random_range(0.5..1.0);
                }
            }
            w
        })
        .collect()
}
