//! Themes: semantic styles loaded from `themes/*.toml`. The three shipped themes are built in;
//! a file `~/.config/armlab/themes/NAME.toml` overrides or adds one. Widgets ask for what a
//! thing *is* (`theme.joint_value(in_limits)`, `theme.alarm()`), never for a raw colour.

use crate::config::{ConfigError, load_toml, parse_toml};
use ratatui::style::{Color, Modifier, Style};
use serde::Deserialize;
use std::path::{Path, PathBuf};

/// The shipped themes: (name, TOML text).
pub const BUILTIN_THEMES: [(&str, &str); 3] = [
    ("dark", include_str!("../../themes/dark.toml")),
    ("light", include_str!("../../themes/light.toml")),
    (
        "high-contrast",
        include_str!("../../themes/high-contrast.toml"),
    ),
];

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct StyleSpec {
    fg: Option<String>,
    bg: Option<String>,
    #[serde(default)]
    bold: bool,
    #[serde(default)]
    italic: bool,
    #[serde(default)]
    underline: bool,
    #[serde(default)]
    reversed: bool,
}

impl StyleSpec {
    /// The ratatui style; `key` (`styles.NAME`) names the style in errors.
    fn resolve(&self, path: &Path, key: &str) -> Result<Style, ConfigError> {
        let mut style = Style::default();
        if let Some(fg) = &self.fg {
            style = style.fg(parse_color(fg, path, &format!("{key}.fg"))?);
        }
        if let Some(bg) = &self.bg {
            style = style.bg(parse_color(bg, path, &format!("{key}.bg"))?);
        }
        let mods = [
            (self.bold, Modifier::BOLD),
            (self.italic, Modifier::ITALIC),
            (self.underline, Modifier::UNDERLINED),
            (self.reversed, Modifier::REVERSED),
        ];
        for (on, m) in mods {
            if on {
                style = style.add_modifier(m);
            }
        }
        Ok(style)
    }
}

/// Declares the theme's styles once: the file's `[styles]` table as serde reads it (every
/// style required, an unknown one an error that names it) and the resolved [`Styles`].
macro_rules! theme_styles {
    ($($(#[$doc:meta])* $name:ident,)*) => {
        #[derive(Debug, Clone, Deserialize)]
        #[serde(deny_unknown_fields)]
        struct StyleSpecs {
            $($name: StyleSpec,)*
        }

        /// Every style a theme defines, resolved.
        #[derive(Debug, Clone, Copy, PartialEq)]
        pub struct Styles {
            $($(#[$doc])* pub $name: Style,)*
        }

        impl StyleSpecs {
            fn resolve(&self, path: &Path) -> Result<Styles, ConfigError> {
                Ok(Styles {
                    $($name: self.$name.resolve(path, concat!("styles.", stringify!($name)))?,)*
                })
            }
        }
    };
}

theme_styles! {
    /// Body text.
    text,
    /// Secondary text (units, hints).
    dim,
    /// Panel titles.
    title,
    /// Panel borders.
    border,
    /// The border of the panel the keys act on.
    border_focus,
    /// Table headers.
    header,
    /// A plain value.
    value,
    /// A value in a good state.
    value_good,
    /// A value that needs attention.
    value_warn,
    /// A value in a bad state.
    value_bad,
    /// The selected row or item.
    selected,
    /// A key name in help text.
    key,
    /// The status line.
    status,
    /// The E-stop banner.
    estop_banner,
    /// A servo alarm.
    alarm,
    /// An information log line.
    log_info,
    /// A warning log line.
    log_warn,
    /// An error log line.
    log_error,
    /// Highlights (the pose, the active mode).
    accent,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct ThemeFile {
    name: String,
    /// The colour the theme paints behind everything, so that it does not depend on the
    /// terminal's own (light or dark); none leaves the terminal's.
    #[serde(default)]
    background: Option<String>,
    styles: StyleSpecs,
}

/// A loaded theme.
#[derive(Debug, Clone, PartialEq)]
pub struct Theme {
    /// Name, as `--theme` takes it.
    pub name: String,
    /// The styles, by what they are for.
    pub styles: Styles,
    /// The colour painted behind everything, if the theme paints its own.
    pub background: Option<Color>,
}

fn parse_color(s: &str, path: &Path, key: &str) -> Result<Color, ConfigError> {
    s.parse::<Color>().map_err(|_| ConfigError::Invalid {
        path: path.to_path_buf(),
        key: key.to_string(),
        problem: format!(
            "is \"{s}\", not a colour: use a name (red, light-blue, dark-gray), 0-255 or #rrggbb"
        ),
    })
}

impl Theme {
    /// Parses theme TOML; `path` names the file in errors.
    pub fn parse(text: &str, path: &Path) -> Result<Self, ConfigError> {
        let file: ThemeFile = parse_toml(text, path)?;
        Self::from_file(file, path)
    }

    /// Loads a theme file.
    pub fn load(path: &Path) -> Result<Self, ConfigError> {
        let file: ThemeFile = load_toml(path)?;
        Self::from_file(file, path)
    }

    fn from_file(file: ThemeFile, path: &Path) -> Result<Self, ConfigError> {
        let background = match &file.background {
            Some(c) => Some(parse_color(c, path, "background")?),
            None => None,
        };
        Ok(Theme {
            name: file.name,
            styles: file.styles.resolve(path)?,
            background,
        })
    }

    /// The built-in theme called `name`.
    pub fn builtin(name: &str) -> Option<Self> {
        BUILTIN_THEMES
            .iter()
            .find(|(n, _)| *n == name)
            .map(|(n, text)| {
                Self::parse(text, &PathBuf::from(format!("themes/{n}.toml (built in)")))
                    .unwrap_or_else(|e| panic!("built-in theme {n} is invalid: {e}"))
            })
    }

    /// The default theme.
    pub fn default_theme() -> Self {
        Self::builtin("dark").unwrap_or_else(|| panic!("the dark theme is built in"))
    }

    /// Finds a theme: the user's `themes/NAME.toml` in `user_dir` first, then the built-ins.
    pub fn find(name: &str, user_dir: Option<&Path>) -> Result<Self, ThemeError> {
        if let Some(dir) = user_dir {
            let p = dir.join(format!("{name}.toml"));
            if p.exists() {
                return Theme::load(&p).map_err(ThemeError::Config);
            }
        }
        Self::builtin(name).ok_or_else(|| ThemeError::Unknown {
            name: name.to_string(),
            known: Self::names(user_dir),
        })
    }

    /// Names of every available theme (built-ins, then the user's).
    pub fn names(user_dir: Option<&Path>) -> Vec<String> {
        let mut names: Vec<String> = BUILTIN_THEMES.iter().map(|(n, _)| n.to_string()).collect();
        if let Some(Ok(rd)) = user_dir.map(std::fs::read_dir) {
            let mut extra: Vec<String> = rd
                .filter_map(|e| e.ok())
                .filter_map(|e| {
                    let p = e.path();
                    if p.extension()? != "toml" {
                        return None;
                    }
                    Some(p.file_stem()?.to_string_lossy().into_owned())
                })
                .filter(|n| !names.contains(n))
                .collect();
            extra.sort();
            names.extend(extra);
        }
        names
    }

    /// What the whole screen is painted with first: the theme's background, if it has one.
    pub fn base(&self) -> Style {
        match self.background {
            Some(bg) => Style::default().bg(bg),
            None => Style::default(),
        }
    }

    /// Body text.
    pub fn text(&self) -> Style {
        self.styles.text
    }
    /// Secondary text (units, hints).
    pub fn dim(&self) -> Style {
        self.styles.dim
    }
    /// Panel titles.
    pub fn title(&self) -> Style {
        self.styles.title
    }
    /// Panel borders; `focused` for the panel the keys act on.
    pub fn border(&self, focused: bool) -> Style {
        if focused {
            self.styles.border_focus
        } else {
            self.styles.border
        }
    }
    /// Table headers.
    pub fn header(&self) -> Style {
        self.styles.header
    }
    /// A plain value.
    pub fn value(&self) -> Style {
        self.styles.value
    }
    /// A joint angle: alarm-coloured when outside its limits.
    pub fn joint_value(&self, in_limits: bool) -> Style {
        if in_limits {
            self.value()
        } else {
            self.styles.value_bad
        }
    }
    /// A value in a good state (torque on, link up).
    pub fn good(&self) -> Style {
        self.styles.value_good
    }
    /// A value that needs attention (hot, loaded, stale).
    pub fn warn(&self) -> Style {
        self.styles.value_warn
    }
    /// A value in a bad state.
    pub fn bad(&self) -> Style {
        self.styles.value_bad
    }
    /// The selected row or item.
    pub fn selected(&self) -> Style {
        self.styles.selected
    }
    /// A key name in help text.
    pub fn key(&self) -> Style {
        self.styles.key
    }
    /// The status line.
    pub fn status(&self) -> Style {
        self.styles.status
    }
    /// The E-stop banner.
    pub fn estop_banner(&self) -> Style {
        self.styles.estop_banner
    }
    /// A servo alarm.
    pub fn alarm(&self) -> Style {
        self.styles.alarm
    }
    /// A log line of the given level.
    pub fn log(&self, level: crate::tui::msg::LogLevel) -> Style {
        use crate::tui::msg::LogLevel;
        match level {
            LogLevel::Info => self.styles.log_info,
            LogLevel::Warn => self.styles.log_warn,
            LogLevel::Error => self.styles.log_error,
        }
    }
    /// Highlights (the pose, the active mode).
    pub fn accent(&self) -> Style {
        self.styles.accent
    }
}

/// Why a theme could not be used.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ThemeError {
    /// No theme by that name.
    #[error("no theme called \"{name}\"; the themes are: {}", known.join(", "))]
    Unknown {
        /// Asked for.
        name: String,
        /// Available.
        known: Vec<String>,
    },
    /// The theme file is broken.
    #[error(transparent)]
    Config(ConfigError),
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_shipped_theme_parses_from_disk_and_differs() {
        let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("themes");
        let mut seen = Vec::new();
        for (name, _) in BUILTIN_THEMES {
            let t = Theme::load(&dir.join(format!("{name}.toml"))).unwrap();
            assert_eq!(t.name, name);
            assert_eq!(Theme::builtin(name).unwrap(), t);
            seen.push(t.text());
        }
        assert_ne!(seen[0], seen[1], "dark and light differ");
    }

    #[test]
    fn bad_colour_and_unknown_style_are_named() {
        let text = include_str!("../../themes/dark.toml").replace("\"light-cyan\"", "\"cyanish\"");
        let e = Theme::parse(&text, Path::new("t.toml"))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("styles.title.fg") && e.contains("cyanish"),
            "{e}"
        );
        let text = format!(
            "{}\nsparkle = {{ fg = \"red\" }}\n",
            include_str!("../../themes/dark.toml")
        );
        let e = Theme::parse(&text, Path::new("t.toml"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("sparkle") && e.contains("t.toml"), "{e}");
        let text = include_str!("../../themes/dark.toml").replace("accent = ", "acent = ");
        let e = Theme::parse(&text, Path::new("t.toml"))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("t.toml") && e.contains("acent") && e.contains("unknown field"),
            "a misspelt style is named: {e}"
        );
    }

    #[test]
    fn user_theme_overrides_and_unknown_names_list_the_choices() {
        let dir = tempfile::tempdir().unwrap();
        let mine =
            include_str!("../../themes/light.toml").replace("name = \"light\"", "name = \"mine\"");
        std::fs::write(dir.path().join("mine.toml"), mine).unwrap();
        assert_eq!(Theme::find("mine", Some(dir.path())).unwrap().name, "mine");
        let e = Theme::find("nope", Some(dir.path()))
            .unwrap_err()
            .to_string();
        assert!(e.contains("dark, light, high-contrast, mine"), "{e}");
    }
}
