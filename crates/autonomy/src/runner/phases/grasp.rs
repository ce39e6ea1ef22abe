//! Closing the fingers on the block, until they have settled. Fingers closing on a block's
//! top edge (a descent that touched something stopped them high) wedge it and push the arm
//! up: that is a failed grasp, not a wait.

use super::{CheckGrasp, Go, Phase, Tick};
use armlab_kinematics::Joint;

use super::super::TickOut;
use super::super::run::{Grip, Run};

/// Closing the fingers.
#[derive(Debug)]
pub(in crate::runner) struct Grasp {
    /// The descent stopped short of the block (it touched something on the way down).
    stopped_short: bool,
    /// Ticks in a row that read a contact's load so far.
    pushed_ticks: u32,
}

/// Ticks in a row a contact's load must last before the grasp counts as wedged: fingers
/// squaring a block that stood turned a little (the roll servo's dead band and play) knock
/// the arm for a tick; a wedged block pushes tick after tick. Well inside the tenth of a
/// second a stalled servo takes to trip its overload alarm.
const PUSHED_TICKS: u32 = 3;

impl Grasp {
    /// Closing the fingers where a descent ended (`stopped_short` of the block).
    pub fn after(stopped_short: bool) -> Self {
        Grasp {
            stopped_short,
            pushed_ticks: 0,
        }
    }

    pub(super) fn tick(&mut self, run: &mut Run, tick: &Tick<'_>, out: &mut TickOut) -> Option<Go> {
        let t = tick.telemetry;
        run.grip = Grip::Closed;
        // The block stands on its support until the check finds it held: the joints carry
        // only the arm (aiming for a held block's sag would press the fingers down).
        run.holding = false;
        // Held against a wedged block the servos trip in a tenth of a second: open the
        // fingers again and look.
        let (joint, load) = run.heaviest_contact(t);
        self.pushed_ticks = if load >= run.cfg.grasp.contact_load {
            self.pushed_ticks + 1
        } else {
            0
        };
        if self.pushed_ticks >= PUSHED_TICKS {
            // Give way: the arm's goal becomes where it has been pushed to, so that its
            // servos stop pressing against the block (held there, they stall and trip their
            // overload alarm while the fingers open), and it backs up from there.
            let present = t.present_rad();
            for j in Joint::ARM.iter().chain(std::iter::once(&Joint::Roll)) {
                run.last_goal[j.index()] = present[j.index()];
            }
            run.grip = Grip::Open;
            run.hold(out);
            run.pushed_on_block += 1;
            return Some(run.failed_grasp(
                format!(
                    "closing the fingers pushed the arm ({joint} load {:.0} %): opened them, look again",
                    load * 100.0
                ),
                true,
            ));
        }
        run.hold(out);
        if tick.now_s - run.entered_s >= run.cfg.grasp.settle_s
            && t.joints[Joint::Grip.index()].speed_rad_s.abs() < 0.05
        {
            run.counts.grasp_attempts += 1;
            return Some(Go::to(
                Phase::CheckGrasp(CheckGrasp::after(self.stopped_short)),
                "fingers closed",
            ));
        }
        None
    }
}
