//! The ancestor copy of resampling, fused into the next propagation: the batch of
//! particles `first..first + W` is loaded as `to[v]`, lane l holding variable v
//! of particle a_l (`ancestors[l]`), from buffers of `stride` values per
//! variable as [`crate::Particles`] stores them.
//!
//! Resampled ancestors come in ascending order, so a batch of W outputs (W = 16
//! f32 or 8 f64, one AVX-512 register) usually draws on fewer than 2W
//! consecutive particles. For such a batch the offsets into that window are
//! computed once, and each variable is then two vector loads and one
//! two-register permute (`vpermt2ps`/`vpermt2pd`) instead of W dependent scalar
//! loads. Without AVX-512, f32 batches take the same shortcut with AVX2, half a
//! batch at a time: 8 outputs from 16 consecutive particles are two loads, two
//! one-register permutes (`vpermps`) and a blend. Any other batch, and f64
//! without AVX-512, copies element by element. A copy is a copy: every path
//! gives the same bits.

use crate::lanes::{LANES, LANES32, Lanes, Lanes32};

macro_rules! gather_impl {
    ($lanes:ident, $elem:ty, $width:expr, $kernel:ident $(, $avx2_kernel:ident)?) => {
        impl $lanes {
            /// One batch of selected particles: `to[v].0[l] = from[v * stride + a_l]`
            /// for every variable v < `to.len()`, with a_l = `ancestors[l]` for
            /// l < `ancestors.len()` (at most one batch) and `first + l` beyond it
            /// (the padding lanes of a last, partial batch keep their own values).
            #[inline(always)]
            pub(crate) fn gather_selected(
                from: &[$elem],
                stride: usize,
                first: usize,
                ancestors: &[usize],
                to: &mut [$lanes],
            ) {
                assert!(
                    ancestors.len() <= $width && first + $width <= stride && from.len() >= to.len() * stride,
                    "one batch of ancestors within whole variables of `stride` slots"
                );
                #[cfg(target_arch = "x86_64")]
                if ancestors.len() == $width && std::arch::is_x86_feature_detected!("avx512f") {
                    // SAFETY: the kernel's only requirement beyond its safe
                    // signature is AVX-512F, detected on this CPU just now.
                    #[allow(unsafe_code)]
                    if unsafe { avx512::$kernel(from, stride, ancestors, to) } {
                        return;
                    }
                }
                $(
                    #[cfg(target_arch = "x86_64")]
                    if ancestors.len() == $width && std::arch::is_x86_feature_detected!("avx2") {
                        // SAFETY: the kernel's only requirement beyond its safe
                        // signature is AVX2, detected on this CPU just now.
                        #[allow(unsafe_code)]
                        if unsafe { avx2::$avx2_kernel(from, stride, ancestors, to) } {
                            return;
                        }
                    }
                )?
                for (v, lanes) in to.iter_mut().enumerate() {
                    let from = &from[v * stride..(v + 1) * stride];
                    for (l, slot) in lanes.0.iter_mut().enumerate() {
                        *slot = from[ancestors.get(l).copied().unwrap_or(first + l)];
                    }
                }
            }
        }
    };
}

gather_impl!(Lanes32, f32, LANES32, gather_f32, gather_f32);
gather_impl!(Lanes, f64, LANES, gather_f64);

#[cfg(target_arch = "x86_64")]
pub(crate) mod avx512 {
    use std::arch::x86_64::{
        __m512, __m512d, __m512i, _mm512_cmpge_epu64_mask, _mm512_cvtepi64_epi32, _mm512_inserti64x4,
        _mm512_permutex2var_pd, _mm512_permutex2var_ps, _mm512_set1_epi64, _mm512_sub_epi64, _mm512_zextsi256_si512,
    };

    use bytemuck::cast;

    use crate::lanes::{LANES, LANES32, Lanes, Lanes32};

    /// `ancestors − base` lane-wise, or `None` when one lies outside `base..base + window`
    /// (below `base` included: the subtraction wraps).
    #[target_feature(enable = "avx512f")]
    fn offsets(ancestors: [usize; 8], base: usize, window: usize) -> Option<__m512i> {
        let offsets = _mm512_sub_epi64(cast(ancestors), _mm512_set1_epi64(base as i64));
        let outside = _mm512_cmpge_epu64_mask(offsets, _mm512_set1_epi64(window as i64));
        (outside == 0).then_some(offsets)
    }

    /// f64 batches of 8: 64-bit offsets, as `vpermt2pd` takes them.
    #[target_feature(enable = "avx512f")]
    fn offsets8(block: &[usize], base: usize) -> Option<__m512i> {
        offsets(block.try_into().expect("a batch of 8"), base, 16)
    }

    /// f32 batches of 16: two halves' offsets narrowed to 32 bits.
    #[target_feature(enable = "avx512f")]
    fn offsets16(block: &[usize], base: usize) -> Option<__m512i> {
        let low = offsets(block[..8].try_into().expect("a half batch"), base, 32)?;
        let high = offsets(block[8..].try_into().expect("a half batch"), base, 32)?;
        let low = _mm512_zextsi256_si512(_mm512_cvtepi64_epi32(low));
        Some(_mm512_inserti64x4::<1>(low, _mm512_cvtepi64_epi32(high)))
    }

    /// The kernel for a whole batch: when its ancestors all lie in the 2W
    /// particles from its first one (clamped to a variable's last 2W slots, so
    /// it needs `stride` ≥ 2W), each variable is `$permute` of the two registers
    /// there and it returns true; otherwise it does nothing and returns false.
    macro_rules! window_kernel {
        ($name:ident, $lanes:ident, $elem:ty, $width:expr, $vector:ty, $offsets:ident, $permute:ident) => {
            #[target_feature(enable = "avx512f")]
            pub(crate) fn $name(from: &[$elem], stride: usize, ancestors: &[usize], to: &mut [$lanes]) -> bool {
                const W: usize = $width;
                if stride < 2 * W {
                    return false;
                }
                let base = ancestors[0].min(stride - 2 * W);
                let Some(idx) = $offsets(ancestors, base) else {
                    return false;
                };
                for (v, lanes) in to.iter_mut().enumerate() {
                    let window = &from[v * stride + base..v * stride + base + 2 * W];
                    let low: [$elem; W] = window[..W].try_into().expect("a whole register");
                    let high: [$elem; W] = window[W..].try_into().expect("a whole register");
                    *lanes = $lanes(cast($permute(
                        cast::<_, $vector>(low),
                        idx,
                        cast::<_, $vector>(high),
                    )));
                }
                true
            }
        };
    }

    window_kernel!(
        gather_f32,
        Lanes32,
        f32,
        LANES32,
        __m512,
        offsets16,
        _mm512_permutex2var_ps
    );
    window_kernel!(gather_f64, Lanes, f64, LANES, __m512d, offsets8, _mm512_permutex2var_pd);
}

#[cfg(target_arch = "x86_64")]
pub(crate) mod avx2 {
    use std::arch::x86_64::{
        __m256, __m256i, _mm256_blendv_ps, _mm256_castsi256_ps, _mm256_cmpgt_epi32, _mm256_permutevar8x32_ps,
        _mm256_set1_epi32,
    };

    use bytemuck::cast;

    use crate::lanes::{LANES32, Lanes32};

    /// Half a batch: 8 outputs.
    const HALF: usize = LANES32 / 2;

    /// `ancestors − base` as 32-bit lanes, or `None` when one lies outside
    /// `base..base + 2 · HALF` (below `base` included: the subtraction wraps).
    #[target_feature(enable = "avx2")]
    fn offsets(ancestors: &[usize], base: usize) -> Option<__m256i> {
        let mut offsets = [0i32; HALF];
        for (o, &a) in offsets.iter_mut().zip(ancestors) {
            let d = a.wrapping_sub(base);
            if d >= 2 * HALF {
                return None;
            }
            *o = d as i32;
        }
        Some(cast(offsets))
    }

    /// The kernel for a whole f32 batch: when each half's ancestors lie in the
    /// 16 particles from its first one (clamped to a variable's last 16 slots),
    /// each variable's half is the permutes of those two registers blended by
    /// offset ≥ 8, and it returns true; otherwise it does nothing and returns
    /// false.
    #[target_feature(enable = "avx2")]
    pub(crate) fn gather_f32(from: &[f32], stride: usize, ancestors: &[usize], to: &mut [Lanes32]) -> bool {
        if stride < 2 * HALF {
            return false;
        }
        let bases = [0, HALF].map(|first| ancestors[first].min(stride - 2 * HALF));
        let (Some(low), Some(high)) = (
            offsets(&ancestors[..HALF], bases[0]),
            offsets(&ancestors[HALF..], bases[1]),
        ) else {
            return false;
        };
        let halves = [low, high].map(|idx| (idx, _mm256_castsi256_ps(_mm256_cmpgt_epi32(idx, _mm256_set1_epi32(7)))));
        for (v, lanes) in to.iter_mut().enumerate() {
            let variable = &from[v * stride..(v + 1) * stride];
            let mut out = [[0.0f32; HALF]; 2];
            for ((out, &(idx, second)), &base) in out.iter_mut().zip(&halves).zip(&bases) {
                let first: [f32; HALF] = variable[base..base + HALF].try_into().expect("a whole register");
                let next: [f32; HALF] = variable[base + HALF..base + 2 * HALF]
                    .try_into()
                    .expect("a whole register");
                let (first, next) = (cast::<_, __m256>(first), cast::<_, __m256>(next));
                *out = cast(_mm256_blendv_ps(
                    _mm256_permutevar8x32_ps(first, idx),
                    _mm256_permutevar8x32_ps(next, idx),
                    second,
                ));
            }
            *lanes = Lanes32(cast(out));
        }
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// Three variables of `stride` slots (offset by 1000 each, so a read from the
    /// wrong variable shows), every batch gathered by `ancestors`, against the
    /// plain formula.
    fn check(count: usize, padding: usize, ancestors: &[usize]) {
        macro_rules! check_lanes {
            ($lanes:ident, $elem:ty, $width:expr) => {
                // Padded to whole batches of this lane type, as `Particles` does.
                let stride = (count + padding).div_ceil($width) * $width;
                let from: Vec<$elem> = (0..3 * stride)
                    .map(|i| (i % stride + 1000 * (i / stride)) as $elem)
                    .collect();
                for first in (0..stride).step_by($width) {
                    let batch = &ancestors[first.min(count)..(first + $width).min(count)];
                    let mut to = [$lanes([<$elem>::NAN; $width]); 3];
                    $lanes::gather_selected(&from, stride, first, batch, &mut to);
                    for (v, lanes) in to.iter().enumerate() {
                        for l in 0..$width {
                            let a = batch.get(l).copied().unwrap_or(first + l);
                            assert_eq!(
                                lanes.0[l],
                                from[v * stride + a],
                                "variable {v}, lane {first} + {l}"
                            );
                        }
                    }
                }
            };
        }
        check_lanes!(Lanes32, f32, LANES32);
        check_lanes!(Lanes, f64, LANES);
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
            check(count, padding, &ancestors);
        }
    }

    /// The permute path itself runs (where the CPU has it): it takes dense and
    /// clamped batches and refuses wide ones, ancestors below the window and
    /// variables shorter than two registers.
    #[cfg(target_arch = "x86_64")]
    #[test]
    fn the_window_kernel_takes_the_batches_it_should() {
        if !std::arch::is_x86_feature_detected!("avx512f") {
            return;
        }
        /// Whether the kernel takes `ancestors` (checking its copy when it does).
        macro_rules! takes {
            ($lanes:ident, $elem:ty, $width:expr, $kernel:ident, $stride:expr, $ancestors:expr) => {{
                let from: Vec<$elem> = (0..2 * $stride).map(|i| i as $elem).collect();
                let ancestors: Vec<usize> = $ancestors;
                let mut to = [$lanes([<$elem>::NAN; $width]); 2];
                // SAFETY: AVX-512F was detected above.
                #[allow(unsafe_code)]
                let taken = unsafe { avx512::$kernel(&from, $stride, &ancestors, &mut to) };
                for v in 0..2 {
                    for l in 0..$width {
                        assert!(!taken || to[v].0[l] == from[v * $stride + ancestors[l]]);
                    }
                }
                taken
            }};
        }
        macro_rules! cases {
            ($lanes:ident, $elem:ty, $width:expr, $kernel:ident) => {
                // 504: the f64 layout of 500 particles (not a multiple of 16).
                for stride in [64, 504] {
                    let batch = |a: fn(usize) -> usize| (0..$width).map(a).collect::<Vec<usize>>();
                    assert!(takes!(
                        $lanes,
                        $elem,
                        $width,
                        $kernel,
                        stride,
                        batch(|l| 3 + l * 3 / 2)
                    ));
                    let tail = (0..$width).map(|l| stride - $width + l).collect();
                    assert!(takes!($lanes, $elem, $width, $kernel, stride, tail));
                    assert!(!takes!(
                        $lanes,
                        $elem,
                        $width,
                        $kernel,
                        stride,
                        batch(|l| 3 + l * 3)
                    ));
                    let below = batch(|l| if l == 5 { 2 } else { 10 + l });
                    assert!(!takes!($lanes, $elem, $width, $kernel, stride, below));
                }
                assert!(!takes!(
                    $lanes,
                    $elem,
                    $width,
                    $kernel,
                    $width,
                    (0..$width).collect()
                ));
            };
        }
        cases!(Lanes32, f32, LANES32, gather_f32);
        cases!(Lanes, f64, LANES, gather_f64);
    }

    /// The AVX2 f32 kernel itself (where the CPU has AVX2): it takes batches
    /// whose halves each lie in 16 particles, clamped at the end of a variable,
    /// and refuses a half wider than that, an ancestor below its half's window
    /// and variables shorter than 16.
    #[cfg(target_arch = "x86_64")]
    #[test]
    fn the_avx2_kernel_takes_the_batches_it_should() {
        if !std::arch::is_x86_feature_detected!("avx2") {
            return;
        }
        let takes = |stride: usize, ancestors: Vec<usize>| {
            let from: Vec<f32> = (0..2 * stride).map(|i| i as f32).collect();
            let mut to = [Lanes32([f32::NAN; LANES32]); 2];
            // SAFETY: AVX2 was detected above.
            #[allow(unsafe_code)]
            let taken = unsafe { avx2::gather_f32(&from, stride, &ancestors, &mut to) };
            for v in 0..2 {
                for l in 0..LANES32 {
                    assert!(
                        !taken || to[v].0[l] == from[v * stride + ancestors[l]],
                        "variable {v}, lane {l}"
                    );
                }
            }
            taken
        };
        let batch = |a: fn(usize) -> usize| (0..LANES32).map(a).collect::<Vec<usize>>();
        for stride in [32, 512] {
            assert!(takes(stride, batch(|l| 3 + l * 3 / 2)));
            assert!(takes(stride, batch(|l| 5 + l / 4)));
            assert!(takes(stride, (0..LANES32).map(|l| stride - LANES32 + l).collect()));
            // The first half spans 3 · 7 + 1 = 22 particles.
            assert!(!takes(stride, batch(|l| 3 + l * 3)));
            assert!(!takes(stride, batch(|l| if l == 5 { 2 } else { 10 + l })));
            assert!(!takes(stride, batch(|l| if l == 12 { 2 } else { 10 + l })));
        }
        assert!(!takes(8, (0..LANES32).map(|l| l % 8).collect()));
    }

    #[test]
    fn windows_at_the_end_of_a_variable_and_wide_spans() {
        let count = 64;
        let tail: Vec<usize> = (0..count).map(|i| count - 1 - i / 4).collect();
        let spread: Vec<usize> = (0..count).map(|i| (2 * i) % count).collect();
        let mut tail_sorted = tail.clone();
        tail_sorted.sort_unstable();
        for a in [tail, tail_sorted, spread, vec![0; count], vec![count - 1; count]] {
            check(count, 0, &a);
        }
    }
}
