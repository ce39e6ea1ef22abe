//! Over to above the place with the block, by a way clear of the blocks seen; the block must
//! stay in the fingers all the way.

use super::{Descent, Go, Look, Phase, Tick};
use crate::clearance::Holding;
use crate::looks::is_same_block;
use armlab_kinematics::Joint;

use super::super::TickOut;
use super::super::error::RunError;
use super::super::run::{Grip, Run};

/// One tick of the transit.
pub(super) fn tick(
    run: &mut Run,
    tick: &Tick<'_>,
    out: &mut TickOut,
) -> Result<Option<Go>, RunError> {
    let now = tick.now_s;
    if run.motion.is_empty() {
        let plan = run.plan()?;
        let pick = plan.mv.pick;
        let motions = run.arm.path(
            run.percept.as_ref(),
            &plan.pick.above_rad,
            &plan.place.above_rad,
            (pick.x_mm, pick.y_mm),
            Holding::Block(plan.held_in_tool_mm),
            &|b| is_same_block(b, &pick),
        );
        run.start_passing_motions(now, motions);
    }
    let g = &tick.telemetry.joints[Joint::Grip.index()];
    if g.load_frac.abs() < run.cfg.grasp.min_load * 0.5 && now - run.entered_s > 0.1 {
        run.grip = Grip::Open;
        return Ok(Some(Go::to(
            Phase::Look(Look::board()),
            "the block slipped out during transit: look again",
        )));
    }
    Ok(run
        .run_motion(now, tick.telemetry, out)?
        .then(|| Go::to(Phase::Descent(Descent::to_release()), "above the place")))
}
