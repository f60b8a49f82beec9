//! Plants written as expressions: the shipped twins reproduce the built-in plants, every
//! documented error is reported with its field and position, expressions evaluate like the
//! Rust they stand for, and the declared switches of `step` and `square` bound segments.

// Test code: its helpers fail by panicking, and it may print what it measured.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
#![allow(clippy::print_stdout, clippy::print_stderr)]

use std::path::Path;

use dzctl_sim::expr::{Compiled, NameError, Resolver, Symbol};
use dzctl_sim::record::Trace;
use dzctl_sim::run::{run, RunSummary};
use dzctl_sim::scenario::{Scenario, ScenarioError};
use proptest::prelude::*;

fn scenario_file(name: &str) -> String {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenarios")
        .join(name);
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn load(name: &str) -> Scenario {
    Scenario::from_toml_str(&scenario_file(name)).unwrap_or_else(|e| panic!("{name}: {e}"))
}

fn trace_of(sc: &Scenario) -> (Trace, RunSummary) {
    let mut tr = Trace::new(1);
    let s = run(sc, &mut tr).unwrap_or_else(|e| panic!("{}: {e}", sc.name()));
    (tr, s)
}

/// Every column of `a` equals the same-named column of `b` to `rel` relative.
fn assert_same_columns(a: &Trace, b: &Trace, rel: f64, what: &str) {
    assert_eq!(a.names, b.names, "{what}: column names");
    assert_eq!(a.len(), b.len(), "{what}: rows");
    for (name, (ca, cb)) in a.names.iter().zip(a.columns.iter().zip(&b.columns)) {
        for (i, (p, q)) in ca.iter().zip(cb).enumerate() {
            let ok = (p - q).abs() <= rel * p.abs().max(q.abs()) || (p.is_nan() && q.is_nan());
            assert!(ok, "{what}: column {name} row {i}: {p} vs {q}");
        }
    }
}

fn twin(builtin: &str, expression: &str, sample_time: Option<f64>) {
    let mut a = load(builtin);
    let mut b = load(expression);
    if let Some(ts) = sample_time {
        a = a.with_sample_time(ts).unwrap();
        b = b.with_sample_time(ts).unwrap();
    }
    let (ta, sa) = trace_of(&a);
    let (tb, sb) = trace_of(&b);
    assert!(ta.len() > 1000, "{builtin}: {} rows", ta.len());
    assert_same_columns(&ta, &tb, 1e-10, expression);
    assert_eq!(sa.segments, sb.segments, "{expression}: segments");
    assert_eq!(a.plant().units(), b.plant().units());
}

#[test]
fn expression_reactor_reproduces_case2_continuous() {
    twin("paper-case2.toml", "expression-reactor-case2.toml", None);
}

#[test]
fn expression_reactor_reproduces_case2_sampled() {
    twin(
        "paper-case2.toml",
        "expression-reactor-case2.toml",
        Some(0.002),
    );
}

#[test]
fn expression_msd_reproduces_the_builtin_continuous() {
    twin(
        "mass-spring-damper.toml",
        "expression-mass-spring-damper.toml",
        None,
    );
}

#[test]
fn expression_msd_reproduces_the_builtin_sampled() {
    twin(
        "mass-spring-damper.toml",
        "expression-mass-spring-damper.toml",
        Some(0.01),
    );
}

/// Every shipped expression scenario runs to the horizon with the paper controller, finite
/// and within the input limits.
#[test]
fn shipped_expression_scenarios_run() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios");
    let mut n = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        let text = std::fs::read_to_string(&path).unwrap();
        if !text.contains("kind = \"expression\"") {
            continue;
        }
        let sc = Scenario::load(&path).unwrap_or_else(|e| panic!("{e}"));
        let (tr, _) = trace_of(&sc);
        let t = tr.column("t").unwrap();
        assert!((t[t.len() - 1] - sc.simulation().horizon).abs() < 1e-9);
        let (lo, hi) = (sc.params().u_min, sc.params().u_max);
        for &u in tr.column("u").unwrap() {
            assert!(
                u.is_finite() && u >= lo && u <= hi,
                "{}: u = {u}",
                path.display()
            );
        }
        for c in &tr.columns {
            assert!(c.iter().all(|v| v.is_finite()), "{}", path.display());
        }
        n += 1;
    }
    assert!(n >= 4, "only {n} expression scenarios shipped");
}

// ---------------------------------------------------------------- errors

const MSD: &str = r#"
name = "e"
[plant]
kind = "expression"
parameters = { m = 1.0, k = 2.0, c = 0.8 }
states = ["x1", "x2"]
x0 = [0.0, 0.0]
rhs = ["x2", "(-k*x1 - c*x2 + u + 0.2*sin(1.3*t))/m"]
[plant.known]
f_1a = "-1"
f_1b = "0"
f_2c = "0"
[observer]
eps = 0.01
k_o = 5.0
a_2 = 2.0
gamma_a = 10.0
gamma_b = 10.0
b_m = 1.0
[controller]
k_c1 = 1.0
k_c2 = 2.0
tau_t1 = 0.01
k_f = 0.05
a_m = 2.0
u_min = -10.0
u_max = 10.0
[command]
kind = "steps"
initial = 0.5
[simulation]
horizon = 4.0
output_dt = 0.01
"#;

fn with(from: &str, to: &str) -> String {
    assert!(MSD.contains(from), "{from}");
    MSD.replacen(from, to, 1)
}

fn err(text: &str) -> ScenarioError {
    match Scenario::from_toml_str(text) {
        Ok(_) => panic!("accepted:\n{text}"),
        Err(e) => e,
    }
}

fn assert_err(text: &str, field: &str, needles: &[&str]) {
    let e = err(text);
    assert_eq!(e.field, field, "{e}");
    for n in needles {
        assert!(e.message.contains(n), "`{n}` not in: {e}");
    }
}

#[test]
fn the_base_file_is_valid() {
    Scenario::from_toml_str(MSD).unwrap();
}

#[test]
fn unknown_name_names_field_column_and_expression() {
    assert_err(
        &with("(-k*x1", "(-kk*x1"),
        "plant.rhs[1]",
        &["column 3", "`kk`", "(-kk*x1", "x1, x2, c, k, m"],
    );
    assert_err(
        &with("f_1b = \"0\"", "f_1b = \"sin(w*t)\""),
        "plant.known.f_1b",
        &["column 5", "`w`"],
    );
}

#[test]
fn known_terms_may_not_use_x2_u_or_unmeasured_states() {
    assert_err(
        &with("f_1a = \"-1\"", "f_1a = \"-1 + 0*x2\""),
        "plant.known.f_1a",
        &["column 8", "x2", "unknown state"],
    );
    assert_err(
        &with("f_2c = \"0\"", "f_2c = \"u\""),
        "plant.known.f_2c",
        &["column 1", "input"],
    );
    let three = with(
        "states = [\"x1\", \"x2\"]",
        "states = [\"x1\", \"x2\", \"v\"]",
    )
    .replace("x0 = [0.0, 0.0]", "x0 = [0.0, 0.0, 1.0]")
    .replace("rhs = [\"x2\",", "rhs = [\"x2\", \"0\",")
    .replace("f_1b = \"0\"", "f_1b = \"v\"");
    // rhs order: x1' = x2, x2' = 0, v' = the spring equation; fine for this check
    assert_err(&three, "plant.known.f_1b", &["`v` is not measured"]);
    let measured = three.replace("[plant.known]", "measured = [\"v\"]\n[plant.known]");
    Scenario::from_toml_str(&measured).unwrap();
    assert_err(
        &three.replace("[plant.known]", "measured = [\"x2\"]\n[plant.known]"),
        "plant.measured[0]",
        &["x2", "never measured"],
    );
}

#[test]
fn wrong_counts_are_errors() {
    assert_err(
        &with("x0 = [0.0, 0.0]", "x0 = [0.0]"),
        "plant.x0",
        &["1 entries", "states has 2"],
    );
    assert_err(
        &with("rhs = [\"x2\", ", "rhs = ["),
        "plant.rhs",
        &["1 entries", "states has 2"],
    );
    assert_err(
        &with("states = [\"x1\", \"x2\"]", "states = [\"x1\"]"),
        "plant.states",
        &["at least 2"],
    );
    let names: Vec<String> = (1..=17).map(|i| format!("\"s{i}\"")).collect();
    let x0 = vec!["0.0"; 17].join(", ");
    let rhs = vec!["\"0\""; 17].join(", ");
    let big = with(
        "states = [\"x1\", \"x2\"]",
        &format!("states = [{}]", names.join(", ")),
    )
    .replace("x0 = [0.0, 0.0]", &format!("x0 = [{x0}]"))
    .replace(
        "rhs = [\"x2\", \"(-k*x1 - c*x2 + u + 0.2*sin(1.3*t))/m\"]",
        &format!("rhs = [{rhs}]"),
    );
    assert_err(&big, "plant.states", &["17 states", "at most 16"]);
}

#[test]
fn non_finite_at_t0_is_an_error() {
    assert_err(
        &with("rhs = [\"x2\",", "rhs = [\"1/x1\","),
        "plant.rhs[0]",
        &["1/x1", "inf", "t = 0"],
    );
    assert_err(
        &with("f_1a = \"-1\"", "f_1a = \"ln(x1)\""),
        "plant.known.f_1a",
        &["ln(x1)", "-inf"],
    );
}

#[test]
fn switches_must_be_affine_in_t() {
    assert_err(
        &with("0.2*sin(1.3*t)", "step(t*t - 1)"),
        "plant.rhs[1]",
        &["column 21", "step() argument must be affine in t"],
    );
    assert_err(
        &with("0.2*sin(1.3*t)", "square(t, 1 + x1)"),
        "plant.rhs[1]",
        &["square() period must be a constant"],
    );
    // a switch driven by a state is allowed (no declared time)
    Scenario::from_toml_str(&with("0.2*sin(1.3*t)", "0.1*sign(x2)")).unwrap();
}

#[test]
fn syntax_errors_have_positions() {
    assert_err(
        &with("(-k*x1 - c*x2", "(-k*x1 - - * c*x2"),
        "plant.rhs[1]",
        &["column 12"],
    );
    assert_err(
        &with("0.2*sin(1.3*t)", "min(t)"),
        "plant.rhs[1]",
        &["min() takes 2 arguments"],
    );
    assert_err(
        &with(
            "parameters = { m = 1.0,",
            "parameters = { sin = 3.0, m = 1.0,",
        ),
        "plant.parameters.sin",
        &["reserved"],
    );
}

#[test]
fn unknown_fields_and_file_names_are_reported() {
    let e = err(&with("x0 = [0.0, 0.0]", "x0 = [0.0, 0.0]\nstate = 1"));
    assert!(e.message.contains("unknown field `state`"), "{e}");
    let dir = std::env::temp_dir().join(format!("dzctl-expr-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("bad.toml");
    std::fs::write(&path, with("(-k*x1", "(-kk*x1")).unwrap();
    let e = Scenario::load(&path).unwrap_err();
    let shown = e.to_string();
    assert!(
        shown.starts_with(&format!("{}: plant.rhs[1]: column 3", path.display())),
        "{shown}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn too_many_square_switches_are_rejected() {
    let e = err(&with("0.2*sin(1.3*t)", "square(t, 1e-6)"));
    assert_eq!(e.field, "plant");
    assert!(e.message.contains("discontinuities"), "{e}");
}

/// A plant may record any number of extra columns: 40 outputs (and two further states) are
/// all recorded, each with its own value, continuous and sampled (there used to be a cap of
/// 16, and a run kept only the first 16 of a plant's columns).
#[test]
fn any_number_of_recorded_columns() {
    let outputs: Vec<String> = (0..40)
        .map(|i| format!("o{i:02} = \"{i}*x1 + w\""))
        .collect();
    let text = with(
        "states = [\"x1\", \"x2\"]",
        "states = [\"x1\", \"x2\", \"w\", \"z\"]",
    )
    .replacen("x0 = [0.0, 0.0]", "x0 = [0.0, 0.0, 1.0, 2.0]", 1)
    .replacen(
        "rhs = [\"x2\", \"(-k*x1 - c*x2 + u + 0.2*sin(1.3*t))/m\"]",
        &format!(
            "rhs = [\"x2\", \"(-k*x1 - c*x2 + u + 0.2*sin(1.3*t))/m\", \"-w\", \"0\"]\n\
             outputs = {{ {} }}",
            outputs.join(", ")
        ),
        1,
    );
    let base = Scenario::from_toml_str(&text).unwrap_or_else(|e| panic!("{e}"));
    let names = base.plant().extra_names();
    assert_eq!(names.len(), 42, "{names:?}");
    for sc in [base.clone(), base.with_sample_time(0.01).unwrap()] {
        let (tr, _) = trace_of(&sc);
        assert_eq!(tr.names.len(), dzctl_sim::record::PAPER_COLUMNS.len() + 42);
        let x1 = tr.column("x1").unwrap();
        let w = tr.column("w").unwrap();
        assert!(tr.column("z").unwrap().iter().all(|&z| z == 2.0));
        // w = e^{-t}: a live state, not a copy of its initial value
        let t = tr.column("t").unwrap();
        let last = t.len() - 1;
        assert!((w[last] - (-t[last]).exp()).abs() < 1e-3, "{}", w[last]);
        for i in [0usize, 17, 39] {
            let col = tr.column(&format!("o{i:02}")).unwrap();
            for (k, ((&o, &a), &b)) in col.iter().zip(x1).zip(w).enumerate() {
                let want = f64::from(u32::try_from(i).unwrap()) * a + b;
                assert!(
                    (o - want).abs() <= 1e-12 * want.abs().max(1.0),
                    "o{i:02} row {k}: {o} vs {want}"
                );
            }
        }
    }
}

// ---------------------------------------------------------------- switches

/// A further state `w` integrates a square wave of period 2 (a triangle wave, closed form
/// `w = s` for `s = t mod 2 < 1`, `2 − s` after) and the force has a step at t = 1.25. The
/// run stops at every switch (segment count), a row lies on each switch, and `w` is exact to
/// round-off: an integrator stepping across a kink of `w` would be off by far more.
#[test]
fn square_and_step_switches_bound_segments() {
    let text = with(
        "states = [\"x1\", \"x2\"]",
        "states = [\"x1\", \"x2\", \"w\"]",
    )
    .replace("x0 = [0.0, 0.0]", "x0 = [0.0, 0.0, 0.0]")
    .replace(
        "0.2*sin(1.3*t))/m\"]",
        "0.2*step(t - 1.25))/m\", \"square(t, 2)\"]",
    )
    .replace("output_dt = 0.01", "output_dt = 0.25");
    let sc = Scenario::from_toml_str(&text).unwrap();
    let mut bp = sc.plant().breakpoints(4.0);
    bp.sort_by(f64::total_cmp);
    assert_eq!(bp, vec![0.0, 1.0, 1.25, 2.0, 3.0, 4.0]);
    let (tr, s) = trace_of(&sc);
    // segments [0,1], [1,1.25], [1.25,2], [2,3], [3,4]
    assert_eq!(s.segments, 5);
    let t = tr.column("t").unwrap();
    let w = tr.column("w").unwrap();
    for k in [1.0, 1.25, 2.0, 3.0] {
        assert!(t.contains(&k), "no row at {k}");
    }
    for (&ti, &wi) in t.iter().zip(w) {
        let s = ti % 2.0;
        let exact = if s < 1.0 { s } else { 2.0 - s };
        assert!((wi - exact).abs() < 1e-9, "w({ti}) = {wi}, exact {exact}");
    }
}

/// A built-in plant with a `square` signal and the same plant written with `square()` run
/// alike (same breakpoints, same values): the signal kinds and the expression function agree.
#[test]
fn square_and_step_signals_match_the_expression_functions() {
    let builtin = scenario_file("mass-spring-damper.toml").replace(
        "disturbance = { kind = \"sine\", amplitude = 0.2, period = 5.0 }",
        "disturbance = { kind = \"square\", amplitude = 0.2, period = 3.0, delay = 0.5 }",
    );
    let expression = scenario_file("expression-mass-spring-damper.toml")
        .replace("0.2*sin(2*pi*t/5)", "0.2*square(t - 0.5, 3)");
    let a = Scenario::from_toml_str(&builtin).unwrap();
    let b = Scenario::from_toml_str(&expression).unwrap();
    let mut ba = a.plant().breakpoints(12.0);
    let mut bb = b.plant().breakpoints(12.0);
    ba.sort_by(f64::total_cmp);
    bb.sort_by(f64::total_cmp);
    assert_eq!(ba.len(), 8, "{ba:?}");
    for (p, q) in ba.iter().zip(&bb) {
        assert!((p - q).abs() < 1e-12, "{ba:?} vs {bb:?}");
    }
    let (ta, sa) = trace_of(&a);
    let (tb, sb) = trace_of(&b);
    assert_eq!(sa.segments, sb.segments);
    assert_eq!(
        sa.segments,
        8 + 2 + 1,
        "switches, command steps, the last segment"
    );
    assert_same_columns(&ta, &tb, 1e-9, "square");

    let builtin = scenario_file("mass-spring-damper.toml").replace(
        "disturbance = { kind = \"sine\", amplitude = 0.2, period = 5.0 }",
        "disturbance = { kind = \"step\", time = 3.3, from = -0.1, to = 0.4 }",
    );
    let expression = scenario_file("expression-mass-spring-damper.toml")
        .replace("0.2*sin(2*pi*t/5)", "(-0.1 + 0.5*step(t - 3.3))");
    let (ta, _) = trace_of(&Scenario::from_toml_str(&builtin).unwrap());
    let (tb, _) = trace_of(&Scenario::from_toml_str(&expression).unwrap());
    assert_same_columns(&ta, &tb, 1e-9, "step");
}

// ---------------------------------------------------------------- reactor v_m = "plant"

/// With `v_m = "plant"` the controller's −f_1a is `(C_im − C_b)/v(t)` with the integrated
/// volume at every row (eq. 100 with `v_m = v`); with `volume = "constant"` it is the run
/// with `v_m = v0`.
#[test]
fn reactor_known_volume_from_the_plant() {
    let base = scenario_file("paper-case2.toml");
    let sc = Scenario::from_toml_str(&base.replace(
        "volume = \"integrated\"",
        "volume = \"integrated\"\nv_m = \"plant\"",
    ))
    .unwrap();
    let (tr, _) = trace_of(&sc);
    let v = tr.column("v").unwrap();
    assert!(v[v.len() - 1] > v[0] * 1.001, "the volume grows");
    // δ1 = dx1/dt − (−f_1a x2) with dx1/dt = (C_bi − x1) x2/v (98a) and
    // −f_1a x2 = (C_im − x1) x2/v_m (100): with v_m = v it is (C_bi − C_im) x2/v exactly
    let residual = |tr: &Trace| {
        let (x2, v, c_bi, d1) = (
            tr.column("x2").unwrap(),
            tr.column("v").unwrap(),
            tr.column("c_bi").unwrap(),
            tr.column("delta1").unwrap(),
        );
        (0..x2.len())
            .map(|i| (d1[i] - (c_bi[i] - 3.0) * x2[i] / v[i]).abs())
            .fold(0.0, f64::max)
    };
    assert!(residual(&tr) < 1e-15, "{}", residual(&tr));
    let (fixed, _) = trace_of(&Scenario::from_toml_str(&base).unwrap());
    assert!(
        residual(&fixed) > 1e-7,
        "v_m = v0 differs: {}",
        residual(&fixed)
    );
    let constant = |vm: &str| {
        let text = base.replace(
            "volume = \"integrated\"",
            &format!("volume = \"constant\"\nv_m = {vm}"),
        );
        trace_of(&Scenario::from_toml_str(&text).unwrap()).0
    };
    assert_same_columns(
        &constant("\"plant\""),
        &constant("2.0"),
        0.0,
        "v_m constant",
    );
    let e = err(&base.replace("volume = \"integrated\"", "v_m = \"plnt\""));
    assert!(e.message.contains("\"plant\""), "{e}");
}

// ---------------------------------------------------------------- properties

/// A random expression over t and x with its Rust value.
#[derive(Clone, Debug)]
enum E {
    Num(f64),
    T,
    X,
    Neg(Box<E>),
    Add(Box<E>, Box<E>),
    Sub(Box<E>, Box<E>),
    Mul(Box<E>, Box<E>),
    Div(Box<E>, Box<E>),
    Sin(Box<E>),
    Tanh(Box<E>),
    Min(Box<E>, Box<E>),
    PowI(Box<E>, i32),
}

impl E {
    fn text(&self) -> String {
        match self {
            E::Num(v) => format!("{v:?}"),
            E::T => "t".into(),
            E::X => "x".into(),
            E::Neg(a) => format!("-({})", a.text()),
            E::Add(a, b) => format!("{} + ({})", a.text(), b.text()),
            E::Sub(a, b) => format!("{} - ({})", a.text(), b.text()),
            E::Mul(a, b) => format!("({})*({})", a.text(), b.text()),
            E::Div(a, b) => format!("({})/({})", a.text(), b.text()),
            E::Sin(a) => format!("sin({})", a.text()),
            E::Tanh(a) => format!("tanh({})", a.text()),
            E::Min(a, b) => format!("min({}, {})", a.text(), b.text()),
            E::PowI(a, k) => format!("({})^{k}", a.text()),
        }
    }
    fn eval(&self, t: f64, x: f64) -> f64 {
        match self {
            E::Num(v) => *v,
            E::T => t,
            E::X => x,
            E::Neg(a) => -a.eval(t, x),
            E::Add(a, b) => a.eval(t, x) + b.eval(t, x),
            E::Sub(a, b) => a.eval(t, x) - b.eval(t, x),
            E::Mul(a, b) => a.eval(t, x) * b.eval(t, x),
            E::Div(a, b) => a.eval(t, x) / b.eval(t, x),
            E::Sin(a) => a.eval(t, x).sin(),
            E::Tanh(a) => a.eval(t, x).tanh(),
            E::Min(a, b) => a.eval(t, x).min(b.eval(t, x)),
            E::PowI(a, k) => a.eval(t, x).powi(*k),
        }
    }
}

fn expr_strategy() -> impl Strategy<Value = E> {
    let leaf = prop_oneof![(-10.0f64..10.0).prop_map(E::Num), Just(E::T), Just(E::X),];
    leaf.prop_recursive(5, 40, 2, |inner| {
        prop_oneof![
            inner.clone().prop_map(|a| E::Neg(Box::new(a))),
            (inner.clone(), inner.clone()).prop_map(|(a, b)| E::Add(Box::new(a), Box::new(b))),
            (inner.clone(), inner.clone()).prop_map(|(a, b)| E::Sub(Box::new(a), Box::new(b))),
            (inner.clone(), inner.clone()).prop_map(|(a, b)| E::Mul(Box::new(a), Box::new(b))),
            (inner.clone(), inner.clone()).prop_map(|(a, b)| E::Div(Box::new(a), Box::new(b))),
            inner.clone().prop_map(|a| E::Sin(Box::new(a))),
            inner.clone().prop_map(|a| E::Tanh(Box::new(a))),
            (inner.clone(), inner.clone()).prop_map(|(a, b)| E::Min(Box::new(a), Box::new(b))),
            (inner, 0i32..4).prop_map(|(a, k)| E::PowI(Box::new(a), k)),
        ]
    })
}

struct Tx;
impl Resolver for Tx {
    fn resolve(&self, name: &str) -> Result<Symbol, NameError> {
        match name {
            "t" => Ok(Symbol::Var(0)),
            "x" => Ok(Symbol::Var(1)),
            _ => Err(NameError::Unknown {
                name: name.into(),
                known: "t, x".into(),
            }),
        }
    }
    fn time_slot(&self) -> Option<usize> {
        None
    }
}

proptest! {
    /// Parsing the printed expression and evaluating it gives the Rust value bit for bit
    /// (same operations in the same order, constants folded exactly).
    #[test]
    fn compiled_matches_rust(e in expr_strategy(), t in -5.0f64..5.0, x in -5.0f64..5.0) {
        let c = Compiled::new(&e.text(), &Tx).unwrap();
        let got = c.eval(&[t, x]);
        let want = e.eval(t, x);
        prop_assert!(got.to_bits() == want.to_bits() || (got.is_nan() && want.is_nan()),
            "{}: {} vs {}", e.text(), got, want);
    }

    /// Precedence: `a - b*c^2/d` as written without parentheses.
    #[test]
    fn precedence_matches_rust(a in -9.0f64..9.0, b in -9.0f64..9.0, c in -9.0f64..9.0,
                               d in 0.5f64..9.0) {
        let text = format!("{a:?} - {b:?}*x^2/{d:?} + -x^3 - -{c:?}");
        let got = Compiled::new(&text, &Tx).unwrap().eval(&[0.0, c]);
        let want = a - b * c.powi(2) / d + -(c.powi(3)) + c;
        prop_assert!((got - want).abs() <= 1e-12 * (1.0 + want.abs()), "{text}: {got} vs {want}");
    }
}
