//! Task 1, pick 'n place: red, green and blue from the right half to their mirror positions
//! across the y axis (x -> -x, same y).

use super::slots::{Slot, Structure};
use super::{Move, TaskError, TaskLogic};
use crate::scene::Percept;
use armlab_core::TaskId;
use armlab_vision::BlockColour;

/// The colours task 1 moves, in pick-up order.
pub const COLOURS: [BlockColour; 3] = [BlockColour::Red, BlockColour::Green, BlockColour::Blue];

/// Task 1.
#[derive(Debug, Default)]
pub struct PickPlace {
    goal: Option<Structure>,
}

impl TaskLogic for PickPlace {
    fn task(&self) -> TaskId {
        TaskId::PickPlace
    }

    fn next_move(&mut self, p: &Percept) -> Result<Option<Move>, TaskError> {
        if self.goal.is_none() {
            if p.blocks.is_empty() {
                return Err(TaskError::NoBlocks(
                    ": task 1 needs red, green and blue".into(),
                ));
            }
            // The targets are fixed by where the blocks stand at the first look.
            let mut slots = Vec::new();
            for c in COLOURS {
                let b = p.find(c).ok_or(TaskError::Missing(c))?;
                slots.push(Slot {
                    x_mm: -b.x_mm,
                    y_mm: b.y_mm,
                    level: 1,
                    color: Some(c),
                    yaw_rad: Some(-b.yaw_rad),
                    yaw_must_match: false,
                    pitches_deg: vec![90, 0],
                    supports: Vec::new(),
                });
            }
            let mut s = Structure::new(slots, 6.0);
            s.any_order = true;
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
        self.goal.as_ref().map_or((0, 3), Structure::progress)
    }
}
