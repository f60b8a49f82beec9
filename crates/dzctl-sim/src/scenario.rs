//! Scenario files (TOML): schema, parsing and validation. The schema is documented in
//! `docs/scenarios.md`; unknown fields are errors.

use std::fmt;
use std::path::Path;

use dzctl_core::{InitialState, ParamError, Params};
use serde::{Deserialize, Serialize};

use crate::command::Command;
use crate::controller::{ControllerName, ControllersSpec};
use crate::integrate::{Method, Tolerances};
use crate::plant::PlantError;
pub use crate::plant::{PlantModel, PlantSpec};
use crate::tagged;

/// A whole scenario as written in the file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScenarioFile {
    /// Short name, used for output file names.
    pub name: String,
    /// Free text.
    #[serde(default)]
    pub description: String,
    /// The plant.
    pub plant: PlantSpec,
    /// Observer parameters and initial states.
    pub observer: ObserverSpec,
    /// Controller parameters and initial states.
    pub controller: ControllerSpec,
    /// The open-loop phase at the start.
    #[serde(default)]
    pub open_loop: OpenLoopSpec,
    /// The command r(t).
    pub command: Command,
    /// Horizon, output and integrator settings.
    pub simulation: SimulationSpec,
    /// Sensor model (sampled-data runs only).
    #[serde(default)]
    pub sensor: SensorSpec,
    /// Thresholds of the claims report.
    #[serde(default)]
    pub claims: ClaimsSpec,
    /// Parameters of the baseline controllers (`[controllers.pid]`, …), for `dzctl compare`.
    #[serde(default, skip_serializing_if = "ControllersSpec::is_empty")]
    pub controllers: ControllersSpec,
}

/// Observer parameters (Theorem 1) and initial states.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObserverSpec {
    /// ε.
    pub eps: f64,
    /// k_o.
    pub k_o: f64,
    /// a_2.
    pub a_2: f64,
    /// γ_a.
    pub gamma_a: f64,
    /// γ_b.
    pub gamma_b: f64,
    /// b_m, the known control gain.
    pub b_m: f64,
    /// x̂1(t0); defaults to the plant's x1(t0).
    pub x1_hat0: Option<f64>,
    /// x̂2(t0).
    #[serde(default)]
    pub x2_hat0: f64,
    /// θ̂(t0).
    #[serde(default)]
    pub theta_hat0: [f64; 2],
}

/// How the controller's own states start when the loop closes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StartPolicy {
    /// Reference model at rest at x̂1 and T_1f = T_1 at the closure.
    Bumpless,
    /// Reference model and T_1f run from t0 with the initial values given.
    FromT0,
}

/// Where a bumpless start rests the reference model (`controller.bumpless_rest`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum RestAt {
    /// At x̂1.
    #[default]
    X1Hat,
    /// At the measured x1.
    X1,
}

impl RestAt {
    /// The core's form.
    #[must_use]
    pub fn core(self) -> dzctl_core::BumplessRest {
        match self {
            RestAt::X1Hat => dzctl_core::BumplessRest::Estimate,
            RestAt::X1 => dzctl_core::BumplessRest::Measurement,
        }
    }
}

/// Controller parameters (Theorem 2) and initial states.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControllerSpec {
    /// k_c1.
    pub k_c1: f64,
    /// k_c2.
    pub k_c2: f64,
    /// τ_T1.
    pub tau_t1: f64,
    /// k_f.
    pub k_f: f64,
    /// a_m, the reference-model pole.
    pub a_m: f64,
    /// u_min.
    pub u_min: f64,
    /// u_max.
    pub u_max: f64,
    /// Floor of −f_1a in the division of eq. (67).
    #[serde(default = "default_floor")]
    pub f1a_floor: f64,
    /// How the reference model and T_1f start.
    #[serde(default = "default_start")]
    pub start: StartPolicy,
    /// With `start = "bumpless"`: where the reference model rests at the closure, `"x1_hat"`
    /// (the observer's estimate, e1 = 0; the default) or `"x1"` (the measurement).
    #[serde(default)]
    pub bumpless_rest: RestAt,
    /// T_1f(t0) (used with `from_t0`).
    #[serde(default)]
    pub t1f0: f64,
    /// z1(t0) (used with `from_t0`; defaults to x̂1(t0)).
    pub z1_0: Option<f64>,
    /// y_d(t0) (used with `from_t0`; defaults to x̂1(t0)).
    pub y_d0: Option<f64>,
    /// β2 of the proof, for the condition report (None: the weakest, β2 → 1).
    pub beta2: Option<f64>,
}

fn default_floor() -> f64 {
    1e-6
}
fn default_start() -> StartPolicy {
    StartPolicy::Bumpless
}

/// The open-loop phase `[0, duration)` with constant input `u`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct OpenLoopSpec {
    /// Duration (time units of the plant); 0 closes the loop at t0.
    #[serde(default)]
    pub duration: f64,
    /// Applied input during the phase.
    #[serde(default)]
    pub u: f64,
}

/// Integrator method names in files.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MethodName {
    /// Variable-order BDF.
    Bdf,
    /// TR-BDF2.
    TrBdf2,
    /// ESDIRK3(4).
    Esdirk34,
    /// Tsitouras 5(4) (explicit).
    Tsit45,
}

impl From<MethodName> for Method {
    fn from(m: MethodName) -> Self {
        match m {
            MethodName::Bdf => Method::Bdf,
            MethodName::TrBdf2 => Method::TrBdf2,
            MethodName::Esdirk34 => Method::Esdirk34,
            MethodName::Tsit45 => Method::Tsit45,
        }
    }
}

/// Horizon, output sampling and integrator settings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimulationSpec {
    /// Final time.
    pub horizon: f64,
    /// Spacing of recorded rows.
    pub output_dt: f64,
    /// Integrator.
    #[serde(default = "default_method")]
    pub method: MethodName,
    /// Relative tolerance.
    #[serde(default = "default_rtol")]
    pub rtol: f64,
    /// Absolute tolerance.
    #[serde(default = "default_atol")]
    pub atol: f64,
    /// Sampled-data controller with this sample time (zero-order hold); absent: continuous.
    pub sample_time: Option<f64>,
    /// Largest RK4 step of the plant between samples (sampled-data runs).
    #[serde(default = "default_plant_step")]
    pub plant_max_step: f64,
    /// The controller this scenario runs (`run`, `check`, `sweep`, `sampling-study`, `bench`):
    /// `paper` (the default: `[observer]` and `[controller]`), or a baseline `pid`, `adrc`,
    /// `smc`, `dsc` with its `[controllers.NAME]` table.
    #[serde(default)]
    pub controller: ControllerName,
}

fn default_method() -> MethodName {
    MethodName::Bdf
}
fn default_rtol() -> f64 {
    1e-8
}
fn default_atol() -> f64 {
    1e-12
}
fn default_plant_step() -> f64 {
    1e-3
}

/// Measurement noise, applied at each controller sample.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct SensorSpec {
    /// Standard deviation of additive Gaussian noise on x1 (0: none).
    #[serde(default)]
    pub noise_std: f64,
    /// Seed of the noise.
    #[serde(default)]
    pub seed: u64,
}

/// Thresholds used by the claims report; each is documented in `docs/claims.md`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ClaimsSpec {
    /// Time after the loop closes from which "converges to and stays" claims are judged.
    #[serde(default = "default_settle")]
    pub settle_time: f64,
    /// A u reversal counts for chattering when it exceeds this fraction of `u_max − u_min`.
    #[serde(default = "default_chatter_amp")]
    pub chatter_amplitude: f64,
    /// Largest number of such reversals per time unit that is "no chattering".
    #[serde(default = "default_chatter_rate")]
    pub chatter_max_rate: f64,
    /// Largest fraction of closed-loop time with `u_nc` outside the limits that is "few moments".
    #[serde(default = "default_sat_fraction")]
    pub saturation_max_fraction: f64,
    /// Bound on `|x1 − y_d|` after settling that is "small"; default `2ε` (sum of the bands).
    pub tracking_bound: Option<f64>,
    /// Relative slack on band membership (round-off of the integrator).
    #[serde(default = "default_band_slack")]
    pub band_slack: f64,
    /// u_nc counts as saturated only beyond a limit by more than this fraction of
    /// `u_max − u_min` (round-off of the law at a limit is not saturation).
    #[serde(default = "default_sat_tolerance")]
    pub saturation_tolerance: f64,
}

fn default_sat_tolerance() -> f64 {
    1e-9
}

fn default_settle() -> f64 {
    1.0
}
fn default_chatter_amp() -> f64 {
    0.01
}
fn default_chatter_rate() -> f64 {
    2.0
}
fn default_sat_fraction() -> f64 {
    0.05
}
fn default_band_slack() -> f64 {
    1e-6
}

impl Default for ClaimsSpec {
    fn default() -> Self {
        Self {
            settle_time: default_settle(),
            chatter_amplitude: default_chatter_amp(),
            chatter_max_rate: default_chatter_rate(),
            saturation_max_fraction: default_sat_fraction(),
            tracking_bound: None,
            band_slack: default_band_slack(),
            saturation_tolerance: default_sat_tolerance(),
        }
    }
}

/// A rejected scenario file: which field and why. (A rejected sweep is a `sweep::SweepError`.)
#[derive(Clone, Debug, PartialEq)]
pub struct ScenarioError {
    /// The file, when known.
    pub file: Option<String>,
    /// Dotted path of the field (e.g. `observer.eps`), or empty for a syntax error.
    pub field: String,
    /// What is wrong, with the value.
    pub message: String,
}

impl fmt::Display for ScenarioError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if let Some(file) = &self.file {
            write!(f, "{file}: ")?;
        }
        if self.field.is_empty() {
            write!(f, "{}", self.message)
        } else {
            write!(f, "{}: {}", self.field, self.message)
        }
    }
}

impl std::error::Error for ScenarioError {}

impl From<PlantError> for ScenarioError {
    /// The plant's field inside `[plant]` becomes the dotted path `plant.<field>`.
    fn from(e: PlantError) -> Self {
        let field = if e.field.is_empty() {
            "plant".to_string()
        } else {
            format!("plant.{}", e.field)
        };
        serr(field, e.message)
    }
}

fn serr(field: impl Into<String>, message: impl Into<String>) -> ScenarioError {
    ScenarioError {
        file: None,
        field: field.into(),
        message: message.into(),
    }
}

/// A validated scenario, ready to run.
///
/// It owns what it validated and gives it out read-only: the sections of the file
/// ([`Scenario::simulation`], [`Scenario::command`], …), the plant built from `[plant]`, the
/// controller's parameters and initial states. It cannot be changed in place, so it cannot
/// become invalid: to change a field, edit a copy of [`Scenario::file`] and validate it again
/// ([`Scenario::from_file`]), or use [`Scenario::with_sample_time`],
/// [`Scenario::with_controller`] and [`Scenario::with_plant`].
#[derive(Clone, Debug, PartialEq)]
pub struct Scenario {
    file: ScenarioFile,
    plant: PlantModel,
    params: Params,
    init: InitialState,
    tol: Tolerances,
}

impl Scenario {
    /// The file as validated, defaults filled in (to write it back, or to edit a copy and
    /// validate it again).
    #[must_use]
    pub fn file(&self) -> &ScenarioFile {
        &self.file
    }

    /// The scenario's name (`name`).
    #[must_use]
    pub fn name(&self) -> &str {
        &self.file.name
    }

    /// Its description (`description`).
    #[must_use]
    pub fn description(&self) -> &str {
        &self.file.description
    }

    /// `[simulation]`: horizon, output grid, integrator, sample time, controller.
    #[must_use]
    pub fn simulation(&self) -> &SimulationSpec {
        &self.file.simulation
    }

    /// `[command]`: the set point r(t).
    #[must_use]
    pub fn command(&self) -> &Command {
        &self.file.command
    }

    /// `[open_loop]`: the phase before the loop closes.
    #[must_use]
    pub fn open_loop(&self) -> &OpenLoopSpec {
        &self.file.open_loop
    }

    /// `[sensor]`: measurement noise.
    #[must_use]
    pub fn sensor(&self) -> &SensorSpec {
        &self.file.sensor
    }

    /// `[claims]`: the windows and tolerances of the claims report.
    #[must_use]
    pub fn claims_spec(&self) -> &ClaimsSpec {
        &self.file.claims
    }

    /// `[observer]` as written (its parameters are in [`Scenario::params`]).
    #[must_use]
    pub fn observer_spec(&self) -> &ObserverSpec {
        &self.file.observer
    }

    /// `[controller]` as written: the paper controller's gains (in [`Scenario::params`]), the
    /// input limits every controller shares, the start policy, β2.
    #[must_use]
    pub fn controller_spec(&self) -> &ControllerSpec {
        &self.file.controller
    }

    /// `[controllers.NAME]`: the baselines' tables.
    #[must_use]
    pub fn controllers(&self) -> &ControllersSpec {
        &self.file.controllers
    }

    /// The plant, built from `[plant]` (or given with [`Scenario::with_plant`]).
    #[must_use]
    pub fn plant(&self) -> &dyn crate::plant::Plant {
        self.plant.as_plant()
    }

    /// The plant's model (which plant it is).
    #[must_use]
    pub fn plant_model(&self) -> &PlantModel {
        &self.plant
    }

    /// The paper controller's parameters (`[observer]`, `[controller]`), validated.
    #[must_use]
    pub fn params(&self) -> &Params {
        &self.params
    }

    /// The paper controller's initial states, defaults resolved.
    #[must_use]
    pub fn init(&self) -> &InitialState {
        &self.init
    }

    /// The integrator's tolerances.
    #[must_use]
    pub fn tol(&self) -> Tolerances {
        self.tol
    }

    /// Parses and validates TOML text.
    ///
    /// # Errors
    /// A [`ScenarioError`] for syntax errors, unknown fields, wrong types and invalid values.
    pub fn from_toml_str(text: &str) -> Result<Self, ScenarioError> {
        Self::from_file(parse_file(text)?)
    }

    /// Parses and validates a scenario given as a TOML value tree (e.g. converted from a Python
    /// `dict` or a JSON object) with the same structure as a file.
    ///
    /// # Errors
    /// A [`ScenarioError`] whose `field` is the dotted path of the offending key (`observer.eps`,
    /// `observer.theta_hat0[1]`, `observer.k_0` for an unknown key; the enclosing table for a
    /// missing one), and the
    /// validation errors of [`Scenario::from_file`].
    pub fn from_value(value: toml::Value) -> Result<Self, ScenarioError> {
        Self::from_file(file_from_value(value)?)
    }

    /// Reads, parses and validates a file; errors carry the file name.
    ///
    /// # Errors
    /// As [`Scenario::from_toml_str`], or the file cannot be read.
    pub fn load(path: &Path) -> Result<Self, ScenarioError> {
        let name = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| ScenarioError {
            file: Some(name.clone()),
            field: String::new(),
            message: format!("cannot read: {e}"),
        })?;
        Self::from_toml_str(&text).map_err(|mut e| {
            e.file = Some(name);
            e
        })
    }

    /// Validates an already-parsed file.
    ///
    /// # Errors
    /// A [`ScenarioError`] naming the field.
    pub fn from_file(file: ScenarioFile) -> Result<Self, ScenarioError> {
        let plant = file.plant.build()?;
        Self::from_file_and_plant(file, plant)
    }

    /// This scenario with a plant of the caller's (an `impl Plant` written outside dzctl-sim)
    /// in place of the file's `[plant]`, validated again with it: the observer's default
    /// initial state, the known terms at t0 and the limits are checked against the new plant.
    /// Everything else (controller, command, simulation, claims) stays the file's.
    ///
    /// # Errors
    /// A plant with fewer than 2 or more than [`crate::plant::MAX_PLANT_STATES`] states
    /// (field `plant`), or any validation error the scenario gives with it.
    pub fn with_plant<P: crate::plant::Plant + Send + Sync + 'static>(
        &self,
        plant: P,
    ) -> Result<Self, ScenarioError> {
        let n = plant.dim();
        if !(2..=crate::plant::MAX_PLANT_STATES).contains(&n) {
            return Err(serr(
                "plant",
                format!(
                    "the plant has {n} states; a plant of Model (1) has 2 to {}",
                    crate::plant::MAX_PLANT_STATES
                ),
            ));
        }
        let model = PlantModel::User(crate::plant::UserPlant(std::sync::Arc::new(plant)));
        Self::from_file_and_plant(self.file.clone(), model)
    }

    fn from_file_and_plant(file: ScenarioFile, plant: PlantModel) -> Result<Self, ScenarioError> {
        let o = &file.observer;
        let c = &file.controller;
        let params = Params {
            eps: o.eps,
            k_o: o.k_o,
            a_2: o.a_2,
            gamma_a: o.gamma_a,
            gamma_b: o.gamma_b,
            k_c1: c.k_c1,
            k_c2: c.k_c2,
            tau_t1: c.tau_t1,
            k_f: c.k_f,
            a_m: c.a_m,
            b_m: o.b_m,
            u_min: c.u_min,
            u_max: c.u_max,
            f1a_floor: c.f1a_floor,
        };
        params.validate().map_err(param_field)?;
        let x1_0 = plant.as_plant().initial_state()[0];
        let x1_hat0 = o.x1_hat0.unwrap_or(x1_0);
        let init = InitialState {
            x1_hat: x1_hat0,
            x2_hat: o.x2_hat0,
            theta_hat: o.theta_hat0,
            t1f: c.t1f0,
            z1: c.z1_0.unwrap_or(x1_hat0),
            y_d: c.y_d0.unwrap_or(x1_hat0),
        };
        init.validate().map_err(init_field)?;
        if let Some(b2) = c.beta2 {
            if !(b2 > 0.0 && b2 < 1.0) {
                return Err(serr(
                    "controller.beta2",
                    format!("beta2 = {b2} must lie in (0, 1)"),
                ));
            }
        }
        let s = &file.simulation;
        pos("simulation.horizon", s.horizon)?;
        pos("simulation.output_dt", s.output_dt)?;
        pos("simulation.atol", s.atol)?;
        pos("simulation.plant_max_step", s.plant_max_step)?;
        if !(s.rtol >= limits::MIN_RTOL && s.rtol < 1.0) {
            return Err(serr(
                "simulation.rtol",
                format!(
                    "rtol = {} must lie in [{:e}, 1): below it the integrator works on round-off",
                    dzctl_core::Num(s.rtol),
                    limits::MIN_RTOL
                ),
            ));
        }
        // a sampled run records at its samples: its rows follow the samples' limit
        limits::grid(
            "simulation.output_dt",
            "rows",
            if s.sample_time.is_some() {
                limits::MIN_SAMPLE_INTERVALS
            } else {
                limits::MIN_INTERVALS
            },
            s.horizon,
            s.output_dt,
        )?;
        if let Some(ts) = s.sample_time {
            pos("simulation.sample_time", ts)?;
            limits::grid(
                "simulation.sample_time",
                "controller samples",
                limits::MIN_SAMPLE_INTERVALS,
                s.horizon,
                ts,
            )?;
            limits::plant_steps(s.horizon, ts, s.plant_max_step)?;
        }
        let switches = plant.as_plant().breakpoints(s.horizon).len()
            + file.command.breakpoints(s.horizon).len();
        if switches > crate::signal::MAX_SWITCHES {
            return Err(serr(
                "plant",
                format!(
                    "more than {} discontinuities over the horizon {} (a square wave's period \
                     is too short for it)",
                    crate::signal::MAX_SWITCHES,
                    s.horizon
                ),
            ));
        }
        let ol = &file.open_loop;
        nonneg("open_loop.duration", ol.duration)?;
        if ol.duration >= s.horizon {
            return Err(serr(
                "open_loop.duration",
                format!(
                    "open_loop.duration = {} is not before the horizon {}",
                    ol.duration, s.horizon
                ),
            ));
        }
        if ol.duration > 0.0 {
            params
                .check_input("open_loop.u", ol.u)
                .map_err(|e| serr("open_loop.u", e.to_string()))?;
        }
        file.command
            .validate()
            .map_err(|e| serr(format!("command.{}", e.field), e.message))?;
        let sensor = &file.sensor;
        nonneg("sensor.noise_std", sensor.noise_std)?;
        if sensor.noise_std > 0.0 && s.sample_time.is_none() {
            return Err(serr(
                "sensor.noise_std",
                "measurement noise needs a sampled-data run: set simulation.sample_time",
            ));
        }
        let cl = &file.claims;
        nonneg("claims.settle_time", cl.settle_time)?;
        pos("claims.chatter_amplitude", cl.chatter_amplitude)?;
        nonneg("claims.chatter_max_rate", cl.chatter_max_rate)?;
        nonneg("claims.saturation_max_fraction", cl.saturation_max_fraction)?;
        nonneg("claims.band_slack", cl.band_slack)?;
        nonneg("claims.saturation_tolerance", cl.saturation_tolerance)?;
        if let Some(b) = cl.tracking_bound {
            pos("claims.tracking_bound", b)?;
        }
        let tol = Tolerances {
            rtol: s.rtol,
            atol: s.atol,
        };
        let sc = Self {
            file,
            plant,
            params,
            init,
            tol,
        };
        sc.file.controllers.validate(&sc)?;
        let chosen = sc.file.simulation.controller;
        if !sc.file.controllers.has(chosen) {
            return Err(serr(
                "simulation.controller",
                format!(
                    "controller = \"{chosen}\" needs a [controllers.{chosen}] table with its gains \
                     (docs/scenarios.md)"
                ),
            ));
        }
        Ok(sc)
    }

    /// The same scenario run by the sampled-data controller with sample time `ts`.
    ///
    /// # Errors
    /// `ts` not a finite positive number, or above the horizon.
    pub fn with_sample_time(&self, ts: f64) -> Result<Self, ScenarioError> {
        let mut file = self.file.clone();
        file.simulation.sample_time = Some(ts);
        Self::from_file_and_plant(file, self.plant.clone())
    }

    /// The same scenario run by the controller `name` (`simulation.controller`), validated
    /// again: a baseline needs its `[controllers.NAME]` table.
    ///
    /// # Errors
    /// The controller's table is missing (`simulation.controller`).
    pub fn with_controller(&self, name: ControllerName) -> Result<Self, ScenarioError> {
        let mut file = self.file.clone();
        file.simulation.controller = name;
        Self::from_file_and_plant(file, self.plant.clone())
    }

    /// Time at which the loop closes.
    #[must_use]
    pub fn t_close(&self) -> f64 {
        self.file.open_loop.duration
    }
}

/// Parses a scenario file's text. Every error names the dotted path of the field (through tagged
/// tables too, see the `tagged` module) and, where the parser knows it, the line.
///
/// # Errors
/// Syntax errors, unknown fields, wrong types, missing fields.
pub fn parse_file(text: &str) -> Result<ScenarioFile, ScenarioError> {
    let line_of = |span: Option<std::ops::Range<usize>>| {
        span.map(|s| text[..s.start.min(text.len())].matches('\n').count() + 1)
    };
    let de = toml::Deserializer::parse(text).map_err(|e| ScenarioError {
        file: None,
        field: String::new(),
        message: match line_of(e.span()) {
            Some(l) => format!("line {l}: {}", first_line(e.message())),
            None => first_line(e.message()).to_string(),
        },
    })?;
    serde_path_to_error::deserialize(de).map_err(|e| {
        let (field, msg) = tagged::join(&e.path().to_string(), e.inner().message());
        // Inside a tagged table the parser's span covers the whole table, not the field: the
        // dotted path is then the precise location.
        let message = match line_of(e.inner().span()) {
            Some(l) if !tagged::is_nested(e.inner().message()) => format!("{msg} (line {l})"),
            _ => msg,
        };
        ScenarioError {
            file: None,
            field,
            message,
        }
    })
}

fn first_line(s: &str) -> &str {
    s.lines().next().unwrap_or("")
}

/// Bounds on the work one run may ask for and on degenerate grids, checked when a scenario is
/// validated, before anything runs: every command (`run`, `reproduce`, `sweep`, `bench`,
/// `sampling-study`, a sample time given on the command line) meets the same limits.
pub mod limits {
    use super::{serr, ScenarioError};
    use dzctl_core::Num;

    /// Fewest intervals of the output grid over the horizon: fewer cannot show the response, and
    /// the claims' windows would hold one or two rows.
    pub const MIN_INTERVALS: f64 = 10.0;
    /// Fewest controller samples over the horizon of a sampled run (a sampling study goes up to
    /// sample times of a fifth of the horizon; with fewer the loop is at most switched on).
    pub const MIN_SAMPLE_INTERVALS: f64 = 4.0;
    /// Most rows of a run, and most controller samples of a sampled run.
    pub const MAX_POINTS: f64 = 5.0e7;
    /// Most RK4 steps of the plant in a sampled run (samples × sub-steps per sample).
    pub const MAX_PLANT_STEPS: f64 = 2.0e8;
    /// Smallest relative tolerance of the integrator.
    pub const MIN_RTOL: f64 = 1e-14;

    /// `horizon / step` intervals must lie in `[min, MAX_POINTS]`.
    pub(super) fn grid(
        field: &str,
        what: &str,
        min: f64,
        horizon: f64,
        step: f64,
    ) -> Result<(), ScenarioError> {
        let n = horizon / step;
        if n < min {
            return Err(serr(
                field,
                format!(
                    "{} = {} gives {n:.3} interval(s) over the horizon {}; at least {min} are \
                     needed",
                    field.rsplit('.').next().unwrap_or(field),
                    Num(step),
                    Num(horizon)
                ),
            ));
        }
        if n > MAX_POINTS {
            return Err(serr(
                field,
                format!(
                    "{} = {} gives {n:.3e} {what} over the horizon {}; at most {MAX_POINTS:e}",
                    field.rsplit('.').next().unwrap_or(field),
                    Num(step),
                    Num(horizon)
                ),
            ));
        }
        Ok(())
    }

    /// The plant's RK4 steps of a sampled run must not exceed `MAX_PLANT_STEPS`.
    pub(super) fn plant_steps(horizon: f64, ts: f64, max_step: f64) -> Result<(), ScenarioError> {
        let steps = (horizon / ts).floor() * (ts / max_step).ceil().max(1.0);
        if steps > MAX_PLANT_STEPS {
            return Err(serr(
                "simulation.plant_max_step",
                format!(
                    "plant_max_step = {} with sample_time = {} gives {steps:.3e} RK4 steps of the \
                     plant over the horizon {}; at most {MAX_PLANT_STEPS:e}",
                    Num(max_step),
                    Num(ts),
                    Num(horizon)
                ),
            ));
        }
        Ok(())
    }
}

/// Deserializes a value tree into `T`, naming the dotted path of the first bad key.
///
/// # Errors
/// The deserializer's message, with the path as the field.
pub(crate) fn from_value_with_path<T: serde::de::DeserializeOwned>(
    value: toml::Value,
) -> Result<T, ScenarioError> {
    serde_path_to_error::deserialize(value).map_err(|e| {
        let path = e.path().to_string();
        let path = if path == "." { String::new() } else { path };
        let (field, msg) = tagged::join(&path, e.inner().message());
        serr(field, first_line(&msg).trim_end().to_string())
    })
}

/// A scenario file from a value tree (a TOML table, or a Python dict converted to one).
///
/// # Errors
/// Not a table, or a key the file format does not accept, named by its dotted path.
pub fn file_from_value(value: toml::Value) -> Result<ScenarioFile, ScenarioError> {
    if !value.is_table() {
        return Err(serr(
            "",
            format!(
                "a scenario is a table of sections, got a {}",
                value.type_str()
            ),
        ));
    }
    from_value_with_path(value)
}

fn param_field(e: ParamError) -> ScenarioError {
    let section = match e.field {
        "eps" | "k_o" | "a_2" | "gamma_a" | "gamma_b" | "b_m" => "observer",
        _ => "controller",
    };
    serr(format!("{section}.{}", e.field), e.to_string())
}

fn init_field(e: ParamError) -> ScenarioError {
    let field = match e.field {
        "x1_hat" => "observer.x1_hat0",
        "x2_hat" => "observer.x2_hat0",
        "theta_hat[0]" | "theta_hat[1]" => "observer.theta_hat0",
        "t1f" => "controller.t1f0",
        "z1" => "controller.z1_0",
        _ => "controller.y_d0",
    };
    serr(field, e.to_string())
}

fn pos(field: &str, v: f64) -> Result<(), ScenarioError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(serr(field, format!("must be a finite number > 0, got {v}")))
    }
}

fn nonneg(field: &str, v: f64) -> Result<(), ScenarioError> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(serr(
            field,
            format!("must be a finite number >= 0, got {v}"),
        ))
    }
}
