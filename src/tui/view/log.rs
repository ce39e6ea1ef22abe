//! The log screen: every log line kept, with its time and level, scrollable, filtered by
//! level.

use super::DrawCtx;
use super::status;
use crate::tui::layout;
use crate::tui::log_screen::LogScreen;
use crate::tui::msg::LogLevel;
use ratatui::Frame;
use ratatui::layout::{Constraint, Rect};
use ratatui::text::Span;
use ratatui::widgets::{Block, Borders, Cell, Row, Table};

/// Draws the screen.
pub fn draw(frame: &mut Frame<'_>, area: Rect, v: &LogScreen, dc: &DrawCtx<'_>) {
    let th = &dc.theme;
    let c = layout::chrome(area);
    status::title_bar(frame, c.title, dc, "log");
    let lines = v.shown(dc.log);
    let rows_fit = c.body.height.saturating_sub(3) as usize;
    let end = lines.len().saturating_sub(v.back);
    let start = end.saturating_sub(rows_fit);
    let rows: Vec<Row> = lines[start..end]
        .iter()
        .map(|l| {
            Row::new(vec![
                Cell::from(format!("{:>8.1}", l.time_s)),
                Cell::from(l.level.name()),
                Cell::from(l.text.as_str()),
            ])
            .style(th.log(l.level))
        })
        .collect();
    let levels = match v.min_level {
        LogLevel::Info => "all levels",
        LogLevel::Warn => "warnings and errors",
        LogLevel::Error => "errors only",
    };
    let place = if v.back == 0 {
        "following".to_string()
    } else {
        format!("{} lines back", v.back)
    };
    let title = format!(
        " Log \u{2502} {levels} \u{2502} {} of {} lines \u{2502} {place} ",
        lines.len(),
        dc.log.len()
    );
    let table = Table::new(
        rows,
        [
            Constraint::Length(8),
            Constraint::Length(5),
            Constraint::Min(10),
        ],
    )
    .header(Row::new(vec!["  time s", "level", "what"]).style(th.header()))
    .column_spacing(1)
    .block(
        Block::default()
            .borders(Borders::ALL)
            .border_style(th.border(true))
            .title(Span::styled(title, th.title())),
    );
    frame.render_widget(table, c.body);
    status::key_line(frame, c.keys, dc);
}
