//! A seeded, bounded mutation campaign against the command line: the shipped scenario and sweep
//! files are mutated (wrong types, out-of-range, NaN/inf and huge numbers, unknown, missing and
//! duplicated keys, names that are paths, truncation), each mutant is given to `dzctl check`,
//! `dzctl run` or `dzctl sweep`, and the outcome is classified.
//!
//! Hard guarantees (the test fails otherwise): no panic (exit 101), no death by a signal, no
//! exit code other than 0, 1, 2, every error message one line starting with `dzctl: error: `,
//! and no output folder that looks complete (`manifest.json`) after a failure or a kill.
//! Reported, not asserted (see docs/RELIABILITY.md): exit-2 messages that do not start with the
//! file, and runs that hit the time limit.
//!
//! Size: `DZCTL_MUTATIONS` mutants (default 24, the CI size), seed `DZCTL_MUTATION_SEED`
//! (default 1), per-process time limit `DZCTL_MUTATION_LIMIT_S` (default 20 s; a process over
//! it is killed and classed `timeout`). `DZCTL_MUTATION_REPORT=path` writes the table as
//! Markdown. A large run:
//! `DZCTL_MUTATIONS=2000 cargo test --release -p dzctl --test mutation -- --nocapture`.

// Test code: its helpers fail by panicking, and it may print what it measured.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
#![allow(clippy::print_stdout, clippy::print_stderr)]

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn bin() -> PathBuf {
    std::env::var_os("DZCTL_BIN")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_BIN_EXE_dzctl")))
}

fn env_num(name: &str, default: u64) -> u64 {
    std::env::var(name)
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

/// xorshift64* (Vigna 2016): small, seeded, reproducible.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
}

const VALUES: [&str; 22] = [
    "\"text\"",
    "true",
    "[]",
    "[1.0, \"a\"]",
    "{}",
    "{ kind = \"zero\" }",
    "-1",
    "0",
    "0.0",
    "-0.0",
    "1e308",
    "-1e308",
    "1e-320",
    "nan",
    "inf",
    "-inf",
    "9223372036854775807",
    "-9223372036854775808",
    "1000000000000",
    "100000000",
    "3",
    "\"../../escape\"",
];

/// Lines of the form `key = value` (not table headers, not comments).
fn assignments(text: &str) -> Vec<usize> {
    text.lines()
        .enumerate()
        .filter(|(_, l)| {
            let t = l.trim_start();
            !t.starts_with('#') && !t.starts_with('[') && t.contains('=')
        })
        .map(|(i, _)| i)
        .collect()
}

/// One mutant of `text` and what was done.
fn mutate(text: &str, rng: &mut Rng) -> (String, String) {
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    let assign = assignments(text);
    let pick = assign[rng.below(assign.len())];
    let key = lines[pick]
        .split('=')
        .next()
        .unwrap_or("")
        .trim()
        .to_string();
    match rng.below(10) {
        0..=4 => {
            let v = VALUES[rng.below(VALUES.len())];
            lines[pick] = format!("{key} = {v}");
            (lines.join("\n") + "\n", format!("{key} = {v}"))
        }
        5 => {
            lines.remove(pick);
            (lines.join("\n") + "\n", format!("remove {key}"))
        }
        6 => {
            let l = lines[pick].clone();
            lines.insert(pick, l);
            (lines.join("\n") + "\n", format!("duplicate {key}"))
        }
        7 => {
            // inside an inline table (a signal, `{ kind = "zero" }`) when the line has one
            if let Some(close) = lines[pick].rfind('}') {
                lines[pick].insert_str(close, ", unknown_key_xyz = 1.0 ");
                (lines.join("\n") + "\n", format!("unknown key inside {key}"))
            } else {
                lines.insert(pick, "unknown_key_xyz = 1.0".into());
                (lines.join("\n") + "\n", format!("unknown key before {key}"))
            }
        }
        8 => {
            let mut cut = rng.below(text.len().max(1));
            while !text.is_char_boundary(cut) {
                cut -= 1;
            }
            (text[..cut].to_string(), format!("truncate at byte {cut}"))
        }
        _ => {
            // a number scaled by a huge or tiny factor
            let f = ["1e300", "1e-300", "-1e6"][rng.below(3)];
            let v = lines[pick]
                .split('=')
                .nth(1)
                .unwrap_or("")
                .trim()
                .to_string();
            let v = v.split('#').next().unwrap_or("").trim().to_string();
            if v.parse::<f64>().is_ok() {
                let x: f64 = v.parse().unwrap_or(1.0) * f.parse::<f64>().unwrap_or(1.0);
                lines[pick] = format!("{key} = {x:e}");
            }
            (lines.join("\n") + "\n", format!("{key} scaled by {f}"))
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
enum Class {
    Ok,
    InputError,
    InputErrorWithoutFile,
    RunError,
    Timeout,
    // anomalies below
    Panic,
    Signal,
    OtherExit,
    MultiLineError,
    CompleteLookingOnFailure,
    OkWithoutCompleteOutput,
    WroteOutsideOut,
}

impl Class {
    fn anomaly(self) -> bool {
        self >= Class::Panic
    }
}

struct Outcome {
    class: Class,
    detail: String,
}

fn run_bounded(cmd: &mut Command, limit: Duration) -> (Option<std::process::Output>, bool) {
    let mut child = cmd
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn dzctl");
    let t0 = Instant::now();
    loop {
        if child.try_wait().ok().flatten().is_some() {
            return (child.wait_with_output().ok(), false);
        }
        if t0.elapsed() > limit {
            let _ = child.kill();
            return (child.wait_with_output().ok(), true);
        }
        std::thread::sleep(Duration::from_millis(10));
    }
}

fn complete_looking(out: &Path) -> bool {
    out.join("manifest.json").exists()
}

fn classify(file: &Path, out: Option<&Path>, cmd: &mut Command, limit: Duration) -> Outcome {
    let (o, killed) = run_bounded(cmd, limit);
    let Some(o) = o else {
        return Outcome {
            class: Class::Signal,
            detail: "no status".into(),
        };
    };
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    // warnings (stale locks) are allowed lines; errors are what we judge
    let err_lines: Vec<&str> = err
        .lines()
        .filter(|l| !l.starts_with("dzctl: warning: "))
        .collect();
    let first = err_lines.first().copied().unwrap_or("").to_string();
    let looks = out.is_some_and(complete_looking);
    if killed {
        return Outcome {
            class: if looks {
                // a kill before the rename must leave no manifest
                Class::CompleteLookingOnFailure
            } else {
                Class::Timeout
            },
            detail: "killed at the time limit".into(),
        };
    }
    let class = match o.status.code() {
        None => Class::Signal,
        Some(101) => Class::Panic,
        Some(0) => match out {
            Some(d) if dzctl_sim::outdir::OutputManifest::verify(d).is_err() => {
                Class::OkWithoutCompleteOutput
            }
            _ => Class::Ok,
        },
        Some(c @ (1 | 2)) => {
            if err_lines.len() != 1 || !first.starts_with("dzctl: error: ") {
                Class::MultiLineError
            } else if looks {
                Class::CompleteLookingOnFailure
            } else if c == 1 {
                Class::RunError
            } else if first.starts_with(&format!("dzctl: error: {}", file.display())) {
                Class::InputError
            } else {
                Class::InputErrorWithoutFile
            }
        }
        Some(_) => Class::OtherExit,
    };
    Outcome {
        class,
        detail: first,
    }
}

#[test]
fn mutated_inputs_never_panic_or_leave_complete_looking_output() {
    let n = env_num("DZCTL_MUTATIONS", 24);
    let seed = env_num("DZCTL_MUTATION_SEED", 1);
    let limit = Duration::from_secs(env_num("DZCTL_MUTATION_LIMIT_S", 20));
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let work = std::env::temp_dir().join(format!("dzctl-mutation-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&work);
    std::fs::create_dir_all(work.join("scenarios")).unwrap();
    std::fs::create_dir_all(work.join("sweeps")).unwrap();
    // The inputs: every shipped scenario; the shipped sweeps with few runs (same structure).
    let mut inputs: Vec<(String, String)> = Vec::new();
    for e in std::fs::read_dir(root.join("scenarios")).unwrap() {
        let p = e.unwrap().path();
        let text = std::fs::read_to_string(&p).unwrap();
        let name = p.file_name().unwrap().to_string_lossy().into_owned();
        std::fs::write(work.join("scenarios").join(&name), &text).unwrap();
        inputs.push((format!("scenarios/{name}"), text));
    }
    for e in std::fs::read_dir(root.join("sweeps")).unwrap() {
        let p = e.unwrap().path();
        let text = std::fs::read_to_string(&p)
            .unwrap()
            .replace("runs = 10000", "runs = 4")
            .replace("runs = 60", "runs = 12");
        let name = p.file_name().unwrap().to_string_lossy().into_owned();
        inputs.push((format!("sweeps/{name}"), text));
    }
    inputs.sort();
    let mut rng = Rng(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1);
    let mut counts: BTreeMap<(String, Class), usize> = BTreeMap::new();
    let mut anomalies = Vec::new();
    let mut examples: BTreeMap<Class, String> = BTreeMap::new();
    // reported for the scenario validation: a NaN or infinity that was accepted
    let mut accepted_nonfinite = Vec::new();
    // and an unknown key that was accepted (silently ignored)
    let mut accepted_unknown = Vec::new();
    for i in 0..n {
        let (src, text) = &inputs[rng.below(inputs.len())];
        let (mutant, what) = mutate(text, &mut rng);
        let is_sweep = src.starts_with("sweeps/");
        let dir = if is_sweep { "sweeps" } else { "scenarios" };
        let file = work.join(dir).join(format!("mutant-{i}.toml"));
        std::fs::write(&file, &mutant).unwrap();
        let out = work.join("out").join(format!("m{i}"));
        // scenarios: check, and one in three also run; sweeps: run
        let mode = if is_sweep {
            "sweep"
        } else if rng.below(3) == 0 {
            "run"
        } else {
            "check"
        };
        // half of the runs without --out, from a fresh folder: the name decides the folder
        let no_out = mode == "run" && rng.below(2) == 0;
        let cage = work.join(format!("cage-{i}"));
        let cwd = cage.join("cwd");
        std::fs::create_dir_all(&cwd).unwrap();
        let mut cmd = Command::new(bin());
        cmd.current_dir(if no_out { &cwd } else { &work })
            .arg(mode)
            .arg(&file);
        if mode != "check" && !no_out {
            cmd.arg("--out").arg(&out);
        }
        if mode == "sweep" {
            cmd.args(["--no-plots", "-j", "1"]);
        }
        let checked_out = (mode != "check" && !no_out).then_some(out.as_path());
        let mut o = classify(&file, checked_out, &mut cmd, limit);
        let names = |d: &Path| -> Vec<String> {
            std::fs::read_dir(d)
                .map(|r| {
                    r.filter_map(Result::ok)
                        .map(|e| e.file_name().to_string_lossy().into_owned())
                        .collect()
                })
                .unwrap_or_default()
        };
        let outside = names(&cage) != ["cwd"] || names(&cwd).iter().any(|n| n != "out");
        if outside && !o.class.anomaly() {
            o = Outcome {
                class: Class::WroteOutsideOut,
                detail: format!("{:?} / {:?}", names(&cage), names(&cwd)),
            };
        }
        let _ = std::fs::remove_dir_all(&cage);
        let mode = if no_out { "run (no --out)" } else { mode };
        *counts.entry((mode.to_string(), o.class)).or_default() += 1;
        examples
            .entry(o.class)
            .or_insert_with(|| format!("{src}: {what} → {}", o.detail));
        if o.class == Class::Ok && what.starts_with("unknown key") {
            accepted_unknown.push(format!("{src} [{mode}] {what}"));
        }
        if o.class == Class::Ok && (what.contains("nan") || what.contains("inf")) {
            accepted_nonfinite.push(format!("{src} [{mode}] {what}"));
        }
        if o.class.anomaly() {
            anomalies.push(format!(
                "{src} [{mode}] {what}: {:?}: {}",
                o.class, o.detail
            ));
        }
        let _ = std::fs::remove_dir_all(work.join("out"));
    }
    let mut table = format!(
        "mutation campaign: seed {seed}, {n} mutants, limit {} s\n\n| command | outcome | count |\n|---|---|---:|\n",
        limit.as_secs()
    );
    for ((mode, class), c) in &counts {
        table.push_str(&format!("| {mode} | {class:?} | {c} |\n"));
    }
    table.push_str("\nfirst example of each outcome:\n\n");
    for (class, ex) in &examples {
        table.push_str(&format!("- {class:?}: {}\n", ex.replace('|', "\\|")));
    }
    accepted_nonfinite.sort();
    accepted_nonfinite.dedup();
    table.push_str(&format!(
        "\nmutants with NaN or an infinity that exited 0 ({}):\n\n",
        accepted_nonfinite.len()
    ));
    for a in &accepted_nonfinite {
        table.push_str(&format!("- {a}\n"));
    }
    accepted_unknown.sort();
    accepted_unknown.dedup();
    table.push_str(&format!(
        "\nmutants with an unknown key that exited 0 ({}):\n\n",
        accepted_unknown.len()
    ));
    for a in &accepted_unknown {
        table.push_str(&format!("- {a}\n"));
    }
    println!("{table}");
    if let Ok(p) = std::env::var("DZCTL_MUTATION_REPORT") {
        std::fs::write(p, &table).unwrap();
    }
    let _ = std::fs::remove_dir_all(&work);
    assert!(
        anomalies.is_empty(),
        "{} anomalies:\n{}",
        anomalies.len(),
        anomalies.join("\n")
    );
}
