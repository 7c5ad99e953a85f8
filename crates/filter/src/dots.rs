//! Dot products of one vector with several others, four per pass over it, each
//! with the bits of [`lanes::dot`]: every product keeps its own `LANES` partial
//! sums in one register, so four independent chains of additions overlap where a
//! single product waits for each addition in turn (the ensemble Kalman filter's
//! gains, A_v · (H A)_j for every measured row j of state v).
//!
//! The pass is written with AVX-512 or AVX2 intrinsics, detected at run time:
//! the same loops over four accumulator arrays in plain Rust are vectorised
//! across the four products instead of along the lanes, slower than one product
//! at a time. Without either, each product is [`lanes::dot`].

use crate::lanes::{self, LANES};

/// `out[k]` = [`lanes::dot`]`(a, b(k))` for every k < `out.len()`, bit for bit.
/// Panics unless every `b(k)` has `a`'s length.
#[inline(always)]
pub fn dot_each<'b>(a: &[f64], b: impl Fn(usize) -> &'b [f64], out: &mut [f64]) {
    for (g, group) in out.chunks_mut(4).enumerate() {
        let first = 4 * g;
        // A group of fewer than four repeats its last vector; the repeats'
        // products are dropped.
        let bs: [&[f64]; 4] = std::array::from_fn(|i| b(first + i.min(group.len() - 1)));
        assert!(bs.iter().all(|b| b.len() == a.len()), "dot products of equal lengths");
        let Some(partial) = partial_sums(a, bs) else {
            for (k, d) in group.iter_mut().enumerate() {
                *d = lanes::dot(a, bs[k]);
            }
            continue;
        };
        for ((d, sums), b) in group.iter_mut().zip(partial).zip(bs) {
            *d = finish(a, b, sums);
        }
    }
}

/// The end of [`lanes::dot`]: its partial sums in lane order, then the tail past
/// the whole chunks.
#[inline(always)]
fn finish(a: &[f64], b: &[f64], partial_sums: [f64; LANES]) -> f64 {
    let whole = a.len() - a.len() % LANES;
    let tail: f64 = a[whole..].iter().zip(&b[whole..]).map(|(&x, &y)| x * y).sum();
    partial_sums.iter().sum::<f64>() + tail
}

/// The `LANES` partial sums of `a · b` over the whole chunks of `LANES`, for each
/// of the four `bs` (of `a`'s length), when this CPU has a kernel for them.
#[inline(always)]
fn partial_sums(a: &[f64], bs: [&[f64]; 4]) -> Option<[[f64; LANES]; 4]> {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx512f") {
            // SAFETY: the kernel's only requirement beyond its safe signature is
            // AVX-512F, detected on this CPU just now.
            #[allow(unsafe_code)]
            return Some(unsafe { x86::partial_sums_avx512(a, bs) });
        }
        if std::arch::is_x86_feature_detected!("avx") {
            // SAFETY: as above, for AVX.
            #[allow(unsafe_code)]
            return Some(unsafe { x86::partial_sums_avx(a, bs) });
        }
    }
    let _ = (a, bs);
    None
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

    /// Both kernels this CPU has, not only the one `dot_each` picks.
    #[cfg(target_arch = "x86_64")]
    #[test]
    fn every_kernel_gives_lanes_dot() {
        type Kernel = fn(&[f64], [&[f64]; 4]) -> [[f64; LANES]; 4];
        // SAFETY (both): called only where the feature is detected.
        #[allow(unsafe_code)]
        let kernels: [(&str, Kernel); 2] = [
            ("avx512f", |a, bs| unsafe { x86::partial_sums_avx512(a, bs) }),
            ("avx", |a, bs| unsafe { x86::partial_sums_avx(a, bs) }),
        ];
        let detected = [
            std::arch::is_x86_feature_detected!("avx512f"),
            std::arch::is_x86_feature_detected!("avx"),
        ];
        for ((name, kernel), _) in kernels.iter().zip(detected).filter(|(_, d)| *d) {
            for len in [5, 64, 501] {
                let (a, bs) = vectors(len);
                let four = [&bs[0][..], &bs[3], &bs[5], &bs[8]];
                for (sums, b) in kernel(&a, four).into_iter().zip(four) {
                    assert_eq!(
                        finish(&a, b, sums).to_bits(),
                        lanes::dot(&a, b).to_bits(),
                        "{name}, len {len}"
                    );
                }
            }
        }
    }
}
