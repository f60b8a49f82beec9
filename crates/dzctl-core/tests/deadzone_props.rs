//! Properties of the dead zones f_v1 (28), f_e1 (61), f_e2 (82), of d_e2 (88)–(89), of the
//! saturations sat_x1 (46), sat_e1 (69) with dsat_e1 (70), and of the input saturation (2), over
//! random widths ε > 0 and arguments.

use dzctl_core::deadzone::{d_e2, dsat_e1, f_e1, f_e2, f_v1, sat_e1, sat_x1, saturate_input};
use proptest::prelude::*;

type DeadZone = fn(f64, f64) -> f64;

/// The three dead zones, with the equation each one is.
const ZONES: [(&str, DeadZone); 3] = [
    ("f_v1 (28)", f_v1),
    ("f_e1 (61)", f_e1),
    ("f_e2 (82)", f_e2),
];

/// Widths spanning the practical range (ε = 0.001 and 0.003 in Table 1) and beyond.
fn eps_strategy() -> impl Strategy<Value = f64> {
    (-8.0f64..2.0).prop_map(|k| 10f64.powf(k))
}

/// A distance beyond the band edge, relative to ε: from 1e-6 ε to 1e4 ε.
fn beyond_strategy() -> impl Strategy<Value = f64> {
    (-6.0f64..4.0).prop_map(|k| 10f64.powf(k))
}

/// Quadratic dead-zone Lyapunov form V = ½ f² (eqs. 27, 60, 81).
fn v(f: f64) -> f64 {
    0.5 * f * f
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    /// Inside the closed band [−ε, ε] every dead zone is 0 (19b/64c/92c) and so is V (29b, 62a, 83a);
    /// the saturations are the linear / quadratic interpolations and |sat| ≤ 1.
    #[test]
    fn zero_inside_band(eps in eps_strategy(), s in -1.0f64..=1.0) {
        let x = s * eps;
        for (name, f) in ZONES {
            prop_assert_eq!(f(x, eps), 0.0, "{} at x = {}, eps = {}", name, x, eps);
            prop_assert_eq!(v(f(x, eps)), 0.0);
        }
        // the band edges themselves
        for x in [eps, -eps] {
            for (name, f) in ZONES {
                prop_assert_eq!(f(x, eps), 0.0, "{} at the edge x = {}", name, x);
            }
        }
    }

    /// Outside the band: sgn f = sgn x ≠ 0 (64a, 92a), |f| < |x| (64b, 92b), V > 0 (29a, 62b, 83b),
    /// and f = x ∓ ε.
    #[test]
    fn sign_and_shrink_outside(eps in eps_strategy(), k in beyond_strategy(), neg in any::<bool>()) {
        let mag = eps * (1.0 + k);
        let x = if neg { -mag } else { mag };
        for (name, f) in ZONES {
            let y = f(x, eps);
            prop_assert!(y != 0.0, "{}({}) = 0 outside the band", name, x);
            prop_assert_eq!(y.signum(), x.signum(), "{}: sign", name);
            prop_assert!(y.abs() < x.abs(), "{}: |f| = {} not < |x| = {}", name, y.abs(), x.abs());
            prop_assert!(v(y) > 0.0, "{}: V not positive outside", name);
            let expect = if neg { x + eps } else { x - eps };
            prop_assert!((y - expect).abs() <= 4.0 * f64::EPSILON * x.abs());
        }
    }

    /// Continuity at ±ε (29c, 62c, 83c): values just outside are within a small multiple of the
    /// distance to the edge, values just inside are 0.
    #[test]
    fn continuous_at_edges(eps in eps_strategy(), k in -12.0f64..-6.0) {
        let tiny = 10f64.powf(k);
        for (name, f) in ZONES {
            for sgn in [1.0, -1.0] {
                let out = f(sgn * eps * (1.0 + tiny), eps);
                let inn = f(sgn * eps * (1.0 - tiny), eps);
                prop_assert!(out.abs() <= 2.0 * tiny * eps, "{}: jump {} at the edge", name, out);
                prop_assert_eq!(inn, 0.0);
                // V = ½f² is continuous as well
                prop_assert!(v(out) <= 2.0 * (tiny * eps).powi(2));
            }
        }
    }

    /// e·f_e ≥ f_e² for every e (the step after eqs. 64 and 92), and e·f ≥ 0.
    #[test]
    fn e_times_f_dominates_f_squared(eps in eps_strategy(), s in -1.0e4f64..1.0e4) {
        let e = s * eps;
        for (name, f) in ZONES {
            let y = f(e, eps);
            prop_assert!(e * y >= y * y, "{}: e f = {} < f² = {}", name, e * y, y * y);
            prop_assert!(e * y >= 0.0);
        }
    }

    /// |f_v1| = f_v1 · sat_x1 (45) and |f_e1| = f_e1 · sat_e1 (68), everywhere.
    #[test]
    fn abs_via_saturation(eps in eps_strategy(), s in -50.0f64..50.0) {
        let x = s * eps;
        let fv = f_v1(x, eps);
        prop_assert_eq!(fv.abs(), fv * sat_x1(x, eps));
        let fe = f_e1(x, eps);
        prop_assert_eq!(fe.abs(), fe * sat_e1(x, eps));
        // sat_x1 is x/ε inside, ±1 outside (46)
        let sx = sat_x1(x, eps);
        prop_assert!(sx.abs() <= 1.0);
        if s.abs() < 1.0 {
            prop_assert!((sx - s).abs() <= 4.0 * f64::EPSILON);
        } else {
            prop_assert_eq!(sx, s.signum());
        }
    }

    /// |d_e2| ≤ ε (89), where d_e2 = f_e2 − e2 (88): −e2 inside, ∓ε outside. The tolerance is
    /// the rounding of `e2 ∓ ε` for large |e2|.
    #[test]
    fn d_e2_bounded(eps in eps_strategy(), s in -1.0e6f64..1.0e6) {
        let e2 = s * eps;
        let d = d_e2(e2, eps);
        prop_assert!(d.abs() <= eps + 2.0 * f64::EPSILON * e2.abs(), "|d_e2| = {} > eps = {}", d.abs(), eps);
        prop_assert!((f_e2(e2, eps) - (e2 + d)).abs() <= 2.0 * f64::EPSILON * e2.abs());
        if s.abs() <= 1.0 {
            prop_assert_eq!(d, -e2);
        }
    }

    /// sat_e1 (69) is odd, bounded by 1, and monotone (to rounding).
    #[test]
    fn sat_e1_odd_bounded_monotone(eps in eps_strategy(), a in -3.0f64..3.0, b in -3.0f64..3.0) {
        let (ea, eb) = (a * eps, b * eps);
        prop_assert_eq!(sat_e1(-ea, eps), -sat_e1(ea, eps));
        prop_assert!(sat_e1(ea, eps).abs() <= 1.0);
        let (lo, hi) = if ea <= eb { (ea, eb) } else { (eb, ea) };
        prop_assert!(sat_e1(lo, eps) <= sat_e1(hi, eps) + 4.0 * f64::EPSILON,
            "not monotone: sat({}) = {} > sat({}) = {}", lo, sat_e1(lo, eps), hi, sat_e1(hi, eps));
        // ±1 outside the open band
        if a.abs() >= 1.0 {
            prop_assert_eq!(sat_e1(ea, eps), a.signum());
        }
    }

    /// dsat_e1 (70) is the derivative of sat_e1 (69): it matches a central finite difference away
    /// from the points where the second derivative jumps (0, ±ε).
    #[test]
    fn dsat_e1_matches_finite_difference(eps in eps_strategy(), s in -1.5f64..1.5) {
        let h = 1e-6 * eps;
        let e = s * eps;
        prop_assume!((e.abs() - eps).abs() > 2.0 * h && e.abs() > 2.0 * h);
        let fd = (sat_e1(e + h, eps) - sat_e1(e - h, eps)) / (2.0 * h);
        let an = dsat_e1(e, eps);
        // sat_e1 is piecewise quadratic, so the central difference is exact up to rounding
        // (≈ 1e-16 / 1e-6 relative to the scale 2/ε).
        prop_assert!((fd - an).abs() <= 1e-7 * (2.0 / eps), "fd = {}, dsat = {} at e1 = {}", fd, an, e);
        if s.abs() > 1.0 {
            prop_assert_eq!(an, 0.0);
        }
    }

    /// dsat_e1 is continuous at ±ε (→ 0) and at 0 (→ 2/ε), so sat_e1 is C¹ (Remark 10).
    #[test]
    fn dsat_e1_continuous(eps in eps_strategy(), k in -12.0f64..-6.0) {
        let tiny = 10f64.powf(k);
        for sgn in [1.0, -1.0] {
            let inside = dsat_e1(sgn * eps * (1.0 - tiny), eps);
            prop_assert!(inside >= 0.0 && inside <= 2.0 * tiny * (2.0 / eps));
            prop_assert_eq!(dsat_e1(sgn * eps * (1.0 + tiny), eps), 0.0);
            prop_assert_eq!(dsat_e1(sgn * eps, eps), 0.0);
            let near0 = dsat_e1(sgn * eps * tiny, eps);
            prop_assert!((near0 - 2.0 / eps).abs() <= 2.0 * tiny * (2.0 / eps));
        }
        prop_assert!((dsat_e1(0.0, eps) - 2.0 / eps).abs() <= 4.0 * f64::EPSILON / eps);
        // sat_e1 itself is continuous at ±ε and at 0
        prop_assert!((sat_e1(eps * (1.0 - tiny), eps) - 1.0).abs() <= 2.0 * tiny);
        prop_assert!(sat_e1(eps * tiny, eps).abs() <= 3.0 * tiny);
    }

    /// The input saturation (2) always lands in [u_min, u_max] and is the identity inside.
    #[test]
    fn saturate_input_in_limits(
        lo in -10.0f64..10.0,
        width in 1e-9f64..10.0,
        u in prop_oneof![
            -1.0e3f64..1.0e3,
            Just(f64::NAN),
            Just(f64::INFINITY),
            Just(f64::NEG_INFINITY),
            Just(f64::MAX),
            Just(-f64::MAX),
            any::<f64>(),
        ],
    ) {
        let hi = lo + width;
        prop_assume!(lo < hi);
        let y = saturate_input(u, lo, hi);
        prop_assert!(y.is_finite());
        prop_assert!(y >= lo && y <= hi, "sat({}) = {} outside [{}, {}]", u, y, lo, hi);
        if u >= lo && u <= hi {
            prop_assert_eq!(y, u);
        } else if u > hi {
            prop_assert_eq!(y, hi);
        } else {
            prop_assert_eq!(y, lo);
        }
    }
}

#[test]
fn saturate_input_special_values() {
    assert_eq!(saturate_input(f64::INFINITY, 0.0, 0.2), 0.2);
    assert_eq!(saturate_input(f64::NEG_INFINITY, 0.0, 0.2), 0.0);
    let n = saturate_input(f64::NAN, 0.0, 0.2);
    assert!((0.0..=0.2).contains(&n));
}
