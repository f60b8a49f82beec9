//! Segment-wise ODE integration on top of [diffsol].
//!
//! The simulator integrates plant, observer and controller as one first-order
//! system `dy/dt = f(t, y)` ([`OdeSystem`]). The right-hand side is only
//! piecewise smooth (dead zones, saturation) and changes discontinuously at
//! known times (loop closure, command steps). The caller therefore splits the
//! time axis at every known discontinuity and calls [`integrate_segment`] once
//! per segment, possibly resetting states in between. Inside a segment the
//! integration is adaptive with error control; the segment end `t1` is hit
//! exactly and never stepped over.
//!
//! The system is stiff (a filter pole at −1000 min⁻¹ against dynamics of
//! about 1 min⁻¹), so the default method is diffsol's variable-order BDF
//! ([`Method::Bdf`]). The Jacobian needed by the implicit methods is obtained
//! by forward finite differences of [`OdeSystem::rhs`]; see `docs/integration.md`
//! for the reasoning and measured step counts.
//!
//! ```
//! use dzctl_sim::integrate::{integrate_segment, FnSystem, SolverOptions};
//!
//! // dy/dt = -y, y(0) = 1
//! let sys = FnSystem::new(1, |_t: f64, y: &[f64], dy: &mut [f64]| dy[0] = -y[0]);
//! let mut y = [1.0];
//! let mut samples = Vec::new();
//! let stats = integrate_segment(&sys, &SolverOptions::default(), 0.0, 2.0, &mut y,
//!     &[0.5, 1.0], |t, y| samples.push((t, y[0]))).unwrap();
//! assert!((y[0] - (-2.0f64).exp()).abs() < 1e-5);
//! assert_eq!(samples.len(), 2);
//! assert!(stats.steps > 0);
//! ```

use std::cell::{Cell, RefCell};
use std::fmt;

use diffsol::{
    DiffsolError, NalgebraLU, NalgebraMat, NalgebraVec, OdeBuilder, OdeEquations, OdeSolverMethod,
    OdeSolverState, OdeSolverStopReason, Op, Tableau,
};

type Mat = NalgebraMat<f64>;
type Vec64 = NalgebraVec<f64>;
type Lu = NalgebraLU<f64>;

/// `sqrt(f64::EPSILON)`: relative size of the finite-difference increment.
const SQRT_EPS: f64 = 1.490_116_119_384_765_6e-8;

/// A first-order system `dy/dt = f(t, y)` of fixed dimension.
pub trait OdeSystem {
    /// Number of states; constant for the lifetime of the system.
    fn dim(&self) -> usize;

    /// Writes `f(t, y)` into `dy` (`dy.len() == y.len() == dim()`).
    ///
    /// Must not allocate: it is called many times per step (also for the
    /// finite-difference Jacobian). It must be a pure function of `(t, y)`.
    /// Non-finite outputs abort the segment with
    /// [`IntegrateError::NonFiniteState`].
    fn rhs(&self, t: f64, y: &[f64], dy: &mut [f64]);
}

impl<T: OdeSystem + ?Sized> OdeSystem for &T {
    fn dim(&self) -> usize {
        (**self).dim()
    }
    fn rhs(&self, t: f64, y: &[f64], dy: &mut [f64]) {
        (**self).rhs(t, y, dy)
    }
}

/// An [`OdeSystem`] made from a dimension and a closure `f(t, y, dy)`.
#[derive(Clone, Debug)]
pub struct FnSystem<F> {
    dim: usize,
    f: F,
}

impl<F: Fn(f64, &[f64], &mut [f64])> FnSystem<F> {
    /// Wraps the closure `f(t, y, dy)`, which writes `f(t, y)` into `dy`, as a
    /// system with `dim` states.
    pub fn new(dim: usize, f: F) -> Self {
        Self { dim, f }
    }
}

impl<F: Fn(f64, &[f64], &mut [f64])> OdeSystem for FnSystem<F> {
    fn dim(&self) -> usize {
        self.dim
    }
    fn rhs(&self, t: f64, y: &[f64], dy: &mut [f64]) {
        (self.f)(t, y, dy)
    }
}

/// Integration method (all provided by diffsol).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Method {
    /// Variable-order (1–5), variable-step BDF in Nordsieck-like difference
    /// form with Newton iteration. Suited to stiff systems; the default.
    #[default]
    Bdf,
    /// TR-BDF2, a second-order L-stable ESDIRK method (one step per call, no
    /// history, so it restarts cheaply).
    TrBdf2,
    /// A third-order L-stable ESDIRK method with an embedded 4th-order pair
    /// (diffsol's `esdirk34` tableau).
    Esdirk34,
    /// Tsitouras 5(4) explicit Runge–Kutta. Not suited to stiff systems: its
    /// step size is bounded by the fastest pole (see `docs/integration.md`).
    Tsit45,
}

/// Error tolerances in diffsol's mixed form: a step is accepted when the
/// weighted RMS norm of the local error estimate `e`,
/// `sqrt(mean_i (e_i / (atol + rtol * |y_i|))^2)`, is at most 1.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tolerances {
    /// Relative tolerance (finite, > 0).
    pub rtol: f64,
    /// Absolute tolerance, the same for every state (finite, > 0).
    pub atol: f64,
}

impl Tolerances {
    /// Creates validated tolerances.
    pub fn new(rtol: f64, atol: f64) -> Result<Self, IntegrateError> {
        let tol = Self { rtol, atol };
        tol.validate()?;
        Ok(tol)
    }

    /// Checks that both tolerances are finite and strictly positive.
    pub fn validate(&self) -> Result<(), IntegrateError> {
        for (field, value) in [("rtol", self.rtol), ("atol", self.atol)] {
            if !(value.is_finite() && value > 0.0) {
                return Err(IntegrateError::InvalidTolerance { field, value });
            }
        }
        Ok(())
    }
}

impl Default for Tolerances {
    /// `rtol = 1e-6`, `atol = 1e-9`.
    fn default() -> Self {
        Self {
            rtol: 1e-6,
            atol: 1e-9,
        }
    }
}

/// Options for [`integrate_segment`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SolverOptions {
    /// Integration method.
    pub method: Method,
    /// Error tolerances.
    pub tol: Tolerances,
    /// Upper bound on the step size (finite, > 0), or `None` for no bound.
    ///
    /// diffsol has no such option; it is emulated by stopping the solver on a
    /// uniform grid of spacing `<= max_step` through the segment with
    /// `set_stop_time`, which the solver treats like the segment end (it
    /// shortens the step to land on it, keeping its history and order).
    pub max_step: Option<f64>,
    /// Initial step size (finite, > 0), or `None` to estimate it (see
    /// `docs/integration.md`). Either way it is clamped to the segment length
    /// and to `max_step`.
    pub h0: Option<f64>,
    /// Maximum number of accepted steps in one segment (> 0); exceeding it is
    /// a [`IntegrateError::Solver`] error.
    pub max_steps: usize,
}

impl SolverOptions {
    /// Options with the given method and tolerances and defaults otherwise.
    pub fn new(method: Method, tol: Tolerances) -> Self {
        Self {
            method,
            tol,
            ..Self::default()
        }
    }

    /// Checks tolerances, `max_step`, `h0` and `max_steps`.
    pub fn validate(&self) -> Result<(), IntegrateError> {
        self.tol.validate()?;
        for (field, value) in [("max_step", self.max_step), ("h0", self.h0)] {
            if let Some(value) = value {
                if !(value.is_finite() && value > 0.0) {
                    return Err(IntegrateError::InvalidOption { field, value });
                }
            }
        }
        if self.max_steps == 0 {
            return Err(IntegrateError::InvalidOption {
                field: "max_steps",
                value: 0.0,
            });
        }
        Ok(())
    }
}

impl Default for SolverOptions {
    /// BDF, [`Tolerances::default`], no `max_step`, estimated `h0`,
    /// `max_steps = 100_000`.
    fn default() -> Self {
        Self {
            method: Method::Bdf,
            tol: Tolerances::default(),
            max_step: None,
            h0: None,
            max_steps: 100_000,
        }
    }
}

/// Work done for one segment.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct SegmentStats {
    /// Accepted steps (diffsol's `number_of_steps`).
    pub steps: usize,
    /// Step attempts rejected by the local error test.
    pub error_test_failures: usize,
    /// Step attempts whose Newton iteration failed to converge.
    pub nonlinear_failures: usize,
    /// Calls of [`OdeSystem::rhs`], counted by this layer: the solver's own
    /// calls, the finite-difference Jacobian and the initial-step estimate.
    pub rhs_evals: usize,
    /// Dense Jacobian evaluations (each costs `dim() + 1` rhs calls at most).
    pub jacobian_evals: usize,
    /// Newton matrix (`I - c J`) LU factorisations.
    pub linear_solver_setups: usize,
}

impl std::ops::AddAssign for SegmentStats {
    fn add_assign(&mut self, o: Self) {
        self.steps += o.steps;
        self.error_test_failures += o.error_test_failures;
        self.nonlinear_failures += o.nonlinear_failures;
        self.rhs_evals += o.rhs_evals;
        self.jacobian_evals += o.jacobian_evals;
        self.linear_solver_setups += o.linear_solver_setups;
    }
}

/// Errors of [`integrate_segment`].
#[derive(Debug, Clone, PartialEq)]
pub enum IntegrateError {
    /// A tolerance is not finite or not strictly positive.
    InvalidTolerance {
        /// `"rtol"` or `"atol"`.
        field: &'static str,
        /// The offending value.
        value: f64,
    },
    /// Another option is invalid (`"max_step"`, `"h0"`, `"max_steps"`).
    InvalidOption {
        /// Name of the [`SolverOptions`] field.
        field: &'static str,
        /// The offending value.
        value: f64,
    },
    /// The segment is empty, reversed or not finite (`t1 > t0` is required).
    InvalidSpan {
        /// Segment start.
        t0: f64,
        /// Segment end.
        t1: f64,
    },
    /// An output time is not finite, outside `[t0, t1]` or out of order.
    InvalidOutputTime {
        /// Index into `output_times`.
        index: usize,
        /// The offending time.
        time: f64,
    },
    /// `y.len()` differs from [`OdeSystem::dim`].
    DimensionMismatch {
        /// `dim()` of the system.
        expected: usize,
        /// Length of the state slice.
        found: usize,
    },
    /// The state or the right-hand side became non-finite (NaN or ±inf).
    NonFiniteState {
        /// Time at which it was detected (where the rhs was evaluated, or the
        /// time of the offending state).
        time: f64,
    },
    /// diffsol reported an error (step size too small, too many steps,
    /// repeated Newton failures, ...).
    Solver {
        /// Solver time when the error occurred.
        time: f64,
        /// diffsol's message.
        message: String,
    },
}

impl fmt::Display for IntegrateError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::InvalidTolerance { field, value } => {
                write!(f, "invalid tolerance {field} = {value}: must be finite and > 0")
            }
            Self::InvalidOption { field, value } => {
                write!(f, "invalid solver option {field} = {value}: must be finite and > 0")
            }
            Self::InvalidSpan { t0, t1 } => {
                write!(f, "invalid integration span [{t0}, {t1}]: need finite t1 > t0")
            }
            Self::InvalidOutputTime { index, time } => write!(
                f,
                "invalid output time #{index} = {time}: output times must be sorted and within the segment"
            ),
            Self::DimensionMismatch { expected, found } => {
                write!(f, "state has {found} entries, system dimension is {expected}")
            }
            Self::NonFiniteState { time } => write!(f, "non-finite state or derivative at t = {}", dzctl_core::Num(*time)),
            Self::Solver { time, message } => write!(f, "ODE solver failed at t = {}: {message}", dzctl_core::Num(*time)),
        }
    }
}

impl std::error::Error for IntegrateError {}

/// Integrates `sys` from `t0` to `t1` (`t1 > t0`) starting at `y`, which is
/// overwritten with `y(t1)` on success (and left unchanged on error).
///
/// `output_times` must be sorted (non-decreasing) and lie in `[t0, t1]`; for
/// each, in order, `on_output(t, y(t))` is called with `t` equal to the
/// requested time. Interior times use the solver's dense output
/// (interpolation); `t0` and `t1` give the exact initial and final states.
///
/// The solver stops exactly at `t1` (diffsol's `set_stop_time`) and never
/// steps past it; apart from the last ulp of rounding, `sys.rhs` is only
/// evaluated at times in `[t0, t1]`. Discontinuities of the right-hand side
/// must be segment boundaries: call this once per smooth piece.
///
/// Each call builds a fresh diffsol problem and solver (BDF restarts at order
/// one, which is what a discontinuity requires anyway).
pub fn integrate_segment<S: OdeSystem + ?Sized>(
    sys: &S,
    opts: &SolverOptions,
    t0: f64,
    t1: f64,
    y: &mut [f64],
    output_times: &[f64],
    mut on_output: impl FnMut(f64, &[f64]),
) -> Result<SegmentStats, IntegrateError> {
    opts.validate()?;
    if !(t0.is_finite() && t1.is_finite() && t1 > t0) {
        return Err(IntegrateError::InvalidSpan { t0, t1 });
    }
    let n = sys.dim();
    if y.len() != n {
        return Err(IntegrateError::DimensionMismatch {
            expected: n,
            found: y.len(),
        });
    }
    let mut prev = t0;
    for (index, &time) in output_times.iter().enumerate() {
        if !(time >= prev && time <= t1) {
            return Err(IntegrateError::InvalidOutputTime { index, time });
        }
        prev = time;
    }
    if y.iter().any(|v| !v.is_finite()) {
        return Err(IntegrateError::NonFiniteState { time: t0 });
    }
    if n == 0 {
        for &t in output_times {
            on_output(t, y);
        }
        return Ok(SegmentStats::default());
    }

    let ctx = RhsContext::new(sys, n);
    let y0 = y.to_vec();
    let mut problem = OdeBuilder::<Mat>::new()
        .t0(t0)
        .rtol(opts.tol.rtol)
        .atol([opts.tol.atol])
        .rhs_implicit(
            |x: &[f64], _p: &[f64], t: f64, dy: &mut [f64]| ctx.eval(t, x, dy),
            |x: &[f64], _p: &[f64], t: f64, v: &[f64], jv: &mut [f64]| ctx.jvp(t, x, v, jv),
        )
        .init(
            move |_p: &[f64], _t: f64, out: &mut [f64]| out.copy_from_slice(&y0),
            n,
        )
        .build()
        .map_err(|e| solver_error(t0, &e))?;
    problem.ode_options.max_number_timesteps = opts.max_steps;

    let seg = Segment {
        t0,
        t1,
        max_step: opts.max_step,
        output_times,
    };
    let err = |e: DiffsolError| solver_error(t0, &e);
    let (stats, y_end) = match opts.method {
        Method::Bdf => {
            let mut state = diffsol::BdfState::new_without_initialise(&problem).map_err(err)?;
            init_step(&mut state, &ctx, opts, t0, t1, 1)?;
            let solver = problem.bdf_solver::<Lu>(state).map_err(err)?;
            drive(solver, &ctx, &seg, &mut on_output)?
        }
        Method::TrBdf2 => {
            let tableau = Tableau::<f64>::tr_bdf2();
            let mut state = diffsol::RkState::new_without_initialise(&problem).map_err(err)?;
            init_step(&mut state, &ctx, opts, t0, t1, tableau.order())?;
            let solver = problem.tr_bdf2_solver::<Lu>(state).map_err(err)?;
            drive(solver, &ctx, &seg, &mut on_output)?
        }
        Method::Esdirk34 => {
            let tableau = Tableau::<f64>::esdirk34();
            let mut state = diffsol::RkState::new_without_initialise(&problem).map_err(err)?;
            init_step(&mut state, &ctx, opts, t0, t1, tableau.order())?;
            let solver = problem.esdirk34_solver::<Lu>(state).map_err(err)?;
            drive(solver, &ctx, &seg, &mut on_output)?
        }
        Method::Tsit45 => {
            let tableau = Tableau::<f64>::tsit45();
            let mut state = diffsol::RkState::new_without_initialise(&problem).map_err(err)?;
            init_step(&mut state, &ctx, opts, t0, t1, tableau.order())?;
            let solver = problem.tsit45_solver(state).map_err(err)?;
            drive(solver, &ctx, &seg, &mut on_output)?
        }
    };
    y.copy_from_slice(&y_end);
    Ok(stats)
}

fn solver_error(time: f64, e: &DiffsolError) -> IntegrateError {
    IntegrateError::Solver {
        time,
        message: e.to_string(),
    }
}

/// Segment data shared by all methods.
struct Segment<'o> {
    t0: f64,
    t1: f64,
    max_step: Option<f64>,
    output_times: &'o [f64],
}

/// Uniform stop grid `t0 + k (t1 - t0) / n`, `k = 1..=n`, with spacing
/// `<= max_step`; the last point is `t1` exactly.
struct StopGrid {
    t0: f64,
    t1: f64,
    n: u64,
}

impl StopGrid {
    fn new(t0: f64, t1: f64, max_step: Option<f64>) -> Self {
        let n = match max_step {
            // `as` saturates; a grid of 2^53 points would never be walked anyway.
            Some(h) => ((t1 - t0) / h).ceil().max(1.0) as u64,
            None => 1,
        };
        Self { t0, t1, n }
    }

    fn point(&self, k: u64) -> f64 {
        if k >= self.n {
            self.t1
        } else {
            self.t0 + (self.t1 - self.t0) * (k as f64 / self.n as f64)
        }
    }
}

/// Sets the initial step of a fresh (uninitialised) state.
///
/// The estimate follows diffsol's `set_step_size` (Hairer, Nørsett & Wanner,
/// *Solving ODEs I*, II.4) but keeps its explicit-Euler probe inside the
/// segment, so the rhs is never evaluated beyond `t1`.
fn init_step<St: OdeSolverState<Vec64>, S: OdeSystem + ?Sized>(
    state: &mut St,
    ctx: &RhsContext<'_, S>,
    opts: &SolverOptions,
    t0: f64,
    t1: f64,
    order: usize,
) -> Result<(), IntegrateError> {
    let span = t1 - t0;
    let h = match opts.h0 {
        Some(h0) => h0,
        None => {
            let s = state.as_ref();
            let y0 = s.y.batch_as_slice(0);
            let f0 = s.dy.batch_as_slice(0);
            let h = ctx.estimate_h0(t0, y0, f0, span, opts.tol, order);
            if let Some(time) = ctx.nonfinite.get() {
                return Err(IntegrateError::NonFiniteState { time });
            }
            h
        }
    };
    let h = h.min(span).min(opts.max_step.unwrap_or(f64::INFINITY));
    *state.as_mut().h = h;
    if let Some(time) = ctx.nonfinite.get() {
        return Err(IntegrateError::NonFiniteState { time });
    }
    Ok(())
}

/// Steps `solver` through the segment, emitting outputs; returns the stats
/// and `y(t1)`.
fn drive<'a, Eqn, Sv, S>(
    mut solver: Sv,
    ctx: &RhsContext<'_, S>,
    seg: &Segment<'_>,
    on_output: &mut impl FnMut(f64, &[f64]),
) -> Result<(SegmentStats, Vec<f64>), IntegrateError>
where
    Eqn: OdeEquations<T = f64, V = Vec64> + 'a,
    Sv: OdeSolverMethod<'a, Eqn>,
    S: OdeSystem + ?Sized,
{
    let mut buf = solver.state().y.clone();
    let grid = StopGrid::new(seg.t0, seg.t1, seg.max_step);
    let mut k = 1;
    solver
        .set_stop_time(grid.point(k))
        .map_err(|e| solver_error(seg.t0, &e))?;
    let mut next_out = 0;
    emit_outputs(
        &solver,
        seg.output_times,
        &mut next_out,
        &mut buf,
        on_output,
    )?;
    loop {
        let reason = solver.step();
        let t = solver.state().t;
        if let Some(time) = ctx.nonfinite.get() {
            return Err(IntegrateError::NonFiniteState { time });
        }
        let reason = reason.map_err(|e| solver_error(t, &e))?;
        if solver
            .state()
            .y
            .batch_as_slice(0)
            .iter()
            .any(|v| !v.is_finite())
        {
            return Err(IntegrateError::NonFiniteState { time: t });
        }
        emit_outputs(
            &solver,
            seg.output_times,
            &mut next_out,
            &mut buf,
            on_output,
        )?;
        match reason {
            OdeSolverStopReason::InternalTimestep => {}
            OdeSolverStopReason::TstopReached => {
                if k >= grid.n {
                    break;
                }
                k += 1;
                solver
                    .set_stop_time(grid.point(k))
                    .map_err(|e| solver_error(t, &e))?;
            }
            OdeSolverStopReason::RootFound(..) => {
                // No root function is configured, so diffsol cannot report one.
                return Err(IntegrateError::Solver {
                    time: t,
                    message: "unexpected root event".to_string(),
                });
            }
        }
    }
    debug_assert_eq!(solver.state().t, seg.t1);
    debug_assert_eq!(next_out, seg.output_times.len());
    let y_end = solver.state().y.batch_as_slice(0).to_vec();

    let st = solver.get_statistics();
    let stats = SegmentStats {
        steps: st.number_of_steps,
        error_test_failures: st.number_of_error_test_failures,
        nonlinear_failures: st.number_of_nonlinear_solver_fails,
        rhs_evals: ctx.evals.get(),
        jacobian_evals: solver
            .problem()
            .eqn
            .rhs()
            .statistics()
            .number_of_matrix_evals,
        linear_solver_setups: st.number_of_linear_solver_setups,
    };
    Ok((stats, y_end))
}

/// Calls `on_output` for every pending output time up to the solver's current
/// time.
fn emit_outputs<'a, Eqn, Sv>(
    solver: &Sv,
    times: &[f64],
    next: &mut usize,
    buf: &mut Vec64,
    on_output: &mut impl FnMut(f64, &[f64]),
) -> Result<(), IntegrateError>
where
    Eqn: OdeEquations<T = f64, V = Vec64> + 'a,
    Sv: OdeSolverMethod<'a, Eqn>,
{
    let t_now = solver.state().t;
    while let Some(&t) = times.get(*next) {
        if t > t_now {
            break;
        }
        if t == t_now {
            on_output(t, solver.state().y.batch_as_slice(0));
        } else {
            solver
                .interpolate_inplace(t, buf)
                .map_err(|e| solver_error(t_now, &e))?;
            on_output(t, buf.batch_as_slice(0));
        }
        *next += 1;
    }
    Ok(())
}

/// diffsol's error norm: `sqrt(mean_i (e_i / (atol + rtol |y_i|))^2)` over
/// pairs `(e_i, y_i)`.
fn wrms(pairs: impl ExactSizeIterator<Item = (f64, f64)>, tol: Tolerances) -> f64 {
    let n = pairs.len().max(1) as f64;
    let s: f64 = pairs
        .map(|(e, y)| {
            let r = e / (tol.atol + tol.rtol * y.abs());
            r * r
        })
        .sum();
    (s / n).sqrt()
}

/// Wraps the user's system for diffsol: counts evaluations, detects
/// non-finite values and computes Jacobian-vector products by finite
/// differences with preallocated scratch.
struct RhsContext<'s, S: ?Sized> {
    sys: &'s S,
    evals: Cell<usize>,
    /// Time of the first non-finite rhs value, if any.
    nonfinite: Cell<Option<f64>>,
    scratch: RefCell<FdScratch>,
}

struct FdScratch {
    /// Point of the cached base value `f0 = f(base_t, base_y)`.
    base_y: Vec<f64>,
    base_t: f64,
    base_valid: bool,
    f0: Vec<f64>,
    /// Perturbed point and its rhs value.
    yp: Vec<f64>,
    fp: Vec<f64>,
}

impl<'s, S: OdeSystem + ?Sized> RhsContext<'s, S> {
    fn new(sys: &'s S, n: usize) -> Self {
        Self {
            sys,
            evals: Cell::new(0),
            nonfinite: Cell::new(None),
            scratch: RefCell::new(FdScratch {
                base_y: vec![0.0; n],
                base_t: f64::NAN,
                base_valid: false,
                f0: vec![0.0; n],
                yp: vec![0.0; n],
                fp: vec![0.0; n],
            }),
        }
    }

    /// `dy = f(t, y)`. Non-finite entries are recorded and replaced by zero so
    /// that NaN never reaches diffsol's step-size logic; the segment is then
    /// aborted as soon as the current step attempt returns.
    fn eval(&self, t: f64, y: &[f64], dy: &mut [f64]) {
        self.evals.set(self.evals.get() + 1);
        self.sys.rhs(t, y, dy);
        let mut bad = false;
        for v in dy.iter_mut() {
            if !v.is_finite() {
                *v = 0.0;
                bad = true;
            }
        }
        if bad && self.nonfinite.get().is_none() {
            self.nonfinite.set(Some(t));
        }
    }

    /// `jv ≈ J(t, y) v` by the forward difference `(f(y + h v) - f(y)) / h`.
    ///
    /// `h = sqrt(eps) * max(1, max_{v_i != 0} |y_i|) / max_i |v_i|`: the
    /// largest perturbation is `sqrt(eps)` relative to the largest state it
    /// moves (absolute `sqrt(eps)` for states below 1), which balances
    /// truncation (`O(h)`) against rounding (`O(eps / h)`). For a unit vector
    /// `e_j`, which is how diffsol assembles the dense Jacobian, this is the
    /// classic column increment `sqrt(eps) * max(1, |y_j|)`. `f(y)` is cached,
    /// so a dense Jacobian costs `dim() + 1` evaluations.
    fn jvp(&self, t: f64, y: &[f64], v: &[f64], jv: &mut [f64]) {
        let mut sc = self.scratch.borrow_mut();
        let sc = &mut *sc;
        let (mut vmax, mut kmax, mut ymax) = (0.0f64, 0usize, 1.0f64);
        for (i, (&yi, &vi)) in y.iter().zip(v).enumerate() {
            let a = vi.abs();
            if a > vmax {
                vmax = a;
                kmax = i;
            }
            if a > 0.0 {
                ymax = ymax.max(yi.abs());
            }
        }
        if vmax == 0.0 {
            // v == 0 (NaN entries, which diffsol never passes, are ignored).
            jv.fill(0.0);
            return;
        }
        if !(sc.base_valid && sc.base_t == t && sc.base_y.as_slice() == y) {
            self.eval(t, y, &mut sc.f0);
            sc.base_y.copy_from_slice(y);
            sc.base_t = t;
            sc.base_valid = true;
        }
        let h = SQRT_EPS * ymax / vmax;
        for ((p, &yi), &vi) in sc.yp.iter_mut().zip(y).zip(v) {
            *p = yi + h * vi;
        }
        // Use the increment actually represented in floating point for the
        // largest component (exact for unit vectors).
        let h_eff = (sc.yp[kmax] - y[kmax]) / v[kmax];
        let h = if h_eff.is_finite() && h_eff > 0.0 {
            h_eff
        } else {
            h
        };
        self.eval(t, &sc.yp, &mut sc.fp);
        for ((o, &fp), &f0) in jv.iter_mut().zip(&sc.fp).zip(&sc.f0) {
            *o = (fp - f0) / h;
        }
    }

    /// Initial step estimate (diffsol's algorithm, probe clamped to `span`).
    fn estimate_h0(
        &self,
        t0: f64,
        y0: &[f64],
        f0: &[f64],
        span: f64,
        tol: Tolerances,
        order: usize,
    ) -> f64 {
        let d0 = wrms(y0.iter().map(|&v| (v, v)), tol);
        let d1 = wrms(f0.iter().zip(y0).map(|(&f, &v)| (f, v)), tol);
        let ha = if d0 < 1e-5 || d1 < 1e-5 {
            1e-6
        } else {
            0.01 * d0 / d1
        };
        let ha = ha.min(span);
        let mut sc = self.scratch.borrow_mut();
        let sc = &mut *sc;
        for ((p, &yi), &fi) in sc.yp.iter_mut().zip(y0).zip(f0) {
            *p = yi + ha * fi;
        }
        self.eval(t0 + ha, &sc.yp, &mut sc.fp);
        let df = sc.fp.iter().zip(f0).map(|(&f1, &f0)| f1 - f0);
        let d2 = wrms(df.zip(y0.iter().copied()), tol) / ha;
        let dmax = d1.max(d2);
        let h1 = if dmax < 1e-15 {
            (ha * 1e-3).max(1e-6)
        } else {
            (0.01 / dmax).powf(1.0 / (1.0 + order as f64))
        };
        (100.0 * ha).min(h1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const ALL: [Method; 4] = [
        Method::Bdf,
        Method::TrBdf2,
        Method::Esdirk34,
        Method::Tsit45,
    ];

    fn opts(method: Method, rtol: f64, atol: f64) -> SolverOptions {
        SolverOptions::new(method, Tolerances::new(rtol, atol).unwrap())
    }

    /// Bound on the tolerance-scaled global error (see [`scaled_err`]), about
    /// 2.5x the worst value measured over these tests. TR-BDF2 is second
    /// order, so with per-step error control its global error grows like
    /// `tol^(2/3)` and exceeds `tol` the most (measured up to 38x at
    /// rtol = 1e-8). Measured maxima: Bdf 1.3, Esdirk34 7.5, Tsit45 6.4.
    fn bound(method: Method) -> f64 {
        match method {
            Method::Bdf => 5.0,
            Method::TrBdf2 => 100.0,
            Method::Esdirk34 | Method::Tsit45 => 20.0,
        }
    }

    /// `y1' = -y1 + u`, `y2' = -1000 (y2 - y1)`: eigenvalues −1 and −1000; the
    /// second state is a fast first-order filter of the first.
    struct StiffLinear {
        u: f64,
    }

    impl OdeSystem for StiffLinear {
        fn dim(&self) -> usize {
            2
        }
        fn rhs(&self, _t: f64, y: &[f64], dy: &mut [f64]) {
            dy[0] = -y[0] + self.u;
            dy[1] = -1000.0 * (y[1] - y[0]);
        }
    }

    /// Exact solution of [`StiffLinear`] a time `s` after a segment start at
    /// `(y1s, y2s)`: `y1 = u + b e^{-s}`,
    /// `y2 = u + (1000/999) b e^{-s} + c e^{-1000 s}`.
    fn stiff_exact(u: f64, y1s: f64, y2s: f64, s: f64) -> [f64; 2] {
        let b = y1s - u;
        let r = 1000.0 / 999.0;
        let c = y2s - u - r * b;
        [
            u + b * (-s).exp(),
            u + r * b * (-s).exp() + c * (-1000.0 * s).exp(),
        ]
    }

    /// Max over components of `|got - exact| / (rtol * scale + atol)`, where
    /// `scale` is the largest magnitude of that component over the trajectory
    /// (global error is controlled relative to the solution's size, not to
    /// its current, possibly decayed, value).
    fn scaled_err(got: &[f64], exact: &[f64], scale: &[f64], tol: Tolerances) -> f64 {
        got.iter()
            .zip(exact)
            .zip(scale)
            .map(|((g, e), s)| (g - e).abs() / (tol.rtol * s + tol.atol))
            .fold(0.0, f64::max)
    }

    const STIFF_TIMES: [f64; 10] = [0.0, 1e-3, 5e-3, 0.01, 0.1, 0.5, 1.0, 2.0, 5.0, 10.0];

    /// Integrates the stiff test over [0, 10] from (1, 0); returns the stats
    /// and the worst scaled error over `STIFF_TIMES`.
    fn run_stiff(method: Method, rtol: f64, atol: f64) -> (SegmentStats, f64) {
        let o = opts(method, rtol, atol);
        let sys = StiffLinear { u: 0.0 };
        let mut y = [1.0, 0.0];
        let mut worst: f64 = 0.0;
        let mut count = 0;
        // |y1| <= 1 and |y2| <= 1000/999 on the trajectory.
        let scale = [1.0, 1.0];
        let stats = integrate_segment(&sys, &o, 0.0, 10.0, &mut y, &STIFF_TIMES, |t, yt| {
            let ex = stiff_exact(0.0, 1.0, 0.0, t);
            worst = worst.max(scaled_err(yt, &ex, &scale, o.tol));
            count += 1;
        })
        .unwrap();
        assert_eq!(count, STIFF_TIMES.len());
        let ex = stiff_exact(0.0, 1.0, 0.0, 10.0);
        assert!(scaled_err(&y, &ex, &scale, o.tol) <= worst);
        (stats, worst)
    }

    #[test]
    fn stiff_linear_meets_tolerance_every_method() {
        let mut stats = Vec::new();
        for method in ALL {
            let (s, worst) = run_stiff(method, 1e-6, 1e-9);
            println!("stiff rtol=1e-6 atol=1e-9 {method:?}: worst scaled error {worst:.2}, {s:?}");
            // Measured: Bdf 0.76, TrBdf2 5.1, Esdirk34 2.4, Tsit45 0.55.
            assert!(worst < bound(method), "{method:?}: scaled error {worst}");
            assert!(s.steps > 0 && s.rhs_evals > s.steps, "{method:?}: {s:?}");
            if method == Method::Tsit45 {
                assert_eq!((s.jacobian_evals, s.linear_solver_setups), (0, 0));
            } else {
                assert!(
                    s.jacobian_evals > 0 && s.linear_solver_setups > 0,
                    "{method:?}: {s:?}"
                );
            }
            stats.push(s);
        }
        // The explicit method is stability-limited by the pole at -1000.
        assert!(stats[3].steps > 10 * stats[0].steps, "{stats:?}");
    }

    #[test]
    fn explicit_step_count_is_set_by_stiffness_not_tolerance() {
        let (bdf_loose, _) = run_stiff(Method::Bdf, 1e-3, 1e-6);
        let (bdf_tight, _) = run_stiff(Method::Bdf, 1e-6, 1e-9);
        let (rk_loose, _) = run_stiff(Method::Tsit45, 1e-3, 1e-6);
        let (rk_tight, _) = run_stiff(Method::Tsit45, 1e-6, 1e-9);
        println!("stiff rtol=1e-3 atol=1e-6 Bdf: {bdf_loose:?}");
        println!("stiff rtol=1e-3 atol=1e-6 Tsit45: {rk_loose:?}");
        // BDF follows the accuracy requirement ...
        assert!(
            2 * bdf_loose.steps < bdf_tight.steps,
            "{bdf_loose:?} {bdf_tight:?}"
        );
        // ... Tsit45 needs about span * 1000 / 3.5 steps whatever the tolerance.
        assert!(rk_loose.steps > 2000, "{rk_loose:?}");
        assert!(
            (rk_tight.steps as f64) < 1.5 * rk_loose.steps as f64,
            "{rk_loose:?} {rk_tight:?}"
        );
    }

    /// Max abs error of `y' = -y`, `y(0) = 1` over [0, 5] at a few times.
    fn decay_error(method: Method, rtol: f64, atol: f64) -> f64 {
        let sys = FnSystem::new(1, |_t: f64, y: &[f64], dy: &mut [f64]| dy[0] = -y[0]);
        let mut y = [1.0];
        let mut worst: f64 = 0.0;
        integrate_segment(
            &sys,
            &opts(method, rtol, atol),
            0.0,
            5.0,
            &mut y,
            &[0.3, 1.0, 2.5, 4.0, 5.0],
            |t, yt| worst = worst.max((yt[0] - (-t).exp()).abs()),
        )
        .unwrap();
        worst
    }

    #[test]
    fn error_shrinks_when_tolerance_tightens() {
        for method in ALL {
            let coarse = decay_error(method, 1e-6, 1e-9);
            let fine = decay_error(method, 1e-9, 1e-12);
            println!("decay {method:?}: error {coarse:.2e} at rtol 1e-6, {fine:.2e} at rtol 1e-9");
            // 1000x tighter tolerances. With per-step error control an
            // order-p method gains about 1000^(p/(p+1)): TR-BDF2 (p = 2) 100,
            // ESDIRK34 (p = 3) 178. Measured: Bdf 537, TrBdf2 98, Esdirk34
            // 170, Tsit45 2800; asserted with a factor 2 margin.
            let gain = match method {
                Method::TrBdf2 => 50.0,
                Method::Esdirk34 => 85.0,
                Method::Bdf | Method::Tsit45 => 250.0,
            };
            assert!(fine * gain < coarse, "{method:?}: {coarse:e} -> {fine:e}");
            assert!(coarse < 1e-5, "{method:?}: {coarse:e}");
        }
    }

    /// `y' = 1 - dz(y)` with a dead zone of half-width 1/2, and
    /// `z' = -sat(z)` with saturation at ±1.
    struct DeadZoneSat;

    fn dead_zone(x: f64, d: f64) -> f64 {
        if x > d {
            x - d
        } else if x < -d {
            x + d
        } else {
            0.0
        }
    }

    impl OdeSystem for DeadZoneSat {
        fn dim(&self) -> usize {
            2
        }
        fn rhs(&self, _t: f64, y: &[f64], dy: &mut [f64]) {
            dy[0] = 1.0 - dead_zone(y[0], 0.5);
            dy[1] = -y[1].clamp(-1.0, 1.0);
        }
    }

    /// From `(0, 3)`: `y = t` until it leaves the dead zone at t = 1/2, then
    /// `1.5 - e^{-(t - 1/2)}`; `z = 3 - t` until it leaves the saturation at
    /// t = 2, then `e^{-(t - 2)}`.
    fn dead_zone_exact(t: f64) -> [f64; 2] {
        let y = if t <= 0.5 {
            t
        } else {
            1.5 - (-(t - 0.5)).exp()
        };
        let z = if t <= 2.0 {
            3.0 - t
        } else {
            (-(t - 2.0)).exp()
        };
        [y, z]
    }

    #[test]
    fn piecewise_linear_rhs_matches_exact_solution() {
        let times = [0.25, 0.5, 0.75, 1.0, 1.9, 2.0, 2.1, 3.0, 4.0, 6.0];
        for method in ALL {
            let o = opts(method, 1e-8, 1e-10);
            let mut y = [0.0, 3.0];
            let mut worst: f64 = 0.0;
            let s = integrate_segment(&DeadZoneSat, &o, 0.0, 6.0, &mut y, &times, |t, yt| {
                let e = scaled_err(yt, &dead_zone_exact(t), &[1.5, 3.0], o.tol);
                worst = worst.max(e);
            })
            .unwrap();
            println!("dead zone {method:?}: worst scaled error {worst:.2}, {s:?}");
            // The kinks at t = 0.5 and 2 are handled by the error control
            // alone (rejected steps); measured: Bdf 1.3, TrBdf2 38.
            assert!(worst < bound(method), "{method:?}: {worst}");
            let e = scaled_err(&y, &dead_zone_exact(6.0), &[1.5, 3.0], o.tol);
            assert!(e < bound(method), "{method:?}: {e}");
        }
    }

    /// `y' = -y`, recording the largest time the rhs was evaluated at and the
    /// largest forward jump of that running maximum.
    struct Probe {
        t_max: Cell<f64>,
        jump_max: Cell<f64>,
    }

    impl Probe {
        fn new(t0: f64) -> Self {
            Self {
                t_max: Cell::new(t0),
                jump_max: Cell::new(0.0),
            }
        }
    }

    impl OdeSystem for Probe {
        fn dim(&self) -> usize {
            1
        }
        fn rhs(&self, t: f64, y: &[f64], dy: &mut [f64]) {
            if t > self.t_max.get() {
                self.jump_max
                    .set(self.jump_max.get().max(t - self.t_max.get()));
                self.t_max.set(t);
            }
            dy[0] = -y[0];
        }
    }

    #[test]
    fn output_times_are_honoured_exactly() {
        let (t0, t1) = (0.7, 3.2);
        let req = [
            0.7,
            0.7,
            0.9,
            1.0 / 3.0 + 1.0,
            1.5,
            1.5,
            2.0,
            3.0,
            3.2 - 1e-13,
            3.2,
        ];
        for method in ALL {
            let sys = Probe::new(t0);
            let mut y = [2.0];
            let mut got: Vec<(f64, f64)> = Vec::new();
            integrate_segment(
                &sys,
                &opts(method, 1e-8, 1e-10),
                t0,
                t1,
                &mut y,
                &req,
                |t, yt| got.push((t, yt[0])),
            )
            .unwrap();
            let times: Vec<f64> = got.iter().map(|p| p.0).collect();
            assert_eq!(times, req, "{method:?}");
            assert_eq!(got[0].1, 2.0, "{method:?}: y(t0) is the initial state");
            // y(t1) is the final state, bit for bit.
            assert_eq!(got.last().unwrap().1, y[0], "{method:?}");
            for &(t, v) in &got {
                let exact = 2.0 * (-(t - t0)).exp();
                let e = scaled_err(
                    &[v],
                    &[exact],
                    &[2.0],
                    Tolerances::new(1e-8, 1e-10).unwrap(),
                );
                assert!(e < bound(method), "{method:?}: y({t}) = {v}, exact {exact}");
            }
            // Never stepped (or probed) beyond t1, up to the last ulp.
            assert!(
                sys.t_max.get() <= t1 * (1.0 + 4.0 * f64::EPSILON),
                "{method:?}"
            );
            assert!(
                sys.t_max.get() >= t1 * (1.0 - 4.0 * f64::EPSILON),
                "{method:?}"
            );
        }
    }

    #[test]
    fn no_output_times_and_short_segment() {
        for method in ALL {
            let sys = Probe::new(5.0);
            let mut y = [1.0];
            // A segment much shorter than the natural first step.
            let s = integrate_segment(
                &sys,
                &opts(method, 1e-6, 1e-9),
                5.0,
                5.0 + 1e-7,
                &mut y,
                &[],
                |_, _| panic!("no outputs requested"),
            )
            .unwrap();
            assert!(
                (y[0] - (-1e-7f64).exp()).abs() < 1e-12,
                "{method:?}: {}",
                y[0]
            );
            assert!(sys.t_max.get() <= 5.0 + 1e-7 + 1e-14, "{method:?}");
            assert!(s.steps >= 1);
        }
    }

    #[test]
    fn max_step_bounds_the_step() {
        for method in ALL {
            let max_step = 0.1;
            let mut o = opts(method, 1e-3, 1e-6);
            o.max_step = Some(max_step);
            let sys = Probe::new(0.0);
            let mut y = [1.0];
            let s = integrate_segment(&sys, &o, 0.0, 2.0, &mut y, &[], |_, _| {}).unwrap();
            assert!(s.steps >= 20, "{method:?}: {s:?}");
            assert!(
                sys.jump_max.get() <= max_step * (1.0 + 1e-9),
                "{method:?}: {}",
                sys.jump_max.get()
            );
            assert!((y[0] - (-2.0f64).exp()).abs() < 1e-3, "{method:?}");
            // Without the bound the steps are longer.
            let free = Probe::new(0.0);
            let mut y = [1.0];
            let o = opts(method, 1e-3, 1e-6);
            integrate_segment(&free, &o, 0.0, 2.0, &mut y, &[], |_, _| {}).unwrap();
            assert!(free.jump_max.get() > max_step, "{method:?}");
        }
    }

    #[test]
    fn h0_is_used_and_clamped() {
        let sys = Probe::new(0.0);
        let mut o = opts(Method::Tsit45, 1e-6, 1e-9);
        o.h0 = Some(1e-3);
        let mut y = [1.0];
        integrate_segment(&sys, &o, 0.0, 1.0, &mut y, &[], |_, _| {}).unwrap();
        assert!((y[0] - (-1.0f64).exp()).abs() < 1e-6);
        // The first step's stages lie within [0, h0].
        let sys = Probe::new(0.0);
        o.max_steps = 1;
        o.h0 = Some(1e-3);
        let r = integrate_segment(&sys, &o, 0.0, 1.0, &mut [1.0], &[], |_, _| {});
        assert!(matches!(r, Err(IntegrateError::Solver { .. })), "{r:?}");
        assert!(
            sys.t_max.get() <= 1e-3 * (1.0 + 1e-12),
            "{}",
            sys.t_max.get()
        );
    }

    #[test]
    fn segments_with_state_reset() {
        // u = 0 on [0, 1), the filter state is reset to 0 at t = 1, and u = 1
        // on [1, 3]; the caller stops at the discontinuity.
        for method in ALL {
            let o = opts(method, 1e-7, 1e-10);
            let mut y = [1.0, 0.0];
            let mut total = SegmentStats::default();
            total += integrate_segment(
                &StiffLinear { u: 0.0 },
                &o,
                0.0,
                1.0,
                &mut y,
                &[],
                |_, _| {},
            )
            .unwrap();
            let y1 = stiff_exact(0.0, 1.0, 0.0, 1.0);
            assert!(
                scaled_err(&y, &y1, &[1.0, 1.0], o.tol) < bound(method),
                "{method:?}"
            );
            y[1] = 0.0;
            let y1s = y[0];
            let mut worst: f64 = 0.0;
            total += integrate_segment(
                &StiffLinear { u: 1.0 },
                &o,
                1.0,
                3.0,
                &mut y,
                &[1.0, 1.001, 1.5, 3.0],
                |t, yt| {
                    let ex = stiff_exact(1.0, y1s, 0.0, t - 1.0);
                    worst = worst.max(scaled_err(yt, &ex, &[1.0, 1.0], o.tol));
                },
            )
            .unwrap();
            assert!(worst < bound(method), "{method:?}: {worst}");
            assert!(total.steps > 0);
        }
    }

    #[test]
    fn ten_state_chain_methods_agree() {
        // y0' = 1 - y0, y_i' = k_i (y_{i-1} - y_i), k_i from 1 to 1000 (log-spaced).
        let k: Vec<f64> = (0..10).map(|i| 10f64.powf(3.0 * i as f64 / 9.0)).collect();
        let sys = FnSystem::new(10, move |_t: f64, y: &[f64], dy: &mut [f64]| {
            dy[0] = k[0] * (1.0 - y[0]);
            for i in 1..10 {
                dy[i] = k[i] * (y[i - 1] - y[i]);
            }
        });
        let mut reference = [0.0; 10];
        integrate_segment(
            &sys,
            &opts(Method::Esdirk34, 1e-11, 1e-14),
            0.0,
            5.0,
            &mut reference,
            &[],
            |_, _| {},
        )
        .unwrap();
        for method in ALL {
            let o = opts(method, 1e-6, 1e-9);
            let mut y = [0.0; 10];
            let s = integrate_segment(&sys, &o, 0.0, 5.0, &mut y, &[], |_, _| {}).unwrap();
            let e = scaled_err(&y, &reference, &[1.0; 10], o.tol);
            println!("chain {method:?}: scaled error {e:.2}, {s:?}");
            assert!(e < bound(method), "{method:?}: {e}");
            if method != Method::Tsit45 {
                // A dense FD Jacobian costs at most dim + 1 = 11 rhs calls.
                assert!(s.jacobian_evals >= 1);
            }
        }
    }

    #[test]
    fn invalid_tolerance_names_field_and_value() {
        let cases = [
            (0.0, 1e-9, "rtol", 0.0),
            (-1e-6, 1e-9, "rtol", -1e-6),
            (f64::INFINITY, 1e-9, "rtol", f64::INFINITY),
            (1e-6, 0.0, "atol", 0.0),
            (1e-6, -2.0, "atol", -2.0),
        ];
        for (rtol, atol, field, value) in cases {
            let expected = IntegrateError::InvalidTolerance { field, value };
            assert_eq!(Tolerances::new(rtol, atol), Err(expected.clone()));
            let o = SolverOptions {
                tol: Tolerances { rtol, atol },
                ..SolverOptions::default()
            };
            let r = integrate_segment(
                &StiffLinear { u: 0.0 },
                &o,
                0.0,
                1.0,
                &mut [1.0, 0.0],
                &[],
                |_, _| {},
            );
            assert_eq!(r, Err(expected.clone()));
            let msg = expected.to_string();
            assert!(
                msg.contains(field) && msg.contains(&value.to_string()),
                "{msg}"
            );
        }
        // NaN is not equal to itself: match on the fields.
        match Tolerances::new(1e-6, f64::NAN) {
            Err(IntegrateError::InvalidTolerance {
                field: "atol",
                value,
            }) => assert!(value.is_nan()),
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn invalid_span_options_outputs_and_dimension() {
        let o = SolverOptions::default();
        let sys = StiffLinear { u: 0.0 };
        let run = |t0: f64, t1: f64, y: &mut [f64], out: &[f64], o: &SolverOptions| {
            integrate_segment(&sys, o, t0, t1, y, out, |_, _| {})
        };
        for (t0, t1) in [(1.0, 1.0), (2.0, 1.0), (0.0, f64::INFINITY)] {
            assert_eq!(
                run(t0, t1, &mut [1.0, 0.0], &[], &o),
                Err(IntegrateError::InvalidSpan { t0, t1 })
            );
        }
        assert!(matches!(
            run(0.0, f64::NAN, &mut [1.0, 0.0], &[], &o),
            Err(IntegrateError::InvalidSpan { .. })
        ));
        let mut y = [1.0, 0.0];
        assert_eq!(
            run(0.0, 1.0, &mut y, &[0.5, 0.4], &o),
            Err(IntegrateError::InvalidOutputTime {
                index: 1,
                time: 0.4
            })
        );
        assert_eq!(
            run(0.0, 1.0, &mut y, &[-0.1], &o),
            Err(IntegrateError::InvalidOutputTime {
                index: 0,
                time: -0.1
            })
        );
        assert_eq!(
            run(0.0, 1.0, &mut y, &[1.0 + 1e-9], &o),
            Err(IntegrateError::InvalidOutputTime {
                index: 0,
                time: 1.0 + 1e-9
            })
        );
        assert_eq!(
            run(0.0, 1.0, &mut [1.0], &[], &o),
            Err(IntegrateError::DimensionMismatch {
                expected: 2,
                found: 1
            })
        );
        let bad = SolverOptions {
            max_step: Some(0.0),
            ..o
        };
        assert_eq!(
            run(0.0, 1.0, &mut y, &[], &bad),
            Err(IntegrateError::InvalidOption {
                field: "max_step",
                value: 0.0
            })
        );
        let bad = SolverOptions {
            h0: Some(-1.0),
            ..o
        };
        assert_eq!(
            run(0.0, 1.0, &mut y, &[], &bad),
            Err(IntegrateError::InvalidOption {
                field: "h0",
                value: -1.0
            })
        );
        let bad = SolverOptions { max_steps: 0, ..o };
        assert_eq!(
            run(0.0, 1.0, &mut y, &[], &bad),
            Err(IntegrateError::InvalidOption {
                field: "max_steps",
                value: 0.0
            })
        );
        assert_eq!(y, [1.0, 0.0], "y untouched on error");
        assert_eq!(
            run(0.0, 1.0, &mut [f64::NAN, 0.0], &[], &o),
            Err(IntegrateError::NonFiniteState { time: 0.0 })
        );
    }

    #[test]
    fn too_many_steps_is_a_solver_error() {
        let o = SolverOptions {
            max_steps: 10,
            ..opts(Method::Tsit45, 1e-6, 1e-9)
        };
        let mut y = [1.0, 0.0];
        match integrate_segment(
            &StiffLinear { u: 0.0 },
            &o,
            0.0,
            10.0,
            &mut y,
            &[],
            |_, _| {},
        ) {
            Err(IntegrateError::Solver { time, message }) => {
                assert!(time > 0.0 && time < 10.0, "{time}");
                assert!(!message.is_empty());
            }
            other => panic!("{other:?}"),
        }
        assert_eq!(y, [1.0, 0.0]);
    }

    #[test]
    fn nan_rhs_is_an_error_not_a_panic() {
        // NaN from a time onwards.
        let late_nan = FnSystem::new(2, |t: f64, y: &[f64], dy: &mut [f64]| {
            dy[0] = if t > 0.3 { f64::NAN } else { -y[0] };
            dy[1] = -1000.0 * (y[1] - y[0]);
        });
        // NaN once the state leaves the domain of sqrt: y reaches 0 at
        // t = 1 - ln 2 = 0.31 and is pushed below it.
        let sqrt_nan = FnSystem::new(1, |_t: f64, y: &[f64], dy: &mut [f64]| {
            dy[0] = -1.0 - y[0].sqrt();
        });
        for method in ALL {
            let mut y = [1.0, 0.0];
            let mut outs = 0;
            let r = integrate_segment(
                &late_nan,
                &opts(method, 1e-6, 1e-9),
                0.0,
                1.0,
                &mut y,
                &[0.1, 0.9],
                |_, _| outs += 1,
            );
            match r {
                Err(IntegrateError::NonFiniteState { time }) => {
                    assert!(time > 0.3 && time <= 1.0, "{method:?}: {time}")
                }
                other => panic!("{method:?}: {other:?}"),
            }
            assert_eq!(
                outs, 1,
                "{method:?}: the output before the failure was delivered"
            );
            assert_eq!(y, [1.0, 0.0], "{method:?}: y untouched on error");

            let mut y = [1.0];
            let r = integrate_segment(
                &sqrt_nan,
                &opts(method, 1e-6, 1e-9),
                0.0,
                2.0,
                &mut y,
                &[],
                |_, _| {},
            );
            match r {
                Err(IntegrateError::NonFiniteState { time }) => {
                    assert!(time > 0.25 && time <= 2.0, "{method:?}: {time}")
                }
                Err(IntegrateError::Solver { .. }) => {}
                other => panic!("{method:?}: {other:?}"),
            }
        }
    }

    #[test]
    fn fd_jacobian_vector_product() {
        // f(y) = (y0^2 y1, sin(y1) + 1e3 y0, -y2^3), J v exact.
        let sys = FnSystem::new(3, |_t: f64, y: &[f64], dy: &mut [f64]| {
            dy[0] = y[0] * y[0] * y[1];
            dy[1] = y[1].sin() + 1e3 * y[0];
            dy[2] = -y[2].powi(3);
        });
        let ctx = RhsContext::new(&sys, 3);
        let y = [1.5, -0.3, 40.0];
        let jac = |v: &[f64]| {
            [
                2.0 * y[0] * y[1] * v[0] + y[0] * y[0] * v[1],
                1e3 * v[0] + y[1].cos() * v[1],
                -3.0 * y[2] * y[2] * v[2],
            ]
        };
        let mut jv = [0.0; 3];
        // Unit vectors (dense Jacobian columns): ~sqrt(eps) accuracy. A
        // general direction mixing scales is less accurate (rounding in the
        // small components), as for any single directional difference.
        for (v, rel) in [
            ([1.0, 0.0, 0.0], 1e-6),
            ([0.0, 1.0, 0.0], 1e-6),
            ([0.0, 0.0, 1.0], 1e-6),
            ([0.3, -2.0, 1e-3], 1e-4),
        ] {
            ctx.jvp(0.0, &y, &v, &mut jv);
            for (a, b) in jv.iter().zip(jac(&v)) {
                assert!(
                    (a - b).abs() <= rel * (1.0 + b.abs()),
                    "v={v:?}: {a} vs {b}"
                );
            }
        }
        // f(y) is evaluated once for the four products at the same point.
        assert_eq!(ctx.evals.get(), 5);
        ctx.jvp(0.0, &y, &[0.0; 3], &mut jv);
        assert_eq!(jv, [0.0; 3]);
        assert_eq!(ctx.evals.get(), 5);
    }

    #[test]
    fn zero_dimensional_system() {
        let sys = FnSystem::new(0, |_t: f64, _y: &[f64], _dy: &mut [f64]| {});
        let mut n = 0;
        let s = integrate_segment(
            &sys,
            &SolverOptions::default(),
            0.0,
            1.0,
            &mut [],
            &[0.0, 1.0],
            |_, y| {
                assert!(y.is_empty());
                n += 1;
            },
        )
        .unwrap();
        assert_eq!((n, s), (2, SegmentStats::default()));
    }
}
