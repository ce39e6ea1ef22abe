//! A replay as the teach screen follows it: the passes the pilot reports, every executed
//! sample (the setpoint and the joints read, one per control tick), and the tip where the
//! setpoint puts it (the taught path) and where the joints read put it (the executed path),
//! thinned for the plots.

use super::msg::FileError;
use crate::autonomy::teach::{PathSample, ReplaySpeed};
use std::path::PathBuf;

/// A taught and an executed line, as plot points.
pub type LinePair = (Vec<(f64, f64)>, Vec<(f64, f64)>);

/// Samples kept (ten minutes at 100 Hz); a longer looped replay keeps its latest ones.
pub const MAX_SAMPLES: usize = 60_000;
/// Most points a plotted line gets (more do not show on a terminal).
pub const MAX_PLOT_POINTS: usize = 1_500;

/// One tick of the tip, taught and executed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TipPoint {
    /// Seconds since the replay started.
    pub t_s: f64,
    /// The tip where the setpoint puts it, mm.
    pub taught_mm: [f64; 3],
    /// The tip where the joints read put it, mm.
    pub executed_mm: [f64; 3],
}

/// How a replay ended.
#[derive(Debug, Clone, PartialEq)]
pub struct ReplayEndView {
    /// Why it stopped early, if it did.
    pub reason: Option<String>,
    /// Passes made.
    pub passes: u32,
    /// Seconds it ran.
    pub elapsed_s: f64,
}

/// A replay under way or the last one.
#[derive(Debug, Clone)]
pub struct ReplayView {
    /// The path's name.
    pub name: String,
    /// Slow or fast.
    pub speed: ReplaySpeed,
    /// Passes asked for (`None`: until stopped).
    pub loops: Option<u32>,
    /// Clock time it was asked for, seconds.
    pub requested_s: f64,
    /// The pass under way, from 1 (0 until the pilot starts it).
    pub pass: u32,
    /// That pass's planned duration, seconds.
    pub pass_s: f64,
    /// When that pass started, seconds into the replay (as far as the samples tell).
    pub pass_started_at_s: Option<f64>,
    /// The executed path (for the CSV).
    pub samples: Vec<PathSample>,
    /// The tip, taught and executed (for the plot).
    pub points: Vec<TipPoint>,
    /// Samples dropped from the start of a long replay.
    pub dropped: usize,
    /// How it ended, once it has.
    pub end: Option<ReplayEndView>,
    /// Where the CSV went, or why it did not.
    pub csv: Option<Result<PathBuf, FileError>>,
}

impl ReplayView {
    /// A replay just asked for.
    pub fn new(name: String, speed: ReplaySpeed, loops: Option<u32>, now_s: f64) -> Self {
        ReplayView {
            name,
            speed,
            loops,
            requested_s: now_s,
            pass: 0,
            pass_s: 0.0,
            pass_started_at_s: None,
            samples: Vec::new(),
            points: Vec::new(),
            dropped: 0,
            end: None,
            csv: None,
        }
    }

    /// Still going.
    pub fn running(&self) -> bool {
        self.end.is_none()
    }

    /// Seconds of executed path so far.
    pub fn elapsed_s(&self) -> f64 {
        self.end
            .as_ref()
            .map(|e| e.elapsed_s)
            .or_else(|| self.points.last().map(|p| p.t_s))
            .unwrap_or(0.0)
    }

    /// Seconds into the pass under way and that pass's planned length.
    pub fn pass_progress_s(&self) -> (f64, f64) {
        let pass_start = self.pass_started_at_s.unwrap_or(0.0);
        ((self.elapsed_s() - pass_start).max(0.0), self.pass_s)
    }

    /// The largest distance between the taught and the executed tip, mm.
    pub fn worst_gap_mm(&self) -> f64 {
        self.points
            .iter()
            .map(|p| dist(&p.taught_mm, &p.executed_mm))
            .fold(0.0, f64::max)
    }

    /// Top view (x, y) of the taught and the executed tip, thinned for plotting.
    pub fn top_view(&self) -> LinePair {
        let t = thin(&self.points, |p| (p.taught_mm[0], p.taught_mm[1]));
        let e = thin(&self.points, |p| (p.executed_mm[0], p.executed_mm[1]));
        (t, e)
    }

    /// Height over time (t, z) of the taught and the executed tip, thinned for plotting.
    pub fn height(&self) -> LinePair {
        let t = thin(&self.points, |p| (p.t_s, p.taught_mm[2]));
        let e = thin(&self.points, |p| (p.t_s, p.executed_mm[2]));
        (t, e)
    }
}

fn dist(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

/// Every k-th point so at most [`MAX_PLOT_POINTS`] remain (the last one always kept).
pub fn thin<T>(points: &[T], f: impl Fn(&T) -> (f64, f64)) -> Vec<(f64, f64)> {
    let step = points.len().div_ceil(MAX_PLOT_POINTS).max(1);
    let mut out: Vec<(f64, f64)> = points.iter().step_by(step).map(&f).collect();
    if let Some(last) = points.last() {
        if (points.len() - 1) % step != 0 {
            out.push(f(last));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn thinning_keeps_the_ends_and_the_bound() {
        let pts: Vec<u32> = (0..4000).collect();
        let t = thin(&pts, |&v| (f64::from(v), 0.0));
        assert!(t.len() <= MAX_PLOT_POINTS + 1, "{}", t.len());
        assert_eq!(t.first().unwrap().0, 0.0);
        assert_eq!(t.last().unwrap().0, 3999.0);
        let few: Vec<u32> = (0..10).collect();
        assert_eq!(thin(&few, |&v| (f64::from(v), 0.0)).len(), 10);
        assert!(thin::<u32>(&[], |&v| (f64::from(v), 0.0)).is_empty());
    }
}
