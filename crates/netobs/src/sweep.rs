//! Is a conjecture true beyond one draw? The same experiment repeated over
//! independent draws, with the spread of its answer.
//!
//! Draw d (1-based) runs with seed `seed + d − 1`: random frequencies
//! (`omega = "random"`), the truth's start and every noise are drawn afresh;
//! with [`Vary::Graph`] the graph is drawn too, family spec `er:15:0.3`
//! becoming `er:15:0.3:d`. A *ranking sweep* ranks every set of size k in each
//! draw and records Spearman's ρ of η with each heuristic and the partial ρ of
//! η with the dynamical mismatch given the path length (does the mismatch
//! explain anything the path length does not?). An *intervention sweep*
//! evaluates one set before and after a change of settings in each draw and
//! records the ratio η(after)/η(before), paired within the draw by common
//! random numbers. Each statistic is summarised over the draws by its mean
//! with a 95 % bootstrap interval (draws resampled). Every draw journals its
//! runs in `draw-NN/` of the session's directory, so an interrupted sweep
//! resumes where it stopped; `shard = "I/N"` runs only the I-th of N slices of
//! the draws, and a directory holding every shard's `draw-NN/` resumes into
//! the whole sweep without running anything.

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::time::Instant;

use netobs_search::{DrawSummary, PartProgress, partial_spearman, summarize_draws};
use serde::{Deserialize, Serialize};

use crate::error::{Result, input, setting};
use crate::journal::{FILE, ShardRecord};
use crate::rank::{parse_shard, shard_range};
use crate::records::{Timing, VERSION};
use crate::session::Session;
use crate::settings::{EvalRequest, GraphInput, RankRequest};

/// What changes from draw to draw besides the seed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
#[serde(rename_all = "kebab-case")]
pub enum Vary {
    /// Only the seed: random ω, the truth's start, the noise.
    #[default]
    Seed,
    /// The graph too: a random family's spec without its seed (`er:15:0.3`,
    /// `ba:15:2`, `ws:15:4:0.1`) gets the draw number as its seed.
    Graph,
}

/// Draws unless told otherwise.
pub const DEFAULT_DRAWS: usize = 20;

/// Rankings over independent draws.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SweepRequest {
    /// The ranking each draw runs (its seed is the first draw's).
    pub rank: RankRequest,
    pub draws: usize,
    pub vary: Vary,
    /// Run only slice I of N (`I/N`) of the draws.
    pub shard: Option<String>,
}

impl Default for SweepRequest {
    fn default() -> Self {
        SweepRequest {
            rank: RankRequest::default(),
            draws: DEFAULT_DRAWS,
            vary: Vary::Seed,
            shard: None,
        }
    }
}

/// One set before and after a change of settings, over independent draws.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct InterventionRequest {
    /// The set and settings before the change (its seed is the first draw's).
    pub eval: EvalRequest,
    /// The change: settings by name (`sensors`, `omega`, `coupling`, …) with
    /// their new values.
    pub against: Change,
    pub draws: usize,
    pub vary: Vary,
    /// Bootstrap replicates for the intervals over draws.
    pub bootstrap: usize,
    /// Run only slice I of N (`I/N`) of the draws.
    pub shard: Option<String>,
}

impl Default for InterventionRequest {
    fn default() -> Self {
        InterventionRequest {
            eval: EvalRequest::default(),
            against: BTreeMap::new(),
            draws: DEFAULT_DRAWS,
            vary: Vary::Seed,
            bootstrap: RankRequest::default().bootstrap,
            shard: None,
        }
    }
}

/// A statistic over the draws.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct SummaryRecord {
    pub n: usize,
    pub mean: f64,
    pub mean_ci: [f64; 2],
    pub median: f64,
    pub q1: f64,
    pub q3: f64,
    /// Draws where the statistic is above zero.
    pub positive: usize,
}

impl From<DrawSummary> for SummaryRecord {
    fn from(s: DrawSummary) -> Self {
        SummaryRecord {
            n: s.n,
            mean: s.mean,
            mean_ci: [s.mean_ci.0, s.mean_ci.1],
            median: s.median,
            q1: s.q1,
            q3: s.q3,
            positive: s.positive,
        }
    }
}

/// One draw of a ranking sweep.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct RankDrawRecord {
    pub draw: usize,
    pub seed: u64,
    pub graph: String,
    pub sets: usize,
    /// Filter runs spent.
    pub runs: usize,
    pub best: Vec<usize>,
    pub best_eta: Option<f64>,
    /// Sets indistinguishable from the best (paired bootstrap, 95 %).
    pub indistinguishable_from_best: usize,
    /// Spearman's ρ of η with each heuristic (`None` where undefined).
    pub spearman: BTreeMap<String, Option<f64>>,
    /// Partial Spearman ρ of η with the dynamical mismatch given the path length.
    pub partial_mismatch_given_path_length: Option<f64>,
}

/// The result document of a ranking sweep (`sweep.json`).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct SweepDocument {
    pub config: SweepConfig,
    pub draws: Vec<RankDrawRecord>,
    /// Per statistic (`spearman_<measure>`, `partial_mismatch_given_path_length`).
    pub summary: BTreeMap<String, Option<SummaryRecord>>,
    /// What the summary says, one sentence per conjecture.
    pub verdicts: Vec<String>,
    pub version: String,
    pub timing: Timing,
}

/// What a sweep ran: the request and the first draw's settings as recorded.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct SweepConfig {
    pub draws: usize,
    pub vary: Vary,
    /// The slice of the draws run, when sharded.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub shard: Option<ShardRecord>,
    /// The graph spec (a family's without its seed under [`Vary::Graph`]).
    pub graph: String,
    pub first_draw: serde_json::Value,
}

/// One draw of an intervention sweep.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct InterventionDrawRecord {
    pub draw: usize,
    pub seed: u64,
    pub graph: String,
    pub eta_before: Option<f64>,
    pub eta_after: Option<f64>,
    /// η(after)/η(before).
    pub ratio: Option<f64>,
}

/// The result document of an intervention sweep (`sweep.json`).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct InterventionDocument {
    pub config: SweepConfig,
    /// The set evaluated before the change.
    pub sensors: String,
    /// The change as applied (a number given to a text setting becomes text).
    pub against: Change,
    pub draws: Vec<InterventionDrawRecord>,
    /// Of ln η(after)/η(before) over the draws.
    pub log_ratio: Option<SummaryRecord>,
    /// exp of the mean log ratio, the geometric-mean change, with its interval.
    pub ratio: Option<f64>,
    pub ratio_ci: Option<[f64; 2]>,
    pub verdicts: Vec<String>,
    pub version: String,
    pub timing: Timing,
}

/// The heuristics whose ρ with η a ranking sweep records.
const HEURISTICS: [&str; 5] = ["path_length", "p_center", "dynamical_mismatch", "closeness", "degree"];

/// The information bound, whose ρ with η a sweep records where its rankings have it.
const BOUND: &str = "bound";

/// The graph and seed of draw `d` (0-based).
fn draw_of(graph: &Option<GraphInput>, seed: u64, vary: Vary, d: usize) -> Result<(Option<GraphInput>, u64, String)> {
    let seed = seed.wrapping_add(d as u64);
    let spec = match graph {
        Some(GraphInput::Spec(s)) => s.clone(),
        Some(GraphInput::Edges(edges)) if vary == Vary::Seed => edges.name.clone(),
        None if vary == Vary::Seed => String::new(),
        _ => {
            return Err(input(format!(
                "{} graph needs a random family's spec without its seed, e.g. er:15:0.3",
                setting("vary")
            )));
        }
    };
    match vary {
        Vary::Seed => Ok((graph.clone(), seed, spec)),
        Vary::Graph => {
            let drawn = format!("{spec}:{}", d + 1);
            Ok((Some(GraphInput::Spec(drawn.clone())), seed, drawn))
        }
    }
}

/// The draws to run (0-based): all, or the shard's slice.
fn draws_to_run(draws: usize, shard: Option<&str>) -> Result<(std::ops::Range<usize>, Option<ShardRecord>)> {
    match shard {
        Some(spec) => {
            let shard = parse_shard(spec, draws)?;
            Ok((shard_range(shard), Some(shard)))
        }
        None => Ok((0..draws, None)),
    }
}

fn check_draws(draws: usize, vary: Vary, graph: &Option<GraphInput>) -> Result<()> {
    if !(2..=10_000).contains(&draws) {
        return Err(input(format!(
            "{} {draws}: a sweep needs 2 to 10000 draws (default {DEFAULT_DRAWS})",
            setting("draws")
        )));
    }
    if vary == Vary::Graph {
        let (Some(GraphInput::Spec(spec)), ..) = draw_of(graph, 0, vary, 0)? else {
            unreachable!("draw_of gives a spec under Vary::Graph")
        };
        let family = spec.split(':').next().unwrap_or("");
        if !["er", "ba", "ws", "der"].contains(&family) {
            return Err(input(format!(
                "{} graph draws random graphs: give a family's spec without its seed (er:N:p, ba:N:m, ws:N:k:beta, \
                 der:N:p), not {}",
                setting("vary"),
                spec.rsplit_once(':').map_or(spec.as_str(), |(s, _)| s)
            )));
        }
        if let Err(e) = crate::setup::load_graph(&spec, &netobs_topology::ReadOptions::default()) {
            let given = spec.rsplit_once(':').map_or(spec.as_str(), |(s, _)| s);
            return Err(input(format!(
                "{} graph: `{given}` with the draw's seed appended is no graph ({e}); give a family's spec without \
                 its seed (er:N:p, ba:N:m, ws:N:k:beta, der:N:p)",
                setting("vary")
            )));
        }
    }
    Ok(())
}

/// The session of draw `d`: its journal in `draw-NN/` (resumed when the sweep
/// is and that draw had started), its progress a part of the sweep's.
fn draw_session<'a>(
    session: &Session<'a>,
    dir: &'a Option<PathBuf>,
    progress: &'a PartProgress<'a>,
    warn: &'a (dyn Fn(&str) + Sync),
) -> Session<'a> {
    Session {
        journal: dir.as_deref(),
        resume: session.resume && dir.as_ref().is_some_and(|d| d.join(FILE).is_file()),
        progress,
        warn,
        ..*session
    }
}

fn draw_dir(session: &Session<'_>, d: usize, part: Option<&str>) -> Option<PathBuf> {
    session.journal.map(|dir| {
        let draw = dir.join(format!("draw-{:02}", d + 1));
        match part {
            Some(p) => draw.join(p),
            None => draw,
        }
    })
}

/// A ranking in each draw: ρ of η with every heuristic and the partial ρ of η
/// with the mismatch given the path length, summarised over the draws.
pub fn sweep(request: &SweepRequest, session: &Session<'_>) -> Result<SweepDocument> {
    let started = Instant::now();
    check_draws(request.draws, request.vary, &request.rank.model.graph)?;
    crate::setup::check_bootstrap(request.rank.bootstrap)?;
    if request.rank.shard.is_some() {
        return Err(input(format!(
            "a sweep's {} slices its draws; the ranking of each draw is not sharded",
            setting("shard")
        )));
    }
    let (to_run, shard) = draws_to_run(request.draws, request.shard.as_deref())?;
    let mut draws = Vec::with_capacity(to_run.len());
    let mut first_draw = serde_json::Value::Null;
    let mut per_draw = 0u64;
    let mut threads = 0;
    for d in to_run.clone() {
        let (graph, seed, graph_name) = draw_of(&request.rank.model.graph, request.rank.model.seed, request.vary, d)?;
        let mut rank = request.rank.clone();
        rank.model.graph = graph;
        rank.model.seed = seed;
        let dir = draw_dir(session, d, None);
        let progress = PartProgress {
            inner: session.progress,
            before: per_draw * (d - to_run.start) as u64,
            after: per_draw * (to_run.end - d - 1) as u64,
        };
        let warn = |w: &str| (session.warn)(&format!("draw {}: {w}", d + 1));
        let outcome = crate::rank(&rank, &draw_session(session, &dir, &progress, &warn))?;
        let doc = &outcome.document;
        per_draw = (doc.sets.len() as u64).saturating_mul(doc.config.filter.runs);
        threads = doc.timing.threads;
        if d == to_run.start {
            first_draw = serde_json::to_value(&doc.config)?;
        }
        let sets = &outcome.ranking.sets;
        let triples: Vec<(f64, f64, f64)> = sets
            .iter()
            .filter_map(|s| {
                let h = &s.scored.heuristics;
                Some((s.scored.eta.eta?, h.dynamical_mismatch?, h.path_length?))
            })
            .collect();
        let column = |f: fn(&(f64, f64, f64)) -> f64| triples.iter().map(f).collect::<Vec<f64>>();
        let partial = partial_spearman(&column(|t| t.0), &column(|t| t.1), &column(|t| t.2));
        let rho_of = |name: &str| {
            outcome
                .ranking
                .correlations
                .iter()
                .find(|(n, _)| *n == name)
                .map(|(_, c)| c.as_ref().map(|c| c.spearman))
        };
        // The heuristics, and the information bound where the ranking computed it.
        let spearman = HEURISTICS
            .iter()
            .map(|&name| (name.to_string(), rho_of(name).flatten()))
            .chain(rho_of(BOUND).map(|rho| (BOUND.to_string(), rho)))
            .collect();
        draws.push(RankDrawRecord {
            draw: d + 1,
            seed,
            graph: graph_name,
            sets: sets.len(),
            runs: doc.sets.iter().map(|s| s.eta.runs).sum(),
            best: doc.sets.first().map(|s| s.eta.sensors.clone()).unwrap_or_default(),
            best_eta: doc.sets.first().and_then(|s| s.eta.eta),
            indistinguishable_from_best: doc
                .sets
                .iter()
                .filter(|s| s.indistinguishable_from_best == Some(true))
                .count(),
            spearman,
            partial_mismatch_given_path_length: partial,
        });
    }
    let (bootstrap, seed) = (request.rank.bootstrap, request.rank.model.seed);
    let mut summary = BTreeMap::new();
    for (salt, &name) in HEURISTICS.iter().enumerate() {
        let values: Vec<f64> = draws.iter().filter_map(|d| d.spearman[name]).collect();
        let s = summarize_draws(&values, bootstrap, seed, 1000 + salt as u64);
        summary.insert(format!("spearman_{name}"), s.map(SummaryRecord::from));
    }
    let partial: Vec<f64> = draws
        .iter()
        .filter_map(|d| d.partial_mismatch_given_path_length)
        .collect();
    summary.insert(
        "partial_mismatch_given_path_length".into(),
        summarize_draws(&partial, bootstrap, seed, 1000 + HEURISTICS.len() as u64).map(SummaryRecord::from),
    );
    let bounds: Vec<f64> = draws
        .iter()
        .filter_map(|d| d.spearman.get(BOUND).copied().flatten())
        .collect();
    if !bounds.is_empty() {
        let s = summarize_draws(&bounds, bootstrap, seed, 1001 + HEURISTICS.len() as u64);
        summary.insert(format!("spearman_{BOUND}"), s.map(SummaryRecord::from));
    }
    let verdicts = rank_verdicts(&summary, draws.len());
    Ok(SweepDocument {
        config: SweepConfig {
            draws: request.draws,
            vary: request.vary,
            shard,
            graph: graph_spec(&request.rank.model.graph),
            first_draw,
        },
        draws,
        summary,
        verdicts,
        version: VERSION.into(),
        timing: Timing {
            wall_seconds: started.elapsed().as_secs_f64(),
            threads,
        },
    })
}

fn graph_spec(graph: &Option<GraphInput>) -> String {
    match graph {
        Some(GraphInput::Spec(s)) => s.clone(),
        Some(GraphInput::Edges(edges)) => edges.name.clone(),
        None => String::new(),
    }
}

/// "ρ = m [lo, hi]" and whether the interval lies above, below or across 0.
fn interval_words(s: &SummaryRecord) -> (String, &'static str) {
    let text = format!("{:.3} [{:.3}, {:.3}]", s.mean, s.mean_ci[0], s.mean_ci[1]);
    let side = if s.mean_ci[0] > 0.0 {
        "above"
    } else if s.mean_ci[1] < 0.0 {
        "below"
    } else {
        "across"
    };
    (text, side)
}

fn rank_verdicts(summary: &BTreeMap<String, Option<SummaryRecord>>, draws: usize) -> Vec<String> {
    let mut verdicts = Vec::new();
    if let Some(Some(s)) = summary.get("spearman_path_length") {
        let (text, side) = interval_words(s);
        verdicts.push(match side {
            "above" => format!(
                "Path length explains η: mean ρ(η, path length) = {text} over {} of {draws} draws, positive in {}.",
                s.n, s.positive
            ),
            _ => format!(
                "Path length does not reliably explain η: mean ρ(η, path length) = {text} over {} of {draws} draws \
                 (positive in {}); the interval is not above 0.",
                s.n, s.positive
            ),
        });
    }
    if let Some(Some(s)) = summary.get("partial_mismatch_given_path_length") {
        let (text, side) = interval_words(s);
        verdicts.push(match side {
            "above" => format!(
                "The dynamical mismatch explains η beyond path length: mean partial ρ = {text} over {} draws, \
                 positive in {}.",
                s.n, s.positive
            ),
            "below" => format!(
                "Given path length, more mismatch goes with lower η: mean partial ρ = {text} over {} draws, the \
                 opposite of the conjecture.",
                s.n
            ),
            _ => format!(
                "The dynamical mismatch explains nothing path length does not: mean partial ρ = {text} over {} draws \
                 (positive in {}), an interval across 0.",
                s.n, s.positive
            ),
        });
    }
    verdicts
}

/// Settings by name with their new values.
pub type Change = BTreeMap<String, serde_json::Value>;

/// `eval` with the settings of `against` replaced (by name, in the request
/// itself, its model or its filter settings), and the change as applied.
fn changed(eval: &EvalRequest, against: &Change) -> Result<(EvalRequest, Change)> {
    let mut value = serde_json::to_value(eval)?;
    let mut applied = Change::new();
    for (name, new) in against {
        let section = ["model", "filter"].into_iter().find(|section| {
            value
                .get(*section)
                .and_then(|v| v.as_object())
                .is_some_and(|o| o.contains_key(name.as_str()))
        });
        let object = if name == "sensors" {
            value.as_object_mut()
        } else {
            section.and_then(|s| value.get_mut(s)).and_then(|v| v.as_object_mut())
        };
        let Some(object) = object else {
            return Err(input(format!(
                "{} {name}: not a setting of eval (e.g. sensors, omega, coupling, sigma_v)",
                setting("against")
            )));
        };
        // A text setting (sensors, omega) given a bare number keeps it as text.
        let text = name == "sensors" || object.get(name.as_str()).is_some_and(serde_json::Value::is_string);
        let new = match new {
            serde_json::Value::Number(n) if text => serde_json::Value::String(n.to_string()),
            _ => new.clone(),
        };
        object.insert(name.clone(), new.clone());
        applied.insert(name.clone(), new);
    }
    let request = serde_json::from_value(value).map_err(|e| input(format!("{}: {e}", setting("against"))))?;
    Ok((request, applied))
}

/// One set before and after `request.against` in each draw: the ratio
/// η(after)/η(before) over the draws, its geometric mean with a 95 % interval.
pub fn intervention(request: &InterventionRequest, session: &Session<'_>) -> Result<InterventionDocument> {
    let started = Instant::now();
    check_draws(request.draws, request.vary, &request.eval.model.graph)?;
    crate::setup::check_bootstrap(request.bootstrap)?;
    if request.against.is_empty() {
        return Err(input(format!(
            "{} is empty: name the setting that changes, e.g. sensors=4,12",
            setting("against")
        )));
    }
    let (after, against) = changed(&request.eval, &request.against)?;
    let (to_run, shard) = draws_to_run(request.draws, request.shard.as_deref())?;
    let runs = request.eval.filter.runs;
    let mut draws = Vec::with_capacity(to_run.len());
    let mut first_draw = serde_json::Value::Null;
    let mut threads = 0;
    for d in to_run.clone() {
        let (graph, seed, graph_name) = draw_of(&request.eval.model.graph, request.eval.model.seed, request.vary, d)?;
        let mut etas = [None, None];
        for (part, (name, base)) in [("before", &request.eval), ("after", &after)].into_iter().enumerate() {
            let mut eval = base.clone();
            eval.model.graph = graph.clone();
            eval.model.seed = seed;
            let dir = draw_dir(session, d, Some(name));
            let item = (2 * (d - to_run.start) + part) as u64;
            let progress = PartProgress {
                inner: session.progress,
                before: runs * item,
                after: runs * (2 * to_run.len() as u64 - item - 1),
            };
            let warn = |w: &str| (session.warn)(&format!("draw {} ({name}): {w}", d + 1));
            let evaluation = crate::evaluate(&eval, &draw_session(session, &dir, &progress, &warn))?;
            if d == to_run.start && part == 0 {
                first_draw = serde_json::to_value(&evaluation.document.config)?;
            }
            etas[part] = evaluation.document.eta.eta;
            threads = evaluation.document.timing.threads;
        }
        let ratio = match etas {
            [Some(a), Some(b)] if a > 0.0 => Some(b / a),
            _ => None,
        };
        draws.push(InterventionDrawRecord {
            draw: d + 1,
            seed,
            graph: graph_name,
            eta_before: etas[0],
            eta_after: etas[1],
            ratio,
        });
    }
    let logs: Vec<f64> = draws.iter().filter_map(|d| d.ratio.map(f64::ln)).collect();
    let log_ratio = summarize_draws(&logs, request.bootstrap, request.eval.model.seed, 2000).map(SummaryRecord::from);
    let changes: Vec<String> = against
        .iter()
        .map(|(k, v)| match v {
            serde_json::Value::String(text) => format!("{k} = {text}"),
            v => format!("{k} = {v}"),
        })
        .collect();
    let verdicts = log_ratio
        .iter()
        .map(|s| {
            let (lo, mid, hi) = (s.mean_ci[0].exp(), s.mean.exp(), s.mean_ci[1].exp());
            let change = |r: f64| format!("{:+.1} %", 100.0 * (r - 1.0));
            let lower = logs.iter().filter(|&&l| l < 0.0).count();
            let side = if hi < 1.0 {
                "lowers η"
            } else if lo > 1.0 {
                "raises η"
            } else {
                "does not change η beyond the draws' spread"
            };
            format!(
                "Setting {} {side}: η changes by {} [{}, {}] (geometric mean over {} draws, 95 % interval); lower in \
                 {lower} of {}.",
                changes.join(", "),
                change(mid),
                change(lo),
                change(hi),
                s.n,
                s.n
            )
        })
        .collect();
    Ok(InterventionDocument {
        config: SweepConfig {
            draws: request.draws,
            vary: request.vary,
            shard,
            graph: graph_spec(&request.eval.model.graph),
            first_draw,
        },
        sensors: request.eval.sensors.clone().unwrap_or_default(),
        against,
        ratio: log_ratio.as_ref().map(|s| s.mean.exp()),
        ratio_ci: log_ratio.as_ref().map(|s| [s.mean_ci[0].exp(), s.mean_ci[1].exp()]),
        log_ratio,
        draws,
        verdicts,
        version: VERSION.into(),
        timing: Timing {
            wall_seconds: started.elapsed().as_secs_f64(),
            threads,
        },
    })
}
