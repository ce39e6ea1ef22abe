//! Whether the arm reaches a point at a pitch (clearance aside): the cheap checks that skip
//! relay spots before any costly plan.

use armlab_kinematics::{Elbow, Target};
use nalgebra::Vector3;

use super::MovePlanner;

impl MovePlanner<'_> {
    /// Whether the arm brings its tip to `tip_mm` at `pitch_deg` within its joint limits
    /// (elbow up; clearance aside).
    pub(in crate::runner) fn reaches_at(&self, tip_mm: Vector3<f64>, pitch_deg: i32) -> bool {
        let t = Target {
            x_mm: tip_mm.x,
            y_mm: tip_mm.y,
            z_mm: tip_mm.z,
        };
        let pitch = f64::from(pitch_deg).to_radians();
        self.arm
            .planner
            .kin
            .inverse(t, pitch, Elbow::Up, &self.from_rad)
            .is_ok()
    }

    /// Whether the arm reaches `tip_mm` at any of `pitches_deg` (see [`Self::reaches_at`]).
    pub(in crate::runner) fn reaches_at_some(
        &self,
        tip_mm: Vector3<f64>,
        pitches_deg: &[i32],
    ) -> bool {
        pitches_deg.iter().any(|&q| self.reaches_at(tip_mm, q))
    }

    /// The pitches of `pitches_deg` the arm reaches `tip_mm` at (see [`Self::reaches_at`]).
    pub(in crate::runner) fn reachable_pitches(
        &self,
        tip_mm: Vector3<f64>,
        pitches_deg: &[i32],
    ) -> Vec<i32> {
        pitches_deg
            .iter()
            .copied()
            .filter(|&q| self.reaches_at(tip_mm, q))
            .collect()
    }
}
