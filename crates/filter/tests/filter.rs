//! The filter against exact answers: a Kalman filter on a linear-Gaussian model,
//! divergence without NaN, and the Monte Carlo score on a Kuramoto chain.

use crate::common;

use netobs_dynamics::stream::seeded;
use netobs_dynamics::{KuramotoParams, Model, Scalar, SensorSet, TimeGrid, VarMask, VectorField};
use netobs_filter::{
    Batch, EtaScore, Experiment, FilterParams, InnovationTests, Lanes, Lanes32, MonteCarlo, Normalization,
    ParticleFilter, Precision, Ranges, Resampler, StepOutcome, chi_squared_p_value,
};
use netobs_topology::Graph;
use rand_distr::{Distribution, Normal};

/// ẋ = a x.
struct Linear(f64);

impl VectorField for Linear {
    fn dim(&self) -> usize {
        1
    }
    fn eval<S: Scalar>(&self, x: &[S], dx: &mut [S]) {
        dx[0] = x[0].scale(self.0);
    }
}

/// RMS difference between the particle filter's mean and the exact Kalman mean on
/// x_k = (1 + aΔt) x_{k−1} + w_k, y_k = x_k + v_k, with x_0 known exactly.
fn pf_vs_kalman_rms<B: Batch>(particles: usize, resampler: Resampler, seed: u64) -> (f64, f64) {
    let (a, dt, sw, sv, steps) = (-0.5, 0.1, 0.3, 0.2, 300);
    let phi = 1.0 + a * dt;
    let mut rng = seeded(seed);
    let w = Normal::new(0.0, sw).unwrap();
    let v = Normal::new(0.0, sv).unwrap();
    let config = FilterParams {
        particles,
        threshold: 0.5,
        resampler,
        sigma_w: sw.into(),
        sigma_v: sv,
        precision: Precision::F64,
        ..FilterParams::default()
    }
    .check()
    .unwrap();
    let model = Linear(a);
    let mut pf_rng = seeded(seed + 1000);
    let mut pf = ParticleFilter::<_, B>::new(&model, config, dt, &[1.0], &[0], &mut pf_rng);
    let (mut x, mut m, mut p) = (1.0, 1.0, 0.0);
    let mut sum_sq = 0.0;
    let mut sum_var = 0.0;
    for _ in 0..steps {
        x = phi * x + w.sample(&mut rng);
        let y = x + v.sample(&mut rng);
        m *= phi;
        p = phi * phi * p + sw * sw;
        let gain = p / (p + sv * sv);
        m += gain * (y - m);
        p *= 1.0 - gain;
        assert!(matches!(pf.step(&[y], &mut pf_rng), StepOutcome::Updated { .. }));
        let d = pf.estimate()[0] - m;
        sum_sq += d * d;
        sum_var += p;
    }
    ((sum_sq / steps as f64).sqrt(), (sum_var / steps as f64).sqrt())
}

#[test]
fn particle_mean_matches_the_kalman_filter_and_converges_with_particles() {
    for resampler in [
        Resampler::Systematic,
        Resampler::Multinomial,
        Resampler::Stratified,
        Resampler::Residual,
    ] {
        let few: f64 = (0..4)
            .map(|s| pf_vs_kalman_rms::<Lanes>(50, resampler, s).0)
            .sum::<f64>()
            / 4.0;
        let (many, kalman_sd) = (0..4)
            .map(|s| pf_vs_kalman_rms::<Lanes>(2000, resampler, s))
            .fold((0.0, 0.0), |acc, r| (acc.0 + r.0 / 4.0, acc.1 + r.1 / 4.0));
        // Monte Carlo error of the mean ~ posterior sd / sqrt(N_eff).
        assert!(
            many < 0.1 * kalman_sd,
            "{resampler:?}: rms {many} vs posterior sd {kalman_sd}"
        );
        assert!(many < few / 3.0, "{resampler:?}: error did not shrink: {few} -> {many}");
    }
}

/// f32 particles (f32 Euler, sin/cos and normals; f64 weights) track the exact
/// posterior mean as closely as f64 ones: their rounding (~1e-7 relative) is far
/// below the Monte Carlo error.
#[test]
fn f32_particle_mean_matches_the_kalman_filter_like_f64() {
    let mean = |f: fn(u64) -> (f64, f64)| {
        (0..4)
            .map(f)
            .fold((0.0, 0.0), |a, r| (a.0 + r.0 / 4.0, a.1 + r.1 / 4.0))
    };
    let (f64_rms, kalman_sd) = mean(|s| pf_vs_kalman_rms::<Lanes>(2000, Resampler::Systematic, s));
    let (f32_rms, _) = mean(|s| pf_vs_kalman_rms::<Lanes32>(2000, Resampler::Systematic, s));
    assert!(
        f32_rms < 0.1 * kalman_sd,
        "f32: rms {f32_rms} vs posterior sd {kalman_sd}"
    );
    assert!(
        f32_rms < 1.5 * f64_rms && f64_rms < 1.5 * f32_rms,
        "f32 rms {f32_rms}, f64 rms {f64_rms}"
    );
}

/// A linear network on a weighted digraph, as a model file (so the file model's
/// pairs and lone arcs are what is tested): ẋ_i = −a x_i + κ Σ_j w_ij (x_j − x_i)
/// over the arcs j → i.
const LINEAR_NETWORK: &str = "variables = [\"x\"]\n[parameters]\na = 0.5\nk = 0.8\n[aggregates]\npull = { sum = \"weight * (x_j - x_i)\", symmetry = \"antisymmetric\" }\n[equations]\nx = \"-a * x + k * pull\"\n";

/// Its arcs (source, target, weight), 0-based: lone arcs and the pair 0 ⇄ 2.
const ARCS: [(usize, usize, f64); 8] = [
    (0, 1, 1.5),
    (1, 2, -0.5),
    (2, 3, 1.0),
    (3, 4, 2.0),
    (4, 0, 0.5),
    (1, 3, 0.7),
    (0, 2, 0.3),
    (2, 0, 0.3),
];

/// The Euler transition matrix I + Δt A of the network, A = −a I + κ (W − diag(W 1))
/// with W[i][j] = w_ij, built from the arc list (not from the model); `reversed`
/// swaps every arc's ends.
fn network_transition(dt: f64, reversed: bool) -> Vec<Vec<f64>> {
    let n = 5;
    let mut a = vec![vec![0.0; n]; n];
    for i in 0..n {
        a[i][i] = -0.5;
    }
    for &(s, t, w) in &ARCS {
        let (s, t) = if reversed { (t, s) } else { (s, t) };
        a[t][s] += 0.8 * w;
        a[t][t] -= 0.8 * w;
    }
    (0..n)
        .map(|i| (0..n).map(|j| f64::from(u8::from(i == j)) + dt * a[i][j]).collect())
        .collect()
}

/// The exact Kalman means of x_k = F x_{k−1} + w_k, y_k = x_{measured,k} + v_k from
/// a known x_0, for `ys`.
fn network_kalman(f: &[Vec<f64>], measured: usize, ys: &[f64], x0: &[f64], sw: f64, sv: f64) -> (Vec<Vec<f64>>, f64) {
    let n = x0.len();
    let mut m = x0.to_vec();
    let mut p = vec![vec![0.0; n]; n];
    let mut means = Vec::new();
    let mut variance = 0.0;
    for &y in ys {
        m = (0..n).map(|i| (0..n).map(|j| f[i][j] * m[j]).sum()).collect();
        let fp: Vec<Vec<f64>> = (0..n)
            .map(|i| (0..n).map(|j| (0..n).map(|k| f[i][k] * p[k][j]).sum()).collect())
            .collect();
        p = (0..n)
            .map(|i| {
                (0..n)
                    .map(|j| (0..n).map(|k| fp[i][k] * f[j][k]).sum::<f64>() + if i == j { sw * sw } else { 0.0 })
                    .collect()
            })
            .collect();
        let s = p[measured][measured] + sv * sv;
        let gain: Vec<f64> = (0..n).map(|i| p[i][measured] / s).collect();
        let innovation = y - m[measured];
        for i in 0..n {
            m[i] += gain[i] * innovation;
        }
        let row = p[measured].clone();
        for i in 0..n {
            for j in 0..n {
                p[i][j] -= gain[i] * row[j];
            }
        }
        variance += (0..n).map(|i| p[i][i]).sum::<f64>() / n as f64;
        means.push(m.clone());
    }
    (means, (variance / ys.len() as f64).sqrt())
}

/// On a weighted directed linear network the particle filter's mean is the exact
/// Kalman mean (to Monte Carlo error, 8000 particles); the Kalman filter of the
/// reversed network is far from it, so the arcs' direction is what the filter used.
#[test]
fn particle_mean_matches_the_kalman_filter_on_a_weighted_digraph() {
    let text: String = ARCS
        .iter()
        .map(|(s, t, w)| format!("{} {} {w}\n", s + 1, t + 1))
        .collect();
    let options = netobs_topology::ReadOptions {
        directed: true,
        ..netobs_topology::ReadOptions::default()
    };
    let graph = Graph::from_edge_list_with("net", &text, &options).unwrap();
    assert!(graph.is_directed() && graph.pairs().len() == 1);
    let spec = std::sync::Arc::new(netobs_dynamics::ModelSpec::parse("net.toml", LINEAR_NETWORK).unwrap());
    let model = spec.bind(&graph, 0).unwrap();
    let (dt, sw, sv, steps, measured) = (0.05, 0.2, 0.1, 400, 3);
    let x0 = [1.0, -0.5, 2.0, 0.0, 1.5];
    let f = network_transition(dt, false);
    let (mut rms, mut reversed_rms, mut sd) = (0.0, 0.0, 0.0);
    for seed in 0..3 {
        let mut rng = seeded(40 + seed);
        let w = Normal::new(0.0, sw).unwrap();
        let v = Normal::new(0.0, sv).unwrap();
        let mut x = x0.to_vec();
        let ys: Vec<f64> = (0..steps)
            .map(|_| {
                x = (0..5)
                    .map(|i| (0..5).map(|j| f[i][j] * x[j]).sum::<f64>() + w.sample(&mut rng))
                    .collect();
                x[measured] + v.sample(&mut rng)
            })
            .collect();
        let (means, posterior_sd) = network_kalman(&f, measured, &ys, &x0, sw, sv);
        let (reversed, _) = network_kalman(&network_transition(dt, true), measured, &ys, &x0, sw, sv);
        let config = FilterParams {
            particles: 8000,
            sigma_w: sw.into(),
            sigma_v: sv,
            precision: Precision::F64,
            ..FilterParams::default()
        }
        .check()
        .unwrap();
        let mut pf_rng = seeded(90 + seed);
        let mut pf = ParticleFilter::<_, Lanes>::new(&model, config, dt, &x0, &[measured], &mut pf_rng);
        let (mut squared, mut reversed_squared) = (0.0, 0.0);
        for ((y, m), r) in ys.iter().zip(&means).zip(&reversed) {
            assert!(matches!(pf.step(&[*y], &mut pf_rng), StepOutcome::Updated { .. }));
            let estimate = pf.estimate();
            squared += (0..5).map(|i| (estimate[i] - m[i]).powi(2)).sum::<f64>() / 5.0;
            reversed_squared += (0..5).map(|i| (r[i] - m[i]).powi(2)).sum::<f64>() / 5.0;
        }
        rms += (squared / steps as f64).sqrt() / 3.0;
        reversed_rms += (reversed_squared / steps as f64).sqrt() / 3.0;
        sd += posterior_sd / 3.0;
    }
    // Measured: rms 0.133, 0.060, 0.037 at 1000, 4000, 16000 particles (about N^−0.4),
    // posterior sd 0.571; the reversed network's Kalman mean is 0.290 away.
    assert!(rms < 0.1 * sd, "rms {rms} vs posterior sd {sd}");
    assert!(
        reversed_rms > 5.0 * rms,
        "the reversed network's Kalman mean is only {reversed_rms} away ({rms})"
    );
}

/// Mean squared error per state and step of the particle filter with `few` and
/// `many` particles and of the EnKF with `many` members, and the information
/// bound, over `truths` truths drawn from the filters' own stochastic model.
fn filters_against_the_bound(truths: u64, few: usize, many: usize) -> (f64, f64, f64, f64) {
    use netobs_filter::{EnsembleKalman, FilterKind};
    use netobs_observability::{Linearisation, information_bound};
    let graph = Graph::from_spec_str("chain3").unwrap();
    let model = Model::Kuramoto(
        KuramotoParams {
            coupling: 0.5,
            ..KuramotoParams::default()
        }
        .check(&graph, 0)
        .unwrap(),
    );
    let (dt, sw, sv, steps, n) = (0.1, 0.1, 0.2, 300, 3);
    let x0 = [0.3, -0.8, 1.5];
    let per = (steps * n) as f64 * truths as f64;
    let (mut few_mse, mut many_mse, mut enkf_mse, mut bound) = (0.0, 0.0, 0.0, 0.0);
    for seed in 0..truths {
        // The truth from the filters' model: x_k = x_{k−1} + Δt f(x_{k−1}) + w_k.
        let mut rng = seeded(70 + seed);
        let w = Normal::new(0.0, sw).unwrap();
        let v = Normal::new(0.0, sv).unwrap();
        let mut x = x0.to_vec();
        let mut samples = x.clone();
        let mut ys = Vec::new();
        for _ in 0..steps {
            let dx = model.eval_alloc(&x);
            for i in 0..n {
                x[i] += dt * dx[i] + w.sample(&mut rng);
            }
            samples.extend_from_slice(&x);
            ys.push(x[0] + v.sample(&mut rng));
        }
        let grid = TimeGrid::new(steps as f64 * dt, dt).unwrap();
        let truth = netobs_dynamics::Trajectory::from_samples(grid, n, samples);
        let lin = Linearisation::along(&model, &truth).unwrap();
        bound += information_bound(&lin, &[sw; 3], sv, &[0]).unwrap().iter().sum::<f64>() / per;
        let config = |particles, kind| {
            FilterParams {
                particles,
                sigma_w: sw.into(),
                sigma_v: sv,
                precision: Precision::F64,
                kind,
                ..FilterParams::default()
            }
            .check()
            .unwrap()
        };
        let squared = |estimate: &[f64], k: usize| -> f64 {
            (0..n)
                .map(|i| (estimate[i] - truth.state(k + 1)[i]).powi(2))
                .sum::<f64>()
                / per
        };
        let mut rng = seeded(170 + seed);
        let mut pf_few =
            ParticleFilter::<_, Lanes>::new(&model, config(few, FilterKind::Particle), dt, &x0, &[0], &mut rng);
        let mut pf_many =
            ParticleFilter::<_, Lanes>::new(&model, config(many, FilterKind::Particle), dt, &x0, &[0], &mut rng);
        let ensemble = FilterKind::EnsembleKalman {
            localize: None,
            inflation: 1.0,
        };
        let mut enkf =
            EnsembleKalman::<_, Lanes>::new(&model, config(many, ensemble), dt, &x0, &[0], 1, None, &mut rng);
        for (k, y) in ys.iter().enumerate() {
            assert!(matches!(pf_few.step(&[*y], &mut rng), StepOutcome::Updated { .. }));
            assert!(matches!(pf_many.step(&[*y], &mut rng), StepOutcome::Updated { .. }));
            assert!(enkf.step(&[*y], &mut rng));
            few_mse += squared(pf_few.estimate(), k);
            many_mse += squared(pf_many.estimate(), k);
            enkf_mse += squared(enkf.estimate(), k);
        }
    }
    (few_mse, many_mse, enkf_mse, bound)
}

/// The information bound against the filters on a small nonlinear network whose
/// truth is drawn from the filters' own stochastic model (Euler steps with process
/// noise σ_w = 0.1): a Kuramoto chain of 3, ρ = 0.5, node 1 measured, 20 truths.
/// The particle filter's mean squared error comes down to the bound as particles
/// are added, and the ensemble Kalman filter's is no lower. The tolerance, 5 %,
/// is the MSE's own sampling error over the 20 × 300 steps. Measured: MSE / bound
/// 1.106 (PF, 100 particles), 0.980 (PF, 4000), 0.992 (EnKF, 4000).
#[test]
fn the_filters_mse_lies_above_the_information_bound_and_the_pf_approaches_it() {
    let (few, many, enkf, bound) = filters_against_the_bound(20, 100, 4000);
    assert!(
        few > 1.05 * bound,
        "PF at 100 particles: MSE {few} against the bound {bound}"
    );
    assert!(
        (many / bound - 1.0).abs() < 0.05,
        "PF at 4000 particles: MSE {many}, bound {bound}"
    );
    assert!(many < few, "more particles did not bring the MSE down: {few} → {many}");
    assert!(enkf > 0.95 * bound, "EnKF: MSE {enkf} against the bound {bound}");
}

/// ẋ = x²: blows up in finite time.
struct Blowup;

impl VectorField for Blowup {
    fn dim(&self) -> usize {
        1
    }
    fn eval<S: Scalar>(&self, x: &[S], dx: &mut [S]) {
        dx[0] = x[0] * x[0];
    }
}

#[test]
fn a_filter_whose_particles_all_blow_up_reports_divergence_without_nan() {
    blow_up::<Lanes>();
    blow_up::<Lanes32>();
}

fn blow_up<B: Batch>() {
    let config = FilterParams {
        particles: 64,
        sigma_w: 1e-3.into(),
        ..FilterParams::default()
    }
    .check()
    .unwrap();
    let mut rng = seeded(1);
    let mut pf = ParticleFilter::<_, B>::new(&Blowup, config, 1.0, &[10.0], &[0], &mut rng);
    let mut diverged_at = None;
    for k in 0..40 {
        match pf.step(&[10.0], &mut rng) {
            StepOutcome::Diverged => {
                diverged_at = Some(k);
                break;
            }
            StepOutcome::Updated { ess, .. } => {
                assert!(ess.is_finite());
                assert!(pf.estimate()[0].is_finite());
            }
        }
    }
    assert!(diverged_at.is_some(), "the filter never reported divergence");
}

#[test]
fn zero_likelihood_everywhere_is_divergence() {
    let config = FilterParams::default().check().unwrap();
    let mut rng = seeded(2);
    let mut pf = ParticleFilter::<_, Lanes>::new(&Linear(0.0), config, 0.1, &[0.0], &[0], &mut rng);
    assert_eq!(pf.step(&[1e300], &mut rng), StepOutcome::Diverged);
    let mut pf = ParticleFilter::<_, Lanes32>::new(&Linear(0.0), config, 0.1, &[0.0], &[0], &mut rng);
    assert_eq!(pf.step(&[1e300], &mut rng), StepOutcome::Diverged);
}

fn chain_experiment(seed: u64) -> Experiment<Model> {
    chain_experiment_in(seed, Precision::F64)
}

fn chain_experiment_in(seed: u64, precision: Precision) -> Experiment<Model> {
    let graph = Graph::from_spec_str("chain15").unwrap();
    let model = Model::Kuramoto(KuramotoParams::default().check(&graph, seed).unwrap());
    let layout = model.layout();
    let x0 = model.initial_state(seed);
    let filter = FilterParams {
        particles: 200,
        precision,
        ..FilterParams::default()
    }
    .check()
    .unwrap();
    Experiment::new(model, layout, &x0, TimeGrid::new(60.0, 0.1).unwrap(), filter, seed).unwrap()
}

#[test]
fn measured_nodes_are_estimated_far_better_than_distant_ones() {
    let exp = chain_experiment(5);
    let layout = exp.layout().clone();
    let set = SensorSet::parse("1,15", VarMask::all(&layout), &layout).unwrap();
    let mc = MonteCarlo::new(2).unwrap();
    let outcomes = mc.evaluate(&exp, std::slice::from_ref(&set), 0..6, &|| {});
    let ranges = Ranges::of(exp.truth(), &layout, Normalization::PerNode).unwrap();
    let score = EtaScore::from_runs(&outcomes[0], &layout, &ranges);
    assert_eq!(score.diverged, 0);
    let eta = |i: usize| score.nodes[i - 1].median;
    assert!(eta(1) * 3.0 < eta(8), "eta_1 {} eta_8 {}", eta(1), eta(8));
    assert!(eta(15) * 3.0 < eta(8), "eta_15 {} eta_8 {}", eta(15), eta(8));
}

#[test]
fn results_are_bit_identical_for_any_thread_count_and_common_noise_is_shared() {
    for precision in [Precision::F64, Precision::F32] {
        bit_identical(chain_experiment_in(9, precision));
    }
}

fn bit_identical(exp: Experiment<Model>) {
    let layout = exp.layout().clone();
    let all = VarMask::all(&layout);
    let sets = vec![
        SensorSet::parse("1,15", all, &layout).unwrap(),
        SensorSet::parse("4,12", all, &layout).unwrap(),
    ];
    let one = MonteCarlo::new(1).unwrap().evaluate(&exp, &sets, 0..4, &|| {});
    let two = MonteCarlo::new(2).unwrap().evaluate(&exp, &sets, 0..4, &|| {});
    assert_eq!(one, two);
    // A run recomputed alone equals the same run inside the batch.
    assert_eq!(exp.run(&sets[1], 2), one[1][2]);
    // Different runs and different sets differ.
    assert_ne!(one[0][0], one[0][1]);
    assert_ne!(one[0][0], one[1][0]);
}

/// η of {1,15} on chain15 (Kuramoto, 200 particles, 60 s) with f32 particles
/// against f64, over the same 16 runs (same truth and measurement noise, so the
/// paired log-ratio has only the filters' own noise): the mean of
/// ln η_r(f32) − ln η_r(f64) lies within 3 standard errors of 0, and the
/// f32 runs really differ from the f64 ones.
#[test]
fn f32_eta_agrees_with_f64_within_monte_carlo_error() {
    let runs = 16;
    let eta_runs = |precision| {
        let exp = chain_experiment_in(3, precision);
        let layout = exp.layout().clone();
        let set = SensorSet::parse("1,15", VarMask::all(&layout), &layout).unwrap();
        let outcomes = MonteCarlo::new(2).unwrap().evaluate(&exp, &[set], 0..runs, &|| {});
        let ranges = Ranges::of(exp.truth(), &layout, Normalization::PerNode).unwrap();
        let etas: Vec<f64> = outcomes[0].iter().map(|o| o.eta(&layout, &ranges).unwrap()).collect();
        etas
    };
    let (wide, narrow) = (eta_runs(Precision::F64), eta_runs(Precision::F32));
    common::assert_log_ratio_within_monte_carlo_error(&narrow, &wide);
}

/// f32 particles are refused where f32 rounding would rival the process noise,
/// and there `auto` falls back to f64.
#[test]
fn f32_is_refused_and_auto_falls_back_where_its_rounding_rivals_the_process_noise() {
    let graph = Graph::from_spec_str("chain3").unwrap();
    let model = Model::Kuramoto(KuramotoParams::default().check(&graph, 0).unwrap());
    let layout = model.layout();
    let x0 = model.initial_state(0);
    let experiment = |precision, sigma_w: f64| {
        let filter = FilterParams {
            precision,
            sigma_w: sigma_w.into(),
            ..FilterParams::default()
        }
        .check()
        .unwrap();
        Experiment::new(
            model.clone(),
            layout.clone(),
            &x0,
            TimeGrid::new(5.0, 0.1).unwrap(),
            filter,
            0,
        )
    };
    let err = experiment(Precision::F32, 1e-6).unwrap_err().to_string();
    assert!(err.starts_with("precision = f32: the truth reaches"), "{err}");
    assert_eq!(experiment(Precision::F64, 1e-6).unwrap().precision(), Precision::F64);
    assert_eq!(experiment(Precision::F32, 0.1).unwrap().precision(), Precision::F32);
    // Auto takes f32 where it would be accepted and f64 where it would be refused,
    // and then runs exactly what the explicit choice runs.
    let auto = experiment(Precision::Auto, 0.1).unwrap();
    assert_eq!(auto.precision(), Precision::F32);
    let set = SensorSet::parse("1", VarMask::all(&layout), &layout).unwrap();
    let f32_run = experiment(Precision::F32, 0.1).unwrap().run(&set, 3);
    assert_eq!(auto.run(&set, 3), f32_run);
    let fallback = experiment(Precision::Auto, 1e-6).unwrap();
    assert_eq!(fallback.precision(), Precision::F64);
    assert_eq!(
        fallback.run(&set, 3),
        experiment(Precision::F64, 1e-6).unwrap().run(&set, 3)
    );
}

/// The particle filter's one-step predictions of y_k on the linear-Gaussian model
/// against the exact Kalman ones, ŷ = φ m_{k−1} and S = φ² P_{k−1} + σ_w² + σ_v²
/// (mean over 200 steps of the relative differences, ≤ 5 % with 4000 particles:
/// the Monte Carlo error of a variance is ~ √(2/N_eff)); then the normalised
/// innovations of a filter whose σ_w fits the data pass the consistency tests,
/// and those of one whose σ_w is ten times too small fail them.
#[test]
fn predictions_match_the_kalman_filter_and_innovations_test_the_noise_levels() {
    let (a, dt, sw, sv) = (-0.5, 0.1, 0.3, 0.2);
    let phi = 1.0 + a * dt;
    let innovations_with = |filter_sw: f64, steps: usize, check_kalman: bool| {
        let mut rng = seeded(3);
        let (w, v) = (Normal::new(0.0, sw).unwrap(), Normal::new(0.0, sv).unwrap());
        let config = FilterParams {
            particles: 4000,
            sigma_w: filter_sw.into(),
            sigma_v: sv,
            ..FilterParams::default()
        }
        .check()
        .unwrap();
        let model = Linear(a);
        let mut pf_rng = seeded(4);
        let mut pf = ParticleFilter::<_, Lanes>::new(&model, config, dt, &[1.0], &[0], &mut pf_rng);
        pf.record_predictions();
        let (mut x, mut m, mut p) = (1.0, 1.0, 0.0);
        let (mut mean_gap, mut variance_gap) = (0.0, 0.0);
        let mut innovations = Vec::with_capacity(steps);
        for _ in 0..steps {
            x = phi * x + w.sample(&mut rng);
            let y = x + v.sample(&mut rng);
            m *= phi;
            p = phi * phi * p + sw * sw;
            let s = p + sv * sv;
            assert!(matches!(pf.step(&[y], &mut pf_rng), StepOutcome::Updated { .. }));
            let prediction = pf.predictions().unwrap()[0];
            mean_gap += (prediction.mean - m).abs() / s.sqrt();
            variance_gap += (prediction.variance / s - 1.0).abs();
            innovations.push(prediction.normalised_innovation(y));
            let gain = p / s;
            m += gain * (y - m);
            p *= 1.0 - gain;
        }
        if check_kalman {
            let (mean_gap, variance_gap) = (mean_gap / steps as f64, variance_gap / steps as f64);
            assert!(
                mean_gap < 0.05 && variance_gap < 0.05,
                "ŷ off by {mean_gap} sd, S by {variance_gap}"
            );
        }
        InnovationTests::of(&innovations, 10, 50).unwrap()
    };
    innovations_with(sw, 200, true);
    let fits = innovations_with(sw, 2000, false);
    assert!(
        chi_squared_p_value(fits.misfit(), fits.degrees_of_freedom()) > 0.01,
        "{fits:?}"
    );
    let too_small = innovations_with(sw / 10.0, 2000, false);
    assert!(too_small.nis > 2.0 && too_small.wssr_exceeded > 0.5, "{too_small:?}");
    assert!(chi_squared_p_value(too_small.misfit(), too_small.degrees_of_freedom()) < 1e-6);
}

/// Recording innovations leaves the run's bits alone, and sensors noisier than
/// the filter assumes change the data, not the filter.
#[test]
fn innovations_ride_along_and_sensor_noise_is_the_data_s() {
    let exp = chain_experiment(9);
    let layout = exp.layout().clone();
    let set = SensorSet::parse("1,15", VarMask::all(&layout), &layout).unwrap();
    let (outcome, innovations) = exp.run_with_innovations(&set, 2).unwrap();
    assert_eq!(outcome, exp.run(&set, 2));
    assert_eq!(innovations.len(), 2 * (exp.truth().len() - 1));
    assert!(innovations.iter().all(|e| e.is_finite()));
    let noisier = chain_experiment(9).with_sensor_noise(0.3).unwrap();
    let (_, noisier_innovations) = noisier.run_with_innovations(&set, 2).unwrap();
    let nis = |e: &[f64]| e.iter().map(|e| e * e).sum::<f64>() / e.len() as f64;
    assert!(
        nis(&noisier_innovations) > 3.0 * nis(&innovations),
        "{} vs {}",
        nis(&noisier_innovations),
        nis(&innovations)
    );
    assert!(chain_experiment(9).with_sensor_noise(-1.0).is_err());
}
