//! Built-in plants against their expression twins (`scenarios/expression-*.toml`), continuous
//! runs of paper case 2 and of the mass–spring–damper at the shipped accuracy, side by side:
//!
//! - `discard`: the solve alone (no rows computed);
//! - `rows`: every row computed and dropped (the plant is also evaluated for each row's δ's,
//!   known terms and extras).
//!
//! Before the criterion groups, the same pairs are timed *interleaved* (built-in, twin, built-in,
//! …, 41 rounds each after 5 warm-up rounds) and the medians, minima and their ratios are printed:
//! on a shared machine the load drifts between criterion groups, not within one round.
//!
//! Run with `cargo bench -p dzctl-sim --bench expression_plant`; results are in
//! `docs/PERFORMANCE.md` ("Expression plants").

// Bench code: its setup fails by panicking, and it may print what it measured.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
#![allow(clippy::print_stdout, clippy::print_stderr)]

use std::hint::black_box;
use std::path::Path;
use std::time::{Duration, Instant};

use criterion::{criterion_group, criterion_main, Criterion};
use dzctl_sim::record::{Discard, Row, Sink};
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

const PAIRS: [(&str, &str, &str); 2] = [
    ("case2", "paper-case2.toml", "expression-reactor-case2.toml"),
    (
        "msd",
        "mass-spring-damper.toml",
        "expression-mass-spring-damper.toml",
    ),
];

fn time_rows(sc: &Scenario) -> f64 {
    let clock = Instant::now();
    let mut n = CountRows(0);
    run(black_box(sc), &mut n).expect("run");
    black_box(n.0);
    clock.elapsed().as_secs_f64()
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Built-in and twin timed alternately, rows computed (the `rows` sink).
fn interleaved() {
    for (label, builtin, expression) in PAIRS {
        let (a, b) = (load(builtin), load(expression));
        let (mut ta, mut tb) = (Vec::new(), Vec::new());
        for round in 0..46 {
            let (x, y) = (time_rows(&a), time_rows(&b));
            if round >= 5 {
                ta.push(x);
                tb.push(y);
            }
        }
        let (ma, mb) = (median(&mut ta), median(&mut tb));
        eprintln!(
            "interleaved {label}/rows: built-in median {:.3} ms (min {:.3}), expression median \
             {:.3} ms (min {:.3}); ratio of medians {:.2}, of minima {:.2}",
            ma * 1e3,
            ta[0] * 1e3,
            mb * 1e3,
            tb[0] * 1e3,
            mb / ma,
            tb[0] / ta[0]
        );
    }
}

fn bench_twins(c: &mut Criterion) {
    interleaved();
    for (label, builtin, expression) in PAIRS {
        let mut g = c.benchmark_group(label);
        for (kind, file) in [("builtin", builtin), ("expression", expression)] {
            let sc = load(file);
            g.bench_function(format!("{kind}/discard"), |b| {
                b.iter(|| black_box(run(black_box(&sc), &mut Discard).expect("run")));
            });
            g.bench_function(format!("{kind}/rows"), |b| {
                b.iter(|| {
                    let mut n = CountRows(0);
                    run(black_box(&sc), &mut n).expect("run");
                    black_box(n.0)
                });
            });
        }
        g.finish();
    }
}

fn config() -> Criterion {
    Criterion::default()
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(3))
        .sample_size(20)
}

criterion_group! {
    name = benches;
    config = config();
    targets = bench_twins
}
criterion_main!(benches);
