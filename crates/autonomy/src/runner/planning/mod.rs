//! Planning a move: the grasp and release accesses at matching pitches and heights, clear
//! of the blocks seen, with the task's other blocks as alternatives, a relay spot when the
//! block cannot reach its place as held, and a block moved aside when every way is blocked.
//!
//! [`MovePlanner`] sees the board as known and the goal logic, never the run's phases; every
//! plan it makes spends one of a [`PlanBudget`] passed in by the caller (each full pitch
//! search on a crowded board costs milliseconds, and a planning step that finds no move must
//! not stall the run).

mod alternatives;
mod clear_way;
mod move_plan;
mod reach;

#[cfg(test)]
pub(in crate::runner) use alternatives::RELAY_MAX_RADIUS_MM;

use crate::config::AutonomyConfig;
use crate::scene::Percept;
use crate::tasks::TaskLogic;
use armlab_kinematics::JointVector;

use super::arm_model::ArmModel;

/// Plans a move on the board as known.
#[derive(Clone, Copy)]
pub(in crate::runner) struct MovePlanner<'a> {
    /// The arm.
    pub arm: &'a ArmModel,
    /// The runner's settings (approach heights, release gap).
    pub cfg: &'a AutonomyConfig,
    /// The task's goal logic (alternatives, reserved spots).
    pub logic: &'a dyn TaskLogic,
    /// The board as known, if looked at.
    pub percept: Option<&'a Percept>,
    /// Blocks moved aside in a row already.
    pub clearings: u32,
    /// Grasps tried on the block being moved since one was last held.
    pub attempts_on_block: u32,
    /// Of those, the grasps whose closing fingers pushed the arm: the fingers reached
    /// lower than planned (a loaded arm sags; far out, more than its model says) and met the
    /// board or the block below, or wedged on an edge. Each such grasp takes the block one
    /// step of [`GRASP_ABOVE_CENTRE_MM`] higher first.
    pub pushed_on_block: u32,
    /// Where the arm was last sent: the rest pose the solutions start from.
    pub from_rad: JointVector,
}

/// How many more plans a planning step may make.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(in crate::runner) struct PlanBudget {
    left: u32,
}

impl PlanBudget {
    /// A budget of `plans`.
    pub fn new(plans: u32) -> Self {
        PlanBudget { left: plans }
    }

    /// Spends one plan; false when none is left.
    pub fn spend(&mut self) -> bool {
        if self.left == 0 {
            return false;
        }
        self.left -= 1;
        true
    }
}

/// At most this many moves are planned in one planning step (the block first chosen, the
/// others that would do, relays and blocks moved aside, each a full pitch search): past
/// that, the way counts as blocked, so that a crowded board does not stall the run. Over
/// tasks 3-5's 20 boards each, a step that found its move needed 132 plans at most (task 3;
/// 60 in task 5, 58 in task 4); a step that finds none takes about 7 ms a plan on this
/// machine, a second at this cap, which keeps a headless run over 20 times real time.
pub(in crate::runner) const PLANS_PER_STEP: u32 = 150;

/// Clearing the way (a block moved aside when every way is blocked) has plans of its own, at
/// most this many: the step's may all have gone on the moves that found every way blocked.
pub(in crate::runner) const PLANS_TO_CLEAR_THE_WAY: u32 = 80;

/// How far above its centre a block may be taken, mm, tried in this order: near the base the
/// arm cannot bring the tip down to a block's centre, and takes it higher (the fingers still
/// reach well down its sides).
pub(in crate::runner) const GRASP_ABOVE_CENTRE_MM: [f64; 3] = [0.0, 6.0, 12.0];

/// The heights of [`GRASP_ABOVE_CENTRE_MM`] in the order tried after `pushed` grasps whose
/// fingers pushed the arm: from the one `pushed` steps up, higher ones next, then the lower
/// ones, highest first (a block that can only be reached low is still tried there).
pub(in crate::runner) fn grasp_heights_mm(pushed: u32) -> Vec<f64> {
    let n = GRASP_ABOVE_CENTRE_MM.len();
    let from = (pushed as usize).min(n - 1);
    let mut order: Vec<f64> = GRASP_ABOVE_CENTRE_MM[from..].to_vec();
    order.extend(GRASP_ABOVE_CENTRE_MM[..from].iter().rev());
    order
}

/// At most this many blocks are tried by way of a relay for one step (see
/// [`MovePlanner::plan_with_alternatives`]).
pub(in crate::runner) const MAX_RELAYED_CANDIDATES: usize = 3;

/// A block near a place whose top is seen no more than this above the place's support
/// height is one the block stands on (or lower), mm: the depth camera's error on a top.
pub(in crate::runner) const SUPPORT_TOP_SLACK_MM: f64 = 4.0;

/// The steepest pitch a block is picked up at, degrees: past 90 the tool leans back towards
/// the base, so a block near the base, where a tilted pick is past the elbow's limit, can be
/// taken a quarter turn from a high place's tilt.
pub(in crate::runner) const PICK_PITCHES_DEG: std::ops::RangeInclusive<i32> = 0..=135;

/// How far from the yaw its place wants a block may land, radians (12 deg: the line's
/// turned end blocks keep their gaps within the referee's 10 mm).
pub(in crate::runner) const MAX_LANDING_YAW_ERR_RAD: f64 = 12.0 * std::f64::consts::PI / 180.0;

/// The pitches tried at a place, deg: its own preferred ones, then the rest of the pitch
/// search.
pub(in crate::runner) fn place_pitch_order(preferred_deg: &[i32]) -> Vec<i32> {
    let mut order: Vec<i32> = preferred_deg.to_vec();
    for q in armlab_kinematics::ik::pitch_search_order() {
        if !order.contains(&q) {
            order.push(q);
        }
    }
    order
}
