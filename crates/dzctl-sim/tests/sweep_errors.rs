//! The sweep module's typed errors: each names the file, field, row or run it is about, and an
//! error that wraps a lower-level one (I/O, CSV, JSON, a scenario, a field path) gives it back
//! as its `source()`, while its one line stays the one the command line prints.

// Test code: its helpers fail by panicking.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::error::Error;
use std::path::{Path, PathBuf};

use dzctl_sim::scenario::ScenarioError;
use dzctl_sim::sweep::{
    manifest_json_string, merge_outputs, parse_output, read_output, read_runs_csv, runs_csv_string,
    FieldError, Manifest, Outcome, RunRecord, RunsReader, Shard, Sweep, SweepError, TableError,
    METRICS,
};

fn scenarios_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios")
}

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("dzctl-sweeperr-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Paper case 2 with a drawn a_cbi on both sides of 1, so that some draws are invalid.
const QUICK: &str = r#"
name = "quick"
base = "paper-case2.toml"
runs = 8
seed = 11
output_dt = 0.05
[set]
simulation.horizon = 3.0
[[vary]]
field = "plant.a_cbi"
dist = "uniform"
low = 0.5
high = 1.5
"#;

fn quick() -> Sweep {
    Sweep::from_toml_str(QUICK, &scenarios_dir(), "quick").unwrap()
}

fn spec_err(text: &str) -> SweepError {
    Sweep::from_toml_str(text, &scenarios_dir(), "t").unwrap_err()
}

/// Synthetic records of `m` (no simulation): one finished, one failed.
fn records(m: &Manifest) -> Vec<RunRecord> {
    vec![
        RunRecord {
            index: 0,
            seed: 1,
            values: vec![0.75; m.fields.len()],
            outcome: Outcome::Ok {
                metrics: vec![0.5; METRICS.len()],
                holds: vec![true; m.claims.len()],
            },
        },
        RunRecord {
            index: 1,
            seed: 2,
            values: vec![1.25; m.fields.len()],
            outcome: Outcome::Failed("invalid draw: plant.a_cbi: too large".into()),
        },
    ]
}

/// The chain of `source()`s below `e`, as texts.
fn chain(e: &dyn Error) -> Vec<String> {
    let mut out = Vec::new();
    let mut cur = e.source();
    while let Some(s) = cur {
        out.push(s.to_string());
        cur = s.source();
    }
    out
}

#[test]
fn a_runs_csv_that_cannot_be_read_gives_the_io_error_as_source() {
    let sw = quick();
    let m = Manifest::new(&sw, None);
    let dir = temp_dir("missing");
    let path = dir.join("runs.csv");
    let e = read_runs_csv(&path, &m).unwrap_err();
    let io: &std::io::Error = e
        .source()
        .and_then(|s| s.downcast_ref::<std::io::Error>())
        .unwrap_or_else(|| panic!("no io::Error source in `{e}`"));
    assert_eq!(io.kind(), std::io::ErrorKind::NotFound);
    assert!(
        matches!(&e, TableError::Io { path: p, .. } if *p == path),
        "{e:?}"
    );
    // the one line: the path, then the I/O error
    let line = format!("{}: {io}", path.display());
    assert_eq!(e.to_string(), line);
    // as a sweep error (what the functions that read folders give), the same line and source
    let e = SweepError::from(e);
    assert_eq!(e.to_string(), line);
    assert!(e
        .source()
        .and_then(|s| s.downcast_ref::<std::io::Error>())
        .is_some());
    assert!(
        !e.is_input(),
        "a file that cannot be read is not a rejected input: {e:?}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_malformed_runs_csv_gives_the_csv_error_as_source_under_the_output_label() {
    let sw = quick();
    let m = Manifest::new(&sw, None);
    let json = manifest_json_string(&m);
    let csv = runs_csv_string(&m, &records(&m));
    assert!(parse_output("task 1", &json, &csv).is_ok());
    // a row with one cell too many: a CSV error, wrapped in the output it belongs to
    let (head, rest) = csv.split_once('\n').unwrap();
    let bad = format!("{head}\n{},extra\n", rest.lines().next().unwrap());
    let e = parse_output("task 1", &json, &bad).unwrap_err();
    assert!(e.is_input(), "{e:?}");
    assert_eq!(e.file().as_deref(), Some("task 1"));
    let inner = e
        .source()
        .and_then(|s| s.downcast_ref::<TableError>())
        .unwrap_or_else(|| panic!("no table error under `{e}`"));
    assert!(
        matches!(inner, TableError::Csv { label, .. } if label == "task 1/runs.csv"),
        "{inner:?}"
    );
    let csv_err = inner
        .source()
        .and_then(|s| s.downcast_ref::<csv::Error>())
        .unwrap_or_else(|| panic!("no csv::Error under `{inner}`"));
    assert_eq!(
        e.to_string(),
        format!("task 1: task 1/runs.csv: {csv_err}"),
        "the line is the labels, then the CSV error"
    );
    assert_eq!(chain(&e).len(), 2, "{:?}", chain(&e));
    // a cell that is not a number names the line and the column, and has no lower error
    let bad = csv.replacen("\n0,1,0.75", "\n0,1,abc", 1);
    assert_ne!(bad, csv);
    let e = parse_output("task 1", &json, &bad).unwrap_err();
    let inner = e.source().and_then(|s| s.downcast_ref::<TableError>());
    match inner {
        Some(TableError::Cell {
            line,
            column,
            value,
            ..
        }) => {
            assert_eq!(
                (*line, column.as_str(), value.as_str()),
                (2, "plant.a_cbi", "abc")
            );
        }
        other => panic!("not a cell error: {other:?} (from `{e}`)"),
    }
}

#[test]
fn a_header_that_does_not_match_names_the_expected_columns() {
    let sw = quick();
    let m = Manifest::new(&sw, None);
    let text = "index,seed,plant.tau_v\n";
    let e = RunsReader::from_reader(text.as_bytes(), "mem", &m)
        .err()
        .unwrap();
    match &e {
        TableError::Header { label, expected } => {
            assert_eq!(label, "mem");
            assert_eq!(expected, &m.columns());
        }
        other => panic!("not a header error: {other:?}"),
    }
    assert!(e.to_string().contains(&m.columns().join(",")), "{e}");
}

#[test]
fn a_bad_set_path_names_the_override_and_the_path() {
    let text = QUICK.replace("simulation.horizon = 3.0", "plant.nope.x = 1.0");
    let e = spec_err(&text);
    assert!(e.is_input());
    assert_eq!(e.field(), "set.plant.nope.x");
    let fe = e
        .source()
        .and_then(|s| s.downcast_ref::<FieldError>())
        .unwrap_or_else(|| panic!("no field error under `{e}`"));
    match fe {
        FieldError::NoTable { path, table } => {
            assert_eq!(
                (path.as_str(), table.as_str()),
                ("plant.nope.x", "plant.nope")
            );
        }
        other => panic!("not a missing table: {other:?}"),
    }
    assert_eq!(e.to_string(), format!("set.plant.nope.x: {fe}"));
    assert_eq!(e.message(), fe.to_string());
    // a path that is not one names the vary entry
    let text = QUICK.replace("field = \"plant.a_cbi\"", "field = \"plant..a_cbi\"");
    let e = spec_err(&text);
    assert_eq!(e.field(), "vary #1 (plant..a_cbi)");
    assert!(
        matches!(
            e.source().and_then(|s| s.downcast_ref::<FieldError>()),
            Some(FieldError::NotAPath { path }) if path == "plant..a_cbi"
        ),
        "{e:?}"
    );
}

#[test]
fn a_base_that_cannot_be_read_keeps_the_scenario_error() {
    let dir = temp_dir("base");
    let p = dir.join("s.toml");
    std::fs::write(&p, QUICK.replace("paper-case2.toml", "no-such-case.toml")).unwrap();
    let e = Sweep::load(&p).unwrap_err();
    assert_eq!(e.file(), Some(p.display().to_string()));
    assert_eq!(e.field(), "base");
    let se = e
        .source()
        .and_then(|s| s.downcast_ref::<ScenarioError>())
        .unwrap_or_else(|| panic!("no scenario error under `{e}`"));
    assert!(se.to_string().contains("no-such-case.toml"), "{se}");
    assert_eq!(e.to_string(), format!("{}: base: {se}", p.display()));
    // a sweep file that cannot be read at all keeps the I/O error
    let missing = dir.join("none.toml");
    let e = Sweep::load(&missing).unwrap_err();
    assert!(e.is_input());
    assert!(
        e.source()
            .and_then(|s| s.downcast_ref::<std::io::Error>())
            .is_some(),
        "{e:?}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_toml_error_names_the_line_and_keeps_the_parser_error() {
    let e = spec_err("name = \"x\"\nruns = [\n");
    match &e {
        SweepError::Syntax { line, .. } => assert_eq!(*line, Some(2)),
        other => panic!("not a syntax error: {other:?}"),
    }
    assert!(e.to_string().starts_with("line 2: "), "{e}");
    assert!(
        e.source()
            .and_then(|s| s.downcast_ref::<toml::de::Error>())
            .is_some(),
        "{e:?}"
    );
}

#[test]
fn an_invalid_draw_is_a_draw_error_holding_the_scenario_error() {
    let sw = quick();
    let (mut ok, mut bad) = (0, 0);
    for i in 0..sw.runs {
        let d = sw.draw(i);
        match sw.scenario(&d) {
            Ok(_) => ok += 1,
            Err(e) => {
                bad += 1;
                let SweepError::Draw { index, source } = &e else {
                    panic!("draw {i}: not a draw error: {e:?}");
                };
                assert_eq!(*index, i);
                assert_eq!(source.field, "plant.a_cbi", "draw {i}: {e}");
                assert_eq!(e.to_string(), source.to_string());
                assert!(!e.is_input());
            }
        }
    }
    assert!(
        ok > 0 && bad > 0,
        "{ok} valid and {bad} invalid draws of {}",
        sw.runs
    );
}

#[test]
fn folder_errors_name_the_folder_and_keep_the_inner_error() {
    let dir = temp_dir("folder");
    let e = read_output(&dir).unwrap_err();
    assert!(e.is_input(), "{e:?}");
    assert!(e.to_string().starts_with(&dir.display().to_string()), "{e}");
    // a manifest out of bounds: the folder, then `sweep.json: <field>: …`
    let sw = quick();
    let mut m = Manifest::new(&sw, Some(Shard { k: 1, n: 2 }));
    m.shard = Some(Shard { k: 3, n: 2 });
    let e = parse_output("part", &manifest_json_string(&m), "").unwrap_err();
    let inner = e.source().and_then(|s| s.downcast_ref::<TableError>());
    assert!(
        matches!(
            inner,
            Some(TableError::Manifest {
                field: "shard.k",
                ..
            })
        ),
        "{e:?}"
    );
    assert!(
        e.to_string().starts_with("part: sweep.json: shard.k: "),
        "{e}"
    );
    // malformed JSON keeps the serde error
    let e = parse_output("part", "{", "").unwrap_err();
    assert!(
        e.source()
            .and_then(|s| s.downcast_ref::<serde_json::Error>())
            .is_some(),
        "{e:?}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn file_field_and_message_split_the_line_as_python_shows_them() {
    let sw = quick();
    // one shard of two, alone: the missing shard, named without a folder
    let m = Manifest::new(&sw, Some(Shard { k: 1, n: 2 }));
    let recs: Vec<RunRecord> = (0..sw.runs)
        .step_by(2)
        .map(|i| RunRecord {
            index: i,
            seed: i as u64,
            values: vec![1.0],
            outcome: Outcome::Failed("x".into()),
        })
        .collect();
    let e = merge_outputs(vec![("a".into(), (m.clone(), recs))]).unwrap_err();
    assert!(e.is_input());
    assert_eq!((e.file(), e.field()), (None, String::new()));
    assert_eq!(e.message(), e.to_string());
    assert!(e.message().contains("missing shard 2/2"), "{e}");
    // an error inside an output: the output is the file, the rest is the message
    let e = parse_output("task 9", &manifest_json_string(&m), "index\n").unwrap_err();
    let inner = e.source().map(ToString::to_string).unwrap();
    assert_eq!(e.file().as_deref(), Some("task 9"));
    assert_eq!(e.message(), inner);
    assert_eq!(e.to_string(), format!("task 9: {inner}"));
    // a sweep field: file, field and message as the one line joins them
    let dir = temp_dir("split");
    let p = dir.join("s.toml");
    std::fs::write(&p, QUICK.replace("runs = 8", "runs = 0")).unwrap();
    let e = Sweep::load(&p).unwrap_err();
    let file = p.display().to_string();
    assert_eq!(e.file().as_deref(), Some(file.as_str()));
    assert_eq!(e.field(), "runs");
    assert_eq!(e.to_string(), format!("{file}: runs: {}", e.message()));
    let _ = std::fs::remove_dir_all(&dir);
}
