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
