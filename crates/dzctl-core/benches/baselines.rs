//! Criterion benchmarks of the baselines beside the paper controller:
//!
//! - `baseline_step/{paper,pid,adrc,smc,dsc}`: one sampled-data `step` (dt = 0.001 min, auto
//!   mode), every controller replaying the *same* recorded measurements: the closed-loop phase
//!   (t ∈ [3, 8) min) of the reactor run of `benches/controller.rs` (Table 1, case 1, under the
//!   paper controller);
//! - `baseline_evaluate/{paper,pid,adrc,smc,dsc}`: one evaluation of each continuous face at a
//!   closed-loop state.
//!
//! Run with `cargo bench -p dzctl-core --bench baselines`; results are in `docs/PERFORMANCE.md`.

// Bench code: its setup fails by panicking, and it may print what it measured.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
#![allow(clippy::print_stdout, clippy::print_stderr)]

use std::hint::black_box;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, Criterion};
use dzctl_core::baseline::{adrc, dsc, pid, smc, Law, Sampled};
use dzctl_core::guard::GuardOptions;
use dzctl_core::{
    Controller, Drive, InitialState, Inputs, KnownTerms, LoopState, Mode, Options, Params,
};

const DT: f64 = 0.001;
const CLOSE: usize = 3000;

fn paper() -> Params {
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

fn pid_p() -> pid::Params {
    pid::Params {
        k: 5.0,
        t_i: 0.5,
        t_d: 0.05,
        n_d: 10.0,
        b: 1.0,
        anti_windup: pid::AntiWindup::BackCalculation { t_t: 0.2 },
        u_min: 0.0,
        u_max: 0.2,
    }
}

fn adrc_p() -> adrc::Params {
    adrc::Params {
        omega_o: 60.0,
        omega_c: 8.0,
        a_m: 2.0,
        b_m: 10.0,
        b0: None,
        f1a_floor: 1e-6,
        u_min: 0.0,
        u_max: 0.2,
    }
}

fn smc_p() -> smc::Params {
    smc::Params {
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
    }
}

fn dsc_p() -> dsc::Params {
    dsc::Params {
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

#[inline]
fn known(x1: f64) -> KnownTerms {
    KnownTerms {
        f_1a: -(3.0 - x1) / 2.0,
        f_1b: 0.0,
        f_2c: 0.0,
    }
}

#[derive(Clone, Copy)]
struct Sample {
    x1: f64,
    r: f64,
}

/// The run of `benches/controller.rs`: 3 min open loop (u = 0.005), 5 min closed loop under the
/// paper controller; returns the samples and the paper controller at the loop closure.
fn record() -> (Vec<Sample>, Controller) {
    let mut c = Controller::new(
        paper(),
        init(),
        Mode::Manual { u: 0.005 },
        Options::default(),
    )
    .expect("valid");
    let mut at_close = None;
    let (mut cb, mut q, mut v) = (0.005_f64, 0.0_f64, 2.0_f64);
    let sub = 10;
    let h = DT / sub as f64;
    let mut samples = Vec::with_capacity(8000);
    for k in 0..8000 {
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
            cb += h * dcb;
            v += h * q;
            q += h * (u - q) / 0.1;
        }
    }
    (samples, at_close.expect("closes"))
}

/// A baseline in auto mode with its states at rest at the first sample, having seen it.
fn at_start<L: Law<N>, const N: usize>(p: L::Params, x0: [f64; N], s: &Sample) -> Sampled<L, N> {
    let mut c = Sampled::<L, N>::new(p, x0, Mode::Auto, GuardOptions::default()).expect("valid");
    black_box(c.step(s.x1, s.r, known(s.x1), 0.0));
    c
}

/// Replays `samples` (from the second on) through clones of `start`, one step per iteration,
/// as `benches/controller.rs` does: a fresh clone starts each pass; the output is observed in
/// place.
fn replay<L: Law<N>, const N: usize>(
    b: &mut criterion::Bencher<'_>,
    start: &Sampled<L, N>,
    samples: &[Sample],
) {
    let mut ctrl = start.clone();
    let mut i = 1usize;
    b.iter(|| {
        let s = samples[i];
        let out = ctrl.step(black_box(s.x1), black_box(s.r), known(s.x1), DT);
        black_box(&out);
        i += 1;
        if i == samples.len() {
            i = 1;
            ctrl = start.clone();
        }
    });
}

fn bench_step(c: &mut Criterion) {
    let (samples, paper_ctrl) = record();
    let closed = &samples[CLOSE..];
    let s0 = closed[0];
    let mut g = c.benchmark_group("baseline_step");
    g.bench_function("paper", |b| {
        let mut ctrl = paper_ctrl.clone();
        let mut i = 0usize;
        b.iter(|| {
            let s = closed[i];
            let out = ctrl.step(black_box(s.x1), black_box(s.r), known(s.x1), DT);
            black_box(&out);
            i += 1;
            if i == closed.len() {
                i = 0;
                ctrl = paper_ctrl.clone();
            }
        });
    });
    let pid0 = at_start::<pid::Pid, 2>(pid_p(), pid::at_rest(&pid_p(), s0.x1, s0.r, 0.005), &s0);
    g.bench_function("pid", |b| replay(b, &pid0, closed));
    let adrc0 = at_start::<adrc::Adrc, 5>(
        adrc_p(),
        adrc::at_rest(&adrc_p(), s0.x1, &known(s0.x1), 0.005),
        &s0,
    );
    g.bench_function("adrc", |b| replay(b, &adrc0, closed));
    let smc0 = at_start::<smc::Smc, 4>(smc_p(), smc::at_rest(s0.x1), &s0);
    g.bench_function("smc", |b| replay(b, &smc0, closed));
    let mut x = [s0.x1, 0.005, 0.0, 0.0, 0.0, s0.x1, s0.x1];
    let inp = Inputs {
        x1: s0.x1,
        r: s0.r,
        known: known(s0.x1),
    };
    dsc::start_bumpless(&dsc_p(), &mut x, &inp, 0.005);
    let dsc0 = at_start::<dsc::Dsc, 7>(dsc_p(), x, &s0);
    g.bench_function("dsc", |b| replay(b, &dsc0, closed));
    g.finish();
}

fn bench_evaluate(c: &mut Criterion) {
    let inp = Inputs {
        x1: 0.0101,
        r: 0.013,
        known: known(0.0101),
    };
    let st = LoopState::from_initial(&InitialState {
        x1_hat: 0.0102,
        x2_hat: 0.012,
        theta_hat: [0.0004, 0.0003],
        t1f: 0.004,
        z1: 0.012,
        y_d: 0.0105,
    });
    let p = paper();
    let mut g = c.benchmark_group("baseline_evaluate");
    g.bench_function("paper", |b| {
        b.iter(|| {
            let r = black_box(&st).evaluate(&p, black_box(&inp), Drive::Auto);
            black_box(&r);
        });
    });
    let xp = [0.004, 0.0102];
    let pp = pid_p();
    g.bench_function("pid", |b| {
        b.iter(|| {
            black_box(pid::evaluate(
                &pp,
                black_box(&xp),
                black_box(&inp),
                Drive::Auto,
            ))
        });
    });
    let xa = [0.0102, 0.001, -0.05, 0.012, 0.0105];
    let pa = adrc_p();
    g.bench_function("adrc", |b| {
        b.iter(|| {
            black_box(adrc::evaluate(
                &pa,
                black_box(&xa),
                black_box(&inp),
                Drive::Auto,
            ))
        });
    });
    let xs = [0.0102, 0.001, 0.012, 0.0105];
    let ps = smc_p();
    g.bench_function("smc", |b| {
        b.iter(|| {
            black_box(smc::evaluate(
                &ps,
                black_box(&xs),
                black_box(&inp),
                Drive::Auto,
            ))
        });
    });
    let xd = [0.0102, 0.012, 0.0004, 0.0003, 0.011, 0.012, 0.0105];
    let pd = dsc_p();
    g.bench_function("dsc", |b| {
        b.iter(|| {
            black_box(dsc::evaluate(
                &pd,
                black_box(&xd),
                black_box(&inp),
                Drive::Auto,
            ))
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
