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
                dual_div(cur, v0, 1.0);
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

    /// exp u from e_0 = exp u_0 and e_k = Σ_{j=1}^{k} (j/k) u_j e_{k−j}.
    fn exp(&self, u: usize) -> Jet<'_> {
        self.record(|bl, out| {
            let p = bl.get(u);
            let w = bl.w;
            let e0 = p[0].exp();
            out[0] = e0;
            for c in 1..w {
                out[c] = e0 * p[c];
            }
            for k in 1..bl.used / w {
                let (done, rest) = out.split_at_mut(k * w);
                let cur = &mut rest[..w];
                for j in 1..=k {
                    let weight = j as f64 / k as f64;
                    dual_mul_add(cur, &p[j * w..(j + 1) * w], &done[(k - j) * w..(k - j + 1) * w], weight);
                }
            }
        })
    }

    /// ln u from l_0 = ln u_0 and l_k = (u_k − Σ_{j=1}^{k−1} (j/k) l_j u_{k−j}) / u_0.
    fn ln(&self, u: usize) -> Jet<'_> {
        self.record(|bl, out| {
            let p = bl.get(u);
            let w = bl.w;
            let u0 = &p[..w];
            out[0] = u0[0].ln();
            for c in 1..w {
                out[c] = u0[c] / u0[0];
            }
            for k in 1..bl.used / w {
                let (done, rest) = out.split_at_mut(k * w);
                let cur = &mut rest[..w];
                cur.copy_from_slice(&p[k * w..(k + 1) * w]);
                for j in 1..k {
                    let weight = -(j as f64) / k as f64;
                    dual_mul_add(cur, &done[j * w..(j + 1) * w], &p[(k - j) * w..(k - j + 1) * w], weight);
                }
                dual_div(cur, u0, 1.0);
            }
        })
    }

    /// √u from s_0 = √u_0 and s_k = (u_k − Σ_{j=1}^{k−1} s_j s_{k−j}) / (2 s_0).
    fn sqrt(&self, u: usize) -> Jet<'_> {
        self.record(|bl, out| {
            let p = bl.get(u);
            let w = bl.w;
            let s0 = p[0].sqrt();
            out[0] = s0;
            for c in 1..w {
                out[c] = p[c] / (2.0 * s0);
            }
            for k in 1..bl.used / w {
                let (done, rest) = out.split_at_mut(k * w);
                let cur = &mut rest[..w];
                cur.copy_from_slice(&p[k * w..(k + 1) * w]);
                for j in 1..k {
                    dual_mul_add(
                        cur,
                        &done[j * w..(j + 1) * w],
                        &done[(k - j) * w..(k - j + 1) * w],
                        -1.0,
                    );
                }
                dual_div(cur, &done[..w], 2.0);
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

/// o ← o / (a · d) for dual numbers o, d.
#[inline]
fn dual_div(o: &mut [f64], d: &[f64], a: f64) {
    let d0 = a * d[0];
    let value = o[0] / d0;
    for c in 1..o.len() {
        o[c] = (o[c] - value * (a * d[c])) / d0;
    }
    o[0] = value;
}

/// A truncated Taylor series with dual-number coefficients; see the module docs.
#[derive(Clone, Copy, Debug)]
pub struct Jet<'t>(Repr<'t>);

#[derive(Clone, Copy, Debug)]
enum Repr<'t> {
    Const(f64),
    Series { tape: &'t Tape, id: usize },
}

impl Jet<'_> {
    /// The value of the constant term.
    fn value(self) -> f64 {
        match self.0 {
            Repr::Const(c) => c,
            Repr::Series { tape, id } => tape.lock().data[id * tape.block_len()],
        }
    }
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
                let v = self.value();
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

    fn exp(self) -> Self {
        match self.0 {
            Repr::Const(c) => Jet(Repr::Const(c.exp())),
            Repr::Series { tape, id } => tape.exp(id),
        }
    }

    fn ln(self) -> Self {
        match self.0 {
            Repr::Const(c) => Jet(Repr::Const(c.ln())),
            Repr::Series { tape, id } => tape.ln(id),
        }
    }

    fn sqrt(self) -> Self {
        match self.0 {
            Repr::Const(c) => Jet(Repr::Const(c.sqrt())),
            Repr::Series { tape, id } => tape.sqrt(id),
        }
    }

    /// (1 − e^{−2u}) / (1 + e^{−2u}) for u_0 ≥ 0, else (e^{2u} − 1) / (e^{2u} + 1): no overflow.
    fn tanh(self) -> Self {
        match self.0 {
            Repr::Const(c) => Jet(Repr::Const(c.tanh())),
            Repr::Series { .. } if self.value() >= 0.0 => {
                let e = self.scale(-2.0).exp();
                (Self::constant(1.0) - e) / (Self::constant(1.0) + e)
            }
            Repr::Series { .. } => {
                let e = self.scale(2.0).exp();
                (e - Self::constant(1.0)) / (e + Self::constant(1.0))
            }
        }
    }

    /// exp(r ln u), which needs u_0 > 0; for u_0 < 0 and integer r, (−1)^r exp(r ln(−u)).
    /// r = 0 gives the constant 1 and r = 1 gives u itself.
    fn powf(self, r: f64) -> Self {
        match self.0 {
            Repr::Const(c) => Jet(Repr::Const(c.powf(r))),
            Repr::Series { .. } if r == 0.0 => Self::constant(1.0),
            Repr::Series { .. } if r == 1.0 => self,
            Repr::Series { .. } if self.value() < 0.0 && r.fract() == 0.0 => {
                let sign = if r % 2.0 == 0.0 { 1.0 } else { -1.0 };
                (-self).ln().scale(r).exp().scale(sign)
            }
            Repr::Series { .. } => self.ln().scale(r).exp(),
        }
    }

    /// The argument whose constant term is smaller (ties: `self`); u + v if either is NaN.
    fn min(self, other: Self) -> Self {
        let (a, b) = (self.value(), other.value());
        if a <= b {
            self
        } else if b < a {
            other
        } else {
            self + other
        }
    }

    /// The argument whose constant term is larger (ties: `self`); u + v if either is NaN.
    fn max(self, other: Self) -> Self {
        let (a, b) = (self.value(), other.value());
        if a >= b {
            self
        } else if b > a {
            other
        } else {
            self + other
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

    /// |x − y| ≤ tol · max(1, |y|), entry by entry.
    fn near(a: &[f64], b: &[f64], tol: f64) {
        assert_eq!(a.len(), b.len());
        for (x, y) in a.iter().zip(b) {
            assert!((x - y).abs() <= tol * y.abs().max(1.0), "{a:?} vs {b:?}");
        }
    }

    /// Values and gradients of `x` and `y` agree to 1e-12.
    fn same(tape: &Tape, x: Jet<'_>, y: Jet<'_>) {
        near(&values(tape, x), &values(tape, y), 1e-12);
        near(&gradients(tape, x), &gradients(tape, y), 1e-12);
    }

    /// The gradient coefficients of f(a + b t + ε) against central differences in a of its values.
    fn gradients_match_differences(f: impl for<'t> Fn(Jet<'t>) -> Jet<'t>, a: f64, b: f64) {
        let tape = Tape::new(4, 1);
        let h = 1e-6;
        let plus = values(&tape, f(line(&tape, a + h, b)));
        let minus = values(&tape, f(line(&tape, a - h, b)));
        let diff: Vec<f64> = plus.iter().zip(&minus).map(|(p, m)| (p - m) / (2.0 * h)).collect();
        near(&gradients(&tape, f(line(&tape, a, b))), &diff, 1e-7);
    }

    /// Taylor coefficients of tanh(a + b t): b^k P_k(tanh a) / k! with P_0(T) = T and
    /// P_{k+1} = P_k'(T) (1 − T²), since tanh' = 1 − tanh².
    fn tanh_reference(a: f64, b: f64) -> Vec<f64> {
        let t = a.tanh();
        let mut p = vec![0.0, 1.0];
        let mut factorial = 1.0;
        let mut out = Vec::new();
        for k in 0..5 {
            if k > 0 {
                factorial *= k as f64;
            }
            let value = p.iter().rev().fold(0.0, |acc, c| acc * t + c);
            out.push(value * b.powi(k) / factorial);
            let dp: Vec<f64> = (1..p.len()).map(|i| i as f64 * p[i]).collect();
            p = (0..dp.len() + 2)
                .map(|i| dp.get(i).copied().unwrap_or(0.0) - if i >= 2 { dp[i - 2] } else { 0.0 })
                .collect();
        }
        out
    }

    #[test]
    fn exp_ln_and_sqrt_series_of_a_line() {
        // exp(a + bt) = e^a Σ b^k t^k / k!, ln(a + bt) = ln a + Σ_{k≥1} (−1)^{k+1} (b/a)^k t^k / k,
        // √(a + bt) = √a Σ C(1/2, k) (b/a)^k t^k.
        for (a, b) in [(1.5, -0.8), (0.4, 1.3)] {
            let tape = Tape::new(4, 1);
            let u = line(&tape, a, b);
            let (mut exp, mut ln, mut sqrt) = (vec![a.exp()], vec![a.ln()], vec![a.sqrt()]);
            let (mut factorial, mut binomial) = (1.0, 1.0);
            for k in 1..5 {
                factorial *= k as f64;
                binomial *= (0.5 - (k - 1) as f64) / k as f64;
                let ratio = (b / a).powi(k);
                exp.push(a.exp() * b.powi(k) / factorial);
                ln.push(if k % 2 == 1 { ratio } else { -ratio } / k as f64);
                sqrt.push(a.sqrt() * binomial * ratio);
            }
            near(&values(&tape, u.exp()), &exp, 1e-12);
            near(&values(&tape, u.ln()), &ln, 1e-12);
            near(&values(&tape, u.sqrt()), &sqrt, 1e-12);
            gradients_match_differences(|u| u.exp(), a, b);
            gradients_match_differences(|u| u.ln(), a, b);
            gradients_match_differences(|u| u.sqrt(), a, b);
            gradients_match_differences(|u| u.powf(2.5), a, b);
            gradients_match_differences(|u| u.powf(-1.5), a, b);
        }
    }

    #[test]
    fn tanh_series_of_a_line_on_both_branches_without_overflow() {
        for a in [0.7, 0.0, -1.3] {
            let tape = Tape::new(4, 1);
            near(
                &values(&tape, line(&tape, a, 0.9).tanh()),
                &tanh_reference(a, 0.9),
                1e-12,
            );
            gradients_match_differences(|u| u.tanh(), a, 0.9);
        }
        let tape = Tape::new(4, 1);
        for a in [400.0, -400.0] {
            let v = line(&tape, a, 0.9).tanh();
            close(&values(&tape, v), &[a.signum(), 0.0, 0.0, 0.0, 0.0]);
            close(&gradients(&tape, v), &[0.0; 5]);
        }
    }

    #[test]
    fn tan_series_of_a_line() {
        // tan t = t + t³/3 + O(t⁵); d/da tan(a + t) = 1 + tan² = 1 + t² + 2t⁴/3 + O(t⁵).
        let tape = Tape::new(4, 1);
        let t = line(&tape, 0.0, 1.0);
        near(&values(&tape, t.tan()), &[0.0, 1.0, 0.0, 1.0 / 3.0, 0.0], 1e-14);
        near(&gradients(&tape, t.tan()), &[1.0, 0.0, 1.0, 0.0, 2.0 / 3.0], 1e-14);
        gradients_match_differences(|u| u.tan(), 0.4, -1.1);
    }

    #[test]
    fn composed_identities_hold() {
        let tape = Tape::new(4, 1);
        let u = line(&tape, 1.5, -0.8);
        same(&tape, u.ln().exp(), u);
        same(&tape, u.exp().ln(), u);
        same(&tape, u.sqrt() * u.sqrt(), u);
        same(&tape, u.powf(2.0), u * u);
        same(&tape, u.powf(0.5), u.sqrt());
        same(&tape, u.powf(-1.0), Jet::constant(1.0) / u);
        same(&tape, u.powf(1.0), u);
        same(&tape, u.powf(0.0), Jet::constant(1.0));
        same(&tape, u.tan(), u.sin() / u.cos());
        same(&tape, u.tanh(), (u.exp() - (-u).exp()) / (u.exp() + (-u).exp()));
        // Integer powers of a negative value, as libm.
        let n = line(&tape, -1.5, 0.8);
        same(&tape, n.powf(2.0), n * n);
        same(&tape, n.powf(3.0), n * n * n);
        assert!(values(&tape, n.powf(0.5))[0].is_nan());
        // Constants map through the f64 functions.
        for (x, y) in [
            (Jet::constant(0.3).exp(), 0.3f64.exp()),
            (Jet::constant(0.3).ln(), 0.3f64.ln()),
            (Jet::constant(0.3).sqrt(), 0.3f64.sqrt()),
            (Jet::constant(0.3).tanh(), 0.3f64.tanh()),
            (Jet::constant(0.3).tan(), 0.3f64.tan()),
            (Jet::constant(0.3).powf(2.5), 0.3f64.powf(2.5)),
        ] {
            near(&values(&tape, x), &[y, 0.0, 0.0, 0.0, 0.0], 1e-15);
        }
    }

    #[test]
    fn gradients_of_the_new_functions_are_linear_in_the_seed() {
        // u = a + b t + ε_0 + 2 ε_1: every gradient entry for ε_1 is twice that for ε_0.
        let tape = Tape::new(4, 2);
        let mut block = vec![0.0; tape.block_len()];
        block[..6].copy_from_slice(&[0.6, 1.0, 2.0, -0.7, 0.0, 0.0]);
        let u = tape.jet(&block);
        for v in [u.exp(), u.ln(), u.sqrt(), u.tanh(), (-u).tanh(), u.powf(1.7), u.tan()] {
            let mut out = vec![0.0; tape.block_len()];
            tape.read(v, &mut out);
            for c in out.chunks(3) {
                assert!((c[2] - 2.0 * c[1]).abs() < 1e-12, "{out:?}");
            }
            assert!(out.chunks(3).skip(1).all(|c| c[1] != 0.0), "{out:?}");
        }
    }

    #[test]
    fn new_functions_compute_only_active_coefficients() {
        let mut tape = Tape::new(4, 1);
        tape.clear(1);
        close(&values(&tape, line(&tape, 0.0, 1.0).exp()), &[1.0, 1.0, 0.0, 0.0, 0.0]);
        close(&values(&tape, line(&tape, 1.0, 1.0).ln()), &[0.0, 1.0, 0.0, 0.0, 0.0]);
        close(
            &values(&tape, line(&tape, 4.0, 1.0).sqrt()),
            &[2.0, 0.25, 0.0, 0.0, 0.0],
        );
        close(&values(&tape, line(&tape, 0.0, 1.0).tanh()), &[0.0, 1.0, 0.0, 0.0, 0.0]);
        close(
            &values(&tape, line(&tape, 1.0, 1.0).powf(3.0)),
            &[1.0, 3.0, 0.0, 0.0, 0.0],
        );
        close(
            &gradients(&tape, line(&tape, 1.0, 1.0).powf(3.0)),
            &[3.0, 6.0, 0.0, 0.0, 0.0],
        );
    }

    #[test]
    fn min_and_max_choose_by_the_constant_term_and_propagate_nan() {
        let tape = Tape::new(4, 1);
        let (u, v, w) = (line(&tape, 1.0, 5.0), line(&tape, 2.0, -5.0), line(&tape, 1.0, -3.0));
        let one = Jet::constant(1.0);
        for (x, y) in [
            (u.min(v), u),
            (v.min(u), u),
            (u.max(v), v),
            (v.max(u), v),
            // Ties: the first argument.
            (u.min(w), u),
            (w.min(u), w),
            (u.max(w), u),
            (w.max(u), w),
            (one.min(u), one),
            (u.max(one), u),
            // Mixed constant and series.
            (u.min(Jet::constant(0.5)), Jet::constant(0.5)),
            (Jet::constant(3.0).min(u), u),
            (u.max(Jet::constant(0.5)), u),
            (Jet::constant(3.0).max(u), Jet::constant(3.0)),
        ] {
            close(&values(&tape, x), &values(&tape, y));
            close(&gradients(&tape, x), &gradients(&tape, y));
        }
        let nan = line(&tape, -1.0, 1.0).ln();
        let nan_const = Jet::constant(f64::NAN);
        for x in [
            u.min(nan),
            nan.min(u),
            u.max(nan),
            nan.max(u),
            u.min(nan_const),
            nan_const.max(u),
        ] {
            assert!(values(&tape, x)[0].is_nan());
        }
        assert!(values(&tape, nan_const.min(one))[0].is_nan());
    }
}
