use dzctl_sim::metrics::{MetricsAccumulator, MetricsConfig};
use dzctl_sim::run::run;
use dzctl_sim::scenario::Scenario;
use std::path::Path;

fn load(name: &str) -> Scenario {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenarios")
        .join(name);
    Scenario::load(&p).unwrap()
}

#[test]
fn smoke_print() {
    for n in [
        "paper-case1.toml",
        "paper-case1-reachable.toml",
        "paper-case2.toml",
    ] {
        let sc = load(n);
        let cfg = MetricsConfig {
            eps: sc.params.eps,
            a_2: sc.params.a_2,
            t_close: sc.t_close(),
            settle_time: 1.0,
            u_min: sc.params.u_min,
            u_max: sc.params.u_max,
            chatter_amplitude: 0.01,
        };
        let mut acc = MetricsAccumulator::new(cfg);
        let t0 = std::time::Instant::now();
        let s = run(&sc, &mut acc).unwrap();
        println!("{n}: {:?} {:?}", t0.elapsed(), s);
        println!("{:#?}", acc.finish());
    }
}
