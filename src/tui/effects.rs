//! Carrying out what the app asks for ([`Effect`]): commands and the E-stop to the control
//! loop, requests to the pilot, changes to the simulated world, files written and read, and
//! the referee's judgement of a finished run on the simulator (once the blocks are at rest).
//! Answers go back into the app as messages, and what they ask for is carried out in turn.

use super::app::{App, Effect, LogLevel, Msg, Saved, SimRequest};
use super::pilot_link::{Perception, PilotLink};
pub use super::saved_paths::list_paths;
use crate::arm::ControlHandle;
use crate::autonomy::pilot::{PilotEvent, PilotRequest};
use crate::autonomy::teach::{TaughtPath, path_csv};
use crate::config::atomic_write;
use crate::sim::{RefereeRules, RunFacts, SharedWorld, referee};
use std::collections::VecDeque;
use std::sync::Arc;
use std::time::{Duration, Instant};

/// Longest wait for the blocks to come to rest before a finished run is judged.
pub const JUDGE_WAIT: Duration = Duration::from_secs(2);

/// What the console's effects act on.
#[derive(Debug)]
pub struct Runtime {
    /// The control loop.
    pub control: ControlHandle,
    /// The simulated world (simulator mode).
    pub world: Option<SharedWorld>,
    /// The pilot's channels.
    pub pilot: PilotLink,
    /// The referee's rules (simulator mode).
    pub referee: RefereeRules,
    judge: Option<(RunFacts, Instant)>,
    perception_rev: u64,
}

impl Runtime {
    /// A runtime over these parts.
    pub fn new(
        control: ControlHandle,
        world: Option<SharedWorld>,
        pilot: PilotLink,
        referee: RefereeRules,
        perception_rev: u64,
    ) -> Self {
        Runtime {
            control,
            world,
            pilot,
            referee,
            judge: None,
            perception_rev,
        }
    }

    /// Carries out `effects` and everything the answers ask for.
    pub fn carry_out(&mut self, app: &mut App, effects: Vec<Effect>) {
        let mut queue: VecDeque<Effect> = effects.into();
        while let Some(effect) = queue.pop_front() {
            if let Some(msg) = self.one(app, effect) {
                queue.extend(app.update(msg));
            }
        }
        if app.vision().revision != self.perception_rev {
            self.perception_rev = app.vision().revision;
            let _ = self.pilot.settings.send(Perception::of(app.vision()));
        }
    }

    /// Hands the pilot's news to the app and judges a finished run once the board is still;
    /// true when anything happened.
    pub fn poll(&mut self, app: &mut App) -> bool {
        let mut any = false;
        while let Ok(e) = self.pilot.events.try_recv() {
            any = true;
            let effects = app.update(Msg::Pilot(e));
            self.carry_out(app, effects);
        }
        if let Some(msg) = self.judge_when_still() {
            any = true;
            let effects = app.update(msg);
            self.carry_out(app, effects);
        }
        any
    }

    fn judge_when_still(&mut self) -> Option<Msg> {
        let (facts, since) = self.judge.as_ref()?;
        let world = self.world.as_ref()?;
        let w = world.lock().ok()?;
        if !w.settled() && since.elapsed() < JUDGE_WAIT {
            return None;
        }
        let report = referee::report_world(&self.referee, &w, facts, &[]);
        drop(w);
        self.judge = None;
        Some(Msg::Report(Box::new(report)))
    }

    fn one(&mut self, app: &mut App, effect: Effect) -> Option<Msg> {
        match effect {
            Effect::Command(c) => {
                if self.control.commands.try_send(c).is_err() {
                    app.log(LogLevel::Warn, "control loop busy: command dropped");
                }
                None
            }
            Effect::Estop(reason) => {
                self.control.estop.engage(reason);
                None
            }
            Effect::Sim(req) => {
                match &self.world {
                    Some(w) => {
                        if let Err(e) = apply_sim(w, req) {
                            app.log(LogLevel::Error, e.to_string());
                        }
                    }
                    None => app.log(LogLevel::Warn, "no simulator to change"),
                }
                None
            }
            Effect::Pilot(req) => self.send_to_pilot(req),
            Effect::JudgeRun(facts) => {
                if self.world.is_some() {
                    self.judge = Some((*facts, Instant::now()));
                }
                None
            }
            Effect::ListPaths { dir } => Some(Msg::PathNames(list_paths(&dir))),
            Effect::LoadPath { file } => {
                let result = TaughtPath::load(&file).map(Box::new).map_err(Arc::new);
                Some(Msg::PathLoaded { file, result })
            }
            Effect::SavePath { file, path } => {
                let result = path.save(&file).map(|()| path).map_err(Arc::new);
                Some(Msg::Saved(Saved::Path { file, result }))
            }
            Effect::SaveReplayCsv { file, samples } => {
                let result = atomic_write(&file, path_csv(&samples).as_bytes())
                    .map(|()| samples.len())
                    .map_err(Arc::new);
                Some(Msg::Saved(Saved::ReplayCsv { file, result }))
            }
            Effect::SaveCamera { path, calib } => {
                let result = calib.save(&path).map(|()| calib).map_err(Arc::new);
                Some(Msg::Saved(Saved::Camera { path, result }))
            }
            Effect::SaveColors { path, colors } => {
                let result = colors.save(&path).map(|()| colors).map_err(Arc::new);
                Some(Msg::Saved(Saved::Colors { path, result }))
            }
            Effect::Quit => None,
        }
    }

    /// Sends a request to the pilot; if the control loop is gone, the app hears that the
    /// run ended, so no screen waits for it forever.
    fn send_to_pilot(&mut self, req: PilotRequest) -> Option<Msg> {
        let why = "the control loop is not running; restart armlab".to_string();
        match self.pilot.requests.send(req) {
            Ok(()) => None,
            Err(e) => match e.0 {
                PilotRequest::Start(task) => Some(Msg::Pilot(PilotEvent::Finished {
                    task,
                    counts: Default::default(),
                    reason: Some(why),
                    elapsed_s: 0.0,
                })),
                PilotRequest::Replay(r) => Some(Msg::Pilot(PilotEvent::ReplayFinished {
                    name: r.path.name,
                    passes: 0,
                    reason: Some(why),
                    elapsed_s: 0.0,
                })),
                PilotRequest::Abort(_) => None,
            },
        }
    }
}

/// Why the simulated world could not be changed.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum SimChangeError {
    /// A thread panicked while holding the world.
    #[error("the simulator stopped (its lock is poisoned); restart armlab")]
    Poisoned,
}

/// Carries out a request on the simulated world (the lock is held only for the change).
fn apply_sim(world: &SharedWorld, req: SimRequest) -> Result<(), SimChangeError> {
    let mut w = world.lock().map_err(|_| SimChangeError::Poisoned)?;
    match req {
        SimRequest::Load(layout) => w.load_layout(&layout),
        SimRequest::Reset => w.reset_layout(),
    }
    Ok(())
}
