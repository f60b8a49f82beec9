//! Figure rendering to PNG or SVG with plotters.
//!
//! A [`Figure`] is a grid of [`Panel`]s (line plots with optional shaded
//! [`Band`]s and vertical [`VLine`] markers); [`render_histograms`] draws a
//! grid of [`Histogram`]s. The output format follows the file extension
//! (`.png` or `.svg`).
//!
//! Behaviour worth knowing:
//!
//! * Non-finite samples (NaN, ±inf) are skipped and break the line.
//! * Without an explicit range the x axis is fitted tightly to the data (a
//!   5 % margin is added when some series' x is not non-decreasing, e.g. a
//!   phase portrait) and the y axis gets a 5 % margin. Bands are included
//!   in the automatic y range only if that does not stretch it beyond 10×
//!   the data span (pass [`Panel::y_range`] to force a view). Constant data
//!   get a symmetric range around the value. Histograms get extra headroom
//!   so the legend sits above the bars.
//! * Everything outside an explicit range is clipped at the axes.
//! * Long series are decimated per pixel column keeping each column's first,
//!   minimum, maximum and last sample, so spikes stay visible.
//! * Colours come from the Okabe–Ito colour-blind-safe [`PALETTE`].
//! * The legend (entries with non-empty labels) goes to the spot, among 25
//!   candidates and up to three column layouts, that covers the fewest
//!   drawn segments.
//! * Text is rendered with an embedded DejaVu Sans (see
//!   `assets/DejaVuSans-LICENSE.txt`), so no system font libraries are
//!   needed.

use std::fmt;
use std::path::{Path, PathBuf};

use plotters::prelude::*;

mod draw;
mod font;
mod geom;
mod ticks;

/// How a [`Series`] line is stroked.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum LineStyle {
    /// A continuous line.
    #[default]
    Solid,
    /// Long dashes.
    Dashed,
    /// Short dots.
    Dotted,
}

/// One line in a [`Panel`]: paired samples `x[i]`, `y[i]`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Series {
    /// Legend text; an empty label leaves the series out of the legend.
    pub label: String,
    /// Abscissae; must have the same length as `y`.
    pub x: Vec<f64>,
    /// Ordinates; non-finite values are skipped and break the line.
    pub y: Vec<f64>,
    /// Stroke pattern.
    pub style: LineStyle,
    /// Index into [`PALETTE`] (taken modulo its length); `None` uses the
    /// series' position in the panel.
    pub color: Option<usize>,
}

impl Series {
    /// A solid series with an automatic colour.
    pub fn new(label: impl Into<String>, x: Vec<f64>, y: Vec<f64>) -> Self {
        Self {
            label: label.into(),
            x,
            y,
            style: LineStyle::Solid,
            color: None,
        }
    }

    /// The same series with another stroke pattern.
    pub fn with_style(mut self, style: LineStyle) -> Self {
        self.style = style;
        self
    }

    /// The same series with a fixed [`PALETTE`] index.
    pub fn with_color(mut self, color: usize) -> Self {
        self.color = Some(color);
        self
    }
}

/// A horizontal shaded band `lo ≤ y ≤ hi`, e.g. a ±ε tolerance.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Band {
    /// Lower edge.
    pub lo: f64,
    /// Upper edge.
    pub hi: f64,
    /// Legend text; empty leaves the band out of the legend.
    pub label: String,
}

/// A vertical dashed marker at `x`, e.g. the moment a loop is closed.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct VLine {
    /// Position on the x axis.
    pub x: f64,
    /// Legend text; empty leaves the marker out of the legend.
    pub label: String,
}

/// One set of axes.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Panel {
    /// Title above the axes (panel letters such as "(a)" belong here).
    pub title: String,
    /// x-axis label, drawn exactly as given (include units).
    pub x_label: String,
    /// y-axis label, drawn exactly as given (include units).
    pub y_label: String,
    /// Lines, drawn in order (later on top).
    pub series: Vec<Series>,
    /// Shaded horizontal bands, drawn below the lines.
    pub bands: Vec<Band>,
    /// Vertical markers, drawn above the lines.
    pub vlines: Vec<VLine>,
    /// Fixed x range `(lo, hi)`; `None` fits the data.
    pub x_range: Option<(f64, f64)>,
    /// Fixed y range `(lo, hi)`; `None` fits the data (see module docs).
    pub y_range: Option<(f64, f64)>,
}

impl Panel {
    /// An empty panel with a title and axis labels.
    pub fn new(
        title: impl Into<String>,
        x_label: impl Into<String>,
        y_label: impl Into<String>,
    ) -> Self {
        Self {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            ..Self::default()
        }
    }
}

/// A grid of panels under a common title.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Figure {
    /// Figure title on top; empty for none.
    pub title: String,
    /// Panels in row-major order.
    pub panels: Vec<Panel>,
    /// Number of grid columns (0 is treated as 1; more columns than panels
    /// are reduced to the number of panels).
    pub columns: usize,
}

/// A histogram of `values`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Histogram {
    /// Title above the axes.
    pub title: String,
    /// x-axis label, drawn exactly as given (the y axis is "count").
    pub x_label: String,
    /// Samples; non-finite ones are left out (and counted in the legend).
    pub values: Vec<f64>,
    /// Number of equal-width bins over the finite data range (at most 4096);
    /// 0 chooses `√n` bins clamped to 5..=60. Constant data always get one
    /// bar centred on the value.
    pub bins: usize,
    /// Vertical markers such as a mean or a bound.
    pub markers: Vec<VLine>,
}

/// A histogram already counted: what [`Histogram::binned`] makes of its values, or what a
/// caller that cannot hold the values (a sweep of 10⁸ runs) counts itself with [`hist_bins`]
/// and [`bin_of`].
#[derive(Clone, Debug, PartialEq)]
pub struct BinnedHistogram {
    /// Title above the axes.
    pub title: String,
    /// x-axis label.
    pub x_label: String,
    /// Smallest and largest finite value (None: no finite value).
    pub extent: Option<(f64, f64)>,
    /// Count per bin, the bins of [`hist_bins`] for the extent and the number of finite values.
    pub counts: Vec<usize>,
    /// Non-finite values left out (noted in the legend).
    pub omitted: usize,
    /// Vertical markers.
    pub markers: Vec<VLine>,
}

pub use draw::{bin_of, hist_bins};

/// The Okabe–Ito colour-blind-safe palette as RGB, in the order used for
/// series: blue, vermillion, bluish green, orange, reddish purple, sky blue,
/// black, yellow. [`Series::color`] indexes this array.
pub const PALETTE: [(u8, u8, u8); 8] = [
    (0, 114, 178),
    (213, 94, 0),
    (0, 158, 115),
    (230, 159, 0),
    (204, 121, 167),
    (86, 180, 233),
    (0, 0, 0),
    (240, 228, 66),
];

/// Why a figure could not be rendered.
#[derive(Debug, Clone, PartialEq)]
pub enum PlotError {
    /// The output file could not be written, or its extension is not
    /// `.png`/`.svg`.
    Io {
        /// The output path.
        path: PathBuf,
        /// What went wrong.
        message: String,
    },
    /// Invalid input (mismatched lengths, bad range or size) or a failure
    /// inside plotters.
    Render(String),
    /// There was nothing to draw; names what was empty.
    Empty(&'static str),
}

impl fmt::Display for PlotError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            PlotError::Io { path, message } => {
                write!(f, "cannot write plot {}: {message}", path.display())
            }
            PlotError::Render(m) => write!(f, "plot rendering failed: {m}"),
            PlotError::Empty(what) => write!(f, "nothing to plot: {what}"),
        }
    }
}

impl std::error::Error for PlotError {}

#[derive(Clone, Copy)]
enum Format {
    Png,
    Svg,
}

fn output_format(path: &Path) -> Result<Format, PlotError> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    match ext.as_deref() {
        Some("png") => Ok(Format::Png),
        Some("svg") => Ok(Format::Svg),
        _ => Err(PlotError::Io {
            path: path.to_path_buf(),
            message: "unsupported file extension (expected .png or .svg)".into(),
        }),
    }
}

fn check_size((w, h): (u32, u32)) -> Result<(), PlotError> {
    if !(16..=16_384).contains(&w) || !(16..=16_384).contains(&h) {
        return Err(PlotError::Render(format!(
            "image size {w}x{h} out of range (16..=16384 per side)"
        )));
    }
    Ok(())
}

/// Renders `fig` to `path` (PNG or SVG, chosen by the extension) at `size`
/// pixels (width, height). PNG lines are 2 px wide.
///
/// # Errors
/// [`PlotError::Empty`] for a figure without panels, [`PlotError::Io`] for an
/// unsupported extension or a failed write, [`PlotError::Render`] for invalid
/// input (series with `x.len() != y.len()`, empty or non-finite fixed ranges,
/// a size outside 16..=16384) or a plotters failure. No file is written when
/// rendering fails.
pub fn render_figure(fig: &Figure, path: &Path, size: (u32, u32)) -> Result<(), PlotError> {
    if fig.panels.is_empty() {
        return Err(PlotError::Empty("figure has no panels"));
    }
    let cells: Vec<draw::Cell<'_>> = fig.panels.iter().map(draw::Cell::Panel).collect();
    render(&fig.title, &cells, fig.columns, path, size)
}

/// Renders a grid of histograms with a common `title` to `path` (PNG or SVG,
/// chosen by the extension) at `size` pixels.
///
/// # Errors
/// [`PlotError::Empty`] when `hists` is empty; otherwise as
/// [`render_figure`].
pub fn render_histograms(
    title: &str,
    hists: &[Histogram],
    columns: usize,
    path: &Path,
    size: (u32, u32),
) -> Result<(), PlotError> {
    let binned = hists
        .iter()
        .map(Histogram::binned)
        .collect::<Result<Vec<_>, _>>()?;
    render_binned_histograms(title, &binned, columns, path, size)
}

/// [`render_histograms`] for histograms already counted.
///
/// # Errors
/// As [`render_histograms`].
pub fn render_binned_histograms(
    title: &str,
    hists: &[BinnedHistogram],
    columns: usize,
    path: &Path,
    size: (u32, u32),
) -> Result<(), PlotError> {
    if hists.is_empty() {
        return Err(PlotError::Empty("no histograms"));
    }
    let cells: Vec<draw::Cell<'_>> = hists.iter().map(draw::Cell::Hist).collect();
    render(title, &cells, columns, path, size)
}

fn render(
    title: &str,
    cells: &[draw::Cell<'_>],
    columns: usize,
    path: &Path,
    size: (u32, u32),
) -> Result<(), PlotError> {
    let format = output_format(path)?;
    check_size(size)?;
    font::ensure_registered()?;
    let io_err = |message: String| PlotError::Io {
        path: path.to_path_buf(),
        message,
    };
    match format {
        Format::Png => {
            // Draw into memory first so that a failed render leaves no
            // half-drawn file behind (BitMapBackend saves itself on drop).
            let mut buf = vec![0u8; size.0 as usize * size.1 as usize * 3];
            {
                let root = BitMapBackend::with_buffer(&mut buf, size).into_drawing_area();
                draw::draw_grid(&root, title, cells, columns, draw::Opts::BITMAP)?;
                root.present().map_err(draw::render_err)?;
            }
            let mut file = BitMapBackend::new(path, size);
            file.blit_bitmap((0, 0), size, &buf)
                .map_err(draw::render_err)?;
            file.present().map_err(|e| io_err(e.to_string()))
        }
        Format::Svg => {
            let mut svg = String::new();
            {
                let root = SVGBackend::with_string(&mut svg, size).into_drawing_area();
                draw::draw_grid(&root, title, cells, columns, draw::Opts::SVG)?;
                root.present().map_err(draw::render_err)?;
            }
            std::fs::write(path, svg).map_err(|e| io_err(e.to_string()))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A fresh, empty directory under the system temp dir.
    fn temp_dir(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("dzctl-plot-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    fn two_panel_figure() -> Figure {
        let t: Vec<f64> = (0..2000).map(|i| i as f64 * 0.005).collect();
        let ref_: Vec<f64> = t.iter().map(|t| (t * 1.3).sin()).collect();
        let out: Vec<f64> = t.iter().map(|t| (t * 1.3 - 0.2).sin() * 0.98).collect();
        let err: Vec<f64> = ref_.iter().zip(&out).map(|(a, b)| a - b).collect();
        let mut a = Panel::new("(a) tracking", "time t [s]", "position y [m]");
        a.series.push(Series::new("reference r", t.clone(), ref_));
        a.series
            .push(Series::new("plant output", t.clone(), out).with_style(LineStyle::Dashed));
        a.vlines.push(VLine {
            x: 3.0,
            label: "loop closed".into(),
        });
        let mut b = Panel::new("(b) error", "time t [s]", "error e [m]");
        b.series.push(Series::new("tracking error", t, err));
        b.bands.push(Band {
            lo: -0.001,
            hi: 0.001,
            label: "±ε".into(),
        });
        Figure {
            title: "Demo figure".into(),
            panels: vec![a, b],
            columns: 2,
        }
    }

    fn png_size(bytes: &[u8]) -> (u32, u32) {
        assert!(bytes.len() > 24);
        assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "not a PNG");
        assert_eq!(&bytes[12..16], b"IHDR");
        let w = u32::from_be_bytes(bytes[16..20].try_into().unwrap());
        let h = u32::from_be_bytes(bytes[20..24].try_into().unwrap());
        (w, h)
    }

    #[test]
    fn two_panel_figure_renders_png_and_svg() {
        let dir = temp_dir("two-panel");
        let fig = two_panel_figure();
        let png = dir.join("fig.png");
        render_figure(&fig, &png, (900, 400)).unwrap();
        let bytes = std::fs::read(&png).unwrap();
        assert_eq!(png_size(&bytes), (900, 400));

        let svg = dir.join("fig.svg");
        render_figure(&fig, &svg, (900, 400)).unwrap();
        let text = std::fs::read_to_string(&svg).unwrap();
        assert!(text.starts_with("<svg"), "{}", &text[..text.len().min(80)]);
        assert!(
            text.contains("tracking error"),
            "series label missing from SVG"
        );
        assert!(
            text.contains("plant output"),
            "series label missing from SVG"
        );
        assert!(text.contains("time t [s]"), "axis label missing from SVG");
        assert!(text.contains("error e [m]"), "axis label missing from SVG");
        assert!(
            text.contains("Demo figure"),
            "figure title missing from SVG"
        );
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn nan_constant_and_empty_series_do_not_panic() {
        let dir = temp_dir("degenerate");
        let t: Vec<f64> = (0..500).map(f64::from).collect();
        let mut gappy: Vec<f64> = t.iter().map(|v| v.sqrt()).collect();
        for v in &mut gappy[100..180] {
            *v = f64::NAN;
        }
        gappy[300] = f64::INFINITY;
        gappy[301] = f64::NEG_INFINITY;
        let mut p1 = Panel::new("(a) gaps", "t [s]", "y [-]");
        p1.series.push(Series::new("gappy", t.clone(), gappy));
        p1.series
            .push(Series::new("constant", t.clone(), vec![2.5; t.len()]));
        let mut p2 = Panel::new("(b) constant only", "t [s]", "y [-]");
        p2.series
            .push(Series::new("zero", t.clone(), vec![0.0; t.len()]));
        let mut p3 = Panel::new("(c) all NaN", "t [s]", "y [-]");
        p3.series
            .push(Series::new("nan", t.clone(), vec![f64::NAN; t.len()]));
        let mut p4 = Panel::new("(d) one point", "", "");
        p4.series.push(Series::new("", vec![1.0], vec![1.0]));
        p4.series.push(Series::new("empty", vec![], vec![]));
        let p5 = Panel::new("(e) no series", "x", "y");
        let fig = Figure {
            title: String::new(),
            panels: vec![p1, p2, p3, p4, p5],
            columns: 3,
        };
        render_figure(&fig, &dir.join("degenerate.png"), (1200, 700)).unwrap();
        render_figure(&fig, &dir.join("degenerate.svg"), (1200, 700)).unwrap();

        let h = Histogram {
            title: "h".into(),
            x_label: "v".into(),
            values: vec![1.0, f64::NAN, 1.0, 1.0],
            bins: 0,
            markers: vec![VLine {
                x: 1.0,
                label: "mean".into(),
            }],
        };
        let h_nan = Histogram {
            values: vec![f64::NAN; 3],
            ..h.clone()
        };
        render_histograms("hist", &[h, h_nan], 2, &dir.join("hist.png"), (800, 400)).unwrap();
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn histograms_render_with_markers_and_note() {
        let dir = temp_dir("hist");
        let values: Vec<f64> = (0..400)
            .map(|i| {
                if i == 7 {
                    f64::NAN
                } else {
                    (f64::from(i) * 0.37).sin()
                }
            })
            .collect();
        let h = Histogram {
            title: "(a) spread".into(),
            x_label: "deviation d [mm]".into(),
            values,
            bins: 20,
            markers: vec![VLine {
                x: 0.5,
                label: "bound".into(),
            }],
        };
        let svg = dir.join("h.svg");
        render_histograms(
            "Histograms",
            &[h.clone(), h.clone(), h],
            2,
            &svg,
            (900, 600),
        )
        .unwrap();
        let text = std::fs::read_to_string(&svg).unwrap();
        for needle in [
            "Histograms",
            "(a) spread",
            "deviation d [mm]",
            "count",
            "bound",
            "1 non-finite omitted",
        ] {
            assert!(text.contains(needle), "{needle:?} missing from SVG");
        }
        let png = dir.join("H.PNG");
        render_histograms("Histograms", &[Histogram::default()], 1, &png, (300, 200)).unwrap();
        assert_eq!(png_size(&std::fs::read(&png).unwrap()), (300, 200));
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn empty_inputs_give_empty_error() {
        let dir = temp_dir("empty");
        let fig = Figure {
            title: "nothing".into(),
            panels: vec![],
            columns: 2,
        };
        let e = render_figure(&fig, &dir.join("x.png"), (400, 300)).unwrap_err();
        assert!(matches!(e, PlotError::Empty(_)), "{e:?}");
        let e = render_histograms("t", &[], 1, &dir.join("h.png"), (400, 300)).unwrap_err();
        assert!(matches!(e, PlotError::Empty(_)), "{e:?}");
        assert!(!dir.join("x.png").exists());
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn unknown_extension_is_an_error_naming_the_path() {
        let dir = temp_dir("ext");
        let path = dir.join("figure.jpg");
        let e = render_figure(&two_panel_figure(), &path, (400, 300)).unwrap_err();
        assert!(
            matches!(&e, PlotError::Io { path: p, .. } if p == &path),
            "{e:?}"
        );
        assert!(e.to_string().contains(&path.display().to_string()), "{e}");
        assert!(!path.exists());
        let e = render_figure(&two_panel_figure(), &dir.join("noext"), (400, 300)).unwrap_err();
        assert!(e.to_string().contains("noext"), "{e}");
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn invalid_input_is_reported() {
        let dir = temp_dir("invalid");
        let mut fig = two_panel_figure();
        fig.panels[0].series[0].y.pop();
        let e = render_figure(&fig, &dir.join("a.png"), (600, 400)).unwrap_err();
        assert!(
            matches!(&e, PlotError::Render(m) if m.contains("reference r")),
            "{e:?}"
        );
        let mut fig = two_panel_figure();
        fig.panels[1].y_range = Some((1.0, 1.0));
        let e = render_figure(&fig, &dir.join("b.png"), (600, 400)).unwrap_err();
        assert!(matches!(e, PlotError::Render(_)), "{e:?}");
        let e = render_figure(&two_panel_figure(), &dir.join("c.png"), (0, 400)).unwrap_err();
        assert!(matches!(e, PlotError::Render(_)), "{e:?}");
        assert!(!dir.join("a.png").exists() && !dir.join("b.png").exists());
        let e =
            render_figure(&two_panel_figure(), &dir.join("missing/d.png"), (600, 400)).unwrap_err();
        assert!(matches!(e, PlotError::Io { .. }), "{e:?}");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
