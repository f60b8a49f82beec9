//! The state observer of Theorem 1: eqs. (7a), (7b), (46), (48), (54).

use crate::deadzone::{f_v1, sat_x1};
use crate::known::KnownTerms;
use crate::params::Params;

/// Observer states: the estimates x̂1, x̂2 and the updated parameters θ̂ (eq. 7).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ObserverState {
    /// x̂1, the estimate of the measured state x1.
    pub x1_hat: f64,
    /// x̂2, the estimate of the unmeasured state x2.
    pub x2_hat: f64,
    /// θ̂ = [θ̂1, θ̂2], estimates of the bounds `[μ̄_δa, μ̄_δb]` (eq. 41).
    pub theta_hat: [f64; 2],
}

/// The observer's intermediate signals at one instant, and the derivatives that do not depend
/// on the input u.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ObserverSignals {
    /// x̄1 = x̂1 − x1.
    pub x1_bar: f64,
    /// f_v1(x̄1), eq. (28).
    pub f_v1: f64,
    /// sat_x1(x̄1), eq. (46).
    pub sat_x1: f64,
    /// φ = [|f_1a|, 1], eq. (41).
    pub phi: [f64; 2],
    /// g_1 = −k_o f_v1 − f_1a² f_v1/(4 a_2) − sat_x1 φᵀθ̂, eq. (48).
    pub g_1: f64,
    /// dx̂1/dt = −f_1a x̂2 + f_1b + g_1, eq. (7a).
    pub dx1_hat: f64,
    /// dθ̂/dt = Γ |f_v1| φ, eq. (54).
    pub dtheta_hat: [f64; 2],
}

impl ObserverState {
    /// Evaluates eqs. (28), (41), (46), (48), (7a) and (54) for the measurement `x1`.
    #[inline]
    #[must_use]
    pub fn signals(&self, p: &Params, x1: f64, k: &KnownTerms) -> ObserverSignals {
        let x1_bar = self.x1_hat - x1;
        let f_v1 = f_v1(x1_bar, p.eps);
        let sat_x1 = sat_x1(x1_bar, p.eps);
        let phi = [libm::fabs(k.f_1a), 1.0];
        let phi_theta = phi[0] * self.theta_hat[0] + phi[1] * self.theta_hat[1];
        // eq. (48)
        let g_1 = -p.k_o * f_v1 - k.f_1a * k.f_1a * f_v1 / (4.0 * p.a_2) - sat_x1 * phi_theta;
        // eq. (7a)
        let dx1_hat = -k.f_1a * self.x2_hat + k.f_1b + g_1;
        // eq. (54), Γ = diag(γ_a, γ_b)
        let abs_fv1 = libm::fabs(f_v1);
        let dtheta_hat = [p.gamma_a * abs_fv1 * phi[0], p.gamma_b * abs_fv1 * phi[1]];
        ObserverSignals {
            x1_bar,
            f_v1,
            sat_x1,
            phi,
            g_1,
            dx1_hat,
            dtheta_hat,
        }
    }

    /// dx̂2/dt = −a_2 x̂2 + b_m u + f_2c, eq. (7b), for the *applied* (saturated) input u.
    #[inline]
    #[must_use]
    pub fn dx2_hat(&self, p: &Params, u: f64, k: &KnownTerms) -> f64 {
        -p.a_2 * self.x2_hat + p.b_m * u + k.f_2c
    }

    /// An upper bound on the rate `−∂(dx̂1/dt)/∂x̂1` of the x̂1 equation: the slopes of
    /// `k_o f_v1 + f_1a² f_v1/(4a_2)` (outside the band) and of `sat_x1 φᵀθ̂` (inside it, `1/ε`).
    /// The sampled-data step uses it as the linear part of an exponential integrator.
    #[inline]
    #[must_use]
    pub fn x1_rate_bound(&self, p: &Params, k: &KnownTerms) -> f64 {
        let outer = p.k_o + k.f_1a * k.f_1a / (4.0 * p.a_2);
        let inner = (libm::fabs(k.f_1a) * self.theta_hat[0] + self.theta_hat[1]) / p.eps;
        let inner = if inner > 0.0 { inner } else { 0.0 };
        if outer > inner {
            outer
        } else {
            inner
        }
    }
}
