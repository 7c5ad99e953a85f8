//! `sensor-search sweep`: a draw is exactly the ranking (or the pair of
//! evaluations) its seed gives, the summaries are over those draws, and a
//! sweep resumed after losing a draw ends with the same result.

use std::path::Path;
use std::process::Command;

use serde_json::Value;

fn sensor_search() -> Command {
    Command::new(env!("CARGO_BIN_EXE_sensor-search"))
}

const FAST: [&str; 8] = [
    "--horizon",
    "3",
    "--particles",
    "24",
    "--runs",
    "6",
    "--bootstrap",
    "50",
];

fn json_of(args: &[&str]) -> Value {
    let out = sensor_search().args(args).args(["--json", "-"]).output().unwrap();
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

fn without_timing(mut v: Value) -> Value {
    v.as_object_mut().unwrap().remove("timing");
    v
}

#[test]
fn each_draw_is_the_ranking_of_its_seed_and_the_summary_is_over_the_draws() {
    let sweep = json_of(
        &[
            &[
                "sweep", "--graph", "chain6", "--k", "1", "--omega", "random", "--draws", "3", "--seed", "7",
            ][..],
            &FAST,
        ]
        .concat(),
    );
    let draws = sweep["draws"].as_array().unwrap();
    assert_eq!(draws.len(), 3);
    let mut path_rhos = Vec::new();
    for (d, draw) in draws.iter().enumerate() {
        let seed = (7 + d).to_string();
        let rank = json_of(
            &[
                &["--graph", "chain6", "--k", "1", "--omega", "random", "--seed", &seed][..],
                &FAST,
            ]
            .concat(),
        );
        assert_eq!(draw["seed"], 7 + d as u64);
        assert_eq!(draw["best"], rank["sets"][0]["sensors"]);
        assert_eq!(draw["best_eta"], rank["sets"][0]["eta"]);
        assert_eq!(
            draw["spearman"]["path_length"],
            rank["correlations"]["path_length"]["spearman"]
        );
        assert_eq!(draw["spearman"]["degree"], rank["correlations"]["degree"]["spearman"]);
        path_rhos.push(draw["spearman"]["path_length"].as_f64().unwrap());
    }
    let summary = &sweep["summary"]["spearman_path_length"];
    let mean = path_rhos.iter().sum::<f64>() / 3.0;
    assert!((summary["mean"].as_f64().unwrap() - mean).abs() < 1e-12);
    assert_eq!(summary["n"], 3);
    assert_eq!(summary["positive"], path_rhos.iter().filter(|&&r| r > 0.0).count());
    let ci = &summary["mean_ci"];
    assert!(ci[0].as_f64().unwrap() <= mean && mean <= ci[1].as_f64().unwrap());
    assert!(!sweep["verdicts"].as_array().unwrap().is_empty());
}

#[test]
fn graph_draws_rank_the_family_member_of_each_draw() {
    let sweep = json_of(
        &[
            &[
                "sweep", "--graph", "ba:8:2", "--vary", "graph", "--k", "1", "--draws", "2",
            ][..],
            &FAST,
        ]
        .concat(),
    );
    for (d, draw) in sweep["draws"].as_array().unwrap().iter().enumerate() {
        let graph = format!("ba:8:2:{}", d + 1);
        assert_eq!(draw["graph"], graph.as_str());
        let seed = d.to_string();
        let rank = json_of(&[&["--graph", &graph, "--k", "1", "--seed", &seed][..], &FAST].concat());
        assert_eq!(draw["best_eta"], rank["sets"][0]["eta"]);
        assert_eq!(
            draw["partial_mismatch_given_path_length"].is_null(),
            rank["correlations"]["dynamical_mismatch"].is_null()
        );
    }
}

#[test]
fn an_intervention_is_the_ratio_of_the_two_evaluations_of_each_draw() {
    let sweep = json_of(
        &[
            &[
                "sweep",
                "--graph",
                "chain6",
                "--sensors",
                "2,5",
                "--against",
                "sensors=1,6",
                "--draws",
                "2",
            ][..],
            &FAST,
        ]
        .concat(),
    );
    for (d, draw) in sweep["draws"].as_array().unwrap().iter().enumerate() {
        let seed = d.to_string();
        let eval = |sensors: &str| {
            json_of(
                &[
                    &["eval", "--graph", "chain6", "--sensors", sensors, "--seed", &seed][..],
                    &FAST[..6],
                ]
                .concat(),
            )["eta"]
                .as_f64()
                .unwrap()
        };
        let (before, after) = (eval("2,5"), eval("1,6"));
        assert_eq!(draw["eta_before"], before);
        assert_eq!(draw["eta_after"], after);
        assert_eq!(draw["ratio"], after / before);
    }
    let logs: Vec<f64> = sweep["draws"]
        .as_array()
        .unwrap()
        .iter()
        .map(|d| d["ratio"].as_f64().unwrap().ln())
        .collect();
    let geometric = ((logs[0] + logs[1]) / 2.0).exp();
    assert!((sweep["ratio"].as_f64().unwrap() - geometric).abs() < 1e-12);
}

fn sweep_json(dir: &Path) -> Value {
    without_timing(serde_json::from_slice(&std::fs::read(dir.join("sweep.json")).unwrap()).unwrap())
}

#[test]
fn a_sweep_that_lost_a_draw_resumes_to_the_same_result() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("sweep");
    let args = [
        &["sweep", "--graph", "chain5", "--k", "2", "--draws", "3", "--fixed-runs"][..],
        &FAST,
    ]
    .concat();
    let run = |flag: &str| {
        let out = sensor_search().args(&args).arg(flag).arg(&dir).output().unwrap();
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        String::from_utf8(out.stderr).unwrap()
    };
    run("--out");
    let whole = sweep_json(&dir);
    for name in [
        "sweep.csv",
        "sweep.svg",
        "report.md",
        "draw-01/progress.jsonl",
        "draw-03/progress.jsonl",
    ] {
        assert!(dir.join(name).is_file(), "{name} missing");
    }
    std::fs::remove_dir_all(dir.join("draw-02")).unwrap();
    let warnings = run("--resume");
    assert_eq!(
        warnings.matches("finished blocks are not run again").count(),
        2,
        "{warnings}"
    );
    assert_eq!(sweep_json(&dir), whole);
}

#[test]
fn shards_of_the_draws_join_into_the_whole_sweep() {
    let tmp = tempfile::tempdir().unwrap();
    let args = [
        &["sweep", "--graph", "chain5", "--k", "1", "--draws", "3", "--fixed-runs"][..],
        &FAST,
    ]
    .concat();
    let run = |extra: &[&str], flag: &str, dir: &Path| {
        let out = sensor_search()
            .args(&args)
            .args(extra)
            .arg(flag)
            .arg(dir)
            .output()
            .unwrap();
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        String::from_utf8(out.stderr).unwrap()
    };
    let [whole, one, two, joined] = ["whole", "one", "two", "joined"].map(|n| tmp.path().join(n));
    run(&[], "--out", &whole);
    run(&["--shard", "1/2"], "--out", &one);
    run(&["--shard", "2/2"], "--out", &two);
    let shard = sweep_json(&two);
    assert_eq!(shard["config"]["shard"]["index"], 2);
    assert_eq!(shard["draws"].as_array().unwrap().len(), 2, "draws 2 and 3 of 3");
    assert_eq!(shard["draws"][0]["draw"], 2);
    std::fs::create_dir(&joined).unwrap();
    for (from, draw) in [(&one, "draw-01"), (&two, "draw-02"), (&two, "draw-03")] {
        std::fs::create_dir(joined.join(draw)).unwrap();
        std::fs::copy(
            from.join(draw).join("progress.jsonl"),
            joined.join(draw).join("progress.jsonl"),
        )
        .unwrap();
    }
    let warnings = run(&[], "--resume", &joined);
    assert_eq!(
        warnings.matches("finished blocks are not run again").count(),
        3,
        "{warnings}"
    );
    assert_eq!(sweep_json(&joined), sweep_json(&whole));
}

/// The best-set column widens to the longest set: twelve of chain15's nodes
/// print as up to 29 characters, and every draw's η still starts in one column.
#[test]
fn sweep_table_keeps_its_columns_for_sets_longer_than_the_best_heading() {
    let args = [
        &[
            "sweep", "--graph", "chain15", "--k", "12", "--omega", "random", "--draws", "2", "--seed", "1",
        ][..],
        &FAST,
    ]
    .concat();
    let out = sensor_search().args(&args).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let table = String::from_utf8(out.stdout).unwrap();
    let heading = table
        .lines()
        .find(|l| l.trim_start().starts_with("draw"))
        .expect("a heading");
    let eta_end = heading.find("best eta").expect("a best eta heading") + "best eta".len();
    let draws: Vec<&str> = table
        .lines()
        .skip_while(|l| !l.trim_start().starts_with("draw"))
        .skip(1)
        .take(2)
        .collect();
    assert_eq!(draws.len(), 2, "{table}");
    for row in &draws {
        // draw, seed, best, best eta: η ends where its heading does.
        let tokens: Vec<&str> = row.split_whitespace().take(4).collect();
        assert_eq!(tokens[2].split(',').count(), 12, "{table}");
        let eta_at = row.find(&format!(" {} ", tokens[3])).expect("η after the set") + 1;
        assert_eq!(eta_at + tokens[3].len(), eta_end, "{table}");
    }
}
