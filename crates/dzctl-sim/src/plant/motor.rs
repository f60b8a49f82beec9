//! A DC motor's shaft angle (Remark 1's form with a first-order-lag actuator): x1 the angle,
//! x2 the speed, u the armature voltage.

use super::check::{finite, positive, signal};
use super::{zero_signal, Plant, PlantError, Units, MAX_PLANT_STATES};
use crate::signal::Signal;
use dzctl_core::KnownTerms;
use serde::{Deserialize, Serialize};

/// `[plant]` with `kind = "motor_position"`, as written in the file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MotorPositionSpec {
    /// Mechanical time constant τ_m (s), unknown to the controller.
    pub tau_m: f64,
    /// Steady-state speed per volt K_m (rad/(V·s)); b = K_m/τ_m, of which the controller is
    /// told `observer.b_m`.
    pub k_m: f64,
    /// Load w(t) as the speed it takes off in steady state (rad/s).
    #[serde(default = "zero_signal")]
    pub load: Signal,
    /// Initial angle θ(t0) (rad).
    pub theta0: f64,
    /// Initial speed ω(t0) (rad/s).
    pub omega0: f64,
}

impl MotorPositionSpec {
    /// Validates the fields and builds the plant.
    ///
    /// # Errors
    /// A [`PlantError`] naming the field: τ_m or K_m not finite and positive, a non-finite
    /// initial state, or a bad load signal.
    pub fn build(&self) -> Result<MotorPosition, PlantError> {
        positive("tau_m", self.tau_m)?;
        positive("k_m", self.k_m)?;
        signal("load", &self.load)?;
        finite("theta0", self.theta0)?;
        finite("omega0", self.omega0)?;
        Ok(MotorPosition {
            tau_m: self.tau_m,
            k_m: self.k_m,
            load: self.load.clone(),
            theta0: self.theta0,
            omega0: self.omega0,
        })
    }
}

/// The permanent-magnet DC motor with the armature inductance neglected:
///
/// ```text
/// dθ/dt = ω
/// τ_m dω/dt = K_m u − ω − w(t)
/// ```
///
/// from `J dω/dt = −B ω + K_t i − T_L`, `R i = u − K_e ω`, with `τ_m = J R/(B R + K_t K_e)`,
/// `K_m = K_t/(B R + K_t K_e)` and the load torque `T_L` as the speed `w = R T_L/(B R + K_t K_e)`
/// (Franklin, Powell & Emami-Naeini, *Feedback Control of Dynamic Systems*, §2.3, the motor's
/// transfer function `K_m/(s(τ_m s + 1))`).
///
/// In Model (1): `f_1ao = −1`, known exactly (`f_1a = −1`), `f_1b = 0`, `b = K_m/τ_m`,
/// `f_2o = −ω/τ_m` unknown to the controller, `f_2c = 0`, `δ_2a = −w(t)/τ_m`.
/// States: `[θ, ω]`; the load w(t) is recorded as the column `load`.
#[derive(Clone, Debug, PartialEq)]
pub struct MotorPosition {
    /// Mechanical time constant τ_m (s).
    pub tau_m: f64,
    /// Steady-state speed per volt K_m (rad/(V·s)).
    pub k_m: f64,
    /// Load w(t) (rad/s).
    pub load: Signal,
    /// Initial angle (rad).
    pub theta0: f64,
    /// Initial speed (rad/s).
    pub omega0: f64,
}

impl Plant for MotorPosition {
    fn dim(&self) -> usize {
        2
    }

    fn initial_state(&self) -> [f64; MAX_PLANT_STATES] {
        let mut x = [0.0; MAX_PLANT_STATES];
        x[..2].copy_from_slice(&[self.theta0, self.omega0]);
        x
    }

    fn derivative(&self, t: f64, x: &[f64], u: f64, dx: &mut [f64]) {
        dx[0] = x[1];
        dx[1] = (self.k_m * u - x[1] - self.load.eval(t)) / self.tau_m;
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

    fn extra_names(&self) -> &'static [&'static str] {
        &["load"]
    }

    fn extra_values(&self, t: f64, _x: &[f64], out: &mut [f64]) {
        out[0] = self.load.eval(t);
    }

    fn breakpoints(&self, horizon: f64) -> Vec<f64> {
        self.load.breakpoints(horizon)
    }

    fn has_jumps(&self) -> bool {
        self.load.jumps()
    }

    fn units(&self) -> Units {
        Units {
            x1: "angle θ (rad)",
            x2: "speed ω (rad/s)",
            u: "voltage (V)",
            time: "t (s)",
        }
    }
}
