//! Task 4, stack 'em high: all eight colours in one stack, black at the bottom, pink on top,
//! unstacking whatever hides the colour needed next.

use super::pick_stack::stack_slots;
use super::slots::Structure;
use super::{Move, TaskError, TaskLogic};
use crate::autonomy::scene::{BLOCK_MM, Percept, free_spots};
use crate::autonomy::way::blocks_behind;
use crate::sim::TaskId;
use crate::vision::BlockColor;

/// Task 4.
#[derive(Debug, Default)]
pub struct StackHigh {
    goal: Option<Structure>,
}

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
                .ok_or(TaskError::NoRoom(BlockColor::Black))?;
            self.goal = Some(Structure::new(
                stack_slots(spot.0, spot.1, &BlockColor::ALL),
                6.0,
            ));
        }
        self.goal.as_mut().map_or(Ok(None), |g| g.next_move(p))
    }

    fn structure(&self) -> Option<&Structure> {
        self.goal.as_ref()
    }

    fn progress(&self) -> (usize, usize) {
        self.goal.as_ref().map_or((0, 8), Structure::progress)
    }
}
