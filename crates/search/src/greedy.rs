//! Greedy forward selection (METHOD.md §7) for networks too large to enumerate: start
//! from the empty set, score every set current ∪ {v} for each unused node v, keep
//! the best, repeat until k sensors. η is scored with common random numbers (every
//! candidate of a step sees the same truth and measurement noise) and, with a
//! [`Racing`], candidates of a step race so that only the leaders get the full runs.
//!
//! Also the sets the graph heuristics choose on their own ([`heuristic_set`]): the
//! greedy p-median (path length) and the top-k closeness nodes.

use netobs_dynamics::{SensorSet, VarMask, VectorField};
use netobs_filter::{EtaScore, Experiment, MonteCarlo, Normalization, Ranges};
use rayon::prelude::*;

use crate::SearchError;
use crate::bound::BoundScorer;
use crate::evaluation::{Control, PartProgress, Progress, evaluate};
use crate::heuristics::Heuristics;
use crate::observability::ObservabilityScorer;
use crate::racing::{Racing, race};
use crate::rank::Objective;

/// Settings of a greedy search besides the experiment.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GreedySettings {
    /// Sensors to choose.
    pub k: usize,
    /// Full Monte Carlo runs per η evaluation.
    pub runs: u64,
    pub normalization: Normalization,
    /// What each step minimises (or maximises, for δ_o and the Gramian).
    pub objective: Objective,
    /// Racing among each step's candidates (η only); `None` gives every candidate the full runs.
    pub racing: Option<Racing>,
    /// The variables every sensor measures.
    pub measure: VarMask,
    /// Score at each step only this many unused nodes: those whose addition
    /// lowers the total path length most (a topological pre-screen for large
    /// graphs; it leans toward the path-length conjecture). `None`: every node.
    pub shortlist: Option<usize>,
    /// Lazy evaluation of η steps (CELF bounds, see [`LazyBounds`]).
    pub lazy: bool,
}

impl GreedySettings {
    /// Items (set, run) of step `step` (from 0) on `n` nodes before racing drops
    /// any: every candidate's runs for η, the chosen set's runs otherwise.
    fn step_items(&self, n: usize, step: usize) -> u64 {
        match self.objective {
            Objective::Eta => (n - step).min(self.shortlist.unwrap_or(n)) as u64 * self.runs,
            Objective::Bound => 0,
            _ => self.runs,
        }
    }

    /// Items of the whole search on `n` nodes before racing drops any: the
    /// progress total it starts from.
    pub fn items(&self, n: usize) -> u64 {
        (0..self.k).map(|step| self.step_items(n, step)).sum()
    }
}

/// The `m` unused nodes whose addition to `current` leaves the fewest nodes with
/// no path to a sensor, then gives the lowest total path length of the others
/// (the path length itself once every node has one; ties to the smaller id),
/// ascending. Counting the unseen first keeps the shortlist meaningful on a
/// graph with sinks, where most sets have no path length at all.
fn path_length_shortlist(heuristics: &Heuristics, current: &[usize], unused: Vec<usize>, m: usize) -> Vec<usize> {
    if unused.len() <= m {
        return unused;
    }
    let cost = |v: usize| {
        let mut c = current.to_vec();
        c.push(v);
        heuristics.coverage(&c)
    };
    let mut ranked: Vec<((usize, f64), usize)> = unused.into_iter().map(|v| (cost(v), v)).collect();
    ranked.sort_by(|a, b| a.0.0.cmp(&b.0.0).then(a.0.1.total_cmp(&b.0.1)).then(a.1.cmp(&b.1)));
    let mut chosen: Vec<usize> = ranked.into_iter().take(m).map(|(_, v)| v).collect();
    chosen.sort_unstable();
    chosen
}

/// One addition of the greedy search.
#[derive(Debug, Clone, PartialEq)]
pub struct GreedyStep {
    /// The node added at this step (0-based).
    pub added: usize,
    /// The set after the addition.
    pub set: SensorSet,
    /// η of the set over the full runs.
    pub eta: EtaScore,
    /// The objective's value of the set (η's median for [`Objective::Eta`]).
    pub value: Option<f64>,
    /// Candidate sets scored at this step.
    pub candidates: usize,
    /// Candidates lazy evaluation ruled out by their bound, unscored.
    pub skipped: usize,
    /// Filter runs spent at this step (over all candidates, plus the chosen set's
    /// η when the objective is not η).
    pub runs: u64,
    /// At a lazy step whose winner had been scored before: its gain against
    /// the bound the step relied on.
    pub lazy_check: Option<LazyCheck>,
}

/// A lazy step's winner v against its bound. Under diminishing returns its
/// gain Δ_S(v) = η(S) − η(S ∪ {v}) is at most the gain Δ_last(v) it showed
/// when last scored; a gain well above it says the assumption failed at this
/// step, so the candidates skipped by their bounds were not ruled out.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LazyCheck {
    /// Δ_last(v), the gain the bound assumed at most.
    pub bound: f64,
    /// Δ_S(v), the gain measured at this step.
    pub gain: f64,
}

/// The outcome of a greedy search.
#[derive(Debug, Clone, PartialEq)]
pub struct Greedy {
    pub objective: Objective,
    pub steps: Vec<GreedyStep>,
}

impl Greedy {
    /// The nodes in the order they were added (0-based).
    pub fn order(&self) -> Vec<usize> {
        self.steps.iter().map(|s| s.added).collect()
    }
}

/// Which graph heuristic picks a set on its own.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum HeuristicChoice {
    /// Greedy p-median: add the node that lowers the total path length most.
    PathLength,
    /// The k nodes of highest closeness centrality.
    Closeness,
}

/// Validates k against n nodes.
fn check_k(k: usize, n: usize) -> Result<(), SearchError> {
    if k == 0 || k > n {
        return Err(SearchError::Size {
            spec: k.to_string(),
            reason: format!("greedy search needs 1 ≤ k ≤ {n} (the number of nodes)"),
        });
    }
    Ok(())
}

/// Index of the best value: lowest (or highest when `higher_is_better`), first on
/// ties, candidates without a value last; 0 when none has a value.
fn best_index(values: &[Option<f64>], higher_is_better: bool) -> usize {
    let mut best: Option<(usize, f64)> = None;
    for (i, v) in values.iter().enumerate() {
        let Some(v) = *v else { continue };
        let better = match best {
            None => true,
            Some((_, b)) if higher_is_better => v > b,
            Some((_, b)) => v < b,
        };
        if better {
            best = Some((i, v));
        }
    }
    best.map_or(0, |(i, _)| i)
}

/// One step of [`forward`]: the node added, the nodes after it, the winner's
/// value and data, and how many candidates were scored.
#[derive(Debug)]
struct Pick<X> {
    added: usize,
    nodes: Vec<usize>,
    value: Option<f64>,
    data: X,
    candidates: usize,
}

/// What one step cost: filter runs, candidates scored and candidates skipped,
/// and at a lazy step the winner's gain against its bound.
#[derive(Debug, Clone, Copy, PartialEq)]
struct StepCost {
    runs: u64,
    scored: usize,
    skipped: usize,
    lazy_check: Option<LazyCheck>,
}

/// A candidate's value and, for those that have it, η with the step's cost.
type Candidate = (Option<f64>, Option<(EtaScore, StepCost)>);

/// Candidates raced together in one batch of a lazy step.
const LAZY_BATCH: usize = 4;

/// CELF's bounds for lazy greedy η steps (Leskovec et al. 2007).
///
/// The gain of adding v to S is Δ_S(v) = η(S) − η(S ∪ {v}). Assumption
/// (diminishing returns): gains only shrink as the set grows, Δ_T(v) ≤ Δ_S(v)
/// for S ⊂ T, so the last measured gain of v bounds every later one and
/// η(S ∪ {v}) ≥ η(S) − Δ_last(v). A lazy step takes the candidates in order of
/// their bound (unmeasured first), races them in batches of [`LAZY_BATCH`], and
/// stops once every remaining bound η(S) − Δ_last(v) is no lower than the best
/// full-run η found: under the assumption the greedy choice is then the same
/// as scoring every candidate. η is a Monte Carlo estimate and the assumption
/// can fail (a sensor can matter more once another is placed), so the choice
/// may differ from the exhaustive step's; `lazy: false` scores every
/// candidate. Steps 1 and 2 score every candidate (gains need η(S) of a
/// non-empty S); a gain from a set racing dropped early uses its partial η.
#[derive(Debug, Default)]
struct LazyBounds {
    /// The set chosen at the last step and its η.
    chosen: Option<(Vec<usize>, f64)>,
    /// The last measured gain of each node (`None`: never measured).
    gains: Vec<Option<f64>>,
}

impl LazyBounds {
    fn new(n: usize) -> Self {
        LazyBounds {
            chosen: None,
            gains: vec![None; n],
        }
    }

    /// The node each candidate adds to the chosen set.
    fn added(&self, candidates: &[Vec<usize>]) -> Vec<usize> {
        let current: &[usize] = self.chosen.as_ref().map_or(&[], |(c, _)| c);
        candidates
            .iter()
            .map(|c| {
                *c.iter()
                    .find(|v| !current.contains(v))
                    .expect("a candidate adds one node")
            })
            .collect()
    }

    /// Whether the bounds can rule out candidates this step (some gain is known).
    fn active(&self) -> bool {
        self.chosen.is_some() && self.gains.iter().any(Option::is_some)
    }

    /// The lowest η that adding `v` can reach, under the assumption.
    fn lower_bound(&self, v: usize) -> f64 {
        match (&self.chosen, self.gains[v]) {
            (Some((_, eta)), Some(gain)) => eta - gain,
            _ => f64::NEG_INFINITY,
        }
    }

    /// Records the step: the gains measured against the chosen set, then the
    /// winner (`candidates[best]` with η `best_eta`) as the new chosen set.
    fn record(&mut self, added: &[usize], etas: &[Option<f64>], winner: &[usize], best_eta: f64) {
        if let Some((_, chosen_eta)) = self.chosen {
            for (&v, eta) in added.iter().zip(etas) {
                if let Some(eta) = eta {
                    self.gains[v] = Some(chosen_eta - eta);
                }
            }
        }
        self.chosen = Some((winner.to_vec(), best_eta));
    }
}

/// Forward selection of `k` out of `n` nodes. `screen` picks, from the current set
/// and the unused nodes (ascending), the nodes worth scoring (ascending). `score`
/// gets the candidate node sets of one step (current ∪ {v} for every screened v;
/// each sorted) and returns a value per candidate plus per-candidate data; the
/// best value wins.
fn forward<X>(
    n: usize,
    k: usize,
    higher_is_better: bool,
    screen: impl Fn(&[usize], Vec<usize>) -> Vec<usize>,
    mut score: impl FnMut(&[Vec<usize>]) -> Result<Vec<(Option<f64>, X)>, SearchError>,
) -> Result<Vec<Pick<X>>, SearchError> {
    let mut current: Vec<usize> = Vec::with_capacity(k);
    let mut steps = Vec::with_capacity(k);
    for _ in 0..k.min(n) {
        let unused = screen(&current, (0..n).filter(|v| !current.contains(v)).collect());
        let candidates: Vec<Vec<usize>> = unused
            .iter()
            .map(|&v| {
                let mut c = current.clone();
                c.push(v);
                c.sort_unstable();
                c
            })
            .collect();
        let mut scored = score(&candidates)?;
        let values: Vec<Option<f64>> = scored.iter().map(|(v, _)| *v).collect();
        let best = best_index(&values, higher_is_better);
        let (value, data) = scored.swap_remove(best);
        let added = unused[best];
        current.push(added);
        current.sort_unstable();
        steps.push(Pick {
            added,
            nodes: current.clone(),
            value,
            data,
            candidates: candidates.len(),
        });
    }
    Ok(steps)
}

/// The set a graph heuristic chooses on its own: `k` of the `n` nodes (0-based,
/// sorted). Ties go to the smaller node id. A path length that is undefined
/// (some node cannot reach the set) counts as worst.
pub fn heuristic_set(heuristics: &Heuristics, n: usize, k: usize, which: HeuristicChoice) -> Vec<usize> {
    let k = k.min(n);
    match which {
        HeuristicChoice::PathLength => {
            let steps = forward(
                n,
                k,
                false,
                |_, unused| unused,
                |candidates| {
                    Ok(candidates
                        .iter()
                        .map(|c| (heuristics.score(c).path_length, ()))
                        .collect())
                },
            )
            .expect("the path-length score never fails");
            steps.last().map(|s| s.nodes.clone()).unwrap_or_default()
        }
        HeuristicChoice::Closeness => {
            let closeness: Vec<f64> = (0..n).map(|v| heuristics.score(&[v]).closeness).collect();
            let mut order: Vec<usize> = (0..n).collect();
            order.sort_by(|&a, &b| closeness[b].total_cmp(&closeness[a]).then(a.cmp(&b)));
            let mut chosen = order[..k].to_vec();
            chosen.sort_unstable();
            chosen
        }
    }
}

/// What an η step runs on: the experiment, the full runs, racing, laziness.
struct EtaRuns<'a, F: VectorField> {
    experiment: &'a Experiment<F>,
    monte_carlo: &'a MonteCarlo,
    ranges: &'a Ranges,
    runs: u64,
    racing: Option<Racing>,
    lazy: bool,
    control: Control<'a>,
}

impl<F: VectorField> EtaRuns<'_, F> {
    /// One η step over `sets` (the `candidates`' sensor sets): every candidate
    /// raced over the full runs, or, once `lazy`'s bounds can rule candidates
    /// out, batches of [`LAZY_BATCH`] in order of their bound until the rest
    /// cannot win. `before` runs precede the step and `after` follow it, for
    /// progress. Returns each candidate's value and η, and the runs spent.
    fn step(
        &self,
        lazy: &mut LazyBounds,
        candidates: &[Vec<usize>],
        sets: &[SensorSet],
        before: u64,
        after: u64,
    ) -> Result<(Vec<Candidate>, u64), SearchError> {
        let (runs, layout) = (self.runs, self.experiment.layout());
        let added = lazy.added(candidates);
        let mut order: Vec<usize> = (0..sets.len()).collect();
        let lazy_step = self.lazy && lazy.active();
        if lazy_step {
            // Highest bound on the gain (lowest η bound) first; ties by node.
            order.sort_by(|&a, &b| {
                lazy.lower_bound(added[a])
                    .total_cmp(&lazy.lower_bound(added[b]))
                    .then(a.cmp(&b))
            });
        }
        let batch_size = if lazy_step { LAZY_BATCH } else { sets.len() };
        let mut scores: Vec<Option<(Option<f64>, EtaScore)>> = vec![None; sets.len()];
        let mut best: Option<f64> = None;
        let mut pending = &order[..];
        let mut spent = 0u64;
        while !pending.is_empty() {
            // The rest have bounds no lower than the first's.
            if lazy_step && best.is_some_and(|best| lazy.lower_bound(added[pending[0]]) >= best) {
                break;
            }
            let (batch, rest) = pending.split_at(batch_size.min(pending.len()));
            pending = rest;
            let batch_sets: Vec<SensorSet> = batch.iter().map(|&i| sets[i].clone()).collect();
            let batch_sink = PartProgress {
                inner: self.control.progress,
                before: before + spent,
                after: after + rest.len() as u64 * runs,
            };
            let batch_control = self.control.with_progress(&batch_sink);
            let batch_outcomes = match self.racing {
                Some(racing) => race(
                    self.experiment,
                    self.monte_carlo,
                    &batch_sets,
                    runs,
                    racing,
                    self.ranges,
                    batch_control,
                )?,
                None => {
                    batch_sink.set_total(batch_sets.len() as u64 * runs);
                    evaluate(self.experiment, self.monte_carlo, &batch_sets, 0..runs, batch_control)?
                }
            };
            for (&i, o) in batch.iter().zip(batch_outcomes) {
                spent += o.len() as u64;
                let eta = EtaScore::from_runs(&o, layout, self.ranges);
                // Only candidates with the full runs can win.
                let value = eta.eta.filter(|_| o.len() as u64 == runs);
                if let Some(v) = value {
                    best = Some(best.map_or(v, |b: f64| b.min(v)));
                }
                scores[i] = Some((value, eta));
            }
        }
        let scored_count = scores.iter().flatten().count();
        let values: Vec<Option<f64>> = scores.iter().map(|s| s.as_ref().and_then(|s| s.0)).collect();
        let winner = best_index(&values, false);
        let lazy_check = match (lazy_step, &lazy.chosen, lazy.gains[added[winner]], values[winner]) {
            (true, Some((_, chosen_eta)), Some(bound), Some(eta)) => Some(LazyCheck {
                bound,
                gain: chosen_eta - eta,
            }),
            _ => None,
        };
        let cost = StepCost {
            runs: spent,
            scored: scored_count,
            skipped: sets.len() - scored_count,
            lazy_check,
        };
        let scored: Vec<Candidate> = scores
            .into_iter()
            .map(|score| match score {
                Some((value, eta)) => (value, Some((eta, cost))),
                None => (None, None),
            })
            .collect();
        let partial: Vec<Option<f64>> = scored.iter().map(|(_, d)| d.as_ref().and_then(|d| d.0.eta)).collect();
        if let Some(best_eta) = values[winner] {
            lazy.record(&added, &partial, &candidates[winner], best_eta);
        }
        Ok((scored, spent))
    }
}

/// Greedy forward selection of `settings.k` sensors by `settings.objective`.
/// `observability` is required for δ_o and the Gramian, `bound` for the
/// information bound. Every step's chosen set has η over the full runs (no
/// filter runs at all when the objective is the bound); the result is the same
/// for any thread count.
pub fn greedy<F: VectorField>(
    experiment: &Experiment<F>,
    monte_carlo: &MonteCarlo,
    heuristics: &Heuristics,
    observability: Option<&ObservabilityScorer<'_, F>>,
    bound: Option<&BoundScorer>,
    settings: GreedySettings,
    control: Control<'_>,
) -> Result<Greedy, SearchError> {
    let progress = control.progress;
    let layout = experiment.layout();
    let n = layout.nodes();
    check_k(settings.k, n)?;
    if settings.runs == 0 {
        return Err(SearchError::Racing {
            field: "runs",
            value: "0".into(),
            reason: "need at least one Monte Carlo run".into(),
        });
    }
    let objective = settings.objective;
    let scorer = match (objective.needs_observability(), observability) {
        (true, None) => {
            return Err(SearchError::Racing {
                field: "score",
                value: objective.measure().into(),
                reason: "needs the observability scorer".into(),
            });
        }
        (_, scorer) => scorer,
    };
    if objective == Objective::Bound && bound.is_none() {
        return Err(SearchError::Racing {
            field: "score",
            value: "bound".into(),
            reason: "needs the bound scorer".into(),
        });
    }
    let ranges = Ranges::of(experiment.truth(), layout, settings.normalization)?;
    let runs = settings.runs;
    let make_set = |nodes: &[usize]| SensorSet::new(nodes, settings.measure, layout);
    let mut finished = 0u64;
    let mut step = 0usize;
    let higher = objective.higher_is_better();
    let screen = |current: &[usize], unused: Vec<usize>| match settings.shortlist {
        Some(m) => path_length_shortlist(heuristics, current, unused, m),
        None => unused,
    };
    progress.set_total(settings.items(n));
    let mut lazy = LazyBounds::new(n);
    let raw = forward(n, settings.k, higher, screen, |candidates| {
        let sets: Vec<SensorSet> = candidates.iter().map(|c| make_set(c)).collect::<Result<_, _>>()?;
        let after = (step + 1..settings.k).map(|s| settings.step_items(n, s)).sum();
        let sink = PartProgress {
            inner: progress,
            before: finished,
            after,
        };
        let step_control = control.with_progress(&sink);
        let scored: Vec<Candidate> = match objective {
            Objective::Eta => {
                let eta_runs = EtaRuns {
                    experiment,
                    monte_carlo,
                    ranges: &ranges,
                    runs,
                    racing: settings.racing,
                    lazy: settings.lazy,
                    control,
                };
                let (scored, spent) = eta_runs.step(&mut lazy, candidates, &sets, finished, after)?;
                finished += spent;
                scored
            }
            Objective::DeltaO | Objective::Gramian | Objective::GramianLogDet => {
                let scorer = scorer.expect("checked above");
                let values = monte_carlo.install(|| {
                    sets.par_iter()
                        .map(|s| match objective {
                            Objective::DeltaO => {
                                let o = scorer.score(s)?;
                                Ok(Some(o.delta_o).filter(|_| o.delta_o_resolvable))
                            }
                            Objective::GramianLogDet => Ok(Some(scorer.regularised_log_det(s)?)),
                            _ => Ok(Some(scorer.gramian(s)?.lambda_min)),
                        })
                        .collect::<Result<Vec<_>, SearchError>>()
                })?;
                values.into_iter().map(|value| (value, None)).collect()
            }
            Objective::Bound => {
                let bound = bound.expect("checked above");
                let scores = monte_carlo.install(|| {
                    sets.par_iter()
                        .map(|s| bound.score(s))
                        .collect::<Result<Vec<_>, SearchError>>()
                })?;
                scores.into_iter().map(|b| (Some(b.eta), None)).collect()
            }
            Objective::PathLength | Objective::DynamicalMismatch => candidates
                .iter()
                .map(|c| {
                    let h = heuristics.score(c);
                    let value = match objective {
                        Objective::PathLength => h.path_length,
                        _ => h.dynamical_mismatch,
                    };
                    (value, None)
                })
                .collect(),
        };
        // Objectives other than η: η of the chosen set only, over the full runs
        // (none for the bound, which needs no particles).
        let scored = if objective == Objective::Eta {
            scored
        } else {
            let values: Vec<Option<f64>> = scored.iter().map(|(v, _)| *v).collect();
            let best = best_index(&values, higher);
            let spent = if objective.needs_eta() { runs } else { 0 };
            sink.set_total(spent);
            let outcomes = evaluate(experiment, monte_carlo, &sets[best..=best], 0..spent, step_control)?;
            finished += spent;
            let eta = EtaScore::from_runs(&outcomes[0], layout, &ranges);
            let mut scored = scored;
            let cost = StepCost {
                runs: spent,
                scored: candidates.len(),
                skipped: 0,
                lazy_check: None,
            };
            scored[best].1 = Some((eta, cost));
            scored
        };
        step += 1;
        Ok(scored)
    })?;
    let steps = raw
        .into_iter()
        .map(|pick| {
            let Pick {
                added,
                nodes,
                value,
                data,
                candidates,
            } = pick;
            let (eta, cost) = data.expect("the chosen set always has η");
            debug_assert_eq!(cost.scored + cost.skipped, candidates);
            Ok(GreedyStep {
                added,
                set: make_set(&nodes)?,
                value: if objective == Objective::Eta { eta.eta } else { value },
                eta,
                candidates: cost.scored,
                skipped: cost.skipped,
                runs: cost.runs,
                lazy_check: cost.lazy_check,
            })
        })
        .collect::<Result<_, SearchError>>()?;
    Ok(Greedy { objective, steps })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::experiment;
    use netobs_dynamics::Model;
    use netobs_topology::Graph;

    /// An unsupervised greedy search on `threads` threads, without the observability scorer.
    fn run(
        experiment: &Experiment<Model>,
        h: &Heuristics,
        settings: GreedySettings,
        threads: usize,
    ) -> Result<Greedy, SearchError> {
        let mc = MonteCarlo::new(threads).unwrap();
        greedy(experiment, &mc, h, None, None, settings, crate::Control::unsupervised())
    }

    #[test]
    fn path_length_greedy_on_a_chain_starts_in_the_middle() {
        let g = Graph::from_spec_str("chain7").unwrap();
        let h = Heuristics::new(&g, None);
        assert_eq!(heuristic_set(&h, 7, 1, HeuristicChoice::PathLength), vec![3]);
        // After the middle node {0,3}, {1,3}, {3,5}, {3,6} all total 8; the smaller id
        // wins (greedy is not optimal here: {1,4} totals 6).
        let two = heuristic_set(&h, 7, 2, HeuristicChoice::PathLength);
        assert_eq!(two, vec![0, 3]);
        assert_eq!(h.score(&two).path_length, Some(8.0));
        assert_eq!(
            heuristic_set(&h, 7, 7, HeuristicChoice::PathLength),
            (0..7).collect::<Vec<_>>()
        );
    }

    #[test]
    fn closeness_takes_the_most_central_nodes() {
        let g = Graph::from_spec_str("chain7").unwrap();
        let h = Heuristics::new(&g, None);
        assert_eq!(heuristic_set(&h, 7, 1, HeuristicChoice::Closeness), vec![3]);
        // 2 and 4 tie behind 3; with k = 2 the smaller id.
        assert_eq!(heuristic_set(&h, 7, 2, HeuristicChoice::Closeness), vec![2, 3]);
        assert_eq!(heuristic_set(&h, 7, 3, HeuristicChoice::Closeness), vec![2, 3, 4]);
        let star = Graph::from_spec_str("star6").unwrap();
        let h = Heuristics::new(&star, None);
        assert_eq!(heuristic_set(&h, 6, 1, HeuristicChoice::Closeness), vec![0]);
    }

    #[test]
    fn forward_with_a_fake_objective_follows_the_argmin_and_counts_candidates() {
        // Each node has a cost; a set costs the sum: greedy adds nodes by ascending cost.
        let cost = [5.0, 1.0, 4.0, 2.0, 3.0];
        let mut seen = Vec::new();
        let steps = forward(
            5,
            4,
            false,
            |_, unused| unused,
            |candidates| {
                seen.push(candidates.len());
                Ok(candidates
                    .iter()
                    .map(|c| (Some(c.iter().map(|&v| cost[v]).sum::<f64>()), ()))
                    .collect())
            },
        )
        .unwrap();
        let order: Vec<usize> = steps.iter().map(|s| s.added).collect();
        assert_eq!(order, vec![1, 3, 4, 2]);
        assert_eq!(seen, vec![5, 4, 3, 2]);
        assert_eq!(steps.iter().map(|s| s.candidates).collect::<Vec<_>>(), seen);
        assert_eq!(steps[1].nodes, vec![1, 3]);
        assert_eq!(steps[3].value, Some(1.0 + 2.0 + 3.0 + 4.0));
        // Maximising picks the opposite order.
        let steps = forward(
            5,
            2,
            true,
            |_, unused| unused,
            |candidates| {
                Ok(candidates
                    .iter()
                    .map(|c| (Some(c.iter().map(|&v| cost[v]).sum::<f64>()), ()))
                    .collect())
            },
        )
        .unwrap();
        assert_eq!(steps.iter().map(|s| s.added).collect::<Vec<_>>(), vec![0, 2]);
    }

    #[test]
    fn candidates_without_a_value_never_win_unless_all_lack_one() {
        assert_eq!(best_index(&[None, Some(3.0), Some(2.0), Some(2.0)], false), 2);
        assert_eq!(best_index(&[None, Some(3.0), Some(2.0)], true), 1);
        assert_eq!(best_index(&[None, None], false), 0);
    }

    #[test]
    fn the_shortlist_keeps_the_nodes_that_lower_the_path_length_most() {
        let g = Graph::from_spec_str("chain7").unwrap();
        let h = Heuristics::new(&g, None);
        // Alone: node 3 totals 12, nodes 2 and 4 total 13; the smaller id breaks the tie.
        assert_eq!(path_length_shortlist(&h, &[], (0..7).collect(), 2), vec![2, 3]);
        assert_eq!(path_length_shortlist(&h, &[], (0..7).collect(), 3), vec![2, 3, 4]);
        // Beside node 3, nodes 0, 1, 5, 6 all total 8 (the smaller ids win); 2 and 4 total 9.
        assert_eq!(path_length_shortlist(&h, &[3], vec![0, 1, 2, 4, 5, 6], 2), vec![0, 1]);
        assert_eq!(path_length_shortlist(&h, &[3], vec![0, 6], 5), vec![0, 6]);
        // The directed chain 1 → 2 → … → 7: only node 7 (the sink) gives a set a
        // path length; node k sees the nodes up to it, so the last ones see most.
        let d = Graph::from_spec_str("dchain7").unwrap();
        let h = Heuristics::new(&d, None);
        assert_eq!(h.score(&[5]).path_length, None);
        assert_eq!(path_length_shortlist(&h, &[], (0..7).collect(), 2), vec![5, 6]);
        assert_eq!(path_length_shortlist(&h, &[2], vec![0, 1, 3, 4], 2), vec![3, 4]);
    }

    #[test]
    fn a_shortlisted_greedy_scores_only_the_shortlist() {
        let (experiment, h) = experiment("chain7");
        let layout = experiment.layout().clone();
        let settings = GreedySettings {
            k: 2,
            runs: 3,
            normalization: Normalization::PerNode,
            objective: Objective::Eta,
            racing: None,
            measure: VarMask::all(&layout),
            shortlist: Some(3),
            lazy: false,
        };
        let g = run(&experiment, &h, settings, 1).unwrap();
        assert!(g.steps.iter().all(|s| s.candidates == 3));
        assert_eq!(g.steps[0].runs, 9, "3 candidates × 3 runs");
        assert!([2, 3, 4].contains(&g.steps[0].added));
    }

    #[test]
    fn eta_greedy_extends_the_set_each_step_and_is_thread_independent() {
        let (experiment, h) = experiment("chain5");
        let layout = experiment.layout().clone();
        let settings = GreedySettings {
            k: 3,
            runs: 6,
            normalization: Normalization::PerNode,
            objective: Objective::Eta,
            racing: Some(Racing {
                keep: 1,
                confidence: 0.9,
                round: 3,
            }),
            measure: VarMask::all(&layout),
            shortlist: None,
            lazy: false,
        };
        let one = run(&experiment, &h, settings, 1).unwrap();
        let two = run(&experiment, &h, settings, 2).unwrap();
        assert_eq!(one, two);
        assert_eq!(one.steps.len(), 3);
        assert_eq!(
            one.steps.iter().map(|s| s.candidates).collect::<Vec<_>>(),
            vec![5, 4, 3]
        );
        for (i, s) in one.steps.iter().enumerate() {
            assert_eq!(s.set.len(), i + 1);
            assert!(s.set.nodes().contains(&s.added));
            assert_eq!(s.eta.runs, 6, "the chosen set has the full runs");
            assert_eq!(s.value, s.eta.eta);
            assert!(s.runs >= 6 && s.runs <= s.candidates as u64 * 6);
            if i > 0 {
                let prev = one.steps[i - 1].set.nodes();
                assert!(prev.iter().all(|v| s.set.nodes().contains(v)));
            }
        }
        // Without racing every candidate gets every run.
        let fixed = run(
            &experiment,
            &h,
            GreedySettings {
                racing: None,
                ..settings
            },
            2,
        )
        .unwrap();
        assert_eq!(fixed.steps.iter().map(|s| s.runs).collect::<Vec<_>>(), vec![30, 24, 18]);
    }

    #[test]
    fn heuristic_objectives_follow_the_heuristic_and_still_report_eta() {
        let (experiment, h) = experiment("chain5");
        let layout = experiment.layout().clone();
        let settings = GreedySettings {
            k: 2,
            runs: 3,
            normalization: Normalization::PerNode,
            objective: Objective::PathLength,
            racing: None,
            measure: VarMask::all(&layout),
            shortlist: None,
            lazy: false,
        };
        let g = run(&experiment, &h, settings, 1).unwrap();
        assert_eq!(g.order(), vec![2, 0]);
        assert_eq!(g.steps[0].value, Some(6.0));
        assert_eq!(g.steps[1].eta.runs, 3);
        assert_eq!(g.steps[1].runs, 3);
        let bad = |k| run(&experiment, &h, GreedySettings { k, ..settings }, 1);
        assert!(bad(0).is_err());
        assert!(bad(6).is_err());
    }

    /// A lazy bound is the chosen set's η minus the node's last gain; nodes
    /// never measured are unbounded, and gains are measured only against a
    /// chosen set.
    #[test]
    fn lazy_bounds_follow_the_last_measured_gain() {
        let mut lazy = LazyBounds::new(4);
        assert!(!lazy.active());
        // Step 1: no chosen set yet, so no gains.
        lazy.record(&[0, 1, 2, 3], &[Some(0.5), Some(0.4), None, Some(0.6)], &[1], 0.4);
        assert!(!lazy.active());
        assert_eq!(lazy.added(&[vec![0, 1], vec![1, 3]]), vec![0, 3]);
        // Step 2 against {1} (η 0.4): gains 0.1 for 0, 0.05 for 3; 2 unmeasured.
        lazy.record(&[0, 2, 3], &[Some(0.3), None, Some(0.35)], &[0, 1], 0.3);
        assert!(lazy.active());
        assert!((lazy.lower_bound(0) - 0.2).abs() < 1e-12);
        assert!((lazy.lower_bound(3) - 0.25).abs() < 1e-12);
        assert_eq!(lazy.lower_bound(2), f64::NEG_INFINITY);
    }

    /// A lazy step skips only candidates whose bound rules them out: every
    /// candidate v of step 3 either scores no better than the chosen set, or
    /// has a bound η(S₂) − Δ_{S₁}(v) no lower than the chosen η (Δ from direct
    /// evaluations with the same runs). Steps 1 and 2 are the eager search's,
    /// bit for bit, and step 3 skips some candidates. (Whether the lazy choice
    /// is the eager one depends on gains shrinking, which Monte Carlo noise
    /// breaks on this small experiment.)
    #[test]
    fn lazy_greedy_skips_only_what_its_bounds_rule_out() {
        let (experiment, h) = experiment("chain9");
        let layout = experiment.layout().clone();
        let settings = GreedySettings {
            k: 3,
            runs: 4,
            normalization: Normalization::PerNode,
            objective: Objective::Eta,
            racing: None,
            measure: VarMask::all(&layout),
            shortlist: None,
            lazy: true,
        };
        let lazy = run(&experiment, &h, settings, 2).unwrap();
        let eager = run(
            &experiment,
            &h,
            GreedySettings {
                lazy: false,
                ..settings
            },
            2,
        )
        .unwrap();
        assert_eq!(lazy.steps[..2], eager.steps[..2]);
        let step = &lazy.steps[2];
        assert!(step.skipped > 0);
        assert_eq!(step.candidates + step.skipped, 7);
        assert_eq!(step.runs, step.candidates as u64 * 4);

        let mc = MonteCarlo::new(2).unwrap();
        let ranges = Ranges::of(experiment.truth(), &layout, Normalization::PerNode).unwrap();
        let eta = |nodes: &[usize]| {
            let set = SensorSet::new(nodes, VarMask::all(&layout), &layout).unwrap();
            let outcomes = mc.evaluate(&experiment, &[set], 0..4, &|| {});
            EtaScore::from_runs(&outcomes[0], &layout, &ranges).eta.unwrap()
        };
        let with = |set: &SensorSet, v: usize| {
            let mut nodes = set.nodes();
            nodes.push(v);
            nodes.sort_unstable();
            nodes
        };
        let (first, second) = (&lazy.steps[0], &lazy.steps[1]);
        let chosen = step.eta.eta.unwrap();
        assert_eq!(eta(&step.set.nodes()).to_bits(), chosen.to_bits());
        // The winner's gain against the gain it showed at step 2, its bound.
        assert!(first.lazy_check.is_none() && second.lazy_check.is_none());
        let check = step.lazy_check.expect("step 3's winner was scored at step 2");
        let bound = first.eta.eta.unwrap() - eta(&with(&first.set, step.added));
        assert_eq!(check.bound.to_bits(), bound.to_bits());
        assert_eq!(check.gain.to_bits(), (second.eta.eta.unwrap() - chosen).to_bits());
        assert!(eager.steps.iter().all(|s| s.lazy_check.is_none()));
        for v in (0..9).filter(|v| !second.set.nodes().contains(v)) {
            let gain = first.eta.eta.unwrap() - eta(&with(&first.set, v));
            let bound = second.eta.eta.unwrap() - gain;
            let scored = eta(&with(&second.set, v));
            assert!(
                scored >= chosen || bound >= chosen,
                "node {v}: η {scored}, bound {bound}, chosen {chosen}"
            );
        }
    }
}
