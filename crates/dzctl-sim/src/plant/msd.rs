//! A mass–spring–damper (Remark 1 (ii)): x1 position, x2 velocity.

use super::check::{finite, positive, signal};
use super::{zero_signal, Plant, PlantError, Units, MAX_PLANT_STATES};
use crate::signal::Signal;
use dzctl_core::KnownTerms;
use serde::{Deserialize, Serialize};

/// `[plant]` with `kind = "mass_spring_damper"`, as written in the file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MassSpringDamperSpec {
    /// Mass m (kg); b = 1/m.
    pub mass: f64,
    /// Stiffness k (N/m), unknown to the controller.
    pub stiffness: f64,
    /// Damping c (N·s/m), unknown to the controller.
    pub damping: f64,
    /// External force d(t) (N).
    #[serde(default = "zero_signal")]
    pub disturbance: Signal,
    /// Initial position (m).
    pub x1_0: f64,
    /// Initial velocity (m/s).
    pub x2_0: f64,
}

impl MassSpringDamperSpec {
    /// Validates the fields and builds the plant.
    ///
    /// # Errors
    /// A [`PlantError`] naming the field: a mass not finite and positive, a non-finite
    /// stiffness, damping or initial state, or a bad disturbance signal.
    pub fn build(&self) -> Result<MassSpringDamper, PlantError> {
        positive("mass", self.mass)?;
        finite("stiffness", self.stiffness)?;
        finite("damping", self.damping)?;
        signal("disturbance", &self.disturbance)?;
        finite("x1_0", self.x1_0)?;
        finite("x2_0", self.x2_0)?;
        Ok(MassSpringDamper {
            mass: self.mass,
            stiffness: self.stiffness,
            damping: self.damping,
            disturbance: self.disturbance.clone(),
            x1_0: self.x1_0,
            x2_0: self.x2_0,
        })
    }
}

/// `m dx2/dt = −k x1 − c x2 + u + d(t)`, `dx1/dt = x2`.
///
/// In Model (1): `f_1ao = −1` (known exactly: `f_1a = −1`), `f_1b = 0`, `b = 1/m`,
/// `f_2o = −(k x1 + c x2)/m` unknown to the controller (stiffness and damping are not given to
/// it), `f_2c = 0`, `δ_2a = d(t)/m`. States: `[x1, x2]`.
#[derive(Clone, Debug, PartialEq)]
pub struct MassSpringDamper {
    /// Mass m (kg).
    pub mass: f64,
    /// Stiffness k (N/m), unknown to the controller.
    pub stiffness: f64,
    /// Damping c (N·s/m), unknown to the controller.
    pub damping: f64,
    /// External force d(t) (N).
    pub disturbance: Signal,
    /// Initial position (m).
    pub x1_0: f64,
    /// Initial velocity (m/s).
    pub x2_0: f64,
}

impl Plant for MassSpringDamper {
    fn dim(&self) -> usize {
        2
    }

    fn initial_state(&self) -> [f64; MAX_PLANT_STATES] {
        let mut x = [0.0; MAX_PLANT_STATES];
        x[..2].copy_from_slice(&[self.x1_0, self.x2_0]);
        x
    }

    fn derivative(&self, t: f64, x: &[f64], u: f64, dx: &mut [f64]) {
        dx[0] = x[1];
        dx[1] = (-self.stiffness * x[0] - self.damping * x[1] + u + self.disturbance.eval(t))
            / self.mass;
    }

    fn known(&self, _t: f64, _x: &[f64]) -> KnownTerms {
        KnownTerms {
            f_1a: -1.0,
            f_1b: 0.0,
            f_2c: 0.0,
        }
    }

    fn neg_f1a_range(&self) -> Option<(f64, f64)> {
        Some((1.0, 1.0))
    }

    fn breakpoints(&self, horizon: f64) -> Vec<f64> {
        self.disturbance.breakpoints(horizon)
    }

    fn has_jumps(&self) -> bool {
        self.disturbance.jumps()
    }

    fn units(&self) -> Units {
        Units {
            x1: "position (m)",
            x2: "velocity (m/s)",
            u: "force (N)",
            time: "t (s)",
        }
    }
}
