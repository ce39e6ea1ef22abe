//! The dashboard: live joint table, the FK pose, the jog panel and the event log.

use super::DrawCtx;
use super::status;
use crate::arm::ArmTelemetry;
use crate::kinematics::Joint;
use crate::tui::dashboard::DashboardScreen;
use crate::tui::jog::{CartAxis, JogMode};
use crate::tui::msg::LogLevel;
use ratatui::Frame;
use ratatui::layout::{Constraint, Layout, Rect};
use ratatui::style::Style;
use ratatui::text::{Line, Span};
use ratatui::widgets::{Block, Borders, Cell, Paragraph, Row, Table, Wrap};

/// Draws the dashboard into `area`.
pub fn draw(frame: &mut Frame<'_>, area: Rect, d: &DashboardScreen, dc: &DrawCtx<'_>) {
    let estop = dc.feeds.telemetry.as_ref().and_then(|t| t.estop.clone());
    let banner_h = if estop.is_some() { 3 } else { 0 };
    let [title, banner, top, bottom, keys] = Layout::vertical([
        Constraint::Length(1),
        Constraint::Length(banner_h),
        Constraint::Length(9),
        Constraint::Min(6),
        Constraint::Length(1),
    ])
    .areas(area);
    status::title_bar(frame, title, dc, "dashboard");
    if let Some(reason) = estop {
        draw_banner(frame, banner, dc, &reason);
    }
    let wide = area.width >= 120;
    let [joints, pose] = if wide {
        Layout::horizontal([Constraint::Min(80), Constraint::Length(38)]).areas(top)
    } else {
        Layout::horizontal([Constraint::Min(40), Constraint::Length(0)]).areas(top)
    };
    draw_joints(frame, joints, d, dc);
    match (&dc.feeds.sim, wide) {
        (Some(snap), true) => {
            // The board is square: two terminal columns per row keep it so.
            let map_w = (bottom.height * 2 + 2).min(bottom.width.saturating_sub(70));
            let [side, map, log] = Layout::horizontal([
                Constraint::Length(40),
                Constraint::Length(map_w),
                Constraint::Min(20),
            ])
            .areas(bottom);
            let [jog, bus] =
                Layout::vertical([Constraint::Length(9), Constraint::Min(0)]).areas(side);
            draw_pose(frame, pose, d, dc);
            draw_jog(frame, jog, d, dc);
            draw_bus(frame, bus, dc);
            super::sim_map::draw(frame, map, dc, snap);
            draw_log(frame, log, dc);
        }
        (None, true) => {
            let [side, log] =
                Layout::horizontal([Constraint::Length(40), Constraint::Min(20)]).areas(bottom);
            let [jog, bus] =
                Layout::vertical([Constraint::Length(9), Constraint::Min(0)]).areas(side);
            draw_pose(frame, pose, d, dc);
            draw_jog(frame, jog, d, dc);
            draw_bus(frame, bus, dc);
            draw_log(frame, log, dc);
        }
        (snap, false) => {
            let [pose, side, rest] = Layout::horizontal([
                Constraint::Length(27),
                Constraint::Length(28),
                Constraint::Min(10),
            ])
            .areas(bottom);
            let [jog, bus] =
                Layout::vertical([Constraint::Length(7), Constraint::Min(0)]).areas(side);
            draw_pose(frame, pose, d, dc);
            draw_jog(frame, jog, d, dc);
            draw_bus(frame, bus, dc);
            // On a small terminal the map takes the log's place (the jog panel still shows
            // the last message).
            match snap {
                Some(snap) => super::sim_map::draw(frame, rest, dc, snap),
                None => draw_log(frame, rest, dc),
            }
        }
    }
    status::key_line(frame, keys, dc);
}

fn panel<'a>(dc: &DrawCtx<'_>, title: &'a str, focused: bool) -> Block<'a> {
    Block::default()
        .borders(Borders::ALL)
        .border_style(dc.theme.border(focused))
        .title(Span::styled(format!(" {title} "), dc.theme.title()))
}

fn draw_banner(frame: &mut Frame<'_>, area: Rect, dc: &DrawCtx<'_>, reason: &str) {
    let text = vec![
        Line::from(Span::styled(
            "  E-STOP ENGAGED: the arm is holding still  ",
            dc.theme.estop_banner(),
        )),
        Line::from(Span::styled(
            format!("  {reason}  "),
            dc.theme.estop_banner(),
        )),
        Line::from(Span::styled(
            "  press c to clear  ",
            dc.theme.estop_banner(),
        )),
    ];
    frame.render_widget(
        Paragraph::new(text)
            .style(dc.theme.estop_banner())
            .alignment(ratatui::layout::Alignment::Center),
        area,
    );
}

fn deg(v: f64) -> String {
    format!("{:>7.1}", v.to_degrees())
}

fn joint_rows<'a>(d: &DashboardScreen, dc: &DrawCtx<'_>, t: &'a ArmTelemetry) -> Vec<Row<'a>> {
    let th = &dc.theme;
    let lim = &dc.feeds.kinematics.limits;
    Joint::ALL
        .iter()
        .map(|&j| {
            let i = j.index();
            let r = &t.joints[i];
            let in_limits = lim.contains(j, r.position_rad);
            let selected = d.mode == JogMode::Joint && d.joint == j;
            let name_style = if selected { th.selected() } else { th.text() };
            let fresh = |s: Style| if r.fresh { s } else { th.dim() };
            let load_pct = r.load_frac * 100.0;
            let alarms = if !r.fresh {
                Span::styled("stale", th.warn())
            } else if r.alarms.is_clear() {
                Span::styled("", th.text())
            } else {
                Span::styled(r.alarms.names().join(","), th.alarm())
            };
            Row::new(vec![
                Cell::from(Span::styled(format!(" {:<8}", j.name()), name_style)),
                Cell::from(Span::styled(
                    deg(r.position_rad),
                    fresh(th.joint_value(in_limits)),
                )),
                Cell::from(Span::styled(deg(t.target_rad[i]), th.value())),
                Cell::from(Span::styled(
                    format!(
                        "{:>6.1}..{:<6.1}",
                        lim.min_rad[i].to_degrees(),
                        lim.max_rad[i].to_degrees()
                    ),
                    th.dim(),
                )),
                Cell::from(Span::styled(servo_name(d, j), th.text())),
                Cell::from(Span::styled(
                    format!("{:>6.1}", r.speed_rad_s.to_degrees()),
                    fresh(th.value()),
                )),
                Cell::from(Span::styled(
                    format!("{load_pct:>5.1}"),
                    fresh(if load_pct.abs() > 80.0 {
                        th.warn()
                    } else {
                        th.value()
                    }),
                )),
                Cell::from(Span::styled(
                    format!("{:>4.0}", r.temperature_c),
                    fresh(if r.temperature_c > 65.0 {
                        th.warn()
                    } else {
                        th.value()
                    }),
                )),
                Cell::from(if r.torque_on {
                    Span::styled(" on", th.good())
                } else {
                    Span::styled(" off", th.warn())
                }),
                Cell::from(alarms),
            ])
        })
        .collect()
}

fn servo_name(d: &DashboardScreen, j: Joint) -> String {
    d.servo_names.get(j.index()).cloned().unwrap_or_default()
}

fn draw_joints(frame: &mut Frame<'_>, area: Rect, d: &DashboardScreen, dc: &DrawCtx<'_>) {
    let th = &dc.theme;
    let block = panel(
        dc,
        "Joints (deg, deg/s, % load, \u{b0}C)",
        d.mode == JogMode::Joint,
    );
    let Some(t) = &dc.feeds.telemetry else {
        frame.render_widget(
            Paragraph::new("waiting for telemetry\u{2026}").block(block),
            area,
        );
        return;
    };
    let header = Row::new(vec![
        " joint",
        "present",
        " target",
        "    limits",
        "servo",
        " speed",
        " load",
        "temp",
        "torque",
        "alarm",
    ])
    .style(th.header());
    let widths = [
        Constraint::Length(9),
        Constraint::Length(7),
        Constraint::Length(7),
        Constraint::Length(14),
        Constraint::Length(6),
        Constraint::Length(6),
        Constraint::Length(5),
        Constraint::Length(4),
        Constraint::Length(6),
        Constraint::Min(5),
    ];
    let table = Table::new(joint_rows(d, dc, t), widths)
        .header(header)
        .column_spacing(1)
        .block(block);
    frame.render_widget(table, area);
}

fn draw_pose(frame: &mut Frame<'_>, area: Rect, d: &DashboardScreen, dc: &DrawCtx<'_>) {
    let th = &dc.theme;
    let block = panel(dc, "Tool pose (FK)", d.mode == JogMode::Cartesian);
    let Some(t) = &dc.feeds.telemetry else {
        frame.render_widget(block, area);
        return;
    };
    let p = &t.pose;
    let g = dc.feeds.kinematics.forward(&t.goal_rad);
    let axis_style = |a: CartAxis| {
        if d.mode == JogMode::Cartesian && d.axis == a {
            th.selected()
        } else {
            th.text()
        }
    };
    let row = |a: CartAxis, now: String, goal: String, unit: &'static str| {
        Line::from(vec![
            Span::styled(format!(" {:<6}", a.name()), axis_style(a)),
            Span::styled(now, th.accent()),
            Span::styled(format!(" {unit:<2}"), th.dim()),
            Span::styled(goal, th.dim()),
        ])
    };
    let grip = t.joints[Joint::Grip.index()].position_rad.to_degrees();
    let lines = vec![
        Line::from(Span::styled(
            format!(" {:<6}{:>7}    {:>7}", "", "now", "goal"),
            th.header(),
        )),
        row(
            CartAxis::X,
            format!("{:>7.1}", p.x_mm),
            format!("{:>7.1}", g.x_mm),
            "mm",
        ),
        row(
            CartAxis::Y,
            format!("{:>7.1}", p.y_mm),
            format!("{:>7.1}", g.y_mm),
            "mm",
        ),
        row(
            CartAxis::Z,
            format!("{:>7.1}", p.z_mm),
            format!("{:>7.1}", g.z_mm),
            "mm",
        ),
        row(
            CartAxis::Pitch,
            format!("{:>7.1}", p.pitch_rad.to_degrees()),
            format!("{:>7.1}", g.pitch_rad.to_degrees()),
            "\u{b0}",
        ),
        Line::from(vec![
            Span::styled(format!(" {:<6}", "roll"), th.text()),
            Span::styled(format!("{:>7.1}", p.roll_rad.to_degrees()), th.accent()),
            Span::styled(" \u{b0}", th.dim()),
        ]),
        Line::from(vec![
            Span::styled(format!(" {:<6}", "grip"), th.text()),
            Span::styled(format!("{grip:>7.1}"), th.accent()),
            Span::styled(" \u{b0}", th.dim()),
        ]),
    ];
    frame.render_widget(Paragraph::new(lines).block(block), area);
}

fn draw_jog(frame: &mut Frame<'_>, area: Rect, d: &DashboardScreen, dc: &DrawCtx<'_>) {
    let th = &dc.theme;
    let (mode, what, step) = match d.mode {
        JogMode::Joint => (
            "joint",
            d.joint.name().to_string(),
            format!("{:.1}\u{b0}", d.joint_step_deg()),
        ),
        JogMode::Cartesian => (
            "Cartesian",
            d.axis.name().to_string(),
            if d.axis == CartAxis::Pitch {
                format!("{:.1}\u{b0}", d.joint_step_deg())
            } else {
                format!("{:.0} mm", d.cartesian_step_mm())
            },
        ),
    };
    let speed = dc
        .feeds
        .telemetry
        .as_ref()
        .map_or(0.0, |t| t.speed_scale * 100.0);
    let kv = |k: &str, v: String, s: Style| {
        Line::from(vec![
            Span::styled(format!(" {k:<8}"), th.text()),
            Span::styled(v, s),
        ])
    };
    let mut lines = vec![
        kv("mode", mode.to_string(), th.accent()),
        kv("jogging", what, th.selected()),
        kv("step", step, th.value()),
        kv("speed", format!("{speed:.0} % of no-load"), th.value()),
    ];
    if let Some((level, text)) = &dc.message {
        lines.push(Line::default());
        lines.push(Line::from(Span::styled(format!(" {text}"), th.log(*level))));
    }
    frame.render_widget(
        Paragraph::new(lines)
            .wrap(Wrap { trim: false })
            .block(panel(dc, "Jog", true)),
        area,
    );
}

fn draw_bus(frame: &mut Frame<'_>, area: Rect, dc: &DrawCtx<'_>) {
    if area.height < 3 {
        return;
    }
    let th = &dc.theme;
    let Some(link) = dc.feeds.telemetry.as_ref().and_then(|t| t.link) else {
        frame.render_widget(
            Paragraph::new(Span::styled(" no bus (direct simulation)", th.dim()))
                .block(panel(dc, "Bus", false)),
            area,
        );
        return;
    };
    let count = |v: u64| if v == 0 { th.value() } else { th.warn() };
    let kv = |k: &str, v: String, s: Style| {
        Line::from(vec![
            Span::styled(format!(" {k:<11}"), th.text()),
            Span::styled(v, s),
        ])
    };
    let lines = vec![
        kv("cycle", format!("{:.0} Hz", link.cycle_hz), th.value()),
        kv(
            "packets",
            format!("{:.0} /s", link.packets_per_s),
            th.value(),
        ),
        kv("timeouts", link.timeouts.to_string(), count(link.timeouts)),
        kv(
            "checksum",
            link.integrity_errors.to_string(),
            count(link.integrity_errors),
        ),
        kv(
            "malformed",
            link.malformed.to_string(),
            count(link.malformed),
        ),
        kv("retries", link.retries.to_string(), count(link.retries)),
        kv(
            "reconnects",
            link.reconnects.to_string(),
            count(link.reconnects),
        ),
    ];
    frame.render_widget(Paragraph::new(lines).block(panel(dc, "Bus", false)), area);
}

fn draw_log(frame: &mut Frame<'_>, area: Rect, dc: &DrawCtx<'_>) {
    let th = &dc.theme;
    let rows = area.height.saturating_sub(2) as usize;
    let lines: Vec<Line> = dc
        .log
        .iter()
        .rev()
        .take(rows)
        .rev()
        .map(|l| {
            let tag = match l.level {
                LogLevel::Info => "   ",
                LogLevel::Warn => "[!]",
                LogLevel::Error => "[E]",
            };
            Line::from(vec![
                Span::styled(format!(" {:>7.1} ", l.time_s), th.dim()),
                Span::styled(format!("{tag} {}", l.text), th.log(l.level)),
            ])
        })
        .collect();
    frame.render_widget(Paragraph::new(lines).block(panel(dc, "Log", false)), area);
}
