//! Running a scenario with a controller: the plant and the controller's states integrated as
//! one ODE (continuous), or the plant integrated between samples of the controller's sampled-data
//! face (zero-order hold). Every controller, the paper's and the baselines, runs through the same
//! two loops ([`run_controller`]); [`run`] runs the scenario's own (`simulation.controller`).

use dzctl_core::{Drive, FilterPolicy, Inputs, Mode, ParamError};
use rand::SeedableRng;
use rand_distr::{Distribution, Normal};

use crate::command::PreparedCommand;
use crate::controller::{self, CoreSignals, SimController};
use crate::integrate::{integrate_segment, IntegrateError, OdeSystem, SegmentStats, SolverOptions};
use crate::plant::{rk4_held, true_deltas, Plant, MAX_PLANT_STATES};
use crate::record::{Columns, Row, Sink};
use crate::scenario::{Scenario, ScenarioError, StartPolicy};

/// What a run reports besides its rows.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RunSummary {
    /// Time the loop closed.
    pub t_close: f64,
    /// Integrator work, summed over segments (continuous runs).
    pub stats: SegmentStats,
    /// Number of integration segments (continuous) or controller samples (sampled).
    pub segments: usize,
    /// Rows sent to the sink.
    pub rows: usize,
    /// Sample time of a sampled-data run.
    pub sample_time: Option<f64>,
    /// Faulty controller samples (sampled runs).
    pub faults: usize,
}

/// A run that could not finish.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum RunError {
    /// The integrator failed in the segment starting at `t0`.
    #[error("integration failed in the segment from t = {t0}: {source}")]
    Integrate {
        /// Start of the failing segment.
        t0: f64,
        /// The integrator's error.
        #[source]
        source: IntegrateError,
    },
    /// The controller could not be built.
    #[error("controller: {0}")]
    Controller(#[from] ParamError),
    /// The scenario's controller (`simulation.controller`) has no valid table.
    #[error("{0}")]
    Scenario(#[from] ScenarioError),
    /// A controller declares more own signals than a row holds.
    #[error(
        "the {controller} controller declares {count} own signals; a run records at most {max}"
    )]
    TooManySignals {
        /// The controller's name.
        controller: &'static str,
        /// Its number of own signals.
        count: usize,
        /// [`controller::MAX_OWN_SIGNALS`].
        max: usize,
    },
    /// A controller's initial state does not have one value per state name.
    #[error("the {controller} controller has {names} state names but {values} initial values")]
    StateCount {
        /// The controller's name.
        controller: &'static str,
        /// `state_names().len()`.
        names: usize,
        /// `initial_state().len()`.
        values: usize,
    },
    /// A plant state or a recorded signal became non-finite: the run diverged.
    #[error("the run diverged at t = {t}: {what} = {value} is not finite")]
    NonFinite {
        /// Time of the first non-finite value.
        t: f64,
        /// Its column.
        what: &'static str,
        /// The value.
        value: f64,
    },
}

/// Runs a scenario with its controller (`simulation.controller`, the paper's by default):
/// sampled-data when `simulation.sample_time` is set, continuous otherwise.
///
/// # Errors
/// [`RunError`] when the controller cannot be built, the integrator fails or the run diverges.
pub fn run(sc: &Scenario, sink: &mut dyn Sink) -> Result<RunSummary, RunError> {
    let ctrl = controller::build(sc, sc.simulation().controller)?;
    run_controller(sc, ctrl.as_ref(), sink)
}

/// Runs a scenario with the controller `ctrl` (the paper's, a baseline, or a library user's
/// [`SimController`]): sampled-data when `simulation.sample_time` is set, continuous otherwise.
/// The plant, command, open-loop phase, start policy, sensor noise and limits are the
/// scenario's, whatever the controller; the sink first gets the run's [`Columns`]
/// ([`Sink::begin`]), then the rows.
///
/// # Errors
/// [`RunError`] when the integrator fails, the controller cannot be built or the run diverges.
pub fn run_controller(
    sc: &Scenario,
    ctrl: &dyn SimController,
    sink: &mut dyn Sink,
) -> Result<RunSummary, RunError> {
    match sc.simulation().sample_time {
        Some(ts) => run_sampled(sc, ctrl, ts, sink),
        None => run_continuous(sc, ctrl, sink),
    }
}

/// The largest float below `b` (`b` itself for 0 and non-finite `b`).
fn just_below(b: f64) -> f64 {
    if b.is_finite() && b > 0.0 {
        f64::from_bits(b.to_bits() - 1)
    } else {
        b
    }
}

/// Plant + controller as one ODE.
///
/// Inside one segment `[a, b]` the time-dependent inputs (command, plant forcing) are evaluated at
/// `min(t, b⁻)`, the largest float below `b`: a jump scheduled at `b` belongs to the next segment
/// (its left limit is used up to `b`), so it cannot leak into this one when the solver evaluates
/// the right-hand side at the segment's end.
struct LoopOde<'a> {
    plant: &'a dyn Plant,
    ctrl: &'a dyn SimController,
    cmd: PreparedCommand<'a>,
    drive: Drive,
    n: usize,
    nc: usize,
    /// `b⁻` of the segment (`b` in the last one).
    t_end: f64,
    /// The plant is evaluated at times clamped to `[t_lo, t_hi]` (all times unless it jumps).
    t_lo: f64,
    t_hi: f64,
}

/// Most own signals of a controller.
const MAX_OWN: usize = controller::MAX_OWN_SIGNALS;

impl LoopOde<'_> {
    /// The time of the inputs (`min(t, b⁻)`) and the time of the plant (that, clamped to the
    /// plant's window).
    fn times(&self, t: f64) -> (f64, f64) {
        let t = t.min(self.t_end);
        (t, t.clamp(self.t_lo, self.t_hi))
    }

    /// The controller's inputs at (t, y), the command at `min(t, b⁻)` and the known terms at
    /// the plant's time, and that time.
    fn inputs(&self, t: f64, y: &[f64]) -> (Inputs, f64) {
        let (t, tp) = self.times(t);
        let inputs = Inputs {
            x1: y[0],
            r: self.cmd.eval(t),
            known: self.plant.known(tp, &y[..self.n]),
        };
        (inputs, tp)
    }

    /// The common signals and r at (t, y); the own signals go to `own`, the controller's
    /// derivative to `dc`.
    fn eval(&self, t: f64, y: &[f64], dc: &mut [f64], own: &mut [f64]) -> (CoreSignals, f64) {
        let (inputs, _) = self.inputs(t, y);
        let core = self
            .ctrl
            .evaluate(&y[self.n..self.n + self.nc], &inputs, self.drive, dc, own);
        (core, inputs.r)
    }
}

impl OdeSystem for LoopOde<'_> {
    fn dim(&self) -> usize {
        self.n + self.nc
    }

    fn rhs(&self, t: f64, y: &[f64], dy: &mut [f64]) {
        // inside the segment for a plant that jumps at its ends (identity otherwise)
        let (inputs, tp) = self.inputs(t, y);
        let (plant_dy, ctrl_dy) = dy.split_at_mut(self.n);
        let u = self
            .ctrl
            .derivative(&y[self.n..self.n + self.nc], &inputs, self.drive, ctrl_dy);
        self.plant.derivative(tp, &y[..self.n], u, plant_dy);
    }
}

/// Sorted, de-duplicated breakpoints strictly inside `(0, horizon)`, with `0` and `horizon`.
fn segment_bounds(sc: &Scenario) -> Vec<f64> {
    let horizon = sc.simulation().horizon;
    let mut b: Vec<f64> = sc.command().breakpoints(horizon);
    b.extend(sc.plant().breakpoints(horizon));
    b.push(sc.t_close());
    b.retain(|&t| t > 0.0 && t < horizon);
    b.push(0.0);
    b.push(horizon);
    b.sort_by(f64::total_cmp);
    b.dedup_by(|a, b| (*a - *b).abs() <= 1e-12 * horizon.max(1.0));
    b
}

/// The output grid `k·output_dt` (k = 0, 1, …) up to the horizon, then the horizon itself,
/// generated on demand so that memory does not grow with the horizon.
#[derive(Clone, Copy, Debug)]
struct OutputGrid {
    dt: f64,
    horizon: f64,
    /// Index of the last grid point `k·dt ≤ horizon`.
    n: usize,
    /// The horizon is not on the grid and is appended as point `n + 1`.
    extra: bool,
}

impl OutputGrid {
    fn new(horizon: f64, dt: f64) -> Self {
        let n = (horizon / dt + 1e-9).floor() as usize;
        let extra = horizon - (n as f64 * dt).min(horizon) > 1e-9 * dt;
        Self {
            dt,
            horizon,
            n,
            extra,
        }
    }

    fn len(&self) -> usize {
        self.n + 1 + usize::from(self.extra)
    }

    fn at(&self, k: usize) -> f64 {
        if k > self.n {
            self.horizon
        } else {
            (k as f64 * self.dt).min(self.horizon)
        }
    }
}

/// Output rows per call of the integrator: a segment with more rows is integrated in chunks
/// (8 MiB of output times at most; each chunk restarts the integrator).
const OUTPUT_CHUNK: usize = 1 << 20;

/// The first non-finite plant state, with its name.
fn plant_nonfinite(x: &[f64]) -> Option<(&'static str, f64)> {
    const PLANT: [&str; 4] = ["x1", "x2", "x3", "x4"];
    x.iter()
        .enumerate()
        .find(|(_, v)| !v.is_finite())
        .map(|(i, &v)| (PLANT.get(i).copied().unwrap_or("plant state"), v))
}

/// What a row has besides the controller's signals, computed by the run: the plant's true δ1, δ2,
/// −f_1a and extras, and the check that the row is finite.
struct Emitter<'a> {
    plant: &'a dyn Plant,
    a_2: f64,
    b_m: f64,
    own_names: &'a [&'static str],
    /// One entry per [`Plant::extra_names`], allocated once per run.
    extras: Vec<f64>,
}

/// One row's controller side, as the loops produce it.
struct RowIn<'a> {
    t: f64,
    x: &'a [f64],
    r: f64,
    core: CoreSignals,
    own: &'a [f64],
    closed: bool,
    faults: usize,
    faulty: bool,
}

impl Emitter<'_> {
    /// Sends one row.
    ///
    /// # Errors
    /// [`RunError::NonFinite`] when a plant state, an own signal, `y_d`, `u_nc` or `u` of the row
    /// is not finite (the row is still sent, so that a recording shows where the run diverged).
    /// At a faulty sample only the plant state and the applied input are checked: the guarded
    /// output flags its other signals.
    fn emit(&mut self, sink: &mut dyn Sink, row: &RowIn<'_>) -> Result<(), RunError> {
        let (t, x, u) = (row.t, row.x, row.core.u);
        let (delta1, delta2) = true_deltas(self.plant, t, x, u, self.a_2, self.b_m);
        self.plant.extra_values(t, x, &mut self.extras);
        sink.record(&Row {
            t,
            x,
            r: row.r,
            core: row.core,
            own: row.own,
            delta1,
            delta2,
            neg_f1a: -self.plant.known(t, x).f_1a,
            extras: &self.extras,
            closed: row.closed,
            faults: row.faults,
            faulty: row.faulty,
        });
        // the common case first: everything finite
        let finite = x.iter().all(|v| v.is_finite())
            && u.is_finite()
            && (row.faulty
                || (row.own.iter().all(|v| v.is_finite())
                    && row.core.u_nc.is_finite()
                    && row.core.y_d.is_none_or(f64::is_finite)));
        if finite {
            return Ok(());
        }
        let bad = plant_nonfinite(x).or_else(|| {
            let u = [("u", u)].into_iter();
            if row.faulty {
                return u.into_iter().find(|(_, v)| !v.is_finite());
            }
            let own = self.own_names.iter().copied().zip(row.own.iter().copied());
            let core = [
                ("y_d", row.core.y_d.unwrap_or(0.0)),
                ("u_nc", row.core.u_nc),
            ];
            own.chain(core).chain(u).find(|(_, v)| !v.is_finite())
        });
        match bad {
            Some((what, value)) => Err(RunError::NonFinite { t, what, value }),
            None => Ok(()),
        }
    }
}

/// The run's columns, sent to the sink, and the emitter of its rows.
fn begin<'a>(
    sc: &'a Scenario,
    ctrl: &'a dyn SimController,
    sink: &mut dyn Sink,
) -> Result<(Emitter<'a>, usize), RunError> {
    let plant = sc.plant();
    let k_own = ctrl.signal_names().len();
    if k_own > MAX_OWN {
        return Err(RunError::TooManySignals {
            controller: ctrl.name(),
            count: k_own,
            max: MAX_OWN,
        });
    }
    let values = ctrl.initial_state().len();
    if values != ctrl.n_states() {
        return Err(RunError::StateCount {
            controller: ctrl.name(),
            names: ctrl.n_states(),
            values,
        });
    }
    sink.begin(&Columns::new(plant, ctrl));
    let em = Emitter {
        plant,
        a_2: sc.params().a_2,
        b_m: sc.params().b_m,
        own_names: ctrl.signal_names(),
        extras: vec![0.0; plant.extra_names().len()],
    };
    Ok((em, k_own))
}

/// The open-loop drive and what the filters do meanwhile.
fn open_loop_drive(sc: &Scenario) -> Drive {
    Drive::Manual {
        u: sc.open_loop().u,
        filters: controller::manual_filters(sc),
    }
}

/// Continuous-time run: plant and controller as one ODE, integrated segment by segment,
/// stopping at the loop closure, at every step of the command and at every kink of the plant's
/// forcing.
///
/// # Errors
/// [`RunError::Integrate`] when a segment fails, [`RunError::NonFinite`] when the run diverges.
pub fn run_continuous(
    sc: &Scenario,
    ctrl: &dyn SimController,
    sink: &mut dyn Sink,
) -> Result<RunSummary, RunError> {
    run_continuous_chunked(sc, ctrl, sink, OUTPUT_CHUNK)
}

/// [`run_continuous`] with at most `chunk` output rows per integrator call.
///
/// Rows: the output grid `k·output_dt` (from integer indices) and the horizon. A grid time within
/// `1e-9·output_dt` of a breakpoint (a command step, the loop closure, a kink of the plant's
/// forcing) is taken to be that breakpoint, and a row at a breakpoint is the value *after* the
/// jump: it is emitted by the segment that starts there, after the loop closure's bumpless start
/// (right-continuous signals, as `r(t)` itself is).
fn run_continuous_chunked(
    sc: &Scenario,
    ctrl: &dyn SimController,
    sink: &mut dyn Sink,
    chunk: usize,
) -> Result<RunSummary, RunError> {
    let (mut em, k_own) = begin(sc, ctrl, sink)?;
    let plant = sc.plant();
    let n = plant.dim();
    let nc = ctrl.n_states();
    let t_close = sc.t_close();
    let mut y = vec![0.0; n + nc];
    y[..n].copy_from_slice(&plant.initial_state()[..n]);
    y[n..].copy_from_slice(&ctrl.initial_state());
    let sim = &sc.simulation();
    let cmd = sc.command().prepare();
    let opts = SolverOptions::new(sim.method.into(), sc.tol());
    let bounds = segment_bounds(sc);
    let grid = OutputGrid::new(sim.horizon, sim.output_dt);
    let snap = 1e-9 * sim.output_dt;
    let wants_rows = sink.wants_rows();
    let mut times = Vec::with_capacity(grid.len().min(chunk));
    let mut summary = RunSummary {
        t_close,
        ..RunSummary::default()
    };
    let mut dc = vec![0.0; nc];
    let mut own = [0.0; MAX_OWN];
    let mut gi = 0usize;
    let last = bounds.len().saturating_sub(2);
    for (si, w) in bounds.windows(2).enumerate() {
        let (a, b) = (w[0], w[1]);
        let closed = a >= t_close;
        let drive = if closed {
            Drive::Auto
        } else {
            open_loop_drive(sc)
        };
        let at_closure = closed && (a - t_close).abs() <= 1e-12 * sim.horizon.max(1.0);
        if at_closure && sc.controller_spec().start == StartPolicy::Bumpless {
            let inputs = Inputs {
                x1: y[0],
                r: cmd.eval(a),
                known: plant.known(a, &y[..n]),
            };
            let (_, xc) = y.split_at_mut(n);
            ctrl.start_bumpless(xc, &inputs, controller::start_input(sc));
        }
        let (t_lo, t_hi) = plant_window(plant, a, b);
        let ode = LoopOde {
            plant,
            ctrl,
            cmd,
            drive,
            n,
            nc,
            t_end: if si == last { b } else { just_below(b) },
            t_lo,
            t_hi,
        };
        // Rows of this segment: grid times in [a, b), and b itself in the last segment; a grid
        // time within `snap` of a segment bound is that bound.
        let in_segment = |t: f64| {
            if si == last {
                t <= b + snap
            } else {
                t < b - snap
            }
        };
        let mut stats = SegmentStats::default();
        // rows at the segment's start
        while wants_rows && gi < grid.len() && grid.at(gi) <= a + snap && in_segment(grid.at(gi)) {
            let (core, r) = ode.eval(a, &y, &mut dc, &mut own);
            let row = RowIn {
                t: a,
                x: &y[..n],
                r,
                core,
                own: &own[..k_own],
                closed,
                faults: 0,
                faulty: false,
            };
            em.emit(sink, &row)?;
            summary.rows += 1;
            gi += 1;
        }
        let mut t0 = a;
        loop {
            // the next chunk of output times in (t0, b)
            times.clear();
            while wants_rows && gi < grid.len() && in_segment(grid.at(gi)) && times.len() < chunk {
                times.push(grid.at(gi).min(b));
                gi += 1;
            }
            let more = wants_rows && gi < grid.len() && in_segment(grid.at(gi));
            let t1 = match times.last() {
                Some(&t) if more => t,
                _ => b,
            };
            if t1 > t0 {
                let mut bad = None;
                let mut rows = 0usize;
                let s = integrate_segment(&ode, &opts, t0, t1, &mut y, &times, |t, yy| {
                    let (core, r) = ode.eval(t, yy, &mut dc, &mut own);
                    let row = RowIn {
                        t,
                        x: &yy[..n],
                        r,
                        core,
                        own: &own[..k_own],
                        closed,
                        faults: 0,
                        faulty: false,
                    };
                    if let Err(e) = em.emit(sink, &row) {
                        bad.get_or_insert(e);
                    }
                    rows += 1;
                })
                .map_err(|source| RunError::Integrate { t0, source })?;
                if let Some(e) = bad {
                    return Err(e);
                }
                summary.rows += rows;
                add_stats(&mut stats, &s);
            }
            t0 = t1;
            if !more {
                break;
            }
        }
        if let Some(i) = y.iter().position(|v| !v.is_finite()) {
            return Err(RunError::NonFinite {
                t: b,
                what: if i < n {
                    "plant state"
                } else {
                    "controller state"
                },
                value: y[i],
            });
        }
        summary.segments += 1;
        add_stats(&mut summary.stats, &stats);
    }
    Ok(summary)
}

/// Where the plant is evaluated in the segment `[a, b]`: everywhere for a plant without
/// jumps; `1e-12` relative inside the ends for one with jumps ([`Plant::has_jumps`]), so that
/// the last stage of a step ending at a switch sees the value before it.
fn plant_window(plant: &dyn Plant, a: f64, b: f64) -> (f64, f64) {
    if !plant.has_jumps() {
        return (f64::NEG_INFINITY, f64::INFINITY);
    }
    let (lo, hi) = (a + 1e-12 * a.abs().max(1.0), b - 1e-12 * b.abs().max(1.0));
    if lo < hi {
        (lo, hi)
    } else {
        let m = 0.5 * (a + b);
        (m, m)
    }
}

fn add_stats(acc: &mut SegmentStats, s: &SegmentStats) {
    acc.steps += s.steps;
    acc.error_test_failures += s.error_test_failures;
    acc.nonlinear_failures += s.nonlinear_failures;
    acc.rhs_evals += s.rhs_evals;
    acc.jacobian_evals += s.jacobian_evals;
    acc.linear_solver_setups += s.linear_solver_setups;
}

/// Sampled-data run: the controller's sampled face ([`SimController::sampled`]; for the paper's
/// controller `dzctl_core::Controller::step`) at every `k·ts`, its output held (zero-order hold)
/// while the plant is integrated by classical RK4 with steps of at most
/// `simulation.plant_max_step`. Rows are recorded at the samples (every `output_dt/ts`-th one
/// when `output_dt > ts`). Measurement noise (`sensor.noise_std`) is added to x1 at each sample;
/// the known terms see the measurement in place of x1.
///
/// A sample time within `1e-9·ts` of a breakpoint (a command step, the loop closure) is taken to
/// be that breakpoint, and the sample there sees the value after the jump, as in continuous runs.
/// With `start = "bumpless"` the controller starts bumplessly at the closure, also when the loop
/// is closed from t0 (the manual→automatic switch at the first sample).
///
/// # Errors
/// [`RunError::Controller`] when the controller cannot be built; [`RunError::NonFinite`] when
/// the plant's state or a signal becomes non-finite.
pub fn run_sampled(
    sc: &Scenario,
    ctrl: &dyn SimController,
    ts: f64,
    sink: &mut dyn Sink,
) -> Result<RunSummary, RunError> {
    let (mut em, k_own) = begin(sc, ctrl, sink)?;
    let plant = sc.plant();
    let n = plant.dim();
    let sim = &sc.simulation();
    let cmd = sc.command().prepare();
    let t_close = sc.t_close();
    let bumpless = sc.controller_spec().start == StartPolicy::Bumpless;
    let mode = if t_close > 0.0 || bumpless {
        Mode::Manual {
            u: controller::start_input(sc),
        }
    } else {
        Mode::Auto
    };
    let filters = if bumpless {
        FilterPolicy::Hold
    } else {
        FilterPolicy::Run
    };
    let mut face = ctrl.sampled(mode, filters)?;
    let mut x = plant.initial_state();
    let noise = sc.sensor().noise_std;
    let normal =
        Normal::new(0.0, noise.max(f64::MIN_POSITIVE)).map_err(|_| RunError::NonFinite {
            t: 0.0,
            what: "sensor.noise_std",
            value: noise,
        })?;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(sc.sensor().seed);
    let samples = (sim.horizon / ts + 1e-9).floor() as usize;
    let every = ((sim.output_dt / ts).round() as usize).max(1);
    let substeps = ((ts / sim.plant_max_step).ceil() as usize).max(1);
    let h = ts / substeps as f64;
    let snap = 1e-9 * ts;
    let mut marks = segment_bounds(sc);
    marks.retain(|&b| b > 0.0);
    let mut mark = 0usize;
    let mut summary = RunSummary {
        t_close,
        sample_time: Some(ts),
        ..RunSummary::default()
    };
    let mut faults_since_row = 0usize;
    let mut own = [0.0; MAX_OWN];
    for k in 0..=samples {
        let grid_t = k as f64 * ts;
        while marks.get(mark).is_some_and(|&b| b < grid_t - snap) {
            mark += 1;
        }
        let t = match marks.get(mark) {
            Some(&b) if (b - grid_t).abs() <= snap => b,
            _ => grid_t,
        };
        if t >= t_close && matches!(face.mode(), Mode::Manual { .. }) {
            face.set_mode(Mode::Auto)?;
        }
        let meas = if noise > 0.0 {
            x[0] + normal.sample(&mut rng)
        } else {
            x[0]
        };
        let r = cmd.eval(t);
        // the known terms see the measurement in place of x1 (and the true measured states)
        let mut xm = [0.0; MAX_PLANT_STATES];
        xm[..n].copy_from_slice(&x[..n]);
        xm[0] = meas;
        let known = plant.known(t, &xm[..n]);
        let out = face.step(meas, r, known, if k == 0 { 0.0 } else { ts }, &mut own);
        if out.fault.is_some() {
            summary.faults += 1;
            faults_since_row += 1;
        }
        if k % every == 0 || k == samples {
            let row = RowIn {
                t,
                x: &x[..n],
                r,
                core: out.core,
                own: &own[..k_own],
                closed: !matches!(out.mode, Mode::Manual { .. }),
                faults: faults_since_row,
                faulty: out.fault.is_some(),
            };
            em.emit(sink, &row)?;
            faults_since_row = 0;
            summary.rows += 1;
        }
        summary.segments += 1;
        if k < samples {
            for j in 0..substeps {
                rk4_held(plant, grid_t + j as f64 * h, &mut x[..n], out.u, h);
            }
            if let Some((what, value)) = plant_nonfinite(&x[..n]) {
                return Err(RunError::NonFinite {
                    t: (k + 1) as f64 * ts,
                    what,
                    value,
                });
            }
        }
    }
    Ok(summary)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::record::Trace;

    /// A segment with more rows than one integrator call takes is integrated in chunks: every
    /// grid row is there, at its time, and the rows agree with the unchunked run to the
    /// integrator's tolerance (each chunk restarts the integrator).
    #[test]
    fn chunked_output_keeps_every_row() {
        let text = include_str!("../../../scenarios/paper-case2.toml");
        let mut file = Scenario::from_toml_str(text).unwrap().file().clone();
        file.simulation.output_dt = 0.01;
        let sc = Scenario::from_file(file).unwrap();
        let ctrl = crate::controller::paper::PaperController::new(&sc);
        let mut whole = Trace::new(1);
        let mut chunked = whole.clone();
        run_continuous_chunked(&sc, &ctrl, &mut whole, OUTPUT_CHUNK).unwrap();
        let s = run_continuous_chunked(&sc, &ctrl, &mut chunked, 37).unwrap();
        assert_eq!(whole.len(), 1201);
        assert_eq!(chunked.column("t"), whole.column("t"));
        let (a, b) = (chunked.column("x1").unwrap(), whole.column("x1").unwrap());
        let worst = a
            .iter()
            .zip(b)
            .map(|(p, q)| (p - q).abs())
            .fold(0.0, f64::max);
        assert!(worst < 1e-8, "{worst}");
        assert_eq!(s.rows, 1201);
    }

    #[test]
    fn output_grid_ends_at_the_horizon() {
        let g = OutputGrid::new(1.0, 0.3);
        assert_eq!(g.len(), 5);
        assert!((g.at(3) - 0.9).abs() < 1e-15);
        assert_eq!(g.at(4), 1.0);
        let g = OutputGrid::new(1.0, 0.25);
        assert_eq!(g.len(), 5);
        assert_eq!(g.at(4), 1.0);
    }
}
