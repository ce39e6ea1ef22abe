//! The controller: one synchronous `tick` that checks the E-stop, reads the servos, applies
//! commands, advances any trajectory, clamps and writes goals. The console runs it on its own
//! thread at a fixed rate on the wall clock; headless runs call it in lockstep with the
//! simulator on simulated time. The same code either way.

use super::command::{ArmCommand, ArmEvent, ArmTelemetry, GripAction};
use super::estop::EstopHandle;
use super::hardware::{ArmHardware, JointGoal, JointReading};
use super::limited::Limited;
use armlab_core::config::ArmConfig;
use armlab_kinematics::{JOINT_COUNT, Joint, JointTrajectory, JointVector, Kinematics, Profile};

/// Static facts the controller needs from the arm's configuration.
#[derive(Debug, Clone)]
pub struct ControllerConfig {
    /// Kinematics, with the effective limits.
    pub kinematics: Kinematics,
    /// No-load speed of each joint's servo, rad/s.
    pub max_speed_rad_s: JointVector,
    /// Home pose, radians.
    pub home_rad: JointVector,
    /// Grip angle open, radians.
    pub grip_open_rad: f64,
    /// Grip angle closed, radians.
    pub grip_closed_rad: f64,
}

impl ControllerConfig {
    /// From `arm.toml`.
    pub fn from_arm(cfg: &ArmConfig) -> Self {
        ControllerConfig {
            kinematics: cfg.kinematics(),
            max_speed_rad_s: cfg.max_speed_rad_s(),
            home_rad: cfg.home_rad(),
            grip_open_rad: cfg.gripper.open_deg.to_radians(),
            grip_closed_rad: cfg.gripper.closed_deg.to_radians(),
        }
    }
}

/// Consecutive failed reads of one joint after which the arm is stopped (0.5 s at 100 Hz).
pub const STALE_LIMIT_TICKS: u32 = 50;

/// Smallest and default speed scales.
pub const MIN_SPEED_SCALE: f64 = 0.02;
/// Speed scale a new controller starts with: a third of no-load speed.
pub const DEFAULT_SPEED_SCALE: f64 = 0.3;

/// Drives one arm.
#[derive(Debug)]
pub struct Controller<H: ArmHardware> {
    hw: Limited<H>,
    cfg: ControllerConfig,
    estop: EstopHandle,
    /// The E-stop was seen engaged and the hold was written.
    estop_handled: bool,
    /// Setpoint sent this tick (moves along a trajectory).
    target_rad: JointVector,
    /// Where the arm is headed: the end of the trajectory, or the jog goal.
    goal_rad: JointVector,
    speed_scale: f64,
    torque_on: bool,
    trajectory: Option<(JointTrajectory, f64)>,
    /// Speeds of a streamed setpoint, while one is being followed.
    setpoint_speed: Option<JointVector>,
    readings: [JointReading; JOINT_COUNT],
    connected: bool,
    link_error: Option<String>,
    alarms_seen: [u8; JOINT_COUNT],
    /// Joints whose servo read torque off while it should be on, as last checked.
    limp_seen: [bool; JOINT_COUNT],
    /// The tick the torque was last switched in.
    torque_switched_tick: Option<u64>,
    /// Consecutive ticks each joint's read failed.
    stale_ticks: [u32; JOINT_COUNT],
    tick: u64,
    clamped_total: u64,
    events: Vec<ArmEvent>,
}

impl<H: ArmHardware> Controller<H> {
    /// A controller for `hw`. Torque is switched on at the first tick that reaches the arm,
    /// holding wherever the arm is.
    pub fn new(hw: H, cfg: ControllerConfig, estop: EstopHandle) -> Self {
        let limits = cfg.kinematics.limits;
        Controller {
            hw: Limited::new(hw, limits),
            target_rad: cfg.home_rad,
            goal_rad: cfg.home_rad,
            cfg,
            estop,
            estop_handled: false,
            speed_scale: DEFAULT_SPEED_SCALE,
            torque_on: false,
            trajectory: None,
            setpoint_speed: None,
            readings: [JointReading::default(); JOINT_COUNT],
            connected: false,
            link_error: None,
            alarms_seen: [0; JOINT_COUNT],
            limp_seen: [false; JOINT_COUNT],
            torque_switched_tick: None,
            stale_ticks: [0; JOINT_COUNT],
            tick: 0,
            clamped_total: 0,
            events: Vec::new(),
        }
    }

    /// The E-stop this controller obeys.
    pub fn estop(&self) -> &EstopHandle {
        &self.estop
    }

    /// The arm being driven.
    pub fn hardware(&self) -> &H {
        self.hw.inner()
    }

    /// The arm being driven, mutably (the simulator's test hooks use this).
    pub fn hardware_mut(&mut self) -> &mut H {
        self.hw.inner_mut()
    }

    /// Static configuration.
    pub fn config(&self) -> &ControllerConfig {
        &self.cfg
    }

    /// Events since the last call.
    pub fn take_events(&mut self) -> Vec<ArmEvent> {
        std::mem::take(&mut self.events)
    }

    /// True while a trajectory is being followed.
    pub fn is_following(&self) -> bool {
        self.trajectory.is_some()
    }

    /// One control tick at clock time `now_s`.
    pub fn tick(
        &mut self,
        now_s: f64,
        commands: impl IntoIterator<Item = ArmCommand>,
    ) -> ArmTelemetry {
        self.tick += 1;
        // The E-stop is checked before anything else: no command of this tick may move the arm.
        let estop_now = self.estop.is_engaged();

        match self.hw.read_joints() {
            Ok(r) => {
                self.readings = r;
                if self.link_error.take().is_some() {
                    self.events.push(ArmEvent::LinkRestored);
                    // The servos may have lost power with the link: set them up again,
                    // holding wherever the arm is now.
                    self.connected = false;
                }
                if !self.connected {
                    self.connect();
                }
            }
            Err(e) => {
                let error = e.to_string();
                if self.link_error.is_none() {
                    self.events.push(ArmEvent::LinkLost {
                        error: error.clone(),
                    });
                    self.estop.engage(format!(
                        "lost contact with the arm: {error}. Check the cable and power, then clear the E-stop"
                    ));
                }
                for r in &mut self.readings {
                    r.fresh = false;
                }
                self.link_error = Some(error);
                return self.telemetry(now_s);
            }
        }

        self.check_alarms();
        self.check_stale();
        self.check_torque();
        let estop_now = estop_now || self.estop.is_engaged();
        if estop_now && !self.estop_handled {
            self.hold_here();
            self.estop_handled = true;
            self.events.push(ArmEvent::EstopEngaged {
                reason: self.estop.reason().unwrap_or_default(),
            });
        }

        for c in commands {
            self.apply(c, now_s);
        }

        if let Some((traj, start)) = &self.trajectory {
            let t = now_s - start;
            let s = traj.sample(t);
            self.target_rad = s.position_rad;
            if t >= traj.duration_s {
                self.trajectory = None;
            }
        }
        let (clamped, clamps) = self.cfg.kinematics.limits.clamp(&self.target_rad);
        self.target_rad = clamped;
        self.report_clamps(clamps);

        if self.torque_on {
            let goals = self.goals(now_s);
            if let Err(e) = self.hw.write_goals(&goals) {
                self.events.push(ArmEvent::Refused {
                    reason: format!("could not send goals: {e}"),
                });
            }
            let late = self.hw.take_clamps();
            self.report_clamps(late);
        } else {
            // Limp: follow the arm wherever hands move it, so torque-on does not jump.
            self.target_rad = self.present_rad();
            self.goal_rad = self.target_rad;
        }
        self.telemetry(now_s)
    }

    /// Stops motion and holds the present position (used on quit).
    pub fn halt(&mut self, now_s: f64) -> ArmTelemetry {
        self.tick(now_s, [ArmCommand::Stop])
    }

    fn connect(&mut self) {
        self.connected = true;
        self.target_rad = self.present_rad();
        self.goal_rad = self.target_rad;
        self.torque_switched_tick = Some(self.tick);
        match self.hw.set_torque(true) {
            Ok(()) => self.torque_on = true,
            Err(e) => self.events.push(ArmEvent::Refused {
                reason: format!("could not switch torque on: {e}"),
            }),
        }
        self.events.push(ArmEvent::Info(format!(
            "connected to {}; holding the present pose",
            self.hw.describe()
        )));
    }

    fn present_rad(&self) -> JointVector {
        self.readings.map(|r| r.position_rad)
    }

    fn hold_here(&mut self) {
        self.trajectory = None;
        self.setpoint_speed = None;
        self.target_rad = self.present_rad();
        self.goal_rad = self.target_rad;
    }

    fn check_alarms(&mut self) {
        for j in Joint::ALL {
            let a = self.readings[j.index()].alarms;
            if a.0 != self.alarms_seen[j.index()] {
                self.alarms_seen[j.index()] = a.0;
                if !a.is_clear() {
                    self.events.push(ArmEvent::ServoAlarm {
                        joint: j,
                        alarms: a.names(),
                    });
                    if a.is_fault() {
                        self.estop.engage(format!(
                            "servo fault on {j}: {}. Let it cool or check the supply, then clear the E-stop",
                            a.names().join(", ")
                        ));
                    }
                }
            }
        }
    }

    /// A servo that reads its torque off while the arm holds with torque on has let its joint
    /// go limp by itself (an alarm's shutdown, or a reset after a power dip: servos start with
    /// their torque off): stop the arm, once per such change.
    fn check_torque(&mut self) {
        // This tick's readings were taken before a switch made in it (connecting switches
        // the torque on): the next tick's tell.
        if self.torque_switched_tick == Some(self.tick) {
            return;
        }
        for j in Joint::ALL {
            let r = &self.readings[j.index()];
            let limp = self.torque_on && r.fresh && !r.torque_on;
            if limp && !self.limp_seen[j.index()] {
                self.estop.engage(format!(
                    "the {j} servo reads its torque off though it was switched on (a servo starts limp after a power dip): check the supply, clear the E-stop and switch the torque on again"
                ));
            }
            self.limp_seen[j.index()] = limp;
        }
    }

    /// A joint whose servo has not answered for [`STALE_LIMIT_TICKS`] ticks in a row cannot
    /// be controlled safely: stop the arm.
    fn check_stale(&mut self) {
        for j in Joint::ALL {
            let i = j.index();
            if self.readings[i].fresh {
                self.stale_ticks[i] = 0;
                continue;
            }
            self.stale_ticks[i] += 1;
            if self.stale_ticks[i] == STALE_LIMIT_TICKS {
                self.estop.engage(format!(
                    "the {j} servo stopped answering ({STALE_LIMIT_TICKS} reads in a row failed). Check its cable and ID, then clear the E-stop"
                ));
            }
        }
    }

    fn report_clamps(&mut self, clamps: Vec<armlab_kinematics::Clamp>) {
        self.clamped_total += clamps.len() as u64;
        self.events
            .extend(clamps.into_iter().map(ArmEvent::Clamped));
    }

    fn refuse(&mut self, reason: impl Into<String>) {
        self.events.push(ArmEvent::Refused {
            reason: reason.into(),
        });
    }

    fn apply(&mut self, c: ArmCommand, now_s: f64) {
        if self.estop.is_engaged() {
            match c {
                ArmCommand::ClearEstop => {
                    self.estop.clear();
                    self.estop_handled = false;
                    self.hold_here();
                    self.events.push(ArmEvent::EstopCleared);
                }
                ArmCommand::Torque(false) => self.set_torque(false),
                ArmCommand::Stop | ArmCommand::SetSpeedScale(_) => self.apply_unlocked(c, now_s),
                _ => self.refuse("E-stop engaged: clear it first (c)"),
            }
            return;
        }
        self.apply_unlocked(c, now_s);
    }

    fn apply_unlocked(&mut self, c: ArmCommand, now_s: f64) {
        if !matches!(
            c,
            ArmCommand::Setpoint { .. } | ArmCommand::SetSpeedScale(_)
        ) {
            self.setpoint_speed = None;
        }
        let needs_torque = matches!(
            c,
            ArmCommand::Jog { .. }
                | ArmCommand::MoveTo { .. }
                | ArmCommand::Follow(_)
                | ArmCommand::Setpoint { .. }
                | ArmCommand::Home
                | ArmCommand::Grip(_)
        );
        if needs_torque && !self.torque_on {
            self.refuse("torque is off: switch it on first (t)");
            return;
        }
        match c {
            ArmCommand::Jog { joint, delta_rad } => {
                // Steps add to the goal, so presses during a move are not lost.
                self.trajectory = None;
                self.goal_rad[joint.index()] += delta_rad;
                let (goal, clamps) = self.cfg.kinematics.limits.clamp(&self.goal_rad);
                self.report_clamps(clamps);
                self.goal_rad = goal;
                self.target_rad = goal;
            }
            ArmCommand::MoveTo { target_rad } => self.move_to(target_rad, now_s),
            ArmCommand::Setpoint {
                target_rad,
                speed_rad_s,
            } => {
                self.trajectory = None;
                let (target, clamps) = self.cfg.kinematics.limits.clamp(&target_rad);
                self.report_clamps(clamps);
                self.target_rad = target;
                self.goal_rad = target;
                self.setpoint_speed = Some(speed_rad_s);
            }
            ArmCommand::Follow(traj) => {
                self.goal_rad = traj.sample(traj.duration_s).position_rad;
                self.trajectory = Some((*traj, now_s));
            }
            ArmCommand::SetSpeedScale(s) => {
                self.speed_scale = if s.is_finite() {
                    s.clamp(MIN_SPEED_SCALE, 1.0)
                } else {
                    DEFAULT_SPEED_SCALE
                };
            }
            ArmCommand::Torque(on) => self.set_torque(on),
            ArmCommand::Home => {
                // Going home never drops what the gripper holds: the grip keeps its goal.
                let mut home = self.cfg.home_rad;
                home[Joint::Grip.index()] = self.goal_rad[Joint::Grip.index()];
                self.move_to(home, now_s)
            }
            ArmCommand::Grip(a) => {
                let grip = match a {
                    GripAction::Open => self.cfg.grip_open_rad,
                    GripAction::Close => self.cfg.grip_closed_rad,
                };
                let i = Joint::Grip.index();
                self.goal_rad[i] = grip;
                self.target_rad[i] = grip;
                if let Some((traj, _)) = &mut self.trajectory {
                    // The grip moves on its own; a running arm move keeps going.
                    traj.joints[i] = armlab_kinematics::trajectory::Polynomial {
                        coefficients: [grip, 0.0, 0.0, 0.0, 0.0, 0.0],
                    };
                }
            }
            ArmCommand::Stop => self.hold_here(),
            ArmCommand::ClearEstop => {}
        }
    }

    fn set_torque(&mut self, on: bool) {
        self.torque_switched_tick = Some(self.tick);
        match self.hw.set_torque(on) {
            Ok(()) => {
                self.torque_on = on;
                self.hold_here();
            }
            Err(e) => self.refuse(format!("could not switch torque: {e}")),
        }
    }

    fn move_to(&mut self, target_rad: JointVector, now_s: f64) {
        let (target, clamps) = self.cfg.kinematics.limits.clamp(&target_rad);
        self.report_clamps(clamps);
        let speeds = self.cfg.max_speed_rad_s.map(|v| v * self.speed_scale);
        let traj = JointTrajectory::rest_to_rest(
            Profile::Quintic,
            &self.target_rad,
            &target,
            &speeds,
            0.05,
        );
        self.goal_rad = target;
        self.trajectory = Some((traj, now_s));
    }

    fn goals(&self, now_s: f64) -> [JointGoal; JOINT_COUNT] {
        let scaled = self.cfg.max_speed_rad_s.map(|v| v * self.speed_scale);
        let traj_speed = self.trajectory.as_ref().map(|(t, start)| {
            let s = t.sample(now_s - start);
            s.velocity_rad_s
        });
        std::array::from_fn(|i| {
            let speed = match (traj_speed, self.setpoint_speed) {
                // Track the moving setpoint: a little faster than the path so the servo keeps up.
                (Some(v), _) => (v[i].abs() * 1.5 + 0.05).min(self.cfg.max_speed_rad_s[i]),
                (None, Some(v)) => v[i].clamp(1e-3, self.cfg.max_speed_rad_s[i]),
                (None, None) => scaled[i],
            };
            JointGoal {
                position_rad: self.target_rad[i],
                speed_rad_s: speed,
            }
        })
    }

    fn telemetry(&self, now_s: f64) -> ArmTelemetry {
        let kin = &self.cfg.kinematics;
        ArmTelemetry {
            tick: self.tick,
            time_s: now_s,
            joints: self.readings,
            target_rad: self.target_rad,
            goal_rad: self.goal_rad,
            pose: kin.forward(&self.present_rad()),
            target_pose: kin.forward(&self.target_rad),
            estop: self.estop.reason(),
            torque_on: self.torque_on,
            speed_scale: self.speed_scale,
            following: self.trajectory.is_some(),
            link_error: self.link_error.clone(),
            hardware: self.hw.describe(),
            link: self.hw.link_stats(),
            clamped_total: self.clamped_total,
            control_hz: 0.0,
        }
    }
}
