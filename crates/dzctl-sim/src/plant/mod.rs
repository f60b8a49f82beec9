//! Plants of the form of Model (1)/(4): their true dynamics and, separately, the *known* terms
//! the observer and controller may use.
//!
//! Each plant module owns its whole description: the scenario spec (`[plant]` with
//! `kind = "…"`, a serde struct that denies unknown fields), its validation and builder
//! (`XxxSpec::build`, errors naming the field), and its [`Plant`] impl. The registry at the end
//! of this file ([`PlantSpec`], [`PlantModel`]) holds one line per plant; adding a plant is its
//! module, its `pub mod` line and its registry line (`docs/adding-a-plant.md`).

use std::fmt;

use dzctl_core::KnownTerms;
use serde::{Deserialize, Serialize};

use crate::signal::Signal;

pub mod expression;
pub mod motor;
pub mod msd;
pub mod reactor;

pub use expression::ExpressionPlant;
pub use msd::MassSpringDamper;
pub use reactor::BatchReactor;

/// Largest plant state dimension supported by the simulator; a plant with more states is
/// rejected when the scenario is validated.
pub const MAX_PLANT_STATES: usize = 16;

/// A plant: true dynamics `dx/dt = f(t, x, u)` and the model terms known to the controller.
///
/// State index 0 is the measured output `x1` and index 1 the unmeasured `x2` of Model (1);
/// further states (such as the reactor's volume) follow.
pub trait Plant: Sync {
    /// Number of states (at most [`MAX_PLANT_STATES`]).
    fn dim(&self) -> usize;
    /// Initial state.
    fn initial_state(&self) -> [f64; MAX_PLANT_STATES];
    /// True dynamics for the applied input `u`.
    fn derivative(&self, t: f64, x: &[f64], u: f64, dx: &mut [f64]);
    /// The known terms `f_1a`, `f_1b`, `f_2c` (eqs. 4, 7) at time `t`.
    ///
    /// `x` is the plant state (length [`Plant::dim`]) with `x[0]` replaced by the measurement of
    /// `x1`. A plant may read only `x[0]` and the further states it declares measured (such as
    /// the reactor's integrated volume with `v_m = "plant"`); never `x[1]`, the unknown state
    /// of Model (1). The expression plant enforces this when its expressions are compiled.
    fn known(&self, t: f64, x: &[f64]) -> KnownTerms;
    /// Names of the extra recorded columns (e.g. `v`), any number: a run records all of them
    /// (its row buffer is sized from this list once per run).
    fn extra_names(&self) -> &'static [&'static str] {
        &[]
    }
    /// Values of the extra columns, same order as [`Plant::extra_names`]; `out` has exactly
    /// `extra_names().len()` entries.
    fn extra_values(&self, _t: f64, _x: &[f64], _out: &mut [f64]) {}
    /// Times in `[0, horizon]` where the plant's forcing or its slope is discontinuous
    /// (integration stops there). The horizon bounds the list: a square wave switches
    /// infinitely often.
    fn breakpoints(&self, _horizon: f64) -> Vec<f64> {
        Vec::new()
    }
    /// True when the forcing jumps at some of its breakpoints (steps, square waves), not only
    /// bends. The continuous runner then evaluates the plant strictly inside each segment
    /// (`1e-12` relative from its ends), so that a segment sees one side of every jump: the
    /// left value up to a switch, the right value after it.
    fn has_jumps(&self) -> bool {
        false
    }
    /// True when x1 can never decrease for any input in `[u_min, ∞)` (the batch reactor only
    /// adds base): a command below the current x1 is then unreachable.
    fn output_nondecreasing(&self, _u_min: f64) -> bool {
        false
    }
    /// The range of `−f_1a` over every state and time, when the known terms fix it without a run
    /// (a constant `f_1a`): the condition report of `dzctl check` needs it.
    fn neg_f1a_range(&self) -> Option<(f64, f64)> {
        None
    }
    /// Units of x1, x2 and u, for plot labels.
    fn units(&self) -> Units;
}

/// Units and names for labelling.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Units {
    /// Name and unit of x1, e.g. "C_b (mol/L)".
    pub x1: &'static str,
    /// Name and unit of x2.
    pub x2: &'static str,
    /// Name and unit of u.
    pub u: &'static str,
    /// Time unit.
    pub time: &'static str,
}

/// The true modelling errors of Theorem 1 at one instant, computed from the plant's true
/// derivative: `δ1 = dx1/dt − (−f_1a x2 + f_1b)` (eq. 4a) and
/// `δ2 = b_m u + f_2c − a_2 x2 − dx2/dt` (eqs. 9–11), so that `dx̄2/dt = −a_2 x̄2 + δ2` (eq. 10).
#[must_use]
pub fn true_deltas<P: Plant + ?Sized>(
    plant: &P,
    t: f64,
    x: &[f64],
    u: f64,
    a_2: f64,
    b_m: f64,
) -> (f64, f64) {
    let mut dx = [0.0; MAX_PLANT_STATES];
    let n = plant.dim();
    plant.derivative(t, x, u, &mut dx[..n]);
    let k = plant.known(t, x);
    let delta1 = dx[0] - (-k.f_1a * x[1] + k.f_1b);
    let delta2 = b_m * u + k.f_2c - a_2 * x[1] - dx[1];
    (delta1, delta2)
}

/// One classical RK4 step of length `h` of the plant with the input `u` held (the plant between
/// samples of a sampled-data run). `x.len()` is the plant's dimension.
pub fn rk4_held(plant: &dyn Plant, t: f64, x: &mut [f64], u: f64, h: f64) {
    let n = x.len();
    let mut k1 = [0.0; MAX_PLANT_STATES];
    let mut k2 = [0.0; MAX_PLANT_STATES];
    let mut k3 = [0.0; MAX_PLANT_STATES];
    let mut k4 = [0.0; MAX_PLANT_STATES];
    let mut tmp = [0.0; MAX_PLANT_STATES];
    plant.derivative(t, x, u, &mut k1[..n]);
    for i in 0..n {
        tmp[i] = x[i] + 0.5 * h * k1[i];
    }
    plant.derivative(t + 0.5 * h, &tmp[..n], u, &mut k2[..n]);
    for i in 0..n {
        tmp[i] = x[i] + 0.5 * h * k2[i];
    }
    plant.derivative(t + 0.5 * h, &tmp[..n], u, &mut k3[..n]);
    for i in 0..n {
        tmp[i] = x[i] + h * k3[i];
    }
    plant.derivative(t + h, &tmp[..n], u, &mut k4[..n]);
    for i in 0..n {
        x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    }
}

/// A rejected plant description: the field inside `[plant]` (e.g. `tau_v`, `rhs[1]`; empty for
/// the table as a whole) and what is wrong, with the value. A scenario reports it as
/// `plant.<field>`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct PlantError {
    /// Dotted path of the field inside the plant table.
    pub field: String,
    /// What is wrong, with the value.
    pub message: String,
}

impl fmt::Display for PlantError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.field.is_empty() {
            write!(f, "plant: {}", self.message)
        } else {
            write!(f, "plant.{}: {}", self.field, self.message)
        }
    }
}

impl std::error::Error for PlantError {}

/// Field checks shared by the plants' builders; each error names the field and the value.
pub mod check {
    use super::PlantError;
    use crate::signal::Signal;

    /// An error for `field`.
    pub fn err(field: impl Into<String>, message: impl Into<String>) -> PlantError {
        PlantError {
            field: field.into(),
            message: message.into(),
        }
    }

    /// `v` is finite and > 0.
    ///
    /// # Errors
    /// Otherwise, naming `field` and `v`.
    pub fn positive(field: &str, v: f64) -> Result<(), PlantError> {
        if v.is_finite() && v > 0.0 {
            Ok(())
        } else {
            Err(err(field, format!("must be a finite number > 0, got {v}")))
        }
    }

    /// `v` is finite and ≥ 0.
    ///
    /// # Errors
    /// Otherwise, naming `field` and `v`.
    pub fn nonneg(field: &str, v: f64) -> Result<(), PlantError> {
        if v.is_finite() && v >= 0.0 {
            Ok(())
        } else {
            Err(err(field, format!("must be a finite number >= 0, got {v}")))
        }
    }

    /// `v` is finite.
    ///
    /// # Errors
    /// Otherwise, naming `field` and `v`.
    pub fn finite(field: &str, v: f64) -> Result<(), PlantError> {
        if v.is_finite() {
            Ok(())
        } else {
            Err(err(field, format!("must be finite, got {v}")))
        }
    }

    /// The signal's numbers ([`Signal::validate`]), errors named `field.<inner field>`.
    ///
    /// # Errors
    /// The signal's first bad field.
    pub fn signal(field: &str, s: &Signal) -> Result<(), PlantError> {
        s.validate()
            .map_err(|e| err(format!("{field}.{}", e.field), e.message))
    }
}

/// The zero signal, the default of the plants' optional forcing fields.
pub(crate) fn zero_signal() -> Signal {
    Signal::Zero
}

/// Checks what the runner relies on of every built plant: 2 to [`MAX_PLANT_STATES`] states.
fn checked<P: Plant>(p: P) -> Result<P, PlantError> {
    let n = p.dim();
    if (2..=MAX_PLANT_STATES).contains(&n) {
        Ok(p)
    } else {
        Err(check::err(
            "",
            format!("has {n} states; a plant of Model (1) has 2 to {MAX_PLANT_STATES}"),
        ))
    }
}

/// A plant written by a library user: any `impl Plant` outside dzctl-sim, put into a scenario
/// with [`crate::scenario::Scenario::with_plant`]. It runs through the same pipeline as the
/// built-in plants (recording, metrics, claims, figures, every controller); a sweep, which
/// rebuilds each run's plant from the file's `[plant]`, does not carry it.
#[derive(Clone)]
pub struct UserPlant(pub std::sync::Arc<dyn Plant + Send + Sync>);

impl std::fmt::Debug for UserPlant {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "UserPlant({} states)", self.0.dim())
    }
}

impl PartialEq for UserPlant {
    /// The same plant object.
    fn eq(&self, other: &Self) -> bool {
        std::sync::Arc::ptr_eq(&self.0, &other.0)
    }
}

/// Generates the registry from one line per plant: `Variant(module::Spec) => module::Plant`.
/// The variant's name in snake case is the file's `kind`; the spec's `build` validates and
/// builds the plant.
macro_rules! plants {
    ($( $(#[$doc:meta])* $variant:ident($spec:ty) => $model:ty, )+) => {
        /// The plant and its parameters (in files: `[plant]` with `kind = "…"` and the plant's
        /// fields); one variant per plant kind, around the plant module's own spec.
        #[derive(Clone, Debug, PartialEq, Serialize)]
        #[serde(tag = "kind", rename_all = "snake_case")]
        #[non_exhaustive]
        pub enum PlantSpec {
            $( $(#[$doc])* $variant($spec), )+
        }

        /// The file form of [`PlantSpec`], externally tagged (see `crate::tagged`).
        #[derive(Deserialize)]
        #[serde(remote = "PlantSpec", rename_all = "snake_case", deny_unknown_fields)]
        enum PlantSpecDef {
            $( $variant($spec), )+
        }

        crate::tagged::tagged_deserialize!(PlantSpec, PlantSpecDef, "plant");

        /// The plant of a scenario, built. One scenario holds one, so the variants are not
        /// boxed (the expression plant is a few hundred bytes larger than the others).
        #[derive(Clone, Debug, PartialEq)]
        #[non_exhaustive]
        #[allow(clippy::large_enum_variant)]
        pub enum PlantModel {
            $( $(#[$doc])* $variant($model), )+
            /// A plant written outside dzctl-sim ([`UserPlant`]).
            User(UserPlant),
        }

        impl PlantSpec {
            /// Validates the spec and builds the plant.
            ///
            /// # Errors
            /// The plant's [`PlantError`], naming the field inside `[plant]`.
            pub fn build(&self) -> Result<PlantModel, PlantError> {
                match self {
                    $( PlantSpec::$variant(s) => checked(s.build()?).map(PlantModel::$variant), )+
                }
            }
        }

        impl PlantModel {
            /// The plant as a trait object.
            #[must_use]
            pub fn as_plant(&self) -> &dyn Plant {
                match self {
                    $( PlantModel::$variant(p) => p, )+
                    PlantModel::User(p) => &*p.0,
                }
            }
        }
    };
}

plants! {
    /// The batch reactor of eqs. (98)–(101).
    Reactor(reactor::ReactorSpec) => BatchReactor,
    /// A mass–spring–damper (Remark 1 (ii)).
    MassSpringDamper(msd::MassSpringDamperSpec) => MassSpringDamper,
    /// A plant written as expressions in the file (`docs/scenarios.md`).
    Expression(expression::ExpressionSpec) => ExpressionPlant,
    /// A DC motor's shaft angle, its speed lagging the voltage (`plant/motor.rs`).
    MotorPosition(motor::MotorPositionSpec) => motor::MotorPosition,
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A plant of `n` states that does nothing.
    struct Dim(usize);

    impl Plant for Dim {
        fn dim(&self) -> usize {
            self.0
        }
        fn initial_state(&self) -> [f64; MAX_PLANT_STATES] {
            [0.0; MAX_PLANT_STATES]
        }
        fn derivative(&self, _t: f64, _x: &[f64], _u: f64, _dx: &mut [f64]) {}
        fn known(&self, _t: f64, _x: &[f64]) -> KnownTerms {
            KnownTerms {
                f_1a: -1.0,
                f_1b: 0.0,
                f_2c: 0.0,
            }
        }
        fn units(&self) -> Units {
            Units {
                x1: "x1",
                x2: "x2",
                u: "u",
                time: "t",
            }
        }
    }

    /// The registry refuses a built plant the runner cannot hold (its state and sample buffers
    /// have `MAX_PLANT_STATES` entries; Model (1) needs x1 and x2), naming the plant table.
    #[test]
    fn registry_checks_the_dimension_of_every_plant() {
        for n in [2, MAX_PLANT_STATES] {
            assert!(checked(Dim(n)).is_ok(), "{n}");
        }
        for n in [0, 1, MAX_PLANT_STATES + 1] {
            let e = checked(Dim(n))
                .err()
                .unwrap_or_else(|| panic!("{n} accepted"));
            assert_eq!(e.field, "");
            assert!(e.message.contains(&format!("has {n} states")), "{e}");
            assert!(e.to_string().starts_with("plant: "), "{e}");
        }
    }
}
