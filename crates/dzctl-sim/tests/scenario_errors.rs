//! Malformed scenarios give a clear error naming the field, and never panic.

// Test code: its helpers fail by panicking, and it may print what it measured.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
#![allow(clippy::print_stdout, clippy::print_stderr)]

use dzctl_sim::scenario::{Scenario, ScenarioError};

const CASE2: &str = include_str!("../../../scenarios/paper-case2.toml");
const CASE1: &str = include_str!("../../../scenarios/paper-case1.toml");

fn err(text: &str) -> ScenarioError {
    match Scenario::from_toml_str(text) {
        Ok(_) => panic!("scenario unexpectedly accepted"),
        Err(e) => e,
    }
}

/// Replaces the first line starting with `key =` by `line`.
fn with_line(base: &str, key: &str, line: &str) -> String {
    let mut done = false;
    base.lines()
        .map(|l| {
            if !done && l.trim_start().starts_with(&format!("{key} =")) {
                done = true;
                line.to_string()
            } else {
                l.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join("\n")
        + "\n"
}

#[test]
fn shipped_scenarios_are_valid() {
    for text in [
        CASE1,
        CASE2,
        include_str!("../../../scenarios/paper-case1-reachable.toml"),
        include_str!("../../../scenarios/mass-spring-damper.toml"),
        include_str!("../../../scenarios/paper-case2-noisy.toml"),
    ] {
        Scenario::from_toml_str(text).unwrap();
    }
}

#[test]
fn unknown_field_is_named() {
    let text = CASE2.replace("k_o = 0.2", "k_o = 0.2\nk_0 = 0.3");
    let e = err(&text);
    let s = e.to_string();
    assert!(s.contains("unknown field") && s.contains("k_0"), "{s}");
    assert!(s.contains("line "), "syntax errors carry the line: {s}");
}

#[test]
fn wrong_type_is_reported() {
    let e = err(&with_line(CASE2, "eps", "eps = \"small\""));
    let s = e.to_string();
    assert!(s.contains("invalid type") || s.contains("expected"), "{s}");
}

#[test]
fn non_positive_eps_names_field_and_value() {
    for bad in ["0.0", "-0.003"] {
        let e = err(&with_line(CASE2, "eps", &format!("eps = {bad}")));
        assert_eq!(e.field, "observer.eps");
        assert!(
            e.message.contains(&bad.parse::<f64>().unwrap().to_string()),
            "{e}"
        );
    }
}

#[test]
fn open_loop_past_horizon() {
    let e = err(&with_line(CASE2, "duration", "duration = 12.0"));
    assert_eq!(e.field, "open_loop.duration");
    assert!(e.message.contains("horizon"), "{e}");
    let e = err(&with_line(CASE2, "duration", "duration = -1.0"));
    assert_eq!(e.field, "open_loop.duration");
}

#[test]
fn empty_and_non_monotone_command_tables() {
    let table = |t: &str, r: &str| {
        let head = CASE1.split("[command]").next().unwrap();
        let tail = CASE1.split("[simulation]").nth(1).unwrap();
        format!("{head}[command]\nkind = \"table\"\nt = {t}\nr = {r}\n\n[simulation]{tail}")
    };
    Scenario::from_toml_str(&table("[0.0, 4.0, 8.0]", "[0.01, 0.012, 0.013]")).unwrap();
    let e = err(&table("[]", "[]"));
    assert_eq!(e.field, "command.t");
    assert!(e.message.contains("empty"), "{e}");
    let e = err(&table("[0.0, 5.0, 4.0]", "[0.01, 0.012, 0.013]"));
    assert_eq!(e.field, "command.t");
    assert!(
        e.message.contains("strictly increasing") && e.message.contains("4"),
        "{e}"
    );
    let e = err(&table("[0.0, 5.0]", "[0.01]"));
    assert_eq!(e.field, "command.r");
    let e = err(&with_line(
        CASE1,
        "steps",
        "steps = [[4.5, 0.013], [4.0, 0.02]]",
    ));
    assert!(e.field.starts_with("command.steps"), "{e}");
}

#[test]
fn negative_volume_and_bad_plant_values() {
    let e = err(&with_line(CASE2, "v0", "v0 = -2.0"));
    assert_eq!(e.field, "plant.v0");
    assert!(e.message.contains("-2"), "{e}");
    let e = err(&with_line(CASE2, "a_cbi", "a_cbi = 1.5"));
    assert_eq!(e.field, "plant.a_cbi");
    let e = err(&with_line(CASE2, "tau_v", "tau_v = 0"));
    assert_eq!(e.field, "plant.tau_v");
}

#[test]
fn controller_errors_name_their_section() {
    let e = err(&with_line(CASE2, "u_max", "u_max = -1.0"));
    assert_eq!(e.field, "controller.u_min");
    let e = err(&with_line(CASE2, "b_m", "b_m = 0.0"));
    assert_eq!(e.field, "observer.b_m");
    let e = err(&with_line(CASE2, "tau_t1", "tau_t1 = -0.001"));
    assert_eq!(e.field, "controller.tau_t1");
    let text = CASE2.replace("start = \"bumpless\"", "start = \"bumpless\"\nbeta2 = 1.5");
    assert_eq!(err(&text).field, "controller.beta2");
    let text = CASE2.replace("start = \"bumpless\"", "start = \"sometimes\"");
    assert!(err(&text).to_string().contains("unknown variant"));
}

#[test]
fn simulation_and_sensor_errors() {
    let e = err(&with_line(CASE2, "output_dt", "output_dt = 0.0"));
    assert_eq!(e.field, "simulation.output_dt");
    let e = err(&with_line(CASE2, "rtol", "rtol = nan"));
    assert_eq!(e.field, "simulation.rtol");
    let text = format!("{CASE2}\n[sensor]\nnoise_std = 0.001\n");
    assert_eq!(err(&text).field, "sensor.noise_std");
    let text = CASE2.replace("atol = 1e-12", "atol = 1e-12\nsample_time = 20.0");
    assert_eq!(err(&text).field, "simulation.sample_time");
}

#[test]
fn open_loop_input_must_be_within_limits() {
    let e = err(&with_line(CASE1, "u", "u = 0.5"));
    assert_eq!(e.field, "open_loop.u");
    assert!(e.message.contains("0.5"), "{e}");
}

#[test]
fn file_errors_carry_the_file_name() {
    let e = Scenario::load(std::path::Path::new("/nonexistent/x.toml")).unwrap_err();
    assert!(e.to_string().starts_with("/nonexistent/x.toml: "), "{e}");
}

/// Wrong types inside tagged tables (the plant, the command, a signal) name the whole dotted path
/// and the value, not the table header.
#[test]
fn wrong_types_inside_tagged_tables_name_the_field() {
    for (key, line, field, value) in [
        ("tau_v", "tau_v = \"0.1\"", "plant.tau_v", "\"0.1\""),
        ("k_w", "k_w = \"x\"", "command.ph.k_w", "\"x\""),
        ("t_end", "t_end = \"10\"", "command.a_tot.t_end", "\"10\""),
        (
            "delta_1a",
            "delta_1a = { kind = \"sine\", amplitude = \"a\", period = 1.0 }",
            "plant.delta_1a.amplitude",
            "\"a\"",
        ),
    ] {
        let e = err(&with_line(CASE2, key, line));
        assert_eq!(e.field, field, "{e}");
        assert!(e.message.contains(value), "the value is named: {e}");
        assert!(
            !e.message.contains("line 6"),
            "no misleading table-header line: {e}"
        );
    }
}

/// Unknown keys are errors in every variant of a tagged table, unit variants included.
#[test]
fn unknown_keys_in_tagged_tables_are_errors() {
    let e = err(&with_line(
        CASE2,
        "delta_1a",
        "delta_1a = { kind = \"zero\", value = 0.5 }",
    ));
    assert_eq!(e.field, "plant.delta_1a", "{e}");
    let e = err(&CASE2.replace("k_w = 1.0e-14", "k_w = 1.0e-14\nk_x = 1.0"));
    assert_eq!(e.field, "command.ph.k_x", "{e}");
    assert!(e.message.contains("unknown field"), "{e}");
    let e = err(&with_line(
        CASE2,
        "delta_1a",
        "delta_1a = { kind = \"bogus\" }",
    ));
    assert_eq!(e.field, "plant.delta_1a.kind", "{e}");
    assert!(e.message.contains("bogus"), "{e}");
}

/// Validation errors of nested tables carry their full path.
#[test]
fn nested_validation_errors_carry_the_full_path() {
    let e = err(&with_line(CASE2, "k_w", "k_w = -1.0"));
    assert_eq!(e.field, "command.ph.k_w", "{e}");
    let e = err(&with_line(CASE2, "t_end", "t_end = 1.0"));
    assert_eq!(e.field, "command.a_tot.t_end", "{e}");
}

/// Values that are finite and positive but break the law's arithmetic (issue: `k_c2 = 1e308`
/// ran to the end with `u_nc = inf` on every row; `tau_t1 = 1e308` was reported as
/// `max_substep`): the scenario is rejected naming the user's field.
#[test]
fn absurd_magnitudes_are_rejected_naming_the_field() {
    for (key, line) in [
        ("k_c2", "k_c2 = 1e308"),
        ("tau_t1", "tau_t1 = 1e308"),
        ("eps", "eps = 5e-324"),
        ("a_2", "a_2 = 5e-324"),
        ("b_m", "b_m = 5e-324"),
        ("k_o", "k_o = 1.7976931348623157e308"),
        ("k_f", "k_f = 1.7976931348623157e308"),
    ] {
        let e = err(&with_line(CASE2, key, line));
        let s = e.to_string();
        assert!(s.contains(key) && s.contains("magnitude"), "{key}: {s}");
        assert!(!s.contains("max_substep"), "{s}");
    }
}
