//! Linear active disturbance rejection control (ADRC) for a second-order plant: a linear
//! extended-state observer (ESO) with bandwidth parameterisation and the disturbance-cancelling
//! law, after Gao, "Scaling and bandwidth-parameterization based controller tuning", *Proc.
//! American Control Conference* 2003, pp. 4989–4996, and Han, "From PID to active disturbance
//! rejection control", *IEEE Trans. Ind. Electron.* 56(3):900–906, 2009.
//!
//! # Model
//! `ÿ = f_0 + b_0 u + f`, with `y = x1`, `b_0 = (−f_1a) b_m` and `f_0 = (−f_1a) f_2c` from the
//! known terms (see [the baseline module](crate::baseline)), or a fixed `b_0` override; `f`, the
//! *total disturbance*, lumps everything else (the unknown terms, `−ḟ_1a x2 + ḟ_1b`, the error of
//! `b_0`). The extended state is `[y, ẏ, f]`.
//!
//! # Extended-state observer (Gao 2003)
//! ```text
//! dz1/dt = z2 + β1 (y − z1)
//! dz2/dt = z3 + β2 (y − z1) + f_0 + b_0 u
//! dz3/dt = β3 (y − z1),           β1 = 3ω_o, β2 = 3ω_o², β3 = ω_o³
//! ```
//! With `f` constant the estimation error obeys `s³ + β1 s² + β2 s + β3 = (s + ω_o)³`; for a step
//! of `f` by `d` the error of `z3` is exactly `d e^{−ω_o t}(1 + ω_o t + (ω_o t)²/2)`.
//!
//! # Control law (Gao 2003)
//! ```text
//! u_0  = k_p (y_d − z1) + k_d (ẏ_d − z2) + ÿ_d,     k_p = ω_c², k_d = 2ω_c
//! u_nc = (u_0 − z3 − f_0) / b_0,                      u = sat(u_nc)
//! ```
//! so that, with the observer converged and `u` unsaturated, `ÿ ≈ u_0` and the tracking error
//! obeys `(s + ω_c)² e = 0`. The ADRC tracks the paper's reference model
//! `y_d = (a_m/(p+a_m))² r` ([`ReferenceModel`]), which gives `ẏ_d` and
//! `ÿ_d = a_m (a_m (r − z_r) − ẏ_d)` without differentiating `r`.
//!
//! # Input limits
//! The ESO is driven by the *applied*, saturated `u`, not by `u_nc`: while the input saturates,
//! `z3` keeps estimating the disturbance that acts with the input actually applied, and the law
//! has no integrator of its own, so nothing winds up.
//!
//! # Manual and auto
//! The ESO runs in every mode with the applied input, so its estimates are ready when the loop
//! closes. With [`FilterPolicy::Hold`] the reference model is held and [`start_bumpless`] puts it
//! at rest at `z1` (`y_d = z1`, `ẏ_d = ÿ_d = 0`); the first automatic output is then
//! `−(k_d z2 + z3 + f_0)/b_0`, which equals the manual input when the ESO has converged to a
//! plant at rest (`z2 = 0`, `z3 = −f_0 − b_0 u`).
//!
//! # States
//! `[z1, z2, z3, z_r, y_d]`, the last two the reference model's.

use crate::baseline::{Law, Sampled, SignalSet};
use crate::guard::{self, neg_f1a_floor};
use crate::known::KnownTerms;
use crate::law::{Drive, FilterPolicy, Inputs};
use crate::params::ParamError;
use crate::reference::ReferenceModel;

/// Number of states: z1, z2, z3, z_r, y_d.
pub const N: usize = 5;

/// ADRC parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Params {
    /// ω_o: observer bandwidth (all three ESO poles at −ω_o). Must be > 0; commonly 3–10 ω_c.
    pub omega_o: f64,
    /// ω_c: closed-loop bandwidth (both poles of the tracking error at −ω_c). Must be > 0.
    pub omega_c: f64,
    /// a_m: pole of the reference model `(a_m/(p+a_m))² r`, as in the paper controller. > 0.
    pub a_m: f64,
    /// b_m: known value of the control gain b, as in the paper controller. Finite, non-zero.
    pub b_m: f64,
    /// A fixed b_0 instead of `(−f_1a) b_m`; finite and non-zero when given.
    pub b0: Option<f64>,
    /// Smallest `−f_1a` used in `b_0 = (−f_1a) b_m`, as [`crate::Params::f1a_floor`]. > 0.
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
    /// A [`ParamError`] naming `omega_o`, `omega_c`, `a_m`, `b_m`, `b0`, `f1a_floor`, `u_min`
    /// or `u_max`.
    pub fn validate(&self) -> Result<(), ParamError> {
        guard::positive("omega_o", self.omega_o)?;
        guard::positive("omega_c", self.omega_c)?;
        guard::positive("a_m", self.a_m)?;
        guard::non_zero("b_m", self.b_m)?;
        if let Some(b0) = self.b0 {
            guard::non_zero("b0", b0)?;
        }
        guard::positive("f1a_floor", self.f1a_floor)?;
        guard::limits(self.u_min, self.u_max)
    }

    /// ESO gains `[3ω_o, 3ω_o², ω_o³]` (Gao 2003).
    #[must_use]
    pub fn eso_gains(&self) -> [f64; 3] {
        let w = self.omega_o;
        [3.0 * w, 3.0 * w * w, w * w * w]
    }
}

/// `(b_0, f_0, clamped)`: `b_0 = (−f_1a) b_m` (or the override), `f_0 = (−f_1a) f_2c`, with `−f_1a`
/// floored at `f1a_floor` (see [the baseline module](crate::baseline)).
#[inline]
#[must_use]
pub fn model_gain(b_m: f64, b0: Option<f64>, f1a_floor: f64, k: &KnownTerms) -> (f64, f64, bool) {
    let (neg, clamped) = neg_f1a_floor(f1a_floor, k);
    let b = match b0 {
        Some(b) => b,
        None => neg * b_m,
    };
    (b, neg * k.f_2c, clamped && b0.is_none())
}

/// The ADRC's signals at one instant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Signals {
    /// Measurement y = x1.
    pub y: f64,
    /// y_d.
    pub y_d: f64,
    /// ẏ_d.
    pub yd_dot: f64,
    /// ÿ_d.
    pub yd_ddot: f64,
    /// z1, estimate of y.
    pub z1: f64,
    /// z2, estimate of ẏ.
    pub z2: f64,
    /// z3, estimate of the total disturbance f.
    pub z3: f64,
    /// b_0 used.
    pub b0: f64,
    /// f_0 used.
    pub f0: f64,
    /// u_0, the desired ÿ.
    pub u0: f64,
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
        "y_d",
        "yd_dot",
        "yd_ddot",
        "z1",
        "z2",
        "z3",
        "b0",
        "f0",
        "u0",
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
            self.y_d,
            self.yd_dot,
            self.yd_ddot,
            self.z1,
            self.z2,
            self.z3,
            self.b0,
            self.f0,
            self.u0,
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

/// `(ẏ_d, ÿ_d)` of the reference model for command `r`.
#[inline]
#[must_use]
pub fn reference_rates(rm: &ReferenceModel, a_m: f64, r: f64) -> (f64, f64) {
    let (dz, dyd) = rm.derivative(a_m, r);
    (dyd, a_m * (dz - dyd))
}

/// The state derivative and the signals (continuous face).
#[inline]
#[must_use]
pub fn evaluate(p: &Params, x: &[f64; N], inp: &Inputs, drive: Drive) -> ([f64; N], Signals) {
    let y = inp.x1;
    let [z1, z2, z3, zr, y_d] = *x;
    let rm = ReferenceModel { z1: zr, y_d };
    let (yd_dot, yd_ddot) = reference_rates(&rm, p.a_m, inp.r);
    let (b0, f0, f1a_clamped) = model_gain(p.b_m, p.b0, p.f1a_floor, &inp.known);
    let u0 = p.omega_c * p.omega_c * (y_d - z1) + 2.0 * p.omega_c * (yd_dot - z2) + yd_ddot;
    let u_nc = (u0 - z3 - f0) / b0;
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
    let [l1, l2, l3] = p.eso_gains();
    let ey = y - z1;
    let (dzr, dyd) = if run {
        rm.derivative(p.a_m, inp.r)
    } else {
        (0.0, 0.0)
    };
    let deriv = [z2 + l1 * ey, z3 + l2 * ey + f0 + b0 * u, l3 * ey, dzr, dyd];
    let sig = Signals {
        y,
        y_d,
        yd_dot,
        yd_ddot,
        z1,
        z2,
        z3,
        b0,
        f0,
        u0,
        u_nc,
        u,
        saturated,
        f1a_clamped,
    };
    (deriv, sig)
}

/// Puts the reference model at rest at `z1` (see the [module docs](self)); the ESO is kept.
pub fn start_bumpless(_p: &Params, x: &mut [f64; N], _inp: &Inputs, _u: f64) {
    x[3] = x[0];
    x[4] = x[0];
}

/// A state at rest: the ESO at `y` with `ẏ = 0` and the disturbance estimate that holds the
/// plant there with input `u` (`z3 = −f_0 − b_0 u`), the reference model at rest at `y`.
#[must_use]
pub fn at_rest(p: &Params, y: f64, known: &KnownTerms, u: f64) -> [f64; N] {
    let (b0, f0, _) = model_gain(p.b_m, p.b0, p.f1a_floor, known);
    [y, 0.0, -f0 - b0 * u, y, y]
}

/// The ADRC as a [`Law`].
#[derive(Clone, Copy, Debug)]
pub struct Adrc;

impl Law<N> for Adrc {
    type Params = Params;
    type Signals = Signals;
    const STATE_NAMES: [&'static str; N] = ["z1", "z2", "z3", "z_r", "y_d"];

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
    /// The ESO's poles are all at −ω_o, but its matrix is far from normal (a triple pole):
    /// `2ω_o` keeps Heun's method well inside its stability region.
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

/// The sampled ADRC.
pub type Controller = Sampled<Adrc, N>;
