//! A layout: where every block starts (colour, centre x, y, z in mm, yaw in degrees) and the
//! teach-and-repeat target holes, loaded from and saved to TOML.
//!
//! ```toml
//! task = "line-up"
//! seed = 7
//!
//! [[blocks]]
//! colour = "red"
//! x_mm = 120.0
//! y_mm = -80.5
//! z_mm = 19.0
//! yaw_deg = 12.0
//! ```

use super::block::{BlockColour, BlockState};
use super::holes::Hole;
use super::task::TaskId;
use armlab_core::config::{ConfigError, atomic_write, load_toml, parse_toml};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// One block of a layout.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlacedBlock {
    /// Colour.
    pub colour: BlockColour,
    /// Centre x, mm.
    pub x_mm: f64,
    /// Centre y, mm.
    pub y_mm: f64,
    /// Centre z, mm (19 for a 38 mm block on the board).
    pub z_mm: f64,
    /// Turn about the vertical, degrees.
    pub yaw_deg: f64,
}

impl PlacedBlock {
    /// The upright block this entry describes.
    pub fn state(&self) -> BlockState {
        BlockState::upright(
            self.colour,
            self.x_mm,
            self.y_mm,
            self.z_mm,
            self.yaw_deg.to_radians(),
        )
    }
}

/// A starting layout for the simulator.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Layout {
    /// The task it was generated for, if any.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub task: Option<TaskId>,
    /// The seed it was generated from, if any.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seed: Option<u64>,
    /// The blocks.
    #[serde(default)]
    pub blocks: Vec<PlacedBlock>,
    /// Target holes in the board (teach and repeat).
    #[serde(default)]
    pub holes: Vec<Hole>,
}

impl Layout {
    /// Parses and checks TOML text; `path` names the file in errors.
    pub fn parse(text: &str, path: &Path) -> Result<Self, ConfigError> {
        let l: Layout = parse_toml(text, path)?;
        l.validate(path)?;
        Ok(l)
    }

    /// Loads a layout file.
    pub fn load(path: &Path) -> Result<Self, ConfigError> {
        let l: Layout = load_toml(path)?;
        l.validate(path)?;
        Ok(l)
    }

    /// The layout as TOML text.
    pub fn to_toml(&self) -> String {
        // Plain numbers, strings and arrays of tables always serialise.
        toml::to_string(self).unwrap_or_else(|e| format!("# could not write the layout: {e}\n"))
    }

    /// Saves the layout atomically (a failed write keeps the previous file).
    pub fn save(&self, path: &Path) -> Result<(), ConfigError> {
        atomic_write(path, self.to_toml().as_bytes())
    }

    fn validate(&self, path: &Path) -> Result<(), ConfigError> {
        let invalid = |key: String, problem: String| ConfigError::Invalid {
            path: PathBuf::from(path),
            key,
            problem,
        };
        for (i, b) in self.blocks.iter().enumerate() {
            for (k, v) in [
                ("x_mm", b.x_mm),
                ("y_mm", b.y_mm),
                ("z_mm", b.z_mm),
                ("yaw_deg", b.yaw_deg),
            ] {
                if !v.is_finite() {
                    return Err(invalid(
                        format!("blocks[{i}].{k}"),
                        format!("is {v}; it must be a number"),
                    ));
                }
            }
            if b.z_mm < 0.0 {
                return Err(invalid(
                    format!("blocks[{i}].z_mm"),
                    format!("is {}; a block's centre cannot be below the board", b.z_mm),
                ));
            }
        }
        for (i, h) in self.holes.iter().enumerate() {
            if !(h.diameter_mm > 0.0 && h.depth_mm > 0.0) {
                return Err(invalid(
                    format!("holes[{i}]"),
                    format!(
                        "has diameter {} mm and depth {} mm; both must be above 0",
                        h.diameter_mm, h.depth_mm
                    ),
                ));
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trips_through_toml_and_names_bad_keys() {
        let l = Layout {
            task: Some(TaskId::LineUp),
            seed: Some(7),
            blocks: vec![PlacedBlock {
                colour: BlockColour::Red,
                x_mm: 120.0,
                y_mm: -80.5,
                z_mm: 19.0,
                yaw_deg: 12.0,
            }],
            holes: vec![Hole {
                x_mm: 1.0,
                y_mm: 2.0,
                diameter_mm: 14.0,
                depth_mm: 12.0,
            }],
        };
        let text = l.to_toml();
        assert!(text.contains("task = \"line-up\""), "{text}");
        let back = Layout::parse(&text, Path::new("l.toml")).unwrap();
        assert_eq!(back, l);
        let e = Layout::parse(
            &text.replace("colour = \"red\"", "colour = \"teal\""),
            Path::new("l.toml"),
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("teal") && e.contains("line"), "{e}");
        let e = Layout::parse(
            &text.replace("z_mm = 19.0", "z_mm = -5.0"),
            Path::new("l.toml"),
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("blocks[0].z_mm"), "{e}");
    }

    #[test]
    fn save_replaces_atomically() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("layout.toml");
        let mut l = Layout::default();
        l.save(&p).unwrap();
        l.seed = Some(3);
        l.save(&p).unwrap();
        assert_eq!(Layout::load(&p).unwrap().seed, Some(3));
    }
}
