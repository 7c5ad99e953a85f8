//! Independent random streams derived from one user seed (METHOD.md §9).
//!
//! A stream is keyed by the seed, a [`Purpose`] and up to a few integer ids (sensor
//! set, run, particle block…). Keys are mixed with SplitMix64 into the 128-bit state
//! and the 128-bit stream selector of a PCG64 generator, so two different keys give
//! unrelated sequences and the sequence of a key never depends on which thread, in
//! which order, or on which machine it is drawn.

use rand::SeedableRng;
use rand_pcg::Pcg64;

/// What a stream is used for; part of its key.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Purpose {
    /// Initial state of the truth simulation.
    Truth = 1,
    /// Natural frequencies drawn at random.
    Frequencies = 2,
    /// Measurement noise of one Monte Carlo run (shared by every sensor set).
    Measurement = 3,
    /// Process noise and resampling draws of one filter run.
    Filter = 4,
    /// Bootstrap resampling for confidence intervals.
    Bootstrap = 5,
    /// Anything a model needs at random (e.g. structural sparsity probes).
    Probe = 6,
    /// A model file's per-node parameters drawn at random.
    Parameters = 7,
    /// Racing's completions of the runs candidates have not had yet.
    Racing = 8,
    /// Bootstrap resamples of the Monte Carlo runs (η's intervals and the
    /// paired comparisons with the best set).
    RunBootstrap = 9,
}

/// SplitMix64 finaliser: a bijective 64-bit mixer.
pub fn mix64(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// Folds `ids` into a 64-bit key: order matters, so (1, 2) and (2, 1) differ.
pub fn fold_key(seed: u64, purpose: Purpose, ids: &[u64]) -> u64 {
    let mut h = mix64(seed ^ mix64(purpose as u64));
    for &id in ids {
        h = mix64(h ^ mix64(id.wrapping_add(0x632b_e59b_d9b4_e019)));
    }
    h
}

/// The generator for key (seed, purpose, ids).
pub fn stream(seed: u64, purpose: Purpose, ids: &[u64]) -> Pcg64 {
    let k = fold_key(seed, purpose, ids);
    let state = (u128::from(mix64(k)) << 64) | u128::from(mix64(k ^ 0x5555_5555_5555_5555));
    let selector = (u128::from(mix64(k ^ 0xaaaa_aaaa_aaaa_aaaa)) << 64) | u128::from(mix64(!k));
    Pcg64::new(state, selector)
}

/// A generator seeded from a single u64 (graph generators and tests).
pub fn seeded(seed: u64) -> Pcg64 {
    Pcg64::seed_from_u64(seed)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::Rng;

    #[test]
    fn same_key_same_sequence_different_key_different() {
        let a: Vec<u64> = (0..4)
            .map({
                let mut r = stream(7, Purpose::Filter, &[1, 2]);
                move |_| r.next_u64()
            })
            .collect();
        let b: Vec<u64> = (0..4)
            .map({
                let mut r = stream(7, Purpose::Filter, &[1, 2]);
                move |_| r.next_u64()
            })
            .collect();
        let c: Vec<u64> = (0..4)
            .map({
                let mut r = stream(7, Purpose::Filter, &[2, 1]);
                move |_| r.next_u64()
            })
            .collect();
        let d: Vec<u64> = (0..4)
            .map({
                let mut r = stream(7, Purpose::Measurement, &[1, 2]);
                move |_| r.next_u64()
            })
            .collect();
        let e: Vec<u64> = (0..4)
            .map({
                let mut r = stream(8, Purpose::Filter, &[1, 2]);
                move |_| r.next_u64()
            })
            .collect();
        assert_eq!(a, b);
        assert_ne!(a, c);
        assert_ne!(a, d);
        assert_ne!(a, e);
    }
}
