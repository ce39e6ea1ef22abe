//! The straight lines of an access (down to the block or the place at its pitch, and back
//! up), and the way up from where a descent that touched something stopped short.

use crate::motion::{Motion, joint_move, line_move_turning};
use crate::planner::Access;
use armlab_kinematics::{Elbow, Joint};

use super::error::RunError;
use super::run::Run;

impl Run {
    /// The way back up an access: its straight line, or from where a descent that touched
    /// something stopped short (`stopped_short`) straight to the top.
    pub(super) fn way_up(&self, a: &Access, stopped_short: bool) -> Result<Motion, RunError> {
        if stopped_short {
            let mut up = a.above_rad;
            up[Joint::Grip.index()] = self.grip_rad();
            return Ok(joint_move(
                &self.last_goal,
                &up,
                &self.arm.max_speed,
                self.cfg.speed.lift_scale,
            ));
        }
        self.line(a, false)
    }

    /// The straight line of an access: down (`down`) or up.
    pub(super) fn line(&self, a: &Access, down: bool) -> Result<Motion, RunError> {
        let (from, to, scale, tip) = if down {
            (
                a.above,
                a.at,
                self.cfg.speed.descend_scale,
                self.cfg.speed.descend_tip_mm_s,
            )
        } else {
            (
                a.at,
                a.above,
                self.cfg.speed.lift_scale,
                self.cfg.speed.lift_tip_mm_s,
            )
        };
        let mut rest = a.at_rad;
        rest[Joint::Roll.index()] = a.at.roll_rad;
        // The tool turns on the way where the access's pitch above differs from its pitch
        // at the block (see `Planner::access`).
        line_move_turning(
            &self.arm.planner.kin,
            from.tip_mm,
            to.tip_mm,
            (from.pitch_rad, to.pitch_rad),
            Elbow::Up,
            &rest,
            &self.arm.max_speed,
            scale,
            tip,
        )
        .map_err(|source| RunError::LineOutOfReach { source })
    }
}
