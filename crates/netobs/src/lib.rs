//! The netobs library front door. A caller fills a request (settings with the
//! study's defaults), calls one function with a [`Session`] (threads, journal,
//! progress, stop flag, warnings) and gets a plain result: its JSON document and
//! the numbers behind it. The command line and the Python module are both thin
//! front ends over this crate, so they share every default, every check and
//! every bit of every result.
//!
//! ```no_run
//! use netobs::{RankRequest, Session, rank};
//! let mut request = RankRequest { k: Some("2".into()), ..RankRequest::default() };
//! request.model.graph = Some("chain15".into());
//! let outcome = rank(&request, &Session::quiet())?;
//! println!("best: {:?}", outcome.document.sets[0].eta.sensors);
//! # Ok::<(), netobs::Error>(())
//! ```
#![forbid(unsafe_code)]

mod benchmarks;
mod convergence;
mod deltao;
mod error;
mod eval;
mod greedy;
pub mod journal;
mod merge;
mod rank;
mod records;
pub mod report;
mod session;
mod settings;
pub mod setup;
mod simulate;
mod structure;
mod sweep;
mod tune;

pub use benchmarks::{
    BURN_IN, BenchmarksDocument, BenchmarksRequest, ConfigRecord, RankingRecord, RowRecord, TablePrecision, TruthStart,
    benchmarks,
};
pub use convergence::{ConvergenceRecord, ConvergenceSetRecord};
pub use deltao::{DeltaoConfig, DeltaoDocument, DeltaoOutcome, GramianRecord, deltao};
pub use error::{Error, Result, render_names};
pub use eval::{EvalConfig, EvalDocument, Evaluation, evaluate};
pub use greedy::{Comparison, GreedyConfig, GreedyDocument, GreedyOutcome, SetEtaRecord, StepRecord, greedy};
pub use merge::merge;
pub use rank::{CorrelationRecord, MAX_SETS, RankConfig, RankDocument, RankOutcome, SetRecord, rank, rank_recalled};
pub use records::{
    EtaRecord, GraphRecord, HealthRecord, StructureRecord, Timing, VERSION, csv_number, sensor_labels,
    sensors_and_variables, to_json,
};
pub use session::Session;
/// The engine's types a front end meets in an outcome or a progress report.
pub mod engine {
    pub use netobs_dynamics::{SensorSet, StateLayout};
    pub use netobs_filter::quantile_sorted;
    pub use netobs_search::{Objective, Progress, Ranking, ranks};
    pub use netobs_topology::{Graph, shown};
}
pub use settings::{
    DeltaoRequest, Distance, Dynamics, EdgesInput, Estimator, EvalRequest, FilterSettings, GraphInput, GreedyRequest,
    ModelSettings, Normalize, PrecisionChoice, RacingSettings, RankRequest, Resample, WindowSettings,
};
pub use simulate::{Simulation, simulate};
pub use structure::{SetStructureRecord, StructureDocument, StructureOutcome, StructureRequest, structure};
pub use sweep::{
    DEFAULT_DRAWS, InterventionDocument, InterventionDrawRecord, InterventionRequest, RankDrawRecord, SummaryRecord,
    SweepConfig, SweepDocument, SweepRequest, Vary, intervention, sweep,
};
pub use tune::{
    CandidateRecord, MEASUREMENT_FACTORS, PROCESS_FACTORS, TUNE_RUNS, TuneConfigRecord, TuneDocument, TuneOutcome,
    TuneRequest, TuneRowRecord, tune,
};
