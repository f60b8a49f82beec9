//! The DC-motor position plant (`plant/motor.rs`), the plant added in one module and one
//! registry line: its dynamics against the closed form of the motor's step response, the same
//! plant written as expressions reproducing its run column by column, its bad fields named,
//! its spec round-tripping through the file format, and its example closing the loop.

// Test code: its helpers fail by panicking, and it may print what it measured.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
#![allow(clippy::print_stdout, clippy::print_stderr)]

use std::path::Path;

use dzctl_sim::claims::{evaluate, metrics_config, Status};
use dzctl_sim::metrics::MetricsAccumulator;
use dzctl_sim::plant::{rk4_held, PlantModel, PlantSpec};
use dzctl_sim::record::Trace;
use dzctl_sim::run::{run, RunSummary};
use dzctl_sim::scenario::{parse_file, Scenario, ScenarioError};

fn text() -> String {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/motor-position.toml");
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// The example with its `[plant]` table replaced by `plant` (the text up to `[observer]`).
fn with_plant(plant: &str) -> String {
    let t = text();
    let (a, b) = (t.find("[plant]").unwrap(), t.find("[observer]").unwrap());
    format!("{}{plant}\n{}", &t[..a], &t[b..])
}

fn load(text: &str) -> Result<Scenario, ScenarioError> {
    Scenario::from_toml_str(text)
}

fn trace_of(sc: &Scenario) -> (Trace, RunSummary) {
    let mut tr = Trace::new(1);
    let s = run(sc, &mut tr).unwrap();
    (tr, s)
}

const TWIN: &str = r#"[plant]
kind = "expression"
parameters = { tau_m = 0.5, k_m = 2.0 }
states = ["theta", "omega"]
x0 = [0.0, 0.0]
rhs = ["omega", "(k_m*u - omega - 0.5*step(t - 8))/tau_m"]
outputs = { load = "0.5*step(t - 8)" }
units = { x1 = "angle θ (rad)", x2 = "speed ω (rad/s)", u = "voltage (V)", time = "t (s)" }
[plant.known]
f_1a = "-1"
"#;

/// From rest with the voltage held at V: `ω = K_m V (1 − e^{−t/τ_m})`,
/// `θ = K_m V (t − τ_m (1 − e^{−t/τ_m}))` (the step response of `K_m/(s(τ_m s + 1))`).
#[test]
fn held_voltage_gives_the_closed_form_step_response() {
    let sc = load(&text()).unwrap();
    let PlantModel::MotorPosition(m) = &sc.plant_model() else {
        panic!("not the motor: {:?}", sc.plant_model())
    };
    let plant = sc.plant();
    let (tau, k, v) = (m.tau_m, m.k_m, 3.0);
    let mut x = [0.0, 0.0];
    let h = 1e-3;
    let mut worst = 0.0f64;
    for i in 0..4000 {
        let t = f64::from(i) * h;
        // the load steps at t = 8 s, after this window
        rk4_held(plant, t, &mut x, v, h);
        let t1 = t + h;
        let e = 1.0 - (-t1 / tau).exp();
        worst = worst
            .max((x[1] - k * v * e).abs())
            .max((x[0] - k * v * (t1 - tau * e)).abs());
    }
    assert!(
        worst < 1e-9,
        "largest deviation from the closed form {worst:e}"
    );
    // the known terms are exact: δ1 = 0 (dθ/dt = ω = −f_1a ω)
    let (d1, _) = dzctl_sim::plant::true_deltas(plant, 1.0, &[0.3, 1.7], v, 2.0, 4.0);
    assert_eq!(d1, 0.0);
}

/// The same motor written as expressions gives the same run: every column (the load column
/// included) to 1e-10 relative, the same segments (the load step bounds one), continuous and
/// sampled.
#[test]
fn expression_twin_reproduces_every_column() {
    let a = load(&text()).unwrap();
    let b = load(&with_plant(TWIN)).unwrap();
    for ts in [None, Some(0.002)] {
        let (a, b) = match ts {
            None => (a.clone(), b.clone()),
            Some(ts) => (
                a.with_sample_time(ts).unwrap(),
                b.with_sample_time(ts).unwrap(),
            ),
        };
        let (ta, sa) = trace_of(&a);
        let (tb, sb) = trace_of(&b);
        assert_eq!(ta.names, tb.names);
        assert!(ta.names.iter().any(|n| n == "load"), "{:?}", ta.names);
        assert!(ta.len() > 1000, "{} rows", ta.len());
        for (name, (ca, cb)) in ta.names.iter().zip(ta.columns.iter().zip(&tb.columns)) {
            for (i, (p, q)) in ca.iter().zip(cb).enumerate() {
                let ok = (p - q).abs() <= 1e-10 * p.abs().max(q.abs());
                assert!(ok, "{ts:?}: column {name} row {i}: {p} vs {q}");
            }
        }
        assert_eq!(sa.segments, sb.segments, "{ts:?}");
        assert_eq!(a.plant().units(), b.plant().units());
    }
}

/// The example closes the loop: the angle ends within 2ε of the command after the load step,
/// and the claims on the tracking error and the input hold.
#[test]
fn example_tracks_and_rejects_the_load() {
    let sc = load(&text()).unwrap();
    let (tr, _) = trace_of(&sc);
    let (t, x1, r) = (
        tr.column("t").unwrap(),
        tr.column("x1").unwrap(),
        tr.column("r").unwrap(),
    );
    let load = tr.column("load").unwrap();
    let i8 = t.iter().position(|&t| t >= 8.0).unwrap();
    assert_eq!(load[i8 - 1], 0.0);
    assert_eq!(load[i8], 0.5);
    let last = x1.len() - 1;
    let bound = 2.0 * sc.params().eps;
    assert!(
        (x1[last] - r[last]).abs() < bound,
        "x1 = {} vs r = {} at the horizon",
        x1[last],
        r[last]
    );
    let mut acc = MetricsAccumulator::new(metrics_config(&sc));
    run(&sc, &mut acc).unwrap();
    let rep = evaluate(&sc, &acc.finish());
    // the claims of the tracking error and the input hold; those of the observer's band need
    // the known terms to cover the plant, which the unknown lag and load do not
    for id in [
        "tracking_e1_converges",
        "tracking_e1_always",
        "no_chattering",
        "few_saturation",
    ] {
        let c = rep.claims.iter().find(|c| c.id == id).unwrap();
        assert_eq!(c.status, Status::Holds, "{id}: {:?}", c.why);
    }
}

/// Every bad field is named `plant.<field>` with its value; unknown fields are errors.
#[test]
fn bad_fields_are_named() {
    let cases = [
        ("tau_m = 0.5", "tau_m = 0.0", "plant.tau_m", "0"),
        ("k_m = 2.0", "k_m = -2.0", "plant.k_m", "-2"),
        ("theta0 = 0.0", "theta0 = nan", "plant.theta0", "NaN"),
        ("omega0 = 0.0", "omega0 = inf", "plant.omega0", "inf"),
    ];
    for (from, to, field, value) in cases {
        let e = load(&text().replacen(from, to, 1)).unwrap_err();
        assert_eq!(e.field, field, "{e}");
        assert!(e.message.contains(value), "{e}");
    }
    let e = load(&text().replacen("tau_m = 0.5", "tau_m = 0.5\ntau = 1.0", 1)).unwrap_err();
    assert!(
        e.to_string().contains("unknown field `tau`"),
        "{e}: the misspelt field"
    );
    let e = load(&text().replacen("time = 8.0", "time = -inf", 1)).unwrap_err();
    assert!(e.field.starts_with("plant.load"), "{e}");
    let e = load(&text().replacen("k_m = 2.0", "k_m = \"2\"", 1)).unwrap_err();
    assert_eq!(e.field, "plant.k_m", "{e}");
}

/// The spec written back to TOML keeps `kind = "motor_position"` and reads back equal.
#[test]
fn spec_round_trips_through_the_file_format() {
    let file = parse_file(&text()).unwrap();
    assert!(matches!(file.plant, PlantSpec::MotorPosition(_)));
    let back = toml::to_string(&file).unwrap();
    assert!(back.contains("kind = \"motor_position\""), "{back}");
    assert_eq!(parse_file(&back).unwrap(), file);
}
