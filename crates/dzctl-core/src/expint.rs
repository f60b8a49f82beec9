//! Exponential integrator coefficients for the sampled-data step.
//!
//! For a state with linear part `−λ y` and remainder `N(y, t)`, the second-order exponential
//! Runge–Kutta scheme (ETDRK2, Cox & Matthews 2002) over a step `h` is
//!
//! ```text
//! a       = e^{−λh} y_n + h φ1(−λh) N(y_n, t_n)
//! y_{n+1} = a + h φ2(−λh) (N(a, t_n + h) − N(y_n, t_n))
//! ```
//!
//! with `φ1(z) = (e^z − 1)/z`, `φ2(z) = (e^z − 1 − z)/z²`. For `λ ≥ 0` the linear part is
//! integrated exactly, so a fast pole (τ_T1 = 0.001 min) never limits the step; the scheme is exact
//! when `N` is affine in time along the step.

/// `e^{−λh}`, `h φ1(−λh)` and `h φ2(−λh)` for one rate λ ≥ 0 and step h > 0.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EtdCoeffs {
    /// e^{−λh}.
    pub decay: f64,
    /// h φ1(−λh).
    pub h_phi1: f64,
    /// h φ2(−λh).
    pub h_phi2: f64,
}

impl EtdCoeffs {
    /// Coefficients for rate `lambda ≥ 0` and step `h > 0`.
    #[must_use]
    pub fn new(lambda: f64, h: f64) -> Self {
        let z = -lambda * h;
        let (phi1, phi2) = if libm::fabs(z) < 1e-2 {
            // Taylor series; truncation error below 1e-12 relative for |z| < 1e-2.
            (
                1.0 + z * (0.5 + z * (1.0 / 6.0 + z * (1.0 / 24.0 + z / 120.0))),
                0.5 + z * (1.0 / 6.0 + z * (1.0 / 24.0 + z * (1.0 / 120.0 + z / 720.0))),
            )
        } else {
            let em1 = libm::expm1(z);
            (em1 / z, (em1 - z) / (z * z))
        };
        Self {
            decay: libm::exp(z),
            h_phi1: h * phi1,
            h_phi2: h * phi2,
        }
    }
}
