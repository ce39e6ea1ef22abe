//! The `?` overlay: every key of the screen, from the same table the key map uses.

use super::DrawCtx;
use crate::tui::screen::Screen;
use ratatui::Frame;
use ratatui::layout::{Constraint, Flex, Layout, Rect};
use ratatui::text::{Line, Span};
use ratatui::widgets::{Block, Borders, Clear, Paragraph};

/// Width of one column of keys when they are shown in two.
const COLUMN_W: usize = 48;

/// Draws the help overlay centred on `area`.
pub fn draw(frame: &mut Frame<'_>, area: Rect, dc: &DrawCtx<'_>) {
    let th = &dc.theme;
    let keys: Vec<(String, &str)> = super::status::bindings(dc)
        .into_iter()
        .map(|b| (format!(" {:>9} ", b.keys), b.what))
        .collect();
    let notes = notes(dc);
    // One column of keys when everything fits; two side by side when it would not (the
    // teach screen has many keys), on a terminal wide enough for them.
    let one_col_h = keys.len() + notes.len() + 4;
    let two_cols = one_col_h > area.height as usize && area.width >= 100;
    let mut lines: Vec<Line> = Vec::new();
    if two_cols {
        let half = keys.len().div_ceil(2);
        for i in 0..half {
            let (k, what) = &keys[i];
            let pad = COLUMN_W.saturating_sub(k.chars().count() + what.chars().count());
            let mut spans = vec![
                Span::styled(k.clone(), th.key()),
                Span::styled(format!("{what}{}", " ".repeat(pad)), th.text()),
            ];
            if let Some((k2, what2)) = keys.get(i + half) {
                spans.push(Span::styled(k2.clone(), th.key()));
                spans.push(Span::styled(*what2, th.text()));
            }
            lines.push(Line::from(spans));
        }
    } else {
        for (k, what) in &keys {
            lines.push(Line::from(vec![
                Span::styled(k.clone(), th.key()),
                Span::styled(*what, th.text()),
            ]));
        }
    }
    lines.push(Line::default());
    for note in notes {
        lines.push(Line::styled(format!(" {note}"), th.dim()));
    }
    lines.push(Line::styled(" Any key closes this help.", th.dim()));
    let height = (lines.len() as u16 + 2).min(area.height);
    let width: u16 = if two_cols {
        2 * COLUMN_W as u16 + 4
    } else {
        70
    };
    let [v] = Layout::vertical([Constraint::Length(height)])
        .flex(Flex::Center)
        .areas(area);
    let [popup] = Layout::horizontal([Constraint::Length(width.min(area.width))])
        .flex(Flex::Center)
        .areas(v);
    frame.render_widget(Clear, popup);
    frame.render_widget(
        ratatui::widgets::Block::default().style(dc.theme.base()),
        popup,
    );
    frame.render_widget(
        Paragraph::new(lines).block(
            Block::default()
                .borders(Borders::ALL)
                .border_style(th.border(true))
                .title(Span::styled(
                    format!(" Keys: {} ", dc.screen.title()),
                    th.title(),
                )),
        ),
        popup,
    );
}

/// What the screen's keys do beyond their names.
fn notes(dc: &DrawCtx<'_>) -> Vec<&'static str> {
    let mut n = match dc.screen {
        Screen::Dashboard => vec![
            "Space stops the arm at once; c releases it where it stands.",
            "q stops the arm, then leaves.",
            "Cartesian mode moves the tip through the IK at the current pitch;",
            "a step the arm cannot reach is refused with the reason.",
        ],
        Screen::Calibrate => vec![
            "Step 1: the four board points in the colour frame, Enter for each.",
            "Step 2: the same points, in the same order, in the depth frame.",
            "Step 3: their world coordinates (the board corners unless edited);",
            "a saves camera.toml, r picks again. Then the screen shows the world",
            "point under the crosshair. The loupe magnifies around the crosshair.",
        ],
        Screen::Vision => vec![
            "Each block is outlined in the colour it was detected as, so a wrong",
            "colour shows at a glance; the table gives its world position (mm).",
        ],
        Screen::Hsv => vec![
            "The mask shows white what the detector keeps after erosion and",
            "closing, grey what the cleaning removes. Enter saves colors.toml",
            "keeping its comments; the vision screen follows the tuning at once.",
        ],
        Screen::Log => vec!["l shows all, warnings and errors, or errors only."],
        Screen::Teach => vec![
            "Enter records the arm's joints and grip after the selected waypoint;",
            "e records them into it. On a real arm t turns torque off to move",
            "the arm by hand (on again before a replay); on the simulator, jog.",
            "s and l save and load calibration/paths/NAME.toml. p replays",
            "slowly or fast (v), once or looped (r); Esc stops. The executed",
            "path goes to NAME-executed-slow.csv (or -fast) beside the path.",
        ],
        Screen::Tasks => vec![
            "1-5 start a task at once; Esc aborts it, space is the E-stop.",
            "The tasks see only the camera's detections and the servos.",
        ],
    };
    if dc.screen == Screen::Tasks && dc.feeds.sim.is_some() {
        n.extend([
            "On the simulator a task runs on the board as laid out when that",
            "task's layout is on it and no run has used it (1-5 or R on the",
            "dashboard set one up); otherwise a new layout is laid out first.",
            "R puts the board back as it started. The report is the referee's.",
        ]);
    }
    if dc.screen == Screen::Dashboard && dc.feeds.sim.is_some() {
        n.extend([
            "1-5 lay out that task's blocks with a new seed, 6 the teach holes;",
            "R puts the layout back. The map is simulator truth: the arm",
            "sees only the camera and servos.",
        ]);
    }
    n
}
