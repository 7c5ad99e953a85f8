//! Criterion benches of the filter's hot parts: `cargo bench -p netobs-filter`.
//! Throughput is reported in node-steps (particles × nodes per propagation).

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use netobs_dynamics::stream::seeded;
use netobs_dynamics::{KuramotoParams, Model, RosslerParams, Scalar, VectorField};
use netobs_filter::normal::{BLOCK, NormalLanes};
use netobs_filter::{FilterParams, Lanes, ParticleFilter, Particles, Resampler};
use netobs_topology::Graph;
use rand::RngExt;

fn kuramoto15() -> Model {
    let g = Graph::from_spec_str("chain15").unwrap();
    Model::Kuramoto(KuramotoParams::default().check(&g, 0).unwrap())
}

fn rossler15() -> Model {
    let g = Graph::from_spec_str("chain15").unwrap();
    Model::Rossler(RosslerParams::default().check(&g).unwrap())
}

/// Propagation compiled for the same feature levels as the filter step (and
/// chosen at run time the same way), so the bench measures the code a run uses.
#[multiversion::multiversion(targets(
    "x86_64+avx512f+avx512bw+avx512cd+avx512dq+avx512vl",
    "x86_64+avx2+fma",
    "x86_64+sse4.1",
))]
fn propagate_dispatch(particles: &mut Particles, model: &Model, dt: f64, sigma: f64, normals: &mut NormalLanes) {
    particles.propagate(model, dt, sigma, normals)
}

fn propagation(c: &mut Criterion) {
    let mut group = c.benchmark_group("propagate");
    for (name, model, dt, sigma) in [
        ("kuramoto15", kuramoto15(), 0.1, 0.1),
        ("rossler15", rossler15(), 0.01, 0.01),
    ] {
        let x0 = model.initial_state(1);
        let mut particles = Particles::new(500, &x0);
        let mut normals = NormalLanes::from_rng(&mut seeded(2));
        group.throughput(Throughput::Elements((500 * model.dim()) as u64));
        group.bench_function(BenchmarkId::new(name, 500), |b| {
            b.iter(|| propagate_dispatch(&mut particles, &model, dt, sigma, &mut normals))
        });
    }
    group.finish();
}

#[inline(never)]
fn lanes_sin(x: Lanes) -> Lanes {
    x.sin()
}

#[inline(never)]
fn normal_block(g: &mut NormalLanes, out: &mut [f64; BLOCK]) {
    g.fill_block(out)
}

fn parts(c: &mut Criterion) {
    let mut group = c.benchmark_group("parts");
    let model = kuramoto15();
    let x: Vec<Lanes> = (0..15).map(|i| Lanes::constant(i as f64 * 0.3)).collect();
    let mut dx = x.clone();
    group.throughput(Throughput::Elements(15 * 8));
    group.bench_function("kuramoto15_eval_lanes", |b| b.iter(|| model.eval(&x, &mut dx)));
    let angles = Lanes(std::array::from_fn(|i| i as f64 * 0.37 - 1.0));
    group.throughput(Throughput::Elements(8));
    group.bench_function("lanes_sin", |b| b.iter(|| lanes_sin(std::hint::black_box(angles))));
    let mut normals = NormalLanes::from_rng(&mut seeded(3));
    let mut block = [0.0; BLOCK];
    group.throughput(Throughput::Elements(BLOCK as u64));
    group.bench_function("normal_block", |b| b.iter(|| normal_block(&mut normals, &mut block)));
    group.finish();
}

fn filter_step(c: &mut Criterion) {
    let mut group = c.benchmark_group("filter_step");
    let model = kuramoto15();
    let x0 = model.initial_state(1);
    let config = FilterParams::default().check().unwrap();
    let mut rng = seeded(4);
    let mut pf = ParticleFilter::new(&model, config, 0.1, &x0, &[0, 14], &mut rng);
    let y = [x0[0], x0[14]];
    group.throughput(Throughput::Elements(500 * 15));
    group.bench_function("kuramoto15_500", |b| b.iter(|| pf.step(&y, &mut rng)));
    group.finish();
}

/// The resampler compiled and dispatched like the filter step (which inlines it).
#[multiversion::multiversion(targets(
    "x86_64+avx512f+avx512bw+avx512cd+avx512dq+avx512vl",
    "x86_64+avx2+fma",
    "x86_64+sse4.1",
))]
fn resample_dispatch(
    scheme: Resampler,
    weights: &[f64],
    ancestors: &mut [usize],
    scratch: &mut [f64],
    rng: &mut rand_pcg::Pcg64,
) {
    scheme.resample(weights, ancestors, scratch, rng)
}

/// 500 weights: `flat` ∝ U(0,1) (N_eff ≈ 0.75 N, each particle ≈ one copy) and
/// `skewed` ∝ U(0,1)⁴ (N_eff ≈ 0.36 N, like the filter's weights when N_eff has
/// fallen below N/2 and it resamples). Each iteration takes the next of 64 weight
/// vectors, as the filter sees new weights every step: with one fixed vector the
/// branch predictor learns the walk's pattern and branchy code looks too fast.
fn resamplers(c: &mut Criterion) {
    let mut group = c.benchmark_group("resample");
    let mut rng = seeded(5);
    let mut ancestors = vec![0; 500];
    let mut scratch = vec![0.0; 1000];
    group.throughput(Throughput::Elements(500));
    for (label, power) in [("flat", 1), ("skewed", 4)] {
        let sets: Vec<Vec<f64>> = (0..64)
            .map(|_| {
                let raw: Vec<f64> = (0..500).map(|_| rng.random::<f64>().powi(power)).collect();
                let total: f64 = raw.iter().sum();
                raw.iter().map(|w| w / total).collect()
            })
            .collect();
        for scheme in Resampler::NAMES.map(|n| Resampler::by_name(n).unwrap()) {
            let mut next = sets.iter().cycle();
            group.bench_function(BenchmarkId::new(scheme.name(), label), |b| {
                b.iter(|| {
                    let weights = next.next().expect("cycle");
                    resample_dispatch(scheme, weights, &mut ancestors, &mut scratch, &mut rng)
                })
            });
        }
    }
    group.finish();
}

criterion_group!(benches, propagation, parts, filter_step, resamplers);
criterion_main!(benches);
