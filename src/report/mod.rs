//! Outputs for people: the HTML review report, SVG drawings, the USD scene, the gripper
//! program of a plan, and the writing of a plan's output folder.
pub mod html;
pub mod outputs;
pub mod plot;
pub mod svg;
pub mod usd;
