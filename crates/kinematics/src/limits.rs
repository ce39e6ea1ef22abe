//! Joint limits and clamping.
//!
//! The effective limit of a joint is the tighter of its configured limit (paper Table I) and
//! the range its servo can reach; `ArmConfig::limits` computes it. Everything that sends a
//! command passes it through [`JointLimits::clamp`] first and reports what was clamped.

use super::joint::{JOINT_COUNT, Joint, JointVector};
use serde::Serialize;
use std::fmt;

/// Lower and upper angle of every joint, radians.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointLimits {
    /// Smallest allowed angle per joint.
    pub min_rad: JointVector,
    /// Largest allowed angle per joint.
    pub max_rad: JointVector,
}

/// One joint value that was moved into its limits.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Clamp {
    /// The joint.
    pub joint: Joint,
    /// What was asked, radians.
    pub requested_rad: f64,
    /// What is sent instead (the limit), radians.
    pub clamped_rad: f64,
}

impl fmt::Display for Clamp {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} clamped from {:.1} deg to its limit {:.1} deg",
            self.joint,
            self.requested_rad.to_degrees(),
            self.clamped_rad.to_degrees()
        )
    }
}

/// A joint value outside its limits.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[error(
    "{joint} would need {requested_deg:.2} deg, past its limit of {limit_deg:.2} deg by {:.2} deg",
    (requested_deg - limit_deg).abs()
)]
pub struct OutOfLimit {
    /// The joint.
    pub joint: Joint,
    /// The angle asked for, degrees.
    pub requested_deg: f64,
    /// The limit it passes, degrees.
    pub limit_deg: f64,
}

impl JointLimits {
    /// Limits that allow every angle (for tests and tools).
    pub fn unlimited() -> Self {
        JointLimits {
            min_rad: [f64::NEG_INFINITY; JOINT_COUNT],
            max_rad: [f64::INFINITY; JOINT_COUNT],
        }
    }

    /// Whether one joint's angle is inside its limits (a tiny tolerance absorbs rounding).
    pub fn contains(&self, joint: Joint, angle_rad: f64) -> bool {
        let i = joint.index();
        angle_rad >= self.min_rad[i] - 1e-12 && angle_rad <= self.max_rad[i] + 1e-12
    }

    /// Checks one joint, naming the limit it passes.
    pub fn check_joint(&self, joint: Joint, angle_rad: f64) -> Result<(), OutOfLimit> {
        let i = joint.index();
        if angle_rad.is_nan() {
            return Err(OutOfLimit {
                joint,
                requested_deg: f64::NAN,
                limit_deg: self.max_rad[i].to_degrees(),
            });
        }
        if self.contains(joint, angle_rad) {
            return Ok(());
        }
        let limit = if angle_rad < self.min_rad[i] {
            self.min_rad[i]
        } else {
            self.max_rad[i]
        };
        Err(OutOfLimit {
            joint,
            requested_deg: angle_rad.to_degrees(),
            limit_deg: limit.to_degrees(),
        })
    }

    /// Checks the given joints of `q`.
    pub fn check(&self, q: &JointVector, joints: &[Joint]) -> Result<(), OutOfLimit> {
        joints
            .iter()
            .try_for_each(|&j| self.check_joint(j, q[j.index()]))
    }

    /// Moves every value into its limits; returns the clamped vector and what was changed.
    /// A NaN (a bug upstream) is replaced by the nearest limit to zero, never sent.
    pub fn clamp(&self, q: &JointVector) -> (JointVector, Vec<Clamp>) {
        let mut out = *q;
        let mut clamps = Vec::new();
        for j in Joint::ALL {
            let i = j.index();
            let v = q[i];
            let c = if v.is_nan() {
                0f64.clamp(self.min_rad[i], self.max_rad[i])
            } else {
                v.clamp(self.min_rad[i], self.max_rad[i])
            };
            if c != v {
                out[i] = c;
                clamps.push(Clamp {
                    joint: j,
                    requested_rad: v,
                    clamped_rad: c,
                });
            }
        }
        (out, clamps)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn limits() -> JointLimits {
        JointLimits {
            min_rad: [-1.0; 6],
            max_rad: [2.0; 6],
        }
    }

    #[test]
    fn clamp_reports_each_clamped_joint() {
        let (q, c) = limits().clamp(&[0.0, 3.0, -5.0, 1.0, f64::NAN, 2.0]);
        assert_eq!(q, [0.0, 2.0, -1.0, 1.0, 0.0, 2.0]);
        let joints: Vec<_> = c.iter().map(|c| c.joint).collect();
        assert_eq!(joints, vec![Joint::Shoulder, Joint::Elbow, Joint::Roll]);
        assert!(c[0].to_string().contains("shoulder clamped from 171.9 deg"));
    }

    #[test]
    fn check_names_the_limit_passed() {
        let e = limits().check_joint(Joint::Wrist, -1.5).unwrap_err();
        assert_eq!(e.joint, Joint::Wrist);
        assert!((e.limit_deg - (-1f64).to_degrees()).abs() < 1e-9);
        assert!(e.to_string().contains("by 28.65 deg"), "{e}");
        assert!(limits().check(&[0.0; 6], &Joint::ALL).is_ok());
    }
}
