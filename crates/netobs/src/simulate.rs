//! The RK4 truth trajectory of a model.

use serde::{Deserialize, Serialize};

use crate::error::Result;
use crate::records::VERSION;
use crate::session::Session;
use crate::settings::ModelSettings;
use crate::setup::{ModelRecord, ModelSetup};

/// A trajectory sampled every dt (the document `simulate --json` writes).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Simulation {
    pub config: ModelRecord,
    /// The state variables' names (`x1`, `y2`, …), in column order.
    #[serde(rename = "variables")]
    pub names: Vec<String>,
    /// Each node's variables (`x`, `y`, `z`); the columns run node by node.
    pub node_variables: Vec<String>,
    /// A graph file's node labels, node 1 first.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub labels: Option<Vec<String>>,
    pub dt: f64,
    /// Sample times, t_0 = 0 first.
    #[serde(rename = "t")]
    pub times: Vec<f64>,
    /// One row per sample, one column per state variable.
    pub states: Vec<Vec<f64>>,
    pub version: String,
}

/// Simulates the truth `settings` describe.
pub fn simulate(settings: &ModelSettings, session: &Session<'_>) -> Result<Simulation> {
    let model = ModelSetup::new(settings)?;
    session.warn_all(&model.graph_warnings());
    let trajectory = netobs_dynamics::simulate(&model.model, &model.x0, model.grid);
    Ok(Simulation {
        config: model.record.clone(),
        version: VERSION.into(),
        times: (0..trajectory.len()).map(|k| trajectory.time(k)).collect(),
        states: trajectory.states().map(<[f64]>::to_vec).collect(),
        names: model.model.layout().state_names(),
        node_variables: model.model.layout().variables().to_vec(),
        labels: model.graph.labels().map(<[String]>::to_vec),
        dt: model.grid.dt(),
    })
}
