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
const TEXT_CASES: u32 = 25_000;
const MUTATED_CASES: u32 = 50_000;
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

/// A number as an expression writes it: ordinary values and the awkward ones.
fn number() -> impl Strategy<Value = String> + Clone {
    prop_oneof![
        3 => pick(&["0", "1", "2", "3", "0.5", ".5", "1e-3", "2.5e2", "64", "65", "1e400", "1e-400", "0.0", "1.2.3", "1e", "9007199254740993"]),
        2 => (-10.0..10.0_f64).prop_map(|v| format!("{v}")),
    ]
}

/// Expressions from the expression grammar over `names`: operators, functions of
/// any arity (known and unknown), parentheses, unary signs and powers.
fn expression(names: &'static [&'static str]) -> BoxedStrategy<String> {
    let leaf = prop_oneof![2 => number(), 5 => pick(names)];
    leaf.prop_recursive(4, 24, 3, |inner| {
        prop_oneof![
            5 => (inner.clone(), pick(&["+", "-", "*", "/", "+", "-", "*"]), inner.clone())
                .prop_map(|(a, op, b)| format!("{a} {op} {b}")),
            1 => (inner.clone(), pick(&["^", "**"]), prop_oneof![number(), inner.clone()])
                .prop_map(|(a, op, b)| format!("{a}{op}{b}")),
            2 => inner.clone().prop_map(|a| format!("({a})")),
            1 => (pick(&["-", "+", "- -"]), inner.clone()).prop_map(|(s, a)| format!("{s}{a}")),
            3 => (pick(FUNCTIONS), proptest::collection::vec(inner.clone(), 0..4))
                .prop_map(|(f, args)| format!("{f}({})", args.join(", "))),
        ]
    })
    .boxed()
}

/// A TOML number for a parameter, an initial value or a default (some of them
/// strings holding constant expressions, some of them bad).
fn toml_number() -> impl Strategy<Value = String> + Clone {
    prop_oneof![
        4 => pick(&["0", "1", "2", "0.5", "-1", "1e-3", "3.5", "10", "0.1"]),
        2 => pick(&["\"pi\"", "\"1/3\"", "\"-pi / 2\"", "\"sqrt(2)\"", "\"1e400\"", "\"log(-1)\"", "\"x\"", "\"1 / 0\"", "\"\""]),
        1 => pick(&["1e308", "-1e308", "inf", "nan", "-inf", "1_000", "0x10", "+5", "true", "\"a\"", "[1]", "{}"]),
        2 => (-5.0..5.0_f64).prop_map(|v| format!("{v}")),
    ]
}

fn pair(name: &'static str) -> impl Strategy<Value = String> + Clone {
    prop_oneof![
        6 => (toml_number(), toml_number()).prop_map(move |(a, b)| format!("{name} = [{a}, {b}]")),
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
        9,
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
    (1usize..2500, 0u8..6).prop_map(|(n, kind)| match kind {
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
        6 => expression(NODE_NAMES),
        2 => expression(EDGE_NAMES),
        3 => "[-+*/^()., 0-9a-z_eE]{0,40}",
        2 => any::<String>(),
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
        text in prop_oneof![6 => model_text(), 1 => library_text()],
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

/// The grammar is worth fuzzing with: most uncorrupted files from it compile,
/// and most of those bind and evaluate.
#[test]
fn the_grammar_mostly_makes_valid_models() {
    use proptest::strategy::ValueTree;
    use proptest::test_runner::TestRunner;
    let mut runner = TestRunner::deterministic();
    let strategy = model_text();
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
        compiled * 5 >= total && bound * 2 >= compiled,
        "{compiled} of {total} compile, {bound} bind"
    );
}
fn try_one(text: &str) {
    let r = std::panic::catch_unwind(|| {
        let spec = ModelSpec::parse("p.toml", text);
        match spec {
            Err(e) => format!("ERR {e}"),
            Ok(s) => {
                let s = Arc::new(s);
                let g = Graph::from_spec_str("chain3").unwrap();
                match s.bind(&g, 0) {
                    Err(e) => format!("BIND ERR {e}"),
                    Ok(m) => {
                        let x = vec![0.5; m.dim()];
                        let dx = m.eval_alloc(&x);
                        let x0 = m.initial_state(1);
                        format!("OK dx={dx:?} x0={x0:?}")
                    }
                }
            }
        }
    });
    match r {
        Ok(s) => println!("{:.200}\n  -> {:.300}", format!("{text:?}"), s),
        Err(_) => println!("{:.200}\n  -> PANIC", format!("{text:?}")),
    }
}

#[test]
fn probe() {
    let cases = [
        "variables = [\"x\"]\n[equations]\nx = \"\"\"\\\n    x + \\\n    y\"\"\"\n",
        "variables = [\"x\"]\n[equations]\nx = \"\\u00e9x + y\"\n",
        "variables = [\"x\"]\n[equations]\nx = \"\\x41x + y\"\n",
        "variables = [\"x\"]\n[equations]\nx = \"\\U0001F600x + y\"\n",
        "variables = [\"x\"]\n[equations]\nx = \"\"\"\nx +\r\n y\"\"\"\n",
        "variables = [\"x\"]\n[equations]\nx = { a = 1 }\n",
        "variables = [\"x\"]\n[equations]\nx = \"1e400 * x\"\n",
        "variables = [\"x\"]\n[equations]\nx = \"\\nééé$\"\n",
        "variables = [\"x\"]\n[equations]\nx = \"\\tx + y\"\n",
        "variables = [\"x\"]\n[equations]\nx = \"1e400 * x\"\n",
        "variables = [\"x\"]\n[parameters]\nk = \"1e400\"\n[equations]\nx = \"k * x\"\n",
        "variables = [\"x\"]\n[parameters]\nk = 1_000\n[equations]\nx = \"k * x\"\n",
        "variables = [\"x\"]\n[parameters]\nk = 1_000.5\n[equations]\nx = \"k * x\"\n",
        "variables = [\"x\"]\n[parameters]\nk = 0x10\n[equations]\nx = \"k * x\"\n",
        "variables = [\"x\"]\n[parameters]\nk = -5\n[equations]\nx = \"k * x\"\n",
        "variables = [\"x\"]\n[parameters]\nk = +5\n[equations]\nx = \"k * x\"\n",
        "variables = [\"x\"]\n[parameters]\nk = { uniform = [-1e308, 1e308] }\n[equations]\nx = \"k * x\"\n",
        "variables = [\"x\"]\n[parameters]\nk = { linspace = [-1e308, 1e308] }\n[aggregates]\nc = { sum = \"k_j - k_i\", symmetry = \"antisymmetric\" }\n[equations]\nx = \"k * x + c\"\n",
        "variables = [\"x\"]\n[initial]\nx = { uniform = [-1e308, 1e308] }\n[equations]\nx = \"x\"\n",
        "variables = [\"x\"]\n[initial]\nx = { normal = [0, 1e308] }\n[equations]\nx = \"x\"\n",
        "variables = [\"a\\nb\"]\n[equations]\nx = \"x\"\n",
        "variables = [\"x\"]\n[equations]\n\"a\\nb\" = \"x\"\n",
        "variables = [\"x\"]\n\"a\\nb\" = 1\n",
        "variables = [\"x\"]\n[equations]\nx.y = \"x\"\n",
        "variables = [\"x\"]\n[equations]\nx = \"x\"\n[defaults]\nnormalize = \"a\\nb\"\n",
        "variables = [\"x\"]\n[equations]\nx = \"x\"\n[defaults]\nmeasure = \"a\\nb\"\n",
        "variables = [\"x\"]\n[equations]\nx = \"x\"\n[defaults]\nsigma_w = { \"a\\nb\" = 1 }\n",
        "variables = [\"x\"]\nmismatch = \"a\\nb\"\n[equations]\nx = \"x\"\n",
        "variables = [\"x\"]\n[equations]\nx = '''\nx + $'''\n",
        "variables = [\"x\"]\n[equations]\nx = \"\"\"\\\n   x + $\"\"\"\n",
        "variables = [\"x\"]\n[equations]\nx = \"\\u00e9\"\n",
        "\u{feff}variables = [\"x\"]\n[equations]\nx = \"y\"\n",
        "variables = [\"x\"]\n[equations]\r\nx = \"y\"\r\n",
        "a = [[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[]]]",
        "variables = [\"x\"]\n[equations]\nx = \"é\"\n",
        "variables = [\"x\"]\n[equations]\nx = \"x\\u0000\"\n",
        "variables = [\"x\"]\n[equations]\nx = \"x\"\n[defaults]\ndt = inf\n",
        "variables = [\"x\"]\n[equations]\nx = \"x\"\n[defaults]\ndt = nan\n",
        "variables = [\"x\"]\n[equations]\nx = \"x ^ 1e10\"\n",
        "variables = [\"x\"]\n[equations]\nx = \"x ^ -64\"\n",
        "variables = [\"x\"]\n[equations]\nx = \"x ^ 0.5\"\n",
        "variables = [\"x\"]\n[equations]\nx = \"x ^ -0\"\n",
        "variables = [\"x\"]\n[equations]\nx = \"x ^ 1e-300\"\n",
        "variables = [\"x\"]\n[equations]\nx = \"x ^ 4294967296\"\n",
        "variables = [\"x\"]\n[equations]\nx = \"x ^ 64\"\n",
        "variables = [\"x\"]\n[equations]\nx = \"x / 0\"\n",
        "variables = [\"x\"]\n[equations]\nx = \"x / -0\"\n",
        "variables = [\"x\"]\n[equations]\nx = \"x / (0 * x)\"\n",
    ];
    for c in cases {
        try_one(c);
    }
    let long = format!("variables = [\"x\"]\n[equations]\nx = \"{}x\"\n", "x + ".repeat(2040));
    try_one(&long);
    let long = format!("variables = [\"x\"]\n[equations]\nx = \"{}x\"\n", "x ^ ".repeat(199));
    try_one(&long);
    let long = format!("a = {}{}\n", "[".repeat(100000), "]".repeat(100000));
    try_one(&long);
    let long = format!("a = {}1{}\n", "{b=".repeat(100000), "}".repeat(100000));
    try_one(&long);
}
