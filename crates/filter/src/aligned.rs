//! [`Aligned`]: a buffer whose values start on a 64-byte boundary, a cache line
//! and one AVX-512 register, so that the vectorised loops over it never load or
//! store across two lines.

use std::ops::{Deref, DerefMut};

/// `len` values of `E` from a 64-byte boundary: a `Vec` with room to spare,
/// seen from its first aligned element.
#[derive(Debug)]
pub struct Aligned<E> {
    storage: Vec<E>,
    start: usize,
    len: usize,
}

impl<E: Copy> Aligned<E> {
    /// `len` copies of `value`.
    pub fn new(len: usize, value: E) -> Self {
        let slack = (64 / size_of::<E>().max(1)).max(1);
        let storage = vec![value; len + slack];
        // `align_offset` may decline (usize::MAX); the buffer is then merely unaligned.
        let start = storage.as_ptr().align_offset(64).min(slack);
        Aligned { storage, start, len }
    }
}

impl<E: Copy + Default> Clone for Aligned<E> {
    /// A copy in a buffer of its own, aligned anew.
    fn clone(&self) -> Self {
        let mut copy = Aligned::new(self.len, E::default());
        copy.copy_from_slice(self);
        copy
    }
}

impl<E> Deref for Aligned<E> {
    type Target = [E];
    fn deref(&self) -> &[E] {
        &self.storage[self.start..self.start + self.len]
    }
}

impl<E> DerefMut for Aligned<E> {
    fn deref_mut(&mut self) -> &mut [E] {
        &mut self.storage[self.start..self.start + self.len]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn starts_on_a_cache_line_and_clones_keep_values_and_alignment() {
        for len in [0, 1, 15, 16, 500] {
            let mut a = Aligned::new(len, 0.5f64);
            assert_eq!(a.len(), len);
            assert!((a.as_ptr() as usize).is_multiple_of(64), "len {len}");
            for (i, x) in a.iter_mut().enumerate() {
                *x = i as f64;
            }
            let b = a.clone();
            assert_eq!(&*b, &*a);
            assert!((b.as_ptr() as usize).is_multiple_of(64));
        }
        assert!(Aligned::new(7, 1.0f64).iter().all(|&x| x == 1.0));
    }
}
