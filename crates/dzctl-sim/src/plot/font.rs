//! Embedded font: registration with plotters, horizontal metrics and a
//! glyph-placement fix for bitmap text.
//!
//! plotters 0.3.7 with the `ab_glyph` feature places every glyph at the pen
//! position *without its left side bearing* (it drops `px_bounds().min.x`), so
//! bitmap text has visibly uneven spacing — "cl" collapses into "d" and a gap
//! opens after every "l". The SVG backend emits `<text>` and is unaffected.
//! For bitmaps we therefore draw text one glyph at a time at positions
//! computed from the font's own `hmtx`/`kern` tables, read here from the
//! embedded TrueType file (only what is needed: `cmap` format 4, `hhea`,
//! `OS/2`, `hmtx`, `kern` format 0).

use std::sync::OnceLock;

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::{register_font, FontStyle, FontTransform};

use super::PlotError;

/// DejaVu Sans (licence: `assets/DejaVuSans-LICENSE.txt`).
static FONT: &[u8] = include_bytes!("../../assets/DejaVuSans.ttf");

/// Registers the embedded font once per process. It must happen before any
/// plotters `FontDesc` is created: plotters resolves the font when the
/// descriptor is built, not when text is drawn.
pub(super) fn ensure_registered() -> Result<(), PlotError> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    let ok = *REGISTERED.get_or_init(|| {
        register_font("sans-serif", FontStyle::Normal, FONT).is_ok() && metrics().is_some()
    });
    if ok {
        Ok(())
    } else {
        Err(PlotError::Render(
            "embedded font could not be parsed".into(),
        ))
    }
}

/// A plotters text style in the embedded font.
pub(super) fn style(size: f64) -> TextStyle<'static> {
    ("sans-serif", size).into_font().color(&BLACK)
}

fn u16_at(d: &[u8], o: usize) -> Option<u16> {
    Some(u16::from_be_bytes([*d.get(o)?, *d.get(o + 1)?]))
}

fn i16_at(d: &[u8], o: usize) -> Option<i16> {
    u16_at(d, o).map(|v| v as i16)
}

fn u32_at(d: &[u8], o: usize) -> Option<u32> {
    Some(u32::from_be_bytes([
        *d.get(o)?,
        *d.get(o + 1)?,
        *d.get(o + 2)?,
        *d.get(o + 3)?,
    ]))
}

/// Horizontal metrics of the embedded font, in font units.
pub(super) struct Metrics {
    data: &'static [u8],
    /// Offset of the `cmap` format-4 (Unicode BMP) subtable.
    cmap4: usize,
    hmtx: usize,
    n_hmetrics: usize,
    /// Offset and count of the `kern` format-0 pair array.
    kern: Option<(usize, usize)>,
    /// ascender − descender: what plotters/ab_glyph scale to the font "size".
    height: f64,
}

/// The parsed metrics (`None` if the font could not be read).
pub(super) fn metrics() -> Option<&'static Metrics> {
    static M: OnceLock<Option<Metrics>> = OnceLock::new();
    M.get_or_init(|| Metrics::parse(FONT)).as_ref()
}

impl Metrics {
    fn parse(d: &'static [u8]) -> Option<Self> {
        let n_tables = usize::from(u16_at(d, 4)?);
        let table = |tag: &[u8; 4]| -> Option<usize> {
            (0..n_tables)
                .map(|i| 12 + 16 * i)
                .find(|&r| d.get(r..r + 4) == Some(&tag[..]))
                .and_then(|r| u32_at(d, r + 8))
                .map(|o| o as usize)
        };
        let hhea = table(b"hhea")?;
        let mut asc = f64::from(i16_at(d, hhea + 4)?);
        let mut desc = f64::from(i16_at(d, hhea + 6)?);
        if let Some(os2) = table(b"OS/2") {
            // USE_TYPO_METRICS, as honoured by ttf-parser (used by ab_glyph)
            if u16_at(d, os2 + 62)? & (1 << 7) != 0 {
                asc = f64::from(i16_at(d, os2 + 68)?);
                desc = f64::from(i16_at(d, os2 + 70)?);
            }
        }
        let n_hmetrics = usize::from(u16_at(d, hhea + 34)?);
        let hmtx = table(b"hmtx")?;
        let cmap = table(b"cmap")?;
        let cmap4 = (0..usize::from(u16_at(d, cmap + 2)?))
            .filter_map(|i| {
                let r = cmap + 4 + 8 * i;
                let (platform, encoding) = (u16_at(d, r)?, u16_at(d, r + 2)?);
                let sub = cmap + u32_at(d, r + 4)? as usize;
                let unicode = platform == 0 || (platform == 3 && encoding == 1);
                (unicode && u16_at(d, sub)? == 4).then_some(sub)
            })
            .next()?;
        let kern = table(b"kern").and_then(|k| {
            // version 0 header, first subtable must be horizontal format 0
            if u16_at(d, k)? != 0 || u16_at(d, k + 2)? == 0 {
                return None;
            }
            let coverage = u16_at(d, k + 8)?;
            (coverage >> 8 == 0 && coverage & 1 == 1).then_some(())?;
            Some((k + 18, usize::from(u16_at(d, k + 10)?)))
        });
        Some(Self {
            data: d,
            cmap4,
            hmtx,
            n_hmetrics,
            kern,
            height: asc - desc,
        })
    }

    fn glyph(&self, c: char) -> u16 {
        self.glyph_opt(c).unwrap_or(0)
    }

    fn glyph_opt(&self, c: char) -> Option<u16> {
        let c = u16::try_from(u32::from(c)).ok()?;
        let (d, sub) = (self.data, self.cmap4);
        let seg2 = usize::from(u16_at(d, sub + 6)?);
        let ends = sub + 14;
        let starts = ends + seg2 + 2;
        let deltas = starts + seg2;
        let ranges = deltas + seg2;
        // first segment whose end code is >= c (segments are sorted)
        let (mut lo, mut hi) = (0, seg2 / 2);
        while lo < hi {
            let mid = (lo + hi) / 2;
            if u16_at(d, ends + 2 * mid)? < c {
                lo = mid + 1;
            } else {
                hi = mid;
            }
        }
        let i = lo;
        if i >= seg2 / 2 || u16_at(d, starts + 2 * i)? > c {
            return None;
        }
        let start = u16_at(d, starts + 2 * i)?;
        let delta = u16_at(d, deltas + 2 * i)?;
        let range = usize::from(u16_at(d, ranges + 2 * i)?);
        if range == 0 {
            return Some(c.wrapping_add(delta));
        }
        let g = u16_at(d, ranges + 2 * i + range + 2 * usize::from(c - start))?;
        (g != 0).then(|| g.wrapping_add(delta))
    }

    /// (advance width, left side bearing) of a glyph.
    fn h_metrics(&self, gid: u16) -> (f64, f64) {
        let g = usize::from(gid);
        let d = self.data;
        let n = self.n_hmetrics.max(1);
        let adv = u16_at(d, self.hmtx + 4 * g.min(n - 1)).unwrap_or(0);
        let lsb = if g < n {
            i16_at(d, self.hmtx + 4 * g + 2)
        } else {
            i16_at(d, self.hmtx + 4 * n + 2 * (g - n))
        }
        .unwrap_or(0);
        (f64::from(adv), f64::from(lsb))
    }

    fn kern(&self, left: u16, right: u16) -> f64 {
        let Some((pairs, n)) = self.kern else {
            return 0.0;
        };
        let key = (u32::from(left) << 16) | u32::from(right);
        let (mut lo, mut hi) = (0, n);
        while lo < hi {
            let mid = (lo + hi) / 2;
            let Some(k) = u32_at(self.data, pairs + 6 * mid) else {
                return 0.0;
            };
            match k.cmp(&key) {
                std::cmp::Ordering::Less => lo = mid + 1,
                std::cmp::Ordering::Greater => hi = mid,
                std::cmp::Ordering::Equal => {
                    return f64::from(i16_at(self.data, pairs + 6 * mid + 4).unwrap_or(0));
                }
            }
        }
        0.0
    }

    /// Pen position (pixels, relative to the start) and left bearing of each
    /// glyph of `text` at font `size`, plus the total advance.
    fn layout(&self, text: &str, size: f64) -> (Vec<(char, f64, f64)>, f64) {
        let scale = size / self.height;
        let mut pen = 0.0;
        let mut prev = None;
        let mut out = Vec::with_capacity(text.len());
        for c in text.chars() {
            let g = self.glyph(c);
            if let Some(p) = prev {
                pen += self.kern(p, g) * scale;
            }
            let (adv, lsb) = self.h_metrics(g);
            out.push((c, pen, lsb * scale));
            pen += adv * scale;
            prev = Some(g);
        }
        (out, pen)
    }

    /// Advance width of `text` in pixels at font `size`.
    pub(super) fn width(&self, text: &str, size: f64) -> f64 {
        self.layout(text, size).1
    }
}

/// Cap height and descender depth as fractions of the plotters font size
/// (DejaVu Sans: 1493 and 483 units of 2384). Anchors refer to the box from
/// cap top to descender bottom, which also matches how plotters' SVG backend
/// anchors `<text>` (`dy` of 0.76 em / 0.5 ex / −0.5 ex).
const CAP: f64 = 0.626;
const DESC: f64 = 0.203;

/// Size of `text` (width, height of the cap-top-to-descender box) in pixels.
pub(super) fn text_size(style: &TextStyle<'_>, text: &str) -> (i32, i32) {
    let size = style.font.get_size();
    let w = metrics().map_or(0.0, |m| m.width(text, size));
    (w.ceil() as i32, ((CAP + DESC) * size).round() as i32)
}

/// How text reaches the canvas.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum TextMode {
    /// Hand the whole string to the backend (SVG: becomes one `<text>`).
    Backend,
    /// Place each glyph ourselves (bitmap; works around the plotters bug).
    PerGlyph,
}

/// Draws `text` with its anchor at `pos` (area coordinates). `rotate` turns
/// it to read bottom-to-top (for y-axis labels); anchors are then relative to
/// the rotated text.
pub(super) fn draw_text<DB: DrawingBackend>(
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
    let (Some(m), TextMode::PerGlyph) = (metrics(), mode) else {
        return area
            .draw_text(text, &style.pos(Pos::new(h, v)), pos)
            .map_err(super::draw::render_err);
    };
    let size = style.font.get_size();
    let (glyphs, width) = m.layout(text, size);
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
    for (c, pen, lsb) in glyphs {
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
        .map_err(super::draw::render_err)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn metrics_agree_with_plotters_layout() {
        ensure_registered().unwrap();
        let m = metrics().unwrap();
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
                let ours = m.width(text, size);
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
    fn cmap_and_kerning_are_read() {
        let m = metrics().unwrap();
        assert_ne!(m.glyph('A'), 0);
        assert_ne!(m.glyph('ε'), 0);
        assert_ne!(m.glyph('±'), 0);
        assert!(m.kern(m.glyph('A'), m.glyph('V')) < 0.0, "no A-V kerning");
        let (_, lsb_l) = m.h_metrics(m.glyph('l'));
        assert!(lsb_l > 0.0);
    }
}
