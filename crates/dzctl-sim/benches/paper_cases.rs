//! Criterion benchmarks of whole paper cases, at the accuracy `dzctl reproduce` uses (the shipped
//! scenario files: BDF, rtol 1e-8, atol 1e-12, rows every 0.001 min), with four sinks:
//!
//! - `discard`: [`Discard`] wants no rows, so the run computes none: the solve alone;
//! - `rows`: a sink that wants every row and drops it: the cost of the 8,001/12,001 rows
//!   themselves (interpolation, signals, true δ's, extras) without any consumer;
//! - `metrics`: the streaming [`MetricsAccumulator`] behind the claims report;
//! - `trace`: a full in-memory [`Trace`] of every row (what keeping the trajectory costs).
//!
//! Run with `cargo bench -p dzctl-sim --bench paper_cases`; results are in
//! `docs/PERFORMANCE.md`.

// Bench code: its setup fails by panicking, and it may print what it measured.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
#![allow(clippy::print_stdout, clippy::print_stderr)]

use std::hint::black_box;
use std::path::Path;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, Criterion};
use dzctl_sim::claims::metrics_config;
use dzctl_sim::metrics::MetricsAccumulator;
use dzctl_sim::record::{Discard, Row, Sink, Trace};
use dzctl_sim::run::run;
use dzctl_sim::scenario::Scenario;

fn load(name: &str) -> Scenario {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenarios")
        .join(name);
    Scenario::load(&p).unwrap_or_else(|e| panic!("{e}"))
}

/// Wants every row and only counts them.
struct CountRows(usize);

impl Sink for CountRows {
    fn record(&mut self, row: &Row<'_>) {
        black_box(row);
        self.0 += 1;
    }
}

fn bench_cases(c: &mut Criterion) {
    for (label, file) in [("case1", "paper-case1.toml"), ("case2", "paper-case2.toml")] {
        let sc = load(file);
        let s = run(&sc, &mut CountRows(0)).expect("run");
        eprintln!(
            "{label}: {} steps, {} rhs evals, {} Jacobians, {} segments, {} rows per run with rows \
             (none with discard)",
            s.stats.steps, s.stats.rhs_evals, s.stats.jacobian_evals, s.segments, s.rows
        );
        let mut g = c.benchmark_group(label);
        g.bench_function("discard", |b| {
            b.iter(|| black_box(run(black_box(&sc), &mut Discard).expect("run")));
        });
        g.bench_function("rows", |b| {
            b.iter(|| {
                let mut n = CountRows(0);
                run(black_box(&sc), &mut n).expect("run");
                black_box(n.0)
            });
        });
        g.bench_function("metrics", |b| {
            b.iter(|| {
                let mut acc = MetricsAccumulator::new(metrics_config(&sc));
                run(black_box(&sc), &mut acc).expect("run");
                black_box(acc.finish())
            });
        });
        g.bench_function("trace", |b| {
            b.iter(|| {
                let mut tr = Trace::new(1);
                run(black_box(&sc), &mut tr).expect("run");
                black_box(tr.len())
            });
        });
        g.finish();
    }
}

fn config() -> Criterion {
    Criterion::default()
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(4))
        .sample_size(20)
}

criterion_group! {
    name = benches;
    config = config();
    targets = bench_cases
}
criterion_main!(benches);
