//! `sensor-search sweep`: one experiment over independent draws. `--k K` ranks
//! every set in each draw and tests the conjectures (ρ of η with each
//! heuristic, partial ρ of η with the mismatch given the path length);
//! `--sensors S --against NAME=VALUE` measures one change of settings, paired
//! within each draw. Writes sweep.json, sweep.csv, sweep.svg and report.md.

use std::collections::BTreeMap;
use std::fmt::Write as _;

use anyhow::Result;
use clap::Args;
use netobs::{InterventionDocument, InterventionRequest, RankRequest, SweepDocument, SweepRequest, Vary};

use crate::args::{FilterArgs, ModelArgs, OutputArgs, RacingArgs};
use crate::output::{self, cell, csv_number};
use crate::setup::{self, cli_error, input_error};
use netobs::report::plots;

#[derive(Debug, Clone, Args)]
pub struct SweepArgs {
    #[command(flatten)]
    pub model: ModelArgs,
    #[command(flatten)]
    pub filter: FilterArgs,
    /// A ranking sweep: rank every set of this size in each draw.
    #[arg(long, value_name = "K", conflicts_with = "sensors")]
    pub k: Option<String>,
    /// An intervention sweep: evaluate these sensors before and after --against in each draw.
    #[arg(long, value_name = "NODES", requires = "against")]
    pub sensors: Option<String>,
    /// The intervention, NAME=VALUE, repeatable: a setting of eval and its new value
    /// (sensors=4,12; omega=v1,…,vN; coupling=0.2). VALUE is read as JSON when it is JSON, else as text.
    #[arg(long, value_name = "NAME=VALUE", requires = "sensors")]
    pub against: Vec<String>,
    /// Independent draws; draw d runs with seed --seed + d − 1.
    #[arg(long, default_value_t = SweepRequest::default().draws)]
    pub draws: usize,
    /// What changes between draws besides the seed: seed (random ω, the truth's
    /// start, the noise), or graph (a random family's spec without its seed,
    /// e.g. er:15:0.3, gets the draw number as its seed).
    #[arg(long, value_enum, default_value_t = SweepRequest::default().vary)]
    pub vary: Vary,
    /// Bootstrap replicates for the 95% intervals (within each draw and over the draws).
    #[arg(long, default_value_t = RankRequest::default().bootstrap)]
    pub bootstrap: usize,
    #[command(flatten)]
    pub racing: RacingArgs,
    /// Run only slice I of N of the draws (1 ≤ I ≤ N); copying every shard's draw-NN/
    /// directories into one DIR and rerunning with --resume DIR gives the whole sweep.
    #[arg(long, value_name = "I/N")]
    pub shard: Option<String>,
    #[command(flatten)]
    pub output: OutputArgs,
}

pub fn run(args: &SweepArgs) -> Result<()> {
    let bar = output::Bar(output::progress_bar(0, args.output.result.quiet, "filter runs"));
    let session = setup::session(&args.output, &bar);
    let model = args.model.settings()?;
    let filter = args.filter.settings();
    let (json, csv, svg, report, table) = match (&args.k, &args.sensors) {
        (Some(k), None) => {
            let request = SweepRequest {
                rank: RankRequest {
                    model,
                    filter,
                    k: Some(k.clone()),
                    bootstrap: args.bootstrap,
                    racing: args.racing.settings(),
                    ..RankRequest::default()
                },
                draws: args.draws,
                vary: args.vary,
                shard: args.shard.clone(),
            };
            let doc = netobs::sweep(&request, &session).map_err(cli_error)?;
            bar.0.finish_and_clear();
            (
                netobs::to_json(&doc)?,
                rank_csv(&doc)?,
                rank_plot(&doc)?,
                rank_report(&doc),
                rank_table(&doc),
            )
        }
        (None, Some(sensors)) => {
            let request = InterventionRequest {
                eval: netobs::EvalRequest {
                    model,
                    filter,
                    sensors: Some(sensors.clone()),
                    ..netobs::EvalRequest::default()
                },
                against: parse_against(&args.against)?,
                draws: args.draws,
                vary: args.vary,
                bootstrap: args.bootstrap,
                shard: args.shard.clone(),
            };
            let doc = netobs::intervention(&request, &session).map_err(cli_error)?;
            bar.0.finish_and_clear();
            (
                netobs::to_json(&doc)?,
                intervention_csv(&doc)?,
                intervention_plot(&doc)?,
                intervention_report(&doc),
                intervention_table(&doc),
            )
        }
        _ => {
            return Err(input_error(
                "sweep needs --k K (a ranking in each draw) or --sensors S with --against NAME=VALUE (an \
                 intervention in each draw)",
            ));
        }
    };
    setup::write_results(&args.output.result, args.output.dir(), "sweep", json.as_bytes(), &csv)?;
    if let Some(dir) = args.output.dir() {
        output::write_to(&dir.join("sweep.svg"), svg.as_bytes())?;
        output::write_to(&dir.join("report.md"), report.as_bytes())?;
    }
    if args.output.result.prints_table() {
        output::print(&table)?;
    }
    Ok(())
}

/// `NAME=VALUE` pairs; VALUE as JSON when it parses, else as a string.
fn parse_against(pairs: &[String]) -> Result<BTreeMap<String, serde_json::Value>> {
    pairs
        .iter()
        .map(|pair| {
            let (name, value) = pair
                .split_once('=')
                .ok_or_else(|| input_error(format!("--against {pair}: expected NAME=VALUE, e.g. sensors=4,12")))?;
            let value = serde_json::from_str(value).unwrap_or_else(|_| serde_json::Value::String(value.into()));
            Ok((name.trim().replace('-', "_"), value))
        })
        .collect()
}

/// The statistics of a ranking sweep, in the order shown.
fn rank_statistics(doc: &SweepDocument) -> Vec<(String, Vec<Option<f64>>)> {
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

fn rank_csv(doc: &SweepDocument) -> Result<Vec<u8>> {
    let statistics = rank_statistics(doc);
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
    output::csv_bytes(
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

fn short_name(statistic: &str) -> String {
    match statistic {
        "partial_mismatch_given_path_length" => "mismatch given path length (partial)".into(),
        s => s.trim_start_matches("spearman_").replace('_', " "),
    }
}

fn rank_plot(doc: &SweepDocument) -> Result<String> {
    let series: Vec<plots::DrawSeries> = rank_statistics(doc)
        .into_iter()
        .map(|(name, values)| (short_name(&name), values.into_iter().flatten().collect()))
        .collect();
    Ok(plots::draw_statistics(
        &format!("{}: Spearman ρ of η over {} draws", doc.config.graph, doc.draws.len()),
        "ρ (η, heuristic)",
        &series,
    )?)
}

fn summary_line(name: &str, s: Option<&netobs::SummaryRecord>) -> String {
    match s {
        Some(s) => format!(
            "{name:<36} {:>7.3} [{:>6.3}, {:>6.3}]  {:>7.3} [{:>6.3}, {:>6.3}]  {:>3} of {}",
            s.mean, s.mean_ci[0], s.mean_ci[1], s.median, s.q1, s.q3, s.positive, s.n
        ),
        None => format!("{name:<36} undefined in every draw"),
    }
}

fn rank_table(doc: &SweepDocument) -> String {
    let statistics = rank_statistics(doc);
    let mut t = String::new();
    let _ = writeln!(
        t,
        "{} draws of {} (vary {}) · k = {} · {} runs per set",
        doc.draws.len(),
        doc.config.graph,
        vary_name(doc.config.vary),
        doc.config.first_draw["k"].as_str().unwrap_or("?"),
        doc.config.first_draw["runs"]
    );
    let bests: Vec<String> = doc
        .draws
        .iter()
        .map(|d| d.best.iter().map(usize::to_string).collect::<Vec<_>>().join(","))
        .collect();
    let w = output::column_width(&bests, 14);
    let _ = write!(
        t,
        "\n{:>4} {:>6}  {:<w$} {:>9} {:>4}",
        "draw", "seed", "best", "best eta", "="
    );
    for (name, _) in &statistics {
        let _ = write!(t, " {:>9}", abbreviation(name));
    }
    let _ = writeln!(t);
    for (i, (d, best)) in doc.draws.iter().zip(&bests).enumerate() {
        let _ = write!(
            t,
            "{:>4} {:>6}  {:<w$} {:>9} {:>4}",
            d.draw,
            d.seed,
            best,
            cell(d.best_eta, 5),
            d.indistinguishable_from_best
        );
        for (_, values) in &statistics {
            let _ = write!(t, " {:>9}", cell(values[i], 3));
        }
        let _ = writeln!(t);
    }
    let _ = writeln!(
        t,
        "\nover the draws                        mean [95% CI]             median [Q1, Q3]      positive"
    );
    for (name, _) in &statistics {
        let _ = writeln!(
            t,
            "{}",
            summary_line(name, doc.summary.get(name).and_then(Option::as_ref))
        );
    }
    let _ = writeln!(t);
    for v in &doc.verdicts {
        let _ = writeln!(t, "{v}");
    }
    let _ = writeln!(
        t,
        "\n= : sets indistinguishable from the draw's best (paired bootstrap, 95%) · {}",
        output::wall_time(&doc.timing)
    );
    t
}

fn abbreviation(statistic: &str) -> &'static str {
    match statistic {
        "spearman_path_length" => "ρ path",
        "spearman_p_center" => "ρ center",
        "spearman_dynamical_mismatch" => "ρ mism.",
        "spearman_closeness" => "ρ close.",
        "spearman_degree" => "ρ degree",
        "partial_mismatch_given_path_length" => "ρ mism|p",
        "spearman_bound" => "ρ bound",
        _ => "?",
    }
}

fn rank_report(doc: &SweepDocument) -> String {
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
    for (name, _) in rank_statistics(doc) {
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

fn intervention_csv(doc: &InterventionDocument) -> Result<Vec<u8>> {
    output::csv_bytes(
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
    Ok(plots::draw_statistics(
        &format!("{}: {} over {} draws", doc.config.graph, changes(doc), doc.draws.len()),
        "ln η(after) / η(before)",
        &series,
    )?)
}

fn changes(doc: &InterventionDocument) -> String {
    doc.against
        .iter()
        .map(|(k, v)| match v {
            serde_json::Value::String(s) => format!("{k} = {s}"),
            v => format!("{k} = {v}"),
        })
        .collect::<Vec<_>>()
        .join(", ")
}

fn intervention_table(doc: &InterventionDocument) -> String {
    let mut t = String::new();
    let first = &doc.config.first_draw;
    let _ = writeln!(
        t,
        "{} draws of {} (vary {}) · sensors {} · after: {} · {} runs",
        doc.draws.len(),
        doc.config.graph,
        vary_name(doc.config.vary),
        doc.sensors,
        changes(doc),
        first["runs"]
    );
    let _ = writeln!(
        t,
        "\n{:>4} {:>6} {:>10} {:>10} {:>8}",
        "draw", "seed", "before", "after", "ratio"
    );
    for d in &doc.draws {
        let _ = writeln!(
            t,
            "{:>4} {:>6} {:>10} {:>10} {:>8}",
            d.draw,
            d.seed,
            cell(d.eta_before, 5),
            cell(d.eta_after, 5),
            cell(d.ratio, 3)
        );
    }
    if let (Some(r), Some(ci)) = (doc.ratio, doc.ratio_ci) {
        let _ = writeln!(
            t,
            "\ngeometric mean ratio {r:.3} [95% CI {:.3}, {:.3}] over {} draws",
            ci[0],
            ci[1],
            doc.draws.len()
        );
    }
    for v in &doc.verdicts {
        let _ = writeln!(t, "{v}");
    }
    let _ = writeln!(t, "{}", output::wall_time(&doc.timing));
    t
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

fn vary_name(vary: Vary) -> &'static str {
    match vary {
        Vary::Seed => "seed",
        Vary::Graph => "graph",
    }
}
