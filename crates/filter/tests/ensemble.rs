//! The ensemble Kalman filter against the exact Kalman filter on a linear-Gaussian
//! network: a diffusive chain, x' = −a x + κ L x, Euler-discretised with process
//! noise, two nodes measured.

use crate::common;

use faer::{Mat, linalg::solvers::Solve};
use netobs_dynamics::stream::seeded;
use netobs_dynamics::{Scalar, VectorField};
use netobs_filter::{Batch, EnsembleKalman, FilterKind, FilterParams, HopDistances, Lanes, Lanes32, Precision};
use rand_distr::{Distribution, StandardNormal};

/// ẋ_i = −a x_i + κ Σ_{j ~ i} (x_j − x_i) on a chain of `n` nodes.
struct DiffusiveChain {
    n: usize,
    decay: f64,
    coupling: f64,
}

impl VectorField for DiffusiveChain {
    fn dim(&self) -> usize {
        self.n
    }
    fn eval<S: Scalar>(&self, x: &[S], dx: &mut [S]) {
        for i in 0..self.n {
            let mut rate = x[i].scale(-self.decay);
            for j in [i.wrapping_sub(1), i + 1] {
                if j < self.n {
                    rate += (x[j] - x[i]).scale(self.coupling);
                }
            }
            dx[i] = rate;
        }
    }
}

const N: usize = 20;
const DT: f64 = 0.1;
const STEPS: usize = 200;
const SIGMA_W: f64 = 0.1;
const SIGMA_V: f64 = 0.1;
const MEASURED: [usize; 2] = [4, 15];

fn chain() -> DiffusiveChain {
    DiffusiveChain {
        n: N,
        decay: 0.05,
        coupling: 0.5,
    }
}

/// The chain's Euler transition matrix I + Δt A.
fn transition() -> Mat<f64> {
    let model = chain();
    Mat::from_fn(N, N, |i, j| {
        let mut e = vec![0.0; N];
        e[j] = 1.0;
        let mut f = vec![0.0; N];
        model.eval(&e, &mut f);
        f64::from(u8::from(i == j)) + DT * f[i]
    })
}

fn hops() -> HopDistances {
    HopDistances::new(N, (0..N * N).map(|k| (k / N).abs_diff(k % N) as u32).collect())
}

/// A stochastic truth from x0 = 1 and its measurements y_k = H x_k + v_k.
fn measurements(seed: u64) -> Vec<[f64; 2]> {
    let f = transition();
    let mut rng = seeded(seed);
    let mut x = Mat::<f64>::from_fn(N, 1, |_, _| 1.0);
    (0..STEPS)
        .map(|_| {
            x = &f * &x;
            for i in 0..N {
                let w: f64 = StandardNormal.sample(&mut rng);
                x[(i, 0)] += SIGMA_W * w;
            }
            MEASURED.map(|r| {
                let v: f64 = StandardNormal.sample(&mut rng);
                x[(r, 0)] + SIGMA_V * v
            })
        })
        .collect()
}

/// The exact Kalman filter's means and tr P per step, from x0 = 1 known exactly.
fn kalman(ys: &[[f64; 2]]) -> (Vec<Vec<f64>>, Vec<f64>) {
    let f = transition();
    let h = Mat::<f64>::from_fn(2, N, |a, j| f64::from(u8::from(MEASURED[a] == j)));
    let q = Mat::<f64>::identity(N, N) * SIGMA_W * SIGMA_W;
    let r = Mat::<f64>::identity(2, 2) * SIGMA_V * SIGMA_V;
    let mut m = Mat::<f64>::from_fn(N, 1, |_, _| 1.0);
    let mut p = Mat::<f64>::zeros(N, N);
    let (mut means, mut traces) = (Vec::new(), Vec::new());
    for y in ys {
        m = &f * &m;
        p = &f * &p * f.transpose() + &q;
        let s = &h * &p * h.transpose() + &r;
        let gain = s.llt(faer::Side::Lower).unwrap().solve(&h * &p).transpose().to_owned();
        let innovation = Mat::<f64>::from_fn(2, 1, |a, _| y[a]) - &h * &m;
        m = &m + &gain * &innovation;
        p = (Mat::<f64>::identity(N, N) - &gain * &h) * &p;
        means.push((0..N).map(|i| m[(i, 0)]).collect());
        traces.push((0..N).map(|i| p[(i, i)]).sum());
    }
    (means, traces)
}

/// √(mean_k |x̂_k − m_k|² / mean_k tr P_k): the EnKF mean's distance from the
/// Kalman mean in units of the Kalman posterior's standard deviation.
fn enkf_distance<B: Batch>(members: usize, localize: Option<f64>, seed: u64) -> f64 {
    let ys = measurements(seed);
    let (means, traces) = kalman(&ys);
    let config = FilterParams {
        particles: members,
        sigma_w: SIGMA_W.into(),
        sigma_v: SIGMA_V,
        kind: FilterKind::EnsembleKalman {
            localize,
            inflation: 1.0,
        },
        ..FilterParams::default()
    }
    .check()
    .unwrap();
    let model = chain();
    let distances = hops();
    let mut rng = seeded(seed + 7);
    let mut enkf = EnsembleKalman::<_, B>::new(
        &model,
        config,
        DT,
        &[1.0; N],
        &MEASURED,
        1,
        localize.map(|_| &distances),
        &mut rng,
    );
    let mut squared = 0.0;
    for (y, mean) in ys.iter().zip(&means) {
        assert!(enkf.step(y, &mut rng));
        squared += enkf
            .estimate()
            .iter()
            .zip(mean)
            .map(|(a, b)| (a - b) * (a - b))
            .sum::<f64>();
    }
    (squared / traces.iter().sum::<f64>()).sqrt()
}

/// Mean distance over four truths, members of `B`'s precision.
fn mean_distance<B: Batch>(members: usize, localize: Option<f64>) -> f64 {
    (0..4).map(|s| enkf_distance::<B>(members, localize, s)).sum::<f64>() / 4.0
}

/// Without localisation the EnKF is the Kalman filter in the limit of many
/// members, with Monte Carlo error ∝ N^(−1/2). Measured: 0.577, 0.211, 0.089,
/// 0.031 at 40, 400, 4000, 20000 members (about N^(−0.45)); asserted: from 40 to
/// 4000 members the distance falls by more than 5 and ends below 0.12 posterior
/// standard deviations.
#[test]
fn global_enkf_tends_to_the_kalman_mean() {
    let small = mean_distance::<Lanes>(40, None);
    let large = mean_distance::<Lanes>(4000, None);
    assert!(large < 0.12, "{large}");
    assert!(small / large > 5.0, "{small} / {large}");
}

/// With a taper of half-width 6 hops (zero from 12) the limit is the Kalman
/// filter with a tapered gain. Measured: 0.361, 0.126, 0.064, 0.054 at 40, 400,
/// 4000, 20000 members, levelling off at the taper's bias of about 0.05 posterior
/// standard deviations on this chain, whose true correlations decay over a few
/// hops; and with few members it is nearer the exact mean than the global EnKF
/// (the taper removes a small ensemble's spurious long-range correlations).
#[test]
fn localised_enkf_tends_to_the_kalman_mean_and_helps_small_ensembles() {
    let small = mean_distance::<Lanes>(40, Some(6.0));
    let large = mean_distance::<Lanes>(4000, Some(6.0));
    let small_global = mean_distance::<Lanes>(40, None);
    assert!(large < 0.1, "{large}");
    assert!(small / large > 3.0, "{small} / {large}");
    assert!(small < small_global, "{small} against {small_global}");
}

/// f32 members (f64 analysis) converge to the Kalman mean as f64 members do:
/// measured 0.621 and 0.079 at 40 and 4000 members (f64: 0.577 and 0.089);
/// asserted as for f64, a fall by more than 5 to below 0.12.
#[test]
fn f32_members_tend_to_the_kalman_mean_as_f64_members_do() {
    let small = mean_distance::<Lanes32>(40, None);
    let large = mean_distance::<Lanes32>(4000, None);
    assert!(large < 0.12, "{large}");
    assert!(small / large > 5.0, "{small} / {large}");
}

/// The EnKF's configuration is checked before work starts.
#[test]
fn enkf_settings_are_checked() {
    let check = |kind, particles| {
        FilterParams {
            particles,
            kind,
            ..FilterParams::default()
        }
        .check()
        .map_err(|e| e.to_string())
    };
    let enkf = |localize, inflation| FilterKind::EnsembleKalman { localize, inflation };
    assert!(check(enkf(None, 1.0), 1).unwrap_err().contains("at least 2 members"));
    assert!(check(enkf(Some(0.0), 1.0), 10).unwrap_err().starts_with("localize = 0"));
    assert!(check(enkf(None, 0.9), 10).unwrap_err().starts_with("inflation = 0.9"));
    assert!(
        check(enkf(None, f64::NAN), 10)
            .unwrap_err()
            .starts_with("inflation = NaN")
    );
    assert!(check(enkf(Some(2.0), 1.05), 10).is_ok());
}

/// η of the EnKF and of the particle filter on a 3-node y-coupled Rössler chain
/// measured at node 2's y, where 200 particles do not collapse (N_eff/N_p ≈ 0.7):
/// 200 members, 16 runs, 50 s. Measured: η 0.0533 (EnKF) against 0.0707 (PF),
/// a ratio of 0.75, N_eff/N_p 0.72, spread/error 1.67 (0.87 from `sensor-search
/// eval --graph chain3 --dynamics rossler --sensors 2 --runs 10 --horizon 50
/// --particles 200`, whose truth starts on the attractor); asserted within a
/// factor 1.5.
#[test]
fn enkf_eta_is_near_the_particle_filters_where_that_works() {
    use netobs_dynamics::{Model, RosslerParams, SensorSet, TimeGrid, VarMask};
    use netobs_filter::{EtaScore, Experiment, MonteCarlo, Normalization, Ranges};
    use netobs_topology::Graph;

    let chain = Graph::from_spec_str("chain3").unwrap();
    let model = Model::Rossler(RosslerParams::default().check(&chain).unwrap());
    let layout = model.layout();
    let eta = |kind| {
        let config = FilterParams {
            particles: 200,
            sigma_w: 0.01.into(),
            kind,
            ..FilterParams::default()
        }
        .check()
        .unwrap();
        let grid = TimeGrid::new(50.0, 0.01).unwrap();
        let experiment =
            Experiment::new(model.clone(), layout.clone(), &model.initial_state(0), grid, config, 0).unwrap();
        let set = SensorSet::parse("2", VarMask::single(1), &layout).unwrap();
        let outcomes = MonteCarlo::new(2).unwrap().evaluate(&experiment, &[set], 0..16, &|| {});
        let ranges = Ranges::of(experiment.truth(), &layout, Normalization::PerNode).unwrap();
        let score = EtaScore::from_runs(&outcomes[0], &layout, &ranges);
        (score.eta.unwrap(), score.ess_fraction, score.spread_ratio)
    };
    let (pf, ess, _) = eta(FilterKind::Particle);
    let (enkf, _, spread) = eta(FilterKind::EnsembleKalman {
        localize: None,
        inflation: 1.0,
    });
    assert!(ess.unwrap() > 0.3, "the particle filter works here: N_eff/N_p {ess:?}");
    assert!(spread.is_some());
    let ratio = enkf / pf;
    assert!(
        (1.0 / 1.5..1.5).contains(&ratio),
        "EnKF {enkf} against PF {pf}: {ratio}"
    );
}

/// η of {4,10} on chain15 (Kuramoto, 100 members, 100 s) with f32 members against f64, over the same 16 runs (same truth and
/// measurement noise): the mean of ln η_r(f32) − ln η_r(f64) lies within 3
/// standard errors of 0 (measured −0.072, standard error 0.146), and the f32
/// runs really differ from the f64 ones. And `auto` picks f32 members where f32 resolves σ_w.
#[test]
fn f32_enkf_eta_agrees_with_f64_within_monte_carlo_error() {
    use netobs_dynamics::{KuramotoParams, Model, SensorSet, TimeGrid, VarMask};
    use netobs_filter::{Experiment, MonteCarlo, Normalization, Ranges};
    use netobs_topology::Graph;

    let graph = Graph::from_spec_str("chain15").unwrap();
    let model = Model::Kuramoto(KuramotoParams::default().check(&graph, 0).unwrap());
    let layout = model.layout();
    let experiment = |precision| {
        let config = FilterParams {
            particles: 100,
            precision,
            kind: FilterKind::EnsembleKalman {
                localize: None,
                inflation: 1.0,
            },
            ..FilterParams::default()
        }
        .check()
        .unwrap();
        let grid = TimeGrid::new(100.0, 0.1).unwrap();
        Experiment::new(model.clone(), layout.clone(), &model.initial_state(0), grid, config, 0).unwrap()
    };
    assert_eq!(experiment(Precision::Auto).precision(), Precision::F32);
    let runs = 16;
    let eta_runs = |precision| {
        let exp = experiment(precision);
        assert_eq!(exp.precision(), precision);
        let set = SensorSet::parse("4,10", VarMask::all(&layout), &layout).unwrap();
        let outcomes = MonteCarlo::new(2).unwrap().evaluate(&exp, &[set], 0..runs, &|| {});
        let ranges = Ranges::of(exp.truth(), &layout, Normalization::PerNode).unwrap();
        outcomes[0]
            .iter()
            .map(|o| o.eta(&layout, &ranges).unwrap())
            .collect::<Vec<f64>>()
    };
    let (wide, narrow) = (eta_runs(Precision::F64), eta_runs(Precision::F32));
    common::assert_log_ratio_within_monte_carlo_error(&narrow, &wide);
}
