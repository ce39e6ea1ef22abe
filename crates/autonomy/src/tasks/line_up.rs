//! Task 3, line 'em up: the eight colours in a straight line in resistor order, a few
//! millimetres apart. The line runs across the arm's reach, close to the base (86-90 mm) so
//! that every slot is within pointing-down reach: each block is put down square to the line,
//! the fingers closing across it, never in the gaps. When blocks stand in the way of every
//! such line, a farther one (120 mm) has its two end slots out of pointing-down reach: a
//! block put down there with the gripper tilted faces the base (the fingers then close
//! level, across the arm's plane), so the spacing widens there to fit a block turned up to
//! 45 degrees, and those ends are filled first, while their neighbours' places are empty.
//! The line goes where the fewest blocks are in its way; blocks in its way are moved off
//! first, stacks are taken apart from the top.

use super::slots::{Slot, Structure};
use super::{Move, TaskError, TaskLogic};
use crate::scene::{BLOCK_MM, Percept};
use armlab_core::TaskId;
use armlab_vision::BlockColour;
use std::f64::consts::{FRAC_PI_2, PI};

/// Gap between neighbours' faces along the line, mm (the referee allows 10).
pub const GAP_MM: f64 = 3.0;
/// The widest gap to a neighbour put down before that a block newly seen in its slot may
/// leave, mm: the referee allows 10, and both blocks are seen up to a millimetre or so off.
/// A block that landed farther (a loaded arm puts a block down a few millimetres off now
/// and then) is placed again while its neighbours are still easy to reach.
pub const MAX_SEEN_GAP_MM: f64 = 8.0;
/// Distances of the line from the base axis to try, mm: close enough to the base that even
/// the end slots can be reached pointing down (nearer than 85 mm the elbow runs out of
/// bend). A farther line is built too, its end slots put down tilted, when blocks stand in
/// the way of every near one.
pub const LINE_OFFSETS_MM: [f64; 4] = [86.0, 88.0, 90.0, 120.0];
/// Farthest slot from the base axis that is put down pointing down, mm (the approach above
/// it must stay within reach: at 170 mm the tip can still rise 50 mm above a block's
/// centre).
pub const POINT_DOWN_MAX_R_MM: f64 = 170.0;
/// A block whose centre is this close to a slot's is in the line's way (it would be in the
/// fingers' way when the slot's block goes down), mm.
pub const KEEP_CLEAR_MM: f64 = BLOCK_MM * 1.5;

/// Task 3.
#[derive(Debug, Default)]
pub struct LineUp {
    goal: Option<Structure>,
}

/// Yaw a block put down at `(x, y)` ends up with: square to the line (`theta`) when pointing
/// down, facing the base otherwise.
fn slot_yaw(theta: f64, x_mm: f64, y_mm: f64) -> f64 {
    if x_mm.hypot(y_mm) <= POINT_DOWN_MAX_R_MM {
        theta
    } else {
        y_mm.atan2(x_mm)
    }
}

/// How far a block of yaw `yaw` reaches along the line's direction `along`, mm.
fn half_extent_mm(yaw: f64, along: f64) -> f64 {
    let a = yaw - along;
    BLOCK_MM / 2.0 * (a.cos().abs() + a.sin().abs())
}

/// The eight slots of a line whose normal points at angle `theta` from the base, `offset`
/// away, black at the negative end. Built outwards from the middle, each slot as close to
/// the one inside it as the two blocks' yaws allow.
pub fn line_slots(theta: f64, offset: f64) -> Vec<Slot> {
    let (n, t) = ((theta.cos(), theta.sin()), (-theta.sin(), theta.cos()));
    let along = theta + FRAC_PI_2;
    let at = |s: f64| (n.0 * offset + t.0 * s, n.1 * offset + t.1 * s);
    let extent = |s: f64| {
        let (x, y) = at(s);
        half_extent_mm(slot_yaw(theta, x, y), along)
    };
    // Distances along the line of the slots right of the middle, innermost first; the left
    // side mirrors them.
    let mut right: Vec<f64> = Vec::new();
    for _ in 0..4 {
        let (inner_s, inner_e) = match right.last() {
            Some(&s) => (s, extent(s)),
            None => (0.0, -GAP_MM / 2.0),
        };
        // The slot's own extent depends on where it is: a few rounds settle it.
        let mut s = inner_s + inner_e + GAP_MM + BLOCK_MM / 2.0;
        for _ in 0..8 {
            s = inner_s + inner_e + GAP_MM + extent(s);
        }
        right.push(s);
    }
    let along_s: Vec<f64> = right
        .iter()
        .rev()
        .map(|s| -s)
        .chain(right.iter().copied())
        .collect();
    BlockColour::ALL
        .iter()
        .zip(along_s)
        .map(|(&c, s)| {
            let (x, y) = at(s);
            let pointing_down = x.hypot(y) <= POINT_DOWN_MAX_R_MM;
            Slot {
                x_mm: x,
                y_mm: y,
                level: 1,
                color: Some(c),
                yaw_rad: Some(slot_yaw(theta, x, y)),
                yaw_must_match: true,
                pitches_deg: if pointing_down {
                    vec![90, 0]
                } else {
                    vec![75, 70, 80, 65, 60, 85, 55, 50]
                },
                supports: Vec::new(),
            }
        })
        .collect()
}

/// Whether a slot is clear of the base's turning seam (it may not be reached across it).
fn off_the_seam(s: &Slot) -> bool {
    (s.y_mm.atan2(s.x_mm).abs() - PI).abs() > 4f64.to_radians()
}

/// How many blocks seen are in the way of a line.
fn obstruction(p: &Percept, slots: &[Slot]) -> usize {
    p.blocks
        .iter()
        .filter(|b| {
            slots
                .iter()
                .any(|s| b.distance_xy(s.x_mm, s.y_mm) < KEEP_CLEAR_MM)
        })
        .count()
}

/// How many blocks seen lie behind a line, seen from the base: the arm reaches them only
/// over the line's blocks.
fn behind(p: &Percept, slots: &[Slot]) -> usize {
    let points: Vec<(f64, f64)> = slots.iter().map(|s| (s.x_mm, s.y_mm)).collect();
    crate::way::blocks_behind(p, &points)
}

impl TaskLogic for LineUp {
    fn task(&self) -> TaskId {
        TaskId::LineUp
    }

    fn next_move(&mut self, p: &Percept) -> Result<Option<Move>, TaskError> {
        if self.goal.is_none() {
            if p.blocks.is_empty() {
                return Err(TaskError::NoBlocks(
                    ": task 3 needs the eight colours".into(),
                ));
            }
            // Of 24 directions and the offsets, the line with the fewest blocks in its way
            // (the nearer offset on a tie: quicker moves).
            let mut best: Option<(usize, Vec<Slot>)> = None;
            for offset in LINE_OFFSETS_MM {
                for k in 0..24 {
                    let theta = f64::from(k) * PI / 12.0;
                    let slots = line_slots(theta, offset);
                    if !slots.iter().all(off_the_seam) {
                        continue;
                    }
                    // A tilted end slot is far harder than a block to move out of the way.
                    let tilted = slots
                        .iter()
                        .filter(|s| s.x_mm.hypot(s.y_mm) > POINT_DOWN_MAX_R_MM)
                        .count();
                    let n = obstruction(p, &slots) + behind(p, &slots) + 4 * tilted;
                    if best.as_ref().is_none_or(|(bn, _)| n < *bn) {
                        best = Some((n, slots));
                    }
                }
            }
            let slots = best.map(|(_, s)| s).ok_or(TaskError::NoRoomForLine)?;
            let keep_out = slots
                .iter()
                .map(|s| (s.x_mm, s.y_mm, KEEP_CLEAR_MM))
                .collect();
            // The two ends first: their blocks go down with the gripper tilted and the
            // fingers across the line, which needs the neighbours' places still empty.
            let mut slots = slots;
            let pink = slots.remove(7);
            slots.insert(1, pink);
            let mut s = Structure::new(slots, 6.0);
            s.any_order = true;
            s.lead = 2;
            s.keep_out = keep_out;
            // A block that landed a few millimetres towards a neighbour's place would have
            // that neighbour put down on its edge.
            s.min_gap_mm = Some(GAP_MM);
            s.bottom_max_gap_mm = Some(MAX_SEEN_GAP_MM);
            s.spread_along_line = true;
            self.goal = Some(s);
        }
        self.goal.as_mut().map_or(Ok(None), |g| g.next_move(p))
    }

    fn structure(&self) -> Option<&Structure> {
        self.goal.as_ref()
    }

    fn structure_mut(&mut self) -> Option<&mut Structure> {
        self.goal.as_mut()
    }

    fn progress(&self) -> (usize, usize) {
        self.goal.as_ref().map_or((0, 8), Structure::progress)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::SeenBlock;

    /// Distance between two squares' footprints along a direction, mm (a lower bound on
    /// their gap; for neighbours centred on one line, the gap itself).
    fn gap_along(a: &Slot, b: &Slot, along: f64) -> f64 {
        let d = (b.x_mm - a.x_mm).hypot(b.y_mm - a.y_mm);
        d - half_extent_mm(a.yaw_rad.unwrap(), along) - half_extent_mm(b.yaw_rad.unwrap(), along)
    }

    #[test]
    fn the_line_is_laid_where_no_block_lies_behind_it() {
        // Far blocks all round but one side: the line goes on that side, so that none of
        // them is reached over it.
        let blocks: Vec<SeenBlock> = (0..6)
            .map(|k| {
                let a = f64::from(k) * 0.45 + 0.3;
                SeenBlock {
                    color: BlockColour::ALL[k as usize],
                    x_mm: 250.0 * a.cos(),
                    y_mm: 250.0 * a.sin(),
                    top_z_mm: BLOCK_MM,
                    yaw_rad: 0.0,
                    level: 1,
                    confidence: 1.0,
                }
            })
            .collect();
        let p = Percept {
            time_s: 0.0,
            blocks,
        };
        let mut task = LineUp::default();
        task.next_move(&p).unwrap();
        let goal = task.goal.as_ref().unwrap();
        assert_eq!(behind(&p, &goal.slots), 0, "{:?}", goal.slots);
    }

    #[test]
    fn a_line_near_the_base_is_put_down_pointing_down_square_to_itself() {
        for offset in &LINE_OFFSETS_MM[..3] {
            let slots = line_slots(1.1, *offset);
            for s in &slots {
                assert!(s.x_mm.hypot(s.y_mm) <= POINT_DOWN_MAX_R_MM, "{s:?}");
                assert_eq!(s.yaw_rad, Some(1.1));
                assert_eq!(s.pitches_deg[0], 90);
            }
            for w in slots.windows(2) {
                let d = (w[1].x_mm - w[0].x_mm).hypot(w[1].y_mm - w[0].y_mm);
                assert!((d - BLOCK_MM - GAP_MM).abs() < 1e-6, "{d}");
            }
        }
    }

    #[test]
    fn slots_lie_on_a_straight_line_with_small_gaps_and_far_ends_facing_the_base() {
        for theta in [0.0, 0.7, -2.0] {
            let slots = line_slots(theta, 120.0);
            assert_eq!(slots.len(), 8);
            let n = (f64::cos(theta), f64::sin(theta));
            for s in &slots {
                // Every centre on the line.
                assert!(((s.x_mm * n.0 + s.y_mm * n.1) - 120.0).abs() < 1e-9);
            }
            for w in slots.windows(2) {
                let g = gap_along(&w[0], &w[1], theta + FRAC_PI_2);
                assert!(
                    (g - GAP_MM).abs() < 0.05,
                    "gap {g:.2} mm between {:?} and {:?}",
                    w[0].color,
                    w[1].color
                );
            }
            // The ends are beyond pointing-down reach and turned to face the base.
            for s in [&slots[0], &slots[7]] {
                let r = s.x_mm.hypot(s.y_mm);
                assert!(r > POINT_DOWN_MAX_R_MM, "{r}");
                assert!((s.yaw_rad.unwrap() - s.y_mm.atan2(s.x_mm)).abs() < 1e-9);
            }
            for s in &slots[1..7] {
                assert!(s.x_mm.hypot(s.y_mm) <= POINT_DOWN_MAX_R_MM);
                assert_eq!(s.yaw_rad, Some(theta));
            }
            assert_eq!(slots[0].color, Some(BlockColour::Black));
            assert_eq!(slots[7].color, Some(BlockColour::Pink));
        }
    }

    #[test]
    fn a_block_that_landed_with_too_wide_a_gap_to_its_neighbour_is_placed_again() {
        // The line's blocks far out all round, then two of them put down in neighbouring
        // slots, the second a few millimetres too far along the line (within the slot's
        // own tolerance, but leaving a gap the referee would be near failing).
        let far = |k: usize| {
            let a = k as f64 * 0.78 + 0.2;
            (250.0 * a.cos(), 250.0 * a.sin())
        };
        let block = |color: BlockColour, (x_mm, y_mm): (f64, f64), yaw_rad: f64| SeenBlock {
            color,
            x_mm,
            y_mm,
            top_z_mm: BLOCK_MM,
            yaw_rad,
            level: 1,
            confidence: 1.0,
        };
        let start: Vec<SeenBlock> = BlockColour::ALL
            .iter()
            .enumerate()
            .map(|(k, c)| block(*c, far(k), 0.0))
            .collect();
        let look = |blocks: &[SeenBlock]| Percept {
            time_s: 0.0,
            blocks: blocks.to_vec(),
        };
        let with_gap = |extra_mm: f64| {
            let mut task = LineUp::default();
            task.next_move(&look(&start)).unwrap();
            let slots = task.goal.as_ref().unwrap().slots.clone();
            // Two neighbouring slots in the line's middle (pointed down at, square to it).
            let (a, b) = (&slots[3], &slots[4]);
            let along = ((b.x_mm - a.x_mm), (b.y_mm - a.y_mm));
            let n = along.0.hypot(along.1);
            let mut blocks = start.clone();
            let ia = blocks
                .iter()
                .position(|x| Some(x.color) == a.color)
                .unwrap();
            blocks[ia] = block(a.color.unwrap(), (a.x_mm, a.y_mm), a.yaw_rad.unwrap());
            task.next_move(&look(&blocks)).unwrap();
            let ib = blocks
                .iter()
                .position(|x| Some(x.color) == b.color)
                .unwrap();
            let off = (
                b.x_mm + along.0 / n * extra_mm,
                b.y_mm + along.1 / n * extra_mm,
            );
            blocks[ib] = block(b.color.unwrap(), off, b.yaw_rad.unwrap());
            let mv = task.next_move(&look(&blocks)).unwrap().unwrap();
            (mv, b.color.unwrap())
        };
        // 2.5 mm too far: a 5.5 mm gap, fine; the task goes on with another block.
        let (mv, b) = with_gap(2.5);
        assert_ne!(mv.pick.color, b, "{}", mv.purpose);
        // 5.5 mm too far: an 8.5 mm gap, put right.
        let (mv, b) = with_gap(5.5);
        assert_eq!(mv.pick.color, b, "{}", mv.purpose);
    }
}
