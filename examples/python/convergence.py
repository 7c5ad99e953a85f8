"""η against the particle count on the study's chain15, k = 2 (METHOD.md §14), and the
information bound beside it.

    python examples/python/convergence.py RESULTS_DIR [--check-runs R]

RESULTS_DIR holds the rankings `np500/`, `np2000/` and `np8000/`, the `--out`
folders of `sensor-search --graph chain15 --k 2 --particles N` (racing at its
defaults, keep 10, confidence 0.99; the 500 one with `--converge`, which runs its
best ten again at 2000 particles on the same runs, journalled in `converge/`):
`sensor-search run configs/chain15-convergence.toml` makes them (`np8000/` may be
missing). This script then
- reads every set's per-run errors from the rankings' journals (progress.jsonl and
  converge/progress.jsonl);
- ranks the reference ten: the 8000 ranking's best ten if it ran, else the 2000
  ranking's best ten ordered by their η at 8000 on the first 20 runs;
- runs, with netobs, what a journal lacks of the sets it compares (the reference
  ten and the study's Fig. 6 pair {4,10}, {4,12}) on the same runs (common random
  numbers), journalled in RESULTS_DIR/np{N}-sets/ and resumable (the committed
  journals are gzipped; the script reads them as they are);
- runs the best three of the reference ten and the Fig. 6 pair at 32000
  particles, the first R runs (default 10; 0 leaves 32000 out;
  RESULTS_DIR/np32000-sets/);
- writes RESULTS_DIR/report.md and convergence.csv: Spearman ρ and the top-10
  overlap of the rankings, each reference set's paired ratio η(set)/η(best) at
  every particle count with its 95 % paired bootstrap interval, the Fig. 6 pair at
  every count, and ρ of each ranking with the bound's.
Needs netobs and numpy (and study.py beside it).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
from study import eta, journal_errors, paired_ratio, spearman

import netobs

COUNTS = [500, 2000, 8000]
CHECK = 32000
# Runs of the sets this script evaluates at 8000 (without the 8000 ranking).
REFERENCE_RUNS = 20
RUNS = 100
PAIR = ((4, 10), (4, 12))


def name(key: tuple[int, ...]) -> str:
    return "{" + ",".join(map(str, key)) + "}"


def ranges() -> np.ndarray:
    """Δx_i of chain15's truth (the ranges η is normalised by)."""
    states = netobs.simulate("chain15").to_numpy()
    return states.max(axis=0) - states.min(axis=0)


def evaluated(key: tuple[int, ...], particles: int, runs: int, out: Path, delta: np.ndarray) -> np.ndarray:
    """The set's first `runs` runs at `particles`: from its journal (plain, or gzipped as committed) when
    that has them all, else evaluated (journalled, resumable)."""
    folder = out / f"np{particles}-sets" / "-".join(map(str, key))
    if (folder / "progress.jsonl").exists() or (folder / "progress.jsonl.gz").exists():
        have = journal_errors(folder, delta).get(key)
        if have is not None and len(have) >= runs:
            return have[:runs]
    folder.mkdir(parents=True, exist_ok=True)
    resume = folder if (folder / "progress.jsonl").exists() else None
    result = netobs.evaluate("chain15", list(key), particles=particles, runs=runs, progress=False,
                             out=None if resume else folder, resume=resume)
    return result.errors


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("results", type=Path)
    parser.add_argument("--check-runs", type=int, default=10, help="runs at 32000 particles (0: none)")
    args = parser.parse_args()
    out, check_runs = args.results, args.check_runs
    delta = ranges()
    ranked = [n for n in COUNTS if (out / f"np{n}" / "result.json").exists()]
    documents = {n: json.loads((out / f"np{n}" / "result.json").read_text()) for n in ranked}
    # Every set's runs at every count a journal holds: the rankings' own, then their checks at 4 N.
    known: dict[int, dict[tuple[int, ...], np.ndarray]] = {n: {} for n in COUNTS + [CHECK]}
    for n in ranked:
        for key, e in journal_errors(out / f"np{n}", delta).items():
            known[n][key] = e
        if (out / f"np{n}" / "converge").exists():
            for key, e in journal_errors(out / f"np{n}" / "converge", delta).items():
                known[4 * n].setdefault(key, e)

    def errors_at(key: tuple[int, ...], n: int, runs: int = RUNS) -> np.ndarray:
        have = known[n].get(key)
        if have is None or len(have) < runs:
            have = known[n][key] = evaluated(key, n, runs, out, delta)
        return have[:runs]

    order = {n: [tuple(s["sensors"]) for s in documents[n]["sets"]] for n in ranked}
    etas = {n: {tuple(s["sensors"]): s["eta"] for s in documents[n]["sets"]} for n in ranked}
    bound = netobs.rank("chain15", k=2, score="bound", progress=False)
    bounds = {tuple(s["sensors"]): s["bound"] for s in bound.sets}
    top = ranked[-1]
    if top == 8000:
        reference = order[8000][:10]
        how = "the 8000 ranking's best ten"
    else:
        checked = order[top][:10]
        reference = sorted(checked, key=lambda key: eta(errors_at(key, 4 * top, REFERENCE_RUNS)))
        how = (f"the {top} ranking's best ten ordered by their η at {4 * top} particles on the first "
               f"{REFERENCE_RUNS} runs")
    best = reference[0]
    compared = list(dict.fromkeys(reference + list(PAIR)))
    counts = COUNTS + ([CHECK] if check_runs else [])
    rng = np.random.default_rng(0)

    lines = ["# η against the particle count: chain15, k = 2", ""]
    lines += [
        "The study's first command (`sensor-search --graph chain15 --k 2`: racing, keep 10, confidence 0.99, 100 runs,",
        f"f32 particles by `auto`) ranked at N_p = {', '.join(map(str, ranked))} with the particle-count check (`--converge`:",
        "the best ten again at 4 N_p on the same runs), the best sets also at 32000, beside the information bound",
        "(METHOD.md §14, no particles). Made by `examples/python/convergence.py` from the rankings in this folder.",
        "",
        "## The rankings",
        "",
        f"| N_p | runs spent | wall time (s) | best set | ρ with the {top} ranking | top 10 shared with {top} "
        "| ρ with the bound |",
        "|---|---|---|---|---|---|---|",
    ]
    all_sets = order[ranked[0]]
    for n in ranked:
        doc = documents[n]
        runs = sum(s["runs"] for s in doc["sets"])
        check = doc.get("convergence")
        spent = f"{runs} + {check['runs'] * len(check['sets'])} at {4 * n}" if check else f"{runs}"
        rho = spearman([etas[n][s] for s in all_sets], [etas[top][s] for s in all_sets])
        shared = len(set(order[n][:10]) & set(order[top][:10]))
        rho_bound = spearman([etas[n][s] for s in all_sets], [bounds[s] for s in all_sets])
        lines.append(f"| {n} | {spent} | {doc['timing']['wall_seconds']:.0f} | {name(order[n][0])} | "
                     f"{rho:.3f} | {shared} of 10 | {rho_bound:.3f} |")
    lines += [
        "",
        f"ρ is Spearman's over all {len(all_sets)} sets, each with the η its ranking reports (a set racing dropped",
        "early has η over fewer runs); the wall time includes the check. The bound's own ranking takes under a second",
        f"(`sensor-search --graph chain15 --k 2 --score bound`); its best set is {name(tuple(bound.best))}.",
        "",
        "## The check of each ranking's best ten at 4 N_p",
        "",
        "| N_p → 4 N_p | ρ of the ten | η(4 N_p)/η(N_p), range | best at N_p → at 4 N_p | verdict |",
        "|---|---|---|---|---|",
    ]
    for n in ranked:
        check = documents[n].get("convergence")
        if not check:
            continue
        ratios = [s["ratio"] for s in check["sets"] if s["ratio"] is not None]
        first = next(tuple(s["sensors"]) for s in check["sets"] if s["order"] == 1)
        after = next(tuple(s["sensors"]) for s in check["sets"] if s["order_check"] == 1)
        lines.append(f"| {n} → {4 * n} | {check['spearman']:.3f} | {min(ratios):.3f} – {max(ratios):.3f} | "
                     f"{name(first)} → {name(after)} | {check['verdict']} |")
    lines.append("")

    runs_at = {500: RUNS, 2000: RUNS, 8000: RUNS if 8000 in ranked else REFERENCE_RUNS}
    errors = {n: {key: errors_at(key, n, runs_at[n]) for key in compared} for n in COUNTS}
    if check_runs:
        errors[CHECK] = {key: errors_at(key, CHECK, check_runs) for key in dict.fromkeys(reference[:3] + list(PAIR))}

    header = "| set | bound | " + " | ".join(f"η@{n}" for n in counts) + " | " + " | ".join(
        f"ratio to {name(best)} @{n} [95% CI]" for n in counts) + " |"
    lines += [f"## The reference ten ({how}) at every particle count", "", header,
              "|" + "---|" * (2 + 2 * len(counts))]
    rows = []
    for key in compared:
        cells = [name(key), f"{bounds[key]:.5f}"]
        ratios = []
        for n in counts:
            e = errors[n].get(key)
            cells.append(f"{eta(e):.5f}" if e is not None else "")
        for n in counts:
            e, b = errors[n].get(key), errors[n].get(best)
            if e is None or b is None:
                ratios.append("")
                continue
            r, lo, hi = paired_ratio(e, b, rng)
            ratios.append(f"{r:.3f} [{lo:.3f}, {hi:.3f}]")
            rows.append({"sensors": key, "particles": n, "runs": min(len(e), len(b)), "eta": eta(e),
                         "bound": bounds[key], "ratio_to_best": r, "ratio_ci_lo": lo, "ratio_ci_hi": hi})
        lines.append("| " + " | ".join(cells + ratios) + " |")
    ten = list(compared)
    at_check = f" and {check_runs} at {CHECK}" if check_runs else ""
    lines += ["", f"Runs: {runs_at[500]} at 500, {runs_at[2000]} at 2000, the first {runs_at[8000]} at 8000{at_check};"
              " the ratios are paired",
              "over the runs both sets had (common random numbers), 2000 bootstrap resamples of the runs.", "",
              "ρ of these sets' η with the bound: " + ", ".join(
                  f"{spearman([eta(errors[n][s]) for s in ten], [bounds[s] for s in ten]):.3f} at {n}"
                  for n in COUNTS) + ".", ""]

    lines += ["## The study's Fig. 6 pair: {4,10} against {4,12}", "",
              "| N_p | runs | η{4,10} | η{4,12} | η{4,10}/η{4,12} [95% CI] |", "|---|---|---|---|---|"]
    for n in counts:
        a, b = errors[n][PAIR[0]], errors[n][PAIR[1]]
        r, lo, hi = paired_ratio(a, b, rng)
        lines.append(f"| {n} | {min(len(a), len(b))} | {eta(a):.5f} | {eta(b):.5f} | {r:.3f} [{lo:.3f}, {hi:.3f}] |")
    r = bounds[PAIR[0]] / bounds[PAIR[1]]
    lines += [f"| bound | | {bounds[PAIR[0]]:.5f} | {bounds[PAIR[1]]:.5f} | {r:.3f} |", ""]

    (out / "report.md").write_text("\n".join(lines) + "\n")
    with open(out / "convergence.csv", "w") as f:
        f.write("sensors,particles,runs,eta,bound,ratio_to_best,ratio_ci_lo,ratio_ci_hi\n")
        for row in rows:
            f.write(f"{' '.join(map(str, row['sensors']))},{row['particles']},{row['runs']},{row['eta']!r},"
                    f"{row['bound']!r},{row['ratio_to_best']!r},{row['ratio_ci_lo']!r},{row['ratio_ci_hi']!r}\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
