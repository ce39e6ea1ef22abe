//! When the move first chosen cannot be planned straight: another block that does as well, or
//! a relay (the block put down first where it can be picked up again the way its place
//! needs).

use crate::looks::{is_same_block, take_off};
use crate::planner::{PlanError, Planner, closing_yaw};
use crate::scene::{BLOCK_MM, Percept, SeenBlock};
use crate::tasks::Move;
use nalgebra::Vector3;

use super::super::geometry::{block_name, grip_offset_rad};
use super::super::run::Plan;
use super::{
    GRASP_ABOVE_CENTRE_MM, MAX_RELAYED_CANDIDATES, MovePlanner, PICK_PITCHES_DEG, PlanBudget,
    place_pitch_order,
};

/// How far from the base axis a relay spot may lie at most, mm. Farther out a loaded arm,
/// stretched and tilted, sags most and its servos have the least torque to spare: on bench
/// servos a block relayed 264 mm out could not be picked up again (the fingers pushed the arm
/// on three tries), where the arm puts it down and takes it again nearer in without trouble.
pub(in crate::runner) const RELAY_MAX_RADIUS_MM: f64 = 240.0;

impl MovePlanner<'_> {
    /// A plan for `mv` or, when every way to its block or place is blocked or out of reach,
    /// for one of the task's alternatives (another block that does as well), straight or by
    /// a relay; the error is `mv`'s own.
    pub(in crate::runner) fn plan_with_alternatives(
        &self,
        budget: &mut PlanBudget,
        mv: &Move,
        percept: &Percept,
    ) -> Result<Plan, PlanError> {
        // A way provably clear with another block beats one round by the look pose with
        // this one (a swing that cannot be checked may sweep the held block through others).
        let first = self.plan_move(budget, mv);
        if matches!(&first, Ok(plan) if plan.way_is_clear) {
            return first;
        }
        let others = self.logic.alternatives();
        let mut tried: Vec<(&Move, PlanError)> = Vec::new();
        let mut unclear: Option<Plan> = None;
        for other in &others {
            match self.plan_move(budget, other) {
                Ok(plan) if plan.way_is_clear => return Ok(plan),
                Ok(plan) => {
                    unclear.get_or_insert(plan);
                }
                Err(e) => tried.push((other, e)),
            }
        }
        let first_error = match first {
            Ok(plan) => return Ok(plan),
            Err(e) => e,
        };
        if let Some(plan) = unclear {
            return Ok(plan);
        }
        tried.insert(0, (mv, first_error.clone()));
        // A relay: for the block first chosen whatever failed (it may be picked up at
        // another pitch than the place needs), for the others only if the place failed. Each
        // costs many plans, so only the first few are tried.
        let place_failed = |m: &Move, e: &PlanError| {
            !matches!(e, PlanError::Blocked { what } | PlanError::Unreachable { what, .. }
                if *what == block_name(&m.pick))
        };
        tried
            .iter()
            .enumerate()
            .filter(|(k, (m, e))| *k == 0 || place_failed(m, e))
            .map(|(_, t)| t)
            .take(MAX_RELAYED_CANDIDATES)
            .find_map(|(m, _)| self.relay(budget, m, percept))
            .ok_or(first_error)
    }

    /// When a block cannot go straight to its place (picked at one pitch, it can only land at
    /// that pitch or a quarter turn from it, and the place may need another), a relay: put
    /// it down first where it can be picked up again the way the place needs.
    pub(in crate::runner) fn relay(
        &self,
        budget: &mut PlanBudget,
        mv: &Move,
        percept: &Percept,
    ) -> Option<Plan> {
        let candidates = self.relay_spots(mv, percept);
        let candidates = self.reachable_relay_spots(mv, candidates);
        let candidates = relay_spot_order(percept, &mv.pick, candidates);
        let mut pick_fails = false;
        candidates.into_iter().take(80).find_map(|(x, y)| {
            if pick_fails {
                return None;
            }
            match self.relay_at(budget, mv, percept, (x, y)) {
                Ok(plan) => plan,
                Err(()) => {
                    // The block itself cannot be picked up (the pick is tried at every pitch,
                    // whatever the spot): no other spot will do.
                    pick_fails = true;
                    None
                }
            }
        })
    }

    /// Free spots on rings round the base (100 to 285 mm out, every 25 mm along each) where
    /// block `mv.pick` could be put down, with their distance from it: not straight behind
    /// the base, not on the goal's reserved ground.
    pub(in crate::runner) fn relay_spots(
        &self,
        mv: &Move,
        percept: &Percept,
    ) -> Vec<(f64, f64, f64)> {
        let b = mv.pick;
        let mut r = 100.0;
        let mut candidates = Vec::new();
        while r <= RELAY_MAX_RADIUS_MM {
            let n = ((2.0 * std::f64::consts::PI * r) / 25.0).ceil() as usize;
            for k in 0..n {
                let a = 2.0 * std::f64::consts::PI * k as f64 / n as f64;
                let (x, y) = (r * a.cos(), r * a.sin());
                if (y.atan2(x).abs() - std::f64::consts::PI).abs() < 2f64.to_radians()
                    || self.logic.reserved(x, y)
                    || !percept.is_free(x, y, BLOCK_MM * 1.9, &[(mv.place.x_mm, mv.place.y_mm)])
                {
                    continue;
                }
                candidates.push((b.distance_xy(x, y), x, y));
            }
            r += 15.0;
        }
        candidates
    }

    /// The spots where both legs reach down: the second move picks the block up at a pitch
    /// its place is reached at (or a quarter turn from one), and the first puts it down
    /// level or pointing straight down if it can, or else at any pitch. Spots where no such
    /// pitch reaches a block on the board are skipped before any costly plan (near the base a
    /// tilted pick is past the elbow's limit, and a high place takes a tilted pick).
    fn reachable_relay_spots(
        &self,
        mv: &Move,
        mut candidates: Vec<(f64, f64, f64)>,
    ) -> Vec<(f64, f64, f64)> {
        let place_pitches = self.reachable_pitches(
            Vector3::new(
                mv.place.x_mm,
                mv.place.y_mm,
                Planner::centre_on(mv.place.support_z_mm, self.cfg.approach.release_gap_mm),
            ),
            &place_pitch_order(&mv.place.pitches_deg),
        );
        let pick_pitches: Vec<i32> = place_pitches
            .iter()
            .flat_map(|&q| [q, q - 90, q + 90])
            .filter(|q| PICK_PITCHES_DEG.contains(q))
            .collect();
        let put_down_pitches = place_pitch_order(&RELAY_PITCHES_DEG);
        let release_gap = self.cfg.approach.release_gap_mm;
        // A block taken above its centre is held that much higher (see
        // `MovePlanner::plan_move_telling`): the tip may be that much higher at either end.
        let reaches = |x: f64, y: f64, centre_z_mm: f64, pitches: &[i32]| {
            GRASP_ABOVE_CENTRE_MM.iter().any(|above| {
                let tip = Vector3::new(x, y, centre_z_mm + above);
                self.reaches_at_some(tip, pitches)
            })
        };
        let put_down = Planner::centre_on(0.0, release_gap);
        candidates.retain(|&(_, x, y)| {
            (pick_pitches.is_empty() || reaches(x, y, BLOCK_MM / 2.0, &pick_pitches))
                && reaches(x, y, put_down, &put_down_pitches)
        });
        candidates
    }

    /// The relay by spot `(x, y)`: the first leg there, and the second from there planned on
    /// the board as the first leaves it (None when either fails there), or `Err` when the
    /// block cannot be picked up at all.
    fn relay_at(
        &self,
        budget: &mut PlanBudget,
        mv: &Move,
        percept: &Percept,
        (x, y): (f64, f64),
    ) -> Result<Option<Plan>, ()> {
        let b = mv.pick;
        let azimuth = |x: f64, y: f64| y.atan2(x);
        // Tilted, the fingers close across the arm's plane: a block that must land at a yaw
        // relative to its place's azimuth is put down at the same yaw relative to the
        // relay's, so that the same tilted pick works there.
        let relay_yaw = mv
            .place
            .yaw_rad
            .map(|w| w - azimuth(mv.place.x_mm, mv.place.y_mm) + azimuth(x, y));
        let first = Move {
            pick: b,
            place: crate::tasks::PlaceTarget {
                x_mm: x,
                y_mm: y,
                support_z_mm: 0.0,
                yaw_rad: relay_yaw,
                // Wanted, not needed: the second move checks the yaw it really gets.
                yaw_must_match: false,
                pitches_deg: RELAY_PITCHES_DEG.to_vec(),
            },
            purpose: format!(
                "{:?} to a relay spot first (it cannot reach its place as held)",
                b.color
            )
            .to_lowercase(),
        };
        let plan = match self.plan_move_telling(budget, &first, Some(percept)) {
            Ok(plan) => plan,
            Err((_, picked)) => return if picked { Ok(None) } else { Err(()) },
        };
        // The yaw it lands with at the relay: it keeps its yaw relative to the fingers.
        let kin = &self.arm.planner.kin;
        let offset = grip_offset_rad(kin, &b, &plan.pick);
        let relayed = SeenBlock {
            x_mm: x,
            y_mm: y,
            top_z_mm: BLOCK_MM,
            level: 1,
            yaw_rad: closing_yaw(kin, &plan.place.at_rad) + offset,
            ..b
        };
        // The second move is planned on the board as the first leaves it: the block at the
        // relay spot, no longer where it was.
        let mut after = percept.clone();
        take_off(&mut after, &b);
        after.blocks.push(relayed);
        let then = Move {
            pick: relayed,
            ..mv.clone()
        };
        Ok(self
            .plan_move_seeing(budget, &then, Some(&after))
            .ok()
            .map(|then| Plan {
                then: Some(Box::new(then)),
                ..plan
            }))
    }
}

/// The pitches a relay's first leg puts the block down at, preferred first, degrees: level
/// or pointing straight down (then the rest of the pitch search).
const RELAY_PITCHES_DEG: [i32; 2] = [0, 90];

/// The order relay spots `(distance, x, y)` for block `moving` are tried in: those with
/// nothing seen on the line from the base to them first (put down level, the block is
/// picked up again level, and the hand sweeps the board along that line), then the nearest.
fn relay_spot_order(
    percept: &Percept,
    moving: &SeenBlock,
    spots: Vec<(f64, f64, f64)>,
) -> Vec<(f64, f64)> {
    let line_taken = |x: f64, y: f64| {
        percept
            .blocks
            .iter()
            .any(|s| !is_same_block(s, moving) && crate::way::in_corridor(s.x_mm, s.y_mm, x, y))
    };
    let mut keyed: Vec<(bool, f64, f64, f64)> = spots
        .into_iter()
        .map(|(d, x, y)| (line_taken(x, y), d, x, y))
        .collect();
    keyed.sort_by(|a, b| a.0.cmp(&b.0).then(a.1.total_cmp(&b.1)));
    keyed.into_iter().map(|(_, _, x, y)| (x, y)).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use armlab_vision::BlockColour;

    #[test]
    fn relay_spots_with_an_open_line_from_the_base_come_first_then_the_nearest() {
        let moving = SeenBlock::exact(BlockColour::Red, 100.0, 100.0, 1, 0.0);
        // A block half way out to (200, 0); nothing on the lines to (0, 200) or (0, 250).
        let percept = Percept {
            time_s: 0.0,
            blocks: vec![
                moving,
                SeenBlock::exact(BlockColour::Blue, 100.0, 0.0, 1, 0.0),
            ],
        };
        let spots = vec![
            (141.0, 200.0, 0.0),
            (158.0, 0.0, 250.0),
            (141.0, 0.0, 200.0),
        ];
        let order = relay_spot_order(&percept, &moving, spots);
        assert_eq!(order, vec![(0.0, 200.0), (0.0, 250.0), (200.0, 0.0)]);
        // The block being moved is not in its own way.
        let alone = Percept {
            time_s: 0.0,
            blocks: vec![SeenBlock::exact(BlockColour::Red, 100.0, 0.0, 1, 0.0)],
        };
        let order = relay_spot_order(
            &alone,
            &alone.blocks[0],
            vec![(141.0, 200.0, 0.0), (150.0, 0.0, 200.0)],
        );
        assert_eq!(order[0], (200.0, 0.0));
    }
}
