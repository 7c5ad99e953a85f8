#!/usr/bin/env bash
# Time per filter run of `sensor-search eval` (one thread) against network size,
# particle count and horizon, and the NumPy baseline on the same work.
# Usage: benches/compare/scaling.sh [path/to/sensor-search] [f64|f32]   (prints a Markdown table;
# the precision defaults to f64)
set -euo pipefail
bin=${1:-target/release/sensor-search}
precision=${2:-f64}
here=$(dirname "$0")

per_run() { # args… → seconds per run (one thread)
  "$bin" eval --quiet --threads 1 --precision "$precision" --json - "$@" |
    python3 -c 'import json,sys; d=json.load(sys.stdin); print(d["timing"]["wall_seconds"] / d["runs"])'
}

echo "| what ($precision) | N | N_p | horizon (s) | seconds per run | node-steps/s (one core) |"
echo "| --- | --- | --- | --- | --- | --- |"
row() { # label n np horizon runs
  local s
  s=$(per_run --graph "chain$2" --sensors "1,$2" --particles "$3" --horizon "$4" --runs "$5")
  python3 -c "n,p,h,s=$2,$3,$4,$s; print(f'| $1 | {n} | {p} | {h:g} | {s:.3f} | {n*p*h/0.1/s:.3g} |')"
}
for n in 15 30 60 120; do row "size" "$n" 500 500 4; done
for np in 250 500 1000 2000 4000; do row "particles" 15 "$np" 500 2; done
for h in 100 250 500 1000; do row "horizon" 15 500 "$h" 2; done

echo
echo "NumPy baseline, chain15, N_p 500, horizon 500 s, 2 runs, one core:"
python3 "$here/numpy_pf.py" --nodes 15 --particles 500 --horizon 500 --runs 2
