//! The sampled-data study through the library (`dzctl_sim::study`): the reference row comes
//! first, each sampled row is the run at its sample time and is judged against the reference,
//! and the written files hold one line per run.

// Test code: its helpers fail by panicking.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::cell::RefCell;
use std::path::{Path, PathBuf};

use dzctl_sim::scenario::Scenario;
use dzctl_sim::study::{
    check_sample_times, judge, study_scenario, to_csv, write_study, write_traces,
};

fn scenario(file: &str) -> (PathBuf, Scenario) {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenarios")
        .join(file);
    let sc = Scenario::load(&p).unwrap();
    (p, sc)
}

#[test]
fn a_study_runs_the_reference_then_each_sample_time_and_writes_its_files() {
    let list = vec![scenario("paper-case2.toml")];
    let ts = check_sample_times(&[0.5, 0.01, 0.5], &list).unwrap();
    assert_eq!(ts, [0.01, 0.5]);
    let sc = &list[0].1;
    let seen = RefCell::new(Vec::new());
    let st = study_scenario(sc, &ts, &|t| seen.borrow_mut().push(t)).unwrap();
    assert_eq!(*seen.borrow(), [None, Some(0.01), Some(0.5)]);
    assert_eq!(st.rows.len(), 3);
    assert_eq!(st.reference().ts, None);
    assert!(st.reference().breaks.is_empty());
    let sampled: Vec<Option<f64>> = st.sampled().iter().map(|r| r.ts).collect();
    assert_eq!(sampled, [Some(0.01), Some(0.5)]);
    for row in st.sampled() {
        assert_eq!(judge(sc, &st.reference().metrics, row), row.breaks);
        assert_eq!(row.n_claims, st.reference().n_claims);
    }
    // the verdict agrees with the rows
    let first = st.sampled().iter().find(|r| !r.breaks.is_empty());
    assert_eq!(
        st.first_break().map(|b| b.0),
        first.and_then(|r| r.ts),
        "{}",
        st.verdict()
    );
    assert_eq!(st.verdict().starts_with("breaks"), first.is_some());

    let dir = std::env::temp_dir().join(format!("dzctl-study-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let studies = [st];
    let files = write_study(&studies, "dzctl sampling-study x", &dir).unwrap();
    let names: Vec<String> = files
        .iter()
        .map(|p| p.file_name().unwrap().to_string_lossy().into_owned())
        .collect();
    assert_eq!(names, ["study.csv", "study.md", "study.png", "study.svg"]);
    let csv = std::fs::read_to_string(dir.join("study.csv")).unwrap();
    assert_eq!(csv, to_csv(&studies));
    assert_eq!(csv.lines().count(), 1 + studies[0].rows.len());
    let md = std::fs::read_to_string(dir.join("study.md")).unwrap();
    assert!(md.contains("dzctl sampling-study x"));
    let traces = write_traces(sc, &[0.5], &dir).unwrap();
    assert_eq!(traces.len(), 2);
    assert!(traces.iter().all(|p| p.exists()));
    let _ = std::fs::remove_dir_all(&dir);
}
