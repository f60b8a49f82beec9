//! `dzctl.sweep`, `dzctl.merge`, `dzctl.sweep_merge` and the `SweepResult`.

use std::path::PathBuf;

use dzctl_sim::sweep::{
    self as simsweep, execute, manifest_json_string, merge_outputs, parse_output, runs_csv_string,
    summarize, write_outputs, ExecOptions, Manifest, Outcome, RunRecord, Shard,
};
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};

use crate::{errors, input};

/// The per-run table and the summary of a sweep, or of one shard of it.
///
/// `runs` is a dict of column -> 1-D array (the columns of `runs.csv`: `index`, `seed`, the
/// varied fields, the metrics (NaN for a failed run), `holds_<claim>` (bool), `claims_held`
/// (-1 for a failed run), `ok`, `error` (a list of str)); `summary` is `summary.json` as a
/// dict. Picklable (as the texts of `sweep.json` and `runs.csv`), so shards can be computed in
/// other processes and merged with `dzctl.merge`.
#[pyclass(module = "dzctl._dzctl", frozen)]
pub struct SweepResult {
    manifest: Manifest,
    records: Vec<RunRecord>,
}

fn shard_arg(py: Python<'_>, obj: Option<&Bound<'_, PyAny>>) -> PyResult<Option<Shard>> {
    let Some(obj) = obj else { return Ok(None) };
    if obj.is_none() {
        return Ok(None);
    }
    let text = if let Ok((k, n)) = obj.extract::<(i64, i64)>() {
        format!("{k}/{n}")
    } else if let Ok(s) = obj.extract::<String>() {
        s
    } else {
        return Err(errors::sweep(
            py,
            &simsweep::SweepError::Spec {
                file: None,
                field: "shard".into(),
                message: "expected \"K/N\" or a tuple (K, N), like (1, 4)".into(),
            },
        ));
    };
    text.parse::<Shard>()
        .map(Some)
        .map_err(|e| errors::sweep(py, &e))
}

/// Runs a Monte-Carlo sweep (or one shard of it) on this machine and returns a `SweepResult`.
///
/// `sweep` is a path to a sweep file, a TOML string or a dict with the structure of a file
/// (docs/sweeps.md; the `base` of a string or a dict is resolved from the current folder).
/// `shard` is `"K/N"` or `(K, N)`: only the runs i with i % N == K - 1, as
/// `dzctl sweep --shard K/N`. `threads` is the number of worker threads (default: one per
/// core). The GIL is released while the runs go on. For a sweep spread over a Dask cluster use
/// `dzctl.dask.sweep` (or `dzctl.sweep(..., client=...)` from the Python package).
///
/// Raises `SweepError` for an invalid sweep or shard.
#[pyfunction]
#[pyo3(name = "sweep", signature = (sweep, *, shard = None, threads = None))]
pub fn sweep_fn(
    py: Python<'_>,
    sweep: &Bound<'_, PyAny>,
    shard: Option<&Bound<'_, PyAny>>,
    threads: Option<usize>,
) -> PyResult<SweepResult> {
    let sw = input::sweep(sweep)?;
    let shard = shard_arg(py, shard)?;
    if threads == Some(0) {
        return Err(errors::sweep(
            py,
            &simsweep::SweepError::Spec {
                file: None,
                field: "threads".into(),
                message: "must be at least 1".into(),
            },
        ));
    }
    let opts = ExecOptions {
        shard,
        threads,
        trace_dir: None,
        setup: None,
    };
    let records = py
        .detach(|| execute(&sw, &opts, &|| {}))
        .map_err(|e| errors::run(e.to_string()))?;
    Ok(SweepResult {
        manifest: Manifest::new(&sw, shard),
        records,
    })
}

/// Reads and validates a sweep (path, TOML string or dict) without running it: returns
/// `name`, `runs`, `seed`, `fingerprint`, `fields` (the varied fields) and `claims`. Raises
/// `SweepError` when it is invalid.
#[pyfunction]
pub fn check_sweep<'py>(
    py: Python<'py>,
    sweep: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyDict>> {
    let sw = input::sweep(sweep)?;
    let d = PyDict::new(py);
    d.set_item("name", &sw.name)?;
    d.set_item("runs", sw.runs)?;
    d.set_item("seed", sw.seed)?;
    d.set_item("fingerprint", &sw.fingerprint)?;
    d.set_item("fields", sw.fields())?;
    d.set_item("claims", &sw.claim_ids)?;
    Ok(d)
}

/// Merges shard results (from `dzctl.sweep(..., shard=...)`, in any order) into the result of
/// the whole sweep, with the checks of `dzctl sweep-merge`: same sweep, same N, every shard
/// exactly once. The merged result writes the same files as the unsharded sweep.
///
/// Raises `SweepError` naming the shard that does not fit.
#[pyfunction]
pub fn merge(py: Python<'_>, shards: Vec<PyRef<'_, SweepResult>>) -> PyResult<SweepResult> {
    let parts = shards
        .iter()
        .enumerate()
        .map(|(i, s)| {
            let label = match s.manifest.shard {
                Some(sh) => format!("shard {sh} (item {i})"),
                None => format!("item {i} (not a shard)"),
            };
            (label, (s.manifest.clone(), s.records.clone()))
        })
        .collect();
    let (manifest, records) = merge_outputs(parts).map_err(|e| errors::sweep(py, &e))?;
    Ok(SweepResult { manifest, records })
}

/// Merges shard output folders written by `dzctl sweep --shard K/N` (or
/// `SweepResult.write`), as `dzctl sweep-merge` does.
#[pyfunction]
pub fn sweep_merge(py: Python<'_>, folders: Vec<PathBuf>) -> PyResult<SweepResult> {
    let (manifest, records) = simsweep::merge(&folders).map_err(|e| errors::sweep(py, &e))?;
    Ok(SweepResult { manifest, records })
}

/// Rebuilds a `SweepResult` from the texts of its `sweep.json` and `runs.csv` (unpickling).
#[pyfunction]
pub fn sweep_result_from_texts(
    py: Python<'_>,
    label: &str,
    manifest_json: &str,
    runs_csv: &str,
) -> PyResult<SweepResult> {
    let (manifest, records) =
        parse_output(label, manifest_json, runs_csv).map_err(|e| errors::sweep(py, &e))?;
    Ok(SweepResult { manifest, records })
}

#[pymethods]
impl SweepResult {
    /// Sweep name.
    #[getter]
    fn name(&self) -> &str {
        &self.manifest.name
    }

    /// `(K, N)` of a shard, or None for a whole sweep.
    #[getter]
    fn shard(&self) -> Option<(usize, usize)> {
        self.manifest.shard.map(|s| (s.k, s.n))
    }

    /// Fingerprint of the sweep (what shards must share to merge).
    #[getter]
    fn fingerprint(&self) -> &str {
        &self.manifest.fingerprint
    }

    /// Column names of `runs.csv`.
    #[getter]
    fn columns(&self) -> Vec<String> {
        self.manifest.columns()
    }

    /// Column -> 1-D array of the per-run table (see the class docs).
    #[getter]
    fn runs<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let m = &self.manifest;
        let d = PyDict::new(py);
        let recs = &self.records;
        let idx: Vec<i64> = recs.iter().map(|r| r.index as i64).collect();
        d.set_item("index", PyArray1::from_vec(py, idx))?;
        let seed: Vec<u64> = recs.iter().map(|r| r.seed).collect();
        d.set_item("seed", PyArray1::from_vec(py, seed))?;
        for (j, f) in m.fields.iter().enumerate() {
            let v: Vec<f64> = recs.iter().map(|r| r.values[j]).collect();
            d.set_item(f, PyArray1::from_vec(py, v))?;
        }
        for (j, name) in m.metrics.iter().enumerate() {
            let v: Vec<f64> = recs
                .iter()
                .map(|r| match &r.outcome {
                    Outcome::Ok { metrics, .. } => metrics[j],
                    Outcome::Failed(_) => f64::NAN,
                })
                .collect();
            d.set_item(name, PyArray1::from_vec(py, v))?;
        }
        for (j, id) in m.claims.iter().enumerate() {
            let v: Vec<bool> = recs
                .iter()
                .map(|r| matches!(&r.outcome, Outcome::Ok { holds, .. } if holds[j]))
                .collect();
            d.set_item(format!("holds_{id}"), PyArray1::from_vec(py, v))?;
        }
        let held: Vec<i64> = recs
            .iter()
            .map(|r| match &r.outcome {
                Outcome::Ok { holds, .. } => holds.iter().filter(|&&h| h).count() as i64,
                Outcome::Failed(_) => -1,
            })
            .collect();
        d.set_item("claims_held", PyArray1::from_vec(py, held))?;
        let ok: Vec<bool> = recs
            .iter()
            .map(|r| matches!(r.outcome, Outcome::Ok { .. }))
            .collect();
        d.set_item("ok", PyArray1::from_vec(py, ok))?;
        let err: Vec<String> = recs
            .iter()
            .map(|r| match &r.outcome {
                Outcome::Ok { .. } => String::new(),
                Outcome::Failed(e) => e.clone(),
            })
            .collect();
        d.set_item("error", err)?;
        Ok(d)
    }

    /// The per-run table as a `pandas.DataFrame` indexed by run index (needs pandas).
    fn to_pandas<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let pd = py.import("pandas").map_err(|_| {
            pyo3::exceptions::PyImportError::new_err(
                "SweepResult.to_pandas needs pandas: pip install pandas",
            )
        })?;
        let df = pd.getattr("DataFrame")?.call1((self.runs(py)?,))?;
        df.call_method1("set_index", ("index",))
    }

    /// `summary.json` as a dict: run counts, failures, quantiles of each metric, claim rates.
    #[getter]
    fn summary<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let sm = summarize(&self.manifest, &self.records);
        pythonize::pythonize(py, &sm).map_err(|e| errors::output(e.to_string()))
    }

    /// `summary.md` as text.
    fn summary_markdown(&self) -> String {
        simsweep::to_markdown(&summarize(&self.manifest, &self.records))
    }

    /// `runs.csv` as text, byte for byte what `write` (and `dzctl sweep`) writes.
    fn runs_csv(&self) -> String {
        runs_csv_string(&self.manifest, &self.records)
    }

    /// `sweep.json` as text.
    fn manifest_json(&self) -> String {
        manifest_json_string(&self.manifest)
    }

    /// Writes the files `dzctl sweep` writes (`runs.csv`, `sweep.json`, `summary.json`,
    /// `summary.md`, and with `plots` `histograms.png|svg`) into `out_dir`; returns the paths.
    #[pyo3(signature = (out_dir, *, plots = true))]
    fn write(&self, py: Python<'_>, out_dir: PathBuf, plots: bool) -> PyResult<Vec<PathBuf>> {
        py.detach(|| write_outputs(&out_dir, &self.manifest, &self.records, plots))
            .map(|(_, files)| files)
            .map_err(|e| errors::output(e.to_string()))
    }

    fn __len__(&self) -> usize {
        self.records.len()
    }

    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let f = py
            .import("dzctl._dzctl")?
            .getattr("sweep_result_from_texts")?;
        let label = match self.manifest.shard {
            Some(s) => format!("shard {s}"),
            None => self.manifest.name.clone(),
        };
        let args = (label, self.manifest_json(), self.runs_csv());
        PyTuple::new(py, [f, args.into_pyobject(py)?.into_any()])
    }

    fn __repr__(&self) -> String {
        let ok = self
            .records
            .iter()
            .filter(|r| matches!(r.outcome, Outcome::Ok { .. }))
            .count();
        let scope = match self.manifest.shard {
            Some(s) => format!("shard {s}, "),
            None => String::new(),
        };
        format!(
            "<dzctl.SweepResult {}: {scope}{} runs, {ok} finished>",
            self.manifest.name,
            self.records.len()
        )
    }
}
