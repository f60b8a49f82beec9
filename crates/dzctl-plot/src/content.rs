//! What a grid cell draws, validated before anything touches the canvas:
//! finite runs of each series, histogram bins, and the final axis ranges.

use plotters::style::RGBColor;

use crate::geom::{self, Pt};
use crate::histogram::{hist_bins, BinnedHistogram};
use crate::palette::rgb;
use crate::{Band, LineStyle, Panel, PlotError, VLine, PALETTE};

/// One grid cell to draw.
pub(crate) enum Cell<'a> {
    /// A line-plot panel.
    Panel(&'a Panel),
    /// A histogram.
    Hist(&'a BinnedHistogram),
}

impl Cell<'_> {
    /// Validates the cell and computes what to draw.
    pub(crate) fn prepare(&self) -> Result<Content<'_>, PlotError> {
        match self {
            Cell::Panel(p) => prepare_panel(p),
            Cell::Hist(h) => prepare_hist(h),
        }
    }
}

/// Relative margin added above and below automatic y ranges (and on both
/// sides of automatic x ranges of non-monotonic data).
const Y_MARGIN: f64 = 0.05;
/// Bands/markers stretching the automatic range beyond this factor of the
/// data span are left out of it.
const NEAR_FACTOR: f64 = 10.0;

/// A line ready for drawing: finite runs, palette colour resolved.
pub(crate) struct Line<'a> {
    pub(crate) label: &'a str,
    pub(crate) style: LineStyle,
    pub(crate) color: RGBColor,
    pub(crate) runs: Vec<Vec<Pt>>,
}

/// A histogram bar.
pub(crate) struct Bar {
    pub(crate) x0: f64,
    pub(crate) x1: f64,
    pub(crate) count: f64,
}

/// Everything a cell draws, validated and with final axis ranges.
pub(crate) struct Content<'a> {
    pub(crate) title: &'a str,
    pub(crate) x_label: &'a str,
    pub(crate) y_label: &'a str,
    pub(crate) lines: Vec<Line<'a>>,
    pub(crate) bars: Vec<Bar>,
    pub(crate) bands: &'a [Band],
    pub(crate) vlines: &'a [VLine],
    pub(crate) x: (f64, f64),
    pub(crate) y: (f64, f64),
    /// Draw a "no finite data" note.
    pub(crate) no_data: bool,
    /// A text-only legend entry (e.g. omitted non-finite samples).
    pub(crate) note: Option<String>,
}

fn check_range(
    r: Option<(f64, f64)>,
    field: &'static str,
    title: &str,
) -> Result<Option<(f64, f64)>, PlotError> {
    match r {
        Some((lo, hi)) if !(lo.is_finite() && hi.is_finite() && hi > lo) => {
            Err(PlotError::InvalidRange {
                panel: title.to_string(),
                field,
                lo,
                hi,
            })
        }
        r => Ok(r),
    }
}

pub(crate) fn unrepresentable(title: &str) -> PlotError {
    PlotError::UnrepresentableRange {
        panel: title.to_string(),
    }
}

fn prepare_panel(p: &Panel) -> Result<Content<'_>, PlotError> {
    let x_fixed = check_range(p.x_range, "x_range", &p.title)?;
    let y_fixed = check_range(p.y_range, "y_range", &p.title)?;
    let mut lines = Vec::with_capacity(p.series.len());
    for (i, s) in p.series.iter().enumerate() {
        if s.x.len() != s.y.len() {
            return Err(PlotError::LengthMismatch {
                panel: p.title.clone(),
                series: s.label.clone(),
                x_len: s.x.len(),
                y_len: s.y.len(),
            });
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
