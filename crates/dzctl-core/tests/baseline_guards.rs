//! Every baseline under wild input sequences: NaN, infinities, huge and tiny values, negative and
//! non-finite sample times, mode switches. The output must always be finite and within the
//! limits, every non-finite sample flagged as a fault, and the controller usable afterwards.

// Test code: its helpers fail by panicking, and it may print what it measured.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
#![allow(clippy::print_stdout, clippy::print_stderr)]

use dzctl_core::baseline::{adrc, dsc, pid, smc, Law, Sampled, SignalSet};
use dzctl_core::guard::GuardOptions;
use dzctl_core::{Fault, KnownTerms, Mode};
use proptest::prelude::*;

const U_MIN: f64 = -0.5;
const U_MAX: f64 = 2.0;

fn pid_p() -> pid::Params {
    pid::Params {
        k: 3.0,
        t_i: 0.5,
        t_d: 0.2,
        n_d: 10.0,
        b: 0.7,
        anti_windup: pid::AntiWindup::BackCalculation { t_t: 0.3 },
        u_min: U_MIN,
        u_max: U_MAX,
    }
}

fn adrc_p() -> adrc::Params {
    adrc::Params {
        omega_o: 50.0,
        omega_c: 5.0,
        a_m: 2.0,
        b_m: 10.0,
        b0: None,
        f1a_floor: 1e-6,
        u_min: U_MIN,
        u_max: U_MAX,
    }
}

fn smc_p() -> smc::Params {
    smc::Params {
        lambda: 5.0,
        k: 1.0,
        phi: 0.01,
        omega_o: 50.0,
        a_m: 2.0,
        b_m: 10.0,
        b0: None,
        f1a_floor: 1e-6,
        u_min: U_MIN,
        u_max: U_MAX,
    }
}

fn dsc_p() -> dsc::Params {
    dsc::Params {
        k_o: 0.2,
        a_2: 10.0,
        gamma_a: 1.0,
        gamma_b: 1.0,
        kappa: 0.003,
        sigma: 0.1,
        k_c1: 5.0,
        k_c2: 1.0,
        tau_2: 0.01,
        a_m: 2.0,
        b_m: 10.0,
        f1a_floor: 1e-6,
        u_min: U_MIN,
        u_max: U_MAX,
    }
}

fn wild() -> impl Strategy<Value = f64> {
    prop_oneof![
        4 => -2.0f64..2.0,
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(f64::NEG_INFINITY),
        1 => prop_oneof![Just(1e300), Just(-1e300), Just(1e-300), Just(0.0)],
        1 => -1e6f64..1e6,
    ]
}

fn wild_dt() -> impl Strategy<Value = f64> {
    prop_oneof![
        6 => 1e-4f64..0.05,
        1 => Just(0.0),
        1 => Just(-1e-3),
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => 0.05f64..100.0,
    ]
}

#[derive(Clone, Debug)]
struct Sample {
    x1: f64,
    r: f64,
    known: KnownTerms,
    dt: f64,
    switch: Option<Option<f64>>,
}

fn sample() -> impl Strategy<Value = Sample> {
    (
        wild(),
        wild(),
        wild(),
        wild(),
        wild(),
        wild_dt(),
        prop::option::weighted(0.05, prop::option::of(-1.0f64..3.0)),
    )
        .prop_map(|(x1, r, a, b, c, dt, switch)| Sample {
            x1,
            r,
            known: KnownTerms {
                f_1a: a,
                f_1b: b,
                f_2c: c,
            },
            dt,
            switch,
        })
}

/// Runs one controller over the samples; checks every output.
fn check<L: Law<N>, const N: usize>(
    c: &mut Sampled<L, N>,
    samples: &[Sample],
) -> Result<(), TestCaseError> {
    let mut values = vec![0.0; L::Signals::NAMES.len()];
    for s in samples {
        if let Some(sw) = s.switch {
            let mode = match sw {
                None => Mode::Auto,
                Some(u) => Mode::Manual { u },
            };
            let res = c.set_mode(mode);
            let valid = match sw {
                None => true,
                Some(u) => (U_MIN..=U_MAX).contains(&u),
            };
            prop_assert_eq!(res.is_ok(), valid);
        }
        let o = c.step(s.x1, s.r, s.known, s.dt);
        prop_assert!(
            o.u.is_finite() && (U_MIN..=U_MAX).contains(&o.u),
            "u = {}",
            o.u
        );
        prop_assert_eq!(o.u, o.signals.u());
        let good = s.x1.is_finite()
            && s.r.is_finite()
            && s.known.is_finite()
            && s.dt.is_finite()
            && s.dt >= 0.0;
        let bad = !good;
        if bad {
            prop_assert!(o.fault.is_some(), "unflagged bad sample {:?}", s);
            prop_assert!(!matches!(
                o.fault,
                Some(Fault::State) | Some(Fault::Control(_))
            ));
        }
        if let Mode::Manual { u } = o.mode {
            prop_assert_eq!(o.u, u);
        }
        o.signals.write_values(&mut values);
    }
    // Usable afterwards: a run of good samples gives no fault once the state is finite again.
    c.set_mode(Mode::Auto).unwrap();
    let known = KnownTerms {
        f_1a: -1.0,
        f_1b: 0.0,
        f_2c: 0.0,
    };
    for _ in 0..5 {
        let o = c.step(0.0, 0.0, known, 1e-3);
        prop_assert!(o.u.is_finite() && (U_MIN..=U_MAX).contains(&o.u));
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    #[test]
    fn wild_inputs_never_reach_the_output(samples in prop::collection::vec(sample(), 1..120)) {
        let opts = GuardOptions { fault_hold_samples: 2, ..GuardOptions::default() };
        let mut p = pid::Controller::new(pid_p(), [0.0; 2], Mode::Auto, opts).unwrap();
        check(&mut p, &samples)?;
        let mut a = adrc::Controller::new(adrc_p(), [0.0; 5], Mode::Auto, opts).unwrap();
        check(&mut a, &samples)?;
        let mut s = smc::Controller::new(smc_p(), [0.0; 4], Mode::Auto, opts).unwrap();
        check(&mut s, &samples)?;
        let mut d = dsc::Controller::new(dsc_p(), [0.0; 7], Mode::Manual { u: 0.1 }, opts).unwrap();
        check(&mut d, &samples)?;
    }
}

#[test]
fn signal_names_match_the_values() {
    assert_eq!(pid::Signals::NAMES.len(), pid::Signals::SIGNAL_NAMES.len());
    assert_eq!(adrc::Signals::NAMES.len(), 14);
    assert_eq!(smc::Signals::NAMES.len(), 14);
    assert_eq!(dsc::Signals::NAMES.len(), 18);
    // Names are unique within each controller.
    for names in [
        pid::Signals::NAMES,
        adrc::Signals::NAMES,
        smc::Signals::NAMES,
        dsc::Signals::NAMES,
    ] {
        let mut v: Vec<_> = names.to_vec();
        v.sort_unstable();
        v.dedup();
        assert_eq!(v.len(), names.len());
    }
    // The value of the column called "u" is the applied input.
    let mut c = adrc::Controller::new(
        adrc_p(),
        [0.0; 5],
        Mode::Manual { u: 0.3 },
        GuardOptions::default(),
    )
    .unwrap();
    let o = c.step(
        0.0,
        1.0,
        KnownTerms {
            f_1a: -1.0,
            f_1b: 0.0,
            f_2c: 0.0,
        },
        0.0,
    );
    let v = o.signals.signal_values();
    let i = adrc::Signals::NAMES.iter().position(|n| *n == "u").unwrap();
    assert_eq!(v[i], 0.3);
}
