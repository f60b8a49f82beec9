//! Shared test helpers: Table 1 parameters, the batch reactor of eq. (98) with constant volume,
//! a classical RK4 step, and the closed loop (plant + observer + controller) as one ODE.
//!
//! Each integration-test crate uses only part of this module.
#![allow(dead_code)]

use dzctl_core::{Drive, InitialState, Inputs, KnownTerms, LoopState, Params, Signals, N_STATES};

/// Table 1, case 2 (ε = 0.003, k_o = 0.2, γ = 1, k_c1 = 0.00005, k_c2 = 0.4, τ_T1 = 0.001,
/// k_f = 0.0031), with a_2 = 1/τ_v = 10, a_m = 2, b_m = b = 10 and u ∈ [0, 0.2] (Section 5).
pub fn case2() -> Params {
    Params {
        eps: 0.003,
        k_o: 0.2,
        a_2: 10.0,
        gamma_a: 1.0,
        gamma_b: 1.0,
        k_c1: 0.00005,
        k_c2: 0.4,
        tau_t1: 0.001,
        k_f: 0.0031,
        a_m: 2.0,
        b_m: 10.0,
        u_min: 0.0,
        u_max: 0.2,
        f1a_floor: 1e-6,
    }
}

/// Every observer/controller state zero.
pub fn zero_init() -> InitialState {
    InitialState {
        x1_hat: 0.0,
        x2_hat: 0.0,
        theta_hat: [0.0; 2],
        t1f: 0.0,
        z1: 0.0,
        y_d: 0.0,
    }
}

/// The batch reactor of eq. (98) with constant volume v (Section 5):
/// `dC_b/dt = (C_bi − C_b) Q_bf / v`, `dQ_bf/dt = (Q_b − Q_bf)/τ_v`,
/// `C_bi = c_mean (1 + amp sin(2π t))`. `x1 = C_b`, `x2 = Q_bf`, `u = Q_b`.
#[derive(Clone, Copy, Debug)]
pub struct Reactor {
    /// τ_v (min).
    pub tau_v: f64,
    /// v (L).
    pub v: f64,
    /// Mean influent base concentration (mol/L).
    pub c_mean: f64,
    /// Relative amplitude of the C_bi oscillation (A_cbi).
    pub amp: f64,
}

impl Reactor {
    /// τ_v = 0.1, v = 2, C̄_bi = 3, with relative amplitude `amp`.
    pub fn new(amp: f64) -> Self {
        Self {
            tau_v: 0.1,
            v: 2.0,
            c_mean: 3.0,
            amp,
        }
    }

    /// C_bi(t).
    pub fn cbi(&self, t: f64) -> f64 {
        self.c_mean * (1.0 + self.amp * (2.0 * std::f64::consts::PI * t).sin())
    }

    /// Plant derivative.
    pub fn deriv(&self, t: f64, x: &[f64; 2], u: f64) -> [f64; 2] {
        [
            (self.cbi(t) - x[0]) * x[1] / self.v,
            (u - x[1]) / self.tau_v,
        ]
    }

    /// Known terms built from the mean C_bi (eq. 100 with C_im = C̄_bi, v_m = v):
    /// `f_1a = −(C̄_bi − x1)/v`, `f_1b = f_2c = 0`.
    pub fn known(&self, x1: f64) -> KnownTerms {
        KnownTerms {
            f_1a: -(self.c_mean - x1) / self.v,
            f_1b: 0.0,
            f_2c: 0.0,
        }
    }

    /// Advances the plant over `dt` with the input held, using `n` RK4 sub-steps.
    pub fn advance_held(&self, t: f64, x: &mut [f64; 2], u: f64, dt: f64, n: usize) {
        let h = dt / n as f64;
        for i in 0..n {
            let ti = t + i as f64 * h;
            *x = rk4(|tt, y: &[f64; 2]| self.deriv(tt, y, u), ti, x, h);
        }
    }
}

/// One classical RK4 step of `dy/dt = f(t, y)`.
pub fn rk4<const N: usize>(
    f: impl Fn(f64, &[f64; N]) -> [f64; N],
    t: f64,
    y: &[f64; N],
    h: f64,
) -> [f64; N] {
    let add = |a: &[f64; N], b: &[f64; N], s: f64| {
        let mut o = [0.0; N];
        for i in 0..N {
            o[i] = a[i] + s * b[i];
        }
        o
    };
    let k1 = f(t, y);
    let k2 = f(t + 0.5 * h, &add(y, &k1, 0.5 * h));
    let k3 = f(t + 0.5 * h, &add(y, &k2, 0.5 * h));
    let k4 = f(t + h, &add(y, &k3, h));
    let mut o = [0.0; N];
    for i in 0..N {
        o[i] = y[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    }
    o
}

/// Number of states of the closed loop: plant (x1, x2) then the controller's `N_STATES`.
pub const N_CL: usize = 2 + N_STATES;

/// Packs plant and controller states.
pub fn pack(x: &[f64; 2], s: &LoopState) -> [f64; N_CL] {
    let a = s.to_array();
    let mut y = [0.0; N_CL];
    y[0] = x[0];
    y[1] = x[1];
    y[2..].copy_from_slice(&a);
    y
}

/// Inverse of [`pack`].
pub fn unpack(y: &[f64; N_CL]) -> ([f64; 2], LoopState) {
    let mut a = [0.0; N_STATES];
    a.copy_from_slice(&y[2..]);
    ([y[0], y[1]], LoopState::from_array(&a))
}

/// The continuous-time closed loop (the controller's continuous face with the plant) as one
/// ODE: returns the derivative and the controller's signals at (t, y).
pub fn closed_loop(
    p: &Params,
    plant: &Reactor,
    t: f64,
    y: &[f64; N_CL],
    r: f64,
    drive: Drive,
) -> ([f64; N_CL], Signals) {
    let (x, s) = unpack(y);
    let inp = Inputs {
        x1: x[0],
        r,
        known: plant.known(x[0]),
    };
    let (d, sig) = s.evaluate(p, &inp, drive);
    let dx = plant.deriv(t, &x, sig.u);
    (pack(&dx, &d), sig)
}

/// Estimated order of convergence from errors at h, h/2, h/4, …: `log2(e_i / e_{i+1})`.
pub fn orders(errs: &[f64]) -> Vec<f64> {
    errs.windows(2).map(|w| (w[0] / w[1]).log2()).collect()
}
