//! The known model terms of Model (4) that the observer and controller may use.

/// Known terms of the arranged model (4): `dx1/dt = −f_1a x2 + f_1b + δ1`,
/// `dx2/dt = f_2c + b u + δ_2b`. They may depend on time and on the measured `x1` (as `f_1a` does
/// for the reactor, eq. 100); the plant description supplies them at each instant.
/// The known control gain `b_m` is a constant and lives in [`crate::Params`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KnownTerms {
    /// f_1a: known value of f_1ao (Assumption 3). The design needs `−f_1a > 0`.
    pub f_1a: f64,
    /// f_1b: known drift of x1.
    pub f_1b: f64,
    /// f_2c: known drift of x2.
    pub f_2c: f64,
}

impl KnownTerms {
    /// True when all three terms are finite.
    #[must_use]
    pub fn is_finite(&self) -> bool {
        self.f_1a.is_finite() && self.f_1b.is_finite() && self.f_2c.is_finite()
    }

    /// Linear interpolation between two sets of terms (`w = 0` gives `self`).
    #[must_use]
    pub fn lerp(&self, other: &Self, w: f64) -> Self {
        Self {
            f_1a: self.f_1a + w * (other.f_1a - self.f_1a),
            f_1b: self.f_1b + w * (other.f_1b - self.f_1b),
            f_2c: self.f_2c + w * (other.f_2c - self.f_2c),
        }
    }
}
