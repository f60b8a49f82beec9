//! A plant and a controller of your own, in Rust, through dzctl's pipeline without touching
//! dzctl-sim: implement [`Plant`], put it into a scenario with [`Scenario::with_plant`], and run
//! the paper's controller (time series, claims, figures), a baseline, and a controller written
//! here ([`SimController`]) on it, each with [`run_into`] / [`run_with_into`].
//!
//! The plant is a mass on a spring whose stiffness hardens with the displacement (a Duffing
//! spring), `m ẍ = −k x − k₃ x³ − c ẋ + u`: Remark 1's model with x1 = x, x2 = ẋ, −f_1a = 1 and
//! b = 1/m; the controller is told only `f_1a` (nothing of k, k₃ or c).
//!
//! ```sh
//! cargo run -p dzctl-sim --example own_plant -- out/own-plant
//! ```

use std::path::{Path, PathBuf};

use dzctl_core::{Drive, FilterPolicy, Inputs, KnownTerms, Mode, ParamError};
use dzctl_sim::claims::ClaimsReport;
use dzctl_sim::controller::ControllerName;
use dzctl_sim::controller::{CoreSignals, SampledFace, SampledStep, SimController};
use dzctl_sim::pipeline::{run_into, run_with_into, Options};
use dzctl_sim::plant::{Plant, Units, MAX_PLANT_STATES};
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

/// A PD controller of the user's: `u = sat(k_p (r − y) − k_d ẏ_f)` with ẏ_f the derivative of
/// y through the first-order filter `τ ẏ_f' = y − y_f` (one state, y_f).
pub struct FilteredPd {
    /// Proportional gain.
    pub k_p: f64,
    /// Derivative gain.
    pub k_d: f64,
    /// Filter time constant.
    pub tau: f64,
    /// Input limits.
    pub u_min: f64,
    /// Input limits.
    pub u_max: f64,
}

impl FilteredPd {
    fn law(&self, y_f: f64, inp: &Inputs) -> CoreSignals {
        let dy = (inp.x1 - y_f) / self.tau;
        let u_nc = self.k_p * (inp.r - inp.x1) - self.k_d * dy;
        CoreSignals {
            u_nc,
            u: u_nc.clamp(self.u_min, self.u_max),
            y_d: None,
        }
    }
}

impl SimController for FilteredPd {
    fn name(&self) -> &'static str {
        "filtered_pd"
    }
    fn state_names(&self) -> &[&'static str] {
        &["y_f"]
    }
    fn initial_state(&self) -> Vec<f64> {
        vec![0.0]
    }
    fn signal_names(&self) -> &[&'static str] {
        &["y_f"]
    }
    fn has_reference(&self) -> bool {
        false
    }
    fn has_paper_signals(&self) -> bool {
        false
    }
    fn limits(&self) -> (f64, f64) {
        (self.u_min, self.u_max)
    }
    fn parameters(&self) -> serde_json::Value {
        serde_json::json!({ "k_p": self.k_p, "k_d": self.k_d, "tau": self.tau })
    }
    fn evaluate(
        &self,
        x: &[f64],
        inp: &Inputs,
        drive: Drive,
        dx: &mut [f64],
        own: &mut [f64],
    ) -> CoreSignals {
        let y_f = x[0];
        dx[0] = (inp.x1 - y_f) / self.tau;
        own[0] = y_f;
        let mut core = self.law(y_f, inp);
        if let Drive::Manual { u, .. } = drive {
            core.u = u;
        }
        core
    }
    fn start_bumpless(&self, x: &mut [f64], inp: &Inputs, _u: f64) {
        x[0] = inp.x1;
    }
    fn sampled(
        &self,
        mode: Mode,
        _manual_filters: FilterPolicy,
    ) -> Result<Box<dyn SampledFace>, ParamError> {
        Ok(Box::new(SampledPd {
            pd: FilteredPd { ..*self },
            y_f: None,
            mode,
        }))
    }
}

/// The sampled face: the filter advanced exactly over each sample interval.
struct SampledPd {
    pd: FilteredPd,
    y_f: Option<f64>,
    mode: Mode,
}

impl SampledFace for SampledPd {
    fn step(
        &mut self,
        x1: f64,
        r: f64,
        known: KnownTerms,
        dt: f64,
        own: &mut [f64],
    ) -> SampledStep {
        let prev = self.y_f.unwrap_or(x1);
        let y_f = prev + (1.0 - (-dt / self.pd.tau).exp()) * (x1 - prev);
        self.y_f = Some(y_f);
        own[0] = y_f;
        let core = self.pd.law(y_f, &Inputs { x1, r, known });
        let u = match self.mode {
            Mode::Manual { u } => u,
            _ => core.u,
        };
        SampledStep {
            u,
            core: CoreSignals { u, ..core },
            mode: self.mode,
            fault: None,
        }
    }
    fn set_mode(&mut self, mode: Mode) -> Result<(), ParamError> {
        self.mode = mode;
        Ok(())
    }
    fn mode(&self) -> Mode {
        self.mode
    }
}

/// What the example gives back: the paper controller's claims, the files written, and the IAE
/// of the paper controller, the PID and the filtered PD over the closed loop.
pub struct Outcome {
    /// The claims report of the paper's controller on the plant.
    pub report: ClaimsReport,
    /// Every file written.
    pub files: Vec<PathBuf>,
    /// IAE of r − y over the closed loop: paper controller, PID, filtered PD.
    pub iae: [f64; 3],
}

/// Runs the example into `dir` (`dir/paper`, `dir/pid`, `dir/filtered_pd`).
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
    let mkdir = |d: &Path| std::fs::create_dir_all(d).map_err(|e| format!("{}: {e}", d.display()));
    let with_metrics = Options {
        performance: true,
        ..Options::default()
    };
    let iae = |o: &dzctl_sim::pipeline::Outcome| {
        o.result
            .as_ref()
            .and_then(|r| r.window.iae)
            .unwrap_or(f64::NAN)
    };

    // The paper's controller: time series, Figures 2–4 and the claims, through the pipeline.
    let d = dir.join("paper");
    mkdir(&d)?;
    let paper = run_into(&sc, &d, &with_metrics, &|_| {}).map_err(|e| e.to_string())?;
    // A baseline by name, with its [controllers.pid] table.
    let d = dir.join("pid");
    mkdir(&d)?;
    let opts = Options {
        controller: Some(ControllerName::Pid),
        ..with_metrics
    };
    let pid = run_into(&sc, &d, &opts, &|_| {}).map_err(|e| e.to_string())?;
    // A controller of our own.
    let d = dir.join("filtered_pd");
    mkdir(&d)?;
    let pd = FilteredPd {
        k_p: 20.0,
        k_d: 6.0,
        tau: 0.02,
        u_min: sc.params().u_min,
        u_max: sc.params().u_max,
    };
    let own = run_with_into(&sc, &pd, &d, &with_metrics, &|_| {}).map_err(|e| e.to_string())?;
    let mut files = paper.files.clone();
    files.extend(pid.files.iter().cloned());
    files.extend(own.files.iter().cloned());
    Ok(Outcome {
        iae: [iae(&paper), iae(&pid), iae(&own)],
        report: paper.report,
        files,
    })
}

#[allow(dead_code)]
fn main() {
    let dir = std::env::args()
        .nth(1)
        .map_or_else(|| PathBuf::from("out/own-plant"), PathBuf::from);
    match run_example(&dir) {
        Ok(o) => {
            let held = o.report.holding();
            let _ = writeln_out(&format!(
                "Duffing plant: {held} of {} claims hold; IAE paper {:.4}, PID {:.4}, filtered PD \
                 {:.4}; wrote {} files to {}",
                o.report.claims.len(),
                o.iae[0],
                o.iae[1],
                o.iae[2],
                o.files.len(),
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
