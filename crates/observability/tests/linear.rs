//! A linear system ẋ = Ax, y = Cx: the AD observability matrix is Kalman's, an
//! unobservable pair has δ_o ≈ 0, and the Gramian matches the closed form.

use std::f64::consts::PI;

use netobs_dynamics::{Scalar, TimeGrid, VectorField, simulate};
use netobs_observability::{DependencyGraph, ObservabilityError, delta_o, gramian, jacobian, observability_matrix};

/// ẋ = A x with A dense row-major; zero entries are skipped so the pattern is A's.
struct Linear {
    n: usize,
    a: Vec<f64>,
}

impl VectorField for Linear {
    fn dim(&self) -> usize {
        self.n
    }
    fn eval<S: Scalar>(&self, x: &[S], dx: &mut [S]) {
        for i in 0..self.n {
            let mut acc = S::constant(0.0);
            for j in 0..self.n {
                let a = self.a[i * self.n + j];
                if a != 0.0 {
                    acc += x[j].scale(a);
                }
            }
            dx[i] = acc;
        }
    }
}

fn matmul(a: &[f64], b: &[f64], n: usize) -> Vec<f64> {
    let mut c = vec![0.0; n * n];
    for i in 0..n {
        for k in 0..n {
            for j in 0..n {
                c[i * n + j] += a[i * n + k] * b[k * n + j];
            }
        }
    }
    c
}

#[test]
fn observability_matrix_is_the_kalman_matrix() {
    let n = 3;
    let a = vec![0.1, 1.0, 0.0, -1.0, -0.2, 0.5, 0.3, 0.0, -1.0];
    let f = Linear { n, a: a.clone() };
    let jac = jacobian(&f, &[0.3, -1.0, 2.0]).unwrap();
    for i in 0..n {
        for j in 0..n {
            assert_eq!(jac[(i, j)], a[i * n + j]);
        }
    }
    let mut identity = vec![0.0; n * n];
    for i in 0..n {
        identity[i * n + i] = 1.0;
    }
    let powers = [identity, a.clone(), matmul(&a, &a, n)];
    for outputs in [vec![0], vec![0, 2], vec![1]] {
        let o = observability_matrix(&f, &[0.3, -1.0, 2.0], &outputs).unwrap();
        let m = outputs.len();
        assert_eq!((o.nrows(), o.ncols()), (n * m, n));
        // Block j of [C; CA; CA²] is rows `outputs` of A^j.
        for (j, p) in powers.iter().enumerate() {
            for (r, &s) in outputs.iter().enumerate() {
                for c in 0..n {
                    let kalman = p[s * n + c];
                    assert!((o[(j * m + r, c)] - kalman).abs() < 1e-14, "{outputs:?} j={j}");
                }
            }
        }
    }
}

#[test]
fn a_decoupled_state_is_unobservable_by_every_measure() {
    // x₂ decays on its own and never reaches the measured x₀.
    let f = Linear {
        n: 3,
        a: vec![0.0, 1.0, 0.0, -1.0, 0.0, 0.0, 0.0, 0.0, -1.0],
    };
    let d = delta_o(&f, &[1.0, 2.0, 3.0], &[0]).unwrap();
    assert!(d.eig < 1e-15 && d.svd < 1e-28, "{d:?}");
    assert!(!d.resolvable && !d.svd_resolvable);
    let s = DependencyGraph::from_field(&f, 1).unwrap();
    let check = s.check(&[0]).unwrap();
    assert_eq!(check.unreached, vec![2]);
    assert!(!check.is_observable());
    assert_eq!(s.minimum_sensors(), 2);
    // Measuring x₂ as well fixes both.
    let d = delta_o(&f, &[1.0, 2.0, 3.0], &[0, 2]).unwrap();
    assert!(d.resolvable && d.eig > 0.1, "{d:?}");
    assert!(s.is_structurally_observable(&[0, 2]).unwrap());
}

#[test]
fn identical_parallel_modes_are_generically_but_not_actually_observable() {
    // ẋ₀ = −x₀, ẋ₁ = −k x₁, ẋ₂ = x₀ + x₁ − x₂, y = x₂. With k = 1 the columns of O for
    // x₀ and x₁ coincide; the structural test speaks for generic values and says yes.
    let system = |k: f64| Linear {
        n: 3,
        a: vec![-1.0, 0.0, 0.0, 0.0, -k, 0.0, 1.0, 1.0, -1.0],
    };
    let d = delta_o(&system(1.0), &[0.5, 0.5, 0.5], &[2]).unwrap();
    assert!(!d.resolvable && d.eig < 1e-15, "{d:?}");
    let d = delta_o(&system(2.0), &[0.5, 0.5, 0.5], &[2]).unwrap();
    assert!(d.resolvable && d.eig > 1e-4, "{d:?}");
    for k in [1.0, 2.0] {
        let s = DependencyGraph::from_field(&system(k), 1).unwrap();
        assert!(s.is_structurally_observable(&[2]).unwrap());
        assert!(!s.is_structurally_observable(&[0]).unwrap());
    }
}

fn mul2(a: &[f64; 4], b: &[f64; 4]) -> [f64; 4] {
    [
        a[0] * b[0] + a[1] * b[2],
        a[0] * b[1] + a[1] * b[3],
        a[2] * b[0] + a[3] * b[2],
        a[2] * b[1] + a[3] * b[3],
    ]
}

#[test]
fn gramian_of_a_damped_rotation_matches_the_closed_form() {
    // A = [[−a, −ω], [ω, −a]]: e^{At} = e^{−at} R(ωt), C = (1, 0), so
    // C e^{At} = e^{−at} (cos ωt, −sin ωt) and W = Σ_k e^{−2a t_k} [c², −cs; −cs, s²] Δt.
    let (a, w) = (0.05, 2.0 * PI / 3.0);
    let f = Linear {
        n: 2,
        a: vec![-a, -w, w, -a],
    };
    let dt = 0.01;
    let traj = simulate(&f, &[1.0, -0.5], TimeGrid::new(10.0, dt).unwrap());
    let g = gramian(&f, &traj, &[0], 0..traj.len()).unwrap();
    let mut exact = [0.0; 4];
    for k in 0..traj.len() {
        let t = traj.time(k);
        let (s, c) = (w * t).sin_cos();
        let e = (-2.0 * a * t).exp() * dt;
        exact[0] += e * c * c;
        exact[1] -= e * c * s;
        exact[2] -= e * c * s;
        exact[3] += e * s * s;
    }
    // The RK4 tangent map differs from e^{AΔt} by O(Δt⁵) per step.
    for i in 0..2 {
        for j in 0..2 {
            let got = g.matrix[(i, j)];
            assert!(
                (got - exact[2 * i + j]).abs() < 1e-7,
                "W[{i},{j}] {got} vs {}",
                exact[2 * i + j]
            );
        }
    }
    // With Φ_k = M^k, M = Σ_{p≤4} (AΔt)^p / p! (RK4 on a linear field), W is exact.
    let h = [-a * dt, -w * dt, w * dt, -a * dt];
    let mut m = [1.0, 0.0, 0.0, 1.0];
    let mut term = [1.0, 0.0, 0.0, 1.0];
    for p in 1..=4 {
        term = mul2(&term, &h).map(|v| v / p as f64);
        for (mi, ti) in m.iter_mut().zip(term) {
            *mi += ti;
        }
    }
    let mut phi = [1.0, 0.0, 0.0, 1.0];
    let mut discrete = [0.0; 4];
    for _ in 0..traj.len() {
        let row = [phi[0], phi[1]];
        for i in 0..2 {
            for j in 0..2 {
                discrete[2 * i + j] += row[i] * row[j] * dt;
            }
        }
        phi = mul2(&m, &phi);
    }
    for i in 0..2 {
        for j in 0..2 {
            let got = g.matrix[(i, j)];
            assert!(
                (got - discrete[2 * i + j]).abs() < 1e-12,
                "W[{i},{j}] {got} vs {}",
                discrete[2 * i + j]
            );
        }
    }
    // The spectrum summary is that of W: closed-form 2 × 2 eigenvalues.
    let trace = discrete[0] + discrete[3];
    let det = discrete[0] * discrete[3] - discrete[1] * discrete[2];
    let disc = ((discrete[0] - discrete[3]).powi(2) / 4.0 + discrete[1] * discrete[1]).sqrt();
    let (lo, hi) = (trace / 2.0 - disc, trace / 2.0 + disc);
    assert_eq!(g.samples, traj.len());
    assert!((g.trace - trace).abs() < 1e-12);
    assert!((g.lambda_min - lo).abs() < 1e-12 && (g.lambda_max - hi).abs() < 1e-12);
    assert!((g.ratio - lo / hi).abs() < 1e-12);
    assert!((g.log_det.unwrap() - det.ln()).abs() < 1e-12);
}

#[test]
fn gramian_of_an_unobservable_pair_is_singular_and_overflow_is_an_error() {
    let f = Linear {
        n: 3,
        a: vec![0.0, 1.0, 0.0, -1.0, 0.0, 0.0, 0.0, 0.0, -1.0],
    };
    let traj = simulate(&f, &[1.0, 0.0, 1.0], TimeGrid::new(5.0, 0.01).unwrap());
    let g = gramian(&f, &traj, &[0], 0..traj.len()).unwrap();
    assert_eq!(g.lambda_min, 0.0);
    assert_eq!(g.log_det, None);
    assert_eq!(g.ratio, 0.0);
    assert!(g.lambda_max > 1.0);
    // A later window observes the state at its own start.
    let late = gramian(&f, &traj, &[0], 100..300).unwrap();
    assert_eq!(late.samples, 200);
    assert!((late.trace - g.trace * 200.0 / traj.len() as f64).abs() < 0.05 * late.trace);

    let unstable = Linear { n: 1, a: vec![10.0] };
    let traj = simulate(&unstable, &[1e-300], TimeGrid::new(80.0, 0.01).unwrap());
    assert!(matches!(
        gramian(&unstable, &traj, &[0], 0..traj.len()),
        Err(ObservabilityError::NonFinite { .. })
    ));
    assert!(matches!(
        gramian(&unstable, &traj, &[0], 5..5),
        Err(ObservabilityError::Sampling { .. })
    ));
}

/// The information bound on a linear-Gaussian network is the Kalman filter's
/// posterior covariance: the bound's covariance-form Riccati recursion from
/// P_0 = 0 against the information form of METHOD.md §14, J_1 = Q⁻¹ + HᵀR⁻¹H, then
/// J_{k+1} = Q⁻¹ + HᵀR⁻¹H − Q⁻¹F(J_k + FᵀQ⁻¹F)⁻¹FᵀQ⁻¹, inverted, at every step.
/// The network: ẋ_i = −a x_i + Σ_j w_ij (x_j − x_i) over a weighted digraph's arcs.
#[test]
fn the_bound_of_a_linear_network_is_the_kalman_covariance() {
    use faer::Mat;
    use faer::linalg::solvers::DenseSolveCore;
    use netobs_observability::{Linearisation, Riccati, information_bound};
    let n = 5;
    let arcs = [
        (0, 1, 1.5),
        (1, 2, -0.5),
        (2, 3, 1.0),
        (3, 4, 2.0),
        (4, 0, 0.5),
        (1, 3, 0.7),
        (0, 2, 0.3),
        (2, 0, 0.3),
    ];
    let mut a = vec![0.0; n * n];
    for i in 0..n {
        a[i * n + i] = -0.5;
    }
    for &(s, t, w) in &arcs {
        a[t * n + s] += w;
        a[t * n + t] -= w;
    }
    let f = Linear { n, a: a.clone() };
    let dt = 0.05;
    let steps = 200;
    let truth = simulate(
        &f,
        &[1.0, -0.5, 2.0, 0.0, 1.5],
        TimeGrid::new(steps as f64 * dt, dt).unwrap(),
    );
    let lin = Linearisation::along(&f, &truth).unwrap();
    assert_eq!(lin.steps(), steps);
    let sigma_w = [0.2, 0.1, 0.3, 0.15, 0.25];
    let (sigma_v, measured) = (0.1, [1usize, 4]);
    let phi = Mat::<f64>::from_fn(n, n, |i, j| f64::from(u8::from(i == j)) + dt * a[i * n + j]);
    let q_inv = Mat::<f64>::from_fn(n, n, |i, j| if i == j { 1.0 / (sigma_w[i] * sigma_w[i]) } else { 0.0 });
    let hrh = Mat::<f64>::from_fn(n, n, |i, j| {
        if i == j && measured.contains(&i) {
            1.0 / (sigma_v * sigma_v)
        } else {
            0.0
        }
    });
    let inverse = |m: &Mat<f64>| m.partial_piv_lu().inverse();
    let mut riccati = Riccati::new(&sigma_w, sigma_v, &measured).unwrap();
    let mut information = &q_inv + &hrh;
    let mut sums = vec![0.0; n];
    for k in 0..steps {
        riccati.step(&lin, k).unwrap();
        if k > 0 {
            let inner = inverse(&(&information + phi.transpose() * &q_inv * &phi));
            information = &q_inv + &hrh - &q_inv * &phi * inner * phi.transpose() * &q_inv;
        }
        let kalman = inverse(&information);
        let p = riccati.covariance();
        let scale = (0..n).map(|i| kalman[(i, i)]).fold(0.0, f64::max);
        for i in 0..n {
            for j in 0..n {
                let d = (p[(i, j)] - kalman[(i, j)]).abs();
                assert!(
                    d <= 1e-10 * scale,
                    "step {}: P[{i},{j}] = {} vs Kalman {}",
                    k + 1,
                    p[(i, j)],
                    kalman[(i, j)]
                );
            }
            sums[i] += p[(i, i)];
        }
    }
    assert_eq!(information_bound(&lin, &sigma_w, sigma_v, &measured).unwrap(), sums);
    // More information never hurts: adding a sensor lowers the bound at every state.
    let more = information_bound(&lin, &sigma_w, sigma_v, &[1, 2, 4]).unwrap();
    assert!(more.iter().zip(&sums).all(|(m, s)| m <= s) && more[2] < sums[2]);
}
