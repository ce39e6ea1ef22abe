//! Fusion: each depth top face gets its colour, shape, pose and confidence; colour blobs
//! where depth has no reading are added; the size and board-region filters decide.

use super::color_pass::ColorBlob;
use super::face_blocks::face_candidates;
use super::faces::Face;
use super::geometry::{Candidate, Shape, edge_yaw, finish};
use super::height::HeightMap;
use super::{Detection, Detector, FoundBy};
use crate::calibration::Parallax;
use crate::colors::BlockColour;
use crate::frame::Frame;
use crate::hsv::HsvRange;
use crate::{CvContext, VisionError};
use opencv::core::{Mat, Point, Rect, Vec3b, Vector};
use opencv::imgproc;
use opencv::prelude::*;

/// One face's registration as its colour showed it: the whole-pixel shift that put the
/// depth face on its colour, and the face's camera depth.
#[derive(Debug, Clone, Copy)]
pub(crate) struct AlignSample {
    pub shift_px: [f64; 2],
    pub z_mm: f64,
}

/// What one frame shows every face: its heights above the board, its colour bits (ROI
/// pixels) and the frame itself.
pub(crate) struct FrameEvidence<'a> {
    pub hm: &'a HeightMap,
    pub bits: &'a [u8],
    pub frame: &'a Frame,
}

/// The blocks of one frame from its depth faces (registered with `parallax`, when known)
/// and colour blobs; `samples` gets each coloured face's alignment.
pub(crate) fn fuse(
    det: &Detector,
    ev: &FrameEvidence<'_>,
    blobs: &[ColorBlob],
    faces: &[Face],
    parallax: Option<Parallax>,
    samples: &mut Vec<AlignSample>,
) -> Result<Vec<Detection>, VisionError> {
    let mut out = Vec::new();
    for face in faces {
        for c in face_candidates(det, ev, face, parallax, samples)? {
            if let Some(d) = finish(det, c) {
                out.push(d);
            }
        }
    }
    for blob in blobs {
        if let Some(c) = color_only_candidate(det, ev.hm, blob)? {
            let close = out.iter().any(|d: &Detection| {
                let (u, v) = roi_px(det, d.pixel);
                (u - c.shape.rect.center.x as f64).hypot(v - c.shape.rect.center.y as f64)
                    < c.expected_side_px
            });
            if !close && let Some(d) = finish(det, c) {
                out.push(d);
            }
        }
    }
    Ok(out)
}

/// How many faces well above the board a parallax fit needs.
const MIN_SAMPLES: usize = 1;

/// The parallax the faces' alignments agree on (least squares through the origin, twice,
/// the second time without the faces more than a pixel off the first fit), when at least
/// [`MIN_SAMPLES`] faces well above the board give it.
pub(crate) fn estimate_parallax(det: &Detector, samples: &[AlignSample]) -> Option<Parallax> {
    let reference = det.camera_height_mm();
    // A face one level up moves by under a pixel: only higher faces say much.
    let weight = |z: f64| 1.0 / z.max(1.0) - 1.0 / reference;
    let high: Vec<(f64, [f64; 2])> = samples
        .iter()
        .map(|s| (weight(s.z_mm), s.shift_px))
        .filter(|(w, _)| *w > 0.0)
        .collect();
    let fit = |pts: &[&(f64, [f64; 2])]| -> Option<[f64; 2]> {
        let ww: f64 = pts.iter().map(|(w, _)| w * w).sum();
        (pts.len() >= MIN_SAMPLES && ww > 0.0).then(|| {
            let sx: f64 = pts.iter().map(|(w, s)| w * s[0]).sum();
            let sy: f64 = pts.iter().map(|(w, s)| w * s[1]).sum();
            [sx / ww, sy / ww]
        })
    };
    let all: Vec<&(f64, [f64; 2])> = high.iter().collect();
    let k = fit(&all)?;
    let kept: Vec<&(f64, [f64; 2])> = high
        .iter()
        .filter(|(w, s)| (s[0] - k[0] * w).hypot(s[1] - k[1] * w) <= 1.0)
        .collect();
    let k = fit(&kept)?;
    Some(Parallax {
        px_mm: k,
        reference_depth_mm: reference,
    })
}

fn roi_px(det: &Detector, p: [f64; 2]) -> (f64, f64) {
    (p[0] - f64::from(det.roi.x), p[1] - f64::from(det.roi.y))
}

/// The window a face is worked in: the face with room for everything grown from it (the
/// top-face search (2), the registration slack and the closing), so no region touches the
/// window's edge. ROI pixels.
pub(crate) fn face_window(det: &Detector, face: &Face) -> Rect {
    let d = &det.colors.detector;
    let pad = i32::from(d.registration_slack_px) + 2 + i32::from(d.close_px / 2) + 2;
    grow(face.bbox, pad, det.roi.width, det.roi.height)
}

/// A colour blob on no depth reading: a block seen only in colour, assumed on the board.
fn color_only_candidate(
    det: &Detector,
    hm: &HeightMap,
    blob: &ColorBlob,
) -> Result<Option<Candidate>, VisionError> {
    let (n, valid) = blob_depth_coverage(hm, blob)?;
    // With depth there, depth decides: an elevated face was fused already, a flat one is
    // a coloured patch on the board, not a block.
    if n == 0 || valid * 2 >= n {
        return Ok(None);
    }
    let s = det.colors.detector.block_size_mm;
    let (u, v) = (blob.centroid[0], blob.centroid[1]);
    let Some(z_mm) = level_one_depth_mm(det, u, v) else {
        return Ok(None);
    };
    let contour: Vec<[i32; 2]> = blob.contour.iter().map(|p| [p.x, p.y]).collect();
    let mut rect = blob.rect;
    // The paper takes the centre from the moments.
    rect.center.x = u as f32;
    rect.center.y = v as f32;
    Ok(Some(Candidate {
        color: blob.color,
        found_by: FoundBy::Color,
        shape: Shape {
            yaw_img_rad: edge_yaw(&contour),
            contour,
            rect,
            area_px: blob.area_px,
        },
        level: 1,
        z_mm,
        h_mm: s,
        color_score: 0.5,
        expected_side_px: s * det.focal_px / z_mm,
    }))
}

/// How many pixels the blob's filled outline covers, and how many of them have a depth
/// reading.
fn blob_depth_coverage(hm: &HeightMap, blob: &ColorBlob) -> Result<(usize, usize), VisionError> {
    let b = blob.bbox;
    let mut filled = Mat::zeros(b.height, b.width, opencv::core::CV_8UC1)
        .doing("making a blob mask")?
        .to_mat()
        .doing("making a blob mask")?;
    let mut one = Vector::<Vector<Point>>::new();
    one.push(blob.contour.clone());
    imgproc::draw_contours(
        &mut filled,
        &one,
        0,
        opencv::core::Scalar::all(255.0),
        imgproc::FILLED,
        imgproc::LINE_8,
        &opencv::core::no_array(),
        0,
        Point::new(-b.x, -b.y),
    )
    .doing("filling a blob")?;
    let data = filled.data_bytes().doing("reading a blob mask")?;
    let (mut n, mut valid) = (0usize, 0usize);
    for v in 0..b.height as usize {
        for u in 0..b.width as usize {
            if data[v * b.width as usize + u] != 0 {
                n += 1;
                if hm.height_at(b.x as usize + u, b.y as usize + v).is_finite() {
                    valid += 1;
                }
            }
        }
    }
    Ok((n, valid))
}

/// The camera depth (mm) at which the ray of ROI pixel (u, v) is one block above the board;
/// `None` where the ray runs along the board or meets that height behind the camera.
fn level_one_depth_mm(det: &Detector, u: f64, v: f64) -> Option<f64> {
    let s = det.colors.detector.block_size_mm;
    let m = &det.to_world.m;
    let k = det.calib.intrinsics;
    let (rx, ry) = k
        .ray(u + f64::from(det.roi.x), v + f64::from(det.roi.y))
        .into();
    let denom = m[2][0] * rx + m[2][1] * ry + m[2][2];
    if denom.abs() < 1e-9 {
        return None;
    }
    let z_mm = (s - m[2][3]) / denom;
    if z_mm.is_nan() || z_mm <= 0.0 {
        return None;
    }
    Some(z_mm)
}

/// The colour a face's median HSV is nearest to, when no colour's thresholds cover it.
pub(super) fn nearest_color(
    det: &Detector,
    frame: &Frame,
    face: &Face,
) -> Result<BlockColour, VisionError> {
    // The face's pixels as one column image, converted to HSV by OpenCV.
    let fw = face.bbox.width as usize;
    let mut rgb = Vec::with_capacity(face.area_px * 3);
    for (i, &m) in face.mask.iter().enumerate() {
        if m != 0 {
            let u = det.roi.x as usize + face.bbox.x as usize + i % fw;
            let v = det.roi.y as usize + face.bbox.y as usize + i / fw;
            let p = (v * frame.width as usize + u) * 3;
            rgb.extend_from_slice(&frame.rgb[p..p + 3]);
        }
    }
    let n = rgb.len() / 3;
    if n == 0 {
        return Ok(BlockColour::Black);
    }
    let img = Mat::new_rows_cols_with_bytes::<Vec3b>(n as i32, 1, &rgb)
        .doing("wrapping a face's pixels")?;
    let mut hsv = Mat::default();
    imgproc::cvt_color_def(&img, &mut hsv, imgproc::COLOR_RGB2HSV)
        .doing("converting a face to HSV")?;
    let data = hsv.data_bytes().doing("reading HSV")?;
    let mut chans: [Vec<u8>; 3] = [Vec::new(), Vec::new(), Vec::new()];
    for p in data.chunks_exact(3) {
        for (k, ch) in chans.iter_mut().enumerate() {
            ch.push(p[k]);
        }
    }
    let med = chans.map(|mut c| {
        c.sort_unstable();
        c.get(c.len() / 2).copied().unwrap_or(0)
    });
    let mut best = (f64::INFINITY, BlockColour::Black);
    for c in BlockColour::ALL {
        for r in det.colors.ranges(c) {
            let dist = range_distance(r, med);
            if dist < best.0 {
                best = (dist, c);
            }
        }
    }
    Ok(best.1)
}

/// How far an HSV value lies outside a range (0 inside): hue on its circle, each channel
/// scaled to its span.
fn range_distance(r: &HsvRange, p: [u8; 3]) -> f64 {
    let hue_in = if r.lo[0] <= r.hi[0] {
        (r.lo[0]..=r.hi[0]).contains(&p[0])
    } else {
        p[0] >= r.lo[0] || p[0] <= r.hi[0]
    };
    let hue = if hue_in {
        0.0
    } else {
        let circ = |a: u8, b: u8| {
            let d = (i32::from(a) - i32::from(b)).rem_euclid(180);
            f64::from(d.min(180 - d))
        };
        circ(p[0], r.lo[0]).min(circ(p[0], r.hi[0])) / 90.0
    };
    let lin = |v: u8, lo: u8, hi: u8| {
        if v < lo {
            f64::from(lo - v) / 255.0
        } else if v > hi {
            f64::from(v - hi) / 255.0
        } else {
            0.0
        }
    };
    hue + lin(p[1], r.lo[1], r.hi[1]) + lin(p[2], r.lo[2], r.hi[2])
}

/// A rectangle grown by `pad` on every side, clipped to `w` x `h`.
fn grow(r: Rect, pad: i32, w: i32, h: i32) -> Rect {
    let x0 = (r.x - pad).max(0);
    let y0 = (r.y - pad).max(0);
    let x1 = (r.x + r.width + pad).min(w);
    let y1 = (r.y + r.height + pad).min(h);
    Rect::new(x0, y0, x1 - x0, y1 - y0)
}
