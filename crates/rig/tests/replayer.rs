//! The streamed replay of a taught path ([`ReplayRun`]) driving the simulated arm over the
//! byte-level bus: it reaches every waypoint, loops, and stops on an E-stop.

use armlab_arm::{Controller, ControllerConfig, EstopHandle};
use armlab_autonomy::replayer::{ReplayEnd, ReplayRun};
use armlab_autonomy::teach::{GripState, PathSample, ReplaySpeed, TaughtPath, Waypoint};
use armlab_core::clock::{Clock, ManualClock, SharedClock};
use armlab_core::config::ArmConfig;
use armlab_kinematics::JointVector;
use armlab_sim::SimWorld;
use armlab_sim::bus::{SimFaults, sim_bus_arm};
use std::sync::{Arc, Mutex};

fn path() -> TaughtPath {
    let w = |j: [f64; 5]| Waypoint {
        joints_deg: j,
        grip: GripState::Open,
        dwell_s: 0.0,
    };
    TaughtPath {
        name: "two".into(),
        waypoints: vec![
            w([20.0, -20.0, -30.0, 0.0, 0.0]),
            w([-10.0, 0.0, -10.0, 10.0, 0.0]),
        ],
    }
}

/// Runs a replay on the simulated arm until it ends or `max_s` pass; returns the end,
/// the samples, the passes and the joints at the end.
fn run(
    loops: Option<u32>,
    max_s: f64,
    estop_at_s: Option<f64>,
) -> (Option<ReplayEnd>, Vec<PathSample>, u32, JointVector) {
    let cfg = ArmConfig::builtin();
    let world = Arc::new(Mutex::new(SimWorld::new(&cfg)));
    let clock = ManualClock::new();
    let shared: SharedClock = Arc::new(clock.clone());
    let arm = sim_bus_arm(&cfg, world, shared, false, &SimFaults::default());
    let estop = EstopHandle::new();
    let mut ctl = Controller::new(arm, ControllerConfig::from_arm(&cfg), estop.clone());
    clock.advance(0.01);
    let mut t = ctl.tick(clock.now_s(), []);
    let mut r = ReplayRun::new(path(), &cfg, ReplaySpeed::Fast, loops);
    let mut samples = Vec::new();
    let start = clock.now_s();
    while clock.now_s() - start < max_s && r.ended().is_none() {
        if estop_at_s.is_some_and(|e| clock.now_s() - start >= e) {
            estop.engage("test");
        }
        clock.advance(0.01);
        let out = r.step(clock.now_s(), &t);
        samples.extend(out.sample);
        t = ctl.tick(clock.now_s(), out.commands);
    }
    (
        r.ended().cloned(),
        samples,
        r.passes_started(),
        t.present_rad(),
    )
}

#[test]
fn a_replay_reaches_every_waypoint_and_finishes_after_its_passes() {
    let (end, samples, passes, q) = run(Some(2), 30.0, None);
    assert_eq!(end, Some(ReplayEnd::Finished));
    assert_eq!(passes, 2);
    let last = path().waypoints[1].joints_deg;
    for i in 0..5 {
        assert!(
            (q[i].to_degrees() - last[i]).abs() < 1.0,
            "joint {i} at {} not {}",
            q[i].to_degrees(),
            last[i]
        );
    }
    // One sample a tick, in time order.
    // One sample a tick (0.01 s apart), from the first tick to the last.
    assert!(samples.len() > 30, "{} samples", samples.len());
    assert!(
        samples
            .windows(2)
            .all(|w| (w[1].time_s - w[0].time_s - 0.01).abs() < 1e-6),
        "samples not one a tick"
    );
}

#[test]
fn an_endless_replay_goes_on_until_stopped_and_an_estop_ends_it() {
    let (end, _, passes, _) = run(None, 12.0, None);
    assert_eq!(end, None, "still going");
    assert!(passes >= 2, "{passes} passes");
    let (end, _, _, _) = run(None, 12.0, Some(0.5));
    assert!(
        matches!(&end, Some(ReplayEnd::Stopped(r)) if r.contains("E-stop")),
        "{end:?}"
    );
}
