//! Standard normal draws for the process noise, a batch at a time.
//!
//! Eight xoshiro256+ generators advance in lock step (add, xor, shift, rotate:
//! all vectorisable); their top bits become uniforms by exponent stuffing, and
//! Box–Muller turns pairs (u₁, θ) into sqrt(−2 ln u₁)·(cos θ, sin θ) with a
//! branch-free fdlibm-style log. In f64 every uniform takes 52 bits of one
//! output and θ = 2πu₂ goes through the lane sin/cos. In f32 each output gives
//! two 32-bit halves: u₁ takes 23 bits of one (so |ξ| ≤ 5.6: the mass beyond is
//! 2·10⁻⁸), θ = q·π/2 + t 25 bits of another, 2 for the quadrant q and 23 for
//! t ∈ [−π/4, π/4), whose sin and cos need no range reduction. The generators are
//! seeded from the run's keyed stream, so the draws are as reproducible as it is.

use rand::Rng;

use crate::lanes::{LANES, LANES32, Lanes, Lanes32, sin_cos_f64};
use crate::lanes32::{rotate_f32, sin_cos_reduced};
use crate::precision::NormalPairs;

/// Eight xoshiro256+ generators, one per 64-bit lane.
#[derive(Debug, Clone)]
struct Xoshiro8 {
    state: [[u64; LANES]; 4],
}

impl Xoshiro8 {
    /// Seeds the eight generators with 256 bits each from `rng`.
    fn from_rng<R: Rng>(rng: &mut R) -> Self {
        let mut state = [[0u64; LANES]; 4];
        for lane in 0..LANES {
            for word in &mut state {
                word[lane] = rng.next_u64();
            }
            // xoshiro's only forbidden state is all zeros.
            state[0][lane] |= 1;
        }
        Xoshiro8 { state }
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
}

/// f64 normals, `2 · LANES` per refill.
#[derive(Debug, Clone)]
pub struct NormalLanes(Xoshiro8);

/// Box–Muller in f64 on `W` lanes: u₁ ∈ (0, 1] and u₂ ∈ [0, 1), 52 random bits
/// each from `a` and `b`, give (r cos θ, r sin θ) with r = √(−2 ln u₁), θ = 2πu₂.
/// One loop per stage, so every stage vectorises.
#[inline(always)]
fn box_muller<const W: usize>(a: [u64; W], b: [u64; W]) -> ([f64; W], [f64; W]) {
    let mut radius = [0.0; W];
    let mut angle = [0.0; W];
    for l in 0..W {
        let u1 = 2.0 - f64::from_bits(0x3ff0_0000_0000_0000 | (a[l] >> 12));
        radius[l] = (-2.0 * ln_unit(u1)).sqrt();
        angle[l] = std::f64::consts::TAU * (f64::from_bits(0x3ff0_0000_0000_0000 | (b[l] >> 12)) - 1.0);
    }
    let (s, c) = sin_cos_f64(angle);
    (
        std::array::from_fn(|l| radius[l] * c[l]),
        std::array::from_fn(|l| radius[l] * s[l]),
    )
}

/// Box–Muller in f32 on `W` lanes: u₁ ∈ (0, 1] from the top 23 bits of `a`
/// gives r = √(−2 ln u₁); the angle θ = q · π/2 + t comes straight from the bits
/// of `b`, its top two as the quadrant q and the next 23 as t ∈ [−π/4, π/4) (a
/// signed fraction of a quadrant), so sin t and cos t need no range reduction.
#[inline(always)]
fn box_muller32<const W: usize>(a: [u32; W], b: [u32; W]) -> ([f32; W], [f32; W]) {
    const QUADRANT_STEP: f32 = std::f32::consts::FRAC_PI_2 / 8_388_608.0;
    let mut radius = [0.0f32; W];
    let mut t = [0.0f32; W];
    for l in 0..W {
        let u1 = 2.0 - f32::from_bits(0x3f80_0000 | (a[l] >> 9));
        radius[l] = minus_two_ln_unit32(u1).sqrt();
        t[l] = (((b[l] << 2) as i32) >> 9) as f32 * QUADRANT_STEP;
    }
    let mut sin_t = [0.0f32; W];
    let mut cos_t = [0.0f32; W];
    for l in 0..W {
        (sin_t[l], cos_t[l]) = sin_cos_reduced(t[l], t[l] * t[l]);
    }
    let mut x = [0.0f32; W];
    let mut y = [0.0f32; W];
    for l in 0..W {
        let (sin, cos) = rotate_f32(b[l] >> 30, sin_t[l], cos_t[l]);
        (x[l], y[l]) = (radius[l] * cos, radius[l] * sin);
    }
    (x, y)
}

/// Two batches of `N` as one array of `W` = 2N. (`bytemuck::cast` does the same
/// with the same bits, but `normals_one_step` f32 read 3–5 % slower with it in
/// alternating criterion runs.)
#[inline(always)]
fn joined<T: Copy, const N: usize, const W: usize>(parts: [[T; N]; 2]) -> [T; W] {
    const { assert!(W == 2 * N) };
    std::array::from_fn(|l| parts[l / N][l % N])
}

/// Splits `W` = 2N values into two batches.
#[inline(always)]
fn split<T: Copy, const N: usize, const W: usize>(all: [T; W]) -> [[T; N]; 2] {
    const { assert!(W == 2 * N) };
    std::array::from_fn(|h| std::array::from_fn(|l| all[h * N + l]))
}

impl NormalPairs<Lanes> for NormalLanes {
    fn from_rng<R: Rng>(rng: &mut R) -> Self {
        NormalLanes(Xoshiro8::from_rng(rng))
    }

    /// Written out here and for f32 rather than shared through a helper that
    /// takes the kernels as closures: called through closures they are not
    /// inlined into the dispatched step (`normals_one_step` f64 12.3 → 47.4 µs).
    #[inline(always)]
    fn fill(&mut self, out: &mut [Lanes]) {
        assert!(out.len().is_multiple_of(2), "normals come in pairs of batches");
        let mut quads = out.chunks_exact_mut(4);
        for quad in &mut quads {
            // Two refills on one array of 2 · LANES: the same draws as two pairs
            // in turn, with twice the independent work per instruction window.
            let (a0, b0, a1, b1) = (
                self.0.next_bits(),
                self.0.next_bits(),
                self.0.next_bits(),
                self.0.next_bits(),
            );
            let (c, s) = box_muller::<{ 2 * LANES }>(joined([a0, a1]), joined([b0, b1]));
            let ([c0, c1], [s0, s1]) = (split::<_, LANES, { 2 * LANES }>(c), split::<_, LANES, { 2 * LANES }>(s));
            quad.copy_from_slice(&[Lanes(c0), Lanes(s0), Lanes(c1), Lanes(s1)]);
        }
        for pair in quads.into_remainder().chunks_exact_mut(2) {
            let (a, b) = (self.0.next_bits(), self.0.next_bits());
            let (c, s) = box_muller(a, b);
            pair.copy_from_slice(&[Lanes(c), Lanes(s)]);
        }
    }
}

/// f32 normals, `2 · LANES32` per refill (the same two generator steps as f64).
#[derive(Debug, Clone)]
pub struct NormalLanes32(Xoshiro8);

/// The 2 · LANES 32-bit halves of one generator step, low halves first (their
/// top 23 or 25 bits are used: xoshiro256+'s weak bits are the lowest few).
#[inline(always)]
fn halves(bits: [u64; LANES]) -> [u32; LANES32] {
    let mut out = [0u32; LANES32];
    for l in 0..LANES {
        out[l] = bits[l] as u32;
        out[LANES + l] = (bits[l] >> 32) as u32;
    }
    out
}

impl NormalPairs<Lanes32> for NormalLanes32 {
    fn from_rng<R: Rng>(rng: &mut R) -> Self {
        NormalLanes32(Xoshiro8::from_rng(rng))
    }

    #[inline(always)]
    fn fill(&mut self, out: &mut [Lanes32]) {
        assert!(out.len().is_multiple_of(2), "normals come in pairs of batches");
        let mut next = || halves(self.0.next_bits());
        let mut quads = out.chunks_exact_mut(4);
        for quad in &mut quads {
            let (a0, b0, a1, b1) = (next(), next(), next(), next());
            let (c, s) = box_muller32::<{ 2 * LANES32 }>(joined([a0, a1]), joined([b0, b1]));
            let ([c0, c1], [s0, s1]) = (
                split::<_, LANES32, { 2 * LANES32 }>(c),
                split::<_, LANES32, { 2 * LANES32 }>(s),
            );
            quad.copy_from_slice(&[Lanes32(c0), Lanes32(s0), Lanes32(c1), Lanes32(s1)]);
        }
        for pair in quads.into_remainder().chunks_exact_mut(2) {
            let (a, b) = (next(), next());
            let (c, s) = box_muller32(a, b);
            pair.copy_from_slice(&[Lanes32(c), Lanes32(s)]);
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

const LN2_HI32: f32 = 6.931_381e-1;
const LN2_LO32: f32 = 9.058_001e-6;
const LG32: [f32; 4] = [6.666_666e-1, 4.000_097_2e-1, 2.849_878_7e-1, 2.427_907_9e-1];

/// −2 ln x in f32 for normal positive finite x (Box–Muller's r²): x = 2^k (1 + f)
/// with √½ ≤ 1 + f < √2, s = f / (2 + f), and fdlibm's `logf`,
/// ln(1 + f) = f − s (f − R) with R = z (L₁ + L₂ z + L₃ z² + L₄ z³), z = s²;
/// the factor −2 is folded into the last steps (exact scalings) and every
/// a·b + c is fused.
#[inline(always)]
pub fn minus_two_ln_unit32(x: f32) -> f32 {
    let bits = x.to_bits();
    let big = (bits & 0x007f_ffff) > 0x0035_04f3; // mantissa > √2
    // Halve a big mantissa in its exponent bits (1 + f ∈ [√½, √2)).
    let mantissa = f32::from_bits((bits & 0x007f_ffff) | if big { 0x3f00_0000 } else { 0x3f80_0000 });
    let biased = f32::from_bits(0x4b00_0000 | (bits >> 23)) - 8_388_608.0;
    let k = biased - if big { 126.0 } else { 127.0 };
    let f = mantissa - 1.0;
    let s = f / (2.0 + f);
    let z = s * s;
    let r = z * LG32[3].mul_add(z, LG32[2]).mul_add(z, LG32[1]).mul_add(z, LG32[0]);
    let ln1p_times_minus_two = (s + s).mul_add(f - r, -(f + f));
    k.mul_add(-2.0 * LN2_HI32, k.mul_add(-2.0 * LN2_LO32, ln1p_times_minus_two))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::precision::Batch;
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

    /// −2 ln x against f64 libm: within 2 f32 ulp relative (absolute below 1).
    #[test]
    fn f32_minus_two_log_matches_libm() {
        let mut x = 1e-37f32;
        while x <= 1.0 {
            let want = -2.0 * f64::from(x).ln();
            let got = minus_two_ln_unit32(x);
            let err = (f64::from(got) - want).abs() / want.abs().max(1.0);
            assert!(err < 2.0 * f64::from(f32::EPSILON), "-2 ln({x}) = {got} vs {want}");
            x *= 1.000_37;
        }
        assert_eq!(minus_two_ln_unit32(1.0), 0.0);
        assert_eq!(minus_two_ln_unit32(0.5), (2.0 * std::f64::consts::LN_2) as f32);
        // Either side of the √2 split of the mantissa.
        let half_sqrt2 = std::f32::consts::FRAC_1_SQRT_2;
        for x in [
            half_sqrt2,
            half_sqrt2.next_up(),
            half_sqrt2.next_down(),
            0.5 * half_sqrt2,
        ] {
            let want = -2.0 * f64::from(x).ln();
            assert!(
                (f64::from(minus_two_ln_unit32(x)) - want).abs() < 2.0 * f64::from(f32::EPSILON) * want,
                "{x}"
            );
        }
    }

    /// Every value of `batches`, in order, as f64.
    fn values<B: Batch>(batches: &[B]) -> Vec<f64> {
        let mut buf = vec![B::elem(0.0); B::WIDTH];
        let mut out = Vec::with_capacity(batches.len() * B::WIDTH);
        for &batch in batches {
            batch.store(&mut buf);
            out.extend(buf.iter().map(|&x| x.into()));
        }
        out
    }

    /// Every draw of `pairs` refills, as f64.
    fn draws<B: Batch>(seed: u64, pairs: usize) -> Vec<f64> {
        let mut batches = vec![B::constant(0.0); 2 * pairs];
        B::Normals::from_rng(&mut seeded(seed)).fill(&mut batches);
        values(&batches)
    }

    /// Mean, variance, skewness, kurtosis and tail masses of 1.6 million draws.
    fn assert_standard_normal(z: &[f64]) {
        let (mut m1, mut m2, mut m3, mut m4, mut tail) = (0.0, 0.0, 0.0, 0.0, 0usize);
        for &z in z {
            m1 += z;
            m2 += z * z;
            m3 += z * z * z;
            m4 += z * z * z * z;
            tail += usize::from(z.abs() > 3.0);
        }
        let nf = z.len() as f64;
        let (mean, var) = (m1 / nf, m2 / nf);
        assert!(mean.abs() < 5.0 / nf.sqrt(), "mean {mean}");
        assert!((var - 1.0).abs() < 5.0 * (2.0 / nf).sqrt(), "variance {var}");
        assert!((m3 / nf).abs() < 5.0 * (15.0 / nf).sqrt(), "skewness {}", m3 / nf);
        assert!((m4 / nf - 3.0).abs() < 5.0 * (96.0 / nf).sqrt(), "kurtosis {}", m4 / nf);
        // P(|Z| > 3) = 0.0026998.
        let p = tail as f64 / nf;
        assert!((p - 0.002_699_8).abs() < 5.0 * (0.0027 / nf).sqrt(), "tail {p}");
    }

    /// The draws of one coordinate of the Box–Muller pairs: the first (r cos θ)
    /// or second (r sin θ) batch of every refill.
    fn coordinate<B: Batch>(z: &[f64], second: bool) -> Vec<f64> {
        z.chunks_exact(B::WIDTH)
            .skip(usize::from(second))
            .step_by(2)
            .flatten()
            .copied()
            .collect()
    }

    /// Each coordinate on its own, so an angle confined to the wrong quadrants
    /// (which can leave the pooled draws standard normal) fails.
    #[test]
    fn draws_are_standard_normal() {
        for second in [false, true] {
            assert_standard_normal(&coordinate::<Lanes>(&draws::<Lanes>(11, 100_000), second));
            assert_standard_normal(&coordinate::<Lanes32>(&draws::<Lanes32>(11, 100_000), second));
        }
    }

    /// f32 Box–Muller against f64 at chosen bits: quadrant q from the top two
    /// bits of b, offset k (a signed 23-bit count of (π/2)/2²³) from the next 23.
    #[test]
    fn f32_angle_is_the_quadrant_plus_the_offset() {
        // a's top 23 bits 1 followed by zeros: u₁ = 2 − 1.5 = 0.5.
        let a = [0x8000_0000u32; LANES32];
        let r = (-2.0 * 0.5f64.ln()).sqrt();
        for q in 0..4u32 {
            for k in [-(1i32 << 22), -12_345, -1, 0, 1, 777_777, (1 << 22) - 1] {
                let b = [(q << 30) | (((k as u32) & 0x007f_ffff) << 7); LANES32];
                let (x, y) = box_muller32(a, b);
                let theta = f64::from(q) * std::f64::consts::FRAC_PI_2
                    + f64::from(k) * std::f64::consts::FRAC_PI_2 / 8_388_608.0;
                let tol = 4.0 * f64::from(f32::EPSILON);
                assert!(
                    (f64::from(x[0]) - r * theta.cos()).abs() < tol,
                    "q {q}, k {k}: x {}",
                    x[0]
                );
                assert!(
                    (f64::from(y[0]) - r * theta.sin()).abs() < tol,
                    "q {q}, k {k}: y {}",
                    y[0]
                );
            }
        }
    }

    /// Filling four or six batches at once gives the draws of filling two at a
    /// time (the interleaved loop and the remainder are the same stream).
    fn fill_is_refills_in_turn<B: Batch>() {
        for len in [4, 6] {
            let mut whole = vec![B::constant(0.0); len];
            B::Normals::from_rng(&mut seeded(9)).fill(&mut whole);
            let mut g = B::Normals::from_rng(&mut seeded(9));
            let mut pairs = vec![B::constant(0.0); len];
            for pair in pairs.chunks_exact_mut(2) {
                g.fill(pair);
            }
            let bits = |batches: &[B]| values(batches).iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&whole), bits(&pairs), "{len} batches");
        }
    }

    #[test]
    fn fill_draws_refills_in_order() {
        fill_is_refills_in_turn::<Lanes>();
        fill_is_refills_in_turn::<Lanes32>();
    }

    /// Neighbouring lanes (and, in f32, the two halves of one generator output)
    /// are uncorrelated.
    #[test]
    fn lanes_are_independent_streams() {
        /// The mean over 20 000 refills of g(z_a z_b), a and b positions within a refill.
        fn pair_mean<B: Batch>(seed: u64, a: usize, b: usize, g: fn(f64) -> f64) -> f64 {
            let z = draws::<B>(seed, 20_000);
            let per = 2 * B::WIDTH;
            let reps = z.len() / per;
            (0..reps).map(|r| g(z[r * per + a] * z[r * per + b])).sum::<f64>() / reps as f64
        }
        fn cross<B: Batch>(a: usize, b: usize) -> f64 {
            pair_mean::<B>(3, a, b, |p| p)
        }
        let bound = 5.0 / 20_000f64.sqrt();
        assert!(cross::<Lanes>(0, 1).abs() < bound);
        assert!(cross::<Lanes32>(0, 1).abs() < bound);
        assert!(
            cross::<Lanes32>(0, LANES).abs() < bound,
            "low and high half of one output"
        );
        // The two coordinates of one Box–Muller pair (a lane of the first batch
        // and the same lane of the second): uncorrelated, and E[x² y²] = 1 as for
        // independent normals (Var x²y² = 8), which an angle offset spanning
        // less or more than a quadrant would break.
        assert!(cross::<Lanes>(3, 3 + LANES).abs() < bound);
        assert!(cross::<Lanes32>(3, 3 + LANES32).abs() < bound);
        fn squares<B: Batch>(a: usize, b: usize) -> f64 {
            pair_mean::<B>(5, a, b, |p| p * p)
        }
        let bound = 5.0 * (8.0 / 20_000f64).sqrt();
        assert!((squares::<Lanes>(3, 3 + LANES) - 1.0).abs() < bound);
        assert!((squares::<Lanes32>(3, 3 + LANES32) - 1.0).abs() < bound);
    }
}
