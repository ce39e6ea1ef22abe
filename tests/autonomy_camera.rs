#![allow(clippy::unwrap_used, missing_docs)]
//! Tasks seen through the simulated camera and the detector, as `armlab task N --headless`
//! runs them.

use armlab::config::ArmConfig;
use armlab::rig::calibrate::CalibrationChoice;
use armlab::rig::headless::{HeadlessOutcome, HeadlessRun, HeadlessSetup, run_headless};
use armlab::sim::TaskId;
use std::path::PathBuf;

fn setup() -> HeadlessSetup {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("calibration");
    HeadlessSetup::load(&ArmConfig::builtin(), &dir).unwrap()
}

/// One look through the simulated camera and the detector at `blocks` laid out on the
/// pyramid's board (layout seed `seed`), the arm standing at its start pose.
fn look_at(seed: u64, blocks: Vec<armlab::sim::PlacedBlock>) -> armlab::autonomy::Percept {
    use armlab::rig::headless::Rig;
    let run = HeadlessRun::fault_free(TaskId::Pyramid, seed, 10.0);
    let layout = armlab::sim::Layout {
        task: Some(TaskId::Pyramid),
        seed: Some(seed),
        blocks,
        holes: Vec::new(),
    };
    let mut rig = Rig::with_layout(&setup(), &run, &layout).unwrap();
    rig.clock.advance(0.2);
    rig.look().unwrap()
}

/// Runs `task` on board `seed` headless through the camera for up to `max_s` simulated
/// seconds; the outcome and the progress lines.
fn run_logged(task: TaskId, seed: u64, max_s: f64) -> (HeadlessOutcome, Vec<String>) {
    run_logged_as(HeadlessRun::fault_free(task, seed, max_s))
}

/// [`run_logged`] through the simulator's exact camera calibration: for the courses of a
/// board recorded that way (a calibration made from the frames is off by a fraction of a
/// millimetre, enough to send a run another way on some boards).
fn run_logged_exact(task: TaskId, seed: u64, max_s: f64) -> (HeadlessOutcome, Vec<String>) {
    run_logged_as(HeadlessRun {
        camera_calibration: CalibrationChoice::Truth,
        ..HeadlessRun::fault_free(task, seed, max_s)
    })
}

fn run_logged_as(run: HeadlessRun) -> (HeadlessOutcome, Vec<String>) {
    let mut log = Vec::new();
    let o = run_headless(&setup(), &run, |t| log.push(t.to_string())).unwrap();
    (o, log)
}

/// Task 2, seed 6: the green block stands 79 mm from the base, where the arm standing up at
/// the look pose hides it from the camera; the task looks again with the arm leaning aside,
/// finds it and succeeds.
#[test]
fn a_block_the_arm_hides_is_found_by_looking_again_leaning_aside() {
    let (o, log) = run_logged(TaskId::PickStack, 6, 120.0);
    assert!(
        log.iter()
            .any(|t| t.contains("green block is not seen: looking again")),
        "{log:#?}"
    );
    assert!(o.report.success, "{}\n{log:#?}", o.report);
}

/// `armlab task 1 --headless` with 1 % of the servos' reply bytes corrupted and a noisier
/// camera: the task still succeeds, and the report says what the faults did to the bus.
#[test]
fn task_1_rides_out_bus_faults_and_camera_noise_and_reports_them() {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_armlab"))
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .args(["task", "1", "--headless", "--seed", "2"])
        .args(["--fault-rate", "0.01", "--camera-noise", "4"])
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(stdout.contains("SUCCESS"), "{stdout}");
    let bus = stdout
        .lines()
        .find(|l| l.trim_start().starts_with("bus:"))
        .unwrap_or_else(|| panic!("no bus line: {stdout}"));
    let count = |what: &str| -> u64 {
        let words: Vec<&str> = bus.split([':', ',']).map(str::trim).collect();
        words
            .iter()
            .find_map(|w| w.strip_suffix(what).map(|n| n.trim().parse().unwrap()))
            .unwrap_or_else(|| panic!("no {what} in {bus}"))
    };
    assert!(count("bad replies") > 100, "{bus}");
    assert!(count("retries") > 100, "{bus}");
}

/// A pyramid's bottom row as the camera sees it: six touching blocks of six colours laid out
/// from 85 mm to 285 mm from the base. Depth sees them as one top face, which only their
/// colours split; its inner end touches the arm standing at the look pose. Each block is
/// found where it stands (before, the face beside the arm was judged by each colour's share
/// of the whole row, and the whole row was dropped).
#[test]
fn a_row_of_touching_blocks_reaching_the_arm_is_seen_block_by_block() {
    use armlab::sim::{BlockColour, PlacedBlock};
    let theta = 60f64.to_radians();
    let colours = [
        BlockColour::Pink,
        BlockColour::Green,
        BlockColour::Orange,
        BlockColour::Yellow,
        BlockColour::Blue,
        BlockColour::Red,
    ];
    let blocks: Vec<PlacedBlock> = colours
        .iter()
        .enumerate()
        .map(|(k, &colour)| {
            let r = 285.0 - 40.0 * k as f64;
            PlacedBlock {
                colour,
                x_mm: r * theta.cos(),
                y_mm: r * theta.sin(),
                z_mm: 19.0,
                yaw_deg: 60.0,
            }
        })
        .collect();
    let seen = look_at(1, blocks.clone());
    for b in &blocks {
        let found = seen.blocks.iter().find(|s| {
            BlockColour::ALL[s.color.index()] == b.colour
                && s.distance_xy(b.x_mm, b.y_mm) < 5.0
                && s.level == 1
        });
        assert!(
            found.is_some(),
            "{:?} not seen where it stands: {seen:#?}",
            b.colour
        );
    }
}

/// A pyramid's second row (blue, pink, green, black, blue) on its first, as task 5 seed 1
/// builds it, and two green blocks side by side on the board. Depth sees each row, and the
/// green pair, as one top face. Each block is found where it stands (before, the face's two
/// blue blocks were one blue region and only one of them was reported, and the green pair
/// was one region too long to be a block and was not reported at all).
#[test]
fn blocks_of_one_colour_sharing_a_face_are_each_seen() {
    use armlab::sim::{BlockColour, PlacedBlock};
    let at = |colour, x_mm, y_mm, z_mm| PlacedBlock {
        colour,
        x_mm,
        y_mm,
        z_mm,
        yaw_deg: 0.0,
    };
    use BlockColour::*;
    let first = [Black, Red, Pink, Orange, Yellow, Violet];
    let mut blocks: Vec<PlacedBlock> = first
        .iter()
        .enumerate()
        .map(|(k, &c)| at(c, 85.0 + 40.0 * k as f64, 0.0, 19.0))
        .collect();
    let second = [Blue, Pink, Green, Black, Blue];
    let row: Vec<PlacedBlock> = second
        .iter()
        .enumerate()
        .map(|(k, &c)| at(c, 105.0 + 40.0 * k as f64, 0.0, 57.0))
        .collect();
    let pair = [
        at(Green, -150.0, 150.0, 19.0),
        at(Green, -110.5, 150.0, 19.0),
    ];
    blocks.extend(row.iter().copied());
    blocks.extend(pair.iter().copied());
    let seen = look_at(1, blocks);
    for (b, level) in row
        .iter()
        .map(|b| (b, 2))
        .chain(pair.iter().map(|b| (b, 1)))
    {
        let found = seen.blocks.iter().find(|s| {
            BlockColour::ALL[s.color.index()] == b.colour
                && s.distance_xy(b.x_mm, b.y_mm) < 5.0
                && s.level == level
        });
        assert!(
            found.is_some(),
            "{:?} at ({}, {}) not seen there: {seen:#?}",
            b.colour,
            b.x_mm,
            b.y_mm
        );
    }
}

/// A pyramid's first row reaching the arm's base (task 5 seed 2's, 85 to 285 mm out at
/// 60 deg) and the first block of its second row on it. Depth joins the row to the arm
/// standing at the look pose; the row is kept as blocks beside the arm, and the block on it
/// is seen too (before, the block on top was taken for fingers holding the row, and the
/// whole row and the block were dropped as the arm).
#[test]
fn a_block_on_a_row_that_reaches_the_arm_is_seen() {
    use armlab::sim::{BlockColour, PlacedBlock};
    let theta = 60f64.to_radians();
    let at = |colour, r_mm: f64, z_mm| PlacedBlock {
        colour,
        x_mm: r_mm * theta.cos(),
        y_mm: r_mm * theta.sin(),
        z_mm,
        yaw_deg: 60.0,
    };
    use BlockColour::*;
    let mut blocks: Vec<PlacedBlock> = [Violet, Blue, Yellow, Orange, Green, Pink]
        .iter()
        .enumerate()
        .map(|(k, &c)| at(c, 85.0 + 40.0 * k as f64, 19.0))
        .collect();
    let on_top = at(Green, 105.0, 57.0);
    blocks.push(on_top);
    let seen = look_at(2, blocks.clone());
    let found = |b: &PlacedBlock, level: u8| {
        seen.blocks.iter().any(|s| {
            BlockColour::ALL[s.color.index()] == b.colour
                && s.distance_xy(b.x_mm, b.y_mm) < 5.0
                && s.level == level
        })
    };
    assert!(found(&on_top, 2), "the block on the row: {seen:#?}");
    // The row's outer blocks stand clear of the one on top.
    for b in &blocks[2..6] {
        assert!(found(b, 1), "{:?} of the row: {seen:#?}", b.colour);
    }
}

/// On task 5's board 29, at 34.8 s, a descent is stopped high by a block beside the one
/// it goes for; the fingers, closing there, wedge the block's top edge and push the arm up.
/// They are opened again before the servos, held against it, trip their overload alarm (a
/// tenth of a second; without the check the elbow trips at 35.0 s). (Until this stop, task
/// 3's board 13 with bus faults showed it; since moves cruise at their peak speed that run
/// takes another way; through a calibration made from the frames this board also does, so
/// it runs through the exact one.)
#[test]
fn fingers_that_wedge_a_block_and_push_the_arm_up_are_opened_before_a_servo_trips() {
    let (o, log) = run_logged_exact(TaskId::Pyramid, 29, 36.0);
    assert!(
        log.iter()
            .any(|t| t.contains("closing the fingers pushed the arm")),
        "{log:#?}"
    );
    let why = o.report.abort_reason.clone().unwrap_or_default();
    assert!(!why.contains("overload"), "{why}\n{log:#?}");
}

/// On task 5's board 14 the second block of the bottom row comes down 2 mm beside the first
/// (the row's planned gap). rapier's speculative contacts reach 2 mm, and the held block,
/// tied to a palm that jitters with the servos, pushed the first one 6.6 mm along the row
/// (to (144.3, 253.1)): a gap of 8 mm that no later look noticed, and the referee counted
/// one level fewer. The held block now pushes only what it touches.
#[test]
fn a_block_put_down_beside_the_first_of_a_row_leaves_it_in_place() {
    let (o, log) = run_logged(TaskId::Pyramid, 14, 9.0);
    assert!(
        log.iter().any(|t| t.contains("blue placed")),
        "the second block should be down by now: {log:#?}"
    );
    // Where the first (green) block was put down: slot 1, at (142.5, 246.8).
    let green = o
        .report
        .blocks
        .iter()
        .filter(|b| b.colour == armlab::sim::BlockColour::Green)
        .map(|b| (b.x_mm - 142.5).hypot(b.y_mm - 246.8))
        .fold(f64::INFINITY, f64::min);
    assert!(
        green < 1.5,
        "the first block is {green:.1} mm off its place\n{log:#?}"
    );
}

/// On task 5's board 13 the last block for the top lies 78 mm from the base, where the
/// upright arm at the look pose hides it: with no block seen for the last slot, the arm looks
/// again leaning aside, finds it and finishes the pyramid (it gave up there).
#[test]
fn the_last_block_beside_the_base_is_found_leaning_aside_before_giving_up() {
    let (o, log) = run_logged(TaskId::Pyramid, 13, 200.0);
    assert!(
        log.iter()
            .any(|t| t.contains("no block left to put in slot 21 of 21: looking again")),
        "{log:#?}"
    );
    assert!(o.report.success, "{:?}\n{log:#?}", o.report.abort_reason);
}

/// A move that runs into a block stops before the servos stall: on the way (the move stops
/// and backs off the way it came), at the top of a descent that starts pressed (it lifts
/// straight up first), or on the way down (it grasps or lets go where it touched). Stalled,
/// the servos trip their overload alarm within a tenth of a second. Task 4's boards 2 and 11
/// once ran into blocks; since the arm pauses 80 mm above a block rather than 110 they take
/// other courses. On task 3's board 38 the first descent to a place touches 24 mm early
/// (shoulder load 100 %) and lets the block go there.
#[test]
fn a_move_that_runs_into_a_block_backs_off_before_a_servo_trips() {
    let (o, log) = run_logged(TaskId::LineUp, 38, 30.0);
    assert!(
        log.iter()
            .any(|t| t.contains("on the way to the block") || t.contains("mm early")),
        "{log:#?}"
    );
    let why = o.report.abort_reason.clone().unwrap_or_default();
    assert!(!why.contains("overload"), "{why}\n{log:#?}");
}

/// On task 5's board 14 a black block stands 100 mm from the base, where the arm at the
/// look pose hides it, under the bottom row's last slot. A block put down there lands on it,
/// off its place, and is moved off; the black block, found once the slot is clear, is moved
/// out of the way, and the row is finished before the second level starts (at an earlier
/// stop's course of this board, block after block was put down on it until the task gave
/// up). Which slot it is under depends on where the row's blocks land: it was the fifth
/// while the arm paused 110 mm above each block, and is the sixth since it pauses 80 mm
/// above. Through the exact calibration: with one made from the frames the board takes
/// another course.
#[test]
fn a_block_the_arm_hides_under_a_slot_is_found_and_cleared() {
    let (o, log) = run_logged_exact(TaskId::Pyramid, 14, 45.0);
    let off = log
        .iter()
        .position(|t| t.contains("to slot 6 (level 1)"))
        .and_then(|at| {
            log[at..]
                .iter()
                .position(|t| t.contains("off its place") || t.contains("off its target"))
                .map(|k| at + k)
        })
        .unwrap_or_else(|| panic!("the sixth slot's block should land off it: {log:#?}"));
    let cleared = log[off..]
        .iter()
        .position(|t| t.contains("move black out of the way"))
        .map(|k| off + k)
        .unwrap_or_else(|| panic!("{log:#?}"));
    let filled = log[cleared..]
        .iter()
        .position(|t| t.contains("to slot 6 (level 1)"))
        .map(|k| cleared + k)
        .unwrap_or_else(|| panic!("slot 6 filled after the black block: {log:#?}"));
    assert!(
        log[filled..]
            .iter()
            .any(|t| t.contains("placed") && t.contains("check release -> plan")),
        "{log:#?}"
    );
    assert!(
        log[filled..]
            .iter()
            .any(|t| t.contains("to slot 7 (level 2)")),
        "{log:#?}"
    );
    // Not given up before the time allowed.
    let why = o.report.abort_reason.clone().unwrap_or_default();
    assert!(why.starts_with("out of time"), "{why}\n{log:#?}");
}
