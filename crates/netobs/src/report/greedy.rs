//! A greedy search's folder: greedy.json, greedy.csv, eta_vs_count.svg and
//! report.md (the order of the additions, η after each, the heuristics' own sets
//! beside the greedy one); and the folder of several searches side by side (the
//! parts of a `run` config).

use std::fmt::Write as _;
use std::path::Path;

use super::plots::{self, CountPoint};
use super::{csv_bytes, figures, filter_settings, num, number, read_document, sensors, write_document, write_file};
use crate::error::Result;
use crate::greedy::{GreedyDocument, SetEtaRecord, StepRecord};
use crate::records::{HealthRecord, csv_number};

/// Writes the search's folder in `dir`.
pub fn write_greedy(dir: &Path, doc: &GreedyDocument) -> Result<()> {
    write_document(dir, "greedy", doc, &csv_bytes(&doc.csv_columns(), doc.csv_rows())?)?;
    let series = vec![(format!("greedy by {}", doc.config.score), curve(&doc.steps))];
    write_count_figure(dir, doc, &series)?;
    write_report(dir, doc)
}

/// eta_vs_count.svg: one η curve per series, titled by `doc`'s graph and model.
fn write_count_figure(dir: &Path, doc: &GreedyDocument, series: &[(String, Vec<CountPoint>)]) -> Result<()> {
    let title = format!(
        "{} ({}): η against the number of sensors",
        doc.graph.spec, doc.config.model.dynamics
    );
    write_file(
        &dir.join("eta_vs_count.svg"),
        plots::eta_vs_count(&title, series)?.as_bytes(),
    )
}

impl GreedyDocument {
    /// greedy.csv's columns: one row per step, then one per heuristic's set.
    pub fn csv_columns(&self) -> Vec<&'static str> {
        vec![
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
            "skipped",
            "path_length",
            HealthRecord::column(&self.config.filter.filter),
        ]
    }

    /// greedy.csv's rows, cells as [`Self::csv_columns`] names them.
    pub fn csv_rows(&self) -> Vec<Vec<String>> {
        let join = |v: &[usize]| v.iter().map(usize::to_string).collect::<Vec<_>>().join(" ");
        let steps = self.steps.iter().map(|s| {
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
                s.skipped.to_string(),
                csv_number(s.path_length),
                csv_number(s.health.value()),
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
                "0".to_string(),
                csv_number(r.path_length),
                csv_number(r.health.value()),
            ]
        };
        steps
            .chain([
                heuristic("path_length", &self.comparison.path_length),
                heuristic("closeness", &self.comparison.closeness),
            ])
            .collect()
    }

    /// The steps at which η rose (1-based step numbers).
    pub fn eta_rises(&self) -> Vec<usize> {
        self.steps
            .windows(2)
            .filter(|w| matches!((w[0].eta, w[1].eta), (Some(a), Some(b)) if b > a))
            .map(|w| w[1].step)
            .collect()
    }

    /// The heuristics' own sets, as reports name them.
    pub fn heuristic_sets(&self) -> [(&'static str, &SetEtaRecord); 2] {
        [
            ("greedy p-median (path length)", &self.comparison.path_length),
            ("top-k closeness", &self.comparison.closeness),
        ]
    }

    /// The greedy set against each heuristic's: which has the lower η and
    /// whether their interquartile ranges overlap, one line per heuristic.
    pub fn verdicts(&self) -> Vec<String> {
        let greedy = self.steps.last().map(|s| (s.eta, s.eta_q1, s.eta_q3));
        self.heuristic_sets()
            .iter()
            .map(|(name, h)| {
                let iqr = |(eta, q1, q3): (Option<f64>, Option<f64>, Option<f64>)| Some((eta?, q1?, q3?));
                match (greedy.and_then(iqr), iqr((h.eta, h.eta_q1, h.eta_q3))) {
                    (Some(g), Some(h)) => {
                        let overlap = g.1 <= h.2 && h.1 <= g.2;
                        format!(
                            "- against {name}: η {:.5} vs {:.5} ({}){}",
                            g.0,
                            h.0,
                            if g.0 < h.0 { "greedy lower" } else { "greedy not lower" },
                            if overlap {
                                "; the interquartile ranges overlap, η does not tell them apart"
                            } else {
                                "; the interquartile ranges do not overlap"
                            }
                        )
                    }
                    _ => format!("- against {name}: η undefined (diverged runs)"),
                }
            })
            .collect()
    }
}

/// Writes DIR/report.md for the search `doc`.
pub(super) fn write_report(dir: &Path, doc: &GreedyDocument) -> Result<()> {
    let c = &doc.config;
    let mut md = String::new();
    let shortlist = match c.shortlist {
        Some(m) => format!(" · each step scored the {m} nodes that lower the total path length most"),
        None => " · each step scored every unused node".into(),
    };
    let _ = writeln!(
        md,
        "# Greedy sensor placement on {} ({}, {} nodes), k = {}\n\nscore {} · {}{shortlist} · sensor-search {}\n",
        doc.graph.spec,
        c.model.dynamics,
        doc.graph.nodes,
        c.k,
        c.score,
        filter_settings(&c.model, &c.filter),
        doc.version,
    );
    let _ = writeln!(
        md,
        "## The order of the additions\n\n\
         | step | added | sensors | η | IQR | value | candidates | runs spent | path length |\n\
         |---|---|---|---|---|---|---|---|---|"
    );
    for s in &doc.steps {
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | [{}, {}] | {} | {} | {} | {} |",
            s.step,
            s.added,
            sensors(&s.sensors, None),
            num(s.eta),
            num(s.eta_q1),
            num(s.eta_q3),
            num(s.value),
            s.candidates,
            s.runs_spent,
            number(s.path_length),
        );
    }
    let rises: Vec<String> = doc.eta_rises().iter().map(usize::to_string).collect();
    let why = if c.filter.filter == "enkf" {
        "with this ensemble an extra measurement can cost more (sampling error in the gain, spurious \
         long-range correlations where the update is global) than it tells; localisation, more members or \
         runs would show whether it is real"
    } else {
        "with these particles an extra measurement can cost more (sharper likelihood, faster weight \
         degeneracy) than it tells; more particles or runs would show whether it is real"
    };
    let _ = if rises.is_empty() {
        writeln!(md, "\nEvery addition lowered η.\n")
    } else {
        writeln!(md, "\nη rose at step {}: {why}.\n", rises.join(", "))
    };
    let _ = writeln!(
        md,
        "## The heuristics' own sets (same runs, common random numbers)\n\n\
         | method | sensors | η | IQR | path length |\n|---|---|---|---|---|"
    );
    let row = |md: &mut String, name: &str, ids: &[usize], eta: [Option<f64>; 3], path: Option<f64>| {
        let _ = writeln!(
            md,
            "| {name} | {} | {} | [{}, {}] | {} |",
            sensors(ids, None),
            num(eta[0]),
            num(eta[1]),
            num(eta[2]),
            number(path),
        );
    };
    match doc.steps.last() {
        Some(s) => row(
            &mut md,
            "greedy (η)",
            &s.sensors,
            [s.eta, s.eta_q1, s.eta_q3],
            s.path_length,
        ),
        None => row(&mut md, "greedy (η)", &[], [None; 3], None),
    }
    for (name, h) in doc.heuristic_sets() {
        row(&mut md, name, &h.sensors, [h.eta, h.eta_q1, h.eta_q3], h.path_length);
    }
    let _ = writeln!(md, "\n{}\n", doc.verdicts().join("\n"));
    figures(dir, &mut md);
    write_file(&dir.join("report.md"), md.as_bytes())
}

/// η with its quartiles against the number of sensors, one point per step
/// whose η is defined.
fn curve(steps: &[StepRecord]) -> Vec<CountPoint> {
    steps
        .iter()
        .filter_map(|s| Some((s.sensors.len(), s.eta?, s.eta_q1?, s.eta_q3?)))
        .collect()
}

/// The greedy searches in `dir`'s subdirectories (`PART/greedy.json`), by name.
pub fn greedy_parts(dir: &Path) -> Result<Vec<(String, GreedyDocument)>> {
    let mut parts = Vec::new();
    let Ok(entries) = std::fs::read_dir(dir) else {
        return Ok(parts);
    };
    for entry in entries.flatten() {
        let path = entry.path().join("greedy.json");
        if let (true, Ok(name)) = (path.is_file(), entry.file_name().into_string()) {
            parts.push((name, read_document(&path, "greedy")?));
        }
    }
    parts.sort_by(|a, b| a.0.cmp(&b.0));
    Ok(parts)
}

/// When `dir` holds two or more greedy searches in its subdirectories, writes
/// their side-by-side report.md and eta_vs_count.svg.
pub fn write_greedy_parts(dir: &Path) -> Result<()> {
    let parts = greedy_parts(dir)?;
    if parts.len() >= 2 {
        write_parts_report(dir, &parts)?;
    }
    Ok(())
}

/// report.md and eta_vs_count.svg of several greedy searches side by side (in
/// the order of their names): the node added, η and the filter's health after
/// each step, columns per search, and one curve per search.
pub(super) fn write_parts_report(dir: &Path, parts: &[(String, GreedyDocument)]) -> Result<()> {
    let Some((_, first)) = parts.first() else {
        return Ok(());
    };
    let series: Vec<(String, Vec<CountPoint>)> = parts
        .iter()
        .map(|(name, doc)| (name.clone(), curve(&doc.steps)))
        .collect();
    write_count_figure(dir, first, &series)?;

    let mut md = String::new();
    let _ = writeln!(
        md,
        "# Greedy searches on {} ({}, {} nodes), side by side\n",
        first.graph.spec, first.config.model.dynamics, first.graph.nodes,
    );
    for (name, doc) in parts {
        let c = &doc.config;
        let _ = writeln!(
            md,
            "- **{name}** ([report]({name}/report.md)): score {} · {} · k = {}",
            c.score,
            filter_settings(&c.model, &c.filter),
            c.k
        );
    }
    let health = |h: &HealthRecord| match (h.ess_fraction, h.spread_ratio) {
        (Some(ess), _) => format!("N_eff/N_p {ess:.3}"),
        (None, Some(ratio)) => format!("spread/error {ratio:.2}"),
        (None, None) => "-".into(),
    };
    let _ = write!(md, "\n| k |");
    for (name, _) in parts {
        let _ = write!(md, " {name}: added | {name}: η | {name}: IQR | {name}: health |");
    }
    let _ = write!(md, "\n|---|");
    for _ in parts {
        let _ = write!(md, "---|---|---|---|");
    }
    let _ = writeln!(md);
    let longest = parts.iter().map(|(_, d)| d.steps.len()).max().unwrap_or(0);
    for i in 0..longest {
        let _ = write!(md, "| {} |", i + 1);
        for (_, doc) in parts {
            match doc.steps.get(i) {
                Some(s) => {
                    let _ = write!(
                        md,
                        " {} | {} | [{}, {}] | {} |",
                        s.added,
                        num(s.eta),
                        num(s.eta_q1),
                        num(s.eta_q3),
                        health(&s.health)
                    );
                }
                None => md.push_str(" | | | |"),
            }
        }
        let _ = writeln!(md);
    }
    let model = |doc: &GreedyDocument| {
        let m = &doc.config.model;
        (
            m.graph.clone(),
            m.dynamics.clone(),
            m.coupling,
            m.omega.clone(),
            m.horizon,
            m.dt,
            m.seed,
            doc.config.filter.sigma_v,
            doc.config.filter.measure.clone(),
        )
    };
    if parts.iter().all(|(_, doc)| model(doc) == model(first)) {
        let _ = writeln!(
            md,
            "\nThe searches share the model, the seed and so the truth and the measurement noise of every run; \
             each chose its own sensors."
        );
    }
    figures(dir, &mut md);
    write_file(&dir.join("report.md"), md.as_bytes())
}
