//! Streaming rows to a CSV file as they arrive: memory does not grow with the horizon.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use super::{Columns, Row, Sink};

/// Streams rows to a CSV file: the header at [`Sink::begin`], one record per row, numbers as
/// `{:e}` (the shortest text that reads back to the same `f64`).
pub struct CsvSink {
    writer: csv::Writer<std::io::BufWriter<std::fs::File>>,
    path: PathBuf,
    layout: Option<Columns>,
    cell: String,
    error: Option<csv::Error>,
    rows: usize,
}

/// A time-series CSV file that could not be created or written.
#[derive(Debug, thiserror::Error)]
#[error("{}: {source}", path.display())]
pub struct CsvError {
    /// The file.
    pub path: PathBuf,
    /// What went wrong.
    #[source]
    pub source: csv::Error,
}

impl CsvSink {
    /// Creates the file; the header is written when the run begins ([`Sink::begin`]; rows
    /// recorded before any `begin` are not written).
    ///
    /// # Errors
    /// The file cannot be created: a [`CsvError`] naming the path.
    pub fn create(path: &Path) -> Result<Self, CsvError> {
        let file = std::fs::File::create(path).map_err(|e| CsvError {
            path: path.to_path_buf(),
            source: csv::Error::from(e),
        })?;
        Ok(Self {
            writer: csv::Writer::from_writer(std::io::BufWriter::new(file)),
            path: path.to_path_buf(),
            layout: None,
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
        let res = match self.error.take() {
            Some(e) => Err(e),
            None => self.writer.flush().map_err(csv::Error::from),
        };
        res.map(|()| self.rows).map_err(|source| CsvError {
            path: self.path,
            source,
        })
    }

    fn keep_first_error(&mut self, res: Result<(), csv::Error>) {
        if let Err(e) = res {
            self.error.get_or_insert(e);
        }
    }
}

impl Sink for CsvSink {
    fn begin(&mut self, columns: &Columns) {
        let res = self.writer.write_record(columns.names());
        self.keep_first_error(res);
        self.layout = Some(columns.clone());
    }

    fn record(&mut self, row: &Row<'_>) {
        if self.error.is_some() {
            return;
        }
        let Some(layout) = &self.layout else {
            return;
        };
        let mut res = Ok(());
        layout.for_each_value(row, |v| {
            if res.is_ok() {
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
