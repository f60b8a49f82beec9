//! Why a figure could not be rendered: [`PlotError`].

use std::fmt;
use std::path::PathBuf;

/// Why a figure could not be rendered. Every variant names the offending
/// input (path, panel and series titles, sizes, values); no file is written
/// when rendering fails.
#[derive(Debug, Clone, PartialEq)]
pub enum PlotError {
    /// There was nothing to draw; names what was empty.
    Empty(&'static str),
    /// The output path's extension is neither `.png` nor `.svg` (any case).
    UnsupportedFormat {
        /// The output path.
        path: PathBuf,
    },
    /// The image size is outside `16..=16384` pixels per side.
    InvalidSize {
        /// Requested width in pixels.
        width: u32,
        /// Requested height in pixels.
        height: u32,
    },
    /// A series has `x.len() != y.len()`.
    LengthMismatch {
        /// Title of the panel holding the series.
        panel: String,
        /// Label of the series.
        series: String,
        /// Number of x values.
        x_len: usize,
        /// Number of y values.
        y_len: usize,
    },
    /// A fixed axis range is not finite `lo < hi`.
    InvalidRange {
        /// Title of the panel.
        panel: String,
        /// The field: `"x_range"` or `"y_range"`.
        field: &'static str,
        /// The given lower end.
        lo: f64,
        /// The given upper end.
        hi: f64,
    },
    /// The data's extent cannot be turned into a finite axis range (e.g. it
    /// spans more than `f64::MAX`).
    UnrepresentableRange {
        /// Title of the panel or histogram.
        panel: String,
    },
    /// The image leaves no room for a panel's plotting area.
    TooSmall {
        /// Title of the panel or histogram.
        panel: String,
        /// Width of the panel's grid cell in pixels.
        width: u32,
        /// Height of the panel's grid cell in pixels.
        height: u32,
    },
    /// The embedded font could not be read.
    Font(String),
    /// The output file could not be written.
    Io {
        /// The output path.
        path: PathBuf,
        /// What went wrong.
        message: String,
    },
    /// A failure inside plotters, or a figure whose data could not be
    /// assembled by its caller; the message says what.
    Render(String),
}

impl fmt::Display for PlotError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            PlotError::Empty(what) => write!(f, "nothing to plot: {what}"),
            PlotError::UnsupportedFormat { path } => write!(
                f,
                "cannot write plot {}: unsupported file extension (expected .png or .svg)",
                path.display()
            ),
            PlotError::InvalidSize { width, height } => write!(
                f,
                "image size {width}x{height} out of range (16..=16384 per side)"
            ),
            PlotError::LengthMismatch {
                panel,
                series,
                x_len,
                y_len,
            } => write!(
                f,
                "panel '{panel}': series '{series}' has {x_len} x values but {y_len} y values"
            ),
            PlotError::InvalidRange {
                panel,
                field,
                lo,
                hi,
            } => write!(
                f,
                "panel '{panel}': invalid {field} ({lo}, {hi}), need finite lo < hi"
            ),
            PlotError::UnrepresentableRange { panel } => {
                write!(f, "panel '{panel}': data range is not representable")
            }
            PlotError::TooSmall {
                panel,
                width,
                height,
            } => write!(
                f,
                "image too small for panel '{panel}' ({width}x{height} px cell)"
            ),
            PlotError::Font(m) => write!(f, "embedded font: {m}"),
            PlotError::Io { path, message } => {
                write!(f, "cannot write plot {}: {message}", path.display())
            }
            PlotError::Render(m) => write!(f, "plot rendering failed: {m}"),
        }
    }
}

impl std::error::Error for PlotError {}

/// Wraps any plotters error as [`PlotError::Render`].
pub(crate) fn render_err<E: fmt::Display>(e: E) -> PlotError {
    PlotError::Render(e.to_string())
}
