//! The reactive gripper: diameter function, Algorithm 1, program writer and simulator.

pub mod clearance;
pub mod diameter;
pub mod feasibility;
pub mod interp;
pub mod parallel_jaw;
pub mod placement;
pub mod program;
pub mod svg;
pub mod three_finger;
pub mod two_finger;
