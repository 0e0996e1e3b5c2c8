//! What the parallel-jaw gripper can and cannot do with a part, decided before any
//! simulation runs: the refusals (a part the jaws cannot hold, a beam spacing too coarse
//! for the part's diameter function) and the step budget every simulation gets.
//!
//! The refusals are outcomes, not input errors: the part and the gripper are well-formed,
//! Algorithm 1 just cannot grasp this part with this gripper (the command line exits 1 and
//! says why). The step budget bounds the control ticks of one simulation by what the
//! geometry can need, so a run that goes astray stops at once with a clear message instead
//! of grinding through its iteration limit.

use super::diameter::DiameterFunction;
use super::parallel_jaw::GripperConfig;
use nalgebra::Vector2;
use std::fmt;

/// Full turns of the spindle one run of Algorithm 1 may make, and openings the jaws may
/// travel, per transition of the state table, in [`step_budget`]: Algorithm 1 turns less
/// than two full turns in all (Thm 5.1.1's walk stops within two) and translates by less
/// than the opening per action.
pub const BUDGET_MOVES_PER_TRANSITION: f64 = 4.0;
/// Transitions allowed per vertex of the part's convex hull, plus [`BUDGET_BASE_TRANSITIONS`]:
/// the diameter function has two breakpoints per hull edge, and each one crossed changes
/// the beam state a bounded number of times.
pub const BUDGET_TRANSITIONS_PER_VERTEX: f64 = 16.0;
/// Transitions allowed whatever the part (the approach, the reversal and the back-up).
pub const BUDGET_BASE_TRANSITIONS: f64 = 64.0;
/// No budget is larger than this many control ticks (about a second of simulation).
pub const MAX_STEP_BUDGET: u64 = 20_000_000;

/// Why the gripper cannot grasp a part (Algorithm 1 would produce nonsense).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Refusal {
    /// The part is wider than the jaws' largest opening in every orientation.
    WiderThanOpening {
        /// The part's smallest width (mm): the minimum of its diameter function.
        smallest_width: f64,
        /// The largest jaw opening (mm).
        max_width: f64,
    },
    /// The part is so small that the inner beams would pass each other before the jaws
    /// reach it: its smallest width is below D12 = 2D.
    SmallerThanBeams {
        /// The part's smallest width (mm).
        smallest_width: f64,
        /// D12 (mm).
        d12: f64,
    },
    /// The part's width varies by less than D12 over all orientations: every orientation
    /// lies in the one valley of height D12, so Algorithm 1 stops anywhere.
    ValleyUnresolved {
        /// Largest minus smallest width (mm).
        variation: f64,
        /// D12 (mm).
        d12: f64,
    },
    /// The part has no area (fewer than three hull vertices).
    NoArea,
}

impl fmt::Display for Refusal {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Refusal::WiderThanOpening {
                smallest_width,
                max_width,
            } => write!(
                f,
                "the part is at least {smallest_width:.3} mm wide in every orientation, wider than the jaws' largest opening of {max_width:.3} mm: no orientation fits between the jaws (a larger --max-width, or a part in other units?)"
            ),
            Refusal::SmallerThanBeams {
                smallest_width,
                d12,
            } => write!(
                f,
                "the part is only {smallest_width:.3} mm wide at its narrowest, below D12 = 2 × beam spacing = {d12:.3} mm: the inner beams would pass each other before the jaws reach it (a smaller --beam-spacing, or a profile in other units?)"
            ),
            Refusal::ValleyUnresolved { variation, d12 } => write!(
                f,
                "the part's width varies by only {variation:.3} mm over all orientations, less than D12 = 2 × beam spacing = {d12:.3} mm: the beams cannot resolve a valley of its diameter function, so Algorithm 1 would stop at an arbitrary orientation (use beams closer than {:.3} mm)",
                0.5 * variation
            ),
            Refusal::NoArea => write!(f, "the part has no area: nothing to grasp"),
        }
    }
}

/// Decides whether Algorithm 1 can grasp the part `part_mm` (vertices in mm) with the
/// gripper `config`; `None` when it can.
pub fn refusal(part_mm: &[Vector2<f64>], config: &GripperConfig) -> Option<Refusal> {
    let Some(d) = DiameterFunction::new(part_mm) else {
        return Some(Refusal::NoArea);
    };
    let smallest = d
        .local_minima()
        .iter()
        .map(|c| c.value)
        .fold(f64::INFINITY, f64::min);
    let largest = d.local_maxima().iter().map(|c| c.value).fold(0.0, f64::max);
    if !(smallest.is_finite() && largest.is_finite()) {
        return Some(Refusal::NoArea);
    }
    let d12 = config.d12();
    if smallest > config.max_width {
        return Some(Refusal::WiderThanOpening {
            smallest_width: smallest,
            max_width: config.max_width,
        });
    }
    if smallest < d12 {
        return Some(Refusal::SmallerThanBeams {
            smallest_width: smallest,
            d12,
        });
    }
    if largest - smallest < d12 {
        return Some(Refusal::ValleyUnresolved {
            variation: largest - smallest,
            d12,
        });
    }
    None
}

/// The control ticks (beam readings) one simulation of `config` around the part
/// `part_mm` (mm) may take: per allowed transition ([`BUDGET_TRANSITIONS_PER_VERTEX`] per
/// hull vertex + [`BUDGET_BASE_TRANSITIONS`]), [`BUDGET_MOVES_PER_TRANSITION`] × (a full
/// turn in angular steps + the largest opening in linear steps); capped at
/// [`MAX_STEP_BUDGET`].
pub fn step_budget(part_mm: &[Vector2<f64>], config: &GripperConfig) -> u64 {
    let n = crate::part::hull::convex_hull(part_mm).len() as f64;
    let turn = 360.0 / config.angular_step;
    let open = config.max_width / config.linear_step;
    let per = BUDGET_MOVES_PER_TRANSITION * (turn + open);
    let b = (BUDGET_TRANSITIONS_PER_VERTEX * n + BUDGET_BASE_TRANSITIONS) * per;
    if b.is_finite() && b > 0.0 {
        (b.ceil() as u64).min(MAX_STEP_BUDGET)
    } else {
        MAX_STEP_BUDGET
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn square(s: f64) -> Vec<Vector2<f64>> {
        vec![
            Vector2::new(0.0, 0.0),
            Vector2::new(s, 0.0),
            Vector2::new(s, s),
            Vector2::new(0.0, s),
        ]
    }

    fn regular(n: usize, r: f64) -> Vec<Vector2<f64>> {
        (0..n)
            .map(|k| {
                let a = std::f64::consts::TAU * k as f64 / n as f64;
                Vector2::new(r * a.cos(), r * a.sin())
            })
            .collect()
    }

    #[test]
    fn a_square_that_fits_is_graspable() {
        assert_eq!(refusal(&square(20.0), &GripperConfig::default()), None);
    }

    #[test]
    fn the_three_refusals() {
        let cfg = GripperConfig {
            max_width: 60.0,
            ..GripperConfig::default()
        };
        assert!(matches!(
            refusal(&square(120.0), &cfg),
            Some(Refusal::WiderThanOpening { smallest_width, .. }) if (smallest_width - 120.0).abs() < 1e-9
        ));
        // A 0.09 mm part (a profile in metres read as millimetres) with 0.8 mm beams.
        assert!(matches!(
            refusal(&square(0.09), &cfg),
            Some(Refusal::SmallerThanBeams { .. })
        ));
        // A 40-gon of radius 20 mm: width varies by 20(1 − cos 4.5°) ≈ 0.06 mm < 1.6 mm.
        let r = refusal(&regular(40, 20.0), &cfg);
        assert!(matches!(r, Some(Refusal::ValleyUnresolved { .. })), "{r:?}");
        assert!(r.unwrap().to_string().contains("cannot resolve"));
        // Finer beams resolve it.
        let fine = GripperConfig {
            beam_spacing: 0.01,
            ..cfg.clone()
        };
        assert_eq!(refusal(&regular(40, 20.0), &fine), None);
    }

    #[test]
    fn the_budget_grows_with_the_hull_and_finer_ticks() {
        let cfg = GripperConfig::default();
        let a = step_budget(&square(20.0), &cfg);
        let b = step_budget(&regular(12, 10.0), &cfg);
        assert!(b > a && a > 100_000, "{a} {b}");
        let fine = GripperConfig {
            angular_step: 0.01,
            ..cfg
        };
        assert!(step_budget(&square(20.0), &fine) > a);
    }
}
