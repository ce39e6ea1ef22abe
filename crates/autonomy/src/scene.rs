//! What the arm believes is on the board: the blocks the detector saw, grouped into stacks,
//! and where there is free room to put a block down. Built only from detections; the
//! simulator's ground truth never comes here.

use armlab_vision::{BlockColour, Detection};
use serde::Serialize;

/// Block edge, mm.
pub const BLOCK_MM: f64 = 38.0;

/// A block as the detector saw it (the top face's centre, its yaw, its level).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SeenBlock {
    /// Colour.
    pub color: BlockColour,
    /// Centre x, mm.
    pub x_mm: f64,
    /// Centre y, mm.
    pub y_mm: f64,
    /// Height of the top face above the board, mm.
    pub top_z_mm: f64,
    /// Yaw, radians in (-pi/4, pi/4].
    pub yaw_rad: f64,
    /// Stack level, 1 = on the board.
    pub level: u8,
    /// Detector's confidence, 0-1.
    pub confidence: f64,
}

impl SeenBlock {
    /// Height of the block's centre, mm.
    pub fn centre_z_mm(&self) -> f64 {
        self.top_z_mm - BLOCK_MM / 2.0
    }

    /// Horizontal distance to a point, mm.
    pub fn distance_xy(&self, x_mm: f64, y_mm: f64) -> f64 {
        (self.x_mm - x_mm).hypot(self.y_mm - y_mm)
    }

    /// For tests: a block seen exactly, centred at (x, y) on stack level `level`.
    #[cfg(test)]
    pub(crate) fn exact(color: BlockColour, x_mm: f64, y_mm: f64, level: u8, yaw_rad: f64) -> Self {
        SeenBlock {
            color,
            x_mm,
            y_mm,
            top_z_mm: BLOCK_MM * f64::from(level),
            yaw_rad,
            level,
            confidence: 1.0,
        }
    }
}

impl From<&Detection> for SeenBlock {
    fn from(d: &Detection) -> Self {
        SeenBlock {
            color: d.color,
            x_mm: d.world_mm[0],
            y_mm: d.world_mm[1],
            top_z_mm: d.world_mm[2],
            yaw_rad: d.yaw_rad,
            level: d.level.max(1),
            confidence: d.confidence,
        }
    }
}

/// One look at the board.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Percept {
    /// Clock time of the frame, seconds.
    pub time_s: f64,
    /// Every block seen (the top block of each stack, and any visible part of others).
    pub blocks: Vec<SeenBlock>,
}

impl Percept {
    /// A percept from detections.
    pub fn from_detections(time_s: f64, detections: &[Detection]) -> Self {
        Percept {
            time_s,
            blocks: detections.iter().map(SeenBlock::from).collect(),
        }
    }

    /// The top blocks of the stacks: of blocks within half a block of each other, the
    /// highest.
    pub fn tops(&self) -> Vec<SeenBlock> {
        let mut tops: Vec<SeenBlock> = Vec::new();
        let mut sorted = self.blocks.clone();
        sorted.sort_by(|a, b| b.top_z_mm.total_cmp(&a.top_z_mm));
        for b in sorted {
            if !tops
                .iter()
                .any(|t| t.distance_xy(b.x_mm, b.y_mm) < BLOCK_MM * 0.5)
            {
                tops.push(b);
            }
        }
        tops
    }

    /// The block of a colour seen most confidently, if any.
    pub fn find(&self, color: BlockColour) -> Option<SeenBlock> {
        self.blocks
            .iter()
            .filter(|b| b.color == color)
            .max_by(|a, b| a.top_z_mm.total_cmp(&b.top_z_mm))
            .copied()
    }

    /// The highest top face near a point (the support a block put there would stand on), or
    /// 0 for the bare board.
    pub fn support_height_mm(&self, x_mm: f64, y_mm: f64) -> f64 {
        self.blocks
            .iter()
            .filter(|b| b.distance_xy(x_mm, y_mm) < BLOCK_MM * 0.75)
            .map(|b| b.top_z_mm)
            .fold(0.0, f64::max)
    }

    /// Height of the tallest stack, mm (0 for an empty board).
    pub fn tallest_mm(&self) -> f64 {
        self.blocks.iter().map(|b| b.top_z_mm).fold(0.0, f64::max)
    }

    /// Whether a block of `clearance_mm` footprint radius around a point would touch any
    /// block seen (or any of `reserved` points).
    pub fn is_free(
        &self,
        x_mm: f64,
        y_mm: f64,
        clearance_mm: f64,
        reserved: &[(f64, f64)],
    ) -> bool {
        self.blocks
            .iter()
            .all(|b| b.distance_xy(x_mm, y_mm) >= clearance_mm)
            && reserved
                .iter()
                .all(|&(rx, ry)| (rx - x_mm).hypot(ry - y_mm) >= clearance_mm)
    }
}

/// Finds a free spot on the board: the nearest to `near` of a ring of candidates inside the
/// radius band, at least `clearance_mm` from every block seen and every reserved point.
pub fn free_spot(
    percept: &Percept,
    near: (f64, f64),
    radius_mm: (f64, f64),
    clearance_mm: f64,
    reserved: &[(f64, f64)],
    avoid: impl Fn(f64, f64) -> bool,
) -> Option<(f64, f64)> {
    free_spots(percept, near, radius_mm, clearance_mm, reserved, avoid)
        .into_iter()
        .next()
}

/// Every free spot of [`free_spot`]'s ring of candidates, nearest to `near` first.
pub fn free_spots(
    percept: &Percept,
    near: (f64, f64),
    radius_mm: (f64, f64),
    clearance_mm: f64,
    reserved: &[(f64, f64)],
    avoid: impl Fn(f64, f64) -> bool,
) -> Vec<(f64, f64)> {
    let mut found: Vec<((f64, f64), f64)> = Vec::new();
    let mut r = radius_mm.0;
    while r <= radius_mm.1 + 1e-9 {
        let n = ((2.0 * std::f64::consts::PI * r) / 20.0).ceil().max(8.0) as usize;
        for k in 0..n {
            let a = 2.0 * std::f64::consts::PI * k as f64 / n as f64;
            let (x, y) = (r * a.cos(), r * a.sin());
            // The base turns from -180 deg to just short of +180 deg: keep clear of the seam.
            let seam = (y.atan2(x).abs() - std::f64::consts::PI).abs() < 2f64.to_radians();
            if seam || avoid(x, y) || !percept.is_free(x, y, clearance_mm, reserved) {
                continue;
            }
            found.push(((x, y), (x - near.0).hypot(y - near.1)));
        }
        r += 15.0;
    }
    // Stable: of equally near spots the first found (the innermost ring) comes first.
    found.sort_by(|a, b| a.1.total_cmp(&b.1));
    found.into_iter().map(|(p, _)| p).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn b(color: BlockColour, x: f64, y: f64, level: u8) -> SeenBlock {
        SeenBlock::exact(color, x, y, level, 0.0)
    }

    #[test]
    fn tops_support_and_free_spots() {
        let p = Percept {
            time_s: 0.0,
            blocks: vec![
                b(BlockColour::Red, 150.0, 0.0, 1),
                b(BlockColour::Blue, 151.0, 1.0, 2),
                b(BlockColour::Green, -120.0, 60.0, 1),
            ],
        };
        let tops = p.tops();
        assert_eq!(tops.len(), 2);
        assert!(tops.iter().any(|t| t.color == BlockColour::Blue));
        assert!((p.support_height_mm(150.0, 0.0) - 76.0).abs() < 1e-9);
        assert_eq!(p.support_height_mm(0.0, -150.0), 0.0);
        assert!((p.tallest_mm() - 76.0).abs() < 1e-9);
        let spot = free_spot(&p, (150.0, 0.0), (100.0, 200.0), 60.0, &[], |_, _| false).unwrap();
        assert!(p.is_free(spot.0, spot.1, 60.0, &[]));
        assert!((spot.0 - 150.0).hypot(spot.1) < 120.0, "{spot:?}");
    }
}
