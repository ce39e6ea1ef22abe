//! What [`Detector::new`](super::Detector::new) works out once per calibration and image
//! size, step by step: the part of the image that holds the board, the depth grid and its
//! rays, which grid cells see the board, the RGB-to-depth pixel maps, the per-pixel world
//! factors, the base disc and the morphology kernels.

use super::height::DEPTH_STEP;
use crate::affine::Affine2;
use crate::board::BoardRegion;
use crate::calibration::CameraCalibration;
use crate::colors::ColorsConfig;
use crate::extrinsics::Affine3;
use crate::intrinsics::Intrinsics;
use crate::{CvContext, VisionError};
use opencv::core::{Mat, Point, Rect, Size};
use opencv::imgproc;

/// The size of the frames a detector is made for, pixels.
#[derive(Debug, Clone, Copy)]
pub(super) struct ImageSize {
    pub width: u32,
    pub height: u32,
}

/// The part of the image that holds the board, with room for the highest stack the colours
/// configuration allows (one block above `max_level`).
pub(super) fn board_roi(
    calib: &CameraCalibration,
    colors: &ColorsConfig,
    region: &BoardRegion,
    size: ImageSize,
) -> Result<Rect, VisionError> {
    let d = &colors.detector;
    let max_h = f64::from(d.max_level) * d.block_size_mm + d.block_size_mm;
    let ImageSize { width, height } = size;
    region
        .pixel_roi(calib, width, height, max_h)
        .ok_or_else(|| VisionError::BadImage {
            what: "calibration",
            expected: format!("a board that projects into the {width}x{height} image"),
            got: "a board outside the image: the calibration does not fit this camera".into(),
        })
}

/// RGB pixel to depth pixel for points on the board: the inverse of the calibration's
/// depth-to-RGB registration.
pub(super) fn rgb_to_depth(calib: &CameraCalibration) -> Result<Affine2, VisionError> {
    let to_rgb = calib.registration.depth_to_rgb;
    to_rgb.inverse().ok_or_else(|| VisionError::BadImage {
        what: "calibration",
        expected: "an invertible depth-to-RGB registration".into(),
        got: format!("{:?}", to_rgb.m),
    })
}

/// The camera model and the maps every per-pixel table is made from.
pub(super) struct CameraMaps {
    pub intrinsics: Intrinsics,
    /// Camera frame to world, mm.
    pub to_world: Affine3,
    /// RGB pixel to depth pixel at board level.
    pub to_depth: Affine2,
    pub size: ImageSize,
}

impl CameraMaps {
    /// The depth-image index of the depth pixel registered onto RGB pixel (u, v) (full
    /// image); `u32::MAX` outside the depth image.
    pub fn depth_index(&self, u: f64, v: f64) -> u32 {
        depth_pixel_index(&self.to_depth, self.size, u, v)
    }

    /// Whether the ray of RGB pixel (u, v) meets the board plane (world z = 0) inside the
    /// board. World z is linear in the camera depth along a ray, so two points on it say
    /// where.
    fn sees_board(&self, region: &BoardRegion, u: f64, v: f64) -> bool {
        let (k, to_world) = (self.intrinsics, self.to_world);
        let d0 = to_world.apply(k.pixel_to_camera(u, v, 0.0));
        let d1 = to_world.apply(k.pixel_to_camera(u, v, 1000.0));
        let dz = d1[2] - d0[2];
        if dz.abs() > 1e-12 {
            let t = -d0[2] / dz;
            let (x, y) = (d0[0] + t * (d1[0] - d0[0]), d0[1] + t * (d1[1] - d0[1]));
            x.abs() <= region.half_x_mm && y.abs() <= region.half_y_mm
        } else {
            false
        }
    }
}

/// The depth-image index of the depth pixel that `to_depth` puts RGB pixel (u, v) on,
/// rounded to the nearest; `u32::MAX` outside the depth image.
pub(super) fn depth_pixel_index(to_depth: &Affine2, size: ImageSize, u: f64, v: f64) -> u32 {
    let p = to_depth.apply([u, v]);
    let (du, dv) = (p[0].round(), p[1].round());
    let ImageSize { width, height } = size;
    if du >= 0.0 && dv >= 0.0 && du < f64::from(width) && dv < f64::from(height) {
        (dv as u32) * width + du as u32
    } else {
        u32::MAX
    }
}

/// Depth is worked on a grid of every [`DEPTH_STEP`]-th ROI pixel in each direction: the
/// Kinect's depth is blurrier than that, and a quarter of the pixels is a quarter of the time.
pub(super) struct DepthGrid {
    roi: Rect,
    /// Cells per row.
    pub w: usize,
    /// Rows of cells.
    pub h: usize,
}

impl DepthGrid {
    /// The grid over `roi` (a last, partial step of pixels still makes a cell).
    pub fn over(roi: Rect) -> Self {
        let step = DEPTH_STEP as i32;
        DepthGrid {
            roi,
            w: ((roi.width + step - 1) / step) as usize,
            h: ((roi.height + step - 1) / step) as usize,
        }
    }

    /// Image column of grid column `i`.
    fn u(&self, i: usize) -> f64 {
        f64::from(self.roi.x) + (i * DEPTH_STEP) as f64
    }

    /// Image row of grid row `j`.
    fn v(&self, j: usize) -> f64 {
        f64::from(self.roi.y) + (j * DEPTH_STEP) as f64
    }

    /// Eq.-3 ray x per grid column.
    pub fn ray_x(&self, k: &Intrinsics) -> Vec<f64> {
        (0..self.w).map(|i| k.ray(self.u(i), 0.0)[0]).collect()
    }

    /// Eq.-3 ray y per grid row.
    pub fn ray_y(&self, k: &Intrinsics) -> Vec<f64> {
        (0..self.h).map(|j| k.ray(0.0, self.v(j))[1]).collect()
    }
}

/// Per depth grid cell, row by row: the depth pixel registered onto it and whether it sees
/// the board (at board height).
pub(super) struct GridCells {
    /// `u32::MAX`: no depth pixel.
    pub depth_index: Vec<u32>,
    pub board_cells: Vec<bool>,
    /// How many cells see the board.
    pub board_px: usize,
}

impl GridCells {
    /// Maps every cell of `grid`.
    pub fn map(grid: &DepthGrid, maps: &CameraMaps, region: &BoardRegion) -> Self {
        let mut depth_index = Vec::with_capacity(grid.w * grid.h);
        let mut board_px = 0usize;
        let mut board_cells = Vec::with_capacity(grid.w * grid.h);
        for j in 0..grid.h {
            for i in 0..grid.w {
                let (u, v) = (grid.u(i), grid.v(j));
                depth_index.push(maps.depth_index(u, v));
                let on_board = maps.sees_board(region, u, v);
                board_px += usize::from(on_board);
                board_cells.push(on_board);
            }
        }
        GridCells {
            depth_index,
            board_cells,
            board_px,
        }
    }
}

/// Per ROI pixel at full resolution, row by row, the depth pixel registered onto it.
pub(super) fn roi_depth_index(roi: Rect, maps: &CameraMaps) -> Vec<u32> {
    let mut px_index = Vec::with_capacity((roi.width * roi.height) as usize);
    for v in roi.y..roi.y + roi.height {
        for u in roi.x..roi.x + roi.width {
            px_index.push(maps.depth_index(f64::from(u), f64::from(v)));
        }
    }
    px_index
}

/// World coordinate k of ROI pixel (u, v) at camera depth Z is
/// `Z * (col[k][u] + row[k][v]) + to_world.m[k][3]`: the two per-axis tables.
pub(super) struct WorldFactors {
    /// Per ROI column.
    pub col: [Vec<f32>; 3],
    /// Per ROI row.
    pub row: [Vec<f32>; 3],
}

impl WorldFactors {
    /// The tables over `roi`.
    pub fn over(roi: Rect, maps: &CameraMaps) -> Self {
        let (k, m) = (maps.intrinsics, maps.to_world.m);
        WorldFactors {
            col: [0, 1, 2].map(|r| {
                (roi.x..roi.x + roi.width)
                    .map(|u| (m[r][0] * k.ray(f64::from(u), 0.0)[0]) as f32)
                    .collect()
            }),
            row: [0, 1, 2].map(|r| {
                (roi.y..roi.y + roi.height)
                    .map(|v| (m[r][1] * k.ray(0.0, f64::from(v))[1] + m[r][2]) as f32)
                    .collect()
            }),
        }
    }
}

/// The arm's base disc in grid cells: centre and radius; `None` without a base or when it
/// does not project.
pub(super) fn base_disc_cells(
    calib: &CameraCalibration,
    region: &BoardRegion,
    roi: Rect,
) -> Option<([f64; 2], f64)> {
    let base = region.base;
    if base.radius_mm > 0.0 {
        let [x, y] = base.centre_mm;
        let centre = calib.world_to_pixel([x, y, 0.0]);
        let edge = calib.world_to_pixel([x + base.radius_mm, y, 0.0]);
        centre.zip(edge).map(|(c, e)| {
            let g = DEPTH_STEP as f64;
            (
                [(c[0] - f64::from(roi.x)) / g, (c[1] - f64::from(roi.y)) / g],
                (e[0] - c[0]).hypot(e[1] - c[1]) / g,
            )
        })
    } else {
        None
    }
}

/// A square morphology kernel of side `n` pixels (at least 1).
pub(super) fn square_kernel(n: u8) -> Result<Mat, VisionError> {
    let n = i32::from(n.max(1));
    imgproc::get_structuring_element(imgproc::MORPH_RECT, Size::new(n, n), Point::new(-1, -1))
        .doing("making a morphology kernel")
}
