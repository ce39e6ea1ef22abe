//! The task runner as the console drives it: start and abort requests through the pilot,
//! stepped with the controller tick by tick. An abort stops the arm within the same tick; an
//! E-stop mid-task ends the run with its reason; with the camera blacked out, a task finds no
//! blocks and ends saying so.

#![allow(clippy::unwrap_used)]

use armlab::arm::{ArmCommand, TickHook};
use armlab::autonomy::pilot::{Eyes, Pilot, PilotEvent, PilotRequest};
use armlab::autonomy::{Percept, SeenBlock, State};
use armlab::clock::Clock;
use armlab::config::ArmConfig;
use armlab::rig::headless::{HeadlessRun, HeadlessSetup, Rig, run_headless};
use armlab::sim::{SharedWorld, TaskId};
use armlab::vision::BlockColour;
use std::path::PathBuf;
use std::sync::mpsc;

fn setup() -> HeadlessSetup {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("calibration");
    HeadlessSetup::load(&ArmConfig::builtin(), &dir).unwrap()
}

/// Exact eyes for this test of the control flow (the detector has its own tests).
struct Exact(SharedWorld);

impl Eyes for Exact {
    fn look(&mut self, _after_s: f64) -> Option<Result<Percept, String>> {
        let w = self.0.lock().unwrap();
        let blocks = w
            .blocks()
            .iter()
            .map(|b| {
                let c = b.centre();
                SeenBlock {
                    color: BlockColour::ALL[b.colour as usize],
                    x_mm: c.x,
                    y_mm: c.y,
                    top_z_mm: c.z + 19.0,
                    yaw_rad: 0.0,
                    level: 1,
                    confidence: 1.0,
                }
            })
            .collect();
        Some(Ok(Percept {
            time_s: w.time_s(),
            blocks,
        }))
    }
}

fn run_cfg(task: TaskId) -> HeadlessRun {
    HeadlessRun::fault_free(task, 1, 60.0)
}

/// Task 1 on the simulated arm with exact eyes, started through the pilot and ticked once.
struct Started {
    rig: Rig,
    pilot: Pilot,
    requests: mpsc::Sender<PilotRequest>,
    events: mpsc::Receiver<PilotEvent>,
    telemetry: armlab::arm::ArmTelemetry,
}

fn start_task_1() -> Started {
    let setup = setup();
    let mut rig = Rig::new(&setup, &run_cfg(TaskId::PickPlace)).unwrap();
    let (requests, req_rx) = mpsc::channel();
    let (ev_tx, events) = mpsc::channel();
    let eyes = Box::new(Exact(rig.world.clone()));
    let pilot = Pilot::new(
        req_rx,
        ev_tx,
        eyes,
        setup.arm.clone(),
        setup.autonomy.clone(),
        15.0,
    );
    rig.clock.advance(0.01);
    let telemetry = rig.controller.tick(rig.clock.now_s(), []);
    requests
        .send(PilotRequest::Start(TaskId::PickPlace))
        .unwrap();
    Started {
        rig,
        pilot,
        requests,
        events,
        telemetry,
    }
}

#[test]
fn abort_stops_the_arm_within_one_tick_and_ends_the_run() {
    let Started {
        mut rig,
        mut pilot,
        requests: req_tx,
        events: ev_rx,
        telemetry: mut t,
        ..
    } = start_task_1();
    let mut moving_seen = false;
    for _ in 0..400 {
        rig.clock.advance(0.01);
        let now = rig.clock.now_s();
        let cmds = pilot.before_tick(now, &t);
        t = rig.controller.tick(now, cmds);
        if t.joints.iter().any(|j| j.speed_rad_s.abs() > 0.5) {
            moving_seen = true;
            break;
        }
    }
    assert!(moving_seen, "the task got the arm moving");
    req_tx
        .send(PilotRequest::Abort("operator pressed Esc".into()))
        .unwrap();
    rig.clock.advance(0.01);
    let now = rig.clock.now_s();
    let cmds = pilot.before_tick(now, &t);
    assert!(cmds.contains(&ArmCommand::Stop), "{cmds:?}");
    let stopped = rig.controller.tick(now, cmds);
    let held = stopped.present_rad();
    assert_eq!(
        stopped.goal_rad, held,
        "the goal is where the arm is, this very tick"
    );
    for _ in 0..50 {
        rig.clock.advance(0.01);
        let now = rig.clock.now_s();
        let cmds = pilot.before_tick(now, &stopped);
        let t2 = rig.controller.tick(now, cmds);
        for (i, (now_rad, held_rad)) in t2.present_rad().iter().zip(held.iter()).enumerate() {
            assert!((now_rad - held_rad).abs() < 0.006, "joint {i} kept moving");
        }
    }
    let events: Vec<PilotEvent> = ev_rx.try_iter().collect();
    assert!(
        events
            .iter()
            .any(|e| matches!(e, PilotEvent::Started(TaskId::PickPlace)))
    );
    assert!(events.iter().any(
        |e| matches!(e, PilotEvent::Transition(tr) if tr.to == State::Aborted && tr.reason.contains("Esc"))
    ));
    assert!(
        events.iter().any(
            |e| matches!(e, PilotEvent::Finished { reason: Some(r), .. } if r.contains("Esc"))
        )
    );
}

#[test]
fn an_estop_mid_task_ends_the_run_with_its_reason() {
    let Started {
        mut rig,
        mut pilot,
        requests: _requests,
        events: ev_rx,
        telemetry: mut t,
        ..
    } = start_task_1();
    for k in 0..300 {
        if k == 80 {
            rig.controller
                .estop()
                .engage("E-stop pressed by the operator (space)");
        }
        rig.clock.advance(0.01);
        let now = rig.clock.now_s();
        let cmds = pilot.before_tick(now, &t);
        t = rig.controller.tick(now, cmds);
    }
    let events: Vec<PilotEvent> = ev_rx.try_iter().collect();
    assert!(
        events.iter().any(|e| matches!(e, PilotEvent::Finished { reason: Some(r), .. } if r.contains("E-stop pressed"))),
        "{events:?}"
    );
}

#[test]
fn with_the_camera_blacked_out_a_task_finds_no_blocks() {
    // The tasks see the world only through the camera: with the lens covered the three
    // blocks on the board are invisible to them, however plain they are to the simulator.
    let s = setup();
    let mut run = run_cfg(TaskId::PickPlace);
    run.blackout = true;
    let o = run_headless(&s, &run, |_| {}).unwrap();
    assert!(!o.report.success);
    assert_eq!(o.report.blocks.len(), 3, "the blocks are there");
    let reason = o.report.abort_reason.clone().unwrap();
    assert!(reason.contains("no blocks found"), "{reason}");
    assert_eq!(o.counts.grasp_attempts, 0);
}

#[test]
fn a_finished_task_reports_its_last_progress() {
    let Started {
        mut rig,
        mut pilot,
        requests: _requests,
        events: ev_rx,
        telemetry: mut t,
        ..
    } = start_task_1();
    let mut events = Vec::new();
    for _ in 0..6000 {
        rig.clock.advance(0.01);
        let now = rig.clock.now_s();
        let cmds = pilot.before_tick(now, &t);
        t = rig.controller.tick(now, cmds);
        events.extend(ev_rx.try_iter());
        if events
            .iter()
            .any(|e| matches!(e, PilotEvent::Finished { .. }))
        {
            break;
        }
    }
    let finished = events
        .iter()
        .position(|e| matches!(e, PilotEvent::Finished { reason: None, .. }))
        .expect("task 1 finished without an abort");
    // The status just before the end is the run as it ended: every block placed.
    let last = events[..finished]
        .iter()
        .rev()
        .find_map(|e| match e {
            PilotEvent::Status(st) => Some(st.clone()),
            _ => None,
        })
        .expect("a status before the end");
    assert_eq!(last.progress, (3, 3), "{last:?}");
}
