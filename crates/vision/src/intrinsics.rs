//! The pinhole camera: pixel to camera frame and back (paper eq. 3).
//!
//! The paper's camera frame has x to the right and y *up* in the image (eq. 3 negates the
//! row), z along the optical axis away from the camera; units here are millimetres. OpenCV's
//! camera frame has y down instead: [`to_opencv`] and [`from_opencv`] convert.

use serde::{Deserialize, Serialize};

/// Focal lengths and principal point, pixels.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Intrinsics {
    /// Focal length along the columns, pixels.
    pub fx: f64,
    /// Focal length along the rows, pixels.
    pub fy: f64,
    /// Principal point column, pixels.
    pub cx: f64,
    /// Principal point row, pixels.
    pub cy: f64,
}

impl Intrinsics {
    /// The Kinect calibration ARM.md quotes.
    pub const KINECT: Intrinsics = Intrinsics {
        fx: 526.31,
        fy: 525.45,
        cx: 305.47,
        cy: 249.13,
    };

    /// Eq. 3: the camera-frame point (mm) seen at pixel (u, v) at depth `z_mm`.
    pub fn pixel_to_camera(&self, u: f64, v: f64, z_mm: f64) -> [f64; 3] {
        let [rx, ry] = self.ray(u, v);
        [z_mm * rx, z_mm * ry, z_mm]
    }

    /// The eq.-3 direction of pixel (u, v) scaled so its z component is 1.
    pub fn ray(&self, u: f64, v: f64) -> [f64; 2] {
        [(u - self.cx) / self.fx, -(v - self.cy) / self.fy]
    }

    /// Inverse of eq. 3: the pixel a camera-frame point projects to, or `None` behind the
    /// camera.
    pub fn camera_to_pixel(&self, p: [f64; 3]) -> Option<[f64; 2]> {
        if p[2] <= 1e-9 {
            return None;
        }
        Some([
            self.cx + self.fx * p[0] / p[2],
            self.cy - self.fy * p[1] / p[2],
        ])
    }

    /// The 3x3 camera matrix OpenCV expects.
    pub fn camera_matrix(&self) -> [[f64; 3]; 3] {
        [
            [self.fx, 0.0, self.cx],
            [0.0, self.fy, self.cy],
            [0.0, 0.0, 1.0],
        ]
    }

    /// Whether the values can describe a camera.
    pub fn problem(&self) -> Option<String> {
        for (key, v) in [
            ("fx", self.fx),
            ("fy", self.fy),
            ("cx", self.cx),
            ("cy", self.cy),
        ] {
            if !v.is_finite() {
                return Some(format!("{key} is \"{v}\"; it must be a finite number"));
            }
        }
        if self.fx <= 0.0 || self.fy <= 0.0 {
            return Some(format!(
                "focal lengths must be positive, got fx \"{}\" fy \"{}\"",
                self.fx, self.fy
            ));
        }
        None
    }
}

/// Paper (y up) camera frame to OpenCV's (y down).
pub fn to_opencv(p: [f64; 3]) -> [f64; 3] {
    [p[0], -p[1], p[2]]
}

/// OpenCV's (y down) camera frame to the paper's (y up).
pub fn from_opencv(p: [f64; 3]) -> [f64; 3] {
    [p[0], -p[1], p[2]]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn eq3_round_trips_and_flips_the_row_axis() {
        let k = Intrinsics::KINECT;
        let p = k.pixel_to_camera(400.0, 100.0, 950.0);
        // Right of and above the principal point: x > 0, y > 0 in the paper's frame.
        assert!(p[0] > 0.0 && p[1] > 0.0 && p[2] == 950.0);
        assert!((p[0] - 950.0 * (400.0 - 305.47) / 526.31).abs() < 1e-9);
        let px = k.camera_to_pixel(p).unwrap();
        assert!((px[0] - 400.0).abs() < 1e-9 && (px[1] - 100.0).abs() < 1e-9);
        assert!(k.camera_to_pixel([0.0, 0.0, -1.0]).is_none());
        assert!(k.problem().is_none());
        let bad = Intrinsics { fx: -1.0, ..k };
        assert!(bad.problem().unwrap().contains("positive"));
    }
}
