#!/usr/bin/env python3
"""Replays racing (crates/search/src/racing.rs) on the runs of a --fixed-runs ranking.

Common random numbers make run r of a set the same whether racing or not, so the
journal of a fixed-runs ranking holds every run racing could ask for. This
replays racing's rounds and drops on it, bit for bit: the same per-node errors,
the same Pólya-urn completions from the seed's racing stream (PCG64 keyed as
crates/dynamics/src/stream.rs keys it), the same leaders and the same test. It
reports the runs racing spends and whether the fixed ranking's top `keep` all
keep their full runs, for each round size asked for; `--paired-t` adds the
usual racing test for comparison, a paired t-test on the log of each run's mean
error over nodes (a statistic η, a mean of per-node medians, does not rank by). With --racing it checks the replay against a real racing result
(its per-set `runs`).

The fixed-runs folder needs its journal, progress.jsonl or progress.jsonl.gz
(results/chain15-k2-f32-fixed and results/chain15-k3-f32-fixed hold theirs).
Needs NumPy. Usage (chain15, Kuramoto, one variable per node):
  sensor-search simulate --graph chain15 --csv truth.csv
  python3 benches/compare/race_replay.py truth.csv results/chain15-k2-f32-fixed \
      --racing results/chain15-k2-f32/result.json
"""
import argparse
import csv
import gzip
import json
import math
import statistics
import struct
from pathlib import Path

import numpy as np

MASK64 = (1 << 64) - 1
MASK128 = (1 << 128) - 1
PCG_MULTIPLIER = 0x2360_ED05_1FC6_5DA4_4385_DF64_9FCC_F645
PURPOSE_RACING = 8
COMPLETIONS = 200


def mix64(z):
    z = (z + 0x9E3779B97F4A7C15) & MASK64
    z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & MASK64
    z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & MASK64
    return z ^ (z >> 31)


class Pcg64:
    """rand_pcg's Lcg128Xsl64 seeded as netobs_dynamics::stream::stream seeds it."""

    def __init__(self, seed, purpose, ids):
        h = mix64(seed ^ mix64(purpose))
        for i in ids:
            h = mix64(h ^ mix64((i + 0x632BE59BD9B4E019) & MASK64))
        state = (mix64(h) << 64) | mix64(h ^ 0x5555555555555555)
        selector = (mix64(h ^ 0xAAAAAAAAAAAAAAAA) << 64) | mix64(~h & MASK64)
        self.increment = ((selector << 1) | 1) & MASK128
        self.state = (state + self.increment) & MASK128
        self.step()

    def step(self):
        self.state = (self.state * PCG_MULTIPLIER + self.increment) & MASK128

    def next_u64(self):
        self.step()
        s = self.state
        rot = s >> 122
        x = ((s >> 64) ^ s) & MASK64
        return ((x >> rot) | (x << (64 - rot))) & MASK64 if rot else x


def completions(seed, had, runs):
    """COMPLETIONS x had copies of each run had, as racing.rs's Completions::draw."""
    rng = Pcg64(seed, PURPOSE_RACING, [had, runs])
    copies = np.ones((COMPLETIONS, had), dtype=np.int64)
    for b in range(COMPLETIONS):
        urn = list(range(had))
        for t in range(had, runs):
            run = urn[(rng.next_u64() * t) >> 64]
            copies[b, run] += 1
            urn.append(run)
    return copies


def per_node_errors(truth_csv, fixed_dir, vars_per_node):
    """{set: array runs x nodes of NRMSE_{i,r}, NaN for a diverged run}, and the seed."""
    rows = list(csv.reader(open(truth_csv)))
    data = np.array([[float(v) for v in r[1:]] for r in rows[1:]])  # drop the time column
    nodes = data.shape[1] // vars_per_node
    norm = data if vars_per_node == 1 else np.sqrt((data.reshape(len(data), nodes, vars_per_node) ** 2).sum(-1))
    ranges = norm.max(0) - norm.min(0)
    errors, seed = {}, None
    journal = Path(fixed_dir) / "progress.jsonl"
    lines = open(journal) if journal.exists() else gzip.open(f"{journal}.gz", "rt")
    for line in lines:
        block = json.loads(line)
        if "outcomes" not in block:
            seed = block["config"].get("seed", seed) if "config" in block else seed
            continue
        runs = errors.setdefault(tuple(int(v) for v in block["set"].split(",")), {})
        for k, o in enumerate(block["outcomes"]):
            bits = o["squared_error_bits"]
            se = np.frombuffer(struct.pack(f"<{len(bits)}Q", *bits), "<f8").reshape(nodes, vars_per_node)
            runs[block["runs"][0] + k] = (np.full(nodes, np.nan) if o["diverged"]
                                          else np.sqrt(se.sum(1) / o["steps"]) / ranges)
    return {s: np.array([r[k] for k in sorted(r)]) for s, r in errors.items()}, seed


def median_sorted(v):
    pos = 0.5 * (len(v) - 1)
    lo, hi = math.floor(pos), math.ceil(pos)
    return v[lo] + (v[hi] - v[lo]) * (pos - lo)


def plain_sum(values):
    """Left-to-right float sum, as Rust's Iterator::sum (Python 3.12's sum() compensates)."""
    total = 0.0
    for v in values:
        total += v
    return total


def judged_etas(errors, copies):
    """(η over the runs had, η over each completion) of one candidate (runs x nodes)."""
    finished = ~np.isnan(errors[:, 0])
    if not finished.any():
        return math.inf, np.full(len(copies), math.inf)
    estimate, completed = [], []
    runs = np.nonzero(finished)[0]
    for i in range(errors.shape[1]):
        order = runs[np.argsort(errors[runs, i], kind="stable")]
        values = errors[order, i]
        estimate.append(median_sorted(values))
        weights = copies[:, order]
        cum = np.cumsum(weights, axis=1)
        total = cum[:, -1]
        pos = 0.5 * (total - 1)
        lo, hi = np.floor(pos).astype(np.int64), np.ceil(pos).astype(np.int64)
        a = values[np.argmax(cum > lo[:, None], axis=1)]
        b = values[np.argmax(cum > hi[:, None], axis=1)]
        completed.append(a + (b - a) * (pos - lo))
    completed = np.array(completed)  # nodes x completions
    nodes = errors.shape[1]
    return plain_sum(estimate) / nodes, np.array([plain_sum(completed[:, j]) / nodes for j in range(len(copies))])


def beats(better, worse, z):
    d = [w - b for w, b in zip(worse.tolist(), better.tolist())]
    if any(not math.isfinite(x) for x in d):
        return all(x == math.inf for x in d)
    mean = plain_sum(d) / len(d)
    var = plain_sum((x - mean) * (x - mean) for x in d) / (len(d) - 1)
    return mean - z * math.sqrt(var) > 0


def paired_t_beats(better, worse, alpha):
    """The paired one-sided t-test on ln of the per-run mean over nodes."""
    from scipy.stats import t as student_t
    ok = ~np.isnan(better[:, 0]) & ~np.isnan(worse[:, 0])
    d = np.log(worse[ok].mean(1)) - np.log(better[ok].mean(1))
    if len(d) < 3:
        return False
    sd = d.std(ddof=1)
    return d.mean() > 0 if sd == 0 else d.mean() - student_t.ppf(1 - alpha, len(d) - 1) * sd / math.sqrt(len(d)) > 0


def race(errors, seed, keep, confidence, round_runs, runs, paired_t=False):
    sets = sorted(errors)
    alive, got, done = list(sets), {s: 0 for s in sets}, 0
    alpha = (1 - confidence) / keep
    z = statistics.NormalDist().inv_cdf(1 - alpha)
    while done < runs:
        done = min(done + round_runs, runs)
        for s in alive:
            got[s] = done
        if done >= runs or len(alive) <= keep:
            continue
        if paired_t:
            alive = [c for c in alive if sum(1 for b in alive if b != c and paired_t_beats(
                errors[b][:done], errors[c][:done], alpha)) < keep]
            continue
        copies = completions(seed, done, runs)
        judged = [judged_etas(errors[s][:done], copies) for s in alive]
        order = sorted(range(len(alive)), key=lambda a: judged[a][0])
        leaders = order[:keep]
        alive = [s for c, s in enumerate(alive)
                 if c in leaders or not all(beats(judged[b][1], judged[c][1], z) for b in leaders)]
    return got


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("truth_csv")
    ap.add_argument("fixed_dir")
    ap.add_argument("--racing", help="a racing result.json to check the replay against")
    ap.add_argument("--vars-per-node", type=int, default=1)
    ap.add_argument("--keep", type=int, default=10)
    ap.add_argument("--rounds", default="5", help="round sizes to replay, comma-separated")
    ap.add_argument("--confidence", type=float, default=0.99)
    ap.add_argument("--paired-t", action="store_true", help="also replay the paired t-test on ln per-run eta")
    args = ap.parse_args()
    errors, seed = per_node_errors(args.truth_csv, args.fixed_dir, args.vars_per_node)
    runs = min(len(v) for v in errors.values())
    fixed = json.load(open(f"{args.fixed_dir}/result.json"))
    top = [tuple(s["sensors"]) for s in fixed["sets"] if s["rank"] <= args.keep]
    actual = {tuple(s["sensors"]): s["runs"] for s in json.load(open(args.racing))["sets"]} if args.racing else None
    m = len(errors)
    rules = [(False, int(r)) for r in args.rounds.split(",")]
    if args.paired_t:
        rules += [(True, int(r)) for r in args.rounds.split(",")]
    for paired_t, round_runs in rules:
        got = race(errors, seed, args.keep, args.confidence, round_runs, runs, paired_t)
        full = {s for s, g in got.items() if g == runs}
        name = "paired t on ln per-run eta" if paired_t else "completions of eta"
        line = (f"{name}, rounds of {round_runs}: {sum(got.values())} of {m * runs} runs, "
                f"{len(full)} sets with all {runs}, fixed top {args.keep} all kept: {set(top) <= full}")
        if actual is not None and not paired_t:
            line += f"; replay {'equals' if got == actual else 'differs from'} the racing result"
        print(line, flush=True)


if __name__ == "__main__":
    main()
