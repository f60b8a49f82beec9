//! `guard::Gap`, the record of a gap of faulty samples the baselines integrate over once a valid
//! sample arrives: against a plain model of its rule (a segment per change of the input, at most
//! `MAX_SEGMENTS`, later changes merged into the last), and with a segment count out of range
//! (its fields are public), which must not panic.

use dzctl_core::guard::{Gap, MAX_SEGMENTS};
use proptest::prelude::*;

/// The rule of `Gap::push` on a growable list of `(dt, u)` segments.
fn model(pushes: &[(f64, f64)]) -> Vec<(f64, f64)> {
    let mut segs: Vec<(f64, f64)> = Vec::new();
    for &(dt, u) in pushes {
        if dt.is_nan() || dt <= 0.0 {
            continue;
        }
        let full = segs.len() == MAX_SEGMENTS;
        match segs.last_mut() {
            Some(last) if last.1 == u || full => last.0 += dt,
            _ => segs.push((dt, u)),
        }
    }
    segs
}

fn dt() -> impl Strategy<Value = f64> {
    prop_oneof![
        6 => 1e-4..1.0f64,
        1 => Just(0.0),
        1 => Just(-0.5),
        1 => Just(f64::NAN),
    ]
}

fn input() -> impl Strategy<Value = f64> {
    // Few distinct values, so that repeats (merged) and changes (split) both occur.
    prop_oneof![Just(0.0), Just(0.1), Just(0.2), Just(-0.0)]
}

proptest! {
    #[test]
    fn push_follows_the_segment_rule(pushes in prop::collection::vec((dt(), input()), 0..12)) {
        let mut gap = Gap::EMPTY;
        for &(dt, u) in &pushes {
            gap.push(dt, u);
        }
        let want = model(&pushes);
        prop_assert_eq!(gap.n, want.len());
        for (i, &(dt, u)) in want.iter().enumerate() {
            prop_assert_eq!(gap.dt[i].to_bits(), dt.to_bits(), "dt[{}]", i);
            prop_assert_eq!(gap.u[i].to_bits(), u.to_bits(), "u[{}]", i);
        }
        let total = want.iter().fold(0.0, |s, &(dt, _)| s + dt);
        prop_assert_eq!(gap.total().to_bits(), total.to_bits());
    }
}

#[test]
fn a_count_above_the_capacity_reads_as_a_full_gap() {
    let mut full = Gap::EMPTY;
    for (k, u) in [0.1, 0.2, 0.3, 0.4].into_iter().enumerate() {
        full.push(0.5 + k as f64, u);
    }
    assert_eq!(full.n, MAX_SEGMENTS);
    let mut over = full;
    over.n = MAX_SEGMENTS + 3;

    assert_eq!(over.total(), full.total());
    over.push(0.25, 0.9);
    full.push(0.25, 0.9);
    // The new interval went into the last segment, as for a full gap.
    assert_eq!(over.dt, full.dt);
    assert_eq!(over.u, full.u);
    assert_eq!(over.total(), full.total());
}
