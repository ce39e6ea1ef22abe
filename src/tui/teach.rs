//! The teach screen's state: the path being taught (its waypoints, the selected one, whether
//! it changed since it was saved), the name prompt for saving and loading, and the replay
//! settings. Recording takes the arm's present joints and grip (on a real arm torque can be
//! off and the arm moved by hand; on the simulator it is jogged). Paths are files
//! `NAME.toml` in the `paths` folder of the calibration directory. The replay itself runs in
//! the control loop (the pilot); what it reports is kept in [`super::teach_replay`].

use super::app::{App, Effect, LogLevel};
use super::keys::TeachAction;
use super::msg::FileError;
use super::saved_paths::ListPathsError;
use super::teach_replay::ReplayView;
use crate::autonomy::pilot::{PilotRequest, ReplayRequest};
use crate::autonomy::teach::{GripState, ReplaySpeed, TaughtPath, Waypoint};
use crate::config::ArmConfig;
use crate::kinematics::{Joint, JointVector};
use std::path::PathBuf;

/// Longest path name, characters.
pub const MAX_NAME_CHARS: usize = 40;

/// What the name prompt is for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PromptKind {
    /// Save under the name.
    Save,
    /// Load the path of that name.
    Load,
}

/// The name prompt.
#[derive(Debug, Clone)]
pub struct NamePrompt {
    /// Save or load.
    pub kind: PromptKind,
    /// The name typed so far.
    pub text: String,
    /// Saved paths' names, once listed.
    pub names: Vec<String>,
    /// Why the saved paths could not be listed.
    pub list_error: Option<ListPathsError>,
    /// Which saved name ↑/↓ last put in.
    pub pick: Option<usize>,
    /// Loading would drop unsaved waypoints: Enter again to go on.
    pub confirm_discard: bool,
}

/// The teach screen's state.
#[derive(Debug, Clone)]
pub struct Teacher {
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
}

impl Teacher {
    /// An empty path, slow single replays.
    pub fn new(arm: &ArmConfig) -> Self {
        Teacher {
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
        }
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
}

/// Why a typed name cannot be a path's file name.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum NameError {
    /// Nothing was typed.
    #[error("type a name first (letters, digits, - and _)")]
    Empty,
    /// More than [`MAX_NAME_CHARS`] characters.
    #[error("the name \"{name}\" is longer than {max} characters")]
    TooLong {
        /// The name typed.
        name: String,
        /// The most characters a name may have.
        max: usize,
    },
    /// A character a file name here cannot hold.
    #[error("the name \"{name}\" holds \"{found}\": use letters, digits, - and _")]
    BadChar {
        /// The name typed.
        name: String,
        /// The first character that is not a letter, a digit, `-` or `_`.
        found: char,
    },
}

/// Whether a name can be a file name here: letters, digits, `-` and `_`, 1 to 40 of them.
pub fn check_name(name: &str) -> Result<(), NameError> {
    if name.is_empty() {
        return Err(NameError::Empty);
    }
    if name.chars().count() > MAX_NAME_CHARS {
        return Err(NameError::TooLong {
            name: name.to_string(),
            max: MAX_NAME_CHARS,
        });
    }
    if let Some(found) = name
        .chars()
        .find(|c| !(c.is_ascii_alphanumeric() || *c == '-' || *c == '_'))
    {
        return Err(NameError::BadChar {
            name: name.to_string(),
            found,
        });
    }
    Ok(())
}

impl App {
    /// Where taught paths are saved: `paths` in the calibration directory.
    pub fn paths_dir(&self) -> PathBuf {
        self.vision.dir.join("paths")
    }

    pub(super) fn teach_note(&mut self, level: LogLevel, text: impl Into<String>) {
        let text = text.into();
        self.log(level, text.clone());
        self.teach.note = Some((level, text));
    }

    /// Why the arm cannot be moved from the keys now (a task or a replay drives it).
    pub fn pilot_busy(&self) -> Option<String> {
        if let Some(r) = self.tasks.run.as_ref().filter(|r| r.running()) {
            return Some(format!(
                "{} is running: Esc on the Tasks screen (F6) aborts it",
                r.task.title()
            ));
        }
        if self.teach.replaying() {
            return Some("a replay is running: Esc on the Teach screen (F2) stops it".into());
        }
        None
    }

    /// Carries out a teach key.
    pub(super) fn act_teach(&mut self, a: TeachAction) -> Vec<Effect> {
        if a != TeachAction::New {
            self.teach.confirm_new = false;
        }
        if self.teach.prompt.is_some() {
            return self.act_prompt(a);
        }
        match a {
            TeachAction::Record | TeachAction::Rerecord => {
                return self.record(a == TeachAction::Rerecord);
            }
            TeachAction::Delete => {
                let t = &mut self.teach;
                if t.path.waypoints.is_empty() {
                    self.teach_note(LogLevel::Warn, "no waypoint to delete");
                } else {
                    let i = t.selected.min(t.path.waypoints.len() - 1);
                    t.path.waypoints.remove(i);
                    t.selected = i.min(t.path.waypoints.len().saturating_sub(1));
                    t.dirty = true;
                    self.teach_note(LogLevel::Info, format!("waypoint {} deleted", i + 1));
                }
            }
            TeachAction::SelectPrev => self.teach.selected = self.teach.selected.saturating_sub(1),
            TeachAction::SelectNext => {
                let n = self.teach.path.waypoints.len();
                self.teach.selected = (self.teach.selected + 1).min(n.saturating_sub(1));
            }
            TeachAction::MoveUp | TeachAction::MoveDown => {
                let t = &mut self.teach;
                let n = t.path.waypoints.len();
                let i = t.selected;
                let j = if a == TeachAction::MoveUp {
                    i.checked_sub(1)
                } else {
                    Some(i + 1).filter(|j| *j < n)
                };
                if let (Some(j), true) = (j, i < n) {
                    t.path.waypoints.swap(i, j);
                    t.selected = j;
                    t.dirty = true;
                }
            }
            TeachAction::New => {
                if self.teach.dirty && !self.teach.confirm_new {
                    self.teach.confirm_new = true;
                    self.teach_note(
                        LogLevel::Warn,
                        "the waypoints are not saved: n again starts a new path anyway (s saves)",
                    );
                } else {
                    self.teach.path = TaughtPath {
                        name: String::new(),
                        waypoints: Vec::new(),
                    };
                    self.teach.selected = 0;
                    self.teach.dirty = false;
                    self.teach.file = None;
                    self.teach.confirm_new = false;
                    self.teach_note(LogLevel::Info, "new path: Enter records waypoints");
                }
            }
            TeachAction::Save | TeachAction::Load => {
                let kind = if a == TeachAction::Save {
                    PromptKind::Save
                } else {
                    PromptKind::Load
                };
                if kind == PromptKind::Save && self.teach.path.waypoints.is_empty() {
                    self.teach_note(
                        LogLevel::Warn,
                        "nothing to save: record a waypoint first (Enter)",
                    );
                    return Vec::new();
                }
                self.teach.prompt = Some(NamePrompt {
                    kind,
                    text: if kind == PromptKind::Save {
                        self.teach.path.name.clone()
                    } else {
                        String::new()
                    },
                    names: Vec::new(),
                    list_error: None,
                    pick: None,
                    confirm_discard: false,
                });
                return vec![Effect::ListPaths {
                    dir: self.paths_dir(),
                }];
            }
            TeachAction::ToggleSpeed => {
                self.teach.speed = match self.teach.speed {
                    ReplaySpeed::Slow => ReplaySpeed::Fast,
                    ReplaySpeed::Fast => ReplaySpeed::Slow,
                };
            }
            TeachAction::ToggleLoop => self.teach.looped = !self.teach.looped,
            TeachAction::Replay => return self.start_replay(),
            TeachAction::Abort => {
                if self.teach.replaying() {
                    return vec![Effect::Pilot(PilotRequest::Abort(
                        "stopped by the operator (Esc)".into(),
                    ))];
                }
                self.teach_note(LogLevel::Info, "no replay to stop");
            }
            TeachAction::Type(_)
            | TeachAction::Erase
            | TeachAction::PickPrev
            | TeachAction::PickNext
            | TeachAction::Confirm
            | TeachAction::Cancel => {}
        }
        Vec::new()
    }

    fn record(&mut self, into_selected: bool) -> Vec<Effect> {
        if let Some(why) = self.pilot_busy() {
            self.teach_note(LogLevel::Warn, why);
            return Vec::new();
        }
        let Some(t) = &self.telemetry else {
            self.teach_note(LogLevel::Warn, "no contact with the arm yet");
            return Vec::new();
        };
        let q = t.present_rad();
        let g = Joint::Grip.index();
        let grip = self
            .teach
            .grip_of(t.torque_on, t.goal_rad[g], t.joints[g].position_rad);
        let w = Waypoint::from_joints(&q, grip);
        let tp = &mut self.teach;
        let n = tp.path.waypoints.len();
        let text = if into_selected {
            if n == 0 {
                self.teach_note(
                    LogLevel::Warn,
                    "no waypoint to re-record: Enter records one",
                );
                return Vec::new();
            }
            let i = tp.selected.min(n - 1);
            // Keep the dwell the operator may have set in the file.
            let dwell_s = tp.path.waypoints[i].dwell_s;
            tp.path.waypoints[i] = Waypoint { dwell_s, ..w };
            format!("waypoint {} re-recorded", i + 1)
        } else {
            let at = if n == 0 {
                0
            } else {
                tp.selected.min(n - 1) + 1
            };
            tp.path.waypoints.insert(at, w);
            tp.selected = at;
            format!("waypoint {} recorded ({} in all)", at + 1, n + 1)
        };
        tp.dirty = true;
        self.teach_note(LogLevel::Info, text);
        Vec::new()
    }

    fn start_replay(&mut self) -> Vec<Effect> {
        if self.teach.replaying() {
            self.teach_note(LogLevel::Warn, "a replay is running: Esc stops it first");
            return Vec::new();
        }
        if let Some(why) = self.pilot_busy() {
            self.teach_note(LogLevel::Warn, why);
            return Vec::new();
        }
        if self.teach.path.waypoints.is_empty() {
            self.teach_note(
                LogLevel::Warn,
                "nothing to replay: record waypoints (Enter) or load a path (l)",
            );
            return Vec::new();
        }
        let Some(t) = &self.telemetry else {
            self.teach_note(LogLevel::Warn, "no contact with the arm yet");
            return Vec::new();
        };
        if t.estop.is_some() {
            self.teach_note(
                LogLevel::Warn,
                "E-stop engaged: clear it first (c on the dashboard)",
            );
            return Vec::new();
        }
        if !t.torque_on {
            self.teach_note(
                LogLevel::Warn,
                "torque is off: t switches it on (the arm holds where it is), then p replays",
            );
            return Vec::new();
        }
        let loops = if self.teach.looped { None } else { Some(1) };
        let mut path = self.teach.path.clone();
        path.name = self.teach.shown_name().to_string();
        let now = self.now_s();
        self.teach.replay = Some(ReplayView::new(
            path.name.clone(),
            self.teach.speed,
            loops,
            now,
        ));
        self.teach_note(
            LogLevel::Info,
            format!(
                "replaying \"{}\" ({} waypoints, {}, {})",
                path.name,
                path.waypoints.len(),
                speed_name(self.teach.speed),
                if self.teach.looped {
                    "looped until Esc"
                } else {
                    "once"
                }
            ),
        );
        vec![Effect::Pilot(PilotRequest::Replay(Box::new(
            ReplayRequest {
                path,
                speed: self.teach.speed,
                loops,
            },
        )))]
    }

    fn act_prompt(&mut self, a: TeachAction) -> Vec<Effect> {
        let Some(p) = self.teach.prompt.as_mut() else {
            return Vec::new();
        };
        match a {
            TeachAction::Type(c) => {
                if p.text.chars().count() < MAX_NAME_CHARS {
                    p.text.push(c);
                }
                p.confirm_discard = false;
            }
            TeachAction::Erase => {
                p.text.pop();
                p.confirm_discard = false;
            }
            TeachAction::PickPrev | TeachAction::PickNext if !p.names.is_empty() => {
                let n = p.names.len();
                let i = match (p.pick, a) {
                    (None, TeachAction::PickPrev) => n - 1,
                    (None, _) => 0,
                    (Some(i), TeachAction::PickPrev) => (i + n - 1) % n,
                    (Some(i), _) => (i + 1) % n,
                };
                p.pick = Some(i);
                p.text = p.names[i].clone();
            }
            TeachAction::Cancel => self.teach.prompt = None,
            TeachAction::Confirm => return self.confirm_prompt(),
            _ => {}
        }
        Vec::new()
    }

    fn confirm_prompt(&mut self) -> Vec<Effect> {
        let Some(p) = self.teach.prompt.clone() else {
            return Vec::new();
        };
        if let Err(e) = check_name(&p.text) {
            self.teach_note(LogLevel::Warn, e.to_string());
            return Vec::new();
        }
        let file = self.paths_dir().join(format!("{}.toml", p.text));
        match p.kind {
            PromptKind::Save => {
                self.teach.prompt = None;
                let mut path = self.teach.path.clone();
                path.name = p.text;
                vec![Effect::SavePath {
                    file,
                    path: Box::new(path),
                }]
            }
            PromptKind::Load => {
                if self.teach.dirty && !p.confirm_discard {
                    if let Some(p) = self.teach.prompt.as_mut() {
                        p.confirm_discard = true;
                    }
                    self.teach_note(
                        LogLevel::Warn,
                        "the waypoints taught are not saved: Enter again loads anyway, Esc keeps them",
                    );
                    return Vec::new();
                }
                self.teach.prompt = None;
                vec![Effect::LoadPath { file }]
            }
        }
    }

    /// The saved paths' names arrived.
    pub(super) fn path_names(&mut self, result: Result<Vec<String>, ListPathsError>) {
        if let Some(p) = self.teach.prompt.as_mut() {
            match result {
                Ok(n) => {
                    p.names = n;
                    p.list_error = None;
                }
                Err(e) => p.list_error = Some(e),
            }
        }
    }

    /// A path was read.
    pub(super) fn path_loaded(
        &mut self,
        file: PathBuf,
        result: Result<Box<TaughtPath>, FileError>,
    ) {
        match result {
            Ok(path) => {
                let n = path.waypoints.len();
                self.teach.path = *path;
                self.teach.selected = 0;
                self.teach.dirty = false;
                self.teach_note(
                    LogLevel::Info,
                    format!("loaded {} ({n} waypoints)", file.display()),
                );
                self.teach.file = Some(file);
            }
            Err(e) => self.teach_note(LogLevel::Error, format!("not loaded: {e}")),
        }
    }

    /// A path was written.
    pub(super) fn path_saved(&mut self, file: PathBuf, result: Result<Box<TaughtPath>, FileError>) {
        match result {
            Ok(path) => {
                self.teach.path.name = path.name;
                self.teach.dirty = false;
                self.teach_note(
                    LogLevel::Info,
                    format!(
                        "saved {} ({} waypoints)",
                        file.display(),
                        path.waypoints.len()
                    ),
                );
                self.teach.file = Some(file);
            }
            Err(e) => self.teach_note(LogLevel::Error, format!("not saved: {e}")),
        }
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

    #[test]
    fn names_are_plain_file_names() {
        assert!(check_name("square-2_b").is_ok());
        assert_eq!(check_name(""), Err(NameError::Empty));
        let e = check_name("a/b").unwrap_err();
        assert_eq!(
            e,
            NameError::BadChar {
                name: "a/b".into(),
                found: '/'
            }
        );
        assert!(e.to_string().contains("\"a/b\" holds \"/\""), "{e}");
        let long = check_name(&"x".repeat(41)).unwrap_err();
        assert!(matches!(long, NameError::TooLong { max: 40, .. }), "{long}");
    }

    #[test]
    fn the_grip_recorded_is_the_one_commanded_unless_limp() {
        let t = Teacher::new(&ArmConfig::builtin());
        let (open, closed) = t.grip_rad;
        // Closed on a block: the fingers stopped a third of the way, but closed was asked.
        let part = open + (closed - open) / 3.0;
        assert_eq!(t.grip_of(true, closed, part), GripState::Closed);
        assert_eq!(t.grip_of(false, closed, part), GripState::Open);
        assert_eq!(t.grip_of(false, open, closed - 0.01), GripState::Closed);
    }
}
