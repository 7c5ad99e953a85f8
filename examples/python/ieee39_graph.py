"""The IEEE 39-bus (New England) system as a GraphML file for configs/models/swing.toml.

    pip install pypower numpy scipy
    python examples/python/ieee39_graph.py results/ieee39/ieee39.graphml

Source: pypower's `case39` (MATPOWER's case file of the New England system:
T. Athay, R. Podmore and S. Virmani, IEEE Trans. PAS-98, 573 (1979)), solved by
pypower's AC power flow (`runpf`, Newton's method) for the operating point: each
bus's voltage |V_i| and the machines' active power.

The GraphML (METHOD.md §13) has one undirected edge per pair of buses that a line or
transformer joins, its `weight` the coupling K_ij = |V_i||V_j| B_ij of the
structure-preserving swing model (B_ij the susceptance of the admittance matrix's
off-diagonal entry i, j, from pypower's `makeYbus`; the line conductances, about
1 % of the admittance, are left out, so the model is lossless). Node attributes:
- `power`: P_i = generation − load at bus i from the power flow (p.u. on 100 MVA),
  with the lines' losses (0.44 p.u.) taken from the slack machine at bus 39, so
  that Σ P_i = 0 and the lossless grid has a fixed point;
- `inertia`: M_i = 2 H_i / ω_R (ω_R = 2π · 60 rad/s), with the ten machines'
  inertia constants H (s, on 100 MVA) of Athay et al. as tabulated by M. A. Pai,
  Energy Function Analysis for Power System Stability (Kluwer, 1989), and every
  other bus a synchronous motor (Nishikawa & Motter, New J. Phys. 17, 015012,
  2015) with the smallest machine's H, 24.3 s: this library's choice, which keeps
  the grid's fastest electromechanical mode near 80 rad/s;
- `damping`: D_i = γ M_i with a uniform decay rate γ = 10 s⁻¹ of a bus's
  frequency deviation, this library's choice: the explicit Euler step of the
  filter's model at dt = 1 ms is stable for a mode of frequency ω while
  dt ω² < γ, which holds for the fastest mode (dt ω² ≈ 6.5);
- `theta0`: that fixed point's angle θ_i (rad, bus 39 at 0), the solution of
  P_i = Σ_j K_ij sin(θ_i − θ_j) nearest the AC power flow's angles (scipy's
  `root`), for the synchronisation check.
Buses are in the case's order (1 … 39); generators sit at buses 30–39. Numbers are
written to 12 significant digits, so the file is the same byte for byte on every
run.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

#: Inertia constants H (s, 100 MVA base) of the New England machines by bus
#: (Athay et al. 1979, as in Pai 1989); bus 39 is the aggregated New York system.
MACHINE_H = {30: 42.0, 31: 30.3, 32: 35.8, 33: 28.6, 34: 26.0, 35: 34.8, 36: 26.4, 37: 24.3, 38: 34.5, 39: 500.0}
#: H of every bus without a machine: the smallest machine's.
MOTOR_H = min(MACHINE_H.values())
#: γ = D_i / M_i (1/s).
DECAY = 10.0
OMEGA_R = 2 * np.pi * 60


def operating_point() -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """|V|, θ (rad), P (generation − load, p.u.) and B (the admittance matrix's
    imaginary part) at the AC power flow."""
    from pypower.api import case39, ppoption, runpf
    from pypower.ext2int import ext2int
    from pypower.makeYbus import makeYbus

    result, converged = runpf(case39(), ppoption(VERBOSE=0, OUT_ALL=0))
    if not converged:
        raise SystemExit("pypower's power flow of case39 did not converge")
    internal = ext2int(result)
    bus, base = internal["bus"], internal["baseMVA"]
    ybus, _, _ = makeYbus(base, bus, internal["branch"])
    power = -bus[:, 2] / base
    for gen in internal["gen"]:
        power[int(gen[0])] += gen[1] / base
    return bus[:, 7], np.deg2rad(bus[:, 8]), power, ybus.imag.toarray()


def lossless_angles(k: np.ndarray, power: np.ndarray, start: np.ndarray) -> np.ndarray:
    """θ with P_i = Σ_j K_ij sin(θ_i − θ_j), the last bus at 0, from `start`."""
    from scipy.optimize import root

    def mismatch(free: np.ndarray) -> np.ndarray:
        theta = np.append(free, 0.0)
        return ((k * np.sin(theta[:, None] - theta[None, :])).sum(axis=1) - power)[:-1]

    solution = root(mismatch, start[:-1] - start[-1], method="hybr", options={"xtol": 1e-13})
    if not solution.success or np.abs(mismatch(solution.x)).max() > 1e-9:
        raise SystemExit(f"the lossless power flow did not converge: {solution.message}")
    return np.append(solution.x, 0.0)


def number(v: float) -> str:
    return f"{v + 0.0:.12g}"


def graphml(voltage: np.ndarray, ac_theta: np.ndarray, power: np.ndarray, b: np.ndarray) -> str:
    n = len(ac_theta)
    k = np.where(~np.eye(n, dtype=bool), np.outer(voltage, voltage) * b, 0.0)
    power = power.copy()
    power[-1] -= power.sum()
    theta = lossless_angles(k, power, ac_theta)
    h = np.array([MACHINE_H.get(i + 1, MOTOR_H) for i in range(n)])
    inertia = 2 * h / OMEGA_R
    lines = [
        '<?xml version="1.0" encoding="utf-8"?>',
        "<!-- The IEEE 39-bus New England system (pypower case39, Athay et al. 1979) at its AC power flow;",
        "     made by examples/python/ieee39_graph.py. weight: K_ij = |V_i||V_j| B_ij (p.u.); power: the",
        "     injection, losses from bus 39 (p.u.); inertia: 2H/omega_R; damping: 10 inertia; theta0: the",
     "     lossless fixed point's angle (rad). -->",
        '<graphml xmlns="http://graphml.graphdrawing.org/xmlns">',
        '  <key id="w" for="edge" attr.name="weight" attr.type="double"/>',
        '  <key id="p" for="node" attr.name="power" attr.type="double"/>',
        '  <key id="m" for="node" attr.name="inertia" attr.type="double"/>',
        '  <key id="d" for="node" attr.name="damping" attr.type="double"/>',
        '  <key id="t" for="node" attr.name="theta0" attr.type="double"/>',
        '  <graph id="ieee39" edgedefault="undirected">',
    ]
    for i in range(n):
        lines.append(
            f'    <node id="{i + 1}"><data key="p">{number(power[i])}</data><data key="m">{number(inertia[i])}</data>'
            f'<data key="d">{number(DECAY * inertia[i])}</data><data key="t">{number(theta[i])}</data></node>'
        )
    for i in range(n):
        for j in range(i + 1, n):
            if k[i, j] != 0:
                lines.append(f'    <edge source="{i + 1}" target="{j + 1}"><data key="w">{number(k[i, j])}</data></edge>')
    lines += ["  </graph>", "</graphml>", ""]
    return "\n".join(lines)


def main() -> None:
    voltage, theta, power, b = operating_point()
    out = Path(sys.argv[1] if len(sys.argv) > 1 else "ieee39.graphml")
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(graphml(voltage, theta, power, b))
    lines = int((np.triu(b, 1) != 0).sum())
    print(f"{out}: {len(theta)} buses, {lines} lines and transformers")


if __name__ == "__main__":
    main()
