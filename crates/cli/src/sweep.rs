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
use crate::output::{self, cell};
use crate::setup::{self, cli_error, input_error};
use netobs::report::{changes, sweep_statistics, vary_name};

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
    let (json, csv, table) = match (&args.k, &args.sensors) {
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
            if let Some(dir) = args.output.dir() {
                netobs::report::write_sweep(dir, &doc)?;
            }
            (
                netobs::to_json(&doc)?,
                netobs::report::sweep_csv(&doc)?,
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
            if let Some(dir) = args.output.dir() {
                netobs::report::write_intervention(dir, &doc)?;
            }
            (
                netobs::to_json(&doc)?,
                netobs::report::intervention_csv(&doc)?,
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
    setup::write_results(&args.output.result, json.as_bytes(), &csv)?;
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
    let statistics = sweep_statistics(doc);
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
