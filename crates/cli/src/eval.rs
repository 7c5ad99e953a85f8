//! `sensor-search eval`: one sensor set, η_i per node with quartiles.

use std::fmt::Write as _;

use anyhow::Result;

use crate::args::EvalArgs;
use crate::output::{self, cell};
use crate::setup::{self, cli_error};

pub fn run(args: &EvalArgs) -> Result<()> {
    let bar = output::Bar(output::progress_bar(0, args.output.result.quiet, "filter runs"));
    let evaluation = netobs::evaluate(&args.request()?, &setup::session(&args.output, &bar)).map_err(cli_error)?;
    bar.0.finish_and_clear();
    let netobs::Evaluation {
        document,
        set,
        score,
        layout,
        model,
        ..
    } = &evaluation;
    let filter = &document.config.filter;
    let parameter = model.model.node_parameter();
    let measured = set.nodes();
    let parameter_name = parameter.map_or("parameter", |p| p.name);
    let bound = document.bound_nodes.as_deref();
    if let Some(dir) = args.output.dir() {
        netobs::report::write_eval(dir, document)?;
    }
    let csv = output::csv_bytes(&document.csv_columns(), document.csv_rows())?;
    setup::write_results(&args.output.result, netobs::to_json(document)?.as_bytes(), &csv)?;
    if !args.output.result.prints_table() {
        return Ok(());
    }
    let mut t = String::new();
    let _ = writeln!(
        t,
        "sensors {} on {} ({}) · measure {} · {} · {} runs · horizon {} s · seed {}\n",
        output::set_name(set, layout, &model.graph),
        model.graph.name(),
        model.model.name(),
        filter.measure,
        output::particles(filter.particles, &filter.precision, &filter.filter),
        filter.runs,
        model.record.horizon,
        model.record.seed
    );
    let bound_head = if bound.is_some() {
        format!("  {:>9}", "bound_i")
    } else {
        String::new()
    };
    let _ = writeln!(
        t,
        "{:>5}  {:>9}  {:>9}  {:>9}  {:>9}{bound_head}",
        "node", parameter_name, "eta_i", "q1", "q3"
    );
    for i in 0..layout.nodes() {
        let q = score.nodes.get(i);
        let mark = if measured.contains(&i) { "  sensor" } else { "" };
        let bound_cell = bound.map_or(String::new(), |b| format!("  {:>9}", cell(Some(b[i]), 5)));
        let _ = writeln!(
            t,
            "{:>5}  {:>9}  {:>9}  {:>9}  {:>9}{bound_cell}{}",
            model.graph.node_name(i),
            cell(parameter.map(|p| p.values[i]), 5),
            cell(q.map(|q| q.median), 5),
            cell(q.map(|q| q.q1), 5),
            cell(q.map(|q| q.q3), 5),
            mark
        );
    }
    let _ = writeln!(t);
    if score.runs > 0 {
        let _ = write!(
            t,
            "eta = {} (mean of node medians; IQR [{}, {}]) over {} runs, {} diverged · {} {} · ",
            cell(score.eta, 5),
            cell(score.eta_q1, 5),
            cell(score.eta_q3, 5),
            score.runs,
            score.diverged,
            output::health_head(&filter.filter),
            cell(score.ess_fraction.or(score.spread_ratio), 3),
        );
    }
    if let Some(b) = document.bound {
        let efficiency = document
            .efficiency
            .map_or(String::new(), |e| format!(", efficiency bound/eta {e:.3}"));
        let _ = write!(t, "bound {} (information bound{efficiency}) · ", cell(Some(b), 5));
    }
    let _ = writeln!(t, "wall time {:.1} s", document.timing.wall_seconds);
    if let Some(c) = &document.convergence {
        t.push_str(&output::convergence_table(c, &model.graph));
    }
    output::print(&t)
}
