//! The vertical access search: for each pitch tried (and each roll and each turn of the tool
//! on the way up that pitch allows), the highest approach whose whole vertical line the arm
//! reaches within its limits and clear of the blocks; or why there is none.

use super::{
    Access, PlanError, Planner, TURNING_PAST_PITCH_DEG, TURNS_ON_THE_WAY_UP_DEG, ToolPose,
};
use crate::planner::min_tip_z_mm;
use armlab_kinematics::ik::pitch_search_order;
use armlab_kinematics::{IkError, JointVector};
use nalgebra::Vector3;
use std::collections::HashMap;
use std::f64::consts::FRAC_PI_2;

/// What a vertical access is searched for.
pub struct AccessRequest<'a> {
    /// What is reached, for the errors ("the red block", "the place for the red block").
    pub what: &'a str,
    /// Where the tool tip goes, mm.
    pub tip: Vector3<f64>,
    /// The pitches to try first, degrees.
    pub pitches_deg: &'a [i32],
    /// Then the rest of the pitch search too.
    pub search: bool,
    /// Approach heights above the tip, highest (preferred) first, mm.
    pub heights_mm: &'a [f64],
    /// The lowest approach height allowed at a pitch (radians), mm.
    pub min_height: &'a dyn Fn(f64) -> f64,
    /// The roll for the joints at roll 0.
    pub roll_of: &'a dyn Fn(&JointVector) -> f64,
    /// Whether the arm at these joints stays off the blocks.
    pub clear: &'a dyn Fn(&JointVector) -> bool,
    /// The joints the solutions start from.
    pub hint: &'a JointVector,
}

/// One point of an approach's vertical line: its joints (or why it cannot be reached) and,
/// once asked, whether the arm there stays off the blocks.
struct LinePoint {
    joints: Result<JointVector, IkError>,
    clear: Option<bool>,
}

/// Why the pitches tried so far gave no access.
#[derive(Default)]
struct Misses {
    /// The first reason the IK gave.
    closest: Option<IkError>,
    /// Some pitch would have put the fingers into the board.
    below: bool,
    /// Some line was reachable but ran the arm into a block.
    blocked: bool,
}

impl Planner {
    /// A vertical access to `req.tip`: the first pitch in `req.pitches_deg` (then, when
    /// `req.search`, the rest of the pitch search) and the highest approach in
    /// `req.heights_mm` whose whole vertical line is reachable.
    pub fn access(&self, req: &AccessRequest<'_>) -> Result<Access, PlanError> {
        let mut misses = Misses::default();
        for pitch_deg in pitch_order(req) {
            let pitch = f64::from(pitch_deg).to_radians();
            if req.tip.z < min_tip_z_mm(pitch, self.finger_past_tip_mm) {
                misses.below = true;
                continue;
            }
            let (first_rad, first_roll) = match self.solve_at(req.tip, pitch, req.roll_of, req.hint)
            {
                Ok(x) => x,
                Err(e) => {
                    misses.closest.get_or_insert(e);
                    continue;
                }
            };
            let rolls = self.rolls_at(req, pitch_deg, (first_rad, first_roll));
            let tops = tops_for(pitch_deg, pitch);
            for ((at_rad, roll), top) in rolls
                .iter()
                .flat_map(|&r| tops.iter().map(move |&t| (r, t)))
            {
                if let Some(a) = self.highest_line(req, pitch, top, at_rad, roll, &mut misses) {
                    return Ok(a);
                }
            }
        }
        Err(miss_error(req, misses))
    }

    /// The rolls tried at a pitch: the first, and pointing down a quarter turn either way (it
    /// grips the same cube across its other faces: when the fingers would hit a neighbour one
    /// way, they may fit the other).
    fn rolls_at(
        &self,
        req: &AccessRequest<'_>,
        pitch_deg: i32,
        first: (JointVector, f64),
    ) -> Vec<(JointVector, f64)> {
        let pitch = f64::from(pitch_deg).to_radians();
        let mut rolls = vec![first];
        if pitch_deg == 90 {
            for turn in [FRAC_PI_2, -FRAC_PI_2] {
                if let Ok(x) = self.solve_at(req.tip, pitch, &|_| first.1 + turn, req.hint) {
                    rolls.push(x);
                }
            }
        }
        rolls
    }

    /// The access by the highest of the heights whose vertical line, from the tip at `pitch`
    /// up to the top at pitch `top`, is reachable and clear; what failed goes into `misses`.
    fn highest_line(
        &self,
        req: &AccessRequest<'_>,
        pitch: f64,
        top: f64,
        at_rad: JointVector,
        roll: f64,
        misses: &mut Misses,
    ) -> Option<Access> {
        let turning = top != pitch;
        // The heights' vertical lines share their points (every 5 mm up from the tip): each
        // point is solved and checked once, not once per height (a turning line's points
        // depend on its height too).
        let mut seen_at: HashMap<(i64, i64), LinePoint> = HashMap::new();
        for &h in req
            .heights_mm
            .iter()
            .filter(|&&h| h >= (req.min_height)(pitch))
        {
            let above = req.tip + Vector3::new(0.0, 0.0, h);
            match self.line_is_clear(req, &mut seen_at, (pitch, top, turning), h, at_rad, roll) {
                Err(e) => {
                    misses.closest.get_or_insert(e);
                    continue;
                }
                Ok(false) => {
                    misses.blocked = true;
                    continue;
                }
                Ok(true) => {}
            }
            let Ok((above_rad, _)) = self.solve_at(above, top, &|_| roll, &at_rad) else {
                continue;
            };
            return Some(Access {
                above: ToolPose {
                    tip_mm: above,
                    pitch_rad: top,
                    roll_rad: roll,
                },
                at: ToolPose {
                    tip_mm: req.tip,
                    pitch_rad: pitch,
                    roll_rad: roll,
                },
                above_rad,
                at_rad,
            });
        }
        None
    }

    /// Whether the whole vertical stretch `h_mm` up from the tip is reachable at this pitch
    /// (turning from `pitch` to `top` on the way when `turning`) and roll (an error if not),
    /// and every few samples keeps the arm off the other blocks.
    fn line_is_clear(
        &self,
        req: &AccessRequest<'_>,
        seen_at: &mut HashMap<(i64, i64), LinePoint>,
        (pitch, top, turning): (f64, f64, bool),
        h_mm: f64,
        at_rad: JointVector,
        roll: f64,
    ) -> Result<bool, IkError> {
        let n = (h_mm / 5.0).ceil().max(1.0) as usize;
        let mut blocked = false;
        (0..=n).try_for_each(|k| {
            let up_mm = h_mm * k as f64 / n as f64;
            let pitch_there = pitch + (top - pitch) * up_mm / h_mm;
            let key = (
                (up_mm * 1000.0).round() as i64,
                if turning { h_mm.round() as i64 } else { 0 },
            );
            let point = seen_at.entry(key).or_insert_with(|| LinePoint {
                joints: self
                    .solve_at(
                        req.tip + Vector3::new(0.0, 0.0, up_mm),
                        pitch_there,
                        &|_| roll,
                        &at_rad,
                    )
                    .and_then(|(q, _)| self.keeps_off_limits(&q, pitch_there).map(|()| q)),
                clear: None,
            });
            let q = point.joints.clone()?;
            if k % 3 == 0 && !*point.clear.get_or_insert_with(|| (req.clear)(&q)) {
                blocked = true;
            }
            Ok(())
        })?;
        Ok(!blocked)
    }
}

/// The pitches tried, in order: those asked for, then (when searching) the rest of the pitch
/// search.
fn pitch_order(req: &AccessRequest<'_>) -> Vec<i32> {
    let mut order: Vec<i32> = req.pitches_deg.to_vec();
    if req.search {
        for p in pitch_search_order() {
            if !order.contains(&p) {
                order.push(p);
            }
        }
    }
    order
}

/// The pitches at the top of the line: the same, and leaning back near the base (past
/// [`TURNING_PAST_PITCH_DEG`]), where the wrist soon cannot hold the pitch on the way up,
/// turned towards level by each of [`TURNS_ON_THE_WAY_UP_DEG`] (about the fingers' closing
/// direction, so the open fingers stay beside the block's faces).
fn tops_for(pitch_deg: i32, pitch: f64) -> Vec<f64> {
    let mut tops = vec![pitch];
    if pitch_deg > TURNING_PAST_PITCH_DEG {
        tops.extend(
            TURNS_ON_THE_WAY_UP_DEG
                .iter()
                .map(|d| pitch - d.to_radians()),
        );
    }
    tops
}

/// Why no access was found: a way blocked says most, then the board in the way, then the
/// first reason the IK gave.
fn miss_error(req: &AccessRequest<'_>, misses: Misses) -> PlanError {
    let what = req.what.to_string();
    if misses.blocked {
        return PlanError::Blocked { what };
    }
    if misses.below && misses.closest.is_none() {
        return PlanError::BelowBoard {
            what,
            z_mm: req.tip.z,
        };
    }
    PlanError::Unreachable {
        what,
        x_mm: req.tip.x,
        y_mm: req.tip.y,
        z_mm: req.tip.z,
        reason: misses.closest.unwrap_or(IkError::UnsupportedGeometry {
            what: "no pitch tried".into(),
        }),
    }
}
