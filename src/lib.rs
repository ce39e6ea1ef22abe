//! # armlab
//!
//! An operator console and simulator for a 6-DOF Dynamixel arm that sorts and stacks coloured
//! blocks seen through an RGB-D camera. This package is the console ([`tui`]) and the command
//! line ([`cli`]); the `armlab` binary only parses the command line and hands over to
//! [`cli`]. Everything below them lives in the workspace's crates under `crates/`, which the
//! compiler keeps apart: a crate can use only the crates it names in its `Cargo.toml`.
//!
//! ## Crate map
//!
//! | crate (module here) | owns | depends on |
//! |---|---|---|
//! | `armlab-dynamixel` ([`dynamixel`], [`bus`]) | servo model data sheets, Protocol 1.0 and 2.0 packets, the streaming decoder, per-model control tables; the bus driver and its serial, pseudo-terminal and in-memory transports | serialport only: no OpenCV, rapier, nalgebra or UI |
//! | `armlab-kinematics` ([`kinematics`]) | DH forward kinematics, geometric IK with the pitch search, joint limits, trajectories | nalgebra |
//! | `armlab-core` ([`config`], [`clock`], [`BlockColour`], [`TaskId`]) | TOML files with errors naming file, line and key; atomic writes; `arm.toml`; wall and simulated clocks; the block colours and the task ids every crate shares | dynamixel, kinematics |
//! | `armlab-arm` ([`arm`]) | the hardware trait, limit clamping, E-stop, the controller and its control-loop thread | core, dynamixel, kinematics |
//! | `armlab-vision` ([`vision`]) | camera sources, calibration math (`camera.toml`), the block detector (`colors.toml`), frames to PNG; the only crate that uses OpenCV directly | core, OpenCV |
//! | `armlab-sim` ([`sim`]) | simulated servos and the byte-level bus they answer on, the workcell world (servos 1 kHz, rapier physics 240 Hz), the simulated arm and Kinect, seeded layouts, the referee and run reports; the only crate that uses rapier | arm, vision, core |
//! | `armlab-autonomy` ([`autonomy`]) | the tasks' state machine (`runner`), grasp and release planning (`planner`), keeping clear of the blocks (`clearance`, `way`), the five tasks' goal logic (`tasks`), teach and replay | arm, vision, core, kinematics; never the simulator: it sees percepts and telemetry only |
//! | `armlab-rig` ([`rig`]) | headless task runs, headless replays and the accuracy test: the runner joined to the simulator, judged by the referee | autonomy, sim |
//! | this package: [`tui`], [`cli`] | the console (app state and update logic, screens, widgets, themes, terminal loop) and the command line | everything above; nothing imports it |
//!
//! Domain crates never use `ratatui` or `crossterm`: the console is one consumer of the
//! library, the headless command line and the tests are others.
//!
//! ## Conventions
//! Millimetres and radians in the domain; degrees only where a person reads or types (the
//! console, the command line, TOML files, whose keys say `_deg`). Pitch is the tool's angle
//! below the horizontal (90 deg = pointing straight down), see [`kinematics::dh`].

pub use armlab_arm as arm;
pub use armlab_autonomy as autonomy;
pub use armlab_core::{BlockColour, TaskId, clock, config};
pub use armlab_dynamixel as dynamixel;
pub use armlab_dynamixel::bus;
pub use armlab_kinematics as kinematics;
pub use armlab_rig as rig;
pub use armlab_sim as sim;
pub use armlab_vision as vision;

pub mod cli;
pub mod tui;
