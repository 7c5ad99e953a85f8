//! Criterion benches of the filter's hot parts: `cargo bench --workspace`.
//! Throughput is reported in node-steps (particles × nodes per propagation), or in
//! particles for the weight update and the resamplers.

use aligned_vec::{AVec, ConstAlign};
use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use netobs_dynamics::stream::seeded;
use netobs_dynamics::{KuramotoParams, Model, RosslerParams, VectorField};
use netobs_filter::precision::NormalPairs;
use netobs_filter::weights;
use netobs_filter::{Batch, FilterParams, Lanes, Lanes32, ParticleFilter, Particles, Precision, Resampler};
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
#[multiversion::multiversion(targets("x86_64+avx512f+avx512bw+avx512cd+avx512dq+avx512vl", "x86_64+avx2+fma",))]
fn propagate_dispatch<B: Batch>(
    particles: &mut Particles<B>,
    model: &Model,
    dt: f64,
    sigma: &[f64],
    normals: &mut B::Normals,
) {
    particles.propagate(None, model, dt, sigma, normals)
}

fn propagate_in<B: Batch>(c: &mut Criterion, precision: Precision) {
    let mut group = c.benchmark_group(format!("propagate_{}", precision.name()));
    for (name, model, dt, sigma) in [
        ("kuramoto15", kuramoto15(), 0.1, 0.1),
        ("rossler15", rossler15(), 0.01, 0.01),
    ] {
        let x0 = model.initial_state(1);
        let mut particles = Particles::<B>::new(500, &x0);
        let mut normals = B::Normals::from_rng(&mut seeded(2));
        let sigma = vec![sigma; model.dim()];
        group.throughput(Throughput::Elements((500 * model.dim()) as u64));
        group.bench_function(BenchmarkId::new(name, 500), |b| {
            b.iter(|| propagate_dispatch(&mut particles, &model, dt, &sigma, &mut normals))
        });
    }
    group.finish();
}

fn propagation(c: &mut Criterion) {
    propagate_in::<Lanes>(c, Precision::F64);
    propagate_in::<Lanes32>(c, Precision::F32);
}

/// One step's process noise for kuramoto15 with 500 particles (16 variables'
/// worth per batch of the 512 padded slots), dispatched like the step.
#[multiversion::multiversion(targets("x86_64+avx512f+avx512bw+avx512cd+avx512dq+avx512vl", "x86_64+avx2+fma",))]
fn draw_normals<B: Batch>(normals: &mut B::Normals, out: &mut [B]) {
    for variables in out.chunks_exact_mut(16) {
        normals.fill(variables);
    }
}

/// One step's f: the model on every batch of 512 particles, dispatched like the step.
#[multiversion::multiversion(targets("x86_64+avx512f+avx512bw+avx512cd+avx512dq+avx512vl", "x86_64+avx2+fma",))]
fn eval_batches<B: Batch>(model: &Model, x: &[Vec<B>], dx: &mut [B]) {
    for batch in x {
        model.eval(batch, dx);
    }
}

/// The two biggest parts of `propagate_*` (the rest is the Euler update, loads
/// and stores): drawing the noise and evaluating f, each for one whole step.
fn parts_in<B: Batch>(c: &mut Criterion, precision: Precision) {
    let mut group = c.benchmark_group(format!("parts_{}", precision.name()));
    let batches = 512 / B::WIDTH;
    let mut normals = B::Normals::from_rng(&mut seeded(3));
    let mut out = vec![B::constant(0.0); 16 * batches];
    group.throughput(Throughput::Elements((16 * 512) as u64));
    group.bench_function("normals_one_step", |b| {
        b.iter(|| draw_normals::<B>(&mut normals, &mut out))
    });
    let model = kuramoto15();
    let x: Vec<Vec<B>> = (0..batches)
        .map(|k| (0..15).map(|i| B::constant((i * 7 + k) as f64 * 0.37 - 2.0)).collect())
        .collect();
    let mut dx = vec![B::constant(0.0); 15];
    group.throughput(Throughput::Elements((15 * 512) as u64));
    group.bench_function("kuramoto15_f_one_step", |b| {
        b.iter(|| eval_batches(&model, &x, &mut dx))
    });
    group.finish();
}

fn parts(c: &mut Criterion) {
    parts_in::<Lanes>(c, Precision::F64);
    parts_in::<Lanes32>(c, Precision::F32);
}

fn filter_step_in<B: Batch>(c: &mut Criterion, precision: Precision) {
    let mut group = c.benchmark_group(format!("filter_step_{}", precision.name()));
    let model = kuramoto15();
    let x0 = model.initial_state(1);
    let config = FilterParams {
        precision,
        ..FilterParams::default()
    }
    .check()
    .unwrap();
    let mut rng = seeded(4);
    let mut pf = ParticleFilter::<_, B>::new(&model, config, 0.1, &x0, &[0, 14], &mut rng);
    let y = [x0[0], x0[14]];
    group.throughput(Throughput::Elements(500 * 15));
    group.bench_function("kuramoto15_500", |b| b.iter(|| pf.step(&y, &mut rng)));
    group.finish();
}

fn filter_step(c: &mut Criterion) {
    filter_step_in::<Lanes>(c, Precision::F64);
    filter_step_in::<Lanes32>(c, Precision::F32);
}

/// One step's weight update, dispatched like the step (which inlines it): the
/// log-likelihood of two measured variables added to zeroed log-weights (as
/// after a resampling), then the log-sum-exp normalisation and N_eff.
#[multiversion::multiversion(targets("x86_64+avx512f+avx512bw+avx512cd+avx512dq+avx512vl", "x86_64+avx2+fma",))]
fn weight_update_dispatch<E: Copy + Into<f64>>(
    measured: [&[E]; 2],
    y: [f64; 2],
    log_weights: &mut [f64],
    weights: &mut [f64],
) -> Option<weights::Normalised> {
    log_weights.fill(0.0);
    for (x, y) in measured.into_iter().zip(y) {
        weights::add_log_likelihood(log_weights, x, y, 0.5 / (0.1 * 0.1));
    }
    weights::normalise(log_weights, weights)
}

/// Kuramoto chain15 particles after 50 filter-free propagation steps from x0,
/// so the measured phases spread as a run's do; nodes 1 and 15 are measured.
fn weight_update_in<B: Batch>(c: &mut Criterion, precision: Precision) {
    let mut group = c.benchmark_group(format!("weight_update_{}", precision.name()));
    let model = kuramoto15();
    let x0 = model.initial_state(1);
    let mut particles = Particles::<B>::new(500, &x0);
    let mut normals = B::Normals::from_rng(&mut seeded(6));
    for _ in 0..50 {
        propagate_dispatch(&mut particles, &model, 0.1, &[0.1; 15], &mut normals);
    }
    // Cache-line aligned, as the filter's own buffers are.
    let zeros = || AVec::<f64, ConstAlign<64>>::from_iter(64, std::iter::repeat_n(0.0, 500));
    let (mut log_weights, mut weights) = (zeros(), zeros());
    let y = [x0[0] + 5.0, x0[14] + 5.0];
    group.throughput(Throughput::Elements(500));
    group.bench_function("kuramoto15_500", |b| {
        b.iter(|| {
            weight_update_dispatch(
                [particles.variable(0), particles.variable(14)],
                y,
                &mut log_weights,
                &mut weights,
            )
        })
    });
    group.finish();
}

fn weight_update(c: &mut Criterion) {
    weight_update_in::<Lanes>(c, Precision::F64);
    weight_update_in::<Lanes32>(c, Precision::F32);
}

/// The resampler compiled and dispatched like the filter step (which inlines it).
#[multiversion::multiversion(targets("x86_64+avx512f+avx512bw+avx512cd+avx512dq+avx512vl", "x86_64+avx2+fma",))]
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

criterion_group!(benches, propagation, parts, filter_step, weight_update, resamplers);
criterion_main!(benches);
