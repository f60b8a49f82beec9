//! In-process timing of whole scenario runs: warm-up runs untimed, then each timed run on its
//! own with a monotonic clock, without files or plots.
//!
//! The [`BenchSink`] picks what receives the rows:
//!
//! - [`BenchSink::Discard`]: [`Discard`] wants no rows, so the run computes none: the solve
//!   alone (integration and controller), whatever `simulation.output_dt` says;
//! - [`BenchSink::Metrics`]: a [`MetricsAccumulator`] (what the claims report and sweeps need):
//!   every row of the output grid is interpolated, its signals evaluated and accumulated;
//! - [`BenchSink::Trace`]: a full in-memory [`Trace`] of every row (what keeping the trajectory
//!   costs).
//!
//! The integrator work (steps, right-hand-side evaluations) is that of one run; every run of a
//! scenario does the same work, with any sink (rows are interpolated, the solver's steps do not
//! depend on them).

use std::time::Instant;

use crate::claims::metrics_config;
use crate::metrics::MetricsAccumulator;
use crate::record::{Discard, Trace};
use crate::run::{run as run_scenario, RunError, RunSummary};
use crate::scenario::Scenario;

/// What receives the rows of a timed run.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum BenchSink {
    /// No rows at all: the solve alone.
    Discard,
    /// Rows on the output grid, streamed into the metrics of the claims report.
    Metrics,
    /// Rows on the output grid, every one kept in memory.
    Trace,
}

impl BenchSink {
    /// The sink's name in reports: `discard`, `metrics`, `trace`.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::Discard => "discard",
            Self::Metrics => "metrics",
            Self::Trace => "trace",
        }
    }

    /// One run of `sc` into a fresh sink of this kind.
    ///
    /// # Errors
    /// The run's error.
    pub fn run(self, sc: &Scenario) -> Result<RunSummary, RunError> {
        match self {
            Self::Discard => run_scenario(sc, &mut Discard),
            Self::Metrics => {
                let mut acc = MetricsAccumulator::new(metrics_config(sc));
                let s = run_scenario(sc, &mut acc)?;
                std::hint::black_box(acc.finish());
                Ok(s)
            }
            Self::Trace => {
                let mut tr = Trace::new(1);
                let s = run_scenario(sc, &mut tr)?;
                std::hint::black_box(tr.len());
                Ok(s)
            }
        }
    }
}

/// Why a benchmark stopped.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum BenchError {
    /// No timed run was asked for.
    #[error("at least one timed run is needed")]
    NoRepeats,
    /// A run could not finish.
    #[error("{0}")]
    Run(#[from] RunError),
}

/// The timings of one scenario.
#[derive(Clone, Debug)]
pub struct Timing {
    /// Wall time of each timed run (s), sorted, never empty.
    times: Vec<f64>,
    /// The summary of the last run.
    pub summary: RunSummary,
}

impl Timing {
    /// Wall times of the timed runs (s), sorted.
    #[must_use]
    pub fn times(&self) -> &[f64] {
        &self.times
    }
    /// Median wall time (s).
    #[must_use]
    pub fn median(&self) -> f64 {
        median(&self.times)
    }
    /// Shortest wall time (s).
    #[must_use]
    pub fn min(&self) -> f64 {
        self.times.first().copied().unwrap_or(f64::NAN)
    }
    /// Longest wall time (s).
    #[must_use]
    pub fn max(&self) -> f64 {
        self.times.last().copied().unwrap_or(f64::NAN)
    }
}

/// Median of sorted values (mean of the middle two for an even count; NaN when empty).
#[must_use]
pub fn median(sorted: &[f64]) -> f64 {
    let n = sorted.len();
    let mid = sorted.get(n / 2).copied().unwrap_or(f64::NAN);
    if n % 2 == 1 {
        return mid;
    }
    match (n / 2).checked_sub(1).and_then(|i| sorted.get(i)) {
        Some(lo) => 0.5 * (lo + mid),
        None => f64::NAN,
    }
}

/// Runs `sc` `warmup` times untimed, then `repeats` times, each timed on its own.
///
/// # Errors
/// [`BenchError::NoRepeats`] for `repeats == 0`, or the first run that fails.
pub fn time_scenario(
    sc: &Scenario,
    sink: BenchSink,
    warmup: u32,
    repeats: u32,
) -> Result<Timing, BenchError> {
    if repeats == 0 {
        return Err(BenchError::NoRepeats);
    }
    for _ in 0..warmup {
        std::hint::black_box(sink.run(sc)?);
    }
    let mut times = Vec::with_capacity(repeats as usize);
    let mut summary = RunSummary::default();
    for _ in 0..repeats {
        let t0 = Instant::now();
        let s = sink.run(sc)?;
        times.push(t0.elapsed().as_secs_f64());
        std::hint::black_box(&s);
        summary = s;
    }
    times.sort_by(f64::total_cmp);
    Ok(Timing { times, summary })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn median_of_odd_and_even_counts() {
        assert_eq!(median(&[1.0, 2.0, 9.0]), 2.0);
        assert_eq!(median(&[1.0, 2.0, 4.0, 9.0]), 3.0);
        assert_eq!(median(&[5.0]), 5.0);
        assert!(median(&[]).is_nan());
    }

    #[test]
    fn no_timed_run_is_an_error_and_timings_are_sorted() {
        let sc =
            Scenario::from_toml_str(include_str!("../../../scenarios/paper-case2.toml")).unwrap();
        assert_eq!(
            time_scenario(&sc, BenchSink::Discard, 0, 0).unwrap_err(),
            BenchError::NoRepeats
        );
        let t = time_scenario(&sc, BenchSink::Discard, 0, 3).unwrap();
        assert_eq!(t.times().len(), 3);
        assert!(t.min() <= t.median() && t.median() <= t.max());
        assert!(t.summary.segments > 0);
    }
}
