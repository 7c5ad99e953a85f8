//! `sensor-search greedy`: greedy forward selection of k sensors, compared with the
//! sets the path-length and closeness heuristics choose.

use std::fmt::Write as _;

use anyhow::Result;
use clap::Args;
use netobs::{GreedyDocument, GreedyOutcome, GreedyRequest, SetEtaRecord};

use crate::args::{FilterArgs, ModelArgs, OutputArgs, RacingArgs, WindowArgs};
use crate::output::{self, cell};
use crate::setup::{self, cli_error};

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
    /// gramian-logdet (ln det(W + εI)), path-length, mismatch or bound; η of every
    /// chosen set is reported beside it, except by bound, which runs no filter.
    #[arg(long, value_name = "SCORE", default_value_t = GreedyRequest::default().score)]
    pub score: String,
    /// Score at each step only the M unused nodes that leave the fewest nodes
    /// without a path to a sensor, then lower the total path length most (a
    /// pre-screen for large graphs; it leans toward the path-length conjecture).
    /// Default: every unused node.
    #[arg(long, value_name = "M")]
    pub shortlist: Option<usize>,
    /// Score every candidate at every step. By default η steps from the third on
    /// are lazy (CELF): candidates go in order of the gain they showed at their
    /// last step, and those whose gain, if it only shrinks as the set grows,
    /// cannot beat the best found are skipped.
    #[arg(long)]
    pub no_lazy: bool,
    /// Run every step's set again with 4 × the particles on the same runs and say
    /// whether η has converged (docs/FILTERS.md).
    #[arg(long)]
    pub converge: bool,
    #[command(flatten)]
    pub window: WindowArgs,
    #[command(flatten)]
    pub racing: RacingArgs,
    #[command(flatten)]
    pub output: OutputArgs,
}

impl GreedyArgs {
    pub fn request(&self) -> Result<GreedyRequest> {
        Ok(GreedyRequest {
            model: self.model.settings()?,
            filter: self.filter.settings(),
            k: self.k,
            score: self.score.clone(),
            shortlist: self.shortlist,
            lazy: !self.no_lazy,
            converge: self.converge,
            window: self.window.settings(),
            racing: self.racing.settings(),
        })
    }
}

pub fn run(args: &GreedyArgs) -> Result<()> {
    let bar = output::Bar(output::progress_bar(0, args.output.result.quiet, "filter runs"));
    let outcome = netobs::greedy(&args.request()?, &setup::session(&args.output, &bar)).map_err(cli_error)?;
    bar.0.finish_and_clear();
    let GreedyOutcome { document, model, .. } = &outcome;
    if let Some(dir) = args.output.dir() {
        netobs::report::write_greedy(dir, document)?;
    }
    let json = netobs::to_json(document)?;
    let csv = output::csv_bytes(&document.csv_columns(), document.csv_rows())?;
    setup::write_results(&args.output.result, json.as_bytes(), &csv)?;
    if args.output.result.prints_table() {
        let mut t = table(document, &model.graph);
        if let Some(c) = &document.convergence {
            t.push_str(&output::convergence_table(c, &model.graph));
        }
        output::print(&t)?;
    }
    Ok(())
}

fn iqr(q1: Option<f64>, q3: Option<f64>) -> String {
    match (q1, q3) {
        (Some(a), Some(b)) => format!("[{a:.5}, {b:.5}]"),
        _ => "-".into(),
    }
}

fn table(doc: &GreedyDocument, graph: &netobs::engine::Graph) -> String {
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
        output::particles(c.filter.particles, &c.filter.precision, &c.filter.filter),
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
    let names: Vec<String> = doc
        .steps
        .iter()
        .map(|s| output::node_names(&s.sensors, graph))
        .collect();
    let last = doc.steps.last().expect("k ≥ 1");
    // The table of size-k sets: method, sensors, η, its quartiles, path length.
    // A search by the bound has no η: its sets are compared by their bound.
    let by_bound = c.score == "bound";
    let heuristic = |method, r: &SetEtaRecord| {
        (
            method,
            output::node_names(&r.sensors, graph),
            if by_bound { r.bound } else { r.eta },
            r.eta_q1,
            r.eta_q3,
            r.path_length,
        )
    };
    let comparison = [
        (
            "greedy",
            names.last().expect("k ≥ 1").clone(),
            if by_bound { last.value } else { last.eta },
            last.eta_q1,
            last.eta_q3,
            last.path_length,
        ),
        heuristic("path length", &doc.comparison.path_length),
        heuristic("closeness", &doc.comparison.closeness),
    ];
    let w = output::column_width(names.iter().chain(comparison.iter().map(|row| &row.1)), 24);
    let _ = writeln!(
        t,
        "\n{:>4}  {:>5}  {:<w$} {:>9}  {:<21}{value_head}  {:>5}  {:>10}  {:>10}  {:>7}  {:>10}",
        "step",
        "added",
        "sensors",
        "eta",
        "IQR",
        "runs",
        "runs spent",
        "candidates",
        "skipped",
        output::health_head(&c.filter.filter)
    );
    for (s, name) in doc.steps.iter().zip(&names) {
        let value = if eta_objective {
            String::new()
        } else {
            let value = match c.score.as_str() {
                "path_length" => cell(s.value, 0),
                "dynamical_mismatch" => cell(s.value, 4),
                _ => s.value.map_or_else(|| "-".into(), |v| format!("{v:.3e}")),
            };
            format!("  {value:>12}")
        };
        let mut notes = Vec::new();
        if s.diverged > 0 {
            notes.push(format!("{} of {} runs diverged", s.diverged, s.runs));
        }
        if !s.missed_sinks.is_empty() {
            notes.push(output::unobservable_note(&s.missed_sinks));
        }
        let diverged = if notes.is_empty() {
            String::new()
        } else {
            format!("  ({})", notes.join("; "))
        };
        let _ = writeln!(
            t,
            "{:>4}  {:>5}  {:<w$} {:>9}  {:<21}{value}  {:>5}  {:>10}  {:>10}  {:>7}  {:>10}{diverged}",
            s.step,
            s.added,
            name,
            cell(s.eta, 5),
            iqr(s.eta_q1, s.eta_q3),
            s.runs,
            s.runs_spent,
            s.candidates,
            s.skipped,
            cell(s.health.value(), 3)
        );
    }
    let _ = writeln!(
        t,
        "\nsets of size {} (same experiment, common random numbers)\n{:<12}  {:<w$} {:>9}  {:<21}  {:>11}",
        c.k,
        "method",
        "sensors",
        if by_bound { "bound" } else { "eta" },
        "IQR",
        "path_length"
    );
    for (name, sensors, eta, q1, q3, path) in comparison {
        let _ = writeln!(
            t,
            "{:<12}  {:<w$} {:>9}  {:<21}  {:>11}",
            name,
            sensors,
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
        "\n{spent} filter runs in the search{racing} · {}",
        output::wall_time(&doc.timing)
    );
    t
}
