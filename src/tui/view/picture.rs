//! Drawing a camera picture into its cells, with what to say when there is none yet, and the
//! characters text modes draw over a picture (crosshair, taken points, block letters).

use super::DrawCtx;
use crate::tui::preview::{PaneId, Picture};
use ratatui::Frame;
use ratatui::layout::Rect;
use ratatui::style::Style;
use ratatui::text::Line;
use ratatui::widgets::{Paragraph, Wrap};
use ratatui_image::Image;

/// Why there is no picture, in words.
pub fn no_picture_reason(dc: &DrawCtx<'_>) -> String {
    match &dc.feeds.camera {
        None => "waiting for the camera\u{2026}".to_string(),
        Some(c) => match (&c.error, &c.frame) {
            (Some(e), _) => format!("no camera picture: {e}"),
            (None, None) => format!("waiting for the first frame from {}\u{2026}", c.source),
            (None, Some(_)) => "preparing the picture\u{2026}".to_string(),
        },
    }
}

/// Draws pane `id`'s picture if the latest set has one for exactly these cells; otherwise
/// says why there is none.
pub fn draw(frame: &mut Frame<'_>, dc: &DrawCtx<'_>, id: PaneId, cells: Rect) {
    if cells.width == 0 || cells.height == 0 {
        return;
    }
    // A camera in trouble: its last picture would look live, so say what is wrong instead.
    let failed = dc.feeds.camera.as_ref().is_some_and(|c| c.error.is_some());
    let pic = dc
        .feeds
        .preview
        .as_ref()
        .and_then(|s| s.pane(id, cells))
        .filter(|_| !failed);
    match pic.map(|p| &p.picture) {
        Some(Picture::Graphic(proto)) => frame.render_widget(Image::new(proto), cells),
        Some(Picture::Text(lines)) => {
            let lines: Vec<Line> = lines.iter().map(|l| Line::raw(l.as_str())).collect();
            frame.render_widget(Paragraph::new(lines).style(dc.theme.text()), cells);
        }
        None => {
            let reason = no_picture_reason(dc);
            frame.render_widget(
                Paragraph::new(reason)
                    .style(dc.theme.warn())
                    .wrap(Wrap { trim: true }),
                cells,
            );
        }
    }
}

/// Whether text overlays are drawn (half blocks and ASCII; pixel protocols have their marks
/// drawn into the picture).
pub fn overlays(dc: &DrawCtx<'_>) -> bool {
    dc.feeds.graphics.mode.is_text()
}

/// Puts `ch` in cell (x, y) with `style`'s colours, over whatever is there: in half-block
/// mode the cell keeps its picture background unless `style` sets one.
pub fn overlay(frame: &mut Frame<'_>, x: u16, y: u16, ch: &str, style: Style) {
    let buf = frame.buffer_mut();
    if let Some(cell) = buf.cell_mut((x, y)) {
        cell.set_symbol(ch);
        if let Some(fg) = style.fg {
            cell.set_fg(fg);
        }
        if let Some(bg) = style.bg {
            cell.set_bg(bg);
        }
        cell.modifier |= style.add_modifier;
    }
}
