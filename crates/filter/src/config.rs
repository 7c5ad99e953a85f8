//! Filter settings, validated into [`FilterConfig`] before any work starts.

use crate::{FilterError, Precision, Resampler};

/// Most particles a filter may have.
pub const MAX_PARTICLES: usize = 10_000_000;

/// Unchecked particle-filter settings (defaults: the study's Kuramoto settings).
#[derive(Debug, Clone, PartialEq)]
pub struct FilterParams {
    /// Number of particles N_p.
    pub particles: usize,
    /// Resample when N_eff < threshold · N_p (the study: 0.5).
    pub threshold: f64,
    pub resampler: Resampler,
    /// Process-noise standard deviation σ_w of the Euler model.
    pub sigma_w: f64,
    /// Measurement-noise standard deviation σ_v.
    pub sigma_v: f64,
    /// Precision of the particle states.
    pub precision: Precision,
}

impl Default for FilterParams {
    fn default() -> Self {
        FilterParams {
            particles: 500,
            threshold: 0.5,
            resampler: Resampler::Systematic,
            sigma_w: 0.1,
            sigma_v: 0.1,
            precision: Precision::F64,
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
        Ok(FilterConfig {
            particles: self.particles,
            threshold: self.threshold,
            resampler: self.resampler,
            sigma_w: positive("sigma_w", self.sigma_w)?,
            sigma_v: positive("sigma_v", self.sigma_v)?,
            precision: self.precision,
        })
    }
}

/// Checked particle-filter settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FilterConfig {
    particles: usize,
    threshold: f64,
    resampler: Resampler,
    sigma_w: f64,
    sigma_v: f64,
    precision: Precision,
}

impl FilterConfig {
    pub fn particles(&self) -> usize {
        self.particles
    }
    pub fn threshold(&self) -> f64 {
        self.threshold
    }
    pub fn resampler(&self) -> Resampler {
        self.resampler
    }
    pub fn sigma_w(&self) -> f64 {
        self.sigma_w
    }
    pub fn sigma_v(&self) -> f64 {
        self.sigma_v
    }
    pub fn precision(&self) -> Precision {
        self.precision
    }
}
