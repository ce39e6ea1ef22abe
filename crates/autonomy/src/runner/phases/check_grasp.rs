//! Is the block held? The grip servo's load says so, with the fingers stopped short of
//! closed; else nothing is between them, and the block is looked for again.

use super::{Go, Lift, Phase, Tick};
use armlab_kinematics::Joint;

use super::super::TickOut;
use super::super::run::{Grip, Run};

/// Reading the grip load.
#[derive(Debug)]
pub(in crate::runner) struct CheckGrasp {
    /// The descent stopped short of the block.
    stopped_short: bool,
}

impl CheckGrasp {
    /// Checking a grasp made where a descent ended (`stopped_short` of the block).
    pub fn after(stopped_short: bool) -> Self {
        CheckGrasp { stopped_short }
    }

    pub(super) fn tick(&mut self, run: &mut Run, tick: &Tick<'_>, out: &mut TickOut) -> Go {
        run.hold(out);
        let g = &tick.telemetry.joints[Joint::Grip.index()];
        let short_of_closed = (run.arm.grip_closed_rad - g.position_rad).to_degrees();
        let held = g.load_frac.abs() >= run.cfg.grasp.min_load
            && short_of_closed >= run.cfg.grasp.closed_margin_deg;
        if held {
            // Another block of its colour starts with all its attempts.
            run.attempts_on_block = 0;
            run.pushed_on_block = 0;
            run.holding = true;
            Go::to(
                Phase::Lift(Lift::after(self.stopped_short)),
                format!("holding: grip load {:.0} %", g.load_frac.abs() * 100.0),
            )
        } else {
            run.grip = Grip::Open;
            let why = format!(
                "nothing between the fingers (grip at {:.0} deg, load {:.0} %): look again",
                g.position_rad.to_degrees(),
                g.load_frac.abs() * 100.0
            );
            run.failed_grasp(why, self.stopped_short)
        }
    }
}
