//! `calibration/colors.toml`: the eight block colours' HSV thresholds, the detector's tuning
//! and the board region it keeps.

use super::hsv::HsvRange;
use armlab_core::config::{ConfigError, load_toml};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::Path;

pub use armlab_core::BlockColour;

/// File name inside the calibration directory.
pub const COLORS_FILE: &str = "colors.toml";

/// One colour's thresholds: a pixel is this colour when it falls in any of the ranges.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ColorSpec {
    /// HSV boxes (OpenCV ranges: hue 0-179, saturation and value 0-255).
    pub ranges: Vec<HsvRange>,
}

/// The detector's tuning.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DetectorParams {
    /// Edge of a block, mm; also the height of one stack level.
    pub block_size_mm: f64,
    /// Highest stack level looked for.
    pub max_level: u8,
    /// Side of the square erosion kernel applied to each colour mask, pixels (paper).
    pub erode_px: u8,
    /// Side of the square closing kernel applied after the erosion, pixels (paper).
    pub close_px: u8,
    /// Smallest side of a block's top face that is accepted, mm.
    pub min_face_side_mm: f64,
    /// Largest side of a block's top face that is accepted, mm.
    pub max_face_side_mm: f64,
    /// Share of a top face's pixels its colour must hold to count as certain.
    pub min_color_fraction: f64,
    /// How far (pixels) colour may sit outside the depth's top face and still belong to it:
    /// what the depth-to-RGB affine cannot register at stack height.
    pub registration_slack_px: u8,
}

/// The part of the board where blocks are kept (the paper's position check).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BoardParams {
    /// Board size along world x and y, mm, centred on the arm base.
    pub size_mm: [f64; 2],
    /// A block's centre must lie at least this far inside the board edge, mm.
    pub margin_mm: f64,
    /// Anything closer to the base axis than this is the arm, mm.
    pub base_exclusion_radius_mm: f64,
}

/// The whole of `colors.toml`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ColorsConfig {
    /// Tuning.
    pub detector: DetectorParams,
    /// Region filter.
    pub board: BoardParams,
    /// Thresholds per colour; all eight must be present.
    pub colors: BTreeMap<BlockColour, ColorSpec>,
}

impl ColorsConfig {
    /// Reads and checks `colors.toml`.
    pub fn load(path: &Path) -> Result<ColorsConfig, ConfigError> {
        let c: ColorsConfig = load_toml(path)?;
        c.validate(path)?;
        Ok(c)
    }

    /// Reads `colors.toml` from a calibration directory.
    pub fn load_from_dir(dir: &Path) -> Result<ColorsConfig, ConfigError> {
        Self::load(&dir.join(COLORS_FILE))
    }

    /// The thresholds of one colour.
    pub fn ranges(&self, c: BlockColour) -> &[HsvRange] {
        self.colors.get(&c).map_or(&[], |s| s.ranges.as_slice())
    }

    /// Checks every value; the error names the key.
    pub fn validate(&self, path: &Path) -> Result<(), ConfigError> {
        let bad = |key: String, problem: String| ConfigError::Invalid {
            path: path.to_path_buf(),
            key,
            problem,
        };
        for c in BlockColour::ALL {
            let Some(spec) = self.colors.get(&c) else {
                return Err(bad(
                    format!("colors.{c}"),
                    "is missing; all eight colours need thresholds".into(),
                ));
            };
            if spec.ranges.is_empty() {
                return Err(bad(
                    format!("colors.{c}.ranges"),
                    "is empty; give at least one { lo = [h, s, v], hi = [h, s, v] }".into(),
                ));
            }
            for (i, r) in spec.ranges.iter().enumerate() {
                if r.lo[0] > 179 || r.hi[0] > 179 {
                    return Err(bad(
                        format!("colors.{c}.ranges[{i}]"),
                        format!(
                            "hue \"{}\"..\"{}\" is outside OpenCV's 0-179",
                            r.lo[0], r.hi[0]
                        ),
                    ));
                }
                if r.lo[1] > r.hi[1] || r.lo[2] > r.hi[2] {
                    return Err(bad(
                        format!("colors.{c}.ranges[{i}]"),
                        format!(
                            "lo \"{:?}\" exceeds hi \"{:?}\" in saturation or value (only hue may wrap)",
                            r.lo, r.hi
                        ),
                    ));
                }
            }
        }
        let d = &self.detector;
        let positive = [
            ("detector.block_size_mm", d.block_size_mm),
            ("detector.min_face_side_mm", d.min_face_side_mm),
            ("detector.max_face_side_mm", d.max_face_side_mm),
            (
                "board.size_mm",
                self.board.size_mm[0].min(self.board.size_mm[1]),
            ),
        ];
        for (key, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return Err(bad(key.into(), format!("is \"{v}\"; it must be positive")));
            }
        }
        if d.min_face_side_mm >= d.max_face_side_mm {
            return Err(bad(
                "detector.min_face_side_mm".into(),
                format!(
                    "\"{}\" must be below max_face_side_mm \"{}\"",
                    d.min_face_side_mm, d.max_face_side_mm
                ),
            ));
        }
        if !(0.0..=1.0).contains(&d.min_color_fraction) {
            return Err(bad(
                "detector.min_color_fraction".into(),
                format!(
                    "is \"{}\"; it must be between 0 and 1",
                    d.min_color_fraction
                ),
            ));
        }
        if d.max_level == 0 || d.erode_px == 0 || d.close_px == 0 {
            return Err(bad(
                "detector".into(),
                "max_level, erode_px and close_px must be at least 1".into(),
            ));
        }
        let b = &self.board;
        if !(b.margin_mm.is_finite() && b.base_exclusion_radius_mm.is_finite())
            || b.margin_mm < 0.0
            || b.base_exclusion_radius_mm < 0.0
        {
            return Err(bad(
                "board".into(),
                format!(
                    "margin_mm \"{}\" and base_exclusion_radius_mm \"{}\" must be zero or more",
                    b.margin_mm, b.base_exclusion_radius_mm
                ),
            ));
        }
        Ok(())
    }
}
