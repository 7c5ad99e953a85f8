"""What the study scripts share: η from per-run errors (and from journals), paired
ratios, Spearman's ρ, resumable netobs calls and η-against-k paths.

A path is one way of choosing k sensors for k = 1, 2, …: a list of steps
(label added, η of the first k, its lower and upper quartile over runs).
"""

from __future__ import annotations

import gzip
import json
import struct
from pathlib import Path
from typing import Any, Callable

import matplotlib
import numpy as np

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

Step = tuple[str, float, float, float]


def eta(errors: np.ndarray) -> float:
    """η of a runs × nodes NRMSE matrix: mean over nodes of the median over runs (diverged runs left out)."""
    kept = errors[~np.isnan(errors).any(axis=1)]
    return float(np.median(kept, axis=0).mean())


def journal_errors(folder: Path, delta: np.ndarray) -> dict[tuple[int, ...], np.ndarray]:
    """NRMSE_{i,r} (runs x nodes) of every set in a ranking's journal, runs in order: each run's squared
    errors summed over time per state, summed over each node's states, over the steps, normalised by Δx_i."""
    path = folder / "progress.jsonl"
    lines = open(path) if path.exists() else gzip.open(f"{path}.gz", "rt")
    blocks: dict[tuple[int, ...], dict[int, np.ndarray]] = {}
    with lines:
        for line in lines:
            record = json.loads(line)
            if "set" not in record:
                continue
            key = tuple(int(v) for v in record["set"].split(","))
            start = record["runs"][0]
            for r, outcome in enumerate(record["outcomes"]):
                bits = outcome["squared_error_bits"]
                se = np.frombuffer(struct.pack(f"<{len(bits)}Q", *bits), "<f8")
                nrmse = np.sqrt(se.reshape(len(delta), -1).sum(axis=1) / outcome["steps"]) / delta
                if outcome["diverged"]:
                    nrmse = np.full_like(nrmse, np.nan)
                blocks.setdefault(key, {})[start + r] = nrmse
    return {key: np.array([runs[r] for r in sorted(runs)]) for key, runs in blocks.items()}


def paired_ratio(a: np.ndarray, b: np.ndarray, rng: np.random.Generator, resamples: int = 2000,
                 ) -> tuple[float, float, float]:
    """η(a)/η(b) over the runs both had, with its 95 % paired bootstrap interval (`resamples` of the runs)."""
    m = min(len(a), len(b))
    a, b = a[:m], b[:m]
    picks = rng.integers(0, m, size=(resamples, m))
    ratios = [eta(a[p]) / eta(b[p]) for p in picks]
    lo, hi = np.percentile(ratios, [2.5, 97.5])
    return eta(a) / eta(b), float(lo), float(hi)


def spearman(x: Any, y: Any) -> float:
    """Spearman's ρ (no ties expected)."""
    rx, ry = np.argsort(np.argsort(x)), np.argsort(np.argsort(y))
    return float(np.corrcoef(rx, ry)[0, 1])


def journalled(call: Callable[..., Any], folder: Path, *args: Any, **kwargs: Any) -> Any:
    """`call(*args, out=folder)`, or its resume where the folder has a journal."""
    folder.mkdir(parents=True, exist_ok=True)
    if (folder / "progress.jsonl").exists():
        return call(*args, resume=folder, progress=False, **kwargs)
    return call(*args, out=folder, progress=False, **kwargs)


def greedy_steps(search: Any) -> list[Step]:
    """The path of a netobs greedy search."""
    return [(row.added, row.eta, row.eta_q1, row.eta_q3) for row in search.steps.itertuples()]


def write_csv(paths: dict[str, list[Step]], file: Path) -> None:
    with open(file, "w") as f:
        f.write("path,k,sensors,eta,eta_q1,eta_q3\n")
        for name, rows in paths.items():
            for k, (_, eta, q1, q3) in enumerate(rows, start=1):
                sensors = " ".join(r[0] for r in rows[:k])
                f.write(f"{name},{k},{sensors},{eta!r},{q1!r},{q3!r}\n")


def table(paths: dict[str, list[Step]], k_max: int) -> list[str]:
    """Markdown rows: η of each path's first k sensors and the one it added."""
    lines = ["| k | " + " | ".join(paths) + " |", "|---|" + "---|" * len(paths)]
    for k in range(1, k_max + 1):
        cells = [f"{rows[k - 1][1]:.5f} (+{rows[k - 1][0]})" if k <= len(rows) else "" for rows in paths.values()]
        lines.append(f"| {k} | " + " | ".join(cells) + " |")
    return lines


def plot(paths: dict[str, list[Step]], file: Path, xlabel: str, title: str,
         mark: Callable[[Any], None] = lambda ax: None) -> None:
    """η against k for every path, quartiles as error bars; `mark` adds to the axes."""
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    for name, rows in paths.items():
        eta = np.array([r[1] for r in rows])
        ax.errorbar(np.arange(1, len(rows) + 1), eta, marker="o", ms=3, capsize=2, label=name,
                    yerr=[eta - [r[2] for r in rows], np.array([r[3] for r in rows]) - eta])
    mark(ax)
    ax.set_yscale("log")
    ax.set_xlabel(xlabel)
    ax.set_ylabel("η (median over runs, quartiles)")
    ax.set_title(title)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(file, metadata={"Date": None})
