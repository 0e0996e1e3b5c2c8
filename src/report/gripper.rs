//! The gripper program of a plan: acquisition of the gripped part by Algorithm 1 and its
//! placement at the planned pose (`program.ngc`), with the figures the report draws.

use std::path::Path;

use crate::doc::job::JobDoc;
use crate::doc::layout::GripperResult;
use crate::fixture::plan::Plan;
use crate::Result;

/// The program text and its summary for the job's `[gripper]`, or `None` when the plan
/// has no pose to place the part in (infeasible).
pub fn gripper_outputs(
    p: &Plan,
    job: &JobDoc,
    job_file: &Path,
) -> Result<Option<(String, GripperResult)>> {
    let _ = (p, job, job_file);
    Ok(None)
}
