//! Task 5, pyramid builder: a wall of six levels (6, 5, 4, 3, 2, 1 blocks), each block
//! centred over the joint below. The wall runs radially, away from the base, so the fingers
//! always close across its front and back faces with the gripper unrolled, at whatever pitch
//! the height needs; each row is built from its outer end inwards so the hand, which trails
//! towards the base, never meets a block of its own row. The wall's strip is cleared first.

use super::slots::{HighLevelReserve, Slot, Structure};
use super::{Move, TaskError, TaskLogic};
use crate::scene::{BLOCK_MM, Percept};
use armlab_core::TaskId;

/// Levels built.
pub const LEVELS: usize = 6;
/// Centre-to-centre spacing in a row, mm (a 2 mm gap; 5 mm is allowed).
pub const SPACING_MM: f64 = BLOCK_MM + 2.0;
/// How near its slot a bottom-row block must be seen, mm: the row's gaps may be 5 mm at
/// most, and they are 2 mm as planned.
pub const BOTTOM_TOL_MM: f64 = 3.5;
/// The widest gap between two bottom-row blocks that counts as in place, mm, as seen: the
/// referee allows 5, and a block in a row is seen up to a millimetre or so off.
pub const BOTTOM_MAX_GAP_MM: f64 = 4.5;
/// How far a block above the bottom row goes at most off the middle of the two below it, to
/// keep its gap to the neighbour put down before it, mm: the referee allows 10, and a
/// bottom row a millimetre short in each gap would otherwise leave the last block of the
/// row above no room (each block's gap pushes the next one on by that much).
pub const UPPER_MAX_SHIFT_MM: f64 = 7.0;
/// Distance of the wall's middle from the base axis, mm.
pub const WALL_CENTRE_MM: f64 = 185.0;

/// The levels built from blocks kept well round from the wall (see [`HighLevelReserve`]).
const RESERVED_FROM_LEVEL: u8 = 4;
/// How far round from the wall a kept block stands, degrees.
const RESERVE_APART_DEG: f64 = 30.0;

/// Task 5.
#[derive(Debug, Default)]
pub struct Pyramid {
    goal: Option<Structure>,
}

/// The slots of the wall along direction `theta` from the base, in build order.
pub fn pyramid_slots(theta: f64, centre_mm: f64) -> Vec<Slot> {
    let u = (theta.cos(), theta.sin());
    let mut slots: Vec<Slot> = Vec::new();
    // Index of each (level, position) in `slots`, to name the supports.
    let mut index = vec![Vec::new(); LEVELS];
    for level in 0..LEVELS {
        let n = LEVELS - level;
        // Outer end first.
        for i in (0..n).rev() {
            let along = centre_mm + (i as f64 - (n as f64 - 1.0) / 2.0) * SPACING_MM;
            let supports = if level == 0 {
                Vec::new()
            } else {
                vec![index[level - 1][i], index[level - 1][i + 1]]
            };
            // Steep first, in 5-degree steps down to where the hand would lie nearly level
            // (the pitch search after these tries the shallowest first).
            let steepest = match level {
                0..=2 => 90,
                3 => 80,
                _ => 70,
            };
            let pitches: Vec<i32> = std::iter::once(steepest)
                .chain((20..=70).rev().step_by(5).filter(|&p| p < steepest))
                .collect();
            slots.push(Slot {
                x_mm: u.0 * along,
                y_mm: u.1 * along,
                level: (level + 1) as u8,
                color: None,
                yaw_rad: Some(theta),
                yaw_must_match: true,
                pitches_deg: pitches,
                supports,
            });
            let k = slots.len() - 1;
            if index[level].len() <= i {
                index[level].resize(n, 0);
            }
            index[level][i] = k;
        }
    }
    slots
}

/// How far either side of the wall's line a block is in its way, mm: the open fingers, 34 mm
/// either side of the tool, come down to the board beside a bottom-row block, and a block
/// turned any way reaches up to its half diagonal towards them.
const STRIP_HALF_WIDTH_MM: f64 = 34.0 + 3.0 + BLOCK_MM * 0.71;
/// How near a slot the palm sweeps, mm: 43 mm either side of the tool, 6 mm thick, past half
/// a block, and a margin.
const PALM_SWEEP_MM: f64 = 43.0 + 6.0 + BLOCK_MM / 2.0 + 4.0;
/// Bottom-row slots this far out or farther are reached tilted, mm (the arm points straight
/// down to about 210 mm at the board).
const TILTED_BOTTOM_FROM_MM: f64 = 225.0;

/// Stacks nearer the base than this, mm, may be out of the arm's reach.
const NEAR_BASE_MM: f64 = 110.0;
/// What such a stack in a wall's strip counts for when the wall's direction is chosen, in
/// blocks to move out of it.
const UNREACHABLE_COST: u32 = 50;

/// The wall along direction `theta` from the base: its slots, its gaps, and the strip kept
/// clear around it.
fn wall_structure(theta: f64) -> Structure {
    let mut s = Structure::new(pyramid_slots(theta, WALL_CENTRE_MM), 6.0);
    s.min_gap_mm = Some(SPACING_MM - BLOCK_MM);
    s.upper_max_shift_mm = UPPER_MAX_SHIFT_MM;
    s.bottom_tol_mm = Some(BOTTOM_TOL_MM);
    s.bottom_max_gap_mm = Some(BOTTOM_MAX_GAP_MM);
    // Keep parked blocks off the whole strip, not only the slots. Nothing lies beyond the
    // outer end that the hand, reaching out from the base, could meet.
    let u = (theta.cos(), theta.sin());
    let mut r = 60.0;
    while r <= WALL_CENTRE_MM + 100.0 {
        s.keep_out.push((u.0 * r, u.1 * r, STRIP_HALF_WIDTH_MM));
        r += 20.0;
    }
    // The palm across the wall (43 mm either side of the tool, 6 mm thick) must pass a
    // stack's side: a stack's top block this near the strip is moved too.
    s.stacks_keep_out_mm = PALM_SWEEP_MM;
    // Far out the hand puts the bottom row's blocks down tilted, its palm low: a single
    // block beside those slots is in its way too.
    let mut far_out = WALL_CENTRE_MM + 2.5 * SPACING_MM;
    while far_out >= TILTED_BOTTOM_FROM_MM {
        s.keep_out
            .push((u.0 * far_out, u.1 * far_out, PALM_SWEEP_MM));
        far_out -= SPACING_MM;
    }
    s.keep_unseen = true;
    s.reserve = Some(HighLevelReserve {
        from_level: RESERVED_FROM_LEVEL,
        azimuth_rad: theta,
        min_apart_rad: RESERVE_APART_DEG.to_radians(),
    });
    s
}

impl TaskLogic for Pyramid {
    fn task(&self) -> TaskId {
        TaskId::Pyramid
    }

    fn next_move(&mut self, p: &Percept) -> Result<Option<Move>, TaskError> {
        if self.goal.is_none() {
            if p.blocks.len() < 2 {
                return Err(TaskError::NoBlocks(
                    ": task 5 needs at least 21 blocks".into(),
                ));
            }
            // Of 24 directions, the wall strip with the fewest blocks to move out of it.
            let best = (0..24)
                .map(|k| f64::from(k) * std::f64::consts::PI / 12.0)
                .min_by_key(|&th| {
                    let wall = wall_structure(th);
                    p.blocks
                        .iter()
                        .filter(|b| wall.in_way(b))
                        .map(|b| {
                            // A stack beside the base may be out of the arm's reach (too high
                            // to point down at, too near to reach at a slant).
                            if b.level >= 2 && b.x_mm.hypot(b.y_mm) < NEAR_BASE_MM {
                                UNREACHABLE_COST
                            } else {
                                1
                            }
                        })
                        .sum::<u32>()
                })
                .unwrap_or(0.0);
            let s = wall_structure(best);
            self.goal = Some(s);
        }
        self.goal.as_mut().map_or(Ok(None), |g| g.next_move(p))
    }

    fn structure(&self) -> Option<&Structure> {
        self.goal.as_ref()
    }

    fn structure_mut(&mut self) -> Option<&mut Structure> {
        self.goal.as_mut()
    }

    fn progress(&self) -> (usize, usize) {
        self.goal.as_ref().map_or((0, 21), Structure::progress)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::SeenBlock;
    use armlab_vision::BlockColour;

    fn seen(color: BlockColour, x: f64, y: f64, level: u8) -> SeenBlock {
        SeenBlock::exact(color, x, y, level, 0.0)
    }

    #[test]
    fn the_wall_avoids_a_stack_beside_the_base_over_more_single_blocks_elsewhere() {
        // A two-block stack 76 mm out along +x (the arm cannot pick its top up there), and
        // two single blocks in every other direction's strip.
        let mut blocks = vec![
            seen(BlockColour::Red, 76.0, 0.0, 1),
            seen(BlockColour::Pink, 76.0, 0.0, 2),
        ];
        for k in 1..24 {
            let th = f64::from(k) * std::f64::consts::PI / 12.0;
            for r in [210.0, 260.0] {
                blocks.push(seen(BlockColour::Blue, r * th.cos(), r * th.sin(), 1));
            }
        }
        let p = Percept {
            time_s: 0.0,
            blocks,
        };
        let mut task = Pyramid::default();
        let mv = task.next_move(&p).unwrap().unwrap();
        let wall = task.structure().unwrap();
        let dir = wall.slots[0].y_mm.atan2(wall.slots[0].x_mm).to_degrees();
        assert!(dir.abs() > 1.0, "wall at {dir} deg, over the stack: {mv:?}");
        assert!(!wall.in_way(&p.blocks[1]));
        assert_ne!(mv.pick.color, BlockColour::Pink, "{mv:?}");
    }

    #[test]
    fn a_single_block_is_in_the_walls_way_where_the_open_fingers_come_down_beside_it() {
        let wall = wall_structure(0.0);
        // Beside the line, where the open fingers come down next to a bottom-row block.
        assert!(wall.in_way(&seen(BlockColour::Blue, 150.0, 55.0, 1)));
        assert!(!wall.in_way(&seen(BlockColour::Blue, 150.0, 66.0, 1)));
        // As far beside the outer slots, where the palm sweeps low as the hand tilts.
        assert!(wall.in_way(&seen(BlockColour::Blue, 285.0, 68.0, 1)));
        assert!(wall.in_way(&seen(BlockColour::Blue, 245.0, -68.0, 1)));
    }

    #[test]
    fn low_levels_take_blocks_near_the_walls_direction_and_keep_those_round_from_it_for_the_top() {
        // A wall along +x. The blue block stands 26 deg round from it, the red one 32 deg
        // round, nearer the bottom row's first slot (285 mm out).
        let blue = seen(BlockColour::Blue, 136.0, 67.0, 1);
        let red = seen(BlockColour::Red, 229.0, 143.0, 1);
        let mut task = Pyramid {
            goal: Some(wall_structure(0.0)),
        };
        let first = task
            .next_move(&Percept {
                time_s: 0.0,
                blocks: vec![blue, red],
            })
            .unwrap()
            .unwrap();
        assert_eq!(first.pick.color, BlockColour::Blue, "{first:?}");
        // With the three lowest levels built, the fourth's first slot (225 mm out) takes
        // the red block, though the blue one is nearer.
        let slots = pyramid_slots(0.0, WALL_CENTRE_MM);
        let mut blocks: Vec<SeenBlock> = slots
            .iter()
            .filter(|s| s.level <= 3)
            .map(|s| seen(BlockColour::Black, s.x_mm, s.y_mm, s.level))
            .collect();
        blocks.extend([blue, red]);
        let mut task = Pyramid {
            goal: Some(wall_structure(0.0)),
        };
        let high = task
            .next_move(&Percept {
                time_s: 0.0,
                blocks,
            })
            .unwrap()
            .unwrap();
        assert!((high.place.x_mm - 225.0).abs() < 1.0, "{high:?}");
        assert_eq!(high.pick.color, BlockColour::Red, "{high:?}");
    }
}
