//! # armlab
//!
//! An operator console and simulator for a 6-DOF Dynamixel arm that sorts and stacks coloured
//! blocks seen through an RGB-D camera. The library holds everything; the `armlab` binary
//! only parses the command line and hands over to [`cli`].
//!
//! ## Module map
//!
//! | module | owns | must not know about |
//! |---|---|---|
//! | [`kinematics`] | DH forward kinematics, geometric IK with the pitch search, joint limits, trajectories | servos, UI |
//! | [`dynamixel`] | servo model data sheets (and the packet codec and control tables) | the arm's joints |
//! | [`arm`] | the hardware trait, limit clamping, E-stop, the controller and its control-loop thread | UI, tasks |
//! | [`sim`] | simulated servos and the byte-level bus they answer on, the workcell world on a fixed step (servos 1 kHz, rapier physics 240 Hz), the simulated arm, the simulated Kinect, seeded task layouts, the referee and run reports | UI |
//! | [`vision`] | camera sources, calibration math (`camera.toml`), the block detector (`colors.toml`) | tasks, UI |
//! | [`autonomy`] | the tasks' Moore state machine (`runner`; a move's plan with alternatives, relays and clearing in `runner::planning`), grasp and release planning (`planner`), keeping the arm off the blocks (`clearance`) and moving blocks that stand in its way aside (`way`), the five tasks' goal logic (`tasks`), teach and repeat, headless runs | UI; its planning never sees the simulator's ground truth, only percepts and telemetry |
//! | [`config`] | TOML files with errors naming file, line and key; atomic writes; `arm.toml` | UI |
//! | [`clock`] | wall and simulated clocks, so one code path runs in real and simulated time | everything |
//! | [`tui`] | the console: app state and update logic, screens, widgets, themes, terminal loop | nothing below imports it |
//! | [`cli`] | the command line (`fk`, `ik`, `scan`, `sim-bus`, `sim render`, `sim layout`, `detect`, the console) | |
//!
//! Domain modules never import `ratatui` or `crossterm`: the console is one consumer of the
//! library, the headless command line and the tests are others.
//!
//! ## Conventions
//! Millimetres and radians in the domain; degrees only where a person reads or types (the
//! console, the command line, TOML files, whose keys say `_deg`). Pitch is the tool's angle
//! below the horizontal (90 deg = pointing straight down), see [`kinematics::dh`].

pub mod arm;
pub mod autonomy;
pub mod bus;
pub mod cli;
pub mod clock;
pub mod config;
pub mod dynamixel;
pub mod kinematics;
pub mod sim;
pub mod tui;
pub mod vision;
