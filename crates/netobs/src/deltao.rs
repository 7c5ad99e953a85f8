//! The Lie-derivative observability coefficient δ_o of a sensor set averaged
//! along the truth, with the Gramian and the structural check.

use std::time::Instant;

use netobs_dynamics::{SensorSet, VarMask, simulate};
use netobs_observability::{DependencyGraph, global_delta_o, gramian};
use serde::{Deserialize, Serialize};

use crate::error::Result;
use crate::records::{Timing, VERSION, csv_number, sensors_and_variables};
use crate::session::Session;
use crate::settings::DeltaoRequest;
use crate::setup::{ModelRecord, ModelSetup};

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct DeltaoConfig {
    #[serde(flatten)]
    pub model: ModelRecord,
    pub sensors: Vec<usize>,
    pub variables: Vec<String>,
    pub transient: f64,
    pub stride: usize,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct GramianRecord {
    pub lambda_min: f64,
    pub lambda_max: f64,
    pub trace: f64,
    pub log_det: Option<f64>,
    pub ratio: f64,
}

/// The result document of `deltao`.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct DeltaoDocument {
    pub delta_o: f64,
    pub delta_o_svd: f64,
    pub resolvable: bool,
    pub svd_resolvable: bool,
    pub resolvable_fraction: f64,
    pub samples: usize,
    pub gramian: GramianRecord,
    pub structurally_observable: bool,
    /// The fewest measured states (the state-level dependency graph's count).
    pub minimum_sensors: usize,
    /// The graph's sink components (1-based) the set's nodes miss.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub missed_sinks: Vec<usize>,
    pub config: DeltaoConfig,
    pub version: String,
    pub timing: Timing,
}

impl DeltaoDocument {
    /// result.csv's header: the set's scores.
    pub const CSV_COLUMNS: [&'static str; 13] = [
        "delta_o",
        "delta_o_svd",
        "resolvable",
        "svd_resolvable",
        "resolvable_fraction",
        "samples",
        "gramian_lambda_min",
        "gramian_lambda_max",
        "gramian_trace",
        "gramian_log_det",
        "gramian_ratio",
        "structurally_observable",
        "minimum_sensors",
    ];

    /// result.csv's one row, in [`Self::CSV_COLUMNS`]' order.
    pub fn csv_rows(&self) -> Vec<Vec<String>> {
        let g = &self.gramian;
        vec![vec![
            csv_number(Some(self.delta_o)),
            csv_number(Some(self.delta_o_svd)),
            self.resolvable.to_string(),
            self.svd_resolvable.to_string(),
            csv_number(Some(self.resolvable_fraction)),
            self.samples.to_string(),
            csv_number(Some(g.lambda_min)),
            csv_number(Some(g.lambda_max)),
            csv_number(Some(g.trace)),
            csv_number(g.log_det),
            csv_number(Some(g.ratio)),
            self.structurally_observable.to_string(),
            self.minimum_sensors.to_string(),
        ]]
    }
}

/// δ_o of a set: the document, the set and what it measures.
#[derive(Debug)]
pub struct DeltaoOutcome {
    pub document: DeltaoDocument,
    pub set: SensorSet,
    pub measure: VarMask,
    pub model: ModelSetup,
}

/// δ_o, the Gramian and the structural check of `request.sensors`.
pub fn deltao(request: &DeltaoRequest, session: &Session<'_>) -> Result<DeltaoOutcome> {
    let started = Instant::now();
    let model = ModelSetup::new(&request.model)?;
    let layout = model.model.layout();
    let measure_spec = request.measure.clone().unwrap_or_else(|| model.default_measure());
    let measure = VarMask::parse(&measure_spec, &layout)?;
    let set = model.sensor_set(request.sensors.as_deref(), measure)?;
    let transient = model.transient(request.window.transient)?;
    let transient_steps = (transient / model.grid.dt()).round() as usize;
    session.warn_all(&model.graph_warnings());
    let truth = simulate(&model.model, &model.x0, model.grid);
    let outputs = set.measured_states(&layout);
    let delta = global_delta_o(&model.model, &truth, &outputs, transient_steps, request.window.stride)?;
    let w = gramian(&model.model, &truth, &outputs, transient_steps..truth.len())?;
    let dependencies = DependencyGraph::from_field(&model.model, model.record.seed)?;
    let structural = dependencies.check(&outputs)?;
    let (sensors, variables) = sensors_and_variables(&set, &layout);
    let document = DeltaoDocument {
        delta_o: delta.delta_o,
        delta_o_svd: delta.delta_o_svd,
        resolvable: delta.resolvable,
        svd_resolvable: delta.svd_resolvable,
        resolvable_fraction: delta.resolvable_fraction,
        samples: delta.samples,
        gramian: GramianRecord {
            lambda_min: w.lambda_min,
            lambda_max: w.lambda_max,
            trace: w.trace,
            log_det: w.log_det,
            ratio: w.ratio,
        },
        structurally_observable: structural.is_observable(),
        minimum_sensors: dependencies.minimum_sensors(),
        missed_sinks: crate::greedy::one_based(
            &netobs_topology::Structure::of(&model.graph).missed_sinks(&set.nodes()),
        ),
        config: DeltaoConfig {
            model: model.record.clone(),
            sensors,
            variables,
            transient,
            stride: request.window.stride,
        },
        version: VERSION.into(),
        timing: Timing {
            wall_seconds: started.elapsed().as_secs_f64(),
            threads: std::thread::available_parallelism().map_or(1, usize::from),
        },
    };
    Ok(DeltaoOutcome {
        document,
        set,
        measure,
        model,
    })
}
