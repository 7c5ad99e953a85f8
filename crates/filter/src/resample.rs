//! Resampling schemes: each draws N ancestor indices with P(ancestor = p) = W̄_p.

use rand::{Rng, RngExt};

/// The resampling scheme (METHOD.md §4; systematic is the default).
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
    #[inline(always)]
    pub fn resample<R: Rng>(self, weights: &[f64], ancestors: &mut [usize], scratch: &mut [f64], rng: &mut R) {
        let n = ancestors.len();
        match self {
            Resampler::Systematic => {
                let u: f64 = rng.random::<f64>();
                let positions = &mut scratch[..n];
                for (i, slot) in positions.iter_mut().enumerate() {
                    *slot = (i as f64 + u) / n as f64;
                }
                let positions = &*positions;
                // (i + u)/n < c ⟺ i < c·n − u in exact arithmetic, so the count is
                // ⌈c·n − u⌉ = ⌊c·n − u⌋ + 1 unless c·n − u is a whole number.
                // (Float-to-integer casts truncate and saturate; no rounding call.)
                walk_counting(weights, ancestors, positions, |c| {
                    ((c * n as f64 - u) as usize).saturating_add(1)
                });
            }
            Resampler::Stratified => {
                let positions = &mut scratch[..n];
                for (i, slot) in positions.iter_mut().enumerate() {
                    *slot = (i as f64 + rng.random::<f64>()) / n as f64;
                }
                let positions = &*positions;
                // Position i lies in [i/n, (i+1)/n): all below ⌊c·n⌋ are below c,
                // the one at ⌊c·n⌋ may be, none above (c ≥ 0, so the cast floors).
                walk_counting(weights, ancestors, positions, |c| {
                    let below = (c * n as f64) as usize;
                    below + usize::from(positions[below.min(n - 1)] < c)
                });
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

/// The same ancestors as [`walk`] for non-negative weights, without its
/// data-dependent branches: with c_p = Σ_{q≤p} W̄_q (summed in the same order,
/// so the same bits) and j_p the number of positions below c_p, ancestor i is
/// the number of p < last with j_p ≤ i. `guess(c_p)` estimates j_p (any value
/// works; a good one makes the exact correction below a predictable no-op).
/// Positions must be non-decreasing.
#[inline(always)]
fn walk_counting(weights: &[f64], ancestors: &mut [usize], positions: &[f64], guess: impl Fn(f64) -> usize) {
    let n = ancestors.len();
    if n == 0 {
        return;
    }
    ancestors.fill(0);
    let mut cumulative = weights[0];
    for &w in &weights[1..] {
        let c = cumulative;
        let mut j = guess(c).min(n);
        while j > 0 && positions[j - 1] >= c {
            j -= 1;
        }
        while j < n && positions[j] < c {
            j += 1;
        }
        if j < n {
            ancestors[j] += 1;
        }
        cumulative += w;
    }
    let mut below = 0;
    for a in ancestors.iter_mut() {
        below += *a;
        *a = below;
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

    /// Weights that stress the comparisons: zeros, exact multiples of 1/N (ties
    /// between cumulative sums and positions), one dominant particle, tiny ones.
    fn awkward_weights(len: usize, seed: u64) -> Vec<f64> {
        let mut rng = seeded(seed);
        let raw: Vec<f64> = match seed % 4 {
            0 => (0..len).map(|_| f64::from(rng.random_range(0..3u8))).collect(),
            1 => (0..len).map(|p| if p % 7 == 3 { 1.0 } else { 0.0 }).collect(),
            2 => (0..len).map(|_| rng.random::<f64>().powi(40)).collect(),
            _ => (0..len).map(|p| if p == len / 2 { 1.0 } else { 1e-300 }).collect(),
        };
        let s: f64 = raw.iter().sum();
        if s == 0.0 {
            return vec![1.0 / len as f64; len];
        }
        raw.iter().map(|r| r / s).collect()
    }

    /// The counting walk gives exactly the ancestors of the plain inverse-CDF walk.
    #[test]
    fn counting_walk_equals_the_plain_walk() {
        for seed in 0..400u64 {
            let len = [1, 2, 7, 37, 500][seed as usize % 5];
            let n = [1, 3, 50, 500, 37][(seed / 5) as usize % 5];
            let w = if seed % 3 == 0 {
                weights(len, seed)
            } else {
                awkward_weights(len, seed)
            };
            for scheme in [Resampler::Systematic, Resampler::Stratified] {
                let mut rng = seeded(seed + 1000);
                let mut replay = rng.clone();
                let mut fast = vec![0; n];
                let mut scratch = vec![0.0; len + n];
                scheme.resample(&w, &mut fast, &mut scratch, &mut rng);
                let positions: Vec<f64> = if scheme == Resampler::Systematic {
                    let u: f64 = replay.random::<f64>();
                    (0..n).map(|i| (i as f64 + u) / n as f64).collect()
                } else {
                    (0..n).map(|i| (i as f64 + replay.random::<f64>()) / n as f64).collect()
                };
                let mut plain = vec![0; n];
                walk(&w, &mut plain, |i| positions[i]);
                assert_eq!(fast, plain, "{scheme:?} seed {seed} len {len} n {n}");
            }
        }
        // Positions exactly on cumulative sums: 4 particles of weight 1/4, N = 8, u = 0.
        let mut plain = vec![0; 8];
        walk(&[0.25; 4], &mut plain, |i| i as f64 / 8.0);
        let mut fast = vec![0; 8];
        let positions: Vec<f64> = (0..8).map(|i| i as f64 / 8.0).collect();
        walk_counting(&[0.25; 4], &mut fast, &positions, |c| (c * 8.0) as usize + 1);
        assert_eq!(fast, plain);
        assert_eq!(fast, [0, 0, 1, 1, 2, 2, 3, 3]);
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
