//! The tasks screen: the five tasks and their keys, the run under way (the state machine's
//! state, what the move is for, progress, time, counters, whether the arm moves), every
//! transition with its reason, and the final report: the referee's on the simulator, the
//! run's own counts on a real arm.

use super::DrawCtx;
use super::status;
use crate::autonomy::State;
use crate::sim::TaskId;
use crate::tui::layout;
use crate::tui::sim_board::SimBoard;
use crate::tui::tasks::{TaskRunView, TasksScreen, paper_time_s};
use ratatui::Frame;
use ratatui::layout::{Constraint, Layout, Rect};
use ratatui::style::Style;
use ratatui::text::{Line, Span};
use ratatui::widgets::{Paragraph, Wrap};

/// Joint speed above which the arm counts as moving, rad/s (about 2 deg/s).
const MOVING_RAD_S: f64 = 0.035;

/// Draws the screen.
pub fn draw(
    frame: &mut Frame<'_>,
    area: Rect,
    t: &TasksScreen,
    layouts: &SimBoard,
    dc: &DrawCtx<'_>,
) {
    let c = layout::chrome(area);
    status::title_bar(frame, c.title, dc, "tasks");
    let side_w = if c.body.width >= 110 { 54 } else { 40 };
    let [side, right] =
        Layout::horizontal([Constraint::Length(side_w), Constraint::Min(20)]).areas(c.body);
    let list_h = if dc.feeds.sim.is_some() { 9 } else { 8 };
    let [list, run] =
        Layout::vertical([Constraint::Length(list_h), Constraint::Min(6)]).areas(side);
    draw_list(frame, list, t, layouts, dc);
    draw_run(frame, run, t, dc);
    let ended = t.run.as_ref().is_some_and(|r| !r.running());
    let report_h = if ended {
        (right.height * 3 / 5).max(8)
    } else {
        0
    };
    let [log, report] =
        Layout::vertical([Constraint::Min(4), Constraint::Length(report_h)]).areas(right);
    draw_transitions(frame, log, t, dc);
    if ended {
        draw_report(frame, report, t, dc);
    }
    status::key_line(frame, c.keys, dc);
}

/// The title without its "Task N: " (the number is the key beside it).
fn short_title(task: TaskId) -> &'static str {
    task.title()
        .split_once(": ")
        .map_or(task.title(), |(_, t)| t)
}

fn state_style(dc: &DrawCtx<'_>, s: Option<State>) -> Style {
    match s {
        Some(State::Done) => dc.theme.good(),
        Some(State::Aborted) => dc.theme.warn(),
        Some(State::Faulted) => dc.theme.bad(),
        _ => dc.theme.accent(),
    }
}

fn draw_list(
    frame: &mut Frame<'_>,
    area: Rect,
    t: &TasksScreen,
    layouts: &SimBoard,
    dc: &DrawCtx<'_>,
) {
    let th = &dc.theme;
    let current = t.run.as_ref().map(|r| r.task);
    let mut lines = Vec::new();
    for task in TaskId::ALL {
        let Some(n) = task.number() else {
            continue;
        };
        let style = if current == Some(task) {
            th.selected()
        } else {
            th.value()
        };
        let title = short_title(task);
        lines.push(Line::from(vec![
            Span::styled(format!(" {n} "), th.key()),
            Span::styled(format!("{title:<16}"), style),
            Span::styled(
                paper_time_s(task).map_or(String::new(), |s| format!(" paper {s:.1} s")),
                th.dim(),
            ),
        ]));
    }
    if let Some(snap) = &dc.feeds.sim {
        let board = match (snap.task, snap.seed) {
            (Some(t), Some(s)) => format!("{}, seed {s}", short_title(t)),
            (Some(t), None) => short_title(t).to_string(),
            _ => "no task layout".to_string(),
        };
        let how = if layouts.fresh {
            "as laid out"
        } else {
            "used: a start lays out anew"
        };
        lines.push(Line::from(vec![
            Span::styled(" board ", th.text()),
            Span::styled(board, th.value()),
        ]));
        lines.push(Line::styled(format!("       {how}"), th.dim()));
    } else {
        lines.push(Line::styled(
            " lay the blocks out by hand, then start",
            th.dim(),
        ));
    }
    frame.render_widget(
        Paragraph::new(lines).block(dc.panel(" Tasks ".into(), false)),
        area,
    );
}

/// `done` of `total` as a bar `width` cells wide.
pub(super) fn progress_bar(done: usize, total: usize, width: usize) -> String {
    let filled = if total == 0 {
        0
    } else {
        (done.min(total) * width).div_ceil(total).min(width)
    };
    format!(
        "{}{}",
        "\u{2588}".repeat(filled),
        "\u{2591}".repeat(width - filled)
    )
}

fn draw_run(frame: &mut Frame<'_>, area: Rect, ts: &TasksScreen, dc: &DrawCtx<'_>) {
    let th = &dc.theme;
    // A narrow panel (an 80-column terminal) gets shorter lines.
    let narrow = area.width < 50;
    let mut lines = Vec::new();
    let title = match &ts.run {
        None => {
            lines.push(Line::styled(" no run yet: 1-5 starts a task", th.dim()));
            " Run ".to_string()
        }
        Some(r) => {
            run_lines(dc, r, narrow, &mut lines);
            format!(" Run \u{2502} {} ", r.task.title())
        }
    };
    if let Some(t) = &dc.feeds.telemetry {
        // The servos' own flag and speeds, or how far the joints went since the last
        // reading (a streamed path moves in steps the speed registers do not catch).
        let moving = dc.feeds.motion_rad_s > MOVING_RAD_S
            || t.joints
                .iter()
                .any(|j| j.moving || j.speed_rad_s.abs() > MOVING_RAD_S);
        lines.push(Line::from(vec![
            Span::styled(" arm      ", th.text()),
            if moving {
                Span::styled("moving", th.accent())
            } else {
                Span::styled("at rest", th.good())
            },
        ]));
        let mut joints = vec![Span::styled(" joints  ", th.text())];
        let d = if narrow { 0 } else { 1 };
        for q in t.present_rad() {
            joints.push(Span::styled(format!(" {:.d$}", q.to_degrees()), th.value()));
        }
        joints.push(Span::styled(" deg", th.dim()));
        lines.push(Line::from(joints));
    }
    if let Some((level, text)) = &ts.note {
        lines.push(Line::styled(format!(" {text}"), th.log(*level)));
    }
    frame.render_widget(
        Paragraph::new(lines)
            .wrap(Wrap { trim: false })
            .block(dc.panel(title, true)),
        area,
    );
}

fn run_lines(dc: &DrawCtx<'_>, r: &TaskRunView, narrow: bool, lines: &mut Vec<Line<'static>>) {
    let th = &dc.theme;
    let state = r
        .status
        .as_ref()
        .map(|s| s.state)
        .or(r.transitions.last().map(|t| t.to));
    lines.push(Line::from(vec![
        Span::styled(" state    ", th.text()),
        Span::styled(r.state_name().to_string(), state_style(dc, state)),
    ]));
    if let Some(s) = &r.status {
        if let Some(d) = s.doing.as_ref().filter(|_| r.running()) {
            lines.push(Line::from(vec![
                Span::styled(" doing    ", th.text()),
                Span::styled(d.clone(), th.value()),
            ]));
        }
        let (done, total) = s.progress;
        lines.push(Line::from(vec![
            Span::styled(" progress ", th.text()),
            Span::styled(
                progress_bar(done, total, if narrow { 8 } else { 16 }),
                th.good(),
            ),
            Span::styled(format!(" {done} of {total} blocks"), th.value()),
        ]));
    }
    let elapsed = r
        .end
        .as_ref()
        .map(|e| e.elapsed_s)
        .or(r.status.as_ref().map(|s| s.elapsed_s))
        .unwrap_or(0.0);
    let mut time = vec![
        Span::styled(" elapsed  ", th.text()),
        Span::styled(format!("{elapsed:.1} s"), th.value()),
    ];
    if let Some(p) = paper_time_s(r.task) {
        time.push(Span::styled(format!("  (paper {p:.1} s)"), th.dim()));
    }
    lines.push(Line::from(time));
    let counts = r
        .end
        .as_ref()
        .map(|e| e.counts)
        .or(r.status.as_ref().map(|s| s.counts));
    if let Some(c) = counts {
        lines.push(Line::styled(
            format!(
                " looks {}  grasps {} ({} again)  placed {}",
                c.looks, c.grasp_attempts, c.grasp_retries, c.placed
            ),
            th.text(),
        ));
    }
    match &r.end {
        None if !r.started => lines.push(Line::styled(" starting\u{2026}", th.dim())),
        None => {}
        Some(e) => lines.push(match &e.reason {
            None => Line::styled(" ended: done", th.good()),
            Some(why) => Line::styled(format!(" ended: {why}"), th.warn()),
        }),
    }
}

fn draw_transitions(frame: &mut Frame<'_>, area: Rect, t: &TasksScreen, dc: &DrawCtx<'_>) {
    let th = &dc.theme;
    let Some(r) = &t.run else {
        frame.render_widget(
            Paragraph::new(vec![
                Line::styled(
                    " Every change of the state machine's state shows here, with its reason.",
                    th.dim(),
                ),
                Line::styled(
                    " The tasks see the board only through the camera and the detector.",
                    th.dim(),
                ),
            ])
            .wrap(Wrap { trim: false })
            .block(dc.panel(" State machine ".into(), false)),
            area,
        );
        return;
    };
    let rows = area.height.saturating_sub(2) as usize;
    let end = r.transitions.len().saturating_sub(t.back);
    let start = end.saturating_sub(rows);
    let lines: Vec<Line> = r.transitions[start..end]
        .iter()
        .map(|t| {
            Line::from(vec![
                Span::styled(format!("{:>7.2} s ", t.time_s - r.requested_s), th.dim()),
                Span::styled(format!("{} ", t.from), th.text()),
                Span::styled("\u{2192} ", th.dim()),
                Span::styled(format!("{}", t.to), state_style(dc, Some(t.to))),
                Span::styled(format!(": {}", t.reason), th.text()),
            ])
        })
        .collect();
    let place = if t.back == 0 {
        "following".to_string()
    } else {
        format!("{} back", t.back)
    };
    frame.render_widget(
        Paragraph::new(lines).block(dc.panel(
            format!(
                " State machine \u{2502} {} transition{} \u{2502} {place} ",
                r.transitions.len(),
                if r.transitions.len() == 1 { "" } else { "s" }
            ),
            false,
        )),
        area,
    );
}

fn draw_report(frame: &mut Frame<'_>, area: Rect, t: &TasksScreen, dc: &DrawCtx<'_>) {
    let th = &dc.theme;
    let Some(r) = &t.run else {
        return;
    };
    let mut lines = Vec::new();
    let title;
    if let Some(rep) = &r.report {
        title = " Report \u{2502} the referee, from the simulator's truth ".to_string();
        let text = rep.to_string();
        for (i, l) in text.lines().enumerate() {
            let style = if i == 0 {
                if rep.success { th.good() } else { th.bad() }
            } else {
                th.text()
            };
            lines.push(Line::styled(format!(" {l}"), style));
        }
    } else if r.judging {
        title = " Report ".to_string();
        lines.push(Line::styled(
            " the referee waits for the blocks to come to rest\u{2026}",
            th.dim(),
        ));
    } else {
        title = " Report \u{2502} the run's own counts ".to_string();
        if let Some(e) = &r.end {
            let c = e.counts;
            lines.push(Line::styled(
                format!(
                    " {}: {} after {:.1} s",
                    r.task.title(),
                    if e.reason.is_none() {
                        "done"
                    } else {
                        "not done"
                    },
                    e.elapsed_s
                ),
                if e.reason.is_none() {
                    th.good()
                } else {
                    th.bad()
                },
            ));
            lines.push(Line::styled(
                format!(
                    " grasps {} ({} retries); placed {} ({} placed again); looks {}",
                    c.grasp_attempts, c.grasp_retries, c.placed, c.place_retries, c.looks
                ),
                th.text(),
            ));
            if let Some(why) = &e.reason {
                lines.push(Line::styled(format!(" aborted: {why}"), th.text()));
            }
            lines.push(Line::styled(
                " A real arm has no referee: check the blocks on the board.",
                th.dim(),
            ));
        }
    }
    frame.render_widget(
        Paragraph::new(lines)
            .wrap(Wrap { trim: false })
            .block(dc.panel(title, true)),
        area,
    );
}
