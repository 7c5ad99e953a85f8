#!/usr/bin/env bash
# Target 1 of docs/PERFORMANCE.md: sensor-search's filter throughput against the
# NumPy filter on the same work (Kuramoto chain15, N_p 500, sensors {1,15},
# horizon 500 s), in interleaved rounds so that both sides of every ratio see the
# same host load. Each round runs NumPy float64 and float32 (2 runs each), then
# sensor-search in f64 and f32 on both cores (RUNS runs each, 20 unless set).
# Usage: [RUNS=N] [PYTHON=python-with-numpy] benches/compare/numpy_ratio.sh [rounds] [path/to/sensor-search]
# Prints one line per round and the medians, in node-steps per second
# (nodes × particles × time steps × runs).
set -euo pipefail
rounds=${1:-5}
bin=${2:-target/release/sensor-search}
here=$(dirname "$0")
runs=${RUNS:-20}
py=${PYTHON:-python3}

numpy() { # dtype → node-steps/s
  "$py" "$here/numpy_pf.py" --runs 2 --dtype "$1" |
    "$py" -c 'import json,sys; print(json.load(sys.stdin)["node_steps_per_second"])'
}
ours() { # precision → node-steps/s
  "$bin" eval --graph chain15 --sensors 1,15 --runs "$runs" --horizon 500 --precision "$1" --quiet --json - |
    "$py" -c 'import json,sys; d=json.load(sys.stdin); print(15 * 500 * 5000 * d["runs"] / d["timing"]["wall_seconds"])'
}

rows=()
for r in $(seq "$rounds"); do
  row="$(numpy float64) $(numpy float32) $(ours f64) $(ours f32)"
  rows+=("$row")
  python3 -c "
n64, n32, f64, f32 = map(float, '$row'.split())
print(f'round $r: numpy f64 {n64:.3g}, numpy f32 {n32:.3g}, ours f64 {f64:.3g} ({f64 / n64:.1f}x), ours f32 {f32:.3g} ({f32 / n64:.1f}x numpy f64, {f32 / n32:.1f}x numpy f32)')"
done
printf '%s\n' "${rows[@]}" | python3 -c '
import statistics, sys
rounds = [list(map(float, line.split())) for line in sys.stdin]
med = lambda xs: statistics.median(xs)
n64, n32, f64, f32 = (med([r[i] for r in rounds]) for i in range(4))
print(f"median of {len(rounds)} rounds: numpy f64 {n64:.3g}, numpy f32 {n32:.3g}, ours f64 {f64:.3g}, ours f32 {f32:.3g}")
print(f"median per-round ratio: f64/numpy f64 {med([r[2] / r[0] for r in rounds]):.1f}x, "
      f"f32/numpy f64 {med([r[3] / r[0] for r in rounds]):.1f}x, f32/numpy f32 {med([r[3] / r[1] for r in rounds]):.1f}x")
'
