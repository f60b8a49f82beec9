//! A grid of panels: [`Figure`].

use crate::Panel;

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
