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

impl Simulation {
    /// trajectory.csv's header: `t`, then the state variables.
    pub fn csv_columns(&self) -> Vec<&str> {
        std::iter::once("t")
            .chain(self.names.iter().map(String::as_str))
            .collect()
    }

    /// trajectory.csv's rows, one per sample: the time to the decimals that
    /// print every multiple of dt exactly, then the state.
    pub fn csv_rows(&self) -> Vec<Vec<String>> {
        let decimals = step_decimals(self.dt);
        self.times
            .iter()
            .zip(&self.states)
            .map(|(t, x)| {
                let mut row = Vec::with_capacity(x.len() + 1);
                row.push(format!("{t:.decimals$}"));
                row.extend(x.iter().map(f64::to_string));
                row
            })
            .collect()
    }
}

/// Decimals that print every multiple of `dt` exactly (0.1 → 1, 0.025 → 3).
fn step_decimals(dt: f64) -> usize {
    (0..12)
        .find(|&p| {
            let scaled = dt * 10f64.powi(p as i32);
            (scaled - scaled.round()).abs() < 1e-9 * scaled.max(1.0)
        })
        .unwrap_or(12)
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
