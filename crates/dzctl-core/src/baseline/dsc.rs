//! The ablation: the paper's observer and adaptive backstepping / dynamic-surface design carried
//! out with **quadratic** Lyapunov functions instead of dead-zone ones, everything else kept.
//!
//! The paper (Rincón, Restrepo & Hoyos 2021) builds every Lyapunov function from a dead-zone
//! quadratic form (`V_x1 = ½ f_v1²`-type, eqs. 28–30; `V_e1 = ½ f_e1²`, eqs. 60–61;
//! `V_e2 = ½ f_e2²`, eqs. 81–82). Here each is the classic quadratic form, `½ x̄1²`, `½ e1²`,
//! `½ e2²`, and each step of the design is redone with it. Where the dead zone made a
//! discontinuity unnecessary, the quadratic design needs the classic smooth substitute; where the
//! paper added a term only the dead zone could absorb, it is dropped.
//!
//! # Observer (replaces Theorem 1's eqs. 7, 46, 48, 54)
//! With `V_x1 = ½ x̄1²` the paper's Tasks 1–12 go through with `f_v1 → x̄1`. The step that
//! bounds the unknown term, `−x̄1 δ ≤ |x̄1| φᵀθ` with `φ = [|f_1a|, 1]` (eq. 41), led the paper to
//! `|f_v1| = f_v1 sat_x1` (eq. 45), continuous because `f_v1 = 0` inside the band. With a
//! quadratic form the same step needs `|x̄1| = x̄1 sgn(x̄1)`, discontinuous; the classic remedy
//! (Polycarpou & Ioannou, "A robust adaptive nonlinear control design", *Automatica* 32(3):
//! 423–427, 1996) is `|x̄1| ≤ x̄1 tanh(x̄1/κ) + 0.2785 κ`, so `sat_x1 → tanh(x̄1/κ)`:
//!
//! ```text
//! dx̂1/dt = −f_1a x̂2 + f_1b + g_1                                  (7a)
//! dx̂2/dt = −a_2 x̂2 + b_m u + f_2c                                  (7b)
//! g_1    = −k_o x̄1 − f_1a² x̄1/(4a_2) − tanh(x̄1/κ) φᵀθ̂               (48, f_v1 → x̄1, sat_x1 → tanh)
//! dθ̂/dt  = Γ (x̄1 tanh(x̄1/κ) φ − σ θ̂)                               (54, |f_v1| → x̄1 tanh(x̄1/κ))
//! ```
//!
//! which gives `dV/dt ≤ −k_o x̄1² + 0.2785 κ φᵀθ` (+ `σ θ̃ᵀθ̂` with leakage): convergence of `x̄1`
//! to a residual set instead of the paper's asymptotic convergence to `|x̄1| ≤ ε`. The paper's
//! update law needs no leakage because `f_v1 = 0` stops it inside the band; here
//! `x̄1 tanh(x̄1/κ) > 0` whenever `x̄1 ≠ 0`, so with `σ = 0` (the default, the plain ablation)
//! θ̂ never stops growing under noise — the parameter drift the dead zone exists to prevent.
//! `σ > 0` is the classic σ-modification (Ioannou & Sun, *Robust Adaptive Control*, 1996,
//! Ch. 8), offered as an option.
//!
//! # Controller (replaces Theorem 2's eqs. 61–76)
//! With `V_e1 = ½ e1²`, `e1 = x̂1 − y_d` (58), eq. (59) gives
//! `dV_e1/dt = e1 (−f_1a x̂2 + f_1b + g_1 − ẏ_d)`. The paper added and subtracted `k_c1 e1 f_e1`
//! (63), took the absolute value of the bracket and `sgn(f_e1)` (66), replaced `sgn(f_e1)` by the
//! smooth `sat_e1` thanks to `|f_e1| = f_e1 sat_e1` (68–69), and added `k_f` against the filtering
//! error (65, 67), to arrive at `x_2d = −sat_e1 T_1`, `T_1 = |N_1|/(−f_1a) + k_f` (67, 72). With a
//! quadratic form none of that is needed (nor continuous: `sgn(e1)` has no smooth equivalent
//! with `|e1| = e1 sat(e1)`), and the classic backstepping virtual control cancels the bracket:
//!
//! ```text
//! N_1  = f_1b + g_1 + k_c1 e1 − ẏ_d                                (the numerator of 67, no |·|)
//! x_2d = −N_1/(−f_1a)                                              (replaces 67, 72)
//! τ_2 dx_2df/dt = x_2d − x_2df                                      (replaces 75–76, 80)
//! ```
//!
//! the first-order DSC filter of Swaroop, Hedrick, Yip & Gerdes, "Dynamic surface control for a
//! class of nonlinear systems", *IEEE TAC* 45(10):1893–1899, 2000: its output's derivative is
//! `(x_2d − x_2df)/τ_2`, no differentiation of `x_2d` (eq. 80 in the paper). Then
//! `dV_e1/dt = −k_c1 e1² + (−f_1a) e1 e2 + (−f_1a) e1 (x_2df − x_2d)`, and with `V_e2 = ½ e2²`,
//! `e2 = x̂2 − x_2df` (74), eq. (79) and the paper's control law unchanged,
//!
//! ```text
//! u_nc = (−k_c2 f_1a² e2 + a_2 x̂2 − f_2c + dx_2df/dt) / b_m        (85)
//! ```
//!
//! `dV_e2/dt = −k_c2 f_1a² e2²` (86), and the sum is negative definite in `(e1, e2)` under the
//! paper's own condition `k_c1 k_c2 > 1/4` (eqs. 93–97 with `f_e → e`), up to the DSC filter
//! error, which Swaroop et al. bound by taking `τ_2` small (no `k_f`). The result is convergence
//! of `e1` to a residual set that shrinks with `τ_2`, `κ`, and the observer's residual, instead of
//! the paper's `|e1| ≤ ε`.
//!
//! # Manual and auto
//! The observer runs in every mode with the applied input, as the paper's. With
//! [`FilterPolicy::Hold`] the reference model and `x_2df` are held, and [`start_bumpless`] puts
//! the reference at rest at `x̂1` and `x_2df = x_2d` (so `dx_2df/dt = 0`), as the paper
//! controller's `start_bumpless` does with `T_1f`.
//!
//! # States
//! `[x̂1, x̂2, θ̂1, θ̂2, x_2df, z_r, y_d]`: the paper controller's seven, with `x_2df` in place of
//! `T_1f`.

use crate::baseline::{Law, Sampled, SignalSet};
use crate::guard::{self, neg_f1a_floor};
use crate::known::KnownTerms;
use crate::law::{Drive, FilterPolicy, Inputs};
use crate::params::ParamError;
use crate::reference::ReferenceModel;

/// Number of states: x̂1, x̂2, θ̂1, θ̂2, x_2df, z_r, y_d.
pub const N: usize = 7;

/// Parameters of the quadratic-Lyapunov design. The names are the paper's where the meaning is
/// the same.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Params {
    /// k_o: observer gain on x̄1 in g_1 (eq. 48). > 0.
    pub k_o: f64,
    /// a_2: observer pole of x̂2 (eq. 7b). > 0.
    pub a_2: f64,
    /// γ_a: first diagonal entry of Γ (eq. 54). > 0.
    pub gamma_a: f64,
    /// γ_b: second diagonal entry of Γ (eq. 54). > 0.
    pub gamma_b: f64,
    /// κ: width of the smooth sign `tanh(x̄1/κ)` (in place of the band ε of sat_x1). > 0.
    pub kappa: f64,
    /// σ: leakage of the update law (σ-modification); 0 is the plain ablation. ≥ 0.
    pub sigma: f64,
    /// k_c1: gain on e1 in the virtual control. > 0.
    pub k_c1: f64,
    /// k_c2: gain on e2 in the control law (eq. 85). > 0.
    pub k_c2: f64,
    /// τ_2: time constant of the DSC filter of x_2d. > 0.
    pub tau_2: f64,
    /// a_m: pole of the reference model `(a_m/(p+a_m))² r`. > 0.
    pub a_m: f64,
    /// b_m: known value of the control gain b. Finite, non-zero.
    pub b_m: f64,
    /// Smallest `−f_1a` the virtual control divides by, as [`crate::Params::f1a_floor`]. > 0.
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
    /// A [`ParamError`] naming the field.
    pub fn validate(&self) -> Result<(), ParamError> {
        guard::positive("k_o", self.k_o)?;
        guard::positive("a_2", self.a_2)?;
        guard::positive("gamma_a", self.gamma_a)?;
        guard::positive("gamma_b", self.gamma_b)?;
        guard::positive("kappa", self.kappa)?;
        guard::non_negative("sigma", self.sigma)?;
        guard::positive("k_c1", self.k_c1)?;
        guard::positive("k_c2", self.k_c2)?;
        guard::positive("tau_2", self.tau_2)?;
        guard::positive("a_m", self.a_m)?;
        guard::non_zero("b_m", self.b_m)?;
        guard::positive("f1a_floor", self.f1a_floor)?;
        guard::limits(self.u_min, self.u_max)
    }

    /// The ablation of the paper controller's parameters: the same gains, `κ = ε`, `σ = 0`,
    /// `τ_2 = τ_T1`.
    #[must_use]
    pub fn from_paper(p: &crate::Params) -> Self {
        Self {
            k_o: p.k_o,
            a_2: p.a_2,
            gamma_a: p.gamma_a,
            gamma_b: p.gamma_b,
            kappa: p.eps,
            sigma: 0.0,
            k_c1: p.k_c1,
            k_c2: p.k_c2,
            tau_2: p.tau_t1,
            a_m: p.a_m,
            b_m: p.b_m,
            f1a_floor: p.f1a_floor,
            u_min: p.u_min,
            u_max: p.u_max,
        }
    }
}

/// The signals at one instant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Signals {
    /// Measured x1.
    pub x1: f64,
    /// x̂1.
    pub x1_hat: f64,
    /// x̂2.
    pub x2_hat: f64,
    /// θ̂.
    pub theta_hat: [f64; 2],
    /// x̄1 = x̂1 − x1.
    pub x1_bar: f64,
    /// g_1 (eq. 48 with the quadratic substitutions).
    pub g_1: f64,
    /// y_d.
    pub y_d: f64,
    /// ẏ_d.
    pub yd_dot: f64,
    /// e1 = x̂1 − y_d (eq. 58).
    pub e1: f64,
    /// x_2d, the virtual control.
    pub x2d: f64,
    /// x_2df, its filtered value.
    pub x2df: f64,
    /// dx_2df/dt.
    pub dx2df: f64,
    /// e2 = x̂2 − x_2df (eq. 74).
    pub e2: f64,
    /// u_nc (eq. 85).
    pub u_nc: f64,
    /// Applied input.
    pub u: f64,
    /// `−f_1a` fell below the floor and the floor was used.
    pub f1a_clamped: bool,
    /// In auto mode, u_nc lay outside the limits.
    pub saturated: bool,
}

impl Signals {
    /// Column names of [`Signals::signal_values`].
    pub const SIGNAL_NAMES: [&'static str; 18] = [
        "x1",
        "x1_hat",
        "x2_hat",
        "theta_hat_1",
        "theta_hat_2",
        "x1_bar",
        "g_1",
        "y_d",
        "yd_dot",
        "e1",
        "x2d",
        "x2df",
        "dx2df",
        "e2",
        "u_nc",
        "u",
        "f1a_clamped",
        "saturated",
    ];

    /// The values, in the order of [`Signals::SIGNAL_NAMES`] (flags as 0 or 1).
    #[must_use]
    pub fn signal_values(&self) -> [f64; 18] {
        [
            self.x1,
            self.x1_hat,
            self.x2_hat,
            self.theta_hat[0],
            self.theta_hat[1],
            self.x1_bar,
            self.g_1,
            self.y_d,
            self.yd_dot,
            self.e1,
            self.x2d,
            self.x2df,
            self.dx2df,
            self.e2,
            self.u_nc,
            self.u,
            f64::from(u8::from(self.f1a_clamped)),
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

/// The observer's part at one instant: `(x̄1, tanh(x̄1/κ), g_1, dx̂1/dt, dθ̂/dt)`, eqs. (7a), (48),
/// (54) with the quadratic substitutions (see the [module docs](self)).
#[inline]
#[must_use]
pub fn observer(
    p: &Params,
    x: &[f64; N],
    x1: f64,
    k: &KnownTerms,
) -> (f64, f64, f64, f64, [f64; 2]) {
    let x1_bar = x[0] - x1;
    let th = libm::tanh(x1_bar / p.kappa);
    let phi = [libm::fabs(k.f_1a), 1.0];
    let phi_theta = phi[0] * x[2] + phi[1] * x[3];
    let g_1 = -p.k_o * x1_bar - k.f_1a * k.f_1a * x1_bar / (4.0 * p.a_2) - th * phi_theta;
    let dx1_hat = -k.f_1a * x[1] + k.f_1b + g_1;
    let w = x1_bar * th;
    let dtheta = [
        p.gamma_a * (w * phi[0] - p.sigma * x[2]),
        p.gamma_b * (w * phi[1] - p.sigma * x[3]),
    ];
    (x1_bar, th, g_1, dx1_hat, dtheta)
}

/// The virtual control `x_2d = −(f_1b + g_1 + k_c1 e1 − ẏ_d)/(−f_1a)` and whether `−f_1a` was
/// floored (see the [module docs](self)).
#[inline]
#[must_use]
pub fn virtual_control(p: &Params, k: &KnownTerms, g_1: f64, e1: f64, yd_dot: f64) -> (f64, bool) {
    let (neg, clamped) = neg_f1a_floor(p.f1a_floor, k);
    (-(k.f_1b + g_1 + p.k_c1 * e1 - yd_dot) / neg, clamped)
}

/// The state derivative and the signals (continuous face).
#[inline]
#[must_use]
pub fn evaluate(p: &Params, x: &[f64; N], inp: &Inputs, drive: Drive) -> ([f64; N], Signals) {
    let k = &inp.known;
    let (x1_bar, _, g_1, dx1_hat, dtheta) = observer(p, x, inp.x1, k);
    let rm = ReferenceModel {
        z1: x[5],
        y_d: x[6],
    };
    let yd_dot = rm.yd_dot(p.a_m);
    let e1 = x[0] - rm.y_d;
    let (x2d, f1a_clamped) = virtual_control(p, k, g_1, e1, yd_dot);
    let x2df = x[4];
    let dx2df_law = (x2d - x2df) / p.tau_2;
    let e2 = x[1] - x2df;
    let u_nc = (-p.k_c2 * k.f_1a * k.f_1a * e2 + p.a_2 * x[1] - k.f_2c + dx2df_law) / p.b_m;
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
    let (dzr, dyd) = if run {
        rm.derivative(p.a_m, inp.r)
    } else {
        (0.0, 0.0)
    };
    let dx2df = if run { dx2df_law } else { 0.0 };
    let dx2_hat = -p.a_2 * x[1] + p.b_m * u + k.f_2c;
    let deriv = [dx1_hat, dx2_hat, dtheta[0], dtheta[1], dx2df, dzr, dyd];
    let sig = Signals {
        x1: inp.x1,
        x1_hat: x[0],
        x2_hat: x[1],
        theta_hat: [x[2], x[3]],
        x1_bar,
        g_1,
        y_d: rm.y_d,
        yd_dot,
        e1,
        x2d,
        x2df,
        dx2df: dx2df_law,
        e2,
        u_nc,
        u,
        f1a_clamped,
        saturated,
    };
    (deriv, sig)
}

/// Puts the reference model at rest at `x̂1` and sets `x_2df = x_2d` at that instant; the
/// observer is kept.
pub fn start_bumpless(p: &Params, x: &mut [f64; N], inp: &Inputs, _u: f64) {
    x[5] = x[0];
    x[6] = x[0];
    let (_, _, g_1, _, _) = observer(p, x, inp.x1, &inp.known);
    x[4] = virtual_control(p, &inp.known, g_1, 0.0, 0.0).0;
}

/// The design as a [`Law`].
#[derive(Clone, Copy, Debug)]
pub struct Dsc;

impl Law<N> for Dsc {
    type Params = Params;
    type Signals = Signals;
    const STATE_NAMES: [&'static str; N] = [
        "x1_hat",
        "x2_hat",
        "theta_hat[0]",
        "theta_hat[1]",
        "x2df",
        "z_r",
        "y_d",
    ];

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
    /// The largest of `1/τ_2`, `a_2`, `a_m`, `γ σ` and the slope of the x̂1 equation in x̂1,
    /// `k_o + f_1a²/(4a_2) + φᵀθ̂/κ` (the tanh's slope is at most `1/κ`).
    fn rate_bound(p: &Params, x: &[f64; N], inp: &Inputs) -> f64 {
        let f = inp.known.f_1a;
        let th = libm::fabs(f) * x[2] + x[3];
        let th = if th > 0.0 { th } else { 0.0 };
        let gs = if p.gamma_a > p.gamma_b {
            p.gamma_a
        } else {
            p.gamma_b
        } * p.sigma;
        let mut m = 1.0 / p.tau_2;
        for v in [
            p.a_2,
            p.a_m,
            gs,
            p.k_o + f * f / (4.0 * p.a_2) + th / p.kappa,
        ] {
            if v > m {
                m = v;
            }
        }
        m
    }
    fn output_estimate(x: &[f64; N]) -> f64 {
        x[0]
    }
}

/// The sampled design.
pub type Controller = Sampled<Dsc, N>;
