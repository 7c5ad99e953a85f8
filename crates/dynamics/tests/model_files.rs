//! Model files against the compiled models they restate, and the compiler's
//! aggregates, parameters and errors.

use std::sync::Arc;

use netobs_dynamics::{
    DynamicsError, KuramotoParams, Model, ModelSpec, RosslerParams, TimeGrid, VectorField, simulate,
};
use netobs_topology::Graph;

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
