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
    fn scale(self, c: f64) -> Self {
        c * self
    }
}
