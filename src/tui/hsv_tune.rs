//! The HSV screen's state: which colour, which of its ranges and which of the six bounds the
//! arrow keys move, by how much, and where the crosshair is. The thresholds being tuned are
//! the console's own (so the vision screen's detections follow the tuning at once); saving
//! writes them to `colors.toml`, keeping the file's comments.

use super::ctx::Ctx;
use super::feeds::Feeds;
use super::keys::HsvAction;
use super::layout;
use super::msg::{Effect, FileError, LogLevel};
use super::outcome::Outcome;
use super::vision_setup::VisionSetup;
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
#[derive(Debug, Clone, PartialEq)]
pub struct HsvScreen {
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

impl Default for HsvScreen {
    fn default() -> Self {
        HsvScreen {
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

impl HsvScreen {
    fn note(&mut self, out: &mut Outcome, level: LogLevel, text: impl Into<String>) {
        let text = text.into();
        out.log(level, text.clone());
        self.note = Some((level, text));
    }

    /// The range being tuned, in the thresholds in use.
    pub fn range_in<'a>(&self, vision: &'a VisionSetup) -> Option<&'a HsvRange> {
        let c = vision.colors.as_ref()?;
        c.ranges(self.colour).get(self.range)
    }

    /// The HSV value under the crosshair in the latest frame.
    pub fn under_crosshair(&self, feeds: &Feeds) -> Option<[u8; 3]> {
        hsv_at(feeds.frame()?, self.crosshair[0], self.crosshair[1])
    }

    /// Changes the range being tuned in the thresholds in use (so detection follows at once).
    fn edit_range(&self, vision: &mut VisionSetup, edit: impl FnOnce(&mut HsvRange)) {
        let Some(colors) = vision.colors.as_mut() else {
            return;
        };
        let c: &mut ColorsConfig = Arc::make_mut(colors);
        if let Some(r) = c
            .colors
            .get_mut(&self.colour)
            .and_then(|s| s.ranges.get_mut(self.range))
        {
            edit(r);
            vision.revision += 1;
        }
    }

    /// Carries out an HSV key; the thresholds tuned are the console's own.
    pub fn update(&mut self, a: HsvAction, ctx: &Ctx<'_>, vision: &mut VisionSetup) -> Outcome {
        let mut out = Outcome::none();
        let size = ctx.feeds.frame_size();
        let step = i32::from(BOUND_STEPS[self.step_index]);
        match a {
            HsvAction::BoundPrev => self.bound = (self.bound + 5) % 6,
            HsvAction::BoundNext => self.bound = (self.bound + 1) % 6,
            HsvAction::StepSmaller => self.step_index = self.step_index.saturating_sub(1),
            HsvAction::StepLarger => {
                self.step_index = (self.step_index + 1).min(BOUND_STEPS.len() - 1)
            }
            HsvAction::ColourNext | HsvAction::ColourPrev => {
                let n = BlockColour::ALL.len();
                let d = if a == HsvAction::ColourNext { 1 } else { n - 1 };
                self.colour = BlockColour::ALL[(self.colour.index() + d) % n];
                self.range = 0;
            }
            HsvAction::RangeNext => {
                let n = vision
                    .colors
                    .as_ref()
                    .map_or(1, |c| c.ranges(self.colour).len().max(1));
                self.range = (self.range + 1) % n;
            }
            HsvAction::Move(dx, dy) | HsvAction::Nudge(dx, dy) => {
                let s = if matches!(a, HsvAction::Move(..)) {
                    CROSSHAIR_STEP_PX
                } else {
                    1.0
                };
                self.crosshair = [
                    (self.crosshair[0] + f64::from(dx) * s).clamp(0.0, f64::from(size.0) - 1.0),
                    (self.crosshair[1] + f64::from(dy) * s).clamp(0.0, f64::from(size.1) - 1.0),
                ];
            }
            HsvAction::Lower | HsvAction::Raise => {
                let b = self.bound;
                let d = if a == HsvAction::Raise { step } else { -step };
                self.edit_range(vision, |r| move_bound(r, b, d));
            }
            HsvAction::TakePixel => match self.under_crosshair(ctx.feeds) {
                Some(hsv) => {
                    self.edit_range(vision, |r| take_in(r, hsv));
                    let name = self.colour;
                    self.note(
                        &mut out,
                        LogLevel::Info,
                        format!("{name} now takes in HSV {} {} {}", hsv[0], hsv[1], hsv[2]),
                    );
                }
                None => self.note(&mut out, LogLevel::Warn, "no frame under the crosshair yet"),
            },
            HsvAction::Revert => {
                let colour = self.colour;
                let saved = vision
                    .saved_colors
                    .as_ref()
                    .and_then(|s| s.colors.get(&colour).cloned());
                if let (Some(spec), Some(colors)) = (saved, vision.colors.as_mut()) {
                    Arc::make_mut(colors).colors.insert(colour, spec);
                    vision.revision += 1;
                    self.range = 0;
                    self.note(
                        &mut out,
                        LogLevel::Info,
                        format!("{colour}: back to the saved thresholds"),
                    );
                }
            }
            HsvAction::Save => match &vision.colors {
                Some(c) => out.push(Effect::SaveColors {
                    path: vision.colors_path(),
                    colors: c.clone(),
                }),
                None => {
                    let why = vision
                        .colors_error
                        .as_ref()
                        .map(ToString::to_string)
                        .unwrap_or_default();
                    self.note(&mut out, LogLevel::Warn, format!("nothing to save: {why}"));
                }
            },
        }
        out
    }

    /// A save of `colors.toml` finished: what was written is the saved copy now.
    pub fn on_saved(
        &mut self,
        path: PathBuf,
        result: Result<Arc<ColorsConfig>, FileError>,
        vision: &mut VisionSetup,
    ) -> Outcome {
        let mut out = Outcome::none();
        match result {
            Ok(c) => {
                vision.saved_colors = Some(c);
                self.note(
                    &mut out,
                    LogLevel::Info,
                    format!("saved {}", path.display()),
                );
            }
            Err(e) => self.note(&mut out, LogLevel::Error, format!("not saved: {e}")),
        }
        out
    }

    /// The crosshair follows the mouse over either picture (paper Fig. 2).
    pub fn on_mouse(&mut self, m: MouseEvent, ctx: &Ctx<'_>) {
        if !matches!(
            m.kind,
            MouseEventKind::Moved
                | MouseEventKind::Down(MouseButton::Left)
                | MouseEventKind::Drag(MouseButton::Left)
        ) {
            return;
        }
        let f = ctx.feeds;
        let size = f.frame_size();
        let l = layout::hsv(
            layout::chrome(f.area).body,
            f.picture_px(),
            f.graphics.cell_px(),
        );
        let p = layout::cell_to_px(l.frame, m.column, m.row, size)
            .or_else(|| layout::cell_to_px(l.mask, m.column, m.row, size));
        if let Some(p) = p {
            self.crosshair = p;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tui::test_feeds::{feeds, keys};
    use std::path::Path;

    fn shipped() -> VisionSetup {
        VisionSetup::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("calibration"))
    }

    #[test]
    fn keys_tune_the_thresholds_in_use_and_enter_saves_them() {
        let f = feeds(None);
        let mut vision = shipped();
        let mut h = HsvScreen::default();
        let red = *h.range_in(&vision).unwrap();
        let rev = vision.revision;
        assert_eq!(
            h.update(HsvAction::Raise, &keys(&f), &mut vision),
            Outcome::none()
        );
        assert_eq!(h.range_in(&vision).unwrap().lo[0], (red.lo[0] + 1) % 180);
        assert!(vision.revision > rev && vision.colors_unsaved());
        h.update(HsvAction::BoundNext, &keys(&f), &mut vision);
        h.update(HsvAction::StepLarger, &keys(&f), &mut vision);
        h.update(HsvAction::Lower, &keys(&f), &mut vision);
        assert_eq!(h.range_in(&vision).unwrap().hi[0], (red.hi[0] + 175) % 180);
        let out = h.update(HsvAction::Revert, &keys(&f), &mut vision);
        assert_eq!(*h.range_in(&vision).unwrap(), red);
        assert_eq!(out.texts(), vec!["red: back to the saved thresholds"]);
        let out = h.update(HsvAction::Save, &keys(&f), &mut vision);
        let [Effect::SaveColors { path, .. }] = out.effects.as_slice() else {
            panic!("{out:?}")
        };
        assert_eq!(path, &vision.colors_path());
    }

    #[test]
    fn no_frame_no_pixel_and_the_crosshair_stays_on_the_frame() {
        let f = feeds(None);
        let mut vision = shipped();
        let mut h = HsvScreen::default();
        let out = h.update(HsvAction::TakePixel, &keys(&f), &mut vision);
        assert_eq!(out.texts(), vec!["no frame under the crosshair yet"]);
        assert_eq!(h.note.as_ref().map(|n| n.0), Some(LogLevel::Warn));
        for _ in 0..100 {
            h.update(HsvAction::Move(1, -1), &keys(&f), &mut vision);
        }
        assert_eq!(h.crosshair, [639.0, 0.0]);
    }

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
