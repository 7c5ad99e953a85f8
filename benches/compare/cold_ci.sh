#!/usr/bin/env bash
# The build a contributor and CI pay first (docs/PERFORMANCE.md, "The build"): a fresh
# clone of HEAD in a temporary directory, then `bash .ci/run` in it, timed, with each
# step's start and end from its log. Crates already in ~/.cargo are not downloaded
# again. Usage: benches/compare/cold_ci.sh [directory to clone into]
set -euo pipefail
dir=${1:-$(mktemp -d)/netobs}
git clone -q "$(git -C "$(dirname "$0")" rev-parse --show-toplevel)" "$dir"
cd "$dir"
echo "clone of $(git rev-parse --short HEAD) in $dir"
start=$(date +%s)
bash .ci/run 2>&1 | while IFS= read -r line; do
  case $line in
    "== "*|*"Finished "*|"built and installed"*|*" passed in "*) echo "$(( $(date +%s) - start )) s: $line" ;;
  esac
done
echo "cold .ci/run: $(( $(date +%s) - start )) s"
