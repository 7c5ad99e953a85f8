//! Small experiments for the unit tests.

use netobs_dynamics::{Frequencies, KuramotoParams, Model, TimeGrid};
use netobs_filter::{Experiment, FilterParams, Precision, Resampler};
use netobs_topology::Graph;

use crate::Heuristics;

/// A Kuramoto network on `graph` with 32 particles over 10 s, seed 3.
pub fn experiment(graph: &str) -> (Experiment<Model>, Heuristics) {
    let g = Graph::from_spec_str(graph).unwrap();
    let model = Model::Kuramoto(
        KuramotoParams {
            coupling: 0.1,
            frequencies: Frequencies::Reference,
        }
        .check(&g, 3)
        .unwrap(),
    );
    let filter = FilterParams {
        particles: 32,
        threshold: 0.5,
        resampler: Resampler::Systematic,
        sigma_w: 0.1.into(),
        sigma_v: 0.1,
        precision: Precision::F64,
        ..FilterParams::default()
    }
    .check()
    .unwrap();
    let x0 = model.initial_state(3);
    let grid = TimeGrid::new(10.0, 0.1).unwrap();
    let h = Heuristics::new(&g, model.node_parameter().map(|p| p.values));
    (
        Experiment::new(model.clone(), model.layout(), &x0, grid, filter, 3).unwrap(),
        h,
    )
}
