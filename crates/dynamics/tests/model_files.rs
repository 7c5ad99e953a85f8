//! Model files against the compiled models they restate, and the compiler's
//! aggregates, parameters and errors.

use std::sync::Arc;

use netobs_dynamics::{
    DynamicsError, KuramotoParams, Model, ModelSpec, RosslerParams, TimeGrid, VectorField, simulate,
};
use netobs_topology::{Graph, ReadOptions};

fn library(name: &str) -> Arc<ModelSpec> {
    let path = format!("{}/../../configs/models/{name}.toml", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).unwrap();
    Arc::new(ModelSpec::parse(&path, &text).unwrap())
}

fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

/// Graphs with more edges than a block, isolated nodes and a single node.
fn graphs() -> Vec<Graph> {
    let mut out: Vec<Graph> = ["chain15", "ring6", "complete9", "grid3x4", "ba:40:2:3"]
        .iter()
        .map(|s| Graph::from_spec_str(s).unwrap())
        .collect();
    out.push(Graph::from_edge_list("isolated", "1 2\n2 3\n1 3\n4 6\n").unwrap());
    out.push(Graph::from_edges("one", 1, &[]).unwrap());
    out
}

fn states(dim: usize, count: usize) -> Vec<Vec<f64>> {
    (0..count)
        .map(|s| {
            (0..dim)
                .map(|i| ((i * 7 + s * 13) as f64 * 0.731).sin() * 3.0)
                .collect()
        })
        .collect()
}

/// The file model equals the built-in on `g`, bit for bit: layout, node
/// parameter, f at a few states, initial state and the RK4 truth over `grid`.
fn assert_equal_bits(file: &Model, builtin: &Model, g: &Graph, grid: TimeGrid) {
    assert_eq!(file.layout(), builtin.layout());
    assert_eq!(file.node_parameter(), builtin.node_parameter(), "{}", g.name());
    for x in states(builtin.dim(), 5) {
        assert_eq!(
            bits(&file.eval_alloc(&x)),
            bits(&builtin.eval_alloc(&x)),
            "{}",
            g.name()
        );
    }
    let x0 = builtin.initial_state(9);
    assert_eq!(bits(&file.initial_state(9)), bits(&x0));
    assert_eq!(simulate(file, &x0, grid), simulate(builtin, &x0, grid), "{}", g.name());
}

/// kuramoto.toml computes the built-in Kuramoto's bits (same operations in the
/// same order) wherever its reference ω covers N (N ≤ 15).
#[test]
fn kuramoto_file_equals_the_builtin_bit_for_bit() {
    let spec = library("kuramoto");
    for g in graphs().into_iter().filter(|g| g.node_count() <= 15) {
        let builtin = Model::Kuramoto(KuramotoParams::default().check(&g, 5).unwrap());
        let file = Model::File(spec.bind(&g, 5).unwrap());
        assert_equal_bits(&file, &builtin, &g, TimeGrid::new(20.0, 0.1).unwrap());
    }
}

#[test]
fn rossler_file_equals_the_builtin_bit_for_bit() {
    let spec = library("rossler");
    for g in graphs() {
        let builtin = Model::Rossler(RosslerParams::default().check(&g).unwrap());
        let file = Model::File(spec.bind(&g, 5).unwrap());
        assert_equal_bits(&file, &builtin, &g, TimeGrid::new(5.0, 0.01).unwrap());
    }
}

/// Weighted digraphs: lone arcs one way, pairs with one weight, negative
/// weights, a node no arc enters, more arcs than a block.
fn weighted_digraphs() -> Vec<Graph> {
    let directed = |name: &str, text: &str| {
        let options = ReadOptions {
            directed: true,
            ..ReadOptions::default()
        };
        Graph::from_edge_list_with(name, text, &options).unwrap()
    };
    // der:15:0.25:4's arcs with weights from a formula (some negative), plus 3 → 4 and
    // 4 → 3 with one weight (a pair).
    let der = Graph::from_spec_str("der:15:0.25:4").unwrap();
    let mut text: String = der
        .arcs()
        .iter()
        .filter(|a| !matches!((a.source, a.target), (2, 3) | (3, 2)))
        .map(|a| {
            let w = ((a.source * 3 + a.target * 5) % 7) as f64 * 0.25 - 0.5;
            let w = if w == 0.0 { 1.5 } else { w };
            format!("{} {} {w}\n", a.source + 1, a.target + 1)
        })
        .collect();
    text.push_str("3 4 0.75\n4 3 0.75\n");
    vec![
        directed("chain-forward", "1 2 2\n2 3 0.5\n3 4 -1\n4 5 1\n"),
        directed("weighted-der", &text),
        Graph::from_edge_list("weighted-ring", "1 2 0.5\n2 3 2\n3 4 -0.25\n4 5 1\n5 1 3\n").unwrap(),
    ]
}

/// kuramoto.toml and rossler.toml, which couple through `weight`, compute the
/// built-ins' bits on weighted digraphs too (pairs once, then lone arcs).
#[test]
fn file_models_equal_the_builtins_on_weighted_digraphs() {
    for g in weighted_digraphs() {
        let builtin = Model::Kuramoto(KuramotoParams::default().check(&g, 5).unwrap());
        let file = Model::File(library("kuramoto").bind(&g, 5).unwrap());
        assert_equal_bits(&file, &builtin, &g, TimeGrid::new(20.0, 0.1).unwrap());
        let builtin = Model::Rossler(RosslerParams::default().check(&g).unwrap());
        let file = Model::File(library("rossler").bind(&g, 5).unwrap());
        assert_equal_bits(&file, &builtin, &g, TimeGrid::new(5.0, 0.01).unwrap());
    }
}

/// ẋ_i of Kuramoto on a digraph is ω_i + ρ Σ_j w_ij sin(x_j − x_i) over the arcs
/// into i, written out here from the arc list (to rounding: the model sums pairs first).
#[test]
fn kuramoto_reads_the_arcs_into_each_node() {
    for g in weighted_digraphs() {
        let k = KuramotoParams {
            coupling: 0.3,
            ..KuramotoParams::default()
        }
        .check(&g, 5)
        .unwrap();
        for x in states(g.node_count(), 3) {
            let mut expected: Vec<f64> = vec![0.0; g.node_count()];
            for a in g.arcs() {
                expected[a.target] += a.weight * (x[a.source] - x[a.target]).sin();
            }
            for (e, w) in expected.iter_mut().zip(k.omega()) {
                *e = w + 0.3 * *e;
            }
            let got = k.eval_alloc(&x);
            for (i, (a, b)) in got.iter().zip(&expected).enumerate() {
                assert!((a - b).abs() < 1e-12, "{} node {}: {a} vs {b}", g.name(), i + 1);
            }
        }
    }
}

/// An undirected graph and its two-arc digraph are one graph; all-ones weights
/// are no weights: the same f, bit for bit. Weights ×2 are coupling ×2, bit for
/// bit (a power of two scales exactly).
#[test]
fn undirected_equals_both_arcs_and_unit_weights_equal_none() {
    let plain = Graph::from_spec_str("ba:30:2:7").unwrap();
    let list = |w: &str, both: bool| {
        plain
            .edges()
            .iter()
            .flat_map(|&(u, v)| {
                let mut lines = vec![format!("{} {} {w}\n", u + 1, v + 1)];
                if both {
                    lines.push(format!("{} {} {w}\n", v + 1, u + 1));
                }
                lines
            })
            .collect::<String>()
    };
    let options = ReadOptions {
        directed: true,
        ..ReadOptions::default()
    };
    let arcs = Graph::from_edge_list_with("arcs", &list("1", true), &options).unwrap();
    let ones = Graph::from_edge_list("ones", &list("1.0", false)).unwrap();
    let twos = Graph::from_edge_list("twos", &list("2", false)).unwrap();
    let kuramoto = |g: &Graph, coupling: f64| {
        Model::Kuramoto(
            KuramotoParams {
                coupling,
                ..KuramotoParams::default()
            }
            .check(g, 1)
            .unwrap(),
        )
    };
    let rossler = |g: &Graph, coupling: f64| {
        Model::Rossler(
            RosslerParams {
                coupling,
                ..RosslerParams::default()
            }
            .check(g)
            .unwrap(),
        )
    };
    for model in [kuramoto, rossler] {
        let reference = model(&plain, 0.1);
        for x in states(reference.dim(), 4) {
            let f = bits(&reference.eval_alloc(&x));
            assert_eq!(bits(&model(&arcs, 0.1).eval_alloc(&x)), f);
            assert_eq!(bits(&model(&ones, 0.1).eval_alloc(&x)), f);
            let doubled = bits(&model(&plain, 0.2).eval_alloc(&x));
            assert_eq!(bits(&model(&twos, 0.1).eval_alloc(&x)), doubled);
        }
    }
}

/// A parameter read from a node attribute, an edge parameter read from an edge
/// attribute: the model sees exactly those values, and a node lacking one is named.
#[test]
fn parameters_come_from_node_and_edge_attributes() {
    let graphml = r#"<graphml>
  <key id="p" for="node" attr.name="power" attr.type="double"/>
  <key id="g" for="edge" attr.name="gap" attr.type="double"/>
  <graph edgedefault="directed">
    <node id="a"><data key="p">0.5</data></node><node id="b"><data key="p">-0.25</data></node>
    <node id="c"><data key="p">2</data></node>
    <edge source="a" target="b"><data key="g">3</data></edge>
    <edge source="c" target="b" directed="false"><data key="g">-1</data></edge>
  </graph>
</graphml>"#;
    let g = Graph::from_file_text("g.graphml", graphml).unwrap();
    let spec = model(
        "variables = [\"x\"]\n[parameters]\nP = { attribute = \"power\" }\n[edge_parameters]\nc = { attribute = \"gap\" }\n[aggregates]\ns = { sum = \"c * weight * (x_j - x_i)\", symmetry = \"antisymmetric\" }\n[equations]\nx = \"P + s\"\n",
    )
    .unwrap();
    let f = Model::File(spec.bind(&g, 0).unwrap());
    let x = [1.0, 2.0, 4.0];
    // a: P = 0.5, no inputs; b: −0.25 + 3 (x_a − x_b) − (x_c − x_b) = −0.25 − 3 − 2;
    // c: 2 − (x_b − x_c) = 2 + 2.
    assert_eq!(f.eval_alloc(&x), vec![0.5, -0.25 - 3.0 - 2.0, 2.0 + 2.0]);
    let missing = graphml.replace("<data key=\"p\">2</data>", "");
    let err = spec
        .bind(&Graph::from_file_text("g.graphml", &missing).unwrap(), 0)
        .unwrap_err()
        .to_string();
    assert_eq!(
        err,
        "model file `test.toml` line 3, column 5: parameter `P`: node c has no node attribute `power` (give the others \
         a value, or a default)"
    );
    let err = spec
        .bind(&Graph::from_spec_str("chain3").unwrap(), 0)
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("the graph has no node attribute `power` (it has no numeric node attributes)"),
        "{err}"
    );
    let defaulted = model(
        "variables = [\"x\"]\n[parameters]\nP = { attribute = \"power\", default = 7 }\n[equations]\nx = \"P\"\n",
    )
    .unwrap();
    let f = Model::File(
        defaulted
            .bind(&Graph::from_file_text("g.graphml", &missing).unwrap(), 0)
            .unwrap(),
    );
    assert_eq!(f.eval_alloc(&x), vec![0.5, -0.25, 7.0]);
}

/// Beyond the reference list the frequencies are seeded draws N(1, 0.03²): the
/// same for the same seed, different for another, close to 1 on average.
#[test]
fn drawn_parameters_follow_the_seed() {
    let spec = library("kuramoto");
    let g = Graph::from_spec_str("ring60").unwrap();
    let omega = |seed| {
        let m = Model::File(spec.bind(&g, seed).unwrap());
        m.node_parameter().unwrap().values.to_vec()
    };
    assert_eq!(omega(1), omega(1));
    assert_ne!(omega(1), omega(2));
    let mean = omega(1).iter().sum::<f64>() / 60.0;
    assert!((mean - 1.0).abs() < 0.02, "{mean}");
}

fn model(text: &str) -> Result<Arc<ModelSpec>, DynamicsError> {
    ModelSpec::parse("test.toml", text).map(Arc::new)
}

/// A general aggregate sums g both ways; for an antisymmetric g it agrees with
/// the antisymmetric declaration, and a symmetric g adds the same value at both ends.
#[test]
fn aggregate_symmetries_sum_the_same_terms() {
    let text = |sum: &str, symmetry: &str| {
        format!(
            "variables = [\"x\", \"y\"]\n[parameters]\nk = [1, 2, 3, 4, 5, 6]\n[aggregates]\nc = {{ sum = \"{sum}\", symmetry = \"{symmetry}\" }}\n[equations]\nx = \"c\"\ny = \"k * x\"\n"
        )
    };
    let g = Graph::from_spec_str("ring6").unwrap();
    let x = states(12, 1).remove(0);
    let eval = |sum: &str, symmetry: &str| {
        let m = model(&text(sum, symmetry)).unwrap().bind(&g, 0).unwrap();
        m.eval_alloc(&x)
    };
    let anti = eval("sin(x_j - x_i) * (k_j + k_i)", "antisymmetric");
    let general = eval("sin(x_j - x_i) * (k_j + k_i)", "general");
    let sym = eval("y_j * y_i + k_i * k_j", "symmetric");
    let sym_general = eval("y_j * y_i + k_i * k_j", "general");
    for i in 0..6 {
        let (l, r) = ((i + 5) % 6, (i + 1) % 6);
        let want: f64 = [l, r]
            .iter()
            .map(|&j| (x[2 * j] - x[2 * i]).sin() * ((j + 1) as f64 + (i + 1) as f64))
            .sum();
        assert!((anti[2 * i] - want).abs() < 1e-12, "node {i}");
        assert!((general[2 * i] - want).abs() < 1e-12, "node {i}");
        let want: f64 = [l, r]
            .iter()
            .map(|&j| x[2 * j + 1] * x[2 * i + 1] + ((j + 1) * (i + 1)) as f64)
            .sum();
        assert!((sym[2 * i] - want).abs() < 1e-12 && (sym_general[2 * i] - want).abs() < 1e-12);
        assert_eq!(anti[2 * i + 1], (i + 1) as f64 * x[2 * i]);
    }
}

/// A sum is compiled a second time with `weight` = 1 for unweighted graphs:
/// `weight * g` then compiles to exactly g's programs (no load, no product),
/// while the weighted form keeps both; a sum that folds to an error at weight 1
/// keeps its general form there, and runs.
#[test]
fn unweighted_graphs_compile_the_weight_away() {
    let text = |sum: &str| {
        format!(
            "variables = [\"x\"]\n[aggregates]\nc = {{ sum = \"{sum}\", symmetry = \"antisymmetric\" }}\n[equations]\nx = \"c\"\n"
        )
    };
    let aggregate = |sum: &str| model(&text(sum)).unwrap().aggregates()[0].clone();
    let (weighted, bare) = (aggregate("weight * sin(x_j - x_i)"), aggregate("sin(x_j - x_i)"));
    assert_eq!(weighted.unweighted, bare.unweighted);
    assert_eq!(aggregate("sin(x_j - x_i) / weight").unweighted, bare.unweighted);
    assert_ne!(weighted.weighted, bare.weighted);
    assert_eq!(bare.weighted, bare.unweighted);

    let poles = aggregate("sin(x_j - x_i) / (weight - 1)");
    assert_eq!(poles.unweighted, poles.weighted);
    let g = Graph::from_edge_list("halves", "1 2 0.5\n2 3 0.5\n").unwrap();
    let x = [0.3f64, -0.4, 1.1];
    let m = model(&text("sin(x_j - x_i) / (weight - 1)"))
        .unwrap()
        .bind(&g, 0)
        .unwrap();
    let want = [
        (x[1] - x[0]).sin() / -0.5,
        ((x[2] - x[1]).sin() - (x[1] - x[0]).sin()) / -0.5,
    ];
    let got = m.eval_alloc(&x);
    assert!(
        (got[0] - want[0]).abs() < 1e-12 && (got[1] - want[1]).abs() < 1e-12,
        "{got:?}"
    );
}

/// Parameter forms: scalars and constant expressions fold, linspace spreads,
/// lists are per node and arrangements reorder.
#[test]
fn parameter_forms() {
    let text = r#"
variables = ["x"]
mismatch = "w"
[parameters]
half_pi = "pi / 2"
w = { linspace = [1, 2], arrange = "unimodal" }
[equations]
x = "half_pi * w - x^3"
"#;
    let g = Graph::from_spec_str("chain5").unwrap();
    let m = Model::File(model(text).unwrap().bind(&g, 0).unwrap());
    assert_eq!(m.node_parameter().unwrap().values, &[1.0, 1.5, 2.0, 1.75, 1.25]);
    let dx = m.eval_alloc(&[0.5; 5]);
    assert_eq!(dx[2], std::f64::consts::FRAC_PI_2 * 2.0 - 0.5 * 0.5 * 0.5);
}

/// Each bad file gives one error naming the file, line and column of the problem.
#[test]
fn errors_name_the_line_and_column() {
    let cases: &[(&str, usize, usize, &str)] = &[
        (
            "variables = [\"x\"]\n[equations]\nx = \"y + 1\"\n",
            3,
            6,
            "unknown name `y`",
        ),
        (
            "variables = [\"x\", \"y\"]\n[equations]\nx = \"y\"\n",
            2,
            1,
            "variable `y` has no equation",
        ),
        (
            "variables = [\"x\"]\n[equations]\nx = \"x / (2 - 2)\"\n",
            3,
            6,
            "division by zero",
        ),
        (
            "variables = [\"x\"]\n[equations]\nx = \"sin(x\"\n",
            3,
            11,
            "expected `,` or `)`",
        ),
        (
            "variables = [\"x\"]\n[equations]\nx = \"foo(x)\"\n",
            3,
            6,
            "unknown function `foo`",
        ),
        (
            "variables = [\"x\"]\n[equations]\nx = \"x^x\"\n",
            3,
            8,
            "exponent must be a constant",
        ),
        (
            "variables = [\"x\"]\n[equations]\nx = \"x_j\"\n",
            3,
            6,
            "reads one end of an edge",
        ),
        (
            "variables = [\"x\"]\n[aggregates]\nc = { sum = \"x_j * x_i - x_i\", symmetry = \"antisymmetric\" }\n[equations]\nx = \"c\"\n",
            3,
            14,
            "declared antisymmetric",
        ),
        (
            "variables = [\"x\"]\n[aggregates]\nc = { sum = \"x - x_i\", symmetry = \"general\" }\n[equations]\nx = \"c\"\n",
            3,
            14,
            "write x_i (this node) or x_j",
        ),
        (
            "variables = [\"x\"]\n[equations]\nx = 1\ny = \"2\"\n",
            4,
            1,
            "not a variable",
        ),
        ("variables = [\"x\"]\nequations = 3\n", 2, 13, "must be a table"),
        ("variables = [\"x\"\n", 1, 17, "invalid TOML"),
        (
            "variables = [\"x\"]\ncolour = 1\n[equations]\nx = \"1\"\n",
            2,
            1,
            "unknown key `colour`",
        ),
        ("variables = [\"sin\"]\n[equations]\nsin = \"1\"\n", 1, 15, "reserved"),
        (
            "variables = [\"x\"]\n[parameters]\nx = 1\n[equations]\nx = \"1\"\n",
            3,
            1,
            "already a variable",
        ),
        (
            "variables = [\"x\"]\n[defaults]\nsigma_w = -1\n[equations]\nx = \"1\"\n",
            3,
            11,
            "positive",
        ),
        (
            "variables = [\"x\"]\n[defaults]\nmeasure = \"q\"\n[equations]\nx = \"1\"\n",
            3,
            12,
            "unknown variable `q`",
        ),
        (
            "variables = [\"x\"]\nmismatch = \"k\"\n[equations]\nx = \"1\"\n",
            2,
            13,
            "not a per-node parameter",
        ),
    ];
    let mut wrong = Vec::new();
    for &(text, line, column, what) in cases {
        let err = model(text).unwrap_err();
        let message = err.to_string();
        let at = match err {
            DynamicsError::ModelFile { line, column, .. } => (line, column),
            _ => (0, 0),
        };
        if !message.contains(what) || at != (line, column) || message.contains('\n') {
            wrong.push(format!("{text:?} (want {line}:{column} `{what}`): {message}"));
        }
        assert!(message.starts_with("model file `test.toml` line "), "{message}");
    }
    assert!(wrong.is_empty(), "{}", wrong.join("\n"));
}

#[test]
fn a_list_of_the_wrong_length_is_an_error_at_binding() {
    let spec = model("variables = [\"x\"]\n[parameters]\nw = [1, 2, 3]\n[equations]\nx = \"w\"\n").unwrap();
    let g = Graph::from_spec_str("chain4").unwrap();
    let err = spec.bind(&g, 0).unwrap_err().to_string();
    assert!(
        err.contains("line 3, column 5") && err.contains("3 values given, but the graph has 4 nodes"),
        "{err}"
    );
    assert!(spec.bind(&Graph::from_spec_str("chain3").unwrap(), 0).is_ok());
}
