//! The paper's observer-based adaptive controller with dead-zone Lyapunov functions (eqs. 7, 48,
//! 54, 58–85) as a [`SimController`]: `dzctl_core::LoopState` is its continuous face,
//! `dzctl_core::Controller` its sampled face. Its parameters are the scenario's `[observer]` and
//! `[controller]` sections.

use dzctl_core::{
    Controller, Drive, FilterPolicy, InitialState, Inputs, KnownTerms, LoopState, Mode, Options,
    ParamError, Params, Signals, N_STATES,
};

use super::{CoreSignals, SampledFace, SampledStep, SimController};
use crate::record::Column;
use crate::scenario::Scenario;

/// State names, in the order of `LoopState::to_array`.
pub const STATE_NAMES: [&str; N_STATES] =
    ["x1_hat", "x2_hat", "theta1", "theta2", "T1f", "z1", "y_d"];

/// The own signals, in this order: the paper's columns of `timeseries.csv` besides the common
/// core, and `f1a_clamped` (1 when −f_1a was raised to its floor, eq. 7's guard; read by the run
/// health of the claims, not written to `timeseries.csv`).
pub const SIGNAL_NAMES: [&str; 12] = [
    "x1_hat",
    "x2_hat",
    "theta1",
    "theta2",
    "e1",
    "e2",
    "T1",
    "T1f",
    "x2df",
    "f_v1",
    "yd_dot",
    "f1a_clamped",
];

/// The columns of `timeseries.csv` for the paper's controller ([`crate::record::PAPER_COLUMNS`],
/// then the plant's extras), as [`SIGNAL_NAMES`] indices and the common core.
fn paper_layout(n_extras: usize) -> Vec<Column> {
    let mut v = vec![
        Column::T,
        Column::X(0),
        Column::X(1),
        Column::Own(0),
        Column::Own(1),
        Column::Own(2),
        Column::Own(3),
        Column::YD,
        Column::R,
        Column::Own(4),
        Column::Own(5),
        Column::UNc,
        Column::U,
        Column::Own(6),
        Column::Own(7),
        Column::Own(8),
        Column::Own(9),
        Column::Own(10),
        Column::Delta1,
        Column::Delta2,
        Column::Closed,
    ];
    v.extend((0..n_extras).map(Column::Extra));
    v
}

/// The own signals of `s` in the order of [`SIGNAL_NAMES`] (what a [`crate::record::Row`] of the
/// paper's controller carries in `own`).
#[must_use]
pub fn own_values(s: &Signals) -> [f64; 12] {
    [
        s.x1_hat,
        s.x2_hat,
        s.theta_hat[0],
        s.theta_hat[1],
        s.e1,
        s.e2,
        s.t1,
        s.t1f,
        s.x2df,
        s.f_v1,
        s.yd_dot,
        if s.f1a_clamped { 1.0 } else { 0.0 },
    ]
}

/// Writes the own signals of `s` in the order of [`SIGNAL_NAMES`].
fn write_own(s: &Signals, own: &mut [f64]) {
    let v = own_values(s);
    let n = own.len().min(v.len());
    own[..n].copy_from_slice(&v[..n]);
}

/// The common signals of `s` (u_nc, u, y_d).
#[must_use]
pub fn core(s: &Signals) -> CoreSignals {
    CoreSignals {
        u_nc: s.u_nc,
        u: s.u,
        y_d: Some(s.y_d),
    }
}

/// The paper's controller with a scenario's parameters and initial states.
#[derive(Clone, Debug, PartialEq)]
pub struct PaperController {
    params: Params,
    init: InitialState,
    rest: dzctl_core::BumplessRest,
}

impl PaperController {
    /// The controller of a validated scenario.
    #[must_use]
    pub fn new(sc: &Scenario) -> Self {
        Self {
            params: *sc.params(),
            init: *sc.init(),
            rest: sc.controller_spec().bumpless_rest.core(),
        }
    }
}

impl PaperController {
    /// Observer and controller at one instant (`LoopState::evaluate`, eqs. 7, 48, 54, 58–85):
    /// the states' derivative into `dx`, the signals returned.
    fn law(&self, x: &[f64], inp: &Inputs, drive: Drive, dx: &mut [f64]) -> Signals {
        let mut a = [0.0; N_STATES];
        a.copy_from_slice(&x[..N_STATES]);
        let (d, s) = LoopState::from_array(&a).evaluate(&self.params, inp, drive);
        dx[..N_STATES].copy_from_slice(&d.to_array());
        s
    }
}

impl SimController for PaperController {
    fn name(&self) -> &'static str {
        "paper"
    }
    fn state_names(&self) -> &[&'static str] {
        &STATE_NAMES
    }
    fn initial_state(&self) -> Vec<f64> {
        LoopState::from_initial(&self.init).to_array().to_vec()
    }
    fn signal_names(&self) -> &[&'static str] {
        &SIGNAL_NAMES
    }
    fn has_reference(&self) -> bool {
        true
    }
    fn has_paper_signals(&self) -> bool {
        true
    }
    fn layout(&self, n_extras: usize) -> Vec<Column> {
        paper_layout(n_extras)
    }
    fn limits(&self) -> (f64, f64) {
        (self.params.u_min, self.params.u_max)
    }
    fn parameters(&self) -> serde_json::Value {
        let p = &self.params;
        serde_json::json!({
            "eps": p.eps, "k_o": p.k_o, "a_2": p.a_2, "gamma_a": p.gamma_a,
            "gamma_b": p.gamma_b, "b_m": p.b_m, "k_c1": p.k_c1, "k_c2": p.k_c2,
            "tau_t1": p.tau_t1, "k_f": p.k_f, "a_m": p.a_m, "f1a_floor": p.f1a_floor,
            "u_min": p.u_min, "u_max": p.u_max,
        })
    }
    fn evaluate(
        &self,
        x: &[f64],
        inp: &Inputs,
        drive: Drive,
        dx: &mut [f64],
        own: &mut [f64],
    ) -> CoreSignals {
        let s = self.law(x, inp, drive, dx);
        write_own(&s, own);
        core(&s)
    }
    fn derivative(&self, x: &[f64], inp: &Inputs, drive: Drive, dx: &mut [f64]) -> f64 {
        self.law(x, inp, drive, dx).u
    }
    fn start_bumpless(&self, x: &mut [f64], inp: &Inputs, _u: f64) {
        let mut a = [0.0; N_STATES];
        a.copy_from_slice(&x[..N_STATES]);
        let mut ls = LoopState::from_array(&a);
        ls.start_bumpless_at(&self.params, inp.x1, &inp.known, self.rest);
        x[..N_STATES].copy_from_slice(&ls.to_array());
    }
    fn sampled(
        &self,
        mode: Mode,
        manual_filters: FilterPolicy,
    ) -> Result<Box<dyn SampledFace>, ParamError> {
        let opts = Options {
            manual_filters,
            bumpless_rest: self.rest,
            ..Options::default()
        };
        Ok(Box::new(PaperSampled(Controller::new(
            self.params,
            self.init,
            mode,
            opts,
        )?)))
    }
}

struct PaperSampled(Controller);

impl SampledFace for PaperSampled {
    fn step(
        &mut self,
        x1: f64,
        r: f64,
        known: KnownTerms,
        dt: f64,
        own: &mut [f64],
    ) -> SampledStep {
        let out = self.0.step(x1, r, known, dt);
        write_own(&out.signals, own);
        SampledStep {
            u: out.u(),
            core: core(&out.signals),
            mode: out.mode,
            fault: out.fault,
        }
    }
    fn set_mode(&mut self, mode: Mode) -> Result<(), ParamError> {
        self.0.set_mode(mode)
    }
    fn mode(&self) -> Mode {
        self.0.mode()
    }
}
