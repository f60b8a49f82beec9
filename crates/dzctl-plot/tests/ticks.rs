//! Properties of the public tick generator and label format.

use dzctl_plot::ticks::{nice_ticks, TickFormat};
use proptest::prelude::*;

/// The mantissa of a 1-2-5 step (1, 2 or 5), or `None` for any other step.
fn mantissa(step: f64) -> Option<f64> {
    let e = step.log10().floor();
    let m = step / 10f64.powf(e);
    [1.0, 2.0, 5.0, 10.0]
        .into_iter()
        .find(|c| (m - c).abs() < 1e-9 * c)
        .map(|c| if c == 10.0 { 1.0 } else { c })
}

/// Ticks a step would give over `[lo, hi]`, counted as `nice_ticks` does.
fn count_with(lo: f64, hi: f64, step: f64) -> usize {
    let first = (lo / step - 1e-9).ceil();
    let last = (hi / step + 1e-9).floor();
    (last - first + 1.0).max(0.0) as usize
}

/// The next smaller 1-2-5 step.
fn smaller(step: f64) -> f64 {
    match mantissa(step) {
        Some(5.0) => step * 2.0 / 5.0,
        _ => step / 2.0,
    }
}

proptest! {
    #[test]
    fn ticks_are_the_densest_nice_grid_within_the_limit(
        lo in -1e6f64..1e6,
        span_exp in -8.0f64..6.0,
        max_ticks in 2usize..13,
    ) {
        let hi = lo + 10f64.powf(span_exp);
        prop_assume!(hi > lo);
        let (t, step) = nice_ticks(lo, hi, max_ticks);
        prop_assert!(mantissa(step).is_some(), "step {step} is not 1, 2 or 5 x 10^k");
        prop_assert!(t.len() <= max_ticks, "{} ticks > {max_ticks}", t.len());
        // step-relative, plus a few ulps of the values themselves (ticks are
        // computed as k * step, with k up to ~1e12 here)
        let tol = step * 1e-6 + lo.abs().max(hi.abs()) * 1e-14;
        for v in &t {
            prop_assert!(*v >= lo - tol && *v <= hi + tol, "{v} outside [{lo}, {hi}]");
            let k = v / step;
            prop_assert!((k - k.round()).abs() * step <= tol, "{v} is not a multiple of {step}");
        }
        for w in t.windows(2) {
            prop_assert!(((w[1] - w[0]) - step).abs() <= tol, "uneven spacing {w:?}");
        }
        // the next finer 1-2-5 step would exceed the limit
        let finer = smaller(step);
        prop_assert!(count_with(lo, hi, finer) > max_ticks,
            "step {finer} would give {} <= {max_ticks} ticks", count_with(lo, hi, finer));
    }

    #[test]
    fn neighbouring_labels_differ_and_read_back(
        lo in -1e7f64..1e7,
        span_exp in -7.0f64..7.0,
        max_ticks in 2usize..13,
    ) {
        let hi = lo + 10f64.powf(span_exp);
        prop_assume!(hi > lo);
        let (t, step) = nice_ticks(lo, hi, max_ticks);
        let fmt = TickFormat::choose(&t, step);
        let labels: Vec<String> = t.iter().map(|v| fmt.format(*v)).collect();
        for w in labels.windows(2) {
            prop_assert_ne!(&w[0], &w[1], "labels {:?}", labels);
        }
        for (v, l) in t.iter().zip(&labels) {
            let back: f64 = l.parse().unwrap();
            // the label is the value rounded to well below the step
            let tol = step * 1e-3 + v.abs() * 1e-14;
            prop_assert!((back - v).abs() <= tol, "{l} does not read back as {v}");
        }
    }
}

#[test]
fn degenerate_ranges_give_one_tick() {
    assert_eq!(nice_ticks(3.0, 3.0, 5), (vec![3.0], 1.0));
    assert_eq!(nice_ticks(3.0, 1.0, 5), (vec![3.0], 1.0));
    let (t, s) = nice_ticks(0.0, f64::NAN, 5);
    assert_eq!((t.len(), s), (1, 1.0));
}

#[test]
fn a_limit_below_two_counts_as_two() {
    let (t, step) = nice_ticks(0.0, 1.0, 0);
    assert_eq!((t, step), (vec![0.0, 1.0], 1.0));
}

#[test]
fn labels_share_one_format() {
    let fmt = TickFormat::choose(&[0.0, 0.5, 1.0, 1.5], 0.5);
    assert_eq!(fmt.format(1.0), "1.0");
    assert_eq!(fmt.format(1e-12), "0");
    let fmt = TickFormat::choose(&[0.0, 2e-5, 4e-5], 2e-5);
    assert_eq!(fmt.format(4e-5), "4e-5");
}
