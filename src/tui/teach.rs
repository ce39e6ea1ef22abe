//! The teach screen's state: the path being taught (its waypoints, the selected one, whether
//! it changed since it was saved), the name prompt for saving and loading, and the replay
//! settings. Recording takes the arm's present joints and grip (on a real arm torque can be
//! off and the arm moved by hand; on the simulator it is jogged). Paths are files
//! `NAME.toml` in the `paths` folder of the calibration directory. The name prompt is in
//! [`super::teach_prompt`]; the replay itself runs in the control loop (the pilot), and what
//! it reports is kept in [`super::teach_replay`].

use super::ctx::Ctx;
use super::keymap;
use super::keys::{Binding, TeachAction};
use super::msg::LogLevel;
use super::outcome::Outcome;
use super::replay_view::ReplayView;
use super::teach_prompt::{NamePrompt, PromptKind};
use crate::autonomy::teach::{GripState, ReplaySpeed, TaughtPath, Waypoint};
use crate::config::ArmConfig;
use crate::kinematics::{Joint, JointVector};
use std::path::{Path, PathBuf};

/// The teach screen's state.
#[derive(Debug, Clone)]
pub struct TeachScreen {
    /// The path being taught (its name is empty until it is saved or loaded).
    pub path: TaughtPath,
    /// The selected waypoint.
    pub selected: usize,
    /// Changed since it was last saved or loaded.
    pub dirty: bool,
    /// The file it was last saved to or loaded from.
    pub file: Option<PathBuf>,
    /// The name prompt, while open.
    pub prompt: Option<NamePrompt>,
    /// Speed of the next replay.
    pub speed: ReplaySpeed,
    /// The next replay loops until stopped.
    pub looped: bool,
    /// The replay under way or the last one.
    pub replay: Option<ReplayView>,
    /// The last hint or refusal.
    pub note: Option<(LogLevel, String)>,
    /// `n` was pressed once with unsaved waypoints.
    pub confirm_new: bool,
    /// Each joint's no-load speed, rad/s (for the planned path).
    pub max_speed_rad_s: JointVector,
    /// Grip angles open and closed, radians.
    pub grip_rad: (f64, f64),
    /// Where paths are saved: `paths` in the calibration directory.
    paths_dir: PathBuf,
}

impl TeachScreen {
    /// An empty path, slow single replays, paths saved in `paths_dir`.
    pub fn new(arm: &ArmConfig, paths_dir: PathBuf) -> Self {
        TeachScreen {
            path: TaughtPath {
                name: String::new(),
                waypoints: Vec::new(),
            },
            selected: 0,
            dirty: false,
            file: None,
            prompt: None,
            speed: ReplaySpeed::Slow,
            looped: false,
            replay: None,
            note: None,
            confirm_new: false,
            max_speed_rad_s: arm.max_speed_rad_s(),
            grip_rad: (
                arm.gripper.open_deg.to_radians(),
                arm.gripper.closed_deg.to_radians(),
            ),
            paths_dir,
        }
    }

    /// Where taught paths are saved.
    pub fn paths_dir(&self) -> &Path {
        &self.paths_dir
    }

    /// Saves paths in `dir` from now on.
    pub fn set_paths_dir(&mut self, dir: PathBuf) {
        self.paths_dir = dir;
    }

    /// The name shown and used for the replay's CSV: the path's, or "untitled".
    pub fn shown_name(&self) -> &str {
        if self.path.name.is_empty() {
            "untitled"
        } else {
            &self.path.name
        }
    }

    /// Whether a replay is under way.
    pub fn replaying(&self) -> bool {
        self.replay.as_ref().is_some_and(ReplayView::running)
    }

    /// The grip state a waypoint records: what the gripper was told while torque is on (a
    /// block between the fingers stops them short of closed), where it is when limp.
    pub fn grip_of(&self, torque_on: bool, goal_rad: f64, present_rad: f64) -> GripState {
        let g = if torque_on { goal_rad } else { present_rad };
        let (open, closed) = self.grip_rad;
        if (g - closed).abs() < (g - open).abs() {
            GripState::Closed
        } else {
            GripState::Open
        }
    }

    /// The key tables in force: while a name is typed, only the prompt's.
    pub fn key_tables(&self) -> Vec<&'static [Binding]> {
        if self.prompt.is_some() {
            vec![keymap::TEACH_PROMPT]
        } else {
            vec![keymap::TEACH]
        }
    }

    /// Notes a hint or refusal on the screen and in the log.
    pub(super) fn say(&mut self, out: &mut Outcome, level: LogLevel, text: impl Into<String>) {
        let text = text.into();
        out.log(level, text.clone());
        self.note = Some((level, text));
    }

    /// Carries out a teach key.
    pub fn update(&mut self, a: TeachAction, ctx: &Ctx<'_>) -> Outcome {
        let mut out = Outcome::none();
        if a != TeachAction::New {
            self.confirm_new = false;
        }
        if self.prompt.is_some() {
            return self.prompt_key(a);
        }
        match a {
            TeachAction::Record | TeachAction::Rerecord => {
                return self.record(a == TeachAction::Rerecord, ctx);
            }
            TeachAction::Delete => {
                if self.path.waypoints.is_empty() {
                    self.say(&mut out, LogLevel::Warn, "no waypoint to delete");
                } else {
                    let i = self.selected.min(self.path.waypoints.len() - 1);
                    self.path.waypoints.remove(i);
                    self.selected = i.min(self.path.waypoints.len().saturating_sub(1));
                    self.dirty = true;
                    self.say(
                        &mut out,
                        LogLevel::Info,
                        format!("waypoint {} deleted", i + 1),
                    );
                }
            }
            TeachAction::SelectPrev => self.selected = self.selected.saturating_sub(1),
            TeachAction::SelectNext => {
                let n = self.path.waypoints.len();
                self.selected = (self.selected + 1).min(n.saturating_sub(1));
            }
            TeachAction::MoveUp | TeachAction::MoveDown => {
                let n = self.path.waypoints.len();
                let i = self.selected;
                let j = if a == TeachAction::MoveUp {
                    i.checked_sub(1)
                } else {
                    Some(i + 1).filter(|j| *j < n)
                };
                if let (Some(j), true) = (j, i < n) {
                    self.path.waypoints.swap(i, j);
                    self.selected = j;
                    self.dirty = true;
                }
            }
            TeachAction::New => self.new_path(&mut out),
            TeachAction::Save | TeachAction::Load => {
                let kind = if a == TeachAction::Save {
                    PromptKind::Save
                } else {
                    PromptKind::Load
                };
                return self.open_prompt(kind);
            }
            TeachAction::ToggleSpeed => {
                self.speed = match self.speed {
                    ReplaySpeed::Slow => ReplaySpeed::Fast,
                    ReplaySpeed::Fast => ReplaySpeed::Slow,
                };
            }
            TeachAction::ToggleLoop => self.looped = !self.looped,
            TeachAction::Replay => return self.start_replay(ctx),
            TeachAction::Abort => return self.stop_replay(),
            TeachAction::Type(_)
            | TeachAction::Erase
            | TeachAction::PickPrev
            | TeachAction::PickNext
            | TeachAction::Confirm
            | TeachAction::Cancel => {}
        }
        out
    }

    fn new_path(&mut self, out: &mut Outcome) {
        if self.dirty && !self.confirm_new {
            self.confirm_new = true;
            self.say(
                out,
                LogLevel::Warn,
                "the waypoints are not saved: n again starts a new path anyway (s saves)",
            );
        } else {
            self.path = TaughtPath {
                name: String::new(),
                waypoints: Vec::new(),
            };
            self.selected = 0;
            self.dirty = false;
            self.file = None;
            self.confirm_new = false;
            self.say(out, LogLevel::Info, "new path: Enter records waypoints");
        }
    }

    fn record(&mut self, into_selected: bool, ctx: &Ctx<'_>) -> Outcome {
        let mut out = Outcome::none();
        if let Some(why) = ctx.driving.busy() {
            self.say(&mut out, LogLevel::Warn, why);
            return out;
        }
        let Some(t) = ctx.telemetry() else {
            self.say(&mut out, LogLevel::Warn, "no contact with the arm yet");
            return out;
        };
        let q = t.present_rad();
        let g = Joint::Grip.index();
        let grip = self.grip_of(t.torque_on, t.goal_rad[g], t.joints[g].position_rad);
        let w = Waypoint::from_joints(&q, grip);
        let n = self.path.waypoints.len();
        let text = if into_selected {
            if n == 0 {
                self.say(
                    &mut out,
                    LogLevel::Warn,
                    "no waypoint to re-record: Enter records one",
                );
                return out;
            }
            let i = self.selected.min(n - 1);
            // Keep the dwell the operator may have set in the file.
            let dwell_s = self.path.waypoints[i].dwell_s;
            self.path.waypoints[i] = Waypoint { dwell_s, ..w };
            format!("waypoint {} re-recorded", i + 1)
        } else {
            let at = if n == 0 {
                0
            } else {
                self.selected.min(n - 1) + 1
            };
            self.path.waypoints.insert(at, w);
            self.selected = at;
            format!("waypoint {} recorded ({} in all)", at + 1, n + 1)
        };
        self.dirty = true;
        self.say(&mut out, LogLevel::Info, text);
        out
    }
}

/// The speed's name as the screen shows it.
pub fn speed_name(s: ReplaySpeed) -> &'static str {
    match s {
        ReplaySpeed::Slow => "slow",
        ReplaySpeed::Fast => "fast",
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tui::ctx::Driving;
    use crate::tui::test_feeds::{feeds, holding, keys, limp};

    fn teach() -> TeachScreen {
        TeachScreen::new(&ArmConfig::builtin(), PathBuf::from("calibration/paths"))
    }

    #[test]
    fn the_grip_recorded_is_the_one_commanded_unless_limp() {
        let t = teach();
        let (open, closed) = t.grip_rad;
        // Closed on a block: the fingers stopped a third of the way, but closed was asked.
        let part = open + (closed - open) / 3.0;
        assert_eq!(t.grip_of(true, closed, part), GripState::Closed);
        assert_eq!(t.grip_of(false, closed, part), GripState::Open);
        assert_eq!(t.grip_of(false, open, closed - 0.01), GripState::Closed);
    }

    #[test]
    fn waypoints_are_recorded_after_the_selected_one_and_edited() {
        let f = feeds(Some(holding()));
        let mut t = teach();
        for _ in 0..3 {
            t.update(TeachAction::Record, &keys(&f));
        }
        assert_eq!((t.path.waypoints.len(), t.selected, t.dirty), (3, 2, true));
        assert_eq!(
            t.note.as_ref().map(|n| n.1.as_str()),
            Some("waypoint 3 recorded (3 in all)")
        );
        let q = f
            .telemetry
            .as_ref()
            .map(|t| t.present_rad())
            .unwrap_or_default();
        assert_eq!(
            t.path.waypoints[0],
            Waypoint::from_joints(&q, GripState::Open)
        );
        t.update(TeachAction::MoveUp, &keys(&f));
        assert_eq!(t.selected, 1);
        let out = t.update(TeachAction::Delete, &keys(&f));
        assert_eq!(out.texts(), vec!["waypoint 2 deleted"]);
        assert_eq!((t.path.waypoints.len(), t.selected), (2, 1));
        // n asks once before it drops unsaved waypoints.
        t.update(TeachAction::New, &keys(&f));
        assert_eq!(t.path.waypoints.len(), 2);
        t.update(TeachAction::New, &keys(&f));
        assert!(t.path.waypoints.is_empty() && !t.dirty);
    }

    #[test]
    fn nothing_is_recorded_while_a_task_drives_or_without_the_arm() {
        let f = feeds(Some(holding()));
        let mut t = teach();
        let out = t.update(
            TeachAction::Record,
            &f.ctx(Driving::Task(crate::sim::TaskId::PickPlace)),
        );
        assert!(out.texts()[0].contains("Esc on the Tasks screen"));
        let none = feeds(None);
        t.update(TeachAction::Record, &keys(&none));
        assert!(t.path.waypoints.is_empty());
        let limp = feeds(Some(limp()));
        let out = t.update(TeachAction::Rerecord, &keys(&limp));
        assert_eq!(
            out.texts(),
            vec!["no waypoint to re-record: Enter records one"]
        );
    }
}
