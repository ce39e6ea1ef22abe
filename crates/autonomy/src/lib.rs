//! Autonomy: the Moore state machine that runs the five competition tasks, grasp and release
//! planning, and the tasks' goal logic. It acts only on what a real arm has: the detector's
//! percepts of camera frames and the servos' telemetry. The same code runs on the simulator
//! and on a real arm with a real camera.

pub mod clearance;
pub mod config;
pub mod looks;
pub mod motion;
pub mod pilot;
pub mod planner;
pub mod replayer;
pub mod runner;
pub mod scene;
pub mod state;
pub mod tasks;
pub mod teach;
pub mod way;

pub use config::AutonomyConfig;
pub use runner::{RunCounts, RunStatus, TaskRun, TickIn, TickOut};
pub use scene::{Percept, SeenBlock};
pub use state::{State, Transition};
pub use tasks::{Move, TaskError, TaskLogic, logic_for};
