//! Guards shared by the baseline controllers of [`crate::baseline`]: parameter checks that name
//! the field, the finite-sample check, the hold-then-fallback policy on faulty samples, the gap
//! of faulty samples to integrate over, and the input clamp.
//!
//! The policy is the one of the paper controller's sampled face ([`crate::Controller`]): a
//! non-finite measurement, command, known term or sample time is a [`Fault`]; the output holds
//! the last applied input for [`GuardOptions::fault_hold_samples`] consecutive faulty samples,
//! then switches to [`GuardOptions::fault_fallback_u`]; the output is always finite and within
//! `[u_min, u_max]`.

use crate::deadzone::saturate_input;
use crate::known::KnownTerms;
use crate::law::FilterPolicy;
use crate::params::{ParamError, ParamErrorKind};
use crate::sampled::Fault;

/// Options of a baseline's sampled face.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GuardOptions {
    /// What the controller's own filters (reference model, integrator, DSC filter) do in manual
    /// mode; with [`FilterPolicy::Hold`] (the default) each baseline restarts them bumplessly at
    /// every manual sample and at the first automatic one.
    pub manual_filters: FilterPolicy,
    /// Consecutive faulty samples during which the last applied `u` is held.
    pub fault_hold_samples: u32,
    /// Input applied after `fault_hold_samples` consecutive faults; `None` means `u_min`.
    pub fault_fallback_u: Option<f64>,
    /// Most integration sub-steps in one sample, at least 1. Each baseline gives an upper bound
    /// λ of its fastest rate; a sample `dt` is split into `ceil(λ dt)` sub-steps (so that
    /// `λ h ≤ 1`, inside the stability interval `λ h ≤ 2` of Heun's method), at most this many.
    pub max_substeps: u32,
}

impl Default for GuardOptions {
    fn default() -> Self {
        Self {
            manual_filters: FilterPolicy::Hold,
            fault_hold_samples: 10,
            fault_fallback_u: None,
            max_substeps: 64,
        }
    }
}

/// `Ok(value)` when finite, else [`ParamErrorKind::NotFinite`] under `field`.
///
/// # Errors
/// A non-finite value.
pub fn finite(field: &'static str, value: f64) -> Result<f64, ParamError> {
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

/// A finite value `> 0`.
///
/// # Errors
/// [`ParamErrorKind::NotFinite`] or [`ParamErrorKind::NotPositive`] under `field`.
pub fn positive(field: &'static str, value: f64) -> Result<f64, ParamError> {
    if finite(field, value)? > 0.0 {
        Ok(value)
    } else {
        Err(ParamError {
            field,
            value,
            kind: ParamErrorKind::NotPositive,
        })
    }
}

/// A finite value `≥ 0`.
///
/// # Errors
/// [`ParamErrorKind::NotFinite`] or [`ParamErrorKind::Negative`] under `field`.
pub fn non_negative(field: &'static str, value: f64) -> Result<f64, ParamError> {
    if finite(field, value)? >= 0.0 {
        Ok(value)
    } else {
        Err(ParamError {
            field,
            value,
            kind: ParamErrorKind::Negative,
        })
    }
}

/// A finite, non-zero value.
///
/// # Errors
/// [`ParamErrorKind::NotFinite`] or [`ParamErrorKind::Zero`] under `field`.
pub fn non_zero(field: &'static str, value: f64) -> Result<f64, ParamError> {
    if finite(field, value)? != 0.0 {
        Ok(value)
    } else {
        Err(ParamError {
            field,
            value,
            kind: ParamErrorKind::Zero,
        })
    }
}

/// Finite limits with `u_min < u_max`.
///
/// # Errors
/// A non-finite limit, or `u_min ≥ u_max` (field `u_min`).
pub fn limits(u_min: f64, u_max: f64) -> Result<(), ParamError> {
    finite("u_min", u_min)?;
    finite("u_max", u_max)?;
    if u_min >= u_max {
        return Err(ParamError {
            field: "u_min",
            value: u_min,
            kind: ParamErrorKind::NotBelowUpperLimit { u_max },
        });
    }
    Ok(())
}

/// A usable input: finite and within `[u_min, u_max]`.
///
/// # Errors
/// [`ParamErrorKind::NotFinite`] or [`ParamErrorKind::OutsideLimits`] under `field`.
pub fn input(field: &'static str, u: f64, u_min: f64, u_max: f64) -> Result<f64, ParamError> {
    finite(field, u)?;
    if u < u_min || u > u_max {
        return Err(ParamError {
            field,
            value: u,
            kind: ParamErrorKind::OutsideLimits { u_min, u_max },
        });
    }
    Ok(u)
}

/// The input limit, eq. (2) of the paper: `u` clamped to `[u_min, u_max]`, NaN to `u_min`.
#[inline]
#[must_use]
pub fn clamp(u: f64, u_min: f64, u_max: f64) -> f64 {
    saturate_input(u, u_min, u_max)
}

/// Checks one sample in the order the paper controller does: sample time, measurement,
/// command, known terms.
///
/// # Errors
/// The [`Fault`] naming the first bad value.
#[inline]
pub fn check_sample(x1: f64, r: f64, known: &KnownTerms, dt: f64) -> Result<(), Fault> {
    if !(dt.is_finite() && dt >= 0.0) {
        return Err(Fault::SampleTime(dt));
    }
    if !x1.is_finite() {
        return Err(Fault::Measurement(x1));
    }
    if !r.is_finite() {
        return Err(Fault::Command(r));
    }
    if !known.is_finite() {
        for (field, value) in [
            ("f_1a", known.f_1a),
            ("f_1b", known.f_1b),
            ("f_2c", known.f_2c),
        ] {
            if !value.is_finite() {
                return Err(Fault::KnownTerm { field, value });
            }
        }
    }
    Ok(())
}

/// Counts consecutive faulty samples and chooses the input to hold.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FaultHold {
    /// Samples during which the last input is held.
    pub hold_samples: u32,
    /// Input after the hold.
    pub fallback_u: f64,
    /// Consecutive faulty samples so far.
    pub consecutive: u32,
}

impl FaultHold {
    /// A counter at zero.
    #[must_use]
    pub fn new(hold_samples: u32, fallback_u: f64) -> Self {
        Self {
            hold_samples,
            fallback_u,
            consecutive: 0,
        }
    }

    /// Records a faulty sample; returns the input to apply (`manual` when given, else the last
    /// applied `u_last` during the hold, then the fallback) and whether the fallback is active.
    pub fn on_fault(&mut self, manual: Option<f64>, u_last: f64) -> (f64, bool) {
        self.consecutive = self.consecutive.saturating_add(1);
        match manual {
            Some(u) => (u, false),
            None if self.consecutive > self.hold_samples => (self.fallback_u, true),
            None => (u_last, false),
        }
    }

    /// Records a valid sample.
    pub fn on_valid(&mut self) {
        self.consecutive = 0;
    }
}

/// Most distinct inputs tracked over one gap of faulty samples; further changes are merged into
/// the last segment.
pub const MAX_SEGMENTS: usize = 4;

/// The time since the last valid sample, split where the applied input changed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Gap {
    /// Length of each segment.
    pub dt: [f64; MAX_SEGMENTS],
    /// Input applied over each segment.
    pub u: [f64; MAX_SEGMENTS],
    /// Segments in use. A value above [`MAX_SEGMENTS`] (the fields are public; [`Gap::push`] never
    /// makes one) is read as [`MAX_SEGMENTS`]: a full gap.
    pub n: usize,
}

impl Gap {
    /// No gap.
    pub const EMPTY: Self = Self {
        dt: [0.0; MAX_SEGMENTS],
        u: [0.0; MAX_SEGMENTS],
        n: 0,
    };

    /// Adds an interval of length `dt > 0` over which `u` was applied.
    pub fn push(&mut self, dt: f64, u: f64) {
        if dt.is_nan() || dt <= 0.0 {
            return;
        }
        let n = self.n.min(MAX_SEGMENTS);
        match n.checked_sub(1) {
            // The same input as the last segment, or no room for another: the last one grows.
            Some(last) if self.u.get(last) == Some(&u) || n == MAX_SEGMENTS => {
                if let Some(d) = self.dt.get_mut(last) {
                    *d += dt;
                }
            }
            // `n < MAX_SEGMENTS` here: slot `n` exists.
            _ => {
                if let (Some(d), Some(v)) = (self.dt.get_mut(n), self.u.get_mut(n)) {
                    *d = dt;
                    *v = u;
                    self.n = n + 1;
                }
            }
        }
    }

    /// Total length.
    #[must_use]
    pub fn total(&self) -> f64 {
        let mut s = 0.0;
        for d in self.dt.iter().take(self.n) {
            s += d;
        }
        s
    }
}

/// `−f_1a`, or `floor` where it falls below it (or is not a number), and whether the floor was
/// used: the divisor rule of the paper controller ([`crate::controller::neg_f1a`]) for a given
/// floor. The design needs `−f_1a > 0` away from zero (eq. 67 divides by it).
#[inline]
#[must_use]
pub fn neg_f1a_floor(floor: f64, k: &KnownTerms) -> (f64, bool) {
    let v = -k.f_1a;
    if v >= floor {
        (v, false)
    } else {
        (floor, true)
    }
}
