//! The particle-count check (METHOD.md §14): are a result's sets scored by a filter
//! that has converged in N_p? The sets run again with [`FACTOR`]·N_p particles on
//! the same runs (the same truth, the same measurement noise: common random
//! numbers), and each set's η(4·N_p)/η(N_p) is a paired ratio with a bootstrap
//! interval. The rule: η has converged when every checked set's ratio lies
//! within [`TOLERANCE`] of 1 or its interval contains 1, and the best set at N_p
//! is indistinguishable from the best at 4·N_p (their paired interval at 4·N_p
//! contains 1). A result that fails it says so in a warning and its report.

use std::path::PathBuf;

use netobs_dynamics::SensorSet;
use netobs_filter::{EtaScore, MonteCarlo, Ranges, RunOutcome};
use netobs_search::{paired_ratio, spearman};
use serde::{Deserialize, Serialize};

use crate::error::Result;
use crate::journal::{Header, JournalFile};
use crate::records::sensors_and_variables;
use crate::session::Session;
use crate::settings::FilterSettings;
use crate::setup::{FilterSetup, ModelSetup, experiment};

/// The check's particle count, as a multiple of the result's.
pub const FACTOR: usize = 4;

/// How far η may move at [`FACTOR`]·N_p (as a ratio, 1 ± this) and still count as
/// converged when its interval excludes 1.
pub const TOLERANCE: f64 = 0.1;

/// One set at both particle counts.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct ConvergenceSetRecord {
    pub sensors: Vec<usize>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sensor_labels: Option<Vec<String>>,
    #[serde(deserialize_with = "Option::deserialize")]
    pub eta: Option<f64>,
    /// η at [`FACTOR`]·N_p on the same runs.
    #[serde(deserialize_with = "Option::deserialize")]
    pub eta_check: Option<f64>,
    /// η(FACTOR·N_p)/η(N_p) over the runs both had, with its 95 % paired-bootstrap interval.
    #[serde(deserialize_with = "Option::deserialize")]
    pub ratio: Option<f64>,
    #[serde(deserialize_with = "Option::deserialize")]
    pub ratio_ci: Option<[f64; 2]>,
    /// The set's place among the checked sets at N_p and at FACTOR·N_p (1 = lowest η).
    pub order: usize,
    pub order_check: usize,
}

/// The check of a result's sets at [`FACTOR`]·N_p.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct ConvergenceRecord {
    pub particles: usize,
    pub check_particles: usize,
    pub runs: u64,
    pub sets: Vec<ConvergenceSetRecord>,
    /// Spearman ρ of the checked sets' η at the two counts (their order kept).
    #[serde(deserialize_with = "Option::deserialize")]
    pub spearman: Option<f64>,
    /// η(best at N_p)/η(best at FACTOR·N_p) at FACTOR·N_p, with its interval.
    #[serde(deserialize_with = "Option::deserialize")]
    pub best_ratio: Option<f64>,
    #[serde(deserialize_with = "Option::deserialize")]
    pub best_ratio_ci: Option<[f64; 2]>,
    pub converged: bool,
    pub verdict: String,
}

/// Where the check finds the N_p side of its pairs.
pub(crate) enum Base<'a> {
    /// The sets' runs, in order.
    Runs(Vec<Vec<RunOutcome>>),
    /// The result's journal, where it holds every run of every set; else (or
    /// with no journal) the sets run again.
    Journal(Option<&'a JournalFile>),
}

/// Runs `sets` at FACTOR·N_p beside their N_p runs (`base`) and judges the
/// change, warning when η has not converged; `ranges` normalise η as the
/// result's do. The check's runs are journalled in `DIR/converge/` (and N_p runs
/// it repeats in `DIR/converge/base/`) beside the result's own journal.
pub(crate) fn check(
    model: &ModelSetup,
    filter_settings: &FilterSettings,
    filter: &FilterSetup,
    ranges: &Ranges,
    sets: &[SensorSet],
    base: Base<'_>,
    bootstrap: usize,
    session: &Session<'_>,
) -> Result<ConvergenceRecord> {
    let layout = model.model.layout();
    let runs = filter.runs;
    let outcomes = match base {
        Base::Runs(outcomes) => Some(outcomes),
        Base::Journal(journal) => journal
            .as_ref()
            .map(|j| j.runs_of_all(sets, runs))
            .transpose()?
            .flatten(),
    };
    let monte_carlo = MonteCarlo::new(session.threads)?;
    let journal_dir: Option<PathBuf> = session.journal.map(|d| d.join("converge"));
    fn sub_session<'s>(session: &Session<'s>, dir: &'s Option<PathBuf>) -> Session<'s> {
        Session {
            journal: dir.as_deref(),
            resume: session.resume && dir.as_ref().is_some_and(|d| d.join(crate::journal::FILE).exists()),
            ..*session
        }
    }
    let run_at = |settings: &FilterSettings, dir: &Option<PathBuf>, what: &str| -> Result<Vec<Vec<RunOutcome>>> {
        if let Some(dir) = dir {
            std::fs::create_dir_all(dir).map_err(crate::Error::io(format!("cannot create `{}`", dir.display())))?;
        }
        let mut setup = FilterSetup::new(settings, model)?;
        let experiment = experiment(model, &mut setup, &|_| {})?;
        let header = Header::new(
            "converge",
            serde_json::json!({ "model": &model.record, "filter": &setup.record, "what": what }),
            serde_json::Value::Null,
            None,
        );
        let sub = sub_session(session, dir);
        let journal = sub.open_journal(&header, &layout)?;
        session.progress.set_total(sets.len() as u64 * runs);
        let done = netobs_search::evaluate(
            &experiment,
            &monte_carlo,
            sets,
            0..runs,
            sub.control(session.progress, &journal),
        )
        .map_err(|e| sub.error(e))?;
        if let Some(journal) = &journal {
            journal.finish()?;
        }
        Ok(done)
    };
    let base = match outcomes {
        Some(outcomes) => outcomes,
        None => run_at(filter_settings, &journal_dir.as_ref().map(|d| d.join("base")), "base")?,
    };
    let check_settings = FilterSettings {
        particles: filter.config.particles() * FACTOR,
        ..filter_settings.clone()
    };
    let checked = run_at(&check_settings, &journal_dir, "check")?;
    let eta = |o: &[RunOutcome]| EtaScore::from_runs(o, &layout, ranges).eta;
    let base_eta: Vec<Option<f64>> = base.iter().map(|o| eta(o)).collect();
    let check_eta: Vec<Option<f64>> = checked.iter().map(|o| eta(o)).collect();
    let order = |values: &[Option<f64>]| {
        let mut idx: Vec<usize> = (0..values.len()).collect();
        idx.sort_by(|&a, &b| {
            values[a]
                .unwrap_or(f64::INFINITY)
                .total_cmp(&values[b].unwrap_or(f64::INFINITY))
                .then(a.cmp(&b))
        });
        let mut place = vec![0; values.len()];
        for (p, &i) in idx.iter().enumerate() {
            place[i] = p + 1;
        }
        place
    };
    let (base_order, check_order) = (order(&base_eta), order(&check_eta));
    let seed = model.record.seed;
    let records: Vec<ConvergenceSetRecord> = sets
        .iter()
        .enumerate()
        .map(|(i, set)| {
            let ratio = paired_ratio(&checked[i], &base[i], &layout, ranges, bootstrap, seed);
            let sensors = sensors_and_variables(set, &layout).0;
            ConvergenceSetRecord {
                sensor_labels: crate::records::sensor_labels(&sensors, &model.graph),
                sensors,
                eta: base_eta[i],
                eta_check: check_eta[i],
                ratio: ratio.map(|r| r.ratio),
                ratio_ci: ratio.map(|r| [r.ratio_ci.0, r.ratio_ci.1]),
                order: base_order[i],
                order_check: check_order[i],
            }
        })
        .collect();
    let pairs: Vec<(f64, f64)> = base_eta
        .iter()
        .zip(&check_eta)
        .filter_map(|(a, b)| Some(((*a)?, (*b)?)))
        .collect();
    let spearman = (pairs.len() >= 3)
        .then(|| {
            let (a, b): (Vec<f64>, Vec<f64>) = pairs.into_iter().unzip();
            spearman(&a, &b)
        })
        .flatten();
    let best = base_order.iter().position(|&p| p == 1);
    let best_check = check_order.iter().position(|&p| p == 1);
    let best_vs = best
        .zip(best_check)
        .and_then(|(b, c)| paired_ratio(&checked[b], &checked[c], &layout, ranges, bootstrap, seed));
    let best_kept = best_vs.is_none_or(|v| v.indistinguishable_from_best());
    let moved: Vec<&ConvergenceSetRecord> = records
        .iter()
        .filter(|r| match (r.ratio, r.ratio_ci) {
            (Some(ratio), Some([lo, hi])) => (ratio - 1.0).abs() > TOLERANCE && !(lo <= 1.0 && 1.0 <= hi),
            _ => false,
        })
        .collect();
    let converged = moved.is_empty() && best_kept;
    let check_particles = check_settings.particles;
    let particles = filter.config.particles();
    // "η … changes by a factor 0.81" (one set) or "η of 3 of the 10 sets … by 0.76 to 0.83".
    let change = |v: &[&ConvergenceSetRecord]| {
        let ratios: Vec<f64> = v.iter().filter_map(|r| r.ratio).collect();
        let lo = ratios.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = ratios.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let which = if records.len() == 1 {
            "η".to_string()
        } else if v.len() == records.len() {
            format!("η of the {} checked sets", records.len())
        } else {
            format!("η of {} of the {} checked sets", v.len(), records.len())
        };
        if ratios.len() == 1 {
            format!("{which} changes by a factor {lo:.3}")
        } else {
            format!("{which} changes by a factor {lo:.3} to {hi:.3}")
        }
    };
    let verdict = if converged {
        let all: Vec<&ConvergenceSetRecord> = records.iter().collect();
        let best = if records.len() > 1 {
            " and the best set stays indistinguishable from the best"
        } else {
            ""
        };
        format!(
            "η has converged in the particle count at {particles} particles: at {check_particles} on the same runs \
             {} (within {TOLERANCE} of 1 or within its 95 % interval){best}",
            change(&all)
        )
    } else {
        let mut why = Vec::new();
        if !moved.is_empty() {
            why.push(format!(
                "{} (beyond {TOLERANCE} of 1 and outside its 95 % interval)",
                change(&moved)
            ));
        }
        if !best_kept {
            let name = |i: usize| {
                records[i]
                    .sensor_labels
                    .clone()
                    .unwrap_or_else(|| records[i].sensors.iter().map(usize::to_string).collect())
                    .join(",")
            };
            why.push(format!(
                "the best set changes from {{{}}} to {{{}}}, which the paired interval tells apart",
                name(best.unwrap_or(0)),
                name(best_check.unwrap_or(0))
            ));
        }
        format!(
            "η has not converged in the particle count at {particles} particles: at {check_particles} on the same \
             runs {}; score with {check_particles} particles (or more) before trusting the order",
            why.join(", and ")
        )
    };
    if !converged {
        (session.warn)(&verdict);
    }
    Ok(ConvergenceRecord {
        particles,
        check_particles,
        runs,
        sets: records,
        spearman,
        best_ratio: best_vs.map(|v| v.ratio),
        best_ratio_ci: best_vs.map(|v| [v.ratio_ci.0, v.ratio_ci.1]),
        converged,
        verdict,
    })
}
