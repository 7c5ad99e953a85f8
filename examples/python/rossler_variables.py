"""The study's Table for the Rössler chain (which variable to measure) at two
particle counts, beside the information bound.

    target/release/sensor-search run configs/rossler15-convergence.toml
    python examples/python/rossler_variables.py results/rossler15-convergence

RESULTS_DIR holds x/, y/ and z/: the `eval --converge` folders of sensors 1 and
15 of the 15-node y-coupled Rössler chain measuring that variable (η at 500
particles in result.json and progress.jsonl, the same runs at 2000 in
converge/progress.jsonl). This script
- rebuilds every run's per-node errors from the journals (the ranges Δx_i from
  netobs.simulate of the same truth) and checks them against result.json's η
  (to 1e-12: the journal keeps each state's squared error, summed here per node);
- writes RESULTS_DIR/report.md: η of each variable at 500 and 2000 particles with
  95 % bootstrap intervals, the paired ratio between variables at each count
  (the three parts share the truth and the runs' random streams), the bound, and
  η and the bound node by node.
Needs netobs, numpy and pandas (and study.py beside it).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
from study import eta, journal_errors, paired_ratio

import netobs

VARIABLES = ("x", "y", "z")
SET = (1, 15)
RESAMPLES = 2000


def ranges(config: dict) -> np.ndarray:
    """Δx_i: the range of the norm of node i's true state (METHOD.md §4, per-node normalisation)."""
    truth = netobs.simulate(config["graph"], dynamics="rossler", coupling=config["coupling"], couple=config["couple"],
                            horizon=config["horizon"], dt=config["dt"], seed=config["seed"])
    norms = np.sqrt((truth.to_numpy() ** 2).reshape(len(truth), -1, 3).sum(axis=2))
    return norms.max(axis=0) - norms.min(axis=0)


def interval(errors: np.ndarray, rng: np.random.Generator) -> tuple[float, float]:
    """95 % bootstrap interval of η over the runs."""
    picks = rng.integers(0, len(errors), size=(RESAMPLES, len(errors)))
    lo, hi = np.percentile([eta(errors[p]) for p in picks], [2.5, 97.5])
    return float(lo), float(hi)


def main() -> None:
    out = Path(sys.argv[1])
    documents = {v: json.loads((out / v / "result.json").read_text()) for v in VARIABLES}
    config = documents["x"]["config"]
    delta = ranges(config)
    low, high = config["particles"], documents["x"]["convergence"]["check_particles"]
    errors: dict[int, dict[str, np.ndarray]] = {low: {}, high: {}}
    for v in VARIABLES:
        errors[low][v] = journal_errors(out / v, delta)[SET]
        errors[high][v] = journal_errors(out / v / "converge", delta)[SET]
        for n, want in ((low, documents[v]["eta"]), (high, documents[v]["convergence"]["sets"][0]["eta_check"])):
            if abs(eta(errors[n][v]) - want) > 1e-12 * want:  # the node's states summed in another order
                raise SystemExit(f"{v}: η at {n} from the journal, {eta(errors[n][v])!r}, is not result.json's {want!r}")
    rng = np.random.default_rng(0)
    runs = config["runs"]

    lines = ["# Which Rössler variable to measure, at two particle counts", "",
             f"The study's Table: sensors {SET[0]} and {SET[1]} of the 15-node Rössler chain (y-coupled, ρ = "
             f"{config['coupling']}), one variable measured at both, {runs} runs, horizon {config['horizon']:g} s, "
             f"dt {config['dt']}, σ_w {config['sigma_w']}, σ_v {config['sigma_v']}, {config['precision']} particles; "
             f"η at {low} particles and, on the same runs, at {high} (`--converge`), beside the information bound "
             "(METHOD.md §14). Made by `sensor-search run configs/rossler15-convergence.toml` and "
             "`examples/python/rossler_variables.py` from the journals in this folder.", "",
             f"| measured | η@{low} [95% CI] | η@{high} [95% CI] | η@{high}/η@{low} [95% CI] | bound | "
             f"bound/η@{high} | wall time (s) |",
             "|---|---|---|---|---|---|---|"]
    for v in VARIABLES:
        d = documents[v]
        check = d["convergence"]["sets"][0]
        cells = [v]
        for n in (low, high):
            lo, hi = interval(errors[n][v], rng)
            cells.append(f"{eta(errors[n][v]):.4f} [{lo:.4f}, {hi:.4f}]")
        cells.append(f"{check['ratio']:.3f} [{check['ratio_ci'][0]:.3f}, {check['ratio_ci'][1]:.3f}]")
        cells += [f"{d['bound']:.4f}", f"{d['bound'] / eta(errors[high][v]):.2f}", f"{d['timing']['wall_seconds']:.0f}"]
        lines.append("| " + " | ".join(cells) + " |")
    lines += ["", "The wall time covers both counts (2 threads, a machine shared with other work).", "",
              "## Paired: one variable against another on the same runs", "",
              f"| ratio | @{low} [95% CI] | @{high} [95% CI] |", "|---|---|---|"]
    for a, b in (("x", "y"), ("z", "y"), ("z", "x")):
        cells = [f"η({a})/η({b})"]
        for n in (low, high):
            r, lo, hi = paired_ratio(errors[n][a], errors[n][b], rng, RESAMPLES)
            cells.append(f"{r:.3f} [{lo:.3f}, {hi:.3f}]")
        lines.append("| " + " | ".join(cells) + " |")
    lines += ["", f"{RESAMPLES} bootstrap resamples of the {runs} runs; an interval that holds 1 does not order "
              "the two.", "",
              "## Node by node", "",
              "| node | " + " | ".join(f"η_{v}@{low} | η_{v}@{high} | bound_{v}" for v in VARIABLES) + " |",
              "|---|" + "---|" * (3 * len(VARIABLES))]
    for i in range(len(delta)):
        cells = [str(i + 1)]
        for v in VARIABLES:
            cells += [f"{np.median(errors[low][v][:, i]):.3f}", f"{np.median(errors[high][v][:, i]):.3f}",
                      f"{documents[v]['bound_nodes'][i]:.3f}"]
        lines.append("| " + " | ".join(cells) + " |")
    lines += ["", "Each cell is normalised by the node's range Δx_i. Where the bound exceeds about 1 the linearised "
              "Riccati recursion (METHOD.md §14) has no information at that node beyond its prior drift, while the "
              "particle filter's error stays within the attractor: there the bound is not a lower bound on η, and "
              "bound/η above 1 says so.", ""]
    (out / "report.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
