//! Criterion benchmarks of the two faces of the controller:
//!
//! - `step/auto`, `step/manual`: one sampled-data [`Controller::step`] (dt = 0.001 min), replaying
//!   a recorded run of the reactor (closed loop, and the open-loop phase before it) so that the
//!   controller's states, dead zones and saturation evolve as in that run;
//! - `evaluate/auto`, `evaluate/manual`: one evaluation of the continuous-time derivatives and
//!   signals [`LoopState::evaluate`], the function an ODE solver calls;
//!   `evaluate/derivative_auto`: the derivatives alone ([`LoopState::derivative`]), what `step`'s
//!   second ETDRK2 stage evaluates.
//!
//! Parameters are Table 1, case 1 (as in `scenarios/paper-case1.toml`). Run with
//! `cargo bench -p dzctl-core --bench controller`; results are in `docs/PERFORMANCE.md`.

// Bench code: its setup fails by panicking, and it may print what it measured.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
#![allow(clippy::print_stdout, clippy::print_stderr)]

use std::hint::black_box;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, Criterion};
use dzctl_core::{
    Controller, Drive, FilterPolicy, InitialState, Inputs, KnownTerms, LoopState, Mode, Options,
    Params,
};

const DT: f64 = 0.001;
const C_IM: f64 = 3.0;
const V_M: f64 = 2.0;

fn params() -> Params {
    Params {
        eps: 0.001,
        k_o: 0.12,
        a_2: 10.0,
        gamma_a: 1.0,
        gamma_b: 1.0,
        k_c1: 0.0009,
        k_c2: 1.0,
        tau_t1: 0.001,
        k_f: 0.001,
        a_m: 2.0,
        b_m: 10.0,
        u_min: 0.0,
        u_max: 0.2,
        f1a_floor: 1e-6,
    }
}

fn init() -> InitialState {
    InitialState {
        x1_hat: 0.005,
        x2_hat: 0.0,
        theta_hat: [0.0; 2],
        t1f: 0.0,
        z1: 0.005,
        y_d: 0.005,
    }
}

/// The known terms of the reactor, eq. (100).
#[inline]
fn known(x1: f64) -> KnownTerms {
    KnownTerms {
        f_1a: -(C_IM - x1) / V_M,
        f_1b: 0.0,
        f_2c: 0.0,
    }
}

/// One measurement sample: x1 and the command r.
#[derive(Clone, Copy)]
struct Sample {
    x1: f64,
    r: f64,
}

/// A recorded run: the measurements, and the controller as it was at the first sample and at
/// the loop closure, so that replaying the samples from there reproduces the run exactly.
struct Recording {
    samples: Vec<Sample>,
    at_start: Controller,
    at_close: Controller,
}

/// Sample index at which the loop closes (t = 3 min).
const CLOSE: usize = 3000;

/// A run of the reactor (case 1: C_bi with 5 % sine, volume integrated, valve lag) under the
/// sampled controller: 3 min open loop with u = 0.005 L/min, then 5 min closed loop.
fn record() -> Recording {
    let at_start = Controller::new(
        params(),
        init(),
        Mode::Manual { u: 0.005 },
        Options::default(),
    )
    .expect("valid parameters");
    let mut c = at_start.clone();
    let mut at_close = None;
    let (mut cb, mut q, mut v) = (0.005_f64, 0.0_f64, 2.0_f64);
    let n = 8000;
    let sub = 10;
    let h = DT / sub as f64;
    let mut samples = Vec::with_capacity(n);
    for k in 0..n {
        let t = k as f64 * DT;
        if k == CLOSE {
            c.set_mode(Mode::Auto).expect("auto");
            at_close = Some(c.clone());
        }
        let r = if t < 4.5 { 0.01 } else { 0.013 };
        let o = c.step(cb, r, known(cb), if k == 0 { 0.0 } else { DT });
        samples.push(Sample { x1: cb, r });
        let u = o.u();
        for j in 0..sub {
            let tt = t + j as f64 * h;
            let c_bi = 3.0 * (1.0 + 0.05 * (2.0 * std::f64::consts::PI * tt).sin());
            let dcb = (c_bi - cb) * q / v;
            let dq = (u - q) / 0.1;
            cb += h * dcb;
            v += h * q;
            q += h * dq;
        }
    }
    Recording {
        samples,
        at_start,
        at_close: at_close.expect("the loop closes"),
    }
}

/// Replays `samples` through clones of `start`, one `step` per iteration; a fresh clone starts
/// each pass, so every pass repeats the recorded run (the clone costs one copy per pass of
/// thousands of steps). The output is kept observable with `black_box(&out)`, which forces every
/// field to be written without copying the ~200-byte `Output` (returning it by value from the
/// closure made criterion copy it twice more: about 15 ns per iteration that are not `step`'s).
fn replay(b: &mut criterion::Bencher<'_>, start: &Controller, samples: &[Sample], first_dt: f64) {
    let mut ctrl = start.clone();
    let mut i = 0usize;
    b.iter(|| {
        let s = samples[i];
        let dt = if i == 0 { first_dt } else { DT };
        let out = ctrl.step(black_box(s.x1), black_box(s.r), known(s.x1), dt);
        black_box(&out);
        i += 1;
        if i == samples.len() {
            i = 0;
            ctrl = start.clone();
        }
    });
}

fn bench_step(c: &mut Criterion) {
    let rec = record();
    let mut g = c.benchmark_group("step");
    // Closed loop, t in [3, 8) min.
    g.bench_function("auto", |b| {
        replay(b, &rec.at_close, &rec.samples[CLOSE..], DT);
    });
    // Open loop (manual, filters held for the bumpless start), t in [0, 3) min.
    g.bench_function("manual", |b| {
        replay(b, &rec.at_start, &rec.samples[..CLOSE], 0.0);
    });
    g.finish();
}

fn bench_evaluate(c: &mut Criterion) {
    let p = params();
    // A state in the closed loop: observer estimate slightly off, reference moving, T_1f > 0.
    let st = LoopState::from_initial(&InitialState {
        x1_hat: 0.0102,
        x2_hat: 0.012,
        theta_hat: [0.0004, 0.0003],
        t1f: 0.004,
        z1: 0.012,
        y_d: 0.0105,
    });
    let inp = Inputs {
        x1: 0.0101,
        r: 0.013,
        known: known(0.0101),
    };
    let mut g = c.benchmark_group("evaluate");
    // As in `replay`: the result is observed in place (`black_box(&r)`), not copied out.
    g.bench_function("auto", |b| {
        b.iter(|| {
            let r = black_box(&st).evaluate(&p, black_box(&inp), Drive::Auto);
            black_box(&r);
        });
    });
    // The derivative alone (no `Signals`), as `step`'s ETDRK2 stages evaluate it.
    g.bench_function("derivative_auto", |b| {
        b.iter(|| {
            let d = black_box(&st).derivative(&p, black_box(&inp), Drive::Auto);
            black_box(&d);
        });
    });
    let manual = Drive::Manual {
        u: 0.005,
        filters: FilterPolicy::Hold,
    };
    g.bench_function("manual", |b| {
        b.iter(|| {
            let r = black_box(&st).evaluate(&p, black_box(&inp), manual);
            black_box(&r);
        });
    });
    g.finish();
}

fn config() -> Criterion {
    Criterion::default()
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(3))
        .sample_size(50)
}

criterion_group! {
    name = benches;
    config = config();
    targets = bench_step, bench_evaluate
}
criterion_main!(benches);
