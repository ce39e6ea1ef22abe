//! The task runner inside the console's control loop: the operator's start and abort
//! requests arrive on a channel, the runner steps once per control tick (so an abort stops
//! the arm within that tick), and its status and transitions go out to the screens. What it
//! sees comes from [`Eyes`]: the camera's latest frame run through the detector. The pilot
//! also replays taught paths ([`ReplayRun`]), with every executed sample sent out for the
//! Teach screen's plot and CSV. One job at a time: starting a task or a replay stops the
//! other first.

use super::config::AutonomyConfig;
use super::replayer::{ReplayEnd, ReplayRun};
use super::runner::{RunCounts, RunStatus, TaskRun, TickIn};
use super::scene::Percept;
use super::state::Transition;
use super::tasks::logic_for;
use super::teach::{PathSample, ReplaySpeed, TaughtPath};
use armlab_arm::{ArmCommand, ArmTelemetry, TickHook};
use armlab_core::TaskId;
use armlab_core::config::ArmConfig;
use armlab_vision::{Detector, Frame};
use std::sync::mpsc::{Receiver, Sender, TryRecvError};

/// What the operator asks of the pilot.
#[derive(Debug, Clone, PartialEq)]
pub enum PilotRequest {
    /// Start a task (an unfinished one is aborted first).
    Start(TaskId),
    /// Abort the running task or replay, with the reason.
    Abort(String),
    /// Replay a taught path (a task or replay under way is stopped first).
    Replay(Box<ReplayRequest>),
}

/// A replay the operator asks for.
#[derive(Debug, Clone, PartialEq)]
pub struct ReplayRequest {
    /// The path.
    pub path: TaughtPath,
    /// Slow or fast.
    pub speed: ReplaySpeed,
    /// Passes; `None` loops until aborted.
    pub loops: Option<u32>,
}

/// What the pilot tells the screens.
#[derive(Debug, Clone, PartialEq)]
pub enum PilotEvent {
    /// A task started.
    Started(TaskId),
    /// The state machine changed state.
    Transition(Transition),
    /// Where the run stands (sent every few ticks while running).
    Status(RunStatus),
    /// The run ended.
    Finished {
        /// Which task.
        task: TaskId,
        /// Counters.
        counts: RunCounts,
        /// Why it ended early, if it did.
        reason: Option<String>,
        /// Seconds it ran.
        elapsed_s: f64,
    },
    /// A replay started (or began another pass).
    ReplayPass {
        /// The path's name.
        name: String,
        /// Which pass, from 1.
        pass: u32,
        /// Passes asked for (`None`: until aborted).
        loops: Option<u32>,
        /// The pass's planned duration, seconds.
        pass_s: f64,
    },
    /// One control tick of the executed path.
    ReplaySample(PathSample),
    /// The replay ended.
    ReplayFinished {
        /// The path's name.
        name: String,
        /// Passes made (the last one perhaps cut short).
        passes: u32,
        /// Why it stopped early, if it did.
        reason: Option<String>,
        /// Seconds it ran.
        elapsed_s: f64,
    },
}

/// Where the pilot's looks at the board come from.
pub trait Eyes: Send {
    /// A look at the board from a frame taken at or after `after_s`; `None` while no such
    /// frame has arrived yet.
    fn look(&mut self, after_s: f64) -> Option<Result<Percept, String>>;
}

/// Eyes over a source of the latest camera frame (or the camera's error) and the detector.
pub struct DetectorEyes<F>
where
    F: FnMut() -> Option<Result<Frame, String>> + Send,
{
    latest: F,
    detector: Detector,
}

impl<F> DetectorEyes<F>
where
    F: FnMut() -> Option<Result<Frame, String>> + Send,
{
    /// Eyes that read frames from `latest` and detect with `detector`.
    pub fn new(latest: F, detector: Detector) -> Self {
        DetectorEyes { latest, detector }
    }
}

impl<F> Eyes for DetectorEyes<F>
where
    F: FnMut() -> Option<Result<Frame, String>> + Send,
{
    fn look(&mut self, after_s: f64) -> Option<Result<Percept, String>> {
        match (self.latest)()? {
            Err(e) => Some(Err(e)),
            Ok(frame) if frame.time_s + 1e-9 >= after_s => Some(
                self.detector
                    .detect(&frame)
                    .map(|d| Percept::from_detections(frame.time_s, &d))
                    .map_err(|e| e.to_string()),
            ),
            Ok(_) => None,
        }
    }
}

/// The pilot.
pub struct Pilot {
    requests: Receiver<PilotRequest>,
    events: Sender<PilotEvent>,
    eyes: Box<dyn Eyes>,
    arm: ArmConfig,
    cfg: AutonomyConfig,
    finger_past_tip_mm: f64,
    run: Option<(TaskId, TaskRun)>,
    replay: Option<ReplayRun>,
    want: Option<f64>,
    logged: usize,
    ticks: u64,
}

impl std::fmt::Debug for Pilot {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Pilot")
            .field("task", &self.run.as_ref().map(|(t, _)| *t))
            .field(
                "replay",
                &self.replay.as_ref().map(|r| r.path().name.clone()),
            )
            .finish()
    }
}

impl Pilot {
    /// A pilot reading `requests`, reporting on `events`, seeing through `eyes`.
    pub fn new(
        requests: Receiver<PilotRequest>,
        events: Sender<PilotEvent>,
        eyes: Box<dyn Eyes>,
        arm: ArmConfig,
        cfg: AutonomyConfig,
        finger_past_tip_mm: f64,
    ) -> Self {
        Pilot {
            requests,
            events,
            eyes,
            arm,
            cfg,
            finger_past_tip_mm,
            run: None,
            replay: None,
            want: None,
            logged: 0,
            ticks: 0,
        }
    }

    fn finish(&mut self, now_s: f64) {
        if let Some((task, run)) = self.run.take() {
            let st = run.status(now_s);
            // The last status too (statuses go out every tenth tick): the screen's progress
            // then shows the run as it ended.
            let _ = self.events.send(PilotEvent::Status(st.clone()));
            let _ = self.events.send(PilotEvent::Finished {
                task,
                counts: run.counts(),
                reason: run.reason().map(str::to_string),
                elapsed_s: st.elapsed_s,
            });
        }
        self.want = None;
    }
}

impl TickHook for Pilot {
    fn before_tick(&mut self, now_s: f64, last: &ArmTelemetry) -> Vec<ArmCommand> {
        let mut out = Vec::new();
        loop {
            match self.requests.try_recv() {
                Ok(PilotRequest::Abort(reason)) => {
                    if let Some((_, run)) = self.run.as_mut() {
                        out.extend(run.abort(now_s, reason.clone()).commands);
                    }
                    if let Some(r) = self.replay.as_mut() {
                        out.extend(r.stop(reason));
                    }
                }
                Ok(PilotRequest::Start(task)) => {
                    self.stop_all(now_s, "another task was started", &mut out);
                    if let Some(logic) = logic_for(task) {
                        let run = TaskRun::new(
                            logic,
                            &self.arm,
                            self.cfg.clone(),
                            self.finger_past_tip_mm,
                        );
                        self.run = Some((task, run));
                        self.logged = 0;
                        let _ = self.events.send(PilotEvent::Started(task));
                    }
                }
                Ok(PilotRequest::Replay(req)) => {
                    self.stop_all(now_s, "a replay was started", &mut out);
                    let ReplayRequest { path, speed, loops } = *req;
                    self.replay = Some(ReplayRun::new(path, &self.arm, speed, loops));
                }
                Err(TryRecvError::Empty) | Err(TryRecvError::Disconnected) => break,
            }
        }
        self.step_replay(now_s, last, &mut out);
        let Some((_, run)) = self.run.as_mut() else {
            return out;
        };
        let (mut percept, mut camera_error) = (None, None);
        if let Some(after) = self.want {
            match self.eyes.look(after) {
                Some(Ok(p)) => percept = Some(p),
                Some(Err(e)) => camera_error = Some(e),
                None => {}
            }
        }
        let step = run.step(TickIn {
            now_s,
            telemetry: last,
            percept,
            camera_error,
        });
        self.want = step.want_percept_after_s;
        out.extend(step.commands);
        self.ticks += 1;
        self.flush(now_s);
        if self
            .run
            .as_ref()
            .is_some_and(|(_, r)| r.state().is_terminal())
        {
            self.finish(now_s);
        }
        out
    }
}

impl Pilot {
    /// Ends whatever runs (a task or a replay), saying why, before something else starts.
    fn stop_all(&mut self, now_s: f64, why: &str, out: &mut Vec<ArmCommand>) {
        if let Some((_, run)) = self.run.as_mut() {
            out.extend(run.abort(now_s, why).commands);
        }
        self.flush(now_s);
        self.finish(now_s);
        if let Some(r) = self.replay.as_mut() {
            out.extend(r.stop(why));
        }
        self.finish_replay(now_s);
    }

    fn step_replay(&mut self, now_s: f64, last: &ArmTelemetry, out: &mut Vec<ArmCommand>) {
        let Some(r) = self.replay.as_mut() else {
            return;
        };
        if r.ended().is_none() {
            let before = r.passes_started();
            let tick = r.step(now_s, last);
            if let Some(s) = tick.sample {
                let _ = self.events.send(PilotEvent::ReplaySample(s));
            }
            if r.passes_started() > before {
                let _ = self.events.send(PilotEvent::ReplayPass {
                    name: r.path().name.clone(),
                    pass: r.passes_started(),
                    loops: r.loops(),
                    pass_s: r.pass_duration_s(),
                });
            }
            out.extend(tick.commands);
        }
        if r.ended().is_some() {
            self.finish_replay(now_s);
        }
    }

    fn finish_replay(&mut self, now_s: f64) {
        if let Some(r) = self.replay.take() {
            let reason = match r.ended() {
                Some(ReplayEnd::Stopped(why)) => Some(why.clone()),
                Some(ReplayEnd::Finished) => None,
                None => Some("the pilot stopped".to_string()),
            };
            let _ = self.events.send(PilotEvent::ReplayFinished {
                name: r.path().name.clone(),
                passes: r.passes_started(),
                reason,
                elapsed_s: r.elapsed_s(now_s),
            });
        }
    }

    fn flush(&mut self, now_s: f64) {
        let Some((_, run)) = self.run.as_ref() else {
            return;
        };
        for t in &run.log()[self.logged..] {
            let _ = self.events.send(PilotEvent::Transition(t.clone()));
        }
        self.logged = run.log().len();
        if self.ticks % 10 == 0 {
            let _ = self.events.send(PilotEvent::Status(run.status(now_s)));
        }
    }
}
