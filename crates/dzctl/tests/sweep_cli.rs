//! `dzctl sweep` and `dzctl sweep-merge` end to end: every output file is written and parses,
//! merged shards reproduce the summary, and invalid input exits with code 2 naming the field.

// Test code: its helpers fail by panicking, and it may print what it measured.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
#![allow(clippy::print_stdout, clippy::print_stderr)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn dzctl(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_dzctl"))
        .args(args)
        .output()
        .expect("dzctl runs")
}

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("dzctl-sweep-cli-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn base() -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenarios/paper-case2.toml")
        .display()
        .to_string()
        .replace('\\', "/")
}

/// Four short runs of paper case 2 (3 min horizon, coarse rows): cheap in a debug build.
fn tiny(vary: &str) -> String {
    format!(
        "name = \"tiny\"\nbase = \"{}\"\nruns = 4\nseed = 3\noutput_dt = 0.05\n[set]\n\
         simulation.horizon = 3.0\nclaims.settle_time = 0.5\n{vary}",
        base()
    )
}

const VARY: &str =
    "[[vary]]\nfield = \"plant.a_cbi\"\ndist = \"uniform\"\nlow = 0.0\nhigh = 0.16\n";

fn ok(o: &Output) {
    assert!(
        o.status.success(),
        "exit {:?}\nstdout: {}\nstderr: {}",
        o.status.code(),
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

#[test]
fn a_tiny_sweep_writes_every_output_and_shards_merge_to_it() {
    let dir = temp_dir("ok");
    let file = dir.join("tiny.toml");
    std::fs::write(&file, tiny(VARY)).unwrap();
    let out = dir.join("whole");
    let o = dzctl(&[
        "sweep",
        s(&file),
        "--out",
        s(&out),
        "--keep-traces",
        "-j",
        "2",
    ]);
    ok(&o);
    assert!(String::from_utf8_lossy(&o.stdout).contains("tiny: 4 runs"));

    let csv = std::fs::read_to_string(out.join("runs.csv")).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines.len(), 5, "{csv}");
    let header: Vec<&str> = lines[0].split(',').collect();
    for col in [
        "index",
        "seed",
        "plant.a_cbi",
        "max_abs_e1_settled",
        "iae_e1",
        "u_total_variation",
        "saturation_fraction",
        "max_abs_x1_bar",
        "theta1_final",
        "theta2_final",
        "holds_tracking_e1_converges",
        "claims_held",
        "error",
    ] {
        assert!(header.contains(&col), "column {col} missing: {header:?}");
    }
    for (i, line) in lines[1..].iter().enumerate() {
        let cells: Vec<&str> = line.split(',').collect();
        assert_eq!(cells.len(), header.len(), "{line}");
        assert_eq!(cells[0], i.to_string());
        assert_eq!(cells.last(), Some(&""), "run {i} failed: {line}");
        for c in &cells[1..cells.len() - 1] {
            c.parse::<f64>()
                .unwrap_or_else(|_| panic!("`{c}` in {line}"));
        }
    }
    let sm: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(sm["runs"], 4);
    assert_eq!(sm["ok"], 4);
    assert_eq!(sm["metrics"].as_array().unwrap().len(), 11);
    assert_eq!(sm["metrics"][0]["name"], "max_abs_e1_settled");
    assert_eq!(sm["metrics"][0]["count"], 4);
    assert!(sm["metrics"][0]["p50"].is_f64());
    assert!(sm["claims"].as_array().unwrap().len() > 1);
    let manifest: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("sweep.json")).unwrap()).unwrap();
    assert_eq!(manifest["fields"][0], "plant.a_cbi");
    let md = std::fs::read_to_string(out.join("summary.md")).unwrap();
    assert!(md.starts_with("# Sweep summary: tiny"), "{md}");
    assert!(md.contains("| `max_abs_e1_settled` | 4 |"), "{md}");
    let png = std::fs::read(out.join("histograms.png")).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    let svg = std::fs::read_to_string(out.join("histograms.svg")).unwrap();
    assert!(svg.starts_with("<svg") && svg.contains("max_abs_e1_settled"));
    for i in 0..4 {
        let t = std::fs::read_to_string(out.join(format!("traces/run-{i:06}.csv"))).unwrap();
        assert!(t.starts_with("t,x1,"), "trace {i}");
    }

    // two shards merged give the same summary, byte for byte
    let mut shards = Vec::new();
    for k in 1..=2 {
        let d = dir.join(format!("shard-{k}"));
        ok(&dzctl(&[
            "sweep",
            s(&file),
            "--shard",
            &format!("{k}/2"),
            "--out",
            s(&d),
            "--no-plots",
            "-j",
            "1",
        ]));
        shards.push(d);
    }
    let merged = dir.join("merged");
    ok(&dzctl(&[
        "sweep-merge",
        s(&shards[1]),
        s(&shards[0]),
        "--out",
        s(&merged),
        "--no-plots",
    ]));
    for f in ["summary.json", "runs.csv"] {
        assert_eq!(
            std::fs::read_to_string(out.join(f)).unwrap(),
            std::fs::read_to_string(merged.join(f)).unwrap(),
            "{f}"
        );
    }
    // an incomplete merge is invalid input
    let o = dzctl(&["sweep-merge", s(&shards[0]), "--out", s(&dir.join("m2"))]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("missing shard 2/2"));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn invalid_sweeps_exit_with_code_2_and_name_the_field() {
    let dir = temp_dir("bad");
    let file = dir.join("bad.toml");
    std::fs::write(
        &file,
        tiny("[[vary]]\nfield = \"plant.a_cbi\"\ndist = \"uniform\"\nlow = 0.3\nhigh = 0.1\n"),
    )
    .unwrap();
    let o = dzctl(&["sweep", s(&file), "--out", s(&dir.join("out"))]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("bad.toml"), "{err}");
    assert!(err.contains("vary #1 (plant.a_cbi)"), "{err}");
    assert!(err.contains("low = 0.3 is above high = 0.1"), "{err}");

    let good = dir.join("good.toml");
    std::fs::write(&good, tiny(VARY)).unwrap();
    for spec in ["3/2", "0/2", "1/0", "x"] {
        let o = dzctl(&[
            "sweep",
            s(&good),
            "--shard",
            spec,
            "--out",
            s(&dir.join("o")),
        ]);
        assert_eq!(o.status.code(), Some(2), "{spec}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains("--shard") && err.contains(spec), "{err}");
    }
    assert!(
        !dir.join("o").exists(),
        "nothing is written for invalid input"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
