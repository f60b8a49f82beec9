//! PID with setpoint weighting, derivative on the filtered measurement and anti-windup, after
//! Åström & Hägglund, *Advanced PID Control* (ISA, 2006), Ch. 3 (the algorithm, filtering and
//! setpoint weighting, integrator windup, bumpless transfer); the same forms are in Åström &
//! Murray, *Feedback Systems* (2008), §10.4–10.5.
//!
//! # Law
//! With `y = x1` the measurement and `r` the command (the PID acts on `r` directly, not on the
//! reference model of the paper controller: setpoint weighting `b` is the PID's own way of
//! shaping the response to command changes):
//!
//! ```text
//! P = K (b r − y)                                    (setpoint weighting)
//! T_f dy_f/dt = y − y_f,   T_f = T_d / N              (first-order measurement filter)
//! D = −K T_d dy_f/dt = −K N (y − y_f)                (derivative on the measurement)
//! v = P + I + D,   u = sat(v) = min(max(v, u_min), u_max)
//! ```
//!
//! and the integrator `I`, with `e = r − y`:
//!
//! ```text
//! back-calculation:          dI/dt = (K/T_i) e + (u − v)/T_t
//! conditional integration:  dI/dt = (K/T_i) e, or 0 while v lies beyond a limit and
//!                                 (K/T_i) e would drive it further out
//! none:                           dI/dt = (K/T_i) e
//! ```
//!
//! `u` is the input actually applied: the saturated `v` in auto mode, the manual input, or the
//! held input over a sample interval of the sampled face. With back-calculation the integrator
//! therefore *tracks* the applied input with time constant `T_t` whenever it differs from `v`
//! (saturation, manual mode), which is Åström & Hägglund's tracking mode. `T_d = 0` gives a PI
//! controller (no filter, `D = 0`).
//!
//! # Manual and auto
//! With [`FilterPolicy::Hold`] (the default of [`GuardOptions`](crate::guard::GuardOptions)) the
//! integrator is frozen in manual mode and [`start_bumpless`] sets `I = u − P − D` (so `v = u`)
//! at every manual sample and at the first automatic one: the first automatic output equals the
//! last manual one. With [`FilterPolicy::Run`] the integrator follows its law with the manual `u`
//! (with back-calculation it tracks `u`; without, it winds up).
//!
//! # States and signals
//! States `[I, y_f]`. The measurement filter runs in every mode.

use crate::baseline::{Law, Sampled, SignalSet};
use crate::guard;
use crate::law::{Drive, FilterPolicy, Inputs};
use crate::params::ParamError;

/// Number of states: `I`, `y_f`.
pub const N: usize = 2;

/// How the integrator is kept from winding up while the input saturates.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub enum AntiWindup {
    /// None: the integrator integrates `(K/T_i) e` whatever the input does.
    None,
    /// Back-calculation with tracking time constant `t_t` (Åström & Hägglund suggest
    /// `T_t = √(T_i T_d)` as a rule of thumb, with `T_t < T_i`).
    BackCalculation {
        /// Tracking time constant T_t > 0.
        t_t: f64,
    },
    /// Conditional integration (clamping): the integrator stops while `v` lies beyond a limit
    /// and integrating would push it further.
    ConditionalIntegration,
}

/// PID parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Params {
    /// K: proportional gain. Finite, non-zero (negative for a plant with negative gain).
    pub k: f64,
    /// T_i: integral time. Must be > 0 (a very large value approximates no integral action).
    pub t_i: f64,
    /// T_d: derivative time. Must be ≥ 0 (0 gives a PI controller).
    pub t_d: f64,
    /// N: derivative filter ratio, `T_f = T_d/N`; Åström & Hägglund: typically 8–20. Must be > 0.
    pub n_d: f64,
    /// b: setpoint weight of the proportional term, usually in `[0, 1]`. Must be ≥ 0.
    pub b: f64,
    /// Anti-windup scheme.
    pub anti_windup: AntiWindup,
    /// Lower input limit.
    pub u_min: f64,
    /// Upper input limit; must exceed `u_min`.
    pub u_max: f64,
}

impl Params {
    /// Checks every field; the first offending one is returned.
    ///
    /// # Errors
    /// A [`ParamError`] naming `k`, `t_i`, `t_d`, `n_d`, `b`, `t_t`, `u_min` or `u_max`.
    pub fn validate(&self) -> Result<(), ParamError> {
        guard::non_zero("k", self.k)?;
        guard::positive("t_i", self.t_i)?;
        guard::non_negative("t_d", self.t_d)?;
        guard::positive("n_d", self.n_d)?;
        guard::non_negative("b", self.b)?;
        if let AntiWindup::BackCalculation { t_t } = self.anti_windup {
            guard::positive("t_t", t_t)?;
        }
        guard::limits(self.u_min, self.u_max)
    }
}

/// The PID's signals at one instant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Signals {
    /// Measurement y = x1.
    pub y: f64,
    /// Command r.
    pub r: f64,
    /// Control error e = r − y.
    pub e: f64,
    /// Proportional term P.
    pub p: f64,
    /// Integral term I.
    pub i: f64,
    /// Derivative term D.
    pub d: f64,
    /// Filtered measurement y_f.
    pub y_f: f64,
    /// Unsaturated control v = P + I + D.
    pub u_nc: f64,
    /// Applied input u.
    pub u: f64,
    /// dI/dt as applied (0 while conditional integration holds the integrator).
    pub di: f64,
    /// In auto mode, v lay outside the limits.
    pub saturated: bool,
}

impl Signals {
    /// Column names of [`Signals::signal_values`].
    pub const SIGNAL_NAMES: [&'static str; 11] = [
        "y",
        "r",
        "e",
        "p",
        "i",
        "d",
        "y_f",
        "u_nc",
        "u",
        "di",
        "saturated",
    ];

    /// The values, in the order of [`Signals::SIGNAL_NAMES`] (`saturated` as 0 or 1).
    #[must_use]
    pub fn signal_values(&self) -> [f64; 11] {
        [
            self.y,
            self.r,
            self.e,
            self.p,
            self.i,
            self.d,
            self.y_f,
            self.u_nc,
            self.u,
            self.di,
            f64::from(u8::from(self.saturated)),
        ]
    }
}

impl SignalSet for Signals {
    const NAMES: &'static [&'static str] = &Self::SIGNAL_NAMES;
    fn write_values(&self, out: &mut [f64]) {
        for (o, v) in out.iter_mut().zip(self.signal_values()) {
            *o = v;
        }
    }
    fn u_nc(&self) -> f64 {
        self.u_nc
    }
    fn u(&self) -> f64 {
        self.u
    }
}

/// `(P, D, dy_f/dt)` at one instant: setpoint-weighted P and the filtered derivative on the
/// measurement (see the [module docs](self)).
#[inline]
#[must_use]
pub fn terms(p: &Params, y: f64, r: f64, y_f: f64) -> (f64, f64, f64) {
    let prop = p.k * (p.b * r - y);
    if p.t_d > 0.0 {
        let dyf = (y - y_f) * p.n_d / p.t_d;
        (prop, -p.k * p.t_d * dyf, dyf)
    } else {
        (prop, 0.0, 0.0)
    }
}

/// dI/dt for error `e`, unsaturated `v` and applied `u` (see the [module docs](self)).
#[inline]
#[must_use]
pub fn integrator_rate(p: &Params, e: f64, v: f64, u: f64) -> f64 {
    let base = p.k / p.t_i * e;
    match p.anti_windup {
        AntiWindup::None => base,
        AntiWindup::BackCalculation { t_t } => base + (u - v) / t_t,
        AntiWindup::ConditionalIntegration => {
            if (v > p.u_max && base > 0.0) || (v < p.u_min && base < 0.0) {
                0.0
            } else {
                base
            }
        }
    }
}

/// The state derivative `[dI/dt, dy_f/dt]` and the signals (continuous face).
#[inline]
#[must_use]
pub fn evaluate(p: &Params, x: &[f64; N], inp: &Inputs, drive: Drive) -> ([f64; N], Signals) {
    let (y, r) = (inp.x1, inp.r);
    let (i, y_f) = (x[0], x[1]);
    let (prop, d, dyf) = terms(p, y, r, y_f);
    let v = prop + i + d;
    let e = r - y;
    let (u, saturated, run) = match drive {
        Drive::Auto => {
            let u = guard::clamp(v, p.u_min, p.u_max);
            (u, u != v, true)
        }
        Drive::Manual { u, filters } => (
            guard::clamp(u, p.u_min, p.u_max),
            false,
            filters == FilterPolicy::Run,
        ),
    };
    let di = if run {
        integrator_rate(p, e, v, u)
    } else {
        0.0
    };
    let sig = Signals {
        y,
        r,
        e,
        p: prop,
        i,
        d,
        y_f,
        u_nc: v,
        u,
        di,
        saturated,
    };
    ([di, dyf], sig)
}

/// Sets `I = u − P − D`, so that `v = u` at this instant (bumpless transfer, Åström & Hägglund
/// Ch. 3); `y_f` is kept (it has followed the measurement).
pub fn start_bumpless(p: &Params, x: &mut [f64; N], inp: &Inputs, u: f64) {
    let (prop, d, _) = terms(p, inp.x1, inp.r, x[1]);
    x[0] = u - prop - d;
}

/// A state at rest for measurement `y`, command `r` and input `u`: `y_f = y`, `I = u − P`.
#[must_use]
pub fn at_rest(p: &Params, y: f64, r: f64, u: f64) -> [f64; N] {
    let mut x = [0.0, y];
    x[0] = u - terms(p, y, r, y).0;
    x
}

/// The PID as a [`Law`].
#[derive(Clone, Copy, Debug)]
pub struct Pid;

impl Law<N> for Pid {
    type Params = Params;
    type Signals = Signals;
    const STATE_NAMES: [&'static str; N] = ["i", "y_f"];

    fn validate(p: &Params) -> Result<(), ParamError> {
        p.validate()
    }
    fn limits(p: &Params) -> (f64, f64) {
        (p.u_min, p.u_max)
    }
    #[inline]
    fn evaluate(p: &Params, x: &[f64; N], inp: &Inputs, drive: Drive) -> ([f64; N], Signals) {
        evaluate(p, x, inp, drive)
    }
    fn start_bumpless(p: &Params, x: &mut [f64; N], inp: &Inputs, u: f64) {
        start_bumpless(p, x, inp, u);
    }
    fn rate_bound(p: &Params, _x: &[f64; N], _inp: &Inputs) -> f64 {
        let filt = if p.t_d > 0.0 { p.n_d / p.t_d } else { 0.0 };
        let track = match p.anti_windup {
            AntiWindup::BackCalculation { t_t } => 1.0 / t_t,
            _ => 0.0,
        };
        if filt > track {
            filt
        } else {
            track
        }
    }
    fn output_estimate(x: &[f64; N]) -> f64 {
        x[1]
    }
}

/// The sampled PID.
pub type Controller = Sampled<Pid, N>;
