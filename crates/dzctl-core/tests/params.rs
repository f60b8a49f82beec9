//! Parameter and initial-state validation, and the report of the theorems' sufficient
//! conditions (eqs. 90, 96, and the division by −f_1a in eq. 67).

mod common;

use common::{case2, zero_init};
use dzctl_core::{
    condition_report, Controller, InitialState, Mode, Options, ParamError, ParamErrorKind, Params,
    Verdict,
};

type SetParam = fn(&mut Params, f64);

/// The fields that must be finite and strictly positive, with a setter each.
const POSITIVE: [(&str, SetParam); 11] = [
    ("eps", |p, v| p.eps = v),
    ("k_o", |p, v| p.k_o = v),
    ("a_2", |p, v| p.a_2 = v),
    ("gamma_a", |p, v| p.gamma_a = v),
    ("gamma_b", |p, v| p.gamma_b = v),
    ("k_c1", |p, v| p.k_c1 = v),
    ("k_c2", |p, v| p.k_c2 = v),
    ("tau_t1", |p, v| p.tau_t1 = v),
    ("k_f", |p, v| p.k_f = v),
    ("a_m", |p, v| p.a_m = v),
    ("f1a_floor", |p, v| p.f1a_floor = v),
];

/// Same value, NaN-aware.
fn same(a: f64, b: f64) -> bool {
    a == b || (a.is_nan() && b.is_nan())
}

fn expect_err(r: Result<(), ParamError>, field: &str, value: f64, kind: Option<ParamErrorKind>) {
    let e = r.expect_err(&format!("{field} = {value} accepted"));
    assert_eq!(e.field, field, "wrong field for {field} = {value}: {e:?}");
    assert!(
        same(e.value, value),
        "{field}: value {} instead of {value}",
        e.value
    );
    if let Some(k) = kind {
        assert_eq!(e.kind, k, "{field} = {value}");
    }
    let text = e.to_string();
    assert!(
        text.contains(field),
        "message {text:?} does not name {field}"
    );
}

#[test]
fn table1_case2_is_valid() {
    assert!(case2().validate().is_ok());
    assert!(zero_init().validate().is_ok());
}

#[test]
fn each_positive_field_rejects_nan_inf_zero_negative() {
    for (field, set) in POSITIVE {
        for (v, kind) in [
            (f64::NAN, ParamErrorKind::NotFinite),
            (f64::INFINITY, ParamErrorKind::NotFinite),
            (f64::NEG_INFINITY, ParamErrorKind::NotFinite),
            (0.0, ParamErrorKind::NotPositive),
            (-0.0, ParamErrorKind::NotPositive),
            (-1e-3, ParamErrorKind::NotPositive),
        ] {
            let mut p = case2();
            set(&mut p, v);
            expect_err(p.validate(), field, v, Some(kind));
            // and the constructor reports the same
            let r = Controller::new(p, zero_init(), Mode::Auto, Options::default()).map(|_| ());
            expect_err(r, field, v, Some(kind));
        }
    }
}

#[test]
fn b_m_and_input_limits() {
    let mut p = case2();
    p.b_m = 0.0;
    expect_err(p.validate(), "b_m", 0.0, Some(ParamErrorKind::Zero));
    p.b_m = f64::NAN;
    expect_err(
        p.validate(),
        "b_m",
        f64::NAN,
        Some(ParamErrorKind::NotFinite),
    );
    // a negative control gain is allowed (non-zero is all the law needs)
    p.b_m = -10.0;
    assert!(p.validate().is_ok());

    for (lo, hi) in [(0.2, 0.2), (0.3, 0.2)] {
        let p = Params {
            u_min: lo,
            u_max: hi,
            ..case2()
        };
        expect_err(
            p.validate(),
            "u_min",
            lo,
            Some(ParamErrorKind::NotBelowUpperLimit { u_max: hi }),
        );
    }
    let p = Params {
        u_max: f64::INFINITY,
        ..case2()
    };
    expect_err(
        p.validate(),
        "u_max",
        f64::INFINITY,
        Some(ParamErrorKind::NotFinite),
    );
    let p = Params {
        u_min: f64::NAN,
        ..case2()
    };
    expect_err(
        p.validate(),
        "u_min",
        f64::NAN,
        Some(ParamErrorKind::NotFinite),
    );
}

#[test]
fn initial_states() {
    type SetInit = fn(&mut InitialState, f64);
    let fields: [(&str, SetInit); 7] = [
        ("x1_hat", |s, v| s.x1_hat = v),
        ("x2_hat", |s, v| s.x2_hat = v),
        ("theta_hat[0]", |s, v| s.theta_hat[0] = v),
        ("theta_hat[1]", |s, v| s.theta_hat[1] = v),
        ("t1f", |s, v| s.t1f = v),
        ("z1", |s, v| s.z1 = v),
        ("y_d", |s, v| s.y_d = v),
    ];
    for (field, set) in fields {
        for v in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            let mut s = zero_init();
            set(&mut s, v);
            expect_err(s.validate(), field, v, Some(ParamErrorKind::NotFinite));
            let r = Controller::new(case2(), s, Mode::Auto, Options::default()).map(|_| ());
            expect_err(r, field, v, Some(ParamErrorKind::NotFinite));
        }
    }
    // T_1f(t0) ≥ 0 (Remark 5)
    let s = InitialState {
        t1f: -1e-3,
        ..zero_init()
    };
    expect_err(s.validate(), "t1f", -1e-3, Some(ParamErrorKind::Negative));
    assert!(InitialState {
        t1f: 0.0,
        ..zero_init()
    }
    .validate()
    .is_ok());
}

#[test]
fn manual_input_and_fallback_and_set_mode() {
    let p = case2();
    for u in [0.5, -0.01, f64::NAN, f64::INFINITY] {
        let r = Controller::new(p, zero_init(), Mode::Manual { u }, Options::default()).map(|_| ());
        let kind = if u.is_finite() {
            ParamErrorKind::OutsideLimits {
                u_min: 0.0,
                u_max: 0.2,
            }
        } else {
            ParamErrorKind::NotFinite
        };
        expect_err(r, "manual_u", u, Some(kind));
    }
    let bad_fallback = Options {
        fault_fallback_u: Some(0.3),
        ..Options::default()
    };
    let r = Controller::new(p, zero_init(), Mode::Auto, bad_fallback).map(|_| ());
    expect_err(r, "fault_fallback_u", 0.3, None);

    let mut c =
        Controller::new(p, zero_init(), Mode::Manual { u: 0.1 }, Options::default()).unwrap();
    expect_err(c.set_mode(Mode::Manual { u: 0.25 }), "manual_u", 0.25, None);
    expect_err(
        c.set_mode(Mode::Manual { u: f64::NAN }),
        "manual_u",
        f64::NAN,
        None,
    );
    assert_eq!(
        c.mode(),
        Mode::Manual { u: 0.1 },
        "mode changed by a rejected set_mode"
    );
    assert!(c.set_mode(Mode::Manual { u: 0.2 }).is_ok());
    assert!(c.set_mode(Mode::Auto).is_ok());
    assert_eq!(c.mode(), Mode::Auto);
}

fn table1(eps: f64, k_o: f64, k_c1: f64, k_c2: f64, k_f: f64) -> Params {
    Params {
        eps,
        k_o,
        k_c1,
        k_c2,
        k_f,
        ..case2()
    }
}

#[test]
fn condition_report_table1() {
    // Case 1: ε = 0.001, k_c1 = 0.0009, k_c2 = 1.0, k_f = 0.001
    let c1 = condition_report(&table1(0.001, 0.12, 0.0009, 1.0, 0.001), None, None);
    assert_eq!(c1.kc_product.id, "kc1_kc2");
    assert_eq!(c1.kc_product.verdict, Verdict::Fails);
    assert!((c1.kc_product.value - 0.0009).abs() < 1e-15);
    assert_eq!(c1.kc_product.bound, 0.25);
    assert_eq!(c1.kf_above_eps.id, "kf_gt_eps");
    assert_eq!(
        c1.kf_above_eps.verdict,
        Verdict::Fails,
        "k_f = eps must fail k_f > eps"
    );
    assert!(!c1.all_hold());

    // Case 2: ε = 0.003, k_c1 = 0.00005, k_c2 = 0.4, k_f = 0.0031
    let c2 = condition_report(&table1(0.003, 0.2, 0.00005, 0.4, 0.0031), None, None);
    assert_eq!(c2.kc_product.verdict, Verdict::Fails);
    assert!((c2.kc_product.value - 0.00002).abs() < 1e-15);
    assert_eq!(c2.kf_above_eps.verdict, Verdict::Holds);
    assert_eq!(c2.kf_above_eps.value, 0.0031);
    assert_eq!(c2.kf_above_eps.bound, 0.003);
    // the f_1a condition needs the range of f_1a
    assert_eq!(c2.f1a_sign.verdict, Verdict::Unknown);
    assert!(!c2.all_hold());
}

#[test]
fn condition_report_passing_set_and_f1a_range() {
    // k_c1 k_c2 = 0.3 > 1/4
    let p = table1(0.003, 0.2, 0.5, 0.6, 0.0031);
    let r = condition_report(&p, None, Some((1.0, 1.5)));
    assert!((r.kc_product.value - 0.3).abs() < 1e-15);
    assert_eq!(r.kc_product.verdict, Verdict::Holds);
    assert_eq!(r.kf_above_eps.verdict, Verdict::Holds);
    assert_eq!(r.f1a_sign.verdict, Verdict::Holds);
    assert!(r.all_hold());
    // with an explicit β2 the bound is 1/(4 β2) (eq. 96): 0.3 ≥ 1/(4·0.9) = 0.278 holds,
    // 0.3 < 1/(4·0.5) = 0.5 fails
    assert_eq!(
        condition_report(&p, Some(0.9), None).kc_product.verdict,
        Verdict::Holds
    );
    let half = condition_report(&p, Some(0.5), None).kc_product;
    assert_eq!(half.verdict, Verdict::Fails);
    assert!((half.bound - 0.5).abs() < 1e-15);
    // just below 1/4 fails
    let q = table1(0.003, 0.2, 0.5, 0.49, 0.0031);
    assert_eq!(
        condition_report(&q, None, None).kc_product.verdict,
        Verdict::Fails
    );

    // −f_1a range touching zero, or crossing it, fails; an unknown range is Unknown
    assert_eq!(
        condition_report(&p, None, Some((0.0, 1.5)))
            .f1a_sign
            .verdict,
        Verdict::Fails
    );
    assert_eq!(
        condition_report(&p, None, Some((-0.2, 1.5)))
            .f1a_sign
            .verdict,
        Verdict::Fails
    );
    assert_eq!(
        condition_report(&p, None, None).f1a_sign.verdict,
        Verdict::Unknown
    );
    assert_eq!(
        condition_report(&p, None, Some((f64::NAN, 1.5)))
            .f1a_sign
            .verdict,
        Verdict::Unknown
    );
    // the reactor of Section 5 over C_b ∈ [0, 0.02]: −f_1a = (3 − C_b)/2 ∈ [1.49, 1.5]
    let reactor = condition_report(&p, None, Some(((3.0 - 0.02) / 2.0, 1.5)));
    assert_eq!(reactor.f1a_sign.verdict, Verdict::Holds);
    assert_eq!(reactor.f1a_sign.value, 1.49);
}
