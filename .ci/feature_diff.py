#!/usr/bin/env python3
"""Dependencies whose features differ between the wheel's build and the test build.

`cargo test --workspace` resolves every dependency's features over the whole
workspace and the tests' dev-dependencies; maturin builds `netobs-python` alone.
A library built with other features is another build, so any dependency listed
here (and everything above it) would be compiled a second time for CI's wheel.
crates/python/Cargo.toml asks for the workspace's features to keep the list
empty. Prints each difference and exits 1 if there is one.
"""
import collections
import subprocess
import sys


def features(args: list[str]) -> dict[str, set[str]]:
    tree = subprocess.run(
        ["cargo", "tree", "--locked", "-e", "features", "--prefix", "none", "-f", "{p}|{f}", *args],
        capture_output=True, text=True, check=True,
    ).stdout
    found: dict[str, set[str]] = collections.defaultdict(set)
    for line in tree.splitlines():
        if "|" in line:
            package, names = line.split("|", 1)
            found[package.split(" ")[0]] |= {f for f in names.replace(" (*)", "").strip().split(",") if f}
    return found


wheel = features(["-p", "netobs-python", "-e", "normal"])
tests = features(["--workspace", "-e", "normal,dev"])
differ = [
    f"{name}: the wheel adds {sorted(wheel[name] - tests.get(name, set()))}, "
    f"the test build adds {sorted(tests.get(name, set()) - wheel[name])}"
    for name in sorted(wheel)
    if wheel[name] != tests.get(name)
]
for line in differ:
    print(line)
if differ:
    print("ask for the test build's features in crates/python/Cargo.toml", file=sys.stderr)
sys.exit(1 if differ else 0)
