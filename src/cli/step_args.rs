//! The STEP tessellation flags shared by the commands that read part files.

use std::time::Duration;

use clampwise::doc::job::StepBudgetOverride;
use clampwise::limits::{MAX_STEP_TIME_LIMIT_S, MAX_STEP_TRIANGLES};
use clampwise::part::step::{StepOptions, DEFAULT_MAX_TRIANGLES, DEFAULT_TIME_LIMIT};

/// `--step-tolerance`, `--step-max-triangles`, `--step-time-limit` (commands that load a
/// part file directly: `inspect`, `grasp2`, `reactive`, `simulate`).
#[derive(clap::Args, Debug, Clone)]
pub struct StepArgs {
    /// Chord tolerance of STEP tessellation in mm (default: min(0.05 mm, 0.1 % of each
    /// body's bounding-box diagonal), never below 0.001 mm).
    #[arg(long = "step-tolerance", value_name = "MM", value_parser = positive_mm)]
    tolerance: Option<f64>,
    #[command(flatten)]
    budget: StepBudgetArgs,
}

/// `--step-max-triangles`, `--step-time-limit` (also of `plan` and `batch`, where they
/// override every job part's `step_max_triangles` / `step_time_limit`).
#[derive(clap::Args, Debug, Clone)]
pub struct StepBudgetArgs {
    /// Triangle budget per STEP file, 1 ..= 20000000 (default 4000000; a file that needs
    /// more fails with exit 2).
    #[arg(long = "step-max-triangles", value_name = "N", value_parser = triangles)]
    max_triangles: Option<usize>,
    /// Time budget per STEP file in seconds, at most 3600 (default 60; a file that takes
    /// longer fails with exit 2).
    #[arg(long = "step-time-limit", value_name = "S", value_parser = seconds)]
    time_limit: Option<f64>,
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

fn seconds(s: &str) -> Result<f64, String> {
    let v = positive(s, "seconds")?;
    if v > MAX_STEP_TIME_LIMIT_S {
        return Err(format!(
            "{v} s is over the bound of {MAX_STEP_TIME_LIMIT_S} s (formats/limits.md)"
        ));
    }
    Ok(v)
}

fn triangles(s: &str) -> Result<usize, String> {
    match s.parse::<usize>() {
        Ok(n) if (1..=MAX_STEP_TRIANGLES).contains(&n) => Ok(n),
        Ok(n) => Err(format!(
            "{n} is outside 1 ..= {MAX_STEP_TRIANGLES} (formats/limits.md)"
        )),
        Err(_) => Err(format!("`{s}` is not a whole number of triangles")),
    }
}

impl StepArgs {
    /// The library options (tolerance in metres).
    pub fn options(&self) -> StepOptions {
        StepOptions {
            tolerance: self.tolerance.map(|mm| mm * 1e-3),
            max_triangles: self.budget.max_triangles.unwrap_or(DEFAULT_MAX_TRIANGLES),
            time_limit: self
                .budget
                .time_limit
                .map_or(DEFAULT_TIME_LIMIT, Duration::from_secs_f64),
        }
    }
}

impl StepBudgetArgs {
    /// The budgets given, to set on a job's parts.
    pub fn overrides(&self) -> StepBudgetOverride {
        StepBudgetOverride {
            max_triangles: self.max_triangles,
            time_limit: self.time_limit,
        }
    }
}
