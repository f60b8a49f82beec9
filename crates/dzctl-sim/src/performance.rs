//! Standard step and trajectory metrics of control engineering, over sampled signals.
//!
//! Two families, both pure functions of the samples (time steps may be non-uniform):
//! - **per command step** ([`step_metrics`]): rise time, settling time, overshoot, undershoot,
//!   peak and peak time, settling min/max, steady-state error. The step times are given (they are
//!   the command's); each step's window runs from its time to the next step's (or the end of the
//!   data). Within a window the definitions are those of python-control's `step_info`
//!   (`control.timeresp.step_info`, version 0.10) applied to the response *change* `y − y0` on the
//!   time axis `t − t_step`, `y0` being the first sample of the window: python-control measures a
//!   step response from zero at `t = 0`.
//! - **over a window** ([`WindowAccumulator`], streaming, memory independent of the length):
//!   IAE, ISE, ITAE, max |e|, total variation of u, control energy, fraction of time saturated,
//!   input reversals.
//!
//! Integrals are trapezoidal over the samples. A metric that has no data (an empty window, a
//! step with no samples or no change of the response, a response that never settles) is `None`,
//! serialised as `null`: "not evaluated", never a number that looks measured. docs/metrics.md
//! lists every definition with its units.

use serde::{Deserialize, Serialize};

/// A rejected input: which signal, the sample index and the value.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PerformanceError {
    /// `t`, `y`, `r`, `e`, `u`, `u_nc`, `steps`, or a configuration field.
    pub field: &'static str,
    /// Sample (or step) index; 0 for a configuration field.
    pub index: usize,
    /// The offending value (for a length mismatch: the length).
    pub value: f64,
    /// What is wrong.
    pub kind: PerformanceErrorKind,
}

/// Why an input was rejected.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PerformanceErrorKind {
    /// NaN or infinite.
    NotFinite,
    /// Time (or step time) decreased.
    Decreasing,
    /// The signal's length differs from that of `t`.
    LengthMismatch,
    /// A configuration value out of its range (documented at the field).
    OutOfRange,
}

impl std::fmt::Display for PerformanceError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let what = match self.kind {
            PerformanceErrorKind::NotFinite => "is not finite",
            PerformanceErrorKind::Decreasing => "is below the previous one",
            PerformanceErrorKind::LengthMismatch => "is the length, which differs from that of t",
            PerformanceErrorKind::OutOfRange => "is out of range",
        };
        write!(f, "{}[{}] = {} {what}", self.field, self.index, self.value)
    }
}

impl std::error::Error for PerformanceError {}

fn err(
    field: &'static str,
    index: usize,
    value: f64,
    kind: PerformanceErrorKind,
) -> PerformanceError {
    PerformanceError {
        field,
        index,
        value,
        kind,
    }
}

fn check_finite(field: &'static str, v: &[f64]) -> Result<(), PerformanceError> {
    match v.iter().position(|x| !x.is_finite()) {
        Some(i) => Err(err(field, i, v[i], PerformanceErrorKind::NotFinite)),
        None => Ok(()),
    }
}

fn check_time(field: &'static str, t: &[f64]) -> Result<(), PerformanceError> {
    check_finite(field, t)?;
    match t.windows(2).position(|w| w[1] < w[0]) {
        Some(i) => Err(err(
            field,
            i + 1,
            t[i + 1],
            PerformanceErrorKind::Decreasing,
        )),
        None => Ok(()),
    }
}

fn check_len(field: &'static str, v: &[f64], n: usize) -> Result<(), PerformanceError> {
    if v.len() == n {
        Ok(())
    } else {
        Err(err(
            field,
            0,
            v.len() as f64,
            PerformanceErrorKind::LengthMismatch,
        ))
    }
}

// ---------------------------------------------------------------------------------------------
// Per-step metrics
// ---------------------------------------------------------------------------------------------

/// Settings of [`step_metrics`]; the defaults are python-control's.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct StepConfig {
    /// Half-width of the settling band as a fraction of `|Δ∞|` (python-control's
    /// `SettlingTimeThreshold`, default 0.02). In (0, 1).
    pub settling_band: f64,
    /// Lower and upper fraction of `Δ∞` between which the rise time is measured (python-control's
    /// `RiseTimeLimits`, default (0.1, 0.9)). `0 ≤ lo < hi ≤ 1`.
    pub rise_limits: (f64, f64),
    /// Length of the end of each window over which the final value is averaged (trapezoid); 0
    /// (the default, python-control's) takes the last sample. Must be ≥ 0 and finite.
    pub final_average: f64,
}

impl Default for StepConfig {
    fn default() -> Self {
        Self {
            settling_band: 0.02,
            rise_limits: (0.1, 0.9),
            final_average: 0.0,
        }
    }
}

impl StepConfig {
    fn validate(&self) -> Result<(), PerformanceError> {
        let b = self.settling_band;
        if !(b.is_finite() && b > 0.0 && b < 1.0) {
            return Err(err("settling_band", 0, b, PerformanceErrorKind::OutOfRange));
        }
        let (lo, hi) = self.rise_limits;
        if !(lo.is_finite() && hi.is_finite() && lo >= 0.0 && lo < hi && hi <= 1.0) {
            return Err(err("rise_limits", 0, lo, PerformanceErrorKind::OutOfRange));
        }
        let f = self.final_average;
        if !(f.is_finite() && f >= 0.0) {
            return Err(err("final_average", 0, f, PerformanceErrorKind::OutOfRange));
        }
        Ok(())
    }
}

/// The metrics of one command step. Times are measured from the step time `t_step`; `Δ` denotes
/// the response change `y − y0`, `Δ∞ = y_final − y0`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StepMetrics {
    /// The step time (given).
    pub t_step: f64,
    /// End of the window: the next step time, or the last sample's time for the last step.
    pub t_end: f64,
    /// Samples in the window `[t_step, t_end)` (the last window includes its end).
    pub samples: usize,
    /// `y0`: the response at the window's first sample.
    pub initial: Option<f64>,
    /// `y_final`: the last sample of the window, or the mean over its last
    /// [`StepConfig::final_average`] (python-control's `SteadyStateValue`, on `y` rather than
    /// `Δ`).
    pub final_value: Option<f64>,
    /// Rise time: from the first sample with `sgn(Δ∞)(Δ − lo·Δ∞) ≥ 0` to the first with
    /// `sgn(Δ∞)(Δ − hi·Δ∞) ≥ 0` (python-control's `RiseTime`, sample instants, no
    /// interpolation). Units of t. `None` when `Δ∞ = 0` or either level is never reached.
    pub rise_time: Option<f64>,
    /// Settling time: the time of the sample after the last one with `|Δ − Δ∞| ≥ band·|Δ∞|`
    /// (python-control's `SettlingTime`), from `t_step`. `None` when `Δ∞ = 0` or when the
    /// response is inside the band only at the window's last sample (it never settled within the
    /// window; python-control would return that last time).
    pub settling_time: Option<f64>,
    /// Minimum of `y` from the rise (the upper rise level) on, and `y_final` (python-control's
    /// `SettlingMin`, on `y`).
    pub settling_min: Option<f64>,
    /// Maximum of `y` from the rise on, and `y_final` (python-control's `SettlingMax`, on `y`).
    pub settling_max: Option<f64>,
    /// Overshoot in %: `100 (max sgn(Δ∞)Δ − |Δ∞|)/|Δ∞|` when positive, else 0 (python-control's
    /// `Overshoot`). `None` when `Δ∞ = 0`.
    pub overshoot_pct: Option<f64>,
    /// Undershoot in %: `−100 Δ_us/Δ∞` when the response first moves against the step (`Δ_us`
    /// the most negative `sgn(Δ∞)Δ`, with its sign), else 0 (python-control's `Undershoot`).
    /// `None` when `Δ∞ = 0`.
    pub undershoot_pct: Option<f64>,
    /// Peak: `max |Δ|` over the window (python-control's `Peak`, of the change). Units of y.
    pub peak: Option<f64>,
    /// Time of the first sample where `|Δ|` is largest (python-control's `PeakTime`).
    pub peak_time: Option<f64>,
    /// Steady-state error `r_final − y_final`, `r_final` taken as `y_final` is (last sample or
    /// the same average). Units of y.
    pub steady_state_error: Option<f64>,
}

impl StepMetrics {
    fn empty(t_step: f64, t_end: f64) -> Self {
        Self {
            t_step,
            t_end,
            samples: 0,
            initial: None,
            final_value: None,
            rise_time: None,
            settling_time: None,
            settling_min: None,
            settling_max: None,
            overshoot_pct: None,
            undershoot_pct: None,
            peak: None,
            peak_time: None,
            steady_state_error: None,
        }
    }
}

/// Per-step metrics of the response `y` to the command `r` (both sampled at `t`), one entry per
/// step time in `steps` (non-decreasing). See [`StepMetrics`] for the definitions.
///
/// # Errors
/// A non-finite sample, a decreasing time or step time, a length mismatch, or a configuration
/// value out of range.
pub fn step_metrics(
    t: &[f64],
    y: &[f64],
    r: &[f64],
    steps: &[f64],
    cfg: &StepConfig,
) -> Result<Vec<StepMetrics>, PerformanceError> {
    cfg.validate()?;
    check_time("t", t)?;
    check_len("y", y, t.len())?;
    check_len("r", r, t.len())?;
    check_finite("y", y)?;
    check_finite("r", r)?;
    check_time("steps", steps)?;
    let t_last = t.last().copied();
    let mut out = Vec::with_capacity(steps.len());
    for (k, &ts) in steps.iter().enumerate() {
        let next = steps.get(k + 1).copied();
        let t_end = next.or(t_last).unwrap_or(ts).max(ts);
        // the window's samples: t_step ≤ t < next (the last window includes the end)
        let lo = t.partition_point(|&x| x < ts);
        let hi = match next {
            Some(n) => t.partition_point(|&x| x < n),
            None => t.len(),
        };
        if hi <= lo {
            out.push(StepMetrics::empty(ts, t_end));
            continue;
        }
        out.push(one_step(&t[lo..hi], &y[lo..hi], &r[lo..hi], ts, t_end, cfg));
    }
    Ok(out)
}

/// Trapezoidal mean of `v` over the last `d` of `t` (the last sample when `d = 0` or when the
/// window holds a single sample).
fn final_mean(t: &[f64], v: &[f64], d: f64) -> f64 {
    let n = t.len();
    let last = v[n - 1];
    if d <= 0.0 || n < 2 {
        return last;
    }
    let from = t[n - 1] - d;
    let mut area = 0.0;
    let mut span = 0.0;
    for i in (1..n).rev() {
        let (t0, t1) = (t[i - 1], t[i]);
        if t1 <= from {
            break;
        }
        let (a, va) = if t0 < from {
            let w = (from - t0) / (t1 - t0);
            (from, v[i - 1] + w * (v[i] - v[i - 1]))
        } else {
            (t0, v[i - 1])
        };
        area += 0.5 * (va + v[i]) * (t1 - a);
        span += t1 - a;
    }
    if span > 0.0 {
        area / span
    } else {
        last
    }
}

fn one_step(t: &[f64], y: &[f64], r: &[f64], ts: f64, t_end: f64, cfg: &StepConfig) -> StepMetrics {
    let n = t.len();
    let y0 = y[0];
    let y_final = final_mean(t, y, cfg.final_average);
    let r_final = final_mean(t, r, cfg.final_average);
    let inf = y_final - y0;
    let mut m = StepMetrics::empty(ts, t_end);
    m.samples = n;
    m.initial = Some(y0);
    m.final_value = Some(y_final);
    m.steady_state_error = Some(r_final - y_final);
    // Peak of |Δ| (first occurrence), defined whatever Δ∞.
    let mut ip = 0;
    for i in 1..n {
        if (y[i] - y0).abs() > (y[ip] - y0).abs() {
            ip = i;
        }
    }
    m.peak = Some((y[ip] - y0).abs());
    m.peak_time = Some(t[ip] - ts);
    if inf == 0.0 {
        return m;
    }
    let sgn = inf.signum();
    let d = |i: usize| y[i] - y0;
    let first_at = |level: f64| (0..n).find(|&i| sgn * (d(i) - level * inf) >= 0.0);
    let (lo, hi) = cfg.rise_limits;
    if let (Some(a), Some(b)) = (first_at(lo), first_at(hi)) {
        m.rise_time = Some(t[b] - t[a]);
        let after = &y[b..];
        let mn = after.iter().copied().fold(f64::INFINITY, f64::min);
        let mx = after.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        m.settling_min = Some(mn.min(y_final));
        m.settling_max = Some(mx.max(y_final));
    }
    let band = cfg.settling_band;
    let last_out = (0..n).rev().find(|&i| (d(i) / inf - 1.0).abs() >= band);
    m.settling_time = match last_out {
        None => Some(t[0] - ts),
        // settled at sample i + 1, and stays in the band for more than the last sample
        Some(i) if i + 2 < n => Some(t[i + 1] - ts),
        // inside the band only at the last sample, or never: not settled within the window
        Some(_) => None,
    };
    let y_os = (0..n).map(|i| sgn * d(i)).fold(f64::NEG_INFINITY, f64::max);
    let dy_os = y_os.abs() - inf.abs();
    m.overshoot_pct = Some(if dy_os > 0.0 {
        (100.0 * dy_os / inf).abs()
    } else {
        0.0
    });
    let mut ius = 0;
    for i in 1..n {
        if sgn * d(i) < sgn * d(ius) {
            ius = i;
        }
    }
    let y_us = d(ius);
    m.undershoot_pct = Some(if sgn * y_us < 0.0 {
        -100.0 * y_us / inf
    } else {
        0.0
    });
    m
}

// ---------------------------------------------------------------------------------------------
// Window metrics, streaming
// ---------------------------------------------------------------------------------------------

/// Settings of the [`WindowAccumulator`].
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct WindowConfig {
    /// Lower input limit.
    pub u_min: f64,
    /// Upper input limit (> `u_min`).
    pub u_max: f64,
    /// Saturation tolerance as a fraction of `u_max − u_min`: a sample is saturated when the
    /// demanded input `u_nc` lies below `u_min − tol·(u_max − u_min)` or above
    /// `u_max + tol·(u_max − u_min)`; without `u_nc`, when the applied `u` lies within
    /// `tol·(u_max − u_min)` of a limit. Default 1e-6, so that `u_nc ≈ −7.5e-13` against
    /// `u_min = 0` (a closed valve that the law holds at its limit by rounding) is not
    /// saturation. In [0, 1).
    pub saturation_tolerance: f64,
    /// Smallest swing of u that counts as a reversal (units of u). Must be > 0; default
    /// `1e-3·(u_max − u_min)`.
    pub reversal_threshold: f64,
}

impl WindowConfig {
    /// Defaults for the limits: tolerance 1e-6, reversal threshold 1e-3 of the input range.
    #[must_use]
    pub fn for_limits(u_min: f64, u_max: f64) -> Self {
        Self {
            u_min,
            u_max,
            saturation_tolerance: 1e-6,
            reversal_threshold: 1e-3 * (u_max - u_min),
        }
    }

    fn validate(&self) -> Result<(), PerformanceError> {
        for (f, v) in [("u_min", self.u_min), ("u_max", self.u_max)] {
            if !v.is_finite() {
                return Err(err(f, 0, v, PerformanceErrorKind::NotFinite));
            }
        }
        if !(self.u_max > self.u_min && (self.u_max - self.u_min).is_finite()) {
            return Err(err(
                "u_max",
                0,
                self.u_max,
                PerformanceErrorKind::OutOfRange,
            ));
        }
        let s = self.saturation_tolerance;
        if !(s.is_finite() && (0.0..1.0).contains(&s)) {
            return Err(err(
                "saturation_tolerance",
                0,
                s,
                PerformanceErrorKind::OutOfRange,
            ));
        }
        let r = self.reversal_threshold;
        if !(r.is_finite() && r > 0.0) {
            return Err(err(
                "reversal_threshold",
                0,
                r,
                PerformanceErrorKind::OutOfRange,
            ));
        }
        Ok(())
    }
}

/// Metrics over a window of samples `(t_k, e_k, u_k)`, `e = r − y` (or `y_d − y`). Integrals are
/// trapezoidal over the samples; ITAE weighs by the time since the window's first sample.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct WindowMetrics {
    /// Samples seen.
    pub samples: usize,
    /// First sample time.
    pub t_start: Option<f64>,
    /// Last sample time.
    pub t_end: Option<f64>,
    /// IAE = ∫|e| dt (units of e·t). `None` below two samples.
    pub iae: Option<f64>,
    /// ISE = ∫e² dt (units of e²·t).
    pub ise: Option<f64>,
    /// ITAE = ∫(t − t_start)|e| dt (units of e·t²).
    pub itae: Option<f64>,
    /// max |e| (units of e). `None` without samples.
    pub max_abs_error: Option<f64>,
    /// Total variation Σ|u_k − u_{k−1}| (units of u). `None` below two samples.
    pub u_total_variation: Option<f64>,
    /// Control energy ∫u² dt (units of u²·t).
    pub control_energy: Option<f64>,
    /// Fraction of the window's time during which the input is saturated (see
    /// [`WindowConfig::saturation_tolerance`]): the trapezoid of the 0/1 indicator over the
    /// samples, divided by the window's length. `None` below two samples or for a window of
    /// zero length.
    pub saturated_fraction: Option<f64>,
    /// Reversals of u: changes of direction whose swing from the last extremum exceeds
    /// [`WindowConfig::reversal_threshold`] (a hysteresis count; moves below the threshold are
    /// ignored). `None` below two samples.
    pub u_reversals: Option<usize>,
}

/// Streaming accumulator of [`WindowMetrics`]: push samples in time order, then
/// [`WindowAccumulator::finish`]. Memory is constant.
#[derive(Clone, Debug)]
pub struct WindowAccumulator {
    cfg: WindowConfig,
    n: usize,
    t0: f64,
    prev: Option<(f64, f64, f64, bool)>,
    iae: f64,
    ise: f64,
    itae: f64,
    max_abs_e: f64,
    tv: f64,
    energy: f64,
    sat_time: f64,
    /// +1 rising, −1 falling, 0 not yet known.
    dir: i8,
    /// The last extremum (or the first sample while the direction is unknown).
    ext: f64,
    reversals: usize,
}

impl WindowAccumulator {
    /// An empty window.
    ///
    /// # Errors
    /// A configuration value out of range.
    pub fn new(cfg: WindowConfig) -> Result<Self, PerformanceError> {
        cfg.validate()?;
        Ok(Self {
            cfg,
            n: 0,
            t0: 0.0,
            prev: None,
            iae: 0.0,
            ise: 0.0,
            itae: 0.0,
            max_abs_e: 0.0,
            tv: 0.0,
            energy: 0.0,
            sat_time: 0.0,
            dir: 0,
            ext: 0.0,
            reversals: 0,
        })
    }

    fn saturated(&self, u: f64, u_nc: Option<f64>) -> bool {
        let c = &self.cfg;
        let tol = c.saturation_tolerance * (c.u_max - c.u_min);
        match u_nc {
            Some(v) => v < c.u_min - tol || v > c.u_max + tol,
            None => u <= c.u_min + tol || u >= c.u_max - tol,
        }
    }

    /// Adds the sample at time `t` (not below the previous one) with error `e`, applied input
    /// `u` and, where known, the demanded (unsaturated) input `u_nc`.
    ///
    /// # Errors
    /// A non-finite value or a decreasing time; the sample is then not added.
    pub fn push(
        &mut self,
        t: f64,
        e: f64,
        u: f64,
        u_nc: Option<f64>,
    ) -> Result<(), PerformanceError> {
        let i = self.n;
        for (f, v) in [("t", t), ("e", e), ("u", u)] {
            if !v.is_finite() {
                return Err(err(f, i, v, PerformanceErrorKind::NotFinite));
            }
        }
        if let Some(v) = u_nc {
            if !v.is_finite() {
                return Err(err("u_nc", i, v, PerformanceErrorKind::NotFinite));
            }
        }
        if let Some((tp, _, _, _)) = self.prev {
            if t < tp {
                return Err(err("t", i, t, PerformanceErrorKind::Decreasing));
            }
        }
        let sat = self.saturated(u, u_nc);
        match self.prev {
            None => {
                self.t0 = t;
                self.ext = u;
            }
            Some((tp, ep, up, sp)) => {
                let h = t - tp;
                self.iae += 0.5 * h * (ep.abs() + e.abs());
                self.ise += 0.5 * h * (ep * ep + e * e);
                self.itae += 0.5 * h * ((tp - self.t0) * ep.abs() + (t - self.t0) * e.abs());
                self.energy += 0.5 * h * (up * up + u * u);
                self.sat_time += 0.5 * h * (f64::from(u8::from(sp)) + f64::from(u8::from(sat)));
                self.tv += (u - up).abs();
                self.reversal(u);
            }
        }
        self.max_abs_e = self.max_abs_e.max(e.abs());
        self.prev = Some((t, e, u, sat));
        self.n += 1;
        Ok(())
    }

    /// Hysteresis count of direction changes larger than the threshold.
    fn reversal(&mut self, u: f64) {
        let thr = self.cfg.reversal_threshold;
        match self.dir {
            0 => {
                if u - self.ext > thr {
                    self.dir = 1;
                    self.ext = u;
                } else if self.ext - u > thr {
                    self.dir = -1;
                    self.ext = u;
                }
            }
            1 => {
                if u > self.ext {
                    self.ext = u;
                } else if self.ext - u > thr {
                    self.reversals += 1;
                    self.dir = -1;
                    self.ext = u;
                }
            }
            _ => {
                if u < self.ext {
                    self.ext = u;
                } else if u - self.ext > thr {
                    self.reversals += 1;
                    self.dir = 1;
                    self.ext = u;
                }
            }
        }
    }

    /// The metrics so far.
    #[must_use]
    pub fn finish(&self) -> WindowMetrics {
        let two = self.n >= 2;
        let t_end = self.prev.map(|p| p.0);
        let len = t_end.map_or(0.0, |te| te - self.t0);
        let some = |v: f64| if two { Some(v) } else { None };
        WindowMetrics {
            samples: self.n,
            t_start: t_end.map(|_| self.t0),
            t_end,
            iae: some(self.iae),
            ise: some(self.ise),
            itae: some(self.itae),
            max_abs_error: if self.n > 0 {
                Some(self.max_abs_e)
            } else {
                None
            },
            u_total_variation: some(self.tv),
            control_energy: some(self.energy),
            saturated_fraction: if two && len > 0.0 {
                Some(self.sat_time / len)
            } else {
                None
            },
            u_reversals: if two { Some(self.reversals) } else { None },
        }
    }
}

/// [`WindowMetrics`] of whole signals (the accumulator over every sample). `u_nc`, where given,
/// has the length of `t`.
///
/// # Errors
/// As [`WindowAccumulator::push`], and a length mismatch.
pub fn window_metrics(
    t: &[f64],
    e: &[f64],
    u: &[f64],
    u_nc: Option<&[f64]>,
    cfg: WindowConfig,
) -> Result<WindowMetrics, PerformanceError> {
    check_len("e", e, t.len())?;
    check_len("u", u, t.len())?;
    if let Some(v) = u_nc {
        check_len("u_nc", v, t.len())?;
    }
    let mut acc = WindowAccumulator::new(cfg)?;
    for i in 0..t.len() {
        acc.push(t[i], e[i], u[i], u_nc.map(|v| v[i]))?;
    }
    Ok(acc.finish())
}
