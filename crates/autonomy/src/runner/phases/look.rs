//! Looking: the arm moves out of the camera's view (to the look pose, or leaning aside), asks
//! for a look and waits for it. A look at the board feeds the plans; a look after a release
//! judges whether the block landed where it should, and may look again leaning aside when it
//! is not seen there.

use super::{Go, Phase, Tick};
use crate::looks::{merge_looks, remember_hidden};
use crate::scene::{BLOCK_MM, Percept};
use armlab_kinematics::Joint;
use armlab_vision::BlockColour;

use super::super::TickOut;
use super::super::error::RunError;
use super::super::geometry::seen_within_of_place;
use super::super::limits::{LOOK_TIMEOUT_S, NEAR_PLACE_MM, OVER_PLACE_MM};
use super::super::run::Run;

/// A look after a release: the block just put down is judged by it.
#[derive(Debug, Clone, Copy)]
struct ReleaseCheck {
    /// The descent to the place stopped short (it touched something on the way down):
    /// where the block is, only a look can say.
    released_short: bool,
}

/// The look phase.
#[derive(Debug)]
pub(in crate::runner) struct Look {
    /// Set when this look judges a release.
    release: Option<ReleaseCheck>,
    /// A grasp that touched something on the way down failed: back up the way it came
    /// before swinging to look (the fingers may be against a block).
    back_up_first: bool,
    /// The blocks seen from the looks before, to add to this one's (nothing moves between
    /// them: the arm only changes where it looks from).
    earlier: Option<Percept>,
    /// The way to where the look is taken from has been set off on.
    started: bool,
    /// When the look was asked for, seconds.
    asked_s: Option<f64>,
}

/// How the look after a release judged it.
#[derive(Debug, Clone, PartialEq)]
enum Verdict {
    /// No plan was being carried out: nothing to judge.
    NothingToJudge,
    /// The block stands at its place, `off_mm` from it.
    Placed { color: BlockColour, off_mm: f64 },
    /// The block was seen `off_mm` from its place, or at the wrong level: placed again.
    Off { color: BlockColour, off_mm: f64 },
    /// The block was not seen after the release: looked for again.
    NotSeen { color: BlockColour },
}

impl Verdict {
    /// Whether the block is where it should be.
    fn is_placed(&self) -> bool {
        matches!(self, Verdict::NothingToJudge | Verdict::Placed { .. })
    }

    /// What the log says.
    fn reason(&self) -> String {
        match self {
            Verdict::NothingToJudge => "looked".into(),
            Verdict::Placed { color, off_mm } => {
                format!("{color:?} placed {off_mm:.1} mm from its target").to_lowercase()
            }
            Verdict::Off { color, off_mm } => {
                format!("{color:?} landed {off_mm:.1} mm off its target: placing it again")
                    .to_lowercase()
            }
            Verdict::NotSeen { color } => {
                format!("{color:?} not seen after the release: looking for it").to_lowercase()
            }
        }
    }
}

impl Look {
    /// A look at the board.
    pub fn board() -> Self {
        Look {
            release: None,
            back_up_first: false,
            earlier: None,
            started: false,
            asked_s: None,
        }
    }

    /// A look at a block just released (`released_short`: its descent touched something).
    pub fn release(released_short: bool) -> Self {
        Look {
            release: Some(ReleaseCheck { released_short }),
            ..Look::board()
        }
    }

    /// The same look, backing up the way the fingers came down first (`yes`).
    pub fn backing_up(self, yes: bool) -> Self {
        Look {
            back_up_first: yes,
            ..self
        }
    }

    /// The same look, adding what `earlier` saw to what it sees.
    pub fn after(self, earlier: Percept) -> Self {
        Look {
            earlier: Some(earlier),
            ..self
        }
    }

    /// Whether this look judges a release.
    pub fn checks_release(&self) -> bool {
        self.release.is_some()
    }

    pub(super) fn tick(
        &mut self,
        run: &mut Run,
        tick: Tick<'_>,
        out: &mut TickOut,
    ) -> Result<Option<Go>, RunError> {
        let now = tick.now_s;
        if run.motion.is_empty() && !self.started && self.asked_s.is_none() {
            self.set_off(run, now)?;
        }
        if !run.motion.is_empty() {
            run.run_motion(now, tick.telemetry, out)?;
            return Ok(None);
        }
        run.hold(out);
        let after = *self.asked_s.get_or_insert(now);
        out.want_percept_after_s = Some(after);
        if let Some(e) = tick.camera_error {
            return Err(RunError::CameraFailed { reason: e });
        }
        if let Some(p) = tick.percept {
            self.asked_s = None;
            run.counts.looks += 1;
            return Ok(Some(self.seen(run, p)));
        }
        if now - self.asked_s.unwrap_or(now) > LOOK_TIMEOUT_S {
            return Err(RunError::NoPicture {
                waited_s: LOOK_TIMEOUT_S,
            });
        }
        Ok(None)
    }

    /// Sets off to where the look is taken from.
    fn set_off(&mut self, run: &mut Run, now: f64) -> Result<(), RunError> {
        let mut m = Vec::new();
        let mut from = run.last_goal;
        if self.back_up_first
            && let Some(plan) = run.plan.clone()
        {
            m.push(run.way_up(&plan.pick, true)?);
            from = plan.pick.above_rad;
            from[Joint::Grip.index()] = run.grip_rad();
        }
        let mut look = run.look_from.pose_rad;
        look[Joint::Grip.index()] = from[Joint::Grip.index()];
        let here = run.arm.planner.kin.forward(&from);
        m.extend(run.arm.path(
            run.percept.as_ref(),
            &from,
            &look,
            (here.x_mm, here.y_mm),
            crate::clearance::Holding::Nothing,
            &|_| false,
        ));
        run.start_passing_motions(now, m);
        self.started = true;
        Ok(())
    }

    /// What the look `p` tells: the board as known now, and for a release its verdict. Goes
    /// on to plan, or to look again leaning aside.
    fn seen(&mut self, run: &mut Run, p: Percept) -> Go {
        let earlier = self.earlier.take();
        let (known, verdict) = match self.release {
            Some(check) => {
                // The release is judged by what the looks since it saw (a second, leaning
                // aside, with the first), not by what was known before.
                let fresh = match earlier {
                    Some(first) => merge_looks(p, &first),
                    None => p,
                };
                let verdict = check_release(run, &fresh);
                if let Some(go) = look_for_released(run, check, &fresh, &verdict) {
                    return go;
                }
                let known = match &run.percept {
                    Some(before) => remember_hidden(fresh, before),
                    None => fresh,
                };
                (known, Some(verdict))
            }
            None => {
                // The plans go by what is known of the board.
                let known = match (earlier, &run.percept) {
                    (Some(before), _) => merge_looks(p, &before),
                    (None, Some(before)) => remember_hidden(p, before),
                    (None, None) => p,
                };
                (known, None)
            }
        };
        run.percept = Some(known);
        let reason = match verdict {
            Some(v) if v.is_placed() => v.reason(),
            Some(v) => {
                run.counts.place_retries += 1;
                v.reason()
            }
            None => format!(
                "{} blocks seen",
                run.percept.as_ref().map_or(0, |p| p.blocks.len())
            ),
        };
        Go::to(Phase::Plan, reason)
    }
}

/// A released block not seen at or near its place at all, or put down on something on the
/// way down and seen beside its place: the arm at the look pose may hide it, or what it came
/// down on (beside the base). Look again leaning aside before placing it again. (Seen right
/// over its place, it stands on what is under the place, which the look saw or no look will.)
fn look_for_released(
    run: &mut Run,
    check: ReleaseCheck,
    fresh: &Percept,
    verdict: &Verdict,
) -> Option<Go> {
    let seen = |mm: f64| {
        run.plan
            .as_ref()
            .is_some_and(|plan| seen_within_of_place(fresh, plan, mm))
    };
    let near = seen(NEAR_PLACE_MM);
    if !verdict.is_placed()
        && run.may_look_leaning()
        && let Some(plan) = &run.plan
        && ((check.released_short && !seen(OVER_PLACE_MM)) || !near)
    {
        let how = if near {
            "landed on something off its place"
        } else {
            "is not seen at its place"
        };
        let why = format!("the {:?} block {how}", plan.mv.pick.color).to_lowercase();
        let again = Look::release(check.released_short);
        return Some(run.look_leaning(fresh.clone(), again, &why));
    }
    None
}

/// After a release: is the block where it was meant to go?
fn check_release(run: &mut Run, p: &Percept) -> Verdict {
    let Some(plan) = &run.plan else {
        return Verdict::NothingToJudge;
    };
    let target = &plan.mv.place;
    let color = plan.mv.pick.color;
    let want_top = target.support_z_mm + BLOCK_MM;
    let found = p
        .blocks
        .iter()
        .filter(|b| b.color == color)
        .map(|b| (b.distance_xy(target.x_mm, target.y_mm), b.top_z_mm))
        .min_by(|a, b| a.0.total_cmp(&b.0));
    match found {
        Some((d, top))
            if d <= run.cfg.place.tolerance_mm && (top - want_top).abs() < BLOCK_MM / 2.0 =>
        {
            run.counts.placed += 1;
            Verdict::Placed { color, off_mm: d }
        }
        Some((d, _)) => Verdict::Off { color, off_mm: d },
        None => Verdict::NotSeen { color },
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_release_verdict_reads_as_the_log_has_it_and_only_a_placed_block_counts_as_placed() {
        let placed = Verdict::Placed {
            color: BlockColour::Red,
            off_mm: 3.04,
        };
        let off = Verdict::Off {
            color: BlockColour::Blue,
            off_mm: 12.0,
        };
        let unseen = Verdict::NotSeen {
            color: BlockColour::Pink,
        };
        assert_eq!(placed.reason(), "red placed 3.0 mm from its target");
        assert_eq!(
            off.reason(),
            "blue landed 12.0 mm off its target: placing it again"
        );
        assert_eq!(
            unseen.reason(),
            "pink not seen after the release: looking for it"
        );
        assert!(placed.is_placed() && Verdict::NothingToJudge.is_placed());
        assert!(!off.is_placed() && !unseen.is_placed());
    }
}
