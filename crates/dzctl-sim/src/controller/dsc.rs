//! The quadratic-Lyapunov ablation of the paper's design, `dzctl_core::baseline::dsc` (the
//! paper's eqs. 7–85 without dead zones; Swaroop et al., IEEE TAC 45(10) 2000; Polycarpou &
//! Ioannou, Automatica 32(3) 1996), as a [`SimController`], with its scenario table
//! `[controllers.dsc]`.

use dzctl_core::baseline::dsc::{self, Dsc};
use serde::{Deserialize, Serialize};

use super::{table_error, Baseline, ControllerTable, SimController, TableGain};
use crate::scenario::{Scenario, ScenarioError};

/// `[controllers.dsc]`. The observer gains default to `[observer]`'s (the same observer as the
/// paper's), κ to `observer.eps`; the control gains must be given, since the paper's Table 1
/// values make this design's e1 loop far too slow (docs/baselines.md, "Gains"). The limits are
/// `[controller]`'s; the initial states are the paper controller's (`observer.x1_hat0`, …).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DscSpec {
    /// k_c1, the gain on e1 in the virtual control (> 0).
    pub k_c1: f64,
    /// k_c2, the gain on e2 in the control law (> 0).
    pub k_c2: f64,
    /// τ_2, the DSC filter's time constant (> 0).
    pub tau_2: f64,
    /// κ, the width of the smooth sign `tanh(x̄1/κ)` (default `observer.eps`).
    pub kappa: Option<f64>,
    /// σ, the leakage of the update law (default 0, the plain ablation).
    #[serde(default)]
    pub sigma: f64,
    /// k_o (default `observer.k_o`).
    pub k_o: Option<f64>,
    /// a_2 (default `observer.a_2`).
    pub a_2: Option<f64>,
    /// γ_a (default `observer.gamma_a`).
    pub gamma_a: Option<f64>,
    /// γ_b (default `observer.gamma_b`).
    pub gamma_b: Option<f64>,
    /// a_m (default `controller.a_m`).
    pub a_m: Option<f64>,
    /// b_m (default `observer.b_m`).
    pub b_m: Option<f64>,
    /// Floor of `−f_1a` (default `controller.f1a_floor`).
    pub f1a_floor: Option<f64>,
}

impl DscSpec {
    /// The core parameters, with the scenario's defaults and limits.
    #[must_use]
    pub fn params(&self, sc: &Scenario) -> dsc::Params {
        let q = sc.params();
        dsc::Params {
            k_o: self.k_o.unwrap_or(q.k_o),
            a_2: self.a_2.unwrap_or(q.a_2),
            gamma_a: self.gamma_a.unwrap_or(q.gamma_a),
            gamma_b: self.gamma_b.unwrap_or(q.gamma_b),
            kappa: self.kappa.unwrap_or(q.eps),
            sigma: self.sigma,
            k_c1: self.k_c1,
            k_c2: self.k_c2,
            tau_2: self.tau_2,
            a_m: self.a_m.unwrap_or(q.a_m),
            b_m: self.b_m.unwrap_or(q.b_m),
            f1a_floor: self.f1a_floor.unwrap_or(q.f1a_floor),
            u_min: q.u_min,
            u_max: q.u_max,
        }
    }
}

impl ControllerTable for DscSpec {
    /// The controller, with the paper controller's initial observer and reference states.
    ///
    /// # Errors
    /// An invalid field, named `controllers.dsc.FIELD`.
    fn build(&self, sc: &Scenario) -> Result<Box<dyn SimController>, ScenarioError> {
        let p = self.params(sc);
        let i = sc.init();
        let x0 = [
            i.x1_hat,
            i.x2_hat,
            i.theta_hat[0],
            i.theta_hat[1],
            0.0,
            i.z1,
            i.y_d,
        ];
        let json = serde_json::json!({
            "k_c1": p.k_c1, "k_c2": p.k_c2, "tau_2": p.tau_2, "kappa": p.kappa,
            "sigma": p.sigma, "k_o": p.k_o, "a_2": p.a_2, "gamma_a": p.gamma_a,
            "gamma_b": p.gamma_b, "a_m": p.a_m, "b_m": p.b_m, "f1a_floor": p.f1a_floor,
            "u_min": p.u_min, "u_max": p.u_max,
        });
        let c = Baseline::<Dsc, { dsc::N }>::new("dsc", p, x0, json)
            .map_err(|e| table_error("dsc", &e, &[]))?;
        Ok(Box::new(c))
    }

    const GAINS: &'static [TableGain<Self>] = &[
        TableGain::new("k_c1", |s| s.k_c1, |s, v| s.k_c1 = v),
        TableGain::new("k_c2", |s| s.k_c2, |s, v| s.k_c2 = v),
        TableGain::new("tau_2", |s| s.tau_2, |s, v| s.tau_2 = v),
    ];
}
