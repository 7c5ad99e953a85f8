"""Shared helpers: the CLI binary the Python results are compared with, bit for bit."""

from __future__ import annotations

import json
import os
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[3]

# Small settings, so the unoptimised CLI of a test build is quick too.
FAST = {"horizon": 5.0, "particles": 40, "runs": 6}
FAST_FLAGS = ["--horizon", "5", "--particles", "40", "--runs", "6"]


def cli_path() -> Path:
    given = os.environ.get("SENSOR_SEARCH")
    path = Path(given) if given else ROOT / "target" / "debug" / "sensor-search"
    if not path.is_file():
        pytest.skip(f"no sensor-search binary at {path} (build it or set SENSOR_SEARCH)")
    return path


def cli(*args: str, check: bool = True) -> subprocess.CompletedProcess[str]:
    out = subprocess.run([str(cli_path()), *args], capture_output=True, text=True, cwd=ROOT)
    if check and out.returncode != 0:
        raise AssertionError(f"sensor-search {' '.join(args)} failed:\n{out.stderr}")
    return out


def cli_json(*args: str) -> dict:
    return json.loads(cli(*args, "--json", "-", "--quiet").stdout)


def without_timing(document: dict) -> dict:
    return {k: v for k, v in document.items() if k != "timing"}
