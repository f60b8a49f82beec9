//! # dzctl-fmu
//!
//! The dzctl sampled-data controller ([`dzctl_core::Controller`]) as an FMI 2.0 co-simulation
//! FMU, and the packaging that builds the `.fmu` archive.
//!
//! - The compiled `cdylib` of this crate *is* the FMU's binary: it exports the FMI 2.0
//!   co-simulation C API ([`fmi2`]). It holds no scenario: the start values of the parameters are
//!   read at `fmi2Instantiate` from `resources/start.txt` inside the unpacked FMU.
//! - [`export_fmu`] writes the archive: `modelDescription.xml` (generated from the variable table
//!   [`vars::VARS`], with the scenario's start values and units), that binary under
//!   `binaries/<platform>/`, and `resources/start.txt`.
//!
//! # Semantics
//! Inputs `x1, r, f_1a, f_1b, f_2c` are set before `fmi2DoStep(t, h)`; the step takes the
//! controller's sample at `t` with them ([`dzctl_core::Controller::step`], the time since the
//! previous sample being the previous step's `h`), and the outputs after it are that sample: `u`
//! is to be held over `[t, t + h]` (zero-order hold). Manual mode with `u = open_loop_u` applies
//! for `t < open_loop_duration`, auto from then on, as in `dzctl run --sample-time`.
//! A master that exchanges values only at communication points therefore applies `u_k` over
//! `[t_k, t_{k+1}]` when it reads it right after the step (as a plant written around the FMU
//! does), and one step later when it couples two FMUs Jacobi-style.

// The FMI 2.0 C entry points (the workspace denies unsafe code elsewhere).
#![allow(unsafe_code)]

use std::fmt;
use std::fmt::Write as _;
use std::io::Write as _;
use std::path::{Path, PathBuf};

use dzctl_core::{FilterPolicy, InitialState, Options, Params};

pub mod fmi2;
pub mod vars;

use vars::{Causality, Dim, Ty, VARS};

/// Model identifier: the name of the binary inside the FMU and the `modelIdentifier` attribute.
pub const MODEL_IDENTIFIER: &str = "dzctl_fmu";

/// File name of the FMU binary as cargo builds it (`cargo build --release -p dzctl-fmu`).
#[must_use]
pub fn binary_file_name() -> &'static str {
    if cfg!(target_os = "windows") {
        "dzctl_fmu.dll"
    } else if cfg!(target_os = "macos") {
        "libdzctl_fmu.dylib"
    } else {
        "libdzctl_fmu.so"
    }
}

/// FMI 2.0 platform folder and shared-library suffix of this platform.
#[must_use]
pub fn platform() -> (&'static str, &'static str) {
    let bits64 = cfg!(target_pointer_width = "64");
    if cfg!(target_os = "windows") {
        (if bits64 { "win64" } else { "win32" }, "dll")
    } else if cfg!(target_os = "macos") {
        (if bits64 { "darwin64" } else { "darwin32" }, "dylib")
    } else {
        (if bits64 { "linux64" } else { "linux32" }, "so")
    }
}

/// Units of the plant's quantities, as unit strings (`"mol/L"`, `"min"`); `None` when unknown.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Units {
    /// Unit of x1.
    pub x1: Option<String>,
    /// Unit of x2.
    pub x2: Option<String>,
    /// Unit of u.
    pub u: Option<String>,
    /// Unit of time.
    pub time: Option<String>,
}

impl Units {
    fn of(&self, d: Dim) -> Option<String> {
        match d {
            Dim::None => None,
            Dim::X1 => self.x1.clone(),
            Dim::X2 => self.x2.clone(),
            Dim::U => self.u.clone(),
            Dim::Time => self.time.clone(),
            Dim::PerTime => self.time.as_ref().map(|t| format!("1/{t}")),
        }
    }
}

/// Everything the FMU's start values are made of.
#[derive(Clone, Debug, PartialEq)]
pub struct FmuConfig {
    /// Controller parameters.
    pub params: Params,
    /// Initial observer and controller states.
    pub init: InitialState,
    /// Sampled-data options.
    pub options: Options,
    /// Manual mode before this time.
    pub open_loop_duration: f64,
    /// Input applied in manual mode.
    pub open_loop_u: f64,
    /// Start values of the inputs x1, r, f_1a, f_1b, f_2c.
    pub input_starts: [f64; 5],
    /// Units for the XML.
    pub units: Units,
    /// Description written into the model description.
    pub description: String,
}

/// A start value.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Value {
    /// fmi2Real.
    Real(f64),
    /// fmi2Integer.
    Integer(i32),
    /// fmi2Boolean.
    Boolean(bool),
}

/// Why an FMU could not be exported.
#[derive(Debug)]
pub enum FmuError {
    /// The configuration is not usable (the controller would reject it).
    Config(String),
    /// The FMU binary was not found.
    MissingBinary(PathBuf),
    /// Reading or writing a file failed.
    Io(PathBuf, std::io::Error),
    /// Writing the archive failed.
    Zip(String),
}

impl fmt::Display for FmuError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            FmuError::Config(m) => write!(f, "{m}"),
            FmuError::MissingBinary(p) => write!(
                f,
                "the FMU binary {} does not exist; build it with `cargo build --release -p dzctl-fmu` (or pass --binary PATH)",
                p.display()
            ),
            FmuError::Io(p, e) => write!(f, "{}: {e}", p.display()),
            FmuError::Zip(m) => write!(f, "writing the archive: {m}"),
        }
    }
}

impl std::error::Error for FmuError {}

/// The start value of every parameter and input, by value reference.
///
/// # Errors
/// An integer option that does not fit an fmi2Integer.
pub fn start_values(cfg: &FmuConfig) -> Result<Vec<(u32, Value)>, FmuError> {
    use vars::vr;
    let p = &cfg.params;
    let i = &cfg.init;
    let o = &cfg.options;
    let int = |field: &str, v: u32| {
        i32::try_from(v)
            .map_err(|_| FmuError::Config(format!("{field} = {v} exceeds {}", i32::MAX)))
    };
    let r = Value::Real;
    Ok(vec![
        (vr::EPS, r(p.eps)),
        (vr::K_O, r(p.k_o)),
        (vr::A_2, r(p.a_2)),
        (vr::GAMMA_A, r(p.gamma_a)),
        (vr::GAMMA_B, r(p.gamma_b)),
        (vr::K_C1, r(p.k_c1)),
        (vr::K_C2, r(p.k_c2)),
        (vr::TAU_T1, r(p.tau_t1)),
        (vr::K_F, r(p.k_f)),
        (vr::A_M, r(p.a_m)),
        (vr::B_M, r(p.b_m)),
        (vr::U_MIN, r(p.u_min)),
        (vr::U_MAX, r(p.u_max)),
        (vr::F1A_FLOOR, r(p.f1a_floor)),
        (vr::X1_HAT0, r(i.x1_hat)),
        (vr::X2_HAT0, r(i.x2_hat)),
        (vr::THETA_HAT1_0, r(i.theta_hat[0])),
        (vr::THETA_HAT2_0, r(i.theta_hat[1])),
        (vr::T1F0, r(i.t1f)),
        (vr::Z1_0, r(i.z1)),
        (vr::Y_D0, r(i.y_d)),
        (vr::OPEN_LOOP_DURATION, r(cfg.open_loop_duration)),
        (vr::OPEN_LOOP_U, r(cfg.open_loop_u)),
        (
            vr::FAULT_FALLBACK_U,
            r(o.fault_fallback_u.unwrap_or(p.u_min)),
        ),
        (vr::MAX_SUBSTEP, r(o.max_substep.unwrap_or(10.0 * p.tau_t1))),
        (
            vr::FAULT_HOLD_SAMPLES,
            Value::Integer(int("fault_hold_samples", o.fault_hold_samples)?),
        ),
        (
            vr::MAX_SUBSTEPS,
            Value::Integer(int("max_substeps", o.max_substeps)?),
        ),
        (
            vr::FILTERS_HOLD,
            Value::Boolean(o.manual_filters == FilterPolicy::Hold),
        ),
        (vr::X1, r(cfg.input_starts[0])),
        (vr::R, r(cfg.input_starts[1])),
        (vr::F_1A, r(cfg.input_starts[2])),
        (vr::F_1B, r(cfg.input_starts[3])),
        (vr::F_2C, r(cfg.input_starts[4])),
    ])
}

/// `resources/start.txt`: one `vr value` line per start value (reals in Rust's shortest
/// round-trip form, so the binary reads back exactly the same numbers).
#[must_use]
pub fn start_file(starts: &[(u32, Value)]) -> String {
    let mut s = String::from("# dzctl FMU start values: value reference, value\n");
    for (vr, v) in starts {
        let _ = match v {
            Value::Real(x) => writeln!(s, "{vr} {x:e}"),
            Value::Integer(n) => writeln!(s, "{vr} {n}"),
            Value::Boolean(b) => writeln!(s, "{vr} {}", u8::from(*b)),
        };
    }
    s
}

fn xml_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// A GUID-shaped digest (FNV-1a, 128 bits) of the model description without its GUID.
fn guid_of(text: &str) -> String {
    let mut h: u128 = 0x6c62_272e_07bb_0142_62b8_2175_6295_c58d;
    for b in text.bytes() {
        h ^= u128::from(b);
        h = h.wrapping_mul(0x0000_0000_0100_0000_0000_0000_0000_013B);
    }
    let x = format!("{h:032x}");
    format!(
        "{{{}-{}-{}-{}-{}}}",
        &x[0..8],
        &x[8..12],
        &x[12..16],
        &x[16..20],
        &x[20..32]
    )
}

/// `modelDescription.xml` for `cfg` with model name `name`.
///
/// # Errors
/// As [`start_values`].
pub fn model_description(cfg: &FmuConfig, name: &str) -> Result<String, FmuError> {
    let starts = start_values(cfg)?;
    let body = model_description_with_guid(cfg, name, &starts, "GUID");
    Ok(model_description_with_guid(
        cfg,
        name,
        &starts,
        &guid_of(&body),
    ))
}

fn model_description_with_guid(
    cfg: &FmuConfig,
    name: &str,
    starts: &[(u32, Value)],
    guid: &str,
) -> String {
    let mut units: Vec<String> = VARS.iter().filter_map(|v| cfg.units.of(v.dim)).collect();
    units.sort();
    units.dedup();
    let mut x = String::new();
    let _ = writeln!(x, r#"<?xml version="1.0" encoding="UTF-8"?>"#);
    let _ = writeln!(
        x,
        r#"<fmiModelDescription fmiVersion="2.0" modelName="{}" guid="{guid}" description="{}" generationTool="dzctl {}" variableNamingConvention="flat" numberOfEventIndicators="0">"#,
        xml_escape(name),
        xml_escape(&cfg.description),
        env!("CARGO_PKG_VERSION"),
    );
    let _ = writeln!(
        x,
        r#"  <CoSimulation modelIdentifier="{MODEL_IDENTIFIER}" canHandleVariableCommunicationStepSize="true" canGetAndSetFMUstate="true" canNotUseMemoryManagementFunctions="true"/>"#
    );
    if !units.is_empty() {
        let _ = writeln!(x, "  <UnitDefinitions>");
        for u in &units {
            let _ = writeln!(x, r#"    <Unit name="{}"/>"#, xml_escape(u));
        }
        let _ = writeln!(x, "  </UnitDefinitions>");
    }
    let _ = writeln!(
        x,
        r#"  <DefaultExperiment startTime="0.0" stepSize="{:e}"/>"#,
        0.01
    );
    let _ = writeln!(x, "  <ModelVariables>");
    let mut outputs = Vec::new();
    for (i, v) in VARS.iter().enumerate() {
        let (causality, variability) = match v.causality {
            Causality::Parameter => ("parameter", "fixed"),
            Causality::Input => ("input", "continuous"),
            Causality::Output => ("output", "discrete"),
        };
        if v.causality == Causality::Output {
            outputs.push(i + 1);
        }
        let initial = if v.causality == Causality::Parameter {
            r#" initial="exact""#
        } else {
            ""
        };
        let _ = writeln!(
            x,
            r#"    <ScalarVariable name="{}" valueReference="{}" description="{}" causality="{causality}" variability="{variability}"{initial}>"#,
            v.name,
            v.vr,
            xml_escape(v.description)
        );
        let start = starts.iter().find(|(vr, _)| *vr == v.vr).map(|(_, s)| *s);
        let mut attrs = String::new();
        if let Some(u) = cfg.units.of(v.dim) {
            let _ = write!(attrs, r#" unit="{}""#, xml_escape(&u));
        }
        match (v.ty, v.min) {
            (Ty::Real, Some(m)) => {
                let _ = write!(attrs, r#" min="{m:e}""#);
            }
            (Ty::Integer, Some(m)) => {
                let _ = write!(attrs, r#" min="{}""#, m as i64);
            }
            _ => {}
        }
        match start {
            Some(Value::Real(s)) => {
                let _ = write!(attrs, r#" start="{s:e}""#);
            }
            Some(Value::Integer(s)) => {
                let _ = write!(attrs, r#" start="{s}""#);
            }
            Some(Value::Boolean(b)) => {
                let _ = write!(attrs, r#" start="{b}""#);
            }
            None => {}
        }
        let tag = match v.ty {
            Ty::Real => "Real",
            Ty::Integer => "Integer",
            Ty::Boolean => "Boolean",
        };
        let _ = writeln!(x, "      <{tag}{attrs}/>");
        let _ = writeln!(x, "    </ScalarVariable>");
    }
    let _ = writeln!(x, "  </ModelVariables>");
    let _ = writeln!(x, "  <ModelStructure>");
    let _ = writeln!(x, "    <Outputs>");
    for i in &outputs {
        let _ = writeln!(x, r#"      <Unknown index="{i}" dependencies=""/>"#);
    }
    let _ = writeln!(x, "    </Outputs>");
    let _ = writeln!(x, "    <InitialUnknowns>");
    for i in &outputs {
        let _ = writeln!(x, r#"      <Unknown index="{i}" dependencies=""/>"#);
    }
    let _ = writeln!(x, "    </InitialUnknowns>");
    let _ = writeln!(x, "  </ModelStructure>");
    let _ = writeln!(x, "</fmiModelDescription>");
    x
}

/// Checks that the controller accepts `cfg` (so a bad scenario fails at export, not in a tool).
///
/// # Errors
/// [`FmuError::Config`] naming the field.
pub fn check(cfg: &FmuConfig) -> Result<(), FmuError> {
    let mode = if cfg.open_loop_duration > 0.0 {
        dzctl_core::Mode::Manual { u: cfg.open_loop_u }
    } else {
        dzctl_core::Mode::Auto
    };
    dzctl_core::Controller::new(cfg.params, cfg.init, mode, cfg.options)
        .map(|_| ())
        .map_err(|e| FmuError::Config(e.to_string()))?;
    if !(cfg.open_loop_duration.is_finite() && cfg.open_loop_duration >= 0.0) {
        return Err(FmuError::Config(format!(
            "invalid `open_loop_duration` = {}: must be a finite number >= 0",
            cfg.open_loop_duration
        )));
    }
    Ok(())
}

/// Writes the FMU `out` (a `.fmu` zip archive) for `cfg`, model name `name`, with the compiled
/// FMU binary `binary` (this crate's `cdylib` for the running platform).
///
/// # Errors
/// [`FmuError`] when the configuration is rejected, the binary is missing, or writing fails.
pub fn export_fmu(cfg: &FmuConfig, name: &str, binary: &Path, out: &Path) -> Result<(), FmuError> {
    check(cfg)?;
    if !binary.is_file() {
        return Err(FmuError::MissingBinary(binary.to_path_buf()));
    }
    let lib = std::fs::read(binary).map_err(|e| FmuError::Io(binary.to_path_buf(), e))?;
    let md = model_description(cfg, name)?;
    let starts = start_file(&start_values(cfg)?);
    if let Some(dir) = out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| FmuError::Io(dir.to_path_buf(), e))?;
    }
    let file = std::fs::File::create(out).map_err(|e| FmuError::Io(out.to_path_buf(), e))?;
    let mut zip = zip::ZipWriter::new(file);
    let opts = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated)
        .unix_permissions(0o644);
    let (plat, ext) = platform();
    let z = |e: zip::result::ZipError| FmuError::Zip(e.to_string());
    let io = |e: std::io::Error| FmuError::Zip(e.to_string());
    zip.start_file("modelDescription.xml", opts).map_err(z)?;
    zip.write_all(md.as_bytes()).map_err(io)?;
    zip.start_file(
        format!("binaries/{plat}/{MODEL_IDENTIFIER}.{ext}"),
        opts.unix_permissions(0o755),
    )
    .map_err(z)?;
    zip.write_all(&lib).map_err(io)?;
    zip.start_file("resources/start.txt", opts).map_err(z)?;
    zip.write_all(starts.as_bytes()).map_err(io)?;
    zip.finish().map_err(z)?;
    Ok(())
}
