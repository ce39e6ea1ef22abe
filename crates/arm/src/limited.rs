//! A limit-enforcing decorator: wraps any [`ArmHardware`] and clamps every goal into the
//! joint limits before it reaches the wrapped arm. It is the last line of defence; the
//! controller clamps (and reports) targets earlier, so in normal use this changes nothing.

use super::hardware::{ArmHardware, JointGoal, JointReading};
use armlab_kinematics::{Clamp, JOINT_COUNT, JointLimits};

/// An arm that never receives a goal outside `limits`.
#[derive(Debug)]
pub struct Limited<H> {
    inner: H,
    limits: JointLimits,
    clamps: Vec<Clamp>,
}

impl<H: ArmHardware> Limited<H> {
    /// Wraps `inner`.
    pub fn new(inner: H, limits: JointLimits) -> Self {
        Limited {
            inner,
            limits,
            clamps: Vec::new(),
        }
    }

    /// Clamps made since the last call.
    pub fn take_clamps(&mut self) -> Vec<Clamp> {
        std::mem::take(&mut self.clamps)
    }

    /// The wrapped arm.
    pub fn inner(&self) -> &H {
        &self.inner
    }

    /// The wrapped arm, mutably.
    pub fn inner_mut(&mut self) -> &mut H {
        &mut self.inner
    }
}

impl<H: ArmHardware> ArmHardware for Limited<H> {
    type Error = H::Error;

    fn read_joints(&mut self) -> Result<[JointReading; JOINT_COUNT], Self::Error> {
        self.inner.read_joints()
    }

    fn write_goals(&mut self, goals: &[JointGoal; JOINT_COUNT]) -> Result<(), Self::Error> {
        let (clamped, clamps) = self.limits.clamp(&goals.map(|g| g.position_rad));
        self.clamps.extend(clamps);
        let safe: [JointGoal; JOINT_COUNT] = std::array::from_fn(|i| JointGoal {
            position_rad: clamped[i],
            speed_rad_s: if goals[i].speed_rad_s.is_finite() && goals[i].speed_rad_s > 0.0 {
                goals[i].speed_rad_s
            } else {
                // Zero or NaN speed would mean "uncontrolled maximum" to a Dynamixel.
                1e-3
            },
        });
        self.inner.write_goals(&safe)
    }

    fn set_torque(&mut self, enabled: bool) -> Result<(), Self::Error> {
        self.inner.set_torque(enabled)
    }

    fn describe(&self) -> String {
        self.inner.describe()
    }

    fn link_stats(&self) -> Option<super::hardware::LinkStats> {
        self.inner.link_stats()
    }
}
