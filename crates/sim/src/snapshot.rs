//! A copy of what the console's map shows of the simulated world (ground truth, marked as
//! such on screen), taken under the world's lock and drawn after it is released.

use super::block::BlockState;
use super::holes::Hole;
use super::physics::CollisionCounts;
use super::task::TaskId;
use super::world::SimWorld;

/// The world as the map draws it.
#[derive(Debug, Clone, PartialEq)]
pub struct SimSnapshot {
    /// Board extent along x, mm.
    pub board_width_mm: f64,
    /// Board extent along y, mm.
    pub board_depth_mm: f64,
    /// Block edge, mm.
    pub block_mm: f64,
    /// Every block's true pose.
    pub blocks: Vec<BlockState>,
    /// The block in the gripper, if any.
    pub held: Option<usize>,
    /// Target holes.
    pub holes: Vec<Hole>,
    /// True tool tip, mm.
    pub tip_mm: [f64; 3],
    /// The task of the loaded layout.
    pub task: Option<TaskId>,
    /// Its seed.
    pub seed: Option<u64>,
    /// Collisions since it was loaded.
    pub collisions: CollisionCounts,
    /// Simulated time, seconds.
    pub time_s: f64,
}

impl SimWorld {
    /// A snapshot for the console's map.
    pub fn snapshot(&self) -> SimSnapshot {
        let cfg = self.sim_config();
        let tip = self.true_tool_pose();
        SimSnapshot {
            board_width_mm: cfg.board.width_mm,
            board_depth_mm: cfg.board.depth_mm,
            block_mm: cfg.block.size_mm,
            blocks: self.blocks(),
            held: self.held_block(),
            holes: self.holes().to_vec(),
            tip_mm: [tip.x_mm, tip.y_mm, tip.z_mm],
            task: self.layout().task,
            seed: self.layout().seed,
            collisions: self.collisions(),
            time_s: self.time_s(),
        }
    }
}
