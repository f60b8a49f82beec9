//! Proof that evaluating an expression plant allocates nothing: [`Plant::derivative`],
//! [`Plant::known`] and [`Plant::extra_values`] of the shipped expression reactor, thousands
//! of calls each, under a counting global allocator ([`stats_alloc`]; the workspace forbids
//! `unsafe`). Runs without the test harness, so no other thread allocates meanwhile.

// Test code: its helpers fail by panicking, and it may print what it measured.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
#![allow(clippy::print_stdout, clippy::print_stderr)]

use std::alloc::System;
use std::hint::black_box;

use dzctl_sim::scenario::Scenario;
use stats_alloc::{Region, StatsAlloc, INSTRUMENTED_SYSTEM};

#[global_allocator]
static GLOBAL: &StatsAlloc<System> = &INSTRUMENTED_SYSTEM;

fn count<R>(f: impl FnOnce() -> R) -> (usize, R) {
    let region = Region::new(GLOBAL);
    let r = f();
    let s = region.change();
    (s.allocations + s.reallocations, r)
}

fn main() {
    let (a, v) = count(|| black_box(vec![1.0f64; 16]));
    assert!(a >= 1, "the counting allocator is not installed");
    drop(v);

    let text = include_str!("../../../scenarios/expression-reactor-case2.toml").replace(
        "\"q_bf\",      ",
        "\"q_bf + 0.01*step(t - 1) + 0.0*square(t, 0.5)\",",
    );
    assert!(text.contains("step(t - 1)"), "the switching terms are in");
    let sc = Scenario::from_toml_str(&text).expect("valid");
    assert!(sc.plant().has_jumps());
    let plant = sc.plant();
    let n = plant.dim();
    let x0 = plant.initial_state();
    let mut dx = [0.0; 16];
    let mut extras = [0.0; 16];
    let ne = plant.extra_names().len();
    let (allocs, acc) = count(|| {
        let mut acc = 0.0;
        for k in 0..5000 {
            let t = k as f64 * 0.003;
            let mut x = x0;
            x[0] = 0.001 * t;
            x[1] = 0.05 * (t).sin().abs();
            plant.derivative(t, &x[..n], 0.1, &mut dx[..n]);
            let kt = plant.known(t, &x[..n]);
            plant.extra_values(t, &x[..n], &mut extras[..ne]);
            acc += dx[0] + dx[1] + dx[2] + kt.f_1a + extras[1];
        }
        black_box(acc)
    });
    assert!(acc.is_finite());
    assert_eq!(
        allocs, 0,
        "expression plant evaluation allocated {allocs} times"
    );
    println!("expr_no_alloc: 1 passed, 0 failed");
}
