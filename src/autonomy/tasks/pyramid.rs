//! Task 5, pyramid builder: a wall of six levels (6, 5, 4, 3, 2, 1 blocks), each block
//! centred over the joint below. The wall runs radially, away from the base, so the fingers
//! always close across its front and back faces with the gripper unrolled, at whatever pitch
//! the height needs; each row is built from its outer end inwards so the hand, which trails
//! towards the base, never meets a block of its own row. The wall's strip is cleared first.

use super::slots::{Slot, Structure};
use super::{Move, TaskError, TaskLogic};
use crate::autonomy::scene::{BLOCK_MM, Percept};
use crate::sim::TaskId;

/// Levels built.
pub const LEVELS: usize = 6;
/// Centre-to-centre spacing in a row, mm (a 2 mm gap; 5 mm is allowed).
pub const SPACING_MM: f64 = BLOCK_MM + 2.0;
/// Distance of the wall's middle from the base axis, mm.
pub const WALL_CENTRE_MM: f64 = 185.0;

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
            // Of 24 directions, the wall strip with the fewest blocks in it.
            let best = (0..24)
                .map(|k| f64::from(k) * std::f64::consts::PI / 12.0)
                .min_by_key(|&th| {
                    let slots = pyramid_slots(th, WALL_CENTRE_MM);
                    p.blocks
                        .iter()
                        .filter(|b| {
                            slots
                                .iter()
                                .any(|s| b.distance_xy(s.x_mm, s.y_mm) < BLOCK_MM * 1.3)
                        })
                        .count()
                })
                .unwrap_or(0.0);
            let slots = pyramid_slots(best, WALL_CENTRE_MM);
            let mut s = Structure::new(slots, 6.0);
            s.min_gap_mm = Some(SPACING_MM - BLOCK_MM);
            // Keep parked blocks off the whole strip, not only the slots.
            let u = (best.cos(), best.sin());
            // Nothing lies beyond the outer end that the hand, reaching out from the base,
            // could meet.
            let mut r = 60.0;
            while r <= WALL_CENTRE_MM + 100.0 {
                s.keep_out.push((u.0 * r, u.1 * r, BLOCK_MM * 1.2));
                r += 20.0;
            }
            // The palm across the wall (43 mm either side of the tool, 6 mm thick) must
            // pass a stack's side: a stack's top block this near the strip is moved too.
            s.stacks_keep_out_mm = 43.0 + 6.0 + BLOCK_MM / 2.0 + 4.0;
            self.goal = Some(s);
        }
        self.goal.as_mut().map_or(Ok(None), |g| g.next_move(p))
    }

    fn structure(&self) -> Option<&Structure> {
        self.goal.as_ref()
    }

    fn progress(&self) -> (usize, usize) {
        self.goal.as_ref().map_or((0, 21), Structure::progress)
    }
}
