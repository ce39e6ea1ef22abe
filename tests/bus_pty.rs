//! The arm over a real pseudo-terminal: the serial driver against `sim-bus`'s server, and a
//! port that vanishes mid-run: E-stop with a clear message, reconnect attempts, and the arm
//! back under control once the port returns.

#![allow(clippy::unwrap_used)]

use armlab::arm::{ArmCommand, BusArm, Controller, ControllerConfig, EstopHandle};
use armlab::bus::{BusConfig, SerialTransport};
use armlab::clock::{SharedClock, WallClock};
use armlab::config::ArmConfig;
use armlab::kinematics::Joint;
use armlab::sim::SimWorld;
use armlab::sim::bus::{ServoLine, serve_pty};
use std::path::Path;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

fn server(cfg: &ArmConfig, clock: SharedClock, link: &Path) -> armlab::sim::bus::PtyServer {
    let world = Arc::new(Mutex::new(SimWorld::new(cfg)));
    serve_pty(ServoLine::new(cfg, world, clock), link, 1_000_000).unwrap()
}

#[test]
fn a_vanished_port_stops_the_arm_and_it_reconnects_when_the_port_returns() {
    let cfg = ArmConfig::builtin();
    let clock: SharedClock = Arc::new(WallClock::new());
    let dir = tempfile::tempdir().unwrap();
    let link = dir.path().join("bus");
    let srv = server(&cfg, clock.clone(), &link);
    let path = link.to_string_lossy().into_owned();
    let transport = SerialTransport::open(&path, 1_000_000).unwrap();
    let reopen_path = path.clone();
    let reopen = Box::new(move || SerialTransport::open(&reopen_path, 1_000_000));
    let bus_cfg = BusConfig {
        timeout: Duration::from_millis(20),
        ..BusConfig::default()
    };
    let arm = BusArm::new(transport, bus_cfg, cfg.clone(), Some(reopen));
    let mut ctl = Controller::new(arm, ControllerConfig::from_arm(&cfg), EstopHandle::new());
    let tick = |ctl: &mut Controller<BusArm<SerialTransport>>, cmds: Vec<ArmCommand>| {
        let t = ctl.tick(clock.now_s(), cmds);
        std::thread::sleep(Duration::from_millis(10));
        t
    };
    let t = tick(&mut ctl, vec![]);
    assert!(
        t.torque_on,
        "connected over the pseudo-terminal: {:?}",
        t.link_error
    );
    tick(&mut ctl, vec![ArmCommand::SetSpeedScale(1.0)]);
    tick(
        &mut ctl,
        vec![ArmCommand::Jog {
            joint: Joint::Base,
            delta_rad: 0.5,
        }],
    );
    let start = Instant::now();
    let mut t = tick(&mut ctl, vec![]);
    while (t.joints[0].position_rad - 0.5).abs() > 0.01 && start.elapsed() < Duration::from_secs(3)
    {
        t = tick(&mut ctl, vec![]);
    }
    assert!(
        (t.joints[0].position_rad - 0.5).abs() < 0.01,
        "moved over the pty"
    );

    // Unplug: the server goes away with its pseudo-terminal.
    drop(srv);
    let mut t = tick(&mut ctl, vec![]);
    for _ in 0..20 {
        if t.estop.is_some() {
            break;
        }
        t = tick(&mut ctl, vec![]);
    }
    let reason = t.estop.clone().unwrap();
    assert!(
        reason.contains("lost contact") || reason.contains("stopped answering"),
        "{reason}"
    );
    assert!(t.link_error.is_some());

    // Plug back in: a new pseudo-terminal at the same path; the arm reconnects by itself.
    let _srv2 = server(&cfg, clock.clone(), &link);
    let start = Instant::now();
    while t.link_error.is_some() && start.elapsed() < Duration::from_secs(5) {
        t = tick(&mut ctl, vec![]);
    }
    assert!(t.link_error.is_none(), "reconnected");
    assert!(t.link.unwrap().reconnects >= 1);
    assert!(
        t.estop.is_some(),
        "still stopped until the operator clears it"
    );
    tick(&mut ctl, vec![ArmCommand::ClearEstop]);
    let t = tick(
        &mut ctl,
        vec![ArmCommand::Jog {
            joint: Joint::Elbow,
            delta_rad: 0.3,
        }],
    );
    assert!(t.estop.is_none());
    let start = Instant::now();
    let mut t = tick(&mut ctl, vec![]);
    while (t.joints[2].position_rad - 0.3).abs() > 0.01 && start.elapsed() < Duration::from_secs(3)
    {
        t = tick(&mut ctl, vec![]);
    }
    assert!(
        (t.joints[2].position_rad - 0.3).abs() < 0.01,
        "under control again: {}",
        t.joints[2].position_rad
    );
}

#[test]
fn the_arms_port_is_held_exclusively_while_open_and_a_second_opener_is_told_why() {
    let cfg = ArmConfig::builtin();
    let clock: SharedClock = Arc::new(WallClock::new());
    let dir = tempfile::tempdir().unwrap();
    let link = dir.path().join("bus");
    let _srv = server(&cfg, clock, &link);
    let path = link.to_string_lossy().into_owned();
    let first = SerialTransport::open(&path, 1_000_000).unwrap();
    // A second program on the same bus would garble the first one's packets.
    let second = SerialTransport::open(&path, 1_000_000).unwrap_err();
    let why = second.to_string();
    assert!(
        matches!(second, armlab::bus::TransportError::Busy { .. }),
        "{why}"
    );
    assert!(why.contains("in use by another program"), "{why}");
    // Closed, the port is free again.
    drop(first);
    SerialTransport::open(&path, 1_000_000).unwrap();
}
