//! The task runner: the state machine that turns the goal logic's moves into motions, one
//! setpoint per control tick, checks the grasp by the grip servo's load and the release by
//! looking again, and stops at once on abort, E-stop, servo fault or a camera that stops.
//! It sees the world only through the arm's telemetry and the detector's percepts.

use super::clearance::{Holding, safe_path};
use super::config::AutonomyConfig;
use super::looks::{is_same_block, merge_looks, remember_hidden, take_off, unaccounted_for};
use super::motion::{Motion, joint_move, line_move_turning};
use super::planner::{Access, PlanError, Planner, closing_yaw, wrap_quarter};
use super::scene::{BLOCK_MM, Percept, SeenBlock};
use super::state::{State, Transition};
use super::tasks::{Move, TaskError, TaskLogic};
use armlab_arm::{ArmCommand, ArmTelemetry};
use armlab_core::config::ArmConfig;
use armlab_kinematics::{Elbow, JOINT_COUNT, Joint, JointVector, Target};
use armlab_vision::BlockColour;
use nalgebra::Vector3;
use serde::Serialize;

mod planning;

/// What the runner needs each tick.
#[derive(Debug)]
pub struct TickIn<'a> {
    /// Clock time, seconds.
    pub now_s: f64,
    /// This tick's telemetry.
    pub telemetry: &'a ArmTelemetry,
    /// A look at the board, when one was asked for and is ready.
    pub percept: Option<Percept>,
    /// The camera failed to deliver the look asked for.
    pub camera_error: Option<String>,
}

/// What the runner asks for this tick.
#[derive(Debug, Default, Clone, PartialEq)]
pub struct TickOut {
    /// Commands for the arm, this tick.
    pub commands: Vec<ArmCommand>,
    /// Asks for a look at the board taken at or after this time.
    pub want_percept_after_s: Option<f64>,
}

/// Counters for the report.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct RunCounts {
    /// Grasps tried.
    pub grasp_attempts: u32,
    /// Grasps tried again after one failed.
    pub grasp_retries: u32,
    /// Blocks placed (checked by looking).
    pub placed: u32,
    /// Blocks placed again after a release check failed.
    pub place_retries: u32,
    /// Looks at the board.
    pub looks: u32,
}

/// How far a run has got, for the console.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RunStatus {
    /// Current state.
    pub state: State,
    /// Blocks in place of blocks in all.
    pub progress: (usize, usize),
    /// Seconds since the start.
    pub elapsed_s: f64,
    /// What the current move is for.
    pub doing: Option<String>,
    /// Counters.
    pub counts: RunCounts,
    /// Why the run ended, if it ended other than done.
    pub reason: Option<String>,
}

#[derive(Debug, Clone)]
struct Plan {
    mv: Move,
    pick: Access,
    place: Access,
    /// Where the held block's centre is from the tip, in the tool's frame, mm (lower down
    /// the fingers when it was taken above its centre).
    held_in_tool_mm: Vector3<f64>,
    /// For a relay's first leg, the second: the block picked up again where the first puts
    /// it down (planned on the board as the first leaves it).
    then: Option<Box<Plan>>,
    /// Whether the way from the pick to the place was found provably clear of the blocks
    /// seen (else the arm goes round by the look pose).
    way_is_clear: bool,
}

/// Grip wanted.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Grip {
    Open,
    Closed,
}

/// The yaw of a block picked up by `pick`, relative to the fingers' closing direction, once
/// they have closed: pointing down the roll turns the fingers to its faces (up to what the
/// roll limit allows); tilted, the fingers close level and square the block to themselves.
fn grip_offset_rad(
    kin: &armlab_kinematics::Kinematics,
    b: &SeenBlock,
    pick: &super::planner::Access,
) -> f64 {
    if (pick.at.pitch_rad - std::f64::consts::FRAC_PI_2).abs() > 1e-6 {
        0.0
    } else {
        wrap_quarter(b.yaw_rad - closing_yaw(kin, &pick.at_rad))
    }
}

/// The tool's rotation (columns: its x, y, z axes in the world) for joint angles `q`.
fn tool_rotation(kin: &armlab_kinematics::Kinematics, q: &JointVector) -> nalgebra::Matrix3<f64> {
    kin.chain
        .tool_frame(q)
        .fixed_view::<3, 3>(0, 0)
        .into_owned()
}

/// Shoulder angles of the looks taken when a block the task needs is not seen, degrees: the
/// arm leaning away one way then the other, so that the board around the base, which the
/// arm standing up hides from the camera above, is in view.
const LEANING_LOOKS_DEG: [f64; 2] = [-60.0, 60.0];

/// The arm joint (not the gripper) under the heaviest load, and that load's fraction of
/// its servo's torque.
fn heaviest_arm_load(t: &ArmTelemetry) -> (Joint, f64) {
    Joint::ARM
        .iter()
        .map(|j| (*j, t.joints[j.index()].load_frac.abs()))
        .fold((Joint::Shoulder, 0.0), |a, b| if b.1 > a.1 { b } else { a })
}

/// How many joint moves a move that touched something goes back the way it came in.
const BACK_OFF_STEPS: usize = 4;

/// Lifts straight up from the start, mm, tried as the first waypoints of a way round blocks.
const LIFTS_BEFORE_TRANSIT_MM: [f64; 2] = [60.0, 120.0];

/// How far above the place the fingers rise after a release before the arm swings away, mm
/// (open, they reach 15 mm past the tip and the block stands 19 mm above its centre).
const RETREAT_CLEAR_MM: f64 = 45.0;

/// How far the arm rises from above a relay spot before it turns to pick the block up again
/// there, mm.
const REGRASP_LIFT_MM: f64 = 50.0;

/// Pitch changes tried for those lifts, nearest first, degrees.
const LIFT_PITCH_CHANGES_DEG: [f64; 7] = [0.0, 10.0, -10.0, 20.0, -20.0, 30.0, -30.0];

/// At most this many moves are planned in one planning step (the block first chosen, the
/// others that would do, relays and blocks moved aside, each a full pitch search): past
/// that, the way counts as blocked, so that a crowded board does not stall the run. Over
/// tasks 3-5's 20 boards each, a step that found its move needed 132 plans at most (task 3;
/// 60 in task 5, 58 in task 4); a step that finds none takes about 7 ms a plan on this
/// machine, a second at this cap, which keeps a headless run over 20 times real time.
const PLANS_PER_STEP: u32 = 150;

/// Clearing the way (a block moved aside when every way is blocked) has plans of its own, at
/// most this many: the step's may all have gone on the moves that found every way blocked.
const PLANS_TO_CLEAR_THE_WAY: u32 = 80;

/// How far above its centre a block may be taken, mm, tried in this order: near the base the
/// arm cannot bring the tip down to a block's centre, and takes it higher (the fingers still
/// reach well down its sides).
const GRASP_ABOVE_CENTRE_MM: [f64; 3] = [0.0, 6.0, 12.0];

/// At most this many blocks are tried by way of a relay for one step (see
/// [`TaskRun::plan_with_alternatives`]).
const MAX_RELAYED_CANDIDATES: usize = 3;

/// A block near a place whose top is seen no more than this above the place's support
/// height is one the block stands on (or lower), mm: the depth camera's error on a top.
const SUPPORT_TOP_SLACK_MM: f64 = 4.0;
/// The steepest pitch a block is picked up at, degrees: past 90 the tool leans back towards
/// the base, so a block near the base, where a tilted pick is past the elbow's limit, can be
/// taken a quarter turn from a high place's tilt.
const PICK_PITCHES_DEG: std::ops::RangeInclusive<i32> = 0..=135;

/// The pitches tried at a place, deg: its own preferred ones, then the rest of the pitch
/// search.
fn place_pitch_order(preferred_deg: &[i32]) -> Vec<i32> {
    let mut order: Vec<i32> = preferred_deg.to_vec();
    for q in armlab_kinematics::ik::pitch_search_order() {
        if !order.contains(&q) {
            order.push(q);
        }
    }
    order
}

/// Whether a block of the colour `plan` put down is seen within `mm` of its place, at
/// whatever level: [`NEAR_PLACE_MM`] is anywhere near it (off it perhaps, but in sight),
/// [`OVER_PLACE_MM`] right over it.
fn seen_within_of_place(p: &Percept, plan: &Plan, mm: f64) -> bool {
    let t = &plan.mv.place;
    p.blocks
        .iter()
        .any(|b| b.color == plan.mv.pick.color && b.distance_xy(t.x_mm, t.y_mm) < mm)
}

/// How near its place a block put down counts as seen near it, mm.
const NEAR_PLACE_MM: f64 = BLOCK_MM;
/// How near its place a block put down counts as right over it, mm.
const OVER_PLACE_MM: f64 = 5.0;

/// What the planner calls block `b`, and its place, in its errors (the way clearing tells
/// from them which of the two was blocked).
fn block_name(b: &SeenBlock) -> String {
    format!("the {:?} block", b.color).to_lowercase()
}

fn place_name(b: &SeenBlock) -> String {
    format!("the place for the {:?} block", b.color).to_lowercase()
}

/// Settling tolerance at the end of a motion, in ticks of each joint's servo (a servo may
/// rest a tick from its goal), and never under [`SETTLE_MIN_RAD`].
const SETTLE_TICKS: f64 = 1.2;
/// Tightest settling tolerance, radians: an MX-28 joint settles to 3 mrad (under a
/// millimetre at the tip), where a tick and a bit of an AX-12A is 6 mrad.
const SETTLE_MIN_RAD: f64 = 0.003;
/// A joint slower than this has stopped, rad/s (about four units of the servos' present
/// speed): the fingers open on a block only once the arm has stopped, since one still
/// catching up with its last setpoint swings the block off its place as it lets go.
const STILL_RAD_S: f64 = 0.05;
/// How far from the yaw its place wants a block may land, radians (12 deg: the line's
/// turned end blocks keep their gaps within the referee's 10 mm).
const MAX_LANDING_YAW_ERR_RAD: f64 = 12.0 * std::f64::consts::PI / 180.0;
/// Longest wait for the arm to settle after a motion, seconds.
const SETTLE_TIMEOUT_S: f64 = 1.5;
/// Longest wait for a look at the board, seconds.
const LOOK_TIMEOUT_S: f64 = 5.0;

/// One task run.
#[derive(Debug)]
pub struct TaskRun {
    logic: Box<dyn TaskLogic>,
    cfg: AutonomyConfig,
    planner: Planner,
    max_speed: JointVector,
    /// How close to its target each joint must come at the end of a motion, radians.
    settle_rad: JointVector,
    grip_open_rad: f64,
    grip_closed_rad: f64,
    look_rad: JointVector,
    /// Where the camera looks from now: the look pose, or a leaning one when a block the task
    /// needs was not seen (the arm standing up hides the board around the base).
    look_now_rad: JointVector,
    /// How many leaning looks have been taken since the last planned move.
    extra_looks: usize,
    /// The blocks seen from the looks before, to add to the next look's (nothing moves
    /// between them: the arm only changes where it looks from).
    earlier_look: Option<Percept>,
    state: State,
    entered_s: f64,
    started_s: Option<f64>,
    motions: Vec<Motion>,
    motion_start_s: f64,
    motion_target: Option<JointVector>,
    grip: Grip,
    plan: Option<Plan>,
    percept: Option<Percept>,
    look_asked_s: Option<f64>,
    attempts_on_block: u32,
    /// Blocks moved aside in a row to clear the way for the task's next move.
    clearings: u32,
    /// Plans still allowed in this planning step (see [`PLANS_PER_STEP`]).
    plans_left: std::cell::Cell<u32>,
    /// Why the current descent stopped short (it touched something), once it has.
    touched: Option<String>,
    /// Backing off after a touch until the load has gone.
    backing_off: bool,
    /// Why the move to a pre-grasp pose is backing off the way it came (it touched
    /// something on the way), once it is.
    move_touched: Option<String>,
    /// The last descent stopped short of its access: the way up starts where it stopped.
    stopped_short: bool,
    /// The release being retreated from stopped short (it touched something on the way
    /// down): where the block is, only a look can say.
    released_short: bool,
    /// The way back down to a block just put down at a relay spot, found when the arm rose
    /// from it, for the move to its pre-grasp that picks it up again at once.
    way_back_to_relay: Option<Vec<Motion>>,
    counts: RunCounts,
    log: Vec<Transition>,
    reason: Option<String>,
    last_goal: JointVector,
}

impl TaskRun {
    /// A run of `logic` on an arm configured by `arm`.
    pub fn new(
        logic: Box<dyn TaskLogic>,
        arm: &ArmConfig,
        cfg: AutonomyConfig,
        finger_past_tip_mm: f64,
    ) -> Self {
        let mut look = [0.0; JOINT_COUNT];
        for (i, d) in cfg.look.pose_deg.iter().enumerate() {
            look[i] = d.to_radians();
        }
        let grip_open_rad = arm.gripper.open_deg.to_radians();
        look[Joint::Grip.index()] = grip_open_rad;
        TaskRun {
            logic,
            planner: Planner {
                kin: arm.kinematics(),
                finger_past_tip_mm,
            },
            max_speed: arm.max_speed_rad_s(),
            settle_rad: std::array::from_fn(|i| {
                let tick = arm.joint(Joint::ALL[i]).servo.spec().rad_per_tick();
                (tick * SETTLE_TICKS).max(SETTLE_MIN_RAD)
            }),
            grip_open_rad,
            grip_closed_rad: arm.gripper.closed_deg.to_radians(),
            look_rad: look,
            look_now_rad: look,
            extra_looks: 0,
            earlier_look: None,
            cfg,
            state: State::Idle,
            entered_s: 0.0,
            started_s: None,
            motions: Vec::new(),
            motion_start_s: 0.0,
            motion_target: None,
            grip: Grip::Open,
            plan: None,
            percept: None,
            look_asked_s: None,
            attempts_on_block: 0,
            clearings: 0,
            plans_left: std::cell::Cell::new(PLANS_PER_STEP),
            touched: None,
            backing_off: false,
            move_touched: None,
            stopped_short: false,
            released_short: false,
            way_back_to_relay: None,
            counts: RunCounts::default(),
            log: Vec::new(),
            reason: None,
            last_goal: [0.0; JOINT_COUNT],
        }
    }

    /// Current state.
    pub fn state(&self) -> State {
        self.state
    }

    /// Every transition so far.
    pub fn log(&self) -> &[Transition] {
        &self.log
    }

    /// Counters.
    pub fn counts(&self) -> RunCounts {
        self.counts
    }

    /// Why the run ended early.
    pub fn reason(&self) -> Option<&str> {
        self.reason.as_deref()
    }

    /// The last look at the board.
    pub fn percept(&self) -> Option<&Percept> {
        self.percept.as_ref()
    }

    /// Status for the console.
    pub fn status(&self, now_s: f64) -> RunStatus {
        RunStatus {
            state: self.state,
            progress: self.logic.progress(),
            elapsed_s: self.started_s.map_or(0.0, |s| now_s - s),
            doing: self.plan.as_ref().map(|p| p.mv.purpose.clone()),
            counts: self.counts,
            reason: self.reason.clone(),
        }
    }

    fn go(&mut self, to: State, now_s: f64, reason: impl Into<String>) {
        let reason = reason.into();
        self.log.push(Transition {
            time_s: now_s,
            from: self.state,
            to,
            reason: reason.clone(),
        });
        if matches!(to, State::Aborted | State::Faulted) && self.reason.is_none() {
            self.reason = Some(reason);
        }
        self.state = to;
        self.entered_s = now_s;
        self.motions.clear();
        self.motion_target = None;
    }

    /// Stops the run at once (the next tick's commands stop the arm).
    pub fn abort(&mut self, now_s: f64, reason: impl Into<String>) -> TickOut {
        if !self.state.is_terminal() {
            self.go(State::Aborted, now_s, reason);
        }
        TickOut {
            commands: vec![ArmCommand::Stop],
            want_percept_after_s: None,
        }
    }

    fn grip_rad(&self) -> f64 {
        match self.grip {
            Grip::Open => self.grip_open_rad,
            Grip::Closed => self.grip_closed_rad,
        }
    }

    fn start_motions(&mut self, now_s: f64, motions: Vec<Motion>) {
        self.motions = motions;
        self.motion_start_s = now_s;
        self.motion_target = None;
    }

    /// Streams the current motion; true once it has ended and the arm has settled there.
    fn run_motion(
        &mut self,
        now_s: f64,
        t: &ArmTelemetry,
        out: &mut TickOut,
    ) -> Result<bool, String> {
        let kin = &self.planner.kin;
        let Some(m) = self.motions.first() else {
            return Ok(true);
        };
        let dt = now_s - self.motion_start_s;
        let sp = m
            .sample(kin, dt)
            .map_err(|e| format!("motion left the workspace: {e}"))?;
        let mut target = sp.position_rad;
        target[Joint::Grip.index()] = self.grip_rad();
        let speed: JointVector = std::array::from_fn(|i| {
            if i == Joint::Grip.index() {
                self.max_speed[i]
            } else {
                (sp.velocity_rad_s[i].abs() * 1.3 + 0.08).min(self.max_speed[i])
            }
        });
        out.commands.push(ArmCommand::Setpoint {
            target_rad: target,
            speed_rad_s: speed,
        });
        self.last_goal = target;
        if dt < m.duration_s() {
            return Ok(false);
        }
        let present = t.present_rad();
        let moving = || Joint::ARM.iter().chain(std::iter::once(&Joint::Roll));
        let arrived = moving()
            .all(|j| (present[j.index()] - target[j.index()]).abs() < self.settle_rad[j.index()]);
        let still = moving().all(|j| t.joints[j.index()].speed_rad_s.abs() < STILL_RAD_S);
        let timed_out = dt > m.duration_s() + SETTLE_TIMEOUT_S;
        // A servo that reports a little speed while holding still against gravity would
        // never count as stopped: at the timeout, having arrived is enough.
        if (arrived && still) || timed_out {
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
                return Err(format!(
                    "the {worst} did not reach its target ({:.1} deg off): blocked or too weak?",
                    (present[worst.index()] - target[worst.index()])
                        .abs()
                        .to_degrees()
                ));
            }
            self.motions.remove(0);
            self.motion_start_s = now_s;
            return Ok(self.motions.is_empty());
        }
        Ok(false)
    }

    /// Holds the grip where it is wanted while a state waits on something else.
    fn hold(&mut self, out: &mut TickOut) {
        let mut target = self.last_goal;
        target[Joint::Grip.index()] = self.grip_rad();
        out.commands.push(ArmCommand::Setpoint {
            target_rad: target,
            speed_rad_s: self.max_speed,
        });
    }

    fn ask_look(&mut self, now_s: f64, out: &mut TickOut) {
        let after = *self.look_asked_s.get_or_insert(now_s);
        out.want_percept_after_s = Some(after);
    }

    /// One control tick.
    pub fn step(&mut self, input: TickIn<'_>) -> TickOut {
        let now = input.now_s;
        let t = input.telemetry;
        let mut out = TickOut::default();
        if self.state.is_terminal() {
            return out;
        }
        if let Some(reason) = &t.estop {
            let r = format!("E-stop: {reason}");
            return self.abort(now, r);
        }
        if let Some(j) = Joint::ALL
            .iter()
            .find(|j| t.joints[j.index()].alarms.is_fault())
        {
            let r = format!(
                "servo fault on the {j}: {}",
                t.joints[j.index()].alarms.names().join(", ")
            );
            self.go(State::Faulted, now, r);
            out.commands.push(ArmCommand::Stop);
            return out;
        }
        if self.started_s.is_none() {
            self.started_s = Some(now);
            self.last_goal = t.goal_rad;
        }
        if let Err(reason) = self.advance(now, t, input.percept, input.camera_error, &mut out) {
            self.go(State::Faulted, now, reason);
            out.commands = vec![ArmCommand::Stop];
        }
        if self.state.is_terminal() && !out.commands.contains(&ArmCommand::Stop) {
            out.commands.push(ArmCommand::Stop);
        }
        out
    }

    fn look_motions(&self, from: &JointVector) -> Vec<Motion> {
        let mut look = self.look_now_rad;
        look[Joint::Grip.index()] = from[Joint::Grip.index()];
        let here = self.planner.kin.forward(from);
        self.path(
            from,
            &look,
            (here.x_mm, here.y_mm),
            Holding::Nothing,
            &|_| false,
        )
    }

    /// The pose with the tip straight above where it is at `from`, at height `z_mm`: at the
    /// same pitch, or the nearest the arm reaches up there.
    fn lifted(&self, from: &JointVector, z_mm: f64) -> Option<JointVector> {
        let kin = &self.planner.kin;
        let start = kin.forward(from);
        let t = Target {
            x_mm: start.x_mm,
            y_mm: start.y_mm,
            z_mm,
        };
        LIFT_PITCH_CHANGES_DEG.iter().find_map(|d| {
            let pitch = start.pitch_rad + d.to_radians();
            (0.0..=f64::from(*PICK_PITCHES_DEG.end()).to_radians())
                .contains(&pitch)
                .then(|| kin.inverse(t, pitch, Elbow::Up, from).ok())
                .flatten()
                .map(|s| s.with_rest(from))
        })
    }

    /// The poses straight above `q` by each of [`LIFTS_BEFORE_TRANSIT_MM`] that the arm
    /// reaches, lowest first.
    fn straight_lifts(&self, q: &JointVector) -> Vec<JointVector> {
        let z_mm = self.planner.kin.forward(q).z_mm;
        LIFTS_BEFORE_TRANSIT_MM
            .iter()
            .filter_map(|mm| self.lifted(q, z_mm + mm))
            .collect()
    }

    /// A pose high above a point (as high as the arm reaches, up to 320 mm), tool pointing as
    /// steeply down as it can, for going around stacks.
    fn high_above(&self, x_mm: f64, y_mm: f64, rest: &JointVector) -> Option<JointVector> {
        let kin = &self.planner.kin;
        let mut z = 320.0;
        while z >= 120.0 {
            let t = Target {
                x_mm,
                y_mm,
                z_mm: z,
            };
            if let Ok(s) = kin.inverse_any_pitch(t, Elbow::Up, rest) {
                return Some(s.with_rest(rest));
            }
            z -= 20.0;
        }
        None
    }

    /// A way from `from` to `to` that keeps the arm off the blocks last seen (see
    /// [`Self::clear_path`]), or when none is provably clear, by the look pose.
    fn path(
        &self,
        from: &JointVector,
        to: &JointVector,
        from_xy: (f64, f64),
        holding: Holding,
        ignore: &dyn Fn(&SeenBlock) -> bool,
    ) -> Vec<Motion> {
        let scale = self.cfg.speed.transit_scale;
        self.clear_path(self.percept.as_ref(), from, to, from_xy, holding, ignore)
            .unwrap_or_else(|| {
                // Nothing provably clear: up to the look pose within the arm's plane, the
                // turn there, and down within the destination's plane, is the safest way
                // round (a swing that turns the base while it rises and falls sweeps what
                // it holds across whatever stands between). From low down among blocks it
                // first goes straight up as far as it can (a joint move from there to the
                // look pose sweeps what it holds sideways).
                let (up_here, up_there) = self.upright_above(from, to);
                let stops: Vec<JointVector> = std::iter::once(*from)
                    .chain(self.straight_lifts(from).pop())
                    .chain([up_here, up_there, *to])
                    .collect();
                stops
                    .windows(2)
                    .map(|w| joint_move(&w[0], &w[1], &self.max_speed, scale))
                    .collect()
            })
    }

    /// The look pose (the arm straight up) turned to `from`'s base angle and to `to`'s: the
    /// arm rises to the first within its own plane and comes down from the second within
    /// the destination's, and turning between them sweeps nothing.
    fn upright_above(&self, from: &JointVector, to: &JointVector) -> (JointVector, JointVector) {
        let mut up_here = self.look_rad;
        up_here[Joint::Grip.index()] = from[Joint::Grip.index()];
        up_here[Joint::Roll.index()] = to[Joint::Roll.index()];
        let mut up_there = up_here;
        up_here[Joint::Base.index()] = from[Joint::Base.index()];
        up_there[Joint::Base.index()] = to[Joint::Base.index()];
        (up_here, up_there)
    }

    /// A way from `from` to `to` that keeps the arm off the blocks `seen` (anywhere, when
    /// nothing was seen): direct, or up from the start, high above either end or by the look
    /// pose, and down onto the destination.
    fn clear_path(
        &self,
        seen: Option<&Percept>,
        from: &JointVector,
        to: &JointVector,
        from_xy: (f64, f64),
        holding: Holding,
        ignore: &dyn Fn(&SeenBlock) -> bool,
    ) -> Option<Vec<Motion>> {
        let scale = self.cfg.speed.transit_scale;
        let Some(percept) = seen else {
            return Some(vec![joint_move(from, to, &self.max_speed, scale)]);
        };
        let kin = &self.planner.kin;
        let dest = kin.forward(to);
        // From low down among blocks, straight up first (a swing from there sweeps the
        // fingers sideways along the board), and down among them, straight down last.
        let lifts = self.straight_lifts(from);
        let drops = self.straight_lifts(to);
        let high_to = self.high_above(dest.x_mm, dest.y_mm, to);
        let high_from = self.high_above(from_xy.0, from_xy.1, from);
        // The look pose as it is, and turned to either end.
        let (up_here, up_there) = self.upright_above(from, to);
        let mut look = up_here;
        look[Joint::Base.index()] = self.look_rad[Joint::Base.index()];
        let mut routes: Vec<Vec<JointVector>> = Vec::new();
        routes.extend(lifts.iter().map(|l| vec![*l]));
        routes.extend(high_to.iter().map(|h| vec![*h]));
        routes.extend(high_from.iter().map(|h| vec![*h]));
        routes.push(vec![look]);
        // Up within the arm's plane, the turn upright, and down within the destination's.
        routes.push(vec![up_here, up_there]);
        routes.extend(drops.iter().map(|d| vec![*d]));
        for (l, d) in lifts.iter().zip(&drops) {
            routes.push(vec![*l, *d]);
        }
        for d in &drops {
            routes.push(vec![look, *d]);
            routes.push(vec![up_here, up_there, *d]);
            routes.extend(high_from.iter().map(|h| vec![*h, *d]));
        }
        if let (Some(a), Some(b)) = (high_from, high_to) {
            routes.push(vec![a, b]);
        }
        // Straight up first, then over the top by either way above, and straight down last.
        for l in &lifts {
            if let (Some(a), Some(b)) = (high_from, high_to) {
                routes.push(vec![*l, a, b]);
                routes.extend(drops.iter().map(|d| vec![*l, a, b, *d]));
            }
            routes.push(vec![*l, up_here, up_there]);
            routes.extend(drops.iter().map(|d| vec![*l, up_here, up_there, *d]));
        }

        let finger = self.planner.finger_past_tip_mm;
        safe_path(
            kin,
            from,
            to,
            &routes,
            &self.max_speed,
            scale,
            percept,
            finger,
            holding,
            ignore,
        )
    }

    fn advance(
        &mut self,
        now: f64,
        t: &ArmTelemetry,
        percept: Option<Percept>,
        camera_error: Option<String>,
        out: &mut TickOut,
    ) -> Result<(), String> {
        match self.state {
            State::Idle => {
                self.go(
                    State::Detect,
                    now,
                    format!("start {}", self.logic.task().title()),
                );
            }
            State::Detect | State::CheckRelease => {
                if self.motions.is_empty()
                    && self.motion_target.is_none()
                    && self.look_asked_s.is_none()
                {
                    let mut m = Vec::new();
                    let mut from = self.last_goal;
                    // A grasp that touched something on the way down and failed: back up the
                    // way it came before swinging to look (the fingers may be against a block).
                    if self.stopped_short
                        && let Some(plan) = self.plan.clone()
                    {
                        m.push(self.way_up(&plan.pick)?);
                        from = plan.pick.above_rad;
                        from[Joint::Grip.index()] = self.grip_rad();
                    }
                    m.extend(self.look_motions(&from));
                    self.start_motions(now, m);
                    self.motion_target = Some(self.look_now_rad);
                }
                if !self.motions.is_empty() {
                    self.run_motion(now, t, out)?;
                    return Ok(());
                }
                self.hold(out);
                self.ask_look(now, out);
                if let Some(e) = camera_error {
                    return Err(format!("the camera failed: {e}"));
                }
                if let Some(p) = percept {
                    self.look_asked_s = None;
                    self.counts.looks += 1;
                    let earlier = self.earlier_look.take();
                    let (p, verdict) = if self.state == State::CheckRelease {
                        // The release is judged by what the looks since it saw (a second,
                        // leaning aside, with the first), not by what was known before.
                        let fresh = match earlier {
                            Some(first) => merge_looks(p, &first),
                            None => p,
                        };
                        let verdict = self.check_release(&fresh);
                        // Not seen at or near its place at all, or put down on something
                        // on the way down and seen beside its place: the arm at the look
                        // pose may hide it, or what it came down on (beside the base). Look
                        // again leaning aside before placing it again. (Seen right over its
                        // place, it stands on what is under the place, which the look saw or
                        // no look will.)
                        let seen = |mm: f64| {
                            self.plan
                                .as_ref()
                                .is_some_and(|plan| seen_within_of_place(&fresh, plan, mm))
                        };
                        let near = seen(NEAR_PLACE_MM);
                        if verdict.is_err()
                            && self.extra_looks < LEANING_LOOKS_DEG.len()
                            && let Some(plan) = &self.plan
                            && ((self.released_short && !seen(OVER_PLACE_MM)) || !near)
                        {
                            let how = if near {
                                "landed on something off its place"
                            } else {
                                "is not seen at its place"
                            };
                            let why =
                                format!("the {:?} block {how}", plan.mv.pick.color).to_lowercase();
                            self.look_leaning(now, fresh, State::CheckRelease, &why);
                            return Ok(());
                        }
                        let known = match &self.percept {
                            Some(before) => remember_hidden(fresh, before),
                            None => fresh,
                        };
                        (known, Some(verdict))
                    } else {
                        // The plans go by what is known of the board.
                        let known = match (earlier, &self.percept) {
                            (Some(before), _) => merge_looks(p, &before),
                            (None, Some(before)) => remember_hidden(p, before),
                            (None, None) => p,
                        };
                        (known, None)
                    };
                    self.percept = Some(p);
                    let reason = match verdict {
                        Some(Ok(msg)) => msg,
                        Some(Err(msg)) => {
                            self.counts.place_retries += 1;
                            msg
                        }
                        None => format!(
                            "{} blocks seen",
                            self.percept.as_ref().map_or(0, |p| p.blocks.len())
                        ),
                    };
                    self.go(State::Plan, now, reason);
                } else if now - self.look_asked_s.unwrap_or(now) > LOOK_TIMEOUT_S {
                    return Err("no picture from the camera in 5 s: is it still running?".into());
                }
            }
            State::Plan => {
                self.plans_left.set(PLANS_PER_STEP);
                let percept = self
                    .percept
                    .clone()
                    .ok_or("planning without a look at the board")?;
                let next = self.logic.next_move(&percept);
                let unseen = unaccounted_for(&self.logic.colors_needed(), &percept);
                match next {
                    // A block the goal needs is not seen, nor can it be under a stack seen,
                    // though this move does not need it: it may stand where the arm hides it,
                    // and the ways planned now would not go round it. Look for it first.
                    Ok(Some(_))
                        if unseen.is_some() && self.extra_looks < LEANING_LOOKS_DEG.len() =>
                    {
                        let c = unseen.unwrap_or(BlockColour::Black);
                        let why = format!("the {c:?} block is not seen").to_lowercase();
                        self.look_leaning(now, percept, State::Detect, &why);
                    }
                    Ok(None) => {
                        self.plan = None;
                        self.go(State::Done, now, "the goal is reached");
                    }
                    Ok(Some(mv)) => match self
                        .plan_with_alternatives(&mv, &percept)
                        .map(|plan| (plan, false))
                        .or_else(|e| self.clear_the_way(&mv, &percept, e).map(|p| (p, true)))
                    {
                        Ok((plan, clearing)) => {
                            if clearing {
                                self.clearings += 1;
                            } else {
                                self.clearings = 0;
                            }
                            self.extra_looks = 0;
                            self.look_now_rad = self.look_rad;
                            let same_block = self
                                .plan
                                .as_ref()
                                .is_some_and(|p| p.mv.pick.color == mv.pick.color);
                            if !same_block {
                                self.attempts_on_block = 0;
                            }
                            let purpose = plan.mv.purpose.clone();
                            self.plan = Some(plan);
                            self.go(State::MoveToPreGrasp, now, purpose);
                        }
                        // A block in the goal's way but off its footprint that cannot be
                        // moved stays where it is: the goal goes on round it.
                        Err(e) if self.logic.leave_where_it_is(&mv) => {
                            let why = format!(
                                "{e}: the {:?} block is left where it stands, off the goal's footprint",
                                mv.pick.color
                            )
                            .to_lowercase();
                            self.go(State::Plan, now, why);
                        }
                        Err(e) => {
                            self.go(State::Aborted, now, e.to_string());
                        }
                    },
                    Err(TaskError::Missing(c)) if self.extra_looks < LEANING_LOOKS_DEG.len() => {
                        let why = format!("the {c:?} block is not seen").to_lowercase();
                        self.look_leaning(now, percept, State::Detect, &why);
                    }
                    // The last block may stand where the upright arm hides it (beside the
                    // base): look leaning aside before giving up.
                    Err(e @ TaskError::NoneLeft(..))
                        if self.extra_looks < LEANING_LOOKS_DEG.len() =>
                    {
                        self.look_leaning(now, percept, State::Detect, &e.to_string());
                    }
                    Err(e) => {
                        self.go(State::Aborted, now, e.to_string());
                    }
                }
            }
            State::MoveToPreGrasp => {
                if self.motions.is_empty() {
                    let plan = self.plan.clone().ok_or("no plan")?;
                    self.grip = Grip::Open;
                    let ms = self.way_back_to_relay.take().unwrap_or_else(|| {
                        let from = self.last_goal;
                        let here = self.planner.kin.forward(&from);
                        // The block to pick counts in full: the fingers must come in above
                        // it.
                        self.path(
                            &from,
                            &plan.pick.above_rad,
                            (here.x_mm, here.y_mm),
                            Holding::Nothing,
                            &|_| false,
                        )
                    });
                    self.start_motions(now, ms);
                }
                self.guard_move(now, t);
                if self.run_motion(now, t, out)? {
                    match self.move_touched.take() {
                        Some(why) => self.failed_grasp(
                            now,
                            format!("{why}: backed off the way it came, look again"),
                        ),
                        None => self.go(State::DescendToGrasp, now, "above the block"),
                    }
                }
            }
            State::DescendToGrasp => {
                let done = self.descend(now, t, out, false)?;
                if let Some(reason) = done {
                    self.go(State::Grasp, now, reason);
                }
            }
            State::Grasp => {
                self.grip = Grip::Closed;
                // Fingers closing on a block's top edge (a descent that touched something
                // stopped them high) wedge it and push the arm up; held against it the
                // servos trip in a tenth of a second. Open them again and look.
                let (joint, load) = heaviest_arm_load(t);
                if load >= self.cfg.grasp.contact_load {
                    self.grip = Grip::Open;
                    self.hold(out);
                    self.failed_grasp(
                        now,
                        format!(
                            "closing the fingers pushed the arm ({joint} load {:.0} %): opened them, look again",
                            load * 100.0
                        ),
                    );
                    return Ok(());
                }
                self.hold(out);
                if now - self.entered_s >= self.cfg.grasp.settle_s
                    && t.joints[Joint::Grip.index()].speed_rad_s.abs() < 0.05
                {
                    self.counts.grasp_attempts += 1;
                    self.go(State::CheckGrasp, now, "fingers closed");
                }
            }
            State::CheckGrasp => {
                self.hold(out);
                let g = &t.joints[Joint::Grip.index()];
                let short_of_closed = (self.grip_closed_rad - g.position_rad).to_degrees();
                let held = g.load_frac.abs() >= self.cfg.grasp.min_load
                    && short_of_closed >= self.cfg.grasp.closed_margin_deg;
                if held {
                    // Another block of its colour starts with all its attempts.
                    self.attempts_on_block = 0;
                    self.go(
                        State::Lift,
                        now,
                        format!("holding: grip load {:.0} %", g.load_frac.abs() * 100.0),
                    );
                } else {
                    self.grip = Grip::Open;
                    let why = format!(
                        "nothing between the fingers (grip at {:.0} deg, load {:.0} %): look again",
                        g.position_rad.to_degrees(),
                        g.load_frac.abs() * 100.0
                    );
                    self.failed_grasp(now, why);
                }
            }
            State::Lift => {
                if self.motions.is_empty() {
                    let plan = self.plan.clone().ok_or("no plan")?;
                    let m = self.way_up(&plan.pick)?;
                    self.start_motions(now, vec![m]);
                }
                if self.run_motion(now, t, out)? {
                    self.go(State::Transit, now, "lifted");
                }
            }
            State::Transit => {
                if self.motions.is_empty() {
                    let plan = self.plan.clone().ok_or("no plan")?;
                    let pick = plan.mv.pick;
                    let motions = self.path(
                        &plan.pick.above_rad,
                        &plan.place.above_rad,
                        (pick.x_mm, pick.y_mm),
                        Holding::Block(plan.held_in_tool_mm),
                        &|b| is_same_block(b, &pick),
                    );
                    self.start_motions(now, motions);
                }
                // The block must stay in the fingers all the way.
                let g = &t.joints[Joint::Grip.index()];
                if g.load_frac.abs() < self.cfg.grasp.min_load * 0.5 && now - self.entered_s > 0.1 {
                    self.grip = Grip::Open;
                    self.go(
                        State::Detect,
                        now,
                        "the block slipped out during transit: look again",
                    );
                    return Ok(());
                }
                if self.run_motion(now, t, out)? {
                    self.go(State::DescendToRelease, now, "above the place");
                }
            }
            State::DescendToRelease => {
                let done = self.descend(now, t, out, true)?;
                if let Some(reason) = done {
                    self.go(State::Release, now, reason);
                }
            }
            State::Release => {
                self.grip = Grip::Open;
                self.hold(out);
                if now - self.entered_s >= self.cfg.grasp.settle_s
                    && t.joints[Joint::Grip.index()].speed_rad_s.abs() < 0.05
                {
                    self.assume_placed();
                    self.go(State::Retreat, now, "fingers open");
                }
            }
            State::Retreat => {
                if self.motions.is_empty() {
                    let plan = self.plan.clone().ok_or("no plan")?;
                    self.released_short = self.stopped_short;
                    let mut ms = vec![self.way_up(&plan.place)?];
                    // Out of a short approach the open fingers still straddle the block just
                    // put down: on up until they are clear of it before any swing.
                    let clear_z = plan.place.at.tip_mm.z + RETREAT_CLEAR_MM;
                    if plan.place.above.tip_mm.z < clear_z {
                        let mut top = plan.place.above_rad;
                        top[Joint::Grip.index()] = self.grip_rad();
                        if let Some(mut up) = self.lifted(&top, clear_z) {
                            up[Joint::Grip.index()] = self.grip_rad();
                            let scale = self.cfg.speed.lift_scale;
                            ms.push(joint_move(&top, &up, &self.max_speed, scale));
                        }
                    }
                    self.start_motions(now, ms);
                }
                if self.run_motion(now, t, out)? {
                    let then = self.plan.as_ref().and_then(|p| p.then.clone());
                    let way_back = then
                        .as_deref()
                        .filter(|_| !self.released_short)
                        .and_then(|then| self.regrasp_path(then));
                    match (then, way_back) {
                        // A relay's first leg put the block down as planned: the arm is
                        // right above it, and picks it up again at once. (The way the
                        // fingers close squares it to them, and the release at its place
                        // is checked by a look as every other.)
                        (Some(then), Some(way_back)) => {
                            self.plan = Some(*then);
                            self.go(
                                State::MoveToPreGrasp,
                                now,
                                "clear of the relay spot: picking the block up again there",
                            );
                            self.way_back_to_relay = Some(way_back);
                        }
                        _ => self.go(State::CheckRelease, now, "clear of the block"),
                    }
                }
            }
            State::Done | State::Aborted | State::Faulted => {}
        }
        Ok(())
    }

    /// One tick of the straight descent to the place (`releasing`) or to the block, with the
    /// contact guard; once it has ended, the reason for the next state.
    fn descend(
        &mut self,
        now_s: f64,
        t: &ArmTelemetry,
        out: &mut TickOut,
        releasing: bool,
    ) -> Result<Option<String>, String> {
        if self.motions.is_empty() {
            let plan = self.plan.clone().ok_or("no plan")?;
            let access = if releasing { plan.place } else { plan.pick };
            let m = self.line(&access, true)?;
            self.start_motions(now_s, vec![m]);
            self.touched = None;
        }
        self.guard_descent(now_s, t, releasing);
        if !self.run_motion(now_s, t, out)? {
            return Ok(None);
        }
        let (all_the_way, short) = if releasing {
            ("block at its place", "letting go there")
        } else {
            ("fingers around the block", "grasping there")
        };
        Ok(Some(match self.touched.take() {
            Some(why) => {
                self.stopped_short = true;
                format!("{why}: {short}")
            }
            None => all_the_way.to_string(),
        }))
    }

    /// A descent that has touched something (an arm joint's load over the contact load: a
    /// stack higher than seen, a block that tipped) stops at once and backs up its line at
    /// full speed until the load has gone, then a little more, before the servos stall and
    /// trip their overload alarm (a tenth of a second); the state then goes on from there as
    /// if the descent had ended.
    fn guard_descent(&mut self, now_s: f64, t: &ArmTelemetry, releasing: bool) {
        let (joint, load) = heaviest_arm_load(t);
        let Some(plan) = &self.plan else {
            return;
        };
        let access = if releasing { plan.place } else { plan.pick };
        let present = t.present_rad();
        let mut up = access.above_rad;
        up[Joint::Grip.index()] = self.grip_rad();
        match self.touched {
            None if load >= self.cfg.grasp.contact_load => {
                let early_mm = self.planner.kin.forward(&present).z_mm - access.at.tip_mm.z;
                self.start_motions(now_s, vec![joint_move(&present, &up, &self.max_speed, 1.0)]);
                self.backing_off = true;
                self.touched = Some(format!(
                    "touched {early_mm:.0} mm early ({joint} load {:.0} %)",
                    load * 100.0
                ));
            }
            Some(_) if self.backing_off && load < self.cfg.grasp.contact_load * 0.5 => {
                // Free: the rest of the back-off up the line, then stop there; no higher
                // than the line's top (near a joint's limit there, past it is out of reach).
                let top_z = access.above.tip_mm.z;
                let z = (self.planner.kin.forward(&present).z_mm
                    + self.cfg.grasp.contact_backoff_mm)
                    .min(top_z);
                let mut back = if z >= top_z - 0.1 {
                    access.above_rad
                } else {
                    self.lifted(&present, z).unwrap_or(access.above_rad)
                };
                back[Joint::Grip.index()] = self.grip_rad();
                let m = joint_move(&present, &back, &self.max_speed, 1.0);
                self.start_motions(now_s, vec![m]);
                self.backing_off = false;
            }
            _ => {}
        }
    }

    /// A move to a pre-grasp pose that touches something (an arm joint's load over the
    /// contact load: a block the looks did not show where it stands) stops at once and goes
    /// back the way it came to where the motion started, before the servos stall and trip
    /// their overload alarm (a tenth of a second); the grasp then counts as failed.
    fn guard_move(&mut self, now_s: f64, t: &ArmTelemetry) {
        if self.move_touched.is_some() {
            return;
        }
        let (joint, load) = heaviest_arm_load(t);
        if load < self.cfg.grasp.contact_load {
            return;
        }
        let Some(m) = self.motions.first() else {
            return;
        };
        // Back through the part of the motion already run (a line as a few joint moves).
        let dt = (now_s - self.motion_start_s).clamp(0.0, m.duration_s());
        let kin = &self.planner.kin;
        let mut back = Vec::new();
        let mut from = t.present_rad();
        for k in 1..=BACK_OFF_STEPS {
            let at = dt * (1.0 - k as f64 / BACK_OFF_STEPS as f64);
            let Ok(sp) = m.sample(kin, at) else {
                break;
            };
            let mut to = sp.position_rad;
            to[Joint::Grip.index()] = self.grip_rad();
            back.push(joint_move(&from, &to, &self.max_speed, 1.0));
            from = to;
        }
        if back.is_empty() {
            // No sample of the motion to go back to: hold where it stands (`from`, still the
            // present pose).
            let mut here = from;
            here[Joint::Grip.index()] = self.grip_rad();
            back.push(joint_move(&from, &here, &self.max_speed, 1.0));
        }
        self.start_motions(now_s, back);
        self.move_touched = Some(format!(
            "touched something on the way to the block ({joint} load {:.0} %)",
            load * 100.0
        ));
    }

    /// The way back up an access: its straight line, or from where a descent that touched
    /// something stopped short straight to the top.
    fn way_up(&mut self, a: &Access) -> Result<Motion, String> {
        if std::mem::take(&mut self.stopped_short) {
            let mut up = a.above_rad;
            up[Joint::Grip.index()] = self.grip_rad();
            return Ok(joint_move(
                &self.last_goal,
                &up,
                &self.max_speed,
                self.cfg.speed.lift_scale,
            ));
        }
        self.line(a, false)
    }

    /// The straight line of an access: down (`down`) or up.
    fn line(&self, a: &Access, down: bool) -> Result<Motion, String> {
        let (from, to, scale, tip) = if down {
            (
                a.above,
                a.at,
                self.cfg.speed.descend_scale,
                self.cfg.speed.descend_tip_mm_s,
            )
        } else {
            (
                a.at,
                a.above,
                self.cfg.speed.lift_scale,
                self.cfg.speed.lift_tip_mm_s,
            )
        };
        let mut rest = a.at_rad;
        rest[Joint::Roll.index()] = a.at.roll_rad;
        // The tool turns on the way where the access's pitch above differs from its pitch
        // at the block (see `Planner::access`).
        line_move_turning(
            &self.planner.kin,
            from.tip_mm,
            to.tip_mm,
            (from.pitch_rad, to.pitch_rad),
            Elbow::Up,
            &rest,
            &self.max_speed,
            scale,
            tip,
        )
        .map_err(|e| format!("straight line out of reach: {e}"))
    }

    /// A grasp that failed (`why`): looked for again, or after too many attempts on the
    /// block, the end of the task.
    fn failed_grasp(&mut self, now: f64, why: String) {
        self.attempts_on_block += 1;
        self.grip = Grip::Open;
        if self.attempts_on_block >= self.cfg.grasp.max_attempts {
            let color = self.plan.as_ref().map(|p| format!("{:?}", p.mv.pick.color));
            self.go(
                State::Aborted,
                now,
                format!(
                    "could not grasp the {} block in {} attempts",
                    color.unwrap_or_default().to_lowercase(),
                    self.attempts_on_block
                ),
            );
        } else {
            self.counts.grasp_retries += 1;
            self.go(State::Detect, now, why);
        }
    }

    /// Looks again with the arm leaning away, one side then the other (the arm standing up
    /// may hide a block: `why` says which), keeping what the looks before saw, and goes on
    /// in state `then`.
    fn look_leaning(&mut self, now: f64, percept: Percept, then: State, why: &str) {
        let lean = LEANING_LOOKS_DEG[self.extra_looks];
        self.extra_looks += 1;
        self.look_now_rad = self.look_rad;
        self.look_now_rad[Joint::Shoulder.index()] = lean.to_radians();
        self.earlier_look = Some(percept);
        self.go(
            then,
            now,
            format!("{why}: looking again with the arm leaning aside"),
        );
    }

    /// The way from right above a relay spot to above the block just put down there, for
    /// picking it up again by `plan` at once: up first, clear of it, before the wrist turns
    /// to come down on it again, then a way provably clear of the blocks known. None if
    /// there is no such way (then the arm goes to look first, as after any release).
    fn regrasp_path(&self, plan: &Plan) -> Option<Vec<Motion>> {
        let from = self.last_goal;
        let z = self.planner.kin.forward(&from).z_mm + REGRASP_LIFT_MM;
        let mut up = self.lifted(&from, z)?;
        up[Joint::Grip.index()] = from[Joint::Grip.index()];
        let scale = self.cfg.speed.lift_scale;
        let lift = joint_move(&from, &up, &self.max_speed, scale);
        let here = self.planner.kin.forward(&up);
        let rest = self.clear_path(
            self.percept.as_ref(),
            &up,
            &plan.pick.above_rad,
            (here.x_mm, here.y_mm),
            Holding::Nothing,
            &|_| false,
        )?;
        Some(std::iter::once(lift).chain(rest).collect())
    }

    /// Until the next look, the block just released is taken to stand where it was put (so
    /// the way out keeps clear of it) and no longer where it was picked up.
    fn assume_placed(&mut self) {
        let (Some(plan), Some(p)) = (&self.plan, &mut self.percept) else {
            return;
        };
        let b = plan.mv.pick;
        take_off(p, &b);
        let t = &plan.mv.place;
        p.blocks.push(SeenBlock {
            x_mm: t.x_mm,
            y_mm: t.y_mm,
            top_z_mm: t.support_z_mm + BLOCK_MM,
            level: ((t.support_z_mm / BLOCK_MM).round() as u8).saturating_add(1),
            // Put down square to its place where the place wants a yaw (a way that cannot
            // give it is no way: see the pitch search), as it was otherwise (near enough:
            // the base's turn shifts it by a quarter turn's worth at most).
            yaw_rad: t.yaw_rad.unwrap_or(b.yaw_rad),
            ..b
        });
    }

    /// After a release: is the block where it was meant to go?
    fn check_release(&mut self, p: &Percept) -> Result<String, String> {
        let Some(plan) = &self.plan else {
            return Ok("looked".into());
        };
        let target = &plan.mv.place;
        let color = plan.mv.pick.color;
        let want_top = target.support_z_mm + BLOCK_MM;
        let found = p
            .blocks
            .iter()
            .filter(|b| b.color == color)
            .map(|b| (b.distance_xy(target.x_mm, target.y_mm), b.top_z_mm))
            .min_by(|a, b| a.0.total_cmp(&b.0));
        match found {
            Some((d, top))
                if d <= self.cfg.place.tolerance_mm && (top - want_top).abs() < BLOCK_MM / 2.0 =>
            {
                self.counts.placed += 1;
                Ok(format!("{color:?} placed {d:.1} mm from its target").to_lowercase())
            }
            Some((d, _)) => Err(format!(
                "{color:?} landed {d:.1} mm off its target: placing it again"
            )
            .to_lowercase()),
            None => {
                Err(format!("{color:?} not seen after the release: looking for it").to_lowercase())
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tasks::logic_for;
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
        let m = joint_move(&t.present_rad(), &there, &run.max_speed, 1.0);
        let end_s = m.duration_s();
        run.start_motions(0.0, vec![m]);
        (run, t, there, end_s)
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
        assert!(!run.run_motion(end_s + 0.01, &short, &mut out).unwrap());
        // There, but still swinging at a fifth of a radian a second: a block let go now
        // would be carried off its place.
        let swinging = at(t.clone(), target, 0.2);
        assert!(!run.run_motion(end_s + 0.02, &swinging, &mut out).unwrap());
        let stopped = at(t.clone(), target, 0.0);
        assert!(run.run_motion(end_s + 0.03, &stopped, &mut out).unwrap());
    }

    #[test]
    fn a_joint_that_never_reads_still_ends_its_motion_at_the_timeout_once_there() {
        let (mut run, t, there, end_s) = turning_the_base();
        let mut out = TickOut::default();
        let mut jitter = t.clone();
        jitter.joints[Joint::Base.index()].position_rad = there[Joint::Base.index()];
        jitter.joints[Joint::Base.index()].speed_rad_s = 0.1;
        assert!(!run.run_motion(end_s + 0.5, &jitter, &mut out).unwrap());
        assert!(
            run.run_motion(end_s + SETTLE_TIMEOUT_S + 0.01, &jitter, &mut out)
                .unwrap()
        );
        // One that never arrives is an error that names it.
        let (mut run, t, _, _) = turning_the_base();
        let e = run
            .run_motion(end_s + SETTLE_TIMEOUT_S + 0.01, &t, &mut out)
            .unwrap_err();
        assert!(e.contains("base did not reach its target"), "{e}");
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
        run.percept = Some(Percept {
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
    fn a_grasp_that_failed_is_tried_next_across_the_other_faces_and_the_third_failure_ends_the_task()
     {
        let (mut run, mv) = red_block_to_move_aside();
        let roll_of = |run: &TaskRun| {
            let plan = run.plan_move(&mv).unwrap();
            assert!(
                (plan.pick.at.pitch_rad - FRAC_PI_2).abs() < 1e-6,
                "{:?}",
                plan.pick.at
            );
            plan.pick.at.roll_rad
        };
        let first = roll_of(&run);
        run.plan = Some(run.plan_move(&mv).unwrap());
        run.failed_grasp(0.0, "nothing between the fingers".into());
        let second = roll_of(&run);
        assert!(
            ((second - first).abs() - FRAC_PI_2).abs() < 1e-6,
            "{first} then {second}"
        );
        // The third goes back to the first way, and its failure ends the task.
        run.failed_grasp(0.0, "nothing between the fingers".into());
        assert!((roll_of(&run) - first).abs() < 1e-6);
        run.failed_grasp(0.0, "nothing between the fingers".into());
        assert_eq!(run.state, State::Aborted);
    }

    #[test]
    fn a_block_held_gives_the_next_block_of_its_colour_all_its_attempts() {
        let (mut run, mv) = red_block_to_move_aside();
        run.plan = Some(run.plan_move(&mv).unwrap());
        run.failed_grasp(0.0, "nothing between the fingers".into());
        run.failed_grasp(0.0, "nothing between the fingers".into());
        // The third try holds it: the fingers stopped short of closed by a block, with load.
        let mut t = telemetry_at_rest();
        let grip = &mut t.joints[Joint::Grip.index()];
        grip.position_rad = run.grip_closed_rad - 0.3;
        grip.load_frac = 0.72;
        run.state = State::CheckGrasp;
        let mut out = TickOut::default();
        run.advance(1.0, &t, None, None, &mut out).unwrap();
        assert_eq!(run.state, State::Lift);
        // Two failures on the next red block do not end the task, a third does.
        run.failed_grasp(2.0, "nothing between the fingers".into());
        run.failed_grasp(2.0, "nothing between the fingers".into());
        assert_ne!(run.state, State::Aborted);
        run.failed_grasp(2.0, "nothing between the fingers".into());
        assert_eq!(run.state, State::Aborted);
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
        run.percept = Some(Percept {
            time_s: 0.0,
            blocks,
        });
        let mv = Move {
            pick,
            place: wall_place(185.0, 6),
            purpose: "red to the top".into(),
        };
        let plan = run.plan_move(&mv).unwrap();
        let tip = run.planner.kin.forward(&plan.place.at_rad);
        assert!(
            (tip.z_mm - 5.0 * BLOCK_MM - BLOCK_MM / 2.0).abs() < 5.0,
            "{tip:?}"
        );
        // A block standing as high as the place is still in the way.
        let mut blocks = vec![pick];
        blocks.push(SeenBlock::exact(BlockColour::Blue, 185.0, -34.0, 6, 0.0));
        blocks.extend(supports);
        run.percept = Some(Percept {
            time_s: 0.0,
            blocks,
        });
        assert!(run.plan_move(&mv).is_err());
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
        run.percept = Some(percept.clone());
        let mv = Move {
            pick,
            place: wall_place(160.0, 5),
            purpose: "red to level 5".into(),
        };
        assert!(run.plan_move(&mv).is_err(), "straight there");
        let plan = run.plan_with_alternatives(&mv, &percept).unwrap();
        let then = plan.then.as_ref().expect("a relay");
        let kin = &run.planner.kin;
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
        run.percept = Some(Percept {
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
        let plan = run.plan_move(&mv).expect("straight there");
        let kin = &run.planner.kin;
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
    fn a_stack_top_beside_the_base_is_taken_leaning_back_with_the_tool_turning_level_on_the_way_up()
    {
        // A two-block stack 76 mm out: the arm reaches its top only leaning back (90-110
        // deg), and at that pitch not 40 mm higher, where the fingers must come in from.
        let (run, mv) = to_the_top(SeenBlock::exact(BlockColour::Pink, -31.0, 69.0, 2, 0.0));
        let plan = run.plan_move(&mv).expect("straight there");
        let (at, above) = (plan.pick.at.pitch_rad, plan.pick.above.pitch_rad);
        assert!(at.to_degrees() > 90.0, "picked at {} deg", at.to_degrees());
        assert!(above < at - 0.1, "{plan:?}");
        // The descent really goes there: its line ends at the grasp, turned as planned.
        let down = run.line(&plan.pick, true).unwrap();
        let kin = &run.planner.kin;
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
        run.percept = Some(percept.clone());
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
        let plan = run.clear_the_way(&mv, &percept, named_pick).unwrap();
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
                run.planner.kin.inverse(t, pitch, Elbow::Up, &hint).ok()
            });
            s.unwrap().with_rest(&hint)
        };
        let from = down_at(0.0, 180.0, 80.0);
        let to = down_at(180.0, 0.0, 19.0);
        // A block stands where `to` puts the open fingers: no way there is clear, and the
        // arm must not swing across the board to it.
        run.percept = Some(Percept {
            time_s: 0.0,
            blocks: vec![SeenBlock::exact(BlockColour::Red, 180.0, 0.0, 1, 0.0)],
        });
        let legs = run.path(&from, &to, (0.0, 180.0), Holding::Nothing, &|_| false);
        let kin = &run.planner.kin;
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
        assert!(run.lifted(&from, start.z_mm + 120.0).is_none());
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
}
