//! The number type a vector field is written over.
//!
//! Every model implements `f` once, generic over [`Scalar`], so the same code runs in
//! `f64` (truth simulation), in a batch-of-particles lane type (the filter) and in
//! Taylor/dual numbers (the observability measures, which need derivatives of `f`).

use std::fmt::Debug;
use std::ops::{Add, AddAssign, Div, Mul, MulAssign, Neg, Sub, SubAssign};

/// A field-like number type with the elementary functions the models use.
pub trait Scalar:
    Copy
    + Debug
    + Send
    + Sync
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + AddAssign
    + SubAssign
    + MulAssign
{
    /// The constant `c` (zero derivative part, every lane equal).
    fn constant(c: f64) -> Self;
    fn sin(self) -> Self;
    fn cos(self) -> Self;
    /// `|x|`; its derivative is `sign(x)` (taken as 0 at 0).
    fn abs(self) -> Self;
    fn exp(self) -> Self;
    /// The natural logarithm.
    fn ln(self) -> Self;
    fn sqrt(self) -> Self;
    fn tanh(self) -> Self;
    /// `tan x = sin x / cos x`; lane types whose sin/cos are their own override it.
    fn tan(self) -> Self {
        self.sin() / self.cos()
    }
    /// `x^r` for a real exponent (NaN for x < 0 unless r is an integer, as libm).
    fn powf(self, r: f64) -> Self;
    /// The smaller of the two; NaN if either is NaN (a diverged particle stays
    /// diverged). Its derivative is the chosen argument's.
    fn min(self, other: Self) -> Self;
    /// The larger of the two; NaN if either is NaN.
    fn max(self, other: Self) -> Self;
    /// `c · x`; types whose multiplication is costly override this.
    fn scale(self, c: f64) -> Self {
        Self::constant(c) * self
    }
    /// `x²`.
    fn square(self) -> Self {
        self * self
    }
}

impl Scalar for f64 {
    #[inline(always)]
    fn constant(c: f64) -> Self {
        c
    }
    #[inline(always)]
    fn sin(self) -> Self {
        f64::sin(self)
    }
    #[inline(always)]
    fn cos(self) -> Self {
        f64::cos(self)
    }
    #[inline(always)]
    fn abs(self) -> Self {
        f64::abs(self)
    }
    #[inline(always)]
    fn exp(self) -> Self {
        f64::exp(self)
    }
    #[inline(always)]
    fn ln(self) -> Self {
        f64::ln(self)
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        f64::sqrt(self)
    }
    #[inline(always)]
    fn tanh(self) -> Self {
        f64::tanh(self)
    }
    #[inline(always)]
    fn tan(self) -> Self {
        f64::tan(self)
    }
    #[inline(always)]
    fn powf(self, r: f64) -> Self {
        f64::powf(self, r)
    }
    #[inline(always)]
    fn min(self, other: Self) -> Self {
        nan_min(self, other)
    }
    #[inline(always)]
    fn max(self, other: Self) -> Self {
        nan_max(self, other)
    }
    #[inline(always)]
    fn scale(self, c: f64) -> Self {
        c * self
    }
}

/// `min` that propagates NaN (`f64::min` returns the other argument).
#[inline(always)]
pub fn nan_min<T: PartialOrd + Add<Output = T> + Copy>(a: T, b: T) -> T {
    if a <= b {
        a
    } else if b < a {
        b
    } else {
        a + b
    }
}

/// `max` that propagates NaN (`f64::max` returns the other argument).
#[inline(always)]
pub fn nan_max<T: PartialOrd + Add<Output = T> + Copy>(a: T, b: T) -> T {
    if a >= b {
        a
    } else if b > a {
        b
    } else {
        a + b
    }
}
