//! Drawing with plotters: grid layout and one chart per cell.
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
//! * the legend is drawn by hand ([`crate::legend`]) so that it can use
//!   several columns and be moved to where it hides the least data.

use plotters::coord::cartesian::Cartesian2d;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, VPos};

use crate::content::{Cell, Content};
use crate::error::render_err;
use crate::font::{self, text_size, TextMode};
use crate::geom::{self, Pt, Rect};
use crate::legend::{draw_legend, legend_entries, LegendStyle};
use crate::palette::{rgb, BAND_COLORS, MARKER_COLORS};
use crate::ticks::{nice_ticks, Axis};
use crate::{LineStyle, PlotError, PALETTE};

/// Backend-dependent drawing choices.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Opts {
    /// Line width in pixels.
    pub(crate) line_width: u32,
    /// Build wide lines from 1 px lines shifted by whole pixels instead of
    /// plotters' wide-path polygons. Needed for the bitmap backend: it fills
    /// a wide path as one polygon, which self-intersects on dense zig-zag
    /// data (min/max decimation output) and then renders with holes and
    /// broken spikes. The SVG backend strokes natively and does not need it.
    pub(crate) emulate_wide_lines: bool,
    /// How text is put on the canvas.
    pub(crate) text: TextMode,
}

impl Opts {
    /// Settings for PNG output.
    pub(crate) const BITMAP: Opts = Opts {
        line_width: 2,
        emulate_wide_lines: true,
        text: TextMode::PerGlyph,
    };
    /// Settings for SVG output.
    pub(crate) const SVG: Opts = Opts {
        line_width: 2,
        emulate_wide_lines: false,
        text: TextMode::Backend,
    };
}

/// Font sizes (plotters "size": pixel height of the font's ascent−descent).
pub(crate) struct Fonts {
    tick: f64,
    label: f64,
    title: f64,
    pub(crate) legend: f64,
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

/// Draws `cells` in a grid of `columns` under `title` onto `root`.
pub(crate) fn draw_grid<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    cells: &[Cell<'_>],
    columns: usize,
    opts: Opts,
) -> Result<(), PlotError> {
    // Validate everything before touching the canvas.
    let contents = cells
        .iter()
        .map(Cell::prepare)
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
#[expect(clippy::expect_used, reason = "the loop over 2..=12 runs")]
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

fn too_small(title: &str, (width, height): (i32, i32)) -> PlotError {
    PlotError::TooSmall {
        panel: title.to_string(),
        width: u32::try_from(width).unwrap_or(0),
        height: u32::try_from(height).unwrap_or(0),
    }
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
        return Err(too_small(c.title, (w, h)));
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
            return Err(too_small(c.title, (w, h)));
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
    #[expect(clippy::expect_used, reason = "the loop over 0..3 runs or returns")]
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
