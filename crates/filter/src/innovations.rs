//! Model validation on a filter's innovations (the noise-tuning tests of
//! Bar-Shalom, Li and Kirubarajan, *Estimation with Applications to Tracking
//! and Navigation*, §5.4).
//!
//! For a filter whose noise levels fit the data, the normalised innovations
//! ε_k = (y_k − ŷ_{k|k−1}) / √S_k of one measured output over k = 1..K are
//! zero-mean, unit-variance and white. Three tests, each with a statistic that is
//! χ² under that hypothesis:
//! - zero mean: z_m = √K · ε̄, z_m² ~ χ²₁;
//! - unit variance (the weighted sum-squared residuals WSSR = Σ_k ε_k², the
//!   normalised innovation squared summed): NIS = WSSR / K, z_v = (NIS − 1) / √(2/K),
//!   z_v² ~ χ²₁ for large K;
//! - whiteness (Ljung–Box over lags 1..L): Q = K(K + 2) Σ_ℓ ρ_ℓ² / (K − ℓ) ~ χ²_L,
//!   ρ_ℓ the sample autocorrelation at lag ℓ.
//!
//! Their sum J = z_m² + z_v² + Q is the run's overall misfit, ≈ χ²_{L+2}. WSSR is
//! also taken over consecutive windows of W steps, each χ²_W, and the fraction
//! above its 95 % quantile reported (5 % when consistent; far more where the
//! filter loses track for a while).

use statrs::distribution::{ChiSquared, ContinuousCDF};

/// The tests on one run's normalised innovations.
#[derive(Debug, Clone, PartialEq)]
pub struct InnovationTests {
    /// K, the innovations tested.
    pub steps: usize,
    /// ε̄.
    pub mean: f64,
    /// NIS = Σ_k ε_k² / K.
    pub nis: f64,
    /// ρ_1..ρ_L.
    pub autocorrelation: Vec<f64>,
    /// The Ljung–Box Q over those lags.
    pub ljung_box: f64,
    /// Fraction of the windows of `window` steps whose WSSR exceeds χ²_W's 95 % quantile.
    pub wssr_exceeded: f64,
    pub window: usize,
}

impl InnovationTests {
    /// The tests on `innovations` over lags 1..=`lags`, WSSR in windows of `window`
    /// steps; `None` unless there are more innovations than lags and at least one
    /// whole window, all finite.
    pub fn of(innovations: &[f64], lags: usize, window: usize) -> Option<Self> {
        let k = innovations.len();
        if k <= lags || lags == 0 || window == 0 || k < window || innovations.iter().any(|e| !e.is_finite()) {
            return None;
        }
        let kf = k as f64;
        let mean = innovations.iter().sum::<f64>() / kf;
        let nis = innovations.iter().map(|e| e * e).sum::<f64>() / kf;
        let centred_power: f64 = innovations.iter().map(|e| (e - mean) * (e - mean)).sum();
        let autocorrelation: Vec<f64> = (1..=lags)
            .map(|lag| {
                let lagged: f64 = innovations
                    .iter()
                    .zip(&innovations[lag..])
                    .map(|(a, b)| (a - mean) * (b - mean))
                    .sum();
                lagged / centred_power
            })
            .collect();
        let ljung_box = kf
            * (kf + 2.0)
            * autocorrelation
                .iter()
                .enumerate()
                .map(|(i, r)| r * r / (kf - (i + 1) as f64))
                .sum::<f64>();
        let limit = ChiSquared::new(window as f64)
            .expect("a window has at least one step")
            .inverse_cdf(0.95);
        let windows: Vec<f64> = innovations
            .chunks_exact(window)
            .map(|w| w.iter().map(|e| e * e).sum())
            .collect();
        let exceeded = windows.iter().filter(|&&wssr| wssr > limit).count();
        Some(InnovationTests {
            steps: k,
            mean,
            nis,
            ljung_box,
            wssr_exceeded: exceeded as f64 / windows.len() as f64,
            window,
            autocorrelation,
        })
    }

    /// z_m = √K · ε̄.
    pub fn mean_z(&self) -> f64 {
        (self.steps as f64).sqrt() * self.mean
    }

    /// z_v = (NIS − 1) / √(2/K).
    pub fn variance_z(&self) -> f64 {
        (self.nis - 1.0) / (2.0 / self.steps as f64).sqrt()
    }

    /// J = z_m² + z_v² + Q, ≈ χ²_{L+2} when the noise levels fit.
    pub fn misfit(&self) -> f64 {
        self.mean_z().powi(2) + self.variance_z().powi(2) + self.ljung_box
    }

    /// The degrees of freedom of [`Self::misfit`]'s χ², L + 2.
    pub fn degrees_of_freedom(&self) -> usize {
        self.autocorrelation.len() + 2
    }
}

/// P(χ²_ν ≥ `statistic`): the p-value of a summed misfit with ν degrees of freedom.
pub fn chi_squared_p_value(statistic: f64, degrees_of_freedom: usize) -> f64 {
    ChiSquared::new(degrees_of_freedom as f64)
        .expect("positive degrees of freedom")
        .sf(statistic)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_distr::{Distribution, StandardNormal};

    fn white(k: usize, seed: u64) -> Vec<f64> {
        let mut rng = rand_pcg::Pcg64::seed_from_u64(seed);
        (0..k).map(|_| StandardNormal.sample(&mut rng)).collect()
    }

    /// White N(0, 1) innovations pass at the 5 % level; scaled, shifted or
    /// smoothed copies of them fail the test each breaks.
    #[test]
    fn white_unit_innovations_pass_and_each_defect_is_caught() {
        let eps = white(20_000, 7);
        let t = InnovationTests::of(&eps, 20, 100).unwrap();
        assert!(t.mean_z().abs() < 3.0 && t.variance_z().abs() < 3.0, "{t:?}");
        assert!(chi_squared_p_value(t.misfit(), t.degrees_of_freedom()) > 0.01, "{t:?}");
        assert!(t.wssr_exceeded < 0.1, "{t:?}");

        let too_wide: Vec<f64> = eps.iter().map(|e| 1.2 * e).collect();
        let t = InnovationTests::of(&too_wide, 20, 100).unwrap();
        assert!(t.variance_z() > 10.0 && t.wssr_exceeded > 0.3, "{t:?}");

        let biased: Vec<f64> = eps.iter().map(|e| e + 0.1).collect();
        assert!(InnovationTests::of(&biased, 20, 100).unwrap().mean_z() > 10.0);

        // An AR(1) with unit variance: ρ_1 = 0.5, so Q ≈ K · Σ 0.25^ℓ ≈ 6700.
        let mut correlated = eps.clone();
        for k in 1..correlated.len() {
            correlated[k] = 0.5 * correlated[k - 1] + 0.75f64.sqrt() * eps[k];
        }
        let t = InnovationTests::of(&correlated, 20, 100).unwrap();
        approx::assert_abs_diff_eq!(t.autocorrelation[0], 0.5, epsilon = 0.03);
        assert!(t.ljung_box > 5000.0 && t.variance_z().abs() < 5.0, "{t:?}");
        assert!(chi_squared_p_value(t.misfit(), t.degrees_of_freedom()) < 1e-12);
    }

    #[test]
    fn too_few_or_non_finite_innovations_give_none() {
        assert_eq!(InnovationTests::of(&[0.1; 5], 5, 2), None);
        assert_eq!(InnovationTests::of(&[0.1; 50], 5, 100), None);
        assert_eq!(InnovationTests::of(&[0.1, f64::NAN, 0.2, 0.3], 1, 2), None);
    }
}
