//! What a screen's update may read of the rest of the console ([`Ctx`]): the feeds, and who
//! drives the arm now ([`Driving`]: a task, a replay or the keys), so a screen can refuse what
//! would fight another screen's run without reaching into that screen.

use super::feeds::Feeds;
use crate::arm::ArmTelemetry;
use crate::sim::{SimSnapshot, TaskId};

/// Who moves the arm besides the operator's keys.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Driving {
    /// Nothing: the keys do.
    Keys,
    /// A task is running.
    Task(TaskId),
    /// A taught path is being replayed.
    Replay,
}

impl Driving {
    /// Why the arm cannot be moved from the keys now, and where to stop what moves it.
    pub fn busy(self) -> Option<String> {
        match self {
            Driving::Keys => None,
            Driving::Task(task) => Some(format!(
                "{} is running: Esc on the Tasks screen (F6) aborts it",
                task.title()
            )),
            Driving::Replay => {
                Some("a replay is running: Esc on the Teach screen (F2) stops it".into())
            }
        }
    }
}

/// A screen update's read-only view of the console.
#[derive(Debug, Clone, Copy)]
pub struct Ctx<'a> {
    /// Telemetry, the simulator, the camera, the terminal.
    pub feeds: &'a Feeds,
    /// Who drives the arm now.
    pub driving: Driving,
}

impl<'a> Ctx<'a> {
    /// Latest telemetry, once the control loop has reported.
    pub fn telemetry(&self) -> Option<&'a ArmTelemetry> {
        self.feeds.telemetry.as_ref()
    }

    /// The simulated world (simulator mode only).
    pub fn sim(&self) -> Option<&'a SimSnapshot> {
        self.feeds.sim.as_ref()
    }

    /// The control loop's clock, seconds.
    pub fn now_s(&self) -> f64 {
        self.feeds.now_s()
    }
}
