//! A replay of a taught path streamed to the arm one setpoint per control tick: the same
//! code for the console (inside the control loop, through the pilot) and for headless runs
//! in simulated time (`armlab repeat`). Each pass is planned from where the arm is when it
//! starts (smooth legs, zero velocity at every waypoint, see [`Replay`]); a pass ends once
//! its plan is over and the arm has settled on the last waypoint, then the next pass starts
//! or the replay is finished. An E-stop, torque going off or a stop request ends it at once.

use super::teach::{PathSample, Replay, ReplaySpeed, TaughtPath, sample_of};
use armlab_arm::{ArmCommand, ArmTelemetry};
use armlab_core::config::ArmConfig;
use armlab_kinematics::{JOINT_COUNT, Joint, JointVector, Kinematics};

/// How close every arm joint (and the roll) must be to the last waypoint for a pass to end,
/// radians (a little under two AX-12A ticks).
pub const PASS_SETTLE_RAD: f64 = 0.01;
/// Longest wait for the arm to settle at the end of a pass, seconds.
pub const PASS_SETTLE_TIMEOUT_S: f64 = 1.0;

/// How a replay ended.
#[derive(Debug, Clone, PartialEq)]
pub enum ReplayEnd {
    /// Every pass was made.
    Finished,
    /// Stopped before the end, and why.
    Stopped(String),
}

/// What one tick of a replay asks for.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ReplayTick {
    /// Commands for the arm, this tick.
    pub commands: Vec<ArmCommand>,
    /// The executed path's sample of the previous tick (its setpoint and the joints read
    /// then), once there is one.
    pub sample: Option<PathSample>,
}

/// A replay in progress.
#[derive(Debug, Clone)]
pub struct ReplayRun {
    path: TaughtPath,
    speed: ReplaySpeed,
    loops: Option<u32>,
    kin: Kinematics,
    max_speed: JointVector,
    grip_rad: (f64, f64),
    plan: Option<Replay>,
    passes_started: u32,
    pass_start_s: f64,
    started_s: Option<f64>,
    last: Option<(f64, JointVector)>,
    ended: Option<ReplayEnd>,
}

impl ReplayRun {
    /// A replay of `path` at `speed`, `loops` passes (`None`: until stopped), on an arm
    /// configured by `arm`.
    pub fn new(path: TaughtPath, arm: &ArmConfig, speed: ReplaySpeed, loops: Option<u32>) -> Self {
        ReplayRun {
            path,
            speed,
            loops: loops.map(|n| n.max(1)),
            kin: arm.kinematics(),
            max_speed: arm.max_speed_rad_s(),
            grip_rad: (
                arm.gripper.open_deg.to_radians(),
                arm.gripper.closed_deg.to_radians(),
            ),
            plan: None,
            passes_started: 0,
            pass_start_s: 0.0,
            started_s: None,
            last: None,
            ended: None,
        }
    }

    /// The path replayed.
    pub fn path(&self) -> &TaughtPath {
        &self.path
    }

    /// The speed.
    pub fn speed(&self) -> ReplaySpeed {
        self.speed
    }

    /// Passes asked for (`None`: until stopped).
    pub fn loops(&self) -> Option<u32> {
        self.loops
    }

    /// Passes started so far (the one under way included).
    pub fn passes_started(&self) -> u32 {
        self.passes_started
    }

    /// The planned duration of the pass under way, seconds.
    pub fn pass_duration_s(&self) -> f64 {
        self.plan.as_ref().map_or(0.0, Replay::duration_s)
    }

    /// Seconds since the first tick.
    pub fn elapsed_s(&self, now_s: f64) -> f64 {
        self.started_s.map_or(0.0, |s| now_s - s)
    }

    /// How it ended, once it has.
    pub fn ended(&self) -> Option<&ReplayEnd> {
        self.ended.as_ref()
    }

    /// Stops the replay at once: the arm holds where it is from the next tick.
    pub fn stop(&mut self, reason: impl Into<String>) -> Vec<ArmCommand> {
        if self.ended.is_none() {
            self.ended = Some(ReplayEnd::Stopped(reason.into()));
        }
        vec![ArmCommand::Stop]
    }

    fn plan_pass(&mut self, now_s: f64, from: &JointVector) {
        self.plan = Some(Replay::new(
            &self.path,
            from,
            &self.max_speed,
            self.speed,
            1,
            self.grip_rad,
        ));
        self.pass_start_s = now_s;
        self.passes_started += 1;
    }

    /// One control tick at `now_s`, given the last tick's telemetry `t`.
    pub fn step(&mut self, now_s: f64, t: &ArmTelemetry) -> ReplayTick {
        let mut out = ReplayTick::default();
        if self.ended.is_some() {
            return out;
        }
        let start = *self.started_s.get_or_insert(now_s);
        let present = t.present_rad();
        // The setpoint sent last tick against the joints read in that tick.
        if let Some((at_s, q)) = self.last.take() {
            out.sample = Some(sample_of(&self.kin, at_s - start, &q, &present));
        }
        if let Some(r) = &t.estop {
            out.commands = self.stop(format!("E-stop: {r}"));
            return out;
        }
        if !t.torque_on {
            out.commands = self.stop("torque went off");
            return out;
        }
        if self.plan.is_none() {
            self.plan_pass(now_s, &present);
        }
        let Some(plan) = &self.plan else {
            return out;
        };
        let dt = now_s - self.pass_start_s;
        let (q, v) = plan.sample(dt);
        if dt > plan.duration_s() {
            let settled = Joint::ARM
                .iter()
                .chain(std::iter::once(&Joint::Roll))
                .all(|j| (present[j.index()] - q[j.index()]).abs() < PASS_SETTLE_RAD);
            if settled || dt > plan.duration_s() + PASS_SETTLE_TIMEOUT_S {
                if self.loops.is_some_and(|n| self.passes_started >= n) {
                    self.ended = Some(ReplayEnd::Finished);
                    out.commands.push(ArmCommand::Stop);
                    return out;
                }
                self.plan_pass(now_s, &present);
                return self.step_planned(now_s, out);
            }
        }
        self.send(now_s, q, v, &mut out);
        out
    }

    /// The first tick of a new pass.
    fn step_planned(&mut self, now_s: f64, mut out: ReplayTick) -> ReplayTick {
        if let Some(plan) = &self.plan {
            let (q, v) = plan.sample(now_s - self.pass_start_s);
            self.send(now_s, q, v, &mut out);
        }
        out
    }

    fn send(&mut self, now_s: f64, q: JointVector, v: JointVector, out: &mut ReplayTick) {
        // A little faster than the path, so the servos keep up; the grip at full speed.
        let speed_rad_s: [f64; JOINT_COUNT] = std::array::from_fn(|i| {
            if i == Joint::Grip.index() {
                self.max_speed[i]
            } else {
                (v[i].abs() * 1.3 + 0.08).min(self.max_speed[i])
            }
        });
        out.commands.push(ArmCommand::Setpoint {
            target_rad: q,
            speed_rad_s,
        });
        self.last = Some((now_s, q));
    }
}
