//! The board's four corners in an RGB or a depth image, to a fraction of a pixel: the points a
//! user clicks to calibrate the camera (paper eqs. 1-2), found the way one would do it by
//! hand with a ruler. The board is the large region brighter than the table (RGB) or nearer
//! than it (depth); each of its four edges is located along many short profiles across it
//! (where the profile crosses halfway between board and table), a straight line is fitted
//! through those points, and neighbouring lines meet at the corners. Blocks and shadows on
//! the edge only spoil a few profiles, which the line fit leaves out.
//!
//! [`calibration_input`] turns one frame into a [`CalibrationInput`] for
//! [`crate::CameraCalibration::solve`]: the corners as registration pairs and, with
//! the board's depth at each corner (a plane fitted to the board), as world points.

use super::calibration::{CalibrationInput, now_utc};
use super::depth::{DepthLut, fit_plane};
use super::frame::Frame;
use super::intrinsics::Intrinsics;
use opencv::core::{Mat, Point, Vector};
use opencv::imgproc;

/// Why the board's corners were not found.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum CornerError {
    /// No board-like region in the image.
    #[error(
        "no board in the {image} image: {reason}. Point the camera at the whole board, with the table around it in view"
    )]
    NoBoard {
        /// "RGB" or "depth".
        image: &'static str,
        /// What was found instead.
        reason: String,
    },
    /// Too few points along one edge.
    #[error(
        "the board's {edge} edge in the {image} image is not clear: {found} points along it, {needed} needed. Clear blocks and cables off the edge and try again"
    )]
    UnclearEdge {
        /// "RGB" or "depth".
        image: &'static str,
        /// Which edge (top, right, bottom, left in the image).
        edge: &'static str,
        /// Edge points found.
        found: usize,
        /// Edge points needed.
        needed: usize,
    },
    /// OpenCV failed.
    #[error("OpenCV failed while finding the board: {reason}")]
    OpenCv {
        /// OpenCV's message.
        reason: String,
    },
}

fn cv(e: opencv::Error) -> CornerError {
    CornerError::OpenCv { reason: e.message }
}

/// One channel of values, row-major; NaN where there is no value.
struct Plane {
    w: usize,
    h: usize,
    v: Vec<f32>,
}

impl Plane {
    /// Bilinear sample at (x, y), pixel centres at whole numbers; NaN outside or next to NaN.
    fn at(&self, x: f64, y: f64) -> f32 {
        if x < 0.0 || y < 0.0 || x > (self.w - 1) as f64 || y > (self.h - 1) as f64 {
            return f32::NAN;
        }
        let (x0, y0) = (x.floor() as usize, y.floor() as usize);
        let (x1, y1) = ((x0 + 1).min(self.w - 1), (y0 + 1).min(self.h - 1));
        let (fx, fy) = ((x - x0 as f64) as f32, (y - y0 as f64) as f32);
        let g = |xx: usize, yy: usize| self.v[yy * self.w + xx];
        let top = g(x0, y0) * (1.0 - fx) + g(x1, y0) * fx;
        let bottom = g(x0, y1) * (1.0 - fx) + g(x1, y1) * fx;
        top * (1.0 - fy) + bottom * fy
    }
}

/// Image order of the corners and the edges between them.
const EDGES: [&str; 4] = ["top", "right", "bottom", "left"];

/// The board's corners in the RGB image: top-left, top-right, bottom-right, bottom-left (as
/// the image shows them), pixels.
pub fn find_in_rgb(frame: &Frame) -> Result<[[f64; 2]; 4], CornerError> {
    let luma: Vec<f32> = frame
        .rgb
        .chunks_exact(3)
        .map(|p| (f32::from(p[0]) + f32::from(p[1]) + f32::from(p[2])) / 3.0)
        .collect();
    let plane = Plane {
        w: frame.width as usize,
        h: frame.height as usize,
        v: luma,
    };
    // The board is brighter than what surrounds it (a dark table, or a floor a little
    // darker than the board): keep what is at least 80 % as bright as the board's plane of
    // brightness there (fitted in the middle, so the lamp's fall-off across it counts); the
    // edges are then found more exactly.
    let board = board_plane(&plane).ok_or_else(|| CornerError::NoBoard {
        image: "RGB",
        reason: "the middle of the image is empty".into(),
    })?;
    let m: Vec<u8> = (0..plane.w * plane.h)
        .map(|i| {
            let (u, v) = ((i % plane.w) as f64, (i / plane.w) as f64);
            let level = board[0] * u + board[1] * v + board[2];
            u8::from(f64::from(plane.v[i]) > 0.8 * level) * 255
        })
        .collect();
    let mask = open_mask(&m, plane.w, plane.h)?;
    find(&plane, &mask, "RGB")
}

/// The board's corners in the depth image (same order as [`find_in_rgb`]), pixels.
pub fn find_in_depth(frame: &Frame) -> Result<[[f64; 2]; 4], CornerError> {
    let lut = DepthLut::new();
    // Height towards the camera: the board stands out of the table.
    let near: Vec<f32> = frame.depth_raw.iter().map(|&d| -lut.mm(d)).collect();
    let plane = Plane {
        w: frame.width as usize,
        h: frame.height as usize,
        v: near,
    };
    let board = board_plane(&plane).ok_or_else(|| CornerError::NoBoard {
        image: "depth",
        reason: "too few depth readings in the middle of the image".into(),
    })?;
    // Board (and whatever stands on it): nearer than 15 mm below the board's plane.
    let m: Vec<u8> = (0..plane.w * plane.h)
        .map(|i| {
            let (u, v) = ((i % plane.w) as f64, (i / plane.w) as f64);
            let b = board[0] * u + board[1] * v + board[2];
            u8::from(f64::from(plane.v[i]) > b - 15.0) * 255
        })
        .collect();
    let mask = open_mask(&m, plane.w, plane.h)?;
    find(&plane, &mask, "depth")
}

/// A 0/255 mask opened with a 7-pixel square: thin links between the board and whatever
/// touches it (a floor as bright as the board's edge, a cable) break.
fn open_mask(m: &[u8], w: usize, h: usize) -> Result<Mat, CornerError> {
    let src = Mat::new_rows_cols_with_data::<u8>(h as i32, w as i32, m).map_err(cv)?;
    let k = imgproc::get_structuring_element(
        imgproc::MORPH_RECT,
        opencv::core::Size::new(7, 7),
        Point::new(-1, -1),
    )
    .map_err(cv)?;
    let mut out = Mat::default();
    imgproc::morphology_ex_def(&src, &mut out, imgproc::MORPH_OPEN, &k).map_err(cv)?;
    Ok(out)
}

/// A plane `value = a u + b v + c` through the middle third of the image (the board there),
/// outliers (blocks, the arm) left out.
fn board_plane(p: &Plane) -> Option<[f64; 3]> {
    let mut samples = Vec::new();
    for v in (p.h / 3..2 * p.h / 3).step_by(4) {
        for u in (p.w / 3..2 * p.w / 3).step_by(4) {
            let z = p.v[v * p.w + u];
            if z.is_finite() {
                samples.push((u as f32, v as f32, z));
            }
        }
    }
    // The median first, so the fit starts on the board, not on a tall stack.
    let mut zs: Vec<f32> = samples.iter().map(|s| s.2).collect();
    if zs.is_empty() {
        return None;
    }
    let mid = zs.len() / 2;
    let med = *zs.select_nth_unstable_by(mid, f32::total_cmp).1;
    let near_board: Vec<_> = samples
        .into_iter()
        .filter(|s| (s.2 - med).abs() < 0.1 * med.abs().max(100.0))
        .collect();
    fit_plane(&near_board, 0.05 * med.abs().max(100.0))
}

/// The corners of the largest region of `mask`, refined on `plane`.
fn find(plane: &Plane, mask: &Mat, image: &'static str) -> Result<[[f64; 2]; 4], CornerError> {
    let mut contours = Vector::<Vector<Point>>::new();
    imgproc::find_contours_def(
        mask,
        &mut contours,
        imgproc::RETR_EXTERNAL,
        imgproc::CHAIN_APPROX_NONE,
    )
    .map_err(cv)?;
    let mut best: Option<(f64, Vector<Point>)> = None;
    for c in contours {
        let a = imgproc::contour_area_def(&c).map_err(cv)?;
        if best.as_ref().is_none_or(|(b, _)| a > *b) {
            best = Some((a, c));
        }
    }
    let image_area = (plane.w * plane.h) as f64;
    let Some((area, outline)) = best.filter(|(a, _)| *a > 0.05 * image_area) else {
        return Err(CornerError::NoBoard {
            image,
            reason: "no region covers a twentieth of the image".into(),
        });
    };
    // The convex hull leaves out notches (blocks on the edge), the polygon its four sides.
    let mut hull = Vector::<Point>::new();
    imgproc::convex_hull(&outline, &mut hull, false, true).map_err(cv)?;
    let perimeter = imgproc::arc_length(&hull, true).map_err(cv)?;
    let mut quad = Vector::<Point>::new();
    for k in 1..=20 {
        imgproc::approx_poly_dp(&hull, &mut quad, perimeter * 0.005 * f64::from(k), true)
            .map_err(cv)?;
        if quad.len() <= 4 {
            break;
        }
    }
    if quad.len() != 4 {
        return Err(CornerError::NoBoard {
            image,
            reason: format!(
                "the largest region ({area:.0} pixels) has \"{}\" sides, not 4",
                quad.len()
            ),
        });
    }
    let rough = order(
        quad.iter()
            .map(|p| [f64::from(p.x), f64::from(p.y)])
            .collect(),
    );
    // Better corners from lines through the outline's points along each side (a shadow or a
    // block can cut a corner of the hull off).
    let outline: Vec<[f64; 2]> = outline
        .iter()
        .map(|p| [f64::from(p.x), f64::from(p.y)])
        .collect();
    let side_lines: Vec<Option<([f64; 2], f64)>> = (0..4)
        .map(|i| side_line(&outline, rough[i], rough[(i + 1) % 4]))
        .collect();
    let coarse: [[f64; 2]; 4] = std::array::from_fn(|i| {
        side_lines[(i + 3) % 4]
            .zip(side_lines[i])
            .and_then(|(a, b)| intersect(a, b))
            .unwrap_or(rough[i])
    });
    let mut lines = Vec::with_capacity(4);
    for (i, edge) in EDGES.iter().enumerate() {
        lines.push(edge_line(
            plane,
            coarse[i],
            coarse[(i + 1) % 4],
            image,
            edge,
        )?);
    }
    let mut out = [[0.0; 2]; 4];
    for (i, corner) in out.iter_mut().enumerate() {
        // Corner i joins the edge before it (i - 1) and the edge after it (i).
        *corner = intersect(lines[(i + 3) % 4], lines[i]).unwrap_or(coarse[i]);
    }
    Ok(out)
}

/// Four points as top-left, top-right, bottom-right, bottom-left.
fn order(pts: Vec<[f64; 2]>) -> [[f64; 2]; 4] {
    let c = pts
        .iter()
        .fold([0.0, 0.0], |a, p| [a[0] + p[0] / 4.0, a[1] + p[1] / 4.0]);
    let mut by_angle = pts;
    // Image y points down: sorting by angle from the centre goes clockwise on screen,
    // starting from the left.
    by_angle.sort_by(|a, b| {
        let aa = (a[1] - c[1]).atan2(a[0] - c[0]);
        let bb = (b[1] - c[1]).atan2(b[0] - c[0]);
        aa.total_cmp(&bb)
    });
    // The first in angle order from -pi is the top-left (up and left of the centre).
    let start = (0..4)
        .min_by(|&i, &j| {
            let s = |p: [f64; 2]| p[0] + p[1];
            s(by_angle[i]).total_cmp(&s(by_angle[j]))
        })
        .unwrap_or(0);
    std::array::from_fn(|k| by_angle[(start + k) % 4])
}

/// A line through the outline points along the side from `a` to `b` (its middle 80 %,
/// within 8 pixels), fitted twice, the second time to the points within 2 pixels of the
/// first: notches leave it.
fn side_line(outline: &[[f64; 2]], a: [f64; 2], b: [f64; 2]) -> Option<([f64; 2], f64)> {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let len = dx.hypot(dy);
    if len < 1.0 {
        return None;
    }
    let dir = [dx / len, dy / len];
    let near: Vec<[f64; 2]> = outline
        .iter()
        .copied()
        .filter(|p| {
            let (px, py) = (p[0] - a[0], p[1] - a[1]);
            let t = px * dir[0] + py * dir[1];
            let off = (px * dir[1] - py * dir[0]).abs();
            (0.1 * len..0.9 * len).contains(&t) && off < 8.0
        })
        .collect();
    let (n, d) = fit_line(&near)?;
    let close: Vec<[f64; 2]> = near
        .into_iter()
        .filter(|p| (n[0] * p[0] + n[1] * p[1] - d).abs() < 2.0)
        .collect();
    if close.len() < 10 {
        return Some((n, d));
    }
    fit_line(&close)
}

/// A line `n . p = d` (unit normal) fitted to the edge between coarse corners `a` and `b`.
fn edge_line(
    plane: &Plane,
    a: [f64; 2],
    b: [f64; 2],
    image: &'static str,
    edge: &'static str,
) -> Result<([f64; 2], f64), CornerError> {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let len = dx.hypot(dy);
    let dir = [dx / len, dy / len];
    // Clockwise on screen: the outside is to the left of the direction of travel.
    let out = [dir[1], -dir[0]];
    let mut pts = Vec::new();
    let steps = len as usize;
    for k in steps * 15 / 100..steps * 85 / 100 {
        let p = [a[0] + dir[0] * k as f64, a[1] + dir[1] * k as f64];
        if let Some(t) = crossing(plane, p, out) {
            pts.push([p[0] + out[0] * t, p[1] + out[1] * t]);
        }
    }
    let needed = (steps / 4).max(10);
    let mut line = fit_line(&pts).filter(|_| pts.len() >= needed);
    // Once more without the points a block or a shadow pulled off the line: those further
    // off than three times the typical distance (at least 0.75 pixel, a noisy depth edge
    // allows more).
    if let Some((n, d)) = line {
        let off = |p: &[f64; 2]| (n[0] * p[0] + n[1] * p[1] - d).abs();
        let mut dist: Vec<f64> = pts.iter().map(off).collect();
        let mid = dist.len() / 2;
        let typical = *dist.select_nth_unstable_by(mid, f64::total_cmp).1;
        let limit = (3.0 * typical).clamp(0.75, 2.0);
        let kept: Vec<[f64; 2]> = pts.iter().copied().filter(|p| off(p) < limit).collect();
        line = fit_line(&kept).filter(|_| kept.len() >= needed);
    }
    line.ok_or(CornerError::UnclearEdge {
        image,
        edge,
        found: pts.len(),
        needed,
    })
}

/// Where the profile from `p` along `out` crosses halfway between the board (inside) and what
/// lies beyond it, at the profile's strongest fall, as a distance along `out`; `None`
/// without a clear step.
fn crossing(plane: &Plane, p: [f64; 2], out: [f64; 2]) -> Option<f64> {
    const REACH: i32 = 10;
    let vals: Vec<f32> = (-REACH..=REACH)
        .map(|t| plane.at(p[0] + out[0] * f64::from(t), p[1] + out[1] * f64::from(t)))
        .collect();
    if vals.iter().any(|v| !v.is_finite()) {
        return None;
    }
    let n = vals.len();
    // The strongest fall over two pixels, with room for the plateaus on both sides.
    let i =
        (4..n - 6).max_by(|&a, &b| (vals[a] - vals[a + 2]).total_cmp(&(vals[b] - vals[b + 2])))?;
    let median = |s: &[f32]| {
        let mut s = s.to_vec();
        s.sort_by(f32::total_cmp);
        s[s.len() / 2]
    };
    let (ins, outs) = (&vals[i - 4..i], &vals[i + 3..i + 6]);
    let (inside, outside) = (median(ins), median(outs));
    let step = inside - outside;
    // A step that clearly stands out of the plateaus' own spread (noise, texture), and at
    // least a fifth of the board's level.
    let spread = ins
        .iter()
        .map(|v| (v - inside).abs())
        .chain(outs.iter().map(|v| (v - outside).abs()))
        .fold(1.0f32, f32::max);
    if step <= 4.0 * spread || step < 0.2 * inside.abs().min(100.0) {
        return None;
    }
    let half = outside + step / 2.0;
    (i - 2..i + 4).find_map(|k| {
        let (v0, v1) = (vals[k], vals[k + 1]);
        ((v0 - half) * (v1 - half) <= 0.0 && v0 != v1)
            .then(|| f64::from(k as i32 - REACH) + f64::from((v0 - half) / (v0 - v1)))
    })
}

/// Total least squares line through points: unit normal `n` and `d` with `n . p = d`.
fn fit_line(pts: &[[f64; 2]]) -> Option<([f64; 2], f64)> {
    if pts.len() < 2 {
        return None;
    }
    let n = pts.len() as f64;
    let m = pts
        .iter()
        .fold([0.0, 0.0], |a, p| [a[0] + p[0] / n, a[1] + p[1] / n]);
    let (mut sxx, mut sxy, mut syy) = (0.0, 0.0, 0.0);
    for p in pts {
        let (x, y) = (p[0] - m[0], p[1] - m[1]);
        sxx += x * x;
        sxy += x * y;
        syy += y * y;
    }
    // The direction is the principal axis; the normal is perpendicular to it.
    let theta = 0.5 * (2.0 * sxy).atan2(sxx - syy);
    let normal = [-theta.sin(), theta.cos()];
    Some((normal, normal[0] * m[0] + normal[1] * m[1]))
}

fn intersect(a: ([f64; 2], f64), b: ([f64; 2], f64)) -> Option<[f64; 2]> {
    let ((n1, d1), (n2, d2)) = (a, b);
    let det = n1[0] * n2[1] - n1[1] * n2[0];
    if det.abs() < 1e-9 {
        return None;
    }
    Some([
        (d1 * n2[1] - d2 * n1[1]) / det,
        (n1[0] * d2 - n2[0] * d1) / det,
    ])
}

/// The board's depth at depth pixel `px` in raw Kinect units (fractional): a plane fitted to
/// the board's depth readings inside its corners, evaluated there (one corner pixel's own
/// reading is noisy and may fall off the board).
pub fn board_depth_raw_at(frame: &Frame, corners: &[[f64; 2]; 4], px: [f64; 2]) -> Option<f64> {
    let lut = DepthLut::new();
    let w = frame.width as usize;
    // Readings well inside the quadrilateral (pulled a tenth of the way to its centre).
    let c = corners
        .iter()
        .fold([0.0, 0.0], |a, p| [a[0] + p[0] / 4.0, a[1] + p[1] / 4.0]);
    let inner: Vec<[f64; 2]> = corners
        .iter()
        .map(|p| [p[0] + 0.1 * (c[0] - p[0]), p[1] + 0.1 * (c[1] - p[1])])
        .collect();
    let inside = |u: f64, v: f64| {
        (0..4).all(|i| {
            let (a, b) = (inner[i], inner[(i + 1) % 4]);
            (b[0] - a[0]) * (v - a[1]) - (b[1] - a[1]) * (u - a[0]) >= 0.0
        })
    };
    let mut samples = Vec::new();
    for (i, &d) in frame.depth_raw.iter().enumerate().step_by(3) {
        let (u, v) = ((i % w) as f64, (i / w) as f64);
        let z = lut.mm(d);
        if z.is_finite() && inside(u, v) {
            samples.push((u as f32, v as f32, z));
        }
    }
    let mut zs: Vec<f32> = samples.iter().map(|s| s.2).collect();
    if zs.is_empty() {
        return None;
    }
    let mid = zs.len() / 2;
    let med = *zs.select_nth_unstable_by(mid, f32::total_cmp).1;
    // Blocks and the arm stand nearer than the board: leave them out.
    let board: Vec<_> = samples.into_iter().filter(|s| s.2 > med - 12.0).collect();
    let p = fit_plane(&board, 4.0)?;
    let z_m = (p[0] * px[0] + p[1] * px[1] + p[2]) / 1000.0;
    // Eq. 4 inverted, without rounding.
    Some(((z_m / 0.1236).atan() - 1.1863) * 2842.5)
}

/// Everything [`crate::CameraCalibration::solve`] needs from one frame of the board:
/// the corners in both images as registration pairs, and as world points (the board
/// `size_mm` centred on the arm's base; the image's top-left corner is world (-x, +y)).
pub fn calibration_input(
    frame: &Frame,
    intrinsics: Intrinsics,
    size_mm: [f64; 2],
    made_from: &str,
) -> Result<CalibrationInput, CornerError> {
    let rgb = find_in_rgb(frame)?;
    let depth = find_in_depth(frame)?;
    let (hx, hy) = (size_mm[0] / 2.0, size_mm[1] / 2.0);
    let world = [
        [-hx, hy, 0.0],
        [hx, hy, 0.0],
        [hx, -hy, 0.0],
        [-hx, -hy, 0.0],
    ];
    let mut world_points = Vec::with_capacity(4);
    for i in 0..4 {
        let raw = board_depth_raw_at(frame, &depth, depth[i]).ok_or(CornerError::NoBoard {
            image: "depth",
            reason: "too few depth readings on the board to fit its plane".into(),
        })?;
        world_points.push((rgb[i], raw, world[i]));
    }
    Ok(CalibrationInput {
        intrinsics,
        registration_pairs: depth.iter().copied().zip(rgb).collect(),
        world_points,
        made_from: made_from.to_string(),
        made_at: Some(now_utc()),
        use_extrinsics: None,
    })
}
