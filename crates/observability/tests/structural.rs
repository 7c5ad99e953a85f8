//! Structural observability: dependency graphs, reachability, generic rank and the
//! minimum number of sensors.

use netobs_dynamics::{ChaoticSystem, KuramotoParams, RosslerParams};
use netobs_observability::{DependencyGraph, delta_o};
use netobs_topology::Graph;

fn kuramoto(spec: &str) -> netobs_dynamics::Kuramoto {
    KuramotoParams::default()
        .check(&Graph::from_spec_str(spec).unwrap(), 0)
        .unwrap()
}

/// x₀ → x₁ → … → x_{n−1}: f_{i+1} depends on x_i only.
fn chain(n: usize, first: usize) -> Vec<(usize, usize)> {
    (first..first + n - 1).map(|i| (i + 1, i)).collect()
}

#[test]
fn sparsity_from_ad_is_the_model_pattern() {
    let r = DependencyGraph::from_field(&ChaoticSystem::by_name("rossler").unwrap(), 7).unwrap();
    assert_eq!(r.pattern(), vec![(0, 1), (0, 2), (1, 0), (1, 1), (2, 0), (2, 2)]);
    let c = DependencyGraph::from_field(&ChaoticSystem::by_name("chua").unwrap(), 7).unwrap();
    assert_eq!(c.pattern(), vec![(0, 0), (0, 1), (1, 0), (1, 1), (1, 2), (2, 1)]);
    let k = DependencyGraph::from_field(&kuramoto("chain4"), 7).unwrap();
    let mut expected = vec![
        (0, 0),
        (0, 1),
        (1, 0),
        (1, 1),
        (1, 2),
        (2, 1),
        (2, 2),
        (2, 3),
        (3, 2),
        (3, 3),
    ];
    expected.sort_unstable();
    assert_eq!(k.pattern(), expected);
    // Rössler chain3 coupled through y: y_i depends on y_j of its neighbours only.
    let net = RosslerParams::default()
        .check(&Graph::from_spec_str("chain3").unwrap())
        .unwrap();
    let p = DependencyGraph::from_field(&net, 7).unwrap().pattern();
    assert!(p.contains(&(1, 4)) && p.contains(&(4, 1)) && p.contains(&(7, 4)));
    assert!(!p.contains(&(1, 7)) && !p.contains(&(0, 3)) && !p.contains(&(4, 5)));
}

#[test]
fn kuramoto_chain_measured_at_one_end_is_structurally_observable() {
    let d = DependencyGraph::from_field(&kuramoto("chain4"), 1).unwrap();
    assert_eq!(d.components(), &[vec![0, 1, 2, 3]]);
    assert!(d.is_structurally_observable(&[0]).unwrap());
    assert!(d.is_structurally_observable(&[3]).unwrap());
    assert_eq!(d.minimum_sensors(), 1);
}

#[test]
fn kuramoto_star_measured_at_a_leaf_is_structurally_observable() {
    // The issue expected "not observable". Under the structural definition it is: the
    // undirected coupling makes the dependency graph one SCC, and every ẋ_i depends on
    // x_i, so [A; C] has full generic rank. Generic frequencies break the leaves'
    // symmetry, and δ_o confirms local observability (small, but resolved).
    let k = kuramoto("star5");
    let d = DependencyGraph::from_field(&k, 1).unwrap();
    let check = d.check(&[1]).unwrap();
    assert!(check.unreached.is_empty());
    assert_eq!(check.generic_rank, 5);
    assert!(check.is_observable());
    let local = delta_o(&k, &[0.1, 0.5, -0.3, 1.2, 2.0], &[1]).unwrap();
    assert!(local.resolvable && local.eig > 0.0, "{local:?}");
}

#[test]
fn a_contraction_defeats_reachability_alone() {
    // ẋ₀ = x₁ + x₂ + x₃ + x₄, leaves constant: y = x₀ sees only the leaves' sum.
    let d = DependencyGraph::from_pattern(5, (1..5).map(|j| (0, j))).unwrap();
    let hub = d.check(&[0]).unwrap();
    assert!(hub.unreached.is_empty());
    assert_eq!(hub.generic_rank, 2);
    assert!(!hub.is_observable());
    assert!(!d.is_structurally_observable(&[1, 2, 3, 4]).unwrap());
    assert!(d.is_structurally_observable(&[0, 1, 2, 3]).unwrap());
    assert_eq!(d.minimum_sensors(), 4);
}

#[test]
fn minimum_sensors_of_directed_chains() {
    let one = DependencyGraph::from_pattern(6, chain(6, 0)).unwrap();
    assert_eq!(one.minimum_sensors(), 1);
    assert_eq!(one.components().len(), 6);
    assert_eq!(one.sink_components().collect::<Vec<_>>(), vec![&[5][..]]);
    assert!(one.is_structurally_observable(&[5]).unwrap());
    let start = one.check(&[0]).unwrap();
    assert_eq!(start.unreached, vec![1, 2, 3, 4, 5]);

    let two = DependencyGraph::from_pattern(7, chain(3, 0).into_iter().chain(chain(4, 3))).unwrap();
    assert_eq!(two.minimum_sensors(), 2);
    assert!(!two.is_structurally_observable(&[6]).unwrap());
    assert!(two.is_structurally_observable(&[2, 6]).unwrap());

    // A cycle feeding a chain: one sink, one sensor at the chain's end.
    let fed = DependencyGraph::from_pattern(5, [(1, 0), (0, 1), (2, 1), (3, 2), (4, 3)]).unwrap();
    assert_eq!(fed.components()[0], vec![0, 1]);
    assert_eq!(fed.minimum_sensors(), 1);
    assert!(DependencyGraph::from_pattern(3, [(0, 3)]).is_err());
}
