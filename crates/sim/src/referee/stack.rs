//! Tasks 1, 2 and 4: picking and placing, and stacks.

use super::{RefereeRules, Verdict, horizontal_mm};
use crate::block::{BlockColour, BlockState};
use crate::layout::Layout;

/// The tallest stack: indices of its blocks from the bottom up. A stack grows level by level
/// from a block upright on the board; each block above rests at the next level, upright,
/// within `place_tol_mm` of the bottom's centre. `bottom_ok` filters bottoms (task 2: left
/// half only).
pub(super) fn tallest_stack(
    rules: &RefereeRules,
    fin: &[BlockState],
    bottom_ok: impl Fn(&BlockState) -> bool,
) -> Vec<usize> {
    let mut best: Vec<usize> = Vec::new();
    for (i, b) in fin.iter().enumerate() {
        if !rules.on_board(b) || !bottom_ok(b) {
            continue;
        }
        let mut stack = vec![i];
        for level in 1..fin.len() {
            let next = fin.iter().enumerate().find(|(j, c)| {
                !stack.contains(j)
                    && rules.upright(c)
                    && rules.resting_level(c) == Some(level)
                    && horizontal_mm(c, b) <= rules.place_tol_mm
            });
            match next {
                Some((j, _)) => stack.push(j),
                None => break,
            }
        }
        if stack.len() > best.len() {
            best = stack;
        }
    }
    best
}

/// Indices of the final blocks matching the start blocks by colour (each final block used
/// once), start order.
fn match_by_colour(start: &Layout, fin: &[BlockState]) -> Vec<Option<usize>> {
    let mut used = vec![false; fin.len()];
    start
        .blocks
        .iter()
        .map(|s| {
            let j = fin
                .iter()
                .enumerate()
                .position(|(j, f)| !used[j] && f.colour == s.colour)?;
            used[j] = true;
            Some(j)
        })
        .collect()
}

/// Blocks that ended more than `picked_mm` from their start (or off their starting level).
fn picked(rules: &RefereeRules, start: &Layout, fin: &[BlockState]) -> Vec<bool> {
    match_by_colour(start, fin)
        .iter()
        .zip(&start.blocks)
        .map(|(m, s)| {
            m.is_some_and(|j| {
                let c = fin[j].centre();
                let moved = (c.x - s.x_mm).hypot(c.y - s.y_mm) > rules.picked_mm;
                moved || (c.z - s.z_mm).abs() > rules.rest_tol_mm
            })
        })
        .collect()
}

/// Task 1: each block to its mirror position (x -> -x), upright on the board within 10 mm.
/// 15 per block picked, 15 per block placed.
pub(super) fn pick_place(rules: &RefereeRules, start: &Layout, fin: &[BlockState]) -> Verdict {
    let picks = picked(rules, start, fin);
    let mut findings = Vec::new();
    let mut placed = 0;
    for (m, s) in match_by_colour(start, fin).iter().zip(&start.blocks) {
        let Some(j) = m else {
            findings.push(format!("the {} block is missing", s.colour));
            continue;
        };
        let b = &fin[*j];
        let c = b.centre();
        let off = (c.x + s.x_mm).hypot(c.y - s.y_mm);
        if !rules.upright(b) {
            findings.push(format!(
                "{} is tilted {:.1} deg",
                s.colour,
                b.tilt_rad().to_degrees()
            ));
        } else if rules.resting_level(b) != Some(0) {
            findings.push(format!(
                "{} is not on the board (z {:.1} mm)",
                s.colour, c.z
            ));
        } else if off > rules.place_tol_mm {
            findings.push(format!(
                "{} is {off:.1} mm from its target ({:.1}, {:.1})",
                s.colour, -s.x_mm, s.y_mm
            ));
        } else {
            placed += 1;
        }
    }
    let n = start.blocks.len() as u32;
    let picked = picks.iter().filter(|&&p| p).count() as u32;
    findings.push(format!("{picked} of {n} picked, {placed} of {n} placed"));
    Verdict {
        success: placed == n && n > 0,
        score: 15 * picked + 15 * placed,
        max_score: 30 * n,
        levels: None,
        findings,
    }
}

/// Task 2: one stack of all three on the left half. 15 per block picked, 15 per block in
/// the stack (a stack has at least two blocks).
pub(super) fn pick_stack(rules: &RefereeRules, start: &Layout, fin: &[BlockState]) -> Verdict {
    let picks = picked(rules, start, fin);
    let stack = tallest_stack(rules, fin, |b| b.centre().x < 0.0);
    let n = start.blocks.len() as u32;
    let stacked = if stack.len() >= 2 {
        stack.len() as u32
    } else {
        0
    };
    let picked = picks.iter().filter(|&&p| p).count() as u32;
    let mut findings = vec![format!(
        "{picked} of {n} picked; tallest stack on the left half: {} high",
        stack.len()
    )];
    if stack.len() < start.blocks.len() {
        findings.push(format!(
            "a {}-high stack is needed, upright, each within {} mm of the bottom block",
            start.blocks.len(),
            rules.place_tol_mm
        ));
    }
    Verdict {
        success: stack.len() == start.blocks.len() && n > 0,
        score: 15 * picked + 15 * stacked,
        max_score: 30 * n,
        levels: None,
        findings,
    }
}

/// Task 4: one stack of all eight, black at the bottom, pink on top. 20 per block in its
/// correct place, 5 per block in the stack out of order.
pub(super) fn stack_high(rules: &RefereeRules, fin: &[BlockState]) -> Verdict {
    let stack = tallest_stack(rules, fin, |_| true);
    let mut score = 0;
    let mut wrong = Vec::new();
    for (level, &i) in stack.iter().enumerate() {
        if BlockColour::ALL.get(level) == Some(&fin[i].colour) {
            score += 20;
        } else {
            score += 5;
            wrong.push(format!("level {}: {}", level + 1, fin[i].colour));
        }
    }
    let mut findings = vec![format!("tallest stack: {} of 8 high", stack.len())];
    if !wrong.is_empty() {
        findings.push(format!("out of order: {}", wrong.join(", ")));
    }
    Verdict {
        success: stack.len() == BlockColour::ALL.len() && wrong.is_empty(),
        score,
        max_score: 20 * BlockColour::ALL.len() as u32,
        levels: None,
        findings,
    }
}
