//! The metrics behind the claims report, on synthetic signals with known answers.

// Test code: its helpers fail by panicking.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use dzctl_core::Signals;
use dzctl_sim::controller::paper::{self, PaperController};
use dzctl_sim::metrics::{Metrics, MetricsAccumulator, MetricsConfig};
use dzctl_sim::record::{Columns, CsvSink, Row, Sink, Trace, TraceError, PAPER_COLUMNS};
use dzctl_sim::scenario::Scenario;
use std::f64::consts::PI;

/// The columns of a run of the paper's controller on the reactor (extras v, c_bi).
fn paper_columns() -> Columns {
    let sc = Scenario::from_toml_str(include_str!("../../../scenarios/paper-case2.toml")).unwrap();
    Columns::new(sc.plant(), &PaperController::new(&sc))
}

fn zero_signals() -> Signals {
    Signals {
        x1: 0.0,
        x1_hat: 0.0,
        x2_hat: 0.0,
        theta_hat: [0.0; 2],
        x1_bar: 0.0,
        f_v1: 0.0,
        sat_x1: 0.0,
        y_d: 0.0,
        yd_dot: 0.0,
        e1: 0.0,
        sat_e1: 0.0,
        t1: 0.0,
        t1f: 0.0,
        x2df: 0.0,
        dx2df: 0.0,
        e2: 0.0,
        u_nc: 0.0,
        u: 0.0,
        f1a_clamped: false,
        saturated: false,
    }
}

const CFG: MetricsConfig = MetricsConfig {
    eps: 0.01,
    a_2: 2.0,
    t_close: 1.0,
    settle_time: 1.0,
    u_min: 0.0,
    u_max: 1.0,
    chatter_amplitude: 0.01,
    horizon: 10.0,
    saturation_tolerance: 1e-9,
};

/// Feeds `n + 1` rows on [0, 10] built by `f(t) -> (plant x, signals, r, delta2)`.
fn feed(n: usize, f: impl Fn(f64) -> ([f64; 2], Signals, f64, f64)) -> Metrics {
    let mut acc = MetricsAccumulator::new(CFG);
    acc.begin(&paper_columns());
    for k in 0..=n {
        let t = 10.0 * k as f64 / n as f64;
        let (x, sig, r, delta2) = f(t);
        acc.record(&Row {
            t,
            x: &x,
            core: paper::core(&sig),
            own: &paper::own_values(&sig),
            r,
            delta1: 0.0,
            delta2,
            neg_f1a: 1.5 - 0.01 * t,
            extras: &[],
            closed: t >= CFG.t_close,
            faults: 0,
            faulty: false,
        });
    }
    acc.finish()
}

#[test]
fn tracking_error_figures_of_a_sine() {
    // e1 = 0.02 sin(2π t): |e1| > ε = 0.01 for 2/3 of each period; ∫|e1| over 9 periods = 9·0.04/π.
    let m = feed(90_000, |t| {
        let mut s = zero_signals();
        s.e1 = 0.02 * (2.0 * PI * t).sin();
        ([0.0, 0.0], s, 0.0, 0.0)
    });
    assert!((m.max_abs_e1_closed - 0.02).abs() < 1e-6);
    assert!((m.max_abs_e1_settled - 0.02).abs() < 1e-6);
    assert!(
        (m.e1_outside_fraction - 2.0 / 3.0).abs() < 1e-3,
        "{}",
        m.e1_outside_fraction
    );
    assert!((m.iae_e1 - 9.0 * 0.04 / PI).abs() < 1e-5, "{}", m.iae_e1);
    assert!(m.e1_last_outside > 9.5);
    // x1 = 0 and y_d = 0: no tracking error beyond e1's
    assert_eq!(m.max_abs_tracking_settled, 0.0);
    assert!((m.neg_f1a_range[0] - 1.4).abs() < 1e-12 && (m.neg_f1a_range[1] - 1.5).abs() < 1e-12);
}

#[test]
fn observer_errors_and_theorem1_set() {
    // x̄1 = 0.005 + 0.01·[t in (4,5)], x̄2 = 0.1 sin t, δ2/a2 ∈ [−0.2, 0.3]
    let m = feed(10_000, |t| {
        let mut s = zero_signals();
        s.x1_hat = 0.005 + if t > 4.0 && t < 5.0 { 0.01 } else { 0.0 };
        s.x2_hat = 0.1 * t.sin();
        let delta2 = CFG.a_2 * if t < 5.0 { -0.2 } else { 0.3 };
        ([0.0, 0.0], s, 0.0, delta2)
    });
    assert!((m.max_abs_x1_bar - 0.015).abs() < 1e-12);
    assert!(
        (m.x1_bar_outside_fraction - 0.1).abs() < 2e-3,
        "{}",
        m.x1_bar_outside_fraction
    );
    assert_eq!(m.delta2_over_a2, [-0.2, 0.3]);
    assert!((m.x2_bar_settled[0] + 0.1).abs() < 1e-6 && (m.x2_bar_settled[1] - 0.1).abs() < 1e-6);
}

#[test]
fn input_reversals_saturation_and_variation() {
    // u: triangle wave between 0.2 and 0.8 with period 1 in closed loop: 2 reversals per period;
    // total variation 1.2 per period; saturated while t in [3, 4) and [6, 6.5): 1.5/9 of the loop.
    let tri = |t: f64| {
        let p = t.fract();
        0.2 + 0.6 * if p < 0.5 { 2.0 * p } else { 2.0 - 2.0 * p }
    };
    let m = feed(100_000, |t| {
        let mut s = zero_signals();
        s.u = tri(t);
        let sat = (3.0..4.0).contains(&t) || (6.0..6.5).contains(&t);
        s.u_nc = if sat { 1.5 } else { s.u };
        ([0.0, 0.0], s, 0.0, 0.0)
    });
    // 9 periods in closed loop (t in [1, 10]): 18 extremes, the first one sets the direction.
    assert!((17..=18).contains(&m.u_reversals), "{}", m.u_reversals);
    assert!(
        (m.u_total_variation - 9.0 * 1.2).abs() < 1e-3,
        "{}",
        m.u_total_variation
    );
    assert!(
        (m.saturation_fraction - 1.5 / 9.0).abs() < 1e-3,
        "{}",
        m.saturation_fraction
    );
    assert_eq!(m.saturation_episodes, 2);
}

#[test]
fn small_noise_is_not_chattering() {
    // oscillation of 0.5% of the input range stays below the 1% reversal amplitude
    let m = feed(100_000, |t| {
        let mut s = zero_signals();
        s.u = 0.5 + 0.0025 * (50.0 * t).sin();
        ([0.0, 0.0], s, 0.0, 0.0)
    });
    assert_eq!(m.u_reversals, 0);
}

#[test]
fn theta_change_and_late_growth() {
    // θ̂1 rises linearly to 1 until t = 5, then stays: no late change; θ̂2 keeps rising.
    let m = feed(10_000, |t| {
        let mut s = zero_signals();
        s.theta_hat = [t.min(5.0) / 5.0, 0.1 * t];
        ([0.0, 0.0], s, 0.0, 0.0)
    });
    assert!((m.theta_change[0] - 1.0).abs() < 1e-12);
    assert!((m.theta_change[1] - 1.0).abs() < 1e-12);
    // θ̂2 grows 0.1·2.5 over the last quarter [7.5, 10]
    assert!(
        (m.theta_late_change - 0.25).abs() < 1e-3,
        "{}",
        m.theta_late_change
    );
}

#[test]
fn closure_and_command_range() {
    let m = feed(1000, |t| {
        let s = zero_signals();
        (
            [0.02 + t * 1e-3, 0.0],
            s,
            if t < 5.0 { 0.01 } else { 0.013 },
            0.0,
        )
    });
    assert!((m.x1_at_close - 0.021).abs() < 1e-12);
    assert_eq!(m.r_closed_range, [0.01, 0.013]);
}

#[test]
fn csv_round_trip() {
    let mut tr = Trace::new(1);
    tr.begin(&paper_columns());
    for k in 0..50 {
        let t = k as f64 * 0.1;
        let mut s = zero_signals();
        s.e1 = (t * 3.0).sin() * 1e-7;
        s.u = 1.0 / 3.0 + t;
        s.theta_hat = [f64::MIN_POSITIVE, -1e300];
        tr.record(&Row {
            t,
            x: &[t, -t],
            core: paper::core(&s),
            own: &paper::own_values(&s),
            r: 0.01,
            delta1: 1e-20,
            delta2: -2.5,
            neg_f1a: 1.5,
            extras: &[2.0 + t, 3.0],
            closed: k > 10,
            faults: 0,
            faulty: false,
        });
    }
    let dir = std::env::temp_dir().join(format!("dzctl-csv-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join("t.csv");
    tr.write_csv(&p).unwrap();
    let back = Trace::read_csv(&p).unwrap();
    assert_eq!(back.names, tr.names);
    // the streamed writer that `dzctl run` uses gives the same file
    let mut sink = CsvSink::create(&dir.join("s.csv")).unwrap();
    sink.begin(&paper_columns());
    for i in 0..tr.len() {
        let c = |n: &str| tr.column(n).unwrap()[i];
        let mut s = zero_signals();
        s.e1 = c("e1");
        s.u = c("u");
        s.theta_hat = [c("theta1"), c("theta2")];
        sink.record(&Row {
            t: c("t"),
            x: &[c("x1"), c("x2")],
            core: paper::core(&s),
            own: &paper::own_values(&s),
            r: c("r"),
            delta1: c("delta1"),
            delta2: c("delta2"),
            neg_f1a: 1.5,
            extras: &[c("v"), c("c_bi")],
            closed: c("closed") > 0.5,
            faults: 0,
            faulty: false,
        });
    }
    assert_eq!(sink.finish().unwrap(), tr.len());
    assert_eq!(
        std::fs::read_to_string(dir.join("s.csv")).unwrap(),
        std::fs::read_to_string(&p).unwrap()
    );
    assert_eq!(back.names[..21], PAPER_COLUMNS.map(String::from));
    assert_eq!(back.columns, tr.columns, "values round-trip exactly");
    // a corrupted cell is reported with row and column
    let text = std::fs::read_to_string(&p).unwrap().replacen("3e0", "x", 1);
    std::fs::write(&p, text).unwrap();
    let e = Trace::read_csv(&p).unwrap_err();
    assert!(matches!(&e, TraceError::Cell { row: 2, .. }), "{e:?}");
    let text = e.to_string();
    assert!(
        text.contains("row 2") && text.contains("not a number"),
        "{text}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Saturation is u_nc beyond a limit by more than the tolerance (a fraction of the input range):
/// round-off of the law at u_min = 0, as a long run of case 2 shows (u_nc ≈ −7.5e-13), is not.
#[test]
fn saturation_needs_more_than_round_off() {
    let m = feed(10_000, |_| {
        let mut s = zero_signals();
        s.u_nc = -7.5e-13;
        ([0.0, 0.0], s, 0.0, 0.0)
    });
    assert_eq!(m.saturation_fraction, 0.0);
    assert_eq!(m.saturation_episodes, 0);
    let m = feed(10_000, |_| {
        let mut s = zero_signals();
        s.u_nc = -1e-6;
        ([0.0, 0.0], s, 0.0, 0.0)
    });
    assert!(
        (m.saturation_fraction - 1.0).abs() < 1e-12,
        "{}",
        m.saturation_fraction
    );
}
