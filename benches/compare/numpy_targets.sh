#!/usr/bin/env bash
# The two NumPy targets of docs/PERFORMANCE.md ("Targets", rows 7 and 8), each ratio
# from measurements side by side:
#   - the filter: `numpy_ratio.sh` at 40 runs a round (its "ours f32 … x numpy f64"
#     column; f32 is what the default precision picks here);
#   - the first command at full defaults (`sensor-search --graph chain15 --k 2`)
#     between two NumPy float64 measurements: NumPy s/run (their mean) × 10500 runs
#     (the fixed design's 105 sets × 100 runs) / the ranking's wall time.
# With a committed ranking of the first command (results/chain15-k2-f32) as the fourth
# argument, the script also checks that the ranking it timed has the same values in
# every column of that result.csv.
# Usage: benches/compare/numpy_targets.sh [rounds] [path/to/sensor-search] [python with NumPy] [results dir]
set -euo pipefail
rounds=${1:-3}
bin=${2:-target/release/sensor-search}
py=${3:-python3}
committed=${4:-}
here=$(dirname "$0")
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT

RUNS=40 PYTHON="$py" "$here/numpy_ratio.sh" "$rounds" "$bin"

per_run() { # NumPy float64 s per run
  "$py" "$here/numpy_pf.py" --runs 2 | "$py" -c 'import json,sys; print(json.load(sys.stdin)["wall_seconds"] / 2)'
}
before=$(per_run)
start=$(date +%s.%N)
"$bin" --graph chain15 --k 2 --quiet --out "$out/first"
wall=$("$py" -c "import time; print($(date +%s.%N) - $start)")
after=$(per_run)
"$py" -c "
per_run = ($before + $after) / 2
print(f'first command: {$wall:.1f} s; numpy {$before:.3f} and {$after:.3f} s per run; '
      f'{per_run * 10500 / $wall:.1f}x numpy fixed design')"
if [ -n "$committed" ]; then
  # The committed ranking's columns (a newer build may add columns after them).
  "$py" - "$out/first/result.csv" "$committed/result.csv" <<'PY'
import csv, sys
timed, committed = (list(csv.DictReader(open(path))) for path in sys.argv[1:])
columns = list(committed[0]) if committed else []
same = len(timed) == len(committed) and all(t[c] == k[c] for t, k in zip(timed, committed) for c in columns)
print(f"the ranking's {', '.join(columns[:5])}, … ({len(columns)} columns) "
      f"{'equal' if same else 'differ from'} {sys.argv[2]}")
sys.exit(0 if same else 1)
PY
fi
