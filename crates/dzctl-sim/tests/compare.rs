//! The controller interface and `compare`: every controller runs on the shipped scenarios, the
//! paper's controller through the interface is the paper's run bit for bit, each baseline
//! tracks case 2's command, and bad `[controllers.*]` fields are named errors.

// Test code: its helpers fail by panicking, and it may print what it measured.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use dzctl_sim::claims::Status;
use dzctl_sim::compare::{compare, parse_controllers};
use dzctl_sim::controller::{build, paper::PaperController, ControllerName, ControllerTrace};
use dzctl_sim::record::Trace;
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

/// The paper's controller run through the generic interface gives the same plant states, r,
/// y_d, u_nc, u and own signals as `run`, bit for bit: the same right-hand side in the same
/// order, the same segments, the same bumpless start. Continuous and sampled.
#[test]
fn paper_controller_through_the_interface_is_the_paper_run() {
    for ts in [None, Some(0.01)] {
        let mut sc = Scenario::from_toml_str(CASE2).unwrap();
        if let Some(ts) = ts {
            sc = sc.with_sample_time(ts).unwrap();
        }
        let mut reference = Trace::new(sc.plant.as_plant().extra_names(), 1);
        run(&sc, &mut reference).unwrap();
        let ctrl = PaperController::new(&sc);
        let mut generic = ControllerTrace::new(sc.plant.as_plant().dim(), &ctrl);
        run_controller(&sc, &ctrl, &mut generic).unwrap();
        assert_eq!(generic.len(), reference.len());
        for (g, r) in [
            ("t", "t"),
            ("x1", "x1"),
            ("x2", "x2"),
            ("y", "x1"),
            ("r", "r"),
            ("y_d", "y_d"),
            ("u_nc", "u_nc"),
            ("u", "u"),
            ("x1_hat", "x1_hat"),
            ("theta2", "theta2"),
            ("e1", "e1"),
            ("T1f", "T1f"),
            ("closed", "closed"),
        ] {
            let (a, b) = (generic.column(g).unwrap(), reference.column(r).unwrap());
            let same = a.iter().zip(b).all(|(p, q)| p.to_bits() == q.to_bits());
            assert!(same, "{g} differs from {r} (sample time {ts:?})");
        }
    }
}

/// `compare` on case 2 runs all five controllers and writes every file; the paper's
/// time series is byte for byte the one `dzctl run` writes, its claims are measured, the
/// baselines' are "not applicable".
#[test]
fn compare_case2_runs_all_five() {
    let sc = Scenario::from_toml_str(CASE2).unwrap();
    let dir = tmp("case2");
    let cmp = compare(&sc, &ControllerName::ALL, &dir).unwrap();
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
    let mut sink =
        dzctl_sim::record::CsvSink::create(&csv, sc.plant.as_plant().extra_names()).unwrap();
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
    let from = sc.t_close() + sc.file.claims.settle_time;
    let mut paper_worst = None;
    for name in ControllerName::ALL {
        let c = build(&sc, name).unwrap();
        let mut tr = ControllerTrace::new(sc.plant.as_plant().dim(), c.as_ref());
        run_controller(&sc, c.as_ref(), &mut tr).unwrap();
        let (t, y, r) = (
            tr.column("t").unwrap(),
            tr.column("y").unwrap(),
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
    for name in [
        ControllerName::Pid,
        ControllerName::Adrc,
        ControllerName::Smc,
        ControllerName::Dsc,
    ] {
        let c = build(&sc, name).unwrap();
        let mut a = ControllerTrace::new(2, c.as_ref());
        run_controller(&sc, c.as_ref(), &mut a).unwrap();
        let mut b = ControllerTrace::new(2, c.as_ref());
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
    let b = compare(&noisy, &ControllerName::ALL, &d1).unwrap();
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
