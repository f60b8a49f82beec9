//! The quadratic-Lyapunov ablation of the paper's design: the backstepping identities the
//! design rests on, the update law's drift without the dead zone and its bound with leakage,
//! tracking on the reactor (both faces), bumpless start, guards and validation.

mod baseline_common;

use baseline_common::{max_abs, run_continuous, run_sampled, Plant, Reactor};
use dzctl_core::baseline::dsc::{self, Dsc, Params};
use dzctl_core::guard::GuardOptions;
use dzctl_core::{Drive, Fault, FilterPolicy, Inputs, KnownTerms, Mode};
use proptest::prelude::*;

/// Retuned for the quadratic design (Table 1's k_c1 = 5e-5 would give the e1 loop a time
/// constant of 1/k_c1 = 20,000 min here: in the paper it is `k_f sat_e1` that acts), with the
/// paper's observer gains, a_2 = 1/τ_v, b_m = 10, u ∈ [0, 0.2].
fn params() -> Params {
    Params {
        k_o: 0.2,
        a_2: 10.0,
        gamma_a: 1.0,
        gamma_b: 1.0,
        kappa: 0.003,
        sigma: 0.0,
        k_c1: 5.0,
        k_c2: 1.0,
        tau_2: 0.01,
        a_m: 2.0,
        b_m: 10.0,
        f1a_floor: 1e-6,
        u_min: 0.0,
        u_max: 0.2,
    }
}

fn wide(p: Params) -> Params {
    Params {
        u_min: -1e6,
        u_max: 1e6,
        ..p
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    /// With x̂2 on the virtual control, `de1/dt = −k_c1 e1` (the quadratic design's choice of
    /// x_2d); unsaturated, `de2/dt = −k_c2 f_1a² e2` (eq. 86). Both follow from the formulas, at
    /// any state.
    #[test]
    fn backstepping_identities(
        x1_hat in -0.1f64..0.1, dx1 in -0.01f64..0.01, th in 0.0f64..0.05, th2 in 0.0f64..0.05,
        x2df in -0.1f64..0.1, zr in -0.1f64..0.1, yd in -0.1f64..0.1, r in -0.1f64..0.1,
        f1a in -3.0f64..-0.1, f1b in -0.5f64..0.5, f2c in -0.5f64..0.5, x2 in -0.2f64..0.2,
    ) {
        let p = wide(params());
        let inp = Inputs { x1: x1_hat + dx1, r, known: KnownTerms { f_1a: f1a, f_1b: f1b, f_2c: f2c } };
        let mut x = [x1_hat, x2, th, th2, x2df, zr, yd];
        // de2/dt at an arbitrary state.
        let (d, s) = dsc::evaluate(&p, &x, &inp, Drive::Auto);
        prop_assert!(!s.saturated);
        let de2 = d[1] - d[4];
        let expect = -p.k_c2 * f1a * f1a * s.e2;
        prop_assert!((de2 - expect).abs() <= 1e-9 * (1.0 + expect.abs()), "{} vs {}", de2, expect);
        // de1/dt with x̂2 = x_2d.
        x[1] = s.x2d;
        let (d, s) = dsc::evaluate(&p, &x, &inp, Drive::Auto);
        let de1 = d[0] - s.yd_dot;
        let expect = -p.k_c1 * s.e1;
        prop_assert!((de1 - expect).abs() <= 1e-9 * (1.0 + s.x2d.abs() * f1a.abs()), "{} vs {}", de1, expect);
    }

    /// Without the dead zone the update law never stops: dθ̂/dt ≥ 0 wherever x̄1 ≠ 0 (σ = 0).
    #[test]
    fn update_law_is_monotone_without_leakage(xbar in -0.05f64..0.05, f1a in -3.0f64..-0.1) {
        let p = params();
        let x = [0.01 + xbar, 0.0, 0.1, 0.1, 0.0, 0.0, 0.0];
        let inp = Inputs { x1: 0.01, r: 0.0, known: KnownTerms { f_1a: f1a, f_1b: 0.0, f_2c: 0.0 } };
        let (d, _) = dsc::evaluate(&p, &x, &inp, Drive::Auto);
        prop_assert!(d[2] >= 0.0 && d[3] >= 0.0);
        if xbar.abs() > 1e-6 {
            prop_assert!(d[3] > 0.0);
        }
    }
}

/// A deterministic measurement noise of amplitude `a` (a sum of incommensurate sines).
fn noise(a: f64, t: f64) -> f64 {
    a * (0.6 * (313.0 * t).sin() + 0.4 * (977.0 * t + 1.0).sin())
}

#[test]
fn noise_drives_theta_without_bound_unless_leakage_is_added() {
    let plant = Reactor::new(0.05);
    let x0 = [0.01, 0.0];
    let run = |sigma: f64| {
        let p = Params { sigma, ..params() };
        let mut init = [x0[0], 0.0, 0.0, 0.0, 0.0, x0[0], x0[0]];
        dsc::start_bumpless(
            &p,
            &mut init,
            &Inputs {
                x1: x0[0],
                r: 0.01,
                known: plant.known(x0[0]),
            },
            0.0,
        );
        let mut c = dsc::Controller::new(p, init, Mode::Auto, GuardOptions::default()).unwrap();
        let dt = 1e-3;
        run_sampled(&plant, x0, dt, 20_000, 4, |k, x1, t| {
            let y = x1 + noise(5e-4, t);
            let o = c.step(y, 0.01, plant.known(y), if k == 0 { 0.0 } else { dt });
            (o.u, o.signals)
        })
    };
    let plain = run(0.0);
    let th = |rec: &[(f64, [f64; 2], f64, dsc::Signals)], i: usize| rec[i].3.theta_hat[1];
    // σ = 0: θ̂2 grows through the run, by comparable amounts in each half (no settling).
    let (a, b, c) = (th(&plain, 1), th(&plain, 10_000), th(&plain, 19_999));
    eprintln!("θ̂2 with σ = 0 at 0, 10, 20 min: {a:.3e}, {b:.3e}, {c:.3e}");
    assert!(b > a && c > b && (c - b) > 0.5 * (b - a), "{a} {b} {c}");
    // σ > 0: bounded by sup(x̄1 tanh(x̄1/κ))/σ (θ̂(0) = 0), and it settles.
    let sigma = 1.0;
    let leak = run(sigma);
    let sup_w = max_abs(
        leak.iter()
            .map(|r| r.3.x1_bar * (r.3.x1_bar / params().kappa).tanh()),
    );
    let th_max = max_abs(leak.iter().map(|r| r.3.theta_hat[1]));
    eprintln!(
        "θ̂2 with σ = {sigma}: max {th_max:.3e}, bound {:.3e}",
        sup_w / sigma
    );
    assert!(th_max <= sup_w / sigma * (1.0 + 1e-6));
    assert!(th(&leak, 19_999) < 0.5 * c);
}

#[test]
fn tracks_on_the_reactor_both_faces() {
    let plant = Reactor::new(0.05);
    let p = params();
    let x0 = [0.005, 0.0];
    let mut init = [x0[0], 0.0, 0.0, 0.0, 0.0, x0[0], x0[0]];
    let inp0 = Inputs {
        x1: x0[0],
        r: 0.01,
        known: plant.known(x0[0]),
    };
    dsc::start_bumpless(&p, &mut init, &inp0, 0.0);
    let r = |t: f64| if t < 4.5 { 0.01 } else { 0.013 };
    let rec = run_continuous::<Dsc, 7>(&p, &plant, x0, init, r, |_| Drive::Auto, 8.0, 2e-5, 50);
    let err = max_abs(rec.iter().filter(|r| r.t > 2.5).map(|r| r.x[0] - r.sig.y_d));
    eprintln!("DSC ablation on the reactor (continuous): max |x1 − y_d| after 2.5 min = {err:.3e}");
    assert!(err < 2e-4, "{err}");

    let mut c = dsc::Controller::new(p, init, Mode::Auto, GuardOptions::default()).unwrap();
    let dt = 1e-3;
    let samp = run_sampled(&plant, x0, dt, 8001, 4, |k, x1, t| {
        let o = c.step(x1, r(t), plant.known(x1), if k == 0 { 0.0 } else { dt });
        (o.u, o.signals)
    });
    assert!(samp.iter().all(|(_, _, u, _)| (0.0..=0.2).contains(u)));
    let err_s = max_abs(
        samp.iter()
            .filter(|(t, ..)| *t > 2.5)
            .map(|(_, x, _, s)| x[0] - s.y_d),
    );
    eprintln!("DSC ablation on the reactor (sampled, dt = 0.001): {err_s:.3e}");
    assert!(err_s < 2e-4, "{err_s}");
}

#[test]
fn bumpless_start_zeroes_e1_and_the_filter_rate() {
    let plant = Reactor::new(0.0);
    let p = params();
    let mut c = dsc::Controller::new(
        p,
        [0.004, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        Mode::Manual { u: 0.002 },
        GuardOptions::default(),
    )
    .unwrap();
    let dt = 1e-3;
    let close = 1000;
    let rec = run_sampled(&plant, [0.005, 0.002], dt, close + 1, 4, |k, x1, _| {
        if k == close {
            c.set_mode(Mode::Auto).unwrap();
        }
        let o = c.step(x1, 0.01, plant.known(x1), if k == 0 { 0.0 } else { dt });
        (o.u, o.signals)
    });
    let s = rec[close].3;
    assert_eq!(s.e1, 0.0);
    assert_eq!(s.yd_dot, 0.0);
    assert!(s.dx2df.abs() < 1e-12, "dx2df/dt = {}", s.dx2df);
    assert_eq!(rec[close - 1].2, 0.002);
    // With the filters running in manual mode, nothing is restarted: y_d has moved towards r.
    let mut c2 = dsc::Controller::new(
        p,
        [0.005, 0.0, 0.0, 0.0, 0.0, 0.005, 0.005],
        Mode::Manual { u: 0.002 },
        GuardOptions {
            manual_filters: FilterPolicy::Run,
            ..GuardOptions::default()
        },
    )
    .unwrap();
    let mut last = None;
    for k in 0..1000 {
        let o = c2.step(
            0.005,
            0.01,
            plant.known(0.005),
            if k == 0 { 0.0 } else { dt },
        );
        last = Some(o.signals);
    }
    let yd = last.unwrap().y_d;
    // (a_m/(p+a_m))² of a step, at t = 999 dt (the first call defines t0).
    let t = 999.0 * dt;
    let expect = 0.01 - 0.005 * (1.0 + 2.0 * t) * (-2.0 * t).exp();
    assert!((yd - expect).abs() < 1e-9, "y_d = {yd}, expected {expect}");
}

#[test]
fn guards_and_validation() {
    let p = params();
    let known = KnownTerms {
        f_1a: -1.5,
        f_1b: 0.0,
        f_2c: 0.0,
    };
    let mut c = dsc::Controller::new(p, [0.0; 7], Mode::Auto, GuardOptions::default()).unwrap();
    c.step(0.0, 0.01, known, 0.0);
    for (x1, r, k, dt) in [
        (f64::NAN, 0.01, known, 1e-3),
        (0.0, f64::NEG_INFINITY, known, 1e-3),
        (
            0.0,
            0.01,
            KnownTerms {
                f_1b: f64::NAN,
                ..known
            },
            1e-3,
        ),
        (0.0, 0.01, known, f64::INFINITY),
    ] {
        let o = c.step(x1, r, k, dt);
        assert!(o.fault.is_some());
        assert!(o.u.is_finite() && (0.0..=0.2).contains(&o.u));
    }
    // −f_1a ≤ 0 (outside the design): the floor is used and flagged; the output stays finite.
    let o = c.step(0.0, 0.01, KnownTerms { f_1a: 0.5, ..known }, 1e-3);
    assert!(o.signals.f1a_clamped);
    assert!(o.u.is_finite() && (0.0..=0.2).contains(&o.u));
    // A huge measurement makes the state overflow: a State or Control fault, never a bad u.
    let o = c.step(1e300, 0.01, known, 1e-3);
    assert!(matches!(
        o.fault,
        Some(Fault::State) | Some(Fault::Control(_)) | None
    ));
    assert!(o.u.is_finite() && (0.0..=0.2).contains(&o.u));
    for (q, field) in [
        (Params { k_o: 0.0, ..p }, "k_o"),
        (Params { kappa: -1.0, ..p }, "kappa"),
        (Params { sigma: -0.1, ..p }, "sigma"),
        (
            Params {
                tau_2: f64::NAN,
                ..p
            },
            "tau_2",
        ),
        (Params { k_c1: 0.0, ..p }, "k_c1"),
        (Params { b_m: 0.0, ..p }, "b_m"),
    ] {
        assert_eq!(q.validate().unwrap_err().field, field);
    }
    let e = dsc::Controller::new(
        p,
        [0.0, 0.0, f64::NAN, 0.0, 0.0, 0.0, 0.0],
        Mode::Auto,
        GuardOptions::default(),
    )
    .unwrap_err();
    assert_eq!(e.field, "theta_hat[0]");
    // The paper's parameters map onto the ablation one to one.
    let paper = dzctl_core::Params {
        eps: 0.003,
        k_o: 0.2,
        a_2: 10.0,
        gamma_a: 1.0,
        gamma_b: 2.0,
        k_c1: 0.00005,
        k_c2: 0.4,
        tau_t1: 0.001,
        k_f: 0.0031,
        a_m: 2.0,
        b_m: 10.0,
        u_min: 0.0,
        u_max: 0.2,
        f1a_floor: 1e-6,
    };
    let q = Params::from_paper(&paper);
    assert!(q.validate().is_ok());
    assert_eq!(
        (q.kappa, q.tau_2, q.gamma_b, q.sigma),
        (0.003, 0.001, 2.0, 0.0)
    );
}
