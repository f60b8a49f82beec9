//! A recorded time series in memory, column by column.

use std::path::{Path, PathBuf};

use super::{Columns, Row, Sink};

/// A recorded time series, column by column, keeping every `every`-th row. Its columns are the
/// run's ([`Sink::begin`]) or a CSV file's header ([`Trace::read_csv`]).
#[derive(Clone, Debug, PartialEq)]
pub struct Trace {
    /// Column names.
    pub names: Vec<String>,
    /// Column values.
    pub columns: Vec<Vec<f64>>,
    layout: Option<Columns>,
    every: usize,
    seen: usize,
}

/// A time-series CSV file that could not be read or written.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum TraceError {
    /// The file could not be opened, read or written, or its records are malformed.
    #[error("{}: {source}", path.display())]
    Csv {
        /// The file.
        path: PathBuf,
        /// What went wrong.
        #[source]
        source: csv::Error,
    },
    /// A cell is not a number.
    #[error("{}: row {row}, column {column}: `{cell}` is not a number", path.display())]
    Cell {
        /// The file.
        path: PathBuf,
        /// Line of the file (the header is line 1).
        row: usize,
        /// Column name.
        column: String,
        /// The cell's text.
        cell: String,
    },
}

impl Trace {
    /// An empty trace keeping every `every`-th row, with the columns of the run it is given to
    /// (a run calls [`Sink::begin`] first; rows recorded before any `begin` are not kept).
    #[must_use]
    pub fn new(every: usize) -> Self {
        Self {
            names: Vec::new(),
            columns: Vec::new(),
            layout: None,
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
            .and_then(|i| self.columns.get(i))
            .map(Vec::as_slice)
    }

    /// Writes the trace as CSV with a header row (numbers as `{:e}`, as [`super::CsvSink`]).
    ///
    /// # Errors
    /// [`TraceError::Csv`] naming the path.
    pub fn write_csv(&self, path: &Path) -> Result<(), TraceError> {
        let err = |source| TraceError::Csv {
            path: path.to_path_buf(),
            source,
        };
        let mut w = csv::Writer::from_path(path).map_err(err)?;
        w.write_record(&self.names).map_err(err)?;
        let mut rec = Vec::with_capacity(self.names.len());
        for i in 0..self.len() {
            rec.clear();
            for c in &self.columns {
                rec.push(format!("{:e}", c.get(i).copied().unwrap_or(f64::NAN)));
            }
            w.write_record(&rec).map_err(err)?;
        }
        w.flush().map_err(|e| err(e.into()))
    }

    /// Reads a CSV written by [`Trace::write_csv`] (or any numeric CSV with a header).
    ///
    /// # Errors
    /// [`TraceError::Csv`] for I/O errors and ragged rows, [`TraceError::Cell`] for a cell that
    /// is not a number, naming the path, row and column.
    pub fn read_csv(path: &Path) -> Result<Self, TraceError> {
        let err = |source| TraceError::Csv {
            path: path.to_path_buf(),
            source,
        };
        let mut r = csv::Reader::from_path(path).map_err(err)?;
        let names: Vec<String> = r
            .headers()
            .map_err(err)?
            .iter()
            .map(str::to_string)
            .collect();
        let mut columns = vec![Vec::new(); names.len()];
        for (i, rec) in r.records().enumerate() {
            let rec = rec.map_err(err)?;
            for ((cell, col), name) in rec.iter().zip(columns.iter_mut()).zip(&names) {
                let v: f64 = cell.parse().map_err(|_| TraceError::Cell {
                    path: path.to_path_buf(),
                    row: i + 2,
                    column: name.clone(),
                    cell: cell.to_string(),
                })?;
                col.push(v);
            }
        }
        Ok(Self {
            names,
            columns,
            layout: None,
            every: 1,
            seen: 0,
        })
    }
}

impl Sink for Trace {
    fn begin(&mut self, columns: &Columns) {
        self.names = columns.names().to_vec();
        self.columns = vec![Vec::new(); self.names.len()];
        self.layout = Some(columns.clone());
        self.seen = 0;
    }

    fn record(&mut self, row: &Row<'_>) {
        let keep = self.seen.is_multiple_of(self.every);
        self.seen += 1;
        let Some(layout) = self.layout.as_ref().filter(|_| keep) else {
            return;
        };
        let mut cols = self.columns.iter_mut();
        layout.for_each_value(row, |v| {
            if let Some(c) = cols.next() {
                c.push(v);
            }
        });
    }
}
