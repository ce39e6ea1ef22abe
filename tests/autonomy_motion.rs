//! The task state machine, grasp and release planning and the five tasks' goal logic on the
//! simulated arm and physics, with the detector replaced by exact eyes (the simulator's block
//! poses turned into percepts). This separates the motion and task logic from the detector's
//! accuracy; `autonomy_camera.rs` runs the real thing through the camera.

#![allow(clippy::unwrap_used)]

use armlab::autonomy::{Percept, SeenBlock};
use armlab::clock::Clock;
use armlab::config::ArmConfig;
use armlab::rig::headless::{HeadlessRun, HeadlessSetup, LookError, Rig, run_headless_with_eyes};
use armlab::sim::TaskId;
use armlab::vision::BlockColour;
use std::path::PathBuf;

fn setup() -> HeadlessSetup {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("calibration");
    HeadlessSetup::load(&ArmConfig::builtin(), &dir).unwrap()
}

/// Exact eyes: the top faces of the blocks the camera could see (not held, not hidden).
fn oracle(rig: &mut Rig) -> Result<Percept, LookError> {
    let w = rig.world.lock().unwrap();
    let held = w.held_block();
    let blocks = w.blocks();
    let seen = blocks
        .iter()
        .enumerate()
        .filter(|(i, _)| Some(*i) != held)
        // The camera's board region: blocks knocked off the board are not seen.
        .filter(|(_, b)| {
            b.centre().z > 0.0 && b.centre().x.abs() < 304.0 && b.centre().y.abs() < 301.0
        })
        .map(|(_, b)| {
            let c = b.centre();
            let level = ((c.z - 19.0) / 38.0).round().max(0.0) as u8 + 1;
            SeenBlock {
                color: BlockColour::ALL[b.colour as usize],
                x_mm: c.x,
                y_mm: c.y,
                top_z_mm: c.z + 19.0,
                yaw_rad: armlab::autonomy::planner::wrap_quarter(b.yaw_rad()),
                level,
                confidence: 1.0,
            }
        })
        // Hidden blocks: another block's centre is right above.
        .collect::<Vec<_>>();
    let visible = seen
        .iter()
        .filter(|b| {
            !seen
                .iter()
                .any(|o| o.distance_xy(b.x_mm, b.y_mm) < 25.0 && o.top_z_mm > b.top_z_mm + 20.0)
        })
        .copied()
        .collect();
    Ok(Percept {
        time_s: rig.clock.now_s(),
        blocks: visible,
    })
}

/// Exact eyes that, when `shaded`, do not see the blocks within 110 mm of the base axis
/// (where the arm standing at the look pose hides them).
fn shaded_beside_the_base(rig: &mut Rig, shaded: bool) -> Result<Percept, LookError> {
    let mut p = oracle(rig)?;
    p.blocks.retain(|b| !shaded || b.x_mm.hypot(b.y_mm) > 110.0);
    Ok(p)
}

fn run(task: TaskId, seed: u64) -> armlab::rig::headless::HeadlessOutcome {
    let run = HeadlessRun::fault_free(task, seed, 400.0);
    run_headless_with_eyes(&setup(), &run, &mut oracle, |t| eprintln!("{t}")).unwrap()
}

#[test]
fn task_1_with_exact_eyes() {
    let o = run(TaskId::PickPlace, 1);
    println!("{}", o.report);
    assert!(o.report.success, "{}", o.report);
}

#[test]
fn task_2_with_exact_eyes() {
    let o = run(TaskId::PickStack, 1);
    println!("{}", o.report);
    assert!(o.report.success, "{}", o.report);
}

#[test]
fn task_3_with_exact_eyes() {
    let o = run(TaskId::LineUp, 4);
    println!("{}", o.report);
    assert!(o.report.success, "{}", o.report);
}

#[test]
fn task_4_with_exact_eyes() {
    let o = run(TaskId::StackHigh, 1);
    println!("{}", o.report);
    assert!(o.report.success, "{}", o.report);
}

#[test]
fn task_5_with_exact_eyes() {
    // Seed 1's board of 24 blocks: all six levels, under the 210 s the issue asks for.
    let o = run(TaskId::Pyramid, 1);
    println!("{}", o.report);
    assert_eq!(o.report.levels, Some(6), "{}", o.report);
    assert!(o.report.success && o.report.sim_s < 210.0, "{}", o.report);
}

/// Fails if any transition's reason tells of a servo's overload alarm.
fn assert_no_servo_fault(reasons: &[String]) {
    assert!(
        !reasons.iter().any(|r| r.contains("overload")),
        "a servo tripped: {reasons:#?}"
    );
}

/// Runs `run`'s task on `layout` for up to `max_s` simulated seconds with exact eyes that
/// do not see the black blocks; the reasons of its transitions.
fn reasons_blind_to_black(
    setup: &HeadlessSetup,
    run: &HeadlessRun,
    layout: &armlab::sim::Layout,
    max_s: f64,
) -> Vec<String> {
    let rig = Rig::with_layout(setup, run, layout).unwrap();
    let mut blind = |rig: &mut Rig| {
        let mut p = oracle(rig)?;
        p.blocks.retain(|b| b.color != BlockColour::Black);
        Ok(p)
    };
    let logic = armlab::autonomy::logic_for(run.task).unwrap();
    let o = armlab::rig::headless::run_logic(setup, rig, logic, max_s, &mut blind, |_| ()).unwrap();
    o.log.into_iter().map(|t| t.reason).collect()
}

#[test]
fn a_descent_that_touches_an_unseen_block_stops_and_lets_go_there_without_a_servo_fault() {
    let setup = setup();
    let run = HeadlessRun::fault_free(TaskId::PickPlace, 1, 60.0);
    // Where the first block goes: a clean run shows it.
    let clean = run_headless_with_eyes(&setup, &run, &mut oracle, |_| ()).unwrap();
    let first = clean.report.blocks[0];
    // The same layout with a black block standing there that the eyes do not see.
    let mut layout = armlab::sim::generate(run.task, run.seed, &Default::default()).unwrap();
    assert_eq!(layout.blocks[0].colour, first.colour);
    layout.blocks.push(armlab::sim::PlacedBlock {
        colour: armlab::sim::BlockColour::Black,
        x_mm: first.x_mm,
        y_mm: first.y_mm,
        z_mm: 19.0,
        yaw_deg: first.yaw_deg,
    });
    let reasons = reasons_blind_to_black(&setup, &run, &layout, 60.0);
    assert!(
        reasons
            .iter()
            .any(|r| r.contains("touched") && r.contains("letting go there")),
        "the first release should have touched the unseen block: {reasons:#?}"
    );
    assert_no_servo_fault(&reasons);
}

#[test]
fn a_stack_between_the_base_and_a_far_block_is_moved_aside_first() {
    // Task 4, seed 19: the black block lies 284 mm out, reachable only with the gripper
    // tilted low, and a two-block stack stands on the line from the base to it.
    let o = run(TaskId::StackHigh, 19);
    let reasons: Vec<&str> = o.log.iter().map(|t| t.reason.as_str()).collect();
    assert!(
        reasons
            .iter()
            .any(|r| r.contains("aside: it stands in the way to the black block")),
        "{reasons:#?}"
    );
    assert!(o.report.success, "{}", o.report);
}

#[test]
#[ignore]
fn reach_table() {
    use armlab::autonomy::planner::{AccessRequest, Planner};
    use nalgebra::Vector3;
    let kin = ArmConfig::builtin().kinematics();
    let p = Planner {
        kin,
        finger_past_tip_mm: 15.0,
    };
    for level in 1..=8 {
        let z = 19.0 + 38.0 * (level as f64 - 1.0) + 1.0;
        let mut line = format!("L{level} z{z:>4.0}:");
        for r in (60..=300).step_by(20) {
            let mut ok = Vec::new();
            for pitch in (0..=90).step_by(5) {
                if p.access(&AccessRequest {
                    what: "x",
                    tip: Vector3::new(r as f64, 0.0, z),
                    pitches_deg: &[pitch],
                    search: false,
                    heights_mm: &[30.0],
                    min_height: &|_| 0.0,
                    roll_of: &|_| 0.0,
                    clear: &|_| true,
                    hint: &[0.0; 6],
                })
                .is_ok()
                {
                    ok.push(pitch);
                }
            }
            let s = match (ok.first(), ok.last()) {
                (Some(a), Some(b)) => format!("{a}-{b}"),
                _ => "-".into(),
            };
            line.push_str(&format!(" {r}:{s:>6}"));
        }
        println!("{line}");
    }
}

/// Survey (`SURVEY_LOG=1` for the transitions): `SURVEY_TASK=2 SURVEY_SEEDS=1-20 cargo test --release --test autonomy_motion survey -- --ignored --nocapture`
#[test]
#[ignore]
fn survey() {
    let task = TaskId::from_number(
        std::env::var("SURVEY_TASK")
            .ok()
            .and_then(|v| v.parse().ok())
            .unwrap_or(1),
    )
    .unwrap();
    let seeds = std::env::var("SURVEY_SEEDS").unwrap_or_else(|_| "1-10".into());
    let (a, b) = seeds
        .split_once('-')
        .map(|(a, b)| (a.parse::<u64>().unwrap(), b.parse::<u64>().unwrap()))
        .unwrap();
    let mut ok = 0;
    for seed in a..=b {
        let runcfg = HeadlessRun::fault_free(task, seed, 400.0);
        // SURVEY_LOG=1 prints every transition.
        let log = std::env::var("SURVEY_LOG").is_ok();
        let o = run_headless_with_eyes(&setup(), &runcfg, &mut oracle, |t| {
            if log {
                println!("{t}");
            }
        })
        .unwrap();
        let r = &o.report;
        ok += r.success as u32;
        println!(
            "seed {seed:>3}: {} score {:>3} levels {:?} t {:>6.1} s coll {:>2}/{} {}",
            if r.success { "OK  " } else { "FAIL" },
            r.score,
            r.levels,
            r.sim_s,
            r.collisions.with_blocks,
            r.collisions.with_board,
            r.abort_reason.clone().unwrap_or_default()
        );
    }
    println!("{ok} of {} succeeded", b - a + 1);
}

#[test]
fn blocks_the_camera_loses_beside_the_base_are_still_gone_round() {
    // The camera above does not see blocks within 110 mm of the base axis after its first
    // look (the arm at the look pose stands over them): the line of task 3 runs 86-90 mm
    // from the base, so its blocks drop out of sight as they are put down. The runner keeps
    // them from earlier looks, with the yaw their places gave them, so that the arm's ways
    // go round them as if it saw them.
    let setup = setup();
    let run = HeadlessRun::fault_free(TaskId::LineUp, 20, 200.0);
    let mut shaded = |rig: &mut Rig| {
        let first_look = rig.clock.now_s() < 1.0;
        shaded_beside_the_base(rig, !first_look)
    };
    let o = run_headless_with_eyes(&setup, &run, &mut shaded, |_| ()).unwrap();
    println!("{}", o.report);
    assert!(o.report.success, "{}", o.report);
    // No more brushes with blocks than with the whole board in sight.
    let seeing = run_headless_with_eyes(&setup, &run, &mut oracle, |_| ()).unwrap();
    assert!(
        o.report.collisions.with_blocks <= seeing.report.collisions.with_blocks,
        "{}\nin full sight: {}",
        o.report,
        seeing.report
    );
}

#[test]
fn a_relayed_block_is_picked_up_again_straight_from_above_its_spot() {
    // Task 3, seed 1: blocks far out are picked up tilted and cannot be put in the line as
    // held; each goes to a relay spot first. Once it is down there as planned, the arm takes
    // it up again at once (no swing to the look pose and back), and the line still comes out
    // right: the release at the line is checked by a look as every other.
    use armlab::autonomy::State;
    let o = run(TaskId::LineUp, 1);
    let mut straight_on = 0;
    for (i, t) in o.log.iter().enumerate() {
        if !(t.from == State::Retreat && t.to == State::MoveToPreGrasp) {
            continue;
        }
        assert!(t.reason.contains("picking the block up again there"), "{t}");
        let leg = o.log[..i]
            .iter()
            .rposition(|u| u.from == State::Plan)
            .unwrap();
        assert!(
            o.log[leg].reason.contains("relay spot first"),
            "{}",
            o.log[leg]
        );
        assert!(
            o.log[leg..i]
                .iter()
                .all(|u| u.to != State::CheckRelease && u.to != State::Detect),
            "{:#?}",
            &o.log[leg..=i]
        );
        straight_on += 1;
    }
    assert!(straight_on > 0, "no relay went straight on: {:#?}", o.log);
    assert!(o.report.success, "{}", o.report);
    // Every placement in the line was looked at.
    let checked = o
        .log
        .iter()
        .filter(|t| t.from == State::CheckRelease && t.reason.contains("placed"))
        .count();
    assert!(checked >= 8, "{checked} releases checked");
}

#[test]
fn a_block_put_down_where_the_upright_arm_hides_it_is_looked_for_leaning_aside() {
    // Task 3, seed 20: the line runs 86-90 mm from the base axis. Here the camera does not
    // see blocks within 110 mm of it while the arm stands upright at the look pose (it
    // stands over them); leaning aside, it does. A block put down there is looked for
    // leaning aside before it is judged lost and placed again.
    let setup = setup();
    let run = HeadlessRun::fault_free(TaskId::LineUp, 20, 200.0);
    let mut shaded = |rig: &mut Rig| {
        let upright = rig
            .world
            .lock()
            .unwrap()
            .true_joint_rad()
            .iter()
            .take(4)
            .all(|q| q.abs() < 0.1);
        shaded_beside_the_base(rig, upright)
    };
    let o = run_headless_with_eyes(&setup, &run, &mut shaded, |_| ()).unwrap();
    println!("{}", o.report);
    assert!(o.report.success, "{}", o.report);
    let leaning = o
        .log
        .iter()
        .filter(|t| {
            t.from == armlab::autonomy::State::CheckRelease
                && t.reason.contains("not seen at its place: looking again")
        })
        .count();
    assert!(leaning > 0, "{:#?}", o.log);
    // Each found so: nothing was put down again for want of a sight of it.
    assert_eq!(o.counts.place_retries, 0, "{:#?}", o.log);
}

#[test]
fn a_move_that_touches_an_unseen_stack_on_the_way_stops_and_backs_off() {
    let setup = setup();
    let run = HeadlessRun::fault_free(TaskId::PickPlace, 1, 20.0);
    // The first block moved out to (200, 150) mm, and a stack of five black blocks the eyes
    // do not see half way to it, where the arm swings past on its way to the block.
    let mut layout = armlab::sim::generate(run.task, run.seed, &Default::default()).unwrap();
    layout.blocks[0].x_mm = 200.0;
    layout.blocks[0].y_mm = 150.0;
    for k in 0..5 {
        layout.blocks.push(armlab::sim::PlacedBlock {
            colour: armlab::sim::BlockColour::Black,
            x_mm: 100.0,
            y_mm: 75.0,
            z_mm: 19.0 + 38.0 * f64::from(k),
            yaw_deg: 0.0,
        });
    }
    let reasons = reasons_blind_to_black(&setup, &run, &layout, 20.0);
    assert!(
        reasons
            .iter()
            .any(|r| r.contains("on the way to the block") && r.contains("backed off")),
        "the move should have touched the stack: {reasons:#?}"
    );
    assert_no_servo_fault(&reasons);
    // Counted as a failed grasp: with the stack never seen, the task gives up on the block
    // after the attempts allowed rather than driving into it for ever.
    assert!(
        reasons
            .iter()
            .any(|r| r.contains("could not grasp the red block")),
        "{reasons:#?}"
    );
}
