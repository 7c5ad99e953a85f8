//! The floating-point precision of the particle states: [`Precision`], the run-time
//! choice, and [`Batch`], the lane type each choice compiles to.
//!
//! Only the particles, the model's `f` on them and the process noise change
//! precision; the truth, the measurements, the log-weights, the weights, the
//! estimate and the squared errors stay f64 in both.

use std::fmt::Debug;

use netobs_dynamics::Scalar;
use rand::Rng;

use crate::lanes::{LANES, LANES32, Lanes, Lanes32};
use crate::normal::{NormalLanes, NormalLanes32};

/// Precision of the particle states or ensemble members.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Precision {
    /// f64 throughout (the library's default).
    #[default]
    F64,
    /// f32 particles, twice as many per SIMD register, with f32 sin/cos and normals.
    F32,
    /// F32 where the truth stays in the range where f32 rounding is negligible
    /// beside the process noise, F64 elsewhere; [`crate::Experiment`] decides
    /// once from its truth.
    Auto,
}

impl Precision {
    pub fn name(self) -> &'static str {
        match self {
            Precision::F64 => "f64",
            Precision::F32 => "f32",
            Precision::Auto => "auto",
        }
    }
}

/// A batch of `WIDTH` particles' values of one state variable, as one [`Scalar`].
pub trait Batch: Scalar + 'static {
    /// One particle's value of one variable.
    type Elem: Copy + Debug + Send + Sync + Into<f64> + 'static;
    /// Particles per batch.
    const WIDTH: usize;
    /// The process-noise generator for this precision.
    type Normals: NormalPairs<Self>;

    /// `x` rounded to an element.
    fn elem(x: f64) -> Self::Elem;
    /// The batch at `from[..WIDTH]`.
    fn load(from: &[Self::Elem]) -> Self;
    /// Writes the batch to `to[..WIDTH]`.
    fn store(self, to: &mut [Self::Elem]);
    /// Loads the batch of particles `first..first + WIDTH` as the copies of their
    /// `ancestors` (the resampling selection; at most `WIDTH`), one batch per
    /// variable into `to`, from buffers of `stride` values per variable
    /// (`first + WIDTH` ≤ `stride`); lanes past `ancestors.len()` keep their own
    /// particle.
    fn gather(from: &[Self::Elem], stride: usize, first: usize, ancestors: &[usize], to: &mut [Self]);
    /// Writes the batch to `to[..WIDTH]`, widened to f64.
    fn store_f64(self, to: &mut [f64]);
    /// A term whose sum over a particle's variables is non-finite iff one of them
    /// is: the value itself in f64 (the state sum, which cannot overflow for any
    /// state that means anything), 0 · x (0 or NaN) in f32, where sums could.
    fn finiteness_term(self) -> Self;
}

/// A generator of standard normal batches, two per refill.
pub trait NormalPairs<B>: Clone + Debug + Send {
    /// Seeds the generator from `rng`.
    fn from_rng<R: Rng>(rng: &mut R) -> Self;
    /// Fills `out` with independent N(0, 1) draws, two batches per generator
    /// refill, in order. Panics if `out` holds an odd number of batches.
    fn fill(&mut self, out: &mut [B]);
}

macro_rules! batch {
    ($lanes:ident, $elem:ty, $width:expr, $normals:ident, |$x:ident| $finiteness_term:expr) => {
        impl Batch for $lanes {
            type Elem = $elem;
            const WIDTH: usize = $width;
            type Normals = $normals;

            #[inline(always)]
            fn elem(x: f64) -> $elem {
                x as $elem
            }
            #[inline(always)]
            fn load(from: &[$elem]) -> Self {
                $lanes(from[..$width].try_into().expect("a whole batch"))
            }
            #[inline(always)]
            fn store(self, to: &mut [$elem]) {
                to[..$width].copy_from_slice(&self.0);
            }
            #[inline(always)]
            fn gather(from: &[$elem], stride: usize, first: usize, ancestors: &[usize], to: &mut [Self]) {
                $lanes::gather_selected(from, stride, first, ancestors, to)
            }
            #[inline(always)]
            fn store_f64(self, to: &mut [f64]) {
                for (t, &x) in to[..$width].iter_mut().zip(&self.0) {
                    *t = x.into();
                }
            }
            #[inline(always)]
            fn finiteness_term(self) -> Self {
                let $x = self;
                $finiteness_term
            }
        }
    };
}

batch!(Lanes, f64, LANES, NormalLanes, |x| x);
batch!(Lanes32, f32, LANES32, NormalLanes32, |x| x.scale(0.0));
