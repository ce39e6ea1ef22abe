//! The common engine of the five tasks: a goal is a list of slots (a position, a level, a
//! colour or any colour) filled in order, each standing on the slots below it. Every look at
//! the board updates which slots are filled; the next move fills the first empty slot, after
//! clearing wrong blocks out of the way and unstacking when the block needed is hidden.

use super::{Move, PlaceTarget, TaskError, park_spot};
use crate::scene::{BLOCK_MM, Percept, SeenBlock};
use armlab_vision::BlockColour;

/// At most this many other blocks are offered for a slot when the first cannot be picked
/// (each costs a whole plan that fails).
pub const MAX_ALTERNATIVES: usize = 8;

/// A slot moves at most this far off its place to keep its gap to a neighbour, mm (the
/// referee allows 10 mm off the middle of the blocks below).
pub const MAX_GAP_SHIFT_MM: f64 = 4.0;

/// A slot centred this near the base axis stands beside the arm, mm: at the look pose the
/// arm hides part of its block from the camera.
pub const BESIDE_BASE_MM: f64 = 100.0;

/// One place of the goal structure.
#[derive(Debug, Clone, PartialEq)]
pub struct Slot {
    /// Nominal centre x, mm.
    pub x_mm: f64,
    /// Nominal centre y, mm.
    pub y_mm: f64,
    /// Level, 1 = on the board.
    pub level: u8,
    /// The colour it needs, or any.
    pub color: Option<BlockColour>,
    /// Wanted face yaw, radians.
    pub yaw_rad: Option<f64>,
    /// The yaw is needed, not merely preferred (see [`PlaceTarget::yaw_must_match`]).
    pub yaw_must_match: bool,
    /// Pitches to try first when putting a block here.
    pub pitches_deg: Vec<i32>,
    /// Slots this one stands on (its target is the middle of where they really are).
    pub supports: Vec<usize>,
}

/// Below this detector confidence a block's seen centre may be off by a few millimetres
/// (a face of a row of touching blocks, split by colour).
const UNSURE_CONFIDENCE: f64 = 0.5;
/// The least room beyond a block's width left between two blocks with an empty slot between
/// them, mm (see [`Structure::leaves_room`]).
const MIN_ROOM_SLACK_MM: f64 = 1.0;
/// How far from where it stood a block seen that unsurely still counts as not moved, mm.
const UNSURE_DRIFT_MM: f64 = 12.0;
/// A block left where it stood (see [`Structure::leave_where_it_is`]) seen this near its
/// place again is the same block, mm: a look sees a block a few millimetres off, less so
/// one standing alone.
const LEFT_SEEN_AGAIN_MM: f64 = 10.0;

/// In a column (each level on one block), how far off the block below a block is aimed at
/// most to bring it back over the column's bottom block, mm: a sixth of a block's side, so
/// that the block below still carries it squarely. Aimed at the block below alone, each
/// level's error (a few millimetres on a real arm) would add to the last, and a tall stack
/// is judged against its bottom block.
const COLUMN_LEAN_MM: f64 = 6.0;

/// State of a slot.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Filled {
    /// Where the block in it was last seen, mm.
    x_mm: f64,
    y_mm: f64,
    color: BlockColour,
    /// With [`Structure::spread_along_line`], where the slot's block was to go when it was
    /// first seen there (its neighbours' later looks, each a little off, do not move it).
    target: Option<(f64, f64)>,
}

/// Which blocks a structure keeps for its high levels: a tall wall stands beside the arm's
/// plane when it reaches for a block near the wall's own direction, and the forearm, low
/// for the tilted pick a high place needs, cannot pass it. Blocks well round from the wall
/// are kept for the levels from `from_level` up; the lower levels take the others first.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HighLevelReserve {
    /// The first level that takes the kept blocks.
    pub from_level: u8,
    /// The wall's direction from the base, rad.
    pub azimuth_rad: f64,
    /// How far round from it a kept block stands at least, rad.
    pub min_apart_rad: f64,
}

impl HighLevelReserve {
    /// Whether block `b` stands far enough round from the wall to be kept.
    pub fn keeps(&self, b: &SeenBlock) -> bool {
        let apart = armlab_kinematics::ik::wrap_angle(b.y_mm.atan2(b.x_mm) - self.azimuth_rad);
        apart.abs() >= self.min_apart_rad
    }

    /// Whether block `b` suits slot level `level`: a kept block a high one, another a low one.
    pub fn suits(&self, b: &SeenBlock, level: u8) -> bool {
        self.keeps(b) == (level >= self.from_level)
    }
}

/// The goal structure and what is known of it.
#[derive(Debug, Clone, PartialEq)]
pub struct Structure {
    /// Slots in build order.
    pub slots: Vec<Slot>,
    filled: Vec<Option<Filled>>,
    /// How close a block must be to a slot to count as in it, mm.
    pub tol_mm: f64,
    /// How close a block must be to a slot on the board to count as in it, mm, if closer
    /// than `tol_mm` (a pyramid's bottom row: two neighbours off the other way each by a
    /// few millimetres open a gap wider than allowed).
    pub bottom_tol_mm: Option<f64>,
    /// Points that must stay clear of parked blocks (besides the slots): (x, y, radius) mm.
    pub keep_out: Vec<(f64, f64, f64)>,
    /// Stacks (a block on a block) this near a keep-out point are in the way as well, mm (0:
    /// only within the point's own radius): the hand's palm, 43 mm either side of the
    /// tool, passes over a single block beside a slot but not over a stack.
    pub stacks_keep_out_mm: f64,
    /// A filled slot where nothing at all is seen stays filled (otherwise only beside the
    /// base): for a structure whose blocks hide one another.
    pub keep_unseen: bool,
    /// The slots lie on a line: one between filled slots goes where their blocks' errors,
    /// spread along the line, put it (a line's end block that landed 5 mm in would
    /// otherwise leave the last slot before it 5 mm short).
    pub spread_along_line: bool,
    /// Slots may be filled in any order (a line); otherwise strictly in order (stacks).
    pub any_order: bool,
    /// With `any_order`, the first this many slots are filled before the others (in any
    /// order among themselves): slots that can only be reached while their neighbours are
    /// still empty.
    pub lead: usize,
    /// Gap to keep to a neighbour on the same level put down before, mm (None: the slots'
    /// own places; with `any_order`, to any filled neighbour). A wall's blocks land a millimetre or two off; the next one, put down at
    /// its nominal place, would be lowered onto its neighbour's side.
    pub min_gap_mm: Option<f64>,
    /// How far an upper level's slot moves off its place at most, away from a neighbour on
    /// its level put down before it too close, mm ([`MAX_GAP_SHIFT_MM`] unless set).
    pub upper_max_shift_mm: f64,
    /// The widest gap allowed between neighbours on the board, mm, if bounded (a pyramid's
    /// bottom row: 5 mm). A bottom-row slot then also moves towards a neighbour put down
    /// before it that landed too far (up to [`MAX_GAP_SHIFT_MM`]), and a block newly seen
    /// in it counts only within this gap of that neighbour: each block's few millimetres
    /// off would otherwise add up to a gap too wide between two of them.
    pub bottom_max_gap_mm: Option<f64>,
    /// Blocks kept for the high levels, if the structure's high levels can only be reached
    /// from some places (see [`HighLevelReserve`]).
    pub reserve: Option<HighLevelReserve>,
    /// Other blocks that would do for the last move's slot as well, best first (see
    /// [`super::TaskLogic::alternatives`]).
    alternatives: Vec<Move>,
    /// Blocks in the way, off every slot's footprint, that the arm found no way to move:
    /// left where they stand (the ways planned go round them), as last seen.
    left_in_place: Vec<SeenBlock>,
}

impl Structure {
    /// A structure of `slots`, none filled yet.
    pub fn new(slots: Vec<Slot>, tol_mm: f64) -> Self {
        let n = slots.len();
        Structure {
            slots,
            filled: vec![None; n],
            tol_mm,
            bottom_tol_mm: None,
            keep_out: Vec::new(),
            stacks_keep_out_mm: 0.0,
            keep_unseen: false,
            spread_along_line: false,
            any_order: false,
            lead: 0,
            min_gap_mm: None,
            upper_max_shift_mm: MAX_GAP_SHIFT_MM,
            bottom_max_gap_mm: None,
            reserve: None,
            alternatives: Vec::new(),
            left_in_place: Vec::new(),
        }
    }

    /// Slots filled, slots in all.
    pub fn progress(&self) -> (usize, usize) {
        (
            self.filled.iter().filter(|f| f.is_some()).count(),
            self.slots.len(),
        )
    }

    /// Where a block for slot `i` goes: the middle of its supports as they really are, or
    /// its nominal place; with [`Structure::min_gap_mm`], moved off a neighbour put down
    /// before it that landed too close.
    pub fn target_xy(&self, i: usize) -> (f64, f64) {
        if self.spread_along_line {
            if let Some(t) = self.filled[i].and_then(|f| f.target) {
                return t;
            }
            if let Some(p) = self.spread(i) {
                return p;
            }
        }
        let (mut x, mut y) = self.support_middle(i);
        let Some(gap) = self.min_gap_mm else {
            return (x, y);
        };
        let level = self.slots[i].level;
        let want = BLOCK_MM + gap;
        // The neighbours put down before that landed too close (or, in a bottom row with
        // its gaps bounded, too far): earlier in build order, or in a structure filled in
        // any order, any filled one.
        let pull = level == 1 && self.bottom_max_gap_mm.is_some();
        let misspaced: Vec<Filled> = self
            .row_neighbours_before(i)
            .filter_map(|j| self.filled[j].map(|f| (j, f)))
            .filter(|&(j, f)| {
                (x - f.x_mm).hypot(y - f.y_mm) < want || (pull && self.adjacent(i, j, want))
            })
            .map(|(_, f)| f)
            .collect();
        if self.any_order && misspaced.len() >= 2 {
            // Between two (a line's slot whose both neighbours are down): their middle.
            let (a, b) = (misspaced[0], misspaced[1]);
            let (mx, my) = ((a.x_mm + b.x_mm) / 2.0, (a.y_mm + b.y_mm) / 2.0);
            let d = (mx - x).hypot(my - y);
            let k = if d > MAX_GAP_SHIFT_MM {
                MAX_GAP_SHIFT_MM / d
            } else {
                1.0
            };
            return (x + (mx - x) * k, y + (my - y) * k);
        }
        let max_shift = if level > 1 {
            self.upper_max_shift_mm
        } else {
            MAX_GAP_SHIFT_MM
        };
        for f in misspaced {
            let d = (x - f.x_mm).hypot(y - f.y_mm);
            if d > 1e-6 {
                // Negative: towards a neighbour too far.
                let shift = (want - d).clamp(-MAX_GAP_SHIFT_MM, max_shift);
                x += (x - f.x_mm) / d * shift;
                y += (y - f.y_mm) / d * shift;
            }
        }
        (x, y)
    }

    /// With [`Structure::spread_along_line`], where slot `i` goes between the nearest filled
    /// slots on either side of it along the line: its nominal place moved by what their
    /// blocks are off theirs, in proportion to where it lies between them. `None` without
    /// a filled slot on both sides.
    fn spread(&self, i: usize) -> Option<(f64, f64)> {
        let first = self.slots.first()?;
        let last = self.slots.iter().max_by(|a, b| {
            let d = |s: &Slot| (s.x_mm - first.x_mm).hypot(s.y_mm - first.y_mm);
            d(a).total_cmp(&d(b))
        })?;
        let (ux, uy) = (last.x_mm - first.x_mm, last.y_mm - first.y_mm);
        let along = |k: usize| self.slots[k].x_mm * ux + self.slots[k].y_mm * uy;
        let at = along(i);
        let side = |below: bool| {
            (0..self.slots.len())
                .filter(|&k| k != i && (along(k) < at) == below)
                .filter_map(|k| self.filled[k].map(|f| (k, f)))
                .min_by(|a, b| (along(a.0) - at).abs().total_cmp(&(along(b.0) - at).abs()))
        };
        let ((lo, fl), (hi, fh)) = (side(true)?, side(false)?);
        let k = (at - along(lo)) / (along(hi) - along(lo));
        let off = |f: Filled, s: &Slot| (f.x_mm - s.x_mm, f.y_mm - s.y_mm);
        let (a, b) = (off(fl, &self.slots[lo]), off(fh, &self.slots[hi]));
        let s = &self.slots[i];
        Some((
            s.x_mm + a.0 + (b.0 - a.0) * k,
            s.y_mm + a.1 + (b.1 - a.1) * k,
        ))
    }

    /// The slots on slot `i`'s level put down before it: earlier in build order, or in a
    /// structure filled in any order, any other.
    fn row_neighbours_before(&self, i: usize) -> impl Iterator<Item = usize> + '_ {
        let before = if self.any_order { self.slots.len() } else { i };
        let level = self.slots[i].level;
        (0..before).filter(move |&j| j != i && self.slots[j].level == level)
    }

    /// Whether slots `i` and `j` are neighbours: their places `spacing_mm` apart, or less.
    fn adjacent(&self, i: usize, j: usize, spacing_mm: f64) -> bool {
        let (a, b) = (&self.slots[i], &self.slots[j]);
        (a.x_mm - b.x_mm).hypot(a.y_mm - b.y_mm) < spacing_mm + 1.0
    }

    /// Whether block `b` in bottom-row slot `i` keeps within the widest gap allowed of the
    /// neighbours put down before it (see [`Structure::bottom_max_gap_mm`]).
    fn within_gaps(&self, i: usize, b: &SeenBlock) -> bool {
        let Some(max_gap) = self.bottom_max_gap_mm else {
            return true;
        };
        if self.slots[i].level != 1 {
            return true;
        }
        let spacing = BLOCK_MM + self.min_gap_mm.unwrap_or(0.0);
        self.row_neighbours_before(i)
            .filter(|&j| self.adjacent(i, j, spacing))
            .filter_map(|j| self.filled[j])
            .all(|f| b.distance_xy(f.x_mm, f.y_mm) - BLOCK_MM <= max_gap)
    }

    /// Whether block `b` in bottom-row slot `i` of a structure filled in any order leaves room
    /// for a block in each empty neighbouring slot whose other neighbour is down already (a
    /// line's last slots): a block and [`MIN_ROOM_SLACK_MM`] between the two. Each block lands
    /// a millimetre or two off, and along a line the errors add up where they meet: the
    /// last block would find no room between its neighbours. The neighbour is taken where
    /// look `p` shows it (a block of its colour near where it was known to stand), else
    /// where it was known to stand: its slot's record may not have caught up with this look.
    fn leaves_room(&self, i: usize, b: &SeenBlock, p: &Percept) -> bool {
        let Some(gap) = self.min_gap_mm else {
            return true;
        };
        if !self.any_order || self.slots[i].level != 1 {
            return true;
        }
        let spacing = BLOCK_MM + gap;
        let level = self.slots[i].level;
        let on_level = |j: usize| j != i && self.slots[j].level == level;
        (0..self.slots.len())
            .filter(|&j| on_level(j) && self.filled[j].is_none() && self.adjacent(i, j, spacing))
            .all(|j| {
                (0..self.slots.len())
                    .filter(|&k| on_level(k) && k != j && self.adjacent(j, k, spacing))
                    .filter_map(|k| self.filled[k])
                    .map(|f| {
                        p.blocks
                            .iter()
                            .filter(|o| {
                                o.color == f.color
                                    && o.level == level
                                    && o.distance_xy(f.x_mm, f.y_mm) < BLOCK_MM / 2.0
                            })
                            .map(|o| (o.x_mm, o.y_mm))
                            .min_by(|x, y| {
                                let d = |q: &(f64, f64)| (q.0 - f.x_mm).hypot(q.1 - f.y_mm);
                                d(x).total_cmp(&d(y))
                            })
                            .unwrap_or((f.x_mm, f.y_mm))
                    })
                    .all(|(x, y)| b.distance_xy(x, y) >= 2.0 * BLOCK_MM + MIN_ROOM_SLACK_MM)
            })
    }

    /// How close a block must be to a slot on `level` to count as in it, mm.
    fn tol_for(&self, level: u8) -> f64 {
        match self.bottom_tol_mm {
            Some(t) if level == 1 => t.min(self.tol_mm),
            _ => self.tol_mm,
        }
    }

    fn support_middle(&self, i: usize) -> (f64, f64) {
        let s = &self.slots[i];
        let known: Vec<(f64, f64)> = s
            .supports
            .iter()
            .filter_map(|&k| self.filled.get(k).copied().flatten())
            .map(|f| (f.x_mm, f.y_mm))
            .collect();
        if known.is_empty() || known.len() != s.supports.len() {
            return (s.x_mm, s.y_mm);
        }
        let n = known.len() as f64;
        let middle = (
            known.iter().map(|p| p.0).sum::<f64>() / n,
            known.iter().map(|p| p.1).sum::<f64>() / n,
        );
        match self.column_bottom(i) {
            Some(bottom) => lean_towards(middle, bottom, COLUMN_LEAN_MM),
            None => middle,
        }
    }

    /// Where the bottom block of slot `i`'s column was seen, when slot `i` stands on one
    /// block, that on one block, and so on down to a filled bottom slot.
    fn column_bottom(&self, i: usize) -> Option<(f64, f64)> {
        let mut k = i;
        for _ in 0..self.slots.len() {
            match self.slots[k].supports.as_slice() {
                // Slot `i` itself on the board is no column's upper level.
                [] if k == i => return None,
                [] => return self.filled[k].map(|f| (f.x_mm, f.y_mm)),
                [below] => k = *below,
                _ => return None,
            }
        }
        None
    }

    fn fits(&self, i: usize, b: &SeenBlock) -> bool {
        let (x, y) = self.target_xy(i);
        b.level == self.slots[i].level
            && b.distance_xy(x, y) <= self.tol_for(self.slots[i].level)
            && self.slots[i].color.is_none_or(|c| c == b.color)
    }

    /// Whether a block seen is the block of a rightly filled slot (`ok`): it fits it, or it
    /// stands on that slot's level near it, seen off its place only because the blocks put
    /// on it hide part of its top (a slot whose block really moved off is not filled).
    fn is_part(&self, b: &SeenBlock, ok: &[bool]) -> bool {
        (0..self.slots.len()).any(|i| {
            ok[i]
                && (self.fits(i, b) || {
                    let (x, y) = self.target_xy(i);
                    b.level == self.slots[i].level && b.distance_xy(x, y) < BLOCK_MM * 0.75
                })
        })
    }

    /// Whether slot `i` carries a block of a slot above it, by what `filled` knew.
    fn covered(&self, i: usize, filled: &[Option<Filled>]) -> bool {
        self.slots
            .iter()
            .zip(filled)
            .any(|(s, f)| f.is_some() && s.supports.contains(&i))
    }

    /// Whether a block seen is at or over any slot's footprint (part of, or in the way of,
    /// the structure).
    fn in_footprint(&self, b: &SeenBlock) -> bool {
        (0..self.slots.len()).any(|i| {
            let (x, y) = self.target_xy(i);
            b.distance_xy(x, y) < BLOCK_MM * 0.9
        })
    }

    /// Updates the filled slots from a look at the board.
    pub fn observe(&mut self, p: &Percept) {
        let before = self.filled.clone();
        for i in 0..self.slots.len() {
            let (x, y) = self.target_xy(i);
            let seen: Vec<&SeenBlock> = p
                .blocks
                .iter()
                .filter(|b| b.distance_xy(x, y) < BLOCK_MM * 0.75)
                .collect();
            let level = self.slots[i].level;
            // The nearest at the slot's level: a half-covered block below may be reported
            // at this level too, split from the face of the block on it.
            let nearest = seen
                .iter()
                .filter(|b| b.level == level)
                .min_by(|a, b| a.distance_xy(x, y).total_cmp(&b.distance_xy(x, y)));
            if let Some(b) = nearest {
                let target = self.spread_along_line.then(|| {
                    self.filled[i]
                        .and_then(|f| f.target)
                        .unwrap_or_else(|| self.target_xy(i))
                });
                let fits = self.fits(i, b);
                // In a row of touching blocks the colours split one top face, and a block is
                // seen with a low confidence a few millimetres off where it stands: seen that
                // near where it stood before, it is the same block, not moved (else a block
                // rightly put down is taken out again, and the levels on it with it). So is
                // a block with blocks on it, however surely seen, and it keeps where it was
                // known to stand even where the look fits its slot: it cannot have gone far
                // without them, and the look sees only the part of its top they leave
                // uncovered (of a block of its own colour on it, the camera cannot tell
                // where one ends), centred up to ten millimetres off. Its slot's record must
                // not follow that: the slots above and beside it are placed from it.
                let unmoved = before.get(i).copied().flatten().filter(|f| {
                    let covered = self.covered(i, &before)
                        || p.blocks
                            .iter()
                            .any(|o| o.level > level && o.distance_xy(f.x_mm, f.y_mm) < BLOCK_MM);
                    f.color == b.color
                        && (covered || (!fits && b.confidence < UNSURE_CONFIDENCE))
                        && b.distance_xy(f.x_mm, f.y_mm) < UNSURE_DRIFT_MM
                });
                // A block newly in a bottom-row slot must keep its gaps too (checked only
                // then: a neighbour seen a millimetre further later does not take it out).
                let fits = fits
                    && (before[i].is_some()
                        || (self.within_gaps(i, b) && self.leaves_room(i, b, p)));
                self.filled[i] = unmoved.or_else(|| {
                    fits.then_some(Filled {
                        x_mm: b.x_mm,
                        y_mm: b.y_mm,
                        color: b.color,
                        target,
                    })
                });
            } else if seen.is_empty() && (self.keep_unseen || x.hypot(y) < BESIDE_BASE_MM) {
                // Nothing at all where a block stood: beside the base the arm standing at the
                // look pose hides part of it from the camera, which then does not report it
                // (see the detector's faces beside the arm); in a crowded structure the
                // blocks on it hide it, or their shade its colour. It keeps what was known
                // (a block put down on it that finds nothing there lands low, is seen there
                // and corrects it).
            } else if seen.iter().all(|b| b.level < level) {
                // Nothing as high as the slot: it is empty (whatever was there fell).
                self.filled[i] = None;
            }
            // Otherwise a higher block hides it: it keeps what was known.
        }
        // A block seen in its slot stands on its supports, even where the block above hides
        // them from the camera (half covered, a wall's block may not show at all): they keep
        // what was known. Higher slots come later in build order.
        for j in (0..self.slots.len()).rev() {
            if self.filled[j].is_some() {
                for &k in &self.slots[j].supports {
                    if self.filled[k].is_none() {
                        self.filled[k] = before[k];
                    }
                }
            }
        }
    }

    /// Whether a block there would be in the structure's way (unless it is part of it): on
    /// a slot's footprint or in a kept-out area.
    pub fn in_way(&self, b: &SeenBlock) -> bool {
        self.in_footprint(b)
            || self.keep_out.iter().any(|&(x, y, r)| {
                let d = b.distance_xy(x, y);
                d < r || (b.level >= 2 && d < self.stacks_keep_out_mm)
            })
    }

    /// Leaves block `b`, which the arm found no way to move out of the way, where it stands:
    /// whether the structure can do without moving it (it stands in a kept-out area, not
    /// on a slot's footprint, and was not left before). It is then no longer asked to move.
    pub fn leave_where_it_is(&mut self, b: &SeenBlock) -> bool {
        if self.in_footprint(b) || !self.in_way(b) || self.is_left_in_place(b) {
            return false;
        }
        self.left_in_place.push(*b);
        true
    }

    /// Whether `b` is a block left where it stood (seen again at its level, within
    /// [`LEFT_SEEN_AGAIN_MM`] of where it was).
    fn is_left_in_place(&self, b: &SeenBlock) -> bool {
        self.left_in_place.iter().any(|l| {
            l.color == b.color
                && l.level == b.level
                && l.distance_xy(b.x_mm, b.y_mm) < LEFT_SEEN_AGAIN_MM
        })
    }

    fn wrong_here(&self, p: &Percept, filled_ok: &[bool]) -> Vec<SeenBlock> {
        // A block at a slot's footprint that is not that slot's rightful block, or a block in a
        // kept-out area, is in the way: the highest such first, then the nearest the base
        // (which may stand in the way to those behind it).
        let mut wrong: Vec<SeenBlock> = p
            .tops()
            .into_iter()
            .filter(|b| {
                let in_slot = self.is_part(b, filled_ok);
                self.in_way(b) && !in_slot && !self.is_left_in_place(b)
            })
            .collect();
        wrong.sort_by(|a, b| {
            b.level
                .cmp(&a.level)
                .then(a.x_mm.hypot(a.y_mm).total_cmp(&b.x_mm.hypot(b.y_mm)))
        });
        wrong
    }

    fn slot_points(&self) -> Vec<(f64, f64)> {
        (0..self.slots.len()).map(|i| self.target_xy(i)).collect()
    }

    /// Whether a block put down at a point would be in the structure's way.
    pub fn reserved(&self, x_mm: f64, y_mm: f64) -> bool {
        (self.keep_out_fn())(x_mm, y_mm)
    }

    fn keep_out_fn(&self) -> impl Fn(f64, f64) -> bool + '_ {
        move |x, y| {
            self.keep_out
                .iter()
                .any(|&(kx, ky, r)| (kx - x).hypot(ky - y) < r + BLOCK_MM)
                || (0..self.slots.len()).any(|i| {
                    let (sx, sy) = self.target_xy(i);
                    (sx - x).hypot(sy - y) < BLOCK_MM * 1.9
                })
        }
    }

    /// A move that parks block `b` out of the way.
    fn park(&self, p: &Percept, b: SeenBlock, why: &str) -> Result<Move, TaskError> {
        let (x, y) = park_spot(
            p,
            b.color,
            (b.x_mm, b.y_mm),
            &self.slot_points(),
            self.keep_out_fn(),
        )?;
        Ok(Move {
            pick: b,
            place: PlaceTarget {
                x_mm: x,
                y_mm: y,
                support_z_mm: 0.0,
                yaw_rad: None,
                yaw_must_match: false,
                pitches_deg: vec![90, 0],
            },
            purpose: format!("{} {:?} out of the way", why, b.color).to_lowercase(),
        })
    }

    /// The move that puts block `b` in slot `target`, on what really stands under it.
    fn to_slot(&self, p: &Percept, target: usize, b: SeenBlock, how: &str) -> Move {
        let slot = &self.slots[target];
        let (tx, ty) = self.target_xy(target);
        let support_z = f64::from(slot.level - 1) * BLOCK_MM;
        let support_z = if slot.level > 1 {
            // Stand on what is really there.
            p.blocks
                .iter()
                .filter(|b| b.distance_xy(tx, ty) < BLOCK_MM * 0.75 && b.level == slot.level - 1)
                .map(|b| b.top_z_mm)
                .fold(support_z, |acc, z| {
                    if (z - support_z).abs() < 15.0 { z } else { acc }
                })
        } else {
            0.0
        };
        Move {
            pick: b,
            place: PlaceTarget {
                x_mm: tx,
                y_mm: ty,
                support_z_mm: support_z,
                yaw_rad: slot.yaw_rad,
                yaw_must_match: slot.yaw_must_match,
                pitches_deg: slot.pitches_deg.clone(),
            },
            purpose: format!(
                "{:?} {how} slot {} (level {})",
                b.color,
                target + 1,
                slot.level
            )
            .to_lowercase(),
        }
    }

    /// The empty slot that block `b`, in the way where it stands, is meant for and stands
    /// next to (put down there a little off, or nudged): it moves straight in, not aside
    /// first and back again. Its supports must stand (`ok`).
    fn own_slot_near(&self, b: &SeenBlock, ok: &[bool]) -> Option<usize> {
        (0..self.slots.len()).find(|&i| {
            let (x, y) = self.target_xy(i);
            let slot = &self.slots[i];
            !ok[i]
                && slot.color == Some(b.color)
                && slot.level == b.level
                && slot.supports.iter().all(|&k| ok[k])
                && b.distance_xy(x, y) < BLOCK_MM * 0.75
        })
    }

    /// The colours its slots ask for, in slot order.
    pub fn colors(&self) -> impl Iterator<Item = BlockColour> + '_ {
        self.slots.iter().filter_map(|s| s.color)
    }

    /// Other blocks that would do for the last move's slot as well, best first.
    pub fn alternatives(&self) -> &[Move] {
        &self.alternatives
    }

    /// The next move towards the structure, or `None` when every slot is filled.
    pub fn next_move(&mut self, p: &Percept) -> Result<Option<Move>, TaskError> {
        self.observe(p);
        // Slots count as rightly filled only if everything under them is too.
        let mut ok = vec![false; self.slots.len()];
        for i in 0..self.slots.len() {
            ok[i] = self.filled[i].is_some() && self.slots[i].supports.iter().all(|&k| ok[k]);
        }
        self.alternatives.clear();
        // Built: a block still in a kept-clear area no longer matters, and moving it could
        // only knock into what stands.
        if ok.iter().all(|&o| o) {
            return Ok(None);
        }
        let wrong = self.wrong_here(p, &ok);
        if let Some((&b, others)) = wrong.split_first() {
            // The others are parked first if this one cannot be reached.
            let mut alternatives: Vec<Move> = others
                .iter()
                .take(MAX_ALTERNATIVES)
                .filter_map(|&o| self.park(p, o, "move").ok())
                .collect();
            if let Some(i) = self.own_slot_near(&b, &ok) {
                // Parking it is the way out if it cannot go straight in.
                alternatives.insert(0, self.park(p, b, "move")?);
                self.alternatives = alternatives;
                return Ok(Some(self.to_slot(p, i, b, "back into")));
            }
            self.alternatives = alternatives;
            return self.park(p, b, "move").map(Some);
        }
        let Some(first_empty) = (0..self.slots.len()).find(|&i| !ok[i]) else {
            return Ok(None);
        };
        // Candidates: blocks on top of their stacks, not part of the structure.
        let tops: Vec<SeenBlock> = p
            .tops()
            .into_iter()
            .filter(|b| !self.is_part(b, &ok))
            .collect();
        // The blocks that would do for slot `i`, best first: taller stacks first (unstacking
        // as it goes), then the nearest.
        let ranked_for = |i: usize| -> Vec<SeenBlock> {
            let slot = &self.slots[i];
            let (tx, ty) = self.target_xy(i);
            let mut fit: Vec<SeenBlock> = tops
                .iter()
                .filter(|b| slot.color.is_none_or(|c| c == b.color))
                .copied()
                .collect();
            // The camera sees a row of touching blocks on one level as one top face that
            // only their colours split: where the slot takes any colour, first one that the
            // blocks already on its level do not have.
            let beside: Vec<BlockColour> = (0..self.slots.len())
                .filter(|&j| j != i && self.slots[j].level == slot.level)
                .filter_map(|j| self.filled[j])
                .map(|f| f.color)
                .collect();
            let unlike = |b: &SeenBlock| slot.color.is_some() || !beside.contains(&b.color);
            let suits = |b: &SeenBlock| self.reserve.is_none_or(|r| r.suits(b, slot.level));
            fit.sort_by(|a, b| {
                (unlike(b), b.level, suits(b), -b.distance_xy(tx, ty))
                    .partial_cmp(&(unlike(a), a.level, suits(a), -a.distance_xy(tx, ty)))
                    .unwrap_or(std::cmp::Ordering::Equal)
            });
            fit
        };
        let best_for = |i: usize| ranked_for(i).first().copied();
        let (target, wanted) = if self.any_order {
            // Any empty slot whose supports stand and whose block is in sight (a lead slot
            // while any is empty); the block from the highest level first, then slot order.
            let lead = self.lead.min(self.slots.len());
            let open = if (0..lead).any(|i| !ok[i]) {
                lead
            } else {
                self.slots.len()
            };
            (0..open)
                .filter(|&i| !ok[i] && self.slots[i].supports.iter().all(|&k| ok[k]))
                .filter_map(|i| best_for(i).map(|b| (i, b)))
                .max_by(|a, b| a.1.level.cmp(&b.1.level).then(b.0.cmp(&a.0)))
                .map_or((first_empty, None), |(i, b)| (i, Some(b)))
        } else {
            (first_empty, best_for(first_empty))
        };
        let slot = self.slots[target].clone();
        let to_slot = |b: SeenBlock| self.to_slot(p, target, b, "to");
        let alternatives = match wanted {
            Some(w) => ranked_for(target)
                .into_iter()
                .filter(|b| b != &w)
                .take(MAX_ALTERNATIVES)
                .map(to_slot)
                .collect(),
            None => Vec::new(),
        };
        let wanted_move = wanted.map(to_slot);
        self.alternatives = alternatives;
        match wanted_move {
            Some(mv) => Ok(Some(mv)),
            None => {
                // The block needed is hidden under a stack: take the tallest stack's top off.
                let color = slot.color.unwrap_or(BlockColour::Black);
                let stack_top = tops
                    .iter()
                    .filter(|b| b.level >= 2 && !self.in_footprint(b))
                    .max_by(|a, b| a.top_z_mm.total_cmp(&b.top_z_mm))
                    .copied();
                match stack_top {
                    Some(b) => self.park(p, b, "unstack").map(Some),
                    None if slot.color.is_some() => Err(TaskError::Missing(color)),
                    None => Err(TaskError::NoneLeft(target + 1, self.slots.len())),
                }
            }
        }
    }
}

/// `from` moved towards `to`, by at most `max_mm`.
fn lean_towards(from: (f64, f64), to: (f64, f64), max_mm: f64) -> (f64, f64) {
    let (dx, dy) = (to.0 - from.0, to.1 - from.1);
    let d = dx.hypot(dy);
    if d <= max_mm {
        to
    } else {
        (from.0 + dx / d * max_mm, from.1 + dy / d * max_mm)
    }
}

#[cfg(test)]
mod tests {
    use super::super::pick_stack::stack_slots;
    use super::*;

    fn seen(color: BlockColour, x: f64, y: f64, level: u8) -> SeenBlock {
        SeenBlock::exact(color, x, y, level, 0.1)
    }

    #[test]
    fn a_block_seen_unsurely_a_little_off_its_slot_still_fills_it_but_a_sure_sighting_does_not() {
        let order = [BlockColour::Red, BlockColour::Green, BlockColour::Blue];
        let look = |red: SeenBlock| Percept {
            time_s: 0.0,
            blocks: vec![
                red,
                seen(BlockColour::Green, 115.0, 123.0, 1),
                seen(BlockColour::Blue, 202.0, 138.0, 1),
            ],
        };
        for (confidence, still_filled) in [(0.15, true), (0.95, false)] {
            let mut s = Structure::new(stack_slots(-110.0, -10.0, &order), 6.0);
            s.observe(&look(seen(BlockColour::Red, -110.6, -10.3, 1)));
            assert_eq!(s.progress(), (1, 3));
            // The next look sees it 8 mm off (past the 6 mm tolerance).
            let mut drifted = seen(BlockColour::Red, -102.6, -10.3, 1);
            drifted.confidence = confidence;
            s.observe(&look(drifted));
            let filled = s.progress().0 == 1;
            assert_eq!(filled, still_filled, "confidence {confidence}");
            // Seen unsurely but far off, it has moved.
            let mut far = seen(BlockColour::Red, -90.0, -10.3, 1);
            far.confidence = 0.15;
            s.observe(&look(far));
            assert_eq!(s.progress().0, 0, "confidence {confidence}, 20 mm off");
        }
    }

    #[test]
    fn a_slot_judges_the_block_nearest_it_not_a_second_sighting_beside_it() {
        let order = [BlockColour::Red, BlockColour::Green, BlockColour::Blue];
        let mut s = Structure::new(stack_slots(-110.0, -10.0, &order), 6.0);
        let red = seen(BlockColour::Red, -110.6, -10.3, 1);
        let green = seen(BlockColour::Green, -110.4, -10.1, 2);
        let blue = seen(BlockColour::Blue, 202.0, 138.0, 1);
        s.observe(&Percept {
            time_s: 0.0,
            blocks: vec![red, seen(BlockColour::Green, 115.0, 123.0, 1), blue],
        });
        s.observe(&Percept {
            time_s: 0.0,
            blocks: vec![red, green, blue],
        });
        assert_eq!(s.progress(), (2, 3));
        // The detector also reports the green face 25 mm aside (a face split off the block
        // under it), and lists it first.
        let mut ghost = seen(BlockColour::Green, -85.0, -10.1, 2);
        ghost.confidence = 0.3;
        let p = Percept {
            time_s: 0.0,
            blocks: vec![ghost, red, green, blue],
        };
        let mv = s.next_move(&p).unwrap().unwrap();
        assert_eq!(s.progress(), (2, 3));
        assert_eq!(mv.pick.color, BlockColour::Blue, "{mv:?}");
    }

    #[test]
    fn a_stack_is_aimed_back_over_its_bottom_block_not_only_at_the_block_below() {
        let order = [BlockColour::Red, BlockColour::Green, BlockColour::Blue];
        let mut s = Structure::new(stack_slots(-110.0, -10.0, &order), 6.0);
        // The green landed 5 mm off the red; a level-3 block aimed at the green alone would
        // stand 5 mm off the bottom too, and the next a little farther.
        let look = Percept {
            time_s: 0.0,
            blocks: vec![
                seen(BlockColour::Red, -110.0, -10.0, 1),
                seen(BlockColour::Green, -105.0, -10.0, 2),
                seen(BlockColour::Blue, 202.0, 138.0, 1),
            ],
        };
        s.observe(&look);
        s.observe(&look);
        assert_eq!(s.progress(), (2, 3));
        let (x, y) = s.target_xy(2);
        assert!(
            (x + 110.0).abs() < 1e-9 && (y + 10.0).abs() < 1e-9,
            "aimed over the red: ({x}, {y})"
        );
        // Farther off than the block below can carry it squarely, it leans back by that much.
        let far = Percept {
            time_s: 0.0,
            blocks: vec![
                seen(BlockColour::Red, -110.0, -10.0, 1),
                seen(BlockColour::Green, -100.0, -10.0, 2),
                seen(BlockColour::Blue, 202.0, 138.0, 1),
            ],
        };
        let mut s = Structure::new(stack_slots(-110.0, -10.0, &order), 12.0);
        s.observe(&far);
        s.observe(&far);
        assert_eq!(s.progress(), (2, 3));
        let (x, _) = s.target_xy(2);
        assert!(
            (x - (-100.0 - COLUMN_LEAN_MM)).abs() < 1e-9,
            "{COLUMN_LEAN_MM} mm back from the green: {x}"
        );
    }

    #[test]
    fn a_tighter_bottom_tolerance_holds_for_the_board_level_only() {
        let order = [BlockColour::Red, BlockColour::Green, BlockColour::Blue];
        let look = |red_x: f64, green_x: f64| Percept {
            time_s: 0.0,
            blocks: vec![
                seen(BlockColour::Red, red_x, -10.0, 1),
                seen(BlockColour::Green, green_x, -10.0, 2),
                seen(BlockColour::Blue, 202.0, 138.0, 1),
            ],
        };
        for (bottom_tol, red_x, filled) in [
            (None, -105.0, 2),
            (Some(3.5), -105.0, 0),
            (Some(3.5), -107.0, 2),
        ] {
            let mut s = Structure::new(stack_slots(-110.0, -10.0, &order), 6.0);
            s.bottom_tol_mm = bottom_tol;
            // Seen 5 mm (or 3 mm) off its slot; the green on it 5 mm off the red.
            s.observe(&look(red_x, red_x + 5.0));
            s.observe(&look(red_x, red_x + 5.0));
            let ok_levels = (0..2).filter(|&i| s.filled[i].is_some()).count();
            assert_eq!(
                ok_levels, filled,
                "bottom tolerance {bottom_tol:?}, red at {red_x}"
            );
        }
    }

    #[test]
    fn a_filled_slot_moves_on_to_the_next() {
        let order = [BlockColour::Red, BlockColour::Green, BlockColour::Blue];
        let mut s = Structure::new(stack_slots(-110.0, -10.0, &order), 6.0);
        let p = Percept {
            time_s: 0.0,
            blocks: vec![
                seen(BlockColour::Red, -110.6, -10.3, 1),
                seen(BlockColour::Green, 115.0, 123.0, 1),
                seen(BlockColour::Blue, 202.0, 138.0, 1),
            ],
        };
        let mv = s.next_move(&p).unwrap().unwrap();
        assert_eq!(mv.pick.color, BlockColour::Green, "{mv:?}");
        assert!((mv.place.support_z_mm - BLOCK_MM).abs() < 1e-9);
        assert!(
            (mv.place.x_mm + 110.6).abs() < 1e-9,
            "on the red block as it is"
        );
        assert_eq!(s.progress(), (1, 3));
    }

    #[test]
    fn a_block_in_the_way_is_parked_and_a_fallen_top_is_rebuilt() {
        let order = [BlockColour::Red, BlockColour::Green];
        let mut s = Structure::new(stack_slots(-110.0, -10.0, &order), 6.0);
        // Blue sits where the stack goes.
        let p = Percept {
            time_s: 0.0,
            blocks: vec![
                seen(BlockColour::Blue, -112.0, -9.0, 1),
                seen(BlockColour::Red, 150.0, 30.0, 1),
                seen(BlockColour::Green, 100.0, -120.0, 1),
            ],
        };
        let mv = s.next_move(&p).unwrap().unwrap();
        assert_eq!(mv.pick.color, BlockColour::Blue);
        assert!(mv.purpose.contains("out of the way"), "{}", mv.purpose);
        assert!((mv.place.x_mm + 110.0).hypot(mv.place.y_mm + 10.0) > BLOCK_MM * 1.5);
    }

    /// A pyramid wall along +x (centre 185 mm), with exact looks at what stands in it.
    fn wall() -> Structure {
        let mut s = Structure::new(super::super::pyramid::pyramid_slots(0.0, 185.0), 6.0);
        s.min_gap_mm = Some(2.0);
        s
    }

    /// [`wall`] with its strip kept clear along +x, and stacks 72 mm beside it in the way.
    fn wall_with_strip() -> Structure {
        let mut s = wall();
        s.keep_out = (0..12)
            .map(|k| (60.0 + 20.0 * f64::from(k), 0.0, BLOCK_MM * 1.2))
            .collect();
        s.stacks_keep_out_mm = 72.0;
        s
    }
    fn look(blocks: Vec<SeenBlock>) -> Percept {
        Percept {
            time_s: 0.0,
            blocks,
        }
    }

    #[test]
    fn any_colour_slot_offers_the_other_blocks_as_alternatives_unlike_colours_first() {
        let mut s = wall();
        // The first slot (285 mm) filled by a red block; three blocks to choose from.
        let p = look(vec![
            seen(BlockColour::Red, 285.0, 0.0, 1),
            seen(BlockColour::Red, 100.0, 150.0, 1),
            seen(BlockColour::Blue, 100.0, -150.0, 1),
            seen(BlockColour::Green, -150.0, 100.0, 1),
        ]);
        let mv = s.next_move(&p).unwrap().unwrap();
        assert!(mv.purpose.contains("slot 2"), "{}", mv.purpose);
        // Red is nearest, but a second red on the row would merge with the first for the
        // camera: it comes last.
        assert_ne!(mv.pick.color, BlockColour::Red, "{mv:?}");
        let others: Vec<BlockColour> = s.alternatives().iter().map(|m| m.pick.color).collect();
        assert_eq!(others.len(), 2, "{others:?}");
        assert_eq!(others.last(), Some(&BlockColour::Red), "{others:?}");
        assert!(
            s.alternatives()
                .iter()
                .all(|m| m.purpose.contains("slot 2") && m.place == mv.place)
        );
    }

    #[test]
    fn the_other_blocks_in_the_way_are_offered_when_the_first_cannot_be_parked() {
        let mut s = wall();
        let p = look(vec![
            seen(BlockColour::Red, 200.0, 5.0, 1),
            seen(BlockColour::Blue, 120.0, -4.0, 1),
            seen(BlockColour::Green, -150.0, 100.0, 1),
        ]);
        let mv = s.next_move(&p).unwrap().unwrap();
        // Both stand in the wall's strip; the one nearer the base first.
        assert_eq!(mv.pick.color, BlockColour::Blue, "{mv:?}");
        assert!(mv.purpose.contains("out of the way"));
        let others: Vec<BlockColour> = s.alternatives().iter().map(|m| m.pick.color).collect();
        assert_eq!(others, vec![BlockColour::Red]);
    }

    #[test]
    fn a_slot_keeps_its_gap_to_a_neighbour_that_landed_too_close_within_limits() {
        let mut s = wall();
        // Slot 1 at 285 mm; its block landed 3 mm inwards, then 10 mm inwards.
        s.observe(&look(vec![seen(BlockColour::Red, 282.0, 0.0, 1)]));
        let (x, y) = s.target_xy(1);
        assert!((x - 242.0).abs() < 1e-9 && y.abs() < 1e-9, "{x} {y}");
        let mut s = wall();
        s.observe(&look(vec![seen(BlockColour::Red, 280.0, 0.0, 1)]));
        let (x, _) = s.target_xy(1);
        assert!(
            (x - (245.0 - MAX_GAP_SHIFT_MM)).abs() < 1e-9,
            "moved at most the limit: {x}"
        );
        // Without a gap to keep, the nominal place.
        let mut s = wall();
        s.min_gap_mm = None;
        s.observe(&look(vec![seen(BlockColour::Red, 282.0, 0.0, 1)]));
        assert!((s.target_xy(1).0 - 245.0).abs() < 1e-9);
    }

    #[test]
    fn a_bottom_row_slot_keeps_its_spacing_to_a_neighbour_that_landed_too_far() {
        let mut s = wall();
        s.bottom_max_gap_mm = Some(4.5);
        // Slot 1 at 285 mm; its block landed 2 mm outwards: slot 2 follows it out.
        s.observe(&look(vec![seen(BlockColour::Red, 287.0, 0.0, 1)]));
        let (x, y) = s.target_xy(1);
        assert!((x - 247.0).abs() < 1e-9 && y.abs() < 1e-9, "{x} {y}");
        // At most by the limit.
        let mut far = wall();
        far.bottom_max_gap_mm = Some(4.5);
        far.observe(&look(vec![seen(BlockColour::Red, 290.5, 0.0, 1)]));
        assert!((far.target_xy(1).0 - (245.0 + MAX_GAP_SHIFT_MM)).abs() < 1e-9);
        // A block in slot 2 within its tolerance of 245 mm but 5 mm from slot 1's block
        // does not fill it; 4 mm from it, it does.
        s.bottom_tol_mm = Some(3.5);
        let red = seen(BlockColour::Red, 287.0, 0.0, 1);
        s.observe(&look(vec![red, seen(BlockColour::Blue, 244.0, 0.0, 1)]));
        assert_eq!(s.progress().0, 1, "a 5 mm gap");
        s.observe(&look(vec![red, seen(BlockColour::Blue, 245.0, 0.0, 1)]));
        assert_eq!(s.progress().0, 2, "a 4 mm gap");
        // Once in, a later sighting of the neighbour a little further does not take it out.
        s.observe(&look(vec![
            seen(BlockColour::Red, 288.0, 0.0, 1),
            seen(BlockColour::Blue, 245.0, 0.0, 1),
        ]));
        assert_eq!(s.progress().0, 2);
        // Upper rows and a wall without the bound keep the nominal places.
        let mut plain = wall();
        plain.observe(&look(vec![seen(BlockColour::Red, 287.0, 0.0, 1)]));
        assert!((plain.target_xy(1).0 - 245.0).abs() < 1e-9);
    }

    /// The 21 blocks of [`wall`] each at its slot's place, colours in turn.
    fn built_wall() -> Vec<SeenBlock> {
        let colors = [BlockColour::Red, BlockColour::Blue, BlockColour::Green];
        super::super::pyramid::pyramid_slots(0.0, 185.0)
            .iter()
            .enumerate()
            .map(|(k, slot)| seen(colors[k % 3], slot.x_mm, slot.y_mm, slot.level))
            .collect()
    }

    #[test]
    fn a_built_wall_asks_for_nothing_more_though_a_block_stands_in_its_strip() {
        let stray = seen(BlockColour::Black, 100.0, 30.0, 1);
        let mut unfinished = wall_with_strip();
        let mut blocks = built_wall();
        let top = blocks.pop().unwrap();
        blocks.push(stray);
        let mv = unfinished
            .next_move(&look(blocks.clone()))
            .unwrap()
            .unwrap();
        assert_eq!(
            mv.pick.color,
            BlockColour::Black,
            "in the way while building"
        );
        let mut built = wall_with_strip();
        blocks.push(top);
        assert!(
            built.next_move(&look(blocks)).unwrap().is_none(),
            "built: done"
        );
        assert_eq!(built.progress(), (21, 21));
    }

    #[test]
    fn a_block_with_blocks_on_it_seen_surely_off_keeps_its_slot() {
        let mut s = wall();
        let mut blocks = built_wall();
        s.observe(&look(blocks.clone()));
        assert_eq!(s.progress(), (21, 21));
        // Beside the base the arm hides part of the inner column: its blocks are seen
        // surely, 10 mm towards the base.
        for b in blocks.iter_mut().filter(|b| b.x_mm < 130.0) {
            b.x_mm -= 10.0;
        }
        s.observe(&look(blocks.clone()));
        assert_eq!(s.progress(), (21, 21), "none taken out");
        // The top block, with nothing on it, seen off by as much is out of its slot.
        let top = blocks.last_mut().unwrap();
        top.x_mm += 10.0;
        s.observe(&look(blocks));
        assert_eq!(s.progress(), (20, 21));
    }

    #[test]
    fn a_block_covered_by_one_of_its_colour_keeps_where_it_stood_though_seen_off_within_its_slot() {
        let mut s = wall();
        let row: Vec<SeenBlock> = [285.0, 245.0, 205.0, 165.0, 125.0, 85.0]
            .iter()
            .map(|&x| seen(BlockColour::Blue, x, 0.0, 1))
            .collect();
        let mut blocks = row.clone();
        blocks.push(seen(BlockColour::Red, 265.0, 0.0, 2));
        blocks.push(seen(BlockColour::Yellow, 225.0, 0.0, 2));
        s.observe(&look(blocks));
        assert_eq!(s.progress().0, 8);
        let next_along = |s: &Structure| s.target_xy(8).0;
        assert!((next_along(&s) - 185.0).abs() < 0.5, "{}", next_along(&s));
        // A yellow block put down on the outer two: the camera cannot tell where one yellow
        // top ends, and sees the yellow below by its uncovered part, 5 mm inwards (still
        // within its slot's tolerance).
        let mut blocks = row;
        blocks.push(seen(BlockColour::Red, 265.0, 0.0, 2));
        blocks.push(seen(BlockColour::Yellow, 220.0, 0.0, 2));
        blocks.push(seen(BlockColour::Yellow, 245.0, 0.0, 3));
        s.observe(&look(blocks));
        assert_eq!(s.progress().0, 9);
        let kept = s.filled[7].unwrap();
        assert!((kept.x_mm - 225.0).abs() < 0.5, "{kept:?}");
        // The slot beside it keeps its gap to where the block stands, not to where it showed.
        assert!((next_along(&s) - 185.0).abs() < 0.5, "{}", next_along(&s));
    }

    #[test]
    fn an_upper_slot_moves_off_a_neighbour_too_close_by_up_to_its_own_limit() {
        // Level 2 of the wall: slot 6 at 265 mm filled 6 mm inwards; slot 7 (225 mm) keeps
        // its gap, moving 4 mm inwards by default and 6 mm with a higher limit.
        let mut blocks: Vec<SeenBlock> = built_wall().into_iter().take(6).collect();
        blocks.push(seen(BlockColour::Pink, 259.0, 0.0, 2));
        let mut s = wall();
        s.observe(&look(blocks.clone()));
        assert!((s.target_xy(7).0 - (225.0 - MAX_GAP_SHIFT_MM)).abs() < 1e-9);
        let mut wide = wall();
        wide.upper_max_shift_mm = 7.0;
        wide.observe(&look(blocks));
        assert!(
            (wide.target_xy(7).0 - 219.0).abs() < 1e-9,
            "{:?}",
            wide.target_xy(7)
        );
    }

    #[test]
    fn a_block_half_hidden_by_the_row_above_stays_part_of_the_wall() {
        let mut s = wall();
        // The bottom row's two outer blocks and the block on them, all seen.
        let row = vec![
            seen(BlockColour::Red, 285.0, 0.0, 1),
            seen(BlockColour::Blue, 245.0, 0.0, 1),
            seen(BlockColour::Green, 205.0, 0.0, 1),
            seen(BlockColour::Pink, 165.0, 0.0, 1),
            seen(BlockColour::Orange, 125.0, 0.0, 1),
            seen(BlockColour::Yellow, 85.0, 0.0, 1),
        ];
        s.observe(&look(row.clone()));
        assert_eq!(s.progress().0, 6);
        // The block on the two outer ones hides the blue one and half the red one: the
        // camera sees the red one 12 mm inwards of where it is and the blue one not at all.
        let mut now: Vec<SeenBlock> = row[2..].to_vec();
        now.push(seen(BlockColour::Violet, 265.0, 0.0, 2));
        now.push(seen(BlockColour::Red, 297.0, 0.0, 1));
        now.push(seen(BlockColour::Black, -150.0, 100.0, 1));
        let p = look(now);
        let mv = s.next_move(&p).unwrap().unwrap();
        assert_eq!(s.progress().0, 7, "both stay filled under the violet one");
        assert!(mv.purpose.contains("slot 8"), "{}", mv.purpose);
        assert_ne!(mv.pick.color, BlockColour::Red, "not taken out of the wall");
        assert!(
            s.alternatives()
                .iter()
                .all(|m| m.pick.color != BlockColour::Red),
            "nor offered"
        );
    }

    #[test]
    fn a_block_beside_the_base_that_goes_unseen_stays_in_its_slot() {
        let mut s = wall();
        let row: Vec<SeenBlock> = [285.0, 245.0, 205.0, 165.0, 125.0, 85.0]
            .iter()
            .zip(BlockColour::ALL)
            .map(|(&x, c)| seen(c, x, 0.0, 1))
            .collect();
        s.observe(&look(row.clone()));
        assert_eq!(s.progress().0, 6);
        // The innermost block (85 mm out, beside the arm) is not reported; the outermost one
        // (285 mm) is gone too.
        s.observe(&look(row[1..5].to_vec()));
        assert_eq!(
            s.progress().0,
            5,
            "the one beside the base stays, the far one is gone"
        );
        let mut now = row[1..5].to_vec();
        now.push(seen(BlockColour::Violet, -150.0, 100.0, 1));
        let mv = s.next_move(&look(now)).unwrap().unwrap();
        assert!(mv.purpose.contains("slot 1"), "{}", mv.purpose);
    }

    #[test]
    fn a_block_beside_the_strip_the_arm_cannot_move_is_left_but_one_on_a_slot_is_not() {
        let mut s = wall_with_strip();
        // A stack 60 mm beside the wall, and a block on the outermost slot's footprint.
        let p = look(vec![
            seen(BlockColour::Blue, 150.0, -60.0, 1),
            seen(BlockColour::Green, 150.0, -60.0, 2),
            seen(BlockColour::Red, 290.0, 5.0, 1),
            seen(BlockColour::Pink, -150.0, 100.0, 1),
        ]);
        let mv = s.next_move(&p).unwrap().unwrap();
        assert_eq!(mv.pick.color, BlockColour::Green, "{mv:?}");
        assert!(s.leave_where_it_is(&mv.pick), "beside the wall: left");
        assert!(!s.leave_where_it_is(&mv.pick), "left once");
        // Next the block on the slot, which must go.
        let mv = s.next_move(&p).unwrap().unwrap();
        assert_eq!(mv.pick.color, BlockColour::Red, "{mv:?}");
        assert!(!s.leave_where_it_is(&mv.pick), "on a slot: not left");
        // Seen again a few millimetres off, the left block is still left alone.
        let mut moved = p.clone();
        moved.blocks[1].x_mm += 4.0;
        let mv = s.next_move(&moved).unwrap().unwrap();
        assert_eq!(mv.pick.color, BlockColour::Red, "{mv:?}");
    }

    #[test]
    fn a_stack_beside_the_strip_is_in_the_way_where_a_single_block_is_not() {
        let mut s = wall_with_strip();
        // 60 mm to the side of the wall: a single block, and a stack of two.
        let p = look(vec![
            seen(BlockColour::Red, 200.0, 60.0, 1),
            seen(BlockColour::Blue, 150.0, -60.0, 1),
            seen(BlockColour::Green, 150.0, -60.0, 2),
            seen(BlockColour::Pink, -150.0, 100.0, 1),
        ]);
        let mv = s.next_move(&p).unwrap().unwrap();
        assert_eq!(mv.pick.color, BlockColour::Green, "{mv:?}");
        assert!(mv.purpose.contains("out of the way"), "{}", mv.purpose);
        assert!(
            s.alternatives()
                .iter()
                .all(|m| m.pick.color != BlockColour::Red)
        );
        // Without the wider reach for stacks, the wall starts at once.
        s.stacks_keep_out_mm = 0.0;
        let mv = s.next_move(&p).unwrap().unwrap();
        assert!(mv.purpose.contains("slot 1"), "{}", mv.purpose);
    }

    /// Slots of a line along y, 90 mm out, at `ys` (build order), of `colors`.
    fn line_along_y(ys: &[f64], colors: &[Option<BlockColour>]) -> Vec<Slot> {
        ys.iter()
            .zip(colors)
            .map(|(&y, &color)| Slot {
                x_mm: 90.0,
                y_mm: y,
                level: 1,
                color,
                yaw_rad: Some(0.0),
                yaw_must_match: false,
                pitches_deg: vec![90],
                supports: Vec::new(),
            })
            .collect()
    }

    /// Three slots of a line along y at x 90 mm, 41 mm apart (3 mm gaps), for a red, a green
    /// and a blue block, filled in any order.
    fn red_green_blue_line() -> Structure {
        let colors = [BlockColour::Red, BlockColour::Green, BlockColour::Blue].map(Some);
        let mut s = Structure::new(line_along_y(&[-41.0, 0.0, 41.0], &colors), 6.0);
        s.any_order = true;
        s.min_gap_mm = Some(3.0);
        s
    }

    #[test]
    fn a_line_slot_moves_off_a_neighbour_or_between_two_that_landed_close() {
        let mut s = red_green_blue_line();
        // The blue one, put down last of the three in build order, landed 3 mm in: the
        // green one's place moves 3 mm off it.
        s.observe(&look(vec![seen(BlockColour::Blue, 90.0, 38.0, 1)]));
        let (x, y) = s.target_xy(1);
        assert!((x - 90.0).abs() < 1e-9 && (y + 3.0).abs() < 1e-9, "{x} {y}");
        // Both neighbours down, each 2 mm in from its place: the middle between them.
        s.observe(&look(vec![
            seen(BlockColour::Red, 90.0, -38.0, 1),
            seen(BlockColour::Blue, 90.0, 40.0, 1),
        ]));
        let (x, y) = s.target_xy(1);
        assert!((x - 90.0).abs() < 1e-9 && (y - 1.0).abs() < 1e-9, "{x} {y}");
    }

    #[test]
    fn a_line_block_that_leaves_its_last_neighbour_no_room_is_placed_again() {
        // Both ends down, the blue one 6 mm in from its place: between them the middle one
        // has 76 mm, a block and no gap.
        let mut s = red_green_blue_line();
        s.observe(&look(vec![seen(BlockColour::Red, 90.0, -41.0, 1)]));
        assert_eq!(s.progress().0, 1);
        s.observe(&look(vec![
            seen(BlockColour::Red, 90.0, -41.0, 1),
            seen(BlockColour::Blue, 90.0, 35.0, 1),
        ]));
        assert_eq!(s.progress().0, 1, "the blue one does not count as in place");
        let mv = s
            .next_move(&look(vec![
                seen(BlockColour::Red, 90.0, -41.0, 1),
                seen(BlockColour::Blue, 90.0, 35.0, 1),
                seen(BlockColour::Green, -100.0, 150.0, 1),
            ]))
            .unwrap()
            .unwrap();
        assert_eq!(mv.pick.color, BlockColour::Blue, "{}", mv.purpose);
        // Landed 2 mm in instead, it leaves 78 mm: room enough.
        s.observe(&look(vec![
            seen(BlockColour::Red, 90.0, -41.0, 1),
            seen(BlockColour::Blue, 90.0, 39.0, 1),
        ]));
        assert_eq!(s.progress().0, 2);
    }

    #[test]
    fn a_line_slot_between_filled_ones_shares_their_blocks_errors() {
        // Four slots of a line along y, 41 mm apart, built ends first.
        let slots = line_along_y(&[-61.5, 61.5, -20.5, 20.5], &[None; 4]);
        let mut s = Structure::new(slots, 6.0);
        s.any_order = true;
        s.spread_along_line = true;
        // The far end's block landed 4.5 mm in, the near end's on its place: the two slots
        // between give up 1.5 and 3 mm, so every gap shrinks by 1.5 mm instead of the last
        // one by 4.5.
        s.observe(&look(vec![
            seen(BlockColour::Red, 90.0, -61.5, 1),
            seen(BlockColour::Blue, 90.0, 57.0, 1),
        ]));
        assert_eq!(s.progress().0, 2);
        let (x, y) = s.target_xy(2);
        assert!(
            (x - 90.0).abs() < 1e-9 && (y + 22.0).abs() < 1e-9,
            "{x} {y}"
        );
        let (_, y) = s.target_xy(3);
        assert!((y - 17.5).abs() < 1e-9, "{y}");
        // Without a filled slot on one side, the nominal place.
        let mut s = Structure::new(s.slots.clone(), 6.0);
        s.spread_along_line = true;
        s.observe(&look(vec![seen(BlockColour::Blue, 90.0, 57.0, 1)]));
        assert!((s.target_xy(2).1 + 20.5).abs() < 1e-9);
    }
}
