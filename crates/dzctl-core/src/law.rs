//! The continuous-time face: the time derivatives of every observer and controller state, so a
//! simulator can integrate controller and plant together as one ODE, as the paper does.

use crate::controller;
use crate::deadzone::saturate_input;
use crate::known::KnownTerms;
use crate::observer::ObserverState;
use crate::params::{InitialState, Params};
use crate::reference::ReferenceModel;

/// Number of observer and controller states: x̂1, x̂2, θ̂1, θ̂2, T_1f, z1, y_d.
pub const N_STATES: usize = 7;

/// Every state of observer and controller.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LoopState {
    /// Observer states (eq. 7).
    pub observer: ObserverState,
    /// T_1f, the filtered T_1 (eq. 76).
    pub t1f: f64,
    /// The reference model's two filter states.
    pub reference: ReferenceModel,
}

/// What the controller sees at one instant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Inputs {
    /// The measured output x1.
    pub x1: f64,
    /// The command r fed to the reference model.
    pub r: f64,
    /// The known model terms at this instant.
    pub known: KnownTerms,
}

/// What the controller's filters do while the loop is open (manual mode).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FilterPolicy {
    /// Reference model and T_1f evolve as in closed loop (the reference follows r from t0).
    Run,
    /// Reference model and T_1f are held; the caller starts them bumplessly with
    /// [`LoopState::start_bumpless`] when the loop closes.
    Hold,
}

/// Where the reference model rests when the loop closes bumplessly
/// ([`LoopState::start_bumpless_at`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum BumplessRest {
    /// At the observer's estimate x̂1: `e1 = x̂1 − y_d = 0` at the closure (the default).
    #[default]
    Estimate,
    /// At the measured x1: `y_d` starts at the measurement, `e1 = x̂1 − x1 = −x̄1` at the
    /// closure (the observer error, small while x̄1 stays in its band).
    Measurement,
}

/// Who sets the applied input.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Drive {
    /// Closed loop: `u = sat(u_nc)` (eq. 2).
    Auto,
    /// Open loop: the applied input is given (clamped to `[u_min, u_max]`); the observer
    /// integrates it so that its estimates are ready when the loop closes.
    Manual {
        /// The applied input.
        u: f64,
        /// What the reference model and T_1f do meanwhile.
        filters: FilterPolicy,
    },
}

/// Every signal users plot, at one instant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Signals {
    /// Measured x1.
    pub x1: f64,
    /// x̂1.
    pub x1_hat: f64,
    /// x̂2.
    pub x2_hat: f64,
    /// θ̂.
    pub theta_hat: [f64; 2],
    /// x̄1 = x̂1 − x1.
    pub x1_bar: f64,
    /// f_v1 (eq. 28).
    pub f_v1: f64,
    /// sat_x1 (eq. 46).
    pub sat_x1: f64,
    /// y_d.
    pub y_d: f64,
    /// ẏ_d.
    pub yd_dot: f64,
    /// e1 = x̂1 − y_d (eq. 58).
    pub e1: f64,
    /// sat_e1 (eq. 69).
    pub sat_e1: f64,
    /// T_1 (eq. 67).
    pub t1: f64,
    /// T_1f (eq. 76).
    pub t1f: f64,
    /// x_2df (eq. 75).
    pub x2df: f64,
    /// dx_2df/dt (eq. 80).
    pub dx2df: f64,
    /// e2 (eq. 74).
    pub e2: f64,
    /// u_nc (eq. 85), computed in manual mode too.
    pub u_nc: f64,
    /// The applied input u (eq. 2 in auto mode, the manual value otherwise).
    pub u: f64,
    /// `−f_1a` fell below the floor and the floor was used (see [`Params::f1a_floor`]).
    pub f1a_clamped: bool,
    /// In auto mode, u_nc lay outside `[u_min, u_max]`.
    pub saturated: bool,
}

impl LoopState {
    /// The state at t0.
    #[must_use]
    pub fn from_initial(init: &InitialState) -> Self {
        Self {
            observer: ObserverState {
                x1_hat: init.x1_hat,
                x2_hat: init.x2_hat,
                theta_hat: init.theta_hat,
            },
            t1f: init.t1f,
            reference: ReferenceModel {
                z1: init.z1,
                y_d: init.y_d,
            },
        }
    }

    /// The states as an array, in the order x̂1, x̂2, θ̂1, θ̂2, T_1f, z1, y_d.
    #[must_use]
    pub fn to_array(&self) -> [f64; N_STATES] {
        [
            self.observer.x1_hat,
            self.observer.x2_hat,
            self.observer.theta_hat[0],
            self.observer.theta_hat[1],
            self.t1f,
            self.reference.z1,
            self.reference.y_d,
        ]
    }

    /// Inverse of [`LoopState::to_array`].
    #[must_use]
    pub fn from_array(y: &[f64; N_STATES]) -> Self {
        Self {
            observer: ObserverState {
                x1_hat: y[0],
                x2_hat: y[1],
                theta_hat: [y[2], y[3]],
            },
            t1f: y[4],
            reference: ReferenceModel {
                z1: y[5],
                y_d: y[6],
            },
        }
    }

    /// True when every state is finite.
    #[must_use]
    pub fn is_finite(&self) -> bool {
        self.to_array().iter().all(|v| v.is_finite())
    }

    /// Starts the controller's own states bumplessly when the loop closes: the reference model
    /// at rest at x̂1 (so `e1 = 0`, `ẏ_d = 0`) and `T_1f = T_1` at that instant (so
    /// `dT_1f/dt = 0`). The observer states are kept: they have tracked the applied input.
    pub fn start_bumpless(&mut self, p: &Params, x1: f64, known: &KnownTerms) {
        self.start_bumpless_at(p, x1, known, BumplessRest::Estimate);
    }

    /// [`LoopState::start_bumpless`] with the reference model at rest where `rest` says: at x̂1
    /// (`e1 = 0`) or at the measurement x1 (`e1 = x̂1 − x1`). `ẏ_d = 0` either way, and
    /// `T_1f = T_1` (eq. 67) with that e1, so `dT_1f/dt = 0` at the closure.
    pub fn start_bumpless_at(
        &mut self,
        p: &Params,
        x1: f64,
        known: &KnownTerms,
        rest: BumplessRest,
    ) {
        let (y_d0, e1) = match rest {
            BumplessRest::Estimate => (self.observer.x1_hat, 0.0),
            BumplessRest::Measurement => (x1, self.observer.x1_hat - x1),
        };
        self.reference = ReferenceModel::at_rest(y_d0);
        let os = self.observer.signals(p, x1, known);
        let (t1, _, _) = controller::t1(p, known, os.g_1, e1, 0.0);
        self.t1f = t1;
    }

    /// Evaluates every signal and the time derivative of every state (eqs. 7, 48, 54, 58–85).
    ///
    /// The returned derivative has the same layout as the state. Nothing is allocated.
    #[must_use]
    #[inline]
    pub fn evaluate(&self, p: &Params, inp: &Inputs, drive: Drive) -> (LoopState, Signals) {
        self.evaluate_inline(p, inp, drive)
    }

    /// The time derivative alone, as [`LoopState::evaluate`] gives it (same formulas; the
    /// signals that only feed the output are not formed).
    #[must_use]
    #[inline]
    pub fn derivative(&self, p: &Params, inp: &Inputs, drive: Drive) -> LoopState {
        self.evaluate_inline(p, inp, drive).0
    }

    #[inline(always)]
    fn evaluate_inline(&self, p: &Params, inp: &Inputs, drive: Drive) -> (LoopState, Signals) {
        let k = &inp.known;
        let os = self.observer.signals(p, inp.x1, k);
        let yd_dot = self.reference.yd_dot(p.a_m);
        let cs = controller::signals(
            p,
            k,
            &self.observer,
            &os,
            self.reference.y_d,
            yd_dot,
            self.t1f,
        );
        let (u, saturated, filters_run) = match drive {
            Drive::Auto => {
                let u = saturate_input(cs.u_nc, p.u_min, p.u_max);
                (u, u != cs.u_nc, true)
            }
            Drive::Manual { u, filters } => (
                saturate_input(u, p.u_min, p.u_max),
                false,
                filters == FilterPolicy::Run,
            ),
        };
        let (dz1, dyd) = if filters_run {
            self.reference.derivative(p.a_m, inp.r)
        } else {
            (0.0, 0.0)
        };
        let deriv = LoopState {
            observer: ObserverState {
                x1_hat: os.dx1_hat,
                x2_hat: self.observer.dx2_hat(p, u, k),
                theta_hat: os.dtheta_hat,
            },
            t1f: if filters_run { cs.dt1f } else { 0.0 },
            reference: ReferenceModel { z1: dz1, y_d: dyd },
        };
        let sig = Signals {
            x1: inp.x1,
            x1_hat: self.observer.x1_hat,
            x2_hat: self.observer.x2_hat,
            theta_hat: self.observer.theta_hat,
            x1_bar: os.x1_bar,
            f_v1: os.f_v1,
            sat_x1: os.sat_x1,
            y_d: self.reference.y_d,
            yd_dot,
            e1: cs.e1,
            sat_e1: cs.sat_e1,
            t1: cs.t1,
            t1f: self.t1f,
            x2df: cs.x2df,
            dx2df: cs.dx2df,
            e2: cs.e2,
            u_nc: cs.u_nc,
            u,
            f1a_clamped: cs.f1a_clamped,
            saturated,
        };
        (deriv, sig)
    }
}
