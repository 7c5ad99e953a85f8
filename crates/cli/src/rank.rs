//! `sensor-search [rank]`: every set of the requested size(s), ranked by η.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::time::Instant;

use anyhow::Result;
use netobs_dynamics::{SensorSet, StateLayout};
use netobs_filter::{EtaScore, MonteCarlo};
use netobs_search::{Heuristics, RankCorrelation, RankSettings, RankedSet, Ranking, SizeRange, all_sets, rank_sets};
use netobs_topology::Graph;
use serde::Serialize;

use crate::args::RankArgs;
use crate::checkpoint::{self, Checkpoint, Header, ShardRecord};
use crate::output::{self, cell, csv_number};
use crate::plots;
use crate::setup::{self, FilterRecord, ModelRecord, RacingRecord, input_error};

/// Measures that exist only with `--observability`; the table omits them otherwise.
const OBSERVABILITY_MEASURES: [&str; 3] = ["delta_o", "gramian_lambda_min", "gramian_log_det"];

/// Refuse enumerations beyond this many sets.
const MAX_SETS: u128 = 5_000_000;

#[derive(Debug, Serialize)]
struct RankConfig<'a> {
    #[serde(flatten)]
    model: &'a ModelRecord,
    #[serde(flatten)]
    filter: &'a FilterRecord,
    k: String,
    bootstrap: usize,
    score: &'static str,
    #[serde(skip_serializing_if = "Option::is_none")]
    transient: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    stride: Option<usize>,
    racing: Option<RacingRecord>,
}

#[derive(Debug, Serialize)]
pub struct GraphRecord {
    pub spec: String,
    pub nodes: usize,
    pub edges: usize,
    pub components: usize,
}

impl GraphRecord {
    pub fn of(graph: &Graph) -> Self {
        GraphRecord {
            spec: graph.name().to_string(),
            nodes: graph.node_count(),
            edges: graph.edge_count(),
            components: graph.components(),
        }
    }
}

#[derive(Debug, Serialize)]
pub struct Timing {
    pub wall_seconds: f64,
    pub threads: usize,
}

#[derive(Debug, Serialize)]
struct SetRecord {
    rank: usize,
    tie_group: usize,
    #[serde(flatten)]
    eta: EtaRecord,
    path_length: Option<f64>,
    p_center: Option<f64>,
    dynamical_mismatch: Option<f64>,
    closeness: f64,
    degree: f64,
    #[serde(skip_serializing_if = "Option::is_none")]
    delta_o: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    delta_o_resolvable: Option<bool>,
    #[serde(skip_serializing_if = "Option::is_none")]
    gramian_lambda_min: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    gramian_log_det: Option<Option<f64>>,
    #[serde(skip_serializing_if = "Option::is_none")]
    structurally_observable: Option<bool>,
}

#[derive(Debug, Serialize)]
struct CorrelationRecord {
    n: usize,
    spearman: f64,
    spearman_ci: [f64; 2],
    kendall: f64,
    kendall_ci: [f64; 2],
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

#[derive(Debug, Serialize)]
struct RankDocument<'a> {
    config: RankConfig<'a>,
    #[serde(skip_serializing_if = "Option::is_none")]
    shard: Option<ShardRecord>,
    graph: GraphRecord,
    sets: Vec<SetRecord>,
    correlations: BTreeMap<&'static str, Option<CorrelationRecord>>,
    version: &'static str,
    timing: Timing,
}

/// Sensor node ids (1-based) and the variables each measures.
pub fn sensors_and_variables(set: &SensorSet, layout: &StateLayout) -> (Vec<usize>, Vec<String>) {
    set.sensors()
        .iter()
        .map(|s| (s.node + 1, s.vars.letters(layout)))
        .unzip()
}

/// A sensor set's η with its quartiles, per node and per variable, as JSON.
#[derive(Debug, Serialize)]
pub struct EtaRecord {
    pub sensors: Vec<usize>,
    pub variables: Vec<String>,
    pub eta: Option<f64>,
    pub eta_q1: Option<f64>,
    pub eta_q3: Option<f64>,
    pub eta_nodes: Vec<f64>,
    pub eta_nodes_q1: Vec<f64>,
    pub eta_nodes_q3: Vec<f64>,
    pub eta_variables: BTreeMap<String, f64>,
    pub runs: usize,
    pub diverged: usize,
}

impl EtaRecord {
    pub fn of(set: &SensorSet, score: &EtaScore, layout: &StateLayout) -> Self {
        let (sensors, variables) = sensors_and_variables(set, layout);
        EtaRecord {
            sensors,
            variables,
            eta: score.eta,
            eta_q1: score.eta_q1,
            eta_q3: score.eta_q3,
            eta_nodes: score.nodes.iter().map(|q| q.median).collect(),
            eta_nodes_q1: score.nodes.iter().map(|q| q.q1).collect(),
            eta_nodes_q3: score.nodes.iter().map(|q| q.q3).collect(),
            eta_variables: score.variables.iter().cloned().collect(),
            runs: score.runs,
            diverged: score.diverged,
        }
    }
}

fn set_record(ranked: &RankedSet, layout: &StateLayout) -> SetRecord {
    let s = &ranked.scored;
    let h = &s.heuristics;
    let o = s.observability.as_ref();
    SetRecord {
        rank: ranked.rank,
        tie_group: ranked.tie_group,
        eta: EtaRecord::of(&s.set, &s.eta, layout),
        path_length: h.path_length,
        p_center: h.p_center,
        dynamical_mismatch: h.dynamical_mismatch,
        closeness: h.closeness,
        degree: h.degree,
        delta_o: o.map(|o| o.delta_o),
        delta_o_resolvable: o.map(|o| o.delta_o_resolvable),
        gramian_lambda_min: o.map(|o| o.gramian_lambda_min),
        gramian_log_det: o.map(|o| o.gramian_log_det),
        structurally_observable: o.map(|o| o.structurally_observable),
    }
}

pub fn run(args: &RankArgs) -> Result<()> {
    execute(args, false)
}

/// The ranking whose every block is in the `--resume` journal (written by
/// `merge`): computing any run is an error.
pub fn run_recalled(args: &RankArgs) -> Result<()> {
    execute(args, true)
}

fn execute(args: &RankArgs, recall_only: bool) -> Result<()> {
    let started = Instant::now();
    let model = setup::model_setup(&args.model)?;
    let mut filter = setup::filter_setup(&args.filter, &model)?;
    let k_spec = args
        .k
        .as_deref()
        .ok_or_else(|| input_error("--k is required: a set size K, a range A..B, or all"))?;
    let n = model.graph.node_count();
    let sizes = SizeRange::parse(k_spec, n)?;
    let count = sizes.count(n);
    if count > MAX_SETS {
        // The count saturates at u128::MAX (about 3.4·10^38).
        let shown = if count == u128::MAX {
            "more than 10^38".to_string()
        } else {
            count.to_string()
        };
        return Err(input_error(format!(
            "--k {k_spec}: {shown} sensor sets on {n} nodes is too many to enumerate (limit {MAX_SETS})"
        )));
    }
    setup::report_graph(&model.graph);
    let layout = model.model.layout();
    let all: Vec<SensorSet> = all_sets(n, sizes)
        .map(|nodes| SensorSet::new(&nodes, filter.measure, &layout))
        .collect::<Result<_, _>>()?;
    let objective = setup::objective(&args.score)?;
    let with_observability = args.observability || objective.needs_observability();
    let transient = setup::transient(args.window.transient, &model)?;
    let racing = setup::racing(&args.racing, 10)?;
    let shard = args.shard.as_deref().map(|s| parse_shard(s, all.len())).transpose()?;
    if shard.is_some() && racing.is_some() {
        return Err(input_error(
            "--shard needs --fixed-runs: racing compares every candidate with every other, so a slice alone \
             cannot reproduce it",
        ));
    }
    let sets: Vec<SensorSet> = match shard {
        Some(shard) => all[shard_range(shard)].to_vec(),
        None => all,
    };
    let experiment = setup::experiment(&model, &mut filter)?;
    let config = RankConfig {
        model: &model.record,
        filter: &filter.record,
        k: k_spec.to_string(),
        bootstrap: args.bootstrap,
        score: objective.measure(),
        transient: with_observability.then_some(transient),
        stride: with_observability.then_some(args.window.stride),
        racing: racing.map(RacingRecord::from),
    };
    let header = Header::new(
        "rank",
        serde_json::to_value(&config)?,
        serde_json::to_value(RankArgs {
            shard: None,
            output: checkpoint::without_output(),
            ..args.clone()
        })?,
        shard,
    );
    let checkpoint = match (args.output.dir(), recall_only) {
        // merge: every block comes from the shards' journals.
        (Some(dir), true) => Some(Checkpoint::open(dir, &header, true, &layout)?.recall_only()),
        _ => checkpoint::for_output(&args.output, &header, &layout)?,
    };
    let monte_carlo = MonteCarlo::new(args.output.threads)?;
    let heuristics = Heuristics::new(&model.graph, model.model.node_parameter().map(|p| p.values));
    let scorer = with_observability
        .then(|| setup::observability_scorer(&experiment, &model, transient, args.window.stride))
        .transpose()?;
    let bar = output::Bar(output::progress_bar(
        (sets.len() as u64).saturating_mul(filter.runs),
        args.output.quiet,
        "filter runs",
    ));
    let settings = RankSettings {
        runs: filter.runs,
        normalization: filter.normalization,
        bootstrap: args.bootstrap,
        objective,
        racing,
    };
    let control = checkpoint::control(&bar, &checkpoint);
    let ranking = rank_sets(
        &experiment,
        &monte_carlo,
        &heuristics,
        scorer.as_ref(),
        sets,
        settings,
        control,
    )
    .map_err(|e| checkpoint::interrupted(e, &args.output))?;
    bar.0.finish_and_clear();
    warn_divergence(&ranking);

    let document = RankDocument {
        config,
        shard,
        graph: GraphRecord::of(&model.graph),
        sets: ranking.sets.iter().map(|s| set_record(s, &layout)).collect(),
        correlations: ranking
            .correlations
            .iter()
            .map(|(name, c)| (*name, c.as_ref().map(CorrelationRecord::from)))
            .collect(),
        version: env!("CARGO_PKG_VERSION"),
        timing: Timing {
            wall_seconds: started.elapsed().as_secs_f64(),
            threads: monte_carlo.threads(),
        },
    };
    let json = output::json_bytes(&document)?;
    let csv = ranking_csv(&document.sets)?;
    setup::write_results(&args.output, "result", &json, &csv)?;
    if let Some(dir) = args.output.dir() {
        write_plots(
            dir,
            &ranking,
            &layout,
            &format!("{} ({})", model.graph.name(), model.model.name()),
            args.log_scale,
        )?;
        crate::report::write(dir, &serde_json::to_value(&document)?)?;
    }
    if let Some(checkpoint) = &checkpoint {
        checkpoint.finish()?;
    }
    if !setup::stdout_taken(&args.output) {
        output::print(&table(&ranking, &layout, &document))?;
    }
    Ok(())
}

/// A warning when more than a tenth of some set's runs diverged (they are left
/// out of its medians; a set whose every run diverged has no η and ranks last).
fn warn_divergence(ranking: &Ranking) {
    let many = |s: &&RankedSet| 10 * s.scored.eta.diverged > s.scored.eta.runs;
    let sets: Vec<&RankedSet> = ranking.sets.iter().filter(many).collect();
    if let Some(worst) = sets.iter().max_by_key(|s| s.scored.eta.diverged) {
        output::warn(&format!(
            "{} of {} sets lost more than 10% of their runs to divergence (left out of their medians; up to {} of {} \
             runs); see the diverged column",
            sets.len(),
            ranking.sets.len(),
            worst.scored.eta.diverged,
            worst.scored.eta.runs
        ));
    }
}

/// `--shard I/N` over `candidates` sets: the I-th of N contiguous slices.
fn parse_shard(spec: &str, candidates: usize) -> Result<ShardRecord> {
    let bad = |why: &str| input_error(format!("--shard {spec}: {why}"));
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
fn shard_range(shard: ShardRecord) -> std::ops::Range<usize> {
    let ShardRecord {
        index,
        count,
        candidates,
    } = shard;
    (index - 1) * candidates / count..index * candidates / count
}

/// ranked.svg (η with IQR bars, best first), eta_vs_<measure>.svg per correlated
/// measure, and eta_vs_count.svg (best set of each size) when sizes vary.
fn write_plots(
    dir: &std::path::Path,
    ranking: &Ranking,
    layout: &StateLayout,
    what: &str,
    log_scale: bool,
) -> Result<()> {
    let points: Vec<plots::RankedPoint> = ranking
        .sets
        .iter()
        .filter_map(|r| {
            let e = &r.scored.eta;
            Some(plots::RankedPoint {
                label: r.scored.set.label(layout),
                eta: e.eta?,
                q1: e.eta_q1?,
                q3: e.eta_q3?,
            })
        })
        .collect();
    let title = format!(
        "{what}: {} sensor sets ranked by {}",
        points.len(),
        ranking.objective.measure()
    );
    output::write_to(
        &dir.join("ranked.svg"),
        plots::ranked_sets(&title, &points, log_scale)?.as_bytes(),
    )?;
    for (name, corr) in &ranking.correlations {
        let Some(corr) = corr else { continue };
        let pairs: Vec<(f64, f64)> = ranking
            .sets
            .iter()
            .filter_map(|r| Some((r.scored.measure(name)?, r.scored.eta.eta?)))
            .collect();
        let svg = plots::scatter(name, &pairs, Some(corr.spearman), Some(corr.kendall))?;
        output::write_to(&dir.join(format!("eta_vs_{name}.svg")), svg.as_bytes())?;
    }
    let mut best_per_size: BTreeMap<usize, plots::CountPoint> = BTreeMap::new();
    for r in &ranking.sets {
        let e = &r.scored.eta;
        if let (Some(eta), Some(q1), Some(q3)) = (e.eta, e.eta_q1, e.eta_q3) {
            let k = r.scored.set.len();
            if best_per_size.get(&k).is_none_or(|best| eta < best.1) {
                best_per_size.insert(k, (k, eta, q1, q3));
            }
        }
    }
    if best_per_size.len() > 1 {
        let series = vec![(
            "best set of each size".to_string(),
            best_per_size.into_values().collect(),
        )];
        let svg = plots::eta_vs_count(&format!("{what}: η against the number of sensors"), &series)?;
        output::write_to(&dir.join("eta_vs_count.svg"), svg.as_bytes())?;
    }
    Ok(())
}

fn ranking_csv(sets: &[SetRecord]) -> Result<Vec<u8>> {
    let join = |v: &[usize]| v.iter().map(usize::to_string).collect::<Vec<_>>().join(" ");
    output::csv_bytes(
        &[
            "rank",
            "tie_group",
            "sensors",
            "variables",
            "eta",
            "eta_q1",
            "eta_q3",
            "runs",
            "diverged",
            "path_length",
            "p_center",
            "dynamical_mismatch",
            "closeness",
            "degree",
            "delta_o",
            "gramian_lambda_min",
        ],
        sets.iter().map(|s| {
            vec![
                s.rank.to_string(),
                s.tie_group.to_string(),
                join(&s.eta.sensors),
                s.eta.variables.join(" "),
                csv_number(s.eta.eta),
                csv_number(s.eta.eta_q1),
                csv_number(s.eta.eta_q3),
                s.eta.runs.to_string(),
                s.eta.diverged.to_string(),
                csv_number(s.path_length),
                csv_number(s.p_center),
                csv_number(s.dynamical_mismatch),
                csv_number(Some(s.closeness)),
                csv_number(Some(s.degree)),
                csv_number(s.delta_o),
                csv_number(s.gramian_lambda_min),
            ]
        }),
    )
}

fn table(ranking: &Ranking, layout: &StateLayout, doc: &RankDocument<'_>) -> String {
    let c = &doc.config;
    let mut t = String::new();
    let _ = writeln!(
        t,
        "{} sets (k = {}) on {} ({} nodes, {}) · measure {} · {} · {} runs · horizon {} s · dt {} · σw {} · σv {} · seed {}",
        ranking.sets.len(),
        c.k,
        doc.graph.spec,
        doc.graph.nodes,
        c.model.dynamics,
        c.filter.measure,
        output::particles(c.filter.particles, c.filter.precision),
        c.filter.runs,
        c.model.horizon,
        c.model.dt,
        c.filter.sigma_w,
        c.filter.sigma_v,
        c.model.seed
    );
    let observed = ranking.sets.iter().any(|s| s.scored.observability.is_some());
    let extra = if observed {
        format!("  {:>10}  {:>10}", "delta_o", "gramian")
    } else {
        String::new()
    };
    let _ = writeln!(
        t,
        "\nranked by {} (best first)\n{:>5}  {:>4}  {:<16} {:>9}  {:<21} {:>11}  {:>8}{extra}",
        c.score, "rank", "tie", "sensors", "eta", "IQR", "path_length", "mismatch"
    );
    for ranked in &ranking.sets {
        let s = &ranked.scored;
        let label = s.set.label(layout);
        let iqr = match (s.eta.eta_q1, s.eta.eta_q3) {
            (Some(a), Some(b)) => format!("[{a:.5}, {b:.5}]"),
            _ => "-".into(),
        };
        let mut notes = Vec::new();
        if s.eta.runs < c.filter.runs as usize {
            notes.push(format!("dropped after {} runs", s.eta.runs));
        }
        if s.eta.diverged > 0 {
            notes.push(format!("{} of {} runs diverged", s.eta.diverged, s.eta.runs));
        }
        let diverged = if notes.is_empty() {
            String::new()
        } else {
            format!("  ({})", notes.join("; "))
        };
        let extra = match &s.observability {
            Some(o) => {
                let delta = if o.delta_o_resolvable {
                    format!("{:.3e}", o.delta_o)
                } else {
                    "unresolved".into()
                };
                format!("  {delta:>10}  {:>10.3e}", o.gramian_lambda_min)
            }
            None => String::new(),
        };
        let _ = writeln!(
            t,
            "{:>5}  {:>4}  {:<16} {:>9}  {:<21} {:>11}  {:>8}{extra}{}",
            ranked.rank,
            ranked.tie_group,
            label,
            cell(s.eta.eta, 5),
            iqr,
            cell(s.heuristics.path_length, 0),
            cell(s.heuristics.dynamical_mismatch, 4),
            diverged
        );
    }
    let _ = writeln!(
        t,
        "\nrank correlation of eta with   Spearman rho [95% CI]      Kendall tau [95% CI]"
    );
    for (name, corr) in &ranking.correlations {
        match corr {
            Some(c) => {
                let _ = writeln!(
                    t,
                    "{:<28} {:>6.3} [{:>6.3}, {:>6.3}]     {:>6.3} [{:>6.3}, {:>6.3}]",
                    name, c.spearman, c.spearman_ci.0, c.spearman_ci.1, c.kendall, c.kendall_ci.0, c.kendall_ci.1
                );
            }
            None if !observed && OBSERVABILITY_MEASURES.contains(name) => {}
            None => {
                let _ = writeln!(t, "{name:<28} undefined (too few sets or a constant measure)");
            }
        }
    }
    let runs_done: usize = ranking.sets.iter().map(|s| s.scored.eta.runs).sum();
    let racing = match &c.racing {
        Some(r) => format!(
            " · racing kept the best {} at confidence {}: {} of {} runs",
            r.keep,
            r.confidence,
            runs_done,
            (ranking.sets.len() as u64).saturating_mul(c.filter.runs)
        ),
        None => String::new(),
    };
    let _ = writeln!(
        t,
        "\ntie = interquartile ranges overlap the group's best set{racing} · wall time {:.1} s on {} threads",
        doc.timing.wall_seconds, doc.timing.threads
    );
    t
}
