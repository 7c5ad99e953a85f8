//! Greedy forward selection of k sensors, compared with the sets the path-length
//! and closeness heuristics choose (evaluated on the same experiment).

use std::time::Instant;

use netobs_dynamics::SensorSet;
use netobs_filter::{EtaScore, MonteCarlo, Ranges};
use netobs_search::{
    BoundScorer, Greedy, GreedySettings, HeuristicChoice, Heuristics, LazyCheck, Objective, PartProgress, heuristic_set,
};
use serde::{Deserialize, Serialize};

use crate::convergence::{self, ConvergenceRecord};
use crate::error::{Result, input, setting};
use crate::journal::Header;
use crate::records::{
    GraphRecord, HealthRecord, Timing, VERSION, degeneracy_warning, sensor_labels, sensors_and_variables,
    unobservable_warning,
};
use crate::session::Session;
use crate::settings::GreedyRequest;
use crate::setup::{
    FilterRecord, FilterSetup, ModelRecord, ModelSetup, RacingRecord, bound_scorer, experiment, objective,
    observability_scorer, racing,
};

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct GreedyConfig {
    #[serde(flatten)]
    pub model: ModelRecord,
    #[serde(flatten)]
    pub filter: FilterRecord,
    pub k: usize,
    pub score: String,
    #[serde(deserialize_with = "Option::deserialize")]
    pub shortlist: Option<usize>,
    /// η steps used CELF bounds.
    pub lazy: bool,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub transient: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub stride: Option<usize>,
    #[serde(deserialize_with = "Option::deserialize")]
    pub racing: Option<RacingRecord>,
}

/// One step of the search as recorded.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct StepRecord {
    pub step: usize,
    /// 1-based.
    pub added: usize,
    pub sensors: Vec<usize>,
    /// The sensors' labels, on a graph file's graph.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sensor_labels: Option<Vec<String>>,
    pub variables: Vec<String>,
    #[serde(deserialize_with = "Option::deserialize")]
    pub eta: Option<f64>,
    #[serde(deserialize_with = "Option::deserialize")]
    pub eta_q1: Option<f64>,
    #[serde(deserialize_with = "Option::deserialize")]
    pub eta_q3: Option<f64>,
    /// The objective's value of the set (η for score eta).
    #[serde(deserialize_with = "Option::deserialize")]
    pub value: Option<f64>,
    /// Runs behind the set's η.
    pub runs: usize,
    pub diverged: usize,
    /// Filter runs spent on the step over all candidates.
    pub runs_spent: u64,
    /// Candidates scored at the step.
    pub candidates: usize,
    /// Candidates lazy evaluation skipped by their bound.
    pub skipped: usize,
    #[serde(deserialize_with = "Option::deserialize")]
    pub path_length: Option<f64>,
    /// The sink components (1-based) the set misses: structurally unobservable.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub missed_sinks: Vec<usize>,
    #[serde(flatten)]
    pub health: HealthRecord,
}

/// A heuristic's set with its η.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct SetEtaRecord {
    pub sensors: Vec<usize>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sensor_labels: Option<Vec<String>>,
    #[serde(deserialize_with = "Option::deserialize")]
    pub eta: Option<f64>,
    #[serde(deserialize_with = "Option::deserialize")]
    pub eta_q1: Option<f64>,
    #[serde(deserialize_with = "Option::deserialize")]
    pub eta_q3: Option<f64>,
    pub runs: usize,
    pub diverged: usize,
    #[serde(deserialize_with = "Option::deserialize")]
    pub path_length: Option<f64>,
    /// The information bound of the set, when the search is by the bound.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub bound: Option<f64>,
    /// The sink components (1-based) the set misses: structurally unobservable.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub missed_sinks: Vec<usize>,
    #[serde(flatten)]
    pub health: HealthRecord,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Comparison {
    pub path_length: SetEtaRecord,
    pub closeness: SetEtaRecord,
}

/// The result document (`greedy.json`).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct GreedyDocument {
    pub config: GreedyConfig,
    pub graph: GraphRecord,
    pub steps: Vec<StepRecord>,
    /// The particle-count check of every step's set (`converge`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub convergence: Option<ConvergenceRecord>,
    pub comparison: Comparison,
    /// The document's format ([`crate::report::SCHEMA`]).
    #[serde(default = "crate::report::schema_one")]
    pub schema: u32,
    pub version: String,
    pub timing: Timing,
}

/// A greedy search: the document and the search's own result.
#[derive(Debug)]
pub struct GreedyOutcome {
    pub document: GreedyDocument,
    pub result: Greedy,
    pub model: ModelSetup,
}

/// Sink numbers counted from 1, as users see them.
pub(crate) fn one_based(sinks: &[usize]) -> Vec<usize> {
    sinks.iter().map(|k| k + 1).collect()
}

fn set_eta_record(
    set: &SensorSet,
    eta: &EtaScore,
    setup: &ModelSetup,
    heuristics: &Heuristics,
    bound: Option<&BoundScorer>,
) -> Result<SetEtaRecord> {
    let sensors = sensors_and_variables(set, &setup.model.layout()).0;
    let h = heuristics.score(&set.nodes());
    Ok(SetEtaRecord {
        bound: bound.map(|b| b.score(set)).transpose()?.map(|b| b.eta),
        sensor_labels: sensor_labels(&sensors, &setup.graph),
        sensors,
        eta: eta.eta,
        eta_q1: eta.eta_q1,
        eta_q3: eta.eta_q3,
        runs: eta.runs,
        diverged: eta.diverged,
        path_length: h.path_length,
        missed_sinks: one_based(&h.missed_sinks),
        health: HealthRecord::of(eta),
    })
}

fn step_records(result: &Greedy, setup: &ModelSetup, heuristics: &Heuristics) -> Vec<StepRecord> {
    let layout = &setup.model.layout();
    result
        .steps
        .iter()
        .enumerate()
        .map(|(i, s)| {
            let (sensors, variables) = sensors_and_variables(&s.set, layout);
            let h = heuristics.score(&s.set.nodes());
            StepRecord {
                step: i + 1,
                added: s.added + 1,
                sensor_labels: sensor_labels(&sensors, &setup.graph),
                sensors,
                variables,
                eta: s.eta.eta,
                eta_q1: s.eta.eta_q1,
                eta_q3: s.eta.eta_q3,
                value: s.value,
                runs: s.eta.runs,
                diverged: s.eta.diverged,
                runs_spent: s.runs,
                candidates: s.candidates,
                skipped: s.skipped,
                path_length: h.path_length,
                missed_sinks: one_based(&h.missed_sinks),
                health: HealthRecord::of(&s.eta),
            }
        })
        .collect()
}

/// How far a lazy step's winner may gain beyond its bound, as a fraction of the
/// η it improved on, before the warning says the bound failed: a margin for
/// the Monte Carlo error of two gains.
const LAZY_EXCESS: f64 = 0.1;

/// The warning for lazy steps whose winner gained more than its bound allowed:
/// under diminishing returns Δ_S(v) ≤ Δ_last(v), and an excess over
/// max(Δ_last, 0) of more than [`LAZY_EXCESS`] × η(S) means the candidates
/// the step skipped by their bounds were not ruled out.
///
/// `steps` gives each step's η, lazy check and skipped count, in order.
fn lazy_warning(steps: impl IntoIterator<Item = (Option<f64>, Option<LazyCheck>, usize)>) -> Option<String> {
    let failed: Vec<(usize, f64, f64, usize)> = steps
        .into_iter()
        .enumerate()
        .filter_map(|(i, (eta, check, skipped))| {
            let check = check?;
            let before = eta? + check.gain;
            (check.gain - check.bound.max(0.0) > LAZY_EXCESS * before).then_some((
                i + 1,
                check.gain,
                check.bound,
                skipped,
            ))
        })
        .collect();
    let &(step, gain, bound, skipped) = failed.first()?;
    let steps: Vec<String> = failed.iter().map(|f| f.0.to_string()).collect();
    Some(format!(
        "lazy evaluation's assumption (diminishing returns) failed at step{} {}: at step {step} the added node \
         lowered η by {gain:.3e}, against the gain of {bound:.3e} its bound allowed, so the {skipped} candidates \
         skipped by their bounds were not ruled out; turn lazy evaluation off (--no-lazy, or lazy=False in \
         Python) to score them",
        if failed.len() == 1 { "" } else { "s" },
        steps.join(", ")
    ))
}

/// Chooses `request.k` sensors one at a time.
pub fn greedy(request: &GreedyRequest, session: &Session<'_>) -> Result<GreedyOutcome> {
    let started = Instant::now();
    let model = ModelSetup::new(&request.model)?;
    let mut filter = FilterSetup::new(&request.filter, &model)?;
    let n = model.graph.node_count();
    let k = request.k;
    if k == 0 || k > n {
        return Err(input(format!(
            "{} {k}: greedy search chooses 1..{n} sensors on this {n}-node graph",
            setting("k")
        )));
    }
    let objective = objective(&request.score)?;
    let racing = racing(&request.racing, 3)?;
    if request.shortlist == Some(0) {
        return Err(input(format!(
            "{} 0: each step needs at least one candidate",
            setting("shortlist")
        )));
    }
    session.warn_all(&model.graph_warnings());
    let layout = model.model.layout();
    let with_observability = objective.needs_observability();
    let transient = model.transient(request.window.transient)?;
    let experiment = experiment(&model, &mut filter, session.warn)?;
    let monte_carlo = MonteCarlo::new(session.threads)?;
    let heuristics = model.heuristics();
    let scorer = with_observability
        .then(|| observability_scorer(&experiment, &model, transient, request.window.stride))
        .transpose()?;
    let bound = bound_scorer(
        &experiment,
        filter.normalization,
        n.saturating_mul(k),
        k * layout.vars_per_node(),
        objective == Objective::Bound,
        Some(false),
    )?;
    // The bound needs no filter runs: the search and the heuristics' sets get none.
    let runs = if objective.needs_eta() { filter.runs } else { 0 };
    // The heuristics' own sets, evaluated after the search on the same experiment
    // (common random numbers).
    let chosen = |which| SensorSet::new(&heuristic_set(&heuristics, n, k, which), filter.measure, &layout);
    let compare = [
        chosen(HeuristicChoice::PathLength)?,
        chosen(HeuristicChoice::Closeness)?,
    ];
    let compare_items = compare.len() as u64 * runs;
    let settings = GreedySettings {
        k,
        runs: filter.runs,
        normalization: filter.normalization,
        objective,
        racing: if objective == Objective::Eta { racing } else { None },
        measure: filter.measure,
        shortlist: request.shortlist,
        lazy: request.lazy,
    };
    session.progress.set_total(settings.items(n) + compare_items);
    let config = GreedyConfig {
        model: model.record.clone(),
        filter: filter.record.clone(),
        k,
        score: objective.measure().into(),
        shortlist: request.shortlist,
        lazy: settings.lazy && objective == Objective::Eta,
        transient: with_observability.then_some(transient),
        stride: with_observability.then_some(request.window.stride),
        racing: settings.racing.map(RacingRecord::from),
    };
    let header = Header::new("greedy", serde_json::to_value(&config)?, serde_json::Value::Null, None);
    let journal = session.open_journal(&header, &layout)?;
    // The heuristics' sets follow the search, so the progress total only shrinks.
    let search_progress = PartProgress {
        inner: session.progress,
        before: 0,
        after: compare_items,
    };
    let result = netobs_search::greedy(
        &experiment,
        &monte_carlo,
        &heuristics,
        scorer.as_ref(),
        bound.as_ref(),
        settings,
        session.control(&search_progress, &journal),
    )
    .map_err(|e| session.error(e))?;
    let ranges = Ranges::of(experiment.truth(), &layout, filter.normalization)?;
    let outcomes = netobs_search::evaluate(
        &experiment,
        &monte_carlo,
        &compare,
        0..runs,
        session.control(session.progress, &journal),
    )
    .map_err(|e| session.error(e))?;
    if let Some(journal) = &journal {
        journal.finish()?;
    }
    let etas: Vec<EtaScore> = outcomes
        .iter()
        .map(|o| EtaScore::from_runs(o, &layout, &ranges))
        .collect();
    let scored = result.steps.iter().map(|s| &s.eta).chain(&etas);
    if let Some(warning) = degeneracy_warning(
        scored,
        filter.config.particles(),
        layout.dim(),
        "sets (the chosen sets and the heuristics')",
    ) {
        (session.warn)(&warning);
    }
    if let Some(warning) = lazy_warning(result.steps.iter().map(|s| (s.eta.eta, s.lazy_check, s.skipped))) {
        (session.warn)(&warning);
    }
    if let Some(last) = result.steps.last() {
        let missed = heuristics.score(&last.set.nodes()).missed_sinks;
        if let Some(warning) = unobservable_warning(&[&missed], &model.graph, "sets") {
            (session.warn)(&format!("the greedy set of {} sensors: {warning}", last.set.len()));
        }
    }
    let convergence = if request.converge && objective.needs_eta() {
        let chosen: Vec<SensorSet> = result.steps.iter().map(|s| s.set.clone()).collect();
        // The steps' N_p runs are in the search's journal where it has them all; else they run again.
        Some(convergence::check(
            &model,
            &request.filter,
            &filter,
            &ranges,
            &chosen,
            convergence::Base::Journal(journal.as_ref()),
            1000,
            session,
        )?)
    } else {
        None
    };
    let document = GreedyDocument {
        convergence,
        config,
        graph: GraphRecord::of(&model.graph),
        steps: step_records(&result, &model, &heuristics),
        comparison: Comparison {
            path_length: set_eta_record(&compare[0], &etas[0], &model, &heuristics, bound.as_ref())?,
            closeness: set_eta_record(&compare[1], &etas[1], &model, &heuristics, bound.as_ref())?,
        },
        schema: crate::report::SCHEMA,
        version: VERSION.into(),
        timing: Timing {
            wall_seconds: started.elapsed().as_secs_f64(),
            threads: monte_carlo.threads(),
        },
    };
    Ok(GreedyOutcome {
        document,
        result,
        model,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn check(bound: f64, gain: f64) -> Option<LazyCheck> {
        Some(LazyCheck { bound, gain })
    }

    #[test]
    fn lazy_warning_fires_when_a_gain_exceeds_its_bound_by_a_tenth_of_eta() {
        // η(S) = 1.0 before each step: an excess of 0.1 is the limit.
        assert_eq!(lazy_warning([(Some(0.8), check(0.1, 0.2), 5)]), None);
        assert_eq!(lazy_warning([(Some(0.7), check(0.2, 0.3), 5), (None, None, 0)]), None);
        let one = lazy_warning([(Some(0.9), None, 0), (Some(0.7), check(0.1, 0.3), 5)]).unwrap();
        assert!(
            one.contains("at step 2:") && one.contains("3.000e-1") && one.contains("the 5 candidates"),
            "{one}"
        );
        // A negative bound counts as no gain: 0.15 gained against −0.5 is 0.15 over.
        let two = lazy_warning([(Some(0.85), check(-0.5, 0.15), 3), (Some(0.6), check(0.0, 0.25), 2)]).unwrap();
        assert!(
            two.contains("at steps 1, 2:") && two.contains("at step 1 the added node"),
            "{two}"
        );
        assert_eq!(lazy_warning([(Some(0.5), check(0.9, 0.5), 1)]), None);
    }
}
