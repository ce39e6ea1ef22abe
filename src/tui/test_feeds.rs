//! Cheap feeds for the screens' unit tests: the built-in arm's kinematics, and telemetry from
//! `FakeArm` (an ideal arm with no bus and no physics) through the real controller, so a
//! screen's update can be driven without an app, a runtime or a simulated world.

use super::ctx::{Ctx, Driving};
use super::feeds::Feeds;
use crate::arm::{ArmCommand, ArmTelemetry, Controller, ControllerConfig, EstopHandle, FakeArm};
use crate::clock::{Clock, ManualClock};
use crate::config::ArmConfig;
use std::sync::Arc;

/// Telemetry of the built-in arm standing at home, after two control ticks with `commands`
/// given on the first (the controller switches torque on when it first reaches the arm).
pub fn telemetry_after(commands: Vec<ArmCommand>) -> ArmTelemetry {
    let cfg = ArmConfig::builtin();
    let clock = ManualClock::new();
    let hw = FakeArm::new(cfg.home_rad(), Arc::new(clock.clone()));
    let mut ctl = Controller::new(hw, ControllerConfig::from_arm(&cfg), EstopHandle::new());
    clock.advance(0.01);
    ctl.tick(clock.now_s(), commands);
    clock.advance(0.01);
    ctl.tick(clock.now_s(), [])
}

/// Telemetry of the arm holding at home (torque on).
pub fn holding() -> ArmTelemetry {
    telemetry_after(Vec::new())
}

/// Telemetry of the arm at home with torque off (limp, as when moved by hand).
pub fn limp() -> ArmTelemetry {
    telemetry_after(vec![ArmCommand::Torque(false)])
}

/// Feeds with this telemetry (or none) and no simulator.
pub fn feeds(telemetry: Option<ArmTelemetry>) -> Feeds {
    let mut f = Feeds::new(ArmConfig::builtin().kinematics());
    f.telemetry = telemetry;
    f
}

/// The context of an update while nothing else drives the arm.
pub fn keys(feeds: &Feeds) -> Ctx<'_> {
    feeds.ctx(Driving::Keys)
}
