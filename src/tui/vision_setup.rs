//! The console's perception settings: the camera calibration and the colour thresholds in
//! use, the copy of the thresholds as saved, and the directory both are saved to. A file that
//! fails to load is kept as its error message, so the screens can say what is wrong while the
//! rest of the console works.

use super::msg::FileError;
use crate::vision::calibration::CAMERA_FILE;
use crate::vision::colors::COLORS_FILE;
use crate::vision::{BoardRegion, CameraCalibration, ColorsConfig};
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// Why the console has no camera calibration or no colour thresholds to use.
#[derive(Debug, Clone, thiserror::Error)]
#[non_exhaustive]
pub enum SetupError {
    /// No `camera.toml` was loaded (and none made with the wizard).
    #[error("no camera calibration loaded")]
    NoCalibration,
    /// No `colors.toml` was loaded.
    #[error("no colour thresholds loaded")]
    NoThresholds,
    /// The file is there but could not be used.
    #[error(transparent)]
    File(FileError),
}

/// Calibration and thresholds.
#[derive(Debug, Clone)]
pub struct VisionSetup {
    /// The calibration directory (`camera.toml` and `colors.toml` are saved here).
    pub dir: PathBuf,
    /// The camera calibration in use.
    pub calib: Option<Arc<CameraCalibration>>,
    /// Why `camera.toml` could not be used.
    pub calib_error: Option<SetupError>,
    /// The thresholds in use (as being tuned).
    pub colors: Option<Arc<ColorsConfig>>,
    /// The thresholds as last loaded or saved.
    pub saved_colors: Option<Arc<ColorsConfig>>,
    /// Why `colors.toml` could not be used.
    pub colors_error: Option<SetupError>,
    /// Changes whenever the calibration or the thresholds in use change.
    pub revision: u64,
}

impl VisionSetup {
    /// Nothing loaded; saves go to `dir`.
    pub fn empty(dir: PathBuf) -> Self {
        VisionSetup {
            dir,
            calib: None,
            calib_error: Some(SetupError::NoCalibration),
            colors: None,
            saved_colors: None,
            colors_error: Some(SetupError::NoThresholds),
            revision: 0,
        }
    }

    /// Loads `camera.toml` and `colors.toml` from `dir`.
    pub fn load(dir: &Path) -> Self {
        let mut v = Self::empty(dir.to_path_buf());
        match CameraCalibration::load_from_dir(dir) {
            Ok(c) => {
                v.calib = Some(Arc::new(c));
                v.calib_error = None;
            }
            Err(e) => v.calib_error = Some(SetupError::File(Arc::new(e))),
        }
        match ColorsConfig::load_from_dir(dir) {
            Ok(c) => {
                let c = Arc::new(c);
                v.saved_colors = Some(c.clone());
                v.colors = Some(c);
                v.colors_error = None;
            }
            Err(e) => v.colors_error = Some(SetupError::File(Arc::new(e))),
        }
        v
    }

    /// Both given; saves go to `dir`.
    pub fn with(dir: PathBuf, calib: CameraCalibration, colors: ColorsConfig) -> Self {
        let colors = Arc::new(colors);
        VisionSetup {
            dir,
            calib: Some(Arc::new(calib)),
            calib_error: None,
            saved_colors: Some(colors.clone()),
            colors: Some(colors),
            colors_error: None,
            revision: 1,
        }
    }

    /// Where `camera.toml` is saved.
    pub fn camera_path(&self) -> PathBuf {
        self.dir.join(CAMERA_FILE)
    }

    /// Where `colors.toml` is saved.
    pub fn colors_path(&self) -> PathBuf {
        self.dir.join(COLORS_FILE)
    }

    /// The board's corners (world mm) from the thresholds' board size, or ARM.md's board.
    pub fn board_corners_mm(&self) -> [[f64; 3]; 4] {
        match &self.colors {
            Some(c) => BoardRegion::from_params(&c.board).corners_mm(),
            None => {
                let (x, y) = (304.0, 301.5);
                [[-x, y, 0.0], [x, y, 0.0], [x, -y, 0.0], [-x, -y, 0.0]]
            }
        }
    }

    /// Whether the thresholds in use differ from the saved ones.
    pub fn colors_unsaved(&self) -> bool {
        match (&self.colors, &self.saved_colors) {
            (Some(a), Some(b)) => a != b,
            _ => false,
        }
    }

    /// Takes a new calibration into use.
    pub fn set_calibration(&mut self, c: CameraCalibration) {
        self.calib = Some(Arc::new(c));
        self.calib_error = None;
        self.revision += 1;
    }
}
