//! Drawing. Each screen's view draws that screen's state with the console around it (a
//! [`DrawCtx`]: theme, feeds, perception settings, log, keys); nothing here changes state.

mod calibrate;
mod dashboard;
mod draw_ctx;
mod help;
mod hsv;
mod log;
mod path_chart;
mod picture;
mod sim_map;
mod status;
mod tasks;
mod teach;
mod vision;

pub use draw_ctx::DrawCtx;

use super::app::App;
use super::screen::Screen;
use ratatui::Frame;
use ratatui::layout::{Constraint, Layout};

/// Draws the whole console.
pub fn draw(frame: &mut Frame<'_>, app: &App) {
    let dc = DrawCtx::of(app);
    let area = frame.area();
    // The theme's own background first, under everything: its styles are chosen to contrast
    // with it, not with whatever the terminal's is.
    frame.render_widget(
        ratatui::widgets::Block::default().style(dc.theme.base()),
        area,
    );
    let [tabs, rest] = Layout::vertical([Constraint::Length(1), Constraint::Min(0)]).areas(area);
    status::tabs(frame, tabs, &dc);
    match app.screen() {
        Screen::Dashboard => dashboard::draw(frame, rest, app.dashboard(), &dc),
        Screen::Calibrate => calibrate::draw(frame, area, app.calibrate(), &dc),
        Screen::Vision => vision::draw(frame, area, app.vision_screen(), &dc),
        Screen::Hsv => hsv::draw(frame, area, app.hsv(), &dc),
        Screen::Log => log::draw(frame, area, app.log_screen(), &dc),
        Screen::Teach => teach::draw(frame, area, app.teach(), app.dashboard(), &dc),
        Screen::Tasks => tasks::draw(frame, area, app.tasks(), app.sim_board(), &dc),
    }
    if app.help_shown() {
        help::draw(frame, area, &dc);
    }
}
