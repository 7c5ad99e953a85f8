//! The bootstrap (SIR) particle filter, one measurement at a time (METHOD.md §4).

use netobs_dynamics::VectorField;
use rand::Rng;

use crate::aligned::{Aligned, aligned};
use crate::lanes::{self, Lanes};
use crate::precision::{Batch, NormalPairs};
use crate::weights::{self, Normalised};
use crate::{FilterConfig, Particles};

/// What one filter step did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum StepOutcome {
    /// Weights were updated; `ess` is N_eff before any resampling.
    Updated { ess: f64, resampled: bool },
    /// Every particle lost its weight (non-finite state or zero likelihood).
    Diverged,
}

/// The one-step predictive distribution of one measured output, p(y_k | y_1..k−1),
/// as its first two moments: ŷ = Σ_p w⁻_p x_p and S = Σ_p w⁻_p (x_p − ŷ)² + σ_v²,
/// with w⁻ the weights the propagated particles carry before y_k is used.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Prediction {
    pub mean: f64,
    pub variance: f64,
}

impl Prediction {
    /// The normalised innovation ε = (y − ŷ)/√S, N(0, 1) for a consistent filter.
    pub fn normalised_innovation(&self, y: f64) -> f64 {
        (y - self.mean) / self.variance.sqrt()
    }
}

/// A bootstrap filter with its buffers; nothing is allocated per step.
///
/// Per step k: propagate through the Euler model with process noise, add the
/// Gaussian log-likelihood −|y − C x|²/(2σ_v²), normalise with log-sum-exp,
/// N_eff = 1/Σ W̄², estimate x̂ = Σ W̄_p x_p (before resampling), and resample
/// when N_eff < threshold · N_p (the ancestors drawn now are copied by step k + 1's
/// propagation, in the same pass). Particles whose state turns non-finite get zero
/// weight (their state is reset to 0 so it cannot poison the weighted sums).
/// The particles are stored in the precision of `B` (what [`crate::Experiment`]
/// runs with, see [`crate::Experiment::precision`]); everything else is f64.
#[derive(Debug)]
pub struct ParticleFilter<'m, F, B: Batch = Lanes> {
    model: &'m F,
    config: FilterConfig,
    dt: f64,
    rows: Vec<usize>,
    particles: Particles<B>,
    normals: B::Normals,
    log_weights: Aligned<f64>,
    weights: Aligned<f64>,
    ancestors: Vec<usize>,
    /// The last step resampled and `ancestors` is not applied yet: the next
    /// propagation copies them.
    selection_pending: bool,
    scratch: Aligned<f64>,
    estimate: Vec<f64>,
    /// σ_w of every state variable.
    sigma_w: Vec<f64>,
    /// Each measured output's [`Prediction`] of the last step, when recorded.
    predictions: Option<Vec<Prediction>>,
}

impl<'m, F: VectorField, B: Batch> ParticleFilter<'m, F, B> {
    /// All particles start at `x0`; `rows` are the measured state indices (C).
    /// The process-noise generators are seeded from `rng`, which [`Self::step`]
    /// then uses for resampling.
    pub fn new<R: Rng>(model: &'m F, config: FilterConfig, dt: f64, x0: &[f64], rows: &[usize], rng: &mut R) -> Self {
        let n = config.particles();
        ParticleFilter {
            model,
            config,
            dt,
            rows: rows.to_vec(),
            particles: Particles::new(n, x0),
            normals: B::Normals::from_rng(rng),
            log_weights: aligned(n, 0.0),
            weights: aligned(n, 1.0 / n as f64),
            ancestors: vec![0; n],
            selection_pending: false,
            scratch: aligned(2 * n, 0.0),
            estimate: x0.to_vec(),
            sigma_w: (0..x0.len()).map(|v| config.sigma_w().of_state(v)).collect(),
            predictions: None,
        }
    }

    /// From the next step on, also computes each step's [`Prediction`]s (the
    /// innovations' distribution, for consistency tests); the estimates are
    /// unchanged.
    pub fn record_predictions(&mut self) {
        let unknown = Prediction {
            mean: f64::NAN,
            variance: f64::NAN,
        };
        self.predictions = Some(vec![unknown; self.rows.len()]);
    }

    /// The last step's predictions, one per measured row, if recorded.
    pub fn predictions(&self) -> Option<&[Prediction]> {
        self.predictions.as_deref()
    }

    /// x̂ of the last step (x0 before the first).
    pub fn estimate(&self) -> &[f64] {
        &self.estimate
    }

    /// The particles of the last step, the cloud [`Self::weights`] weights (a
    /// resampling that ended the step is applied by the next propagation; after
    /// [`StepOutcome::Diverged`] the weights are still the step before's).
    pub fn particles(&self) -> &Particles<B> {
        &self.particles
    }

    /// Normalised weights W̄ after the last step's update (before resampling).
    pub fn weights(&self) -> &[f64] {
        &self.weights
    }

    /// Processes measurement `y` (one value per measured row).
    pub fn step<R: Rng>(&mut self, y: &[f64], rng: &mut R) -> StepOutcome {
        step_dispatch(self, y, rng)
    }

    #[inline(always)]
    fn step_body<R: Rng>(&mut self, y: &[f64], rng: &mut R) -> StepOutcome {
        let cfg = self.config;
        let n = cfg.particles();
        let selection = std::mem::take(&mut self.selection_pending).then_some(&self.ancestors[..]);
        let uniform_prior = selection.is_some();
        self.particles
            .propagate(selection, self.model, self.dt, &self.sigma_w, &mut self.normals);
        if let Some(predictions) = &mut self.predictions {
            let prior = (!uniform_prior).then_some(&self.weights[..]);
            for (prediction, &row) in predictions.iter_mut().zip(&self.rows) {
                *prediction = predict(
                    self.particles.variable(row),
                    prior,
                    self.particles.finiteness(),
                    cfg.sigma_v(),
                );
            }
        }

        let inv_two_var = 0.5 / (cfg.sigma_v() * cfg.sigma_v());
        for (&row, &yj) in self.rows.iter().zip(y) {
            weights::add_log_likelihood(&mut self.log_weights, self.particles.variable(row), yj, inv_two_var);
        }
        if !lanes::all_finite(self.particles.finiteness()) {
            for p in 0..n {
                if !self.particles.finiteness()[p].is_finite() {
                    self.log_weights[p] = f64::NEG_INFINITY;
                    self.particles.reset_particle(p, 0.0);
                }
            }
        }

        let Some(Normalised { max, total, ess }) = weights::normalise(&self.log_weights, &mut self.weights) else {
            return StepOutcome::Diverged;
        };

        for (v, est) in self.estimate.iter_mut().enumerate() {
            *est = lanes::dot(&self.weights, self.particles.variable(v));
        }

        let resampled = ess < cfg.threshold() * n as f64;
        if resampled {
            cfg.resampler()
                .resample(&self.weights, &mut self.ancestors, &mut self.scratch, rng);
            self.selection_pending = true;
            self.log_weights.fill(0.0);
        } else {
            let shift = max + total.ln();
            for lw in self.log_weights.iter_mut() {
                *lw -= shift;
            }
        }
        StepOutcome::Updated { ess, resampled }
    }
}

/// The [`Prediction`] of one output from its particle values `x`, weighted by
/// `prior` (uniform for `None`: the last step resampled); particles whose state
/// turned non-finite are left out and the rest renormalised.
fn predict<E: Copy + Into<f64>>(x: &[E], prior: Option<&[f64]>, finiteness: &[f64], sigma_v: f64) -> Prediction {
    let weight = |p: usize| {
        if finiteness[p].is_finite() {
            prior.map_or(1.0, |w| w[p])
        } else {
            0.0
        }
    };
    let (mut total, mut sum) = (0.0, 0.0);
    for (p, &xp) in x.iter().enumerate() {
        let w = weight(p);
        total += w;
        sum += w * xp.into();
    }
    let mean = sum / total;
    let mut spread = 0.0;
    for (p, &xp) in x.iter().enumerate() {
        let w = weight(p);
        if w > 0.0 {
            let d = xp.into() - mean;
            spread += w * d * d;
        }
    }
    Prediction {
        mean,
        variance: spread / total + sigma_v * sigma_v,
    }
}

/// The step compiled for AVX-512 and AVX2 + FMA beside the x86-64 baseline and
/// chosen at run time (one binary, every machine; a level is one more copy of
/// the whole step for every model and precision, which the build pays). Rust never contracts a·b + c, and the f32
/// lanes' `mul_add` is fused on every level (the FMA instruction, or libm's
/// correctly rounded `fmaf` where there is none), so every level computes
/// bit-identical results.
#[multiversion::multiversion(targets("x86_64+avx512f+avx512bw+avx512cd+avx512dq+avx512vl", "x86_64+avx2+fma",))]
fn step_dispatch<F: VectorField, B: Batch, R: Rng>(
    filter: &mut ParticleFilter<'_, F, B>,
    y: &[f64],
    rng: &mut R,
) -> StepOutcome {
    filter.step_body(y, rng)
}
