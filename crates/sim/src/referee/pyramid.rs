//! Task 5: a pyramid wall. The bottom row is the longest straight row of blocks upright on
//! the board with gaps of at most `pyramid_gap_mm`; each higher row has one block fewer, each
//! block ideally centred over the joint of the two below it, one level up. A level is
//! complete when every block of it is within `place_tol_mm` of its ideal position and
//! upright, and every level below is complete. 10 per block in a complete level, 20 per
//! complete level. Success (armlab's reading of "the number of complete levels"): a
//! finished pyramid, at least two levels, topped by a single block.

use super::{RefereeRules, Verdict};
use crate::block::{BlockState, polygon_gap_mm};
use nalgebra::Vector3;

/// The longest row of board blocks, in order along it.
fn bottom_row(rules: &RefereeRules, fin: &[BlockState]) -> Vec<usize> {
    let base: Vec<usize> = (0..fin.len())
        .filter(|&i| rules.on_board(&fin[i]))
        .collect();
    let s = rules.block_mm;
    let gap_ok = |a: usize, b: usize| {
        polygon_gap_mm(&fin[a].footprint(s), &fin[b].footprint(s)) <= rules.pyramid_gap_mm
    };
    let flat = |i: usize| {
        let c = fin[i].centre();
        Vector3::new(c.x, c.y, 0.0)
    };
    let mut best: Vec<usize> = base.first().map(|&i| vec![i]).unwrap_or_default();
    for &a in &base {
        for &b in &base {
            let d = (flat(b) - flat(a)).norm();
            if a == b || d < s - 2.0 || d > s + rules.pyramid_gap_mm + 2.0 || !gap_ok(a, b) {
                continue;
            }
            let u = (flat(b) - flat(a)) / d;
            // Grow forwards from b: the next block one pitch further on, near the line.
            let mut row = vec![a, b];
            loop {
                let last = *row.last().unwrap_or(&b);
                let want = flat(last) + u * d;
                let next = base.iter().copied().find(|&c| {
                    !row.contains(&c)
                        && (flat(c) - want).norm() <= rules.place_tol_mm
                        && gap_ok(last, c)
                });
                match next {
                    Some(c) => row.push(c),
                    None => break,
                }
            }
            if row.len() > best.len() {
                best = row;
            }
        }
    }
    best
}

pub(super) fn pyramid(rules: &RefereeRules, fin: &[BlockState]) -> Verdict {
    let n_blocks = fin.len();
    // The tallest pyramid the blocks allow: L levels take L(L+1)/2 blocks.
    let mut max_levels = 0usize;
    while (max_levels + 1) * (max_levels + 2) / 2 <= n_blocks {
        max_levels += 1;
    }
    let max_score = (10 * max_levels * (max_levels + 1) / 2 + 20 * max_levels) as u32;
    let mut rows: Vec<Vec<usize>> = vec![bottom_row(rules, fin)];
    let mut findings = Vec::new();
    let bottom_len = rows[0].len();
    if bottom_len < 2 {
        findings.push("no bottom row of two or more blocks side by side".into());
        return Verdict {
            success: false,
            score: 0,
            max_score,
            levels: Some(0),
            findings,
        };
    }
    findings.push(format!("bottom row of {bottom_len} blocks"));
    let mut used: Vec<usize> = rows[0].clone();
    for level in 1..bottom_len {
        let below = &rows[level - 1];
        let mut row = Vec::new();
        for pair in below.windows(2) {
            let ideal = (fin[pair[0]].centre() + fin[pair[1]].centre()) / 2.0;
            let ideal = Vector3::new(ideal.x, ideal.y, rules.level_z_mm(level));
            let found = (0..fin.len()).find(|&i| {
                !used.contains(&i)
                    && rules.upright(&fin[i])
                    && (fin[i].centre() - ideal).norm() <= rules.place_tol_mm
            });
            match found {
                Some(i) => row.push(i),
                None => {
                    findings.push(format!(
                        "level {}: no block within {} mm of ({:.0}, {:.0}, {:.0})",
                        level + 1,
                        rules.place_tol_mm,
                        ideal.x,
                        ideal.y,
                        ideal.z
                    ));
                    break;
                }
            }
        }
        if row.len() != below.len() - 1 {
            break;
        }
        used.extend(&row);
        rows.push(row);
    }
    let levels = rows.len();
    let blocks_in: usize = rows.iter().map(Vec::len).sum();
    findings.push(format!(
        "{levels} complete level(s), {blocks_in} blocks in them"
    ));
    let finished = rows.last().is_some_and(|r| r.len() == 1);
    Verdict {
        success: finished && levels >= 2,
        score: (10 * blocks_in + 20 * levels) as u32,
        max_score,
        levels: Some(levels as u32),
        findings,
    }
}
