//! `dzctl_sim::tune`: a tune is reproducible for a seed, a tuned baseline beats its untuned
//! default on the cost it was tuned for, `--within-conditions` gives gains meeting Theorem 2's
//! conditions, and bad arguments are named errors.

// Test code: its helpers fail by panicking.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use dzctl_core::{condition_report, Verdict};
use dzctl_sim::compare::measure;
use dzctl_sim::controller::ControllerName;
use dzctl_sim::scenario::Scenario;
use dzctl_sim::tune::{
    apply, history_csv, merge_text, search_space, tune, CostPreset, TuneError, TuneOptions,
};

const MSD: &str = include_str!("../../../scenarios/mass-spring-damper.toml");

fn msd() -> Scenario {
    Scenario::from_toml_str(MSD).unwrap()
}

fn opts(c: ControllerName, budget: usize, seed: u64) -> TuneOptions {
    TuneOptions {
        controller: c,
        cost: CostPreset::parse("default").unwrap(),
        budget,
        seed,
        within_conditions: false,
    }
}

#[test]
fn same_seed_gives_the_same_history_bit_for_bit() {
    let sc = msd();
    let o = opts(ControllerName::Pid, 12, 7);
    let a = tune(&sc, &o, &|_, _| {}).unwrap();
    let b = tune(&sc, &o, &|_, _| {}).unwrap();
    assert_eq!(a.history.len(), b.history.len());
    for (x, y) in a.history.iter().zip(&b.history) {
        assert_eq!(x.cost.to_bits(), y.cost.to_bits(), "evaluation {}", x.index);
        let xb: Vec<u64> = x.gains.iter().map(|v| v.to_bits()).collect();
        let yb: Vec<u64> = y.gains.iter().map(|v| v.to_bits()).collect();
        assert_eq!(xb, yb, "evaluation {}", x.index);
    }
    assert_eq!(history_csv(&a), history_csv(&b));
    assert_eq!(a.tuned_cost.to_bits(), b.tuned_cost.to_bits());
    assert!(a.evaluations <= 12, "budget exceeded: {}", a.evaluations);
    // Another seed draws another initial simplex.
    let c = tune(&sc, &opts(ControllerName::Pid, 6, 8), &|_, _| {}).unwrap();
    assert_ne!(c.history[1].gains, a.history[1].gains);
}

#[test]
fn tuned_pid_beats_its_default_on_its_cost() {
    let sc = msd();
    let o = opts(ControllerName::Pid, 30, 1);
    let r = tune(&sc, &o, &|_, _| {}).unwrap();
    assert!(
        r.tuned_cost < r.start_cost,
        "tuned {} vs untuned {}",
        r.tuned_cost,
        r.start_cost
    );
    // The tuned gains, set into the scenario and measured afresh, give the reported metrics.
    let tuned = Scenario::from_file(apply(sc.file(), ControllerName::Pid, &r.tuned)).unwrap();
    let m = measure(&tuned, ControllerName::Pid).unwrap();
    let t = r.tuned_terms.unwrap();
    assert_eq!(m.window.ise, Some(t.ise));
    assert_eq!(m.window.u_total_variation, Some(t.tv));
    // Every tuned gain lies within its documented bounds.
    for (g, v) in r.gains.iter().zip(&r.tuned) {
        assert!(
            *v >= g.lo && *v <= g.hi,
            "{} = {v} outside [{}, {}]",
            g.name,
            g.lo,
            g.hi
        );
    }
    // The fragment merged into the scenario reproduces the tuned gains.
    let merged = merge_text(MSD, &r.fragment("msd")).unwrap();
    let sc2 = Scenario::from_toml_str(&merged).unwrap();
    let pid = sc2.controllers().pid.clone().unwrap();
    assert_eq!(pid.k_p, r.tuned[0]);
    assert_eq!(pid.t_i, r.tuned[1]);
    assert_eq!(pid.n_d, sc.controllers().pid.as_ref().unwrap().n_d);
}

#[test]
fn within_conditions_result_meets_theorem_2s_conditions() {
    // A start that misses k_c1·k_c2 > 1/4: the search must still return gains that meet it.
    let mut f = msd().file().clone();
    f.controller.k_c1 = 0.1;
    f.controller.k_c2 = 0.5;
    let sc = Scenario::from_file(f).unwrap();
    let mut o = opts(ControllerName::Paper, 8, 3);
    o.within_conditions = true;
    let r = tune(&sc, &o, &|_, _| {}).unwrap();
    for e in &r.history {
        let t = Scenario::from_file(apply(sc.file(), ControllerName::Paper, &e.gains)).unwrap();
        let rep = condition_report(t.params(), sc.controller_spec().beta2, None);
        assert_eq!(
            rep.kc_product.verdict,
            Verdict::Holds,
            "evaluation {}",
            e.index
        );
        assert_eq!(
            rep.kf_above_eps.verdict,
            Verdict::Holds,
            "evaluation {}",
            e.index
        );
    }
    let t = Scenario::from_file(apply(sc.file(), ControllerName::Paper, &r.tuned)).unwrap();
    assert!(condition_report(t.params(), None, None).kc_product.verdict == Verdict::Holds);
}

#[test]
fn bad_arguments_are_named() {
    let sc = msd();
    let e = tune(&sc, &opts(ControllerName::Pid, 4, 1), &|_, _| {}).unwrap_err();
    assert!(
        matches!(e, TuneError::Argument { arg: "budget", .. }),
        "{e}"
    );
    assert!(e.to_string().contains("budget: 4"), "{e}");
    let mut o = opts(ControllerName::Adrc, 10, 1);
    o.within_conditions = true;
    let e = tune(&sc, &o, &|_, _| {}).unwrap_err();
    assert!(e.to_string().starts_with("within_conditions"), "{e}");
    let e = CostPreset::parse("mse").unwrap_err();
    assert!(
        e.to_string().contains("cost") && e.to_string().contains("mse"),
        "{e}"
    );
    // A baseline without its table.
    let mut f = sc.file().clone();
    f.controllers.smc = None;
    let e = search_space(&f, ControllerName::Smc).unwrap_err();
    assert!(e.to_string().contains("controllers.smc"), "{e}");
}

#[test]
fn holdout_judges_both_gains_on_the_sweeps_plants() {
    use dzctl_sim::sweep::Sweep;
    use dzctl_sim::tune::holdout;
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios");
    let sweep = Sweep::from_toml_str(
        r#"
base = "mass-spring-damper.toml"
runs = 50
seed = 11
[[vary]]
field = "plant.stiffness"
dist = "uniform"
low = 1.5
high = 2.5
"#,
        &dir,
        "msd-stiffness",
    )
    .unwrap();
    let sc = msd();
    let r = tune(&sc, &opts(ControllerName::Pid, 20, 2), &|_, _| {}).unwrap();
    let starts: Vec<f64> = r.gains.iter().map(|g| g.start).collect();
    let h = holdout(sc.file(), &sweep, 6, ControllerName::Pid, &starts, &r);
    assert_eq!(h.runs, 6);
    assert_eq!(h.untuned.count + h.invalid, 6);
    assert_eq!(h.tuned.count + h.invalid, 6);
    assert!(h.tuned_better <= 6);
    // The same gains on both sides: never better, and the same costs.
    let same = dzctl_sim::tune::TuneResult {
        tuned: starts.clone(),
        ..r.clone()
    };
    let h2 = holdout(sc.file(), &sweep, 6, ControllerName::Pid, &starts, &same);
    assert_eq!(h2.tuned_better, 0);
    assert_eq!(h2.tuned.mean, h2.untuned.mean);
    // The drawn plants differ, so the untuned costs spread.
    assert!(h.untuned.max > h.untuned.min, "{:?}", h.untuned);
}
