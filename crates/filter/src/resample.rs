//! Resampling schemes: each draws N ancestor indices with P(ancestor = p) = W̄_p.

use rand::{Rng, RngExt};

/// The resampling scheme (SPEC §4; systematic is the default).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Resampler {
    /// One uniform u ~ U[0, 1/N); positions u + i/N.
    #[default]
    Systematic,
    /// N independent draws (ordered uniforms from exponential spacings, O(N)).
    Multinomial,
    /// One uniform per stratum: positions (i + u_i)/N.
    Stratified,
    /// ⌊N W̄_p⌋ copies, then the remainder multinomially on the residual weights.
    Residual,
}

impl Resampler {
    pub const NAMES: [&'static str; 4] = ["systematic", "multinomial", "stratified", "residual"];

    pub fn name(self) -> &'static str {
        match self {
            Resampler::Systematic => "systematic",
            Resampler::Multinomial => "multinomial",
            Resampler::Stratified => "stratified",
            Resampler::Residual => "residual",
        }
    }

    pub fn by_name(name: &str) -> Option<Self> {
        match name {
            "systematic" => Some(Resampler::Systematic),
            "multinomial" => Some(Resampler::Multinomial),
            "stratified" => Some(Resampler::Stratified),
            "residual" => Some(Resampler::Residual),
            _ => None,
        }
    }

    /// Writes `ancestors.len()` indices drawn from the normalised `weights`
    /// (Σ = 1) in ascending order. `scratch` must hold `weights.len() +
    /// ancestors.len()` values; nothing is allocated.
    pub fn resample<R: Rng>(self, weights: &[f64], ancestors: &mut [usize], scratch: &mut [f64], rng: &mut R) {
        let n = ancestors.len();
        match self {
            Resampler::Systematic => {
                let u: f64 = rng.random::<f64>();
                walk(weights, ancestors, |i| (i as f64 + u) / n as f64);
            }
            Resampler::Stratified => {
                let us = &mut scratch[..n];
                for (i, slot) in us.iter_mut().enumerate() {
                    *slot = (i as f64 + rng.random::<f64>()) / n as f64;
                }
                walk(weights, ancestors, |i| us[i]);
            }
            Resampler::Multinomial => {
                let us = &mut scratch[..n];
                ordered_uniforms(us, rng);
                walk(weights, ancestors, |i| us[i]);
            }
            Resampler::Residual => residual(weights, ancestors, scratch, rng),
        }
    }
}

/// Inverse-CDF walk: ancestor i is the first p with Σ_{q≤p} W̄_q > position(i);
/// positions must be non-decreasing.
fn walk(weights: &[f64], ancestors: &mut [usize], position: impl Fn(usize) -> f64) {
    let last = weights.len() - 1;
    let mut p = 0;
    let mut cumulative = weights[0];
    for (i, a) in ancestors.iter_mut().enumerate() {
        let u = position(i);
        while cumulative <= u && p < last {
            p += 1;
            cumulative += weights[p];
        }
        *a = p;
    }
}

/// n sorted U(0,1) draws via normalised cumulative Exp(1) spacings.
fn ordered_uniforms<R: Rng>(out: &mut [f64], rng: &mut R) {
    let mut total = 0.0;
    for slot in out.iter_mut() {
        total += -(1.0 - rng.random::<f64>()).ln();
        *slot = total;
    }
    total += -(1.0 - rng.random::<f64>()).ln();
    for slot in out.iter_mut() {
        *slot /= total;
    }
}

fn residual<R: Rng>(weights: &[f64], ancestors: &mut [usize], scratch: &mut [f64], rng: &mut R) {
    let n = ancestors.len();
    let mut filled = 0;
    for (p, &w) in weights.iter().enumerate() {
        let copies = ((n as f64 * w).floor() as usize).min(n - filled);
        ancestors[filled..filled + copies].fill(p);
        filled += copies;
    }
    let rest = n - filled;
    if rest == 0 {
        return;
    }
    // Renormalised residual weights, then ordered positions for the remaining draws.
    let (residual_weights, positions) = scratch.split_at_mut(weights.len());
    let mut total = 0.0;
    for (r, &w) in residual_weights.iter_mut().zip(weights) {
        *r = (n as f64 * w - (n as f64 * w).floor()).max(0.0);
        total += *r;
    }
    for r in residual_weights.iter_mut() {
        *r /= total;
    }
    let positions = &mut positions[..rest];
    ordered_uniforms(positions, rng);
    walk(residual_weights, &mut ancestors[filled..], |i| positions[i]);
    ancestors.sort_unstable();
}

#[cfg(test)]
mod tests {
    use super::*;
    use netobs_dynamics::stream::seeded;

    fn counts(scheme: Resampler, w: &[f64], n: usize, seed: u64) -> Vec<usize> {
        let mut rng = seeded(seed);
        let mut anc = vec![0; n];
        let mut scratch = vec![0.0; w.len() + n];
        scheme.resample(w, &mut anc, &mut scratch, &mut rng);
        let mut c = vec![0; w.len()];
        for a in anc {
            c[a] += 1;
        }
        c
    }

    fn weights(len: usize, seed: u64) -> Vec<f64> {
        let mut rng = seeded(seed);
        let raw: Vec<f64> = (0..len).map(|_| rng.random::<f64>().powi(3)).collect();
        let s: f64 = raw.iter().sum();
        raw.iter().map(|r| r / s).collect()
    }

    #[test]
    fn every_scheme_returns_n_valid_ancestors() {
        for scheme in Resampler::NAMES.map(|n| Resampler::by_name(n).unwrap()) {
            for seed in 0..20 {
                let w = weights(37, seed);
                let c = counts(scheme, &w, 50, seed + 100);
                assert_eq!(c.iter().sum::<usize>(), 50, "{scheme:?}");
            }
        }
    }

    #[test]
    fn systematic_counts_are_within_one_of_n_w() {
        for seed in 0..200 {
            let w = weights(23, seed);
            let c = counts(Resampler::Systematic, &w, 500, seed);
            for (p, &cp) in c.iter().enumerate() {
                let expect = 500.0 * w[p];
                assert!((cp as f64 - expect).abs() < 1.0 + 1e-9, "p {p}: {cp} vs {expect}");
            }
        }
    }

    #[test]
    fn residual_gives_at_least_the_integer_part() {
        for seed in 0..50 {
            let w = weights(11, seed);
            let c = counts(Resampler::Residual, &w, 64, seed);
            for (p, &cp) in c.iter().enumerate() {
                assert!(cp >= (64.0 * w[p]).floor() as usize);
            }
        }
    }

    /// Mean counts over many repetitions equal N·W̄ within 5 standard errors.
    #[test]
    fn expected_counts_equal_n_times_weight() {
        let w = [0.05, 0.3, 0.02, 0.13, 0.5];
        let (n, reps) = (20usize, 4000usize);
        for scheme in Resampler::NAMES.map(|n| Resampler::by_name(n).unwrap()) {
            let mut sum = [0.0; 5];
            for rep in 0..reps {
                for (s, c) in sum.iter_mut().zip(counts(scheme, &w, n, rep as u64 * 7 + 1)) {
                    *s += c as f64;
                }
            }
            for p in 0..5 {
                let mean = sum[p] / reps as f64;
                let expect = n as f64 * w[p];
                // Multinomial variance bounds every scheme's variance.
                let se = (n as f64 * w[p] * (1.0 - w[p]) / reps as f64).sqrt();
                assert!(
                    (mean - expect).abs() < 5.0 * se + 1e-9,
                    "{scheme:?} p {p}: {mean} vs {expect}"
                );
            }
        }
    }

    #[test]
    fn a_single_heavy_particle_takes_everything() {
        let mut w = vec![0.0; 10];
        w[6] = 1.0;
        for scheme in Resampler::NAMES.map(|n| Resampler::by_name(n).unwrap()) {
            assert_eq!(counts(scheme, &w, 10, 3)[6], 10, "{scheme:?}");
        }
    }
}
