//! The teach screen's name prompt: typing (or picking) the name a path is saved under or
//! loaded from, checking it is a plain file name, and what the saves and loads report.

use super::keys::TeachAction;
use super::msg::{Effect, FileError, LogLevel};
use super::outcome::Outcome;
use super::saved_paths::ListPathsError;
use super::teach::TeachScreen;
use crate::autonomy::teach::TaughtPath;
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

impl TeachScreen {
    /// Opens the prompt (a save needs waypoints) and asks for the saved paths' names.
    pub(super) fn open_prompt(&mut self, kind: PromptKind) -> Outcome {
        let mut out = Outcome::none();
        if kind == PromptKind::Save && self.path.waypoints.is_empty() {
            self.say(
                &mut out,
                LogLevel::Warn,
                "nothing to save: record a waypoint first (Enter)",
            );
            return out;
        }
        self.prompt = Some(NamePrompt {
            kind,
            text: if kind == PromptKind::Save {
                self.path.name.clone()
            } else {
                String::new()
            },
            names: Vec::new(),
            list_error: None,
            pick: None,
            confirm_discard: false,
        });
        out.push(Effect::ListPaths {
            dir: self.paths_dir().to_path_buf(),
        });
        out
    }

    /// A key while the prompt is open.
    pub(super) fn prompt_key(&mut self, a: TeachAction) -> Outcome {
        let Some(p) = self.prompt.as_mut() else {
            return Outcome::none();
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
            TeachAction::Cancel => self.prompt = None,
            TeachAction::Confirm => return self.confirm_prompt(),
            _ => {}
        }
        Outcome::none()
    }

    fn confirm_prompt(&mut self) -> Outcome {
        let mut out = Outcome::none();
        let Some(p) = self.prompt.clone() else {
            return out;
        };
        if let Err(e) = check_name(&p.text) {
            self.say(&mut out, LogLevel::Warn, e.to_string());
            return out;
        }
        let file = self.paths_dir().join(format!("{}.toml", p.text));
        match p.kind {
            PromptKind::Save => {
                self.prompt = None;
                let mut path = self.path.clone();
                path.name = p.text;
                out.push(Effect::SavePath {
                    file,
                    path: Box::new(path),
                });
            }
            PromptKind::Load => {
                if self.dirty && !p.confirm_discard {
                    if let Some(p) = self.prompt.as_mut() {
                        p.confirm_discard = true;
                    }
                    self.say(
                        &mut out,
                        LogLevel::Warn,
                        "the waypoints taught are not saved: Enter again loads anyway, Esc keeps them",
                    );
                    return out;
                }
                self.prompt = None;
                out.push(Effect::LoadPath { file });
            }
        }
        out
    }

    /// The saved paths' names arrived.
    pub fn on_path_names(&mut self, result: Result<Vec<String>, ListPathsError>) {
        if let Some(p) = self.prompt.as_mut() {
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
    pub fn on_path_loaded(
        &mut self,
        file: PathBuf,
        result: Result<Box<TaughtPath>, FileError>,
    ) -> Outcome {
        let mut out = Outcome::none();
        match result {
            Ok(path) => {
                let n = path.waypoints.len();
                self.path = *path;
                self.selected = 0;
                self.dirty = false;
                self.say(
                    &mut out,
                    LogLevel::Info,
                    format!("loaded {} ({n} waypoints)", file.display()),
                );
                self.file = Some(file);
            }
            Err(e) => self.say(&mut out, LogLevel::Error, format!("not loaded: {e}")),
        }
        out
    }

    /// A path was written.
    pub fn on_path_saved(
        &mut self,
        file: PathBuf,
        result: Result<Box<TaughtPath>, FileError>,
    ) -> Outcome {
        let mut out = Outcome::none();
        match result {
            Ok(path) => {
                self.path.name = path.name;
                self.dirty = false;
                self.say(
                    &mut out,
                    LogLevel::Info,
                    format!(
                        "saved {} ({} waypoints)",
                        file.display(),
                        path.waypoints.len()
                    ),
                );
                self.file = Some(file);
            }
            Err(e) => self.say(&mut out, LogLevel::Error, format!("not saved: {e}")),
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::ArmConfig;
    use crate::tui::test_feeds::{feeds, holding, keys};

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
    fn saving_types_a_name_and_asks_for_the_file() {
        let f = feeds(Some(holding()));
        let mut t = TeachScreen::new(&ArmConfig::builtin(), PathBuf::from("cal/paths"));
        let out = t.update(TeachAction::Save, &keys(&f));
        assert!(
            out.effects.is_empty() && t.prompt.is_none(),
            "no waypoints yet"
        );
        t.update(TeachAction::Record, &keys(&f));
        let out = t.update(TeachAction::Save, &keys(&f));
        assert_eq!(
            out.effects,
            vec![Effect::ListPaths {
                dir: PathBuf::from("cal/paths")
            }]
        );
        t.on_path_names(Ok(vec!["old".into(), "square".into()]));
        t.update(TeachAction::PickPrev, &keys(&f));
        assert_eq!(t.prompt.as_ref().map(|p| p.text.as_str()), Some("square"));
        t.update(TeachAction::Type('/'), &keys(&f));
        let out = t.update(TeachAction::Confirm, &keys(&f));
        assert!(out.effects.is_empty() && out.texts()[0].contains("holds \"/\""));
        t.update(TeachAction::Erase, &keys(&f));
        let out = t.update(TeachAction::Confirm, &keys(&f));
        let [Effect::SavePath { file, path }] = out.effects.as_slice() else {
            panic!("{out:?}")
        };
        assert_eq!(file, &PathBuf::from("cal/paths/square.toml"));
        assert_eq!((path.name.as_str(), path.waypoints.len()), ("square", 1));
        assert!(
            t.prompt.is_none() && t.dirty,
            "dirty until the save reports"
        );
        t.on_path_saved(file.clone(), Ok(path.clone()));
        assert!(!t.dirty && t.path.name == "square");
    }
}
