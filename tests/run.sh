#!/usr/bin/env bash
# The README's test command (`bash tests/run.sh`), on a fresh machine:
#   1. format and clippy, then every Rust test (`cargo test --workspace --locked`);
#   2. the Python package: a fresh venv in target/python, the package built as an
#      abi3 wheel and installed with its test extras from the package registry,
#      its type hints checked (mypy --strict, stubtest for the native part), then
#      `pytest crates/python/tests`, which compares Python with the CLI binary
#      step 1 built, bit for bit;
#   3. the same wheel imported and run on a second CPython, if one is installed;
#   4. only when NETOBS_SLURM_SMOKE=1 and as root (CI's .ci/run asks for it):
#      the Slurm smoke test, which installs Debian's slurm-wlm and munge and
#      starts their daemons. Nothing else here installs system packages.
# Needs the Rust toolchain (cargo, rustfmt, clippy), a python3 with venv, and
# the package registries.
set -euo pipefail
cd "$(dirname "$0")/.."

rustup component add rustfmt clippy >/dev/null 2>&1 || true

echo "== format"
cargo fmt --all -- --check
echo "== clippy"
cargo clippy --workspace --all-targets --locked -- -D warnings
echo "== rust tests"
cargo test --workspace --locked

echo "== python package"
PYTHON=${PYTHON:-python3}
VENV=target/python/venv
rm -rf target/python
"$PYTHON" -m venv "$VENV"
"$VENV/bin/python" -m pip install --quiet --upgrade pip
start=$(date +%s)
"$VENV/bin/python" -m pip wheel --quiet --no-deps --wheel-dir target/python/wheels ./crates/python
wheel=$(ls target/python/wheels/netobs-*.whl)
"$VENV/bin/python" -m pip install --quiet "$wheel[test]"
echo "built and installed $(basename "$wheel") in $(( $(date +%s) - start )) s"
echo "== python types"
"$VENV/bin/python" -m mypy --strict --ignore-missing-imports crates/python/python/netobs
"$VENV/bin/python" -m mypy.stubtest netobs._netobs
echo "== python tests"
SENSOR_SEARCH=${SENSOR_SEARCH:-target/debug/sensor-search} "$VENV/bin/python" -m pytest crates/python/tests -q -rs

# abi3: the wheel built above, on another CPython (≥ 3.10) than the one that built it.
built=$("$VENV/bin/python" -c 'import sys; print(sys.version_info[:2])')
for other in python3.13 python3.12 python3.10 "$HOME"/.pyenv/versions/3.1[0-9]*/bin/python3; do
    version=$("$other" -c 'import sys; assert sys.version_info >= (3, 10); print(sys.version_info[:2])' 2>/dev/null) || continue
    [ "$version" != "$built" ] || continue
    echo "== abi3 wheel on $other"
    "$other" -m venv target/python/abi3
    target/python/abi3/bin/python -m pip install --quiet "$wheel"
    SENSOR_SEARCH=${SENSOR_SEARCH:-target/debug/sensor-search} target/python/abi3/bin/python crates/python/tests/abi3_check.py
    break
done

if [ "${NETOBS_SLURM_SMOKE:-0}" = 1 ] && [ "$(id -u)" = 0 ]; then
    echo "== slurm smoke"
    # The binary the tests just built (no second, release build).
    SENSOR_SEARCH=target/debug/sensor-search bash tests/slurm/smoke.sh
else
    echo "== slurm smoke: skipped (needs NETOBS_SLURM_SMOKE=1 and root)"
fi
