//! Standard normal draws for the process noise, `LANES` at a time.
//!
//! Eight xoshiro256+ generators advance in lock step (add, xor, shift, rotate:
//! all vectorisable), their top 52 bits become uniforms by exponent stuffing,
//! and Box–Muller turns pairs (u₁, u₂) into sqrt(−2 ln u₁)·(cos 2πu₂, sin 2πu₂)
//! with a branch-free fdlibm-style log and the lane sin/cos. The generators are
//! seeded from the run's keyed stream, so the draws are as reproducible as it is.

use rand::Rng;

use crate::lanes::{LANES, Lanes};

/// A block of `2 · LANES` standard normals per refill.
pub const BLOCK: usize = 2 * LANES;

#[derive(Debug, Clone)]
pub struct NormalLanes {
    state: [[u64; LANES]; 4],
}

impl NormalLanes {
    /// Seeds the eight generators with 256 bits each from `rng`.
    pub fn from_rng<R: Rng>(rng: &mut R) -> Self {
        let mut state = [[0u64; LANES]; 4];
        for lane in 0..LANES {
            for word in &mut state {
                word[lane] = rng.next_u64();
            }
            // xoshiro's only forbidden state is all zeros.
            state[0][lane] |= 1;
        }
        NormalLanes { state }
    }

    #[inline(always)]
    fn next_bits(&mut self) -> [u64; LANES] {
        let [s0, s1, s2, s3] = &mut self.state;
        let mut out = [0u64; LANES];
        for l in 0..LANES {
            out[l] = s0[l].wrapping_add(s3[l]);
            let t = s1[l] << 17;
            s2[l] ^= s0[l];
            s3[l] ^= s1[l];
            s1[l] ^= s2[l];
            s0[l] ^= s3[l];
            s2[l] ^= t;
            s3[l] = s3[l].rotate_left(45);
        }
        out
    }

    /// Fills `out` (length [`BLOCK`]) with standard normal draws.
    #[inline(always)]
    pub fn fill_block(&mut self, out: &mut [f64; BLOCK]) {
        let a = self.next_bits();
        let b = self.next_bits();
        // u1 ∈ (0, 1], u2 ∈ [0, 1), 52 random bits each; one loop per stage so
        // every stage vectorises.
        let mut radius = [0.0; LANES];
        let mut angle = [0.0; LANES];
        for l in 0..LANES {
            let u1 = 2.0 - f64::from_bits(0x3ff0_0000_0000_0000 | (a[l] >> 12));
            radius[l] = (-2.0 * ln_unit(u1)).sqrt();
            angle[l] = std::f64::consts::TAU * (f64::from_bits(0x3ff0_0000_0000_0000 | (b[l] >> 12)) - 1.0);
        }
        let (s, c) = Lanes(angle).sin_cos();
        for l in 0..LANES {
            out[l] = radius[l] * c.0[l];
            out[LANES + l] = radius[l] * s.0[l];
        }
    }
}

const LN2_HI: f64 = 6.931_471_803_691_238e-1;
const LN2_LO: f64 = 1.908_214_929_270_587_7e-10;
const LG: [f64; 7] = [
    6.666_666_666_666_735e-1,
    3.999_999_999_940_942e-1,
    2.857_142_874_366_239e-1,
    2.222_219_843_214_978_4e-1,
    1.818_357_216_161_805e-1,
    1.531_383_769_920_937_3e-1,
    1.479_819_860_511_658_6e-1,
];

/// ln x for normal positive finite x, branch-free (fdlibm's reduction and
/// polynomial: x = 2^k (1 + f), √½ ≤ 1 + f < √2).
#[inline(always)]
pub fn ln_unit(x: f64) -> f64 {
    let bits = x.to_bits();
    let mantissa = f64::from_bits((bits & 0x000f_ffff_ffff_ffff) | 0x3ff0_0000_0000_0000);
    // Biased exponent as a float, via the 2^52 trick (no int→float conversion).
    let biased = f64::from_bits(0x4330_0000_0000_0000 | (bits >> 52)) - 4_503_599_627_370_496.0;
    let big = mantissa > std::f64::consts::SQRT_2;
    let m = if big { 0.5 * mantissa } else { mantissa };
    let k = biased - 1023.0 + if big { 1.0 } else { 0.0 };
    let f = m - 1.0;
    let s = f / (2.0 + f);
    let z = s * s;
    let w = z * z;
    let t1 = w * (LG[1] + w * (LG[3] + w * LG[5]));
    let t2 = z * (LG[0] + w * (LG[2] + w * (LG[4] + w * LG[6])));
    let r = t2 + t1;
    let hfsq = 0.5 * f * f;
    k * LN2_HI - ((hfsq - (s * (hfsq + r) + k * LN2_LO)) - f)
}

#[cfg(test)]
mod tests {
    use super::*;
    use netobs_dynamics::stream::seeded;

    #[test]
    fn log_matches_libm() {
        let mut x = 1e-300;
        while x <= 1.0 {
            let err = (ln_unit(x) - x.ln()).abs() / x.ln().abs().max(1.0);
            assert!(err < 2.0 * f64::EPSILON, "ln({x}) = {} vs {}", ln_unit(x), x.ln());
            x *= 1.0137;
        }
        assert_eq!(ln_unit(1.0), 0.0);
        assert!((ln_unit(0.5) + std::f64::consts::LN_2).abs() < 1e-16);
    }

    /// Mean, variance, skewness, kurtosis and tail masses of 1.6 million draws.
    #[test]
    fn draws_are_standard_normal() {
        let mut g = NormalLanes::from_rng(&mut seeded(11));
        let mut block = [0.0; BLOCK];
        let n = 100_000 * BLOCK;
        let (mut m1, mut m2, mut m3, mut m4, mut tail) = (0.0, 0.0, 0.0, 0.0, 0usize);
        for _ in 0..n / BLOCK {
            g.fill_block(&mut block);
            for &z in &block {
                m1 += z;
                m2 += z * z;
                m3 += z * z * z;
                m4 += z * z * z * z;
                tail += usize::from(z.abs() > 3.0);
            }
        }
        let nf = n as f64;
        let (mean, var) = (m1 / nf, m2 / nf);
        assert!(mean.abs() < 5.0 / nf.sqrt(), "mean {mean}");
        assert!((var - 1.0).abs() < 5.0 * (2.0 / nf).sqrt(), "variance {var}");
        assert!((m3 / nf).abs() < 5.0 * (15.0 / nf).sqrt(), "skewness {}", m3 / nf);
        assert!((m4 / nf - 3.0).abs() < 5.0 * (96.0 / nf).sqrt(), "kurtosis {}", m4 / nf);
        // P(|Z| > 3) = 0.0026998.
        let p = tail as f64 / nf;
        assert!((p - 0.002_699_8).abs() < 5.0 * (0.0027 / nf).sqrt(), "tail {p}");
    }

    #[test]
    fn lanes_are_independent_streams() {
        let mut g = NormalLanes::from_rng(&mut seeded(3));
        let mut block = [0.0; BLOCK];
        let mut cross = 0.0;
        let reps = 20_000;
        for _ in 0..reps {
            g.fill_block(&mut block);
            cross += block[0] * block[1];
        }
        assert!((cross / reps as f64).abs() < 5.0 / (reps as f64).sqrt());
    }
}
