//! The controller on the simulated arm, stepped in lockstep on simulated time: moves at the
//! servos' real speeds, E-stop within one tick, clamping, torque off, link loss and faults.

#![allow(clippy::unwrap_used, clippy::needless_range_loop)]

use armlab::arm::{
    Alarms, ArmCommand, ArmEvent, ArmHardware, ArmTelemetry, Controller, ControllerConfig,
    EstopHandle, GripAction, JointGoal, JointReading,
};
use armlab::clock::{Clock, ManualClock};
use armlab::config::ArmConfig;
use armlab::kinematics::{JOINT_COUNT, Joint};
use armlab::sim::{SimArm, SimArmError, SimWorld};
use std::sync::{Arc, Mutex};

const TICK_S: f64 = 0.01;

/// A test double around the simulated arm that can fail the link or raise alarms.
struct Faulty {
    inner: SimArm,
    link_down: Arc<Mutex<bool>>,
    alarms: Arc<Mutex<[u8; JOINT_COUNT]>>,
}

#[derive(Debug, thiserror::Error)]
enum FaultyError {
    #[error("port /dev/ttyUSB0 vanished")]
    Gone,
    #[error(transparent)]
    Sim(#[from] SimArmError),
}

impl ArmHardware for Faulty {
    type Error = FaultyError;
    fn read_joints(&mut self) -> Result<[JointReading; JOINT_COUNT], FaultyError> {
        if *self.link_down.lock().unwrap() {
            return Err(FaultyError::Gone);
        }
        let mut r = self.inner.read_joints()?;
        let a = *self.alarms.lock().unwrap();
        for i in 0..JOINT_COUNT {
            r[i].alarms = Alarms(a[i]);
        }
        Ok(r)
    }
    fn write_goals(&mut self, g: &[JointGoal; JOINT_COUNT]) -> Result<(), FaultyError> {
        if *self.link_down.lock().unwrap() {
            return Err(FaultyError::Gone);
        }
        Ok(self.inner.write_goals(g)?)
    }
    fn set_torque(&mut self, on: bool) -> Result<(), FaultyError> {
        Ok(self.inner.set_torque(on)?)
    }
    fn describe(&self) -> String {
        "faulty test arm".into()
    }
}

struct Rig {
    clock: ManualClock,
    world: Arc<Mutex<SimWorld>>,
    ctl: Controller<Faulty>,
    link_down: Arc<Mutex<bool>>,
    alarms: Arc<Mutex<[u8; JOINT_COUNT]>>,
    last: Option<ArmTelemetry>,
    events: Vec<ArmEvent>,
}

impl Rig {
    fn new() -> Self {
        let cfg = ArmConfig::builtin();
        let clock = ManualClock::new();
        let world = Arc::new(Mutex::new(SimWorld::new(&cfg)));
        let link_down = Arc::new(Mutex::new(false));
        let alarms = Arc::new(Mutex::new([0u8; JOINT_COUNT]));
        let hw = Faulty {
            inner: SimArm::new(world.clone(), Arc::new(clock.clone())),
            link_down: link_down.clone(),
            alarms: alarms.clone(),
        };
        let ctl = Controller::new(hw, ControllerConfig::from_arm(&cfg), EstopHandle::new());
        let mut rig = Rig {
            clock,
            world,
            ctl,
            link_down,
            alarms,
            last: None,
            events: Vec::new(),
        };
        rig.tick(vec![]);
        rig
    }

    fn tick(&mut self, cmds: Vec<ArmCommand>) -> ArmTelemetry {
        self.clock.advance(TICK_S);
        let t = self.ctl.tick(self.clock.now_s(), cmds);
        self.events.extend(self.ctl.take_events());
        self.last = Some(t.clone());
        t
    }

    fn run(&mut self, seconds: f64) -> ArmTelemetry {
        let n = (seconds / TICK_S).round() as usize;
        for _ in 0..n {
            self.tick(vec![]);
        }
        self.last.clone().unwrap()
    }

    fn present(&self, j: Joint) -> f64 {
        self.last.as_ref().unwrap().joints[j.index()].position_rad
    }
}

#[test]
fn connects_holding_home_with_torque_on() {
    let mut rig = Rig::new();
    let t = rig.run(0.1);
    assert!(t.torque_on);
    assert!(t.estop.is_none());
    assert!(
        rig.events
            .iter()
            .any(|e| matches!(e, ArmEvent::Info(s) if s.contains("connected")))
    );
    let home = ArmConfig::builtin().home_rad();
    for j in Joint::ALL {
        assert!(
            (t.joints[j.index()].position_rad - home[j.index()]).abs() < 0.01,
            "{j}"
        );
    }
}

#[test]
fn a_jog_arrives_at_the_speed_scale_and_never_beyond_no_load() {
    let mut rig = Rig::new();
    rig.tick(vec![ArmCommand::SetSpeedScale(1.0)]);
    rig.tick(vec![ArmCommand::Jog {
        joint: Joint::Elbow,
        delta_rad: 60f64.to_radians(),
    }]);
    let no_load = ArmConfig::builtin()
        .joint(Joint::Elbow)
        .servo
        .spec()
        .no_load_rad_s();
    let mut peak = 0.0f64;
    for _ in 0..100 {
        let t = rig.tick(vec![]);
        peak = peak.max(t.joints[Joint::Elbow.index()].speed_rad_s.abs());
    }
    assert!((rig.present(Joint::Elbow).to_degrees() - 60.0).abs() < 0.3);
    assert!(peak <= no_load * 1.0001, "peak {peak} > {no_load}");
    assert!(
        peak > no_load * 0.95,
        "peak {peak} should reach no-load {no_load}"
    );
    // 60 deg at 59 rpm (354 deg/s) takes 0.17 s; at a 10 % scale ten times as long.
    let mut slow = Rig::new();
    slow.tick(vec![ArmCommand::SetSpeedScale(0.1)]);
    slow.tick(vec![ArmCommand::Jog {
        joint: Joint::Elbow,
        delta_rad: 60f64.to_radians(),
    }]);
    slow.run(1.0);
    let after_1s = slow.present(Joint::Elbow).to_degrees();
    assert!((after_1s - 35.4).abs() < 1.0, "{after_1s}");
}

#[test]
fn estop_stops_motion_within_one_tick_and_refuses_moves_until_cleared() {
    let mut rig = Rig::new();
    rig.tick(vec![ArmCommand::SetSpeedScale(1.0)]);
    let target = [1.5, -0.8, -1.2, 0.5, 1.0, 0.3];
    rig.tick(vec![ArmCommand::MoveTo { target_rad: target }]);
    rig.run(0.3);
    let moving = rig.last.clone().unwrap();
    assert!(moving.following, "still on its way");
    rig.ctl.estop().engage("test");
    let stopped = rig.tick(vec![]);
    assert_eq!(stopped.estop.as_deref(), Some("test"));
    assert!(!stopped.following);
    let held = stopped.present_rad();
    let mut worst = 0.0f64;
    for _ in 0..50 {
        let t = rig.tick(vec![ArmCommand::Jog {
            joint: Joint::Base,
            delta_rad: 0.5,
        }]);
        for i in 0..JOINT_COUNT {
            worst = worst.max((t.joints[i].position_rad - held[i]).abs());
        }
    }
    // At most one position tick of the finest servo (MX-28, 0.088 deg) from where it stopped,
    // even though jogs kept coming.
    let mx_tick = ArmConfig::builtin()
        .joint(Joint::Base)
        .servo
        .spec()
        .rad_per_tick();
    let ax_tick = ArmConfig::builtin()
        .joint(Joint::Elbow)
        .servo
        .spec()
        .rad_per_tick();
    assert!(
        worst <= ax_tick + 1e-9,
        "moved {worst} rad after the E-stop"
    );
    assert!(mx_tick < ax_tick);
    assert!(
        rig.events
            .iter()
            .any(|e| matches!(e, ArmEvent::Refused { reason } if reason.contains("E-stop")))
    );
    let t = rig.tick(vec![ArmCommand::ClearEstop]);
    assert!(t.estop.is_none());
    rig.tick(vec![ArmCommand::Jog {
        joint: Joint::Base,
        delta_rad: 0.2,
    }]);
    let before = rig.present(Joint::Base);
    rig.run(0.5);
    assert!((rig.present(Joint::Base) - before - 0.2).abs() < 0.01);
}

#[test]
fn targets_outside_the_limits_are_clamped_and_reported() {
    let mut rig = Rig::new();
    rig.tick(vec![ArmCommand::SetSpeedScale(1.0)]);
    rig.tick(vec![ArmCommand::Jog {
        joint: Joint::Wrist,
        delta_rad: 3.0,
    }]);
    let t = rig.run(1.0);
    let lim = ArmConfig::builtin().limits();
    assert!((t.target_rad[Joint::Wrist.index()] - lim.max_rad[Joint::Wrist.index()]).abs() < 1e-12);
    assert!((rig.present(Joint::Wrist) - lim.max_rad[Joint::Wrist.index()]).abs() < 0.01);
    assert!(t.clamped_total >= 1);
    assert!(
        rig.events
            .iter()
            .any(|e| matches!(e, ArmEvent::Clamped(c) if c.joint == Joint::Wrist))
    );
    rig.tick(vec![ArmCommand::MoveTo {
        target_rad: [0.0, -3.0, 0.0, 0.0, 0.0, 0.0],
    }]);
    let t = rig.run(2.0);
    assert!((t.present_rad()[1] - lim.min_rad[1]).abs() < 0.01);
    for j in Joint::ALL {
        assert!(
            lim.contains(j, t.present_rad()[j.index()]),
            "{j} left its limits"
        );
    }
}

#[test]
fn torque_off_goes_limp_follows_the_hand_and_torque_on_holds_there() {
    let mut rig = Rig::new();
    rig.tick(vec![ArmCommand::Torque(false)]);
    let t = rig.tick(vec![ArmCommand::Jog {
        joint: Joint::Base,
        delta_rad: 0.3,
    }]);
    assert!(!t.torque_on);
    assert!(
        rig.events
            .iter()
            .any(|e| matches!(e, ArmEvent::Refused { reason } if reason.contains("torque is off")))
    );
    rig.world.lock().unwrap().push_joint(Joint::Shoulder, -0.7);
    let t = rig.run(0.05);
    assert!((rig.present(Joint::Shoulder) + 0.7).abs() < 0.002);
    assert!(
        (t.target_rad[1] + 0.7).abs() < 0.002,
        "target follows the hand"
    );
    rig.tick(vec![ArmCommand::Torque(true)]);
    rig.run(0.5);
    assert!(
        (rig.present(Joint::Shoulder) + 0.7).abs() < 0.002,
        "no jump on torque on"
    );
}

#[test]
fn a_lost_link_raises_the_estop_and_comes_back_stopped() {
    let mut rig = Rig::new();
    rig.tick(vec![ArmCommand::Jog {
        joint: Joint::Base,
        delta_rad: 1.0,
    }]);
    *rig.link_down.lock().unwrap() = true;
    let t = rig.tick(vec![]);
    assert!(t.link_error.as_deref().unwrap().contains("vanished"));
    assert!(t.estop.as_deref().unwrap().contains("lost contact"));
    assert!(t.joints.iter().all(|j| !j.fresh));
    *rig.link_down.lock().unwrap() = false;
    let t = rig.tick(vec![]);
    assert!(t.link_error.is_none());
    assert!(
        t.estop.is_some(),
        "stays stopped until the operator clears it"
    );
    assert!(
        rig.events
            .iter()
            .any(|e| matches!(e, ArmEvent::LinkRestored))
    );
}

#[test]
fn a_servo_fault_raises_the_estop_naming_the_joint() {
    let mut rig = Rig::new();
    rig.alarms.lock().unwrap()[Joint::Elbow.index()] = Alarms::OVERHEATING;
    let t = rig.tick(vec![]);
    let reason = t.estop.unwrap();
    assert!(
        reason.contains("elbow") && reason.contains("overheating"),
        "{reason}"
    );
    assert!(rig.events.iter().any(
        |e| matches!(e, ArmEvent::ServoAlarm { joint: Joint::Elbow, alarms } if alarms == &vec!["overheating"])
    ));
}

#[test]
fn home_and_grip_move_smoothly_and_halt_holds() {
    let mut rig = Rig::new();
    rig.tick(vec![ArmCommand::SetSpeedScale(1.0)]);
    rig.tick(vec![ArmCommand::MoveTo {
        target_rad: [0.5, -0.5, -0.5, 0.5, 0.0, -0.7],
    }]);
    rig.run(2.0);
    rig.tick(vec![ArmCommand::Grip(GripAction::Close), ArmCommand::Home]);
    let t = rig.run(3.0);
    let cfg = ArmConfig::builtin();
    let home = cfg.home_rad();
    for j in Joint::ARM {
        assert!(
            (t.present_rad()[j.index()] - home[j.index()]).abs() < 0.01,
            "{j}"
        );
    }
    assert!((rig.present(Joint::Grip) - cfg.gripper.closed_deg.to_radians()).abs() < 0.01);
    rig.tick(vec![ArmCommand::MoveTo {
        target_rad: [1.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    }]);
    rig.run(0.1);
    let t = rig.ctl.halt(rig.clock.now_s());
    let here = t.present_rad()[0];
    rig.run(1.0);
    assert!(
        (rig.present(Joint::Base) - here).abs() < 0.002,
        "halt holds"
    );
}

/// The torque state is the servos' own, read back over the bus: a servo that resets behind
/// armlab's back (a power dip: it starts with its torque off) shows as limp within a few tenths
/// of a second, and the arm stops rather than carrying on with one joint hanging.
#[test]
fn a_servo_that_goes_limp_by_itself_reads_torque_off_and_stops_the_arm() {
    use armlab::sim::bus::{SimFaults, sim_bus_arm};
    let cfg = ArmConfig::builtin();
    let clock = ManualClock::new();
    let world = Arc::new(Mutex::new(SimWorld::new(&cfg)));
    let hw = sim_bus_arm(
        &cfg,
        world.clone(),
        Arc::new(clock.clone()),
        false,
        &SimFaults::default(),
    );
    let mut ctl = Controller::new(hw, ControllerConfig::from_arm(&cfg), EstopHandle::new());
    let tick = |ctl: &mut Controller<_>| {
        clock.advance(TICK_S);
        ctl.tick(clock.now_s(), [])
    };
    let mut t = tick(&mut ctl);
    for _ in 0..5 {
        t = tick(&mut ctl);
    }
    assert!(t.torque_on && t.estop.is_none());
    assert!(t.joints.iter().all(|r| r.torque_on), "{:?}", t.joints);
    let elbow = Joint::Elbow.index();
    world.lock().unwrap().servos[elbow].torque_on = false;
    let mut ticks = 0;
    while t.estop.is_none() && ticks < 100 {
        t = tick(&mut ctl);
        ticks += 1;
    }
    // One servo is read back every tenth cycle, six in turn: within 60 cycles.
    assert!(ticks <= 60, "noticed after {ticks} ticks");
    assert!(!t.joints[elbow].torque_on);
    let why = t.estop.unwrap();
    assert!(why.contains("elbow") && why.contains("torque off"), "{why}");
}
