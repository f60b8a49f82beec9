//! The reference model `y_d = (a_m/(p+a_m))² r` of Theorem 2, realised as two cascaded filters.

mod common;

use common::rk4;
use dzctl_core::ReferenceModel;
use proptest::prelude::*;

/// Integrates `dz1/dt = a(r − z1)`, `dy_d/dt = a(z1 − y_d)` with RK4, `n` steps over `t`.
fn rk4_filters(m: ReferenceModel, a: f64, r: f64, t: f64, n: usize) -> ReferenceModel {
    let h = t / n as f64;
    let mut y = [m.z1, m.y_d];
    for i in 0..n {
        y = rk4(
            |_, y: &[f64; 2]| [a * (r - y[0]), a * (y[0] - y[1])],
            i as f64 * h,
            &y,
            h,
        );
    }
    ReferenceModel {
        z1: y[0],
        y_d: y[1],
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// advance_exact agrees with a fine RK4 integration of the two filters, for any pole, command,
    /// initial state and step (including steps many time constants long).
    #[test]
    fn advance_exact_matches_rk4(
        a in 0.1f64..20.0,
        r in -1.0f64..1.0,
        z1 in -1.0f64..1.0,
        yd in -1.0f64..1.0,
        t in 0.0f64..3.0,
    ) {
        let m0 = ReferenceModel { z1, y_d: yd };
        let mut ex = m0;
        ex.advance_exact(a, r, t);
        // RK4 with a·h ≤ 0.002: global error ≲ 1e-11 relative.
        let n = ((a * t / 0.002).ceil() as usize).max(1);
        let num = rk4_filters(m0, a, r, t, n);
        let scale = 1.0 + r.abs() + z1.abs() + yd.abs();
        prop_assert!((ex.z1 - num.z1).abs() <= 1e-9 * scale, "z1: {} vs {}", ex.z1, num.z1);
        prop_assert!((ex.y_d - num.y_d).abs() <= 1e-9 * scale, "y_d: {} vs {}", ex.y_d, num.y_d);
    }

    /// yd_dot is the time derivative of y_d along the exact solution (central difference).
    #[test]
    fn yd_dot_is_derivative(
        a in 0.1f64..20.0,
        r in -1.0f64..1.0,
        z1 in -1.0f64..1.0,
        yd in -1.0f64..1.0,
        t in 0.0f64..2.0,
    ) {
        let mut m = ReferenceModel { z1, y_d: yd };
        m.advance_exact(a, r, t);
        let h = 1e-5 / a;
        let (mut plus, mut minus) = (m, m);
        plus.advance_exact(a, r, h);
        // advancing by a negative step runs the exact solution backwards
        minus.advance_exact(a, r, -h);
        let fd = (plus.y_d - minus.y_d) / (2.0 * h);
        let an = m.yd_dot(a);
        // truncation h²/6·|y'''| ≲ 1e-10 a·scale, rounding ≲ 1e-16/h·scale ≈ 1e-11 a·scale
        let scale = a * (1.0 + r.abs() + z1.abs() + yd.abs());
        prop_assert!((fd - an).abs() <= 1e-8 * scale, "fd = {}, yd_dot = {}", fd, an);
        // and derivative() carries the same value, with dz1/dt = a (r − z1)
        let (dz1, dyd) = m.derivative(a, r);
        prop_assert_eq!(dyd, an);
        let fdz = (plus.z1 - minus.z1) / (2.0 * h);
        prop_assert!((fdz - dz1).abs() <= 1e-8 * scale);
    }
}

/// The step response from rest at 0 is `r (1 − (1 + a t) e^{−a t})` (double pole at −a_m).
#[test]
fn step_response_closed_form() {
    let (a, r) = (2.0, 0.01);
    for &t in &[0.1, 0.5, 1.0, 3.0] {
        let mut m = ReferenceModel::at_rest(0.0);
        m.advance_exact(a, r, t);
        let expect = r * (1.0 - (1.0 + a * t) * (-a * t).exp());
        assert!(
            (m.y_d - expect).abs() < 1e-15,
            "t = {t}: {} vs {expect}",
            m.y_d
        );
        // advancing in two halves gives the same result
        let mut m2 = ReferenceModel::at_rest(0.0);
        m2.advance_exact(a, r, 0.5 * t);
        m2.advance_exact(a, r, 0.5 * t);
        assert!((m2.y_d - m.y_d).abs() < 1e-15 && (m2.z1 - m.z1).abs() < 1e-15);
    }
    let m = ReferenceModel::at_rest(0.3);
    assert_eq!(m.yd_dot(a), 0.0);
}
