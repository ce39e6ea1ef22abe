//! Task 4, stack 'em high: all eight colours in one stack, black at the bottom, pink on top,
//! unstacking whatever hides the colour needed next.

use super::pick_stack::stack_slots;
use super::slots::Structure;
use super::{Move, TaskError, TaskLogic};
use crate::scene::{BLOCK_MM, Percept, free_spots};
use crate::way::blocks_behind;
use armlab_core::TaskId;
use armlab_vision::BlockColour;

/// Task 4.
#[derive(Debug, Default)]
pub struct StackHigh {
    goal: Option<Structure>,
}

/// The board behind the stack at `spot`, seen from the base, as kept-out circles (centre x,
/// y, radius, mm): the arm reaches a block there only over the stack, which soon stands too
/// tall for that. A block seen there is moved off while the stack is low; none is put
/// down there.
fn behind_the_stack(spot: (f64, f64)) -> Vec<(f64, f64, f64)> {
    let d = spot.0.hypot(spot.1);
    let (ux, uy) = (spot.0 / d, spot.1 / d);
    BEHIND_MM
        .iter()
        .map(|&r| (ux * (d + r), uy * (d + r), BEHIND_RADIUS_MM))
        .collect()
}

/// How far behind the stack the kept-out circles' centres are, mm, and their radius: they
/// cover the corridor the arm sweeps reaching past the stack (see `way::in_corridor`) out to
/// the board's reach.
const BEHIND_MM: [f64; 3] = [50.0, 90.0, 130.0];
const BEHIND_RADIUS_MM: f64 = 45.0;

impl TaskLogic for StackHigh {
    fn task(&self) -> TaskId {
        TaskId::StackHigh
    }

    fn next_move(&mut self, p: &Percept) -> Result<Option<Move>, TaskError> {
        if self.goal.is_none() {
            if p.blocks.is_empty() {
                return Err(TaskError::NoBlocks(
                    ": task 4 needs the eight colours".into(),
                ));
            }
            // 160 mm out the bottom levels take the tool steeply and the top ones level. Of
            // the free spots there, the one in the way of the fewest blocks (a block farther
            // out behind the stack is reached only over it), nearest straight ahead.
            let spots = free_spots(
                p,
                (0.0, 160.0),
                (150.0, 170.0),
                BLOCK_MM * 2.2,
                &[],
                |_, _| false,
            );
            let spot = spots
                .iter()
                .min_by_key(|&&s| blocks_behind(p, &[s]))
                .copied()
                .ok_or(TaskError::NoRoom(BlockColour::Black))?;
            let mut goal = Structure::new(stack_slots(spot.0, spot.1, &BlockColour::ALL), 6.0);
            goal.keep_out = behind_the_stack(spot);
            self.goal = Some(goal);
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
        self.goal.as_ref().map_or((0, 8), Structure::progress)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::SeenBlock;

    #[test]
    fn nothing_is_put_down_behind_the_stack_and_a_block_there_moves_first() {
        // Seven colours spread around; the first look lays the stack out.
        let spread: Vec<SeenBlock> = BlockColour::ALL
            .iter()
            .filter(|&&c| c != BlockColour::Green)
            .enumerate()
            .map(|(i, &c)| {
                let a = -2.6 + 0.35 * i as f64;
                SeenBlock::exact(c, 210.0 * a.cos(), 210.0 * a.sin(), 1, 0.0)
            })
            .collect();
        let mut probe = StackHigh::default();
        probe
            .next_move(&Percept {
                time_s: 0.0,
                blocks: spread.clone(),
            })
            .unwrap();
        let s = probe.goal.as_ref().unwrap().slots[0].clone();
        let d = s.x_mm.hypot(s.y_mm);
        let behind = |r: f64| (s.x_mm * (d + r) / d, s.y_mm * (d + r) / d);
        assert!(probe.reserved(behind(90.0).0, behind(90.0).1));
        // Beside the stack, as far out, is free.
        let a = s.y_mm.atan2(s.x_mm) + 1.2;
        assert!(!probe.reserved((d + 90.0) * a.cos(), (d + 90.0) * a.sin()));

        // Green turns up there once the stack is laid out (knocked there, or out from
        // under a stack): it is moved off first.
        let (gx, gy) = behind(100.0);
        let mut blocks = spread;
        blocks.push(SeenBlock::exact(BlockColour::Green, gx, gy, 1, 0.0));
        let mv = probe
            .next_move(&Percept {
                time_s: 0.0,
                blocks,
            })
            .unwrap()
            .unwrap();
        assert_eq!(mv.pick.color, BlockColour::Green, "{mv:?}");
        assert!(mv.purpose.contains("out of the way"), "{}", mv.purpose);
    }
}
