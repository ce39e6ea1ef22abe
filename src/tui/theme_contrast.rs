//! How legible a theme is: each style's colours as xterm draws them by default, and the
//! contrast ratio between a style's text and the background it is drawn on (WCAG 2's
//! definition: 1 for none, 21 for black on white). A style without a background of its own
//! is drawn on the theme's painted background, or, when the theme paints none, on whatever the
//! terminal's is, light or dark.

use super::preview_spec::color_rgb;
use super::theme::Theme;
use ratatui::style::{Color, Style};

/// The least contrast of text (values, names, headers, log lines), as WCAG 2 AA asks of text.
pub const TEXT_CONTRAST: f64 = 4.5;

/// The least contrast of borders and secondary text (units, hints), as WCAG 2 asks of the
/// parts of an interface that are not its text.
pub const SECONDARY_CONTRAST: f64 = 3.0;

/// Terminal backgrounds a theme that paints none may meet: xterm's white, black, a dark grey
/// (VS Code, GNOME's dark), Solarized's light cream.
pub const TERMINAL_BACKGROUNDS: [[u8; 3]; 4] = [
    [255, 255, 255],
    [0, 0, 0],
    [0x1e, 0x1e, 0x1e],
    [0xfd, 0xf6, 0xe3],
];

/// The colour xterm draws for `c` by default (its 16 colours, the 256-colour cube and greys,
/// or the colour itself), as the camera pictures draw theme colours; None for the terminal's
/// own default (`Reset`).
pub fn xterm_rgb(c: Color) -> Option<[u8; 3]> {
    match c {
        Color::Reset => None,
        c => Some(color_rgb(Some(c), [0, 0, 0])),
    }
}

/// WCAG 2 relative luminance of an sRGB colour.
fn luminance(c: [u8; 3]) -> f64 {
    let lin = |v: u8| {
        let s = f64::from(v) / 255.0;
        if s <= 0.039_28 {
            s / 12.92
        } else {
            ((s + 0.055) / 1.055).powf(2.4)
        }
    };
    0.2126 * lin(c[0]) + 0.7152 * lin(c[1]) + 0.0722 * lin(c[2])
}

/// The contrast ratio of two colours, 1..21.
pub fn contrast(a: [u8; 3], b: [u8; 3]) -> f64 {
    let (la, lb) = (luminance(a), luminance(b));
    (la.max(lb) + 0.05) / (la.min(lb) + 0.05)
}

/// The least contrast `style` has on every background it may be drawn on in `theme`: its own,
/// else the theme's painted one, else each of [`TERMINAL_BACKGROUNDS`]. A style without a
/// text colour is drawn in the terminal's own, which may be light or dark: it counts as 1.
pub fn least_contrast(theme: &Theme, style: Style) -> f64 {
    let Some(fg) = style.fg.and_then(xterm_rgb) else {
        return 1.0;
    };
    let own = style.bg.or(theme.background).and_then(xterm_rgb);
    match own {
        Some(bg) => contrast(fg, bg),
        None => TERMINAL_BACKGROUNDS
            .iter()
            .map(|&bg| contrast(fg, bg))
            .fold(f64::INFINITY, f64::min),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tui::theme::BUILTIN_THEMES;

    #[test]
    fn contrast_ratios_are_wcags() {
        assert!((contrast([0, 0, 0], [255, 255, 255]) - 21.0).abs() < 1e-9);
        assert!((contrast([90, 90, 90], [90, 90, 90]) - 1.0).abs() < 1e-9);
        // xterm's "gray" on its white background: the invisible readout of a real xterm.
        let gray = xterm_rgb(Color::Gray).unwrap();
        assert!(contrast(gray, [255, 255, 255]) < 1.3);
        assert_eq!(xterm_rgb(Color::Indexed(16)), Some([0, 0, 0]));
        assert_eq!(xterm_rgb(Color::Indexed(231)), Some([255, 255, 255]));
        assert_eq!(xterm_rgb(Color::Indexed(244)), Some([128, 128, 128]));
    }

    #[test]
    fn every_built_in_theme_is_legible_on_any_terminal_background() {
        for (name, _) in BUILTIN_THEMES {
            let t = Theme::builtin(name).unwrap();
            let s = &t.styles;
            let text = [
                ("text", s.text),
                ("title", s.title),
                ("header", s.header),
                ("value", s.value),
                ("value_good", s.value_good),
                ("value_warn", s.value_warn),
                ("value_bad", s.value_bad),
                ("selected", s.selected),
                ("key", s.key),
                ("status", s.status),
                ("estop_banner", s.estop_banner),
                ("alarm", s.alarm),
                ("log_info", s.log_info),
                ("log_warn", s.log_warn),
                ("log_error", s.log_error),
                ("accent", s.accent),
            ];
            let secondary = [
                ("dim", s.dim),
                ("border", s.border),
                ("border_focus", s.border_focus),
            ];
            let mut failures = Vec::new();
            for (least, styles) in [
                (TEXT_CONTRAST, &text[..]),
                (SECONDARY_CONTRAST, &secondary[..]),
            ] {
                for (key, style) in styles {
                    let c = least_contrast(&t, *style);
                    if c < least {
                        failures.push(format!("{key} {c:.2} (at least {least})"));
                    }
                }
            }
            assert!(failures.is_empty(), "theme {name}: {failures:?}");
        }
    }
}
