//! # dzctl-ffi
//!
//! A C ABI over the sampled-data controller [`dzctl_core::Controller`]; the header is
//! `include/dzctl.h`, generated from this file by cbindgen (the test `header_is_current` fails when
//! the committed header is stale).
//!
//! # Shape of the API
//! - A controller is an opaque handle, [`DzctlController`]. Each controller *kind* has its own
//!   constructor taking its own parameter struct ([`dzctl_paper_new`] for the paper's controller);
//!   everything else ([`dzctl_step`], [`dzctl_set_mode`], [`dzctl_reset`], [`dzctl_free`]) is
//!   shared by every kind, and [`dzctl_kind`] says which kind a handle is. Further kinds add a
//!   constructor and a `DZCTL_KIND_*` constant; nothing existing changes.
//! - Structs that may grow ([`DzctlOptions`], [`DzctlSignals`]) start with `struct_size`, which the
//!   caller sets to `sizeof` of the struct it was compiled with (the `*_init`/`*_default`
//!   functions do so). Fields are only ever appended: the library reads (or writes) the prefix the
//!   caller knows and uses defaults for the rest, so a program built against an older header keeps
//!   working with a newer library.
//! - Errors are a [`DzctlStatus`] plus, when the caller passes one, a [`DzctlError`] naming the
//!   field and its value, with a message, in fixed-size buffers (nothing to free).
//! - [`dzctl_step`] returns the input to apply. It never allocates; with the `std` feature every
//!   entry point that runs controller code runs under `catch_unwind`, and a handle that panicked
//!   outputs its fallback input until [`dzctl_reset`].
//! - Without the `std` feature the crate is `no_std` (for firmware): handles live in storage the
//!   caller provides ([`dzctl_paper_init`], sized by [`dzctl_controller_size`] and aligned to
//!   [`dzctl_controller_align`]).
//!
//! All functions are thread-compatible: one handle must not be used from two threads at once;
//! distinct handles are independent.
#![cfg_attr(not(feature = "std"), no_std)]
// The C entry points (the workspace denies unsafe code elsewhere).
#![allow(unsafe_code)]

use core::ffi::c_char;
use core::mem::{align_of, size_of};
use core::ptr;

use dzctl_core::{
    Controller, Fault, FilterPolicy, InitialState, KnownTerms, Mode, Options, ParamError, Params,
    Signals,
};

/// Result of a call.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DzctlStatus {
    /// Success.
    DzctlOk = 0,
    /// A parameter, initial state, option or manual input was rejected (the error names it).
    DzctlInvalidArgument = 1,
    /// A required pointer was null.
    DzctlNullPointer = 2,
    /// A `struct_size` this library does not know (a newer header than the library, or unset).
    DzctlBadStructSize = 3,
    /// Caller-provided storage too small or misaligned.
    DzctlBadStorage = 4,
    /// The call panicked inside the library (a defect; the handle now outputs its fallback).
    DzctlPanic = 5,
}

/// Controller kind: the observer-based adaptive controller of Rincón, Restrepo & Hoyos (2021).
pub const DZCTL_KIND_PAPER: u32 = 1;

/// Mode: closed loop.
pub const DZCTL_MODE_AUTO: u32 = 0;
/// Mode: open loop with a given applied input.
pub const DZCTL_MODE_MANUAL: u32 = 1;

/// Manual-mode filter policy: reference model and T_1f held, started bumplessly on closing.
pub const DZCTL_FILTERS_HOLD: u32 = 0;
/// Manual-mode filter policy: reference model and T_1f run as in closed loop.
pub const DZCTL_FILTERS_RUN: u32 = 1;

/// Fault code: none.
pub const DZCTL_FAULT_NONE: u32 = 0;
/// Fault code: the measurement x1 was not finite.
pub const DZCTL_FAULT_MEASUREMENT: u32 = 1;
/// Fault code: the command r was not finite.
pub const DZCTL_FAULT_COMMAND: u32 = 2;
/// Fault code: a known term was not finite.
pub const DZCTL_FAULT_KNOWN_TERM: u32 = 3;
/// Fault code: the sample time was negative or not finite.
pub const DZCTL_FAULT_SAMPLE_TIME: u32 = 4;
/// Fault code: integration gave a non-finite state (the previous state was kept).
pub const DZCTL_FAULT_STATE: u32 = 5;
/// Fault code: the control law gave a non-finite u_nc.
pub const DZCTL_FAULT_CONTROL: u32 = 6;
/// Fault code: the handle panicked earlier (a defect) and outputs its fallback until reset.
pub const DZCTL_FAULT_POISONED: u32 = 7;
/// Fault code: the measurement or the command lay outside its plausible range
/// (`x1_min..x1_max`, `r_min..r_max` of [`DzctlOptions`]); `fault_value` is the value.
pub const DZCTL_FAULT_OUT_OF_RANGE: u32 = 8;
/// Fault code: the measurement changed faster than `x1_max_rate`; `fault_value` is the value.
pub const DZCTL_FAULT_RATE: u32 = 9;
/// Fault code: the time since the last sample exceeded `max_dt`; `fault_value` is that time.
pub const DZCTL_FAULT_SAMPLE_TIME_TOO_LONG: u32 = 10;
/// Fault code: a fault this version of the header does not name yet.
pub const DZCTL_FAULT_OTHER: u32 = 255;

/// Flag in [`DzctlSignals::flags`]: `−f_1a` fell below `f1a_floor` and the floor was used.
pub const DZCTL_FLAG_F1A_CLAMPED: u32 = 1;
/// Flag in [`DzctlSignals::flags`]: in auto mode, u_nc lay outside `[u_min, u_max]`.
pub const DZCTL_FLAG_SATURATED: u32 = 2;
/// Flag in [`DzctlSignals::flags`]: the fault fallback input is applied.
pub const DZCTL_FLAG_FALLBACK: u32 = 4;

/// Length of [`DzctlError::field`], terminating NUL included.
pub const DZCTL_FIELD_LEN: usize = 32;
/// Length of [`DzctlError::message`], terminating NUL included.
pub const DZCTL_MESSAGE_LEN: usize = 160;

/// Parameters of the paper's controller (Theorems 1 and 2); the fields and their constraints are
/// those of [`dzctl_core::Params`].
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DzctlPaperParams {
    /// ε: dead-zone width (eqs. 28, 61, 82), > 0.
    pub eps: f64,
    /// k_o: observer gain (eq. 48), > 0.
    pub k_o: f64,
    /// a_2: observer pole of x̂2 (eq. 7b), > 0.
    pub a_2: f64,
    /// γ_a: first entry of Γ (eq. 54), > 0.
    pub gamma_a: f64,
    /// γ_b: second entry of Γ (eq. 54), > 0.
    pub gamma_b: f64,
    /// k_c1: gain on e1 in T_1 (eq. 67), > 0.
    pub k_c1: f64,
    /// k_c2: gain on e2 (eq. 85), > 0.
    pub k_c2: f64,
    /// τ_T1: time constant of the T_1 filter (eq. 76), > 0.
    pub tau_t1: f64,
    /// k_f: robustness term of T_1 (eq. 67), > 0.
    pub k_f: f64,
    /// a_m: reference-model pole, > 0.
    pub a_m: f64,
    /// b_m: known control gain (eqs. 7b, 85), finite and non-zero.
    pub b_m: f64,
    /// u_min: lower input limit (eq. 2).
    pub u_min: f64,
    /// u_max: upper input limit (eq. 2), > u_min.
    pub u_max: f64,
    /// Smallest `−f_1a` divided by in T_1 (eq. 67), > 0.
    pub f1a_floor: f64,
}

/// Initial observer and controller states of the paper's controller
/// ([`dzctl_core::InitialState`]).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DzctlPaperInit {
    /// x̂1(t0), eq. (7a).
    pub x1_hat: f64,
    /// x̂2(t0), eq. (7b).
    pub x2_hat: f64,
    /// θ̂(t0), eq. (54).
    pub theta_hat: [f64; 2],
    /// T_1f(t0), eq. (76), ≥ 0.
    pub t1f: f64,
    /// First reference-model filter state.
    pub z1: f64,
    /// y_d(t0).
    pub y_d: f64,
}

/// Options of the sampled-data controller ([`dzctl_core::Options`]). Fill with
/// [`dzctl_options_default`], then change fields.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DzctlOptions {
    /// `sizeof(DzctlOptions)` as the caller knows it.
    pub struct_size: u32,
    /// `DZCTL_FILTERS_HOLD` (default) or `DZCTL_FILTERS_RUN`.
    pub manual_filters: u32,
    /// Consecutive faulty samples during which the last `u` is held (default 10).
    pub fault_hold_samples: u32,
    /// Most integration sub-steps in one sample, ≥ 1 (default 64).
    pub max_substeps: u32,
    /// Input applied after `fault_hold_samples` faults; NaN means `u_min` (default NaN).
    pub fault_fallback_u: f64,
    /// Longest integration sub-step; NaN means `10·τ_T1` (default NaN).
    pub max_substep: f64,
    /// Plausible range of the measurement; NaN in either end means no range guard (default).
    pub x1_min: f64,
    /// Upper end of the measurement's plausible range.
    pub x1_max: f64,
    /// Largest plausible |Δx1|/Δt; NaN means no rate guard (default).
    pub x1_max_rate: f64,
    /// Consecutive rate-rejected samples that agree before they are accepted as the new level
    /// (≥ 2, default 5).
    pub x1_reanchor_samples: u32,
    /// Plausible range of the command; NaN in either end means no range guard (default).
    pub r_min: f64,
    /// Upper end of the command's plausible range.
    pub r_max: f64,
    /// Longest time between samples that is integrated; NaN means no limit (default).
    pub max_dt: f64,
    /// Projection bound of θ̂ (a departure from the paper, see `dzctl_core::Options`); NaN in
    /// either means no projection (default).
    pub theta_max: [f64; 2],
}

/// Size of the first version of [`DzctlOptions`]; the library accepts any size from this one up
/// to its own `sizeof`.
pub const DZCTL_OPTIONS_V1_SIZE: u32 = 32;
/// Size of the second version of [`DzctlOptions`] (the plausibility guards appended).
pub const DZCTL_OPTIONS_V2_SIZE: u32 = 104;
/// Size of the first version of [`DzctlSignals`].
pub const DZCTL_SIGNALS_V1_SIZE: u32 = 184;

/// Known model terms of Model (4) at the sample ([`dzctl_core::KnownTerms`]).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DzctlKnownTerms {
    /// f_1a (the design needs `−f_1a > 0`).
    pub f_1a: f64,
    /// f_1b.
    pub f_1b: f64,
    /// f_2c.
    pub f_2c: f64,
}

/// Every signal of one sample. Set `struct_size` (with [`dzctl_signals_init`]) before passing it
/// to [`dzctl_step`]. Signals a controller kind does not have are NaN.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DzctlSignals {
    /// `sizeof(DzctlSignals)` as the caller knows it.
    pub struct_size: u32,
    /// `DZCTL_MODE_AUTO` or `DZCTL_MODE_MANUAL`: the mode in force.
    pub mode: u32,
    /// `DZCTL_FAULT_*` code of this sample.
    pub fault: u32,
    /// Consecutive faulty samples up to and including this one.
    pub consecutive_faults: u32,
    /// `DZCTL_FLAG_*` bits.
    pub flags: u32,
    /// Padding (zero).
    pub reserved: u32,
    /// The offending value of a fault (NaN when none).
    pub fault_value: f64,
    /// The applied input u (eq. 2), to hold until the next sample.
    pub u: f64,
    /// u_nc (eq. 85).
    pub u_nc: f64,
    /// Measured x1.
    pub x1: f64,
    /// x̂1.
    pub x1_hat: f64,
    /// x̂2.
    pub x2_hat: f64,
    /// θ̂.
    pub theta_hat: [f64; 2],
    /// x̄1 = x̂1 − x1.
    pub x1_bar: f64,
    /// f_v1 (eq. 28).
    pub f_v1: f64,
    /// sat_x1 (eq. 46).
    pub sat_x1: f64,
    /// y_d.
    pub y_d: f64,
    /// ẏ_d.
    pub yd_dot: f64,
    /// e1 (eq. 58).
    pub e1: f64,
    /// sat_e1 (eq. 69).
    pub sat_e1: f64,
    /// T_1 (eq. 67).
    pub t1: f64,
    /// T_1f (eq. 76).
    pub t1f: f64,
    /// x_2df (eq. 75).
    pub x2df: f64,
    /// dx_2df/dt (eq. 80).
    pub dx2df: f64,
    /// e2 (eq. 74).
    pub e2: f64,
}

/// A rejected call: status, field and value, and a message (NUL-terminated, truncated to fit).
#[repr(C)]
#[derive(Clone, Copy, Debug)]
pub struct DzctlError {
    /// The status also returned by the call.
    pub status: DzctlStatus,
    /// The offending value (NaN when there is none).
    pub value: f64,
    /// Name of the offending field, as in the parameter structs (`"eps"`, `"manual_u"`, …).
    pub field: [c_char; DZCTL_FIELD_LEN],
    /// What is wrong, for people.
    pub message: [c_char; DZCTL_MESSAGE_LEN],
}

/// A controller of any kind (opaque to C).
pub struct DzctlController {
    inner: Inner,
    /// The input output while poisoned (the fault fallback).
    fallback_u: f64,
    /// A call panicked: output `fallback_u` until reset.
    poisoned: bool,
}

enum Inner {
    Paper {
        ctrl: Controller,
        params: Params,
        init: InitialState,
        opts: Options,
        mode0: Mode,
    },
}

// ---- small helpers ------------------------------------------------------------------------

/// Writes `s` into `buf` as a NUL-terminated string, truncated to fit.
fn write_cstr(buf: &mut [c_char], s: &str) {
    let n = s.len().min(buf.len().saturating_sub(1));
    for (d, b) in buf.iter_mut().zip(s.as_bytes()[..n].iter()) {
        *d = *b as c_char;
    }
    if let Some(last) = buf.get_mut(n) {
        *last = 0;
    }
}

/// A `core::fmt::Write` into a fixed buffer, truncating silently.
struct FixedWriter<'a> {
    buf: &'a mut [c_char],
    len: usize,
}

impl core::fmt::Write for FixedWriter<'_> {
    fn write_str(&mut self, s: &str) -> core::fmt::Result {
        let room = self.buf.len().saturating_sub(1).saturating_sub(self.len);
        // Truncate at a character boundary so the message stays valid UTF-8.
        let mut n = s.len().min(room);
        while n > 0 && !s.is_char_boundary(n) {
            n -= 1;
        }
        for (i, b) in s.as_bytes()[..n].iter().enumerate() {
            self.buf[self.len + i] = *b as c_char;
        }
        self.len += n;
        if let Some(last) = self.buf.get_mut(self.len) {
            *last = 0;
        }
        Ok(())
    }
}

/// Fills `*err` (when non-null) and returns `status`.
///
/// # Safety
/// `err` is null or valid for writes of a `DzctlError`.
unsafe fn report(
    err: *mut DzctlError,
    status: DzctlStatus,
    field: &str,
    value: f64,
    msg: core::fmt::Arguments<'_>,
) -> DzctlStatus {
    if !err.is_null() {
        let mut e = DzctlError {
            status,
            value,
            field: [0; DZCTL_FIELD_LEN],
            message: [0; DZCTL_MESSAGE_LEN],
        };
        write_cstr(&mut e.field, field);
        let mut w = FixedWriter {
            buf: &mut e.message,
            len: 0,
        };
        let _ = core::fmt::write(&mut w, msg);
        // SAFETY: `err` is non-null and valid for writes by the caller's contract.
        unsafe { ptr::write(err, e) };
    }
    status
}

/// Reports a [`ParamError`].
///
/// # Safety
/// As [`report`].
unsafe fn report_param(err: *mut DzctlError, e: &ParamError) -> DzctlStatus {
    // SAFETY: forwarded contract.
    unsafe {
        report(
            err,
            DzctlStatus::DzctlInvalidArgument,
            e.field,
            e.value,
            format_args!("{e}"),
        )
    }
}

/// Runs `f`, turning a panic into `on_panic` (with `std`; without it panics abort).
#[cfg(feature = "std")]
fn guard<R>(f: impl FnOnce() -> R, on_panic: impl FnOnce() -> R) -> R {
    match std::panic::catch_unwind(std::panic::AssertUnwindSafe(f)) {
        Ok(r) => r,
        Err(_) => on_panic(),
    }
}

/// Runs `f` (no unwinding without `std`: the target's panic strategy is abort).
#[cfg(not(feature = "std"))]
fn guard<R>(f: impl FnOnce() -> R, _on_panic: impl FnOnce() -> R) -> R {
    f()
}

fn to_params(p: &DzctlPaperParams) -> Params {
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

fn to_init(i: &DzctlPaperInit) -> InitialState {
    InitialState {
        x1_hat: i.x1_hat,
        x2_hat: i.x2_hat,
        theta_hat: i.theta_hat,
        t1f: i.t1f,
        z1: i.z1,
        y_d: i.y_d,
    }
}

fn default_options() -> DzctlOptions {
    let d = Options::default();
    DzctlOptions {
        struct_size: size_of::<DzctlOptions>() as u32,
        manual_filters: match d.manual_filters {
            FilterPolicy::Hold => DZCTL_FILTERS_HOLD,
            FilterPolicy::Run => DZCTL_FILTERS_RUN,
        },
        fault_hold_samples: d.fault_hold_samples,
        max_substeps: d.max_substeps,
        fault_fallback_u: d.fault_fallback_u.unwrap_or(f64::NAN),
        max_substep: d.max_substep.unwrap_or(f64::NAN),
        x1_min: d.x1_range.map_or(f64::NAN, |r| r.0),
        x1_max: d.x1_range.map_or(f64::NAN, |r| r.1),
        x1_max_rate: d.x1_max_rate.unwrap_or(f64::NAN),
        x1_reanchor_samples: d.x1_reanchor_samples,
        r_min: d.r_range.map_or(f64::NAN, |r| r.0),
        r_max: d.r_range.map_or(f64::NAN, |r| r.1),
        max_dt: d.max_dt.unwrap_or(f64::NAN),
        theta_max: d.theta_max.unwrap_or([f64::NAN; 2]),
    }
}

/// A pair of C doubles as an optional range: NaN in either end is "none".
fn range(lo: f64, hi: f64) -> Option<(f64, f64)> {
    (!lo.is_nan() && !hi.is_nan()).then_some((lo, hi))
}

/// A C double as an optional value: NaN is "none".
fn opt(v: f64) -> Option<f64> {
    (!v.is_nan()).then_some(v)
}

/// Reads the caller's options (null: defaults), the prefix it knows, the rest defaulted.
/// Option fields the core gains later keep their defaults until they are added here (hence the
/// struct update, needless today).
///
/// # Safety
/// `opts` is null or points to at least `opts->struct_size` readable bytes, the first four being
/// `struct_size`.
#[allow(clippy::needless_update)]
unsafe fn read_options(
    opts: *const DzctlOptions,
    err: *mut DzctlError,
) -> Result<Options, DzctlStatus> {
    let mut o = default_options();
    if !opts.is_null() {
        // SAFETY: non-null; the first field is a u32 by the caller's contract.
        let size = unsafe { ptr::read_unaligned(opts as *const u32) };
        if size < DZCTL_OPTIONS_V1_SIZE || size as usize > size_of::<DzctlOptions>() {
            // SAFETY: `err` contract forwarded.
            return Err(unsafe {
                report(
                    err,
                    DzctlStatus::DzctlBadStructSize,
                    "struct_size",
                    f64::from(size),
                    format_args!(
                        "DzctlOptions.struct_size = {size}: this library knows {}..={} (use dzctl_options_default)",
                        DZCTL_OPTIONS_V1_SIZE,
                        size_of::<DzctlOptions>()
                    ),
                )
            });
        }
        // SAFETY: `size` bytes are readable (contract) and fit in `o` (checked above); both are
        // plain-old-data with no invalid bit patterns.
        unsafe {
            ptr::copy_nonoverlapping(
                opts as *const u8,
                &mut o as *mut DzctlOptions as *mut u8,
                size as usize,
            );
        }
        o.struct_size = size_of::<DzctlOptions>() as u32;
    }
    let manual_filters = match o.manual_filters {
        DZCTL_FILTERS_HOLD => FilterPolicy::Hold,
        DZCTL_FILTERS_RUN => FilterPolicy::Run,
        v => {
            // SAFETY: `err` contract forwarded.
            return Err(unsafe {
                report(
                    err,
                    DzctlStatus::DzctlInvalidArgument,
                    "manual_filters",
                    f64::from(v),
                    format_args!(
                        "invalid `manual_filters` = {v}: must be DZCTL_FILTERS_HOLD (0) or DZCTL_FILTERS_RUN (1)"
                    ),
                )
            });
        }
    };
    Ok(Options {
        manual_filters,
        fault_hold_samples: o.fault_hold_samples,
        fault_fallback_u: if o.fault_fallback_u.is_nan() {
            None
        } else {
            Some(o.fault_fallback_u)
        },
        max_substep: if o.max_substep.is_nan() {
            None
        } else {
            Some(o.max_substep)
        },
        max_substeps: o.max_substeps,
        x1_range: range(o.x1_min, o.x1_max),
        x1_max_rate: opt(o.x1_max_rate),
        x1_reanchor_samples: o.x1_reanchor_samples,
        r_range: range(o.r_min, o.r_max),
        max_dt: opt(o.max_dt),
        theta_max: (!o.theta_max[0].is_nan() && !o.theta_max[1].is_nan()).then_some(o.theta_max),
        ..Options::default()
    })
}

/// The mode from its code.
///
/// # Safety
/// As [`report`].
unsafe fn read_mode(mode: u32, manual_u: f64, err: *mut DzctlError) -> Result<Mode, DzctlStatus> {
    match mode {
        DZCTL_MODE_AUTO => Ok(Mode::Auto),
        DZCTL_MODE_MANUAL => Ok(Mode::Manual { u: manual_u }),
        v => Err(
            // SAFETY: `err` contract forwarded.
            unsafe {
                report(
                    err,
                    DzctlStatus::DzctlInvalidArgument,
                    "mode",
                    f64::from(v),
                    format_args!(
                        "invalid `mode` = {v}: must be DZCTL_MODE_AUTO (0) or DZCTL_MODE_MANUAL (1)"
                    ),
                )
            },
        ),
    }
}

/// Builds the paper controller's handle, or reports why not.
///
/// # Safety
/// Pointers null or valid for reads; `err` null or valid for writes.
unsafe fn build_paper(
    params: *const DzctlPaperParams,
    init: *const DzctlPaperInit,
    opts: *const DzctlOptions,
    mode: u32,
    manual_u: f64,
    err: *mut DzctlError,
) -> Result<DzctlController, DzctlStatus> {
    if params.is_null() || init.is_null() {
        let field = if params.is_null() { "params" } else { "init" };
        // SAFETY: `err` contract forwarded.
        return Err(unsafe {
            report(
                err,
                DzctlStatus::DzctlNullPointer,
                field,
                f64::NAN,
                format_args!("`{field}` is a null pointer"),
            )
        });
    }
    // SAFETY: non-null and valid for reads by contract; `read_unaligned` tolerates any alignment.
    let (p, i) = unsafe { (ptr::read_unaligned(params), ptr::read_unaligned(init)) };
    let (params, init) = (to_params(&p), to_init(&i));
    // SAFETY: contracts forwarded.
    let opts = unsafe { read_options(opts, err)? };
    // SAFETY: `err` contract forwarded.
    let mode0 = unsafe { read_mode(mode, manual_u, err)? };
    match Controller::new(params, init, mode0, opts) {
        Ok(ctrl) => Ok(DzctlController {
            fallback_u: opts.fault_fallback_u.unwrap_or(params.u_min),
            poisoned: false,
            inner: Inner::Paper {
                ctrl,
                params,
                init,
                opts,
                mode0,
            },
        }),
        // SAFETY: `err` contract forwarded.
        Err(e) => Err(unsafe { report_param(err, &e) }),
    }
}

fn signals_from(sig: &Signals, out: &dzctl_core::Output) -> DzctlSignals {
    let (fault, fault_value) = match out.fault {
        None => (DZCTL_FAULT_NONE, f64::NAN),
        Some(Fault::Measurement(v)) => (DZCTL_FAULT_MEASUREMENT, v),
        Some(Fault::Command(v)) => (DZCTL_FAULT_COMMAND, v),
        Some(Fault::KnownTerm { value, .. }) => (DZCTL_FAULT_KNOWN_TERM, value),
        Some(Fault::SampleTime(v)) => (DZCTL_FAULT_SAMPLE_TIME, v),
        Some(Fault::State) => (DZCTL_FAULT_STATE, f64::NAN),
        Some(Fault::Control(v)) => (DZCTL_FAULT_CONTROL, v),
        Some(Fault::OutOfRange { value, .. }) => (DZCTL_FAULT_OUT_OF_RANGE, value),
        Some(Fault::Rate { value, .. }) => (DZCTL_FAULT_RATE, value),
        Some(Fault::SampleTimeTooLong { dt, .. }) => (DZCTL_FAULT_SAMPLE_TIME_TOO_LONG, dt),
        Some(_) => (DZCTL_FAULT_OTHER, f64::NAN),
    };
    let mut flags = 0;
    if sig.f1a_clamped {
        flags |= DZCTL_FLAG_F1A_CLAMPED;
    }
    if sig.saturated {
        flags |= DZCTL_FLAG_SATURATED;
    }
    if out.fallback_active {
        flags |= DZCTL_FLAG_FALLBACK;
    }
    DzctlSignals {
        struct_size: size_of::<DzctlSignals>() as u32,
        mode: match out.mode {
            Mode::Auto => DZCTL_MODE_AUTO,
            Mode::Manual { .. } => DZCTL_MODE_MANUAL,
        },
        fault,
        consecutive_faults: out.consecutive_faults,
        flags,
        reserved: 0,
        fault_value,
        u: sig.u,
        u_nc: sig.u_nc,
        x1: sig.x1,
        x1_hat: sig.x1_hat,
        x2_hat: sig.x2_hat,
        theta_hat: sig.theta_hat,
        x1_bar: sig.x1_bar,
        f_v1: sig.f_v1,
        sat_x1: sig.sat_x1,
        y_d: sig.y_d,
        yd_dot: sig.yd_dot,
        e1: sig.e1,
        sat_e1: sig.sat_e1,
        t1: sig.t1,
        t1f: sig.t1f,
        x2df: sig.x2df,
        dx2df: sig.dx2df,
        e2: sig.e2,
    }
}

/// The signals of a poisoned handle: only u (the fallback) and the fault code are set.
fn poisoned_signals(u: f64, x1: f64) -> DzctlSignals {
    let nan = f64::NAN;
    DzctlSignals {
        struct_size: size_of::<DzctlSignals>() as u32,
        mode: DZCTL_MODE_MANUAL,
        fault: DZCTL_FAULT_POISONED,
        consecutive_faults: 0,
        flags: DZCTL_FLAG_FALLBACK,
        reserved: 0,
        fault_value: nan,
        u,
        u_nc: nan,
        x1,
        x1_hat: nan,
        x2_hat: nan,
        theta_hat: [nan; 2],
        x1_bar: nan,
        f_v1: nan,
        sat_x1: nan,
        y_d: nan,
        yd_dot: nan,
        e1: nan,
        sat_e1: nan,
        t1: nan,
        t1f: nan,
        x2df: nan,
        dx2df: nan,
        e2: nan,
    }
}

/// Writes the prefix of `s` the caller knows into `out` (nothing when `out` is null or its
/// `struct_size` is below [`DZCTL_SIGNALS_V1_SIZE`]).
///
/// # Safety
/// `out` null or valid for `out->struct_size` bytes of writes.
unsafe fn write_signals(out: *mut DzctlSignals, s: &DzctlSignals) {
    if out.is_null() {
        return;
    }
    // SAFETY: non-null; its first field is a u32 by contract.
    let size = unsafe { ptr::read_unaligned(out as *const u32) };
    if size < DZCTL_SIGNALS_V1_SIZE {
        return;
    }
    let n = (size as usize).min(size_of::<DzctlSignals>());
    // SAFETY: `n` ≤ both sizes; the caller provides `size` writable bytes; the caller's
    // `struct_size` is kept (the first 4 bytes are skipped).
    unsafe {
        ptr::copy_nonoverlapping(
            (s as *const DzctlSignals as *const u8).add(4),
            (out as *mut u8).add(4),
            n - 4,
        );
    }
}

// ---- the C ABI ----------------------------------------------------------------------------

/// The library version as `major * 10000 + minor * 100 + patch`.
#[no_mangle]
pub extern "C" fn dzctl_version() -> u32 {
    let v = |s: &str| s.parse::<u32>().unwrap_or(0);
    v(env!("CARGO_PKG_VERSION_MAJOR")) * 10000
        + v(env!("CARGO_PKG_VERSION_MINOR")) * 100
        + v(env!("CARGO_PKG_VERSION_PATCH"))
}

/// Fills `*opts` with the defaults (and its `struct_size`). Does nothing when `opts` is null.
///
/// # Safety
/// `opts` null or valid for writes of a `DzctlOptions`.
#[no_mangle]
pub unsafe extern "C" fn dzctl_options_default(opts: *mut DzctlOptions) {
    if !opts.is_null() {
        // SAFETY: non-null and valid for writes by contract.
        unsafe { ptr::write_unaligned(opts, default_options()) };
    }
}

/// Sets `signals->struct_size` (and clears the rest). Does nothing when `signals` is null.
///
/// # Safety
/// `signals` null or valid for writes of a `DzctlSignals`.
#[no_mangle]
pub unsafe extern "C" fn dzctl_signals_init(signals: *mut DzctlSignals) {
    if !signals.is_null() {
        let mut s = poisoned_signals(f64::NAN, f64::NAN);
        s.fault = DZCTL_FAULT_NONE;
        s.flags = 0;
        s.mode = DZCTL_MODE_AUTO;
        // SAFETY: non-null and valid for writes by contract.
        unsafe { ptr::write_unaligned(signals, s) };
    }
}

/// Bytes of storage a handle needs for [`dzctl_paper_init`].
#[no_mangle]
pub extern "C" fn dzctl_controller_size() -> usize {
    size_of::<DzctlController>()
}

/// Alignment, in bytes, that storage for [`dzctl_paper_init`] needs.
#[no_mangle]
pub extern "C" fn dzctl_controller_align() -> usize {
    align_of::<DzctlController>()
}

/// Creates the paper's controller on the heap. `mode` is `DZCTL_MODE_AUTO` or
/// `DZCTL_MODE_MANUAL` (then `manual_u` is the applied input; ignored otherwise); `opts` may be
/// null (defaults). On success `*out` is the handle (free it with [`dzctl_free`]); on failure
/// `*out` is null and `*err` (if non-null) names the first bad field.
///
/// # Safety
/// `params`, `init` valid for reads (or null: an error); `opts` null or a `DzctlOptions` with its
/// `struct_size` set; `out` valid for writes; `err` null or valid for writes.
#[cfg(feature = "std")]
#[no_mangle]
pub unsafe extern "C" fn dzctl_paper_new(
    params: *const DzctlPaperParams,
    init: *const DzctlPaperInit,
    opts: *const DzctlOptions,
    mode: u32,
    manual_u: f64,
    out: *mut *mut DzctlController,
    err: *mut DzctlError,
) -> DzctlStatus {
    if out.is_null() {
        // SAFETY: `err` contract.
        return unsafe {
            report(
                err,
                DzctlStatus::DzctlNullPointer,
                "out",
                f64::NAN,
                format_args!("`out` is a null pointer"),
            )
        };
    }
    // SAFETY: `out` is non-null and valid for writes by contract.
    unsafe { ptr::write(out, ptr::null_mut()) };
    guard(
        || {
            // SAFETY: contracts forwarded.
            match unsafe { build_paper(params, init, opts, mode, manual_u, err) } {
                Ok(h) => {
                    // SAFETY: `out` valid for writes.
                    unsafe { ptr::write(out, Box::into_raw(Box::new(h))) };
                    DzctlStatus::DzctlOk
                }
                Err(s) => s,
            }
        },
        || {
            // SAFETY: `err` contract.
            unsafe {
                report(
                    err,
                    DzctlStatus::DzctlPanic,
                    "",
                    f64::NAN,
                    format_args!("dzctl_paper_new panicked (a defect of the library)"),
                )
            }
        },
    )
}

/// Frees a handle made by [`dzctl_paper_new`]. Null is ignored.
///
/// # Safety
/// `c` null or a handle from a `dzctl_*_new` function, not freed before, not used after.
#[cfg(feature = "std")]
#[no_mangle]
pub unsafe extern "C" fn dzctl_free(c: *mut DzctlController) {
    if !c.is_null() {
        // SAFETY: `c` came from `Box::into_raw` in `dzctl_paper_new` and is freed once.
        drop(unsafe { Box::from_raw(c) });
    }
}

/// Creates the paper's controller in caller-provided storage (no heap; for firmware): `storage`
/// of at least [`dzctl_controller_size`] bytes aligned to [`dzctl_controller_align`]. On success
/// `*out` is the handle, which points into `storage` (nothing to free; just stop using it).
/// Arguments otherwise as [`dzctl_paper_new`].
///
/// # Safety
/// As [`dzctl_paper_new`]; `storage` valid for writes of `storage_size` bytes and not used for
/// anything else while the handle is in use.
#[no_mangle]
pub unsafe extern "C" fn dzctl_paper_init(
    storage: *mut core::ffi::c_void,
    storage_size: usize,
    params: *const DzctlPaperParams,
    init: *const DzctlPaperInit,
    opts: *const DzctlOptions,
    mode: u32,
    manual_u: f64,
    out: *mut *mut DzctlController,
    err: *mut DzctlError,
) -> DzctlStatus {
    if out.is_null() || storage.is_null() {
        let field = if out.is_null() { "out" } else { "storage" };
        // SAFETY: `err` contract.
        return unsafe {
            report(
                err,
                DzctlStatus::DzctlNullPointer,
                field,
                f64::NAN,
                format_args!("`{field}` is a null pointer"),
            )
        };
    }
    // SAFETY: `out` non-null and valid for writes.
    unsafe { ptr::write(out, ptr::null_mut()) };
    let (need, align) = (dzctl_controller_size(), dzctl_controller_align());
    if storage_size < need || !(storage as usize).is_multiple_of(align) {
        // SAFETY: `err` contract.
        return unsafe {
            report(
                err,
                DzctlStatus::DzctlBadStorage,
                "storage",
                storage_size as f64,
                format_args!(
                    "storage of {storage_size} bytes at {storage:p}: needs {need} bytes aligned to {align}"
                ),
            )
        };
    }
    guard(
        || {
            // SAFETY: contracts forwarded.
            match unsafe { build_paper(params, init, opts, mode, manual_u, err) } {
                Ok(h) => {
                    let p = storage as *mut DzctlController;
                    // SAFETY: `storage` is large enough and aligned (checked), writable (contract).
                    unsafe {
                        ptr::write(p, h);
                        ptr::write(out, p);
                    }
                    DzctlStatus::DzctlOk
                }
                Err(s) => s,
            }
        },
        || {
            // SAFETY: `err` contract.
            unsafe {
                report(
                    err,
                    DzctlStatus::DzctlPanic,
                    "",
                    f64::NAN,
                    format_args!("dzctl_paper_init panicked (a defect of the library)"),
                )
            }
        },
    )
}

/// The kind of a handle (`DZCTL_KIND_*`), 0 for null.
///
/// # Safety
/// `c` null or a live handle.
#[no_mangle]
pub unsafe extern "C" fn dzctl_kind(c: *const DzctlController) -> u32 {
    // SAFETY: null or a live handle by contract.
    match unsafe { c.as_ref() } {
        None => 0,
        Some(h) => match h.inner {
            Inner::Paper { .. } => DZCTL_KIND_PAPER,
        },
    }
}

/// One sample: measurement `x1`, command `r`, known terms and the time `dt` since the previous
/// call (ignored on the first call). Returns the input to apply until the next call: always finite
/// and within `[u_min, u_max]` (non-finite inputs are faults, reported in `signals->fault`, and the
/// last input is held, then the fallback). `signals` may be null; otherwise set its `struct_size`
/// first ([`dzctl_signals_init`]). Never allocates. A null handle returns NaN.
///
/// # Safety
/// `c` null or a live handle not used concurrently; `signals` null or valid for
/// `signals->struct_size` bytes of writes.
#[no_mangle]
pub unsafe extern "C" fn dzctl_step(
    c: *mut DzctlController,
    x1: f64,
    r: f64,
    known: DzctlKnownTerms,
    dt: f64,
    signals: *mut DzctlSignals,
) -> f64 {
    // SAFETY: null or a live, exclusively used handle by contract.
    let Some(h) = (unsafe { c.as_mut() }) else {
        return f64::NAN;
    };
    if h.poisoned {
        // SAFETY: `signals` contract.
        unsafe { write_signals(signals, &poisoned_signals(h.fallback_u, x1)) };
        return h.fallback_u;
    }
    let known = KnownTerms {
        f_1a: known.f_1a,
        f_1b: known.f_1b,
        f_2c: known.f_2c,
    };
    let res = guard(
        || match &mut h.inner {
            Inner::Paper { ctrl, .. } => {
                let out = ctrl.step(x1, r, known, dt);
                Some(signals_from(&out.signals, &out))
            }
        },
        || None,
    );
    match res {
        Some(s) => {
            // SAFETY: `signals` contract.
            unsafe { write_signals(signals, &s) };
            s.u
        }
        None => {
            h.poisoned = true;
            // SAFETY: `signals` contract.
            unsafe { write_signals(signals, &poisoned_signals(h.fallback_u, x1)) };
            h.fallback_u
        }
    }
}

/// Switches mode (`DZCTL_MODE_AUTO`, or `DZCTL_MODE_MANUAL` with the applied input `manual_u`);
/// it takes effect for the output of the next [`dzctl_step`]. A rejected mode leaves the mode
/// unchanged.
///
/// # Safety
/// `c` null (an error) or a live handle; `err` null or valid for writes.
#[no_mangle]
pub unsafe extern "C" fn dzctl_set_mode(
    c: *mut DzctlController,
    mode: u32,
    manual_u: f64,
    err: *mut DzctlError,
) -> DzctlStatus {
    // SAFETY: null or a live handle by contract.
    let Some(h) = (unsafe { c.as_mut() }) else {
        // SAFETY: `err` contract.
        return unsafe {
            report(
                err,
                DzctlStatus::DzctlNullPointer,
                "controller",
                f64::NAN,
                format_args!("`controller` is a null pointer"),
            )
        };
    };
    // SAFETY: `err` contract.
    let mode = match unsafe { read_mode(mode, manual_u, err) } {
        Ok(m) => m,
        Err(s) => return s,
    };
    let res = guard(
        || match &mut h.inner {
            Inner::Paper { ctrl, .. } => Some(ctrl.set_mode(mode)),
        },
        || None,
    );
    match res {
        Some(Ok(())) => DzctlStatus::DzctlOk,
        // SAFETY: `err` contract.
        Some(Err(e)) => unsafe { report_param(err, &e) },
        None => {
            h.poisoned = true;
            // SAFETY: `err` contract.
            unsafe {
                report(
                    err,
                    DzctlStatus::DzctlPanic,
                    "",
                    f64::NAN,
                    format_args!("dzctl_set_mode panicked (a defect of the library)"),
                )
            }
        }
    }
}

/// The mode in force (`DZCTL_MODE_*`); `DZCTL_MODE_MANUAL` for null or a poisoned handle.
///
/// # Safety
/// `c` null or a live handle.
#[no_mangle]
pub unsafe extern "C" fn dzctl_mode(c: *const DzctlController) -> u32 {
    // SAFETY: null or a live handle by contract.
    match unsafe { c.as_ref() } {
        Some(h) if !h.poisoned => match &h.inner {
            Inner::Paper { ctrl, .. } => match ctrl.mode() {
                Mode::Auto => DZCTL_MODE_AUTO,
                Mode::Manual { .. } => DZCTL_MODE_MANUAL,
            },
        },
        _ => DZCTL_MODE_MANUAL,
    }
}

/// Returns the handle to the state it was created in (parameters, initial states, options and
/// mode of its constructor; the next [`dzctl_step`] is again a first sample), and clears a
/// poisoned handle.
///
/// # Safety
/// `c` null (an error) or a live handle; `err` null or valid for writes.
#[no_mangle]
pub unsafe extern "C" fn dzctl_reset(c: *mut DzctlController, err: *mut DzctlError) -> DzctlStatus {
    // SAFETY: null or a live handle by contract.
    let Some(h) = (unsafe { c.as_mut() }) else {
        // SAFETY: `err` contract.
        return unsafe {
            report(
                err,
                DzctlStatus::DzctlNullPointer,
                "controller",
                f64::NAN,
                format_args!("`controller` is a null pointer"),
            )
        };
    };
    let res = guard(
        || match &mut h.inner {
            Inner::Paper {
                ctrl,
                params,
                init,
                opts,
                mode0,
            } => Some(Controller::new(*params, *init, *mode0, *opts).map(|c| *ctrl = c)),
        },
        || None,
    );
    match res {
        Some(Ok(())) => {
            h.poisoned = false;
            DzctlStatus::DzctlOk
        }
        // Unreachable in practice: the same arguments were accepted at construction.
        // SAFETY: `err` contract.
        Some(Err(e)) => unsafe { report_param(err, &e) },
        // SAFETY: `err` contract.
        None => unsafe {
            report(
                err,
                DzctlStatus::DzctlPanic,
                "",
                f64::NAN,
                format_args!("dzctl_reset panicked (a defect of the library)"),
            )
        },
    }
}

/// A static description of a status code (NUL-terminated, never null).
#[no_mangle]
pub extern "C" fn dzctl_status_str(status: DzctlStatus) -> *const c_char {
    let s: &'static [u8] = match status {
        DzctlStatus::DzctlOk => b"ok\0",
        DzctlStatus::DzctlInvalidArgument => b"invalid argument\0",
        DzctlStatus::DzctlNullPointer => b"null pointer\0",
        DzctlStatus::DzctlBadStructSize => b"unknown struct_size\0",
        DzctlStatus::DzctlBadStorage => b"storage too small or misaligned\0",
        DzctlStatus::DzctlPanic => b"internal error (panic)\0",
    };
    s.as_ptr() as *const c_char
}

/// Firmware builds (`--no-default-features --features panic-handler`, for a `no_std`
/// staticlib): the core never panics in the control path; should it, stop here.
#[cfg(all(not(feature = "std"), feature = "panic-handler", not(test)))]
#[panic_handler]
fn panic(_info: &core::panic::PanicInfo<'_>) -> ! {
    loop {
        core::hint::spin_loop();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn struct_sizes_match_the_published_sizes() {
        assert_eq!(size_of::<DzctlOptions>() as u32, DZCTL_OPTIONS_V2_SIZE);
        assert_eq!(
            core::mem::offset_of!(DzctlOptions, x1_min) as u32,
            DZCTL_OPTIONS_V1_SIZE,
            "version 2 only appends to version 1"
        );
        assert_eq!(size_of::<DzctlSignals>() as u32, DZCTL_SIGNALS_V1_SIZE);
    }
}
