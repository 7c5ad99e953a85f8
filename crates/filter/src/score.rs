//! The Monte Carlo score η (METHOD.md §4).
//!
//! Per run r and node i: NRMSE_{i,r} = sqrt(mean_k |x_{i,k} − x̂_{i,k}|²) / Δx_i, with
//! |·| the Euclidean norm over the node's variables and Δx_i the range over k of
//! x_{i,k} (one variable) or of |x_{i,k}| (several); or, per variable, the mean
//! over the node's variables v of sqrt(mean_k (x_{v,k} − x̂_{v,k})²) / Δx_v. η_i is the median over runs,
//! reported with its quartiles; η is the mean of η_i over nodes. Diverged runs are
//! excluded from the medians and counted.

use netobs_dynamics::{StateLayout, Trajectory};

use crate::{FilterError, RunOutcome};

/// How errors are normalised.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Normalization {
    /// By each node's own range Δx_i.
    #[default]
    PerNode,
    /// By the largest Δx_i over all nodes (what the study's scripts do).
    Global,
    /// Each variable's error by its own range, averaged over the node's
    /// variables (for nodes whose state norm barely moves, e.g. an oscillator on
    /// a circle).
    PerVariable,
}

impl Normalization {
    pub fn name(self) -> &'static str {
        match self {
            Normalization::PerNode => "per-node",
            Normalization::Global => "global",
            Normalization::PerVariable => "per-variable",
        }
    }
}

/// A node's norm range below this fraction of its largest variable range makes
/// the norm normalisation inflate η ([`collapsed_norms`]).
pub const COLLAPSED_NORM: f64 = 0.1;

/// The five-number summary: extremes and quartiles (Q1, median, Q3), the
/// quartiles interpolating linearly between order statistics.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Quartiles {
    pub min: f64,
    pub q1: f64,
    pub median: f64,
    pub q3: f64,
    pub max: f64,
}

impl Quartiles {
    /// Quartiles of `values` (sorted in place); `None` when empty.
    pub fn of(values: &mut [f64]) -> Option<Quartiles> {
        if values.is_empty() {
            return None;
        }
        values.sort_by(f64::total_cmp);
        Some(Quartiles {
            min: values[0],
            q1: quantile_sorted(values, 0.25),
            median: quantile_sorted(values, 0.5),
            q3: quantile_sorted(values, 0.75),
            max: values[values.len() - 1],
        })
    }
}

/// The q-quantile of sorted data, interpolating at position q·(n − 1).
pub fn quantile_sorted(sorted: &[f64], q: f64) -> f64 {
    let pos = q * (sorted.len() - 1) as f64;
    let lo = pos.floor() as usize;
    let hi = pos.ceil() as usize;
    sorted[lo] + (sorted[hi] - sorted[lo]) * (pos - lo as f64)
}

/// The normalising ranges of one truth trajectory.
#[derive(Debug, Clone, PartialEq)]
pub struct Ranges {
    /// Δx_i per node.
    pub node: Vec<f64>,
    /// Range of each state variable.
    pub variable: Vec<f64>,
    /// NRMSE is taken per variable ([`Normalization::PerVariable`]).
    pub per_variable: bool,
}

impl Ranges {
    pub fn of(truth: &Trajectory, layout: &StateLayout, normalization: Normalization) -> Result<Self, FilterError> {
        let vars = layout.vars_per_node();
        let mut node_lo = vec![f64::INFINITY; layout.nodes()];
        let mut node_hi = vec![f64::NEG_INFINITY; layout.nodes()];
        let mut var_lo = vec![f64::INFINITY; layout.dim()];
        let mut var_hi = vec![f64::NEG_INFINITY; layout.dim()];
        for x in truth.states() {
            for i in 0..layout.nodes() {
                let part = &x[i * vars..(i + 1) * vars];
                let value = if vars == 1 {
                    part[0]
                } else {
                    part.iter().map(|v| v * v).sum::<f64>().sqrt()
                };
                node_lo[i] = node_lo[i].min(value);
                node_hi[i] = node_hi[i].max(value);
            }
            for (v, &xv) in x.iter().enumerate() {
                var_lo[v] = var_lo[v].min(xv);
                var_hi[v] = var_hi[v].max(xv);
            }
        }
        let mut node: Vec<f64> = node_hi.iter().zip(&node_lo).map(|(h, l)| h - l).collect();
        let mut variable: Vec<f64> = var_hi.iter().zip(&var_lo).map(|(h, l)| h - l).collect();
        match normalization {
            Normalization::PerNode | Normalization::PerVariable => {
                if let Some(i) = node.iter().position(|&d| d <= 0.0) {
                    return Err(FilterError::ConstantTruth { node: i + 1 });
                }
                // A constant variable of a moving node: fall back to its node's range.
                for (v, d) in variable.iter_mut().enumerate() {
                    if *d <= 0.0 {
                        *d = node[v / vars];
                    }
                }
            }
            Normalization::Global => {
                let max = node.iter().copied().fold(0.0, f64::max);
                if max <= 0.0 {
                    return Err(FilterError::ConstantTruth { node: 1 });
                }
                let max_var = variable.iter().copied().fold(0.0, f64::max);
                node.fill(max);
                variable.fill(max_var);
            }
        }
        Ok(Ranges {
            node,
            variable,
            per_variable: normalization == Normalization::PerVariable,
        })
    }
}

/// Nodes (0-based) of a multi-variable model whose state norm, over the second
/// half of the truth (past a transient that may leave an attractor, e.g. a
/// start off a limit cycle), ranges over less than [`COLLAPSED_NORM`] of their
/// widest variable's range there: the norm normalisation then divides by a
/// near-constant and η says little. Never for [`Normalization::PerVariable`].
pub fn collapsed_norms(truth: &Trajectory, layout: &StateLayout, normalization: Normalization) -> Vec<usize> {
    let vars = layout.vars_per_node();
    if vars == 1 || normalization == Normalization::PerVariable {
        return Vec::new();
    }
    let widen = |(lo, hi): (f64, f64), v: f64| (lo.min(v), hi.max(v));
    let empty = (f64::INFINITY, f64::NEG_INFINITY);
    let (mut norm, mut var) = (vec![empty; layout.nodes()], vec![empty; layout.dim()]);
    for x in truth.states().skip(truth.len() / 2) {
        for i in 0..layout.nodes() {
            let part = &x[i * vars..(i + 1) * vars];
            norm[i] = widen(norm[i], part.iter().map(|v| v * v).sum::<f64>().sqrt());
        }
        for (r, &v) in var.iter_mut().zip(x) {
            *r = widen(*r, v);
        }
    }
    let width = |(lo, hi): (f64, f64)| hi - lo;
    (0..layout.nodes())
        .filter(|&i| {
            let widest = var[i * vars..(i + 1) * vars]
                .iter()
                .map(|&r| width(r))
                .fold(0.0, f64::max);
            width(norm[i]) < COLLAPSED_NORM * widest
        })
        .collect()
}

/// η of one sensor set over its Monte Carlo runs.
#[derive(Debug, Clone, PartialEq)]
pub struct EtaScore {
    /// Mean of the node medians η_i; `None` when every run diverged.
    pub eta: Option<f64>,
    /// Mean over nodes of the per-node first and third quartiles.
    pub eta_q1: Option<f64>,
    pub eta_q3: Option<f64>,
    /// (Q1, η_i, Q3) per node.
    pub nodes: Vec<Quartiles>,
    /// Per variable name (x, y, z): mean over nodes of the median per-variable NRMSE.
    pub variables: Vec<(String, f64)>,
    /// Runs evaluated, diverged included.
    pub runs: usize,
    pub diverged: usize,
    /// Particle filter: median over runs of the run's mean N_eff / N_p.
    pub ess_fraction: Option<f64>,
    /// EnKF: median over finished runs of the spread-to-error ratio.
    pub spread_ratio: Option<f64>,
}

/// An EnKF whose spread is below this fraction of its mean's error is
/// overconfident: its gain, which scales with the ensemble variance, weighs the
/// measurements as if its own error were 25 times (0.2²) smaller than it is. On
/// ba:200:2:1 a global EnKF of 50 members sits at 0.12–0.19 with η 30–45 % worse
/// than the same ensemble localised (1.4–1.6); 200 or 500 members stay above 0.25.
pub const OVERCONFIDENT_SPREAD_RATIO: f64 = 0.2;

impl EtaScore {
    /// Whether the particle filter collapsed in the typical run: the median
    /// over runs of the mean N_eff is below the number of state variables. A
    /// weighted sample of N_eff effective points spans at most N_eff − 1
    /// directions, so it cannot represent the posterior of a larger state; on
    /// ba:200:2:1 (200 states) this is where η stops falling as sensors are
    /// added (N_eff/N_p 0.55 with 1 sensor, 0.14 with 5, 0.03 with 10, 200
    /// particles). `particles` is N_p and `states` the state dimension.
    pub fn collapsed(&self, particles: usize, states: usize) -> bool {
        self.ess_fraction
            .is_some_and(|f| f * (particles as f64) < states as f64)
    }

    /// Whether the EnKF was overconfident in the typical run (the median
    /// spread-to-error ratio below [`OVERCONFIDENT_SPREAD_RATIO`]).
    pub fn overconfident(&self) -> bool {
        self.spread_ratio.is_some_and(|r| r < OVERCONFIDENT_SPREAD_RATIO)
    }
}

/// The normalised error of node i (with `vars` variables per node) from the
/// squared errors summed over `steps` steps per state: √(Σ_k e²/K) over the node's
/// range, or per variable and averaged (METHOD.md §4).
pub fn node_nrmse(squared_error: &[f64], steps: usize, i: usize, vars: usize, ranges: &Ranges) -> f64 {
    let k = steps.max(1) as f64;
    let states = i * vars..(i + 1) * vars;
    if ranges.per_variable {
        let sum: f64 = squared_error[states.clone()]
            .iter()
            .zip(&ranges.variable[states])
            .map(|(se, range)| (se / k).sqrt() / range)
            .sum();
        return sum / vars as f64;
    }
    let se: f64 = squared_error[states].iter().sum();
    (se / k).sqrt() / ranges.node[i]
}

impl RunOutcome {
    /// NRMSE_{i,r} of node i (with `vars` variables per node).
    pub fn node_nrmse(&self, i: usize, vars: usize, ranges: &Ranges) -> f64 {
        node_nrmse(&self.squared_error, self.steps, i, vars, ranges)
    }

    /// The run's own η, mean over nodes of NRMSE_{i,r}; `None` if it diverged.
    pub fn eta(&self, layout: &StateLayout, ranges: &Ranges) -> Option<f64> {
        let vars = layout.vars_per_node();
        (!self.diverged).then(|| {
            (0..layout.nodes())
                .map(|i| self.node_nrmse(i, vars, ranges))
                .sum::<f64>()
                / layout.nodes() as f64
        })
    }
}

impl EtaScore {
    pub fn from_runs(outcomes: &[RunOutcome], layout: &StateLayout, ranges: &Ranges) -> EtaScore {
        let vars = layout.vars_per_node();
        let nodes = layout.nodes();
        let finished: Vec<&RunOutcome> = outcomes.iter().filter(|o| !o.diverged).collect();
        let mut node_nrmse = vec![Vec::with_capacity(finished.len()); nodes];
        let mut var_nrmse = vec![Vec::with_capacity(finished.len()); layout.dim()];
        for o in &finished {
            let k = o.steps.max(1) as f64;
            for (i, list) in node_nrmse.iter_mut().enumerate() {
                list.push(o.node_nrmse(i, vars, ranges));
            }
            for (v, list) in var_nrmse.iter_mut().enumerate() {
                list.push((o.squared_error[v] / k).sqrt() / ranges.variable[v]);
            }
        }
        let node_q: Vec<Quartiles> = node_nrmse.iter_mut().filter_map(|v| Quartiles::of(v)).collect();
        let mean = |f: fn(&Quartiles) -> f64| {
            (!node_q.is_empty()).then(|| node_q.iter().map(f).sum::<f64>() / node_q.len() as f64)
        };
        let variables = if finished.is_empty() {
            Vec::new()
        } else {
            layout
                .variables()
                .iter()
                .enumerate()
                .map(|(v, name)| {
                    let total: f64 = (0..nodes)
                        .map(|i| Quartiles::of(&mut var_nrmse[i * vars + v]).map_or(0.0, |q| q.median))
                        .sum();
                    (name.clone(), total / nodes as f64)
                })
                .collect()
        };
        let median = |mut values: Vec<f64>| Quartiles::of(&mut values).map(|q| q.median);
        EtaScore {
            ess_fraction: median(outcomes.iter().filter_map(RunOutcome::ess_fraction).collect()),
            spread_ratio: median(finished.iter().filter_map(|o| o.spread_ratio()).collect()),
            eta: mean(|q| q.median),
            eta_q1: mean(|q| q.q1),
            eta_q3: mean(|q| q.q3),
            nodes: node_q,
            variables,
            runs: outcomes.len(),
            diverged: outcomes.len() - finished.len(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quartiles_interpolate_linearly() {
        let q = Quartiles::of(&mut [4.0, 1.0, 3.0, 2.0, 5.0]).unwrap();
        assert_eq!((q.min, q.q1, q.median, q.q3, q.max), (1.0, 2.0, 3.0, 4.0, 5.0));
        let q = Quartiles::of(&mut [1.0, 2.0, 3.0, 4.0]).unwrap();
        assert_eq!((q.q1, q.median, q.q3), (1.75, 2.5, 3.25));
        assert!(Quartiles::of(&mut []).is_none());
    }

    fn outcome(se: Vec<f64>, steps: usize, diverged: bool) -> RunOutcome {
        RunOutcome {
            squared_error: se,
            steps,
            diverged,
            resamples: 0,
            degeneracy: crate::Degeneracy::Weights { ess_fraction_sum: 0.0 },
        }
    }

    #[test]
    fn eta_is_the_mean_of_node_medians_and_skips_diverged_runs() {
        let layout = StateLayout::new(2, &["x"]);
        let ranges = Ranges {
            node: vec![1.0, 2.0],
            variable: vec![1.0, 2.0],
            per_variable: false,
        };
        // NRMSE node 1: sqrt(se/4); node 2: sqrt(se/4)/2.
        let runs = vec![
            outcome(vec![4.0, 16.0], 4, false),  // 1.0, 1.0
            outcome(vec![16.0, 64.0], 4, false), // 2.0, 2.0
            outcome(vec![36.0, 0.0], 4, false),  // 3.0, 0.0
            outcome(vec![1e9, 1e9], 2, true),
        ];
        let s = EtaScore::from_runs(&runs, &layout, &ranges);
        assert_eq!(s.runs, 4);
        assert_eq!(s.diverged, 1);
        assert_eq!(s.nodes[0].median, 2.0);
        assert_eq!(s.nodes[1].median, 1.0);
        assert_eq!(s.eta, Some(1.5));
        let all_diverged = EtaScore::from_runs(&runs[3..], &layout, &ranges);
        assert_eq!(all_diverged.eta, None);
        assert_eq!(all_diverged.diverged, 1);
    }

    #[test]
    fn multi_variable_nodes_use_the_norm() {
        let layout = StateLayout::new(1, &["x", "y", "z"]);
        let mut ranges = Ranges {
            node: vec![2.0],
            variable: vec![1.0, 1.0, 4.0],
            per_variable: false,
        };
        let run = [outcome(vec![1.0, 2.0, 1.0], 1, false)];
        let s = EtaScore::from_runs(&run, &layout, &ranges);
        assert_eq!(s.eta, Some(1.0));
        assert_eq!(s.variables[1], ("y".to_string(), 2f64.sqrt()));
        // Per variable: the mean of 1/1, √2/1 and 1/4.
        ranges.per_variable = true;
        let s = EtaScore::from_runs(&run, &layout, &ranges);
        assert_eq!(s.eta, Some((1.0 + 2f64.sqrt() + 0.25) / 3.0));
    }

    /// A node whose norm barely moves beside its variables is flagged (a point
    /// on a circle), also after a transient off the circle; per variable, never.
    #[test]
    fn collapsed_norms_are_found() {
        let layout = StateLayout::new(2, &["x", "y"]);
        // Node 1 starts off the circle at radius 3, then circles at radius ≈ 1.
        let states = [
            [3.0, 0.0, 0.0, 0.0],
            [1.0, 0.0, 0.5, 0.5],
            [0.0, 1.02, 1.0, 1.0],
            [-1.0, 0.0, 2.0, 2.0],
            [0.0, -1.0, 3.0, 3.0],
        ];
        let truth = netobs_dynamics::Trajectory::from_samples(
            netobs_dynamics::TimeGrid::new(0.4, 0.1).unwrap(),
            4,
            states.concat(),
        );
        assert_eq!(collapsed_norms(&truth, &layout, Normalization::PerNode), vec![0]);
        assert_eq!(collapsed_norms(&truth, &layout, Normalization::Global), vec![0]);
        assert!(collapsed_norms(&truth, &layout, Normalization::PerVariable).is_empty());
    }
}
