//! The simulated arm seen through the [`ArmHardware`] trait: joint-space reads and writes on
//! the simulated servos, converting through each joint's zero offset and direction exactly as
//! the bus driver does on a real arm.

use super::world::SimWorld;
use armlab_arm::{Alarms, ArmHardware, JointGoal, JointReading};
use armlab_core::clock::SharedClock;
use armlab_kinematics::{JOINT_COUNT, Joint};
use std::sync::{Arc, Mutex, MutexGuard};

/// What can go wrong with the simulated arm.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SimArmError {
    /// Another thread panicked while holding the world.
    #[error("the simulator stopped (its state lock is poisoned); restart armlab")]
    Poisoned,
}

/// A handle to the shared simulated world.
pub type SharedWorld = Arc<Mutex<SimWorld>>;

/// The simulated arm, driven directly (no byte-level bus).
#[derive(Debug, Clone)]
pub struct SimArm {
    world: SharedWorld,
    clock: SharedClock,
}

impl SimArm {
    /// An arm on `world`, whose time is `clock`.
    pub fn new(world: SharedWorld, clock: SharedClock) -> Self {
        SimArm { world, clock }
    }

    /// The shared world.
    pub fn world(&self) -> &SharedWorld {
        &self.world
    }

    fn lock(&self) -> Result<MutexGuard<'_, SimWorld>, SimArmError> {
        let mut w = self.world.lock().map_err(|_| SimArmError::Poisoned)?;
        w.advance_to(self.clock.now_s());
        Ok(w)
    }
}

impl ArmHardware for SimArm {
    type Error = SimArmError;

    fn read_joints(&mut self) -> Result<[JointReading; JOINT_COUNT], Self::Error> {
        let w = self.lock()?;
        let arm = w.arm().clone();
        Ok(std::array::from_fn(|i| {
            let j = Joint::ALL[i];
            let s = &w.servos[i];
            let dir = f64::from(arm.joint(j).direction);
            JointReading {
                position_rad: arm.servo_to_joint_rad(j, s.present_rad()),
                speed_rad_s: s.velocity_rad_s() * dir,
                load_frac: s.load_frac() * dir,
                voltage_v: s.voltage_v,
                temperature_c: s.temperature_c,
                torque_on: s.torque_on,
                moving: s.is_moving(),
                alarms: Alarms::default(),
                fresh: true,
            }
        }))
    }

    fn write_goals(&mut self, goals: &[JointGoal; JOINT_COUNT]) -> Result<(), Self::Error> {
        let mut w = self.lock()?;
        let arm = w.arm().clone();
        for (i, g) in goals.iter().enumerate() {
            let j = Joint::ALL[i];
            let spec = arm.joint(j).servo.spec();
            w.servos[i].command_ticks(
                arm.joint_to_tick(j, g.position_rad),
                spec.speed_value(g.speed_rad_s),
            );
        }
        Ok(())
    }

    fn set_torque(&mut self, enabled: bool) -> Result<(), Self::Error> {
        let mut w = self.lock()?;
        for s in &mut w.servos {
            s.torque_on = enabled;
        }
        Ok(())
    }

    fn describe(&self) -> String {
        "simulator".to_string()
    }
}
