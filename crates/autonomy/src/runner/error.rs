//! Why a run faults: the arm could not follow, the camera stopped, or the machine lost what
//! a phase needs. Each carries what was measured; the text is what the operator reads in the
//! log and the report.

use armlab_kinematics::{IkError, Joint};

/// Why a tick could not go on: the run faults with this as its reason.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum RunError {
    /// A motion asked for a point the arm cannot reach part way through.
    #[error("motion left the workspace: {source}")]
    LeftWorkspace {
        /// Why the point is out of reach.
        source: IkError,
    },
    /// A joint stayed away from where the motion ended.
    #[error("the {joint} did not reach its target ({off_deg:.1} deg off): blocked or too weak?")]
    NotReached {
        /// The joint farthest off.
        joint: Joint,
        /// How far off, degrees.
        off_deg: f64,
    },
    /// The camera reported a failure instead of a look.
    #[error("the camera failed: {reason}")]
    CameraFailed {
        /// What the camera said.
        reason: String,
    },
    /// No look arrived in time.
    #[error("no picture from the camera in {waited_s:.0} s: is it still running?")]
    NoPicture {
        /// How long the runner waited, seconds.
        waited_s: f64,
    },
    /// A phase that carries out a plan found none (a fault of the state machine itself).
    #[error("no plan")]
    NoPlan,
    /// Planning was asked for before any look at the board.
    #[error("planning without a look at the board")]
    NoLook,
    /// A straight line of an access cannot be followed.
    #[error("straight line out of reach: {source}")]
    LineOutOfReach {
        /// Why a point of the line is out of reach.
        source: IkError,
    },
}
