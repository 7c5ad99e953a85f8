//! The declared symmetry of an edge aggregate checked numerically at load time.

use rand::RngExt;
use rand_distr::{Distribution, Normal, Uniform};

use super::{EdgeParameterSpec, NodeParameterSpec, Symmetry, Values};
use crate::program::{BLOCK, Loader, Program, Source};
use crate::stream::seeded;

/// One edge's values for the load-time checks: both ends' variables and
/// per-node parameters, and the arc's quantities (weight, edge parameters).
struct PairLoader<'a> {
    own: &'a [f64],
    neighbour: &'a [f64],
    own_params: &'a [f64],
    neighbour_params: &'a [f64],
    edge: &'a [f64],
}

impl Loader<f64> for PairLoader<'_> {
    fn load(&self, source: Source, out: &mut [f64]) {
        let v = match source {
            Source::Var(..) | Source::Difference { .. } => source.at_edge(self.own, self.neighbour),
            Source::Param(p, side) => side.pick(self.own_params, self.neighbour_params)[p],
            Source::Edge(k) => self.edge[k],
            Source::Aggregate(_) => unreachable!("edge programs read no aggregates"),
            Source::End(..) => unreachable!("checked before the split"),
        };
        out.fill(v);
    }
}

/// Checks numerically that g has the declared symmetry: at 64 random pairs of
/// ends (variables U(−2, 2), parameters drawn as declared) with one arc's
/// quantities (weight and edge parameters U(−2, 2), or an edge parameter's
/// default) for both directions, g(x_j, x_i) and g(x_i, x_j) must agree
/// (symmetric) or cancel (antisymmetric) to 1e-9 relative; pairs where g is not
/// finite are skipped.
pub(super) fn check_symmetry(
    program: &Program,
    symmetry: Symmetry,
    vars: usize,
    parameters: &[NodeParameterSpec],
    edge_parameters: &[EdgeParameterSpec],
) -> Result<(), String> {
    let sign = match symmetry {
        Symmetry::General => return Ok(()),
        Symmetry::Antisymmetric => -1.0,
        Symmetry::Symmetric => 1.0,
    };
    let mut rng = seeded(0x5e11_7e57);
    let mut regs = vec![[0.0; BLOCK]; program.registers()];
    let out = program.outputs()[0];
    let eval = |loader: &PairLoader<'_>, regs: &mut Vec<[f64; BLOCK]>| {
        program.run(regs, 1, loader);
        regs[out][0]
    };
    for _ in 0..64 {
        let mut draw_state = || (0..vars).map(|_| rng.random_range(-2.0..2.0)).collect::<Vec<f64>>();
        let (a, b) = (draw_state(), draw_state());
        let pa: Vec<f64> = parameters.iter().map(|p| sample_one(&p.values, &mut rng)).collect();
        let pb: Vec<f64> = parameters.iter().map(|p| sample_one(&p.values, &mut rng)).collect();
        let mut edge = vec![rng.random_range(-2.0..2.0)];
        edge.extend(
            edge_parameters
                .iter()
                .map(|e| e.default.unwrap_or_else(|| rng.random_range(-2.0..2.0))),
        );
        let forward = eval(
            &PairLoader {
                own: &a,
                neighbour: &b,
                own_params: &pa,
                neighbour_params: &pb,
                edge: &edge,
            },
            &mut regs,
        );
        let backward = eval(
            &PairLoader {
                own: &b,
                neighbour: &a,
                own_params: &pb,
                neighbour_params: &pa,
                edge: &edge,
            },
            &mut regs,
        );
        if !(forward.is_finite() && backward.is_finite()) {
            continue;
        }
        let tolerance = 1e-9 * (1.0 + forward.abs() + backward.abs());
        if (forward - sign * backward).abs() > tolerance {
            // At this point the other symmetry may hold; suggest it, else general.
            let other = if (forward + sign * backward).abs() <= tolerance {
                if sign < 0.0 {
                    Symmetry::Symmetric
                } else {
                    Symmetry::Antisymmetric
                }
            } else {
                Symmetry::General
            };
            return Err(format!(
                "declared {} but g(x_j, x_i) = {forward:.6} and g(x_i, x_j) = {backward:.6} at x_i = {a:.3?}, x_j = {b:.3?} (declare symmetry = \"{}\")",
                symmetry.name(),
                other.name()
            ));
        }
    }
    Ok(())
}

/// One value as a per-node parameter could take it (for the checks above).
fn sample_one(values: &Values, rng: &mut impl rand::Rng) -> f64 {
    match values {
        Values::List(v) | Values::Reference { values: v, .. } if !v.is_empty() => v[rng.random_range(0..v.len())],
        Values::List(_) | Values::Reference { .. } => 0.0,
        Values::Linspace(a, b) | Values::Uniform(a, b) => {
            let (lo, hi) = (a.min(*b), a.max(*b));
            if lo == hi {
                lo
            } else {
                Uniform::new(lo, hi).expect("lo < hi").sample(rng)
            }
        }
        Values::Normal(m, s) => Normal::new(*m, *s).expect("sd ≥ 0").sample(rng),
        Values::Attribute { default: Some(d), .. } => *d,
        Values::Attribute { default: None, .. } => rng.random_range(-2.0..2.0),
    }
}
