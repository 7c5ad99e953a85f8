//! Integrators: classical RK4 for the truth, explicit Euler with additive noise for
//! the filter's model, and the sampled truth trajectory.

use crate::{DynamicsError, Scalar, VectorField};

/// Most steps a time grid may have (the truth stores every sample).
pub const MAX_STEPS: usize = 100_000_000;

/// A validated time grid: `steps` steps of `dt`, samples at t = 0, dt, …, steps·dt.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TimeGrid {
    dt: f64,
    steps: usize,
}

impl TimeGrid {
    /// `horizon / dt` steps, rounded to the nearest integer.
    pub fn new(horizon: f64, dt: f64) -> Result<Self, DynamicsError> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(DynamicsError::parameter("dt", dt, "must be a positive finite number"));
        }
        if !horizon.is_finite() {
            return Err(DynamicsError::parameter("horizon", horizon, "must be finite"));
        }
        if horizon < dt {
            return Err(DynamicsError::parameter(
                "horizon",
                horizon,
                format!("must be at least one step (dt = {dt})"),
            ));
        }
        let steps = (horizon / dt).round();
        // Rounding up may push the last time, steps · dt, past f64::MAX.
        if !(steps * dt).is_finite() {
            return Err(DynamicsError::parameter(
                "horizon",
                horizon,
                format!("{steps} steps of dt = {dt} overflow the largest time"),
            ));
        }
        if steps > MAX_STEPS as f64 {
            return Err(DynamicsError::parameter(
                "horizon",
                horizon,
                format!("needs {steps:e} steps of dt = {dt}; the limit is {MAX_STEPS:e}"),
            ));
        }
        Ok(TimeGrid {
            dt,
            steps: steps as usize,
        })
    }
    pub fn dt(&self) -> f64 {
        self.dt
    }
    pub fn steps(&self) -> usize {
        self.steps
    }
    pub fn horizon(&self) -> f64 {
        self.dt * self.steps as f64
    }
}

/// Classical fourth-order Runge–Kutta with its stage buffers.
#[derive(Debug, Clone)]
pub struct Rk4<S> {
    k1: Vec<S>,
    k2: Vec<S>,
    k3: Vec<S>,
    k4: Vec<S>,
    stage: Vec<S>,
    scratch: Vec<S>,
}

impl<S: Scalar> Rk4<S> {
    pub fn new(dim: usize) -> Self {
        let z = vec![S::constant(0.0); dim];
        Rk4 {
            k1: z.clone(),
            k2: z.clone(),
            k3: z.clone(),
            k4: z.clone(),
            stage: z,
            scratch: Vec::new(),
        }
    }

    /// x ← x + dt/6 (k1 + 2k2 + 2k3 + k4).
    pub fn step<F: VectorField>(&mut self, f: &F, x: &mut [S], dt: f64) {
        let n = x.len();
        f.eval_with(x, &mut self.k1, &mut self.scratch);
        for i in 0..n {
            self.stage[i] = x[i] + self.k1[i].scale(0.5 * dt);
        }
        f.eval_with(&self.stage, &mut self.k2, &mut self.scratch);
        for i in 0..n {
            self.stage[i] = x[i] + self.k2[i].scale(0.5 * dt);
        }
        f.eval_with(&self.stage, &mut self.k3, &mut self.scratch);
        for i in 0..n {
            self.stage[i] = x[i] + self.k3[i].scale(dt);
        }
        f.eval_with(&self.stage, &mut self.k4, &mut self.scratch);
        for i in 0..n {
            let sum = self.k1[i] + (self.k2[i] + self.k3[i]).scale(2.0) + self.k4[i];
            x[i] += sum.scale(dt / 6.0);
        }
    }
}

/// Explicit Euler with additive noise: x_k = x_{k−1} + Δt f(x_{k−1}) + w_k.
#[derive(Debug, Clone)]
pub struct Euler<S> {
    dx: Vec<S>,
    scratch: Vec<S>,
}

impl<S: Scalar> Euler<S> {
    pub fn new(dim: usize) -> Self {
        Euler {
            dx: vec![S::constant(0.0); dim],
            scratch: Vec::new(),
        }
    }

    /// One step; `noise` is w_k (pass zeros for the deterministic step).
    pub fn step<F: VectorField>(&mut self, f: &F, x: &mut [S], dt: f64, noise: &[S]) {
        f.eval_with(x, &mut self.dx, &mut self.scratch);
        for i in 0..x.len() {
            x[i] += self.dx[i].scale(dt) + noise[i];
        }
    }
}

/// States sampled every step, t = 0 included, stored row-major (one row per time).
#[derive(Debug, Clone, PartialEq)]
pub struct Trajectory {
    grid: TimeGrid,
    dim: usize,
    samples: Vec<f64>,
}

impl Trajectory {
    /// A trajectory from its samples (row-major, `dim` values per time, one
    /// row per grid point t = 0, dt, …).
    pub fn from_samples(grid: TimeGrid, dim: usize, samples: Vec<f64>) -> Self {
        assert_eq!(samples.len(), dim * (grid.steps() + 1), "one row per grid point");
        Trajectory { grid, dim, samples }
    }
    pub fn grid(&self) -> TimeGrid {
        self.grid
    }
    pub fn dim(&self) -> usize {
        self.dim
    }
    /// Number of samples (steps + 1).
    pub fn len(&self) -> usize {
        self.samples.len() / self.dim
    }
    pub fn is_empty(&self) -> bool {
        self.samples.is_empty()
    }
    pub fn time(&self, k: usize) -> f64 {
        k as f64 * self.grid.dt()
    }
    pub fn state(&self, k: usize) -> &[f64] {
        &self.samples[k * self.dim..(k + 1) * self.dim]
    }
    /// Iterator over the sampled states.
    pub fn states(&self) -> std::slice::ChunksExact<'_, f64> {
        self.samples.chunks_exact(self.dim)
    }
}

/// Integrates the truth with RK4 from `x0` over `grid`.
pub fn simulate<F: VectorField>(f: &F, x0: &[f64], grid: TimeGrid) -> Trajectory {
    let dim = f.dim();
    assert_eq!(x0.len(), dim, "initial state has the wrong dimension");
    let mut samples = Vec::with_capacity(dim * (grid.steps() + 1));
    let mut x = x0.to_vec();
    let mut rk4 = Rk4::new(dim);
    samples.extend_from_slice(&x);
    for _ in 0..grid.steps() {
        rk4.step(f, &mut x, grid.dt());
        samples.extend_from_slice(&x);
    }
    Trajectory { grid, dim, samples }
}
