//! How sure η is (METHOD.md §7): a percentile-bootstrap interval of each set's η and
//! a paired bootstrap comparison with the best set.
//!
//! A resample draws a set's n runs with replacement (run r counted c_r times,
//! Σ c_r = n) and recomputes η from them, the mean over nodes of the median of
//! NRMSE_{i,r}; the 2.5 % and 97.5 % quantiles of the resampled η give its 95 %
//! interval. Common random numbers give run r of every set the same truth and
//! measurement noise, so set S is compared with the best set b (lowest η) on the
//! runs both had, 0..m with m = min(n_S, n_b): one resample of those runs, with
//! the same counts for both, gives one ratio η*(S)/η*(b). S is indistinguishable
//! from the best when the 95 % interval of that ratio contains 1.
//!
//! This is a statement about η, which the study's criterion (overlapping
//! interquartile ranges of the per-run errors) is not: the spread of single runs
//! does not shrink with more runs, η's uncertainty does. Each interval holds at
//! 95 % on its own, not jointly over the sets; runs are assumed exchangeable, and
//! a resample that draws only diverged runs is left out.

use std::collections::BTreeMap;

use netobs_dynamics::StateLayout;
use netobs_dynamics::stream::{Purpose, stream};
use netobs_filter::{MonteCarlo, Ranges, RunOutcome, quantile_sorted};
use rand::Rng;
use rayon::prelude::*;

use crate::node_errors::NodeErrors;

/// The two-sided level of every interval.
pub const CONFIDENCE: f64 = 0.95;

/// η's uncertainty for one set.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EtaUncertainty {
    /// The 95 % percentile-bootstrap interval of η over the set's runs.
    pub eta_ci: (f64, f64),
    /// The paired comparison with the best set; `None` when the best set's
    /// paired runs all diverged.
    pub vs_best: Option<VsBest>,
}

/// A set against the best set, over the runs both had.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VsBest {
    /// Runs paired.
    pub runs: usize,
    /// η(S)/η(best) over the paired runs (1 for the best set itself).
    pub ratio: f64,
    /// Its 95 % paired-bootstrap interval.
    pub ratio_ci: (f64, f64),
}

impl VsBest {
    /// The ratio's interval contains 1: at 95 % the runs do not tell this set's
    /// η from the best set's.
    pub fn indistinguishable_from_best(&self) -> bool {
        self.ratio_ci.0 <= 1.0 && 1.0 <= self.ratio_ci.1
    }
}

/// Bootstrap resamples of runs 0..`runs`, each as copies per run, padded with
/// zeros to `width` runs so that a set with more runs reads none of the rest.
struct Resamples {
    width: usize,
    copies: Vec<u32>,
}

impl Resamples {
    /// `count` resamples of `runs` runs from the seed's stream for `runs`, so
    /// every set with that many runs is resampled alike. Each draw is
    /// ⌊u·runs/2⁶⁴⌋ of one 64-bit u.
    fn draw(seed: u64, runs: usize, width: usize, count: usize) -> Resamples {
        let mut rng = stream(seed, Purpose::RunBootstrap, &[runs as u64]);
        let mut copies = vec![0u32; count * width];
        for counts in copies.chunks_exact_mut(width) {
            for _ in 0..runs {
                let pick = ((u128::from(rng.next_u64()) * runs as u128) >> 64) as usize;
                counts[pick] += 1;
            }
        }
        Resamples { width, copies }
    }

    fn each(&self) -> impl Iterator<Item = &[u32]> {
        self.copies.chunks_exact(self.width)
    }

    /// η of `errors` under each resample (+∞ where it drew only diverged runs).
    fn etas(&self, errors: &NodeErrors) -> Vec<f64> {
        self.each().map(|c| errors.weighted_eta(c)).collect()
    }
}

/// The 95 % percentile interval of the finite `values`; `point` twice if none is.
fn interval(values: impl Iterator<Item = f64>, point: f64) -> (f64, f64) {
    let mut finite: Vec<f64> = values.filter(|v| v.is_finite()).collect();
    if finite.is_empty() {
        return (point, point);
    }
    finite.sort_by(f64::total_cmp);
    let tail = (1.0 - CONFIDENCE) / 2.0;
    (quantile_sorted(&finite, tail), quantile_sorted(&finite, 1.0 - tail))
}

/// η's uncertainty for each set of `outcomes` (runs in order), `None` for a
/// set without η; `resamples` bootstrap resamples from the seed's streams. The
/// best set is the one of lowest η (the first of equals).
pub fn eta_uncertainties(
    outcomes: &[Vec<RunOutcome>],
    layout: &StateLayout,
    ranges: &Ranges,
    resamples: usize,
    seed: u64,
    monte_carlo: &MonteCarlo,
) -> Vec<Option<EtaUncertainty>> {
    monte_carlo.install(|| {
        let etas: Vec<f64> = outcomes
            .par_iter()
            .map(|runs| NodeErrors::of(runs, layout, ranges).eta())
            .collect();
        let Some(best) = (0..etas.len())
            .filter(|&i| etas[i].is_finite())
            .reduce(|b, i| if etas[i] < etas[b] { i } else { b })
        else {
            return vec![None; outcomes.len()];
        };
        let best_errors = NodeErrors::of(&outcomes[best], layout, ranges);
        let width = outcomes.iter().map(Vec::len).max().unwrap_or(0);
        // Per run count m: its resamples, and the best set's η under each.
        let counts: std::collections::BTreeSet<usize> = outcomes
            .iter()
            .flat_map(|runs| [runs.len(), runs.len().min(best_errors.runs)])
            .collect();
        let by_runs: BTreeMap<usize, (Resamples, Vec<f64>)> = counts
            .into_par_iter()
            .map(|m| {
                let resampled = Resamples::draw(seed, m, width, resamples);
                let best_etas = resampled.etas(&best_errors);
                (m, (resampled, best_etas))
            })
            .collect();
        (0..outcomes.len())
            .into_par_iter()
            .map(|i| {
                let eta = etas[i];
                if !eta.is_finite() {
                    return None;
                }
                let errors = NodeErrors::of(&outcomes[i], layout, ranges);
                let (own, _) = &by_runs[&errors.runs];
                let own_etas = own.etas(&errors);
                let eta_ci = interval(own_etas.iter().copied(), eta);
                if i == best {
                    let vs_best = VsBest {
                        runs: errors.runs,
                        ratio: 1.0,
                        ratio_ci: (1.0, 1.0),
                    };
                    return Some(EtaUncertainty {
                        eta_ci,
                        vs_best: Some(vs_best),
                    });
                }
                let m = errors.runs.min(best_errors.runs);
                let (paired, best_etas) = &by_runs[&m];
                let paired_etas = if m == errors.runs {
                    own_etas
                } else {
                    paired.etas(&errors)
                };
                let first_m: Vec<u32> = (0..width).map(|r| u32::from(r < m)).collect();
                let ratio = errors.weighted_eta(&first_m) / best_errors.weighted_eta(&first_m);
                let ratios = paired_etas
                    .iter()
                    .zip(best_etas)
                    .map(|(s, b)| if b.is_finite() { s / b } else { f64::NAN });
                let vs_best = ratio.is_finite().then(|| VsBest {
                    runs: m,
                    ratio,
                    ratio_ci: interval(ratios, ratio),
                });
                Some(EtaUncertainty { eta_ci, vs_best })
            })
            .collect()
    })
}

/// η(`a`)/η(`b`) over the runs both had, 0..m, with its 95 % paired-bootstrap
/// interval (one resample of those runs, the same counts for both, from the
/// seed's run-bootstrap stream for m): the comparison of two sets, or of one set
/// at two settings (two particle counts) on the same runs. `None` when either
/// side has no finite η on them.
pub fn paired_ratio(
    a: &[RunOutcome],
    b: &[RunOutcome],
    layout: &StateLayout,
    ranges: &Ranges,
    resamples: usize,
    seed: u64,
) -> Option<VsBest> {
    let m = a.len().min(b.len());
    let (a, b) = (
        NodeErrors::of(&a[..m], layout, ranges),
        NodeErrors::of(&b[..m], layout, ranges),
    );
    let ratio = a.eta() / b.eta();
    if !ratio.is_finite() {
        return None;
    }
    let resampled = Resamples::draw(seed, m, m, resamples);
    let ratios = resampled
        .etas(&a)
        .into_iter()
        .zip(resampled.etas(&b))
        .map(|(x, y)| if y.is_finite() { x / y } else { f64::NAN });
    Some(VsBest {
        runs: m,
        ratio,
        ratio_ci: interval(ratios, ratio),
    })
}

#[cfg(test)]
mod tests {
    use netobs_filter::{Degeneracy, EtaScore};

    use super::*;

    /// Runs of a one-variable network with NRMSE_{i,r} = errors[r][i]
    /// (one step, unit ranges), `None` for a diverged run.
    fn runs(errors: &[Option<Vec<f64>>]) -> Vec<RunOutcome> {
        errors
            .iter()
            .map(|e| RunOutcome {
                squared_error: e
                    .as_ref()
                    .map_or_else(|| vec![f64::INFINITY; NODES], |e| e.iter().map(|v| v * v).collect()),
                steps: 1,
                diverged: e.is_none(),
                resamples: 0,
                degeneracy: Degeneracy::Weights { ess_fraction_sum: 0.0 },
            })
            .collect()
    }

    const NODES: usize = 3;

    fn setting() -> (StateLayout, Ranges) {
        let ranges = Ranges {
            node: vec![1.0; NODES],
            variable: vec![1.0; NODES],
            per_variable: false,
        };
        (StateLayout::new(NODES, &["x"]), ranges)
    }

    /// Errors that vary from run to run by a factor of up to about 3, with
    /// node i's order of runs shifted by `phase` (so sets differ run by run).
    fn errors(count: usize, phase: usize, scale: f64) -> Vec<Option<Vec<f64>>> {
        (0..count)
            .map(|r| {
                Some(
                    (0..NODES)
                        .map(|i| scale * (1.0 + ((r * 37 + i * 11 + phase * 53) % 97) as f64 / 48.0))
                        .collect(),
                )
            })
            .collect()
    }

    fn uncertainties(sets: &[Vec<RunOutcome>], threads: usize) -> Vec<Option<EtaUncertainty>> {
        let (layout, ranges) = setting();
        let monte_carlo = MonteCarlo::new(threads).unwrap();
        eta_uncertainties(sets, &layout, &ranges, 2000, 11, &monte_carlo)
    }

    /// `paired_ratio` is the ranking's comparison with the best set, bit for bit,
    /// when both have every run, and a consistent factor is its own interval.
    #[test]
    fn the_paired_ratio_of_two_sets_is_the_rankings_comparison() {
        let (layout, ranges) = setting();
        let sets = [
            runs(&errors(30, 0, 1.0)),
            runs(&errors(30, 7, 1.3)),
            runs(&errors(30, 3, 1.1)),
        ];
        let u = uncertainties(&sets, 2);
        for i in 1..3 {
            assert_eq!(
                paired_ratio(&sets[i], &sets[0], &layout, &ranges, 2000, 11),
                u[i].unwrap().vs_best,
                "set {i}"
            );
        }
        let doubled: Vec<Option<Vec<f64>>> = errors(30, 0, 2.0);
        let vs = paired_ratio(&runs(&doubled), &sets[0], &layout, &ranges, 500, 3).unwrap();
        assert!(
            (vs.ratio - 2.0).abs() < 1e-12 && (vs.ratio_ci.0 - 2.0).abs() < 1e-12,
            "{vs:?}"
        );
        assert_eq!(
            paired_ratio(&sets[0], &sets[1][..10], &layout, &ranges, 500, 3)
                .unwrap()
                .runs,
            10
        );
    }

    /// Every run 1 % worse than the best's own run: the IQRs of the runs overlap
    /// almost entirely, yet the paired ratio is 1.01 in every resample, so the
    /// set is told apart. A set as good on average but worse or better run by
    /// run is not.
    #[test]
    fn a_small_consistent_difference_is_told_apart_and_an_unpaired_one_is_not() {
        let best = errors(40, 0, 1.0);
        let worse: Vec<Option<Vec<f64>>> = best
            .iter()
            .map(|e| e.as_ref().map(|e| e.iter().map(|v| v * 1.01).collect()))
            .collect();
        let shuffled = errors(40, 5, 1.0);
        let sets = [runs(&best), runs(&worse), runs(&shuffled)];
        let u = uncertainties(&sets, 1);
        let vs = |i: usize| u[i].unwrap().vs_best.unwrap();
        assert_eq!(vs(0).ratio_ci, (1.0, 1.0));
        assert!(vs(0).indistinguishable_from_best());
        let (lo, hi) = vs(1).ratio_ci;
        assert!((vs(1).ratio - 1.01).abs() < 1e-12 && (lo - 1.01).abs() < 1e-12 && (hi - 1.01).abs() < 1e-12);
        assert!(!vs(1).indistinguishable_from_best());
        let (layout, ranges) = setting();
        let q = |s: &[RunOutcome]| EtaScore::from_runs(s, &layout, &ranges);
        assert!(
            q(&sets[1]).eta_q1 < q(&sets[0]).eta_q3,
            "the study's criterion ties them"
        );
        assert!(vs(2).indistinguishable_from_best(), "{:?}", vs(2));
        assert!(vs(2).ratio_ci.1 - vs(2).ratio_ci.0 > 0.05, "{:?}", vs(2));
    }

    /// η's interval brackets η, which it reproduces bit for bit at unit
    /// weights, and narrows like 1/√n: 16 times the runs, about a quarter the width.
    #[test]
    fn eta_intervals_bracket_eta_and_narrow_with_runs() {
        let (layout, ranges) = setting();
        let width = |count: usize| {
            let set = runs(&errors(count, 1, 1.0));
            let eta = EtaScore::from_runs(&set, &layout, &ranges).eta.unwrap();
            assert_eq!(NodeErrors::of(&set, &layout, &ranges).eta(), eta);
            let (lo, hi) = uncertainties(&[set], 1)[0].unwrap().eta_ci;
            assert!(lo < eta && eta < hi, "{lo} {eta} {hi}");
            hi - lo
        };
        let ratio = width(25) / width(400);
        assert!((2.5..6.5).contains(&ratio), "{ratio}");
    }

    /// A set dropped early is paired on its own runs; diverged runs are left
    /// out; a set whose runs all diverged has no interval; the threads do not
    /// change a bit.
    #[test]
    fn dropped_and_diverged_sets() {
        let mut partly = errors(10, 2, 1.5);
        partly[3] = None;
        let sets = [
            runs(&errors(40, 0, 1.0)),
            runs(&partly),
            runs(&[None, None, None]),
            runs(&errors(40, 3, 1.0)),
        ];
        let u = uncertainties(&sets, 1);
        let vs = u[1].unwrap().vs_best.unwrap();
        assert_eq!(vs.runs, 10);
        assert!(vs.ratio > 1.2 && !vs.indistinguishable_from_best(), "{vs:?}");
        assert_eq!(u[2], None);
        assert_eq!(u[3].unwrap().vs_best.unwrap().runs, 40);
        assert_eq!(uncertainties(&sets, 2), u);
    }
}
