//! Up and away from the block just put down: its line back up, then on up until the open
//! fingers are clear of it. After a relay's first leg the arm picks the block up again at
//! once; after any other release it looks whether the block landed where it should.

use super::{Go, Look, Phase, Tick, ToPreGrasp};
use crate::clearance::Holding;
use crate::motion::{Motion, joint_move};
use armlab_kinematics::Joint;

use super::super::TickOut;
use super::super::error::RunError;
use super::super::limits::{REGRASP_LIFT_MM, RETREAT_CLEAR_MM};
use super::super::run::{Plan, Run};

/// Retreating from a release.
#[derive(Debug)]
pub(in crate::runner) struct Retreat {
    /// The descent to the place stopped short: the way up starts where it stopped, and where
    /// the block is only a look can say.
    stopped_short: bool,
}

impl Retreat {
    /// Retreating from a release where a descent ended (`stopped_short` of the place).
    pub fn after(stopped_short: bool) -> Self {
        Retreat { stopped_short }
    }

    pub(super) fn tick(
        &mut self,
        run: &mut Run,
        tick: &Tick<'_>,
        out: &mut TickOut,
    ) -> Result<Option<Go>, RunError> {
        let now = tick.now_s;
        if run.motion.is_empty() {
            let plan = run.plan()?;
            let mut ms = vec![run.way_up(&plan.place, self.stopped_short)?];
            // Out of a short approach the open fingers still straddle the block just put
            // down: on up until they are clear of it before any swing.
            let clear_z = plan.place.at.tip_mm.z + RETREAT_CLEAR_MM;
            if plan.place.above.tip_mm.z < clear_z {
                let mut top = plan.place.above_rad;
                top[Joint::Grip.index()] = run.grip_rad();
                if let Some(mut up) = run.arm.lifted(&top, clear_z) {
                    up[Joint::Grip.index()] = run.grip_rad();
                    let scale = run.cfg.speed.lift_scale;
                    ms.push(joint_move(&top, &up, &run.arm.max_speed, scale));
                }
            }
            run.start_passing_motions(now, ms);
        }
        if !run.run_motion(now, tick.telemetry, out)? {
            return Ok(None);
        }
        let then = run.plan.as_ref().and_then(|p| p.then.clone());
        let way_back = then
            .as_deref()
            .filter(|_| !self.stopped_short)
            .and_then(|then| regrasp_path(run, then));
        Ok(Some(match (then, way_back) {
            // A relay's first leg put the block down as planned: the arm is right above it,
            // and picks it up again at once. (The way the fingers close squares it to them,
            // and the release at its place is checked by a look as every other.)
            (Some(then), Some(way_back)) => {
                run.plan = Some(*then);
                Go::to(
                    Phase::ToPreGrasp(ToPreGrasp::by(way_back)),
                    "clear of the relay spot: picking the block up again there",
                )
            }
            _ => Go::to(
                Phase::Look(Look::release(self.stopped_short)),
                "clear of the block",
            ),
        }))
    }
}

/// The way from right above a relay spot to above the block just put down there, for picking
/// it up again by `plan` at once: up first, clear of it, before the wrist turns to come down
/// on it again, then a way provably clear of the blocks known. None if there is no such way
/// (then the arm goes to look first, as after any release).
fn regrasp_path(run: &Run, plan: &Plan) -> Option<Vec<Motion>> {
    let from = run.last_goal;
    let z = run.arm.planner.kin.forward(&from).z_mm + REGRASP_LIFT_MM;
    let mut up = run.arm.lifted(&from, z)?;
    up[Joint::Grip.index()] = from[Joint::Grip.index()];
    let scale = run.cfg.speed.lift_scale;
    let lift = joint_move(&from, &up, &run.arm.max_speed, scale);
    let here = run.arm.planner.kin.forward(&up);
    let rest = run.arm.clear_path(
        run.percept.as_ref(),
        &up,
        &plan.pick.above_rad,
        (here.x_mm, here.y_mm),
        Holding::Nothing,
        &|_| false,
    )?;
    Some(std::iter::once(lift).chain(rest).collect())
}
