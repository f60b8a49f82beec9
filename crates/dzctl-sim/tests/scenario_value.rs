//! Scenarios given as value trees (what a Python dict becomes) equal their files, and bad keys
//! are named by their dotted path.

// Test code: its helpers fail by panicking, and it may print what it measured.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
#![allow(clippy::print_stdout, clippy::print_stderr)]

use dzctl_sim::scenario::Scenario;

const CASE2: &str = include_str!("../../../scenarios/paper-case2.toml");

fn tree() -> toml::Value {
    toml::from_str(CASE2).unwrap()
}

fn set(v: &mut toml::Value, section: &str, key: &str, x: toml::Value) {
    v[section].as_table_mut().unwrap().insert(key.into(), x);
}

#[test]
fn value_tree_equals_the_file() {
    let a = Scenario::from_toml_str(CASE2).unwrap();
    let b = Scenario::from_value(tree()).unwrap();
    assert_eq!(a, b);
}

#[test]
fn integers_are_accepted_for_reals() {
    // A Python dict written by hand has `horizon = 12`, not `12.0`.
    let mut v = tree();
    set(&mut v, "simulation", "horizon", toml::Value::Integer(12));
    let b = Scenario::from_value(v).unwrap();
    assert_eq!(b.simulation().horizon, 12.0);
}

#[test]
fn wrong_type_names_the_dotted_field() {
    let mut v = tree();
    set(
        &mut v,
        "observer",
        "eps",
        toml::Value::String("small".into()),
    );
    let e = Scenario::from_value(v).unwrap_err();
    assert_eq!(e.field, "observer.eps");
    assert!(e.message.contains("invalid type"), "{}", e.message);
    assert!(!e.message.contains('\n'), "one line: {:?}", e.message);
}

#[test]
fn array_entries_are_named_with_their_index() {
    let mut v = tree();
    set(
        &mut v,
        "observer",
        "theta_hat0",
        toml::Value::Array(vec![toml::Value::Float(0.0), toml::Value::Boolean(true)]),
    );
    let e = Scenario::from_value(v).unwrap_err();
    assert_eq!(e.field, "observer.theta_hat0[1]");
}

#[test]
fn unknown_key_is_named_by_its_path() {
    let mut v = tree();
    set(&mut v, "observer", "k_0", toml::Value::Float(0.3));
    let e = Scenario::from_value(v).unwrap_err();
    assert_eq!(e.field, "observer.k_0");
    assert!(e.message.contains("unknown field `k_0`"), "{}", e.message);
}

#[test]
fn invalid_values_are_named_as_for_files() {
    let mut v = tree();
    set(&mut v, "observer", "eps", toml::Value::Float(-1.0));
    let from_tree = Scenario::from_value(v).unwrap_err();
    let from_text =
        Scenario::from_toml_str(&CASE2.replace("eps = 0.003", "eps = -1.0")).unwrap_err();
    assert_eq!(from_tree, from_text);
    assert_eq!(from_tree.field, "observer.eps");
}

#[test]
fn a_non_table_is_rejected() {
    let e = Scenario::from_value(toml::Value::Float(1.0)).unwrap_err();
    assert!(e.message.contains("table"), "{}", e.message);
}

#[test]
fn keys_inside_tagged_tables_are_named_by_their_full_path() {
    let mut v = tree();
    set(&mut v, "plant", "tau_vv", toml::Value::Float(1.0));
    let e = Scenario::from_value(v).unwrap_err();
    assert_eq!(e.field, "plant.tau_vv");
    assert!(e.message.contains("unknown field"), "{}", e.message);
    assert!(!e.message.contains('\n'), "one line: {:?}", e.message);
}
