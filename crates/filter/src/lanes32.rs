//! sin and cos of [`Lanes32`] (`--precision f32`), branch-free like the f64
//! version and with every a·b + c fused (one rounding; one instruction where the
//! CPU has FMA, a libm call where it has not, with the same bits):
//! - `sin_cos`: Cody–Waite reduction by π/2 in three f32 parts and the Cephes
//!   `sinf`/`cosf` minimax polynomials on [−π/4, π/4];
//! - `sine`, sin alone (the models' `sin`): reduction by π, so that one odd
//!   polynomial on [−π/2, π/2] and a sign do, at about half the instructions.
//!
//! Both are within 2 ulp of 1 (absolute) of libm for |x| ≤ 10⁴ (tested); the
//! arguments in the filter are phase differences.

use crate::lanes::{LANES32, Lanes32, lane_sin_cos};

lane_sin_cos!(
    /// (sin, cos) of every lane; non-finite lanes give non-finite results.
    Lanes32, sin_cos_f32, rotate_f32, f32, u32,
    |x| x.mul_add(FRAC_2_PI, ROUNDER),
    |x, q| (-q).mul_add(PIO2_3, (-q).mul_add(PIO2_2, (-q).mul_add(PIO2_1, x))),
    |r, z| sin_cos_reduced(r, z)
);

/// (sin r, cos r) for |r| ≤ π/4 and z = r² (the Cephes polynomials).
#[inline(always)]
pub(crate) fn sin_cos_reduced(r: f32, z: f32) -> (f32, f32) {
    (
        (r * z).mul_add(SIN[0].mul_add(z, SIN[1]).mul_add(z, SIN[2]), r),
        (z * z).mul_add(COS[0].mul_add(z, COS[1]).mul_add(z, COS[2]), (-0.5f32).mul_add(z, 1.0)),
    )
}

impl Lanes32 {
    /// sin of every lane: q = round(x/π), r = x − qπ in three parts (|r| ≤ π/2),
    /// sin x = (−1)^q · (r + r z P(z)) with z = r² and P of degree 3 (a minimax
    /// fit, 1.7·10⁻⁸ from sin with its f32 coefficients, before rounding). For
    /// |x| < π · 2²² (≈ 1.3·10⁷), beyond which q's parity is lost; non-finite
    /// lanes give NaN.
    #[inline(always)]
    pub fn sine(self) -> Lanes32 {
        let x = self.0;
        let mut half_turns = [0u32; LANES32];
        let mut r = [0.0f32; LANES32];
        for l in 0..LANES32 {
            let shifted = x[l].mul_add(FRAC_1_PI, ROUNDER);
            half_turns[l] = shifted.to_bits();
            let q = shifted - ROUNDER;
            r[l] = (-q).mul_add(PI_3, (-q).mul_add(PI_2, (-q).mul_add(PI_1, x[l])));
        }
        let mut sin = [0.0f32; LANES32];
        for l in 0..LANES32 {
            let (r, z) = (r[l], r[l] * r[l]);
            let p = SIN9[0].mul_add(z, SIN9[1]).mul_add(z, SIN9[2]).mul_add(z, SIN9[3]);
            sin[l] = f32::from_bits((r * z).mul_add(p, r).to_bits() ^ (half_turns[l] << 31));
        }
        Lanes32(sin)
    }
}

const FRAC_2_PI: f32 = std::f32::consts::FRAC_2_PI;
const FRAC_1_PI: f32 = std::f32::consts::FRAC_1_PI;
/// π/2 in three parts; the first has 8 significant bits, so q · PIO2_1 is exact
/// for |q| < 2¹⁶ (Cephes' split of π/4, doubled).
const PIO2_1: f32 = 1.570_312_5;
const PIO2_2: f32 = 4.837_513e-4;
const PIO2_3: f32 = 7.549_79e-8;
/// π in three parts (the same split, doubled again: exact scalings).
const PI_1: f32 = 3.140_625;
const PI_2: f32 = 9.675_026e-4;
const PI_3: f32 = 1.509_958e-7;
/// Adding 1.5·2²³ rounds to an integer and leaves it in the low mantissa bits.
const ROUNDER: f32 = 12_582_912.0;

/// sin r ≈ r + r z (S₀ z² + S₁ z + S₂), z = r².
const SIN: [f32; 3] = [-1.951_529_6e-4, 8.332_161e-3, -1.666_665_5e-1];
/// cos r ≈ 1 − z/2 + z² (C₀ z² + C₁ z + C₂).
const COS: [f32; 3] = [2.443_315_7e-5, -1.388_731_6e-3, 4.166_664_6e-2];
/// sin r ≈ r + r z P(z) on |r| ≤ π/2, P(z) = S₀ z³ + S₁ z² + S₂ z + S₃.
const SIN9: [f32; 4] = [2.600_054_1e-6, -1.980_661_5e-4, 8.333_017e-3, -1.666_665_7e-1];

#[cfg(test)]
mod tests {
    use netobs_dynamics::Scalar;

    use super::*;

    fn sin_cos(x: f32) -> (f32, f32) {
        let (s, c) = Lanes32::constant(f64::from(x)).sin_cos();
        (s.0[0], c.0[0])
    }

    fn sine(x: f32) -> f32 {
        Lanes32::constant(f64::from(x)).sine().0[0]
    }

    /// The worst absolute error of `f` against f64 libm's sin and cos at the same
    /// f32 arguments over ±10⁴, the range where the three-part reductions are
    /// exact enough.
    fn worst_error(f: impl Fn(f32) -> (f32, Option<f32>)) -> f64 {
        let mut worst: f64 = 0.0;
        let mut x = -10_000.0f32;
        while x < 10_000.0 {
            let (s, c) = f(x);
            let xd = f64::from(x);
            worst = worst.max((f64::from(s) - xd.sin()).abs());
            if let Some(c) = c {
                worst = worst.max((f64::from(c) - xd.cos()).abs());
            }
            x += 0.011_7 + x.abs() * 1e-6;
        }
        worst
    }

    /// Within 2 ulp of 1 (2.4e-7) absolute, and 3 ulp relative at a few points.
    #[test]
    fn sin_cos_and_sine_match_libm() {
        let worst = worst_error(|x| {
            let (s, c) = sin_cos(x);
            (s, Some(c))
        });
        assert!(
            worst < 2.0 * f64::from(f32::EPSILON),
            "sin_cos: worst absolute error {worst:e}"
        );
        let worst = worst_error(|x| (sine(x), None));
        assert!(
            worst < 2.0 * f64::from(f32::EPSILON),
            "sine: worst absolute error {worst:e}"
        );
        for x in [1e-30f32, 1e-4, 0.3, 1.0, 1.5, 2.0, 3.0, 10.0, -7.5] {
            let want = f64::from(x).sin();
            for (name, s) in [("sin_cos", sin_cos(x).0), ("sine", sine(x))] {
                let rel = (f64::from(s) - want).abs() / want.abs();
                assert!(
                    rel < 3.0 * f64::from(f32::EPSILON),
                    "{name}: sin({x}) = {s}, libm {want}"
                );
            }
        }
        assert_eq!(sin_cos(0.0), (0.0, 1.0));
        assert_eq!(sine(0.0), 0.0);
        // Where q steps, at (k + ½)π: |r| ≈ π/2 on either side, the sign flips.
        for k in -6..6 {
            let mid = (k as f32 + 0.5) * std::f32::consts::PI;
            for x in [mid.next_down(), mid, mid.next_up()] {
                let err = (f64::from(sine(x)) - f64::from(x).sin()).abs();
                assert!(err < 2.0 * f64::from(f32::EPSILON), "sine({x}) = {}", sine(x));
            }
        }
    }

    #[test]
    fn non_finite_inputs_stay_non_finite() {
        for x in [f32::NAN, f32::INFINITY, f32::NEG_INFINITY] {
            let (s, c) = sin_cos(x);
            assert!(!s.is_finite() && !c.is_finite());
            assert!(!sine(x).is_finite());
        }
    }

    #[test]
    fn lanes_are_elementwise() {
        let a = Lanes32(std::array::from_fn(|i| i as f32 * 0.7 - 3.0));
        let (s, c) = a.sin_cos();
        let sin = a.sine();
        for l in 0..LANES32 {
            assert_eq!((s.0[l], c.0[l]), sin_cos(a.0[l]), "lane {l}");
            assert_eq!(sin.0[l], sine(a.0[l]), "lane {l}");
        }
        assert_eq!((a * Lanes32::constant(2.0) - a).0, a.0);
        assert_eq!(a.scale(0.5).0[2], a.0[2] * 0.5);
    }
}
