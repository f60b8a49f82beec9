//! A plant written in the scenario file: its right-hand side and known terms as expressions
//! ([`crate::expr`]), compiled once when the scenario is validated.
//!
//! ```toml
//! [plant]
//! kind = "expression"
//! parameters = { m = 1.0, k = 2.0, c = 0.8 }
//! states = ["x1", "x2"]          # x1 measured, x2 the unknown state of Model (1)
//! x0 = [0.0, 0.0]
//! rhs = ["x2", "(-k*x1 - c*x2 + u + 0.2*sin(1.3*t))/m"]
//! measured = []                  # further states the controller may read
//! [plant.known]                  # eqs. (4), (7): functions of t, x1, parameters, measured states
//! f_1a = "-1"
//! f_1b = "0"
//! f_2c = "0"
//! ```

use std::collections::BTreeMap;
use std::sync::{Mutex, OnceLock};

pub use super::PlantError;
use super::{check::err as perr, Plant, Units, MAX_PLANT_STATES};
use crate::expr::{Compiled, Func, NameError, Resolver, Switch, Symbol};
use crate::record::PAPER_COLUMNS;
use dzctl_core::KnownTerms;
use serde::{Deserialize, Serialize};

/// Slot of time in the evaluation array.
const T_SLOT: usize = 0;
/// Slot of the input u.
const U_SLOT: usize = 1;
/// Slot of state 0; state i is in slot `X_SLOT + i`.
const X_SLOT: usize = 2;
/// Length of the evaluation array.
const SLOTS: usize = X_SLOT + MAX_PLANT_STATES;

/// The known terms as written (eqs. 4, 7, 100).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct KnownSpec {
    /// `f_1a(t, x1, …)`, the known coefficient of x2 in eq. (4a) (`dx1/dt = −f_1a x2 + f_1b`).
    pub f_1a: String,
    /// `f_1b(t, x1, …)` of eq. (4a).
    #[serde(default = "zero")]
    pub f_1b: String,
    /// `f_2c(t, x1, …)` of eq. (7).
    #[serde(default = "zero")]
    pub f_2c: String,
}

fn zero() -> String {
    "0".to_string()
}

/// Plot labels of an expression plant (each defaults to the state's name, `u` and `t`).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct UnitsSpec {
    /// Label of x1, e.g. "level (m)".
    pub x1: Option<String>,
    /// Label of x2.
    pub x2: Option<String>,
    /// Label of u.
    pub u: Option<String>,
    /// Label of time, e.g. "t (s)".
    pub time: Option<String>,
}

/// `[plant]` with `kind = "expression"`, as written in the file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExpressionSpec {
    /// Named constants usable in every expression.
    #[serde(default)]
    pub parameters: BTreeMap<String, f64>,
    /// State names: at least 2; the first is the measured output x1, the second the unknown x2.
    pub states: Vec<String>,
    /// Initial state, one entry per state.
    pub x0: Vec<f64>,
    /// `dx_i/dt`, one expression per state, in `t`, `u`, the states and the parameters.
    pub rhs: Vec<String>,
    /// Further states (from the third on) the controller may read in its known terms.
    #[serde(default)]
    pub measured: Vec<String>,
    /// The known terms.
    pub known: KnownSpec,
    /// Further recorded columns: name → expression in `t`, the states and the parameters
    /// (after the columns of the states from the third on; in alphabetical order).
    #[serde(default)]
    pub outputs: BTreeMap<String, String>,
    /// Plot labels.
    #[serde(default)]
    pub units: UnitsSpec,
}

impl ExpressionSpec {
    /// Validates and compiles the plant ([`ExpressionPlant::build`]).
    ///
    /// # Errors
    /// As [`ExpressionPlant::build`].
    pub fn build(&self) -> Result<ExpressionPlant, PlantError> {
        ExpressionPlant::build(self)
    }
}

/// What an expression may use.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Context {
    /// The right-hand side: t, u, every state.
    Rhs,
    /// A known term: t, x1 and the measured states; never u or x2.
    Known,
    /// A recorded output: t and every state; not u.
    Output,
}

struct Names<'a> {
    spec: &'a ExpressionSpec,
    ctx: Context,
}

impl Names<'_> {
    fn list(&self) -> String {
        let mut v: Vec<&str> = vec!["t"];
        if self.ctx == Context::Rhs {
            v.push("u");
        }
        for (i, s) in self.spec.states.iter().enumerate() {
            let ok = match self.ctx {
                Context::Known => i == 0 || self.spec.measured.contains(s),
                _ => true,
            };
            if ok {
                v.push(s);
            }
        }
        v.extend(self.spec.parameters.keys().map(String::as_str));
        v.push("pi");
        v.join(", ")
    }
}

impl Resolver for Names<'_> {
    fn resolve(&self, name: &str) -> Result<Symbol, NameError> {
        let not_allowed = |why: String| NameError::NotAllowed {
            name: name.to_string(),
            why,
        };
        if name == "t" {
            return Ok(Symbol::Var(T_SLOT));
        }
        if name == "u" {
            return match self.ctx {
                Context::Rhs => Ok(Symbol::Var(U_SLOT)),
                Context::Known => Err(not_allowed(
                    "the input `u` cannot be used in a known term (eqs. 4, 7)".into(),
                )),
                Context::Output => Err(not_allowed(
                    "the input `u` cannot be used in an output (it is recorded as `u`)".into(),
                )),
            };
        }
        if let Some(i) = self.spec.states.iter().position(|s| s == name) {
            if self.ctx == Context::Known {
                if i == 1 {
                    return Err(not_allowed(format!(
                        "`{name}` is x2, the unknown state of Model (1): a known term cannot use it"
                    )));
                }
                if i > 1 && !self.spec.measured.iter().any(|m| m == name) {
                    return Err(not_allowed(format!(
                        "`{name}` is not measured: list it in plant.measured to use it in a \
                         known term"
                    )));
                }
            }
            return Ok(Symbol::Var(X_SLOT + i));
        }
        if let Some(v) = self.spec.parameters.get(name) {
            return Ok(Symbol::Const(*v));
        }
        Err(NameError::Unknown {
            name: name.to_string(),
            known: self.list(),
        })
    }

    fn time_slot(&self) -> Option<usize> {
        Some(T_SLOT)
    }
}

/// A plant of Model (1) given by expressions: `dx_i/dt = rhs_i(t, x, u)`, known terms
/// `f_1a`, `f_1b`, `f_2c` of `t`, `x1` and the measured states (eqs. 4, 7).
#[derive(Clone, Debug, PartialEq)]
pub struct ExpressionPlant {
    states: Vec<String>,
    x0: Vec<f64>,
    rhs: Vec<Compiled>,
    f_1a: Compiled,
    f_1b: Compiled,
    f_2c: Compiled,
    outputs: Vec<Compiled>,
    extra_names: &'static [&'static str],
    units: Units,
    switches: Vec<Switch>,
}

fn valid_name(s: &str) -> bool {
    let mut c = s.chars();
    matches!(c.next(), Some(f) if f.is_ascii_alphabetic() || f == '_')
        && c.all(|ch| ch.is_ascii_alphanumeric() || ch == '_')
}

fn check_name(field: &str, name: &str) -> Result<(), PlantError> {
    if !valid_name(name) {
        return Err(perr(
            field,
            format!("`{name}` is not a name (letters, digits and `_`, not starting with a digit)"),
        ));
    }
    if name == "t" || name == "u" || name == "pi" || Func::by_name(name).is_some() {
        return Err(perr(
            field,
            format!("`{name}` is reserved (t, u, pi and the function names)"),
        ));
    }
    Ok(())
}

/// Interned names: the plant interface hands out `&'static` names, and a scenario may be
/// validated many times (sweeps); each distinct name is stored once for the process.
fn intern(s: &str) -> &'static str {
    static POOL: OnceLock<Mutex<Vec<&'static str>>> = OnceLock::new();
    let mut pool = POOL
        .get_or_init(|| Mutex::new(Vec::new()))
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner);
    if let Some(&p) = pool.iter().find(|&&p| p == s) {
        return p;
    }
    let p: &'static str = Box::leak(s.to_string().into_boxed_str());
    pool.push(p);
    p
}

/// A list of interned names, itself interned.
fn intern_list(v: &[&'static str]) -> &'static [&'static str] {
    static POOL: OnceLock<Mutex<Vec<&'static [&'static str]>>> = OnceLock::new();
    let mut pool = POOL
        .get_or_init(|| Mutex::new(Vec::new()))
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner);
    if let Some(&p) = pool.iter().find(|&&p| p == v) {
        return p;
    }
    let p: &'static [&'static str] = Box::leak(v.to_vec().into_boxed_slice());
    pool.push(p);
    p
}

fn compile(
    spec: &ExpressionSpec,
    ctx: Context,
    field: &str,
    text: &str,
) -> Result<Compiled, PlantError> {
    Compiled::new(text, &Names { spec, ctx }).map_err(|e| perr(field, format!("{e} in \"{text}\"")))
}

impl ExpressionPlant {
    /// Validates and compiles a spec.
    ///
    /// # Errors
    /// A [`PlantError`] naming the field: fewer than 2 or more than [`MAX_PLANT_STATES`]
    /// states, a bad or repeated name, a wrong number of `x0` or `rhs` entries, a non-finite
    /// number, an expression that does not parse or uses a name it may not (an unknown name,
    /// `x2` or `u` in a known term), a switching function of time that is not affine in t,
    /// or an expression that is not finite at `t = 0`, `x = x0`, `u = 0`.
    pub fn build(spec: &ExpressionSpec) -> Result<Self, PlantError> {
        let n = spec.states.len();
        if n < 2 {
            return Err(perr(
                "states",
                format!(
                    "needs at least 2 states (x1 measured, x2 unknown), got {n}: {:?}",
                    spec.states
                ),
            ));
        }
        if n > MAX_PLANT_STATES {
            return Err(perr(
                "states",
                format!("has {n} states; at most {MAX_PLANT_STATES} are supported"),
            ));
        }
        for (name, v) in &spec.parameters {
            check_name(&format!("parameters.{name}"), name)?;
            if !v.is_finite() {
                return Err(perr(
                    format!("parameters.{name}"),
                    format!("must be finite, got {v}"),
                ));
            }
        }
        for (i, s) in spec.states.iter().enumerate() {
            let field = format!("states[{i}]");
            check_name(&field, s)?;
            if spec.states[..i].contains(s) {
                return Err(perr(field, format!("state `{s}` is named twice")));
            }
            if spec.parameters.contains_key(s) {
                return Err(perr(
                    field,
                    format!("`{s}` is both a state and a parameter"),
                ));
            }
        }
        if spec.x0.len() != n {
            return Err(perr(
                "x0",
                format!("has {} entries but states has {n}", spec.x0.len()),
            ));
        }
        for (i, v) in spec.x0.iter().enumerate() {
            if !v.is_finite() {
                return Err(perr(format!("x0[{i}]"), format!("must be finite, got {v}")));
            }
        }
        if spec.rhs.len() != n {
            return Err(perr(
                "rhs",
                format!("has {} entries but states has {n}", spec.rhs.len()),
            ));
        }
        for (i, m) in spec.measured.iter().enumerate() {
            let field = format!("measured[{i}]");
            match spec.states.iter().position(|s| s == m) {
                None => {
                    return Err(perr(
                        field,
                        format!("`{m}` is not a state (states: {})", spec.states.join(", ")),
                    ))
                }
                Some(0) => {
                    return Err(perr(
                        field,
                        format!("`{m}` is x1, always measured: list only further states"),
                    ))
                }
                Some(1) => {
                    return Err(perr(
                        field,
                        format!("`{m}` is x2, the unknown state of Model (1): never measured"),
                    ))
                }
                Some(_) => {}
            }
        }
        let rhs = spec
            .rhs
            .iter()
            .enumerate()
            .map(|(i, e)| compile(spec, Context::Rhs, &format!("rhs[{i}]"), e))
            .collect::<Result<Vec<_>, _>>()?;
        let k = &spec.known;
        let f_1a = compile(spec, Context::Known, "known.f_1a", &k.f_1a)?;
        let f_1b = compile(spec, Context::Known, "known.f_1b", &k.f_1b)?;
        let f_2c = compile(spec, Context::Known, "known.f_2c", &k.f_2c)?;
        let mut names: Vec<&'static str> = spec.states[2..].iter().map(|s| intern(s)).collect();
        let mut outputs = Vec::new();
        for (name, e) in &spec.outputs {
            let field = format!("outputs.{name}");
            check_name(&field, name)?;
            if spec.states.contains(name) || spec.parameters.contains_key(name) {
                return Err(perr(
                    field,
                    format!("`{name}` is already a state or a parameter"),
                ));
            }
            outputs.push(compile(spec, Context::Output, &field, e)?);
            names.push(intern(name));
        }
        for name in &names {
            if PAPER_COLUMNS.contains(name) || *name == "y" {
                return Err(perr(
                    "states",
                    format!("`{name}` would repeat a recorded column of the same name"),
                ));
            }
        }
        let u = &spec.units;
        let units = Units {
            x1: intern(u.x1.as_deref().unwrap_or(&spec.states[0])),
            x2: intern(u.x2.as_deref().unwrap_or(&spec.states[1])),
            u: intern(u.u.as_deref().unwrap_or("u")),
            time: intern(u.time.as_deref().unwrap_or("t")),
        };
        let mut switches = Vec::new();
        for c in rhs.iter().chain([&f_1a, &f_1b, &f_2c]) {
            switches.extend_from_slice(c.switches());
        }
        let plant = Self {
            states: spec.states.clone(),
            x0: spec.x0.clone(),
            rhs,
            f_1a,
            f_1b,
            f_2c,
            outputs,
            extra_names: intern_list(&names),
            units,
            switches,
        };
        plant.check_finite_at_t0(spec)?;
        Ok(plant)
    }

    fn check_finite_at_t0(&self, spec: &ExpressionSpec) -> Result<(), PlantError> {
        let v = self.slots(0.0, &self.x0, 0.0);
        let bad = |field: String, text: &str, value: f64| {
            perr(
                field,
                format!("\"{text}\" is {value} at t = 0 (x = x0, u = 0): not finite"),
            )
        };
        for (i, c) in self.rhs.iter().enumerate() {
            let r = c.eval(&v);
            if !r.is_finite() {
                return Err(bad(format!("rhs[{i}]"), &spec.rhs[i], r));
            }
        }
        let k = &spec.known;
        for (name, c, text) in [
            ("f_1a", &self.f_1a, &k.f_1a),
            ("f_1b", &self.f_1b, &k.f_1b),
            ("f_2c", &self.f_2c, &k.f_2c),
        ] {
            let r = c.eval(&v);
            if !r.is_finite() {
                return Err(bad(format!("known.{name}"), text, r));
            }
        }
        for ((name, text), c) in spec.outputs.iter().zip(&self.outputs) {
            let r = c.eval(&v);
            if !r.is_finite() {
                return Err(bad(format!("outputs.{name}"), text, r));
            }
        }
        Ok(())
    }

    /// The evaluation array: t, u, then the states.
    #[inline]
    fn slots(&self, t: f64, x: &[f64], u: f64) -> [f64; SLOTS] {
        let mut v = [0.0; SLOTS];
        v[T_SLOT] = t;
        v[U_SLOT] = u;
        let n = self.x0.len();
        v[X_SLOT..X_SLOT + n].copy_from_slice(&x[..n]);
        v
    }

    /// The state names.
    #[must_use]
    pub fn state_names(&self) -> &[String] {
        &self.states
    }
}

impl Plant for ExpressionPlant {
    fn dim(&self) -> usize {
        self.x0.len()
    }

    fn initial_state(&self) -> [f64; MAX_PLANT_STATES] {
        let mut x = [0.0; MAX_PLANT_STATES];
        x[..self.x0.len()].copy_from_slice(&self.x0);
        x
    }

    fn derivative(&self, t: f64, x: &[f64], u: f64, dx: &mut [f64]) {
        let v = self.slots(t, x, u);
        for (d, c) in dx.iter_mut().zip(&self.rhs) {
            *d = c.eval(&v);
        }
    }

    /// The known terms from `t`, `x[0]` and the measured states (the expressions cannot read
    /// any other state: checked when compiled).
    fn known(&self, t: f64, x: &[f64]) -> KnownTerms {
        let v = self.slots(t, x, 0.0);
        KnownTerms {
            f_1a: self.f_1a.eval(&v),
            f_1b: self.f_1b.eval(&v),
            f_2c: self.f_2c.eval(&v),
        }
    }

    fn extra_names(&self) -> &'static [&'static str] {
        self.extra_names
    }

    fn extra_values(&self, t: f64, x: &[f64], out: &mut [f64]) {
        let n = self.x0.len();
        let further = n - 2;
        for (o, xi) in out.iter_mut().zip(&x[2..n]) {
            *o = *xi;
        }
        let v = self.slots(t, x, 0.0);
        for (o, c) in out.iter_mut().skip(further).zip(&self.outputs) {
            *o = c.eval(&v);
        }
    }

    fn breakpoints(&self, horizon: f64) -> Vec<f64> {
        let mut b = Vec::new();
        for s in &self.switches {
            b.extend(s.times(horizon));
        }
        b
    }

    fn has_jumps(&self) -> bool {
        !self.switches.is_empty()
    }

    fn units(&self) -> Units {
        self.units
    }
}
