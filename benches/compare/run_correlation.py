#!/usr/bin/env python3
"""How much common random numbers pair the runs of different sensor sets.

Racing's paired tests gain only as far as run r of one set and run r of another
err together. This reads the per-node errors of a fixed-runs ranking's journal
(as race_replay.py does) and prints the correlation over runs of
ln(mean error over nodes), averaged over all pairs of sets and over the 20 sets
of lowest η, and the mean sd of that log over runs. With `--other DIR`, a second
journal of the same sets and truth made with other filter streams, it prints
each set's correlation with itself: near 1 when the truth and measurement noise
set a run's error, near 0 when the filter's own noise does. Needs NumPy.
  sensor-search simulate --graph chain15 --csv truth.csv
  python3 benches/compare/run_correlation.py truth.csv results/chain15-k2-f32-fixed
"""
import argparse

import numpy as np

from race_replay import per_node_errors


def mean_offdiagonal(c):
    upper = np.triu_indices(len(c), 1)
    return c[upper].mean()


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("truth_csv")
    ap.add_argument("fixed_dir")
    ap.add_argument("--other", help="a journal of the same sets made with other filter streams")
    ap.add_argument("--vars-per-node", type=int, default=1)
    args = ap.parse_args()
    errors, _ = per_node_errors(args.truth_csv, args.fixed_dir, args.vars_per_node)
    sets = sorted(errors)
    runs = min(len(errors[s]) for s in sets)
    log_error = np.array([np.log(errors[s][:runs].mean(1)) for s in sets])
    eta = np.array([np.median(errors[s][:runs], 0).mean() for s in sets])
    best = np.argsort(eta)[:20]
    print(f"{len(sets)} sets, {runs} runs")
    if len(sets) > 1:
        print(f"correlation between sets of ln per-run mean error: {mean_offdiagonal(np.corrcoef(log_error)):.3f}")
        print(f"the same among the 20 lowest-eta sets: {mean_offdiagonal(np.corrcoef(log_error[best])):.3f}")
    print(f"sd over runs of ln per-run mean error: {log_error.std(1, ddof=1).mean():.3f}")
    if args.other:
        other, _ = per_node_errors(args.truth_csv, args.other, args.vars_per_node)
        for s in sorted(set(other) & set(errors)):
            n = min(len(other[s]), len(errors[s]))
            a, b = errors[s][:n], other[s][:n]
            whole = np.corrcoef(np.log(a.mean(1)), np.log(b.mean(1)))[0, 1]
            nodes = [np.corrcoef(np.log(a[:, j]), np.log(b[:, j]))[0, 1] for j in range(a.shape[1])]
            print(f"set {s}: correlation with itself under other filter streams {whole:.3f}; "
                  f"per node {' '.join(f'{c:.2f}' for c in nodes)}")


if __name__ == "__main__":
    main()
