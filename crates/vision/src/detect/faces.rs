//! Top faces from depth: the connected regions of each stack level.

use super::Detector;
use super::height::{DEPTH_STEP, HeightMap, TOO_TALL};
use super::morph;
use opencv::core::Rect;

/// The top face of a block (or of touching blocks on one level) seen in depth.
#[derive(Debug, Clone)]
pub(crate) struct Face {
    pub level: u8,
    /// Bounding box, ROI pixels.
    pub bbox: Rect,
    /// 1 inside the face, per pixel of `bbox`.
    pub mask: Vec<u8>,
    pub area_px: usize,
    /// Mean camera depth over the face, mm.
    pub mean_z_mm: f64,
    /// Median height above the board, mm (the median: the region also holds the upper part
    /// of the block's side faces).
    pub mean_h_mm: f64,
    /// It touches the arm, which stands far above it (its outline must then be whole).
    pub beside_arm: bool,
}

impl Face {
    /// Expected side of a block's face at this face's depth, pixels.
    pub fn expected_side_px(&self, det: &Detector) -> f64 {
        det.colors.detector.block_size_mm * det.focal_px / self.mean_z_mm.max(1.0)
    }
}

/// Every level's connected regions large enough to be a face, split where a one-pixel
/// opening breaks them (side-face slivers, thin bridges between touching blocks).
pub(crate) fn top_faces(det: &Detector, hm: &HeightMap) -> Vec<Face> {
    let d = &det.colors.detector;
    let cam_z = det.camera_height_mm();
    // Faces are partly lost at their edges to depth blur: accept 60 % of the smallest.
    let min_area: Vec<usize> = (0..=d.max_level)
        .map(|level| {
            let z = (cam_z - f64::from(level) * d.block_size_mm).max(50.0);
            // In grid cells.
            let side = d.min_face_side_mm * det.focal_px / z / DEPTH_STEP as f64;
            (0.6 * side * side).ceil() as usize
        })
        .collect();
    let (w, h) = (hm.w, hm.h);
    let mut seen = vec![false; w * h];
    let mut stack = Vec::new();
    let mut faces = Vec::new();
    for start in 0..w * h {
        let level = hm.level[start];
        if level == 0 || level == TOO_TALL || seen[start] {
            continue;
        }
        // Flood the same-level region (8-connected).
        seen[start] = true;
        stack.push(start);
        let mut pixels = Vec::new();
        let mut b = [usize::MAX, usize::MAX, 0, 0];
        while let Some(i) = stack.pop() {
            pixels.push(i);
            let (u, v) = (i % w, i / w);
            b = [b[0].min(u), b[1].min(v), b[2].max(u), b[3].max(v)];
            for y in v.saturating_sub(1)..(v + 2).min(h) {
                for x in u.saturating_sub(1)..(u + 2).min(w) {
                    let j = y * w + x;
                    if !seen[j] && hm.level[j] == level {
                        seen[j] = true;
                        stack.push(j);
                    }
                }
            }
        }
        let need = min_area[usize::from(level)];
        if pixels.len() < need {
            continue;
        }
        // The region in its box with one pixel of border, opened, split.
        let (x0, y0) = (b[0].saturating_sub(1), b[1].saturating_sub(1));
        let (x1, y1) = ((b[2] + 2).min(w), (b[3] + 2).min(h));
        let (bw, bh) = (x1 - x0, y1 - y0);
        let mut band = vec![0u8; bw * bh];
        for &i in &pixels {
            band[(i / w - y0) * bw + (i % w - x0)] = 1;
        }
        let opened = morph::open(&band, bw, bh, 1);
        for region in morph::regions(&opened, bw, bh, need) {
            let [rx0, ry0, rx1, ry1] = region.bbox;
            // Back to ROI pixels: each grid cell covers DEPTH_STEP x DEPTH_STEP pixels.
            let g = DEPTH_STEP;
            let (lw, lh) = ((rx1 - rx0 + 1) * g, (ry1 - ry0 + 1) * g);
            let mut mask = vec![0u8; lw * lh];
            let (mut zs, mut nz) = (0.0f64, 0usize);
            let mut hs = Vec::with_capacity(region.pixels.len());
            let mut beside_arm = false;
            for &i in &region.pixels {
                let (u, v) = (i % bw, i / bw);
                for dy in 0..g {
                    let row = ((v - ry0) * g + dy) * lw + (u - rx0) * g;
                    mask[row..row + g].fill(1);
                }
                let j = (y0 + v) * w + x0 + u;
                beside_arm |= hm.beside_arm.get(j).copied().unwrap_or(false);
                if hm.z_mm[j].is_finite() {
                    zs += f64::from(hm.z_mm[j]);
                    hs.push(hm.height_mm[j]);
                    nz += 1;
                }
            }
            if nz == 0 {
                continue;
            }
            let (bx, by) = (((x0 + rx0) * g) as i32, ((y0 + ry0) * g) as i32);
            // Clip to the ROI (the last grid cell may reach past it).
            let cw = (lw as i32).min(det.roi.width - bx);
            let ch = (lh as i32).min(det.roi.height - by);
            if cw <= 0 || ch <= 0 {
                continue;
            }
            let mask = if (cw as usize, ch as usize) == (lw, lh) {
                mask
            } else {
                (0..ch as usize)
                    .flat_map(|r| mask[r * lw..r * lw + cw as usize].to_vec())
                    .collect()
            };
            faces.push(Face {
                level,
                bbox: Rect::new(bx, by, cw, ch),
                area_px: mask.iter().filter(|m| **m != 0).count(),
                mask,
                mean_z_mm: zs / nz as f64,
                mean_h_mm: f64::from(median(&mut hs)),
                beside_arm,
            });
        }
    }
    faces
}

/// Median of some values (they are reordered).
fn median(v: &mut [f32]) -> f32 {
    if v.is_empty() {
        return f32::NAN;
    }
    let mid = v.len() / 2;
    v.select_nth_unstable_by(mid, f32::total_cmp);
    v[mid]
}
