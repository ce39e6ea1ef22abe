//! The phases of a task run, one type and one file each. A phase owns the data that only it
//! needs, ticks on what the arm and the camera report, and asks for the next phase (with the
//! reason that goes into the log) when its part is done.
//!
//! | phase | state | what it owns |
//! |---|---|---|
//! | [`Look`] | detect, check release | the look asked for, the looks before it, whether to back up first, the release being checked |
//! | plan | plan | (plans with a fresh budget each tick) |
//! | [`ToPreGrasp`] | move to pre-grasp | a way planned already (back down to a relay spot), the touch that turned it back |
//! | [`Descent`] | descend to grasp, descend to release | what it touched, and whether it is still backing off |
//! | [`Grasp`], [`CheckGrasp`], [`Lift`] | grasp, check grasp, lift | whether the descent stopped short |
//! | transit | transit | |
//! | [`Release`], [`Retreat`] | release, retreat | whether the descent stopped short |

mod check_grasp;
mod descend;
mod grasp;
mod lift;
mod look;
mod plan;
mod pre_grasp;
mod release;
mod retreat;
mod transit;

pub(super) use check_grasp::CheckGrasp;
pub(super) use descend::Descent;
pub(super) use grasp::Grasp;
pub(super) use lift::Lift;
pub(super) use look::Look;
pub(super) use pre_grasp::ToPreGrasp;
pub(super) use release::Release;
pub(super) use retreat::Retreat;

use super::TickOut;
use super::error::RunError;
use super::run::Run;
use crate::scene::Percept;
use crate::state::State;
use armlab_arm::ArmTelemetry;

/// What a phase ticks on.
#[derive(Debug)]
pub(in crate::runner) struct Tick<'a> {
    /// Clock time, seconds.
    pub now_s: f64,
    /// This tick's telemetry.
    pub telemetry: &'a ArmTelemetry,
    /// A look at the board, when one was asked for and is ready.
    pub percept: Option<Percept>,
    /// The camera failed to deliver the look asked for.
    pub camera_error: Option<String>,
}

/// A transition: the phase to go on in, and why.
#[derive(Debug)]
pub(in crate::runner) struct Go {
    /// The next phase.
    pub to: Phase,
    /// Why, for the log.
    pub reason: String,
}

impl Go {
    /// On to `to`, because of `reason`.
    pub fn to(to: Phase, reason: impl Into<String>) -> Self {
        Go {
            to,
            reason: reason.into(),
        }
    }
}

/// Where a run is, with what that phase alone needs.
#[derive(Debug)]
pub(in crate::runner) enum Phase {
    /// Waiting to start.
    Idle,
    /// Moving out of the camera's view and looking at the board, or at a block just placed.
    Look(Look),
    /// Choosing the next move and planning it.
    Plan,
    /// Over to above the block, gripper open.
    ToPreGrasp(ToPreGrasp),
    /// Straight down to the block or the place, guarded against touching anything.
    Descent(Descent),
    /// Closing the fingers.
    Grasp(Grasp),
    /// Reading the grip load: is the block held?
    CheckGrasp(CheckGrasp),
    /// Straight up with the block.
    Lift(Lift),
    /// Over to above the place.
    Transit,
    /// Opening the fingers.
    Release(Release),
    /// Up and away from the block just placed.
    Retreat(Retreat),
    /// The goal is reached.
    Done,
    /// Stopped on request or because the task cannot go on.
    Aborted,
    /// Stopped because something failed.
    Faulted,
}

impl Phase {
    /// The state the console and the log know this phase by.
    pub fn state(&self) -> State {
        match self {
            Phase::Idle => State::Idle,
            Phase::Look(l) if l.checks_release() => State::CheckRelease,
            Phase::Look(_) => State::Detect,
            Phase::Plan => State::Plan,
            Phase::ToPreGrasp(_) => State::MoveToPreGrasp,
            Phase::Descent(d) if d.releasing() => State::DescendToRelease,
            Phase::Descent(_) => State::DescendToGrasp,
            Phase::Grasp(_) => State::Grasp,
            Phase::CheckGrasp(_) => State::CheckGrasp,
            Phase::Lift(_) => State::Lift,
            Phase::Transit => State::Transit,
            Phase::Release(_) => State::Release,
            Phase::Retreat(_) => State::Retreat,
            Phase::Done => State::Done,
            Phase::Aborted => State::Aborted,
            Phase::Faulted => State::Faulted,
        }
    }

    /// One tick of this phase; the next phase once it is done.
    pub fn tick(
        &mut self,
        run: &mut Run,
        tick: Tick<'_>,
        out: &mut TickOut,
    ) -> Result<Option<Go>, RunError> {
        match self {
            Phase::Idle => Ok(Some(Go::to(
                Phase::Look(Look::board()),
                format!("start {}", run.logic.task().title()),
            ))),
            Phase::Look(l) => l.tick(run, tick, out),
            Phase::Plan => plan::tick(run),
            Phase::ToPreGrasp(m) => m.tick(run, &tick, out),
            Phase::Descent(d) => d.tick(run, &tick, out),
            Phase::Grasp(g) => Ok(g.tick(run, &tick, out)),
            Phase::CheckGrasp(c) => Ok(Some(c.tick(run, &tick, out))),
            Phase::Lift(l) => l.tick(run, &tick, out),
            Phase::Transit => transit::tick(run, &tick, out),
            Phase::Release(r) => Ok(r.tick(run, &tick, out)),
            Phase::Retreat(r) => r.tick(run, &tick, out),
            Phase::Done | Phase::Aborted | Phase::Faulted => Ok(None),
        }
    }
}
