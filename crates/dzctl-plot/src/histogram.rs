//! Histograms: [`Histogram`].

use crate::geom;
use crate::{PlotError, VLine};

/// Upper bound on [`Histogram::bins`]; larger requests are clamped to it.
pub const MAX_BINS: usize = 4096;

/// A histogram of `values`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Histogram {
    /// Title above the axes.
    pub title: String,
    /// x-axis label, drawn exactly as given (the y axis is "count").
    pub x_label: String,
    /// Samples; non-finite ones are left out (and counted in the legend).
    pub values: Vec<f64>,
    /// Number of equal-width bins over the finite data range (at most
    /// [`MAX_BINS`]); 0 chooses `√n` bins clamped to 5..=60. Constant data
    /// always get one bar centred on the value.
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

/// The bins of a histogram of `n` finite values with extent `[lo, hi]` and `requested` bins
/// (0: `√n` clamped to 5..=60, at most [`MAX_BINS`]): `(first edge, last edge, number)`.
/// Constant data get one bar centred on the value, a tenth of the padded view wide on each
/// side. `None` when the range cannot be drawn.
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
                .ok_or_else(|| crate::content::unrepresentable(&self.title))?;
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
