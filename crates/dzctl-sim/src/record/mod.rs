//! Recording: one [`Row`] per output time, whatever the controller; the [`Columns`] a run
//! records; sinks that keep rows in memory ([`Trace`]), stream them to CSV
//! ([`CsvSink`]) or reduce them ([`crate::metrics::MetricsAccumulator`]).
//!
//! A run first tells its sink what it will record ([`Sink::begin`] with the run's [`Columns`]),
//! then sends its rows in time order.

mod columns;
mod csv_sink;
mod trace;

pub use columns::{Column, Columns, PAPER_COLUMNS};
pub use csv_sink::{CsvError, CsvSink};
pub use trace::{Trace, TraceError};

use crate::controller::CoreSignals;

/// Everything known at one output time.
#[derive(Clone, Copy, Debug)]
pub struct Row<'a> {
    /// Time.
    pub t: f64,
    /// Plant states (x1, x2, …).
    pub x: &'a [f64],
    /// Command r.
    pub r: f64,
    /// The signals every controller has: u_nc, u and y_d where a reference model exists.
    pub core: CoreSignals,
    /// The controller's own signals, in the order of [`Columns::own`].
    pub own: &'a [f64],
    /// True δ1 (eq. 4a) of the plant with the scenario's `b_m`.
    pub delta1: f64,
    /// True δ2 (eq. 11) with the scenario's `a_2`, so that `dx̄2/dt = −a_2 x̄2 + δ2`.
    pub delta2: f64,
    /// `−f_1a` of the known terms at this instant (true x1).
    pub neg_f1a: f64,
    /// Plant extras (e.g. v, C_bi), in the order of [`Columns::extras`].
    pub extras: &'a [f64],
    /// The loop is closed.
    pub closed: bool,
    /// Controller samples since the previous row (this row's included) whose output did not
    /// come from the control law (a guarded fault: the input was held or fell back); always 0 in
    /// continuous runs.
    pub faults: usize,
    /// This row's own sample was faulty: its signals are the guarded output (u held or fallback,
    /// other signals possibly non-finite), not the law's.
    pub faulty: bool,
}

/// Receives a run's columns, then its rows in time order.
pub trait Sink {
    /// What the run records; called once, before the first row. The default ignores it.
    fn begin(&mut self, columns: &Columns) {
        let _ = columns;
    }
    /// One row.
    fn record(&mut self, row: &Row<'_>);
    /// False when the sink ignores rows: a run then computes none (benchmarks of the solve).
    fn wants_rows(&self) -> bool {
        true
    }
}

impl<A: Sink, B: Sink> Sink for (A, B) {
    fn begin(&mut self, columns: &Columns) {
        self.0.begin(columns);
        self.1.begin(columns);
    }
    fn record(&mut self, row: &Row<'_>) {
        self.0.record(row);
        self.1.record(row);
    }
    fn wants_rows(&self) -> bool {
        self.0.wants_rows() || self.1.wants_rows()
    }
}

impl<S: Sink + ?Sized> Sink for &mut S {
    fn begin(&mut self, columns: &Columns) {
        (**self).begin(columns);
    }
    fn record(&mut self, row: &Row<'_>) {
        (**self).record(row);
    }
    fn wants_rows(&self) -> bool {
        (**self).wants_rows()
    }
}

/// An optional sink: `None` records nothing (an output that was not asked for).
impl<S: Sink> Sink for Option<S> {
    fn begin(&mut self, columns: &Columns) {
        if let Some(s) = self {
            s.begin(columns);
        }
    }
    fn record(&mut self, row: &Row<'_>) {
        if let Some(s) = self {
            s.record(row);
        }
    }
    fn wants_rows(&self) -> bool {
        self.as_ref().is_some_and(Sink::wants_rows)
    }
}

/// A sink that drops everything.
#[derive(Debug, Default, Clone, Copy)]
pub struct Discard;

impl Sink for Discard {
    fn record(&mut self, _row: &Row<'_>) {}
    fn wants_rows(&self) -> bool {
        false
    }
}
