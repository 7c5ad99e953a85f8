//! A ranking's folder: result.json, result.csv, ranked.svg (η with IQR bars,
//! best first), eta_vs_MEASURE.svg per correlated measure, eta_vs_count.svg when
//! the set size varies, and report.md: the best sets, the correlations of η with
//! every measure, which conjecture explains η better and where the topological
//! and the dynamical heuristic disagree most.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

use super::plots::{self, CountPoint, RankedPoint};
use super::{csv_bytes, figures, filter_settings, num, number, sensors, set_label, write_document, write_file};
use crate::error::Result;
use crate::rank::{CorrelationRecord, RankDocument, SetRecord};

/// Writes the ranking's folder in `dir` (`log_scale`: ranked.svg on a log axis).
pub fn write_rank(dir: &Path, doc: &RankDocument, log_scale: bool) -> Result<()> {
    write_document(dir, "result", doc, &csv_bytes(&doc.csv_columns(), doc.csv_rows())?)?;
    write_figures(dir, doc, log_scale)?;
    write_report(dir, doc)
}

fn write_figures(dir: &Path, doc: &RankDocument, log_scale: bool) -> Result<()> {
    let what = format!("{} ({})", doc.graph.spec, doc.config.model.dynamics);
    let points: Vec<RankedPoint> = doc
        .sets
        .iter()
        .filter_map(|s| {
            Some(RankedPoint {
                label: set_label(&s.eta),
                eta: s.eta.eta?,
                q1: s.eta.eta_q1?,
                q3: s.eta.eta_q3?,
                ci: s.eta_ci.map(|[lo, hi]| (lo, hi)),
                like_best: s.indistinguishable_from_best == Some(true),
            })
        })
        .collect();
    let title = format!("{what}: {} sensor sets ranked by {}", points.len(), doc.config.score);
    write_file(
        &dir.join("ranked.svg"),
        plots::ranked_sets(&title, &points, log_scale)?.as_bytes(),
    )?;
    for (name, corr) in &doc.correlations {
        let Some(corr) = corr else { continue };
        let pairs: Vec<(f64, f64)> = doc
            .sets
            .iter()
            .filter_map(|s| Some((s.measure(name)?, s.eta.eta?)))
            .collect();
        let svg = plots::scatter(name, &pairs, Some(corr.spearman), Some(corr.kendall))?;
        write_file(&dir.join(format!("eta_vs_{name}.svg")), svg.as_bytes())?;
    }
    let mut best_per_size: BTreeMap<usize, CountPoint> = BTreeMap::new();
    for s in &doc.sets {
        if let (Some(eta), Some(q1), Some(q3)) = (s.eta.eta, s.eta.eta_q1, s.eta.eta_q3) {
            let k = s.eta.sensors.len();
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
        write_file(&dir.join("eta_vs_count.svg"), svg.as_bytes())?;
    }
    Ok(())
}

/// Writes DIR/report.md for the ranking `doc`.
pub(super) fn write_report(dir: &Path, doc: &RankDocument) -> Result<()> {
    let c = &doc.config;
    let sets = &doc.sets;
    let mut md = String::new();
    let _ = writeln!(
        md,
        "# Sensor sets of {} ({}), k = {}\n\n{} sets ranked by {} · {} · sensor-search {}\n",
        doc.graph.spec,
        c.model.dynamics,
        c.k,
        sets.len(),
        c.score,
        filter_settings(&c.model, &c.filter),
        doc.version,
    );
    let _ = writeln!(
        md,
        "## Best sets\n\n| rank | sensors | η | η 95% CI | η / best η [95% CI] | IQR (the study's) | runs | path length | mismatch |\n|---|---|---|---|---|---|---|---|---|"
    );
    for s in sets.iter().take(10) {
        let vs_best = match (s.ratio_to_best, s.ratio_to_best_ci) {
            (Some(ratio), Some([lo, hi])) => {
                let like = if s.indistinguishable_from_best == Some(true) {
                    " ≈ best"
                } else {
                    ""
                };
                format!("{ratio:.3} [{lo:.3}, {hi:.3}]{like}")
            }
            _ => "-".into(),
        };
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {vs_best} | [{}, {}] | {} | {} | {} |",
            s.rank,
            sensors(&s.eta.sensors, None),
            num(s.eta.eta),
            s.eta_ci
                .map_or_else(|| "-".into(), |[lo, hi]| format!("[{lo:.5}, {hi:.5}]")),
            num(s.eta.eta_q1),
            num(s.eta.eta_q3),
            s.eta.runs,
            number(s.path_length),
            num(s.dynamical_mismatch),
        );
    }
    let iqr_ties = sets.iter().filter(|s| s.tie_group == 1).count();
    let paired = sets
        .iter()
        .filter(|s| s.indistinguishable_from_best == Some(true))
        .count();
    let _ = if sets.iter().any(|s| s.indistinguishable_from_best.is_some()) {
        writeln!(
            md,
            "\n**{paired} of {} sets are indistinguishable from the best** at 95 %: the paired bootstrap interval \
             of η(set)/η(best), over the runs both had with common random numbers, contains 1. By the study's \
             criterion (interquartile ranges of the per-run errors overlapping the best set's) {iqr_ties} sets tie \
             with it; that criterion measures the spread of single runs, not the uncertainty of η.\n",
            sets.len()
        )
    } else {
        writeln!(
            md,
            "\n{iqr_ties} of {} sets have interquartile ranges overlapping the best set's (the study's criterion; \
             this result carries no paired comparison).\n",
            sets.len()
        )
    };

    let _ = writeln!(
        md,
        "## What explains η\n\n| measure | Spearman ρ [95% CI] | Kendall τ [95% CI] |\n|---|---|---|"
    );
    for (name, c) in doc.correlations.iter().filter_map(|(n, c)| Some((n, c.as_ref()?))) {
        let _ = writeln!(
            md,
            "| {name} | {:.3} [{:.3}, {:.3}] | {:.3} [{:.3}, {:.3}] |",
            c.spearman, c.spearman_ci[0], c.spearman_ci[1], c.kendall, c.kendall_ci[0], c.kendall_ci[1]
        );
    }
    let _ = writeln!(md, "\n{}\n", doc.heuristic_verdict());

    let _ = writeln!(md, "## Where the topological and the dynamical heuristic disagree\n");
    let disagreements = doc.disagreements(5);
    if disagreements.is_empty() {
        let _ = writeln!(
            md,
            "Not available: the model has no node parameter or some node reaches no sensor."
        );
    } else {
        let _ = writeln!(
            md,
            "Sets ranked very differently by the two heuristics (rank 1 = best by that heuristic), and where η puts them:\n\n\
             | sensors | path-length rank | mismatch rank | η rank | η |\n|---|---|---|---|---|"
        );
        for d in disagreements {
            let s = &sets[d.set];
            let _ = writeln!(
                md,
                "| {} | {} | {} | {} | {} |",
                sensors(&s.eta.sensors, None),
                d.path_length_rank,
                d.mismatch_rank,
                s.rank,
                num(s.eta.eta)
            );
        }
    }
    figures(dir, &mut md);
    write_file(&dir.join("report.md"), md.as_bytes())
}

/// A set the two heuristics rank far apart (ranks 1 = best, ties averaged).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Disagreement {
    /// Index into the document's sets.
    pub set: usize,
    pub path_length_rank: f64,
    pub mismatch_rank: f64,
}

impl RankDocument {
    /// Which heuristic explains η better: the one with the larger |Spearman ρ|,
    /// and whether the intervals of |ρ| overlap.
    pub fn heuristic_verdict(&self) -> String {
        let find = |n: &str| self.correlations.get(n).and_then(Option::as_ref);
        let (Some(p), Some(m)) = (find("path_length"), find("dynamical_mismatch")) else {
            return "Path length and dynamical mismatch are not both defined here, so they cannot be compared.".into();
        };
        let ((better, b), (worse_name, w)) = if p.spearman.abs() >= m.spearman.abs() {
            (("topological (path length)", p), ("dynamical_mismatch", m))
        } else {
            (("dynamical (mismatch)", m), ("path_length", p))
        };
        let (bi, wi) = (abs_interval(b), abs_interval(w));
        let overlap = bi[0] <= wi[1] && wi[0] <= bi[1];
        format!(
            "The {better} heuristic explains η better (|ρ| = {:.3} against {:.3} for {worse_name}){}.",
            b.spearman.abs(),
            w.spearman.abs(),
            if overlap {
                ", but their confidence intervals overlap"
            } else {
                "; their confidence intervals do not overlap"
            }
        )
    }

    /// The `count` sets whose ranks by path length and by dynamical mismatch
    /// differ most (none when either is undefined for some set, or with fewer
    /// than three sets).
    pub fn disagreements(&self, count: usize) -> Vec<Disagreement> {
        let by = |f: fn(&SetRecord) -> Option<f64>| self.sets.iter().map(f).collect::<Option<Vec<f64>>>();
        let (Some(path), Some(mismatch)) = (by(|s| s.path_length), by(|s| s.dynamical_mismatch)) else {
            return Vec::new();
        };
        if self.sets.len() <= 2 {
            return Vec::new();
        }
        let (rp, rm) = (netobs_search::ranks(&path), netobs_search::ranks(&mismatch));
        let mut order: Vec<usize> = (0..self.sets.len()).collect();
        order.sort_by(|&a, &b| (rp[b] - rm[b]).abs().total_cmp(&(rp[a] - rm[a]).abs()));
        order
            .into_iter()
            .take(count)
            .map(|set| Disagreement {
                set,
                path_length_rank: rp[set],
                mismatch_rank: rm[set],
            })
            .collect()
    }
}

/// The interval of |ρ| for a confidence interval of ρ.
fn abs_interval(c: &CorrelationRecord) -> [f64; 2] {
    let [lo, hi] = c.spearman_ci;
    let far = lo.abs().max(hi.abs());
    if lo <= 0.0 && hi >= 0.0 {
        [0.0, far]
    } else {
        [lo.abs().min(hi.abs()), far]
    }
}
