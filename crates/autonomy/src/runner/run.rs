//! What a run keeps across its phases: the goal logic, the arm's model, the plan being carried
//! out, the board as known, the grip wanted, the motion being streamed, the looks taken
//! leaning aside, the attempts on a block, the counts and the log. And what every phase does
//! with it: stream the motion one setpoint a tick, hold still, give up on a grasp, look again
//! leaning aside.

use crate::config::AutonomyConfig;
use crate::motion::Motion;
use crate::planner::Access;
use crate::scene::Percept;
use crate::state::Transition;
use crate::tasks::{Move, TaskLogic};
use armlab_arm::{ArmCommand, ArmTelemetry};
use armlab_core::config::ArmConfig;
use armlab_kinematics::{Joint, JointVector};
use nalgebra::Vector3;

use super::arm_model::ArmModel;
use super::error::RunError;
use super::limits::{
    CLOSE_AFTER_S, CLOSE_ENOUGH, LEANING_LOOKS_DEG, MOTION_STEP_MAX_S, PASS_RAD,
    SETTLE_SPEED_RAD_S, SETTLE_TIMEOUT_S, STILL_RAD_S,
};
use super::phases::{Go, Look, Phase};
use super::planning::MovePlanner;
use super::sag::SagFeedback;
use super::{RunCounts, TickOut};

/// A move as it will be carried out: the grasp and release accesses.
#[derive(Debug, Clone)]
pub(super) struct Plan {
    pub mv: Move,
    pub pick: Access,
    pub place: Access,
    /// Where the held block's centre is from the tip, in the tool's frame, mm (lower down
    /// the fingers when it was taken above its centre).
    pub held_in_tool_mm: Vector3<f64>,
    /// For a relay's first leg, the second: the block picked up again where the first puts
    /// it down (planned on the board as the first leaves it).
    pub then: Option<Box<Plan>>,
    /// Whether the way from the pick to the place was found provably clear of the blocks
    /// seen (else the arm goes round by the look pose).
    pub way_is_clear: bool,
}

/// Grip wanted.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Grip {
    Open,
    Closed,
}

/// The motion being streamed: its legs, and how far into the first it is.
#[derive(Debug, Default)]
pub(super) struct MotionStream {
    legs: Vec<Motion>,
    /// Time into the current leg on the motion's own clock, seconds: it runs with the
    /// control clock but never more than [`MOTION_STEP_MAX_S`] a tick.
    leg_s: f64,
    /// The control clock at the last tick that streamed a setpoint, seconds.
    last_tick_s: f64,
    /// What the servos still read off at the end of the current leg.
    sag: SagFeedback,
    /// The last leg may end passing its goal, as every leg before it does: nothing after it
    /// needs the arm exactly there and still (see [`Run::start_passing_motions`]).
    last_passes: bool,
}

impl MotionStream {
    /// No motion.
    pub fn is_empty(&self) -> bool {
        self.legs.is_empty()
    }

    /// Drops what is left of the motion.
    pub fn clear(&mut self) {
        self.legs.clear();
    }

    /// The leg being run, and how far into it the motion is, seconds.
    pub fn current(&self) -> Option<(&Motion, f64)> {
        self.legs.first().map(|m| (m, self.leg_s))
    }

    /// Moves the motion's clock on to the control clock's `now_s`, by at most
    /// [`MOTION_STEP_MAX_S`]: a host that stalls (a loaded computer, a slow bus) slows the
    /// motion down rather than making its setpoint jump ahead. A jump would leave the servos
    /// lagging by the whole stall, pushing at full torque to catch up, which the contact
    /// guards cannot tell from a push against a block.
    fn advance(&mut self, now_s: f64) -> f64 {
        let step = (now_s - self.last_tick_s).clamp(0.0, MOTION_STEP_MAX_S);
        self.last_tick_s = now_s;
        self.leg_s += step;
        self.leg_s
    }

    /// Starts the next leg (or the first) at the control clock's `now_s`.
    fn restart_at(&mut self, now_s: f64) {
        self.leg_s = 0.0;
        self.last_tick_s = now_s;
    }
}

/// Where the camera looks from: the look pose, or a leaning one when a block the task needs
/// was not seen (the arm standing up hides the board around the base).
#[derive(Debug)]
pub(super) struct LookFrom {
    /// The pose the next look is taken from.
    pub pose_rad: JointVector,
    /// How many leaning looks have been taken since the last planned move.
    pub leaning_taken: usize,
}

/// Everything a run keeps across its phases.
#[derive(Debug)]
pub(super) struct Run {
    pub logic: Box<dyn TaskLogic>,
    pub cfg: AutonomyConfig,
    pub arm: ArmModel,
    pub look_from: LookFrom,
    pub entered_s: f64,
    pub started_s: Option<f64>,
    pub motion: MotionStream,
    pub grip: Grip,
    /// A grasp check found a block between the closed fingers (its weight loads the arm).
    pub holding: bool,
    pub plan: Option<Plan>,
    pub percept: Option<Percept>,
    /// Grasps tried on the block being moved since one was last held.
    pub attempts_on_block: u32,
    /// Of those, the grasps whose closing fingers pushed the arm (see
    /// [`MovePlanner::pushed_on_block`]).
    pub pushed_on_block: u32,
    /// Blocks moved aside in a row to clear the way for the task's next move.
    pub clearings: u32,
    pub counts: RunCounts,
    pub log: Vec<Transition>,
    pub reason: Option<String>,
    pub last_goal: JointVector,
}

impl Run {
    /// A run of `logic` that has not started.
    pub fn new(
        logic: Box<dyn TaskLogic>,
        arm: &ArmConfig,
        cfg: AutonomyConfig,
        finger_past_tip_mm: f64,
    ) -> Self {
        let arm = ArmModel::new(arm, &cfg, finger_past_tip_mm);
        Run {
            logic,
            look_from: LookFrom {
                pose_rad: arm.look_rad,
                leaning_taken: 0,
            },
            arm,
            cfg,
            entered_s: 0.0,
            started_s: None,
            motion: MotionStream::default(),
            grip: Grip::Open,
            holding: false,
            plan: None,
            percept: None,
            attempts_on_block: 0,
            pushed_on_block: 0,
            clearings: 0,
            counts: RunCounts::default(),
            log: Vec::new(),
            reason: None,
            last_goal: [0.0; armlab_kinematics::JOINT_COUNT],
        }
    }

    /// The plan the phase carries out.
    pub fn plan(&self) -> Result<Plan, RunError> {
        self.plan.clone().ok_or(RunError::NoPlan)
    }

    /// The planner, on the board as known, from where the arm was last sent.
    pub fn planning(&self) -> MovePlanner<'_> {
        MovePlanner {
            arm: &self.arm,
            cfg: &self.cfg,
            logic: self.logic.as_ref(),
            percept: self.percept.as_ref(),
            clearings: self.clearings,
            attempts_on_block: self.attempts_on_block,
            pushed_on_block: self.pushed_on_block,
            from_rad: self.last_goal,
        }
    }

    /// The gripper angle wanted, radians.
    pub fn grip_rad(&self) -> f64 {
        match self.grip {
            Grip::Open => self.arm.grip_open_rad,
            Grip::Closed => self.arm.grip_closed_rad,
        }
    }

    /// Starts streaming `motions` now.
    pub fn start_motions(&mut self, now_s: f64, motions: Vec<Motion>) {
        self.motion.legs = motions;
        self.motion.last_passes = false;
        self.motion.restart_at(now_s);
        self.motion.sag.reset();
    }

    /// Starts `motions` whose end needs the arm only near it, not settled on it: a lift or a
    /// retreat the next move goes on from, or the way to where the camera looks from. Their
    /// last leg ends, as the legs between waypoints do, once its time is up and every joint
    /// is within [`PASS_RAD`] of the goal; waiting for a loaded servo to creep its last
    /// degree and stop would cost a few tenths of a second a move.
    pub fn start_passing_motions(&mut self, now_s: f64, motions: Vec<Motion>) {
        self.start_motions(now_s, motions);
        self.motion.last_passes = true;
    }

    /// The goal to send for `target`: past it by the sag the load model predicts, and by
    /// what the servos still read off once settling.
    fn corrected(&self, target: &JointVector) -> JointVector {
        let shaft = self.shaft_target(target);
        let ff = self.arm.load.feed_forward(target, self.carrying());
        let fb = &self.motion.sag.correction_rad;
        std::array::from_fn(|i| shaft[i] + ff[i] + fb[i])
    }

    /// Where the shafts (what the encoders read) must be for the links to be at `target`:
    /// past it by half the gear play where a load holds the link against one side.
    fn shaft_target(&self, target: &JointVector) -> JointVector {
        self.arm.load.shaft_target(target, self.carrying())
    }

    /// Whether a block is in hand: held at the last check and the fingers still closed.
    pub fn carrying(&self) -> bool {
        self.holding && self.grip == Grip::Closed
    }

    /// The load beyond gravity's on the arm joint carrying most (a contact, if large).
    pub fn heaviest_contact(&self, t: &ArmTelemetry) -> (Joint, f64) {
        let loads: JointVector = std::array::from_fn(|i| t.joints[i].load_frac);
        self.arm
            .load
            .heaviest_contact(&t.present_rad(), &loads, self.carrying())
    }

    /// Streams the current motion; true once it has ended and the arm has settled there (or,
    /// for a leg that may pass its goal, is near it).
    pub fn run_motion(
        &mut self,
        now_s: f64,
        t: &ArmTelemetry,
        out: &mut TickOut,
    ) -> Result<bool, RunError> {
        if self.motion.legs.is_empty() {
            return Ok(true);
        }
        let dt = self.motion.advance(now_s);
        let kin = &self.arm.planner.kin;
        let m = &self.motion.legs[0];
        let sp = m
            .sample(kin, dt)
            .map_err(|source| RunError::LeftWorkspace { source })?;
        let mut target = sp.position_rad;
        target[Joint::Grip.index()] = self.grip_rad();
        let max_speed = &self.arm.max_speed;
        let speed: JointVector = std::array::from_fn(|i| {
            if i == Joint::Grip.index() {
                max_speed[i]
            } else {
                let tracking = sp.velocity_rad_s[i].abs() * 1.3 + 0.08;
                // Past its end a motion only closes what the servos still lag or sag by.
                let floor = if dt >= m.duration_s() {
                    SETTLE_SPEED_RAD_S
                } else {
                    0.0
                };
                tracking.max(floor).min(max_speed[i])
            }
        });
        out.commands.push(ArmCommand::Setpoint {
            target_rad: self.corrected(&target),
            speed_rad_s: speed,
        });
        self.last_goal = target;
        if dt < m.duration_s() {
            return Ok(false);
        }
        let present = t.present_rad();
        // From here on, the shafts' target: what the encoders read when the links are there.
        let target = self.shaft_target(&target);
        let settle = self.arm.settle_rad;
        let moving = || Joint::ARM.iter().chain(std::iter::once(&Joint::Roll));
        // A leg on to a waypoint, or one whose end needs no precision, goes on as soon as the
        // arm is near its goal: the next leg starts from that goal, and the servos close what
        // they lag by on the way.
        let passes = self.motion.legs.len() > 1 || self.motion.last_passes;
        let near = moving().all(|j| (present[j.index()] - target[j.index()]).abs() < PASS_RAD);
        if passes && near {
            self.motion.legs.remove(0);
            self.motion.restart_at(now_s);
            self.motion.sag.reset();
            return Ok(self.motion.legs.is_empty());
        }
        let arrived =
            moving().all(|j| (present[j.index()] - target[j.index()]).abs() < settle[j.index()]);
        let still = moving().all(|j| t.joints[j.index()].speed_rad_s.abs() < STILL_RAD_S);
        let max_rad = self.arm.load.max_correction_rad();
        self.motion
            .sag
            .settle(&target, &present, still && !arrived, &settle, max_rad);
        let timed_out = dt > m.duration_s() + SETTLE_TIMEOUT_S;
        // A servo with a dead band (or at the end of its range) may rest a tick or two off
        // however its goal is moved: still and close after a while is there.
        let close = moving().all(|j| {
            (present[j.index()] - target[j.index()]).abs() < settle[j.index()] * CLOSE_ENOUGH
        });
        let close_enough = close && still && dt > m.duration_s() + CLOSE_AFTER_S;
        // A servo that reports a little speed while holding still against gravity would
        // never count as stopped: at the timeout, having arrived is enough.
        if (arrived && still) || close_enough || timed_out {
            let arrived = arrived || close;
            if !arrived {
                let worst = Joint::ARM
                    .iter()
                    .max_by(|a, b| {
                        (present[a.index()] - target[a.index()])
                            .abs()
                            .total_cmp(&(present[b.index()] - target[b.index()]).abs())
                    })
                    .copied()
                    .unwrap_or(Joint::Base);
                return Err(RunError::NotReached {
                    joint: worst,
                    off_deg: (present[worst.index()] - target[worst.index()])
                        .abs()
                        .to_degrees(),
                });
            }
            self.motion.legs.remove(0);
            self.motion.restart_at(now_s);
            if !self.motion.legs.is_empty() {
                self.motion.sag.reset();
            }
            return Ok(self.motion.legs.is_empty());
        }
        Ok(false)
    }

    /// Holds the grip where it is wanted while a phase waits on something else.
    pub fn hold(&mut self, out: &mut TickOut) {
        out.commands.push(ArmCommand::Setpoint {
            target_rad: self.holding_setpoint(),
            speed_rad_s: self.arm.max_speed,
        });
    }

    /// What [`Self::hold`] sends now: the last goal, corrected for the load as it is.
    pub fn holding_setpoint(&self) -> JointVector {
        let mut target = self.last_goal;
        target[Joint::Grip.index()] = self.grip_rad();
        self.corrected(&target)
    }

    /// Holds the arm's joints at `arm_rad` (a setpoint taken earlier) while the grip goes
    /// where it is told.
    pub fn hold_arm_at(&mut self, arm_rad: &JointVector, out: &mut TickOut) {
        let mut target = self.holding_setpoint();
        for j in Joint::ALL {
            if j != Joint::Grip {
                target[j.index()] = arm_rad[j.index()];
            }
        }
        out.commands.push(ArmCommand::Setpoint {
            target_rad: target,
            speed_rad_s: self.arm.max_speed,
        });
    }

    /// A grasp that failed (`why`): looked for again (first backing up the way the fingers
    /// came down when the descent `stopped_short`), or after too many attempts on the block,
    /// the end of the task.
    pub fn failed_grasp(&mut self, why: String, stopped_short: bool) -> Go {
        self.attempts_on_block += 1;
        self.grip = Grip::Open;
        if self.attempts_on_block >= self.cfg.grasp.max_attempts {
            let color = self.plan.as_ref().map(|p| format!("{:?}", p.mv.pick.color));
            Go::to(
                Phase::Aborted,
                format!(
                    "could not grasp the {} block in {} attempts",
                    color.unwrap_or_default().to_lowercase(),
                    self.attempts_on_block
                ),
            )
        } else {
            self.counts.grasp_retries += 1;
            Go::to(Phase::Look(Look::board().backing_up(stopped_short)), why)
        }
    }

    /// Looks again with the arm leaning away, one side then the other (the arm standing up
    /// may hide a block: `why` says which), keeping what the looks before saw (`percept`), as
    /// the look `then` (of the board, or checking a release).
    pub fn look_leaning(&mut self, percept: Percept, then: Look, why: &str) -> Go {
        let lean = LEANING_LOOKS_DEG[self.look_from.leaning_taken];
        self.look_from.leaning_taken += 1;
        self.look_from.pose_rad = self.arm.look_rad;
        self.look_from.pose_rad[Joint::Shoulder.index()] = lean.to_radians();
        Go::to(
            Phase::Look(then.after(percept)),
            format!("{why}: looking again with the arm leaning aside"),
        )
    }

    /// Whether another leaning look may be taken.
    pub fn may_look_leaning(&self) -> bool {
        self.look_from.leaning_taken < LEANING_LOOKS_DEG.len()
    }
}
