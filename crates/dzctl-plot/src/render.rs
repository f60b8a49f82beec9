//! Output: a figure or a set of histograms to a PNG or SVG file.

use std::path::Path;

use plotters::prelude::*;

use crate::content::Cell;
use crate::draw::{self, Opts};
use crate::error::render_err;
use crate::{font, BinnedHistogram, Figure, Histogram, PlotError};

/// Smallest and largest accepted image side, in pixels.
pub const SIZE_LIMITS: std::ops::RangeInclusive<u32> = 16..=16_384;

/// An output file format, chosen by the path's extension.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// A PNG bitmap (`.png`); lines 2 px wide, glyphs placed one by one.
    Png,
    /// An SVG document (`.svg`); text stays text (`<text>` elements).
    Svg,
}

impl Format {
    /// The format for `path`'s extension (`.png` or `.svg`, any case).
    ///
    /// # Errors
    /// [`PlotError::UnsupportedFormat`] naming the path for any other or a
    /// missing extension.
    pub fn from_path(path: &Path) -> Result<Self, PlotError> {
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        match ext.as_deref() {
            Some("png") => Ok(Format::Png),
            Some("svg") => Ok(Format::Svg),
            _ => Err(PlotError::UnsupportedFormat {
                path: path.to_path_buf(),
            }),
        }
    }
}

fn check_size((width, height): (u32, u32)) -> Result<(), PlotError> {
    if !SIZE_LIMITS.contains(&width) || !SIZE_LIMITS.contains(&height) {
        return Err(PlotError::InvalidSize { width, height });
    }
    Ok(())
}

/// Renders `fig` to `path` (PNG or SVG, chosen by the extension, see
/// [`Format::from_path`]) at `size` pixels (width, height). PNG lines are
/// 2 px wide.
///
/// # Errors
/// [`PlotError::Empty`] for a figure without panels,
/// [`PlotError::UnsupportedFormat`] for an extension other than `.png` or
/// `.svg`, [`PlotError::InvalidSize`] for a side outside [`SIZE_LIMITS`],
/// [`PlotError::LengthMismatch`] for a series with `x.len() != y.len()`,
/// [`PlotError::InvalidRange`] for an empty or non-finite fixed range,
/// [`PlotError::UnrepresentableRange`] and [`PlotError::TooSmall`] when the
/// data or the image leave nothing drawable, [`PlotError::Io`] for a failed
/// write and [`PlotError::Render`] for a plotters failure. No file is written
/// when rendering fails.
pub fn render_figure(fig: &Figure, path: &Path, size: (u32, u32)) -> Result<(), PlotError> {
    if fig.panels.is_empty() {
        return Err(PlotError::Empty("figure has no panels"));
    }
    let cells: Vec<Cell<'_>> = fig.panels.iter().map(Cell::Panel).collect();
    render(&fig.title, &cells, fig.columns, path, size)
}

/// Renders a grid of histograms with a common `title` to `path` (PNG or SVG,
/// chosen by the extension) at `size` pixels, `columns` to a row (0 is
/// treated as 1).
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
    let cells: Vec<Cell<'_>> = hists.iter().map(Cell::Hist).collect();
    render(title, &cells, columns, path, size)
}

fn render(
    title: &str,
    cells: &[Cell<'_>],
    columns: usize,
    path: &Path,
    size: (u32, u32),
) -> Result<(), PlotError> {
    let format = Format::from_path(path)?;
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
                draw::draw_grid(&root, title, cells, columns, Opts::BITMAP)?;
                root.present().map_err(render_err)?;
            }
            let mut file = BitMapBackend::new(path, size);
            file.blit_bitmap((0, 0), size, &buf).map_err(render_err)?;
            file.present().map_err(|e| io_err(e.to_string()))
        }
        Format::Svg => {
            let mut svg = String::new();
            {
                let root = SVGBackend::with_string(&mut svg, size).into_drawing_area();
                draw::draw_grid(&root, title, cells, columns, Opts::SVG)?;
                root.present().map_err(render_err)?;
            }
            std::fs::write(path, svg).map_err(|e| io_err(e.to_string()))
        }
    }
}
