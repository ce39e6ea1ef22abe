//! The console's event log: every line the screens and the arm reported, oldest first, with
//! the clock time and the level, the last [`LOG_CAPACITY`] of them.

use super::msg::{LogLevel, LogLine};
use std::collections::VecDeque;

/// Log lines kept.
pub const LOG_CAPACITY: usize = 500;

/// The log.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct EventLog {
    lines: VecDeque<LogLine>,
}

impl EventLog {
    /// Appends a line, dropping the oldest when full.
    pub fn push(&mut self, time_s: f64, level: LogLevel, text: String) {
        if self.lines.len() >= LOG_CAPACITY {
            self.lines.pop_front();
        }
        self.lines.push_back(LogLine {
            time_s,
            level,
            text,
        });
    }

    /// Every line, oldest first.
    pub fn iter(&self) -> impl DoubleEndedIterator<Item = &LogLine> + ExactSizeIterator {
        self.lines.iter()
    }

    /// Lines kept.
    pub fn len(&self) -> usize {
        self.lines.len()
    }

    /// Nothing logged yet.
    pub fn is_empty(&self) -> bool {
        self.lines.is_empty()
    }

    /// The lines at `min_level` or above, oldest first.
    pub fn at_least(&self, min_level: LogLevel) -> Vec<&LogLine> {
        self.lines.iter().filter(|l| l.level >= min_level).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keeps_the_newest_lines_and_filters_by_level() {
        let mut log = EventLog::default();
        for i in 0..LOG_CAPACITY + 3 {
            let level = if i % 2 == 0 {
                LogLevel::Info
            } else {
                LogLevel::Error
            };
            log.push(i as f64, level, format!("line {i}"));
        }
        assert_eq!(log.len(), LOG_CAPACITY);
        assert_eq!(log.iter().next().map(|l| l.text.as_str()), Some("line 3"));
        let errors = log.at_least(LogLevel::Warn);
        assert_eq!(errors.len(), LOG_CAPACITY / 2);
        assert!(errors.iter().all(|l| l.level == LogLevel::Error));
    }
}
