//! The FMI 2.0 co-simulation C API (FMI 2.0.4 standard, section 4), exported by the `cdylib`.
//!
//! Every entry point checks its pointers, runs under `catch_unwind` (a panic becomes
//! `fmi2Fatal`), and reports rejected values through the importer's logger, naming the variable.

use std::ffi::{c_char, c_int, c_uint, c_void, CStr, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::PathBuf;
use std::ptr;

use dzctl_core::{
    Controller, Fault, FilterPolicy, InitialState, KnownTerms, Mode, Options, Params,
};

use crate::vars::{self, vr, Causality, Ty};

/// `fmi2Status`.
pub type Fmi2Status = c_int;
/// fmi2OK.
pub const FMI2_OK: Fmi2Status = 0;
/// fmi2Warning.
pub const FMI2_WARNING: Fmi2Status = 1;
/// fmi2Discard.
pub const FMI2_DISCARD: Fmi2Status = 2;
/// fmi2Error.
pub const FMI2_ERROR: Fmi2Status = 3;
/// fmi2Fatal.
pub const FMI2_FATAL: Fmi2Status = 4;

/// `fmi2CoSimulation` of `fmi2Type`.
const FMI2_COSIMULATION: c_int = 1;

/// The importer's logger (variadic, printf-style).
pub type Logger =
    unsafe extern "C" fn(*mut c_void, *const c_char, Fmi2Status, *const c_char, *const c_char, ...);

/// `fmi2CallbackFunctions`.
#[repr(C)]
pub struct CallbackFunctions {
    /// Logger.
    pub logger: Option<Logger>,
    /// `calloc`-like allocator (unused: canNotUseMemoryManagementFunctions).
    pub allocate_memory: Option<unsafe extern "C" fn(usize, usize) -> *mut c_void>,
    /// `free`-like deallocator (unused).
    pub free_memory: Option<unsafe extern "C" fn(*mut c_void)>,
    /// Asynchronous step callback (unused).
    pub step_finished: Option<unsafe extern "C" fn(*mut c_void, Fmi2Status)>,
    /// Passed back to the logger.
    pub component_environment: *mut c_void,
}

/// Highest value reference + 1.
const N_VR: usize = 96;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Phase {
    Instantiated,
    Initialization,
    Stepping,
    Terminated,
}

/// Everything an FMU state snapshot holds.
#[derive(Clone)]
struct Data {
    real: [f64; N_VR],
    int: [i32; N_VR],
    boolean: [bool; N_VR],
    phase: Phase,
    ctrl: Option<Controller>,
    /// Time and step size of the last `fmi2DoStep`.
    last: Option<(f64, f64)>,
    /// The sample time in use: a new one differing from it by rounding only is taken as equal.
    nominal_dt: Option<f64>,
}

struct Instance {
    name: CString,
    logger: Option<Logger>,
    env: *mut c_void,
    logging: bool,
    data: Data,
    /// The start values as instantiated (for `fmi2Reset`).
    starts: Data,
}

impl Instance {
    fn log(&self, status: Fmi2Status, category: &str, msg: &str) {
        if status == FMI2_OK && !self.logging {
            return;
        }
        let Some(logger) = self.logger else { return };
        let cat = CString::new(category).unwrap_or_default();
        // The message is the format string itself, '%' escaped: importers that cannot expand
        // varargs (FMPy's ctypes logger) still show it.
        let msg = CString::new(msg.replace('\0', " ").replace('%', "%%")).unwrap_or_default();
        // SAFETY: the logger is the importer's callback; the strings are NUL-terminated and
        // live through the call; the format has no conversion left unescaped, so no vararg is read.
        unsafe {
            logger(
                self.env,
                self.name.as_ptr(),
                status,
                cat.as_ptr(),
                msg.as_ptr(),
            );
        }
    }

    fn error(&self, msg: &str) -> Fmi2Status {
        self.log(FMI2_ERROR, "logStatusError", msg);
        FMI2_ERROR
    }
}

/// Parses `resources/start.txt`.
fn read_starts(text: &str, d: &mut Data) -> Result<(), String> {
    for (n, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let mut it = line.split_whitespace();
        let (Some(a), Some(b), None) = (it.next(), it.next(), it.next()) else {
            return Err(format!("start.txt line {}: expected `vr value`", n + 1));
        };
        let bad = || format!("start.txt line {}: cannot read `{line}`", n + 1);
        let r: u32 = a.parse().map_err(|_| bad())?;
        let v = vars::by_vr(r).ok_or_else(bad)?;
        match v.ty {
            Ty::Real => d.real[r as usize] = b.parse().map_err(|_| bad())?,
            Ty::Integer => d.int[r as usize] = b.parse().map_err(|_| bad())?,
            Ty::Boolean => d.boolean[r as usize] = b == "1" || b == "true",
        }
    }
    Ok(())
}

/// The folder of a `file:` URI (`file:///a/b`, `file:/a/b`, with %XX escapes).
fn uri_to_path(uri: &str) -> Option<PathBuf> {
    let rest = uri
        .strip_prefix("file://")
        .or_else(|| uri.strip_prefix("file:"))?;
    // `file://localhost/a` and `file:///a`
    let rest = rest.strip_prefix("localhost").unwrap_or(rest);
    let bytes = rest.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' {
            if i + 2 >= bytes.len() {
                return None;
            }
            let hex = std::str::from_utf8(&bytes[i + 1..i + 3]).ok()?;
            out.push(u8::from_str_radix(hex, 16).ok()?);
            i += 3;
        } else {
            out.push(bytes[i]);
            i += 1;
        }
    }
    let s = String::from_utf8(out).ok()?;
    // Windows: `/C:/dir` → `C:/dir`
    let s = if cfg!(windows) && s.len() > 2 && s.as_bytes()[2] == b':' {
        s[1..].to_string()
    } else {
        s
    };
    Some(PathBuf::from(s))
}

fn params(d: &Data) -> Params {
    let r = |v: u32| d.real[v as usize];
    Params {
        eps: r(vr::EPS),
        k_o: r(vr::K_O),
        a_2: r(vr::A_2),
        gamma_a: r(vr::GAMMA_A),
        gamma_b: r(vr::GAMMA_B),
        k_c1: r(vr::K_C1),
        k_c2: r(vr::K_C2),
        tau_t1: r(vr::TAU_T1),
        k_f: r(vr::K_F),
        a_m: r(vr::A_M),
        b_m: r(vr::B_M),
        u_min: r(vr::U_MIN),
        u_max: r(vr::U_MAX),
        f1a_floor: r(vr::F1A_FLOOR),
    }
}

/// The controller from the parameters, or the message naming the rejected one. Option fields the
/// core gains later keep their defaults (hence the struct update, needless today).
#[allow(clippy::needless_update)]
fn build(d: &Data) -> Result<Controller, String> {
    let r = |v: u32| d.real[v as usize];
    let p = params(d);
    let init = InitialState {
        x1_hat: r(vr::X1_HAT0),
        x2_hat: r(vr::X2_HAT0),
        theta_hat: [r(vr::THETA_HAT1_0), r(vr::THETA_HAT2_0)],
        t1f: r(vr::T1F0),
        z1: r(vr::Z1_0),
        y_d: r(vr::Y_D0),
    };
    let hold = d.int[vr::FAULT_HOLD_SAMPLES as usize];
    let hold = u32::try_from(hold)
        .map_err(|_| format!("invalid `fault_hold_samples` = {hold}: must be >= 0"))?;
    let subs = d.int[vr::MAX_SUBSTEPS as usize];
    let subs = u32::try_from(subs)
        .map_err(|_| format!("invalid `max_substeps` = {subs}: must be >= 1"))?;
    let opts = Options {
        manual_filters: if d.boolean[vr::FILTERS_HOLD as usize] {
            FilterPolicy::Hold
        } else {
            FilterPolicy::Run
        },
        fault_hold_samples: hold,
        fault_fallback_u: Some(r(vr::FAULT_FALLBACK_U)),
        max_substep: Some(r(vr::MAX_SUBSTEP)),
        max_substeps: subs,
        ..Options::default()
    };
    let dur = r(vr::OPEN_LOOP_DURATION);
    if !(dur.is_finite() && dur >= 0.0) {
        return Err(format!(
            "invalid `open_loop_duration` = {dur}: must be a finite number >= 0"
        ));
    }
    let mode = if dur > 0.0 {
        Mode::Manual {
            u: r(vr::OPEN_LOOP_U),
        }
    } else {
        Mode::Auto
    };
    Controller::new(p, init, mode, opts).map_err(|e| {
        // The core names `manual_u` for the open-loop input.
        e.to_string().replace("`manual_u`", "`open_loop_u`")
    })
}

/// Writes the outputs of a sample into the data.
fn set_outputs(d: &mut Data, out: &dzctl_core::Output) {
    let s = &out.signals;
    let mut w = |v: u32, x: f64| d.real[v as usize] = x;
    w(vr::U, s.u);
    w(vr::U_NC, s.u_nc);
    w(vr::X1_HAT, s.x1_hat);
    w(vr::X2_HAT, s.x2_hat);
    w(vr::THETA_HAT1, s.theta_hat[0]);
    w(vr::THETA_HAT2, s.theta_hat[1]);
    w(vr::X1_BAR, s.x1_bar);
    w(vr::F_V1, s.f_v1);
    w(vr::SAT_X1, s.sat_x1);
    w(vr::Y_D, s.y_d);
    w(vr::YD_DOT, s.yd_dot);
    w(vr::E1, s.e1);
    w(vr::SAT_E1, s.sat_e1);
    w(vr::T1, s.t1);
    w(vr::T1F, s.t1f);
    w(vr::X2DF, s.x2df);
    w(vr::DX2DF, s.dx2df);
    w(vr::E2, s.e2);
    d.int[vr::FAULT as usize] = match out.fault {
        None => 0,
        Some(Fault::Measurement(_)) => 1,
        Some(Fault::Command(_)) => 2,
        Some(Fault::KnownTerm { .. }) => 3,
        Some(Fault::SampleTime(_)) => 4,
        Some(Fault::State) => 5,
        Some(Fault::Control(_)) => 6,
        Some(Fault::OutOfRange { .. }) => 8,
        Some(Fault::Rate { .. }) => 9,
        Some(Fault::SampleTimeTooLong { .. }) => 10,
        Some(_) => 255,
    };
    d.int[vr::CONSECUTIVE_FAULTS as usize] =
        i32::try_from(out.consecutive_faults).unwrap_or(i32::MAX);
    d.boolean[vr::AUTO as usize] = out.mode == Mode::Auto;
    d.boolean[vr::F1A_CLAMPED as usize] = s.f1a_clamped;
    d.boolean[vr::SATURATED as usize] = s.saturated;
    d.boolean[vr::FALLBACK_ACTIVE as usize] = out.fallback_active;
}

/// Runs `f` on the instance behind `c`; a null instance is `fmi2Error`, a panic `fmi2Fatal`.
fn with(c: *mut c_void, f: impl FnOnce(&mut Instance) -> Fmi2Status) -> Fmi2Status {
    if c.is_null() {
        return FMI2_ERROR;
    }
    // SAFETY: a non-null component is one returned by `fmi2Instantiate` and not yet freed
    // (FMI 2.0 calling sequence); the importer does not call it from two threads at once.
    let inst = unsafe { &mut *(c as *mut Instance) };
    catch_unwind(AssertUnwindSafe(|| f(inst))).unwrap_or(FMI2_FATAL)
}

/// # Safety
/// FMI 2.0: returns a static string.
#[no_mangle]
pub extern "C" fn fmi2GetTypesPlatform() -> *const c_char {
    c"default".as_ptr()
}

/// # Safety
/// FMI 2.0: returns a static string.
#[no_mangle]
pub extern "C" fn fmi2GetVersion() -> *const c_char {
    c"2.0".as_ptr()
}

/// Turns logging of OK-level messages on or off (categories are not filtered).
#[no_mangle]
pub extern "C" fn fmi2SetDebugLogging(
    c: *mut c_void,
    logging_on: c_int,
    _n: usize,
    _categories: *const *const c_char,
) -> Fmi2Status {
    with(c, |i| {
        i.logging = logging_on != 0;
        FMI2_OK
    })
}

/// Creates an instance; its start values come from `<resources>/start.txt`.
///
/// # Safety
/// FMI 2.0 contract: strings NUL-terminated or null, `functions` valid.
#[no_mangle]
pub unsafe extern "C" fn fmi2Instantiate(
    instance_name: *const c_char,
    fmu_type: c_int,
    _guid: *const c_char,
    resource_location: *const c_char,
    functions: *const CallbackFunctions,
    _visible: c_int,
    logging_on: c_int,
) -> *mut c_void {
    let res = catch_unwind(|| {
        // SAFETY: FMI contract: null or valid callbacks.
        let cb = unsafe { functions.as_ref() };
        let name = if instance_name.is_null() {
            CString::from(c"dzctl")
        } else {
            // SAFETY: FMI contract: NUL-terminated.
            unsafe { CStr::from_ptr(instance_name) }.to_owned()
        };
        let blank = Data {
            real: [0.0; N_VR],
            int: [0; N_VR],
            boolean: [false; N_VR],
            phase: Phase::Instantiated,
            ctrl: None,
            last: None,
            nominal_dt: None,
        };
        let mut inst = Instance {
            name,
            logger: cb.and_then(|c| c.logger),
            env: cb.map_or(ptr::null_mut(), |c| c.component_environment),
            logging: logging_on != 0,
            data: blank.clone(),
            starts: blank,
        };
        if fmu_type != FMI2_COSIMULATION {
            inst.error("this FMU supports co-simulation only (fmi2CoSimulation)");
            return ptr::null_mut();
        }
        let loc = if resource_location.is_null() {
            None
        } else {
            // SAFETY: FMI contract: NUL-terminated.
            unsafe { CStr::from_ptr(resource_location) }.to_str().ok()
        };
        let Some(dir) = loc.and_then(uri_to_path) else {
            inst.error(&format!("fmuResourceLocation {loc:?} is not a file: URI"));
            return ptr::null_mut();
        };
        let file = dir.join("start.txt");
        let text = match std::fs::read_to_string(&file) {
            Ok(t) => t,
            Err(e) => {
                inst.error(&format!("{}: {e}", file.display()));
                return ptr::null_mut();
            }
        };
        if let Err(m) = read_starts(&text, &mut inst.data) {
            inst.error(&m);
            return ptr::null_mut();
        }
        // Before the first step, u is the input the controller starts with.
        let d = &mut inst.data;
        d.real[vr::U as usize] = if d.real[vr::OPEN_LOOP_DURATION as usize] > 0.0 {
            d.real[vr::OPEN_LOOP_U as usize]
        } else {
            d.real[vr::FAULT_FALLBACK_U as usize]
        };
        inst.starts = inst.data.clone();
        Box::into_raw(Box::new(inst)) as *mut c_void
    });
    res.unwrap_or(ptr::null_mut())
}

/// Frees an instance.
///
/// # Safety
/// `c` from `fmi2Instantiate`, not used afterwards.
#[no_mangle]
pub unsafe extern "C" fn fmi2FreeInstance(c: *mut c_void) {
    if !c.is_null() {
        // SAFETY: created by Box::into_raw in fmi2Instantiate, freed once.
        drop(unsafe { Box::from_raw(c as *mut Instance) });
    }
}

/// Accepted; the controller has no tolerance and no stop time.
#[no_mangle]
pub extern "C" fn fmi2SetupExperiment(
    c: *mut c_void,
    _tol_defined: c_int,
    _tol: f64,
    _start: f64,
    _stop_defined: c_int,
    _stop: f64,
) -> Fmi2Status {
    with(c, |_| FMI2_OK)
}

/// Enters initialization mode.
#[no_mangle]
pub extern "C" fn fmi2EnterInitializationMode(c: *mut c_void) -> Fmi2Status {
    with(c, |i| {
        i.data.phase = Phase::Initialization;
        FMI2_OK
    })
}

/// Builds the controller from the parameters; a rejected parameter is `fmi2Error` with a
/// message naming it.
#[no_mangle]
pub extern "C" fn fmi2ExitInitializationMode(c: *mut c_void) -> Fmi2Status {
    with(c, |i| match build(&i.data) {
        Ok(ctrl) => {
            i.data.ctrl = Some(ctrl);
            i.data.phase = Phase::Stepping;
            i.data.last = None;
            i.data.nominal_dt = None;
            FMI2_OK
        }
        Err(m) => i.error(&m),
    })
}

/// Ends the simulation.
#[no_mangle]
pub extern "C" fn fmi2Terminate(c: *mut c_void) -> Fmi2Status {
    with(c, |i| {
        i.data.phase = Phase::Terminated;
        FMI2_OK
    })
}

/// Back to the state after `fmi2Instantiate`.
#[no_mangle]
pub extern "C" fn fmi2Reset(c: *mut c_void) -> Fmi2Status {
    with(c, |i| {
        i.data = i.starts.clone();
        FMI2_OK
    })
}

/// # Safety
/// FMI contract: arrays of `n` elements.
unsafe fn get<T: Copy>(
    c: *mut c_void,
    refs: *const c_uint,
    n: usize,
    out: *mut T,
    ty: Ty,
    read: impl Fn(&Data, usize) -> T,
) -> Fmi2Status {
    with(c, |i| {
        if n == 0 {
            return FMI2_OK;
        }
        if refs.is_null() || out.is_null() {
            return i.error("null value-reference or value array");
        }
        for k in 0..n {
            // SAFETY: FMI contract: `refs` and `out` have `n` elements.
            let r = unsafe { *refs.add(k) };
            match vars::by_vr(r) {
                Some(v) if v.ty == ty => {
                    // SAFETY: as above.
                    unsafe { *out.add(k) = read(&i.data, r as usize) };
                }
                _ => return i.error(&format!("no {ty:?} variable has value reference {r}")),
            }
        }
        FMI2_OK
    })
}

/// # Safety
/// FMI contract: arrays of `n` elements.
unsafe fn set<T: Copy + std::fmt::Debug>(
    c: *mut c_void,
    refs: *const c_uint,
    n: usize,
    vals: *const T,
    ty: Ty,
    write: impl Fn(&mut Data, usize, T),
) -> Fmi2Status {
    with(c, |i| {
        if n == 0 {
            return FMI2_OK;
        }
        if refs.is_null() || vals.is_null() {
            return i.error("null value-reference or value array");
        }
        for k in 0..n {
            // SAFETY: FMI contract: `refs` and `vals` have `n` elements.
            let (r, x) = unsafe { (*refs.add(k), *vals.add(k)) };
            let Some(v) = vars::by_vr(r).filter(|v| v.ty == ty) else {
                return i.error(&format!("no {ty:?} variable has value reference {r}"));
            };
            let ok = match v.causality {
                Causality::Input => true,
                Causality::Parameter => {
                    matches!(i.data.phase, Phase::Instantiated | Phase::Initialization)
                }
                Causality::Output => false,
            };
            if !ok {
                return i.error(&format!(
                    "`{}` cannot be set now ({:?} variable, {:?} phase)",
                    v.name, v.causality, i.data.phase
                ));
            }
            write(&mut i.data, r as usize, x);
        }
        FMI2_OK
    })
}

/// # Safety
/// FMI contract.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetReal(
    c: *mut c_void,
    r: *const c_uint,
    n: usize,
    v: *mut f64,
) -> Fmi2Status {
    // SAFETY: forwarded.
    unsafe { get(c, r, n, v, Ty::Real, |d, k| d.real[k]) }
}

/// # Safety
/// FMI contract.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetInteger(
    c: *mut c_void,
    r: *const c_uint,
    n: usize,
    v: *mut c_int,
) -> Fmi2Status {
    // SAFETY: forwarded.
    unsafe { get(c, r, n, v, Ty::Integer, |d, k| d.int[k]) }
}

/// # Safety
/// FMI contract.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetBoolean(
    c: *mut c_void,
    r: *const c_uint,
    n: usize,
    v: *mut c_int,
) -> Fmi2Status {
    // SAFETY: forwarded.
    unsafe { get(c, r, n, v, Ty::Boolean, |d, k| c_int::from(d.boolean[k])) }
}

/// No string variables.
#[no_mangle]
pub extern "C" fn fmi2GetString(
    c: *mut c_void,
    _r: *const c_uint,
    n: usize,
    _v: *mut *const c_char,
) -> Fmi2Status {
    with(c, |i| {
        if n == 0 {
            FMI2_OK
        } else {
            i.error("this FMU has no string variables")
        }
    })
}

/// # Safety
/// FMI contract.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetReal(
    c: *mut c_void,
    r: *const c_uint,
    n: usize,
    v: *const f64,
) -> Fmi2Status {
    // SAFETY: forwarded.
    unsafe { set(c, r, n, v, Ty::Real, |d, k, x| d.real[k] = x) }
}

/// # Safety
/// FMI contract.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetInteger(
    c: *mut c_void,
    r: *const c_uint,
    n: usize,
    v: *const c_int,
) -> Fmi2Status {
    // SAFETY: forwarded.
    unsafe { set(c, r, n, v, Ty::Integer, |d, k, x| d.int[k] = x) }
}

/// # Safety
/// FMI contract.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetBoolean(
    c: *mut c_void,
    r: *const c_uint,
    n: usize,
    v: *const c_int,
) -> Fmi2Status {
    // SAFETY: forwarded.
    unsafe { set(c, r, n, v, Ty::Boolean, |d, k, x| d.boolean[k] = x != 0) }
}

/// No string variables.
#[no_mangle]
pub extern "C" fn fmi2SetString(
    c: *mut c_void,
    _r: *const c_uint,
    n: usize,
    _v: *const *const c_char,
) -> Fmi2Status {
    with(c, |i| {
        if n == 0 {
            FMI2_OK
        } else {
            i.error("this FMU has no string variables")
        }
    })
}

/// Snapshot of the whole instance state (`canGetAndSetFMUstate`).
///
/// # Safety
/// FMI contract: `state` valid for writes.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetFMUstate(c: *mut c_void, state: *mut *mut c_void) -> Fmi2Status {
    with(c, |i| {
        if state.is_null() {
            return i.error("null FMU state pointer");
        }
        let snap = Box::into_raw(Box::new(i.data.clone())) as *mut c_void;
        // SAFETY: FMI contract: valid for writes; a previous snapshot there is overwritten in
        // place (the standard lets the FMU reuse it).
        unsafe {
            let old = *state;
            if !old.is_null() {
                *(old as *mut Data) = i.data.clone();
                drop(Box::from_raw(snap as *mut Data));
            } else {
                *state = snap;
            }
        }
        FMI2_OK
    })
}

/// Restores a snapshot.
///
/// # Safety
/// `state` from `fmi2GetFMUstate` of this FMU.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetFMUstate(c: *mut c_void, state: *mut c_void) -> Fmi2Status {
    with(c, |i| {
        if state.is_null() {
            return i.error("null FMU state");
        }
        // SAFETY: a snapshot made by fmi2GetFMUstate.
        i.data = unsafe { &*(state as *const Data) }.clone();
        FMI2_OK
    })
}

/// Frees a snapshot.
///
/// # Safety
/// `state` null or pointing to a snapshot from `fmi2GetFMUstate`.
#[no_mangle]
pub unsafe extern "C" fn fmi2FreeFMUstate(c: *mut c_void, state: *mut *mut c_void) -> Fmi2Status {
    with(c, |_| {
        if !state.is_null() {
            // SAFETY: as documented.
            unsafe {
                if !(*state).is_null() {
                    drop(Box::from_raw(*state as *mut Data));
                    *state = ptr::null_mut();
                }
            }
        }
        FMI2_OK
    })
}

/// Not supported (canSerializeFMUstate is false).
#[no_mangle]
pub extern "C" fn fmi2SerializedFMUstateSize(
    c: *mut c_void,
    _s: *mut c_void,
    _n: *mut usize,
) -> Fmi2Status {
    with(c, |i| i.error("FMU state serialization is not supported"))
}

/// Not supported.
#[no_mangle]
pub extern "C" fn fmi2SerializeFMUstate(
    c: *mut c_void,
    _s: *mut c_void,
    _b: *mut c_char,
    _n: usize,
) -> Fmi2Status {
    with(c, |i| i.error("FMU state serialization is not supported"))
}

/// Not supported.
#[no_mangle]
pub extern "C" fn fmi2DeSerializeFMUstate(
    c: *mut c_void,
    _b: *const c_char,
    _n: usize,
    _s: *mut *mut c_void,
) -> Fmi2Status {
    with(c, |i| i.error("FMU state serialization is not supported"))
}

/// Not supported (providesDirectionalDerivative is false).
#[no_mangle]
pub extern "C" fn fmi2GetDirectionalDerivative(
    c: *mut c_void,
    _u: *const c_uint,
    _nu: usize,
    _z: *const c_uint,
    _nz: usize,
    _dv: *const f64,
    _dz: *mut f64,
) -> Fmi2Status {
    with(c, |i| i.error("directional derivatives are not provided"))
}

/// Ignored: the controller samples its inputs at communication points (maxOutputDerivativeOrder 0).
#[no_mangle]
pub extern "C" fn fmi2SetRealInputDerivatives(
    c: *mut c_void,
    _r: *const c_uint,
    _n: usize,
    _o: *const c_int,
    _v: *const f64,
) -> Fmi2Status {
    with(c, |i| i.error("input derivatives are not supported"))
}

/// Not supported: the outputs are piecewise constant.
#[no_mangle]
pub extern "C" fn fmi2GetRealOutputDerivatives(
    c: *mut c_void,
    _r: *const c_uint,
    _n: usize,
    _o: *const c_int,
    _v: *mut f64,
) -> Fmi2Status {
    with(c, |i| i.error("output derivatives are not provided"))
}

/// One controller sample at `t` with the inputs set; `u` is then held over `[t, t + h]`.
#[no_mangle]
pub extern "C" fn fmi2DoStep(c: *mut c_void, t: f64, h: f64, _no_prior: c_int) -> Fmi2Status {
    with(c, |i| {
        if i.data.phase != Phase::Stepping {
            return i.error(&format!("fmi2DoStep in the {:?} phase", i.data.phase));
        }
        if !(h.is_finite() && h >= 0.0 && t.is_finite()) {
            return i.error(&format!("invalid communication step t = {t}, h = {h}"));
        }
        let d = &mut i.data;
        let r = |v: u32| d.real[v as usize];
        let (x1, cmd) = (r(vr::X1), r(vr::R));
        let known = KnownTerms {
            f_1a: r(vr::F_1A),
            f_1b: r(vr::F_1B),
            f_2c: r(vr::F_2C),
        };
        let dur = r(vr::OPEN_LOOP_DURATION);
        // Time since the previous sample: the previous step's size when this step starts where
        // that one ended (the usual case; avoids the rounding of t − t_prev), else the difference.
        let dt = match d.last {
            None => 0.0,
            Some((t0, h0)) => {
                if (t - (t0 + h0)).abs() <= 1e-9 * t.abs().max(1.0) {
                    h0
                } else {
                    t - t0
                }
            }
        };
        // A master forming step sizes as differences of grid times (t_{k+1} − t_k) gets sizes
        // that differ in the last bits; taken as they are they would defeat the controller's
        // per-step-size coefficient caches and change its integration (within its accuracy, not
        // by rounding). Sizes within 1e-9 (relative) of the one in use are taken as that one.
        let dt = match d.nominal_dt {
            Some(n) if dt > 0.0 && (dt - n).abs() <= 1e-9 * n => n,
            _ => {
                if dt > 0.0 {
                    d.nominal_dt = Some(dt);
                }
                dt
            }
        };
        let Some(ctrl) = d.ctrl.as_mut() else {
            return FMI2_ERROR;
        };
        if t >= dur - 1e-12 && matches!(ctrl.mode(), Mode::Manual { .. }) {
            if let Err(e) = ctrl.set_mode(Mode::Auto) {
                let m = e.to_string();
                return i.error(&m);
            }
        }
        let out = ctrl.step(x1, cmd, known, dt);
        d.last = Some((t, h));
        set_outputs(d, &out);
        if let Some(f) = out.fault {
            i.log(FMI2_WARNING, "logStatusWarning", &format!("t = {t}: {f}"));
            return FMI2_WARNING;
        }
        FMI2_OK
    })
}

/// Nothing to cancel (steps are synchronous).
#[no_mangle]
pub extern "C" fn fmi2CancelStep(c: *mut c_void) -> Fmi2Status {
    with(c, |_| FMI2_OK)
}

/// Steps are synchronous: no status to ask for.
#[no_mangle]
pub extern "C" fn fmi2GetStatus(c: *mut c_void, _k: c_int, _v: *mut Fmi2Status) -> Fmi2Status {
    with(c, |_| FMI2_DISCARD)
}

/// As [`fmi2GetStatus`].
#[no_mangle]
pub extern "C" fn fmi2GetRealStatus(c: *mut c_void, _k: c_int, _v: *mut f64) -> Fmi2Status {
    with(c, |_| FMI2_DISCARD)
}

/// As [`fmi2GetStatus`].
#[no_mangle]
pub extern "C" fn fmi2GetIntegerStatus(c: *mut c_void, _k: c_int, _v: *mut c_int) -> Fmi2Status {
    with(c, |_| FMI2_DISCARD)
}

/// As [`fmi2GetStatus`].
#[no_mangle]
pub extern "C" fn fmi2GetBooleanStatus(c: *mut c_void, _k: c_int, _v: *mut c_int) -> Fmi2Status {
    with(c, |_| FMI2_DISCARD)
}

/// As [`fmi2GetStatus`].
#[no_mangle]
pub extern "C" fn fmi2GetStringStatus(
    c: *mut c_void,
    _k: c_int,
    _v: *mut *const c_char,
) -> Fmi2Status {
    with(c, |_| FMI2_DISCARD)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn file_uris_become_paths() {
        assert_eq!(
            uri_to_path("file:///tmp/a%20b/res"),
            Some(PathBuf::from("/tmp/a b/res"))
        );
        assert_eq!(uri_to_path("file:/tmp/x"), Some(PathBuf::from("/tmp/x")));
        assert_eq!(
            uri_to_path("file://localhost/tmp/x"),
            Some(PathBuf::from("/tmp/x"))
        );
        assert_eq!(uri_to_path("http://x"), None);
        assert_eq!(uri_to_path("file:///bad%zz"), None);
    }

    #[test]
    fn a_start_file_with_an_unknown_reference_is_rejected() {
        let mut d = Data {
            real: [0.0; N_VR],
            int: [0; N_VR],
            boolean: [false; N_VR],
            phase: Phase::Instantiated,
            ctrl: None,
            last: None,
            nominal_dt: None,
        };
        assert!(read_starts("1 0.5\n", &mut d).is_ok());
        assert_eq!(d.real[1], 0.5);
        let e = read_starts("999 1\n", &mut d).unwrap_err();
        assert!(e.contains("line 1"), "{e}");
        assert!(read_starts("1 x\n", &mut d).is_err());
    }
}
