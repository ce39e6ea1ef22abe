//! Geometric inverse kinematics (paper eqs. 8-17) with the pitch search of eqs. 18-19.
//!
//! The arm is a base rotation followed by three parallel pitch joints, so the problem splits
//! into the base angle and a planar three-link problem in the arm's vertical plane. Angles in
//! that plane are measured from the outward horizontal, counter-clockwise (up) positive; with
//! the DH table of ARM.md the upper arm's absolute angle is `pi/2 + shoulder`, the forearm's
//! adds `elbow`, the tool's adds `wrist`. The tool's absolute angle is `-pitch` (pitch is
//! measured below the horizontal, see [`super::dh`]). The paper's own sign choices disagree
//! with its DH table; the table wins, and FK(IK(p)) = p is a tested property.

use super::dh::{DhChain, DhLink};
use super::joint::{Joint, JointVector};
use super::limits::{JointLimits, OutOfLimit};
use serde::{Deserialize, Serialize};
use std::f64::consts::{FRAC_PI_2, PI};
use std::fmt;

/// Which way the elbow bends.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum Elbow {
    /// Elbow above the shoulder-wrist line (the paper's preferred branch).
    #[default]
    Up,
    /// Elbow below the shoulder-wrist line.
    Down,
}

impl fmt::Display for Elbow {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Elbow::Up => "up",
            Elbow::Down => "down",
        })
    }
}

/// Why a target has no solution.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum IkError {
    /// The wrist centre is farther from the shoulder than the two links reach.
    #[error(
        "target is past the arm's reach: the wrist would be {distance_mm:.1} mm from the shoulder, {:.1} mm beyond the {reach_mm:.1} mm the upper arm and forearm reach (pitch {pitch_deg:.1} deg)",
        distance_mm - reach_mm
    )]
    PastReach {
        /// Shoulder-to-wrist distance needed, mm.
        distance_mm: f64,
        /// Longest shoulder-to-wrist distance, mm.
        reach_mm: f64,
        /// Pitch that was tried, degrees.
        pitch_deg: f64,
    },
    /// The wrist centre is closer to the shoulder than the links can fold.
    #[error(
        "target is short of the arm's reach: the wrist would be {distance_mm:.1} mm from the shoulder, {:.1} mm inside the {min_mm:.1} mm the links can fold to (pitch {pitch_deg:.1} deg)",
        min_mm - distance_mm
    )]
    ShortOfReach {
        /// Shoulder-to-wrist distance needed, mm.
        distance_mm: f64,
        /// Shortest shoulder-to-wrist distance, mm.
        min_mm: f64,
        /// Pitch that was tried, degrees.
        pitch_deg: f64,
    },
    /// A solution exists geometrically but a joint would leave its limits.
    #[error("elbow-{elbow} solution at pitch {pitch_deg:.1} deg is outside the limits: {limit}")]
    OutOfLimit {
        /// The limit violation.
        limit: OutOfLimit,
        /// Branch tried.
        elbow: Elbow,
        /// Pitch tried, degrees.
        pitch_deg: f64,
    },
    /// No pitch in the search gives a solution; `closest` is the failure nearest to success.
    #[error(
        "no pitch from 0 to 90 deg reaches ({x_mm:.1}, {y_mm:.1}, {z_mm:.1}) mm; closest: {closest}"
    )]
    NoPitch {
        /// Target x, mm.
        x_mm: f64,
        /// Target y, mm.
        y_mm: f64,
        /// Target z, mm.
        z_mm: f64,
        /// The failure that missed by the least.
        closest: Box<IkError>,
    },
    /// The DH table is not the base + three-pitch-joint shape this solver handles.
    #[error(
        "the geometric IK needs the DH structure of ARM.md (base, then shoulder, elbow, wrist pitch joints): {what}"
    )]
    UnsupportedGeometry {
        /// What differs.
        what: String,
    },
}

impl IkError {
    /// How far from success the failure is, in mm or degrees (comparable enough to pick the
    /// closest miss of a pitch search).
    fn miss(&self) -> f64 {
        match self {
            IkError::PastReach {
                distance_mm,
                reach_mm,
                ..
            } => distance_mm - reach_mm,
            IkError::ShortOfReach {
                distance_mm,
                min_mm,
                ..
            } => min_mm - distance_mm,
            IkError::OutOfLimit { limit, .. } => (limit.requested_deg - limit.limit_deg).abs(),
            _ => f64::INFINITY,
        }
    }
}

/// A target for the tool tip.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Target {
    /// x, mm.
    pub x_mm: f64,
    /// y, mm.
    pub y_mm: f64,
    /// z, mm.
    pub z_mm: f64,
}

/// The link lengths of the arm (ARM.md's L1..L4).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlanarArm {
    /// Board to shoulder axis, mm.
    pub base_height_mm: f64,
    /// Shoulder to elbow, mm.
    pub upper_arm_mm: f64,
    /// Elbow to wrist, mm.
    pub forearm_mm: f64,
    /// Wrist axis to the gripper's effective tip, mm.
    pub tool_mm: f64,
}

/// An IK solution: the four arm joints (radians) plus how it was found.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Solution {
    /// Base, shoulder, elbow, wrist, radians.
    pub arm_rad: [f64; 4],
    /// Pitch used, radians.
    pub pitch_rad: f64,
    /// Branch used.
    pub elbow: Elbow,
}

impl Solution {
    /// A full joint vector: these four arm joints with roll and grip taken from `rest`.
    pub fn with_rest(&self, rest: &JointVector) -> JointVector {
        let mut q = *rest;
        q[..4].copy_from_slice(&self.arm_rad);
        q
    }
}

/// Wraps an angle into (-pi, pi].
pub fn wrap_angle(a: f64) -> f64 {
    let w = (a + PI).rem_euclid(2.0 * PI) - PI;
    if w <= -PI { w + 2.0 * PI } else { w }
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() < 1e-9
}

impl PlanarArm {
    /// Extracts the link lengths from a DH chain, checking it has ARM.md's structure.
    pub fn from_chain(chain: &DhChain) -> Result<Self, IkError> {
        let bad = |what: String| Err(IkError::UnsupportedGeometry { what });
        let expected_joints = [
            None,
            Some(Joint::Base),
            Some(Joint::Shoulder),
            Some(Joint::Elbow),
            Some(Joint::Wrist),
        ];
        let expected_alpha = [0.0, FRAC_PI_2, 0.0, 0.0, 0.0];
        let expected_offset = [0.0, 0.0, FRAC_PI_2, 0.0, 0.0];
        if chain.links.len() != 5 {
            return bad(format!("{} links instead of 5", chain.links.len()));
        }
        for (i, l) in chain.links.iter().enumerate() {
            let DhLink {
                alpha_rad,
                theta_offset_rad,
                joint,
                ..
            } = *l;
            if joint != expected_joints[i] {
                return bad(format!("link {} follows {:?}", i + 1, joint));
            }
            if !close(alpha_rad, expected_alpha[i]) || !close(theta_offset_rad, expected_offset[i])
            {
                return bad(format!(
                    "link {} has a different alpha or theta offset",
                    i + 1
                ));
            }
        }
        let l = &chain.links;
        if !close(l[0].a_mm, 0.0) || !close(l[1].a_mm, 0.0) || !close(l[1].d_mm, 0.0) {
            return bad("links 1 and 2 must have a = 0 and link 2 d = 0".into());
        }
        if l[2..].iter().any(|k| !close(k.d_mm, 0.0)) {
            return bad("links 3-5 must have d = 0".into());
        }
        Ok(PlanarArm {
            base_height_mm: l[0].d_mm,
            upper_arm_mm: l[2].a_mm,
            forearm_mm: l[3].a_mm,
            tool_mm: l[4].a_mm,
        })
    }

    /// Solves for a given pitch (radians below the horizontal) and elbow branch, checking the
    /// four arm joints against `limits`. `base_hint_rad` is used when the target is on the
    /// base axis, where any base angle works.
    pub fn solve(
        &self,
        target: Target,
        pitch_rad: f64,
        elbow: Elbow,
        limits: &JointLimits,
        base_hint_rad: f64,
    ) -> Result<Solution, IkError> {
        let r = target.x_mm.hypot(target.y_mm);
        let base = if r < 1e-9 {
            base_hint_rad
        } else {
            // The base angle is only known modulo a turn: of the equivalent angles inside the
            // limits, take the one nearest the hint (least base motion).
            let b = target.y_mm.atan2(target.x_mm);
            [b, b - 2.0 * PI, b + 2.0 * PI]
                .into_iter()
                .filter(|&c| limits.contains(Joint::Base, c))
                .min_by(|a, c| {
                    (a - base_hint_rad)
                        .abs()
                        .total_cmp(&(c - base_hint_rad).abs())
                })
                .unwrap_or(b)
        };
        let (sp, cp) = pitch_rad.sin_cos();
        // Wrist centre in the arm plane, relative to the shoulder axis (eqs. 8-9).
        let rw = r - self.tool_mm * cp;
        let zw = target.z_mm + self.tool_mm * sp - self.base_height_mm;
        let d = rw.hypot(zw);
        let (l2, l3) = (self.upper_arm_mm, self.forearm_mm);
        let pitch_deg = pitch_rad.to_degrees();
        if d > l2 + l3 {
            return Err(IkError::PastReach {
                distance_mm: d,
                reach_mm: l2 + l3,
                pitch_deg,
            });
        }
        if d < (l2 - l3).abs() {
            return Err(IkError::ShortOfReach {
                distance_mm: d,
                min_mm: (l2 - l3).abs(),
                pitch_deg,
            });
        }
        // Law of cosines (eqs. 12-13, 15-16).
        let cos_elbow = ((d * d - l2 * l2 - l3 * l3) / (2.0 * l2 * l3)).clamp(-1.0, 1.0);
        let elbow_mag = cos_elbow.acos();
        let gamma = zw.atan2(rw);
        let beta = (l3 * elbow_mag.sin()).atan2(l2 + l3 * cos_elbow);
        let (a1, elbow_rad) = match elbow {
            Elbow::Up => (gamma + beta, -elbow_mag),
            Elbow::Down => (gamma - beta, elbow_mag),
        };
        let shoulder = wrap_angle(a1 - FRAC_PI_2);
        // Wrist closes the chain to the tool's absolute angle -pitch (eqs. 14, 17).
        let wrist = wrap_angle(-pitch_rad - a1 - elbow_rad);
        let arm_rad = [base, shoulder, elbow_rad, wrist];
        for (j, &v) in Joint::ARM.iter().zip(&arm_rad) {
            limits
                .check_joint(*j, v)
                .map_err(|limit| IkError::OutOfLimit {
                    limit,
                    elbow,
                    pitch_deg,
                })?;
        }
        Ok(Solution {
            arm_rad,
            pitch_rad,
            elbow,
        })
    }

    /// The pitch search (paper eqs. 18-19): 90 deg (tool vertical), 0 deg (horizontal), then
    /// 89, 1, 88, 2, ... 45, taking the first reachable in-limit solution on the given branch.
    pub fn solve_any_pitch(
        &self,
        target: Target,
        elbow: Elbow,
        limits: &JointLimits,
        base_hint_rad: f64,
    ) -> Result<Solution, IkError> {
        let mut closest: Option<IkError> = None;
        for pitch_deg in pitch_search_order() {
            match self.solve(
                target,
                f64::from(pitch_deg).to_radians(),
                elbow,
                limits,
                base_hint_rad,
            ) {
                Ok(s) => return Ok(s),
                Err(e) => {
                    if closest.as_ref().is_none_or(|c| e.miss() < c.miss()) {
                        closest = Some(e);
                    }
                }
            }
        }
        Err(IkError::NoPitch {
            x_mm: target.x_mm,
            y_mm: target.y_mm,
            z_mm: target.z_mm,
            closest: Box::new(closest.unwrap_or(IkError::UnsupportedGeometry {
                what: "empty pitch search".into(),
            })),
        })
    }
}

/// Pitches (degrees) in the order of the paper's search: 90, 0, 89, 1, ..., 46, 44, 45.
pub fn pitch_search_order() -> impl Iterator<Item = i32> {
    [90, 0]
        .into_iter()
        .chain((1..45).flat_map(|i| [90 - i, i]))
        .chain(std::iter::once(45))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn search_order_covers_every_degree_once() {
        let order: Vec<i32> = pitch_search_order().collect();
        assert_eq!(&order[..6], &[90, 0, 89, 1, 88, 2]);
        let mut sorted = order.clone();
        sorted.sort_unstable();
        assert_eq!(sorted, (0..=90).collect::<Vec<_>>());
    }

    #[test]
    fn wrap_angle_stays_in_half_open_interval() {
        assert!((wrap_angle(3.0 * PI) - PI).abs() < 1e-12);
        assert!((wrap_angle(-PI) - PI).abs() < 1e-12);
        assert!((wrap_angle(0.5) - 0.5).abs() < 1e-15);
        assert!((wrap_angle(-7.0) - (-7.0 + 2.0 * PI)).abs() < 1e-12);
    }
}
