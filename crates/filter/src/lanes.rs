//! [`Lanes`]: a batch of particles as one [`Scalar`], so the model's generic `f`
//! evaluates `LANES` particles at once and the compiler vectorises every operation.
//!
//! sin and cos use Cody–Waite reduction by π/2 and the Cephes minimax polynomials
//! on [−π/4, π/4], written branch-free (quadrant selection by bit masks) so the
//! lane loops vectorise; accuracy is within a few ulp of libm (tested).

use std::ops::{Add, AddAssign, Div, DivAssign, Mul, MulAssign, Neg, Sub, SubAssign};

use netobs_dynamics::Scalar;

/// Particles per f64 batch (one AVX-512 register).
pub const LANES: usize = 8;
/// Particles per f32 batch (one AVX-512 register).
pub const LANES32: usize = 16;

/// A lane type: `$width` values of one state variable, one per particle, with
/// lane-wise arithmetic and the [`Scalar`] functions (sin from the type's own
/// `sine`, cos from its `sin_cos`).
macro_rules! lane_type {
    ($(#[$doc:meta])* $name:ident, $elem:ty, $width:expr) => {
        $(#[$doc])*
        ///
        /// Aligned to 64 bytes (a cache line): the filter's batch buffers are
        /// `Vec`s of lanes, and a batch that straddles two lines makes each load
        /// and store split, and a store reloaded at once misses forwarding.
        #[derive(Debug, Clone, Copy, PartialEq)]
        #[repr(align(64))]
        pub struct $name(pub [$elem; $width]);

        lane_type!(@op $name, Add, add, AddAssign, add_assign, +=);
        lane_type!(@op $name, Sub, sub, SubAssign, sub_assign, -=);
        lane_type!(@op $name, Mul, mul, MulAssign, mul_assign, *=);
        lane_type!(@op $name, Div, div, DivAssign, div_assign, /=);

        impl Neg for $name {
            type Output = $name;
            #[inline(always)]
            fn neg(self) -> $name {
                self.map(|v| -v)
            }
        }

        impl $name {
            #[inline(always)]
            fn map(self, f: impl Fn($elem) -> $elem) -> $name {
                let mut r = self.0;
                for v in &mut r {
                    *v = f(*v);
                }
                $name(r)
            }

            #[inline(always)]
            fn zip(self, o: $name, f: impl Fn($elem, $elem) -> $elem) -> $name {
                let mut r = self.0;
                for (v, w) in r.iter_mut().zip(o.0) {
                    *v = f(*v, w);
                }
                $name(r)
            }
        }

        impl Scalar for $name {
            #[inline(always)]
            fn constant(c: f64) -> Self {
                $name([c as $elem; $width])
            }
            #[inline(always)]
            fn sin(self) -> Self {
                self.sine()
            }
            #[inline(always)]
            fn cos(self) -> Self {
                self.sin_cos().1
            }
            #[inline(always)]
            fn abs(self) -> Self {
                self.map(<$elem>::abs)
            }
            #[inline(always)]
            fn exp(self) -> Self {
                self.map(<$elem>::exp)
            }
            #[inline(always)]
            fn ln(self) -> Self {
                self.map(<$elem>::ln)
            }
            #[inline(always)]
            fn sqrt(self) -> Self {
                self.map(<$elem>::sqrt)
            }
            #[inline(always)]
            fn tanh(self) -> Self {
                self.map(<$elem>::tanh)
            }
            #[inline(always)]
            fn tan(self) -> Self {
                self.map(<$elem>::tan)
            }
            #[inline(always)]
            fn powf(self, r: f64) -> Self {
                let r = r as $elem;
                self.map(|v| v.powf(r))
            }
            #[inline(always)]
            fn min(self, o: Self) -> Self {
                self.zip(o, netobs_dynamics::nan_min)
            }
            #[inline(always)]
            fn max(self, o: Self) -> Self {
                self.zip(o, netobs_dynamics::nan_max)
            }
            #[inline(always)]
            fn scale(self, c: f64) -> Self {
                let c = c as $elem;
                self.map(|v| c * v)
            }
        }
    };
    (@op $name:ident, $tr:ident, $f:ident, $tra:ident, $fa:ident, $opa:tt) => {
        impl $tr for $name {
            type Output = $name;
            #[inline(always)]
            fn $f(mut self, o: $name) -> $name {
                self $opa o;
                self
            }
        }
        impl $tra for $name {
            #[inline(always)]
            fn $fa(&mut self, o: $name) {
                for i in 0..self.0.len() {
                    self.0[i] $opa o.0[i];
                }
            }
        }
    };
}

lane_type!(
    /// `LANES` f64 values of one state variable, one per particle.
    Lanes, f64, LANES
);
lane_type!(
    /// `LANES32` f32 values of one state variable, one per particle (`--precision f32`;
    /// its sin/cos live in `lanes32.rs`).
    Lanes32, f32, LANES32
);

/// `sin_cos` of a lane type, and `$array_fn`, the same for an array of any
/// width (so callers can interleave several batches' independent chains): the
/// quadrant q = round(x · 2/π) (`$shifted` is x · 2/π + `ROUNDER`), Cody–Waite
/// reduction r = x − q · π/2 in three parts (`$reduced`), the polynomials
/// `(sin, cos)` of r ∈ [−π/4, π/4] with z = r², then the quadrant's swap and
/// signs by bit masks (`$rotate_fn`, also used on its own).
/// Branch-free, one loop per stage: the shape the auto-vectoriser turns into
/// full-width SIMD. `ROUNDER` is the calling module's constant for the element
/// type; `$shifted` and `$reduced` bring their own.
macro_rules! lane_sin_cos {
    ($(#[$doc:meta])* $name:ident, $array_fn:ident, $rotate_fn:ident, $elem:ty, $bits:ty,
     |$x:ident| $shifted:expr, |$xr:ident, $q:ident| $reduced:expr,
     |$r:ident, $z:ident| $sin_cos:expr) => {
        impl $name {
            $(#[$doc])*
            #[inline(always)]
            pub fn sin_cos(self) -> ($name, $name) {
                let (sin, cos) = $array_fn(self.0);
                ($name(sin), $name(cos))
            }
        }

        #[doc = concat!("(sin, cos) of every element, as [`", stringify!($name), "::sin_cos`].")]
        #[inline(always)]
        pub(crate) fn $array_fn<const W: usize>(x: [$elem; W]) -> ([$elem; W], [$elem; W]) {
            let mut quadrant: [$bits; W] = [0; W];
            let mut r: [$elem; W] = [0.0; W];
            for l in 0..W {
                let shifted = {
                    let $x = x[l];
                    $shifted
                };
                quadrant[l] = shifted.to_bits();
                let ($xr, $q) = (x[l], shifted - ROUNDER);
                r[l] = $reduced;
            }
            let mut s: [$elem; W] = [0.0; W];
            let mut c: [$elem; W] = [0.0; W];
            for l in 0..W {
                let $r = r[l];
                let $z = $r * $r;
                (s[l], c[l]) = $sin_cos;
            }
            let mut sin: [$elem; W] = [0.0; W];
            let mut cos: [$elem; W] = [0.0; W];
            for l in 0..W {
                (sin[l], cos[l]) = $rotate_fn(quadrant[l], s[l], c[l]);
            }
            (sin, cos)
        }

        /// (sin, cos) of r + q · π/2 from (sin r, cos r) and the low two bits of
        /// `quadrant` (q mod 4): a swap and signs by bit masks.
        #[inline(always)]
        pub(crate) fn $rotate_fn(quadrant: $bits, sin_r: $elem, cos_r: $elem) -> ($elem, $elem) {
            let sign_shift = <$bits>::BITS - 2;
            let swap = (0 as $bits).wrapping_sub(quadrant & 1);
            let (sb, cb) = (sin_r.to_bits(), cos_r.to_bits());
            let sin_sign = (quadrant & 2) << sign_shift;
            let cos_sign = (quadrant.wrapping_add(1) & 2) << sign_shift;
            (
                <$elem>::from_bits(((sb & !swap) | (cb & swap)) ^ sin_sign),
                <$elem>::from_bits(((cb & !swap) | (sb & swap)) ^ cos_sign),
            )
        }
    };
}
pub(crate) use lane_sin_cos;

lane_sin_cos!(
    /// (sin, cos) of every lane for |x| < 2⁵⁰; non-finite lanes give non-finite
    /// results.
    Lanes, sin_cos_f64, rotate_f64, f64, u64,
    |x| x * FRAC_2_PI + ROUNDER,
    |x, q| ((x - q * PIO2_1) - q * PIO2_2) - q * PIO2_3,
    |r, z| (r + r * z * horner(z, &SIN), 1.0 - 0.5 * z + z * z * horner(z, &COS))
);

impl Lanes {
    /// sin of every lane: the first half of [`Lanes::sin_cos`].
    #[inline(always)]
    pub fn sine(self) -> Lanes {
        self.sin_cos().0
    }
}

const FRAC_2_PI: f64 = std::f64::consts::FRAC_2_PI;
/// π/2 split into three parts whose first two have 33 significant bits (fdlibm).
const PIO2_1: f64 = 1.570_796_326_734_125_6;
const PIO2_2: f64 = 6.077_100_506_303_966e-11;
const PIO2_3: f64 = 2.022_266_248_795_950_6e-21;
/// Adding 1.5·2⁵² rounds to an integer and leaves it in the low mantissa bits.
const ROUNDER: f64 = 6_755_399_441_055_744.0;

const SIN: [f64; 6] = [
    1.589_623_015_765_465_7e-10,
    -2.505_074_776_285_780_7e-8,
    2.755_731_362_138_572_4e-6,
    -1.984_126_982_958_954e-4,
    8.333_333_333_322_118e-3,
    -1.666_666_666_666_663e-1,
];
const COS: [f64; 6] = [
    -1.135_853_652_138_768_2e-11,
    2.087_570_084_197_473e-9,
    -2.755_731_417_929_674e-7,
    2.480_158_728_885_170_5e-5,
    -1.388_888_888_887_305_6e-3,
    4.166_666_666_666_659_3e-2,
];

#[inline(always)]
fn horner(z: f64, c: &[f64; 6]) -> f64 {
    ((((c[0] * z + c[1]) * z + c[2]) * z + c[3]) * z + c[4]) * z + c[5]
}

const LN2_HI: f64 = 6.931_471_803_691_238e-1;
const LN2_LO: f64 = 1.908_214_929_270_587_7e-10;

/// eˣ for x ≤ 0, branch-free: x = k ln 2 + r with |r| ≤ ln2/2, e^r by its degree-13
/// Taylor polynomial (truncation < 1e-17), then 2^k from the exponent bits.
/// Results below 2⁻¹⁰²² (x < −708) are flushed to 0; x = −∞ gives 0.
#[inline(always)]
pub fn exp_nonpositive(x: f64) -> f64 {
    let clamped = x.max(-745.0);
    let shifted = clamped * std::f64::consts::LOG2_E + ROUNDER;
    let k = shifted - ROUNDER;
    let r = (clamped - k * LN2_HI) - k * LN2_LO;
    let mut p = 1.0 / 6_227_020_800.0;
    for d in (1..13).rev() {
        p = p * r + 1.0 / FACTORIALS[d];
    }
    p = p * r + 1.0;
    // k ≥ −1075 here; biased exponent k + 1023 (wrapped arithmetic on the bits).
    let scale = f64::from_bits((shifted.to_bits().wrapping_add(1023)) << 52);
    if clamped < -708.0 { 0.0 } else { p * scale }
}

/// d! for d = 0..12.
const FACTORIALS: [f64; 13] = [
    1.0,
    1.0,
    2.0,
    6.0,
    24.0,
    120.0,
    720.0,
    5040.0,
    40320.0,
    362_880.0,
    3_628_800.0,
    39_916_800.0,
    479_001_600.0,
];

/// Σ aᵢ bᵢ with `LANES` interleaved partial sums (vectorisable, and a fixed
/// order, so the same bits on every machine and thread count).
/// `b` may be f32 (the particles at `--precision f32`); its values are widened.
#[inline(always)]
pub fn dot<E: Copy + Into<f64>>(a: &[f64], b: &[E]) -> f64 {
    dot_finish(a, b, dot_partial_sums(a, b))
}

/// [`dot`]'s `LANES` partial sums: lane l sums aᵢ bᵢ over the whole chunks'
/// i ≡ l (mod `LANES`), in chunk order.
#[inline(always)]
pub(crate) fn dot_partial_sums<E: Copy + Into<f64>>(a: &[f64], b: &[E]) -> [f64; LANES] {
    let mut acc = [0.0; LANES];
    for (xa, xb) in a.chunks_exact(LANES).zip(b.chunks_exact(LANES)) {
        for l in 0..LANES {
            acc[l] += xa[l] * xb[l].into();
        }
    }
    acc
}

/// The end of [`dot`]: its partial sums in lane order, then the tail past the
/// whole chunks.
#[inline(always)]
pub(crate) fn dot_finish<E: Copy + Into<f64>>(a: &[f64], b: &[E], partial_sums: [f64; LANES]) -> f64 {
    let (ca, cb) = (a.chunks_exact(LANES), b.chunks_exact(LANES));
    let tail: f64 = ca
        .remainder()
        .iter()
        .zip(cb.remainder())
        .map(|(&x, &y)| x * y.into())
        .sum();
    partial_sums.iter().sum::<f64>() + tail
}

/// Σ aᵢ, in the same fixed interleaved order as [`dot`].
#[inline(always)]
pub fn sum<E: Copy + Into<f64>>(a: &[E]) -> f64 {
    let mut acc = [0.0; LANES];
    let chunks = a.chunks_exact(LANES);
    let tail: f64 = chunks.remainder().iter().map(|&x| x.into()).sum();
    for x in chunks {
        for l in 0..LANES {
            acc[l] += x[l].into();
        }
    }
    acc.iter().sum::<f64>() + tail
}

/// The largest value, NaNs ignored as by [`f64::max`] (−∞ for an empty or
/// all-NaN slice), with `LANES` interleaved running maxima so it vectorises.
/// The maximum of a set does not depend on the order it is taken in, so this is
/// the same value a sequential fold gives (up to the sign of a zero maximum).
#[inline(always)]
pub fn max(a: &[f64]) -> f64 {
    let mut acc = [f64::NEG_INFINITY; LANES];
    let chunks = a.chunks_exact(LANES);
    let tail = chunks.remainder().iter().copied().fold(f64::NEG_INFINITY, f64::max);
    for x in chunks {
        for l in 0..LANES {
            acc[l] = acc[l].max(x[l]);
        }
    }
    acc.iter().copied().fold(tail, f64::max)
}

/// Whether every value is finite, without an early exit (so it vectorises).
#[inline(always)]
pub fn all_finite(a: &[f64]) -> bool {
    const EXPONENT: u64 = 0x7ff0_0000_0000_0000;
    a.iter()
        .fold(0u64, |bad, x| bad | u64::from(x.to_bits() & EXPONENT == EXPONENT))
        == 0
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The model-file functions of both lane types are libm's, lane by lane
    /// (tan to a few ulp: the compiler may fold the reference call at build
    /// time), and min/max propagate NaN.
    #[test]
    fn elementary_functions_are_libm_lane_by_lane() {
        let xs: [f64; 8] = [0.3, 1.7, 2.9, 0.01, 4.5, 11.0, 0.75, 123.0];
        let x = Lanes(xs);
        let x32 = Lanes32(std::array::from_fn(|l| {
            xs[l % 8] as f32 * if l < 8 { 1.0 } else { 0.5 }
        }));
        let y = Lanes(std::array::from_fn(|l| xs[7 - l]));
        let y32 = Lanes32(std::array::from_fn(|l| x32.0[15 - l]));
        for l in 0..LANES {
            let v = xs[l];
            assert_eq!(x.exp().0[l], v.exp());
            assert_eq!(x.ln().0[l], v.ln());
            assert_eq!(x.sqrt().0[l], v.sqrt());
            assert_eq!((-x).tanh().0[l], (-v).tanh());
            assert_eq!(x.powf(1.5).0[l], v.powf(1.5));
            assert!(
                (x.tan().0[l] - v.tan()).abs() <= 8.0 * f64::EPSILON * v.tan().abs().max(1.0),
                "{v}"
            );
            assert_eq!(x.min(y).0[l], v.min(xs[7 - l]));
            assert_eq!(x.max(y).0[l], v.max(xs[7 - l]));
        }
        for l in 0..LANES32 {
            let v = x32.0[l];
            assert_eq!(x32.exp().0[l], v.exp());
            assert_eq!(x32.ln().0[l], v.ln());
            assert_eq!(x32.sqrt().0[l], v.sqrt());
            assert!(((-x32).tanh().0[l] - (-v).tanh()).abs() <= 2.0 * f32::EPSILON, "{v}");
            assert_eq!(x32.powf(1.5).0[l], v.powf(1.5));
            assert!(
                (x32.tan().0[l] - v.tan()).abs() <= 4.0 * f32::EPSILON * v.tan().abs().max(1.0),
                "{v}"
            );
            assert_eq!(x32.min(y32).0[l], v.min(y32.0[l]));
        }
        let mut nan = x;
        nan.0[3] = f64::NAN;
        assert!(nan.min(y).0[3].is_nan() && y.max(nan).0[3].is_nan());
        assert_eq!(nan.min(y).0[2], xs[2].min(xs[5]));
    }

    /// One value through the lane implementation.
    fn sin_cos(x: f64) -> (f64, f64) {
        let (s, c) = Lanes::constant(x).sin_cos();
        (s.0[0], c.0[0])
    }

    fn ulps(a: f64, b: f64) -> f64 {
        (a - b).abs() / (f64::EPSILON * b.abs().max(1e-300))
    }

    #[test]
    fn sin_cos_match_libm() {
        let mut worst_abs: f64 = 0.0;
        let mut x = -700.0;
        while x < 700.0 {
            let (s, c) = sin_cos(x);
            worst_abs = worst_abs.max((s - x.sin()).abs()).max((c - x.cos()).abs());
            x += 0.000_917;
        }
        assert!(worst_abs < 4e-16, "worst absolute error {worst_abs:e}");
        for x in [1e-300, 1e-8, 0.3, 1.0, 2.0, 3.0, 10.0, -7.5] {
            let (s, _) = sin_cos(x);
            assert!(ulps(s, x.sin()) < 4.0, "sin({x}) = {s}, libm {}", x.sin());
        }
        let (s, c) = sin_cos(0.0);
        assert_eq!((s, c), (0.0, 1.0));
    }

    #[test]
    fn exp_matches_libm_on_the_non_positive_axis() {
        let mut x = 0.0;
        while x > -708.0 {
            let (e, want) = (exp_nonpositive(x), x.exp());
            assert!(
                (e - want).abs() <= 4.0 * f64::EPSILON * want,
                "exp({x}) = {e}, libm {want}"
            );
            x -= 0.0731;
        }
        assert_eq!(exp_nonpositive(0.0), 1.0);
        assert_eq!(exp_nonpositive(-800.0), 0.0);
        assert_eq!(exp_nonpositive(f64::NEG_INFINITY), 0.0);
    }

    #[test]
    fn interleaved_sums_equal_plain_sums_up_to_rounding() {
        let a: Vec<f64> = (0..37).map(|i| (i as f64 * 0.7).sin()).collect();
        let b: Vec<f64> = (0..37).map(|i| (i as f64 * 0.3).cos()).collect();
        let plain: f64 = a.iter().zip(&b).map(|(x, y)| x * y).sum();
        assert!((dot(&a, &b) - plain).abs() < 1e-14);
        assert!((sum(&a) - a.iter().sum::<f64>()).abs() < 1e-14);
    }

    #[test]
    fn max_and_all_finite_agree_with_sequential_folds() {
        for len in [0, 1, 7, 8, 9, 37, 500] {
            let mut a: Vec<f64> = (0..len).map(|i| ((i * 7919) % 97) as f64 * -0.5).collect();
            let seq = a.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            assert_eq!(max(&a).to_bits(), seq.to_bits(), "len {len}");
            assert!(all_finite(&a));
            if len > 0 {
                a[len / 2] = f64::NEG_INFINITY;
                assert!(!all_finite(&a));
                a[len / 2] = f64::NAN;
                assert!(!all_finite(&a));
                let seq = a.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                assert_eq!(max(&a).to_bits(), seq.to_bits(), "len {len} with a NaN");
            }
        }
        assert_eq!(max(&[f64::NEG_INFINITY; 20]), f64::NEG_INFINITY);
    }

    #[test]
    fn non_finite_inputs_stay_non_finite() {
        for x in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            let (s, c) = sin_cos(x);
            assert!(!s.is_finite() && !c.is_finite());
        }
    }

    /// Every lane type fills exactly one cache line and starts on one, so a
    /// `Vec` of batches never has a batch straddling two lines.
    #[test]
    fn lanes_are_one_aligned_cache_line() {
        assert_eq!((size_of::<Lanes>(), align_of::<Lanes>()), (64, 64));
        assert_eq!((size_of::<Lanes32>(), align_of::<Lanes32>()), (64, 64));
        let v: Vec<Lanes32> = (0..3).map(|i| Lanes32::constant(f64::from(i))).collect();
        assert!(v.iter().all(|b| (std::ptr::from_ref(b) as usize).is_multiple_of(64)));
    }

    #[test]
    fn lanes_are_elementwise() {
        let a = Lanes(std::array::from_fn(|i| i as f64));
        let b = Lanes::constant(2.0);
        assert_eq!((a * b - a).0, a.0);
        assert_eq!((a / b).0[4], 2.0);
        assert_eq!((-a).abs(), a);
        let (s, c) = a.sin_cos();
        for l in 0..LANES {
            assert_eq!((s.0[l], c.0[l]), sin_cos(l as f64), "lane {l}");
        }
    }
}
