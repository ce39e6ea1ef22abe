//! The runner's own tests: motions that end only once the arm has stopped, grasps tried again
//! across other faces, plans at a wall, relays, blocks moved aside, and ways round.

use super::geometry::block_name;
use super::limits::{MOTION_STEP_MAX_S, PASS_RAD, SETTLE_SPEED_RAD_S, SETTLE_TIMEOUT_S};
use super::phases::{CheckGrasp, Go, Phase, Tick};
use super::planning::{PLANS_PER_STEP, PlanBudget};
use super::run::Plan;
use super::*;
use crate::clearance::Holding;
use crate::motion::joint_move;
use crate::planner::PlanError;
use crate::scene::BLOCK_MM;
use crate::scene::SeenBlock;
use crate::tasks::{Move, logic_for};
use armlab_kinematics::{Elbow, JOINT_COUNT, JointVector, Target};
use armlab_vision::BlockColour;

/// A fresh planning step's budget.
fn budget() -> PlanBudget {
    PlanBudget::new(PLANS_PER_STEP)
}

/// `mv` planned on the board as the run knows it.
fn plan_of(run: &TaskRun, mv: &Move) -> Result<Plan, PlanError> {
    run.run.planning().plan_move(&mut budget(), mv)
}

/// A grasp that failed at `now_s`, as a phase reports it.
fn fail_grasp(run: &mut TaskRun, now_s: f64, why: &str) {
    let go: Go = run.run.failed_grasp(why.into(), false);
    run.go(go, now_s);
}

use armlab_core::TaskId;
use std::f64::consts::FRAC_PI_2;

fn pyramid_run() -> TaskRun {
    let logic = logic_for(TaskId::Pyramid).unwrap();
    TaskRun::new(
        logic,
        &ArmConfig::builtin(),
        AutonomyConfig::builtin(),
        15.0,
    )
}

/// An ideal arm's telemetry at rest at its home pose.
fn telemetry_at_rest() -> ArmTelemetry {
    use armlab_arm::{Controller, ControllerConfig, EstopHandle, FakeArm};
    use armlab_core::clock::{Clock, ManualClock};
    use std::sync::Arc;
    let cfg = ArmConfig::builtin();
    let clock = ManualClock::new();
    let hw = FakeArm::new(cfg.home_rad(), Arc::new(clock.clone()));
    let mut ctl = Controller::new(hw, ControllerConfig::from_arm(&cfg), EstopHandle::new());
    let mut t = None;
    for _ in 0..20 {
        clock.advance(0.01);
        t = Some(ctl.tick(clock.now_s(), []));
    }
    t.unwrap()
}

/// A run just started on a turn of the base by 0.3 rad from rest: the telemetry at rest,
/// where the joints are sent and when the motion ends, seconds.
fn turning_the_base() -> (TaskRun, ArmTelemetry, JointVector, f64) {
    let mut run = pyramid_run();
    let t = telemetry_at_rest();
    let mut there = t.present_rad();
    there[Joint::Base.index()] += 0.3;
    let m = joint_move(&t.present_rad(), &there, &run.run.arm.max_speed, 1.0);
    let end_s = m.duration_s();
    run.run.start_motions(0.0, vec![m]);
    (run, t, there, end_s)
}

/// Streams the run's motion tick by tick (10 ms) from `from_s` to `until_s` with the arm
/// reading `t` throughout: what the last tick said, or the first that ended the motion or
/// failed.
fn stream_until(
    run: &mut TaskRun,
    t: &ArmTelemetry,
    from_s: f64,
    until_s: f64,
    out: &mut TickOut,
) -> Result<bool, RunError> {
    let mut now = from_s + 0.01;
    while now < until_s - 1e-9 {
        match run.run.run_motion(now, t, out) {
            Ok(false) => {}
            other => return other,
        }
        now += 0.01;
    }
    run.run.run_motion(until_s, t, out)
}

#[test]
fn a_motion_ends_only_once_the_arm_has_stopped_where_it_was_sent() {
    let (mut run, t, there, end_s) = turning_the_base();
    let mut out = TickOut::default();
    let at = |mut t: ArmTelemetry, base_rad: f64, speed_rad_s: f64| {
        t.joints[Joint::Base.index()].position_rad = base_rad;
        t.joints[Joint::Base.index()].speed_rad_s = speed_rad_s;
        t
    };
    let target = there[Joint::Base.index()];
    // Half a degree short: not there yet.
    let short = at(t.clone(), target - 0.009, 0.0);
    assert!(!stream_until(&mut run, &short, 0.0, end_s + 0.01, &mut out).unwrap());
    // There, but still swinging at a fifth of a radian a second: a block let go now
    // would be carried off its place.
    let swinging = at(t.clone(), target, 0.2);
    assert!(
        !run.run
            .run_motion(end_s + 0.02, &swinging, &mut out)
            .unwrap()
    );
    let stopped = at(t.clone(), target, 0.0);
    assert!(
        run.run
            .run_motion(end_s + 0.03, &stopped, &mut out)
            .unwrap()
    );
}

#[test]
fn a_motion_whose_end_needs_no_precision_ends_near_its_goal_still_moving() {
    let (mut run, t, there, end_s) = turning_the_base();
    let m = run.run.motion.current().unwrap().0.clone();
    let base = Joint::Base.index();
    let at = |off_rad: f64| {
        let mut t = t.clone();
        t.joints[base].position_rad = there[base] - off_rad;
        t.joints[base].speed_rad_s = 0.2;
        t
    };
    let mut out = TickOut::default();
    // A settled end: a degree short and still catching up is not the end...
    let near = at(PASS_RAD * 0.5);
    assert!(!stream_until(&mut run, &near, 0.0, end_s + 0.02, &mut out).unwrap());
    // ...a passing one (a lift, a retreat, the way to the look pose) goes on from there.
    run.run.start_passing_motions(0.0, vec![m.clone()]);
    assert!(stream_until(&mut run, &near, 0.0, end_s + 0.02, &mut out).unwrap());
    // But not before its time is up, nor farther than the passing tolerance from its goal.
    run.run.start_passing_motions(0.0, vec![m.clone()]);
    assert!(!stream_until(&mut run, &near, 0.0, end_s - 0.02, &mut out).unwrap());
    run.run.start_passing_motions(0.0, vec![m]);
    let far = at(PASS_RAD * 1.5);
    assert!(!stream_until(&mut run, &far, 0.0, end_s + 0.02, &mut out).unwrap());
}

#[test]
fn past_its_end_a_motion_lets_a_lagging_joint_close_its_error_quickly() {
    let (mut run, t, there, end_s) = turning_the_base();
    let base = Joint::Base.index();
    let speed_sent = |out: &TickOut| match out.commands.last() {
        Some(ArmCommand::Setpoint { speed_rad_s, .. }) => speed_rad_s[base],
        other => panic!("a setpoint, not {other:?}"),
    };
    let mut lagging = t.clone();
    lagging.joints[base].position_rad = there[base] - 0.02;
    // Near the end the motion's own speed falls towards nothing...
    let mut out = TickOut::default();
    stream_until(&mut run, &lagging, 0.0, end_s - 0.001, &mut out).unwrap();
    let crawl = speed_sent(&out);
    assert!(crawl < SETTLE_SPEED_RAD_S, "{crawl} rad/s");
    // ...past it, the degree the servo still lags is closed at the settling speed.
    let mut out = TickOut::default();
    run.run
        .run_motion(end_s + 0.01, &lagging, &mut out)
        .unwrap();
    assert!((speed_sent(&out) - SETTLE_SPEED_RAD_S).abs() < 1e-12);
}

#[test]
fn a_stalled_host_slows_the_motion_down_rather_than_making_its_setpoint_jump() {
    let mut run = pyramid_run();
    let t = telemetry_at_rest();
    let base = Joint::Base.index();
    let mut there = t.present_rad();
    there[base] += 2.0;
    // At a third of top speed: a second or two, as a task's moves are.
    let m = joint_move(&t.present_rad(), &there, &run.run.arm.max_speed, 0.3);
    let end_s = m.duration_s();
    assert!(end_s > 0.5, "a motion long enough to stall in: {end_s} s");
    let kin = run.run.arm.planner.kin.clone();
    let planned_at = |t_s: f64| m.sample(&kin, t_s).unwrap().position_rad[base];
    // What the motion itself moves in a tick and a half, and in the 200 ms of the stall.
    let (one_step, stall) = (
        planned_at(0.1 + MOTION_STEP_MAX_S) - planned_at(0.1),
        planned_at(0.3) - planned_at(0.1),
    );
    assert!(stall > 3.0 * one_step, "{stall} against {one_step} rad");
    run.run.start_motions(0.0, vec![m.clone()]);
    let sent = |out: &TickOut| match out.commands.last() {
        Some(ArmCommand::Setpoint { target_rad, .. }) => target_rad[base],
        other => panic!("a setpoint, not {other:?}"),
    };
    let mut out = TickOut::default();
    stream_until(&mut run, &t, 0.0, 0.1, &mut out).unwrap();
    let before = sent(&out);
    // The next tick comes 200 ms late (the computer was busy): the goal moves on by what one
    // tick and a half of the motion would, not by the 200 ms a jump would make up.
    run.run.run_motion(0.3, &t, &mut out).unwrap();
    let after = sent(&out);
    assert!(after > before, "the motion goes on: {before} -> {after}");
    assert!(
        after - before <= one_step + 1e-9,
        "{:.4} rad in one tick, where the stall would be {stall:.4}",
        after - before
    );
    // And on time again, it runs at its own pace to its end, later by the stall.
    let mut ended_s = None;
    let mut now = 0.3;
    while ended_s.is_none() && now < end_s + 1.0 {
        now += 0.01;
        let mut there = t.clone();
        there.joints[base].position_rad = sent(&out);
        if run.run.run_motion(now, &there, &mut out).unwrap() {
            ended_s = Some(now);
        }
    }
    let ended_s = ended_s.expect("the motion ends");
    assert!(
        ended_s > end_s + 0.15,
        "ended {ended_s} s, planned {end_s} s"
    );
}

#[test]
fn a_load_spike_of_one_tick_on_a_fast_move_is_not_a_contact_but_a_push_on_two_is() {
    use super::phases::ToPreGrasp;
    let (mut run, t, _, _) = turning_the_base();
    let base = Joint::Base.index();
    let with_base_load = |load: f64| {
        let mut t = t.clone();
        t.joints[base].load_frac = load;
        t
    };
    let contact = run.run.cfg.grasp.contact_load;
    let mut to_block = ToPreGrasp::planning_its_way();
    // A late goal: the servo stops, then starts again at full output, one tick.
    to_block.guard(&mut run.run, 0.01, &with_base_load(contact + 0.2));
    to_block.guard(&mut run.run, 0.02, &with_base_load(0.1));
    to_block.guard(&mut run.run, 0.03, &with_base_load(contact + 0.2));
    to_block.guard(&mut run.run, 0.04, &with_base_load(0.1));
    assert!(!to_block.backing_off());
    // A block in the way: the load stays up.
    to_block.guard(&mut run.run, 0.05, &with_base_load(contact + 0.05));
    to_block.guard(&mut run.run, 0.06, &with_base_load(contact + 0.1));
    assert!(to_block.backing_off());
}

#[test]
fn a_joint_that_never_reads_still_ends_its_motion_at_the_timeout_once_there() {
    let (mut run, t, there, end_s) = turning_the_base();
    let mut out = TickOut::default();
    let mut jitter = t.clone();
    jitter.joints[Joint::Base.index()].position_rad = there[Joint::Base.index()];
    jitter.joints[Joint::Base.index()].speed_rad_s = 0.1;
    assert!(!stream_until(&mut run, &jitter, 0.0, end_s + 0.5, &mut out).unwrap());
    let timeout_s = end_s + SETTLE_TIMEOUT_S + 0.01;
    assert!(stream_until(&mut run, &jitter, end_s + 0.5, timeout_s, &mut out).unwrap());
    // One that never arrives is an error that names it.
    let (mut run, t, _, _) = turning_the_base();
    let e = stream_until(&mut run, &t, 0.0, timeout_s, &mut out).unwrap_err();
    assert!(
        matches!(
            e,
            RunError::NotReached {
                joint: Joint::Base,
                ..
            }
        ),
        "{e}"
    );
    assert!(
        e.to_string().contains("base did not reach its target"),
        "{e}"
    );
}

/// A place of a radial wall along +x, `along_mm` out, on level `level`.
fn wall_place(along_mm: f64, level: u8) -> super::super::tasks::PlaceTarget {
    super::super::tasks::PlaceTarget {
        x_mm: along_mm,
        y_mm: 0.0,
        support_z_mm: BLOCK_MM * f64::from(level - 1),
        yaw_rad: Some(0.0),
        yaw_must_match: true,
        pitches_deg: (20..=70).rev().step_by(5).collect(),
    }
}

/// A run that sees one red block, 126 mm out (picked pointing down), and the move that
/// puts it aside.
fn red_block_to_move_aside() -> (TaskRun, Move) {
    let mut run = pyramid_run();
    let pick = SeenBlock::exact(BlockColour::Red, 120.0, 40.0, 1, 0.3);
    run.run.percept = Some(Percept {
        time_s: 0.0,
        blocks: vec![pick],
    });
    let mv = Move {
        pick,
        place: super::super::tasks::PlaceTarget {
            x_mm: 120.0,
            y_mm: -40.0,
            support_z_mm: 0.0,
            yaw_rad: None,
            yaw_must_match: false,
            pitches_deg: vec![90],
        },
        purpose: "red aside".into(),
    };
    (run, mv)
}

#[test]
fn a_grasp_that_failed_is_tried_next_across_the_other_faces_and_the_third_failure_ends_the_task() {
    let (mut run, mv) = red_block_to_move_aside();
    let roll_of = |run: &TaskRun| {
        let plan = plan_of(run, &mv).unwrap();
        assert!(
            (plan.pick.at.pitch_rad - FRAC_PI_2).abs() < 1e-6,
            "{:?}",
            plan.pick.at
        );
        plan.pick.at.roll_rad
    };
    let first = roll_of(&run);
    run.run.plan = Some(plan_of(&run, &mv).unwrap());
    fail_grasp(&mut run, 0.0, "nothing between the fingers");
    let second = roll_of(&run);
    assert!(
        ((second - first).abs() - FRAC_PI_2).abs() < 1e-6,
        "{first} then {second}"
    );
    // The third goes back to the first way, and its failure ends the task.
    fail_grasp(&mut run, 0.0, "nothing between the fingers");
    assert!((roll_of(&run) - first).abs() < 1e-6);
    fail_grasp(&mut run, 0.0, "nothing between the fingers");
    assert_eq!(run.state(), State::Aborted);
}

#[test]
fn fingers_that_pushed_the_arm_while_closing_take_the_block_higher_next_time() {
    use super::phases::Grasp;
    // How far the wedged block pushes the elbow off where it was sent, radians.
    const PUSHED_ELBOW_RAD: f64 = 0.04;
    let (mut run, mv) = red_block_to_move_aside();
    let grasp_above_mm =
        |run: &TaskRun| plan_of(run, &mv).unwrap().pick.at.tip_mm.z - mv.pick.centre_z_mm();
    assert!(
        grasp_above_mm(&run).abs() < 1e-6,
        "{}",
        grasp_above_mm(&run)
    );
    run.run.plan = Some(plan_of(&run, &mv).unwrap());
    // Closing, the fingers wedge on the block: the elbow strains, for `ticks` ticks running,
    // then (if still closing) reads as before.
    let push = |run: &mut TaskRun, now_s: f64, ticks: usize| {
        run.phase = Phase::Grasp(Grasp::after(false));
        for k in 0..=ticks {
            if run.state() != State::Grasp {
                break;
            }
            let mut t = telemetry_at_rest();
            if k < ticks {
                t.joints[Joint::Elbow.index()].load_frac = 1.0;
                t.joints[Joint::Elbow.index()].position_rad += PUSHED_ELBOW_RAD;
                t.joints[Joint::Grip.index()].speed_rad_s = 0.5;
            }
            let mut out = TickOut::default();
            run.advance(
                Tick {
                    now_s: now_s + 0.01 * k as f64,
                    telemetry: &t,
                    percept: None,
                    camera_error: None,
                },
                &mut out,
            )
            .unwrap();
        }
    };
    // A knock of two ticks (the fingers squaring a block that stood turned a little) is no
    // wedge: the fingers go on closing, and settled, the grasp is checked.
    push(&mut run, 0.5, 2);
    assert_eq!(run.state(), State::CheckGrasp, "not opened");
    assert_eq!(run.run.pushed_on_block, 0);
    let elbow_at_rest = telemetry_at_rest().joints[Joint::Elbow.index()].position_rad;
    push(&mut run, 1.0, 3);
    assert_eq!(run.state(), State::Detect, "opened and looking again");
    // The arm gives way: its goal is where the block pushed it to, so that its servos stop
    // pressing (held where they were sent, they stall and trip while the fingers open).
    let elbow_goal = run.run.last_goal[Joint::Elbow.index()];
    assert!(
        (elbow_goal - (elbow_at_rest + PUSHED_ELBOW_RAD)).abs() < 1e-9,
        "elbow goal {elbow_goal} rad, pushed to {} rad",
        elbow_at_rest + PUSHED_ELBOW_RAD
    );
    assert!(
        (grasp_above_mm(&run) - 6.0).abs() < 1e-6,
        "{}",
        grasp_above_mm(&run)
    );
    push(&mut run, 2.0, 3);
    assert!(
        (grasp_above_mm(&run) - 12.0).abs() < 1e-6,
        "{}",
        grasp_above_mm(&run)
    );
    // Another block (the count starts again when the plan moves on to one) is grasped low.
    run.run.pushed_on_block = 0;
    assert!(grasp_above_mm(&run).abs() < 1e-6);
}

#[test]
fn a_block_held_gives_the_next_block_of_its_colour_all_its_attempts() {
    let (mut run, mv) = red_block_to_move_aside();
    run.run.plan = Some(plan_of(&run, &mv).unwrap());
    fail_grasp(&mut run, 0.0, "nothing between the fingers");
    fail_grasp(&mut run, 0.0, "nothing between the fingers");
    // The third try holds it: the fingers stopped short of closed by a block, with load.
    let mut t = telemetry_at_rest();
    let grip = &mut t.joints[Joint::Grip.index()];
    grip.position_rad = run.run.arm.grip_closed_rad - 0.3;
    grip.load_frac = 0.72;
    run.phase = Phase::CheckGrasp(CheckGrasp::after(false));
    let mut out = TickOut::default();
    run.advance(
        Tick {
            now_s: 1.0,
            telemetry: &t,
            percept: None,
            camera_error: None,
        },
        &mut out,
    )
    .unwrap();
    assert_eq!(run.state(), State::Lift);
    // Two failures on the next red block do not end the task, a third does.
    fail_grasp(&mut run, 2.0, "nothing between the fingers");
    fail_grasp(&mut run, 2.0, "nothing between the fingers");
    assert_ne!(run.state(), State::Aborted);
    fail_grasp(&mut run, 2.0, "nothing between the fingers");
    assert_eq!(run.state(), State::Aborted);
}

#[test]
fn a_wall_block_goes_down_on_supports_seen_a_few_millimetres_off_their_place() {
    // Level 6 of a wall 185 mm out: its supports stand 20 mm to either side; each is
    // seen 3 mm farther off and 8 mm across (a look at touching blocks is that far off).
    let mut run = pyramid_run();
    let pick = SeenBlock::exact(BlockColour::Red, 0.0, 260.0, 1, 0.0);
    let supports = [(162.0, -8.0), (208.0, 8.0)]
        .map(|(x, y)| SeenBlock::exact(BlockColour::Blue, x, y, 5, 0.0));
    let mut blocks = vec![pick];
    blocks.extend(supports);
    run.run.percept = Some(Percept {
        time_s: 0.0,
        blocks,
    });
    let mv = Move {
        pick,
        place: wall_place(185.0, 6),
        purpose: "red to the top".into(),
    };
    let plan = plan_of(&run, &mv).unwrap();
    let tip = run.run.arm.planner.kin.forward(&plan.place.at_rad);
    assert!(
        (tip.z_mm - 5.0 * BLOCK_MM - BLOCK_MM / 2.0).abs() < 5.0,
        "{tip:?}"
    );
    // A block standing as high as the place is still in the way.
    let mut blocks = vec![pick];
    blocks.push(SeenBlock::exact(BlockColour::Blue, 185.0, -34.0, 6, 0.0));
    blocks.extend(supports);
    run.run.percept = Some(Percept {
        time_s: 0.0,
        blocks,
    });
    assert!(plan_of(&run, &mv).is_err());
}

#[test]
fn a_block_half_way_out_for_a_high_place_is_relayed_where_a_tilted_pick_reaches() {
    // 150 mm out the block can only be picked up pointing nearly straight down (70-100
    // deg), so it can only land that steep or nearly level; a fifth level 160 mm out
    // takes a tilt of 20-50 deg.
    let mut run = pyramid_run();
    let pick = SeenBlock::exact(BlockColour::Red, 0.0, -150.0, 1, 0.0);
    let mut blocks = vec![pick];
    blocks.extend([140.0, 180.0].map(|x| SeenBlock::exact(BlockColour::Blue, x, 0.0, 4, 0.0)));
    let percept = Percept {
        time_s: 0.0,
        blocks,
    };
    run.run.percept = Some(percept.clone());
    let mv = Move {
        pick,
        place: wall_place(160.0, 5),
        purpose: "red to level 5".into(),
    };
    assert!(plan_of(&run, &mv).is_err(), "straight there");
    let plan = run
        .run
        .planning()
        .plan_with_alternatives(&mut budget(), &mv, &percept)
        .unwrap();
    let then = plan.then.as_ref().expect("a relay");
    let kin = &run.run.arm.planner.kin;
    let spot = kin.forward(&plan.place.at_rad);
    let picked_again = kin.forward(&then.pick.at_rad);
    assert!((spot.x_mm - picked_again.x_mm).hypot(spot.y_mm - picked_again.y_mm) < 10.0);
    // Tilted there, leaning out (20-50 deg) or back (110-140 deg), as the place needs.
    let again_deg = picked_again.pitch_rad.to_degrees();
    assert!(
        (20.0..=50.0).contains(&again_deg) || (110.0..=140.0).contains(&again_deg),
        "{picked_again:?}"
    );
}

/// A run that sees block `pick` and the two fifth-level blocks of a wall along +x, and the
/// move that puts `pick` on top of them, 185 mm out.
fn to_the_top(pick: SeenBlock) -> (TaskRun, Move) {
    let mut run = pyramid_run();
    let mut blocks = vec![pick];
    blocks.extend([165.0, 205.0].map(|x| SeenBlock::exact(BlockColour::Blue, x, 0.0, 5, 0.0)));
    run.run.percept = Some(Percept {
        time_s: 0.0,
        blocks,
    });
    let mv = Move {
        pick,
        place: wall_place(185.0, 6),
        purpose: format!("{:?} to the top", pick.color).to_lowercase(),
    };
    (run, mv)
}

#[test]
fn a_block_beside_the_base_goes_to_the_top_level_taken_leaning_back_a_quarter_turn_from_its_place()
{
    // 80 mm out the arm reaches a block on the board only leaning back past vertical
    // (95-125 deg); the sixth level 185 mm out only at 5-35 deg: a quarter turn apart,
    // the block lands upright.
    let (run, mv) = to_the_top(SeenBlock::exact(BlockColour::Red, 0.0, -80.0, 1, 0.0));
    let plan = plan_of(&run, &mv).expect("straight there");
    let kin = &run.run.arm.planner.kin;
    let (picked, placed) = (
        kin.forward(&plan.pick.at_rad).pitch_rad.to_degrees(),
        kin.forward(&plan.place.at_rad).pitch_rad.to_degrees(),
    );
    assert!(picked > 90.0, "picked at {picked} deg");
    assert!(
        (picked - placed - 90.0).abs() < 1e-6,
        "{picked} then {placed}"
    );
    assert!(plan.way_is_clear);
}

#[test]
fn a_stack_top_beside_the_base_is_taken_leaning_back_with_the_tool_turning_level_on_the_way_up() {
    // A two-block stack 76 mm out: the arm reaches its top only leaning back (90-110
    // deg), and at that pitch not 40 mm higher, where the fingers must come in from.
    let (run, mv) = to_the_top(SeenBlock::exact(BlockColour::Pink, -31.0, 69.0, 2, 0.0));
    let plan = plan_of(&run, &mv).expect("straight there");
    let (at, above) = (plan.pick.at.pitch_rad, plan.pick.above.pitch_rad);
    assert!(at.to_degrees() > 90.0, "picked at {} deg", at.to_degrees());
    assert!(above < at - 0.1, "{plan:?}");
    // The descent really goes there: its line ends at the grasp, turned as planned.
    let down = run.run.line(&plan.pick, true).unwrap();
    let kin = &run.run.arm.planner.kin;
    let end = kin.forward(&down.end_rad(kin).unwrap());
    assert!((end.pitch_rad - at).abs() < 1e-6, "{end:?}");
    let start = kin.forward(&down.sample(kin, 0.0).unwrap().position_rad);
    assert!((start.pitch_rad - above).abs() < 1e-6, "{start:?}");
}

#[test]
fn a_block_beside_a_blocked_place_is_moved_aside_though_the_error_names_the_pick() {
    // The red block's place has a blue block 50 mm beside it, where the fingers come
    // down; the planner's error names the red block (a pitch that reached it first).
    let logic = logic_for(TaskId::PickPlace).unwrap();
    let mut run = TaskRun::new(
        logic,
        &ArmConfig::builtin(),
        AutonomyConfig::builtin(),
        15.0,
    );
    let pick = SeenBlock::exact(BlockColour::Red, 0.0, 150.0, 1, 0.0);
    let blue = SeenBlock::exact(BlockColour::Blue, 150.0, 50.0, 1, 0.0);
    let percept = Percept {
        time_s: 0.0,
        blocks: vec![pick, blue],
    };
    run.run.percept = Some(percept.clone());
    let mv = Move {
        pick,
        place: super::super::tasks::PlaceTarget {
            x_mm: 150.0,
            y_mm: 0.0,
            support_z_mm: 0.0,
            yaw_rad: None,
            yaw_must_match: false,
            pitches_deg: vec![90],
        },
        purpose: "red to its place".into(),
    };
    let named_pick = PlanError::Blocked {
        what: block_name(&pick),
    };
    let plan = run
        .run
        .planning()
        .clear_the_way(&mut budget(), &mv, &percept, named_pick)
        .unwrap();
    assert_eq!(plan.mv.pick.color, BlockColour::Blue, "{:?}", plan.mv);
    let spot = (plan.mv.place.x_mm, plan.mv.place.y_mm);
    assert!(
        !crate::way::in_corridor(spot.0, spot.1, 150.0, 0.0),
        "{spot:?} is still in the way"
    );
}

#[test]
fn with_no_clear_way_the_arm_lifts_straight_up_rises_in_its_plane_turns_and_comes_down() {
    let arm = ArmConfig::builtin();
    let logic = logic_for(TaskId::PickPlace).unwrap();
    let mut run = TaskRun::new(logic, &arm, AutonomyConfig::builtin(), 15.0);
    let down_at = |x_mm: f64, y_mm: f64, z_mm: f64| {
        let t = Target { x_mm, y_mm, z_mm };
        let hint = [0.0; JOINT_COUNT];
        // The steepest pitch that reaches.
        let s = (0..=90).rev().find_map(|p| {
            let pitch = f64::from(p).to_radians();
            run.run
                .arm
                .planner
                .kin
                .inverse(t, pitch, Elbow::Up, &hint)
                .ok()
        });
        s.unwrap().with_rest(&hint)
    };
    let from = down_at(0.0, 180.0, 80.0);
    let to = down_at(180.0, 0.0, 19.0);
    // A block stands where `to` puts the open fingers: no way there is clear, and the
    // arm must not swing across the board to it.
    run.run.percept = Some(Percept {
        time_s: 0.0,
        blocks: vec![SeenBlock::exact(BlockColour::Red, 180.0, 0.0, 1, 0.0)],
    });
    let legs = run.run.arm.path(
        run.run.percept.as_ref(),
        &from,
        &to,
        (0.0, 180.0),
        Holding::Nothing,
        &|_| false,
    );
    let kin = &run.run.arm.planner.kin;
    let ends: Vec<JointVector> = legs.iter().map(|m| m.end_rad(kin).unwrap()).collect();
    assert_eq!(ends.len(), 4, "{legs:?}");
    let (b, arm_joints) = (
        Joint::Base.index(),
        [Joint::Shoulder, Joint::Elbow, Joint::Wrist].map(Joint::index),
    );
    // Straight up from where it is first, as far as it goes (120 mm is out of reach
    // there, 60 is not).
    let (start, lifted) = (kin.forward(&from), kin.forward(&ends[0]));
    assert!((lifted.x_mm - start.x_mm).hypot(lifted.y_mm - start.y_mm) < 0.5);
    assert!((lifted.z_mm - start.z_mm - 60.0).abs() < 0.5, "{lifted:?}");
    assert!(run.run.arm.lifted(&from, start.z_mm + 120.0).is_none());
    // Up within its own plane (the base stays), straight up.
    assert!((ends[1][b] - from[b]).abs() < 1e-9);
    for j in arm_joints {
        assert!(ends[1][j].abs() < 1e-9 && ends[2][j].abs() < 1e-9);
    }
    // The turn, upright; then down to the destination.
    assert!((ends[2][b] - to[b]).abs() < 1e-9);
    for j in arm_joints {
        assert!((ends[3][j] - to[j]).abs() < 1e-9);
    }
}

#[test]
fn the_arm_holds_still_while_the_fingers_open_on_the_block_it_carried() {
    use super::phases::Release;
    use super::run::Grip;
    let mut run = pyramid_run();
    // Reaching out, where the block's weight needs a correction of its own.
    let kin = &run.run.arm.planner.kin;
    let t = Target {
        x_mm: 250.0,
        y_mm: 0.0,
        z_mm: 22.0,
    };
    let q = kin
        .inverse(t, 60f64.to_radians(), Elbow::Up, &[0.0; JOINT_COUNT])
        .unwrap()
        .with_rest(&[0.0; JOINT_COUNT]);
    run.run.last_goal = q;
    run.run.holding = true;
    run.run.grip = Grip::Closed;
    let carrying = run.run.holding_setpoint();
    run.run.grip = Grip::Open;
    let let_go = run.run.holding_setpoint();
    run.run.grip = Grip::Closed;
    let jump = Joint::ARM
        .iter()
        .map(|j| (carrying[j.index()] - let_go[j.index()]).abs())
        .fold(0.0, f64::max);
    assert!(jump > 0.002, "the block's correction is {jump} rad");
    run.phase = Phase::Release(Release::after(false));
    let telemetry = telemetry_at_rest();
    for now_s in [0.0, 0.01, 0.02] {
        let mut out = TickOut::default();
        run.advance(
            Tick {
                now_s,
                telemetry: &telemetry,
                percept: None,
                camera_error: None,
            },
            &mut out,
        )
        .unwrap();
        let Some(ArmCommand::Setpoint { target_rad, .. }) = out.commands.last() else {
            panic!("a setpoint, not {:?}", out.commands);
        };
        for j in Joint::ARM {
            assert_eq!(target_rad[j.index()], carrying[j.index()], "{j} moved");
        }
        assert_eq!(target_rad[Joint::Grip.index()], let_go[Joint::Grip.index()]);
    }
}

#[test]
fn a_block_far_out_is_relayed_no_farther_than_a_loaded_arm_takes_it_again() {
    // 250 mm out the spots nearest the block lie as far out, where a stretched arm on bench
    // servos sags most: no relay spot is offered there.
    let mut run = pyramid_run();
    let pick = SeenBlock::exact(BlockColour::Red, 0.0, -250.0, 1, 0.0);
    let percept = Percept {
        time_s: 0.0,
        blocks: vec![pick],
    };
    run.run.percept = Some(percept.clone());
    let mv = Move {
        pick,
        place: wall_place(160.0, 5),
        purpose: "red to level 5".into(),
    };
    let spots = run.run.planning().relay_spots(&mv, &percept);
    assert!(spots.len() > 100, "{} spots", spots.len());
    let farthest = spots
        .iter()
        .map(|&(_, x, y)| x.hypot(y))
        .fold(0.0, f64::max);
    assert!(
        farthest <= super::planning::RELAY_MAX_RADIUS_MM,
        "{farthest:.0} mm out"
    );
}
