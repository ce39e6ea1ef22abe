//! A cheap stand-in for an arm, for tests and previews that need telemetry but no bus, no
//! servos and no physics: each joint moves towards its goal at the commanded speed (capped by
//! `max_speed_rad_s`) every time it is read, reports no load, 12 V and 35 deg C, and never
//! fails. The time between reads comes from the clock it is given, so a test that advances a
//! [`crate::ArmHardware`]-driving controller on a manual clock gets exact, repeatable motion.

use crate::hardware::{Alarms, ArmHardware, JointGoal, JointReading};
use armlab_core::clock::SharedClock;
use armlab_kinematics::{JOINT_COUNT, JointVector};
use std::convert::Infallible;

/// An ideal arm: no load, no sag, no delay beyond its speed.
pub struct FakeArm {
    clock: SharedClock,
    position_rad: JointVector,
    goal: [JointGoal; JOINT_COUNT],
    torque_on: bool,
    last_read_s: f64,
    /// The fastest any joint moves, rad/s, whatever speed is asked.
    pub max_speed_rad_s: f64,
}

impl FakeArm {
    /// A fake arm standing still at `position_rad`, torque off.
    pub fn new(position_rad: JointVector, clock: SharedClock) -> Self {
        let now = clock.now_s();
        FakeArm {
            clock,
            position_rad,
            goal: std::array::from_fn(|i| JointGoal {
                position_rad: position_rad[i],
                speed_rad_s: 1.0,
            }),
            torque_on: false,
            last_read_s: now,
            max_speed_rad_s: 6.0,
        }
    }

    /// Where the joints are now, radians.
    pub fn position_rad(&self) -> JointVector {
        self.position_rad
    }
}

impl ArmHardware for FakeArm {
    type Error = Infallible;

    fn read_joints(&mut self) -> Result<[JointReading; JOINT_COUNT], Infallible> {
        let now = self.clock.now_s();
        let dt_s = (now - self.last_read_s).max(0.0);
        self.last_read_s = now;
        let mut speed = [0.0; JOINT_COUNT];
        if self.torque_on {
            for (i, g) in self.goal.iter().enumerate() {
                let step = g.speed_rad_s.min(self.max_speed_rad_s) * dt_s;
                let err = g.position_rad - self.position_rad[i];
                let moved = err.clamp(-step, step);
                self.position_rad[i] += moved;
                if dt_s > 0.0 {
                    speed[i] = moved / dt_s;
                }
            }
        }
        Ok(std::array::from_fn(|i| JointReading {
            position_rad: self.position_rad[i],
            speed_rad_s: speed[i],
            load_frac: 0.0,
            voltage_v: 12.0,
            temperature_c: 35.0,
            torque_on: self.torque_on,
            moving: speed[i] != 0.0,
            alarms: Alarms(0),
            fresh: true,
        }))
    }

    fn write_goals(&mut self, goals: &[JointGoal; JOINT_COUNT]) -> Result<(), Infallible> {
        self.goal = *goals;
        Ok(())
    }

    fn set_torque(&mut self, enabled: bool) -> Result<(), Infallible> {
        self.torque_on = enabled;
        Ok(())
    }

    fn describe(&self) -> String {
        "fake arm (no bus, ideal joints)".into()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use armlab_core::clock::ManualClock;
    use std::sync::Arc;

    #[test]
    fn a_joint_moves_to_its_goal_at_the_speed_asked_once_torque_is_on() {
        let clock = ManualClock::new();
        let mut arm = FakeArm::new([0.0; JOINT_COUNT], Arc::new(clock.clone()));
        let mut goals = [JointGoal {
            position_rad: 0.0,
            speed_rad_s: 1.0,
        }; JOINT_COUNT];
        goals[0] = JointGoal {
            position_rad: 0.5,
            speed_rad_s: 1.0,
        };
        arm.write_goals(&goals).unwrap();
        clock.advance(0.1);
        assert_eq!(
            arm.read_joints().unwrap()[0].position_rad,
            0.0,
            "torque off"
        );
        arm.set_torque(true).unwrap();
        clock.advance(0.1);
        let r = arm.read_joints().unwrap();
        assert!(
            (r[0].position_rad - 0.1).abs() < 1e-12,
            "{}",
            r[0].position_rad
        );
        assert!(r[0].moving);
        clock.advance(1.0);
        let r = arm.read_joints().unwrap();
        assert!((r[0].position_rad - 0.5).abs() < 1e-12);
        assert_eq!(r[1].position_rad, 0.0);
    }
}
