//! The sampled-data face: [`Controller::step`] for deployment at a fixed or varying sample time.
//!
//! # What one step does
//! A call `step(x1_k, r_k, known_k, dt)` at sample time `t_k` (with `dt = t_k − t_{k−1}`):
//! 1. advances every observer and controller state from `t_{k−1}` to `t_k` under the input that
//!    was actually applied over that interval (the previous output, held: zero-order hold), the
//!    command `r_{k−1}` held, and the measurement and known terms interpolated linearly between
//!    the two samples;
//! 2. evaluates the control law at `t_k` and returns `u_k`, to be held until the next call.
//!
//! The first call defines `t0`: the states given at construction are the states at that sample,
//! its `dt` is not used.
//!
//! # Integration and accuracy
//! The reference model is advanced exactly ([`ReferenceModel::advance_exact`]). The other five
//! states use the exponential integrator of [`crate::expint`] with linear parts `λ = 1/τ_T1` for
//! T_1f, `a_2` for x̂2 and an upper bound of the x̂1 rate ([`crate::ObserverState::x1_rate_bound`]) for
//! x̂1, so the step is stable for any `dt`, however far above τ_T1. With the applied input held,
//! the states agree with the continuous-time equations to second order in `dt`; the closed loop,
//! whose input is held for `dt`, agrees with the continuous-time loop to first order (the
//! zero-order hold itself). The measured orders are in the crate's tests.
//!
//! # Manual and auto
//! In [`Mode::Manual`] the applied `u` is the user's (clamped to the limits) and the observer
//! integrates it. With [`FilterPolicy::Hold`] (the default) the reference model is kept at rest
//! at x̂1 and `T_1f = T_1`, so switching to [`Mode::Auto`] starts from `e1 = 0`, `ẏ_d = 0`,
//! `dT_1f/dt = 0`: no stale filter state kicks the output. The law (85) has no state of its own
//! holding `u`, so the first automatic `u` is the law's value at that instant, not the manual one.
//!
//! # Guards
//! A non-finite measurement, command, known term or sample time is a [`Fault`]: the states are
//! not touched, the output holds the last applied `u` for [`Options::fault_hold_samples`]
//! consecutive faulty samples, then switches to [`Options::fault_fallback_u`]. The elapsed time
//! is accumulated and integrated at the next valid sample, which ends the fault; each part of the
//! gap with the input output over it (the held `u`, then the fallback or a new manual `u`). A
//! non-finite state after integration or a non-finite `u_nc` is a fault of the same kind.
//! The output `u` is always finite and within `[u_min, u_max]`. `step` never allocates or panics.
//!
//! # Plausibility guards
//! A *finite* bad sample passes the checks above, and one is enough to ruin a run: the update law
//! (54) only ever increases θ̂, so one measurement `x1 = 1e10` leaves θ̂ near 1e30 for good. The
//! guards of [`Options`] reject such samples as faults of the same kind (state untouched, u held,
//! then the fallback): [`Options::x1_range`] and [`Options::r_range`] ([`Fault::OutOfRange`]),
//! [`Options::x1_max_rate`] ([`Fault::Rate`], with re-anchoring after
//! [`Options::x1_reanchor_samples`] agreeing samples so that a lasting change is accepted),
//! [`Options::max_dt`] ([`Fault::SampleTimeTooLong`], its time not integrated), and the
//! projection [`Options::theta_max`] of θ̂ (a departure from the paper). Each is off by default,
//! so the paper's scenarios are unchanged bit for bit; checks run in the order dt, x1, r, known
//! terms, rate. docs/RELIABILITY.md measures what each buys against one bad sample.

use core::fmt;

use crate::expint::EtdCoeffs;
use crate::known::KnownTerms;
use crate::law::{BumplessRest, Drive, FilterPolicy, Inputs, LoopState, Signals};
use crate::params::{positive, InitialState, ParamError, ParamErrorKind, Params};
use crate::reference::ReferenceModel;

/// Operating mode.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Mode {
    /// Closed loop.
    Auto,
    /// Open loop with the given applied input.
    Manual {
        /// The applied input (within `[u_min, u_max]`).
        u: f64,
    },
}

/// A bad sample, and what was wrong with it.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub enum Fault {
    /// The measurement x1 was NaN or infinite.
    Measurement(f64),
    /// The command r was NaN or infinite.
    Command(f64),
    /// A known model term was NaN or infinite.
    KnownTerm {
        /// `f_1a`, `f_1b` or `f_2c`.
        field: &'static str,
        /// Its value.
        value: f64,
    },
    /// The sample time was negative, NaN or infinite.
    SampleTime(f64),
    /// Integration gave a non-finite state; the previous state was kept.
    State,
    /// The control law gave a non-finite u_nc.
    Control(f64),
    /// A finite measurement or command outside its plausible range ([`Options::x1_range`],
    /// [`Options::r_range`]).
    OutOfRange {
        /// `x1` or `r`.
        field: &'static str,
        /// Its value.
        value: f64,
        /// Lower end of the range.
        min: f64,
        /// Upper end of the range.
        max: f64,
    },
    /// The measurement changed faster than [`Options::x1_max_rate`] since the last accepted one.
    Rate {
        /// The measurement.
        value: f64,
        /// The last accepted measurement.
        last: f64,
        /// The largest change allowed over the time since then, `x1_max_rate · elapsed`.
        max_change: f64,
    },
    /// The sample time exceeded [`Options::max_dt`]; its time is not integrated (as for
    /// [`Fault::SampleTime`]).
    SampleTimeTooLong {
        /// The sample time.
        dt: f64,
        /// The limit.
        max_dt: f64,
    },
}

impl fmt::Display for Fault {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Fault::Measurement(v) => write!(f, "measurement x1 = {v} is not finite"),
            Fault::Command(v) => write!(f, "command r = {v} is not finite"),
            Fault::KnownTerm { field, value } => {
                write!(f, "known term {field} = {value} is not finite")
            }
            Fault::SampleTime(v) => write!(f, "sample time dt = {v} is not a finite number >= 0"),
            Fault::State => write!(f, "integration gave a non-finite state"),
            Fault::Control(v) => write!(f, "control law gave u_nc = {v}"),
            Fault::OutOfRange {
                field,
                value,
                min,
                max,
            } => write!(f, "{field} = {value} is outside its range [{min}, {max}]"),
            Fault::Rate {
                value,
                last,
                max_change,
            } => write!(
                f,
                "measurement x1 = {value} changed by {} from the last accepted {last} \
                 (at most {max_change} allowed by x1_max_rate)",
                value - last
            ),
            Fault::SampleTimeTooLong { dt, max_dt } => {
                write!(f, "sample time dt = {dt} exceeds max_dt = {max_dt}")
            }
        }
    }
}

/// Options of the sampled-data controller.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Options {
    /// What the reference model and T_1f do in manual mode.
    pub manual_filters: FilterPolicy,
    /// With [`FilterPolicy::Hold`]: where the reference model rests at the first automatic
    /// sample (at x̂1 by default, or at the measured x1).
    pub bumpless_rest: BumplessRest,
    /// Consecutive faulty samples during which the last applied `u` is held.
    pub fault_hold_samples: u32,
    /// Input applied after `fault_hold_samples` consecutive faults; `None` means `u_min`.
    pub fault_fallback_u: Option<f64>,
    /// Longest integration sub-step inside one sample; `None` means `10·τ_T1`. The T_1f filter
    /// itself is exact for any step, but the law uses `dT_1f/dt = (T_1 − T_1f)/τ_T1`, which
    /// multiplies the step's integration error by `1/τ_T1`; sub-steps keep that error small when
    /// the sample time is far above τ_T1.
    pub max_substep: Option<f64>,
    /// Most sub-steps in one sample (bounds the cost of a step), at least 1.
    pub max_substeps: u32,
    /// Plausibility guard (off by default): a finite measurement outside `[min, max]` is a
    /// [`Fault::OutOfRange`] (field `x1`). Use the physical range of the sensor or the state.
    pub x1_range: Option<(f64, f64)>,
    /// Plausibility guard (off by default): a measurement that differs from the last accepted
    /// one by more than `x1_max_rate · elapsed` (elapsed: the time since that sample) is a
    /// [`Fault::Rate`]. See [`Options::x1_reanchor_samples`] for how a lasting change is
    /// accepted.
    pub x1_max_rate: Option<f64>,
    /// With [`Options::x1_max_rate`]: after this many consecutive rate-rejected samples that agree
    /// with one another (each within the rate limit of the one before), the measurement is
    /// accepted as the new level (re-anchored). An isolated spike is rejected; a lasting step of
    /// the measurement is accepted after this many samples, so the loop is never locked out.
    /// At least 2; default 5 (below the default [`Options::fault_hold_samples`], so the held
    /// input, not the fallback, bridges the re-anchoring).
    pub x1_reanchor_samples: u32,
    /// Plausibility guard (off by default): a finite command outside `[min, max]` is a
    /// [`Fault::OutOfRange`] (field `r`).
    pub r_range: Option<(f64, f64)>,
    /// Plausibility guard (off by default): a sample time above this is a
    /// [`Fault::SampleTimeTooLong`]; like a negative `dt`, its time is not integrated (a clock
    /// jump must not integrate the observer over a fictitious interval).
    pub max_dt: Option<f64>,
    /// Parameter projection (off by default): each θ̂_i is kept at or below `theta_max[i]`.
    ///
    /// **A departure from the paper**, which uses the pure integral law (54), `dθ̂/dt = Γ|f_v1|φ`;
    /// it is off in the paper's scenarios. Since `Γ|f_v1|φ ≥ 0`, θ̂ never decreases under (54),
    /// so one outlier that drives `|f_v1|` up leaves θ̂ (and the term `sat_x1 φᵀθ̂` of g_1, eq. 48)
    /// large for good. The remedy of robust adaptive control is the projection of the update law
    /// onto a convex set known to contain the true parameter (Ioannou & Sun, *Robust Adaptive
    /// Control*, 1996, Section 8.5, "projection"; Krstić, Kanellakopoulos & Kokotović, *Nonlinear
    /// and Adaptive Control Design*, 1995, Appendix E): here the box `θ̂ ≤ θ_max`, on whose face
    /// the (outward) update is set to zero. The sampled step clips θ̂ to the box after every
    /// integration sub-step, the exact projection for a box. The Lyapunov argument of Theorem 1
    /// is kept as long as the true bounds `μ̄` (eq. 41) lie in the box (projection never increases
    /// the parameter error). Each component must be > 0 and the initial θ̂ within the box.
    pub theta_max: Option<[f64; 2]>,
}

impl Default for Options {
    fn default() -> Self {
        Self {
            manual_filters: FilterPolicy::Hold,
            bumpless_rest: BumplessRest::Estimate,
            fault_hold_samples: 10,
            fault_fallback_u: None,
            max_substep: None,
            max_substeps: 64,
            x1_range: None,
            x1_max_rate: None,
            x1_reanchor_samples: 5,
            r_range: None,
            max_dt: None,
            theta_max: None,
        }
    }
}

/// What one step returns.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Output {
    /// Every signal at this sample; `signals.u` is the input to apply.
    pub signals: Signals,
    /// The mode in force.
    pub mode: Mode,
    /// The fault of this sample, if any.
    pub fault: Option<Fault>,
    /// Number of consecutive faulty samples up to and including this one.
    pub consecutive_faults: u32,
    /// True when the fallback input is applied.
    pub fallback_active: bool,
    /// True when a θ̂ component is held at its bound [`Options::theta_max`] (projection active).
    pub theta_at_bound: bool,
    /// True when this sample's measurement was accepted as a new level after
    /// [`Options::x1_reanchor_samples`] consecutive rate-rejected samples.
    pub reanchored: bool,
}

impl Output {
    /// The input to apply until the next sample; always finite and within the limits.
    #[must_use]
    pub fn u(&self) -> f64 {
        self.signals.u
    }
}

/// Most distinct inputs tracked over one gap of faulty samples; further changes of the input
/// within the same gap are merged into the last segment.
const MAX_SEGMENTS: usize = 4;

/// The time since the last valid sample, split where the applied input changed.
#[derive(Clone, Copy, Debug)]
struct Gap {
    dt: [f64; MAX_SEGMENTS],
    u: [f64; MAX_SEGMENTS],
    n: usize,
}

impl Gap {
    const EMPTY: Self = Self {
        dt: [0.0; MAX_SEGMENTS],
        u: [0.0; MAX_SEGMENTS],
        n: 0,
    };

    /// Adds an interval of length `dt > 0` over which `u` was applied.
    fn push(&mut self, dt: f64, u: f64) {
        if dt <= 0.0 {
            return;
        }
        // `n ≤ MAX_SEGMENTS` always (this is the only place that raises it), so both slots below
        // exist; the `get`s only spare the loop an index that could panic.
        let n = self.n;
        match n.checked_sub(1) {
            // The same input as the last segment, or no room for another: the last one grows.
            Some(last) if self.u.get(last) == Some(&u) || n == MAX_SEGMENTS => {
                if let Some(d) = self.dt.get_mut(last) {
                    *d += dt;
                }
            }
            _ => {
                if let (Some(d), Some(v)) = (self.dt.get_mut(n), self.u.get_mut(n)) {
                    *d = dt;
                    *v = u;
                    self.n = n + 1;
                }
            }
        }
    }

    /// The segments in use, `(dt, u)` in time order.
    fn segments(&self) -> impl Iterator<Item = (f64, f64)> + '_ {
        self.dt
            .iter()
            .copied()
            .zip(self.u.iter().copied())
            .take(self.n)
    }
}

#[derive(Clone, Copy, Debug)]
struct Sample {
    x1: f64,
    r: f64,
    known: KnownTerms,
}

/// The observer and controller as a sampled-data block. See the [module docs](self).
#[derive(Clone, Debug)]
pub struct Controller {
    p: Params,
    opts: Options,
    fallback_u: f64,
    state: LoopState,
    mode: Mode,
    /// The mode in force over the interval that ends at the next sample (that of the last output).
    interval_mode: Mode,
    substep: f64,
    prev: Option<Sample>,
    u_applied: f64,
    gap: Gap,
    consecutive_faults: u32,
    /// `(h, a_2 coefficients, 1/τ_T1 coefficients, e^{−a_m h})` for the last step size.
    cache: Option<(f64, EtdCoeffs, EtdCoeffs, f64)>,
    /// `(λ used, h, coefficients)` of the x̂1 equation: reused while the current rate bound lies
    /// in `[λ/1.25, λ]` (any λ at or above the bound keeps the step stable).
    x1_cache: Option<(f64, f64, EtdCoeffs)>,
    /// Derivative of the five integrated states at the committed state, from the last output's
    /// evaluation (same inputs, same applied u): the first stage of the next step.
    d0: Option<[f64; 5]>,
    /// The last rate-rejected measurement, the time elapsed since it, and the number of
    /// consecutive rate-rejected samples that agree with one another (see
    /// [`Options::x1_reanchor_samples`]).
    rate_probe: Option<RateProbe>,
}

#[derive(Clone, Copy, Debug)]
struct RateProbe {
    x1: f64,
    since: f64,
    streak: u32,
}

impl Controller {
    /// A controller in `mode`, with validated parameters and initial states.
    ///
    /// # Errors
    /// The first invalid field of `p`, `init`, the manual input or the fallback input.
    pub fn new(
        p: Params,
        init: InitialState,
        mode: Mode,
        opts: Options,
    ) -> Result<Self, ParamError> {
        p.validate()?;
        init.validate()?;
        let fallback_u =
            p.check_input("fault_fallback_u", opts.fault_fallback_u.unwrap_or(p.u_min))?;
        let u0 = match mode {
            Mode::Manual { u } => p.check_input("manual_u", u)?,
            Mode::Auto => fallback_u,
        };
        let substep = opts.max_substep.unwrap_or(10.0 * p.tau_t1);
        if !(substep.is_finite() && substep > 0.0) {
            return Err(ParamError {
                field: "max_substep",
                value: substep,
                kind: if substep.is_finite() {
                    ParamErrorKind::NotPositive
                } else {
                    ParamErrorKind::NotFinite
                },
            });
        }
        if opts.max_substeps == 0 {
            return Err(ParamError {
                field: "max_substeps",
                value: 0.0,
                kind: ParamErrorKind::NotPositive,
            });
        }
        check_guards(&opts, &init)?;
        let state = LoopState::from_initial(&init);
        Ok(Self {
            p,
            opts,
            fallback_u,
            state,
            mode,
            interval_mode: mode,
            substep,
            prev: None,
            u_applied: u0,
            gap: Gap::EMPTY,
            consecutive_faults: 0,
            cache: None,
            x1_cache: None,
            d0: None,
            rate_probe: None,
        })
    }

    /// The parameters.
    #[must_use]
    pub fn params(&self) -> &Params {
        &self.p
    }

    /// The current observer and controller states.
    #[must_use]
    pub fn state(&self) -> &LoopState {
        &self.state
    }

    /// The mode in force.
    #[must_use]
    pub fn mode(&self) -> Mode {
        self.mode
    }

    /// Switches mode; takes effect for the output of the next [`Controller::step`].
    ///
    /// # Errors
    /// A manual input that is non-finite or outside `[u_min, u_max]` (field `manual_u`); the mode
    /// is then unchanged.
    pub fn set_mode(&mut self, mode: Mode) -> Result<(), ParamError> {
        if let Mode::Manual { u } = mode {
            self.p.check_input("manual_u", u)?;
        }
        self.mode = mode;
        Ok(())
    }

    /// One sample. See the [module docs](self) for what it does and how faults are handled.
    pub fn step(&mut self, x1: f64, r: f64, known: KnownTerms, dt: f64) -> Output {
        if !(dt.is_finite() && dt >= 0.0) {
            return self.fault(Fault::SampleTime(dt), 0.0);
        }
        if let Some(max_dt) = self.opts.max_dt {
            if dt > max_dt {
                return self.fault(Fault::SampleTimeTooLong { dt, max_dt }, 0.0);
            }
        }
        if !x1.is_finite() {
            return self.fault(Fault::Measurement(x1), dt);
        }
        if let Some((min, max)) = self.opts.x1_range {
            if !(min..=max).contains(&x1) {
                let f = Fault::OutOfRange {
                    field: "x1",
                    value: x1,
                    min,
                    max,
                };
                return self.fault(f, dt);
            }
        }
        if !r.is_finite() {
            return self.fault(Fault::Command(r), dt);
        }
        if let Some((min, max)) = self.opts.r_range {
            if !(min..=max).contains(&r) {
                let f = Fault::OutOfRange {
                    field: "r",
                    value: r,
                    min,
                    max,
                };
                return self.fault(f, dt);
            }
        }
        if !known.is_finite() {
            for (field, value) in [
                ("f_1a", known.f_1a),
                ("f_1b", known.f_1b),
                ("f_2c", known.f_2c),
            ] {
                if !value.is_finite() {
                    return self.fault(Fault::KnownTerm { field, value }, dt);
                }
            }
        }
        let mut reanchored = false;
        if let (Some(rate), Some(prev)) = (self.opts.x1_max_rate, self.prev) {
            let elapsed: f64 = self.gap.segments().map(|(d, _)| d).sum::<f64>() + dt;
            let max_change = rate * elapsed;
            if libm::fabs(x1 - prev.x1) > max_change {
                // Consecutive rejected samples that agree with one another are a new level.
                let streak = match self.rate_probe {
                    Some(pr) if libm::fabs(x1 - pr.x1) <= rate * (pr.since + dt) => {
                        pr.streak.saturating_add(1)
                    }
                    _ => 1,
                };
                if streak >= self.opts.x1_reanchor_samples {
                    reanchored = true;
                } else {
                    let f = Fault::Rate {
                        value: x1,
                        last: prev.x1,
                        max_change,
                    };
                    let out = self.fault(f, dt);
                    self.rate_probe = Some(RateProbe {
                        x1,
                        since: 0.0,
                        streak,
                    });
                    return out;
                }
            }
        }
        self.rate_probe = None;
        let cur = Sample { x1, r, known };
        let mut next = self.state;
        if let (Some(prev), 0) = (self.prev, self.gap.n) {
            // No faulty samples since the last valid one: one interval, driven by the last output.
            if dt > 0.0 {
                self.advance_substeps(&mut next, &prev, &cur, dt, self.u_applied);
            }
        } else if let Some(prev) = self.prev {
            // The interval ending now was driven by the last output; earlier faulty intervals
            // by what was output then. Each part is integrated with its own input, the
            // measurement and known terms interpolated linearly across the whole gap.
            self.gap.push(dt, self.u_applied);
            let gap = self.gap;
            let total: f64 = gap.segments().map(|(d, _)| d).sum();
            let mut from = prev;
            let mut elapsed = 0.0;
            for (i, (seg_dt, seg_u)) in gap.segments().enumerate() {
                elapsed += seg_dt;
                let to = if i + 1 == gap.n {
                    cur
                } else {
                    let w = elapsed / total;
                    Sample {
                        x1: prev.x1 + w * (cur.x1 - prev.x1),
                        r: prev.r,
                        known: prev.known.lerp(&cur.known, w),
                    }
                };
                self.advance_substeps(&mut next, &from, &to, seg_dt, seg_u);
                from = to;
            }
        }
        // With `Hold`, the filters were held over an interval driven in manual mode (or are held
        // from now on): they start at rest at this sample, also at the first automatic one.
        let held = self.opts.manual_filters == FilterPolicy::Hold
            && (matches!(self.mode, Mode::Manual { .. })
                || matches!(self.interval_mode, Mode::Manual { .. }));
        if held {
            next.start_bumpless_at(&self.p, x1, &known, self.opts.bumpless_rest);
        }
        // Checked after the bumpless restart, which can overflow too (T_1f = T_1 divides by −f_1a).
        if !next.is_finite() {
            self.prev = Some(cur);
            self.gap = Gap::EMPTY;
            return self.fault(Fault::State, 0.0);
        }
        let drive = match self.mode {
            Mode::Auto => Drive::Auto,
            Mode::Manual { u } => Drive::Manual {
                u,
                filters: self.opts.manual_filters,
            },
        };
        let inputs = Inputs { x1, r, known };
        let (deriv, sig) = next.evaluate(&self.p, &inputs, drive);
        self.state = next;
        self.prev = Some(cur);
        self.gap = Gap::EMPTY;
        if matches!(self.mode, Mode::Auto) && !sig.u_nc.is_finite() {
            return self.fault(Fault::Control(sig.u_nc), 0.0);
        }
        self.consecutive_faults = 0;
        self.u_applied = sig.u;
        self.interval_mode = self.mode;
        self.d0 = Some(five(&deriv));
        Output {
            signals: sig,
            mode: self.mode,
            fault: None,
            consecutive_faults: 0,
            fallback_active: false,
            theta_at_bound: self.theta_at_bound(),
            reanchored,
        }
    }

    /// True when a θ̂ component sits at its bound of [`Options::theta_max`].
    fn theta_at_bound(&self) -> bool {
        let th = self.state.observer.theta_hat;
        self.opts
            .theta_max
            .is_some_and(|m| th[0] >= m[0] || th[1] >= m[1])
    }

    fn fault(&mut self, fault: Fault, dt: f64) -> Output {
        self.gap.push(dt, self.u_applied);
        if let Some(pr) = &mut self.rate_probe {
            pr.since += dt;
        }
        self.d0 = None;
        self.consecutive_faults = self.consecutive_faults.saturating_add(1);
        let fallback_active = matches!(self.mode, Mode::Auto)
            && self.consecutive_faults > self.opts.fault_hold_samples;
        let u = match self.mode {
            Mode::Manual { u } => u,
            Mode::Auto if fallback_active => self.fallback_u,
            Mode::Auto => self.u_applied,
        };
        self.u_applied = u;
        self.interval_mode = self.mode;
        let signals = self.fault_signals(u);
        Output {
            signals,
            mode: self.mode,
            fault: Some(fault),
            consecutive_faults: self.consecutive_faults,
            fallback_active,
            theta_at_bound: self.theta_at_bound(),
            reanchored: false,
        }
    }

    /// The signals reported with a faulty sample: the law at the current state and the last valid
    /// inputs (before any, the initial state at rest), with the held input applied.
    fn fault_signals(&self, u: f64) -> Signals {
        let inputs = match self.prev {
            Some(s) => Inputs {
                x1: s.x1,
                r: s.r,
                known: s.known,
            },
            None => Inputs {
                x1: self.state.observer.x1_hat,
                r: self.state.reference.y_d,
                known: KnownTerms {
                    f_1a: -self.p.f1a_floor,
                    f_1b: 0.0,
                    f_2c: 0.0,
                },
            },
        };
        let drive = Drive::Manual {
            u,
            filters: self.opts.manual_filters,
        };
        let (_, mut sig) = self.state.evaluate(&self.p, &inputs, drive);
        sig.u = u;
        sig
    }

    /// Advances `st` over `h` in equal sub-steps of at most [`Options::max_substep`] (at most
    /// [`Options::max_substeps`] of them), the measurement and known terms interpolated linearly.
    fn advance_substeps(
        &mut self,
        st: &mut LoopState,
        prev: &Sample,
        cur: &Sample,
        h: f64,
        u: f64,
    ) {
        if h <= self.substep {
            self.advance(st, prev, cur, h, u);
            return;
        }
        let n = libm::ceil(h / self.substep);
        let n = if n < 1.0 {
            1
        } else if n > self.opts.max_substeps as f64 {
            self.opts.max_substeps
        } else {
            n as u32
        };
        if n == 1 {
            self.advance(st, prev, cur, h, u);
            return;
        }
        let hs = h / n as f64;
        let mut from = *prev;
        for k in 1..=n {
            let w = k as f64 / n as f64;
            let to = if k == n {
                *cur
            } else {
                Sample {
                    x1: prev.x1 + w * (cur.x1 - prev.x1),
                    r: prev.r,
                    known: prev.known.lerp(&cur.known, w),
                }
            };
            self.advance(st, &from, &to, hs, u);
            from = to;
        }
    }

    /// Advances `st` over one step `h` with the applied input `u` held (see the module docs).
    fn advance(&mut self, st: &mut LoopState, prev: &Sample, cur: &Sample, h: f64, u: f64) {
        let p = self.p;
        let filters_run = matches!(self.interval_mode, Mode::Auto)
            || self.opts.manual_filters == FilterPolicy::Run;
        let filters = if filters_run {
            FilterPolicy::Run
        } else {
            FilterPolicy::Hold
        };
        let drive = Drive::Manual { u, filters };
        let (c_x2, c_t1f, ref_decay) = match self.cache {
            Some((hc, a, b, e)) if hc == h => (a, b, e),
            _ => {
                let a = EtdCoeffs::new(p.a_2, h);
                let b = EtdCoeffs::new(1.0 / p.tau_t1, h);
                let e = libm::exp(-p.a_m * h);
                self.cache = Some((h, a, b, e));
                (a, b, e)
            }
        };
        let bound = st.observer.x1_rate_bound(&p, &prev.known);
        let (lam_x1, c_x1) = match self.x1_cache {
            Some((lam, hc, c)) if hc == h && bound <= lam && bound * 1.25 >= lam => (lam, c),
            _ => {
                let lam = 1.1 * bound;
                let c = EtdCoeffs::new(lam, h);
                self.x1_cache = Some((lam, h, c));
                (lam, c)
            }
        };
        let c_th = EtdCoeffs {
            decay: 1.0,
            h_phi1: h,
            h_phi2: 0.5 * h,
        };
        let coeffs = [c_x1, c_x2, c_th, c_th, c_t1f];
        let lambda = [lam_x1, p.a_2, 0.0, 0.0, 1.0 / p.tau_t1];

        let ref_end = if filters_run {
            let mut r = st.reference;
            r.advance_exact_with(p.a_m, prev.r, h, ref_decay);
            r
        } else {
            st.reference
        };
        let in0 = Inputs {
            x1: prev.x1,
            r: prev.r,
            known: prev.known,
        };
        let in1 = Inputs {
            x1: cur.x1,
            r: prev.r,
            known: cur.known,
        };
        let y0 = five(st);
        let n0 = match self.d0.take() {
            Some(f) => plus_lambda_y(&f, &lambda, &y0),
            None => remainder(&p, st, &in0, drive, &lambda),
        };
        let mut stage = *st;
        let mut a = [0.0; 5];
        for (((a, c), y0), n0) in a.iter_mut().zip(&coeffs).zip(&y0).zip(&n0) {
            *a = c.decay * y0 + c.h_phi1 * n0;
        }
        set_five(&mut stage, &a, ref_end);
        let n1 = remainder(&p, &stage, &in1, drive, &lambda);
        let mut y1 = [0.0; 5];
        for ((((y1, a), c), n1), n0) in y1.iter_mut().zip(&a).zip(&coeffs).zip(&n1).zip(&n0) {
            *y1 = a + c.h_phi2 * (n1 - n0);
        }
        set_five(st, &y1, ref_end);
        // Projection onto θ̂ ≤ θ_max (Options::theta_max): θ̂ only grows under eq. (54), so the
        // box's upper faces are the only ones it can leave by.
        if let Some(m) = self.opts.theta_max {
            for (th, max) in st.observer.theta_hat.iter_mut().zip(m) {
                if *th > max {
                    *th = max;
                }
            }
        }
    }
}

/// Checks the plausibility guards of [`Options`] and the initial θ̂ against
/// [`Options::theta_max`].
fn check_guards(o: &Options, init: &InitialState) -> Result<(), ParamError> {
    for (field, range) in [("x1_range", o.x1_range), ("r_range", o.r_range)] {
        if let Some((min, max)) = range {
            for v in [min, max] {
                if !v.is_finite() {
                    return Err(ParamError {
                        field,
                        value: v,
                        kind: ParamErrorKind::NotFinite,
                    });
                }
            }
            if min >= max {
                return Err(ParamError {
                    field,
                    value: min,
                    kind: ParamErrorKind::NotBelowUpperEnd { upper: max },
                });
            }
        }
    }
    if let Some(v) = o.x1_max_rate {
        positive("x1_max_rate", v)?;
    }
    if o.x1_reanchor_samples < 2 {
        return Err(ParamError {
            field: "x1_reanchor_samples",
            value: f64::from(o.x1_reanchor_samples),
            kind: ParamErrorKind::BelowMinimum { min: 2.0 },
        });
    }
    if let Some(v) = o.max_dt {
        positive("max_dt", v)?;
    }
    if let Some(m) = o.theta_max {
        positive("theta_max[0]", m[0])?;
        positive("theta_max[1]", m[1])?;
        let fields = ["theta_hat[0]", "theta_hat[1]"];
        for ((field, value), max) in fields.into_iter().zip(init.theta_hat).zip(m) {
            if value > max {
                return Err(ParamError {
                    field,
                    value,
                    kind: ParamErrorKind::AboveMaximum { max },
                });
            }
        }
    }
    Ok(())
}

fn five(s: &LoopState) -> [f64; 5] {
    [
        s.observer.x1_hat,
        s.observer.x2_hat,
        s.observer.theta_hat[0],
        s.observer.theta_hat[1],
        s.t1f,
    ]
}

fn set_five(s: &mut LoopState, y: &[f64; 5], reference: ReferenceModel) {
    s.observer.x1_hat = y[0];
    s.observer.x2_hat = y[1];
    s.observer.theta_hat = [y[2], y[3]];
    s.t1f = y[4];
    s.reference = reference;
}

/// `N(y) = f(y) + λ y` for the five integrated states.
fn remainder(p: &Params, s: &LoopState, inp: &Inputs, drive: Drive, lambda: &[f64; 5]) -> [f64; 5] {
    let f = five(&s.derivative(p, inp, drive));
    let y = five(s);
    plus_lambda_y(&f, lambda, &y)
}

/// `f + λ y`, component by component.
fn plus_lambda_y(f: &[f64; 5], lambda: &[f64; 5], y: &[f64; 5]) -> [f64; 5] {
    let mut n = [0.0; 5];
    for (((n, f), l), y) in n.iter_mut().zip(f).zip(lambda).zip(y) {
        *n = f + l * y;
    }
    n
}
