//! The search's settings checked: racing, the objective, the observability and
//! bound scorers with their size limits, the runs and bootstrap bounds.

use netobs_dynamics::Model;
use netobs_filter::{Experiment, Normalization};
use netobs_search::{BoundScorer, Objective, ObservabilityScorer, Racing};
use netobs_topology::shown;
use serde::{Deserialize, Serialize};

use super::model::ModelSetup;
use crate::error::{Result, input, setting};
use crate::settings::RacingSettings;

/// The racing settings, `None` with fixed runs; `default_keep` when `keep` is not given.
pub fn racing(args: &RacingSettings, default_keep: usize) -> Result<Option<Racing>> {
    if args.fixed_runs {
        return Ok(None);
    }
    Ok(Some(
        Racing {
            keep: args.keep.unwrap_or(default_keep),
            confidence: args.confidence,
            round: args.round,
        }
        .check()?,
    ))
}

/// Racing settings as recorded in a result's `config`.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct RacingRecord {
    pub keep: usize,
    pub confidence: f64,
    pub round: u64,
}

impl From<Racing> for RacingRecord {
    fn from(r: Racing) -> Self {
        RacingRecord {
            keep: r.keep,
            confidence: r.confidence,
            round: r.round,
        }
    }
}

/// `score` by name.
pub fn objective(name: &str) -> Result<Objective> {
    Objective::by_name(name).ok_or_else(|| {
        input(format!(
            "{} `{}`: expected one of {}",
            setting("score"),
            shown(name),
            Objective::NAMES.join(", ")
        ))
    })
}

/// δ_o, Gramian and structural scores along `experiment`'s truth, after `transient` seconds.
pub fn observability_scorer<'a>(
    experiment: &'a Experiment<Model>,
    model: &ModelSetup,
    transient: f64,
    stride: usize,
) -> Result<ObservabilityScorer<'a, Model>> {
    let steps = (transient / model.grid.dt()).round() as usize;
    Ok(ObservabilityScorer::new(
        experiment.model(),
        experiment.truth(),
        experiment.layout().clone(),
        steps,
        stride,
        model.record.seed,
    )?)
}

/// Flops of the information bound that are spent beside η without being asked
/// (a few seconds): above this a ranking or eval leaves the bound out unless
/// `bound` asks for it.
pub const BOUND_AUTO_FLOPS: f64 = 2e10;

/// Flops of the information bound a request may ask for: above this it is
/// refused, naming the cost (about an hour on 2 cores at the measured 1.3–2.7
/// Gflop/s per core, docs/FILTERS.md).
pub const BOUND_LIMIT_FLOPS: f64 = 1.5e13;

/// Bytes the bound's Jacobians along the truth may take.
pub const BOUND_LIMIT_BYTES: f64 = 8e9;

/// The bound's scorer for `sets` sets of up to `measured` states each, when the
/// request wants it: `required` (the score is the bound), or `want` (`Some(true)`:
/// asked for beside η; `None`: only when it costs under [`BOUND_AUTO_FLOPS`]).
pub fn bound_scorer(
    experiment: &Experiment<Model>,
    normalization: Normalization,
    sets: usize,
    measured: usize,
    required: bool,
    want: Option<bool>,
) -> Result<Option<BoundScorer>> {
    if want == Some(false) && !required {
        return Ok(None);
    }
    let (flops, bytes) = BoundScorer::estimate(experiment, sets, measured)?;
    let asked = required || want == Some(true);
    if !asked && flops > BOUND_AUTO_FLOPS {
        return Ok(None);
    }
    if bytes > BOUND_LIMIT_BYTES {
        return Err(input(format!(
            "{}: the information bound's Jacobians along the truth would take about {:.1} GB (one per step, sparse), \
             beyond the {:.0} GB this tool allows; fewer steps (a shorter horizon, a larger dt) or a smaller network",
            setting("score"),
            bytes / 1e9,
            BOUND_LIMIT_BYTES / 1e9
        )));
    }
    if flops > BOUND_LIMIT_FLOPS {
        let n = experiment.layout().dim();
        return Err(input(format!(
            "{}: the information bound of {sets} set{} on {n} states would cost about {flops:.1e} flops (its \
             Riccati recursion is O(n² m) per step for m measured states), beyond the {BOUND_LIMIT_FLOPS:.1e} \
             (about an hour) this tool runs; fewer sets, fewer steps (a shorter horizon) or a smaller network",
            setting("score"),
            if sets == 1 { "" } else { "s" }
        )));
    }
    Ok(Some(BoundScorer::new(experiment, normalization)?))
}

/// The most Monte Carlo runs per set: far beyond any study's 100, and small
/// enough that runs × sets never overflows a counter.
pub const MAX_RUNS: u64 = 1_000_000;

/// `runs`: at least one, at most [`MAX_RUNS`].
pub fn check_runs(runs: u64) -> Result<()> {
    if runs == 0 {
        return Err(input(format!(
            "{} = 0: need at least one Monte Carlo run",
            setting("runs")
        )));
    }
    if runs > MAX_RUNS {
        return Err(input(format!(
            "{} = {runs}: the limit is {MAX_RUNS} Monte Carlo runs per set",
            setting("runs")
        )));
    }
    Ok(())
}

/// The fewest and most bootstrap replicates a 95% interval is computed from:
/// fewer than 10 put the 2.5% and 97.5% points on the extremes of a handful of
/// draws (0 collapses every interval to [ρ, ρ]).
pub const BOOTSTRAP_REPLICATES: std::ops::RangeInclusive<usize> = 10..=1_000_000;

/// `bootstrap` within [`BOOTSTRAP_REPLICATES`].
pub fn check_bootstrap(bootstrap: usize) -> Result<()> {
    if BOOTSTRAP_REPLICATES.contains(&bootstrap) {
        Ok(())
    } else {
        Err(input(format!(
            "{} {bootstrap}: the confidence intervals need {} to {} bootstrap replicates (default 1000)",
            setting("bootstrap"),
            BOOTSTRAP_REPLICATES.start(),
            BOOTSTRAP_REPLICATES.end()
        )))
    }
}
