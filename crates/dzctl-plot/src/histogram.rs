//! Histograms: [`Histogram`].

use crate::VLine;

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
