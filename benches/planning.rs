#![allow(clippy::unwrap_used)]
//! The planner's innermost work: is the arm at one pose clear of the blocks seen, and is a
//! whole joint move (51 sampled poses) clear. Every grasp and release plan runs thousands of
//! these, so they set how fast a headless task runs. And a whole pick search that finds
//! every way blocked: a planning step at a dead end runs a hundred of those.

use armlab::autonomy::clearance::{Holding, motion_is_clear, pose_is_clear};
use armlab::autonomy::motion::joint_move;
use armlab::autonomy::planner::{AccessRequest, Planner};
use armlab::autonomy::{Percept, SeenBlock};
use armlab::config::ArmConfig;
use armlab::kinematics::{Elbow, Target};
use armlab::vision::BlockColour;
use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;

/// Eight blocks on a ring 150 mm out, two of them stacked.
fn board() -> Percept {
    let blocks = (0..8)
        .map(|k| {
            let a = f64::from(k) * std::f64::consts::PI / 4.0;
            let level = if k % 4 == 0 { 2 } else { 1 };
            SeenBlock {
                color: BlockColour::ALL[k as usize],
                x_mm: 150.0 * a.cos(),
                y_mm: 150.0 * a.sin(),
                top_z_mm: 38.0 * f64::from(level),
                yaw_rad: 0.2,
                level,
                confidence: 1.0,
            }
        })
        .collect();
    Percept {
        time_s: 0.0,
        blocks,
    }
}

fn clearance(c: &mut Criterion) {
    let arm = ArmConfig::builtin();
    let kin = arm.kinematics();
    let p = board();
    let pose = |x: f64, y: f64, z: f64| {
        let s = kin
            .inverse(
                Target {
                    x_mm: x,
                    y_mm: y,
                    z_mm: z,
                },
                std::f64::consts::FRAC_PI_2,
                Elbow::Up,
                &[0.0; 6],
            )
            .unwrap();
        s.with_rest(&[0.0; 6])
    };
    // Above and between two blocks of the ring: the fingers pass close beside them.
    let above = pose(120.0, 50.0, 80.0);
    let nobody = |_: &SeenBlock| false;
    c.bench_function("planning/pose_is_clear_8_blocks", |b| {
        b.iter(|| pose_is_clear(&kin, black_box(&above), &p, 15.0, Holding::Nothing, &nobody))
    });
    let there = pose(-120.0, 50.0, 80.0);
    let m = joint_move(&above, &there, &arm.max_speed_rad_s(), 1.0);
    c.bench_function("planning/motion_is_clear_8_blocks", |b| {
        b.iter(|| motion_is_clear(&kin, black_box(&m), &p, 15.0, Holding::AT_TIP, &nobody))
    });
}

/// A block with a three-high stack touching it on one side and a block on the other: no
/// pitch, roll or approach height gets the fingers down to it.
fn blocked_pick(c: &mut Criterion) {
    let arm = ArmConfig::builtin();
    let planner = Planner {
        kin: arm.kinematics(),
        finger_past_tip_mm: 15.0,
    };
    let at = |color: BlockColour, x_mm: f64, y_mm: f64, level: u8| SeenBlock {
        color,
        x_mm,
        y_mm,
        top_z_mm: 38.0 * f64::from(level),
        yaw_rad: 0.0,
        level,
        confidence: 1.0,
    };
    let target = at(BlockColour::Red, 200.0, 0.0, 1);
    let mut blocks = vec![target];
    for level in 1..=3 {
        blocks.push(at(BlockColour::Blue, 200.0, 39.0, level));
        blocks.push(at(BlockColour::Green, 200.0, -39.0, level));
        blocks.push(at(BlockColour::Pink, 161.0, 0.0, level));
        blocks.push(at(BlockColour::Black, 239.0, 0.0, level));
    }
    let p = Percept {
        time_s: 0.0,
        blocks,
    };
    let heights: Vec<f64> = (1..=11).rev().map(|k| f64::from(k) * 10.0).collect();
    let tip = nalgebra::Vector3::new(200.0, 0.0, 19.0);
    let lifted = |s: &SeenBlock| s.color == BlockColour::Red;
    let search = || {
        planner.access(&AccessRequest {
            what: "the red block",
            tip,
            pitches_deg: &[90],
            search: true,
            heights_mm: &heights,
            min_height: &|pitch| planner.pick_approach_min_mm(pitch),
            roll_of: &|q| planner.roll_for_yaw(q, 0.0),
            clear: &|q| pose_is_clear(&planner.kin, q, &p, 15.0, Holding::Nothing, &lifted),
            hint: &[0.0; 6],
        })
    };
    assert!(search().is_err(), "the bench's pick must be blocked");
    c.bench_function("planning/blocked_pick_search", |b| {
        b.iter(|| black_box(search()))
    });
}

criterion_group!(benches, clearance, blocked_pick);
criterion_main!(benches);
