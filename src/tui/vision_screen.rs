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
    use crate::tui::preview::{Detected, PreviewSet, PreviewSpec, PreviewStyle};
    use crate::tui::test_feeds::{feeds, keys};
    use crate::vision::{BlockColour, Detection, FoundBy};
    use std::sync::Arc;

    fn block(color: BlockColour) -> Detection {
        Detection {
            color,
            pixel: [100.0, 100.0],
            world_mm: [0.0, 150.0, 38.0],
            yaw_rad: 0.0,
            level: 1,
            confidence: 0.9,
            found_by: FoundBy::DepthAndColor,
            contour: Vec::new(),
        }
    }

    fn two_blocks() -> Arc<PreviewSet> {
        let spec = PreviewSpec {
            panes: Vec::new(),
            detect: None,
            mask: None,
            style: PreviewStyle {
                crosshair: [255, 0, 255],
                mark: [0, 255, 0],
                no_depth: [90, 0, 0],
            },
        };
        Arc::new(PreviewSet {
            spec: Arc::new(spec),
            frame_seq: 1,
            panes: Vec::new(),
            detected: Some(Ok(Detected {
                blocks: vec![block(BlockColour::Red), block(BlockColour::Blue)],
                ms: 1.0,
            })),
            mask: None,
            work_ms: 0.0,
            rate_hz: 0.0,
        })
    }

    #[test]
    fn the_selection_stays_within_the_blocks_detected() {
        let none = feeds(None);
        let mut v = VisionScreen::default();
        v.update(VisionAction::SelectNext, &keys(&none));
        assert_eq!(v.selected, 0, "no detections: the first row");
        let mut f = feeds(None);
        f.preview = Some(two_blocks());
        for _ in 0..3 {
            v.update(VisionAction::SelectNext, &keys(&f));
        }
        assert_eq!(v.selected, 1, "the last of two blocks");
        v.update(VisionAction::SelectPrev, &keys(&f));
        v.update(VisionAction::SelectPrev, &keys(&f));
        assert_eq!(v.selected, 0);
        v.update(VisionAction::TogglePause, &keys(&f));
        assert!(v.paused);
        v.update(VisionAction::TogglePause, &keys(&f));
        assert!(!v.paused);
    }
}
