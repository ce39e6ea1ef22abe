//! Task 2, pick 'n stack: red, green and blue into one three-high stack on the left half.

use super::slots::{Slot, Structure};
use super::{Move, TaskError, TaskLogic, pitches_for_level};
use crate::scene::{BLOCK_MM, Percept, free_spot};
use armlab_core::TaskId;
use armlab_vision::BlockColour;

/// Task 2's stack, bottom first.
pub const ORDER: [BlockColour; 3] = [BlockColour::Red, BlockColour::Green, BlockColour::Blue];

/// Task 2.
#[derive(Debug, Default)]
pub struct PickStack {
    goal: Option<Structure>,
}

/// Slots of a stack of `colours` (bottom first) at one point.
pub fn stack_slots(x_mm: f64, y_mm: f64, colours: &[BlockColour]) -> Vec<Slot> {
    colours
        .iter()
        .enumerate()
        .map(|(i, &c)| Slot {
            x_mm,
            y_mm,
            level: (i + 1) as u8,
            color: Some(c),
            yaw_rad: Some(0.0),
            yaw_must_match: false,
            pitches_deg: pitches_for_level((i + 1) as u32),
            supports: if i == 0 { Vec::new() } else { vec![i - 1] },
        })
        .collect()
}

impl TaskLogic for PickStack {
    fn task(&self) -> TaskId {
        TaskId::PickStack
    }

    fn next_move(&mut self, p: &Percept) -> Result<Option<Move>, TaskError> {
        if self.goal.is_none() {
            if p.blocks.is_empty() {
                return Err(TaskError::NoBlocks(
                    ": task 2 needs red, green and blue".into(),
                ));
            }
            for c in ORDER {
                p.find(c).ok_or(TaskError::Missing(c))?;
            }
            // On the left half, near enough for the arm to stack pointing straight down.
            let spot = free_spot(
                p,
                (-125.0, 0.0),
                (110.0, 140.0),
                BLOCK_MM * 2.0,
                &[],
                |x, _| x > -60.0,
            )
            .ok_or(TaskError::NoRoom(BlockColour::Red))?;
            self.goal = Some(Structure::new(stack_slots(spot.0, spot.1, &ORDER), 6.0));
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
        self.goal.as_ref().map_or((0, 3), Structure::progress)
    }
}
