//! What a report may say about a run: no claim is judged on data it does not have, a run that
//! diverges is an error, degenerate grids and unbounded work are rejected before anything runs,
//! and the row at a discontinuity is the value after the jump, with no leak of the jump into the
//! segment before it.

// Test code: its helpers fail by panicking, and it may print what it measured.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
#![allow(clippy::print_stdout, clippy::print_stderr)]

use std::path::Path;

use dzctl_sim::claims::{evaluate, metrics_config, Status};
use dzctl_sim::metrics::MetricsAccumulator;
use dzctl_sim::record::Trace;
use dzctl_sim::run::{run, RunError};
use dzctl_sim::scenario::{RestAt, Scenario, ScenarioError, ScenarioFile};

fn file(name: &str) -> ScenarioFile {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenarios")
        .join(name);
    Scenario::load(&path).unwrap().file().clone()
}

fn with(name: &str, edit: impl FnOnce(&mut ScenarioFile)) -> Result<Scenario, ScenarioError> {
    let mut f = file(name);
    edit(&mut f);
    Scenario::from_file(f)
}

fn report(sc: &Scenario) -> dzctl_sim::claims::ClaimsReport {
    let mut acc = MetricsAccumulator::new(metrics_config(sc));
    run(sc, &mut acc).unwrap();
    evaluate(sc, &acc.finish())
}

fn status(r: &dzctl_sim::claims::ClaimsReport, id: &str) -> Status {
    r.claims.iter().find(|c| c.id == id).unwrap().status
}

/// A horizon that ends before the settling time (or a settling time past the horizon) leaves
/// the settled window empty: its claims are not evaluated (they used to "hold").
#[test]
fn empty_settled_window_is_not_evaluated() {
    for edit in [
        (|f: &mut ScenarioFile| f.simulation.horizon = 3.9) as fn(&mut ScenarioFile),
        |f: &mut ScenarioFile| f.claims.settle_time = 10.0,
    ] {
        let sc = with("paper-case1.toml", edit).unwrap();
        let r = report(&sc);
        for id in [
            "tracking_e1_converges",
            "x1_tracking_small",
            "observer_x2_set",
        ] {
            assert_eq!(status(&r, id), Status::NotEvaluated, "{id}");
            let c = r.claims.iter().find(|c| c.id == id).unwrap();
            assert!(!c.holds && c.value.is_nan(), "{id}: {c:?}");
            assert!(c.why.iter().any(|w| w.contains("settled window")), "{c:?}");
        }
        assert!(!r.health.is_clean());
        assert!(r
            .health
            .empty_windows
            .iter()
            .any(|w| w.contains("settled window")));
    }
}

/// Every sample faulty (noise of 1e300 on x1): nothing is judged, and the report's health says
/// why (it used to report 9 of 9 claims holding).
#[test]
fn all_faulty_samples_judge_nothing() {
    let sc = with("paper-case2.toml", |f| {
        f.simulation.sample_time = Some(0.01);
        f.sensor.noise_std = 1e300;
        f.sensor.seed = 1;
    })
    .unwrap();
    let r = report(&sc);
    assert_eq!(r.holding(), 0);
    assert_eq!(r.count(Status::NotEvaluated), r.claims.len());
    assert_eq!(r.health.faulty_samples, 1201);
    assert_eq!(r.health.faulty_rows, 1201);
    let md = dzctl_sim::claims::to_markdown(&r);
    assert!(md.contains("## Run health") && md.contains("1201 controller sample(s) were faulty"));
}

/// A clean run reports a clean health section and judges every claim.
#[test]
fn clean_run_judges_every_claim() {
    let sc = with("paper-case2.toml", |_| {}).unwrap();
    let r = report(&sc);
    assert!(r.health.is_clean(), "{:?}", r.health);
    assert_eq!(r.count(Status::NotEvaluated), 0);
    assert_eq!(r.holding(), r.claims.len());
}

/// A plant that diverges under the sampled loop is an error naming the time and the column,
/// not a report (it used to exit 0, with `theta_bounded` holding at θ̂ = 1.8e301).
#[test]
fn divergence_is_an_error() {
    let sc = with("mass-spring-damper.toml", |f| {
        if let dzctl_sim::scenario::PlantSpec::MassSpringDamper(m) = &mut f.plant {
            m.stiffness = 1.0e6;
        }
        f.simulation.sample_time = Some(0.01);
        f.simulation.plant_max_step = 0.01;
    })
    .unwrap();
    let mut tr = Trace::new(1);
    match run(&sc, &mut tr) {
        Err(RunError::NonFinite { t, what, value }) => {
            assert!(t > 0.0 && t <= 12.0, "{t}");
            assert!(what.starts_with('x') || what == "u", "{what}");
            assert!(!value.is_finite());
        }
        other => panic!("diverging run not reported: {other:?}"),
    }
}

/// A gain that overflows the law (k_c2 = 1e308) is rejected by validation or ends the run as
/// non-finite; it never gives a report (it used to write 8,001 rows of u_nc = inf and exit 0).
#[test]
fn overflowing_gain_never_reports() {
    match with("paper-case2.toml", |f| f.controller.k_c2 = 1e308) {
        Err(e) => assert_eq!(e.field, "controller.k_c2", "{e}"),
        Ok(sc) => {
            let mut tr = Trace::new(1);
            let r = run(&sc, &mut tr);
            assert!(matches!(r, Err(RunError::NonFinite { .. })), "{r:?}");
        }
    }
}

/// Degenerate grids and unbounded work are rejected when the scenario is validated, naming the
/// field; `--sample-time` goes through the same check.
#[test]
fn degenerate_grids_and_unbounded_work_are_rejected() {
    let field = |r: Result<Scenario, ScenarioError>| r.map(|_| ()).unwrap_err().field;
    assert_eq!(
        field(with("paper-case2.toml", |f| f.simulation.sample_time =
            Some(12.0))),
        "simulation.sample_time"
    );
    assert_eq!(
        field(with("paper-case2.toml", |f| f.simulation.output_dt = 1e300)),
        "simulation.output_dt"
    );
    assert_eq!(
        field(with("mass-spring-damper.toml", |f| f.simulation.horizon = 1e-13)),
        "simulation.output_dt"
    );
    assert_eq!(
        field(with("paper-case2.toml", |f| f.simulation.sample_time =
            Some(1e-9))),
        "simulation.sample_time"
    );
    assert_eq!(
        field(with("paper-case2.toml", |f| {
            f.simulation.sample_time = Some(0.01);
            f.simulation.plant_max_step = 1e-12;
        })),
        "simulation.plant_max_step"
    );
    let sc = with("paper-case2.toml", |_| {}).unwrap();
    assert_eq!(
        sc.with_sample_time(1e-300).map(|_| ()).unwrap_err().field,
        "simulation.sample_time"
    );
    assert_eq!(
        field(with("paper-case2.toml", |f| f.simulation.rtol = 1e-300)),
        "simulation.rtol"
    );
}

/// The command's future does not reach into the past: two runs that differ only in the value of
/// a step at t = 4.5 agree bit for bit before it, and in every state at it (at rtol 1e-6, where
/// the old leak moved 11 of 18 closure times by up to 2.4e-5 of the step).
#[test]
fn a_command_step_does_not_leak_into_the_segment_before_it() {
    let runs: Vec<Trace> = [0.013, 0.02]
        .into_iter()
        .map(|v| {
            let sc = with("paper-case1-reachable.toml", |f| {
                f.simulation.rtol = 1e-6;
                if let dzctl_sim::command::Command::Steps { steps, .. } = &mut f.command {
                    steps.last_mut().unwrap()[1] = v;
                }
            })
            .unwrap();
            let mut tr = Trace::new(1);
            run(&sc, &mut tr).unwrap();
            tr
        })
        .collect();
    let t = runs[0].column("t").unwrap();
    let at = t.iter().position(|&x| x == 4.5).expect("a row at the step");
    for name in [
        "x1", "x2", "x1_hat", "x2_hat", "theta1", "theta2", "T1f", "y_d", "u",
    ] {
        let (a, b) = (runs[0].column(name).unwrap(), runs[1].column(name).unwrap());
        assert_eq!(&a[..at], &b[..at], "{name} before the step");
    }
    for name in ["x1", "x2", "x1_hat", "x2_hat", "T1f", "y_d"] {
        let (a, b) = (runs[0].column(name).unwrap(), runs[1].column(name).unwrap());
        assert_eq!(a[at], b[at], "state {name} at the step");
    }
    assert_ne!(
        runs[0].column("r").unwrap()[at],
        runs[1].column("r").unwrap()[at],
        "the row at the step shows the new command"
    );
}

/// The row at the loop closure is the closed loop's first row, whatever the rounding of the
/// closure time against the output grid (t_close = 1.9, 2.3, 3.3 used to give after-jump rows
/// and others before-jump rows).
#[test]
fn the_row_at_the_closure_is_after_the_jump() {
    for t_close in [1.9, 2.0, 2.3, 3.3] {
        let sc = with("paper-case2.toml", |f| f.open_loop.duration = t_close).unwrap();
        let mut tr = Trace::new(1);
        run(&sc, &mut tr).unwrap();
        let t = tr.column("t").unwrap();
        let k = t
            .iter()
            .position(|&x| (x - t_close).abs() < 1e-12)
            .expect("a row at the closure");
        assert_eq!(t[k], t_close, "the row's time is the closure itself");
        let closed = tr.column("closed").unwrap();
        assert_eq!(
            (closed[k - 1], closed[k]),
            (0.0, 1.0),
            "t_close = {t_close}"
        );
        assert_eq!(
            tr.column("e1").unwrap()[k],
            0.0,
            "bumpless: e1 = 0 at {t_close}"
        );
        assert_eq!(tr.column("yd_dot").unwrap()[k], 0.0);
    }
}

/// `start = "bumpless"` applies when the loop is closed from t0 too: T1f(t0) = T1(t0) in the
/// continuous and the sampled loop (the mass–spring–damper used to start with T1f = 0 against
/// T1 = 0.05).
#[test]
fn bumpless_start_applies_without_an_open_loop_phase() {
    for ts in [None, Some(0.01)] {
        let sc = with("mass-spring-damper.toml", |f| f.simulation.sample_time = ts).unwrap();
        assert_eq!(sc.t_close(), 0.0);
        let mut tr = Trace::new(1);
        run(&sc, &mut tr).unwrap();
        let (t1, t1f) = (tr.column("T1").unwrap()[0], tr.column("T1f").unwrap()[0]);
        assert!(t1 > 0.0);
        assert_eq!(t1f, t1, "ts = {ts:?}");
        assert_eq!(tr.column("closed").unwrap()[0], 1.0);
    }
}

/// The printed open-loop phase of case 1 raises C_b to 0.02654 mol/L at the closure, the number
/// `paper-case1-reachable.toml` and the docs give for why the variant exists.
#[test]
fn case1_open_loop_reaches_the_documented_concentration() {
    let sc = with("paper-case1.toml", |_| {}).unwrap();
    let mut acc = MetricsAccumulator::new(metrics_config(&sc));
    run(&sc, &mut acc).unwrap();
    let x1 = acc.finish().x1_at_close;
    assert!((x1 - 0.02654).abs() < 5e-6, "{x1}");
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/paper-case1-reachable.toml"),
    )
    .unwrap();
    assert!(text.contains("0.02654 mol/L"));
}

/// A sample time beyond the sampled controller's sub-step cap (64 × 10·τ_T1 = 0.64 min in case
/// 2) is a work limit the report names; a short one is not.
#[test]
fn the_substep_cap_is_a_named_work_limit() {
    for (ts, limited) in [(0.01, false), (0.6, false), (1.0, true)] {
        let sc = with("paper-case2.toml", |f| {
            f.simulation.sample_time = Some(ts);
            f.simulation.output_dt = ts.min(0.01);
        })
        .unwrap();
        let r = report(&sc);
        assert_eq!(!r.health.work_limits.is_empty(), limited, "ts = {ts}");
        if limited {
            assert!(!r.health.is_clean());
            assert!(
                r.health.work_limits[0].contains("sub-steps"),
                "{:?}",
                r.health.work_limits
            );
            let md = dzctl_sim::claims::to_markdown(&r);
            assert!(md.contains("sub-steps of"), "{md}");
        }
    }
}

/// `controller.bumpless_rest = "x1"` rests the reference model at the measured x1 at the
/// closure (continuous and sampled); the default rests it at x̂1.
#[test]
fn the_bumpless_rest_is_x1_hat_or_the_measurement() {
    for ts in [None, Some(0.01)] {
        for (rest, col) in [(RestAt::X1Hat, "x1_hat"), (RestAt::X1, "x1")] {
            let sc = with("paper-case2.toml", |f| {
                f.observer.x1_hat0 = Some(0.002); // far from C_b(0): x̂1 ≠ x1 at the closure
                f.controller.bumpless_rest = rest;
                f.simulation.sample_time = ts;
                f.simulation.output_dt = 0.01;
                f.simulation.horizon = 3.0;
            })
            .unwrap();
            let mut tr = Trace::new(1);
            run(&sc, &mut tr).unwrap();
            let closed = tr.column("closed").unwrap();
            let i = closed.iter().position(|&c| c > 0.5).unwrap();
            let (y_d, x1, x1_hat) = (
                tr.column("y_d").unwrap()[i],
                tr.column("x1").unwrap()[i],
                tr.column("x1_hat").unwrap()[i],
            );
            assert!(
                (x1 - x1_hat).abs() > 1e-9,
                "{ts:?}: x1 {x1} x1_hat {x1_hat}"
            );
            let want = tr.column(col).unwrap()[i];
            assert_eq!(y_d, want, "{ts:?} {rest:?}: y_d {y_d}, {col} {want}");
        }
    }
}
