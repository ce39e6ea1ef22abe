//! When every way to a block or its place runs the arm into other blocks: the tallest block
//! in the way is put aside first, out of the corridors to both.

use crate::looks::is_same_block;
use crate::planner::PlanError;
use crate::scene::{BLOCK_MM, Percept, SeenBlock};
use crate::tasks::Move;

use super::super::geometry::place_name;
use super::super::run::Plan;
use super::{MovePlanner, PLANS_TO_CLEAR_THE_WAY, PlanBudget};

impl MovePlanner<'_> {
    /// When every way to a block or its place runs the arm into other blocks: a move that
    /// puts the tallest block in the way aside (out of the corridors to both), or `e` again.
    pub(in crate::runner) fn clear_the_way(
        &self,
        budget: &mut PlanBudget,
        mv: &Move,
        percept: &Percept,
        e: PlanError,
    ) -> Result<Plan, PlanError> {
        let PlanError::Blocked { what } = &e else {
            return Err(e);
        };
        if self.clearings >= crate::way::MAX_CLEARINGS_PER_BLOCK {
            return Err(e);
        }
        let (pick, place) = ((mv.pick.x_mm, mv.pick.y_mm), (mv.place.x_mm, mv.place.y_mm));
        // The end named first, then the other: a move whose block could be picked up at
        // one pitch and not put down at it names the pick's failure.
        let targets = if *what == place_name(&mv.pick) {
            [place, pick]
        } else {
            [pick, place]
        };
        let in_a_way = |x: f64, y: f64| {
            crate::way::in_corridor(x, y, pick.0, pick.1)
                || crate::way::in_corridor(x, y, place.0, place.1)
        };
        // Its own budget: the step's may all have gone on the moves that found every way
        // blocked.
        *budget = PlanBudget::new(PLANS_TO_CLEAR_THE_WAY);
        let mut blockers: Vec<SeenBlock> = Vec::new();
        for b in targets
            .iter()
            .flat_map(|t| crate::way::blockers(percept, t.0, t.1))
        {
            if !blockers.iter().any(|o| is_same_block(o, &b)) {
                blockers.push(b);
            }
        }
        for blocker in blockers {
            // Never the block itself, nor one of the goal's own (one the task put there, or
            // will move itself).
            if is_same_block(&blocker, &mv.pick) || self.logic.in_goals_way(&blocker) {
                continue;
            }
            // Out of the way and off the goal, nearest the blocker first; a block that can
            // only be picked up tilted may need a spot farther out, where that pitch reaches.
            let spots = crate::scene::free_spots(
                percept,
                (blocker.x_mm, blocker.y_mm),
                crate::way::ASIDE_BAND_MM,
                BLOCK_MM * 1.9,
                &[pick, place],
                |x, y| self.logic.reserved(x, y) || in_a_way(x, y),
            );
            for spot in spots.into_iter().take(crate::way::ASIDE_SPOTS_TRIED) {
                let aside = Move {
                    pick: blocker,
                    place: crate::tasks::PlaceTarget {
                        x_mm: spot.0,
                        y_mm: spot.1,
                        support_z_mm: 0.0,
                        yaw_rad: None,
                        yaw_must_match: false,
                        pitches_deg: vec![90, 85, 80],
                    },
                    purpose: format!("{:?} aside: it stands in the way to {what}", blocker.color)
                        .to_lowercase(),
                };
                match self.plan_move_telling(budget, &aside, Some(percept)) {
                    Ok(plan) => return Ok(plan),
                    // It cannot be picked up at all: no other spot will do.
                    Err((_, false)) => break,
                    Err(_) => {}
                }
            }
        }
        Err(e)
    }
}
