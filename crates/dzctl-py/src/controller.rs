//! `dzctl.Controller`: the sampled-data controller of dzctl-core, for loops closed in Python.

use dzctl_core::{
    Controller as Core, FilterPolicy, InitialState, KnownTerms, Mode, Options, Output, Params,
    Signals,
};
use dzctl_sim::scenario::StartPolicy;
use numpy::{PyArray1, PyReadonlyArray1};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString};

use crate::{errors, input};

/// The keys of `params`, in the order of `dzctl_core::Params`.
const PARAM_KEYS: [&str; 14] = [
    "eps",
    "k_o",
    "a_2",
    "gamma_a",
    "gamma_b",
    "k_c1",
    "k_c2",
    "tau_t1",
    "k_f",
    "a_m",
    "b_m",
    "u_min",
    "u_max",
    "f1a_floor",
];

/// Default of `f1a_floor`, as in scenario files.
const F1A_FLOOR: f64 = 1e-6;

fn get_f64(
    py: Python<'_>,
    d: &Bound<'_, PyDict>,
    arg: &str,
    key: &str,
    default: Option<f64>,
) -> PyResult<f64> {
    match d.get_item(key)? {
        Some(v) => v.extract::<f64>().map_err(|_| {
            let shown = v.repr().map(|r| r.to_string()).unwrap_or_default();
            errors::param_msg(
                py,
                key,
                format!("{arg}.{key}: expected a number, got {shown}"),
            )
        }),
        None => {
            default.ok_or_else(|| errors::param_msg(py, key, format!("{arg}: missing `{key}`")))
        }
    }
}

fn reject_unknown(
    py: Python<'_>,
    d: &Bound<'_, PyDict>,
    arg: &str,
    known: &[&str],
) -> PyResult<()> {
    for k in d.keys() {
        let name = k.str()?.to_string();
        if !known.contains(&name.as_str()) {
            return Err(errors::param_msg(
                py,
                &name,
                format!(
                    "{arg}: unknown key `{name}`; expected one of {}",
                    known.join(", ")
                ),
            ));
        }
    }
    Ok(())
}

fn params_from(py: Python<'_>, d: &Bound<'_, PyDict>) -> PyResult<Params> {
    reject_unknown(py, d, "params", &PARAM_KEYS)?;
    let g = |k: &str| get_f64(py, d, "params", k, None);
    Ok(Params {
        eps: g("eps")?,
        k_o: g("k_o")?,
        a_2: g("a_2")?,
        gamma_a: g("gamma_a")?,
        gamma_b: g("gamma_b")?,
        k_c1: g("k_c1")?,
        k_c2: g("k_c2")?,
        tau_t1: g("tau_t1")?,
        k_f: g("k_f")?,
        a_m: g("a_m")?,
        b_m: g("b_m")?,
        u_min: g("u_min")?,
        u_max: g("u_max")?,
        f1a_floor: get_f64(py, d, "params", "f1a_floor", Some(F1A_FLOOR))?,
    })
}

const INIT_KEYS: [&str; 6] = ["x1_hat", "x2_hat", "theta_hat", "t1f", "z1", "y_d"];

fn initial_from(py: Python<'_>, d: Option<&Bound<'_, PyDict>>) -> PyResult<InitialState> {
    let Some(d) = d else {
        return Ok(InitialState {
            x1_hat: 0.0,
            x2_hat: 0.0,
            theta_hat: [0.0; 2],
            t1f: 0.0,
            z1: 0.0,
            y_d: 0.0,
        });
    };
    reject_unknown(py, d, "initial", &INIT_KEYS)?;
    let x1_hat = get_f64(py, d, "initial", "x1_hat", Some(0.0))?;
    let theta_hat = match d.get_item("theta_hat")? {
        None => [0.0; 2],
        Some(v) => v.extract::<[f64; 2]>().map_err(|_| {
            errors::param_msg(
                py,
                "theta_hat",
                "initial.theta_hat: expected two numbers [theta1, theta2]".into(),
            )
        })?,
    };
    Ok(InitialState {
        x1_hat,
        x2_hat: get_f64(py, d, "initial", "x2_hat", Some(0.0))?,
        theta_hat,
        t1f: get_f64(py, d, "initial", "t1f", Some(0.0))?,
        z1: get_f64(py, d, "initial", "z1", Some(x1_hat))?,
        y_d: get_f64(py, d, "initial", "y_d", Some(x1_hat))?,
    })
}

const OPTION_KEYS: [&str; 5] = [
    "manual_filters",
    "fault_hold_samples",
    "fault_fallback_u",
    "max_substep",
    "max_substeps",
];

fn options_from(py: Python<'_>, d: Option<&Bound<'_, PyDict>>) -> PyResult<Options> {
    let mut o = Options::default();
    let Some(d) = d else { return Ok(o) };
    reject_unknown(py, d, "options", &OPTION_KEYS)?;
    if let Some(v) = d.get_item("manual_filters")? {
        o.manual_filters = match v.extract::<String>().as_deref() {
            Ok("hold") => FilterPolicy::Hold,
            Ok("run") => FilterPolicy::Run,
            _ => {
                return Err(errors::param_msg(
                    py,
                    "manual_filters",
                    format!(
                        "options.manual_filters: expected \"hold\" or \"run\", got {}",
                        v.repr()?
                    ),
                ))
            }
        };
    }
    let int = |key: &str| -> PyResult<Option<u32>> {
        match d.get_item(key)? {
            None => Ok(None),
            Some(v) => v.extract::<u32>().map(Some).map_err(|_| {
                errors::param_msg(
                    py,
                    key,
                    format!(
                        "options.{key}: expected a whole number >= 0, got {}",
                        v.repr().map(|r| r.to_string()).unwrap_or_default()
                    ),
                )
            }),
        }
    };
    let opt_f64 = |key: &str| -> PyResult<Option<f64>> {
        match d.get_item(key)? {
            None => Ok(None),
            Some(v) if v.is_none() => Ok(None),
            Some(_) => get_f64(py, d, "options", key, None).map(Some),
        }
    };
    if let Some(n) = int("fault_hold_samples")? {
        o.fault_hold_samples = n;
    }
    if let Some(n) = int("max_substeps")? {
        o.max_substeps = n;
    }
    o.fault_fallback_u = opt_f64("fault_fallback_u")?;
    o.max_substep = opt_f64("max_substep")?;
    Ok(o)
}

fn mode_from(py: Python<'_>, mode: &str, u: Option<f64>, p: &Params) -> PyResult<Mode> {
    match mode {
        "auto" => Ok(Mode::Auto),
        "manual" => Ok(Mode::Manual {
            u: u.unwrap_or(p.u_min),
        }),
        other => Err(errors::param_msg(
            py,
            "mode",
            format!("mode: expected \"auto\" or \"manual\", got {other:?}"),
        )),
    }
}

/// The sampled-data observer and controller (dzctl-core's `Controller::step`), for closing the
/// loop around a simulator written in Python or around hardware.
///
/// `params` holds `eps, k_o, a_2, gamma_a, gamma_b, k_c1, k_c2, tau_t1, k_f, a_m, b_m, u_min,
/// u_max` and optionally `f1a_floor` (default 1e-6); `initial` optionally `x1_hat, x2_hat,
/// theta_hat, t1f, z1, y_d` (default 0; z1 and y_d default to x1_hat). `mode` is `"manual"`
/// (applied input `manual_u`, default u_min) or `"auto"`. `options`: `manual_filters`
/// (`"hold"`, the default, or `"run"`), `fault_hold_samples`, `fault_fallback_u`,
/// `max_substep`, `max_substeps`. Invalid values raise `ParamError`.
///
/// Each `step(x1, r, f_1a, dt)` advances the states over the last `dt` under the input that
/// was applied (zero-order hold) and returns the input to apply until the next call. The
/// first call defines t0 (its dt is not used).
#[pyclass(module = "dzctl._dzctl")]
pub struct Controller {
    core: Core,
}

fn mode_str(m: Mode) -> &'static str {
    match m {
        Mode::Auto => "auto",
        Mode::Manual { .. } => "manual",
    }
}

/// The keys of a step's output, in order.
const OUTPUT_KEYS: [&str; 25] = [
    "u",
    "u_nc",
    "fault",
    "mode",
    "x1",
    "x1_hat",
    "x2_hat",
    "theta1",
    "theta2",
    "x1_bar",
    "f_v1",
    "sat_x1",
    "y_d",
    "yd_dot",
    "e1",
    "sat_e1",
    "T1",
    "T1f",
    "x2df",
    "dx2df",
    "e2",
    "f1a_clamped",
    "saturated",
    "consecutive_faults",
    "fallback_active",
];

/// What one `Controller.step` returns: a read-only mapping (`out["u"]`, `dict(out)`,
/// `out.keys()`) of the input to apply, the fault, the mode and every signal; `out.u`,
/// `out.u_nc`, `out.fault` and `out.mode` as attributes too. A mapping object rather than a
/// `dict` so that a step costs well under a microsecond: the values are converted when read.
#[pyclass(module = "dzctl._dzctl", name = "StepOutput", frozen, mapping)]
pub struct StepOutput {
    out: Output,
}

impl StepOutput {
    fn value<'py>(&self, py: Python<'py>, key: &str) -> PyResult<Option<Bound<'py, PyAny>>> {
        let o = &self.out;
        let s: &Signals = &o.signals;
        let f = |v: f64| Ok(Some(v.into_pyobject(py)?.into_any()));
        let b = |v: bool| Ok(Some(v.into_pyobject(py)?.to_owned().into_any()));
        match key {
            "u" => f(s.u),
            "u_nc" => f(s.u_nc),
            "fault" => Ok(Some(match o.fault {
                None => py.None().into_bound(py),
                Some(e) => e.to_string().into_pyobject(py)?.into_any(),
            })),
            "mode" => Ok(Some(mode_str(o.mode).into_pyobject(py)?.into_any())),
            "x1" => f(s.x1),
            "x1_hat" => f(s.x1_hat),
            "x2_hat" => f(s.x2_hat),
            "theta1" => f(s.theta_hat[0]),
            "theta2" => f(s.theta_hat[1]),
            "x1_bar" => f(s.x1_bar),
            "f_v1" => f(s.f_v1),
            "sat_x1" => f(s.sat_x1),
            "y_d" => f(s.y_d),
            "yd_dot" => f(s.yd_dot),
            "e1" => f(s.e1),
            "sat_e1" => f(s.sat_e1),
            "T1" => f(s.t1),
            "T1f" => f(s.t1f),
            "x2df" => f(s.x2df),
            "dx2df" => f(s.dx2df),
            "e2" => f(s.e2),
            "f1a_clamped" => b(s.f1a_clamped),
            "saturated" => b(s.saturated),
            "consecutive_faults" => Ok(Some(o.consecutive_faults.into_pyobject(py)?.into_any())),
            "fallback_active" => b(o.fallback_active),
            _ => Ok(None),
        }
    }
}

#[pymethods]
impl StepOutput {
    fn __getitem__<'py>(&self, py: Python<'py>, key: &str) -> PyResult<Bound<'py, PyAny>> {
        self.value(py, key)?
            .ok_or_else(|| pyo3::exceptions::PyKeyError::new_err(key.to_string()))
    }

    fn __contains__(&self, key: &str) -> bool {
        OUTPUT_KEYS.contains(&key)
    }

    fn __len__(&self) -> usize {
        OUTPUT_KEYS.len()
    }

    fn __iter__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        pyo3::types::PyList::new(py, OUTPUT_KEYS)?.call_method0("__iter__")
    }

    /// The keys, in order.
    fn keys(&self) -> Vec<&'static str> {
        OUTPUT_KEYS.to_vec()
    }

    /// `key` -> value, or `default` for an unknown key.
    #[pyo3(signature = (key, default = None))]
    fn get<'py>(
        &self,
        py: Python<'py>,
        key: &str,
        default: Option<Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        Ok(self
            .value(py, key)?
            .or(default)
            .unwrap_or_else(|| py.None().into_bound(py)))
    }

    /// The output as a plain `dict`.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for k in OUTPUT_KEYS {
            d.set_item(k, self.value(py, k)?)?;
        }
        Ok(d)
    }

    /// The input to apply until the next sample.
    #[getter]
    fn u(&self) -> f64 {
        self.out.signals.u
    }

    /// The unsaturated control u_nc (eq. 85).
    #[getter]
    fn u_nc(&self) -> f64 {
        self.out.signals.u_nc
    }

    /// What was wrong with this sample, or None.
    #[getter]
    fn fault(&self) -> Option<String> {
        self.out.fault.map(|f| f.to_string())
    }

    /// `"auto"` or `"manual"`.
    #[getter]
    fn mode(&self) -> &'static str {
        mode_str(self.out.mode)
    }

    fn __repr__(&self) -> String {
        format!(
            "<dzctl.StepOutput u={} mode={} fault={}>",
            self.out.signals.u,
            mode_str(self.out.mode),
            self.out
                .fault
                .map_or("None".to_string(), |f| format!("{f:?}"))
        )
    }
}

/// How one column of `run_samples` comes from an output.
type Column = (&'static str, fn(&Output) -> f64);

/// Columns of `run_samples`.
const SAMPLE_COLUMNS: [Column; 19] = [
    ("u", |o| o.signals.u),
    ("u_nc", |o| o.signals.u_nc),
    ("x1_hat", |o| o.signals.x1_hat),
    ("x2_hat", |o| o.signals.x2_hat),
    ("theta1", |o| o.signals.theta_hat[0]),
    ("theta2", |o| o.signals.theta_hat[1]),
    ("x1_bar", |o| o.signals.x1_bar),
    ("f_v1", |o| o.signals.f_v1),
    ("sat_x1", |o| o.signals.sat_x1),
    ("y_d", |o| o.signals.y_d),
    ("yd_dot", |o| o.signals.yd_dot),
    ("e1", |o| o.signals.e1),
    ("sat_e1", |o| o.signals.sat_e1),
    ("T1", |o| o.signals.t1),
    ("T1f", |o| o.signals.t1f),
    ("x2df", |o| o.signals.x2df),
    ("dx2df", |o| o.signals.dx2df),
    ("e2", |o| o.signals.e2),
    ("consecutive_faults", |o| f64::from(o.consecutive_faults)),
];

fn same_len(py: Python<'_>, name: &str, len: usize, n: usize) -> PyResult<()> {
    if len == n {
        Ok(())
    } else {
        Err(errors::param_msg(
            py,
            name,
            format!("run_samples: `{name}` has {len} samples, x1 has {n}"),
        ))
    }
}

#[pymethods]
impl Controller {
    #[new]
    #[pyo3(signature = (params, initial = None, mode = "manual", options = None, *, manual_u = None))]
    fn new(
        py: Python<'_>,
        params: &Bound<'_, PyDict>,
        initial: Option<&Bound<'_, PyDict>>,
        mode: &str,
        options: Option<&Bound<'_, PyDict>>,
        manual_u: Option<f64>,
    ) -> PyResult<Self> {
        let p = params_from(py, params)?;
        let init = initial_from(py, initial)?;
        let opts = options_from(py, options)?;
        let m = mode_from(py, mode, manual_u, &p)?;
        let core = Core::new(p, init, m, opts).map_err(|e| errors::param(py, "Controller", &e))?;
        Ok(Self { core })
    }

    /// The controller of a scenario (path, TOML string or dict), set up as the sampled-data run
    /// of `dzctl run --sample-time` sets it up: its parameters and initial states, manual mode
    /// with the open-loop input while the loop is open (`"auto"` when it closes at t0), and the
    /// filters held (`start = "bumpless"`) or running (`"from_t0"`) meanwhile.
    #[staticmethod]
    fn from_scenario(scenario: &Bound<'_, PyAny>) -> PyResult<Self> {
        let py = scenario.py();
        let sc = input::scenario(scenario)?;
        let opts = Options {
            manual_filters: match sc.controller_spec().start {
                StartPolicy::Bumpless => FilterPolicy::Hold,
                StartPolicy::FromT0 => FilterPolicy::Run,
            },
            ..Options::default()
        };
        let mode = if sc.t_close() > 0.0 {
            Mode::Manual {
                u: sc.open_loop().u,
            }
        } else {
            Mode::Auto
        };
        let core = Core::new(*sc.params(), *sc.init(), mode, opts)
            .map_err(|e| errors::param(py, "Controller", &e))?;
        Ok(Self { core })
    }

    /// One sample: the measurement `x1`, the command `r`, the known term `f_1a` (and `f_1b`,
    /// `f_2c`) at this sample, and `dt`, the time since the previous call. Returns a read-only
    /// mapping (`StepOutput`: `out["u"]`, `dict(out)`, `out.to_dict()`) with `u` (the input to
    /// apply, always finite and within [u_min, u_max]), `u_nc`, `fault` (None, or what was wrong
    /// with this sample), `mode`, and every observer and controller signal (`x1_hat`, `x2_hat`,
    /// `theta1`, `theta2`, `y_d`, `e1`, `T1`, `T1f`, `e2`, ...).
    #[pyo3(signature = (x1, r, f_1a, dt, *, f_1b = 0.0, f_2c = 0.0))]
    #[allow(clippy::too_many_arguments)] // the signature of the Python method
    fn step(&mut self, x1: f64, r: f64, f_1a: f64, dt: f64, f_1b: f64, f_2c: f64) -> StepOutput {
        StepOutput {
            out: self.core.step(x1, r, KnownTerms { f_1a, f_1b, f_2c }, dt),
        }
    }

    /// `step` over arrays, in Rust: sample k uses `x1[k]`, `r[k]`, `f_1a[k]` (and `f_1b[k]`,
    /// `f_2c[k]` when given) and `dt` (a number, or an array: `dt[k]` is the time since sample
    /// k - 1). Returns a dict of arrays, one entry per sample: `u`, `u_nc`, the signals of
    /// `step`, `fault` (bool), `saturated` (bool), `consecutive_faults`. The mode stays as set.
    #[pyo3(signature = (x1, r, f_1a, dt, *, f_1b = None, f_2c = None))]
    #[allow(clippy::too_many_arguments)] // the signature of the Python method
    fn run_samples<'py>(
        &mut self,
        py: Python<'py>,
        x1: PyReadonlyArray1<'py, f64>,
        r: PyReadonlyArray1<'py, f64>,
        f_1a: PyReadonlyArray1<'py, f64>,
        dt: &Bound<'py, PyAny>,
        f_1b: Option<PyReadonlyArray1<'py, f64>>,
        f_2c: Option<PyReadonlyArray1<'py, f64>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let x1 = x1.as_slice()?;
        let n = x1.len();
        let r = r.as_slice()?;
        let f_1a = f_1a.as_slice()?;
        same_len(py, "r", r.len(), n)?;
        same_len(py, "f_1a", f_1a.len(), n)?;
        let f_1b = f_1b.as_ref().map(|a| a.as_slice()).transpose()?;
        let f_2c = f_2c.as_ref().map(|a| a.as_slice()).transpose()?;
        if let Some(a) = f_1b {
            same_len(py, "f_1b", a.len(), n)?;
        }
        if let Some(a) = f_2c {
            same_len(py, "f_2c", a.len(), n)?;
        }
        let dt_arr: Option<PyReadonlyArray1<'py, f64>> = if dt.extract::<f64>().is_ok() {
            None
        } else {
            Some(dt.extract().map_err(|_| {
                errors::param_msg(
                    py,
                    "dt",
                    "run_samples: dt is a number or a 1-D float array".into(),
                )
            })?)
        };
        let dt_scalar = dt.extract::<f64>().unwrap_or(f64::NAN);
        let dt_slice = dt_arr.as_ref().map(|a| a.as_slice()).transpose()?;
        if let Some(a) = dt_slice {
            same_len(py, "dt", a.len(), n)?;
        }
        let core = &mut self.core;
        let (cols, fault, saturated) = py.detach(|| {
            // One row per sample while stepping (one contiguous write), columns at the end.
            let mut rows: Vec<[f64; SAMPLE_COLUMNS.len()]> = Vec::with_capacity(n);
            let mut fault = Vec::with_capacity(n);
            let mut saturated = Vec::with_capacity(n);
            for k in 0..n {
                let known = KnownTerms {
                    f_1a: f_1a[k],
                    f_1b: f_1b.map_or(0.0, |a| a[k]),
                    f_2c: f_2c.map_or(0.0, |a| a[k]),
                };
                let h = dt_slice.map_or(dt_scalar, |a| a[k]);
                let out = core.step(x1[k], r[k], known, h);
                rows.push(SAMPLE_COLUMNS.map(|(_, get)| get(&out)));
                fault.push(out.fault.is_some());
                saturated.push(out.signals.saturated);
            }
            let cols: Vec<Vec<f64>> = (0..SAMPLE_COLUMNS.len())
                .map(|j| rows.iter().map(|row| row[j]).collect())
                .collect();
            (cols, fault, saturated)
        });
        let d = PyDict::new(py);
        for ((name, _), c) in SAMPLE_COLUMNS.iter().zip(cols) {
            d.set_item(*name, PyArray1::from_vec(py, c))?;
        }
        d.set_item("fault", PyArray1::from_vec(py, fault))?;
        d.set_item("saturated", PyArray1::from_vec(py, saturated))?;
        Ok(d)
    }

    /// Switches to `"auto"` or to `"manual"` with applied input `u` (default u_min); takes
    /// effect for the output of the next step. Raises `ParamError` for a manual input outside
    /// the limits (the mode is then unchanged).
    #[pyo3(signature = (mode, u = None))]
    fn set_mode(&mut self, py: Python<'_>, mode: &str, u: Option<f64>) -> PyResult<()> {
        let m = mode_from(py, mode, u, self.core.params())?;
        self.core
            .set_mode(m)
            .map_err(|e| errors::param(py, "set_mode", &e))
    }

    /// `"auto"` or `"manual"`.
    #[getter]
    fn mode(&self) -> &'static str {
        mode_str(self.core.mode())
    }

    /// The applied input of manual mode, or None in auto mode.
    #[getter]
    fn manual_u(&self) -> Option<f64> {
        match self.core.mode() {
            Mode::Manual { u } => Some(u),
            Mode::Auto => None,
        }
    }

    /// The observer and controller states: `x1_hat`, `x2_hat`, `theta_hat` (2-tuple), `t1f`,
    /// `z1`, `y_d` (the keys of `initial`).
    #[getter]
    fn state<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let s = self.core.state();
        let d = PyDict::new(py);
        d.set_item("x1_hat", s.observer.x1_hat)?;
        d.set_item("x2_hat", s.observer.x2_hat)?;
        d.set_item(
            "theta_hat",
            (s.observer.theta_hat[0], s.observer.theta_hat[1]),
        )?;
        d.set_item("t1f", s.t1f)?;
        d.set_item("z1", s.reference.z1)?;
        d.set_item("y_d", s.reference.y_d)?;
        Ok(d)
    }

    /// The parameters (the keys of `params`).
    #[getter]
    fn params<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let p = self.core.params();
        let d = PyDict::new(py);
        let v = [
            p.eps,
            p.k_o,
            p.a_2,
            p.gamma_a,
            p.gamma_b,
            p.k_c1,
            p.k_c2,
            p.tau_t1,
            p.k_f,
            p.a_m,
            p.b_m,
            p.u_min,
            p.u_max,
            p.f1a_floor,
        ];
        for (k, x) in PARAM_KEYS.iter().zip(v) {
            d.set_item(PyString::new(py, k), x)?;
        }
        Ok(d)
    }

    fn __repr__(&self) -> String {
        format!("<dzctl.Controller mode={}>", mode_str(self.core.mode()))
    }
}
