//! `~/.config/armlab/config.toml`: the operator's own defaults for the console (serial port,
//! baud rate, camera source, theme, terminal graphics). Every key is optional; a flag on the
//! command line overrides the file, and the file overrides the built-in default.
//!
//! ```toml
//! port = "/dev/ttyUSB0"
//! baud = 1000000
//! camera = "openni2:0"      # sim, none, files:RGB.png,DEPTH.png, dir:PATH, v4l2:/dev/video0
//! theme = "light"
//! graphics = "halfblocks"   # auto, sixel, kitty, iterm, halfblocks, ascii
//! ```
//!
//! The names here are plain data: which terminal protocol or camera they select is decided by
//! the console, so this module knows nothing of terminals or cameras.

use super::{ConfigError, load_toml};
use serde::Deserialize;
use std::fmt;
use std::path::{Path, PathBuf};
use std::str::FromStr;

/// File name inside the user's configuration directory.
pub const USER_CONFIG_FILE: &str = "config.toml";

/// The contents of `config.toml`.
#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct UserConfig {
    /// Serial port of a real arm; absent means the simulator.
    pub port: Option<String>,
    /// Baud rate of the bus.
    pub baud: Option<u32>,
    /// Camera source.
    pub camera: Option<CameraSpec>,
    /// Theme name.
    pub theme: Option<String>,
    /// Terminal graphics for camera previews.
    pub graphics: Option<GraphicsChoice>,
}

impl UserConfig {
    /// Reads the file; a file that does not exist is an empty configuration.
    pub fn load(path: &Path) -> Result<UserConfig, ConfigError> {
        if !path.exists() {
            return Ok(UserConfig::default());
        }
        let c: UserConfig = load_toml(path)?;
        if c.baud == Some(0) {
            return Err(ConfigError::Invalid {
                path: path.to_path_buf(),
                key: "baud".into(),
                problem: "is \"0\"; give the bus speed, for example 1000000".into(),
            });
        }
        Ok(c)
    }

    /// Reads `config.toml` from the user's configuration directory (nothing there, or no
    /// home directory, is an empty configuration).
    pub fn load_default() -> Result<UserConfig, ConfigError> {
        match user_config_dir() {
            Some(dir) => Self::load(&dir.join(USER_CONFIG_FILE)),
            None => Ok(UserConfig::default()),
        }
    }
}

/// `$XDG_CONFIG_HOME/armlab` or `~/.config/armlab`.
pub fn user_config_dir() -> Option<PathBuf> {
    std::env::var_os("XDG_CONFIG_HOME")
        .map(PathBuf::from)
        .filter(|p| p.is_absolute())
        .or_else(|| std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".config")))
        .map(|d| d.join("armlab"))
}

/// Which camera the console reads.
#[derive(Debug, Clone, PartialEq, Eq, Deserialize)]
#[serde(try_from = "String")]
pub enum CameraSpec {
    /// The simulated Kinect over the simulated world (simulator only).
    Sim,
    /// No camera: the camera screens say so.
    None,
    /// One RGB PNG and one 16-bit depth PNG, served as a still camera.
    Files {
        /// The colour image.
        rgb: PathBuf,
        /// The depth image.
        depth: PathBuf,
    },
    /// A directory of recorded pairs played in a loop.
    Dir(PathBuf),
    /// A V4L2 colour camera (a device path or an index).
    V4l2(String),
    /// An OpenNI2 RGB-D camera by index.
    OpenNi2(i32),
}

/// What a camera or graphics name must look like.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum ChoiceError {
    /// Not a camera source.
    #[error(
        "camera \"{given}\" {problem}; use sim, none, files:RGB.png,DEPTH.png, dir:PATH, v4l2:/dev/video0 or openni2:0"
    )]
    Camera {
        /// What was given.
        given: String,
        /// What is wrong with it.
        problem: &'static str,
    },
    /// Not a graphics mode.
    #[error(
        "graphics \"{given}\" is not a mode; use auto, sixel, kitty, iterm, halfblocks or ascii"
    )]
    Graphics {
        /// What was given.
        given: String,
    },
}

impl FromStr for CameraSpec {
    type Err = ChoiceError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let bad = |problem| ChoiceError::Camera {
            given: s.to_string(),
            problem,
        };
        let (kind, rest) = match s.split_once(':') {
            Some((k, r)) => (k, Some(r)),
            None => (s, None),
        };
        let rest = rest.map(str::trim).filter(|r| !r.is_empty());
        match (kind.trim().to_ascii_lowercase().as_str(), rest) {
            ("sim", None) => Ok(CameraSpec::Sim),
            ("none", None) => Ok(CameraSpec::None),
            ("files", Some(r)) => {
                let (rgb, depth) = r
                    .split_once(',')
                    .ok_or_else(|| bad("needs two files separated by a comma"))?;
                let (rgb, depth) = (rgb.trim(), depth.trim());
                if rgb.is_empty() || depth.is_empty() {
                    return Err(bad("needs two files separated by a comma"));
                }
                Ok(CameraSpec::Files {
                    rgb: rgb.into(),
                    depth: depth.into(),
                })
            }
            ("dir", Some(r)) => Ok(CameraSpec::Dir(r.into())),
            ("v4l2", Some(r)) => Ok(CameraSpec::V4l2(r.to_string())),
            ("openni2", Some(r)) => r
                .parse()
                .map(CameraSpec::OpenNi2)
                .map_err(|_| bad("needs a device index (0, 1, ...) after openni2:")),
            ("files" | "dir" | "v4l2" | "openni2", None) => {
                Err(bad("needs a path or device after the colon"))
            }
            ("sim" | "none", Some(_)) => Err(bad("takes nothing after its name")),
            _ => Err(bad("is not a camera source")),
        }
    }
}

impl TryFrom<String> for CameraSpec {
    type Error = ChoiceError;
    fn try_from(s: String) -> Result<Self, Self::Error> {
        s.parse()
    }
}

impl fmt::Display for CameraSpec {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            CameraSpec::Sim => f.write_str("sim"),
            CameraSpec::None => f.write_str("none"),
            CameraSpec::Files { rgb, depth } => {
                write!(f, "files:{},{}", rgb.display(), depth.display())
            }
            CameraSpec::Dir(d) => write!(f, "dir:{}", d.display()),
            CameraSpec::V4l2(d) => write!(f, "v4l2:{d}"),
            CameraSpec::OpenNi2(i) => write!(f, "openni2:{i}"),
        }
    }
}

/// How camera frames are drawn in the terminal.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(try_from = "String")]
pub enum GraphicsChoice {
    /// Ask the terminal at start (sixel, kitty or iTerm2 where it answers; half blocks
    /// otherwise; ASCII where there is no colour).
    Auto,
    /// DEC sixel graphics.
    Sixel,
    /// The kitty graphics protocol.
    Kitty,
    /// iTerm2 inline images.
    Iterm,
    /// Coloured half-block characters.
    Halfblocks,
    /// Plain characters, for terminals without colour.
    Ascii,
}

impl GraphicsChoice {
    /// Every mode, as `--graphics` takes them.
    pub const ALL: [GraphicsChoice; 6] = [
        GraphicsChoice::Auto,
        GraphicsChoice::Sixel,
        GraphicsChoice::Kitty,
        GraphicsChoice::Iterm,
        GraphicsChoice::Halfblocks,
        GraphicsChoice::Ascii,
    ];

    /// The mode's name.
    pub fn name(self) -> &'static str {
        match self {
            GraphicsChoice::Auto => "auto",
            GraphicsChoice::Sixel => "sixel",
            GraphicsChoice::Kitty => "kitty",
            GraphicsChoice::Iterm => "iterm",
            GraphicsChoice::Halfblocks => "halfblocks",
            GraphicsChoice::Ascii => "ascii",
        }
    }
}

impl FromStr for GraphicsChoice {
    type Err = ChoiceError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let t = s.trim().to_ascii_lowercase();
        let t = if t == "iterm2" {
            "iterm".to_string()
        } else {
            t
        };
        Self::ALL
            .into_iter()
            .find(|g| g.name() == t)
            .ok_or_else(|| ChoiceError::Graphics {
                given: s.to_string(),
            })
    }
}

impl TryFrom<String> for GraphicsChoice {
    type Error = ChoiceError;
    fn try_from(s: String) -> Result<Self, Self::Error> {
        s.parse()
    }
}

impl fmt::Display for GraphicsChoice {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn camera_specs_parse_and_print_back() {
        for s in [
            "sim",
            "none",
            "files:a_rgb.png,a_depth16.png",
            "dir:/data/rec",
            "v4l2:/dev/video0",
            "openni2:0",
        ] {
            let c: CameraSpec = s.parse().unwrap();
            assert_eq!(c.to_string(), s);
        }
        let e = "files:only.png".parse::<CameraSpec>().unwrap_err();
        assert!(e.to_string().contains("\"files:only.png\""), "{e}");
        assert!(e.to_string().contains("comma"), "{e}");
        let e = "webcam".parse::<CameraSpec>().unwrap_err().to_string();
        assert!(e.contains("\"webcam\" is not a camera source"), "{e}");
        assert!("openni2:x".parse::<CameraSpec>().is_err());
        assert!("v4l2:".parse::<CameraSpec>().is_err());
    }

    #[test]
    fn graphics_names() {
        for g in GraphicsChoice::ALL {
            assert_eq!(g.name().parse::<GraphicsChoice>().unwrap(), g);
        }
        assert_eq!(
            "iTerm2".parse::<GraphicsChoice>().unwrap(),
            GraphicsChoice::Iterm
        );
        let e = "retina".parse::<GraphicsChoice>().unwrap_err().to_string();
        assert!(e.contains("\"retina\"") && e.contains("halfblocks"), "{e}");
    }

    #[test]
    fn file_loads_and_bad_values_name_the_key() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("config.toml");
        assert_eq!(UserConfig::load(&p).unwrap(), UserConfig::default());
        std::fs::write(
            &p,
            "port = \"/dev/ttyUSB1\"\nbaud = 57600\ncamera = \"dir:/rec\"\ntheme = \"light\"\ngraphics = \"ascii\"\n",
        )
        .unwrap();
        let c = UserConfig::load(&p).unwrap();
        assert_eq!(c.port.as_deref(), Some("/dev/ttyUSB1"));
        assert_eq!(c.baud, Some(57600));
        assert_eq!(c.camera, Some(CameraSpec::Dir("/rec".into())));
        assert_eq!(c.graphics, Some(GraphicsChoice::Ascii));
        std::fs::write(&p, "graphics = \"retina\"\n").unwrap();
        let e = UserConfig::load(&p).unwrap_err().to_string();
        assert!(e.contains("line 1") && e.contains("\"retina\""), "{e}");
        std::fs::write(&p, "colour = 1\n").unwrap();
        let e = UserConfig::load(&p).unwrap_err().to_string();
        assert!(e.contains("colour"), "{e}");
        std::fs::write(&p, "baud = 0\n").unwrap();
        let e = UserConfig::load(&p).unwrap_err().to_string();
        assert!(e.contains("`baud`"), "{e}");
    }
}
