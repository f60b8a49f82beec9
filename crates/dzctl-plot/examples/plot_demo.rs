//! A gallery of `dzctl_plot` figures for eyeballing the output: bands,
//! dashes, NaN gaps, spikes, many panels, histograms, degenerate input.
//!
//! `cargo run -p dzctl-plot --example plot_demo --release [-- OUT_DIR]`
//! writes PNGs (and one SVG) to `OUT_DIR` (default `/tmp/plot_demo/`).

// Example code: it prints what it made and stops at the first error.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
#![allow(clippy::print_stdout, clippy::print_stderr)]

use std::path::PathBuf;

use dzctl_plot::{
    render_figure, render_histograms, Band, Figure, Histogram, LineStyle, Panel, Series, VLine,
};

fn linspace(a: f64, b: f64, n: usize) -> Vec<f64> {
    (0..n)
        .map(|i| a + (b - a) * i as f64 / (n - 1) as f64)
        .collect()
}

/// Cheap deterministic pseudo-noise in [-1, 1].
fn noise(i: usize) -> f64 {
    let mut z = (i as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ 0xD1B5_4A32_D192_ED03;
    z = (z ^ (z >> 31)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z ^= z >> 29;
    (z as f64 / u64::MAX as f64) * 2.0 - 1.0
}

fn sine_panel() -> Panel {
    let t = linspace(0.0, 10.0, 2001);
    let y: Vec<f64> = t.iter().map(|t| 0.0008 * (2.0 * t).sin()).collect();
    let mut p = Panel::new("(a) sine inside ±ε", "time t [s]", "error e [m]");
    p.series.push(Series::new("e(t)", t, y));
    p.bands.push(Band {
        lo: -0.001,
        hi: 0.001,
        label: "±ε = ±0.001".into(),
    });
    p
}

fn step_panel() -> Panel {
    let t = linspace(0.0, 10.0, 1001);
    let y: Vec<f64> = t
        .iter()
        .map(|&t| {
            if t < 1.0 {
                0.0
            } else {
                1.0 - (-(t - 1.0) * 1.5).exp() * (4.0 * (t - 1.0)).cos()
            }
        })
        .collect();
    let r: Vec<f64> = t.iter().map(|&t| if t < 1.0 { 0.0 } else { 1.0 }).collect();
    let mut p = Panel::new("(b) step response", "time t [s]", "output y [-]");
    p.series.push(
        Series::new("reference", t.clone(), r)
            .with_style(LineStyle::Dashed)
            .with_color(6),
    );
    p.series.push(Series::new("closed loop", t, y));
    p.vlines.push(VLine {
        x: 3.0,
        label: "loop closure".into(),
    });
    p
}

fn nan_panel() -> Panel {
    let t = linspace(0.0, 20.0, 4001);
    let mut y: Vec<f64> = t
        .iter()
        .map(|t| (0.5 * t).cos() * (-0.05 * t).exp())
        .collect();
    for (ti, yi) in t.iter().zip(y.iter_mut()) {
        if (7.0..9.5).contains(ti) {
            *yi = f64::NAN;
        }
    }
    let y2: Vec<f64> = y.iter().map(|v| v * 0.5).collect();
    let mut p = Panel::new(
        "(c) sensor dropout (NaN gap)",
        "time t [s]",
        "velocity v [m/s]",
    );
    p.series.push(Series::new("measured", t.clone(), y));
    p.series
        .push(Series::new("half", t, y2).with_style(LineStyle::Dotted));
    p
}

fn spiky_panel() -> Panel {
    let n = 100_000;
    let t = linspace(0.0, 50.0, n);
    let mut y: Vec<f64> = (0..n)
        .map(|i| 0.05 * noise(i) + 0.2 * (t[i] * 0.3).sin())
        .collect();
    y[31_337] = 1.4;
    y[77_000] = -0.9;
    let mut p = Panel::new(
        "(d) 100k samples, two spikes",
        "time t [s]",
        "control u [N]",
    );
    p.series.push(Series::new("u(t)", t, y));
    p
}

fn tiny_panel() -> Panel {
    let t = linspace(0.0, 2.0, 500);
    let y: Vec<f64> = t.iter().map(|t| 3e-5 * (-t).exp()).collect();
    let mut p = Panel::new("(e) tiny values", "time t [s]", "|x| [m]");
    p.series.push(Series::new("|x(t)|", t, y));
    p
}

fn big_panel() -> Panel {
    let t = linspace(0.0, 1000.0, 500);
    let y: Vec<f64> = t.iter().map(|t| 2.5e6 + 4e5 * (t / 100.0).sin()).collect();
    let mut p = Panel::new(
        "(f) large values, detail y-range",
        "iteration k [-]",
        "cost J [-]",
    );
    p.series.push(Series::new("J", t, y));
    p.y_range = Some((2.2e6, 2.9e6));
    p
}

fn constant_panel() -> Panel {
    let t = linspace(0.0, 5.0, 100);
    let mut p = Panel::new("(g) constant series", "time t [s]", "gain k [-]");
    p.series
        .push(Series::new("k = 2", t.clone(), vec![2.0; t.len()]));
    p.series
        .push(Series::new("k = 2 (dashed)", t, vec![2.0; 100]).with_style(LineStyle::Dashed));
    p
}

fn many_panel() -> Panel {
    let t = linspace(0.0, 6.0, 600);
    let mut p = Panel::new("(h) eight palette colours", "time t [s]", "state x_i [-]");
    for k in 0..8 {
        let y: Vec<f64> = t
            .iter()
            .map(|t| (t + k as f64 * 0.4).sin() + k as f64 * 0.3)
            .collect();
        p.series.push(Series::new(format!("x{k}"), t.clone(), y));
    }
    p
}

fn histograms() -> Vec<Histogram> {
    let gauss = |i: usize| (0..6).map(|k| noise(i * 6 + k)).sum::<f64>() / 2.0;
    let mut settle: Vec<f64> = (0..2000).map(|i| 2.0 + 0.3 * gauss(i)).collect();
    settle[5] = f64::NAN;
    let mean = settle.iter().filter(|v| v.is_finite()).sum::<f64>() / 1999.0;
    vec![
        Histogram {
            title: "(a) settling time".into(),
            x_label: "settling time T_s [s]".into(),
            values: settle,
            bins: 0,
            markers: vec![
                VLine {
                    x: mean,
                    label: "mean".into(),
                },
                VLine {
                    x: 2.8,
                    label: "requirement".into(),
                },
            ],
        },
        Histogram {
            title: "(b) peak error".into(),
            x_label: "max |e| [m]".into(),
            values: (0..500)
                .map(|i| 0.0005 + 0.0002 * gauss(i + 10_000))
                .collect(),
            bins: 30,
            markers: vec![VLine {
                x: 0.001,
                label: "ε".into(),
            }],
        },
        Histogram {
            title: "(c) constant".into(),
            x_label: "iterations [-]".into(),
            values: vec![12.0; 50],
            bins: 10,
            markers: vec![],
        },
        Histogram {
            title: "(d) skewed".into(),
            x_label: "energy E [J]".into(),
            values: (0..3000)
                .map(|i| (gauss(i + 50_000) * 0.8).exp() * 1e4)
                .collect(),
            bins: 50,
            markers: vec![],
        },
    ]
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let out = std::env::args_os()
        .nth(1)
        .map_or_else(|| PathBuf::from("/tmp/plot_demo"), PathBuf::from);
    let out = out.as_path();
    std::fs::create_dir_all(out)?;

    let four = Figure {
        title: "plot demo: four panels".into(),
        panels: vec![sine_panel(), step_panel(), nan_panel(), spiky_panel()],
        columns: 2,
    };
    render_figure(&four, &out.join("four.png"), (1200, 900))?;
    render_figure(&four, &out.join("four.svg"), (1200, 900))?;

    let eight = Figure {
        title: "plot demo: 2 × 4 grid at 1600 × 1200".into(),
        panels: vec![
            sine_panel(),
            step_panel(),
            nan_panel(),
            spiky_panel(),
            tiny_panel(),
            big_panel(),
            constant_panel(),
            many_panel(),
        ],
        columns: 2,
    };
    render_figure(&eight, &out.join("eight.png"), (1600, 1200))?;

    let wide = Figure {
        columns: 4,
        ..eight.clone()
    };
    render_figure(&wide, &out.join("eight_wide.png"), (1600, 1200))?;

    render_histograms(
        "plot demo: histograms",
        &histograms(),
        2,
        &out.join("hist.png"),
        (1200, 800),
    )?;

    let single = Figure {
        title: String::new(),
        panels: vec![step_panel()],
        columns: 1,
    };
    render_figure(&single, &out.join("single.png"), (640, 420))?;

    // degenerate inputs: all NaN, a single point, no series, constant zero,
    // only a band, a phase portrait (non-monotonic x)
    let mut all_nan = Panel::new("(a) all NaN", "t [s]", "y [-]");
    all_nan
        .series
        .push(Series::new("nan", vec![0.0, 1.0], vec![f64::NAN; 2]));
    let mut one = Panel::new("(b) one point", "t [s]", "y [-]");
    one.series.push(Series::new("single", vec![1.0], vec![1.0]));
    let none = Panel::new("(c) no series", "t [s]", "y [-]");
    let mut zero = Panel::new("(d) constant zero", "t [s]", "y [-]");
    zero.series
        .push(Series::new("0", linspace(0.0, 1.0, 50), vec![0.0; 50]));
    let mut band_only = Panel::new("(e) band only", "t [s]", "y [-]");
    band_only.bands.push(Band {
        lo: -0.5,
        hi: 0.5,
        label: "band".into(),
    });
    band_only.vlines.push(VLine {
        x: 0.25,
        label: "marker".into(),
    });
    let th = linspace(0.0, 60.0, 50_000);
    let mut phase = Panel::new("(f) phase portrait, 50k points", "x1 [m]", "x2 [m/s]");
    phase.series.push(Series::new(
        "trajectory",
        th.iter()
            .map(|t| (-0.05 * t).exp() * t.cos() + 0.01 * noise(*t as usize))
            .collect(),
        th.iter().map(|t| -(-0.05 * t).exp() * t.sin()).collect(),
    ));
    let degenerate = Figure {
        title: "degenerate inputs".into(),
        panels: vec![all_nan, one, none, zero, band_only, phase],
        columns: 3,
    };
    render_figure(&degenerate, &out.join("degenerate.png"), (1500, 800))?;

    println!("wrote {}", out.display());
    Ok(())
}
