//! The operator console: the app's dispatch ([`app`]) over screens that own their state and
//! update (one type a screen: [`dashboard`], [`teach`], [`calib`], [`vision_screen`],
//! [`hsv_tune`], [`tasks`], [`log_screen`]), what they read ([`ctx`], [`feeds`]) and hand
//! back ([`outcome`], [`msg`]), the screens' list ([`screen`]), the keys ([`keys`], tables in
//! [`keymap`]), layout ([`layout`]), drawing ([`view`]), themes ([`theme`]), the camera
//! thread ([`camera`]), camera previews ([`preview`], encoded for the terminal's
//! [`graphics`]) and the terminal event loop ([`run_console`]).

pub mod app;
pub mod calib;
mod calib_update;
pub mod camera;
pub mod ctx;
pub mod dashboard;
pub mod effects;
pub mod event_log;
pub mod feeds;
pub mod graphics;
pub mod hsv_tune;
pub mod jog;
pub mod keymap;
pub mod keys;
pub mod layout;
pub mod log_screen;
pub mod msg;
pub mod outcome;
pub mod pilot_link;
pub mod preview;
mod preview_spec;
pub mod replay_view;
pub mod saved_paths;
pub mod screen;
pub mod sim_board;
pub mod sim_calibration;
pub mod tasks;
pub mod teach;
pub mod teach_prompt;
pub mod teach_replay;
#[cfg(test)]
mod test_feeds;
pub mod theme;
pub mod theme_contrast;
pub mod view;
pub mod vision_screen;
pub mod vision_setup;

use crate::arm::BusArm;
use crate::arm::{ArmHardware, Controller, ControllerConfig, EstopHandle, spawn_control_loop_with};
use crate::bus::{BusConfig, SerialTransport};
use crate::clock::{SharedClock, WallClock};
use crate::config::ArmConfig;
use crate::config::{CameraSpec, GraphicsChoice};
use crate::sim::bus::{SimFaults, sim_bus_arm};
use crate::sim::{LayoutRules, RefereeRules, SharedWorld, SimConfig, SimWorld, TaskId, generate};
use app::{App, Msg};
use camera::CameraHandle;
use crossterm::event::{DisableMouseCapture, EnableMouseCapture, Event, EventStream};
use effects::Runtime;
use futures::StreamExt;
use graphics::Graphics;
use preview::{Job, PreviewSpec, PreviewWorker};
use std::path::PathBuf;
use std::sync::{Arc, Mutex};
use std::time::Duration;
use theme::Theme;
use vision_setup::VisionSetup;

/// Control loop period: 100 Hz.
pub const CONTROL_PERIOD: Duration = Duration::from_millis(10);
/// Render period: about 30 Hz.
pub const RENDER_PERIOD: Duration = Duration::from_millis(33);

/// Which arm the console drives.
#[derive(Debug, Clone, PartialEq)]
pub enum ArmSource {
    /// The simulated arm through the byte-level bus.
    Simulator {
        /// Faults injected into the simulated bus.
        faults: SimFaults,
    },
    /// A real arm on a serial port.
    Serial {
        /// Port path.
        path: String,
        /// Baud rate.
        baud: u32,
        /// The adapter echoes what it sends.
        skip_echo: bool,
        /// Reply timeout, milliseconds.
        timeout_ms: u64,
    },
}

/// How the console was asked to start.
#[derive(Debug, Clone)]
pub struct ConsoleOptions {
    /// The arm's configuration.
    pub arm: ArmConfig,
    /// Theme name.
    pub theme: String,
    /// Which arm to drive.
    pub source: ArmSource,
    /// The calibration directory (`camera.toml` and `colors.toml` are read and saved here).
    pub calibration: PathBuf,
    /// The camera; `None` means the simulated one in simulator mode and none otherwise.
    pub camera: Option<CameraSpec>,
    /// How camera frames are drawn.
    pub graphics: GraphicsChoice,
    /// The simulated camera's calibration; `None`: the operator's own made on the
    /// simulator, else one made from the frames' board corners.
    pub camera_calibration: Option<crate::rig::calibrate::CalibrationChoice>,
    /// The simulated servos' profile, when `--servos` chose one (else sim.toml's).
    pub servos: Option<crate::sim::config::ServoProfile>,
}

/// Why the console could not run.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ConsoleError {
    /// The terminal could not be set up or drawn on.
    #[error(
        "terminal error: {0}. armlab needs an interactive terminal (run it directly, or in tmux)"
    )]
    Terminal(#[from] std::io::Error),
    /// The theme is unknown or broken.
    #[error(transparent)]
    Theme(#[from] theme::ThemeError),
    /// A worker thread could not be started.
    #[error(
        "cannot start a thread: {0}. The machine is out of resources; close something and retry"
    )]
    Thread(std::io::Error),
    /// The serial port cannot be opened.
    #[error(transparent)]
    Port(#[from] crate::bus::TransportError),
    /// The simulated camera's calibration could not be made or loaded.
    #[error(transparent)]
    Calibration(#[from] crate::rig::calibrate::CalibrationSetupError),
    /// The simulated world is gone (a thread panicked while holding it).
    #[error("the simulator stopped while the console started")]
    SimulatorStopped,
}

/// `~/.config/armlab/themes`, where user themes live.
pub fn user_theme_dir() -> Option<PathBuf> {
    config_dir().map(|d| d.join("themes"))
}

/// `$XDG_CONFIG_HOME/armlab` or `~/.config/armlab`.
pub fn config_dir() -> Option<PathBuf> {
    crate::config::user_config_dir()
}

/// Restores the terminal when dropped: on normal return, on `?` errors and while unwinding
/// from a panic (ratatui's panic hook covers the panic message itself; ours before it turns
/// the mouse reports off).
struct TerminalGuard;

impl Drop for TerminalGuard {
    fn drop(&mut self) {
        let _ = crossterm::execute!(std::io::stdout(), DisableMouseCapture);
        ratatui::restore();
    }
}

/// Turns mouse reports on, and off again in a panic before ratatui's hook restores the rest.
fn capture_mouse() -> std::io::Result<()> {
    let hook = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        let _ = crossterm::execute!(std::io::stdout(), DisableMouseCapture);
        hook(info);
    }));
    crossterm::execute!(std::io::stdout(), EnableMouseCapture)
}

/// Runs the console until the operator quits: on the simulated arm through the byte-level
/// bus, or on a real arm on a serial port.
pub fn run_console(opts: ConsoleOptions) -> Result<(), ConsoleError> {
    let theme = Theme::find(&opts.theme, user_theme_dir().as_deref())?;
    let clock: SharedClock = Arc::new(WallClock::new());
    match opts.source.clone() {
        ArmSource::Simulator { faults } => {
            let mut opts = opts;
            let mut sim_cfg = SimConfig::builtin();
            if let Some(p) = opts.servos {
                sim_cfg.servos.profile = p;
            }
            if sim_cfg.servos.profile == crate::sim::config::ServoProfile::Ideal {
                // Ideal servos neither sag nor feel gravity: no load model to apply.
                opts.arm = opts.arm.without_load_model();
            }
            let mut sim = SimWorld::seeded(&opts.arm, &sim_cfg, 1);
            // A newcomer meets a board with blocks on it: task 1's layout, seed 1.
            if let Ok(layout) = generate(TaskId::PickPlace, 1, &LayoutRules::default()) {
                sim.load_layout(&layout);
            }
            let world = Arc::new(Mutex::new(sim));
            let hw = sim_bus_arm(&opts.arm, world.clone(), clock.clone(), true, &faults);
            run_with_arm(opts, theme, hw, clock, Some(world))
        }
        ArmSource::Serial {
            path,
            baud,
            skip_echo,
            timeout_ms,
        } => {
            let transport = SerialTransport::open(&path, baud)?;
            let config = BusConfig {
                timeout: Duration::from_millis(timeout_ms.max(1)),
                skip_echo,
                ..BusConfig::default()
            };
            let reopen = Box::new(move || SerialTransport::open(&path, baud));
            let hw = BusArm::new(transport, config, opts.arm.clone(), Some(reopen));
            run_with_arm(opts, theme, hw, clock, None)
        }
    }
}

fn run_with_arm<H: ArmHardware + 'static>(
    opts: ConsoleOptions,
    theme: Theme,
    hw: H,
    clock: SharedClock,
    world: Option<SharedWorld>,
) -> Result<(), ConsoleError> {
    let source = hw.describe();
    let controller = Controller::new(
        hw,
        ControllerConfig::from_arm(&opts.arm),
        EstopHandle::new(),
    );
    let spec = opts.camera.clone().unwrap_or(if world.is_some() {
        CameraSpec::Sim
    } else {
        CameraSpec::None
    });
    let cam = match camera::opener(&spec, world.clone().map(|w| (w, clock.clone()))) {
        Ok((what, open)) => camera::spawn_camera(what, open).map_err(ConsoleError::Thread)?,
        Err(why) => camera::absent(&why),
    };
    let names = Theme::names(user_theme_dir().as_deref());
    let mut app =
        App::new(theme, names, &opts.arm, source).with_vision(VisionSetup::load(&opts.calibration));
    // The gripper's geometry is described with the simulator's (sim.toml), for both arms.
    let sim_cfg = match &world {
        Some(w) => w.lock().ok().map(|w| w.sim_config().clone()),
        None => SimConfig::load_from_dir(&opts.calibration).ok(),
    }
    .unwrap_or_else(SimConfig::builtin);
    // On the simulated camera: calibrated from its frames as the wizard would, unless the
    // operator made one on it with the wizard or the command line chose one.
    if spec == CameraSpec::Sim
        && let Some(w) = &world
    {
        let asked = opts.camera_calibration.as_ref();
        sim_calibration::use_sim_calibration(&mut app, w, &sim_cfg, asked)?;
    }
    let (pilot, link, pilot_warning) = pilot_link::pilot_for(
        &opts.arm,
        &opts.calibration,
        sim_cfg.gripper.finger_past_tip_mm,
        cam.feed.clone(),
        app.vision(),
    );
    let referee = match RefereeRules::load_from_dir(&opts.calibration) {
        Ok(r) => r,
        Err(e) => {
            app.log(
                app::LogLevel::Warn,
                format!("{e}; the referee uses its built-in rules"),
            );
            RefereeRules::builtin()
        }
    };
    let control = spawn_control_loop_with(controller, clock, CONTROL_PERIOD, Some(Box::new(pilot)));
    let setup_errors = [&app.vision().calib_error, &app.vision().colors_error]
        .into_iter()
        .flatten()
        .map(ToString::to_string);
    for e in setup_errors.chain(pilot_warning).collect::<Vec<_>>() {
        app.log(app::LogLevel::Warn, e);
    }
    if let Some(w) = &world {
        if let Ok(w) = w.lock() {
            app.update(Msg::Sim(Box::new(w.snapshot())));
            app.set_next_seed(w.layout().seed.map_or(1, |s| s + 1));
        }
    }
    let rev = app.vision().revision;
    let rt = Runtime::new(control, world, link, referee, rev);
    let runtime = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()?;
    runtime.block_on(event_loop(app, rt, cam, opts.graphics))
}

/// Keeps the camera and the preview worker busy only with what the screen shows: frames
/// while a camera screen is open, and a new job when the frame or the spec changed.
#[derive(Debug, Default)]
struct PreviewSync {
    spec: Option<PreviewSpec>,
    frame_seq: u64,
}

impl PreviewSync {
    fn sync(&mut self, app: &App, cam: &CameraHandle, worker: &PreviewWorker) {
        let want = app.wants_camera();
        cam.want
            .send_if_modified(|w| std::mem::replace(w, want) != want);
        let spec = app.preview_spec();
        let frame = app
            .feeds()
            .camera
            .as_ref()
            .and_then(|c| Some((c.frame.clone()?, c.seq)));
        let (Some(spec), Some((frame, seq))) = (spec, frame) else {
            self.spec = None;
            return;
        };
        if self.spec.as_ref() == Some(&spec) && self.frame_seq == seq {
            return;
        }
        self.frame_seq = seq;
        self.spec = Some(spec.clone());
        let _ = worker.jobs.send(Some(Job {
            frame,
            frame_seq: seq,
            spec: Arc::new(spec),
        }));
    }
}

async fn event_loop(
    mut app: App,
    mut rt: Runtime,
    mut cam: CameraHandle,
    graphics: GraphicsChoice,
) -> Result<(), ConsoleError> {
    let mut terminal = ratatui::try_init()?;
    let _guard = TerminalGuard;
    // The terminal answers the graphics query on standard input: ask before the event stream
    // starts reading it.
    let g = Graphics::detect(graphics);
    app.log(app::LogLevel::Info, format!("camera pictures: {}", g.how));
    app = app.with_graphics(g.clone());
    capture_mouse()?;
    let mut worker = preview::spawn_worker(g).map_err(ConsoleError::Thread)?;
    let size = terminal.size()?;
    app.update(Msg::Resize(size.width, size.height));
    let feed = cam.feed.borrow_and_update().clone();
    app.update(Msg::Camera(Box::new(feed)));
    let mut events = EventStream::new();
    let mut render = tokio::time::interval(RENDER_PERIOD);
    render.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Skip);
    let mut sync = PreviewSync::default();
    let mut dirty = true;
    loop {
        let msg = tokio::select! {
            ev = events.next() => match ev {
                Some(Ok(Event::Key(k))) => Some(Msg::Key(k)),
                Some(Ok(Event::Mouse(m))) => Some(Msg::Mouse(m)),
                Some(Ok(Event::Resize(w, h))) => Some(Msg::Resize(w, h)),
                Some(Ok(_)) => None,
                Some(Err(e)) => return Err(e.into()),
                None => Some(Msg::Interrupt),
            },
            changed = rt.control.telemetry.changed() => match changed {
                Ok(()) => Some(Msg::Telemetry(Box::new(rt.control.telemetry.borrow_and_update().clone()))),
                Err(_) => Some(Msg::Interrupt),
            },
            Some(e) = rt.control.events.recv() => Some(Msg::Arm(e)),
            Ok(()) = cam.feed.changed() => Some(Msg::Camera(Box::new(cam.feed.borrow_and_update().clone()))),
            Some(set) = worker.sets.recv() => Some(Msg::Preview(set)),
            _ = tokio::signal::ctrl_c() => Some(Msg::Interrupt),
            _ = render.tick() => {
                // The map follows the world: a snapshot under a short lock, drawn after.
                let snap = rt.world.as_ref().and_then(|w| w.lock().ok().map(|w| w.snapshot()));
                if let Some(s) = snap {
                    app.update(Msg::Sim(Box::new(s)));
                    dirty = true;
                }
                // Tasks and replays report from the control loop.
                if rt.poll(&mut app) {
                    dirty = true;
                    sync.sync(&app, &cam, &worker);
                }
                if dirty {
                    // One synchronized update: terminals that know it (tmux included) show
                    // the whole new screen at once, so pictures do not tear.
                    let _ = crossterm::execute!(
                        std::io::stdout(),
                        crossterm::terminal::BeginSynchronizedUpdate
                    );
                    terminal.draw(|f| view::draw(f, &app))?;
                    let _ = crossterm::execute!(
                        std::io::stdout(),
                        crossterm::terminal::EndSynchronizedUpdate
                    );
                    dirty = false;
                }
                None
            }
        };
        if let Some(msg) = msg {
            dirty = true;
            let effects = app.update(msg);
            rt.carry_out(&mut app, effects);
            sync.sync(&app, &cam, &worker);
        }
        if app.quitting() {
            break;
        }
    }
    // The arm stops before the terminal is handed back.
    rt.control.shutdown();
    Ok(())
}
