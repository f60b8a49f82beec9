//! Parameter and initial-state validation, and the report of the theorems' sufficient
//! conditions (eqs. 90, 96, and the division by −f_1a in eq. 67).

// Test code: its helpers fail by panicking, and it may print what it measured.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
#![allow(clippy::print_stdout, clippy::print_stderr)]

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

// ---------------------------------------------------------------------------------------------
// Values that are finite and positive but cannot work
// ---------------------------------------------------------------------------------------------

/// Every field whose magnitude is bounded (the positive fields, `b_m`), with a setter each.
fn bounded_fields() -> Vec<(&'static str, SetParam)> {
    let mut v: Vec<(&'static str, SetParam)> = POSITIVE.to_vec();
    v.push(("b_m", |p, v| p.b_m = v));
    v
}

/// Subnormal widths, poles, time constants and gains (1/ε, 1/(4a_2), 1/τ_T1, 1/b_m overflow) and
/// gains near `f64::MAX` (k_c2·f_1a²·e2, k_o·f_v1 overflow) pass a finiteness check but make the
/// controller fault on every sample: validation names the field and says why.
#[test]
fn degenerate_magnitudes_are_rejected_naming_the_field() {
    for (field, set) in bounded_fields() {
        for v in [5e-324, 1e-310, 1e-40, 1e40, 1e308, f64::MAX] {
            let mut p = case2();
            set(&mut p, v);
            let kind = ParamErrorKind::OutOfRange {
                min: Params::MIN_MAGNITUDE,
                max: Params::MAX_MAGNITUDE,
            };
            expect_err(p.validate(), field, v, Some(kind));
            let r = Controller::new(p, zero_init(), Mode::Auto, Options::default()).map(|_| ());
            expect_err(r, field, v, Some(kind));
            let text = p.validate().unwrap_err().to_string();
            assert!(text.contains("1e-30") && text.contains("1e30"), "{text}");
        }
        // the ends of the range are accepted
        for v in [Params::MIN_MAGNITUDE, Params::MAX_MAGNITUDE] {
            let mut p = case2();
            set(&mut p, v);
            assert!(p.validate().is_ok(), "{field} = {v} rejected");
        }
    }
    // b_m negative: the magnitude counts
    let p = Params {
        b_m: -5e-324,
        ..case2()
    };
    expect_err(p.validate(), "b_m", -5e-324, None);
    // input limits: any finite value up to the bound, zero included
    for (lo, hi) in [(-1e31, 0.2), (0.0, 1e31), (-f64::MAX, f64::MAX)] {
        let p = Params {
            u_min: lo,
            u_max: hi,
            ..case2()
        };
        let e = p.validate().expect_err("huge input limit accepted");
        assert!(e.field == "u_min" || e.field == "u_max", "{e}");
    }
}

/// `τ_T1 = 1e308` used to fail as "invalid `max_substep` = inf" (10·τ_T1 overflowed, a field the
/// caller never set): the field named is the user's.
#[test]
fn huge_tau_t1_is_named_as_tau_t1() {
    let p = Params {
        tau_t1: 1e308,
        ..case2()
    };
    let e = Controller::new(p, zero_init(), Mode::Auto, Options::default())
        .map(|_| ())
        .unwrap_err();
    assert_eq!(e.field, "tau_t1", "{e}");
}

/// The shipped parameter sets sit well inside the range.
#[test]
fn mass_spring_damper_and_case1_are_valid() {
    let msd = Params {
        eps: 0.01,
        k_o: 5.0,
        a_2: 2.0,
        gamma_a: 10.0,
        gamma_b: 10.0,
        k_c1: 1.0,
        k_c2: 2.0,
        tau_t1: 0.01,
        k_f: 0.05,
        a_m: 2.0,
        b_m: 1.0,
        u_min: -10.0,
        u_max: 10.0,
        f1a_floor: 1e-6,
    };
    assert!(msd.validate().is_ok());
    assert!(table1(0.001, 0.12, 0.0009, 1.0, 0.001).validate().is_ok());
}

mod in_range {
    use super::*;
    use dzctl_core::{Drive, Inputs, KnownTerms, LoopState};
    use proptest::prelude::*;

    /// A magnitude log-uniform in `[MIN_MAGNITUDE, MAX_MAGNITUDE]`.
    fn magnitude() -> impl Strategy<Value = f64> {
        let (lo, hi) = (Params::MIN_MAGNITUDE.log10(), Params::MAX_MAGNITUDE.log10());
        prop_oneof![
            2 => (lo..=hi).prop_map(|e| 10f64.powf(e)),
            1 => Just(Params::MIN_MAGNITUDE),
            1 => Just(Params::MAX_MAGNITUDE),
        ]
        .prop_map(|v| v.clamp(Params::MIN_MAGNITUDE, Params::MAX_MAGNITUDE))
    }

    /// A signal of either sign with magnitude up to `Params::SIGNAL_BOUND`, or zero.
    fn signal() -> impl Strategy<Value = f64> {
        prop_oneof![
            1 => Just(0.0),
            1 => Just(Params::SIGNAL_BOUND),
            1 => Just(-Params::SIGNAL_BOUND),
            4 => ((-Params::SIGNAL_BOUND.log10()..=Params::SIGNAL_BOUND.log10()), any::<bool>())
                .prop_map(|(e, neg)| if neg { -(10f64.powf(e)) } else { 10f64.powf(e) }),
        ]
        .prop_map(|v| v.clamp(-Params::SIGNAL_BOUND, Params::SIGNAL_BOUND))
    }

    fn params() -> impl Strategy<Value = Params> {
        (
            prop::collection::vec(magnitude(), 12),
            any::<bool>(),
            (signal(), signal()),
        )
            .prop_map(|(m, neg_b, (a, b))| {
                let lim = |v: f64| v.clamp(-Params::MAX_MAGNITUDE, Params::MAX_MAGNITUDE);
                let (mut u_min, mut u_max) = (lim(a.min(b)), lim(a.max(b)));
                if u_min >= u_max {
                    (u_min, u_max) = (-1.0, 1.0);
                }
                Params {
                    eps: m[0],
                    k_o: m[1],
                    a_2: m[2],
                    gamma_a: m[3],
                    gamma_b: m[4],
                    k_c1: m[5],
                    k_c2: m[6],
                    tau_t1: m[7],
                    k_f: m[8],
                    a_m: m[9],
                    b_m: if neg_b { -m[10] } else { m[10] },
                    u_min,
                    u_max,
                    f1a_floor: m[11],
                }
            })
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 2000, failure_persistence: None, ..ProptestConfig::default() })]

        /// Every parameter set that validates gives a finite law (every signal and derivative of
        /// eqs. 7, 48, 54, 58–85) for states, measurement, command and known terms of magnitude
        /// up to `Params::SIGNAL_BOUND`: what the range in `Params::validate` guarantees.
        #[test]
        fn valid_params_give_a_finite_law(
            p in params(),
            s in prop::collection::vec(signal(), 12),
            auto in any::<bool>(),
        ) {
            prop_assume!(p.validate().is_ok());
            let st = LoopState::from_array(&[s[0], s[1], s[2], s[3], s[4].abs(), s[5], s[6]]);
            let inp = Inputs {
                x1: s[7],
                r: s[8],
                known: KnownTerms { f_1a: s[9], f_1b: s[10], f_2c: s[11] },
            };
            let drive = if auto {
                Drive::Auto
            } else {
                Drive::Manual { u: p.u_min, filters: dzctl_core::FilterPolicy::Run }
            };
            let (d, sig) = st.evaluate(&p, &inp, drive);
            prop_assert!(d.is_finite(), "derivative {:?} for {:?}, {:?}", d, p, inp);
            prop_assert!(sig.u_nc.is_finite(), "u_nc = {} for {:?}, {:?}", sig.u_nc, p, inp);
            prop_assert!(sig.t1.is_finite() && sig.dx2df.is_finite() && sig.e2.is_finite());
            prop_assert!(st.observer.x1_rate_bound(&p, &inp.known).is_finite());
        }
    }
}

/// Numbers in messages are short and read back to the same value.
#[test]
fn numbers_in_messages_are_compact_and_exact() {
    use dzctl_core::Num;
    for (v, text) in [
        (1e-300, "1e-300"),
        (1e200, "1e200"),
        (0.00005, "5e-5"),
        (0.0005, "0.0005"),
        (0.003, "0.003"),
        (-2.5, "-2.5"),
        (0.0, "0"),
        (5e-324, "5e-324"),
        (f64::MAX, "1.7976931348623157e308"),
    ] {
        let s = Num(v).to_string();
        assert_eq!(s, text);
        assert_eq!(s.parse::<f64>().unwrap().to_bits(), v.to_bits(), "{s}");
    }
    assert_eq!(Num(f64::NAN).to_string(), "NaN");
}
