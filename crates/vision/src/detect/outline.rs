//! A block's outline from its colour, inside its top face as depth sees it.
//!
//! Depth says where a top face is, colour says exactly where its edges are. Three things
//! stand between them:
//! - **Registration.** The depth image is mapped onto the RGB image with an affine fitted on
//!   the board; nearer the camera the depth camera's offset shifts a face by a pixel or more
//!   per level (the parallax). When the calibration knows the parallax the face is already
//!   in place; otherwise the face is slid, a pixel at a time up to the registration slack,
//!   to where it best matches its colour on the face's outer half (away from the optical
//!   axis: that half shows no side faces, so the colour there is the top face alone).
//! - **Look-alikes.** The board in a shadow is as grey as a dark grey block; the colour of a
//!   block much brighter than the block's own top face is not the block.
//! - **The board's edge.** Colour whose depth puts it off the board is the table.
//!
//! What is left, within a pixel of the aligned face, closed (the paper's closing fills
//! specular highlights and dark seams), gives the outline.

use super::Detector;
use super::geometry::{Shape, shape_of};
use super::height::HeightMap;
use super::morph;
use super::pieces::{MIN_ROW_LENGTH_FACES, pieces};
use super::shift_match::ShiftMatch;
use crate::VisionError;
use crate::colors::BlockColour;
use crate::frame::Frame;
use opencv::core::Rect;

/// How much brighter than the bright end of its face (the 80th percentile; at least this
/// many 8-bit units, and at least 1.6 times it) a pixel of the block's colour may be before
/// it is something else.
const BRIGHTER_BY: f64 = 30.0;

/// A face's window and its top face laid on it.
pub(crate) struct FaceMasks<'a> {
    /// The window, ROI pixels.
    pub ebox: Rect,
    /// The top face at full resolution, as registered.
    pub tight: &'a [u8],
    /// The parallax shift at the face's depth (already applied to `tight`).
    pub shift: Option<[f64; 2]>,
    /// A face's side at this depth, pixels.
    pub side_px: f64,
    /// How far (pixels) the face may be slid onto its colour.
    pub reach_px: usize,
    /// Camera depth of the face, mm.
    pub z_mm: f64,
    /// Height of the face above the board, mm.
    pub top_h_mm: f64,
    /// Whether the registration at the face's depth is known (the calibration's or the
    /// frame's parallax).
    pub registered: bool,
}

/// What [`color_outline`] makes of a face.
pub(crate) struct Outline {
    /// The block's outline (the blocks', largest first, when the face holds several);
    /// empty when too little of the colour is there.
    pub shapes: Vec<Shape>,
    /// The top face moved onto its colour.
    pub aligned: Vec<u8>,
    /// How far it had to be moved, pixels (to a fraction of a pixel; the move itself is by
    /// whole pixels).
    pub shift_px: [f64; 2],
    /// Whether the move was clearly the best one (its colour showed the face's edges).
    pub reliable: bool,
}

/// The outline of a block of `color` whose top face is `masks.tight` (of every block of the
/// colour when `several` blocks share the face), and the top face moved to where its colour
/// is.
pub(crate) fn color_outline(
    det: &Detector,
    hm: &HeightMap,
    frame: &Frame,
    bits: &[u8],
    masks: &FaceMasks<'_>,
    color: BlockColour,
    several: bool,
) -> Result<Outline, VisionError> {
    let d = &det.colors.detector;
    let ebox = masks.ebox;
    let (ew, eh) = (ebox.width as usize, ebox.height as usize);
    let mut mine = own_color(det, frame, bits, masks, color);
    off_board(det, hm, frame, masks, color, &mut mine);
    let (aligned, shift_px, reliable) = align(masks, det, &mine);
    let outlines_within = |face: &[u8], grow_px: usize| -> Result<Vec<Shape>, VisionError> {
        let grown = morph::dilate(face, ew, eh, grow_px);
        let mask: Vec<u8> = mine
            .iter()
            .zip(&grown)
            .map(|(m, g)| u8::from(*m != 0 && *g != 0))
            .collect();
        let mask = morph::close(&mask, ew, eh, usize::from(d.close_px / 2));
        let expected_area = masks.side_px * masks.side_px;
        let min_area = 0.4 * expected_area;
        Ok(
            if (mask.iter().filter(|m| **m != 0).count() as f64) < min_area {
                Vec::new()
            } else if several {
                pieces(&mask, ebox, masks.side_px, min_area)?
            } else {
                // The largest outline is the block.
                shape_of(&mask, ebox)?.into_iter().collect()
            },
        )
    };
    let mut shapes = outlines_within(&aligned, 1)?;
    // An outline longer than a face may hold, beyond the top's outer edge, the top of a
    // block of its own colour below it: the pixel of slack round the face and the closing
    // join it on, and the centre (taken from the outer edge in, since the side faces
    // towards the optical axis widen the colour on the inner side) moves out by a few
    // millimetres; so does the top of the side face the depth camera sees there (it lies
    // over the lower block's top in the RGB image). Where the registration is known the
    // aligned face is where the top is: such an outline is taken again from the colour on
    // the face's top alone, no pixel round it.
    if masks.registered && shapes.iter().any(|s| too_long(s, masks.side_px)) {
        let top = top_alone(det, hm, frame, masks, &aligned);
        let mut tight = outlines_within(&top, 0)?;
        let longest = |x: &Shape| x.extents_px().iter().copied().fold(0.0, f64::max);
        let centre = |x: &Shape| [f64::from(x.rect.center.x), f64::from(x.rect.center.y)];
        let k = &det.calib.intrinsics;
        // The optical axis, ROI pixels.
        let axis = [k.cx - f64::from(det.roi.x), k.cy - f64::from(det.roi.y)];
        for s in &mut shapes {
            if !too_long(s, masks.side_px) {
                continue;
            }
            let c = centre(s);
            let off = |x: &Shape| (centre(x)[0] - c[0]).hypot(centre(x)[1] - c[1]);
            let Some(nearest) =
                (0..tight.len()).min_by(|a, b| off(&tight[*a]).total_cmp(&off(&tight[*b])))
            else {
                continue;
            };
            // Only an outline the top alone makes clearly shorter, or whose centre it moves
            // in from beyond the top's outer edge: otherwise the length was the colour's
            // blur or a side face, and the outline with the slack shows the edges better.
            let t = &tight[nearest];
            let from_axis = [c[0] - axis[0], c[1] - axis[1]];
            let out_px = ((c[0] - centre(t)[0]) * from_axis[0]
                + (c[1] - centre(t)[1]) * from_axis[1])
                / from_axis[0].hypot(from_axis[1]).max(1e-9);
            if longest(s) - longest(t) > TRIMMED_BY_PX || out_px > LEAKED_OUT_PX {
                *s = tight.swap_remove(nearest);
            }
        }
    }
    Ok(Outline {
        shapes,
        aligned,
        shift_px,
        reliable,
    })
}

/// The pixels of the aligned face `aligned` no lower than [`TOP_ALONE_BAND`] of a block
/// under the face's top: its top, without the upper part of the side faces.
fn top_alone(
    det: &Detector,
    hm: &HeightMap,
    frame: &Frame,
    masks: &FaceMasks<'_>,
    aligned: &[u8],
) -> Vec<u8> {
    let ebox = masks.ebox;
    let ew = ebox.width as usize;
    let lowest = (masks.top_h_mm - TOP_ALONE_BAND * det.colors.detector.block_size_mm) as f32;
    aligned
        .iter()
        .enumerate()
        .map(|(i, &a)| {
            let (u, v) = (ebox.x as usize + i % ew, ebox.y as usize + i / ew);
            u8::from(a != 0 && hm.height_px(det, &frame.depth_raw, u, v, masks.shift) >= lowest)
        })
        .collect()
}

/// How far under a face's top (fraction of a block) its top alone reaches: the depth's noise
/// on a top, well short of the third of a block the face itself takes in.
const TOP_ALONE_BAND: f64 = 0.15;

/// Whether `shape` is longer than one face along an edge by more than a colour's blur, and
/// not long enough to be a row of two.
fn too_long(shape: &Shape, side_px: f64) -> bool {
    shape
        .extents_px()
        .iter()
        .any(|e| *e > side_px + LONGER_BY_PX && *e < MIN_ROW_LENGTH_FACES * side_px)
}

/// An outline this many pixels longer than a face along an edge holds more than its block.
const LONGER_BY_PX: f64 = 2.5;

/// How much shorter the top alone must make an outline for it to be taken instead, pixels.
const TRIMMED_BY_PX: f64 = 2.5;

/// How far further out from the optical axis than the top alone an outline's centre may lie
/// before it has taken on colour beyond the top's outer edge, pixels.
const LEAKED_OUT_PX: f64 = 0.75;

/// The window's pixels of `color` that are not much brighter than the block's top face.
fn own_color(
    det: &Detector,
    frame: &Frame,
    bits: &[u8],
    masks: &FaceMasks<'_>,
    color: BlockColour,
) -> Vec<u8> {
    let ebox = masks.ebox;
    let (ew, eh) = (ebox.width as usize, ebox.height as usize);
    let rw = det.roi.width as usize;
    let fw = frame.width as usize;
    let bit = 1u8 << color.index();
    // Per window pixel: 0 when not of the colour, else its brightness (the largest
    // channel) plus one.
    let mut value = vec![0u16; ew * eh];
    let mut on_face = Vec::with_capacity(ew * eh / 2);
    for v in 0..eh {
        let b_row = &bits[(ebox.y as usize + v) * rw + ebox.x as usize..][..ew];
        let p0 = ((det.roi.y as usize + ebox.y as usize + v) * fw
            + det.roi.x as usize
            + ebox.x as usize)
            * 3;
        let rgb = &frame.rgb[p0..p0 + 3 * ew];
        let line = v * ew..(v + 1) * ew;
        for (((val, b), p), t) in value[line.clone()]
            .iter_mut()
            .zip(b_row)
            .zip(rgb.chunks_exact(3))
            .zip(&masks.tight[line])
        {
            if b & bit != 0 {
                let x = p[0].max(p[1]).max(p[2]);
                *val = u16::from(x) + 1;
                if *t != 0 {
                    on_face.push(x);
                }
            }
        }
    }
    // The bright end of the face's own brightness: a face half in a shadow keeps its lit
    // half.
    let brightest = match on_face.len() {
        0 => 256,
        n => {
            let upper = f64::from(*on_face.select_nth_unstable(n * 4 / 5).1);
            (upper + (0.6 * upper).max(BRIGHTER_BY)).min(255.0) as u16 + 1
        }
    };
    value
        .iter()
        .map(|&x| u8::from(x != 0 && x <= brightest))
        .collect()
}

/// The top face moved by the whole-pixel shift (up to `masks.reach_px`) that best matches
/// `mine` over the face's outer half, the smallest shift among equals; the shift to a
/// fraction of a pixel; and whether it beat every other shift by a clear margin.
fn align(masks: &FaceMasks<'_>, det: &Detector, mine: &[u8]) -> (Vec<u8>, [f64; 2], bool) {
    let ebox = masks.ebox;
    let (ew, eh) = (ebox.width as usize, ebox.height as usize);
    let t = masks.tight;
    let reach = masks.reach_px as i32;
    let (mut sx, mut sy, mut n) = (0.0, 0.0, 0usize);
    for (v, row) in t.chunks_exact(ew).enumerate() {
        for (u, &m) in row.iter().enumerate() {
            if m != 0 {
                sx += u as f64;
                sy += v as f64;
                n += 1;
            }
        }
    }
    if n == 0 || reach == 0 {
        return (t.to_vec(), [0.0, 0.0], false);
    }
    let c = [sx / n as f64, sy / n as f64];
    // The optical axis in window pixels, and the outward direction from it.
    let k = &det.calib.intrinsics;
    let pp = [
        k.cx - f64::from(det.roi.x + ebox.x),
        k.cy - f64::from(det.roi.y + ebox.y),
    ];
    let r = [c[0] - pp[0], c[1] - pp[1]];
    let rn = r[0].hypot(r[1]);
    // The outer half: the pixels on the outer side of the line through the face's centre
    // across the radial direction (all of it near the optical axis).
    let all = rn <= 0.3 * masks.side_px;
    let outer =
        |u: usize, v: usize| all || (u as f64 - c[0]) * r[0] + (v as f64 - c[1]) * r[1] >= 0.0;
    let matcher = ShiftMatch::new(t, mine, ew, eh, outer);
    let mut scores = Vec::with_capacity(((2 * reach + 1) * (2 * reach + 1)) as usize);
    for dy in -reach..=reach {
        for dx in -reach..=reach {
            scores.push((matcher.misses(dx, dy), dx * dx + dy * dy, dx, dy));
        }
    }
    let by_shift = scores.clone();
    let score_at = |x: i32, y: i32| {
        by_shift
            .iter()
            .find(|s| (s.2, s.3) == (x, y))
            .map(|s| s.0 as f64)
    };
    scores.sort_unstable();
    let (best, dx, dy) = (scores[0].0, scores[0].2, scores[0].3);
    // To a fraction of a pixel: the misses grow about linearly on both sides of the best
    // shift (a V), whose tip lies towards the lower neighbour.
    let refine = |lo: Option<f64>, hi: Option<f64>| match (lo, hi) {
        (Some(a), Some(c)) => {
            let b = best as f64;
            let rise = a.max(c) - b;
            if rise > 0.0 {
                (a - c) / (2.0 * rise)
            } else {
                0.0
            }
        }
        _ => 0.0,
    };
    let sub = [
        f64::from(dx) + refine(score_at(dx - 1, dy), score_at(dx + 1, dy)),
        f64::from(dy) + refine(score_at(dx, dy - 1), score_at(dx, dy + 1)),
    ];
    // Clearly best: every shift that is not a neighbour of it misses more by a few pixels.
    let margin = (0.02 * masks.side_px * masks.side_px).max(4.0) as usize;
    let reliable = scores[1..]
        .iter()
        .filter(|s| (s.2 - dx).abs() > 1 || (s.3 - dy).abs() > 1)
        .all(|s| s.0 >= best + margin);
    if (dx, dy) == (0, 0) {
        return (t.to_vec(), sub, reliable);
    }
    // The face moved by whole pixels: each row copied from row v - dy, columns shifted.
    let mut out = vec![0u8; ew * eh];
    let d = dx.unsigned_abs() as usize;
    for v in 0..eh {
        let src = v as i32 - dy;
        if src < 0 || src >= eh as i32 || d >= ew {
            continue;
        }
        let from = &t[src as usize * ew..(src as usize + 1) * ew];
        let to = &mut out[v * ew..(v + 1) * ew];
        if dx >= 0 {
            to[d..].copy_from_slice(&from[..ew - d]);
        } else {
            to[..ew - d].copy_from_slice(&from[d..]);
        }
    }
    (out, sub, reliable)
}

/// The paper's board-region check per pixel: colour off the board is not the block. Each
/// pixel's own depth says where it is when the registration at the face's depth is known,
/// or for black (the dark table next to a tall stack near the edge looks like a black
/// block); otherwise a misregistered depth would move the face's own edge off the board,
/// and the check is that no part of a block's top, at its height, lies off the board. Only
/// near the board's edge: a face well inside cannot reach off it.
fn off_board(
    det: &Detector,
    hm: &HeightMap,
    frame: &Frame,
    masks: &FaceMasks<'_>,
    color: BlockColour,
    mask: &mut [u8],
) {
    let d = &det.colors.detector;
    let ebox = masks.ebox;
    let ew = ebox.width as usize;
    let (bx, by) = (det.region.half_x_mm, det.region.half_y_mm);
    let centre = [
        f64::from(ebox.x) + 0.5 * f64::from(ebox.width),
        f64::from(ebox.y) + 0.5 * f64::from(ebox.height),
    ];
    let near_edge = hm
        .world_px(
            det,
            &frame.depth_raw,
            centre[0] as usize,
            centre[1] as usize,
            masks.shift,
        )
        .is_none_or(|w| {
            w[0].abs() > bx - 3.0 * d.block_size_mm || w[1].abs() > by - 3.0 * d.block_size_mm
        });
    if !near_edge {
        return;
    }
    let own_depth = masks.registered || color == BlockColour::Black;
    let (ox, oy) = (f64::from(det.roi.x), f64::from(det.roi.y));
    for (i, m) in mask.iter_mut().enumerate() {
        if *m != 0 {
            let (u, v) = (ebox.x as usize + i % ew, ebox.y as usize + i / ew);
            let w = if own_depth {
                hm.world_px(det, &frame.depth_raw, u, v, masks.shift)
            } else {
                Some(
                    det.calib
                        .pixel_to_world(u as f64 + ox, v as f64 + oy, masks.z_mm),
                )
            };
            if w.is_some_and(|w| w[0].abs() > bx || w[1].abs() > by) {
                *m = 0;
            }
        }
    }
}
