//! Lines: [`Series`] and their [`LineStyle`].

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

/// One line in a [`Panel`](crate::Panel): paired samples `x[i]`, `y[i]`.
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
    /// Index into [`PALETTE`](crate::PALETTE) (taken modulo its length);
    /// `None` uses the series' position in the panel.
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

    /// The same series with a fixed [`PALETTE`](crate::PALETTE) index.
    pub fn with_color(mut self, color: usize) -> Self {
        self.color = Some(color);
        self
    }
}
