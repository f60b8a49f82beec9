//! The paper's cases end to end: what the claims report must say, and the integrator's
//! convergence between two tolerances.

// Test code: its helpers fail by panicking, and it may print what it measured.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
#![allow(clippy::print_stdout, clippy::print_stderr)]

use dzctl_sim::claims::{evaluate, metrics_config, ClaimsReport};
use dzctl_sim::metrics::MetricsAccumulator;
use dzctl_sim::record::Trace;
use dzctl_sim::run::run;
use dzctl_sim::scenario::Scenario;

fn load(text: &str) -> Scenario {
    Scenario::from_toml_str(text).unwrap()
}

fn report(sc: &Scenario) -> ClaimsReport {
    let mut acc = MetricsAccumulator::new(metrics_config(sc));
    run(sc, &mut acc).unwrap();
    evaluate(sc, &acc.finish())
}

fn claim<'a>(r: &'a ClaimsReport, id: &str) -> &'a dzctl_sim::claims::Claim {
    r.claims.iter().find(|c| c.id == id).unwrap()
}

fn condition<'a>(r: &'a ClaimsReport, id: &str) -> &'a str {
    &r.conditions.iter().find(|c| c.id == id).unwrap().verdict
}

const CASE1: &str = include_str!("../../../scenarios/paper-case1.toml");
const CASE1R: &str = include_str!("../../../scenarios/paper-case1-reachable.toml");
const CASE2: &str = include_str!("../../../scenarios/paper-case2.toml");

#[test]
fn case1_as_printed_is_unreachable_and_the_report_says_why() {
    let r = report(&load(CASE1));
    let m = &r.metrics;
    // 0.005 mol/L + ~3 min × 3·0.005/2 mol/(L·min): far above both commands
    assert!(
        m.x1_at_close > 0.025 && m.x1_at_close < 0.03,
        "{}",
        m.x1_at_close
    );
    assert!(claim(&r, "observer_x1_band").holds);
    for id in [
        "tracking_e1_converges",
        "tracking_e1_always",
        "x1_tracking_small",
    ] {
        let c = claim(&r, id);
        assert!(!c.holds, "{id}");
        assert!(
            c.why.iter().any(|w| w.starts_with("unreachable command")),
            "{id}: {:?}",
            c.why
        );
    }
    assert!(m.max_abs_e1_settled > 10.0 * 0.001);
    // the controller closes the valve: u at u_min most of the closed loop
    assert!(m.saturation_fraction > 0.5);
    assert_eq!(condition(&r, "kc1_kc2"), "fails");
    assert_eq!(condition(&r, "kf_gt_eps"), "fails");
    assert_eq!(condition(&r, "neg_f1a_positive"), "holds");
}

#[test]
fn reachable_variant_of_case1_meets_every_claim() {
    let r = report(&load(CASE1R));
    for c in &r.claims {
        assert!(c.holds, "{}: {}", c.id, c.measured);
    }
    assert!(r.metrics.x1_at_close < 0.01);
    // the guarantee still does not apply: the report says so
    assert_eq!(condition(&r, "kc1_kc2"), "fails");
}

#[test]
fn case2_meets_every_claim_despite_failed_conditions() {
    let r = report(&load(CASE2));
    for c in &r.claims {
        assert!(c.holds, "{}: {}", c.id, c.measured);
    }
    let m = &r.metrics;
    assert!(m.max_abs_e1_closed < 0.003 && m.max_abs_x1_bar < 0.003);
    assert_eq!(m.saturation_fraction, 0.0);
    assert_eq!(condition(&r, "kc1_kc2"), "fails");
    assert_eq!(condition(&r, "kf_gt_eps"), "holds");
    // r follows Appendix A over the acid ramp: C_b for pH 6.1 with A_tot in [0.002, 0.012]
    assert!(m.r_closed_range[0] > 0.001 && m.r_closed_range[1] < 0.012);
}

#[test]
fn mass_spring_damper_runs_through_the_same_interface() {
    let r = report(&load(include_str!(
        "../../../scenarios/mass-spring-damper.toml"
    )));
    assert!(
        claim(&r, "tracking_e1_converges").holds,
        "{:?}",
        claim(&r, "tracking_e1_converges")
    );
    assert!(claim(&r, "theta_bounded").holds);
    // unknown stiffness and damping: Theorem 1's set for x̄2 is wide, and x̄2 stays in it
    let m = &r.metrics;
    assert!(m.delta2_over_a2[1] - m.delta2_over_a2[0] > 0.1);
    assert!(claim(&r, "observer_x2_set").holds);
}

fn trace_at(text: &str, rtol: f64, atol: f64) -> Trace {
    let mut file = load(text).file().clone();
    file.simulation.rtol = rtol;
    file.simulation.atol = atol;
    file.simulation.output_dt = 0.01;
    let sc = Scenario::from_file(file).unwrap();
    let mut tr = Trace::new(1);
    run(&sc, &mut tr).unwrap();
    tr
}

fn max_diff(a: &Trace, b: &Trace, col: &str) -> f64 {
    let (x, y) = (a.column(col).unwrap(), b.column(col).unwrap());
    assert_eq!(x.len(), y.len());
    x.iter()
        .zip(y)
        .map(|(p, q)| (p - q).abs())
        .fold(0.0, f64::max)
}

/// The same run at two tolerances agrees to a bound set by the looser one: the default
/// tolerance of the shipped scenarios (rtol 1e-8, atol 1e-12) against rtol 1e-11, and a loose
/// rtol 1e-6 against the same reference.
#[test]
fn integration_converges_between_tolerances() {
    for (name, text) in [("case2", CASE2), ("case1-reachable", CASE1R)] {
        let tight = trace_at(text, 1e-11, 1e-15);
        let default = trace_at(text, 1e-8, 1e-12);
        let loose = trace_at(text, 1e-6, 1e-10);
        let d = |t: &Trace, c: &str| max_diff(t, &tight, c);
        let (dx1, du, de1) = (d(&default, "x1"), d(&default, "u"), d(&default, "e1"));
        let (lx1, lu) = (d(&loose, "x1"), d(&loose, "u"));
        println!("{name}: default: max|dx1| = {dx1:e}, max|du| = {du:e}, max|de1| = {de1:e}");
        println!("{name}: loose:   max|dx1| = {lx1:e}, max|du| = {lu:e}");
        // x1 ~ 0.01 mol/L, u ~ 1e-3 L/min; measured (case 2) dx1 3.7e-9, du 3.0e-10, de1 2.8e-11
        assert!(dx1 < 2e-8, "{name}: {dx1}");
        assert!(de1 < 2e-9, "{name}: {de1}");
        assert!(du < 2e-9, "{name}: {du}");
        // tightening the tolerance 100x shrinks the error
        assert!(dx1 < lx1 / 10.0, "{name}: {dx1} vs {lx1}");
        assert!(lx1 < 1e-6, "{name}: {lx1}");
    }
}
