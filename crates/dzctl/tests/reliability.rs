//! The guarantees of docs/RELIABILITY.md, end to end: a closed stdout, names that are paths,
//! errors that name the file, locked and atomic output folders, killed runs, shard manifests
//! with absurd numbers. `DZCTL_BIN` runs them against another build (to see them fail before a
//! fix).

// Test code: its helpers fail by panicking, and it may print what it measured.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
#![allow(clippy::print_stdout, clippy::print_stderr)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

fn bin() -> PathBuf {
    std::env::var_os("DZCTL_BIN")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_BIN_EXE_dzctl")))
}

fn dzctl() -> Command {
    Command::new(bin())
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("dzctl-rel-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// Paper case 2 with `horizon` (min) and `name`.
fn case2(horizon: f64, name: &str) -> String {
    let text = std::fs::read_to_string(root().join("scenarios/paper-case2.toml")).unwrap();
    assert!(text.contains("horizon = 12.0") && text.contains("name = \"paper-case2\""));
    text.replace("horizon = 12.0", &format!("horizon = {horizon:?}"))
        .replace("output_dt = 0.001", "output_dt = 0.01")
        .replace(
            "name = \"paper-case2\"",
            &format!("name = {}", toml_string(name)),
        )
}

/// `s` as a TOML basic string.
fn toml_string(s: &str) -> String {
    let mut t = String::from("\"");
    for c in s.chars() {
        match c {
            '"' => t.push_str("\\\""),
            '\\' => t.push_str("\\\\"),
            c if c.is_control() => t.push_str(&format!("\\u{:04X}", c as u32)),
            c => t.push(c),
        }
    }
    t.push('"');
    t
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Waits for `child` at most `limit`; kills it (and fails) when it takes longer.
fn wait_bounded(mut child: std::process::Child, limit: Duration, what: &str) -> Output {
    let t0 = Instant::now();
    loop {
        if child.try_wait().unwrap().is_some() {
            return child.wait_with_output().unwrap();
        }
        if t0.elapsed() > limit {
            let _ = child.kill();
            let _ = child.wait();
            panic!("{what}: still running after {limit:?}");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

#[test]
fn a_closed_stdout_ends_quietly() {
    let (reader, writer) = std::io::pipe().unwrap();
    drop(reader);
    let o = dzctl()
        .arg("check")
        .arg(root().join("scenarios/paper-case2.toml"))
        .stdout(writer)
        .stderr(Stdio::piped())
        .output()
        .unwrap();
    let e = stderr(&o);
    assert!(!e.contains("panicked"), "{e}");
    assert_eq!(o.status.code(), Some(0), "{e}");
}

#[test]
fn a_name_that_is_a_path_is_refused_without_out() {
    let d = tmp("name");
    let cwd = d.join("a/b");
    std::fs::create_dir_all(&cwd).unwrap();
    let abs = d.join("abs-target");
    for name in ["../../x", abs.to_str().unwrap(), "", "a\u{7}b"] {
        let f = cwd.join("s.toml");
        std::fs::write(&f, case2(3.0, name)).unwrap();
        let o = dzctl()
            .current_dir(&cwd)
            .args(["run", "s.toml"])
            .output()
            .unwrap();
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "name {name:?}: {e}");
        assert!(
            e.starts_with("dzctl: error: s.toml: name: "),
            "name {name:?}: {e}"
        );
        assert!(e.contains(&name.escape_debug().to_string()), "{e}");
        assert!(!d.join("x").exists() && !abs.exists() && !cwd.join("out").exists());
    }
}

#[test]
fn a_run_failure_names_the_file_first() {
    // k_c1 = 1e25 is valid input (within the parameter range) that the integrator cannot
    // follow: exit 1.
    let d = tmp("exit1");
    let f = d.join("s.toml");
    let text = case2(3.0, "named-in-file");
    assert!(text.contains("k_c1 = 0.00005"));
    std::fs::write(&f, text.replace("k_c1 = 0.00005", "k_c1 = 1e25")).unwrap();
    let out = d.join("out");
    let o = dzctl()
        .arg("run")
        .arg(&f)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{e}");
    assert!(
        e.starts_with(&format!("dzctl: error: {}: ", f.display())),
        "{e}"
    );
    assert!(!out.exists(), "a failed run left {}", out.display());
}

#[test]
fn a_folder_being_written_is_locked_against_a_second_run() {
    let d = tmp("lock");
    let out = d.join("out");
    let f = d.join("s.toml");
    std::fs::write(&f, case2(3.0, "lock")).unwrap();
    let held = dzctl_sim::outdir::OutputDir::begin(&out).unwrap();
    let o = dzctl()
        .arg("run")
        .arg(&f)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{e}");
    assert!(e.contains("another dzctl is writing"), "{e}");
    assert!(
        e.contains(&format!("process {}", std::process::id())),
        "{e}"
    );
    assert!(!out.exists(), "the second run wrote into the locked folder");
    drop(held);
    let o = dzctl()
        .arg("run")
        .arg(&f)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let m = dzctl_sim::outdir::OutputManifest::verify(&out).unwrap();
    assert_eq!(m.command, "run");
    assert_eq!(
        m.inputs[0].sha256,
        dzctl_sim::outdir::sha256_hex(&std::fs::read(&f).unwrap())
    );
}

#[test]
fn a_killed_rerun_leaves_the_finished_output_alone() {
    let d = tmp("kill");
    let out = d.join("out");
    let short = d.join("short.toml");
    std::fs::write(&short, case2(3.0, "short")).unwrap();
    let o = dzctl()
        .arg("run")
        .arg(&short)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let csv_before = std::fs::read(out.join("timeseries.csv")).unwrap();
    let claims_before = std::fs::read(out.join("claims.json")).unwrap();
    // A long run into the same folder, killed while it writes.
    let long = d.join("long.toml");
    std::fs::write(&long, case2(100_000.0, "long")).unwrap();
    let mut child = dzctl()
        .arg("run")
        .arg(&long)
        .arg("--out")
        .arg(&out)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let t0 = Instant::now();
    let partial = loop {
        let found = std::fs::read_dir(&d).unwrap().find_map(|e| {
            let e = e.unwrap();
            let n = e.file_name().to_string_lossy().into_owned();
            let csv = e.path().join("timeseries.csv");
            (n.starts_with(".out.partial-") && csv.exists() && csv.metadata().unwrap().len() > 0)
                .then(|| e.path())
        });
        if let Some(p) = found {
            break Some(p);
        }
        // The old binary writes into out/ directly: wait for the CSV there to change.
        if std::fs::read(out.join("timeseries.csv")).ok().as_deref() != Some(&csv_before[..]) {
            break None;
        }
        assert!(
            t0.elapsed() < Duration::from_secs(120),
            "no output appeared"
        );
        assert!(child.try_wait().unwrap().is_none(), "the long run ended");
        std::thread::sleep(Duration::from_millis(10));
    };
    child.kill().unwrap();
    let _ = child.wait();
    assert_eq!(
        std::fs::read(out.join("timeseries.csv")).unwrap(),
        csv_before,
        "the finished CSV was overwritten by a run that did not finish"
    );
    assert_eq!(
        std::fs::read(out.join("claims.json")).unwrap(),
        claims_before
    );
    dzctl_sim::outdir::OutputManifest::verify(&out).unwrap();
    let partial = partial.expect("a partial folder");
    assert!(!partial.join("manifest.json").exists());
    // The next run reports the dead writer and replaces the output.
    let o = dzctl()
        .arg("run")
        .arg(&short)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    let e = stderr(&o);
    assert!(o.status.success(), "{e}");
    assert!(e.contains("did not finish writing it"), "{e}");
    assert!(
        e.contains(&partial.file_name().unwrap().to_string_lossy().to_string()),
        "{e}"
    );
}

fn tiny_sweep(dir: &Path) -> PathBuf {
    let base = root().join("scenarios/paper-case2.toml");
    let f = dir.join("tiny.toml");
    std::fs::write(
        &f,
        format!(
            "name = \"tiny\"\nbase = {:?}\nruns = 4\nseed = 3\noutput_dt = 0.05\n\
             [set]\nsimulation.horizon = 3.0\n\
             [[vary]]\nfield = \"plant.a_cbi\"\ndist = \"uniform\"\nlow = 0.0\nhigh = 0.1\n",
            base.display().to_string()
        ),
    )
    .unwrap();
    f
}

/// Replaces `from` by `to` in `dir/sweep.json` and updates its size in `manifest.json`, so that
/// only the manifest's numbers are wrong.
fn forge(dir: &Path, from: &str, to: &str) {
    let p = dir.join("sweep.json");
    let text = std::fs::read_to_string(&p).unwrap();
    assert!(text.contains(from), "{text}");
    let new = text.replacen(from, to, 1);
    std::fs::write(&p, &new).unwrap();
    let mp = dir.join("manifest.json");
    if let Ok(m) = std::fs::read_to_string(&mp) {
        let mut v: serde_json::Value = serde_json::from_str(&m).unwrap();
        for f in v["files"].as_array_mut().unwrap() {
            if f["path"] == "sweep.json" {
                f["bytes"] = serde_json::json!(new.len());
            }
        }
        std::fs::write(&mp, serde_json::to_string_pretty(&v).unwrap()).unwrap();
    }
}

#[test]
fn shard_manifests_with_absurd_numbers_are_refused_before_allocating() {
    let d = tmp("merge");
    let f = tiny_sweep(&d);
    let mut shards = Vec::new();
    for k in 1..=2 {
        let s = d.join(format!("s{k}"));
        let o = dzctl()
            .arg("sweep")
            .arg(&f)
            .args([
                "--shard",
                &format!("{k}/2"),
                "--no-plots",
                "-j",
                "1",
                "--out",
            ])
            .arg(&s)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", stderr(&o));
        shards.push(s);
    }
    // (from, to, field, forge both shards: they must agree, or the merge sees the difference)
    let cases = [
        ("\"runs\": 4", "\"runs\": 1000000000000", "runs", true),
        ("\"n\": 2", "\"n\": 1000000000000", "shard.n", true),
        ("\"k\": 1", "\"k\": 7", "shard.k", false),
    ];
    for (from, to, field, both) in cases {
        let mut bad = Vec::new();
        for (j, src) in shards.iter().enumerate() {
            let b = d.join(format!("bad-{field}-{j}"));
            let _ = std::fs::remove_dir_all(&b);
            std::fs::create_dir_all(&b).unwrap();
            for e in std::fs::read_dir(src).unwrap() {
                let e = e.unwrap();
                if e.path().is_file() {
                    std::fs::copy(e.path(), b.join(e.file_name())).unwrap();
                }
            }
            if j == 0 || both {
                let from = if j == 1 {
                    from.replace("\"k\": 1", "\"k\": 2")
                } else {
                    from.to_string()
                };
                forge(&b, &from, to);
            }
            bad.push(b);
        }
        let bad0 = &bad[0];
        let child = dzctl()
            .arg("sweep-merge")
            .arg(&bad[0])
            .arg(&bad[1])
            .arg("--out")
            .arg(d.join("merged"))
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        let o = wait_bounded(child, Duration::from_secs(60), field);
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{field}: {e}");
        assert!(e.lines().count() == 1, "{field}: {e}");
        assert!(
            e.contains(&bad0.display().to_string()) && e.contains(&format!("sweep.json: {field}")),
            "{field}: {e}"
        );
        assert!(!d.join("merged").exists());
    }
}

#[test]
fn two_runs_into_one_folder_at_once_one_wins_whole() {
    let d = tmp("race");
    let out = d.join("out");
    let files: Vec<PathBuf> = ["a", "b"]
        .iter()
        .map(|n| {
            let f = d.join(format!("{n}.toml"));
            std::fs::write(&f, case2(600.0, n)).unwrap();
            f
        })
        .collect();
    let children: Vec<_> = files
        .iter()
        .map(|f| {
            dzctl()
                .arg("run")
                .arg(f)
                .arg("--out")
                .arg(&out)
                .stdout(Stdio::piped())
                .stderr(Stdio::piped())
                .spawn()
                .unwrap()
        })
        .collect();
    let outs: Vec<Output> = children
        .into_iter()
        .map(|c| wait_bounded(c, Duration::from_secs(300), "race"))
        .collect();
    let won: Vec<usize> = (0..2).filter(|&i| outs[i].status.success()).collect();
    assert_eq!(
        won.len(),
        1,
        "exactly one run must win: {} / {}",
        stderr(&outs[0]),
        stderr(&outs[1])
    );
    let lost = 1 - won[0];
    assert_eq!(outs[lost].status.code(), Some(1));
    assert!(
        stderr(&outs[lost]).contains("another dzctl is writing"),
        "{}",
        stderr(&outs[lost])
    );
    // the folder is the winner's, whole: its manifest hashes the winner's file, its claims name
    // the winner's scenario
    let m = dzctl_sim::outdir::OutputManifest::verify(&out).unwrap();
    assert_eq!(
        m.inputs[0].sha256,
        dzctl_sim::outdir::sha256_hex(&std::fs::read(&files[won[0]]).unwrap())
    );
    let claims: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("claims.json")).unwrap()).unwrap();
    assert_eq!(claims["scenario"], ["a", "b"][won[0]]);
}
