//! Seeded starting layouts for the five tasks and the teach-and-repeat holes, following
//! TASKS.md: blocks upright on the board inside the reach annulus, at random yaw, at least
//! 25 mm apart edge to edge unless stacked, stacks at most 3 high where a task allows them.
//! The same task and seed always give the same layout (ChaCha8, seeded per task).

use super::block::{BlockColour, polygon_gap_mm, square_corners};
use super::holes::Hole;
use super::layout::{Layout, PlacedBlock};
use super::task::TaskId;
use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Rules for generated layouts (TASKS.md's common rules; a user may change them).
#[derive(Debug, Clone, PartialEq)]
pub struct LayoutRules {
    /// Block edge, mm.
    pub block_mm: f64,
    /// Inner radius of the annulus block centres are drawn from, mm (the arm reaches from
    /// about 60 mm; the margin keeps a turned block clear of the base column).
    pub min_radius_mm: f64,
    /// Outer radius, mm (the arm reaches to about 300 mm).
    pub max_radius_mm: f64,
    /// Smallest edge-to-edge gap between piles, mm.
    pub min_gap_mm: f64,
    /// Tallest generated stack.
    pub max_stack: usize,
    /// Half the board's extent along x and y, mm: every block lies wholly on the board.
    pub board_half_mm: [f64; 2],
    /// Room kept between a block and the board's edge, mm.
    pub edge_margin_mm: f64,
}

impl Default for LayoutRules {
    fn default() -> Self {
        LayoutRules {
            block_mm: 38.0,
            min_radius_mm: 75.0,
            max_radius_mm: 290.0,
            min_gap_mm: 25.0,
            max_stack: 3,
            board_half_mm: [304.0, 301.5],
            edge_margin_mm: 5.0,
        }
    }
}

/// Why no layout could be made.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum LayoutError {
    /// The piles did not fit in the annulus with the required gaps.
    #[error(
        "could not place {piles} piles {gap_mm} mm apart in the annulus {min_mm}-{max_mm} mm after {tries} tries; widen the annulus or lower the gap"
    )]
    Crowded {
        /// Piles asked for.
        piles: usize,
        /// Required gap, mm.
        gap_mm: f64,
        /// Annulus inner radius, mm.
        min_mm: f64,
        /// Annulus outer radius, mm.
        max_mm: f64,
        /// Attempts made.
        tries: usize,
    },
}

/// One pile to place: its blocks from the bottom up.
type Pile = Vec<BlockColour>;

/// The starting layout for `task` from `seed`.
pub fn generate(task: TaskId, seed: u64, rules: &LayoutRules) -> Result<Layout, LayoutError> {
    // A per-task salt so task 3 and task 4 with the same seed differ.
    let salt = 0x9E37_79B9_7F4A_7C15u64.wrapping_mul(task as u64 + 1);
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ salt);
    let (piles, right_half_only) = match task {
        TaskId::PickPlace | TaskId::PickStack => (
            vec![
                vec![BlockColour::Red],
                vec![BlockColour::Green],
                vec![BlockColour::Blue],
            ],
            true,
        ),
        TaskId::LineUp | TaskId::StackHigh => {
            let mut colours = BlockColour::ALL.to_vec();
            colours.shuffle(&mut rng);
            (split_into_piles(&colours, rules.max_stack, &mut rng), false)
        }
        TaskId::Pyramid => {
            let n = rng.random_range(21..=24);
            let colours: Vec<BlockColour> = (0..n)
                .map(|_| BlockColour::ALL[rng.random_range(0..BlockColour::ALL.len())])
                .collect();
            (split_into_piles(&colours, rules.max_stack, &mut rng), false)
        }
        TaskId::Teach => (Vec::new(), false),
    };
    let blocks = place_piles(&piles, right_half_only, rules, &mut rng)?;
    let holes = if task == TaskId::Teach {
        generate_holes(&mut rng)
    } else {
        Vec::new()
    };
    Ok(Layout {
        task: Some(task),
        seed: Some(seed),
        blocks,
        holes,
    })
}

/// Splits blocks into piles of 1..=max_stack, at least one of them stacked.
fn split_into_piles(colours: &[BlockColour], max_stack: usize, rng: &mut ChaCha8Rng) -> Vec<Pile> {
    loop {
        let mut piles = Vec::new();
        let mut i = 0;
        while i < colours.len() {
            // Singles are the most common, as on a real table.
            let h = [1, 1, 2, 3][rng.random_range(0..4)].min(max_stack.max(1));
            let end = (i + h).min(colours.len());
            piles.push(colours[i..end].to_vec());
            i = end;
        }
        if max_stack < 2 || piles.iter().any(|p| p.len() > 1) {
            return piles;
        }
    }
}

fn place_piles(
    piles: &[Pile],
    right_half_only: bool,
    rules: &LayoutRules,
    rng: &mut ChaCha8Rng,
) -> Result<Vec<PlacedBlock>, LayoutError> {
    const TRIES: usize = 20_000;
    let half_diag = rules.block_mm / 2.0 * 2f64.sqrt();
    let mut placed: Vec<PlacedBlock> = Vec::new();
    let mut footprints: Vec<[[f64; 2]; 4]> = Vec::new();
    for pile in piles {
        let mut done = false;
        for _ in 0..TRIES {
            // Uniform over the annulus's area.
            let (r0, r1) = (rules.min_radius_mm, rules.max_radius_mm);
            let r = rng.random_range(r0 * r0..r1 * r1).sqrt();
            let a = rng.random_range(-std::f64::consts::PI..std::f64::consts::PI);
            let (x, y) = (r * a.cos(), r * a.sin());
            // "On the right half": the whole block right of the y axis, with room to spare so
            // its mirror image is well clear of it.
            if right_half_only && x < half_diag + rules.min_gap_mm / 2.0 {
                continue;
            }
            let yaws: Vec<f64> = pile
                .iter()
                .map(|_| rng.random_range(-45.0..45.0f64))
                .collect();
            let fps: Vec<_> = yaws
                .iter()
                .map(|&yaw| square_corners(x, y, yaw.to_radians(), rules.block_mm))
                .collect();
            let [bx, by] = rules.board_half_mm;
            let m = rules.edge_margin_mm;
            let on_board = fps
                .iter()
                .flatten()
                .all(|[cx, cy]| cx.abs() <= bx - m && cy.abs() <= by - m);
            if !on_board {
                continue;
            }
            let clear = fps.iter().all(|f| {
                footprints
                    .iter()
                    .all(|g| polygon_gap_mm(f, g) >= rules.min_gap_mm)
            });
            if !clear {
                continue;
            }
            for (level, (&colour, &yaw_deg)) in pile.iter().zip(&yaws).enumerate() {
                placed.push(PlacedBlock {
                    colour,
                    x_mm: round_01(x),
                    y_mm: round_01(y),
                    z_mm: rules.block_mm * (level as f64 + 0.5),
                    yaw_deg: round_01(yaw_deg),
                });
            }
            footprints.extend(fps);
            done = true;
            break;
        }
        if !done {
            return Err(LayoutError::Crowded {
                piles: piles.len(),
                gap_mm: rules.min_gap_mm,
                min_mm: rules.min_radius_mm,
                max_mm: rules.max_radius_mm,
                tries: TRIES,
            });
        }
    }
    Ok(placed)
}

/// Layouts are for people to read: a tenth of a millimetre or degree is plenty.
fn round_01(v: f64) -> f64 {
    (v * 10.0).round() / 10.0
}

/// Five holes, 48-54 mm across (room for the closed gripper's fingers, 42 mm across their
/// corners) and 10-20 mm deep, 100-175 mm from the base (where the tool can point straight
/// down into them), at least 90 mm apart.
fn generate_holes(rng: &mut ChaCha8Rng) -> Vec<Hole> {
    let mut holes: Vec<Hole> = Vec::new();
    while holes.len() < 5 {
        let r = rng.random_range(100.0..175.0f64);
        let a = rng.random_range(-std::f64::consts::PI..std::f64::consts::PI);
        let (x, y) = (round_01(r * a.cos()), round_01(r * a.sin()));
        if holes.iter().all(|h| (h.x_mm - x).hypot(h.y_mm - y) >= 90.0) {
            holes.push(Hole {
                x_mm: x,
                y_mm: y,
                diameter_mm: f64::from(rng.random_range(48u8..=54)),
                depth_mm: f64::from(rng.random_range(10u8..=20)),
            });
        }
    }
    holes
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn same_seed_same_layout_other_seed_other_layout() {
        let r = LayoutRules::default();
        let a = generate(TaskId::LineUp, 5, &r).unwrap();
        assert_eq!(a, generate(TaskId::LineUp, 5, &r).unwrap());
        assert_ne!(a.blocks, generate(TaskId::LineUp, 6, &r).unwrap().blocks);
        assert_ne!(a.blocks, generate(TaskId::StackHigh, 5, &r).unwrap().blocks);
    }

    #[test]
    fn a_crowded_annulus_is_an_error_not_a_hang() {
        let r = LayoutRules {
            min_radius_mm: 100.0,
            max_radius_mm: 110.0,
            ..LayoutRules::default()
        };
        let e = generate(TaskId::Pyramid, 1, &r).unwrap_err();
        assert!(e.to_string().contains("could not place"), "{e}");
    }
}
