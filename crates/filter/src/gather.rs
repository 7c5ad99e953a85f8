//! The ancestor copy of resampling, `to[v][p] = from[v][ancestors[p]]` for every
//! state variable v (buffers of `stride` values per variable, as [`crate::Particles`]
//! stores them).
//!
//! Resampled ancestors come in ascending order, so a block of W consecutive
//! outputs (W = 16 f32 or 8 f64, one AVX-512 register) usually draws on fewer than
//! 2W consecutive particles. For such a block the offsets into that window are
//! computed once, and each variable is then two vector loads and one
//! two-register permute (`vpermt2ps`/`vpermt2pd`) instead of W dependent scalar
//! loads; any other block, and machines without AVX-512, copy element by
//! element. A copy is a copy: every path gives the same bits.

/// A particle element type with an ancestor copy.
pub trait Gather: Copy + Sized {
    /// `to[v * stride + p] = from[v * stride + ancestors[p]]` for every variable
    /// v < `from.len() / stride` and p < `ancestors.len()` (≤ `stride`).
    fn gather(from: &[Self], stride: usize, ancestors: &[usize], to: &mut [Self]);
}

/// The element-by-element copy of the outputs `first..first + block.len()`.
fn gather_scalar<E: Copy>(from: &[E], stride: usize, first: usize, block: &[usize], to: &mut [E]) {
    for (from, to) in from.chunks_exact(stride).zip(to.chunks_exact_mut(stride)) {
        for (slot, &a) in to[first..first + block.len()].iter_mut().zip(block) {
            *slot = from[a];
        }
    }
}

macro_rules! gather_impl {
    ($elem:ty, $kernel:ident) => {
        impl Gather for $elem {
            #[inline]
            fn gather(from: &[$elem], stride: usize, ancestors: &[usize], to: &mut [$elem]) {
                assert!(
                    ancestors.len() <= stride && from.len() % stride == 0 && to.len() == from.len(),
                    "whole variables of `stride` slots, one slot per ancestor"
                );
                #[cfg(target_arch = "x86_64")]
                if std::arch::is_x86_feature_detected!("avx512f") {
                    // SAFETY: the kernel's only requirement beyond its safe
                    // signature is AVX-512F, detected on this CPU just now.
                    #[allow(unsafe_code)]
                    unsafe {
                        avx512::$kernel(from, stride, ancestors, to)
                    };
                    return;
                }
                gather_scalar(from, stride, 0, ancestors, to);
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

    /// Blocks whose offsets are computed before any variable is copied: each
    /// variable then reads and writes GROUP·W consecutive slots (variables are
    /// whole pages apart, and visiting all of them per block thrashes L1 sets).
    const GROUP: usize = 8;

    /// The kernel for W-wide blocks: a block whose ancestors all lie in the 2W
    /// particles from its first one (or in the variable's last 2W slots) is, in
    /// each variable, `$permute` of the two registers there; any other block
    /// falls back to the plain copy.
    macro_rules! window_kernel {
        ($name:ident, $elem:ty, $width:expr, $vector:ty, $offsets:ident, $permute:ident) => {
            #[target_feature(enable = "avx512f")]
            pub(super) fn $name(from: &[$elem], stride: usize, ancestors: &[usize], to: &mut [$elem]) {
                const W: usize = $width;
                if stride < 2 * W {
                    return gather_scalar(from, stride, 0, ancestors, to);
                }
                let last_base = stride - 2 * W;
                let blocks = ancestors.len() / W * W;
                for (group_first, group) in (0..blocks)
                    .step_by(GROUP * W)
                    .zip(ancestors[..blocks].chunks(GROUP * W))
                {
                    let mut windows: [Option<(usize, __m512i)>; GROUP] = [None; GROUP];
                    for (window, block) in windows.iter_mut().zip(group.chunks_exact(W)) {
                        let base = block[0].min(last_base);
                        *window = $offsets(block, base).map(|idx| (base, idx));
                    }
                    for (from, to) in from.chunks_exact(stride).zip(to.chunks_exact_mut(stride)) {
                        for (b, window) in windows[..group.len() / W].iter().enumerate() {
                            let first = group_first + b * W;
                            let Some((base, idx)) = *window else { continue };
                            let low: [$elem; W] = from[base..base + W].try_into().expect("a whole window");
                            let high: [$elem; W] = from[base + W..base + 2 * W].try_into().expect("a whole window");
                            let picked = $permute(cast::<_, $vector>(low), idx, cast::<_, $vector>(high));
                            to[first..first + W].copy_from_slice(&cast::<$vector, [$elem; W]>(picked));
                        }
                    }
                    for (b, (window, block)) in windows.iter().zip(group.chunks_exact(W)).enumerate() {
                        if window.is_none() {
                            gather_scalar(from, stride, group_first + b * W, block, to);
                        }
                    }
                }
                gather_scalar(from, stride, blocks, &ancestors[blocks..], to);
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

    /// Two variables of `stride` slots (the second offset by 1000, so a read from
    /// the wrong variable shows), copied by `ancestors`, against the plain loop.
    fn check<E: Gather + PartialEq + std::fmt::Debug + From<u16>>(stride: usize, ancestors: &[usize]) {
        let from: Vec<E> = (0..2 * stride)
            .map(|i| E::from((i % stride + 1000 * (i / stride)) as u16))
            .collect();
        let mut to = vec![E::from(u16::MAX); 2 * stride];
        E::gather(&from, stride, ancestors, &mut to);
        for v in 0..2 {
            let want: Vec<E> = ancestors.iter().map(|&a| from[v * stride + a]).collect();
            assert_eq!(&to[v * stride..v * stride + ancestors.len()], &want[..], "variable {v}");
            assert!(
                to[v * stride + ancestors.len()..(v + 1) * stride]
                    .iter()
                    .all(|&x| x == E::from(u16::MAX))
            );
        }
    }

    proptest! {
        /// Sorted ancestors (what resampling gives: dense, sparse and repeated
        /// runs, so both the window path and the fallback run) and unsorted ones.
        #[test]
        fn equals_the_elementwise_copy(
            picks in proptest::collection::vec((0.0f64..1.0, 0u32..4), 1..200),
            padding in 0usize..20,
            sorted in any::<bool>(),
        ) {
            let count = picks.len();
            let mut ancestors: Vec<usize> = picks
                .iter()
                .map(|&(u, spread)| ((u.powi(spread as i32 + 1)) * count as f64) as usize % count)
                .collect();
            if sorted {
                ancestors.sort_unstable();
            }
            check::<f32>(count + padding, &ancestors);
            check::<f64>(count + padding, &ancestors);
        }
    }

    #[test]
    fn windows_at_the_end_of_a_variable_and_wide_spans() {
        let stride = 64;
        let tail: Vec<usize> = (0..32).map(|i| stride - 1 - i / 4).collect();
        let spread: Vec<usize> = (0..32).map(|i| 2 * i).collect();
        let mut tail_sorted = tail.clone();
        tail_sorted.sort_unstable();
        for a in [tail, tail_sorted, spread, vec![0; 40], vec![stride - 1; 17]] {
            check::<f32>(stride, &a);
            check::<f64>(stride, &a);
        }
    }
}
