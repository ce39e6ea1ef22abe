//! A block's pose from its outline: the edge orientation (yaw), the top face's centre from
//! its outer edges, the size and board-region filters, the world pose and the confidence.

use super::{Detection, Detector, FoundBy};
use crate::colors::BlockColour;
use crate::{CvContext, VisionError};
use opencv::core::{Mat, Point, Rect, RotatedRect, Vector};
use opencv::imgproc;
use std::f64::consts::FRAC_PI_4;

/// A block's outline and pose in the image.
pub(crate) struct Shape {
    /// Outline, ROI pixels.
    pub contour: Vec<[i32; 2]>,
    pub rect: RotatedRect,
    pub area_px: f64,
    /// Orientation of the face's edges in the image, radians in (-pi/4, pi/4].
    pub yaw_img_rad: f64,
}

impl Shape {
    /// The outline's extent along its two edge directions, pixels (pixel centres plus the
    /// half pixel the region reaches beyond them on each side).
    pub fn extents_px(&self) -> [f64; 2] {
        let y = self.yaw_img_rad;
        [[y.cos(), y.sin()], [-y.sin(), y.cos()]].map(|axis| {
            let (lo, hi) =
                self.contour
                    .iter()
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
                        let t = f64::from(p[0]) * axis[0] + f64::from(p[1]) * axis[1];
                        (lo.min(t), hi.max(t))
                    });
            hi - lo + 1.0
        })
    }
}

/// What is known about one block before the filters.
pub(crate) struct Candidate {
    pub color: BlockColour,
    pub found_by: FoundBy,
    pub shape: Shape,
    pub level: u8,
    /// Camera depth of the top face, mm.
    pub z_mm: f64,
    /// Height of the top face above the board, mm.
    pub h_mm: f64,
    /// 0-1 from the colour evidence.
    pub color_score: f64,
    pub expected_side_px: f64,
}

/// The outer outlines of the regions in a mask laid on `ebox`, their points moved by
/// `offset`.
pub(crate) fn outlines(
    mask: &[u8],
    ebox: Rect,
    offset: Point,
) -> Result<Vector<Vector<Point>>, VisionError> {
    let m = Mat::new_rows_cols_with_data::<u8>(ebox.height, ebox.width, mask)
        .doing("wrapping a region")?;
    let mut contours = Vector::<Vector<Point>>::new();
    imgproc::find_contours(
        &m,
        &mut contours,
        imgproc::RETR_EXTERNAL,
        imgproc::CHAIN_APPROX_NONE,
        offset,
    )
    .doing("outlining a region")?;
    Ok(contours)
}

/// Outline, rectangle and edge orientation of the largest region in a mask laid on `ebox`.
pub(crate) fn shape_of(mask: &[u8], ebox: Rect) -> Result<Option<Shape>, VisionError> {
    let contours = outlines(mask, ebox, Point::new(ebox.x, ebox.y))?;
    let mut best: Option<(f64, Vector<Point>)> = None;
    for c in contours {
        let a = imgproc::contour_area(&c, false).doing("measuring a region")?;
        if best.as_ref().is_none_or(|(ba, _)| a > *ba) {
            best = Some((a, c));
        }
    }
    let Some((area_px, c)) = best else {
        return Ok(None);
    };
    if c.len() < 5 {
        return Ok(None);
    }
    let rect = imgproc::min_area_rect(&c).doing("fitting a rectangle")?;
    let contour: Vec<[i32; 2]> = c.iter().map(|p| [p.x, p.y]).collect();
    Ok(Some(Shape {
        yaw_img_rad: edge_yaw(&contour),
        contour,
        rect,
        area_px,
    }))
}

/// Orientation of a square's edges from its outline: the circular mean of four times the
/// direction of short chords along the boundary (a square's edges agree modulo 90 deg),
/// divided by four. Sub-degree on a 20-pixel face where the minimum-area rectangle is off by
/// a few degrees.
pub(crate) fn edge_yaw(contour: &[[i32; 2]]) -> f64 {
    edge_yaw_where(contour, |_| true)
}

/// [`edge_yaw`] over the chords whose both ends pass `keep`.
fn edge_yaw_where(contour: &[[i32; 2]], keep: impl Fn([i32; 2]) -> bool) -> f64 {
    const STEP: usize = 4;
    let n = contour.len();
    if n < 2 * STEP {
        return 0.0;
    }
    let (mut c4, mut s4) = (0.0, 0.0);
    for i in 0..n {
        let a = contour[i];
        let b = contour[(i + STEP) % n];
        if !keep(a) || !keep(b) {
            continue;
        }
        let (dx, dy) = (f64::from(b[0] - a[0]), f64::from(b[1] - a[1]));
        let len2 = dx * dx + dy * dy;
        if len2 < 1e-9 {
            continue;
        }
        // len * (cos 4t, sin 4t) = (dx + i dy)^4 / len^3.
        let (re2, im2) = (dx * dx - dy * dy, 2.0 * dx * dy);
        let (re4, im4) = (re2 * re2 - im2 * im2, 2.0 * re2 * im2);
        let len3 = len2 * len2.sqrt();
        c4 += re4 / len3;
        s4 += im4 / len3;
    }
    s4.atan2(c4) / 4.0
}

/// Where a region's straight edge at the `sign` end of `axis` (a unit vector, +1: the far
/// end) lies, in the coordinate along `axis`, to a fraction of a pixel. Along the middle of
/// the edge (not the corners), each one-pixel stretch's outermost outline pixel sits inside
/// the edge by a gap spread evenly over `[0, cos a)` for an edge at angle `a` to the pixel
/// grid, so the edge is the median of those pixels plus `cos a / 2` (half a pixel for an
/// edge along the grid; the extreme pixel plus half a pixel would overshoot a slanted edge
/// by up to half a pixel). The median leaves out a corner of the block below sticking out.
pub(crate) fn outer_edge(contour: &[[i32; 2]], axis: [f64; 2], sign: f64) -> f64 {
    let along = [-axis[1], axis[0]];
    let pts: Vec<(f64, f64)> = contour
        .iter()
        .map(|p| {
            let (x, y) = (f64::from(p[0]), f64::from(p[1]));
            (
                sign * (x * axis[0] + y * axis[1]),
                x * along[0] + y * along[1],
            )
        })
        .collect();
    let (s_lo, s_hi) = pts
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
            (lo.min(p.1), hi.max(p.1))
        });
    let t_max = pts.iter().map(|p| p.0).fold(f64::NEG_INFINITY, f64::max);
    // The edge's angle to the nearest pixel axis.
    let a = along[1]
        .atan2(along[0])
        .rem_euclid(std::f64::consts::FRAC_PI_2);
    let gap = a.min(std::f64::consts::FRAC_PI_2 - a).cos();
    // The outermost point of each one-pixel stretch of the edge's middle 60 %.
    let m0 = s_lo + 0.2 * (s_hi - s_lo);
    let bins = (0.6 * (s_hi - s_lo)).ceil().max(1.0) as usize;
    let mut outer = vec![f64::NEG_INFINITY; bins];
    for &(t, s) in &pts {
        let k = (s - m0).floor();
        if k >= 0.0 && (k as usize) < bins {
            let b = &mut outer[k as usize];
            *b = b.max(t);
        }
    }
    let mut outer: Vec<f64> = outer.into_iter().filter(|t| t.is_finite()).collect();
    // An outline of corners only (no pixel along the edges): the extreme plus half a pixel.
    let edge = if 2 * outer.len() < bins {
        t_max + 0.5
    } else {
        let mid = outer.len() / 2;
        *outer.select_nth_unstable_by(mid, f64::total_cmp).1 + 0.5 * gap
    };
    sign * edge
}

/// The top face's centre (ROI pixels) from an outline turned by `yaw_img`, and the outline's
/// extent along the two edge directions: along each, the extent is the face plus any side
/// face on the inner end (towards the optical axis, against `radial`), so the outer end is
/// a face edge and the centre lies half a face (`side` pixels) inside it. With no side face
/// showing (extent one face) the midpoint.
fn face_centre(
    contour: &[[i32; 2]],
    yaw_img: f64,
    radial: [f64; 2],
    side: f64,
) -> ([f64; 2], [f64; 2]) {
    let axes = [
        [yaw_img.cos(), yaw_img.sin()],
        [-yaw_img.sin(), yaw_img.cos()],
    ];
    let mut centre = [0.0, 0.0];
    let mut lens = [0.0, 0.0];
    for (axis, len) in axes.iter().zip(lens.iter_mut()) {
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for p in contour {
            let t = f64::from(p[0]) * axis[0] + f64::from(p[1]) * axis[1];
            lo = lo.min(t);
            hi = hi.max(t);
        }
        // Pixel centres: the region reaches half a pixel beyond them.
        *len = hi - lo + 1.0;
        let out = radial[0] * axis[0] + radial[1] * axis[1];
        let along = if *len > side + 1.0 && out.abs() > 0.3 * side {
            let sign = out.signum();
            outer_edge(contour, *axis, sign) - sign * side / 2.0
        } else {
            0.5 * (lo + hi)
        };
        centre[0] += along * axis[0];
        centre[1] += along * axis[1];
    }
    (centre, lens)
}

/// Wraps an angle into (-pi/4, pi/4].
fn quarter_wrap(a: f64) -> f64 {
    let q = std::f64::consts::FRAC_PI_2;
    let mut r = a.rem_euclid(q);
    if r > FRAC_PI_4 {
        r -= q;
    }
    r
}

/// The top face's centre and yaw (side faces discounted), the size and board-region
/// filters, the world pose and the confidence.
pub(crate) fn finish(det: &Detector, c: Candidate) -> Option<Detection> {
    let d = &det.colors.detector;
    let k = det.calib.intrinsics;
    let (ox, oy) = (f64::from(det.roi.x), f64::from(det.roi.y));
    let side = c.expected_side_px;
    let r = c.shape.rect;
    let pp = [k.cx - ox, k.cy - oy];
    // The yaw from the outline's outer half (away from the optical axis): a block off the
    // axis shows, next to its top face and in its colour, the side faces toward the axis,
    // whose edges are not the top face's.
    let c0 = [f64::from(r.center.x), f64::from(r.center.y)];
    let radial = [c0[0] - pp[0], c0[1] - pp[1]];
    let rn = radial[0].hypot(radial[1]);
    let yaw_img = if rn > 0.3 * side {
        let (rx, ry) = (radial[0] / rn, radial[1] / rn);
        let outer = |p: [i32; 2]| {
            (f64::from(p[0]) - c0[0]) * rx + (f64::from(p[1]) - c0[1]) * ry >= -0.1 * side
        };
        edge_yaw_where(&c.shape.contour, outer)
    } else {
        c.shape.yaw_img_rad
    };
    let (centre, lens) = face_centre(&c.shape.contour, yaw_img, radial, side);
    // Once more with the yaw of the outline's points on the top face's square alone (the
    // outline of a side face runs towards the optical axis, not along the face's edges).
    let on_face = |p: [i32; 2]| {
        let (x, y) = (f64::from(p[0]) - centre[0], f64::from(p[1]) - centre[1]);
        let (a, b) = (
            x * yaw_img.cos() + y * yaw_img.sin(),
            -x * yaw_img.sin() + y * yaw_img.cos(),
        );
        a.abs() <= 0.5 * side + 0.75 && b.abs() <= 0.5 * side + 0.75
    };
    let on_face_n = c.shape.contour.iter().filter(|p| on_face(**p)).count();
    let (yaw_img, centre, lens) =
        if rn > 0.3 * side && on_face_n >= 16 && c.found_by != FoundBy::Color {
            let yaw = edge_yaw_where(&c.shape.contour, on_face);
            let (centre, lens) = face_centre(&c.shape.contour, yaw, radial, side);
            (yaw, centre, lens)
        } else {
            (yaw_img, centre, lens)
        };
    let pixel = [centre[0] + ox, centre[1] + oy];
    let world = det.calib.pixel_to_world(pixel[0], pixel[1], c.z_mm);
    // Size filter on the visible face (with its side faces) in mm.
    let mm_per_px = c.z_mm / det.focal_px;
    let (s0, s1) = (lens[0] * mm_per_px, lens[1] * mm_per_px);
    if s0.min(s1) < d.min_face_side_mm || s0.max(s1) > d.max_face_side_mm {
        return None;
    }
    if !det.region.contains(world[0], world[1]) {
        return None;
    }
    let lens = [lens[0].min(side), lens[1].min(side)];
    let dir = [yaw_img.cos(), yaw_img.sin()];
    let ahead =
        det.calib
            .pixel_to_world(pixel[0] + 10.0 * dir[0], pixel[1] + 10.0 * dir[1], c.z_mm);
    let yaw_rad = quarter_wrap((ahead[1] - world[1]).atan2(ahead[0] - world[0]));
    let rect_area = (f64::from(r.size.width) * f64::from(r.size.height)).max(1.0);
    let fill = (c.shape.area_px / rect_area).clamp(0.0, 1.0);
    let size_score = (1.0 - (0.5 * (lens[0] + lens[1]) / side - 1.0).abs()).clamp(0.0, 1.0);
    let confidence = (c.color_score * (0.5 + 0.25 * fill + 0.25 * size_score)).clamp(0.0, 1.0);
    Some(Detection {
        color: c.color,
        pixel,
        world_mm: [world[0], world[1], c.h_mm],
        yaw_rad,
        level: c.level,
        confidence,
        found_by: c.found_by,
        contour: c
            .shape
            .contour
            .iter()
            .map(|p| [p[0] + det.roi.x, p[1] + det.roi.y])
            .collect(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use opencv::prelude::*;

    #[test]
    fn edge_yaw_of_a_rotated_square() {
        for deg in [-40.0f64, -20.0, 0.0, 10.0, 30.0, 44.0] {
            let a = deg.to_radians();
            // A filled 40 px square rotated by `a`, outlined by OpenCV.
            let mut m = Mat::zeros(80, 80, opencv::core::CV_8UC1)
                .unwrap()
                .to_mat()
                .unwrap();
            let pts: Vector<Point> = [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)]
                .iter()
                .map(|(x, y)| {
                    let (x, y) = (20.0 * x, 20.0 * y);
                    Point::new(
                        (40.0 + x * a.cos() - y * a.sin()).round() as i32,
                        (40.0 + x * a.sin() + y * a.cos()).round() as i32,
                    )
                })
                .collect();
            imgproc::fill_convex_poly_def(&mut m, &pts, opencv::core::Scalar::all(255.0)).unwrap();
            let mut cs = Vector::<Vector<Point>>::new();
            imgproc::find_contours_def(
                &m,
                &mut cs,
                imgproc::RETR_EXTERNAL,
                imgproc::CHAIN_APPROX_NONE,
            )
            .unwrap();
            let c: Vec<[i32; 2]> = cs.get(0).unwrap().iter().map(|p| [p.x, p.y]).collect();
            let got = edge_yaw(&c).to_degrees();
            let err = quarter_wrap((got - deg).to_radians()).to_degrees().abs();
            assert!(err < 1.5, "{deg} deg: got {got}");
        }
        assert!((quarter_wrap(100f64.to_radians()).to_degrees() - 10.0).abs() < 1e-9);
        assert!((quarter_wrap((-50f64).to_radians()).to_degrees() - 40.0).abs() < 1e-9);
    }
}
