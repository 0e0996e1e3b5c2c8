//! The STEP tessellation flags shared by the commands that read part files.

use std::time::Duration;

use clampwise::part::step::{StepOptions, DEFAULT_MAX_TRIANGLES, DEFAULT_TIME_LIMIT};

/// `--step-tolerance`, `--step-max-triangles`, `--step-time-limit`.
#[derive(clap::Args, Debug, Clone)]
pub struct StepArgs {
    /// Chord tolerance of STEP tessellation in mm (default: min(0.05 mm, 0.1 % of each
    /// body's bounding-box diagonal), never below 0.001 mm).
    #[arg(long = "step-tolerance", value_name = "MM", value_parser = positive_mm)]
    tolerance: Option<f64>,
    /// Triangle budget per STEP file (a file that needs more fails with exit 2).
    #[arg(long = "step-max-triangles", value_name = "N", default_value_t = DEFAULT_MAX_TRIANGLES)]
    max_triangles: usize,
    /// Time budget per STEP file in seconds (a file that takes longer fails with exit 2).
    #[arg(long = "step-time-limit", value_name = "S", default_value_t = DEFAULT_TIME_LIMIT.as_secs_f64(), value_parser = positive_s)]
    time_limit: f64,
}

fn positive(s: &str, unit: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 => Ok(v),
        _ => Err(format!("`{s}` is not a positive number of {unit}")),
    }
}

fn positive_mm(s: &str) -> Result<f64, String> {
    positive(s, "millimetres")
}

fn positive_s(s: &str) -> Result<f64, String> {
    positive(s, "seconds")
}

impl StepArgs {
    /// The library options (tolerance in metres).
    pub fn options(&self) -> StepOptions {
        StepOptions {
            tolerance: self.tolerance.map(|mm| mm * 1e-3),
            max_triangles: self.max_triangles,
            time_limit: Duration::from_secs_f64(self.time_limit),
        }
    }
}
