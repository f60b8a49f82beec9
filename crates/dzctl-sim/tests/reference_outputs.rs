//! Today's runs of the shipped scenarios against the reference time series written by dzctl
//! 0.1.0 (commit 3e2acf8; `tests/reference/README.md`), column by column.
//!
//! Three deliberate changes since then are accounted for, each with its own tolerance:
//! - rows exactly at a breakpoint (the loop closure, a command step) are the values *after* the
//!   jump (they used to be before it, with the new r already shown): those rows are skipped;
//! - the solver's last evaluation before a command step now sees the command's left limit (it
//!   used to see the new value, which leaked into the segment before the step): runs with
//!   command steps move by that leak, largest in case 1 as printed, whose loop is saturated;
//! - `start = "bumpless"` now applies when the loop is closed at t0 too: the mass–spring–damper
//!   is compared with `start = "from_t0"`, which is what its old run did.

// Test code: its helpers fail by panicking, and it may print what it measured.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
#![allow(clippy::print_stdout, clippy::print_stderr)]

use std::path::Path;

use dzctl_sim::record::Trace;
use dzctl_sim::run::run;
use dzctl_sim::scenario::Scenario;

fn reference(name: &str) -> Trace {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/reference")
        .join(format!("{name}.csv"));
    Trace::read_csv(&path).unwrap()
}

fn scenario(file: &str, edit: impl FnOnce(&mut dzctl_sim::scenario::ScenarioFile)) -> Scenario {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenarios")
        .join(file);
    let mut f = Scenario::load(&path).unwrap().file().clone();
    edit(&mut f);
    Scenario::from_file(f).unwrap()
}

/// Largest |new − old| / max(max|old|, 1e-3·max|x1|) over the columns, skipping rows at `skip`
/// times: a column that stays three orders of magnitude below the output (round-off columns such
/// as θ̂ and δ2 of the reactor, zero in exact arithmetic; e2 inside its dead zone) is compared
/// against the output's scale.
fn worst(sc: &Scenario, name: &str, skip: &[f64]) -> (f64, String, f64) {
    let old = reference(name);
    let mut new = Trace::new(1);
    run(sc, &mut new).unwrap();
    assert_eq!(new.names, old.names, "{name}: columns");
    let t_new = new.column("t").unwrap();
    let t_old = old.column("t").unwrap();
    let x1_scale = old
        .column("x1")
        .unwrap()
        .iter()
        .fold(0.0f64, |m, v| m.max(v.abs()));
    let mut w = (0.0, String::new(), 0.0);
    for (col, name_c) in old.names.iter().enumerate().skip(1) {
        let o = &old.columns[col];
        let n = &new.columns[col];
        let scale = o
            .iter()
            .fold(0.0f64, |m, v| m.max(v.abs()))
            .max(1e-3 * x1_scale);
        let mut k = 0usize;
        for (i, &t) in t_old.iter().enumerate() {
            while t_new[k] < t {
                k += 1;
            }
            assert_eq!(t_new[k], t, "{name}: same output grid");
            if skip.iter().any(|s| (s - t).abs() < 1e-9) {
                continue;
            }
            let e = (n[k] - o[i]).abs() / scale;
            if e > w.0 {
                w = (e, name_c.clone(), t);
            }
        }
    }
    w
}

#[test]
fn case2_is_unchanged_bit_for_bit_but_the_closure_row() {
    let sc = scenario("paper-case2.toml", |_| {});
    let w = worst(&sc, "paper-case2", &[2.0]);
    assert_eq!(w.0, 0.0, "{w:?}");
    let sc = scenario("paper-case2.toml", |f| {
        f.simulation.sample_time = Some(0.01)
    });
    let w = worst(&sc, "paper-case2-ts0.01", &[2.0]);
    assert_eq!(w.0, 0.0, "{w:?}");
}

#[test]
fn step_commands_move_only_by_the_old_leak() {
    let sc = scenario("paper-case1-reachable.toml", |_| {});
    let w = worst(&sc, "paper-case1-reachable", &[3.0, 4.5]);
    println!("paper-case1-reachable: {w:?}");
    assert!(w.0 <= 1e-10, "{w:?}");
    let sc = scenario("paper-case1.toml", |_| {});
    let w = worst(&sc, "paper-case1", &[3.0, 4.5]);
    println!("paper-case1: {w:?}");
    assert!(w.0 <= 1e-6, "{w:?}");
    let sc = scenario("mass-spring-damper.toml", |f| {
        f.controller.start = dzctl_sim::scenario::StartPolicy::FromT0;
    });
    let w = worst(&sc, "mass-spring-damper", &[1.0, 6.0]);
    println!("mass-spring-damper (from_t0): {w:?}");
    // the leak at the step t = 6 (u at the step moved by 1.2e-5) carries on through the loop;
    // largest in e2, which drifts freely inside its dead zone
    assert!(w.0 <= 1e-4, "{w:?}");
}

/// Every shipped scenario (and the mass–spring–damper with each baseline) writes, through the
/// pipeline of `dzctl run`, the very bytes of `timeseries.csv` that the code before the one run
/// loop wrote (`tests/reference/timeseries.sha256`); every shipped scenario is listed there.
#[test]
fn every_shipped_scenario_writes_the_same_bytes() {
    use dzctl_sim::controller::ControllerName;
    use dzctl_sim::pipeline::{run_into, Options};
    use sha2::{Digest, Sha256};

    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let list = std::fs::read_to_string(root.join("tests/reference/timeseries.sha256")).unwrap();
    let dir = std::env::temp_dir().join(format!("dzctl-ref-bytes-{}", std::process::id()));
    let mut seen = Vec::new();
    for line in list.lines().filter(|l| !l.trim().is_empty()) {
        let (want, what) = line.split_once("  ").unwrap();
        let mut words = what.split_whitespace();
        let name = words.next().unwrap();
        let controller = match (words.next(), words.next()) {
            (Some("--controller"), Some(c)) => Some(ControllerName::parse(c).unwrap()),
            _ => None,
        };
        let sc =
            Scenario::load(&root.join("../../scenarios").join(format!("{name}.toml"))).unwrap();
        let out = dir.join(what.replace(' ', "_"));
        std::fs::create_dir_all(&out).unwrap();
        let opts = Options {
            controller,
            figures: false,
            claims: false,
            ..Options::default()
        };
        run_into(&sc, &out, &opts, &|_| {}).unwrap();
        let got = Sha256::digest(std::fs::read(out.join("timeseries.csv")).unwrap());
        let got: String = got.iter().map(|b| format!("{b:02x}")).collect();
        assert_eq!(
            got, want,
            "{what}: timeseries.csv differs from the reference"
        );
        if controller.is_none() {
            seen.push(name.to_string());
        }
    }
    let mut shipped: Vec<String> = std::fs::read_dir(root.join("../../scenarios"))
        .unwrap()
        .filter_map(|e| {
            let p = e.unwrap().path();
            (p.extension()? == "toml")
                .then(|| p.file_stem().unwrap().to_string_lossy().into_owned())
        })
        .collect();
    shipped.sort();
    seen.sort();
    assert_eq!(seen, shipped, "every shipped scenario has a reference hash");
    let _ = std::fs::remove_dir_all(&dir);
}
