//! The linear ADRC of `dzctl_core::baseline::adrc` (Gao, ACC 2003; Han, IEEE TIE 56(3) 2009) as a
//! [`SimController`], with its scenario table `[controllers.adrc]`.

use dzctl_core::baseline::adrc::{self, Adrc};
use serde::{Deserialize, Serialize};

use super::{start_point, table_error, Baseline, ControllerTable, SimController, TableGain};
use crate::scenario::{Scenario, ScenarioError};

/// `[controllers.adrc]`: an extended-state observer with all three poles at `−ω_o` and the
/// tracking law with both poles at `−ω_c` (Gao's bandwidth parameterisation), tracking the
/// paper's reference model; the limits are `[controller]`'s.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AdrcSpec {
    /// ω_o, the observer bandwidth (> 0).
    pub omega_o: f64,
    /// ω_c, the closed-loop bandwidth (> 0).
    pub omega_c: f64,
    /// a_m, the reference-model pole (default `controller.a_m`).
    pub a_m: Option<f64>,
    /// b_m, the known input gain (default `observer.b_m`); `b_0 = (−f_1a) b_m`.
    pub b_m: Option<f64>,
    /// A fixed b_0 in place of `(−f_1a) b_m` (default: none).
    pub b0: Option<f64>,
    /// Floor of `−f_1a` (default `controller.f1a_floor`).
    pub f1a_floor: Option<f64>,
}

impl AdrcSpec {
    /// The core parameters, with the scenario's defaults and limits.
    #[must_use]
    pub fn params(&self, sc: &Scenario) -> adrc::Params {
        adrc::Params {
            omega_o: self.omega_o,
            omega_c: self.omega_c,
            a_m: self.a_m.unwrap_or(sc.params().a_m),
            b_m: self.b_m.unwrap_or(sc.params().b_m),
            b0: self.b0,
            f1a_floor: self.f1a_floor.unwrap_or(sc.params().f1a_floor),
            u_min: sc.params().u_min,
            u_max: sc.params().u_max,
        }
    }
}

impl ControllerTable for AdrcSpec {
    /// The controller, its observer at rest at the plant's `x1(t0)` with the start input.
    ///
    /// # Errors
    /// An invalid field, named `controllers.adrc.FIELD`.
    fn build(&self, sc: &Scenario) -> Result<Box<dyn SimController>, ScenarioError> {
        let p = self.params(sc);
        if let Some(b0) = p.b0 {
            if !(b0.is_finite() && b0 != 0.0) {
                return Err(ScenarioError {
                    file: None,
                    field: "controllers.adrc.b0".into(),
                    message: format!("b0 = {b0} must be finite and non-zero"),
                });
            }
        }
        let (y0, known, _, u0) = start_point(sc);
        let json = serde_json::json!({
            "omega_o": p.omega_o, "omega_c": p.omega_c, "a_m": p.a_m, "b_m": p.b_m,
            "b0": p.b0, "f1a_floor": p.f1a_floor, "u_min": p.u_min, "u_max": p.u_max,
        });
        let x0 = adrc::at_rest(&p, y0, &known, u0);
        let c = Baseline::<Adrc, { adrc::N }>::new("adrc", p, x0, json)
            .map_err(|e| table_error("adrc", &e, &[]))?;
        Ok(Box::new(c))
    }

    const GAINS: &'static [TableGain<Self>] = &[
        TableGain::new("omega_o", |s| s.omega_o, |s, v| s.omega_o = v),
        TableGain::new("omega_c", |s| s.omega_c, |s, v| s.omega_c = v),
    ];
}
