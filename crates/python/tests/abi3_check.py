"""The abi3 wheel on another Python version: imports, runs, and matches the CLI's eta."""

import json
import os
import subprocess
import sys

import netobs

cli = os.environ.get("SENSOR_SEARCH", "target/debug/sensor-search")
flags = ["--horizon", "5", "--particles", "40", "--runs", "6"]
result = netobs.evaluate("chain5", [1, 5], horizon=5.0, particles=40, runs=6, progress=False)
out = subprocess.run([cli, "eval", "--graph", "chain5", "--sensors", "1,5", *flags, "--json", "-", "--quiet"],
                     capture_output=True, text=True, check=True)
expected = json.loads(out.stdout)["eta"]
assert result.eta == expected, (result.eta, expected)
print(f"abi3 wheel on Python {sys.version.split()[0]}: eta {result.eta} equals the CLI's")
