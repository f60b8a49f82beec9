//! The sliding-mode baseline: reaching the boundary layer in finite time within the
//! reaching-time estimate, staying in it, tracking within the layer's bound, the reactor, guards
//! and parameter validation.

// Test code: its helpers fail by panicking, and it may print what it measured.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
#![allow(clippy::print_stdout, clippy::print_stderr)]

mod baseline_common;

use baseline_common::{max_abs, run_continuous, run_sampled, Msd, Plant, Reactor};
use dzctl_core::baseline::smc::{self, Params, Smc};
use dzctl_core::guard::GuardOptions;
use dzctl_core::{Drive, Fault, KnownTerms, Mode};

fn params(k: f64, phi: f64) -> Params {
    Params {
        lambda: 2.0,
        k,
        phi,
        omega_o: 30.0,
        a_m: 3.0,
        b_m: 1.0,
        b0: None,
        f1a_floor: 1e-6,
        u_min: -100.0,
        u_max: 100.0,
    }
}

/// First recorded time with `|s| ≤ φ`, and the largest `|s|/φ` after it.
fn reaching(rec: &[baseline_common::Rec<smc::Signals>], phi: f64) -> (f64, f64) {
    let i = rec
        .iter()
        .position(|r| r.sig.s.abs() <= phi)
        .expect("the layer is reached");
    let after = rec[i..]
        .iter()
        .map(|r| r.sig.s.abs() / phi)
        .fold(0.0f64, f64::max);
    (rec[i].t, after)
}

#[test]
fn reaches_the_boundary_layer_in_the_predicted_time_without_disturbance() {
    // Double integrator with b = b_m, no disturbance, observer started at the true state:
    // ỹ ≡ 0, so ds/dt = −k sgn(s) outside the layer and |s| reaches φ at exactly
    // (|s(0)| − φ)/k ≤ |s(0)|/η with η = k.
    let (k, phi) = (3.0, 0.05);
    let p = params(k, phi);
    let plant = Msd::double_integrator(1.0, 0.0);
    let h = 1e-4;
    let rec = run_continuous::<Smc, 4>(
        &p,
        &plant,
        [1.5, 0.0],
        [1.5, 0.0, 0.0, 0.0],
        |_| 0.0,
        |_| Drive::Auto,
        4.0,
        h,
        1,
    );
    let s0 = rec[0].sig.s;
    assert!((s0 - 2.0 * 1.5).abs() < 1e-12);
    let (t_r, after) = reaching(&rec, phi);
    let predicted = (s0.abs() - phi) / k;
    eprintln!(
        "SMC reaching: t_r = {t_r:.4}, predicted {predicted:.4}, bound {:.4}",
        s0 / k
    );
    assert!(
        (t_r - predicted).abs() <= 2.0 * h,
        "t_r = {t_r}, predicted {predicted}"
    );
    assert!(t_r <= s0.abs() / k);
    assert!(after <= 1.0 + 1e-9, "left the layer: max |s|/φ = {after}");
    // On the surface the error decays with rate λ: e(4) is tiny.
    assert!(rec.last().unwrap().x[0].abs() < 0.02);
}

#[test]
fn reaches_the_layer_within_the_bound_under_disturbance_and_gain_error() {
    // Plant gain 20 % above b_m and d(t) = 0.5 + 0.3 sin 2t: along the observer
    // ds/dt = −k sat(s/φ) + (l2 + λ l1) ỹ, so with F = max |(l2 + λ l1) ỹ| < k the layer is
    // reached within |s(0)|/(k − F) (Slotine & Li's t_r ≤ |s(0)|/η with η = k − F).
    let (k, phi) = (4.0, 0.05);
    let p = params(k, phi);
    let plant = Msd {
        w: 0.0,
        zeta: 0.0,
        b: 1.2,
        d: 0.5,
        d_amp: 0.3,
        d_freq: 2.0,
    };
    let rec = run_continuous::<Smc, 4>(
        &p,
        &plant,
        [1.5, 0.0],
        [1.5, 0.0, 0.0, 0.0],
        |_| 0.0,
        |_| Drive::Auto,
        6.0,
        1e-4,
        1,
    );
    let gain = p.omega_o * p.omega_o + p.lambda * 2.0 * p.omega_o;
    let (t_r, after) = reaching(&rec, phi);
    let f = max_abs(
        rec.iter()
            .filter(|r| r.t <= t_r)
            .map(|r| gain * r.sig.y_tilde),
    );
    let s0 = rec[0].sig.s.abs();
    eprintln!(
        "SMC reaching with disturbance: t_r = {t_r:.4}, F = {f:.3}, bound {:.4}",
        s0 / (k - f)
    );
    assert!(
        f < k,
        "the disturbance seen through the observer ({f}) exceeds k"
    );
    assert!(t_r <= s0 / (k - f), "t_r = {t_r} > {}", s0 / (k - f));
    // After reaching, s stays in the layer as long as the disturbance stays below k.
    let f_all = max_abs(rec.iter().map(|r| gain * r.sig.y_tilde));
    assert!(f_all < k);
    assert!(after <= 1.0 + 1e-6, "left the layer: max |s|/φ = {after}");
    // In the layer |e| → at most φ/λ (e = ŷ − y_d): the output error is that plus |ỹ|.
    let y_tilde = max_abs(rec.iter().filter(|r| r.t > 3.0).map(|r| r.sig.y_tilde));
    let err = max_abs(rec.iter().filter(|r| r.t > 3.0).map(|r| r.x[0] - r.sig.y_d));
    let bound = phi / p.lambda + y_tilde;
    eprintln!("SMC tracking: max |y − y_d| = {err:.3e}, bound φ/λ + |ỹ| = {bound:.3e}");
    assert!(err <= bound * 1.01, "{err} > {bound}");
}

#[test]
fn sampled_smc_tracks_on_the_reactor() {
    let plant = Reactor::new(0.05);
    let p = Params {
        lambda: 8.0,
        k: 0.05,
        phi: 0.01,
        omega_o: 40.0,
        a_m: 2.0,
        b_m: 10.0,
        b0: None,
        f1a_floor: 1e-6,
        u_min: 0.0,
        u_max: 0.2,
    };
    let x0 = [0.005, 0.0];
    let mut c =
        smc::Controller::new(p, smc::at_rest(x0[0]), Mode::Auto, GuardOptions::default()).unwrap();
    let dt = 1e-3;
    let rec = run_sampled(&plant, x0, dt, 8000, 4, |k, x1, t| {
        let r = if t < 4.5 { 0.01 } else { 0.013 };
        let o = c.step(x1, r, plant.known(x1), if k == 0 { 0.0 } else { dt });
        (o.u, o.signals)
    });
    assert!(rec.iter().all(|(_, _, u, _)| (0.0..=0.2).contains(u)));
    let err = max_abs(
        rec.iter()
            .filter(|(t, ..)| *t > 2.5)
            .map(|(_, x, _, s)| x[0] - s.y_d),
    );
    // The same bound as on the double integrator, once in the layer: φ/λ + |ỹ|.
    let y_tilde = max_abs(
        rec.iter()
            .filter(|(t, ..)| *t > 2.5)
            .map(|(.., s)| s.y_tilde),
    );
    let bound = p.phi / p.lambda + y_tilde;
    eprintln!("SMC on the reactor: max |x1 − y_d| after 2.5 min = {err:.3e}, bound {bound:.3e}");
    assert!(err <= bound, "max |x1 − y_d| = {err} > {bound}");
    // And in the layer throughout the closed-loop phase after the transient.
    let s_max = max_abs(rec.iter().filter(|(t, ..)| *t > 2.5).map(|(.., s)| s.s));
    assert!(s_max <= p.phi * 1.01, "max |s| = {s_max}");
}

#[test]
fn guards_and_validation() {
    let p = params(3.0, 0.05);
    let known = KnownTerms {
        f_1a: -1.0,
        f_1b: 0.0,
        f_2c: 0.0,
    };
    let mut c =
        smc::Controller::new(p, smc::at_rest(0.0), Mode::Auto, GuardOptions::default()).unwrap();
    // A fault before any valid sample: the fallback after the hold, u_min by default.
    for i in 0..12 {
        let o = c.step(f64::NAN, 0.0, known, 0.01);
        assert!(matches!(o.fault, Some(Fault::Measurement(_))));
        assert_eq!(o.consecutive_faults, i + 1);
        assert!(o.u.is_finite());
        assert_eq!(o.fallback_active, i + 1 > 10);
    }
    let o = c.step(0.0, 1.0, known, 0.01);
    assert!(o.fault.is_none());
    let o = c.step(0.0, f64::NAN, known, 0.01);
    assert!(matches!(o.fault, Some(Fault::Command(_))));
    for (q, field) in [
        (Params { lambda: 0.0, ..p }, "lambda"),
        (Params { k: -1.0, ..p }, "k"),
        (Params { phi: 0.0, ..p }, "phi"),
        (
            Params {
                omega_o: f64::NAN,
                ..p
            },
            "omega_o",
        ),
        (
            Params {
                b0: Some(f64::INFINITY),
                ..p
            },
            "b0",
        ),
        (Params { u_min: 200.0, ..p }, "u_min"),
    ] {
        assert_eq!(q.validate().unwrap_err().field, field);
    }
    assert_eq!(
        smc::b0(
            &p,
            &KnownTerms {
                f_1a: -2.0,
                ..known
            }
        ),
        2.0
    );
}
