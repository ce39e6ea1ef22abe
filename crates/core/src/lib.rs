//! # armlab-core
//!
//! The vocabulary every other armlab crate shares, and nothing heavy: the configuration files
//! (`calibration/*.toml` loading with errors that name the file, line and key; atomic writes;
//! `arm.toml`), the wall and simulated clocks that let one code path run in real and
//! simulated time, the eight block colours, and the competition tasks by number and name.

pub mod clock;
pub mod colour;
pub mod config;
pub mod task;

pub use colour::BlockColour;
pub use task::{TaskId, UnknownTask};
