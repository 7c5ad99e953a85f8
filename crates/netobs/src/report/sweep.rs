//! A sweep's folder: sweep.json, sweep.csv (one row per draw), sweep.svg (the
//! statistics over the draws) and report.md (the verdicts, the statistics'
//! summaries, the draws), for a sweep of rankings and for an intervention.

use std::fmt::Write as _;
use std::path::Path;

use super::{cell, csv_bytes, plots, write_document, write_file};
use crate::error::Result;
use crate::records::csv_number;
use crate::sweep::{InterventionDocument, SweepDocument, Vary};

/// Writes the sweep's folder in `dir`.
pub fn write_sweep(dir: &Path, doc: &SweepDocument) -> Result<()> {
    write_document(dir, "sweep", doc, &sweep_csv(doc)?)?;
    write_file(&dir.join("sweep.svg"), sweep_plot(doc)?.as_bytes())?;
    write_file(&dir.join("report.md"), sweep_report(doc).as_bytes())
}

/// Writes the intervention's folder in `dir`.
pub fn write_intervention(dir: &Path, doc: &InterventionDocument) -> Result<()> {
    write_document(dir, "sweep", doc, &intervention_csv(doc)?)?;
    write_file(&dir.join("sweep.svg"), intervention_plot(doc)?.as_bytes())?;
    write_file(&dir.join("report.md"), intervention_report(doc).as_bytes())
}

/// The per-draw statistics of a sweep of rankings, by column name: Spearman ρ of η
/// with each heuristic, the partial ρ of the mismatch given the path length, and
/// ρ with the bound where computed.
pub fn sweep_statistics(doc: &SweepDocument) -> Vec<(String, Vec<Option<f64>>)> {
    let order = ["path_length", "p_center", "dynamical_mismatch", "closeness", "degree"];
    let mut columns: Vec<(String, Vec<Option<f64>>)> = order
        .into_iter()
        .map(|name| {
            (
                format!("spearman_{name}"),
                doc.draws
                    .iter()
                    .map(|d| d.spearman.get(name).copied().flatten())
                    .collect(),
            )
        })
        .collect();
    columns.push((
        "partial_mismatch_given_path_length".into(),
        doc.draws.iter().map(|d| d.partial_mismatch_given_path_length).collect(),
    ));
    if doc.draws.iter().any(|d| d.spearman.contains_key("bound")) {
        columns.push((
            "spearman_bound".into(),
            doc.draws
                .iter()
                .map(|d| d.spearman.get("bound").copied().flatten())
                .collect(),
        ));
    }
    columns
}

/// sweep.csv: one row per draw.
pub fn sweep_csv(doc: &SweepDocument) -> Result<Vec<u8>> {
    let statistics = sweep_statistics(doc);
    let mut header = vec![
        "draw".to_string(),
        "seed".into(),
        "graph".into(),
        "sets".into(),
        "runs".into(),
        "best".into(),
        "best_eta".into(),
        "indistinguishable_from_best".into(),
    ];
    header.extend(statistics.iter().map(|(name, _)| name.clone()));
    let header: Vec<&str> = header.iter().map(String::as_str).collect();
    csv_bytes(
        &header,
        doc.draws.iter().enumerate().map(|(i, d)| {
            let mut row = vec![
                d.draw.to_string(),
                d.seed.to_string(),
                d.graph.clone(),
                d.sets.to_string(),
                d.runs.to_string(),
                d.best.iter().map(usize::to_string).collect::<Vec<_>>().join(" "),
                csv_number(d.best_eta),
                d.indistinguishable_from_best.to_string(),
            ];
            row.extend(statistics.iter().map(|(_, values)| csv_number(values[i])));
            row
        }),
    )
}

/// A statistic's name as figures and reports show it.
pub fn short_name(statistic: &str) -> String {
    match statistic {
        "partial_mismatch_given_path_length" => "mismatch given path length (partial)".into(),
        s => s.trim_start_matches("spearman_").replace('_', " "),
    }
}

fn sweep_plot(doc: &SweepDocument) -> Result<String> {
    let series: Vec<plots::DrawSeries> = sweep_statistics(doc)
        .into_iter()
        .map(|(name, values)| (short_name(&name), values.into_iter().flatten().collect()))
        .collect();
    plots::draw_statistics(
        &format!("{}: Spearman ρ of η over {} draws", doc.config.graph, doc.draws.len()),
        "ρ (η, heuristic)",
        &series,
    )
}

fn sweep_report(doc: &SweepDocument) -> String {
    let mut md = String::new();
    let first = &doc.config.first_draw;
    let _ = writeln!(
        md,
        "# Conjectures over {} draws: {}, k = {}\n\nEach draw ranks every set of size {} (vary {}: draw d runs with seed \
         {} + d − 1{}). {} runs per set, {} particles, horizon {} s · sensor-search {}\n",
        doc.draws.len(),
        doc.config.graph,
        first["k"].as_str().unwrap_or("?"),
        first["k"].as_str().unwrap_or("?"),
        vary_name(doc.config.vary),
        doc.draws.first().map_or(0, |d| d.seed),
        if doc.config.vary == Vary::Graph {
            ", and the graph is the family's draw d"
        } else {
            ""
        },
        first["runs"],
        first["particles"],
        first["horizon"],
        doc.version
    );
    let _ = writeln!(md, "## Verdict\n");
    for v in &doc.verdicts {
        let _ = writeln!(md, "- {v}");
    }
    let _ = writeln!(
        md,
        "\n## Over the draws\n\n| statistic | mean [95% CI] | median [Q1, Q3] | positive |\n|---|---|---|---|"
    );
    for (name, _) in sweep_statistics(doc) {
        match doc.summary.get(&name).and_then(Option::as_ref) {
            Some(s) => {
                let _ = writeln!(
                    md,
                    "| {} | {:.3} [{:.3}, {:.3}] | {:.3} [{:.3}, {:.3}] | {} of {} |",
                    short_name(&name),
                    s.mean,
                    s.mean_ci[0],
                    s.mean_ci[1],
                    s.median,
                    s.q1,
                    s.q3,
                    s.positive,
                    s.n
                );
            }
            None => {
                let _ = writeln!(md, "| {} | undefined | | |", short_name(&name));
            }
        }
    }
    let _ = writeln!(
        md,
        "\nThe interval is a percentile bootstrap over the draws; ρ is Spearman's rank correlation of η with the \
         heuristic over the draw's sets (positive: the heuristic's better sets have lower η; closeness and degree \
         are better when higher, so theirs is negative). The partial ρ asks whether the dynamical mismatch explains \
         any of η's ranking that the path length does not.\n\n![ρ over the draws](sweep.svg)\n\n## Draws\n"
    );
    let _ = writeln!(
        md,
        "| draw | seed | graph | best | η | ≈ best | ρ path | partial ρ mismatch |\n|---|---|---|---|---|---|---|---|"
    );
    for d in &doc.draws {
        let _ = writeln!(
            md,
            "| {} | {} | {} | {{{}}} | {} | {} | {} | {} |",
            d.draw,
            d.seed,
            d.graph,
            d.best.iter().map(usize::to_string).collect::<Vec<_>>().join(", "),
            cell(d.best_eta, 5),
            d.indistinguishable_from_best,
            cell(d.spearman.get("path_length").copied().flatten(), 3),
            cell(d.partial_mismatch_given_path_length, 3)
        );
    }
    md
}

/// sweep.csv of an intervention: one row per draw.
pub fn intervention_csv(doc: &InterventionDocument) -> Result<Vec<u8>> {
    csv_bytes(
        &["draw", "seed", "graph", "eta_before", "eta_after", "ratio"],
        doc.draws.iter().map(|d| {
            vec![
                d.draw.to_string(),
                d.seed.to_string(),
                d.graph.clone(),
                csv_number(d.eta_before),
                csv_number(d.eta_after),
                csv_number(d.ratio),
            ]
        }),
    )
}

fn intervention_plot(doc: &InterventionDocument) -> Result<String> {
    let series = vec![(
        "ln η(after)/η(before)".to_string(),
        doc.draws.iter().filter_map(|d| d.ratio.map(f64::ln)).collect(),
    )];
    plots::draw_statistics(
        &format!("{}: {} over {} draws", doc.config.graph, changes(doc), doc.draws.len()),
        "ln η(after) / η(before)",
        &series,
    )
}

/// The intervention as `name = value, …`.
pub fn changes(doc: &InterventionDocument) -> String {
    doc.against
        .iter()
        .map(|(k, v)| match v {
            serde_json::Value::String(s) => format!("{k} = {s}"),
            v => format!("{k} = {v}"),
        })
        .collect::<Vec<_>>()
        .join(", ")
}

fn intervention_report(doc: &InterventionDocument) -> String {
    let mut md = String::new();
    let first = &doc.config.first_draw;
    let _ = writeln!(
        md,
        "# An intervention over {} draws: {}, sensors {}\n\nAfter: {}. Each draw evaluates the set before and after \
         with the same seed (common random numbers: the truth's start and every noise draw are shared). {} runs, \
         {} particles, horizon {} s · sensor-search {}\n\n## Verdict\n",
        doc.draws.len(),
        doc.config.graph,
        doc.sensors,
        changes(doc),
        first["runs"],
        first["particles"],
        first["horizon"],
        doc.version
    );
    for v in &doc.verdicts {
        let _ = writeln!(md, "- {v}");
    }
    let _ = writeln!(
        md,
        "\n![ln ratio over the draws](sweep.svg)\n\n## Draws\n\n| draw | seed | η before | η after | ratio |\n|---|---|---|---|---|"
    );
    for d in &doc.draws {
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {} |",
            d.draw,
            d.seed,
            cell(d.eta_before, 5),
            cell(d.eta_after, 5),
            cell(d.ratio, 3)
        );
    }
    md
}

/// What varies between draws, as documents say it.
pub fn vary_name(vary: Vary) -> &'static str {
    match vary {
        Vary::Seed => "seed",
        Vary::Graph => "graph",
    }
}
