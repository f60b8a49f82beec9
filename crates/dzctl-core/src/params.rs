//! Observer and controller parameters, initial states, and their validation.

use core::fmt;

/// Every constant of the observer (Theorem 1) and the controller (Theorem 2).
///
/// Construct it with the field names of the paper and call [`Params::validate`] (the
/// [`crate::Controller`] constructor does so); values that could never give a defined control law
/// are rejected with a [`ParamError`] naming the field. Whether the theorems' *sufficient
/// conditions* hold is a separate question answered by [`crate::condition_report`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Params {
    /// ε: width of the dead zones of x̄1 (eq. 28), e1 (eq. 61) and e2 (eq. 82). Must be > 0.
    pub eps: f64,
    /// k_o: observer gain on f_v1 in g_1 (eq. 48). Must be > 0.
    pub k_o: f64,
    /// a_2: observer pole of x̂2 (eqs. 7b, 8b). Must be > 0.
    pub a_2: f64,
    /// γ_a: first diagonal entry of Γ in the update law (eq. 54). Must be > 0.
    pub gamma_a: f64,
    /// γ_b: second diagonal entry of Γ in the update law (eq. 54). Must be > 0.
    pub gamma_b: f64,
    /// k_c1: gain on e1 in T_1 (eq. 67). Must be > 0.
    pub k_c1: f64,
    /// k_c2: gain on e2 in the control law (eq. 85). Must be > 0.
    pub k_c2: f64,
    /// τ_T1: time constant of the T_1 filter (eq. 76). Must be > 0.
    pub tau_t1: f64,
    /// k_f: robustness term added to T_1 (eq. 67). Must be > 0.
    pub k_f: f64,
    /// a_m: pole of the reference model `y_d = (a_m/(p+a_m))² r`. Must be > 0.
    pub a_m: f64,
    /// b_m: known value of the control gain b (eq. 7b, 85). Must be finite and non-zero.
    pub b_m: f64,
    /// u_min: lower input limit (eq. 2).
    pub u_min: f64,
    /// u_max: upper input limit (eq. 2). Must exceed `u_min`.
    pub u_max: f64,
    /// Smallest value of `−f_1a` the law divides by in T_1 (eq. 67). The design needs `−f_1a`
    /// positive and away from zero; where the supplied `−f_1a` is below this floor, the floor is
    /// used instead and the output is flagged. Must be > 0.
    pub f1a_floor: f64,
}

/// Initial values of every observer and controller state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct InitialState {
    /// x̂1(t0), eq. (7a).
    pub x1_hat: f64,
    /// x̂2(t0), eq. (7b).
    pub x2_hat: f64,
    /// θ̂(t0) = [θ̂1, θ̂2], eq. (54).
    pub theta_hat: [f64; 2],
    /// T_1f(t0), eq. (76). Must be ≥ 0 so that `sgn(x_2df) = −sgn(e1)` (Remark 5).
    pub t1f: f64,
    /// State of the first reference-model filter `a_m/(p+a_m) r`.
    pub z1: f64,
    /// y_d(t0): state of the second reference-model filter.
    pub y_d: f64,
}

/// Why a parameter or initial state was rejected.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub enum ParamErrorKind {
    /// The value is NaN or infinite.
    NotFinite,
    /// The value must be strictly positive.
    NotPositive,
    /// The value must be zero or positive.
    Negative,
    /// The value must be non-zero.
    Zero,
    /// The magnitude lies outside `[min, max]`, where the law's arithmetic is not guaranteed
    /// finite (see [`Params::validate`]).
    OutOfRange {
        /// Smallest magnitude accepted.
        min: f64,
        /// Largest magnitude accepted.
        max: f64,
    },
    /// The lower end of a range must be strictly below its upper end (carried).
    NotBelowUpperEnd {
        /// The upper end of the range.
        upper: f64,
    },
    /// The value must be at least `min`.
    BelowMinimum {
        /// The smallest value accepted.
        min: f64,
    },
    /// The value must be at most `max`.
    AboveMaximum {
        /// The largest value accepted.
        max: f64,
    },
    /// `u_min` must be strictly below `u_max` (the value of `u_max` is carried).
    NotBelowUpperLimit {
        /// The upper limit it was compared with.
        u_max: f64,
    },
    /// The value lies outside `[u_min, u_max]`.
    OutsideLimits {
        /// Lower input limit.
        u_min: f64,
        /// Upper input limit.
        u_max: f64,
    },
}

/// A rejected parameter: which field, its value, and why.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ParamError {
    /// Name of the field, as in [`Params`] or [`InitialState`].
    pub field: &'static str,
    /// The offending value.
    pub value: f64,
    /// What is wrong with it.
    pub kind: ParamErrorKind,
}

/// A number as a message shows it: the shortest text that reads back to the same `f64`, in
/// decimal for magnitudes in `[1e-4, 1e16)` and in exponent form outside (`1e-300`, not 301
/// digits).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Num(pub f64);

impl fmt::Display for Num {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let a = self.0.abs();
        if a == 0.0 || !a.is_finite() || (1e-4..1e16).contains(&a) {
            write!(f, "{}", self.0)
        } else {
            write!(f, "{:e}", self.0)
        }
    }
}

impl fmt::Display for ParamError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "invalid `{}` = {}: ", self.field, Num(self.value))?;
        match self.kind {
            ParamErrorKind::NotFinite => write!(f, "must be a finite number"),
            ParamErrorKind::NotPositive => write!(f, "must be > 0"),
            ParamErrorKind::Negative => write!(f, "must be >= 0"),
            ParamErrorKind::Zero => write!(f, "must be non-zero"),
            ParamErrorKind::OutOfRange { min, max } => {
                write!(f, "its magnitude must lie in [{min:e}, {max:e}]")
            }
            ParamErrorKind::NotBelowUpperEnd { upper } => {
                write!(f, "the lower end must be below the upper end {upper}")
            }
            ParamErrorKind::BelowMinimum { min } => write!(f, "must be >= {min}"),
            ParamErrorKind::AboveMaximum { max } => write!(f, "must be <= {max}"),
            ParamErrorKind::NotBelowUpperLimit { u_max } => {
                write!(f, "must be below u_max = {u_max}")
            }
            ParamErrorKind::OutsideLimits { u_min, u_max } => {
                write!(f, "must lie in [u_min, u_max] = [{u_min}, {u_max}]")
            }
        }
    }
}

impl core::error::Error for ParamError {}

fn finite(field: &'static str, value: f64) -> Result<f64, ParamError> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(ParamError {
            field,
            value,
            kind: ParamErrorKind::NotFinite,
        })
    }
}

/// Finite, `> 0`, and with magnitude in `[MIN_MAGNITUDE, MAX_MAGNITUDE]`.
pub(crate) fn positive(field: &'static str, value: f64) -> Result<(), ParamError> {
    if finite(field, value)? > 0.0 {
        magnitude(field, value)
    } else {
        Err(ParamError {
            field,
            value,
            kind: ParamErrorKind::NotPositive,
        })
    }
}

/// `|value| ∈ [MIN_MAGNITUDE, MAX_MAGNITUDE]` (see [`Params::validate`]).
fn magnitude(field: &'static str, value: f64) -> Result<(), ParamError> {
    let m = libm::fabs(value);
    if (Params::MIN_MAGNITUDE..=Params::MAX_MAGNITUDE).contains(&m) {
        Ok(())
    } else {
        Err(out_of_range(field, value))
    }
}

fn out_of_range(field: &'static str, value: f64) -> ParamError {
    ParamError {
        field,
        value,
        kind: ParamErrorKind::OutOfRange {
            min: Params::MIN_MAGNITUDE,
            max: Params::MAX_MAGNITUDE,
        },
    }
}

/// A finite limit with `|value| ≤ MAX_MAGNITUDE` (zero allowed).
fn limit(field: &'static str, value: f64) -> Result<(), ParamError> {
    if libm::fabs(finite(field, value)?) <= Params::MAX_MAGNITUDE {
        Ok(())
    } else {
        Err(out_of_range(field, value))
    }
}

impl Params {
    /// Smallest magnitude accepted for a gain, rate, width, time constant, `b_m` or `f1a_floor`
    /// (see [`Params::validate`] for why).
    pub const MIN_MAGNITUDE: f64 = 1e-30;
    /// Largest magnitude accepted for those fields and for `u_min`, `u_max`.
    pub const MAX_MAGNITUDE: f64 = 1e30;
    /// Magnitude of the states, measurement, command and known terms up to which every signal
    /// and derivative of the law is finite for every parameter set that validates (tested).
    pub const SIGNAL_BOUND: f64 = 1e40;

    /// Checks every field; the first offending one is returned.
    ///
    /// # The range of magnitudes
    /// Finite and positive is not enough: the law divides by ε (eqs. 46, 69, 70), by `4a_2`
    /// (eq. 48), by τ_T1 (eq. 76), by `b_m` (eq. 85) and by `−f_1a ≥ f1a_floor` (eq. 67), and
    /// multiplies gains into signals (`k_o f_v1`, `k_c2 f_1a² e2`). A subnormal ε or τ_T1 makes
    /// `1/ε` infinite and the controller faults on every sample; `k_c2 = 1e308` makes `u_nc`
    /// infinite for any non-zero `e2`. The longest product of constants in one term of `u_nc` has
    /// four factors, e.g. `(1/b_m)(1/τ_T1)(1/f1a_floor)(1/a_2)` in `sat_e1·dT_1f/dt` through
    /// `T_1 ∋ f_1a² f_v1/(4a_2 f1a_floor)`, and at most the fourth power of a signal. With every
    /// such constant's magnitude in `[MIN_MAGNITUDE, MAX_MAGNITUDE] = [1e-30, 1e30]` (and
    /// `|u_min|, |u_max| ≤ 1e30`) such a term is at most `1e120 · S⁴`, finite for signals up to
    /// `S = SIGNAL_BOUND = 1e40`; a property test draws parameter sets over the whole range and
    /// checks that every signal and derivative is finite. The range is far wider than any unit
    /// system needs (Table 1 spans 5e-5 … 10) and keeps `10·τ_T1` (the default
    /// [`crate::Options::max_substep`]) finite.
    ///
    /// # Errors
    /// A [`ParamError`] naming the field when a value is non-finite, a gain, rate, width or time
    /// constant is not positive, `b_m = 0`, a magnitude is outside the range above
    /// ([`ParamErrorKind::OutOfRange`]), or `u_min ≥ u_max`.
    pub fn validate(&self) -> Result<(), ParamError> {
        positive("eps", self.eps)?;
        positive("k_o", self.k_o)?;
        positive("a_2", self.a_2)?;
        positive("gamma_a", self.gamma_a)?;
        positive("gamma_b", self.gamma_b)?;
        positive("k_c1", self.k_c1)?;
        positive("k_c2", self.k_c2)?;
        positive("tau_t1", self.tau_t1)?;
        positive("k_f", self.k_f)?;
        positive("a_m", self.a_m)?;
        if finite("b_m", self.b_m)? == 0.0 {
            return Err(ParamError {
                field: "b_m",
                value: self.b_m,
                kind: ParamErrorKind::Zero,
            });
        }
        magnitude("b_m", self.b_m)?;
        limit("u_min", self.u_min)?;
        limit("u_max", self.u_max)?;
        if self.u_min >= self.u_max {
            return Err(ParamError {
                field: "u_min",
                value: self.u_min,
                kind: ParamErrorKind::NotBelowUpperLimit { u_max: self.u_max },
            });
        }
        positive("f1a_floor", self.f1a_floor)?;
        Ok(())
    }

    /// Checks that a value is a usable input within `[u_min, u_max]` (used for manual outputs
    /// and the fault fallback).
    ///
    /// # Errors
    /// [`ParamErrorKind::NotFinite`] or [`ParamErrorKind::OutsideLimits`] under `field`.
    pub fn check_input(&self, field: &'static str, u: f64) -> Result<f64, ParamError> {
        finite(field, u)?;
        if u < self.u_min || u > self.u_max {
            return Err(ParamError {
                field,
                value: u,
                kind: ParamErrorKind::OutsideLimits {
                    u_min: self.u_min,
                    u_max: self.u_max,
                },
            });
        }
        Ok(u)
    }
}

impl InitialState {
    /// Checks that every initial state is finite and `t1f ≥ 0`.
    ///
    /// # Errors
    /// A [`ParamError`] naming the field (`x1_hat`, `x2_hat`, `theta_hat[0]`, `theta_hat[1]`,
    /// `t1f`, `z1`, `y_d`).
    pub fn validate(&self) -> Result<(), ParamError> {
        finite("x1_hat", self.x1_hat)?;
        finite("x2_hat", self.x2_hat)?;
        finite("theta_hat[0]", self.theta_hat[0])?;
        finite("theta_hat[1]", self.theta_hat[1])?;
        if finite("t1f", self.t1f)? < 0.0 {
            return Err(ParamError {
                field: "t1f",
                value: self.t1f,
                kind: ParamErrorKind::Negative,
            });
        }
        finite("z1", self.z1)?;
        finite("y_d", self.y_d)?;
        Ok(())
    }
}
