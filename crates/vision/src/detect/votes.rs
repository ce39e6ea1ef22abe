//! How much of a depth face each colour covers: the votes that pick a face's colour (or
//! colours) and score it.

use crate::colors::BlockColour;
use opencv::core::Rect;

/// Per colour, the pixels of a face's surroundings its thresholds pass.
pub(crate) struct ColorVotes {
    /// Pixels per colour, by [`BlockColour::index`] (a pixel whose colour bits name several
    /// colours counts for each).
    per_color: [usize; 8],
    /// Pixels counted, at least 1 (so shares are finite).
    total: f64,
    /// The colours, most votes first; ties keep the resistor order (the sort is stable).
    order: Vec<BlockColour>,
}

impl ColorVotes {
    /// Counts the colour bits (`bits`: ROI pixels, rows `roi_width` long) under the pixels
    /// of `mask` (laid on `ebox`) that are set.
    pub fn count(bits: &[u8], roi_width: usize, ebox: Rect, mask: &[u8]) -> Self {
        let (ew, eh) = (ebox.width as usize, ebox.height as usize);
        // Count colour-bit patterns, then colours: one increment per pixel.
        let mut patterns = [0usize; 256];
        let mut total = 0usize;
        for v in 0..eh {
            let row = (ebox.y as usize + v) * roi_width + ebox.x as usize;
            for (g, b) in mask[v * ew..(v + 1) * ew].iter().zip(&bits[row..row + ew]) {
                if *g != 0 {
                    total += 1;
                    patterns[usize::from(*b)] += 1;
                }
            }
        }
        let mut per_color = [0usize; 8];
        for (b, &n) in patterns.iter().enumerate().skip(1) {
            for (c, v) in per_color.iter_mut().enumerate() {
                if b & (1 << c) != 0 {
                    *v += n;
                }
            }
        }
        let mut order: Vec<BlockColour> = BlockColour::ALL.to_vec();
        order.sort_by_key(|c| std::cmp::Reverse(per_color[c.index()]));
        ColorVotes {
            per_color,
            total: total.max(1) as f64,
            order,
        }
    }

    /// Pixels counted, at least 1.
    pub fn total(&self) -> f64 {
        self.total
    }

    /// The colour with the most votes.
    pub fn best(&self) -> BlockColour {
        self.order[0]
    }

    /// Pixels `color` covers.
    pub fn votes(&self, color: BlockColour) -> usize {
        self.per_color[color.index()]
    }

    /// Share of the counted pixels `color` covers, 0 to 1.
    pub fn share(&self, color: BlockColour) -> f64 {
        self.votes(color) as f64 / self.total
    }

    /// The colours covering at least 35 % of `block_area_px`: enough to be a block of their
    /// own, most votes first.
    pub fn block_sized(&self, block_area_px: f64) -> Vec<BlockColour> {
        self.order
            .iter()
            .copied()
            .filter(|c| self.votes(*c) as f64 >= 0.35 * block_area_px)
            .collect()
    }

    /// 0 to 1: how clearly the face is `color`: its share (full marks from 70 %), less up to
    /// half for the strongest other colour's share against it.
    pub fn color_score(&self, color: BlockColour) -> f64 {
        let frac = self.share(color);
        let rival = if color == self.best() {
            self.share(self.order[1])
        } else {
            self.share(self.best())
        };
        (frac / 0.7).min(1.0) * (1.0 - 0.5 * (rival / frac.max(1e-9)).min(1.0))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Bit `c` set for each colour index `c` given.
    fn bits_of(colors: &[BlockColour]) -> u8 {
        colors.iter().fold(0, |b, c| b | (1 << c.index()))
    }

    #[test]
    fn counts_only_under_the_mask_and_each_colour_a_pixel_names() {
        use BlockColour::{Blue, Red};
        // A 4-wide ROI; the window is its middle 2x2, the mask its left column.
        let red = bits_of(&[Red]);
        let both = bits_of(&[Red, Blue]);
        #[rustfmt::skip]
        let bits = [
            red, red, red, red,
            red, both, red, red,
            red, both, 0, red,
        ];
        let ebox = Rect::new(1, 1, 2, 2);
        let votes = ColorVotes::count(&bits, 4, ebox, &[1, 0, 1, 0]);
        assert_eq!((votes.votes(Red), votes.votes(Blue)), (2, 2));
        assert_eq!(votes.total(), 2.0);
        // A tie keeps the resistor order: red before blue.
        assert_eq!(votes.best(), Red);
        assert_eq!(votes.share(Blue), 1.0);
    }

    #[test]
    fn an_empty_mask_counts_one_pixel_so_shares_stay_finite() {
        let votes = ColorVotes::count(&[0; 4], 2, Rect::new(0, 0, 2, 2), &[0; 4]);
        assert_eq!(votes.total(), 1.0);
        assert_eq!(votes.share(BlockColour::Red), 0.0);
        assert_eq!(votes.color_score(BlockColour::Red), 0.0);
    }

    #[test]
    fn a_rival_colour_lowers_the_score_and_blocks_need_35_percent() {
        use BlockColour::{Blue, Green};
        let (g, b) = (bits_of(&[Green]), bits_of(&[Blue]));
        // 10 pixels: 7 green, 3 blue.
        let bits = [g, g, g, g, g, g, g, b, b, b];
        let votes = ColorVotes::count(&bits, 10, Rect::new(0, 0, 10, 1), &[1; 10]);
        assert_eq!(votes.best(), Green);
        // Green: a full 70 %, less half of 3/7.
        let expected = 1.0 - 0.5 * (0.3 / 0.7);
        assert!((votes.color_score(Green) - expected).abs() < 1e-12);
        // Blue against green: 0.3 / 0.7 of full marks, halved (green outweighs it).
        assert!((votes.color_score(Blue) - 0.3 / 0.7 * 0.5).abs() < 1e-12);
        assert_eq!(votes.block_sized(10.0), vec![Green]);
        assert_eq!(votes.block_sized(8.0), vec![Green, Blue]);
    }
}
