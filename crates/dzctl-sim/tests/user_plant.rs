//! A plant written outside dzctl-sim (`Scenario::with_plant`) runs through the same pipeline as
//! the built-in plants: a twin of the built-in mass–spring–damper gives its run bit for bit, the
//! example `examples/own_plant.rs` runs, and a plant of the wrong size is a named error.

// Test code: its helpers fail by panicking.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
#![allow(clippy::print_stdout, clippy::print_stderr)]

#[path = "../examples/own_plant.rs"]
mod own_plant;

use std::path::Path;

use dzctl_core::KnownTerms;
use dzctl_sim::plant::{Plant, Units, MAX_PLANT_STATES};
use dzctl_sim::record::Trace;
use dzctl_sim::run::run;
use dzctl_sim::scenario::Scenario;
use dzctl_sim::signal::Signal;

fn msd() -> Scenario {
    Scenario::load(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/mass-spring-damper.toml"),
    )
    .unwrap()
}

/// The built-in mass–spring–damper, written as a user would.
struct Twin {
    disturbance: Signal,
}

impl Plant for Twin {
    fn dim(&self) -> usize {
        2
    }
    fn initial_state(&self) -> [f64; MAX_PLANT_STATES] {
        [0.0; MAX_PLANT_STATES]
    }
    fn derivative(&self, t: f64, x: &[f64], u: f64, dx: &mut [f64]) {
        dx[0] = x[1];
        dx[1] = (-2.0 * x[0] - 0.5 * x[1] + u + self.disturbance.eval(t)) / 1.0;
    }
    fn known(&self, _t: f64, _x: &[f64]) -> KnownTerms {
        KnownTerms {
            f_1a: -1.0,
            f_1b: 0.0,
            f_2c: 0.0,
        }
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

fn trace(sc: &Scenario) -> Trace {
    let mut tr = Trace::new(1);
    run(sc, &mut tr).unwrap();
    tr
}

#[test]
fn a_user_twin_of_a_built_in_plant_gives_its_run_bit_for_bit() {
    let base = msd();
    let twin = base
        .with_plant(Twin {
            disturbance: Signal::Sine {
                offset: 0.0,
                amplitude: 0.2,
                period: 5.0,
                phase: 0.0,
            },
        })
        .unwrap();
    for (a, b) in [
        (base.clone(), twin.clone()),
        (
            base.with_sample_time(0.01).unwrap(),
            twin.with_sample_time(0.01).unwrap(),
        ),
    ] {
        let (ta, tb) = (trace(&a), trace(&b));
        assert_eq!(ta.len(), tb.len());
        for col in ["t", "x1", "x2", "x1_hat", "theta1", "u", "u_nc", "e1"] {
            let (ca, cb) = (ta.column(col).unwrap(), tb.column(col).unwrap());
            for (i, (x, y)) in ca.iter().zip(cb).enumerate() {
                assert_eq!(x.to_bits(), y.to_bits(), "{col}[{i}]: {x} vs {y}");
            }
        }
    }
    // the sampled copy kept the user's plant
    assert!(matches!(
        twin.with_sample_time(0.01).unwrap().plant_model(),
        dzctl_sim::plant::PlantModel::User(_)
    ));
}

/// A one-state "plant" is not a plant of Model (1).
struct OneState;

impl Plant for OneState {
    fn dim(&self) -> usize {
        1
    }
    fn initial_state(&self) -> [f64; MAX_PLANT_STATES] {
        [0.0; MAX_PLANT_STATES]
    }
    fn derivative(&self, _t: f64, _x: &[f64], u: f64, dx: &mut [f64]) {
        dx[0] = u;
    }
    fn known(&self, _t: f64, _x: &[f64]) -> KnownTerms {
        KnownTerms {
            f_1a: -1.0,
            f_1b: 0.0,
            f_2c: 0.0,
        }
    }
    fn units(&self) -> Units {
        Units {
            x1: "x",
            x2: "-",
            u: "u",
            time: "t",
        }
    }
}

#[test]
fn a_plant_of_the_wrong_size_is_a_named_error() {
    let e = msd().with_plant(OneState).unwrap_err();
    assert_eq!(e.field, "plant");
    assert!(e.message.contains("1 states"), "{e}");
}

/// The example runs its plant with the paper's controller, a baseline and a controller of its
/// own through the pipeline: each writes its time series, figure and report, and each follows
/// the command.
#[test]
fn the_example_runs_its_plant_and_its_controller_through_the_pipeline() {
    let dir = std::env::temp_dir().join(format!("dzctl-own-plant-{}", std::process::id()));
    let o = own_plant::run_example(&dir).unwrap();
    assert_eq!(o.report.claims.len(), 9);
    assert!(o.files.iter().all(|p| p.is_file()), "{:?}", o.files);
    for (sub, files) in [
        (
            "paper",
            &[
                "timeseries.csv",
                "observer.png",
                "controller.png",
                "claims.json",
            ][..],
        ),
        (
            "pid",
            &[
                "timeseries.csv",
                "overlay.png",
                "claims.json",
                "result.json",
            ][..],
        ),
        (
            "filtered_pd",
            &["timeseries.csv", "overlay.png", "result.json"][..],
        ),
    ] {
        for f in files {
            assert!(dir.join(sub).join(f).is_file(), "{sub}/{f}");
        }
    }
    // the user's controller records its own signal beside the common core
    let tr = Trace::read_csv(&dir.join("filtered_pd/timeseries.csv")).unwrap();
    assert_eq!(
        tr.names,
        ["t", "x1", "x2", "y", "r", "u_nc", "u", "y_f", "closed"]
    );
    // all three follow the command: IAE well below that of staying at rest (0.5 m for 5 s,
    // then 0.2 m for 6 s: 3.7)
    for v in o.iae {
        assert!(v > 0.0 && v < 2.0, "{:?}", o.iae);
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// A sweep runs a library user's plant and controller through its draws (`sweep::RunSetup`):
/// with the twin of the built-in mass–spring–damper its records are the built-in sweep's bit for
/// bit, and with the example's filtered PD every run finishes, its claims not applicable.
#[test]
fn a_sweep_runs_a_users_plant_and_controller() {
    use dzctl_sim::controller::SimController;
    use dzctl_sim::scenario::ScenarioError;
    use dzctl_sim::sweep::{execute, Draw, ExecOptions, Outcome, RunSetup, Sweep};

    struct TwinPlant(std::sync::atomic::AtomicUsize);
    impl RunSetup for TwinPlant {
        fn scenario(&self, _draw: &Draw, drawn: Scenario) -> Result<Scenario, ScenarioError> {
            self.0.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
            drawn.with_plant(Twin {
                disturbance: Signal::Sine {
                    offset: 0.0,
                    amplitude: 0.2,
                    period: 5.0,
                    phase: 0.0,
                },
            })
        }
    }
    struct OwnPd;
    impl RunSetup for OwnPd {
        fn controller(&self, sc: &Scenario) -> Result<Box<dyn SimController>, ScenarioError> {
            Ok(Box::new(own_plant::FilteredPd {
                k_p: 20.0,
                k_d: 6.0,
                tau: 0.02,
                u_min: sc.params().u_min,
                u_max: sc.params().u_max,
            }))
        }
    }

    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios");
    let text = r#"
        name = "msd-gain"
        base = "mass-spring-damper.toml"
        runs = 6
        seed = 3
        [[vary]]
        field = "controller.k_c1"
        dist = "uniform"
        low = 1.0
        high = 4.0
    "#;
    let sw = Sweep::from_toml_str(text, &dir, "msd-gain").unwrap();
    let built_in = execute(&sw, &ExecOptions::default(), &|| {}).unwrap();
    let setup = TwinPlant(std::sync::atomic::AtomicUsize::new(0));
    let opts = ExecOptions {
        setup: Some(&setup),
        ..ExecOptions::default()
    };
    let twin = execute(&sw, &opts, &|| {}).unwrap();
    assert_eq!(twin.len(), 6);
    // every run was given the user's plant
    assert_eq!(setup.0.load(std::sync::atomic::Ordering::Relaxed), 6);
    for (a, b) in built_in.iter().zip(&twin) {
        let (
            Outcome::Ok {
                metrics: ma,
                holds: ha,
            },
            Outcome::Ok {
                metrics: mb,
                holds: hb,
            },
        ) = (&a.outcome, &b.outcome)
        else {
            panic!("a run failed: {:?} / {:?}", a.outcome, b.outcome);
        };
        assert_eq!(ha, hb);
        for (x, y) in ma.iter().zip(mb) {
            assert!(
                x.to_bits() == y.to_bits() || (x.is_nan() && y.is_nan()),
                "{x} vs {y}"
            );
        }
    }
    let opts = ExecOptions {
        setup: Some(&OwnPd),
        ..ExecOptions::default()
    };
    let pd = execute(&sw, &opts, &|| {}).unwrap();
    for r in &pd {
        match &r.outcome {
            Outcome::Ok { holds, .. } => assert!(holds.iter().all(|h| !h)),
            Outcome::Failed(e) => panic!("run {}: {e}", r.index),
        }
    }
    // the PD does not read controller.k_c1: every run is the same (NaN: not measured, the PD
    // has no observer)
    let bits = |o: &Outcome| match o {
        Outcome::Ok { metrics, .. } => metrics.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
        Outcome::Failed(_) => Vec::new(),
    };
    let first = bits(&pd[0].outcome);
    assert!(!first.is_empty() && pd.iter().all(|r| bits(&r.outcome) == first));
}

/// A library user's controller that breaks the interface's contract is a named run error, not a
/// panic: more own signals than a row holds, or initial values that do not match its states.
#[test]
fn a_users_controller_that_breaks_the_contract_is_a_named_error() {
    use dzctl_core::{Drive, FilterPolicy, Inputs, Mode, ParamError};
    use dzctl_sim::controller::{CoreSignals, SampledFace, SimController};
    use dzctl_sim::run::{run_controller, RunError};

    struct Broken {
        signals: Vec<&'static str>,
        x0: Vec<f64>,
    }
    impl SimController for Broken {
        fn name(&self) -> &'static str {
            "broken"
        }
        fn state_names(&self) -> &[&'static str] {
            &["a"]
        }
        fn initial_state(&self) -> Vec<f64> {
            self.x0.clone()
        }
        fn signal_names(&self) -> &[&'static str] {
            &self.signals
        }
        fn has_reference(&self) -> bool {
            false
        }
        fn has_paper_signals(&self) -> bool {
            false
        }
        fn limits(&self) -> (f64, f64) {
            (-1.0, 1.0)
        }
        fn parameters(&self) -> serde_json::Value {
            serde_json::Value::Null
        }
        fn evaluate(
            &self,
            _x: &[f64],
            _inp: &Inputs,
            _drive: Drive,
            dx: &mut [f64],
            _own: &mut [f64],
        ) -> CoreSignals {
            dx[0] = 0.0;
            CoreSignals {
                u_nc: 0.0,
                u: 0.0,
                y_d: None,
            }
        }
        fn start_bumpless(&self, _x: &mut [f64], _inp: &Inputs, _u: f64) {}
        fn sampled(
            &self,
            _mode: Mode,
            _filters: FilterPolicy,
        ) -> Result<Box<dyn SampledFace>, ParamError> {
            Err(ParamError {
                field: "sampled",
                value: 0.0,
                kind: dzctl_core::ParamErrorKind::NotFinite,
            })
        }
    }
    let sc = msd();
    let many = Broken {
        signals: vec!["s"; 40],
        x0: vec![0.0],
    };
    let e = run_controller(&sc, &many, &mut Trace::new(1)).unwrap_err();
    assert!(
        matches!(e, RunError::TooManySignals { count: 40, .. }),
        "{e}"
    );
    let short = Broken {
        signals: vec![],
        x0: vec![],
    };
    let e = run_controller(&sc, &short, &mut Trace::new(1)).unwrap_err();
    assert!(
        matches!(
            e,
            RunError::StateCount {
                names: 1,
                values: 0,
                ..
            }
        ),
        "{e}"
    );
    // its sampled face's refusal is the run's error
    let ok = Broken {
        signals: vec![],
        x0: vec![0.0],
    };
    let e =
        run_controller(&sc.with_sample_time(0.01).unwrap(), &ok, &mut Trace::new(1)).unwrap_err();
    assert!(matches!(e, RunError::Controller(_)), "{e}");
    // and its continuous run works
    let mut tr = Trace::new(1);
    run_controller(&sc, &ok, &mut tr).unwrap();
    assert_eq!(tr.names, ["t", "x1", "x2", "y", "r", "u_nc", "u", "closed"]);
}
