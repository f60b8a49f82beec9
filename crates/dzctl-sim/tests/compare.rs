//! The controller interface and `compare`: every controller runs on the shipped scenarios, the
//! paper's controller through the interface is the paper's run bit for bit, each baseline
//! tracks case 2's command, and bad `[controllers.*]` fields are named errors.

// Test code: its helpers fail by panicking, and it may print what it measured.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use dzctl_sim::claims::Status;
use dzctl_sim::compare::{compare, parse_controllers};
use dzctl_sim::controller::{build, ControllerName};
use dzctl_sim::pipeline::{run_into, Options};
use dzctl_sim::record::{Trace, PAPER_COLUMNS};
use dzctl_sim::run::{run, run_controller};
use dzctl_sim::scenario::Scenario;

const CASE2: &str = include_str!("../../../scenarios/paper-case2.toml");
const MSD: &str = include_str!("../../../scenarios/mass-spring-damper.toml");
const NOISY: &str = include_str!("../../../scenarios/paper-case2-noisy.toml");

fn tmp(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("dzctl-compare-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Every controller runs through the one loop: the paper's records the columns
/// `timeseries.csv` has always had, a baseline the common core, its own signals and the plant's
/// extras; `simulation.controller` chooses the controller of `run` and of the pipeline, and a
/// scenario that names a baseline without its table is refused by name.
#[test]
fn the_scenario_chooses_its_controller_and_its_columns() {
    let sc = Scenario::from_toml_str(CASE2).unwrap();
    let mut paper = Trace::new(1);
    run(&sc, &mut paper).unwrap();
    let mut want: Vec<String> = PAPER_COLUMNS.iter().map(|s| (*s).to_string()).collect();
    want.extend(["v", "c_bi"].map(String::from));
    assert_eq!(paper.names, want);

    let text = CASE2.replace("[simulation]", "[simulation]\ncontroller = \"pid\"");
    let pid_sc = Scenario::from_toml_str(&text).unwrap();
    let mut by_scenario = Trace::new(1);
    run(&pid_sc, &mut by_scenario).unwrap();
    let mut by_name = Trace::new(1);
    let pid = build(&sc, ControllerName::Pid).unwrap();
    run_controller(&sc, pid.as_ref(), &mut by_name).unwrap();
    assert_eq!(by_scenario, by_name);
    assert_eq!(
        &by_name.names[..7],
        ["t", "x1", "x2", "y", "r", "u_nc", "u"]
    );
    assert_eq!(
        &by_name.names[by_name.names.len() - 3..],
        ["closed", "v", "c_bi"]
    );
    assert_ne!(by_name.column("u"), paper.column("u"));

    // the pipeline with `controller = pid` in the file, or with the option, writes the same
    let a = tmp("choose-file");
    let b = tmp("choose-option");
    let oa = run_into(&pid_sc, &a, &Options::default(), &|_| {}).unwrap();
    let opts = Options {
        controller: Some(ControllerName::Pid),
        ..Options::default()
    };
    let ob = run_into(&sc, &b, &opts, &|_| {}).unwrap();
    for f in [
        "timeseries.csv",
        "result.json",
        "claims.json",
        "overlay.svg",
    ] {
        assert_eq!(
            std::fs::read(a.join(f)).unwrap(),
            std::fs::read(b.join(f)).unwrap(),
            "{f}"
        );
    }
    assert!(!oa.result.unwrap().claims_apply);
    assert_eq!(
        ob.report.count(Status::NotApplicable),
        ob.report.claims.len()
    );
    assert_eq!(ob.report.controller, "pid");
    let md = std::fs::read_to_string(b.join("claims.md")).unwrap();
    assert!(md.contains("## Claims (not applicable)"), "{md}");
    assert!(!md.contains("Sufficient conditions"), "{md}");
    // the paper's guard of −f_1a is not measured for a baseline: no count of 0 stands for it
    assert_eq!(ob.report.health.f1a_clamped_rows, None);
    assert!(md.contains("not measured (the paper's guard)"), "{md}");
    let paper = run_into(&sc, &tmp("choose-paper"), &Options::default(), &|_| {}).unwrap();
    let paper_md = dzctl_sim::claims::to_markdown(&paper.report);
    assert!(paper_md.contains("## Sufficient conditions") && paper_md.contains(" of 9 hold"));
    assert_eq!(paper.report.health.f1a_clamped_rows, Some(0));

    let mut file = Scenario::from_toml_str(MSD).unwrap().file().clone();
    file.controllers.pid = None;
    file.simulation.controller = ControllerName::Pid;
    let e = Scenario::from_file(file).unwrap_err();
    assert_eq!(e.field, "simulation.controller", "{e}");
}

/// `compare` on case 2 runs all five controllers and writes every file; the paper's
/// time series is byte for byte the one `dzctl run` writes, its claims are measured, the
/// baselines' are "not applicable".
#[test]
fn compare_case2_runs_all_five() {
    let sc = Scenario::from_toml_str(CASE2).unwrap();
    let dir = tmp("case2");
    let cmp = compare(&sc, ControllerName::ALL, &dir).unwrap();
    let names: Vec<&str> = cmp.controllers.iter().map(|c| c.name).collect();
    assert_eq!(names, ["paper", "pid", "adrc", "smc", "dsc"]);
    for f in [
        "comparison.json",
        "comparison.md",
        "comparison.csv",
        "overlay.png",
        "overlay.svg",
    ] {
        assert!(std::fs::metadata(dir.join(f)).unwrap().len() > 100, "{f}");
    }
    for n in &names {
        let tr = Trace::read_csv(&dir.join(n).join("timeseries.csv")).unwrap();
        assert_eq!(tr.len(), 12001, "{n}");
        for col in ["t", "x1", "x2", "r", "u_nc", "u"] {
            assert!(tr.column(col).is_some(), "{n} has no {col}");
        }
    }
    // the paper's rows are those of `run` (the CSV `dzctl run` writes, through the same sink)
    let out = tmp("case2-run");
    let csv = out.join("timeseries.csv");
    let mut sink = dzctl_sim::record::CsvSink::create(&csv).unwrap();
    run(&sc, &mut sink).unwrap();
    sink.finish().unwrap();
    assert_eq!(
        std::fs::read(&csv).unwrap(),
        std::fs::read(dir.join("paper/timeseries.csv")).unwrap()
    );
    let paper = &cmp.controllers[0];
    assert!(paper.claims_apply);
    assert!(paper
        .claims
        .iter()
        .all(|c| c.status != Status::NotApplicable));
    assert_eq!(
        paper.claims_holding,
        paper
            .claims
            .iter()
            .filter(|c| c.status == Status::Holds)
            .count()
    );
    for b in &cmp.controllers[1..] {
        assert!(!b.claims_apply, "{}", b.name);
        assert!(!b.claims.is_empty());
        assert!(b.claims.iter().all(|c| c.status == Status::NotApplicable));
        assert_eq!(b.claims_holding, 0);
        assert!(b.window.iae.is_some_and(|v| v > 0.0), "{}", b.name);
    }
    let md = std::fs::read_to_string(dir.join("comparison.md")).unwrap();
    assert!(md.contains("not applicable"));
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("comparison.json")).unwrap())
            .unwrap();
    assert_eq!(json["controllers"][1]["parameters"]["k_p"], 5.0);
    assert_eq!(json["controllers"][2]["parameters"]["a_m"], 2.0);
    let csv = std::fs::read_to_string(dir.join("comparison.csv")).unwrap();
    assert_eq!(csv.lines().count(), 6);
}

/// Each baseline tracks case 2's command (r from the pH model, rising over [2, 10] min) as well
/// as the paper's controller does, within 25 %: from 1 min after the closure (the claims' settle
/// time) the largest |r − x1| is at most 1.25 × the paper controller's, whose run meets all its
/// claims. That error is mostly the reference model's lag behind a ramp (2/a_m times its
/// slope, about 2e-3 mol/L here), which ADRC, SMC and DSC share; the PID acts on r and has none.
/// At the end (r constant for 2 min) every output is within 2 % of r.
#[test]
fn each_baseline_tracks_case2() {
    let sc = Scenario::from_toml_str(CASE2).unwrap();
    let from = sc.t_close() + sc.claims_spec().settle_time;
    let mut paper_worst = None;
    for &name in ControllerName::ALL {
        let c = build(&sc, name).unwrap();
        let mut tr = Trace::new(1);
        run_controller(&sc, c.as_ref(), &mut tr).unwrap();
        let (t, y, r) = (
            tr.column("t").unwrap(),
            tr.column("x1").unwrap(),
            tr.column("r").unwrap(),
        );
        let worst = (0..t.len())
            .filter(|&i| t[i] >= from)
            .map(|i| (r[i] - y[i]).abs())
            .fold(0.0_f64, f64::max);
        let bound = 1.25 * *paper_worst.get_or_insert(worst);
        assert!(
            worst <= bound,
            "{name}: max |r − y| = {worst:e} > {bound:e}"
        );
        let last = t.len() - 1;
        assert!(
            (r[last] - y[last]).abs() < 0.02 * r[last].abs(),
            "{name}: y(end) = {}, r(end) = {}",
            y[last],
            r[last]
        );
    }
}

/// The baselines also run sampled (zero-order hold, the core's `Sampled` face) and stay close to
/// their continuous runs at a short sample time.
#[test]
fn baselines_sampled_face_follows_the_continuous_one() {
    let sc = Scenario::from_toml_str(MSD).unwrap();
    let sd = sc.with_sample_time(0.001).unwrap();
    for &name in ControllerName::ALL
        .iter()
        .filter(|c| **c != ControllerName::Paper)
    {
        let c = build(&sc, name).unwrap();
        let mut a = Trace::new(1);
        run_controller(&sc, c.as_ref(), &mut a).unwrap();
        let mut b = Trace::new(1);
        run_controller(&sd, c.as_ref(), &mut b).unwrap();
        let (ya, yb) = (a.column("y").unwrap(), b.column("y").unwrap());
        assert_eq!(ya.len(), yb.len());
        let worst = ya
            .iter()
            .zip(yb)
            .map(|(p, q)| (p - q).abs())
            .fold(0.0, f64::max);
        // 0.5 % of the 0.7 step: a 1 ms hold delays the loop by 0.5 ms
        assert!(worst < 3.5e-3, "{name}: {worst:e}");
    }
}

fn with(base: &str, table: &str, line: &str) -> String {
    base.replace(
        &format!("[controllers.{table}]\n"),
        &format!("[controllers.{table}]\n{line}\n"),
    )
}

#[test]
fn bad_controller_fields_are_named() {
    let cases = [
        ("pid", "k_p = 0.0", "controllers.pid.k_p", "0"),
        ("pid", "t_t = -1.0", "controllers.pid.t_t", "-1"),
        ("adrc", "b0 = 0.0", "controllers.adrc.b0", "0"),
        ("adrc", "a_m = -2.0", "controllers.adrc.a_m", "-2"),
        ("smc", "phi = -0.5", "controllers.smc.phi", "-0.5"),
        ("dsc", "sigma = -1.0", "controllers.dsc.sigma", "-1"),
    ];
    for (table, line, field, value) in cases {
        // a key given twice is a TOML error: keep only the inserted line of that key
        let key = line.split(" =").next().unwrap();
        let text = dedup_key(&with(MSD, table, line), table, key, line);
        let e = Scenario::from_toml_str(&text).unwrap_err();
        assert_eq!(e.field, field, "{line}: {e}");
        assert!(e.to_string().contains(value), "{line}: {e}");
    }
    // an unknown key and a wrong type are named by their dotted path
    let e = Scenario::from_toml_str(&with(MSD, "adrc", "omega = 3.0")).unwrap_err();
    assert!(e.field.contains("controllers.adrc"), "{e}");
    assert!(e.to_string().contains("omega"), "{e}");
    let bad = "k_p = \"fast\"";
    let text = dedup_key(&with(MSD, "pid", bad), "pid", "k_p", bad);
    let e = Scenario::from_toml_str(&text).unwrap_err();
    assert_eq!(e.field, "controllers.pid.k_p", "{e}");
    // a scenario without a table cannot build that baseline, and says which table is missing
    let text = CASE2.split("\n[controllers.pid]").next().unwrap();
    let sc = Scenario::from_toml_str(text).unwrap();
    let e = build(&sc, ControllerName::Smc).err().unwrap();
    assert_eq!(e.field, "controllers.smc");
    assert!(build(&sc, ControllerName::Paper).is_ok());
}

/// Keeps only the first occurrence of `key` inside `[controllers.table]` (the inserted line).
fn dedup_key(text: &str, table: &str, key: &str, line: &str) -> String {
    let mut out = String::new();
    let mut in_table = false;
    for l in text.lines() {
        if l.starts_with('[') {
            in_table = l == format!("[controllers.{table}]");
        }
        let is_key = l.split('=').next().map(str::trim) == Some(key);
        if in_table && is_key && l.trim() != line {
            continue;
        }
        out.push_str(l);
        out.push('\n');
    }
    out
}

#[test]
fn controller_lists() {
    assert_eq!(parse_controllers("all").unwrap().len(), 5);
    assert_eq!(
        parse_controllers("pid, paper,pid").unwrap(),
        [ControllerName::Pid, ControllerName::Paper]
    );
    assert_eq!(parse_controllers("paper,lqr").unwrap_err().name, "lqr");
}

/// The dead zones' selling point, as `docs/COMPARISON.md` reports it: with sensor noise of 2e-4
/// mol/L (below ε = 0.003) the paper controller's error is that of the noise-free run within
/// 1 %, its TV(u) grows less than 10 times, its claims all hold, and its TV(u) is the lowest of
/// the five controllers, the baselines retuned for the noise included.
#[test]
fn noise_inside_the_dead_zones_barely_moves_the_paper_controller() {
    let clean = Scenario::from_toml_str(CASE2).unwrap();
    let noisy = Scenario::from_toml_str(NOISY).unwrap();
    let d0 = tmp("clean");
    let d1 = tmp("noisy");
    let a = compare(&clean, &[ControllerName::Paper], &d0).unwrap();
    let b = compare(&noisy, ControllerName::ALL, &d1).unwrap();
    let (p0, p1) = (&a.controllers[0], &b.controllers[0]);
    let iae = |r: &dzctl_sim::compare::ControllerResult| r.window.iae.unwrap();
    let tv = |r: &dzctl_sim::compare::ControllerResult| r.window.u_total_variation.unwrap();
    assert!(
        (iae(p1) - iae(p0)).abs() < 0.01 * iae(p0),
        "{} {}",
        iae(p1),
        iae(p0)
    );
    assert!(tv(p1) < 10.0 * tv(p0), "{} {}", tv(p1), tv(p0));
    assert_eq!(p1.claims_holding, p1.claims.len());
    for r in &b.controllers[1..] {
        assert!(
            tv(r) > tv(p1),
            "{}: TV(u) {} <= the paper's {}",
            r.name,
            tv(r),
            tv(p1)
        );
    }
}

/// The right-hand side a run integrates (`SimController::derivative`, without the signals) is
/// the continuous face's derivative and input bit for bit, for every controller, in manual and
/// automatic mode, at the start and at perturbed states.
#[test]
fn derivative_is_the_continuous_face_without_its_signals() {
    use dzctl_core::{Drive, FilterPolicy, Inputs, KnownTerms};
    for text in [CASE2, MSD] {
        let sc = Scenario::from_toml_str(text).unwrap();
        for &name in ControllerName::ALL {
            let c = build(&sc, name).unwrap();
            let x0 = c.initial_state();
            for k in 0..20 {
                let x: Vec<f64> = x0
                    .iter()
                    .enumerate()
                    .map(|(i, v)| v + 1e-3 * f64::from(k) * (1.0 + i as f64).sin())
                    .collect();
                let inp = Inputs {
                    x1: x0.first().copied().unwrap_or(0.0) + 1e-3 * f64::from(k),
                    r: 0.02 + 1e-3 * f64::from(k),
                    known: KnownTerms {
                        f_1a: -1.2,
                        f_1b: 0.01 * f64::from(k),
                        f_2c: 0.0,
                    },
                };
                for drive in [
                    Drive::Auto,
                    Drive::Manual {
                        u: 0.001,
                        filters: FilterPolicy::Run,
                    },
                ] {
                    let mut dx_a = vec![0.0; x.len()];
                    let mut dx_b = vec![0.0; x.len()];
                    let mut own = [0.0; dzctl_sim::controller::MAX_OWN_SIGNALS];
                    let core = c.evaluate(&x, &inp, drive, &mut dx_a, &mut own);
                    let u = c.derivative(&x, &inp, drive, &mut dx_b);
                    assert_eq!(u.to_bits(), core.u.to_bits(), "{name}");
                    for (a, b) in dx_a.iter().zip(&dx_b) {
                        assert_eq!(a.to_bits(), b.to_bits(), "{name}");
                    }
                }
            }
        }
    }
}
