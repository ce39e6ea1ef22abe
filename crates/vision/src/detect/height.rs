//! Height of every board pixel above the board, and its stack level.

use super::Detector;
use crate::depth::fit_plane;
use crate::{CvContext, VisionError};
use opencv::core::Mat;
use opencv::imgproc;
use opencv::prelude::*;

/// Depth is sampled every this many RGB pixels in each direction.
pub(crate) const DEPTH_STEP: usize = 2;

/// Level value of pixels above the highest stack level (or the arm): never a top face.
pub(crate) const TOO_TALL: u8 = u8::MAX;

/// Per depth grid cell (every [`DEPTH_STEP`]-th ROI pixel): camera depth, height above the
/// board and stack level.
#[derive(Debug)]
pub(crate) struct HeightMap {
    pub w: usize,
    pub h: usize,
    /// Camera depth (eq. 4), mm; NaN where there is no reading.
    pub z_mm: Vec<f32>,
    /// Height above the board, mm; NaN where there is no reading.
    pub height_mm: Vec<f32>,
    /// 0: board or no reading; 1..=max_level: the level a block top at this height has;
    /// [`TOO_TALL`]: above that, or connected to the arm.
    pub level: Vec<u8>,
    /// Cells of top faces kept beside the arm (see `blocks_beside_the_arm`).
    pub beside_arm: Vec<bool>,
    /// Per level: pixel count and bounding box `[x0, y0, x1, y1]` (inclusive).
    pub level_boxes: Vec<(usize, [usize; 4])>,
    /// Share of the board's grid cells with a depth reading.
    pub coverage: f64,
    /// The board plane taken out of the heights, per ROI pixel: `a u + b v + c`, mm.
    pub plane_px: [f64; 3],
}

impl HeightMap {
    pub fn compute(det: &Detector, depth_raw: &[u16]) -> Result<HeightMap, VisionError> {
        let (w, h) = (det.grid_w, det.grid_h);
        let m = &det.to_world.m;
        // World coordinate k of a pixel at camera depth Z: Z * (mk0 rx + mk1 ry + mk2) + mk3,
        // split into a per-column and a per-row part.
        let col =
            |k: usize| -> Vec<f32> { det.ray_x.iter().map(|rx| (m[k][0] * rx) as f32).collect() };
        let row = |k: usize| -> Vec<f32> {
            det.ray_y
                .iter()
                .map(|ry| (m[k][1] * ry + m[k][2]) as f32)
                .collect()
        };
        let (xc, yc, zc) = (col(0), col(1), col(2));
        let (xr, yr, zr) = (row(0), row(1), row(2));
        let (tx, ty, tz) = (m[0][3] as f32, m[1][3] as f32, m[2][3] as f32);
        // Pixels whose world point lies off the board (half a block of slack) are left out:
        // the paper's board-region filter, applied before any work is spent on them.
        let s = det.colors.detector.block_size_mm;
        let bx = (det.region.half_x_mm + 0.5 * s) as f32;
        let by = (det.region.half_y_mm + 0.5 * s) as f32;
        let mut z_mm = vec![f32::NAN; w * h];
        let mut height_mm = vec![f32::NAN; w * h];
        let mut valid = 0usize;
        for v in 0..h {
            let span = v * w..(v + 1) * w;
            let zs = &mut z_mm[span.clone()];
            let hs = &mut height_mm[span.clone()];
            let idx = &det.depth_index[span];
            let (xrv, yrv, zrv) = (xr[v], yr[v], zr[v]);
            for u in 0..w.min(zs.len()).min(hs.len()).min(idx.len()) {
                // Registration: the depth pixel the depth-to-RGB affine puts here.
                let raw = depth_raw.get(idx[u] as usize).copied().unwrap_or(0);
                let mut d = det.lut.mm(raw);
                if !d.is_finite() {
                    continue;
                }
                // Nearer than the board, the depth camera's offset shifts the point in the
                // RGB image: look again where a surface at this depth comes from (twice, so
                // a face's edge settles).
                if det.parallax.is_some() {
                    let (gu, gv) = (
                        f64::from(det.roi.x) + (u * DEPTH_STEP) as f64,
                        f64::from(det.roi.y) + (v * DEPTH_STEP) as f64,
                    );
                    for _ in 0..2 {
                        let Some(shift) = det.parallax_shift_px(f64::from(d)) else {
                            break;
                        };
                        let j = det.depth_index_at(gu, gv, shift);
                        let again = det.lut.mm(depth_raw.get(j as usize).copied().unwrap_or(0));
                        if !again.is_finite() {
                            break;
                        }
                        d = again;
                    }
                }
                let x = d * (xc[u] + xrv) + tx;
                let y = d * (yc[u] + yrv) + ty;
                zs[u] = d;
                if x.abs() <= bx && y.abs() <= by {
                    valid += 1;
                    hs[u] = d * (zc[u] + zrv) + tz;
                }
            }
        }
        let mut map = HeightMap {
            w,
            h,
            z_mm,
            height_mm,
            level: Vec::new(),
            beside_arm: Vec::new(),
            level_boxes: Vec::new(),
            coverage: valid as f64 / det.board_px.max(1) as f64,
            plane_px: [0.0; 3],
        };
        map.flatten_board(det);
        map.bin_levels(det);
        map.drop_arm(det)?;
        Ok(map)
    }

    /// Takes out what tilt or offset the calibration leaves in the board: a plane fitted to
    /// the board pixels (those near height 0, inside the board) is subtracted.
    fn flatten_board(&mut self, det: &Detector) {
        let s = det.colors.detector.block_size_mm;
        let m = &det.to_world.m;
        let (hx, hy) = (det.region.half_x_mm - 20.0, det.region.half_y_mm - 20.0);
        let mut samples = Vec::with_capacity(self.w * self.h / 16);
        for v in (0..self.h).step_by(4) {
            for u in (0..self.w).step_by(4) {
                let i = v * self.w + u;
                let hgt = self.height_mm[i];
                if hgt.is_nan() || hgt.abs() >= (0.4 * s) as f32 {
                    continue;
                }
                let z = f64::from(self.z_mm[i]);
                let (rx, ry) = (det.ray_x[u], det.ray_y[v]);
                let x = z * (m[0][0] * rx + m[0][1] * ry + m[0][2]) + m[0][3];
                let y = z * (m[1][0] * rx + m[1][1] * ry + m[1][2]) + m[1][3];
                if x.abs() < hx && y.abs() < hy {
                    samples.push((u as f32, v as f32, hgt));
                }
            }
        }
        let Some(p) = fit_plane(&samples, 6.0) else {
            return;
        };
        // A plane that far off is not the board's tilt (the board is mostly covered).
        let (wf, hf) = (self.w as f64, self.h as f64);
        let worst = [(0.0, 0.0), (wf, 0.0), (0.0, hf), (wf, hf)]
            .iter()
            .map(|(u, v)| (p[0] * u + p[1] * v + p[2]).abs())
            .fold(0.0, f64::max);
        if worst > 0.5 * s {
            return;
        }
        let g = DEPTH_STEP as f64;
        self.plane_px = [p[0] / g, p[1] / g, p[2]];
        let (a, b, c) = (p[0] as f32, p[1] as f32, p[2] as f32);
        for (v, row) in self.height_mm.chunks_exact_mut(self.w).enumerate() {
            let mut off = b * v as f32 + c;
            for hgt in row {
                *hgt -= off;
                off += a;
            }
        }
    }

    fn bin_levels(&mut self, det: &Detector) {
        let s = det.colors.detector.block_size_mm as f32;
        let max_level = det.colors.detector.max_level;
        let top = (f32::from(max_level) + 0.5) * s;
        self.level = vec![0; self.w * self.h];
        self.level_boxes = vec![(0, [usize::MAX, usize::MAX, 0, 0]); usize::from(max_level) + 1];
        for (v, (hrow, lrow)) in self
            .height_mm
            .chunks_exact(self.w)
            .zip(self.level.chunks_exact_mut(self.w))
            .enumerate()
        {
            for (u, (&hgt, l)) in hrow.iter().zip(lrow.iter_mut()).enumerate() {
                // No reading is no level.
                if hgt.is_nan() || hgt < 0.5 * s {
                    continue;
                }
                if hgt >= top {
                    *l = TOO_TALL;
                    continue;
                }
                let lv = (hgt / s + 0.5) as u8;
                *l = lv;
                let b = &mut self.level_boxes[usize::from(lv)];
                b.0 += 1;
                b.1 = [b.1[0].min(u), b.1[1].min(v), b.1[2].max(u), b.1[3].max(v)];
            }
        }
    }

    /// Anything standing out of the board and connected to the base is the arm (or held by
    /// it): its pixels become [`TOO_TALL`]. Board pixels with no depth reading connect too:
    /// the arm's top is nearer the camera than the Kinect can measure, and what the depth
    /// camera cannot see beside the arm is hidden by it.
    fn drop_arm(&mut self, det: &Detector) -> Result<(), VisionError> {
        let Some((c, r)) = det.base_px else {
            return Ok(());
        };
        let unread: Vec<bool> = self
            .z_mm
            .iter()
            .zip(&det.board_cells)
            .map(|(z, on)| *on && z.is_nan())
            .collect();
        let armlike = |i: usize| self.level[i] != 0 || unread[i];
        let in_disc = |u: usize, v: usize| (u as f64 - c[0]).hypot(v as f64 - c[1]) <= r;
        let (u0, u1) = (
            (c[0] - r).floor().max(0.0) as usize,
            ((c[0] + r).ceil().max(0.0) as usize).min(self.w),
        );
        let (v0, v1) = (
            (c[1] - r).floor().max(0.0) as usize,
            ((c[1] + r).ceil().max(0.0) as usize).min(self.h),
        );
        let touches = (v0..v1).any(|v| (u0..u1).any(|u| in_disc(u, v) && armlike(v * self.w + u)));
        if !touches {
            return Ok(());
        }
        let elevated: Vec<u8> = (0..self.level.len())
            .map(|i| u8::from(armlike(i)))
            .collect();
        let mask = Mat::new_rows_cols_with_data::<u8>(self.h as i32, self.w as i32, &elevated)
            .doing("wrapping the elevated mask")?;
        let mut labels = Mat::default();
        imgproc::connected_components(&mask, &mut labels, 8, opencv::core::CV_32S)
            .doing("finding what is connected to the arm's base")?;
        let lab = labels.data_typed::<i32>().doing("reading labels")?;
        let mut arm = std::collections::BTreeSet::new();
        for v in v0..v1 {
            for u in u0..u1 {
                let l = lab[v * self.w + u];
                if l != 0 && in_disc(u, v) {
                    arm.insert(l);
                }
            }
        }
        let keep = self.blocks_beside_the_arm(det, lab, &arm, &unread);
        for (i, l) in lab.iter().enumerate() {
            if arm.contains(l) && !keep[i] {
                self.level[i] = TOO_TALL;
            }
        }
        self.beside_arm = keep;
        // Recount the level boxes without the arm.
        for b in &mut self.level_boxes {
            b.0 = 0;
        }
        for &l in &self.level {
            if l != 0 && l != TOO_TALL {
                self.level_boxes[usize::from(l)].0 += 1;
            }
        }
        Ok(())
    }

    /// The depth pixel (index into the depth image) registered onto ROI pixel (u, v) for a
    /// surface whose registration is `shift` pixels off the board-level affine's (the
    /// parallax at its depth; `None`: none); `u32::MAX` when there is none.
    #[inline]
    fn depth_index(det: &Detector, u: usize, v: usize, shift: Option<[f64; 2]>) -> u32 {
        match shift {
            None => det
                .px_index
                .get(v * det.roi.width as usize + u)
                .copied()
                .unwrap_or(u32::MAX),
            Some(s) => det.depth_index_at(
                f64::from(det.roi.x) + u as f64,
                f64::from(det.roi.y) + v as f64,
                s,
            ),
        }
    }

    /// The cells of top faces that touch the arm only where the arm stands far above them
    /// (seen past the gripper, which stands 40 cm up at home): a whole face on one level,
    /// none of whose neighbours is arm at about its height (fingers holding it), and at least
    /// one of which is arm two blocks or more higher, or no reading (nearer than the Kinect
    /// measures). A whole face next to one of these is a block on it, not the arm, and so is
    /// a whole face standing only on those (a pyramid's second row on a first row that
    /// reaches the base).
    fn blocks_beside_the_arm(
        &self,
        det: &Detector,
        lab: &[i32],
        arm: &std::collections::BTreeSet<i32>,
        unread: &[bool],
    ) -> Vec<bool> {
        let (w, h) = (self.w, self.h);
        let s = det.colors.detector.block_size_mm as f32;
        let max_level = det.colors.detector.max_level;
        let cam_z = det.camera_height_mm();
        let in_arm = |i: usize| arm.contains(&lab[i]);
        // The arm's same-level regions, and which are whole faces.
        let mut region_of = vec![usize::MAX; w * h];
        let mut regions: Vec<(u8, Vec<usize>, bool)> = Vec::new();
        let mut stack = Vec::new();
        for start in 0..w * h {
            let level = self.level[start];
            if region_of[start] != usize::MAX || level == 0 || level > max_level || !in_arm(start) {
                continue;
            }
            let id = regions.len();
            let mut region = Vec::new();
            region_of[start] = id;
            stack.push(start);
            while let Some(i) = stack.pop() {
                region.push(i);
                let (u, v) = (i % w, i / w);
                for y in v.saturating_sub(1)..(v + 2).min(h) {
                    for x in u.saturating_sub(1)..(u + 2).min(w) {
                        let j = y * w + x;
                        if region_of[j] == usize::MAX && self.level[j] == level && in_arm(j) {
                            region_of[j] = id;
                            stack.push(j);
                        }
                    }
                }
            }
            let z = (cam_z - f64::from(f32::from(level) * s)).max(50.0);
            let side_cells = f64::from(s) * det.focal_px / z / DEPTH_STEP as f64;
            let whole = region.len() as f64 >= 0.7 * side_cells * side_cells;
            regions.push((level, region, whole));
        }
        // Per whole face: whether the arm stands far above it next to it, whether anything
        // at about its height that is no face touches it (fingers), and the faces next to it.
        let mut far_above = vec![false; regions.len()];
        let mut fingers = vec![false; regions.len()];
        let mut next_to: Vec<Vec<usize>> = vec![Vec::new(); regions.len()];
        for (r, (level, region, whole)) in regions.iter().enumerate() {
            if !whole {
                continue;
            }
            let face_h = f32::from(*level) * s;
            for &i in region {
                let (u, v) = (i % w, i / w);
                for y in v.saturating_sub(1)..(v + 2).min(h) {
                    for x in u.saturating_sub(1)..(u + 2).min(w) {
                        let j = y * w + x;
                        if region_of[j] == r || !in_arm(j) {
                            continue;
                        }
                        let hj = self.height_mm[j];
                        let other = regions.get(region_of[j]).filter(|o| o.2 && o.0 != *level);
                        if other.is_some() && !next_to[r].contains(&region_of[j]) {
                            next_to[r].push(region_of[j]);
                        }
                        if unread[j] || hj >= face_h + 2.0 * s {
                            far_above[r] = true;
                        } else if hj > face_h - 0.5 * s && other.is_none() {
                            fingers[r] = true;
                        }
                    }
                }
            }
        }
        // Kept: the faces with the arm far above, and then the faces next to kept ones.
        let mut kept: Vec<bool> = (0..regions.len())
            .map(|r| far_above[r] && !fingers[r])
            .collect();
        loop {
            let more: Vec<usize> = (0..regions.len())
                .filter(|&r| !kept[r] && !fingers[r] && next_to[r].iter().any(|&o| kept[o]))
                .collect();
            if more.is_empty() {
                break;
            }
            for r in more {
                kept[r] = true;
            }
        }
        let mut keep = vec![false; w * h];
        for (r, (_, region, _)) in regions.iter().enumerate() {
            if kept[r] {
                for &i in region {
                    keep[i] = true;
                }
            }
        }
        keep
    }

    /// World position (x, y, and z as height above the board) of one ROI pixel at full
    /// resolution, from the frame's depth (registered as [`HeightMap::height_px`] does);
    /// `None` where there is no reading.
    pub fn world_px(
        &self,
        det: &Detector,
        depth_raw: &[u16],
        u: usize,
        v: usize,
        shift: Option<[f64; 2]>,
    ) -> Option<[f64; 3]> {
        let j = Self::depth_index(det, u, v, shift);
        let raw = depth_raw.get(j as usize).copied().unwrap_or(0);
        let z = det.lut.mm(raw);
        if z.is_nan() {
            return None;
        }
        let m = &det.to_world.m;
        let at = |k: usize| f64::from(z * (det.px_col[k][u] + det.px_row[k][v])) + m[k][3];
        let pl = &self.plane_px;
        Some([
            at(0),
            at(1),
            at(2) - (pl[0] * u as f64 + pl[1] * v as f64 + pl[2]),
        ])
    }

    /// Height above the board at one ROI pixel at full resolution (NaN: no reading), for a
    /// surface whose registration is `shift` pixels off the board-level affine's (the
    /// parallax at its depth; `None`: none).
    #[inline]
    pub fn height_px(
        &self,
        det: &Detector,
        depth_raw: &[u16],
        u: usize,
        v: usize,
        shift: Option<[f64; 2]>,
    ) -> f32 {
        let j = Self::depth_index(det, u, v, shift);
        let raw = depth_raw.get(j as usize).copied().unwrap_or(0);
        let z = det.lut.mm(raw);
        let pl = &self.plane_px;
        let plane = (pl[0] * u as f64 + pl[1] * v as f64 + pl[2]) as f32;
        z * (det.px_col[2][u] + det.px_row[2][v]) + det.to_world.m[2][3] as f32 - plane
    }

    /// Height at a ROI pixel (NaN when no reading): the grid cell that holds it.
    pub fn height_at(&self, u: usize, v: usize) -> f32 {
        let (i, j) = (u / DEPTH_STEP, v / DEPTH_STEP);
        if i < self.w && j < self.h {
            self.height_mm[j * self.w + i]
        } else {
            f32::NAN
        }
    }
}
