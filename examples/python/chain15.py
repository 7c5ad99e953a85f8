"""Rank every sensor pair of the study's 15-node Kuramoto chain from Python, then
plot eta against total path length and the per-node errors of the best pair.

    python examples/python/chain15.py [OUT_DIR]    # default examples/python/chain15

Writes ranking.csv, correlations.csv, eta_vs_path_length.png, best_set_boxplot.png
and summary.txt into OUT_DIR. Needs netobs, pandas and matplotlib.
"""

import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

import netobs  # noqa: E402

out = Path(sys.argv[1] if len(sys.argv) > 1 else Path(__file__).with_suffix(""))
out.mkdir(parents=True, exist_ok=True)

ranking = netobs.rank("chain15", k=2, progress=False)  # the study's settings: the CLI's defaults
table = ranking.table
table.to_csv(out / "ranking.csv", index=False)
ranking.correlations.to_csv(out / "correlations.csv")

fig, ax = plt.subplots(figsize=(5, 4))
ax.scatter(table["path_length"], table["eta"], s=14)
rho = ranking.correlations.loc["path_length", "spearman"]
ax.set(xlabel="total path length", ylabel="η", title=f"chain15, k = 2: Spearman ρ = {rho:.2f}")
fig.tight_layout()
fig.savefig(out / "eta_vs_path_length.png", dpi=120)

best = ranking.best
evaluation = netobs.evaluate("chain15", best, progress=False)
fig, ax = plt.subplots(figsize=(7, 4))
errors = evaluation.errors[~(evaluation.errors != evaluation.errors).any(axis=1)]  # drop diverged runs
ax.boxplot(errors, tick_labels=[str(n) for n in evaluation.labels])
ax.set(xlabel="node", ylabel="NRMSE per run", title=f"best pair {best}: η = {evaluation.eta:.4f}")
fig.tight_layout()
fig.savefig(out / "best_set_boxplot.png", dpi=120)

lines = [
    f"netobs {netobs.__version__}: chain15, k = 2, the study's settings ({ranking.config['precision']} particles)",
    f"best pair {best}: eta {evaluation.eta:.5f} (IQR [{evaluation.eta_q1:.5f}, {evaluation.eta_q3:.5f}])",
    "",
    table.head(10).to_string(index=False, columns=["rank", "sensors", "eta", "eta_q1", "eta_q3", "runs",
                                                   "path_length", "dynamical_mismatch"]),
    "",
    ranking.correlations[["n", "spearman", "spearman_lo", "spearman_hi"]].round(3).to_string(),
]
(out / "summary.txt").write_text("\n".join(lines) + "\n")
print("\n".join(lines))
