//! dx_2df/dt of eq. (80) against a central finite difference of its definition
//! `x_2df = −sat_e1 T_1f` (eq. 75) along a closed-loop trajectory of the batch reactor.
//!
//! This documents the decision between eq. (80), `dx_2df/dt = −(sat_e1 dT_1f/dt +
//! T_1f (dsat_e1/de1)(dx̂1/dt − ẏ_d))`, and the formula printed in Theorem 2's statement,
//! `sat_e1 dT_1f/dt − T_1f (dsat_e1/de1)(dx̂1/dt − ẏ_d)`: only the former is the derivative.

mod common;

use common::{case2, closed_loop, pack, rk4, Reactor, N_CL};
use dzctl_core::deadzone::dsat_e1;
use dzctl_core::{Drive, InitialState, LoopState, Signals};

struct Point {
    sig: Signals,
    /// `sat_e1 · dT_1f/dt`
    term1: f64,
    /// `T_1f · dsat_e1/de1 · (dx̂1/dt − ẏ_d)`
    term2: f64,
}

#[test]
fn dx2df_matches_finite_difference_of_x2df() {
    let p = case2();
    let eps = p.eps;
    let plant = Reactor::new(0.05);
    let r = 0.01;
    // Closed loop tracking r = 0.01 from C_b = 0. The states are placed so that e1 = x̂1 − y_d
    // starts inside the band, at −0.9ε, and is driven across it: the valve is open at
    // Q_bf = x̂2 = 0.2 L/min, so dx̂1/dt ≈ 1.5·0.2 = 0.3 mol/(L min) and e1 crosses the band
    // (width 2ε = 0.006) in ≈ 0.02 min. T_1f starts at 0, so dT_1f/dt is large at first and
    // both terms of eq. (80) are non-zero together.
    let init = InitialState {
        x1_hat: 0.0,
        x2_hat: 0.2,
        theta_hat: [0.0; 2],
        t1f: 0.0,
        z1: r,
        y_d: 0.9 * eps,
    };
    let x = [0.0, 0.2];
    let mut y = pack(&x, &LoopState::from_initial(&init));

    // RK4 with h = 1e-5 min: h/τ_T1 = 0.01, well inside RK4's accuracy region for the
    // −1000/min pole of T_1f.
    let h = 1e-5;
    let n = 3000;
    let mut pts: Vec<Point> = Vec::with_capacity(n + 1);
    let mut t = 0.0;
    for i in 0..=n {
        let (d, sig) = closed_loop(&p, &plant, t, &y, r, Drive::Auto);
        let dx1_hat = d[2];
        let dt1f = d[6];
        let ds = dsat_e1(sig.e1, eps);
        pts.push(Point {
            sig,
            term1: sig.sat_e1 * dt1f,
            term2: sig.t1f * ds * (dx1_hat - sig.yd_dot),
        });
        if i < n {
            y = rk4(
                |tt, yy: &[f64; N_CL]| closed_loop(&p, &plant, tt, yy, r, Drive::Auto).0,
                t,
                &y,
                h,
            );
            t += h;
        }
    }

    let mut max_rel = 0.0f64;
    let mut max_rel_kink = 0.0f64;
    let mut kinks = 0usize;
    let mut max_fd = 0.0f64;
    let mut both_terms = 0usize;
    let mut in_band = 0usize;
    let mut printed_max_rel = 0.0f64;
    let (mut e1_min, mut e1_max) = (f64::INFINITY, f64::NEG_INFINITY);
    for i in 1..n {
        let fd = (pts[i + 1].sig.x2df - pts[i - 1].sig.x2df) / (2.0 * h);
        let pt = &pts[i];
        let an = pt.sig.dx2df;
        // x_2df is C¹ but not C² (kinks of |·| in T_1, of sat_x1, of the input saturation,
        // and of dsat_e1 at 0 and ±ε), so the scale includes the size of each term.
        let scale = an.abs().max(pt.term1.abs()).max(pt.term2.abs()).max(1e-3);
        let rel = (fd - an).abs() / scale;
        // dsat_e1 has kinks at e1 = 0 and ±ε: there x_2df'' jumps and the central difference
        // is only first-order accurate. Such stencils are checked separately.
        let (ea, eb) = (pts[i - 1].sig.e1, pts[i + 1].sig.e1);
        let straddles = [-eps, 0.0, eps].iter().any(|&k| (ea - k) * (eb - k) <= 0.0);
        if straddles {
            kinks += 1;
            max_rel_kink = max_rel_kink.max(rel);
        } else {
            max_rel = max_rel.max(rel);
        }
        max_fd = max_fd.max(fd.abs());
        e1_min = e1_min.min(pt.sig.e1);
        e1_max = e1_max.max(pt.sig.e1);
        if pt.sig.e1.abs() < eps {
            in_band += 1;
        }
        if pt.term1.abs() > 0.05 * scale && pt.term2.abs() > 0.05 * scale {
            both_terms += 1;
        }
        // The formula printed in Theorem 2's statement.
        let printed = pt.term1 - pt.term2;
        printed_max_rel = printed_max_rel.max((fd - printed).abs() / scale);
    }
    println!(
        "eq. (80) vs FD: max rel err {max_rel:.3e} ({kinks} stencils across a kink of dsat_e1: \
         {max_rel_kink:.3e}); max |FD| {max_fd:.3e}; \
         e1 in [{e1_min:.3e}, {e1_max:.3e}] (eps = {eps}); {in_band} points in band; \
         {both_terms} points with both terms > 5%; printed formula max rel err {printed_max_rel:.3e}"
    );
    // The check is not trivial: e1 spends its time inside the band, where dsat_e1 ≠ 0, x_2df
    // moves fast and both terms of eq. (80) contribute at many points.
    assert!(in_band > n / 2, "e1 left the band too early");
    assert!(
        e1_min < -0.8 * eps && e1_max > eps,
        "e1 did not cross the band"
    );
    assert!(max_fd > 0.5, "finite difference too small to test anything");
    assert!(
        both_terms > 200,
        "only {both_terms} points exercise both terms"
    );
    // Measured 2.0e-5: the truncation error of the central difference for the −1/τ_T1 mode,
    // (h/τ_T1)²/6 = 1.7e-5.
    assert!(
        max_rel < 1e-4,
        "eq. (80) disagrees with the finite difference: {max_rel:.3e}"
    );
    // Across a kink of dsat_e1 the difference is first order: measured 1.7e-2 (4 stencils).
    assert!(kinks <= 8, "{kinks} stencils across kinks");
    assert!(max_rel_kink < 0.1, "at a kink: {max_rel_kink:.3e}");
    // The sign-flipped formula differs from eq. (80) by 2 sat_e1 dT_1f/dt: measured error 2.0
    // (relative), i.e. it does not describe the derivative at all where dT_1f/dt matters.
    assert!(
        printed_max_rel > 0.5,
        "the printed formula should not match: {printed_max_rel:.3e}"
    );
}
