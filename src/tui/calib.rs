//! The camera calibration wizard (paper eq. 2 and the camera-to-world fit):
//!
//! 1. **RGB**: the live colour frame; the operator puts the crosshair on four board points and
//!    takes each with Enter. The crosshair starts where the calibration in use puts each
//!    board corner, so a camera that has barely moved needs only a nudge.
//! 2. **Depth**: the depth frame, contrast stretched around the board (the paper enhanced it
//!    6 times), and the same four points. The crosshair starts where the registration in use
//!    maps each RGB point. The depth of each point is that of the nearest surface around it.
//! 3. **World**: the points' world coordinates (the board corners from `colors.toml` unless
//!    edited), the solution and each point's residual in mm; accept saves `camera.toml`
//!    atomically, redo picks the points again.
//! 4. **Check**: the world coordinates under the crosshair, live, through the new calibration.

use super::app::{App, Effect, LogLevel};
use super::keymap;
use super::keys::{Binding, CalibAction};
use super::layout;
use super::msg::FileError;
use super::screen::Screen;
use super::vision_setup::VisionSetup;
use crate::vision::pick::{rgb_to_depth_px, surface_depth_raw};
use crate::vision::{CalibrationError, CalibrationInput, CameraCalibration, Intrinsics};
use crossterm::event::{MouseButton, MouseEvent, MouseEventKind};
use std::path::PathBuf;

/// Points the wizard asks for.
pub const POINTS: usize = 4;
/// Crosshair steps offered by `,`/`.`, pixels.
pub const CROSSHAIR_STEPS_PX: [f64; 3] = [1.0, 4.0, 16.0];
/// Depth contrast gains offered by `[`/`]`, grey levels per raw unit.
pub const DEPTH_GAINS: [f64; 6] = [1.0, 2.0, 4.0, 6.0, 10.0, 16.0];
/// Pixels around a depth point whose nearest surface gives its depth.
pub const DEPTH_RADIUS_PX: u32 = 4;
/// Names of the default points (the board corners as the camera sees them).
pub const POINT_NAMES: [&str; POINTS] = ["top left", "top right", "bottom right", "bottom left"];

/// Where the wizard is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CalibStep {
    /// Picking the points in the colour frame.
    Rgb,
    /// Picking them in the depth frame.
    Depth,
    /// World coordinates, solution, accept or redo.
    World,
    /// Saved: world coordinates under the crosshair.
    Check,
}

/// The wizard's state.
#[derive(Debug, Clone)]
pub struct CalibWizard {
    /// Step.
    pub step: CalibStep,
    /// Crosshair, pixels of the frame shown.
    pub crosshair: [f64; 2],
    /// Index into [`CROSSHAIR_STEPS_PX`].
    pub step_index: usize,
    /// Points taken in the colour frame.
    pub rgb_px: Vec<[f64; 2]>,
    /// Points taken in the depth frame.
    pub depth_px: Vec<[f64; 2]>,
    /// Raw depth of each depth point.
    pub depth_raw: Vec<f64>,
    /// World coordinates of the points, mm.
    pub world_mm: [[f64; 3]; POINTS],
    /// Selected point (world step).
    pub row: usize,
    /// Selected coordinate, 0-2 (world step).
    pub field: usize,
    /// Text typed into the selected coordinate.
    pub editing: Option<String>,
    /// The solution from the points, or why there is none.
    pub solution: Option<Result<Box<CameraCalibration>, CalibrationError>>,
    /// Index into [`DEPTH_GAINS`].
    pub gain_index: usize,
    /// Where the accepted calibration was saved.
    pub saved_to: Option<PathBuf>,
    /// The last hint or refusal.
    pub note: Option<(LogLevel, String)>,
    /// The points of the last round, where redo starts the crosshair.
    prev_rgb: Vec<[f64; 2]>,
    prev_depth: Vec<[f64; 2]>,
}

impl Default for CalibWizard {
    fn default() -> Self {
        CalibWizard {
            step: CalibStep::Rgb,
            crosshair: [320.0, 240.0],
            step_index: 1,
            rgb_px: Vec::new(),
            depth_px: Vec::new(),
            depth_raw: Vec::new(),
            world_mm: VisionSetup::empty(PathBuf::new()).board_corners_mm(),
            row: 0,
            field: 0,
            editing: None,
            solution: None,
            gain_index: 3,
            saved_to: None,
            note: None,
            prev_rgb: Vec::new(),
            prev_depth: Vec::new(),
        }
    }
}

fn clamp_px(p: [f64; 2], size: (u32, u32)) -> [f64; 2] {
    [
        p[0].round().clamp(0.0, f64::from(size.0.max(1) - 1)),
        p[1].round().clamp(0.0, f64::from(size.1.max(1) - 1)),
    ]
}

impl CalibWizard {
    /// Depth contrast, grey levels per raw unit.
    pub fn gain(&self) -> f64 {
        DEPTH_GAINS[self.gain_index]
    }

    /// The crosshair step, pixels.
    pub fn step_px(&self) -> f64 {
        CROSSHAIR_STEPS_PX[self.step_index]
    }

    /// Whether the picture is the depth frame.
    pub fn shows_depth(&self) -> bool {
        self.step == CalibStep::Depth
    }

    /// Whether a crosshair is shown and moved.
    pub fn has_crosshair(&self) -> bool {
        self.step != CalibStep::World
    }

    /// The key tables of the step.
    pub fn key_tables(&self) -> Vec<&'static [Binding]> {
        match (self.step, &self.editing) {
            // Taking points first: a narrow status line drops the last keys.
            (CalibStep::Rgb, _) => vec![keymap::CALIB_PICK, keymap::CALIB_CROSSHAIR],
            (CalibStep::Depth, _) => vec![
                keymap::CALIB_PICK,
                keymap::CALIB_DEPTH,
                keymap::CALIB_CROSSHAIR,
            ],
            (CalibStep::World, None) => vec![keymap::CALIB_WORLD],
            (CalibStep::World, Some(_)) => vec![keymap::CALIB_EDIT],
            (CalibStep::Check, _) => vec![keymap::CALIB_CHECK, keymap::CALIB_CROSSHAIR],
        }
    }

    /// Starts over: no points, the board corners as world points.
    pub fn restart(&mut self, vision: &VisionSetup, size: (u32, u32)) {
        let keep = (self.step_index, self.gain_index);
        *self = CalibWizard {
            world_mm: vision.board_corners_mm(),
            step_index: keep.0,
            gain_index: keep.1,
            ..CalibWizard::default()
        };
        self.place_crosshair(vision, size);
    }

    /// Puts the crosshair where the next point probably is.
    pub fn place_crosshair(&mut self, vision: &VisionSetup, size: (u32, u32)) {
        let centre = [f64::from(size.0) / 2.0, f64::from(size.1) / 2.0];
        let guess = match self.step {
            CalibStep::Rgb => {
                let i = self.rgb_px.len().min(POINTS - 1);
                self.prev_rgb.get(i).copied().or_else(|| {
                    vision
                        .calib
                        .as_ref()
                        .and_then(|c| c.world_to_pixel(self.world_mm[i]))
                })
            }
            CalibStep::Depth => {
                let i = self.depth_px.len().min(POINTS - 1);
                self.prev_depth.get(i).copied().or_else(|| {
                    let c = vision.calib.as_ref()?;
                    rgb_to_depth_px(c, *self.rgb_px.get(i)?)
                })
            }
            CalibStep::World | CalibStep::Check => None,
        };
        self.crosshair = clamp_px(guess.unwrap_or(centre), size);
    }

    fn solve(&mut self, vision: &VisionSetup, source: &str) {
        let intrinsics = vision
            .calib
            .as_ref()
            .map_or(Intrinsics::KINECT, |c| c.intrinsics);
        let input = CalibrationInput {
            intrinsics,
            registration_pairs: self
                .depth_px
                .iter()
                .copied()
                .zip(self.rgb_px.iter().copied())
                .collect(),
            world_points: (0..self.rgb_px.len().min(self.depth_raw.len()))
                .map(|i| (self.rgb_px[i], self.depth_raw[i], self.world_mm[i]))
                .collect(),
            made_from: format!(
                "armlab console calibration wizard: {POINTS} points picked by the operator in the RGB and depth frames of {source}; world points {}",
                self.world_mm
                    .iter()
                    .map(|w| format!("({:.1}, {:.1}, {:.1})", w[0], w[1], w[2]))
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
            made_at: None,
            use_extrinsics: None,
        };
        self.solution = Some(CameraCalibration::solve(&input).map(Box::new));
    }
}

impl App {
    fn camera_source(&self) -> String {
        self.camera
            .as_ref()
            .map_or_else(|| "the camera".to_string(), |c| c.source.clone())
    }

    fn calib_note(&mut self, level: LogLevel, text: impl Into<String>) {
        let text = text.into();
        if level > LogLevel::Info {
            self.log(level, text.clone());
        }
        self.calib.note = Some((level, text));
    }

    /// Carries out a wizard key.
    pub(super) fn act_calib(&mut self, a: CalibAction) -> Vec<Effect> {
        let size = self.frame_size();
        let w = &mut self.calib;
        match a {
            CalibAction::Move(dx, dy) | CalibAction::Nudge(dx, dy) => {
                let step = if matches!(a, CalibAction::Move(..)) {
                    w.step_px()
                } else {
                    1.0
                };
                let p = [
                    w.crosshair[0] + f64::from(dx) * step,
                    w.crosshair[1] + f64::from(dy) * step,
                ];
                w.crosshair = clamp_px(p, size);
            }
            CalibAction::StepSmaller => w.step_index = w.step_index.saturating_sub(1),
            CalibAction::StepLarger => {
                w.step_index = (w.step_index + 1).min(CROSSHAIR_STEPS_PX.len() - 1)
            }
            CalibAction::GainDown => w.gain_index = w.gain_index.saturating_sub(1),
            CalibAction::GainUp => w.gain_index = (w.gain_index + 1).min(DEPTH_GAINS.len() - 1),
            CalibAction::Mark => self.calib_mark(),
            CalibAction::Unmark => self.calib_unmark(),
            CalibAction::Restart => {
                self.calib.restart(&self.vision, size);
                self.calib_note(LogLevel::Info, "started over");
            }
            CalibAction::RowPrev => w.row = w.row.saturating_sub(1),
            CalibAction::RowNext => w.row = (w.row + 1).min(POINTS - 1),
            CalibAction::FieldPrev => w.field = w.field.saturating_sub(1),
            CalibAction::FieldNext => w.field = (w.field + 1).min(2),
            CalibAction::Edit => w.editing = Some(String::new()),
            CalibAction::Type(c) => {
                if let Some(t) = &mut w.editing {
                    if t.len() < 12 {
                        t.push(c);
                    }
                }
            }
            CalibAction::Erase => {
                if let Some(t) = &mut w.editing {
                    t.pop();
                }
            }
            CalibAction::Cancel => w.editing = None,
            CalibAction::Commit => self.calib_commit(),
            CalibAction::Accept => return self.calib_accept(),
            CalibAction::Redo => {
                let w = &mut self.calib;
                w.prev_rgb = std::mem::take(&mut w.rgb_px);
                w.prev_depth = std::mem::take(&mut w.depth_px);
                w.depth_raw.clear();
                w.solution = None;
                w.step = CalibStep::Rgb;
                w.place_crosshair(&self.vision, size);
                self.calib_note(LogLevel::Info, "pick the points again");
            }
        }
        Vec::new()
    }

    fn calib_mark(&mut self) {
        let size = self.frame_size();
        let p = self.calib.crosshair;
        match self.calib.step {
            CalibStep::Rgb => {
                self.calib.rgb_px.push(p);
                if self.calib.rgb_px.len() == POINTS {
                    self.calib.step = CalibStep::Depth;
                    self.calib_note(
                        LogLevel::Info,
                        "now the same points in the depth frame, in the same order",
                    );
                }
            }
            CalibStep::Depth => {
                let frame = self.camera.as_ref().and_then(|c| c.frame.clone());
                let Some(frame) = frame else {
                    self.calib_note(LogLevel::Warn, "no camera frame yet: wait for the picture");
                    return;
                };
                let Some(raw) = surface_depth_raw(&frame, p[0], p[1], DEPTH_RADIUS_PX) else {
                    self.calib_note(
                        LogLevel::Warn,
                        format!(
                            "no depth reading around ({:.0}, {:.0}): put the crosshair on the board",
                            p[0], p[1]
                        ),
                    );
                    return;
                };
                self.calib.depth_px.push(p);
                self.calib.depth_raw.push(raw);
                if self.calib.depth_px.len() == POINTS {
                    self.calib.step = CalibStep::World;
                    let source = self.camera_source();
                    self.calib.solve(&self.vision, &source);
                    self.calib_note(
                        LogLevel::Info,
                        "check the world coordinates and the residuals; a accepts, r redoes",
                    );
                }
            }
            CalibStep::World | CalibStep::Check => return,
        }
        self.calib.place_crosshair(&self.vision, size);
    }

    fn calib_unmark(&mut self) {
        let size = self.frame_size();
        let w = &mut self.calib;
        match w.step {
            CalibStep::Rgb => {
                w.rgb_px.pop();
            }
            CalibStep::Depth if w.depth_px.is_empty() => {
                w.rgb_px.pop();
                w.step = CalibStep::Rgb;
            }
            CalibStep::Depth => {
                w.depth_px.pop();
                w.depth_raw.pop();
            }
            CalibStep::World | CalibStep::Check => return,
        }
        w.place_crosshair(&self.vision, size);
    }

    fn calib_commit(&mut self) {
        let Some(text) = self.calib.editing.clone() else {
            return;
        };
        if text.is_empty() {
            self.calib.editing = None;
            return;
        }
        match text.parse::<f64>() {
            Ok(v) if v.is_finite() => {
                let (r, f) = (self.calib.row, self.calib.field);
                self.calib.world_mm[r][f] = v;
                self.calib.editing = None;
                let source = self.camera_source();
                self.calib.solve(&self.vision, &source);
            }
            _ => self.calib_note(
                LogLevel::Warn,
                format!("\"{text}\" is not a number of millimetres; type it again"),
            ),
        }
    }

    fn calib_accept(&mut self) -> Vec<Effect> {
        match &self.calib.solution {
            Some(Ok(c)) => vec![Effect::SaveCamera {
                path: self.vision.camera_path(),
                calib: c.clone(),
            }],
            Some(Err(e)) => {
                let e = format!("cannot accept: {e}. Press r to pick the points again");
                self.calib_note(LogLevel::Warn, e);
                Vec::new()
            }
            None => Vec::new(),
        }
    }

    /// A save of `camera.toml` finished.
    pub(super) fn calib_saved(
        &mut self,
        path: PathBuf,
        result: Result<Box<CameraCalibration>, FileError>,
    ) {
        match result {
            Ok(c) => {
                let text = format!(
                    "saved {}: affine RMS {:.2} mm, pose RMS {:.2} mm, registration RMS {:.2} px; the detector now uses it",
                    path.display(),
                    c.extrinsics.affine.rms_mm,
                    c.extrinsics.pnp.rms_mm,
                    c.registration.rms_px
                );
                self.vision.set_calibration(*c);
                self.calib.step = CalibStep::Check;
                self.calib.saved_to = Some(path);
                self.say(LogLevel::Info, text.clone());
                self.calib.note = Some((LogLevel::Info, text));
            }
            Err(e) => self.calib_note(LogLevel::Error, format!("not saved: {e}")),
        }
    }

    /// A click or drag on the picture or the loupe moves the crosshair there.
    pub(super) fn calib_mouse(&mut self, m: MouseEvent) {
        if !self.calib.has_crosshair()
            || !matches!(
                m.kind,
                MouseEventKind::Down(MouseButton::Left) | MouseEventKind::Drag(MouseButton::Left)
            )
        {
            return;
        }
        let size = self.frame_size();
        let cell = self.graphics.cell_px();
        let l = layout::calibrate(layout::chrome(self.area).body, self.picture_px(), cell);
        let across = layout::loupe_across_px(l.loupe, cell, self.graphics.mode.is_text());
        let p = layout::cell_to_px(l.picture, m.column, m.row, size).or_else(|| {
            layout::loupe_cell_to_px(l.loupe, m.column, m.row, self.calib.crosshair, across, cell)
        });
        if let Some(p) = p {
            self.calib.crosshair = clamp_px(p, size);
        }
    }

    /// Whether the calibration screen is shown.
    pub fn on_calibrate(&self) -> bool {
        self.screen == Screen::Calibrate
    }
}
