//! The tab line, the title bar and the key-help status line shared by every screen.

use super::DrawCtx;
use crate::tui::keymap;
use crate::tui::keys::Binding;
use crate::tui::screen::Screen;
use ratatui::Frame;
use ratatui::layout::{Alignment, Rect};
use ratatui::text::{Line, Span};
use ratatui::widgets::Paragraph;

/// The top line: every screen with its key, the one shown highlighted; an E-stop warning on
/// screens other than the dashboard (which has its banner).
pub fn tabs(frame: &mut Frame<'_>, area: Rect, dc: &DrawCtx<'_>) {
    let th = &dc.theme;
    let mut spans = Vec::new();
    for s in Screen::ALL {
        let style = if s == dc.screen {
            th.selected()
        } else {
            th.status()
        };
        spans.push(Span::styled(format!(" F{} ", s.function_key()), th.key()));
        spans.push(Span::styled(format!("{} ", s.title()), style));
    }
    let tabs_w: usize = spans.iter().map(|s| s.content.chars().count()).sum();
    frame.render_widget(Paragraph::new(Line::from(spans)).style(th.status()), area);
    let estop = dc
        .feeds
        .telemetry
        .as_ref()
        .is_some_and(|t| t.estop.is_some());
    if estop && dc.screen != Screen::Dashboard {
        // The long banner where it leaves the tabs readable, a short one otherwise.
        let long = " E-STOP ENGAGED (c on the dashboard clears it) ";
        let banner = if tabs_w + long.chars().count() <= area.width as usize {
            long
        } else {
            " E-STOP ENGAGED (c on F1 clears it) "
        };
        frame.render_widget(
            Paragraph::new(Span::styled(banner, th.estop_banner())).alignment(Alignment::Right),
            area,
        );
    }
}

/// The top line: program, arm source, control rate, torque, speed, time.
pub fn title_bar(frame: &mut Frame<'_>, area: Rect, dc: &DrawCtx<'_>, screen: &str) {
    let th = &dc.theme;
    let mut spans = vec![
        Span::styled(" armlab ", th.title()),
        Span::styled(format!("\u{2502} {screen} "), th.text()),
        Span::styled(format!("\u{2502} {} ", dc.source), th.text()),
    ];
    match &dc.feeds.telemetry {
        Some(t) => {
            spans.push(Span::styled(
                format!("\u{2502} control {:.0} Hz ", t.control_hz),
                th.text(),
            ));
            spans.push(Span::styled("\u{2502} torque ", th.text()));
            spans.push(if t.torque_on {
                Span::styled("ON ", th.good())
            } else {
                Span::styled("OFF ", th.warn())
            });
            spans.push(Span::styled(
                format!("\u{2502} speed {:.0} % ", t.speed_scale * 100.0),
                th.text(),
            ));
            if t.following {
                spans.push(Span::styled("\u{2502} moving ", th.accent()));
            }
            if let Some(e) = &t.link_error {
                spans.push(Span::styled(format!("\u{2502} LINK: {e} "), th.bad()));
            }
            spans.push(Span::styled(
                format!("\u{2502} t {:.1} s", t.time_s),
                th.dim(),
            ));
        }
        None => spans.push(Span::styled(
            "\u{2502} waiting for the arm\u{2026}",
            th.warn(),
        )),
    }
    frame.render_widget(Paragraph::new(Line::from(spans)).style(th.status()), area);
}

/// Every key row the screen shown offers: its own, then the shared ones.
pub fn bindings(dc: &DrawCtx<'_>) -> Vec<&'static Binding> {
    dc.keys
        .iter()
        .copied()
        .chain(std::iter::once(keymap::GLOBAL))
        .flat_map(|t| t.iter())
        .collect()
}

/// The bottom line: the keys of the current screen, then the shared ones.
pub fn key_line(frame: &mut Frame<'_>, area: Rect, dc: &DrawCtx<'_>) {
    let th = &dc.theme;
    let own: Vec<&Binding> = dc
        .keys
        .iter()
        .copied()
        .flat_map(|t| t.iter())
        .filter(|b| b.in_status)
        .collect();
    let shared: Vec<&Binding> = keymap::GLOBAL.iter().filter(|b| b.in_status).collect();
    let keep = shared.len();
    let mut shown: Vec<&Binding> = own.into_iter().chain(shared).collect();
    let width = |bs: &[&Binding]| -> usize {
        bs.iter()
            .map(|b| b.keys.chars().count() + b.what.chars().count() + 3)
            .sum()
    };
    // On a narrow terminal drop the screen's last keys first; the shared ones (screens,
    // E-stop, help, quit) always stay, and the help lists everything.
    while width(&shown) > area.width as usize && shown.len() > keep {
        shown.remove(shown.len() - keep - 1);
    }
    let mut spans = Vec::new();
    for b in shown {
        spans.push(Span::styled(format!(" {}", b.keys), th.key()));
        spans.push(Span::styled(format!(" {} ", b.what), th.status()));
    }
    frame.render_widget(Paragraph::new(Line::from(spans)).style(th.status()), area);
}
