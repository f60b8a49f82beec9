//! One set of axes: [`Panel`].

use crate::{Band, Series, VLine};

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
    /// Fixed y range `(lo, hi)`; `None` fits the data (see the crate docs).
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
