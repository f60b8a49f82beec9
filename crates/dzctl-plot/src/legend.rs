//! The legend: entries collected from a cell and a box placed where it hides
//! the fewest drawn segments.

use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, VPos};

use crate::content::Content;
use crate::draw::Fonts;
use crate::error::render_err;
use crate::font::{self, text_size, TextMode};
use crate::geom::{self, Pt, Rect};
use crate::palette::{rgb, BAND_COLORS, MARKER_COLORS};
use crate::{LineStyle, PlotError};

/// How a legend entry is keyed.
pub(crate) enum Key {
    Line(LineStyle, ShapeStyle),
    Patch(RGBColor),
    Marker(ShapeStyle),
    Text,
}

pub(crate) struct Entry {
    label: String,
    key: Key,
}

/// Collects the legend entries of a cell: series, bands, markers, note.
pub(crate) fn legend_entries(c: &Content<'_>, line_width: u32) -> Vec<Entry> {
    let mut out = Vec::new();
    for line in c.lines.iter().filter(|l| !l.label.is_empty()) {
        let key = Key::Line(line.style, line.color.stroke_width(line_width));
        out.push(Entry {
            label: line.label.to_string(),
            key,
        });
    }
    for (i, b) in c
        .bands
        .iter()
        .enumerate()
        .filter(|(_, b)| !b.label.is_empty())
    {
        let key = Key::Patch(rgb(BAND_COLORS[i % BAND_COLORS.len()]));
        out.push(Entry {
            label: b.label.clone(),
            key,
        });
    }
    for (i, v) in c
        .vlines
        .iter()
        .enumerate()
        .filter(|(_, v)| !v.label.is_empty())
    {
        let key = Key::Marker(rgb(MARKER_COLORS[i % MARKER_COLORS.len()]).stroke_width(line_width));
        out.push(Entry {
            label: v.label.clone(),
            key,
        });
    }
    if let Some(note) = &c.note {
        out.push(Entry {
            label: note.clone(),
            key: Key::Text,
        });
    }
    out
}

/// Legend sizes in pixels, derived from the legend font size.
pub(crate) struct LegendStyle {
    font: TextStyle<'static>,
    key_len: i32,
    key_gap: i32,
    col_gap: i32,
    margin: i32,
    pub(crate) inset: i32,
    line_h: i32,
    row_h: i32,
}

impl LegendStyle {
    pub(crate) fn new(f: &Fonts) -> Self {
        let font = font::style(f.legend);
        let line_h = text_size(&font, "Ag").1;
        Self {
            font,
            key_len: (f.legend * 1.8).round() as i32,
            key_gap: (f.legend * 0.5).round() as i32,
            col_gap: (f.legend * 1.0).round() as i32,
            margin: (f.legend * 0.5).round() as i32,
            inset: (f.legend * 0.4).round() as i32,
            line_h,
            row_h: (f64::from(line_h) * 1.45).round() as i32,
        }
    }

    /// Height of a box holding `rows` entries.
    pub(crate) fn height(&self, rows: usize) -> i32 {
        i32::try_from(rows).unwrap_or(1) * self.row_h - (self.row_h - self.line_h) + 2 * self.margin
    }
}

/// Legend geometry for a given number of columns.
struct LegendLayout {
    ncols: usize,
    nrows: usize,
    col_w: Vec<i32>,
    box_w: i32,
    box_h: i32,
}

/// Draws the legend inside the plotting area. Layouts with one to three
/// more columns than strictly needed are tried at 25 candidate positions
/// (corners first); the combination covering the fewest drawn segments wins.
/// Drawn by hand rather than with plotters' series labels, which know only
/// one column and nine fixed positions.
pub(crate) fn draw_legend<DB: DrawingBackend>(
    plot: &DrawingArea<DB, Shift>,
    entries: &[Entry],
    occupied: &[(Pt, Pt)],
    f: &Fonts,
    mode: TextMode,
) -> Result<(), PlotError> {
    let (pw, ph) = plot.dim_in_pixel();
    let (pw, ph) = (pw as i32, ph as i32);
    let ls = LegendStyle::new(f);
    let LegendStyle {
        key_len,
        key_gap,
        col_gap,
        margin,
        inset,
        line_h,
        row_h,
        ..
    } = ls;
    let style = ls.font.clone();
    let text_w: Vec<i32> = entries
        .iter()
        .map(|e| text_size(&style, &e.label).0)
        .collect();

    let n = entries.len();
    let fit_rows = usize::try_from((ph - 2 * inset - 2 * margin + (row_h - line_h)) / row_h)
        .unwrap_or(0)
        .max(1);
    let min_cols = n.div_ceil(fit_rows);
    let layout = |ncols: usize| -> LegendLayout {
        let nrows = n.div_ceil(ncols);
        let col_w: Vec<i32> = (0..ncols)
            .map(|c| {
                let range = (c * nrows)..((c + 1) * nrows).min(n);
                let widest = text_w[range.clone()].iter().copied().max().unwrap_or(0);
                let keyed = entries[range].iter().any(|e| !matches!(e.key, Key::Text));
                widest + if keyed { key_len + key_gap } else { 0 }
            })
            .collect();
        let ncols_i = i32::try_from(ncols).unwrap_or(1);
        let box_w = col_w.iter().sum::<i32>() + col_gap * (ncols_i - 1) + 2 * margin;
        let box_h = ls.height(nrows);
        LegendLayout {
            ncols,
            nrows,
            col_w,
            box_w,
            box_h,
        }
    };

    const ORDER: [(usize, usize); 25] = [
        (4, 0),
        (0, 0),
        (4, 4),
        (0, 4),
        (2, 0),
        (2, 4),
        (4, 2),
        (0, 2),
        (3, 0),
        (1, 0),
        (3, 4),
        (1, 4),
        (4, 1),
        (0, 1),
        (4, 3),
        (0, 3),
        (1, 1),
        (2, 1),
        (3, 1),
        (1, 2),
        (2, 2),
        (3, 2),
        (1, 3),
        (2, 3),
        (3, 3),
    ];
    let mut best: Option<(usize, LegendLayout, (i32, i32))> = None;
    for ncols in min_cols..=(min_cols + 2).min(n) {
        let l = layout(ncols);
        if ncols > min_cols && l.box_w > pw - 2 * inset {
            break;
        }
        let xs = spread(inset, pw - l.box_w - inset);
        let ys = spread(inset, ph - l.box_h - inset);
        for (i, j) in ORDER {
            let (x, y) = (xs[i], ys[j]);
            let r: Rect = (
                f64::from(x),
                f64::from(x + l.box_w),
                f64::from(y),
                f64::from(y + l.box_h),
            );
            let hits = occupied
                .iter()
                .filter(|(a, b)| geom::clip_segment(*a, *b, r).is_some())
                .count();
            let better = match &best {
                None => true,
                Some(b) => hits < b.0,
            };
            if better {
                best = Some((hits, layout(ncols), (x, y)));
                if hits == 0 {
                    break;
                }
            }
        }
        if best.as_ref().is_some_and(|b| b.0 == 0) {
            break;
        }
    }
    let Some((hits, l, (x0, y0))) = best else {
        return Ok(());
    };
    let (x0, y0) = (x0.max(0), y0.max(0));

    // If data must be covered anyway, let it show through more.
    let alpha = if hits == 0 { 0.85 } else { 0.7 };
    let corners = [(x0, y0), (x0 + l.box_w, y0 + l.box_h)];
    plot.draw(&Rectangle::new(corners, WHITE.mix(alpha).filled()))
        .map_err(render_err)?;
    plot.draw(&Rectangle::new(corners, RGBColor(0, 0, 0).mix(0.25)))
        .map_err(render_err)?;

    let mut cx = x0 + margin;
    for (col, w) in l.col_w.iter().enumerate().take(l.ncols) {
        for (r, e) in entries.iter().skip(col * l.nrows).take(l.nrows).enumerate() {
            let cy = y0 + margin + i32::try_from(r).unwrap_or(0) * row_h + line_h / 2;
            let tx = if matches!(e.key, Key::Text) {
                cx
            } else {
                cx + key_len + key_gap
            };
            draw_key(plot, &e.key, (cx, cy), key_len, line_h)?;
            font::draw_text(
                plot,
                &e.label,
                &style,
                (tx, cy),
                (HPos::Left, VPos::Center),
                false,
                mode,
            )?;
        }
        cx += w + col_gap;
    }
    Ok(())
}

/// Five evenly spread positions from `a` to `b` (all `a` if `b < a`).
fn spread(a: i32, b: i32) -> [i32; 5] {
    let b = b.max(a);
    std::array::from_fn(|k| a + (b - a) * k as i32 / 4)
}

fn draw_key<DB: DrawingBackend>(
    plot: &DrawingArea<DB, Shift>,
    key: &Key,
    (x, y): (i32, i32),
    len: i32,
    line_h: i32,
) -> Result<(), PlotError> {
    let seg = vec![(x, y), (x + len, y)];
    match *key {
        Key::Line(LineStyle::Solid, s) => plot.draw(&PathElement::new(seg, s)),
        Key::Line(LineStyle::Dashed, s) => plot.draw(&DashedPathElement::new(seg, 8, 4, s)),
        Key::Line(LineStyle::Dotted, s) => plot.draw(&DashedPathElement::new(seg, 2, 4, s)),
        Key::Patch(color) => {
            let half = (line_h / 2).max(2);
            plot.draw(&Rectangle::new(
                [(x, y - half), (x + len, y + half)],
                color.mix(0.35).filled(),
            ))
        }
        Key::Marker(s) => {
            let half = (line_h / 2 + 1).max(3);
            let mid = x + len / 2;
            plot.draw(&DashedPathElement::new(
                vec![(mid, y - half), (mid, y + half)],
                4,
                3,
                s,
            ))
        }
        Key::Text => Ok(()),
    }
    .map_err(render_err)
}
