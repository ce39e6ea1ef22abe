//! What the control loop can be asked to do, what it reports back, and the telemetry it
//! publishes every tick.

use super::hardware::JointReading;
use armlab_kinematics::{Clamp, JOINT_COUNT, Joint, JointTrajectory, JointVector, Pose};
use serde::Serialize;

/// Open or close the gripper.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum GripAction {
    /// To the configured open angle.
    Open,
    /// To the configured closed angle (a block stops the fingers first).
    Close,
}

/// A command for the control loop.
#[derive(Debug, Clone, PartialEq)]
pub enum ArmCommand {
    /// Move one joint by a step from its current target, radians.
    Jog {
        /// The joint.
        joint: Joint,
        /// Step, radians.
        delta_rad: f64,
    },
    /// Move every joint to a target with a smooth trajectory (all arrive together).
    MoveTo {
        /// Target angles, radians.
        target_rad: JointVector,
    },
    /// Follow a precomputed trajectory, starting now.
    Follow(Box<JointTrajectory>),
    /// Go to this setpoint now at these speeds (autonomy streams one per tick).
    Setpoint {
        /// Joint targets, radians.
        target_rad: JointVector,
        /// Speed to move each joint at, rad/s.
        speed_rad_s: JointVector,
    },
    /// Fraction of each servo's no-load speed to move at, 0.01..=1.
    SetSpeedScale(f64),
    /// Torque on (hold) or off (limp, the arm can be moved by hand).
    Torque(bool),
    /// Smooth move to the configured home pose.
    Home,
    /// Gripper open or close.
    Grip(GripAction),
    /// Stop where the arm is now and hold.
    Stop,
    /// Release the E-stop; the arm holds where it is.
    ClearEstop,
}

/// Something the operator should hear about.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub enum ArmEvent {
    /// A target was moved into the limits.
    Clamped(Clamp),
    /// The E-stop was raised; the arm holds.
    EstopEngaged {
        /// Why.
        reason: String,
    },
    /// The E-stop was released.
    EstopCleared,
    /// A command was not carried out.
    Refused {
        /// What and why, for the operator.
        reason: String,
    },
    /// Contact with the arm was lost.
    LinkLost {
        /// The error.
        error: String,
    },
    /// Contact with the arm came back.
    LinkRestored,
    /// A servo raised alarm flags.
    ServoAlarm {
        /// The joint.
        joint: Joint,
        /// Alarm names.
        alarms: Vec<&'static str>,
    },
    /// Informational.
    Info(String),
}

/// The state of the arm after one control tick.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ArmTelemetry {
    /// Tick counter.
    pub tick: u64,
    /// Clock time of this tick, seconds.
    pub time_s: f64,
    /// What each servo reported.
    pub joints: [JointReading; JOINT_COUNT],
    /// Setpoint of each joint this tick, radians (moves along a trajectory).
    pub target_rad: JointVector,
    /// Where each joint is headed: the trajectory's end or the jog goal, radians.
    pub goal_rad: JointVector,
    /// FK of the present angles.
    pub pose: Pose,
    /// FK of the targets.
    pub target_pose: Pose,
    /// Reason, while the E-stop is engaged.
    pub estop: Option<String>,
    /// Torque on.
    pub torque_on: bool,
    /// Speed scale, 0..1 of no-load speed.
    pub speed_scale: f64,
    /// A trajectory is being followed.
    pub following: bool,
    /// The last error talking to the arm, while it persists.
    pub link_error: Option<String>,
    /// Which arm this is.
    pub hardware: String,
    /// Counters of the bus, when the arm is on one.
    pub link: Option<super::hardware::LinkStats>,
    /// Commands clamped into the limits so far.
    pub clamped_total: u64,
    /// Control ticks per second, measured by the loop that runs the controller.
    pub control_hz: f64,
}

impl ArmTelemetry {
    /// Present angles, radians.
    pub fn present_rad(&self) -> JointVector {
        self.joints.map(|j| j.position_rad)
    }
}
