//! `dzctl sweep` and `dzctl sweep-merge`: Monte-Carlo sweeps over scenario parameters.

use std::path::{Path, PathBuf};
use std::time::Instant;

use dzctl_sim::outdir::{InputFile, OutputDir, Provenance};
use dzctl_sim::sweep::{
    self, execute_into, merge_plan, ExecOptions, Manifest, MergeFailure, OutputWriter, Shard,
    Summary, Sweep,
};
use indicatif::{ProgressBar, ProgressStyle};

use crate::error::CliError;

/// Arguments of `dzctl sweep`.
#[derive(clap::Args, Debug)]
pub struct SweepArgs {
    /// The sweep file (TOML; schema in docs/sweeps.md).
    pub sweep: PathBuf,
    /// Output folder (default: out/sweep-<name>, or out/sweep-<name>-shard-K-of-N with --shard).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Run only slice K of N (K from 1 to N): the runs i with i % N == K - 1. Merge the
    /// slices with `dzctl sweep-merge`.
    #[arg(long, value_name = "K/N")]
    pub shard: Option<String>,
    /// Worker threads (default: one per core, or RAYON_NUM_THREADS).
    #[arg(long, short = 'j', value_name = "N")]
    pub threads: Option<usize>,
    /// Also write each run's time series to <out>/traces/run-<index>.csv.
    #[arg(long)]
    pub keep_traces: bool,
    /// Do not draw histograms.png / histograms.svg.
    #[arg(long)]
    pub no_plots: bool,
}

/// Arguments of `dzctl sweep-merge`.
#[derive(clap::Args, Debug)]
pub struct MergeArgs {
    /// Shard output folders (each written by `dzctl sweep --shard K/N`).
    #[arg(required = true)]
    pub shards: Vec<PathBuf>,
    /// Output folder (default: out/sweep-<name>).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Do not draw histograms.png / histograms.svg.
    #[arg(long)]
    pub no_plots: bool,
}

fn progress_bar(len: usize) -> ProgressBar {
    let pb = ProgressBar::new(len as u64);
    pb.set_style(
        ProgressStyle::with_template(
            "{elapsed_precise} [{bar:40}] {pos}/{len} runs, {per_sec}, eta {eta}",
        )
        .unwrap_or_else(|_| ProgressStyle::default_bar())
        .progress_chars("=> "),
    );
    pb
}

fn report(sm: &Summary, dir: &Path, files: &[PathBuf]) {
    outln!(
        "  {} finished, {} failed; claims held (of finished runs):",
        sm.ok,
        sm.failed
    );
    for c in &sm.claims {
        outln!(
            "    {:<24} {}",
            c.id,
            c.fraction
                .map_or("–".into(), |f| format!("{:6.2}%", 100.0 * f))
        );
    }
    if let Some(f) = sm.failures.first() {
        outln!("  first failure: run {}: {}", f.index, f.error);
    }
    let names: Vec<String> = files
        .iter()
        .filter_map(|p| p.file_name().map(|n| n.to_string_lossy().into_owned()))
        .collect();
    outln!("  wrote {} to {}", names.join(", "), dir.display());
}

/// Runs a sweep.
pub fn run(a: SweepArgs) -> Result<(), CliError> {
    let sw = Sweep::load(&a.sweep).map_err(CliError::bad_input)?;
    let shard: Option<Shard> = a
        .shard
        .as_deref()
        .map(str::parse)
        .transpose()
        // the library names the field `shard`; here it is the flag
        .map_err(|e: sweep::SweepError| CliError::Input(format!("--shard: {}", e.message())))?;
    if a.threads == Some(0) {
        return Err(CliError::Input("--threads: must be at least 1".into()));
    }
    let file = a.sweep.display().to_string();
    let dir = match a.out {
        Some(d) => d,
        None => {
            let folder = match shard {
                Some(s) => format!("sweep-{}-shard-{}-of-{}", sw.name, s.k, s.n),
                None => format!("sweep-{}", sw.name),
            };
            crate::default_out(&file, "name", &sw.name, &folder)?
        }
    };
    let od = OutputDir::begin(&dir)?;
    crate::warn_stale(&od);
    let traces = od.path().join("traces");
    if a.keep_traces {
        std::fs::create_dir_all(&traces).map_err(|e| CliError::io(&traces, &e))?;
    }
    let n = sweep::count(&sw, shard);
    let threads = a.threads.unwrap_or_else(sweep::current_threads);
    let pb = progress_bar(n);
    let t0 = Instant::now();
    let opts = ExecOptions {
        shard,
        threads: a.threads,
        trace_dir: a.keep_traces.then_some(traces.as_path()),
        setup: None,
    };
    let manifest = Manifest::new(&sw, shard);
    let mut w = OutputWriter::create(od.path(), &manifest).map_err(CliError::failed)?;
    execute_into(&sw, &opts, &|| pb.inc(1), &mut |r| w.push(&r)).map_err(CliError::failed)?;
    pb.finish_and_clear();
    let t_runs = t0.elapsed().as_secs_f64();
    let t1 = Instant::now();
    let (sm, files) = w.finish(!a.no_plots).map_err(CliError::failed)?;
    od.commit(&Provenance {
        command: "sweep".into(),
        args: crate::command_line(),
        inputs: vec![InputFile::read(&a.sweep)?],
    })?;
    let t_out = t1.elapsed().as_secs_f64();
    let scope = match shard {
        Some(s) => format!("shard {s}: {n} of {} runs", sw.runs),
        None => format!("{n} runs"),
    };
    outln!(
        "{}: {scope} in {:.2} s on {threads} thread{} ({:.0} runs/s), outputs {:.2} s",
        sw.name,
        t_runs,
        if threads == 1 { "" } else { "s" },
        n as f64 / t_runs.max(1e-9),
        t_out
    );
    report(&sm, &dir, &files);
    Ok(())
}

/// Merges shard outputs, streaming the rows (one of each shard in memory at a time).
pub fn merge(a: MergeArgs) -> Result<(), CliError> {
    let plan = merge_plan(&a.shards).map_err(CliError::bad_input)?;
    let manifest = plan.manifest().clone();
    let dir = match a.out {
        Some(d) => d,
        None => {
            let src = a.shards[0].join("sweep.json").display().to_string();
            crate::default_out(
                &src,
                "name",
                &manifest.name,
                &format!("sweep-{}", manifest.name),
            )?
        }
    };
    for s in &a.shards {
        let same = match (dir.canonicalize(), s.canonicalize()) {
            (Ok(o), Ok(s)) => o == s,
            _ => false,
        };
        if same {
            return Err(CliError::Input(format!(
                "--out {}: is one of the shard folders; choose another folder",
                dir.display()
            )));
        }
    }
    let od = OutputDir::begin(&dir)?;
    crate::warn_stale(&od);
    let mut w = OutputWriter::create(od.path(), &manifest).map_err(CliError::failed)?;
    let mut rows = 0usize;
    plan.for_each(&mut |r| {
        rows += 1;
        w.push(&r)
    })
    .map_err(|e| match e {
        MergeFailure::Input(e) => CliError::bad_input(e),
        MergeFailure::Output(e) => CliError::failed(e),
    })?;
    let (sm, files) = w.finish(!a.no_plots).map_err(CliError::failed)?;
    let mut inputs = Vec::new();
    for s in &a.shards {
        inputs.push(InputFile::read(&s.join("sweep.json"))?);
    }
    od.commit(&Provenance {
        command: "sweep-merge".into(),
        args: crate::command_line(),
        inputs,
    })?;
    outln!(
        "{}: merged {} shard{} into {} runs",
        manifest.name,
        a.shards.len(),
        if a.shards.len() == 1 { "" } else { "s" },
        rows
    );
    report(&sm, &dir, &files);
    Ok(())
}
