//! Figures to PNG or SVG over plotters: line-plot panels with shaded bands
//! and vertical markers, and histograms. Nothing here knows what is plotted.
//!
//! A [`Figure`] is a grid of [`Panel`]s (line plots of [`Series`], with
//! optional shaded [`Band`]s and vertical [`VLine`] markers), drawn by
//! [`render_figure`]; [`render_histograms`] draws a grid of [`Histogram`]s.
//! The output [`Format`] follows the file extension (`.png` or `.svg`).
//! Failures are a [`PlotError`] naming the offending input.
//!
//! ```no_run
//! use dzctl_plot::{render_figure, Band, Figure, Panel, Series};
//!
//! let t: Vec<f64> = (0..100).map(|i| f64::from(i) * 0.1).collect();
//! let e: Vec<f64> = t.iter().map(|t| 0.002 * (-t).exp()).collect();
//! let mut p = Panel::new("(a) error", "time t [s]", "e [m]");
//! p.series.push(Series::new("e(t)", t, e));
//! p.bands.push(Band { lo: -0.001, hi: 0.001, label: "±ε".into() });
//! let fig = Figure { title: "Demo".into(), panels: vec![p], columns: 1 };
//! render_figure(&fig, std::path::Path::new("demo.png"), (800, 500))?;
//! # Ok::<(), dzctl_plot::PlotError>(())
//! ```
//!
//! Behaviour worth knowing:
//!
//! * Non-finite samples (NaN, ±inf) are skipped and break the line; a panel
//!   whose series have no finite point says "no finite data". Empty series
//!   are allowed (they draw nothing); a figure without panels or an empty
//!   list of histograms is [`PlotError::Empty`].
//! * Without an explicit range the x axis is fitted tightly to the data (a
//!   5 % margin is added when some series' x is not non-decreasing, e.g. a
//!   phase portrait) and the y axis gets a 5 % margin. Bands are included
//!   in the automatic y range only if that does not stretch it beyond 10×
//!   the data span (pass [`Panel::y_range`] to force a view). Constant data
//!   get a symmetric range around the value. Histograms get extra headroom
//!   so the legend sits above the bars.
//! * Everything outside an explicit range is clipped at the axes.
//! * Ticks are steps of 1, 2 or 5 × 10^k ([`ticks::nice_ticks`]), as many
//!   as fit, with one shared label format per axis ([`ticks::TickFormat`]).
//! * Long series are decimated per pixel column keeping each column's first,
//!   minimum, maximum and last sample, so spikes stay visible.
//! * Colours come from the Okabe–Ito colour-blind-safe [`PALETTE`].
//! * The legend (entries with non-empty labels) goes to the spot, among 25
//!   candidates and up to three column layouts, that covers the fewest
//!   drawn segments.
//! * Text is rendered with an embedded DejaVu Sans (see
//!   `assets/DejaVuSans-LICENSE.txt`), so no system font libraries are
//!   needed; its metrics (advances, side bearings, kerning) come from
//!   `ab_glyph`. In PNGs each glyph is placed individually, because
//!   plotters 0.3.7 drops the glyphs' left side bearings.

#![forbid(unsafe_code)]

mod annotation;
mod content;
mod draw;
mod error;
mod figure;
mod font;
mod geom;
mod histogram;
mod legend;
mod palette;
mod panel;
mod render;
mod series;
pub mod ticks;

pub use annotation::{Band, VLine};
pub use error::PlotError;
pub use figure::Figure;
pub use histogram::{bin_of, hist_bins, BinnedHistogram, Histogram, MAX_BINS};
pub use palette::PALETTE;
pub use panel::Panel;
pub use render::{render_binned_histograms, render_figure, render_histograms, Format, SIZE_LIMITS};
pub use series::{LineStyle, Series};
