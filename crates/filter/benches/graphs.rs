//! Filter run time on weighted and directed graphs against the unweighted graph
//! of the same topology: `cargo bench --workspace --bench graphs`. The three
//! graphs are timed alternately, run for run, and the table gives the median
//! seconds per run of each and the ratios (docs/PERFORMANCE.md):
//! - unweighted: the graph as its spec builds it;
//! - weighted: every edge with one weight from U(0.5, 1.5) (still one evaluation
//!   per edge, plus a multiplication);
//! - directed: every edge's two arcs with different weights (the costliest
//!   directed case: one evaluation per arc, as a digraph of the same arc count).
//!
//! The particle filter on chain15 (Kuramoto, N_p 500, f32, 100 s) and the
//! ensemble Kalman filter on ba:200:2:1 (Kuramoto, 100 members, f64, localised
//! R = 2, 20 s).
#![allow(clippy::print_stdout)]

use std::hint::black_box;
use std::time::Instant;

use netobs_dynamics::stream::seeded;
use netobs_dynamics::{KuramotoParams, Model, SensorSet, TimeGrid, VarMask};
use netobs_filter::{Experiment, FilterKind, FilterParams, HopDistances, Precision};
use netobs_topology::{EdgeInput, Graph, GraphInputs};
use rand::RngExt;

/// The three graphs on `spec`'s topology.
fn graphs(spec: &str) -> [(&'static str, Graph); 3] {
    let plain = Graph::from_spec_str(spec).unwrap();
    let mut rng = seeded(11);
    let mut weight = || rng.random_range(0.5..1.5);
    let inputs = |edges: Vec<EdgeInput>| GraphInputs {
        name: spec.to_string(),
        nodes: plain.node_count(),
        edges,
        ..GraphInputs::default()
    };
    let weighted = plain
        .edges()
        .iter()
        .map(|&(u, v)| EdgeInput {
            weight: weight(),
            ..EdgeInput::plain(u, v)
        })
        .collect();
    let directed = plain
        .edges()
        .iter()
        .flat_map(|&(u, v)| [(u, v), (v, u)])
        .map(|(s, t)| EdgeInput {
            undirected: false,
            weight: weight(),
            ..EdgeInput::plain(s, t)
        })
        .collect();
    let weighted = Graph::from_edge_inputs(inputs(weighted)).unwrap();
    let directed = Graph::from_edge_inputs(inputs(directed)).unwrap();
    assert!(directed.is_directed() && directed.pairs().is_empty());
    [("unweighted", plain), ("weighted", weighted), ("directed", directed)]
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() {
    let rounds: usize = std::env::var("ROUNDS").ok().and_then(|r| r.parse().ok()).unwrap_or(9);
    let features: Vec<&str> = [
        ("avx512f", std::arch::is_x86_feature_detected!("avx512f")),
        ("avx2", std::arch::is_x86_feature_detected!("avx2")),
        ("fma", std::arch::is_x86_feature_detected!("fma")),
    ]
    .iter()
    .filter(|(_, on)| *on)
    .map(|(n, _)| *n)
    .collect();
    println!(
        "CPU features: {}; {rounds} alternating rounds, one filter run each",
        features.join(" ")
    );
    println!(
        "| filter, graph | unweighted s/run | weighted s/run | directed s/run | weighted ratio | directed ratio |"
    );
    println!("|---|---|---|---|---|---|");
    let pf = FilterParams {
        precision: Precision::F32,
        ..FilterParams::default()
    };
    let enkf = FilterParams {
        particles: 100,
        precision: Precision::F64,
        kind: FilterKind::EnsembleKalman {
            localize: Some(2.0),
            inflation: 1.0,
        },
        ..FilterParams::default()
    };
    for (label, spec, params, horizon, sensors) in [
        ("PF, chain15", "chain15", pf, 100.0, "1,15"),
        ("EnKF, ba:200:2:1", "ba:200:2:1", enkf, 20.0, "1,50,100,150"),
    ] {
        let experiments: Vec<Experiment<Model>> = graphs(spec)
            .iter()
            .map(|(_, graph)| {
                let model = Model::Kuramoto(KuramotoParams::default().check(graph, 0).unwrap());
                let x0 = model.initial_state(0);
                let grid = TimeGrid::new(horizon, 0.1).unwrap();
                let experiment =
                    Experiment::new(model.clone(), model.layout(), &x0, grid, params.check().unwrap(), 0).unwrap();
                match params.kind {
                    FilterKind::EnsembleKalman { .. } => experiment
                        .with_hop_distances(HopDistances::new(graph.node_count(), graph.skeleton_hops()))
                        .unwrap(),
                    FilterKind::Particle => experiment,
                }
            })
            .collect();
        let layout = experiments[0].layout().clone();
        let set = SensorSet::parse(sensors, VarMask::single(0), &layout).unwrap();
        let mut times = vec![Vec::new(); 3];
        for r in 0..rounds as u64 {
            for (experiment, times) in experiments.iter().zip(&mut times) {
                let t = Instant::now();
                black_box(experiment.run(&set, r));
                times.push(t.elapsed().as_secs_f64());
            }
        }
        let m: Vec<f64> = times.into_iter().map(median).collect();
        println!(
            "| {label} | {:.4} | {:.4} | {:.4} | {:.3}× | {:.3}× |",
            m[0],
            m[1],
            m[2],
            m[1] / m[0],
            m[2] / m[0]
        );
    }
}
