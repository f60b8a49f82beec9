//! Sweeps in memory: value-tree sweep files, shard outputs as text, and their merge, which
//! must agree exactly with the folder-based `merge` (what `dzctl sweep-merge` does).

// Test code: its helpers fail by panicking, and it may print what it measured.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
#![allow(clippy::print_stdout, clippy::print_stderr)]

use std::path::{Path, PathBuf};

use dzctl_sim::sweep::{
    execute, manifest_json_string, merge, merge_outputs, parse_output, runs_csv_string,
    write_outputs, ExecOptions, Manifest, Shard, Sweep,
};

fn scenarios_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios")
}

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("dzctl-sweepmem-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Paper case 2 shortened to 3 min with coarse rows, a drawn a_cbi that sometimes leaves
/// |a_cbi| < 1 (failed runs are part of what must merge) and a drawn tau_v.
const QUICK: &str = r#"
name = "quick"
base = "paper-case2.toml"
runs = 6
seed = 11
output_dt = 0.05
[set]
simulation.horizon = 3.0
claims.settle_time = 0.5
[[vary]]
field = "plant.a_cbi"
dist = "uniform"
low = 0.5
high = 1.5
[[vary]]
field = "plant.tau_v"
dist = "uniform"
low = 0.08
high = 0.12
"#;

fn quick() -> Sweep {
    Sweep::from_toml_str(QUICK, &scenarios_dir(), "quick").unwrap()
}

fn run(sw: &Sweep, shard: Option<Shard>) -> Vec<dzctl_sim::sweep::RunRecord> {
    let opts = ExecOptions {
        shard,
        threads: Some(1),
        ..ExecOptions::default()
    };
    execute(sw, &opts, &|| {}).unwrap()
}

#[test]
fn value_tree_sweep_equals_the_text_sweep() {
    let a = quick();
    let v: toml::Value = toml::from_str(QUICK).unwrap();
    let b = Sweep::from_value(v, &scenarios_dir(), "quick").unwrap();
    assert_eq!(a.fingerprint, b.fingerprint);
    assert_eq!(a.draw(3), b.draw(3));
}

#[test]
fn value_tree_errors_name_the_path() {
    let mut v: toml::Value = toml::from_str(QUICK).unwrap();
    v["vary"][1]
        .as_table_mut()
        .unwrap()
        .insert("low".into(), toml::Value::String("small".into()));
    let e = Sweep::from_value(v, &scenarios_dir(), "quick").unwrap_err();
    assert_eq!(e.field(), "vary[1].low");
    let e = Sweep::from_value(toml::Value::Integer(3), &scenarios_dir(), "quick").unwrap_err();
    assert!(e.message().contains("table"), "{e}");
}

#[test]
fn texts_are_the_files_and_parse_back() {
    let sw = quick();
    let shard = Some(Shard { k: 2, n: 3 });
    let recs = run(&sw, shard);
    let m = Manifest::new(&sw, shard);
    let dir = temp_dir("texts");
    write_outputs(&dir, &m, &recs, false).unwrap();
    let csv = runs_csv_string(&m, &recs);
    let json = manifest_json_string(&m);
    assert_eq!(csv, std::fs::read_to_string(dir.join("runs.csv")).unwrap());
    assert_eq!(
        json,
        std::fs::read_to_string(dir.join("sweep.json")).unwrap()
    );
    let (m2, recs2) = parse_output("task 2", &json, &csv).unwrap();
    assert_eq!(m2, m);
    assert_eq!(recs2, recs);
    let bad = csv.replacen("\n1,", "\nx,", 1);
    let e = parse_output("task 2", &json, &bad).unwrap_err();
    assert!(
        e.to_string().starts_with("task 2: task 2/runs.csv: line 2"),
        "{e}"
    );
}

#[test]
fn in_memory_merge_equals_the_folder_merge_and_the_whole_sweep() {
    let sw = quick();
    let n = 3;
    let mut dirs = Vec::new();
    let mut parts = Vec::new();
    // given out of order: the merge does not depend on the order
    for k in [3, 1, 2] {
        let s = Some(Shard { k, n });
        let recs = run(&sw, s);
        let m = Manifest::new(&sw, s);
        let d = temp_dir(&format!("shard{k}"));
        write_outputs(&d, &m, &recs, false).unwrap();
        dirs.push(d);
        let texts = (manifest_json_string(&m), runs_csv_string(&m, &recs));
        parts.push((
            format!("shard {k}"),
            parse_output("x", &texts.0, &texts.1).unwrap(),
        ));
    }
    let from_folders = merge(&dirs).unwrap();
    let from_memory = merge_outputs(parts.clone()).unwrap();
    assert_eq!(from_memory, from_folders);
    let whole = run(&sw, None);
    let m = Manifest::new(&sw, None);
    assert_eq!(
        runs_csv_string(&from_memory.0, &from_memory.1),
        runs_csv_string(&m, &whole)
    );
    assert_eq!(
        manifest_json_string(&from_memory.0),
        manifest_json_string(&m)
    );
    // a missing shard is named, as by sweep-merge
    parts.pop();
    let e = merge_outputs(parts).unwrap_err();
    assert!(e.message().contains("missing shard 2/3"), "{e}");
}
