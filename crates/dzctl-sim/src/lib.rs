//! Simulation side of dzctl: plants, scenarios, integration, recording, metrics and the paper's
//! figures (drawn with `dzctl-plot`).
//!
//! | module | what |
//! |---|---|
//! | [`plant`] | plants of Model (1), each module owning its spec, validation and builder: the batch reactor (eqs. 98–101), a mass–spring–damper, a DC motor's angle, plants written as expressions |
//! | [`expr`] | the expression language of scenario files |
//! | [`signal`], [`command`], [`ph`] | time signals, the command r(t), Appendix A's pH model |
//! | [`scenario`] | TOML scenario files and their validation |
//! | [`integrate`] | ODE integration of one smooth segment (diffsol) |
//! | [`controller`] | the controllers a run can use: the paper's and the baselines, one interface |
//! | [`run`] | continuous and sampled-data closed-loop runs |
//! | [`compare`] | every controller on one scenario: metrics, claims, tables, overlay figures |
//! | [`pipeline`] | one run from start to written outputs: CSV, figures, claims |
//! | [`record`] | rows, sinks, CSV |
//! | [`metrics`] | streaming metrics behind the claims |
//! | [`claims`] | the claims report |
//! | [`figures`] | the paper's figures (Figures 2–4), drawn with `dzctl_plot` |
//! | [`study`] | the sampled-data study: runs per sample time, break detection, tables, figures |
//! | [`bench`](mod@bench) | in-process timing of whole runs |
//! | [`sweep`] | Monte-Carlo sweeps: distributions, parallel runs, shards, summaries |
//! | [`outdir`] | output folders: written aside, locked, renamed into place with a manifest |

#![forbid(unsafe_code)]

pub mod bench;
pub mod claims;
pub mod command;
pub mod compare;
pub mod controller;
pub mod expr;
pub mod figures;
pub mod integrate;
pub mod metrics;
pub mod outdir;
pub mod performance;
pub mod ph;
pub mod pipeline;
pub mod plant;
pub mod record;
pub mod run;
pub mod scenario;
pub mod signal;
pub mod study;
pub mod sweep;
mod tagged;
pub mod tune;
