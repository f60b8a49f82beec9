//! The controllers a scenario can run: the paper's observer-based adaptive controller and the
//! baselines of `dzctl_core::baseline` (PID, linear ADRC, sliding mode, the quadratic-Lyapunov
//! DSC ablation), behind one object-safe interface, [`SimController`].
//!
//! A controller gives
//! - its name, its state names and its initial states taken from the scenario;
//! - a **continuous face**: the derivative of its states and its signals at `(t, states, inputs,
//!   drive)` ([`SimController::evaluate`]), so that a run integrates it with the plant as one ODE;
//! - a **sampled face** ([`SimController::sampled`]): the core's sampled-data controller
//!   (`dzctl_core::Controller` for the paper's, `dzctl_core::baseline::Sampled<L, N>` for a
//!   baseline) behind [`SampledFace`];
//! - its own signal names and values for recording, beside the common ones ([`CoreSignals`]:
//!   `u_nc`, `u`, and `y_d` where the controller has a reference model);
//! - whether it has the paper's signals (x̂1, x̂2, θ̂, e1, …), so that the claims of Theorems 1–2
//!   apply ([`SimController::has_paper_signals`]).
//!
//! The recorded columns of a run are the controller's [`SimController::layout`]: by default the
//! common core `t`, `x1`, `x2`, `y` (= x1), `r`, `y_d` (where a reference model exists), `u_nc`,
//! `u`, then the controller's own signals, `closed` and the plant's extras
//! ([`crate::record::Columns`]).
//!
//! An enum would also do (five kinds, known at compile time); a trait object is used because a
//! library user can then hand `run::run_controller` a controller of their own.

pub mod adrc;
pub mod dsc;
pub mod paper;
pub mod pid;
pub mod smc;

use dzctl_core::baseline::{Law, Sampled, SignalSet};
use dzctl_core::guard::GuardOptions;
use dzctl_core::{Drive, Fault, FilterPolicy, Inputs, KnownTerms, Mode, ParamError};
use serde::{Deserialize, Serialize};

use crate::record::Column;
use crate::scenario::{Scenario, ScenarioError, StartPolicy};

impl std::fmt::Display for ControllerName {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// The signals every controller has.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CoreSignals {
    /// The unsaturated control.
    pub u_nc: f64,
    /// The applied input.
    pub u: f64,
    /// The reference-model output, for a controller that has one.
    pub y_d: Option<f64>,
}

/// One sample of a [`SampledFace`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SampledStep {
    /// The input to apply until the next sample.
    pub u: f64,
    /// The common signals at this sample.
    pub core: CoreSignals,
    /// The mode in force.
    pub mode: Mode,
    /// The fault of this sample, if any.
    pub fault: Option<Fault>,
}

/// The sampled-data face of a controller.
pub trait SampledFace {
    /// One sample (the core's `step(x1, r, known, dt)`); the controller's own signals are
    /// written into `own[..signal_names().len()]`.
    fn step(&mut self, x1: f64, r: f64, known: KnownTerms, dt: f64, own: &mut [f64])
        -> SampledStep;
    /// Switches mode (the core's `set_mode`).
    ///
    /// # Errors
    /// A manual input that is not finite or outside the limits.
    fn set_mode(&mut self, mode: Mode) -> Result<(), ParamError>;
    /// The mode in force.
    fn mode(&self) -> Mode;
}

/// A controller that a run can integrate with the plant or sample.
pub trait SimController: Send + Sync {
    /// The controller's name.
    fn name(&self) -> &'static str;
    /// Names of its states, in the order of the state slices.
    fn state_names(&self) -> &[&'static str];
    /// Number of states.
    fn n_states(&self) -> usize {
        self.state_names().len()
    }
    /// Initial states (from the scenario), `n_states()` of them.
    fn initial_state(&self) -> Vec<f64>;
    /// Names of its own signals (besides [`CoreSignals`]), in the order `evaluate` writes them.
    fn signal_names(&self) -> &[&'static str];
    /// True when it has a reference model (`y_d` is recorded).
    fn has_reference(&self) -> bool;
    /// True when it has the paper's signals, so that the claims of Theorems 1–2 apply: own
    /// signals named as in [`paper::SIGNAL_NAMES`].
    fn has_paper_signals(&self) -> bool;
    /// The recorded columns, in order, for a plant with `n_extras` extras; the default is
    /// [`Column::default_layout`].
    fn layout(&self, n_extras: usize) -> Vec<Column> {
        Column::default_layout(self.has_reference(), self.signal_names().len(), n_extras)
    }
    /// `(u_min, u_max)`.
    fn limits(&self) -> (f64, f64);
    /// The parameters, for reports.
    fn parameters(&self) -> serde_json::Value;
    /// The continuous face: writes the states' derivative into `dx` and the own signals into
    /// `own`, returns the common signals.
    fn evaluate(
        &self,
        x: &[f64],
        inp: &Inputs,
        drive: Drive,
        dx: &mut [f64],
        own: &mut [f64],
    ) -> CoreSignals;
    /// The continuous face without the signals (the integrator's right-hand side): writes the
    /// states' derivative into `dx` and returns the applied input `u`. The default calls
    /// [`SimController::evaluate`]; a controller whose signals cost something to write
    /// overrides it.
    fn derivative(&self, x: &[f64], inp: &Inputs, drive: Drive, dx: &mut [f64]) -> f64 {
        let mut own = [0.0; MAX_OWN_SIGNALS];
        self.evaluate(x, inp, drive, dx, &mut own).u
    }
    /// Restarts the controller's own filters at the loop's closure, the input having been `u`.
    fn start_bumpless(&self, x: &mut [f64], inp: &Inputs, u: f64);
    /// The sampled face, starting from [`SimController::initial_state`] in `mode`, with its
    /// filters held (bumpless) or run in manual mode.
    ///
    /// # Errors
    /// Parameters, initial states or the manual input rejected by the core.
    fn sampled(
        &self,
        mode: Mode,
        manual_filters: FilterPolicy,
    ) -> Result<Box<dyn SampledFace>, ParamError>;
}

/// Most own signals of a controller (the paper's has 12, the DSC ablation 16).
pub const MAX_OWN_SIGNALS: usize = 32;

/// A baseline of `dzctl_core::baseline` as a [`SimController`].
#[derive(Clone, Debug)]
pub struct Baseline<L: Law<N>, const N: usize> {
    name: &'static str,
    params: L::Params,
    x0: [f64; N],
    own: Vec<&'static str>,
    states: [&'static str; N],
    /// Index of `y_d` in the law's signal values, if it has a reference model.
    y_d_index: Option<usize>,
    parameters: serde_json::Value,
}

/// Signal names of a baseline that the common core already records.
const CORE_NAMES: [&str; 6] = ["x1", "y", "r", "y_d", "u_nc", "u"];

/// The baseline's own signal names: its `SignalSet::NAMES` less the core's.
fn own_names<S: SignalSet>() -> Vec<&'static str> {
    S::NAMES
        .iter()
        .copied()
        .filter(|n| !CORE_NAMES.contains(n))
        .collect()
}

impl<L: Law<N> + 'static, const N: usize> Baseline<L, N> {
    /// A baseline with validated parameters and initial states.
    ///
    /// # Errors
    /// The core's validation of `params` or of `x0`.
    pub fn new(
        name: &'static str,
        params: L::Params,
        x0: [f64; N],
        parameters: serde_json::Value,
    ) -> Result<Self, ParamError> {
        L::validate(&params)?;
        dzctl_core::baseline::validate_state(&L::STATE_NAMES, &x0)?;
        Ok(Self {
            name,
            params,
            x0,
            own: own_names::<L::Signals>(),
            states: L::STATE_NAMES,
            y_d_index: L::Signals::NAMES.iter().position(|n| *n == "y_d"),
            parameters,
        })
    }

    /// The core parameters.
    #[must_use]
    pub fn params(&self) -> &L::Params {
        &self.params
    }

    /// The law at one instant: the states' derivative into `dx`, the signals returned.
    fn law(&self, x: &[f64], inp: &Inputs, drive: Drive, dx: &mut [f64]) -> L::Signals {
        let mut xs = [0.0; N];
        xs.copy_from_slice(&x[..N]);
        let (d, s) = L::evaluate(&self.params, &xs, inp, drive);
        dx[..N].copy_from_slice(&d);
        s
    }
}

/// Splits a law's signal values into the core and the own ones.
fn split_signals<S: SignalSet>(s: &S, y_d_index: Option<usize>, own: &mut [f64]) -> CoreSignals {
    let mut all = [0.0; 32];
    let n = S::NAMES.len().min(all.len());
    s.write_values(&mut all[..n]);
    let mut k = 0;
    for (i, name) in S::NAMES.iter().enumerate().take(n) {
        if !CORE_NAMES.contains(name) {
            if let Some(o) = own.get_mut(k) {
                *o = all[i];
            }
            k += 1;
        }
    }
    CoreSignals {
        u_nc: s.u_nc(),
        u: s.u(),
        y_d: y_d_index.map(|i| all[i]),
    }
}

impl<L, const N: usize> SimController for Baseline<L, N>
where
    L: Law<N> + Send + Sync + 'static,
    L::Params: Send + Sync,
{
    fn name(&self) -> &'static str {
        self.name
    }
    fn state_names(&self) -> &[&'static str] {
        &self.states
    }
    fn initial_state(&self) -> Vec<f64> {
        self.x0.to_vec()
    }
    fn signal_names(&self) -> &[&'static str] {
        &self.own
    }
    fn has_reference(&self) -> bool {
        self.y_d_index.is_some()
    }
    fn has_paper_signals(&self) -> bool {
        false
    }
    fn limits(&self) -> (f64, f64) {
        L::limits(&self.params)
    }
    fn parameters(&self) -> serde_json::Value {
        self.parameters.clone()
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
        split_signals(&s, self.y_d_index, own)
    }
    fn derivative(&self, x: &[f64], inp: &Inputs, drive: Drive, dx: &mut [f64]) -> f64 {
        self.law(x, inp, drive, dx).u()
    }
    fn start_bumpless(&self, x: &mut [f64], inp: &Inputs, u: f64) {
        let mut xs = [0.0; N];
        xs.copy_from_slice(&x[..N]);
        L::start_bumpless(&self.params, &mut xs, inp, u);
        x[..N].copy_from_slice(&xs);
    }
    fn sampled(
        &self,
        mode: Mode,
        manual_filters: FilterPolicy,
    ) -> Result<Box<dyn SampledFace>, ParamError> {
        let opts = GuardOptions {
            manual_filters,
            ..GuardOptions::default()
        };
        let c = Sampled::<L, N>::new(self.params, self.x0, mode, opts)?;
        Ok(Box::new(BaselineSampled {
            c,
            y_d_index: self.y_d_index,
        }))
    }
}

struct BaselineSampled<L: Law<N>, const N: usize> {
    c: Sampled<L, N>,
    y_d_index: Option<usize>,
}

impl<L: Law<N>, const N: usize> SampledFace for BaselineSampled<L, N> {
    fn step(
        &mut self,
        x1: f64,
        r: f64,
        known: KnownTerms,
        dt: f64,
        own: &mut [f64],
    ) -> SampledStep {
        let out = self.c.step(x1, r, known, dt);
        let core = split_signals(&out.signals, self.y_d_index, own);
        SampledStep {
            u: out.u,
            core,
            mode: out.mode,
            fault: out.fault,
        }
    }
    fn set_mode(&mut self, mode: Mode) -> Result<(), ParamError> {
        self.c.set_mode(mode)
    }
    fn mode(&self) -> Mode {
        self.c.mode()
    }
}

/// The measurement and input at the start: the plant's `x1(t0)`, its known terms, the command
/// `r(t0)` and the start input ([`start_input`]).
pub(crate) fn start_point(sc: &Scenario) -> (f64, KnownTerms, f64, f64) {
    let plant = sc.plant();
    let x = plant.initial_state();
    let y0 = x[0];
    let known = plant.known(0.0, &x[..plant.dim()]);
    let r0 = sc.command().prepare().eval(0.0);
    (y0, known, r0, start_input(sc))
}

/// The input a baseline starts from (its bumpless start and its states at rest): the open-loop
/// input when the scenario has an open-loop phase, else 0 clamped to `[u_min, u_max]` (the
/// plants start at rest with no input; `u_min` would start a PID's integrator, or an ADRC's
/// disturbance estimate, at a limit). The paper's controller does not use it.
#[must_use]
pub fn start_input(sc: &Scenario) -> f64 {
    if sc.t_close() > 0.0 {
        sc.open_loop().u
    } else {
        0.0_f64.clamp(sc.params().u_min, sc.params().u_max)
    }
}

/// The filter policy in manual mode that the scenario's start policy asks for.
#[must_use]
pub fn manual_filters(sc: &Scenario) -> FilterPolicy {
    match sc.controller_spec().start {
        StartPolicy::Bumpless => FilterPolicy::Hold,
        StartPolicy::FromT0 => FilterPolicy::Run,
    }
}

/// A `ScenarioError` for a core parameter error of the table `controllers.<table>`, the field
/// renamed by `rename` (core name → file name); the limits are `[controller]`'s.
pub(crate) fn table_error(table: &str, e: &ParamError, rename: &[(&str, &str)]) -> ScenarioError {
    let field = match e.field {
        "u_min" | "u_max" => format!("controller.{}", e.field),
        f => {
            let f = rename
                .iter()
                .find(|(core, _)| *core == f)
                .map_or(f, |(_, file)| file);
            format!("controllers.{table}.{f}")
        }
    };
    ScenarioError {
        file: None,
        field,
        message: e.to_string(),
    }
}

/// A tunable gain of a baseline's table: its key and how to read and write it, and its search
/// range when not the default (`[v/R, v·R]` on a log scale around the scenario's value `v`).
pub struct TableGain<T> {
    /// Its key in the table.
    pub key: &'static str,
    /// Reads it.
    pub get: fn(&T) -> f64,
    /// Writes it.
    pub set: fn(&mut T, f64),
    /// Its range `(lo, hi, scale)` from the table and its starting value; `None` for the
    /// default.
    pub range: fn(&T, f64) -> Option<crate::tune::GainRange>,
}

fn default_range<T>(_: &T, _: f64) -> Option<crate::tune::GainRange> {
    None
}

impl<T> TableGain<T> {
    /// A gain searched over the default range.
    #[must_use]
    pub const fn new(key: &'static str, get: fn(&T) -> f64, set: fn(&mut T, f64)) -> Self {
        Self {
            key,
            get,
            set,
            range: default_range::<T>,
        }
    }
}

/// A baseline's scenario table `[controllers.NAME]`: it validates itself by building its
/// controller, and names the gains `dzctl tune` searches.
pub trait ControllerTable: Sized + 'static {
    /// The controller of this table on `sc` (the limits are `[controller]`'s).
    ///
    /// # Errors
    /// An invalid field, named `controllers.NAME.FIELD`.
    fn build(&self, sc: &Scenario) -> Result<Box<dyn SimController>, ScenarioError>;
    /// The gains `dzctl tune` searches, in order.
    const GAINS: &'static [TableGain<Self>];
}

/// The registry of controllers: the paper's (its tables are `[observer]` and `[controller]`)
/// and one line per baseline, `Variant(table_name: Spec)`, the table `[controllers.table_name]`
/// read into `Spec` ([`ControllerTable`]). The macro makes [`ControllerName`] (file and command
/// line name: the table name), [`ControllersSpec`] (one optional table per baseline), and the
/// dispatch of [`build`] and of the tunable gains.
macro_rules! controllers {
    ($( $(#[$doc:meta])* $variant:ident($field:ident: $spec:ty), )+) => {
        /// The controllers dzctl has, in the order `--controllers all` runs them.
        #[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
        #[serde(rename_all = "snake_case")]
        #[non_exhaustive]
        pub enum ControllerName {
            /// The paper's observer-based adaptive controller with dead-zone Lyapunov
            /// functions.
            #[default]
            Paper,
            $( $(#[$doc])* $variant, )+
        }

        impl ControllerName {
            /// Every controller, in report order.
            pub const ALL: &'static [ControllerName] =
                &[ControllerName::Paper, $( ControllerName::$variant, )+];

            /// The name used in files and on the command line.
            #[must_use]
            pub fn as_str(self) -> &'static str {
                match self {
                    ControllerName::Paper => "paper",
                    $( ControllerName::$variant => stringify!($field), )+
                }
            }

            /// The controller called `s`, if dzctl has one.
            #[must_use]
            pub fn parse(s: &str) -> Option<Self> {
                Self::ALL.iter().copied().find(|c| c.as_str() == s)
            }
        }

        /// The baselines' parameter tables of a scenario file (`[controllers.NAME]`,
        /// docs/scenarios.md). The input limits are those of `[controller]`.
        #[derive(Clone, Debug, PartialEq, Default, Serialize, Deserialize)]
        #[serde(deny_unknown_fields)]
        pub struct ControllersSpec {
            $( $(#[$doc])* pub $field: Option<$spec>, )+
        }

        impl ControllersSpec {
            /// True when no table is given.
            #[must_use]
            pub fn is_empty(&self) -> bool {
                true $( && self.$field.is_none() )+
            }

            /// True when the table of `name` is given (always for the paper's controller).
            #[must_use]
            pub fn has(&self, name: ControllerName) -> bool {
                match name {
                    ControllerName::Paper => true,
                    $( ControllerName::$variant => self.$field.is_some(), )+
                }
            }

            /// Checks every table given, by building its controller.
            ///
            /// # Errors
            /// The first invalid field, named `controllers.NAME.FIELD` (the limits as
            /// `controller.u_min`/`controller.u_max`).
            pub fn validate(&self, sc: &Scenario) -> Result<(), ScenarioError> {
                $( if let Some(t) = &self.$field { t.build(sc)?; } )+
                Ok(())
            }

            /// The keys of the gains `dzctl tune` searches for the baseline `name` (none for
            /// the paper's controller, whose gains are `[controller]`'s).
            #[must_use]
            pub fn gain_keys(name: ControllerName) -> Vec<&'static str> {
                match name {
                    ControllerName::Paper => Vec::new(),
                    $( ControllerName::$variant =>
                        <$spec as ControllerTable>::GAINS.iter().map(|g| g.key).collect(), )+
                }
            }

            /// The value of the gain `key` of `name`'s table and its range when not the
            /// default; `None` without the table.
            #[must_use]
            pub fn gain(
                &self,
                name: ControllerName,
                key: &str,
            ) -> Option<(f64, Option<crate::tune::GainRange>)> {
                match name {
                    ControllerName::Paper => None,
                    $( ControllerName::$variant => {
                        let t = self.$field.as_ref()?;
                        let g = <$spec as ControllerTable>::GAINS.iter().find(|g| g.key == key)?;
                        let v = (g.get)(t);
                        Some((v, (g.range)(t, v)))
                    } )+
                }
            }

            /// Sets the gain `key` of `name`'s table; false without the table or the gain.
            pub fn set_gain(&mut self, name: ControllerName, key: &str, v: f64) -> bool {
                match name {
                    ControllerName::Paper => false,
                    $( ControllerName::$variant => {
                        let (Some(t), Some(g)) = (
                            self.$field.as_mut(),
                            <$spec as ControllerTable>::GAINS.iter().find(|g| g.key == key),
                        ) else {
                            return false;
                        };
                        (g.set)(t, v);
                        true
                    } )+
                }
            }
        }

        /// The controller `name` of a scenario, built from its table.
        ///
        /// # Errors
        /// The table is missing (`controllers.NAME`), or a field is invalid (named).
        pub fn build(
            sc: &Scenario,
            name: ControllerName,
        ) -> Result<Box<dyn SimController>, ScenarioError> {
            let specs = &sc.controllers();
            let missing = || ScenarioError {
                file: None,
                field: format!("controllers.{name}"),
                message: format!(
                    "the scenario has no [controllers.{name}] table: the {name} controller's \
                     gains must be given (docs/scenarios.md)"
                ),
            };
            match name {
                ControllerName::Paper => Ok(Box::new(paper::PaperController::new(sc))),
                $( ControllerName::$variant =>
                    specs.$field.as_ref().ok_or_else(missing)?.build(sc), )+
            }
        }
    };
}

controllers! {
    /// PID with anti-windup (`dzctl_core::baseline::pid`).
    Pid(pid: pid::PidSpec),
    /// Linear ADRC (`dzctl_core::baseline::adrc`).
    Adrc(adrc: adrc::AdrcSpec),
    /// Sliding-mode control with a boundary layer (`dzctl_core::baseline::smc`).
    Smc(smc: smc::SmcSpec),
    /// The paper's design with quadratic Lyapunov functions (`dzctl_core::baseline::dsc`).
    Dsc(dsc: dsc::DscSpec),
}
