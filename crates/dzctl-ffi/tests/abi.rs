//! The C ABI through its Rust declarations: it computes what `dzctl_core::Controller` computes,
//! bit for bit, and bad input gets the status and the field it must.

// It calls the C entry points it tests.
#![allow(unsafe_code)]
#![allow(clippy::result_large_err)] // the error is the C struct itself, as C callers get it

use std::ffi::CStr;
use std::ptr;

use dzctl::*;
use dzctl_core::{Controller, InitialState, KnownTerms, Mode, Options, Params};

/// Table 1, case 2 (as in the core's doc example).
fn params() -> DzctlPaperParams {
    DzctlPaperParams {
        eps: 0.003,
        k_o: 0.2,
        a_2: 10.0,
        gamma_a: 1.0,
        gamma_b: 1.0,
        k_c1: 0.00005,
        k_c2: 0.4,
        tau_t1: 0.001,
        k_f: 0.0031,
        a_m: 2.0,
        b_m: 10.0,
        u_min: 0.0,
        u_max: 0.2,
        f1a_floor: 1e-6,
    }
}

fn core_params(p: &DzctlPaperParams) -> Params {
    Params {
        eps: p.eps,
        k_o: p.k_o,
        a_2: p.a_2,
        gamma_a: p.gamma_a,
        gamma_b: p.gamma_b,
        k_c1: p.k_c1,
        k_c2: p.k_c2,
        tau_t1: p.tau_t1,
        k_f: p.k_f,
        a_m: p.a_m,
        b_m: p.b_m,
        u_min: p.u_min,
        u_max: p.u_max,
        f1a_floor: p.f1a_floor,
    }
}

const INIT: DzctlPaperInit = DzctlPaperInit {
    x1_hat: 0.0,
    x2_hat: 0.0,
    theta_hat: [0.0; 2],
    t1f: 0.0,
    z1: 0.0,
    y_d: 0.0,
};

fn empty_error() -> DzctlError {
    DzctlError {
        status: DzctlStatus::DzctlOk,
        value: 0.0,
        field: [0; DZCTL_FIELD_LEN],
        message: [0; DZCTL_MESSAGE_LEN],
    }
}

fn field(e: &DzctlError) -> String {
    // SAFETY: the library NUL-terminates the buffer.
    unsafe { CStr::from_ptr(e.field.as_ptr()) }
        .to_string_lossy()
        .into_owned()
}

fn message(e: &DzctlError) -> String {
    // SAFETY: the library NUL-terminates the buffer.
    unsafe { CStr::from_ptr(e.message.as_ptr()) }
        .to_string_lossy()
        .into_owned()
}

fn new(p: &DzctlPaperParams, mode: u32, u: f64) -> Result<*mut DzctlController, DzctlError> {
    let mut h = ptr::null_mut();
    let mut e = empty_error();
    // SAFETY: every pointer is valid for the call.
    let s = unsafe { dzctl_paper_new(p, &INIT, ptr::null(), mode, u, &mut h, &mut e) };
    if s == DzctlStatus::DzctlOk {
        assert!(!h.is_null());
        Ok(h)
    } else {
        assert!(h.is_null());
        assert_eq!(e.status, s);
        Err(e)
    }
}

fn known(x1: f64) -> DzctlKnownTerms {
    DzctlKnownTerms {
        f_1a: -(3.0 - x1) / 2.0,
        f_1b: 0.0,
        f_2c: 0.0,
    }
}

fn signals() -> DzctlSignals {
    // SAFETY: all-zero is a valid DzctlSignals (plain data); then initialised by the library.
    let mut s: DzctlSignals = unsafe { std::mem::zeroed() };
    // SAFETY: valid for writes.
    unsafe { dzctl_signals_init(&mut s) };
    s
}

/// A measurement trajectory with a mode switch at sample 500 and faults in it.
fn run_ffi(h: *mut DzctlController, n: usize) -> Vec<(f64, DzctlSignals)> {
    let mut out = Vec::new();
    for k in 0..n {
        if k == 500 {
            // SAFETY: live handle.
            assert_eq!(
                unsafe { dzctl_set_mode(h, DZCTL_MODE_AUTO, 0.0, ptr::null_mut()) },
                DzctlStatus::DzctlOk
            );
        }
        let t = k as f64 * 0.004;
        let mut x1 = 0.01 * (1.0 - (-t).exp());
        if k % 97 == 13 {
            x1 = f64::NAN;
        }
        let mut s = signals();
        // SAFETY: live handle, valid signals.
        let u = unsafe { dzctl_step(h, x1, 0.012, known(x1), 0.004, &mut s) };
        out.push((u, s));
    }
    out
}

#[test]
fn step_is_the_core_controller_bit_for_bit() {
    let p = params();
    let h = new(&p, DZCTL_MODE_MANUAL, 0.05).expect("valid parameters");
    let ffi = run_ffi(h, 2000);
    let init = InitialState {
        x1_hat: 0.0,
        x2_hat: 0.0,
        theta_hat: [0.0; 2],
        t1f: 0.0,
        z1: 0.0,
        y_d: 0.0,
    };
    let mut c = Controller::new(
        core_params(&p),
        init,
        Mode::Manual { u: 0.05 },
        Options::default(),
    )
    .unwrap();
    let mut faults = 0;
    let mut distinct = std::collections::BTreeSet::new();
    for (k, (u, s)) in ffi.iter().enumerate() {
        if k == 500 {
            c.set_mode(Mode::Auto).unwrap();
        }
        let t = k as f64 * 0.004;
        let mut x1 = 0.01 * (1.0 - (-t).exp());
        if k % 97 == 13 {
            x1 = f64::NAN;
        }
        let kn = known(x1);
        let o = c.step(
            x1,
            0.012,
            KnownTerms {
                f_1a: kn.f_1a,
                f_1b: kn.f_1b,
                f_2c: kn.f_2c,
            },
            0.004,
        );
        assert_eq!(u.to_bits(), o.u().to_bits(), "u at sample {k}");
        assert_eq!(s.u.to_bits(), o.u().to_bits());
        assert_eq!(s.u_nc.to_bits(), o.signals.u_nc.to_bits(), "u_nc at {k}");
        assert_eq!(s.e2.to_bits(), o.signals.e2.to_bits(), "e2 at {k}");
        assert_eq!(s.theta_hat[1].to_bits(), o.signals.theta_hat[1].to_bits());
        assert_eq!(
            s.fault != DZCTL_FAULT_NONE,
            o.fault.is_some(),
            "fault at {k}"
        );
        assert_eq!(s.consecutive_faults, o.consecutive_faults);
        assert_eq!(s.mode == DZCTL_MODE_AUTO, o.mode == Mode::Auto);
        if s.fault == DZCTL_FAULT_MEASUREMENT {
            assert!(s.fault_value.is_nan());
            faults += 1;
        }
        distinct.insert(u.to_bits());
        assert!(u.is_finite() && *u >= p.u_min && *u <= p.u_max);
    }
    assert!(faults > 10, "the trajectory has faults: {faults}");
    assert!(
        distinct.len() > 1000,
        "and a varying input: {}",
        distinct.len()
    );
    // SAFETY: live handle from dzctl_paper_new.
    unsafe { dzctl_free(h) };
}

#[test]
fn reset_replays_the_same_trajectory() {
    let h = new(&params(), DZCTL_MODE_MANUAL, 0.05).unwrap();
    let a = run_ffi(h, 700);
    // SAFETY: live handle.
    assert_eq!(
        unsafe { dzctl_reset(h, ptr::null_mut()) },
        DzctlStatus::DzctlOk
    );
    // SAFETY: live handle.
    assert_eq!(unsafe { dzctl_mode(h) }, DZCTL_MODE_MANUAL);
    let b = run_ffi(h, 700);
    for (k, (x, y)) in a.iter().zip(&b).enumerate() {
        assert_eq!(x.0.to_bits(), y.0.to_bits(), "sample {k}");
    }
    // SAFETY: live handle.
    unsafe { dzctl_free(h) };
}

#[test]
fn a_bad_parameter_is_named_with_its_value() {
    let mut p = params();
    p.eps = -0.5;
    let e = new(&p, DZCTL_MODE_AUTO, 0.0).unwrap_err();
    assert_eq!(e.status, DzctlStatus::DzctlInvalidArgument);
    assert_eq!(field(&e), "eps");
    assert_eq!(e.value, -0.5);
    assert!(message(&e).contains("must be > 0"), "{}", message(&e));

    let mut p = params();
    p.u_max = f64::INFINITY;
    let e = new(&p, DZCTL_MODE_AUTO, 0.0).unwrap_err();
    assert_eq!(field(&e), "u_max");

    let e = new(&params(), DZCTL_MODE_MANUAL, 0.5).unwrap_err();
    assert_eq!(field(&e), "manual_u");
    assert_eq!(e.value, 0.5);

    let e = new(&params(), 7, 0.0).unwrap_err();
    assert_eq!(field(&e), "mode");
}

#[test]
fn options_are_read_by_struct_size_and_checked() {
    let mut o: DzctlOptions = DzctlOptions {
        struct_size: 0,
        manual_filters: 0,
        fault_hold_samples: 0,
        max_substeps: 0,
        fault_fallback_u: 0.0,
        max_substep: 0.0,
        x1_min: 0.0,
        x1_max: 0.0,
        x1_max_rate: 0.0,
        x1_reanchor_samples: 0,
        r_min: 0.0,
        r_max: 0.0,
        max_dt: 0.0,
        theta_max: [0.0; 2],
    };
    // SAFETY: valid for writes.
    unsafe { dzctl_options_default(&mut o) };
    assert_eq!(o.struct_size as usize, std::mem::size_of::<DzctlOptions>());
    assert_eq!(o.fault_hold_samples, 10);
    assert!(o.fault_fallback_u.is_nan());
    let try_new = |o: &DzctlOptions| {
        let mut h = ptr::null_mut();
        let mut e = empty_error();
        // SAFETY: valid pointers.
        let s =
            unsafe { dzctl_paper_new(&params(), &INIT, o, DZCTL_MODE_AUTO, 0.0, &mut h, &mut e) };
        // SAFETY: null or a live handle.
        unsafe { dzctl_free(h) };
        (s, e)
    };
    assert_eq!(try_new(&o).0, DzctlStatus::DzctlOk);

    let mut bad = o;
    bad.struct_size = 12;
    let (s, e) = try_new(&bad);
    assert_eq!(s, DzctlStatus::DzctlBadStructSize);
    assert_eq!(field(&e), "struct_size");
    assert_eq!(e.value, 12.0);

    let mut bad = o;
    bad.fault_fallback_u = 0.3;
    let (s, e) = try_new(&bad);
    assert_eq!(s, DzctlStatus::DzctlInvalidArgument);
    assert_eq!(field(&e), "fault_fallback_u");

    let mut bad = o;
    bad.max_substeps = 0;
    assert_eq!(field(&try_new(&bad).1), "max_substeps");

    let mut bad = o;
    bad.manual_filters = 2;
    assert_eq!(field(&try_new(&bad).1), "manual_filters");

    // a caller built against the first version (no guard fields) gets the guards off
    let mut v1 = o;
    v1.struct_size = DZCTL_OPTIONS_V1_SIZE;
    v1.x1_min = 0.0;
    v1.x1_max = 1.0;
    assert_eq!(try_new(&v1).0, DzctlStatus::DzctlOk);

    let mut bad = o;
    bad.x1_reanchor_samples = 1;
    assert_eq!(try_new(&bad).0, DzctlStatus::DzctlInvalidArgument);
}

/// The plausibility guards of the core are reachable from C: a measurement outside
/// `x1_min..x1_max` is flagged with its code and value and the input is held.
#[test]
fn range_guard_flags_an_outlier() {
    let mut o = DzctlOptions {
        struct_size: 0,
        manual_filters: 0,
        fault_hold_samples: 0,
        max_substeps: 0,
        fault_fallback_u: 0.0,
        max_substep: 0.0,
        x1_min: 0.0,
        x1_max: 0.0,
        x1_max_rate: 0.0,
        x1_reanchor_samples: 0,
        r_min: 0.0,
        r_max: 0.0,
        max_dt: 0.0,
        theta_max: [0.0; 2],
    };
    // SAFETY: valid for writes.
    unsafe { dzctl_options_default(&mut o) };
    assert!(
        o.x1_min.is_nan() && o.max_dt.is_nan(),
        "guards default to off"
    );
    o.x1_min = -0.1;
    o.x1_max = 1.0;
    let mut h = ptr::null_mut();
    let mut e = empty_error();
    // SAFETY: valid pointers.
    let s = unsafe { dzctl_paper_new(&params(), &INIT, &o, DZCTL_MODE_AUTO, 0.0, &mut h, &mut e) };
    assert_eq!(s, DzctlStatus::DzctlOk);
    let known = DzctlKnownTerms {
        f_1a: -1.5,
        f_1b: 0.0,
        f_2c: 0.0,
    };
    let mut sig = signals();
    // SAFETY: live handle, valid signals.
    let u0 = unsafe { dzctl_step(h, 0.0, 0.01, known, 0.0, &mut sig) };
    // SAFETY: as above.
    let u1 = unsafe { dzctl_step(h, 1e10, 0.01, known, 0.01, &mut sig) };
    assert_eq!(sig.fault, DZCTL_FAULT_OUT_OF_RANGE);
    assert_eq!(sig.fault_value, 1e10);
    assert_eq!(u1, u0, "input held");
    // SAFETY: live handle.
    unsafe { dzctl_free(h) };
}

#[test]
fn fault_fallback_is_applied_after_the_hold() {
    let mut o = DzctlOptions {
        struct_size: 0,
        manual_filters: 0,
        fault_hold_samples: 0,
        max_substeps: 0,
        fault_fallback_u: 0.0,
        max_substep: 0.0,
        x1_min: 0.0,
        x1_max: 0.0,
        x1_max_rate: 0.0,
        x1_reanchor_samples: 0,
        r_min: 0.0,
        r_max: 0.0,
        max_dt: 0.0,
        theta_max: [0.0; 2],
    };
    // SAFETY: valid for writes.
    unsafe { dzctl_options_default(&mut o) };
    o.fault_hold_samples = 3;
    o.fault_fallback_u = 0.15;
    let mut h = ptr::null_mut();
    // SAFETY: valid pointers.
    let s = unsafe {
        dzctl_paper_new(
            &params(),
            &INIT,
            &o,
            DZCTL_MODE_AUTO,
            0.0,
            &mut h,
            ptr::null_mut(),
        )
    };
    assert_eq!(s, DzctlStatus::DzctlOk);
    let mut sig = signals();
    // SAFETY: live handle.
    let u0 = unsafe { dzctl_step(h, 0.0, 0.01, known(0.0), 0.0, &mut sig) };
    assert!(u0 != 0.15, "u0 = {u0}");
    let mut us = Vec::new();
    for _ in 0..5 {
        // SAFETY: live handle.
        us.push(unsafe { dzctl_step(h, f64::NAN, 0.0, known(0.0), 0.01, &mut sig) });
        assert_eq!(sig.fault, DZCTL_FAULT_MEASUREMENT);
    }
    assert_eq!(us, vec![u0, u0, u0, 0.15, 0.15]);
    assert_ne!(sig.flags & DZCTL_FLAG_FALLBACK, 0);
    // SAFETY: live handle.
    unsafe { dzctl_free(h) };
}

#[test]
fn in_place_storage_is_checked_and_works() {
    let size = dzctl_controller_size();
    let align = dzctl_controller_align();
    assert!(align >= 8);
    let mut buf = vec![0u64; size / 8 + 2];
    let mut h = ptr::null_mut();
    let mut e = empty_error();
    // One byte past an aligned start: misaligned.
    // SAFETY: the buffer has room for `size` bytes after the offset.
    let s = unsafe {
        dzctl_paper_init(
            (buf.as_mut_ptr() as *mut u8).add(1).cast(),
            size,
            &params(),
            &INIT,
            ptr::null(),
            DZCTL_MODE_AUTO,
            0.0,
            &mut h,
            &mut e,
        )
    };
    assert_eq!(s, DzctlStatus::DzctlBadStorage);
    assert!(h.is_null());
    // SAFETY: as above.
    let s = unsafe {
        dzctl_paper_init(
            buf.as_mut_ptr().cast(),
            size - 1,
            &params(),
            &INIT,
            ptr::null(),
            DZCTL_MODE_AUTO,
            0.0,
            &mut h,
            &mut e,
        )
    };
    assert_eq!(s, DzctlStatus::DzctlBadStorage);
    // SAFETY: aligned, large enough.
    let s = unsafe {
        dzctl_paper_init(
            buf.as_mut_ptr().cast(),
            size,
            &params(),
            &INIT,
            ptr::null(),
            DZCTL_MODE_MANUAL,
            0.05,
            &mut h,
            &mut e,
        )
    };
    assert_eq!(s, DzctlStatus::DzctlOk);
    assert_eq!(h as usize, buf.as_ptr() as usize);
    // SAFETY: live handle.
    assert_eq!(unsafe { dzctl_kind(h) }, DZCTL_KIND_PAPER);
    let heap = new(&params(), DZCTL_MODE_MANUAL, 0.05).unwrap();
    let a = run_ffi(h, 600);
    let b = run_ffi(heap, 600);
    assert!(a
        .iter()
        .zip(&b)
        .all(|(x, y)| x.0.to_bits() == y.0.to_bits()));
    // SAFETY: live heap handle; the in-place one needs no freeing.
    unsafe { dzctl_free(heap) };
}

#[test]
fn null_pointers_are_reported_not_dereferenced() {
    let mut h = ptr::null_mut();
    let mut e = empty_error();
    // SAFETY: null params is the case under test.
    let s = unsafe { dzctl_paper_new(ptr::null(), &INIT, ptr::null(), 0, 0.0, &mut h, &mut e) };
    assert_eq!(s, DzctlStatus::DzctlNullPointer);
    assert_eq!(field(&e), "params");
    // SAFETY: null handle is the case under test.
    let u = unsafe { dzctl_step(ptr::null_mut(), 0.0, 0.0, known(0.0), 0.0, ptr::null_mut()) };
    assert!(u.is_nan());
    // SAFETY: as above.
    assert_eq!(
        unsafe { dzctl_set_mode(ptr::null_mut(), 0, 0.0, ptr::null_mut()) },
        DzctlStatus::DzctlNullPointer
    );
    // SAFETY: as above.
    assert_eq!(unsafe { dzctl_kind(ptr::null()) }, 0);
}

#[test]
fn a_short_signals_struct_is_not_written() {
    let h = new(&params(), DZCTL_MODE_MANUAL, 0.05).unwrap();
    let mut s = signals();
    s.struct_size = 8;
    s.u = -1.0;
    // SAFETY: live handle; the struct is full size, only its struct_size is short.
    let u = unsafe { dzctl_step(h, 0.0, 0.0, known(0.0), 0.0, &mut s) };
    assert_eq!(u, 0.05);
    assert_eq!(s.u, -1.0);
    // SAFETY: live handle.
    unsafe { dzctl_free(h) };
}
