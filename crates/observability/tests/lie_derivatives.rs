//! Lie derivatives and δ_o from Taylor-mode AD against hand-computed values, finite
//! differences and the nested-Jacobian definition, for every model.

use faer::Mat;
use netobs_dynamics::stream::seeded;
use netobs_dynamics::{ChaoticSystem, KuramotoParams, Model, RosslerParams, TimeGrid, VectorField, simulate};
use netobs_observability::{
    ObservabilityError, delta_o, global_delta_o, jacobian, lie_derivatives, observability_matrix,
};
use netobs_topology::Graph;
use rand::RngExt;

fn graph(spec: &str) -> Graph {
    Graph::from_spec_str(spec).unwrap()
}

/// Every model of the workspace with a few sensor sets each.
fn models() -> Vec<(String, Model, Vec<Vec<usize>>)> {
    let mut out = Vec::new();
    for spec in ["chain4", "ring5"] {
        let k = KuramotoParams::default().check(&graph(spec), 0).unwrap();
        out.push((spec.to_string(), Model::Kuramoto(k), vec![vec![0], vec![1, 3]]));
    }
    let r = RosslerParams::default().check(&graph("chain3")).unwrap();
    out.push(("rossler chain3".into(), Model::Rossler(r), vec![vec![1], vec![0, 7]]));
    for name in ChaoticSystem::NAMES {
        let s = ChaoticSystem::by_name(name).unwrap();
        out.push((name.into(), Model::Chaotic(s), vec![vec![0], vec![1], vec![2]]));
    }
    out
}

/// A random state; Chua's states keep away from its kinks at x = ±1.
fn random_state(model: &Model, rng: &mut impl RngExt) -> Vec<f64> {
    loop {
        let x: Vec<f64> = (0..model.dim()).map(|_| rng.random_range(-2.0..2.0)).collect();
        if model.name() != "chua" || ((x[0] - 1.0).abs() > 0.05 && (x[0] + 1.0).abs() > 0.05) {
            return x;
        }
    }
}

fn max_abs(m: &Mat<f64>) -> f64 {
    let mut a: f64 = 0.0;
    for i in 0..m.nrows() {
        for j in 0..m.ncols() {
            a = a.max(m[(i, j)].abs());
        }
    }
    a
}

#[test]
fn rossler_measured_through_y_has_the_hand_computed_constant_matrix() {
    // L⁰ = y, L¹ = x + a y, L² = −y − z + a(x + a y): rows (0,1,0), (1,a,0), (a,a²−1,−1).
    let f = ChaoticSystem::by_name("rossler").unwrap();
    let a = 0.398;
    let expected = [[0.0, 1.0, 0.0], [1.0, a, 0.0], [a, a * a - 1.0, -1.0]];
    let mut rng = seeded(11);
    for _ in 0..5 {
        let x: Vec<f64> = (0..3).map(|_| rng.random_range(-10.0..10.0)).collect();
        let o = observability_matrix(&f, &x, &[1]).unwrap();
        assert_eq!((o.nrows(), o.ncols()), (3, 3));
        for (r, row) in expected.iter().enumerate() {
            for (c, &e) in row.iter().enumerate() {
                assert!((o[(r, c)] - e).abs() < 1e-12, "O[{r},{c}] = {} at {x:?}", o[(r, c)]);
            }
        }
    }
}

#[test]
fn gradients_agree_with_central_differences_of_the_values_for_every_model() {
    let mut rng = seeded(5);
    for (name, model, sets) in models() {
        let n = model.dim();
        for outputs in &sets {
            for _ in 0..3 {
                let x = random_state(&model, &mut rng);
                let lie = lie_derivatives(&model, &x, outputs, n).unwrap();
                let scale = 1.0 + max_abs(&lie.gradients);
                for c in 0..n {
                    let h = 1e-5 * (1.0 + x[c].abs());
                    let mut plus = x.clone();
                    let mut minus = x.clone();
                    plus[c] += h;
                    minus[c] -= h;
                    let vp = lie_derivatives(&model, &plus, outputs, n).unwrap().values;
                    let vm = lie_derivatives(&model, &minus, outputs, n).unwrap().values;
                    for r in 0..vp.len() {
                        let fd = (vp[r] - vm[r]) / (2.0 * h);
                        let ad = lie.gradients[(r, c)];
                        assert!(
                            (fd - ad).abs() <= 1e-6 * scale,
                            "{name} outputs {outputs:?} row {r} col {c}: AD {ad} vs FD {fd}"
                        );
                    }
                }
            }
        }
    }
}

#[test]
fn values_follow_the_nested_jacobian_definition() {
    // L⁰h = x_o, L¹h = f_o(x), L^{j+1}h = ∇L^j h · f(x).
    let mut rng = seeded(9);
    for (name, model, sets) in models() {
        let n = model.dim();
        for outputs in &sets {
            let x = random_state(&model, &mut rng);
            let fx = model.eval_alloc(&x);
            let lie = lie_derivatives(&model, &x, outputs, n).unwrap();
            let m = outputs.len();
            for (r, &o) in outputs.iter().enumerate() {
                assert_eq!(lie.values[r], x[o], "{name}");
                assert!(
                    (lie.values[m + r] - fx[o]).abs() < 1e-12 * (1.0 + fx[o].abs()),
                    "{name}"
                );
            }
            for j in 0..n - 1 {
                for r in 0..m {
                    let row = j * m + r;
                    let nested: f64 = (0..n).map(|c| lie.gradients[(row, c)] * fx[c]).sum();
                    let next = lie.values[row + m];
                    assert!(
                        (nested - next).abs() <= 1e-10 * (1.0 + next.abs()),
                        "{name} {outputs:?} j = {j}: ∇L·f = {nested}, L^(j+1) = {next}"
                    );
                }
            }
        }
    }
}

#[test]
fn jacobian_agrees_with_central_differences_of_f() {
    let mut rng = seeded(3);
    for (name, model, _) in models() {
        let n = model.dim();
        let x = random_state(&model, &mut rng);
        let jac = jacobian(&model, &x).unwrap();
        for c in 0..n {
            let h = 1e-6;
            let mut plus = x.clone();
            let mut minus = x.clone();
            plus[c] += h;
            minus[c] -= h;
            let (fp, fm) = (model.eval_alloc(&plus), model.eval_alloc(&minus));
            for r in 0..n {
                let fd = (fp[r] - fm[r]) / (2.0 * h);
                assert!((fd - jac[(r, c)]).abs() < 1e-6 * (1.0 + fd.abs()), "{name} [{r},{c}]");
            }
        }
    }
}

#[test]
fn delta_o_of_rossler_y_is_the_constant_matrix_spectrum() {
    // O is constant, so δ_o is the same everywhere and equals its own SVD form.
    let f = ChaoticSystem::by_name("rossler").unwrap();
    let d1 = delta_o(&f, &[1.0, 2.0, 3.0], &[1]).unwrap();
    let d2 = delta_o(&f, &[-4.0, 0.5, 9.0], &[1]).unwrap();
    assert!((d1.eig - d2.eig).abs() < 1e-12);
    assert!((d1.eig - d1.svd).abs() < 1e-12);
    assert!(d1.resolvable && d1.svd_resolvable);
    assert!(d1.eig > 1e-3 && d1.eig < 1.0, "{d1:?}");
}

#[test]
fn global_delta_o_is_the_mean_over_the_chosen_samples_for_any_thread_count() {
    let f = ChaoticSystem::by_name("lorenz").unwrap();
    let x0 = Model::Chaotic(f).initial_state(4);
    let traj = simulate(&f, &x0, TimeGrid::new(5.0, 0.01).unwrap());
    let run = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| global_delta_o(&f, &traj, &[0], 100, 7).unwrap())
    };
    let g = run(1);
    assert_eq!(g, run(2));
    let ks: Vec<usize> = (100..traj.len()).step_by(7).collect();
    assert_eq!(g.samples, ks.len());
    let mean = ks
        .iter()
        .map(|&k| delta_o(&f, traj.state(k), &[0]).unwrap().eig)
        .sum::<f64>()
        / ks.len() as f64;
    assert!((g.delta_o - mean).abs() <= 1e-15 * mean);
    assert!(g.resolvable && g.resolvable_fraction == 1.0 && g.delta_o > 0.0);
}

#[test]
fn bad_inputs_are_errors_not_nan() {
    let f = ChaoticSystem::by_name("lorenz").unwrap();
    let traj = simulate(&f, &[1.0, 1.0, 1.0], TimeGrid::new(1.0, 0.01).unwrap());
    assert!(matches!(
        delta_o(&f, &[1.0, f64::NAN, 0.0], &[0]),
        Err(ObservabilityError::NonFinite { .. })
    ));
    assert!(matches!(
        delta_o(&f, &[1.0, 0.0], &[0]),
        Err(ObservabilityError::Dimension { .. })
    ));
    assert_eq!(delta_o(&f, &[1.0; 3], &[]), Err(ObservabilityError::NoOutputs));
    assert!(matches!(
        delta_o(&f, &[1.0; 3], &[3]),
        Err(ObservabilityError::StateIndex { index: 3, dim: 3 })
    ));
    assert!(matches!(
        global_delta_o(&f, &traj, &[0], traj.len(), 1),
        Err(ObservabilityError::Sampling { .. })
    ));
    assert!(matches!(
        global_delta_o(&f, &traj, &[0], 0, 0),
        Err(ObservabilityError::Sampling { .. })
    ));
    // Lie derivatives of order ≥ 2 of x² blow up at a huge state: an error, not inf/NaN.
    let l84 = ChaoticSystem::by_name("lorenz84").unwrap();
    assert!(matches!(
        delta_o(&l84, &[1e120, 1e120, 1e120], &[0]),
        Err(ObservabilityError::NonFinite { .. })
    ));
}
