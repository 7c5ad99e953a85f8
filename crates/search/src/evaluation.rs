//! Running many sensor sets under supervision: progress, a journal of finished
//! work that an interrupted evaluation resumes from, and a stop request.
//!
//! The journal holds blocks (set, runs a..b); an outcome depends only on the seed,
//! the set and the run, so a recalled block is exactly what rerunning it would
//! give, and a resumed evaluation ends with the same numbers as an uninterrupted one.

use std::ops::Range;
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, Ordering};

use netobs_dynamics::{SensorSet, VectorField};
use netobs_filter::{Experiment, MonteCarlo, RunOutcome, Watch};

use crate::SearchError;

/// Progress of a long evaluation, in (set, run) items.
pub trait Progress: Sync {
    /// One item finished.
    fn advance(&self);
    /// `items` items finished at once (recalled from the journal).
    fn advance_by(&self, items: u64) {
        for _ in 0..items {
            self.advance();
        }
    }
    /// The total number of items changed (candidates were dropped).
    fn set_total(&self, total: u64);
}

/// No progress reporting.
#[derive(Debug, Clone, Copy)]
pub struct Silent;

impl Progress for Silent {
    fn advance(&self) {}
    fn set_total(&self, _: u64) {}
}

/// Progress of one part of a larger job: a total `t` the part sets reaches the
/// larger job as `before + t + after`, the items of the parts before and after it.
/// `after` may be an estimate; if it is never below the items that follow, the
/// job's total only shrinks.
pub struct PartProgress<'a> {
    pub inner: &'a dyn Progress,
    pub before: u64,
    pub after: u64,
}

impl std::fmt::Debug for PartProgress<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("PartProgress")
            .field("before", &self.before)
            .field("after", &self.after)
            .finish_non_exhaustive()
    }
}

impl Progress for PartProgress<'_> {
    fn advance(&self) {
        self.inner.advance();
    }
    fn advance_by(&self, items: u64) {
        self.inner.advance_by(items);
    }
    fn set_total(&self, total: u64) {
        self.inner.set_total(self.before + total + self.after);
    }
}

/// Finished blocks of runs, kept so that an interrupted evaluation loses nothing.
pub trait Journal: Sync {
    /// The outcomes of `runs` on `set` if a block exactly covering them was recorded.
    fn recall(&self, set: &SensorSet, runs: Range<u64>) -> Option<Vec<RunOutcome>>;
    /// Keeps a finished block; an error stops the evaluation.
    fn record(&self, set: &SensorSet, runs: Range<u64>, outcomes: &[RunOutcome]) -> Result<(), String>;
}

/// Keeps nothing.
#[derive(Debug, Clone, Copy)]
pub struct NoJournal;

impl Journal for NoJournal {
    fn recall(&self, _: &SensorSet, _: Range<u64>) -> Option<Vec<RunOutcome>> {
        None
    }
    fn record(&self, _: &SensorSet, _: Range<u64>, _: &[RunOutcome]) -> Result<(), String> {
        Ok(())
    }
}

/// What a long evaluation reports to and asks of its caller.
#[derive(Clone, Copy)]
pub struct Control<'a> {
    pub progress: &'a dyn Progress,
    pub journal: &'a dyn Journal,
    /// Set (e.g. by a signal handler) to stop starting new runs.
    pub stop: &'a AtomicBool,
}

impl std::fmt::Debug for Control<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Control")
            .field("stop", &self.stop)
            .finish_non_exhaustive()
    }
}

/// Never set: the stop flag of unsupervised evaluations.
static NEVER_STOP: AtomicBool = AtomicBool::new(false);

impl Control<'static> {
    /// No progress, no journal, no stop.
    pub fn unsupervised() -> Self {
        Control {
            progress: &Silent,
            journal: &NoJournal,
            stop: &NEVER_STOP,
        }
    }
}

impl<'a> Control<'a> {
    /// The same journal and stop request, another progress sink.
    pub fn with_progress(self, progress: &'a dyn Progress) -> Self {
        Control { progress, ..self }
    }
}

/// Runs `runs` of every set, taking recorded blocks from the journal and
/// recording every newly finished one. Returns each set's outcomes in run order,
/// or [`SearchError::Interrupted`] once a stop was requested (everything finished
/// before is in the journal).
pub fn evaluate<F: VectorField>(
    experiment: &Experiment<F>,
    monte_carlo: &MonteCarlo,
    sets: &[SensorSet],
    runs: Range<u64>,
    control: Control<'_>,
) -> Result<Vec<Vec<RunOutcome>>, SearchError> {
    let mut outcomes: Vec<Option<Vec<RunOutcome>>> =
        sets.iter().map(|s| control.journal.recall(s, runs.clone())).collect();
    let recalled = outcomes.iter().flatten().map(|o| o.len() as u64).sum();
    control.progress.advance_by(recalled);
    let todo: Vec<usize> = (0..sets.len()).filter(|&i| outcomes[i].is_none()).collect();
    if !todo.is_empty() {
        let todo_sets: Vec<SensorSet> = todo.iter().map(|&i| sets[i].clone()).collect();
        let watch = Recorder {
            control,
            sets: &todo_sets,
            runs: runs.clone(),
            failure: Mutex::new(None),
        };
        let fresh = monte_carlo.evaluate_watched(experiment, &todo_sets, runs, &watch);
        if let Some(reason) = watch.failure.into_inner().unwrap_or_else(|e| e.into_inner()) {
            return Err(SearchError::Journal(reason));
        }
        for (i, o) in todo.into_iter().zip(fresh) {
            outcomes[i] = o;
        }
    }
    outcomes
        .into_iter()
        .map(|o| o.ok_or(SearchError::Interrupted))
        .collect()
}

/// Forwards a [`MonteCarlo`] evaluation's events to a [`Control`].
struct Recorder<'a> {
    control: Control<'a>,
    sets: &'a [SensorSet],
    runs: Range<u64>,
    failure: Mutex<Option<String>>,
}

impl Recorder<'_> {
    fn failed(&self) -> bool {
        self.failure.lock().map_or(true, |f| f.is_some())
    }
}

impl Watch for Recorder<'_> {
    fn run_finished(&self) {
        self.control.progress.advance();
    }

    fn set_finished(&self, index: usize, outcomes: &[RunOutcome]) {
        if self.failed() {
            return;
        }
        if let Err(reason) = self
            .control
            .journal
            .record(&self.sets[index], self.runs.clone(), outcomes)
            && let Ok(mut failure) = self.failure.lock()
        {
            failure.get_or_insert(reason);
        }
    }

    fn stop_requested(&self) -> bool {
        self.control.stop.load(Ordering::Relaxed) || self.failed()
    }
}

#[cfg(test)]
mod tests {
    use std::collections::HashMap;

    use netobs_dynamics::{Model, VarMask};
    use netobs_filter::{Normalization, Ranges};

    use super::*;
    use crate::testing::experiment;
    use crate::{Racing, race};

    /// A journal in memory that asks to stop after `stop_after` new records.
    struct Memory<'a> {
        blocks: Mutex<HashMap<(u64, u64, u64), Vec<RunOutcome>>>,
        recorded: Mutex<usize>,
        stop_after: std::sync::atomic::AtomicUsize,
        stop: &'a AtomicBool,
    }

    impl Journal for Memory<'_> {
        fn recall(&self, set: &SensorSet, runs: Range<u64>) -> Option<Vec<RunOutcome>> {
            self.blocks
                .lock()
                .unwrap()
                .get(&(set.key(), runs.start, runs.end))
                .cloned()
        }
        fn record(&self, set: &SensorSet, runs: Range<u64>, outcomes: &[RunOutcome]) -> Result<(), String> {
            self.blocks
                .lock()
                .unwrap()
                .insert((set.key(), runs.start, runs.end), outcomes.to_vec());
            let mut recorded = self.recorded.lock().unwrap();
            *recorded += 1;
            if *recorded >= self.stop_after.load(Ordering::Relaxed) {
                self.stop.store(true, Ordering::Relaxed);
            }
            Ok(())
        }
    }

    /// chain6 with one single-node set per node, racing for the best 2 at 0.9 in rounds of 3.
    fn chain6_race() -> (Experiment<Model>, Vec<SensorSet>, Ranges, Racing) {
        let (experiment, _) = experiment("chain6");
        let layout = experiment.layout().clone();
        let sets: Vec<SensorSet> = (0..6)
            .map(|v| SensorSet::new(&[v], VarMask::all(&layout), &layout).unwrap())
            .collect();
        let ranges = Ranges::of(experiment.truth(), &layout, Normalization::PerNode).unwrap();
        let racing = Racing {
            keep: 2,
            confidence: 0.9,
            round: 3,
        };
        (experiment, sets, ranges, racing)
    }

    #[test]
    fn an_interrupted_race_resumed_from_its_journal_ends_as_an_uninterrupted_one() {
        let (experiment, sets, ranges, racing) = chain6_race();
        let mc = MonteCarlo::new(2).unwrap();
        let whole = race(&experiment, &mc, &sets, 12, racing, &ranges, Control::unsupervised()).unwrap();

        let stop = AtomicBool::new(false);
        let journal = Memory {
            blocks: Mutex::new(HashMap::new()),
            recorded: Mutex::new(0),
            stop_after: 4.into(),
            stop: &stop,
        };
        let control = Control {
            progress: &Silent,
            journal: &journal,
            stop: &stop,
        };
        let first = race(&experiment, &mc, &sets, 12, racing, &ranges, control);
        assert_eq!(first, Err(SearchError::Interrupted));
        let kept = journal.blocks.lock().unwrap().len();
        assert!((4..6 * 4).contains(&kept), "{kept} blocks kept");

        stop.store(false, Ordering::Relaxed);
        journal.stop_after.store(usize::MAX, Ordering::Relaxed);
        let resumed = race(&experiment, &mc, &sets, 12, racing, &ranges, control).unwrap();
        assert_eq!(resumed, whole);
        assert!(resumed.iter().any(|o| o.len() < 12), "some set was dropped by the race");
        // A third pass computes nothing: every block is recalled.
        let recorded_before = *journal.recorded.lock().unwrap();
        let again = race(&experiment, &mc, &sets, 12, racing, &ranges, control).unwrap();
        assert_eq!(again, whole);
        assert_eq!(*journal.recorded.lock().unwrap(), recorded_before);
    }

    /// A progress sink that records what it is told.
    #[derive(Default)]
    struct Recording {
        advanced: std::sync::atomic::AtomicU64,
        totals: Mutex<Vec<u64>>,
    }

    impl Progress for Recording {
        fn advance(&self) {
            self.advanced.fetch_add(1, Ordering::Relaxed);
        }
        fn set_total(&self, total: u64) {
            self.totals.lock().unwrap().push(total);
        }
    }

    #[test]
    fn a_part_shifts_its_totals_by_the_parts_around_it_and_passes_its_items_on() {
        let whole = Recording::default();
        let part = PartProgress {
            inner: &whole,
            before: 100,
            after: 80,
        };
        part.set_total(770);
        part.advance_by(5);
        part.advance();
        assert_eq!(whole.totals.into_inner().unwrap(), vec![950]);
        assert_eq!(whole.advanced.into_inner(), 6);
    }

    #[test]
    fn the_progress_total_shrinks_as_racing_drops_sets_and_ends_at_the_runs_done() {
        let (experiment, sets, ranges, racing) = chain6_race();
        let progress = Recording::default();
        let control = Control {
            progress: &progress,
            ..Control::unsupervised()
        };
        let mc = MonteCarlo::new(2).unwrap();
        let outcomes = race(&experiment, &mc, &sets, 12, racing, &ranges, control).unwrap();
        let done: u64 = outcomes.iter().map(|o| o.len() as u64).sum();
        let totals = progress.totals.into_inner().unwrap();
        assert_eq!(totals[0], 6 * 12);
        assert!(totals.windows(2).all(|w| w[1] <= w[0]), "totals {totals:?}");
        assert!(done < 6 * 12, "some set was dropped");
        assert_eq!(*totals.last().unwrap(), done, "the bar ends full");
        assert_eq!(progress.advanced.into_inner(), done);
    }

    #[test]
    fn a_journal_that_cannot_record_stops_the_evaluation_with_its_reason() {
        struct Broken;
        impl Journal for Broken {
            fn recall(&self, _: &SensorSet, _: Range<u64>) -> Option<Vec<RunOutcome>> {
                None
            }
            fn record(&self, _: &SensorSet, _: Range<u64>, _: &[RunOutcome]) -> Result<(), String> {
                Err("disk full".into())
            }
        }
        let (experiment, _) = experiment("chain4");
        let layout = experiment.layout().clone();
        let sets: Vec<SensorSet> = (0..4)
            .map(|v| SensorSet::new(&[v], VarMask::all(&layout), &layout).unwrap())
            .collect();
        let control = Control {
            journal: &Broken,
            ..Control::unsupervised()
        };
        let mc = MonteCarlo::new(1).unwrap();
        let result = evaluate(&experiment, &mc, &sets, 0..3, control);
        assert_eq!(result, Err(SearchError::Journal("disk full".into())));
    }
}
