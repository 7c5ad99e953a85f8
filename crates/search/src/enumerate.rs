//! Candidate sensor sets: every k-subset of the nodes, for one k or a range.

use crate::SearchError;

/// The set sizes to enumerate: `2`, `1..4` (inclusive), or `all` (1..N).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SizeRange {
    pub min: usize,
    pub max: usize,
}

impl SizeRange {
    /// Parses `K`, `A..B` or `all` against N nodes.
    pub fn parse(spec: &str, nodes: usize) -> Result<Self, SearchError> {
        let err = |reason: String| SearchError::Size {
            spec: spec.to_string(),
            reason,
        };
        let number = |s: &str| {
            s.trim()
                .parse::<usize>()
                .map_err(|_| err(format!("`{s}` is not a set size (write K, A..B or all)")))
        };
        let (min, max) = if spec == "all" {
            (1, nodes)
        } else if let Some((a, b)) = spec.split_once("..") {
            (number(a)?, number(b.trim_start_matches('='))?)
        } else {
            let k = number(spec)?;
            (k, k)
        };
        if min == 0 {
            return Err(err("a sensor set needs at least one sensor (k ≥ 1)".into()));
        }
        if min > max {
            return Err(err(format!("the range is empty ({min} > {max})")));
        }
        if max > nodes {
            return Err(err(format!("k = {max} exceeds the {nodes} nodes of the graph")));
        }
        Ok(SizeRange { min, max })
    }

    /// Number of sets of every size in the range, Σ_k C(N, k).
    pub fn count(&self, nodes: usize) -> u128 {
        (self.min..=self.max).map(|k| binomial(nodes, k)).sum()
    }
}

/// C(n, k), exact in u128.
pub fn binomial(n: usize, k: usize) -> u128 {
    if k > n {
        return 0;
    }
    let k = k.min(n - k);
    (0..k).fold(1u128, |acc, i| acc * (n - i) as u128 / (i + 1) as u128)
}

/// The k-subsets of 0..n in lexicographic order.
#[derive(Debug, Clone)]
pub struct Combinations {
    n: usize,
    current: Option<Vec<usize>>,
}

impl Combinations {
    pub fn new(n: usize, k: usize) -> Self {
        Combinations {
            n,
            current: (k <= n).then(|| (0..k).collect()),
        }
    }
}

impl Iterator for Combinations {
    type Item = Vec<usize>;

    fn next(&mut self) -> Option<Vec<usize>> {
        let out = self.current.clone()?;
        let c = self.current.as_mut().expect("checked above");
        let k = c.len();
        // Rightmost position that can still move right.
        match (0..k).rev().find(|&i| c[i] < self.n - k + i) {
            Some(i) => {
                c[i] += 1;
                for j in i + 1..k {
                    c[j] = c[j - 1] + 1;
                }
            }
            None => self.current = None,
        }
        Some(out)
    }
}

/// Every set with size in `sizes`, smaller sizes first, lexicographic within a size.
pub fn all_sets(nodes: usize, sizes: SizeRange) -> impl Iterator<Item = Vec<usize>> {
    (sizes.min..=sizes.max).flat_map(move |k| Combinations::new(nodes, k))
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn chain15_pairs_are_105_in_lexicographic_order() {
        let sets: Vec<Vec<usize>> = Combinations::new(15, 2).collect();
        assert_eq!(sets.len(), 105);
        assert_eq!(sets[0], vec![0, 1]);
        assert_eq!(sets[13], vec![0, 14]);
        assert_eq!(sets[14], vec![1, 2]);
        assert_eq!(sets[104], vec![13, 14]);
        assert!(sets.windows(2).all(|w| w[0] < w[1]));
    }

    #[test]
    fn all_non_empty_sets_of_four_nodes_are_fifteen() {
        let r = SizeRange::parse("all", 4).unwrap();
        assert_eq!(all_sets(4, r).count(), 15);
        assert_eq!(r.count(4), 15);
    }

    #[test]
    fn size_specs_are_checked() {
        assert_eq!(SizeRange::parse("1..4", 10).unwrap(), SizeRange { min: 1, max: 4 });
        assert!(
            SizeRange::parse("0", 5)
                .unwrap_err()
                .to_string()
                .contains("at least one")
        );
        assert!(SizeRange::parse("6", 5).unwrap_err().to_string().contains("exceeds"));
        assert!(SizeRange::parse("3..2", 5).unwrap_err().to_string().contains("empty"));
        assert!(
            SizeRange::parse("x", 5)
                .unwrap_err()
                .to_string()
                .contains("not a set size")
        );
    }

    proptest! {
        #[test]
        fn counts_equal_binomials_and_sets_are_distinct(n in 1usize..12, k in 1usize..12) {
            prop_assume!(k <= n);
            let sets: Vec<Vec<usize>> = Combinations::new(n, k).collect();
            prop_assert_eq!(sets.len() as u128, binomial(n, k));
            for s in &sets {
                prop_assert_eq!(s.len(), k);
                prop_assert!(s.windows(2).all(|w| w[0] < w[1]));
                prop_assert!(s.iter().all(|&i| i < n));
            }
            let mut dedup = sets.clone();
            dedup.dedup();
            prop_assert_eq!(dedup.len(), sets.len());
        }
    }
}
