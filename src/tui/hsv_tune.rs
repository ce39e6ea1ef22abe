//! The HSV screen's state: which colour, which of its ranges and which of the six bounds the
//! arrow keys move, by how much, and where the crosshair is. The thresholds being tuned are
//! the console's own (so the vision screen's detections follow the tuning at once); saving
//! writes them to `colors.toml`, keeping the file's comments.

use super::app::{App, Effect, LogLevel};
use super::keys::HsvAction;
use super::layout;
use super::msg::FileError;
use crate::vision::hsv::HsvRange;
use crate::vision::tune::{hsv_at, range_contains};
use crate::vision::{BlockColour, ColorsConfig};
use crossterm::event::{MouseButton, MouseEvent, MouseEventKind};
use std::path::PathBuf;
use std::sync::Arc;

/// Bound steps offered by `,`/`.`.
pub const BOUND_STEPS: [u8; 3] = [1, 5, 20];
/// The six bounds, in the order the arrow keys select them.
pub const BOUND_NAMES: [&str; 6] = ["H lo", "H hi", "S lo", "S hi", "V lo", "V hi"];
/// Crosshair step of `w a s d`, pixels.
pub const CROSSHAIR_STEP_PX: f64 = 8.0;

/// The HSV screen's state.
#[derive(Debug, Clone)]
pub struct HsvTuner {
    /// Colour being tuned.
    pub colour: BlockColour,
    /// Which of its ranges.
    pub range: usize,
    /// Which bound, 0-5 (see [`BOUND_NAMES`]).
    pub bound: usize,
    /// Index into [`BOUND_STEPS`].
    pub step_index: usize,
    /// Crosshair, frame pixels.
    pub crosshair: [f64; 2],
    /// The last hint or refusal.
    pub note: Option<(LogLevel, String)>,
}

impl Default for HsvTuner {
    fn default() -> Self {
        HsvTuner {
            colour: BlockColour::Red,
            range: 0,
            bound: 0,
            step_index: 0,
            crosshair: [320.0, 240.0],
            note: None,
        }
    }
}

/// The value of bound `b` (see [`BOUND_NAMES`]) of a range.
pub fn bound_value(r: &HsvRange, b: usize) -> u8 {
    if b % 2 == 0 { r.lo[b / 2] } else { r.hi[b / 2] }
}

/// Moves bound `b` of `r` by `delta`: hue wraps round 0-179 (a range may wrap through red),
/// saturation and value stay in 0-255 with lo at most hi.
pub fn move_bound(r: &mut HsvRange, b: usize, delta: i32) {
    let ch = b / 2;
    let lo = b % 2 == 0;
    let v = i32::from(if lo { r.lo[ch] } else { r.hi[ch] });
    let new = if ch == 0 {
        (v + delta).rem_euclid(180)
    } else if lo {
        (v + delta).clamp(0, i32::from(r.hi[ch]))
    } else {
        (v + delta).clamp(i32::from(r.lo[ch]), 255)
    } as u8;
    if lo {
        r.lo[ch] = new;
    } else {
        r.hi[ch] = new;
    }
}

/// Widens `r` just enough to hold `hsv` (hue on the side that needs the shorter turn).
pub fn take_in(r: &mut HsvRange, hsv: [u8; 3]) {
    if !range_contains(
        &HsvRange {
            lo: [r.lo[0], 0, 0],
            hi: [r.hi[0], 255, 255],
        },
        hsv,
    ) {
        let h = i32::from(hsv[0]);
        let below = (i32::from(r.lo[0]) - h).rem_euclid(180);
        let above = (h - i32::from(r.hi[0])).rem_euclid(180);
        if below <= above {
            r.lo[0] = hsv[0];
        } else {
            r.hi[0] = hsv[0];
        }
    }
    for (ch, &v) in hsv.iter().enumerate().skip(1) {
        r.lo[ch] = r.lo[ch].min(v);
        r.hi[ch] = r.hi[ch].max(v);
    }
}

impl App {
    fn hsv_note(&mut self, level: LogLevel, text: impl Into<String>) {
        let text = text.into();
        self.log(level, text.clone());
        self.hsv.note = Some((level, text));
    }

    /// The range being tuned, in the thresholds in use.
    pub fn hsv_range(&self) -> Option<&HsvRange> {
        let c = self.vision.colors.as_ref()?;
        c.ranges(self.hsv.colour).get(self.hsv.range)
    }

    /// The HSV value under the crosshair in the latest frame.
    pub fn hsv_under_crosshair(&self) -> Option<[u8; 3]> {
        let f = self.camera.as_ref()?.frame.as_ref()?;
        hsv_at(f, self.hsv.crosshair[0], self.hsv.crosshair[1])
    }

    fn edit_range(&mut self, edit: impl FnOnce(&mut HsvRange)) {
        let (colour, range) = (self.hsv.colour, self.hsv.range);
        let Some(colors) = self.vision.colors.as_mut() else {
            return;
        };
        let c: &mut ColorsConfig = Arc::make_mut(colors);
        if let Some(r) = c
            .colors
            .get_mut(&colour)
            .and_then(|s| s.ranges.get_mut(range))
        {
            edit(r);
            self.vision.revision += 1;
        }
    }

    /// Carries out an HSV key.
    pub(super) fn act_hsv(&mut self, a: HsvAction) -> Vec<Effect> {
        let size = self.frame_size();
        let step = i32::from(BOUND_STEPS[self.hsv.step_index]);
        let t = &mut self.hsv;
        match a {
            HsvAction::BoundPrev => t.bound = (t.bound + 5) % 6,
            HsvAction::BoundNext => t.bound = (t.bound + 1) % 6,
            HsvAction::StepSmaller => t.step_index = t.step_index.saturating_sub(1),
            HsvAction::StepLarger => t.step_index = (t.step_index + 1).min(BOUND_STEPS.len() - 1),
            HsvAction::ColourNext | HsvAction::ColourPrev => {
                let n = BlockColour::ALL.len();
                let d = if a == HsvAction::ColourNext { 1 } else { n - 1 };
                t.colour = BlockColour::ALL[(t.colour.index() + d) % n];
                t.range = 0;
            }
            HsvAction::RangeNext => {
                let n = self
                    .vision
                    .colors
                    .as_ref()
                    .map_or(1, |c| c.ranges(self.hsv.colour).len().max(1));
                self.hsv.range = (self.hsv.range + 1) % n;
            }
            HsvAction::Move(dx, dy) | HsvAction::Nudge(dx, dy) => {
                let s = if matches!(a, HsvAction::Move(..)) {
                    CROSSHAIR_STEP_PX
                } else {
                    1.0
                };
                t.crosshair = [
                    (t.crosshair[0] + f64::from(dx) * s).clamp(0.0, f64::from(size.0) - 1.0),
                    (t.crosshair[1] + f64::from(dy) * s).clamp(0.0, f64::from(size.1) - 1.0),
                ];
            }
            HsvAction::Lower | HsvAction::Raise => {
                let b = t.bound;
                let d = if a == HsvAction::Raise { step } else { -step };
                self.edit_range(|r| move_bound(r, b, d));
            }
            HsvAction::TakePixel => match self.hsv_under_crosshair() {
                Some(hsv) => {
                    self.edit_range(|r| take_in(r, hsv));
                    let name = self.hsv.colour;
                    self.hsv_note(
                        LogLevel::Info,
                        format!("{name} now takes in HSV {} {} {}", hsv[0], hsv[1], hsv[2]),
                    );
                }
                None => self.hsv_note(LogLevel::Warn, "no frame under the crosshair yet"),
            },
            HsvAction::Revert => {
                let colour = self.hsv.colour;
                let saved = self
                    .vision
                    .saved_colors
                    .as_ref()
                    .and_then(|s| s.colors.get(&colour).cloned());
                if let (Some(spec), Some(colors)) = (saved, self.vision.colors.as_mut()) {
                    Arc::make_mut(colors).colors.insert(colour, spec);
                    self.vision.revision += 1;
                    self.hsv.range = 0;
                    self.hsv_note(
                        LogLevel::Info,
                        format!("{colour}: back to the saved thresholds"),
                    );
                }
            }
            HsvAction::Save => {
                return match &self.vision.colors {
                    Some(c) => vec![Effect::SaveColors {
                        path: self.vision.colors_path(),
                        colors: c.clone(),
                    }],
                    None => {
                        let why = self
                            .vision
                            .colors_error
                            .as_ref()
                            .map(ToString::to_string)
                            .unwrap_or_default();
                        self.hsv_note(LogLevel::Warn, format!("nothing to save: {why}"));
                        Vec::new()
                    }
                };
            }
        }
        Vec::new()
    }

    /// A save of `colors.toml` finished.
    pub(super) fn colors_saved(
        &mut self,
        path: PathBuf,
        result: Result<Arc<ColorsConfig>, FileError>,
    ) {
        match result {
            Ok(c) => {
                self.vision.saved_colors = Some(c);
                self.hsv_note(LogLevel::Info, format!("saved {}", path.display()));
            }
            Err(e) => self.hsv_note(LogLevel::Error, format!("not saved: {e}")),
        }
    }

    /// The crosshair follows the mouse over either picture (paper Fig. 2).
    pub(super) fn hsv_mouse(&mut self, m: MouseEvent) {
        if !matches!(
            m.kind,
            MouseEventKind::Moved
                | MouseEventKind::Down(MouseButton::Left)
                | MouseEventKind::Drag(MouseButton::Left)
        ) {
            return;
        }
        let size = self.frame_size();
        let l = layout::hsv(
            layout::chrome(self.area).body,
            self.picture_px(),
            self.graphics.cell_px(),
        );
        let p = layout::cell_to_px(l.frame, m.column, m.row, size)
            .or_else(|| layout::cell_to_px(l.mask, m.column, m.row, size));
        if let Some(p) = p {
            self.hsv.crosshair = p;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bounds_move_wrap_and_clamp() {
        let mut r = HsvRange {
            lo: [175, 90, 60],
            hi: [6, 255, 255],
        };
        move_bound(&mut r, 0, 10);
        assert_eq!(r.lo[0], 5, "hue wraps");
        move_bound(&mut r, 1, -10);
        assert_eq!(r.hi[0], 176);
        move_bound(&mut r, 3, 20);
        assert_eq!(r.hi[1], 255, "saturation stops at 255");
        move_bound(&mut r, 2, 500);
        assert_eq!(r.lo[1], 255, "lo stops at hi");
        move_bound(&mut r, 4, -100);
        assert_eq!(r.lo[2], 0);
        assert_eq!(bound_value(&r, 5), 255);
    }

    #[test]
    fn taking_in_a_pixel_widens_the_nearer_side() {
        let mut r = HsvRange {
            lo: [100, 80, 60],
            hi: [130, 255, 255],
        };
        take_in(&mut r, [95, 70, 200]);
        assert_eq!((r.lo, r.hi), ([95, 70, 60], [130, 255, 255]));
        take_in(&mut r, [140, 100, 100]);
        assert_eq!(r.hi[0], 140);
        let mut red = HsvRange {
            lo: [175, 90, 60],
            hi: [6, 255, 255],
        };
        take_in(&mut red, [170, 100, 100]);
        assert_eq!(red.lo[0], 170, "wrapping range widens downwards");
        take_in(&mut red, [3, 100, 100]);
        assert_eq!((red.lo[0], red.hi[0]), (170, 6), "already inside");
    }
}
