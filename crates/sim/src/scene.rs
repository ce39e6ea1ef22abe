//! `scene.toml`: the ground truth beside a rendered frame (task, seed, every block's pose,
//! the holes, the arm's joint angles) with both cameras' poses and intrinsics, for
//! perception tests and for anyone who wants test frames with answers.

use super::camera::SimKinect;
use super::camera::pinhole::CameraRecord;
use super::holes::Hole;
use super::report::BlockPose;
use super::task::TaskId;
use super::world::SimWorld;
use serde::Serialize;

/// Both cameras.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Cameras {
    /// The RGB camera (`rgb.png`).
    pub rgb: CameraRecord,
    /// The depth camera (`depth16.png`).
    pub depth: CameraRecord,
    /// How to read `depth16.png`.
    pub depth_format: String,
}

/// Everything true about a rendered frame.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SceneRecord {
    /// The task whose layout this is.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub task: Option<TaskId>,
    /// The layout's seed.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub seed: Option<u64>,
    /// Simulated time of the frame, seconds.
    pub time_s: f64,
    /// Light scale the frame was taken with.
    pub exposure: f64,
    /// The arm's true joint angles, degrees (base, shoulder, elbow, wrist, roll, grip).
    pub joints_deg: [f64; 6],
    /// The cameras.
    pub camera: Cameras,
    /// Every block.
    pub blocks: Vec<BlockPose>,
    /// Target holes.
    pub holes: Vec<Hole>,
}

impl SceneRecord {
    /// The record of `world` as `kinect` sees it.
    pub fn of(world: &SimWorld, kinect: &SimKinect) -> Self {
        let layout = world.layout();
        SceneRecord {
            task: layout.task,
            seed: layout.seed,
            time_s: (world.time_s() * 1e6).round() / 1e6,
            exposure: kinect.exposure(),
            joints_deg: world
                .true_joint_rad()
                .map(|a| (a.to_degrees() * 100.0).round() / 100.0),
            camera: Cameras {
                rgb: kinect.rgb_camera().record(),
                depth: kinect.depth_camera().record(),
                depth_format: "16-bit PNG holding raw << 6; raw is the Kinect's 10-bit value, \
                               z_m = 0.1236 * tan(raw / 2842.5 + 1.1863); 0 = no reading"
                    .into(),
            },
            blocks: world.blocks().iter().map(BlockPose::from).collect(),
            holes: world.holes().to_vec(),
        }
    }

    /// As TOML text.
    pub fn to_toml(&self) -> String {
        toml::to_string(self).unwrap_or_else(|e| format!("# could not write the scene: {e}\n"))
    }
}
