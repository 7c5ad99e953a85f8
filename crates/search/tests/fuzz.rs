//! Fuzzing the `--k` parser ([`SizeRange::parse`]) and the set counts behind it:
//! never a panic, every error one line naming the spec, and printed ranges read
//! back to themselves. Case counts are listed in docs/ERRORS.md.

use netobs_search::{SizeRange, binomial};
use proptest::prelude::*;

/// Cases of each property below (docs/ERRORS.md adds them up).
const CASES: u32 = 10_000;

fn config() -> ProptestConfig {
    ProptestConfig {
        cases: CASES,
        failure_persistence: None,
        ..ProptestConfig::default()
    }
}

/// Strings near the grammar (`K`, `A..B`, `A..=B`, `all`) and arbitrary text.
fn spec_text() -> impl Strategy<Value = String> {
    prop_oneof![
        "[0-9]{0,3}",
        "[ \t]?[0-9]{0,3}(\\.\\.=?|\\.\\.\\.|\\.)[0-9]{0,3}[ \t]?",
        "[ ]?(all|ALL|al|alll)[ \n]?",
        "[0-9.=a-z \n\r\t+-]{0,12}",
        "[0-9]{18,25}(\\.\\.[0-9]{1,25})?",
        any::<String>(),
    ]
}

fn assert_one_line(msg: &str) -> Result<(), TestCaseError> {
    prop_assert!(!msg.is_empty(), "empty message");
    prop_assert!(!msg.contains(['\n', '\r']), "message is not one line: {msg:?}");
    prop_assert!(!msg.chars().any(char::is_control), "control character in {msg:?}");
    Ok(())
}

proptest! {
    #![proptest_config(config())]

    /// Any text, any node count: Ok with 1 ≤ min ≤ max ≤ N, or a one-line error
    /// that starts by naming the flag.
    #[test]
    fn size_parse_never_panics(spec in spec_text(), nodes in 0usize..200) {
        match SizeRange::parse(&spec, nodes) {
            Ok(r) => {
                prop_assert!(1 <= r.min && r.min <= r.max && r.max <= nodes, "{spec:?}: {r:?}");
                prop_assert!(r.count(nodes) >= 1);
            }
            Err(e) => {
                let msg = e.to_string();
                assert_one_line(&msg)?;
                prop_assert!(msg.starts_with("k `"), "{msg}");
            }
        }
    }

    /// Every valid range, written each way the parser accepts, parses to itself,
    /// and its printed form reads back to the same range.
    #[test]
    fn size_ranges_round_trip(nodes in 1usize..1_000_000, a in 0usize..1_000_000, b in 0usize..1_000_000) {
        let (min, max) = (1 + a % nodes, 1 + b % nodes);
        let (min, max) = (min.min(max), min.max(max));
        let range = SizeRange { min, max };
        for text in [format!("{min}..{max}"), format!(" {min}..={max} "), range.to_string()] {
            prop_assert_eq!(SizeRange::parse(&text, nodes).unwrap(), range, "{}", text);
        }
        if min == max {
            prop_assert_eq!(SizeRange::parse(&min.to_string(), nodes).unwrap(), range);
        }
        prop_assert_eq!(SizeRange::parse("all", nodes).unwrap(), SizeRange { min: 1, max: nodes });
        // Counting never panics, even where C(N, k) does not fit in u128.
        let count = range.count(nodes);
        prop_assert!(count >= binomial(nodes, min));
    }

    /// C(n, k) by the multiplicative formula equals Pascal's rule (exact or both
    /// saturated), for sizes far beyond u128.
    #[test]
    fn binomial_obeys_pascal(n in 1usize..2000, k in 1usize..2000) {
        let k = k % (n + 1);
        prop_assume!(k >= 1);
        let rule = binomial(n - 1, k - 1).saturating_add(binomial(n - 1, k));
        prop_assert_eq!(binomial(n, k), rule, "C({}, {})", n, k);
        prop_assert_eq!(binomial(n, k), binomial(n, n - k));
    }
}
