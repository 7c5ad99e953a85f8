//! Fuzzing the model-file parser and compiler (`--model FILE`, a config's inline
//! `[model]` table): any text, model files built from a small grammar and then
//! corrupted, and arbitrary expressions go through [`ModelSpec::parse`], are bound
//! to small graphs and, when they bind, evaluate f once at a fixed state and draw
//! an initial state. Never a panic; every error is a `DynamicsError::ModelFile`
//! for the file, displayed as one line without control characters, at a line and
//! column inside the text. Case counts are listed in docs/ERRORS.md.

use std::sync::{Arc, LazyLock};

use netobs_dynamics::{DynamicsError, MAX_VARIABLES, ModelSpec, VectorField};
use netobs_topology::Graph;
use proptest::prelude::*;
use proptest::sample::{Index, select};

/// Cases of each property below (docs/ERRORS.md adds them up).
const TEXT_CASES: u32 = 30_000;
const MUTATED_CASES: u32 = 45_000;
const EXPRESSION_CASES: u32 = 25_000;

fn config(cases: u32) -> ProptestConfig {
    ProptestConfig {
        cases,
        failure_persistence: None,
        ..ProptestConfig::default()
    }
}

/// The name errors must show.
const FILE: &str = "fuzz.toml";

/// A 3-node chain (lists of 3 values bind) and a single node without edges.
static GRAPHS: LazyLock<[Graph; 2]> = LazyLock::new(|| {
    [
        Graph::from_spec_str("chain3").unwrap(),
        Graph::from_edges("one", 1, &[]).unwrap(),
    ]
});

/// One error of the parser or of binding: a model-file error for `FILE` whose
/// line and column are inside `text`, shown as one clean line.
fn check_error(text: &str, e: &DynamicsError) -> Result<(), TestCaseError> {
    let msg = e.to_string();
    prop_assert!(
        !msg.chars().any(char::is_control) && !msg.contains(['\u{2028}', '\u{2029}']),
        "message is not one clean line: {msg:?}"
    );
    let DynamicsError::ModelFile {
        file,
        line,
        column,
        reason,
    } = e
    else {
        return Err(TestCaseError::fail(format!("not a model-file error: {msg}")));
    };
    prop_assert_eq!(file.as_str(), FILE);
    prop_assert!(!reason.trim().is_empty(), "no reason: {msg}");
    let lines: Vec<&str> = text.split('\n').collect();
    prop_assert!(
        (1..=lines.len()).contains(line),
        "line {line} outside the text's {} lines: {msg}",
        lines.len()
    );
    let width = lines[line - 1].chars().count();
    prop_assert!(
        (1..=width + 1).contains(column),
        "column {column} outside line {line} ({width} characters): {msg}"
    );
    let head = format!("model file `{FILE}` line {line}, column {column}: ");
    prop_assert!(msg.starts_with(&head), "{msg}");
    Ok(())
}

/// Parses `text`; when it compiles, binds it to each graph and, when that works,
/// evaluates f at a fixed state and draws an initial state. Returns whether the
/// text compiled.
fn exercise(text: &str, seed: u64) -> Result<bool, TestCaseError> {
    let spec = match ModelSpec::parse(FILE, text) {
        Ok(spec) => Arc::new(spec),
        Err(e) => {
            check_error(text, &e)?;
            return Ok(false);
        }
    };
    let vars = spec.variables().len();
    prop_assert!((1..=MAX_VARIABLES).contains(&vars));
    prop_assert_eq!(spec.defaults().sigma_w.len(), vars);
    for graph in GRAPHS.iter() {
        match spec.bind(graph, seed) {
            Ok(model) => {
                prop_assert_eq!(model.dim(), vars * graph.node_count());
                let x: Vec<f64> = (0..model.dim()).map(|i| (i as f64 * 0.7 + 0.3).sin() * 1.5).collect();
                let dx = model.eval_alloc(&x);
                prop_assert_eq!(dx.len(), model.dim());
                prop_assert_eq!(model.initial_state(seed).len(), model.dim());
            }
            Err(e) => check_error(text, &e)?,
        }
    }
    Ok(true)
}

fn pick(options: &'static [&'static str]) -> impl Strategy<Value = String> + Clone {
    select(options).prop_map(String::from)
}

// ---------------------------------------------------------------- the grammar

const VARIABLES: &[&str] = &["x", "y", "z", "v", "w", "theta"];
/// Names the parser must refuse (TOML escapes are written as such).
const BAD_NAMES: &[&str] = &[
    "sin",
    "pi",
    "max",
    "x_i",
    "k_j",
    "2a",
    "a b",
    "",
    "x-y",
    "é",
    "_a",
    "a\\nb",
    "a\\u0007b",
    "a\\u2028b",
];
const PARAMETERS: &[&str] = &["k", "rho", "a", "omega", "c1"];
const AGGREGATES: &[&str] = &["coupling", "s", "g"];
const FUNCTIONS: &[&str] = &[
    "sin", "cos", "tan", "exp", "log", "sqrt", "tanh", "abs", "min", "max", "foo", "Sin",
];
/// Names a node equation may use (and some it may not).
const NODE_NAMES: &[&str] = &[
    "x", "y", "z", "v", "w", "theta", "k", "rho", "a", "omega", "c1", "coupling", "s", "g", "pi", "q", "x_j", "k_i",
    "sin",
];
/// Names an aggregate's sum may use (and some it may not).
const EDGE_NAMES: &[&str] = &[
    "x_i", "x_j", "y_i", "y_j", "z_j", "v_i", "w_j", "k_i", "k_j", "rho", "a_i", "omega_j", "pi", "x", "k", "coupling",
    "q_j",
];

/// Numbers as an expression writes them: ordinary values and the awkward ones.
const NUMBERS: &[&str] = &[
    "0",
    "1",
    "2",
    "3",
    "0.5",
    ".5",
    "1e-3",
    "2.5e2",
    "64",
    "65",
    "1e400",
    "1e-400",
    "0.0",
    "1.2.3",
    "1e",
    "9007199254740993",
];

/// Expressions drawn from the expression grammar by a seeded generator (much
/// cheaper than a recursive strategy; a failure prints the expression itself).
struct Grammar {
    state: u64,
    /// Only known functions with the right number of arguments, constant exponents.
    clean: bool,
}

impl Grammar {
    fn below(&mut self, n: usize) -> usize {
        // xorshift64*
        self.state ^= self.state >> 12;
        self.state ^= self.state << 25;
        self.state ^= self.state >> 27;
        (self.state.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 33) as usize % n
    }

    fn pick<'a>(&mut self, options: &[&'a str]) -> &'a str {
        options[self.below(options.len())]
    }

    fn number(&mut self) -> String {
        match (self.clean, self.below(3)) {
            (false, 0) => self.pick(NUMBERS).to_string(),
            (true, 0) => self.pick(&["0.5", "2", "1e-3", "3", "0.25"]).to_string(),
            _ => format!("({})", (self.below(20_001) as f64 - 10_000.0) / 1000.0),
        }
    }

    fn expression(&mut self, names: &[&str], depth: u32) -> String {
        if depth == 0 || self.below(3) == 0 {
            return if self.below(4) == 0 {
                self.number()
            } else {
                self.pick(names).to_string()
            };
        }
        let sub = |g: &mut Self| g.expression(names, depth - 1);
        if self.clean {
            return match self.below(11) {
                0..=4 => {
                    let (a, op, b) = (sub(self), self.pick(&["+", "-", "*"]), sub(self));
                    format!("{a} {op} {b}")
                }
                5 => format!("({}) / ({})", sub(self), self.pick(&["1.5", "2", "3", "0.5 + 1", "5"])),
                6 => format!("({})^{}", sub(self), self.pick(&["2", "3", "-1", "0.5", "(1 + 1)"])),
                7 => format!("-({})", sub(self)),
                8 | 9 => format!("{}({})", self.pick(&["sin", "cos", "tanh", "exp", "abs"]), sub(self)),
                _ => format!("{}({}, {})", self.pick(&["min", "max"]), sub(self), sub(self)),
            };
        }
        match self.below(12) {
            0..=4 => {
                let (a, op, b) = (sub(self), self.pick(&["+", "-", "*", "/", "+", "-", "*"]), sub(self));
                format!("{a} {op} {b}")
            }
            5 => {
                let (a, op) = (sub(self), self.pick(&["^", "**"]));
                let b = if self.below(2) == 0 { self.number() } else { sub(self) };
                format!("{a}{op}{b}")
            }
            6 | 7 => format!("({})", sub(self)),
            8 => format!("{}{}", self.pick(&["-", "+", "- -"]), sub(self)),
            _ => {
                let f = self.pick(FUNCTIONS);
                let args: Vec<String> = (0..self.below(4)).map(|_| sub(self)).collect();
                format!("{f}({})", args.join(", "))
            }
        }
    }
}

/// Expressions from the expression grammar over `names`: operators, functions of
/// any arity (known and unknown), parentheses, unary signs and powers.
fn expression(names: &'static [&'static str]) -> impl Strategy<Value = String> + Clone {
    any::<u64>().prop_map(move |seed| {
        Grammar {
            state: seed | 1,
            clean: false,
        }
        .expression(names, 3)
    })
}

/// A TOML number for a parameter, an initial value or a default (some of them
/// strings holding constant expressions, some of them bad).
fn toml_number() -> impl Strategy<Value = String> + Clone {
    prop_oneof![
        4 => pick(&["0", "1", "2", "0.5", "-1", "1e-3", "3.5", "10", "0.1"]),
        2 => pick(&["\"pi\"", "\"1/3\"", "\"-pi / 2\"", "\"sqrt(2)\"", "\"1e400\"", "\"log(-1)\"", "\"x\"", "\"1 / 0\"", "\"\""]),
        1 => pick(&["inf", "nan", "-inf", "1_000", "0x10", "+5", "true", "\"a\"", "[1]", "{}"]),
        1 => huge(),
        2 => (-5.0..5.0_f64).prop_map(|v| format!("{v}")),
    ]
}

/// Finite numbers near the ends of f64 (their differences and sums overflow).
fn huge() -> impl Strategy<Value = String> + Clone {
    pick(&[
        "1e308",
        "-1e308",
        "1.7976931348623157e308",
        "-1.7976931348623157e308",
        "\"-1e308\"",
        "1e-320",
    ])
}

fn pair(name: &'static str) -> impl Strategy<Value = String> + Clone {
    prop_oneof![
        5 => (toml_number(), toml_number()).prop_map(move |(a, b)| format!("{name} = [{a}, {b}]")),
        1 => (huge(), huge()).prop_map(move |(a, b)| format!("{name} = [{a}, {b}]")),
        1 => proptest::collection::vec(toml_number(), 0..4).prop_map(move |v| format!("{name} = [{}]", v.join(", "))),
        1 => Just(format!("{name} = 1")),
    ]
}

/// The value of a `[parameters]` entry: scalars, lists, the table forms.
fn parameter_value() -> impl Strategy<Value = String> {
    let list = proptest::collection::vec(toml_number(), 0..5).prop_map(|v| format!("[{}]", v.join(", ")));
    let three = proptest::collection::vec(toml_number(), 3).prop_map(|v| format!("[{}]", v.join(", ")));
    let arrange = proptest::option::of(pick(&["\"sorted\"", "\"unimodal\"", "\"random\"", "1"]));
    let form = prop_oneof![
        pair("linspace"),
        pair("normal"),
        pair("uniform"),
        (list.clone(), pair("normal")).prop_map(|(r, n)| format!("reference = {r}, {n}")),
        (list.clone(), pair("linspace")).prop_map(|(r, n)| format!("reference = {r}, {n}")),
        (pair("uniform"), pair("normal")).prop_map(|(a, b)| format!("{a}, {b}")),
        list.clone().prop_map(|r| format!("reference = {r}")),
        Just(String::new()),
        Just("colour = 1".to_string()),
    ];
    prop_oneof![
        4 => toml_number(),
        3 => three,
        1 => list,
        4 => (form, arrange).prop_map(|(f, a)| match a {
            Some(a) if f.is_empty() => format!("{{ arrange = {a} }}"),
            Some(a) => format!("{{ {f}, arrange = {a} }}"),
            None => format!("{{ {f} }}"),
        }),
    ]
}

/// An `[aggregates]` entry's value: a known-good sum, or one from the grammar.
fn aggregate_value() -> impl Strategy<Value = String> {
    let sum = prop_oneof![
        2 => pick(&["sin(x_j - x_i)", "x_j - x_i", "(k_j + k_i) * (y_j - y_i)", "x_j * x_i", "tanh(x_j) - tanh(x_i)", "x_j", "1"]),
        3 => expression(EDGE_NAMES),
    ];
    let symmetry = prop_oneof![
        4 => pick(&["\"general\""]),
        2 => pick(&["\"antisymmetric\"", "\"symmetric\""]),
        1 => pick(&["\"odd\"", "1", "\"General\""]),
    ];
    prop_oneof![
        8 => (sum.clone(), symmetry).prop_map(|(s, y)| format!("{{ sum = \"{s}\", symmetry = {y} }}")),
        1 => sum.clone().prop_map(|s| format!("{{ sum = \"{s}\" }}")),
        1 => pick(&["{ symmetry = \"general\" }", "1", "\"x_j\"", "{ sum = 1, symmetry = \"general\" }", "{ sum = \"x_j\", symmetry = \"general\", weight = 2 }"]),
    ]
}

fn initial_value() -> impl Strategy<Value = String> {
    prop_oneof![
        2 => toml_number(),
        2 => pair("normal").prop_map(|p| format!("{{ {p} }}")),
        2 => pair("uniform").prop_map(|p| format!("{{ {p} }}")),
        1 => pick(&["{ }", "{ normal = [0, 1], uniform = [0, 1] }", "{ beta = [1, 2] }"]),
    ]
}

fn default_entry() -> impl Strategy<Value = String> {
    prop_oneof![
        (pick(&["dt", "horizon", "sigma_v", "sigma_w"]), toml_number()).prop_map(|(k, v)| format!("{k} = {v}")),
        pick(&[
            "sigma_w = { x = 0.1 }",
            "sigma_w = { x = 0.1, y = 0.2, z = 0.3 }",
            "sigma_w = { q = 1 }",
            "sigma_w = { x = -1 }",
            "measure = \"x\"",
            "measure = \"xy\"",
            "measure = \"y+z\"",
            "measure = \"q\"",
            "measure = \"\"",
            "measure = \"xx\"",
            "measure = \"a\\nb\"",
            "normalize = \"per-node\"",
            "normalize = \"per-variable\"",
            "normalize = \"bogus\"",
            "normalize = \"\\t\"",
            "steps = 10",
        ]),
    ]
}

/// A model file from the grammar: variables (mostly good names), parameters,
/// aggregates, one equation per variable (sometimes one missing or one extra),
/// initial values and defaults, at the top level or as a config's `[model]`.
fn model_text() -> impl Strategy<Value = String> {
    let name = |good: &'static [&'static str]| prop_oneof![12 => pick(good), 1 => pick(BAD_NAMES)];
    let variables = prop_oneof![
        12 => proptest::sample::subsequence(VARIABLES, 1..=3).prop_map(|v| v.into_iter().map(String::from).collect::<Vec<_>>()),
        1 => proptest::collection::vec(name(VARIABLES), 0..10),
    ];
    let parameters = proptest::collection::vec((name(PARAMETERS), parameter_value()), 0..4);
    let aggregates = proptest::collection::vec((name(AGGREGATES), aggregate_value()), 0..3);
    let equations = proptest::collection::vec(
        prop_oneof![8 => expression(NODE_NAMES), 1 => toml_number().prop_map(|n| format!("\u{0}{n}"))],
        4,
    );
    let sections = (
        variables,
        parameters,
        aggregates,
        equations,
        select(&[0u8, 0, 0, 0, 0, 1, 2, 3][..]), // 1: one equation missing; 2: an extra one; 3: no [equations]
        proptest::collection::vec(initial_value(), 0..3),
        proptest::collection::vec(default_entry(), 0..4),
        proptest::option::of(prop_oneof![pick(PARAMETERS), pick(&["x", "nope", "a\\nb"])]),
        select(&[0u8, 0, 0, 0, 1, 2, 3][..]), // 1: a config's [model]; 2: an unknown top-level key; 3: a name
    );
    sections.prop_map(
        |(variables, parameters, aggregates, equations, equation_fault, initial, defaults, mismatch, wrapping)| {
            let mut out = String::new();
            let prefix = if wrapping == 1 {
                out.push_str("command = \"eval\"\n[settings]\ngraph = \"chain3\"\n[model]\n");
                "model."
            } else {
                ""
            };
            match wrapping {
                2 => out.push_str("colour = \"blue\"\n"),
                3 => out.push_str("name = \"fuzzed\"\ndescription = \"a fuzzed model\"\n"),
                _ => {}
            }
            let quoted: Vec<String> = variables.iter().map(|v| format!("\"{v}\"")).collect();
            out.push_str(&format!("variables = [{}]\n", quoted.join(", ")));
            if let Some(m) = mismatch {
                out.push_str(&format!("mismatch = \"{m}\"\n"));
            }
            if !parameters.is_empty() {
                out.push_str(&format!("[{prefix}parameters]\n"));
                for (name, value) in &parameters {
                    out.push_str(&format!("{} = {value}\n", key(name)));
                }
            }
            if !aggregates.is_empty() {
                out.push_str(&format!("[{prefix}aggregates]\n"));
                for (name, value) in &aggregates {
                    out.push_str(&format!("{} = {value}\n", key(name)));
                }
            }
            if equation_fault != 3 {
                out.push_str(&format!("[{prefix}equations]\n"));
                let skip = if equation_fault == 1 {
                    variables.len().checked_sub(1)
                } else {
                    None
                };
                for (i, (v, e)) in variables.iter().zip(&equations).enumerate() {
                    if Some(i) == skip {
                        continue;
                    }
                    // A leading NUL marks a plain TOML number instead of a string.
                    match e.strip_prefix('\u{0}') {
                        Some(n) => out.push_str(&format!("{} = {n}\n", key(v))),
                        None => out.push_str(&format!("{} = \"{e}\"\n", key(v))),
                    }
                }
                if equation_fault == 2 {
                    out.push_str("q = \"1\"\n");
                }
            }
            if !initial.is_empty() {
                out.push_str(&format!("[{prefix}initial]\n"));
                for (v, value) in variables.iter().chain(["q".to_string()].iter()).zip(&initial) {
                    out.push_str(&format!("{} = {value}\n", key(v)));
                }
            }
            if !defaults.is_empty() {
                out.push_str(&format!("[{prefix}defaults]\n"));
                for d in &defaults {
                    out.push_str(d);
                    out.push('\n');
                }
            }
            out
        },
    )
}

/// Clean expressions over `names` (which the clean model always defines): known
/// functions with the right number of arguments, constant exponents.
fn clean_expression(names: &'static [&'static str]) -> impl Strategy<Value = String> + Clone {
    any::<u64>().prop_map(move |seed| {
        Grammar {
            state: seed | 1,
            clean: true,
        }
        .expression(names, 3)
    })
}

/// A valid-looking model file (most of these compile): variables x and maybe y
/// and z, a parameter `k` in any good form and maybe others, an aggregate
/// `coupling` of a declared symmetry it has, an equation each, good initial
/// values and defaults.
fn clean_model_text() -> impl Strategy<Value = String> {
    let number = || {
        prop_oneof![
            pick(&["0", "1", "0.5", "-1", "2", "\"pi / 4\"", "1e-3"]),
            (-4.0..4.0_f64).prop_map(|v| format!("{v}"))
        ]
    };
    let positive = || {
        prop_oneof![
            pick(&["0.1", "1", "0.01", "\"pi\""]),
            (0.001..5.0_f64).prop_map(|v| format!("{v}"))
        ]
    };
    let arrange = proptest::option::of(pick(&["sorted", "unimodal"]))
        .prop_map(|a| a.map_or(String::new(), |a| format!(", arrange = \"{a}\"")));
    let parameter = prop_oneof![
        3 => number(),
        2 => proptest::collection::vec(number(), 3).prop_map(|v| format!("[{}]", v.join(", "))),
        1 => (number(), number(), arrange.clone()).prop_map(|(a, b, r)| format!("{{ linspace = [{a}, {b}]{r} }}")),
        1 => (number(), positive(), arrange.clone()).prop_map(|(m, s, r)| format!("{{ normal = [{m}, {s}]{r} }}")),
        1 => (-2.0..2.0_f64, 0.0..2.0_f64, arrange).prop_map(|(lo, w, r)| format!("{{ uniform = [{lo}, {}]{r} }}", lo + w)),
        1 => (proptest::collection::vec(number(), 0..5), number(), positive())
            .prop_map(|(v, m, s)| format!("{{ reference = [{}], normal = [{m}, {s}] }}", v.join(", "))),
        // Good-looking forms at the ends of f64.
        1 => (pick(&["linspace", "normal", "uniform"]), huge(), huge())
            .prop_map(|(f, a, b)| format!("{{ {f} = [{a}, {b}] }}")),
    ];
    let aggregate = prop_oneof![
        2 => pick(&[
            "sin(x_j - x_i)\", symmetry = \"antisymmetric",
            "x_j - x_i\", symmetry = \"antisymmetric",
            "(k_j + k_i) * (x_j - x_i)\", symmetry = \"antisymmetric",
            "x_j * x_i\", symmetry = \"symmetric",
            "cos(x_j - x_i) + k_i * k_j\", symmetry = \"symmetric",
            "x_j\", symmetry = \"general",
        ]),
        3 => clean_expression(&["x_i", "x_j", "k_i", "k_j", "pi"]).prop_map(|e| format!("{e}\", symmetry = \"general")),
    ];
    let initial = prop_oneof![
        number(),
        (number(), positive()).prop_map(|(m, s)| format!("{{ normal = [{m}, {s}] }}")),
        (-2.0..2.0_f64, 0.01..2.0_f64).prop_map(|(lo, w)| format!("{{ uniform = [{lo}, {}] }}", lo + w)),
        (pick(&["normal", "uniform"]), huge(), huge()).prop_map(|(f, a, b)| format!("{{ {f} = [{a}, {b}] }}")),
    ];
    let default = prop_oneof![
        (pick(&["dt", "horizon", "sigma_v", "sigma_w"]), positive()).prop_map(|(k, v)| format!("{k} = {v}")),
        pick(&[
            "measure = \"x\"",
            "normalize = \"per-variable\"",
            "normalize = \"per-node\""
        ]),
    ];
    (
        proptest::sample::subsequence(&["y", "z"][..], 0..=2),
        parameter,
        proptest::collection::vec(
            (
                pick(&["rho", "a", "omega"]),
                prop_oneof![number(), Just("[1, 2, 3]".to_string())],
            ),
            0..3,
        ),
        aggregate,
        proptest::collection::vec(clean_expression(&["x", "k", "pi", "coupling"]), 3),
        proptest::collection::vec(initial, 0..3),
        proptest::collection::vec(default, 0..3),
        any::<bool>(),
    )
        .prop_map(|(more, k, others, aggregate, equations, initial, defaults, inline)| {
            let mut variables = vec!["x"];
            variables.extend(more);
            let mut out = String::new();
            let prefix = if inline {
                out.push_str("command = \"eval\"\n[settings]\ngraph = \"chain3\"\n[model]\n");
                "model."
            } else {
                ""
            };
            let quoted: Vec<String> = variables.iter().map(|v| format!("\"{v}\"")).collect();
            out.push_str(&format!(
                "variables = [{}]\n[{prefix}parameters]\nk = {k}\n",
                quoted.join(", ")
            ));
            let mut seen = vec![];
            for (name, value) in others {
                if !seen.contains(&name) {
                    out.push_str(&format!("{name} = {value}\n"));
                    seen.push(name);
                }
            }
            out.push_str(&format!(
                "[{prefix}aggregates]\ncoupling = {{ sum = \"{aggregate}\" }}\n[{prefix}equations]\n"
            ));
            for (v, e) in variables.iter().zip(&equations) {
                out.push_str(&format!("{v} = \"{e}\"\n"));
            }
            if !initial.is_empty() {
                out.push_str(&format!("[{prefix}initial]\n"));
                for (v, value) in variables.iter().zip(&initial) {
                    out.push_str(&format!("{v} = {value}\n"));
                }
            }
            if !defaults.is_empty() {
                out.push_str(&format!("[{prefix}defaults]\n"));
                let mut seen = vec![];
                for d in defaults {
                    let key = d.split(' ').next().unwrap_or("").to_string();
                    if !seen.contains(&key) {
                        out.push_str(&d);
                        out.push('\n');
                        seen.push(key);
                    }
                }
            }
            out
        })
}

/// A name as a TOML key: bare when it can be, else quoted (escapes kept as written).
fn key(name: &str) -> String {
    if !name.is_empty() && name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-') {
        name.to_string()
    } else {
        format!("\"{name}\"")
    }
}

/// Text a corruption inserts: TOML punctuation, escapes, control characters,
/// line separators, multi-byte characters and pieces of the grammar.
fn snippet() -> impl Strategy<Value = String> {
    prop_oneof![
        4 => pick(&[
            "\"", "'", "[", "]", "{", "}", "=", ",", ".", "\n", "\r\n", "#", "\\", "\\n", "\\t", "\\u00e9", "\\U0001F600",
            "\\x", "\"\"\"", "'''", "\u{0}", "\r", "\t", "\u{7f}", "é", "😀", "\u{2028}", "\u{feff}", "1e400", "x_j", "_i",
            "[equations]", "[model]", "[[equations]]", "= 1", "pi", "sin(", ")", "(", "^", "/ 0", "-", " ", "x", "9", "\\\n",
        ]),
        1 => any::<char>().prop_map(String::from),
        1 => expression(NODE_NAMES),
    ]
}

#[derive(Debug, Clone)]
enum Corruption {
    Insert(Index, String),
    Delete(Index, usize),
    Replace(Index, String),
    DuplicateLine(Index),
    SwapLines(Index, Index),
    Truncate(Index),
}

fn corruption() -> impl Strategy<Value = Corruption> {
    prop_oneof![
        4 => (any::<Index>(), snippet()).prop_map(|(i, s)| Corruption::Insert(i, s)),
        3 => (any::<Index>(), 1usize..12).prop_map(|(i, n)| Corruption::Delete(i, n)),
        3 => (any::<Index>(), snippet()).prop_map(|(i, s)| Corruption::Replace(i, s)),
        1 => any::<Index>().prop_map(Corruption::DuplicateLine),
        1 => (any::<Index>(), any::<Index>()).prop_map(|(a, b)| Corruption::SwapLines(a, b)),
        1 => any::<Index>().prop_map(Corruption::Truncate),
    ]
}

fn corrupt(text: &str, corruptions: &[Corruption]) -> String {
    let mut chars: Vec<char> = text.chars().collect();
    for c in corruptions {
        let at = |i: &Index, len: usize| if len == 0 { 0 } else { i.index(len) };
        match c {
            Corruption::Insert(i, s) => {
                let p = at(i, chars.len() + 1);
                chars.splice(p..p, s.chars());
            }
            Corruption::Delete(i, n) => {
                let p = at(i, chars.len());
                chars.drain(p..(p + n).min(chars.len()));
            }
            Corruption::Replace(i, s) => {
                let p = at(i, chars.len());
                let end = (p + 1).min(chars.len());
                chars.splice(p..end, s.chars());
            }
            Corruption::DuplicateLine(i) | Corruption::SwapLines(i, _) => {
                let text: String = chars.iter().collect();
                let mut lines: Vec<String> = text.split('\n').map(String::from).collect();
                let a = at(i, lines.len());
                if let Corruption::SwapLines(_, j) = c {
                    let b = at(j, lines.len());
                    lines.swap(a, b);
                } else {
                    let line = lines[a].clone();
                    lines.insert(a, line);
                }
                chars = lines.join("\n").chars().collect();
            }
            Corruption::Truncate(i) => {
                let p = at(i, chars.len() + 1);
                chars.truncate(p);
            }
        }
    }
    chars.into_iter().collect()
}

/// The library's model files (read once; the fuzzer corrupts them too).
static LIBRARY: LazyLock<Vec<String>> = LazyLock::new(|| {
    let dir = format!("{}/../../configs/models", env!("CARGO_MANIFEST_DIR"));
    ["kuramoto.toml", "rossler.toml"]
        .iter()
        .filter_map(|f| std::fs::read_to_string(format!("{dir}/{f}")).ok())
        .collect()
});

fn library_text() -> impl Strategy<Value = String> {
    any::<Index>().prop_map(|i| {
        if LIBRARY.is_empty() {
            "variables = [\"x\"]\n[equations]\nx = \"-x\"\n".to_string()
        } else {
            LIBRARY[i.index(LIBRARY.len())].clone()
        }
    })
}

/// Whole files: any text, bytes read lossily, text over TOML's alphabet.
fn any_text() -> impl Strategy<Value = String> {
    prop_oneof![
        2 => any::<String>(),
        1 => proptest::collection::vec(any::<u8>(), 0..256).prop_map(|b| String::from_utf8_lossy(&b).into_owned()),
        3 => "[a-z_=\"'\\[\\]{}.,#\\\\ 0-9\n\r\t-]{0,160}",
        2 => "(variables = \\[(\"[xyz]\", ?){0,3}\\]\n)?(\\[(equations|parameters|aggregates|initial|defaults)\\]\n([xyzk] = (\"[xyzk_ij+*/^() 0-9.-]{0,12}\"|[0-9.e-]{1,4}|\\[[0-9, ]{0,6}\\]|\\{ ?[a-z]{0,8} = [0-9\\[\\], ]{0,8} ?\\})\n){0,3}){0,4}",
    ]
}

// ---------------------------------------------------------------- expressions

/// An expression as the text of a TOML string: a basic string with every
/// character it cannot hold escaped (tabs sometimes as `\t`), or a literal
/// string when the text allows one.
fn toml_string(text: &str, style: u8) -> String {
    if style == 1 && !text.contains(['\'', '\n', '\r']) && !text.chars().any(|c| c.is_control() && c != '\t') {
        return format!("'{text}'");
    }
    if style == 2
        && !text.contains("'''")
        && !text.ends_with('\'')
        && !text.chars().any(|c| c.is_control() && !matches!(c, '\t' | '\n'))
    {
        return format!("'''{text}'''");
    }
    let mut out = String::from("\"");
    for c in text.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            '\t' if style == 3 => out.push_str("\\t"),
            c if c.is_control() && c != '\t' => out.push_str(&format!("\\u{:04X}", c as u32)),
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

/// Long or deep expressions: flat chains past the token limit, nesting past the
/// depth limit.
fn long_expression() -> impl Strategy<Value = String> {
    // Mostly short; a quarter around the token limit (a sum of 2048 terms).
    let n = prop_oneof![3 => 1usize..300, 1 => 1990usize..2100];
    (n, 0u8..6).prop_map(|(n, kind)| match kind {
        0 => "x + ".repeat(n) + "x",
        1 => format!("{}x{}", "(".repeat(n), ")".repeat(n)),
        2 => "-".repeat(n) + "x",
        3 => format!("{}x{}", "sin(".repeat(n), ")".repeat(n)),
        4 => "x^".repeat(n.min(300)) + "1",
        _ => format!("{}x", "x * (".repeat(n.min(300))) + &")".repeat(n.min(300)),
    })
}

fn expression_text() -> impl Strategy<Value = String> {
    prop_oneof![
        12 => expression(NODE_NAMES),
        4 => expression(EDGE_NAMES),
        6 => "[-+*/^()., 0-9a-z_eE]{0,40}",
        4 => any::<String>(),
        1 => long_expression(),
    ]
}

/// A model with two variables, a scalar, a per-node list and an aggregate whose
/// equation of `x` (or, with `in_sum`, whose aggregate's sum) is `expression`.
fn with_expression(expression: &str, style: u8, in_sum: bool) -> String {
    let e = toml_string(expression, style);
    let (sum, x) = if in_sum {
        (e, "\"c + coupling\"".to_string())
    } else {
        ("\"sin(x_j - x_i)\"".to_string(), e)
    };
    format!(
        "variables = [\"x\", \"y\"]\n[parameters]\nk = 0.5\nw = [1, 2, 3]\n[aggregates]\ncoupling = {{ sum = {sum}, symmetry = \"general\" }}\n\
         c = {{ sum = \"y_j - y_i\", symmetry = \"antisymmetric\" }}\n[equations]\nx = {x}\ny = \"-k * y + w * c\"\n"
    )
}

proptest! {
    #![proptest_config(config(TEXT_CASES))]

    /// (a) Any text as a whole model file.
    #[test]
    fn any_text_never_panics(text in any_text(), seed in any::<u64>()) {
        exercise(&text, seed)?;
    }
}

proptest! {
    #![proptest_config(config(MUTATED_CASES))]

    /// (b) Model files from the grammar, and the library's, with 0–4 corruptions.
    #[test]
    fn corrupted_model_files_never_panic(
        text in prop_oneof![3 => model_text(), 3 => clean_model_text(), 1 => library_text()],
        corruptions in prop_oneof![1 => Just(vec![]), 3 => proptest::collection::vec(corruption(), 1..5)],
        seed in any::<u64>(),
    ) {
        exercise(&corrupt(&text, &corruptions), seed)?;
    }
}

proptest! {
    #![proptest_config(config(EXPRESSION_CASES))]

    /// (c) Any expression as `x`'s equation (or as an aggregate's sum) of an
    /// otherwise valid model: it compiles, or the error is the expression's
    /// (never a TOML one: the string is written correctly).
    #[test]
    fn any_expression_never_panics(expression in expression_text(), style in 0u8..4, in_sum in proptest::bool::weighted(0.25), seed in any::<u64>()) {
        let text = with_expression(&expression, style, in_sum);
        if let Err(e) = ModelSpec::parse(FILE, &text) {
            prop_assert!(!e.to_string().contains("invalid TOML"), "{text:?}: {e}");
        }
        exercise(&text, seed)?;
    }
}

/// The clean grammar is worth fuzzing with: most uncorrupted files from it
/// compile, and most of those bind.
#[test]
fn the_grammar_mostly_makes_valid_models() {
    use proptest::strategy::ValueTree;
    use proptest::test_runner::TestRunner;
    let mut runner = TestRunner::deterministic();
    let strategy = clean_model_text();
    let (mut compiled, mut bound) = (0, 0);
    let total = 400;
    for _ in 0..total {
        let text = strategy.new_tree(&mut runner).unwrap().current();
        if let Ok(spec) = ModelSpec::parse(FILE, &text) {
            compiled += 1;
            bound += usize::from(Arc::new(spec).bind(&GRAPHS[0], 0).is_ok());
        }
    }
    assert!(
        compiled * 2 >= total && bound * 2 >= compiled,
        "{compiled} of {total} compile, {bound} bind"
    );
}
