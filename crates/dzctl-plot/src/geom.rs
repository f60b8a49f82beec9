//! Backend-independent geometry: data extents, automatic ranges, splitting at
//! non-finite values, clipping to the axes and decimation for drawing.

/// A point in data coordinates.
pub(crate) type Pt = (f64, f64);

/// A rectangle `(x_lo, x_hi, y_lo, y_hi)`.
pub(crate) type Rect = (f64, f64, f64, f64);

/// Min and max of the finite values, `None` when there are none.
pub(crate) fn extent<I: IntoIterator<Item = f64>>(values: I) -> Option<(f64, f64)> {
    values
        .into_iter()
        .filter(|v| v.is_finite())
        .fold(None, |acc, v| match acc {
            None => Some((v, v)),
            Some((lo, hi)) => Some((lo.min(v), hi.max(v))),
        })
}

/// Adds `extra` (a band, a marker) to the data extent only if that does not
/// blow the range up by more than `factor`× the data span, so that a wide
/// reference band cannot flatten small-amplitude data. With no data, or
/// constant data, `extra` is always included.
pub(crate) fn include_if_near(
    data: Option<(f64, f64)>,
    extra: (f64, f64),
    factor: f64,
) -> Option<(f64, f64)> {
    let Some(d) = data else {
        return Some(extra);
    };
    let span = d.1 - d.0;
    let merged = (d.0.min(extra.0), d.1.max(extra.1));
    if is_degenerate(d.0, d.1) || merged.1 - merged.0 <= factor * span {
        Some(merged)
    } else {
        Some(d)
    }
}

/// True when `[lo, hi]` is empty for plotting purposes: zero width, or a width
/// lost in the rounding noise of the values themselves.
pub(crate) fn is_degenerate(lo: f64, hi: f64) -> bool {
    let span = hi - lo;
    let scale = lo.abs().max(hi.abs());
    span.is_nan() || span <= 0.0 || span <= scale * 1e-12
}

/// Turns an extent into a drawable axis range: widens a degenerate (constant)
/// extent around its value and adds `margin` (a fraction of the span) on both
/// sides. Returns `None` if the range is not representable.
pub(crate) fn pad_range(lo: f64, hi: f64, margin: f64) -> Option<(f64, f64)> {
    let (lo, hi) = if is_degenerate(lo, hi) {
        let mid = 0.5 * (lo + hi);
        let d = if mid != 0.0 { mid.abs() * 0.1 } else { 1.0 };
        (mid - d, mid + d)
    } else {
        let m = (hi - lo) * margin;
        (lo - m, hi + m)
    };
    (lo.is_finite() && hi.is_finite() && hi - lo > 0.0 && (hi - lo).is_finite()).then_some((lo, hi))
}

/// Splits paired samples into runs of consecutive finite points; a NaN or
/// infinite coordinate ends a run (so the drawn line is broken there).
pub(crate) fn finite_runs(x: &[f64], y: &[f64]) -> Vec<Vec<Pt>> {
    let mut runs = Vec::new();
    let mut cur: Vec<Pt> = Vec::new();
    for (&xi, &yi) in x.iter().zip(y) {
        if xi.is_finite() && yi.is_finite() {
            cur.push((xi, yi));
        } else if !cur.is_empty() {
            runs.push(std::mem::take(&mut cur));
        }
    }
    if !cur.is_empty() {
        runs.push(cur);
    }
    runs
}

/// Liang–Barsky clipping of the segment `p`–`q` to `r`; `None` if the segment
/// misses the rectangle.
pub(crate) fn clip_segment(p: Pt, q: Pt, r: Rect) -> Option<(Pt, Pt)> {
    let (dx, dy) = (q.0 - p.0, q.1 - p.1);
    let mut t0 = 0.0_f64;
    let mut t1 = 1.0_f64;
    for (den, num) in [
        (-dx, p.0 - r.0),
        (dx, r.1 - p.0),
        (-dy, p.1 - r.2),
        (dy, r.3 - p.1),
    ] {
        if den == 0.0 {
            if num < 0.0 {
                return None;
            }
        } else {
            let t = num / den;
            if den < 0.0 {
                if t > t1 {
                    return None;
                }
                t0 = t0.max(t);
            } else {
                if t < t0 {
                    return None;
                }
                t1 = t1.min(t);
            }
        }
    }
    let at = |t: f64| {
        if t == 0.0 {
            p
        } else if t == 1.0 {
            q
        } else {
            (p.0 + t * dx, p.1 + t * dy)
        }
    };
    Some((at(t0), at(t1)))
}

fn inside(p: Pt, r: Rect) -> bool {
    p.0 >= r.0 && p.0 <= r.1 && p.1 >= r.2 && p.1 <= r.3
}

/// Clips a polyline to `r`, returning the visible pieces. A piece of a single
/// point is an isolated visible sample.
pub(crate) fn clip_polyline(run: &[Pt], r: Rect) -> Vec<Vec<Pt>> {
    if run.iter().all(|p| inside(*p, r)) {
        return vec![run.to_vec()];
    }
    let mut pieces: Vec<Vec<Pt>> = Vec::new();
    let mut cur: Vec<Pt> = Vec::new();
    if run.len() == 1 {
        return Vec::new(); // the only point is outside
    }
    for w in run.windows(2) {
        match clip_segment(w[0], w[1], r) {
            Some((a, b)) => {
                if cur.last() != Some(&a) {
                    if !cur.is_empty() {
                        pieces.push(std::mem::take(&mut cur));
                    }
                    cur.push(a);
                }
                cur.push(b);
            }
            None => {
                if !cur.is_empty() {
                    pieces.push(std::mem::take(&mut cur));
                }
            }
        }
    }
    if !cur.is_empty() {
        pieces.push(cur);
    }
    pieces
}

/// Reduces a polyline for drawing `columns` pixels wide over `[x_lo, x_hi]`.
///
/// Consecutive points falling into the same pixel column are replaced by the
/// first, the lowest, the highest and the last of them (in their original
/// order), so spikes and the envelope stay exactly visible while a 100k-point
/// series shrinks to at most ~4 points per column. Short polylines are
/// returned unchanged.
pub(crate) fn decimate(points: &[Pt], x_lo: f64, x_hi: f64, columns: usize) -> Vec<Pt> {
    let n = points.len();
    if columns == 0 || n <= 4 * columns || x_hi.is_nan() || x_lo.is_nan() || x_hi <= x_lo {
        return points.to_vec();
    }
    let scale = columns as f64 / (x_hi - x_lo);
    let col = |x: f64| ((x - x_lo) * scale).floor() as i64;
    let mut out = Vec::with_capacity(4 * columns + 4);
    let mut i = 0;
    while i < n {
        let c = col(points[i].0);
        let start = i;
        let (mut imin, mut imax) = (i, i);
        i += 1;
        while i < n && col(points[i].0) == c {
            if points[i].1 < points[imin].1 {
                imin = i;
            }
            if points[i].1 > points[imax].1 {
                imax = i;
            }
            i += 1;
        }
        let mut keep = [start, imin, imax, i - 1];
        keep.sort_unstable();
        let mut last = usize::MAX;
        for k in keep {
            if k != last {
                out.push(points[k]);
                last = k;
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decimation_keeps_global_extremes_of_spiky_series() {
        let n = 100_000;
        let x: Vec<f64> = (0..n).map(|i| i as f64 * 1e-3).collect();
        let mut y: Vec<f64> = x.iter().map(|t| (7.0 * t).sin() * 0.01).collect();
        y[54_321] = 50.0;
        y[7_777] = -30.0;
        y[99_998] = 12.0;
        let pts: Vec<Pt> = x.iter().copied().zip(y.iter().copied()).collect();
        let d = decimate(&pts, x[0], x[n - 1], 800);
        assert!(d.len() <= 4 * 801, "not decimated: {}", d.len());
        assert!(d.len() >= 800);
        let max = d.iter().map(|p| p.1).fold(f64::MIN, f64::max);
        let min = d.iter().map(|p| p.1).fold(f64::MAX, f64::min);
        assert_eq!(max, 50.0);
        assert_eq!(min, -30.0);
        assert!(d.contains(&(x[54_321], 50.0)));
        assert!(d.contains(&(x[99_998], 12.0)));
        assert_eq!(d.first(), pts.first());
        assert_eq!(d.last(), pts.last());
        // order along x is preserved
        assert!(d.windows(2).all(|w| w[0].0 <= w[1].0));
    }

    #[test]
    fn short_series_are_not_decimated() {
        let pts: Vec<Pt> = (0..100).map(|i| (i as f64, (i % 7) as f64)).collect();
        assert_eq!(decimate(&pts, 0.0, 99.0, 800), pts);
    }

    #[test]
    fn runs_break_at_non_finite_values() {
        let x = [0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0];
        let y = [0.0, 1.0, f64::NAN, 3.0, f64::INFINITY, 5.0, 6.0];
        let r = finite_runs(&x, &y);
        assert_eq!(
            r,
            vec![
                vec![(0.0, 0.0), (1.0, 1.0)],
                vec![(3.0, 3.0)],
                vec![(5.0, 5.0), (6.0, 6.0)]
            ]
        );
    }

    #[test]
    fn clipping_breaks_lines_leaving_the_box() {
        let run = [(0.0, 0.0), (1.0, 2.0), (2.0, 0.0), (3.0, 0.5)];
        let pieces = clip_polyline(&run, (0.0, 3.0, -1.0, 1.0));
        assert_eq!(pieces.len(), 2, "{pieces:?}");
        assert_eq!(pieces[0], vec![(0.0, 0.0), (0.5, 1.0)]);
        assert_eq!(pieces[1], vec![(1.5, 1.0), (2.0, 0.0), (3.0, 0.5)]);
        assert!(clip_segment((-1.0, 5.0), (4.0, 5.0), (0.0, 3.0, -1.0, 1.0)).is_none());
    }

    #[test]
    fn ranges_handle_constant_data_and_bands() {
        assert_eq!(pad_range(0.0, 0.0, 0.05), Some((-1.0, 1.0)));
        let (lo, hi) = pad_range(5.0, 5.0, 0.05).unwrap();
        assert!(lo < 5.0 && hi > 5.0);
        // small band around bigger data: included (no change here anyway)
        assert_eq!(
            include_if_near(Some((-0.01, 0.01)), (-0.001, 0.001), 10.0),
            Some((-0.01, 0.01))
        );
        // huge band around tiny data: ignored so the data are not flattened
        assert_eq!(
            include_if_near(Some((-0.01, 0.01)), (-1.0, 1.0), 10.0),
            Some((-0.01, 0.01))
        );
        // moderately larger band: included
        assert_eq!(
            include_if_near(Some((-0.01, 0.01)), (-0.05, 0.05), 10.0),
            Some((-0.05, 0.05))
        );
        assert_eq!(include_if_near(None, (-1.0, 1.0), 10.0), Some((-1.0, 1.0)));
        assert_eq!(
            extent([f64::NAN, 2.0, f64::NEG_INFINITY, -1.0]),
            Some((-1.0, 2.0))
        );
        assert_eq!(extent([f64::NAN]), None);
    }
}
