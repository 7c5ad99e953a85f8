#!/usr/bin/env python3
"""The bootstrap particle filter of METHOD.md §4, vectorised with NumPy only: the
baseline `sensor-search` is compared against (docs/PERFORMANCE.md).

Same algorithm and settings as the Rust filter: Kuramoto network on a chain,
RK4 truth (dt 0.1), Euler filter model with process noise σ_w, Gaussian
log-likelihood of the measured phases with σ_v, log-sum-exp normalisation,
N_eff, estimate before resampling, systematic resampling when N_eff < N_p/2,
all particles starting at the true x(0).

    python3 benches/compare/numpy_pf.py --nodes 15 --particles 500 --horizon 500 --runs 2

prints one JSON line with the wall time and node-steps per second
(node-steps = nodes × particles × time steps × runs). `--dtype float32` keeps
the particles, the field and the process noise in float32 and the weights in
float64, like `sensor-search --precision f32`.
"""
import argparse
import json
import time

import numpy as np

OMEGA = np.array([1.01552909768905, 0.964845255242351, 1.02175765727282, 1.04759202408593,
                  1.03145553401186, 1.00232118227177, 0.991525174499286, 1.02151864750354,
                  0.962676618094108, 0.974474944611283, 0.960118509058552, 1.00209740946814,
                  1.03754952446796, 1.04965678624317, 1.01596094244534])


def chain_incidence(n):
    """Edges (i, i+1) and the matrix B with dx = sin(x_j - x_i) @ B."""
    i = np.arange(n - 1)
    j = i + 1
    b = np.zeros((n - 1, n))
    b[i, i] = 1.0
    b[i, j] = -1.0
    return i, j, b


def field(x, omega, rho, i, j, b):
    """Kuramoto vector field for a batch x of shape (particles, n)."""
    return omega + rho * (np.sin(x[..., j] - x[..., i]) @ b)


def truth(x0, steps, dt, omega, rho, i, j, b):
    xs = np.empty((steps + 1, x0.size))
    x = x0.copy()
    xs[0] = x
    for k in range(steps):
        k1 = field(x, omega, rho, i, j, b)
        k2 = field(x + 0.5 * dt * k1, omega, rho, i, j, b)
        k3 = field(x + 0.5 * dt * k2, omega, rho, i, j, b)
        k4 = field(x + dt * k3, omega, rho, i, j, b)
        x = x + dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
        xs[k + 1] = x
    return xs


def filter_run(xs, sensors, particles, dt, sw, sv, omega, rho, i, j, b, rng, dtype):
    steps, n = xs.shape[0] - 1, xs.shape[1]
    p = np.tile(xs[0], (particles, 1)).astype(dtype)
    omega, b = omega.astype(dtype), b.astype(dtype)
    logw = np.zeros(particles)
    sq_err = np.zeros(n)
    inv2 = 0.5 / (sv * sv)
    for k in range(1, steps + 1):
        y = xs[k, sensors] + sv * rng.standard_normal(sensors.size)
        p = p + dt * field(p, omega, rho, i, j, b) + sw * rng.standard_normal((particles, n), dtype=dtype)
        logw -= inv2 * np.sum((y - p[:, sensors]) ** 2, axis=1)
        w = np.exp(logw - logw.max())
        w /= w.sum()
        ess = 1.0 / np.sum(w * w)
        est = w @ p
        sq_err += (xs[k] - est) ** 2
        if ess < 0.5 * particles:
            positions = (rng.random() + np.arange(particles)) / particles
            idx = np.minimum(np.searchsorted(np.cumsum(w), positions, side="right"), particles - 1)
            p = p[idx]
            logw[:] = 0.0
        else:
            logw = np.log(w)
    return sq_err


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--nodes", type=int, default=15)
    ap.add_argument("--particles", type=int, default=500)
    ap.add_argument("--horizon", type=float, default=500.0)
    ap.add_argument("--dt", type=float, default=0.1)
    ap.add_argument("--runs", type=int, default=2)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--dtype", choices=["float64", "float32"], default="float64")
    args = ap.parse_args()
    n = args.nodes
    rng = np.random.default_rng(args.seed)
    omega = OMEGA[:n] if n <= OMEGA.size else rng.normal(1.0, 0.03, n)
    i, j, b = chain_incidence(n)
    steps = int(round(args.horizon / args.dt))
    xs = truth(rng.uniform(-np.pi, np.pi, n), steps, args.dt, omega, 0.1, i, j, b)
    sensors = np.array([0, n - 1])
    start = time.perf_counter()
    for _ in range(args.runs):
        sq = filter_run(xs, sensors, args.particles, args.dt, 0.1, 0.1, omega, 0.1, i, j, b, rng, np.dtype(args.dtype))
    wall = time.perf_counter() - start
    node_steps = n * args.particles * steps * args.runs
    ranges = xs.max(axis=0) - xs.min(axis=0)
    eta = float(np.mean(np.sqrt(sq / steps) / ranges))
    print(json.dumps({"implementation": "numpy", "numpy": np.__version__, "dtype": args.dtype, "nodes": n,
                      "particles": args.particles, "steps": steps, "runs": args.runs,
                      "wall_seconds": wall, "node_steps_per_second": node_steps / wall,
                      "last_run_eta": eta}))


if __name__ == "__main__":
    main()
