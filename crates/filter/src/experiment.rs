//! One experiment: a model, its truth trajectory, and filter runs on sensor sets
//! with common random numbers (METHOD.md §4, §9).

use netobs_dynamics::stream::{Purpose, stream};
use netobs_dynamics::{Measurement, SensorSet, StateLayout, TimeGrid, Trajectory, VectorField, simulate};
use rand_distr::{Distribution, StandardNormal};

use std::sync::Arc;

use crate::{
    Batch, EnsembleKalman, FilterConfig, FilterError, FilterKind, HopDistances, Lanes, Lanes32, ParticleFilter,
    Precision, StepOutcome,
};

/// How well a run's sample represented the posterior, summed over its steps.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Degeneracy {
    /// Particle filter: Σ_k N_eff,k / N_p, N_eff taken before any resampling.
    Weights { ess_fraction_sum: f64 },
    /// EnKF: Σ_k Σ_v the analysis ensemble's variance of state v.
    Spread { variance_sum: f64 },
}

/// The squared estimation errors of one filter run, summed over k = 1..K.
#[derive(Debug, Clone, PartialEq)]
pub struct RunOutcome {
    /// Σ_k (x_{v,k} − x̂_{v,k})² per state variable.
    pub squared_error: Vec<f64>,
    /// Steps completed (K unless diverged).
    pub steps: usize,
    /// Every particle lost its weight (or an ensemble member turned non-finite) at some step.
    pub diverged: bool,
    /// Number of resampling steps.
    pub resamples: usize,
    pub degeneracy: Degeneracy,
}

impl RunOutcome {
    /// Particle filter: the mean over the steps run of N_eff / N_p (`None` when
    /// unknown: no step, or a journal record without it).
    pub fn ess_fraction(&self) -> Option<f64> {
        match self.degeneracy {
            Degeneracy::Weights { ess_fraction_sum } if self.steps > 0 => {
                Some(ess_fraction_sum / self.steps as f64).filter(|f| f.is_finite())
            }
            _ => None,
        }
    }

    /// EnKF: √(Σ_k Σ_v var_{k,v} / Σ_k Σ_v (x_{v,k} − x̂_{v,k})²), the ensemble's
    /// spread against the error of its mean (1 when it is calibrated, ≪ 1 when it
    /// is overconfident and weighs the measurements too little).
    pub fn spread_ratio(&self) -> Option<f64> {
        match self.degeneracy {
            Degeneracy::Spread { variance_sum } => {
                let error: f64 = self.squared_error.iter().sum();
                (error > 0.0 && !self.diverged)
                    .then(|| (variance_sum / error).sqrt())
                    .filter(|r| r.is_finite())
            }
            Degeneracy::Weights { .. } => None,
        }
    }
}

/// A model with its truth and filter settings; every run's noise is keyed by the
/// seed so any run of any set can be recomputed alone.
///
/// Streams: the truth's initial state from (seed, Truth); the measurement noise of
/// run r from (seed, Measurement, r), drawn for *every* state variable at every
/// step so all sensor sets see the same noise on a shared variable; process noise
/// and resampling of run r on set S from (seed, Filter, key(S), r).
#[derive(Debug, Clone)]
pub struct Experiment<F> {
    model: F,
    layout: StateLayout,
    truth: Trajectory,
    filter: FilterConfig,
    /// The precision the runs use: F64 or F32, never Auto.
    precision: Precision,
    seed: u64,
    /// What a localised EnKF measures distance in.
    hops: Option<Arc<HopDistances>>,
    /// σ_v of the simulated sensors (the filter's own σ_v unless set apart).
    sensor_sigma_v: f64,
}

/// f32 particles are refused (and `Auto` picks f64) when the truth reaches values
/// where neighbouring f32 numbers lie more than 1 % of σ_w apart: rounding each
/// Euler step would then be a visible part of the process noise it is meant to
/// be negligible beside (Kuramoto phases grow with time, so very long horizons
/// hit this).
fn check_f32_resolution(truth: &Trajectory, sigma_w: f64) -> Result<(), FilterError> {
    let largest = truth.states().flatten().fold(0.0f64, |m, x| m.max(x.abs()));
    let near = largest as f32;
    let spacing = if near.is_finite() {
        f64::from(near.next_up()) - f64::from(near)
    } else {
        f64::INFINITY
    };
    if spacing > 0.01 * sigma_w {
        return Err(FilterError::parameter(
            "precision",
            "f32",
            format!(
                "the truth reaches |x| = {largest:.3e}, where f32 values are {spacing:.1e} apart, more than 1% of sigma_w = {sigma_w}; use f64"
            ),
        ));
    }
    Ok(())
}

impl<F: VectorField> Experiment<F> {
    /// Simulates the truth from `x0` over `grid`.
    pub fn new(
        model: F,
        layout: StateLayout,
        x0: &[f64],
        grid: TimeGrid,
        filter: FilterConfig,
        seed: u64,
    ) -> Result<Self, FilterError> {
        if layout.dim() != model.dim() || x0.len() != model.dim() {
            return Err(FilterError::parameter(
                "initial state",
                format!("{} values", x0.len()),
                format!("the model has {} states", model.dim()),
            ));
        }
        let truth = simulate(&model, x0, grid);
        if let Some(bad) = truth.states().position(|s| s.iter().any(|v| !v.is_finite())) {
            return Err(FilterError::parameter(
                "truth",
                format!("step {bad}"),
                "the simulated truth is not finite; reduce dt or the horizon",
            ));
        }
        let sigma_w = filter.sigma_w();
        if sigma_w.values().len() != 1 && sigma_w.values().len() != layout.vars_per_node() {
            return Err(FilterError::parameter(
                "sigma_w",
                format!("{} values", sigma_w.values().len()),
                format!(
                    "the model has {} variables per node; give one value or one per variable",
                    layout.vars_per_node()
                ),
            ));
        }
        let f32_fits = || check_f32_resolution(&truth, sigma_w.smallest());
        let precision = match filter.precision() {
            Precision::F64 => Precision::F64,
            Precision::F32 => {
                f32_fits()?;
                Precision::F32
            }
            Precision::Auto if f32_fits().is_ok() => Precision::F32,
            Precision::Auto => Precision::F64,
        };
        Ok(Experiment {
            model,
            layout,
            truth,
            filter,
            precision,
            seed,
            hops: None,
            sensor_sigma_v: filter.sigma_v(),
        })
    }

    /// Simulates the measurements with noise σ_v = `sigma_v` while the filter
    /// keeps its own σ_v (a filter tuned to noise levels other than the data's).
    pub fn with_sensor_noise(mut self, sigma_v: f64) -> Result<Self, FilterError> {
        if !(sigma_v.is_finite() && sigma_v > 0.0) {
            return Err(FilterError::parameter(
                "sensor sigma_v",
                sigma_v,
                "must be a positive finite number",
            ));
        }
        self.sensor_sigma_v = sigma_v;
        Ok(self)
    }

    /// The graph's hop distances, which a localised EnKF needs (one row per node
    /// of the layout).
    pub fn with_hop_distances(mut self, hops: HopDistances) -> Result<Self, FilterError> {
        if hops.nodes() != self.layout.nodes() {
            return Err(FilterError::parameter(
                "hop distances",
                format!("{} nodes", hops.nodes()),
                format!("the model has {} nodes", self.layout.nodes()),
            ));
        }
        self.hops = Some(Arc::new(hops));
        Ok(self)
    }

    pub fn model(&self) -> &F {
        &self.model
    }
    pub fn layout(&self) -> &StateLayout {
        &self.layout
    }
    pub fn truth(&self) -> &Trajectory {
        &self.truth
    }
    pub fn filter(&self) -> &FilterConfig {
        &self.filter
    }
    pub fn seed(&self) -> u64 {
        self.seed
    }
    /// The precision the runs use (what `Auto` resolved to).
    pub fn precision(&self) -> Precision {
        self.precision
    }

    /// Filter run `run` on `set`, against the truth.
    pub fn run(&self, set: &SensorSet, run: u64) -> RunOutcome {
        self.run_recording(set, run, None)
    }

    /// Particle filter run `run` on `set` (the same run as [`Self::run`]), also
    /// returning its normalised innovations ε_k = (y_k − ŷ_{k|k−1})/√S_k, step by
    /// step and, within a step, one per measured output (see
    /// [`crate::Prediction`]).
    pub fn run_with_innovations(&self, set: &SensorSet, run: u64) -> Result<(RunOutcome, Vec<f64>), FilterError> {
        if let FilterKind::EnsembleKalman { .. } = self.filter.kind() {
            return Err(FilterError::parameter(
                "filter",
                "enkf",
                "innovations are taken from the particle filter's predictive distribution; use the particle filter",
            ));
        }
        let mut innovations = Vec::with_capacity((self.truth.len() - 1) * set.measured_states(&self.layout).len());
        let outcome = self.run_recording(set, run, Some(&mut innovations));
        Ok((outcome, innovations))
    }

    /// One run in the precision the runs use; `innovations` is for the particle
    /// filter only.
    fn run_recording(&self, set: &SensorSet, run: u64, innovations: Option<&mut Vec<f64>>) -> RunOutcome {
        match self.precision {
            Precision::F32 => self.run_in::<Lanes32>(set, run, innovations),
            Precision::F64 | Precision::Auto => self.run_in::<Lanes>(set, run, innovations),
        }
    }

    /// One run of the configured filter with `B`'s particles or members.
    fn run_in<B: Batch>(&self, set: &SensorSet, run: u64, innovations: Option<&mut Vec<f64>>) -> RunOutcome {
        match self.filter.kind() {
            FilterKind::EnsembleKalman { .. } => self.run_members::<B>(set, run),
            FilterKind::Particle => self.run_particles::<B>(set, run, innovations),
        }
    }

    /// The sensors' measurement of `set` (σ_v of the data, not the filter's).
    fn measurement(&self, set: &SensorSet) -> Measurement {
        Measurement::new(set, &self.layout, self.sensor_sigma_v).expect("the sensors' sigma_v is checked")
    }

    /// One particle filter run; with `innovations`, each step's normalised
    /// innovations are appended to it.
    fn run_particles<B: Batch>(&self, set: &SensorSet, run: u64, mut innovations: Option<&mut Vec<f64>>) -> RunOutcome {
        let measurement = self.measurement(set);
        let mut filter_rng = stream(self.seed, Purpose::Filter, &[set.key(), run]);
        let mut filter = ParticleFilter::<F, B>::new(
            &self.model,
            self.filter,
            self.truth.grid().dt(),
            self.truth.state(0),
            measurement.rows(),
            &mut filter_rng,
        );
        if innovations.is_some() {
            filter.record_predictions();
        }
        let n = self.filter.particles() as f64;
        let mut resamples = 0;
        let mut ess_fraction_sum = 0.0;
        let (squared_error, steps) =
            self.track(&measurement, run, |y, estimate| match filter.step(y, &mut filter_rng) {
                StepOutcome::Diverged => false,
                StepOutcome::Updated { ess, resampled } => {
                    resamples += usize::from(resampled);
                    ess_fraction_sum += ess / n;
                    estimate.copy_from_slice(filter.estimate());
                    if let (Some(out), Some(predictions)) = (innovations.as_deref_mut(), filter.predictions()) {
                        out.extend(predictions.iter().zip(y).map(|(p, &yj)| p.normalised_innovation(yj)));
                    }
                    true
                }
            });
        RunOutcome {
            squared_error,
            diverged: steps < self.truth.len() - 1,
            steps,
            resamples,
            degeneracy: Degeneracy::Weights { ess_fraction_sum },
        }
    }

    fn run_members<B: Batch>(&self, set: &SensorSet, run: u64) -> RunOutcome {
        let measurement = self.measurement(set);
        let mut filter_rng = stream(self.seed, Purpose::Filter, &[set.key(), run]);
        let mut filter = EnsembleKalman::<F, B>::new(
            &self.model,
            self.filter,
            self.truth.grid().dt(),
            self.truth.state(0),
            measurement.rows(),
            self.layout.vars_per_node(),
            self.hops.as_deref(),
            &mut filter_rng,
        );
        let mut variance_sum = 0.0;
        let (squared_error, steps) = self.track(&measurement, run, |y, estimate| {
            let updated = filter.step(y, &mut filter_rng);
            if updated {
                variance_sum += filter.variance();
                estimate.copy_from_slice(filter.estimate());
            }
            updated
        });
        RunOutcome {
            squared_error,
            diverged: steps < self.truth.len() - 1,
            steps,
            resamples: 0,
            degeneracy: Degeneracy::Spread { variance_sum },
        }
    }

    /// Feeds the measurements of run `run` to a filter step by step: `step` takes
    /// y_k, writes x̂_k into its second argument and returns false when the filter
    /// diverged (which ends the run). Returns Σ_k (x_k − x̂_k)² per state and the
    /// steps completed.
    fn track(
        &self,
        measurement: &Measurement,
        run: u64,
        mut step: impl FnMut(&[f64], &mut [f64]) -> bool,
    ) -> (Vec<f64>, usize) {
        let dim = self.model.dim();
        let mut noise_rng = stream(self.seed, Purpose::Measurement, &[run]);
        let mut all_noise = vec![0.0; dim];
        let mut noise = vec![0.0; measurement.outputs()];
        let mut y = vec![0.0; measurement.outputs()];
        let mut squared_error = vec![0.0; dim];
        let mut estimate = vec![0.0; dim];
        let steps = self.truth.len() - 1;
        for k in 1..=steps {
            let x = self.truth.state(k);
            for slot in &mut all_noise {
                *slot = StandardNormal.sample(&mut noise_rng);
            }
            for (n, &row) in noise.iter_mut().zip(measurement.rows()) {
                *n = all_noise[row];
            }
            measurement.observe(x, &noise, &mut y);
            if !step(&y, &mut estimate) {
                return (squared_error, k - 1);
            }
            for ((se, &xv), &ev) in squared_error.iter_mut().zip(x).zip(&estimate) {
                *se += (xv - ev) * (xv - ev);
            }
        }
        (squared_error, steps)
    }
}
