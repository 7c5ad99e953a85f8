//! Fuzzing the sensor-spec and measured-variable parsers (`--sensors`, `--measure`)
//! and the checks behind the numeric flags (`--horizon`, `--dt`, `--coupling`,
//! `--omega` values, `--couple`, `--system`): never a panic, every error one line
//! naming its input, and labels that read back to the same set. Case counts are
//! listed in docs/ERRORS.md.

use netobs_dynamics::{
    ChaoticSystem, CouplingVariable, DynamicsError, Frequencies, KuramotoParams, Measurement, RosslerParams, SensorSet,
    StateLayout, TimeGrid, VarMask,
};
use netobs_topology::Graph;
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

fn assert_one_line(msg: &str) -> Result<(), TestCaseError> {
    prop_assert!(!msg.is_empty(), "empty message");
    prop_assert!(
        !msg.chars().any(char::is_control),
        "message is not one clean line: {msg:?}"
    );
    prop_assert!(!msg.contains(['\u{2028}', '\u{2029}']), "line separator in {msg:?}");
    Ok(())
}

fn layout(vars: bool, nodes: usize) -> StateLayout {
    if vars {
        StateLayout::new(nodes, &["x", "y", "z"])
    } else {
        StateLayout::new(nodes, &["x"])
    }
}

/// Text near the sensor grammar (`1,15`, `1:xz,15:y`) and arbitrary text.
fn sensor_text() -> impl Strategy<Value = String> {
    let item = "( ?(0|[1-9]|1[0-9]|[0-9]{18,24}|-1|a|1\\.5|\\+2|) ?(:[xyzwX ]{0,4})?)";
    prop_oneof![
        4 => proptest::string::string_regex(&format!("{item}(,{item}){{0,5}}")).unwrap(),
        1 => proptest::string::string_regex("[0-9,:xyz \n\r\t]{0,12}").unwrap(),
        1 => any::<String>(),
    ]
}

/// Any float, with the edge cases over-represented.
fn float() -> impl Strategy<Value = f64> {
    prop_oneof![
        Just(f64::NAN),
        Just(f64::INFINITY),
        Just(f64::NEG_INFINITY),
        Just(0.0),
        Just(-0.0),
        Just(f64::MIN_POSITIVE),
        Just(f64::MAX),
        Just(5e-324),
        -1e3..1e3_f64,
        any::<f64>(),
    ]
}

proptest! {
    #![proptest_config(config())]

    /// Any text on any layout: a valid sorted set whose label reads back to it, or
    /// a one-line error naming the sensors or the variables.
    #[test]
    fn sensor_parse_never_panics(text in sensor_text(), vars in any::<bool>(), nodes in 1usize..25, default in 0usize..3) {
        let l = layout(vars, nodes);
        let default = VarMask::single(default % l.vars_per_node());
        match SensorSet::parse(&text, default, &l) {
            Ok(set) => {
                prop_assert!(!set.is_empty());
                let ids = set.nodes();
                prop_assert!(ids.windows(2).all(|w| w[0] < w[1]) && ids.iter().all(|&i| i < nodes));
                // The label writes variables only when they differ between sensors.
                let first = set.sensors()[0].vars;
                let back = SensorSet::parse(&set.label(&l), first, &l).unwrap();
                prop_assert_eq!(&back, &set, "label {}", set.label(&l));
                prop_assert!(Measurement::new(&set, &l, 0.1).is_ok());
            }
            Err(e) => {
                let msg = e.to_string();
                assert_one_line(&msg)?;
                prop_assert!(msg.starts_with("sensors `"), "{msg}");
            }
        }
    }

    /// Every set of distinct nodes with any variables prints and reads back to itself.
    #[test]
    fn sensor_sets_round_trip(nodes in 1usize..40, picks in proptest::collection::vec((0usize..40, 1u8..8), 1..10)) {
        let l = layout(true, nodes);
        let mut seen = std::collections::BTreeMap::new();
        for (node, bits) in picks {
            seen.entry(node % nodes).or_insert(bits);
        }
        let spec: Vec<String> = seen
            .iter()
            .map(|(&node, &bits)| {
                let letters: String = ["x", "y", "z"]
                    .iter()
                    .enumerate()
                    .filter(|(v, _)| bits & (1 << v) != 0)
                    .map(|(_, n)| *n)
                    .collect();
                format!("{}:{letters}", node + 1)
            })
            .collect();
        let set = SensorSet::parse(&spec.join(","), VarMask::single(0), &l).unwrap();
        prop_assert_eq!(set.len(), seen.len());
        let back = SensorSet::parse(&set.label(&l), set.sensors()[0].vars, &l).unwrap();
        prop_assert_eq!(back, set);
    }

    /// `--measure` letters: a mask whose letters read back to it, or a one-line error.
    #[test]
    fn var_mask_never_panics(text in prop_oneof![3 => "[xyzwX ]{0,5}", 1 => any::<String>()], vars in any::<bool>()) {
        let l = layout(vars, 3);
        match VarMask::parse(&text, &l) {
            Ok(mask) => prop_assert_eq!(VarMask::parse(&mask.letters(&l), &l).unwrap(), mask),
            Err(e) => {
                let msg = e.to_string();
                assert_one_line(&msg)?;
                prop_assert!(msg.starts_with("measure `"), "{msg}");
            }
        }
    }

    /// `--horizon` and `--dt`: a grid with at least one step, or a one-line error.
    #[test]
    fn time_grid_never_panics(horizon in float(), dt in float()) {
        match TimeGrid::new(horizon, dt) {
            Ok(grid) => {
                prop_assert!(grid.steps() >= 1 && grid.dt() > 0.0 && grid.horizon().is_finite());
            }
            Err(e) => assert_one_line(&e.to_string())?,
        }
    }

    /// `--coupling`, explicit `--omega` values, `--couple`, `--system`: a model or a
    /// one-line error; explicit frequencies are used as given.
    #[test]
    fn model_checks_never_panic(
        coupling in float(),
        omega in proptest::collection::vec(float(), 0..7),
        couple in prop_oneof![Just("y".to_string()), any::<String>()],
        system in prop_oneof![
            proptest::sample::select(ChaoticSystem::NAMES.to_vec()).prop_map(String::from),
            any::<String>()
        ],
        seed in any::<u64>(),
    ) {
        let graph = Graph::from_spec_str("chain5").unwrap();
        let params = KuramotoParams { coupling, frequencies: Frequencies::Explicit(omega.clone()) };
        match params.check(&graph, seed) {
            Ok(model) => {
                prop_assert!(coupling.is_finite() && omega.len() == 5);
                prop_assert!(omega.iter().all(|w| w.is_finite()));
                drop(model);
            }
            Err(e) => assert_one_line(&e.to_string())?,
        }
        let outcome: Result<(), DynamicsError> = couple
            .parse::<CouplingVariable>()
            .and_then(|couple| RosslerParams { coupling, couple, ..RosslerParams::default() }.check(&graph).map(drop));
        if let Err(e) = outcome {
            assert_one_line(&e.to_string())?;
        }
        if let Err(e) = ChaoticSystem::by_name(&system) {
            assert_one_line(&e.to_string())?;
            prop_assert!(!ChaoticSystem::NAMES.contains(&system.as_str()));
        }
    }
}
