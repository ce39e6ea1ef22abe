//! The board region: where a detection may lie (the paper's check that drops the arm and
//! everything off the board), and the part of the image worth looking at.

use super::calibration::CameraCalibration;
use super::colors::BoardParams;
use opencv::core::Rect;
use serde::{Deserialize, Serialize};

/// A disc on the board (world x, y, mm) where nothing is reported: the arm's base, or a
/// caller's keep-out such as the gripper's current position.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Exclusion {
    /// Centre, world mm.
    pub centre_mm: [f64; 2],
    /// Radius, mm.
    pub radius_mm: f64,
}

/// Where blocks are reported, in world coordinates.
#[derive(Debug, Clone, PartialEq)]
pub struct BoardRegion {
    /// Half the board's size along x, mm.
    pub half_x_mm: f64,
    /// Half the board's size along y, mm.
    pub half_y_mm: f64,
    /// A centre must lie this far inside the edge, mm.
    pub margin_mm: f64,
    /// The arm's base; elevated things connected to it are the arm.
    pub base: Exclusion,
    /// More discs to leave out.
    pub exclusions: Vec<Exclusion>,
}

impl BoardRegion {
    /// The region `colors.toml` describes: the board centred on the base.
    pub fn from_params(p: &BoardParams) -> BoardRegion {
        BoardRegion {
            half_x_mm: p.size_mm[0] / 2.0,
            half_y_mm: p.size_mm[1] / 2.0,
            margin_mm: p.margin_mm,
            base: Exclusion {
                centre_mm: [0.0, 0.0],
                radius_mm: p.base_exclusion_radius_mm,
            },
            exclusions: Vec::new(),
        }
    }

    /// Whether a block centred at world (x, y) is kept.
    pub fn contains(&self, x_mm: f64, y_mm: f64) -> bool {
        let inside = x_mm.abs() <= self.half_x_mm - self.margin_mm
            && y_mm.abs() <= self.half_y_mm - self.margin_mm;
        let excluded = std::iter::once(&self.base)
            .chain(&self.exclusions)
            .any(|e| (x_mm - e.centre_mm[0]).hypot(y_mm - e.centre_mm[1]) < e.radius_mm);
        inside && !excluded
    }

    /// The board's corners, world mm, on the board surface.
    pub fn corners_mm(&self) -> [[f64; 3]; 4] {
        let (x, y) = (self.half_x_mm, self.half_y_mm);
        [[-x, y, 0.0], [x, y, 0.0], [x, -y, 0.0], [-x, -y, 0.0]]
    }

    /// The image rectangle that holds the board and anything up to `max_height_mm` above
    /// it, clipped to the image; `None` when the board is not in view.
    pub fn pixel_roi(
        &self,
        calib: &CameraCalibration,
        width: u32,
        height: u32,
        max_height_mm: f64,
    ) -> Option<Rect> {
        let mut lo = [f64::INFINITY; 2];
        let mut hi = [f64::NEG_INFINITY; 2];
        for c in self.corners_mm() {
            for z in [0.0, max_height_mm] {
                let px = calib.world_to_pixel([c[0], c[1], z])?;
                for k in 0..2 {
                    lo[k] = lo[k].min(px[k]);
                    hi[k] = hi[k].max(px[k]);
                }
            }
        }
        let x0 = lo[0].floor().max(0.0) as i32;
        let y0 = lo[1].floor().max(0.0) as i32;
        let x1 = (hi[0].ceil() as i32).min(width as i32);
        let y1 = (hi[1].ceil() as i32).min(height as i32);
        (x1 - x0 >= 8 && y1 - y0 >= 8).then(|| Rect::new(x0, y0, x1 - x0, y1 - y0))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keeps_the_board_and_drops_the_base_and_the_outside() {
        let mut r = BoardRegion::from_params(&BoardParams {
            size_mm: [608.0, 603.0],
            margin_mm: 10.0,
            base_exclusion_radius_mm: 50.0,
        });
        assert!(r.contains(150.0, 100.0));
        assert!(r.contains(-290.0, 290.0));
        assert!(!r.contains(-300.0, 0.0), "inside the margin");
        assert!(!r.contains(0.0, 350.0), "off the board");
        assert!(!r.contains(20.0, -30.0), "the arm's base");
        r.exclusions.push(Exclusion {
            centre_mm: [150.0, 100.0],
            radius_mm: 30.0,
        });
        assert!(!r.contains(160.0, 110.0));
    }
}
