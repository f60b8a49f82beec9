//! The paper's figures from a recorded trace: the observer panels of Figure 2 and the controller
//! panels of Figures 3 and 4, for any scenario.

use std::path::Path;

use crate::plant::Units;
use crate::record::Trace;
use crate::scenario::Scenario;
use dzctl_plot::{render_figure, Band, Figure, LineStyle, Panel, PlotError, Series, VLine};

/// What the figures need besides the trace.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FigureContext<'a> {
    /// Scenario name, in the titles.
    pub name: &'a str,
    /// Units of the plant.
    pub units: Units,
    /// ε.
    pub eps: f64,
    /// a_2 (Theorem 1's set for x2_bar is δ2/a_2).
    pub a_2: f64,
    /// Loop closure time.
    pub t_close: f64,
    /// Input limits.
    pub u_limits: (f64, f64),
    /// Length of the "detail" windows after the closure.
    pub detail: f64,
}

impl<'a> FigureContext<'a> {
    /// The context of a scenario's figures, as `dzctl run` draws them (detail windows of 2 time
    /// units).
    #[must_use]
    pub fn for_scenario(sc: &'a Scenario) -> Self {
        Self {
            name: sc.name(),
            units: sc.plant().units(),
            eps: sc.params().eps,
            a_2: sc.params().a_2,
            t_close: sc.t_close(),
            u_limits: (sc.params().u_min, sc.params().u_max),
            detail: 2.0,
        }
    }
}

/// Rows kept for the figures: at most about this many.
pub const MAX_PLOT_ROWS: usize = 20_000;

/// Keep every n-th row of a scenario's time series for its figures, so that at most about
/// [`MAX_PLOT_ROWS`] rows are drawn (the CSV keeps every row).
#[must_use]
pub fn plot_decimation(sc: &Scenario) -> usize {
    let s = &sc.simulation();
    let step = match s.sample_time {
        Some(ts) => s.output_dt.max(ts),
        None => s.output_dt,
    };
    let rows = (s.horizon / step).ceil() as usize + 1;
    rows.div_ceil(MAX_PLOT_ROWS).max(1)
}

fn col<'t>(tr: &'t Trace, name: &str) -> Result<&'t [f64], PlotError> {
    tr.column(name)
        .ok_or(PlotError::Render(format!("trace has no column `{name}`")))
}

fn diff(a: &[f64], b: &[f64]) -> Vec<f64> {
    a.iter().zip(b).map(|(x, y)| x - y).collect()
}

fn closure(ctx: &FigureContext<'_>) -> Vec<VLine> {
    if ctx.t_close > 0.0 {
        vec![VLine {
            x: ctx.t_close,
            label: "loop closes".into(),
        }]
    } else {
        Vec::new()
    }
}

fn eps_band(eps: f64, label: &str) -> Band {
    Band {
        lo: -eps,
        hi: eps,
        label: label.into(),
    }
}

/// Figure 2: (a) x1, x1_hat; (b) x1_bar with the ±ε band; (c) x2, x2_hat; (d) x2_bar with Theorem 1's set.
///
/// # Errors
/// A missing column or a rendering error.
pub fn observer_figure(tr: &Trace, ctx: &FigureContext<'_>) -> Result<Figure, PlotError> {
    let t = col(tr, "t")?.to_vec();
    let (x1, x1h) = (col(tr, "x1")?, col(tr, "x1_hat")?);
    let (x2, x2h) = (col(tr, "x2")?, col(tr, "x2_hat")?);
    let d2 = col(tr, "delta2")?;
    let u = ctx.units;
    let mut a = Panel::new("(a) x1 and its estimate", u.time, u.x1);
    a.series = vec![
        Series::new("x1", t.clone(), x1.to_vec()),
        Series::new("x1_hat", t.clone(), x1h.to_vec()).with_style(LineStyle::Dashed),
    ];
    a.vlines = closure(ctx);
    let mut b = Panel::new("(b) observer error x1_bar = x1_hat − x1", u.time, u.x1);
    b.series = vec![Series::new("x1_bar", t.clone(), diff(x1h, x1))];
    b.bands = vec![eps_band(ctx.eps, "±ε")];
    b.vlines = closure(ctx);
    let mut c = Panel::new("(c) x2 and its estimate", u.time, u.x2);
    c.series = vec![
        Series::new("x2", t.clone(), x2.to_vec()),
        Series::new("x2_hat", t.clone(), x2h.to_vec()).with_style(LineStyle::Dashed),
    ];
    c.vlines = closure(ctx);
    let mut d = Panel::new("(d) observer error x2_bar = x2_hat − x2", u.time, u.x2);
    d.series = vec![Series::new("x2_bar", t.clone(), diff(x2h, x2))];
    let lo = d2.iter().fold(f64::INFINITY, |m, v| m.min(*v)) / ctx.a_2;
    let hi = d2.iter().fold(f64::NEG_INFINITY, |m, v| m.max(*v)) / ctx.a_2;
    if lo.is_finite() && hi.is_finite() {
        d.bands = vec![Band {
            lo,
            hi,
            label: "[min δ2/a2, max δ2/a2]".into(),
        }];
    }
    d.vlines = closure(ctx);
    Ok(Figure {
        title: format!("{}: observer (Theorem 1)", ctx.name),
        panels: vec![a, b, c, d],
        columns: 2,
    })
}

/// Rows of the closed loop (`closed == 1`) with `t0 ≤ t ≤ t1`.
fn window(t: &[f64], closed: &[f64], ys: &[&[f64]], t0: f64, t1: f64) -> (Vec<f64>, Vec<Vec<f64>>) {
    let idx: Vec<usize> = (0..t.len())
        .filter(|&i| closed[i] > 0.5 && t[i] >= t0 && t[i] <= t1)
        .collect();
    (
        idx.iter().map(|&i| t[i]).collect(),
        ys.iter()
            .map(|y| idx.iter().map(|&i| y[i]).collect())
            .collect(),
    )
}

/// Figures 3/4: (a) x1_hat, y_d, r; (b) detail; (c) e1, e2 with ±ε; (d) detail; (e) u_nc, u;
/// (f) detail; (g) x1 − y_d with ±2ε.
///
/// # Errors
/// A missing column or a rendering error.
pub fn controller_figure(tr: &Trace, ctx: &FigureContext<'_>) -> Result<Figure, PlotError> {
    let t = col(tr, "t")?;
    let (x1, x1h, yd, r) = (
        col(tr, "x1")?,
        col(tr, "x1_hat")?,
        col(tr, "y_d")?,
        col(tr, "r")?,
    );
    let (e1, e2) = (col(tr, "e1")?, col(tr, "e2")?);
    let (unc, u) = (col(tr, "u_nc")?, col(tr, "u")?);
    let closed = col(tr, "closed")?;
    let un = ctx.units;
    let t_end = t.last().copied().unwrap_or(0.0);
    let (d0, d1) = (ctx.t_close, (ctx.t_close + ctx.detail).min(t_end));
    // Before the loop closes, y_d, e1, e2 and u_nc are not in use: draw them from the closure on.
    let (tc, cl) = window(t, closed, &[x1h, yd, r, e1, e2, unc, u], ctx.t_close, t_end);
    let tv = t.to_vec();

    let mut a = Panel::new("(a) x1_hat and desired trajectory y_d", un.time, un.x1);
    a.series = vec![
        Series::new("x1_hat", tv.clone(), x1h.to_vec()),
        Series::new("y_d", tc.clone(), cl[1].clone()).with_style(LineStyle::Dashed),
        Series::new("r", tc.clone(), cl[2].clone()).with_style(LineStyle::Dotted),
    ];
    a.vlines = closure(ctx);

    let (tw, w) = window(t, closed, &[x1h, yd], d0, d1);
    let mut b = Panel::new("(b) detail of x1_hat and y_d", un.time, un.x1);
    b.series = vec![
        Series::new("x1_hat", tw.clone(), w[0].clone()),
        Series::new("y_d", tw.clone(), w[1].clone()).with_style(LineStyle::Dashed),
    ];

    let mut c = Panel::new(
        "(c) tracking error e1 = x1_hat − y_d and e2",
        un.time,
        "e1, e2",
    );
    c.series = vec![
        Series::new("e1", tc.clone(), cl[3].clone()),
        Series::new("e2", tc.clone(), cl[4].clone()).with_style(LineStyle::Dashed),
    ];
    c.bands = vec![eps_band(ctx.eps, "±ε")];

    let (tw, w) = window(t, closed, &[e1, e2], d0, d1);
    let mut d = Panel::new("(d) detail of e1, e2", un.time, "e1, e2");
    d.series = vec![
        Series::new("e1", tw.clone(), w[0].clone()),
        Series::new("e2", tw.clone(), w[1].clone()).with_style(LineStyle::Dashed),
    ];
    d.bands = vec![eps_band(ctx.eps, "±ε")];
    d.y_range = Some((-3.0 * ctx.eps, 3.0 * ctx.eps));

    let mut e = Panel::new("(e) unsaturated and saturated input u_nc, u", un.time, un.u);
    e.series = vec![
        Series::new("u_nc", tc.clone(), cl[5].clone()).with_style(LineStyle::Dashed),
        Series::new("u", tv.clone(), u.to_vec()),
    ];
    e.bands = vec![Band {
        lo: ctx.u_limits.0,
        hi: ctx.u_limits.1,
        label: "[u_min, u_max]".into(),
    }];
    e.vlines = closure(ctx);

    let (tw, w) = window(t, closed, &[unc, u], d0, d1);
    let mut f = Panel::new("(f) detail of u_nc, u", un.time, un.u);
    f.series = vec![
        Series::new("u_nc", tw.clone(), w[0].clone()).with_style(LineStyle::Dashed),
        Series::new("u", tw, w[1].clone()),
    ];

    let mut g = Panel::new("(g) x1 − y_d", un.time, un.x1);
    g.series = vec![Series::new("x1 − y_d", tc.clone(), {
        let (_, w) = window(t, closed, &[x1, yd], ctx.t_close, t_end);
        diff(&w[0], &w[1])
    })];
    g.bands = vec![Band {
        lo: -2.0 * ctx.eps,
        hi: 2.0 * ctx.eps,
        label: "±2ε".into(),
    }];
    Ok(Figure {
        title: format!("{}: controller (Theorem 2)", ctx.name),
        panels: vec![a, b, c, d, e, f, g],
        columns: 2,
    })
}

/// Renders both figures as PNG and SVG into `dir` (`observer.png`, `observer.svg`,
/// `controller.png`, `controller.svg`) and returns the paths written.
///
/// # Errors
/// A rendering or I/O error.
pub fn write_figures(
    tr: &Trace,
    ctx: &FigureContext<'_>,
    dir: &Path,
) -> Result<Vec<std::path::PathBuf>, PlotError> {
    let mut out = Vec::new();
    for (stem, fig, size) in [
        ("observer", observer_figure(tr, ctx)?, (1600, 1000)),
        ("controller", controller_figure(tr, ctx)?, (1600, 1800)),
    ] {
        for ext in ["png", "svg"] {
            let p = dir.join(format!("{stem}.{ext}"));
            render_figure(&fig, &p, size)?;
            out.push(p);
        }
    }
    Ok(out)
}
