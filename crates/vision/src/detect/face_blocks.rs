//! The blocks one depth face holds: usually one; two or more when touching blocks of
//! different colours share a level. The face's top at full resolution, the colours that
//! cover it, each block's outline (the colour's, or the depth's where the colour shows only
//! part of the top) and its colour score.

use super::faces::Face;
use super::fuse::{AlignSample, FrameEvidence, face_window, nearest_color};
use super::geometry::{Candidate, Shape, shape_of};
use super::morph;
use super::outline::{FaceMasks, color_outline};
use super::votes::ColorVotes;
use super::{Detector, FoundBy, shift_px};
use crate::VisionError;
use crate::calibration::Parallax;
use crate::colors::BlockColour;
use opencv::core::Rect;
use std::borrow::Cow;

/// Share of a face beside the arm that its colour must cover.
const BESIDE_ARM_COLOR_FRACTION: f64 = 0.6;

/// A colour outline this many pixels shorter than a face along either edge direction shows
/// only part of the top.
const SHORT_BY_PX: f64 = 2.0;

/// The blocks `face` holds (registered with `parallax`, when known); `samples` gets the
/// face's alignment when its colour shows it reliably.
pub(super) fn face_candidates(
    det: &Detector,
    ev: &FrameEvidence<'_>,
    face: &Face,
    parallax: Option<Parallax>,
    samples: &mut Vec<AlignSample>,
) -> Result<Vec<Candidate>, VisionError> {
    let side = face.expected_side_px(det);
    let expected_area = side * side;
    let ebox = face_window(det, face);
    let shift = shift_px(parallax, face.mean_z_mm);
    let tight = top_face_mask(det, ev, face, ebox, shift, expected_area);
    // Colour is counted over the face and as far around it as the registration may be off.
    let reach = det.registration_slack_px(parallax);
    let (ew, eh) = (ebox.width as usize, ebox.height as usize);
    let grown = morph::dilate(&tight, ew, eh, reach);
    let votes = ColorVotes::count(ev.bits, det.roi.width as usize, ebox, &grown);
    // A face larger than one block may hold several blocks; of two colours or more, it does.
    let several = face.area_px as f64 > 1.6 * expected_area;
    let split = votes.block_sized(expected_area);
    let many = several && split.len() >= 2;
    let colourings = choose_colours(det, ev, face, &votes, split, many)?;
    let fit = FaceFit {
        det,
        ev,
        face,
        masks: FaceMasks {
            ebox,
            tight: &tight,
            shift,
            side_px: side,
            reach_px: reach,
            z_mm: face.mean_z_mm,
            top_h_mm: face.mean_h_mm,
            registered: parallax.is_some(),
        },
        expected_area_px: expected_area,
        votes,
        several,
        many,
    };
    let mut out = Vec::new();
    for colouring in colourings {
        fit.candidates_of(colouring, samples, &mut out)?;
    }
    Ok(out)
}

/// The face laid on its window `ebox` (both ROI pixels): 1 inside the face.
fn window_mask(face: &Face, ebox: Rect) -> Vec<u8> {
    let ew = ebox.width as usize;
    let mut core = vec![0u8; ew * ebox.height as usize];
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
    core
}

/// The top face at full resolution, on the window `ebox`: pixels near the face whose height
/// is the face's (the grid face also holds the upper half of the side faces; these do not),
/// opened by a pixel; the grid face itself when under 30 % of a block's area is left.
fn top_face_mask(
    det: &Detector,
    ev: &FrameEvidence<'_>,
    face: &Face,
    ebox: Rect,
    shift: Option<[f64; 2]>,
    expected_area: f64,
) -> Vec<u8> {
    let (ew, eh) = (ebox.width as usize, ebox.height as usize);
    let core = window_mask(face, ebox);
    let near = morph::dilate(&core, ew, eh, 2);
    let s_mm = det.colors.detector.block_size_mm;
    let (lo, hi) = (face.mean_h_mm - 0.3 * s_mm, face.mean_h_mm + 0.5 * s_mm);
    let mut tight = vec![0u8; ew * eh];
    let (lo, hi) = (lo as f32, hi as f32);
    for v in 0..eh {
        let line = v * ew..(v + 1) * ew;
        for (u, (t, n)) in tight[line.clone()].iter_mut().zip(&near[line]).enumerate() {
            if *n != 0 {
                let h = ev.hm.height_px(
                    det,
                    &ev.frame.depth_raw,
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
    if tight_n as f64 >= 0.3 * expected_area {
        tight
    } else {
        core
    }
}

/// A colour a face's block is given.
#[derive(Debug, Clone, Copy)]
struct Colouring {
    color: BlockColour,
    /// Its thresholds cover the face; otherwise it is only the nearest colour.
    certain: bool,
}

/// The colours of a face's blocks: each block-sized colour (`split`) when it holds several
/// (`many`), else the colour that covers it well enough, else the nearest colour.
fn choose_colours(
    det: &Detector,
    ev: &FrameEvidence<'_>,
    face: &Face,
    votes: &ColorVotes,
    split: Vec<BlockColour>,
    many: bool,
) -> Result<Vec<Colouring>, VisionError> {
    let certain = |color| Colouring {
        color,
        certain: true,
    };
    Ok(if many {
        split.into_iter().map(certain).collect()
    } else if votes.share(votes.best()) >= det.colors.detector.min_color_fraction {
        vec![certain(votes.best())]
    } else {
        vec![Colouring {
            color: nearest_color(det, ev.frame, face)?,
            certain: false,
        }]
    })
}

/// One face with its masks and votes: what each of its blocks is made from.
struct FaceFit<'a> {
    det: &'a Detector,
    ev: &'a FrameEvidence<'a>,
    face: &'a Face,
    masks: FaceMasks<'a>,
    /// A block's face area at this depth, pixels.
    expected_area_px: f64,
    votes: ColorVotes,
    /// The face is larger than one block's.
    several: bool,
    /// It holds several blocks of different colours.
    many: bool,
}

impl FaceFit<'_> {
    /// Pushes onto `out` the blocks of one colour the face holds.
    fn candidates_of(
        &self,
        colouring: Colouring,
        samples: &mut Vec<AlignSample>,
        out: &mut Vec<Candidate>,
    ) -> Result<(), VisionError> {
        let (shapes, aligned) = if colouring.certain {
            let (shapes, aligned) = self.colour_outline(colouring.color, samples)?;
            (shapes, Cow::Owned(aligned))
        } else {
            (Vec::new(), Cow::Borrowed(self.masks.tight))
        };
        // One block of this colour: where its colour shows only part of the face, the
        // depth's outline stands in.
        let alone = shapes.len() <= 1;
        let shapes: Vec<Option<Shape>> = if shapes.is_empty() {
            vec![None]
        } else {
            shapes.into_iter().map(Some).collect()
        };
        for shape in shapes {
            if let Some(c) = self.candidate(colouring, alone, shape, &aligned)? {
                out.push(c);
            }
        }
        Ok(())
    }

    /// The outlines of `color` on the face and the top face moved onto it; the move is
    /// pushed onto `samples` when it says something about the registration.
    fn colour_outline(
        &self,
        color: BlockColour,
        samples: &mut Vec<AlignSample>,
    ) -> Result<(Vec<Shape>, Vec<u8>), VisionError> {
        let ev = self.ev;
        let o = color_outline(
            self.det,
            ev.hm,
            ev.frame,
            ev.bits,
            &self.masks,
            color,
            self.several,
        )?;
        // Black is left out: next to the dark table or a shadow its colour says least.
        if !self.many && color != BlockColour::Black && o.reliable {
            samples.push(AlignSample {
                shift_px: o.shift_px,
                z_mm: self.face.mean_z_mm,
            });
        }
        Ok((o.shapes, o.aligned))
    }

    /// The block with outline `shape` (`None`: the colour gave none), unless the arm may
    /// hide part of it or no outline is left.
    fn candidate(
        &self,
        colouring: Colouring,
        alone: bool,
        shape: Option<Shape>,
        aligned: &[u8],
    ) -> Result<Option<Candidate>, VisionError> {
        if self.maybe_the_arm(colouring, shape.as_ref()) {
            return Ok(None);
        }
        let Some(shape) = self.outline_to_use(colouring, alone, shape, aligned)? else {
            return Ok(None);
        };
        let (color, certain) = (colouring.color, colouring.certain);
        Ok(Some(Candidate {
            color,
            found_by: if certain {
                FoundBy::DepthAndColor
            } else {
                FoundBy::Depth
            },
            shape,
            level: self.face.level,
            z_mm: self.face.mean_z_mm,
            h_mm: self.face.mean_h_mm,
            color_score: if certain {
                self.votes.color_score(color)
            } else {
                0.3
            },
            expected_side_px: self.masks.side_px,
        }))
    }

    /// Colour covering less than a face where depth sees a whole one: something hides part
    /// of the top from the RGB camera (the arm above it) or the colour fails on part of it.
    fn is_short(&self, s: &Shape) -> bool {
        s.extents_px()
            .iter()
            .any(|e| *e < self.masks.side_px - SHORT_BY_PX)
    }

    /// Beside the arm, only a face whose colour shows all of it, clearly and not black (the
    /// arm is dark) is a block: the RGB camera may see the arm over part of what depth sees.
    /// (Of a face that touching blocks share, each colour's share of one block.)
    fn maybe_the_arm(&self, colouring: Colouring, shape: Option<&Shape>) -> bool {
        let color = colouring.color;
        let total = self.votes.total();
        let share = self.votes.votes(color) as f64
            / if self.many {
                self.expected_area_px.min(total)
            } else {
                total
            };
        self.face.beside_arm
            && (!colouring.certain
                || color == BlockColour::Black
                || share < BESIDE_ARM_COLOR_FRACTION
                || shape.is_none_or(|s| self.is_short(s)))
    }

    /// The outline to report: the colour's, unless it is short where the depth's (moved
    /// onto the colour) is whole; the depth's where the colour gave none.
    fn outline_to_use(
        &self,
        colouring: Colouring,
        alone: bool,
        shape: Option<Shape>,
        aligned: &[u8],
    ) -> Result<Option<Shape>, VisionError> {
        let ebox = self.masks.ebox;
        if colouring.certain
            && !self.many
            && alone
            && shape.as_ref().is_some_and(|s| self.is_short(s))
            && let Some(t) = shape_of(aligned, ebox)?
            && !self.is_short(&t)
        {
            return Ok(Some(t));
        }
        match shape {
            Some(s) => Ok(Some(s)),
            None => shape_of(aligned, ebox),
        }
    }
}
