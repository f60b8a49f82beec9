//! The FMU's variables: value references, names, causalities, units and ranges. One table serves
//! both the `modelDescription.xml` writer and the FMI entry points, so they cannot disagree.

/// FMI base type of a variable.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Ty {
    /// fmi2Real.
    Real,
    /// fmi2Integer.
    Integer,
    /// fmi2Boolean.
    Boolean,
}

/// FMI causality of a variable.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Causality {
    /// A fixed parameter, set before initialisation ends.
    Parameter,
    /// An input, set before each `fmi2DoStep`.
    Input,
    /// An output, the sample taken by the last `fmi2DoStep`.
    Output,
}

/// Which physical quantity a unit follows (resolved against the plant's units at export).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Dim {
    /// No unit.
    None,
    /// Unit of the measured output x1.
    X1,
    /// Unit of the unmeasured state x2.
    X2,
    /// Unit of the input u.
    U,
    /// Unit of time.
    Time,
    /// 1/time.
    PerTime,
}

/// One variable of the FMU.
#[derive(Clone, Copy, Debug)]
pub struct Var {
    /// Value reference.
    pub vr: u32,
    /// Name (also the name of the parameter in `dzctl_core`, where there is one).
    pub name: &'static str,
    /// Base type.
    pub ty: Ty,
    /// Causality.
    pub causality: Causality,
    /// Unit.
    pub dim: Dim,
    /// Smallest value allowed (`min` in the XML), if bounded below.
    pub min: Option<f64>,
    /// Description.
    pub description: &'static str,
}

macro_rules! v {
    ($vr:expr, $name:expr, $ty:ident, $c:ident, $dim:ident, $min:expr, $d:expr) => {
        Var {
            vr: $vr,
            name: $name,
            ty: Ty::$ty,
            causality: Causality::$c,
            dim: Dim::$dim,
            min: $min,
            description: $d,
        }
    };
}

/// Value references of every variable, in the order of [`VARS`] (each constant is the variable of
/// that name, documented there; hence no doc comment of its own).
pub mod vr {
    #![allow(missing_docs)]
    pub const EPS: u32 = 1;
    pub const K_O: u32 = 2;
    pub const A_2: u32 = 3;
    pub const GAMMA_A: u32 = 4;
    pub const GAMMA_B: u32 = 5;
    pub const K_C1: u32 = 6;
    pub const K_C2: u32 = 7;
    pub const TAU_T1: u32 = 8;
    pub const K_F: u32 = 9;
    pub const A_M: u32 = 10;
    pub const B_M: u32 = 11;
    pub const U_MIN: u32 = 12;
    pub const U_MAX: u32 = 13;
    pub const F1A_FLOOR: u32 = 14;
    pub const X1_HAT0: u32 = 15;
    pub const X2_HAT0: u32 = 16;
    pub const THETA_HAT1_0: u32 = 17;
    pub const THETA_HAT2_0: u32 = 18;
    pub const T1F0: u32 = 19;
    pub const Z1_0: u32 = 20;
    pub const Y_D0: u32 = 21;
    pub const OPEN_LOOP_DURATION: u32 = 22;
    pub const OPEN_LOOP_U: u32 = 23;
    pub const FAULT_FALLBACK_U: u32 = 24;
    pub const MAX_SUBSTEP: u32 = 25;
    pub const FAULT_HOLD_SAMPLES: u32 = 26;
    pub const MAX_SUBSTEPS: u32 = 27;
    pub const FILTERS_HOLD: u32 = 28;

    pub const X1: u32 = 40;
    pub const R: u32 = 41;
    pub const F_1A: u32 = 42;
    pub const F_1B: u32 = 43;
    pub const F_2C: u32 = 44;

    pub const U: u32 = 50;
    pub const U_NC: u32 = 51;
    pub const X1_HAT: u32 = 52;
    pub const X2_HAT: u32 = 53;
    pub const THETA_HAT1: u32 = 54;
    pub const THETA_HAT2: u32 = 55;
    pub const X1_BAR: u32 = 56;
    pub const F_V1: u32 = 57;
    pub const SAT_X1: u32 = 58;
    pub const Y_D: u32 = 59;
    pub const YD_DOT: u32 = 60;
    pub const E1: u32 = 61;
    pub const SAT_E1: u32 = 62;
    pub const T1: u32 = 63;
    pub const T1F: u32 = 64;
    pub const X2DF: u32 = 65;
    pub const DX2DF: u32 = 66;
    pub const E2: u32 = 67;

    pub const FAULT: u32 = 70;
    pub const CONSECUTIVE_FAULTS: u32 = 71;

    pub const AUTO: u32 = 80;
    pub const F1A_CLAMPED: u32 = 81;
    pub const SATURATED: u32 = 82;
    pub const FALLBACK_ACTIVE: u32 = 83;
}

const POS: Option<f64> = Some(0.0);

/// Every variable, in the order of `ModelVariables`.
pub const VARS: &[Var] = &[
    v!(
        vr::EPS,
        "eps",
        Real,
        Parameter,
        X1,
        POS,
        "dead-zone width of eqs. (28), (61), (82); > 0"
    ),
    v!(
        vr::K_O,
        "k_o",
        Real,
        Parameter,
        None,
        POS,
        "observer gain on f_v1, eq. (48); > 0"
    ),
    v!(
        vr::A_2,
        "a_2",
        Real,
        Parameter,
        PerTime,
        POS,
        "observer pole of x2_hat, eq. (7b); > 0"
    ),
    v!(
        vr::GAMMA_A,
        "gamma_a",
        Real,
        Parameter,
        None,
        POS,
        "first entry of Gamma, eq. (54); > 0"
    ),
    v!(
        vr::GAMMA_B,
        "gamma_b",
        Real,
        Parameter,
        None,
        POS,
        "second entry of Gamma, eq. (54); > 0"
    ),
    v!(
        vr::K_C1,
        "k_c1",
        Real,
        Parameter,
        None,
        POS,
        "gain on e1 in T_1, eq. (67); > 0"
    ),
    v!(
        vr::K_C2,
        "k_c2",
        Real,
        Parameter,
        PerTime,
        POS,
        "gain on e2, eq. (85); > 0"
    ),
    v!(
        vr::TAU_T1,
        "tau_t1",
        Real,
        Parameter,
        Time,
        POS,
        "time constant of the T_1 filter, eq. (76); > 0"
    ),
    v!(
        vr::K_F,
        "k_f",
        Real,
        Parameter,
        None,
        POS,
        "robustness term of T_1, eq. (67); > 0"
    ),
    v!(
        vr::A_M,
        "a_m",
        Real,
        Parameter,
        PerTime,
        POS,
        "reference-model pole; > 0"
    ),
    v!(
        vr::B_M,
        "b_m",
        Real,
        Parameter,
        None,
        None,
        "known control gain b, eqs. (7b), (85); non-zero"
    ),
    v!(
        vr::U_MIN,
        "u_min",
        Real,
        Parameter,
        U,
        None,
        "lower input limit, eq. (2)"
    ),
    v!(
        vr::U_MAX,
        "u_max",
        Real,
        Parameter,
        U,
        None,
        "upper input limit, eq. (2); > u_min"
    ),
    v!(
        vr::F1A_FLOOR,
        "f1a_floor",
        Real,
        Parameter,
        None,
        POS,
        "smallest -f_1a divided by in eq. (67); > 0"
    ),
    v!(
        vr::X1_HAT0,
        "x1_hat0",
        Real,
        Parameter,
        X1,
        None,
        "x1_hat at the first sample"
    ),
    v!(
        vr::X2_HAT0,
        "x2_hat0",
        Real,
        Parameter,
        X2,
        None,
        "x2_hat at the first sample"
    ),
    v!(
        vr::THETA_HAT1_0,
        "theta_hat1_0",
        Real,
        Parameter,
        None,
        None,
        "theta_hat[0] at the first sample"
    ),
    v!(
        vr::THETA_HAT2_0,
        "theta_hat2_0",
        Real,
        Parameter,
        None,
        None,
        "theta_hat[1] at the first sample"
    ),
    v!(
        vr::T1F0,
        "t1f0",
        Real,
        Parameter,
        None,
        POS,
        "T_1f at the first sample; >= 0"
    ),
    v!(
        vr::Z1_0,
        "z1_0",
        Real,
        Parameter,
        X1,
        None,
        "first reference-model filter state at the first sample"
    ),
    v!(
        vr::Y_D0,
        "y_d0",
        Real,
        Parameter,
        X1,
        None,
        "y_d at the first sample"
    ),
    v!(
        vr::OPEN_LOOP_DURATION,
        "open_loop_duration",
        Real,
        Parameter,
        Time,
        POS,
        "manual mode (u = open_loop_u) before this time, auto from it on"
    ),
    v!(
        vr::OPEN_LOOP_U,
        "open_loop_u",
        Real,
        Parameter,
        U,
        None,
        "input applied in manual mode; within [u_min, u_max]"
    ),
    v!(
        vr::FAULT_FALLBACK_U,
        "fault_fallback_u",
        Real,
        Parameter,
        U,
        None,
        "input after fault_hold_samples consecutive faulty samples; within [u_min, u_max]"
    ),
    v!(
        vr::MAX_SUBSTEP,
        "max_substep",
        Real,
        Parameter,
        Time,
        POS,
        "longest integration sub-step inside one sample; > 0"
    ),
    v!(
        vr::FAULT_HOLD_SAMPLES,
        "fault_hold_samples",
        Integer,
        Parameter,
        None,
        POS,
        "consecutive faulty samples during which the last u is held"
    ),
    v!(
        vr::MAX_SUBSTEPS,
        "max_substeps",
        Integer,
        Parameter,
        None,
        Some(1.0),
        "most integration sub-steps in one sample; >= 1"
    ),
    v!(
        vr::FILTERS_HOLD,
        "filters_hold",
        Boolean,
        Parameter,
        None,
        None,
        "true: reference model and T_1f held in manual mode and started bumplessly"
    ),
    v!(
        vr::X1,
        "x1",
        Real,
        Input,
        X1,
        None,
        "measured output x1 at the communication point"
    ),
    v!(
        vr::R,
        "r",
        Real,
        Input,
        X1,
        None,
        "command r fed to the reference model"
    ),
    v!(
        vr::F_1A,
        "f_1a",
        Real,
        Input,
        None,
        None,
        "known term f_1a of Model (4) (needs -f_1a > 0)"
    ),
    v!(
        vr::F_1B,
        "f_1b",
        Real,
        Input,
        None,
        None,
        "known term f_1b of Model (4)"
    ),
    v!(
        vr::F_2C,
        "f_2c",
        Real,
        Input,
        None,
        None,
        "known term f_2c of Model (4)"
    ),
    v!(
        vr::U,
        "u",
        Real,
        Output,
        U,
        None,
        "applied input, eq. (2): hold it until the next step; finite, within [u_min, u_max]"
    ),
    v!(
        vr::U_NC,
        "u_nc",
        Real,
        Output,
        U,
        None,
        "unsaturated control law, eq. (85)"
    ),
    v!(
        vr::X1_HAT,
        "x1_hat",
        Real,
        Output,
        X1,
        None,
        "observer estimate of x1, eq. (7a)"
    ),
    v!(
        vr::X2_HAT,
        "x2_hat",
        Real,
        Output,
        X2,
        None,
        "observer estimate of x2, eq. (7b)"
    ),
    v!(
        vr::THETA_HAT1,
        "theta_hat1",
        Real,
        Output,
        None,
        None,
        "theta_hat[0], eq. (54)"
    ),
    v!(
        vr::THETA_HAT2,
        "theta_hat2",
        Real,
        Output,
        None,
        None,
        "theta_hat[1], eq. (54)"
    ),
    v!(vr::X1_BAR, "x1_bar", Real, Output, X1, None, "x1_hat - x1"),
    v!(
        vr::F_V1,
        "f_v1",
        Real,
        Output,
        X1,
        None,
        "dead zone of x1_bar, eq. (28)"
    ),
    v!(vr::SAT_X1, "sat_x1", Real, Output, None, None, "eq. (46)"),
    v!(
        vr::Y_D,
        "y_d",
        Real,
        Output,
        X1,
        None,
        "reference-model output"
    ),
    v!(
        vr::YD_DOT,
        "yd_dot",
        Real,
        Output,
        None,
        None,
        "time derivative of y_d"
    ),
    v!(
        vr::E1,
        "e1",
        Real,
        Output,
        X1,
        None,
        "x1_hat - y_d, eq. (58)"
    ),
    v!(vr::SAT_E1, "sat_e1", Real, Output, None, None, "eq. (69)"),
    v!(vr::T1, "t1", Real, Output, None, None, "T_1, eq. (67)"),
    v!(vr::T1F, "t1f", Real, Output, None, None, "T_1f, eq. (76)"),
    v!(vr::X2DF, "x2df", Real, Output, X2, None, "x_2df, eq. (75)"),
    v!(
        vr::DX2DF,
        "dx2df",
        Real,
        Output,
        None,
        None,
        "dx_2df/dt, eq. (80)"
    ),
    v!(vr::E2, "e2", Real, Output, X2, None, "e2, eq. (74)"),
    v!(
        vr::FAULT,
        "fault",
        Integer,
        Output,
        None,
        None,
        "fault code of the sample (0 none, 1 x1, 2 r, 3 known term, 4 dt, 5 state, 6 u_nc, 8 out of range, 9 rate, 10 dt too long, 255 other)"
    ),
    v!(
        vr::CONSECUTIVE_FAULTS,
        "consecutive_faults",
        Integer,
        Output,
        None,
        None,
        "consecutive faulty samples"
    ),
    v!(
        vr::AUTO,
        "auto",
        Boolean,
        Output,
        None,
        None,
        "true in closed loop"
    ),
    v!(
        vr::F1A_CLAMPED,
        "f1a_clamped",
        Boolean,
        Output,
        None,
        None,
        "-f_1a fell below f1a_floor"
    ),
    v!(
        vr::SATURATED,
        "saturated",
        Boolean,
        Output,
        None,
        None,
        "u_nc outside [u_min, u_max] in auto mode"
    ),
    v!(
        vr::FALLBACK_ACTIVE,
        "fallback_active",
        Boolean,
        Output,
        None,
        None,
        "the fault fallback input is applied"
    ),
];

/// The variable with value reference `vr`.
#[must_use]
pub fn by_vr(vr: u32) -> Option<&'static Var> {
    VARS.iter().find(|v| v.vr == vr)
}
