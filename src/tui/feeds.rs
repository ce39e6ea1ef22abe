//! What the console hears from outside its screens: the arm's telemetry, the simulated world,
//! the camera and its previews, and the terminal (its size, how it draws pictures). The app
//! keeps these up to date from its messages; every screen reads them, none changes them.

use super::camera::CameraFeed;
use super::ctx::{Ctx, Driving};
use super::graphics::{Graphics, GraphicsMode};
use super::preview::{Detected, PreviewSet};
use crate::arm::ArmTelemetry;
use crate::kinematics::{Joint, Kinematics};
use crate::sim::SimSnapshot;
use crate::vision::Frame;
use ratatui::layout::Rect;
use std::sync::Arc;

/// The latest of everything the screens read.
#[derive(Debug, Clone)]
pub struct Feeds {
    /// Kinematics for the Cartesian jog, the pose and the plots.
    pub kinematics: Kinematics,
    /// Latest telemetry, once the control loop has reported.
    pub telemetry: Option<ArmTelemetry>,
    /// The fastest arm joint between the last two telemetry readings, rad/s (the servos'
    /// own speed registers read zero between the small steps of a streamed path).
    pub motion_rad_s: f64,
    /// The simulated world as last seen (simulator mode only; drives the board map).
    pub sim: Option<SimSnapshot>,
    /// The camera's latest frame and state.
    pub camera: Option<CameraFeed>,
    /// The latest pictures from the preview worker.
    pub preview: Option<Arc<PreviewSet>>,
    /// The terminal's area (for mouse clicks and picture sizes).
    pub area: Rect,
    /// How pictures are drawn.
    pub graphics: Graphics,
}

impl Feeds {
    /// Nothing heard yet: an 80 x 24 terminal with half-block pictures.
    pub fn new(kinematics: Kinematics) -> Self {
        Feeds {
            kinematics,
            telemetry: None,
            motion_rad_s: 0.0,
            sim: None,
            camera: None,
            preview: None,
            area: Rect::new(0, 0, 80, 24),
            graphics: Graphics::fixed(GraphicsMode::Halfblocks),
        }
    }

    /// What a screen's update reads, with who drives the arm now.
    pub fn ctx(&self, driving: Driving) -> Ctx<'_> {
        Ctx {
            feeds: self,
            driving,
        }
    }

    /// Takes new telemetry, and how fast the arm moved since the last.
    pub fn on_telemetry(&mut self, t: ArmTelemetry) {
        if let Some(prev) = &self.telemetry {
            let dt = t.time_s - prev.time_s;
            if dt > 0.0 {
                let (a, b) = (prev.present_rad(), t.present_rad());
                self.motion_rad_s = Joint::ARM
                    .iter()
                    .chain(std::iter::once(&Joint::Roll))
                    .map(|j| (b[j.index()] - a[j.index()]).abs() / dt)
                    .fold(0.0, f64::max);
            }
        }
        self.telemetry = Some(t);
    }

    /// The control loop's clock, seconds (0 before the first telemetry).
    pub fn now_s(&self) -> f64 {
        self.telemetry.as_ref().map_or(0.0, |t| t.time_s)
    }

    /// The camera's latest frame.
    pub fn frame(&self) -> Option<&Arc<Frame>> {
        self.camera.as_ref()?.frame.as_ref()
    }

    /// The camera frame's size (640 x 480 until a frame arrives).
    pub fn frame_size(&self) -> (u32, u32) {
        self.frame().map_or((640, 480), |f| (f.width, f.height))
    }

    /// The most picture pixels a frame is shown with: the frame's own size, three quarters of
    /// it for sixel (the slowest encoding: this keeps its previews above 10 a second).
    pub fn picture_px(&self) -> (u32, u32) {
        let (w, h) = self.frame_size();
        match self.graphics.mode {
            GraphicsMode::Sixel => (w * 3 / 4, h * 3 / 4),
            _ => (w, h),
        }
    }

    /// The latest detections, when the latest preview has them.
    pub fn detected(&self) -> Option<&Detected> {
        self.preview.as_ref()?.detected.as_ref()?.as_ref().ok()
    }

    /// How many blocks the latest detection found.
    pub fn detection_count(&self) -> usize {
        self.detected().map_or(0, |d| d.blocks.len())
    }

    /// The camera's name, for the calibration's record.
    pub fn camera_source(&self) -> String {
        self.camera
            .as_ref()
            .map_or_else(|| "the camera".to_string(), |c| c.source.clone())
    }
}
