//! `sensor-search greedy`: greedy forward selection of k sensors, compared with the
//! sets the path-length and closeness heuristics choose.

use std::fmt::Write as _;
use std::time::Instant;

use anyhow::{Context, Result};
use clap::Args;
use netobs_dynamics::{SensorSet, StateLayout};
use netobs_filter::{EtaScore, MonteCarlo, Ranges};
use netobs_search::{
    Greedy, GreedySettings, HeuristicChoice, Heuristics, Objective, PartProgress, evaluate, greedy, heuristic_set,
};
use serde::Serialize;

use crate::args::{FilterArgs, ModelArgs, OutputArgs, RacingArgs, WindowArgs};
use crate::checkpoint::{self, Header};
use crate::output::{self, cell, csv_number};
use crate::plots;
use crate::rank::{GraphRecord, Timing, sensors_and_variables};
use crate::setup::{self, FilterRecord, ModelRecord, RacingRecord, input_error};

#[derive(Debug, Clone, Args)]
pub struct GreedyArgs {
    #[command(flatten)]
    pub model: ModelArgs,
    #[command(flatten)]
    pub filter: FilterArgs,
    /// Number of sensors to choose, 1..N.
    #[arg(long, value_name = "K")]
    pub k: usize,
    /// Each step adds the node that best improves: eta, deltao, gramian (λ_min),
    /// path-length or mismatch; η of every chosen set is always reported.
    #[arg(long, value_name = "SCORE", default_value = "eta")]
    pub score: String,
    /// Score at each step only the M unused nodes that lower the total path length
    /// most (a pre-screen for large graphs; it leans toward the path-length
    /// conjecture). Default: every unused node.
    #[arg(long, value_name = "M")]
    pub shortlist: Option<usize>,
    #[command(flatten)]
    pub window: WindowArgs,
    #[command(flatten)]
    pub racing: RacingArgs,
    #[command(flatten)]
    pub output: OutputArgs,
}

#[derive(Debug, Serialize)]
struct GreedyConfig<'a> {
    #[serde(flatten)]
    model: &'a ModelRecord,
    #[serde(flatten)]
    filter: &'a FilterRecord,
    k: usize,
    score: &'static str,
    shortlist: Option<usize>,
    #[serde(skip_serializing_if = "Option::is_none")]
    transient: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    stride: Option<usize>,
    racing: Option<RacingRecord>,
}

#[derive(Debug, Serialize)]
struct StepRecord {
    step: usize,
    /// 1-based.
    added: usize,
    sensors: Vec<usize>,
    variables: Vec<String>,
    eta: Option<f64>,
    eta_q1: Option<f64>,
    eta_q3: Option<f64>,
    /// The objective's value of the set (η for --score eta).
    value: Option<f64>,
    /// Runs behind the set's η.
    runs: usize,
    diverged: usize,
    /// Filter runs spent on the step over all candidates.
    runs_spent: u64,
    candidates: usize,
    path_length: Option<f64>,
}

#[derive(Debug, Serialize)]
struct SetEtaRecord {
    sensors: Vec<usize>,
    eta: Option<f64>,
    eta_q1: Option<f64>,
    eta_q3: Option<f64>,
    runs: usize,
    diverged: usize,
    path_length: Option<f64>,
}

#[derive(Debug, Serialize)]
struct Comparison {
    path_length: SetEtaRecord,
    closeness: SetEtaRecord,
}

#[derive(Debug, Serialize)]
struct GreedyDocument<'a> {
    config: GreedyConfig<'a>,
    graph: GraphRecord,
    steps: Vec<StepRecord>,
    comparison: Comparison,
    version: &'static str,
    timing: Timing,
}

fn set_eta_record(set: &SensorSet, eta: &EtaScore, layout: &StateLayout, heuristics: &Heuristics) -> SetEtaRecord {
    SetEtaRecord {
        sensors: sensors_and_variables(set, layout).0,
        eta: eta.eta,
        eta_q1: eta.eta_q1,
        eta_q3: eta.eta_q3,
        runs: eta.runs,
        diverged: eta.diverged,
        path_length: heuristics.score(&set.nodes()).path_length,
    }
}

pub fn run(args: &GreedyArgs) -> Result<()> {
    let started = Instant::now();
    let model = setup::model_setup(&args.model)?;
    let mut filter = setup::filter_setup(&args.filter, &model)?;
    let n = model.graph.node_count();
    if args.k == 0 || args.k > n {
        return Err(input_error(format!(
            "--k {}: greedy search chooses 1..{n} sensors on this {n}-node graph",
            args.k
        )));
    }
    let objective = setup::objective(&args.score)?;
    let racing = setup::racing(&args.racing, 3)?;
    if args.shortlist == Some(0) {
        return Err(input_error("--shortlist 0: each step needs at least one candidate"));
    }
    setup::report_graph(&model.graph);
    let layout = model.model.layout();
    let with_observability = objective.needs_observability();
    let transient = setup::transient(args.window.transient, &model)?;
    let experiment = setup::experiment(&model, &mut filter)?;
    let monte_carlo = MonteCarlo::new(args.output.threads)?;
    let heuristics = Heuristics::new(&model.graph, model.model.node_parameter().map(|p| p.values));
    let scorer = with_observability
        .then(|| setup::observability_scorer(&experiment, &model, transient, args.window.stride))
        .transpose()?;
    let runs = filter.runs;
    // The heuristics' own sets, evaluated after the search on the same experiment
    // (common random numbers).
    let chosen = |which| SensorSet::new(&heuristic_set(&heuristics, n, args.k, which), filter.measure, &layout);
    let compare = [
        chosen(HeuristicChoice::PathLength)?,
        chosen(HeuristicChoice::Closeness)?,
    ];
    let compare_items = compare.len() as u64 * runs;
    let settings = GreedySettings {
        k: args.k,
        runs,
        normalization: filter.normalization,
        objective,
        racing: if objective == Objective::Eta { racing } else { None },
        measure: filter.measure,
        shortlist: args.shortlist,
    };
    let bar = output::Bar(output::progress_bar(
        settings.items(n) + compare_items,
        args.output.quiet,
        "filter runs",
    ));
    let config = GreedyConfig {
        model: &model.record,
        filter: &filter.record,
        k: args.k,
        score: objective.measure(),
        shortlist: args.shortlist,
        transient: with_observability.then_some(transient),
        stride: with_observability.then_some(args.window.stride),
        racing: settings.racing.map(RacingRecord::from),
    };
    let header = Header::new("greedy", serde_json::to_value(&config)?, serde_json::Value::Null, None);
    let checkpoint = checkpoint::for_output(&args.output, &header, &layout)?;
    // The heuristics' sets follow the search, so the bar's total only shrinks.
    let search_bar = PartProgress {
        inner: &bar,
        before: 0,
        after: compare_items,
    };
    let result = greedy(
        &experiment,
        &monte_carlo,
        &heuristics,
        scorer.as_ref(),
        settings,
        checkpoint::control(&search_bar, &checkpoint),
    )
    .map_err(|e| checkpoint::interrupted(e, &args.output))?;

    let ranges = Ranges::of(experiment.truth(), &layout, filter.normalization).context("cannot normalise η")?;
    let outcomes = evaluate(
        &experiment,
        &monte_carlo,
        &compare,
        0..runs,
        checkpoint::control(&bar, &checkpoint),
    )
    .map_err(|e| checkpoint::interrupted(e, &args.output))?;
    let etas: Vec<EtaScore> = outcomes
        .iter()
        .map(|o| EtaScore::from_runs(o, &layout, &ranges))
        .collect();
    bar.0.finish_and_clear();

    let document = GreedyDocument {
        config,
        graph: GraphRecord::of(&model.graph),
        steps: step_records(&result, &layout, &heuristics),
        comparison: Comparison {
            path_length: set_eta_record(&compare[0], &etas[0], &layout, &heuristics),
            closeness: set_eta_record(&compare[1], &etas[1], &layout, &heuristics),
        },
        version: env!("CARGO_PKG_VERSION"),
        timing: Timing {
            wall_seconds: started.elapsed().as_secs_f64(),
            threads: monte_carlo.threads(),
        },
    };
    let json = output::json_bytes(&document)?;
    let csv = greedy_csv(&document)?;
    setup::write_results(&args.output, "greedy", &json, &csv)?;
    if let Some(dir) = args.output.dir() {
        let points: Vec<plots::CountPoint> = result
            .steps
            .iter()
            .filter_map(|s| Some((s.set.len(), s.eta.eta?, s.eta.eta_q1?, s.eta.eta_q3?)))
            .collect();
        let series = vec![(format!("greedy by {}", objective.measure()), points)];
        let title = format!(
            "{} ({}): η against the number of sensors",
            model.graph.name(),
            model.model.name()
        );
        output::write_to(
            &dir.join("eta_vs_count.svg"),
            plots::eta_vs_count(&title, &series)?.as_bytes(),
        )?;
        crate::report::write_greedy(dir, &serde_json::to_value(&document)?)?;
    }
    if let Some(checkpoint) = &checkpoint {
        checkpoint.finish()?;
    }
    if !setup::stdout_taken(&args.output) {
        output::print(&table(&document))?;
    }
    Ok(())
}

fn step_records(result: &Greedy, layout: &StateLayout, heuristics: &Heuristics) -> Vec<StepRecord> {
    result
        .steps
        .iter()
        .enumerate()
        .map(|(i, s)| {
            let (sensors, variables) = sensors_and_variables(&s.set, layout);
            StepRecord {
                step: i + 1,
                added: s.added + 1,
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
                path_length: heuristics.score(&s.set.nodes()).path_length,
            }
        })
        .collect()
}

fn join(v: &[usize]) -> String {
    v.iter().map(usize::to_string).collect::<Vec<_>>().join(" ")
}

fn greedy_csv(doc: &GreedyDocument<'_>) -> Result<Vec<u8>> {
    let steps = doc.steps.iter().map(|s| {
        vec![
            "greedy".to_string(),
            s.step.to_string(),
            s.added.to_string(),
            join(&s.sensors),
            csv_number(s.eta),
            csv_number(s.eta_q1),
            csv_number(s.eta_q3),
            csv_number(s.value),
            s.runs.to_string(),
            s.runs_spent.to_string(),
            s.candidates.to_string(),
            csv_number(s.path_length),
        ]
    });
    let heuristic = |name: &str, r: &SetEtaRecord| {
        vec![
            name.to_string(),
            String::new(),
            String::new(),
            join(&r.sensors),
            csv_number(r.eta),
            csv_number(r.eta_q1),
            csv_number(r.eta_q3),
            String::new(),
            r.runs.to_string(),
            r.runs.to_string(),
            "1".to_string(),
            csv_number(r.path_length),
        ]
    };
    let rows: Vec<Vec<String>> = steps
        .chain([
            heuristic("path_length", &doc.comparison.path_length),
            heuristic("closeness", &doc.comparison.closeness),
        ])
        .collect();
    output::csv_bytes(
        &[
            "method",
            "step",
            "added",
            "sensors",
            "eta",
            "eta_q1",
            "eta_q3",
            "value",
            "runs",
            "runs_spent",
            "candidates",
            "path_length",
        ],
        rows,
    )
}

fn iqr(q1: Option<f64>, q3: Option<f64>) -> String {
    match (q1, q3) {
        (Some(a), Some(b)) => format!("[{a:.5}, {b:.5}]"),
        _ => "-".into(),
    }
}

fn label(sensors: &[usize]) -> String {
    sensors.iter().map(usize::to_string).collect::<Vec<_>>().join(",")
}

fn table(doc: &GreedyDocument<'_>) -> String {
    let c = &doc.config;
    let mut t = String::new();
    let _ = writeln!(
        t,
        "greedy forward selection of k = {} on {} ({} nodes, {}) · score {} · measure {} · {} · {} runs · horizon {} s · dt {} · σw {} · σv {} · seed {}",
        c.k,
        doc.graph.spec,
        doc.graph.nodes,
        c.model.dynamics,
        c.score,
        c.filter.measure,
        output::particles(c.filter.particles, c.filter.precision),
        c.filter.runs,
        c.model.horizon,
        c.model.dt,
        c.filter.sigma_w,
        c.filter.sigma_v,
        c.model.seed
    );
    let eta_objective = c.score == "eta";
    let value_head = if eta_objective {
        String::new()
    } else {
        format!("  {:>12}", c.score)
    };
    let _ = writeln!(
        t,
        "\n{:>4}  {:>5}  {:<24} {:>9}  {:<21}{value_head}  {:>5}  {:>10}  {:>10}",
        "step", "added", "sensors", "eta", "IQR", "runs", "runs spent", "candidates"
    );
    for s in &doc.steps {
        let value = if eta_objective {
            String::new()
        } else {
            let value = match c.score {
                "path_length" => cell(s.value, 0),
                "dynamical_mismatch" => cell(s.value, 4),
                _ => s.value.map_or_else(|| "-".into(), |v| format!("{v:.3e}")),
            };
            format!("  {value:>12}")
        };
        let diverged = if s.diverged > 0 {
            format!("  ({} of {} runs diverged)", s.diverged, s.runs)
        } else {
            String::new()
        };
        let _ = writeln!(
            t,
            "{:>4}  {:>5}  {:<24} {:>9}  {:<21}{value}  {:>5}  {:>10}  {:>10}{diverged}",
            s.step,
            s.added,
            label(&s.sensors),
            cell(s.eta, 5),
            iqr(s.eta_q1, s.eta_q3),
            s.runs,
            s.runs_spent,
            s.candidates
        );
    }
    let _ = writeln!(
        t,
        "\nsets of size {} (same experiment, common random numbers)\n{:<12}  {:<24} {:>9}  {:<21}  {:>11}",
        c.k, "method", "sensors", "eta", "IQR", "path_length"
    );
    let last = doc.steps.last().expect("k ≥ 1");
    let rows = [
        (
            "greedy",
            &last.sensors,
            last.eta,
            last.eta_q1,
            last.eta_q3,
            last.path_length,
        ),
        (
            "path length",
            &doc.comparison.path_length.sensors,
            doc.comparison.path_length.eta,
            doc.comparison.path_length.eta_q1,
            doc.comparison.path_length.eta_q3,
            doc.comparison.path_length.path_length,
        ),
        (
            "closeness",
            &doc.comparison.closeness.sensors,
            doc.comparison.closeness.eta,
            doc.comparison.closeness.eta_q1,
            doc.comparison.closeness.eta_q3,
            doc.comparison.closeness.path_length,
        ),
    ];
    for (name, sensors, eta, q1, q3, path) in rows {
        let _ = writeln!(
            t,
            "{:<12}  {:<24} {:>9}  {:<21}  {:>11}",
            name,
            label(sensors),
            cell(eta, 5),
            iqr(q1, q3),
            cell(path, 0)
        );
    }
    let spent: u64 = doc.steps.iter().map(|s| s.runs_spent).sum();
    let racing = match &c.racing {
        Some(r) => format!(
            " · racing kept the best {} of each step at confidence {}",
            r.keep, r.confidence
        ),
        None => String::new(),
    };
    let _ = writeln!(
        t,
        "\n{spent} filter runs in the search{racing} · wall time {:.1} s on {} threads",
        doc.timing.wall_seconds, doc.timing.threads
    );
    t
}
