//! `dzctl export-fmu` end to end: the archive is written from the scenario, and a missing FMU
//! binary is an input error (exit code 2) naming the cargo command that builds it.

// Test code: its helpers fail by panicking, and it may print what it measured.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
#![allow(clippy::print_stdout, clippy::print_stderr)]

use std::path::{Path, PathBuf};
use std::process::Command;

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("dzctl-fmu-cli-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn case2() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/paper-case2.toml")
}

#[test]
fn export_fmu_writes_the_archive_with_the_scenario_start_values() {
    let d = tmp("ok");
    let bin = d.join("libfake.so");
    std::fs::write(&bin, b"stand-in for the FMU binary").unwrap();
    let out = d.join("sub/case2.fmu");
    let o = Command::new(env!("CARGO_BIN_EXE_dzctl"))
        .arg("export-fmu")
        .arg(case2())
        .arg("--out")
        .arg(&out)
        .arg("--binary")
        .arg(&bin)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let bytes = std::fs::read(&out).unwrap();
    assert_eq!(&bytes[..2], b"PK", "a zip archive");
    let text = String::from_utf8_lossy(&bytes);
    assert!(text.contains("modelDescription.xml") && text.contains("resources/start.txt"));
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(stdout.contains("model case2"), "{stdout}");
}

#[test]
fn a_missing_fmu_binary_is_an_input_error_naming_the_build_command() {
    let d = tmp("missing");
    let o = Command::new(env!("CARGO_BIN_EXE_dzctl"))
        .arg("export-fmu")
        .arg(case2())
        .arg("--out")
        .arg(d.join("x.fmu"))
        .arg("--binary")
        .arg(d.join("nope.so"))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        e.contains("nope.so") && e.contains("cargo build --release -p dzctl-fmu"),
        "{e}"
    );
    assert!(!d.join("x.fmu").exists());
}

/// With stdout closed (`dzctl export-fmu … | head -0`) the archive is still written and the
/// command exits 0 without a panic (its report line used `println!`, which panics on EPIPE).
#[test]
fn export_fmu_with_a_closed_stdout_ends_quietly() {
    let d = tmp("closed");
    let bin = d.join("libfake.so");
    std::fs::write(&bin, b"stand-in for the FMU binary").unwrap();
    let out = d.join("case2.fmu");
    let (reader, writer) = std::io::pipe().unwrap();
    drop(reader);
    let o = Command::new(env!("CARGO_BIN_EXE_dzctl"))
        .arg("export-fmu")
        .arg(case2())
        .arg("--out")
        .arg(&out)
        .arg("--binary")
        .arg(&bin)
        .stdout(writer)
        .output()
        .unwrap();
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(!e.contains("panicked"), "{e}");
    assert_eq!(o.status.code(), Some(0), "{e}");
    assert!(std::fs::metadata(&out).unwrap().len() > 0);
}
