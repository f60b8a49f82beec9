//! Drawing with plotters: grid layout, one chart per cell, legends.
//!
//! All geometry is clipped and decimated here before plotters sees it:
//! plotters does not clip elements to the plotting area (anything outside an
//! explicit range would be painted over the axes and neighbouring panels),
//! and drawing 100k-point paths with thick strokes is slow.

use plotters::coord::cartesian::Cartesian2d;
use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::geom::{self, Pt, Rect};
use super::ticks::{nice_ticks, Axis};
use super::{Band, Histogram, LineStyle, Panel, PlotError, VLine, PALETTE};

/// One grid cell to draw.
pub(super) enum Cell<'a> {
    /// A line-plot panel.
    Panel(&'a Panel),
    /// A histogram.
    Hist(&'a Histogram),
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
/// Relative margin added above and below automatic y ranges.
const Y_MARGIN: f64 = 0.05;
/// Bands/markers stretching the automatic range beyond this factor of the
/// data span are left out of it.
const NEAR_FACTOR: f64 = 10.0;

fn rgb((r, g, b): (u8, u8, u8)) -> RGBColor {
    RGBColor(r, g, b)
}

/// How lines are stroked.
#[derive(Debug, Clone, Copy)]
pub(super) struct Stroke {
    /// Line width in pixels.
    pub(super) width: u32,
    /// Build wide lines from 1 px lines shifted by whole pixels instead of
    /// plotters' wide-path polygons. Needed for the bitmap backend: it fills
    /// a wide path as one polygon, which self-intersects on dense zig-zag
    /// data (min/max decimation output) and then renders with holes and
    /// broken spikes. The SVG backend strokes natively and does not need it.
    pub(super) emulate: bool,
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
        let base = ((f64::from(w) * f64::from(h)).sqrt() * 0.036).clamp(11.0, 24.0);
        Self {
            tick: base,
            label: base * 1.05,
            title: base * 1.15,
            legend: base * 0.95,
        }
    }
}

fn font(size: f64) -> TextStyle<'static> {
    ("sans-serif", size).into_font().color(&BLACK)
}

fn text_size(style: &TextStyle<'_>, text: &str) -> Result<(i32, i32), PlotError> {
    let (w, h) = style.font.box_size(text).map_err(render_err)?;
    Ok((w as i32, h as i32))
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
    let no_data = all_points().next().is_none();

    let x = match x_fixed {
        Some(r) => r,
        None => match geom::extent(all_points().map(|p| p.0)) {
            Some((lo, hi)) => {
                geom::pad_range(lo, hi, 0.0).ok_or_else(|| unrepresentable(&p.title))?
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

fn prepare_hist(h: &Histogram) -> Result<Content<'_>, PlotError> {
    let finite: Vec<f64> = h.values.iter().copied().filter(|v| v.is_finite()).collect();
    let omitted = h.values.len() - finite.len();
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
    let Some((lo, hi)) = geom::extent(finite.iter().copied()) else {
        return Ok(content);
    };
    let (blo, bhi) = geom::pad_range(lo, hi, 0.0).ok_or_else(|| unrepresentable(&h.title))?;
    let (blo, bhi) = if lo == hi { (blo, bhi) } else { (lo, hi) };
    let bins = if h.bins == 0 {
        ((finite.len() as f64).sqrt().ceil() as usize).clamp(5, 60)
    } else {
        h.bins.min(MAX_BINS)
    };
    let width = (bhi - blo) / bins as f64;
    let mut counts = vec![0usize; bins];
    for v in &finite {
        let k = (((v - blo) / width).floor().max(0.0) as usize).min(bins - 1);
        counts[k] += 1;
    }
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
        .fold(Some((blo, bhi)), |acc, m| {
            geom::include_if_near(acc, (m.x, m.x), NEAR_FACTOR)
        })
        .unwrap_or((blo, bhi));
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
    stroke: Stroke,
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
        let style = font(fonts.title * 1.2);
        let (_, th) = text_size(&style, title)?;
        let pad = (fonts.tick * 0.6).round() as i32;
        root.draw_text(
            title,
            &style.pos(Pos::new(HPos::Center, VPos::Top)),
            (w as i32 / 2, pad),
        )
        .map_err(render_err)?;
        root.split_vertically(th + 2 * pad).1
    };
    for (content, area) in contents.iter().zip(body.split_evenly((rows, cols))) {
        draw_cell(&area, content, &fonts, stroke)?;
    }
    Ok(())
}

/// Picks x ticks so that labels do not collide at `plot_w` pixels.
fn choose_x_axis(
    x: (f64, f64),
    plot_w: i32,
    style: &TextStyle<'_>,
    fs: f64,
) -> Result<Axis, PlotError> {
    let mut fallback = None;
    for n in (2..=12).rev() {
        let (t, step) = nice_ticks(x.0, x.1, n);
        let axis = Axis::new(x.0, x.1, t, step);
        let mut widest = 0;
        for l in axis.labels() {
            widest = widest.max(text_size(style, &l)?.0);
        }
        let spacing = step / (x.1 - x.0) * f64::from(plot_w);
        if spacing >= f64::from(widest) + 1.5 * fs {
            return Ok(axis);
        }
        fallback = Some(axis);
    }
    Ok(fallback.expect("loop runs at least once"))
}

type Chart<'a, DB> = ChartContext<'a, DB, Cartesian2d<Axis, Axis>>;

fn draw_cell<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    c: &Content<'_>,
    f: &Fonts,
    stroke: Stroke,
) -> Result<(), PlotError> {
    let (w, h) = area.dim_in_pixel();
    let (w, h) = (w as i32, h as i32);
    let tick_style = font(f.tick);
    let label_style = font(f.label);
    let title_style = font(f.title);
    let th = text_size(&tick_style, "0")?.1;
    let lh = text_size(&label_style, "Ag")?.1;
    let pad = (f.tick * 0.4).round() as i32;

    let mut top = pad;
    if !c.title.is_empty() {
        area.draw_text(
            c.title,
            &title_style.pos(Pos::new(HPos::Center, VPos::Top)),
            (w / 2, pad),
        )
        .map_err(render_err)?;
        top += text_size(&title_style, c.title)?.1 + pad;
    }

    // plotters puts tick labels 2 × tick length away from the axis.
    let tick_len = (f.tick * 0.35).round().max(3.0) as i32;
    let label_dist = 2 * tick_len;
    let gap = (f.tick * 0.45).round() as i32;
    let x_area = label_dist + th + if c.x_label.is_empty() { 0 } else { gap + lh } + 2;
    let margin_top = top + th / 2 + 2;
    let margin_bottom = pad / 2;
    let margin_left = pad;
    let plot_h = h - margin_top - margin_bottom - x_area;
    if plot_h < 16 {
        return Err(PlotError::Render(format!(
            "image too small for panel '{}'",
            c.title
        )));
    }

    let max_y_ticks = ((f64::from(plot_h) / (f64::from(th) * 2.4)).floor() as usize).clamp(2, 10);
    let (yt, ys) = nice_ticks(c.y.0, c.y.1, max_y_ticks);
    let y_axis = Axis::new(c.y.0, c.y.1, yt, ys);
    let mut y_label_w = 0;
    for l in y_axis.labels() {
        y_label_w = y_label_w.max(text_size(&tick_style, &l)?.0);
    }
    let y_area = label_dist + y_label_w + if c.y_label.is_empty() { 0 } else { gap + lh } + 2;

    // The last x label is centred on its tick and may hang over the right
    // edge of the plot; grow the right margin until it fits.
    let mut margin_right = (f.tick * 0.8).round() as i32;
    let mut x_axis = None;
    for _ in 0..3 {
        let plot_w = w - margin_left - margin_right - y_area;
        if plot_w < 16 {
            return Err(PlotError::Render(format!(
                "image too small for panel '{}'",
                c.title
            )));
        }
        let axis = choose_x_axis(c.x, plot_w, &tick_style, f.tick)?;
        let overhang = match (axis.ticks().last(), axis.labels().last()) {
            (Some(t), Some(l)) => {
                let pos = (t - c.x.0) / (c.x.1 - c.x.0) * f64::from(plot_w);
                (pos + f64::from(text_size(&tick_style, l)?.0) / 2.0 - f64::from(plot_w)).ceil()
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

    {
        let grid = RGBColor(0, 0, 0).mix(0.12);
        let mut mesh = chart.configure_mesh();
        mesh.x_labels(x_axis.ticks().len())
            .y_labels(y_axis.ticks().len())
            .light_line_style(TRANSPARENT)
            .bold_line_style(grid.stroke_width(1))
            .axis_style(RGBColor(40, 40, 40).stroke_width(1))
            .set_all_tick_mark_size(tick_len)
            .label_style(tick_style.clone())
            .axis_desc_style(label_style.clone());
        if !c.x_label.is_empty() {
            mesh.x_desc(c.x_label);
        }
        if !c.y_label.is_empty() {
            mesh.y_desc(c.y_label);
        }
        mesh.draw().map_err(render_err)?;
    }

    let (pw, ph) = chart.plotting_area().dim_in_pixel();
    let rect: Rect = (c.x.0, c.x.1, c.y.0, c.y.1);
    let mut legend = Vec::new();
    // Pixel-space segments and boxes of everything drawn, for legend placement.
    let to_px = |p: Pt| -> (f64, f64) {
        (
            (p.0 - c.x.0) / (c.x.1 - c.x.0) * f64::from(pw),
            (c.y.1 - p.1) / (c.y.1 - c.y.0) * f64::from(ph),
        )
    };
    let mut occupied: Vec<(Pt, Pt)> = Vec::new();

    for (i, b) in c.bands.iter().enumerate() {
        let color = rgb(BAND_COLORS[i % BAND_COLORS.len()]);
        let (lo, hi) = (b.lo.min(b.hi).max(c.y.0), b.lo.max(b.hi).min(c.y.1));
        if !(lo < hi) {
            continue; // outside the view, or NaN
        }
        chart
            .draw_series(std::iter::once(Rectangle::new(
                [(c.x.0, lo), (c.x.1, hi)],
                color.mix(0.2).filled(),
            )))
            .map_err(render_err)?;
        for edge in [b.lo, b.hi] {
            if edge > c.y.0 && edge < c.y.1 {
                chart
                    .draw_series(LineSeries::new(
                        [(c.x.0, edge), (c.x.1, edge)],
                        color.mix(0.7).stroke_width(1),
                    ))
                    .map_err(render_err)?;
            }
        }
        if !b.label.is_empty() {
            legend.push(Entry {
                label: b.label.clone(),
                key: Key::Patch(color),
            });
        }
    }

    if !c.bars.is_empty() {
        let color = rgb(PALETTE[0]);
        chart
            .draw_series(c.bars.iter().filter(|b| b.count > 0.0).map(|b| {
                Rectangle::new(
                    [(b.x0, 0.0), (b.x1, b.count.min(c.y.1))],
                    color.mix(0.55).filled(),
                )
            }))
            .map_err(render_err)?;
        chart
            .draw_series(c.bars.iter().filter(|b| b.count > 0.0).map(|b| {
                Rectangle::new(
                    [(b.x0, 0.0), (b.x1, b.count.min(c.y.1))],
                    color.stroke_width(1),
                )
            }))
            .map_err(render_err)?;
        for b in c.bars.iter().filter(|b| b.count > 0.0) {
            occupied.push(((b.x0, b.count), (b.x1, b.count)));
            occupied.push(((b.x0, 0.0), (b.x0, b.count)));
            occupied.push(((b.x1, 0.0), (b.x1, b.count)));
            occupied.push(((b.x0, 0.0), (b.x1, b.count)));
            occupied.push(((b.x0, b.count), (b.x1, 0.0)));
        }
    }

    let px = (
        (c.x.1 - c.x.0) / f64::from(pw.max(1)),
        (c.y.1 - c.y.0) / f64::from(ph.max(1)),
    );
    for line in &c.lines {
        let shape = line.color.stroke_width(stroke.width);
        for run in &line.runs {
            for piece in geom::clip_polyline(run, rect) {
                if piece.len() == 1 {
                    chart
                        .draw_series(std::iter::once(Circle::new(
                            piece[0],
                            stroke.width + 1,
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
                    stroke,
                    px,
                )?;
            }
        }
        if !line.label.is_empty() {
            legend.push(Entry {
                label: line.label.to_string(),
                key: Key::Line(line.style, shape),
            });
        }
    }

    for (i, v) in c.vlines.iter().enumerate() {
        let color = rgb(MARKER_COLORS[i % MARKER_COLORS.len()]);
        let shape = color.stroke_width(stroke.width);
        if v.x.is_finite() && v.x >= c.x.0 && v.x <= c.x.1 {
            draw_polyline(
                &mut chart,
                &[(v.x, c.y.0), (v.x, c.y.1)],
                Some((8, 5)),
                color,
                stroke,
                px,
            )?;
            occupied.push(((v.x, c.y.0), (v.x, c.y.1)));
        }
        if !v.label.is_empty() {
            legend.push(Entry {
                label: v.label.clone(),
                key: Key::Marker(shape),
            });
        }
    }

    if let Some(note) = &c.note {
        legend.push(Entry {
            label: note.clone(),
            key: Key::Text,
        });
    }

    if c.no_data {
        let center = ((c.x.0 + c.x.1) / 2.0, (c.y.0 + c.y.1) / 2.0);
        chart
            .draw_series(std::iter::once(Text::new(
                "no finite data",
                center,
                font(f.label)
                    .color(&RGBColor(120, 120, 120))
                    .pos(Pos::new(HPos::Center, VPos::Center)),
            )))
            .map_err(render_err)?;
    }

    if !legend.is_empty() {
        let px_segments: Vec<((f64, f64), (f64, f64))> = occupied
            .iter()
            .map(|(a, b)| (to_px(*a), to_px(*b)))
            .collect();
        draw_legend(
            &chart.plotting_area().strip_coord_spec(),
            &legend,
            &px_segments,
            f,
        )?;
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
    stroke: Stroke,
    px: (f64, f64),
) -> Result<(), PlotError> {
    let offsets: Vec<(f64, f64)> = if stroke.emulate && stroke.width > 1 {
        let w = stroke.width as i32;
        let mut o = Vec::new();
        for i in 0..w {
            for j in 0..w {
                // a 2-px line needs only the pixel, its right and lower neighbour
                if w == 2 && i == 1 && j == 1 {
                    continue;
                }
                o.push((f64::from(i), f64::from(j)));
            }
        }
        o
    } else {
        vec![(0.0, 0.0)]
    };
    let width = if stroke.emulate { 1 } else { stroke.width };
    let shape = color.stroke_width(width);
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

/// Draws the legend inside the plotting area at the position (from a grid of
/// candidates, corners preferred) that covers the fewest drawn segments.
/// Entries flow into several columns when one column would not fit the
/// plot height. Drawn by hand rather than with plotters' series labels,
/// which only know one column and nine fixed positions.
fn draw_legend<DB: DrawingBackend>(
    plot: &DrawingArea<DB, Shift>,
    entries: &[Entry],
    occupied: &[((f64, f64), (f64, f64))],
    f: &Fonts,
) -> Result<(), PlotError> {
    let (pw, ph) = plot.dim_in_pixel();
    let (pw, ph) = (pw as i32, ph as i32);
    let style = font(f.legend);
    let key_len = (f.legend * 1.8).round() as i32;
    let key_gap = (f.legend * 0.5).round() as i32;
    let col_gap = (f.legend * 1.0).round() as i32;
    let margin = (f.legend * 0.45).round() as i32;
    let inset = (f.legend * 0.4).round() as i32;
    let line_h = text_size(&style, "Ag")?.1;
    let row_h = (f64::from(line_h) * 1.3).round() as i32;
    let mut text_w = Vec::with_capacity(entries.len());
    for e in entries {
        text_w.push(text_size(&style, &e.label)?.0);
    }

    let n = entries.len() as i32;
    let fit_rows = ((ph - 2 * inset - 2 * margin) / row_h).max(1);
    let ncols = (n + fit_rows - 1) / fit_rows;
    let nrows = (n + ncols - 1) / ncols;
    let col_w: Vec<i32> = (0..ncols)
        .map(|c| {
            let widest = (0..nrows)
                .filter_map(|r| text_w.get((c * nrows + r) as usize))
                .copied()
                .max()
                .unwrap_or(0);
            let key = entries
                .iter()
                .skip((c * nrows) as usize)
                .take(nrows as usize)
                .any(|e| !matches!(e.key, Key::Text));
            widest + if key { key_len + key_gap } else { 0 }
        })
        .collect();
    let box_w = col_w.iter().sum::<i32>() + col_gap * (ncols - 1) + 2 * margin;
    let box_h = nrows * row_h + 2 * margin - (row_h - line_h);

    // Candidate corners: a 5 × 5 grid, corners first, then edge midpoints.
    let xs = spread(inset, pw - box_w - inset);
    let ys = spread(inset, ph - box_h - inset);
    let order = [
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
    let hits = |x: i32, y: i32| -> usize {
        let r: Rect = (
            f64::from(x),
            f64::from(x + box_w),
            f64::from(y),
            f64::from(y + box_h),
        );
        occupied
            .iter()
            .filter(|(a, b)| geom::clip_segment(*a, *b, r).is_some())
            .count()
    };
    let mut best = (xs[4], ys[0]);
    let mut best_hits = usize::MAX;
    for (i, j) in order {
        let h = hits(xs[i], ys[j]);
        if h < best_hits {
            best_hits = h;
            best = (xs[i], ys[j]);
        }
        if h == 0 {
            break;
        }
    }
    let (x0, y0) = (best.0.max(0), best.1.max(0));

    // If data must be covered, let it show through more.
    let alpha = if best_hits == 0 { 0.85 } else { 0.7 };
    plot.draw(&Rectangle::new(
        [(x0, y0), (x0 + box_w, y0 + box_h)],
        WHITE.mix(alpha).filled(),
    ))
    .map_err(render_err)?;
    plot.draw(&Rectangle::new(
        [(x0, y0), (x0 + box_w, y0 + box_h)],
        RGBColor(0, 0, 0).mix(0.25),
    ))
    .map_err(render_err)?;

    let text_style = style.pos(Pos::new(HPos::Left, VPos::Center));
    let mut cx = x0 + margin;
    for (c, w) in col_w.iter().enumerate() {
        for r in 0..nrows {
            let Some(e) = entries.get(c * nrows as usize + r as usize) else {
                break;
            };
            let cy = y0 + margin + r * row_h + line_h / 2;
            let tx = if matches!(e.key, Key::Text) {
                cx
            } else {
                cx + key_len + key_gap
            };
            draw_key(plot, &e.key, (cx, cy), key_len, line_h)?;
            plot.draw_text(&e.label, &text_style, (tx, cy))
                .map_err(render_err)?;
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
            let half = (line_h / 2 - 1).max(2);
            plot.draw(&Rectangle::new(
                [(x, y - half), (x + len, y + half)],
                color.mix(0.35).filled(),
            ))
        }
        Key::Marker(s) => {
            let half = (line_h / 2).max(3);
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
