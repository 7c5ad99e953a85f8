//! The stochastic ensemble Kalman filter with perturbed observations, Schur-product
//! localisation by graph distance and multiplicative inflation (METHOD.md §12).
//!
//! Why the stochastic EnKF and not the ETKF: localising the covariance by a taper
//! on the gain, K = (ρ ∘ P Hᵀ)(ρ_H ∘ H P Hᵀ + R)⁻¹, is direct for it, and with the
//! few measured variables a sensor set has (m of them) an analysis costs
//! O(m² N + n_ρ m N), n_ρ the states within the taper's support. The ETKF
//! localises only through a local analysis per node (the LETKF), an N × N
//! eigendecomposition at every node and step. Perturbing the observations adds
//! sampling noise of order 1/√N to the analysis, which the Kalman comparison in
//! `tests/ensemble.rs` measures.

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::llt;
use faer::{MatMut, Par};
use netobs_dynamics::VectorField;
use rand::Rng;
use rand_distr::{Distribution, StandardNormal};

use crate::dots;
use crate::lanes::{self, Lanes};
use crate::precision::{Batch, NormalPairs};
use crate::{FilterConfig, FilterKind, Particles};

/// Gaspari & Cohn's (1999, eq. 4.10) compactly supported fifth-order taper at
/// z = d / c: 1 at z = 0, 0.208 at z = 1, zero from z = 2.
pub fn gaspari_cohn(z: f64) -> f64 {
    let z = z.abs();
    if z <= 1.0 {
        (((-0.25 * z + 0.5) * z + 0.625) * z - 5.0 / 3.0) * z * z + 1.0
    } else if z < 2.0 {
        ((((z / 12.0 - 0.5) * z + 0.625) * z + 5.0 / 3.0) * z - 5.0) * z + 4.0 - 2.0 / (3.0 * z)
    } else {
        0.0
    }
}

/// Hop distances between every pair of nodes, row-major, `u32::MAX` for
/// unreachable pairs: what localisation measures distance in.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct HopDistances {
    nodes: usize,
    hops: Vec<u32>,
}

impl HopDistances {
    /// `hops[i * nodes + j]` = d(i, j); panics unless `hops` has nodes² values.
    pub fn new(nodes: usize, hops: Vec<u32>) -> Self {
        assert_eq!(hops.len(), nodes * nodes, "one distance per pair of nodes");
        HopDistances { nodes, hops }
    }

    pub fn nodes(&self) -> usize {
        self.nodes
    }

    /// d(i, j), `None` when j cannot be reached from i.
    pub fn get(&self, i: usize, j: usize) -> Option<u32> {
        Some(self.hops[i * self.nodes + j]).filter(|&d| d != u32::MAX)
    }
}

/// The localisation weights of one sensor set: for every state v the measured
/// rows j whose taper ρ(d(node v, node r_j)) is non-zero, and ρ between the
/// measured rows themselves.
#[derive(Debug, Clone)]
struct Taper {
    /// Row v's entries are `entries[starts[v]..starts[v + 1]]`, as (j, ρ).
    starts: Vec<usize>,
    entries: Vec<(usize, f64)>,
    /// m × m, row-major.
    between_rows: Vec<f64>,
}

impl Taper {
    /// ρ = GC(d / c) over hop distance (unreachable pairs get 0) or, without
    /// localisation, 1 everywhere. `vars` is the number of variables per node.
    fn new(dim: usize, vars: usize, rows: &[usize], localize: Option<(f64, &HopDistances)>) -> Self {
        let rho = |a: usize, b: usize| match localize {
            None => 1.0,
            Some((c, hops)) => hops
                .get(a / vars, b / vars)
                .map_or(0.0, |d| gaspari_cohn(f64::from(d) / c)),
        };
        let mut starts = Vec::with_capacity(dim + 1);
        let mut entries = Vec::new();
        for v in 0..dim {
            starts.push(entries.len());
            entries.extend(
                rows.iter()
                    .enumerate()
                    .map(|(j, &r)| (j, rho(v, r)))
                    .filter(|&(_, w)| w > 0.0),
            );
        }
        starts.push(entries.len());
        let between_rows = rows
            .iter()
            .flat_map(|&a| rows.iter().map(move |&b| rho(a, b)))
            .collect();
        Taper {
            starts,
            entries,
            between_rows,
        }
    }

    fn of_state(&self, v: usize) -> &[(usize, f64)] {
        &self.entries[self.starts[v]..self.starts[v + 1]]
    }
}

/// A stochastic EnKF with its buffers; nothing is allocated per step.
///
/// Per step: propagate every member through the Euler model with process noise
/// (as the particle filter's particles), inflate the anomalies A = X − x̄ by λ,
/// then with the measured anomalies H A and the perturbed innovations
/// D = y + σ_v ε − H X (ε ~ N(0, I) per member):
/// S = ρ_H ∘ (H A (H A)ᵀ / (N − 1)) + σ_v² I, Z = S⁻¹ D (Cholesky, faer), and
/// X_v ← X_v + Σ_j ρ_vj (A_v · (H A)_j / (N − 1)) Z_j. The estimate is the analysis
/// mean, and the analysis variance Σ_v var(X_v) is kept for the spread-to-error
/// ratio. A member whose state turns non-finite ends the run (diverged).
///
/// The members are `B`'s precision (f64 [`Lanes`] or f32 [`crate::Lanes32`]);
/// the analysis (means, anomalies, S, the gains) is f64 in both, each member
/// rounded back to its precision after each measured variable's update.
pub struct EnsembleKalman<'m, F, B: Batch = Lanes> {
    model: &'m F,
    dt: f64,
    sigma_v: f64,
    inflation: f64,
    rows: Vec<usize>,
    taper: Taper,
    members: Particles<B>,
    normals: B::Normals,
    sigma_w: Vec<f64>,
    mean: Vec<f64>,
    /// H A, m × N row-major.
    measured_anomalies: Vec<f64>,
    /// D, then Z = S⁻¹ D in place; m × N row-major.
    innovations: Vec<f64>,
    /// S, then its Cholesky factor; m × m row-major.
    innovation_cov: Vec<f64>,
    /// One state's anomalies A_v.
    anomaly: Vec<f64>,
    /// A_v · (H A)_j for the rows j of one state's taper.
    gain_dots: Vec<f64>,
    solve_memory: MemBuffer,
    estimate: Vec<f64>,
    variance: f64,
}

impl<F, B: Batch> std::fmt::Debug for EnsembleKalman<'_, F, B> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("EnsembleKalman")
            .field("members", &self.members.count())
            .field("rows", &self.rows)
            .field("inflation", &self.inflation)
            .finish_non_exhaustive()
    }
}

impl<'m, F: VectorField, B: Batch> EnsembleKalman<'m, F, B> {
    /// All members start at `x0`; `rows` are the measured state indices (C) and
    /// `vars` the variables per node. `localize` pairs the half-width c with the
    /// graph's hop distances; panics if `config` is not an EnKF's. The process-noise
    /// generators are seeded from `rng`, which [`Self::step`] then uses for the
    /// observation perturbations.
    pub fn new<R: Rng>(
        model: &'m F,
        config: FilterConfig,
        dt: f64,
        x0: &[f64],
        rows: &[usize],
        vars: usize,
        hops: Option<&HopDistances>,
        rng: &mut R,
    ) -> Self {
        let FilterKind::EnsembleKalman { localize, inflation } = config.kind() else {
            panic!("EnsembleKalman needs an ensemble Kalman filter configuration");
        };
        let localize = localize.map(|c| (c, hops.expect("localisation needs the graph's hop distances")));
        let (n, m) = (config.particles(), rows.len());
        let llt_scratch = llt::factor::cholesky_in_place_scratch::<f64>(m, Par::Seq, Default::default());
        let solve_scratch = llt::solve::solve_in_place_scratch::<f64>(m, n, Par::Seq);
        EnsembleKalman {
            model,
            dt,
            sigma_v: config.sigma_v(),
            inflation,
            rows: rows.to_vec(),
            taper: Taper::new(x0.len(), vars, rows, localize),
            members: Particles::new(n, x0),
            normals: B::Normals::from_rng(rng),
            sigma_w: (0..x0.len()).map(|v| config.sigma_w().of_state(v)).collect(),
            mean: vec![0.0; x0.len()],
            measured_anomalies: vec![0.0; m * n],
            innovations: vec![0.0; m * n],
            innovation_cov: vec![0.0; m * m],
            anomaly: vec![0.0; n],
            gain_dots: vec![0.0; m],
            solve_memory: MemBuffer::new(llt_scratch.or(solve_scratch)),
            estimate: x0.to_vec(),
            variance: 0.0,
        }
    }

    /// x̂ of the last step (x0 before the first): the analysis mean.
    pub fn estimate(&self) -> &[f64] {
        &self.estimate
    }

    /// Σ_v of the analysis ensemble's variance (divisor N − 1) at the last step.
    pub fn variance(&self) -> f64 {
        self.variance
    }

    /// The members after the last step's analysis.
    pub fn members(&self) -> &Particles<B> {
        &self.members
    }

    /// Processes measurement `y` (one value per measured row); false when a
    /// member turned non-finite (the run diverged).
    pub fn step<R: Rng>(&mut self, y: &[f64], rng: &mut R) -> bool {
        ensemble_step_dispatch(self, y, rng)
    }

    #[inline(always)]
    fn step_body<R: Rng>(&mut self, y: &[f64], rng: &mut R) -> bool {
        let n = self.members.count();
        let m = self.rows.len();
        let dim = self.members.dim();
        self.members
            .propagate(None, self.model, self.dt, &self.sigma_w, &mut self.normals);
        if !lanes::all_finite(self.members.finiteness()) {
            return false;
        }
        let inv_n = 1.0 / n as f64;
        for v in 0..dim {
            let mean = lanes::sum(self.members.variable(v)) * inv_n;
            self.mean[v] = mean;
            if self.inflation != 1.0 {
                for x in self.members.variable_mut(v) {
                    *x = B::elem(mean + self.inflation * ((*x).into() - mean));
                }
            }
        }
        for (j, (&row, &yj)) in self.rows.iter().zip(y).enumerate() {
            let member = self.members.variable(row);
            let mean = self.mean[row];
            let anomalies = &mut self.measured_anomalies[j * n..(j + 1) * n];
            let innovations = &mut self.innovations[j * n..(j + 1) * n];
            for ((a, d), &x) in anomalies.iter_mut().zip(innovations.iter_mut()).zip(member) {
                let x: f64 = x.into();
                let eps: f64 = StandardNormal.sample(rng);
                *a = x - mean;
                *d = yj + self.sigma_v * eps - x;
            }
        }
        let inv_dof = 1.0 / (n - 1) as f64;
        for a in 0..m {
            for b in 0..=a {
                let cov = lanes::dot(
                    &self.measured_anomalies[a * n..(a + 1) * n],
                    &self.measured_anomalies[b * n..(b + 1) * n],
                ) * inv_dof
                    * self.taper.between_rows[a * m + b];
                let noise = if a == b { self.sigma_v * self.sigma_v } else { 0.0 };
                self.innovation_cov[a * m + b] = cov + noise;
                self.innovation_cov[b * m + a] = cov + noise;
            }
        }
        let stack = MemStack::new(&mut self.solve_memory);
        let factor = MatMut::from_row_major_slice_mut(&mut self.innovation_cov, m, m);
        if llt::factor::cholesky_in_place(factor, Default::default(), Par::Seq, stack, Default::default()).is_err() {
            return false;
        }
        let factor = faer::MatRef::from_row_major_slice(&self.innovation_cov, m, m);
        let gains = MatMut::from_row_major_slice_mut(&mut self.innovations, m, n);
        llt::solve::solve_in_place(factor, gains, Par::Seq, stack);

        let mut variance = 0.0;
        for v in 0..dim {
            let mean = self.mean[v];
            for (a, &x) in self.anomaly.iter_mut().zip(self.members.variable(v)) {
                *a = x.into() - mean;
            }
            let entries = self.taper.of_state(v);
            let dots = &mut self.gain_dots[..entries.len()];
            let measured = &self.measured_anomalies;
            dots::dot_each(&self.anomaly, |i| &measured[entries[i].0 * n..][..n], dots);
            let member = self.members.variable_mut(v);
            for (&(j, rho), &dot) in entries.iter().zip(&*dots) {
                let gain = dot * inv_dof * rho;
                for (x, &z) in member.iter_mut().zip(&self.innovations[j * n..(j + 1) * n]) {
                    *x = B::elem((*x).into() + gain * z);
                }
            }
            let analysis_mean = lanes::sum(member) * inv_n;
            self.estimate[v] = analysis_mean;
            for (a, &x) in self.anomaly.iter_mut().zip(member.iter()) {
                *a = x.into() - analysis_mean;
            }
            variance += lanes::dot(&self.anomaly, &self.anomaly) * inv_dof;
        }
        self.variance = variance;
        true
    }
}

/// The step compiled for AVX-512 and AVX2 + FMA beside the x86-64 baseline and
/// chosen at run time, as the particle filter's;
/// no float operation is contracted, so every level gives the same bits.
#[multiversion::multiversion(targets("x86_64+avx512f+avx512bw+avx512cd+avx512dq+avx512vl", "x86_64+avx2+fma",))]
fn ensemble_step_dispatch<F: VectorField, B: Batch, R: Rng>(
    filter: &mut EnsembleKalman<'_, F, B>,
    y: &[f64],
    rng: &mut R,
) -> bool {
    filter.step_body(y, rng)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The taper is continuous at z = 1 and z = 2 and equals the published values.
    #[test]
    fn gaspari_cohn_matches_its_definition() {
        assert_eq!(gaspari_cohn(0.0), 1.0);
        let left = gaspari_cohn(1.0);
        let right = gaspari_cohn(1.0 + 1e-12);
        assert!((left - 5.0 / 24.0).abs() < 1e-12, "{left}");
        assert!((left - right).abs() < 1e-9);
        assert!(gaspari_cohn(2.0 - 1e-9).abs() < 1e-9);
        assert_eq!(gaspari_cohn(2.0), 0.0);
        assert_eq!(gaspari_cohn(3.0), 0.0);
        // Decreasing on (0, 2).
        let values: Vec<f64> = (0..=200).map(|i| gaspari_cohn(f64::from(i) / 100.0)).collect();
        assert!(values.windows(2).all(|w| w[1] <= w[0]));
    }
}
