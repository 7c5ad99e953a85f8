"""Python and the CLI compute the same bits for the same settings and seed."""

from __future__ import annotations

import csv
import io
import json

import numpy as np
import pandas as pd
import pytest

import netobs
from conftest import FAST, FAST_FLAGS, cli, cli_json, without_timing


def test_evaluate_equals_cli_eval_json() -> None:
    result = netobs.evaluate("chain6", [1, 6], seed=3, progress=False, **FAST)
    document = cli_json("eval", "--graph", "chain6", "--sensors", "1,6", "--seed", "3", *FAST_FLAGS)
    assert result.eta == document["eta"]
    assert without_timing(json.loads(result.to_json())) == without_timing(document)
    assert result.sensors == (1, 6)
    assert result.errors.shape == (6, 6)
    # eta_i is the median over runs of NRMSE_{i,r}: the matrix and the summary agree.
    np.testing.assert_allclose(np.median(result.errors, axis=0), result.eta_nodes, rtol=1e-14)


def test_the_bound_and_the_particle_count_check_equal_the_cli() -> None:
    """score="bound" (no runs), the bound beside eta, and converge=True: the CLI's documents."""
    ranking = netobs.rank("chain6", k=2, score="bound", bootstrap=50, progress=False, **FAST)
    document = cli_json("--graph", "chain6", "--k", "2", "--score", "bound", "--bootstrap", "50", *FAST_FLAGS)
    assert without_timing(json.loads(ranking.to_json())) == without_timing(document)
    assert ranking.sets[0]["bound"] <= ranking.sets[-1]["bound"] and ranking.sets[0]["eta"] is None
    assert "bound" in ranking.table.columns
    with pytest.warns(netobs.NetobsWarning, match="has not converged in the particle count at 40 particles"):
        result = netobs.evaluate("chain6", [2, 5], converge=True, progress=False, **FAST)
    document = cli_json("eval", "--graph", "chain6", "--sensors", "2,5", "--converge", *FAST_FLAGS)
    assert without_timing(json.loads(result.to_json())) == without_timing(document)
    assert result.bound is not None and result.efficiency == result.bound / result.eta
    assert result.convergence is not None and result.convergence["check_particles"] == 4 * FAST["particles"]
    assert list(result.to_frame()["bound"]) == document["bound_nodes"]


def test_enkf_evaluate_equals_cli() -> None:
    settings = dict(filter="enkf", localize=2.0, inflation=1.001, **FAST)
    result = netobs.evaluate("chain6", [2, 5], progress=False, **settings)
    document = cli_json("eval", "--graph", "chain6", "--sensors", "2,5", "--filter", "enkf", "--localize", "2",
                        "--inflation", "1.001", *FAST_FLAGS)
    assert without_timing(json.loads(result.to_json())) == without_timing(document)
    assert result.config["filter"] == "enkf" and result.config["localize"] == 2.0
    assert result.spread_ratio is not None and result.spread_ratio > 0 and result.ess_fraction is None
    pf = netobs.evaluate("chain6", [2, 5], progress=False, **FAST)
    assert pf.ess_fraction is not None and 0 < pf.ess_fraction <= 1 and pf.spread_ratio is None


def test_rank_to_json_equals_result_json(tmp_path) -> None:
    ranking = netobs.rank("chain5", k=2, bootstrap=50, progress=False, **FAST)
    cli("--graph", "chain5", "--k", "2", "--bootstrap", "50", *FAST_FLAGS, "--out", str(tmp_path), "--quiet")
    written = json.loads((tmp_path / "result.json").read_text())
    assert without_timing(json.loads(ranking.to_json())) == without_timing(written)
    # The table has result.csv's columns and values.
    rows = list(csv.DictReader(io.StringIO((tmp_path / "result.csv").read_text())))
    table = ranking.table
    assert list(table.columns) == list(rows[0].keys())
    for (_, row), written_row in zip(table.iterrows(), rows):
        assert " ".join(map(str, row["sensors"])) == written_row["sensors"]
        assert repr(row["eta"]) == written_row["eta"] or str(row["eta"]) == written_row["eta"]
        for column in ("eta_ci_lo", "ratio_to_best", "ratio_ci_hi"):
            assert row[column] == float(written_row[column])
        assert str(row["indistinguishable_from_best"]).lower() == written_row["indistinguishable_from_best"]


def same_folder(python_dir, cli_dir, document: str, figures: bool = True) -> None:
    """The two folders hold the same files, equal byte for byte apart from the document's timing."""
    names = sorted(p.name for p in python_dir.iterdir())
    assert names == sorted(p.name for p in cli_dir.iterdir())
    assert document in names and any(n.endswith(".svg") for n in names) == figures
    for name in names:
        if (python_dir / name).is_dir():  # a sweep's draw-NN journals
            assert sorted(p.name for p in (python_dir / name).iterdir()) == ["progress.jsonl"]
            journals = [sorted((d / name / "progress.jsonl").read_text().splitlines())
                                   for d in (python_dir, cli_dir)]
            assert journals[0] == journals[1]
        elif name == "progress.jsonl":  # blocks in the order they finished
            assert sorted((python_dir / name).read_text().splitlines()) == sorted(
                (cli_dir / name).read_text().splitlines())
        elif name == document:
            assert without_timing(json.loads((python_dir / name).read_text())) == without_timing(
                json.loads((cli_dir / name).read_text()))
        else:
            assert (python_dir / name).read_bytes() == (cli_dir / name).read_bytes(), name


def test_out_writes_the_folder_the_cli_writes(tmp_path) -> None:
    ranking = netobs.rank("chain5", k="1..2", bootstrap=50, out=tmp_path / "py", progress=False, **FAST)
    cli("--graph", "chain5", "--k", "1..2", "--bootstrap", "50", *FAST_FLAGS, "--out", str(tmp_path / "cli"),
        "--quiet")
    same_folder(tmp_path / "py", tmp_path / "cli", "result.json")
    netobs.greedy("chain6", k=2, out=tmp_path / "gpy", progress=False, **FAST)
    cli("greedy", "--graph", "chain6", "--k", "2", *FAST_FLAGS, "--out", str(tmp_path / "gcli"), "--quiet")
    same_folder(tmp_path / "gpy", tmp_path / "gcli", "greedy.json")
    result = netobs.evaluate("chain6", [1, 6], out=tmp_path / "epy", progress=False, **FAST)
    cli("eval", "--graph", "chain6", "--sensors", "1,6", *FAST_FLAGS, "--out", str(tmp_path / "ecli"), "--quiet")
    same_folder(tmp_path / "epy", tmp_path / "ecli", "result.json")
    netobs.sweep("chain5", k=1, draws=2, out=tmp_path / "spy", progress=False, **FAST)
    cli("sweep", "--graph", "chain5", "--k", "1", "--draws", "2", *FAST_FLAGS, "--out", str(tmp_path / "scli"),
        "--quiet")
    same_folder(tmp_path / "spy", tmp_path / "scli", "sweep.json")
    # .save(dir) writes the same folder from the document alone (no journal).
    result.save(tmp_path / "esaved")
    search = netobs.greedy("chain6", k=2, progress=False, **FAST)
    search.save(tmp_path / "gsaved")
    ranking.save(tmp_path / "rsaved")
    for saved, written in (("esaved", "ecli"), ("gsaved", "gcli"), ("rsaved", "cli")):
        (tmp_path / saved / "progress.jsonl").write_bytes((tmp_path / written / "progress.jsonl").read_bytes())
        same_folder(tmp_path / saved, tmp_path / written, "greedy.json" if saved == "gsaved" else "result.json")
    # `sensor-search report` reads the document back and writes the same report.md.
    report = (tmp_path / "py" / "report.md").read_bytes()
    (tmp_path / "py" / "report.md").unlink()
    cli("report", str(tmp_path / "py"))
    assert (tmp_path / "py" / "report.md").read_bytes() == report


def test_merge_equals_cli_merge_and_the_unsharded_ranking(tmp_path) -> None:
    settings = dict(k=2, bootstrap=50, fixed_runs=True, progress=False, **FAST)
    whole = netobs.rank("chain5", **settings)
    shards = [tmp_path / f"s{i}" for i in (1, 2)]
    for i, shard in enumerate(shards, start=1):
        netobs.rank("chain5", shard=f"{i}/2", out=shard, **settings)
    merged = netobs.merge(shards, out=tmp_path / "py", progress=False)
    cli("merge", *map(str, shards), "--out", str(tmp_path / "cli"), "--quiet")
    written = json.loads((tmp_path / "cli" / "result.json").read_text())
    assert without_timing(json.loads(merged.to_json())) == without_timing(written)
    assert merged.document["sets"] == whole.document["sets"]
    same_folder(tmp_path / "py", tmp_path / "cli", "result.json")
    with pytest.raises(ValueError, match="shards missing: 2/2"):
        netobs.merge(shards[:1], out=tmp_path / "one", progress=False)
    with pytest.raises(ValueError, match=r"is not a shard \(ran without shard\)"):
        netobs.merge([tmp_path / "py"], out=tmp_path / "again", progress=False)


def test_rossler_float_settings_equal_cli() -> None:
    settings = dict(model="rossler", coupling=0.2, sigma_w=0.02, sigma_v=0.05, precision="f64", **FAST)
    result = netobs.evaluate("ring4", [2], progress=False, **settings)
    document = cli_json(
        "eval", "--graph", "ring4", "--sensors", "2", "--dynamics", "rossler", "--coupling", "0.2",
        "--sigma-w", "0.02", "--sigma-v", "0.05", "--precision", "f64", *FAST_FLAGS,
    )
    assert result.eta == document["eta"]
    assert result.eta_nodes.tolist() == document["eta_nodes"]


def test_model_file_and_params_equal_cli() -> None:
    model = "configs/models/kuramoto.toml"
    result = netobs.evaluate("chain5", [1], model=str(netobs_root() / model), params={"rho": 0.3},
                             progress=False, **FAST)
    document = cli_json("eval", "--graph", "chain5", "--sensors", "1", "--model", model, "--param", "rho=0.3",
                        *FAST_FLAGS)
    assert result.eta == document["eta"]


def test_greedy_equals_cli() -> None:
    search = netobs.greedy("chain6", k=2, progress=False, **FAST)
    document = cli_json("greedy", "--graph", "chain6", "--k", "2", *FAST_FLAGS)
    assert without_timing(json.loads(search.to_json())) == without_timing(document)
    assert search.steps["sensors"].iloc[-1] == search.sensors


def test_eager_greedy_equals_cli() -> None:
    search = netobs.greedy("chain6", k=3, lazy=False, progress=False, **FAST)
    document = cli_json("greedy", "--graph", "chain6", "--k", "3", "--no-lazy", *FAST_FLAGS)
    assert without_timing(json.loads(search.to_json())) == without_timing(document)
    assert document["config"]["lazy"] is False
    assert all(step["skipped"] == 0 for step in document["steps"])


def test_deltao_equals_cli(tmp_path) -> None:
    result = netobs.deltao("chain4", [1], horizon=20.0, out=tmp_path / "py")
    document = cli_json("deltao", "--graph", "chain4", "--sensors", "1", "--horizon", "20")
    assert without_timing(json.loads(result.to_json())) == without_timing(document)
    cli("deltao", "--graph", "chain4", "--sensors", "1", "--horizon", "20", "--out", str(tmp_path / "cli"), "--quiet")
    same_folder(tmp_path / "py", tmp_path / "cli", "result.json", figures=False)
    assert sorted(p.name for p in (tmp_path / "py").iterdir()) == ["result.csv", "result.json"]
    (row,) = csv.DictReader(io.StringIO((tmp_path / "py" / "result.csv").read_text()))
    assert float(row["delta_o"]) == result.delta_o and float(row["gramian_lambda_min"]) == result.gramian["lambda_min"]


def test_structure_folder_equals_cli(tmp_path) -> None:
    result = netobs.structure("dchain5", [2], out=tmp_path / "py")
    cli("structure", "--graph", "dchain5", "--sensors", "2", "--out", str(tmp_path / "cli"), "--quiet")
    same_folder(tmp_path / "py", tmp_path / "cli", "result.json", figures=False)
    rows = list(csv.DictReader(io.StringIO((tmp_path / "py" / "result.csv").read_text())))
    frame = result.to_frame()
    assert [int(r["in_degree"]) for r in rows] == list(frame["in_degree"])
    assert [r["sink"] for r in rows] == ["" if s is pd.NA else str(s) for s in frame["sink"]]


@pytest.mark.filterwarnings("ignore::netobs.NetobsWarning")  # 40 particles: some Rössler z runs diverge
def test_benchmarks_equal_cli(tmp_path) -> None:
    flags = ["--system", "rossler", "--runs", "3", "--particles", "40", "--horizon", "50"]
    table = netobs.benchmarks(system="rossler", runs=3, particles=40, horizon=50.0, out=tmp_path / "py",
                              progress=False)
    document = cli_json("benchmarks", *flags)
    assert without_timing(json.loads(table.to_json())) == without_timing(document)
    assert list(table.table.index) == [("rossler", "x"), ("rossler", "y"), ("rossler", "z")]
    cli("benchmarks", *flags, "--out", str(tmp_path / "cli"), "--quiet")
    same_folder(tmp_path / "py", tmp_path / "cli", "result.json", figures=False)


@pytest.mark.filterwarnings("ignore::netobs.NetobsWarning")  # a two-point grid: the proposal is on its edge
def test_tune_equals_cli(tmp_path) -> None:
    settings = dict(system="rossler", measure="y", runs=2, particles=40, horizon=50.0)
    tuning = netobs.tune(**settings, process_factors=[0.1, 1.0], measurement_factors=[1.0], out=tmp_path / "py",
                         progress=False)
    flags = ["--system", "rossler", "--measure", "y", "--runs", "2", "--particles", "40", "--horizon", "50",
             "--process-factors", "0.1,1", "--measurement-factors", "1"]
    document = cli_json("tune", *flags)
    assert without_timing(json.loads(tuning.to_json())) == without_timing(document)
    cli("tune", *flags, "--out", str(tmp_path / "cli"), "--quiet")
    same_folder(tmp_path / "py", tmp_path / "cli", "result.json", figures=False)
    assert (tmp_path / "py" / "tuned.toml").read_text() == tuning.tuned_config
    assert list(tuning.candidates.index) == [("rossler", "y")] * 2
    (proposal,) = tuning.proposals.values()
    assert f"process_variance = {proposal['process_variance']}" in tuning.tuned_config


def test_simulate_equals_cli_csv(tmp_path) -> None:
    frame = netobs.simulate("ring3", horizon=2.0, seed=5, out=tmp_path / "py")
    cli("simulate", "--graph", "ring3", "--horizon", "2", "--seed", "5", "--out", str(tmp_path / "cli"))
    same_folder(tmp_path / "py", tmp_path / "cli", "trajectory.json", figures=False)
    text = cli("simulate", "--graph", "ring3", "--horizon", "2", "--seed", "5").stdout
    rows = list(csv.reader(io.StringIO(text)))
    assert rows[0] == ["t", "x1", "x2", "x3"]
    values = np.array([[float(v) for v in row[1:]] for row in rows[1:]])
    np.testing.assert_array_equal(values, frame.to_numpy())
    np.testing.assert_allclose(frame.index.to_numpy(), [float(row[0]) for row in rows[1:]], rtol=1e-12)
    assert list(frame.columns) == [(1, "x"), (2, "x"), (3, "x")] and frame.index.name == "t"


def netobs_root():
    from conftest import ROOT

    return ROOT


def test_sweep_equals_cli() -> None:
    result = netobs.sweep("chain5", k=1, draws=2, omega="random", bootstrap=50, progress=False, **FAST)
    document = cli_json("sweep", "--graph", "chain5", "--k", "1", "--draws", "2", "--omega", "random",
                        "--bootstrap", "50", *FAST_FLAGS)
    assert without_timing(json.loads(result.to_json())) == without_timing(document)
    assert list(result.draws.index) == [1, 2]
    assert result.draws.loc[2, "seed"] == 1
    assert result.summary.loc["spearman_path_length", "n"] == 2
    assert result.verdicts == document["verdicts"]


def test_intervention_equals_cli() -> None:
    result = netobs.sweep("chain5", sensors=[2], against={"sensors": [4]}, draws=2, bootstrap=50,
                          progress=False, **FAST)
    document = cli_json("sweep", "--graph", "chain5", "--sensors", "2", "--against", "sensors=4", "--draws", "2",
                        "--bootstrap", "50", *FAST_FLAGS)
    assert without_timing(json.loads(result.to_json())) == without_timing(document)
    ratios = result.draws["eta_after"] / result.draws["eta_before"]
    np.testing.assert_array_equal(ratios.to_numpy(), result.draws["ratio"].to_numpy())
    assert list(result.summary.index) == ["log_ratio"]


def test_the_committed_example_output_equals_the_cli_result_it_cites() -> None:
    """examples/python/chain15/ranking.csv (chain15.py, full defaults) has results/chain15-k2-f32's η, set by set."""
    from conftest import ROOT

    def etas(path, parse) -> dict:
        with open(path) as f:
            return {parse(row["sensors"]): float(row["eta"]) for row in csv.DictReader(f)}

    example = etas(ROOT / "examples/python/chain15/ranking.csv", lambda s: tuple(int(v) for v in s.strip("()").split(",")))
    cli_result = etas(ROOT / "results/chain15-k2-f32/result.csv", lambda s: tuple(int(v) for v in s.split()))
    assert len(example) == 105 and example == cli_result
