//! The boundary-layer sliding-mode controller of `dzctl_core::baseline::smc` (Slotine & Li,
//! *Applied Nonlinear Control*, 1991, §7.1–7.2) as a [`SimController`], with its scenario table
//! `[controllers.smc]`.

use dzctl_core::baseline::smc::{self, Smc};
use serde::{Deserialize, Serialize};

use super::{start_point, table_error, Baseline, ControllerTable, SimController, TableGain};
use crate::scenario::{Scenario, ScenarioError};

/// `[controllers.smc]`: surface `s = ė + λe` on the observer's `(ŷ, v̂)`, law
/// `u_nc = (ÿ_d − f_0 − λė − k sat(s/φ))/b_0`, tracking the paper's reference model; the limits
/// are `[controller]`'s.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SmcSpec {
    /// λ, the surface slope (> 0).
    pub lambda: f64,
    /// k, the switching gain (> 0).
    pub k: f64,
    /// φ, the boundary-layer width (> 0).
    pub phi: f64,
    /// ω_o, the velocity observer's bandwidth (> 0).
    pub omega_o: f64,
    /// a_m, the reference-model pole (default `controller.a_m`).
    pub a_m: Option<f64>,
    /// b_m, the known input gain (default `observer.b_m`).
    pub b_m: Option<f64>,
    /// A fixed b_0 in place of `(−f_1a) b_m` (default: none).
    pub b0: Option<f64>,
    /// Floor of `−f_1a` (default `controller.f1a_floor`).
    pub f1a_floor: Option<f64>,
}

impl SmcSpec {
    /// The core parameters, with the scenario's defaults and limits.
    #[must_use]
    pub fn params(&self, sc: &Scenario) -> smc::Params {
        smc::Params {
            lambda: self.lambda,
            k: self.k,
            phi: self.phi,
            omega_o: self.omega_o,
            a_m: self.a_m.unwrap_or(sc.params().a_m),
            b_m: self.b_m.unwrap_or(sc.params().b_m),
            b0: self.b0,
            f1a_floor: self.f1a_floor.unwrap_or(sc.params().f1a_floor),
            u_min: sc.params().u_min,
            u_max: sc.params().u_max,
        }
    }
}

impl ControllerTable for SmcSpec {
    /// The controller, its observer at rest at the plant's `x1(t0)`.
    ///
    /// # Errors
    /// An invalid field, named `controllers.smc.FIELD`.
    fn build(&self, sc: &Scenario) -> Result<Box<dyn SimController>, ScenarioError> {
        let p = self.params(sc);
        let (y0, _, _, _) = start_point(sc);
        let json = serde_json::json!({
            "lambda": p.lambda, "k": p.k, "phi": p.phi, "omega_o": p.omega_o, "a_m": p.a_m,
            "b_m": p.b_m, "b0": p.b0, "f1a_floor": p.f1a_floor,
            "u_min": p.u_min, "u_max": p.u_max,
        });
        let c = Baseline::<Smc, { smc::N }>::new("smc", p, smc::at_rest(y0), json)
            .map_err(|e| table_error("smc", &e, &[]))?;
        Ok(Box::new(c))
    }

    const GAINS: &'static [TableGain<Self>] = &[
        TableGain::new("lambda", |s| s.lambda, |s, v| s.lambda = v),
        TableGain::new("k", |s| s.k, |s, v| s.k = v),
        TableGain::new("phi", |s| s.phi, |s, v| s.phi = v),
        TableGain::new("omega_o", |s| s.omega_o, |s, v| s.omega_o = v),
    ];
}
