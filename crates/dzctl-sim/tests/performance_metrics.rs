//! The step and trajectory metrics of `dzctl_sim::performance` against closed forms (first- and
//! second-order step responses, integrals of e^{−t/τ}) and against python-control's `step_info`
//! on committed signals (tests/data/step_info_cases.json, made by tests/data/make_step_info.py).

use dzctl_sim::performance::{
    step_metrics, window_metrics, PerformanceErrorKind, StepConfig, WindowAccumulator, WindowConfig,
};
use serde::Deserialize;

fn grid(t_end: f64, n: usize) -> Vec<f64> {
    (0..=n).map(|i| t_end * i as f64 / n as f64).collect()
}

fn close(a: f64, b: f64, tol: f64, what: &str) {
    assert!((a - b).abs() <= tol, "{what}: {a} vs {b} (tol {tol})");
}

// ---------------------------------------------------------------------------------------------
// Closed forms
// ---------------------------------------------------------------------------------------------

/// First-order step 1 − e^{−t/τ}: rise (10–90 %) τ ln 9, settling (2 %) τ ln 50, no overshoot.
/// The definitions take sample instants, so they agree to one sample step.
#[test]
fn first_order_step() {
    let tau = 0.5;
    let h = 1e-4;
    let t = grid(10.0, 100_000);
    let y: Vec<f64> = t.iter().map(|&t| 1.0 - (-t / tau).exp()).collect();
    let r = vec![1.0; t.len()];
    let m = &step_metrics(&t, &y, &r, &[0.0], &StepConfig::default()).unwrap()[0];
    // the final value is the last sample, 1 − e^{−20}
    close(m.rise_time.unwrap(), tau * 9f64.ln(), 2.0 * h, "rise");
    close(
        m.settling_time.unwrap(),
        tau * 50f64.ln(),
        2.0 * h,
        "settling",
    );
    assert_eq!(m.overshoot_pct, Some(0.0));
    assert_eq!(m.undershoot_pct, Some(0.0));
    close(m.steady_state_error.unwrap(), (-20f64).exp(), 1e-15, "e_ss");
    // a 5 % band settles at τ ln 20
    let cfg = StepConfig {
        settling_band: 0.05,
        ..StepConfig::default()
    };
    let m5 = &step_metrics(&t, &y, &r, &[0.0], &cfg).unwrap()[0];
    close(
        m5.settling_time.unwrap(),
        tau * 20f64.ln(),
        2.0 * h,
        "settling 5 %",
    );
}

/// Second-order underdamped step: overshoot exp(−ζπ/√(1−ζ²)), peak time π/(ω_n√(1−ζ²)).
#[test]
fn second_order_underdamped_step() {
    for (zeta, wn) in [(0.2, 3.0), (0.5, 1.0), (0.7, 10.0)] {
        let wd = wn * (1.0f64 - zeta * zeta).sqrt();
        let phi = (1.0f64 - zeta * zeta).sqrt().atan2(zeta);
        let t_end = 40.0 / (zeta * wn); // e^{−40}: the final value is 1 to rounding
        let n = 400_000;
        let h = t_end / n as f64;
        let t = grid(t_end, n);
        let y: Vec<f64> = t
            .iter()
            .map(|&t| {
                1.0 - (-zeta * wn * t).exp() / (1.0 - zeta * zeta).sqrt() * (wd * t + phi).sin()
            })
            .collect();
        let r = vec![1.0; t.len()];
        let m = &step_metrics(&t, &y, &r, &[0.0], &StepConfig::default()).unwrap()[0];
        let os = 100.0 * (-zeta * std::f64::consts::PI / (1.0 - zeta * zeta).sqrt()).exp();
        let tp = std::f64::consts::PI / wd;
        // the sampled peak is within h/2 of the true one, where the slope is zero: O(h²) in y
        close(m.overshoot_pct.unwrap(), os, 1e-6, "overshoot");
        close(m.peak_time.unwrap(), tp, h, "peak time");
        close(m.peak.unwrap(), 1.0 + os / 100.0, 1e-8, "peak");
        // settling within the envelope bound of the 2 % band: t_s ≤ ln(50/√(1−ζ²))/(ζω_n)
        let ts = m.settling_time.unwrap();
        assert!(ts <= (50.0 / (1.0 - zeta * zeta).sqrt()).ln() / (zeta * wn) + h);
        assert!(ts > tp, "settled before the peak");
        // and the response is inside the band from then on, outside just before
        let i = t.partition_point(|&x| x < ts);
        assert!(y[i..].iter().all(|v| (v - 1.0).abs() < 0.02 + 1e-12));
        assert!((y[i - 1] - 1.0).abs() >= 0.02 - 1e-12);
    }
}

/// IAE, ISE and ITAE of e = e^{−t/τ} over [0, ∞): τ, τ/2, τ² (trapezoid error O(h²)).
#[test]
fn iae_ise_itae_of_an_exponential() {
    let tau = 0.8;
    // non-uniform grid: t = T s², denser near 0 where e changes fastest
    let n = 200_000;
    let t: Vec<f64> = (0..=n)
        .map(|i| {
            let s = i as f64 / n as f64;
            40.0 * s * s
        })
        .collect();
    let e: Vec<f64> = t.iter().map(|&t| (-t / tau).exp()).collect();
    let u = vec![0.1; t.len()];
    let m = window_metrics(&t, &e, &u, None, WindowConfig::for_limits(0.0, 1.0)).unwrap();
    close(m.iae.unwrap(), tau, 1e-7, "IAE");
    close(m.ise.unwrap(), tau / 2.0, 1e-7, "ISE");
    close(m.itae.unwrap(), tau * tau, 1e-6, "ITAE");
    assert_eq!(m.max_abs_error, Some(1.0));
    close(m.control_energy.unwrap(), 0.01 * 40.0, 1e-12, "energy");
    assert_eq!(m.u_total_variation, Some(0.0));
    assert_eq!(m.u_reversals, Some(0));
    // u = 0.1 is not near either limit of [0, 1]
    assert_eq!(m.saturated_fraction, Some(0.0));
}

/// TV(u) of sin over [0, 2π] is 4; two reversals (at π/2 and 3π/2); ∫sin² = π.
#[test]
fn total_variation_and_reversals_of_a_sine() {
    let n = 4000; // a multiple of 4: the extrema are samples
    let t = grid(2.0 * std::f64::consts::PI, n);
    let u: Vec<f64> = t.iter().map(|t| t.sin()).collect();
    let e = vec![0.0; t.len()];
    let cfg = WindowConfig::for_limits(-2.0, 2.0);
    let m = window_metrics(&t, &e, &u, None, cfg).unwrap();
    close(m.u_total_variation.unwrap(), 4.0, 1e-12, "TV");
    assert_eq!(m.u_reversals, Some(2));
    close(
        m.control_energy.unwrap(),
        std::f64::consts::PI,
        1e-9,
        "energy",
    );
    // three periods: 6 reversals; ripple below the threshold adds none
    let t3 = grid(6.0 * std::f64::consts::PI, 3 * n);
    let u3: Vec<f64> = t3
        .iter()
        .enumerate()
        .map(|(i, t)| t.sin() + if i % 2 == 0 { 1e-3 } else { -1e-3 })
        .collect();
    let m3 = window_metrics(&t3, &vec![0.0; t3.len()], &u3, None, cfg).unwrap();
    assert_eq!(m3.u_reversals, Some(6), "ripple of 2e-3 < threshold 4e-3");
    // with a threshold below the ripple, every sample reverses
    let fine = WindowConfig {
        reversal_threshold: 1e-5,
        ..cfg
    };
    let m4 = window_metrics(&t3, &vec![0.0; t3.len()], &u3, None, fine).unwrap();
    assert!(m4.u_reversals.unwrap() > 1000);
}

/// Saturation with a tolerance relative to the input range: u_nc ≈ −7.5e-13 against u_min = 0
/// is not saturated; u_nc = −0.01 is. The fraction is time-weighted (non-uniform steps).
#[test]
fn saturation_fraction_with_tolerance() {
    let cfg = WindowConfig::for_limits(0.0, 0.2);
    let t = [0.0, 1.0, 3.0, 4.0, 8.0];
    let u = [0.0, 0.0, 0.1, 0.2, 0.2];
    // u_nc: at the limit by rounding, then inside, then far above
    let u_nc = [-7.5e-13, -7.5e-13, 0.1, 0.5, 0.5];
    let m = window_metrics(&t, &[0.0; 5], &u, Some(&u_nc), cfg).unwrap();
    // saturated indicator 0,0,0,1,1: trapezoid = 0.5·1 + 4 = 4.5 over 8
    close(m.saturated_fraction.unwrap(), 4.5 / 8.0, 1e-15, "fraction");
    // demanded −0.01: saturated
    let u_nc2 = [-0.01, -0.01, 0.1, 0.1, 0.1];
    let m2 = window_metrics(&t, &[0.0; 5], &u, Some(&u_nc2), cfg).unwrap();
    // indicator 1,1,0,0,0: 1 + 0.5·2 = 2 over 8
    close(m2.saturated_fraction.unwrap(), 2.0 / 8.0, 1e-15, "low");
    // without u_nc the applied u at a limit counts
    let m3 = window_metrics(&t, &[0.0; 5], &u, None, cfg).unwrap();
    // indicator 1,1,0,1,1: 1 + 1 + 0.5 + 4 = 6.5 … over 8
    close(
        m3.saturated_fraction.unwrap(),
        (1.0 + 1.0 + 0.5 + 4.0) / 8.0,
        1e-15,
        "applied",
    );
}

// ---------------------------------------------------------------------------------------------
// Not evaluated, streaming, errors, several steps
// ---------------------------------------------------------------------------------------------

#[test]
fn metrics_without_data_are_not_evaluated() {
    let cfg = WindowConfig::for_limits(0.0, 1.0);
    let empty = WindowAccumulator::new(cfg).unwrap().finish();
    assert_eq!(empty.samples, 0);
    assert!(empty.iae.is_none() && empty.max_abs_error.is_none() && empty.t_start.is_none());
    assert!(empty.saturated_fraction.is_none() && empty.u_reversals.is_none());
    let mut one = WindowAccumulator::new(cfg).unwrap();
    one.push(1.0, -0.3, 0.5, None).unwrap();
    let one = one.finish();
    assert_eq!(one.max_abs_error, Some(0.3));
    assert!(one.iae.is_none() && one.u_total_variation.is_none());
    let json = serde_json::to_string(&empty).unwrap();
    assert!(json.contains("\"iae\":null"), "{json}");

    // a step with no samples (two step times before the next sample), a step whose response
    // does not move, and a response that never settles
    let t = grid(10.0, 1000);
    let y: Vec<f64> = t
        .iter()
        .enumerate()
        .map(|(i, &t)| {
            if t < 5.0 {
                0.0
            } else {
                // a drift with an oscillation of ±0.5 from sample to sample: never within a
                // band of 2 % of the change for two samples in a row
                (t - 5.0) / 5.0 + if i % 2 == 0 { 0.5 } else { -0.5 }
            }
        })
        .collect();
    let r = vec![1.0; t.len()];
    let ms = step_metrics(
        &t,
        &y,
        &r,
        &[0.0, 4.9995, 4.9999, 5.0],
        &StepConfig::default(),
    )
    .unwrap();
    assert_eq!(ms[0].samples, 500);
    assert_eq!(ms[0].rise_time, None, "flat response: Δ∞ = 0");
    assert_eq!(ms[0].overshoot_pct, None);
    assert_eq!(ms[0].peak, Some(0.0));
    assert_eq!(ms[1].samples, 0, "{:?}", ms[1]);
    assert!(ms[1].final_value.is_none() && ms[1].peak.is_none());
    assert_eq!(ms[2].samples, 0);
    // the oscillation never stays in a 2 % band of its last value
    assert_eq!(ms[3].settling_time, None, "{:?}", ms[3]);
    assert!(ms[3].rise_time.is_some());
}

/// Two command steps (up then down), each measured in its own window with its own initial and
/// final value; the streaming accumulator equals the slice function.
#[test]
fn two_steps_and_streaming() {
    let tau = 0.3;
    let t: Vec<f64> = grid(20.0, 20_000);
    let y: Vec<f64> = t
        .iter()
        .map(|&t| {
            if t < 10.0 {
                2.0 * (1.0 - (-t / tau).exp())
            } else {
                let y10 = 2.0 * (1.0 - (-10.0 / tau).exp());
                y10 + (0.5 - y10) * (1.0 - (-(t - 10.0) / tau).exp())
            }
        })
        .collect();
    let r: Vec<f64> = t
        .iter()
        .map(|&t| if t < 10.0 { 2.0 } else { 0.5 })
        .collect();
    let ms = step_metrics(&t, &y, &r, &[0.0, 10.0], &StepConfig::default()).unwrap();
    for m in &ms {
        close(m.rise_time.unwrap(), tau * 9f64.ln(), 2e-3, "rise");
        close(m.settling_time.unwrap(), tau * 50f64.ln(), 2e-3, "settling");
        assert_eq!(m.overshoot_pct, Some(0.0));
    }
    close(ms[0].initial.unwrap(), 0.0, 0.0, "y0");
    close(ms[1].final_value.unwrap(), 0.5, 1e-12, "y_final");
    assert_eq!(ms[0].t_end, 10.0);
    assert_eq!(ms[0].samples, 10_000);
    assert_eq!(ms[1].samples, 10_001);
    // the falling step's peak is the magnitude of its change
    close(ms[1].peak.unwrap(), 1.5, 1e-9, "peak of the change");

    let e: Vec<f64> = r.iter().zip(&y).map(|(r, y)| r - y).collect();
    let u: Vec<f64> = e.iter().map(|e| 0.5 + 0.2 * e).collect();
    let cfg = WindowConfig::for_limits(0.0, 1.0);
    let whole = window_metrics(&t, &e, &u, None, cfg).unwrap();
    let mut acc = WindowAccumulator::new(cfg).unwrap();
    for i in 0..t.len() {
        acc.push(t[i], e[i], u[i], None).unwrap();
    }
    assert_eq!(acc.finish(), whole);
    // two first-order decays: IAE = 2τ + 1.5τ, plus the trapezoid over the command's jump
    // between the samples at 10 − h and 10 (h·1.5/2 = 7.5e-4)
    close(
        whole.iae.unwrap(),
        3.5 * tau + 0.5 * 1e-3 * 1.5,
        1e-6,
        "IAE of two steps",
    );
}

/// `final_average` averages the end of each window (noise on the final value).
#[test]
fn final_value_averaged_over_the_end() {
    let t = grid(10.0, 10_000);
    let y: Vec<f64> = t
        .iter()
        .enumerate()
        .map(|(i, &t)| 1.0 - (-t).exp() + if i % 2 == 0 { 0.01 } else { -0.01 })
        .collect();
    let r = vec![1.0; t.len()];
    let last = &step_metrics(&t, &y, &r, &[0.0], &StepConfig::default()).unwrap()[0];
    let avg = &step_metrics(
        &t,
        &y,
        &r,
        &[0.0],
        &StepConfig {
            final_average: 1.0,
            ..StepConfig::default()
        },
    )
    .unwrap()[0];
    close(
        last.final_value.unwrap(),
        1.01 - (-10f64).exp(),
        1e-12,
        "last sample",
    );
    close(avg.final_value.unwrap(), 1.0, 1e-4, "averaged");
    close(avg.steady_state_error.unwrap(), 0.0, 1e-4, "e_ss");
}

#[test]
fn bad_input_is_a_typed_error_naming_the_signal() {
    let cfg = StepConfig::default();
    let e = step_metrics(&[0.0, 1.0, 0.5], &[0.0; 3], &[0.0; 3], &[0.0], &cfg).unwrap_err();
    assert_eq!(
        (e.field, e.index, e.kind),
        ("t", 2, PerformanceErrorKind::Decreasing)
    );
    let e = step_metrics(&[0.0, 1.0], &[0.0, f64::NAN], &[0.0; 2], &[0.0], &cfg).unwrap_err();
    assert_eq!(
        (e.field, e.index, e.kind),
        ("y", 1, PerformanceErrorKind::NotFinite)
    );
    let e = step_metrics(&[0.0, 1.0], &[0.0], &[0.0; 2], &[0.0], &cfg).unwrap_err();
    assert_eq!(
        (e.field, e.kind),
        ("y", PerformanceErrorKind::LengthMismatch)
    );
    let e = step_metrics(&[0.0, 1.0], &[0.0; 2], &[0.0; 2], &[1.0, 0.0], &cfg).unwrap_err();
    assert_eq!(e.field, "steps");
    let bad = StepConfig {
        settling_band: 0.0,
        ..cfg
    };
    let e = step_metrics(&[0.0], &[0.0], &[0.0], &[0.0], &bad).unwrap_err();
    assert_eq!(e.field, "settling_band");
    assert!(e.to_string().contains("settling_band"));
    let mut acc = WindowAccumulator::new(WindowConfig::for_limits(0.0, 1.0)).unwrap();
    acc.push(1.0, 0.0, 0.0, None).unwrap();
    let e = acc.push(0.5, 0.0, 0.0, None).unwrap_err();
    assert_eq!((e.field, e.kind), ("t", PerformanceErrorKind::Decreasing));
    let e = acc.push(2.0, 0.0, 0.0, Some(f64::INFINITY)).unwrap_err();
    assert_eq!(e.field, "u_nc");
    assert_eq!(acc.finish().samples, 1, "rejected samples are not added");
    assert!(WindowAccumulator::new(WindowConfig::for_limits(1.0, 1.0)).is_err());
}

// ---------------------------------------------------------------------------------------------
// python-control
// ---------------------------------------------------------------------------------------------

#[derive(Deserialize)]
#[allow(non_snake_case)]
struct PcInfo {
    RiseTime: f64,
    SettlingTime: f64,
    SettlingMin: f64,
    SettlingMax: f64,
    Overshoot: f64,
    Undershoot: f64,
    Peak: f64,
    PeakTime: f64,
    SteadyStateValue: f64,
}

#[derive(Deserialize)]
struct PcCase {
    name: String,
    t: Vec<f64>,
    y: Vec<f64>,
    t_step: f64,
    settling_band: f64,
    rise_limits: (f64, f64),
    step_info: PcInfo,
}

/// Every step_info value of python-control 0.10.2 on the committed signals (uniform and
/// non-uniform grids, rising and falling steps, an offset initial value, undershoot, noise, other
/// bands and rise limits), to 1e-9.
#[test]
fn agrees_with_python_control_step_info() {
    let text = include_str!("data/step_info_cases.json");
    let cases: Vec<PcCase> = serde_json::from_str(text).unwrap();
    assert_eq!(cases.len(), 4);
    for c in &cases {
        let r = vec![0.0; c.t.len()];
        let cfg = StepConfig {
            settling_band: c.settling_band,
            rise_limits: c.rise_limits,
            final_average: 0.0,
        };
        let m = &step_metrics(&c.t, &c.y, &r, &[c.t_step], &cfg).unwrap()[0];
        let pc = &c.step_info;
        let y0 = m.initial.unwrap();
        let tol = 1e-9;
        let n = &c.name;
        close(
            m.rise_time.unwrap(),
            pc.RiseTime,
            tol,
            &format!("{n}: RiseTime"),
        );
        close(
            m.settling_time.unwrap(),
            pc.SettlingTime,
            tol,
            &format!("{n}: SettlingTime"),
        );
        close(
            m.settling_min.unwrap() - y0,
            pc.SettlingMin,
            tol,
            &format!("{n}: SettlingMin"),
        );
        close(
            m.settling_max.unwrap() - y0,
            pc.SettlingMax,
            tol,
            &format!("{n}: SettlingMax"),
        );
        close(
            m.overshoot_pct.unwrap(),
            pc.Overshoot,
            tol,
            &format!("{n}: Overshoot"),
        );
        close(
            m.undershoot_pct.unwrap(),
            pc.Undershoot,
            tol,
            &format!("{n}: Undershoot"),
        );
        close(m.peak.unwrap(), pc.Peak, tol, &format!("{n}: Peak"));
        close(
            m.peak_time.unwrap(),
            pc.PeakTime,
            tol,
            &format!("{n}: PeakTime"),
        );
        close(
            m.final_value.unwrap() - y0,
            pc.SteadyStateValue,
            tol,
            &format!("{n}: SteadyStateValue"),
        );
        println!(
            "{n}: rise {:.6}, settling {:.6}, overshoot {:.6} %, undershoot {:.6} %, peak {:.6} at {:.6}",
            pc.RiseTime, pc.SettlingTime, pc.Overshoot, pc.Undershoot, pc.Peak, pc.PeakTime
        );
    }
}
