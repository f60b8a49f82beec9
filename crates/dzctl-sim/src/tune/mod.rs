//! `dzctl tune`: a controller's gains optimised on one scenario (issue 11, item 4).
//!
//! - **Gains and bounds** ([`search_space`]): each controller's tunable gains, each searched in
//!   `[v0/R, v0·R]` around the scenario's own value `v0` with `R = `[`RANGE`] on a log scale
//!   (gains that span decades), except PID's setpoint weight `b ∈ [0, 1]` (linear) and a PID
//!   derivative time that starts at 0 (log over `[T_i/1000, T_i]`). Bounds relative to the
//!   scenario keep one rule valid across plants whose gains differ by orders of magnitude.
//!   The optimiser works in normalised coordinates `z ∈ [0, 1]^n`; a point outside the box is
//!   evaluated at its projection with a quadratic penalty on the distance ([`OUTSIDE_PENALTY`]).
//! - **Cost** ([`CostPreset`]): from the window metrics of `crate::performance` over the closed
//!   loop (error `r − y`), each term normalised by the value of the **paper controller with the
//!   scenario's gains** (ISE0, TV0, …), the same for every controller tuned, so that every
//!   controller is tuned for, and judged by, one cost and the tuned costs compare across
//!   controllers (the paper controller's untuned cost is `1 + λ + w_sat·s0` for the default,
//!   `1` for a preset): default `ISE/ISE0 + λ·TV(u)/TV0 + w_sat·(fraction of time saturated)`
//!   (issue 11: "ISE + λ·TV(u) with a penalty for saturation"), or `ise`, `iae`, `itae` alone. A
//!   run that fails, has faulty samples or gives a non-finite metric costs [`FAILED_COST`].
//! - **Optimiser**: `argmin`'s Nelder–Mead (Nelder & Mead, Comput. J. 7(4) 1965; argmin's
//!   coefficients α = 1, γ = 2, ρ = σ = 0.5). The initial simplex is the start point and `n`
//!   vertices displaced along each axis by a step drawn from a ChaCha8 RNG seeded by `seed`; its
//!   `n + 1` vertices are evaluated in parallel (rayon), the later steps of Nelder–Mead are
//!   sequential by nature. The search stops when the budget of cost evaluations is spent (an
//!   evaluation beyond it is refused) or when the simplex's cost spread falls below 1e-9.
//!   The result is the best evaluation of the history (the first in case of a tie).
//! - **Within the conditions** ([`Conditions`]): for the paper's controller, the search can be
//!   restricted by construction to Theorem 2's sufficient conditions, `k_c1·k_c2 ≥ 1/(4β2)`
//!   (eq. 96) and `k_f > ε` (eq. 90): `k_c2` is searched in `[max(lo, B/k_c1), hi]` with
//!   `B = 1/(4β2)` (`β2 = controller.beta2`, or the weakest bound `1/4`, β2 → 1, when it is not
//!   given, as `dzctl_core::condition_report` does), `k_f` in `[max(lo, ε), hi]`, each bound
//!   raised by a relative 1e-9 so that the strict inequalities hold after rounding.

use std::collections::HashMap;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

use argmin::core::{
    CostFunction, Error as ArgminError, Executor, IterState, Problem, Solver, State,
    TerminationReason, TerminationStatus, KV,
};
use argmin::solver::neldermead::NelderMead;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::Serialize;

use crate::compare::{measure, CompareError};
use crate::controller::{ControllerName, ControllersSpec};
use crate::performance::WindowMetrics;
use crate::scenario::{Scenario, ScenarioError, ScenarioFile};

/// The search range factor: a gain `v0` is searched in `[v0/RANGE, v0·RANGE]`.
pub const RANGE: f64 = 20.0;
/// Cost of a run that failed, had faulty samples or gave a non-finite metric (the paper
/// controller's untuned default cost is 1.1; a controller whose working runs cost more than this
/// would see failures preferred, so the cost is meant for gains that start near the reference).
pub const FAILED_COST: f64 = 1.0e3;
/// Weight of the squared distance of a point outside the normalised box `[0, 1]^n`.
pub const OUTSIDE_PENALTY: f64 = 100.0;
/// Default λ of the default cost.
pub const DEFAULT_LAMBDA: f64 = 0.1;
/// Default weight of the fraction of time saturated in the default cost.
pub const DEFAULT_W_SAT: f64 = 1.0;

/// Why a tune could not be made.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum TuneError {
    /// A bad argument (budget, controller, cost): exit 2 in the command line.
    #[error("{arg}: {message}")]
    Argument {
        /// The option, as [`TuneOptions`] names it (e.g. `budget`; the command line's
        /// `--budget`).
        arg: &'static str,
        /// What is wrong with it.
        message: String,
    },
    /// The scenario lacks a table or a gain is invalid.
    #[error("{0}")]
    Scenario(#[from] ScenarioError),
    /// The untuned controller's run failed, so the cost cannot be normalised.
    #[error("the untuned {controller} controller: {source}")]
    Start {
        /// The controller.
        controller: &'static str,
        /// The run's error.
        #[source]
        source: CompareError,
    },
    /// The untuned controller's metric needed by the cost is missing or not finite.
    #[error(
        "the untuned {controller} controller's {metric} is {value:?}: cannot normalise the cost"
    )]
    StartMetric {
        /// The controller.
        controller: &'static str,
        /// The metric.
        metric: &'static str,
        /// Its value.
        value: Option<f64>,
    },
    /// The optimiser failed.
    #[error("optimiser: {0}")]
    Optimiser(String),
}

/// How a gain is searched.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Scale {
    /// `v = lo·(hi/lo)^z`.
    Log,
    /// `v = lo + z·(hi − lo)`.
    Linear,
}

/// A gain's search range: `(lo, hi, scale)`.
pub type GainRange = (f64, f64, Scale);

/// One tunable gain.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Gain {
    /// Its key in the scenario table.
    pub name: &'static str,
    /// Its dotted field in the scenario file, e.g. `controllers.pid.k_p`.
    pub field: String,
    /// Lower bound.
    pub lo: f64,
    /// Upper bound.
    pub hi: f64,
    /// How it is searched.
    pub scale: Scale,
    /// The scenario's value.
    pub start: f64,
}

impl Gain {
    fn value(&self, z: f64) -> f64 {
        let z = z.clamp(0.0, 1.0);
        match self.scale {
            Scale::Log => self.lo * (self.hi / self.lo).powf(z),
            Scale::Linear => self.lo + z * (self.hi - self.lo),
        }
    }
    fn coordinate(&self, v: f64) -> f64 {
        let z = match self.scale {
            Scale::Log => (v / self.lo).ln() / (self.hi / self.lo).ln(),
            Scale::Linear => (v - self.lo) / (self.hi - self.lo),
        };
        if z.is_finite() {
            z.clamp(0.0, 1.0)
        } else {
            0.0
        }
    }
}

/// Theorem 2's conditions imposed on the paper controller's search.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Conditions {
    /// `B = 1/(4β2)`, the bound on `k_c1·k_c2` (eq. 96).
    pub kc_product_bound: f64,
    /// β2, if the scenario gives it.
    pub beta2: Option<f64>,
    /// ε, the bound on `k_f` (eq. 90).
    pub eps: f64,
}

impl Conditions {
    /// The conditions of `file`: β2 from `controller.beta2` (the weakest bound 1/4 without it).
    #[must_use]
    pub fn of(file: &ScenarioFile) -> Self {
        let beta2 = file.controller.beta2.filter(|b| *b > 0.0 && *b < 1.0);
        Self {
            kc_product_bound: beta2.map_or(0.25, |b| 1.0 / (4.0 * b)),
            beta2,
            eps: file.observer.eps,
        }
    }
}

/// Raises a bound by a relative 1e-9, so that `≥`/`>` hold after rounding.
fn above(b: f64) -> f64 {
    b * (1.0 + 1e-9) + f64::MIN_POSITIVE
}

/// The paper controller's gains, in `[controller]`.
const PAPER_GAINS: [&str; 4] = ["k_c1", "k_c2", "k_f", "tau_t1"];

/// The table and the keys of the gains of `name`, in search order.
fn gain_keys(name: ControllerName) -> (String, Vec<&'static str>) {
    match name {
        ControllerName::Paper => ("controller".into(), PAPER_GAINS.to_vec()),
        _ => (
            format!("controllers.{name}"),
            ControllersSpec::gain_keys(name),
        ),
    }
}

/// The gain `key` of `name` in `file` and its range when not the default; `None` without the
/// table.
fn gain_of(
    file: &ScenarioFile,
    name: ControllerName,
    key: &str,
) -> Option<(f64, Option<GainRange>)> {
    let c = &file.controller;
    match (name, key) {
        (ControllerName::Paper, "k_c1") => Some((c.k_c1, None)),
        (ControllerName::Paper, "k_c2") => Some((c.k_c2, None)),
        (ControllerName::Paper, "k_f") => Some((c.k_f, None)),
        (ControllerName::Paper, "tau_t1") => Some((c.tau_t1, None)),
        (ControllerName::Paper, _) => None,
        _ => file.controllers.gain(name, key),
    }
}

/// Sets the gain `key` of `name` in `file`.
fn set_gain(file: &mut ScenarioFile, name: ControllerName, key: &str, v: f64) {
    let c = &mut file.controller;
    match (name, key) {
        (ControllerName::Paper, "k_c1") => c.k_c1 = v,
        (ControllerName::Paper, "k_c2") => c.k_c2 = v,
        (ControllerName::Paper, "k_f") => c.k_f = v,
        (ControllerName::Paper, "tau_t1") => c.tau_t1 = v,
        (ControllerName::Paper, _) => {}
        _ => {
            file.controllers.set_gain(name, key, v);
        }
    }
}

/// The gains of `name` and their bounds, from the scenario's values (see the module docs).
///
/// # Errors
/// The scenario has no `[controllers.NAME]` table, or a starting gain is zero or not finite
/// (no relative range around it).
pub fn search_space(file: &ScenarioFile, name: ControllerName) -> Result<Vec<Gain>, TuneError> {
    let mut out = Vec::new();
    let (table, keys) = gain_keys(name);
    for key in keys {
        let field = format!("{table}.{key}");
        let (v0, range) = gain_of(file, name, key).ok_or_else(|| ScenarioError {
            file: None,
            field: table.clone(),
            message: format!(
                "the scenario has no [{table}] table: the {name} controller's gains must be given \
                 to start the search from (docs/scenarios.md)"
            ),
        })?;
        let (lo, hi, scale) = match range {
            Some(r) => r,
            None if v0.is_finite() && v0 != 0.0 => {
                let (a, b) = (v0 / RANGE, v0 * RANGE);
                (a.min(b), a.max(b), Scale::Log)
            }
            None => {
                return Err(ScenarioError {
                    file: None,
                    field,
                    message: format!(
                        "{v0} cannot start a search (its range is [v/{RANGE}, v·{RANGE}]): give a \
                         finite non-zero value"
                    ),
                }
                .into())
            }
        };
        out.push(Gain {
            name: key,
            field,
            lo,
            hi,
            scale,
            start: v0,
        });
    }
    Ok(out)
}

/// The cost a tune minimises.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
#[serde(tag = "preset", rename_all = "snake_case")]
pub enum CostPreset {
    /// `ISE/ISE0 + λ·TV(u)/TV0 + w_sat·(fraction of time saturated)`.
    Default {
        /// λ.
        lambda: f64,
        /// w_sat.
        w_sat: f64,
    },
    /// `ISE/ISE0`.
    Ise,
    /// `IAE/IAE0`.
    Iae,
    /// `ITAE/ITAE0`.
    Itae,
}

impl CostPreset {
    /// The preset called `s` (`default`, `ise`, `iae`, `itae`), the default with
    /// [`DEFAULT_LAMBDA`] and [`DEFAULT_W_SAT`].
    ///
    /// # Errors
    /// Any other name.
    pub fn parse(s: &str) -> Result<Self, TuneError> {
        match s {
            "default" => Ok(CostPreset::Default {
                lambda: DEFAULT_LAMBDA,
                w_sat: DEFAULT_W_SAT,
            }),
            "ise" => Ok(CostPreset::Ise),
            "iae" => Ok(CostPreset::Iae),
            "itae" => Ok(CostPreset::Itae),
            _ => Err(TuneError::Argument {
                arg: "cost",
                message: format!("unknown cost `{s}` (dzctl has: default, ise, iae, itae)"),
            }),
        }
    }

    /// The preset's name.
    #[must_use]
    pub fn name(&self) -> &'static str {
        match self {
            CostPreset::Default { .. } => "default",
            CostPreset::Ise => "ise",
            CostPreset::Iae => "iae",
            CostPreset::Itae => "itae",
        }
    }

    /// A one-line formula.
    #[must_use]
    pub fn formula(&self) -> String {
        match self {
            CostPreset::Default { lambda, w_sat } => {
                format!("ISE/ISE0 + {lambda}·TV(u)/TV0 + {w_sat}·saturated_fraction")
            }
            CostPreset::Ise => "ISE/ISE0".into(),
            CostPreset::Iae => "IAE/IAE0".into(),
            CostPreset::Itae => "ITAE/ITAE0".into(),
        }
    }
}

/// The normalisers of the cost: the metrics of the paper controller with the scenario's gains.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Normalisers {
    /// ISE0.
    pub ise: f64,
    /// IAE0.
    pub iae: f64,
    /// ITAE0.
    pub itae: f64,
    /// TV0 (1 when the untuned input never moves).
    pub tv: f64,
}

/// The metrics a cost reads, of one evaluation.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct CostTerms {
    /// ISE.
    pub ise: f64,
    /// IAE.
    pub iae: f64,
    /// ITAE.
    pub itae: f64,
    /// TV(u).
    pub tv: f64,
    /// Fraction of time saturated.
    pub saturated: f64,
}

impl CostTerms {
    fn of(w: &WindowMetrics) -> Option<Self> {
        let t = Self {
            ise: w.ise?,
            iae: w.iae?,
            itae: w.itae?,
            tv: w.u_total_variation?,
            saturated: w.saturated_fraction.unwrap_or(0.0),
        };
        [t.ise, t.iae, t.itae, t.tv, t.saturated]
            .iter()
            .all(|v| v.is_finite())
            .then_some(t)
    }

    fn cost(&self, preset: CostPreset, n: &Normalisers) -> f64 {
        match preset {
            CostPreset::Default { lambda, w_sat } => {
                self.ise / n.ise + lambda * self.tv / n.tv + w_sat * self.saturated
            }
            CostPreset::Ise => self.ise / n.ise,
            CostPreset::Iae => self.iae / n.iae,
            CostPreset::Itae => self.itae / n.itae,
        }
    }
}

/// What a tune is asked to do.
#[derive(Clone, Debug)]
pub struct TuneOptions {
    /// The controller.
    pub controller: ControllerName,
    /// The cost.
    pub cost: CostPreset,
    /// Budget of cost evaluations (the untuned runs, the reference of the cost and the start, not
    /// counted).
    pub budget: usize,
    /// Seed of the initial simplex.
    pub seed: u64,
    /// Restrict the paper controller's search to Theorem 2's conditions.
    pub within_conditions: bool,
}

/// One cost evaluation.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Evaluation {
    /// 1-based evaluation number.
    pub index: usize,
    /// The cost.
    pub cost: f64,
    /// The gains, in the order of the search space.
    pub gains: Vec<f64>,
    /// Why the run failed (cost [`FAILED_COST`]), if it did.
    pub failed: Option<String>,
}

/// A tune's outcome.
#[derive(Clone, Debug, Serialize)]
pub struct TuneResult {
    /// The controller.
    pub controller: &'static str,
    /// The cost.
    pub cost: CostPreset,
    /// Its formula.
    pub cost_formula: String,
    /// The budget.
    pub budget: usize,
    /// Evaluations made.
    pub evaluations: usize,
    /// The seed.
    pub seed: u64,
    /// The search space (bounds may be raised by the conditions).
    pub gains: Vec<Gain>,
    /// Theorem 2's conditions imposed, if any.
    pub conditions: Option<Conditions>,
    /// The normalisers of the cost (the paper controller with the scenario's gains).
    pub normalisers: Normalisers,
    /// The untuned cost.
    pub start_cost: f64,
    /// The untuned metrics.
    pub start_terms: CostTerms,
    /// The best cost found.
    pub tuned_cost: f64,
    /// Its gains.
    pub tuned: Vec<f64>,
    /// Its metrics.
    pub tuned_terms: Option<CostTerms>,
    /// The evaluation that found it.
    pub best_index: usize,
    /// Why the search stopped.
    pub stopped: String,
    /// Every evaluation, in order.
    #[serde(skip)]
    pub history: Vec<Evaluation>,
}

impl TuneResult {
    /// The tuned gains as `(dotted field, value)`.
    #[must_use]
    pub fn tuned_fields(&self) -> Vec<(&str, f64)> {
        self.gains
            .iter()
            .zip(&self.tuned)
            .map(|(g, v)| (g.field.as_str(), *v))
            .collect()
    }

    /// The tuned gains as a scenario fragment: one table (`[controller]` for the paper's
    /// controller, `[controllers.NAME]` for a baseline) with the tuned keys only. Merged into the
    /// scenario (`dzctl compare --params FILE`, or by hand) it replaces those keys and keeps the
    /// rest of the table.
    #[must_use]
    pub fn fragment(&self, scenario: &str) -> String {
        use std::fmt::Write;
        let table = self.gains.first().map_or("controller", |g| {
            g.field.rsplit_once('.').map_or("", |p| p.0)
        });
        let mut s = format!(
            "# Tuned by `dzctl tune` on scenario `{scenario}`: controller {}, cost {} ({}),\n\
             # budget {}, seed {}, {} evaluations; cost {} -> {}.\n\
             # Use: dzctl compare SCENARIO.toml --params THIS_FILE\n[{table}]\n",
            self.controller,
            self.cost.name(),
            self.cost_formula,
            self.budget,
            self.seed,
            self.evaluations,
            self.start_cost,
            self.tuned_cost
        );
        for (g, v) in self.gains.iter().zip(&self.tuned) {
            let _ = writeln!(s, "{} = {v:?}", g.name);
        }
        s
    }
}

/// Maps normalised coordinates to gains, with the conditions' reparametrisation.
#[derive(Clone, Debug)]
struct Space {
    gains: Vec<Gain>,
    conditions: Option<Conditions>,
}

impl Space {
    fn idx(&self, key: &str) -> Option<usize> {
        self.gains.iter().position(|g| g.name == key)
    }

    /// Gains of `z` (projected on the box).
    fn values(&self, z: &[f64]) -> Vec<f64> {
        let mut v: Vec<f64> = self.gains.iter().zip(z).map(|(g, z)| g.value(*z)).collect();
        if let (Some(c), Some(i1), Some(i2)) = (self.conditions, self.idx("k_c1"), self.idx("k_c2"))
        {
            // k_c2 in [max(lo, B/k_c1), hi]: k_c1·k_c2 ≥ B by construction (eq. 96).
            let g2 = &self.gains[i2];
            let lo = g2.lo.max(above(c.kc_product_bound / v[i1]));
            let g = Gain { lo, ..g2.clone() };
            v[i2] = g.value(z[i2]).max(lo);
        }
        v
    }

    /// Coordinates of gains (the inverse of [`Space::values`], clamped to the box).
    fn coordinates(&self, v: &[f64]) -> Vec<f64> {
        let mut z: Vec<f64> = self
            .gains
            .iter()
            .zip(v)
            .map(|(g, v)| g.coordinate(*v))
            .collect();
        if let (Some(c), Some(i1), Some(i2)) = (self.conditions, self.idx("k_c1"), self.idx("k_c2"))
        {
            let k1 = self.gains[i1].value(z[i1]);
            let g2 = &self.gains[i2];
            let g = Gain {
                lo: g2.lo.max(above(c.kc_product_bound / k1)),
                ..g2.clone()
            };
            z[i2] = g.coordinate(v[i2]);
        }
        z
    }
}

/// The cost of gains `v` of `name` on `file` (a pure function of `v`), why the run failed if it
/// did, and the metrics.
#[must_use]
pub fn evaluate(
    file: &ScenarioFile,
    name: ControllerName,
    preset: CostPreset,
    norm: &Normalisers,
    v: &[f64],
) -> (f64, Option<String>, Option<CostTerms>) {
    let sc = match Scenario::from_file(apply(file, name, v)) {
        Ok(sc) => sc,
        Err(e) => return (FAILED_COST, Some(e.to_string()), None),
    };
    match measure(&sc, name) {
        Ok(m) if m.faults > 0 => (
            FAILED_COST,
            Some(format!("{} faulty samples", m.faults)),
            None,
        ),
        Ok(m) => match CostTerms::of(&m.window) {
            Some(t) => {
                let c = t.cost(preset, norm);
                if c.is_finite() {
                    (c, None, Some(t))
                } else {
                    (FAILED_COST, Some(format!("cost {c}")), None)
                }
            }
            None => (
                FAILED_COST,
                Some("a metric is missing or not finite".into()),
                None,
            ),
        },
        Err(e) => (FAILED_COST, Some(e.to_string()), None),
    }
}

/// The context of one cost evaluation.
struct Objective<'a> {
    file: &'a ScenarioFile,
    name: ControllerName,
    space: &'a Space,
    preset: CostPreset,
    norm: Normalisers,
    budget: usize,
    count: AtomicUsize,
    cache: Mutex<HashMap<Vec<u64>, f64>>,
    history: Mutex<Vec<Evaluation>>,
    progress: &'a (dyn Fn(usize, f64) + Sync),
}

/// The refusal of an evaluation beyond the budget.
#[derive(Debug, thiserror::Error)]
#[error("budget of {0} cost evaluations spent")]
struct BudgetSpent(usize);

impl Objective<'_> {
    fn evaluate(&self, v: &[f64]) -> (f64, Option<String>, Option<CostTerms>) {
        evaluate(self.file, self.name, self.preset, &self.norm, v)
    }

    /// The penalised cost of `z` from the cost of its projection.
    fn penalised(z: &[f64], cost: f64) -> f64 {
        let d2: f64 = z.iter().map(|z| (z - z.clamp(0.0, 1.0)).powi(2)).sum();
        cost * (1.0 + OUTSIDE_PENALTY * d2) + OUTSIDE_PENALTY * d2
    }

    fn key(z: &[f64]) -> Vec<u64> {
        z.iter().map(|x| x.to_bits()).collect()
    }

    fn record(&self, z: &[f64], v: Vec<f64>, cost: f64, failed: Option<String>) {
        let mut h = self
            .history
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner);
        let index = h.len() + 1;
        h.push(Evaluation {
            index,
            cost,
            gains: v,
            failed,
        });
        drop(h);
        self.cache
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
            .insert(Self::key(z), cost);
        (self.progress)(index, cost);
    }

    /// Evaluates the points `zs` in parallel and records them in the order given.
    fn bulk(&self, zs: &[Vec<f64>]) {
        self.count.fetch_add(zs.len(), Ordering::SeqCst);
        let out: Vec<_> = zs
            .par_iter()
            .map(|z| {
                let v = self.space.values(z);
                let (c, f, _) = self.evaluate(&v);
                (v, Self::penalised(z, c), f)
            })
            .collect();
        for (z, (v, c, f)) in zs.iter().zip(out) {
            self.record(z, v, c, f);
        }
    }
}

/// The objective as argmin's problem (borrowed, so that its history outlives the executor).
struct ByRef<'a, 'b>(&'a Objective<'b>);

impl CostFunction for ByRef<'_, '_> {
    type Param = Vec<f64>;
    type Output = f64;

    fn cost(&self, z: &Vec<f64>) -> Result<f64, ArgminError> {
        self.0.cost(z)
    }
}

impl Objective<'_> {
    /// The cost of `z`: cached, refused beyond the budget, else evaluated and recorded.
    fn cost(&self, z: &[f64]) -> Result<f64, ArgminError> {
        if let Some(c) = self
            .cache
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
            .get(&Self::key(z))
        {
            return Ok(*c);
        }
        if self.count.fetch_add(1, Ordering::SeqCst) >= self.budget {
            return Err(BudgetSpent(self.budget).into());
        }
        let v = self.space.values(z);
        let (c, f, _) = self.evaluate(&v);
        let c = Self::penalised(z, c);
        self.record(z, v, c, f);
        Ok(c)
    }
}

/// A solver that stops when the objective's budget is spent.
struct Budgeted<'a, S> {
    inner: S,
    count: &'a AtomicUsize,
    budget: usize,
}

impl<O, S, I> Solver<O, I> for Budgeted<'_, S>
where
    S: Solver<O, I>,
    I: State,
{
    fn name(&self) -> &str {
        self.inner.name()
    }
    fn init(&mut self, problem: &mut Problem<O>, state: I) -> Result<(I, Option<KV>), ArgminError> {
        self.inner.init(problem, state)
    }
    fn next_iter(
        &mut self,
        problem: &mut Problem<O>,
        state: I,
    ) -> Result<(I, Option<KV>), ArgminError> {
        self.inner.next_iter(problem, state)
    }
    fn terminate(&mut self, state: &I) -> TerminationStatus {
        if self.count.load(Ordering::SeqCst) >= self.budget {
            return TerminationStatus::Terminated(TerminationReason::SolverExit(format!(
                "budget of {} cost evaluations spent",
                self.budget
            )));
        }
        self.inner.terminate(state)
    }
}

/// The spread of the cost over the simplex below which the search stops.
const SD_TOLERANCE: f64 = 1e-9;

/// Checks a tune before anything runs: `--within-conditions` only for the paper controller, the
/// controller's table and gains ([`search_space`], returned), and a budget of at least `n + 1`
/// evaluations for `n` gains (the initial simplex) and at most [`MAX_BUDGET`].
///
/// # Errors
/// [`TuneError::Argument`] naming the argument, or the scenario's missing or invalid table.
pub fn check(sc: &Scenario, opts: &TuneOptions) -> Result<Vec<Gain>, TuneError> {
    let name = opts.controller;
    if opts.within_conditions && name != ControllerName::Paper {
        return Err(TuneError::Argument {
            arg: "within_conditions",
            message: format!(
                "Theorem 2's conditions are the paper controller's; the {name} controller has none"
            ),
        });
    }
    let gains = search_space(sc.file(), name)?;
    let n = gains.len();
    if opts.budget > MAX_BUDGET {
        return Err(TuneError::Argument {
            arg: "budget",
            message: format!(
                "{} is above the limit of {MAX_BUDGET} cost evaluations",
                opts.budget
            ),
        });
    }
    if opts.budget < n + 1 {
        return Err(TuneError::Argument {
            arg: "budget",
            message: format!(
                "{} is too small: the {name} controller has {n} gains and the initial simplex \
                 needs {} cost evaluations",
                opts.budget,
                n + 1
            ),
        });
    }
    Ok(gains)
}

/// Tunes `opts.controller` on `sc` (see the module docs). `progress(evaluation, cost)` is called
/// after every evaluation.
///
/// # Errors
/// A bad argument ([`TuneError::Argument`]: budget below `n + 1` for `n` gains,
/// `--within-conditions` for a baseline), a missing table, or an untuned run that fails.
pub fn tune(
    sc: &Scenario,
    opts: &TuneOptions,
    progress: &(dyn Fn(usize, f64) + Sync),
) -> Result<TuneResult, TuneError> {
    let name = opts.controller;
    let file = sc.file();
    let mut gains = check(sc, opts)?;
    let n = gains.len();
    let conditions = opts.within_conditions.then(|| Conditions::of(file));
    if let Some(c) = conditions {
        // k_f > ε (eq. 90) and room for k_c1·k_c2 ≥ B (eq. 96) within the box.
        for g in &mut gains {
            match g.name {
                "k_f" if g.lo <= c.eps => {
                    g.lo = above(c.eps);
                    g.hi = g.hi.max(g.lo * RANGE);
                }
                "k_c1" => {
                    let hi2 = file.controller.k_c2 * RANGE;
                    g.lo = g.lo.max(above(c.kc_product_bound / hi2));
                    g.hi = g.hi.max(g.lo * RANGE);
                }
                _ => {}
            }
        }
    }
    // The normalisers: the paper controller with the scenario's gains, the same for every
    // controller, so that every controller is tuned for, and judged by, the same cost.
    let reference = measure(sc, ControllerName::Paper).map_err(|source| TuneError::Start {
        controller: "paper",
        source,
    })?;
    let terms = |metric: &'static str, v: Option<f64>| {
        v.filter(|x| x.is_finite()).ok_or(TuneError::StartMetric {
            controller: "paper",
            metric,
            value: v,
        })
    };
    let w = &reference.window;
    let nz = |x: f64| if x > 0.0 { x } else { 1.0 };
    let norm = Normalisers {
        ise: nz(terms("ISE", w.ise)?),
        iae: nz(terms("IAE", w.iae)?),
        itae: nz(terms("ITAE", w.itae)?),
        tv: nz(terms("TV(u)", w.u_total_variation)?),
    };
    // The untuned run of the controller tuned.
    let start = measure(sc, name).map_err(|source| TuneError::Start {
        controller: name.as_str(),
        source,
    })?;
    let w = &start.window;
    let start_terms = CostTerms::of(w).ok_or(TuneError::StartMetric {
        controller: name.as_str(),
        metric: "window metrics",
        value: None,
    })?;
    let start_cost = start_terms.cost(opts.cost, &norm);

    let space = Space {
        gains: gains.clone(),
        conditions,
    };
    let starts: Vec<f64> = gains.iter().map(|g| g.start).collect();
    let z0 = space.coordinates(&starts);
    let mut rng = ChaCha8Rng::seed_from_u64(opts.seed);
    let mut simplex = vec![z0.clone()];
    for i in 0..n {
        let mut z = z0.clone();
        let step: f64 = rng.random_range(0.1..0.3);
        let up: bool = rng.random();
        // Step into the box: down from the top, up from the bottom.
        z[i] = if (up && z[i] + step <= 1.0) || z[i] - step < 0.0 {
            z[i] + step
        } else {
            z[i] - step
        };
        simplex.push(z);
    }
    let obj = Objective {
        file,
        name,
        space: &space,
        preset: opts.cost,
        norm,
        budget: opts.budget,
        count: AtomicUsize::new(0),
        cache: Mutex::new(HashMap::new()),
        history: Mutex::new(Vec::new()),
        progress,
    };
    obj.bulk(&simplex);
    let nm = NelderMead::new(simplex)
        .with_sd_tolerance(SD_TOLERANCE)
        .map_err(|e| TuneError::Optimiser(e.to_string()))?;
    let solver = Budgeted {
        inner: nm,
        count: &obj.count,
        budget: opts.budget,
    };
    let run = Executor::new(ByRef(&obj), solver)
        .configure(|s: IterState<Vec<f64>, (), (), (), (), f64>| s.max_iters(u64::MAX))
        .run();
    let stopped = match run {
        Ok(r) => r
            .state()
            .get_termination_reason()
            .map_or_else(|| "stopped".to_string(), |t| t.text().to_string()),
        Err(e) if e.downcast_ref::<BudgetSpent>().is_some() => e.to_string(),
        Err(e) => return Err(TuneError::Optimiser(e.to_string())),
    };
    let history = obj
        .history
        .into_inner()
        .unwrap_or_else(std::sync::PoisonError::into_inner);
    let best = history
        .iter()
        .fold(None::<&Evaluation>, |b, e| match b {
            Some(b) if b.cost <= e.cost => Some(b),
            _ => Some(e),
        })
        .ok_or_else(|| TuneError::Optimiser("no evaluation".into()))?;
    // The metrics of the best gains (one more run, outside the budget, for the report).
    let tuned_terms = evaluate(file, name, opts.cost, &norm, &best.gains).2;
    Ok(TuneResult {
        controller: name.as_str(),
        cost: opts.cost,
        cost_formula: opts.cost.formula(),
        budget: opts.budget,
        evaluations: history.len(),
        seed: opts.seed,
        gains,
        conditions,
        normalisers: norm,
        start_cost,
        start_terms,
        tuned_cost: best.cost,
        tuned: best.gains.clone(),
        tuned_terms,
        best_index: best.index,
        stopped,
        history: history.clone(),
    })
}

/// The scenario file with the gains `gains` of `name` (in the order of [`search_space`]) set.
#[must_use]
pub fn apply(file: &ScenarioFile, name: ControllerName, gains: &[f64]) -> ScenarioFile {
    let mut f = file.clone();
    for (key, v) in gain_keys(name).1.into_iter().zip(gains) {
        set_gain(&mut f, name, key, *v);
    }
    f
}

/// Most cost evaluations one tune may spend.
pub const MAX_BUDGET: usize = 1_000_000;

mod fragment;
mod holdout;
mod report;

pub use fragment::{merge_tables, merge_text, merged_scenario};
pub use holdout::{holdout, Holdout};
pub use report::{history_csv, TuneReport};
