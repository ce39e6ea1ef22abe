//! What a screen wants drawn from the camera ([`PreviewSpec`]) and what comes back
//! ([`PreviewSet`]). The app computes the spec from its state and the screen layout; the
//! worker turns the latest frame and the spec into pictures and analysis results.

use super::encode::Picture;
use crate::vision::colors::DetectorParams;
use crate::vision::{CameraCalibration, ColorsConfig, Detection, HsvRange, VisionError};
use ratatui::layout::Rect;
use std::sync::Arc;

/// Which pane of a screen a picture is for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum PaneId {
    /// The screen's main picture.
    Main,
    /// A second picture beside it (the HSV screen's mask).
    Side,
    /// The magnified crop around the crosshair.
    Loupe,
}

/// What a pane shows.
#[derive(Debug, Clone, PartialEq)]
pub enum PaneKind {
    /// The colour frame.
    Rgb,
    /// The depth frame, contrast stretched around the board by `gain` grey levels per raw
    /// unit (the paper enhanced it 6 times).
    Depth {
        /// Grey levels per raw depth unit.
        gain: f64,
    },
    /// The colour frame with the detected blocks outlined in their colours.
    Overlay,
    /// The mask of the colour being tuned: white kept by the cleaning, grey removed by it.
    Mask,
    /// A magnified crop of the colour (or depth) frame centred on `centre`.
    Loupe {
        /// Of the depth frame (else the colour frame).
        depth: bool,
        /// Centre, frame pixels.
        centre: [f64; 2],
        /// Frame pixels across the crop.
        across_px: f64,
        /// Depth contrast, when of the depth frame.
        gain: f64,
    },
}

/// A mark to draw into the picture (pixel protocols only; text modes draw them as
/// characters over the picture, from the app's current state).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mark {
    /// Where, frame pixels.
    pub at_px: [f64; 2],
    /// Crosshair (else a small square).
    pub crosshair: bool,
}

/// One pane: its kind and the exact cells the picture fills.
#[derive(Debug, Clone, PartialEq)]
pub struct PaneSpec {
    /// Which pane.
    pub id: PaneId,
    /// The picture's cells on the screen.
    pub cells: Rect,
    /// What it shows.
    pub kind: PaneKind,
    /// Marks drawn into its pixels.
    pub marks: Vec<Mark>,
}

/// Detection on the frame (the vision screen).
#[derive(Debug, Clone)]
pub struct DetectSpec {
    /// Calibration.
    pub calib: Arc<CameraCalibration>,
    /// Thresholds, as being tuned.
    pub colors: Arc<ColorsConfig>,
    /// Changes with every new calibration or threshold change.
    pub revision: u64,
}

impl PartialEq for DetectSpec {
    fn eq(&self, other: &Self) -> bool {
        self.revision == other.revision
    }
}

/// The mask of one colour (the HSV screen).
#[derive(Debug, Clone, PartialEq)]
pub struct MaskSpec {
    /// The colour's ranges as being tuned.
    pub ranges: Vec<HsvRange>,
    /// Kernels for the cleaning.
    pub params: DetectorParams,
    /// Smallest blob counted, pixels.
    pub min_area_px: f64,
}

/// Colours the pictures use for marks, from the theme.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PreviewStyle {
    /// The crosshair.
    pub crosshair: [u8; 3],
    /// Points already taken.
    pub mark: [u8; 3],
    /// Depth pixels without a reading.
    pub no_depth: [u8; 3],
}

/// Everything a screen wants from the current frame.
#[derive(Debug, Clone, PartialEq)]
pub struct PreviewSpec {
    /// The panes.
    pub panes: Vec<PaneSpec>,
    /// Detect blocks (needed by an overlay pane and the detection table).
    pub detect: Option<DetectSpec>,
    /// Mask one colour.
    pub mask: Option<MaskSpec>,
    /// Mark colours.
    pub style: PreviewStyle,
}

/// Why a frame gave no detections or no mask.
#[derive(Debug, Clone, thiserror::Error)]
#[non_exhaustive]
pub enum PreviewError {
    /// The frame's buffers do not match its size.
    #[error(
        "the camera sent a {width}x{height} frame with {rgb_bytes} colour bytes and {depth_values} depth values; nothing to show"
    )]
    BadFrame {
        /// Frame width, pixels.
        width: u32,
        /// Frame height, pixels.
        height: u32,
        /// Colour bytes it carried (3 a pixel expected).
        rgb_bytes: usize,
        /// Depth values it carried (1 a pixel expected).
        depth_values: usize,
    },
    /// The detector cannot work with this calibration on frames of this size.
    #[error("cannot detect on {width}x{height} frames with this calibration: {source}")]
    Detector {
        /// Frame width, pixels.
        width: u32,
        /// Frame height, pixels.
        height: u32,
        /// What the detector said (shared, so a set can be cloned).
        source: Arc<VisionError>,
    },
    /// Detection failed on this frame.
    #[error("detection failed: {0}")]
    Detection(Arc<VisionError>),
    /// The colour's mask could not be made.
    #[error("cannot mask the colour: {0}")]
    Mask(Arc<VisionError>),
}

/// Detections on one frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Detected {
    /// The blocks.
    pub blocks: Vec<Detection>,
    /// Detection time, ms.
    pub ms: f64,
}

/// The HSV screen's numbers.
#[derive(Debug, Clone, PartialEq)]
pub struct MaskSummary {
    /// Blobs left after the cleaning.
    pub blobs: usize,
    /// Pixels inside the ranges before the cleaning.
    pub raw_px: usize,
    /// Pixels kept by the cleaning.
    pub kept_px: usize,
}

/// One pane's picture.
#[derive(Clone)]
pub struct PanePicture {
    /// Which pane.
    pub id: PaneId,
    /// The cells it was made for.
    pub cells: Rect,
    /// The picture.
    pub picture: Picture,
}

impl std::fmt::Debug for PanePicture {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("PanePicture")
            .field("id", &self.id)
            .field("cells", &self.cells)
            .field("picture", &self.picture.kind_name())
            .finish()
    }
}

/// What the worker made of one frame.
#[derive(Debug, Clone)]
pub struct PreviewSet {
    /// The spec it was made for.
    pub spec: Arc<PreviewSpec>,
    /// Camera frame number.
    pub frame_seq: u64,
    /// The pictures.
    pub panes: Vec<PanePicture>,
    /// Detections, or why there are none.
    pub detected: Option<Result<Detected, PreviewError>>,
    /// Mask numbers, or why there are none.
    pub mask: Option<Result<MaskSummary, PreviewError>>,
    /// Time to make the set, ms.
    pub work_ms: f64,
    /// Sets made per second lately.
    pub rate_hz: f64,
}

impl PreviewSet {
    /// The picture for a pane, if it was made for these cells.
    pub fn pane(&self, id: PaneId, cells: Rect) -> Option<&PanePicture> {
        self.panes.iter().find(|p| p.id == id && p.cells == cells)
    }
}
