//! Theorem 1 in open loop on the batch reactor: x̄1 = x̂1 − x1 reaches [−ε, ε] and stays (Tii),
//! θ̂ is non-decreasing and bounded (Ti), x̄2 decays (Tiii); with and without modelling error.

mod common;

use common::{case2, closed_loop, pack, rk4, unpack, zero_init, Reactor, N_CL};
use dzctl_core::{Drive, FilterPolicy, InitialState, LoopState, Params};

/// A persistent open-loop input (L/min), within [0, 0.2].
fn u_of(t: f64, mean: f64) -> f64 {
    mean * (1.0 + 0.5 * (2.0 * std::f64::consts::PI * t / 1.5).sin())
}

struct Run {
    t: Vec<f64>,
    x1_bar: Vec<f64>,
    x2_bar: Vec<f64>,
    theta: Vec<[f64; 2]>,
    x1: Vec<f64>,
}

/// Integrates plant and observer together (RK4, step h) for `t_end` minutes in open loop.
fn simulate(
    p: &Params,
    plant: &Reactor,
    x0: [f64; 2],
    init: InitialState,
    u_mean: f64,
    t_end: f64,
    h: f64,
) -> Run {
    let mut y = pack(&x0, &LoopState::from_initial(&init));
    let n = (t_end / h).round() as usize;
    let mut run = Run {
        t: Vec::with_capacity(n + 1),
        x1_bar: Vec::with_capacity(n + 1),
        x2_bar: Vec::with_capacity(n + 1),
        theta: Vec::with_capacity(n + 1),
        x1: Vec::with_capacity(n + 1),
    };
    let f = |tt: f64, yy: &[f64; N_CL]| {
        let drive = Drive::Manual {
            u: u_of(tt, u_mean),
            filters: FilterPolicy::Hold,
        };
        closed_loop(p, plant, tt, yy, 0.0, drive).0
    };
    for i in 0..=n {
        let t = i as f64 * h;
        let (x, s) = unpack(&y);
        run.t.push(t);
        run.x1_bar.push(s.observer.x1_hat - x[0]);
        run.x2_bar.push(s.observer.x2_hat - x[1]);
        run.theta.push(s.observer.theta_hat);
        run.x1.push(x[0]);
        if i < n {
            y = rk4(f, t, &y, h);
        }
    }
    run
}

/// First time x̄1 enters [−ε, ε] (linear interpolation between steps), and the index after it.
fn entry(run: &Run, eps: f64) -> Option<(f64, usize)> {
    (1..run.t.len()).find_map(|i| {
        let (a, b) = (run.x1_bar[i - 1], run.x1_bar[i]);
        if a.abs() > eps && b.abs() <= eps {
            let edge = eps * a.signum();
            let w = (a - edge) / (a - b);
            Some((run.t[i - 1] + w * (run.t[i] - run.t[i - 1]), i))
        } else {
            None
        }
    })
}

fn assert_theta_non_decreasing(run: &Run) {
    for w in run.theta.windows(2) {
        assert!(
            w[1][0] >= w[0][0] && w[1][1] >= w[0][1],
            "θ̂ decreased: {:?} -> {:?}",
            w[0],
            w[1]
        );
    }
}

/// Exact model: C_bi constant (δ1 = 0), b_m = b = 1/τ_v and a_2 = 1/τ_v (δ_2c = 0, so
/// x̄2 obeys dx̄2/dt = −a_2 x̄2 exactly, eq. 10).
#[test]
fn observer_converges_exact_model() {
    let p = case2();
    let eps = p.eps;
    let plant = Reactor::new(0.0);
    let u_mean = 0.02;
    let x0 = [0.005, u_of(0.0, u_mean)];
    let f0 = 9.0 * eps; // f_v1(0) for x̄1(0) = 10ε
    let init = InitialState {
        x1_hat: x0[0] + 10.0 * eps,
        x2_hat: x0[1],
        ..zero_init()
    };
    let t_end = 10.0;
    let run = simulate(&p, &plant, x0, init, u_mean, t_end, 1e-3);

    // Prediction. While x̄1 > ε (sat_x1 = 1) and x̄2 = 0, with f = f_v1 and y = φᵀθ̂:
    //   df/dt = −c f − y,  dy/dt = k f,  c = k_o + f_1a²/(4 a_2),  k = γ_a f_1a² + γ_b
    // (f_1a frozen at its initial value; x1 moves by < 0.03 over the transient, changing k
    // by < 2 %). From f(0) = f0, y(0) = 0: f = f0 e^{−αt}(cos ωt − (α/ω) sin ωt),
    // α = c/2, ω = √(k − α²), which first vanishes at t* = atan(ω/α)/ω.
    let f1a = plant.known(x0[0]).f_1a;
    let c = p.k_o + f1a * f1a / (4.0 * p.a_2);
    let k = p.gamma_a * f1a * f1a + p.gamma_b;
    let (alpha, omega) = (0.5 * c, (k - 0.25 * c * c).sqrt());
    let t_pred = (omega / alpha).atan() / omega;

    let (t_in, i_in) = entry(&run, eps).expect("x̄1 never entered the band");
    let stays = run.x1_bar[i_in..].iter().all(|v| v.abs() <= eps);
    let max_after = run.x1_bar[i_in..]
        .iter()
        .fold(0.0f64, |m, v| m.max(v.abs()));
    let theta_end = *run.theta.last().unwrap();
    let theta_at_entry = run.theta[i_in];
    println!(
        "exact model: entry at t = {t_in:.4} min (predicted {t_pred:.4}); max |x̄1| after = \
         {max_after:.3e} (eps {eps}); theta at entry {theta_at_entry:?}, at end {theta_end:?}; \
         final x̄1 {:.3e}",
        run.x1_bar.last().unwrap()
    );
    assert!(
        (t_in - t_pred).abs() < 0.03 * t_pred,
        "entry {t_in} vs predicted {t_pred}"
    );
    assert!(
        stays,
        "x̄1 left the band after entering it (max {max_after:.3e})"
    );
    assert_theta_non_decreasing(&run);
    // Ti with θ = 0 (no modelling error): V = ½ f_v1² + ½ θ̂ᵀΓ⁻¹θ̂ is non-increasing (eq. 55),
    // so θ̂ᵀΓ⁻¹θ̂ + f_v1² ≤ f0² at every instant.
    for (i, th) in run.theta.iter().enumerate() {
        let fv = dzctl_core::deadzone::f_v1(run.x1_bar[i], eps);
        let v2 = th[0] * th[0] / p.gamma_a + th[1] * th[1] / p.gamma_b + fv * fv;
        assert!(
            v2 <= f0 * f0 * (1.0 + 1e-9),
            "2V = {v2:.3e} > 2V(0) = {:.3e} at t = {}",
            f0 * f0,
            run.t[i]
        );
    }
    // Inside the band f_v1 = 0, so θ̂ stops: bounded, equal to its value at entry (to the
    // one RK4 step that straddles the edge).
    for j in 0..2 {
        assert!((theta_end[j] - theta_at_entry[j]).abs() <= 1e-6 * theta_end[j].max(1e-12));
    }
    // Tiii: x̄2(0) = 0 stays 0 (the x2 error dynamics are exact).
    assert!(run.x2_bar.iter().all(|v| v.abs() < 1e-12));
}

/// Tiii: with an exact model, x̄2 decays as e^{−a_2 t} (eq. 10 with δ2 = 0).
#[test]
fn x2_error_decays_at_rate_a2() {
    let p = case2();
    let plant = Reactor::new(0.0);
    let u_mean = 0.05;
    let x0 = [0.0, u_of(0.0, u_mean)];
    let init = zero_init();
    let run = simulate(&p, &plant, x0, init, u_mean, 1.0, 1e-3);
    let e0 = run.x2_bar[0];
    let mut worst = 0.0f64;
    for (t, e) in run.t.iter().zip(&run.x2_bar) {
        let exact = e0 * (-p.a_2 * t).exp();
        worst = worst.max((e - exact).abs() / e0.abs());
    }
    println!("x̄2 vs x̄2(0) e^(-a2 t): max rel dev {worst:.3e}");
    // RK4 with a_2 h = 0.01: relative error ≈ (a_2 h)^4/120 · a_2 t ≲ 1e-9.
    assert!(worst < 1e-7);
}

/// Tii with modelling error: C_bi oscillates by ±8 % around the mean used in f_1a, so
/// δ1 = (C_bi − C̄_bi) x2 / v ≠ 0; a larger input makes it matter. x̄1 still ends in the band.
#[test]
fn observer_converges_with_model_error() {
    let p = case2();
    let eps = p.eps;
    let plant = Reactor::new(0.08);
    let u_mean = 0.12;
    let x0 = [0.0, u_of(0.0, u_mean)];
    let init = InitialState {
        x1_hat: x0[0] + 10.0 * eps,
        x2_hat: x0[1],
        ..zero_init()
    };
    let t_end = 12.0;
    let run = simulate(&p, &plant, x0, init, u_mean, t_end, 1e-3);
    let (t_in, i_in) = entry(&run, eps).expect("x̄1 never entered the band");
    let n = run.t.len();
    let last = |span: f64| {
        let i0 = run.t.iter().position(|&t| t >= t_end - span).unwrap();
        run.x1_bar[i0..].iter().fold(0.0f64, |m, v| m.max(v.abs()))
    };
    let max_after = run.x1_bar[i_in..]
        .iter()
        .fold(0.0f64, |m, v| m.max(v.abs()));
    let th_mid = run.theta[n / 2];
    let th_end = run.theta[n - 1];
    let delta1_max = (0..n)
        .map(|i| (plant.cbi(run.t[i]) - plant.c_mean).abs() * u_mean * 1.5 / plant.v)
        .fold(0.0f64, f64::max);
    println!(
        "model error: entry t = {t_in:.4}; max |x̄1| after entry {max_after:.3e}, over the last \
         3 min {:.3e} (eps {eps}); theta mid {th_mid:?}, end {th_end:?}; |δ1| ≲ {delta1_max:.3e}; \
         x1 end {:.3}",
        last(3.0),
        run.x1.last().unwrap()
    );
    assert!(t_in < 1.5, "entry too late: {t_in}");
    assert!(
        last(3.0) <= eps,
        "x̄1 not in the band at the end: {:.3e}",
        last(3.0)
    );
    assert_theta_non_decreasing(&run);
    // Bounded: θ̂ stops growing once x̄1 stays in the band.
    for j in 0..2 {
        assert!(th_end[j].is_finite());
        assert!((th_end[j] - th_mid[j]).abs() <= 1e-6 * th_end[j].max(1e-12));
    }
}

/// Adaptation (Ti, Tii): starting inside the band with θ̂ = 0 there is no correction at all
/// (g_1 = 0), so the modelling error pushes x̄1 out; θ̂ then grows until φᵀθ̂ dominates δ1.
/// The convergence is asymptotic (Barbalat, eq. 57): what is asserted is that f_v1 shrinks by
/// orders of magnitude after the adaptation, and that ∫f_v1² is finite in practice (its late
/// part is negligible), not a finite entry time.
#[test]
fn observer_adapts_to_model_error_from_inside_band() {
    // Γ is the user's choice (Theorem 1); a faster adaptation than Table 1's γ = 1 lets the
    // test see the end of the adaptation within a horizon over which −f_1a stays large (the
    // batch reactor only fills up: x1 rises, |f_1a| and with it φᵀθ̂ shrink).
    let p = Params {
        gamma_a: 10.0,
        gamma_b: 10.0,
        ..case2()
    };
    let eps = p.eps;
    let plant = Reactor::new(0.08);
    let u_mean = 0.12;
    let x0 = [0.0, u_of(0.0, u_mean)];
    let init = InitialState {
        x1_hat: x0[0],
        x2_hat: x0[1],
        ..zero_init()
    };
    let t_end = 12.0;
    let h = 1e-3;
    let run = simulate(&p, &plant, x0, init, u_mean, t_end, h);
    let n = run.t.len();
    let split = run.t.iter().position(|&t| t >= 3.0).unwrap();
    let fv: Vec<f64> = run
        .x1_bar
        .iter()
        .map(|&x| dzctl_core::deadzone::f_v1(x, eps))
        .collect();
    let max_abs = |s: &[f64]| s.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let (fv_early, fv_late) = (max_abs(&fv[..split]), max_abs(&fv[split..]));
    let int_sq = |s: &[f64]| s.iter().map(|v| v * v * h).sum::<f64>();
    let (l2_early, l2_late) = (int_sq(&fv[..split]), int_sq(&fv[split..]));
    let th_end = run.theta[n - 1];
    let th_split = run.theta[split];
    println!(
        "adaptation: max f_v1 over t < 3 min {fv_early:.3e}, after {fv_late:.3e}; ∫f_v1² \
         {l2_early:.3e} then {l2_late:.3e}; theta at 3 min {th_split:?}, at end {th_end:?}; \
         max |x̄1| over t > 3 min {:.4e} (eps {eps})",
        max_abs(&run.x1_bar[split..])
    );
    // The modelling error does push x̄1 out (the test exercises the adaptation) ...
    assert!(
        fv_early > 0.3 * eps,
        "the modelling error never pushed x̄1 out"
    );
    assert!(th_end[0] > 0.0 && th_end[1] > 0.0, "θ̂ did not adapt");
    assert_theta_non_decreasing(&run);
    // ... and after the adaptation the excursions are tiny: measured 4e-6 against 2.1e-3.
    assert!(
        fv_late < 0.01 * fv_early,
        "f_v1 did not shrink: {fv_late:.3e}"
    );
    assert!(l2_late < 1e-4 * l2_early);
    // θ̂ bounded: it grew by less than 0.1 % after t = 3 min.
    for j in 0..2 {
        assert!(th_end[j] - th_split[j] <= 1e-3 * th_end[j]);
    }
}
