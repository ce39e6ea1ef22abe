//! The HSV screen: the frame and the mask of the colour being tuned side by side, and a panel
//! with the colours, the six bounds, the HSV value under the crosshair (paper Fig. 2) and the
//! blob count.

use super::DrawCtx;
use super::{picture, status};
use crate::tui::hsv_tune::{BOUND_NAMES, BOUND_STEPS, HsvScreen, bound_value};
use crate::tui::layout;
use crate::tui::preview::PaneId;
use crate::vision::BlockColour;
use crate::vision::tune::range_contains;
use ratatui::Frame;
use ratatui::layout::Rect;
use ratatui::text::{Line, Span};
use ratatui::widgets::{Paragraph, Wrap};

/// Draws the screen.
pub fn draw(frame: &mut Frame<'_>, area: Rect, t: &HsvScreen, dc: &DrawCtx<'_>) {
    let c = layout::chrome(area);
    status::title_bar(frame, c.title, dc, "HSV tuning");
    let size = dc.feeds.frame_size();
    let l = layout::hsv(c.body, dc.feeds.picture_px(), dc.feeds.graphics.cell_px());
    let rate = dc.feeds.preview.as_ref().map_or(0.0, |p| p.rate_hz);
    frame.render_widget(
        dc.panel(format!(" Frame \u{2502} preview {rate:.1}/s "), false),
        l.frame_block,
    );
    let mask_title = match dc.feeds.preview.as_ref().and_then(|p| p.mask.as_ref()) {
        Some(Ok(m)) => format!(
            " {} mask \u{2502} {} blobs \u{2502} {}/{} px ",
            t.colour, m.blobs, m.kept_px, m.raw_px
        ),
        Some(Err(e)) => format!(" {} mask: {e} ", t.colour),
        None => format!(" {} mask ", t.colour),
    };
    frame.render_widget(dc.panel(mask_title, true), l.mask_block);
    picture::draw(frame, dc, PaneId::Main, l.frame);
    picture::draw(frame, dc, PaneId::Side, l.mask);
    if picture::overlays(dc) {
        for (id, cells) in [(PaneId::Main, l.frame), (PaneId::Side, l.mask)] {
            let shown = dc
                .feeds
                .preview
                .as_ref()
                .is_some_and(|s| s.pane(id, cells).is_some());
            if let (true, Some((x, y))) = (shown, layout::px_to_cell(cells, t.crosshair, size)) {
                picture::overlay(frame, x, y, "+", dc.theme.accent());
            }
        }
    }
    draw_panel(frame, l.panel, t, dc);
    status::key_line(frame, c.keys, dc);
}

fn draw_panel(frame: &mut Frame<'_>, area: Rect, t: &HsvScreen, dc: &DrawCtx<'_>) {
    let th = &dc.theme;
    let mut colours = vec![Span::styled(" colour ", th.text())];
    for c in BlockColour::ALL {
        let style = if c == t.colour {
            th.selected()
        } else {
            th.dim()
        };
        colours.push(Span::styled(c.name(), style));
        colours.push(Span::raw(" "));
    }
    let ranges = dc
        .vision
        .colors
        .as_ref()
        .map_or(0, |c| c.ranges(t.colour).len());
    if ranges > 1 {
        colours.push(Span::styled(
            format!("range {}/{ranges} (r)", t.range + 1),
            th.accent(),
        ));
    }
    let mut lines = vec![Line::from(colours)];
    match t.range_in(dc.vision) {
        Some(r) => {
            let mut spans = vec![Span::styled(" bounds ", th.text())];
            for (b, name) in BOUND_NAMES.iter().enumerate() {
                let style = if b == t.bound {
                    th.selected()
                } else {
                    th.value()
                };
                spans.push(Span::styled(
                    format!("{name} {:>3}", bound_value(r, b)),
                    style,
                ));
                spans.push(Span::raw(if b % 2 == 1 { "  " } else { " " }));
            }
            spans.push(Span::styled(
                format!("step {}", BOUND_STEPS[t.step_index]),
                th.dim(),
            ));
            lines.push(Line::from(spans));
            let under = t.under_crosshair(dc.feeds);
            lines.push(Line::from(match under {
                Some(hsv) => {
                    let inside = range_contains(r, hsv);
                    vec![
                        Span::styled(
                            format!(" at ({:.0}, {:.0}) ", t.crosshair[0], t.crosshair[1]),
                            th.text(),
                        ),
                        Span::styled(
                            format!("H {:>3}  S {:>3}  V {:>3}", hsv[0], hsv[1], hsv[2]),
                            th.accent(),
                        ),
                        Span::styled(
                            if inside {
                                format!("  inside {}", t.colour)
                            } else {
                                format!("  outside {}", t.colour)
                            },
                            if inside { th.good() } else { th.dim() },
                        ),
                    ]
                }
                None => vec![Span::styled(" no frame under the crosshair", th.warn())],
            }));
        }
        None => lines.push(Line::styled(
            format!(
                " {}",
                dc.vision
                    .colors_error
                    .as_ref()
                    .map_or_else(|| "no thresholds".into(), ToString::to_string)
            ),
            th.bad(),
        )),
    }
    if dc.vision.colors_unsaved() {
        lines.push(Line::styled(
            format!(
                " unsaved changes: Enter saves {}",
                dc.vision.colors_path().display()
            ),
            th.warn(),
        ));
    }
    if let Some((level, text)) = &t.note {
        lines.push(Line::styled(format!(" {text}"), th.log(*level)));
    }
    frame.render_widget(
        Paragraph::new(lines)
            .wrap(Wrap { trim: false })
            .block(dc.panel(
                " HSV thresholds (OpenCV: H 0-179, S and V 0-255) ".into(),
                true,
            )),
        area,
    );
}
