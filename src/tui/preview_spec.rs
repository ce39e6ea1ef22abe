//! What a camera screen wants from the camera, as a [`PreviewSpec`] for the worker: a pure
//! function of the screen's state, the feeds (the terminal size, the graphics) and the
//! perception settings, so the runtime can send a new job only when it changes (or a new
//! frame comes).

use super::calib::{CalibStep, CalibrateScreen};
use super::feeds::Feeds;
use super::graphics::Graphics;
use super::hsv_tune::HsvScreen;
use super::layout;
use super::preview::{
    DetectSpec, Mark, MaskSpec, PaneId, PaneKind, PaneSpec, PreviewSpec, PreviewStyle,
};
use super::theme::Theme;
use super::vision_screen::VisionScreen;
use super::vision_setup::VisionSetup;
use ratatui::style::Color;

/// A theme colour as RGB for drawing into pictures (named colours as xterm shows them).
pub fn color_rgb(c: Option<Color>, fallback: [u8; 3]) -> [u8; 3] {
    match c {
        Some(Color::Rgb(r, g, b)) => [r, g, b],
        Some(Color::Black) => [0, 0, 0],
        Some(Color::Red) => [205, 0, 0],
        Some(Color::Green) => [0, 205, 0],
        Some(Color::Yellow) => [205, 205, 0],
        Some(Color::Blue) => [0, 0, 238],
        Some(Color::Magenta) => [205, 0, 205],
        Some(Color::Cyan) => [0, 205, 205],
        Some(Color::Gray) => [229, 229, 229],
        Some(Color::DarkGray) => [127, 127, 127],
        Some(Color::LightRed) => [255, 0, 0],
        Some(Color::LightGreen) => [0, 255, 0],
        Some(Color::LightYellow) => [255, 255, 0],
        Some(Color::LightBlue) => [92, 92, 255],
        Some(Color::LightMagenta) => [255, 0, 255],
        Some(Color::LightCyan) => [0, 255, 255],
        Some(Color::White) => [255, 255, 255],
        Some(Color::Indexed(i)) => indexed_rgb(i),
        _ => fallback,
    }
}

/// The xterm 256-colour palette.
fn indexed_rgb(i: u8) -> [u8; 3] {
    const BASE: [[u8; 3]; 16] = [
        [0, 0, 0],
        [205, 0, 0],
        [0, 205, 0],
        [205, 205, 0],
        [0, 0, 238],
        [205, 0, 205],
        [0, 205, 205],
        [229, 229, 229],
        [127, 127, 127],
        [255, 0, 0],
        [0, 255, 0],
        [255, 255, 0],
        [92, 92, 255],
        [255, 0, 255],
        [0, 255, 255],
        [255, 255, 255],
    ];
    match i {
        0..=15 => BASE[usize::from(i)],
        16..=231 => {
            let n = i - 16;
            let level = |v: u8| if v == 0 { 0 } else { 55 + 40 * v };
            [level(n / 36), level(n / 6 % 6), level(n % 6)]
        }
        _ => {
            let g = 8 + 10 * (i - 232);
            [g, g, g]
        }
    }
}

/// The theme's colours for marks drawn into pictures.
pub fn style(theme: &Theme) -> PreviewStyle {
    PreviewStyle {
        crosshair: color_rgb(theme.accent().fg, [255, 0, 255]),
        mark: color_rgb(theme.good().fg, [0, 255, 0]),
        no_depth: color_rgb(theme.bad().fg, [160, 0, 0]).map(|v| v / 2),
    }
}

fn marks(graphics: &Graphics, crosshair: Option<[f64; 2]>, taken: &[[f64; 2]]) -> Vec<Mark> {
    // Text modes draw marks as characters from the current state instead.
    if graphics.mode.is_text() {
        return Vec::new();
    }
    taken
        .iter()
        .map(|&at_px| Mark {
            at_px,
            crosshair: false,
        })
        .chain(crosshair.map(|at_px| Mark {
            at_px,
            crosshair: true,
        }))
        .collect()
}

/// The smallest blob the HSV screen counts: a face side 60 % of the smallest block face the
/// detector accepts, at the board's distance.
fn min_blob_area_px(vision: &VisionSetup) -> f64 {
    let Some(colors) = &vision.colors else {
        return 50.0;
    };
    let (fx, dist) = match &vision.calib {
        Some(c) => {
            let z = c
                .camera_to_world()
                .inverse()
                .map_or(950.0, |m| m.apply([0.0; 3])[2]);
            (c.intrinsics.fx, if z > 0.0 { z } else { 950.0 })
        }
        None => (526.0, 950.0),
    };
    let side = 0.6 * colors.detector.min_face_side_mm * fx / dist;
    side * side
}

/// The calibration screen's picture (colour or depth) and its loupe.
pub fn calibrate(w: &CalibrateScreen, feeds: &Feeds, style: PreviewStyle) -> PreviewSpec {
    let g = &feeds.graphics;
    let cell = g.cell_px();
    let l = layout::calibrate(layout::chrome(feeds.area).body, feeds.picture_px(), cell);
    let depth = w.shows_depth();
    let (kind, taken) = if depth {
        (PaneKind::Depth { gain: w.gain() }, &w.depth_px)
    } else {
        (PaneKind::Rgb, &w.rgb_px)
    };
    let cross = w.has_crosshair().then_some(w.crosshair);
    let mut panes = vec![PaneSpec {
        id: PaneId::Main,
        cells: l.picture,
        kind,
        marks: marks(g, cross, taken),
    }];
    if w.step != CalibStep::World {
        panes.push(PaneSpec {
            id: PaneId::Loupe,
            cells: l.loupe,
            kind: PaneKind::Loupe {
                depth,
                centre: w.crosshair,
                across_px: layout::loupe_across_px(l.loupe, cell, g.mode.is_text()),
                gain: w.gain(),
            },
            marks: marks(g, cross, &[]),
        });
    }
    PreviewSpec {
        panes,
        detect: None,
        mask: None,
        style,
    }
}

/// The vision screen's overlay and detection; `None` while it is paused.
pub fn vision(
    v: &VisionScreen,
    feeds: &Feeds,
    vision: &VisionSetup,
    style: PreviewStyle,
) -> Option<PreviewSpec> {
    if v.paused {
        return None;
    }
    let g = &feeds.graphics;
    let l = layout::vision(
        layout::chrome(feeds.area).body,
        feeds.picture_px(),
        g.cell_px(),
    );
    let selected = feeds
        .detected()
        .and_then(|d| d.blocks.get(v.selected))
        .map(|b| b.pixel);
    let detect = match (&vision.calib, &vision.colors) {
        (Some(calib), Some(colors)) => Some(DetectSpec {
            calib: calib.clone(),
            colors: colors.clone(),
            revision: vision.revision,
        }),
        _ => None,
    };
    Some(PreviewSpec {
        panes: vec![PaneSpec {
            id: PaneId::Main,
            cells: l.picture,
            kind: PaneKind::Overlay,
            marks: marks(g, selected, &[]),
        }],
        detect,
        mask: None,
        style,
    })
}

/// The HSV screen's frame and the mask of the colour tuned.
pub fn hsv(h: &HsvScreen, feeds: &Feeds, vision: &VisionSetup, style: PreviewStyle) -> PreviewSpec {
    let g = &feeds.graphics;
    let l = layout::hsv(
        layout::chrome(feeds.area).body,
        feeds.picture_px(),
        g.cell_px(),
    );
    let mask = vision.colors.as_ref().map(|c| MaskSpec {
        ranges: c.ranges(h.colour).to_vec(),
        params: c.detector.clone(),
        min_area_px: min_blob_area_px(vision),
    });
    let cross = Some(h.crosshair);
    PreviewSpec {
        panes: vec![
            PaneSpec {
                id: PaneId::Main,
                cells: l.frame,
                kind: PaneKind::Rgb,
                marks: marks(g, cross, &[]),
            },
            PaneSpec {
                id: PaneId::Side,
                cells: l.mask,
                kind: PaneKind::Mask,
                marks: marks(g, cross, &[]),
            },
        ],
        detect: None,
        mask,
        style,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn palette_colours() {
        assert_eq!(indexed_rgb(196), [255, 0, 0]);
        assert_eq!(indexed_rgb(16), [0, 0, 0]);
        assert_eq!(indexed_rgb(244), [128, 128, 128]);
        assert_eq!(color_rgb(Some(Color::Rgb(1, 2, 3)), [9; 3]), [1, 2, 3]);
        assert_eq!(color_rgb(None, [9; 3]), [9; 3]);
    }
}
