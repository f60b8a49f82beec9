//! Simulation side of dzctl: plants, scenarios, integration, recording, metrics and plots.
//!
//! | module | what |
//! |---|---|
//! | [`plant`] | plants of Model (1): the batch reactor (eqs. 98–101), a mass–spring–damper |
//! | [`signal`], [`command`], [`ph`] | time signals, the command r(t), Appendix A's pH model |
//! | [`scenario`] | TOML scenario files and their validation |
//! | [`integrate`] | ODE integration of one smooth segment (diffsol) |
//! | [`run`] | continuous and sampled-data closed-loop runs |
//! | [`record`] | rows, sinks, CSV |
//! | [`metrics`] | streaming metrics behind the claims |
//! | [`claims`] | the claims report |
//! | [`plot`], [`figures`] | plotting and the paper's figures |
//! | [`sweep`] | Monte-Carlo sweeps: distributions, parallel runs, shards, summaries |
//! | [`outdir`] | output folders: written aside, locked, renamed into place with a manifest |

pub mod claims;
pub mod command;
pub mod figures;
pub mod integrate;
pub mod metrics;
pub mod outdir;
pub mod ph;
pub mod plant;
pub mod plot;
pub mod record;
pub mod run;
pub mod scenario;
pub mod signal;
pub mod sweep;
