//! Bad inputs and the one-line answers they get (docs/ERRORS.md, one test per row).
//!
//! Every row runs the built `sensor-search` in a fresh temporary directory (with
//! the row's files written into it) and asserts the exit code (2 for input the
//! user can fix, 1 for a runtime failure), that stderr is exactly one line
//! starting `error: ` and naming the bad thing, and that `panicked at` never
//! appears. A row the CLI gets wrong would be kept as `#[ignore = "cli: …"]` with what
//! the binary answers, until the CLI is fixed; no row is ignored. At the
//! end, proptest fuzzes the parsers that live only in the CLI (`--omega` lists)
//! and the CLI paths of the others through the binary, with a modest case count.

use std::process::Output;

use assert_cmd::Command;
use proptest::prelude::*;

fn sensor_search() -> Command {
    Command::new(env!("CARGO_BIN_EXE_sensor-search"))
}

/// Settings that make any run that gets past the checks finish at once.
const FAST: [&str; 7] = ["--horizon", "1", "--particles", "8", "--runs", "3", "--bootstrap"];
const FAST_TAIL: &str = "10";
/// The same for `eval` (which has no --bootstrap).
const FAST_EVAL: [&str; 6] = ["--horizon", "1", "--particles", "8", "--runs", "3"];

/// A rank of single sensors on a 3-node chain with `extra` appended.
fn rank(extra: &[&'static str]) -> Vec<&'static str> {
    let mut v = vec!["--graph", "chain3", "--k", "1"];
    v.extend(FAST);
    v.push(FAST_TAIL);
    v.extend(extra);
    v
}

/// An eval on a 5-node chain with `extra` appended.
fn eval(extra: &[&'static str]) -> Vec<&'static str> {
    let mut v = vec!["eval", "--graph", "chain5"];
    v.extend(FAST_EVAL);
    v.extend(extra);
    v
}

/// A rank on `graph` (a spec, or a file written by the row) with `extra` appended.
fn rank_on(graph: &'static str, extra: &[&'static str]) -> Vec<&'static str> {
    let mut v = vec!["--graph", graph];
    v.extend(FAST);
    v.push(FAST_TAIL);
    v.extend(extra);
    v
}

/// `run FILE` with the results under the row's temporary directory.
fn run(file: &'static str) -> Vec<&'static str> {
    vec!["run", file, "--results", "results"]
}

/// What a row expects: exit code and one needle (alternatives split by `|`,
/// compared case-insensitively) that the single stderr line must contain.
fn check(row: &str, files: &[(&str, &[u8])], args: &[&str], code: i32, needle: &str) {
    let dir = tempfile::tempdir().unwrap();
    for (name, content) in files {
        let path = dir.path().join(name);
        if let Some(dir) = name.strip_suffix('/') {
            std::fs::create_dir_all(path.parent().unwrap().join(dir)).unwrap();
        } else {
            std::fs::create_dir_all(path.parent().unwrap()).unwrap();
            std::fs::write(&path, content).unwrap();
        }
    }
    let out = sensor_search()
        .args(args)
        .current_dir(dir.path())
        .timeout(std::time::Duration::from_secs(30))
        .output()
        .unwrap();
    record(row, args, &out);
    assert_answer(row, args, &out, code, needle);
}

/// With NETOBS_ERRORS_TABLE=FILE, appends `row <TAB> args <TAB> exit code <TAB>
/// stderr` (JSON strings) to FILE: the raw material of docs/ERRORS.md.
fn record(row: &str, args: &[&str], out: &Output) {
    let Some(path) = std::env::var_os("NETOBS_ERRORS_TABLE") else {
        return;
    };
    let line = format!(
        "{}\t{}\t{}\t{}\n",
        row,
        serde_json::to_string(args).unwrap(),
        out.status.code().map_or("signal".into(), |c| c.to_string()),
        serde_json::to_string(&String::from_utf8_lossy(&out.stderr)).unwrap()
    );
    let mut file = std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(path)
        .unwrap();
    std::io::Write::write_all(&mut file, line.as_bytes()).unwrap();
}

fn assert_answer(row: &str, args: &[&str], out: &Output, code: i32, needle: &str) {
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!err.contains("panicked at"), "row `{row}` ({args:?}) panicked:\n{err}");
    assert_eq!(
        out.status.code(),
        Some(code),
        "row `{row}` ({args:?}): exit code; stderr:\n{err}"
    );
    assert_eq!(
        err.lines().count(),
        1,
        "row `{row}` ({args:?}): stderr is not one line:\n{err}"
    );
    assert!(
        err.starts_with("error: ") && err.ends_with('\n'),
        "row `{row}`: {err:?}"
    );
    let line = err.to_lowercase();
    assert!(
        needle.split('|').any(|n| line.contains(&n.to_lowercase())),
        "row `{row}` ({args:?}): `{}` does not name `{needle}`",
        err.trim_end()
    );
}

/// `row!(name: ARGS => CODE, "needle")`, optionally with `files [(name, bytes), …]`
/// (a name ending in `/` makes a directory) and attributes such as `#[ignore]`.
macro_rules! row {
    ($(#[$attr:meta])* $name:ident: files [$($file:expr),*] $args:expr => $code:expr, $needle:expr) => {
        $(#[$attr])*
        #[test]
        fn $name() {
            let files: &[(&str, &[u8])] = &[$($file),*];
            check(stringify!($name), files, &$args, $code, $needle);
        }
    };
    ($(#[$attr:meta])* $name:ident: $args:expr => $code:expr, $needle:expr) => {
        row!($(#[$attr])* $name: files [] $args => $code, $needle);
    };
}

// ---------------------------------------------------------------- graph specs
row!(graph_unknown_kind: rank_on("tree5", &["--k", "1"]) => 2, "unknown graph kind `tree`");
row!(graph_uppercase_kind: rank_on("Chain5", &["--k", "1"]) => 2, "unknown graph kind `Chain5`");
row!(graph_chain0: rank_on("chain0", &["--k", "1"]) => 2, "`chain0`: a chain needs at least 1 node");
row!(graph_ring_too_small: rank_on("ring2", &["--k", "1"]) => 2, "ring needs at least 3 nodes");
row!(graph_er_p_above_1: rank_on("er:10:1.5:1", &["--k", "1"]) => 2, "p = 1.5 is outside [0, 1]");
row!(graph_er_p_nan: rank_on("er:10:NaN:1", &["--k", "1"]) => 2, "p = NaN is outside [0, 1]");
row!(graph_ba_m_not_below_n: rank_on("ba:10:10:1", &["--k", "1"]) => 2, "needs 1 ≤ m < N, got m = 10, N = 10");
row!(graph_ws_odd_k: rank_on("ws:10:3:0.1:1", &["--k", "1"]) => 2, "even k with 2 ≤ k < N, got k = 3");
row!(graph_grid_without_x: rank_on("grid3", &["--k", "1"]) => 2, "expected gridRxC");
row!(graph_non_numeric_size: rank_on("chainx", &["--k", "1"]) => 2, "`x` is not a valid node count N");
row!(graph_non_numeric_field: rank_on("er:ten:0.5:1", &["--k", "1"]) => 2, "`ten` is not a valid node count N");
row!(graph_negative_seed: rank_on("er:10:0.5:-1", &["--k", "1"]) => 2, "`-1` is not a valid seed");
row!(graph_missing_seed: rank_on("er:10:0.5:", &["--k", "1"]) => 2, "missing seed");
row!(graph_wrong_field_count: rank_on("er:10:0.5", &["--k", "1"]) => 2, "found 3 fields");
row!(graph_empty: rank_on("", &["--k", "1"]) => 2, "empty graph spec");
row!(graph_too_many_nodes: rank_on("chain2000000", &["--k", "1"]) => 2, "more than 1000000 nodes");
row!(graph_too_many_edges: rank_on("complete100000", &["--k", "1"]) => 2, "more than 10000000");
row!(graph_with_newline: rank_on("tree\n5", &["--k", "1"]) => 2, "`tree\\n5`");

// ---------------------------------------------------------------- edge lists
row!(edges_bad_line: files [("g.txt", b"1 2\na b\n")] rank_on("g.txt", &["--k", "1"])
    => 2, "edge list `g.txt` line 2: `a b` is not an edge (`a` is not a positive integer)");
row!(edges_non_numeric: files [("g.txt", b"1 2\n2 x\n")] rank_on("g.txt", &["--k", "1"])
    => 2, "line 2: `2 x` is not an edge (`x` is not a positive integer)");
row!(edges_fraction: files [("g.txt", b"1 2\n2 3.5\n")] rank_on("g.txt", &["--k", "1"])
    => 2, "`3.5` is not a positive integer");
row!(edges_negative_id: files [("g.txt", b"1 -2\n")] rank_on("g.txt", &["--k", "1"])
    => 2, "`-2` is not a positive integer");
row!(edges_id_zero: files [("g.txt", b"1 2\n0 1\n")] rank_on("g.txt", &["--k", "1"])
    => 2, "line 2: node id 0 (ids are 1-based)");
row!(edges_four_fields: files [("g.txt", b"1 2 3 4\n")] rank_on("g.txt", &["--k", "1"])
    => 2, "expected 2 fields `u v` or 3 `u v weight`, found 4");
row!(edges_id_too_large: files [("g.txt", b"1 2000000\n")] rank_on("g.txt", &["--k", "1"])
    => 2, "node id 2000000 exceeds the limit");
row!(edges_carriage_return_inside_a_line: files [("g.txt", b"1 2\n1\r2 3\n")] rank_on("g.txt", &["--k", "1"])
    => 2, "line 2: `1\\r2 3`");
row!(edges_empty_file: files [("g.txt", b"")] rank_on("g.txt", &["--k", "1"])
    => 2, "edge list `g.txt`: no edges");
row!(edges_only_comments: files [("g.txt", b"# nothing\n\n")] rank_on("g.txt", &["--k", "1"])
    => 2, "edge list `g.txt`: no edges");
row!(edges_only_self_loops: files [("g.txt", b"1 1\n2 2\n")] rank_on("g.txt", &["--k", "1"])
    => 2, "every edge is a self-loop");
row!(edges_nonexistent_file: rank_on("nosuch.txt", &["--k", "1"]) => 2, "`nosuch.txt`");
row!(edges_nonexistent_file_says_so: rank_on("nosuch.txt", &["--k", "1"])
    => 2, "edge list `nosuch.txt` does not exist (and it is not a graph spec");
row!(edges_missing_in_a_directory: rank_on("data/g.txt", &["--k", "1"]) => 2, "edge list `data/g.txt` does not exist");
row!(edges_no_extension_is_a_spec: rank_on("nosuch", &["--k", "1"]) => 2, "graph spec `nosuch`: unknown graph kind");
row!(edges_directory: files [("adir/", b"")] rank_on("adir", &["--k", "1"]) => 2, "edge list `adir` is a directory, not a file");
row!(edges_weight_not_finite: files [("g.txt", b"1 2\n2 3 nan\n")] rank_on("g.txt", &["--k", "1"]) => 2,
    "edge list `g.txt` line 2, column 5: weight `nan` is not a finite number");
row!(edges_weight_not_a_number: files [("g.txt", b"1 2 heavy\n")] rank_on("g.txt", &["--k", "1"]) => 2,
    "edge list `g.txt` line 1, column 5: weight `heavy` is not a number");
row!(edges_both_arcs_with_different_weights: files [("g.txt", b"1 2 0.5\n2 3\n2 1 0.7\n")] rank_on("g.txt", &["--k", "1"]) => 2,
    "edge list `g.txt` line 3: `2 1 0.7`: edge 2–1 is given again with weight 0.7 where it first had 0.5; weights that differ by direction make a directed graph (read it as directed) (first on line 1)");
row!(edges_arc_given_twice_with_different_weights: files [("g.txt", b"1 2 0.5\n1 2 0.7\n")] rank_on("g.txt", &["--k", "1", "--directed"]) => 2,
    "edge list `g.txt` line 2: `1 2 0.7`: edge 1→2 is given again with weight 0.7 where it first had 0.5; netobs does not sum parallel edges: merge them first (first on line 1)");
row!(edges_named_weight_attribute: files [("g.txt", b"1 2 0.5\n")] rank_on("g.txt", &["--k", "1", "--weight", "gap"]) => 2,
    "edge list `g.txt`: weight attribute `gap`: an edge list's weight is its third column");
row!(directed_with_a_generator: rank(&["--directed"]) => 2,
    "--directed applies to edge-list files; `chain3` is a generator (the directed ones are dchainN, dringN and der:N:p:seed)");

// ---------------------------------------------------------------- graph files
row!(graphml_weight_not_finite: files [("g.graphml", b"<graphml><key id=\"w\" for=\"edge\" attr.name=\"weight\" attr.type=\"double\"/><graph edgedefault=\"undirected\">\n<node id=\"a\"/><node id=\"b\"/>\n<edge source=\"a\" target=\"b\"><data key=\"w\">inf</data></edge>\n</graph></graphml>")]
    rank_on("g.graphml", &["--k", "1"]) => 2,
    "graph file `g.graphml` line 3, column 1: edge weight inf is not a finite number");
row!(graphml_weight_not_a_number: files [("g.graphml", b"<graphml><key id=\"w\" for=\"edge\" attr.name=\"weight\"/><graph edgedefault=\"directed\">\n<node id=\"a\"/><node id=\"b\"/>\n<edge source=\"a\" target=\"b\"><data key=\"w\">heavy</data></edge>\n</graph></graphml>")]
    rank_on("g.graphml", &["--k", "1"]) => 2, "graph file `g.graphml` line 3, column 1: edge weight `heavy` is not a number");
row!(graphml_directed_flag_refused: files [("g.graphml", b"<graphml><graph edgedefault=\"directed\">\n<node id=\"a\"/><node id=\"b\"/>\n<edge source=\"a\" target=\"b\"/>\n</graph></graphml>")]
    rank_on("g.graphml", &["--k", "1", "--directed"]) => 2,
    "graph `g.graphml`: directed applies to edge lists; a GraphML, GML or node-link file says itself whether it is directed");
row!(graphml_not_xml: files [("g.graphml", b"<graphml><graph>\n<node id=\"a\">\n")]
    rank_on("g.graphml", &["--k", "1"]) => 2, "graph file `g.graphml` line 1, column 1: not GraphML: the root node was opened but never closed");
row!(graphml_unknown_node: files [("g.graphml", b"<graphml><graph>\n<node id=\"a\"/>\n<edge source=\"a\" target=\"z\"/>\n</graph></graphml>")]
    rank_on("g.graphml", &["--k", "1"]) => 2, "line 3, column 1: edge names node `z`, which is not declared");
row!(gml_attribute_text_and_number: files [("g.gml", b"graph [\n node [ id 0 P 1 ]\n node [ id 1 P \"high\" ]\n edge [ source 0 target 1 ]\n]\n")]
    rank_on("g.gml", &["--k", "1"]) => 2,
    "graph file `g.gml` line 3, column 2: attribute `P` is text here but a number at line 2, column 2");
row!(gml_unclosed: files [("g.gml", b"graph [\n  node [ id 0 ]\n")]
    rank_on("g.gml", &["--k", "1"]) => 2, "graph file `g.gml` line 2, column 15: the graph list is not closed by `]`");
row!(gml_weight_not_a_number: files [("g.gml", b"graph [\n node [ id 0 ]\n node [ id 1 ]\n edge [ source 0 target 1 weight \"x\" ]\n]\n")]
    rank_on("g.gml", &["--k", "1"]) => 2, "graph file `g.gml` line 4, column 2: edge weight `x` is not a number");
row!(node_link_not_json: files [("g.json", b"{\"nodes\": [\n")]
    rank_on("g.json", &["--k", "1"]) => 2, "graph file `g.json` line 2, column 1: not JSON: EOF while parsing a list");
row!(node_link_no_links: files [("g.json", b"{\"nodes\": [{\"id\": 1}]}")]
    rank_on("g.json", &["--k", "1"]) => 2, "graph `g.json`: no \"links\" (or \"edges\") list: not networkx node-link JSON");
row!(node_link_directed_flag_disagrees: files [("g.json", b"{\"directed\": false, \"nodes\": [{\"id\": \"a\"}, {\"id\": \"b\"}], \"links\": [{\"source\": \"a\", \"target\": \"b\", \"weight\": 1}, {\"source\": \"b\", \"target\": \"a\", \"weight\": 2}]}")]
    rank_on("g.json", &["--k", "1"]) => 2,
    "graph `g.json`: links[1]: edge `b`–`a` is given again with weight 2 where it first had 1; weights that differ by direction make a directed graph (read it as directed) (first as links[0])");
row!(node_link_no_nodes: files [("g.json", b"{\"directed\": true, \"nodes\": [], \"links\": []}")]
    rank_on("g.json", &["--k", "1"]) => 2, "graph `g.json`: no nodes");
row!(graph_file_missing: rank_on("nosuch.graphml", &["--k", "1"]) => 2, "graph file `nosuch.graphml` does not exist");
row!(sensors_unknown_label: files [("g.json", b"{\"nodes\": [{\"id\": \"a\"}, {\"id\": \"b\"}], \"links\": [{\"source\": \"a\", \"target\": \"b\"}]}")]
    ["eval", "--graph", "g.json", "--sensors", "a,q", "--horizon", "1", "--particles", "8", "--runs", "3"] => 2,
    "sensors `a,q`: node `q` is not in the graph");
row!(edges_not_utf8: files [("g.txt", b"\xff\xfe 1 2\n")] rank_on("g.txt", &["--k", "1"])
    => 2, "edge list `g.txt` is not UTF-8 text (invalid byte at offset 0)");

// ---------------------------------------------------------------- configs (`run CONFIG`)
const CONFIG_OK: &str = "command = \"rank\"\n[settings]\ngraph = \"chain3\"\nk = 1\nhorizon = 1\nparticles = 8\nruns = 3\nbootstrap = 10\nquiet = true\n";

/// A rank config on chain3 with `extra` lines in `[settings]` (each row's bad
/// value fails before a run would start, so the other settings can be left out).
macro_rules! config {
    ($extra:expr) => {
        concat!(
            "command = \"rank\"\n[settings]\ngraph = \"chain3\"\nquiet = true\n",
            $extra
        )
        .as_bytes()
    };
}

#[test]
fn config_base_is_valid() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("c.toml"), CONFIG_OK).unwrap();
    let out = sensor_search()
        .args(run("c.toml"))
        .current_dir(dir.path())
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
}

row!(config_unknown_setting: files [("c.toml", config!("particels = 8\n"))] run("c.toml")
    => 2, "config `c.toml`: unexpected argument '--particels' found");
row!(config_unknown_top_level_key: files [("c.toml", b"command = \"rank\"\ncolour = \"blue\"\n")] run("c.toml")
    => 2, "unknown field `colour`");
row!(config_unknown_command: files [("c.toml", b"command = \"frobnicate\"\n")] run("c.toml")
    => 2, "command `frobnicate` is not one of");
row!(config_wrong_type: files [("c.toml", config!("runs = \"many\"\n"))] run("c.toml")
    => 2, "invalid value 'many' for '--runs <RUNS>'");
row!(config_wrong_type_table: files [("c.toml", config!("horizon = { a = 1 }\n"))] run("c.toml")
    => 2, "`horizon` must be a string, number, boolean or array");
row!(config_wrong_type_date: files [("c.toml", config!("dt = 1979-05-27\n"))] run("c.toml")
    => 2, "`dt` must be a string, number, boolean or array");
row!(config_wrong_type_array_item: files [("c.toml", config!("omega = [1.0, \"x\", 3.0]\n"))] run("c.toml")
    => 2, "--omega `1,x,3`: `x` is not a number");
row!(config_wrong_type_command: files [("c.toml", b"command = 5\n")] run("c.toml")
    => 2, "config `c.toml` line 1: `command`: invalid type: integer `5`, expected a string");
row!(config_switch_given_a_string: files [("c.toml", config!("fixed_runs = \"yes\"\n"))] run("c.toml")
    => 2, "config `c.toml`: `fixed_runs` is a switch: it must be true or false, not \"yes\"");
row!(config_setting_given_a_boolean: files [("c.toml", config!("runs = true\n"))] run("c.toml")
    => 2, "config `c.toml`: `runs` takes a value, not true");
row!(config_help_key: files [("c.toml", config!("help = true\n"))] run("c.toml")
    => 2, "config `c.toml`: `help` is not a setting");
row!(config_help_override: files [("c.toml", CONFIG_OK.as_bytes())] ["run", "c.toml", "--results", "results", "--", "--help"]
    => 2, "config `c.toml`: `help` (or --help) asks for the help text");
row!(config_missing_command: files [("c.toml", b"[settings]\ngraph = \"chain3\"\n")] run("c.toml")
    => 2, "missing field `command`");
row!(config_empty_file: files [("c.toml", b"")] run("c.toml") => 2, "config `c.toml`: missing field `command`");
row!(config_missing_graph: files [("c.toml", b"command = \"rank\"\n[settings]\nk = 1\n")] run("c.toml")
    => 2, "--graph is required");
row!(config_missing_k: files [("c.toml", b"command = \"rank\"\n[settings]\ngraph = \"chain3\"\n")] run("c.toml")
    => 2, "--k is required");
row!(config_missing_part_name: files [("c.toml", b"command = \"rank\"\n[[part]]\n[part.settings]\nomega = \"sorted\"\n")]
    run("c.toml") => 2, "missing field `name`");
row!(config_particles_zero: files [("c.toml", config!("particles = 0\n"))] run("c.toml")
    => 2, "particles = 0: need at least one particle");
row!(config_sigma_v_negative: files [("c.toml", config!("sigma_v = -0.5\n"))] run("c.toml")
    => 2, "sigma_v = -0.5: must be a positive finite number");
row!(config_runs_negative: files [("c.toml", config!("runs = -3\n"))] run("c.toml")
    => 2, "invalid value '-3' for '--runs <RUNS>'");
row!(config_k_too_large: files [("c.toml", config!("k = 7\n"))] run("c.toml") => 2, "k = 7 exceeds the 3 nodes");
row!(config_horizon_nan: files [("c.toml", config!("horizon = nan\n"))] run("c.toml") => 2, "horizon = NaN: must be finite");
row!(config_part_bad_value: files [("c.toml", config!("k = 1\n[[part]]\nname = \"a\"\n[part.settings]\nomega = \"weird\"\n"))]
    run("c.toml") => 2, "--omega `weird`");
row!(config_not_toml: files [("c.toml", b"this is [not toml\n")] run("c.toml")
    => 2, "config `c.toml` line 1: key with no value, expected `=`");
row!(config_duplicate_key: files [("c.toml", b"command = \"rank\"\ncommand = \"eval\"\n")] run("c.toml")
    => 2, "config `c.toml` line 2: duplicate key `command`");
row!(config_duplicate_setting: files [("c.toml", config!("runs = 3\nruns = 4\n"))] run("c.toml")
    => 2, "config `c.toml` line 6: duplicate key `runs`");
row!(config_unclosed_string: files [("c.toml", config!("omega = \"sorted\n"))] run("c.toml")
    => 2, "config `c.toml` line 5: invalid basic string");
row!(config_nonexistent: run("nosuch.toml") => 2, "config `nosuch.toml` does not exist");
row!(config_directory: files [("cdir/", b"")] run("cdir") => 2, "config `cdir` is a directory, not a file");
row!(config_not_utf8: files [("c.toml", b"\xff\xfe")] run("c.toml")
    => 2, "config `c.toml` is not UTF-8 text (invalid byte at offset 0)");
row!(benchmarks_config_nonexistent: ["benchmarks", "--config", "nosuch.toml"] => 2, "config `nosuch.toml` does not exist");
row!(benchmarks_config_unknown_field: files [("b.toml", b"colour = 1\n")] ["benchmarks", "--config", "b.toml"]
    => 2, "unknown field `colour`");

// ---------------------------------------------------------------- numeric flags
row!(horizon_nan: rank(&["--horizon", "NaN"]) => 2, "horizon = NaN: must be finite");
row!(horizon_inf: rank(&["--horizon", "inf"]) => 2, "horizon = inf: must be finite");
row!(horizon_negative: rank(&["--horizon", "-1"]) => 2, "horizon = -1: must be at least one step");
row!(horizon_zero: rank(&["--horizon", "0"]) => 2, "horizon = 0: must be at least one step");
row!(horizon_too_many_steps: rank(&["--horizon", "1e12"]) => 2, "horizon = 1000000000000: needs");
row!(dt_nan: rank(&["--dt", "NaN"]) => 2, "dt = NaN: must be a positive finite number");
row!(dt_inf: rank(&["--dt", "inf"]) => 2, "dt = inf: must be a positive finite number");
row!(dt_negative: rank(&["--dt", "-0.1"]) => 2, "dt = -0.1: must be a positive finite number");
row!(dt_zero: rank(&["--dt", "0"]) => 2, "dt = 0: must be a positive finite number");
row!(particles_zero: rank(&["--particles", "0"]) => 2, "particles = 0: need at least one particle");
row!(particles_too_many: rank(&["--particles", "18446744073709551615"]) => 2, "the limit is 10000000");
row!(runs_zero: rank(&["--runs", "0"]) => 2, "--runs = 0: need at least one Monte Carlo run");
row!(runs_too_many: rank(&["--runs", "18446744073709551615", "--fixed-runs"])
    => 2, "--runs = 18446744073709551615: the limit is 1000000 Monte Carlo runs per set");
row!(runs_above_limit: rank(&["--runs", "1000001"]) => 2, "--runs = 1000001: the limit is 1000000");
row!(greedy_runs_too_many: ["greedy", "--graph", "chain3", "--k", "1", "--runs", "18446744073709551615"]
    => 2, "--runs = 18446744073709551615: the limit is 1000000");
row!(benchmarks_runs_too_many: ["benchmarks", "--runs", "18446744073709551615"]
    => 2, "--runs = 18446744073709551615: the limit is 1000000");
row!(coupling_nan: rank(&["--coupling", "NaN"]) => 2, "coupling = NaN: must be finite");
row!(coupling_inf: rank(&["--coupling", "inf"]) => 2, "coupling = inf: must be finite");
row!(coupling_negative_inf: rank(&["--coupling", "-inf"]) => 2, "coupling = -inf: must be finite");
row!(coupling_missing_value: rank(&["--coupling", "--quiet"])
    => 2, "invalid value '--quiet' for '--coupling <COUPLING>': invalid float literal");
row!(rossler_coupling_nan: rank(&["--dynamics", "rossler", "--coupling", "NaN"]) => 2, "coupling = NaN: must be finite");
row!(sigma_w_nan: rank(&["--sigma-w", "NaN"]) => 2, "sigma_w = NaN: must be a positive finite number");
row!(sigma_w_inf: rank(&["--sigma-w", "inf"]) => 2, "sigma_w = inf: must be a positive finite number");
row!(sigma_w_negative: rank(&["--sigma-w", "-1"]) => 2, "sigma_w = -1: must be a positive finite number");
row!(sigma_w_zero: rank(&["--sigma-w", "0"]) => 2, "sigma_w = 0: must be a positive finite number");
row!(sigma_v_nan: rank(&["--sigma-v", "NaN"]) => 2, "sigma_v = NaN: must be a positive finite number");
row!(sigma_v_inf: rank(&["--sigma-v", "inf"]) => 2, "sigma_v = inf: must be a positive finite number");
row!(sigma_v_negative: rank(&["--sigma-v", "-1"]) => 2, "sigma_v = -1: must be a positive finite number");
row!(sigma_v_zero: rank(&["--sigma-v", "0"]) => 2, "sigma_v = 0: must be a positive finite number");
row!(threshold_nan: rank(&["--threshold", "NaN"]) => 2, "threshold = NaN: is a fraction of the particle count");
row!(threshold_negative: rank(&["--threshold", "-1"]) => 2, "threshold = -1: is a fraction");
row!(threshold_above_one: rank(&["--threshold", "2"]) => 2, "threshold = 2: is a fraction");
row!(confidence_zero: rank(&["--confidence", "0"]) => 2, "confidence = 0: must lie strictly between 0 and 1");
row!(confidence_one: rank(&["--confidence", "1"]) => 2, "confidence = 1: must lie strictly between 0 and 1");
row!(confidence_nan: rank(&["--confidence", "NaN"]) => 2, "confidence = NaN: must lie strictly between 0 and 1");
row!(round_zero: rank(&["--round", "0"]) => 2, "round = 0: a round needs at least 3 runs");
row!(round_two: rank(&["--round", "2"]) => 2, "round = 2: a round needs at least 3 runs");
row!(keep_zero: rank(&["--keep", "0"]) => 2, "keep = 0: must keep at least one set");
row!(stride_zero: rank(&["--stride", "0", "--observability"]) => 2, "the stride must be at least 1");
row!(transient_negative: rank(&["--transient", "-1"]) => 2, "--transient -1: must lie in [0, horizon = 1)");
row!(transient_past_horizon: rank(&["--transient", "1"]) => 2, "--transient 1: must lie in [0, horizon = 1)");
row!(transient_nan: rank(&["--transient", "NaN"]) => 2, "--transient NaN: must lie in [0, horizon = 1)");
row!(bootstrap_zero: rank(&["--bootstrap", "0"])
    => 2, "--bootstrap 0: the confidence intervals need 10 to 1000000 bootstrap replicates");
row!(bootstrap_too_few: rank(&["--bootstrap", "9"]) => 2, "--bootstrap 9: the confidence intervals need 10 to");
row!(bootstrap_too_many: rank(&["--bootstrap", "18446744073709551615"])
    => 2, "--bootstrap 18446744073709551615: the confidence intervals need");
row!(horizon_not_a_number: rank(&["--horizon", "abc"])
    => 2, "invalid value 'abc' for '--horizon <HORIZON>': invalid float literal");
row!(particles_negative: rank(&["--particles", "-1"])
    => 2, "invalid value '-1' for '--particles <PARTICLES>': invalid digit found in string");
row!(precision_unknown: rank(&["--precision", "f16"])
    => 2, "invalid value 'f16' for '--precision <PRECISION>' [possible values: auto, f64, f32]");
row!(benchmarks_noise_scale_zero: ["benchmarks", "--noise-scale", "0"]
    => 2, "--noise-scale = 0: must be a positive finite factor");
row!(benchmarks_precision_auto: ["benchmarks", "--precision", "auto"]
    => 2, "invalid value 'auto' for '--precision <PRECISION>' [possible values: f64, f32]");
row!(particles_with_newline: rank(&["--particles", "1\n2"]) => 2, "invalid value '1\\n2' for '--particles");
row!(runs_negative: rank(&["--runs", "-1"]) => 2, "invalid value '-1' for '--runs <RUNS>'");
row!(seed_negative: rank(&["--seed", "-1"]) => 2, "invalid value '-1' for '--seed <SEED>'");
row!(dynamics_unknown: rank(&["--dynamics", "foo"])
    => 2, "invalid value 'foo' for '--dynamics <DYNAMICS>' [possible values: kuramoto, rossler]");
row!(flag_unknown: rank(&["--particels", "8"])
    => 2, "unexpected argument '--particels' found (tip: a similar argument exists: '--particles')");
row!(subcommand_unknown: ["frobnicate"] => 2, "unrecognized subcommand 'frobnicate'");
row!(graph_and_system: ["eval", "--graph", "chain3", "--system", "rossler"]
    => 2, "the argument '--graph <SPEC>' cannot be used with '--system <NAME>'");

// ---------------------------------------------------------------- model choices
row!(omega_wrong_count: rank(&["--omega", "1,2"]) => 2, "omega = 2 values: the graph has 3 nodes");
row!(omega_nan: rank(&["--omega", "1,NaN,1"]) => 2, "omega = NaN: frequencies must be finite");
row!(omega_inf: rank(&["--omega", "1,1,inf"]) => 2, "omega = inf: frequencies must be finite");
row!(omega_not_a_number: rank(&["--omega", "1,x,1"]) => 2, "--omega `1,x,1`: `x` is not a number");
row!(omega_unknown_word: rank(&["--omega", "weird"]) => 2, "--omega `weird`: `weird` is not a number");
row!(omega_empty: rank(&["--omega", ""]) => 2, "--omega ``");
row!(omega_trailing_comma: rank(&["--omega", "1,1,1,"]) => 2, "--omega `1,1,1,`: `` is not a number");
row!(omega_with_newline: rank(&["--omega", "1\n2"]) => 2, "--omega `1\\n2`: `1\\n2` is not a number");
row!(couple_unknown: rank(&["--dynamics", "rossler", "--couple", "w"]) => 2, "couple = w: expected one of x, y, z");
row!(measure_unknown_variable: rank(&["--measure", "q"]) => 2, "measure `q`: unknown variable `q`");
row!(measure_not_in_model: rank(&["--measure", "y"]) => 2, "unknown variable `y`; this model's variables are x");
row!(measure_twice: rank(&["--dynamics", "rossler", "--measure", "yy"]) => 2, "measure `yy`: variable `y` given twice");
row!(measure_empty: rank(&["--measure", ""]) => 2, "measure ``: no variable given");
row!(score_unknown: rank(&["--score", "foo"]) => 2, "--score `foo`: expected one of");
row!(eval_score_unknown: eval(&["--sensors", "1", "--score", "deltao"]) => 2, "--score `deltao`: eval scores by eta or bound");
row!(bound_too_costly: ["--graph", "er:200:0.05:1", "--k", "2", "--score", "bound", "--horizon", "500"] => 2,
    "--score: the information bound of 19900 sets on 200 states would cost about 2.0e14 flops");
row!(bound_and_no_bound: eval(&["--sensors", "1", "--bound", "--no-bound"]) => 2, "--bound");
row!(system_unknown: ["eval", "--system", "foo"] => 2, "system = foo: expected one of rossler");
row!(graph_missing: ["eval", "--sensors", "1"] => 2, "--graph is required");

// ---------------------------------------------------------------- model files (`--model FILE`)
/// A valid one-variable model file: each row below breaks one thing of a file like it.
const MODEL_OK: &str = "variables = [\"x\"]\n[equations]\nx = \"-x\"\n";

/// A model file's text (the row writes it as `m.toml`).
macro_rules! model {
    ($($line:expr),* $(,)?) => {
        concat!($($line),*).as_bytes()
    };
}

/// An eval of sensor 1 on a 3-node chain with the row's model file `m.toml`,
/// with `extra` appended.
fn model_eval(extra: &[&'static str]) -> Vec<&'static str> {
    let mut v = vec!["eval", "--model", "m.toml", "--graph", "chain3", "--sensors", "1"];
    v.extend(FAST_EVAL);
    v.extend(extra);
    v
}

/// `simulate` of the row's model file `m.toml` on a 3-node chain (CSV to stdout).
fn model_simulate() -> Vec<&'static str> {
    vec![
        "simulate",
        "--model",
        "m.toml",
        "--graph",
        "chain3",
        "--horizon",
        "1",
        "--csv",
        "-",
    ]
}

#[test]
fn model_base_is_valid() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("m.toml"), MODEL_OK).unwrap();
    for args in [model_eval(&[]), model_simulate()] {
        let out = sensor_search().args(&args).current_dir(dir.path()).output().unwrap();
        assert!(
            out.status.success(),
            "{args:?}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
}

// Reading the file.
row!(model_nonexistent: model_eval(&[]) => 2, "model file `m.toml` does not exist");
row!(model_directory: files [("m.toml/", b"")] model_eval(&[]) => 2, "model file `m.toml` is a directory, not a file");
row!(model_not_utf8: files [("m.toml", b"variables = [\"x\"]\n\xff\n")] model_eval(&[])
    => 2, "model file `m.toml` is not UTF-8 text (invalid byte at offset 18)");
row!(model_not_toml: files [("m.toml", model!("variables = [\"x\"]\n[equations]\nx = -x\n"))] model_eval(&[])
    => 2, "model file `m.toml` line 3, column 5: invalid TOML: string values must be quoted");
row!(model_duplicate_key: files [("m.toml", model!("variables = [\"x\"]\n[equations]\nx = \"-x\"\nx = \"x\"\n"))] model_eval(&[])
    => 2, "model file `m.toml` line 4, column 1: invalid TOML: duplicate key `x`");
row!(model_unknown_top_level_key: files [("m.toml", model!("variables = [\"x\"]\ncolour = \"blue\"\n[equations]\nx = \"-x\"\n"))]
    model_eval(&[]) => 2, "model file `m.toml` line 2, column 1: unknown key `colour` in the model file");

// Variables and names.
row!(model_no_variables: files [("m.toml", model!("[equations]\nx = \"-x\"\n"))] model_eval(&[])
    => 2, "model file `m.toml` line 1, column 1: no `variables` list");
row!(model_too_many_variables: files [("m.toml", model!(
        "variables = [\"a\", \"b\", \"c\", \"d\", \"e\", \"f\", \"g\", \"h\", \"k\"]\n",
        "[equations]\na = \"1\"\n"))]
    model_eval(&[]) => 2, "line 1, column 13: a node needs 1 to 8 variables, not 9");
row!(model_bad_variable_name: files [("m.toml", model!("variables = [\"x\", \"2y\"]\n[equations]\nx = \"-x\"\n"))]
    model_eval(&[]) => 2, "line 1, column 20: variable name `2y` must start with a letter");
row!(model_name_with_a_newline: files [("m.toml", model!("variables = [\"a\\nb\"]\n[equations]\nx = \"-x\"\n"))]
    model_eval(&[]) => 2, "line 1, column 15: variable name `a\\nb` must start with a letter");
row!(model_reserved_name: files [("m.toml", model!("variables = [\"sin\"]\n[equations]\nsin = \"1\"\n"))]
    model_eval(&[]) => 2, "line 1, column 15: `sin` is reserved and cannot name a variable");
row!(model_name_used_twice: files [("m.toml", model!("variables = [\"x\"]\n[parameters]\nx = 1\n[equations]\nx = \"-x\"\n"))]
    model_eval(&[]) => 2, "line 3, column 1: `x` is already a variable");
row!(model_name_ending_in_i: files [("m.toml", model!("variables = [\"x\"]\n[parameters]\nk_i = 1\n[equations]\nx = \"-x\"\n"))]
    model_eval(&[]) => 2, "line 3, column 1: parameter name `k_i` ends in _i or _j");

// Equations.
row!(model_unknown_name: files [("m.toml", model!("variables = [\"x\"]\n[equations]\nx = \"y + 1\"\n"))] model_eval(&[])
    => 2, "line 3, column 6: unknown name `y` (names: x, pi)");
row!(model_variable_without_equation: files [("m.toml", model!("variables = [\"x\", \"y\"]\n[equations]\nx = \"y\"\n"))]
    model_eval(&[]) => 2, "line 2, column 1: variable `y` has no equation");
row!(model_equation_for_a_non_variable: files [("m.toml", model!("variables = [\"x\"]\n[equations]\nx = \"-x\"\ny = \"1\"\n"))]
    model_eval(&[]) => 2, "line 4, column 1: equation for `y`, which is not a variable (variables: x)");
row!(model_edge_name_in_a_node_equation: files [("m.toml", model!("variables = [\"x\"]\n[equations]\nx = \"x_j - x\"\n"))]
    model_eval(&[]) => 2, "line 3, column 6: `x_j` reads one end of an edge");
row!(model_weight_is_reserved: files [("m.toml", model!("variables = [\"x\"]\n[parameters]\nweight = 2\n[equations]\nx = \"-x\"\n"))]
    model_eval(&[]) => 2, "line 3, column 1: `weight` is reserved (an edge expression's arc weight) and cannot name a parameter");
row!(model_arc_quantity_in_a_node_equation: files [("m.toml", model!("variables = [\"x\"]\n[equations]\nx = \"weight * x\"\n"))]
    model_eval(&[]) => 2, "line 3, column 6: `weight` is a quantity of an arc, which only an aggregate's sum reads");
row!(model_node_attribute_missing: files [("m.toml", model!("variables = [\"x\"]\n[parameters]\nP = { attribute = \"power\" }\n[equations]\nx = \"P - x\"\n"))]
    model_eval(&[]) => 2, "line 3, column 5: parameter `P`: the graph has no node attribute `power` (it has no numeric node attributes)");
row!(model_node_attribute_missing_on_one_node: files [
        ("m.toml", model!("variables = [\"x\"]\n[parameters]\nP = { attribute = \"power\" }\n[equations]\nx = \"P - x\"\n")),
        ("g.gml", b"graph [\n node [ id 0 label \"gen\" power 1 ]\n node [ id 1 label \"load\" ]\n edge [ source 0 target 1 ]\n]\n")
    ]
    ["eval", "--model", "m.toml", "--graph", "g.gml", "--sensors", "gen", "--horizon", "1", "--particles", "8", "--runs", "3"] => 2,
    "line 3, column 5: parameter `P`: node load has no node attribute `power` (give the others a value, or a default)");
row!(model_edge_parameter_needs_an_attribute: files [("m.toml", model!("variables = [\"x\"]\n[edge_parameters]\ng = { default = 1 }\n[equations]\nx = \"-x\"\n"))]
    model_eval(&[]) => 2, "line 3, column 5: edge parameter `g` needs attribute = \"NAME\"");
row!(model_division_by_zero: files [("m.toml", model!("variables = [\"x\"]\n[equations]\nx = \"x / (1 - 1)\"\n"))]
    model_eval(&[]) => 2, "line 3, column 6: division by zero");
row!(model_constant_not_finite: files [("m.toml", model!("variables = [\"x\"]\n[equations]\nx = \"x + log(-1)\"\n"))]
    model_eval(&[]) => 2, "line 3, column 10: this function of constants is NaN");
row!(model_number_overflows: files [("m.toml", model!("variables = [\"x\"]\n[parameters]\nk = \"1e400\"\n[equations]\nx = \"-k * x\"\n"))]
    model_eval(&[]) => 2, "line 3, column 6: `1e400` is too large for a number (not finite)");
row!(model_exponent_not_constant: files [("m.toml", model!("variables = [\"x\"]\n[equations]\nx = \"x^x\"\n"))]
    model_eval(&[]) => 2, "line 3, column 8: an exponent must be a constant");
row!(model_unknown_function: files [("m.toml", model!("variables = [\"x\"]\n[equations]\nx = \"foo(x)\"\n"))]
    model_eval(&[]) => 2, "line 3, column 6: unknown function `foo`");
row!(model_sin_of_two: files [("m.toml", model!("variables = [\"x\"]\n[equations]\nx = \"sin(x, x)\"\n"))]
    model_eval(&[]) => 2, "line 3, column 6: `sin` takes one argument, not 2");
row!(model_min_of_one: files [("m.toml", model!("variables = [\"x\"]\n[equations]\nx = \"min(x)\"\n"))]
    model_eval(&[]) => 2, "line 3, column 6: `min` takes two or more arguments");
row!(model_trailing_operator: files [("m.toml", model!("variables = [\"x\"]\n[equations]\nx = \"x +\"\n"))]
    model_eval(&[]) => 2, "line 3, column 9: expected a number, a name or `(`, found the end of the expression");
row!(model_unbalanced_parenthesis: files [("m.toml", model!("variables = [\"x\"]\n[equations]\nx = \"(x + 1\"\n"))]
    model_eval(&[]) => 2, "line 3, column 12: expected `)`, found the end of the expression");
row!(
    /// A multi-line string with line-ending backslashes: the column is the file's.
    model_position_in_a_multi_line_string: files [("m.toml", model!(
        "variables = [\"x\"]\n[equations]\nx = \"\"\"\\\n    -x + \\\n    y\"\"\"\n"))]
    model_eval(&[]) => 2, "line 5, column 5: unknown name `y`"
);
row!(model_unexpected_character: files [("m.toml", model!("variables = [\"x\"]\n[equations]\nx = \"x $ 2\"\n"))]
    model_eval(&[]) => 2, "line 3, column 8: unexpected character `$`");

// Aggregates.
row!(model_bare_variable_in_a_sum: files [("m.toml", model!(
        "variables = [\"x\"]\n[aggregates]\nc = { sum = \"x - x_i\", symmetry = \"general\" }\n[equations]\nx = \"c\"\n"))]
    model_eval(&[]) => 2, "line 3, column 14: an edge expression reads `x` at one end: write x_i (this node) or x_j (the neighbour)");
row!(model_aggregate_in_an_aggregate: files [("m.toml", model!(
        "variables = [\"x\"]\n[aggregates]\nc = { sum = \"x_j - x_i\", symmetry = \"antisymmetric\" }\n",
        "d = { sum = \"c * x_j\", symmetry = \"general\" }\n[equations]\nx = \"c + d\"\n"))]
    model_eval(&[]) => 2, "line 4, column 14: aggregate `c` cannot be used inside an edge expression");
row!(model_scalar_read_at_one_end: files [("m.toml", model!(
        "variables = [\"x\"]\n[parameters]\nk = 2\n[aggregates]\nc = { sum = \"k_j * (x_j - x_i)\", symmetry = \"antisymmetric\" }\n",
        "[equations]\nx = \"c\"\n"))]
    model_eval(&[]) => 2, "line 5, column 14: `k` is one value for every node, so it has no ends: write `k`, not `k_j`");
row!(model_aggregate_without_symmetry: files [("m.toml", model!(
        "variables = [\"x\"]\n[aggregates]\nc = { sum = \"x_j - x_i\" }\n[equations]\nx = \"c\"\n"))]
    model_eval(&[]) => 2, "line 3, column 5: aggregate `c` needs symmetry = \"antisymmetric\", \"symmetric\" or \"general\"");
row!(model_unknown_symmetry: files [("m.toml", model!(
        "variables = [\"x\"]\n[aggregates]\nc = { sum = \"x_j - x_i\", symmetry = \"odd\" }\n[equations]\nx = \"c\"\n"))]
    model_eval(&[]) => 2, "line 3, column 38: symmetry `odd`: expected \"antisymmetric\", \"symmetric\" or \"general\"");
row!(model_not_antisymmetric: files [("m.toml", model!(
        "variables = [\"x\"]\n[aggregates]\nc = { sum = \"x_j * x_i\", symmetry = \"antisymmetric\" }\n[equations]\nx = \"c\"\n"))]
    model_eval(&[]) => 2, "line 3, column 14: aggregate `c`: declared antisymmetric but g(x_j, x_i) = ");
row!(model_not_symmetric: files [("m.toml", model!(
        "variables = [\"x\"]\n[aggregates]\nc = { sum = \"x_j - x_i\", symmetry = \"symmetric\" }\n[equations]\nx = \"c\"\n"))]
    model_eval(&[]) => 2, "line 3, column 14: aggregate `c`: declared symmetric but g(x_j, x_i) = ");

// Parameters.
row!(model_list_of_the_wrong_length: files [("m.toml", model!(
        "variables = [\"x\"]\n[parameters]\nw = [1, 2]\n[equations]\nx = \"-w * x\"\n"))]
    model_simulate() => 2, "line 3, column 5: parameter `w`: 2 values given, but the graph has 3 nodes");
row!(model_linspace_of_three: files [("m.toml", model!(
        "variables = [\"x\"]\n[parameters]\nw = { linspace = [1, 2, 3] }\n[equations]\nx = \"-w * x\"\n"))]
    model_eval(&[]) => 2, "line 3, column 18: parameter `w`.linspace must be two numbers, [first, second]; got 3");
row!(model_normal_negative_sd: files [("m.toml", model!(
        "variables = [\"x\"]\n[parameters]\nw = { normal = [1, -0.1] }\n[equations]\nx = \"-w * x\"\n"))]
    model_eval(&[]) => 2, "line 3, column 16: parameter `w`: a standard deviation must be ≥ 0");
row!(model_uniform_lo_above_hi: files [("m.toml", model!(
        "variables = [\"x\"]\n[parameters]\nw = { uniform = [2, 1] }\n[equations]\nx = \"-w * x\"\n"))]
    model_eval(&[]) => 2, "line 3, column 17: parameter `w`: uniform needs lo ≤ hi");
row!(
    /// Once a panic (rand's Uniform refuses a range wider than f64 holds).
    model_uniform_too_wide: files [("m.toml", model!(
        "variables = [\"x\"]\n[parameters]\nw = { uniform = [-1e308, 1e308] }\n[equations]\nx = \"-w * x\"\n"))]
    model_eval(&[]) => 2, "line 3, column 17: parameter `w`: uniform [lo, hi] is too wide (hi − lo overflows)"
);
row!(model_parameter_two_forms: files [("m.toml", model!(
        "variables = [\"x\"]\n[parameters]\nw = { linspace = [1, 2], normal = [1, 0.1] }\n[equations]\nx = \"-w * x\"\n"))]
    model_eval(&[]) => 2, "line 3, column 5: parameter `w` needs exactly one of linspace, normal, uniform");
row!(model_arrange_random: files [("m.toml", model!(
        "variables = [\"x\"]\n[parameters]\nw = { linspace = [1, 2], arrange = \"random\" }\n[equations]\nx = \"-w * x\"\n"))]
    model_eval(&[]) => 2, "line 3, column 37: arrange `random`: expected \"sorted\" or \"unimodal\"");
row!(model_mismatch_not_a_parameter: files [("m.toml", model!(
        "variables = [\"x\"]\nmismatch = \"k\"\n[parameters]\nk = 1\n[equations]\nx = \"-k * x\"\n"))]
    model_eval(&[]) => 2, "line 2, column 13: mismatch `k` is not a per-node parameter of this model");

// [initial] and [defaults].
row!(model_initial_not_a_variable: files [("m.toml", model!("variables = [\"x\"]\n[equations]\nx = \"-x\"\n[initial]\ny = 0\n"))]
    model_eval(&[]) => 2, "line 5, column 1: [initial] `y` is not a variable");
row!(model_initial_uniform_reversed: files [("m.toml", model!(
        "variables = [\"x\"]\n[equations]\nx = \"-x\"\n[initial]\nx = { uniform = [2, 1] }\n"))]
    model_eval(&[]) => 2, "line 5, column 17: initial `x`: uniform needs lo ≤ hi");
row!(model_variable_ends_in_a_digit: files [("m.toml", model!("variables = [\"x1\"]\n[equations]\nx1 = \"-x1\"\n"))]
    model_eval(&[]) => 2, "line 1, column 15: variable name `x1` ends in a digit");
row!(model_defaults_unknown_key: files [("m.toml", model!("variables = [\"x\"]\n[equations]\nx = \"-x\"\n[defaults]\nsteps = 10\n"))]
    model_eval(&[]) => 2, "line 5, column 1: unknown key `steps` in [defaults] (expected one of dt, horizon, sigma_w, sigma_v, measure, normalize)");
row!(model_sigma_w_zero: files [("m.toml", model!("variables = [\"x\"]\n[equations]\nx = \"-x\"\n[defaults]\nsigma_w = 0\n"))]
    model_eval(&[]) => 2, "line 5, column 11: sigma_w must be positive");
row!(model_sigma_w_missing_a_variable: files [("m.toml", model!(
        "variables = [\"x\", \"y\"]\n[equations]\nx = \"-y\"\ny = \"x\"\n[defaults]\nsigma_w = { x = 0.1 }\n"))]
    model_eval(&[]) => 2, "line 6, column 11: sigma_w gives no value for `y`");
row!(model_measure_unknown_variable: files [("m.toml", model!("variables = [\"x\"]\n[equations]\nx = \"-x\"\n[defaults]\nmeasure = \"q\"\n"))]
    model_eval(&[]) => 2, "line 5, column 12: measure `q`: unknown variable `q`");
row!(model_normalize_unknown: files [("m.toml", model!("variables = [\"x\"]\n[equations]\nx = \"-x\"\n[defaults]\nnormalize = \"bogus\"\n"))]
    model_eval(&[]) => 2, "line 5, column 14: normalize `bogus`: expected \"per-node\" or \"per-variable\"");

// The command line and configs with a model.
row!(model_and_dynamics: files [("m.toml", MODEL_OK.as_bytes())] model_eval(&["--dynamics", "rossler"])
    => 2, "the argument '--model <PATH>' cannot be used with '--dynamics <DYNAMICS>'");
row!(model_measure_flag_not_in_the_model: files [("m.toml", MODEL_OK.as_bytes())] model_eval(&["--measure", "y"])
    => 2, "measure `y`: unknown variable `y`; this model's variables are x");
row!(model_sigma_w_flag_wrong_count: files [("m.toml", model!(
        "variables = [\"x\", \"y\", \"z\"]\n[equations]\nx = \"-y\"\ny = \"x\"\nz = \"-z\"\n"))]
    model_eval(&["--sigma-w", "0.1,0.2"]) => 2, "sigma_w");
row!(model_param_unknown: files [("m.toml", model!("variables = [\"x\"]\n[parameters]\nk = 1\n[equations]\nx = \"-k * x\"\n"))]
    model_eval(&["--param", "q=2"]) => 2, "param = q: model `m` has no such parameter (its parameters: k)");
row!(model_param_not_a_number: files [("m.toml", MODEL_OK.as_bytes())] model_eval(&["--param", "k=two"])
    => 2, "--param `k=two`: expected NAME=VALUE with a number, e.g. rho=0.2");
row!(model_param_not_finite: files [("m.toml", model!("variables = [\"x\"]\n[parameters]\nk = 1\n[equations]\nx = \"-k * x\"\n"))]
    model_eval(&["--param", "k=inf"]) => 2, "param = k=inf: must be finite");
row!(model_param_without_model: eval(&["--sensors", "1", "--param", "k=2"])
    => 2, "the following required arguments were not provided: --model <PATH>");
row!(model_config_inline_bad: files [("c.toml", model!(
        "command = \"eval\"\n[settings]\ngraph = \"chain3\"\nsensors = \"1\"\nquiet = true\n",
        "[model]\nvariables = [\"x\"]\n[model.equations]\nx = \"y\"\n"))]
    run("c.toml") => 2, "model file `c.toml` line 9, column 6: unknown name `y`");
row!(model_config_inline_and_setting: files [("m.toml", MODEL_OK.as_bytes()), ("c.toml", model!(
        "command = \"eval\"\n[settings]\ngraph = \"chain3\"\nsensors = \"1\"\nquiet = true\nmodel = \"m.toml\"\n",
        "[model]\nvariables = [\"x\"]\n[model.equations]\nx = \"-x\"\n"))]
    run("c.toml") => 2, "config `c.toml` holds a [model] table and names a model file in its settings; keep one");

// ---------------------------------------------------------------- ensemble Kalman filter
row!(enkf_one_member: eval(&["--sensors", "1", "--filter", "enkf", "--particles", "1"])
    => 2, "particles = 1: the ensemble Kalman filter needs at least 2 members for a covariance");
row!(enkf_localize_zero: eval(&["--sensors", "1", "--filter", "enkf", "--localize", "0"])
    => 2, "localize = 0: must be a positive finite number");
row!(enkf_inflation_below_one: eval(&["--sensors", "1", "--filter", "enkf", "--inflation", "0.9"])
    => 2, "inflation = 0.9: is a factor on the ensemble spread and must be a finite number ≥ 1");
row!(localize_without_enkf: eval(&["--sensors", "1", "--localize", "2"])
    => 2, "--localize applies only to the ensemble Kalman filter (--filter set to enkf)");
row!(inflation_without_enkf: eval(&["--sensors", "1", "--inflation", "1.1"])
    => 2, "--inflation applies only to the ensemble Kalman filter (--filter set to enkf)");
row!(filter_unknown: eval(&["--sensors", "1", "--filter", "ukf"])
    => 2, "invalid value 'ukf' for '--filter <FILTER>' [possible values: pf, enkf]");

// ---------------------------------------------------------------- sensor specs
row!(precision_f32_too_coarse: eval(&["--sensors", "1", "--precision", "f32", "--sigma-w", "1e-6"])
    => 2, "precision = f32: the truth reaches |x| = ");
row!(sensors_out_of_range: eval(&["--sensors", "9"]) => 2, "sensors `9`: node 9 is out of range (the graph has nodes 1..5)");
row!(sensors_zero: eval(&["--sensors", "0"]) => 2, "sensors `0`: node id 0 (ids are 1-based)");
row!(sensors_duplicate: eval(&["--sensors", "2,2"]) => 2, "sensors `2,2`: node 2 is given twice");
row!(sensors_duplicate_with_variables: eval(&["--sensors", "1,1:x"]) => 2, "node 1 is given twice");
row!(sensors_bad_variable: eval(&["--sensors", "1:q"]) => 2, "sensors `1:q`: unknown variable `q`");
row!(sensors_variable_twice: eval(&["--dynamics", "rossler", "--sensors", "1:yy"]) => 2, "sensors `1:yy`: variable `y` given twice");
row!(sensors_no_variable: eval(&["--sensors", "1:"]) => 2, "sensors `1:`: no variable given");
row!(sensors_empty: eval(&["--sensors", ""]) => 2, "sensors ``: no sensor given");
row!(sensors_blank: eval(&["--sensors", "  "]) => 2, "no sensor given");
row!(sensors_empty_item: eval(&["--sensors", "1,,2"]) => 2, "sensors `1,,2`: item 2 is empty");
row!(sensors_trailing_comma: eval(&["--sensors", "1,2,"]) => 2, "item 3 is empty");
row!(sensors_not_a_number: eval(&["--sensors", "a"]) => 2, "`a` is not a node id");
row!(sensors_negative: eval(&["--sensors", "-1"]) => 2, "`-1` is not a node id");
row!(sensors_fraction: eval(&["--sensors", "1.5"]) => 2, "`1.5` is not a node id");
row!(sensors_huge_id: eval(&["--sensors", "99999999999999999999"]) => 2, "node 99999999999999999999 is out of range");
row!(sensors_newline: eval(&["--sensors", "1\n2"]) => 2, "sensors `1\\n2`");
row!(sensors_missing: eval(&[]) => 2, "--sensors is required");
row!(deltao_sensors_out_of_range: ["deltao", "--graph", "chain5", "--sensors", "9", "--horizon", "1"]
    => 2, "node 9 is out of range");

// ---------------------------------------------------------------- --k
row!(k_zero: rank_on("chain5", &["--k", "0"]) => 2, "--k `0`: a sensor set needs at least one sensor");
row!(k_above_nodes: rank_on("chain5", &["--k", "6"]) => 2, "--k `6`: k = 6 exceeds the 5 nodes");
row!(k_range_above_nodes: rank_on("chain5", &["--k", "1..9"]) => 2, "k = 9 exceeds the 5 nodes");
row!(k_empty_range: rank_on("chain5", &["--k", "3..2"]) => 2, "--k `3..2`: the range is empty (3 > 2)");
row!(k_range_from_zero: rank_on("chain5", &["--k", "0..2"]) => 2, "needs at least one sensor");
row!(k_not_a_number: rank_on("chain5", &["--k", "x"]) => 2, "--k `x`: `x` is not a set size");
row!(k_empty: rank_on("chain5", &["--k", ""]) => 2, "--k ``: `` is not a set size");
row!(k_open_range: rank_on("chain5", &["--k", "..3"]) => 2, "--k `..3`: `` is not a set size");
row!(k_three_dots: rank_on("chain5", &["--k", "1...3"]) => 2, "`.3` is not a set size");
row!(k_negative: rank_on("chain5", &["--k", "-1"]) => 2, "`-1` is not a set size");
row!(k_huge: rank_on("chain5", &["--k", "99999999999999999999"]) => 2, "k = 99999999999999999999 exceeds the 5 nodes");
row!(k_too_many_sets: rank_on("chain60", &["--k", "30"]) => 2, "118264581564861424 sensor sets on 60 nodes is too many");
row!(k_count_beyond_u128: rank_on("chain200", &["--k", "100"])
    => 2, "--k 100: more than 10^38 sensor sets on 200 nodes is too many to enumerate");
row!(k_missing: rank_on("chain5", &[]) => 2, "--k is required");
row!(greedy_k_zero: ["greedy", "--graph", "chain5", "--k", "0"] => 2, "--k 0: greedy search chooses 1..5 sensors");
row!(greedy_k_above_nodes: ["greedy", "--graph", "chain5", "--k", "9"] => 2, "--k 9: greedy search chooses 1..5");
row!(greedy_k_range: ["greedy", "--graph", "chain5", "--k", "1..2"]
    => 2, "invalid value '1..2' for '--k <K>': invalid digit found in string");

// ---------------------------------------------------------------- output
row!(out_under_proc: rank(&["--out", "/proc/x"]) => 1, "cannot create directory `/proc/x`");
row!(out_under_a_regular_file: files [("afile", b"")] rank(&["--out", "afile/sub"])
    => 1, "cannot create directory `afile/sub`: not a directory");
row!(out_is_a_regular_file: files [("afile", b"")] rank(&["--out", "afile"]) => 1, "cannot create directory `afile`");
row!(json_under_a_regular_file: files [("afile", b"")] rank(&["--json", "afile/r.json"]) => 1, "cannot create directory `afile`");
row!(csv_under_proc: rank(&["--csv", "/proc/x.csv"]) => 1, "cannot write `/proc/x.csv.tmp`");
row!(eval_out_under_proc: eval(&["--sensors", "1", "--out", "/proc/x"]) => 1, "cannot create directory `/proc/x`");
row!(greedy_out_under_proc: ["greedy", "--graph", "chain3", "--k", "1", "--horizon", "1", "--particles", "8", "--runs", "3", "--quiet", "--out", "/proc/x"]
    => 1, "cannot create directory `/proc/x`");
row!(simulate_csv_under_a_regular_file: files [("afile", b"")] ["simulate", "--graph", "chain3", "--horizon", "1", "--csv", "afile/x.csv"]
    => 1, "cannot create directory `afile`");
row!(run_results_under_a_regular_file: files [("afile", b""), ("c.toml", CONFIG_OK.as_bytes())]
    ["run", "c.toml", "--results", "afile"] => 1, "cannot create directory `afile");
row!(run_over_a_finished_results_folder: files [("results/c/result.json", b"{}"), ("c.toml", CONFIG_OK.as_bytes())]
    run("c.toml") => 2, "pass --overwrite to replace them");

row!(
    /// With the default settings (horizon 500, 100 runs, 105 sets) the work would take
    /// minutes; the 30 s timeout shows that --out is checked before it starts.
    out_checked_before_the_work: ["--graph", "chain15", "--k", "2", "--quiet", "--out", "/proc/x"]
        => 1, "cannot create directory `/proc/x`"
);
row!(eval_out_checked_before_the_work: ["eval", "--graph", "chain15", "--sensors", "1", "--quiet", "--out", "/proc/x"]
    => 1, "cannot create directory `/proc/x`");
row!(json_is_a_directory: files [("adir/", b"")] rank(&["--json", "adir"]) => 2, "cannot write `adir`: it is a directory");
row!(quiet_keeps_nothing: rank(&["--quiet"])
    => 2, "--quiet prints nothing, so the result would be lost: add --json PATH, --csv PATH or --out DIR");
row!(eval_quiet_keeps_nothing: ["eval", "--graph", "chain3", "--sensors", "1", "--quiet"]
    => 2, "--quiet prints nothing, so the result would be lost: add --json PATH, --csv PATH or --out DIR");
row!(deltao_quiet_keeps_nothing: ["deltao", "--system", "rossler", "--quiet"]
    => 2, "--quiet prints nothing, so the result would be lost: add --json PATH, --csv PATH or --out DIR");
row!(simulate_quiet_keeps_nothing: ["simulate", "--graph", "chain3", "--quiet"]
    => 2, "--quiet prints nothing, so the result would be lost: add --json PATH, --csv PATH or --out DIR");

// ---------------------------------------------------------------- journals, shards, merge, slurm
/// A journal's header line (crates/netobs/src/journal.rs) for a rank run whose
/// recorded settings are empty, so that any real run differs from it.
macro_rules! progress {
    ($command:literal, $shard:literal, $tail:literal) => {
        concat!(
            r#"{"netobs_progress":1,"version":"0.1.0","command":""#,
            $command,
            r#"","config":{},"args":{}"#,
            $shard,
            "}\n",
            $tail
        )
        .as_bytes()
    };
}
const UNFINISHED: &[u8] = progress!("rank", "", "");
const FINISHED: &[u8] = progress!("rank", "", "{\"complete\":true}\n");
const SHARD_1_OF_2: &[u8] = progress!(
    "rank",
    r#","shard":{"index":1,"count":2,"candidates":3}"#,
    "{\"complete\":true}\n"
);
const SHARD_1_OF_2_UNFINISHED: &[u8] = progress!("rank", r#","shard":{"index":1,"count":2,"candidates":3}"#, "");

row!(resume_without_progress: files [("r/", b"")] rank(&["--resume", "r"])
    => 2, "--resume r: no progress.jsonl there, nothing to resume");
row!(resume_different_settings: files [("r/progress.jsonl", UNFINISHED)] rank(&["--resume", "r"])
    => 2, "--resume r: different settings: ");
row!(resume_another_command: files [("r/progress.jsonl", progress!("greedy", "", ""))] rank(&["--resume", "r"])
    => 2, "--resume r: a `greedy` run, not `rank`");
row!(resume_another_format: files [("r/progress.jsonl", b"{\"netobs_progress\":0}\n")] rank(&["--resume", "r"])
    => 2, "`r/progress.jsonl` was written by another version of netobs (journal format 0, this one reads 1)");
row!(resume_not_a_journal: files [("r/progress.jsonl", b"not json\n")] rank(&["--resume", "r"])
    => 2, "`r/progress.jsonl` line 1: not JSON; not a netobs journal?");
row!(resume_and_out: rank(&["--out", "a", "--resume", "b"]) => 2, "cannot be used with");
row!(out_over_an_unfinished_run: files [("r/progress.jsonl", UNFINISHED)] rank(&["--out", "r"])
    => 2, "r holds an unfinished run (0 finished blocks in progress.jsonl); continue it with --resume r");
row!(shard_zero: rank(&["--fixed-runs", "--shard", "0/2"]) => 2, "--shard 0/2: need 1 ≤ I ≤ N");
row!(shard_above_count: rank(&["--fixed-runs", "--shard", "3/2"]) => 2, "--shard 3/2: need 1 ≤ I ≤ N");
row!(shard_not_numbers: rank(&["--fixed-runs", "--shard", "a/b"]) => 2, "--shard a/b: I and N must be whole numbers");
row!(shard_without_slash: rank(&["--fixed-runs", "--shard", "2"]) => 2, "--shard 2: expected I/N");
row!(shard_without_fixed_runs: rank(&["--shard", "1/2"]) => 2, "--shard needs --fixed-runs");
row!(merge_not_a_shard: files [("a/progress.jsonl", FINISHED)] ["merge", "a", "--out", "m"]
    => 2, "a is not a shard (ran without --shard)");
row!(merge_no_journal: files [("a/", b"")] ["merge", "a", "--out", "m"]
    => 2, "a: no progress.jsonl there; not the --out directory of a `rank --shard` run");
row!(merge_missing_shard: files [("s1/progress.jsonl", SHARD_1_OF_2)] ["merge", "s1", "--out", "m"]
    => 2, "shards missing: 2/2");
row!(merge_duplicate_shard: files [("s1/progress.jsonl", SHARD_1_OF_2), ("s1b/progress.jsonl", SHARD_1_OF_2)]
    ["merge", "s1", "s1b", "--out", "m"] => 2, "s1 and s1b are both shard 1/2");
row!(merge_unfinished_shard: files [("s1/progress.jsonl", SHARD_1_OF_2_UNFINISHED)] ["merge", "s1", "--out", "m"]
    => 2, "shard 1/2 in s1 is unfinished (0 blocks)");
row!(merge_without_out: ["merge", "a"] => 2, "merge needs --out DIR: the merged progress.jsonl and the results go there");
row!(slurm_zero_shards: ["slurm", "--shards", "0", "--", "--graph", "chain3", "--k", "1"]
    => 2, "--shards 0: need at least one shard");
row!(slurm_reserved_flag: ["slurm", "--shards", "2", "--", "--out", "x"]
    => 2, "--out is set by the generated scripts; leave it out of the rank arguments");
row!(slurm_bad_rank_args: ["slurm", "--shards", "2", "--", "--particels", "8"]
    => 2, "rank arguments: unexpected argument '--particels' found");
/// A benchmarks config whose `runs` times its 3 rows overflows u64.
const BENCHMARKS_HUGE_RUNS: &[u8] = b"particles = 8\nruns = 9223372036854775807\nhorizon = 1.0\ntransient = 0.2\n\
stride = 10\nseed = 0\nthreshold = 0.5\nresample = \"systematic\"\n\
[[row]]\nsystem = \"rossler\"\nvariable = \"x\"\nprocess_variance = 0.01\nmeasurement_variance = 0.5\n\
[[row]]\nsystem = \"rossler\"\nvariable = \"y\"\nprocess_variance = 0.01\nmeasurement_variance = 0.5\n\
[[row]]\nsystem = \"rossler\"\nvariable = \"z\"\nprocess_variance = 0.01\nmeasurement_variance = 0.5\n";
row!(
    /// A config's `runs` has the same limit as `--runs` (it once overflowed rows × runs).
    benchmarks_config_runs_too_many: files [("b.toml", BENCHMARKS_HUGE_RUNS)] ["benchmarks", "--config", "b.toml"]
        => 2, "runs"
);
row!(benchmarks_resume: files [("r/", b"")] ["benchmarks", "--resume", "r"]
    => 2, "benchmarks cannot --resume (it keeps no journal)");

// ---------------------------------------------------------------- `report DIR`
/// A result.json as an older sensor-search might have written it: other field
/// names, no `version` this binary writes.
const OLD_RESULT: &[u8] =
    br#"{"version": "0.0.1", "config": {"graph": "chain3"}, "sets": [{"rank": 1, "nodes": [1], "eta_median": 0.1}]}"#;

row!(report_not_json: files [("r/result.json", b"not json{")] ["report", "r"] => 2, "`r/result.json` is not JSON");
row!(report_not_a_rank_result: files [("r/result.json", br#"{"node": [], "eta": 0.1}"#)] ["report", "r"]
    => 2, "result.json has no `sets`: is it a rank result?");
row!(report_json_array: files [("r/result.json", b"[1, 2]")] ["report", "r"] => 2, "result.json has no `sets`");
row!(report_older_version: files [("r/result.json", OLD_RESULT)] ["report", "r"]
    => 2, "`r/result.json` is not a rank result of sensor-search 0.1.0 (schema 1): missing field `k` at `config` (written by sensor-search 0.0.1)");
row!(report_no_version: files [("r/result.json", br#"{"sets": []}"#)] ["report", "r"]
    => 2, "missing field `config` (written by a program that records no `version`)");
row!(report_newer_schema: files [("r/result.json", br#"{"sets": [], "schema": 2, "version": "0.2.0"}"#)] ["report", "r"]
    => 2, "`r/result.json` was written by sensor-search 0.2.0 (schema 2); this is sensor-search 0.1.0 (schema 1)");
row!(report_an_evaluation: files [("r/result.json", br#"{"sensors": [1], "eta": 0.1}"#)] ["report", "r"]
    => 2, "`r/result.json` is an evaluation of one set (`eval`): report reads rankings and greedy searches");
row!(report_greedy_not_a_search: files [("g/greedy.json", br#"{"steps": 3}"#)] ["report", "g"]
    => 2, "greedy.json has no `steps`: is it a greedy result?");
row!(report_not_a_results_dir: files [("r/", b"")] ["report", "r"]
    => 2, "`r/result.json` does not exist: is `r` the --out directory of a ranking?");
row!(report_nonexistent_dir: ["report", "nosuch"] => 2, "`nosuch` does not exist");
row!(report_a_file: files [("afile", b"")] ["report", "afile"] => 2, "`afile` is not a directory");

// ---------------------------------------------------------------- sweep
row!(sweep_one_draw: ["sweep", "--graph", "chain5", "--k", "1", "--draws", "1"]
    => 2, "--draws 1: a sweep needs 2 to 10000 draws (default 20)");
row!(sweep_vary_graph_of_a_chain: ["sweep", "--graph", "chain5", "--k", "1", "--vary", "graph"]
    => 2, "--vary graph draws random graphs: give a family's spec without its seed (er:N:p, ba:N:m, ws:N:k:beta, der:N:p), not chain5");
row!(sweep_vary_graph_with_a_seed: ["sweep", "--graph", "er:15:0.3:4", "--k", "1", "--vary", "graph"]
    => 2, "--vary graph: `er:15:0.3:4` with the draw's seed appended is no graph");
row!(sweep_neither_k_nor_sensors: ["sweep", "--graph", "chain5"]
    => 2, "sweep needs --k K (a ranking in each draw) or --sensors S with --against NAME=VALUE");
row!(sweep_against_unknown_setting: ["sweep", "--graph", "chain5", "--sensors", "1", "--against", "sensor=2"]
    => 2, "--against sensor: not a setting of eval (e.g. sensors, omega, coupling, sigma_v)");
row!(sweep_against_without_value: ["sweep", "--graph", "chain5", "--sensors", "1", "--against", "sensors"]
    => 2, "--against sensors: expected NAME=VALUE, e.g. sensors=4,12");

row!(tune_unknown_variable: ["tune", "--system", "cord", "--measure", "w"]
    => 2, "--measure w: expected one of x, y, z");
row!(tune_zero_factor: ["tune", "--system", "cord", "--process-factors", "1,0"]
    => 2, "--process-factors 0: factors must be positive finite numbers");
row!(tune_no_lags: ["tune", "--system", "cord", "--lags", "0"]
    => 2, "--lags 0: test at least one lag");
row!(tune_window_longer_than_the_run: ["tune", "--system", "rossler", "--measure", "x", "--horizon", "0.5", "--window", "100"]
    => 2, "rossler x has 50 steps: need more than --lags = 20 and at least --window = 100");
row!(tune_resume: files [("r/", b"")] ["tune", "--resume", "r"]
    => 2, "tune cannot --resume (it keeps no journal)");
row!(benchmarks_filter_variance_negative: files [("b.toml", BENCHMARKS_FILTER_VARIANCE)] ["benchmarks", "--config", "b.toml"]
    => 2, "row 1 (rossler x): filter_measurement_variance = -1: must be a positive finite number");

/// A benchmarks config whose one row gives the filter a negative measurement variance.
const BENCHMARKS_FILTER_VARIANCE: &[u8] = b"particles = 8\nruns = 2\nhorizon = 1.0\ntransient = 0.5\nstride = 1\nseed = 0\nthreshold = 0.5\nresample = \"systematic\"\n\
[[row]]\nsystem = \"rossler\"\nvariable = \"x\"\nprocess_variance = 0.01\nmeasurement_variance = 0.5\nfilter_measurement_variance = -1\n";

// ---------------------------------------------------------------- fuzzing through the binary

/// Cases of each property below (docs/ERRORS.md adds them up). Each case runs the
/// binary once, so the count is modest.
const BINARY_CASES: u32 = 128;

fn binary_config() -> ProptestConfig {
    ProptestConfig {
        cases: BINARY_CASES,
        failure_persistence: None,
        ..ProptestConfig::default()
    }
}

/// Runs the binary on `args`: no panic, exit 0 or 2, and a failure is one line.
fn answers(args: &[String]) -> Result<Output, TestCaseError> {
    let out = sensor_search()
        .args(args)
        .timeout(std::time::Duration::from_secs(30))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    prop_assert!(!err.contains("panicked at"), "{args:?} panicked: {err}");
    match out.status.code() {
        Some(0) => {}
        Some(2) => {
            prop_assert_eq!(err.lines().count(), 1, "{:?}: not one line: {}", args, err);
            prop_assert!(err.starts_with("error: "), "{err}");
        }
        other => prop_assert!(false, "{args:?}: exit {other:?}: {err}"),
    }
    Ok(out)
}

fn words(args: &[&str]) -> Vec<String> {
    args.iter().map(|s| s.to_string()).collect()
}

/// `--omega` lists near the grammar: numbers, words, blanks and junk, 0–5 items.
fn omega_text() -> impl Strategy<Value = String> {
    let item = prop_oneof![
        (-3.0..3.0_f64).prop_map(|v| v.to_string()),
        proptest::sample::select(vec![
            "NaN",
            "inf",
            "-inf",
            "1e400",
            "",
            " 1 ",
            "x",
            "1,",
            "0x1",
            "reference"
        ])
        .prop_map(String::from),
        "[0-9a-z.+ -]{0,4}",
    ];
    prop_oneof![
        4 => proptest::collection::vec(item, 0..5).prop_map(|v| v.join(",")),
        1 => proptest::sample::select(vec!["reference", "sorted", "unimodal", "random"]).prop_map(String::from),
        // Any text but NUL (no argument can hold it): control characters and line
        // separators are escaped in the message.
        1 => "[^\\x00]{0,8}",
    ]
}

proptest! {
    #![proptest_config(binary_config())]

    /// `--omega` (parsed only in the CLI): a trajectory, or one line naming omega.
    #[test]
    fn omega_lists_get_an_answer(omega in omega_text()) {
        let mut args = words(&["simulate", "--graph", "chain3", "--horizon", "0.2", "--csv", "-", "--omega"]);
        args.push(omega.clone());
        let out = answers(&args)?;
        if out.status.code() == Some(2) {
            let err = String::from_utf8_lossy(&out.stderr);
            prop_assert!(err.contains("omega"), "{omega:?}: {err}");
        }
    }

    /// `--sensors`, `--k` and `--graph` through the CLI: an answer, never a panic.
    #[test]
    fn specs_get_an_answer(
        sensors in "[0-9,:xyz ]{0,6}",
        k in "[0-9.a= ]{0,5}",
        graph in prop_oneof![
            "(chain|ring|star)[0-9]?|grid[0-3]x[0-3]?|er:[0-9]:[0-9.]{0,3}:[0-9]|ba:[0-9]:[0-9]:[0-9]?|ws:[0-9]:[0-9]:[0-9.]{0,3}:[0-9]",
            proptest::sample::select(vec!["chain3", "ring4", "star3", "grid2x2"]).prop_map(String::from),
        ],
    ) {
        let fast = ["--horizon", "0.2", "--particles", "8", "--runs", "3"];
        let mut eval = words(&["eval", "--graph", &graph, "--sensors", &sensors]);
        eval.extend(words(&fast));
        answers(&eval)?;
        let mut rank = words(&["--graph", &graph, "--k", &k, "--bootstrap", "10", "--json", "-"]);
        rank.extend(words(&fast));
        answers(&rank)?;
    }
}
