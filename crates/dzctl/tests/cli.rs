//! The command line end to end: `reproduce` writes every file and they parse; errors are one
//! line with the file and field, with the documented exit codes.

// Test code: its helpers fail by panicking, and it may print what it measured.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
#![allow(clippy::print_stdout, clippy::print_stderr)]

use std::path::{Path, PathBuf};
use std::process::Command;

fn dzctl() -> Command {
    Command::new(env!("CARGO_BIN_EXE_dzctl"))
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("dzctl-cli-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn scenario(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenarios")
        .join(name)
}

fn png_size(p: &Path) -> (u32, u32) {
    let b = std::fs::read(p).unwrap();
    assert_eq!(
        &b[..8],
        b"\x89PNG\r\n\x1a\n",
        "{} is not a PNG",
        p.display()
    );
    let w = u32::from_be_bytes(b[16..20].try_into().unwrap());
    let h = u32::from_be_bytes(b[20..24].try_into().unwrap());
    (w, h)
}

#[test]
fn reproduce_writes_every_file_and_they_parse() {
    let out = tmp("reproduce");
    let o = dzctl()
        .args(["reproduce", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        stdout.contains("paper-case1: ") && stdout.contains("paper-case2: "),
        "{stdout}"
    );
    for case in ["paper-case1", "paper-case2", "paper-case1-reachable"] {
        let d = out.join(case);
        let csv = std::fs::read_to_string(d.join("timeseries.csv")).unwrap();
        let mut lines = csv.lines();
        let header = lines.next().unwrap();
        assert!(header.starts_with("t,x1,x2,x1_hat,x2_hat,theta1,theta2,y_d,r,e1,e2,u_nc,u,T1,T1f"));
        assert!(header.ends_with(",v,c_bi"), "{header}");
        let ncol = header.split(',').count();
        let rows: Vec<&str> = lines.collect();
        assert!(rows.len() > 8000, "{case}: {} rows", rows.len());
        for r in rows.iter().step_by(997) {
            let vals: Vec<f64> = r.split(',').map(|c| c.parse().unwrap()).collect();
            assert_eq!(vals.len(), ncol);
            assert!(vals.iter().all(|v| v.is_finite()));
            // u within the limits of Section 5
            assert!(vals[12] >= 0.0 && vals[12] <= 0.2);
        }
        for stem in ["observer", "controller"] {
            let (w, h) = png_size(&d.join(format!("{stem}.png")));
            assert!(w >= 800 && h >= 600, "{stem}: {w}x{h}");
            let svg = std::fs::read_to_string(d.join(format!("{stem}.svg"))).unwrap();
            assert!(svg.starts_with("<svg") || svg.contains("<svg"));
        }
        let md = std::fs::read_to_string(d.join("claims.md")).unwrap();
        assert!(md.contains("## Claims"));
        let js: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(d.join("claims.json")).unwrap()).unwrap();
        assert_eq!(js["scenario"], case);
        assert!(js["claims"].as_array().unwrap().len() >= 8);
    }
    let all: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("claims.json")).unwrap()).unwrap();
    assert_eq!(all.as_array().unwrap().len(), 3);
    // the printed case 1 says plainly that its command is unreachable
    let md = std::fs::read_to_string(out.join("paper-case1/claims.md")).unwrap();
    assert!(md.contains("unreachable command"), "{md}");
    let index = std::fs::read_to_string(out.join("index.md")).unwrap();
    assert!(index.contains("VARIANT"));
    std::fs::remove_dir_all(&out).unwrap();
}

#[test]
fn run_with_sample_time_writes_outputs() {
    let out = tmp("run");
    let o = dzctl()
        .arg("run")
        .arg(scenario("paper-case2.toml"))
        .args(["--sample-time", "0.001", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let js: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("claims.json")).unwrap()).unwrap();
    assert_eq!(js["sample_time"], 0.001);
    std::fs::remove_dir_all(&out).unwrap();
}

#[test]
fn check_reports_conditions_and_bad_files_exit_2() {
    let o = dzctl()
        .arg("check")
        .arg(scenario("paper-case1.toml"))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(0));
    let s = String::from_utf8_lossy(&o.stdout);
    assert!(s.contains("k_c1*k_c2") && s.contains("FAILS"), "{s}");

    let d = tmp("bad");
    let bad = d.join("bad.toml");
    let text = std::fs::read_to_string(scenario("paper-case2.toml"))
        .unwrap()
        .replace("eps = 0.003", "eps = -0.003");
    std::fs::write(&bad, text).unwrap();
    for cmd in ["check", "run"] {
        let o = dzctl().arg(cmd).arg(&bad).output().unwrap();
        assert_eq!(o.status.code(), Some(2), "{cmd}");
        let e = String::from_utf8_lossy(&o.stderr);
        assert_eq!(e.trim().lines().count(), 1, "one line: {e}");
        assert!(
            e.contains("bad.toml") && e.contains("observer.eps") && e.contains("-0.003"),
            "{e}"
        );
    }
    let o = dzctl()
        .arg("run")
        .arg(scenario("paper-case2.toml"))
        .arg("--sample-time=-1")
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("simulation.sample_time"));
    let o = dzctl()
        .arg("run")
        .arg(d.join("missing.toml"))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn every_command_has_help() {
    for cmd in [
        vec!["--help"],
        vec!["reproduce", "--help"],
        vec!["run", "--help"],
        vec!["check", "--help"],
        vec!["sweep", "--help"],
        vec!["sweep-merge", "--help"],
        vec!["bench", "--help"],
        vec!["sampling-study", "--help"],
    ] {
        let o = dzctl().args(&cmd).output().unwrap();
        assert!(o.status.success(), "{cmd:?}");
        assert!(
            String::from_utf8_lossy(&o.stdout).contains("Usage"),
            "{cmd:?}"
        );
    }
}

/// A plant whose −f_1a is known before any run (the mass–spring–damper: −f_1a = 1) gets a verdict
/// on eq. (67)'s condition from `check`, not "NaN … unknown until a run"; the reactor, whose
/// −f_1a depends on the state, stays unknown.
#[test]
fn check_judges_a_constant_f1a_before_any_run() {
    let out = |name: &str| {
        let o = dzctl().arg("check").arg(scenario(name)).output().unwrap();
        assert!(o.status.success());
        String::from_utf8(o.stdout).unwrap()
    };
    let msd = out("mass-spring-damper.toml");
    let line = msd
        .lines()
        .find(|l| l.contains("-f_1a >= f1a_floor"))
        .unwrap();
    assert!(
        line.ends_with(": holds") && line.contains("value 1e0"),
        "{line}"
    );
    assert!(!msd.contains("NaN"), "{msd}");
    let reactor = out("paper-case2.toml");
    let line = reactor
        .lines()
        .find(|l| l.contains("-f_1a >= f1a_floor"))
        .unwrap();
    assert!(line.contains("unknown until a run"), "{line}");
}

#[test]
fn compare_writes_every_file_and_names_unknown_controllers() {
    let out = tmp("compare");
    let dir = out.join("msd");
    let o = dzctl()
        .args(["compare"])
        .arg(scenario("mass-spring-damper.toml"))
        .args(["--controllers", "paper,pid", "--out"])
        .arg(&dir)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for f in [
        "comparison.json",
        "comparison.md",
        "comparison.csv",
        "overlay.png",
        "overlay.svg",
        "paper/timeseries.csv",
        "pid/timeseries.csv",
        "manifest.json",
    ] {
        assert!(dir.join(f).is_file(), "{f}");
    }
    assert_eq!(png_size(&dir.join("overlay.png")), (1600, 1500));
    // the paper's time series is the one `dzctl run` writes
    let run_dir = out.join("run");
    let o = dzctl()
        .arg("run")
        .arg(scenario("mass-spring-damper.toml"))
        .arg("--out")
        .arg(&run_dir)
        .output()
        .unwrap();
    assert!(o.status.success());
    assert_eq!(
        std::fs::read(run_dir.join("timeseries.csv")).unwrap(),
        std::fs::read(dir.join("paper/timeseries.csv")).unwrap()
    );
    // an unknown name: exit 2, one line naming it, nothing written
    let bad = out.join("bad");
    let o = dzctl()
        .arg("compare")
        .arg(scenario("mass-spring-damper.toml"))
        .args(["--controllers", "pid,lqr", "--out"])
        .arg(&bad)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("`lqr`") && err.contains("--controllers"),
        "{err}"
    );
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    assert!(!bad.exists());
    // a scenario without the baseline's table: exit 2 naming the table and the file
    let o = dzctl()
        .arg("compare")
        .arg(scenario("paper-case1.toml"))
        .args(["--controllers", "all", "--out"])
        .arg(&bad)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("paper-case1.toml") && err.contains("controllers.pid"),
        "{err}"
    );
}

#[test]
fn run_with_a_baseline_writes_its_series_and_metrics() {
    let out = tmp("run-baseline");
    let dir = out.join("pid");
    let o = dzctl()
        .arg("run")
        .arg(scenario("mass-spring-damper.toml"))
        .args(["--controller", "pid", "--out"])
        .arg(&dir)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let header = std::fs::read_to_string(dir.join("timeseries.csv")).unwrap();
    let header = header.lines().next().unwrap();
    assert!(header.starts_with("t,x1,x2,y,r,u_nc,u,"), "{header}");
    assert!(!header.contains("x1_hat"), "{header}");
    let r: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("result.json")).unwrap()).unwrap();
    assert_eq!(r["name"], "pid");
    assert_eq!(r["claims_apply"], false);
    assert!(r["window"]["iae"].as_f64().unwrap() > 0.0);
    assert!(r["claims"]
        .as_array()
        .unwrap()
        .iter()
        .all(|c| c["status"] == "not_applicable"));
    assert_eq!(png_size(&dir.join("overlay.png")), (1600, 1500));
    let o = dzctl()
        .arg("run")
        .arg(scenario("mass-spring-damper.toml"))
        .args(["--controller", "lqr", "--out"])
        .arg(out.join("x"))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("`lqr`"));
}

#[test]
fn tune_writes_a_fragment_that_compare_reads_and_names_bad_arguments() {
    let out = tmp("tune");
    let dir = out.join("pid");
    let o = dzctl()
        .arg("tune")
        .arg(scenario("mass-spring-damper.toml"))
        .args([
            "--controller",
            "pid",
            "--budget",
            "12",
            "--seed",
            "5",
            "--out",
        ])
        .arg(&dir)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for f in [
        "tuned.toml",
        "history.csv",
        "tune.json",
        "tune.md",
        "manifest.json",
    ] {
        assert!(dir.join(f).is_file(), "{f}");
    }
    let hist = std::fs::read_to_string(dir.join("history.csv")).unwrap();
    assert!(
        hist.starts_with("evaluation,cost,k_p,t_i,t_d,b,failed\n"),
        "{hist}"
    );
    assert!(hist.lines().count() <= 13, "budget exceeded: {hist}");
    let js: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("tune.json")).unwrap()).unwrap();
    let tuned_kp = js["result"]["tuned"][0].as_f64().unwrap();
    // compare --params reads the fragment: the PID's k_p in the comparison is the tuned one
    let cmp = out.join("cmp");
    let o = dzctl()
        .arg("compare")
        .arg(scenario("mass-spring-damper.toml"))
        .args(["--controllers", "pid", "--params"])
        .arg(dir.join("tuned.toml"))
        .arg("--out")
        .arg(&cmp)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let c: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(cmp.join("comparison.json")).unwrap())
            .unwrap();
    assert_eq!(
        c["controllers"][0]["parameters"]["k_p"].as_f64(),
        Some(tuned_kp)
    );
    // --within-conditions: the constrained and the unconstrained search, and their difference
    let wc = out.join("wc");
    let o = dzctl()
        .arg("tune")
        .arg(scenario("mass-spring-damper.toml"))
        .args([
            "--controller",
            "paper",
            "--budget",
            "8",
            "--within-conditions",
            "--out",
        ])
        .arg(&wc)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let js: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(wc.join("tune.json")).unwrap()).unwrap();
    let (c, u) = (
        js["result"]["tuned_cost"].as_f64().unwrap(),
        js["unconstrained"]["tuned_cost"].as_f64().unwrap(),
    );
    assert_eq!(js["cost_of_conditions"].as_f64(), Some(c - u));
    let k = &js["result"]["tuned"];
    assert!(
        k[0].as_f64().unwrap() * k[1].as_f64().unwrap() > 0.25,
        "{k}"
    );
    assert!(wc.join("history-unconstrained.csv").is_file());
    // bad arguments: exit 2, one line naming the argument, nothing written
    let bad = out.join("bad");
    for (args, needle) in [
        (vec!["--controller", "lqr"], "`lqr`"),
        (vec!["--controller", "pid", "--budget", "0"], "--budget"),
        (vec!["--controller", "pid", "--budget", "3"], "--budget"),
        (
            vec!["--controller", "pid", "--budget", "100000000000"],
            "above the limit",
        ),
        (vec!["--controller", "pid", "--cost", "mse"], "`mse`"),
        (
            vec!["--controller", "smc", "--within-conditions"],
            "--within-conditions",
        ),
    ] {
        let o = dzctl()
            .arg("tune")
            .arg(scenario("mass-spring-damper.toml"))
            .args(&args)
            .arg("--out")
            .arg(&bad)
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(2), "{args:?}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains(needle), "{args:?}: {err}");
        assert_eq!(err.trim().lines().count(), 1, "{err}");
        assert!(!bad.exists());
    }
    // a scenario without the baseline's table: exit 2 naming the file and the table
    let o = dzctl()
        .arg("tune")
        .arg(scenario("paper-case1.toml"))
        .args(["--controller", "adrc", "--out"])
        .arg(&bad)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("paper-case1.toml") && err.contains("controllers.adrc"),
        "{err}"
    );
}

#[test]
fn sampling_study_names_the_flag_and_file_of_a_bad_sample_time() {
    let out = tmp("study-bad-ts");
    let case2 = scenario("paper-case2.toml");
    for (args, flag, needle) in [
        (vec!["--ts", "0"], "--ts", "must be a finite number > 0"),
        (
            vec!["--ts", "0.1", "--trace-ts", "13"],
            "--trace-ts",
            "paper-case2.toml",
        ),
    ] {
        let o = dzctl()
            .arg("sampling-study")
            .arg(&case2)
            .args(&args)
            .arg("--out")
            .arg(out.join("s"))
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert_eq!(err.lines().count(), 1, "{err}");
        assert!(err.contains(&format!("{flag}: ")), "{err}");
        assert!(err.contains(needle), "{err}");
        assert!(!out.join("s").exists());
    }
    let _ = std::fs::remove_dir_all(&out);
}

/// A bad value in a `--params` fragment is named by its dotted field, without a line number of
/// the merged text (which is no file of the user's).
#[test]
fn a_bad_params_fragment_names_the_field_not_a_merged_line() {
    let d = tmp("bad-params");
    let frag = d.join("frag.toml");
    std::fs::write(&frag, "[controllers.pid]\nk_p = \"a\"\n").unwrap();
    let o = dzctl()
        .arg("compare")
        .arg(scenario("mass-spring-damper.toml"))
        .arg("--params")
        .arg(&frag)
        .arg("--out")
        .arg(d.join("out"))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        e.contains("controllers.pid.k_p") && e.contains("invalid type"),
        "{e}"
    );
    assert!(!e.contains("(line "), "{e}");
    assert!(!d.join("out").exists());
}

/// The shipped `tuned/paper-case2-pid.toml` is what its documented command gives, bit for bit.
#[test]
fn the_shipped_tuned_gains_are_what_tune_gives() {
    let d = tmp("tuned-fresh");
    let o = dzctl()
        .arg("tune")
        .arg(scenario("paper-case2.toml"))
        .args([
            "--controller",
            "pid",
            "--budget",
            "100",
            "--seed",
            "1",
            "--out",
        ])
        .arg(d.join("t"))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let got = std::fs::read_to_string(d.join("t/tuned.toml")).unwrap();
    let shipped = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tuned/paper-case2-pid.toml"),
    )
    .unwrap();
    assert_eq!(
        got, shipped,
        "tuned/paper-case2-pid.toml is out of date (tuned/README.md)"
    );
    let _ = std::fs::remove_dir_all(&d);
}

/// `dzctl run` prints each claim's verdict as the report has it: a claim whose window holds no
/// data is "not evaluated", never "holds".
#[test]
fn run_prints_not_evaluated_for_a_claim_without_data() {
    let d = tmp("not-evaluated");
    let text = std::fs::read_to_string(scenario("paper-case2.toml")).unwrap();
    let f = d.join("s.toml");
    assert!(text.contains("settle_time = 1.0"));
    std::fs::write(&f, text.replace("settle_time = 1.0", "settle_time = 100.0")).unwrap();
    let o = dzctl()
        .arg("run")
        .arg(&f)
        .arg("--out")
        .arg(d.join("out"))
        .output()
        .unwrap();
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(
        out.contains("[not evaluated] tracking_e1_converges"),
        "{out}"
    );
    assert!(!out.contains("[holds] tracking_e1_converges"), "{out}");
    let _ = std::fs::remove_dir_all(&d);
}

/// A scenario whose `simulation.controller` is a baseline runs it through every command: `run`
/// writes the baseline's files (the same as `--controller pid`), `check` says which controller
/// runs, `bench` names it, `sampling-study` judges it ("not applicable" claims) and `sweep` runs
/// it; a baseline without its table is refused by `check` with the field.
#[test]
fn a_scenario_that_chooses_a_baseline_runs_it_in_every_command() {
    let out = tmp("choose-pid");
    let text = std::fs::read_to_string(scenario("mass-spring-damper.toml"))
        .unwrap()
        .replace("[simulation]", "[simulation]\ncontroller = \"pid\"");
    let file = out.join("msd-pid.toml");
    std::fs::write(&file, &text).unwrap();
    let run = |args: &[&str]| {
        let o = dzctl().args(args).output().unwrap();
        assert!(
            o.status.success(),
            "{args:?}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        String::from_utf8_lossy(&o.stdout).into_owned()
    };
    let f = file.to_str().unwrap();
    let a = out.join("a");
    let b = out.join("b");
    let s = run(&["run", f, "--out", a.to_str().unwrap()]);
    assert!(s.contains("(pid)") && s.contains("not applicable"), "{s}");
    run(&[
        "run",
        scenario("mass-spring-damper.toml").to_str().unwrap(),
        "--controller",
        "pid",
        "--out",
        b.to_str().unwrap(),
    ]);
    for name in ["timeseries.csv", "result.json", "claims.json"] {
        assert_eq!(
            std::fs::read(a.join(name)).unwrap(),
            std::fs::read(b.join(name)).unwrap(),
            "{name}"
        );
    }
    assert!(run(&["check", f]).contains("controller: pid"));
    let bench = run(&["bench", f, "--repeats", "2", "--warmup", "0"]);
    assert!(
        bench
            .lines()
            .any(|l| l.contains("mass-spring-damper") && l.contains("pid")),
        "{bench}"
    );
    let st = out.join("study");
    run(&[
        "sampling-study",
        f,
        "--ts",
        "0.01,0.05",
        "--out",
        st.to_str().unwrap(),
    ]);
    let md = std::fs::read_to_string(st.join("study.md")).unwrap();
    assert!(md.contains("not applicable"), "{md}");
    let sweep = out.join("sweep.toml");
    std::fs::write(
        &sweep,
        "name = \"pid-gain\"\nbase = \"msd-pid.toml\"\nruns = 4\nseed = 1\n\
         [[vary]]\nfield = \"controllers.pid.k_p\"\ndist = \"uniform\"\nlow = 2.0\nhigh = 6.0\n",
    )
    .unwrap();
    let sw = out.join("sw");
    run(&[
        "sweep",
        sweep.to_str().unwrap(),
        "--out",
        sw.to_str().unwrap(),
        "--no-plots",
    ]);
    let runs = std::fs::read_to_string(sw.join("runs.csv")).unwrap();
    assert_eq!(runs.lines().count(), 5, "{runs}");
    // every run finished: the last cell, `error`, is empty
    assert!(runs.lines().skip(1).all(|l| l.ends_with(',')), "{runs}");
    // the summary does not count claims that do not apply
    let summary = std::fs::read_to_string(sw.join("summary.md")).unwrap();
    assert!(
        summary.contains("Not applicable: the runs' controller is `pid`"),
        "{summary}"
    );
    assert!(!summary.contains("| claim | held in |"), "{summary}");
    let manifest: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(sw.join("sweep.json")).unwrap()).unwrap();
    assert_eq!(manifest["controller"], "pid");
    assert_eq!(manifest["claims_apply"], false);
    // the baseline's table is required
    let no_table = out.join("no-table.toml");
    let mut file = text.clone();
    let start = file.find("[controllers.pid]").unwrap();
    let end = file[start + 1..]
        .find("\n[")
        .map_or(file.len(), |e| start + 1 + e);
    file.replace_range(start..end, "");
    std::fs::write(&no_table, file).unwrap();
    let o = dzctl().arg("check").arg(&no_table).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(e.contains("simulation.controller"), "{e}");
}
