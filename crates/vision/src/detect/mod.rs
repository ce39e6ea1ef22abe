//! The block detector: a pure function from one RGB-D [`Frame`], the camera calibration, the
//! colour thresholds and the board region to the blocks on the board.
//!
//! Two passes, then a fusion:
//! 1. **Depth first** ([`height`], [`faces`]): every pixel's height above the board (eq. 4,
//!    eq. 3, the calibration, and a per-frame plane fit that takes out the board's residual
//!    tilt); pixels are binned into stack levels and each level's connected regions are the
//!    top faces of blocks standing out of the board. Things connected to the arm's base are
//!    the arm and are dropped.
//! 2. **The paper's colour pass** ([`color_pass`]): per colour an HSV threshold, erosion,
//!    closing, external contours, the minimum-area rectangle, moments and a size filter.
//! 3. **Fusion** ([`fuse`]): each top face takes the colour that covers most of it (two
//!    colours split it into two blocks); the face's colour region gives the centre, the
//!    orientation and the size filter; world position and the board-region filter follow. A
//!    face no colour covers well is still reported, with its nearest colour and a low
//!    confidence. A colour blob where the depth has no reading (an RGB-only camera, a depth
//!    shadow) is reported on level 1; one where the depth says "flat board" is not a block.

mod color_pass;
mod face_blocks;
mod faces;
mod fuse;
mod geometry;
mod height;
mod morph;
mod outline;
mod pieces;
mod prepare;
mod shift_match;
mod votes;

use prepare::{CameraMaps, DepthGrid, GridCells, ImageSize, WorldFactors};

use super::VisionError;
use super::affine::Affine2;
use super::board::BoardRegion;
use super::calibration::{CameraCalibration, Parallax};
use super::colors::{BlockColour, ColorsConfig};
use super::depth::DepthLut;
use super::extrinsics::Affine3;
use super::frame::Frame;
use opencv::core::{Mat, Rect};
use serde::Serialize;

/// How a block was found.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum FoundBy {
    /// Its top face stands out in depth and its colour covers the face.
    DepthAndColor,
    /// Its top face stands out in depth; no colour covers it well, the colour is a guess.
    Depth,
    /// Only its colour was seen; the depth had no reading there (level 1 assumed).
    Color,
}

/// One block on the board.
#[derive(Debug, Clone, PartialEq)]
pub struct Detection {
    /// Its colour.
    pub color: BlockColour,
    /// Centre of its top face in the RGB image, pixels.
    pub pixel: [f64; 2],
    /// Centre of its top face in the world, mm (z: height of the top face above the board).
    pub world_mm: [f64; 3],
    /// Rotation about the vertical, radians in (-pi/4, pi/4] (a cube looks the same every
    /// quarter turn).
    pub yaw_rad: f64,
    /// Stack level of the block: 1 on the board, 2 on one block, ...
    pub level: u8,
    /// 0 to 1: how sure the detector is of this block and its colour.
    pub confidence: f64,
    /// Which evidence found it.
    pub found_by: FoundBy,
    /// The outline drawn on the overlay, RGB pixels.
    pub contour: Vec<[i32; 2]>,
}

/// Builds the per-calibration state once, then detects on any number of frames of one size.
#[derive(Debug)]
pub struct Detector {
    pub(crate) calib: CameraCalibration,
    pub(crate) colors: ColorsConfig,
    pub(crate) region: BoardRegion,
    pub(crate) width: u32,
    pub(crate) height: u32,
    /// The part of the image that holds the board (everything else is off the board).
    pub(crate) roi: Rect,
    pub(crate) lut: DepthLut,
    /// RGB (6 bits per channel) to colour bits.
    pub(crate) color_lut: Vec<u8>,
    /// Per depth grid cell, the depth pixel registered onto it (`u32::MAX`: none).
    pub(crate) depth_index: Vec<u32>,
    /// How many depth grid cells see the board (at board height).
    pub(crate) board_px: usize,
    /// Per depth grid cell, whether it sees the board (at board height).
    pub(crate) board_cells: Vec<bool>,
    /// Size of the depth grid (every [`height::DEPTH_STEP`]-th ROI pixel in each direction).
    pub(crate) grid_w: usize,
    pub(crate) grid_h: usize,
    pub(crate) to_world: Affine3,
    /// Per ROI pixel at full resolution, the depth pixel registered onto it.
    pub(crate) px_index: Vec<u32>,
    /// World coordinate k of ROI pixel (u, v) at camera depth Z is
    /// `Z * (px_col[k][u] + px_row[k][v]) + to_world.m[k][3]`.
    pub(crate) px_col: [Vec<f32>; 3],
    pub(crate) px_row: [Vec<f32>; 3],
    /// Eq.-3 ray x per grid column and y per grid row.
    pub(crate) ray_x: Vec<f64>,
    pub(crate) ray_y: Vec<f64>,
    pub(crate) focal_px: f64,
    pub(crate) erode_kernel: Mat,
    pub(crate) close_kernel: Mat,
    /// The base disc in grid cells: centre and radius.
    pub(crate) base_px: Option<([f64; 2], f64)>,
    /// RGB pixel to depth pixel for points on the board.
    pub(crate) to_depth: Affine2,
    /// The registration's depth dependence, when the calibration knows it.
    pub(crate) parallax: Option<Parallax>,
}

impl Detector {
    /// Prepares detection on `width` x `height` frames.
    pub fn new(
        calib: &CameraCalibration,
        colors: &ColorsConfig,
        region: &BoardRegion,
        width: u32,
        height: u32,
    ) -> Result<Detector, VisionError> {
        let size = ImageSize { width, height };
        let roi = prepare::board_roi(calib, colors, region, size)?;
        let k = calib.intrinsics;
        let grid = DepthGrid::over(roi);
        let maps = CameraMaps {
            intrinsics: k,
            to_world: calib.camera_to_world(),
            to_depth: prepare::rgb_to_depth(calib)?,
            size,
        };
        let cells = GridCells::map(&grid, &maps, region);
        let world = WorldFactors::over(roi, &maps);
        let d = &colors.detector;
        Ok(Detector {
            px_index: prepare::roi_depth_index(roi, &maps),
            px_col: world.col,
            px_row: world.row,
            grid_w: grid.w,
            grid_h: grid.h,
            board_px: cells.board_px,
            board_cells: cells.board_cells,
            color_lut: color_pass::build_color_lut(colors)?,
            depth_index: cells.depth_index,
            calib: calib.clone(),
            colors: colors.clone(),
            region: region.clone(),
            width,
            height,
            roi,
            lut: DepthLut::new(),
            to_world: maps.to_world,
            ray_x: grid.ray_x(&k),
            ray_y: grid.ray_y(&k),
            focal_px: 0.5 * (k.fx + k.fy),
            erode_kernel: prepare::square_kernel(d.erode_px)?,
            close_kernel: prepare::square_kernel(d.close_px)?,
            base_px: prepare::base_disc_cells(calib, region, roi),
            to_depth: maps.to_depth,
            parallax: calib.registration.parallax,
        })
    }

    /// The image rectangle the detector looks at.
    pub fn roi(&self) -> Rect {
        self.roi
    }

    /// The blocks in one frame, in resistor colour order, then by image row and column.
    pub fn detect(&self, frame: &Frame) -> Result<Vec<Detection>, VisionError> {
        check_frame(frame, self.width, self.height)?;
        let heights = height::HeightMap::compute(self, &frame.depth_raw)?;
        let faces = faces::top_faces(self, &heights);
        let fw = frame.width as usize;
        // Without depth over most of the board (an RGB-only camera, a failed depth stream)
        // the paper's colour-only detector finds the blocks over the whole board; with depth
        // colour is only looked at around the faces.
        let (bits, blobs) = if heights.coverage < MIN_DEPTH_COVERAGE {
            let bits = color_pass::color_bits(self, &frame.rgb, fw);
            let blobs = color_pass::paper_blobs(self, &bits)?;
            (bits, blobs)
        } else {
            let windows = faces.iter().map(|f| fuse::face_window(self, f));
            (
                color_pass::color_bits_in(self, &frame.rgb, fw, windows),
                Vec::new(),
            )
        };
        let evidence = fuse::FrameEvidence {
            hm: &heights,
            bits: &bits,
            frame,
        };
        let mut samples = Vec::new();
        let mut out = fuse::fuse(self, &evidence, &blobs, &faces, self.parallax, &mut samples)?;
        // Without a known parallax, the faces were each slid onto their colour; when there
        // are faces above the first level (where the parallax reaches a pixel) and the faces
        // agree on a parallax, those faces are done again with it (to a fraction of a pixel,
        // and for faces whose colour alone could not place them).
        let high: Vec<faces::Face> = faces.iter().filter(|f| f.level >= 2).cloned().collect();
        if self.parallax.is_none()
            && !high.is_empty()
            && let Some(p) = fuse::estimate_parallax(self, &samples)
        {
            // First-level faces keep their own alignment (the parallax moves them by less
            // than a pixel); the higher ones are done again.
            out.retain(|d| d.level < 2);
            out.extend(fuse::fuse(
                self,
                &evidence,
                &[],
                &high,
                Some(p),
                &mut Vec::new(),
            )?);
        }
        sort(&mut out);
        Ok(out)
    }

    /// The paper's detector alone (colour only, every block assumed on level 1), for
    /// comparison and for cameras without depth.
    pub fn detect_color_only(&self, frame: &Frame) -> Result<Vec<Detection>, VisionError> {
        check_frame(frame, self.width, self.height)?;
        let mut blank = frame.clone();
        blank.depth_raw.iter_mut().for_each(|d| *d = 0);
        let heights = height::HeightMap::compute(self, &blank.depth_raw)?;
        let bits = color_pass::color_bits(self, &frame.rgb, frame.width as usize);
        let blobs = color_pass::paper_blobs(self, &bits)?;
        let evidence = fuse::FrameEvidence {
            hm: &heights,
            bits: &bits,
            frame,
        };
        let mut out = fuse::fuse(self, &evidence, &blobs, &[], self.parallax, &mut Vec::new())?;
        sort(&mut out);
        Ok(out)
    }

    /// How far (RGB pixels) the registration puts a point at camera depth `z_mm` from where
    /// the board-level affine does; `None` when that is under a tenth of a pixel or unknown.
    pub(crate) fn parallax_shift_px(&self, z_mm: f64) -> Option<[f64; 2]> {
        shift_px(self.parallax, z_mm)
    }

    /// The depth-image index of the depth pixel that shows RGB pixel (u, v) (full image)
    /// when the surface there is at camera depth `z_mm` (board-level map shifted back by
    /// the parallax); `u32::MAX` outside the depth image.
    pub(crate) fn depth_index_at(&self, u: f64, v: f64, shift: [f64; 2]) -> u32 {
        let size = ImageSize {
            width: self.width,
            height: self.height,
        };
        prepare::depth_pixel_index(&self.to_depth, size, u - shift[0], v - shift[1])
    }

    /// How far (pixels) a depth face may sit from its colour: the configured slack for
    /// what the affine cannot register at stack height, one pixel (the rounding to depth
    /// pixels) when the parallax is known.
    pub(crate) fn registration_slack_px(&self, parallax: Option<Parallax>) -> usize {
        let slack = usize::from(self.colors.detector.registration_slack_px);
        if parallax.is_some() {
            slack.min(1)
        } else {
            slack
        }
    }

    /// Height of the camera above the board, mm.
    pub(crate) fn camera_height_mm(&self) -> f64 {
        self.to_world.apply([0.0, 0.0, 0.0])[2].max(100.0)
    }
}

/// The shift `parallax` gives a point at camera depth `z_mm`, when a tenth of a pixel or more.
pub(crate) fn shift_px(parallax: Option<Parallax>, z_mm: f64) -> Option<[f64; 2]> {
    let s = parallax?.shift_px(z_mm);
    (s[0].hypot(s[1]) >= 0.1).then_some(s)
}

/// Share of the board's pixels with a depth reading below which depth is not trusted.
const MIN_DEPTH_COVERAGE: f64 = 0.5;

fn sort(out: &mut [Detection]) {
    {
        out.sort_by(|a, b| {
            (a.color, a.pixel[1] as i64, a.pixel[0] as i64).cmp(&(
                b.color,
                b.pixel[1] as i64,
                b.pixel[0] as i64,
            ))
        });
    }
}

/// Detects the blocks in one frame (builds a [`Detector`] for it; keep one to detect on many
/// frames).
pub fn detect_blocks(
    frame: &Frame,
    calib: &CameraCalibration,
    colors: &ColorsConfig,
    region: &BoardRegion,
) -> Result<Vec<Detection>, VisionError> {
    Detector::new(calib, colors, region, frame.width, frame.height)?.detect(frame)
}

/// Checks a frame's buffers match its size and the detector's.
fn check_frame(frame: &Frame, width: u32, height: u32) -> Result<(), VisionError> {
    let n = (frame.width as usize) * (frame.height as usize);
    if frame.rgb.len() != n * 3 || frame.depth_raw.len() != n {
        return Err(VisionError::BadImage {
            what: "frame",
            expected: format!(
                "{} RGB bytes and {} depth values for {}x{}",
                n * 3,
                n,
                frame.width,
                frame.height
            ),
            got: format!(
                "{} RGB bytes and {} depth values",
                frame.rgb.len(),
                frame.depth_raw.len()
            ),
        });
    }
    if frame.width != width || frame.height != height {
        return Err(VisionError::BadImage {
            what: "frame",
            expected: format!("{width}x{height} (the size the detector was made for)"),
            got: format!("{}x{}", frame.width, frame.height),
        });
    }
    Ok(())
}
