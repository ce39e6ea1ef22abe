//! The competition tasks of TASKS.md, by number and name.

use serde::{Deserialize, Serialize};
use std::fmt;
use std::str::FromStr;

/// One of the five tasks, or the teach-and-repeat exercise.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum TaskId {
    /// Task 1: move three blocks to their mirror positions.
    PickPlace,
    /// Task 2: stack three blocks on the left half.
    PickStack,
    /// Task 3: line the eight colours up in order.
    LineUp,
    /// Task 4: stack the eight colours in order.
    StackHigh,
    /// Task 5: build a pyramid wall.
    Pyramid,
    /// Teach and repeat ("Operation"): visit the target holes.
    Teach,
}

impl TaskId {
    /// Every task, in TASKS.md order.
    pub const ALL: [TaskId; 6] = [
        TaskId::PickPlace,
        TaskId::PickStack,
        TaskId::LineUp,
        TaskId::StackHigh,
        TaskId::Pyramid,
        TaskId::Teach,
    ];

    /// The task's number (1-5), or `None` for teach and repeat.
    pub fn number(self) -> Option<u8> {
        match self {
            TaskId::PickPlace => Some(1),
            TaskId::PickStack => Some(2),
            TaskId::LineUp => Some(3),
            TaskId::StackHigh => Some(4),
            TaskId::Pyramid => Some(5),
            TaskId::Teach => None,
        }
    }

    /// The task with this number.
    pub fn from_number(n: u8) -> Option<TaskId> {
        TaskId::ALL.into_iter().find(|t| t.number() == Some(n))
    }

    /// The name used in files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            TaskId::PickPlace => "pick-place",
            TaskId::PickStack => "pick-stack",
            TaskId::LineUp => "line-up",
            TaskId::StackHigh => "stack-high",
            TaskId::Pyramid => "pyramid",
            TaskId::Teach => "teach",
        }
    }

    /// The title TASKS.md gives it.
    pub fn title(self) -> &'static str {
        match self {
            TaskId::PickPlace => "Task 1: Pick 'n place",
            TaskId::PickStack => "Task 2: Pick 'n stack",
            TaskId::LineUp => "Task 3: Line 'em up",
            TaskId::StackHigh => "Task 4: Stack 'em high",
            TaskId::Pyramid => "Task 5: Pyramid builder",
            TaskId::Teach => "Teach and repeat",
        }
    }
}

impl fmt::Display for TaskId {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A task name or number that is not one of the tasks.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error(
    "unknown task \"{given}\"; use 1-5, teach, or a name: pick-place, pick-stack, line-up, stack-high, pyramid"
)]
pub struct UnknownTask {
    /// What was given.
    pub given: String,
}

impl FromStr for TaskId {
    type Err = UnknownTask;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let t = s.trim().to_ascii_lowercase();
        if let Ok(n) = t.parse::<u8>() {
            if let Some(task) = TaskId::from_number(n) {
                return Ok(task);
            }
        }
        TaskId::ALL
            .into_iter()
            .find(|task| task.name() == t)
            .ok_or(UnknownTask {
                given: s.to_string(),
            })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_numbers_and_names() {
        assert_eq!("3".parse::<TaskId>(), Ok(TaskId::LineUp));
        assert_eq!("Pyramid".parse::<TaskId>(), Ok(TaskId::Pyramid));
        assert_eq!("teach".parse::<TaskId>(), Ok(TaskId::Teach));
        let e = "7".parse::<TaskId>().unwrap_err().to_string();
        assert!(e.contains("\"7\"") && e.contains("1-5"), "{e}");
        for t in TaskId::ALL {
            assert_eq!(t.name().parse::<TaskId>(), Ok(t));
        }
    }
}
