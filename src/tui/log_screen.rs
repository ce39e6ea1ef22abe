//! The log screen's state: how far back it is scrolled (0 follows new lines) and the least
//! severe level it shows. The log itself is the console's ([`EventLog`]); this screen only
//! reads it.

use super::event_log::EventLog;
use super::keys::LogAction;
use super::msg::{LogLevel, LogLine};
use crossterm::event::{MouseEvent, MouseEventKind};

/// Lines a page moves.
pub const PAGE_LINES: usize = 10;

/// The log screen's state.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct LogScreen {
    /// Lines scrolled back from the newest; 0 follows new lines.
    pub back: usize,
    /// Lines below this level are hidden.
    pub min_level: LogLevel,
}

impl Default for LogScreen {
    fn default() -> Self {
        LogScreen {
            back: 0,
            min_level: LogLevel::Info,
        }
    }
}

impl LogScreen {
    /// The lines the screen shows, oldest first.
    pub fn shown<'a>(&self, log: &'a EventLog) -> Vec<&'a LogLine> {
        log.at_least(self.min_level)
    }

    fn scroll(&mut self, log: &EventLog, d: i64) {
        let n = self.shown(log).len();
        let back = (self.back as i64 + d).clamp(0, n.saturating_sub(1) as i64);
        self.back = back as usize;
    }

    /// Carries out a log key.
    pub fn update(&mut self, a: LogAction, log: &EventLog) {
        match a {
            LogAction::Up => self.scroll(log, 1),
            LogAction::Down => self.scroll(log, -1),
            LogAction::PageUp => self.scroll(log, PAGE_LINES as i64),
            LogAction::PageDown => self.scroll(log, -(PAGE_LINES as i64)),
            LogAction::Top => self.scroll(log, i64::MAX / 2),
            LogAction::Bottom => self.back = 0,
            LogAction::CycleLevel => {
                self.min_level = match self.min_level {
                    LogLevel::Info => LogLevel::Warn,
                    LogLevel::Warn => LogLevel::Error,
                    LogLevel::Error => LogLevel::Info,
                };
                self.back = 0;
            }
        }
    }

    /// The wheel scrolls the log.
    pub fn on_mouse(&mut self, m: MouseEvent, log: &EventLog) {
        match m.kind {
            MouseEventKind::ScrollUp => self.scroll(log, 3),
            MouseEventKind::ScrollDown => self.scroll(log, -3),
            _ => {}
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn log_of(n: usize) -> EventLog {
        let mut log = EventLog::default();
        for i in 0..n {
            let level = if i % 10 == 0 {
                LogLevel::Error
            } else {
                LogLevel::Info
            };
            log.push(i as f64, level, format!("line {i}"));
        }
        log
    }

    #[test]
    fn scrolling_stops_at_the_ends_and_a_level_change_follows_again() {
        let log = log_of(25);
        let mut s = LogScreen::default();
        s.update(LogAction::PageUp, &log);
        s.update(LogAction::PageUp, &log);
        s.update(LogAction::PageUp, &log);
        assert_eq!(s.back, 24, "no further back than the oldest line");
        s.update(LogAction::Down, &log);
        assert_eq!(s.back, 23);
        s.update(LogAction::CycleLevel, &log);
        assert_eq!((s.min_level, s.back), (LogLevel::Warn, 0));
        assert_eq!(s.shown(&log).len(), 3);
        s.update(LogAction::Top, &log);
        assert_eq!(s.back, 2);
        s.update(LogAction::Bottom, &log);
        assert_eq!(s.back, 0);
    }
}
