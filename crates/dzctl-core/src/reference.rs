//! The reference model `y_d = (a_m/(p+a_m))² r` (Theorem 2) as two first-order filters.

/// States of the two cascaded filters: `dz1/dt = a_m (r − z1)`, `dy_d/dt = a_m (z1 − y_d)`.
/// With this realisation `ẏ_d = a_m (z1 − y_d)` is exact, no differentiation of `r` is needed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ReferenceModel {
    /// Output of the first filter, `a_m/(p+a_m) r`.
    pub z1: f64,
    /// Output of the second filter, the desired output y_d.
    pub y_d: f64,
}

impl ReferenceModel {
    /// A model at rest at `y`: `z1 = y_d = y`, so `ẏ_d = 0`.
    #[must_use]
    pub fn at_rest(y: f64) -> Self {
        Self { z1: y, y_d: y }
    }

    /// ẏ_d = a_m (z1 − y_d).
    #[inline]
    #[must_use]
    pub fn yd_dot(&self, a_m: f64) -> f64 {
        a_m * (self.z1 - self.y_d)
    }

    /// Time derivative `(dz1/dt, dy_d/dt)` for command `r`.
    #[inline]
    #[must_use]
    pub fn derivative(&self, a_m: f64, r: f64) -> (f64, f64) {
        (a_m * (r - self.z1), self.yd_dot(a_m))
    }

    /// Exact discretisation over `dt` for a command held constant at `r` (zero-order hold).
    ///
    /// With `w = z1 − r`, `v = y_d − r`: `w(t) = w0 e^{−a t}`,
    /// `v(t) = (v0 + a t w0) e^{−a t}` (the double pole of `(a/(p+a))²`).
    pub fn advance_exact(&mut self, a_m: f64, r: f64, dt: f64) {
        self.advance_exact_with(a_m, r, dt, libm::exp(-a_m * dt));
    }

    /// [`ReferenceModel::advance_exact`] with `decay = e^{−a_m dt}` given (cached by the caller).
    #[inline]
    pub fn advance_exact_with(&mut self, a_m: f64, r: f64, dt: f64, decay: f64) {
        let w0 = self.z1 - r;
        let v0 = self.y_d - r;
        let e = decay;
        self.z1 = r + w0 * e;
        self.y_d = r + (v0 + a_m * dt * w0) * e;
    }
}
