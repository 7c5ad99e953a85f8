//! Integrator orders and model identities with known answers.

use netobs_dynamics::{
    ChaoticSystem, Euler, KuramotoParams, Model, Rk4, RosslerParams, Scalar, TimeGrid, VectorField, simulate,
};
use netobs_topology::Graph;

/// ẋ = y, ẏ = −x: x(t) = cos t, y(t) = −sin t from (1, 0).
struct Harmonic;

impl VectorField for Harmonic {
    fn dim(&self) -> usize {
        2
    }
    fn eval<S: Scalar>(&self, x: &[S], dx: &mut [S]) {
        dx[0] = x[1];
        dx[1] = -x[0];
    }
}

fn rk4_error(dt: f64) -> f64 {
    let traj = simulate(&Harmonic, &[1.0, 0.0], TimeGrid::new(2.0, dt).unwrap());
    let end = traj.state(traj.len() - 1);
    ((end[0] - 2f64.cos()).powi(2) + (end[1] + 2f64.sin()).powi(2)).sqrt()
}

fn euler_error(dt: f64) -> f64 {
    let grid = TimeGrid::new(2.0, dt).unwrap();
    let mut x = [1.0, 0.0];
    let mut euler = Euler::new(2);
    for _ in 0..grid.steps() {
        euler.step(&Harmonic, &mut x, dt, &[0.0, 0.0]);
    }
    ((x[0] - 2f64.cos()).powi(2) + (x[1] + 2f64.sin()).powi(2)).sqrt()
}

#[test]
fn rk4_converges_at_fourth_order() {
    let errs: Vec<f64> = [0.1, 0.05, 0.025].iter().map(|&dt| rk4_error(dt)).collect();
    for w in errs.windows(2) {
        let order = (w[0] / w[1]).log2();
        assert!((order - 4.0).abs() < 0.15, "observed order {order}, errors {errs:?}");
    }
}

#[test]
fn euler_converges_at_first_order() {
    let errs: Vec<f64> = [0.01, 0.005, 0.0025].iter().map(|&dt| euler_error(dt)).collect();
    for w in errs.windows(2) {
        let order = (w[0] / w[1]).log2();
        assert!((order - 1.0).abs() < 0.05, "observed order {order}, errors {errs:?}");
    }
}

#[test]
fn euler_adds_the_noise_it_is_given() {
    let mut x = [1.0, 0.0];
    Euler::new(2).step(&Harmonic, &mut x, 0.1, &[0.5, -0.25]);
    assert_eq!(x, [1.5, -0.1 - 0.25]);
}

#[test]
fn uncoupled_kuramoto_advances_each_phase_by_omega_t() {
    let g = Graph::from_spec_str("ring6").unwrap();
    let k = KuramotoParams {
        coupling: 0.0,
        ..KuramotoParams::default()
    }
    .check(&g, 3)
    .unwrap();
    let model = Model::Kuramoto(k.clone());
    let x0 = model.initial_state(3);
    let traj = simulate(&model, &x0, TimeGrid::new(50.0, 0.1).unwrap());
    for (kstep, state) in traj.states().enumerate() {
        let t = traj.time(kstep);
        for i in 0..6 {
            assert!((state[i] - (x0[i] + k.omega()[i] * t)).abs() < 1e-9);
        }
    }
}

#[test]
fn coupling_pulls_kuramoto_phases_together() {
    let g = Graph::from_spec_str("complete4").unwrap();
    let spread = |rho: f64| {
        let k = KuramotoParams {
            coupling: rho,
            ..KuramotoParams::default()
        }
        .check(&g, 1)
        .unwrap();
        let traj = simulate(&k, &[0.0, 0.5, 1.0, 1.5], TimeGrid::new(100.0, 0.1).unwrap());
        let end = traj.state(traj.len() - 1);
        end.iter().cloned().fold(f64::MIN, f64::max) - end.iter().cloned().fold(f64::MAX, f64::min)
    };
    assert!(spread(1.0) < 0.2 * spread(0.0));
}

#[test]
fn uncoupled_rossler_chain_equals_independent_single_systems() {
    let g = Graph::from_spec_str("chain5").unwrap();
    let net = RosslerParams {
        coupling: 0.0,
        ..RosslerParams::default()
    }
    .check(&g)
    .unwrap();
    let model = Model::Rossler(net.clone());
    let x0 = model.initial_state(11);
    let grid = TimeGrid::new(30.0, 0.01).unwrap();
    let traj = simulate(&model, &x0, grid);
    for i in 0..5 {
        let single = ChaoticSystem::Rossler {
            a: net.a()[i],
            b: 2.0,
            c: 4.0,
        };
        let alone = simulate(&single, &x0[3 * i..3 * i + 3], grid);
        for k in 0..traj.len() {
            for v in 0..3 {
                assert!((traj.state(k)[3 * i + v] - alone.state(k)[v]).abs() < 1e-12);
            }
        }
    }
    assert_eq!(net.a()[0], 0.388);
    assert!((net.a()[4] - 0.408).abs() < 1e-15);
}

#[test]
fn rossler_coupling_variable_changes_the_dynamics() {
    let g = Graph::from_spec_str("chain3").unwrap();
    let x0 = Model::Rossler(RosslerParams::default().check(&g).unwrap()).initial_state(2);
    let grid = TimeGrid::new(5.0, 0.01).unwrap();
    let ends: Vec<Vec<f64>> = ["x", "y", "z"]
        .iter()
        .map(|v| {
            let p = RosslerParams {
                couple: v.parse().unwrap(),
                coupling: 0.5,
                ..RosslerParams::default()
            };
            let traj = simulate(&p.check(&g).unwrap(), &x0, grid);
            traj.state(traj.len() - 1).to_vec()
        })
        .collect();
    assert_ne!(ends[0], ends[1]);
    assert_ne!(ends[1], ends[2]);
}

#[test]
fn same_seed_same_trajectory_different_seed_different() {
    let g = Graph::from_spec_str("chain15").unwrap();
    let model = Model::Kuramoto(KuramotoParams::default().check(&g, 0).unwrap());
    let grid = TimeGrid::new(20.0, 0.1).unwrap();
    let a = simulate(&model, &model.initial_state(42), grid);
    let b = simulate(&model, &model.initial_state(42), grid);
    let c = simulate(&model, &model.initial_state(43), grid);
    assert_eq!(a, b);
    assert_ne!(a, c);
    assert_eq!(a.len(), 201);
}

#[test]
fn chaotic_benchmarks_stay_bounded_and_move() {
    for name in ChaoticSystem::NAMES {
        let sys = ChaoticSystem::by_name(name).unwrap();
        let grid = TimeGrid::new(20.0, sys.default_step()).unwrap();
        let traj = simulate(&sys, &[0.1, 0.2, 0.3], grid);
        let end = traj.state(traj.len() - 1);
        assert!(end.iter().all(|v| v.is_finite() && v.abs() < 1e3), "{name}: {end:?}");
        assert!(
            end.iter().zip([0.1, 0.2, 0.3]).any(|(a, b)| (a - b).abs() > 1e-3),
            "{name} did not move"
        );
    }
    assert!(ChaoticSystem::by_name("duffing").is_err());
}

#[test]
fn time_grid_rejects_bad_steps() {
    assert!(TimeGrid::new(0.05, 0.1).unwrap_err().to_string().contains("horizon"));
    assert!(TimeGrid::new(10.0, 0.0).unwrap_err().to_string().contains("dt"));
    assert!(TimeGrid::new(10.0, f64::NAN).is_err());
    assert_eq!(TimeGrid::new(500.0, 0.1).unwrap().steps(), 5000);
    assert!(TimeGrid::new(1e12, 0.1).unwrap_err().to_string().contains("limit"));
}

#[test]
fn rk4_struct_is_reusable_across_steps() {
    let mut rk = Rk4::new(2);
    let mut x = [1.0, 0.0];
    for _ in 0..20 {
        rk.step(&Harmonic, &mut x, 0.1);
    }
    assert!((x[0] - 2f64.cos()).abs() < 1e-5);
}

#[test]
fn a_grid_whose_last_time_would_overflow_is_refused() {
    // Found by fuzzing: 1.8e308 / 3.7e307 rounds to 5 steps, and 5 · 3.7e307 = inf.
    let err = TimeGrid::new(f64::MAX, 3.720_664_918_514_562_5e307).unwrap_err();
    assert!(err.to_string().contains("overflow"), "{err}");
    let ok = TimeGrid::new(1e300, 1e299).unwrap();
    assert_eq!(ok.steps(), 10);
    assert!(ok.horizon().is_finite());
}
