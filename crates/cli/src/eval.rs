//! `sensor-search eval`: one sensor set, η_i per node with quartiles.

use std::fmt::Write as _;
use std::time::Instant;

use anyhow::Result;
use netobs_dynamics::SensorSet;
use netobs_filter::{EtaScore, MonteCarlo, Ranges};
use netobs_search::evaluate;
use serde::Serialize;

use crate::args::EvalArgs;
use crate::checkpoint::{self, Header};
use crate::output::{self, cell, csv_number};
use crate::plots;
use crate::rank::{EtaRecord, GraphRecord, Timing};
use crate::setup::{self, FilterRecord, ModelRecord};

#[derive(Debug, Serialize)]
struct EvalConfig<'a> {
    #[serde(flatten)]
    model: &'a ModelRecord,
    #[serde(flatten)]
    filter: &'a FilterRecord,
}

#[derive(Debug, Serialize)]
struct EvalDocument<'a> {
    #[serde(flatten)]
    eta: EtaRecord,
    config: EvalConfig<'a>,
    graph: GraphRecord,
    version: &'static str,
    timing: Timing,
}

/// Runs per journal block: what an interrupt can cost at most, per worker.
const BLOCK_RUNS: u64 = 10;

pub fn run(args: &EvalArgs) -> Result<()> {
    let started = Instant::now();
    let model = setup::model_setup(&args.model)?;
    let mut filter = setup::filter_setup(&args.filter, &model)?;
    let layout = model.model.layout();
    let set = SensorSet::parse(
        &setup::sensor_spec(args.sensors.as_deref(), &model)?,
        filter.measure,
        &layout,
    )?;
    setup::report_graph(&model.graph);
    let experiment = setup::experiment(&model, &mut filter)?;
    let ranges = Ranges::of(experiment.truth(), &layout, filter.normalization)?;
    let monte_carlo = MonteCarlo::new(args.output.threads)?;
    let config = EvalConfig {
        model: &model.record,
        filter: &filter.record,
    };
    let header = Header::new(
        "eval",
        serde_json::json!({ "config": &config, "sensors": set.label(&layout) }),
        serde_json::Value::Null,
        None,
    );
    let checkpoint = checkpoint::for_output(&args.output, &header, &layout)?;
    let bar = output::Bar(output::progress_bar(filter.runs, args.output.quiet, "filter runs"));
    let control = checkpoint::control(&bar, &checkpoint);
    // Blocks of BLOCK_RUNS runs, so an interrupt keeps what finished.
    let mut outcomes = Vec::with_capacity(filter.runs as usize);
    for start in (0..filter.runs).step_by(BLOCK_RUNS as usize) {
        let block = start..(start + BLOCK_RUNS).min(filter.runs);
        let done = evaluate(&experiment, &monte_carlo, std::slice::from_ref(&set), block, control)
            .map_err(|e| checkpoint::interrupted(e, &args.output))?;
        outcomes.extend(done.into_iter().flatten());
    }
    bar.0.finish_and_clear();
    let score = EtaScore::from_runs(&outcomes, &layout, &ranges);
    if score.diverged > 0 {
        output::warn(&format!(
            "{} of {} runs diverged and are left out of the medians",
            score.diverged, score.runs
        ));
    }

    let document = EvalDocument {
        eta: EtaRecord::of(&set, &score, &layout),
        config,
        graph: GraphRecord::of(&model.graph),
        version: env!("CARGO_PKG_VERSION"),
        timing: Timing {
            wall_seconds: started.elapsed().as_secs_f64(),
            threads: monte_carlo.threads(),
        },
    };
    let parameter = model.model.node_parameter();
    let measured = set.nodes();
    let rows = (0..layout.nodes()).map(|i| {
        let q = score.nodes.get(i);
        vec![
            (i + 1).to_string(),
            csv_number(parameter.map(|p| p.values[i])),
            csv_number(q.map(|q| q.median)),
            csv_number(q.map(|q| q.q1)),
            csv_number(q.map(|q| q.q3)),
            measured.contains(&i).to_string(),
        ]
    });
    let parameter_name = parameter.map_or("parameter", |p| p.name);
    let csv = output::csv_bytes(&["node", parameter_name, "eta", "q1", "q3", "measured"], rows)?;
    setup::write_results(&args.output, "result", &output::json_bytes(&document)?, &csv)?;
    if let Some(dir) = args.output.dir() {
        let boxes: Vec<plots::NodeBox> = score
            .nodes
            .iter()
            .enumerate()
            .map(|(i, q)| plots::NodeBox {
                node: i + 1,
                min: q.min,
                q1: q.q1,
                median: q.median,
                q3: q.q3,
                max: q.max,
                sensor: measured.contains(&i),
            })
            .collect();
        let title = format!(
            "{} ({}), sensors {{{}}}: η_i over {} runs",
            model.graph.name(),
            model.model.name(),
            set.label(&layout),
            score.runs - score.diverged
        );
        let svg = plots::node_boxplot(&title, &boxes, parameter.map(|p| (p.name, p.values)))?;
        output::write_to(&dir.join("boxplot.svg"), svg.as_bytes())?;
    }
    if let Some(checkpoint) = &checkpoint {
        checkpoint.finish()?;
    }
    if setup::stdout_taken(&args.output) {
        return Ok(());
    }
    let mut t = String::new();
    let _ = writeln!(
        t,
        "sensors {} on {} ({}) · measure {} · {} · {} runs · horizon {} s · seed {}\n",
        set.label(&layout),
        model.graph.name(),
        model.model.name(),
        filter.record.measure,
        output::particles(filter.record.particles, filter.record.precision),
        filter.runs,
        model.record.horizon,
        model.record.seed
    );
    let _ = writeln!(
        t,
        "{:>5}  {:>9}  {:>9}  {:>9}  {:>9}",
        "node", parameter_name, "eta_i", "q1", "q3"
    );
    for i in 0..layout.nodes() {
        let q = score.nodes.get(i);
        let mark = if measured.contains(&i) { "  sensor" } else { "" };
        let _ = writeln!(
            t,
            "{:>5}  {:>9}  {:>9}  {:>9}  {:>9}{}",
            i + 1,
            cell(parameter.map(|p| p.values[i]), 5),
            cell(q.map(|q| q.median), 5),
            cell(q.map(|q| q.q1), 5),
            cell(q.map(|q| q.q3), 5),
            mark
        );
    }
    let _ = writeln!(
        t,
        "\neta = {} (mean of node medians; IQR [{}, {}]) over {} runs, {} diverged · wall time {:.1} s",
        cell(score.eta, 5),
        cell(score.eta_q1, 5),
        cell(score.eta_q3, 5),
        score.runs,
        score.diverged,
        document.timing.wall_seconds
    );
    output::print(&t)
}
