//! Proof that the baselines' control paths allocate nothing: `step` of every baseline (auto and
//! manual modes, mode switches, every kind of fault) and each continuous face's `evaluate`,
//! thousands of calls each, under a counting global allocator — the pattern of `no_alloc.rs`
//! (runs without the test harness, so no other thread allocates while the region is open).

// Test code: its helpers fail by panicking, and it may print what it measured.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
#![allow(clippy::print_stdout, clippy::print_stderr)]

use std::alloc::System;
use std::hint::black_box;

use dzctl_core::baseline::{adrc, dsc, pid, smc, Law, Sampled, SignalSet};
use dzctl_core::guard::GuardOptions;
use dzctl_core::{Drive, FilterPolicy, Inputs, KnownTerms, Mode};
use stats_alloc::{Region, StatsAlloc, INSTRUMENTED_SYSTEM};

#[global_allocator]
static GLOBAL: &StatsAlloc<System> = &INSTRUMENTED_SYSTEM;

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

#[derive(Clone, Copy)]
struct Sample {
    x1: f64,
    r: f64,
    known: KnownTerms,
    dt: f64,
}

/// As in `no_alloc.rs`: a rising measurement with faults of every kind and a run of 15 NaNs.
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
                _ => {}
            }
            if (2000..2015).contains(&k) {
                s.x1 = f64::NAN;
            }
            s
        })
        .collect()
}

/// Allocations, reallocations, deallocations.
type Counts = (usize, usize, usize);
/// Steps, faults, evaluations, outputs outside the limits.
type Tally = (usize, usize, usize, usize);

/// Steps an auto and a switching controller and evaluates the continuous face; returns the
/// number of steps, faults, evaluations and outputs outside the limits.
fn drive<L: Law<N>, const N: usize>(
    p: L::Params,
    x0: [f64; N],
    input: &[Sample],
) -> (Counts, Tally) {
    let (u_min, u_max) = L::limits(&p);
    let mut auto = Sampled::<L, N>::new(p, x0, Mode::Auto, GuardOptions::default()).unwrap();
    let mut manual = Sampled::<L, N>::new(
        p,
        x0,
        Mode::Manual { u: 0.01 },
        GuardOptions {
            fault_hold_samples: 3,
            fault_fallback_u: Some(0.05),
            ..GuardOptions::default()
        },
    )
    .unwrap();
    let drives = [
        Drive::Auto,
        Drive::Manual {
            u: 0.02,
            filters: FilterPolicy::Hold,
        },
        Drive::Manual {
            u: 0.5,
            filters: FilterPolicy::Run,
        },
    ];
    let mut cols = [0.0f64; 32];
    count(|| {
        let (mut steps, mut faults, mut evals, mut bad_u) = (0, 0, 0, 0);
        for (k, s) in input.iter().enumerate() {
            if k % 500 == 0 {
                let mode = if (k / 500) % 2 == 0 {
                    Mode::Manual { u: 0.01 }
                } else {
                    Mode::Auto
                };
                manual.set_mode(mode).unwrap();
            }
            for c in [&mut auto, &mut manual] {
                let o = c.step(s.x1, s.r, s.known, s.dt);
                steps += 1;
                faults += usize::from(o.fault.is_some());
                if !(o.u >= u_min && o.u <= u_max) {
                    bad_u += 1;
                }
                o.signals.write_values(&mut cols);
                black_box(&cols);
            }
            let inp = Inputs {
                x1: s.x1,
                r: s.r,
                known: s.known,
            };
            let mut x = *auto.state();
            for d in drives {
                black_box(L::evaluate(&p, &x, &inp, d));
                evals += 1;
            }
            L::start_bumpless(&p, &mut x, &inp, 0.01);
            black_box(x);
        }
        (steps, faults, evals, bad_u)
    })
}

fn main() {
    let ((allocs, _, _), v) = count(|| black_box(vec![1.0f64; 16]));
    assert!(allocs >= 1, "the counting allocator is not installed");
    drop(v);
    let input = samples(4000);
    let pid_p = pid::Params {
        k: 5.0,
        t_i: 0.5,
        t_d: 0.05,
        n_d: 10.0,
        b: 1.0,
        anti_windup: pid::AntiWindup::BackCalculation { t_t: 0.2 },
        u_min: 0.0,
        u_max: 0.2,
    };
    let adrc_p = adrc::Params {
        omega_o: 60.0,
        omega_c: 8.0,
        a_m: 2.0,
        b_m: 10.0,
        b0: None,
        f1a_floor: 1e-6,
        u_min: 0.0,
        u_max: 0.2,
    };
    let smc_p = smc::Params {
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
    let dsc_p = dsc::Params {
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
    };
    let results = [
        ("pid", drive::<pid::Pid, 2>(pid_p, [0.0; 2], &input)),
        ("adrc", drive::<adrc::Adrc, 5>(adrc_p, [0.0; 5], &input)),
        ("smc", drive::<smc::Smc, 4>(smc_p, [0.0; 4], &input)),
        ("dsc", drive::<dsc::Dsc, 7>(dsc_p, [0.0; 7], &input)),
    ];
    for (name, ((a, r, d), (steps, faults, evals, bad_u))) in results {
        assert_eq!(
            (a, r, d),
            (0, 0, 0),
            "{name}: allocations, reallocations, deallocations in {steps} steps, {evals} evaluations"
        );
        assert_eq!(steps, 8000);
        assert_eq!(evals, 12_000);
        assert!(faults > 2 * 7 * 40, "{name}: only {faults} faulty samples");
        assert_eq!(bad_u, 0, "{name}: outputs outside the limits");
    }
    println!("no_alloc_baselines: 1 passed, 0 failed");
}
