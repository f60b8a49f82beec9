//! The sampled-data face, `Controller::step`: convergence to the continuous-time equations,
//! boundedness for sample times far above τ_T1, guards against bad samples, and mode switching.

// Test code: its helpers fail by panicking, and it may print what it measured.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
#![allow(clippy::print_stdout, clippy::print_stderr)]

mod common;

use common::{case2, closed_loop, orders, pack, rk4, unpack, zero_init, Reactor, N_CL};
use dzctl_core::{
    Controller, Drive, Fault, FilterPolicy, InitialState, Inputs, KnownTerms, LoopState, Mode,
    Options, Params, N_STATES,
};
use proptest::prelude::*;

fn opts(filters: FilterPolicy) -> Options {
    Options {
        manual_filters: filters,
        ..Options::default()
    }
}

/// `[1.234e-5, …]`
fn fmt_e(v: &[f64]) -> String {
    let parts: Vec<String> = v.iter().map(|x| format!("{x:.3e}")).collect();
    format!("[{}]", parts.join(", "))
}

fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()))
}

// ---------------------------------------------------------------------------------------------
// (a) input held, measurement given: second order in dt
// ---------------------------------------------------------------------------------------------

/// A smooth measured trajectory (mol/L) over the first minutes.
fn x1_meas(t: f64) -> f64 {
    0.005 + 0.01 * t + 0.002 * (3.0 * t).sin()
}

#[test]
fn held_input_converges_at_second_order() {
    let p = case2();
    let plant = Reactor::new(0.0); // only for known(x1)
    let u0 = 0.05;
    let r = 0.01;
    // x̄1(0) = 2ε with θ̂(0) > 0, so the observer crosses into the band (one kink of f_v1 and
    // sat_x1 on the way), T_1f starts away from T_1, the reference model starts at rest at 0.
    let init = InitialState {
        x1_hat: x1_meas(0.0) + 2.0 * p.eps,
        x2_hat: 0.02,
        theta_hat: [0.01, 0.005],
        t1f: 0.0,
        z1: 0.0,
        y_d: 0.0,
    };
    let t_end: f64 = 1.0;
    let drive = Drive::Manual {
        u: u0,
        filters: FilterPolicy::Run,
    };

    // Continuous-time reference: RK4 with h = 1e-5 (h/τ_T1 = 0.01).
    let h = 1e-5;
    let n_ref = (t_end / h).round() as usize;
    let mut y = LoopState::from_initial(&init).to_array();
    let f = |t: f64, yy: &[f64; N_STATES]| {
        let s = LoopState::from_array(yy);
        let x1 = x1_meas(t);
        let inp = Inputs {
            x1,
            r,
            known: plant.known(x1),
        };
        s.evaluate(&p, &inp, drive).0.to_array()
    };
    for i in 0..n_ref {
        y = rk4(f, i as f64 * h, &y, h);
    }
    let reference = y;

    let run = |dt: f64, o: Options| {
        let mut c = Controller::new(p, init, Mode::Manual { u: u0 }, o).unwrap();
        let n = (t_end / dt).round() as usize;
        for k in 0..=n {
            let t = k as f64 * dt;
            let x1 = x1_meas(t);
            let out = c.step(x1, r, plant.known(x1), dt);
            assert!(out.fault.is_none());
            assert_eq!(out.u(), u0);
        }
        max_abs_diff(&c.state().to_array(), &reference)
    };
    // One exponential step per sample: the scheme's own order.
    let single = Options {
        max_substeps: 1,
        ..opts(FilterPolicy::Run)
    };
    let errs: Vec<f64> = [0.02, 0.01, 0.005]
        .iter()
        .map(|&dt| run(dt, single))
        .collect();
    let ord = orders(&errs);
    println!(
        "(a) held input: errors {} for dt = 0.02, 0.01, 0.005; orders {ord:.3?}",
        fmt_e(&errs)
    );
    for o in &ord {
        assert!(*o > 1.7, "order {o:.3} (errors {errs:?})");
    }
    assert!(errs[2] < 1e-4);
    // Sub-steps of at most 10·τ_T1 (the default) make a long sample as accurate as short ones.
    let e_sub = run(0.05, opts(FilterPolicy::Run));
    let e_one = run(0.05, single);
    println!("(a) dt = 0.05: one step {e_one:.3e}, default sub-steps {e_sub:.3e}");
    assert!(e_sub < e_one / 10.0, "{e_sub} vs {e_one}");
}

// ---------------------------------------------------------------------------------------------
// (b) closed loop: first order in dt (the zero-order hold)
// ---------------------------------------------------------------------------------------------

/// Sampled closed loop: the controller is stepped every `dt`, the plant integrated between the
/// samples with the input held. Returns the final plant and controller states.
fn sampled_closed_loop(
    p: &Params,
    plant: &Reactor,
    x0: [f64; 2],
    init: InitialState,
    r: f64,
    dt: f64,
    t_end: f64,
) -> ([f64; 2], LoopState) {
    let mut c = Controller::new(*p, init, Mode::Auto, Options::default()).unwrap();
    let mut x = x0;
    let n = (t_end / dt).round() as usize;
    // plant sub-steps no longer than 2.5e-4 min (τ_v = 0.1 min)
    let sub = ((dt / 2.5e-4).ceil() as usize).max(1);
    for k in 0..=n {
        let t = k as f64 * dt;
        let out = c.step(x[0], r, plant.known(x[0]), dt);
        if k < n {
            plant.advance_held(t, &mut x, out.u(), dt, sub);
        }
    }
    (x, *c.state())
}

#[test]
fn closed_loop_converges_at_first_order() {
    let p = case2();
    let plant = Reactor::new(0.05);
    let r = 0.01;
    let x0 = [0.0, 0.0];
    let init = zero_init();
    let t_end: f64 = 0.5;

    // Continuous-time closed loop, RK4 with h = 1e-5.
    let h = 1e-5;
    let mut y = pack(&x0, &LoopState::from_initial(&init));
    let n_ref = (t_end / h).round() as usize;
    for i in 0..n_ref {
        y = rk4(
            |t, yy: &[f64; N_CL]| closed_loop(&p, &plant, t, yy, r, Drive::Auto).0,
            i as f64 * h,
            &y,
            h,
        );
    }
    let (x_ref, s_ref) = unpack(&y);
    let reference = pack(&x_ref, &s_ref);

    let dts = [4e-3, 2e-3, 1e-3, 5e-4];
    let mut errs = Vec::new();
    for dt in dts {
        let (x, s) = sampled_closed_loop(&p, &plant, x0, init, r, dt, t_end);
        errs.push(max_abs_diff(&pack(&x, &s), &reference));
    }
    let ord = orders(&errs);
    println!(
        "(b) closed loop: final state {}; errors {} for dt = {dts:?}; orders {ord:.3?}",
        fmt_e(&reference),
        fmt_e(&errs)
    );
    for w in errs.windows(2) {
        assert!(w[1] < w[0], "errors not decreasing: {errs:?}");
    }
    for o in &ord {
        assert!(*o > 0.8, "order {o:.3} (errors {errs:?})");
    }
}

// ---------------------------------------------------------------------------------------------
// (c) sample times far above τ_T1
// ---------------------------------------------------------------------------------------------

#[test]
fn bounded_for_sample_times_far_above_tau_t1() {
    let p = case2();
    let plant = Reactor::new(0.05);
    let t_end: f64 = 10.0;
    // r steps from 0.01 to 0.013 at t = 5 min, as in Section 5's first case.
    let r_of = |t: f64| if t < 5.0 { 0.01 } else { 0.013 };
    for dt in [0.01, 0.05, 0.2] {
        let mut c = Controller::new(p, zero_init(), Mode::Auto, Options::default()).unwrap();
        let mut x = [0.0, 0.0];
        let n = (t_end / dt).round() as usize;
        let sub = ((dt / 2.5e-4f64).ceil() as usize).max(1);
        let mut worst_t1f = 0.0f64;
        let mut last = None;
        for k in 0..=n {
            let t = k as f64 * dt;
            let out = c.step(x[0], r_of(t), plant.known(x[0]), dt);
            assert!(out.fault.is_none(), "dt = {dt}, t = {t}: {:?}", out.fault);
            assert!(
                c.state().is_finite(),
                "dt = {dt}: state not finite at t = {t}"
            );
            let u = out.u();
            assert!(
                u.is_finite() && u >= p.u_min && u <= p.u_max,
                "dt = {dt}: u = {u}"
            );
            let sig = out.signals;
            assert!(sig.u_nc.is_finite() && sig.t1.is_finite() && sig.x2df.is_finite());
            if k > 0 {
                worst_t1f = worst_t1f.max((sig.t1f - sig.t1).abs() / sig.t1);
            }
            last = Some((t, sig, x));
            plant.advance_held(t, &mut x, u, dt, sub);
        }
        let (t, sig, xe) = last.unwrap();
        println!(
            "(c) dt = {dt}: max |T1f - T1|/T1 = {worst_t1f:.3e}; at t = {t}: x1 = {:.5}, \
             x̂1 = {:.5}, y_d = {:.5}, e1 = {:.3e}, u = {:.4}",
            xe[0], sig.x1_hat, sig.y_d, sig.e1, sig.u
        );
        // The fast filter settles within each sample: T_1f tracks T_1. Measured 7.8e-3,
        // 5.6e-3, 2.7e-3 for dt = 0.01, 0.05, 0.2.
        assert!(
            worst_t1f < 0.02,
            "dt = {dt}: T1f far from T1 ({worst_t1f:.3e})"
        );
    }
}

/// Forward Euler of the same continuous-time law (`LoopState::evaluate` × dt) at dt = 0.01 min:
/// the T_1f equation alone has the amplification factor 1 − dt/τ_T1 = −9, so it diverges. This is
/// why `Controller::step` uses an exponential integrator.
#[test]
fn forward_euler_of_the_continuous_law_blows_up() {
    let p = case2();
    let plant = Reactor::new(0.05);
    let dt = 0.01;
    let r = 0.01;
    let mut s = LoopState::from_initial(&zero_init());
    let mut x = [0.0, 0.0];
    let mut blew_up_at = None;
    for k in 0..200 {
        let t = k as f64 * dt;
        let inp = Inputs {
            x1: x[0],
            r,
            known: plant.known(x[0]),
        };
        let (d, sig) = s.evaluate(&p, &inp, Drive::Auto);
        let mut a = s.to_array();
        let da = d.to_array();
        for i in 0..N_STATES {
            a[i] += dt * da[i];
        }
        s = LoopState::from_array(&a);
        if !s.is_finite() || s.t1f.abs() > 1e6 {
            blew_up_at = Some((k, s.t1f));
            break;
        }
        plant.advance_held(t, &mut x, sig.u, dt, 40);
    }
    println!("(c) forward Euler at dt = {dt}: blew up at {blew_up_at:?}");
    let (k, _) = blew_up_at.expect("forward Euler did not blow up");
    // |−9|^k growth from T_1 ≈ 0.013: 1e6 is passed within ≈ 10 steps (measured: step 8).
    assert!(k < 30);
}

// ---------------------------------------------------------------------------------------------
// (d) guards
// ---------------------------------------------------------------------------------------------

fn good_known(x1: f64) -> KnownTerms {
    Reactor::new(0.0).known(x1)
}

/// A controller in auto mode after a few valid samples of the closed loop, with the input it
/// applies now and the plant's x1.
fn warmed(opts: Options) -> (Controller, f64, f64) {
    let p = case2();
    let plant = Reactor::new(0.05);
    let mut c = Controller::new(p, zero_init(), Mode::Auto, opts).unwrap();
    let mut x = [0.0, 0.0];
    let dt = 0.01;
    let mut u = f64::NAN;
    for k in 0..60 {
        let out = c.step(x[0], 0.01, plant.known(x[0]), dt);
        u = out.u();
        plant.advance_held(k as f64 * dt, &mut x, u, dt, 10);
    }
    (c, u, x[0])
}

#[test]
fn each_bad_input_is_a_named_fault_and_holds_u() {
    let (base, u_last, x1) = warmed(Options::default());
    let p = *base.params();
    assert!(
        u_last > p.u_min && u_last < p.u_max,
        "warm-up u = {u_last} not strictly inside"
    );
    let k = good_known(x1);
    type Check = fn(&Fault) -> bool;
    let cases: Vec<(&str, f64, f64, KnownTerms, f64, Check)> = vec![
        (
            "x1 NaN",
            f64::NAN,
            0.01,
            k,
            0.01,
            |f| matches!(f, Fault::Measurement(v) if v.is_nan()),
        ),
        ("x1 +inf", f64::INFINITY, 0.01, k, 0.01, |f| {
            *f == Fault::Measurement(f64::INFINITY)
        }),
        ("x1 -inf", f64::NEG_INFINITY, 0.01, k, 0.01, |f| {
            *f == Fault::Measurement(f64::NEG_INFINITY)
        }),
        (
            "r NaN",
            x1,
            f64::NAN,
            k,
            0.01,
            |f| matches!(f, Fault::Command(v) if v.is_nan()),
        ),
        ("r inf", x1, f64::INFINITY, k, 0.01, |f| {
            *f == Fault::Command(f64::INFINITY)
        }),
        (
            "f_1a NaN",
            x1,
            0.01,
            KnownTerms {
                f_1a: f64::NAN,
                ..k
            },
            0.01,
            |f| matches!(f, Fault::KnownTerm { field: "f_1a", value } if value.is_nan()),
        ),
        (
            "f_1b inf",
            x1,
            0.01,
            KnownTerms {
                f_1b: f64::INFINITY,
                ..k
            },
            0.01,
            |f| {
                *f == Fault::KnownTerm {
                    field: "f_1b",
                    value: f64::INFINITY,
                }
            },
        ),
        (
            "f_2c -inf",
            x1,
            0.01,
            KnownTerms {
                f_2c: f64::NEG_INFINITY,
                ..k
            },
            0.01,
            |f| {
                *f == Fault::KnownTerm {
                    field: "f_2c",
                    value: f64::NEG_INFINITY,
                }
            },
        ),
        ("dt negative", x1, 0.01, k, -0.01, |f| {
            *f == Fault::SampleTime(-0.01)
        }),
        (
            "dt NaN",
            x1,
            0.01,
            k,
            f64::NAN,
            |f| matches!(f, Fault::SampleTime(v) if v.is_nan()),
        ),
        ("dt inf", x1, 0.01, k, f64::INFINITY, |f| {
            *f == Fault::SampleTime(f64::INFINITY)
        }),
    ];
    for (name, x1, r, known, dt, check) in cases {
        let mut c = base.clone();
        let before = *c.state();
        let out = c.step(x1, r, known, dt);
        let fault = out.fault.unwrap_or_else(|| panic!("{name}: no fault"));
        assert!(check(&fault), "{name}: wrong fault {fault:?}");
        assert_eq!(out.u(), u_last, "{name}: u not held");
        assert!(out.u().is_finite() && out.u() >= p.u_min && out.u() <= p.u_max);
        assert_eq!(*c.state(), before, "{name}: state changed");
        assert_eq!(out.consecutive_faults, 1);
        assert!(!out.fallback_active);
        let text = format!("{fault}");
        let needle = match fault {
            Fault::Measurement(_) => "x1",
            Fault::Command(_) => "r =",
            Fault::KnownTerm { field, .. } => field,
            Fault::SampleTime(_) => "dt",
            _ => unreachable!(),
        };
        assert!(
            text.contains(needle),
            "{name}: message {text:?} does not name {needle}"
        );
        println!("(d) {name}: {text}");
    }
}

#[test]
fn fallback_after_hold_samples_then_recovery() {
    let opts = Options {
        fault_hold_samples: 3,
        fault_fallback_u: Some(0.05),
        ..Options::default()
    };
    let (mut c, u_last, x1) = warmed(opts);
    assert_ne!(u_last, 0.05);
    let before = *c.state();
    let dt = 0.01;
    for i in 1..=6u32 {
        let out = c.step(f64::NAN, 0.01, good_known(x1), dt);
        assert_eq!(out.consecutive_faults, i);
        assert_eq!(*c.state(), before);
        if i <= 3 {
            assert!(!out.fallback_active);
            assert_eq!(out.u(), u_last, "fault {i}: u not held");
        } else {
            assert!(out.fallback_active, "fault {i}: fallback not active");
            assert_eq!(out.u(), 0.05, "fault {i}: fallback u not applied");
        }
    }
    let out = c.step(x1, 0.01, good_known(x1), dt);
    assert!(out.fault.is_none() && out.consecutive_faults == 0 && !out.fallback_active);
    assert_ne!(*c.state(), before, "state not integrated after recovery");
    println!(
        "(d) fallback: held u = {u_last:.5} for 3 faults, then 0.05; recovered u = {:.5}",
        out.u()
    );
}

/// The time of the faulty samples is integrated at the next valid one: the state equals that of
/// a twin that saw one valid sample after the same total time, and differs from one that
/// integrated only the last interval.
#[test]
fn accumulated_time_is_integrated_on_recovery() {
    let (base, _, x1) = warmed(Options::default());
    let dt = 0.01;
    let mut a = base.clone();
    let mut pending = 0.0;
    for _ in 0..3 {
        assert!(a.step(x1, f64::NAN, good_known(x1), dt).fault.is_some());
        pending += dt;
    }
    let out_a = a.step(x1, 0.01, good_known(x1), dt);
    assert!(out_a.fault.is_none());
    let mut b = base.clone();
    b.step(x1, 0.01, good_known(x1), pending + dt);
    let mut c = base.clone();
    c.step(x1, 0.01, good_known(x1), dt);
    let (sa, sb, sc) = (
        a.state().to_array(),
        b.state().to_array(),
        c.state().to_array(),
    );
    println!(
        "(d) recovery: |A − B| = {:.3e}, |A − C| = {:.3e}",
        max_abs_diff(&sa, &sb),
        max_abs_diff(&sa, &sc)
    );
    assert!(max_abs_diff(&sa, &sb) <= 1e-15);
    assert!(max_abs_diff(&sa, &sc) > 1e-6);
}

/// After a fallback the gap since the last valid sample holds two inputs: the held u, then the
/// fallback. The observer must integrate the input the plant actually received (Assumption 4:
/// u is known). x̂2 obeys dx̂2/dt = −a_2 x̂2 + b_m u + f_2c, which the exponential integrator
/// solves exactly for a piecewise-constant u, so x̂2 after recovery has a closed form.
#[test]
fn recovery_after_fallback_integrates_the_applied_inputs() {
    let opts = Options {
        fault_hold_samples: 3,
        fault_fallback_u: Some(0.15),
        ..Options::default()
    };
    let (mut c, u_last, x1) = warmed(opts);
    let p = *c.params();
    let x2_0 = c.state().observer.x2_hat;
    let dt = 0.01;
    let mut applied = vec![u_last]; // over [t_k, t_k+1]
    for _ in 0..6 {
        let out = c.step(f64::NAN, 0.01, good_known(x1), dt);
        applied.push(out.u());
    }
    // each output applies until the next sample: the gap up to the recovery is 7 intervals
    assert_eq!(
        applied,
        vec![u_last, u_last, u_last, u_last, 0.15, 0.15, 0.15]
    );
    let out = c.step(x1, 0.01, good_known(x1), dt);
    assert!(out.fault.is_none());
    let a = p.a_2;
    let mut exact = x2_0;
    for u in &applied {
        let e = (-a * dt).exp();
        exact = e * exact + p.b_m / a * u * (1.0 - e);
    }
    let got = c.state().observer.x2_hat;
    let wrong = {
        let e = (-a * 7.0 * dt).exp();
        e * x2_0 + p.b_m / a * 0.15 * (1.0 - e)
    };
    println!(
        "(d) recovery after fallback: x̂2 = {got:.6e}, exact for the applied inputs {exact:.6e}, \
         with the fallback over the whole gap {wrong:.6e}"
    );
    assert!((got - exact).abs() < 1e-12, "x̂2 = {got}, expected {exact}");
}

/// The same with the mode changed during a fault sequence: each manual input applies from the
/// faulty sample at which it was output.
#[test]
fn recovery_after_mode_changes_during_faults() {
    let (mut c, u_last, x1) = warmed(Options::default());
    let p = *c.params();
    let x2_0 = c.state().observer.x2_hat;
    let dt = 0.01;
    let mut applied = vec![u_last];
    for u in [0.1, 0.1, 0.02, 0.2] {
        c.set_mode(Mode::Manual { u }).unwrap();
        let out = c.step(x1, f64::NAN, good_known(x1), dt);
        assert_eq!(out.u(), u);
        applied.push(u);
    }
    let out = c.step(x1, 0.01, good_known(x1), dt);
    assert!(out.fault.is_none());
    let a = p.a_2;
    let mut exact = x2_0;
    for u in &applied {
        let e = (-a * dt).exp();
        exact = e * exact + p.b_m / a * u * (1.0 - e);
    }
    let got = c.state().observer.x2_hat;
    println!("(d) recovery after mode changes: x̂2 = {got:.6e}, exact {exact:.6e}");
    assert!((got - exact).abs() < 1e-12, "x̂2 = {got}, expected {exact}");
}

#[test]
fn manual_mode_faults_keep_the_manual_input() {
    let mut c = Controller::new(
        case2(),
        zero_init(),
        Mode::Manual { u: 0.07 },
        Options::default(),
    )
    .unwrap();
    c.step(0.0, 0.01, good_known(0.0), 0.01);
    for _ in 0..25 {
        let out = c.step(f64::NAN, 0.01, good_known(0.0), 0.01);
        assert_eq!(out.u(), 0.07);
        assert!(!out.fallback_active);
    }
}

#[test]
fn f1a_zero_or_wrong_sign_is_clamped_not_nan() {
    for f_1a in [0.0, 0.5, -1e-9] {
        let (mut c, _, x1) = warmed(Options::default());
        let p = *c.params();
        for _ in 0..50 {
            let out = c.step(
                x1,
                0.01,
                KnownTerms {
                    f_1a,
                    f_1b: 0.0,
                    f_2c: 0.0,
                },
                0.01,
            );
            assert!(out.fault.is_none(), "f_1a = {f_1a}: {:?}", out.fault);
            assert!(out.signals.f1a_clamped, "f_1a = {f_1a}: not flagged");
            let u = out.u();
            assert!(u.is_finite() && u >= p.u_min && u <= p.u_max);
            assert!(out.signals.t1.is_finite() && out.signals.u_nc.is_finite());
            assert!(c.state().is_finite());
        }
    }
    // the proper sign is not flagged
    let (mut c, _, x1) = warmed(Options::default());
    assert!(!c.step(x1, 0.01, good_known(x1), 0.01).signals.f1a_clamped);
}

fn wild() -> impl Strategy<Value = f64> {
    prop_oneof![
        4 => -0.05f64..0.5,
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(f64::NEG_INFINITY),
        1 => Just(1e300),
        1 => Just(-1e300),
        1 => any::<f64>(),
    ]
}

fn wild_dt() -> impl Strategy<Value = f64> {
    prop_oneof![
        6 => 1e-4f64..0.5,
        1 => Just(0.0),
        1 => Just(-0.01),
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(1e300),
        1 => 0.5f64..1e6,
    ]
}

fn wild_f1a() -> impl Strategy<Value = f64> {
    prop_oneof![6 => -3.0f64..-0.1, 3 => wild()]
}

#[derive(Clone, Debug)]
struct Sample {
    x1: f64,
    r: f64,
    known: KnownTerms,
    dt: f64,
    manual: Option<f64>,
}

fn sample() -> impl Strategy<Value = Sample> {
    (
        wild(),
        wild(),
        wild_f1a(),
        wild(),
        wild(),
        wild_dt(),
        prop::option::weighted(0.1, 0.0f64..=0.2),
    )
        .prop_map(|(x1, r, f_1a, f_1b, f_2c, dt, manual)| Sample {
            x1,
            r,
            known: KnownTerms { f_1a, f_1b, f_2c },
            dt,
            manual,
        })
}

proptest! {
    // No regression file (this crate's tests own only `tests/*.rs`); the failures found so far
    // are kept as the explicit test `bumpless_start_cannot_store_a_non_finite_state`.
    #![proptest_config(ProptestConfig { cases: 256, failure_persistence: None, ..ProptestConfig::default() })]

    /// Whatever the samples (NaN, ±inf, huge values, negative or huge dt, mode switches), the
    /// output is finite and within [u_min, u_max].
    #[test]
    fn u_always_finite_and_within_limits(seq in prop::collection::vec(sample(), 1..60)) {
        let p = case2();
        let mut c = Controller::new(p, zero_init(), Mode::Auto, Options::default()).unwrap();
        for s in &seq {
            match s.manual {
                Some(u) => c.set_mode(Mode::Manual { u }).unwrap(),
                None => c.set_mode(Mode::Auto).unwrap(),
            }
            let out = c.step(s.x1, s.r, s.known, s.dt);
            let u = out.u();
            prop_assert!(u.is_finite() && u >= p.u_min && u <= p.u_max, "u = {} after {:?}", u, s);
            prop_assert!(c.state().is_finite(), "state not finite after {:?}", s);
            prop_assert_eq!(out.fault.is_some(), out.consecutive_faults > 0);
        }
    }
}

fn guard_options() -> impl Strategy<Value = Options> {
    (
        prop::option::of((-0.1f64..0.05, 0.1f64..1.0)),
        prop::option::of(0.01f64..10.0),
        2u32..8,
        prop::option::of((-0.1f64..0.005, 0.02f64..1.0)),
        prop::option::of(1e-3f64..1.0),
        prop::option::of((1e-4f64..1.0, 1e-4f64..1.0)),
    )
        .prop_map(|(x1_range, x1_max_rate, n, r_range, max_dt, th)| Options {
            x1_range,
            x1_max_rate,
            x1_reanchor_samples: n,
            r_range,
            max_dt,
            theta_max: th.map(|(a, b)| [a, b]),
            ..Options::default()
        })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, failure_persistence: None, ..ProptestConfig::default() })]

    /// The same with plausibility guards on: u finite and within the limits, θ̂ within its
    /// projection box, every rejected sample a fault that leaves the state untouched.
    #[test]
    fn guarded_u_always_finite_and_within_limits(
        opts in guard_options(),
        seq in prop::collection::vec(sample(), 1..60),
    ) {
        let p = case2();
        let mut c = Controller::new(p, zero_init(), Mode::Auto, opts).unwrap();
        for s in &seq {
            match s.manual {
                Some(u) => c.set_mode(Mode::Manual { u }).unwrap(),
                None => c.set_mode(Mode::Auto).unwrap(),
            }
            let before = *c.state();
            let out = c.step(s.x1, s.r, s.known, s.dt);
            let u = out.u();
            prop_assert!(u.is_finite() && u >= p.u_min && u <= p.u_max, "u = {} after {:?}", u, s);
            prop_assert!(c.state().is_finite(), "state not finite after {:?}", s);
            prop_assert_eq!(out.fault.is_some(), out.consecutive_faults > 0);
            if let Some(m) = opts.theta_max {
                let th = c.state().observer.theta_hat;
                prop_assert!(th[0] <= m[0] && th[1] <= m[1], "θ̂ = {:?} above {:?}", th, m);
            }
            if matches!(
                out.fault,
                Some(Fault::OutOfRange { .. } | Fault::Rate { .. } | Fault::SampleTimeTooLong { .. })
            ) {
                prop_assert_eq!(*c.state(), before, "state changed by a rejected sample");
            }
        }
    }
}

/// Found by `u_always_finite_and_within_limits` (shrunk): an auto sample with a huge known drift
/// followed, after a huge dt, by a manual sample with `FilterPolicy::Hold` and f_1a = 0. The
/// integration stays finite (θ̂2 ≈ 7.5e305), but the bumpless restart sets T_1f = T_1, and T_1
/// divides by the floor of −f_1a (1e-6): T_1 = +inf. The finiteness check ran before that
/// restart, so the controller stored T_1f = inf and every later sample was a `Fault::State`:
/// the controller never recovered. Now the restart is checked too.
#[test]
fn bumpless_start_cannot_store_a_non_finite_state() {
    let mut c = Controller::new(case2(), zero_init(), Mode::Auto, Options::default()).unwrap();
    let before = {
        let out = c.step(
            0.0,
            0.0,
            KnownTerms {
                f_1a: -0.1,
                f_1b: 1e300,
                f_2c: 0.0,
            },
            1e300,
        );
        assert!(out.fault.is_none());
        *c.state()
    };
    c.set_mode(Mode::Manual { u: 0.0 }).unwrap();
    let out = c.step(
        0.0,
        1e300,
        KnownTerms {
            f_1a: 0.0,
            f_1b: 0.0,
            f_2c: 0.0,
        },
        315006.2238521785,
    );
    println!(
        "(d) huge sample in manual/hold: fault {:?}, t1f {}",
        out.fault,
        c.state().t1f
    );
    assert!(
        c.state().is_finite(),
        "non-finite state stored: {:?}",
        c.state()
    );
    assert_eq!(out.fault, Some(Fault::State));
    assert_eq!(*c.state(), before);
    assert_eq!(out.u(), 0.0);
    // and the controller recovers at the next sane sample
    let out = c.step(0.0, 0.01, good_known(0.0), 0.01);
    assert!(out.fault.is_none(), "{:?}", out.fault);
    assert!(c.state().is_finite());
}

// ---------------------------------------------------------------------------------------------
// (e) manual → auto
// ---------------------------------------------------------------------------------------------

#[test]
fn manual_hold_starts_bumpless() {
    let p = case2();
    let plant = Reactor::new(0.05);
    let mut c = Controller::new(
        p,
        zero_init(),
        Mode::Manual { u: 0.005 },
        opts(FilterPolicy::Hold),
    )
    .unwrap();
    let mut x = [0.005, 0.0];
    let dt = 0.01;
    let mut t = 0.0;
    let mut last = None;
    for _ in 0..200 {
        let out = c.step(x[0], 0.01, plant.known(x[0]), dt);
        let st = c.state();
        // reference at rest at x̂1 at every manual sample, T_1f = T_1
        assert_eq!(st.reference.z1, st.observer.x1_hat);
        assert_eq!(st.reference.y_d, st.observer.x1_hat);
        assert_eq!(out.signals.e1, 0.0);
        assert_eq!(out.signals.yd_dot, 0.0);
        assert!((out.signals.t1f - out.signals.t1).abs() <= 1e-15 * out.signals.t1);
        assert_eq!(out.u(), 0.005);
        plant.advance_held(t, &mut x, out.u(), dt, 40);
        t += dt;
        last = Some(out);
    }
    let last = last.unwrap();
    c.set_mode(Mode::Auto).unwrap();
    let out = c.step(x[0], 0.01, plant.known(x[0]), dt);
    println!(
        "(e) hold: at the switch x̂1 = {:.5} (x1 = {:.5}); first auto sample e1 = {:.3e}, \
         |T1f - T1| = {:.3e}",
        last.signals.x1_hat,
        last.signals.x1,
        out.signals.e1,
        (out.signals.t1f - out.signals.t1).abs()
    );
    assert_eq!(out.mode, Mode::Auto);
    // The last interval was driven in manual mode with the filters held: the first automatic
    // sample starts them at rest (e1 = 0, ẏ_d = 0, T1f = T1), as the module docs promise.
    assert_eq!(out.signals.e1, 0.0);
    assert_eq!(out.signals.yd_dot, 0.0);
    assert!((out.signals.t1f - out.signals.t1).abs() <= 1e-15 * out.signals.t1);
    // and from the next sample on the filters run
    let out2 = c.step(x[0], 0.01, plant.known(x[0]), dt);
    assert!(out2.signals.yd_dot != 0.0);
}

#[test]
fn manual_run_reference_follows_command() {
    let p = case2();
    let plant = Reactor::new(0.05);
    let mut c = Controller::new(
        p,
        zero_init(),
        Mode::Manual { u: 0.005 },
        opts(FilterPolicy::Run),
    )
    .unwrap();
    let mut x = [0.005, 0.0];
    let dt = 0.01;
    let r = 0.01;
    let yd_exact = |t: f64| r * (1.0 - (1.0 + p.a_m * t) * (-p.a_m * t).exp());
    let mut worst = 0.0f64;
    let n = 200;
    for k in 0..=n {
        let t = k as f64 * dt;
        if k == n / 2 {
            c.set_mode(Mode::Auto).unwrap();
        }
        let out = c.step(x[0], r, plant.known(x[0]), dt);
        worst = worst.max((out.signals.y_d - yd_exact(t)).abs());
        plant.advance_held(t, &mut x, out.u(), dt, 40);
    }
    println!(
        "(e) run: max |y_d − r(1 − (1 + a t) e^(−a t))| = {worst:.3e} over 2 min (switch at 1 min)"
    );
    assert!(worst < 1e-15);
    assert!((c.state().reference.y_d - r).abs() < 0.1 * r);
}
