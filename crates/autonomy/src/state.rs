//! The states of the task state machine (a Moore machine: each state decides what the arm is
//! told to do; transitions happen on what the arm and the camera report), and the log of
//! transitions with their reasons.

use serde::Serialize;
use std::fmt;

/// A state of a task run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum State {
    /// Waiting to start.
    Idle,
    /// Moving out of the camera's view and looking at the board.
    Detect,
    /// Choosing the next block and where it goes.
    Plan,
    /// Fast joint move to above the block, gripper open.
    MoveToPreGrasp,
    /// Slow straight descent to the block.
    DescendToGrasp,
    /// Closing the fingers.
    Grasp,
    /// Reading the grip load: is the block held?
    CheckGrasp,
    /// Straight up with the block.
    Lift,
    /// Over to above the place, clear of every stack.
    Transit,
    /// Slow straight descent to the place.
    DescendToRelease,
    /// Opening the fingers.
    Release,
    /// Straight up, away from the block just placed.
    Retreat,
    /// Looking again: is the block where it should be?
    CheckRelease,
    /// The goal is reached.
    Done,
    /// Stopped on request or because the task cannot go on.
    Aborted,
    /// Stopped because something failed (a servo, the camera, a motion).
    Faulted,
}

impl State {
    /// Every state, in the order a pick and place goes through them.
    pub const ALL: [State; 16] = [
        State::Idle,
        State::Detect,
        State::Plan,
        State::MoveToPreGrasp,
        State::DescendToGrasp,
        State::Grasp,
        State::CheckGrasp,
        State::Lift,
        State::Transit,
        State::DescendToRelease,
        State::Release,
        State::Retreat,
        State::CheckRelease,
        State::Done,
        State::Aborted,
        State::Faulted,
    ];

    /// Name for people.
    pub fn name(self) -> &'static str {
        match self {
            State::Idle => "idle",
            State::Detect => "detect",
            State::Plan => "plan",
            State::MoveToPreGrasp => "move to pre-grasp",
            State::DescendToGrasp => "descend to grasp",
            State::Grasp => "grasp",
            State::CheckGrasp => "check grasp",
            State::Lift => "lift",
            State::Transit => "transit",
            State::DescendToRelease => "descend to release",
            State::Release => "release",
            State::Retreat => "retreat",
            State::CheckRelease => "check release",
            State::Done => "done",
            State::Aborted => "aborted",
            State::Faulted => "faulted",
        }
    }

    /// Whether the run is over in this state.
    pub fn is_terminal(self) -> bool {
        matches!(self, State::Done | State::Aborted | State::Faulted)
    }
}

impl fmt::Display for State {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// One change of state.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Transition {
    /// Clock time, seconds.
    pub time_s: f64,
    /// State left.
    pub from: State,
    /// State entered.
    pub to: State,
    /// Why.
    pub reason: String,
}

impl fmt::Display for Transition {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{:>7.2} s  {} -> {}: {}",
            self.time_s, self.from, self.to, self.reason
        )
    }
}
