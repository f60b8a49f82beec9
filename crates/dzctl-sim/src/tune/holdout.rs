//! Held-out plants: the tuned and the untuned gains judged on a sweep's draws.

use rayon::prelude::*;
use serde::Serialize;

use super::{evaluate, TuneResult};
use crate::controller::ControllerName;
use crate::scenario::{Scenario, ScenarioFile};
use crate::sweep::{stats, Stats, Sweep};

/// The tuned and the untuned gains judged on held-out plants: the first `runs` draws of a
/// Monte-Carlo sweep (issue 11: "tune on the nominal plant, then evaluate on a held-out
/// Monte-Carlo set of perturbed plants"), each with the cost of the tune (normalised by the
/// nominal paper controller's run, as in the tune).
#[derive(Clone, Debug, Serialize)]
pub struct Holdout {
    /// The sweep's name.
    pub sweep: String,
    /// Draws evaluated.
    pub runs: usize,
    /// Cost of the untuned gains over the draws (failed draws cost [`super::FAILED_COST`]).
    pub untuned: Stats,
    /// Cost of the tuned gains over the draws.
    pub tuned: Stats,
    /// Draws where the tuned gains cost less.
    pub tuned_better: usize,
    /// Draws that failed with the untuned gains.
    pub untuned_failed: usize,
    /// Draws that failed with the tuned gains.
    pub tuned_failed: usize,
    /// Draws whose scenario was invalid (left out).
    pub invalid: usize,
}

/// Evaluates the untuned (`untuned`, the scenario's gains) and the tuned gains of `r` on the
/// first `runs` draws of `sweep` (in parallel; the plants and sensor seeds are the sweep's; the
/// baselines' tables are those of the tuned scenario `base`, and the tuned gains are set into
/// each drawn scenario).
#[must_use]
pub fn holdout(
    base: &ScenarioFile,
    sweep: &Sweep,
    runs: usize,
    name: ControllerName,
    untuned: &[f64],
    r: &TuneResult,
) -> Holdout {
    let runs = runs.min(sweep.runs);
    let pairs: Vec<Option<(f64, bool, f64, bool)>> = (0..runs)
        .into_par_iter()
        .map(|i| {
            let mut file = sweep.scenario(&sweep.draw(i)).ok()?.file().clone();
            file.controllers = base.controllers.clone();
            let sc = Scenario::from_file(file).ok()?;
            let (cu, fu, _) = evaluate(sc.file(), name, r.cost, &r.normalisers, untuned);
            let (ct, ft, _) = evaluate(sc.file(), name, r.cost, &r.normalisers, &r.tuned);
            Some((cu, fu.is_some(), ct, ft.is_some()))
        })
        .collect();
    let ok: Vec<_> = pairs.iter().flatten().collect();
    Holdout {
        sweep: sweep.name.clone(),
        runs,
        untuned: stats(ok.iter().map(|p| p.0)),
        tuned: stats(ok.iter().map(|p| p.2)),
        tuned_better: ok.iter().filter(|p| p.2 < p.0).count(),
        untuned_failed: ok.iter().filter(|p| p.1).count(),
        tuned_failed: ok.iter().filter(|p| p.3).count(),
        invalid: runs - ok.len(),
    }
}
