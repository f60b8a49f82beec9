//! Tick placement ([`nice_ticks`]) and tick-label formatting
//! ([`TickFormat`]).
//!
//! plotters' own `f64` axis picks its tick positions internally and formats
//! each value independently, which gives labels like `0.30000000000000004`
//! or a mix of precisions on one axis. Here the ticks are steps of 1, 2 or
//! 5 × 10^k, every label on an axis shares one format, and the renderer
//! chooses the number of ticks from the space available (the densest set
//! whose labels do not collide). A crate-internal axis type hands exactly
//! these ticks to plotters' mesh drawing.

use std::ops::Range;

use plotters::coord::ranged1d::{
    KeyPointHint, KeyPointWeight, NoDefaultFormatting, Ranged, ValueFormatter,
};

/// A shared format for all tick labels of one axis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TickFormat {
    /// Scientific notation (`2e-4`) instead of fixed decimals (`0.0002`).
    scientific: bool,
    /// Digits after the decimal point (of the mantissa when scientific).
    decimals: usize,
    /// Values smaller than this in magnitude are printed as `0`.
    zero_tol: f64,
}

impl TickFormat {
    /// Chooses a format for `ticks` spaced `step` apart.
    ///
    /// Fixed decimals are used for magnitudes in `[1e-3, 1e5)`, scientific
    /// notation outside; the precision is just enough to tell neighbouring
    /// ticks apart.
    pub fn choose(ticks: &[f64], step: f64) -> Self {
        let step = if step.is_finite() && step > 0.0 {
            step
        } else {
            1.0
        };
        let zero_tol = step * 1e-6;
        let max_abs = ticks
            .iter()
            .map(|t| t.abs())
            .filter(|t| *t > zero_tol)
            .fold(0.0_f64, f64::max);
        let step_exp = floor_log10(step);
        if max_abs == 0.0 {
            return Self {
                scientific: false,
                decimals: (-step_exp).max(0) as usize,
                zero_tol,
            };
        }
        let max_exp = floor_log10(max_abs);
        if !(-3..5).contains(&max_exp) {
            Self {
                scientific: true,
                decimals: (max_exp - step_exp).max(0) as usize,
                zero_tol,
            }
        } else {
            Self {
                scientific: false,
                decimals: (-step_exp).max(0) as usize,
                zero_tol,
            }
        }
    }

    /// Formats one tick value.
    pub fn format(&self, v: f64) -> String {
        if !v.is_finite() {
            return format!("{v}");
        }
        if v.abs() <= self.zero_tol {
            return "0".to_string();
        }
        if self.scientific {
            format!("{:.*e}", self.decimals, v)
        } else {
            format!("{:.*}", self.decimals, v)
        }
    }
}

/// `floor(log10(x))` robust against the representation error of exact
/// powers of ten (`log10(1e-3)` may come out as `-2.9999999999999996`).
fn floor_log10(x: f64) -> i32 {
    (x.log10() + 1e-9).floor() as i32
}

/// Tick positions in `[lo, hi]` with the smallest "nice" step (1, 2 or 5 ×
/// 10^k) that yields at most `max_ticks` of them (`max_ticks` below 2 counts
/// as 2). Returns the ticks, ascending multiples of the step, and the step.
/// An empty or non-finite range gives the single tick `lo` and step 1.
pub fn nice_ticks(lo: f64, hi: f64, max_ticks: usize) -> (Vec<f64>, f64) {
    let span = hi - lo;
    if !(span.is_finite() && span > 0.0) {
        return (vec![lo], 1.0);
    }
    let max_ticks = max_ticks.max(2);
    let mut exp = floor_log10(span) - 3;
    loop {
        let base = 10f64.powi(exp);
        for m in [1.0, 2.0, 5.0] {
            let step = m * base;
            let first = (lo / step - 1e-9).ceil();
            let last = (hi / step + 1e-9).floor();
            let count = (last - first + 1.0).max(0.0) as usize;
            if count <= max_ticks {
                let ticks = (0..count)
                    .map(|k| {
                        let v = (first + k as f64) * step;
                        // Avoid -0 and tiny representation noise around zero.
                        if v.abs() < step * 1e-9 {
                            0.0
                        } else {
                            v
                        }
                    })
                    .collect();
                return (ticks, step);
            }
        }
        exp += 1;
    }
}

/// A linear `f64` axis whose key points (ticks) and labels are fixed in
/// advance; used as the coordinate spec of every chart.
#[derive(Debug, Clone)]
pub(crate) struct Axis {
    lo: f64,
    hi: f64,
    ticks: Vec<f64>,
    format: TickFormat,
}

impl Axis {
    /// A new axis over `[lo, hi]` with the given ticks.
    pub(crate) fn new(lo: f64, hi: f64, ticks: Vec<f64>, step: f64) -> Self {
        let format = TickFormat::choose(&ticks, step);
        Self {
            lo,
            hi,
            ticks,
            format,
        }
    }

    /// The formatted labels of all ticks, in order.
    pub(crate) fn labels(&self) -> Vec<String> {
        self.ticks.iter().map(|t| self.format.format(*t)).collect()
    }

    /// The ticks.
    pub(crate) fn ticks(&self) -> &[f64] {
        &self.ticks
    }
}

impl Ranged for Axis {
    type FormatOption = NoDefaultFormatting;
    type ValueType = f64;

    fn map(&self, v: &f64, limit: (i32, i32)) -> i32 {
        let frac = (v - self.lo) / (self.hi - self.lo);
        let len = f64::from(limit.1 - limit.0);
        let p = f64::from(limit.0) + len * frac;
        // Saturate well outside any canvas rather than overflowing; callers
        // clip geometry to the axis range before drawing anyway.
        p.round().clamp(-1.0e6, 1.0e6) as i32
    }

    fn key_points<H: KeyPointHint>(&self, hint: H) -> Vec<f64> {
        // Only "bold" grid lines (with labels) exist; the light-line pass of
        // plotters' mesh gets nothing.
        match hint.weight() {
            KeyPointWeight::Bold => self.ticks.clone(),
            KeyPointWeight::Any => Vec::new(),
        }
    }

    fn range(&self) -> Range<f64> {
        self.lo..self.hi
    }
}

impl ValueFormatter<f64> for Axis {
    fn format_ext(&self, value: &f64) -> String {
        self.format.format(*value)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn labels(lo: f64, hi: f64, n: usize) -> Vec<String> {
        let (t, s) = nice_ticks(lo, hi, n);
        Axis::new(lo, hi, t, s).labels()
    }

    #[test]
    fn small_decimal_ticks_are_compact() {
        assert_eq!(
            labels(-0.001, 0.001, 5),
            vec!["-0.0010", "-0.0005", "0", "0.0005", "0.0010"]
        );
        assert_eq!(
            labels(0.0, 0.01, 6),
            vec!["0", "0.002", "0.004", "0.006", "0.008", "0.010"]
        );
    }

    #[test]
    fn tiny_and_huge_use_scientific() {
        assert_eq!(
            labels(0.0, 4e-4, 5),
            vec!["0", "1e-4", "2e-4", "3e-4", "4e-4"]
        );
        assert_eq!(labels(0.0, 2e6, 3), vec!["0", "1e6", "2e6"]);
    }

    #[test]
    fn ticks_respect_the_limit_and_range() {
        for &(lo, hi) in &[(0.0, 1.0), (-3.7, 12.1), (1e-9, 3e-9), (99.0, 101.0)] {
            for n in 2..12 {
                let (t, _) = nice_ticks(lo, hi, n);
                assert!(t.len() <= n, "{lo}..{hi} n={n}: {t:?}");
                assert!(t.iter().all(|v| *v >= lo - 1e-12 && *v <= hi + 1e-12));
            }
            let (t, _) = nice_ticks(lo, hi, 6);
            assert!(t.len() >= 2, "{lo}..{hi}: {t:?}");
        }
    }

    #[test]
    fn no_float_noise_in_labels() {
        let l = labels(0.0, 0.9, 10);
        assert!(l.contains(&"0.3".to_string()), "{l:?}");
        assert!(l.iter().all(|s| s.len() <= 3), "{l:?}");
    }
}
