//! The simulator's board seen from above, in braille dots: every block where it truly is
//! (filled in its colour, with its colour letter; a digit beside it when stacked), the target
//! holes, the arm's reach from the base to the tool tip. The title says it is simulator truth:
//! the arm's software never sees this, only the camera and the servos.
//!
//! Block colours are the blocks' physical colours, the same in every theme (a red block is
//! red); everything else is styled by the theme.

use super::DrawCtx;
use crate::sim::{BlockColour, SimSnapshot};
use ratatui::Frame;
use ratatui::layout::Rect;
use ratatui::style::{Color, Style};
use ratatui::symbols::Marker;
use ratatui::text::{Line as TextLine, Span};
use ratatui::widgets::canvas::{Canvas, Circle, Line, Points, Rectangle};
use ratatui::widgets::{Block, Borders};

/// Terminal colour of a block.
fn block_colour(c: BlockColour) -> Color {
    match c {
        BlockColour::Black => Color::DarkGray,
        BlockColour::Red => Color::Red,
        BlockColour::Orange => Color::Rgb(255, 140, 0),
        BlockColour::Yellow => Color::Yellow,
        BlockColour::Green => Color::Green,
        BlockColour::Blue => Color::Blue,
        BlockColour::Violet => Color::Magenta,
        BlockColour::Pink => Color::LightMagenta,
    }
}

fn fg(s: Style, fallback: Color) -> Color {
    s.fg.unwrap_or(fallback)
}

/// Points filling a block's footprint, every 4 mm.
fn footprint_points(snap: &SimSnapshot, i: usize) -> Vec<(f64, f64)> {
    let b = &snap.blocks[i];
    let c = b.centre();
    let yaw = b.yaw_rad();
    let (s, k) = yaw.sin_cos();
    let h = snap.block_mm / 2.0;
    let mut pts = Vec::new();
    let mut a = -h;
    while a <= h {
        let mut d = -h;
        while d <= h {
            pts.push((c.x + a * k - d * s, c.y + a * s + d * k));
            d += 4.0;
        }
        a += 4.0;
    }
    pts
}

/// The title line: task, seed, collisions.
fn title(dc: &DrawCtx<'_>, snap: &SimSnapshot) -> TextLine<'static> {
    let th = &dc.theme;
    let task = match (snap.task, snap.seed) {
        (Some(t), Some(s)) => format!("{t} #{s}"),
        (Some(t), None) => t.to_string(),
        _ => "custom layout".into(),
    };
    let mut spans = vec![
        Span::styled(" Board ", th.title()),
        Span::styled("(simulator truth) ", th.warn()),
        Span::styled(format!("{task} "), th.text()),
    ];
    let hits = snap.collisions.total();
    if hits > 0 {
        spans.push(Span::styled(format!("collisions {hits} "), th.bad()));
    }
    TextLine::from(spans)
}

/// Draws the map into `area`.
pub fn draw(frame: &mut Frame<'_>, area: Rect, dc: &DrawCtx<'_>, snap: &SimSnapshot) {
    let th = &dc.theme;
    let (hw, hd) = (snap.board_width_mm / 2.0, snap.board_depth_mm / 2.0);
    let board = fg(th.border(true), Color::Gray);
    let dim = fg(th.dim(), Color::DarkGray);
    let accent = fg(th.accent(), Color::LightMagenta);
    // Bottom-up, so the top of each stack is drawn last and shows.
    let mut order: Vec<usize> = (0..snap.blocks.len()).collect();
    order.sort_by(|&a, &b| {
        snap.blocks[a]
            .centre()
            .z
            .total_cmp(&snap.blocks[b].centre().z)
    });
    let canvas = Canvas::default()
        .block(
            Block::default()
                .borders(Borders::ALL)
                .border_style(th.border(false))
                .title(title(dc, snap))
                // The simulator's keys, here too: the status line may be too narrow for them.
                .title_bottom(TextLine::from(vec![
                    Span::styled(" 1-5", th.key()),
                    Span::styled(" task ", th.dim()),
                    Span::styled("6", th.key()),
                    Span::styled(" holes ", th.dim()),
                    Span::styled("R", th.key()),
                    Span::styled(" reset ", th.dim()),
                ])),
        )
        .marker(Marker::Braille)
        .x_bounds([-hw - 10.0, hw + 10.0])
        .y_bounds([-hd - 10.0, hd + 10.0])
        .paint(move |ctx| {
            ctx.draw(&Rectangle {
                x: -hw,
                y: -hd,
                width: 2.0 * hw,
                height: 2.0 * hd,
                color: board,
            });
            for h in &snap.holes {
                ctx.draw(&Circle {
                    x: h.x_mm,
                    y: h.y_mm,
                    radius: h.diameter_mm / 2.0,
                    color: accent,
                });
            }
            // The arm from its base to the tip, and the tip.
            let [tx, ty, _] = snap.tip_mm;
            ctx.draw(&Line::new(0.0, 0.0, tx, ty, dim));
            for &i in &order {
                let pts = footprint_points(snap, i);
                ctx.draw(&Points {
                    coords: &pts,
                    color: block_colour(snap.blocks[i].colour),
                });
            }
            ctx.layer();
            ctx.print(tx, ty, Span::styled("+", th.accent()));
            for &i in &order {
                let b = &snap.blocks[i];
                let c = b.centre();
                let height = snap
                    .blocks
                    .iter()
                    .filter(|o| {
                        let p = o.centre();
                        (p.x - c.x).hypot(p.y - c.y) < snap.block_mm / 2.0
                    })
                    .count();
                let mut label = b.colour.letter().to_string();
                if Some(i) == snap.held {
                    label = label.to_uppercase();
                } else if height > 1 {
                    label.push_str(&height.to_string());
                }
                ctx.print(c.x, c.y, Span::styled(label, th.header()));
            }
        });
    frame.render_widget(canvas, area);
}
