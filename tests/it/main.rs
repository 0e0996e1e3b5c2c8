//! Integration tests: one binary, one module per area (ripgrep style).

mod architecture;
mod batch;
mod closure;
mod common;
mod cover;
mod doc;
mod fixture;
mod fixturing;
mod grasp;
mod gripper;
mod gripper_limits;
mod gripper_plan;
mod hostile;
mod linuxcnc;
mod measure;
mod part;
mod plan;
mod report;
mod shapes;
mod stacks;
#[cfg(feature = "step")]
mod step;
