//! One candidate's per-run, per-node errors NRMSE_{i,r}, and η over runs
//! weighted by a count of copies each: racing's completions (runs repeated) and
//! the bootstrap's resamples (runs repeated or left out) are both such weights.

use netobs_dynamics::StateLayout;
use netobs_filter::{Ranges, RunOutcome};

/// NRMSE_{i,r} over a candidate's finished runs, sorted per node, with the run
/// each value came from.
pub(crate) struct NodeErrors {
    /// Runs had, finished or not.
    pub(crate) runs: usize,
    pub(crate) nodes: Vec<Vec<(f64, u32)>>,
}

impl NodeErrors {
    pub(crate) fn of(outcomes: &[RunOutcome], layout: &StateLayout, ranges: &Ranges) -> NodeErrors {
        let vars = layout.vars_per_node();
        let nodes = (0..layout.nodes())
            .map(|i| {
                let mut values: Vec<(f64, u32)> = outcomes
                    .iter()
                    .enumerate()
                    .filter(|(_, o)| !o.diverged)
                    .map(|(r, o)| (o.node_nrmse(i, vars, ranges), r as u32))
                    .collect();
                values.sort_by(|a, b| a.0.total_cmp(&b.0));
                values
            })
            .collect();
        NodeErrors {
            runs: outcomes.len(),
            nodes,
        }
    }

    /// η over the runs had (as [`netobs_filter::EtaScore`] computes it, bit
    /// for bit); +∞ when every run diverged.
    pub(crate) fn eta(&self) -> f64 {
        self.weighted_eta(&vec![1; self.runs])
    }

    /// η with run r counted `copies[r]` times (`copies` covers every run had);
    /// +∞ when no finished run has a copy.
    pub(crate) fn weighted_eta(&self, copies: &[u32]) -> f64 {
        // Every node has the same finished runs, so one total serves them all.
        let Some(first) = self.nodes.first() else {
            return f64::INFINITY;
        };
        let total: u64 = first.iter().map(|v| u64::from(copies[v.1 as usize])).sum();
        if total == 0 {
            return f64::INFINITY;
        }
        self.nodes
            .iter()
            .map(|v| weighted_median(v, copies, total))
            .sum::<f64>()
            / self.nodes.len() as f64
    }
}

/// The median of sorted `values` with run r repeated `copies[r]` times
/// (`total` ≥ 1 copies in all), interpolated as
/// [`netobs_filter::quantile_sorted`] interpolates, in one pass.
pub(crate) fn weighted_median(values: &[(f64, u32)], copies: &[u32], total: u64) -> f64 {
    let pos = 0.5 * (total - 1) as f64;
    let (lo, hi) = (pos.floor() as u64, pos.ceil() as u64);
    let mut seen = 0u64;
    let mut at_lo = None;
    for &(value, run) in values {
        seen += u64::from(copies[run as usize]);
        if seen > lo {
            let a = *at_lo.get_or_insert(value);
            if seen > hi {
                return a + (value - a) * (pos - lo as f64);
            }
        }
    }
    f64::INFINITY
}

#[cfg(test)]
pub(crate) mod tests {
    use netobs_filter::quantile_sorted;

    use super::*;

    /// One node's errors, run r having error `per_run[r]`.
    pub(crate) fn one_node(per_run: &[f64]) -> NodeErrors {
        let mut values: Vec<(f64, u32)> = per_run.iter().enumerate().map(|(r, &v)| (v, r as u32)).collect();
        values.sort_by(|a, b| a.0.total_cmp(&b.0));
        NodeErrors {
            runs: per_run.len(),
            nodes: vec![values],
        }
    }

    #[test]
    fn a_weighted_median_is_the_median_of_the_runs_repeated() {
        let values = [0.3, 0.1, 0.4, 0.2];
        let errors = one_node(&values);
        assert_eq!(weighted_median(&errors.nodes[0], &[1, 1, 1, 1], 4), 0.25);
        assert_eq!(errors.eta(), 0.25);
        for copies in [[2, 1, 1, 3], [1, 5, 1, 1], [4, 4, 1, 2], [0, 2, 0, 1], [0, 0, 3, 0]] {
            let mut expanded: Vec<f64> = values
                .iter()
                .zip(copies)
                .flat_map(|(&v, c)| std::iter::repeat_n(v, c as usize))
                .collect();
            expanded.sort_by(f64::total_cmp);
            assert_eq!(
                weighted_median(&errors.nodes[0], &copies, copies.iter().map(|&c| u64::from(c)).sum()),
                quantile_sorted(&expanded, 0.5),
                "copies {copies:?}"
            );
        }
        assert_eq!(errors.weighted_eta(&[0, 0, 0, 0]), f64::INFINITY, "no run drawn");
    }

    #[test]
    fn runs_that_all_diverged_have_no_eta() {
        let diverged = NodeErrors {
            runs: 3,
            nodes: vec![Vec::new()],
        };
        assert_eq!(diverged.eta(), f64::INFINITY);
    }
}
