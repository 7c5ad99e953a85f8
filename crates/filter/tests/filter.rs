//! The filter against exact answers: a Kalman filter on a linear-Gaussian model,
//! divergence without NaN, and the Monte Carlo score on a Kuramoto chain.

use netobs_dynamics::stream::seeded;
use netobs_dynamics::{KuramotoParams, Model, Scalar, SensorSet, TimeGrid, VarMask, VectorField};
use netobs_filter::{
    EtaScore, Experiment, FilterParams, MonteCarlo, Normalization, ParticleFilter, Ranges, Resampler, StepOutcome,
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
fn pf_vs_kalman_rms(particles: usize, resampler: Resampler, seed: u64) -> (f64, f64) {
    let (a, dt, sw, sv, steps) = (-0.5, 0.1, 0.3, 0.2, 300);
    let phi = 1.0 + a * dt;
    let mut rng = seeded(seed);
    let w = Normal::new(0.0, sw).unwrap();
    let v = Normal::new(0.0, sv).unwrap();
    let config = FilterParams {
        particles,
        threshold: 0.5,
        resampler,
        sigma_w: sw,
        sigma_v: sv,
    }
    .check()
    .unwrap();
    let model = Linear(a);
    let mut pf_rng = seeded(seed + 1000);
    let mut pf = ParticleFilter::new(&model, config, dt, &[1.0], &[0], &mut pf_rng);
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
        let few: f64 = (0..4).map(|s| pf_vs_kalman_rms(50, resampler, s).0).sum::<f64>() / 4.0;
        let (many, kalman_sd) = (0..4)
            .map(|s| pf_vs_kalman_rms(2000, resampler, s))
            .fold((0.0, 0.0), |acc, r| (acc.0 + r.0 / 4.0, acc.1 + r.1 / 4.0));
        // Monte Carlo error of the mean ~ posterior sd / sqrt(N_eff).
        assert!(
            many < 0.1 * kalman_sd,
            "{resampler:?}: rms {many} vs posterior sd {kalman_sd}"
        );
        assert!(many < few / 3.0, "{resampler:?}: error did not shrink: {few} -> {many}");
    }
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
    let config = FilterParams {
        particles: 64,
        sigma_w: 1e-3,
        ..FilterParams::default()
    }
    .check()
    .unwrap();
    let mut rng = seeded(1);
    let mut pf = ParticleFilter::new(&Blowup, config, 1.0, &[10.0], &[0], &mut rng);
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
    let mut pf = ParticleFilter::new(&Linear(0.0), config, 0.1, &[0.0], &[0], &mut rng);
    assert_eq!(pf.step(&[1e300], &mut rng), StepOutcome::Diverged);
}

fn chain_experiment(seed: u64) -> Experiment<Model> {
    let graph = Graph::from_spec_str("chain15").unwrap();
    let model = Model::Kuramoto(KuramotoParams::default().check(&graph, seed).unwrap());
    let layout = model.layout();
    let x0 = model.initial_state(seed);
    let filter = FilterParams {
        particles: 200,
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
    let exp = chain_experiment(9);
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
