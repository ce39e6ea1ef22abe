//! The simulated board's layouts as the keys lay them out: the seed the next layout from the
//! keyboard gets, and whether the board is still as its layout started (no run has touched it
//! since). The dashboard lays layouts out and resets them; the tasks screen runs on a fresh
//! board as it is, or lays its task's layout out first. Both change this, nothing else does.

use super::msg::{Effect, LogLevel, SimRequest};
use super::outcome::Outcome;
use crate::sim::{LayoutRules, TaskId, generate};

/// The board's layout state.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SimBoard {
    /// Seed of the next task layout loaded from the keyboard.
    pub next_seed: u64,
    /// The simulated board is as its layout started, no run has touched it.
    pub fresh: bool,
}

impl Default for SimBoard {
    fn default() -> Self {
        SimBoard {
            next_seed: 1,
            // The console lays out task 1 when it starts on the simulator.
            fresh: true,
        }
    }
}

impl SimBoard {
    /// Lays `task`'s layout out with the next seed (on the simulator only), saying so; true
    /// when the layout is on its way to the board.
    pub fn lay_out(&mut self, task: TaskId, on_sim: bool, out: &mut Outcome) -> bool {
        if !on_sim {
            out.say(
                LogLevel::Warn,
                "task layouts load only on the simulator; on a real arm, lay the blocks out by hand",
            );
            return false;
        }
        let seed = self.next_seed;
        self.next_seed += 1;
        match generate(task, seed, &LayoutRules::default()) {
            Ok(layout) => {
                out.say(
                    LogLevel::Info,
                    format!(
                        "{} layout, seed {seed} (armlab sim render --task {} --seed {seed} draws it)",
                        task.title(),
                        task.number().map_or("teach".to_string(), |n| n.to_string())
                    ),
                );
                self.fresh = true;
                out.push(Effect::Sim(SimRequest::Load(Box::new(layout))));
                true
            }
            Err(e) => {
                out.say(LogLevel::Error, e.to_string());
                false
            }
        }
    }

    /// Puts the layout back as it started.
    pub fn reset(&mut self, out: &mut Outcome) {
        self.fresh = true;
        out.push(Effect::Sim(SimRequest::Reset));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_layout_takes_the_next_seed_and_a_real_arm_gets_none() {
        let mut b = SimBoard {
            next_seed: 4,
            fresh: false,
        };
        let mut out = Outcome::none();
        assert!(b.lay_out(TaskId::LineUp, true, &mut out));
        let [Effect::Sim(SimRequest::Load(layout))] = out.effects.as_slice() else {
            panic!("{out:?}")
        };
        assert_eq!((layout.task, layout.seed), (Some(TaskId::LineUp), Some(4)));
        assert!(out.notices[0].message && out.texts()[0].contains("seed 4"));
        assert_eq!(b.next_seed, 5);
        assert!(b.fresh);

        let mut real = Outcome::none();
        assert!(!b.lay_out(TaskId::LineUp, false, &mut real));
        assert!(real.effects.is_empty());
        assert!(real.texts()[0].contains("only on the simulator"));
        assert_eq!(b.next_seed, 5, "a refused layout uses no seed");
    }
}
