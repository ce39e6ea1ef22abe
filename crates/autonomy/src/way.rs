//! Clearing the way: when every way to a block (or to its place) runs the arm into other
//! blocks, the blocks standing between the base and it are moved aside first. A far block is
//! reached only with the gripper tilted low, and the arm then sweeps over everything on the
//! line from the base out to it.

use super::scene::{BLOCK_MM, Percept, SeenBlock};

/// How far either side of the line from the base to a point the arm sweeps, mm: half a
/// block (a block's centre beside the line) plus half the widest part of the arm (the palm,
/// 43 mm either side of the tool axis).
pub const CORRIDOR_HALF_WIDTH_MM: f64 = BLOCK_MM / 2.0 + 43.0;

/// Around the point itself, how far the hand sweeps, mm: the palm's 43 mm either side of the
/// tool axis, a margin, and half a turned block's diagonal.
pub const BESIDE_MM: f64 = 43.0 + 8.0 + BLOCK_MM * 0.71;

/// Where a block moved aside may go, mm from the base (pointing down reaches the inner part,
/// a block that is picked up tilted lands farther out).
pub const ASIDE_BAND_MM: (f64, f64) = (105.0, 250.0);

/// How many free spots are tried for one block moved aside, nearest first.
pub const ASIDE_SPOTS_TRIED: usize = 25;

/// How many blocks may be moved aside for one block before its move is given up.
pub const MAX_CLEARINGS_PER_BLOCK: u32 = 3;

/// Whether a point lies in the corridor the arm sweeps reaching out to `(x_mm, y_mm)`: beside
/// the line from the base to it and nearer the base than it, or close around it; not on its
/// own column.
pub fn in_corridor(px_mm: f64, py_mm: f64, x_mm: f64, y_mm: f64) -> bool {
    let len = x_mm.hypot(y_mm);
    if len < 1e-6 {
        return false;
    }
    let (ux, uy) = (x_mm / len, y_mm / len);
    let along = px_mm * ux + py_mm * uy;
    let across = (-px_mm * uy + py_mm * ux).abs();
    let from_point = (px_mm - x_mm).hypot(py_mm - y_mm);
    let own_column = from_point < BLOCK_MM * 0.75;
    let on_the_line =
        along > 0.0 && along < len + BLOCK_MM / 2.0 && across < CORRIDOR_HALF_WIDTH_MM;
    // At the point itself the hand is nearly level, its palm across the way: a block beside
    // it is swept too.
    let beside_it = from_point < BESIDE_MM;
    !own_column && (on_the_line || beside_it)
}

/// How many blocks seen lie behind any of `points` as seen from the base: the arm reaches
/// those only over what stands at the points (a goal laid there would be in their way).
pub fn blocks_behind(percept: &Percept, points: &[(f64, f64)]) -> usize {
    percept
        .blocks
        .iter()
        .filter(|b| {
            points
                .iter()
                .any(|&(x, y)| in_corridor(x, y, b.x_mm, b.y_mm))
        })
        .count()
}

/// The blocks to move aside, best first, so the arm can reach `(x_mm, y_mm)`: the tops of the
/// stacks in its corridor (a block under another cannot be picked up), tallest first, then
/// nearest the point.
pub fn blockers(percept: &Percept, x_mm: f64, y_mm: f64) -> Vec<SeenBlock> {
    let mut found: Vec<SeenBlock> = percept
        .blocks
        .iter()
        .filter(|b| in_corridor(b.x_mm, b.y_mm, x_mm, y_mm))
        .filter(|b| {
            // The top of its stack: nothing seen higher on its column.
            !percept.blocks.iter().any(|o| {
                o.top_z_mm > b.top_z_mm + 1.0 && o.distance_xy(b.x_mm, b.y_mm) < BLOCK_MM * 0.75
            })
        })
        .copied()
        .collect();
    found.sort_by(|a, b| {
        b.top_z_mm.total_cmp(&a.top_z_mm).then(
            a.distance_xy(x_mm, y_mm)
                .total_cmp(&b.distance_xy(x_mm, y_mm)),
        )
    });
    found
}

#[cfg(test)]
mod tests {
    use super::*;
    use armlab_vision::BlockColour;

    fn block(color: BlockColour, x: f64, y: f64, level: u8) -> SeenBlock {
        SeenBlock::exact(color, x, y, level, 0.0)
    }

    #[test]
    fn the_tops_of_stacks_between_the_base_and_a_far_block_are_in_the_way() {
        // A far black block (284 mm out) behind a two-block stack on its line, and blocks
        // elsewhere that are not in the way.
        let p = Percept {
            time_s: 0.0,
            blocks: vec![
                block(BlockColour::Black, -111.0, -261.0, 1),
                block(BlockColour::Orange, -109.0, -190.0, 1),
                block(BlockColour::Blue, -109.0, -190.0, 2),
                block(BlockColour::Red, 110.0, 150.0, 1),
                // Beyond the black block, on the same line: the arm does not reach past it.
                block(BlockColour::Green, -150.0, -350.0, 1),
            ],
        };
        let got = blockers(&p, -111.0, -261.0);
        let colours: Vec<BlockColour> = got.iter().map(|b| b.color).collect();
        assert_eq!(colours, vec![BlockColour::Blue]);
        assert!(blockers(&p, 110.0, 150.0).is_empty());
    }

    #[test]
    fn the_corridor_is_as_wide_as_the_palm_and_a_block() {
        assert!(in_corridor(100.0, 60.0, 250.0, 0.0));
        assert!(!in_corridor(100.0, 65.0, 250.0, 0.0));
        assert!(
            in_corridor(260.0, 70.0, 250.0, 0.0),
            "beside the point, where the palm is"
        );
        assert!(!in_corridor(260.0, 90.0, 250.0, 0.0));
        assert!(!in_corridor(-30.0, 0.0, 250.0, 0.0), "behind the base");
        assert!(!in_corridor(250.0, 5.0, 250.0, 0.0), "its own column");
    }
}
