//! A plant of your own, in Rust, through dzctl's pipeline without touching dzctl-sim:
//! implement [`Plant`], put it into a scenario with [`Scenario::with_plant`], and run the paper's
//! controller (metrics, claims, figures) and a baseline on it.
//!
//! The plant is a mass on a spring whose stiffness hardens with the displacement (a Duffing
//! spring), `m ẍ = −k x − k₃ x³ − c ẋ + u`: Remark 1's model with x1 = x, x2 = ẋ, −f_1a = 1 and
//! b = 1/m; the controller is told only `f_1a` (nothing of k, k₃ or c).
//!
//! ```sh
//! cargo run -p dzctl-sim --example own_plant -- out/own-plant
//! ```

use std::path::{Path, PathBuf};

use dzctl_core::KnownTerms;
use dzctl_sim::claims::{evaluate, metrics_config, ClaimsReport};
use dzctl_sim::controller::{build, ControllerName, ControllerTrace};
use dzctl_sim::figures::{write_figures, FigureContext};
use dzctl_sim::metrics::MetricsAccumulator;
use dzctl_sim::plant::{Plant, Units, MAX_PLANT_STATES};
use dzctl_sim::record::Trace;
use dzctl_sim::run::{run, run_controller};
use dzctl_sim::scenario::Scenario;

/// The hardening spring.
pub struct Duffing {
    /// Mass (kg).
    pub m: f64,
    /// Linear stiffness (N/m).
    pub k: f64,
    /// Cubic stiffness (N/m³).
    pub k3: f64,
    /// Damping (N s/m).
    pub c: f64,
}

impl Plant for Duffing {
    fn dim(&self) -> usize {
        2
    }
    fn initial_state(&self) -> [f64; MAX_PLANT_STATES] {
        [0.0; MAX_PLANT_STATES]
    }
    fn derivative(&self, _t: f64, x: &[f64], u: f64, dx: &mut [f64]) {
        dx[0] = x[1];
        dx[1] = (-self.k * x[0] - self.k3 * x[0].powi(3) - self.c * x[1] + u) / self.m;
    }
    fn known(&self, _t: f64, _x: &[f64]) -> KnownTerms {
        KnownTerms {
            f_1a: -1.0,
            f_1b: 0.0,
            f_2c: 0.0,
        }
    }
    fn neg_f1a_range(&self) -> Option<(f64, f64)> {
        Some((1.0, 1.0))
    }
    fn units(&self) -> Units {
        Units {
            x1: "position (m)",
            x2: "velocity (m/s)",
            u: "force (N)",
            time: "t (s)",
        }
    }
}

/// What the example gives back: the paper controller's claims, its figures, and the IAE of the
/// paper controller and of the PID over the closed loop.
pub struct Outcome {
    /// The claims report of the paper's controller on the plant.
    pub report: ClaimsReport,
    /// The figures written.
    pub figures: Vec<PathBuf>,
    /// Integral of |r − y| over the run, paper controller and PID.
    pub iae: (f64, f64),
}

/// Runs the example into `dir`.
///
/// # Errors
/// Any error of the pipeline, as text.
pub fn run_example(dir: &Path) -> Result<Outcome, String> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios");
    // The shipped mass–spring–damper scenario gives the observer, controller, command and
    // baseline tables; the plant is ours.
    let base = Scenario::load(&root.join("mass-spring-damper.toml")).map_err(|e| e.to_string())?;
    let sc = base
        .with_plant(Duffing {
            m: 1.0,
            k: 2.0,
            k3: 5.0,
            c: 0.5,
        })
        .map_err(|e| e.to_string())?;

    // The paper's controller: metrics and a trace in one run, then claims and figures.
    let mut acc = MetricsAccumulator::new(metrics_config(&sc));
    let mut trace = Trace::new(sc.plant.as_plant().extra_names(), 1);
    run(&sc, &mut (&mut acc, &mut trace)).map_err(|e| e.to_string())?;
    let report = evaluate(&sc, &acc.finish());
    std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let figures =
        write_figures(&trace, &FigureContext::for_scenario(&sc), dir).map_err(|e| e.to_string())?;
    let col = |name: &str| trace.column(name).unwrap_or_default().to_vec();
    let iae_paper = iae(&col("t"), &col("r"), &col("x1"));

    // A baseline through the controller interface, on the same plant.
    let pid = build(&sc, ControllerName::Pid).map_err(|e| e.to_string())?;
    let mut rows = ControllerTrace::new(sc.plant.as_plant().dim(), pid.as_ref());
    run_controller(&sc, pid.as_ref(), &mut rows).map_err(|e| e.to_string())?;
    let pcol = |name: &str| rows.column(name).unwrap_or_default().to_vec();
    let iae_pid = iae(&pcol("t"), &pcol("r"), &pcol("y"));
    Ok(Outcome {
        report,
        figures,
        iae: (iae_paper, iae_pid),
    })
}

/// Trapezoidal ∫|r − y| dt.
fn iae(t: &[f64], r: &[f64], y: &[f64]) -> f64 {
    (1..t.len())
        .map(|i| 0.5 * ((r[i] - y[i]).abs() + (r[i - 1] - y[i - 1]).abs()) * (t[i] - t[i - 1]))
        .sum()
}

#[allow(dead_code)]
fn main() {
    let dir = std::env::args()
        .nth(1)
        .map_or_else(|| PathBuf::from("out/own-plant"), PathBuf::from);
    match run_example(&dir) {
        Ok(o) => {
            let held = o.report.claims.iter().filter(|c| c.holds).count();
            let _ = writeln_out(&format!(
                "Duffing plant: {held} of {} claims hold; IAE paper {:.4}, PID {:.4}; wrote {} figures to {}",
                o.report.claims.len(),
                o.iae.0,
                o.iae.1,
                o.figures.len(),
                dir.display()
            ));
        }
        Err(e) => {
            let _ = writeln_err(&format!("own_plant: {e}"));
            std::process::exit(1);
        }
    }
}

fn writeln_out(s: &str) -> std::io::Result<()> {
    use std::io::Write;
    writeln!(std::io::stdout(), "{s}")
}

fn writeln_err(s: &str) -> std::io::Result<()> {
    use std::io::Write;
    writeln!(std::io::stderr(), "{s}")
}
