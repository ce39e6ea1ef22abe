//! The block detector on walls being built (task 5's pyramid, level by level): rows of blocks
//! 2 mm apart, each upper block across the joint of two below, often of the same colour as
//! one of them. The blocks on top of a wall must be seen where they are: a block seen a few
//! millimetres towards a neighbour is put back on a place that is not free, and the block
//! put down next to it pushes it.
//!
//! Walls radially out from the base all round the board, their colours drawn (seeded) from
//! three, so that an upper block stands over one of its own colour on most walls; each wall
//! built to a seeded number of blocks in the pyramid's build order (the bottom row, then each
//! row from its outer end inwards). Settled as `armlab sim render` does, seen by the simulated
//! Kinect with the arm taken out of the picture, and detected with the simulator's own
//! calibration and no exclusion round the base (as `armlab detect --no-arm`): the detector
//! drops whatever touches the arm ("Perception" in the README), and a wall whose inner end
//! touches the base column in the camera's view would go with it, which is another test's
//! business.

#![allow(clippy::unwrap_used)]

mod support;

use armlab::sim::camera::calibration::true_calibration;
use armlab::sim::{BlockColour, Layout, PlacedBlock, SceneView, SimConfig, SimKinect};
use armlab::vision::{BoardRegion, ColorsConfig, Detector};
use std::path::Path;
use support::sim_drive::Driver;

const BLOCK_MM: f64 = 38.0;
const SPACING_MM: f64 = BLOCK_MM + 2.0;
const WALL_CENTRE_MM: f64 = 185.0;
/// As the other detector tests: a top block's centre within 3 mm of the truth.
const MAX_XY_MM: f64 = 3.0;

/// A block of a wall: along the wall (mm from the base axis) and its level (1 = bottom).
#[derive(Debug, Clone, Copy)]
struct WallBlock {
    along_mm: f64,
    level: u8,
}

/// The pyramid's slots in build order, bottom row first, each upper row from its outer end.
fn build_order() -> Vec<WallBlock> {
    let mut out = Vec::new();
    for level in 0..4u8 {
        let n = 6 - usize::from(level);
        for i in (0..n).rev() {
            let along = WALL_CENTRE_MM + (i as f64 - (n as f64 - 1.0) / 2.0) * SPACING_MM;
            out.push(WallBlock {
                along_mm: along,
                level: level + 1,
            });
        }
    }
    out
}

/// A small seeded generator (the test's own, so the walls do not change with the
/// simulator's random streams).
struct Lcg(u64);

impl Lcg {
    fn next(&mut self) -> u64 {
        self.0 = self
            .0
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        self.0 >> 33
    }
}

/// Wall `k` of `n`: its direction, how many of its blocks are down, and their colours.
fn wall(k: u64, n: u64) -> (f64, Vec<(WallBlock, BlockColour)>) {
    let mut rng = Lcg(k * 7919 + 17);
    let theta = -std::f64::consts::PI + (k as f64 + 0.5) * std::f64::consts::TAU / n as f64;
    let palette = [BlockColour::Orange, BlockColour::Violet, BlockColour::Red];
    let slots = build_order();
    // The bottom row and at least one block above it, up to the third row's first.
    let count = 7 + (rng.next() % 9) as usize;
    let blocks = slots
        .into_iter()
        .take(count)
        .map(|s| (s, palette[(rng.next() % 3) as usize]))
        .collect();
    (theta, blocks)
}

fn layout(theta: f64, blocks: &[(WallBlock, BlockColour)]) -> Layout {
    let (c, s) = (theta.cos(), theta.sin());
    Layout {
        task: None,
        seed: None,
        blocks: blocks
            .iter()
            .map(|(b, colour)| PlacedBlock {
                colour: *colour,
                x_mm: c * b.along_mm,
                y_mm: s * b.along_mm,
                z_mm: BLOCK_MM / 2.0 + BLOCK_MM * f64::from(b.level - 1),
                yaw_deg: theta.to_degrees(),
            })
            .collect(),
        holes: Vec::new(),
    }
}

#[test]
fn the_blocks_on_top_of_a_wall_are_seen_where_they_stand() {
    let cfg = SimConfig::builtin();
    let colors =
        ColorsConfig::load_from_dir(&Path::new(env!("CARGO_MANIFEST_DIR")).join("calibration"))
            .unwrap();
    let mut region = BoardRegion::from_params(&colors.board);
    region.base.radius_mm = 0.0;
    let det = Detector::new(&true_calibration(&cfg), &colors, &region, 640, 480).unwrap();
    let walls = 24u64;
    let mut report = String::new();
    let (mut judged, mut over_own_colour, mut bad) = (0, 0, 0);
    for k in 0..walls {
        let (theta, blocks) = wall(k, walls);
        let mut d = Driver::new();
        d.world.load_layout(&layout(theta, &blocks));
        d.world.settle(2.0);
        let mut kinect = SimKinect::new(&cfg, k + 1);
        let truth = d.world.blocks();
        let without_arm = SceneView {
            blocks: &truth,
            arm: &[],
            holes: &[],
        };
        let frame = kinect.render(&without_arm, d.world.time_s());
        let found = det.detect(&frame).unwrap();
        let at = |b: &armlab::sim::BlockState| b.pose.translation.vector;
        for b in &truth {
            let level = ((at(b).z - BLOCK_MM / 2.0) / BLOCK_MM).round() as i32 + 1;
            // On top: no block a level up covers any of it.
            let covered = truth.iter().any(|o| {
                let up = ((at(o).z - at(b).z) / BLOCK_MM).round() as i32 == 1;
                up && (at(o).x - at(b).x).hypot(at(o).y - at(b).y) < BLOCK_MM
            });
            if covered || level < 2 {
                continue;
            }
            // Two blocks of one colour touching in a row are one region of it, cut in two
            // by length; where a block a level up hides part of one, the cut falls off the
            // other's middle. Not this test's business.
            let beside_own = truth.iter().any(|o| {
                let same_level = (at(o).z - at(b).z).abs() < 1.0;
                let d = (at(o).x - at(b).x).hypot(at(o).y - at(b).y);
                same_level && o.colour == b.colour && d > 1.0 && d < BLOCK_MM + 6.0
            });
            if beside_own {
                report.push_str(&format!(
                    "wall {k}: {:?} level {level} at ({:.1}, {:.1}) not judged: one of its colour beside it\n",
                    b.colour,
                    at(b).x,
                    at(b).y
                ));
                continue;
            }
            judged += 1;
            let below_same = truth.iter().any(|o| {
                let down = ((at(b).z - at(o).z) / BLOCK_MM).round() as i32 == 1;
                down && o.colour == b.colour
                    && (at(o).x - at(b).x).hypot(at(o).y - at(b).y) < BLOCK_MM
            });
            over_own_colour += usize::from(below_same);
            let seen = found
                .iter()
                .filter(|f| f.color == b.colour && i32::from(f.level) == level)
                .map(|f| (f.world_mm[0] - at(b).x).hypot(f.world_mm[1] - at(b).y))
                .fold(f64::INFINITY, f64::min);
            let line = format!(
                "wall {k} ({:.0} deg): {:?} level {level} at ({:.1}, {:.1}){}: seen {seen:.1} mm off\n",
                theta.to_degrees(),
                b.colour,
                at(b).x,
                at(b).y,
                if below_same {
                    ", over its own colour"
                } else {
                    ""
                }
            );
            if seen > MAX_XY_MM {
                bad += 1;
                report.push_str("BAD ");
            }
            report.push_str(&line);
        }
    }
    println!("{report}");
    // The walls themselves: enough upper blocks, many over one of their own colour.
    assert!(judged >= 30, "{judged} blocks judged\n{report}");
    assert!(
        over_own_colour >= 8,
        "{over_own_colour} over their own colour\n{report}"
    );
    assert_eq!(bad, 0, "{bad} of {judged} seen off\n{report}");
}
