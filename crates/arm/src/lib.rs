//! The arm: the hardware trait, the limit-enforcing decorator, the E-stop, and the controller
//! that turns operator commands into safe servo goals every control tick.

pub mod bus_arm;
pub mod command;
pub mod controller;
pub mod estop;
pub mod fake;
pub mod hardware;
pub mod limited;
pub mod runner;

pub use bus_arm::{BusArm, BusArmError};
pub use command::{ArmCommand, ArmEvent, ArmTelemetry, GripAction};
pub use controller::{Controller, ControllerConfig};
pub use estop::EstopHandle;
pub use fake::FakeArm;
pub use hardware::{Alarms, ArmHardware, JointGoal, JointReading, LinkStats};
pub use limited::Limited;
pub use runner::{ControlHandle, TickHook, spawn_control_loop, spawn_control_loop_with};
