//! `sensor-search [rank]`: every set of the requested size(s), ranked by η.

use std::fmt::Write as _;

use anyhow::Result;
use netobs::engine::{Graph, Ranking, StateLayout};
use netobs::{RankDocument, RankOutcome, SetRecord};

use crate::args::RankArgs;
use crate::output::{self, cell};
use crate::setup::{self, cli_error};

/// Measures that exist only with `--observability`; the table omits them otherwise.
const OBSERVABILITY_MEASURES: [&str; 3] = ["delta_o", "gramian_lambda_min", "gramian_log_det"];

pub fn run(args: &RankArgs) -> Result<()> {
    let request = args.request()?;
    execute(&args.output, args.log_scale, |session| netobs::rank(&request, session))
}

/// Runs `ranker` under the session `output_args` asks for; prints and writes its result.
pub fn execute(
    output_args: &crate::args::OutputArgs,
    log_scale: bool,
    ranker: impl FnOnce(&netobs::Session<'_>) -> netobs::Result<RankOutcome>,
) -> Result<()> {
    let bar = output::Bar(output::progress_bar(0, output_args.result.quiet, "filter runs"));
    let outcome = ranker(&setup::session(output_args, &bar)).map_err(cli_error)?;
    bar.0.finish_and_clear();
    let RankOutcome {
        document,
        ranking,
        layout,
        model,
    } = &outcome;
    if let Some(dir) = output_args.dir() {
        netobs::report::write_rank(dir, document, log_scale)?;
    }
    let json = netobs::to_json(document)?;
    let csv = output::csv_bytes(&document.csv_columns(), document.csv_rows())?;
    setup::write_results(&output_args.result, json.as_bytes(), &csv)?;
    if output_args.result.prints_table() {
        let mut t = table(ranking, layout, &model.graph, document);
        if let Some(c) = &document.convergence {
            t.push_str(&output::convergence_table(c, &model.graph));
        }
        output::print(&t)?;
    }
    Ok(())
}

/// The correlation block: the objective's primary score (η, or the bound) against
/// every measure the ranking has.
fn correlations(t: &mut String, ranking: &Ranking, observed: bool) {
    let primary = format!("rank correlation of {} with", ranking.objective.primary());
    let _ = writeln!(t, "\n{primary:<29} Spearman rho [95% CI]      Kendall tau [95% CI]");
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
}

/// The table of a ranking by the information bound: no filter runs, so no η.
fn bound_table(ranking: &Ranking, layout: &StateLayout, graph: &Graph, doc: &RankDocument) -> String {
    let c = &doc.config;
    let mut t = String::new();
    let _ = writeln!(
        t,
        "{} sets (k = {}) on {} ({} nodes, {}) · measure {} · information bound (no filter runs) · horizon {} s · dt {} · σw {} · σv {} · seed {}",
        ranking.sets.len(),
        c.k,
        doc.graph.spec,
        doc.graph.nodes,
        c.model.dynamics,
        c.filter.measure,
        c.model.horizon,
        c.model.dt,
        c.filter.sigma_w,
        c.filter.sigma_v,
        c.model.seed
    );
    let labels: Vec<String> = ranking
        .sets
        .iter()
        .map(|r| output::set_name(&r.scored.set, layout, graph))
        .collect();
    let w = output::column_width(&labels, 16);
    let path_decimals = if c.model.distance.is_some() { 2 } else { 0 };
    let _ = writeln!(
        t,
        "\nranked by the bound (best first)\n{:>5}  {:<w$} {:>9} {:>11}  {:>8}  {:>8}",
        "rank", "sensors", "bound", "path_length", "p_center", "mismatch"
    );
    for (ranked, label) in ranking.sets.iter().zip(&labels) {
        let s = &ranked.scored;
        let note = if s.heuristics.missed_sinks.is_empty() {
            String::new()
        } else {
            let missed: Vec<usize> = s.heuristics.missed_sinks.iter().map(|k| k + 1).collect();
            format!("  ({})", output::unobservable_note(&missed))
        };
        let _ = writeln!(
            t,
            "{:>5}  {:<w$} {:>9} {:>11}  {:>8}  {:>8}{note}",
            ranked.rank,
            label,
            cell(s.bound.as_ref().map(|b| b.eta), 5),
            cell(s.heuristics.path_length, path_decimals),
            cell(s.heuristics.p_center, path_decimals),
            cell(s.heuristics.dynamical_mismatch, 4),
        );
    }
    correlations(&mut t, ranking, false);
    let _ = writeln!(
        t,
        "\nbound: the posterior Cramér–Rao bound of the filter's model along the truth, normalised as eta \
         (docs/FILTERS.md) · {}",
        output::wall_time(&doc.timing)
    );
    t
}

fn table(ranking: &Ranking, layout: &StateLayout, graph: &Graph, doc: &RankDocument) -> String {
    if ranking.objective == netobs::engine::Objective::Bound {
        return bound_table(ranking, layout, graph, doc);
    }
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
        output::particles(c.filter.particles, &c.filter.precision, &c.filter.filter),
        c.filter.runs,
        c.model.horizon,
        c.model.dt,
        c.filter.sigma_w,
        c.filter.sigma_v,
        c.model.seed
    );
    let observed = ranking.sets.iter().any(|s| s.scored.observability.is_some());
    let bounded = ranking.sets.iter().any(|r| r.scored.bound.is_some());
    let mut extra = if observed {
        format!("  {:>10}  {:>10}", "delta_o", "gramian")
    } else {
        String::new()
    };
    if bounded {
        extra.push_str(&format!("  {:>9}  {:>6}", "bound", "eff"));
    }
    let labels: Vec<String> = ranking
        .sets
        .iter()
        .map(|r| output::set_name(&r.scored.set, layout, graph))
        .collect();
    let w = output::column_width(&labels, 16);
    let path_decimals = if c.model.distance.is_some() { 2 } else { 0 };
    let _ = writeln!(
        t,
        "\nranked by {} (best first)\n{:>5}  {:>4}  {:<w$} {:>9}  {:<21} {:<24} {:<21} {:>10} {:>11}  {:>8}{extra}",
        c.score,
        "rank",
        "tie",
        "sensors",
        "eta",
        "95% CI",
        "x best [95% CI]",
        "IQR",
        output::health_head(&c.filter.filter),
        "path_length",
        "mismatch"
    );
    for (ranked, label) in ranking.sets.iter().zip(&labels) {
        let s = &ranked.scored;
        let iqr = match (s.eta.eta_q1, s.eta.eta_q3) {
            (Some(a), Some(b)) => format!("[{a:.5}, {b:.5}]"),
            _ => "-".into(),
        };
        let ci = s
            .uncertainty
            .map_or_else(|| "-".into(), |u| format!("[{:.5}, {:.5}]", u.eta_ci.0, u.eta_ci.1));
        let vs_best = match s.uncertainty.and_then(|u| u.vs_best) {
            Some(v) => format!(
                "{:.3} [{:.3}, {:.3}] {}",
                v.ratio,
                v.ratio_ci.0,
                v.ratio_ci.1,
                if v.indistinguishable_from_best() { "=" } else { " " }
            ),
            None => "-".into(),
        };
        let mut notes = Vec::new();
        if s.eta.runs < c.filter.runs as usize {
            notes.push(format!("dropped after {} runs", s.eta.runs));
        }
        if s.eta.diverged > 0 {
            notes.push(format!("{} of {} runs diverged", s.eta.diverged, s.eta.runs));
        }
        if !s.heuristics.missed_sinks.is_empty() {
            let missed: Vec<usize> = s.heuristics.missed_sinks.iter().map(|k| k + 1).collect();
            notes.push(output::unobservable_note(&missed));
        }
        let diverged = if notes.is_empty() {
            String::new()
        } else {
            format!("  ({})", notes.join("; "))
        };
        let mut extra = match &s.observability {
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
        if bounded {
            let bound = s.bound.as_ref().map(|b| b.eta);
            let efficiency = bound.zip(s.eta.eta).map(|(b, e)| b / e);
            extra.push_str(&format!("  {:>9}  {:>6}", cell(bound, 5), cell(efficiency, 3)));
        }
        let _ = writeln!(
            t,
            "{:>5}  {:>4}  {:<w$} {:>9}  {:<21} {:<24} {:<21} {:>10} {:>11}  {:>8}{extra}{}",
            ranked.rank,
            ranked.tie_group,
            label,
            cell(s.eta.eta, 5),
            ci,
            vs_best,
            iqr,
            cell(s.eta.ess_fraction.or(s.eta.spread_ratio), 3),
            cell(s.heuristics.path_length, path_decimals),
            cell(s.heuristics.dynamical_mismatch, 4),
            diverged
        );
    }
    correlations(&mut t, ranking, observed);
    let runs_done: usize = ranking.sets.iter().map(|s| s.scored.eta.runs).sum();
    let racing = match &c.racing {
        Some(r) => format!(
            "racing kept the best {} at confidence {}: {} of {} runs · ",
            r.keep,
            r.confidence,
            runs_done,
            (ranking.sets.len() as u64).saturating_mul(c.filter.runs)
        ),
        None => String::new(),
    };
    let like_best = |s: &&SetRecord| s.indistinguishable_from_best == Some(true);
    let _ = writeln!(
        t,
        "\n= : {} of {} sets are indistinguishable from the best at 95%: the paired bootstrap interval of \
         eta(set)/eta(best) over the runs both had (x best) contains 1\n\
         tie: the study's criterion, interquartile ranges of the runs overlap the group's best set ({} sets in the \
         best's group); 95% CI: bootstrap interval of eta over the set's runs",
        doc.sets.iter().filter(like_best).count(),
        doc.sets.len(),
        doc.sets.iter().filter(|s| s.tie_group == 1).count()
    );
    let _ = writeln!(t, "{racing}{}", output::wall_time(&doc.timing));
    t
}
