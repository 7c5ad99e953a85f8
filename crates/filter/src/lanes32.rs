//! sin and cos of [`Lanes32`] (`--precision f32`): Cody–Waite reduction by π/2
//! in three f32 parts and the Cephes `sinf`/`cosf` minimax polynomials on
//! [−π/4, π/4], branch-free like the f64 version. Accurate to a few f32 ulp for
//! |x| ≤ 10⁴ (tested against libm); arguments in the filter are phase
//! differences and Box–Muller angles in [0, 2π).

use crate::lanes::{LANES32, Lanes32, lane_sin_cos};

lane_sin_cos!(
    /// (sin, cos) of every lane; non-finite lanes give non-finite results.
    Lanes32, f32, u32, LANES32,
    |r, z| (
        r + r * z * ((SIN[0] * z + SIN[1]) * z + SIN[2]),
        1.0 - 0.5 * z + z * z * ((COS[0] * z + COS[1]) * z + COS[2])
    )
);

const FRAC_2_PI: f32 = std::f32::consts::FRAC_2_PI;
/// π/2 in three parts; the first has 8 significant bits, so q · PIO2_1 is exact
/// for |q| < 2¹⁶ (Cephes' split of π/4, doubled).
const PIO2_1: f32 = 1.570_312_5;
const PIO2_2: f32 = 4.837_513e-4;
const PIO2_3: f32 = 7.549_79e-8;
/// Adding 1.5·2²³ rounds to an integer and leaves it in the low mantissa bits.
const ROUNDER: f32 = 12_582_912.0;

/// sin r ≈ r + r z (S₀ z² + S₁ z + S₂), z = r².
const SIN: [f32; 3] = [-1.951_529_6e-4, 8.332_161e-3, -1.666_665_5e-1];
/// cos r ≈ 1 − z/2 + z² (C₀ z² + C₁ z + C₂).
const COS: [f32; 3] = [2.443_315_7e-5, -1.388_731_6e-3, 4.166_664_6e-2];

#[cfg(test)]
mod tests {
    use netobs_dynamics::Scalar;

    use super::*;

    fn sin_cos(x: f32) -> (f32, f32) {
        let (s, c) = Lanes32::constant(f64::from(x)).sin_cos();
        (s.0[0], c.0[0])
    }

    /// Against f64 libm at the same f32 argument: within 2 ulp of 1 (2.4e-7)
    /// absolute over ±10⁴, the range where the three-part reduction is exact enough.
    #[test]
    fn sin_cos_match_libm() {
        let mut worst: f64 = 0.0;
        let mut x = -10_000.0f32;
        while x < 10_000.0 {
            let (s, c) = sin_cos(x);
            let xd = f64::from(x);
            worst = worst
                .max((f64::from(s) - xd.sin()).abs())
                .max((f64::from(c) - xd.cos()).abs());
            x += 0.011_7 + x.abs() * 1e-6;
        }
        assert!(worst < 2.0 * f64::from(f32::EPSILON), "worst absolute error {worst:e}");
        for x in [1e-30f32, 1e-4, 0.3, 1.0, 2.0, 3.0, 10.0, -7.5] {
            let (s, _) = sin_cos(x);
            let want = f64::from(x).sin();
            let rel = (f64::from(s) - want).abs() / want.abs();
            assert!(rel < 3.0 * f64::from(f32::EPSILON), "sin({x}) = {s}, libm {want}");
        }
        assert_eq!(sin_cos(0.0), (0.0, 1.0));
    }

    #[test]
    fn non_finite_inputs_stay_non_finite() {
        for x in [f32::NAN, f32::INFINITY, f32::NEG_INFINITY] {
            let (s, c) = sin_cos(x);
            assert!(!s.is_finite() && !c.is_finite());
        }
    }

    #[test]
    fn lanes_are_elementwise() {
        let a = Lanes32(std::array::from_fn(|i| i as f32 * 0.7 - 3.0));
        let (s, c) = a.sin_cos();
        for l in 0..LANES32 {
            assert_eq!((s.0[l], c.0[l]), sin_cos(a.0[l]), "lane {l}");
        }
        assert_eq!((a * Lanes32::constant(2.0) - a).0, a.0);
        assert_eq!(a.scale(0.5).0[2], a.0[2] * 0.5);
    }
}
