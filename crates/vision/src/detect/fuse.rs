//! Fusion: each depth top face gets its colour, shape, pose and confidence; colour blobs
//! where depth has no reading are added; the size and board-region filters decide.

use super::color_pass::ColorBlob;
use super::faces::Face;
use super::geometry::{Candidate, Shape, edge_yaw, finish, shape_of};
use super::height::HeightMap;
use super::morph;
use super::outline::{FaceMasks, color_outline};
use super::{Detection, Detector, FoundBy, shift_px};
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

/// The blocks of one frame from its depth faces (registered with `parallax`, when known)
/// and colour blobs; `samples` gets each coloured face's alignment.
#[allow(clippy::too_many_arguments)]
pub(crate) fn fuse(
    det: &Detector,
    hm: &HeightMap,
    bits: &[u8],
    blobs: &[ColorBlob],
    frame: &Frame,
    faces: &[Face],
    parallax: Option<Parallax>,
    samples: &mut Vec<AlignSample>,
) -> Result<Vec<Detection>, VisionError> {
    let mut out = Vec::new();
    for face in faces {
        for c in face_candidates(det, hm, bits, frame, face, parallax, samples)? {
            if let Some(d) = finish(det, c) {
                out.push(d);
            }
        }
    }
    for blob in blobs {
        if let Some(c) = color_only_candidate(det, hm, blob)? {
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

/// The parallax the faces' alignments agree on (least squares through the origin, twice,
/// the second time without the faces more than a pixel off the first fit), when at least
/// three faces well above the board give it.
const MIN_SAMPLES: usize = 1;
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

/// The blocks one depth face holds: usually one; two or more when touching blocks of
/// different colours share a level.
fn face_candidates(
    det: &Detector,
    hm: &HeightMap,
    bits: &[u8],
    frame: &Frame,
    face: &Face,
    parallax: Option<Parallax>,
    samples: &mut Vec<AlignSample>,
) -> Result<Vec<Candidate>, VisionError> {
    let d = &det.colors.detector;
    let side = face.expected_side_px(det);
    let expected_area = side * side;
    let ebox = face_window(det, face);
    let (ew, eh) = (ebox.width as usize, ebox.height as usize);
    let mut core = vec![0u8; ew * eh];
    let (ox, oy) = (
        (face.bbox.x - ebox.x) as usize,
        (face.bbox.y - ebox.y) as usize,
    );
    let fw = face.bbox.width as usize;
    for (r, row) in face.mask.chunks_exact(fw).enumerate() {
        let dst = &mut core[(oy + r) * ew + ox..(oy + r) * ew + ox + fw];
        for (c, &m) in dst.iter_mut().zip(row) {
            *c = m;
        }
    }
    // The top face at full resolution: pixels near the face whose height is the face's
    // (the grid face also holds the upper half of the side faces; these do not).
    let near = morph::dilate(&core, ew, eh, 2);
    let s_mm = d.block_size_mm;
    let (lo, hi) = (face.mean_h_mm - 0.3 * s_mm, face.mean_h_mm + 0.5 * s_mm);
    let mut tight = vec![0u8; ew * eh];
    let (lo, hi) = (lo as f32, hi as f32);
    let shift = shift_px(parallax, face.mean_z_mm);
    for v in 0..eh {
        let line = v * ew..(v + 1) * ew;
        for (u, (t, n)) in tight[line.clone()].iter_mut().zip(&near[line]).enumerate() {
            if *n != 0 {
                let h = hm.height_px(
                    det,
                    &frame.depth_raw,
                    ebox.x as usize + u,
                    ebox.y as usize + v,
                    shift,
                );
                *t = u8::from(h >= lo && h <= hi);
            }
        }
    }
    let tight = morph::open(&tight, ew, eh, 1);
    let tight_n = tight.iter().filter(|t| **t != 0).count();
    let tight = if tight_n as f64 >= 0.3 * expected_area {
        tight
    } else {
        core
    };
    // Colour is counted over the face and as far around it as the registration may be off.
    let reach = det.registration_slack_px(parallax);
    let grown = morph::dilate(&tight, ew, eh, reach);
    let rw = det.roi.width as usize;
    // Count colour-bit patterns, then colours: one increment per pixel.
    let mut patterns = [0usize; 256];
    let mut total = 0usize;
    for v in 0..eh {
        let row = (ebox.y as usize + v) * rw + ebox.x as usize;
        for (g, b) in grown[v * ew..(v + 1) * ew].iter().zip(&bits[row..row + ew]) {
            if *g != 0 {
                total += 1;
                patterns[usize::from(*b)] += 1;
            }
        }
    }
    let mut votes = [0usize; 8];
    for (b, &n) in patterns.iter().enumerate().skip(1) {
        for (c, v) in votes.iter_mut().enumerate() {
            if b & (1 << c) != 0 {
                *v += n;
            }
        }
    }
    let mut order: Vec<BlockColour> = BlockColour::ALL.to_vec();
    order.sort_by_key(|c| std::cmp::Reverse(votes[c.index()]));
    let total = total.max(1) as f64;
    let best = order[0];
    let best_frac = votes[best.index()] as f64 / total;
    let second_frac = votes[order[1].index()] as f64 / total;

    // Colour regions big enough to be a block of their own.
    let split: Vec<BlockColour> = order
        .iter()
        .copied()
        .filter(|c| votes[c.index()] as f64 >= 0.35 * expected_area)
        .collect();
    // A face larger than one block may hold several blocks; of two colours or more, it does.
    let several = face.area_px as f64 > 1.6 * expected_area;
    let many = several && split.len() >= 2;
    let chosen: Vec<(BlockColour, bool)> = if many {
        split.into_iter().map(|c| (c, true)).collect()
    } else if best_frac >= d.min_color_fraction {
        vec![(best, true)]
    } else {
        vec![(nearest_color(det, frame, face)?, false)]
    };

    let mut out = Vec::new();
    let face_masks = FaceMasks {
        ebox,
        tight: &tight,
        shift,
        side_px: side,
        reach_px: reach,
        z_mm: face.mean_z_mm,
        registered: parallax.is_some(),
    };
    for (color, certain) in chosen {
        let (shapes, aligned) = if certain {
            let o = color_outline(det, hm, frame, bits, &face_masks, color, several)?;
            // Black is left out: next to the dark table or a shadow its colour says least.
            if !many && color != BlockColour::Black && o.reliable {
                samples.push(AlignSample {
                    shift_px: o.shift_px,
                    z_mm: face.mean_z_mm,
                });
            }
            (o.shapes, o.aligned)
        } else {
            (Vec::new(), tight.clone())
        };
        // One block of this colour: where its colour shows only part of the face, the
        // depth's outline stands in.
        let alone = shapes.len() <= 1;
        let shapes: Vec<Option<Shape>> = if shapes.is_empty() {
            vec![None]
        } else {
            shapes.into_iter().map(Some).collect()
        };
        for mut shape in shapes {
            // Colour covering less than a face where depth sees a whole one: something hides
            // part of the top from the RGB camera (the arm above it) or the colour fails on
            // part of it; the depth's outline is the better one.
            let short = |s: &Shape| s.extents_px().iter().any(|e| *e < side - SHORT_BY_PX);
            // Beside the arm, only a face whose colour shows all of it, clearly and not
            // black (the arm is dark): the RGB camera may see the arm over part of what depth
            // sees. (Of a face that touching blocks share, each colour's share of one block.)
            let share = votes[color.index()] as f64
                / if many {
                    expected_area.min(total)
                } else {
                    total
                };
            if face.beside_arm
                && (!certain
                    || color == BlockColour::Black
                    || share < BESIDE_ARM_COLOR_FRACTION
                    || shape.as_ref().is_none_or(short))
            {
                continue;
            }
            if certain
                && !many
                && alone
                && shape.as_ref().is_some_and(short)
                && let Some(t) = shape_of(&aligned, ebox)?
                && !short(&t)
            {
                shape = Some(t);
            }
            let shape = match shape {
                Some(s) => s,
                None => match shape_of(&aligned, ebox)? {
                    Some(s) => s,
                    None => continue,
                },
            };
            let color_score = if certain {
                let frac = votes[color.index()] as f64 / total;
                let rival = if color == best {
                    second_frac
                } else {
                    best_frac
                };
                (frac / 0.7).min(1.0) * (1.0 - 0.5 * (rival / frac.max(1e-9)).min(1.0))
            } else {
                0.3
            };
            out.push(Candidate {
                color,
                found_by: if certain {
                    FoundBy::DepthAndColor
                } else {
                    FoundBy::Depth
                },
                shape,
                level: face.level,
                z_mm: face.mean_z_mm,
                h_mm: face.mean_h_mm,
                color_score,
                expected_side_px: side,
            });
        }
    }
    Ok(out)
}

/// Share of a face beside the arm that its colour must cover.
const BESIDE_ARM_COLOR_FRACTION: f64 = 0.6;

/// A colour outline this many pixels shorter than a face along either edge direction shows
/// only part of the top.
const SHORT_BY_PX: f64 = 2.0;

/// A colour blob on no depth reading: a block seen only in colour, assumed on the board.
fn color_only_candidate(
    det: &Detector,
    hm: &HeightMap,
    blob: &ColorBlob,
) -> Result<Option<Candidate>, VisionError> {
    // Which of the blob's pixels have depth.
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
    // With depth there, depth decides: an elevated face was fused already, a flat one is
    // a coloured patch on the board, not a block.
    if n == 0 || valid * 2 >= n {
        return Ok(None);
    }
    let s = det.colors.detector.block_size_mm;
    let (u, v) = (blob.centroid[0], blob.centroid[1]);
    let m = &det.to_world.m;
    let k = det.calib.intrinsics;
    let (rx, ry) = k
        .ray(u + f64::from(det.roi.x), v + f64::from(det.roi.y))
        .into();
    let denom = m[2][0] * rx + m[2][1] * ry + m[2][2];
    if denom.abs() < 1e-9 {
        return Ok(None);
    }
    // The camera depth at which this pixel's ray is one block above the board.
    let z_mm = (s - m[2][3]) / denom;
    if z_mm.is_nan() || z_mm <= 0.0 {
        return Ok(None);
    }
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

/// The colour a face's median HSV is nearest to, when no colour's thresholds cover it.
fn nearest_color(det: &Detector, frame: &Frame, face: &Face) -> Result<BlockColour, VisionError> {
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
