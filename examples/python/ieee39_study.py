"""PMU placement on the IEEE 39-bus (New England) system: η's greedy choice beside
the Gramian's and the static answer.

    python examples/python/ieee39_graph.py results/ieee39/ieee39.graphml
    python examples/python/ieee39_study.py results/ieee39

A PMU at a bus measures its phase angle θ and frequency deviation ω
(`measure="theta+omega"`); every bus follows the swing equation of
configs/models/swing.toml with the grid's own lines, power, inertia and damping
(the GraphML's edge weights and node attributes). The script
- checks that the operating point synchronises (the truth's frequencies decay,
  its angle differences reach the GraphML's fixed point `theta0`);
- computes the static PMU answer exactly: a PMU sees its bus and its neighbours,
  so the fewest PMUs that see every bus are a minimum dominating set (a 0/1
  linear programme, scipy's `milp`);
- runs greedy PMU placement for k = 1 … 10 by η with the EnKF and with the
  particle filter, and by the Gramian's regularised log det (η of each step's set
  beside it), journalled in RESULTS_DIR/greedy-*/ and resumable;
- evaluates η along the dominating set (its buses added in the order that sees
  the most new buses first) on the same runs;
- writes RESULTS_DIR/report.md, eta_vs_k.svg and pmu.csv.
Needs netobs, numpy, scipy, networkx and matplotlib (and study.py beside it).
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path
from typing import Any

import networkx as nx
import numpy as np
from scipy.optimize import LinearConstraint, milp
from study import Step, greedy_steps, journalled, plot, table, write_csv

import netobs

GRAPH = Path("results/ieee39/ieee39.graphml")
MODEL = "configs/models/swing.toml"
K = 10
# One PMU measures θ and ω at its bus; 10 s of the grid at 1 ms steps (the Euler
# step of the swing model is stable at this dt, ieee39_graph.py), σ_v = 0.01 on
# both (about 0.6° and 0.01 rad/s), the model file's σ_w.
SETTINGS: dict[str, Any] = dict(model=MODEL, measure="theta+omega", horizon=10.0, dt=0.001, sigma_v=0.01, runs=8)
FILTERS: dict[str, dict[str, Any]] = {
    "enkf": dict(filter="enkf", particles=100, precision="f64"),
    "pf": dict(filter="pf", particles=500),
}


def synchronisation(graph: nx.Graph) -> dict[str, float]:
    """max |ω| at the end of the truth and the largest miss of the fixed point's angle differences."""
    states = netobs.simulate(str(GRAPH), model=MODEL, horizon=SETTINGS["horizon"], dt=SETTINGS["dt"]).to_numpy()
    theta, omega = states[-1, 0::2], states[-1, 1::2]
    theta0 = np.array([graph.nodes[v]["theta0"] for v in graph.nodes])
    miss = np.abs(np.angle(np.exp(1j * ((theta - theta[-1]) - (theta0 - theta0[-1]))))).max()
    return {"max_abs_omega": float(np.abs(omega).max()), "angle_miss": float(miss)}


def dominating_set(graph: nx.Graph) -> list[str]:
    """A minimum dominating set, exactly (0/1 programme), its buses in the order that sees most new buses first."""
    nodes = list(graph.nodes)
    a = nx.to_numpy_array(graph, nodelist=nodes, weight=None) + np.eye(len(nodes))
    solution = milp(c=np.ones(len(nodes)), constraints=LinearConstraint(a, lb=1), integrality=np.ones(len(nodes)),
                    bounds=(0, 1))
    chosen = [v for v, x in zip(nodes, solution.x) if x > 0.5]
    seen: set[str] = set()
    order = []
    while chosen:
        best = max(chosen, key=lambda v: (len(({v} | set(graph[v])) - seen), -nodes.index(v)))
        order.append(best)
        seen |= {best} | set(graph[best])
        chosen.remove(best)
    return order


def main() -> None:
    out = Path(sys.argv[1])
    graph = nx.read_graphml(GRAPH)
    started = time.time()
    sync = synchronisation(graph)
    static = dominating_set(graph)

    paths: dict[str, list[Step]] = {}
    seconds: dict[str, float] = {}
    for name, filt in FILTERS.items():
        t0 = time.time()
        search = journalled(netobs.greedy, out / f"greedy-{name}", str(GRAPH), K, **SETTINGS, **filt)
        seconds[f"greedy by η ({name})"] = time.time() - t0
        paths[f"greedy by η ({name})"] = greedy_steps(search)
    t0 = time.time()
    logdet = journalled(netobs.greedy, out / "greedy-gramian-logdet", str(GRAPH), K, score="gramian-logdet",
                        **SETTINGS, **FILTERS["enkf"])
    seconds["greedy by ln det W (η by enkf)"] = time.time() - t0
    paths["greedy by ln det W (η by enkf)"] = greedy_steps(logdet)
    t0 = time.time()
    along = []
    for k in range(1, len(static) + 1):
        e = journalled(netobs.evaluate, out / "dominating" / f"k{k:02}", str(GRAPH), static[:k], **SETTINGS,
                       **FILTERS["enkf"])
        along.append((static[k - 1], e.eta, e.eta_q1, e.eta_q3))
    seconds["dominating set (η by enkf)"] = time.time() - t0
    paths["dominating set (η by enkf)"] = along

    write_csv(paths, out / "pmu.csv")
    plot(paths, out / "eta_vs_k.svg", "PMUs k", "IEEE 39-bus: η against the number of PMUs",
         mark=lambda ax: ax.axvline(len(static), color="grey", ls=":", lw=1))

    config = {**SETTINGS, "filters": FILTERS}
    lines = ["# PMU placement on the IEEE 39-bus system", "",
             "Made by `python examples/python/ieee39_study.py results/ieee39` from `ieee39.graphml`",
             "(`examples/python/ieee39_graph.py`: pypower's case39, its AC power flow, Athay/Pai inertia).",
             f"Swing model `{MODEL}`; settings {json.dumps(config)}.", "",
             "## The operating point synchronises", "",
             f"From the model file's random initial angles and frequencies the truth locks: at {SETTINGS['horizon']} s",
             f"max |ω_i| = {sync['max_abs_omega']:.1e} rad/s and the angle differences miss the power flow's fixed point",
             f"(`theta0`) by at most {sync['angle_miss']:.1e} rad.", "",
             "## The static answer", "",
             f"A PMU sees its bus and its neighbours: the fewest PMUs that see every bus are {len(static)}",
             f"(a minimum dominating set, exact by scipy's `milp`), e.g. buses {', '.join(static)}.", "",
             "## η against k", "",
             *table(paths, K)]
    lines += ["", "Each cell: η of the path's set of k PMUs (median over the runs, mean over buses) and the bus it",
              "added. Every set runs on the same truths and noises (common random numbers).", "",
              "![η against k](eta_vs_k.svg)", "", "## Time", "",
              "| path | wall time (s) |", "|---|---|"]
    lines += [f"| {name} | {s:.0f} |" for name, s in seconds.items()]
    lines += ["", f"Total {time.time() - started:.0f} s on this machine (a resumed run counts only what it ran).", ""]
    (out / "report.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))

if __name__ == "__main__":
    main()
