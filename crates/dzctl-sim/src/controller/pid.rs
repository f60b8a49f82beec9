//! The PID of `dzctl_core::baseline::pid` (Åström & Hägglund, *Advanced PID Control*, ISA 2006,
//! Ch. 3) as a [`SimController`], with its scenario table `[controllers.pid]`.

use dzctl_core::baseline::pid::{self, AntiWindup, Pid};
use serde::{Deserialize, Serialize};

use super::{start_point, table_error, Baseline, ControllerTable, SimController, TableGain};
use crate::scenario::{Scenario, ScenarioError};
use crate::tune::Scale;

/// The anti-windup scheme in files.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum AntiWindupName {
    /// Back-calculation with time constant `t_t` (the default).
    #[default]
    BackCalculation,
    /// Conditional integration (clamping).
    ConditionalIntegration,
    /// No anti-windup.
    None,
}

/// `[controllers.pid]`: `u = sat(K(b r − y) + I − K T_d dy_f/dt)` with anti-windup; the limits are
/// `[controller]`'s. The PID acts on the command `r` itself (not on the reference model `y_d`:
/// its setpoint weight `b` is its own way of shaping a command step, docs/baselines.md).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PidSpec {
    /// K_p, the proportional gain (non-zero).
    pub k_p: f64,
    /// T_i, the integral time (> 0).
    pub t_i: f64,
    /// T_d, the derivative time (≥ 0; default 0, a PI).
    #[serde(default)]
    pub t_d: f64,
    /// N, the derivative filter ratio `T_f = T_d/N` (default 10, in Åström & Hägglund's 8–20).
    #[serde(default = "default_n_d")]
    pub n_d: f64,
    /// b, the setpoint weight of P (default 1, the textbook PID).
    #[serde(default = "one")]
    pub b: f64,
    /// `back_calculation` (default), `conditional_integration` or `none`.
    #[serde(default)]
    pub anti_windup: AntiWindupName,
    /// T_t, the tracking time constant of back-calculation (default `√(T_i T_d)`, Åström &
    /// Hägglund's rule of thumb, or `T_i/2` for a PI, where that rule gives 0).
    pub t_t: Option<f64>,
}

fn default_n_d() -> f64 {
    10.0
}
fn one() -> f64 {
    1.0
}

const RENAME: [(&str, &str); 1] = [("k", "k_p")];

impl PidSpec {
    /// The core parameters, with `[controller]`'s limits.
    #[must_use]
    pub fn params(&self, sc: &Scenario) -> pid::Params {
        let t_t = self.t_t.unwrap_or(if self.t_d > 0.0 {
            (self.t_i * self.t_d).sqrt()
        } else {
            0.5 * self.t_i
        });
        pid::Params {
            k: self.k_p,
            t_i: self.t_i,
            t_d: self.t_d,
            n_d: self.n_d,
            b: self.b,
            anti_windup: match self.anti_windup {
                AntiWindupName::BackCalculation => AntiWindup::BackCalculation { t_t },
                AntiWindupName::ConditionalIntegration => AntiWindup::ConditionalIntegration,
                AntiWindupName::None => AntiWindup::None,
            },
            u_min: sc.params().u_min,
            u_max: sc.params().u_max,
        }
    }
}

impl ControllerTable for PidSpec {
    /// The controller, at rest at the plant's `x1(t0)` with the start input.
    ///
    /// # Errors
    /// An invalid field, named `controllers.pid.FIELD`.
    fn build(&self, sc: &Scenario) -> Result<Box<dyn SimController>, ScenarioError> {
        let p = self.params(sc);
        let (y0, _, r0, u0) = start_point(sc);
        let (t_t, aw) = match p.anti_windup {
            AntiWindup::BackCalculation { t_t } => (Some(t_t), "back_calculation"),
            AntiWindup::ConditionalIntegration => (None, "conditional_integration"),
            _ => (None, "none"),
        };
        let json = serde_json::json!({
            "k_p": p.k, "t_i": p.t_i, "t_d": p.t_d, "n_d": p.n_d, "b": p.b,
            "anti_windup": aw, "t_t": t_t, "u_min": p.u_min, "u_max": p.u_max,
        });
        let c = Baseline::<Pid, { pid::N }>::new("pid", p, pid::at_rest(&p, y0, r0, u0), json)
            .map_err(|e| table_error("pid", &e, &RENAME))?;
        Ok(Box::new(c))
    }

    const GAINS: &'static [TableGain<Self>] = &[
        TableGain::new("k_p", |s| s.k_p, |s, v| s.k_p = v),
        TableGain::new("t_i", |s| s.t_i, |s, v| s.t_i = v),
        TableGain {
            key: "t_d",
            get: |s| s.t_d,
            set: |s, v| s.t_d = v,
            // no derivative action to start from: search up to the integral time
            range: |s, v0| (v0 == 0.0).then(|| (s.t_i / 1000.0, s.t_i, Scale::Log)),
        },
        TableGain {
            key: "b",
            get: |s| s.b,
            set: |s, v| s.b = v,
            // the setpoint weight is a fraction
            range: |_, _| Some((0.0, 1.0, Scale::Linear)),
        },
    ];
}
