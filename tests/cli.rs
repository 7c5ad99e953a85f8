//! End-to-end tests of the `sensor-search` binary: output schemas, determinism
//! across thread counts, and one-line errors with exit code 2 for bad input.

use assert_cmd::Command;
use serde_json::Value;

fn sensor_search() -> Command {
    Command::new(env!("CARGO_BIN_EXE_sensor-search"))
}

/// A small, fast experiment: 5-node chain, short horizon, few particles and runs.
const SMALL: [&str; 10] = [
    "--graph",
    "chain5",
    "--horizon",
    "20",
    "--particles",
    "64",
    "--runs",
    "3",
    "--seed",
    "7",
];

/// The stdout of `args`, after checking the command succeeded.
fn stdout_of(args: &[&str]) -> String {
    let out = sensor_search().args(args).output().unwrap();
    assert!(out.status.success(), "stderr: {}", String::from_utf8_lossy(&out.stderr));
    String::from_utf8(out.stdout).unwrap()
}

fn run_json(args: &[&str]) -> Value {
    serde_json::from_str(&stdout_of(&[args, &["--json", "-", "--quiet"]].concat())).expect("stdout is JSON")
}

fn without_timing(mut v: Value) -> Value {
    v.as_object_mut().unwrap().remove("timing");
    v
}

#[test]
fn help_explains_the_tool_and_the_first_command() {
    let out = sensor_search().arg("--help").output().unwrap();
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(out.status.success());
    assert!(text.contains("particle filter"));
    assert!(text.contains("sensor-search --graph chain15 --k 2"));
    for sub in ["rank", "eval", "simulate"] {
        assert!(text.contains(sub), "help lacks {sub}");
    }
}

#[test]
fn simulate_prints_a_time_column_and_one_column_per_state() {
    let out = sensor_search()
        .args([
            "simulate",
            "--graph",
            "chain15",
            "--dynamics",
            "kuramoto",
            "--horizon",
            "50",
            "--csv",
            "-",
        ])
        .output()
        .unwrap();
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    let expected_header: Vec<String> = std::iter::once("t".to_string())
        .chain((1..=15).map(|i| format!("x{i}")))
        .collect();
    assert_eq!(lines[0], expected_header.join(","));
    assert_eq!(lines.len(), 1 + 501);
    assert!(lines[1].starts_with("0.0,"));
    assert!(lines[501].starts_with("50.0,"));

    let out = sensor_search()
        .args([
            "simulate",
            "--graph",
            "chain2",
            "--dynamics",
            "rossler",
            "--horizon",
            "1",
        ])
        .output()
        .unwrap();
    let text = String::from_utf8(out.stdout).unwrap();
    assert_eq!(text.lines().next().unwrap(), "t,x1,y1,z1,x2,y2,z2");
    assert_eq!(text.lines().count(), 1 + 101);
}

#[test]
fn simulate_is_deterministic_in_the_seed() {
    let sim = |seed: &str| {
        sensor_search()
            .args(["simulate", "--graph", "ring6", "--horizon", "5", "--seed", seed])
            .output()
            .unwrap()
            .stdout
    };
    assert_eq!(sim("3"), sim("3"));
    assert_ne!(sim("3"), sim("4"));
}

#[test]
fn rank_json_has_the_contracted_schema_and_sorted_sets() {
    let doc = run_json(&[&SMALL[..], &["--k", "2"]].concat());
    for key in ["config", "graph", "sets", "correlations", "version", "timing"] {
        assert!(doc.get(key).is_some(), "missing {key}");
    }
    let config = &doc["config"];
    for key in [
        "graph",
        "dynamics",
        "particles",
        "runs",
        "horizon",
        "dt",
        "sigma_w",
        "sigma_v",
        "seed",
        "k",
    ] {
        assert!(config.get(key).is_some(), "config lacks {key}");
    }
    assert_eq!(config["seed"], 7);
    assert_eq!(doc["graph"]["nodes"], 5);
    assert_eq!(doc["graph"]["edges"], 4);
    let sets = doc["sets"].as_array().unwrap();
    assert_eq!(sets.len(), 10, "C(5, 2) sets");
    let mut seen = std::collections::BTreeSet::new();
    let mut last = f64::NEG_INFINITY;
    for (i, s) in sets.iter().enumerate() {
        for key in [
            "rank",
            "sensors",
            "variables",
            "eta",
            "eta_q1",
            "eta_q3",
            "eta_nodes",
            "runs",
            "diverged",
            "path_length",
            "p_center",
            "dynamical_mismatch",
        ] {
            assert!(s.get(key).is_some(), "set {i} lacks {key}");
        }
        let eta = s["eta"].as_f64().unwrap();
        assert!(eta >= last, "sets are not sorted by eta");
        last = eta;
        assert!(s["rank"].as_u64().unwrap() <= i as u64 + 1);
        assert_eq!(s["eta_nodes"].as_array().unwrap().len(), 5);
        assert_eq!(s["runs"], 3);
        let sensors: Vec<u64> = s["sensors"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_u64().unwrap())
            .collect();
        assert!(sensors.iter().all(|&n| (1..=5).contains(&n)), "sensors are 1-based");
        assert!(seen.insert(sensors));
    }
    assert_eq!(sets[0]["rank"], 1);
    let corr = &doc["correlations"]["path_length"];
    for key in ["spearman", "spearman_ci", "kendall", "kendall_ci"] {
        assert!(corr.get(key).is_some(), "correlation lacks {key}");
    }
}

#[test]
fn results_do_not_depend_on_the_thread_count() {
    let args = [&SMALL[..], &["--k", "1..2"]].concat();
    let one = run_json(&[&args[..], &["--threads", "1"]].concat());
    let two = run_json(&[&args[..], &["--threads", "2"]].concat());
    assert_eq!(one["sets"].as_array().unwrap().len(), 15);
    assert_eq!(without_timing(one), without_timing(two));
}

/// `--precision f32` is recorded in the JSON and named in the table; its results
/// differ from f64's (other arithmetic and noise) yet do not depend on the threads.
/// The default, `auto`, records what it resolved to: f32 here, with f32's results.
#[test]
fn f32_precision_is_recorded_named_and_thread_independent() {
    let args = [&SMALL[..], &["--k", "1", "--precision", "f32"]].concat();
    let one = run_json(&[&args[..], &["--threads", "1"]].concat());
    let two = run_json(&[&args[..], &["--threads", "2"]].concat());
    assert_eq!(one["config"]["precision"], "f32");
    assert_eq!(without_timing(one.clone()), without_timing(two));
    let wide = run_json(&[&SMALL[..], &["--k", "1", "--precision", "f64"]].concat());
    assert_eq!(wide["config"]["precision"], "f64");
    assert_ne!(one["sets"], wide["sets"]);
    let auto = run_json(&[&SMALL[..], &["--k", "1"]].concat());
    assert_eq!(without_timing(auto), without_timing(one));
    let out = sensor_search().args(&args).output().unwrap();
    let table = String::from_utf8_lossy(&out.stdout);
    assert!(table.contains("· 64 f32 particles ·"), "{table}");
    let out = sensor_search()
        .args(SMALL)
        .args(["--k", "1", "--precision", "f64"])
        .output()
        .unwrap();
    let table = String::from_utf8_lossy(&out.stdout);
    assert!(table.contains("· 64 particles ·"), "{table}");
}

#[test]
fn eval_reports_per_node_quartiles_and_measured_nodes_do_best() {
    let doc = run_json(&[&["eval"], &SMALL[..], &["--sensors", "1,5"]].concat());
    for key in [
        "sensors",
        "variables",
        "eta",
        "eta_nodes",
        "eta_nodes_q1",
        "eta_nodes_q3",
        "runs",
        "diverged",
        "config",
        "timing",
    ] {
        assert!(doc.get(key).is_some(), "eval lacks {key}");
    }
    assert_eq!(doc["sensors"], serde_json::json!([1, 5]));
    let eta: Vec<f64> = doc["eta_nodes"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    let q1: Vec<f64> = doc["eta_nodes_q1"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    let q3: Vec<f64> = doc["eta_nodes_q3"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    for i in 0..5 {
        assert!(q1[i] <= eta[i] && eta[i] <= q3[i]);
    }
    assert!(
        eta[0] < eta[2] && eta[4] < eta[2],
        "measured ends should beat the middle: {eta:?}"
    );
}

#[test]
fn rank_writes_json_and_csv_into_the_output_directory() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    sensor_search()
        .args(SMALL)
        .args(["--k", "1", "--quiet", "--out"])
        .arg(&out)
        .assert()
        .success();
    let json: Value = serde_json::from_slice(&std::fs::read(out.join("result.json")).unwrap()).unwrap();
    assert_eq!(json["sets"].as_array().unwrap().len(), 5);
    let csv = std::fs::read_to_string(out.join("result.csv")).unwrap();
    assert!(csv.starts_with(
        "rank,tie_group,sensors,variables,eta,eta_q1,eta_q3,eta_ci_lo,eta_ci_hi,ratio_to_best,ratio_ci_lo,\
         ratio_ci_hi,indistinguishable_from_best,runs"
    ));
    assert_eq!(csv.lines().count(), 6);
    // η's interval brackets it; the best set is its own match, and every other
    // set's ratio to it is η over η's best over the same runs.
    let sets = json["sets"].as_array().unwrap();
    let best_eta = sets[0]["eta"].as_f64().unwrap();
    assert_eq!(sets[0]["ratio_to_best"], 1.0);
    assert_eq!(sets[0]["indistinguishable_from_best"], true);
    for s in sets {
        let (eta, ci) = (s["eta"].as_f64().unwrap(), &s["eta_ci"]);
        assert!(ci[0].as_f64().unwrap() <= eta && eta <= ci[1].as_f64().unwrap(), "{s}");
        let ratio = s["ratio_to_best"].as_f64().unwrap();
        assert!((ratio - eta / best_eta).abs() < 1e-12 * ratio, "{s}");
        let inside =
            s["ratio_to_best_ci"][0].as_f64().unwrap() <= 1.0 && 1.0 <= s["ratio_to_best_ci"][1].as_f64().unwrap();
        assert_eq!(s["indistinguishable_from_best"], inside);
    }
}

#[test]
fn edge_list_files_are_graphs_and_bad_lines_are_named() {
    let dir = tempfile::tempdir().unwrap();
    let good = dir.path().join("triangle.txt");
    std::fs::write(&good, "# a triangle\n1 2\n2 3\n3 1\n").unwrap();
    let out = sensor_search()
        .args(["simulate", "--horizon", "1", "--graph"])
        .arg(&good)
        .output()
        .unwrap();
    assert!(out.status.success());
    assert!(String::from_utf8(out.stdout).unwrap().starts_with("t,x1,x2,x3\n"));
    let bad = dir.path().join("bad.txt");
    std::fs::write(&bad, "1 2\n2 x\n").unwrap();
    let out = sensor_search()
        .args(["simulate", "--graph"])
        .arg(&bad)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(err.contains("line 2"), "{err}");
}

/// A labelled 5-node path a–e in GraphML, GML and node-link JSON (as networkx writes them).
const PATH5_FILES: [(&str, &str); 3] = [
    (
        "p.graphml",
        r#"<?xml version='1.0' encoding='utf-8'?>
<graphml xmlns="http://graphml.graphdrawing.org/xmlns"><graph edgedefault="undirected">
<node id="a" /><node id="b" /><node id="c" /><node id="d" /><node id="e" />
<edge source="a" target="b" /><edge source="b" target="c" /><edge source="c" target="d" /><edge source="d" target="e" />
</graph></graphml>
"#,
    ),
    (
        "p.gml",
        "graph [\n  node [ id 0 label \"a\" ]\n  node [ id 1 label \"b\" ]\n  node [ id 2 label \"c\" ]\n  node [ id 3 label \"d\" ]\n  node [ id 4 label \"e\" ]\n  edge [ source 0 target 1 ]\n  edge [ source 1 target 2 ]\n  edge [ source 2 target 3 ]\n  edge [ source 3 target 4 ]\n]\n",
    ),
    (
        "p.json",
        r#"{"directed": false, "multigraph": false, "graph": {}, "nodes": [{"id": "a"}, {"id": "b"}, {"id": "c"}, {"id": "d"}, {"id": "e"}], "links": [{"source": "a", "target": "b"}, {"source": "b", "target": "c"}, {"source": "c", "target": "d"}, {"source": "d", "target": "e"}]}"#,
    ),
];

#[test]
fn graph_files_keep_their_labels_and_compute_the_specs_bits() {
    let dir = tempfile::tempdir().unwrap();
    let fast = ["--horizon", "20", "--particles", "64", "--runs", "3", "--seed", "7"];
    let rank_chain = run_json(&[&["--graph", "chain5", "--k", "2", "--bootstrap", "20"][..], &fast].concat());
    let eval_chain = run_json(&[&["eval", "--graph", "chain5", "--sensors", "1,5"][..], &fast].concat());
    for (name, text) in PATH5_FILES {
        let path = dir.path().join(name);
        std::fs::write(&path, text).unwrap();
        let path = path.to_str().unwrap();
        let ranked = run_json(&[&["--graph", path, "--k", "2", "--bootstrap", "20"][..], &fast].concat());
        assert_eq!(
            ranked["graph"]["labels"],
            serde_json::json!(["a", "b", "c", "d", "e"]),
            "{name}"
        );
        for (file_set, chain_set) in ranked["sets"]
            .as_array()
            .unwrap()
            .iter()
            .zip(rank_chain["sets"].as_array().unwrap())
        {
            assert_eq!(
                file_set["eta"], chain_set["eta"],
                "{name}: the same graph gives the same bits"
            );
            assert_eq!(file_set["sensors"], chain_set["sensors"]);
            let labels: Vec<String> = file_set["sensors"]
                .as_array()
                .unwrap()
                .iter()
                .map(|s| ["a", "b", "c", "d", "e"][s.as_u64().unwrap() as usize - 1].to_string())
                .collect();
            assert_eq!(file_set["sensor_labels"], serde_json::json!(labels));
        }
        // Sensors are named by label; the table shows the labels.
        let evaluated = run_json(&[&["eval", "--graph", path, "--sensors", "a,e"][..], &fast].concat());
        assert_eq!(evaluated["eta"], eval_chain["eta"], "{name}");
        assert_eq!(evaluated["sensor_labels"], serde_json::json!(["a", "e"]));
        let out = sensor_search()
            .args(["eval", "--graph", path, "--sensors", "b"])
            .args(fast)
            .output()
            .unwrap();
        let table = String::from_utf8(out.stdout).unwrap();
        assert!(table.starts_with("sensors b on "), "{table}");
        assert!(
            table
                .lines()
                .any(|l| l.trim_start().starts_with("b ") && l.ends_with("sensor")),
            "{table}"
        );
    }
}

/// The η of every set of a ranking, by sensors.
fn etas(ranking: &Value) -> Vec<(Value, Value)> {
    let mut sets: Vec<(Value, Value)> = ranking["sets"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| (s["sensors"].clone(), s["eta"].clone()))
        .collect();
    sets.sort_by_key(|(sensors, _)| sensors.to_string());
    sets
}

/// An undirected graph equals its two-arc digraph, and all-ones weights equal no
/// weights, bit for bit; weights ×2 equal coupling ×2 (a power of two scales
/// exactly). Ranked with the Kuramoto and the Rössler network.
#[test]
fn undirected_equals_both_arcs_and_unit_weights_equal_none() {
    let dir = tempfile::tempdir().unwrap();
    let write = |name: &str, text: &str| {
        let path = dir.path().join(name);
        std::fs::write(&path, text).unwrap();
        path.display().to_string()
    };
    let edges = [(1, 2), (2, 3), (3, 4), (4, 5), (5, 1), (2, 5)];
    let list = |f: &dyn Fn(usize, usize) -> String| edges.iter().map(|&(u, v)| f(u, v)).collect::<String>();
    let plain = write("plain.txt", &list(&|u, v| format!("{u} {v}\n")));
    let arcs = write("arcs.txt", &list(&|u, v| format!("{u} {v}\n{v} {u}\n")));
    let ones = write("ones.txt", &list(&|u, v| format!("{u} {v} 1.0\n")));
    let twos = write("twos.txt", &list(&|u, v| format!("{u} {v} 2\n")));
    for dynamics in ["kuramoto", "rossler"] {
        let rank = |graph: &str, extra: &[&str]| {
            let base = [
                "--graph",
                graph,
                "--dynamics",
                dynamics,
                "--k",
                "2",
                "--horizon",
                "10",
                "--particles",
                "64",
                "--runs",
                "4",
                "--fixed-runs",
                "--bootstrap",
                "20",
            ];
            run_json(&[&base[..], extra].concat())
        };
        let reference = rank(&plain, &[]);
        assert_eq!(
            etas(&rank(&arcs, &["--directed"])),
            etas(&reference),
            "{dynamics}: both arcs"
        );
        assert_eq!(etas(&rank(&ones, &[])), etas(&reference), "{dynamics}: weights 1");
        assert_eq!(
            etas(&rank(&twos, &["--coupling", "0.1"])),
            etas(&rank(&plain, &["--coupling", "0.2"])),
            "{dynamics}: weights 2"
        );
        assert_ne!(
            etas(&rank(&twos, &[])),
            etas(&reference),
            "{dynamics}: the weights are used"
        );
    }
}

/// A directed chain 1 → 2 → … → 5 needs its last node structurally; reversed,
/// its first. The Rössler chain's η tells the direction too: the root, the only
/// node no other drives, is the best single sensor and the sink the worst, and
/// reversing the arcs swaps them (the sink is the only structurally observable
/// single sensor, yet the downstream nodes synchronise to their drive, so a
/// sensor at the root sees them through the dynamics).
#[test]
fn a_reversed_directed_chain_moves_the_structural_sensor_and_eta() {
    let dir = tempfile::tempdir().unwrap();
    let reversed = dir.path().join("reversed.txt");
    std::fs::write(&reversed, "2 1\n3 2\n4 3\n5 4\n").unwrap();
    let reversed = reversed.display().to_string();
    let structure = |graph: &[&str]| run_json(&[&["structure", "--graph"][..], graph].concat());
    let forward = structure(&["dchain5"]);
    assert_eq!(forward["structure"]["minimal_set"], serde_json::json!([5]));
    assert_eq!(forward["structure"]["minimum_sensors"], 1);
    let backward = structure(&[&reversed, "--directed"]);
    assert_eq!(backward["structure"]["minimal_set"], serde_json::json!([1]));
    let eta = |graph: &[&str], sensor: &str| {
        let base = [
            "eval",
            "--dynamics",
            "rossler",
            "--coupling",
            "0.5",
            "--horizon",
            "100",
            "--runs",
            "6",
            "--sensors",
            sensor,
            "--graph",
        ];
        let document = run_json(&[&base[..], graph].concat());
        document["eta"].as_f64().unwrap()
    };
    let (root, sink) = (eta(&["dchain5"], "1"), eta(&["dchain5"], "5"));
    assert!(3.0 * root < sink, "dchain5: eta at the root {root}, at the sink {sink}");
    let (root, sink) = (
        eta(&[&reversed, "--directed"], "5"),
        eta(&[&reversed, "--directed"], "1"),
    );
    assert!(
        3.0 * root < sink,
        "reversed: eta at the root {root}, at the sink {sink}"
    );
    // The set that misses the sink is flagged beside its η.
    let ranked = run_json(&[
        "--graph",
        "dchain5",
        "--k",
        "1",
        "--runs",
        "3",
        "--horizon",
        "10",
        "--bootstrap",
        "20",
    ]);
    for set in ranked["sets"].as_array().unwrap() {
        let missed = set.get("missed_sinks").cloned().unwrap_or(serde_json::json!([]));
        let sink = set["sensors"] == serde_json::json!([5]);
        assert_eq!(
            missed,
            if sink {
                serde_json::json!([])
            } else {
                serde_json::json!([1])
            },
            "{set}"
        );
    }
}

/// The journal's fingerprint covers the weights and the direction: a resume on a
/// graph file whose weight changed is refused.
#[test]
fn resume_refuses_a_graph_whose_weights_or_direction_changed() {
    let dir = tempfile::tempdir().unwrap();
    let graph = dir.path().join("g.txt");
    std::fs::write(&graph, "1 2 0.5\n2 3\n").unwrap();
    let graph = graph.display().to_string();
    let out = dir.path().join("out");
    let out = out.display().to_string();
    let base = [
        "eval",
        "--graph",
        &graph,
        "--sensors",
        "1",
        "--horizon",
        "5",
        "--runs",
        "3",
        "--quiet",
    ];
    let first = sensor_search().args(base).args(["--out", &out]).output().unwrap();
    assert!(first.status.success(), "{}", String::from_utf8_lossy(&first.stderr));
    for (text, extra) in [("1 2 0.25\n2 3\n", &[][..]), ("1 2 0.5\n2 3\n", &["--directed"][..])] {
        std::fs::write(&graph, text).unwrap();
        let again = sensor_search()
            .args(base)
            .args(extra)
            .args(["--resume", &out])
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&again.stderr);
        assert_eq!(again.status.code(), Some(2), "{err}");
        assert!(err.contains("graph_fingerprint") || err.contains("directed"), "{err}");
    }
}

/// The information bound and the particle-count check give the same bits for
/// any thread count, with or without the ranking's journal to take the N_p runs
/// from, and a resumed check recalls its journal in `converge/`.
#[test]
fn the_bound_and_the_particle_count_check_ignore_threads_and_resume() {
    let bound = |threads: &str| {
        without_timing(run_json(&[
            "--graph",
            "ring6",
            "--k",
            "2",
            "--score",
            "bound",
            "--threads",
            threads,
        ]))
    };
    let one = bound("1");
    assert_eq!(one, bound("2"));
    assert!(one["sets"][0]["eta"].is_null() && one["sets"][0]["bound"].as_f64().is_some());
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("c");
    let out = out.to_str().unwrap();
    let base = [
        "--graph",
        "chain5",
        "--k",
        "1",
        "--horizon",
        "10",
        "--particles",
        "32",
        "--runs",
        "4",
        "--fixed-runs",
        "--bootstrap",
        "20",
        "--converge",
        "--keep",
        "3",
    ];
    let check =
        |threads: &str, extra: &[&str]| without_timing(run_json(&[&base[..], &["--threads", threads], extra].concat()));
    let first = check("1", &["--out", out]);
    assert_eq!(first["convergence"]["sets"].as_array().unwrap().len(), 3);
    assert_eq!(first["convergence"]["check_particles"], 128);
    assert!(std::path::Path::new(out).join("converge/progress.jsonl").exists());
    // The N_p side comes from the ranking's journal; without --out it runs again, to the same bits.
    assert!(!std::path::Path::new(out).join("converge/base").exists());
    assert_eq!(check("2", &[]), first);
    let resumed = sensor_search()
        .args(base)
        .args(["--resume", out, "--json", "-", "--quiet"])
        .output()
        .unwrap();
    assert!(resumed.status.success(), "{}", String::from_utf8_lossy(&resumed.stderr));
    let err = String::from_utf8_lossy(&resumed.stderr);
    assert!(err.contains("converge/progress.jsonl"), "{err}");
    let resumed: Value = serde_json::from_slice(&resumed.stdout).unwrap();
    assert_eq!(without_timing(resumed), first);
}

/// greedy's check takes its steps' N_p runs from the search's journal: the same
/// bits as running them again without one.
#[test]
fn greedy_converge_reuses_its_journal_to_the_same_bits() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("g");
    let out = out.to_str().unwrap();
    let base = [
        "greedy",
        "--graph",
        "chain5",
        "--k",
        "2",
        "--horizon",
        "10",
        "--particles",
        "32",
        "--runs",
        "4",
        "--converge",
    ];
    let with_journal = without_timing(run_json(&[&base[..], &["--out", out]].concat()));
    assert_eq!(with_journal["convergence"]["sets"].as_array().unwrap().len(), 2);
    assert!(!std::path::Path::new(out).join("converge/base").exists());
    assert_eq!(without_timing(run_json(&base)), with_journal);
}

/// Bad input: one line on stderr naming the problem, exit code 2, never a panic.
#[test]
fn bad_input_gets_a_one_line_error_and_exit_code_2() {
    let cases: &[(&[&str], &str)] = &[
        (&["--k", "0"], "k"),
        (&["--k", "6"], "exceeds"),
        (&["--k", "2", "--particles", "0"], "particles"),
        (&["--k", "2", "--runs", "0"], "runs"),
        (&["--k", "2", "--sigma-v", "0"], "sigma_v"),
        (&["--k", "2", "--sigma-w", "-1"], "sigma_w"),
        (&["--k", "2", "--sigma-w", "NaN"], "sigma_w"),
        (&["--k", "2", "--horizon", "0.05"], "horizon"),
        (&["--k", "2", "--measure", "q"], "unknown variable"),
        (&["--k", "2", "--threshold", "2"], "threshold"),
        (&["--k", "2", "--omega", "1,2"], "omega"),
        (&["eval", "--sensors", "1,9"], "out of range"),
        (&["eval", "--sensors", "2,2"], "twice"),
        (&["eval", "--sensors", "0"], "node id 0"),
        (&["--k", "2", "--graph", "er:10:1.5:1"], "er:10:1.5:1"),
    ];
    for (extra, needle) in cases {
        let (sub, rest): (&[&str], &[&str]) = if extra[0] == "eval" {
            (&extra[..1], &extra[1..])
        } else {
            (&[], extra)
        };
        let out = sensor_search()
            .args(sub)
            .args(["--horizon", "1", "--runs", "1", "--particles", "8", "--graph", "chain5"])
            .args(rest)
            .output()
            .unwrap();
        let err = String::from_utf8(out.stderr).unwrap();
        assert_eq!(out.status.code(), Some(2), "{extra:?}: {err}");
        assert_eq!(err.lines().count(), 1, "{extra:?}: not one line: {err}");
        assert!(err.contains(needle), "{extra:?}: `{err}` lacks `{needle}`");
        assert!(!err.contains("panicked"));
    }
    let out = sensor_search()
        .args(["--graph", "chain0", "--k", "1"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8(out.stderr).unwrap().contains("chain0"));
}

/// `benchmarks` on a tiny config: schema, δ_o in [0, 1], ordered quartiles, rankings,
/// the same result for any thread count; an unknown config key is a one-line error.
#[test]
fn benchmarks_report_delta_o_eta_quartiles_and_rankings() {
    let dir = tempfile::tempdir().unwrap();
    let settings = "particles = 32\nruns = 3\nhorizon = 20.0\ntransient = 5.0\nstride = 10\nseed = 0\n\
                    threshold = 0.5\nresample = \"systematic\"\n";
    let row = |v: &str| {
        format!(
            "\n[[row]]\nsystem = \"rossler\"\nvariable = \"{v}\"\nprocess_variance = 0.01\nmeasurement_variance = 0.5\n"
        )
    };
    let config = dir.path().join("tiny.toml");
    std::fs::write(&config, format!("{settings}{}{}", row("x"), row("y"))).unwrap();
    let run = |threads: &str, extra: &[&std::ffi::OsStr]| -> Value {
        let out = sensor_search()
            .args(["benchmarks", "--quiet", "--json", "-", "--threads", threads, "--config"])
            .arg(&config)
            .args(extra)
            .output()
            .unwrap();
        assert!(out.status.success(), "stderr: {}", String::from_utf8_lossy(&out.stderr));
        serde_json::from_slice(&out.stdout).expect("stdout is JSON")
    };
    let out_dir = dir.path().join("results");
    let json = run("1", &[]);
    let again = run("2", &["--out".as_ref(), out_dir.as_os_str()]);
    assert_eq!(without_timing(json.clone()), without_timing(again));
    assert_eq!(json["config"]["particles"], 32);
    assert_eq!(json["config"]["runs"], 3);
    assert!(json["version"].is_string() && json["timing"]["wall_seconds"].is_number());
    let rows = json["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 2);
    for (r, v) in rows.iter().zip(["x", "y"]) {
        assert_eq!(
            (r["system"].as_str(), r["variable"].as_str()),
            (Some("rossler"), Some(v))
        );
        for key in ["delta_o", "delta_o_svd"] {
            let d = r[key].as_f64().unwrap();
            assert!((0.0..=1.0).contains(&d), "{key} = {d}");
        }
        let q: Vec<f64> = ["eta_q1", "eta", "eta_q3"]
            .iter()
            .map(|k| r[k].as_f64().unwrap())
            .collect();
        assert!(q[0] <= q[1] && q[1] <= q[2], "quartiles {q:?}");
        assert_eq!(r["runs"], 3);
    }
    for measure in ["delta_o", "eta", "eta_per_variable"] {
        let order = json["rankings"]["rossler"][measure].as_str().unwrap();
        assert!(order.contains('x') && order.contains('y'), "{measure}: {order}");
    }
    // Each normalisation is eval's of the same experiment.
    for r in rows {
        let variable = r["variable"].as_str().unwrap();
        for (normalize, key) in [("per-node", "eta"), ("per-variable", "eta_per_variable")] {
            let doc = run_json(&[
                "eval",
                "--system",
                "rossler",
                "--measure",
                variable,
                "--particles",
                "32",
                "--runs",
                "3",
                "--horizon",
                "20",
                "--sigma-w",
                "0.1",
                "--sigma-v",
                &0.5f64.sqrt().to_string(),
                "--precision",
                "f64",
                "--normalize",
                normalize,
            ]);
            assert_eq!(doc["eta"], r[key], "{variable} {normalize}");
        }
    }
    // The truth on the attractor, and scaled noise, are recorded and change η.
    let moved = run(
        "2",
        &[
            "--start".as_ref(),
            "attractor".as_ref(),
            "--noise-scale".as_ref(),
            "4".as_ref(),
        ],
    );
    assert_eq!(moved["config"]["start"], "attractor");
    assert_eq!(moved["config"]["noise_scale"], 4.0);
    assert!((moved["rows"][0]["sigma_w"].as_f64().unwrap() - 0.2).abs() < 1e-15);
    assert_ne!(moved["rows"][0]["eta"], rows[0]["eta"]);
    let csv = std::fs::read_to_string(out_dir.join("result.csv")).unwrap();
    assert!(
        csv.starts_with("system,variable,process_variance,measurement_variance,filter_measurement_variance,delta_o")
    );
    assert_eq!(csv.lines().count(), 3);

    let bad = dir.path().join("bad.toml");
    std::fs::write(&bad, format!("{settings}particls = 5\n{}", row("x"))).unwrap();
    let out = sensor_search()
        .args(["benchmarks", "--config"])
        .arg(&bad)
        .output()
        .unwrap();
    let err = String::from_utf8(out.stderr).unwrap();
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert_eq!(err.lines().count(), 1, "not one line: {err}");
    assert!(err.contains("particls"), "{err}");
}

/// `tune` on a tiny config: innovation tests per candidate, the proposal the
/// smallest misfit per degree of freedom, and a tuned config whose benchmarks
/// table reproduces the proposal's η bit for bit (same truth, sensors and
/// filter) while the sensors' noise and the untuned row stay as they were; a
/// filter that assumes 100 × the sensors' noise variance fails the variance test.
#[test]
fn tune_proposes_noise_levels_and_writes_a_config_that_reproduces_them() {
    let dir = tempfile::tempdir().unwrap();
    let row = |v: &str| {
        format!(
            "\n[[row]]\nsystem = \"rossler\"\nvariable = \"{v}\"\nprocess_variance = 0.01\nmeasurement_variance = 0.5\n"
        )
    };
    let config = dir.path().join("tiny.toml");
    std::fs::write(
        &config,
        format!(
            "particles = 32\nruns = 3\nhorizon = 20.0\ntransient = 5.0\nstride = 10\nseed = 0\nthreshold = 0.5\n\
             resample = \"systematic\"\n{}{}",
            row("x"),
            row("y")
        ),
    )
    .unwrap();
    let out_dir = dir.path().join("tuned");
    let out = sensor_search()
        .args([
            "tune",
            "--quiet",
            "--json",
            "-",
            "--measure",
            "x",
            "--runs",
            "3",
            "--lags",
            "5",
            "--window",
            "50",
        ])
        .args([
            "--process-factors",
            "0.0001,1",
            "--measurement-factors",
            "1,100",
            "--config",
        ])
        .arg(&config)
        .arg("--out")
        .arg(&out_dir)
        .output()
        .unwrap();
    assert!(out.status.success(), "stderr: {}", String::from_utf8_lossy(&out.stderr));
    let doc: Value = serde_json::from_slice(&out.stdout).unwrap();
    let rows = doc["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 1);
    let candidates = rows[0]["candidates"].as_array().unwrap();
    assert_eq!(candidates.len(), 4);
    let ratio = |c: &Value| c["misfit"].as_f64().unwrap() / c["degrees_of_freedom"].as_f64().unwrap();
    for c in candidates {
        assert_eq!(c["degrees_of_freedom"], 3 * 7);
        assert!(
            c["nis"].as_f64().unwrap() > 0.0 && c["p_value"].as_f64().is_some(),
            "{c}"
        );
    }
    let best = (0..4)
        .min_by(|&a, &b| ratio(&candidates[a]).total_cmp(&ratio(&candidates[b])))
        .unwrap();
    assert_eq!(rows[0]["proposed"], best);
    for (i, c) in candidates.iter().enumerate() {
        let assumed = c["filter_measurement_variance"].as_f64().unwrap();
        if i % 2 == 1 {
            // The filter assumes 100 × the sensors' variance: its innovations are far too small.
            assert!(
                (assumed / 50.0 - 1.0).abs() < 1e-12 && c["nis"].as_f64().unwrap() < 0.2,
                "{c}"
            );
            assert!(c["p_value"].as_f64().unwrap() < 1e-6, "{c}");
        }
    }
    let tuned = out_dir.join("tuned.toml");
    let out = sensor_search()
        .args(["benchmarks", "--quiet", "--json", "-", "--config"])
        .arg(&tuned)
        .output()
        .unwrap();
    assert!(out.status.success(), "stderr: {}", String::from_utf8_lossy(&out.stderr));
    let table: Value = serde_json::from_slice(&out.stdout).unwrap();
    let (x, y) = (&table["rows"][0], &table["rows"][1]);
    let proposal = &candidates[best];
    assert_eq!(x["process_variance"], proposal["process_variance"]);
    assert_eq!(
        x["filter_measurement_variance"],
        proposal["filter_measurement_variance"]
    );
    assert_eq!(x["measurement_variance"], 0.5);
    assert_eq!(x["eta"], proposal["eta"]);
    assert_eq!(x["eta_per_variable"], proposal["eta_per_variable"]);
    assert_eq!(
        (
            y["process_variance"].as_f64(),
            y["filter_measurement_variance"].as_f64()
        ),
        (Some(0.01), Some(0.5))
    );
    assert!(
        std::fs::read_to_string(out_dir.join("result.csv"))
            .unwrap()
            .lines()
            .count()
            == 5
    );
}

#[test]
fn deltao_of_the_rossler_system_measured_through_y_is_resolvable_and_machine_readable() {
    let out = sensor_search()
        .args([
            "deltao",
            "--system",
            "rossler",
            "--measure",
            "y",
            "--horizon",
            "20",
            "--json",
            "-",
        ])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let doc: Value = serde_json::from_slice(&out.stdout).unwrap();
    for key in ["delta_o", "delta_o_svd", "resolvable", "samples", "config"] {
        assert!(doc.get(key).is_some(), "deltao lacks {key}");
    }
    // O is constant for y measured: rows (0,1,0), (1,a,0), (a,a²−1,−1), a = 0.398.
    let a: f64 = 0.398;
    let o = [[0.0, 1.0, 0.0], [1.0, a, 0.0], [a, a * a - 1.0, -1.0]];
    let mut oto = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            oto[i][j] = (0..3).map(|k| o[k][i] * o[k][j]).sum();
        }
    }
    let (lo, hi) = symmetric3_extreme_eigenvalues(oto);
    let exact = lo / hi;
    let delta = doc["delta_o"].as_f64().unwrap();
    assert!((delta - exact).abs() < 1e-9 * exact, "delta_o {delta} vs exact {exact}");
    assert!((doc["delta_o_svd"].as_f64().unwrap() - exact).abs() < 1e-9 * exact);
    assert_eq!(doc["resolvable"], true);
}

/// Smallest and largest eigenvalue of a symmetric 3×3 matrix (trigonometric method).
fn symmetric3_extreme_eigenvalues(m: [[f64; 3]; 3]) -> (f64, f64) {
    let q = (m[0][0] + m[1][1] + m[2][2]) / 3.0;
    let p1 = m[0][1].powi(2) + m[0][2].powi(2) + m[1][2].powi(2);
    let p2 = (0..3).map(|i| (m[i][i] - q).powi(2)).sum::<f64>() + 2.0 * p1;
    let p = (p2 / 6.0).sqrt();
    let b: Vec<Vec<f64>> = (0..3)
        .map(|i| (0..3).map(|j| (m[i][j] - if i == j { q } else { 0.0 }) / p).collect())
        .collect();
    let det = b[0][0] * (b[1][1] * b[2][2] - b[1][2] * b[2][1]) - b[0][1] * (b[1][0] * b[2][2] - b[1][2] * b[2][0])
        + b[0][2] * (b[1][0] * b[2][1] - b[1][1] * b[2][0]);
    let phi = (det / 2.0).clamp(-1.0, 1.0).acos() / 3.0;
    let hi = q + 2.0 * p * phi.cos();
    let lo = q + 2.0 * p * (phi + 2.0 * std::f64::consts::PI / 3.0).cos();
    (lo, hi)
}

#[test]
fn rank_can_order_by_delta_o_with_eta_beside_it() {
    let doc = run_json(&[
        "--graph",
        "chain3",
        "--k",
        "all",
        "--score",
        "deltao",
        "--horizon",
        "30",
        "--particles",
        "32",
        "--runs",
        "2",
    ]);
    let sets = doc["sets"].as_array().unwrap();
    assert_eq!(sets.len(), 7, "2^3 - 1 non-empty sets");
    let deltas: Vec<f64> = sets.iter().map(|s| s["delta_o"].as_f64().unwrap()).collect();
    assert!(
        deltas.windows(2).all(|w| w[0] >= w[1]),
        "not sorted by delta_o: {deltas:?}"
    );
    assert_eq!(sets[0]["sensors"], serde_json::json!([1, 2, 3]));
    assert!(sets.iter().all(|s| s["eta"].is_number()));
    assert!(doc["correlations"]["delta_o"].is_object());
    assert_eq!(doc["config"]["score"], "delta_o");
}

#[test]
fn racing_drops_clearly_worse_sets_early_identically_for_any_thread_count() {
    let args = [
        "--graph",
        "chain6",
        "--k",
        "1",
        "--horizon",
        "40",
        "--particles",
        "48",
        "--runs",
        "24",
        "--round",
        "6",
        "--keep",
        "2",
        "--confidence",
        "0.9",
    ];
    let one = run_json(&[&args[..], &["--threads", "1"]].concat());
    let two = run_json(&[&args[..], &["--threads", "2"]].concat());
    let runs: Vec<u64> = one["sets"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["runs"].as_u64().unwrap())
        .collect();
    assert!(
        runs[..2].iter().all(|&r| r == 24),
        "the leaders get every run: {runs:?}"
    );
    assert!(
        runs.iter().all(|&r| r % 6 == 0 && r >= 6),
        "whole rounds only: {runs:?}"
    );
    assert!(runs.iter().any(|&r| r < 24), "no set was dropped: {runs:?}");
    assert_eq!(one["config"]["racing"]["keep"], 2);
    assert_eq!(without_timing(one), without_timing(two));
    let fixed = run_json(&[&args[..], &["--fixed-runs"]].concat());
    assert!(fixed["config"]["racing"].is_null());
    assert!(fixed["sets"].as_array().unwrap().iter().all(|s| s["runs"] == 24));
}

const GREEDY: [&str; 13] = [
    "greedy",
    "--graph",
    "chain7",
    "--k",
    "2",
    "--horizon",
    "20",
    "--particles",
    "48",
    "--runs",
    "4",
    "--seed",
    "3",
];

#[test]
fn greedy_extends_its_set_each_step_compares_heuristics_and_ignores_threads() {
    let one = run_json(&[&GREEDY[..], &["--threads", "1", "--round", "3"]].concat());
    let two = run_json(&[&GREEDY[..], &["--threads", "2", "--round", "3"]].concat());
    assert_eq!(without_timing(one.clone()), without_timing(two));
    for key in ["config", "graph", "steps", "comparison", "version", "timing"] {
        assert!(one.get(key).is_some(), "greedy JSON lacks {key}");
    }
    assert_eq!(one["config"]["k"], 2);
    assert_eq!(one["graph"]["nodes"], 7);
    let steps = one["steps"].as_array().unwrap();
    assert_eq!(steps.len(), 2);
    let mut previous: Vec<u64> = Vec::new();
    for (i, s) in steps.iter().enumerate() {
        assert_eq!(s["step"], i as u64 + 1);
        assert_eq!(s["candidates"], 7 - i as u64);
        let sensors: Vec<u64> = s["sensors"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_u64().unwrap())
            .collect();
        assert_eq!(sensors.len(), i + 1);
        assert!(
            previous.iter().all(|p| sensors.contains(p)),
            "{sensors:?} does not extend {previous:?}"
        );
        let added = s["added"].as_u64().unwrap();
        assert!((1..=7).contains(&added) && sensors.contains(&added) && !previous.contains(&added));
        let runs = s["runs"].as_u64().unwrap();
        assert!((1..=4).contains(&runs), "runs {runs}");
        assert!(s["runs_spent"].as_u64().unwrap() <= 4 * (7 - i as u64));
        let (q1, eta, q3) = (
            s["eta_q1"].as_f64().unwrap(),
            s["eta"].as_f64().unwrap(),
            s["eta_q3"].as_f64().unwrap(),
        );
        assert!(q1 <= eta && eta <= q3 && eta > 0.0);
        previous = sensors;
    }
    for heuristic in ["path_length", "closeness"] {
        let c = &one["comparison"][heuristic];
        assert_eq!(c["sensors"].as_array().unwrap().len(), 2, "{heuristic}");
        assert!(c["eta"].as_f64().unwrap() > 0.0, "{heuristic}");
        assert_eq!(c["runs"], 4);
    }
    // On a 7-node chain the greedy p-median starts at the middle node 4.
    assert_eq!(one["comparison"]["closeness"]["sensors"], serde_json::json!([3, 4]));
    assert_eq!(one["comparison"]["path_length"]["sensors"], serde_json::json!([1, 4]));
}

/// Asserts the first interval cell (its `[`) starts in one column on every row of `rows`.
fn assert_one_interval_column(rows: &[&str], table: &str) {
    let column_of_interval = |line: &str| line.find('[').map(|b| line[..b].chars().count());
    let columns: Vec<_> = rows.iter().map(|l| column_of_interval(l)).collect();
    assert!(columns.iter().all(|c| c.is_some() && *c == columns[0]), "{table}");
}

/// Rows of a table that start (after spaces) with a number and have an interval.
fn numbered_rows(table: &str) -> Vec<&str> {
    table
        .lines()
        .filter(|l| l.trim_start().starts_with(|c: char| c.is_ascii_digit()) && l.contains('['))
        .collect()
}

/// Twelve of 15 chain nodes print as up to 29 characters ("1,2,…,12").
const TWELVE_OF_CHAIN15: [&str; 14] = [
    "--graph",
    "chain15",
    "--k",
    "12",
    "--horizon",
    "1",
    "--particles",
    "8",
    "--runs",
    "1",
    "--threads",
    "1",
    "--seed",
    "0",
];

#[test]
fn greedy_table_keeps_its_columns_for_sets_longer_than_the_sensors_heading() {
    let table = stdout_of(&[&["greedy", "--score", "path-length"][..], &TWELVE_OF_CHAIN15].concat());
    let steps = numbered_rows(&table);
    let sets: Vec<&str> = table
        .lines()
        .filter(|l| {
            ["greedy  ", "path length ", "closeness  "]
                .iter()
                .any(|m| l.starts_with(m))
        })
        .collect();
    assert_eq!((steps.len(), sets.len()), (12, 3), "{table}");
    for rows in [steps, sets] {
        assert_one_interval_column(&rows, &table);
    }
}

#[test]
fn rank_table_keeps_its_columns_for_sets_longer_than_the_sensors_heading() {
    let table = stdout_of(&[&["rank", "--fixed-runs"][..], &TWELVE_OF_CHAIN15].concat());
    let rows = numbered_rows(&table);
    assert_eq!(rows.len(), 455, "{table}");
    assert_one_interval_column(&rows, &table);
}

#[test]
fn greedy_rejects_impossible_set_sizes_in_one_line() {
    for k in ["0", "8"] {
        let out = sensor_search()
            .args(["greedy", "--graph", "chain7", "--k", k])
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(2), "--k {k}");
        let err = String::from_utf8(out.stderr).unwrap();
        assert_eq!(err.lines().count(), 1, "{err}");
        assert!(err.contains("--k"), "{err}");
    }
}

#[test]
fn greedy_by_path_length_writes_json_and_csv_into_the_output_directory() {
    let dir = std::env::temp_dir().join(format!("netobs-greedy-{}", std::process::id()));
    let out = sensor_search()
        .args(&GREEDY[..])
        .args(["--score", "path-length", "--out"])
        .arg(&dir)
        .output()
        .unwrap();
    assert!(out.status.success(), "stderr: {}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.contains("closeness") && text.contains("path length"), "{text}");
    let json: Value = serde_json::from_slice(&std::fs::read(dir.join("greedy.json")).unwrap()).unwrap();
    // Path-length greedy equals the path-length heuristic's own set.
    let last = &json["steps"][1];
    assert_eq!(last["sensors"], json["comparison"]["path_length"]["sensors"]);
    assert_eq!(last["value"], 8.0);
    let csv = std::fs::read_to_string(dir.join("greedy.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 2 + 2);
    assert!(csv.starts_with("method,step,added,sensors,eta"));
    let svg = std::fs::read_to_string(dir.join("eta_vs_count.svg")).unwrap();
    assert!(svg.contains("number of sensors") && !svg.contains("NaN"));
    // report.md: the additions in order and the heuristics' sets beside the greedy one.
    let report = std::fs::read_to_string(dir.join("report.md")).unwrap();
    let added: Vec<String> = json["steps"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| format!("| {} | {} |", s["step"], s["added"]))
        .collect();
    for needle in added.iter().map(String::as_str).chain([
        "## The order of the additions",
        "| greedy p-median (path length) |",
        "| top-k closeness |",
        "[eta_vs_count.svg](eta_vs_count.svg)",
    ]) {
        assert!(report.contains(needle), "report.md lacks {needle}:\n{report}");
    }
    // `report DIR` rebuilds the same file from greedy.json.
    std::fs::remove_file(dir.join("report.md")).unwrap();
    let again = sensor_search().arg("report").arg(&dir).output().unwrap();
    assert!(again.status.success(), "{}", String::from_utf8_lossy(&again.stderr));
    assert_eq!(std::fs::read_to_string(dir.join("report.md")).unwrap(), report);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// `report DIR` reads result.json typed: the same report.md again from an intact
/// document, and a one-line error naming the field when a field the report
/// reads has another name (as a document of another version would).
#[test]
fn report_reads_the_document_back_and_refuses_a_renamed_field() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("rank");
    sensor_search()
        .args(SMALL)
        .args(["--k", "2", "--quiet", "--out"])
        .arg(&out)
        .assert()
        .success();
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    std::fs::remove_file(out.join("report.md")).unwrap();
    sensor_search().arg("report").arg(&out).assert().success();
    assert_eq!(std::fs::read_to_string(out.join("report.md")).unwrap(), report);
    let json = std::fs::read_to_string(out.join("result.json")).unwrap();
    for (field, renamed) in [
        ("path_length", "path_len"),
        ("ratio_to_best", "ratio"),
        ("spearman", "rho"),
    ] {
        let key = format!("\"{field}\":");
        assert!(json.contains(&key), "result.json has no {key}");
        std::fs::write(out.join("result.json"), json.replace(&key, &format!("\"{renamed}\":"))).unwrap();
        let refused = sensor_search().arg("report").arg(&out).output().unwrap();
        assert_eq!(refused.status.code(), Some(2));
        let stderr = String::from_utf8_lossy(&refused.stderr);
        assert!(
            stderr.contains(&format!("missing field `{field}`")) && stderr.lines().count() == 1,
            "{stderr}"
        );
    }
}

#[test]
fn out_directories_get_svg_figures() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("rank");
    sensor_search()
        .args(SMALL)
        .args(["--k", "1..2", "--quiet", "--out"])
        .arg(&out)
        .assert()
        .success();
    for name in ["ranked.svg", "eta_vs_path_length.svg", "eta_vs_count.svg"] {
        let svg = std::fs::read_to_string(out.join(name)).unwrap_or_else(|_| panic!("{name} missing"));
        assert!(
            svg.contains("<svg") && svg.trim_end().ends_with("</svg>"),
            "{name} is not an SVG"
        );
        assert!(!svg.contains("NaN"), "{name} has NaN");
    }
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(
        report.contains("## What explains η") && report.contains("path_length"),
        "{report}"
    );
    assert!(report.contains("[ranked.svg](ranked.svg)"));
    let ranked = std::fs::read_to_string(out.join("ranked.svg")).unwrap();
    assert!(!ranked.contains("log scale"));
    let log = dir.path().join("rank-log");
    sensor_search()
        .args(SMALL)
        .args(["--k", "1..2", "--quiet", "--log-scale", "--out"])
        .arg(&log)
        .assert()
        .success();
    let ranked = std::fs::read_to_string(log.join("ranked.svg")).unwrap();
    assert!(ranked.contains("log scale"), "--log-scale draws η on a log axis");
    let out = dir.path().join("eval");
    sensor_search()
        .args(["eval"])
        .args(SMALL)
        .args(["--sensors", "1,5", "--quiet", "--out"])
        .arg(&out)
        .assert()
        .success();
    let svg = std::fs::read_to_string(out.join("boxplot.svg")).unwrap();
    assert!(
        svg.contains("omega") && svg.contains("node"),
        "boxplot lacks its labels"
    );
}

#[test]
fn run_executes_every_part_of_a_config_and_flags_override_it() {
    let dir = tempfile::tempdir().unwrap();
    let config = dir.path().join("two-pairs.toml");
    std::fs::write(
        &config,
        "command = \"eval\"\n[settings]\ngraph = \"chain5\"\nhorizon = 20\nparticles = 32\nruns = 3\nquiet = true\n\
         [[part]]\nname = \"ends\"\nsettings = { sensors = \"1,5\" }\n\
         [[part]]\nname = \"middle\"\nsettings = { sensors = [2, 4] }\n",
    )
    .unwrap();
    let results = dir.path().join("results");
    sensor_search()
        .arg("run")
        .arg(&config)
        .arg("--results")
        .arg(&results)
        .args(["--", "--runs", "2"])
        .assert()
        .success();
    for (part, sensors) in [("ends", [1, 5]), ("middle", [2, 4])] {
        let doc: Value =
            serde_json::from_slice(&std::fs::read(results.join("two-pairs").join(part).join("result.json")).unwrap())
                .unwrap();
        assert_eq!(doc["sensors"], serde_json::json!(sensors));
        assert_eq!(doc["runs"], 2, "the flag after -- overrides the config's runs = 3");
        assert_eq!(doc["config"]["particles"], 32);
    }
    std::fs::write(
        &config,
        "command = \"eval\"\n[settings]\ngraph = \"chain5\"\nparticels = 32\n",
    )
    .unwrap();
    let out = sensor_search().arg("run").arg(&config).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(err.contains("particels") && err.lines().count() == 1, "{err}");
    std::fs::write(&config, "command = \"eval\"\nsetings = {}\n").unwrap();
    let out = sensor_search().arg("run").arg(&config).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8(out.stderr).unwrap().contains("setings"));
}

#[test]
fn greedy_parts_of_a_config_get_one_report_and_figure_side_by_side() {
    let dir = tempfile::tempdir().unwrap();
    let config = dir.path().join("two-filters.toml");
    std::fs::write(
        &config,
        "command = \"greedy\"\n[settings]\ngraph = \"chain7\"\nk = 2\nhorizon = 20\nparticles = 48\nruns = 4\nseed = 3\nquiet = true\n\
         [[part]]\nname = \"pf\"\nsettings = { filter = \"pf\" }\n\
         [[part]]\nname = \"enkf\"\nsettings = { filter = \"enkf\", localize = 2.0 }\n",
    )
    .unwrap();
    let results = dir.path().join("results");
    sensor_search()
        .arg("run")
        .arg(&config)
        .arg("--results")
        .arg(&results)
        .assert()
        .success();
    let both = results.join("two-filters");
    let report = std::fs::read_to_string(both.join("report.md")).unwrap();
    for (part, health) in [("pf", "N_eff/N_p"), ("enkf", "spread/error")] {
        let doc: Value = serde_json::from_slice(&std::fs::read(both.join(part).join("greedy.json")).unwrap()).unwrap();
        assert!(
            report.contains(&format!("**{part}** ([report]({part}/report.md))")),
            "{report}"
        );
        for step in doc["steps"].as_array().unwrap() {
            let eta = format!("{:.5}", step["eta"].as_f64().unwrap());
            let row = report
                .lines()
                .find(|l| l.starts_with(&format!("| {} |", step["step"])))
                .unwrap_or_else(|| panic!("no row for step {}:\n{report}", step["step"]));
            assert!(
                row.contains(&eta) && row.contains(health),
                "{part} step {}: {row}",
                step["step"]
            );
        }
    }
    assert!(report.contains("share the model, the seed"), "{report}");
    let svg = std::fs::read_to_string(both.join("eta_vs_count.svg")).unwrap();
    assert!(
        svg.contains("\npf\n") && svg.contains("\nenkf\n") && !svg.contains("NaN"),
        "{svg}"
    );
    // `report DIR` rebuilds the same file from the parts' greedy.json.
    std::fs::remove_file(both.join("report.md")).unwrap();
    sensor_search().arg("report").arg(&both).assert().success();
    assert_eq!(std::fs::read_to_string(both.join("report.md")).unwrap(), report);
}

#[test]
fn runs_that_diverge_are_counted_warned_about_and_never_nan() {
    // Rössler at dt 0.2 with σ_w = 5: every particle leaves to infinity.
    let forced = [
        "--graph",
        "chain3",
        "--dynamics",
        "rossler",
        "--dt",
        "0.2",
        "--sigma-w",
        "5",
        "--particles",
        "32",
        "--runs",
        "4",
        "--horizon",
        "40",
        "--quiet",
    ];
    for command in [
        &["eval", "--sensors", "1"][..],
        &["rank", "--k", "1", "--fixed-runs"][..],
    ] {
        let out = sensor_search()
            .args(command)
            .args(forced)
            .args(["--json", "-"])
            .output()
            .unwrap();
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        let text = String::from_utf8(out.stdout).unwrap();
        assert!(!text.contains("NaN") && !text.contains("inf"), "{text}");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(stderr.contains("diverge"), "{command:?}: {stderr}");
        let v: Value = serde_json::from_str(&text).unwrap();
        let records: Vec<&Value> = match v.get("sets") {
            Some(sets) => sets.as_array().unwrap().iter().collect(),
            None => vec![&v],
        };
        for r in records {
            assert_eq!(r["diverged"], 4, "{r}");
            assert!(r["eta"].is_null(), "no η from diverged runs: {r}");
        }
    }
}

#[cfg(unix)]
#[test]
fn a_device_given_as_output_is_written_in_place_not_replaced() {
    // `--json /dev/null` once renamed a temporary file onto /dev/null.
    let out = sensor_search()
        .args(SMALL)
        .args(["--k", "1", "--quiet", "--json", "/dev/null", "--csv", "/dev/null"])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    use std::os::unix::fs::FileTypeExt;
    let kind = std::fs::metadata("/dev/null").unwrap().file_type();
    assert!(kind.is_char_device(), "/dev/null is no longer a device");
}

/// Every command that writes a result takes --json, --csv and --out, writing
/// the same bytes to each, and with --quiet prints nothing on stdout.
#[test]
fn every_result_command_takes_json_csv_and_out_and_quiet_prints_nothing() {
    let fast = ["--horizon", "2", "--particles", "16", "--runs", "3"];
    let commands: [(&str, Vec<&str>); 6] = [
        (
            "result",
            [&["--graph", "chain4", "--k", "1", "--bootstrap", "10"][..], &fast].concat(),
        ),
        (
            "result",
            [&["eval", "--graph", "chain4", "--sensors", "1"][..], &fast].concat(),
        ),
        (
            "greedy",
            [&["greedy", "--graph", "chain4", "--k", "1"][..], &fast].concat(),
        ),
        (
            "result",
            vec!["deltao", "--graph", "chain4", "--sensors", "1", "--horizon", "5"],
        ),
        ("trajectory", vec!["simulate", "--graph", "chain4", "--horizon", "1"]),
        (
            "result",
            vec![
                "benchmarks",
                "--system",
                "rossler",
                "--runs",
                "2",
                "--particles",
                "16",
                "--horizon",
                "41",
            ],
        ),
    ];
    for (stem, args) in commands {
        let dir = tempfile::tempdir().unwrap();
        let (json, csv, out) = (
            dir.path().join("a.json"),
            dir.path().join("a.csv"),
            dir.path().join("out"),
        );
        let run = sensor_search()
            .args(&args)
            .arg("--quiet")
            .arg("--json")
            .arg(&json)
            .arg("--csv")
            .arg(&csv)
            .arg("--out")
            .arg(&out)
            .output()
            .unwrap();
        assert!(
            run.status.success(),
            "{args:?}: {}",
            String::from_utf8_lossy(&run.stderr)
        );
        assert!(
            run.stdout.is_empty(),
            "{args:?} printed {}",
            String::from_utf8_lossy(&run.stdout)
        );
        let read = |p: &std::path::Path| std::fs::read(p).unwrap();
        assert_eq!(read(&json), read(&out.join(format!("{stem}.json"))), "{args:?}");
        assert_eq!(read(&csv), read(&out.join(format!("{stem}.csv"))), "{args:?}");
        let doc: Value = serde_json::from_slice(&read(&json)).unwrap();
        assert!(doc.get("version").is_some(), "{args:?}");
        assert!(
            read(&csv).split(|&b| b == b'\n').count() >= 3,
            "{args:?}: a header and rows"
        );
    }
}

/// simulate --json carries the trajectory the CSV has, with the settings.
#[test]
fn simulate_json_is_the_csv_with_its_settings() {
    let run = |flag: &str| {
        let out = sensor_search()
            .args(["simulate", "--graph", "chain3", "--horizon", "0.5", flag, "-"])
            .output()
            .unwrap();
        assert!(out.status.success());
        String::from_utf8(out.stdout).unwrap()
    };
    let doc: Value = serde_json::from_str(&run("--json")).unwrap();
    let csv = run("--csv");
    let rows: Vec<Vec<f64>> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    assert_eq!(doc["variables"], serde_json::json!(["x1", "x2", "x3"]));
    assert_eq!(doc["config"]["horizon"], 0.5);
    let states = doc["states"].as_array().unwrap();
    assert_eq!(states.len(), rows.len());
    for ((row, state), t) in rows.iter().zip(states).zip(doc["t"].as_array().unwrap()) {
        assert!((row[0] - t.as_f64().unwrap()).abs() < 1e-12);
        let state: Vec<f64> = state.as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect();
        assert_eq!(row[1..], state[..]);
    }
}
