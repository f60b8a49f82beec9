//! Proof that the control path allocates nothing: [`Controller::step`] (auto and manual modes,
//! mode switches, every kind of fault) and [`LoopState::evaluate`] (every drive), thousands of
//! calls each, under a counting global allocator.
//!
//! The allocator is [`stats_alloc::StatsAlloc`] wrapped around [`System`]; its counters are
//! atomics, so allocations from any thread are seen (the workspace forbids `unsafe`, so the
//! `GlobalAlloc` impl comes from that crate). Only the region around the measured closure is
//! counted: inputs are prepared before it, and nothing inside it formats, prints or collects.
//! The file runs without the test harness, so no other thread allocates while the region is open.

// Test code: its helpers fail by panicking, and it may print what it measured.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
#![allow(clippy::print_stdout, clippy::print_stderr)]

mod common;

use std::alloc::System;
use std::hint::black_box;

use dzctl_core::{
    Controller, Drive, FilterPolicy, InitialState, Inputs, KnownTerms, LoopState, Mode, Options,
};
use stats_alloc::{Region, StatsAlloc, INSTRUMENTED_SYSTEM};

#[global_allocator]
static GLOBAL: &StatsAlloc<System> = &INSTRUMENTED_SYSTEM;

/// Runs `f` and returns the number of allocations, reallocations and deallocations it made.
fn count<R>(f: impl FnOnce() -> R) -> ((usize, usize, usize), R) {
    let region = Region::new(GLOBAL);
    let r = f();
    let s = region.change();
    ((s.allocations, s.reallocations, s.deallocations), r)
}

fn known(x1: f64) -> KnownTerms {
    KnownTerms {
        f_1a: -(3.0 - x1) / 2.0,
        f_1b: 0.0,
        f_2c: 0.0,
    }
}

/// One prepared sample: measurement, command, known terms, sample time.
#[derive(Clone, Copy)]
struct Sample {
    x1: f64,
    r: f64,
    known: KnownTerms,
    dt: f64,
}

/// Samples of a rising measurement, with faults sprinkled in: NaN and infinite measurements,
/// NaN commands, NaN known terms, negative and NaN sample times, and a run of 15 consecutive
/// NaN measurements (longer than the default hold of 10, so the fallback input engages).
fn samples(n: usize) -> Vec<Sample> {
    (0..n)
        .map(|k| {
            let t = k as f64 * 0.001;
            let x1 = 0.01 * (1.0 - (-t).exp()) + 0.0005 * (7.0 * t).sin();
            let mut s = Sample {
                x1,
                r: if t < 1.5 { 0.01 } else { 0.013 },
                known: known(x1),
                dt: 0.001,
            };
            match k % 97 {
                13 => s.x1 = f64::NAN,
                29 => s.x1 = f64::INFINITY,
                41 => s.r = f64::NAN,
                53 => s.known.f_1a = f64::NAN,
                67 => s.known.f_2c = f64::NEG_INFINITY,
                71 => s.dt = -0.001,
                83 => s.dt = f64::NAN,
                // finite but implausible: caught by the guards of the third controller only
                7 => s.x1 += 0.3,
                89 => s.x1 = 5.0,
                91 => s.r = 9.0,
                95 => s.dt = 0.5,
                _ => {}
            }
            if (2000..2015).contains(&k) {
                s.x1 = f64::NAN;
            }
            s
        })
        .collect()
}

/// Runs without the test harness (`harness = false`): no other thread exists while the region
/// is open, so every counted allocation is the control path's.
fn main() {
    step_and_evaluate_allocate_nothing();
    println!("no_alloc: 1 passed, 0 failed");
}

fn step_and_evaluate_allocate_nothing() {
    // The counter is live: an allocation inside a region is seen.
    let ((allocs, _, _), v) = count(|| black_box(vec![1.0f64; 16]));
    assert!(allocs >= 1, "the counting allocator is not installed");
    drop(v);

    let input = samples(4000);
    let p = common::case2();
    let mut auto =
        Controller::new(p, common::zero_init(), Mode::Auto, Options::default()).expect("valid");
    let mut manual = Controller::new(
        p,
        common::zero_init(),
        Mode::Manual { u: 0.01 },
        Options::default(),
    )
    .expect("valid");
    let mut run_filters = Controller::new(
        p,
        common::zero_init(),
        Mode::Manual { u: 0.01 },
        Options {
            manual_filters: FilterPolicy::Run,
            fault_hold_samples: 3,
            fault_fallback_u: Some(0.05),
            // every plausibility guard on, so their paths are counted too
            x1_range: Some((-0.1, 0.4)),
            x1_max_rate: Some(2.0),
            r_range: Some((-0.1, 0.4)),
            max_dt: Some(0.2),
            theta_max: Some([0.05, 0.05]),
            ..Options::default()
        },
    )
    .expect("valid");
    let states: Vec<LoopState> = (0..64)
        .map(|i| {
            let f = i as f64;
            LoopState::from_initial(&InitialState {
                x1_hat: 0.0005 * f,
                x2_hat: 0.001 * (f - 30.0),
                theta_hat: [1e-4 * f, 2e-4 * f],
                t1f: 1e-3 * f,
                z1: 0.0002 * f,
                y_d: 0.0001 * f,
            })
        })
        .collect();
    let drives = [
        Drive::Auto,
        Drive::Manual {
            u: 0.02,
            filters: FilterPolicy::Hold,
        },
        Drive::Manual {
            u: 0.5, // above u_max: clamped
            filters: FilterPolicy::Run,
        },
    ];

    let ((allocs, reallocs, deallocs), (steps, faults, evals, bad_u, sum)) = count(|| {
        let (mut steps, mut faults, mut evals, mut bad_u) = (0usize, 0usize, 0usize, 0usize);
        let mut sum = 0.0f64;
        for (k, s) in input.iter().enumerate() {
            // Switch the second controller between manual and auto every 500 samples.
            if k % 500 == 0 {
                let mode = if (k / 500) % 2 == 0 {
                    Mode::Manual { u: 0.01 }
                } else {
                    Mode::Auto
                };
                manual.set_mode(mode).expect("valid manual input");
            }
            if k == 1000 {
                run_filters.set_mode(Mode::Auto).expect("auto");
            }
            for c in [&mut auto, &mut manual, &mut run_filters] {
                let out = c.step(s.x1, s.r, s.known, s.dt);
                steps += 1;
                faults += usize::from(out.fault.is_some());
                let u = out.u();
                if !(u >= p.u_min && u <= p.u_max) {
                    bad_u += 1;
                }
                sum += u;
            }
            let st = &states[k % states.len()];
            let inp = Inputs {
                x1: s.x1,
                r: s.r,
                known: s.known,
            };
            for d in drives {
                let (deriv, sig) = st.evaluate(&p, &inp, d);
                evals += 1;
                black_box((deriv, sig));
            }
            let mut st2 = *st;
            st2.start_bumpless(&p, s.x1, &s.known);
            black_box(st2);
        }
        (steps, faults, evals, bad_u, sum)
    });

    assert_eq!(
        (allocs, reallocs, deallocs),
        (0, 0, 0),
        "allocations, reallocations, deallocations in {steps} steps and {evals} evaluations"
    );
    assert_eq!(steps, 12_000);
    assert_eq!(evals, 12_000);
    // Faults were exercised (7 kinds every 97 samples, plus the run of 15), and every output
    // was finite and within the limits.
    assert!(faults > 3 * 7 * 40, "only {faults} faulty samples");
    assert_eq!(bad_u, 0, "outputs outside [u_min, u_max]");
    assert!(sum.is_finite());
}
