#!/usr/bin/env python3
"""Replays racing (crates/search/src/racing.rs) on the runs of a --fixed-runs ranking.

Common random numbers make run r of a set the same whether racing or not, so the
journal of a fixed-runs ranking holds every run racing could ask for. This
replays racing's rounds and eliminations on it with each paired test at
racing's level alpha = (1 - confidence)/keep and at two others, and reports the
runs each would spend and whether the fixed ranking's top `keep` all keep
their full runs. With --racing it also checks the replay
against a real racing result (its per-set `runs`).

Needs SciPy (`pip install scipy`). Usage (chain15, Kuramoto, one variable per node):
  sensor-search simulate --graph chain15 --csv truth.csv
  python3 benches/compare/race_replay.py truth.csv results/chain15-k2-f32-fixed \
      --racing results/chain15-k2-f32/result.json
"""
import argparse
import csv
import json
import math
import struct
from functools import cache

from scipy.stats import t as student_t


@cache
def t_quantile(p, nu):
    """The p-quantile of Student's t with nu degrees of freedom."""
    return student_t.ppf(p, nu)


def per_run_eta(truth_csv, fixed_dir, vars_per_node):
    rows = list(csv.reader(open(truth_csv)))
    data = [[float(v) for v in r[1:]] for r in rows[1:]]  # drop the time column
    nodes = len(data[0]) // vars_per_node

    def node_value(x, i):
        part = x[i * vars_per_node:(i + 1) * vars_per_node]
        return part[0] if vars_per_node == 1 else math.sqrt(sum(p * p for p in part))

    ranges = [max(node_value(x, i) for x in data) - min(node_value(x, i) for x in data) for i in range(nodes)]
    etas = {}
    for line in open(f"{fixed_dir}/progress.jsonl"):
        block = json.loads(line)
        if "outcomes" not in block:
            continue
        runs = etas.setdefault(tuple(int(v) for v in block["set"].split(",")), {})
        for k, o in enumerate(block["outcomes"]):
            se = [struct.unpack("<d", struct.pack("<Q", b))[0] for b in o["squared_error_bits"]]
            runs[block["runs"][0] + k] = None if o["diverged"] else sum(
                math.sqrt(sum(se[i * vars_per_node:(i + 1) * vars_per_node]) / o["steps"]) / ranges[i]
                for i in range(nodes)) / nodes
    return {s: [r[k] for k in sorted(r)] for s, r in etas.items()}


def significantly_lower(better, worse, alpha):
    d = [math.log(w) - math.log(b) for b, w in zip(better, worse) if b and w and b > 0 and w > 0]
    if len(d) < 3:
        return False
    n = len(d)
    mean = sum(d) / n
    var = sum((v - mean) ** 2 for v in d) / (n - 1)
    if var == 0:
        return mean > 0
    return mean - t_quantile(1 - alpha, n - 1) * math.sqrt(var / n) > 0


def race(etas, alpha, keep, round_runs, runs):
    alive, got, done = sorted(etas), {s: 0 for s in etas}, 0
    while done < runs:
        done = min(done + round_runs, runs)
        for s in alive:
            got[s] = done
        if done < runs and len(alive) > keep:
            so_far = {s: etas[s][:done] for s in alive}
            alive = [c for c in alive
                     if sum(1 for b in alive if b != c and significantly_lower(so_far[b], so_far[c], alpha)) < keep]
    return got


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("truth_csv")
    ap.add_argument("fixed_dir")
    ap.add_argument("--racing", help="a racing result.json to check the replay against")
    ap.add_argument("--vars-per-node", type=int, default=1)
    ap.add_argument("--keep", type=int, default=10)
    ap.add_argument("--round", type=int, default=10)
    ap.add_argument("--confidence", type=float, default=0.99)
    args = ap.parse_args()
    etas = per_run_eta(args.truth_csv, args.fixed_dir, args.vars_per_node)
    runs = min(len(v) for v in etas.values())
    fixed = json.load(open(f"{args.fixed_dir}/result.json"))
    top = {tuple(s["sensors"]) for s in fixed["sets"] if s["rank"] <= args.keep}
    actual = {tuple(s["sensors"]): s["runs"] for s in json.load(open(args.racing))["sets"]} if args.racing else None
    m = len(etas)
    for label, alpha in [(f"divided by keep = {args.keep} (as implemented)", (1 - args.confidence) / args.keep),
                         ("undivided (the level before 2026-12-14)", 1 - args.confidence),
                         (f"divided by the {m} sets (Bonferroni)", (1 - args.confidence) / m)]:
        got = race(etas, alpha, args.keep, args.round, runs)
        full = {s for s, g in got.items() if g == runs}
        line = (f"alpha {alpha:.3g} {label}: {sum(got.values())} of {m * runs} runs, {len(full)} sets with all {runs}, "
                f"fixed top {args.keep} all kept: {top <= full}")
        if actual is not None and label.endswith("(as implemented)"):
            line += f"; replay {'equals' if got == actual else 'differs from'} the racing result"
        print(line)


if __name__ == "__main__":
    main()
