//! Built-in plants against their expression twins (`scenarios/expression-*.toml`), continuous
//! runs of paper case 2 and of the mass–spring–damper at the shipped accuracy, side by side:
//!
//! - `discard`: the solve alone (no rows computed);
//! - `rows`: every row computed and dropped (the plant is also evaluated for each row's δ's,
//!   known terms and extras).
//!
//! Run with `cargo bench -p dzctl-sim --bench expression_plant`; results are in
//! `docs/PERFORMANCE.md` ("Expression plants").

use std::hint::black_box;
use std::path::Path;
use std::time::Duration;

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

fn bench_twins(c: &mut Criterion) {
    for (label, builtin, expression) in [
        ("case2", "paper-case2.toml", "expression-reactor-case2.toml"),
        (
            "msd",
            "mass-spring-damper.toml",
            "expression-mass-spring-damper.toml",
        ),
    ] {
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
