//! [`Aligned`]: buffers whose values start on a 64-byte boundary, a cache line
//! and one AVX-512 register, so that the vectorised loops over them never load
//! or store across two lines, wherever the allocator would have put a `Vec`.

use aligned_vec::{AVec, ConstAlign};

/// A buffer from a 64-byte boundary (`aligned-vec`'s `AVec`; it derefs to a slice).
pub type Aligned<E> = AVec<E, ConstAlign<64>>;

/// `len` copies of `value` in an [`Aligned`] buffer.
pub fn aligned<E: Copy>(len: usize, value: E) -> Aligned<E> {
    AVec::from_iter(64, std::iter::repeat_n(value, len))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn starts_on_a_cache_line_and_clones_keep_values_and_alignment() {
        for len in [0, 1, 15, 16, 500] {
            let mut a = aligned(len, 0.5f64);
            assert_eq!(a.len(), len);
            assert!((a.as_ptr() as usize).is_multiple_of(64), "len {len}");
            for (i, x) in a.iter_mut().enumerate() {
                *x = i as f64;
            }
            let b = a.clone();
            assert_eq!(&*b, &*a);
            assert!((b.as_ptr() as usize).is_multiple_of(64));
        }
        assert!(aligned(7, 1.0f64).iter().all(|&x| x == 1.0));
    }
}
