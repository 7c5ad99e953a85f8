//! Filter settings, validated into [`FilterConfig`] before any work starts.

use netobs_dynamics::MAX_VARIABLES;

use crate::{FilterError, Precision, Resampler};

/// σ_w: one standard deviation for every state variable, or one per node
/// variable (in layout order, the same at every node).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ProcessNoise {
    values: [f64; MAX_VARIABLES],
    len: usize,
}

impl From<f64> for ProcessNoise {
    fn from(sigma: f64) -> Self {
        let mut values = [0.0; MAX_VARIABLES];
        values[0] = sigma;
        ProcessNoise { values, len: 1 }
    }
}

impl ProcessNoise {
    /// One σ_w per node variable (1 to [`MAX_VARIABLES`] values).
    pub fn per_variable(sigmas: &[f64]) -> Result<Self, FilterError> {
        if sigmas.is_empty() || sigmas.len() > MAX_VARIABLES {
            return Err(FilterError::parameter(
                "sigma_w",
                format!("{} values", sigmas.len()),
                format!("give 1 to {MAX_VARIABLES}, one per node variable"),
            ));
        }
        let mut values = [0.0; MAX_VARIABLES];
        values[..sigmas.len()].copy_from_slice(sigmas);
        Ok(ProcessNoise {
            values,
            len: sigmas.len(),
        })
    }

    /// The values given: one, or one per node variable.
    pub fn values(&self) -> &[f64] {
        &self.values[..self.len]
    }

    /// The one value, if all variables share it.
    pub fn single(&self) -> Option<f64> {
        let v = self.values();
        v.iter().all(|&s| s == v[0]).then_some(v[0])
    }

    /// σ_w of state index `state` (node · vars + variable).
    pub fn of_state(&self, state: usize) -> f64 {
        self.values[state % self.len]
    }

    /// The smallest σ_w.
    pub fn smallest(&self) -> f64 {
        self.values().iter().copied().fold(f64::INFINITY, f64::min)
    }
}

/// Most particles a filter may have.
pub const MAX_PARTICLES: usize = 10_000_000;

/// Which estimator a run uses (METHOD.md §4, §12).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum FilterKind {
    /// The bootstrap particle filter ([`crate::ParticleFilter`]).
    #[default]
    Particle,
    /// The stochastic ensemble Kalman filter ([`crate::EnsembleKalman`]).
    EnsembleKalman {
        /// Gaspari–Cohn half-width c in hops (`None`: no localisation).
        localize: Option<f64>,
        /// Multiplicative inflation λ ≥ 1 of the forecast anomalies.
        inflation: f64,
    },
}

impl FilterKind {
    pub fn name(self) -> &'static str {
        match self {
            FilterKind::Particle => "pf",
            FilterKind::EnsembleKalman { .. } => "enkf",
        }
    }
}

/// Unchecked particle-filter settings (defaults: the study's Kuramoto settings).
#[derive(Debug, Clone, PartialEq)]
pub struct FilterParams {
    /// Number of particles N_p.
    pub particles: usize,
    /// Resample when N_eff < threshold · N_p (the study: 0.5).
    pub threshold: f64,
    pub resampler: Resampler,
    /// Process-noise standard deviation σ_w of the Euler model.
    pub sigma_w: ProcessNoise,
    /// Measurement-noise standard deviation σ_v.
    pub sigma_v: f64,
    /// Precision of the particle states.
    pub precision: Precision,
    /// The estimator; the EnKF calls its particles ensemble members.
    pub kind: FilterKind,
}

impl Default for FilterParams {
    fn default() -> Self {
        FilterParams {
            particles: 500,
            threshold: 0.5,
            resampler: Resampler::Systematic,
            sigma_w: ProcessNoise::from(0.1),
            sigma_v: 0.1,
            precision: Precision::F64,
            kind: FilterKind::Particle,
        }
    }
}

fn positive(field: &'static str, v: f64) -> Result<f64, FilterError> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(FilterError::parameter(field, v, "must be a positive finite number"))
    }
}

impl FilterParams {
    pub fn check(&self) -> Result<FilterConfig, FilterError> {
        if self.particles == 0 {
            return Err(FilterError::parameter("particles", 0, "need at least one particle"));
        }
        if self.particles > MAX_PARTICLES {
            return Err(FilterError::parameter(
                "particles",
                self.particles,
                format!("the limit is {MAX_PARTICLES}"),
            ));
        }
        if !(0.0..=1.0).contains(&self.threshold) {
            return Err(FilterError::parameter(
                "threshold",
                self.threshold,
                "is a fraction of the particle count and must lie in [0, 1]",
            ));
        }
        if let FilterKind::EnsembleKalman { localize, inflation } = self.kind {
            if self.particles < 2 {
                return Err(FilterError::parameter(
                    "particles",
                    self.particles,
                    "the ensemble Kalman filter needs at least 2 members for a covariance",
                ));
            }
            if let Some(c) = localize {
                positive("localize", c)?;
            }
            if !(inflation.is_finite() && inflation >= 1.0) {
                return Err(FilterError::parameter(
                    "inflation",
                    inflation,
                    "is a factor on the ensemble spread and must be a finite number ≥ 1",
                ));
            }
        }
        Ok(FilterConfig {
            kind: self.kind,
            particles: self.particles,
            threshold: self.threshold,
            resampler: self.resampler,
            sigma_w: {
                for &s in self.sigma_w.values() {
                    positive("sigma_w", s)?;
                }
                self.sigma_w
            },
            sigma_v: positive("sigma_v", self.sigma_v)?,
            precision: self.precision,
        })
    }
}

/// Checked particle-filter settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FilterConfig {
    kind: FilterKind,
    particles: usize,
    threshold: f64,
    resampler: Resampler,
    sigma_w: ProcessNoise,
    sigma_v: f64,
    precision: Precision,
}

impl FilterConfig {
    pub fn kind(&self) -> FilterKind {
        self.kind
    }
    pub fn particles(&self) -> usize {
        self.particles
    }
    pub fn threshold(&self) -> f64 {
        self.threshold
    }
    pub fn resampler(&self) -> Resampler {
        self.resampler
    }
    pub fn sigma_w(&self) -> ProcessNoise {
        self.sigma_w
    }
    pub fn sigma_v(&self) -> f64 {
        self.sigma_v
    }
    pub fn precision(&self) -> Precision {
        self.precision
    }
}
