//! The console's state and its dispatch. `App::update(msg)` is synchronous and returns
//! effects for the runtime to carry out; drawing only reads `&App`. So the whole UI is
//! testable without a terminal, a runtime or an arm.
//!
//! Each screen is a type that owns its state and its update, in its own file: the dashboard
//! (`dashboard.rs`), teach (`teach.rs`, `teach_prompt.rs`, `teach_replay.rs`), calibrate
//! (`calib.rs`, `calib_update.rs`), vision (`vision_screen.rs`), HSV (`hsv_tune.rs`), tasks
//! (`tasks.rs`) and the log (`log_screen.rs`). A screen's update takes a key's action and a
//! read-only [`Ctx`] (the feeds, and who drives the arm), and hands back an [`Outcome`]:
//! effects, and lines for the log. The app keeps what every screen reads (the [`Feeds`], the
//! perception settings, the log, the one-line message, the simulated board's layouts) and
//! hands each screen only what it may change. No screen imports this file.

mod access;

use super::calib::CalibrateScreen;
use super::camera::CameraFeed;
use super::ctx::Driving;
use super::dashboard::DashboardScreen;
use super::event_log::EventLog;
use super::feeds::Feeds;
use super::graphics::Graphics;
use super::hsv_tune::HsvScreen;
use super::jog::cycle;
use super::keymap;
use super::keys::{Action, Binding, lookup};
use super::log_screen::LogScreen;
use super::outcome::Outcome;
use super::preview::PreviewSpec;
use super::preview_spec;
use super::screen::Screen;
use super::sim_board::SimBoard;
use super::tasks::TasksScreen;
use super::teach::TeachScreen;
use super::theme::Theme;
use super::vision_screen::VisionScreen;
use super::vision_setup::VisionSetup;
use crate::arm::ArmEvent;
use crate::autonomy::pilot::PilotEvent;
use crate::config::ArmConfig;
use crate::vision::CameraCalibration;
use crossterm::event::MouseEvent;
use ratatui::layout::Rect;
use std::path::PathBuf;

pub use super::ctx::Ctx;
pub use super::event_log::LOG_CAPACITY;
pub use super::jog::{CARTESIAN_STEPS_MM, CartAxis, JOINT_STEPS_DEG, JogMode, SPEED_SCALES};
pub use super::msg::{Effect, LogLevel, LogLine, Msg, Saved, SimRequest};

/// The console's state.
#[derive(Debug, Clone)]
pub struct App {
    theme: Theme,
    /// Theme names the theme key cycles through.
    theme_names: Vec<String>,
    /// Where the arm is driven from ("simulator", a port).
    source: String,
    feeds: Feeds,
    /// Calibration, thresholds, where they are saved (the calibration and HSV screens change
    /// them; the vision screen, the previews and the pilot use them).
    vision: VisionSetup,
    log: EventLog,
    /// One line under the jog panel: the last refusal or hint about the arm.
    message: Option<(LogLevel, String)>,
    help: bool,
    quitting: bool,
    screen: Screen,
    board: SimBoard,
    dashboard: DashboardScreen,
    teach: TeachScreen,
    calib: CalibrateScreen,
    vision_screen: VisionScreen,
    hsv: HsvScreen,
    tasks: TasksScreen,
    log_screen: LogScreen,
}

impl App {
    /// A new console state on the dashboard, with no calibration loaded and half-block
    /// pictures (the runtime sets the real ones).
    pub fn new(theme: Theme, theme_names: Vec<String>, arm: &ArmConfig, source: String) -> Self {
        let vision = VisionSetup::empty(PathBuf::from("calibration"));
        App {
            theme,
            theme_names,
            source,
            feeds: Feeds::new(arm.kinematics()),
            teach: TeachScreen::new(arm, vision.dir.join("paths")),
            vision,
            log: EventLog::default(),
            message: None,
            help: false,
            quitting: false,
            screen: Screen::Dashboard,
            board: SimBoard::default(),
            dashboard: DashboardScreen::new(arm),
            calib: CalibrateScreen::default(),
            vision_screen: VisionScreen::default(),
            hsv: HsvScreen::default(),
            tasks: TasksScreen::default(),
            log_screen: LogScreen::default(),
        }
    }

    /// Uses this calibration and these thresholds (and saves them, and the taught paths,
    /// where they came from).
    pub fn with_vision(mut self, vision: VisionSetup) -> Self {
        self.vision = vision;
        self.teach.set_paths_dir(self.vision.dir.join("paths"));
        self.calib.restart(&self.vision, self.feeds.frame_size());
        self
    }

    /// Draws pictures this way.
    pub fn with_graphics(mut self, graphics: Graphics) -> Self {
        self.feeds.graphics = graphics;
        self
    }

    /// Takes a calibration into use without saving it (the simulated camera's known pose).
    pub fn use_calibration(&mut self, c: CameraCalibration) {
        self.vision.set_calibration(c);
    }

    /// The seed the next task layout from the keyboard gets.
    pub fn set_next_seed(&mut self, seed: u64) {
        self.board.next_seed = seed;
    }

    /// Appends a log line, stamped with the control loop's clock.
    pub fn log(&mut self, level: LogLevel, text: impl Into<String>) {
        self.log.push(self.feeds.now_s(), level, text.into());
    }

    /// Who drives the arm now: a task, a replay, or the keys.
    fn driving(&self) -> Driving {
        match self.tasks.running() {
            Some(task) => Driving::Task(task),
            None if self.teach.replaying() => Driving::Replay,
            None => Driving::Keys,
        }
    }

    /// Takes what a screen handed back: its lines into the log (and the message), its
    /// effects out to the runtime.
    fn apply(&mut self, out: Outcome) -> Vec<Effect> {
        if out.clear_message {
            self.message = None;
        }
        for n in out.notices {
            if n.message {
                self.message = Some((n.level, n.text.clone()));
            }
            self.log(n.level, n.text);
        }
        out.effects
    }

    /// The key tables in force: the shared keys first (no screen can take them over), then
    /// the screen's own, in the state it is in.
    pub fn key_tables(&self) -> Vec<&'static [Binding]> {
        if self.screen == Screen::Teach && self.teach.prompt.is_some() {
            // Typing a name: every letter types (q too); the shared keys come after, so
            // space is still the E-stop and Ctrl-C still quits.
            return vec![keymap::TEACH_PROMPT, keymap::GLOBAL];
        }
        let mut t: Vec<&'static [Binding]> = vec![keymap::GLOBAL];
        t.extend(self.screen_tables());
        // On a real arm the simulator's keys are not shown, but pressing one says why it
        // does nothing.
        if self.screen == Screen::Dashboard && self.feeds.sim.is_none() {
            t.push(keymap::DASHBOARD_SIM);
        }
        t
    }

    /// The screen's own key tables, in status-line order.
    pub fn screen_tables(&self) -> Vec<&'static [Binding]> {
        let on_sim = self.feeds.sim.is_some();
        match self.screen {
            Screen::Dashboard => DashboardScreen::key_tables(on_sim),
            Screen::Calibrate => self.calib.key_tables(),
            Screen::Vision => vec![keymap::VISION],
            Screen::Hsv => vec![keymap::HSV],
            Screen::Log => vec![keymap::LOG],
            Screen::Teach => self.teach.key_tables(),
            Screen::Tasks => TasksScreen::key_tables(on_sim),
        }
    }

    /// Whether the camera should deliver frames: a screen shows them, or a task looks.
    pub fn wants_camera(&self) -> bool {
        self.screen.uses_camera() || self.tasks.running().is_some()
    }

    /// What the screen shown wants from the camera; `None` when it shows no picture (or is
    /// paused).
    pub fn preview_spec(&self) -> Option<PreviewSpec> {
        let style = preview_spec::style(&self.theme);
        let (feeds, vision) = (&self.feeds, &self.vision);
        match self.screen {
            Screen::Calibrate => Some(preview_spec::calibrate(&self.calib, feeds, style)),
            Screen::Vision => preview_spec::vision(&self.vision_screen, feeds, vision, style),
            Screen::Hsv => Some(preview_spec::hsv(&self.hsv, feeds, vision, style)),
            Screen::Dashboard | Screen::Log | Screen::Teach | Screen::Tasks => None,
        }
    }

    /// Applies one message; returns what the runtime must do.
    pub fn update(&mut self, msg: Msg) -> Vec<Effect> {
        match msg {
            Msg::Telemetry(t) => self.feeds.on_telemetry(*t),
            Msg::Arm(e) => return self.apply(arm_event(e)),
            Msg::Interrupt => return self.quit(),
            Msg::Sim(s) => self.feeds.sim = Some(*s),
            Msg::Resize(w, h) => self.feeds.area = Rect::new(0, 0, w, h),
            Msg::Camera(feed) => self.on_camera(*feed),
            Msg::Preview(set) => self.feeds.preview = Some(set),
            Msg::Saved(s) => {
                let out = match s {
                    Saved::Camera { path, result } => {
                        self.calib.on_saved(path, result, &mut self.vision)
                    }
                    Saved::Colors { path, result } => {
                        self.hsv.on_saved(path, result, &mut self.vision)
                    }
                    Saved::Path { file, result } => self.teach.on_path_saved(file, result),
                    Saved::ReplayCsv { file, result } => {
                        self.teach.on_replay_csv_saved(file, result)
                    }
                };
                return self.apply(out);
            }
            Msg::Pilot(e) => {
                let ctx = self.feeds.ctx(self.driving());
                let out = match e {
                    PilotEvent::ReplayPass { .. }
                    | PilotEvent::ReplaySample(_)
                    | PilotEvent::ReplayFinished { .. } => self.teach.on_replay_event(e, &ctx),
                    e => self.tasks.on_pilot(e, &ctx),
                };
                return self.apply(out);
            }
            Msg::Report(r) => {
                let out = self.tasks.on_report(*r);
                return self.apply(out);
            }
            Msg::PathNames(r) => self.teach.on_path_names(r),
            Msg::PathLoaded { file, result } => {
                let out = self.teach.on_path_loaded(file, result);
                return self.apply(out);
            }
            Msg::Mouse(m) => self.on_mouse(m),
            Msg::Key(k) => {
                if self.help {
                    return match lookup(&k, &[keymap::GLOBAL]) {
                        Some(a @ (Action::Quit | Action::Estop)) => self.act(a),
                        _ => {
                            self.help = false;
                            Vec::new()
                        }
                    };
                }
                if let Some(a) = lookup(&k, &self.key_tables()) {
                    return self.act(a);
                }
            }
        }
        Vec::new()
    }

    fn quit(&mut self) -> Vec<Effect> {
        self.quitting = true;
        self.log(LogLevel::Info, "quitting: stopping the arm first");
        vec![Effect::Quit]
    }

    fn on_camera(&mut self, feed: CameraFeed) {
        let before = self.feeds.camera.as_ref().and_then(|c| c.error.clone());
        match (&before, &feed.error) {
            (None, Some(e)) => self.log(LogLevel::Warn, format!("camera: {e}")),
            (Some(a), Some(b)) if a != b => self.log(LogLevel::Warn, format!("camera: {b}")),
            (Some(_), None) if feed.frame.is_some() => self.log(
                LogLevel::Info,
                format!("camera: frames from {}", feed.source),
            ),
            _ => {}
        }
        let first = self.feeds.frame().is_none() && feed.frame.is_some();
        self.feeds.camera = Some(feed);
        if first {
            // The crosshair starts where the calibration in use puts the first corner.
            self.calib
                .place_crosshair(&self.vision, self.feeds.frame_size());
        }
    }

    fn on_mouse(&mut self, m: MouseEvent) {
        let ctx = self.feeds.ctx(self.driving());
        match self.screen {
            Screen::Calibrate => self.calib.on_mouse(m, &ctx),
            Screen::Hsv => self.hsv.on_mouse(m, &ctx),
            Screen::Log => self.log_screen.on_mouse(m, &self.log),
            _ => {}
        }
    }

    fn act(&mut self, a: Action) -> Vec<Effect> {
        let ctx = self.feeds.ctx(self.driving());
        let out = match a {
            Action::Quit => return self.quit(),
            Action::Estop => {
                self.log(LogLevel::Error, "E-stop pressed");
                return vec![Effect::Estop(
                    "E-stop pressed by the operator (space)".into(),
                )];
            }
            Action::ToggleHelp => {
                self.help = !self.help;
                Outcome::none()
            }
            Action::CloseHelp => {
                self.help = false;
                Outcome::none()
            }
            Action::Goto(s) => {
                self.screen = s;
                Outcome::none()
            }
            Action::CycleScreen(d) => {
                self.screen = self.screen.cycle(i32::from(d));
                Outcome::none()
            }
            Action::CycleTheme => self.cycle_theme(),
            Action::Calib(c) => self.calib.update(c, &ctx, &self.vision),
            Action::Hsv(h) => self.hsv.update(h, &ctx, &mut self.vision),
            Action::Vision(v) => {
                self.vision_screen.update(v, &ctx);
                Outcome::none()
            }
            Action::Log(l) => {
                self.log_screen.update(l, &self.log);
                Outcome::none()
            }
            Action::Teach(t) => self.teach.update(t, &ctx),
            Action::Tasks(t) => self.tasks.update(t, &ctx, &mut self.board),
            arm => self.dashboard.update(arm, &ctx, &mut self.board),
        };
        self.apply(out)
    }

    fn cycle_theme(&mut self) -> Outcome {
        let mut out = Outcome::none();
        let i = self
            .theme_names
            .iter()
            .position(|n| *n == self.theme.name)
            .unwrap_or(0);
        let next = self.theme_names[cycle(i, 1, self.theme_names.len().max(1))].clone();
        match Theme::find(&next, super::user_theme_dir().as_deref()) {
            Ok(t) => {
                self.theme = t;
                out.say(LogLevel::Info, format!("theme: {next}"));
            }
            Err(e) => out.say(LogLevel::Error, e.to_string()),
        }
        out
    }
}

/// What the operator is told of an event from the control loop.
fn arm_event(e: ArmEvent) -> Outcome {
    let mut out = Outcome::none();
    match e {
        ArmEvent::Clamped(c) => out.say(LogLevel::Warn, c.to_string()),
        ArmEvent::EstopEngaged { reason } => out.log(LogLevel::Error, format!("E-STOP: {reason}")),
        ArmEvent::EstopCleared => {
            out.say(LogLevel::Info, "E-stop cleared; the arm holds where it is")
        }
        ArmEvent::Refused { reason } => out.say(LogLevel::Warn, reason),
        ArmEvent::LinkLost { error } => out.say(LogLevel::Error, format!("lost the arm: {error}")),
        ArmEvent::LinkRestored => out.say(LogLevel::Info, "contact with the arm restored"),
        ArmEvent::ServoAlarm { joint, alarms } => out.say(
            LogLevel::Error,
            format!("{joint} servo alarm: {}", alarms.join(", ")),
        ),
        ArmEvent::Info(s) => out.log(LogLevel::Info, s),
    }
    out
}
