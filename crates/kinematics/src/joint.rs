//! The arm's six joints, in bus order, and vectors of per-joint values.

use serde::{Deserialize, Serialize};
use std::fmt;

/// Number of joints, the gripper's two included.
pub const JOINT_COUNT: usize = 6;

/// A value per joint, indexed by [`Joint::index`]. Angles are radians.
pub type JointVector = [f64; JOINT_COUNT];

/// One of the arm's joints.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Joint {
    /// Rotation about the vertical axis.
    Base,
    /// First pitch joint, at the top of the base column.
    Shoulder,
    /// Second pitch joint.
    Elbow,
    /// Third pitch joint, carrying the gripper.
    Wrist,
    /// Gripper roll about the tool axis ("Gripper 1" in the paper).
    Roll,
    /// Gripper open/close ("Gripper 2" in the paper).
    Grip,
}

impl Joint {
    /// All joints in bus order.
    pub const ALL: [Joint; JOINT_COUNT] = [
        Joint::Base,
        Joint::Shoulder,
        Joint::Elbow,
        Joint::Wrist,
        Joint::Roll,
        Joint::Grip,
    ];

    /// The four joints that place the tool tip.
    pub const ARM: [Joint; 4] = [Joint::Base, Joint::Shoulder, Joint::Elbow, Joint::Wrist];

    /// Position in a [`JointVector`].
    pub fn index(self) -> usize {
        self as usize
    }

    /// Lower-case name, as in `calibration/arm.toml`.
    pub fn name(self) -> &'static str {
        match self {
            Joint::Base => "base",
            Joint::Shoulder => "shoulder",
            Joint::Elbow => "elbow",
            Joint::Wrist => "wrist",
            Joint::Roll => "roll",
            Joint::Grip => "grip",
        }
    }

    /// The joint with this name, if any.
    pub fn from_name(name: &str) -> Option<Joint> {
        Joint::ALL.into_iter().find(|j| j.name() == name)
    }
}

impl fmt::Display for Joint {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// Degrees of every entry of a joint vector, for people.
pub fn to_degrees(q: &JointVector) -> JointVector {
    q.map(f64::to_degrees)
}

/// Radians of a vector of degrees.
pub fn to_radians(q_deg: &JointVector) -> JointVector {
    q_deg.map(f64::to_radians)
}
