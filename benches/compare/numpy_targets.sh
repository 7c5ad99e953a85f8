#!/usr/bin/env bash
# The two NumPy targets of docs/PERFORMANCE.md ("Targets", rows 7 and 8), each ratio
# from measurements side by side:
#   - the filter: NumPy float64 (`numpy_pf.py --runs 2`, one core) interleaved with
#     `sensor-search eval --graph chain15 --sensors 1,15 --runs 40` (both cores, the
#     default precision), in rounds; ratio of node-steps/s per round, and the median;
#   - the first command at full defaults (`sensor-search --graph chain15 --k 2`)
#     between two NumPy measurements: NumPy s/run (their mean) × 10500 runs (the fixed
#     design's 105 sets × 100 runs) / the ranking's wall time.
# Usage: benches/compare/numpy_targets.sh [rounds] [path/to/sensor-search] [python]
set -euo pipefail
rounds=${1:-3}
bin=${2:-target/release/sensor-search}
py=${3:-python3}
here=$(dirname "$0")
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT

numpy() { # → node-steps/s and s per run
  "$py" "$here/numpy_pf.py" --runs 2 |
    "$py" -c 'import json,sys; d=json.load(sys.stdin); print(d["node_steps_per_second"], d["wall_seconds"] / 2)'
}
ours() { # → node-steps/s
  "$bin" eval --graph chain15 --sensors 1,15 --runs 40 --quiet --json - |
    "$py" -c 'import json,sys; d=json.load(sys.stdin); print(15 * 500 * 5000 * d["runs"] / d["timing"]["wall_seconds"])'
}

ratios=()
for r in $(seq "$rounds"); do
  read -r n _ <<<"$(numpy)"
  o=$(ours)
  ratio=$("$py" -c "print(f'{$o / $n:.1f}')")
  ratios+=("$ratio")
  echo "round $r: numpy float64 $n node-steps/s, sensor-search $o: ${ratio}x"
done
echo "filter: median ${ratios[*]} -> $(printf '%s\n' "${ratios[@]}" | "$py" -c 'import statistics,sys; print(statistics.median(map(float, sys.stdin)))')x"

read -r _ before <<<"$(numpy)"
start=$(date +%s.%N)
"$bin" --graph chain15 --k 2 --quiet --json "$out/first.json"
wall=$("$py" -c "import time; print($(date +%s.%N) - $start)")
read -r _ after <<<"$(numpy)"
"$py" -c "
per_run = ($before + $after) / 2
print(f'first command: {$wall:.1f} s; numpy {$before:.3f} and {$after:.3f} s per run; '
      f'{per_run * 10500 / $wall:.1f}x numpy fixed design')"
