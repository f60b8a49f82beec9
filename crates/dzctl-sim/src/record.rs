//! Recording: one row per output time, sinks that keep or stream rows, and the CSV format.

use std::path::Path;

use dzctl_core::Signals;

/// Everything known at one output time.
#[derive(Clone, Copy, Debug)]
pub struct Row<'a> {
    /// Time.
    pub t: f64,
    /// Plant states (x1, x2, …).
    pub x: &'a [f64],
    /// Observer and controller signals.
    pub sig: &'a Signals,
    /// Command r.
    pub r: f64,
    /// True δ1 (eq. 4a).
    pub delta1: f64,
    /// True δ2 (eq. 11), so that `dx̄2/dt = −a_2 x̄2 + δ2`.
    pub delta2: f64,
    /// `−f_1a` of the known terms at this instant (true x1).
    pub neg_f1a: f64,
    /// Plant extras (e.g. v, C_bi).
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

/// Receives rows in time order.
pub trait Sink {
    /// One row.
    fn record(&mut self, row: &Row<'_>);
    /// False when the sink ignores rows: a run then computes none (benchmarks of the solve).
    fn wants_rows(&self) -> bool {
        true
    }
}

impl<A: Sink, B: Sink> Sink for (A, B) {
    fn record(&mut self, row: &Row<'_>) {
        self.0.record(row);
        self.1.record(row);
    }
    fn wants_rows(&self) -> bool {
        self.0.wants_rows() || self.1.wants_rows()
    }
}

impl<S: Sink + ?Sized> Sink for &mut S {
    fn record(&mut self, row: &Row<'_>) {
        (**self).record(row);
    }
    fn wants_rows(&self) -> bool {
        (**self).wants_rows()
    }
}

/// An optional sink: `None` records nothing (an output that was not asked for).
impl<S: Sink> Sink for Option<S> {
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

/// The fixed leading columns of every time series, in order.
pub const BASE_COLUMNS: [&str; 15] = [
    "t", "x1", "x2", "x1_hat", "x2_hat", "theta1", "theta2", "y_d", "r", "e1", "e2", "u_nc", "u",
    "T1", "T1f",
];

/// Columns after the base ones, before the plant's extras.
pub const SIGNAL_COLUMNS: [&str; 6] = ["x2df", "f_v1", "yd_dot", "delta1", "delta2", "closed"];

/// A recorded time series, column by column, keeping every `every`-th row.
#[derive(Clone, Debug, PartialEq)]
pub struct Trace {
    /// Column names.
    pub names: Vec<String>,
    /// Column values.
    pub columns: Vec<Vec<f64>>,
    every: usize,
    seen: usize,
}

impl Trace {
    /// An empty trace with the base columns, the signal columns and `extras`.
    #[must_use]
    pub fn new(extras: &[&str], every: usize) -> Self {
        let names = column_names(extras);
        let columns = vec![Vec::new(); names.len()];
        Self {
            names,
            columns,
            every: every.max(1),
            seen: 0,
        }
    }

    /// Number of rows.
    #[must_use]
    pub fn len(&self) -> usize {
        self.columns.first().map_or(0, Vec::len)
    }

    /// True when no row was kept.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The column called `name`.
    #[must_use]
    pub fn column(&self, name: &str) -> Option<&[f64]> {
        self.names
            .iter()
            .position(|n| n == name)
            .map(|i| self.columns[i].as_slice())
    }

    /// Writes the trace as CSV with a header row.
    ///
    /// # Errors
    /// I/O or CSV errors, as text naming the path.
    pub fn write_csv(&self, path: &Path) -> Result<(), String> {
        let err = |e: &dyn std::fmt::Display| format!("{}: {e}", path.display());
        let mut w = csv::Writer::from_path(path).map_err(|e| err(&e))?;
        w.write_record(&self.names).map_err(|e| err(&e))?;
        let mut rec = Vec::with_capacity(self.names.len());
        for i in 0..self.len() {
            rec.clear();
            for c in &self.columns {
                rec.push(format!("{:e}", c[i]));
            }
            w.write_record(&rec).map_err(|e| err(&e))?;
        }
        w.flush().map_err(|e| err(&e))
    }

    /// Reads a CSV written by [`Trace::write_csv`] (or any numeric CSV with a header).
    ///
    /// # Errors
    /// I/O errors, ragged rows or non-numeric cells, as text naming the path, row and column.
    pub fn read_csv(path: &Path) -> Result<Self, String> {
        let err = |e: &dyn std::fmt::Display| format!("{}: {e}", path.display());
        let mut r = csv::Reader::from_path(path).map_err(|e| err(&e))?;
        let names: Vec<String> = r
            .headers()
            .map_err(|e| err(&e))?
            .iter()
            .map(str::to_string)
            .collect();
        let mut columns = vec![Vec::new(); names.len()];
        for (i, rec) in r.records().enumerate() {
            let rec = rec.map_err(|e| err(&e))?;
            for (j, cell) in rec.iter().enumerate() {
                let v: f64 = cell.parse().map_err(|_| {
                    format!(
                        "{}: row {}, column {}: `{cell}` is not a number",
                        path.display(),
                        i + 2,
                        names[j]
                    )
                })?;
                columns[j].push(v);
            }
        }
        Ok(Self {
            names,
            columns,
            every: 1,
            seen: 0,
        })
    }
}

/// Column names for a plant with `extras`.
#[must_use]
pub fn column_names(extras: &[&str]) -> Vec<String> {
    BASE_COLUMNS
        .iter()
        .chain(SIGNAL_COLUMNS.iter())
        .chain(extras.iter())
        .map(|s| (*s).to_string())
        .collect()
}

/// The values of a row in column order (base, signal, extras), passed to `f` one by one.
fn for_each_value(row: &Row<'_>, mut f: impl FnMut(f64)) {
    let s = row.sig;
    let base = [
        row.t,
        row.x[0],
        row.x[1],
        s.x1_hat,
        s.x2_hat,
        s.theta_hat[0],
        s.theta_hat[1],
        s.y_d,
        row.r,
        s.e1,
        s.e2,
        s.u_nc,
        s.u,
        s.t1,
        s.t1f,
        s.x2df,
        s.f_v1,
        s.yd_dot,
        row.delta1,
        row.delta2,
        if row.closed { 1.0 } else { 0.0 },
    ];
    for v in base.iter().chain(row.extras) {
        f(*v);
    }
}

impl Sink for Trace {
    fn record(&mut self, row: &Row<'_>) {
        let keep = self.seen.is_multiple_of(self.every);
        self.seen += 1;
        if !keep {
            return;
        }
        let mut cols = self.columns.iter_mut();
        for_each_value(row, |v| {
            if let Some(c) = cols.next() {
                c.push(v);
            }
        });
    }
}

/// Streams rows to a CSV file as they arrive: memory does not grow with the horizon.
pub struct CsvSink {
    writer: csv::Writer<std::io::BufWriter<std::fs::File>>,
    path: std::path::PathBuf,
    cell: String,
    error: Option<csv::Error>,
    rows: usize,
}

/// A time-series CSV file that could not be created or written.
#[derive(Debug, thiserror::Error)]
#[error("{}: {source}", path.display())]
pub struct CsvError {
    /// The file.
    pub path: std::path::PathBuf,
    /// What went wrong.
    #[source]
    pub source: csv::Error,
}

impl CsvSink {
    /// Creates the file and writes the header.
    ///
    /// # Errors
    /// The file cannot be created or written: a [`CsvError`] naming the path.
    pub fn create(path: &Path, extras: &[&str]) -> Result<Self, CsvError> {
        let fail = |source| CsvError {
            path: path.to_path_buf(),
            source,
        };
        let file = std::fs::File::create(path).map_err(|e| fail(csv::Error::from(e)))?;
        let mut writer = csv::Writer::from_writer(std::io::BufWriter::new(file));
        writer.write_record(column_names(extras)).map_err(fail)?;
        Ok(Self {
            writer,
            path: path.to_path_buf(),
            cell: String::new(),
            error: None,
            rows: 0,
        })
    }

    /// Flushes the file; returns the number of rows written, or the first write error.
    ///
    /// # Errors
    /// The first I/O error met while writing: a [`CsvError`] naming the path.
    pub fn finish(mut self) -> Result<usize, CsvError> {
        if let Some(source) = self.error.take() {
            return Err(CsvError {
                path: self.path,
                source,
            });
        }
        if let Err(e) = self.writer.flush() {
            return Err(CsvError {
                path: self.path,
                source: csv::Error::from(e),
            });
        }
        Ok(self.rows)
    }
}

impl Sink for CsvSink {
    fn record(&mut self, row: &Row<'_>) {
        if self.error.is_some() {
            return;
        }
        let mut res = Ok(());
        for_each_value(row, |v| {
            if res.is_ok() {
                use std::fmt::Write;
                self.cell.clear();
                let _ = write!(self.cell, "{v:e}");
                res = self.writer.write_field(&self.cell);
            }
        });
        let res = res.and_then(|()| self.writer.write_record(None::<&[u8]>));
        match res {
            Ok(()) => self.rows += 1,
            Err(e) => self.error = Some(e),
        }
    }
}
