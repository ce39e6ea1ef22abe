//! Saving `colors.toml` after tuning. The shipped file carries comments an operator needs
//! (the measured HSV of every colour), so saving rewrites only the `ranges` of the colours
//! that changed and keeps every other line as it was. The result is parsed back and must
//! equal what is being saved; if it does not (a hand-edited layout this cannot follow), the
//! whole file is written fresh with a header instead. Either way the write is atomic and a
//! configuration that does not validate is never written.

use super::colors::{BlockColour, ColorsConfig};
use super::hsv::HsvRange;
use armlab_core::config::{ConfigError, atomic_write, parse_toml};
use std::path::Path;

impl ColorsConfig {
    /// The whole configuration as TOML, with a header saying what it is.
    pub fn to_toml_string(&self) -> Result<String, ConfigError> {
        let body = toml::to_string(self).map_err(|e| ConfigError::Invalid {
            path: super::colors::COLORS_FILE.into(),
            key: String::new(),
            problem: format!("cannot be written as TOML: {e}"),
        })?;
        Ok(format!(
            "# armlab block detector: HSV thresholds per colour (OpenCV ranges: hue 0-179,\n\
             # saturation and value 0-255; a hue range whose lo exceeds its hi wraps through 0),\n\
             # the detector's tuning and the board region. Written by armlab's HSV screen.\n\n{body}"
        ))
    }

    /// Checks the configuration and writes it to `path` atomically, keeping the comments and
    /// layout of the file already there where only colour ranges changed.
    pub fn save(&self, path: &Path) -> Result<(), ConfigError> {
        self.validate(path)?;
        let text = std::fs::read_to_string(path)
            .ok()
            .and_then(|old| self.edited(&old, path))
            .map_or_else(|| self.to_toml_string(), Ok)?;
        atomic_write(path, text.as_bytes())
    }

    /// `old` with the changed colours' ranges replaced, if that reproduces `self` exactly.
    fn edited(&self, old: &str, path: &Path) -> Option<String> {
        let before: ColorsConfig = parse_toml(old, path).ok()?;
        if before.detector != self.detector || before.board != self.board {
            return None;
        }
        let mut text = old.to_string();
        for c in BlockColour::ALL {
            if before.ranges(c) != self.ranges(c) {
                text = replace_ranges(&text, c, self.ranges(c))?;
            }
        }
        let after: ColorsConfig = parse_toml(&text, path).ok()?;
        (after == *self).then_some(text)
    }
}

/// The ranges as the shipped file writes them.
fn format_ranges(ranges: &[HsvRange]) -> String {
    let one = |r: &HsvRange| {
        format!(
            "{{ lo = [{}, {}, {}], hi = [{}, {}, {}] }}",
            r.lo[0], r.lo[1], r.lo[2], r.hi[0], r.hi[1], r.hi[2]
        )
    };
    match ranges {
        [r] => format!("[{}]", one(r)),
        _ => {
            let rows: Vec<String> = ranges
                .iter()
                .map(|r| format!("    {},\n", one(r)))
                .collect();
            format!("[\n{}]", rows.concat())
        }
    }
}

/// Replaces the value of `ranges = ...` in the `[colors.NAME]` table; `None` when the table
/// or the key is not laid out as a plain table with that key.
fn replace_ranges(text: &str, c: BlockColour, ranges: &[HsvRange]) -> Option<String> {
    let header = format!("[colors.{}]", c.name());
    let mut offset = 0;
    let mut table_start = None;
    for line in text.split_inclusive('\n') {
        if line.trim() == header {
            table_start = Some(offset + line.len());
            break;
        }
        offset += line.len();
    }
    let start = table_start?;
    // The key, before the next table header.
    let mut pos = start;
    let mut key_at = None;
    for line in text[start..].split_inclusive('\n') {
        let t = line.trim_start();
        if t.starts_with('[') {
            break;
        }
        if let Some(rest) = t.strip_prefix("ranges") {
            if rest.trim_start().starts_with('=') {
                key_at = Some(pos + (line.len() - t.len()));
                break;
            }
        }
        pos += line.len();
    }
    let key_at = key_at?;
    let value_start = key_at + text[key_at..].find('=')? + 1;
    let open = value_start + text[value_start..].find('[')?;
    // Walk to the matching bracket, skipping comments.
    let mut depth = 0usize;
    let mut in_comment = false;
    let mut end = None;
    for (i, ch) in text[open..].char_indices() {
        match ch {
            '\n' => in_comment = false,
            _ if in_comment => {}
            '#' => in_comment = true,
            '[' => depth += 1,
            ']' => {
                depth -= 1;
                if depth == 0 {
                    end = Some(open + i + 1);
                    break;
                }
            }
            _ => {}
        }
    }
    let end = end?;
    Some(format!(
        "{}{}{}",
        &text[..open],
        format_ranges(ranges),
        &text[end..]
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn shipped() -> (String, ColorsConfig) {
        let p = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
            .join("calibration/colors.toml");
        let text = std::fs::read_to_string(&p).unwrap();
        let c = ColorsConfig::load(&p).unwrap();
        (text, c)
    }

    #[test]
    fn saving_keeps_the_comments_and_changes_only_the_tuned_colour() {
        let (text, mut c) = shipped();
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("colors.toml");
        std::fs::write(&p, &text).unwrap();
        let blue = c.colors.get_mut(&BlockColour::Blue).unwrap();
        blue.ranges[0].lo[0] = 97;
        let black = c.colors.get_mut(&BlockColour::Black).unwrap();
        black.ranges[1].hi[2] = 100;
        c.save(&p).unwrap();
        let saved = std::fs::read_to_string(&p).unwrap();
        assert_eq!(ColorsConfig::load(&p).unwrap(), c);
        assert!(
            saved.contains("# Tuned on the real Kinect frames"),
            "comments kept"
        );
        assert!(saved.contains("ranges = [{ lo = [97, 80, 60], hi = [130, 255, 255] }]"));
        assert!(saved.contains("    { lo = [0, 0, 0], hi = [179, 50, 100] },\n]"));
        let changed = text.lines().zip(saved.lines()).filter(|(a, b)| a != b);
        assert_eq!(changed.count(), 2, "only the two tuned lines differ");
    }

    #[test]
    fn a_file_it_cannot_follow_is_written_whole_and_bad_values_never() {
        let (_, mut c) = shipped();
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("colors.toml");
        std::fs::write(&p, "not toml at all [").unwrap();
        c.save(&p).unwrap();
        assert_eq!(ColorsConfig::load(&p).unwrap(), c);
        let good = std::fs::read_to_string(&p).unwrap();
        c.colors.get_mut(&BlockColour::Red).unwrap().ranges[0].lo[0] = 200;
        let e = c.save(&p).unwrap_err().to_string();
        assert!(
            e.contains("colors.red.ranges[0]") && e.contains("200"),
            "{e}"
        );
        assert_eq!(std::fs::read_to_string(&p).unwrap(), good, "nothing lost");
    }
}
