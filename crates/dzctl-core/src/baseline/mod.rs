//! Baseline controllers to compare the paper's controller against, on the same plant model,
//! the same inputs and the same input limits:
//!
//! | module | controller | source |
//! |---|---|---|
//! | [`pid`] | PID, derivative on the filtered measurement, setpoint weighting, anti-windup by back-calculation or conditional integration | Åström & Hägglund, *Advanced PID Control* (ISA 2006), §3.3–3.5 |
//! | [`adrc`] | linear ADRC: extended-state observer with bandwidth parameterisation and disturbance cancellation | Gao, ACC 2003; Han, IEEE TIE 56(3) 2009 |
//! | [`smc`] | observer-based sliding-mode control with a boundary layer | Slotine & Li, *Applied Nonlinear Control* (1991), §7.1–7.2 |
//! | [`dsc`] | the paper's observer and backstepping/DSC design with *quadratic* Lyapunov functions (no dead zones): the ablation | the paper, eqs. (7)–(85), with Swaroop et al., IEEE TAC 45(10) 2000, and Polycarpou & Ioannou, Automatica 32(3) 1996 |
//!
//! Every baseline sees, at each instant, what the paper controller sees ([`Inputs`]: the
//! measurement `x1`, the command `r`, the known terms `f_1a, f_1b, f_2c`) and the sample time, and
//! obeys the same limits `[u_min, u_max]`, so a simulator can swap them. Each has
//! - a `Params` struct whose `validate` names the offending field ([`ParamError`]);
//! - a continuous face: its states as a `[f64; N]` array and `evaluate(&params, &state,
//!   &inputs, drive) -> (derivative, signals)`, so a simulator integrates it with the plant as
//!   one ODE;
//! - a sampled face, [`Sampled`] (aliased as `Controller` in each module): `new`, `step(x1, r,
//!   known, dt)`, `set_mode`, bumpless manual → auto, the guards of [`crate::guard`];
//! - signals as a name list and a value array ([`SignalSet`]) for a generic recorder.
//!
//! Both faces call the same formula functions.
//!
//! # Example
//! ```
//! use dzctl_core::baseline::{adrc, pid};
//! use dzctl_core::guard::GuardOptions;
//! use dzctl_core::{KnownTerms, Mode};
//!
//! // The reactor's known terms (eq. 100): f_1a = −(3 − x1)/2.
//! let known = |x1: f64| KnownTerms { f_1a: -(3.0 - x1) / 2.0, f_1b: 0.0, f_2c: 0.0 };
//! let p = adrc::Params {
//!     omega_o: 60.0, omega_c: 8.0, a_m: 2.0, b_m: 10.0, b0: None, f1a_floor: 1e-6,
//!     u_min: 0.0, u_max: 0.2,
//! };
//! let x0 = adrc::at_rest(&p, 0.005, &known(0.005), 0.0);
//! let mut c = adrc::Controller::new(p, x0, Mode::Auto, GuardOptions::default()).unwrap();
//! let out = c.step(0.005, 0.01, known(0.005), 0.0);
//! assert!(out.u >= 0.0 && out.u <= 0.2);
//!
//! // Same inputs, another controller.
//! let q = pid::Params {
//!     k: 5.0, t_i: 0.5, t_d: 0.05, n_d: 10.0, b: 1.0,
//!     anti_windup: pid::AntiWindup::BackCalculation { t_t: 0.2 }, u_min: 0.0, u_max: 0.2,
//! };
//! let mut d = pid::Controller::new(q, pid::at_rest(&q, 0.005, 0.01, 0.0), Mode::Auto,
//!     GuardOptions::default()).unwrap();
//! let out = d.step(f64::NAN, 0.01, known(0.005), 0.001);
//! assert!(out.fault.is_some() && out.u.is_finite());
//!
//! // A bad parameter names its field.
//! let err = adrc::Params { omega_o: -1.0, ..p }.validate().unwrap_err();
//! assert_eq!(err.field, "omega_o");
//! ```
//!
//! # The model-based input gain
//! For the model class of the paper (eq. 4 without the unknown terms),
//! `ẏ = dx1/dt = −f_1a x2 + f_1b` and `dx2/dt = f_2c + b u`, so
//!
//! ```text
//! ÿ = −f_1a (f_2c + b u) − ḟ_1a x2 + ḟ_1b  =  f_0 + b_0 u + (−ḟ_1a x2 + ḟ_1b + δ),
//! b_0 = (−f_1a) b_m,   f_0 = (−f_1a) f_2c,
//! ```
//!
//! with `b_m` the known value of `b`. ADRC and SMC use `b_0` and `f_0` evaluated from the known
//! terms at each instant (with `−f_1a` floored at `f1a_floor`, as the paper controller does), or a
//! fixed `b_0` given as a parameter; the bracket is part of the total disturbance (ADRC) or of
//! the uncertainty the switching gain must dominate (SMC).
//!
//! # Sampled face
//! [`Sampled::step`] advances the controller's states from the previous sample to this one under
//! the input actually applied (zero-order hold), the command held and the measurement and known
//! terms interpolated linearly, with Heun's method (explicit trapezoidal rule, second order) in
//! `ceil(λ dt)` sub-steps, λ the law's rate bound ([`Law::rate_bound`]), at most
//! [`GuardOptions::max_substeps`]. Then it evaluates the law at this sample. Faults are handled as
//! in the paper controller's sampled face (see [`crate::guard`]).

pub mod adrc;
pub mod dsc;
pub mod pid;
pub mod smc;

use crate::guard::{self, FaultHold, Gap, GuardOptions};
use crate::known::KnownTerms;
use crate::law::{Drive, FilterPolicy, Inputs};
use crate::params::{ParamError, ParamErrorKind};
use crate::sampled::{Fault, Mode};

/// A set of named signals, as columns for a generic recorder.
pub trait SignalSet: Copy {
    /// Column names, in the order of [`SignalSet::write_values`].
    const NAMES: &'static [&'static str];
    /// Writes the values into `out[..NAMES.len()]` (fewer if `out` is shorter).
    fn write_values(&self, out: &mut [f64]);
    /// The unsaturated control.
    fn u_nc(&self) -> f64;
    /// The applied input.
    fn u(&self) -> f64;
}

/// One baseline's formulas, as used by both faces. `N` is the number of states.
pub trait Law<const N: usize> {
    /// The parameters.
    type Params: Copy + core::fmt::Debug;
    /// The signals at one instant.
    type Signals: SignalSet + core::fmt::Debug;
    /// State names, in array order.
    const STATE_NAMES: [&'static str; N];

    /// Checks the parameters.
    ///
    /// # Errors
    /// The first invalid field.
    fn validate(p: &Self::Params) -> Result<(), ParamError>;
    /// `(u_min, u_max)`.
    fn limits(p: &Self::Params) -> (f64, f64);
    /// The state derivative and the signals at one instant.
    fn evaluate(
        p: &Self::Params,
        x: &[f64; N],
        inp: &Inputs,
        drive: Drive,
    ) -> ([f64; N], Self::Signals);
    /// Restarts the controller's own filters so that the loop can close without a bump, the
    /// input having been `u` (see each module).
    fn start_bumpless(p: &Self::Params, x: &mut [f64; N], inp: &Inputs, u: f64);
    /// An upper bound λ of the fastest rate of the controller's own dynamics, for sub-stepping.
    fn rate_bound(p: &Self::Params, x: &[f64; N], inp: &Inputs) -> f64;
    /// The controller's estimate of the output, used for the signals of a fault before any
    /// valid sample.
    fn output_estimate(x: &[f64; N]) -> f64;
}

/// Checks that a state array is finite; names the first offending entry.
///
/// # Errors
/// [`ParamErrorKind::NotFinite`] under the state's name.
pub fn validate_state<const N: usize>(
    names: &[&'static str; N],
    x: &[f64; N],
) -> Result<(), ParamError> {
    for (&field, &value) in names.iter().zip(x) {
        if !value.is_finite() {
            return Err(ParamError {
                field,
                value,
                kind: ParamErrorKind::NotFinite,
            });
        }
    }
    Ok(())
}

/// What one [`Sampled::step`] returns.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Output<S> {
    /// Every signal at this sample.
    pub signals: S,
    /// The input to apply until the next sample: finite, within `[u_min, u_max]`.
    pub u: f64,
    /// The mode in force.
    pub mode: Mode,
    /// The fault of this sample, if any.
    pub fault: Option<Fault>,
    /// Consecutive faulty samples up to and including this one.
    pub consecutive_faults: u32,
    /// True when the fallback input is applied.
    pub fallback_active: bool,
}

#[derive(Clone, Copy, Debug)]
struct Sample {
    x1: f64,
    r: f64,
    known: KnownTerms,
}

impl Sample {
    fn inputs(&self) -> Inputs {
        Inputs {
            x1: self.x1,
            r: self.r,
            known: self.known,
        }
    }

    fn lerp(&self, other: &Self, w: f64) -> Self {
        Self {
            x1: self.x1 + w * (other.x1 - self.x1),
            r: self.r,
            known: self.known.lerp(&other.known, w),
        }
    }
}

/// The sampled-data face of a baseline (see the [module docs](self)).
#[derive(Debug)]
pub struct Sampled<L: Law<N>, const N: usize> {
    p: L::Params,
    opts: GuardOptions,
    x: [f64; N],
    mode: Mode,
    interval_mode: Mode,
    prev: Option<Sample>,
    u_applied: f64,
    gap: Gap,
    hold: FaultHold,
}

// Not derived: a derived `Clone` would require `L: Clone`, and `L` is only a marker.
impl<L: Law<N>, const N: usize> Clone for Sampled<L, N> {
    fn clone(&self) -> Self {
        Self {
            p: self.p,
            opts: self.opts,
            x: self.x,
            mode: self.mode,
            interval_mode: self.interval_mode,
            prev: self.prev,
            u_applied: self.u_applied,
            gap: self.gap,
            hold: self.hold,
        }
    }
}

impl<L: Law<N>, const N: usize> Sampled<L, N> {
    /// A controller in `mode` with validated parameters and initial state `x0`.
    ///
    /// # Errors
    /// The first invalid field of `p`, a non-finite initial state (named as in
    /// [`Law::STATE_NAMES`]), a bad manual input (`manual_u`), fallback (`fault_fallback_u`) or
    /// `max_substeps = 0`.
    pub fn new(
        p: L::Params,
        x0: [f64; N],
        mode: Mode,
        opts: GuardOptions,
    ) -> Result<Self, ParamError> {
        L::validate(&p)?;
        validate_state(&L::STATE_NAMES, &x0)?;
        let (u_min, u_max) = L::limits(&p);
        let fallback = guard::input(
            "fault_fallback_u",
            opts.fault_fallback_u.unwrap_or(u_min),
            u_min,
            u_max,
        )?;
        let u0 = match mode {
            Mode::Manual { u } => guard::input("manual_u", u, u_min, u_max)?,
            Mode::Auto => fallback,
        };
        if opts.max_substeps == 0 {
            return Err(ParamError {
                field: "max_substeps",
                value: 0.0,
                kind: ParamErrorKind::NotPositive,
            });
        }
        Ok(Self {
            p,
            opts,
            x: x0,
            mode,
            interval_mode: mode,
            prev: None,
            u_applied: u0,
            gap: Gap::EMPTY,
            hold: FaultHold::new(opts.fault_hold_samples, fallback),
        })
    }

    /// The parameters.
    #[must_use]
    pub fn params(&self) -> &L::Params {
        &self.p
    }

    /// The controller's states, in the order of [`Law::STATE_NAMES`].
    #[must_use]
    pub fn state(&self) -> &[f64; N] {
        &self.x
    }

    /// The mode in force.
    #[must_use]
    pub fn mode(&self) -> Mode {
        self.mode
    }

    /// Switches mode; takes effect for the output of the next [`Sampled::step`].
    ///
    /// # Errors
    /// A manual input that is non-finite or outside the limits (field `manual_u`); the mode is
    /// then unchanged.
    pub fn set_mode(&mut self, mode: Mode) -> Result<(), ParamError> {
        if let Mode::Manual { u } = mode {
            let (u_min, u_max) = L::limits(&self.p);
            guard::input("manual_u", u, u_min, u_max)?;
        }
        self.mode = mode;
        Ok(())
    }

    fn drive(&self, mode: Mode) -> Drive {
        match mode {
            Mode::Auto => Drive::Auto,
            Mode::Manual { u } => Drive::Manual {
                u,
                filters: self.opts.manual_filters,
            },
        }
    }

    /// One sample: see the [module docs](self).
    pub fn step(&mut self, x1: f64, r: f64, known: KnownTerms, dt: f64) -> Output<L::Signals> {
        if let Err(f) = guard::check_sample(x1, r, &known, dt) {
            let dt = if matches!(f, Fault::SampleTime(_)) {
                0.0
            } else {
                dt
            };
            return self.fault(f, dt);
        }
        let cur = Sample { x1, r, known };
        let mut next = self.x;
        if let Some(prev) = self.prev {
            self.gap.push(dt, self.u_applied);
            let gap = self.gap;
            let total = gap.total();
            let mut from = prev;
            let mut elapsed = 0.0;
            let drive_mode = self.interval_mode;
            let segments = gap.dt.iter().zip(&gap.u).take(gap.n);
            for (i, (&seg_dt, &seg_u)) in segments.enumerate() {
                elapsed += seg_dt;
                let to = if i + 1 == gap.n {
                    cur
                } else {
                    prev.lerp(&cur, elapsed / total)
                };
                self.advance(&mut next, &from, &to, seg_dt, seg_u, drive_mode);
                from = to;
            }
        }
        let inputs = cur.inputs();
        let held = self.opts.manual_filters == FilterPolicy::Hold
            && (matches!(self.mode, Mode::Manual { .. })
                || matches!(self.interval_mode, Mode::Manual { .. }));
        if held {
            let (u_min, u_max) = L::limits(&self.p);
            let u = match self.mode {
                Mode::Manual { u } => guard::clamp(u, u_min, u_max),
                Mode::Auto => self.u_applied,
            };
            L::start_bumpless(&self.p, &mut next, &inputs, u);
        }
        self.prev = Some(cur);
        self.gap = Gap::EMPTY;
        if !next.iter().all(|v| v.is_finite()) {
            return self.fault(Fault::State, 0.0);
        }
        let (_, sig) = L::evaluate(&self.p, &next, &inputs, self.drive(self.mode));
        self.x = next;
        if matches!(self.mode, Mode::Auto) && !sig.u_nc().is_finite() {
            return self.fault(Fault::Control(sig.u_nc()), 0.0);
        }
        self.hold.on_valid();
        self.u_applied = sig.u();
        self.interval_mode = self.mode;
        Output {
            signals: sig,
            u: sig.u(),
            mode: self.mode,
            fault: None,
            consecutive_faults: 0,
            fallback_active: false,
        }
    }

    fn fault(&mut self, fault: Fault, dt: f64) -> Output<L::Signals> {
        self.gap.push(dt, self.u_applied);
        let (u_min, u_max) = L::limits(&self.p);
        let manual = match self.mode {
            Mode::Manual { u } => Some(guard::clamp(u, u_min, u_max)),
            Mode::Auto => None,
        };
        let (u, fallback_active) = self.hold.on_fault(manual, self.u_applied);
        let u = guard::clamp(u, u_min, u_max);
        self.u_applied = u;
        self.interval_mode = self.mode;
        // The signals: the law at the current state and the last valid inputs (before any, a
        // placeholder at rest at the output estimate with f_1a = −1), with the held input.
        let inputs = match self.prev {
            Some(s) => s.inputs(),
            None => {
                let y = L::output_estimate(&self.x);
                Inputs {
                    x1: y,
                    r: y,
                    known: KnownTerms {
                        f_1a: -1.0,
                        f_1b: 0.0,
                        f_2c: 0.0,
                    },
                }
            }
        };
        let drive = Drive::Manual {
            u,
            filters: FilterPolicy::Hold,
        };
        let (_, signals) = L::evaluate(&self.p, &self.x, &inputs, drive);
        Output {
            signals,
            u,
            mode: self.mode,
            fault: Some(fault),
            consecutive_faults: self.hold.consecutive,
            fallback_active,
        }
    }

    /// Advances `x` over `h` with input `u` held, in sub-steps of Heun's method. Over an
    /// interval in auto mode the law's filters run and the state equations see the applied
    /// (held) `u`; anti-windup terms compare it with the law's `u_nc` along the interval.
    fn advance(&self, x: &mut [f64; N], from: &Sample, to: &Sample, h: f64, u: f64, mode: Mode) {
        if h.is_nan() || h <= 0.0 {
            return;
        }
        let drive = match mode {
            Mode::Auto => Drive::Manual {
                u,
                filters: FilterPolicy::Run,
            },
            Mode::Manual { .. } => Drive::Manual {
                u,
                filters: self.opts.manual_filters,
            },
        };
        let lam = L::rate_bound(&self.p, x, &from.inputs());
        let n = libm::ceil(lam * h);
        let n = if n.is_nan() || n < 1.0 {
            1
        } else if n > self.opts.max_substeps as f64 {
            self.opts.max_substeps
        } else {
            n as u32
        };
        let hs = h / n as f64;
        let mut a = *from;
        for k in 1..=n {
            let b = if k == n {
                *to
            } else {
                from.lerp(to, k as f64 / n as f64)
            };
            let (k1, _) = L::evaluate(&self.p, x, &a.inputs(), drive);
            let mut y = *x;
            for (y, k1) in y.iter_mut().zip(&k1) {
                *y += hs * k1;
            }
            let (k2, _) = L::evaluate(&self.p, &y, &b.inputs(), drive);
            for ((x, k1), k2) in x.iter_mut().zip(&k1).zip(&k2) {
                *x += 0.5 * hs * (k1 + k2);
            }
            a = b;
        }
    }
}
