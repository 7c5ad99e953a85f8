//! Filter run time of model files against the compiled models they restate
//! (chain15, N_p 500, both precisions): `cargo bench --workspace --bench
//! model_files`. The two are timed alternately, run for run, and the table gives
//! the median seconds per run of each and their ratio (docs/PERFORMANCE.md).
#![allow(clippy::print_stdout)]

use std::hint::black_box;
use std::sync::Arc;
use std::time::Instant;

use netobs_dynamics::{KuramotoParams, Model, ModelSpec, RosslerParams, SensorSet, TimeGrid, VarMask};
use netobs_filter::{Experiment, FilterParams, Precision};
use netobs_topology::Graph;

fn spec(name: &str) -> Arc<ModelSpec> {
    let path = format!("{}/../../configs/models/{name}.toml", env!("CARGO_MANIFEST_DIR"));
    Arc::new(ModelSpec::parse(&path, &std::fs::read_to_string(&path).unwrap()).unwrap())
}

fn experiment(model: &Model, horizon: f64, dt: f64, sigma_w: f64, precision: Precision) -> Experiment<Model> {
    let filter = FilterParams {
        sigma_w: sigma_w.into(),
        precision,
        ..FilterParams::default()
    }
    .check()
    .unwrap();
    let x0 = model.initial_state(0);
    let grid = TimeGrid::new(horizon, dt).unwrap();
    Experiment::new(model.clone(), model.layout(), &x0, grid, filter, 0).unwrap()
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() {
    let rounds: usize = std::env::var("ROUNDS").ok().and_then(|r| r.parse().ok()).unwrap_or(9);
    let chain = Graph::from_spec_str("chain15").unwrap();
    let cases = [
        (
            "kuramoto",
            Model::Kuramoto(KuramotoParams::default().check(&chain, 0).unwrap()),
            Model::File(spec("kuramoto").bind(&chain, 0).unwrap()),
            (100.0, 0.1, 0.1),
            "1,15",
        ),
        (
            "rossler",
            Model::Rossler(RosslerParams::default().check(&chain).unwrap()),
            Model::File(spec("rossler").bind(&chain, 0).unwrap()),
            (20.0, 0.01, 0.01),
            "4,10",
        ),
    ];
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
    println!("| model (chain15, N_p 500) | precision | steps | built-in s/run | model file s/run | ratio |");
    println!("|---|---|---|---|---|---|");
    for (name, builtin, file, (horizon, dt, sigma_w), sensors) in &cases {
        for precision in [Precision::F64, Precision::F32] {
            let a = experiment(builtin, *horizon, *dt, *sigma_w, precision);
            let b = experiment(file, *horizon, *dt, *sigma_w, precision);
            let layout = a.layout().clone();
            let set = SensorSet::parse(
                sensors,
                VarMask::single(if *name == "rossler" { 1 } else { 0 }),
                &layout,
            )
            .unwrap();
            assert_eq!(a.run(&set, 0), b.run(&set, 0), "the two compute the same bits");
            let (mut ta, mut tb) = (Vec::new(), Vec::new());
            for r in 0..rounds as u64 {
                let t = Instant::now();
                black_box(a.run(&set, r + 1));
                ta.push(t.elapsed().as_secs_f64());
                let t = Instant::now();
                black_box(b.run(&set, r + 1));
                tb.push(t.elapsed().as_secs_f64());
            }
            let (ma, mb) = (median(ta), median(tb));
            println!(
                "| {name} | {} | {} | {ma:.4} | {mb:.4} | {:.2}× |",
                precision.name(),
                a.truth().len() - 1,
                mb / ma
            );
        }
    }
}
