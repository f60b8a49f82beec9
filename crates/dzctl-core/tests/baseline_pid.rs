//! The PID baseline: tracking, anti-windup recovery, setpoint weighting, the derivative filter,
//! bumpless transfer, guards and parameter validation.

mod baseline_common;

use baseline_common::{max_abs, run_continuous, run_sampled, Msd};
use dzctl_core::baseline::pid::{self, AntiWindup, Params, Pid};
use dzctl_core::guard::GuardOptions;
use dzctl_core::{Drive, Fault, FilterPolicy, Inputs, KnownTerms, Mode, ParamErrorKind};

const KNOWN: KnownTerms = KnownTerms {
    f_1a: -1.0,
    f_1b: 0.0,
    f_2c: 0.0,
};

/// Mass–spring–damper with w = 1, ζ = 0.2, b = 1.
fn msd() -> Msd {
    Msd {
        w: 1.0,
        zeta: 0.2,
        b: 1.0,
        d: 0.0,
        d_amp: 0.0,
        d_freq: 0.0,
    }
}

fn params(aw: AntiWindup, u_min: f64, u_max: f64) -> Params {
    Params {
        k: 2.0,
        t_i: 1.5,
        t_d: 0.4,
        n_d: 10.0,
        b: 1.0,
        anti_windup: aw,
        u_min,
        u_max,
    }
}

#[test]
fn tracks_a_step_on_a_mass_spring_damper_both_faces() {
    let p = params(AntiWindup::BackCalculation { t_t: 0.8 }, -10.0, 10.0);
    let plant = msd();
    let c0 = pid::at_rest(&p, 0.0, 0.0, 0.0);
    let rec = run_continuous::<Pid, 2>(
        &p,
        &plant,
        [0.0; 2],
        c0,
        |_| 1.0,
        |_| Drive::Auto,
        30.0,
        1e-3,
        10,
    );
    let last = rec.last().unwrap();
    assert!((last.x[0] - 1.0).abs() < 1e-4, "y(30) = {}", last.x[0]);
    // Integral action: the steady input is the spring force w² y = 1.
    assert!((last.sig.u - 1.0).abs() < 1e-3, "u(30) = {}", last.sig.u);

    // The sampled face at dt = 0.001 follows the continuous face (first order in dt: the
    // input is held over each interval).
    let mut c = pid::Controller::new(p, c0, Mode::Auto, GuardOptions::default()).unwrap();
    let dt = 1e-3;
    let samp = run_sampled(&plant, [0.0; 2], dt, 30_001, 4, |k, x1, _| {
        let o = c.step(x1, 1.0, KNOWN, if k == 0 { 0.0 } else { dt });
        (o.u, o.signals)
    });
    let diff = max_abs(
        rec.iter()
            .zip(samp.iter().step_by(10))
            .map(|(a, b)| a.x[0] - b.1[0]),
    );
    assert!(diff < 5e-3, "sampled vs continuous: max |Δy| = {diff}");
    assert!((samp.last().unwrap().1[0] - 1.0).abs() < 1e-4);
}

/// Overshoot and the time after which `|y − r|` stays below 2 % of the step.
fn overshoot_and_settling(aw: AntiWindup) -> (f64, f64, f64) {
    // u ∈ [−1.2, 1.2] while the steady state needs u = 1: the input saturates for a long time
    // after the step, and the integrator winds up unless prevented.
    let p = params(aw, -1.1, 1.1);
    let rec = run_continuous::<Pid, 2>(
        &p,
        &msd(),
        [0.0; 2],
        pid::at_rest(&p, 0.0, 0.0, 0.0),
        |_| 1.0,
        |_| Drive::Auto,
        60.0,
        2e-3,
        5,
    );
    let over = rec.iter().map(|r| r.x[0] - 1.0).fold(0.0f64, f64::max);
    let settle = rec
        .iter()
        .rev()
        .find(|r| (r.x[0] - 1.0).abs() > 0.02)
        .map_or(0.0, |r| r.t);
    let sat_time = rec.iter().filter(|r| r.sig.saturated).count() as f64 * 5.0 * 2e-3;
    (over, settle, sat_time)
}

#[test]
fn anti_windup_recovers_faster_after_saturation() {
    let (o_none, s_none, sat_none) = overshoot_and_settling(AntiWindup::None);
    let (o_bc, s_bc, _) = overshoot_and_settling(AntiWindup::BackCalculation { t_t: 0.8 });
    let (o_ci, s_ci, _) = overshoot_and_settling(AntiWindup::ConditionalIntegration);
    eprintln!("none: overshoot {o_none:.4}, settling {s_none:.2}, saturated {sat_none:.2}");
    eprintln!("back-calculation: {o_bc:.4}, {s_bc:.2}; conditional: {o_ci:.4}, {s_ci:.2}");
    // The input did saturate for a while (otherwise the comparison says nothing).
    assert!(sat_none > 1.0);
    for (name, o, s) in [
        ("back-calculation", o_bc, s_bc),
        ("conditional", o_ci, s_ci),
    ] {
        assert!(
            o < 0.5 * o_none,
            "{name}: overshoot {o} vs {o_none} without"
        );
        assert!(
            s < 0.85 * s_none,
            "{name}: settling {s} vs {s_none} without"
        );
    }
}

#[test]
fn setpoint_weight_scales_the_proportional_kick() {
    // At rest at y = 0, r = 0; a step of r by Δ changes v by K b Δ (the derivative acts on y
    // only, the integrator has no time to move).
    for b in [0.0, 0.5, 1.0] {
        let p = Params {
            b,
            ..params(AntiWindup::None, -100.0, 100.0)
        };
        let x = pid::at_rest(&p, 0.0, 0.0, 0.3);
        let inp = |r: f64| Inputs {
            x1: 0.0,
            r,
            known: KNOWN,
        };
        let (_, before) = pid::evaluate(&p, &x, &inp(0.0), Drive::Auto);
        let (_, after) = pid::evaluate(&p, &x, &inp(0.25), Drive::Auto);
        assert!((before.u_nc - 0.3).abs() < 1e-15);
        assert!((after.u_nc - before.u_nc - p.k * b * 0.25).abs() < 1e-14);
        assert_eq!(after.d, 0.0);
    }
}

#[test]
fn derivative_filter_settles_to_minus_k_td_times_the_slope() {
    // y = a t: the filter obeys T_f dy_f/dt = y − y_f, so y − y_f → a T_f and D → −K T_d a with
    // the error decaying as e^{−t/T_f}.
    let p = params(AntiWindup::None, -100.0, 100.0);
    let a = 0.7;
    let tf = p.t_d / p.n_d;
    let mut x = [0.0, 0.0];
    let h = 1e-4;
    let mut t = 0.0;
    let drive = Drive::Manual {
        u: 0.0,
        filters: FilterPolicy::Hold,
    };
    while t < 10.0 * tf {
        x = baseline_common::rk4(
            |tt, y: &[f64; 2]| {
                let inp = Inputs {
                    x1: a * tt,
                    r: 0.0,
                    known: KNOWN,
                };
                pid::evaluate(&p, y, &inp, drive).0
            },
            t,
            &x,
            h,
        );
        t += h;
    }
    let inp = Inputs {
        x1: a * t,
        r: 0.0,
        known: KNOWN,
    };
    let (_, s) = pid::evaluate(&p, &x, &inp, drive);
    let expect = -p.k * p.t_d * a * (1.0 - (-t / tf).exp());
    assert!(
        (s.d - expect).abs() < 1e-9,
        "D = {}, expected {expect}",
        s.d
    );
}

#[test]
fn manual_to_auto_is_bumpless() {
    let p = params(AntiWindup::BackCalculation { t_t: 0.8 }, -2.0, 2.0);
    let plant = msd();
    let mut c = pid::Controller::new(
        p,
        pid::at_rest(&p, 0.0, 0.0, 0.0),
        Mode::Manual { u: 0.6 },
        GuardOptions::default(),
    )
    .unwrap();
    let dt = 0.01;
    let close = 2000; // t = 20: the plant is at rest at y = 0.6
    let rec = run_sampled(&plant, [0.0; 2], dt, 3500, 4, |k, x1, _| {
        if k == close {
            c.set_mode(Mode::Auto).unwrap();
        }
        let o = c.step(x1, 0.8, KNOWN, if k == 0 { 0.0 } else { dt });
        (o.u, o.mode)
    });
    let (u_last_manual, u_first_auto) = (rec[close - 1].2, rec[close].2);
    assert_eq!(u_last_manual, 0.6);
    assert!(
        (u_first_auto - u_last_manual).abs() < 1e-12,
        "first auto u = {u_first_auto}"
    );
    assert!(matches!(rec[close].3, Mode::Auto));
    // And then it tracks the command.
    let y_end = rec.last().unwrap().1[0];
    assert!((y_end - 0.8).abs() < 0.02, "y after 15 s of auto = {y_end}");
    // Without the bumpless start (filters run in manual, no anti-windup), the integrator
    // winds up on the manual phase's error and the first automatic output jumps to a limit.
    let p2 = params(AntiWindup::None, -2.0, 2.0);
    let mut c2 = pid::Controller::new(
        p2,
        pid::at_rest(&p2, 0.0, 0.0, 0.0),
        Mode::Manual { u: 0.6 },
        GuardOptions {
            manual_filters: FilterPolicy::Run,
            ..GuardOptions::default()
        },
    )
    .unwrap();
    let rec2 = run_sampled(&plant, [0.0; 2], dt, close + 1, 4, |k, x1, _| {
        if k == close {
            c2.set_mode(Mode::Auto).unwrap();
        }
        let o = c2.step(x1, 0.8, KNOWN, if k == 0 { 0.0 } else { dt });
        (o.u, ())
    });
    assert_eq!(rec2[close].2, 2.0);
}

#[test]
fn guards_hold_then_fall_back_and_flag_the_fault() {
    let p = params(AntiWindup::BackCalculation { t_t: 0.8 }, -1.0, 1.0);
    let opts = GuardOptions {
        fault_hold_samples: 3,
        fault_fallback_u: Some(-0.5),
        ..GuardOptions::default()
    };
    let mut c = pid::Controller::new(p, pid::at_rest(&p, 0.0, 0.0, 0.0), Mode::Auto, opts).unwrap();
    let dt = 0.01;
    let mut u_good = 0.0;
    for k in 0..50 {
        let o = c.step(0.0, 0.3, KNOWN, if k == 0 { 0.0 } else { dt });
        assert!(o.fault.is_none());
        u_good = o.u;
    }
    let bad = [
        (f64::NAN, 0.3, KNOWN, dt),
        (0.0, f64::INFINITY, KNOWN, dt),
        (
            0.0,
            0.3,
            KnownTerms {
                f_2c: f64::NAN,
                ..KNOWN
            },
            dt,
        ),
        (0.0, 0.3, KNOWN, -dt),
        (f64::NEG_INFINITY, 0.3, KNOWN, f64::NAN),
    ];
    for (i, (x1, r, known, dt)) in bad.into_iter().enumerate() {
        let o = c.step(x1, r, known, dt);
        let f = o.fault.expect("a fault");
        match i {
            0 => assert!(matches!(f, Fault::Measurement(v) if v.is_nan())),
            1 => assert_eq!(f, Fault::Command(f64::INFINITY)),
            2 => assert!(matches!(f, Fault::KnownTerm { field: "f_2c", .. })),
            3 | 4 => assert!(matches!(f, Fault::SampleTime(_))),
            _ => unreachable!(),
        }
        assert_eq!(o.consecutive_faults, i as u32 + 1);
        if i < 3 {
            assert_eq!(o.u, u_good, "held during the first 3 faults");
            assert!(!o.fallback_active);
        } else {
            assert_eq!(o.u, -0.5, "fallback after 3 faults");
            assert!(o.fallback_active);
        }
    }
    // A valid sample ends the fault; the output is the law's again and within the limits.
    let o = c.step(0.0, 0.3, KNOWN, dt);
    assert!(o.fault.is_none() && o.consecutive_faults == 0);
    assert!(o.u.is_finite() && (-1.0..=1.0).contains(&o.u));
}

#[test]
fn parameters_are_validated_by_name() {
    let ok = params(AntiWindup::BackCalculation { t_t: 1.0 }, 0.0, 1.0);
    assert!(ok.validate().is_ok());
    let cases: Vec<(Params, &str, ParamErrorKind)> = vec![
        (Params { k: 0.0, ..ok }, "k", ParamErrorKind::Zero),
        (
            Params {
                t_i: f64::NAN,
                ..ok
            },
            "t_i",
            ParamErrorKind::NotFinite,
        ),
        (
            Params { t_i: 0.0, ..ok },
            "t_i",
            ParamErrorKind::NotPositive,
        ),
        (Params { t_d: -0.1, ..ok }, "t_d", ParamErrorKind::Negative),
        (
            Params { n_d: 0.0, ..ok },
            "n_d",
            ParamErrorKind::NotPositive,
        ),
        (Params { b: -1.0, ..ok }, "b", ParamErrorKind::Negative),
        (
            Params {
                anti_windup: AntiWindup::BackCalculation { t_t: -1.0 },
                ..ok
            },
            "t_t",
            ParamErrorKind::NotPositive,
        ),
        (
            Params { u_min: 1.0, ..ok },
            "u_min",
            ParamErrorKind::NotBelowUpperLimit { u_max: 1.0 },
        ),
        (
            Params {
                u_max: f64::INFINITY,
                ..ok
            },
            "u_max",
            ParamErrorKind::NotFinite,
        ),
    ];
    for (p, field, kind) in cases {
        let e = p.validate().unwrap_err();
        assert_eq!((e.field, e.kind), (field, kind), "{e}");
        let e2 =
            pid::Controller::new(p, [0.0; 2], Mode::Auto, GuardOptions::default()).unwrap_err();
        assert_eq!(e2.field, field);
    }
    // Bad manual input, fallback and initial state are named too.
    let e = pid::Controller::new(
        ok,
        [0.0; 2],
        Mode::Manual { u: 2.0 },
        GuardOptions::default(),
    )
    .unwrap_err();
    assert_eq!(e.field, "manual_u");
    let e = pid::Controller::new(
        ok,
        [0.0; 2],
        Mode::Auto,
        GuardOptions {
            fault_fallback_u: Some(f64::NAN),
            ..GuardOptions::default()
        },
    )
    .unwrap_err();
    assert_eq!(e.field, "fault_fallback_u");
    let e =
        pid::Controller::new(ok, [0.0, f64::NAN], Mode::Auto, GuardOptions::default()).unwrap_err();
    assert_eq!(e.field, "y_f");
    let mut c = pid::Controller::new(ok, [0.0; 2], Mode::Auto, GuardOptions::default()).unwrap();
    assert_eq!(
        c.set_mode(Mode::Manual { u: -0.1 }).unwrap_err().field,
        "manual_u"
    );
    assert_eq!(c.mode(), Mode::Auto);
}
