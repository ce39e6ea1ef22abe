//! The teach screen: the arm (joints, grip, how to move it), the path's waypoints with the
//! selected one, the replay's settings and state, and the plots of the taught against the
//! executed tip; the name prompt over them when saving or loading.

use super::DrawCtx;
use super::{path_chart, status};
use crate::autonomy::teach::GripState;
use crate::kinematics::Joint;
use crate::tui::dashboard::DashboardScreen;
use crate::tui::jog::{CartAxis, JogMode};
use crate::tui::layout;
use crate::tui::teach::{TeachScreen, speed_name};
use crate::tui::teach_prompt::PromptKind;
use ratatui::Frame;
use ratatui::layout::{Constraint, Flex, Layout, Rect};
use ratatui::text::{Line, Span};
use ratatui::widgets::{Clear, Paragraph, Wrap};

/// Draws the screen.
pub fn draw(
    frame: &mut Frame<'_>,
    area: Rect,
    t: &TeachScreen,
    d: &DashboardScreen,
    dc: &DrawCtx<'_>,
) {
    let c = layout::chrome(area);
    status::title_bar(frame, c.title, dc, "teach and repeat");
    let side_w = if c.body.width >= 110 { 50 } else { 40 };
    let [side, plots] =
        Layout::horizontal([Constraint::Length(side_w), Constraint::Min(20)]).areas(c.body);
    let arm_h = if c.body.height >= 30 { 8 } else { 6 };
    let [arm, path, replay] = Layout::vertical([
        Constraint::Length(arm_h),
        Constraint::Min(4),
        Constraint::Length(7),
    ])
    .areas(side);
    draw_arm(frame, arm, d, dc);
    draw_path(frame, path, t, dc);
    draw_replay(frame, replay, t, dc);
    path_chart::draw(frame, plots, t, dc);
    if t.prompt.is_some() {
        draw_prompt(frame, c.body, t, dc);
    }
    status::key_line(frame, c.keys, dc);
}

fn draw_arm(frame: &mut Frame<'_>, area: Rect, d: &DashboardScreen, dc: &DrawCtx<'_>) {
    let th = &dc.theme;
    let mut lines = Vec::new();
    match &dc.feeds.telemetry {
        Some(t) => {
            lines.push(Line::from(if t.torque_on {
                vec![
                    Span::styled(" torque ON ", th.good()),
                    Span::styled("t: off to move it by hand", th.dim()),
                ]
            } else {
                vec![
                    Span::styled(" torque OFF ", th.warn()),
                    Span::styled("move the arm by hand; t: on", th.dim()),
                ]
            }));
            // The joints in one table row each for names and degrees (fits 38 columns).
            let q = t.present_rad();
            let mut names = vec![Span::raw(" ")];
            let mut values = vec![Span::raw(" ")];
            for j in Joint::ALL {
                let picked = d.mode == JogMode::Joint && j == d.joint;
                let name: String = j.to_string().chars().take(5).collect();
                names.push(Span::styled(
                    format!("{name:>6}"),
                    if picked { th.selected() } else { th.header() },
                ));
                values.push(Span::styled(
                    format!("{:>6.1}", q[j.index()].to_degrees()),
                    if picked { th.selected() } else { th.value() },
                ));
            }
            lines.push(Line::from(names));
            lines.push(Line::from(values));
            let p = &t.pose;
            let mut tip = vec![Span::styled(" tip", th.text())];
            for (axis, v, unit) in [
                (CartAxis::X, p.x_mm, ""),
                (CartAxis::Y, p.y_mm, ""),
                (CartAxis::Z, p.z_mm, " mm"),
                (CartAxis::Pitch, p.pitch_rad.to_degrees(), " deg"),
            ] {
                let style = if d.mode == JogMode::Cartesian && axis == d.axis {
                    th.selected()
                } else {
                    th.value()
                };
                tip.push(Span::styled(format!(" {} ", axis.name()), th.dim()));
                // Whole millimetres and degrees in a narrow panel, so the line fits.
                let d = if area.width < 50 { 0 } else { 1 };
                tip.push(Span::styled(format!("{v:.d$}{unit}"), style));
            }
            lines.push(Line::from(tip));
            let step = match d.mode {
                JogMode::Joint => format!(
                    " jog {} by {:.1} deg (m: Cartesian)",
                    d.joint,
                    d.joint_step_deg()
                ),
                JogMode::Cartesian => format!(
                    " jog {} by {} (m: joints)",
                    d.axis.name(),
                    if d.axis == CartAxis::Pitch {
                        format!("{:.1} deg", d.joint_step_deg())
                    } else {
                        format!("{:.0} mm", d.cartesian_step_mm())
                    }
                ),
            };
            lines.push(Line::styled(step, th.dim()));
        }
        None => lines.push(Line::styled(" waiting for the arm\u{2026}", th.warn())),
    }
    if let Some((level, text)) = &dc.message {
        lines.push(Line::styled(format!(" {text}"), th.log(*level)));
    }
    frame.render_widget(
        Paragraph::new(lines)
            .wrap(Wrap { trim: false })
            .block(dc.panel(" Arm ".into(), false)),
        area,
    );
}

fn draw_path(frame: &mut Frame<'_>, area: Rect, t: &TeachScreen, dc: &DrawCtx<'_>) {
    let th = &dc.theme;
    let n = t.path.waypoints.len();
    let title = format!(
        " Path {} \u{2502} {n} waypoint{}{} ",
        t.shown_name(),
        if n == 1 { "" } else { "s" },
        if t.dirty { " \u{2502} unsaved" } else { "" }
    );
    let inner_h = area.height.saturating_sub(2) as usize;
    // Room for the header, the editing keys and the note.
    let rows = inner_h.saturating_sub(3).max(1);
    let first = t.selected.saturating_sub(rows.saturating_sub(1));
    // Narrow panels get whole degrees.
    let narrow = area.width < 48;
    let header = if narrow {
        "  #  base shld elbw wrst roll grip"
    } else {
        "  #   base  shldr  elbow  wrist   roll  grip"
    };
    let mut lines = vec![Line::styled(header, th.header())];
    if n == 0 {
        lines.push(Line::styled(
            " no waypoints: move the arm, Enter records one",
            th.dim(),
        ));
    }
    for (i, w) in t.path.waypoints.iter().enumerate().skip(first).take(rows) {
        let j = w.joints_deg;
        let grip = match w.grip {
            GripState::Open => "open",
            GripState::Closed => "closed",
        };
        let text = if narrow {
            format!(
                "{:>3} {:>5.0}{:>5.0}{:>5.0}{:>5.0}{:>5.0} {grip}",
                i + 1,
                j[0],
                j[1],
                j[2],
                j[3],
                j[4],
            )
        } else {
            format!(
                "{:>3} {:>6.1} {:>6.1} {:>6.1} {:>6.1} {:>6.1}  {grip}",
                i + 1,
                j[0],
                j[1],
                j[2],
                j[3],
                j[4],
            )
        };
        let style = if i == t.selected {
            th.selected()
        } else {
            th.value()
        };
        lines.push(Line::styled(text, style));
    }
    // The editing keys (the status line has room only for the main ones), then the note,
    // under the rows shown.
    while lines.len() < inner_h.saturating_sub(2) {
        lines.push(Line::default());
    }
    let edit: &[(&str, &str)] = if narrow {
        &[
            ("[/]", "pick"),
            ("x", "del"),
            ("e", "redo"),
            ("K/J", "move"),
        ]
    } else {
        &[
            ("[/]", "pick"),
            ("x", "delete"),
            ("e", "re-record"),
            ("K/J", "move"),
        ]
    };
    lines.push(hints(dc, edit));
    if let Some((level, text)) = &t.note {
        lines.push(Line::styled(format!(" {text}"), th.log(*level)));
    }
    frame.render_widget(
        Paragraph::new(lines)
            .wrap(Wrap { trim: false })
            .block(dc.panel(title, true)),
        area,
    );
}

/// A line of keys and what they do, styled as the status line's.
fn hints(dc: &DrawCtx<'_>, keys: &[(&str, &str)]) -> Line<'static> {
    let th = &dc.theme;
    let mut spans = Vec::new();
    for (k, what) in keys {
        spans.push(Span::styled(format!(" {k}"), th.key()));
        spans.push(Span::styled(format!(" {what} "), th.dim()));
    }
    Line::from(spans)
}

fn draw_replay(frame: &mut Frame<'_>, area: Rect, t: &TeachScreen, dc: &DrawCtx<'_>) {
    let th = &dc.theme;
    let mut lines = vec![Line::from(vec![
        Span::styled(" next ", th.text()),
        Span::styled(speed_name(t.speed), th.value()),
        Span::styled(" (v), ", th.dim()),
        Span::styled(
            if t.looped { "looped until Esc" } else { "once" },
            th.value(),
        ),
        Span::styled(" (r)", th.dim()),
        Span::styled(", p starts", th.dim()),
    ])];
    match &t.replay {
        None => lines.push(Line::styled(" no replay yet: p replays the path", th.dim())),
        Some(r) => {
            let passes = r
                .loops
                .map_or("until Esc".to_string(), |n| format!("of {n}"));
            match &r.end {
                None => {
                    lines.push(Line::styled(
                        format!(
                            " replaying {} ({}) pass {} {passes}, {:.1} s",
                            r.name,
                            speed_name(r.speed),
                            r.pass,
                            r.elapsed_s(),
                        ),
                        th.accent(),
                    ));
                    // How far the pass under way is, by its plan (it may take a moment
                    // longer for the arm to settle on the last waypoint).
                    let (in_pass, of) = r.pass_progress_s();
                    let permille = if of > 0.0 {
                        ((in_pass / of).clamp(0.0, 1.0) * 1000.0) as usize
                    } else {
                        0
                    };
                    lines.push(Line::from(vec![
                        Span::styled(" pass ", th.text()),
                        Span::styled(super::tasks::progress_bar(permille, 1000, 16), th.good()),
                        Span::styled(format!(" {in_pass:.1} of {of:.1} s"), th.value()),
                        Span::styled("  Esc stops", th.dim()),
                    ]));
                }
                Some(e) => {
                    let (text, style) = match &e.reason {
                        None => (
                            format!(
                                " replay finished: {} pass{} in {:.1} s",
                                e.passes,
                                if e.passes == 1 { "" } else { "es" },
                                e.elapsed_s
                            ),
                            th.good(),
                        ),
                        Some(why) => (
                            format!(" replay stopped after {:.1} s: {why}", e.elapsed_s),
                            th.warn(),
                        ),
                    };
                    lines.push(Line::styled(text, style));
                }
            }
            if !r.points.is_empty() {
                lines.push(Line::styled(
                    format!(" executed tip within {:.1} mm of taught", r.worst_gap_mm()),
                    th.text(),
                ));
            }
            match &r.csv {
                Some(Ok(f)) => {
                    // Beside the path's file; the log has the whole name.
                    let name = f.file_name().map_or(f.display().to_string(), |n| {
                        n.to_string_lossy().into_owned()
                    });
                    lines.push(Line::styled(format!(" CSV {name}"), th.dim()))
                }
                Some(Err(e)) => {
                    lines.push(Line::styled(format!(" CSV not written: {e}"), th.bad()))
                }
                None => {}
            }
        }
    }
    frame.render_widget(
        Paragraph::new(lines)
            .wrap(Wrap { trim: false })
            .block(dc.panel(" Replay ".into(), false)),
        area,
    );
}

fn draw_prompt(frame: &mut Frame<'_>, body: Rect, t: &TeachScreen, dc: &DrawCtx<'_>) {
    let th = &dc.theme;
    let Some(p) = &t.prompt else {
        return;
    };
    let (title, verb) = match p.kind {
        PromptKind::Save => (" Save the path ", "saves"),
        PromptKind::Load => (" Load a path ", "loads"),
    };
    let mut lines = vec![
        Line::from(vec![
            Span::styled(" name ", th.text()),
            Span::styled(format!("{}\u{2588}", p.text), th.value()),
        ]),
        Line::styled(
            format!(
                " Enter {verb} {}/{}.toml, Esc cancels",
                t.paths_dir().display(),
                if p.text.is_empty() { "NAME" } else { &p.text }
            ),
            th.dim(),
        ),
    ];
    if p.confirm_discard {
        lines.push(Line::styled(
            " the waypoints taught are not saved: Enter again loads anyway",
            th.warn(),
        ));
    }
    match (&p.list_error, p.names.is_empty()) {
        (Some(e), _) => lines.push(Line::styled(format!(" {e}"), th.bad())),
        (None, true) => lines.push(Line::styled(" no saved paths yet", th.dim())),
        (None, false) => {
            lines.push(Line::styled(" saved (\u{2191}/\u{2193} picks):", th.dim()));
            for (i, n) in p.names.iter().enumerate().take(8) {
                let style = if p.pick == Some(i) {
                    th.selected()
                } else {
                    th.value()
                };
                lines.push(Line::styled(format!("   {n}"), style));
            }
            if p.names.len() > 8 {
                lines.push(Line::styled(
                    format!("   and {} more", p.names.len() - 8),
                    th.dim(),
                ));
            }
        }
    }
    let h = (lines.len() as u16 + 2).min(body.height);
    let [v] = Layout::vertical([Constraint::Length(h)])
        .flex(Flex::Center)
        .areas(body);
    let [popup] = Layout::horizontal([Constraint::Length(64.min(body.width))])
        .flex(Flex::Center)
        .areas(v);
    frame.render_widget(Clear, popup);
    frame.render_widget(
        ratatui::widgets::Block::default().style(dc.theme.base()),
        popup,
    );
    frame.render_widget(
        Paragraph::new(lines)
            .wrap(Wrap { trim: false })
            .block(dc.panel(title.into(), true)),
        popup,
    );
}
