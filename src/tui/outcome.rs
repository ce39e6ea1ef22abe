//! What a screen's update hands back to the app ([`Outcome`]): the effects for the runtime to
//! carry out, and what to tell the operator, in order: lines for the log, some of them also
//! the console's one-line message (under the jog panel). The app stamps the lines with the
//! clock's time and keeps them; a screen never writes the log itself.

use super::msg::{Effect, LogLevel};

/// A line for the log.
#[derive(Debug, Clone, PartialEq)]
pub struct Notice {
    /// Severity.
    pub level: LogLevel,
    /// Text.
    pub text: String,
    /// Also the console's one-line message.
    pub message: bool,
}

/// Effects and notices, in the order the update made them.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Outcome {
    /// For the runtime.
    pub effects: Vec<Effect>,
    /// For the log (and the message).
    pub notices: Vec<Notice>,
    /// The one-line message is out of date: clear it (before the notices are applied).
    pub clear_message: bool,
}

impl Outcome {
    /// Nothing to do or say.
    pub fn none() -> Self {
        Outcome::default()
    }

    /// Just this effect.
    pub fn effect(e: Effect) -> Self {
        Outcome {
            effects: vec![e],
            ..Outcome::default()
        }
    }

    /// Adds an effect.
    pub fn push(&mut self, e: Effect) {
        self.effects.push(e);
    }

    /// Adds a log line.
    pub fn log(&mut self, level: LogLevel, text: impl Into<String>) {
        self.notices.push(Notice {
            level,
            text: text.into(),
            message: false,
        });
    }

    /// Adds a log line that is also the console's one-line message.
    pub fn say(&mut self, level: LogLevel, text: impl Into<String>) {
        self.notices.push(Notice {
            level,
            text: text.into(),
            message: true,
        });
    }

    /// The texts of the notices, for tests and checks.
    pub fn texts(&self) -> Vec<&str> {
        self.notices.iter().map(|n| n.text.as_str()).collect()
    }
}
