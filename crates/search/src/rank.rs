//! Exhaustive ranking: score every candidate by η with common random numbers,
//! sort best first, mark ties, and correlate η with each heuristic.

use netobs_dynamics::{SensorSet, VectorField};
use netobs_filter::{EtaScore, Experiment, MonteCarlo, Normalization, Ranges};

use crate::SearchError;
use crate::correlation::{RankCorrelation, rank_correlation};
use crate::heuristics::{HeuristicScores, Heuristics};

/// One candidate's place in the ranking.
#[derive(Debug, Clone, PartialEq)]
pub struct RankedSet {
    /// Competition rank by η (equal η, equal rank; sets with no η come last).
    pub rank: usize,
    /// Sets whose interquartile range overlaps that of the group's best set share
    /// a group: η cannot tell them apart.
    pub tie_group: usize,
    pub set: SensorSet,
    pub eta: EtaScore,
    pub heuristics: HeuristicScores,
}

/// The heuristics η is compared with, by name.
pub const MEASURES: [&str; 5] = [
    "path_length",
    "p_center",
    "dynamical_mismatch",
    "closeness",
    "degree",
];

impl RankedSet {
    /// The value of heuristic `name` (one of [`MEASURES`]).
    pub fn measure(&self, name: &str) -> Option<f64> {
        let h = &self.heuristics;
        match name {
            "path_length" => h.path_length,
            "p_center" => h.p_center,
            "dynamical_mismatch" => h.dynamical_mismatch,
            "closeness" => Some(h.closeness),
            "degree" => Some(h.degree),
            _ => None,
        }
    }
}

/// A finished ranking.
#[derive(Debug, Clone, PartialEq)]
pub struct Ranking {
    pub sets: Vec<RankedSet>,
    /// Correlation of η with each of [`MEASURES`]; `None` where undefined.
    pub correlations: Vec<(&'static str, Option<RankCorrelation>)>,
}

/// Settings of a ranking besides the experiment.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RankSettings {
    pub runs: u64,
    pub normalization: Normalization,
    /// Bootstrap replicates for the correlation intervals.
    pub bootstrap: usize,
}

/// Scores `sets` by η over `settings.runs` runs each and ranks them.
pub fn rank_sets<F: VectorField>(
    experiment: &Experiment<F>,
    monte_carlo: &MonteCarlo,
    heuristics: &Heuristics,
    sets: Vec<SensorSet>,
    settings: RankSettings,
    done: &(dyn Fn() + Sync),
) -> Result<Ranking, SearchError> {
    let ranges = Ranges::of(
        experiment.truth(),
        experiment.layout(),
        settings.normalization,
    )?;
    let outcomes = monte_carlo.evaluate(experiment, &sets, 0..settings.runs, done);
    let scored = sets
        .into_iter()
        .zip(outcomes)
        .map(|(set, runs)| {
            let eta = EtaScore::from_runs(&runs, experiment.layout(), &ranges);
            let heuristics = heuristics.score(&set.nodes());
            (set, eta, heuristics)
        })
        .collect();
    Ok(rank_scored(scored, settings.bootstrap, experiment.seed()))
}

/// Sorts scored sets best first (stable, so equal η keep enumeration order),
/// assigns ranks and tie groups, and computes the correlations.
pub fn rank_scored(
    scored: Vec<(SensorSet, EtaScore, HeuristicScores)>,
    bootstrap: usize,
    seed: u64,
) -> Ranking {
    let mut scored = scored;
    scored.sort_by(|a, b| match (a.1.eta, b.1.eta) {
        (Some(x), Some(y)) => x.total_cmp(&y),
        (Some(_), None) => std::cmp::Ordering::Less,
        (None, Some(_)) => std::cmp::Ordering::Greater,
        (None, None) => std::cmp::Ordering::Equal,
    });
    let mut sets: Vec<RankedSet> = Vec::with_capacity(scored.len());
    let mut group_q3 = f64::NEG_INFINITY;
    let mut group = 0;
    for (i, (set, eta, heuristics)) in scored.into_iter().enumerate() {
        let rank = match sets.last() {
            Some(prev) if prev.eta.eta == eta.eta => prev.rank,
            _ => i + 1,
        };
        let overlaps_group = group > 0 && eta.eta_q1.is_some_and(|q1| q1 <= group_q3);
        if !overlaps_group {
            group += 1;
            group_q3 = eta.eta_q3.unwrap_or(f64::INFINITY);
        }
        sets.push(RankedSet {
            rank,
            tie_group: group,
            set,
            eta,
            heuristics,
        });
    }
    let correlations = MEASURES
        .iter()
        .enumerate()
        .map(|(salt, &name)| {
            let pairs: Vec<(f64, f64)> = sets
                .iter()
                .filter_map(|s| Some((s.eta.eta?, s.measure(name)?)))
                .collect();
            (name, rank_correlation(&pairs, bootstrap, seed, salt as u64))
        })
        .collect();
    Ranking { sets, correlations }
}

#[cfg(test)]
mod tests {
    use super::*;
    use netobs_dynamics::{StateLayout, VarMask};
    use netobs_filter::Quartiles;

    fn eta(median: Option<f64>, q1: f64, q3: f64) -> EtaScore {
        EtaScore {
            eta: median,
            eta_q1: median.map(|_| q1),
            eta_q3: median.map(|_| q3),
            nodes: median
                .map(|m| vec![Quartiles { q1, median: m, q3 }])
                .unwrap_or_default(),
            variables: Vec::new(),
            run_eta: Vec::new(),
            runs: 1,
            diverged: usize::from(median.is_none()),
        }
    }

    fn heuristics(path: f64) -> HeuristicScores {
        HeuristicScores {
            path_length: Some(path),
            p_center: Some(1.0),
            dynamical_mismatch: None,
            closeness: path,
            degree: 1.0,
        }
    }

    #[test]
    fn ranks_sort_best_first_share_equal_eta_and_group_overlapping_iqrs() {
        let layout = StateLayout::new(6, &["x"]);
        let set = |i: usize| SensorSet::new(&[i], VarMask::all(&layout), &layout).unwrap();
        let scored = vec![
            (set(0), eta(Some(0.30), 0.28, 0.33), heuristics(3.0)),
            (set(1), eta(None, 0.0, 0.0), heuristics(9.0)),
            (set(2), eta(Some(0.10), 0.09, 0.12), heuristics(1.0)),
            (set(3), eta(Some(0.11), 0.115, 0.13), heuristics(2.0)),
            (set(4), eta(Some(0.30), 0.29, 0.31), heuristics(4.0)),
            (set(5), eta(Some(0.20), 0.19, 0.21), heuristics(2.5)),
        ];
        let r = rank_scored(scored, 200, 7);
        let order: Vec<usize> = r.sets.iter().map(|s| s.set.nodes()[0]).collect();
        assert_eq!(order, vec![2, 3, 5, 0, 4, 1]);
        let ranks: Vec<usize> = r.sets.iter().map(|s| s.rank).collect();
        assert_eq!(ranks, vec![1, 2, 3, 4, 4, 6]);
        let groups: Vec<usize> = r.sets.iter().map(|s| s.tie_group).collect();
        assert_eq!(groups, vec![1, 1, 2, 3, 3, 4]);
        let (name, path) = &r.correlations[0];
        assert_eq!(*name, "path_length");
        let path = path.as_ref().unwrap();
        assert_eq!(path.n, 5);
        assert!(
            path.spearman > 0.9,
            "η rises with path length here: {}",
            path.spearman
        );
        // No mismatch values at all: undefined, not NaN.
        assert_eq!(r.correlations[2], ("dynamical_mismatch", None));
    }
}
