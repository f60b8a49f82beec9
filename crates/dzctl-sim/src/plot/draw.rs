//! Drawing with plotters: grid layout, one chart per cell, legends.
//!
//! plotters is used for the canvas, the coordinate mapping, grid lines, axis
//! lines and tick marks. Everything else is prepared here first:
//!
//! * geometry is clipped and decimated before plotters sees it — plotters
//!   does not clip elements to the plotting area (anything outside an
//!   explicit range would be painted over the axes and neighbouring panels)
//!   and drawing 100k-point paths is slow;
//! * all text (titles, tick labels, axis labels, legend) is placed by us via
//!   [`font::draw_text`], which works around plotters' glyph spacing bug in
//!   bitmaps;
//! * the legend is drawn by hand so that it can use several columns and be
//!   moved to where it hides the least data.

use plotters::coord::cartesian::Cartesian2d;
use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, VPos};

use super::font::{self, text_size, TextMode};
use super::geom::{self, Pt, Rect};
use super::ticks::{nice_ticks, Axis};
use super::{Band, BinnedHistogram, Histogram, LineStyle, Panel, PlotError, VLine, PALETTE};

/// One grid cell to draw.
pub(super) enum Cell<'a> {
    /// A line-plot panel.
    Panel(&'a Panel),
    /// A histogram.
    Hist(&'a BinnedHistogram),
}

/// Wraps any plotters error as [`PlotError::Render`].
pub(super) fn render_err<E: std::fmt::Display>(e: E) -> PlotError {
    PlotError::Render(e.to_string())
}

/// Colours for vertical markers (first: dark grey).
const MARKER_COLORS: [(u8, u8, u8); 4] =
    [(60, 60, 60), (204, 121, 167), (213, 94, 0), (0, 158, 115)];
/// Colours for shaded bands.
const BAND_COLORS: [(u8, u8, u8); 4] = [
    (86, 180, 233),
    (230, 159, 0),
    (0, 158, 115),
    (204, 121, 167),
];
/// Relative margin added above and below automatic y ranges (and on both
/// sides of automatic x ranges of non-monotonic data).
const Y_MARGIN: f64 = 0.05;
/// Bands/markers stretching the automatic range beyond this factor of the
/// data span are left out of it.
const NEAR_FACTOR: f64 = 10.0;

fn rgb((r, g, b): (u8, u8, u8)) -> RGBColor {
    RGBColor(r, g, b)
}

/// Backend-dependent drawing choices.
#[derive(Debug, Clone, Copy)]
pub(super) struct Opts {
    /// Line width in pixels.
    pub(super) line_width: u32,
    /// Build wide lines from 1 px lines shifted by whole pixels instead of
    /// plotters' wide-path polygons. Needed for the bitmap backend: it fills
    /// a wide path as one polygon, which self-intersects on dense zig-zag
    /// data (min/max decimation output) and then renders with holes and
    /// broken spikes. The SVG backend strokes natively and does not need it.
    pub(super) emulate_wide_lines: bool,
    /// How text is put on the canvas.
    pub(super) text: TextMode,
}

impl Opts {
    /// Settings for PNG output.
    pub(super) const BITMAP: Opts = Opts {
        line_width: 2,
        emulate_wide_lines: true,
        text: TextMode::PerGlyph,
    };
    /// Settings for SVG output.
    pub(super) const SVG: Opts = Opts {
        line_width: 2,
        emulate_wide_lines: false,
        text: TextMode::Backend,
    };
}

/// Font sizes (plotters "size": pixel height of the font's ascent−descent).
struct Fonts {
    tick: f64,
    label: f64,
    title: f64,
    legend: f64,
}

impl Fonts {
    /// Scales text with the size of one grid cell.
    fn for_cell(w: u32, h: u32) -> Self {
        let base = ((f64::from(w) * f64::from(h)).sqrt() * 0.037).clamp(11.0, 24.0);
        Self {
            tick: base,
            label: base * 1.05,
            title: base * 1.15,
            legend: base * 0.95,
        }
    }
}

/// A line ready for drawing: finite runs, palette colour resolved.
struct Line<'a> {
    label: &'a str,
    style: LineStyle,
    color: RGBColor,
    runs: Vec<Vec<Pt>>,
}

/// A histogram bar.
struct Bar {
    x0: f64,
    x1: f64,
    count: f64,
}

/// Everything a cell draws, validated and with final axis ranges.
struct Content<'a> {
    title: &'a str,
    x_label: &'a str,
    y_label: &'a str,
    lines: Vec<Line<'a>>,
    bars: Vec<Bar>,
    bands: &'a [Band],
    vlines: &'a [VLine],
    x: (f64, f64),
    y: (f64, f64),
    /// Draw a "no finite data" note.
    no_data: bool,
    /// A text-only legend entry (e.g. omitted non-finite samples).
    note: Option<String>,
}

fn check_range(
    r: Option<(f64, f64)>,
    what: &str,
    title: &str,
) -> Result<Option<(f64, f64)>, PlotError> {
    match r {
        Some((lo, hi)) if !(lo.is_finite() && hi.is_finite() && hi > lo) => Err(PlotError::Render(
            format!("panel '{title}': invalid {what} ({lo}, {hi}), need finite lo < hi"),
        )),
        r => Ok(r),
    }
}

fn unrepresentable(title: &str) -> PlotError {
    PlotError::Render(format!("panel '{title}': data range is not representable"))
}

fn prepare_panel(p: &Panel) -> Result<Content<'_>, PlotError> {
    let x_fixed = check_range(p.x_range, "x_range", &p.title)?;
    let y_fixed = check_range(p.y_range, "y_range", &p.title)?;
    let mut lines = Vec::with_capacity(p.series.len());
    for (i, s) in p.series.iter().enumerate() {
        if s.x.len() != s.y.len() {
            return Err(PlotError::Render(format!(
                "panel '{}': series '{}' has {} x values but {} y values",
                p.title,
                s.label,
                s.x.len(),
                s.y.len()
            )));
        }
        lines.push(Line {
            label: &s.label,
            style: s.style,
            color: rgb(PALETTE[s.color.unwrap_or(i) % PALETTE.len()]),
            runs: geom::finite_runs(&s.x, &s.y),
        });
    }
    let all_points = || lines.iter().flat_map(|l| l.runs.iter().flatten());
    // A band or marker alone is something to look at; say "no data" only
    // when series were given but have no finite point, or nothing was given.
    let no_data = all_points().next().is_none()
        && (!p.series.is_empty() || (p.bands.is_empty() && p.vlines.is_empty()));
    // Time-like abscissae (non-decreasing in every series) are fitted
    // tightly; anything else (phase portraits) gets the same margin as y.
    let monotone_x = lines.iter().all(|l| {
        let mut xs = l.runs.iter().flatten().map(|q| q.0);
        let first = xs.next();
        xs.try_fold(first.unwrap_or(0.0), |prev, x| (x >= prev).then_some(x))
            .is_some()
    });
    let x_margin = if monotone_x { 0.0 } else { Y_MARGIN };

    let x = match x_fixed {
        Some(r) => r,
        None => match geom::extent(all_points().map(|p| p.0)) {
            Some((lo, hi)) => {
                geom::pad_range(lo, hi, x_margin).ok_or_else(|| unrepresentable(&p.title))?
            }
            None => (0.0, 1.0),
        },
    };
    let y = match y_fixed {
        Some(r) => r,
        None => {
            let data = geom::extent(
                all_points()
                    .filter(|q| q.0 >= x.0 && q.0 <= x.1)
                    .map(|q| q.1),
            );
            let with_bands = p
                .bands
                .iter()
                .filter(|b| b.lo.is_finite() && b.hi.is_finite())
                .fold(data, |acc, b| {
                    geom::include_if_near(acc, (b.lo.min(b.hi), b.lo.max(b.hi)), NEAR_FACTOR)
                });
            match with_bands {
                Some((lo, hi)) => {
                    geom::pad_range(lo, hi, Y_MARGIN).ok_or_else(|| unrepresentable(&p.title))?
                }
                None => (0.0, 1.0),
            }
        }
    };
    Ok(Content {
        title: &p.title,
        x_label: &p.x_label,
        y_label: &p.y_label,
        lines,
        bars: Vec::new(),
        bands: &p.bands,
        vlines: &p.vlines,
        x,
        y,
        no_data,
        note: None,
    })
}

/// Upper bound on histogram bins.
const MAX_BINS: usize = 4096;

/// The bins of a histogram of `n` finite values with extent `[lo, hi]` and `requested` bins
/// (0: `√n` clamped to 5..=60): `(first edge, last edge, number)`. Constant data get one bar
/// centred on the value, a tenth of the padded view wide on each side. `None` when the range
/// cannot be drawn.
#[must_use]
pub fn hist_bins(lo: f64, hi: f64, n: usize, requested: usize) -> Option<(f64, f64, usize)> {
    let view = geom::pad_range(lo, hi, 0.0)?;
    let (blo, bhi, bins) = if geom::is_degenerate(lo, hi) {
        let d = (view.1 - view.0) / 10.0;
        (lo - d, hi + d, 1)
    } else if requested == 0 {
        (lo, hi, ((n as f64).sqrt().ceil() as usize).clamp(5, 60))
    } else {
        (lo, hi, requested.min(MAX_BINS))
    };
    Some((blo, bhi, bins))
}

/// The bin of `v` among [`hist_bins`]'s `(first edge, last edge, number)`: equal widths
/// `(bhi − blo)/bins`, the last bin closed.
#[must_use]
pub fn bin_of(v: f64, blo: f64, bhi: f64, bins: usize) -> usize {
    let width = (bhi - blo) / bins as f64;
    (((v - blo) / width).floor().max(0.0) as usize).min(bins - 1)
}

impl Histogram {
    /// The counts of [`Histogram::values`] in the bins that are drawn.
    ///
    /// # Errors
    /// [`PlotError::Render`] when the data range cannot be drawn.
    pub fn binned(&self) -> Result<BinnedHistogram, PlotError> {
        let finite: Vec<f64> = self
            .values
            .iter()
            .copied()
            .filter(|v| v.is_finite())
            .collect();
        let omitted = self.values.len() - finite.len();
        let extent = geom::extent(finite.iter().copied());
        let mut counts = Vec::new();
        if let Some((lo, hi)) = extent {
            let (blo, bhi, bins) = hist_bins(lo, hi, finite.len(), self.bins)
                .ok_or_else(|| unrepresentable(&self.title))?;
            counts = vec![0usize; bins];
            for v in &finite {
                counts[bin_of(*v, blo, bhi, bins)] += 1;
            }
        }
        Ok(BinnedHistogram {
            title: self.title.clone(),
            x_label: self.x_label.clone(),
            extent,
            counts,
            omitted,
            markers: self.markers.clone(),
        })
    }
}

fn prepare_hist(h: &BinnedHistogram) -> Result<Content<'_>, PlotError> {
    let omitted = h.omitted;
    let note = (omitted > 0).then(|| format!("{omitted} non-finite omitted"));
    let mut content = Content {
        title: &h.title,
        x_label: &h.x_label,
        y_label: "count",
        lines: Vec::new(),
        bars: Vec::new(),
        bands: &[],
        vlines: &h.markers,
        x: (0.0, 1.0),
        y: (0.0, 1.0),
        no_data: true,
        note,
    };
    let Some((lo, hi)) = h.extent else {
        return Ok(content);
    };
    let view = geom::pad_range(lo, hi, 0.0).ok_or_else(|| unrepresentable(&h.title))?;
    let n: usize = h.counts.iter().sum();
    let (blo, bhi, bins) = hist_bins(lo, hi, n, h.counts.len())
        .filter(|(_, _, b)| *b == h.counts.len())
        .ok_or_else(|| unrepresentable(&h.title))?;
    let width = (bhi - blo) / bins as f64;
    let counts = &h.counts;
    let max_count = counts.iter().copied().max().unwrap_or(0).max(1);
    content.bars = counts
        .iter()
        .enumerate()
        .map(|(k, &c)| Bar {
            x0: blo + k as f64 * width,
            x1: if k + 1 == bins {
                bhi
            } else {
                blo + (k + 1) as f64 * width
            },
            count: c as f64,
        })
        .collect();
    let ext = h
        .markers
        .iter()
        .filter(|m| m.x.is_finite())
        .try_fold(view, |acc, m| {
            geom::include_if_near(Some(acc), (m.x, m.x), NEAR_FACTOR)
        })
        .unwrap_or(view);
    content.x = geom::pad_range(ext.0, ext.1, 0.03).ok_or_else(|| unrepresentable(&h.title))?;
    content.y = (0.0, max_count as f64 * 1.08);
    content.no_data = false;
    Ok(content)
}

/// Draws `cells` in a grid of `columns` under `title` onto `root`.
pub(super) fn draw_grid<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    cells: &[Cell<'_>],
    columns: usize,
    opts: Opts,
) -> Result<(), PlotError> {
    // Validate everything before touching the canvas.
    let contents = cells
        .iter()
        .map(|c| match c {
            Cell::Panel(p) => prepare_panel(p),
            Cell::Hist(h) => prepare_hist(h),
        })
        .collect::<Result<Vec<_>, _>>()?;
    root.fill(&WHITE).map_err(render_err)?;
    let n = contents.len().max(1);
    let cols = columns.clamp(1, n);
    let rows = n.div_ceil(cols);
    let (w, h) = root.dim_in_pixel();
    let fonts = Fonts::for_cell(w / cols as u32, h / rows as u32);
    let body = if title.is_empty() {
        root.clone()
    } else {
        let style = font::style(fonts.title * 1.2);
        let th = text_size(&style, title).1;
        let pad = (fonts.tick * 0.7).round() as i32;
        font::draw_text(
            root,
            title,
            &style,
            (w as i32 / 2, pad),
            (HPos::Center, VPos::Top),
            false,
            opts.text,
        )?;
        root.split_vertically(th + pad + pad / 2).1
    };
    for (content, area) in contents.iter().zip(body.split_evenly((rows, cols))) {
        draw_cell(&area, content, &fonts, opts)?;
    }
    Ok(())
}

/// Picks the densest "nice" ticks over `range` whose spacing along an axis
/// of `len_px` pixels leaves at least `min_gap(labels)` pixels per tick.
fn choose_axis(range: (f64, f64), len_px: i32, min_gap: impl Fn(&[String]) -> f64) -> Axis {
    let mut fallback = None;
    for n in (2..=12).rev() {
        let (t, step) = nice_ticks(range.0, range.1, n);
        let axis = Axis::new(range.0, range.1, t, step);
        let spacing = step / (range.1 - range.0) * f64::from(len_px);
        if spacing >= min_gap(&axis.labels()) {
            return axis;
        }
        fallback = Some(axis);
    }
    fallback.expect("loop runs at least once")
}

type Chart<'a, DB> = ChartContext<'a, DB, Cartesian2d<Axis, Axis>>;

fn too_small(title: &str) -> PlotError {
    PlotError::Render(format!("image too small for panel '{title}'"))
}

fn draw_cell<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    c: &Content<'_>,
    f: &Fonts,
    opts: Opts,
) -> Result<(), PlotError> {
    let (w, h) = area.dim_in_pixel();
    let (w, h) = (w as i32, h as i32);
    let tick_style = font::style(f.tick);
    let label_style = font::style(f.label);
    let title_style = font::style(f.title);
    let th = text_size(&tick_style, "0").1;
    let lh = text_size(&label_style, "Ag").1;
    let pad = (f.tick * 0.5).round() as i32;

    let mut top = pad;
    if !c.title.is_empty() {
        font::draw_text(
            area,
            c.title,
            &title_style,
            (w / 2, pad),
            (HPos::Center, VPos::Top),
            false,
            opts.text,
        )?;
        top += text_size(&title_style, c.title).1 + pad;
    }

    let tick_len = (f.tick * 0.35).round().max(3.0) as i32;
    let label_dist = tick_len + (f.tick * 0.25).round() as i32;
    let gap = (f.tick * 0.5).round() as i32;
    let x_area = label_dist + th + if c.x_label.is_empty() { 0 } else { gap + lh } + 2;
    let margin_top = top + th / 2 + 2;
    let margin_bottom = (f.tick * 0.9).round() as i32;
    let margin_left = pad;
    let plot_h = h - margin_top - margin_bottom - x_area;
    if plot_h < 16 {
        return Err(too_small(c.title));
    }

    // A histogram gets headroom above its bars for the legend.
    let legend = legend_entries(c, opts.line_width);
    let mut yr = c.y;
    if !c.bars.is_empty() && !legend.is_empty() {
        let ls = LegendStyle::new(f);
        let need = ls.height(legend.len()) + 2 * ls.inset;
        let free = f64::from(plot_h - need);
        if free > 0.4 * f64::from(plot_h) {
            let max_count = c.bars.iter().map(|b| b.count).fold(0.0, f64::max);
            yr.1 = yr.1.max(max_count * f64::from(plot_h) / free);
        }
    }

    // y labels are one line high: keep them about two lines apart.
    let y_axis = choose_axis(yr, plot_h, |_| f64::from(th) * 2.3);
    let y_labels = y_axis.labels();
    let y_label_w = y_labels
        .iter()
        .map(|l| text_size(&tick_style, l).0)
        .max()
        .unwrap_or(0);
    let y_area = label_dist + y_label_w + if c.y_label.is_empty() { 0 } else { gap + lh } + 2;

    // The last x label is centred on its tick and may hang over the right
    // edge of the plot; grow the right margin until it fits.
    let mut margin_right = (f.tick * 0.8).round() as i32;
    let mut x_axis = None;
    for _ in 0..3 {
        let plot_w = w - margin_left - margin_right - y_area;
        if plot_w < 16 {
            return Err(too_small(c.title));
        }
        // x labels side by side: widest label plus 1.5 em apart.
        let axis = choose_axis(c.x, plot_w, |labels| {
            let widest = labels
                .iter()
                .map(|l| text_size(&tick_style, l).0)
                .max()
                .unwrap_or(0);
            f64::from(widest) + 1.5 * f.tick
        });
        let overhang = match (axis.ticks().last(), axis.labels().last()) {
            (Some(t), Some(l)) => {
                let pos = (t - c.x.0) / (c.x.1 - c.x.0) * f64::from(plot_w);
                (pos + f64::from(text_size(&tick_style, l).0) / 2.0 - f64::from(plot_w)).ceil()
                    as i32
                    + 2
            }
            _ => 0,
        };
        x_axis = Some(axis);
        if overhang <= margin_right {
            break;
        }
        margin_right = overhang;
    }
    let x_axis = x_axis.expect("loop runs at least once");

    let mut chart = ChartBuilder::on(area)
        .margin_top(margin_top)
        .margin_bottom(margin_bottom)
        .margin_left(margin_left)
        .margin_right(margin_right)
        .x_label_area_size(x_area)
        .y_label_area_size(y_area)
        .build_cartesian_2d(x_axis.clone(), y_axis.clone())
        .map_err(render_err)?;

    // Grid, axis lines and tick marks from plotters; their labels are ours.
    let no_label = |_: &f64| String::new();
    chart
        .configure_mesh()
        .x_labels(x_axis.ticks().len())
        .y_labels(y_axis.ticks().len())
        .x_label_formatter(&no_label)
        .y_label_formatter(&no_label)
        .light_line_style(TRANSPARENT)
        .bold_line_style(RGBColor(0, 0, 0).mix(0.12).stroke_width(1))
        .axis_style(RGBColor(40, 40, 40).stroke_width(1))
        .set_all_tick_mark_size(tick_len)
        .draw()
        .map_err(render_err)?;

    let base = area.get_base_pixel();
    let at = |p: Pt| {
        let (x, y) = chart.backend_coord(&p);
        (x - base.0, y - base.1)
    };
    for (t, l) in x_axis.ticks().iter().zip(x_axis.labels()) {
        let (x, y) = at((*t, yr.0));
        font::draw_text(
            area,
            &l,
            &tick_style,
            (x, y + label_dist),
            (HPos::Center, VPos::Top),
            false,
            opts.text,
        )?;
    }
    for (t, l) in y_axis.ticks().iter().zip(&y_labels) {
        let (x, y) = at((c.x.0, *t));
        font::draw_text(
            area,
            l,
            &tick_style,
            (x - label_dist, y),
            (HPos::Right, VPos::Center),
            false,
            opts.text,
        )?;
    }
    let (left, bottom) = at((c.x.0, yr.0));
    let (right, upper) = at((c.x.1, yr.1));
    if !c.x_label.is_empty() {
        let pos = ((left + right) / 2, bottom + label_dist + th + gap);
        font::draw_text(
            area,
            c.x_label,
            &label_style,
            pos,
            (HPos::Center, VPos::Top),
            false,
            opts.text,
        )?;
    }
    if !c.y_label.is_empty() {
        let pos = (
            left - label_dist - y_label_w - gap - lh,
            (upper + bottom) / 2,
        );
        font::draw_text(
            area,
            c.y_label,
            &label_style,
            pos,
            (HPos::Center, VPos::Top),
            true,
            opts.text,
        )?;
    }

    let (pw, ph) = chart.plotting_area().dim_in_pixel();
    let rect: Rect = (c.x.0, c.x.1, yr.0, yr.1);
    // Everything drawn, as data-space segments, for legend placement.
    let mut occupied: Vec<(Pt, Pt)> = Vec::new();

    for (i, b) in c.bands.iter().enumerate() {
        let color = rgb(BAND_COLORS[i % BAND_COLORS.len()]);
        if b.lo.is_nan() || b.hi.is_nan() {
            continue;
        }
        let (lo, hi) = (b.lo.min(b.hi).max(yr.0), b.lo.max(b.hi).min(yr.1));
        if lo >= hi {
            continue; // outside the view
        }
        chart
            .draw_series(std::iter::once(Rectangle::new(
                [(c.x.0, lo), (c.x.1, hi)],
                color.mix(0.2).filled(),
            )))
            .map_err(render_err)?;
        for edge in [b.lo, b.hi] {
            if edge > yr.0 && edge < yr.1 {
                chart
                    .draw_series(LineSeries::new(
                        [(c.x.0, edge), (c.x.1, edge)],
                        color.mix(0.7).stroke_width(1),
                    ))
                    .map_err(render_err)?;
            }
        }
    }

    if !c.bars.is_empty() {
        let color = rgb(PALETTE[0]);
        let bars = || c.bars.iter().filter(|b| b.count > 0.0);
        chart
            .draw_series(bars().map(|b| {
                Rectangle::new(
                    [(b.x0, 0.0), (b.x1, b.count.min(yr.1))],
                    color.mix(0.55).filled(),
                )
            }))
            .map_err(render_err)?;
        chart
            .draw_series(bars().map(|b| {
                Rectangle::new(
                    [(b.x0, 0.0), (b.x1, b.count.min(yr.1))],
                    color.stroke_width(1),
                )
            }))
            .map_err(render_err)?;
        for b in bars() {
            // outline plus diagonals, so a legend inside a bar counts as a hit
            occupied.push(((b.x0, b.count), (b.x1, b.count)));
            occupied.push(((b.x0, 0.0), (b.x0, b.count)));
            occupied.push(((b.x1, 0.0), (b.x1, b.count)));
            occupied.push(((b.x0, 0.0), (b.x1, b.count)));
            occupied.push(((b.x0, b.count), (b.x1, 0.0)));
        }
    }

    let px = (
        (c.x.1 - c.x.0) / f64::from(pw.max(1)),
        (yr.1 - yr.0) / f64::from(ph.max(1)),
    );
    for line in &c.lines {
        for run in &line.runs {
            for piece in geom::clip_polyline(run, rect) {
                if piece.len() == 1 {
                    chart
                        .draw_series(std::iter::once(Circle::new(
                            piece[0],
                            opts.line_width + 1,
                            line.color.filled(),
                        )))
                        .map_err(render_err)?;
                    occupied.push((piece[0], piece[0]));
                    continue;
                }
                let piece = geom::decimate(&piece, c.x.0, c.x.1, pw as usize);
                occupied.extend(piece.windows(2).map(|s| (s[0], s[1])));
                draw_polyline(
                    &mut chart,
                    &piece,
                    dash_pattern(line.style),
                    line.color,
                    opts,
                    px,
                )?;
            }
        }
    }

    for (i, v) in c.vlines.iter().enumerate() {
        let color = rgb(MARKER_COLORS[i % MARKER_COLORS.len()]);
        if v.x.is_finite() && v.x >= c.x.0 && v.x <= c.x.1 {
            draw_polyline(
                &mut chart,
                &[(v.x, yr.0), (v.x, yr.1)],
                Some((8, 5)),
                color,
                opts,
                px,
            )?;
            occupied.push(((v.x, yr.0), (v.x, yr.1)));
        }
    }

    let plot = chart.plotting_area().strip_coord_spec();
    if c.no_data {
        let style = font::style(f.label).color(&RGBColor(120, 120, 120));
        let center = (pw as i32 / 2, ph as i32 / 2);
        font::draw_text(
            &plot,
            "no finite data",
            &style,
            center,
            (HPos::Center, VPos::Center),
            false,
            opts.text,
        )?;
    }

    if !legend.is_empty() {
        let to_px = |p: Pt| -> (f64, f64) {
            (
                (p.0 - c.x.0) / (c.x.1 - c.x.0) * f64::from(pw),
                (yr.1 - p.1) / (yr.1 - yr.0) * f64::from(ph),
            )
        };
        let segments: Vec<(Pt, Pt)> = occupied
            .iter()
            .map(|(a, b)| (to_px(*a), to_px(*b)))
            .collect();
        draw_legend(&plot, &legend, &segments, f, opts.text)?;
    }
    Ok(())
}

fn dash_pattern(style: LineStyle) -> Option<(u32, u32)> {
    match style {
        LineStyle::Solid => None,
        LineStyle::Dashed => Some((10, 6)),
        LineStyle::Dotted => Some((2, 5)),
    }
}

/// Draws a polyline in data coordinates, solid or with a `(dash, gap)`
/// pattern in pixels. `px` is the size of one pixel in data units.
fn draw_polyline<'a, DB: DrawingBackend + 'a>(
    chart: &mut Chart<'a, DB>,
    piece: &[Pt],
    dash: Option<(u32, u32)>,
    color: RGBColor,
    opts: Opts,
    px: (f64, f64),
) -> Result<(), PlotError> {
    let w = opts.line_width.max(1);
    let offsets: Vec<(f64, f64)> = if opts.emulate_wide_lines && w > 1 {
        let w = i32::try_from(w).unwrap_or(2);
        (0..w)
            .flat_map(|i| (0..w).map(move |j| (i, j)))
            // a 2 px line needs only the pixel, its right and its lower neighbour
            .filter(|&(i, j)| !(w == 2 && i == 1 && j == 1))
            .map(|(i, j)| (f64::from(i), f64::from(j)))
            .collect()
    } else {
        vec![(0.0, 0.0)]
    };
    let shape = color.stroke_width(if opts.emulate_wide_lines { 1 } else { w });
    for (ox, oy) in offsets {
        let pts: Vec<Pt> = piece
            .iter()
            .map(|p| (p.0 + ox * px.0, p.1 - oy * px.1))
            .collect();
        match dash {
            None => chart.draw_series(LineSeries::new(pts, shape)).map(|_| ()),
            Some((on, off)) => chart
                .draw_series(DashedLineSeries::new(pts, on, off, shape))
                .map(|_| ()),
        }
        .map_err(render_err)?;
    }
    Ok(())
}

/// How a legend entry is keyed.
enum Key {
    Line(LineStyle, ShapeStyle),
    Patch(RGBColor),
    Marker(ShapeStyle),
    Text,
}

struct Entry {
    label: String,
    key: Key,
}

/// Collects the legend entries of a cell: series, bands, markers, note.
fn legend_entries(c: &Content<'_>, line_width: u32) -> Vec<Entry> {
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
struct LegendStyle {
    font: TextStyle<'static>,
    key_len: i32,
    key_gap: i32,
    col_gap: i32,
    margin: i32,
    inset: i32,
    line_h: i32,
    row_h: i32,
}

impl LegendStyle {
    fn new(f: &Fonts) -> Self {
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
    fn height(&self, rows: usize) -> i32 {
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
fn draw_legend<DB: DrawingBackend>(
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
