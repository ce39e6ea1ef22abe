//! Read access to the console's state, for drawing, the runtime and tests: the shared state
//! and each screen's, never a way to change them (only messages do that).

use super::App;
use crate::tui::calib::CalibrateScreen;
use crate::tui::dashboard::DashboardScreen;
use crate::tui::event_log::EventLog;
use crate::tui::feeds::Feeds;
use crate::tui::hsv_tune::HsvScreen;
use crate::tui::log_screen::LogScreen;
use crate::tui::msg::{LogLevel, LogLine};
use crate::tui::screen::Screen;
use crate::tui::sim_board::SimBoard;
use crate::tui::tasks::TasksScreen;
use crate::tui::teach::TeachScreen;
use crate::tui::theme::Theme;
use crate::tui::vision_screen::VisionScreen;
use crate::tui::vision_setup::VisionSetup;
use crate::vision::hsv::HsvRange;

impl App {
    /// Styles.
    pub fn theme(&self) -> &Theme {
        &self.theme
    }

    /// Where the arm is driven from ("simulator", a port).
    pub fn source(&self) -> &str {
        &self.source
    }

    /// Telemetry, the simulator, the camera and its previews, the terminal.
    pub fn feeds(&self) -> &Feeds {
        &self.feeds
    }

    /// Calibration, thresholds, and where they are saved.
    pub fn vision(&self) -> &VisionSetup {
        &self.vision
    }

    /// The event log.
    pub fn log_lines(&self) -> &EventLog {
        &self.log
    }

    /// The lines the log screen shows, oldest first.
    pub fn shown_log(&self) -> Vec<&LogLine> {
        self.log_screen.shown(&self.log)
    }

    /// The one-line message under the jog panel (the last refusal or hint about the arm).
    pub fn message(&self) -> Option<&(LogLevel, String)> {
        self.message.as_ref()
    }

    /// Whether the help overlay is shown.
    pub fn help_shown(&self) -> bool {
        self.help
    }

    /// Whether the operator asked to quit.
    pub fn quitting(&self) -> bool {
        self.quitting
    }

    /// The screen shown.
    pub fn screen(&self) -> Screen {
        self.screen
    }

    /// The simulated board's layouts: the next seed, whether the board is fresh.
    pub fn sim_board(&self) -> &SimBoard {
        &self.board
    }

    /// The dashboard: what the jog keys move, and by how much.
    pub fn dashboard(&self) -> &DashboardScreen {
        &self.dashboard
    }

    /// The teach screen.
    pub fn teach(&self) -> &TeachScreen {
        &self.teach
    }

    /// The calibration wizard.
    pub fn calibrate(&self) -> &CalibrateScreen {
        &self.calib
    }

    /// The vision screen.
    pub fn vision_screen(&self) -> &VisionScreen {
        &self.vision_screen
    }

    /// The HSV screen.
    pub fn hsv(&self) -> &HsvScreen {
        &self.hsv
    }

    /// The tasks screen.
    pub fn tasks(&self) -> &TasksScreen {
        &self.tasks
    }

    /// The log screen.
    pub fn log_screen(&self) -> &LogScreen {
        &self.log_screen
    }

    /// How many blocks the latest detection found.
    pub fn detection_count(&self) -> usize {
        self.feeds.detection_count()
    }

    /// The range the HSV screen tunes, in the thresholds in use.
    pub fn hsv_range(&self) -> Option<&HsvRange> {
        self.hsv.range_in(&self.vision)
    }

    /// The HSV value under the HSV screen's crosshair in the latest frame.
    pub fn hsv_under_crosshair(&self) -> Option<[u8; 3]> {
        self.hsv.under_crosshair(&self.feeds)
    }
}
