//! `dzctl_step`, `dzctl_set_mode` and `dzctl_mode` allocate nothing, faults included, under a
//! counting global allocator (the core's `no_alloc` test does the same for `Controller::step`).
//! Runs without the test harness, so no other thread allocates while the region is open.

// It calls the C entry points it tests.
#![allow(unsafe_code)]
// Test code: its helpers fail by panicking, and it may print what it measured.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
#![allow(clippy::print_stdout, clippy::print_stderr)]

use std::alloc::System;
use std::hint::black_box;
use std::ptr;

use dzctl::*;
use stats_alloc::{Region, StatsAlloc, INSTRUMENTED_SYSTEM};

#[global_allocator]
static GLOBAL: &StatsAlloc<System> = &INSTRUMENTED_SYSTEM;

fn main() {
    let p = DzctlPaperParams {
        eps: 0.003,
        k_o: 0.2,
        a_2: 10.0,
        gamma_a: 1.0,
        gamma_b: 1.0,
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
    let init = DzctlPaperInit {
        x1_hat: 0.0,
        x2_hat: 0.0,
        theta_hat: [0.0; 2],
        t1f: 0.0,
        z1: 0.0,
        y_d: 0.0,
    };
    let mut h = ptr::null_mut();
    // SAFETY: valid pointers.
    let s = unsafe {
        dzctl_paper_new(
            &p,
            &init,
            ptr::null(),
            DZCTL_MODE_MANUAL,
            0.05,
            &mut h,
            ptr::null_mut(),
        )
    };
    assert_eq!(s, DzctlStatus::DzctlOk);
    // SAFETY: all-zero is a valid DzctlSignals; then initialised.
    let mut sig: DzctlSignals = unsafe { std::mem::zeroed() };
    // SAFETY: valid for writes.
    unsafe { dzctl_signals_init(&mut sig) };
    let inputs: Vec<(f64, f64)> = (0..5000)
        .map(|k| {
            let t = k as f64 * 0.002;
            let x1 = if k % 53 == 7 {
                f64::NAN
            } else {
                0.01 * (1.0 - (-t).exp())
            };
            (x1, if k % 211 == 3 { f64::INFINITY } else { 0.012 })
        })
        .collect();
    let region = Region::new(GLOBAL);
    let mut faults = 0u32;
    for (k, &(x1, r)) in inputs.iter().enumerate() {
        if k == 1000 || k == 3000 {
            // SAFETY: live handle.
            unsafe { dzctl_set_mode(h, DZCTL_MODE_AUTO, 0.0, ptr::null_mut()) };
        }
        if k == 2000 {
            // SAFETY: live handle.
            unsafe { dzctl_set_mode(h, DZCTL_MODE_MANUAL, 0.07, ptr::null_mut()) };
        }
        let known = DzctlKnownTerms {
            f_1a: -(3.0 - x1) / 2.0,
            f_1b: 0.0,
            f_2c: 0.0,
        };
        // SAFETY: live handle, valid signals.
        let u = unsafe { dzctl_step(h, x1, r, known, 0.002, &mut sig) };
        black_box(u);
        // SAFETY: live handle.
        black_box(unsafe { dzctl_mode(h) });
        faults += u32::from(sig.fault != DZCTL_FAULT_NONE);
    }
    let st = region.change();
    assert!(faults > 100, "faults exercised: {faults}");
    assert_eq!(
        (st.allocations, st.reallocations, st.deallocations),
        (0, 0, 0),
        "dzctl_step allocated"
    );
    // SAFETY: live handle.
    unsafe { dzctl_free(h) };
    println!("ffi no_alloc: 5000 dzctl_step calls ({faults} faulty), 0 allocations");
    println!("no_alloc: 1 passed, 0 failed");
}
