//! The ancestor copy of resampling, `to[p] = from[ancestors[p]]`, one state
//! variable at a time.
//!
//! Resampled ancestors come in ascending order, so a block of W consecutive
//! outputs (W = 16 f32 or 8 f64, one AVX-512 register) usually draws on fewer than
//! 2W consecutive particles. Such a block is two vector loads of that window and
//! one two-register permute (`vpermt2ps`/`vpermt2pd`) instead of W dependent
//! scalar loads; any other block, and machines without AVX-512, copy element by
//! element. A copy is a copy: every path gives the same bits.

/// A particle element type with an ancestor copy.
pub trait Gather: Copy + Sized {
    /// `to[p] = from[ancestors[p]]` for every p < `ancestors.len()`.
    fn gather(from: &[Self], ancestors: &[usize], to: &mut [Self]);
}

fn gather_scalar<E: Copy>(from: &[E], ancestors: &[usize], to: &mut [E]) {
    for (slot, &a) in to.iter_mut().zip(ancestors) {
        *slot = from[a];
    }
}

macro_rules! gather_impl {
    ($elem:ty, $kernel:ident) => {
        impl Gather for $elem {
            #[inline]
            fn gather(from: &[$elem], ancestors: &[usize], to: &mut [$elem]) {
                assert!(to.len() >= ancestors.len(), "one output slot per ancestor");
                #[cfg(target_arch = "x86_64")]
                if std::arch::is_x86_feature_detected!("avx512f") {
                    // SAFETY: the kernel's only requirement beyond its safe
                    // signature is AVX-512F, detected on this CPU just now.
                    #[allow(unsafe_code)]
                    unsafe {
                        avx512::$kernel(from, ancestors, to)
                    };
                    return;
                }
                gather_scalar(from, ancestors, to);
            }
        }
    };
}

gather_impl!(f32, gather_f32);
gather_impl!(f64, gather_f64);

#[cfg(target_arch = "x86_64")]
mod avx512 {
    use std::arch::x86_64::{
        __m512, __m512d, __m512i, _mm512_cmpge_epu64_mask, _mm512_cvtepi64_epi32, _mm512_inserti64x4,
        _mm512_permutex2var_pd, _mm512_permutex2var_ps, _mm512_set1_epi64, _mm512_sub_epi64, _mm512_zextsi256_si512,
    };

    use bytemuck::cast;

    use super::gather_scalar;

    /// `ancestors − base` lane-wise, or `None` when one lies outside `base..base + window`
    /// (below `base` included: the subtraction wraps).
    #[target_feature(enable = "avx512f")]
    fn offsets(ancestors: [usize; 8], base: usize, window: usize) -> Option<__m512i> {
        let offsets = _mm512_sub_epi64(cast(ancestors), _mm512_set1_epi64(base as i64));
        let outside = _mm512_cmpge_epu64_mask(offsets, _mm512_set1_epi64(window as i64));
        (outside == 0).then_some(offsets)
    }

    /// f64 blocks of 8: 64-bit offsets, as `vpermt2pd` takes them.
    #[target_feature(enable = "avx512f")]
    fn offsets8(block: &[usize], base: usize) -> Option<__m512i> {
        offsets(block.try_into().expect("a block of 8"), base, 16)
    }

    /// f32 blocks of 16: two halves' offsets narrowed to 32 bits.
    #[target_feature(enable = "avx512f")]
    fn offsets16(block: &[usize], base: usize) -> Option<__m512i> {
        let low = offsets(block[..8].try_into().expect("a half block"), base, 32)?;
        let high = offsets(block[8..].try_into().expect("a half block"), base, 32)?;
        let low = _mm512_zextsi256_si512(_mm512_cvtepi64_epi32(low));
        Some(_mm512_inserti64x4::<1>(low, _mm512_cvtepi64_epi32(high)))
    }

    /// The kernel for W-wide blocks: a block whose ancestors all lie in the 2W
    /// particles from its first one (or in the buffer's last 2W) is `$permute` of
    /// the two registers there; any other falls back to the plain copy.
    macro_rules! window_kernel {
        ($name:ident, $elem:ty, $width:expr, $vector:ty, $offsets:ident, $permute:ident) => {
            #[target_feature(enable = "avx512f")]
            pub(super) fn $name(from: &[$elem], ancestors: &[usize], to: &mut [$elem]) {
                const W: usize = $width;
                if from.len() < 2 * W {
                    return gather_scalar(from, ancestors, to);
                }
                let last_base = from.len() - 2 * W;
                let blocks = ancestors.len() / W * W;
                for (out, block) in to[..blocks]
                    .chunks_exact_mut(W)
                    .zip(ancestors[..blocks].chunks_exact(W))
                {
                    let base = block[0].min(last_base);
                    let Some(idx) = $offsets(block, base) else {
                        gather_scalar(from, block, out);
                        continue;
                    };
                    let low: [$elem; W] = from[base..base + W].try_into().expect("a whole window");
                    let high: [$elem; W] = from[base + W..base + 2 * W].try_into().expect("a whole window");
                    let picked = $permute(cast::<_, $vector>(low), idx, cast::<_, $vector>(high));
                    out.copy_from_slice(&cast::<$vector, [$elem; W]>(picked));
                }
                gather_scalar(from, &ancestors[blocks..], &mut to[blocks..]);
            }
        };
    }

    window_kernel!(gather_f32, f32, 16, __m512, offsets16, _mm512_permutex2var_ps);
    window_kernel!(gather_f64, f64, 8, __m512d, offsets8, _mm512_permutex2var_pd);
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn check<E: Gather + PartialEq + std::fmt::Debug + From<u16>>(len: usize, ancestors: &[usize]) {
        let from: Vec<E> = (0..len).map(|i| E::from(i as u16)).collect();
        let mut to = vec![E::from(u16::MAX); ancestors.len()];
        E::gather(&from, ancestors, &mut to);
        let want: Vec<E> = ancestors.iter().map(|&a| from[a]).collect();
        assert_eq!(to, want);
    }

    proptest! {
        /// Sorted ancestors (what resampling gives: dense, sparse and repeated
        /// runs, so both the window path and the fallback run) and unsorted ones.
        #[test]
        fn equals_the_elementwise_copy(
            len in 1usize..200,
            picks in proptest::collection::vec((0.0f64..1.0, 0u32..4), 1..200),
            sorted in any::<bool>(),
        ) {
            let mut ancestors: Vec<usize> = picks
                .iter()
                .map(|&(u, spread)| ((u.powi(spread as i32 + 1)) * len as f64) as usize % len)
                .collect();
            if sorted {
                ancestors.sort_unstable();
            }
            check::<f32>(len, &ancestors);
            check::<f64>(len, &ancestors);
        }
    }

    #[test]
    fn windows_at_the_end_of_the_buffer_and_wide_spans() {
        let len = 64;
        let tail: Vec<usize> = (0..32).map(|i| len - 1 - i / 4).collect();
        let spread: Vec<usize> = (0..32).map(|i| 2 * i).collect();
        let mut tail_sorted = tail.clone();
        tail_sorted.sort_unstable();
        for a in [tail, tail_sorted, spread, vec![0; 40], vec![len - 1; 17]] {
            check::<f32>(len, &a);
            check::<f64>(len, &a);
        }
    }
}
