//! Dead-zone functions, saturations and their derivatives (Sections 2–4).
//!
//! Every function here is pure, total on finite inputs and allocation-free. The width `eps` (ε in
//! the paper) is assumed positive and finite; [`crate::Params::validate`] guarantees that for
//! every width the controller uses.

/// The dead-zone map shared by eqs. (28), (61) and (82):
/// `x − ε` above the band, `0` inside `[−ε, ε]`, `x + ε` below.
///
/// The three equations differ only in whether the band edges are written as open or closed
/// intervals; at `|x| = ε` every branch gives `0`, so the function is the same continuous map.
#[inline]
#[must_use]
pub fn dead_zone(x: f64, eps: f64) -> f64 {
    if x > eps {
        x - eps
    } else if x < -eps {
        x + eps
    } else {
        0.0
    }
}

/// Gradient of the observer's dead-zone form, eq. (28): `f_v1(x̄1)` with `x̄1 = x̂1 − x1`.
#[inline]
#[must_use]
pub fn f_v1(x1_bar: f64, eps: f64) -> f64 {
    dead_zone(x1_bar, eps)
}

/// Dead zone of the tracking error, eq. (61): `f_e1(e1)`.
#[inline]
#[must_use]
pub fn f_e1(e1: f64, eps: f64) -> f64 {
    dead_zone(e1, eps)
}

/// Dead zone of the second backstepping state, eq. (82): `f_e2(e2)`.
#[inline]
#[must_use]
pub fn f_e2(e2: f64, eps: f64) -> f64 {
    dead_zone(e2, eps)
}

/// The error term of eq. (88)/(89): `d_e2 = f_e2 − e2`, with `|d_e2| ≤ ε`.
#[inline]
#[must_use]
pub fn d_e2(e2: f64, eps: f64) -> f64 {
    f_e2(e2, eps) - e2
}

/// Linear saturation of the observer error, eq. (46): `sat_x1(x̄1)`, `x̄1/ε` inside the band and
/// `±1` outside. It satisfies `|f_v1| = f_v1 · sat_x1` (eq. 45).
#[inline]
#[must_use]
pub fn sat_x1(x1_bar: f64, eps: f64) -> f64 {
    if x1_bar >= eps {
        1.0
    } else if x1_bar <= -eps {
        -1.0
    } else {
        x1_bar / eps
    }
}

/// Smooth (C¹) saturation of the tracking error, eq. (69):
/// `sat_e1 = (e1/ε)(2 − |e1|/ε)` for `e1 ∈ (−ε, ε)`, `sgn(e1)` otherwise.
/// It satisfies `|f_e1| = f_e1 · sat_e1` (eq. 68).
#[inline]
#[must_use]
pub fn sat_e1(e1: f64, eps: f64) -> f64 {
    if e1 >= eps {
        1.0
    } else if e1 <= -eps {
        -1.0
    } else {
        let s = e1 / eps;
        s * (2.0 - libm::fabs(s))
    }
}

/// Derivative of [`sat_e1`] with respect to `e1`, eq. (70):
/// `(2/ε)(1 − |e1|/ε)` inside `(−ε, ε)`, `0` otherwise. Continuous, so `sat_e1` is C¹.
#[inline]
#[must_use]
pub fn dsat_e1(e1: f64, eps: f64) -> f64 {
    if e1 >= eps || e1 <= -eps {
        0.0
    } else {
        (2.0 / eps) * (1.0 - libm::fabs(e1) / eps)
    }
}

/// Input saturation, eq. (2): `u = u_max` above, `u_min` below, `u_nc` in between.
///
/// A NaN `u_nc` has no meaningful saturated value; callers guard against it before this point
/// (see [`crate::Controller::step`]). Here a NaN maps to `u_min` so the result is always within
/// `[u_min, u_max]`.
#[inline]
#[must_use]
pub fn saturate_input(u_nc: f64, u_min: f64, u_max: f64) -> f64 {
    if u_nc > u_max {
        u_max
    } else if u_nc >= u_min {
        u_nc
    } else {
        // below u_min, or NaN
        u_min
    }
}
