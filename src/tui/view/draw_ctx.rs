//! What every screen's view draws with besides the screen's own state: the theme, the feeds,
//! the perception settings, the log and the one-line message, and the keys in force.

use crate::tui::app::App;
use crate::tui::event_log::EventLog;
use crate::tui::feeds::Feeds;
use crate::tui::keys::Binding;
use crate::tui::msg::LogLevel;
use crate::tui::screen::Screen;
use crate::tui::theme::Theme;
use crate::tui::vision_setup::VisionSetup;
use ratatui::text::Span;
use ratatui::widgets::{Block, Borders};

/// The console around the screen being drawn.
#[derive(Debug, Clone)]
pub struct DrawCtx<'a> {
    /// Styles.
    pub theme: &'a Theme,
    /// Telemetry, the simulator, the camera and its previews, the terminal.
    pub feeds: &'a Feeds,
    /// Calibration and thresholds.
    pub vision: &'a VisionSetup,
    /// The event log.
    pub log: &'a EventLog,
    /// The one-line message under the jog panel.
    pub message: Option<&'a (LogLevel, String)>,
    /// Where the arm is driven from.
    pub source: &'a str,
    /// The screen shown.
    pub screen: Screen,
    /// The screen's own key tables, in status-line order.
    pub keys: Vec<&'static [Binding]>,
}

impl<'a> DrawCtx<'a> {
    /// The console around `app`'s screen.
    pub fn of(app: &'a App) -> Self {
        DrawCtx {
            theme: app.theme(),
            feeds: app.feeds(),
            vision: app.vision(),
            log: app.log_lines(),
            message: app.message(),
            source: app.source(),
            screen: app.screen(),
            keys: app.screen_tables(),
        }
    }

    /// A bordered panel with a title, its border lit when focused.
    pub fn panel(&self, title: String, focused: bool) -> Block<'static> {
        Block::default()
            .borders(Borders::ALL)
            .border_style(self.theme.border(focused))
            .title(Span::styled(title, self.theme.title()))
    }
}
