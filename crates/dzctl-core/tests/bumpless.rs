//! The bumpless start (`LoopState::start_bumpless_at`): the reference model at rest at x̂1 or
//! at the measured x1, ẏ_d = 0, and T_1f = T_1 (eq. 67) so that dT_1f/dt = 0 at the closure.

mod common;

use common::{case2, zero_init};
use dzctl_core::{BumplessRest, Drive, Inputs, KnownTerms, LoopState};

fn state() -> LoopState {
    let mut init = zero_init();
    init.x1_hat = 0.004;
    init.x2_hat = 0.15;
    init.theta_hat = [0.02, 0.01];
    init.t1f = 0.7;
    init.y_d = 0.001;
    init.z1 = 0.002;
    LoopState::from_initial(&init)
}

fn known() -> KnownTerms {
    KnownTerms {
        f_1a: -1.45,
        f_1b: 0.0,
        f_2c: 0.0,
    }
}

#[test]
fn the_reference_rests_where_it_is_told_and_t1f_does_not_move() {
    let p = case2();
    let x1 = 0.0037; // the measurement, 3e-4 below x̂1
    for (rest, y_d0) in [
        (BumplessRest::Estimate, 0.004),
        (BumplessRest::Measurement, x1),
    ] {
        let mut ls = state();
        ls.start_bumpless_at(&p, x1, &known(), rest);
        let inp = Inputs {
            x1,
            r: 0.01,
            known: known(),
        };
        let (d, s) = ls.evaluate(&p, &inp, Drive::Auto);
        assert_eq!(s.y_d, y_d0, "{rest:?}");
        assert_eq!(s.yd_dot, 0.0, "{rest:?}");
        assert_eq!(s.e1, ls.observer.x1_hat - y_d0, "{rest:?}");
        // T_1f = T_1: its derivative (T_1 − T_1f)/τ_T1 vanishes up to round-off
        assert!(
            (s.t1 - ls.t1f).abs() <= 1e-15 * s.t1.abs(),
            "{rest:?}: T1 {} vs T1f {}",
            s.t1,
            ls.t1f
        );
        assert!(d.t1f.abs() <= 1e-9, "{rest:?}: dT1f/dt = {}", d.t1f);
    }
}

#[test]
fn the_default_rest_is_the_old_start_bit_for_bit() {
    let p = case2();
    let mut a = state();
    let mut b = state();
    a.start_bumpless(&p, 0.0037, &known());
    b.start_bumpless_at(&p, 0.0037, &known(), BumplessRest::Estimate);
    assert_eq!(
        a.to_array().map(f64::to_bits),
        b.to_array().map(f64::to_bits)
    );
    // and resting at the measurement differs when x1 ≠ x̂1
    let mut c = state();
    c.start_bumpless_at(&p, 0.0037, &known(), BumplessRest::Measurement);
    assert_ne!(a.to_array(), c.to_array());
}
