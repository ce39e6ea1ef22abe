//! The blocks of one colour inside a depth face that several touching blocks share.
//!
//! Touching blocks on one level make one depth face, which colour splits into blocks. Two
//! blocks of the same colour in it (a pyramid row of red, blue, red) are two regions of that
//! colour, and two of them side by side are one region as long as two blocks: each is a block
//! of its own.

use super::geometry::{Shape, outlines, shape_of};
use crate::{CvContext, VisionError};
use opencv::core::{Mat, Point, Rect, Scalar};
use opencv::imgproc;
use opencv::prelude::*;

/// A region at most this many faces wide across a row (side faces and blur widen it).
const MAX_ROW_WIDTH_FACES: f64 = 1.35;
/// A region at least this many faces long is a row of touching blocks.
pub(crate) const MIN_ROW_LENGTH_FACES: f64 = 1.6;
/// The most blocks one region is cut into.
const MAX_ROW_BLOCKS: usize = 6;

/// Every region of `mask` (laid on `ebox`) of at least `min_area_px`, largest first, with
/// each row of touching blocks (`side_px` a block's face) cut into its blocks.
pub(crate) fn pieces(
    mask: &[u8],
    ebox: Rect,
    side_px: f64,
    min_area_px: f64,
) -> Result<Vec<Shape>, VisionError> {
    let mut out = Vec::new();
    for region in regions(mask, ebox)? {
        let Some(shape) = shape_of(&region, ebox)? else {
            continue;
        };
        if shape.area_px < min_area_px {
            continue;
        }
        let cut = cut_row(&region, ebox, &shape, side_px, min_area_px)?;
        if cut.is_empty() {
            out.push(shape);
        } else {
            out.extend(cut);
        }
    }
    out.sort_by(|a, b| b.area_px.total_cmp(&a.area_px));
    Ok(out)
}

/// Each connected region of `mask` as a mask of its own.
fn regions(mask: &[u8], ebox: Rect) -> Result<Vec<Vec<u8>>, VisionError> {
    let contours = outlines(mask, ebox, Point::new(0, 0))?;
    let mut out = Vec::with_capacity(contours.len());
    for i in 0..contours.len() {
        let mut filled = Mat::zeros(ebox.height, ebox.width, opencv::core::CV_8UC1)
            .doing("making a region mask")?
            .to_mat()
            .doing("making a region mask")?;
        imgproc::draw_contours(
            &mut filled,
            &contours,
            i as i32,
            Scalar::all(1.0),
            imgproc::FILLED,
            imgproc::LINE_8,
            &opencv::core::no_array(),
            0,
            Point::new(0, 0),
        )
        .doing("filling a colour region")?;
        let data = filled.data_bytes().doing("reading a region mask")?;
        // Holes inside the outline (a highlight the closing left) stay holes.
        out.push(
            data.iter()
                .zip(mask)
                .map(|(f, m)| f & u8::from(*m != 0))
                .collect(),
        );
    }
    Ok(out)
}

/// A region as long as `k` faces and one face wide, cut across its length into `k` equal
/// blocks, each holding at least `min_area_px` of the colour; nothing when it is not such a
/// row. A piece with less is no block: the colour there is a sliver (of a block below seen
/// between two above, or of a side face) that made the region long, and a block made of it
/// would be a block where there is none.
fn cut_row(
    region: &[u8],
    ebox: Rect,
    shape: &Shape,
    side_px: f64,
    min_area_px: f64,
) -> Result<Vec<Shape>, VisionError> {
    let ext = shape.extents_px();
    let (long, wide) = if ext[0] >= ext[1] {
        (0, ext[1])
    } else {
        (1, ext[0])
    };
    let length = ext[long];
    if length < MIN_ROW_LENGTH_FACES * side_px || wide > MAX_ROW_WIDTH_FACES * side_px {
        return Ok(Vec::new());
    }
    let k = ((length / side_px).round() as usize).clamp(2, MAX_ROW_BLOCKS);
    let y = shape.yaw_img_rad;
    let axis = if long == 0 {
        [y.cos(), y.sin()]
    } else {
        [-y.sin(), y.cos()]
    };
    // Along the axis in ROI pixels, as the outline's extents count them.
    let along = |u: usize, v: usize| {
        (u as f64 + f64::from(ebox.x)) * axis[0] + (v as f64 + f64::from(ebox.y)) * axis[1]
    };
    let lo = shape
        .contour
        .iter()
        .map(|p| f64::from(p[0]) * axis[0] + f64::from(p[1]) * axis[1])
        .fold(f64::INFINITY, f64::min)
        - 0.5;
    let step = length / k as f64;
    let ew = ebox.width as usize;
    let mut out = Vec::with_capacity(k);
    for j in 0..k {
        let (a, b) = (lo + j as f64 * step, lo + (j + 1) as f64 * step);
        let piece: Vec<u8> = region
            .iter()
            .enumerate()
            .map(|(i, &m)| {
                let t = along(i % ew, i / ew);
                u8::from(m != 0 && t >= a && t < b)
            })
            .collect();
        if let Some(s) = shape_of(&piece, ebox)?
            && s.area_px >= min_area_px
        {
            out.push(s);
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A `w` x `h` window with filled axis-aligned rectangles (x0, y0, x1, y1) exclusive.
    fn mask_with(w: usize, h: usize, rects: &[(usize, usize, usize, usize)]) -> Vec<u8> {
        let mut m = vec![0u8; w * h];
        for &(x0, y0, x1, y1) in rects {
            for v in y0..y1 {
                for u in x0..x1 {
                    m[v * w + u] = 1;
                }
            }
        }
        m
    }

    fn centre(s: &Shape) -> [f64; 2] {
        let n = s.contour.len() as f64;
        let sx: f64 = s.contour.iter().map(|p| f64::from(p[0])).sum();
        let sy: f64 = s.contour.iter().map(|p| f64::from(p[1])).sum();
        [sx / n, sy / n]
    }

    #[test]
    fn two_separate_regions_are_two_blocks_largest_first() {
        let (w, h) = (120, 40);
        let m = mask_with(w, h, &[(5, 10, 27, 32), (70, 10, 94, 34)]);
        let ebox = Rect::new(100, 50, w as i32, h as i32);
        let got = pieces(&m, ebox, 23.0, 0.4 * 23.0 * 23.0).unwrap();
        assert_eq!(got.len(), 2);
        assert!(got[0].area_px > got[1].area_px);
        // Contours are in ROI pixels (offset by the window).
        let c = centre(&got[0]);
        assert!((c[0] - (100.0 + 81.5)).abs() < 1.0, "{c:?}");
    }

    #[test]
    fn a_region_as_long_as_two_faces_is_cut_in_two() {
        let (w, h) = (120, 40);
        // Two 23 px faces touching, and a speck too small to be a block.
        let m = mask_with(w, h, &[(10, 8, 56, 31), (100, 5, 104, 9)]);
        let ebox = Rect::new(0, 0, w as i32, h as i32);
        let got = pieces(&m, ebox, 23.0, 0.4 * 23.0 * 23.0).unwrap();
        assert_eq!(
            got.len(),
            2,
            "{:?}",
            got.iter().map(centre).collect::<Vec<_>>()
        );
        let mut xs: Vec<f64> = got.iter().map(|s| centre(s)[0]).collect();
        xs.sort_by(f64::total_cmp);
        assert!(
            (xs[0] - 21.0).abs() < 1.5 && (xs[1] - 44.0).abs() < 1.5,
            "{xs:?}"
        );
        for s in &got {
            let e = s.extents_px();
            assert!(
                (e[0] - 23.0).abs() <= 1.5 && (e[1] - 23.0).abs() <= 1.5,
                "{e:?}"
            );
        }
    }

    #[test]
    fn a_row_whose_second_face_is_a_sliver_is_one_block_not_two() {
        let (w, h) = (120, 40);
        // One 23 px face and, joined to it, a sparse comb of colour another face long (a
        // block below seen between the blocks above it): the region is two faces long.
        let mut rects = vec![(10, 8, 33, 31)];
        for k in 0..6 {
            rects.push((33 + 4 * k, 8, 34 + 4 * k, 31));
        }
        rects.push((33, 18, 56, 20));
        let m = mask_with(w, h, &rects);
        let ebox = Rect::new(0, 0, w as i32, h as i32);
        let min_area = 0.4 * 23.0 * 23.0;
        let got = pieces(&m, ebox, 23.0, min_area).unwrap();
        assert_eq!(
            got.len(),
            1,
            "{:?}",
            got.iter()
                .map(|s| (centre(s), s.area_px))
                .collect::<Vec<_>>()
        );
        assert!(got[0].area_px >= min_area, "{}", got[0].area_px);
        assert!(
            (centre(&got[0])[0] - 21.0).abs() < 1.5,
            "{:?}",
            centre(&got[0])
        );
    }

    #[test]
    fn one_face_and_a_wide_region_stay_whole() {
        let (w, h) = (120, 60);
        // One face (slightly long from blur), and a 2 x 2 square of faces: not a row.
        let m = mask_with(w, h, &[(2, 2, 32, 26), (50, 4, 96, 50)]);
        let ebox = Rect::new(0, 0, w as i32, h as i32);
        let got = pieces(&m, ebox, 23.0, 0.4 * 23.0 * 23.0).unwrap();
        assert_eq!(got.len(), 2);
    }
}
