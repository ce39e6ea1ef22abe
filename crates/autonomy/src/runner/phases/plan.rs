//! Planning: the goal logic chooses the next move on the board as known, and the planner finds
//! how to carry it out (straight, with another block that does as well, by a relay, or by
//! first moving a block that stands in the way). A block the goal needs but no look showed
//! sends the arm to look again leaning aside first.

use super::{Go, Look, Phase, ToPreGrasp};
use crate::looks::unaccounted_for;
use crate::tasks::TaskError;
use armlab_vision::BlockColour;

use super::super::error::RunError;
use super::super::planning::{PLANS_PER_STEP, PlanBudget};
use super::super::run::Run;

/// One tick of planning: it always ends in a transition.
pub(super) fn tick(run: &mut Run) -> Result<Option<Go>, RunError> {
    let percept = run.percept.clone().ok_or(RunError::NoLook)?;
    let next = run.logic.next_move(&percept);
    let unseen = unaccounted_for(&run.logic.colors_needed(), &percept);
    let go = match next {
        // A block the goal needs is not seen, nor can it be under a stack seen, though this
        // move does not need it: it may stand where the arm hides it, and the ways planned
        // now would not go round it. Look for it first.
        Ok(Some(_)) if unseen.is_some() && run.may_look_leaning() => {
            let c = unseen.unwrap_or(BlockColour::Black);
            let why = format!("the {c:?} block is not seen").to_lowercase();
            run.look_leaning(percept, Look::board(), &why)
        }
        Ok(None) => {
            run.plan = None;
            Go::to(Phase::Done, "the goal is reached")
        }
        Ok(Some(mv)) => {
            // Each planning step has its own budget of plans (see `PLANS_PER_STEP`).
            let mut budget = PlanBudget::new(PLANS_PER_STEP);
            let planning = run.planning();
            let planned = planning
                .plan_with_alternatives(&mut budget, &mv, &percept)
                .map(|plan| (plan, false))
                .or_else(|e| {
                    planning
                        .clear_the_way(&mut budget, &mv, &percept, e)
                        .map(|p| (p, true))
                });
            match planned {
                Ok((plan, clearing)) => {
                    if clearing {
                        run.clearings += 1;
                    } else {
                        run.clearings = 0;
                    }
                    run.look_from.leaning_taken = 0;
                    run.look_from.pose_rad = run.arm.look_rad;
                    let same_block = run
                        .plan
                        .as_ref()
                        .is_some_and(|p| p.mv.pick.color == mv.pick.color);
                    if !same_block {
                        run.attempts_on_block = 0;
                        run.pushed_on_block = 0;
                    }
                    let purpose = plan.mv.purpose.clone();
                    run.plan = Some(plan);
                    Go::to(Phase::ToPreGrasp(ToPreGrasp::planning_its_way()), purpose)
                }
                // A block in the goal's way but off its footprint that cannot be moved stays
                // where it is: the goal goes on round it.
                Err(e) if run.logic.leave_where_it_is(&mv) => {
                    let why = format!(
                        "{e}: the {:?} block is left where it stands, off the goal's footprint",
                        mv.pick.color
                    )
                    .to_lowercase();
                    Go::to(Phase::Plan, why)
                }
                Err(e) => Go::to(Phase::Aborted, e.to_string()),
            }
        }
        Err(TaskError::Missing(c)) if run.may_look_leaning() => {
            let why = format!("the {c:?} block is not seen").to_lowercase();
            run.look_leaning(percept, Look::board(), &why)
        }
        // The last block may stand where the upright arm hides it (beside the base): look
        // leaning aside before giving up.
        Err(e @ TaskError::NoneLeft(..)) if run.may_look_leaning() => {
            run.look_leaning(percept, Look::board(), &e.to_string())
        }
        Err(e) => Go::to(Phase::Aborted, e.to_string()),
    };
    Ok(Some(go))
}
