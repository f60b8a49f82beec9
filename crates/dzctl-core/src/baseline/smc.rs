//! Sliding-mode control with a boundary layer for the second-order model, with the velocity
//! taken from a linear observer (x2 is not measured, as in the paper), after Slotine & Li,
//! *Applied Nonlinear Control* (Prentice Hall, 1991), §7.1 (sliding surfaces, the reaching
//! condition `½ d(s²)/dt ≤ −η|s|` and its reaching time `t_r ≤ |s(0)|/η`) and §7.2 (the boundary
//! layer `sat(s/φ)`).
//!
//! # Model and observer
//! `ÿ = f_0 + b_0 u + f` with `b_0 = (−f_1a) b_m`, `f_0 = (−f_1a) f_2c` from the known terms, or a
//! fixed `b_0` (see [the baseline module](crate::baseline)). A Luenberger observer of `(y, ẏ)`
//! for this model, both poles at `−ω_o`:
//!
//! ```text
//! dŷ/dt = v̂ + l1 (y − ŷ),    dv̂/dt = f_0 + b_0 u + l2 (y − ŷ),    l1 = 2ω_o, l2 = ω_o²
//! ```
//!
//! driven by the applied input `u`.
//!
//! # Surface and law (Slotine & Li §7.1–7.2)
//! ```text
//! e = ŷ − y_d,   ė = v̂ − ẏ_d,   s = ė + λ e
//! u_nc = (ÿ_d − f_0 − λ ė − k sat(s/φ)) / b_0,     u = sat(u_nc)
//! ```
//! With `ỹ = y − ŷ`, along the observer `ds/dt = b_0 (u − u_nc) − k sat(s/φ) + (l2 + λ l1) ỹ`:
//! while `u` is not saturated and `|(l2 + λ l1) ỹ| ≤ F < k`, `s ds/dt ≤ −(k − F)|s|` outside the
//! layer, so `|s|` reaches `φ` within `|s(0)|/(k − F)` (with `η = k − F`) and stays there. The
//! observer error `ỹ` carries the total disturbance `f` (its steady state under a constant `f`
//! is `f/ω_o²`), so `k` must dominate the disturbance seen through the observer. Inside the
//! layer the law is linear with slope `k/φ`: a constant disturbance leaves an error of order
//! `φ f/(k λ)` (no integral action).
//!
//! The SMC tracks the paper's reference model `y_d = (a_m/(p+a_m))² r`, which gives `ẏ_d` and
//! `ÿ_d` without differentiating `r`.
//!
//! # Manual and auto
//! The observer runs in every mode with the applied input. With [`FilterPolicy::Hold`] the
//! reference model is held and [`start_bumpless`] puts it at rest at `ŷ` (`e = 0`). The law has
//! no state holding `u`: the first automatic output is `−(f_0 + λ v̂ + k sat(v̂/φ))/b_0`, which
//! differs from the manual input by whatever input the plant needed at rest.
//!
//! # States
//! `[ŷ, v̂, z_r, y_d]`, the last two the reference model's.

use crate::baseline::adrc::{model_gain, reference_rates};
use crate::baseline::{Law, Sampled, SignalSet};
use crate::guard;
use crate::known::KnownTerms;
use crate::law::{Drive, FilterPolicy, Inputs};
use crate::params::ParamError;
use crate::reference::ReferenceModel;

/// Number of states: ŷ, v̂, z_r, y_d.
pub const N: usize = 4;

/// SMC parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Params {
    /// λ: slope of the sliding surface `s = ė + λ e` (the error decays as `e^{−λt}` on it). > 0.
    pub lambda: f64,
    /// k: switching gain; must exceed the disturbance seen through the observer. > 0.
    pub k: f64,
    /// φ: boundary-layer width. > 0.
    pub phi: f64,
    /// ω_o: observer bandwidth (both poles at −ω_o). > 0.
    pub omega_o: f64,
    /// a_m: pole of the reference model, as in the paper controller. > 0.
    pub a_m: f64,
    /// b_m: known value of the control gain b. Finite, non-zero.
    pub b_m: f64,
    /// A fixed b_0 instead of `(−f_1a) b_m`; finite and non-zero when given.
    pub b0: Option<f64>,
    /// Smallest `−f_1a` used in `b_0`. > 0.
    pub f1a_floor: f64,
    /// Lower input limit.
    pub u_min: f64,
    /// Upper input limit; must exceed `u_min`.
    pub u_max: f64,
}

impl Params {
    /// Checks every field; the first offending one is returned.
    ///
    /// # Errors
    /// A [`ParamError`] naming `lambda`, `k`, `phi`, `omega_o`, `a_m`, `b_m`, `b0`, `f1a_floor`,
    /// `u_min` or `u_max`.
    pub fn validate(&self) -> Result<(), ParamError> {
        guard::positive("lambda", self.lambda)?;
        guard::positive("k", self.k)?;
        guard::positive("phi", self.phi)?;
        guard::positive("omega_o", self.omega_o)?;
        guard::positive("a_m", self.a_m)?;
        guard::non_zero("b_m", self.b_m)?;
        if let Some(b0) = self.b0 {
            guard::non_zero("b0", b0)?;
        }
        guard::positive("f1a_floor", self.f1a_floor)?;
        guard::limits(self.u_min, self.u_max)
    }
}

/// The boundary-layer saturation `sat(s/φ)`: `s/φ` inside `[−φ, φ]`, `±1` outside (Slotine & Li
/// §7.2).
#[inline]
#[must_use]
pub fn sat(s: f64, phi: f64) -> f64 {
    (s / phi).clamp(-1.0, 1.0)
}

/// The SMC's signals at one instant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Signals {
    /// Measurement y = x1.
    pub y: f64,
    /// ŷ.
    pub y_hat: f64,
    /// v̂, estimate of ẏ.
    pub v_hat: f64,
    /// ỹ = y − ŷ.
    pub y_tilde: f64,
    /// y_d.
    pub y_d: f64,
    /// ẏ_d.
    pub yd_dot: f64,
    /// ÿ_d.
    pub yd_ddot: f64,
    /// e = ŷ − y_d.
    pub e: f64,
    /// The sliding variable s = ė + λ e.
    pub s: f64,
    /// b_0 used.
    pub b0: f64,
    /// Unsaturated control.
    pub u_nc: f64,
    /// Applied input.
    pub u: f64,
    /// In auto mode, u_nc lay outside the limits.
    pub saturated: bool,
    /// `−f_1a` fell below the floor and the floor was used in b_0.
    pub f1a_clamped: bool,
}

impl Signals {
    /// Column names of [`Signals::signal_values`].
    pub const SIGNAL_NAMES: [&'static str; 14] = [
        "y",
        "y_hat",
        "v_hat",
        "y_tilde",
        "y_d",
        "yd_dot",
        "yd_ddot",
        "e",
        "s",
        "b0",
        "u_nc",
        "u",
        "saturated",
        "f1a_clamped",
    ];

    /// The values, in the order of [`Signals::SIGNAL_NAMES`] (flags as 0 or 1).
    #[must_use]
    pub fn signal_values(&self) -> [f64; 14] {
        [
            self.y,
            self.y_hat,
            self.v_hat,
            self.y_tilde,
            self.y_d,
            self.yd_dot,
            self.yd_ddot,
            self.e,
            self.s,
            self.b0,
            self.u_nc,
            self.u,
            f64::from(u8::from(self.saturated)),
            f64::from(u8::from(self.f1a_clamped)),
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

/// The state derivative and the signals (continuous face).
#[inline]
#[must_use]
pub fn evaluate(p: &Params, x: &[f64; N], inp: &Inputs, drive: Drive) -> ([f64; N], Signals) {
    let y = inp.x1;
    let [y_hat, v_hat, zr, y_d] = *x;
    let rm = ReferenceModel { z1: zr, y_d };
    let (yd_dot, yd_ddot) = reference_rates(&rm, p.a_m, inp.r);
    let (b0, f0, f1a_clamped) = model_gain(p.b_m, p.b0, p.f1a_floor, &inp.known);
    let e = y_hat - y_d;
    let e_dot = v_hat - yd_dot;
    let s = e_dot + p.lambda * e;
    let u_nc = (yd_ddot - f0 - p.lambda * e_dot - p.k * sat(s, p.phi)) / b0;
    let (u, saturated, run) = match drive {
        Drive::Auto => {
            let u = guard::clamp(u_nc, p.u_min, p.u_max);
            (u, u != u_nc, true)
        }
        Drive::Manual { u, filters } => (
            guard::clamp(u, p.u_min, p.u_max),
            false,
            filters == FilterPolicy::Run,
        ),
    };
    let y_tilde = y - y_hat;
    let (l1, l2) = (2.0 * p.omega_o, p.omega_o * p.omega_o);
    let (dzr, dyd) = if run {
        rm.derivative(p.a_m, inp.r)
    } else {
        (0.0, 0.0)
    };
    let deriv = [v_hat + l1 * y_tilde, f0 + b0 * u + l2 * y_tilde, dzr, dyd];
    let sig = Signals {
        y,
        y_hat,
        v_hat,
        y_tilde,
        y_d,
        yd_dot,
        yd_ddot,
        e,
        s,
        b0,
        u_nc,
        u,
        saturated,
        f1a_clamped,
    };
    (deriv, sig)
}

/// Puts the reference model at rest at `ŷ`; the observer is kept.
pub fn start_bumpless(_p: &Params, x: &mut [f64; N], _inp: &Inputs, _u: f64) {
    x[2] = x[0];
    x[3] = x[0];
}

/// A state at rest at `y`: `ŷ = y`, `v̂ = 0`, the reference model at rest at `y`.
#[must_use]
pub fn at_rest(y: f64) -> [f64; N] {
    [y, 0.0, y, y]
}

/// The SMC as a [`Law`].
#[derive(Clone, Copy, Debug)]
pub struct Smc;

impl Law<N> for Smc {
    type Params = Params;
    type Signals = Signals;
    const STATE_NAMES: [&'static str; N] = ["y_hat", "v_hat", "z_r", "y_d"];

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
    /// The observer's double pole at −ω_o (non-normal: `2ω_o`), and the reference model.
    fn rate_bound(p: &Params, _x: &[f64; N], _inp: &Inputs) -> f64 {
        let w = 2.0 * p.omega_o;
        if w > p.a_m {
            w
        } else {
            p.a_m
        }
    }
    fn output_estimate(x: &[f64; N]) -> f64 {
        x[0]
    }
}

/// The sampled SMC.
pub type Controller = Sampled<Smc, N>;

/// `b_0` for these parameters and known terms (see [`model_gain`]).
#[must_use]
pub fn b0(p: &Params, k: &KnownTerms) -> f64 {
    model_gain(p.b_m, p.b0, p.f1a_floor, k).0
}
