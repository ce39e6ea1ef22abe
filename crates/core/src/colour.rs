//! The eight block colours, in the order the tasks use them, and how each one looks: its
//! name in files, the simulated camera's surface colour, the overlay and map marks.

use serde::{Deserialize, Serialize};
use std::fmt;

/// A block colour. The order is the line and stack order of tasks 3 and 4.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum BlockColour {
    /// Black.
    Black,
    /// Red.
    Red,
    /// Orange.
    Orange,
    /// Yellow.
    Yellow,
    /// Green.
    Green,
    /// Blue.
    Blue,
    /// Violet.
    Violet,
    /// Pink.
    Pink,
}

impl BlockColour {
    /// All colours in resistor order, pink last.
    pub const ALL: [BlockColour; 8] = [
        BlockColour::Black,
        BlockColour::Red,
        BlockColour::Orange,
        BlockColour::Yellow,
        BlockColour::Green,
        BlockColour::Blue,
        BlockColour::Violet,
        BlockColour::Pink,
    ];

    /// Position in [`BlockColour::ALL`].
    pub fn index(self) -> usize {
        self as usize
    }

    /// Lower-case name, as in layout files.
    pub fn name(self) -> &'static str {
        match self {
            BlockColour::Black => "black",
            BlockColour::Red => "red",
            BlockColour::Orange => "orange",
            BlockColour::Yellow => "yellow",
            BlockColour::Green => "green",
            BlockColour::Blue => "blue",
            BlockColour::Violet => "violet",
            BlockColour::Pink => "pink",
        }
    }

    /// The colour with this name, if any.
    pub fn from_name(name: &str) -> Option<BlockColour> {
        BlockColour::ALL.into_iter().find(|c| c.name() == name)
    }

    /// Surface colour (sRGB, 0-1) under the nominal light, tuned so a rendered frame looks
    /// like the real Kinect frames (painted wood is not saturated).
    pub fn albedo(self) -> [f32; 3] {
        match self {
            BlockColour::Black => [0.13, 0.12, 0.13],
            BlockColour::Red => [0.66, 0.13, 0.17],
            BlockColour::Orange => [0.93, 0.40, 0.07],
            BlockColour::Yellow => [1.0, 0.86, 0.05],
            BlockColour::Green => [0.43, 0.57, 0.42],
            BlockColour::Blue => [0.36, 0.44, 0.70],
            BlockColour::Violet => [0.61, 0.37, 0.55],
            BlockColour::Pink => [0.95, 0.25, 0.45],
        }
    }

    /// The one-letter tag the console map draws.
    pub fn letter(self) -> char {
        match self {
            BlockColour::Black => 'k',
            BlockColour::Red => 'r',
            BlockColour::Orange => 'o',
            BlockColour::Yellow => 'y',
            BlockColour::Green => 'g',
            BlockColour::Blue => 'b',
            BlockColour::Violet => 'v',
            BlockColour::Pink => 'p',
        }
    }

    /// The colour an overlay draws this block's contour in, BGR. Black blocks are outlined
    /// in white so the line shows on the block.
    pub fn overlay_bgr(self) -> [u8; 3] {
        match self {
            BlockColour::Black => [255, 255, 255],
            BlockColour::Red => [0, 0, 230],
            BlockColour::Orange => [0, 140, 255],
            BlockColour::Yellow => [0, 230, 255],
            BlockColour::Green => [0, 200, 0],
            BlockColour::Blue => [255, 80, 0],
            BlockColour::Violet => [200, 40, 150],
            BlockColour::Pink => [180, 105, 255],
        }
    }
}

impl fmt::Display for BlockColour {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}
