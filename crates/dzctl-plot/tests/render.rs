//! Rendering through the public API: files, sizes, text in SVGs, and the
//! errors bad input must produce.

// Test code: its helpers fail by panicking, and it may print what it measured.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
#![allow(clippy::print_stdout, clippy::print_stderr)]

use std::path::PathBuf;

use dzctl_plot::*;

/// A fresh, empty directory under the system temp dir.
fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("dzctl-plot-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn two_panel_figure() -> Figure {
    let t: Vec<f64> = (0..2000).map(|i| i as f64 * 0.005).collect();
    let ref_: Vec<f64> = t.iter().map(|t| (t * 1.3).sin()).collect();
    let out: Vec<f64> = t.iter().map(|t| (t * 1.3 - 0.2).sin() * 0.98).collect();
    let err: Vec<f64> = ref_.iter().zip(&out).map(|(a, b)| a - b).collect();
    let mut a = Panel::new("(a) tracking", "time t [s]", "position y [m]");
    a.series.push(Series::new("reference r", t.clone(), ref_));
    a.series
        .push(Series::new("plant output", t.clone(), out).with_style(LineStyle::Dashed));
    a.vlines.push(VLine {
        x: 3.0,
        label: "loop closed".into(),
    });
    let mut b = Panel::new("(b) error", "time t [s]", "error e [m]");
    b.series.push(Series::new("tracking error", t, err));
    b.bands.push(Band {
        lo: -0.001,
        hi: 0.001,
        label: "±ε".into(),
    });
    Figure {
        title: "Demo figure".into(),
        panels: vec![a, b],
        columns: 2,
    }
}

fn png_size(bytes: &[u8]) -> (u32, u32) {
    assert!(bytes.len() > 24);
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "not a PNG");
    assert_eq!(&bytes[12..16], b"IHDR");
    let w = u32::from_be_bytes(bytes[16..20].try_into().unwrap());
    let h = u32::from_be_bytes(bytes[20..24].try_into().unwrap());
    (w, h)
}

#[test]
fn two_panel_figure_renders_png_and_svg() {
    let dir = temp_dir("two-panel");
    let fig = two_panel_figure();
    let png = dir.join("fig.png");
    render_figure(&fig, &png, (900, 400)).unwrap();
    let bytes = std::fs::read(&png).unwrap();
    assert_eq!(png_size(&bytes), (900, 400));

    let svg = dir.join("fig.svg");
    render_figure(&fig, &svg, (900, 400)).unwrap();
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(text.starts_with("<svg"), "{}", &text[..text.len().min(80)]);
    assert!(
        text.contains(r#"width="900""#) && text.contains(r#"height="400""#),
        "SVG size: {}",
        &text[..text.len().min(120)]
    );
    assert!(text.trim_end().ends_with("</svg>"), "SVG not closed");
    assert!(
        text.contains("tracking error"),
        "series label missing from SVG"
    );
    assert!(
        text.contains("plant output"),
        "series label missing from SVG"
    );
    assert!(text.contains("time t [s]"), "axis label missing from SVG");
    assert!(text.contains("error e [m]"), "axis label missing from SVG");
    assert!(
        text.contains("Demo figure"),
        "figure title missing from SVG"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn nan_constant_and_empty_series_do_not_panic() {
    let dir = temp_dir("degenerate");
    let t: Vec<f64> = (0..500).map(f64::from).collect();
    let mut gappy: Vec<f64> = t.iter().map(|v| v.sqrt()).collect();
    for v in &mut gappy[100..180] {
        *v = f64::NAN;
    }
    gappy[300] = f64::INFINITY;
    gappy[301] = f64::NEG_INFINITY;
    let mut p1 = Panel::new("(a) gaps", "t [s]", "y [-]");
    p1.series.push(Series::new("gappy", t.clone(), gappy));
    p1.series
        .push(Series::new("constant", t.clone(), vec![2.5; t.len()]));
    let mut p2 = Panel::new("(b) constant only", "t [s]", "y [-]");
    p2.series
        .push(Series::new("zero", t.clone(), vec![0.0; t.len()]));
    let mut p3 = Panel::new("(c) all NaN", "t [s]", "y [-]");
    p3.series
        .push(Series::new("nan", t.clone(), vec![f64::NAN; t.len()]));
    let mut p4 = Panel::new("(d) one point", "", "");
    p4.series.push(Series::new("", vec![1.0], vec![1.0]));
    p4.series.push(Series::new("empty", vec![], vec![]));
    let p5 = Panel::new("(e) no series", "x", "y");
    let fig = Figure {
        title: String::new(),
        panels: vec![p1, p2, p3, p4, p5],
        columns: 3,
    };
    render_figure(&fig, &dir.join("degenerate.png"), (1200, 700)).unwrap();
    assert_eq!(
        png_size(&std::fs::read(dir.join("degenerate.png")).unwrap()),
        (1200, 700)
    );
    render_figure(&fig, &dir.join("degenerate.svg"), (1200, 700)).unwrap();
    let svg = std::fs::read_to_string(dir.join("degenerate.svg")).unwrap();
    // the all-NaN panel and the panel without series say so; the others
    // (gaps, constants, one point, an empty series next to a point) do not
    assert_eq!(svg.matches("no finite data").count(), 2, "{svg}");
    // the series are in the legends, the empty one included
    for label in ["gappy", "constant", "zero", "nan", "empty"] {
        assert!(svg.contains(label), "{label:?} missing from SVG");
    }

    let h = Histogram {
        title: "h".into(),
        x_label: "v".into(),
        values: vec![1.0, f64::NAN, 1.0, 1.0],
        bins: 0,
        markers: vec![VLine {
            x: 1.0,
            label: "mean".into(),
        }],
    };
    let h_nan = Histogram {
        values: vec![f64::NAN; 3],
        ..h.clone()
    };
    render_histograms("hist", &[h, h_nan], 2, &dir.join("hist.png"), (800, 400)).unwrap();
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn histograms_render_with_markers_and_note() {
    let dir = temp_dir("hist");
    let values: Vec<f64> = (0..400)
        .map(|i| {
            if i == 7 {
                f64::NAN
            } else {
                (f64::from(i) * 0.37).sin()
            }
        })
        .collect();
    let h = Histogram {
        title: "(a) spread".into(),
        x_label: "deviation d [mm]".into(),
        values,
        bins: 20,
        markers: vec![VLine {
            x: 0.5,
            label: "bound".into(),
        }],
    };
    let svg = dir.join("h.svg");
    render_histograms(
        "Histograms",
        &[h.clone(), h.clone(), h],
        2,
        &svg,
        (900, 600),
    )
    .unwrap();
    let text = std::fs::read_to_string(&svg).unwrap();
    for needle in [
        "Histograms",
        "(a) spread",
        "deviation d [mm]",
        "count",
        "bound",
        "1 non-finite omitted",
    ] {
        assert!(text.contains(needle), "{needle:?} missing from SVG");
    }
    let png = dir.join("H.PNG");
    render_histograms("Histograms", &[Histogram::default()], 1, &png, (300, 200)).unwrap();
    assert_eq!(png_size(&std::fs::read(&png).unwrap()), (300, 200));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn empty_inputs_give_empty_error() {
    let dir = temp_dir("empty");
    let fig = Figure {
        title: "nothing".into(),
        panels: vec![],
        columns: 2,
    };
    let e = render_figure(&fig, &dir.join("x.png"), (400, 300)).unwrap_err();
    assert!(matches!(e, PlotError::Empty(_)), "{e:?}");
    let e = render_histograms("t", &[], 1, &dir.join("h.png"), (400, 300)).unwrap_err();
    assert!(matches!(e, PlotError::Empty(_)), "{e:?}");
    assert!(!dir.join("x.png").exists());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn unknown_extension_is_an_error_naming_the_path() {
    let dir = temp_dir("ext");
    let path = dir.join("figure.jpg");
    let e = render_figure(&two_panel_figure(), &path, (400, 300)).unwrap_err();
    assert_eq!(e, PlotError::UnsupportedFormat { path: path.clone() });
    assert!(e.to_string().contains(&path.display().to_string()), "{e}");
    assert!(!path.exists());
    let e = render_figure(&two_panel_figure(), &dir.join("noext"), (400, 300)).unwrap_err();
    assert!(e.to_string().contains("noext"), "{e}");
    assert_eq!(Format::from_path(&dir.join("a.SvG")), Ok(Format::Svg));
    assert_eq!(Format::from_path(&dir.join("a.png")), Ok(Format::Png));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn invalid_input_is_reported() {
    let dir = temp_dir("invalid");
    let mut fig = two_panel_figure();
    fig.panels[0].series[0].y.pop();
    let e = render_figure(&fig, &dir.join("a.png"), (600, 400)).unwrap_err();
    assert_eq!(
        e,
        PlotError::LengthMismatch {
            panel: "(a) tracking".into(),
            series: "reference r".into(),
            x_len: 2000,
            y_len: 1999,
        }
    );
    assert!(e.to_string().contains("reference r"), "{e}");
    let mut fig = two_panel_figure();
    fig.panels[1].y_range = Some((1.0, 1.0));
    let e = render_figure(&fig, &dir.join("b.png"), (600, 400)).unwrap_err();
    assert_eq!(
        e,
        PlotError::InvalidRange {
            panel: "(b) error".into(),
            field: "y_range",
            lo: 1.0,
            hi: 1.0,
        }
    );
    let mut fig = two_panel_figure();
    fig.panels[0].x_range = Some((0.0, f64::NAN));
    let e = render_figure(&fig, &dir.join("b.svg"), (600, 400)).unwrap_err();
    assert!(
        matches!(&e, PlotError::InvalidRange { field: "x_range", hi, .. } if hi.is_nan()),
        "{e:?}"
    );
    let e = render_figure(&two_panel_figure(), &dir.join("c.png"), (0, 400)).unwrap_err();
    assert_eq!(
        e,
        PlotError::InvalidSize {
            width: 0,
            height: 400
        }
    );
    let e = render_figure(&two_panel_figure(), &dir.join("c.png"), (400, 16_385)).unwrap_err();
    assert!(matches!(e, PlotError::InvalidSize { .. }), "{e:?}");
    // 16 px is a valid image but leaves no room for the axes
    let e = render_figure(&two_panel_figure(), &dir.join("c.png"), (16, 16)).unwrap_err();
    assert!(
        matches!(&e, PlotError::TooSmall { panel, .. } if panel == "(a) tracking"),
        "{e:?}"
    );
    // an extent wider than f64::MAX has no finite padded range
    let mut fig = two_panel_figure();
    fig.panels[1].series[0].y[0] = -f64::MAX;
    fig.panels[1].series[0].y[1] = f64::MAX;
    let e = render_figure(&fig, &dir.join("c.png"), (600, 400)).unwrap_err();
    assert_eq!(
        e,
        PlotError::UnrepresentableRange {
            panel: "(b) error".into()
        }
    );
    for f in ["a.png", "b.png", "b.svg", "c.png"] {
        assert!(!dir.join(f).exists(), "{f} written despite the error");
    }
    let e = render_figure(&two_panel_figure(), &dir.join("missing/d.png"), (600, 400)).unwrap_err();
    assert!(
        matches!(&e, PlotError::Io { path, .. } if path.ends_with("missing/d.png")),
        "{e:?}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
