//! Time signals used by scenarios: modelling errors, the acid trajectory of case 2, commands.

use serde::{Deserialize, Serialize};

use crate::tagged::tagged_deserialize;

/// A scalar function of time (in files: a table with `kind = "…"` and the variant's fields).
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Signal {
    /// Always zero.
    Zero,
    /// A constant.
    Constant {
        /// The value.
        value: f64,
    },
    /// `offset + amplitude·sin(2π t/period + phase)`.
    Sine {
        /// Mean value.
        #[serde(default)]
        offset: f64,
        /// Amplitude.
        amplitude: f64,
        /// Period (min).
        period: f64,
        /// Phase (rad).
        #[serde(default)]
        phase: f64,
    },
    /// A C¹ (half-cosine) ramp from `from` at `t_start` to `to` at `t_end`, constant outside.
    SmoothRamp {
        /// Start time (min).
        t_start: f64,
        /// End time (min).
        t_end: f64,
        /// Value up to `t_start`.
        from: f64,
        /// Value from `t_end` on.
        to: f64,
    },
    /// A step: `from` before `time`, `to` from `time` on.
    Step {
        /// Switching time.
        time: f64,
        /// Value before `time`.
        #[serde(default)]
        from: f64,
        /// Value from `time` on.
        to: f64,
    },
    /// `offset + amplitude·square(t − delay, period)`: `offset + amplitude` on the first half
    /// of each period from `t = delay`, `offset − amplitude` on the second (periodic also
    /// before `delay`).
    Square {
        /// Mean value.
        #[serde(default)]
        offset: f64,
        /// Amplitude.
        amplitude: f64,
        /// Period.
        period: f64,
        /// Start of the first period.
        #[serde(default)]
        delay: f64,
    },
    /// Piecewise-linear interpolation of a table; constant beyond its ends.
    Table {
        /// Strictly increasing times (min).
        t: Vec<f64>,
        /// Values at those times.
        value: Vec<f64>,
    },
}

/// The file form of [`Signal`], externally tagged (see [`crate::tagged`]).
#[derive(Deserialize)]
#[serde(remote = "Signal", rename_all = "snake_case", deny_unknown_fields)]
enum SignalDef {
    Zero,
    Constant {
        value: f64,
    },
    Sine {
        #[serde(default)]
        offset: f64,
        amplitude: f64,
        period: f64,
        #[serde(default)]
        phase: f64,
    },
    SmoothRamp {
        t_start: f64,
        t_end: f64,
        from: f64,
        to: f64,
    },
    Step {
        time: f64,
        #[serde(default)]
        from: f64,
        to: f64,
    },
    Square {
        #[serde(default)]
        offset: f64,
        amplitude: f64,
        period: f64,
        #[serde(default)]
        delay: f64,
    },
    Table {
        t: Vec<f64>,
        value: Vec<f64>,
    },
}

tagged_deserialize!(Signal, SignalDef, "signal");

/// A signal that cannot be used, with the reason.
#[derive(Clone, Debug, PartialEq)]
pub struct SignalError {
    /// Dotted path of the offending field inside the signal (or command), e.g. `a_tot.t_end`.
    pub field: String,
    /// What is wrong.
    pub message: String,
}

impl SignalError {
    /// The same error one level down: `field` becomes `prefix.field`.
    #[must_use]
    pub fn within(mut self, prefix: &str) -> Self {
        self.field = format!("{prefix}.{}", self.field);
        self
    }
}

impl Signal {
    /// The value at time `t`.
    #[must_use]
    pub fn eval(&self, t: f64) -> f64 {
        match self {
            Signal::Zero => 0.0,
            Signal::Constant { value } => *value,
            Signal::Sine {
                offset,
                amplitude,
                period,
                phase,
            } => offset + amplitude * (2.0 * std::f64::consts::PI * t / period + phase).sin(),
            Signal::SmoothRamp {
                t_start,
                t_end,
                from,
                to,
            } => {
                if t <= *t_start {
                    *from
                } else if t >= *t_end {
                    *to
                } else {
                    let s = (t - t_start) / (t_end - t_start);
                    from + (to - from) * 0.5 * (1.0 - (std::f64::consts::PI * s).cos())
                }
            }
            Signal::Step { time, from, to } => {
                if t >= *time {
                    *to
                } else {
                    *from
                }
            }
            Signal::Square {
                offset,
                amplitude,
                period,
                delay,
            } => offset + amplitude * square_wave(t - delay, *period),
            Signal::Table { t: ts, value } => interpolate(ts, value, t),
        }
    }

    /// Times where the signal or its derivative jumps (integration stops there). Those of a
    /// square wave are listed in `[0, horizon]` only (it switches infinitely often); the
    /// others are listed whatever their time.
    #[must_use]
    pub fn breakpoints(&self, horizon: f64) -> Vec<f64> {
        match self {
            Signal::SmoothRamp { t_start, t_end, .. } => vec![*t_start, *t_end],
            Signal::Table { t, .. } => t.clone(),
            Signal::Step { time, .. } => vec![*time],
            Signal::Square { period, delay, .. } => square_switches(*delay, *period, horizon),
            _ => Vec::new(),
        }
    }

    /// True when the signal jumps (a step or a square wave), not only bends.
    #[must_use]
    pub fn jumps(&self) -> bool {
        matches!(self, Signal::Step { .. } | Signal::Square { .. })
    }

    /// Checks the signal's numbers.
    ///
    /// # Errors
    /// Non-finite values, a non-positive period, `t_end ≤ t_start`, or a table that is empty,
    /// of mismatched lengths or not strictly increasing in time.
    pub fn validate(&self) -> Result<(), SignalError> {
        let err = |field: &str, message: String| {
            Err(SignalError {
                field: field.into(),
                message,
            })
        };
        let fin = |field: &'static str, v: f64| -> Result<(), SignalError> {
            if v.is_finite() {
                Ok(())
            } else {
                Err(SignalError {
                    field: field.into(),
                    message: format!("{field} = {v} is not finite"),
                })
            }
        };
        match self {
            Signal::Zero => Ok(()),
            Signal::Constant { value } => fin("value", *value),
            Signal::Sine {
                offset,
                amplitude,
                period,
                phase,
            } => {
                fin("offset", *offset)?;
                fin("amplitude", *amplitude)?;
                fin("phase", *phase)?;
                fin("period", *period)?;
                if *period <= 0.0 {
                    return err("period", format!("period = {period} must be > 0"));
                }
                Ok(())
            }
            Signal::SmoothRamp {
                t_start,
                t_end,
                from,
                to,
            } => {
                fin("t_start", *t_start)?;
                fin("t_end", *t_end)?;
                fin("from", *from)?;
                fin("to", *to)?;
                if t_end <= t_start {
                    return err(
                        "t_end",
                        format!("t_end = {t_end} must be greater than t_start = {t_start}"),
                    );
                }
                Ok(())
            }
            Signal::Step { time, from, to } => {
                fin("time", *time)?;
                fin("from", *from)?;
                fin("to", *to)
            }
            Signal::Square {
                offset,
                amplitude,
                period,
                delay,
            } => {
                fin("offset", *offset)?;
                fin("amplitude", *amplitude)?;
                fin("period", *period)?;
                fin("delay", *delay)?;
                if *period <= 0.0 {
                    return err("period", format!("period = {period} must be > 0"));
                }
                Ok(())
            }
            Signal::Table { t, value } => validate_table(t, value, "t", "value"),
        }
    }
}

/// The unit square wave of period `period > 0`: `+1` for `s ∈ [0, period/2)` and `−1` for
/// `s ∈ [period/2, period)`, where `s = t − period·⌊t/period⌋`; periodic for every `t`.
#[must_use]
pub fn square_wave(t: f64, period: f64) -> f64 {
    let s = t / period;
    if s - s.floor() < 0.5 {
        1.0
    } else {
        -1.0
    }
}

/// Most discontinuities a scenario may declare over its horizon (a square wave with a period
/// far below the horizon is rejected at validation rather than integrated piece by piece).
pub const MAX_SWITCHES: usize = 1_000_000;

/// The switching times `delay + k·period/2` (k integer) of a square wave that lie in
/// `[0, horizon]`, in increasing order (none when the period is not a finite positive number).
/// The list stops after [`MAX_SWITCHES`]` + 1` entries, so that a scenario with too many
/// switches can be told so without building a huge list.
#[must_use]
pub fn square_switches(delay: f64, period: f64, horizon: f64) -> Vec<f64> {
    let mut out = Vec::new();
    if !(period > 0.0 && period.is_finite() && delay.is_finite() && horizon.is_finite()) {
        return out;
    }
    let half = 0.5 * period;
    let mut k = ((0.0 - delay) / half).ceil();
    loop {
        let t = delay + k * half;
        if t > horizon {
            break;
        }
        if t >= 0.0 {
            out.push(t);
            if out.len() > MAX_SWITCHES {
                break;
            }
        }
        k += 1.0;
    }
    out
}

/// Checks a (time, value) table: non-empty, equal lengths, finite, strictly increasing times.
///
/// # Errors
/// A [`SignalError`] naming the column and the first offending entry.
pub fn validate_table(
    t: &[f64],
    v: &[f64],
    t_name: &'static str,
    v_name: &'static str,
) -> Result<(), SignalError> {
    if t.is_empty() {
        return Err(SignalError {
            field: t_name.into(),
            message: format!("{t_name} is empty"),
        });
    }
    if t.len() != v.len() {
        return Err(SignalError {
            field: v_name.into(),
            message: format!(
                "{t_name} has {} entries but {v_name} has {}",
                t.len(),
                v.len()
            ),
        });
    }
    for (i, (&ti, &vi)) in t.iter().zip(v).enumerate() {
        if !ti.is_finite() {
            return Err(SignalError {
                field: t_name.into(),
                message: format!("{t_name}[{i}] = {ti} is not finite"),
            });
        }
        if !vi.is_finite() {
            return Err(SignalError {
                field: v_name.into(),
                message: format!("{v_name}[{i}] = {vi} is not finite"),
            });
        }
        if i > 0 && ti <= t[i - 1] {
            return Err(SignalError {
                field: t_name.into(),
                message: format!(
                    "{t_name} must be strictly increasing: {t_name}[{i}] = {ti} follows {}",
                    t[i - 1]
                ),
            });
        }
    }
    Ok(())
}

/// Piecewise-linear interpolation, constant beyond the ends. `ts` must be sorted and non-empty.
#[must_use]
pub fn interpolate(ts: &[f64], vs: &[f64], t: f64) -> f64 {
    if t <= ts[0] {
        return vs[0];
    }
    let n = ts.len();
    if t >= ts[n - 1] {
        return vs[n - 1];
    }
    let i = ts.partition_point(|&x| x <= t);
    let (t0, t1) = (ts[i - 1], ts[i]);
    let w = (t - t0) / (t1 - t0);
    vs[i - 1] + w * (vs[i] - vs[i - 1])
}
