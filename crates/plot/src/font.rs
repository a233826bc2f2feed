//! The one font every figure uses: DejaVu Sans, embedded in the binary and
//! registered with plotters' `ab_glyph` renderer, so that drawing never asks
//! fontconfig or the system for a font (results are the same on every host,
//! and a headless CI box without fonts still renders). Licence:
//! `assets/DejaVu-LICENSE.txt`.

use std::sync::OnceLock;

use plotters::style::{register_font, FontDesc, FontFamily, FontStyle, TextStyle};

use crate::PlotError;

/// DejaVu Sans Book (Bitstream Vera licence, see assets/DejaVu-LICENSE.txt).
static REGULAR: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");
/// DejaVu Sans Bold, for panel titles.
static BOLD: &[u8] = include_bytes!("../assets/DejaVuSans-Bold.ttf");

/// Family name the fonts are registered under and that every text uses. The
/// SVG backend writes it verbatim as `font-family`, where it is a CSS list:
/// viewers with DejaVu Sans draw the same glyphs as the PNG, others fall back
/// to their sans-serif.
pub(crate) const FAMILY: &str = "DejaVu Sans, sans-serif";
/// plotters' default family, registered too so that no text plotters styles
/// on its own can miss a font.
const DEFAULT_FAMILY: &str = "sans-serif";

/// Register the embedded fonts exactly once per process.
///
/// `register_font` only fails when the bytes are not a parsable font, which
/// for `include_bytes!` data is a build defect, but it is still reported as
/// a typed error rather than a panic.
pub(crate) fn ensure_registered() -> Result<(), PlotError> {
    static REGISTERED: OnceLock<Result<(), &'static str>> = OnceLock::new();
    REGISTERED
        .get_or_init(|| {
            for family in [FAMILY, DEFAULT_FAMILY] {
                register_font(family, FontStyle::Normal, REGULAR).map_err(|_| "DejaVuSans.ttf")?;
                register_font(family, FontStyle::Bold, BOLD).map_err(|_| "DejaVuSans-Bold.ttf")?;
            }
            Ok(())
        })
        .map_err(|file| PlotError::Font { file })
}

/// plotters' font "size" is not the em: its ab_glyph layout and its SVG
/// backend both take em = size / 1.24, so sizes here are given as em pixels
/// (what CSS calls font-size) and converted.
const SIZE_PER_EM: f64 = 1.24;

/// A regular-weight font whose em is `em_px` pixels.
pub(crate) fn regular(em_px: f64) -> FontDesc<'static> {
    FontDesc::new(
        FontFamily::Name(FAMILY),
        em_px * SIZE_PER_EM,
        FontStyle::Normal,
    )
}

/// A bold font whose em is `em_px` pixels.
pub(crate) fn bold(em_px: f64) -> FontDesc<'static> {
    FontDesc::new(
        FontFamily::Name(FAMILY),
        em_px * SIZE_PER_EM,
        FontStyle::Bold,
    )
}

/// Black text in `font`.
pub(crate) fn text(font: FontDesc<'static>) -> TextStyle<'static> {
    TextStyle::from(font).color(&plotters::style::BLACK)
}

/// Width of `s` in pixels when drawn in `font` (0 for empty text).
///
/// plotters' ab_glyph layout sums glyph advances, which is what the
/// rasteriser draws, so this is the width the label areas must hold.
pub(crate) fn width_px(font: &FontDesc<'_>, s: &str) -> Result<u32, PlotError> {
    if s.is_empty() {
        return Ok(0);
    }
    font.box_size(s)
        .map(|(w, _)| w)
        .map_err(|e| PlotError::Draw {
            message: format!("measuring text {s:?}: {e}"),
        })
}

/// Greedy word wrap of `s` to lines no wider than `max_px` (a single word
/// wider than that stays on its own line rather than being cut).
pub(crate) fn wrap(font: &FontDesc<'_>, s: &str, max_px: u32) -> Result<Vec<String>, PlotError> {
    let mut lines = Vec::new();
    for para in s.lines() {
        let mut line = String::new();
        for word in para.split_whitespace() {
            let candidate = if line.is_empty() {
                word.to_string()
            } else {
                format!("{line} {word}")
            };
            if line.is_empty() || width_px(font, &candidate)? <= max_px {
                line = candidate;
            } else {
                lines.push(std::mem::replace(&mut line, word.to_string()));
            }
        }
        if !line.is_empty() {
            lines.push(line);
        }
    }
    Ok(lines)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn embedded_fonts_register_and_measure() {
        ensure_registered().unwrap();
        // Called twice: the Once keeps the first result and does not re-register.
        ensure_registered().unwrap();
        let f = regular(14.0);
        let w_i = width_px(&f, "iiii").unwrap();
        let w_m = width_px(&f, "MMMM").unwrap();
        // ab_glyph scales by the font's line height (ascent 1901 + descent
        // 483 = 2384 units); size = 14 * 1.24 = 17.36 px. DejaVu's "M" advance
        // is 1767 units, "i" 569: four M = 4 * 1767 * 17.36 / 2384 = 51.5 px,
        // four i = 16.6 px (truncated to whole pixels).
        assert!((50..=52).contains(&w_m), "MMMM {w_m}px");
        assert!((15..=17).contains(&w_i), "iiii {w_i}px");
        assert_eq!(width_px(&f, "").unwrap(), 0);
    }

    #[test]
    fn wrap_breaks_between_words() {
        ensure_registered().unwrap();
        let f = regular(14.0);
        let one = width_px(&f, "alpha beta")
            .unwrap()
            .max(width_px(&f, "gamma delta").unwrap());
        let lines = wrap(&f, "alpha beta gamma delta", one).unwrap();
        assert_eq!(lines, vec!["alpha beta", "gamma delta"]);
        let lines = wrap(&f, "averyveryverylongword x", 10).unwrap();
        assert_eq!(lines, vec!["averyveryverylongword", "x"]);
        assert!(wrap(&f, "   ", 100).unwrap().is_empty());
    }
}
