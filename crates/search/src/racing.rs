//! Adaptive Monte Carlo by racing (METHOD.md §7): candidates get runs in rounds, and a
//! candidate stops receiving runs once, at the stated confidence, each of the
//! current best `keep` would beat it over the full runs, so it cannot be among
//! the best `keep` of a fixed-runs ranking. Survivors always get every run.
//!
//! The comparison is on η itself, the ranking's score (mean over nodes of the
//! median over runs of NRMSE_{i,r}), and it asks the question the promise
//! needs: after n of R runs, would c's η over all R runs lie above b's? The
//! R − n runs not had yet are completed by a Pólya urn (the Bayesian
//! bootstrap's predictive: each added run copies one drawn uniformly from those
//! had or added so far), one completion for all candidates, so run r of c stays
//! paired with run r of b as common random numbers pair them. Over
//! [`COMPLETIONS`] completions, b beats c when the paired differences
//! Δ = η_R(c) − η_R(b) have mean − z_{1−α}·sd > 0 (a normal approximation),
//! with α = (1 − confidence)/keep, so the `keep` claims one drop rests on hold
//! jointly at the confidence (Bonferroni). The n runs had are part of η_R, so
//! the spread of Δ shrinks like (R − n)/(R·n) and late rounds decide closer calls
//! than a test of the population means could.
//!
//! Assumptions: runs are exchangeable (they are independent given the truth);
//! the urn only replays runs already seen, so at small n it understates the
//! tails; neither the repeated looks over rounds nor the choice of the leaders
//! is corrected for.

use netobs_dynamics::stream::{Purpose, stream};
use netobs_dynamics::{SensorSet, VectorField};
use netobs_filter::{Experiment, MonteCarlo, Ranges, RunOutcome};
use rand::Rng;
use rayon::prelude::*;
use statrs::distribution::{ContinuousCDF, Normal};

use crate::SearchError;
use crate::evaluation::{Control, evaluate};
use crate::node_errors::NodeErrors;

/// Completions of the missing runs drawn at each decision.
const COMPLETIONS: usize = 200;

/// Racing settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Racing {
    /// How many of the best sets must keep receiving runs.
    pub keep: usize,
    /// Joint confidence, in (0, 1), of the `keep` claims "b beats c over the
    /// full runs" that drop a candidate c: each is judged at (1 − confidence)/keep.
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
                "a round needs at least 3 runs to judge a median",
            );
        }
        Ok(self)
    }

    /// Level of each claim: (1 − confidence)/keep, so that the `keep` claims
    /// one drop rests on hold jointly at the confidence.
    fn claim_level(self) -> f64 {
        (1.0 - self.confidence) / self.keep as f64
    }
}

/// Runs 0..`runs` on every set, racing them; returns each set's outcomes in run
/// order (fewer than `runs` for dropped sets). Every round's blocks go through
/// the journal, and the drops depend only on the outcomes and the seed's
/// racing stream, so a resumed race replays the same decisions.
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
            let completions = Completions::draw(experiment.seed(), done, runs);
            let errors: Vec<NodeErrors> = monte_carlo.install(|| {
                alive
                    .par_iter()
                    .map(|&i| NodeErrors::of(&outcomes[i], experiment.layout(), ranges))
                    .collect()
            });
            let keep = survivors(&errors, &completions, racing, monte_carlo);
            alive = alive.iter().zip(&keep).filter(|(_, k)| **k).map(|(i, _)| *i).collect();
            progress.set_total(finished_items + alive.len() as u64 * (runs - done));
        }
    }
    Ok(outcomes)
}

/// [`COMPLETIONS`] Pólya-urn completions of runs 0..n to R runs, as the number
/// of copies of each run had: run j counts 1 + the times the urn drew it.
struct Completions {
    had: usize,
    copies: Vec<u32>,
}

impl Completions {
    /// The completions at a decision after `had` of `runs` runs, from the seed's
    /// racing stream for (had, runs). Each draw is ⌊u·t/2⁶⁴⌋ of one 64-bit u.
    fn draw(seed: u64, had: u64, runs: u64) -> Completions {
        let mut rng = stream(seed, Purpose::Racing, &[had, runs]);
        let n = had as usize;
        let mut copies = vec![1u32; COMPLETIONS * n];
        let mut urn: Vec<u32> = Vec::with_capacity(runs as usize);
        for counts in copies.chunks_exact_mut(n) {
            urn.clear();
            urn.extend(0..n as u32);
            for t in had..runs {
                let pick = ((u128::from(rng.next_u64()) * u128::from(t)) >> 64) as usize;
                let run = urn[pick];
                counts[run as usize] += 1;
                urn.push(run);
            }
        }
        Completions { had: n, copies }
    }

    fn each(&self) -> impl Iterator<Item = &[u32]> {
        self.copies.chunks_exact(self.had)
    }
}

/// Which candidates keep receiving runs: all but those that each of the `keep`
/// leaders (lowest η so far, itself excluded) beats over the completions.
fn survivors(errors: &[NodeErrors], completions: &Completions, racing: Racing, monte_carlo: &MonteCarlo) -> Vec<bool> {
    let estimates: Vec<f64> = errors.iter().map(NodeErrors::eta).collect();
    let completed: Vec<Vec<f64>> = monte_carlo.install(|| {
        errors
            .par_iter()
            .map(|e| completions.each().map(|c| e.weighted_eta(c)).collect())
            .collect()
    });
    let mut order: Vec<usize> = (0..errors.len()).collect();
    order.sort_by(|&a, &b| estimates[a].total_cmp(&estimates[b]));
    let leaders = &order[..racing.keep.min(order.len())];
    let z = Normal::standard().inverse_cdf(1.0 - racing.claim_level());
    (0..errors.len())
        .map(|c| leaders.contains(&c) || !leaders.iter().all(|&b| beats(&completed[b], &completed[c], z)))
        .collect()
}

/// Whether `better` beats `worse` over paired completions: the differences
/// worse − better have mean − z·sd > 0. Non-finite differences (a candidate
/// whose runs all diverged) count only when every one is +∞.
fn beats(better: &[f64], worse: &[f64], z: f64) -> bool {
    let d: Vec<f64> = worse.iter().zip(better).map(|(w, b)| w - b).collect();
    if d.iter().any(|x| !x.is_finite()) {
        return d.iter().all(|&x| x == f64::INFINITY);
    }
    let n = d.len() as f64;
    let mean = d.iter().sum::<f64>() / n;
    let var = d.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / (n - 1.0);
    mean - z * var.sqrt() > 0.0
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::node_errors::tests::one_node;

    /// `runs` errors spread evenly over [centre, centre + 0.09], in an order
    /// that `phase` shifts, so two candidates' runs are not simply offset.
    fn spread(centre: f64, runs: usize, phase: usize) -> Vec<f64> {
        (0..runs)
            .map(|r| centre + 0.01 * ((r * 7 + phase * 3) % 10) as f64)
            .collect()
    }

    #[test]
    fn each_completion_adds_the_missing_runs_as_copies_of_runs_had() {
        let c = Completions::draw(7, 10, 100);
        let mut mean_copies = [0.0; 10];
        for copies in c.each() {
            assert_eq!(copies.iter().sum::<u32>(), 100);
            assert!(copies.iter().all(|&k| k >= 1));
            for (m, &k) in mean_copies.iter_mut().zip(copies) {
                *m += f64::from(k) / COMPLETIONS as f64;
            }
        }
        // A Pólya urn treats the runs alike: 10 copies each on average, with a
        // spread of about 9 per completion, so about 0.7 in the mean of 200.
        assert!(mean_copies.iter().all(|m| (m - 10.0).abs() < 3.0), "{mean_copies:?}");
        assert_eq!(c.copies, Completions::draw(7, 10, 100).copies, "one key, one draw");
    }

    #[test]
    fn a_small_consistent_lead_decides_near_the_end_and_not_early() {
        // c's median is 0.05 behind b's over 10 runs, against a run-to-run
        // spread of 0.09: over 12 runs only two are missing and the lead stands,
        // over 1000 runs the 990 missing ones could overturn it.
        let b = one_node(&spread(1.0, 10, 0));
        let c = one_node(&spread(1.05, 10, 1));
        let z = Normal::standard().inverse_cdf(0.999);
        let judged = |runs| {
            let completions = Completions::draw(0, 10, runs);
            let completed = |e: &NodeErrors| completions.each().map(|k| e.weighted_eta(k)).collect::<Vec<_>>();
            beats(&completed(&b), &completed(&c), z)
        };
        assert!(judged(12));
        assert!(!judged(1000));
    }

    #[test]
    fn a_candidate_is_dropped_only_when_each_leader_beats_it() {
        let monte_carlo = MonteCarlo::new(1).unwrap();
        let racing = Racing {
            keep: 2,
            confidence: 0.9,
            round: 10,
        };
        let completions = Completions::draw(3, 20, 40);
        let errors: Vec<NodeErrors> = [1.0, 1.1, 1.105, 3.0]
            .iter()
            .enumerate()
            .map(|(phase, &centre)| one_node(&spread(centre, 20, phase)))
            .collect();
        // Both leaders (1.0, 1.1) beat 3.0; 1.1 does not beat 1.105.
        assert_eq!(
            survivors(&errors, &completions, racing, &monte_carlo),
            [true, true, true, false]
        );
        // With a single leader, 1.0 beats both 1.105 and 3.0.
        let one = Racing { keep: 1, ..racing };
        assert_eq!(
            survivors(&errors, &completions, one, &monte_carlo),
            [true, false, false, false]
        );
    }

    #[test]
    fn runs_that_all_diverged_lose_to_any_finished_candidate() {
        assert!(beats(&[1.0, 2.0], &[f64::INFINITY, f64::INFINITY], 3.0));
        assert!(!beats(&[f64::INFINITY, 2.0], &[f64::INFINITY, 3.0], 3.0));
    }

    #[test]
    fn settings_are_checked() {
        let ok = Racing {
            keep: 10,
            confidence: 0.99,
            round: 10,
        };
        assert!(ok.check().is_ok());
        assert!((ok.claim_level() - 0.001).abs() < 1e-15);
        assert!(Racing { keep: 0, ..ok }.check().is_err());
        assert!(Racing { confidence: 1.0, ..ok }.check().is_err());
        assert!(Racing { round: 2, ..ok }.check().is_err());
    }
}
