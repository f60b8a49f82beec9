//! The embedded font: registration with plotters, horizontal metrics from
//! `ab_glyph`, and a glyph-placement fix for bitmap text.
//!
//! plotters 0.3.7 with the `ab_glyph` feature places every glyph at the pen
//! position *without its left side bearing* (it drops `px_bounds().min.x`), so
//! bitmap text has visibly uneven spacing — "cl" collapses into "d" and a gap
//! opens after every "l". The SVG backend emits `<text>` and is unaffected.
//! For bitmaps we therefore draw text one glyph at a time at positions
//! computed from the font's advance widths, left side bearings and kerning
//! pairs, as `ab_glyph` reads them from the embedded TrueType file.

use std::sync::OnceLock;

use ab_glyph::{Font, FontRef};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::{register_font, FontStyle, FontTransform};

use crate::error::render_err;
use crate::PlotError;

/// DejaVu Sans (licence: `assets/DejaVuSans-LICENSE.txt`).
static FONT_DATA: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");

/// The embedded font, parsed once (`None` if it cannot be parsed).
fn font() -> Option<&'static FontRef<'static>> {
    static FONT: OnceLock<Option<FontRef<'static>>> = OnceLock::new();
    FONT.get_or_init(|| FontRef::try_from_slice(FONT_DATA).ok())
        .as_ref()
}

/// Registers the embedded font with plotters once per process. It must
/// happen before any plotters `FontDesc` is created: plotters resolves the
/// font when the descriptor is built, not when text is drawn.
pub(crate) fn ensure_registered() -> Result<(), PlotError> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    let ok = *REGISTERED.get_or_init(|| {
        font().is_some() && register_font("sans-serif", FontStyle::Normal, FONT_DATA).is_ok()
    });
    if ok {
        Ok(())
    } else {
        Err(PlotError::Font(
            "the embedded DejaVu Sans could not be parsed".into(),
        ))
    }
}

/// A plotters text style in the embedded font.
pub(crate) fn style(size: f64) -> TextStyle<'static> {
    ("sans-serif", size).into_font().color(&BLACK)
}

/// One glyph of a laid-out string.
struct Placed {
    /// The character.
    c: char,
    /// Pen position in pixels, relative to the start of the string.
    pen: f64,
    /// Left side bearing in pixels.
    lsb: f64,
}

/// Lays out `text` at font `size`: pen position and left bearing of each
/// glyph, plus the total advance, in pixels.
///
/// `size` is what plotters (and `ab_glyph`'s `PxScale`) call the font size:
/// the pixel height of ascent − descent, so a font unit is
/// `size / height_unscaled` pixels. The pen advances by each glyph's advance
/// width plus the kerning with the previous glyph. The scale is applied in
/// `f64` to the font's integer unit metrics (`ab_glyph`'s `ScaleFont` would
/// do the same in `f32`).
fn layout(font: &FontRef<'_>, text: &str, size: f64) -> (Vec<Placed>, f64) {
    let scale = size / f64::from(font.height_unscaled());
    let mut pen = 0.0;
    let mut prev = None;
    let mut out = Vec::with_capacity(text.len());
    for c in text.chars() {
        let g = font.glyph_id(c);
        if let Some(p) = prev {
            pen += f64::from(font.kern_unscaled(p, g)) * scale;
        }
        out.push(Placed {
            c,
            pen,
            lsb: f64::from(font.h_side_bearing_unscaled(g)) * scale,
        });
        pen += f64::from(font.h_advance_unscaled(g)) * scale;
        prev = Some(g);
    }
    (out, pen)
}

/// Advance width of `text` in pixels at font `size` (0 if the font cannot
/// be parsed, which [`ensure_registered`] reports before anything is drawn).
pub(crate) fn text_width(text: &str, size: f64) -> f64 {
    font().map_or(0.0, |f| layout(f, text, size).1)
}

/// Cap height and descender depth as fractions of the plotters font size
/// (DejaVu Sans: 1493 and 483 units of 2384). Anchors refer to the box from
/// cap top to descender bottom, which also matches how plotters' SVG backend
/// anchors `<text>` (`dy` of 0.76 em / 0.5 ex / −0.5 ex).
const CAP: f64 = 0.626;
const DESC: f64 = 0.203;

/// Size of `text` (width, height of the cap-top-to-descender box) in pixels.
pub(crate) fn text_size(style: &TextStyle<'_>, text: &str) -> (i32, i32) {
    let size = style.font.get_size();
    let w = text_width(text, size);
    (w.ceil() as i32, ((CAP + DESC) * size).round() as i32)
}

/// How text reaches the canvas.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum TextMode {
    /// Hand the whole string to the backend (SVG: becomes one `<text>`).
    Backend,
    /// Place each glyph ourselves (bitmap; works around the plotters bug).
    PerGlyph,
}

/// Draws `text` with its anchor at `pos` (area coordinates). `rotate` turns
/// it to read bottom-to-top (for y-axis labels); anchors are then relative to
/// the rotated text.
pub(crate) fn draw_text<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    text: &str,
    style: &TextStyle<'_>,
    pos: (i32, i32),
    (h, v): (HPos, VPos),
    rotate: bool,
    mode: TextMode,
) -> Result<(), PlotError> {
    if text.is_empty() {
        return Ok(());
    }
    let trans = if rotate {
        FontTransform::Rotate270
    } else {
        FontTransform::None
    };
    let style = style.transform(trans.clone());
    let (Some(font), TextMode::PerGlyph) = (font(), mode) else {
        return area
            .draw_text(text, &style.pos(Pos::new(h, v)), pos)
            .map_err(render_err);
    };
    let size = style.font.get_size();
    let (glyphs, width) = layout(font, text, size);
    let u0 = match h {
        HPos::Left => 0.0,
        HPos::Center => -width / 2.0,
        HPos::Right => -width,
    };
    // plotters puts the baseline of a top-anchored glyph at size / 2.
    let baseline = match v {
        VPos::Top => CAP * size,
        VPos::Center => (CAP - DESC) / 2.0 * size,
        VPos::Bottom => -DESC * size,
    };
    let v0 = (baseline - size / 2.0).round() as i32;
    let glyph_style = style.pos(Pos::new(HPos::Left, VPos::Top));
    let mut buf = [0u8; 4];
    for Placed { c, pen, lsb } in glyphs {
        if c.is_whitespace() {
            continue;
        }
        let u = (u0 + pen).floor() as i32 + lsb.floor() as i32;
        let (dx, dy) = trans.transform(u, v0);
        area.draw_text(
            c.encode_utf8(&mut buf),
            &glyph_style,
            (pos.0 + dx, pos.1 + dy),
        )
        .map_err(render_err)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A font size at which one pixel is one font unit.
    fn unit_size() -> f64 {
        f64::from(font().unwrap().height_unscaled())
    }

    #[test]
    fn widths_are_the_fonts_advances() {
        // DejaVu Sans 2.37 hmtx: 'l' 569, 'A' 1401, ' ' 651, '0' 1303 units
        // (ascender 1901, descender -483: 2384 units of plotters' "size").
        let s = unit_size();
        assert_eq!(s, 2384.0);
        assert_eq!(text_width("l", s), 569.0);
        assert_eq!(text_width("A", s), 1401.0);
        assert_eq!(text_width(" ", s), 651.0);
        assert_eq!(text_width("00", s), 2.0 * 1303.0);
        // widths scale linearly with the size
        assert!(
            (text_width("time t [s]", 2.0 * s) - 2.0 * text_width("time t [s]", s)).abs() < 1e-9
        );
        assert!((text_width("l", 23.84) - 5.69).abs() < 1e-12);
        assert_eq!(text_width("", 17.0), 0.0);
    }

    #[test]
    fn kerning_pairs_tighten_the_layout() {
        let s = unit_size();
        // kern table: A–V −131 units, T–o −348 units
        assert_eq!(text_width("AV", s), 2.0 * 1401.0 - 131.0);
        assert_eq!(
            text_width("To", s),
            text_width("T", s) + text_width("o", s) - 348.0
        );
        // no pair: the sum of the advances
        assert_eq!(text_width("ll", s), 2.0 * 569.0);
    }

    #[test]
    fn glyphs_are_placed_at_pen_plus_bearing() {
        let f = font().unwrap();
        let (glyphs, width) = layout(f, "AVl", unit_size());
        let pens: Vec<f64> = glyphs.iter().map(|g| g.pen).collect();
        assert_eq!(pens, vec![0.0, 1401.0 - 131.0, 2.0 * 1401.0 - 131.0]);
        let lsbs: Vec<f64> = glyphs.iter().map(|g| g.lsb).collect();
        assert_eq!(lsbs, vec![16.0, 16.0, 193.0]);
        assert_eq!(width, 2.0 * 1401.0 - 131.0 + 569.0);
    }

    #[test]
    fn cap_and_descender_constants_match_the_font() {
        let f = font().unwrap();
        let h = f64::from(f.height_unscaled());
        let cap = f
            .outline(f.glyph_id('H'))
            .map(|o| f64::from(o.bounds.min.y.max(o.bounds.max.y)))
            .unwrap();
        assert!((cap / h - CAP).abs() < 5e-4, "cap {}", cap / h);
        let desc = -f64::from(f.descent_unscaled());
        assert!((desc / h - DESC).abs() < 5e-4, "desc {}", desc / h);
        let st = style(20.0);
        assert_eq!(
            text_size(&st, "Ag"),
            (text_width("Ag", 20.0).ceil() as i32, 17)
        );
    }

    #[test]
    fn metrics_agree_with_plotters_layout() {
        ensure_registered().unwrap();
        for size in [12.0, 17.0, 23.5] {
            let st = style(size);
            for text in [
                "closed loop",
                "AVATAR To",
                "time t [s]",
                "±ε = ±0.001",
                "x_i [-]",
                "Ж→?",
            ] {
                let ours = text_width(text, size);
                let theirs = f64::from(st.font.box_size(text).unwrap().0);
                // plotters truncates to whole pixels
                assert!(
                    (ours - theirs).abs() <= 1.0,
                    "{text:?} @ {size}: ours {ours}, plotters {theirs}"
                );
            }
        }
    }

    #[test]
    fn unmapped_characters_use_the_missing_glyph() {
        let f = font().unwrap();
        let notdef = f64::from(f.h_advance_unscaled(ab_glyph::GlyphId(0)));
        // U+E000 is a private-use code point DejaVu Sans does not map
        assert_eq!(f.glyph_id('\u{E000}').0, 0);
        assert_eq!(text_width("\u{E000}", unit_size()), notdef);
    }

    /// Columns of a bitmap holding any dark pixel, after drawing `text`
    /// left-anchored at x = 50 in `mode`.
    fn inked_columns(text: &str, size: f64, mode: TextMode) -> Vec<u32> {
        ensure_registered().unwrap();
        let (w, h) = (400u32, 160u32);
        let mut buf = vec![255u8; (w * h * 3) as usize];
        {
            let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
            let st = style(size);
            draw_text(
                &root,
                text,
                &st,
                (50, 20),
                (HPos::Left, VPos::Top),
                false,
                mode,
            )
            .unwrap();
            root.present().unwrap();
        }
        (0..w)
            .filter(|&x| (0..h).any(|y| buf[((y * w + x) * 3) as usize] < 128))
            .collect()
    }

    #[test]
    fn bitmap_glyphs_keep_their_left_bearing() {
        // 'l': left side bearing 193 of 2384 units, 8.1 px at size 100.
        let ours = inked_columns("l", 100.0, TextMode::PerGlyph);
        let theirs = inked_columns("l", 100.0, TextMode::Backend);
        assert_eq!(ours[0], theirs[0] + 8, "ours {ours:?}, plotters {theirs:?}");
        assert_eq!(ours[0], 58);
    }

    #[test]
    fn bitmap_text_spacing_follows_the_advances() {
        // "ll": the second stem starts one advance of 'l' (569 units =
        // 23.9 px at size 100) after the first.
        let cols = inked_columns("ll", 100.0, TextMode::PerGlyph);
        let runs: Vec<u32> = cols
            .windows(2)
            .filter(|w| w[1] != w[0] + 1)
            .map(|w| w[1])
            .collect();
        assert_eq!(runs.len(), 1, "two separate stems expected: {cols:?}");
        let gap = runs[0] - cols[0];
        assert!(
            (23..=25).contains(&gap),
            "stem distance {gap} px, expected 23.9"
        );
    }
}
