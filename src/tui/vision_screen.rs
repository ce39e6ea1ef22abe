//! The vision screen's state: the block selected in the table (marked on the picture) and
//! whether the picture is frozen.

use super::ctx::Ctx;
use super::keys::VisionAction;

/// The vision screen's state.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct VisionScreen {
    /// Selected row of the detection table.
    pub selected: usize,
    /// The picture and the table are frozen.
    pub paused: bool,
}

impl VisionScreen {
    /// Carries out a vision key (the selection stays within the blocks detected).
    pub fn update(&mut self, a: VisionAction, ctx: &Ctx<'_>) {
        let n = ctx.feeds.detection_count();
        match a {
            VisionAction::SelectPrev => self.selected = self.selected.saturating_sub(1),
            VisionAction::SelectNext => {
                self.selected = (self.selected + 1).min(n.saturating_sub(1))
            }
            VisionAction::TogglePause => self.paused = !self.paused,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tui::test_feeds::{feeds, keys};

    #[test]
    fn without_detections_the_selection_stays_on_the_first_row() {
        let f = feeds(None);
        let mut v = VisionScreen::default();
        v.update(VisionAction::SelectNext, &keys(&f));
        assert_eq!(v.selected, 0);
        v.update(VisionAction::TogglePause, &keys(&f));
        assert!(v.paused);
        v.update(VisionAction::TogglePause, &keys(&f));
        assert!(!v.paused);
    }
}
