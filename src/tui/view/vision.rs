//! The vision screen: the live frame with each detected block outlined in the colour it was
//! detected as (paper Fig. 3), and the table of blocks with their world positions.

use super::DrawCtx;
use super::{picture, status};
use crate::tui::layout;
use crate::tui::preview::{Detected, PaneId, PreviewError};
use crate::tui::vision_screen::VisionScreen;
use crate::vision::FoundBy;
use ratatui::Frame;
use ratatui::layout::{Constraint, Rect};
use ratatui::text::{Line, Span};
use ratatui::widgets::{Cell, Paragraph, Row, Table, Wrap};

/// Draws the screen.
pub fn draw(frame: &mut Frame<'_>, area: Rect, v: &VisionScreen, dc: &DrawCtx<'_>) {
    let c = layout::chrome(area);
    status::title_bar(frame, c.title, dc, "vision");
    let size = dc.feeds.frame_size();
    let l = layout::vision(c.body, dc.feeds.picture_px(), dc.feeds.graphics.cell_px());
    let cam = dc
        .feeds
        .camera
        .as_ref()
        .map(|c| format!(" {} {:.1} fps ", c.source, c.fps))
        .unwrap_or_default();
    let paused = if v.paused { " PAUSED \u{2502}" } else { "" };
    let title = format!(
        " Camera{paused} preview {:.1}/s ",
        dc.feeds.preview.as_ref().map_or(0.0, |p| p.rate_hz)
    );
    frame.render_widget(
        dc.panel(title, false)
            .title_bottom(Span::styled(cam, dc.theme.dim())),
        l.picture_block,
    );
    picture::draw(frame, dc, PaneId::Main, l.picture);
    let detected = dc.feeds.preview.as_ref().and_then(|p| p.detected.clone());
    let shown = dc
        .feeds
        .preview
        .as_ref()
        .is_some_and(|s| s.pane(PaneId::Main, l.picture).is_some());
    if let (true, true, Some(Ok(d))) = (picture::overlays(dc), shown, &detected) {
        for (i, b) in d.blocks.iter().enumerate() {
            if let Some((x, y)) = layout::px_to_cell(l.picture, b.pixel, size) {
                let style = if i == v.selected {
                    dc.theme.selected()
                } else {
                    dc.theme.header()
                };
                let letter = b.color.name()[..1].to_string();
                let letter = if b.color == crate::vision::BlockColour::Black {
                    "k".to_string()
                } else {
                    letter
                };
                picture::overlay(frame, x, y, &letter, style);
            }
        }
    }
    draw_table(frame, l.table, v, dc, detected.as_ref());
    status::key_line(frame, c.keys, dc);
}

fn draw_table(
    frame: &mut Frame<'_>,
    area: Rect,
    v: &VisionScreen,
    dc: &DrawCtx<'_>,
    detected: Option<&Result<Detected, PreviewError>>,
) {
    let th = &dc.theme;
    let wide = area.width >= 60;
    let (title, rows, why) = match detected {
        Some(Ok(d)) => (
            format!(
                " {} blocks \u{2502} detection {:.1} ms ",
                d.blocks.len(),
                d.ms
            ),
            d.blocks
                .iter()
                .enumerate()
                .map(|(i, b)| {
                    let style = if i == v.selected {
                        th.selected()
                    } else {
                        th.value()
                    };
                    let [x, y, z] = b.world_mm;
                    let mut cells = vec![
                        Cell::from(format!("{:>2}", i + 1)),
                        Cell::from(b.color.name()),
                        Cell::from(format!("{}", b.level)),
                        Cell::from(format!("{x:>6.0}")),
                        Cell::from(format!("{y:>6.0}")),
                        Cell::from(format!("{z:>4.0}")),
                        Cell::from(format!("{:>4.0}", b.yaw_rad.to_degrees())),
                        Cell::from(format!("{:.2}", b.confidence)),
                    ];
                    if wide {
                        cells.push(Cell::from(match b.found_by {
                            FoundBy::DepthAndColor => "depth+colour",
                            FoundBy::Depth => "depth",
                            FoundBy::Color => "colour",
                        }));
                    }
                    Row::new(cells).style(style)
                })
                .collect::<Vec<_>>(),
            None,
        ),
        Some(Err(e)) => (" Blocks ".to_string(), Vec::new(), Some(e.to_string())),
        None => {
            let why = match (&dc.vision.calib_error, &dc.vision.colors_error) {
                (Some(e), _) | (None, Some(e)) => e.to_string(),
                (None, None) => picture::no_picture_reason(dc),
            };
            (" Blocks ".to_string(), Vec::new(), Some(why))
        }
    };
    let block = dc.panel(title, false);
    if let Some(why) = why {
        frame.render_widget(
            Paragraph::new(Line::styled(format!(" {why}"), th.warn()))
                .wrap(Wrap { trim: true })
                .block(block),
            area,
        );
        return;
    }
    let mut header = vec!["#", "colour", "lv", "x mm", "y mm", "z", "yaw", "conf"];
    let mut widths = vec![
        Constraint::Length(2),
        Constraint::Length(6),
        Constraint::Length(2),
        Constraint::Length(6),
        Constraint::Length(6),
        Constraint::Length(4),
        Constraint::Length(4),
        Constraint::Length(4),
    ];
    if wide {
        header.push("found by");
        widths.push(Constraint::Min(6));
    }
    frame.render_widget(
        Table::new(rows, widths)
            .header(Row::new(header).style(th.header()))
            .column_spacing(1)
            .block(block),
        area,
    );
}
