//! What is known of the board from the camera's looks: a look from the look pose misses
//! what the arm standing there hides or shades (the board around its base), so the runner
//! keeps what earlier looks saw until a look shows it gone.

use super::scene::{BLOCK_MM, Percept, SeenBlock};
use armlab_vision::BlockColour;

/// The blocks of look `now`, and those of look `before` that `now` does not show (hidden by
/// the arm from where it looked): nothing moved between the two.
pub fn merge_looks(now: Percept, before: &Percept) -> Percept {
    let mut blocks = now.blocks.clone();
    for b in &before.blocks {
        let seen_now = now
            .blocks
            .iter()
            .any(|n| n.color == b.color && n.distance_xy(b.x_mm, b.y_mm) < BLOCK_MM / 2.0);
        if !seen_now {
            blocks.push(*b);
        }
    }
    Percept {
        time_s: now.time_s,
        blocks,
    }
}

/// The blocks of look `now`, and those of the look before it that `now` has lost without a
/// trace: fewer blocks of that colour are seen than before and nothing at all where it
/// stood. The arm standing at the look pose shades, or hides, parts of the board, and a
/// block there drops out of one look and comes back in the next; it is still there, and the
/// ways the arm plans must still go round it. (The block the arm has just put down is in
/// `before` where it was put, so it too is remembered there if the look after the release
/// misses it.) Colours repeat on a crowded board: one block of a colour seen elsewhere does
/// not account for another that went missing, but as many of that colour seen as before do
/// (a block moved is seen where it went).
pub fn remember_hidden(now: Percept, before: &Percept) -> Percept {
    if now.blocks.is_empty() {
        // A blank look (a camera gone dark, the board cleared) is not filled in from memory:
        // the task must see that it sees nothing.
        return now;
    }
    let count = |p: &Percept, c: BlockColour| p.blocks.iter().filter(|b| b.color == c).count();
    let mut blocks = now.blocks.clone();
    let mut colors: Vec<BlockColour> = before.blocks.iter().map(|b| b.color).collect();
    colors.sort();
    colors.dedup();
    for c in colors {
        let missing = count(before, c).saturating_sub(count(&now, c));
        let mut lost: Vec<SeenBlock> = before
            .blocks
            .iter()
            .filter(|b| b.color == c && !is_stand_in(b))
            .filter(|b| {
                !now.blocks
                    .iter()
                    .any(|n| n.distance_xy(b.x_mm, b.y_mm) < BLOCK_MM * 0.75)
            })
            .copied()
            .collect();
        // The arm hides the board nearest the base most.
        lost.sort_by(|a, b| a.x_mm.hypot(a.y_mm).total_cmp(&b.x_mm.hypot(b.y_mm)));
        blocks.extend(lost.into_iter().take(missing));
    }
    Percept {
        time_s: now.time_s,
        blocks,
    }
}

/// A colour of `needed` not seen in `p` when fewer blocks are seen than needed, counting
/// those that the stacks seen may hide (a stack's top at level n stands on n - 1 blocks).
pub fn unaccounted_for(needed: &[BlockColour], p: &Percept) -> Option<BlockColour> {
    let accounted: usize = p.blocks.iter().map(|b| usize::from(b.level.max(1))).sum();
    if accounted >= needed.len() {
        return None;
    }
    needed.iter().copied().find(|&c| p.find(c).is_none())
}

/// Whether `s` is the block `b` as seen before (same colour, within 5 mm).
pub fn is_same_block(s: &SeenBlock, b: &SeenBlock) -> bool {
    s.color == b.color && s.distance_xy(b.x_mm, b.y_mm) < 5.0
}

/// The detector's confidence given to the stand-in for a stack's unseen new top (see
/// [`take_off`]): no detection reports it.
const STAND_IN_CONFIDENCE: f64 = 0.0;

/// Whether `b` is a stand-in for a stack's top not seen yet, not a block seen: a look that
/// shows nothing there settles it (the stack was one block high after all, or the block
/// taken off lay tilted on another's edge), and it is not remembered past that look.
pub fn is_stand_in(b: &SeenBlock) -> bool {
    b.confidence <= STAND_IN_CONFIDENCE
}

/// Takes block `b` off the board `p` knows. The stack it was taken off stays: its new top
/// has not been seen yet, but the arm must not run into it (its colour here is a stand-in
/// until the next look tells).
pub fn take_off(p: &mut Percept, b: &SeenBlock) {
    p.blocks.retain(|s| !is_same_block(s, b));
    if b.level > 1 {
        p.blocks.push(SeenBlock {
            top_z_mm: b.top_z_mm - BLOCK_MM,
            level: b.level - 1,
            confidence: STAND_IN_CONFIDENCE,
            ..*b
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::SeenBlock;

    fn look(blocks: Vec<SeenBlock>) -> Percept {
        Percept {
            time_s: 0.0,
            blocks,
        }
    }

    fn block(color: BlockColour, x: f64, y: f64, level: u8) -> SeenBlock {
        SeenBlock::exact(color, x, y, level, 0.0)
    }

    #[test]
    fn a_block_lost_without_a_trace_is_remembered_where_it_was() {
        let before = look(vec![
            block(BlockColour::Black, 90.0, -20.0, 1),
            block(BlockColour::Red, 150.0, 60.0, 1),
        ]);
        let now = look(vec![block(BlockColour::Red, 150.5, 60.2, 1)]);
        let known = remember_hidden(now, &before);
        assert_eq!(known.blocks.len(), 2, "{known:?}");
        let black = known.find(BlockColour::Black).expect("black remembered");
        assert_eq!((black.x_mm, black.y_mm), (90.0, -20.0));
    }

    #[test]
    fn a_block_seen_elsewhere_or_covered_is_not_remembered() {
        let before = look(vec![
            block(BlockColour::Black, 90.0, -20.0, 1),
            block(BlockColour::Green, -60.0, 140.0, 1),
            block(BlockColour::Red, 150.0, 60.0, 1),
        ]);
        let now = look(vec![
            // Black moved (knocked, or put elsewhere).
            block(BlockColour::Black, 200.0, 10.0, 1),
            // Something else stands where green stood: green is under it or gone.
            block(BlockColour::Blue, -58.0, 150.0, 2),
            block(BlockColour::Red, 150.0, 60.0, 1),
        ]);
        let known = remember_hidden(now.clone(), &before);
        assert_eq!(known.blocks, now.blocks);
    }

    #[test]
    fn a_block_lost_is_remembered_though_another_of_its_colour_is_seen_elsewhere() {
        let before = look(vec![
            block(BlockColour::Black, -265.0, 80.0, 1),
            block(BlockColour::Black, 99.0, -19.0, 1),
            block(BlockColour::Red, 150.0, 60.0, 1),
        ]);
        let now = look(vec![
            block(BlockColour::Black, -265.0, 80.0, 1),
            block(BlockColour::Red, 150.0, 60.0, 1),
        ]);
        let known = remember_hidden(now.clone(), &before);
        assert_eq!(known.blocks.len(), 3, "{known:?}");
        assert!(
            known
                .blocks
                .iter()
                .any(|b| b.color == BlockColour::Black && b.distance_xy(99.0, -19.0) < 1e-9)
        );
        // The stand-in for a stack's new top, where the next look sees nothing, is not.
        let mut taken = before.clone();
        let top = block(BlockColour::Red, 132.0, 1.0, 2);
        taken.blocks.push(top);
        take_off(&mut taken, &top);
        let known = remember_hidden(now, &taken);
        assert!(
            known.blocks.iter().all(|b| b.distance_xy(132.0, 1.0) > 1.0),
            "{known:?}"
        );
    }

    #[test]
    fn a_blank_look_is_not_filled_in() {
        let before = look(vec![block(BlockColour::Black, 90.0, -20.0, 1)]);
        assert!(remember_hidden(look(Vec::new()), &before).blocks.is_empty());
    }

    #[test]
    fn a_needed_colour_is_unaccounted_for_only_when_no_stack_can_hide_it() {
        let needed = [BlockColour::Black, BlockColour::Red, BlockColour::Green];
        let stack = look(vec![
            block(BlockColour::Black, 90.0, -20.0, 1),
            block(BlockColour::Red, 150.0, 60.0, 2),
        ]);
        assert_eq!(
            unaccounted_for(&needed, &stack),
            None,
            "green may be under red"
        );
        let flat = look(vec![
            block(BlockColour::Black, 90.0, -20.0, 1),
            block(BlockColour::Red, 150.0, 60.0, 1),
        ]);
        assert_eq!(unaccounted_for(&needed, &flat), Some(BlockColour::Green));
    }

    #[test]
    fn a_block_taken_off_a_stack_leaves_the_stack_under_it() {
        let mut p = look(vec![
            block(BlockColour::Green, 100.0, 50.0, 3),
            block(BlockColour::Red, 150.0, 60.0, 1),
        ]);
        let green = p.blocks[0];
        take_off(&mut p, &green);
        let under: Vec<&SeenBlock> = p
            .blocks
            .iter()
            .filter(|b| b.distance_xy(100.0, 50.0) < 1.0)
            .collect();
        assert_eq!(under.len(), 1, "{p:?}");
        assert_eq!(under[0].level, 2);
        assert!((under[0].top_z_mm - 2.0 * BLOCK_MM).abs() < 1e-9);
        // A block on the board leaves nothing.
        let red = p.find(BlockColour::Red).unwrap();
        take_off(&mut p, &red);
        assert_eq!(p.blocks.len(), 1, "{p:?}");
    }

    #[test]
    fn looks_from_two_poses_add_up() {
        let before = look(vec![block(BlockColour::Black, 90.0, -20.0, 1)]);
        let now = look(vec![block(BlockColour::Red, 150.0, 60.0, 1)]);
        let both = merge_looks(now, &before);
        assert!(both.find(BlockColour::Black).is_some() && both.find(BlockColour::Red).is_some());
    }
}
