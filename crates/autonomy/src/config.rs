//! `calibration/autonomy.toml`: speeds, approach heights, grasp checks and tolerances of the
//! autonomous tasks.

use armlab_core::config::{ConfigError, load_toml, parse_toml};
use serde::Deserialize;
use std::path::Path;

/// The shipped file, built in.
pub const BUILTIN_AUTONOMY_TOML: &str = include_str!("../../../calibration/autonomy.toml");

/// Speeds per phase.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpeedConfig {
    /// Joint moves between poses, fraction of no-load speed.
    pub transit_scale: f64,
    /// From the look pose to above a block.
    pub approach_scale: f64,
    /// Straight descents, tip mm/s.
    pub descend_tip_mm_s: f64,
    /// Joint speed cap during descents.
    pub descend_scale: f64,
    /// Straight lifts, tip mm/s.
    pub lift_tip_mm_s: f64,
    /// Joint speed cap during lifts.
    pub lift_scale: f64,
}

/// Approach geometry.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ApproachConfig {
    /// Height above a block where the descent starts, mm.
    pub pre_grasp_mm: f64,
    /// Shortest approach tried, mm.
    pub min_pre_mm: f64,
    /// Vertical clearance above the tallest stack in transit, mm.
    pub clearance_mm: f64,
    /// Gap between a released block and its support, mm.
    pub release_gap_mm: f64,
}

/// Grasp checks.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GraspConfig {
    /// Grip load that says a block is held.
    pub min_load: f64,
    /// The fingers stop at least this short of closed, degrees.
    pub closed_margin_deg: f64,
    /// Time for the fingers to close or open, seconds.
    pub settle_s: f64,
    /// Grasps tried on one block.
    pub max_attempts: u32,
    /// An arm joint's load (fraction of its maximum torque) above which a descent has
    /// touched something: the arm stops there, backs off and grasps or lets go (an older
    /// file without it gets the shipped value).
    #[serde(default = "default_contact_load")]
    pub contact_load: f64,
    /// How far the tool backs off up its descent line after touching, mm.
    #[serde(default = "default_contact_backoff_mm")]
    pub contact_backoff_mm: f64,
}

fn default_contact_load() -> f64 {
    0.7
}

fn default_contact_backoff_mm() -> f64 {
    4.0
}

/// Release checks.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlaceConfig {
    /// Largest accepted placement error, mm.
    pub tolerance_mm: f64,
    /// Re-placements of one block.
    pub max_retries: u32,
}

/// The look pose.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LookConfig {
    /// Base, shoulder, elbow, wrist, roll in degrees.
    pub pose_deg: [f64; 5],
}

/// The whole file.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AutonomyConfig {
    /// Speeds.
    pub speed: SpeedConfig,
    /// Approaches.
    pub approach: ApproachConfig,
    /// Grasps.
    pub grasp: GraspConfig,
    /// Releases.
    pub place: PlaceConfig,
    /// Look pose.
    pub look: LookConfig,
}

impl AutonomyConfig {
    /// The shipped defaults.
    pub fn builtin() -> Self {
        Self::parse(
            BUILTIN_AUTONOMY_TOML,
            Path::new("calibration/autonomy.toml (built in)"),
        )
        .unwrap_or_else(|e| panic!("built-in autonomy.toml is invalid: {e}"))
    }

    /// Parses and checks text.
    pub fn parse(text: &str, path: &Path) -> Result<Self, ConfigError> {
        let c: AutonomyConfig = parse_toml(text, path)?;
        c.validate(path)?;
        Ok(c)
    }

    /// `autonomy.toml` from a calibration directory, or the built-in one.
    pub fn load_from_dir(dir: &Path) -> Result<Self, ConfigError> {
        let p = dir.join("autonomy.toml");
        if !p.exists() {
            return Ok(Self::builtin());
        }
        let c: AutonomyConfig = load_toml(&p)?;
        c.validate(&p)?;
        Ok(c)
    }

    fn validate(&self, path: &Path) -> Result<(), ConfigError> {
        let bad = |key: &str, problem: String| ConfigError::Invalid {
            path: path.to_path_buf(),
            key: key.to_string(),
            problem,
        };
        let s = &self.speed;
        for (k, v) in [
            ("speed.transit_scale", s.transit_scale),
            ("speed.approach_scale", s.approach_scale),
            ("speed.descend_scale", s.descend_scale),
            ("speed.lift_scale", s.lift_scale),
        ] {
            if !(v > 0.0 && v <= 1.0) {
                return Err(bad(k, format!("is {v}; it must be above 0 and at most 1")));
            }
        }
        for (k, v) in [
            ("speed.descend_tip_mm_s", s.descend_tip_mm_s),
            ("speed.lift_tip_mm_s", s.lift_tip_mm_s),
            ("approach.pre_grasp_mm", self.approach.pre_grasp_mm),
            ("approach.min_pre_mm", self.approach.min_pre_mm),
            ("place.tolerance_mm", self.place.tolerance_mm),
            ("grasp.contact_backoff_mm", self.grasp.contact_backoff_mm),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(bad(k, format!("is {v}; it must be a positive number")));
            }
        }
        if self.approach.min_pre_mm > self.approach.pre_grasp_mm {
            return Err(bad(
                "approach.min_pre_mm",
                "is larger than approach.pre_grasp_mm".into(),
            ));
        }
        if !(self.grasp.contact_load > 0.0 && self.grasp.contact_load < 1.0) {
            return Err(bad(
                "grasp.contact_load",
                format!(
                    "is {}; it must be above 0 and below 1 (the servos trip at 1)",
                    self.grasp.contact_load
                ),
            ));
        }
        if self.grasp.max_attempts == 0 {
            return Err(bad(
                "grasp.max_attempts",
                "is 0; at least one grasp is needed".into(),
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shipped_file_parses_and_bad_values_are_named() {
        let dir = std::path::PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
            .join("calibration");
        assert_eq!(
            AutonomyConfig::load_from_dir(&dir).unwrap(),
            AutonomyConfig::builtin()
        );
        let bad = BUILTIN_AUTONOMY_TOML.replace("transit_scale = 1.0", "transit_scale = 1.5");
        let e = AutonomyConfig::parse(&bad, Path::new("a.toml"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("speed.transit_scale"), "{e}");
        let bad = BUILTIN_AUTONOMY_TOML.replace("min_pre_mm = 15.0", "min_pre_mm = 300.0");
        let e = AutonomyConfig::parse(&bad, Path::new("a.toml"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("min_pre_mm"), "{e}");
        let bad = BUILTIN_AUTONOMY_TOML.replace("contact_load = 0.7", "contact_load = 1.2");
        let e = AutonomyConfig::parse(&bad, Path::new("a.toml"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("grasp.contact_load"), "{e}");
        // A file from before the contact guard still loads, with the shipped values.
        let old: String = BUILTIN_AUTONOMY_TOML
            .lines()
            .filter(|l| !l.starts_with("contact_"))
            .collect::<Vec<_>>()
            .join("\n");
        let c = AutonomyConfig::parse(&old, Path::new("a.toml")).unwrap();
        assert_eq!(c.grasp, AutonomyConfig::builtin().grasp);
    }
}
