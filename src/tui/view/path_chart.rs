//! The teach screen's plots (ratatui's `Chart`): the tip seen from above (x, y) and its
//! height over time, taught against executed. Before any replay the taught line is the plan
//! the next replay would follow from where the arm is; during and after a replay it is the
//! tip where each setpoint put it, and the executed line is where the joints read put it.
//! The waypoints are marked in the top view (the selected one stands out).

use super::DrawCtx;
use crate::tui::graphics::GraphicsMode;
use crate::tui::replay_view::thin;
use crate::tui::teach::TeachScreen;
use ratatui::Frame;
use ratatui::layout::{Constraint, Layout, Rect};
use ratatui::style::Style;
use ratatui::symbols::Marker;
use ratatui::text::Span;
use ratatui::widgets::{Axis, Block, Borders, Chart, Dataset, GraphType, LegendPosition};

/// The lines to plot.
struct Lines {
    taught_xy: Vec<(f64, f64)>,
    taught_tz: Vec<(f64, f64)>,
    executed_xy: Vec<(f64, f64)>,
    executed_tz: Vec<(f64, f64)>,
    waypoints: Vec<(f64, f64)>,
    selected: Vec<(f64, f64)>,
    planned: bool,
}

fn lines(t: &TeachScreen, dc: &DrawCtx<'_>) -> Lines {
    let tips = t.waypoint_tips(&dc.feeds.kinematics);
    let sel = t.selected;
    let waypoints = tips
        .iter()
        .enumerate()
        .filter(|(i, _)| *i != sel)
        .map(|(_, p)| (p[0], p[1]))
        .collect();
    let selected = tips
        .get(sel)
        .map(|p| vec![(p[0], p[1])])
        .unwrap_or_default();
    match t.replay.as_ref().filter(|r| !r.points.is_empty()) {
        Some(r) => {
            let (taught_xy, executed_xy) = r.top_view();
            let (taught_tz, executed_tz) = r.height();
            Lines {
                taught_xy,
                taught_tz,
                executed_xy,
                executed_tz,
                waypoints,
                selected,
                planned: false,
            }
        }
        None => {
            let plan = t
                .planned_tip_path(dc.feeds.telemetry.as_ref(), &dc.feeds.kinematics)
                .unwrap_or_default();
            Lines {
                taught_xy: thin(&plan, |(_, p)| (p[0], p[1])),
                taught_tz: thin(&plan, |(t, p)| (*t, p[2])),
                executed_xy: Vec::new(),
                executed_tz: Vec::new(),
                waypoints,
                selected,
                planned: true,
            }
        }
    }
}

/// Lowest and highest of `f` over every point of `sets`, or `None` without points.
fn extent<'a>(
    sets: impl IntoIterator<Item = &'a Vec<(f64, f64)>>,
    f: impl Fn(&(f64, f64)) -> f64,
) -> Option<(f64, f64)> {
    sets.into_iter()
        .flat_map(|s| s.iter())
        .map(f)
        .filter(|v| v.is_finite())
        .fold(None, |acc, v| match acc {
            None => Some((v, v)),
            Some((lo, hi)) => Some((lo.min(v), hi.max(v))),
        })
}

/// The ends and the middle of an axis, with a decimal when the span is short (a replay of
/// a few seconds).
fn labels(lo: f64, hi: f64) -> Vec<Span<'static>> {
    let d = if (hi - lo).abs() < 10.0 { 1 } else { 0 };
    vec![
        Span::raw(format!("{lo:.d$}")),
        Span::raw(format!("{:.d$}", (lo + hi) / 2.0)),
        Span::raw(format!("{hi:.d$}")),
    ]
}

/// A dataset, or nothing for no points (the legend lists only what is drawn).
fn dataset<'a>(
    name: &'static str,
    data: &'a [(f64, f64)],
    marker: Marker,
    kind: GraphType,
    style: Style,
) -> Option<Dataset<'a>> {
    (!data.is_empty()).then(|| {
        Dataset::default()
            .name(name)
            .data(data)
            .marker(marker)
            .graph_type(kind)
            .style(style)
    })
}

fn non_empty(sets: Vec<Option<Dataset<'_>>>) -> Vec<Dataset<'_>> {
    sets.into_iter().flatten().collect()
}

/// Draws both plots into `area`, the top view above the height over time.
pub fn draw(frame: &mut Frame<'_>, area: Rect, t: &TeachScreen, dc: &DrawCtx<'_>) {
    let th = &dc.theme;
    let l = lines(t, dc);
    let ascii = dc.feeds.graphics.mode == GraphicsMode::Ascii;
    let (line_taught, line_exec, mark, mark_sel) = if ascii {
        (
            Marker::Custom('.'),
            Marker::Custom('*'),
            Marker::Custom('o'),
            Marker::Custom('@'),
        )
    } else {
        (
            Marker::Braille,
            Marker::Braille,
            Marker::Custom('o'),
            Marker::Custom('@'),
        )
    };
    let taught_name = if l.planned { "planned" } else { "taught" };
    let [top, height] =
        Layout::vertical([Constraint::Percentage(60), Constraint::Percentage(40)]).areas(area);

    // Top view: the same span on both axes, so a square looks square-ish.
    let xy_sets = [&l.taught_xy, &l.executed_xy, &l.waypoints, &l.selected];
    let (x0, x1) = extent(xy_sets, |p| p.0).unwrap_or((-300.0, 300.0));
    let (y0, y1) = extent(xy_sets, |p| p.1).unwrap_or((-300.0, 300.0));
    let span = ((x1 - x0).max(y1 - y0) / 2.0 + 20.0).max(30.0);
    let (cx, cy) = ((x0 + x1) / 2.0, (y0 + y1) / 2.0);
    let xb = [(cx - span).floor(), (cx + span).ceil()];
    let yb = [(cy - span).floor(), (cy + span).ceil()];
    let top_sets = non_empty(vec![
        dataset(
            taught_name,
            &l.taught_xy,
            line_taught,
            GraphType::Line,
            th.accent(),
        ),
        dataset(
            "executed",
            &l.executed_xy,
            line_exec,
            GraphType::Line,
            th.good(),
        ),
        dataset("waypoint", &l.waypoints, mark, GraphType::Scatter, th.key()),
        dataset(
            "selected",
            &l.selected,
            mark_sel,
            GraphType::Scatter,
            th.selected(),
        ),
    ]);
    let block = |title: &'static str| {
        Block::default()
            .borders(Borders::ALL)
            .border_style(th.border(false))
            .title(Span::styled(title, th.title()))
    };
    frame.render_widget(
        Chart::new(top_sets)
            .block(block(" Tip from above (x, y mm) "))
            .legend_position(Some(LegendPosition::TopRight))
            // The legend (up to four lines) shows on all but the smallest plots.
            .hidden_legend_constraints((Constraint::Ratio(1, 3), Constraint::Ratio(3, 4)))
            .x_axis(
                Axis::default()
                    .bounds(xb)
                    .labels(labels(xb[0], xb[1]))
                    .style(th.dim()),
            )
            .y_axis(
                Axis::default()
                    .bounds(yb)
                    .labels(labels(yb[0], yb[1]))
                    .style(th.dim()),
            ),
        top,
    );

    // Height over time.
    let tz_sets = [&l.taught_tz, &l.executed_tz];
    let (t0, t1) = extent(tz_sets, |p| p.0).unwrap_or((0.0, 10.0));
    let (z0, z1) = extent(tz_sets, |p| p.1).unwrap_or((0.0, 300.0));
    let tb = [t0.min(0.0), t1.max(t0 + 1.0)];
    let zb = [(z0 - 10.0).floor(), (z1 + 10.0).ceil()];
    let height_sets = non_empty(vec![
        dataset(
            taught_name,
            &l.taught_tz,
            line_taught,
            GraphType::Line,
            th.accent(),
        ),
        dataset(
            "executed",
            &l.executed_tz,
            line_exec,
            GraphType::Line,
            th.good(),
        ),
    ]);
    frame.render_widget(
        Chart::new(height_sets)
            .block(block(" Tip height over time (z mm, s) "))
            .legend_position(Some(LegendPosition::TopRight))
            // The legend (up to four lines) shows on all but the smallest plots.
            .hidden_legend_constraints((Constraint::Ratio(1, 3), Constraint::Ratio(3, 4)))
            .x_axis(
                Axis::default()
                    .bounds(tb)
                    .labels(labels(tb[0], tb[1]))
                    .style(th.dim()),
            )
            .y_axis(
                Axis::default()
                    .bounds(zb)
                    .labels(labels(zb[0], zb[1]))
                    .style(th.dim()),
            ),
        height,
    );
}
