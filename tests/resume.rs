//! Nothing finished is lost: an interrupted run (SIGINT, `kill -9`, a torn last
//! line) resumed with `--resume` ends with the same result as an uninterrupted
//! one; `rank --shard` slices merged with `merge` equal the single run; the
//! scripts `slurm` writes, run by hand, give that same result.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

use serde_json::Value;

fn sensor_search() -> Command {
    Command::new(env!("CARGO_BIN_EXE_sensor-search"))
}

/// 45 sensor pairs × 10 runs: a few seconds, long enough to interrupt mid-way.
const LONG: [&str; 14] = [
    "--graph",
    "chain10",
    "--k",
    "2",
    "--runs",
    "10",
    "--particles",
    "200",
    "--horizon",
    "100",
    "--seed",
    "5",
    "--fixed-runs",
    "--quiet",
];

/// 15 sensor pairs × 4 short runs: well under a second.
const SHORT: [&str; 14] = [
    "--graph",
    "chain6",
    "--k",
    "2",
    "--runs",
    "4",
    "--particles",
    "50",
    "--horizon",
    "10",
    "--seed",
    "2",
    "--fixed-runs",
    "--quiet",
];

fn run(args: &[&str], extra: &[&str]) -> Output {
    sensor_search().args(args).args(extra).output().unwrap()
}

fn ok(out: &Output) {
    assert!(out.status.success(), "stderr: {}", String::from_utf8_lossy(&out.stderr));
}

fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

fn result_without_timing(dir: &Path) -> Value {
    let text = std::fs::read_to_string(dir.join("result.json")).unwrap();
    let mut v: Value = serde_json::from_str(&text).unwrap();
    v.as_object_mut().unwrap().remove("timing");
    v
}

fn journal_lines(dir: &Path) -> usize {
    std::fs::read_to_string(dir.join("progress.jsonl")).map_or(0, |t| t.lines().count())
}

/// Starts `args --out dir` and waits until the journal holds `blocks` blocks.
fn start_and_wait(args: &[&str], dir: &Path, blocks: usize) -> Child {
    let mut command = sensor_search();
    command.args(args).arg("--out").arg(dir);
    spawn_and_wait(command, dir, blocks)
}

/// Spawns `command` and waits until `dir`'s journal holds `blocks` blocks.
fn spawn_and_wait(mut command: Command, dir: &Path, blocks: usize) -> Child {
    let mut child = command.stdout(Stdio::null()).stderr(Stdio::piped()).spawn().unwrap();
    let deadline = Instant::now() + Duration::from_secs(60);
    while journal_lines(dir) < blocks + 1 {
        assert!(
            child.try_wait().unwrap().is_none(),
            "finished before it could be interrupted"
        );
        assert!(Instant::now() < deadline, "no progress within 60 s");
        std::thread::sleep(Duration::from_millis(5));
    }
    child
}

fn path(dir: &Path) -> &str {
    dir.to_str().unwrap()
}

#[test]
fn sigint_stops_soon_keeps_finished_sets_and_resume_gives_the_uninterrupted_result() {
    let tmp = tempfile::tempdir().unwrap();
    let (whole, cut) = (tmp.path().join("whole"), tmp.path().join("cut"));
    ok(&run(&LONG, &["--out", path(&whole)]));

    let child = start_and_wait(&LONG, &cut, 2);
    let signalled = Instant::now();
    let kill = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(kill.success());
    let out = child.wait_with_output().unwrap();
    let stopped_after = signalled.elapsed();
    assert_eq!(out.status.code(), Some(130), "stderr: {}", stderr(&out));
    let message = stderr(&out);
    assert!(!message.contains("panicked"), "{message}");
    let last = message.lines().last().unwrap();
    assert!(last.contains("--resume"), "{last}");
    assert!(last.contains(path(&cut)), "{last}");
    let kept = journal_lines(&cut) - 1;
    assert!((2..45).contains(&kept), "{kept} of 45 sets kept");
    assert!(
        !cut.join("result.json").exists(),
        "no final result from an interrupted run"
    );
    // Generous: the runs in flight take milliseconds; this only catches a run that ignores the signal.
    assert!(
        stopped_after < Duration::from_secs(10),
        "took {stopped_after:?} to stop"
    );

    let resumed = run(&LONG, &["--resume", path(&cut)]);
    ok(&resumed);
    assert!(stderr(&resumed).contains(&format!("{kept} finished blocks are not run again")));
    assert_eq!(result_without_timing(&cut), result_without_timing(&whole));
    assert_eq!(
        std::fs::read(cut.join("result.csv")).unwrap(),
        std::fs::read(whole.join("result.csv")).unwrap()
    );
}

#[test]
fn kill_9_and_a_torn_last_line_lose_only_the_sets_in_flight() {
    let tmp = tempfile::tempdir().unwrap();
    let (whole, cut) = (tmp.path().join("whole"), tmp.path().join("cut"));
    ok(&run(&LONG, &["--out", path(&whole)]));
    let mut child = start_and_wait(&LONG, &cut, 3);
    child.kill().unwrap(); // SIGKILL: no handler runs
    child.wait().unwrap();
    // A write cut off by the kill: half a block, no newline.
    let journal = cut.join("progress.jsonl");
    let mut text = std::fs::read_to_string(&journal).unwrap();
    let kept = text.lines().count() - 1;
    text.push_str(r#"{"set":"9,10","runs":[0,10],"outcomes":[{"squared_er"#);
    std::fs::write(&journal, text).unwrap();

    let resumed = run(&LONG, &["--resume", path(&cut)]);
    ok(&resumed);
    assert!(stderr(&resumed).contains(&format!("{kept} finished blocks")));
    assert_eq!(result_without_timing(&cut), result_without_timing(&whole));
    // The journal is whole again and marked finished.
    let text = std::fs::read_to_string(&journal).unwrap();
    assert!(text.ends_with("{\"complete\":true}\n"));
    assert!(text.lines().all(|l| serde_json::from_str::<Value>(l).is_ok()));
}

#[test]
fn a_resume_with_other_settings_or_nothing_to_resume_is_refused_in_one_line() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("r");
    let child = start_and_wait(&LONG, &dir, 1);
    Command::new("kill")
        .args(["-TERM", &child.id().to_string()])
        .status()
        .unwrap();
    let out = child.wait_with_output().unwrap();
    assert_eq!(
        out.status.code(),
        Some(130),
        "SIGTERM stops like Ctrl-C: {}",
        stderr(&out)
    );

    let mut other: Vec<&str> = LONG.to_vec();
    other[5] = "11"; // --runs
    let out = run(&other, &["--resume", path(&dir)]);
    assert_eq!(out.status.code(), Some(2));
    let message = stderr(&out);
    assert_eq!(message.lines().count(), 1, "{message}");
    assert!(message.contains("runs recorded 10, now 11"), "{message}");

    let out = run(&LONG, &["--out", path(&dir)]);
    assert_eq!(out.status.code(), Some(2), "an unfinished journal is not overwritten");
    assert!(stderr(&out).contains("--resume"), "{}", stderr(&out));

    let out = run(&LONG, &["--resume", path(&tmp.path().join("none"))]);
    assert_eq!(out.status.code(), Some(2));
    assert!(stderr(&out).contains("nothing to resume"), "{}", stderr(&out));

    std::fs::write(dir.join("progress.jsonl"), "{\"netobs_progress\":0}\n").unwrap();
    let out = run(&LONG, &["--resume", path(&dir)]);
    assert_eq!(out.status.code(), Some(2));
    assert!(stderr(&out).contains("another version"), "{}", stderr(&out));
}

#[test]
fn an_interrupted_greedy_search_resumes_to_the_same_choice() {
    let args = [
        "greedy",
        "--graph",
        "chain10",
        "--k",
        "3",
        "--runs",
        "10",
        "--particles",
        "200",
        "--horizon",
        "100",
        "--round",
        "5",
        "--quiet",
    ];
    let tmp = tempfile::tempdir().unwrap();
    let (whole, cut) = (tmp.path().join("whole"), tmp.path().join("cut"));
    ok(&run(&args, &["--out", path(&whole)]));
    let mut child = start_and_wait(&args, &cut, 4);
    child.kill().unwrap();
    child.wait().unwrap();
    ok(&run(&args, &["--resume", path(&cut)]));
    let read = |d: &PathBuf| {
        let mut v: Value = serde_json::from_str(&std::fs::read_to_string(d.join("greedy.json")).unwrap()).unwrap();
        v.as_object_mut().unwrap().remove("timing");
        v
    };
    assert_eq!(read(&cut), read(&whole));
}

#[test]
fn merged_shards_equal_the_single_run_and_bad_shard_lists_are_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let at = |name: &str| tmp.path().join(name);
    ok(&run(&SHORT, &["--out", path(&at("single"))]));
    for i in 1..=4 {
        ok(&run(
            &SHORT,
            &["--shard", &format!("{i}/4"), "--out", path(&at(&format!("s{i}")))],
        ));
    }
    let shard = result_without_timing(&at("s2"));
    assert_eq!(shard["shard"]["index"], 2);
    let shard_sets = shard["sets"].as_array().unwrap().len();
    assert!((3..=4).contains(&shard_sets), "a quarter of 15 sets, got {shard_sets}");

    let merge = |dirs: &[&str], out: &str| {
        let mut cmd = sensor_search();
        cmd.arg("merge");
        for d in dirs {
            cmd.arg(at(d));
        }
        cmd.arg("--out").arg(at(out)).arg("--quiet").output().unwrap()
    };
    ok(&merge(&["s3", "s1", "s4", "s2"], "merged"));
    // --json and --csv as every command takes them.
    let mut with_files = sensor_search();
    with_files.arg("merge");
    for d in ["s1", "s2", "s3", "s4"] {
        with_files.arg(at(d));
    }
    let (json, csv) = (at("merged.json"), at("merged.csv"));
    with_files
        .arg("--out")
        .arg(at("merged2"))
        .arg("--json")
        .arg(&json)
        .arg("--csv")
        .arg(&csv);
    ok(&with_files.output().unwrap());
    assert_eq!(
        std::fs::read(&csv).unwrap(),
        std::fs::read(at("single").join("result.csv")).unwrap()
    );
    let without_timing = |mut v: serde_json::Value| {
        v.as_object_mut().unwrap().remove("timing");
        v
    };
    assert_eq!(
        without_timing(serde_json::from_slice(&std::fs::read(&json).unwrap()).unwrap()),
        result_without_timing(&at("single"))
    );
    assert_eq!(
        result_without_timing(&at("merged")),
        result_without_timing(&at("single"))
    );
    assert_eq!(
        std::fs::read(at("merged").join("result.csv")).unwrap(),
        std::fs::read(at("single").join("result.csv")).unwrap()
    );

    let refused = |dirs: &[&str], needle: &str| {
        let out = merge(dirs, "bad");
        assert_eq!(out.status.code(), Some(2), "{dirs:?}: {}", stderr(&out));
        let message = stderr(&out);
        assert_eq!(message.lines().count(), 1, "{message}");
        assert!(message.contains(needle), "{dirs:?}: {message}");
    };
    refused(&["s1", "s2", "s4"], "shards missing: 3/4");
    refused(&["s1", "s2", "s2", "s3", "s4"], "are both shard 2/4");
    refused(&["s1", "single"], "is not a shard");
    let mut other: Vec<&str> = SHORT.to_vec();
    other[11] = "3"; // --seed
    ok(&run(&other, &["--shard", "3/4", "--out", path(&at("other3"))]));
    refused(&["s1", "s2", "other3", "s4"], "seed recorded 2, now 3");
    // An unfinished shard: its journal without the end mark.
    let journal = std::fs::read_to_string(at("s4").join("progress.jsonl")).unwrap();
    std::fs::create_dir(at("cut4")).unwrap();
    let unfinished: String = journal.lines().take(2).map(|l| format!("{l}\n")).collect();
    std::fs::write(at("cut4").join("progress.jsonl"), unfinished).unwrap();
    refused(&["s1", "s2", "s3", "cut4"], "unfinished");

    let out = run(&["--graph", "chain6", "--k", "2", "--shard", "1/2"], &[]);
    assert_eq!(out.status.code(), Some(2));
    assert!(stderr(&out).contains("--shard needs --fixed-runs"));
    for bad in ["0/2", "3/2", "2", "a/b"] {
        let out = run(&SHORT, &["--shard", bad, "--json", "-"]);
        assert_eq!(out.status.code(), Some(2), "--shard {bad}");
        assert!(stderr(&out).contains(&format!("--shard {bad}")), "{}", stderr(&out));
    }
}

#[test]
fn the_slurm_scripts_run_by_hand_give_the_single_run_result() {
    let tmp = tempfile::tempdir().unwrap();
    let job = tmp.path().join("job");
    let out = sensor_search()
        .args([
            "slurm",
            "--shards",
            "3",
            "--cpus-per-task",
            "1",
            "--dir",
            path(&job),
            "--",
        ])
        .args(SHORT)
        .output()
        .unwrap();
    ok(&out);
    let shards = std::fs::read_to_string(job.join("shards.sbatch")).unwrap();
    assert!(shards.contains("#SBATCH --array=1-3"));
    let submit = std::fs::read_to_string(job.join("submit.sh")).unwrap();
    assert!(submit.contains("--dependency=afterok:$array merge.sbatch"));
    // What Slurm would do: every array task, then the merge.
    for task in 1..=3 {
        let status = Command::new("bash")
            .arg(job.join("shards.sbatch"))
            .env("SLURM_ARRAY_TASK_ID", task.to_string())
            .status()
            .unwrap();
        assert!(status.success(), "task {task}");
    }
    assert!(
        Command::new("bash")
            .arg(job.join("merge.sbatch"))
            .status()
            .unwrap()
            .success()
    );
    ok(&run(&SHORT, &["--out", path(&tmp.path().join("single"))]));
    assert_eq!(
        result_without_timing(&job.join("merged")),
        result_without_timing(&tmp.path().join("single"))
    );

    let out = sensor_search()
        .args(["slurm", "--shards", "2", "--dir", path(&job), "--"])
        .args(SHORT)
        .args(["--out", "x"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(stderr(&out).contains("--out is set by the generated scripts"));
    let out = sensor_search()
        .args([
            "slurm",
            "--shards",
            "2",
            "--dir",
            path(&job),
            "--",
            "--graph",
            "chain6",
            "--kk",
            "2",
        ])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(stderr(&out).contains("--kk"), "{}", stderr(&out));
}

#[test]
fn run_config_resume_continues_the_part_and_a_plain_rerun_is_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let config = tmp.path().join("demo.toml");
    std::fs::write(
        &config,
        "command = \"rank\"\n[settings]\ngraph = \"chain10\"\nk = 2\nruns = 10\nparticles = 200\nhorizon = 100.0\n\
         seed = 5\nfixed_runs = true\nquiet = true\n",
    )
    .unwrap();
    let run_into = |results: &Path, extra: &[&str]| {
        sensor_search()
            .arg("run")
            .arg(&config)
            .arg("--results")
            .arg(results)
            .args(extra)
            .output()
            .unwrap()
    };
    let (whole, cut) = (tmp.path().join("whole"), tmp.path().join("cut"));
    ok(&run_into(&whole, &[]));
    let part = cut.join("demo");
    let mut command = sensor_search();
    command.arg("run").arg(&config).arg("--results").arg(&cut);
    let mut child = spawn_and_wait(command, &part, 2);
    child.kill().unwrap();
    child.wait().unwrap();
    let refused = run_into(&cut, &[]);
    assert_eq!(refused.status.code(), Some(2));
    assert!(stderr(&refused).contains("--resume"), "{}", stderr(&refused));
    ok(&run_into(&cut, &["--resume"]));
    assert_eq!(result_without_timing(&part), result_without_timing(&whole.join("demo")));
}
