//! Streaming metrics over a run's rows: everything the claims report and the sweeps need, with
//! memory independent of the horizon.

use serde::{Deserialize, Serialize};

use crate::record::{Columns, Row, Sink};

/// Settings of the accumulator, from the scenario.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MetricsConfig {
    /// ε.
    pub eps: f64,
    /// a_2, to form δ2/a_2.
    pub a_2: f64,
    /// Loop closure time.
    pub t_close: f64,
    /// Judge "converges and stays" claims from `t_close + settle_time`.
    pub settle_time: f64,
    /// Input limits.
    pub u_min: f64,
    /// Input limits.
    pub u_max: f64,
    /// Reversal amplitude for chattering, as a fraction of `u_max − u_min`.
    pub chatter_amplitude: f64,
    /// Final time; θ̂'s growth over the last quarter of the run tells whether it levels off.
    pub horizon: f64,
    /// u_nc counts as saturated only beyond the limits by more than this (absolute, in input
    /// units): round-off of the law near a limit is not saturation.
    pub saturation_tolerance: f64,
}

/// Measured figures of one run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
pub struct Metrics {
    /// Rows seen.
    pub rows: usize,
    /// Final time.
    pub t_end: f64,
    /// Closure time.
    pub t_close: f64,
    /// Start of the settled window.
    pub t_settled: f64,
    /// max |x̄1| over the whole run.
    pub max_abs_x1_bar: f64,
    /// Fraction of the run with |x̄1| > ε.
    pub x1_bar_outside_fraction: f64,
    /// min and max of δ2/a_2 over the run (Theorem 1's set for x̄2).
    pub delta2_over_a2: [f64; 2],
    /// min and max of x̄2 over the settled window.
    pub x2_bar_settled: [f64; 2],
    /// max |x̄2| over the settled window.
    pub max_abs_x2_bar_settled: f64,
    /// max |e1| from the loop closure on.
    pub max_abs_e1_closed: f64,
    /// max |e1| over the settled window.
    pub max_abs_e1_settled: f64,
    /// Last time |e1| > ε in closed loop (NaN if never).
    pub e1_last_outside: f64,
    /// Fraction of closed-loop time with |e1| > ε.
    pub e1_outside_fraction: f64,
    /// ∫|e1| dt in closed loop.
    pub iae_e1: f64,
    /// ∫|x1 − y_d| dt in closed loop.
    pub iae_tracking: f64,
    /// max |x1 − y_d| over the settled window.
    pub max_abs_tracking_settled: f64,
    /// max over the run of |θ̂ − θ̂(t0)| (each component).
    pub theta_change: [f64; 2],
    /// θ̂ at the end.
    pub theta_final: [f64; 2],
    /// max over components of θ̂(t_end) − θ̂(3/4 horizon): θ̂ is non-decreasing (eq. 54), so a
    /// small late change relative to the total says it levels off.
    pub theta_late_change: f64,
    /// Total variation of u in closed loop.
    pub u_total_variation: f64,
    /// Reversals of u larger than the chatter amplitude, in closed loop.
    pub u_reversals: usize,
    /// Reversals per time unit in closed loop.
    pub u_reversal_rate: f64,
    /// Fraction of closed-loop time with u_nc outside the limits.
    pub saturation_fraction: f64,
    /// Number of separate saturation episodes in closed loop.
    pub saturation_episodes: usize,
    /// min and max of −f_1a (with the true x1) over the run.
    pub neg_f1a_range: [f64; 2],
    /// x1 at the loop closure.
    pub x1_at_close: f64,
    /// min and max of r from the closure on.
    pub r_closed_range: [f64; 2],
    /// Rows with a non-finite signal.
    pub nonfinite_rows: usize,
    /// Rows where −f_1a fell below the floor.
    pub f1a_clamped_rows: usize,
    /// Rows in the closed loop whose controller output came from the law (the window of the
    /// closed-loop claims).
    pub closed_rows: usize,
    /// Closed-loop time covered by those rows.
    pub closed_time: f64,
    /// Rows in the settled window (closed loop, from `t_settled` on, output from the law).
    pub settled_rows: usize,
    /// Rows in the last quarter of the run (the window of θ̂'s late change).
    pub late_rows: usize,
    /// Controller samples whose output did not come from the law (held or fallback input).
    pub faulty_samples: usize,
    /// Rows recorded at a faulty sample; they are left out of every claim's window.
    pub faulty_rows: usize,
}

/// Streaming accumulator of [`Metrics`].
#[derive(Clone, Debug)]
pub struct MetricsAccumulator {
    cfg: MetricsConfig,
    m: Metrics,
    prev_t: Option<f64>,
    theta0: Option<[f64; 2]>,
    theta_late: Option<[f64; 2]>,
    closed_time: f64,
    x1_outside_time: f64,
    e1_outside_time: f64,
    sat_time: f64,
    was_saturated: bool,
    prev_u: Option<f64>,
    /// Extreme of u since the last reversal, and the direction (+1 up, −1 down, 0 unknown).
    extreme: f64,
    dir: i8,
    first_closed: bool,
    /// The previous row was faulty: the interval up to this row is not counted.
    after_fault: bool,
    /// Where the paper's signals are in a row's own signals; `None` for a controller without
    /// them (its observer and adaptation figures are then NaN).
    paper: Option<PaperIndex>,
    /// A row had a reference-model output y_d (else the figures of x1 − y_d are NaN).
    saw_y_d: bool,
}

/// Indices of the paper's signals in [`Row::own`] (`controller::paper::SIGNAL_NAMES`).
#[derive(Clone, Copy, Debug)]
struct PaperIndex {
    x1_hat: usize,
    x2_hat: usize,
    theta: [usize; 2],
    e1: usize,
    e2: usize,
    t1: usize,
    t1f: usize,
    f1a_clamped: usize,
}

impl PaperIndex {
    fn find(c: &Columns) -> Option<Self> {
        if !c.has_paper_signals() {
            return None;
        }
        let i = |n: &str| c.own_index(n);
        Some(Self {
            x1_hat: i("x1_hat")?,
            x2_hat: i("x2_hat")?,
            theta: [i("theta1")?, i("theta2")?],
            e1: i("e1")?,
            e2: i("e2")?,
            t1: i("T1")?,
            t1f: i("T1f")?,
            f1a_clamped: i("f1a_clamped")?,
        })
    }

    fn read(&self, own: &[f64]) -> PaperSignals {
        let at = |i: usize| own.get(i).copied().unwrap_or(f64::NAN);
        PaperSignals {
            x1_hat: at(self.x1_hat),
            x2_hat: at(self.x2_hat),
            theta_hat: self.theta.map(at),
            e1: at(self.e1),
            e2: at(self.e2),
            t1: at(self.t1),
            t1f: at(self.t1f),
            f1a_clamped: at(self.f1a_clamped) != 0.0,
        }
    }
}

/// The paper's signals of one row.
struct PaperSignals {
    x1_hat: f64,
    x2_hat: f64,
    theta_hat: [f64; 2],
    e1: f64,
    e2: f64,
    t1: f64,
    t1f: f64,
    f1a_clamped: bool,
}

fn widen(r: &mut [f64; 2], v: f64) {
    if v < r[0] {
        r[0] = v;
    }
    if v > r[1] {
        r[1] = v;
    }
}

impl MetricsAccumulator {
    /// A fresh accumulator.
    #[must_use]
    pub fn new(cfg: MetricsConfig) -> Self {
        let empty = [f64::INFINITY, f64::NEG_INFINITY];
        Self {
            cfg,
            m: Metrics {
                t_close: cfg.t_close,
                t_settled: cfg.t_close + cfg.settle_time,
                delta2_over_a2: empty,
                x2_bar_settled: empty,
                neg_f1a_range: empty,
                r_closed_range: empty,
                e1_last_outside: f64::NAN,
                x1_at_close: f64::NAN,
                ..Metrics::default()
            },
            prev_t: None,
            theta0: None,
            theta_late: None,
            closed_time: 0.0,
            x1_outside_time: 0.0,
            e1_outside_time: 0.0,
            sat_time: 0.0,
            was_saturated: false,
            prev_u: None,
            extreme: 0.0,
            dir: 0,
            first_closed: true,
            after_fault: false,
            paper: None,
            saw_y_d: false,
        }
    }

    /// The metrics of the rows seen so far.
    #[must_use]
    pub fn finish(&self) -> Metrics {
        let mut m = self.m.clone();
        let total = m.t_end.max(f64::MIN_POSITIVE);
        m.x1_bar_outside_fraction = self.x1_outside_time / total;
        m.closed_time = self.closed_time;
        if self.closed_time > 0.0 {
            m.e1_outside_fraction = self.e1_outside_time / self.closed_time;
            m.saturation_fraction = self.sat_time / self.closed_time;
            m.u_reversal_rate = m.u_reversals as f64 / self.closed_time;
        }
        if self.paper.is_none() {
            // not measured: the controller has no observer or adaptation of the paper's
            let nan = f64::NAN;
            m.max_abs_x1_bar = nan;
            m.x1_bar_outside_fraction = nan;
            m.x2_bar_settled = [nan; 2];
            m.max_abs_x2_bar_settled = nan;
            m.max_abs_e1_closed = nan;
            m.max_abs_e1_settled = nan;
            m.e1_outside_fraction = nan;
            m.iae_e1 = nan;
            m.theta_change = [nan; 2];
            m.theta_final = [nan; 2];
            m.theta_late_change = nan;
        }
        if !self.saw_y_d {
            m.iae_tracking = f64::NAN;
            m.max_abs_tracking_settled = f64::NAN;
        }
        m
    }
}

impl Sink for MetricsAccumulator {
    fn begin(&mut self, columns: &Columns) {
        self.paper = PaperIndex::find(columns);
    }

    fn record(&mut self, row: &Row<'_>) {
        let c = self.cfg;
        let m = &mut self.m;
        m.rows += 1;
        m.t_end = row.t;
        m.faulty_samples += row.faults;
        let dt = if self.after_fault {
            0.0
        } else {
            self.prev_t.map_or(0.0, |p| row.t - p)
        };
        self.prev_t = Some(row.t);
        // A row whose controller output did not come from the law (a guarded fault) is not data
        // about the controller: it is counted and left out of every window below.
        if row.faulty {
            m.faulty_rows += 1;
            self.prev_u = None;
            self.after_fault = true;
            return;
        }
        self.after_fault = false;
        let (u, u_nc) = (row.core.u, row.core.u_nc);
        let s = self.paper.map(|ix| ix.read(row.own));
        let finite = match &s {
            Some(s) => [
                s.x1_hat, s.x2_hat, s.e1, s.e2, u, u_nc, s.t1, s.t1f, row.x[0], row.x[1],
            ]
            .iter()
            .all(|v| v.is_finite()),
            None => [u, u_nc, row.x[0], row.x[1]].iter().all(|v| v.is_finite()),
        };
        if !finite {
            m.nonfinite_rows += 1;
        }
        // observer (the paper's signals)
        if let Some(s) = &s {
            if s.f1a_clamped {
                m.f1a_clamped_rows += 1;
            }
            let x1_bar = s.x1_hat - row.x[0];
            m.max_abs_x1_bar = m.max_abs_x1_bar.max(x1_bar.abs());
            if x1_bar.abs() > c.eps {
                self.x1_outside_time += dt;
            }
        }
        widen(&mut m.delta2_over_a2, row.delta2 / c.a_2);
        if let Some(s) = &s {
            let theta0 = *self.theta0.get_or_insert(s.theta_hat);
            for ((c, th), th0) in m.theta_change.iter_mut().zip(s.theta_hat).zip(theta0) {
                *c = c.max((th - th0).abs());
            }
            m.theta_final = s.theta_hat;
        }
        if row.t >= 0.75 * c.horizon {
            m.late_rows += 1;
            if let Some(s) = &s {
                let late = *self.theta_late.get_or_insert(s.theta_hat);
                m.theta_late_change = (s.theta_hat[0] - late[0])
                    .abs()
                    .max((s.theta_hat[1] - late[1]).abs());
            }
        }
        widen(&mut m.neg_f1a_range, row.neg_f1a);
        let y_d = row.core.y_d.unwrap_or(f64::NAN);
        self.saw_y_d |= row.core.y_d.is_some();
        let settled = row.closed && row.t >= m.t_settled;
        if settled {
            m.settled_rows += 1;
            if let Some(s) = &s {
                let x2_bar = s.x2_hat - row.x[1];
                widen(&mut m.x2_bar_settled, x2_bar);
                m.max_abs_x2_bar_settled = m.max_abs_x2_bar_settled.max(x2_bar.abs());
                m.max_abs_e1_settled = m.max_abs_e1_settled.max(s.e1.abs());
            }
            m.max_abs_tracking_settled = m.max_abs_tracking_settled.max((row.x[0] - y_d).abs());
        }
        if !row.closed {
            return;
        }
        // Closed-loop integrals weigh each row by the interval since the previous closed row;
        // the interval before the first closed row belongs to the open loop.
        let dt = if self.first_closed {
            self.first_closed = false;
            m.x1_at_close = row.x[0];
            0.0
        } else {
            dt
        };
        self.closed_time += dt;
        m.closed_rows += 1;
        widen(&mut m.r_closed_range, row.r);
        if let Some(s) = &s {
            m.max_abs_e1_closed = m.max_abs_e1_closed.max(s.e1.abs());
            if s.e1.abs() > c.eps {
                m.e1_last_outside = row.t;
                self.e1_outside_time += dt;
            }
            m.iae_e1 += s.e1.abs() * dt;
        }
        m.iae_tracking += (row.x[0] - y_d).abs() * dt;
        let saturated =
            u_nc < c.u_min - c.saturation_tolerance || u_nc > c.u_max + c.saturation_tolerance;
        if saturated {
            self.sat_time += dt;
            if !self.was_saturated {
                m.saturation_episodes += 1;
            }
        }
        self.was_saturated = saturated;
        // chattering: reversals with hysteresis
        let amp = c.chatter_amplitude * (c.u_max - c.u_min);
        if let Some(pu) = self.prev_u {
            m.u_total_variation += (u - pu).abs();
            match self.dir {
                0 => {
                    if u - self.extreme > amp {
                        self.dir = 1;
                        self.extreme = u;
                    } else if self.extreme - u > amp {
                        self.dir = -1;
                        self.extreme = u;
                    }
                }
                1 => {
                    if u > self.extreme {
                        self.extreme = u;
                    } else if self.extreme - u > amp {
                        m.u_reversals += 1;
                        self.dir = -1;
                        self.extreme = u;
                    }
                }
                _ => {
                    if u < self.extreme {
                        self.extreme = u;
                    } else if u - self.extreme > amp {
                        m.u_reversals += 1;
                        self.dir = 1;
                        self.extreme = u;
                    }
                }
            }
        } else {
            self.extreme = u;
        }
        self.prev_u = Some(u);
    }
}
