"""Sensor neurons for the C. elegans connectome: η's greedy choice beside the
degree and closeness heuristics and the structural minimum.

    python examples/python/celegans_graph.py results/celegans/celegans.graphml
    python examples/python/celegans_study.py results/celegans

Every neuron is a FitzHugh–Nagumo unit coupled through its gap junctions and
chemical synapses (configs/models/fhn-connectome.toml, the GraphML's `gap` and
`chemical` edge attributes); a sensor records its membrane potential v. The script
- reports the structural answer for the chemical network alone (`weight="chemical"`)
  and for chemical synapses and gap junctions together: the sink components of the
  influence graph, the fewest sensor neurons that meet every one, one such set;
- runs an EnKF greedy search for k = 1 … 20 (journalled in RESULTS_DIR/greedy/,
  resumable), each step's candidates pre-screened to the 15 that leave the
  fewest neurons without a path to a sensor, then lower the total path length
  most;
- evaluates, on the same runs, the nested sets of the k neurons of highest
  in-degree, of highest out-degree and of highest closeness (toward the neuron:
  networkx's incoming distance), k = 1 … 20; each greedy set that misses the
  combined network's sink component with that sink's neurons added; and the
  chemical network's minimal set;
- writes RESULTS_DIR/report.md, eta_vs_k.svg and sensors.csv.
Needs netobs, numpy, networkx and matplotlib (and study.py beside it).
"""

from __future__ import annotations

import json
import sys
import time
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Any

import networkx as nx
from study import Step, greedy_steps, journalled, plot, table, write_csv

import netobs

GRAPH = Path("results/celegans/celegans.graphml")
MODEL = "configs/models/fhn-connectome.toml"
K = 20
# 100 time units (about two spikes of each neuron) at the model's dt = 0.1, the
# membrane potential measured; the EnKF with 50 members localised to 2 hops.
SETTINGS: dict[str, Any] = dict(model=MODEL, measure="v", horizon=100.0, dt=0.1, filter="enkf", particles=50,
                                localize=2, runs=10, precision="f64")
SHORTLIST = 15


def evaluate(out: Path, name: str, sensors: list[str]) -> tuple[float, float, float]:
    e = journalled(netobs.evaluate, out / "sets" / name, str(GRAPH), sensors, **SETTINGS)
    return e.eta, e.eta_q1, e.eta_q3


def arcs(path: Path) -> nx.DiGraph:
    """The GraphML's arcs source → target (an undirected edge both ways): networkx reads no mixed graphs."""
    ns = {"g": "http://graphml.graphdrawing.org/xmlns"}
    root = ET.parse(path).getroot()
    graph = nx.DiGraph()
    graph.add_nodes_from(n.get("id") for n in root.iter(f"{{{ns['g']}}}node"))
    for e in root.iter(f"{{{ns['g']}}}edge"):
        graph.add_edge(e.get("source"), e.get("target"))
        if e.get("directed") == "false":
            graph.add_edge(e.get("target"), e.get("source"))
    return graph


def main() -> None:
    out = Path(sys.argv[1])
    started = time.time()
    graph = arcs(GRAPH)
    combined = netobs.structure(str(GRAPH))
    chemical = netobs.structure(str(GRAPH), weight="chemical")
    sink = list(combined.sink_components[0]) if combined.minimum_sensors == 1 else []

    search = journalled(netobs.greedy, out / "greedy", str(GRAPH), K, shortlist=SHORTLIST, **SETTINGS)
    steps = list(search.steps.itertuples())
    greedy_seconds = time.time() - started

    degrees = combined.to_frame()
    closeness = nx.closeness_centrality(graph)
    rankings = {
        "in-degree": sorted(graph.nodes, key=lambda v: (-degrees.at[v, "in_degree"], v)),
        "out-degree": sorted(graph.nodes, key=lambda v: (-degrees.at[v, "out_degree"], v)),
        "closeness": sorted(graph.nodes, key=lambda v: (-closeness[v], v)),
    }
    paths: dict[str, list[Step]] = {"greedy by η": greedy_steps(search)}
    for name, order in rankings.items():
        paths[name] = [(order[k - 1], *evaluate(out, f"{name}-{k:02}", order[:k])) for k in range(1, K + 1)]
    with_sink = []
    for row in steps:
        if sink and not set(sink) & set(row.sensors):
            sensors = list(row.sensors) + sink
            with_sink.append((row.Index, len(sensors), row.eta, evaluate(out, f"greedy-{row.Index:02}-sink", sensors)))
    chemical_minimal = evaluate(out, "chemical-minimal", list(chemical.minimal_set))

    write_csv(paths, out / "sensors.csv")
    plot(paths, out / "eta_vs_k.svg", "sensor neurons k", "C. elegans, FitzHugh–Nagumo: η against the number of sensors",
         mark=lambda ax: ax.axhline(chemical_minimal[0], color="grey", ls=":", lw=1,
                                    label=f"chemical minimal set ({chemical.minimum_sensors} neurons)"))

    def names(labels: Any) -> str:
        return ", ".join(labels)

    lines = ["# Sensor neurons for the C. elegans connectome", "",
             "Made by `python examples/python/celegans_study.py results/celegans` from `celegans.graphml`",
             "(`examples/python/celegans_graph.py`: Varshney et al. 2011 as shipped in cect).",
             f"Settings {json.dumps(SETTINGS)}, greedy candidates pre-screened to {SHORTLIST} "
             "by path length (the fewest neurons unseen first).", "",
             "## Structure", "",
             "| network | components | sink components | minimum sensors | one minimal set |", "|---|---|---|---|---|",
             f"| chemical synapses | {chemical.components} | {len(chemical.sink_components)} | "
             f"{chemical.minimum_sensors} | {names(chemical.minimal_set)} |",
             f"| chemical + gap junctions | {combined.components} | {len(combined.sink_components)} | "
             f"{combined.minimum_sensors} | {names(combined.minimal_set)} |", "",
             "## η against k", "",
             *table(paths, K)]
    lines += ["", "Each cell: η of the path's k sensors (median over runs, mean over neurons) and the neuron added;",
              "every set runs on the same truths and noises (common random numbers).", "",
              "![η against k](eta_vs_k.svg)", "", "## The sink components", ""]
    if with_sink:
        lines += [f"Greedy sets without the combined network's sink ({names(sink)}), and with it:", "",
                  "| k | η | with the sink (k + 1) | ratio |", "|---|---|---|---|"]
        lines += [f"| {k} | {eta:.4f} | {plus[0]:.4f} | {plus[0] / eta:.3f} |" for k, _, eta, plus in with_sink]
    else:
        lines.append("Every greedy set meets the combined network's sink component.")
    lines += ["", f"The chemical network's minimal set ({chemical.minimum_sensors} neurons) has η = "
              f"{chemical_minimal[0]:.4f} (quartiles {chemical_minimal[1]:.4f}, {chemical_minimal[2]:.4f}).", "",
              "## Time", "", f"Greedy {greedy_seconds:.0f} s, everything {time.time() - started:.0f} s on this machine "
              "(a resumed run counts only what it ran).", ""]
    (out / "report.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
