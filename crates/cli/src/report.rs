//! `sensor-search report DIR`: report.md from a ranking's result.json — the
//! ranking, the correlations of η with every measure, which conjecture explains η
//! better, and the sets on which the topological and the dynamical heuristic
//! disagree most — or from a greedy search's greedy.json — the order of the
//! additions, η after each, and the heuristics' own sets beside the greedy one.
//! `rank --out DIR` and `greedy --out DIR` write it too. A directory whose
//! subdirectories are greedy searches (the parts of a `run` config) gets one
//! report and one η-against-k figure of them all, which `run` writes too.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use clap::Args;
use serde_json::Value;

use crate::output;
use crate::plots::{self, CountPoint};
use crate::setup::{input_error, shown};

#[derive(Debug, Clone, Args)]
pub struct ReportArgs {
    /// A results directory written by `rank --out` (result.json) or `greedy --out` (greedy.json),
    /// or one whose subdirectories are greedy searches (the parts of a `run` config).
    pub dir: PathBuf,
}

pub fn run(args: &ReportArgs) -> Result<()> {
    let dir = shown(&args.dir.display().to_string());
    if !args.dir.exists() {
        return Err(input_error(format!(
            "`{dir}` does not exist (give the --out directory of a ranking)"
        )));
    }
    if !args.dir.is_dir() {
        return Err(input_error(format!(
            "`{dir}` is not a directory (give the --out directory of a ranking)"
        )));
    }
    let greedy = args.dir.join("greedy.json");
    if !args.dir.join("result.json").exists() && greedy.is_file() {
        let shown_path = shown(&greedy.display().to_string());
        let doc = read_json(&greedy, &shown_path)?;
        if !doc["steps"].is_array() || !doc["comparison"].is_object() {
            return Err(input_error(format!(
                "`{shown_path}` has no `steps` and `comparison`: not a greedy result of this version"
            )));
        }
        return write_greedy(&args.dir, &doc);
    }
    let path = args.dir.join("result.json");
    let shown_path = shown(&path.display().to_string());
    if !path.exists() {
        let parts = greedy_parts(&args.dir)?;
        if parts.len() >= 2 {
            return write_greedy_parts(&args.dir, &parts);
        }
        return Err(input_error(format!(
            "`{shown_path}` does not exist: is `{dir}` the --out directory of a ranking?"
        )));
    }
    let doc = read_json(&path, &shown_path)?;
    check_schema(&doc, &shown_path)?;
    write(&args.dir, &doc)
}

/// The JSON document at `path` (`shown` is its name as messages quote it).
fn read_json(path: &Path, shown: &str) -> Result<Value> {
    let text = std::fs::read(path).with_context(|| format!("cannot read `{shown}`"))?;
    serde_json::from_slice(&text).map_err(|e| input_error(format!("`{shown}` is not JSON: {e}")))
}

/// The fields `write` reads, so that a result.json of another version or of
/// another program is refused instead of becoming a report of `-` and `?`.
fn check_schema(doc: &Value, path: &str) -> Result<()> {
    let Some(sets) = doc["sets"].as_array() else {
        return Ok(()); // `write` says that this is no rank result
    };
    let ours = env!("CARGO_PKG_VERSION");
    let written_by = match doc["version"].as_str() {
        Some(v) => format!("sensor-search {}", shown(v)),
        None => "a program that records no `version`".into(),
    };
    let refuse = |missing: String| {
        input_error(format!(
            "`{path}` was written by {written_by} in another format ({missing}); this is sensor-search {ours}: \
             rerun the ranking to report on it"
        ))
    };
    if !doc["version"].is_string() {
        return Err(refuse("no `version`".into()));
    }
    for key in ["config", "graph"] {
        if !doc[key].is_object() {
            return Err(refuse(format!("no `{key}` object")));
        }
    }
    for key in ["k", "dynamics", "runs"] {
        if doc["config"].get(key).is_none() {
            return Err(refuse(format!("no `config.{key}`")));
        }
    }
    if !doc["graph"]["spec"].is_string() {
        return Err(refuse("no `graph.spec`".into()));
    }
    for (i, set) in sets.iter().enumerate() {
        for key in ["rank", "sensors", "eta", "eta_q1", "eta_q3", "runs"] {
            if set.get(key).is_none() {
                return Err(refuse(format!("set {} has no `{key}`", i + 1)));
            }
        }
        if !set["sensors"].is_array() {
            return Err(refuse(format!("set {} has no `sensors` list", i + 1)));
        }
    }
    Ok(())
}

/// Writes DIR/report.md for the ranking document `doc`.
pub fn write(dir: &Path, doc: &Value) -> Result<()> {
    let sets = doc["sets"]
        .as_array()
        .ok_or_else(|| input_error("result.json has no `sets`: is it a rank result?"))?;
    let c = &doc["config"];
    let mut md = String::new();
    let _ = writeln!(
        md,
        "# Sensor sets of {} ({}), k = {}\n\n{} sets ranked by {} · {} · sensor-search {}\n",
        doc["graph"]["spec"].as_str().unwrap_or("?"),
        c["dynamics"].as_str().unwrap_or("?"),
        text(&c["k"]),
        sets.len(),
        text(&c["score"]),
        filter_settings(c),
        text(&doc["version"]),
    );
    let _ = writeln!(
        md,
        "## Best sets\n\n| rank | sensors | η | η 95% CI | η / best η [95% CI] | IQR (the study's) | runs | path length | mismatch |\n|---|---|---|---|---|---|---|---|---|"
    );
    for s in sets.iter().take(10) {
        let vs_best = if s["ratio_to_best"].is_null() {
            "-".to_string()
        } else {
            let like = if s["indistinguishable_from_best"].as_bool() == Some(true) {
                " ≈ best"
            } else {
                ""
            };
            format!(
                "{:.3} [{:.3}, {:.3}]{like}",
                s["ratio_to_best"].as_f64().unwrap_or(f64::NAN),
                s["ratio_to_best_ci"][0].as_f64().unwrap_or(f64::NAN),
                s["ratio_to_best_ci"][1].as_f64().unwrap_or(f64::NAN)
            )
        };
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {vs_best} | [{}, {}] | {} | {} | {} |",
            text(&s["rank"]),
            sensors(s),
            num(&s["eta"]),
            interval(&s["eta_ci"]),
            num(&s["eta_q1"]),
            num(&s["eta_q3"]),
            text(&s["runs"]),
            text(&s["path_length"]),
            num(&s["dynamical_mismatch"]),
        );
    }
    let iqr_ties = sets.iter().filter(|s| s["tie_group"].as_u64() == Some(1)).count();
    let paired = sets
        .iter()
        .filter(|s| s["indistinguishable_from_best"].as_bool() == Some(true))
        .count();
    let compared = sets.iter().any(|s| s["indistinguishable_from_best"].is_boolean());
    let _ = if compared {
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
    let mut defined: Vec<(&str, f64, [f64; 2])> = Vec::new();
    if let Some(corr) = doc["correlations"].as_object() {
        for (name, v) in corr {
            if v.is_null() {
                continue;
            }
            let ci = |k: &str| [v[k][0].as_f64().unwrap_or(0.0), v[k][1].as_f64().unwrap_or(0.0)];
            let rho = v["spearman"].as_f64().unwrap_or(0.0);
            let (sci, kci) = (ci("spearman_ci"), ci("kendall_ci"));
            let _ = writeln!(
                md,
                "| {name} | {rho:.3} [{:.3}, {:.3}] | {:.3} [{:.3}, {:.3}] |",
                sci[0],
                sci[1],
                v["kendall"].as_f64().unwrap_or(0.0),
                kci[0],
                kci[1]
            );
            defined.push((name, rho, sci));
        }
    }
    let find = |n: &str| defined.iter().find(|d| d.0 == n).copied();
    let verdict = match (find("path_length"), find("dynamical_mismatch")) {
        (Some(p), Some(m)) => {
            let (better, worse) = if p.1.abs() >= m.1.abs() { (p, m) } else { (m, p) };
            let (b, w) = (abs_interval(better.2), abs_interval(worse.2));
            let overlap = b[0] <= w[1] && w[0] <= b[1];
            format!(
                "The {} heuristic explains η better (|ρ| = {:.3} against {:.3} for {}){}.",
                if better.0 == "path_length" {
                    "topological (path length)"
                } else {
                    "dynamical (mismatch)"
                },
                better.1.abs(),
                worse.1.abs(),
                worse.0,
                if overlap {
                    ", but their confidence intervals overlap"
                } else {
                    "; their confidence intervals do not overlap"
                }
            )
        }
        _ => "Path length and dynamical mismatch are not both defined here, so they cannot be compared.".into(),
    };
    let _ = writeln!(md, "\n{verdict}\n");

    let _ = writeln!(md, "## Where the topological and the dynamical heuristic disagree\n");
    let by = |key: &str| -> Vec<Option<f64>> { sets.iter().map(|s| s[key].as_f64()).collect() };
    let (path, mismatch) = (by("path_length"), by("dynamical_mismatch"));
    if path.iter().chain(&mismatch).all(Option::is_some) && sets.len() > 2 {
        let rank_of =
            |v: &[Option<f64>]| netobs::engine::ranks(&v.iter().map(|x| x.unwrap_or(0.0)).collect::<Vec<_>>());
        let (rp, rm) = (rank_of(&path), rank_of(&mismatch));
        let mut order: Vec<usize> = (0..sets.len()).collect();
        order.sort_by(|&a, &b| (rp[b] - rm[b]).abs().total_cmp(&(rp[a] - rm[a]).abs()));
        let _ = writeln!(
            md,
            "Sets ranked very differently by the two heuristics (rank 1 = best by that heuristic), and where η puts them:\n\n\
             | sensors | path-length rank | mismatch rank | η rank | η |\n|---|---|---|---|---|"
        );
        for &i in order.iter().take(5) {
            let _ = writeln!(
                md,
                "| {} | {} | {} | {} | {} |",
                sensors(&sets[i]),
                rp[i],
                rm[i],
                text(&sets[i]["rank"]),
                num(&sets[i]["eta"])
            );
        }
    } else {
        let _ = writeln!(
            md,
            "Not available: the model has no node parameter or some node reaches no sensor."
        );
    }

    figures(dir, &mut md);
    output::write_to(&dir.join("report.md"), md.as_bytes())
}

/// Writes DIR/report.md for the greedy document `doc` (greedy.json).
pub fn write_greedy(dir: &Path, doc: &Value) -> Result<()> {
    let c = &doc["config"];
    let steps = doc["steps"].as_array().map_or(&[][..], Vec::as_slice);
    let mut md = String::new();
    let shortlist = match c["shortlist"].as_u64() {
        Some(m) => format!(" · each step scored the {m} nodes that lower the total path length most"),
        None => " · each step scored every unused node".into(),
    };
    let _ = writeln!(
        md,
        "# Greedy sensor placement on {} ({}, {} nodes), k = {}\n\nscore {} · {}{shortlist} · sensor-search {}\n",
        text(&doc["graph"]["spec"]),
        text(&c["dynamics"]),
        text(&doc["graph"]["nodes"]),
        text(&c["k"]),
        text(&c["score"]),
        filter_settings(c),
        text(&doc["version"]),
    );
    let _ = writeln!(
        md,
        "## The order of the additions\n\n\
         | step | added | sensors | η | IQR | value | candidates | runs spent | path length |\n\
         |---|---|---|---|---|---|---|---|---|"
    );
    for s in steps {
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | [{}, {}] | {} | {} | {} | {} |",
            text(&s["step"]),
            text(&s["added"]),
            sensors(s),
            num(&s["eta"]),
            num(&s["eta_q1"]),
            num(&s["eta_q3"]),
            num(&s["value"]),
            text(&s["candidates"]),
            text(&s["runs_spent"]),
            text(&s["path_length"]),
        );
    }
    let etas: Vec<Option<f64>> = steps.iter().map(|s| s["eta"].as_f64()).collect();
    let worse: Vec<String> = etas
        .windows(2)
        .zip(steps.iter().skip(1))
        .filter(|(w, _)| matches!((w[0], w[1]), (Some(a), Some(b)) if b > a))
        .map(|(_, s)| text(&s["step"]))
        .collect();
    let why = if c["filter"].as_str() == Some("enkf") {
        "with this ensemble an extra measurement can cost more (sampling error in the gain, spurious \
         long-range correlations where the update is global) than it tells; localisation, more members or \
         runs would show whether it is real"
    } else {
        "with these particles an extra measurement can cost more (sharper likelihood, faster weight \
         degeneracy) than it tells; more particles or runs would show whether it is real"
    };
    let _ = if worse.is_empty() {
        writeln!(md, "\nEvery addition lowered η.\n")
    } else {
        writeln!(md, "\nη rose at step {}: {why}.\n", worse.join(", "))
    };
    let _ = writeln!(
        md,
        "## The heuristics' own sets (same runs, common random numbers)\n\n\
         | method | sensors | η | IQR | path length |\n|---|---|---|---|---|"
    );
    let greedy_set = steps.last().cloned().unwrap_or(Value::Null);
    let rows = [
        ("greedy (η)", &greedy_set),
        ("greedy p-median (path length)", &doc["comparison"]["path_length"]),
        ("top-k closeness", &doc["comparison"]["closeness"]),
    ];
    for (name, s) in rows {
        let _ = writeln!(
            md,
            "| {name} | {} | {} | [{}, {}] | {} |",
            sensors(s),
            num(&s["eta"]),
            num(&s["eta_q1"]),
            num(&s["eta_q3"]),
            text(&s["path_length"]),
        );
    }
    let iqr = |s: &Value| Some((s["eta"].as_f64()?, s["eta_q1"].as_f64()?, s["eta_q3"].as_f64()?));
    let verdicts: Vec<String> = rows[1..]
        .iter()
        .map(|(name, s)| match (iqr(&greedy_set), iqr(s)) {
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
        })
        .collect();
    let _ = writeln!(md, "\n{}\n", verdicts.join("\n"));
    figures(dir, &mut md);
    output::write_to(&dir.join("report.md"), md.as_bytes())
}

/// η with its quartiles against the number of sensors, one point per greedy step
/// whose η is defined (a greedy.json's `steps`).
pub fn greedy_curve(steps: &[Value]) -> Vec<CountPoint> {
    steps
        .iter()
        .filter_map(|s| {
            let k = s["sensors"].as_array()?.len();
            Some((k, s["eta"].as_f64()?, s["eta_q1"].as_f64()?, s["eta_q3"].as_f64()?))
        })
        .collect()
}

/// The greedy searches in `dir`'s subdirectories (`PART/greedy.json`), by name.
pub fn greedy_parts(dir: &Path) -> Result<Vec<(String, Value)>> {
    let mut parts = Vec::new();
    let Ok(entries) = std::fs::read_dir(dir) else {
        return Ok(parts);
    };
    for entry in entries.flatten() {
        let path = entry.path().join("greedy.json");
        if let (true, Ok(name)) = (path.is_file(), entry.file_name().into_string()) {
            let doc = read_json(&path, &shown(&path.display().to_string()))?;
            if doc["steps"].is_array() {
                parts.push((name, doc));
            }
        }
    }
    parts.sort_by(|a, b| a.0.cmp(&b.0));
    Ok(parts)
}

/// report.md and eta_vs_count.svg of several greedy searches side by side (in
/// the order of their names): the node added, η and the filter's health after
/// each step, columns per search, and one curve per search.
pub fn write_greedy_parts(dir: &Path, parts: &[(String, Value)]) -> Result<()> {
    let Some((_, first)) = parts.first() else {
        return Ok(());
    };
    let steps: Vec<&[Value]> = parts
        .iter()
        .map(|(_, doc)| doc["steps"].as_array().map_or(&[][..], Vec::as_slice))
        .collect();
    let series: Vec<(String, Vec<CountPoint>)> = parts
        .iter()
        .zip(&steps)
        .map(|((name, _), steps)| (name.clone(), greedy_curve(steps)))
        .collect();
    let title = format!(
        "{} ({}): η against the number of sensors",
        text(&first["graph"]["spec"]),
        text(&first["config"]["dynamics"])
    );
    output::write_to(
        &dir.join("eta_vs_count.svg"),
        plots::eta_vs_count(&title, &series)?.as_bytes(),
    )?;

    let mut md = String::new();
    let _ = writeln!(
        md,
        "# Greedy searches on {} ({}, {} nodes), side by side\n",
        text(&first["graph"]["spec"]),
        text(&first["config"]["dynamics"]),
        text(&first["graph"]["nodes"]),
    );
    for (name, doc) in parts {
        let c = &doc["config"];
        let _ = writeln!(
            md,
            "- **{name}** ([report]({name}/report.md)): score {} · {} · k = {}",
            text(&c["score"]),
            filter_settings(c),
            text(&c["k"])
        );
    }
    let health = |s: &Value| match (s["ess_fraction"].as_f64(), s["spread_ratio"].as_f64()) {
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
    let longest = steps.iter().map(|s| s.len()).max().unwrap_or(0);
    for i in 0..longest {
        let _ = write!(md, "| {} |", i + 1);
        for steps in &steps {
            match steps.get(i) {
                Some(s) => {
                    let _ = write!(
                        md,
                        " {} | {} | [{}, {}] | {} |",
                        text(&s["added"]),
                        num(&s["eta"]),
                        num(&s["eta_q1"]),
                        num(&s["eta_q3"]),
                        health(s)
                    );
                }
                None => md.push_str(" | | | |"),
            }
        }
        let _ = writeln!(md);
    }
    let model = |doc: &Value| {
        let c = &doc["config"];
        [
            "graph", "dynamics", "coupling", "omega", "horizon", "dt", "seed", "sigma_v", "measure",
        ]
        .map(|key| c[key].clone())
    };
    if parts.iter().all(|(_, doc)| model(doc) == model(first)) {
        let _ = writeln!(
            md,
            "\nThe searches share the model, the seed and so the truth and the measurement noise of every run; \
             each chose its own sensors."
        );
    }
    figures(dir, &mut md);
    output::write_to(&dir.join("report.md"), md.as_bytes())
}

/// `500 particles · up to 100 runs · horizon 500 s · seed 0` from a `config` record
/// (`500 f32 particles` at f32; records from before `precision` existed are f64;
/// an EnKF's localisation and inflation follow its members).
fn filter_settings(c: &Value) -> String {
    let ensemble = match (&c["localize"], &c["inflation"]) {
        (Value::Null, Value::Null) => String::new(),
        (Value::Null, inflation) => format!(" (global, inflation {})", text(inflation)),
        (localize, inflation) => format!(
            " (localised over {} hops, inflation {})",
            text(localize),
            text(inflation)
        ),
    };
    format!(
        "{}{ensemble} · up to {} runs · horizon {} s · seed {}",
        output::particles(
            text(&c["particles"]),
            c["precision"].as_str().unwrap_or("f64"),
            c["filter"].as_str().unwrap_or("pf"),
        ),
        text(&c["runs"]),
        text(&c["horizon"]),
        text(&c["seed"])
    )
}

/// A "Figures" section linking every SVG in `dir`.
fn figures(dir: &Path, md: &mut String) {
    let plots: Vec<String> = std::fs::read_dir(dir)
        .map(|entries| {
            let mut names: Vec<String> = entries
                .filter_map(|e| e.ok()?.file_name().into_string().ok())
                .filter(|n| n.ends_with(".svg"))
                .collect();
            names.sort();
            names
        })
        .unwrap_or_default();
    if !plots.is_empty() {
        let _ = writeln!(md, "\n## Figures\n");
        for p in plots {
            let _ = writeln!(md, "- [{p}]({p})");
        }
    }
}

/// The interval of |ρ| for a confidence interval of ρ.
fn abs_interval([lo, hi]: [f64; 2]) -> [f64; 2] {
    let far = lo.abs().max(hi.abs());
    if lo <= 0.0 && hi >= 0.0 {
        [0.0, far]
    } else {
        [lo.abs().min(hi.abs()), far]
    }
}

fn text(v: &Value) -> String {
    match v {
        Value::String(s) => s.clone(),
        Value::Null => "-".into(),
        other => other.to_string(),
    }
}

/// A `[lo, hi]` pair, or `-`.
fn interval(v: &Value) -> String {
    match (v[0].as_f64(), v[1].as_f64()) {
        (Some(lo), Some(hi)) => format!("[{lo:.5}, {hi:.5}]"),
        _ => "-".into(),
    }
}

fn num(v: &Value) -> String {
    v.as_f64().map_or_else(|| "-".into(), |x| format!("{x:.5}"))
}

fn sensors(s: &Value) -> String {
    let ids: Vec<String> = s["sensors"]
        .as_array()
        .map(|a| a.iter().map(text).collect())
        .unwrap_or_default();
    format!("{{{}}}", ids.join(", "))
}
