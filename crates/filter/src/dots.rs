//! Dot products of one vector with several others, four per pass over it, each
//! with the bits of [`lanes::dot`]: every product keeps its own `LANES` partial
//! sums in one register, so four independent chains of additions overlap where a
//! single product waits for each addition in turn (the ensemble Kalman filter's
//! gains, A_v · (H A)_j for every measured row j of state v).
//!
//! The pass is written with AVX-512 or AVX intrinsics, detected at run time:
//! the same loops over four accumulator arrays in plain Rust are vectorised
//! across the four products instead of along the lanes, slower than one product
//! at a time. Without either, each product's partial sums are [`lanes::dot`]'s.

use crate::lanes::{self, LANES};

/// `out[k]` = [`lanes::dot`]`(a, b(k))` for every k < `out.len()`, bit for bit.
/// Panics unless every `b(k)` has `a`'s length.
#[inline(always)]
pub fn dot_each<'b>(a: &[f64], b: impl Fn(usize) -> &'b [f64], out: &mut [f64]) {
    let kernel = Kernel::detect();
    for (g, group) in out.chunks_mut(4).enumerate() {
        let first = 4 * g;
        // A group of fewer than four repeats its last vector; the repeats'
        // products are dropped.
        let bs: [&[f64]; 4] = std::array::from_fn(|i| b(first + i.min(group.len() - 1)));
        assert!(bs.iter().all(|b| b.len() == a.len()), "dot products of equal lengths");
        for ((d, sums), b) in group.iter_mut().zip(kernel.partial_sums(a, bs)).zip(bs) {
            *d = lanes::dot_finish(a, b, sums);
        }
    }
}

/// The widest kernel this CPU runs.
#[derive(Debug, Clone, Copy)]
enum Kernel {
    #[cfg(target_arch = "x86_64")]
    Avx512,
    #[cfg(target_arch = "x86_64")]
    Avx,
    Plain,
}

impl Kernel {
    #[inline(always)]
    fn detect() -> Self {
        #[cfg(target_arch = "x86_64")]
        {
            if std::arch::is_x86_feature_detected!("avx512f") {
                return Kernel::Avx512;
            }
            if std::arch::is_x86_feature_detected!("avx") {
                return Kernel::Avx;
            }
        }
        Kernel::Plain
    }

    /// The `LANES` partial sums of `a · b` over the whole chunks of `LANES`
    /// ([`lanes::dot_partial_sums`]), for each of the four `bs` (of `a`'s length).
    #[inline(always)]
    fn partial_sums(self, a: &[f64], bs: [&[f64]; 4]) -> [[f64; LANES]; 4] {
        match self {
            // SAFETY: the kernel's only requirement beyond its safe signature is
            // AVX-512F, which `detect` found on this CPU.
            #[cfg(target_arch = "x86_64")]
            #[allow(unsafe_code)]
            Kernel::Avx512 => unsafe { x86::partial_sums_avx512(a, bs) },
            // SAFETY: as above, for AVX.
            #[cfg(target_arch = "x86_64")]
            #[allow(unsafe_code)]
            Kernel::Avx => unsafe { x86::partial_sums_avx(a, bs) },
            Kernel::Plain => bs.map(|b| lanes::dot_partial_sums(a, b)),
        }
    }
}

#[cfg(target_arch = "x86_64")]
mod x86 {
    use std::arch::x86_64::{
        __m256d, __m512d, _mm256_add_pd, _mm256_mul_pd, _mm256_setzero_pd, _mm512_add_pd, _mm512_mul_pd,
        _mm512_setzero_pd,
    };

    use bytemuck::cast;

    use crate::lanes::LANES;

    /// Lane l of product k: Σ over the chunks c of a[c·8 + l] · b_k[c·8 + l], in
    /// chunk order, one 8-lane register per product (`vmulpd`, then `vaddpd`:
    /// the scalar loop's two roundings).
    #[target_feature(enable = "avx512f")]
    pub(super) fn partial_sums_avx512(a: &[f64], bs: [&[f64]; 4]) -> [[f64; LANES]; 4] {
        let mut acc = [_mm512_setzero_pd(); 4];
        for (c, xa) in a.chunks_exact(LANES).enumerate() {
            let xa: __m512d = cast(<[f64; LANES]>::try_from(xa).expect("a whole chunk"));
            for (acc, b) in acc.iter_mut().zip(bs) {
                let xb: [f64; LANES] = b[c * LANES..(c + 1) * LANES].try_into().expect("a whole chunk");
                *acc = _mm512_add_pd(*acc, _mm512_mul_pd(xa, cast(xb)));
            }
        }
        acc.map(cast)
    }

    /// The same with AVX: each product's 8 lanes as two 4-lane registers.
    #[target_feature(enable = "avx")]
    pub(super) fn partial_sums_avx(a: &[f64], bs: [&[f64]; 4]) -> [[f64; LANES]; 4] {
        let mut acc = [[_mm256_setzero_pd(); 2]; 4];
        for (c, xa) in a.chunks_exact(LANES).enumerate() {
            let xa: [__m256d; 2] = cast(<[f64; LANES]>::try_from(xa).expect("a whole chunk"));
            for (acc, b) in acc.iter_mut().zip(bs) {
                let xb: [f64; LANES] = b[c * LANES..(c + 1) * LANES].try_into().expect("a whole chunk");
                let xb: [__m256d; 2] = cast(xb);
                for h in 0..2 {
                    acc[h] = _mm256_add_pd(acc[h], _mm256_mul_pd(xa[h], xb[h]));
                }
            }
        }
        acc.map(cast)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn vectors(len: usize) -> (Vec<f64>, Vec<Vec<f64>>) {
        let a = (0..len).map(|i| (i as f64 * 0.37).sin()).collect();
        let bs = (0..9)
            .map(|k| (0..len).map(|i| ((i * (k + 2)) as f64 * 0.11).cos() * 1e3).collect())
            .collect();
        (a, bs)
    }

    /// Every product, in groups of four and the remainder, has `lanes::dot`'s bits.
    #[test]
    fn each_product_is_lanes_dot_bit_for_bit() {
        for len in [0, 3, 8, 37, 500] {
            let (a, bs) = vectors(len);
            for count in 0..=bs.len() {
                let mut out = vec![f64::NAN; count];
                dot_each(&a, |k| &bs[k], &mut out);
                for (k, d) in out.iter().enumerate() {
                    assert_eq!(
                        d.to_bits(),
                        lanes::dot(&a, &bs[k]).to_bits(),
                        "len {len}, {k} of {count}"
                    );
                }
            }
        }
    }

    /// Every kernel this CPU has, not only the one `dot_each` picks.
    #[cfg(target_arch = "x86_64")]
    #[test]
    fn every_kernel_gives_lanes_dot() {
        let kernels = [
            (Kernel::Avx512, std::arch::is_x86_feature_detected!("avx512f")),
            (Kernel::Avx, std::arch::is_x86_feature_detected!("avx")),
            (Kernel::Plain, true),
        ];
        for (kernel, _) in kernels.into_iter().filter(|&(_, detected)| detected) {
            for len in [5, 64, 501] {
                let (a, bs) = vectors(len);
                let four = [&bs[0][..], &bs[3], &bs[5], &bs[8]];
                for (sums, b) in kernel.partial_sums(&a, four).into_iter().zip(four) {
                    assert_eq!(
                        lanes::dot_finish(&a, b, sums).to_bits(),
                        lanes::dot(&a, b).to_bits(),
                        "{kernel:?}, len {len}"
                    );
                }
            }
        }
    }
}
