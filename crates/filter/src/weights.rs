//! The weight update of the bootstrap filter (METHOD.md §4): Gaussian log-likelihoods
//! added to the log-weights ℓ, then their log-sum-exp normalisation.

use crate::lanes::{self, exp_nonpositive};

/// ℓ_p −= (y − x_p)² / (2σ_v²) for one measured variable's particle values `x`
/// (`inv_two_var` = 1/(2σ_v²); f32 particles are widened).
#[inline(always)]
pub fn add_log_likelihood<E: Copy + Into<f64>>(log_weights: &mut [f64], x: &[E], y: f64, inv_two_var: f64) {
    for (lw, &x) in log_weights.iter_mut().zip(x) {
        let r = y - x.into();
        *lw -= inv_two_var * r * r;
    }
}

/// What [`normalise`] found.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Normalised {
    /// m = max_p ℓ_p.
    pub max: f64,
    /// T = Σ_p e^{ℓ_p − m}, so ln Σ_p e^{ℓ_p} = m + ln T.
    pub total: f64,
    /// N_eff = 1 / Σ_p W̄_p².
    pub ess: f64,
}

/// W̄_p = e^{ℓ_p − m} / T into `weights`; `None` when every ℓ_p is −∞ (no
/// particle has any weight left).
#[inline(always)]
pub fn normalise(log_weights: &[f64], weights: &mut [f64]) -> Option<Normalised> {
    let max = lanes::max(log_weights);
    if max == f64::NEG_INFINITY {
        return None;
    }
    for (w, &lw) in weights.iter_mut().zip(log_weights) {
        *w = exp_nonpositive(lw - max);
    }
    let total = lanes::sum(weights);
    let inv_total = 1.0 / total;
    for w in weights.iter_mut() {
        *w *= inv_total;
    }
    let ess = 1.0 / lanes::dot(weights, weights);
    Some(Normalised { max, total, ess })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Eleven log-weights (past one whole lane batch, so the lane-wise max, sum
    /// and dot and their remainders all run), the largest in the last slot.
    #[test]
    fn normalise_is_log_sum_exp() {
        let mut log_weights = [f64::NEG_INFINITY; 11];
        for (slot, &lw) in [3, 0, 6, 10]
            .iter()
            .zip(&[-1001.0, -1000.0 - 2f64.ln(), -1003.0, -1000.0])
        {
            log_weights[*slot] = lw;
        }
        let mut weights = [1.0; 11];
        let n = normalise(&log_weights, &mut weights).unwrap();
        // e^-1 + 1/2 + e^-3 + e^0 (ℓ near −1000 carries 1e-13 of rounding)
        let total = 1.5 + (-1.0f64).exp() + (-3.0f64).exp();
        assert_eq!(n.max, -1000.0);
        approx::assert_relative_eq!(n.total, total, max_relative = 1e-12);
        let mut want = [0.0; 11];
        for (slot, w) in [(3, (-1.0f64).exp()), (0, 0.5), (6, (-3.0f64).exp()), (10, 1.0)] {
            want[slot] = w / total;
        }
        for (w, want) in weights.iter().zip(want) {
            approx::assert_relative_eq!(*w, want, max_relative = 1e-12);
        }
        let sum_sq: f64 = want.iter().map(|w| w * w).sum();
        approx::assert_relative_eq!(n.ess, 1.0 / sum_sq, max_relative = 1e-12);
        assert_eq!(normalise(&[f64::NEG_INFINITY; 11], &mut [0.0; 11]), None);
    }

    #[test]
    fn log_likelihood_is_gaussian() {
        let mut log_weights = [0.5, 0.0, -1.0];
        // σ_v² = 0.04: 1/(2σ_v²) = 12.5.
        add_log_likelihood(&mut log_weights, &[1.0f32, 3.0, -1.0], 1.0, 12.5);
        assert_eq!(log_weights, [0.5, -50.0, -51.0]);
    }
}
