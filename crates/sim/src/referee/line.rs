//! Task 3: the eight colours in a straight line, in order, neighbours close, centres near the
//! best-fit line. 15 per block in its correct place (5 if in the line out of order), plus up
//! to 30 for neatness (30 minus the worst deviation from the line in mm, floored at 0).

use super::{RefereeRules, Verdict};
use crate::block::{BlockColour, BlockState, polygon_gap_mm};

/// The total-least-squares line through points: centroid and unit direction.
fn fit_line(points: &[[f64; 2]]) -> ([f64; 2], [f64; 2]) {
    let n = points.len() as f64;
    let (mx, my) = points
        .iter()
        .fold((0.0, 0.0), |(a, b), p| (a + p[0] / n, b + p[1] / n));
    let (mut sxx, mut sxy, mut syy) = (0.0, 0.0, 0.0);
    for p in points {
        let (dx, dy) = (p[0] - mx, p[1] - my);
        sxx += dx * dx;
        sxy += dx * dy;
        syy += dy * dy;
    }
    // Principal axis of the 2x2 scatter matrix.
    let angle = 0.5 * (2.0 * sxy).atan2(sxx - syy);
    ([mx, my], [angle.cos(), angle.sin()])
}

pub(super) fn line_up(rules: &RefereeRules, fin: &[BlockState]) -> Verdict {
    let members: Vec<&BlockState> = fin.iter().filter(|b| rules.on_board(b)).collect();
    let max_score = 15 * BlockColour::ALL.len() as u32 + 30;
    let mut findings = Vec::new();
    if members.len() < 2 {
        findings.push(format!(
            "{} block(s) upright on the board: no line",
            members.len()
        ));
        return Verdict {
            success: false,
            score: 0,
            max_score,
            levels: None,
            findings,
        };
    }
    let pts: Vec<[f64; 2]> = members
        .iter()
        .map(|b| [b.centre().x, b.centre().y])
        .collect();
    let (c, d) = fit_line(&pts);
    let along = |p: &[f64; 2]| (p[0] - c[0]) * d[0] + (p[1] - c[1]) * d[1];
    let across = |p: &[f64; 2]| ((p[0] - c[0]) * -d[1] + (p[1] - c[1]) * d[0]).abs();
    let mut order: Vec<usize> = (0..members.len()).collect();
    order.sort_by(|&a, &b| along(&pts[a]).total_cmp(&along(&pts[b])));
    // Either end may be black: take the reading that puts more blocks in place.
    let correct = |ord: &[usize]| {
        ord.iter()
            .enumerate()
            .filter(|(k, i)| BlockColour::ALL.get(*k) == Some(&members[**i].colour))
            .count()
    };
    let reversed: Vec<usize> = order.iter().rev().copied().collect();
    if correct(&reversed) > correct(&order) {
        order = reversed;
    }
    let in_place = correct(&order) as u32;
    let present = members.len() as u32 - in_place;
    let worst_dev = pts.iter().map(across).fold(0.0f64, f64::max);
    let neat = (30.0 - worst_dev).floor().clamp(0.0, 30.0) as u32;
    let worst_gap = order
        .windows(2)
        .map(|w| {
            polygon_gap_mm(
                &members[w[0]].footprint(rules.block_mm),
                &members[w[1]].footprint(rules.block_mm),
            )
        })
        .fold(0.0f64, f64::max);
    let order_names: Vec<&str> = order.iter().map(|&i| members[i].colour.name()).collect();
    findings.push(format!(
        "line of {} ({}): {in_place} in place, worst gap {worst_gap:.1} mm, worst deviation {worst_dev:.1} mm",
        members.len(),
        order_names.join(", ")
    ));
    let complete = members.len() == BlockColour::ALL.len();
    if !complete {
        findings.push(format!(
            "{} of 8 blocks are upright on the board",
            members.len()
        ));
    }
    if worst_gap > rules.line_gap_mm {
        findings.push(format!(
            "neighbours {worst_gap:.1} mm apart, more than {} mm",
            rules.line_gap_mm
        ));
    }
    if worst_dev > rules.line_deviation_mm {
        findings.push(format!(
            "a centre is {worst_dev:.1} mm off the line, more than {} mm",
            rules.line_deviation_mm
        ));
    }
    Verdict {
        success: complete
            && in_place == members.len() as u32
            && worst_gap <= rules.line_gap_mm
            && worst_dev <= rules.line_deviation_mm,
        score: 15 * in_place + 5 * present + neat,
        max_score,
        levels: None,
        findings,
    }
}
