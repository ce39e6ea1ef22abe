//! Straight up with the block, along the access's line (or from where a descent that touched
//! something stopped, straight to the top).

use super::{Go, Phase, Tick};

use super::super::TickOut;
use super::super::error::RunError;
use super::super::run::Run;

/// Lifting the block.
#[derive(Debug)]
pub(in crate::runner) struct Lift {
    /// The descent stopped short of the block: the way up starts where it stopped.
    stopped_short: bool,
}

impl Lift {
    /// Lifting from where a descent ended (`stopped_short` of the block).
    pub fn after(stopped_short: bool) -> Self {
        Lift { stopped_short }
    }

    pub(super) fn tick(
        &mut self,
        run: &mut Run,
        tick: &Tick<'_>,
        out: &mut TickOut,
    ) -> Result<Option<Go>, RunError> {
        if run.motion.is_empty() {
            let plan = run.plan()?;
            let m = run.way_up(&plan.pick, self.stopped_short)?;
            run.start_passing_motions(tick.now_s, vec![m]);
        }
        Ok(run
            .run_motion(tick.now_s, tick.telemetry, out)?
            .then(|| Go::to(Phase::Transit, "lifted")))
    }
}
