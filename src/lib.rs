#![doc = include_str!("../README.md")]
#![warn(missing_docs)]

pub mod error;

// Every layer checks its inputs against the bounds, so the table sits beside the error type.
pub mod limits;

// Interrupts are deferred while output files are put in place (used by `doc` and `report`).
pub mod signals;

pub mod part;

pub mod doc;

pub mod wrench;

pub mod measure;

pub mod synth;

pub mod fixture;

pub mod gripper;

pub mod report;

pub mod batch;

pub use error::{Error, Result};

/// The version of this build, written into every output document.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");
