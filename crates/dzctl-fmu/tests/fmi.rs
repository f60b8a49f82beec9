//! The FMI entry points in-process: the FMU computes what `dzctl_core::Controller` computes, bit
//! for bit; parameters are validated; the archive holds what the model description promises.

// It calls the C entry points it tests.
#![allow(unsafe_code)]
// Test code: its helpers fail by panicking, and it may print what it measured.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
#![allow(clippy::print_stdout, clippy::print_stderr)]

use std::ffi::{c_void, CStr};
use std::io::Read;
use std::path::PathBuf;
use std::ptr;

use dzctl_core::{Controller, FilterPolicy, InitialState, KnownTerms, Mode, Options, Params};
use dzctl_fmu::fmi2::*;
use dzctl_fmu::vars::{vr, VARS};
use dzctl_fmu::{
    export_fmu, model_description, start_file, start_values, FmuConfig, FmuError, Units,
};

fn config() -> FmuConfig {
    FmuConfig {
        params: Params {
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
        },
        init: InitialState {
            x1_hat: 0.0,
            x2_hat: 0.0,
            theta_hat: [0.0; 2],
            t1f: 0.0,
            z1: 0.0,
            y_d: 0.0,
        },
        options: Options {
            manual_filters: FilterPolicy::Hold,
            ..Options::default()
        },
        open_loop_duration: 0.5,
        open_loop_u: 0.05,
        input_starts: [0.0, 0.01, -1.5, 0.0, 0.0],
        units: Units {
            x1: Some("mol/L".into()),
            x2: Some("L/min".into()),
            u: Some("L/min".into()),
            time: Some("min".into()),
        },
        description: "test".into(),
    }
}

fn temp_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("dzctl-fmu-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// An instance whose resources folder holds the start file of `cfg`.
fn instantiate(cfg: &FmuConfig, tag: &str) -> *mut c_void {
    let dir = temp_dir(tag);
    std::fs::write(
        dir.join("start.txt"),
        start_file(&start_values(cfg).unwrap()),
    )
    .unwrap();
    let uri = std::ffi::CString::new(format!("file://{}", dir.display())).unwrap();
    // SAFETY: valid strings; null callbacks are allowed by this FMU (no logging then).
    let c = unsafe {
        fmi2Instantiate(
            c"t".as_ptr(),
            1,
            c"".as_ptr(),
            uri.as_ptr(),
            ptr::null(),
            0,
            0,
        )
    };
    assert!(!c.is_null());
    c
}

fn set_real(c: *mut c_void, r: u32, v: f64) -> Fmi2Status {
    // SAFETY: one-element arrays.
    unsafe { fmi2SetReal(c, &r, 1, &v) }
}

fn get_real(c: *mut c_void, r: u32) -> f64 {
    let mut v = f64::NAN;
    // SAFETY: one-element arrays.
    assert_eq!(unsafe { fmi2GetReal(c, &r, 1, &mut v) }, FMI2_OK);
    v
}

#[test]
fn do_step_is_the_core_controller_bit_for_bit() {
    let cfg = config();
    let c = instantiate(&cfg, "step");
    assert_eq!(fmi2EnterInitializationMode(c), FMI2_OK);
    assert_eq!(fmi2ExitInitializationMode(c), FMI2_OK);
    assert_eq!(get_real(c, vr::U), 0.05, "u before the first step");
    let mut core =
        Controller::new(cfg.params, cfg.init, Mode::Manual { u: 0.05 }, cfg.options).unwrap();
    let ts = 0.005;
    let mut auto = 0;
    for k in 0..400 {
        let t = k as f64 * ts;
        let x1 = 0.01 * (1.0 - (-t).exp());
        let known = KnownTerms {
            f_1a: -(3.0 - x1) / 2.0,
            f_1b: 0.0,
            f_2c: 0.0,
        };
        for (r, v) in [
            (vr::X1, x1),
            (vr::R, 0.012),
            (vr::F_1A, known.f_1a),
            (vr::F_1B, 0.0),
            (vr::F_2C, 0.0),
        ] {
            assert_eq!(set_real(c, r, v), FMI2_OK);
        }
        assert_eq!(fmi2DoStep(c, t, ts, 1), FMI2_OK);
        if t >= 0.5 - 1e-12 && matches!(core.mode(), Mode::Manual { .. }) {
            core.set_mode(Mode::Auto).unwrap();
        }
        let o = core.step(x1, 0.012, known, if k == 0 { 0.0 } else { ts });
        assert_eq!(get_real(c, vr::U).to_bits(), o.u().to_bits(), "u at {k}");
        assert_eq!(
            get_real(c, vr::E2).to_bits(),
            o.signals.e2.to_bits(),
            "e2 at {k}"
        );
        let mut a = 0;
        // SAFETY: one-element arrays.
        unsafe { fmi2GetBoolean(c, &vr::AUTO, 1, &mut a) };
        auto += a;
    }
    assert_eq!(auto, 300, "auto from t = 0.5 on");
    // Parameters are fixed once initialised; outputs are never settable.
    assert_eq!(set_real(c, vr::EPS, 0.1), FMI2_ERROR);
    assert_eq!(set_real(c, vr::U, 0.1), FMI2_ERROR);
    // SAFETY: live instance.
    unsafe { fmi2FreeInstance(c) };
}

#[test]
fn fmu_state_snapshots_restore_the_trajectory() {
    let c = instantiate(&config(), "state");
    fmi2EnterInitializationMode(c);
    assert_eq!(fmi2ExitInitializationMode(c), FMI2_OK);
    let step = |k: usize| {
        let t = k as f64 * 0.01;
        set_real(c, vr::X1, 0.004 * t);
        set_real(c, vr::R, 0.01);
        set_real(c, vr::F_1A, -1.5);
        assert_eq!(fmi2DoStep(c, t, 0.01, 1), FMI2_OK);
        get_real(c, vr::U)
    };
    for k in 0..80 {
        step(k);
    }
    let mut s: *mut c_void = ptr::null_mut();
    // SAFETY: valid out pointer.
    assert_eq!(unsafe { fmi2GetFMUstate(c, &mut s) }, FMI2_OK);
    let a: Vec<f64> = (80..120).map(step).collect();
    // SAFETY: snapshot from this instance.
    assert_eq!(unsafe { fmi2SetFMUstate(c, s) }, FMI2_OK);
    let b: Vec<f64> = (80..120).map(step).collect();
    assert_eq!(a, b);
    assert!(a.iter().any(|&u| u != a[0]), "the input moves");
    // SAFETY: snapshot pointer from fmi2GetFMUstate.
    unsafe { fmi2FreeFMUstate(c, &mut s) };
    assert!(s.is_null());
    // SAFETY: live instance.
    unsafe { fmi2FreeInstance(c) };
}

#[test]
fn a_bad_parameter_fails_initialisation() {
    let c = instantiate(&config(), "bad");
    fmi2EnterInitializationMode(c);
    assert_eq!(set_real(c, vr::TAU_T1, -2.0), FMI2_OK);
    assert_eq!(fmi2ExitInitializationMode(c), FMI2_ERROR);
    assert_eq!(
        fmi2DoStep(c, 0.0, 0.01, 1),
        FMI2_ERROR,
        "no step before a valid initialisation"
    );
    // SAFETY: live instance.
    unsafe { fmi2FreeInstance(c) };

    let mut cfg = config();
    cfg.open_loop_u = 0.3;
    match dzctl_fmu::check(&cfg) {
        Err(FmuError::Config(m)) => assert!(m.contains("manual_u") && m.contains("0.3"), "{m}"),
        other => panic!("{other:?}"),
    }
}

#[test]
fn a_missing_resources_folder_gives_no_instance() {
    // SAFETY: valid strings, null callbacks.
    let c = unsafe {
        fmi2Instantiate(
            c"t".as_ptr(),
            1,
            c"".as_ptr(),
            c"file:///nonexistent/dzctl".as_ptr(),
            ptr::null(),
            0,
            0,
        )
    };
    assert!(c.is_null());
    // Model exchange is not offered.
    let dir = temp_dir("me");
    std::fs::write(dir.join("start.txt"), "").unwrap();
    let uri = std::ffi::CString::new(format!("file://{}", dir.display())).unwrap();
    // SAFETY: as above.
    let c = unsafe {
        fmi2Instantiate(
            c"t".as_ptr(),
            0,
            c"".as_ptr(),
            uri.as_ptr(),
            ptr::null(),
            0,
            0,
        )
    };
    assert!(c.is_null());
    // SAFETY: static strings.
    assert_eq!(
        unsafe { CStr::from_ptr(fmi2GetVersion()) }
            .to_str()
            .unwrap(),
        "2.0"
    );
}

#[test]
fn the_archive_holds_the_description_the_binary_and_the_starts() {
    let cfg = config();
    let dir = temp_dir("zip");
    let bin = dir.join("fake.so");
    std::fs::write(&bin, b"not really a library").unwrap();
    let out = dir.join("m.fmu");
    export_fmu(&cfg, "m", &bin, &out).unwrap();
    let mut z = zip::ZipArchive::new(std::fs::File::open(&out).unwrap()).unwrap();
    let mut names: Vec<String> = z.file_names().map(String::from).collect();
    names.sort();
    let (plat, ext) = dzctl_fmu::platform();
    assert_eq!(
        names,
        vec![
            format!("binaries/{plat}/dzctl_fmu.{ext}"),
            "modelDescription.xml".to_string(),
            "resources/start.txt".to_string()
        ]
    );
    let mut md = String::new();
    z.by_name("modelDescription.xml")
        .unwrap()
        .read_to_string(&mut md)
        .unwrap();
    assert_eq!(md, model_description(&cfg, "m").unwrap());
    assert_eq!(md.matches("<ScalarVariable ").count(), VARS.len());
    for (r, v) in start_values(&cfg).unwrap() {
        let var = VARS.iter().find(|x| x.vr == r).unwrap();
        let line = md
            .lines()
            .skip_while(|l| !l.contains(&format!("name=\"{}\" valueReference=\"{r}\"", var.name)))
            .nth(1)
            .unwrap();
        let start = line
            .split("start=\"")
            .nth(1)
            .unwrap()
            .split('"')
            .next()
            .unwrap();
        match v {
            dzctl_fmu::Value::Real(x) => {
                assert_eq!(start.parse::<f64>().unwrap(), x, "{}", var.name)
            }
            dzctl_fmu::Value::Integer(n) => assert_eq!(start.parse::<i32>().unwrap(), n),
            dzctl_fmu::Value::Boolean(b) => assert_eq!(start, b.to_string()),
        }
    }
    assert!(md.contains(r#"name="tau_t1" valueReference="8""#));
    assert!(
        md.contains(r#"<Real unit="min" min="0e0" start="1e-3"/>"#),
        "tau_t1 with unit and range"
    );

    match export_fmu(&cfg, "m", &dir.join("missing.so"), &out) {
        Err(e @ FmuError::MissingBinary(_)) => {
            assert!(e.to_string().contains("cargo build --release -p dzctl-fmu"))
        }
        other => panic!("{other:?}"),
    }
}
