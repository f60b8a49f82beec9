//! Shared helpers of the baseline tests: small plants in the paper's model class, and the
//! closed loop of any baseline with a plant, through its continuous face (one ODE, RK4) or its
//! sampled face (the plant integrated with the input held).
#![allow(dead_code)]

use dzctl_core::baseline::{Law, SignalSet};
use dzctl_core::{Drive, Inputs, KnownTerms};

/// A plant of the model class `dx1/dt = −f_1a x2 + f_1b`, `dx2/dt = f_2c + b u + δ`.
pub trait Plant {
    /// Derivative of `[x1, x2]` under input `u` at time `t`.
    fn deriv(&self, t: f64, x: &[f64; 2], u: f64) -> [f64; 2];
    /// The known terms the controller is given at measurement `x1`.
    fn known(&self, x1: f64) -> KnownTerms;
}

/// Mass–spring–damper `ÿ = −w² y − 2ζw ẏ + b u + d(t)`: `x1 = y`, `x2 = ẏ`, `f_1a = −1`. The
/// spring, damper and `d` are unknown to the controller (`f_1b = f_2c = 0`). `w = ζ = 0` gives a
/// double integrator.
#[derive(Clone, Copy, Debug)]
pub struct Msd {
    pub w: f64,
    pub zeta: f64,
    pub b: f64,
    /// Constant disturbance.
    pub d: f64,
    /// Amplitude and frequency of a sine disturbance added to `d`.
    pub d_amp: f64,
    pub d_freq: f64,
}

impl Msd {
    pub fn double_integrator(b: f64, d: f64) -> Self {
        Self {
            w: 0.0,
            zeta: 0.0,
            b,
            d,
            d_amp: 0.0,
            d_freq: 0.0,
        }
    }

    pub fn disturbance(&self, t: f64) -> f64 {
        self.d + self.d_amp * (self.d_freq * t).sin()
    }
}

impl Plant for Msd {
    fn deriv(&self, t: f64, x: &[f64; 2], u: f64) -> [f64; 2] {
        [
            x[1],
            -self.w * self.w * x[0] - 2.0 * self.zeta * self.w * x[1]
                + self.b * u
                + self.disturbance(t),
        ]
    }
    fn known(&self, _x1: f64) -> KnownTerms {
        KnownTerms {
            f_1a: -1.0,
            f_1b: 0.0,
            f_2c: 0.0,
        }
    }
}

/// The batch reactor of the paper (eq. 98, constant volume), as in `common::Reactor`.
#[derive(Clone, Copy, Debug)]
pub struct Reactor {
    pub tau_v: f64,
    pub v: f64,
    pub c_mean: f64,
    pub amp: f64,
}

impl Reactor {
    pub fn new(amp: f64) -> Self {
        Self {
            tau_v: 0.1,
            v: 2.0,
            c_mean: 3.0,
            amp,
        }
    }
}

impl Plant for Reactor {
    fn deriv(&self, t: f64, x: &[f64; 2], u: f64) -> [f64; 2] {
        let cbi = self.c_mean * (1.0 + self.amp * (2.0 * std::f64::consts::PI * t).sin());
        [(cbi - x[0]) * x[1] / self.v, (u - x[1]) / self.tau_v]
    }
    fn known(&self, x1: f64) -> KnownTerms {
        KnownTerms {
            f_1a: -(self.c_mean - x1) / self.v,
            f_1b: 0.0,
            f_2c: 0.0,
        }
    }
}

/// One RK4 step of `dy/dt = f(t, y)`.
pub fn rk4<const M: usize>(
    f: impl Fn(f64, &[f64; M]) -> [f64; M],
    t: f64,
    y: &[f64; M],
    h: f64,
) -> [f64; M] {
    let add = |a: &[f64; M], b: &[f64; M], s: f64| {
        let mut o = *a;
        for i in 0..M {
            o[i] += s * b[i];
        }
        o
    };
    let k1 = f(t, y);
    let k2 = f(t + 0.5 * h, &add(y, &k1, 0.5 * h));
    let k3 = f(t + 0.5 * h, &add(y, &k2, 0.5 * h));
    let k4 = f(t + h, &add(y, &k3, h));
    let mut o = *y;
    for i in 0..M {
        o[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    }
    o
}

/// One recorded instant of a closed-loop run.
#[derive(Clone, Debug)]
pub struct Rec<S> {
    pub t: f64,
    pub x: [f64; 2],
    pub c: Vec<f64>,
    pub sig: S,
}

/// The continuous-time closed loop of plant and baseline, integrated with RK4 at step `h`
/// (the input is `sat(u_nc)` at every stage, as the continuous face defines it), recording every
/// `every` steps.
#[allow(clippy::too_many_arguments)]
pub fn run_continuous<L: Law<N>, const N: usize>(
    p: &L::Params,
    plant: &impl Plant,
    x0: [f64; 2],
    c0: [f64; N],
    r: impl Fn(f64) -> f64,
    drive: impl Fn(f64) -> Drive,
    t_end: f64,
    h: f64,
    every: usize,
) -> Vec<Rec<L::Signals>> {
    let mut x = x0;
    let mut c = c0;
    let steps = (t_end / h).round() as usize;
    let mut out = Vec::new();
    let eval = |t: f64, x: &[f64; 2], c: &[f64; N]| {
        let inp = Inputs {
            x1: x[0],
            r: r(t),
            known: plant.known(x[0]),
        };
        L::evaluate(p, c, &inp, drive(t))
    };
    for k in 0..=steps {
        let t = k as f64 * h;
        if k % every == 0 {
            let (_, sig) = eval(t, &x, &c);
            out.push(Rec {
                t,
                x,
                c: c.to_vec(),
                sig,
            });
        }
        if k == steps {
            break;
        }
        let mut y = vec![0.0; 2 + N];
        y[..2].copy_from_slice(&x);
        y[2..].copy_from_slice(&c);
        let f = |t: f64, y: &Vec<f64>| -> Vec<f64> {
            let xx = [y[0], y[1]];
            let mut cc = [0.0; N];
            cc.copy_from_slice(&y[2..]);
            let (d, sig) = eval(t, &xx, &cc);
            let dx = plant.deriv(t, &xx, sig.u());
            let mut o = vec![0.0; 2 + N];
            o[..2].copy_from_slice(&dx);
            o[2..].copy_from_slice(&d);
            o
        };
        let add = |a: &Vec<f64>, b: &Vec<f64>, s: f64| -> Vec<f64> {
            a.iter().zip(b).map(|(p, q)| p + s * q).collect()
        };
        let k1 = f(t, &y);
        let k2 = f(t + 0.5 * h, &add(&y, &k1, 0.5 * h));
        let k3 = f(t + 0.5 * h, &add(&y, &k2, 0.5 * h));
        let k4 = f(t + h, &add(&y, &k3, h));
        for i in 0..2 + N {
            y[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
        x = [y[0], y[1]];
        c.copy_from_slice(&y[2..]);
    }
    out
}

/// A sampled closed loop: `step` every `dt`, the plant integrated over each interval with the
/// output held (RK4, `sub` sub-steps). `step(k, x1, t)` returns the input to apply and the
/// recorded value.
pub fn run_sampled<R>(
    plant: &impl Plant,
    x0: [f64; 2],
    dt: f64,
    n: usize,
    sub: usize,
    mut step: impl FnMut(usize, f64, f64) -> (f64, R),
) -> Vec<(f64, [f64; 2], f64, R)> {
    let mut x = x0;
    let mut out = Vec::with_capacity(n);
    for k in 0..n {
        let t = k as f64 * dt;
        let (u, rec) = step(k, x[0], t);
        out.push((t, x, u, rec));
        let h = dt / sub as f64;
        for j in 0..sub {
            x = rk4(
                |tt, y: &[f64; 2]| plant.deriv(tt, y, u),
                t + j as f64 * h,
                &x,
                h,
            );
        }
    }
    out
}

pub fn max_abs(v: impl Iterator<Item = f64>) -> f64 {
    v.fold(0.0f64, |m, x| m.max(x.abs()))
}
