//! Taylor-mode forward automatic differentiation.
//!
//! A [`Jet`] is a truncated Taylor series u(t) = Σ_{k=0}^{d} u_k t^k whose coefficients
//! are first-order dual numbers u_k = v_k + Σ_i g_{k,i} ε_i with ε_i ε_j = 0: an element
//! of R[t]/(t^{d+1}) ⊗ R[ε_1, …, ε_n]/(ε_i ε_j). Every operation is exact in that
//! algebra, so a vector field evaluated on jets yields exact Taylor coefficients in t
//! and their exact gradients with respect to the n seeded variables.
//!
//! [`Scalar`] requires `Copy`, while d and n are only known at run time, so a jet is a
//! handle: either a plain constant, or an index into a [`Tape`] that stores its
//! coefficient block. Block layout: entry `k · (n + 1) + c` is the value (c = 0) or the
//! gradient entry c − 1 of the coefficient of t^k.

use std::fmt;
use std::ops::{Add, AddAssign, Div, Mul, MulAssign, Neg, Sub, SubAssign};
use std::sync::{Mutex, MutexGuard, PoisonError};

use netobs_dynamics::Scalar;

/// Storage for the coefficient blocks of the jets of one evaluation.
///
/// Only coefficients 0..=`active` (see [`Tape::clear`]) are computed; higher ones stay
/// zero. Clearing needs `&mut self`, so no jet can outlive the blocks it points to.
pub struct Tape {
    degree: usize,
    vars: usize,
    inner: Mutex<Inner>,
}

struct Inner {
    data: Vec<f64>,
    active: usize,
}

impl fmt::Debug for Tape {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Tape")
            .field("degree", &self.degree)
            .field("vars", &self.vars)
            .field("jets", &(self.lock().data.len() / self.block_len()))
            .finish()
    }
}

impl Tape {
    /// A tape for series of degree `degree` carrying gradients of `vars` entries.
    pub fn new(degree: usize, vars: usize) -> Self {
        Tape {
            degree,
            vars,
            inner: Mutex::new(Inner {
                data: Vec::new(),
                active: degree,
            }),
        }
    }

    /// Length of one coefficient block, (degree + 1)(vars + 1).
    pub fn block_len(&self) -> usize {
        (self.degree + 1) * (self.vars + 1)
    }

    /// Drops every jet and computes only coefficients 0..=`active` from now on.
    pub fn clear(&mut self, active: usize) {
        assert!(active <= self.degree, "active degree above the tape's degree");
        let inner = self.inner.get_mut().unwrap_or_else(PoisonError::into_inner);
        inner.data.clear();
        inner.active = active;
    }

    /// A jet with the coefficient block `block` (length [`Tape::block_len`]).
    pub fn jet(&self, block: &[f64]) -> Jet<'_> {
        assert_eq!(block.len(), self.block_len(), "wrong coefficient block length");
        self.record(|_, out| out.copy_from_slice(block))
    }

    /// Writes the coefficient block of `u` into `out` (length [`Tape::block_len`]).
    pub fn read(&self, u: Jet<'_>, out: &mut [f64]) {
        assert_eq!(out.len(), self.block_len(), "wrong coefficient block length");
        match u.0 {
            Repr::Const(c) => {
                out.fill(0.0);
                out[0] = c;
            }
            Repr::Series { tape, id } => {
                self.check_same(tape);
                let len = self.block_len();
                out.copy_from_slice(&self.lock().data[id * len..(id + 1) * len]);
            }
        }
    }

    fn lock(&self) -> MutexGuard<'_, Inner> {
        self.inner.lock().unwrap_or_else(PoisonError::into_inner)
    }

    fn check_same(&self, other: &Tape) {
        assert!(std::ptr::eq(self, other), "jets from different tapes mixed");
    }

    /// Appends a zeroed block, lets `op` fill it from the earlier blocks, returns its jet.
    fn record(&self, op: impl FnOnce(&Blocks<'_>, &mut [f64])) -> Jet<'_> {
        let len = self.block_len();
        let mut inner = self.lock();
        let Inner { data, active } = &mut *inner;
        let start = data.len();
        data.resize(start + len, 0.0);
        let (old, out) = data.split_at_mut(start);
        let blocks = Blocks {
            data: old,
            len,
            w: self.vars + 1,
            used: (*active + 1) * (self.vars + 1),
        };
        op(&blocks, out);
        Jet(Repr::Series {
            tape: self,
            id: start / len,
        })
    }

    /// a · u + b (b added to the value of the constant term).
    fn affine(&self, u: usize, a: f64, b: f64) -> Jet<'_> {
        self.record(|bl, out| {
            let src = bl.get(u);
            for (o, s) in out[..bl.used].iter_mut().zip(&src[..bl.used]) {
                *o = a * s;
            }
            out[0] += b;
        })
    }

    /// u + c (c added to the value of the constant term).
    fn offset(&self, u: usize, c: f64) -> Jet<'_> {
        self.record(|bl, out| {
            out[..bl.used].copy_from_slice(&bl.get(u)[..bl.used]);
            out[0] += c;
        })
    }

    /// u / c, entry by entry.
    fn divide_by(&self, u: usize, c: f64) -> Jet<'_> {
        self.record(|bl, out| {
            for (o, s) in out[..bl.used].iter_mut().zip(&bl.get(u)[..bl.used]) {
                *o = s / c;
            }
        })
    }

    /// u + v, or u − v when `subtract`.
    fn sum(&self, u: usize, v: usize, subtract: bool) -> Jet<'_> {
        self.record(|bl, out| {
            let (p, q) = (bl.get(u), bl.get(v));
            for ((o, a), b) in out[..bl.used].iter_mut().zip(p).zip(q) {
                *o = if subtract { a - b } else { a + b };
            }
        })
    }

    /// The Cauchy product (uv)_k = Σ_{i≤k} u_i v_{k−i} with dual coefficients.
    fn product(&self, u: usize, v: usize) -> Jet<'_> {
        self.record(|bl, out| {
            let (p, q) = (bl.get(u), bl.get(v));
            let w = bl.w;
            for k in 0..bl.used / w {
                let o = &mut out[k * w..(k + 1) * w];
                for i in 0..=k {
                    dual_mul_add(o, &p[i * w..(i + 1) * w], &q[(k - i) * w..(k - i + 1) * w], 1.0);
                }
            }
        })
    }

    /// q = u / v from q_k = (u_k − Σ_{1≤i≤k} v_i q_{k−i}) / v_0.
    fn quotient(&self, u: usize, v: usize) -> Jet<'_> {
        self.record(|bl, out| {
            let (p, q) = (bl.get(u), bl.get(v));
            let w = bl.w;
            let v0 = &q[..w];
            for k in 0..bl.used / w {
                let (done, rest) = out.split_at_mut(k * w);
                let cur = &mut rest[..w];
                cur.copy_from_slice(&p[k * w..(k + 1) * w]);
                for i in 1..=k {
                    let qi = &q[i * w..(i + 1) * w];
                    dual_mul_add(cur, qi, &done[(k - i) * w..(k - i + 1) * w], -1.0);
                }
                let value = cur[0] / v0[0];
                for c in 1..w {
                    cur[c] = (cur[c] - value * v0[c]) / v0[0];
                }
                cur[0] = value;
            }
        })
    }

    /// sin u (or cos u when `cosine`) from the coupled recurrences
    /// s_k = (1/k) Σ_{j=1}^{k} j u_j c_{k−j}, c_k = −(1/k) Σ_{j=1}^{k} j u_j s_{k−j}.
    fn sin_cos(&self, u: usize, cosine: bool) -> Jet<'_> {
        self.record(|bl, out| {
            let p = bl.get(u);
            let w = bl.w;
            let mut other = vec![0.0; bl.used];
            let (s, c) = if cosine {
                (&mut other[..], &mut out[..bl.used])
            } else {
                (&mut out[..bl.used], &mut other[..])
            };
            let (s0, c0) = p[0].sin_cos();
            s[0] = s0;
            c[0] = c0;
            for i in 1..w {
                s[i] = c0 * p[i];
                c[i] = -s0 * p[i];
            }
            for k in 1..bl.used / w {
                let (s_done, s_rest) = s.split_at_mut(k * w);
                let (c_done, c_rest) = c.split_at_mut(k * w);
                let (sk, ck) = (&mut s_rest[..w], &mut c_rest[..w]);
                for j in 1..=k {
                    let uj = &p[j * w..(j + 1) * w];
                    let lag = (k - j) * w..(k - j + 1) * w;
                    let weight = j as f64 / k as f64;
                    dual_mul_add(sk, uj, &c_done[lag.clone()], weight);
                    dual_mul_add(ck, uj, &s_done[lag], -weight);
                }
            }
        })
    }
}

/// The blocks recorded before the one being written.
struct Blocks<'a> {
    data: &'a [f64],
    len: usize,
    /// Entries per coefficient, n + 1.
    w: usize,
    /// Entries of a block that are computed, (active + 1)(n + 1).
    used: usize,
}

impl Blocks<'_> {
    fn get(&self, id: usize) -> &[f64] {
        &self.data[id * self.len..(id + 1) * self.len]
    }
}

/// o += a · (p q) for dual numbers p, q (value first, then the gradient).
#[inline]
fn dual_mul_add(o: &mut [f64], p: &[f64], q: &[f64], a: f64) {
    let (p0, q0) = (p[0], q[0]);
    o[0] += a * (p0 * q0);
    for c in 1..o.len() {
        o[c] += a * (p0 * q[c] + p[c] * q0);
    }
}

/// A truncated Taylor series with dual-number coefficients; see the module docs.
#[derive(Clone, Copy, Debug)]
pub struct Jet<'t>(Repr<'t>);

#[derive(Clone, Copy, Debug)]
enum Repr<'t> {
    Const(f64),
    Series { tape: &'t Tape, id: usize },
}

impl Add for Jet<'_> {
    type Output = Self;
    fn add(self, rhs: Self) -> Self {
        match (self.0, rhs.0) {
            (Repr::Series { tape, id: a }, Repr::Series { tape: t, id: b }) => {
                tape.check_same(t);
                tape.sum(a, b, false)
            }
            (Repr::Series { tape, id }, Repr::Const(c)) | (Repr::Const(c), Repr::Series { tape, id }) => {
                tape.offset(id, c)
            }
            (Repr::Const(a), Repr::Const(b)) => Jet(Repr::Const(a + b)),
        }
    }
}

impl Sub for Jet<'_> {
    type Output = Self;
    fn sub(self, rhs: Self) -> Self {
        match (self.0, rhs.0) {
            (Repr::Series { tape, id: a }, Repr::Series { tape: t, id: b }) => {
                tape.check_same(t);
                tape.sum(a, b, true)
            }
            (Repr::Series { tape, id }, Repr::Const(c)) => tape.offset(id, -c),
            (Repr::Const(c), Repr::Series { tape, id }) => tape.affine(id, -1.0, c),
            (Repr::Const(a), Repr::Const(b)) => Jet(Repr::Const(a - b)),
        }
    }
}

impl Mul for Jet<'_> {
    type Output = Self;
    fn mul(self, rhs: Self) -> Self {
        match (self.0, rhs.0) {
            (Repr::Series { tape, id: a }, Repr::Series { tape: t, id: b }) => {
                tape.check_same(t);
                tape.product(a, b)
            }
            (Repr::Series { tape, id }, Repr::Const(c)) | (Repr::Const(c), Repr::Series { tape, id }) => {
                tape.affine(id, c, 0.0)
            }
            (Repr::Const(a), Repr::Const(b)) => Jet(Repr::Const(a * b)),
        }
    }
}

impl Div for Jet<'_> {
    type Output = Self;
    fn div(self, rhs: Self) -> Self {
        match (self.0, rhs.0) {
            (Repr::Series { tape, id: a }, Repr::Series { tape: t, id: b }) => {
                tape.check_same(t);
                tape.quotient(a, b)
            }
            (Repr::Series { tape, id }, Repr::Const(c)) => tape.divide_by(id, c),
            (Repr::Const(c), Repr::Series { tape, .. }) => {
                let mut block = vec![0.0; tape.block_len()];
                block[0] = c;
                tape.jet(&block) / rhs
            }
            (Repr::Const(a), Repr::Const(b)) => Jet(Repr::Const(a / b)),
        }
    }
}

impl Neg for Jet<'_> {
    type Output = Self;
    fn neg(self) -> Self {
        match self.0 {
            Repr::Const(c) => Jet(Repr::Const(-c)),
            Repr::Series { tape, id } => tape.affine(id, -1.0, 0.0),
        }
    }
}

impl AddAssign for Jet<'_> {
    fn add_assign(&mut self, rhs: Self) {
        *self = *self + rhs;
    }
}

impl SubAssign for Jet<'_> {
    fn sub_assign(&mut self, rhs: Self) {
        *self = *self - rhs;
    }
}

impl MulAssign for Jet<'_> {
    fn mul_assign(&mut self, rhs: Self) {
        *self = *self * rhs;
    }
}

impl Scalar for Jet<'_> {
    fn constant(c: f64) -> Self {
        Jet(Repr::Const(c))
    }

    fn sin(self) -> Self {
        match self.0 {
            Repr::Const(c) => Jet(Repr::Const(c.sin())),
            Repr::Series { tape, id } => tape.sin_cos(id, false),
        }
    }

    fn cos(self) -> Self {
        match self.0 {
            Repr::Const(c) => Jet(Repr::Const(c.cos())),
            Repr::Series { tape, id } => tape.sin_cos(id, true),
        }
    }

    /// sign(u_0) · u, with sign(0) = 0: exact wherever the constant term is non-zero.
    fn abs(self) -> Self {
        match self.0 {
            Repr::Const(c) => Jet(Repr::Const(c.abs())),
            Repr::Series { tape, id } => {
                let v = tape.lock().data[id * tape.block_len()];
                let sign = if v > 0.0 {
                    1.0
                } else if v < 0.0 {
                    -1.0
                } else {
                    0.0
                };
                tape.affine(id, sign, 0.0)
            }
        }
    }

    fn scale(self, c: f64) -> Self {
        match self.0 {
            Repr::Const(v) => Jet(Repr::Const(c * v)),
            Repr::Series { tape, id } => tape.affine(id, c, 0.0),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The block of t ↦ a + b t + ε (gradient 1 on variable 0), degree 4, one variable.
    fn line(tape: &Tape, a: f64, b: f64) -> Jet<'_> {
        let mut block = vec![0.0; tape.block_len()];
        block[0] = a;
        block[1] = 1.0;
        block[2] = b;
        tape.jet(&block)
    }

    fn values(tape: &Tape, u: Jet<'_>) -> Vec<f64> {
        let mut out = vec![0.0; tape.block_len()];
        tape.read(u, &mut out);
        out.chunks(2).map(|c| c[0]).collect()
    }

    fn gradients(tape: &Tape, u: Jet<'_>) -> Vec<f64> {
        let mut out = vec![0.0; tape.block_len()];
        tape.read(u, &mut out);
        out.chunks(2).map(|c| c[1]).collect()
    }

    fn close(a: &[f64], b: &[f64]) {
        for (x, y) in a.iter().zip(b) {
            assert!((x - y).abs() < 1e-14, "{a:?} vs {b:?}");
        }
    }

    #[test]
    fn sine_and_cosine_series_of_a_line() {
        // sin(t) = t − t³/6, cos(t) = 1 − t²/2 + t⁴/24; d/da sin(a + t) = cos(a + t).
        let tape = Tape::new(4, 1);
        let t = line(&tape, 0.0, 1.0);
        close(&values(&tape, t.sin()), &[0.0, 1.0, 0.0, -1.0 / 6.0, 0.0]);
        close(&values(&tape, t.cos()), &[1.0, 0.0, -0.5, 0.0, 1.0 / 24.0]);
        close(&gradients(&tape, t.sin()), &values(&tape, t.cos()));
        close(&gradients(&tape, t.cos()), &values(&tape, -t.sin()));
    }

    #[test]
    fn quotient_and_product_series() {
        // 1 / (1 − t) = Σ t^k; its gradient in a at a = 1 is −1/(a − t)² = −Σ (k + 1) t^k.
        let tape = Tape::new(4, 1);
        let u = line(&tape, 1.0, -1.0);
        let q = Jet::constant(1.0) / u;
        close(&values(&tape, q), &[1.0; 5]);
        close(&gradients(&tape, q), &[-1.0, -2.0, -3.0, -4.0, -5.0]);
        close(&values(&tape, q * u), &[1.0, 0.0, 0.0, 0.0, 0.0]);
        close(&gradients(&tape, q * u), &[0.0; 5]);
        let sq = u.square();
        close(&values(&tape, sq), &[1.0, -2.0, 1.0, 0.0, 0.0]);
        close(&gradients(&tape, sq), &[2.0, -2.0, 0.0, 0.0, 0.0]);
        close(&values(&tape, sq / u - u), &[0.0; 5]);
    }

    #[test]
    fn only_active_coefficients_are_computed_and_abs_follows_the_sign() {
        let mut tape = Tape::new(4, 1);
        tape.clear(1);
        let u = line(&tape, -2.0, 3.0);
        close(&values(&tape, u * u), &[4.0, -12.0, 0.0, 0.0, 0.0]);
        close(&values(&tape, u.abs()), &[2.0, -3.0, 0.0, 0.0, 0.0]);
        close(&gradients(&tape, u.abs()), &[-1.0, 0.0, 0.0, 0.0, 0.0]);
        close(&values(&tape, (u - u).abs()), &[0.0; 5]);
    }
}
