//! Blocks: the eight colours (resistor order, pink last) and a block's ground-truth pose as
//! people read it (centre in mm, yaw and tilt in degrees).

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};

pub use armlab_core::BlockColour;

/// A block's true pose in the world frame: its centre (mm) and orientation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BlockState {
    /// Colour.
    pub colour: BlockColour,
    /// Pose of the block's centre, mm.
    pub pose: Isometry3<f64>,
}

impl BlockState {
    /// An upright block with its centre at (x, y, z) mm, turned by `yaw_rad` about z.
    pub fn upright(colour: BlockColour, x_mm: f64, y_mm: f64, z_mm: f64, yaw_rad: f64) -> Self {
        BlockState {
            colour,
            pose: Isometry3::from_parts(
                Translation3::new(x_mm, y_mm, z_mm),
                UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw_rad),
            ),
        }
    }

    /// Centre, mm.
    pub fn centre(&self) -> Vector3<f64> {
        self.pose.translation.vector
    }

    /// Tilt: the angle between world z and the block axis nearest to it, radians. A cube
    /// lying on any face is upright (tilt 0).
    pub fn tilt_rad(&self) -> f64 {
        let r = self.pose.rotation.to_rotation_matrix();
        let best = (0..3)
            .map(|i| r[(2, i)].abs())
            .fold(0.0f64, f64::max)
            .min(1.0);
        best.acos()
    }

    /// Yaw: the heading of the block's first horizontal-most axis about z, reduced to
    /// [-45, 45) degrees (a cube looks the same every quarter turn), radians.
    pub fn yaw_rad(&self) -> f64 {
        let r = self.pose.rotation.to_rotation_matrix();
        // The axis closest to vertical is "up"; take the next local axis as the heading.
        let up = (0..3)
            .max_by(|&a, &b| r[(2, a)].abs().total_cmp(&r[(2, b)].abs()))
            .unwrap_or(2);
        let side = (up + 1) % 3;
        let yaw = r[(1, side)].atan2(r[(0, side)]);
        reduce_quarter_turn(yaw)
    }

    /// Footprint corners (x, y) of the block seen from above, mm (for gap checks).
    pub fn footprint(&self, size_mm: f64) -> [[f64; 2]; 4] {
        square_corners(
            self.pose.translation.x,
            self.pose.translation.y,
            self.yaw_rad(),
            size_mm,
        )
    }
}

/// An angle reduced to [-pi/4, pi/4).
pub fn reduce_quarter_turn(a_rad: f64) -> f64 {
    let q = std::f64::consts::FRAC_PI_2;
    (a_rad + q / 2.0).rem_euclid(q) - q / 2.0
}

/// Corners of a square of edge `size_mm` centred at (x, y) and turned by `yaw_rad`.
pub fn square_corners(x: f64, y: f64, yaw_rad: f64, size_mm: f64) -> [[f64; 2]; 4] {
    let h = size_mm / 2.0;
    let (s, c) = yaw_rad.sin_cos();
    [[h, h], [-h, h], [-h, -h], [h, -h]].map(|[a, b]| [x + a * c - b * s, y + a * s + b * c])
}

/// Edge-to-edge gap between two convex quadrilaterals (0 when they overlap), mm.
pub fn polygon_gap_mm(a: &[[f64; 2]; 4], b: &[[f64; 2]; 4]) -> f64 {
    if overlaps(a, b) {
        return 0.0;
    }
    let mut best = f64::INFINITY;
    for (p, q) in [(a, b), (b, a)] {
        for v in p {
            for i in 0..4 {
                best = best.min(point_segment_mm(*v, q[i], q[(i + 1) % 4]));
            }
        }
    }
    best
}

fn point_segment_mm(p: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let len2 = dx * dx + dy * dy;
    let t = if len2 > 0.0 {
        (((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    ((p[0] - a[0] - t * dx).powi(2) + (p[1] - a[1] - t * dy).powi(2)).sqrt()
}

/// Separating-axis test for two convex quadrilaterals.
fn overlaps(a: &[[f64; 2]; 4], b: &[[f64; 2]; 4]) -> bool {
    for poly in [a, b] {
        for i in 0..4 {
            let (p, q) = (poly[i], poly[(i + 1) % 4]);
            let n = [q[1] - p[1], p[0] - q[0]];
            let proj = |s: &[[f64; 2]; 4]| {
                s.iter()
                    .map(|v| v[0] * n[0] + v[1] * n[1])
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), x| {
                        (lo.min(x), hi.max(x))
                    })
            };
            let (alo, ahi) = proj(a);
            let (blo, bhi) = proj(b);
            if ahi < blo || bhi < alo {
                return false;
            }
        }
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn yaw_and_tilt_of_turned_and_toppled_blocks() {
        let b = BlockState::upright(BlockColour::Red, 10.0, 20.0, 19.0, 0.3);
        assert!((b.yaw_rad() - 0.3).abs() < 1e-9);
        assert!(b.tilt_rad() < 1e-6);
        // A quarter turn looks the same.
        let b = BlockState::upright(
            BlockColour::Red,
            0.0,
            0.0,
            19.0,
            0.3 + std::f64::consts::FRAC_PI_2,
        );
        assert!((b.yaw_rad() - 0.3).abs() < 1e-9);
        let mut t = b;
        t.pose.rotation =
            UnitQuaternion::from_axis_angle(&Vector3::x_axis(), 0.2) * t.pose.rotation;
        assert!((t.tilt_rad() - 0.2).abs() < 1e-9, "{}", t.tilt_rad());
        // Lying on its side is upright again.
        t.pose.rotation =
            UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::FRAC_PI_2);
        assert!(t.tilt_rad() < 1e-6);
    }

    #[test]
    fn gap_between_squares() {
        let a = square_corners(0.0, 0.0, 0.0, 38.0);
        let b = square_corners(60.0, 0.0, 0.0, 38.0);
        assert!((polygon_gap_mm(&a, &b) - 22.0).abs() < 1e-9);
        let c = square_corners(30.0, 0.0, 0.0, 38.0);
        assert_eq!(polygon_gap_mm(&a, &c), 0.0);
        // Turned 45 deg, the corner reaches 26.87 mm from the centre.
        let d = square_corners(60.0, 0.0, std::f64::consts::FRAC_PI_4, 38.0);
        assert!((polygon_gap_mm(&a, &d) - (60.0 - 19.0 - 19.0 * 2f64.sqrt())).abs() < 1e-9);
        assert_eq!(BlockColour::from_name("violet"), Some(BlockColour::Violet));
        assert_eq!(BlockColour::ALL[7], BlockColour::Pink);
    }
}
