//! Adaptive Monte Carlo by racing (SPEC §7): candidates get runs in rounds, and a
//! candidate stops receiving runs once, at the stated confidence, at least `keep`
//! others are better than it, so it cannot be among the best `keep`. Survivors
//! always get the full number of runs.
//!
//! "b is better than c" is a one-sided paired t-test on d_r = ln η_r(c) − ln η_r(b),
//! η_r the run's mean NRMSE over nodes, over the runs both finished: common random
//! numbers make run r of every set see the same truth and measurement noise, and
//! the logarithm tames the heavy right tail of runs in which the filter briefly
//! loses track. An elimination rests on `keep` such claims, so each is tested at
//! level α = (1 − confidence)/keep and the `keep` hold jointly at the confidence
//! (Bonferroni). Neither the choice of which `keep` nor the repeated looks over
//! rounds is corrected for.

use netobs_dynamics::{SensorSet, VectorField};
use netobs_filter::{Experiment, MonteCarlo, Ranges, RunOutcome};
use statrs::distribution::{ContinuousCDF, StudentsT};

use crate::SearchError;
use crate::evaluation::{Control, evaluate};

/// Racing settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Racing {
    /// How many of the best sets must keep receiving runs.
    pub keep: usize,
    /// Joint confidence, in (0, 1), of the `keep` claims "b is better" that
    /// drop a candidate: each paired test runs at (1 − confidence)/keep.
    pub confidence: f64,
    /// Runs per round (the first decision comes after one round).
    pub round: u64,
}

impl Racing {
    pub fn check(self) -> Result<Self, SearchError> {
        let bad = |field: &'static str, value: String, reason: &str| {
            Err(SearchError::Racing {
                field,
                value,
                reason: reason.into(),
            })
        };
        if self.keep == 0 {
            return bad("keep", "0".into(), "must keep at least one set");
        }
        if !(self.confidence > 0.0 && self.confidence < 1.0) {
            return bad(
                "confidence",
                self.confidence.to_string(),
                "must lie strictly between 0 and 1",
            );
        }
        if self.round < 3 {
            return bad(
                "round",
                self.round.to_string(),
                "a round needs at least 3 runs for a t-test",
            );
        }
        Ok(self)
    }

    /// Level of each paired test: (1 − confidence)/keep, so that the `keep`
    /// claims one elimination rests on hold jointly at the confidence.
    fn test_level(self) -> f64 {
        (1.0 - self.confidence) / self.keep as f64
    }
}

/// Runs 0..`runs` on every set, racing them; returns each set's outcomes in run
/// order (fewer than `runs` for dropped sets). Every round's blocks go through
/// the journal, and the eliminations depend only on the outcomes, so a resumed
/// race replays the same decisions.
pub fn race<F: VectorField>(
    experiment: &Experiment<F>,
    monte_carlo: &MonteCarlo,
    sets: &[SensorSet],
    runs: u64,
    racing: Racing,
    ranges: &Ranges,
    control: Control<'_>,
) -> Result<Vec<Vec<RunOutcome>>, SearchError> {
    let progress = control.progress;
    let mut outcomes: Vec<Vec<RunOutcome>> = vec![Vec::new(); sets.len()];
    let mut alive: Vec<usize> = (0..sets.len()).collect();
    let mut finished_items = 0u64;
    let mut done = 0u64;
    progress.set_total(sets.len() as u64 * runs);
    while done < runs {
        let next = (done + racing.round).min(runs);
        let batch: Vec<SensorSet> = alive.iter().map(|&i| sets[i].clone()).collect();
        let results = evaluate(experiment, monte_carlo, &batch, done..next, control)?;
        for (&i, r) in alive.iter().zip(results) {
            outcomes[i].extend(r);
        }
        finished_items += alive.len() as u64 * (next - done);
        done = next;
        if done < runs && alive.len() > racing.keep {
            let etas: Vec<Vec<Option<f64>>> = alive
                .iter()
                .map(|&i| outcomes[i].iter().map(|o| o.eta(experiment.layout(), ranges)).collect())
                .collect();
            let keep = survivors(&etas, racing);
            alive = alive.iter().zip(&keep).filter(|(_, k)| **k).map(|(i, _)| *i).collect();
            progress.set_total(finished_items + alive.len() as u64 * (runs - done));
        }
    }
    Ok(outcomes)
}

/// Which candidates keep receiving runs: those that fewer than `keep` others
/// beat, each by a test at the racing's test level.
fn survivors(etas: &[Vec<Option<f64>>], racing: Racing) -> Vec<bool> {
    (0..etas.len())
        .map(|c| beaten_by(c, etas, racing.test_level()) < racing.keep)
        .collect()
}

/// How many other candidates are, each by a test at level `alpha`, better than candidate `c`.
fn beaten_by(c: usize, etas: &[Vec<Option<f64>>], alpha: f64) -> usize {
    (0..etas.len())
        .filter(|&b| b != c && significantly_lower(&etas[b], &etas[c], alpha))
        .count()
}

/// One-sided paired t-test at level `alpha` that `better` has lower ln η_r than `worse`.
fn significantly_lower(better: &[Option<f64>], worse: &[Option<f64>], alpha: f64) -> bool {
    let log = |v: &Option<f64>| v.filter(|x| *x > 0.0).map(f64::ln);
    let d: Vec<f64> = better
        .iter()
        .zip(worse)
        .filter_map(|(b, w)| Some(log(w)? - log(b)?))
        .collect();
    if d.len() < 3 {
        return false;
    }
    let n = d.len() as f64;
    let mean = d.iter().sum::<f64>() / n;
    let var = d.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / (n - 1.0);
    if var == 0.0 {
        return mean > 0.0;
    }
    let t = StudentsT::new(0.0, 1.0, n - 1.0).expect("n ≥ 3 gives a valid t distribution");
    mean - t.inverse_cdf(1.0 - alpha) * (var / n).sqrt() > 0.0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paired_test_sees_a_consistent_small_difference_that_the_noise_would_hide() {
        // Large common noise, small consistent offset.
        let noise: Vec<f64> = (0..20).map(|r| ((r * 7919) % 13) as f64).collect();
        let better: Vec<Option<f64>> = noise.iter().map(|n| Some(n + 1.0)).collect();
        let worse: Vec<Option<f64>> = noise
            .iter()
            .enumerate()
            .map(|(r, n)| Some(n + 1.1 + 0.01 * (r % 3) as f64))
            .collect();
        assert!(significantly_lower(&better, &worse, 0.001));
        assert!(!significantly_lower(&worse, &better, 0.001));
        // Identical series: nobody is better.
        assert!(!significantly_lower(&better, &better, 0.01));
        // Too few common runs to decide.
        let short = vec![Some(0.5), None, None, Some(0.5)];
        assert!(!significantly_lower(&short, &[Some(1.0); 4], 0.01));
    }

    #[test]
    fn a_candidate_is_dropped_only_when_keep_others_beat_it() {
        let series = |offset: f64, phase: usize| -> Vec<Option<f64>> {
            (0..10)
                .map(|r| Some(offset + 0.001 * ((r + phase) % 4) as f64))
                .collect()
        };
        let etas = vec![series(1.0, 0), series(2.0, 0), series(3.0, 0), series(3.0 + 1e-9, 1)];
        assert_eq!(beaten_by(0, &etas, 0.01), 0);
        assert_eq!(beaten_by(1, &etas, 0.01), 1);
        assert_eq!(beaten_by(2, &etas, 0.01), 2);
        assert_eq!(
            beaten_by(3, &etas, 0.01),
            2,
            "a difference of 1e-9 within noise 1e-3 is not significant"
        );
    }

    #[test]
    fn each_claim_of_an_elimination_is_tested_at_the_confidence_shared_over_keep() {
        // Ten equal leaders and one set behind them by ln-differences 1 ± 0.857:
        // t ≈ 3.50 on 9 degrees of freedom, between the one-sided quantiles at
        // 0.99 (2.82) and 0.999 (4.30).
        let leader = vec![Some(1.0); 10];
        let behind: Vec<Option<f64>> = (0..10)
            .map(|r| Some(f64::exp(if r % 2 == 0 { 1.857 } else { 0.143 })))
            .collect();
        let mut etas = vec![leader; 10];
        etas.push(behind);
        let racing = |confidence| Racing {
            keep: 10,
            confidence,
            round: 10,
        };
        assert!((racing(0.99).test_level() - 0.001).abs() < 1e-15);
        // Each test at 0.001: no leader beats it, so it keeps its runs.
        assert!(survivors(&etas, racing(0.99)).iter().all(|&k| k));
        // Each test at 0.01 (confidence 0.9 over 10 claims): all ten beat it.
        let at_90 = survivors(&etas, racing(0.9));
        assert!(at_90[..10].iter().all(|&k| k));
        assert!(!at_90[10]);
    }

    #[test]
    fn settings_are_checked() {
        let ok = Racing {
            keep: 10,
            confidence: 0.99,
            round: 10,
        };
        assert!(ok.check().is_ok());
        assert!(Racing { keep: 0, ..ok }.check().is_err());
        assert!(Racing { confidence: 1.0, ..ok }.check().is_err());
        assert!(Racing { round: 2, ..ok }.check().is_err());
    }
}
