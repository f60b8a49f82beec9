//! The command r(t) fed to the reference model.

use crate::ph::PhModel;
use crate::signal::{validate_table, Signal, SignalError};
use crate::tagged::tagged_deserialize;
use serde::{Deserialize, Serialize};

/// How r(t) is given (in files: a table with `kind = "…"` and the variant's fields).
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Command {
    /// Piecewise constant: `initial` until the first step, then each `[time, value]` from its time.
    Steps {
        /// Value before the first step.
        initial: f64,
        /// `[time, value]` pairs, strictly increasing in time.
        #[serde(default)]
        steps: Vec<[f64; 2]>,
    },
    /// Piecewise-linear interpolation of a table, constant beyond its ends.
    Table {
        /// Strictly increasing times.
        t: Vec<f64>,
        /// Values of r at those times.
        r: Vec<f64>,
    },
    /// Appendix A: the base concentration giving `ph.ph_target` for the acid trajectory `a_tot`.
    Ph {
        /// The chemistry.
        ph: PhModel,
        /// Total acid concentration A_tot(t) (mol/L).
        a_tot: Signal,
    },
}

/// The file form of [`Command`], externally tagged (see [`crate::tagged`]).
#[derive(Deserialize)]
#[serde(remote = "Command", rename_all = "snake_case", deny_unknown_fields)]
enum CommandDef {
    Steps {
        initial: f64,
        #[serde(default)]
        steps: Vec<[f64; 2]>,
    },
    Table {
        t: Vec<f64>,
        r: Vec<f64>,
    },
    Ph {
        ph: PhModel,
        a_tot: Signal,
    },
}

tagged_deserialize!(Command, CommandDef, "command");

impl Command {
    /// r(t).
    #[must_use]
    pub fn eval(&self, t: f64) -> f64 {
        match self {
            Command::Steps { initial, steps } => {
                let mut r = *initial;
                for s in steps {
                    if t >= s[0] {
                        r = s[1];
                    } else {
                        break;
                    }
                }
                r
            }
            Command::Table { t: ts, r } => crate::signal::interpolate(ts, r, t),
            Command::Ph { ph, a_tot } => ph.base_for_ph(a_tot.eval(t)),
        }
    }

    /// The command ready for repeated evaluation (constants of the pH model computed once).
    #[must_use]
    pub fn prepare(&self) -> PreparedCommand<'_> {
        match self {
            Command::Ph { ph, a_tot } => {
                let (slope, offset) = ph.base_line();
                PreparedCommand::Ph {
                    slope,
                    offset,
                    a_tot,
                }
            }
            other => PreparedCommand::Direct(other),
        }
    }

    /// Times where r or its slope jumps (a square-wave acid trajectory's in `[0, horizon]`).
    #[must_use]
    pub fn breakpoints(&self, horizon: f64) -> Vec<f64> {
        match self {
            Command::Steps { steps, .. } => steps.iter().map(|s| s[0]).collect(),
            Command::Table { t, .. } => t.clone(),
            Command::Ph { a_tot, .. } => a_tot.breakpoints(horizon),
        }
    }

    /// Checks the command's numbers.
    ///
    /// # Errors
    /// A [`SignalError`] naming the offending part.
    pub fn validate(&self) -> Result<(), SignalError> {
        match self {
            Command::Steps { initial, steps } => {
                if !initial.is_finite() {
                    return Err(SignalError {
                        field: "initial".into(),
                        message: format!("initial = {initial} is not finite"),
                    });
                }
                let t: Vec<f64> = steps.iter().map(|s| s[0]).collect();
                let v: Vec<f64> = steps.iter().map(|s| s[1]).collect();
                if steps.is_empty() {
                    Ok(())
                } else {
                    validate_table(&t, &v, "steps", "steps")
                }
            }
            Command::Table { t, r } => validate_table(t, r, "t", "r"),
            Command::Ph { ph, a_tot } => {
                ph.validate().map_err(|(field, message)| SignalError {
                    field: format!("ph.{field}"),
                    message,
                })?;
                a_tot.validate().map_err(|e| e.within("a_tot"))
            }
        }
    }
}

/// A [`Command`] prepared by [`Command::prepare`]: same values, cheaper to evaluate.
#[derive(Clone, Copy, Debug)]
pub enum PreparedCommand<'a> {
    /// Evaluated as the command itself.
    Direct(&'a Command),
    /// Appendix A: `r = slope·A_tot(t) + offset` ([`PhModel::base_line`]).
    Ph {
        /// K_a/(K_a + H).
        slope: f64,
        /// K_w/H + carbonate charge − H − M_u.
        offset: f64,
        /// A_tot(t).
        a_tot: &'a Signal,
    },
}

impl PreparedCommand<'_> {
    /// r(t).
    #[must_use]
    pub fn eval(&self, t: f64) -> f64 {
        match self {
            PreparedCommand::Direct(c) => c.eval(t),
            PreparedCommand::Ph {
                slope,
                offset,
                a_tot,
            } => slope * a_tot.eval(t) + offset,
        }
    }
}
