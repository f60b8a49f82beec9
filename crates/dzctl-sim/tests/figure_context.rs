//! The figure context and the plot decimation of a scenario.

use dzctl_sim::figures::{plot_decimation, FigureContext, MAX_PLOT_ROWS};
use dzctl_sim::scenario::Scenario;

const CASE2: &str = include_str!("../../../scenarios/paper-case2.toml");

#[test]
fn context_comes_from_the_scenario() {
    let sc = Scenario::from_toml_str(CASE2).unwrap();
    let c = FigureContext::for_scenario(&sc);
    assert_eq!(c.name, "paper-case2");
    assert_eq!(c.t_close, 2.0);
    assert_eq!(c.u_limits, (0.0, 0.2));
    assert_eq!(c.eps, 0.003);
    assert_eq!(c.a_2, 10.0);
}

#[test]
fn decimation_keeps_at_most_max_plot_rows() {
    // 12 min every 0.001 min: 12,001 rows, all drawn.
    let sc = Scenario::from_toml_str(CASE2).unwrap();
    assert_eq!(plot_decimation(&sc), 1);
    for dt in [0.0005_f64, 0.0001, 0.00003] {
        let sc = Scenario::from_toml_str(
            &CASE2.replace("output_dt = 0.001", &format!("output_dt = {dt}")),
        )
        .unwrap();
        let rows = (12.0 / dt).ceil() as usize + 1;
        let every = plot_decimation(&sc);
        assert!(rows.div_ceil(every) <= MAX_PLOT_ROWS, "{dt}: {every}");
        assert!(
            rows.div_ceil(every - 1) > MAX_PLOT_ROWS,
            "{dt}: {every} is not the least"
        );
    }
}
