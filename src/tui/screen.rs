//! The console's screens. Each has a fixed function key (so a screen added later never moves
//! another's key), a title for the tab line, and says whether it needs camera frames (the
//! camera renders or reads only while such a screen is shown).
//!
//! Adding a screen: a variant here with its key and title, its key table in `keymap.rs`
//! (plus a line in `App::screen_tables`), a type in its own file that owns the screen's state
//! and updates it from an action and a `Ctx` into an `Outcome` (a line in `App::act`
//! dispatches to it), and its view in `view/` drawing that state with a `DrawCtx`. The tab
//! line, the status line, the help overlay and `Tab` cycling follow from these tables.

/// One screen of the console.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Screen {
    /// Joints, pose, jog, bus, the simulator's map, the log.
    Dashboard,
    /// Teaching waypoints, saving and loading paths, replaying them.
    Teach,
    /// The camera calibration wizard.
    Calibrate,
    /// The live frame with the detected blocks.
    Vision,
    /// Tuning the colour thresholds.
    Hsv,
    /// Starting, following and aborting the five tasks.
    Tasks,
    /// The whole event log.
    Log,
}

impl Screen {
    /// Every screen, in tab order.
    pub const ALL: [Screen; 7] = [
        Screen::Dashboard,
        Screen::Teach,
        Screen::Calibrate,
        Screen::Vision,
        Screen::Hsv,
        Screen::Tasks,
        Screen::Log,
    ];

    /// Title in the tab line and the help.
    pub fn title(self) -> &'static str {
        match self {
            Screen::Dashboard => "Dashboard",
            Screen::Teach => "Teach",
            Screen::Calibrate => "Calibrate",
            Screen::Vision => "Vision",
            Screen::Hsv => "HSV",
            Screen::Tasks => "Tasks",
            Screen::Log => "Log",
        }
    }

    /// The function key that shows the screen (the tab order: F1 to F7).
    pub fn function_key(self) -> u8 {
        match self {
            Screen::Dashboard => 1,
            Screen::Teach => 2,
            Screen::Calibrate => 3,
            Screen::Vision => 4,
            Screen::Hsv => 5,
            Screen::Tasks => 6,
            Screen::Log => 7,
        }
    }

    /// Whether the screen shows camera frames.
    pub fn uses_camera(self) -> bool {
        matches!(self, Screen::Calibrate | Screen::Vision | Screen::Hsv)
    }

    /// The screen `d` places after this one in tab order (wrapping).
    pub fn cycle(self, d: i32) -> Screen {
        let n = Self::ALL.len() as i32;
        let i = Self::ALL.iter().position(|s| *s == self).unwrap_or(0) as i32;
        Self::ALL[(i + d).rem_euclid(n) as usize]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_are_distinct_and_tab_cycles_through_all() {
        let mut keys: Vec<u8> = Screen::ALL.iter().map(|s| s.function_key()).collect();
        keys.sort_unstable();
        keys.dedup();
        assert_eq!(keys.len(), Screen::ALL.len());
        let mut s = Screen::Dashboard;
        for _ in 0..Screen::ALL.len() {
            s = s.cycle(1);
        }
        assert_eq!(s, Screen::Dashboard);
        assert_eq!(Screen::Dashboard.cycle(-1), Screen::Log);
    }
}
