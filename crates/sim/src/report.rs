//! The report every task run ends with (TASKS.md, "What every run reports"): task, seed,
//! success, score, simulated and wall seconds, every block's final ground-truth pose, grasp
//! attempts and retries, clamped commands, collisions and the reason for any abort. The
//! referee fills what it judges from ground truth; the counts only the autonomy layer knows
//! come in as [`RunFacts`]. Text for people, JSON on request.

use super::block::{BlockColour, BlockState};
use super::holes::HolePass;
use super::physics::CollisionCounts;
use super::task::TaskId;
use serde::Serialize;
use std::fmt;

/// One block's final pose as people read it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct BlockPose {
    /// Colour.
    pub colour: BlockColour,
    /// Centre x, mm.
    pub x_mm: f64,
    /// Centre y, mm.
    pub y_mm: f64,
    /// Centre z, mm.
    pub z_mm: f64,
    /// Yaw, degrees, in [-45, 45) (a cube repeats every quarter turn).
    pub yaw_deg: f64,
    /// Tilt from upright, degrees.
    pub tilt_deg: f64,
}

impl From<&BlockState> for BlockPose {
    fn from(b: &BlockState) -> Self {
        let r = |v: f64| (v * 100.0).round() / 100.0;
        let c = b.centre();
        BlockPose {
            colour: b.colour,
            x_mm: r(c.x),
            y_mm: r(c.y),
            z_mm: r(c.z),
            yaw_deg: r(b.yaw_rad().to_degrees()),
            tilt_deg: r(b.tilt_rad().to_degrees()),
        }
    }
}

/// What the autonomy layer knows about a run and the referee cannot see.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct RunFacts {
    /// Simulated seconds the run took.
    pub sim_s: f64,
    /// Wall-clock seconds the run took.
    pub wall_s: f64,
    /// Grasps tried.
    pub grasp_attempts: u32,
    /// Grasps tried again after a failed one.
    pub grasp_retries: u32,
    /// Commands clamped into the joint limits.
    pub clamped_commands: u32,
    /// Why the run stopped early, if it did.
    pub abort_reason: Option<String>,
}

/// The end-of-run report.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RunReport {
    /// The task.
    pub task: TaskId,
    /// The layout's seed.
    pub seed: Option<u64>,
    /// Whether the task's success rule holds.
    pub success: bool,
    /// Points scored.
    pub score: u32,
    /// Points available.
    pub max_score: u32,
    /// Pyramid levels complete (task 5 only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub levels: Option<u32>,
    /// Simulated seconds.
    pub sim_s: f64,
    /// Wall seconds.
    pub wall_s: f64,
    /// Every block's final ground-truth pose.
    pub blocks: Vec<BlockPose>,
    /// Grasps tried.
    pub grasp_attempts: u32,
    /// Grasps retried.
    pub grasp_retries: u32,
    /// Commands clamped into the limits.
    pub clamped_commands: u32,
    /// Collisions of the arm with blocks and with the board.
    pub collisions: CollisionCounts,
    /// Why the run stopped early, if it did.
    pub abort_reason: Option<String>,
    /// Teach and repeat: one entry per pass of the tip over a hole.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub hole_passes: Vec<HolePass>,
    /// What the referee found, one line each (why it failed, what scored).
    pub findings: Vec<String>,
}

impl RunReport {
    /// The report as pretty JSON.
    pub fn to_json(&self) -> String {
        // Plain data with finite numbers always serialises.
        serde_json::to_string_pretty(self).unwrap_or_else(|e| format!("{{\"error\": \"{e}\"}}"))
    }
}

impl fmt::Display for RunReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "{} (seed {}): {}, score {} of {}",
            self.task,
            self.seed.map_or("-".into(), |s| s.to_string()),
            if self.success { "SUCCESS" } else { "not done" },
            self.score,
            self.max_score
        )?;
        if let Some(l) = self.levels {
            writeln!(f, "  pyramid levels complete: {l}")?;
        }
        writeln!(
            f,
            "  time {:.1} s simulated, {:.1} s wall; grasps {} ({} retries); clamped commands {}; collisions {} with blocks, {} with the board",
            self.sim_s,
            self.wall_s,
            self.grasp_attempts,
            self.grasp_retries,
            self.clamped_commands,
            self.collisions.with_blocks,
            self.collisions.with_board
        )?;
        if let Some(r) = &self.abort_reason {
            writeln!(f, "  aborted: {r}")?;
        }
        for line in &self.findings {
            writeln!(f, "  - {line}")?;
        }
        for p in &self.hole_passes {
            writeln!(
                f,
                "  hole {}: deepest {:.1} mm at {:.2} s, {:.1} mm from the centre{}",
                p.hole + 1,
                p.deepest_z_mm,
                p.deepest_s,
                p.distance_to_centre_mm,
                if p.rim_touched {
                    ", touched the rim"
                } else {
                    ""
                }
            )?;
        }
        writeln!(f, "  final blocks (x, y, z mm; yaw, tilt deg):")?;
        for b in &self.blocks {
            writeln!(
                f,
                "    {:<7} {:>7.1} {:>7.1} {:>6.1}  {:>6.1} {:>5.1}",
                b.colour, b.x_mm, b.y_mm, b.z_mm, b.yaw_deg, b.tilt_deg
            )?;
        }
        Ok(())
    }
}
