#!/usr/bin/env python3
"""How well two rankings of the same sets agree: Spearman's rho between their eta,
with a bootstrap 95% interval over the sets, and the best sets of each.

Made to set the ensemble Kalman filter's ranking beside the particle filter's
(docs/FILTERS.md). Needs numpy. Usage:
  python3 benches/compare/filters_agree.py results/chain15-k2-f32-fixed/result.json \\
      results/chain15-k2-enkf/result.json [--top 10] [--bootstrap 10000] [--seed 0]
"""
import argparse
import json

import numpy as np


def etas(path):
    """eta per set, keyed by its sensors, from a rank result.json."""
    with open(path) as f:
        document = json.load(f)
    return {tuple(s["sensors"]): s["eta"] for s in document["sets"] if s["eta"] is not None}, document


def ranks(values):
    """Average ranks (ties share their mean rank), 1-based."""
    order = np.argsort(values, kind="stable")
    ranked = np.empty(len(values))
    ranked[order] = np.arange(1, len(values) + 1)
    for v in np.unique(values):
        tied = values == v
        ranked[tied] = ranked[tied].mean()
    return ranked


def spearman(a, b):
    return float(np.corrcoef(ranks(a), ranks(b))[0, 1])


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("first")
    parser.add_argument("second")
    parser.add_argument("--top", type=int, default=10)
    parser.add_argument("--bootstrap", type=int, default=10000)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    first, first_doc = etas(args.first)
    second, second_doc = etas(args.second)
    common = sorted(set(first) & set(second))
    a = np.array([first[s] for s in common])
    b = np.array([second[s] for s in common])
    rho = spearman(a, b)
    rng = np.random.default_rng(args.seed)
    draws = [spearman(a[i], b[i]) for i in (rng.integers(0, len(common), len(common)) for _ in range(args.bootstrap))]
    lo, hi = np.quantile(draws, [0.025, 0.975])
    name = lambda d: f"{d['config'].get('filter', 'pf')} ({d['config']['particles']}, {d['config']['runs']} runs)"
    print(f"{len(common)} sets: Spearman rho {rho:.3f} [95% CI {lo:.3f}, {hi:.3f}] "
          f"between {name(first_doc)} and {name(second_doc)}")
    best_first = sorted(common, key=lambda s: first[s])[: args.top]
    best_second = sorted(common, key=lambda s: second[s])[: args.top]
    print(f"top {args.top} in common: {len(set(best_first) & set(best_second))}")
    print(f"{'rank':>4}  {'first':<10} {'eta':>9}  {'second':<10} {'eta':>9}")
    for i, (x, y) in enumerate(zip(best_first, best_second), 1):
        fmt = lambda s: ",".join(map(str, s))
        print(f"{i:>4}  {fmt(x):<10} {first[x]:9.5f}  {fmt(y):<10} {second[y]:9.5f}")
    for label, table, other in (("first", first, second), ("second", second, first)):
        best = min(common, key=lambda s: table[s])
        place = sorted(common, key=lambda s: other[s]).index(best) + 1
        print(f"the {label} ranking's best set {','.join(map(str, best))} is number {place} of the other")


if __name__ == "__main__":
    main()
