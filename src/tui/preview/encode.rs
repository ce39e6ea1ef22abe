//! From pixels to something a terminal shows: ratatui-image's sixel, kitty, iTerm2 or half-
//! block encodings, or armlab's own ASCII rendering for terminals without colour (one
//! character a cell, more ink for brighter pixels).

use crate::tui::graphics::{Graphics, GraphicsMode};
use image::{DynamicImage, RgbImage};
use ratatui::layout::{Rect, Size};
use ratatui_image::protocol::Protocol;
use ratatui_image::protocol::halfblocks::Halfblocks;
use ratatui_image::protocol::iterm2::Iterm2;
use ratatui_image::protocol::kitty::Kitty;
use ratatui_image::protocol::sixel::Sixel;

/// Why a picture could not be encoded for the terminal.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum EncodeError {
    /// ratatui-image refused the picture.
    #[error("cannot encode the picture as {mode}: {source}")]
    Protocol {
        /// The encoding asked for.
        mode: &'static str,
        /// What ratatui-image said.
        source: ratatui_image::errors::Errors,
    },
}

/// Darkest to brightest.
pub const ASCII_RAMP: &[u8] = b" .:-=+*#%@";

/// An encoded picture.
#[derive(Clone)]
pub enum Picture {
    /// A ratatui-image protocol, drawn with its `Image` widget.
    Graphic(Protocol),
    /// ASCII lines, one a cell row.
    Text(Vec<String>),
}

impl Picture {
    /// What kind it is, for debug output.
    pub fn kind_name(&self) -> &'static str {
        match self {
            Picture::Graphic(Protocol::Halfblocks(_)) => "halfblocks",
            Picture::Graphic(Protocol::Sixel(_)) => "sixel",
            Picture::Graphic(Protocol::Kitty(_)) => "kitty",
            Picture::Graphic(Protocol::ITerm2(_)) => "iterm2",
            Picture::Text(_) => "ascii",
        }
    }
}

/// The pixel size a picture filling `cells` must have.
pub fn pixel_size(cells: Rect, g: &Graphics) -> (u32, u32) {
    let (cw, ch) = g.cell_px();
    (u32::from(cells.width) * cw, u32::from(cells.height) * ch)
}

/// Luminance 0-255 of an RGB pixel (Rec. 709 weights).
fn luma(p: &[u8; 3]) -> u32 {
    (2126 * u32::from(p[0]) + 7152 * u32::from(p[1]) + 722 * u32::from(p[2])) / 10_000
}

/// ASCII art of an image two pixels high per character.
pub fn ascii_lines(img: &RgbImage) -> Vec<String> {
    let (w, h) = img.dimensions();
    (0..h.div_ceil(2))
        .map(|row| {
            (0..w)
                .map(|x| {
                    let top = luma(&img.get_pixel(x, 2 * row).0);
                    let bottom = if 2 * row + 1 < h {
                        luma(&img.get_pixel(x, 2 * row + 1).0)
                    } else {
                        top
                    };
                    let l = (top + bottom) / 2;
                    let i = (l as usize * ASCII_RAMP.len() / 256).min(ASCII_RAMP.len() - 1);
                    ASCII_RAMP[i] as char
                })
                .collect()
        })
        .collect()
}

/// Encodes an image of [`pixel_size`] for `cells`. `kitty_id` names the picture in the
/// terminal, so a pane's next picture replaces its last instead of piling up.
pub fn encode(
    img: RgbImage,
    cells: Rect,
    g: &Graphics,
    kitty_id: u32,
) -> Result<Picture, EncodeError> {
    let size = Size::new(cells.width, cells.height);
    let dynamic = || DynamicImage::ImageRgb8(img.clone());
    let p = match g.mode {
        GraphicsMode::Ascii => return Ok(Picture::Text(ascii_lines(&img))),
        GraphicsMode::Halfblocks => Halfblocks::new(dynamic(), size).map(Protocol::Halfblocks),
        GraphicsMode::Sixel => Sixel::new(dynamic(), size, g.in_tmux).map(Protocol::Sixel),
        GraphicsMode::Kitty => Kitty::new(dynamic(), size, kitty_id, g.in_tmux, false, g.kitty_shm)
            .map(Protocol::Kitty),
        GraphicsMode::Iterm2 => Iterm2::new(dynamic(), size, g.in_tmux).map(Protocol::ITerm2),
    };
    p.map(Picture::Graphic)
        .map_err(|source| EncodeError::Protocol {
            mode: g.mode.name(),
            source,
        })
}

#[cfg(test)]
mod tests {
    use super::*;
    use image::Rgb;

    #[test]
    fn ascii_puts_more_ink_on_brighter_pixels() {
        let mut img = RgbImage::new(3, 4);
        img.put_pixel(1, 0, Rgb([255, 255, 255]));
        img.put_pixel(1, 1, Rgb([255, 255, 255]));
        img.put_pixel(2, 2, Rgb([128, 128, 128]));
        img.put_pixel(2, 3, Rgb([128, 128, 128]));
        assert_eq!(
            ascii_lines(&img),
            vec![" @ ".to_string(), "  +".to_string()]
        );
    }

    #[test]
    fn each_mode_encodes_to_its_protocol() {
        let cells = Rect::new(0, 0, 8, 3);
        for (mode, name) in [
            (GraphicsMode::Halfblocks, "halfblocks"),
            (GraphicsMode::Sixel, "sixel"),
            (GraphicsMode::Kitty, "kitty"),
            (GraphicsMode::Iterm2, "iterm2"),
            (GraphicsMode::Ascii, "ascii"),
        ] {
            let g = Graphics::fixed(mode);
            let (w, h) = pixel_size(cells, &g);
            let p = encode(RgbImage::new(w, h), cells, &g, 7).unwrap();
            assert_eq!(p.kind_name(), name);
            if let Picture::Graphic(proto) = &p {
                assert_eq!(proto.size(), Size::new(8, 3), "{name}");
            }
        }
    }
}
