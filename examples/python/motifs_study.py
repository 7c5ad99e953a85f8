"""Observability of the 13 three-node motifs of FitzHugh–Nagumo neurons, by η and
δ_o against the coupling strength: the claims of A. J. Whalen, S. N. Brennan,
T. D. Sauer and S. J. Schiff, Phys. Rev. X 5, 011005 (2015), tested with intervals.

    python examples/python/motifs_study.py results/motifs

The motifs are the 13 weakly connected directed graphs on three nodes (no
self-loops), up to isomorphism, numbered by arc count and then by their arcs in
the order itertools gives; an arc u → v means v reads u (METHOD.md §13). Every node is
the FitzHugh–Nagumo neuron of configs/models/fitzhugh-nagumo.toml (FitzHugh's
a = 0.7, b = 0.8, τ = 12.5, diffusive coupling ρ Σ_j (v_j − v_i) over the arcs into
i), all three with the same drive I = 0.4 (where an uncoupled neuron fires), so a
motif's symmetries are the dynamics' symmetries as in the paper; the random
initial states are what break them. Each node is measured in turn (its v), at
each coupling ρ in COUPLINGS; η over RUNS runs (500 particles, the model file's
noise, horizon and dt) with a 95 % bootstrap interval over runs, and δ_o along the
same truth. The script writes RESULTS_DIR/report.md (each claim marked holds /
does not hold, with the numbers), motifs.csv and eta_vs_coupling.svg; every
evaluation is journalled in RESULTS_DIR/runs/ and resumable.
Needs netobs, numpy, networkx and matplotlib (and study.py beside it).
"""

from __future__ import annotations

import itertools
import sys
import time
from pathlib import Path

from typing import Any

import matplotlib.pyplot as plt
import networkx as nx
import numpy as np
from networkx.algorithms.isomorphism import DiGraphMatcher
from study import eta, journalled, spearman

import netobs

MODEL = "configs/models/fitzhugh-nagumo.toml"
COUPLINGS = [0.01, 0.03, 0.1, 0.3, 1.0, 3.0]
RUNS = 20
BOOTSTRAP = 1000
DRIVE = 0.4
# Settings beyond the model file's [defaults] (horizon 500, dt 0.1, its noise): none.
SETTINGS: dict[str, Any] = {}


def motifs() -> list[nx.DiGraph]:
    """The 13 weakly connected digraphs on nodes 0, 1, 2, one per isomorphism class."""
    arcs = [(u, v) for u in range(3) for v in range(3) if u != v]
    found: list[nx.DiGraph] = []
    for count in range(2, 7):
        for chosen in itertools.combinations(arcs, count):
            g = nx.DiGraph(chosen)
            g.add_nodes_from(range(3))
            if nx.is_weakly_connected(g) and not any(nx.is_isomorphic(g, h) for h in found):
                found.append(g)
    return found


def automorphisms(g: nx.DiGraph) -> int:
    return sum(1 for _ in DiGraphMatcher(g, g).isomorphisms_iter())


def resampled(errors: np.ndarray, picks: np.ndarray) -> np.ndarray:
    """η of each bootstrap resample of the runs."""
    return np.array([eta(errors[p]) for p in picks])


def interval(samples: np.ndarray) -> tuple[float, float]:
    lo, hi = np.percentile(samples, [2.5, 97.5])
    return float(lo), float(hi)


def synchrony(g: nx.DiGraph, rho: float) -> float:
    """Mean pairwise correlation of the three v(t) over the truth's second half."""
    states = netobs.simulate(g, model=MODEL, params={"I": DRIVE, "rho": rho}, **SETTINGS).to_numpy()
    v = states[len(states) // 2:, 0::2]
    c = np.corrcoef(v.T)
    return float(c[np.triu_indices(3, 1)].mean())


def main() -> None:
    out = Path(sys.argv[1])
    started = time.time()
    graphs = motifs()
    assert len(graphs) == 13
    rng = np.random.default_rng(0)
    picks = rng.integers(0, RUNS, size=(BOOTSTRAP, RUNS))
    # errors[m][node][c]: runs × nodes NRMSE; delta[m][node][c]: δ_o
    errors: dict[tuple[int, int, int], np.ndarray] = {}
    delta: dict[tuple[int, int, int], float | None] = {}
    sync: dict[tuple[int, int], float] = {}
    for m, g in enumerate(graphs):
        for c, rho in enumerate(COUPLINGS):
            settings = dict(model=MODEL, params={"I": DRIVE, "rho": rho}, **SETTINGS)
            sync[m, c] = synchrony(g, rho)
            for node in range(3):
                folder = out / "runs" / f"m{m + 1:02}-node{node + 1}-rho{rho}"
                e = journalled(netobs.evaluate, folder, g, [node], runs=RUNS, **settings)
                errors[m, node, c] = e.errors
                d = netobs.deltao(g, [node], **settings)
                delta[m, node, c] = d.delta_o if d.resolvable else None
    eta_of = {key: eta(e) for key, e in errors.items()}
    boot = {key: resampled(e, picks) for key, e in errors.items()}
    symmetry = [automorphisms(g) for g in graphs]

    with open(out / "motifs.csv", "w") as f:
        f.write("motif,arcs,automorphisms,node,coupling,eta,eta_ci_lo,eta_ci_hi,delta_o,synchrony\n")
        for (m, node, c), value in eta_of.items():
            lo, hi = interval(boot[m, node, c])
            arcs = " ".join(f"{u + 1}>{v + 1}" for u, v in graphs[m].edges)
            d = delta[m, node, c]
            f.write(f"{m + 1},{arcs},{symmetry[m]},{node + 1},{COUPLINGS[c]!r},{value!r},{lo!r},{hi!r},"
                    f"{'' if d is None else repr(d)},{sync[m, c]!r}\n")

    fig, axes = plt.subplots(3, 5, figsize=(13, 7.5), sharex=True, sharey=True)
    for m, ax in enumerate(axes.flat):
        if m >= len(graphs):
            ax.axis("off")
            continue
        for node in range(3):
            values = [eta_of[m, node, c] for c in range(len(COUPLINGS))]
            ax.plot(COUPLINGS, values, marker="o", ms=3, label=f"node {node + 1}")
        ax.set_xscale("log")
        ax.set_yscale("log")
        arcs = ", ".join(f"{u + 1}→{v + 1}" for u, v in graphs[m].edges)
        ax.set_title(f"M{m + 1}: {arcs}", fontsize=7)
    axes.flat[0].legend(fontsize=6)
    fig.supxlabel("coupling ρ")
    fig.supylabel("η, the measured node's set")
    fig.tight_layout()
    fig.savefig(out / "eta_vs_coupling.svg", metadata={"Date": None})

    lines = ["# Observability of the three-node FitzHugh–Nagumo motifs", "",
             "Made by `python examples/python/motifs_study.py results/motifs`: the 13 connected directed",
             f"three-node motifs, FitzHugh–Nagumo neurons (`{MODEL}`, every drive I = {DRIVE}), each node measured",
             f"in turn, couplings ρ = {', '.join(map(str, COUPLINGS))}; η over {RUNS} runs with 95 % bootstrap",
             "intervals, δ_o along the same truth. Claims of Whalen, Brennan, Sauer & Schiff, Phys. Rev. X 5,",
             "011005 (2015).", "",
             "## The motifs", "",
             "| motif | arcs (u→v: v reads u) | automorphisms | " + " | ".join(f"η node {n + 1} (ρ = 0.1)" for n in range(3))
             + " |", "|---|---|---|---|---|---|"]
    c01 = COUPLINGS.index(0.1)
    for m, g in enumerate(graphs):
        arcs = ", ".join(f"{u + 1}→{v + 1}" for u, v in g.edges)
        cells = [f"{eta_of[m, n, c01]:.4f}" for n in range(3)]
        lines.append(f"| M{m + 1} | {arcs} | {symmetry[m]} | " + " | ".join(cells) + " |")
    lines.append("")

    # 1. Orders of magnitude across motifs and measured nodes.
    lines += ["## 1. Observability varies by orders of magnitude across motifs and measured nodes", "",
              "| ρ | η max/min [95% CI] | δ_o max/min |", "|---|---|---|"]
    spans = []
    for c, rho in enumerate(COUPLINGS):
        keys = [(m, n, c) for m in range(len(graphs)) for n in range(3)]
        top = max(keys, key=lambda k: eta_of[k])
        low = min(keys, key=lambda k: eta_of[k])
        ratio = eta_of[top] / eta_of[low]
        lo, hi = interval(boot[top] / boot[low])
        spans.append(lo)
        ds = [delta[k] for k in keys if delta[k] is not None and delta[k] > 0]
        dspan = f"{max(ds) / min(ds):.1e}" if len(ds) >= 2 else "unresolved"
        lines.append(f"| {rho} | {ratio:.1f} [{lo:.1f}, {hi:.1f}] | {dspan} |")
    wide = [rho for rho, lo in zip(COUPLINGS, spans) if lo >= 10]
    verdict = "holds" if len(wide) == len(COUPLINGS) else ("holds at some couplings" if wide else "does not hold")
    lines += ["", f"**{verdict} under η**: the largest η is at least 10 times the smallest (the interval's lower",
              f"end) at {len(wide)} of {len(COUPLINGS)} couplings ({', '.join(map(str, wide)) or 'none'}). δ_o spans",
              "orders of magnitude at every coupling (its values are products of small singular values, so its",
              "ratios are not on η's scale).", ""]

    # 2. Symmetry.
    lines += ["## 2. More symmetric motifs are less observable", "",
              "Spearman ρ between a motif's automorphism count and its η (mean over the three measured nodes), with",
              "its 95 % interval over the runs' bootstrap resamples; positive means more symmetric, higher η.", "",
              "| coupling | ρ_s(automorphisms, η) [95% CI] | ρ_s(automorphisms, −δ_o) |", "|---|---|---|"]
    holds = 0
    for c, rho in enumerate(COUPLINGS):
        mean_eta = np.array([np.mean([eta_of[m, n, c] for n in range(3)]) for m in range(len(graphs))])
        boot_eta = np.array([np.mean([boot[m, n, c] for n in range(3)], axis=0) for m in range(len(graphs))])
        rho_s = spearman(np.array(symmetry, float), mean_eta)
        lo, hi = interval(np.array([spearman(np.array(symmetry, float), boot_eta[:, b]) for b in range(BOOTSTRAP)]))
        dvals = [[delta[m, n, c] for n in range(3)] for m in range(len(graphs))]
        if all(v is not None for row in dvals for v in row):
            mean_delta = np.array([np.mean(row) for row in dvals])
            dcell = f"{spearman(np.array(symmetry, float), -mean_delta):.3f}"
        else:
            dcell = "unresolved"
        holds += lo > 0
        lines.append(f"| {rho} | {rho_s:.3f} [{lo:.3f}, {hi:.3f}] | {dcell} |")
    verdict = "holds" if holds == len(COUPLINGS) else ("holds at some couplings" if holds else "does not hold")
    lines += ["", f"**{verdict} under η**: the interval lies above 0 at {holds} of {len(COUPLINGS)} couplings.", ""]

    # 3. Synchrony and 4. an optimal coupling.
    lines += ["## 3. Strong coupling (synchrony) lowers observability; 4. some motifs have an optimal coupling", "",
              "Per motif and measured node: the coupling of lowest η, and whether η at the strongest coupling",
              "(ρ = 3) is above that lowest η beyond both intervals (3), and whether the lowest η lies strictly",
              "inside the range and below both ends beyond the intervals (4). Synchrony: the mean pairwise",
              "correlation of the three v(t) over the truth's second half at ρ = 3.", "",
              "| motif | node | best ρ | η best | η at ρ = 3 | synchrony at ρ = 3 | 3: worse at ρ = 3 | 4: interior optimum |",
              "|---|---|---|---|---|---|---|---|"]
    worse = interior = 0
    last = len(COUPLINGS) - 1
    for m in range(len(graphs)):
        for n in range(3):
            values = [eta_of[m, n, c] for c in range(len(COUPLINGS))]
            best = int(np.argmin(values))
            ci = [interval(boot[m, n, c]) for c in range(len(COUPLINGS))]
            strong = ci[last][0] > ci[best][1]
            inside = 0 < best < last and ci[best][1] < ci[0][0] and ci[best][1] < ci[last][0]
            worse += strong
            interior += inside
            lines.append(f"| M{m + 1} | {n + 1} | {COUPLINGS[best]} | {values[best]:.4f} | {values[last]:.4f} | "
                         f"{sync[m, last]:.3f} | {'yes' if strong else 'no'} | {'yes' if inside else 'no'} |")
    total = 3 * len(graphs)
    lines += ["", f"**3 {'holds' if worse > total / 2 else 'does not hold'} under η** as a rule: η is worse at the "
              f"strongest coupling than at the best one in {worse} of {total} motif–node pairs.",
              f"**4 {'holds' if interior else 'does not hold'} under η**: {interior} of {total} motif–node pairs "
              "have an interior optimal coupling.", "",
              "![η against the coupling](eta_vs_coupling.svg)", "",
              f"Time: {time.time() - started:.0f} s on this machine (a resumed run counts only what it ran).", ""]
    (out / "report.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
