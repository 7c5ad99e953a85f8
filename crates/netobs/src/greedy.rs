//! Greedy forward selection of k sensors, compared with the sets the path-length
//! and closeness heuristics choose (evaluated on the same experiment).

use std::time::Instant;

use netobs_dynamics::SensorSet;
use netobs_filter::{EtaScore, MonteCarlo, Ranges};
use netobs_search::{Greedy, GreedySettings, HeuristicChoice, Heuristics, Objective, PartProgress, heuristic_set};
use serde::Serialize;

use crate::error::{Result, input, setting};
use crate::journal::Header;
use crate::records::{
    GraphRecord, HealthRecord, Timing, VERSION, degeneracy_warning, sensor_labels, sensors_and_variables,
};
use crate::session::Session;
use crate::settings::GreedyRequest;
use crate::setup::{
    FilterRecord, FilterSetup, ModelRecord, ModelSetup, RacingRecord, experiment, objective, observability_scorer,
    racing,
};

#[derive(Debug, Clone, Serialize)]
pub struct GreedyConfig {
    #[serde(flatten)]
    pub model: ModelRecord,
    #[serde(flatten)]
    pub filter: FilterRecord,
    pub k: usize,
    pub score: &'static str,
    pub shortlist: Option<usize>,
    /// η steps used CELF bounds.
    pub lazy: bool,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub transient: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub stride: Option<usize>,
    pub racing: Option<RacingRecord>,
}

/// One step of the search as recorded.
#[derive(Debug, Clone, Serialize)]
pub struct StepRecord {
    pub step: usize,
    /// 1-based.
    pub added: usize,
    pub sensors: Vec<usize>,
    /// The sensors' labels, on a graph file's graph.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sensor_labels: Option<Vec<String>>,
    pub variables: Vec<String>,
    pub eta: Option<f64>,
    pub eta_q1: Option<f64>,
    pub eta_q3: Option<f64>,
    /// The objective's value of the set (η for score eta).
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
    pub path_length: Option<f64>,
    #[serde(flatten)]
    pub health: HealthRecord,
}

/// A heuristic's set with its η.
#[derive(Debug, Clone, Serialize)]
pub struct SetEtaRecord {
    pub sensors: Vec<usize>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sensor_labels: Option<Vec<String>>,
    pub eta: Option<f64>,
    pub eta_q1: Option<f64>,
    pub eta_q3: Option<f64>,
    pub runs: usize,
    pub diverged: usize,
    pub path_length: Option<f64>,
    #[serde(flatten)]
    pub health: HealthRecord,
}

#[derive(Debug, Clone, Serialize)]
pub struct Comparison {
    pub path_length: SetEtaRecord,
    pub closeness: SetEtaRecord,
}

/// The result document (`greedy.json`).
#[derive(Debug, Clone, Serialize)]
pub struct GreedyDocument {
    pub config: GreedyConfig,
    pub graph: GraphRecord,
    pub steps: Vec<StepRecord>,
    pub comparison: Comparison,
    pub version: &'static str,
    pub timing: Timing,
}

/// A greedy search: the document and the search's own result.
#[derive(Debug)]
pub struct GreedyOutcome {
    pub document: GreedyDocument,
    pub result: Greedy,
    pub model: ModelSetup,
}

fn set_eta_record(set: &SensorSet, eta: &EtaScore, setup: &ModelSetup, heuristics: &Heuristics) -> SetEtaRecord {
    let sensors = sensors_and_variables(set, &setup.model.layout()).0;
    SetEtaRecord {
        sensor_labels: sensor_labels(&sensors, &setup.graph),
        sensors,
        eta: eta.eta,
        eta_q1: eta.eta_q1,
        eta_q3: eta.eta_q3,
        runs: eta.runs,
        diverged: eta.diverged,
        path_length: heuristics.score(&set.nodes()).path_length,
        health: HealthRecord::of(eta),
    }
}

fn step_records(result: &Greedy, setup: &ModelSetup, heuristics: &Heuristics) -> Vec<StepRecord> {
    let layout = &setup.model.layout();
    result
        .steps
        .iter()
        .enumerate()
        .map(|(i, s)| {
            let (sensors, variables) = sensors_and_variables(&s.set, layout);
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
                path_length: heuristics.score(&s.set.nodes()).path_length,
                health: HealthRecord::of(&s.eta),
            }
        })
        .collect()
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
    let heuristics = Heuristics::new(&model.graph, model.model.node_parameter().map(|p| p.values));
    let scorer = with_observability
        .then(|| observability_scorer(&experiment, &model, transient, request.window.stride))
        .transpose()?;
    let runs = filter.runs;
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
        runs,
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
        score: objective.measure(),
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
    let document = GreedyDocument {
        config,
        graph: GraphRecord::of(&model.graph),
        steps: step_records(&result, &model, &heuristics),
        comparison: Comparison {
            path_length: set_eta_record(&compare[0], &etas[0], &model, &heuristics),
            closeness: set_eta_record(&compare[1], &etas[1], &model, &heuristics),
        },
        version: VERSION,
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
