//! Plants of the form of Model (1)/(4): their true dynamics and, separately, the *known* terms
//! the observer and controller may use.

use dzctl_core::KnownTerms;

pub mod expression;
pub mod msd;
pub mod reactor;

pub use expression::ExpressionPlant;
pub use msd::MassSpringDamper;
pub use reactor::BatchReactor;

/// Largest plant state dimension supported by the simulator; a plant with more states is
/// rejected when the scenario is validated.
pub const MAX_PLANT_STATES: usize = 16;

/// Most extra recorded columns a plant may have; a plant with more is rejected when the
/// scenario is validated.
pub const MAX_EXTRAS: usize = 16;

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
    /// Names of the extra recorded columns (e.g. `v`), at most [`MAX_EXTRAS`].
    fn extra_names(&self) -> &'static [&'static str] {
        &[]
    }
    /// Values of the extra columns, same order as [`Plant::extra_names`].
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
