//! `dzctl run` (one scenario through the pipeline, with its controller) and `dzctl check` (a
//! scenario validated, the theorems' conditions printed).

use std::path::PathBuf;

use dzctl_sim::outdir::{OutputDir, Provenance};
use dzctl_sim::pipeline::Options;

use crate::error::CliError;
use crate::{command_line, default_out, load, load_with_hash, output, spinner, warn_stale};

/// `dzctl run SCENARIO [--out DIR] [--sample-time TS] [--controller NAME]`.
pub fn run(
    scenario: PathBuf,
    out: Option<PathBuf>,
    ts: Option<f64>,
    controller: Option<&str>,
) -> Result<(), CliError> {
    let controller = controller
        .map(|c| {
            dzctl_sim::controller::ControllerName::parse(c).ok_or_else(|| {
                CliError::Input(format!(
                    "--controller: {}",
                    dzctl_sim::compare::UnknownController {
                        name: c.to_string()
                    }
                ))
            })
        })
        .transpose()?;
    let (sc, input) = load_with_hash(&scenario)?;
    let source = scenario.display().to_string();
    // the options are the library's to validate, before any folder is made
    let opts = Options {
        sample_time: ts,
        controller,
        ..Options::default()
    };
    let sc = dzctl_sim::pipeline::scenario_for(&sc, &opts)
        .map_err(|e| output::pipeline_error(&source, &e))?;
    let dir = match out {
        Some(d) => d,
        None => default_out(&source, "name", sc.name(), sc.name())?,
    };
    let od = OutputDir::begin(&dir)?;
    warn_stale(&od);
    let pb = spinner();
    let w = output::run_and_write(&sc, &source, od.path(), &|m| {
        pb.set_message(m.to_string());
    })?;
    pb.finish_and_clear();
    od.commit(&Provenance {
        command: "run".into(),
        args: command_line(),
        inputs: vec![input],
    })?;
    match &w.result {
        Some(r) if !r.claims_apply => {
            let f = |v: Option<f64>| v.map_or_else(|| "–".to_string(), |x| format!("{x:.4e}"));
            outln!(
                "{} ({}): IAE {}, ISE {}, max |e| {}, TV(u) {}; claims of Theorems 1–2 not \
                 applicable; wrote {} files to {}",
                sc.name(),
                r.name,
                f(r.window.iae),
                f(r.window.ise),
                f(r.window.max_abs_error),
                f(r.window.u_total_variation),
                w.files.len(),
                dir.display()
            );
        }
        _ => {
            outln!(
                "{}: {} of {} claims hold; wrote {} files to {}",
                sc.name(),
                w.report.holding(),
                w.report.claims.len(),
                w.files.len(),
                dir.display()
            );
            for c in &w.report.claims {
                outln!(
                    "  [{}] {}",
                    // a failure in capitals, the rest as the reports write them
                    if c.status == dzctl_sim::claims::Status::Fails {
                        "FAILS"
                    } else {
                        c.status.as_str()
                    },
                    c.id
                );
            }
        }
    }
    let s = &w.summary;
    match s.sample_time {
        Some(ts) => outln!(
            "  sampled-data controller: {} samples of {ts}, {} faulty",
            s.segments,
            s.faults
        ),
        None => outln!(
            "  integrator: {} steps, {} right-hand-side evaluations, {} segments",
            s.stats.steps,
            s.stats.rhs_evals,
            s.segments
        ),
    }
    Ok(())
}

/// `dzctl check SCENARIO`.
pub fn check(scenario: PathBuf) -> Result<(), CliError> {
    let sc = load(&scenario)?;
    outln!("{}: valid", scenario.display());
    let chosen = sc.simulation().controller;
    if chosen != dzctl_sim::controller::ControllerName::Paper {
        outln!(
            "controller: {chosen} (simulation.controller); the conditions below are those of the \
             paper's controller, from [observer] and [controller]"
        );
    }
    let report = dzctl_core::condition_report(
        sc.params(),
        sc.controller_spec().beta2,
        sc.plant().neg_f1a_range(),
    );
    outln!("sufficient conditions (informative; the run does not depend on them):");
    for c in report.all() {
        let v = match c.verdict {
            dzctl_core::Verdict::Holds => "holds",
            dzctl_core::Verdict::Fails => "FAILS",
            dzctl_core::Verdict::Unknown => "unknown until a run gives the range of -f_1a",
        };
        outln!(
            "  {}: value {:e}, bound {:e}: {v}",
            c.statement,
            c.value,
            c.bound
        );
    }
    Ok(())
}
