//! Candidate sensor sets: every k-subset of the nodes, for one k or a range.

use crate::SearchError;

/// The set sizes to enumerate: `2`, `1..4` (inclusive), or `all` (1..N).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SizeRange {
    pub min: usize,
    pub max: usize,
}

impl SizeRange {
    /// Parses `K`, `A..B` (also `A..=B`; both inclusive) or `all` against N nodes;
    /// surrounding whitespace is ignored. Every error message is one line.
    pub fn parse(spec: &str, nodes: usize) -> Result<Self, SearchError> {
        let err = |reason: String| SearchError::Size {
            spec: spec.escape_debug().to_string(),
            reason,
        };
        let number = |s: &str| {
            let s = s.trim();
            match s.parse::<usize>() {
                Ok(k) => Ok(k),
                // All digits but too large for usize: certainly more than the nodes.
                Err(_) if !s.is_empty() && s.bytes().all(|b| b.is_ascii_digit()) => {
                    Err(err(format!("k = {s} exceeds the {nodes} nodes of the graph")))
                }
                Err(_) => Err(err(format!(
                    "`{}` is not a set size (write K, A..B or all)",
                    s.escape_debug()
                ))),
            }
        };
        let trimmed = spec.trim();
        let (min, max) = if trimmed == "all" {
            (1, nodes)
        } else if let Some((a, b)) = trimmed.split_once("..") {
            (number(a)?, number(b.strip_prefix('=').unwrap_or(b))?)
        } else {
            let k = number(trimmed)?;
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

    /// Number of sets of every size in the range, Σ_k C(N, k), saturating at
    /// `u128::MAX` (as [`binomial`] does).
    pub fn count(&self, nodes: usize) -> u128 {
        let mut sum = 0u128;
        for k in self.min..=self.max {
            sum = sum.saturating_add(binomial(nodes, k));
            if sum == u128::MAX {
                break;
            }
        }
        sum
    }
}

/// `K` for a single size, else `A..B`; [`SizeRange::parse`] reads it back.
impl std::fmt::Display for SizeRange {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if self.min == self.max {
            write!(f, "{}", self.min)
        } else {
            write!(f, "{}..{}", self.min, self.max)
        }
    }
}

/// C(n, k), exact in u128, or `u128::MAX` when it does not fit (e.g. C(200, 100)).
pub fn binomial(n: usize, k: usize) -> u128 {
    if k > n {
        return 0;
    }
    let k = k.min(n - k);
    let mut acc = 1u128;
    for i in 0..k {
        // acc = C(n, i); C(n, i + 1) = acc · (n − i) / (i + 1), divided before
        // multiplying so that no intermediate exceeds the result: with g =
        // gcd(acc, i + 1), (i + 1) / g divides n − i.
        let (num, den) = ((n - i) as u128, (i + 1) as u128);
        let g = gcd(acc, den);
        match (acc / g).checked_mul(num / (den / g)) {
            Some(next) => acc = next,
            // C(n, j) grows with j up to n / 2, so C(n, k) overflows too.
            None => return u128::MAX,
        }
    }
    acc
}

fn gcd(mut a: u128, mut b: u128) -> u128 {
    while b != 0 {
        (a, b) = (b, a % b);
    }
    a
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

    #[test]
    fn binomials_are_exact_until_they_saturate() {
        // Pascal's triangle with saturating sums: exact while C(n, k) fits in u128
        // (then both terms fit), u128::MAX once it does not.
        let mut row = vec![1u128];
        for n in 1..=300usize {
            let mut next = vec![1u128; n + 1];
            for k in 1..n {
                next[k] = row[k - 1].saturating_add(row[k]);
            }
            row = next;
            for (k, &expected) in row.iter().enumerate() {
                assert_eq!(binomial(n, k), expected, "C({n}, {k})");
            }
        }
        assert_eq!(binomial(130, 65), 95067625827960698145584333020095113100);
        assert_eq!(binomial(200, 100), u128::MAX);
        assert_eq!(binomial(1_000_000, 500_000), u128::MAX);
        assert_eq!(binomial(5, 6), 0);
        let all = SizeRange::parse("all", 200).unwrap();
        assert_eq!(all.count(200), u128::MAX);
        assert_eq!(SizeRange::parse("all", 4).unwrap().count(4), 15);
    }

    #[test]
    fn size_spec_messages_are_one_line_and_name_the_spec() {
        let msg = |s: &str| SizeRange::parse(s, 5).unwrap_err().to_string();
        assert_eq!(msg("7"), "k `7`: k = 7 exceeds the 5 nodes of the graph");
        assert_eq!(
            msg("99999999999999999999"),
            "k `99999999999999999999`: k = 99999999999999999999 exceeds the 5 nodes of the graph"
        );
        assert_eq!(
            msg("2\n3"),
            "k `2\\n3`: `2\\n3` is not a set size (write K, A..B or all)"
        );
        assert_eq!(msg("..3"), "k `..3`: `` is not a set size (write K, A..B or all)");
        assert_eq!(SizeRange::parse(" all ", 5).unwrap(), SizeRange { min: 1, max: 5 });
        assert_eq!(SizeRange::parse("2..=3", 5).unwrap(), SizeRange { min: 2, max: 3 });
        assert_eq!(SizeRange::parse("2..3", 5).unwrap().to_string(), "2..3");
        assert_eq!(SizeRange::parse("3..3", 5).unwrap().to_string(), "3");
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
