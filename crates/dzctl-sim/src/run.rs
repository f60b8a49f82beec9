//! Running a scenario: plant, observer and controller integrated as one ODE (continuous), or
//! the plant integrated between samples of the sampled-data controller (zero-order hold).

use std::fmt;

use dzctl_core::{
    Controller, Drive, FilterPolicy, Inputs, LoopState, Mode, Options, Params, Signals, N_STATES,
};
use rand::SeedableRng;
use rand_distr::{Distribution, Normal};

use crate::command::PreparedCommand;
use crate::integrate::{integrate_segment, IntegrateError, OdeSystem, SegmentStats, SolverOptions};
use crate::plant::{rk4_held, true_deltas, Plant, MAX_EXTRAS, MAX_PLANT_STATES};
use crate::record::{Row, Sink};
use crate::scenario::{Scenario, StartPolicy};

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
#[derive(Clone, Debug, PartialEq)]
pub enum RunError {
    /// The integrator failed in the segment starting at `t0`.
    Integrate {
        /// Start of the failing segment.
        t0: f64,
        /// The integrator's error.
        source: IntegrateError,
    },
    /// The controller could not be built.
    Controller(String),
}

impl fmt::Display for RunError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            RunError::Integrate { t0, source } => {
                write!(
                    f,
                    "integration failed in the segment from t = {t0}: {source}"
                )
            }
            RunError::Controller(m) => write!(f, "controller: {m}"),
        }
    }
}

impl std::error::Error for RunError {}

/// Runs a scenario: sampled-data when `simulation.sample_time` is set, continuous otherwise.
///
/// # Errors
/// [`RunError`] when the integrator fails.
pub fn run(sc: &Scenario, sink: &mut dyn Sink) -> Result<RunSummary, RunError> {
    match sc.file.simulation.sample_time {
        Some(ts) => run_sampled(sc, ts, sink),
        None => run_continuous(sc, sink),
    }
}

/// Plant + observer + controller as one ODE.
struct LoopOde<'a> {
    plant: &'a dyn Plant,
    p: &'a Params,
    cmd: PreparedCommand<'a>,
    drive: Drive,
    n: usize,
    /// The plant is evaluated at times clamped to `[t_lo, t_hi]` (all times unless it jumps).
    t_lo: f64,
    t_hi: f64,
}

impl LoopOde<'_> {
    /// The derivative, the signals and the command r at (t, y).
    fn signals(&self, t: f64, y: &[f64]) -> (LoopState, Signals, f64) {
        self.signals_with(t, t, y)
    }

    /// As [`LoopOde::signals`], with the plant's known terms taken at `tp`.
    fn signals_with(&self, t: f64, tp: f64, y: &[f64]) -> (LoopState, Signals, f64) {
        let x1 = y[0];
        let ctrl: &[f64; N_STATES] = y[self.n..self.n + N_STATES]
            .try_into()
            .expect("state vector has plant + N_STATES entries");
        let ls = LoopState::from_array(ctrl);
        let r = self.cmd.eval(t);
        let inputs = Inputs {
            x1,
            r,
            known: self.plant.known(tp, &y[..self.n]),
        };
        let (d, sig) = ls.evaluate(self.p, &inputs, self.drive);
        (d, sig, r)
    }
}

impl OdeSystem for LoopOde<'_> {
    fn dim(&self) -> usize {
        self.n + N_STATES
    }

    fn rhs(&self, t: f64, y: &[f64], dy: &mut [f64]) {
        // inside the segment for a plant that jumps at its ends (identity otherwise)
        let tp = t.clamp(self.t_lo, self.t_hi);
        let (d, sig, _) = self.signals_with(t, tp, y);
        self.plant
            .derivative(tp, &y[..self.n], sig.u, &mut dy[..self.n]);
        dy[self.n..].copy_from_slice(&d.to_array());
    }
}

/// Sorted, de-duplicated breakpoints strictly inside `(0, horizon)`, with `0` and `horizon`.
fn segment_bounds(sc: &Scenario) -> Vec<f64> {
    let horizon = sc.file.simulation.horizon;
    let mut b: Vec<f64> = sc.file.command.breakpoints(horizon);
    b.extend(sc.plant.as_plant().breakpoints(horizon));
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

/// Sends one row: the plant's true δ1, δ2 and extras are computed here.
fn emit(
    sink: &mut dyn Sink,
    sc: &Scenario,
    t: f64,
    x: &[f64],
    sig: &Signals,
    r: f64,
    closed: bool,
) {
    let plant = sc.plant.as_plant();
    let p = &sc.params;
    let (delta1, delta2) = true_deltas(plant, t, x, sig.u, p.a_2, p.b_m);
    let mut extras = [0.0; MAX_EXTRAS];
    let ne = plant.extra_names().len().min(MAX_EXTRAS);
    plant.extra_values(t, x, &mut extras[..ne]);
    sink.record(&Row {
        t,
        x,
        sig,
        r,
        delta1,
        delta2,
        neg_f1a: -plant.known(t, x).f_1a,
        extras: &extras[..ne],
        closed,
    });
}

/// The open-loop drive and what the filters do meanwhile.
fn open_loop_drive(sc: &Scenario) -> Drive {
    Drive::Manual {
        u: sc.file.open_loop.u,
        filters: match sc.file.controller.start {
            StartPolicy::Bumpless => FilterPolicy::Hold,
            StartPolicy::FromT0 => FilterPolicy::Run,
        },
    }
}

/// Continuous-time run: one ODE, integrated segment by segment, stopping at the loop closure,
/// at every step of the command and at every kink of the plant's forcing.
///
/// # Errors
/// [`RunError::Integrate`] when a segment fails.
pub fn run_continuous(sc: &Scenario, sink: &mut dyn Sink) -> Result<RunSummary, RunError> {
    run_continuous_chunked(sc, sink, OUTPUT_CHUNK)
}

/// [`run_continuous`] with at most `chunk` output rows per integrator call.
fn run_continuous_chunked(
    sc: &Scenario,
    sink: &mut dyn Sink,
    chunk: usize,
) -> Result<RunSummary, RunError> {
    let plant = sc.plant.as_plant();
    let p = &sc.params;
    let n = plant.dim();
    let t_close = sc.t_close();
    let mut y = vec![0.0; n + N_STATES];
    y[..n].copy_from_slice(&plant.initial_state()[..n]);
    y[n..].copy_from_slice(&LoopState::from_initial(&sc.init).to_array());
    let sim = &sc.file.simulation;
    let cmd = sc.file.command.prepare();
    let opts = SolverOptions::new(sim.method.into(), sc.tol);
    let bounds = segment_bounds(sc);
    let grid = OutputGrid::new(sim.horizon, sim.output_dt);
    let wants_rows = sink.wants_rows();
    let mut times = Vec::with_capacity(grid.len().min(chunk));
    let mut summary = RunSummary {
        t_close,
        ..RunSummary::default()
    };
    let mut gi = 0usize;
    for w in bounds.windows(2) {
        let (a, b) = (w[0], w[1]);
        let closed = a >= t_close;
        let drive = if closed {
            Drive::Auto
        } else {
            open_loop_drive(sc)
        };
        let at_closure = closed && (a - t_close).abs() <= 1e-12 * sim.horizon.max(1.0);
        if at_closure && t_close > 0.0 && sc.file.controller.start == StartPolicy::Bumpless {
            {
                let ctrl: &[f64; N_STATES] = y[n..]
                    .try_into()
                    .expect("state has N_STATES controller entries");
                let mut ls = LoopState::from_array(ctrl);
                ls.start_bumpless(p, y[0], &plant.known(a, &y[..n]));
                y[n..].copy_from_slice(&ls.to_array());
            }
        }
        let (t_lo, t_hi) = plant_window(plant, a, b);
        let ode = LoopOde {
            plant,
            p,
            cmd,
            drive,
            n,
            t_lo,
            t_hi,
        };
        let mut rows = 0usize;
        let mut stats = SegmentStats::default();
        let mut t0 = a;
        loop {
            // the next chunk of output times in (t0, b] (from t = 0 on in the first segment)
            times.clear();
            while wants_rows && gi < grid.len() && grid.at(gi) <= b && times.len() < chunk {
                times.push(grid.at(gi));
                gi += 1;
            }
            let more = wants_rows && gi < grid.len() && grid.at(gi) <= b;
            let t1 = if more { times[times.len() - 1] } else { b };
            if t1 > t0 {
                let s = integrate_segment(&ode, &opts, t0, t1, &mut y, &times, |t, yy| {
                    let (_, sig, r) = ode.signals(t, yy);
                    emit(sink, sc, t, &yy[..n], &sig, r, closed);
                    rows += 1;
                })
                .map_err(|source| RunError::Integrate { t0, source })?;
                add_stats(&mut stats, &s);
            } else {
                // a row exactly at t0 (t = 0 of the first segment)
                for &t in &times {
                    let (_, sig, r) = ode.signals(t, &y);
                    emit(sink, sc, t, &y[..n], &sig, r, closed);
                    rows += 1;
                }
            }
            t0 = t1;
            if !more {
                break;
            }
        }
        summary.rows += rows;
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

/// Sampled-data run: the controller's [`Controller::step`] at every `k·ts`, its output held
/// (zero-order hold) while the plant is integrated by classical RK4 with steps of at most
/// `simulation.plant_max_step`. Rows are recorded at the samples (every `output_dt/ts`-th one
/// when `output_dt > ts`). Measurement noise (`sensor.noise_std`) is added to x1 at each sample.
///
/// # Errors
/// [`RunError::Controller`] when the controller cannot be built.
pub fn run_sampled(sc: &Scenario, ts: f64, sink: &mut dyn Sink) -> Result<RunSummary, RunError> {
    let plant = sc.plant.as_plant();
    let p = &sc.params;
    let n = plant.dim();
    let sim = &sc.file.simulation;
    let cmd = sc.file.command.prepare();
    let t_close = sc.t_close();
    let opts = Options {
        manual_filters: match sc.file.controller.start {
            StartPolicy::Bumpless => FilterPolicy::Hold,
            StartPolicy::FromT0 => FilterPolicy::Run,
        },
        ..Options::default()
    };
    let mode = if t_close > 0.0 {
        Mode::Manual {
            u: sc.file.open_loop.u,
        }
    } else {
        Mode::Auto
    };
    let mut ctrl = Controller::new(*p, sc.init, mode, opts)
        .map_err(|e| RunError::Controller(e.to_string()))?;
    let mut x = plant.initial_state();
    let noise = sc.file.sensor.noise_std;
    let normal = Normal::new(0.0, noise.max(f64::MIN_POSITIVE))
        .map_err(|e| RunError::Controller(e.to_string()))?;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(sc.file.sensor.seed);
    let samples = (sim.horizon / ts + 1e-9).floor() as usize;
    let every = ((sim.output_dt / ts).round() as usize).max(1);
    let substeps = ((ts / sim.plant_max_step).ceil() as usize).max(1);
    let h = ts / substeps as f64;
    let mut summary = RunSummary {
        t_close,
        sample_time: Some(ts),
        ..RunSummary::default()
    };
    for k in 0..=samples {
        let t = k as f64 * ts;
        if t >= t_close - 1e-12 && matches!(ctrl.mode(), Mode::Manual { .. }) {
            ctrl.set_mode(Mode::Auto)
                .map_err(|e| RunError::Controller(e.to_string()))?;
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
        let out = ctrl.step(meas, r, known, if k == 0 { 0.0 } else { ts });
        if out.fault.is_some() {
            summary.faults += 1;
        }
        let u = out.u();
        if k % every == 0 || k == samples {
            let mut sig = out.signals;
            sig.x1 = x[0];
            let closed = !matches!(out.mode, Mode::Manual { .. });
            emit(sink, sc, t, &x[..n], &sig, r, closed);
            summary.rows += 1;
        }
        summary.segments += 1;
        if k < samples {
            for j in 0..substeps {
                rk4_held(plant, t + j as f64 * h, &mut x[..n], u, h);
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
        let mut file = Scenario::from_toml_str(text).unwrap().file;
        file.simulation.output_dt = 0.01;
        let sc = Scenario::from_file(file).unwrap();
        let mut whole = Trace::new(sc.plant.as_plant().extra_names(), 1);
        let mut chunked = whole.clone();
        run_continuous_chunked(&sc, &mut whole, OUTPUT_CHUNK).unwrap();
        let s = run_continuous_chunked(&sc, &mut chunked, 37).unwrap();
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
