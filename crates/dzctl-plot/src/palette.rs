//! Colours.

/// The Okabe–Ito colour-blind-safe palette as RGB, in the order used for
/// series: blue, vermillion, bluish green, orange, reddish purple, sky blue,
/// black, yellow (Okabe & Ito, "Color Universal Design", 2008).
/// [`Series::color`](crate::Series::color) indexes this array.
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

/// Colours for vertical markers (first: dark grey).
pub(crate) const MARKER_COLORS: [(u8, u8, u8); 4] =
    [(60, 60, 60), (204, 121, 167), (213, 94, 0), (0, 158, 115)];

/// Colours for shaded bands.
pub(crate) const BAND_COLORS: [(u8, u8, u8); 4] = [
    (86, 180, 233),
    (230, 159, 0),
    (0, 158, 115),
    (204, 121, 167),
];

/// A palette entry as a plotters colour.
pub(crate) fn rgb((r, g, b): (u8, u8, u8)) -> plotters::style::RGBColor {
    plotters::style::RGBColor(r, g, b)
}
