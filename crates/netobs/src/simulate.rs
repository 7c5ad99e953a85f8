//! The RK4 truth trajectory of a model.

use crate::error::Result;
use crate::session::Session;
use crate::settings::ModelSettings;
use crate::setup::ModelSetup;

/// A trajectory sampled every dt.
#[derive(Debug, Clone)]
pub struct Simulation {
    /// Sample times, t_0 = 0 first.
    pub times: Vec<f64>,
    /// One row per sample, one column per state variable.
    pub states: Vec<Vec<f64>>,
    /// The state variables' names (`x1`, `y2`, …), in column order.
    pub names: Vec<String>,
    pub dt: f64,
}

/// Simulates the truth `settings` describe.
pub fn simulate(settings: &ModelSettings, session: &Session<'_>) -> Result<Simulation> {
    let model = ModelSetup::new(settings)?;
    session.warn_all(&model.graph_warnings());
    let trajectory = netobs_dynamics::simulate(&model.model, &model.x0, model.grid);
    Ok(Simulation {
        times: (0..trajectory.len()).map(|k| trajectory.time(k)).collect(),
        states: trajectory.states().map(<[f64]>::to_vec).collect(),
        names: model.model.layout().state_names(),
        dt: model.grid.dt(),
    })
}
