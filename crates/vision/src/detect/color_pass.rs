//! Colour: the HSV thresholds of every colour, evaluated once per frame pixel through a
//! lookup table, and the paper's blob detector (Algorithm 1: threshold, erosion, closing,
//! external contours, minimum-area rectangle, moments, size filter).
//!
//! The table maps RGB quantised to 6 bits per channel (262 144 cells, 256 KiB) to a byte
//! whose bit `c` says "inside colour `c`'s thresholds". It is built with OpenCV's own RGB to
//! HSV conversion and `inRange` on the centre of every cell, so it applies exactly the
//! configured HSV boxes (within the quantisation: under one hue unit on block colours), at a
//! table look-up per pixel instead of a colour conversion and eight thresholds. One rule on
//! top of the boxes: black is the absence of colour, so a cell inside black's boxes and
//! another colour's is that other colour (a coloured face in a shadow is dark, but keeps its
//! hue and saturation).

use super::Detector;
use crate::colors::{BlockColour, ColorsConfig};
use crate::hsv::hsv_ranges_mask;
use crate::{CvContext, VisionError};
use opencv::core::{Mat, Point, Rect, RotatedRect, Vec3b, Vector};
use opencv::imgproc;
use opencv::prelude::*;

/// Bits kept per RGB channel in the table.
const LUT_BITS: u32 = 6;

/// The colour table: `lut[index(r, g, b)]` has bit `c` set when colour `c` matches.
pub(crate) fn build_color_lut(colors: &ColorsConfig) -> Result<Vec<u8>, VisionError> {
    let n = 1usize << LUT_BITS;
    let half = 1u8 << (7 - LUT_BITS);
    // Every cell centre as one pixel of an n*n x n image.
    let mut rgb = Vec::with_capacity(n * n * n * 3);
    for r in 0..n {
        for g in 0..n {
            for b in 0..n {
                for c in [r, g, b] {
                    rgb.push(((c as u8) << (8 - LUT_BITS)) | half);
                }
            }
        }
    }
    let img = Mat::new_rows_cols_with_bytes::<Vec3b>((n * n) as i32, n as i32, &rgb)
        .doing("wrapping the colour table")?;
    let mut hsv = Mat::default();
    imgproc::cvt_color_def(&img, &mut hsv, imgproc::COLOR_RGB2HSV)
        .doing("converting the colour table to HSV")?;
    let mut lut = vec![0u8; n * n * n];
    let mut mask = Mat::default();
    for color in BlockColour::ALL {
        hsv_ranges_mask(&hsv, colors.ranges(color), &mut mask)?;
        let bit = 1u8 << color.index();
        let data = mask.data_bytes().doing("reading the colour table")?;
        for (cell, &m) in lut.iter_mut().zip(data) {
            if m != 0 {
                *cell |= bit;
            }
        }
    }
    // Black is the absence of colour: a dark pixel whose hue and saturation still match a
    // colour (a coloured face in shadow) is that colour, not black.
    let black = 1u8 << BlockColour::Black.index();
    for cell in &mut lut {
        if *cell & !black != 0 {
            *cell &= !black;
        }
    }
    Ok(lut)
}

/// Index of an RGB pixel in the colour table.
#[inline]
fn lut_index(p: &[u8]) -> usize {
    let s = 8 - LUT_BITS;
    (usize::from(p[0] >> s) << (2 * LUT_BITS))
        | (usize::from(p[1] >> s) << LUT_BITS)
        | usize::from(p[2] >> s)
}

/// Per ROI pixel, bit `c` set when the pixel is inside colour `c`'s thresholds.
pub(crate) fn color_bits(det: &Detector, rgb: &[u8], frame_width: usize) -> Vec<u8> {
    let (x0, y0) = (det.roi.x as usize, det.roi.y as usize);
    let (w, h) = (det.roi.width as usize, det.roi.height as usize);
    let mut bits = Vec::with_capacity(w * h);
    for v in 0..h {
        let row = ((y0 + v) * frame_width + x0) * 3;
        bits.extend(
            rgb[row..row + 3 * w]
                .chunks_exact(3)
                .map(|p| det.color_lut[lut_index(p)]),
        );
    }
    bits
}

/// [`color_bits`] filled only inside some windows (ROI rectangles); 0 elsewhere.
pub(crate) fn color_bits_in(
    det: &Detector,
    rgb: &[u8],
    frame_width: usize,
    windows: impl Iterator<Item = Rect>,
) -> Vec<u8> {
    let (x0, y0) = (det.roi.x as usize, det.roi.y as usize);
    let rw = det.roi.width as usize;
    let mut bits = vec![0u8; rw * det.roi.height as usize];
    for r in windows {
        let (wx, ww) = (r.x as usize, r.width as usize);
        for v in r.y as usize..(r.y + r.height) as usize {
            let src = ((y0 + v) * frame_width + x0 + wx) * 3;
            let dst = &mut bits[v * rw + wx..v * rw + wx + ww];
            for (b, p) in dst.iter_mut().zip(rgb[src..src + 3 * ww].chunks_exact(3)) {
                *b = det.color_lut[lut_index(p)];
            }
        }
    }
    bits
}

/// One colour blob the paper's pass kept.
#[derive(Debug, Clone)]
pub(crate) struct ColorBlob {
    pub color: BlockColour,
    /// Outline, ROI pixels.
    pub contour: Vector<Point>,
    /// Centre from the moments, ROI pixels.
    pub centroid: [f64; 2],
    /// Area from the moments, pixels.
    pub area_px: f64,
    /// Minimum-area rectangle, ROI pixels.
    pub rect: RotatedRect,
    /// Bounding box, ROI pixels.
    pub bbox: Rect,
}

/// The mask of one colour in `bits` (laid out `w` x `h`), after the paper's erosion and
/// closing.
pub(crate) fn cleaned_mask(
    det: &Detector,
    bits: &[u8],
    w: usize,
    h: usize,
    color: BlockColour,
) -> Result<Mat, VisionError> {
    let bit = 1u8 << color.index();
    let raw: Vec<u8> = bits
        .iter()
        .map(|b| if b & bit != 0 { 255 } else { 0 })
        .collect();
    let raw = Mat::new_rows_cols_with_data::<u8>(h as i32, w as i32, &raw)
        .doing("wrapping a colour mask")?;
    let mut eroded = Mat::default();
    imgproc::erode_def(&raw, &mut eroded, &det.erode_kernel).doing("eroding a colour mask")?;
    let mut closed = Mat::default();
    imgproc::morphology_ex_def(
        &eroded,
        &mut closed,
        imgproc::MORPH_CLOSE,
        &det.close_kernel,
    )
    .doing("closing a colour mask")?;
    Ok(closed)
}

/// The paper's Algorithm 1 over the whole board: every colour's blobs that pass the size
/// filter (sides from 60 % of the smallest face on the board to 160 % of the largest at the
/// top of the highest stack).
pub(crate) fn paper_blobs(det: &Detector, bits: &[u8]) -> Result<Vec<ColorBlob>, VisionError> {
    let d = &det.colors.detector;
    let (w, h) = (det.roi.width as usize, det.roi.height as usize);
    let cam_z = det.camera_height_mm();
    let top_z = (cam_z - f64::from(d.max_level) * d.block_size_mm).max(50.0);
    let min_side_px = 0.6 * d.min_face_side_mm * det.focal_px / cam_z;
    let max_side_px = 1.6 * d.max_face_side_mm * det.focal_px / top_z;
    let mut blobs = Vec::new();
    for color in BlockColour::ALL {
        let mask = cleaned_mask(det, bits, w, h, color)?;
        let mut contours = Vector::<Vector<Point>>::new();
        imgproc::find_contours_def(
            &mask,
            &mut contours,
            imgproc::RETR_EXTERNAL,
            // Every boundary pixel: the pose is taken from the outline's edges.
            imgproc::CHAIN_APPROX_NONE,
        )
        .doing("finding colour contours")?;
        for contour in contours {
            let m = imgproc::moments(&contour, false).doing("taking moments")?;
            if m.m00 < min_side_px * min_side_px {
                continue;
            }
            let rect = imgproc::min_area_rect(&contour).doing("fitting a rectangle")?;
            let (a, b) = (f64::from(rect.size.width), f64::from(rect.size.height));
            if a.min(b) < min_side_px || a.max(b) > max_side_px {
                continue;
            }
            let bbox = imgproc::bounding_rect(&contour).doing("bounding a contour")?;
            blobs.push(ColorBlob {
                color,
                centroid: [m.m10 / m.m00, m.m01 / m.m00],
                area_px: m.m00,
                contour,
                rect,
                bbox,
            });
        }
    }
    Ok(blobs)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::hsv::{HsvRange, hsv_mask};

    #[test]
    fn table_agrees_with_opencv_thresholds_on_block_colours() {
        let text = std::fs::read_to_string(concat!(
            concat!(env!("CARGO_MANIFEST_DIR"), "/../.."),
            "/calibration/colors.toml"
        ))
        .unwrap();
        let colors: ColorsConfig = toml::from_str(&text).unwrap();
        let lut = build_color_lut(&colors).unwrap();
        // Saturated colours away from range borders: the table and a direct threshold agree.
        let samples: [([u8; 3], BlockColour); 4] = [
            ([230, 200, 30], BlockColour::Yellow),
            ([40, 90, 170], BlockColour::Blue),
            ([200, 90, 20], BlockColour::Orange),
            ([25, 25, 30], BlockColour::Black),
        ];
        for (rgb, want) in samples {
            let bits = lut[lut_index(&rgb)];
            assert!(bits & (1 << want.index()) != 0, "{rgb:?} not {want}");
            let bgr = Mat::new_rows_cols_with_default(
                1,
                1,
                opencv::core::CV_8UC3,
                opencv::core::Scalar::new(
                    f64::from(rgb[2]),
                    f64::from(rgb[1]),
                    f64::from(rgb[0]),
                    0.0,
                ),
            )
            .unwrap();
            for c in BlockColour::ALL {
                let direct = colors.ranges(c).iter().any(|r: &HsvRange| {
                    *hsv_mask(&bgr, r).unwrap().at_2d::<u8>(0, 0).unwrap() != 0
                });
                assert_eq!(direct, bits & (1 << c.index()) != 0, "{rgb:?} {c}");
            }
        }
    }
}
