//! The controller in the field: plausibility guards of [`Options`] (measurement range and rate,
//! command range, longest sample time, projection of θ̂) against one bad sample in the sampled
//! closed loop of the paper's second case, and how the loop recovers.
//!
//! `cargo test -p dzctl-core --release --test field -- --nocapture` prints the numbers quoted in
//! docs/RELIABILITY.md ("The controller in the field").

// Test code: its helpers fail by panicking, and it may print what it measured.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
#![allow(clippy::print_stdout, clippy::print_stderr)]

mod common;

use common::{case2, zero_init, Reactor};
use dzctl_core::{Controller, Fault, FilterPolicy, Mode, Options, ParamErrorKind};

/// Sample time (min): the output step of the paper-case2 scenario.
const DT: f64 = 0.001;
/// Horizon (min).
const T_END: f64 = 12.0;
/// The loop closes here (min), after the open-loop phase of the second case (u = 0).
const T_CLOSE: f64 = 2.0;
/// Sample index of the injected bad sample (t = 5 min, during the rise of the command).
const K_BAD: usize = 5000;

/// A command like that of the second case: from 0.002 to 0.012 mol/L, a smooth (C¹) ramp over
/// [2, 10] min.
fn command(t: f64) -> f64 {
    let s = ((t - 2.0) / 8.0).clamp(0.0, 1.0);
    0.002 + 0.010 * s * s * (3.0 - 2.0 * s)
}

/// Plausibility guards for the reactor: C_b is a concentration that cannot exceed the influent
/// base (3·1.08 mol/L), and it moves at most `(C_bi − C_b)·Q_b,max/v ≈ 0.33 mol/L/min`; the
/// command lies in the same range; samples are 1 ms apart; θ̂ bounded by 1 (the true bounds μ̄
/// of the modelling errors are far below it here).
fn guards() -> Options {
    Options {
        manual_filters: FilterPolicy::Hold,
        x1_range: Some((-0.01, 3.5)),
        x1_max_rate: Some(5.0),
        r_range: Some((0.0, 3.5)),
        max_dt: Some(0.1),
        theta_max: Some([1.0, 1.0]),
        ..Options::default()
    }
}

fn off() -> Options {
    Options {
        manual_filters: FilterPolicy::Hold,
        ..Options::default()
    }
}

/// What is fed to the controller at sample `k` instead of the truth.
#[derive(Clone, Copy, Debug)]
enum Bad {
    None,
    X1(f64),
    R(f64),
    Dt(f64),
}

#[derive(Clone, Debug)]
struct Run {
    u: Vec<f64>,
    x1: Vec<f64>,
    theta: Vec<[f64; 2]>,
    /// x̂1 − x1 (the observer error x̄1).
    x1_bar: Vec<f64>,
    faults: Vec<Option<Fault>>,
}

impl Run {
    /// Samples after K_BAD until |x̄1| ≤ ε (back in the observer's dead zone); `None` if never.
    fn x1_bar_back(&self) -> Option<usize> {
        let eps = case2().eps;
        self.x1_bar[K_BAD + 1..]
            .iter()
            .position(|v| v.abs() <= eps)
            .map(|k| k + 1)
    }
}

/// The sampled closed loop: reactor of eq. (98) with constant volume and A_cbi = 0.08, open loop
/// at u = 0 until T_CLOSE (bumpless start), then auto; the plant integrated by RK4 with the input
/// held. At sample `K_BAD` the controller is given `bad` instead of the true value.
fn run(opts: Options, bad: Bad) -> Run {
    let p = case2();
    let plant = Reactor::new(0.08);
    let mut c = Controller::new(p, zero_init(), Mode::Manual { u: 0.0 }, opts).unwrap();
    let mut x = [0.0, 0.0];
    let n = (T_END / DT).round() as usize;
    let mut out = Run {
        u: Vec::with_capacity(n + 1),
        x1: Vec::with_capacity(n + 1),
        theta: Vec::with_capacity(n + 1),
        x1_bar: Vec::with_capacity(n + 1),
        faults: Vec::with_capacity(n + 1),
    };
    for k in 0..=n {
        let t = k as f64 * DT;
        if t >= T_CLOSE - 1e-12 && c.mode() != Mode::Auto {
            c.set_mode(Mode::Auto).unwrap();
        }
        let (mut x1, mut r, mut dt) = (x[0], command(t), if k == 0 { 0.0 } else { DT });
        if k == K_BAD {
            match bad {
                Bad::None => {}
                Bad::X1(v) => x1 = v,
                Bad::R(v) => r = v,
                Bad::Dt(v) => dt = v,
            }
        }
        let o = c.step(x1, r, plant.known(x1), dt);
        let u = o.u();
        assert!(
            u.is_finite() && u >= p.u_min && u <= p.u_max,
            "u = {u} at {k}"
        );
        out.u.push(u);
        out.x1.push(x[0]);
        out.theta.push(c.state().observer.theta_hat);
        out.x1_bar.push(c.state().observer.x1_hat - x[0]);
        out.faults.push(o.fault);
        if k < n {
            plant.advance_held(t, &mut x, u, DT, 4);
        }
    }
    out
}

/// How far `run` strays from `clean` after the bad sample, and for how long.
#[derive(Debug)]
struct Deviation {
    /// max |u − u_clean| over the samples from K_BAD on (L/min).
    u_max: f64,
    /// max |x1 − x1_clean| (mol/L).
    x1_max: f64,
    /// max |θ̂ − θ̂_clean| over both components, and at the end.
    theta_max: f64,
    theta_end: f64,
    /// Samples from K_BAD until |u − u_clean| stays within 1e-3·(u_max − u_min) and |x1 −
    /// x1_clean| within 1e-5 mol/L for the rest of the run; `None` if it never does.
    recover: Option<usize>,
    /// Samples from K_BAD on with |u − u_clean| above that tolerance.
    off_samples: usize,
}

fn deviation(run: &Run, clean: &Run) -> Deviation {
    let p = case2();
    let tol_u = 1e-3 * (p.u_max - p.u_min);
    let tol_x = 1e-5;
    let n = run.u.len();
    let mut d = Deviation {
        u_max: 0.0,
        x1_max: 0.0,
        theta_max: 0.0,
        theta_end: 0.0,
        recover: None,
        off_samples: 0,
    };
    let mut last_bad = None;
    for k in K_BAD..n {
        let du = (run.u[k] - clean.u[k]).abs();
        let dx = (run.x1[k] - clean.x1[k]).abs();
        let dth = (run.theta[k][0] - clean.theta[k][0])
            .abs()
            .max((run.theta[k][1] - clean.theta[k][1]).abs());
        d.u_max = d.u_max.max(du);
        d.x1_max = d.x1_max.max(dx);
        d.theta_max = d.theta_max.max(dth);
        d.theta_end = dth;
        if du > tol_u {
            d.off_samples += 1;
        }
        if du > tol_u || dx > tol_x {
            last_bad = Some(k);
        }
    }
    d.recover = match last_bad {
        None => Some(0),
        Some(k) if k + 1 < n => Some(k + 1 - K_BAD),
        Some(_) => None,
    };
    d
}

fn report(name: &str, d: &Deviation, run: &Run) {
    println!(
        "{name}: fault at K_BAD = {:?}; max|du| = {:.3e} L/min, {} samples off by > 2e-4; \
         max|dx1| = {:.3e} mol/L; max|dθ̂| = {:.3e}, at the end {:.3e}; θ̂(end) = [{:.4e}, {:.4e}]; \
         recovered after {:?} samples",
        run.faults[K_BAD],
        d.u_max,
        d.off_samples,
        d.x1_max,
        d.theta_max,
        d.theta_end,
        run.theta.last().unwrap()[0],
        run.theta.last().unwrap()[1],
        d.recover
    );
}

/// Guards that are never triggered change nothing: the clean run is bit for bit the same with
/// and without them (the paper's scenarios run with them off).
#[test]
fn untriggered_guards_change_nothing() {
    let clean = run(off(), Bad::None);
    let guarded = run(guards(), Bad::None);
    assert!(guarded.faults.iter().all(Option::is_none));
    assert_eq!(clean.u, guarded.u, "u differs");
    assert_eq!(clean.theta, guarded.theta, "θ̂ differs");
    let th = clean.theta.last().unwrap();
    println!(
        "clean: θ̂(end) = [{:.4e}, {:.4e}], x1(end) = {:.5} mol/L, r(end) = {:.5}",
        th[0],
        th[1],
        clean.x1.last().unwrap(),
        command(T_END)
    );
    assert!(th[0] < 1.0 && th[1] < 1.0, "θ_max = 1 would be active");
}

/// One finite outlier `x1 = 1e10`: without guards θ̂ explodes and never comes back (eq. 54 only
/// increases it) and u is off for thousands of samples; with the range guard the sample is a
/// named fault, the state is untouched, u is held one sample, and the loop is back on the clean
/// trajectory within a few samples.
#[test]
fn one_measurement_outlier() {
    let clean = run(off(), Bad::None);
    let unguarded = run(off(), Bad::X1(1e10));
    let guarded = run(guards(), Bad::X1(1e10));
    let du = deviation(&unguarded, &clean);
    let dg = deviation(&guarded, &clean);
    report("x1 = 1e10, guards off", &du, &unguarded);
    report("x1 = 1e10, guards on ", &dg, &guarded);
    // the issue, reproduced without guards
    assert!(unguarded.faults[K_BAD].is_none());
    assert!(du.theta_end > 1e10 && du.off_samples > 1000, "{du:?}");
    // fixed with them
    assert_eq!(
        guarded.faults[K_BAD],
        Some(Fault::OutOfRange {
            field: "x1",
            value: 1e10,
            min: -0.01,
            max: 3.5
        })
    );
    assert_eq!(guarded.u[K_BAD], guarded.u[K_BAD - 1], "u not held");
    assert!(guarded.faults[K_BAD + 1..].iter().all(Option::is_none));
    assert!(dg.theta_max < 1e-6, "{dg:?}");
    assert!(dg.recover.is_some_and(|k| k <= 5), "{dg:?}");
    assert!(dg.x1_max < 1e-5, "{dg:?}");
}

/// The same outlier inside the range (x1 = 3, a plausible concentration but 0.3 mol/L above the
/// truth): only the rate guard sees it.
#[test]
fn outlier_within_range_is_caught_by_the_rate_guard() {
    let clean = run(off(), Bad::None);
    let o = Options {
        x1_range: None,
        ..guards()
    };
    let guarded = run(o, Bad::X1(3.0));
    let unguarded = run(off(), Bad::X1(3.0));
    let dg = deviation(&guarded, &clean);
    let du = deviation(&unguarded, &clean);
    report("x1 = 3 (in range), guards off", &du, &unguarded);
    report("x1 = 3 (in range), rate guard", &dg, &guarded);
    assert!(
        matches!(guarded.faults[K_BAD], Some(Fault::Rate { value, .. }) if value == 3.0),
        "{:?}",
        guarded.faults[K_BAD]
    );
    assert!(dg.recover.is_some_and(|k| k <= 5), "{dg:?}");
    assert!(
        du.off_samples > 10 * dg.off_samples.max(1),
        "{du:?} vs {dg:?}"
    );
}

/// Projection alone (no measurement guard): the outlier gets through; θ̂ stays at its bound
/// instead of 1e30, but the loop does not recover within the run, because the outlier also threw
/// x̂1 to ~3e23 and outside the dead zone x̂1 returns only at about the observer's outer rate
/// (measured 0.23 /min; `k_o + f_1a²/(4a_2) ≈ 0.26 /min`, eq. 48). Projection bounds the damage to
/// θ̂; only a measurement guard keeps the sample out of the observer.
#[test]
fn projection_alone_bounds_theta_but_not_x1_hat() {
    let clean = run(off(), Bad::None);
    let o = Options {
        theta_max: Some([0.01, 0.01]),
        ..off()
    };
    let projected = run(o, Bad::X1(1e10));
    let d = deviation(&projected, &clean);
    report("x1 = 1e10, projection only (θ_max = 0.01)", &d, &projected);
    let th = *projected.theta.last().unwrap();
    assert_eq!(th, [0.01, 0.01]);
    let unguarded = run(off(), Bad::X1(1e10));
    let du = deviation(&unguarded, &clean);
    assert!(
        du.theta_end > 1e10 && d.theta_end <= 0.01,
        "{d:?} vs {du:?}"
    );
    assert!(d.recover.is_none(), "{d:?}");
    // Where x̂1 is. The outlier's interval throws x̂1 to ~3e24 (the step's second stage sees
    // f_1a ≈ 5e9 at the outlier). With θ̂ unbounded, the exponential step's linear part
    // λ ≈ 1.1 φᵀθ̂/ε (ObserverState::x1_rate_bound) moves x̂1 by about ε per sample, so it stays
    // there; with θ̂ bounded, x̂1 decays at about the outer rate k_o + f_1a²/(4a_2) ≈ 0.26 /min.
    let xb_u = &unguarded.x1_bar;
    let xb_p = &projected.x1_bar;
    let n = xb_u.len() - 1;
    println!(
        "x1 = 1e10: x̄1 after the outlier {:.3e} / {:.3e}, at the end {:.3e} / {:.3e} \
         (guards off / projection only)",
        xb_u[K_BAD + 1],
        xb_p[K_BAD + 1],
        xb_u[n],
        xb_p[n]
    );
    assert!(unguarded.x1_bar_back().is_none() && projected.x1_bar_back().is_none());
    assert!(xb_u[n] > 1e24 && (xb_u[n] / xb_u[K_BAD + 1] - 1.0).abs() < 1e-3);
    let rate = (xb_p[K_BAD + 1] / xb_p[n]).ln() / ((n - K_BAD - 1) as f64 * DT);
    println!("x1 = 1e10, projection only: x̄1 decays at {rate:.4} /min");
    assert!((0.2..0.3).contains(&rate), "{rate}");
}

/// One command `r = 1e300`: without guards the reference model (held r over the interval) throws
/// y_d and C_b far above the command; with `r_range` it is a named fault.
#[test]
fn one_command_outlier() {
    let clean = run(off(), Bad::None);
    let unguarded = run(off(), Bad::R(1e300));
    let guarded = run(guards(), Bad::R(1e300));
    let du = deviation(&unguarded, &clean);
    let dg = deviation(&guarded, &clean);
    report("r = 1e300, guards off", &du, &unguarded);
    report("r = 1e300, guards on ", &dg, &guarded);
    let peak = unguarded.x1.iter().cloned().fold(0.0, f64::max);
    println!("r = 1e300, guards off: peak C_b = {peak:.4} mol/L (command ends at 0.012)");
    assert!(du.x1_max > 1e-2, "{du:?}");
    assert!(matches!(
        guarded.faults[K_BAD],
        Some(Fault::OutOfRange { field: "r", .. })
    ));
    assert!(dg.recover.is_some_and(|k| k <= 5), "{dg:?}");
}

/// One sample time `dt = 1e6` (a clock jump): without guards the observer integrates a million
/// minutes of a frozen measurement and θ̂ jumps; with `max_dt` the sample is a named fault whose
/// time is not integrated.
#[test]
fn one_clock_jump() {
    let clean = run(off(), Bad::None);
    let unguarded = run(off(), Bad::Dt(1e6));
    let guarded = run(guards(), Bad::Dt(1e6));
    let du = deviation(&unguarded, &clean);
    let dg = deviation(&guarded, &clean);
    report("dt = 1e6, guards off", &du, &unguarded);
    report("dt = 1e6, guards on ", &dg, &guarded);
    assert!(du.theta_end > 1.0, "{du:?}");
    assert_eq!(
        guarded.faults[K_BAD],
        Some(Fault::SampleTimeTooLong {
            dt: 1e6,
            max_dt: 0.1
        })
    );
    assert!(dg.recover.is_some_and(|k| k <= 5), "{dg:?}");
}

// ---------------------------------------------------------------------------------------------
// Re-anchoring, state untouched, validation of the options
// ---------------------------------------------------------------------------------------------

fn warmed(opts: Options) -> (Controller, f64) {
    let p = case2();
    let plant = Reactor::new(0.0);
    let mut c = Controller::new(p, zero_init(), Mode::Auto, opts).unwrap();
    let mut x = [0.0, 0.0];
    for k in 0..200 {
        let o = c.step(x[0], 0.01, plant.known(x[0]), 0.01);
        plant.advance_held(k as f64 * 0.01, &mut x, o.u(), 0.01, 10);
    }
    (c, x[0])
}

/// A lasting step of the measurement (a recalibrated sensor) is rejected by the rate guard for
/// `x1_reanchor_samples − 1` samples, then accepted: the loop is never locked out. Spikes that
/// disagree with one another never re-anchor.
#[test]
fn lasting_step_re_anchors_spikes_do_not() {
    let opts = Options {
        x1_max_rate: Some(1.0),
        x1_reanchor_samples: 4,
        fault_hold_samples: 10,
        ..Options::default()
    };
    let (base, x1) = warmed(opts);
    let known = Reactor::new(0.0).known(x1);
    let dt = 0.01;

    // a step of +0.5 mol/L that stays (allowed change per sample 0.01)
    let mut c = base.clone();
    let before = *c.state();
    for i in 1..=3u32 {
        let o = c.step(x1 + 0.5, 0.01, known, dt);
        assert!(
            matches!(o.fault, Some(Fault::Rate { .. })),
            "{i}: {:?}",
            o.fault
        );
        assert_eq!(o.consecutive_faults, i);
        assert!(!o.reanchored);
        assert_eq!(*c.state(), before, "state changed by a rejected sample");
    }
    let o = c.step(x1 + 0.5, 0.01, known, dt);
    assert!(o.fault.is_none() && o.reanchored, "{o:?}");
    assert_eq!(o.consecutive_faults, 0);
    // from now on the new level is the anchor
    let o = c.step(x1 + 0.5, 0.01, known, dt);
    assert!(o.fault.is_none() && !o.reanchored);

    // alternating spikes never agree with one another: rejected until the fallback
    let mut c = base.clone();
    for i in 1..=12u32 {
        let v = if i % 2 == 0 { x1 + 0.5 } else { x1 - 0.5 };
        let o = c.step(v, 0.01, known, dt);
        assert!(matches!(o.fault, Some(Fault::Rate { .. })), "{i}");
        assert_eq!(o.fallback_active, i > 10);
    }
    // a valid sample ends the fault
    let o = c.step(x1, 0.01, known, dt);
    assert!(o.fault.is_none());

    // a slow drift within the rate limit is never rejected
    let mut c = base.clone();
    for i in 1..=50 {
        let o = c.step(x1 + 0.009 * i as f64, 0.01, known, dt);
        assert!(o.fault.is_none(), "drift rejected at {i}: {:?}", o.fault);
    }

    // the allowed change grows with the time since the last accepted sample: after 4 NaN
    // samples (0.05 min elapsed) a change of 0.04 passes
    let mut c = base.clone();
    for _ in 0..4 {
        assert!(c.step(f64::NAN, 0.01, known, dt).fault.is_some());
    }
    let o = c.step(x1 + 0.04, 0.01, known, dt);
    assert!(o.fault.is_none(), "{:?}", o.fault);
}

/// Projection holds θ̂ at its bound and flags it.
#[test]
fn projection_holds_theta_at_the_bound() {
    let opts = Options {
        theta_max: Some([0.01, 0.02]),
        ..Options::default()
    };
    let (mut c, x1) = warmed(opts);
    let known = Reactor::new(0.0).known(x1);
    // a persistent observer error drives θ̂ up (eq. 54) until the bound
    let mut at_bound = false;
    for _ in 0..2000 {
        let o = c.step(x1 + 0.05, 0.01, known, 0.01);
        let th = c.state().observer.theta_hat;
        assert!(th[0] <= 0.01 && th[1] <= 0.02, "{th:?}");
        at_bound |= o.theta_at_bound;
    }
    assert!(at_bound, "projection never flagged");
    assert_eq!(c.state().observer.theta_hat, [0.01, 0.02]);
}

#[test]
fn guard_options_are_validated_naming_the_field() {
    let p = case2();
    let bad: Vec<(Options, &str, f64, Option<ParamErrorKind>)> = vec![
        (
            Options {
                x1_range: Some((1.0, 1.0)),
                ..Options::default()
            },
            "x1_range",
            1.0,
            Some(ParamErrorKind::NotBelowUpperEnd { upper: 1.0 }),
        ),
        (
            Options {
                x1_range: Some((f64::NAN, 1.0)),
                ..Options::default()
            },
            "x1_range",
            f64::NAN,
            Some(ParamErrorKind::NotFinite),
        ),
        (
            Options {
                r_range: Some((2.0, -1.0)),
                ..Options::default()
            },
            "r_range",
            2.0,
            Some(ParamErrorKind::NotBelowUpperEnd { upper: -1.0 }),
        ),
        (
            Options {
                x1_max_rate: Some(0.0),
                ..Options::default()
            },
            "x1_max_rate",
            0.0,
            Some(ParamErrorKind::NotPositive),
        ),
        (
            Options {
                x1_reanchor_samples: 1,
                ..Options::default()
            },
            "x1_reanchor_samples",
            1.0,
            Some(ParamErrorKind::BelowMinimum { min: 2.0 }),
        ),
        (
            Options {
                max_dt: Some(f64::INFINITY),
                ..Options::default()
            },
            "max_dt",
            f64::INFINITY,
            Some(ParamErrorKind::NotFinite),
        ),
        (
            Options {
                max_dt: Some(-1.0),
                ..Options::default()
            },
            "max_dt",
            -1.0,
            Some(ParamErrorKind::NotPositive),
        ),
        (
            Options {
                theta_max: Some([1.0, 0.0]),
                ..Options::default()
            },
            "theta_max[1]",
            0.0,
            Some(ParamErrorKind::NotPositive),
        ),
    ];
    for (o, field, value, kind) in bad {
        let e = Controller::new(p, zero_init(), Mode::Auto, o)
            .map(|_| ())
            .expect_err(field);
        assert_eq!(e.field, field, "{e}");
        assert!(
            e.value == value || (e.value.is_nan() && value.is_nan()),
            "{e}"
        );
        if let Some(k) = kind {
            assert_eq!(e.kind, k, "{e}");
        }
        assert!(e.to_string().contains(field), "{e}");
    }
    // the initial θ̂ must lie in the projection's box
    let init = dzctl_core::InitialState {
        theta_hat: [0.5, 2.0],
        ..zero_init()
    };
    let o = Options {
        theta_max: Some([1.0, 1.0]),
        ..Options::default()
    };
    let e = Controller::new(p, init, Mode::Auto, o)
        .map(|_| ())
        .unwrap_err();
    assert_eq!(e.field, "theta_hat[1]");
    assert_eq!(e.kind, ParamErrorKind::AboveMaximum { max: 1.0 });
}
