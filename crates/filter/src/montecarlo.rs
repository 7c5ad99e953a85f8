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
        let per_set = (runs.end - runs.start) as usize;
        let items: Vec<(usize, u64)> = (0..sets.len())
            .flat_map(|s| runs.clone().map(move |r| (s, r)))
            .collect();
        let flat: Vec<RunOutcome> = self.pool.install(|| {
            items
                .par_iter()
                .with_max_len(1)
                .map(|&(s, r)| {
                    let outcome = experiment.run(&sets[s], r);
                    done();
                    outcome
                })
                .collect()
        });
        let mut out = Vec::with_capacity(sets.len());
        let mut it = flat.into_iter();
        for _ in 0..sets.len() {
            out.push(it.by_ref().take(per_set).collect());
        }
        out
    }
}
