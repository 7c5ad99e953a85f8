//! Monte Carlo evaluation of many sensor sets on the experiment's own thread pool.

use std::ops::Range;

use netobs_dynamics::{SensorSet, VectorField};
use rayon::prelude::*;

use crate::{Experiment, FilterError, RunOutcome};

/// A rayon pool of a fixed size. Work is split into (set, run) items whose results
/// depend only on their keys, so the output is identical for any thread count.
#[derive(Debug)]
pub struct MonteCarlo {
    pool: rayon::ThreadPool,
}

impl MonteCarlo {
    /// `threads = 0` uses every core.
    pub fn new(threads: usize) -> Result<Self, FilterError> {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .thread_name(|i| format!("netobs-worker-{i}"))
            .build()
            .map_err(|e| FilterError::ThreadPool {
                threads,
                reason: e.to_string(),
            })?;
        Ok(MonteCarlo { pool })
    }

    pub fn threads(&self) -> usize {
        self.pool.current_num_threads()
    }

    /// Runs `work` inside this pool, so its rayon calls use these threads.
    pub fn install<T: Send>(&self, work: impl FnOnce() -> T + Send) -> T {
        self.pool.install(work)
    }

    /// Runs `runs` of every set; `done` is called once per finished (set, run) item.
    /// Returns one vector of outcomes per set, in run order.
    pub fn evaluate<F: VectorField>(
        &self,
        experiment: &Experiment<F>,
        sets: &[SensorSet],
        runs: Range<u64>,
        done: &(dyn Fn() + Sync),
    ) -> Vec<Vec<RunOutcome>> {
        struct Count<'a>(&'a (dyn Fn() + Sync));
        impl Watch for Count<'_> {
            fn run_finished(&self) {
                (self.0)()
            }
        }
        self.evaluate_watched(experiment, sets, runs, &Count(done))
            .into_iter()
            .map(|set| set.expect("nothing asks this evaluation to stop"))
            .collect()
    }

    /// Runs `runs` of every set, telling `watch` of every finished item and set and
    /// starting no new item once it asks to stop. Returns each set's outcomes in
    /// run order, `None` for sets not finished because of a stop.
    pub fn evaluate_watched<F: VectorField>(
        &self,
        experiment: &Experiment<F>,
        sets: &[SensorSet],
        runs: Range<u64>,
        watch: &dyn Watch,
    ) -> Vec<Option<Vec<RunOutcome>>> {
        self.pool.install(|| {
            sets.par_iter()
                .with_max_len(1)
                .enumerate()
                .map(|(index, set)| {
                    let outcomes = (0..(runs.end - runs.start) as usize)
                        .into_par_iter()
                        .with_max_len(1)
                        .map(|i| {
                            let r = runs.start + i as u64;
                            if watch.stop_requested() {
                                return None;
                            }
                            let outcome = experiment.run(set, r);
                            watch.run_finished();
                            Some(outcome)
                        })
                        .collect::<Option<Vec<RunOutcome>>>()?;
                    watch.set_finished(index, &outcomes);
                    Some(outcomes)
                })
                .collect()
        })
    }
}

/// What a long evaluation reports as work finishes, and asks before it starts more.
pub trait Watch: Sync {
    /// One (set, run) item finished.
    fn run_finished(&self) {}
    /// Every run of set `index` finished.
    fn set_finished(&self, _index: usize, _outcomes: &[RunOutcome]) {}
    /// True once no new item should start (an interrupt, or a failed journal write).
    fn stop_requested(&self) -> bool {
        false
    }
}
