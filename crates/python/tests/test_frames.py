"""The pandas face of the results: every result has .to_frame(), indexed by what it is about."""

from __future__ import annotations

import networkx as nx
import numpy as np
import pytest

import netobs
from conftest import FAST


def test_the_namespace_holds_only_the_api() -> None:
    assert dir(netobs) == sorted(netobs.__all__)
    for name in ("np", "os", "json", "Any", "warnings"):
        assert name not in dir(netobs)


def test_settings_knows_every_command() -> None:
    for kind in ("eval", "rank", "greedy", "deltao", "structure", "simulate", "benchmarks", "tune", "sweep",
                 "intervention"):
        assert netobs.settings(kind), kind
    sweep = netobs.settings("sweep")
    assert sweep["draws"] == 20 and sweep["vary"] == "seed" and sweep["particles"] == netobs.settings("rank")["particles"]
    assert netobs.settings("intervention")["bootstrap"] == netobs.settings("rank")["bootstrap"]
    with pytest.raises(ValueError, match="no command 'frobnicate'"):
        netobs.settings("frobnicate")


def test_simulate_columns_are_node_labels_and_variables(tmp_path) -> None:
    g = nx.path_graph(["a", "b", "c"])
    frame = netobs.simulate(g, dynamics="rossler", horizon=1.0)
    assert list(frame.columns[:4]) == [("a", "x"), ("a", "y"), ("a", "z"), ("b", "x")]
    assert frame["b"].columns.tolist() == ["x", "y", "z"]
    # A graph file's own labels; the values equal the same graph given as networkx.
    path = tmp_path / "g.graphml"
    nx.write_graphml(g, path)
    from_file = netobs.simulate(str(path), dynamics="rossler", horizon=1.0)
    assert list(from_file.columns) == list(frame.columns)
    np.testing.assert_array_equal(from_file.to_numpy(), frame.to_numpy())
    single = netobs.simulate(system="lorenz", horizon=1.0)
    assert single.columns.tolist() == ["x", "y", "z"]


@pytest.mark.filterwarnings("ignore:rossler z.*diverged:netobs.NetobsWarning")  # 40 particles, z measured
def test_every_result_has_a_frame() -> None:
    g = nx.path_graph(["a", "b", "c", "d"])
    ranking = netobs.rank(g, k=2, bootstrap=20, progress=False, **FAST)
    frame = ranking.to_frame()
    assert len(frame) == 6 and frame.index[0] == 1 and frame["sensors"].iloc[0] == ranking.best
    assert "<table" in ranking._repr_html_()
    search = netobs.greedy(g, k=2, progress=False, **FAST)
    assert search.best == search.sensors and len(search.best) == 2
    assert search.eta == search.to_frame()["eta"].iloc[-1]
    evaluation = netobs.evaluate(g, ["a", "d"], progress=False, **FAST)
    assert evaluation.to_frame().index.tolist() == ["a", "b", "c", "d"]
    delta = netobs.deltao(g, ["a", "d"])
    assert delta.to_frame().index.tolist() == [("a", "d")] and delta.sensors == ("a", "d")
    assert delta.to_frame()["delta_o"].iloc[0] == delta.delta_o
    sweep = netobs.sweep("chain4", k=1, draws=2, bootstrap=20, progress=False, **FAST)
    assert sweep.to_frame().index.tolist() == [1, 2]
    table = netobs.benchmarks(system="rossler", runs=2, particles=40, horizon=50.0, progress=False)
    assert table.to_frame().index.tolist() == [("rossler", v) for v in ("x", "y", "z")]
