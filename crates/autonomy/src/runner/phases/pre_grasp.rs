//! The move to above the block, gripper open: by a way clear of the blocks seen (or the way
//! back down to a relay spot found on the way up from it), guarded against touching
//! something the looks did not show.

use super::{Descent, Go, Tick};
use crate::clearance::Holding;
use crate::motion::{Motion, joint_move};
use armlab_arm::ArmTelemetry;
use armlab_kinematics::Joint;

use super::super::TickOut;
use super::super::error::RunError;
use super::super::limits::BACK_OFF_STEPS;
use super::super::run::{Grip, Run};

/// The move to a pre-grasp pose.
#[derive(Debug)]
pub(in crate::runner) struct ToPreGrasp {
    /// The way there, when it is known already (back down to a block just put down at a
    /// relay spot, found when the arm rose from it).
    way: Option<Vec<Motion>>,
    /// Why the move is going back the way it came (it touched something on the way), once
    /// it is.
    touched: Option<String>,
    /// Whether the last tick read a contact's load: a push is one read on two ticks running.
    over_last_tick: bool,
}

impl ToPreGrasp {
    /// A move whose way is planned when it starts.
    pub fn planning_its_way() -> Self {
        ToPreGrasp {
            way: None,
            touched: None,
            over_last_tick: false,
        }
    }

    /// A move by `way`, found already.
    pub fn by(way: Vec<Motion>) -> Self {
        ToPreGrasp {
            way: Some(way),
            touched: None,
            over_last_tick: false,
        }
    }

    /// Whether the move has touched something and is going back the way it came.
    #[cfg(test)]
    pub(in crate::runner) fn backing_off(&self) -> bool {
        self.touched.is_some()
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
            run.grip = Grip::Open;
            let ms = self.way.take().unwrap_or_else(|| {
                let from = run.last_goal;
                let here = run.arm.planner.kin.forward(&from);
                // The block to pick counts in full: the fingers must come in above it.
                run.arm.path(
                    run.percept.as_ref(),
                    &from,
                    &plan.pick.above_rad,
                    (here.x_mm, here.y_mm),
                    Holding::Nothing,
                    &|_| false,
                )
            });
            run.start_motions(now, ms);
        }
        self.guard(run, now, tick.telemetry);
        if !run.run_motion(now, tick.telemetry, out)? {
            return Ok(None);
        }
        Ok(Some(match self.touched.take() {
            Some(why) => run.failed_grasp(
                format!("{why}: backed off the way it came, look again"),
                false,
            ),
            None => Go::to(
                super::Phase::Descent(Descent::to_grasp()),
                "above the block",
            ),
        }))
    }

    /// A move to a pre-grasp pose that touches something (an arm joint's load over the
    /// contact load on two ticks running: a block the looks did not show where it stands)
    /// stops at once and goes back the way it came to where the motion started, before the
    /// servos stall and trip their overload alarm (a tenth of a second); the grasp then
    /// counts as failed.
    pub(in crate::runner) fn guard(&mut self, run: &mut Run, now_s: f64, t: &ArmTelemetry) {
        if self.touched.is_some() {
            return;
        }
        let (joint, load) = run.heaviest_contact(t);
        let over = load >= run.cfg.grasp.contact_load;
        // A servo's present load is its controller's output, not a torque sensor: on a fast
        // move it spikes for a tick whenever its goal arrives late (a busy computer, a retried
        // packet) and it stops and starts again. A block pushed loads it tick after tick.
        let sustained = over && self.over_last_tick;
        self.over_last_tick = over;
        if !sustained {
            return;
        }
        let Some((m, started_s)) = run.motion.current() else {
            return;
        };
        // Back through the part of the motion already run (a line as a few joint moves).
        let dt = (now_s - started_s).clamp(0.0, m.duration_s());
        let kin = &run.arm.planner.kin;
        let grip = run.grip_rad();
        let mut back = Vec::new();
        let mut from = t.present_rad();
        for k in 1..=BACK_OFF_STEPS {
            let at = dt * (1.0 - k as f64 / BACK_OFF_STEPS as f64);
            let Ok(sp) = m.sample(kin, at) else {
                break;
            };
            let mut to = sp.position_rad;
            to[Joint::Grip.index()] = grip;
            back.push(joint_move(&from, &to, &run.arm.max_speed, 1.0));
            from = to;
        }
        if back.is_empty() {
            // No sample of the motion to go back to: hold where it stands (`from`, still the
            // present pose).
            let mut here = from;
            here[Joint::Grip.index()] = grip;
            back.push(joint_move(&from, &here, &run.arm.max_speed, 1.0));
        }
        run.start_motions(now_s, back);
        self.touched = Some(format!(
            "touched something on the way to the block ({joint} load {:.0} %)",
            load * 100.0
        ));
    }
}
