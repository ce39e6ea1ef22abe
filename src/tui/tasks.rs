//! The tasks screen's state: the run under way or the last one (its task, the state machine's
//! state and every transition with its reason, progress, elapsed time, the counters, how it
//! ended) and, on the simulator, the referee's report once the blocks have come to rest.
//!
//! Keys 1-5 start a task at once. On the simulator a task runs on the board as it is when
//! that task's layout is on it and no run has touched it since it was laid out (so a board set
//! up on the dashboard, with `1`-`5` or `R`, is used as it is); otherwise a fresh layout with
//! a new seed is laid out first. On a real arm the operator lays the blocks out by hand. The
//! tasks see the board only through the camera and the detector.

use super::ctx::{Ctx, Driving};
use super::keymap;
use super::keys::{Binding, TasksAction};
use super::msg::{Effect, LogLevel};
use super::outcome::Outcome;
use super::sim_board::SimBoard;
use crate::autonomy::pilot::{PilotEvent, PilotRequest};
use crate::autonomy::{RunCounts, RunStatus, Transition};
use crate::sim::{RunFacts, RunReport, TaskId};

/// How a run ended, as the pilot said.
#[derive(Debug, Clone, PartialEq)]
pub struct TaskEnd {
    /// Counters.
    pub counts: RunCounts,
    /// Why it ended early, if it did.
    pub reason: Option<String>,
    /// Seconds it ran.
    pub elapsed_s: f64,
}

/// A run under way or the last one.
#[derive(Debug, Clone, PartialEq)]
pub struct TaskRunView {
    /// The task.
    pub task: TaskId,
    /// The layout's seed (simulator).
    pub seed: Option<u64>,
    /// Clock time the run was asked for, seconds.
    pub requested_s: f64,
    /// The pilot has started it.
    pub started: bool,
    /// The latest status.
    pub status: Option<RunStatus>,
    /// Every transition so far.
    pub transitions: Vec<Transition>,
    /// How it ended, once it has.
    pub end: Option<TaskEnd>,
    /// The referee's report (simulator), once judged.
    pub report: Option<Box<RunReport>>,
    /// Waiting for the referee.
    pub judging: bool,
    /// The controller's clamp counter when the run started.
    pub clamped_at_start: u64,
}

impl TaskRunView {
    /// Still going (or about to start).
    pub fn running(&self) -> bool {
        self.end.is_none()
    }

    /// The state now: the last transition's, or idle.
    pub fn state_name(&self) -> &'static str {
        self.status
            .as_ref()
            .map(|s| s.state)
            .or_else(|| self.transitions.last().map(|t| t.to))
            .map_or("starting", |s| s.name())
    }
}

/// The tasks screen's state (the board it runs on is the console's [`SimBoard`]).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TasksScreen {
    /// The run under way or the last one.
    pub run: Option<TaskRunView>,
    /// Transition lines scrolled back from the newest.
    pub back: usize,
    /// The last hint or refusal.
    pub note: Option<(LogLevel, String)>,
}

/// The paper team's time for a task on real hardware (TASKS.md), seconds.
pub fn paper_time_s(task: TaskId) -> Option<f64> {
    match task {
        TaskId::PickPlace => Some(19.5),
        TaskId::PickStack => Some(34.7),
        TaskId::LineUp => Some(87.0),
        TaskId::StackHigh => Some(149.0),
        TaskId::Pyramid => Some(280.0),
        _ => None,
    }
}

impl TasksScreen {
    fn say(&mut self, out: &mut Outcome, level: LogLevel, text: impl Into<String>) {
        let text = text.into();
        out.log(level, text.clone());
        self.note = Some((level, text));
    }

    /// Whether a task is under way.
    pub fn running(&self) -> Option<TaskId> {
        self.run.as_ref().filter(|r| r.running()).map(|r| r.task)
    }

    /// The screen's key tables, in status-line order.
    pub fn key_tables(on_sim: bool) -> Vec<&'static [Binding]> {
        let mut t = vec![keymap::TASKS];
        if on_sim {
            t.push(keymap::TASKS_SIM);
        }
        t
    }

    /// Carries out a tasks key; a start on the simulator may lay the board out first.
    pub fn update(&mut self, a: TasksAction, ctx: &Ctx<'_>, board: &mut SimBoard) -> Outcome {
        let mut out = Outcome::none();
        match a {
            TasksAction::Start(task) => return self.start(task, ctx, board),
            TasksAction::Abort => {
                if self.running().is_some() {
                    self.say(&mut out, LogLevel::Warn, "abort asked (Esc)");
                    out.push(Effect::Pilot(PilotRequest::Abort(
                        "aborted by the operator (Esc)".into(),
                    )));
                } else {
                    self.say(&mut out, LogLevel::Info, "no task to abort");
                }
            }
            TasksAction::ResetBoard => {
                if self.running().is_some() {
                    let why = "a task is running: Esc aborts it first";
                    self.say(&mut out, LogLevel::Warn, why);
                    return out;
                }
                if ctx.sim().is_none() {
                    let why = "the board resets on the simulator only";
                    self.say(&mut out, LogLevel::Warn, why);
                    return out;
                }
                self.say(
                    &mut out,
                    LogLevel::Info,
                    "the board is back as its layout started",
                );
                board.reset(&mut out);
            }
            TasksAction::ScrollUp => {
                let n = self.run.as_ref().map_or(0, |r| r.transitions.len());
                self.back = (self.back + 1).min(n.saturating_sub(1));
            }
            TasksAction::ScrollDown => self.back = self.back.saturating_sub(1),
        }
        out
    }

    fn start(&mut self, task: TaskId, ctx: &Ctx<'_>, board: &mut SimBoard) -> Outcome {
        let mut out = Outcome::none();
        if let Some(running) = self.running() {
            let text = format!("{} is running: Esc aborts it first", running.title());
            self.say(&mut out, LogLevel::Warn, text);
            return out;
        }
        if ctx.driving == Driving::Replay {
            self.say(
                &mut out,
                LogLevel::Warn,
                "a replay is running: Esc on the Teach screen (F2) stops it first",
            );
            return out;
        }
        let Some(t) = ctx.telemetry() else {
            self.say(&mut out, LogLevel::Warn, "no contact with the arm yet");
            return out;
        };
        if t.estop.is_some() {
            self.say(
                &mut out,
                LogLevel::Warn,
                "E-stop engaged: clear it first (c on the dashboard)",
            );
            return out;
        }
        if !t.torque_on {
            self.say(
                &mut out,
                LogLevel::Warn,
                "torque is off: switch it on first (t on the dashboard)",
            );
            return out;
        }
        let mut seed = None;
        if let Some(snap) = ctx.sim() {
            if snap.task == Some(task) && board.fresh {
                seed = snap.seed;
                out.log(
                    LogLevel::Info,
                    format!(
                        "{} on the board as laid out (seed {})",
                        task.title(),
                        snap.seed.map_or("-".into(), |s| s.to_string())
                    ),
                );
            } else {
                seed = Some(board.next_seed);
                if !board.lay_out(task, true, &mut out) {
                    // The layout could not be made; the board said why.
                    return out;
                }
            }
        }
        board.fresh = false;
        self.back = 0;
        self.run = Some(TaskRunView {
            task,
            seed,
            requested_s: ctx.now_s(),
            started: false,
            status: None,
            transitions: Vec::new(),
            end: None,
            report: None,
            judging: false,
            clamped_at_start: t.clamped_total,
        });
        self.say(
            &mut out,
            LogLevel::Info,
            format!("starting {}", task.title()),
        );
        out.push(Effect::Pilot(PilotRequest::Start(task)));
        out
    }

    /// A task event from the pilot.
    pub fn on_pilot(&mut self, e: PilotEvent, ctx: &Ctx<'_>) -> Outcome {
        let mut out = Outcome::none();
        let clamped_now = ctx.telemetry().map_or(0, |t| t.clamped_total);
        let on_sim = ctx.sim().is_some();
        let Some(run) = self.run.as_mut() else {
            return out;
        };
        match e {
            PilotEvent::Started(task) if task == run.task => run.started = true,
            PilotEvent::Transition(tr) => {
                let line = format!("{}: {} -> {}: {}", run.task, tr.from, tr.to, tr.reason);
                run.transitions.push(tr);
                if self.back > 0 {
                    // Keep the lines in view where they are while reading back.
                    self.back += 1;
                }
                out.log(LogLevel::Info, line);
            }
            PilotEvent::Status(s) => run.status = Some(s),
            PilotEvent::Finished {
                task,
                counts,
                reason,
                elapsed_s,
            } if task == run.task && run.running() => {
                run.end = Some(TaskEnd {
                    counts,
                    reason: reason.clone(),
                    elapsed_s,
                });
                if let Some(s) = run.status.as_mut() {
                    s.elapsed_s = elapsed_s;
                    s.counts = counts;
                    if let Some(last) = run.transitions.last() {
                        s.state = last.to;
                    }
                }
                let facts = RunFacts {
                    sim_s: elapsed_s,
                    // The console runs on the wall clock: both are the same here.
                    wall_s: elapsed_s,
                    grasp_attempts: counts.grasp_attempts,
                    grasp_retries: counts.grasp_retries,
                    clamped_commands: clamped_now.saturating_sub(run.clamped_at_start) as u32,
                    abort_reason: reason.clone(),
                };
                run.judging = on_sim;
                let text = match &reason {
                    None => format!("{} done in {elapsed_s:.1} s", task.title()),
                    Some(r) => format!("{} ended after {elapsed_s:.1} s: {r}", task.title()),
                };
                let level = if reason.is_none() {
                    LogLevel::Info
                } else {
                    LogLevel::Warn
                };
                self.say(&mut out, level, text);
                if on_sim {
                    out.push(Effect::JudgeRun(Box::new(facts)));
                }
            }
            _ => {}
        }
        out
    }

    /// The referee's report arrived.
    pub fn on_report(&mut self, r: RunReport) -> Outcome {
        let mut out = Outcome::none();
        let Some(run) = self.run.as_mut() else {
            return out;
        };
        run.judging = false;
        let line = format!(
            "referee: {} (seed {}): {}, score {} of {}",
            r.task,
            r.seed.map_or("-".into(), |s| s.to_string()),
            if r.success { "SUCCESS" } else { "not done" },
            r.score,
            r.max_score
        );
        run.report = Some(Box::new(r));
        out.log(LogLevel::Info, line);
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tui::test_feeds::{feeds, holding, keys, limp};

    #[test]
    fn a_start_on_a_real_arm_asks_the_pilot_and_follows_the_run() {
        let f = feeds(Some(holding()));
        let mut t = TasksScreen::default();
        let mut board = SimBoard::default();
        let out = t.update(TasksAction::Start(TaskId::PickStack), &keys(&f), &mut board);
        assert_eq!(
            out.effects,
            vec![Effect::Pilot(PilotRequest::Start(TaskId::PickStack))]
        );
        assert_eq!(t.running(), Some(TaskId::PickStack));
        assert_eq!(t.run.as_ref().map(|r| r.seed), Some(None), "no layout");
        let again = t.update(TasksAction::Start(TaskId::LineUp), &keys(&f), &mut board);
        assert!(again.effects.is_empty());
        assert!(again.texts()[0].contains("Esc aborts it first"));

        let done = PilotEvent::Finished {
            task: TaskId::PickStack,
            counts: RunCounts::default(),
            reason: None,
            elapsed_s: 12.5,
        };
        let out = t.on_pilot(done, &keys(&f));
        assert!(out.effects.is_empty(), "no referee on a real arm");
        assert_eq!(out.texts(), vec!["Task 2: Pick 'n stack done in 12.5 s"]);
        assert_eq!(t.running(), None);
        assert!(t.run.as_ref().is_some_and(|r| !r.judging));
    }

    #[test]
    fn a_start_is_refused_while_a_replay_runs_or_the_arm_is_limp() {
        let f = feeds(Some(holding()));
        let mut t = TasksScreen::default();
        let mut board = SimBoard::default();
        let replay = f.ctx(Driving::Replay);
        let out = t.update(TasksAction::Start(TaskId::PickPlace), &replay, &mut board);
        assert!(out.effects.is_empty() && out.texts()[0].contains("a replay is running"));
        let limp = feeds(Some(limp()));
        let out = t.update(
            TasksAction::Start(TaskId::PickPlace),
            &keys(&limp),
            &mut board,
        );
        assert!(out.texts()[0].contains("torque is off"), "{out:?}");
        assert!(t.run.is_none());
        let out = t.update(TasksAction::Abort, &keys(&f), &mut board);
        assert!(out.effects.is_empty());
        assert_eq!(t.note.map(|n| n.1), Some("no task to abort".to_string()));
    }
}
