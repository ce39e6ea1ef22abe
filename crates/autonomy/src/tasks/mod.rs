//! The five competition tasks as goal logic: from what the camera sees now, the next block to
//! move and where it goes, until the goal is reached. Re-planning after every placement keeps
//! the tasks robust: a block that slipped or fell is simply seen where it is and moved again.

mod line_up;
mod pick_place;
mod pick_stack;
mod pyramid;
pub mod slots;
mod stack_high;

use super::scene::{BLOCK_MM, Percept, SeenBlock, free_spot};
use armlab_core::TaskId;
use armlab_vision::BlockColour;
use serde::Serialize;

pub use line_up::LineUp;
pub use pick_place::PickPlace;
pub use pick_stack::PickStack;
pub use pyramid::Pyramid;
pub use stack_high::StackHigh;

/// Where a block is to be put.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PlaceTarget {
    /// Centre x, mm.
    pub x_mm: f64,
    /// Centre y, mm.
    pub y_mm: f64,
    /// Top of what it will stand on (0 = the board), mm.
    pub support_z_mm: f64,
    /// Wanted yaw of its faces, radians (None: whatever it has).
    pub yaw_rad: Option<f64>,
    /// The yaw is needed (a line, a pyramid row: a turned block would not fit beside its
    /// neighbours), not merely preferred (a stack): a way that cannot give it is no way.
    pub yaw_must_match: bool,
    /// Pitches to try first, degrees (then the whole pitch search).
    pub pitches_deg: Vec<i32>,
}

/// One pick and place.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Move {
    /// The block to pick up, as last seen.
    pub pick: SeenBlock,
    /// Where it goes.
    pub place: PlaceTarget,
    /// What this move is for, for the log ("red to its mirror position").
    pub purpose: String,
}

/// Why a task cannot go on.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum TaskError {
    /// The camera shows none of the blocks the task needs.
    #[error("no blocks found on the board{0}")]
    NoBlocks(String),
    /// A block the task needs is not seen.
    #[error("the {0:?} block is not seen on the board")]
    Missing(BlockColour),
    /// No block seen is left for a slot that takes any colour (slot number, slots in all).
    #[error("no block left to put in slot {0} of {1}")]
    NoneLeft(usize, usize),
    /// No free place on the board for a block.
    #[error("no free spot on the board to put the {0:?} block down")]
    NoRoom(BlockColour),
    /// The board has no room for task 3's line of eight (its blocks or the arm's reach
    /// leave no straight run of slots free).
    #[error("no room for the line on the board")]
    NoRoomForLine,
}

/// A task's goal logic.
pub trait TaskLogic: Send + std::fmt::Debug {
    /// Which task.
    fn task(&self) -> TaskId;

    /// The next move towards the goal given the latest look at the board, or `None` when the
    /// goal is reached.
    fn next_move(&mut self, percept: &Percept) -> Result<Option<Move>, TaskError>;

    /// The goal structure, once the task has laid it out (tasks built on
    /// [`slots::Structure`]); the defaults below ask it.
    fn structure(&self) -> Option<&slots::Structure> {
        None
    }

    /// The goal structure, to change (see [`TaskLogic::structure`]).
    fn structure_mut(&mut self) -> Option<&mut slots::Structure> {
        None
    }

    /// The runner found no way to make move `mv`: whether the goal can do without it (its
    /// block stands in the goal's way but off its footprint; see
    /// [`slots::Structure::leave_where_it_is`]). The runner then asks for the next move again.
    fn leave_where_it_is(&mut self, mv: &Move) -> bool {
        self.structure_mut()
            .is_some_and(|g| g.leave_where_it_is(&mv.pick))
    }

    /// Other moves that would serve the last [`TaskLogic::next_move`]'s step as well (another
    /// block of a colour the step does not care about), best first: the runner tries them
    /// when every way to the first block is blocked.
    fn alternatives(&self) -> Vec<Move> {
        self.structure()
            .map_or_else(Vec::new, |g| g.alternatives().to_vec())
    }

    /// The colours of the blocks the goal needs, as far as it knows them yet (those its
    /// structure's slots ask for): the runner looks for one it does not see before it
    /// plans, as the ways it plans must go round it.
    fn colors_needed(&self) -> Vec<BlockColour> {
        self.structure()
            .map_or_else(Vec::new, |g| g.colors().collect())
    }

    /// Blocks in place and blocks in all, for the progress display.
    fn progress(&self) -> (usize, usize);

    /// Whether block `b` is the goal's own business: part of it, or in its way (the goal
    /// moves it itself). The runner leaves such a block alone when it clears a way.
    fn in_goals_way(&self, b: &SeenBlock) -> bool {
        self.structure().is_some_and(|g| g.in_way(b))
    }

    /// Whether a block put down at this point would be in the way of the goal.
    fn reserved(&self, x_mm: f64, y_mm: f64) -> bool {
        self.structure().is_some_and(|g| g.reserved(x_mm, y_mm))
    }
}

/// The goal logic of a task.
pub fn logic_for(task: TaskId) -> Option<Box<dyn TaskLogic>> {
    Some(match task {
        TaskId::PickPlace => Box::new(PickPlace::default()),
        TaskId::PickStack => Box::new(PickStack::default()),
        TaskId::LineUp => Box::new(LineUp::default()),
        TaskId::StackHigh => Box::new(StackHigh::default()),
        TaskId::Pyramid => Box::new(Pyramid::default()),
        TaskId::Teach => return None,
    })
}

/// The radius band where blocks are put down out of the way (reachable pointing down).
pub const PARK_BAND_MM: (f64, f64) = (105.0, 185.0);

/// A free spot to put a block out of the way, near `near`, avoiding `reserved` points and
/// the area `keep_out` says.
pub fn park_spot(
    percept: &Percept,
    color: BlockColour,
    near: (f64, f64),
    reserved: &[(f64, f64)],
    keep_out: impl Fn(f64, f64) -> bool,
) -> Result<(f64, f64), TaskError> {
    free_spot(
        percept,
        near,
        PARK_BAND_MM,
        BLOCK_MM * 1.9,
        reserved,
        keep_out,
    )
    .ok_or(TaskError::NoRoom(color))
}

/// Pitches for putting a block down on a stack 150-170 mm from the base, by level: as steep
/// as the arm reaches there (pointing down low, level at the top; see the reach table in
/// `tests/autonomy_motion.rs`), so the hand stays above the stack.
pub fn pitches_for_level(level: u32) -> Vec<i32> {
    match level {
        0 | 1 => vec![90, 85, 80],
        2 => vec![80, 75, 70],
        3 => vec![70, 65, 60],
        4 => vec![55, 50, 45],
        5 => vec![40, 35, 30],
        6 => vec![25, 20, 15],
        7 => vec![15, 10, 5],
        _ => vec![0],
    }
}

/// Whether a block seen is at a point (within `tol_mm` horizontally) on level `level`.
pub fn is_at(b: &SeenBlock, x_mm: f64, y_mm: f64, level: u8, tol_mm: f64) -> bool {
    b.distance_xy(x_mm, y_mm) <= tol_mm && b.level == level
}
