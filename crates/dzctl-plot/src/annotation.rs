//! Decorations of a panel's data: shaded [`Band`]s and vertical [`VLine`]
//! markers.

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

/// A vertical dashed marker at `x`, e.g. the moment a loop is closed, or a
/// mean or bound on a [`Histogram`](crate::Histogram).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct VLine {
    /// Position on the x axis.
    pub x: f64,
    /// Legend text; empty leaves the marker out of the legend.
    pub label: String,
}
