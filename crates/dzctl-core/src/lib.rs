//! # dzctl-core
//!
//! The robust observer-based adaptive controller with dead-zone Lyapunov functions of Rincón,
//! Restrepo & Hoyos (*Computation* 9(8):82, 2021) for second-order SISO plants
//!
//! ```text
//! dx1/dt = −f_1a x2 + f_1b + δ1,   dx2/dt = f_2c + b u + δ_2b,   u = sat(u_nc)   (eqs. 2, 4)
//! ```
//!
//! with `x1` measured and `x2` unknown: the state observer of Theorem 1 and the
//! adaptive-backstepping / dynamic-surface controller of Theorem 2.
//!
//! `#![no_std]`, no allocation, no panics in the control path. Two faces share one set of
//! formulas:
//! - continuous-time: [`LoopState::evaluate`] gives the time derivative of every observer and
//!   controller state, so a simulator integrates them together with the plant;
//! - sampled-data: [`Controller::step`] for deployment, stable for any sample time.
//!
//! | module | what | equations |
//! |---|---|---|
//! | [`deadzone`] | dead zones, saturations | (2), (28), (46), (61), (69), (70), (82), (88) |
//! | [`mod@reference`] | reference model `(a_m/(p+a_m))² r` | Theorem 2 |
//! | [`observer`] | x̂1, x̂2, θ̂ | (7), (41), (48), (54) |
//! | [`controller`] | e1, T_1, T_1f, x_2df, e2, u_nc | (58), (67), (74)–(76), (80), (85) |
//! | [`law`] | the continuous-time face | all of the above |
//! | [`sampled`] | the sampled-data face, manual/auto, guards | — |
//! | [`params`] | parameters and their validation | — |
//! | [`conditions`] | the theorems' sufficient conditions | (90), (96) |
//! | [`baseline`] | PID, ADRC, SMC and the quadratic-Lyapunov ablation, to compare against | see each module |
//! | [`guard`] | the baselines' shared checks, fault hold and fallback | — |
//!
//! # Example
//! ```
//! use dzctl_core::{Controller, InitialState, KnownTerms, Mode, Options, Params};
//!
//! // Table 1, case 2, with a_m = 2 and a_2 = 1/τ_v = 10 (choices the paper leaves open).
//! let p = Params {
//!     eps: 0.003, k_o: 0.2, a_2: 10.0, gamma_a: 1.0, gamma_b: 1.0,
//!     k_c1: 0.00005, k_c2: 0.4, tau_t1: 0.001, k_f: 0.0031, a_m: 2.0,
//!     b_m: 10.0, u_min: 0.0, u_max: 0.2, f1a_floor: 1e-6,
//! };
//! let init = InitialState { x1_hat: 0.0, x2_hat: 0.0, theta_hat: [0.0; 2], t1f: 0.0, z1: 0.0, y_d: 0.0 };
//! let mut c = Controller::new(p, init, Mode::Manual { u: 0.0 }, Options::default()).unwrap();
//!
//! // A batch reactor with volume 2 L and influent base 3 mol/L: f_1a = −(3 − x1)/2 (eq. 100).
//! let known = |x1: f64| KnownTerms { f_1a: -(3.0 - x1) / 2.0, f_1b: 0.0, f_2c: 0.0 };
//! let out = c.step(0.0, 0.0, known(0.0), 0.0);
//! assert_eq!(out.u(), 0.0);
//!
//! c.set_mode(Mode::Auto).unwrap();
//! let out = c.step(0.0, 0.01, known(0.0), 0.001);
//! assert!(out.u() >= p.u_min && out.u() <= p.u_max);
//!
//! // A NaN measurement never reaches the output.
//! let out = c.step(f64::NAN, 0.01, known(0.0), 0.001);
//! assert!(out.fault.is_some() && out.u().is_finite());
//! ```
#![no_std]
#![forbid(unsafe_code)]
#![warn(missing_docs)]
// This crate is the code that runs in the control loop, on a microcontroller too: an index out of
// bounds here is a panic inside the loop. Arrays are fixed-size and read by destructuring or
// iterators; `get` (with its fallback documented) only where an index can be out of range.
// Denied here rather than in the workspace table (root Cargo.toml), which holds the lints common to
// every crate: this one is for the core alone, and a crate's `[lints]` cannot add to
// `workspace = true`. It covers this library only; its tests and benches are crates of their own.
#![deny(clippy::indexing_slicing)]

pub mod baseline;
pub mod conditions;
pub mod controller;
pub mod deadzone;
pub mod expint;
pub mod guard;
pub mod known;
pub mod law;
pub mod observer;
pub mod params;
pub mod reference;
pub mod sampled;

pub use baseline::{Law, SignalSet};
pub use conditions::{condition_report, Condition, ConditionReport, Verdict};
pub use known::KnownTerms;
pub use law::{BumplessRest, Drive, FilterPolicy, Inputs, LoopState, Signals, N_STATES};
pub use observer::{ObserverSignals, ObserverState};
pub use params::{InitialState, Num, ParamError, ParamErrorKind, Params};
pub use reference::ReferenceModel;
pub use sampled::{Controller, Fault, Mode, Options, Output};
