"""netobs: which nodes of a dynamical network to measure.

netobs scores a sensor set by how well a particle filter, fed only those nodes'
noisy measurements, reconstructs the whole network state (the normalised Monte
Carlo error eta; lower is better), and sets eta beside the Lie-derivative
coefficient delta_o, the Gramian and graph heuristics. This package is the same
engine as the ``sensor-search`` command line: the same defaults, checks and bits.

    >>> import netobs
    >>> ranking = netobs.rank("chain15", k=2)
    >>> ranking.table.head()

A graph is a networkx Graph (its node labels are kept in every output, in the
order of ``graph.nodes``), an edge list of label pairs (nodes in sorted order when
the labels sort, else in order of appearance), a square numpy adjacency matrix
(nodes 0..N-1), or a spec string such as ``"chain15"`` or ``"er:20:0.2:1"``
(nodes 1..N, as in the CLI). Node order matters: node parameters such as the
Kuramoto frequencies go by position.
Every other keyword is a setting of the CLI with ``_`` for ``-`` (``particles``,
``runs``, ``sigma_w``, ``horizon``, ``seed``, ...); ``help(netobs.settings)`` lists
them with their defaults.
"""

from __future__ import annotations

import json
import os
import warnings
from collections.abc import Callable, Hashable, Iterable, Mapping
from typing import Any

import numpy as np

from . import _netobs

__version__: str = _netobs.__version__

__all__ = [
    "Benchmarks",
    "DeltaO",
    "Evaluation",
    "GreedySearch",
    "NetobsWarning",
    "Ranking",
    "benchmarks",
    "deltao",
    "evaluate",
    "greedy",
    "merge",
    "rank",
    "Sweep",
    "Tuning",
    "settings",
    "simulate",
    "structure",
    "Structure",
    "sweep",
    "tune",
]

Progress = bool | Callable[[int, int], Any]


class NetobsWarning(UserWarning):
    """A warning from the engine: a disconnected graph, diverged runs, a collapsed norm."""


_GROUPS = ("model", "filter", "window", "racing")
_DEFAULTS: dict[str, dict[str, Any]] = {
    kind: json.loads(_netobs.defaults(kind))
    for kind in ("eval", "rank", "greedy", "deltao", "simulate", "benchmarks", "tune", "structure", "sweep",
                 "intervention")
}
_TABLES = ("benchmarks", "tune")
_BUILT_IN = ("kuramoto", "rossler")


def settings(kind: str = "rank") -> dict[str, Any]:
    """The keyword settings of a command with their defaults: ``kind`` is eval, rank, greedy, deltao, structure,
    simulate, benchmarks, tune, sweep (a ranking per draw) or intervention (``sweep(sensors=, against=)``).

    ``None`` means the model's own default (e.g. dt is 0.1 for Kuramoto, 0.01 for Rossler).
    """
    if kind not in _DEFAULTS:
        raise ValueError(f"settings: no command {kind!r} (one of {', '.join(_DEFAULTS)})")
    nested = {"sweep": "rank", "intervention": "eval"}.get(kind)
    if nested is not None:
        outer = {key: value for key, value in _DEFAULTS[kind].items() if key not in (nested, "shard")}
        return {**settings(nested), **outer}
    flat: dict[str, Any] = {}
    for key, value in _DEFAULTS[kind].items():
        if key in _GROUPS and kind not in ("simulate", *_TABLES):
            flat.update(value)
        else:
            flat[key] = value
    flat.pop("graph", None)
    flat.pop("sensors", None)
    if "unweighted" in flat:  # Python says weight=None for --unweighted
        flat.pop("unweighted")
        flat["weight"] = _WEIGHT_DEFAULT
        flat["orientation"] = None
    return flat


# ---------------------------------------------------------------- graphs


class _Graph:
    """A graph as the engine takes it, with the caller's node labels (index i = engine node i + 1)."""

    def __init__(self, value: Any, labels: list[Hashable] | None) -> None:
        self.value = value
        self._labels = labels
        self._index = {label: i for i, label in enumerate(labels)} if labels is not None else {}

    def labels(self, document: Mapping[str, Any]) -> list[Hashable]:
        """The caller's labels; a graph file's labels (from the document); else 1..N."""
        if self._labels is not None:
            return self._labels
        graph = document["graph"]
        if "labels" in graph:
            return list(graph["labels"])
        return list(range(1, graph["nodes"] + 1))

    def node(self, label: Hashable) -> int | str:
        """The engine's 1-based node number of ``label``."""
        if self._labels is None:
            if isinstance(label, (int, np.integer)) and not isinstance(label, bool):
                return int(label)
            if isinstance(label, str):  # a graph file's label; the engine looks it up
                return label
            raise ValueError(f"sensors: {label!r} is not a node number (nodes are 1..N for a spec graph)")
        try:
            return self._index[label] + 1
        except KeyError:
            raise ValueError(f"sensors: node {label!r} is not in the graph") from None
        except TypeError:
            raise ValueError(f"sensors: {label!r} is not a node label") from None


_WEIGHT_DEFAULT = "weight"


def _graph(graph: Any, settings: dict[str, Any] | None = None) -> _Graph:
    """The engine's graph for ``graph``; takes ``weight`` and ``orientation`` out of ``settings``.

    ``weight`` names the edge attribute read as the weight (``"weight"``; ``None``: every weight 1),
    for networkx graphs and graph files alike. ``orientation`` says how a square matrix that is not
    symmetric is meant: ``"in"`` (``A[i, j]`` is the arc j -> i: row i reads column j, as in
    dx/dt = A x) or ``"out"`` (``A[u, v]`` is the arc u -> v, as networkx's ``to_numpy_array``).
    """
    settings = settings if settings is not None else {}
    weight = settings.pop("weight", _WEIGHT_DEFAULT)
    orientation = settings.pop("orientation", None)
    if weight is not None and not isinstance(weight, str):
        raise ValueError(f"weight: expected an attribute name or None, not {weight!r}")
    if orientation not in (None, "in", "out"):
        raise ValueError(f"orientation: expected 'in' or 'out', not {orientation!r}")
    if graph is None:
        return _Graph(None, None)
    if isinstance(graph, (str, os.PathLike)):
        if weight is None:
            settings["unweighted"] = True
        elif weight != _WEIGHT_DEFAULT:
            settings["weight"] = weight
        return _Graph(os.fspath(graph), None)
    if hasattr(graph, "is_directed") and hasattr(graph, "nodes") and hasattr(graph, "edges"):
        return _networkx(graph, weight)
    if isinstance(graph, np.ndarray) or hasattr(graph, "tocoo"):
        return _adjacency(graph, weight, orientation)
    if isinstance(graph, Iterable):
        return _edge_list(graph)
    raise ValueError(
        f"graph: expected a networkx Graph, an edge list, an adjacency matrix or a spec string, not {type(graph).__name__}"
    )


def _number(value: Any) -> float | None:
    """``value`` as a float if it is a real number (not a bool), else None."""
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        return None
    return float(value)


def _finite_weight(value: Any, where: str) -> float:
    number = _number(value)
    if number is None:
        raise ValueError(f"graph: {where} has weight {value!r}, which is not a number")
    if not np.isfinite(number):
        raise ValueError(f"graph: {where} has weight {value!r}; a weight must be a finite number")
    return number


class _Attributes:
    """Numeric node or edge attributes, one column per name; text ones are skipped, a mix refused."""

    def __init__(self, size: int, kind: str) -> None:
        self.size = size
        self.kind = kind
        self.columns: dict[str, list[float | None]] = {}
        self.text: dict[str, str] = {}

    def add(self, index: int, data: Mapping[Any, Any], where: str, skip: str | None = None) -> None:
        for key, value in data.items():
            if key == skip or value is None:
                continue
            name = str(key)
            number = _number(value)
            if number is None:
                if name in self.columns:
                    raise ValueError(
                        f"graph: {where} has {self.kind} attribute {name!r} = {value!r}, not a number, where other "
                        f"{self.kind}s have numbers"
                    )
                self.text[name] = where
                continue
            if name in self.text:
                raise ValueError(
                    f"graph: {where} has {self.kind} attribute {name!r} = {value!r}, a number, where {self.text[name]} "
                    "has text"
                )
            if not np.isfinite(number):
                raise ValueError(f"graph: {where} has {self.kind} attribute {name!r} = {value!r}, not a finite number")
            self.columns.setdefault(name, [None] * self.size)[index] = number


def _edges_value(name: str, labels: list[Hashable], pairs: Iterable[tuple[Hashable, Hashable]], *,
                 directed: bool = False, weights: list[float] | None = None,
                 node_attributes: _Attributes | None = None, edge_attributes: _Attributes | None = None,
                 names: bool = False) -> _Graph:
    index = {label: i for i, label in enumerate(labels)}
    edges = [[index[u], index[v]] for u, v in pairs]
    value: dict[str, Any] = {"name": name, "nodes": len(labels), "edges": edges}
    if directed:
        value["directed"] = True
    if weights is not None and any(w != 1.0 for w in weights):
        value["weights"] = weights
    if node_attributes is not None and node_attributes.columns:
        value["node_attributes"] = node_attributes.columns
    if edge_attributes is not None and edge_attributes.columns:
        value["edge_attributes"] = edge_attributes.columns
    if names:
        value["names"] = [str(label) for label in labels]
    return _Graph(value, labels)


def _networkx(graph: Any, weight: str | None) -> _Graph:
    if graph.is_multigraph():
        raise ValueError(
            "graph: a multigraph; netobs does not sum parallel edges: merge them first (e.g. sum their weights into "
            "a networkx.Graph or DiGraph)"
        )
    labels = list(graph.nodes)
    nodes = _Attributes(len(labels), "node")
    for i, (label, data) in enumerate(graph.nodes(data=True)):
        nodes.add(i, data, f"node {label!r}")
    edge_list = list(graph.edges(data=True))
    edges = _Attributes(len(edge_list), "edge")
    weights: list[float] = []
    for e, (u, v, data) in enumerate(edge_list):
        where = f"edge ({u!r}, {v!r})"
        weights.append(_finite_weight(data.get(weight, 1), where) if weight is not None else 1.0)
        edges.add(e, data, where, skip=weight)
    name = str(graph.graph.get("name") or ("networkx digraph" if graph.is_directed() else "networkx graph"))
    return _edges_value(name, labels, [(u, v) for u, v, _ in edge_list], directed=graph.is_directed(),
                        weights=weights, node_attributes=nodes, edge_attributes=edges, names=True)


def _adjacency(matrix: Any, weight: str | None, orientation: str | None) -> _Graph:
    if hasattr(matrix, "tocoo"):
        coo = matrix.tocoo()
        coo.sum_duplicates()
        shape = coo.shape
        rows, cols, values = np.asarray(coo.row), np.asarray(coo.col), np.asarray(coo.data)
        keep = values != 0
        rows, cols, values = rows[keep], cols[keep], values[keep]
        dense = None
    else:
        dense = np.asarray(matrix)
        shape = dense.shape
    if len(shape) != 2 or shape[0] != shape[1]:
        raise ValueError(f"graph: an adjacency matrix must be square, not of shape {shape}")
    if dense is not None:
        if not np.issubdtype(dense.dtype, np.number) or np.issubdtype(dense.dtype, np.complexfloating):
            raise ValueError(f"graph: adjacency entries must be real numbers, not {dense.dtype}")
        rows, cols = np.nonzero(dense)
        values = dense[rows, cols]
    bad = ~np.isfinite(values.astype(float))
    if bad.any():
        i, j = int(rows[bad][0]), int(cols[bad][0])
        raise ValueError(f"graph: adjacency entry [{i}, {j}] is {float(values[bad][0])}; a weight must be a finite number")
    n = shape[0]
    entries = {(int(i), int(j)): float(w) for i, j, w in zip(rows, cols, values)}
    symmetric = all(entries.get((j, i)) == w for (i, j), w in entries.items())
    if not symmetric and orientation is None:
        raise ValueError(
            "graph: the adjacency matrix is not symmetric, so say which way it reads: orientation='in' (A[i, j] is the "
            "arc j -> i, row i reads column j, as in dx/dt = A x) or orientation='out' (A[u, v] is the arc u -> v, as "
            "networkx.to_numpy_array)"
        )
    if symmetric:
        arcs = sorted((i, j, w) for (i, j), w in entries.items() if i <= j)
    elif orientation == "in":
        arcs = sorted((j, i, w) for (i, j), w in entries.items())
    else:
        arcs = sorted((i, j, w) for (i, j), w in entries.items())
    weights = [1.0 if weight is None else w for _, _, w in arcs]
    return _edges_value("adjacency matrix", list(range(n)), [(a, b) for a, b, _ in arcs], directed=not symmetric,
                        weights=weights)


def _edge_list(pairs: Iterable[Any]) -> _Graph:
    edges: list[tuple[Hashable, Hashable]] = []
    labels: dict[Hashable, None] = {}
    weights: list[float] = []
    for pair in pairs:
        try:
            u, v, *rest = pair
        except (TypeError, ValueError):
            raise ValueError(f"graph: edge {pair!r} is not a pair of nodes") from None
        if len(rest) > 1:
            raise ValueError(f"graph: edge {pair!r} is not a pair of nodes (with an optional weight)")
        labels.setdefault(u)
        labels.setdefault(v)
        edges.append((u, v))
        weights.append(_finite_weight(rest[0], f"edge ({u!r}, {v!r})") if rest else 1.0)
    # Node order matters (node parameters such as omega_i go by position): sorted
    # labels when they sort, as networkx.Graph(edges) of integer nodes would not give.
    try:
        order: list[Hashable] = sorted(labels)  # type: ignore[type-var]
    except TypeError:
        order = list(labels)
    return _edges_value("edge list", order, edges, weights=weights)


# ---------------------------------------------------------------- requests


def _request(kind: str, graph: _Graph, given: dict[str, Any]) -> dict[str, Any]:
    request: dict[str, Any] = json.loads(json.dumps(_DEFAULTS[kind]))
    flat = kind in ("simulate", *_TABLES)
    model = request if flat else request["model"]
    if kind not in _TABLES:
        model["graph"] = graph.value
    where: dict[str, dict[str, Any]] = {}
    for key in request:
        if key in _GROUPS and not flat:
            for sub in request[key]:
                where[sub] = request[key]
        else:
            where[key] = request
    for key, value in given.items():
        if value is None:
            continue
        if key == "model" and kind not in _TABLES:
            if str(value).lower() in _BUILT_IN:
                model["dynamics"] = str(value).lower()
            else:
                model["model"] = os.fspath(value)
            continue
        if key == "params":
            value = [[str(name), float(v)] for name, v in dict(value).items()]
        elif key == "sigma_w" and not isinstance(value, (list, tuple, np.ndarray)):
            value = [value]
        elif key == "sigma_w":
            value = [float(v) for v in value]
        elif key == "k" and kind == "rank":
            value = _set_size(value)
        if key not in where or key == "graph":
            raise TypeError(f"{kind}() got an unexpected keyword argument {key!r}")
        where[key][key] = value
    return request


def _set_size(k: Any) -> str:
    if isinstance(k, str):
        return k
    if isinstance(k, range):
        return f"{k.start}..{k.stop - 1}"
    if isinstance(k, tuple) and len(k) == 2:
        return f"{k[0]}..{k[1]}"
    return str(int(k))


def _sensors(graph: _Graph, sensors: Any) -> str | None:
    """Sensors as the engine's spec: labels → 1-based nodes; ``{label: "xz"}`` adds variables."""
    if sensors is None:
        return None
    if isinstance(sensors, str) and graph._labels is None and "," in sensors:
        return sensors
    if isinstance(sensors, Mapping):
        return ",".join(f"{graph.node(label)}:{vars}" for label, vars in sensors.items())
    if isinstance(sensors, Hashable) and not isinstance(sensors, tuple):
        sensors = [sensors]
    return ",".join(str(graph.node(label)) for label in sensors)


def _journal(out: Any, resume: Any) -> tuple[str | None, bool]:
    if resume not in (None, False, True):
        if out is not None:
            raise ValueError("out and resume: give one (resume=DIR continues the run journalled in DIR)")
        return os.fspath(resume), True
    if resume is True and out is None:
        raise ValueError("resume=True needs out=DIR, the directory of the run to continue")
    return (os.fspath(out) if out is not None else None), bool(resume)


class _ProgressBar:
    """``progress=True``: a tqdm bar when tqdm is installed; a callable gets (done, total)."""

    def __init__(self, progress: Progress, what: str) -> None:
        self.callback: Callable[[int, int], Any] | None = None
        self.bar: Any = None
        if callable(progress):
            self.callback = progress
        elif progress:
            try:
                from tqdm.auto import tqdm
            except ImportError:
                return
            self.bar = tqdm(total=0, unit="run", desc=what)
            self.callback = self._update

    def _update(self, done: int, total: int) -> None:
        if self.bar.total != total:
            self.bar.total = total
            self.bar.refresh()
        self.bar.update(done - self.bar.n)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


def _warn(messages: list[str]) -> None:
    for message in messages:
        warnings.warn(message, NetobsWarning, stacklevel=3)


def _supervised(call: Callable[..., Any], request: dict[str, Any], threads: int, out: Any, resume: Any,
                progress: Progress, what: str) -> Any:
    journal, resuming = _journal(out, resume)
    bar = _ProgressBar(progress, what)
    try:
        return call(json.dumps(request), threads, journal, resuming, bar.callback)
    finally:
        bar.close()


def _html(title: str, frame: Any) -> str:
    """A notebook's view of a result: its repr above its DataFrame."""
    from html import escape

    return f"<p><code>{escape(title)}</code></p>{frame._repr_html_()}"


def _pandas() -> Any:
    try:
        import pandas
    except ImportError:
        raise ImportError("this needs pandas: pip install pandas") from None
    return pandas


# ---------------------------------------------------------------- results


class Evaluation:
    """One sensor set's eta over its Monte Carlo runs.

    ``eta`` is the mean over nodes of the per-node medians eta_i; ``eta_q1``/``eta_q3``
    the means of the per-node quartiles; ``errors`` is the runs x nodes matrix of
    NRMSE_{i,r} (NaN for a diverged run).
    """

    def __init__(self, document_json: str, errors: np.ndarray, graph: _Graph, warnings_: list[str]) -> None:
        self._json = document_json
        self.document: dict[str, Any] = json.loads(document_json)
        d = self.document
        self.labels = labels = graph.labels(d)
        self.sensors: tuple[Hashable, ...] = tuple(labels[i - 1] for i in d["sensors"])
        self.variables: list[str] = d["variables"]
        self.eta: float | None = d["eta"]
        self.eta_q1: float | None = d["eta_q1"]
        self.eta_q3: float | None = d["eta_q3"]
        self.eta_nodes = np.asarray(d["eta_nodes"], dtype=float)
        self.eta_nodes_q1 = np.asarray(d["eta_nodes_q1"], dtype=float)
        self.eta_nodes_q3 = np.asarray(d["eta_nodes_q3"], dtype=float)
        self.eta_variables: dict[str, float] = d["eta_variables"]
        self.errors = errors
        self.runs: int = d["runs"]
        self.diverged: int = d["diverged"]
        # The filter's health: the particle filter's median mean N_eff/N_p, or the EnKF's spread/error.
        self.ess_fraction: float | None = d.get("ess_fraction")
        self.spread_ratio: float | None = d.get("spread_ratio")
        self.config: dict[str, Any] = d["config"]
        # The information bound (METHOD.md §14) and the filter's efficiency against it, where computed.
        self.bound: float | None = d.get("bound")
        self.bound_nodes: np.ndarray | None = np.asarray(d["bound_nodes"], dtype=float) if "bound_nodes" in d else None
        self.efficiency: float | None = d.get("efficiency")
        # The particle-count check (converge=True): eta at 4 x the particles on the same runs.
        self.convergence: dict[str, Any] | None = d.get("convergence")
        self.warnings = warnings_

    def to_frame(self) -> Any:
        """Per-node DataFrame indexed by node label: eta, q1, q3, measured (the node parameter, the bound)."""
        pd = _pandas()
        frame = pd.DataFrame(
            {"eta": self.eta_nodes, "q1": self.eta_nodes_q1, "q3": self.eta_nodes_q3},
            index=pd.Index(self.labels[: len(self.eta_nodes)], name="node"),
        )
        frame["measured"] = [label in self.sensors for label in frame.index]
        parameter = self.config.get("node_parameter")
        if parameter:
            frame[parameter["name"]] = parameter["values"]
        if self.bound_nodes is not None:
            frame["bound"] = self.bound_nodes
        return frame

    def to_json(self) -> str:
        """The result document, byte for byte what ``sensor-search eval --json`` writes."""
        return self._json

    def save(self, directory: Any) -> None:
        """Writes the folder ``sensor-search eval --out DIR`` writes (result.json, the CSV, the figures)."""
        _netobs.save("eval", self._json, os.fspath(directory))

    def __repr__(self) -> str:
        return f"Evaluation(sensors={self.sensors}, eta={self.eta}, runs={self.runs}, diverged={self.diverged})"

    def _repr_html_(self) -> str:
        return _html(repr(self), self.to_frame())


class Ranking:
    """Every sensor set of the requested size(s), best first."""

    def __init__(self, document_json: str, columns: list[str], graph: _Graph, warnings_: list[str]) -> None:
        self._json = document_json
        self._columns = columns  # result.csv's, from the engine
        self.document: dict[str, Any] = json.loads(document_json)
        self.labels = graph.labels(self.document)
        self.config: dict[str, Any] = self.document["config"]
        self.sets: list[dict[str, Any]] = self.document["sets"]
        # The particle-count check of the best sets (converge=True).
        self.convergence: dict[str, Any] | None = self.document.get("convergence")
        self.warnings = warnings_

    def sensors(self, record: Mapping[str, Any]) -> tuple[Hashable, ...]:
        return tuple(self.labels[i - 1] for i in record["sensors"])

    @property
    def best(self) -> tuple[Hashable, ...]:
        """The best set's node labels."""
        return self.sensors(self.sets[0])

    @property
    def table(self) -> Any:
        """The columns of result.csv, one row per set; sensors as tuples of node labels."""
        pd = _pandas()
        columns = self._columns
        rows = []
        for record in self.sets:
            row = {column: record.get(column) for column in columns}
            for listed in ("missed_sinks", "sensor_labels"):
                if listed in columns:
                    row[listed] = tuple(record.get(listed, ()))
            row["sensors"] = self.sensors(record)
            row["variables"] = tuple(record["variables"])
            for name, key in (("eta_ci", "eta_ci"), ("ratio_ci", "ratio_to_best_ci")):
                interval = record.get(key)
                row[f"{name}_lo"], row[f"{name}_hi"] = interval if interval is not None else (None, None)
            rows.append(row)
        return pd.DataFrame(rows, columns=columns)

    @property
    def correlations(self) -> Any:
        """Spearman rho and Kendall tau of eta with each measure, with bootstrap 95% intervals."""
        pd = _pandas()
        rows = {}
        observed = "transient" in self.config  # delta_o and the Gramian were computed
        for name, c in self.document["correlations"].items():
            if c is None and not observed and name in ("delta_o", "gramian_lambda_min", "gramian_log_det"):
                continue  # not computed (observability=True computes them), as the CLI's table leaves them out
            if c is None:
                rows[name] = dict.fromkeys(
                    ["n", "spearman", "spearman_lo", "spearman_hi", "kendall", "kendall_lo", "kendall_hi"]
                )
            else:
                rows[name] = {
                    "n": c["n"],
                    "spearman": c["spearman"],
                    "spearman_lo": c["spearman_ci"][0],
                    "spearman_hi": c["spearman_ci"][1],
                    "kendall": c["kendall"],
                    "kendall_lo": c["kendall_ci"][0],
                    "kendall_hi": c["kendall_ci"][1],
                }
        frame = pd.DataFrame.from_dict(rows, orient="index")
        frame.index.name = "measure"
        return frame

    def to_frame(self) -> Any:
        """``table`` indexed by the sets' order (1 = best)."""
        frame = self.table
        frame.index = _pandas().RangeIndex(1, len(frame) + 1, name="order")
        return frame

    def to_json(self) -> str:
        """The result document, byte for byte the CLI's result.json apart from ``timing``."""
        return self._json

    def save(self, directory: Any) -> None:
        """Writes the folder ``sensor-search rank --out DIR`` writes (result.json, the CSV, report.md, the figures)."""
        _netobs.save("rank", self._json, os.fspath(directory))

    def __repr__(self) -> str:
        return f"Ranking({len(self.sets)} sets, k={self.config['k']}, best={self.best})"

    def _repr_html_(self) -> str:
        return _html(repr(self), self.to_frame().head(10))


class GreedySearch:
    """Greedy forward selection: one row per step, and the heuristics' sets beside it."""

    def __init__(self, document_json: str, graph: _Graph, warnings_: list[str]) -> None:
        self._json = document_json
        self.document: dict[str, Any] = json.loads(document_json)
        self.labels = labels = graph.labels(self.document)
        self.config: dict[str, Any] = self.document["config"]
        # The particle-count check of every step's set (converge=True).
        self.convergence: dict[str, Any] | None = self.document.get("convergence")
        self.warnings = warnings_
        last = self.document["steps"][-1]
        self.sensors: tuple[Hashable, ...] = tuple(labels[i - 1] for i in last["sensors"])
        # The search's answer: the set of its last step (k sensors) and that set's score.
        self.best: tuple[Hashable, ...] = self.sensors
        self.eta: float | None = last.get("eta")

    @property
    def steps(self) -> Any:
        """One row per step: the node added, the set, its eta with quartiles, runs spent."""
        pd = _pandas()
        rows = []
        for s in self.document["steps"]:
            row = dict(s)
            row["added"] = self.labels[s["added"] - 1]
            row["sensors"] = tuple(self.labels[i - 1] for i in s["sensors"])
            row["variables"] = tuple(s["variables"])
            rows.append(row)
        return pd.DataFrame(rows).set_index("step")

    @property
    def comparison(self) -> dict[str, dict[str, Any]]:
        """The path-length and closeness heuristics' sets of the same size, with their eta."""
        out = {}
        for name, record in self.document["comparison"].items():
            out[name] = dict(record, sensors=tuple(self.labels[i - 1] for i in record["sensors"]))
        return out

    def to_frame(self) -> Any:
        """``steps``: one row per step, indexed by the step."""
        return self.steps

    def to_json(self) -> str:
        """The result document, byte for byte the CLI's greedy.json apart from ``timing``."""
        return self._json

    def save(self, directory: Any) -> None:
        """Writes the folder ``sensor-search greedy --out DIR`` writes (greedy.json, the CSV, report.md, the figures)."""
        _netobs.save("greedy", self._json, os.fspath(directory))

    def __repr__(self) -> str:
        return f"GreedySearch(k={self.config['k']}, best={self.best}, eta={self.eta})"

    def _repr_html_(self) -> str:
        return _html(repr(self), self.to_frame())


class Sweep:
    """One experiment over independent draws: a row per draw, and each statistic over the draws."""

    def __init__(self, document_json: str, warnings_: list[str]) -> None:
        self._json = document_json
        self.document: dict[str, Any] = json.loads(document_json)
        self.config: dict[str, Any] = self.document["config"]
        self.verdicts: list[str] = self.document["verdicts"]
        self.warnings = warnings_

    @property
    def draws(self) -> Any:
        """One row per draw (sweep.csv's values): a ranking's rho per heuristic, or an intervention's etas."""
        pd = _pandas()
        rows = []
        for d in self.document["draws"]:
            row = {k: v for k, v in d.items() if k != "spearman"}
            for name, rho in d.get("spearman", {}).items():
                row[f"spearman_{name}"] = rho
            if "best" in row:
                row["best"] = tuple(row["best"])
            rows.append(row)
        return pd.DataFrame(rows).set_index("draw")

    @property
    def summary(self) -> Any:
        """Each statistic over the draws: mean with its 95% bootstrap interval, median, quartiles, draws above 0."""
        pd = _pandas()
        records = self.document.get("summary") or {"log_ratio": self.document.get("log_ratio")}
        rows = {}
        for name, s in records.items():
            if s is None:
                rows[name] = dict.fromkeys(["n", "mean", "mean_lo", "mean_hi", "median", "q1", "q3", "positive"])
            else:
                rows[name] = {k: v for k, v in s.items() if k != "mean_ci"}
                rows[name]["mean_lo"], rows[name]["mean_hi"] = s["mean_ci"]
        frame = pd.DataFrame.from_dict(rows, orient="index")
        frame.index.name = "statistic"
        return frame

    def to_frame(self) -> Any:
        """``draws``: one row per draw, indexed by the draw."""
        return self.draws

    def to_json(self) -> str:
        """The result document, byte for byte the CLI's sweep.json apart from ``timing``."""
        return self._json

    def __repr__(self) -> str:
        return f"Sweep(draws={self.config['draws']}, graph={self.config['graph']!r}, verdicts={len(self.verdicts)})"

    def _repr_html_(self) -> str:
        return _html(repr(self), self.summary)


class Benchmarks:
    """The study's table of the five chaotic systems: delta_o and eta quartiles per measured variable."""

    def __init__(self, document_json: str, warnings_: list[str]) -> None:
        self._json = document_json
        self.document: dict[str, Any] = json.loads(document_json)
        self.config: dict[str, Any] = self.document["config"]
        self.rows: list[dict[str, Any]] = self.document["rows"]
        self.rankings: dict[str, dict[str, Any]] = self.document["rankings"]
        self.warnings = warnings_

    @property
    def table(self) -> Any:
        """One row per (system, variable), indexed by both."""
        return _pandas().DataFrame(self.rows).set_index(["system", "variable"])

    def to_frame(self) -> Any:
        """``table``: one row per (system, variable)."""
        return self.table

    def to_json(self) -> str:
        """The result document, as ``sensor-search benchmarks --json`` writes it."""
        return self._json

    def save(self, directory: Any) -> None:
        """Writes the folder ``sensor-search benchmarks --out DIR`` writes (result.json, result.csv)."""
        _netobs.save("benchmarks", self._json, os.fspath(directory))

    def __repr__(self) -> str:
        return f"Benchmarks({len(self.rows)} rows, systems {sorted(self.rankings)})"


class Tuning:
    """Noise levels proposed from the filter's innovations (``sensor-search tune``), per
    (system, variable), with every candidate's tests and the benchmarks config that uses them."""

    def __init__(self, document_json: str, tuned_config: str, warnings_: list[str]) -> None:
        self._json = document_json
        self.document: dict[str, Any] = json.loads(document_json)
        self.config: dict[str, Any] = self.document["config"]
        self.rows: list[dict[str, Any]] = self.document["rows"]
        self.tuned_config = tuned_config
        self.warnings = warnings_

    @property
    def candidates(self) -> Any:
        """One row per candidate (result.csv's columns), indexed by system and variable."""
        records = [
            {
                "system": r["system"],
                "variable": r["variable"],
                "measurement_variance": r["measurement_variance"],
                "proposed": r["proposed"] == i,
                **c,
            }
            for r in self.rows
            for i, c in enumerate(r["candidates"])
        ]
        return _pandas().DataFrame(records).set_index(["system", "variable"])

    @property
    def proposals(self) -> dict[tuple[str, str], dict[str, Any]]:
        """The proposed candidate of each (system, variable) that has one."""
        return {
            (r["system"], r["variable"]): r["candidates"][r["proposed"]] for r in self.rows if r["proposed"] is not None
        }

    def to_frame(self) -> Any:
        """``candidates``: one row per candidate, indexed by system and variable."""
        return self.candidates

    def to_json(self) -> str:
        """The result document, as ``sensor-search tune --json`` writes it."""
        return self._json

    def save(self, directory: Any) -> None:
        """Writes the folder ``sensor-search tune --out DIR`` writes (result.json, result.csv, tuned.toml)."""
        _netobs.save("tune", self._json, os.fspath(directory), self.tuned_config)

    def __repr__(self) -> str:
        return f"Tuning({len(self.rows)} rows, {sum(r['passes'] for r in self.rows)} pass)"


class DeltaO:
    """delta_o (eigenvalue and SVD forms), the Gramian and the structural check of one set."""

    def __init__(self, document_json: str, graph: _Graph, warnings_: list[str]) -> None:
        self._json = document_json
        self.document: dict[str, Any] = json.loads(document_json)
        d = self.document
        labels = graph._labels  # the caller's; a spec or a file's graph keeps the node numbers
        self.sensors: tuple[Hashable, ...] = tuple(labels[i - 1] if labels else i for i in d["config"]["sensors"])
        self.delta_o: float = d["delta_o"]
        self.delta_o_svd: float = d["delta_o_svd"]
        self.resolvable: bool = d["resolvable"]
        self.gramian: dict[str, Any] = d["gramian"]
        self.structurally_observable: bool = d["structurally_observable"]
        self.minimum_sensors: int = d["minimum_sensors"]
        self.config: dict[str, Any] = d["config"]
        self.warnings = warnings_

    def to_frame(self) -> Any:
        """One row (the set, by its sensors' labels or numbers): delta_o, its SVD form, whether it resolves,
        the Gramian's measures and the structural check."""
        pd = _pandas()
        row = {
            "delta_o": self.delta_o,
            "delta_o_svd": self.delta_o_svd,
            "resolvable": self.resolvable,
            **{f"gramian_{key}": value for key, value in self.gramian.items() if not isinstance(value, (list, dict))},
            "structurally_observable": self.structurally_observable,
            "minimum_sensors": self.minimum_sensors,
        }
        return pd.DataFrame([row], index=pd.Index([self.sensors], name="sensors", tupleize_cols=False))

    def to_json(self) -> str:
        """The result document, as ``sensor-search deltao --json`` writes it."""
        return self._json

    def save(self, directory: Any) -> None:
        """Writes the folder ``sensor-search deltao --out DIR`` writes (result.json, result.csv)."""
        _netobs.save("deltao", self._json, os.fspath(directory))

    def __repr__(self) -> str:
        return f"DeltaO(delta_o={self.delta_o:.4e}, gramian_lambda_min={self.gramian['lambda_min']:.4e})"


class Structure:
    """The influence graph's sink components and the structural minimum of sensor nodes.

    A set must put a sensor in every sink component (a strongly connected component no arc leaves) to be
    structurally observable; ``minimum_sensors`` is their number and ``minimal_set`` one such set.
    """

    def __init__(self, document_json: str, graph: _Graph, warnings_: list[str]) -> None:
        self._json = document_json
        self.document: dict[str, Any] = json.loads(document_json)
        d = self.document
        self.labels = labels = graph.labels(d)
        structure = d["structure"]
        self.sink_components: list[tuple[Hashable, ...]] = [
            tuple(labels[i - 1] for i in sink) for sink in structure["sink_components"]
        ]
        self.minimum_sensors: int = structure["minimum_sensors"]
        self.minimal_set: tuple[Hashable, ...] = tuple(labels[i - 1] for i in structure["minimal_set"])
        self.components: int = structure["components"]
        self.missed_sinks: list[int] | None = d["set"]["missed_sinks"] if "set" in d else None
        self.warnings = warnings_

    def to_frame(self) -> Any:
        """Per-node DataFrame indexed by node label: in_degree, out_degree, sink (its number, or NA)."""
        pd = _pandas()
        sink = {label: k + 1 for k, nodes in enumerate(self.sink_components) for label in nodes}
        index = pd.Index(self.labels, name="node")
        return pd.DataFrame(
            {
                "in_degree": self.document["in_degree"],
                "out_degree": self.document["out_degree"],
                "sink": pd.array([sink.get(label) for label in self.labels], dtype="Int64"),
            },
            index=index,
        )

    def to_json(self) -> str:
        """The result document, byte for byte what ``sensor-search structure --json`` writes."""
        return self._json

    def save(self, directory: Any) -> None:
        """Writes the folder ``sensor-search structure --out DIR`` writes (result.json, result.csv)."""
        _netobs.save("structure", self._json, os.fspath(directory))

    def __repr__(self) -> str:
        return f"Structure(minimum_sensors={self.minimum_sensors}, minimal_set={self.minimal_set})"


# ---------------------------------------------------------------- the API


def evaluate(graph: Any = None, sensors: Any = None, *, threads: int = 0, out: Any = None, resume: Any = None,
             progress: Progress = True, **settings: Any) -> Evaluation:
    """eta of one sensor set: per-node quartiles and the runs x nodes error matrix.

    ``sensors`` is an iterable of node labels (``{label: "xz"}`` also names the
    measured variables); a single system (``system="lorenz"``) may leave it out.
    ``out=DIR`` journals every finished block into DIR/progress.jsonl and, when done, writes
    the folder ``sensor-search eval --out DIR`` writes; ``resume=DIR`` continues such a run. Ctrl-C raises KeyboardInterrupt within a
    second, keeping the journal.
    """
    g = _graph(graph, settings)
    request = _request("eval", g, settings)
    request["sensors"] = _sensors(g, sensors)
    document, warnings_, errors = _supervised(_netobs.evaluate, request, threads, out, resume, progress, "filter runs")
    _warn(warnings_)
    return Evaluation(document, errors, g, warnings_)


def rank(graph: Any = None, k: Any = None, *, threads: int = 0, out: Any = None, resume: Any = None,
         progress: Progress = True, **settings: Any) -> Ranking:
    """Every sensor set of size ``k`` (an int, ``range(a, b + 1)``, ``(a, b)`` or ``"all"``) ranked by eta.

    ``out=DIR`` journals the runs in DIR/progress.jsonl and, when done, writes the folder
    ``sensor-search rank --out DIR`` writes: result.json, result.csv, report.md and the figures."""
    g = _graph(graph, settings)
    request = _request("rank", g, dict(settings, k=k))
    document, warnings_, columns = _supervised(_netobs.rank, request, threads, out, resume, progress, "filter runs")
    _warn(warnings_)
    return Ranking(document, columns, g, warnings_)


def merge(shards: Iterable[Any], *, out: Any, threads: int = 0, progress: Progress = True) -> Ranking:
    """The shards of one ranking (``rank(..., shard="I/N", out=DIR)`` for I = 1..N) joined in ``out``
    (``sensor-search merge``): their journals checked and merged into ``out``'s, the ranking computed
    from it without running anything, and its folder written there as ``sensor-search merge`` writes it.
    Node labels are the graph file's, else 1..N."""
    bar = _ProgressBar(progress, "filter runs")
    try:
        document, warnings_, columns = _netobs.merge([os.fspath(s) for s in shards], os.fspath(out), threads,
                                                     bar.callback)
    finally:
        bar.close()
    _warn(warnings_)
    return Ranking(document, columns, _Graph(None, None), warnings_)


def greedy(graph: Any = None, k: int | None = None, *, threads: int = 0, out: Any = None, resume: Any = None,
           progress: Progress = True, **settings: Any) -> GreedySearch:
    """Greedy forward selection of ``k`` sensors (for networks too large to enumerate; ``None``: the
    library's default). ``out=DIR`` journals the runs and, when done, writes the folder
    ``sensor-search greedy --out DIR`` writes: greedy.json, greedy.csv, report.md and eta_vs_count.svg."""
    g = _graph(graph, settings)
    request = _request("greedy", g, dict(settings, k=int(k) if k is not None else None))
    document, warnings_ = _supervised(_netobs.greedy, request, threads, out, resume, progress, "filter runs")
    _warn(warnings_)
    return GreedySearch(document, g, warnings_)


def sweep(graph: Any = None, k: Any = None, *, sensors: Any = None, against: Mapping[str, Any] | None = None,
          draws: int | None = None, vary: str | None = None, threads: int = 0, out: Any = None,
          resume: Any = None, progress: Progress = True, **settings: Any) -> Sweep:
    """The experiment over ``draws`` independent draws (``sensor-search sweep``; ``None``: the library's
    default, ``settings("sweep")``): draw d runs with seed
    ``seed + d - 1`` (``vary="graph"`` also draws a random family's member d, e.g. ``"er:15:0.3"``).
    With ``k``: a ranking per draw, rho of eta with each heuristic and the partial rho of eta with the
    mismatch given path length. With ``sensors`` and ``against`` (settings and their new values, e.g.
    ``{"sensors": [4, 12]}``): eta before and after the change in each draw, paired."""
    g = _graph(graph, settings)
    draws = int(draws if draws is not None else _DEFAULTS["sweep"]["draws"])
    vary = vary if vary is not None else _DEFAULTS["sweep"]["vary"]
    if k is not None and sensors is None and against is None:
        request: dict[str, Any] = {"rank": _request("rank", g, dict(settings, k=k)), "draws": draws, "vary": vary}
        call = _netobs.sweep
    elif k is None and sensors is not None and against:
        bootstrap = settings.pop("bootstrap", _DEFAULTS["rank"]["bootstrap"])
        before = _request("eval", g, settings)
        before["sensors"] = _sensors(g, sensors)
        changes = {}
        for name, value in dict(against).items():
            if name == "sensors":
                value = _sensors(g, value)
            elif name == "omega" and not isinstance(value, str):
                value = ",".join(repr(float(v)) for v in value)
            changes[name] = value
        request = {"eval": before, "against": changes, "draws": draws, "vary": vary, "bootstrap": bootstrap}
        call = _netobs.intervention
    else:
        raise ValueError("sweep() needs k= (a ranking in each draw) or sensors= with against= (an intervention)")
    document, warnings_ = _supervised(call, request, threads, out, resume, progress, "filter runs")
    _warn(warnings_)
    return Sweep(document, warnings_)


def deltao(graph: Any = None, sensors: Any = None, *, out: Any = None, **settings: Any) -> DeltaO:
    """delta_o, the Gramian and the structural check of a sensor set (or of a single ``system=``);
    ``out=DIR`` writes the folder ``sensor-search deltao --out DIR`` writes."""
    g = _graph(graph, settings)
    request = _request("deltao", g, settings)
    request["sensors"] = _sensors(g, sensors)
    document, warnings_ = _netobs.deltao(json.dumps(request))
    _warn(warnings_)
    result = DeltaO(document, g, warnings_)
    if out is not None:
        result.save(out)
    return result


def structure(graph: Any = None, sensors: Any = None, *, out: Any = None, **settings: Any) -> Structure:
    """The graph's sink components and structural minimum (``sensor-search structure``): the fewest sensor
    nodes that make it structurally observable, one such set, and the sinks ``sensors`` miss;
    ``out=DIR`` writes the folder ``sensor-search structure --out DIR`` writes."""
    g = _graph(graph, settings)
    request = _request("structure", g, settings)
    request["sensors"] = _sensors(g, sensors)
    document, warnings_ = _netobs.structure(json.dumps(request))
    _warn(warnings_)
    result = Structure(document, g, warnings_)
    if out is not None:
        result.save(out)
    return result


def simulate(graph: Any = None, *, out: Any = None, **settings: Any) -> Any:
    """The truth trajectory as a DataFrame: index ``t`` (every dt from 0), one column per state, named
    (node label, variable) on a network and by the variable on a single system; ``.to_numpy()`` is the
    samples x states matrix, node 1's variables first, as ``sensor-search simulate`` writes it.
    ``out=DIR`` writes the folder ``sensor-search simulate --out DIR`` writes."""
    pd = _pandas()
    g = _graph(graph, settings)
    request = _request("simulate", g, settings)
    folder = os.fspath(out) if out is not None else None
    times, states, variables, file_labels, warnings_ = _netobs.simulate(json.dumps(request), folder)
    _warn(warnings_)
    index = pd.Index(times, name="t")
    if request["graph"] is None:
        return pd.DataFrame(states, index=index, columns=pd.Index(variables, name="variable"))
    nodes = states.shape[1] // len(variables)
    labels = g._labels or file_labels or list(range(1, nodes + 1))
    columns = pd.MultiIndex.from_product([labels, variables], names=["node", "variable"])
    return pd.DataFrame(states, index=index, columns=columns)


def benchmarks(*, threads: int = 0, out: Any = None, progress: Progress = True, **settings: Any) -> Benchmarks:
    """The chaotic-benchmark table (``sensor-search benchmarks``): ``config`` (a path; default the
    built-in configs/chaotic-benchmarks.toml), ``particles``, ``runs``, ``horizon``, ``seed``,
    ``system`` (only its rows) and ``precision`` ("f64" or "f32") override its settings;
    ``out=DIR`` writes the folder ``sensor-search benchmarks --out DIR`` writes."""
    request = _request("benchmarks", _Graph(None, None), settings)
    bar = _ProgressBar(progress, "filter runs")
    try:
        document, warnings_ = _netobs.benchmarks(json.dumps(request), threads, bar.callback)
    finally:
        bar.close()
    _warn(warnings_)
    result = Benchmarks(document, warnings_)
    if out is not None:
        result.save(out)
    return result


def tune(*, threads: int = 0, out: Any = None, progress: Progress = True, **settings: Any) -> Tuning:
    """Noise tuning on the chaotic benchmarks (``sensor-search tune``): ``config``, ``system``,
    ``measure`` ("x", "y" or "z"), ``particles``, ``runs``, ``horizon``, ``seed``, ``start``,
    ``process_factors``, ``measurement_factors``, ``lags`` and ``window`` as the CLI's flags;
    ``.tuned_config`` is the benchmarks config (TOML) with the proposals; ``out=DIR`` writes the
    folder ``sensor-search tune --out DIR`` writes (with tuned.toml)."""
    request = _request("tune", _Graph(None, None), settings)
    bar = _ProgressBar(progress, "filter runs")
    try:
        document, tuned_config, warnings_ = _netobs.tune(json.dumps(request), threads, bar.callback)
    finally:
        bar.close()
    _warn(warnings_)
    result = Tuning(document, tuned_config, warnings_)
    if out is not None:
        result.save(out)
    return result


def __dir__() -> list[str]:
    return sorted(__all__)
