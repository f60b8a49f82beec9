//! The experiment pipeline (`dzctl_sim::pipeline`): what it writes follows its options, the CSV
//! it streams is the run's every row, its claims are those of the metrics of the same run, and
//! a refused sample time is an input error.

// Test code: its helpers fail by panicking.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::path::{Path, PathBuf};

use dzctl_sim::claims::{evaluate, metrics_config};
use dzctl_sim::metrics::MetricsAccumulator;
use dzctl_sim::pipeline::{run_into, Options, PipelineError, Stage};
use dzctl_sim::record::Trace;
use dzctl_sim::run::run;
use dzctl_sim::scenario::Scenario;

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("dzctl-pipeline-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn scenario(file: &str) -> Scenario {
    Scenario::load(
        &Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../scenarios")
            .join(file),
    )
    .unwrap()
}

fn names(files: &[PathBuf]) -> Vec<String> {
    files
        .iter()
        .map(|p| p.file_name().unwrap().to_string_lossy().into_owned())
        .collect()
}

#[test]
fn everything_is_written_and_matches_a_direct_run() {
    let sc = scenario("mass-spring-damper.toml");
    let dir = tmp("all");
    let stages = std::cell::RefCell::new(Vec::new());
    let out = run_into(&sc, &dir, &Options::default(), &|s| {
        stages.borrow_mut().push(s);
    })
    .unwrap();
    assert_eq!(
        names(&out.files),
        [
            "timeseries.csv",
            "observer.png",
            "observer.svg",
            "controller.png",
            "controller.svg",
            "claims.md",
            "claims.json"
        ]
    );
    for f in &out.files {
        assert!(std::fs::metadata(f).unwrap().len() > 0, "{}", f.display());
    }
    assert_eq!(*stages.borrow(), [Stage::Simulating, Stage::Plotting]);

    // The CSV holds every row of the same run, bit for bit.
    let mut direct = Trace::new(1);
    let summary = run(&sc, &mut direct).unwrap();
    let csv = Trace::read_csv(&dir.join("timeseries.csv")).unwrap();
    assert_eq!(csv.len(), direct.len());
    assert_eq!(summary.rows, out.summary.rows);
    for name in ["t", "x1", "u", "e1"] {
        let (a, b) = (csv.column(name).unwrap(), direct.column(name).unwrap());
        assert!(
            a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits()),
            "{name}"
        );
    }

    // The claims are those of the run's metrics.
    let mut acc = MetricsAccumulator::new(metrics_config(&sc));
    run(&sc, &mut acc).unwrap();
    let report = evaluate(&sc, &acc.finish());
    assert_eq!(
        serde_json::to_string(&report).unwrap(),
        serde_json::to_string(&out.report).unwrap()
    );
    let js = std::fs::read_to_string(dir.join("claims.json")).unwrap();
    assert_eq!(js, serde_json::to_string_pretty(&report).unwrap());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn options_choose_the_files_and_the_sample_time() {
    let sc = scenario("paper-case2.toml");
    let dir = tmp("claims-only");
    let opts = Options {
        sample_time: Some(0.05),
        timeseries: false,
        figures: false,
        claims: true,
        ..Options::default()
    };
    let out = run_into(&sc, &dir, &opts, &|s| assert_ne!(s, Stage::Plotting)).unwrap();
    assert_eq!(names(&out.files), ["claims.md", "claims.json"]);
    assert!(!dir.join("timeseries.csv").exists());
    assert!(!dir.join("observer.png").exists());
    assert_eq!(out.summary.sample_time, Some(0.05));
    assert!(out.summary.segments > 0);

    let none = Options {
        sample_time: None,
        timeseries: false,
        figures: false,
        claims: false,
        ..Options::default()
    };
    let out = run_into(&sc, &dir, &none, &|_| {}).unwrap();
    assert!(out.files.is_empty());
    assert_eq!(out.summary.sample_time, None);
    assert!(!out.report.claims.is_empty());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_refused_sample_time_is_an_input_error_and_a_missing_folder_is_not() {
    let sc = scenario("paper-case2.toml");
    let dir = tmp("refused");
    let opts = Options {
        sample_time: Some(-1.0),
        ..Options::default()
    };
    let e = run_into(&sc, &dir, &opts, &|_| {}).unwrap_err();
    assert!(matches!(e, PipelineError::SampleTime(_)), "{e}");
    assert!(e.is_input());
    assert!(std::error::Error::source(&e).is_some());
    assert!(e.to_string().contains("sample_time"), "{e}");
    assert!(std::fs::read_dir(&dir).unwrap().next().is_none());

    let missing = dir.join("does-not-exist");
    let e = run_into(&sc, &missing, &Options::default(), &|_| {}).unwrap_err();
    assert!(matches!(e, PipelineError::Csv(_)), "{e}");
    assert!(!e.is_input());
    assert!(e.to_string().contains("timeseries.csv"), "{e}");
    let _ = std::fs::remove_dir_all(&dir);
}
