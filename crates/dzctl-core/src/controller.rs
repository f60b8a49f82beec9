//! The dynamic-surface controller of Theorem 2: eqs. (58)–(85).
//!
//! Two places where the paper contradicts itself are decided here from the derivation:
//! - **Tracking error.** The statement of Theorem 2 prints `e1 = x1 − y_d`; the proof (eq. 58),
//!   Remark 5 and every figure caption use `e1 = x̂1 − y_d`, and only that definition makes
//!   `de1/dt = dx̂1/dt − ẏ_d` (eq. 59), on which eqs. (63)–(80) rest. We use `e1 = x̂1 − y_d`.
//! - **dx_2df/dt.** The statement prints `sat_e1 dT_1f/dt − T_1f (dsat_e1/de1)(…)`, which is not
//!   the derivative of `x_2df = −sat_e1 T_1f` (eq. 75). We use eq. (80),
//!   `dx_2df/dt = −(sat_e1 dT_1f/dt + T_1f (dsat_e1/de1)(dx̂1/dt − ẏ_d))`, checked against a
//!   finite difference of `x_2df` in the tests.

use crate::deadzone::{dsat_e1, sat_e1};
use crate::known::KnownTerms;
use crate::observer::{ObserverSignals, ObserverState};
use crate::params::Params;

/// The controller's signals at one instant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ControllerSignals {
    /// e1 = x̂1 − y_d, eq. (58).
    pub e1: f64,
    /// sat_e1(e1), eq. (69).
    pub sat_e1: f64,
    /// dsat_e1/de1, eq. (70).
    pub dsat_e1: f64,
    /// The value of `−f_1a` used as divisor in T_1 (the supplied one, or the floor).
    pub neg_f1a: f64,
    /// True when the supplied `−f_1a` was below [`Params::f1a_floor`] and the floor was used.
    pub f1a_clamped: bool,
    /// T_1, eq. (67).
    pub t1: f64,
    /// dT_1f/dt = (T_1 − T_1f)/τ_T1, eq. (76).
    pub dt1f: f64,
    /// x_2df = −sat_e1 T_1f, eq. (75).
    pub x2df: f64,
    /// dx_2df/dt, eq. (80).
    pub dx2df: f64,
    /// e2 = x̂2 − x_2df, eq. (74).
    pub e2: f64,
    /// The unsaturated control u_nc, eq. (85).
    pub u_nc: f64,
}

/// T_1 of eq. (67):
/// `T_1 = |f_1b + k_c1 e1 − ẏ_d − k_o f_v1 − f_1a² f_v1/(4a_2) − sat_x1 |f_1a| θ̂1 − sat_x1 θ̂2| / (−f_1a) + k_f`.
///
/// The terms `−k_o f_v1 − f_1a² f_v1/(4a_2) − sat_x1 φᵀθ̂` are the observer's `g_1` (eq. 48), so
/// the numerator is `|f_1b + g_1 + k_c1 e1 − ẏ_d|`. Returns `(T_1, −f_1a used, clamped)`.
#[inline]
#[must_use]
pub fn t1(p: &Params, k: &KnownTerms, g_1: f64, e1: f64, yd_dot: f64) -> (f64, f64, bool) {
    let (neg_f1a, clamped) = neg_f1a(p, k);
    let num = libm::fabs(k.f_1b + p.k_c1 * e1 - yd_dot + g_1);
    (num / neg_f1a + p.k_f, neg_f1a, clamped)
}

/// `−f_1a`, or [`Params::f1a_floor`] where it falls below the floor (or is not a number).
#[inline]
#[must_use]
pub fn neg_f1a(p: &Params, k: &KnownTerms) -> (f64, bool) {
    let v = -k.f_1a;
    if v >= p.f1a_floor {
        (v, false)
    } else {
        (p.f1a_floor, true)
    }
}

/// Evaluates eqs. (58), (67), (69), (70), (74)–(76), (80) and (85).
///
/// `obs`/`os` are the observer's state and signals at the same instant, `y_d`, `yd_dot` the
/// reference model's output and its derivative, `t1f` the filter state.
#[inline]
#[must_use]
pub fn signals(
    p: &Params,
    k: &KnownTerms,
    obs: &ObserverState,
    os: &ObserverSignals,
    y_d: f64,
    yd_dot: f64,
    t1f: f64,
) -> ControllerSignals {
    // eq. (58)
    let e1 = obs.x1_hat - y_d;
    let s = sat_e1(e1, p.eps);
    let ds = dsat_e1(e1, p.eps);
    // eq. (67)
    let (t1, neg_f1a, f1a_clamped) = t1(p, k, os.g_1, e1, yd_dot);
    // eq. (76)
    let inv_tau = 1.0 / p.tau_t1;
    let dt1f = (t1 - t1f) * inv_tau;
    // eq. (75)
    let x2df = -s * t1f;
    // eq. (80), with de1/dt = dx̂1/dt − ẏ_d (eq. 59)
    let dx2df = -(s * dt1f + t1f * ds * (os.dx1_hat - yd_dot));
    // eq. (74)
    let e2 = obs.x2_hat - x2df;
    // eq. (85)
    let inv_bm = 1.0 / p.b_m;
    let u_nc = (-p.k_c2 * k.f_1a * k.f_1a * e2 + p.a_2 * obs.x2_hat - k.f_2c + dx2df) * inv_bm;
    ControllerSignals {
        e1,
        sat_e1: s,
        dsat_e1: ds,
        neg_f1a,
        f1a_clamped,
        t1,
        dt1f,
        x2df,
        dx2df,
        e2,
        u_nc,
    }
}
