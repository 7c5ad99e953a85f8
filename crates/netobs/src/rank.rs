//! Every sensor set of the requested size(s), ranked by η (or another score),
//! with the heuristics and their rank correlations with η.

use std::collections::BTreeMap;
use std::time::Instant;

use netobs_dynamics::{SensorSet, StateLayout};
use netobs_filter::{MonteCarlo, Ranges};
use netobs_search::{Objective, RankCorrelation, RankSettings, RankedSet, Ranking, SizeRange, all_sets, rank_sets};
use netobs_topology::Graph;
use serde::{Deserialize, Serialize};

use crate::convergence::{self, ConvergenceRecord};
use crate::error::{Error, Result, input, setting};
use crate::journal::{Header, JournalFile, ShardRecord};
use crate::records::{
    EtaRecord, GraphRecord, HealthRecord, Timing, VERSION, csv_number, degeneracy_warning, unobservable_warning,
};
use crate::session::Session;
use crate::settings::RankRequest;
use crate::setup::{
    FilterRecord, FilterSetup, ModelRecord, ModelSetup, RacingRecord, bound_scorer, check_bootstrap, experiment,
    objective, observability_scorer, racing,
};

/// Refuse enumerations beyond this many sets.
pub const MAX_SETS: u128 = 5_000_000;

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct RankConfig {
    #[serde(flatten)]
    pub model: ModelRecord,
    #[serde(flatten)]
    pub filter: FilterRecord,
    pub k: String,
    pub bootstrap: usize,
    pub score: String,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub transient: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub stride: Option<usize>,
    #[serde(deserialize_with = "Option::deserialize")]
    pub racing: Option<RacingRecord>,
}

/// One ranked set as recorded.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct SetRecord {
    pub rank: usize,
    /// The study's ties: sets whose interquartile range overlaps that of their
    /// group's best set share a group.
    pub tie_group: usize,
    #[serde(flatten)]
    pub eta: EtaRecord,
    /// η's 95 % percentile-bootstrap interval over the set's runs.
    #[serde(deserialize_with = "Option::deserialize")]
    pub eta_ci: Option<[f64; 2]>,
    /// η(set)/η(best) over the runs both had, with its 95 % paired-bootstrap
    /// interval ([`netobs_search::EtaUncertainty`]).
    #[serde(deserialize_with = "Option::deserialize")]
    pub ratio_to_best: Option<f64>,
    #[serde(deserialize_with = "Option::deserialize")]
    pub ratio_to_best_ci: Option<[f64; 2]>,
    #[serde(deserialize_with = "Option::deserialize")]
    pub paired_runs: Option<usize>,
    /// The ratio's interval contains 1.
    #[serde(deserialize_with = "Option::deserialize")]
    pub indistinguishable_from_best: Option<bool>,
    #[serde(deserialize_with = "Option::deserialize")]
    pub path_length: Option<f64>,
    #[serde(deserialize_with = "Option::deserialize")]
    pub p_center: Option<f64>,
    #[serde(deserialize_with = "Option::deserialize")]
    pub dynamical_mismatch: Option<f64>,
    pub closeness: f64,
    pub degree: f64,
    /// The information bound (bound-η, METHOD.md §14), where the ranking computes it.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub bound: Option<f64>,
    /// bound-η / η: the filter's efficiency against the bound.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub efficiency: Option<f64>,
    /// Out-closeness and out-degree sums, on a directed graph.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub out_closeness: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub out_degree: Option<f64>,
    /// The sink components (1-based, as in the graph's `structure`) the set
    /// misses: structurally unobservable.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub missed_sinks: Vec<usize>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub delta_o: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub delta_o_resolvable: Option<bool>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub gramian_lambda_min: Option<f64>,
    /// Absent: not computed; `null`: computed and undefined (a singular Gramian).
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "crate::records::computed"
    )]
    pub gramian_log_det: Option<Option<f64>>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub structurally_observable: Option<bool>,
}

impl SetRecord {
    /// The value of the measure `name` (a correlation's name) for this set; δ_o
    /// only where it is resolvable.
    pub fn measure(&self, name: &str) -> Option<f64> {
        match name {
            "eta" => self.eta.eta,
            "path_length" => self.path_length,
            "p_center" => self.p_center,
            "dynamical_mismatch" => self.dynamical_mismatch,
            "closeness" => Some(self.closeness),
            "degree" => Some(self.degree),
            "out_closeness" => self.out_closeness,
            "out_degree" => self.out_degree,
            "bound" => self.bound,
            "delta_o" => self.delta_o.filter(|_| self.delta_o_resolvable == Some(true)),
            "gramian_lambda_min" => self.gramian_lambda_min,
            "gramian_log_det" => self.gramian_log_det.flatten(),
            _ => None,
        }
    }
}

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct CorrelationRecord {
    pub n: usize,
    pub spearman: f64,
    pub spearman_ci: [f64; 2],
    pub kendall: f64,
    pub kendall_ci: [f64; 2],
}

impl From<&RankCorrelation> for CorrelationRecord {
    fn from(c: &RankCorrelation) -> Self {
        CorrelationRecord {
            n: c.n,
            spearman: c.spearman,
            spearman_ci: [c.spearman_ci.0, c.spearman_ci.1],
            kendall: c.kendall,
            kendall_ci: [c.kendall_ci.0, c.kendall_ci.1],
        }
    }
}

/// The result document (`result.json` of `rank`).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct RankDocument {
    pub config: RankConfig,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub shard: Option<ShardRecord>,
    pub graph: GraphRecord,
    pub sets: Vec<SetRecord>,
    pub correlations: BTreeMap<String, Option<CorrelationRecord>>,
    /// The particle-count check of the best sets (`converge`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub convergence: Option<ConvergenceRecord>,
    /// The document's format ([`crate::report::SCHEMA`]).
    #[serde(default = "crate::report::schema_one")]
    pub schema: u32,
    pub version: String,
    pub timing: Timing,
}

impl RankDocument {
    /// result.csv's columns. The filter's health is `ess_fraction` or
    /// `spread_ratio` ([`HealthRecord::column`]); the information bound adds
    /// `bound` and `efficiency` where computed, a directed graph the
    /// out-centralities, a graph a set can miss a sink component of
    /// `missed_sinks`, and a graph file's graph the sensors' labels.
    pub fn csv_columns(&self) -> Vec<&'static str> {
        let mut columns = vec![
            "rank",
            "tie_group",
            "sensors",
            "variables",
            "eta",
            "eta_q1",
            "eta_q3",
            "eta_ci_lo",
            "eta_ci_hi",
            "ratio_to_best",
            "ratio_ci_lo",
            "ratio_ci_hi",
            "indistinguishable_from_best",
            "runs",
            "diverged",
            HealthRecord::column(&self.config.filter.filter),
            "path_length",
            "p_center",
            "dynamical_mismatch",
            "closeness",
            "degree",
            "delta_o",
            "gramian_lambda_min",
        ];
        if self.bounded() {
            columns.extend(["bound", "efficiency"]);
        }
        if self.graph.directed {
            columns.extend(["out_closeness", "out_degree"]);
        }
        if self.graph.structure.is_some() {
            columns.push("missed_sinks");
        }
        if self.labelled() {
            columns.push("sensor_labels");
        }
        columns
    }

    /// result.csv's rows, one per set in rank order, cells as [`Self::csv_columns`]
    /// names them: numbers in shortest round-trip form, empty when undefined;
    /// lists joined by a space (labels by `;`).
    pub fn csv_rows(&self) -> Vec<Vec<String>> {
        let join = |v: &[usize]| v.iter().map(usize::to_string).collect::<Vec<_>>().join(" ");
        let (bounded, labelled) = (self.bounded(), self.labelled());
        self.sets
            .iter()
            .map(|s| {
                let mut row = vec![
                    s.rank.to_string(),
                    s.tie_group.to_string(),
                    join(&s.eta.sensors),
                    s.eta.variables.join(" "),
                    csv_number(s.eta.eta),
                    csv_number(s.eta.eta_q1),
                    csv_number(s.eta.eta_q3),
                    csv_number(s.eta_ci.map(|c| c[0])),
                    csv_number(s.eta_ci.map(|c| c[1])),
                    csv_number(s.ratio_to_best),
                    csv_number(s.ratio_to_best_ci.map(|c| c[0])),
                    csv_number(s.ratio_to_best_ci.map(|c| c[1])),
                    s.indistinguishable_from_best
                        .map_or_else(String::new, |b| b.to_string()),
                    s.eta.runs.to_string(),
                    s.eta.diverged.to_string(),
                    csv_number(s.eta.health.value()),
                    csv_number(s.path_length),
                    csv_number(s.p_center),
                    csv_number(s.dynamical_mismatch),
                    csv_number(Some(s.closeness)),
                    csv_number(Some(s.degree)),
                    csv_number(s.delta_o),
                    csv_number(s.gramian_lambda_min),
                ];
                if bounded {
                    row.extend([csv_number(s.bound), csv_number(s.efficiency)]);
                }
                if self.graph.directed {
                    row.extend([csv_number(s.out_closeness), csv_number(s.out_degree)]);
                }
                if self.graph.structure.is_some() {
                    row.push(join(&s.missed_sinks));
                }
                if labelled {
                    row.push(s.eta.sensor_labels.as_deref().map_or_else(String::new, |l| l.join(";")));
                }
                row
            })
            .collect()
    }

    fn bounded(&self) -> bool {
        self.sets.iter().any(|s| s.bound.is_some())
    }

    fn labelled(&self) -> bool {
        self.sets.iter().any(|s| s.eta.sensor_labels.is_some())
    }
}

/// A ranking: the document, and the search's own result it was made from.
#[derive(Debug)]
pub struct RankOutcome {
    pub document: RankDocument,
    pub ranking: Ranking,
    pub layout: StateLayout,
    pub model: ModelSetup,
}

fn set_record(ranked: &RankedSet, layout: &StateLayout, graph: &Graph) -> SetRecord {
    let s = &ranked.scored;
    let h = &s.heuristics;
    let o = s.observability.as_ref();
    let vs_best = s.uncertainty.and_then(|u| u.vs_best);
    SetRecord {
        rank: ranked.rank,
        tie_group: ranked.tie_group,
        eta: EtaRecord::of(&s.set, &s.eta, layout, graph),
        eta_ci: s.uncertainty.map(|u| [u.eta_ci.0, u.eta_ci.1]),
        ratio_to_best: vs_best.map(|v| v.ratio),
        ratio_to_best_ci: vs_best.map(|v| [v.ratio_ci.0, v.ratio_ci.1]),
        paired_runs: vs_best.map(|v| v.runs),
        indistinguishable_from_best: vs_best.map(|v| v.indistinguishable_from_best()),
        path_length: h.path_length,
        p_center: h.p_center,
        dynamical_mismatch: h.dynamical_mismatch,
        closeness: h.closeness,
        degree: h.degree,
        bound: s.bound.as_ref().map(|b| b.eta),
        efficiency: s.bound.as_ref().zip(s.eta.eta).map(|(b, eta)| b.eta / eta),
        out_closeness: h.out_closeness,
        out_degree: h.out_degree,
        missed_sinks: crate::greedy::one_based(&h.missed_sinks),
        delta_o: o.map(|o| o.delta_o),
        delta_o_resolvable: o.map(|o| o.delta_o_resolvable),
        gramian_lambda_min: o.map(|o| o.gramian_lambda_min),
        gramian_log_det: o.map(|o| o.gramian_log_det),
        structurally_observable: o.map(|o| o.structurally_observable),
    }
}

/// Ranks every set of size `request.k`.
pub fn rank(request: &RankRequest, session: &Session<'_>) -> Result<RankOutcome> {
    execute(request, session, false)
}

/// The ranking whose every block is in the journal being resumed (written by a
/// merge of shards): computing any run is an error.
pub fn rank_recalled(request: &RankRequest, session: &Session<'_>) -> Result<RankOutcome> {
    execute(request, session, true)
}

fn execute(request: &RankRequest, session: &Session<'_>, recall_only: bool) -> Result<RankOutcome> {
    let started = Instant::now();
    check_bootstrap(request.bootstrap)?;
    let model = ModelSetup::new(&request.model)?;
    let mut filter = FilterSetup::new(&request.filter, &model)?;
    let k_spec = request.k.as_deref().ok_or(Error::Missing {
        setting: "k",
        example: "2",
        instead: None,
    })?;
    let n = model.graph.node_count();
    let sizes = SizeRange::parse(k_spec, n).map_err(|e| match e {
        netobs_search::SearchError::Size { spec, reason } => input(format!("{} `{spec}`: {reason}", setting("k"))),
        other => other.into(),
    })?;
    let count = sizes.count(n);
    if count > MAX_SETS {
        // The count saturates at u128::MAX (about 3.4·10^38).
        let shown = if count == u128::MAX {
            "more than 10^38".to_string()
        } else {
            count.to_string()
        };
        return Err(input(format!(
            "{} {k_spec}: {shown} sensor sets on {n} nodes is too many to enumerate (limit {MAX_SETS})",
            setting("k")
        )));
    }
    session.warn_all(&model.graph_warnings());
    let layout = model.model.layout();
    let all: Vec<SensorSet> = all_sets(n, sizes)
        .map(|nodes| SensorSet::new(&nodes, filter.measure, &layout))
        .collect::<Result<_, _>>()?;
    let objective = objective(&request.score)?;
    let with_observability = request.observability || objective.needs_observability();
    let transient = model.transient(request.window.transient)?;
    let racing = racing(&request.racing, 10)?;
    let shard = request
        .shard
        .as_deref()
        .map(|s| parse_shard(s, all.len()))
        .transpose()?;
    let racing = racing.filter(|_| objective.needs_eta());
    if shard.is_some() && racing.is_some() {
        return Err(input(format!(
            "{} needs {}: racing compares every candidate with every other, so a slice alone cannot reproduce it",
            setting("shard"),
            setting("fixed_runs")
        )));
    }
    let sets: Vec<SensorSet> = match shard {
        Some(shard) => all[shard_range(shard)].to_vec(),
        None => all,
    };
    let experiment = experiment(&model, &mut filter, session.warn)?;
    let config = RankConfig {
        model: model.record.clone(),
        filter: filter.record.clone(),
        k: k_spec.to_string(),
        bootstrap: request.bootstrap,
        score: objective.measure().into(),
        transient: with_observability.then_some(transient),
        stride: with_observability.then_some(request.window.stride),
        racing: racing.map(RacingRecord::from),
    };
    let header = Header::new(
        "rank",
        serde_json::to_value(&config)?,
        serde_json::to_value(RankRequest {
            shard: None,
            ..request.clone()
        })?,
        shard,
    );
    let journal = match (session.journal, recall_only) {
        // A merge: every block comes from the shards' journals.
        (Some(dir), true) => Some(JournalFile::open(dir, &header, true, &layout)?.recall_only()),
        _ => session.open_journal(&header, &layout)?,
    };
    let monte_carlo = MonteCarlo::new(session.threads)?;
    let heuristics = model.heuristics();
    let scorer = with_observability
        .then(|| observability_scorer(&experiment, &model, transient, request.window.stride))
        .transpose()?;
    let measured = sets.iter().map(|s| s.measured_states(&layout).len()).max().unwrap_or(0);
    let bound = bound_scorer(
        &experiment,
        filter.normalization,
        sets.len(),
        measured,
        objective == Objective::Bound,
        request.bound,
    )?;
    let runs = if objective.needs_eta() { filter.runs } else { 0 };
    session.progress.set_total((sets.len() as u64).saturating_mul(runs));
    let settings = RankSettings {
        runs: filter.runs,
        normalization: filter.normalization,
        bootstrap: request.bootstrap,
        objective,
        racing,
    };
    let ranking = rank_sets(
        &experiment,
        &monte_carlo,
        &heuristics,
        scorer.as_ref(),
        bound.as_ref(),
        sets,
        settings,
        session.control(session.progress, &journal),
    )
    .map_err(|e| session.error(e))?;
    if let Some(journal) = &journal {
        journal.finish()?;
    }
    let degeneracy = degeneracy_warning(
        ranking.sets.iter().map(|s| &s.scored.eta),
        filter.config.particles(),
        layout.dim(),
        "sets",
    );
    let convergence = if request.converge && objective.needs_eta() {
        // The best `keep` sets (10 unless given) that had every run.
        let keep = request.racing.keep.unwrap_or(10);
        let top: Vec<SensorSet> = ranking
            .sets
            .iter()
            .filter(|s| s.scored.eta.runs as u64 == filter.runs && s.scored.eta.eta.is_some())
            .take(keep)
            .map(|s| s.scored.set.clone())
            .collect();
        let ranges = Ranges::of(experiment.truth(), &layout, filter.normalization)?;
        // Their N_p runs are in the ranking's journal; without one they run again.
        Some(convergence::check(
            &model,
            &request.filter,
            &filter,
            &ranges,
            &top,
            convergence::Base::Journal(journal.as_ref()),
            request.bootstrap,
            session,
        )?)
    } else {
        None
    };
    let missed: Vec<&[usize]> = ranking
        .sets
        .iter()
        .map(|s| s.scored.heuristics.missed_sinks.as_slice())
        .collect();
    let unobservable =
        unobservable_warning(&missed, &model.graph, "sets").map(|w| format!("{w} (marked in the table)"));
    for warning in [divergence_warning(&ranking), degeneracy, unobservable]
        .into_iter()
        .flatten()
    {
        (session.warn)(&warning);
    }
    let document = RankDocument {
        config,
        shard,
        graph: GraphRecord::of(&model.graph),
        sets: ranking
            .sets
            .iter()
            .map(|s| set_record(s, &layout, &model.graph))
            .collect(),
        correlations: ranking
            .correlations
            .iter()
            .map(|(name, c)| (name.to_string(), c.as_ref().map(CorrelationRecord::from)))
            .collect(),
        convergence,
        schema: crate::report::SCHEMA,
        version: VERSION.into(),
        timing: Timing {
            wall_seconds: started.elapsed().as_secs_f64(),
            threads: monte_carlo.threads(),
        },
    };
    Ok(RankOutcome {
        document,
        ranking,
        layout,
        model,
    })
}

/// A warning when more than a tenth of some set's runs diverged (they are left
/// out of its medians; a set whose every run diverged has no η and ranks last).
fn divergence_warning(ranking: &Ranking) -> Option<String> {
    let many = |s: &&RankedSet| 10 * s.scored.eta.diverged > s.scored.eta.runs;
    let sets: Vec<&RankedSet> = ranking.sets.iter().filter(many).collect();
    let worst = sets.iter().max_by_key(|s| s.scored.eta.diverged)?;
    Some(format!(
        "{} of {} sets lost more than 10% of their runs to divergence (left out of their medians; up to {} of {} \
         runs); see the diverged column",
        sets.len(),
        ranking.sets.len(),
        worst.scored.eta.diverged,
        worst.scored.eta.runs
    ))
}

/// `shard` `I/N` over `candidates` sets: the I-th of N contiguous slices.
pub(crate) fn parse_shard(spec: &str, candidates: usize) -> Result<ShardRecord> {
    let bad = |why: &str| input(format!("{} {spec}: {why}", setting("shard")));
    let (i, n) = spec.split_once('/').ok_or_else(|| bad("expected I/N, e.g. 2/4"))?;
    let parse = |v: &str| {
        v.trim()
            .parse::<usize>()
            .map_err(|_| bad("I and N must be whole numbers"))
    };
    let (index, count) = (parse(i)?, parse(n)?);
    if count == 0 || index == 0 || index > count {
        return Err(bad("need 1 ≤ I ≤ N"));
    }
    Ok(ShardRecord {
        index,
        count,
        candidates,
    })
}

/// The shard's candidates: ⌊(I−1)·M/N⌋ .. ⌊I·M/N⌋ of M.
pub(crate) fn shard_range(shard: ShardRecord) -> std::ops::Range<usize> {
    let ShardRecord {
        index,
        count,
        candidates,
    } = shard;
    (index - 1) * candidates / count..index * candidates / count
}
