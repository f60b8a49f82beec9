//! The sampled-data loop (`run_sampled`: `Controller::step` with a zero-order hold, the plant by
//! RK4 between samples) converges to the continuous-time loop (`run_continuous`: plant, observer
//! and controller as one ODE, BDF) as the sample time TS → 0, at first order (the hold).
//!
//! Both runs are recorded with `record::Trace`; the continuous one every `TS_MIN`, so that every
//! sample instant of every TS is one of its rows. The errors are the largest differences of x1
//! and of u over the sample instants at which both loops are closed (at `t_close` itself the
//! continuous row still belongs to the open-loop segment, while the sampled controller has
//! already switched, so u differs there by the jump of the closure, not by the hold).

// Test code: its helpers fail by panicking, and it may print what it measured.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
#![allow(clippy::print_stdout, clippy::print_stderr)]

use std::time::Instant;

use dzctl_core::{Controller, FilterPolicy, Mode, Options};
use dzctl_sim::claims::metrics_config;
use dzctl_sim::controller::paper::{self, PaperController};
use dzctl_sim::metrics::{Metrics, MetricsAccumulator};
use dzctl_sim::plant::{rk4_held, true_deltas};
use dzctl_sim::record::{Columns, Row, Sink, Trace};
use dzctl_sim::run::{run_continuous, run_sampled};
use dzctl_sim::scenario::{Scenario, StartPolicy};

const CASE1: &str = include_str!("../../../scenarios/paper-case1.toml");
const CASE1R: &str = include_str!("../../../scenarios/paper-case1-reachable.toml");
const CASE2: &str = include_str!("../../../scenarios/paper-case2.toml");

/// The sample times, halving.
const TS: [f64; 4] = [4e-3, 2e-3, 1e-3, 5e-4];
/// The continuous run's output spacing: divides every TS.
const TS_MIN: f64 = 5e-4;

/// A paper scenario with a shorter horizon (keeps the test quick in debug builds).
fn shortened(text: &str, horizon: f64) -> Scenario {
    let mut file = Scenario::from_toml_str(text).unwrap().file().clone();
    file.simulation.horizon = horizon;
    Scenario::from_file(file).unwrap()
}

fn col<'a>(tr: &'a Trace, name: &str) -> &'a [f64] {
    tr.column(name).unwrap()
}

/// Max |x1_s − x1_c| and max |u_s − u_c| over the sample instants where both loops are closed.
fn errors(cont: &Trace, samp: &Trace) -> (f64, f64, usize) {
    let (tc, ts) = (col(cont, "t"), col(samp, "t"));
    let (xc, xs) = (col(cont, "x1"), col(samp, "x1"));
    let (uc, us) = (col(cont, "u"), col(samp, "u"));
    let (cc, cs) = (col(cont, "closed"), col(samp, "closed"));
    let mut ex = 0.0f64;
    let mut eu = 0.0f64;
    let mut n = 0;
    for k in 0..ts.len() {
        let j = (ts[k] / TS_MIN).round() as usize;
        assert!(j < tc.len(), "t = {} beyond the continuous rows", ts[k]);
        assert!(
            (tc[j] - ts[k]).abs() <= 1e-9,
            "grids do not coincide: {} vs {}",
            tc[j],
            ts[k]
        );
        ex = ex.max((xs[k] - xc[j]).abs());
        if cc[j] == 1.0 && cs[k] == 1.0 {
            eu = eu.max((us[k] - uc[j]).abs());
            n += 1;
        }
    }
    (ex, eu, n)
}

/// `[1.234e-5, …]`
fn fmt_e(v: &[f64]) -> String {
    let parts: Vec<String> = v.iter().map(|x| format!("{x:.3e}")).collect();
    format!("[{}]", parts.join(", "))
}

fn observed_orders(e: &[f64]) -> Vec<f64> {
    e.windows(2).map(|w| (w[0] / w[1]).log2()).collect()
}

/// Runs the convergence study for one scenario and checks it.
fn converges_at_first_order(sc: &Scenario) {
    let mut file = sc.file().clone();
    file.simulation.output_dt = TS_MIN;
    let csc = Scenario::from_file(file).unwrap();
    let mut cont = Trace::new(1);
    run_continuous(&csc, &PaperController::new(&csc), &mut cont).unwrap();
    let mut ex = Vec::new();
    let mut eu = Vec::new();
    for ts in TS {
        let mut file = sc.file().clone();
        file.simulation.output_dt = ts; // a row at every sample
        let ssc = Scenario::from_file(file).unwrap();
        let mut samp = Trace::new(1);
        let summary = run_sampled(&ssc, &PaperController::new(&ssc), ts, &mut samp).unwrap();
        assert_eq!(summary.faults, 0, "TS = {ts}: faulty samples");
        let (x, u, n) = errors(&cont, &samp);
        assert!(n > 100, "TS = {ts}: only {n} closed-loop samples compared");
        ex.push(x);
        eu.push(u);
    }
    let ox = observed_orders(&ex);
    let ou = observed_orders(&eu);
    println!(
        "{}: TS = {TS:?}\n  max|x1_s − x1_c| = {}, orders {ox:.3?}\n  max|u_s − u_c|   = {}, orders {ou:.3?}",
        sc.name(),
        fmt_e(&ex),
        fmt_e(&eu)
    );
    for (what, e, o) in [("x1", &ex, &ox), ("u", &eu, &ou)] {
        for w in e.windows(2) {
            assert!(w[1] < w[0], "{what}: error does not decrease: {}", fmt_e(e));
        }
        for &oi in o {
            assert!(
                oi >= 0.8,
                "{what}: observed order {oi:.3} < 0.8 (errors {})",
                fmt_e(e)
            );
        }
    }
}

#[test]
fn case2_sampled_loop_converges_to_continuous() {
    // closure at 2 min; 2 min of closed loop on the rising pH command
    converges_at_first_order(&shortened(CASE2, 4.0));
}

#[test]
fn case1_reachable_sampled_loop_converges_to_continuous() {
    // closure at 3 min, command step at 4.5 min
    converges_at_first_order(&shortened(CASE1R, 5.5));
}

// ---------------------------------------------------------------------------------------------
// Experiment behind docs/sampled-data.md ("hold or integration?"); not a check, run with
// `cargo test --release -p dzctl-sim --test sampled_vs_continuous -- --ignored --nocapture`.
// ---------------------------------------------------------------------------------------------

/// The controller's options as `run_sampled` sets them (filter policy from the scenario's start
/// policy), with the integration of one sample given by `substep`:
/// `None` the defaults (equal sub-steps of at most 10·τ_T1, at most 64 of them), `Some(m)`
/// exactly `m` equal sub-steps per sample (`m = 1`: one exponential step per sample, the
/// controller before sub-steps were introduced).
fn options(sc: &Scenario, substep: Option<u32>) -> Options {
    let base = Options {
        manual_filters: match sc.controller_spec().start {
            StartPolicy::Bumpless => FilterPolicy::Hold,
            StartPolicy::FromT0 => FilterPolicy::Run,
        },
        ..Options::default()
    };
    match substep {
        None => base,
        // a sub-step bound far below any sample: the count is always capped at `m`
        Some(m) => Options {
            max_substep: Some(1e-12),
            max_substeps: m,
            ..base
        },
    }
}

/// `run_sampled` with the controller's options given: zero-order hold at `ts`, x1 measured at
/// the samples only, the plant by RK4 with steps of at most `plant_max_step`, a row at every
/// sample. Only the controller's integration inside a sample differs between option sets.
/// Returns the wall time spent in `Controller::step` and the number of samples.
fn run_with(sc: &Scenario, ts: f64, opts: Options, sink: &mut dyn Sink) -> (f64, usize) {
    assert!(sc.sensor().noise_std == 0.0, "the replica adds no noise");
    let plant = sc.plant();
    let p = *sc.params();
    let n = plant.dim();
    let t_close = sc.t_close();
    let mode = if t_close > 0.0 {
        Mode::Manual {
            u: sc.open_loop().u,
        }
    } else {
        Mode::Auto
    };
    let mut ctrl = Controller::new(p, *sc.init(), mode, opts).unwrap();
    let mut x = plant.initial_state();
    let samples = (sc.simulation().horizon / ts + 1e-9).floor() as usize;
    let sub = ((ts / sc.simulation().plant_max_step).ceil() as usize).max(1);
    let hp = ts / sub as f64;
    let mut busy = 0.0;
    sink.begin(&Columns::new(plant, &PaperController::new(sc)));
    for k in 0..=samples {
        let t = k as f64 * ts;
        if t >= t_close - 1e-12 && matches!(ctrl.mode(), Mode::Manual { .. }) {
            ctrl.set_mode(Mode::Auto).unwrap();
        }
        let r = sc.command().eval(t);
        let known = plant.known(t, &x[..n]);
        let clock = Instant::now();
        let out = ctrl.step(x[0], r, known, if k == 0 { 0.0 } else { ts });
        busy += clock.elapsed().as_secs_f64();
        assert!(out.fault.is_none(), "{} TS = {ts}: fault", sc.name());
        let u = out.u();
        let (d1, d2) = true_deltas(plant, t, &x[..n], u, p.a_2, p.b_m);
        sink.record(&Row {
            t,
            x: &x[..n],
            r,
            core: paper::core(&out.signals),
            own: &paper::own_values(&out.signals),
            delta1: d1,
            delta2: d2,
            neg_f1a: -plant.known(t, &x[..n]).f_1a,
            extras: &[],
            closed: !matches!(out.mode, Mode::Manual { .. }),
            faults: usize::from(out.fault.is_some()),
            faulty: out.fault.is_some(),
        });
        if k < samples {
            for j in 0..sub {
                rk4_held(plant, t + j as f64 * hp, &mut x[..n], u, hp);
            }
        }
    }
    (busy, samples + 1)
}

fn metrics_of(sc: &Scenario, f: impl FnOnce(&mut MetricsAccumulator)) -> Metrics {
    let mut acc = MetricsAccumulator::new(metrics_config(sc));
    f(&mut acc);
    acc.finish()
}

/// Sub-steps per sample with the default options: `ceil(TS / (10·τ_T1))`, between 1 and 64.
fn default_substeps(sc: &Scenario, ts: f64) -> u32 {
    let o = Options::default();
    let n = (ts / (10.0 * sc.params().tau_t1)).ceil();
    (n.max(1.0) as u32).min(o.max_substeps)
}

/// max |e1| after settling and max |x̄1|, over ε, for `run_sampled` (default options: at most
/// 64 sub-steps of at most 10·τ_T1) and for exactly m sub-steps per sample. m = 1 is one
/// exponential step per sample (the controller before sub-steps); m = 256 exceeds the default
/// cap of 64, which matters only for TS > 0.64 min. Also checks that the replica with the
/// default options is `run_sampled`, and prints what the default sub-steps cost.
#[test]
#[ignore = "experiment for docs/sampled-data.md; prints a table"]
fn experiment_hold_or_integration() {
    let ms: [u32; 5] = [1, 4, 16, 64, 256];
    println!(
        "| scenario | TS (min) | default sub-steps | run_sampled (default) | m = 1 | m = 4 | m = 16 | m = 64 | m = 256 |"
    );
    println!("|---|---|---|---|---|---|---|---|---|");
    let mut cost = Vec::new();
    for text in [CASE1, CASE1R, CASE2] {
        let base = Scenario::from_toml_str(text).unwrap();
        let eps = base.params().eps;
        let cell = |m: &Metrics| {
            format!(
                "{:.2} / {:.2}",
                m.max_abs_e1_settled / eps,
                m.max_abs_x1_bar / eps
            )
        };
        for ts in [0.01, 0.05, 0.1, 0.2, 0.3, 0.5, 0.7, 1.0, 1.5] {
            let mut file = base.file().clone();
            file.simulation.sample_time = Some(ts);
            file.simulation.output_dt = ts;
            let sc = Scenario::from_file(file).unwrap();
            let n_def = default_substeps(&sc, ts);
            let mut line = format!("| {} | {ts} | {n_def} | ", sc.name());
            let m_rs = metrics_of(&sc, |acc| {
                run_sampled(&sc, &PaperController::new(&sc), ts, acc).unwrap();
            });
            let mut busy = (0.0, 0);
            let m_def = metrics_of(&sc, |acc| busy = run_with(&sc, ts, options(&sc, None), acc));
            assert_eq!(
                cell(&m_rs),
                cell(&m_def),
                "{} TS = {ts}: the replica is not run_sampled",
                sc.name()
            );
            if sc.name() == "paper-case2" {
                cost.push((ts, n_def, busy.0 / busy.1 as f64));
            }
            line += &cell(&m_rs);
            for &m in &ms {
                let mm = metrics_of(&sc, |acc| {
                    run_with(&sc, ts, options(&sc, Some(m)), acc);
                });
                line += &format!(" | {}", cell(&mm));
            }
            println!("{line} |");
        }
    }
    // One sub-step is one exponential (ETDRK2) step: two evaluations of the derivative, of
    // which the first sub-step of a sample reuses the one made with the last output; the output
    // itself is one more evaluation. So a sample of n sub-steps costs 2n evaluations.
    println!("\npaper-case2, default options: sub-steps, evaluations and wall time per sample");
    println!("| TS (min) | sub-steps n | evaluations per sample (2n) | per min of process | µs per sample |");
    println!("|---|---|---|---|---|");
    for (ts, n, s) in cost {
        println!(
            "| {ts} | {n} | {} | {:.0} | {:.2} |",
            2 * n,
            2.0 * f64::from(n) / ts,
            s * 1e6
        );
    }
}
