//! Sweeps: determinism across thread counts, shard merging, file validation, distributions.

// Test code: its helpers fail by panicking, and it may print what it measured.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
#![allow(clippy::print_stdout, clippy::print_stderr)]

use std::path::{Path, PathBuf};

use dzctl_sim::sweep::{
    execute, manifest_json_string, merge, merge_outputs, parse_output, read_output,
    runs_csv_string, write_outputs, write_runs_csv, ExecOptions, Manifest, Outcome, OutputWriter,
    RunRecord, Shard, Sweep, METRICS,
};

fn scenario(name: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenarios")
        .join(name)
        .display()
        .to_string()
        .replace('\\', "/")
}

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("dzctl-sweep-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Paper case 2 shortened to 3 min (1 min of closed loop) with coarse rows: cheap in debug.
fn quick_header(runs: usize, seed: u64) -> String {
    format!(
        "name = \"quick\"\nbase = \"{}\"\nruns = {runs}\nseed = {seed}\noutput_dt = 0.05\n\
         [set]\nsimulation.horizon = 3.0\nclaims.settle_time = 0.5\n\
         plant.c_im = 3.0\nplant.v_m = 2.0\n",
        scenario("paper-case2.toml")
    )
}

fn load_text(dir: &Path, file: &str, text: &str) -> Result<Sweep, String> {
    let p = dir.join(file);
    std::fs::write(&p, text).unwrap();
    Sweep::load(&p).map_err(|e| e.to_string())
}

fn sweep(dir: &Path, file: &str, text: &str) -> Sweep {
    load_text(dir, file, text).unwrap_or_else(|e| panic!("{e}"))
}

fn run_on(sw: &Sweep, threads: usize, shard: Option<Shard>) -> Vec<RunRecord> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    let opts = ExecOptions {
        shard,
        ..ExecOptions::default()
    };
    pool.install(|| execute(sw, &opts, &|| {}).unwrap())
}

fn csv_text(sw: &Sweep, recs: &[RunRecord], dir: &Path, name: &str) -> String {
    let p = dir.join(name);
    write_runs_csv(&p, &Manifest::new(sw, None), recs).unwrap();
    std::fs::read_to_string(p).unwrap()
}

#[test]
fn same_seed_gives_the_same_rows_with_one_or_two_threads() {
    let dir = temp_dir("determinism");
    let continuous = format!(
        "{}[[vary]]\nfield = \"plant.a_cbi\"\ndist = \"uniform\"\nlow = 0.0\nhigh = 0.16\n\
         [[vary]]\nfield = \"plant.c_bi_mean\"\ndist = \"normal\"\nmean = 3.0\nstd = 0.15\n",
        quick_header(8, 7)
    );
    // sampled-data with measurement noise: the per-run sensor seed matters
    let noisy = format!(
        "{}simulation.sample_time = 0.01\n[[vary]]\nfield = \"sensor.noise_std\"\n\
         dist = \"uniform\"\nlow = 1e-5\nhigh = 1e-4\n",
        quick_header(8, 7)
    );
    for (name, text) in [("continuous", continuous), ("noisy", noisy)] {
        let sw = sweep(&dir, &format!("{name}.toml"), &text);
        let one = run_on(&sw, 1, None);
        let two = run_on(&sw, 2, None);
        assert_eq!(one.len(), 8);
        assert!(one.iter().all(|r| matches!(r.outcome, Outcome::Ok { .. })));
        let a = csv_text(&sw, &one, &dir, &format!("{name}-1.csv"));
        let b = csv_text(&sw, &two, &dir, &format!("{name}-2.csv"));
        assert_eq!(a, b, "{name}: runs.csv differs between 1 and 2 threads");
        // the rows really depend on the draws: runs differ from each other
        assert_ne!(one[0].outcome, one[1].outcome, "{name}");
        // and on the seed
        let other = sweep(
            &dir,
            &format!("{name}-seed8.toml"),
            &text.replace("seed = 7", "seed = 8"),
        );
        assert_ne!(sw.draw(0), other.draw(0), "{name}");
        assert_ne!(sw.fingerprint, other.fingerprint);
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn merged_shards_give_exactly_the_unsharded_summary() {
    let dir = temp_dir("merge");
    // tau_v < 0 is an invalid plant: about 6% of the draws fail and must be recorded
    let text = format!(
        "{}[[vary]]\nfield = \"plant.tau_v\"\ndist = \"uniform\"\nlow = -0.01\nhigh = 0.15\n\
         [[vary]]\nfield = \"plant.a_cbi\"\ndist = \"uniform\"\nlow = 0.0\nhigh = 0.16\n\
         [[vary]]\nfield = \"plant.c_b0\"\ndist = \"list\"\nvalues = [0.0, 0.0004]\n",
        quick_header(40, 11)
    );
    let sw = sweep(&dir, "merge.toml", &text);
    let all = run_on(&sw, 2, None);
    let failed: Vec<&RunRecord> = all
        .iter()
        .filter(|r| matches!(r.outcome, Outcome::Failed(_)))
        .collect();
    assert!(!failed.is_empty(), "expected some invalid draws");
    for r in &failed {
        let Outcome::Failed(m) = &r.outcome else {
            unreachable!()
        };
        assert!(m.contains("plant.tau_v"), "{m}");
        assert!(r.values[0] <= 0.0);
    }
    let whole = dir.join("whole");
    write_outputs(&whole, &Manifest::new(&sw, None), &all, false).unwrap();

    let n = 3;
    let mut shard_dirs = Vec::new();
    for k in 1..=n {
        let s = Shard { k, n };
        let recs = run_on(&sw, 1, Some(s));
        assert!(recs.iter().all(|r| r.index % n == k - 1));
        let d = dir.join(format!("shard-{k}"));
        write_outputs(&d, &Manifest::new(&sw, Some(s)), &recs, false).unwrap();
        shard_dirs.push(d);
    }
    // any order of the folders
    shard_dirs.reverse();
    let (m, recs) = merge(&shard_dirs).unwrap();
    let merged = dir.join("merged");
    write_outputs(&merged, &m, &recs, false).unwrap();
    for f in ["summary.json", "summary.md", "runs.csv", "sweep.json"] {
        let a = std::fs::read_to_string(whole.join(f)).unwrap();
        let b = std::fs::read_to_string(merged.join(f)).unwrap();
        assert_eq!(a, b, "{f} of the merge differs from the unsharded run");
    }
    // reading back gives the records that were written, bit for bit
    let (_, back) = read_output(&whole).unwrap();
    assert_eq!(back, all);

    // a missing shard is named
    let e = merge(&shard_dirs[..2]).unwrap_err().to_string();
    assert!(e.contains("missing shard 1/3"), "{e}");
    // a shard given twice
    let twice = vec![
        shard_dirs[0].clone(),
        shard_dirs[1].clone(),
        shard_dirs[1].clone(),
    ];
    let e = merge(&twice).unwrap_err().to_string();
    assert!(e.contains("given twice"), "{e}");
    // a shard of another sweep (another seed)
    let other = sweep(&dir, "other.toml", &text.replace("seed = 11", "seed = 12"));
    let s = Shard { k: 1, n };
    let od = dir.join("other-shard-1");
    write_outputs(
        &od,
        &Manifest::new(&other, Some(s)),
        &run_on(&other, 1, Some(s)),
        false,
    )
    .unwrap();
    let e = merge(&[od, shard_dirs[0].clone(), shard_dirs[1].clone()])
        .unwrap_err()
        .to_string();
    assert!(e.contains("not a shard of the same sweep"), "{e}");
    // a truncated shard
    let csv = shard_dirs[0].join("runs.csv");
    let text_csv = std::fs::read_to_string(&csv).unwrap();
    let cut: Vec<&str> = text_csv.lines().collect();
    let short = cut[..cut.len() - 1].join("\n") + "\n";
    std::fs::write(&csv, &short).unwrap();
    // manifest.json records the size: the truncation is seen before the rows are read
    let e = merge(&shard_dirs).unwrap_err().to_string();
    assert!(e.contains("runs.csv has") && e.contains("truncated"), "{e}");
    // with the size forged too, the missing row is named
    let mp = shard_dirs[0].join("manifest.json");
    let mut mj: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&mp).unwrap()).unwrap();
    for f in mj["files"].as_array_mut().unwrap() {
        if f["path"] == "runs.csv" {
            f["bytes"] = serde_json::json!(short.len());
        }
    }
    std::fs::write(&mp, mj.to_string()).unwrap();
    let e = merge(&shard_dirs).unwrap_err().to_string();
    assert!(e.contains("missing runs"), "{e}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// Shards held in memory (as the Python bindings and Dask pass them) go through text and back
/// bit for bit, merge to the unsharded records, and meet the checks of the folder merge.
#[test]
fn shards_in_memory_merge_like_folders() {
    let dir = temp_dir("merge-mem");
    let text = format!(
        "{}[[vary]]\nfield = \"plant.tau_v\"\ndist = \"uniform\"\nlow = -0.01\nhigh = 0.15\n",
        quick_header(12, 5)
    );
    let sw = sweep(&dir, "mem.toml", &text);
    let all = run_on(&sw, 1, None);
    let whole = dir.join("whole");
    write_outputs(&whole, &Manifest::new(&sw, None), &all, false).unwrap();
    let n = 3;
    let mut parts = Vec::new();
    for k in 1..=n {
        let s = Shard { k, n };
        let m = Manifest::new(&sw, Some(s));
        let recs = run_on(&sw, 1, Some(s));
        let (m2, back) = parse_output(
            &format!("task-{k}"),
            &manifest_json_string(&m),
            &runs_csv_string(&m, &recs),
        )
        .unwrap();
        assert_eq!((&m2, &back), (&m, &recs));
        parts.push((format!("task-{k}"), (m2, back)));
    }
    // the texts are the files a folder holds
    let m = Manifest::new(&sw, None);
    assert_eq!(
        runs_csv_string(&m, &all),
        std::fs::read_to_string(whole.join("runs.csv")).unwrap()
    );
    assert_eq!(
        manifest_json_string(&m),
        std::fs::read_to_string(whole.join("sweep.json")).unwrap()
    );
    parts.reverse();
    let (mm, recs) = merge_outputs(parts.clone()).unwrap();
    assert_eq!(recs, all);
    assert_eq!(mm.shard, None);
    // a missing shard, a shard twice, a shard with a run dropped: named by label
    let e = merge_outputs(parts[..2].to_vec()).unwrap_err().to_string();
    assert!(e.contains("missing shard"), "{e}");
    let mut twice = parts.clone();
    twice.push(parts[0].clone());
    let e = merge_outputs(twice).unwrap_err().to_string();
    assert!(e.contains("given twice"), "{e}");
    let mut short = parts.clone();
    short[1].1 .1.pop();
    let e = merge_outputs(short).unwrap_err().to_string();
    assert!(e.contains(&parts[1].0) && e.contains("rows"), "{e}");
    // malformed texts
    let e = parse_output("t", "{", "").unwrap_err().to_string();
    assert!(e.contains("t") && e.contains("malformed"), "{e}");
    let good = runs_csv_string(&m, &all);
    let bad = good.replacen(",", ",x", 1);
    let e = parse_output("t", &manifest_json_string(&m), &bad)
        .unwrap_err()
        .to_string();
    assert!(e.contains("t/runs.csv"), "{e}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn invalid_sweep_files_name_the_field_and_the_value() {
    let dir = temp_dir("invalid");
    let head = quick_header(10, 1);
    let vary = |body: &str| format!("{head}[[vary]]\n{body}\n");
    let cases: Vec<(&str, String, &[&str])> = vec![
        (
            "unknown distribution",
            vary("field = \"plant.a_cbi\"\ndist = \"gamma\"\nlow = 0.0\nhigh = 1.0"),
            &["vary #1 (plant.a_cbi)", "unknown distribution `gamma`"],
        ),
        (
            "low above high",
            vary("field = \"plant.a_cbi\"\ndist = \"uniform\"\nlow = 0.2\nhigh = 0.1"),
            &["vary #1 (plant.a_cbi)", "low = 0.2 is above high = 0.1"],
        ),
        (
            "negative std",
            vary("field = \"plant.v0\"\ndist = \"normal\"\nmean = 2.0\nstd = -0.1"),
            &["vary #1 (plant.v0)", "std = -0.1 must be >= 0"],
        ),
        (
            "runs = 0",
            head.replace("runs = 10", "runs = 0"),
            &["runs:", "runs = 0", "at least 1 run"],
        ),
        (
            "empty list",
            vary("field = \"plant.v0\"\ndist = \"list\"\nvalues = []"),
            &["vary #1 (plant.v0)", "values = [] is empty"],
        ),
        (
            "unknown field",
            vary("field = \"plant.a_cb\"\ndist = \"uniform\"\nlow = 0.0\nhigh = 0.1"),
            &["vary #1 (plant.a_cb)", "unknown field `plant.a_cb`"],
        ),
        (
            "unknown table",
            vary("field = \"plants.a_cbi\"\ndist = \"uniform\"\nlow = 0.0\nhigh = 0.1"),
            &["unknown field `plants.a_cbi`", "no table `plants`"],
        ),
        (
            "field the scenario ignores",
            vary("field = \"plant.delta_1a.value\"\ndist = \"uniform\"\nlow = 0.0\nhigh = 0.1"),
            &[
                "unknown field `plant.delta_1a.value`",
                "takes no other fields",
            ],
        ),
        (
            "negative runs",
            head.replace("runs = 10", "runs = -3"),
            &["runs = -3", "at least 1 run"],
        ),
        (
            "not a number",
            vary("field = \"plant.kind\"\ndist = \"uniform\"\nlow = 0.0\nhigh = 0.1"),
            &["vary #1 (plant.kind)", "is a string", "not a number"],
        ),
        (
            "index out of range",
            vary("field = \"observer.theta_hat0[2]\"\ndist = \"uniform\"\nlow = 0.0\nhigh = 0.1"),
            &["index 2 is out of range"],
        ),
        (
            "missing parameter",
            vary("field = \"plant.v0\"\ndist = \"uniform\"\nlow = 1.0"),
            &["vary #1 (plant.v0)", "needs `high`"],
        ),
        (
            "parameter of another distribution",
            vary("field = \"plant.v0\"\ndist = \"uniform\"\nlow = 1.0\nhigh = 2.0\nmean = 1.5"),
            &["`mean` is not a parameter of distribution `uniform`"],
        ),
        (
            "log-uniform through zero",
            vary("field = \"plant.v0\"\ndist = \"log_uniform\"\nlow = 0.0\nhigh = 2.0"),
            &["low = 0 must be > 0"],
        ),
        (
            "truncation keeps nothing",
            vary("field = \"plant.v0\"\ndist = \"normal\"\nmean = 2.0\nstd = 0.01\nlow = 3.0"),
            &["vary #1 (plant.v0)", "truncation interval"],
        ),
        (
            "sensor seed",
            vary("field = \"sensor.seed\"\ndist = \"uniform\"\nlow = 0.0\nhigh = 9.0"),
            &["sensor.seed is derived"],
        ),
        (
            "duplicate field",
            format!(
                "{}[[vary]]\nfield = \"plant.v0\"\ndist = \"list\"\nvalues = [1.0]\n",
                vary("field = \"plant.v0\"\ndist = \"list\"\nvalues = [2.0]")
            ),
            &["vary #2 (plant.v0)", "already varied by vary #1"],
        ),
        (
            "zipped lists of different lengths",
            format!(
                "{}[[vary]]\nfield = \"plant.v0\"\ndist = \"list\"\nvalues = [1.9, 2.0, 2.1]\n",
                vary("field = \"plant.a_cbi\"\ndist = \"list\"\nvalues = [0.0, 0.1]")
            ),
            &["vary #2 (plant.v0)", "lists are zipped", "grid = true"],
        ),
        (
            "runs not a multiple of the grid",
            vary("field = \"plant.a_cbi\"\ndist = \"list\"\nvalues = [0.0, 0.1, 0.2]"),
            &["runs:", "runs = 10 is not a multiple of the 3 values"],
        ),
        (
            "unknown top-level key",
            head.replace("seed = 1", "seed = 1\nrns = 3"),
            &["line 5", "unknown field `rns`"],
        ),
        (
            "unknown override",
            format!("{head}plant.c_imm = 3.0\n"),
            &["set.plant.c_imm", "unknown field `plant.c_imm`"],
        ),
        (
            "override that makes the base invalid",
            format!("{head}sensor.noise_std = 0.001\n"),
            &["set.sensor.noise_std", "sample_time"],
        ),
        (
            "bad output_dt",
            head.replace("output_dt = 0.05", "output_dt = -1.0"),
            &["output_dt:", "output_dt = -1 must be a finite number > 0"],
        ),
        (
            "missing base",
            head.replace("paper-case2.toml", "no-such-case.toml"),
            &["base:", "no-such-case.toml", "cannot read"],
        ),
    ];
    for (what, text, needles) in cases {
        let e = match load_text(&dir, "bad.toml", &text) {
            Ok(_) => panic!("{what}: accepted"),
            Err(e) => e,
        };
        assert!(e.contains("bad.toml: "), "{what}: no file name in `{e}`");
        assert!(!e.contains('\n'), "{what}: not one line: `{e}`");
        for n in needles {
            assert!(e.contains(n), "{what}: `{n}` not in `{e}`");
        }
    }
    for (spec, needle) in [
        ("0/3", "K must lie between 1 and N = 3"),
        ("4/3", "K must lie between 1 and N = 3"),
        ("1/0", "N must be at least 1"),
        ("3", "expected K/N"),
        ("a/3", "K is not a whole number"),
        ("1/x", "N is not a whole number"),
    ] {
        let e = spec.parse::<Shard>().unwrap_err().to_string();
        assert!(e.starts_with("shard: "), "{e}");
        assert!(e.contains(spec) && e.contains(needle), "{spec}: {e}");
    }
    assert_eq!("2/3".parse::<Shard>().unwrap(), Shard { k: 2, n: 3 });
    // optional scenario fields absent from the base can be varied
    let ok = vary("field = \"controller.beta2\"\ndist = \"uniform\"\nlow = 0.2\nhigh = 0.8");
    assert!(load_text(&dir, "ok.toml", &ok).is_ok());
    let _ = std::fs::remove_dir_all(&dir);
}

fn mean_std(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let m = v.iter().sum::<f64>() / n;
    let s = (v.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / (n - 1.0)).sqrt();
    (m, s)
}

fn phi(x: f64) -> f64 {
    (-0.5 * x * x).exp() / (2.0 * std::f64::consts::PI).sqrt()
}

#[test]
fn distributions_respect_bounds_and_moments() {
    let dir = temp_dir("dists");
    let n = 20_000;
    let text = format!(
        "{}[[vary]]\nfield = \"plant.a_cbi\"\ndist = \"uniform\"\nlow = 0.02\nhigh = 0.12\n\
         [[vary]]\nfield = \"plant.c_bi_mean\"\ndist = \"normal\"\nmean = 3.0\nstd = 0.2\n\
         [[vary]]\nfield = \"plant.v0\"\ndist = \"normal\"\nmean = 2.0\nstd = 0.1\nlow = 1.9\nhigh = 2.15\n\
         [[vary]]\nfield = \"plant.tau_v\"\ndist = \"log_uniform\"\nlow = 0.01\nhigh = 1.0\n",
        quick_header(n, 42)
    );
    let sw = sweep(&dir, "dists.toml", &text);
    let draws: Vec<_> = (0..n).map(|i| sw.draw(i)).collect();
    let col = |j: usize| draws.iter().map(|d| d.values[j]).collect::<Vec<f64>>();
    // tolerance: 5 standard errors of the mean, 5% on the std
    let check = |name: &str, v: &[f64], mean: f64, std: f64| {
        let (m, s) = mean_std(v);
        let se = std / (v.len() as f64).sqrt();
        assert!(
            (m - mean).abs() < 5.0 * se,
            "{name}: mean {m}, expected {mean}"
        );
        assert!(
            (s / std - 1.0).abs() < 0.05,
            "{name}: std {s}, expected {std}"
        );
    };
    let u = col(0);
    assert!(u.iter().all(|&x| (0.02..=0.12).contains(&x)));
    check("uniform", &u, 0.07, 0.1 / 12f64.sqrt());
    check("normal", &col(1), 3.0, 0.2);
    let t = col(2);
    assert!(t.iter().all(|&x| (1.9..=2.15).contains(&x)));
    // truncated normal on [α, β] = [−1, 1.5] (in std units)
    let (a, b) = (-1.0, 1.5);
    let z = dzctl_sim::sweep::standard_normal_mass(a, b);
    let tm = (phi(a) - phi(b)) / z;
    let tv = 1.0 + (a * phi(a) - b * phi(b)) / z - tm * tm;
    check("truncated normal", &t, 2.0 + 0.1 * tm, 0.1 * tv.sqrt());
    let l = col(3);
    assert!(l.iter().all(|&x| (0.01..=1.0).contains(&x)));
    let ln: Vec<f64> = l.iter().map(|x| x.ln()).collect();
    let (la, lb) = (0.01f64.ln(), 1.0f64.ln());
    check(
        "log-uniform (log)",
        &ln,
        0.5 * (la + lb),
        (lb - la) / 12f64.sqrt(),
    );

    // run i's draws depend on (seed, field, i) only: not on N nor on the other entries
    let fewer = sweep(
        &dir,
        "fewer.toml",
        &text.replace(&format!("runs = {n}"), "runs = 50").replace(
            "[[vary]]\nfield = \"plant.c_bi_mean\"\ndist = \"normal\"\nmean = 3.0\nstd = 0.2\n",
            "",
        ),
    );
    assert_eq!(fewer.vary.len(), 3);
    for (i, d) in draws.iter().enumerate().take(50) {
        let f = fewer.draw(i);
        assert_eq!(f.seed, d.seed);
        assert_eq!(f.values, vec![d.values[0], d.values[2], d.values[3]]);
    }
    // per-run sensor seeds are distinct
    let mut seeds: Vec<u64> = draws.iter().map(|d| d.seed).collect();
    seeds.sort_unstable();
    seeds.dedup();
    assert_eq!(seeds.len(), n);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn lists_zip_or_form_a_grid() {
    let dir = temp_dir("grid");
    let lists = "[[vary]]\nfield = \"plant.a_cbi\"\ndist = \"list\"\nvalues = [0.0, 0.1]\n\
                 [[vary]]\nfield = \"plant.v0\"\ndist = \"list\"\nvalues = [1.8, 2.0, 2.2]\n";
    let grid = sweep(
        &dir,
        "grid.toml",
        &format!(
            "{}{lists}",
            quick_header(12, 3).replace("seed = 3", "seed = 3\ngrid = true")
        ),
    );
    assert_eq!(grid.list_period(), 6);
    let pts: Vec<Vec<f64>> = (0..12).map(|i| grid.draw(i).values).collect();
    assert_eq!(pts[0], vec![0.0, 1.8]);
    assert_eq!(pts[1], vec![0.0, 2.0]);
    assert_eq!(pts[2], vec![0.0, 2.2]);
    assert_eq!(pts[3], vec![0.1, 1.8]);
    assert_eq!(pts[5], vec![0.1, 2.2]);
    assert_eq!(pts[6], pts[0]);
    assert_eq!(pts[11], pts[5]);
    let zip = format!(
        "{}[[vary]]\nfield = \"plant.a_cbi\"\ndist = \"list\"\nvalues = [0.0, 0.1, 0.2]\n\
         [[vary]]\nfield = \"plant.v0\"\ndist = \"list\"\nvalues = [1.8, 2.0, 2.2]\n",
        quick_header(6, 3)
    );
    let zip = sweep(&dir, "zip.toml", &zip);
    assert_eq!(zip.list_period(), 3);
    assert_eq!(zip.draw(1).values, vec![0.1, 2.0]);
    assert_eq!(zip.draw(5).values, vec![0.2, 2.2]);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn kept_traces_are_written() {
    let dir = temp_dir("traces");
    let sw = sweep(&dir, "t.toml", &quick_header(2, 5));
    let traces = dir.join("traces");
    std::fs::create_dir_all(&traces).unwrap();
    let opts = ExecOptions {
        trace_dir: Some(&traces),
        threads: Some(1),
        ..ExecOptions::default()
    };
    let recs = execute(&sw, &opts, &|| {}).unwrap();
    assert_eq!(recs.len(), 2);
    for i in 0..2 {
        let t =
            dzctl_sim::record::Trace::read_csv(&traces.join(format!("run-{i:06}.csv"))).unwrap();
        // 3 min at 0.05 min: 61 rows
        assert_eq!(t.len(), 61);
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn set_errors_name_the_override_that_breaks_the_scenario() {
    let dir = temp_dir("set-blame");
    let base = quick_header(2, 1);
    // a wrong type in the second override of several
    let e = load_text(
        &dir,
        "t.toml",
        &base.replace("simulation.horizon = 3.0", "simulation.horizon = \"abc\""),
    )
    .unwrap_err();
    assert!(e.contains(": set.simulation.horizon: "), "{e}");
    // a table replaced by a number
    let e = load_text(&dir, "t.toml", &format!("{base}observer = 5\n")).unwrap_err();
    assert!(e.contains(": set.observer: "), "{e}");
    // an override that breaks another field's rule: blamed, not the generic `set`
    let e = load_text(
        &dir,
        "t.toml",
        &base.replace("simulation.horizon = 3.0", "simulation.horizon = 1.0"),
    )
    .unwrap_err();
    assert!(e.contains(": set.simulation.horizon: "), "{e}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// A deterministic stand-in for run records (no simulation), with ties, non-finite values and
/// failures.
fn synthetic(sw: &Sweep, n: usize) -> Vec<RunRecord> {
    let mut x: u64 = 0x9E37_79B9_7F4A_7C15;
    let mut next = move || {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        x
    };
    let nf = sw.vary.len();
    let nc = sw.claim_ids.len();
    (0..n)
        .map(|i| {
            let values = (0..nf).map(|_| (next() % 1000) as f64 / 7.0).collect();
            let outcome = if next() % 17 == 0 {
                Outcome::Failed(format!("synthetic failure {i}"))
            } else {
                let metrics = (0..METRICS.len())
                    .map(|j| match next() % 101 {
                        0 => f64::NAN,
                        1 => f64::INFINITY,
                        r if j == 0 => (r % 5) as f64, // many ties
                        _ => (next() as f64 / u64::MAX as f64 - 0.5) * 1e3,
                    })
                    .collect();
                let holds = (0..nc).map(|_| next() % 3 != 0).collect();
                Outcome::Ok { metrics, holds }
            };
            RunRecord {
                index: i,
                seed: next(),
                values,
                outcome,
            }
        })
        .collect()
}

#[test]
fn streamed_summary_equals_the_in_memory_one_in_bounded_memory() {
    let dir = temp_dir("bounded");
    let text = format!(
        "{}[[vary]]\nfield = \"plant.a_cbi\"\ndist = \"uniform\"\nlow = 0.0\nhigh = 0.1\n",
        quick_header(20_000, 3)
    );
    let sw = sweep(&dir, "b.toml", &text);
    let m = Manifest::new(&sw, None);
    let recs = synthetic(&sw, 20_000);
    // in memory (the budget is far above 12 columns x 20,000 values)
    let whole = dir.join("whole");
    write_outputs(&whole, &m, &recs, true).unwrap();
    // 96 values for 12 columns: every column spills 8-value segments (~2,300 of them)
    let small = dir.join("small");
    std::fs::create_dir_all(&small).unwrap();
    let mut w = OutputWriter::with_budget(&small, &m, 96).unwrap();
    let mut peak = 0;
    for r in &recs {
        w.push(r).unwrap();
        peak = peak.max(w.resident_values());
    }
    assert!(peak <= 96, "{peak} values held for a budget of 96");
    w.finish(true).unwrap();
    for f in [
        "runs.csv",
        "summary.json",
        "summary.md",
        "sweep.json",
        "histograms.svg",
    ] {
        assert_eq!(
            std::fs::read(whole.join(f)).unwrap(),
            std::fs::read(small.join(f)).unwrap(),
            "{f} depends on the memory budget"
        );
    }
    assert!(!small.join(".spill").exists(), "spill files left behind");
    // out of order is refused
    std::fs::create_dir_all(dir.join("order")).unwrap();
    let mut w = OutputWriter::create(&dir.join("order"), &m).unwrap();
    w.push(&recs[1]).unwrap();
    assert!(w
        .push(&recs[0])
        .unwrap_err()
        .to_string()
        .contains("index order"));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_shipped_noise_grid_gives_the_same_files_at_any_memory_budget() {
    let dir = temp_dir("shipped");
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../sweeps/paper-case2-noise-grid.toml");
    let sw = Sweep::load(&p).unwrap();
    let m = Manifest::new(&sw, None);
    let recs = run_on(&sw, 2, None);
    let whole = dir.join("whole");
    write_outputs(&whole, &m, &recs, true).unwrap();
    let small = dir.join("small");
    std::fs::create_dir_all(&small).unwrap();
    let mut w = OutputWriter::with_budget(&small, &m, 26).unwrap();
    for r in &recs {
        w.push(r).unwrap();
    }
    w.finish(true).unwrap();
    for f in ["runs.csv", "summary.json", "summary.md", "histograms.svg"] {
        assert_eq!(
            std::fs::read(whole.join(f)).unwrap(),
            std::fs::read(small.join(f)).unwrap(),
            "{f}"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}
