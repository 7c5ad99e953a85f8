"""Graphs from networkx, edge lists and adjacency matrices; labels kept in every output."""

from __future__ import annotations

import networkx as nx
import numpy as np
import pytest

import netobs
from conftest import FAST


def chain_eta(graph, sensors):
    return netobs.evaluate(graph, sensors, progress=False, **FAST)


def test_networkx_labels_round_trip() -> None:
    graph = nx.relabel_nodes(nx.path_graph(5), {i: f"n{i}" for i in range(5)})
    result = chain_eta(graph, ["n0", "n4"])
    assert result.sensors == ("n0", "n4")
    frame = result.to_frame()
    assert list(frame.index) == ["n0", "n1", "n2", "n3", "n4"]
    assert frame.loc["n0", "measured"] and not frame.loc["n2", "measured"]
    # The same chain as the spec string, with its nodes renamed: the same bits.
    assert result.eta == chain_eta("chain5", [1, 5]).eta


def test_hashable_labels_in_rank_table() -> None:
    graph = nx.Graph([((0, "a"), (1, "b")), ((1, "b"), (2, "c")), ((2, "c"), (3, "d"))])
    ranking = netobs.rank(graph, k=1, bootstrap=20, progress=False, **FAST)
    assert set(ranking.table["sensors"]) == {((0, "a"),), ((1, "b"),), ((2, "c"),), ((3, "d"),)}
    assert ranking.best in set(ranking.table["sensors"])


def test_edge_list_and_matrix_equal_networkx() -> None:
    graph = nx.cycle_graph(5)
    from_nx = chain_eta(graph, [0, 2]).eta
    assert chain_eta(list(graph.edges()), [0, 2]).eta == from_nx
    assert chain_eta(nx.to_numpy_array(graph, dtype=int), [0, 2]).eta == from_nx


def test_directed_multigraph_weighted_refused() -> None:
    with pytest.raises(ValueError, match="directed"):
        chain_eta(nx.DiGraph([(0, 1)]), [0])
    with pytest.raises(ValueError, match="multigraph"):
        chain_eta(nx.MultiGraph([(0, 1), (0, 1)]), [0])
    with pytest.raises(ValueError, match="weight 2.5"):
        chain_eta(nx.Graph([(0, 1, {"weight": 2.5})]), [0])
    with pytest.raises(ValueError, match="not symmetric"):
        chain_eta(np.array([[0, 1], [0, 0]]), [0])


def test_unknown_sensor_label() -> None:
    with pytest.raises(ValueError, match="node 'z' is not in the graph"):
        chain_eta(nx.path_graph(["a", "b"]), ["z"])


@pytest.mark.parametrize("suffix", ["graphml", "gml", "json"])
def test_graph_files_written_by_networkx(tmp_path, suffix) -> None:
    graph = nx.relabel_nodes(nx.path_graph(5), {i: f"n{i}" for i in range(5)})
    path = tmp_path / f"path.{suffix}"
    if suffix == "graphml":
        nx.write_graphml(graph, path)
    elif suffix == "gml":
        nx.write_gml(graph, path)
    else:
        import json

        path.write_text(json.dumps(nx.node_link_data(graph, edges="links")))
    from_file = chain_eta(path, ["n0", "n4"])
    assert from_file.sensors == ("n0", "n4")
    assert from_file.labels == ["n0", "n1", "n2", "n3", "n4"]
    assert from_file.eta == chain_eta(graph, ["n0", "n4"]).eta
    ranking = netobs.rank(path, k=1, bootstrap=20, progress=False, **FAST)
    assert set(ranking.table["sensors"]) == {(f"n{i}",) for i in range(5)}


def test_weighted_graph_file_refused(tmp_path) -> None:
    path = tmp_path / "w.graphml"
    nx.write_graphml(nx.Graph([(0, 1, {"weight": 3.0})]), path)
    with pytest.raises(ValueError, match="edge weight `3.0`"):
        chain_eta(path, ["0"])
