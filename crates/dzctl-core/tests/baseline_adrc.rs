//! The linear ADRC baseline: ESO convergence to a constant disturbance at the rate the
//! bandwidth predicts, tracking on a mass–spring–damper and on the reactor, no windup under
//! saturation, bumpless transfer, guards and parameter validation.

mod baseline_common;

use baseline_common::{max_abs, run_continuous, run_sampled, Msd, Plant, Reactor};
use dzctl_core::baseline::adrc::{self, Adrc, Params};
use dzctl_core::guard::GuardOptions;
use dzctl_core::{Drive, Fault, FilterPolicy, KnownTerms, Mode, ParamErrorKind};

fn params(omega_o: f64, omega_c: f64, b_m: f64, u_lim: f64) -> Params {
    Params {
        omega_o,
        omega_c,
        a_m: 4.0,
        b_m,
        b0: None,
        f1a_floor: 1e-6,
        u_min: -u_lim,
        u_max: u_lim,
    }
}

/// The error of z3 after a step `d` of the total disturbance, with the ESO started at the true
/// `y`, `ẏ` and the old disturbance: `d e^{−ωt}(1 + ωt + (ωt)²/2)` (the ESO's characteristic
/// polynomial is `(s + ω)³`).
fn eso_error(d: f64, w: f64, t: f64) -> f64 {
    let a = w * t;
    d * (-a).exp() * (1.0 + a + 0.5 * a * a)
}

#[test]
fn eso_converges_to_a_constant_disturbance_at_the_bandwidth_rate() {
    // Double integrator ÿ = b u + d, b = b_m = 2: b_0 = (−f_1a) b_m = 2 exactly, d = 0.7
    // unknown. Open loop with u = 0.1 (the ESO does not care what the loop does).
    let d = 0.7;
    let plant = Msd::double_integrator(2.0, d);
    for w in [5.0, 20.0] {
        let p = params(w, 1.0, 2.0, 10.0);
        let drive = Drive::Manual {
            u: 0.1,
            filters: FilterPolicy::Hold,
        };
        let rec = run_continuous::<Adrc, 5>(
            &p,
            &plant,
            [0.0; 2],
            [0.0; 5],
            |_| 0.0,
            |_| drive,
            12.0 / w,
            1e-4 / w,
            100,
        );
        let worst = max_abs(rec.iter().map(|r| (d - r.sig.z3) - eso_error(d, w, r.t)));
        assert!(
            worst < 1e-9,
            "w = {w}: max deviation from the closed form {worst}"
        );
        // And the estimate is within 1 % of d after t = 10/ω (the closed form gives 0.28 %).
        let late = rec.iter().find(|r| r.t >= 10.0 / w).unwrap();
        assert!((late.sig.z3 - d).abs() < 0.01 * d, "z3 = {}", late.sig.z3);
        // z1, z2 estimate y and ẏ.
        let last = rec.last().unwrap();
        assert!((last.sig.z1 - last.x[0]).abs() < 1e-3 * last.x[0].abs().max(1.0));
        assert!((last.sig.z2 - last.x[1]).abs() < 1e-2 * last.x[1].abs().max(1.0));
    }
}

#[test]
fn sampled_eso_matches_the_closed_form() {
    // The sampled face integrates the ESO with the input held; with the plant a double
    // integrator driven by the same held input, the estimate follows the same closed form to
    // the integration error (second order in dt).
    let d = 0.7;
    let w = 20.0;
    let plant = Msd::double_integrator(2.0, d);
    let p = params(w, 1.0, 2.0, 10.0);
    let mut errs = Vec::new();
    for dt in [4e-3, 2e-3, 1e-3] {
        let mut c = adrc::Controller::new(
            p,
            [0.0; 5],
            Mode::Manual { u: 0.1 },
            GuardOptions::default(),
        )
        .unwrap();
        let n = (0.6 / dt) as usize;
        let known = plant.known(0.0);
        let rec = run_sampled(&plant, [0.0; 2], dt, n, 8, |k, x1, _| {
            let o = c.step(x1, 0.0, known, if k == 0 { 0.0 } else { dt });
            (o.u, o.signals.z3)
        });
        errs.push(max_abs(
            rec.iter()
                .map(|(t, _, _, z3)| (d - z3) - eso_error(d, w, *t)),
        ));
    }
    eprintln!("sampled ESO errors: {errs:?}");
    assert!(errs[2] < 2e-3 * d, "{errs:?}");
    for e in errs.windows(2) {
        let order = (e[0] / e[1]).log2();
        assert!(order > 1.7, "order {order} from {errs:?}");
    }
}

#[test]
fn tracks_with_unknown_spring_damper_disturbance_and_gain_error() {
    // The plant has a spring, a damper, a constant and a sine disturbance, and its gain is 30 %
    // above b_m: all of it is total disturbance for the ESO.
    let plant = Msd {
        w: 2.0,
        zeta: 0.1,
        b: 1.3,
        d: 0.5,
        d_amp: 0.3,
        d_freq: 1.0,
    };
    let p = params(40.0, 5.0, 1.0, 50.0);
    let rec = run_continuous::<Adrc, 5>(
        &p,
        &plant,
        [0.0; 2],
        [0.0; 5],
        |t| if t < 5.0 { 1.0 } else { -0.5 },
        |_| Drive::Auto,
        12.0,
        2e-4,
        10,
    );
    // Away from the command steps (at t = 0 and 5: ÿ_d jumps by a_m² Δr there, and 30 % of it
    // is a disturbance the ESO must first estimate), y follows y_d closely.
    let settled = |t: f64| (2.0..5.0).contains(&t) || t > 7.0;
    let err = max_abs(
        rec.iter()
            .filter(|r| settled(r.t))
            .map(|r| r.x[0] - r.sig.y_d),
    );
    let transient = max_abs(rec.iter().map(|r| r.x[0] - r.sig.y_d));
    eprintln!("ADRC max |y − y_d|: settled {err:.3e}, overall {transient:.3e}");
    assert!(err < 3e-3, "max |y − y_d| = {err}");
    assert!(
        transient < 0.1,
        "max |y − y_d| over the steps = {transient}"
    );
    let last = rec.last().unwrap();
    assert!((last.x[0] + 0.5).abs() < 2e-3, "y(12) = {}", last.x[0]);
}

#[test]
fn sampled_adrc_tracks_on_the_reactor() {
    // The paper's reactor (eq. 98, C_bi with a 5 % sine), u ∈ [0, 0.2] L/min, b_0 = (−f_1a) b_m
    // from the known terms (eq. 100), sampled at 0.001 min.
    let plant = Reactor::new(0.05);
    let p = Params {
        omega_o: 60.0,
        omega_c: 8.0,
        a_m: 2.0,
        b_m: 10.0,
        b0: None,
        f1a_floor: 1e-6,
        u_min: 0.0,
        u_max: 0.2,
    };
    let x0 = [0.005, 0.0];
    let mut c = adrc::Controller::new(
        p,
        adrc::at_rest(&p, x0[0], &plant.known(x0[0]), 0.0),
        Mode::Auto,
        GuardOptions::default(),
    )
    .unwrap();
    let dt = 1e-3;
    let rec = run_sampled(&plant, x0, dt, 8000, 4, |k, x1, t| {
        let r = if t < 4.5 { 0.01 } else { 0.013 };
        let o = c.step(x1, r, plant.known(x1), if k == 0 { 0.0 } else { dt });
        (o.u, o.signals)
    });
    for (_, _, u, _) in &rec {
        assert!((0.0..=0.2).contains(u));
    }
    let err = max_abs(
        rec.iter()
            .filter(|(t, ..)| *t > 2.5)
            .map(|(_, x, _, s)| x[0] - s.y_d),
    );
    eprintln!("ADRC on the reactor: max |x1 − y_d| after 2.5 min = {err:.3e}");
    assert!(err < 2e-4, "max |x1 − y_d| = {err}");
}

#[test]
fn no_windup_the_eso_keeps_estimating_while_the_input_saturates() {
    // Double integrator with d = −0.8 and u ∈ [−1, 1]: a command far away keeps u at the limit
    // for seconds. The ESO sees the applied input, so z3 stays on d throughout, and when the
    // output approaches the command the law is on the correct disturbance estimate: the
    // overshoot is no larger than the unsaturated loop's reference-model tracking allows.
    let d = -0.8;
    let plant = Msd::double_integrator(1.0, d);
    let p = Params {
        a_m: 1.0,
        ..params(30.0, 3.0, 1.0, 1.0)
    };
    let rec = run_continuous::<Adrc, 5>(
        &p,
        &plant,
        [0.0; 2],
        [0.0, 0.0, d, 0.0, 0.0],
        |_| 10.0,
        |_| Drive::Auto,
        30.0,
        1e-3,
        10,
    );
    let saturated: Vec<_> = rec.iter().filter(|r| r.sig.saturated).collect();
    assert!(
        saturated.len() as f64 * 1e-2 > 3.0,
        "saturated for only {} samples",
        saturated.len()
    );
    let worst = max_abs(saturated.iter().map(|r| r.sig.z3 - d));
    assert!(worst < 1e-3, "z3 off d by {worst} while saturated");
    let over = rec.iter().map(|r| r.x[0] - 10.0).fold(0.0f64, f64::max);
    assert!(over < 0.05, "overshoot {over}");
    assert!((rec.last().unwrap().x[0] - 10.0).abs() < 1e-3);
}

#[test]
fn manual_to_auto_is_bumpless_once_the_eso_has_converged() {
    // Reactor at rest at C_b = 0.005 with u = 0: the ESO's z3 converges to the disturbance that
    // holds it there; switching to auto with r = 0.005 keeps u at the manual value.
    let plant = Msd {
        w: 1.0,
        zeta: 0.5,
        b: 1.0,
        d: 0.0,
        d_amp: 0.0,
        d_freq: 0.0,
    };
    let p = params(20.0, 3.0, 1.0, 2.0);
    let mut c = adrc::Controller::new(
        p,
        [0.0; 5],
        Mode::Manual { u: 0.4 },
        GuardOptions::default(),
    )
    .unwrap();
    let dt = 1e-3;
    let close = 20_000;
    let known = plant.known(0.0);
    let rec = run_sampled(&plant, [0.0; 2], dt, close + 2000, 4, |k, x1, _| {
        if k == close {
            c.set_mode(Mode::Auto).unwrap();
        }
        let o = c.step(x1, 0.4, known, if k == 0 { 0.0 } else { dt });
        (o.u, ())
    });
    let jump = (rec[close].2 - rec[close - 1].2).abs();
    assert!(
        jump < 1e-3,
        "first auto u {} vs manual {}",
        rec[close].2,
        rec[close - 1].2
    );
    let y_end = rec.last().unwrap().1[0];
    assert!((y_end - 0.4).abs() < 1e-3, "y = {y_end}");
}

#[test]
fn b0_override_and_the_known_term_model() {
    let p = params(10.0, 2.0, 10.0, 1.0);
    let k = KnownTerms {
        f_1a: -1.5,
        f_1b: 0.3,
        f_2c: 0.2,
    };
    let (b0, f0, clamped) = adrc::model_gain(p.b_m, p.b0, p.f1a_floor, &k);
    assert_eq!((b0, f0, clamped), (15.0, 1.5 * 0.2, false));
    let (b0, _, clamped) = adrc::model_gain(p.b_m, Some(4.0), p.f1a_floor, &k);
    assert_eq!((b0, clamped), (4.0, false));
    let k_bad = KnownTerms { f_1a: 0.2, ..k };
    let (b0, _, clamped) = adrc::model_gain(p.b_m, None, 1e-3, &k_bad);
    assert_eq!((b0, clamped), (1e-3 * 10.0, true));
}

#[test]
fn guards_and_validation() {
    let p = params(10.0, 2.0, 1.0, 1.0);
    let mut c = adrc::Controller::new(p, [0.0; 5], Mode::Auto, GuardOptions::default()).unwrap();
    let known = KnownTerms {
        f_1a: -1.0,
        f_1b: 0.0,
        f_2c: 0.0,
    };
    c.step(0.0, 0.5, known, 0.0);
    let o = c.step(f64::NAN, 0.5, known, 0.01);
    assert!(matches!(o.fault, Some(Fault::Measurement(_))));
    assert!(o.u.is_finite() && (-1.0..=1.0).contains(&o.u));
    let o = c.step(
        0.0,
        0.5,
        KnownTerms {
            f_1a: f64::INFINITY,
            ..known
        },
        0.01,
    );
    assert!(matches!(
        o.fault,
        Some(Fault::KnownTerm { field: "f_1a", .. })
    ));
    // A law that divides by a zero b_0 cannot be built.
    let e = Params { b0: Some(0.0), ..p }.validate().unwrap_err();
    assert_eq!((e.field, e.kind), ("b0", ParamErrorKind::Zero));
    for (q, field) in [
        (Params { omega_o: 0.0, ..p }, "omega_o"),
        (Params { omega_c: -1.0, ..p }, "omega_c"),
        (Params { a_m: f64::NAN, ..p }, "a_m"),
        (Params { b_m: 0.0, ..p }, "b_m"),
        (
            Params {
                f1a_floor: 0.0,
                ..p
            },
            "f1a_floor",
        ),
        (Params { u_max: -2.0, ..p }, "u_min"),
    ] {
        assert_eq!(q.validate().unwrap_err().field, field);
    }
    let e = adrc::Controller::new(
        p,
        [0.0, 0.0, f64::INFINITY, 0.0, 0.0],
        Mode::Auto,
        GuardOptions::default(),
    )
    .unwrap_err();
    assert_eq!(e.field, "z3");
}
