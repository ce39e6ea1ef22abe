//! What flows into the app ([`Msg`], [`Saved`]) and out of it ([`Effect`], [`SimRequest`]),
//! and the log's lines. Re-exported from [`super::app`].

use super::camera::CameraFeed;
use super::preview::PreviewSet;
use super::saved_paths::ListPathsError;
use crate::arm::{ArmCommand, ArmEvent, ArmTelemetry};
use crate::autonomy::pilot::{PilotEvent, PilotRequest};
use crate::autonomy::teach::{PathSample, TaughtPath};
use crate::config::ConfigError;
use crate::sim::{Layout, RunFacts, RunReport, SimSnapshot};
use crate::vision::{CameraCalibration, ColorsConfig};
use crossterm::event::{KeyEvent, MouseEvent};
use std::path::PathBuf;
use std::sync::Arc;

/// Why a file the console read or wrote could not be (shared, so a message that carries it
/// can be cloned).
pub type FileError = Arc<ConfigError>;

/// Something that happened, for the update logic.
#[derive(Debug, Clone)]
pub enum Msg {
    /// A key press.
    Key(KeyEvent),
    /// A mouse event.
    Mouse(MouseEvent),
    /// The terminal's size, columns and rows.
    Resize(u16, u16),
    /// New telemetry from the control loop.
    Telemetry(Box<ArmTelemetry>),
    /// An event from the control loop.
    Arm(ArmEvent),
    /// Ctrl-C or a termination signal from outside.
    Interrupt,
    /// A fresh look at the simulated world (simulator mode only).
    Sim(Box<SimSnapshot>),
    /// The camera's latest frame and state.
    Camera(Box<CameraFeed>),
    /// Pictures and analysis of a frame from the preview worker.
    Preview(Arc<PreviewSet>),
    /// A file was written, or could not be.
    Saved(Saved),
    /// News from the pilot (tasks and replays in the control loop).
    Pilot(PilotEvent),
    /// The referee's report on the run that just ended (simulator only).
    Report(Box<RunReport>),
    /// The names of the saved paths (file names without `.toml`), or why they cannot be
    /// listed.
    PathNames(Result<Vec<String>, ListPathsError>),
    /// A taught path was read, or could not be.
    PathLoaded {
        /// The file.
        file: PathBuf,
        /// The path, or why not.
        result: Result<Box<TaughtPath>, FileError>,
    },
}

/// The result of a save the app asked for.
#[derive(Debug, Clone)]
pub enum Saved {
    /// `camera.toml`.
    Camera {
        /// Where.
        path: PathBuf,
        /// The calibration written, or why not.
        result: Result<Box<CameraCalibration>, FileError>,
    },
    /// `colors.toml`.
    Colors {
        /// Where.
        path: PathBuf,
        /// The thresholds written, or why not.
        result: Result<Arc<ColorsConfig>, FileError>,
    },
    /// A taught path.
    Path {
        /// Where.
        file: PathBuf,
        /// The path written, or why not.
        result: Result<Box<TaughtPath>, FileError>,
    },
    /// The executed path of a replay, as CSV.
    ReplayCsv {
        /// Where.
        file: PathBuf,
        /// Rows written, or why not.
        result: Result<usize, FileError>,
    },
}

/// What the console asks of the simulated world.
#[derive(Debug, Clone, PartialEq)]
pub enum SimRequest {
    /// Put this layout on the board.
    Load(Box<Layout>),
    /// Put the current layout back as it started.
    Reset,
}

/// What the runtime must do after an update.
#[derive(Debug, Clone, PartialEq)]
pub enum Effect {
    /// Queue a command for the control loop.
    Command(ArmCommand),
    /// Raise the E-stop now (bypasses the queue).
    Estop(String),
    /// Change the simulated world.
    Sim(SimRequest),
    /// Write `camera.toml` (atomically) and report with [`Saved::Camera`].
    SaveCamera {
        /// Where.
        path: PathBuf,
        /// What.
        calib: Box<CameraCalibration>,
    },
    /// Write `colors.toml` (atomically, keeping its comments) and report with
    /// [`Saved::Colors`].
    SaveColors {
        /// Where.
        path: PathBuf,
        /// What.
        colors: Arc<ColorsConfig>,
    },
    /// Ask the pilot (tasks and replays in the control loop) for something.
    Pilot(PilotRequest),
    /// Simulator: judge the world once the blocks are at rest, and answer with
    /// [`Msg::Report`].
    JudgeRun(Box<RunFacts>),
    /// List the saved paths in `dir`; answer with [`Msg::PathNames`].
    ListPaths {
        /// The paths directory.
        dir: PathBuf,
    },
    /// Write a taught path (atomically) and report with [`Saved::Path`].
    SavePath {
        /// Where.
        file: PathBuf,
        /// What.
        path: Box<TaughtPath>,
    },
    /// Read a taught path; answer with [`Msg::PathLoaded`].
    LoadPath {
        /// The file.
        file: PathBuf,
    },
    /// Write a replay's executed path as CSV (atomically) and report with
    /// [`Saved::ReplayCsv`].
    SaveReplayCsv {
        /// Where.
        file: PathBuf,
        /// The samples.
        samples: Arc<Vec<PathSample>>,
    },
    /// Stop the arm and leave.
    Quit,
}

/// Log severity.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum LogLevel {
    /// Routine.
    Info,
    /// Needs attention.
    Warn,
    /// Something failed.
    Error,
}

impl LogLevel {
    /// Name, as the log screen shows it.
    pub fn name(self) -> &'static str {
        match self {
            LogLevel::Info => "info",
            LogLevel::Warn => "warn",
            LogLevel::Error => "error",
        }
    }
}

/// One log line.
#[derive(Debug, Clone, PartialEq)]
pub struct LogLine {
    /// Clock time, seconds.
    pub time_s: f64,
    /// Severity.
    pub level: LogLevel,
    /// Text.
    pub text: String,
}
