"""Bad input raises ValueError with the CLI's message, in keyword terms."""

from __future__ import annotations

import re

import pytest

import netobs
from conftest import FAST, cli


def cli_message(*args: str) -> str:
    """The CLI's one-line error with its flags named as keyword arguments (`--sigma-w` → `sigma_w`)."""
    out = cli(*args, check=False)
    assert out.returncode == 2, out.stderr
    line = out.stderr.strip().removeprefix("error: ")
    return re.sub(r"--([a-z][a-z-]*)", lambda m: m.group(1).replace("-", "_"), line)


@pytest.mark.parametrize(
    ("kwargs", "flags"),
    [
        ({"particles": 0}, ["--particles", "0"]),
        ({"runs": 0}, ["--runs", "0"]),
        ({"threshold": 2.0}, ["--threshold", "2"]),
        ({"dt": -1.0}, ["--dt", "-1"]),
        ({"measure": "q"}, ["--measure", "q"]),
        ({"omega": "1,x"}, ["--omega", "1,x"]),
        ({"precision": "f16"}, None),
    ],
)
def test_same_message_as_cli(kwargs, flags) -> None:
    with pytest.raises(ValueError) as raised:
        netobs.evaluate("chain3", [1], progress=False, **{**FAST, **kwargs})
    if flags is not None:
        assert str(raised.value) == cli_message("eval", "--graph", "chain3", "--sensors", "1", *flags)


def test_bad_graph_and_sensors_as_cli() -> None:
    with pytest.raises(ValueError) as raised:
        netobs.evaluate("chian15", [1], progress=False)
    assert str(raised.value) == cli_message("eval", "--graph", "chian15", "--sensors", "1")
    with pytest.raises(ValueError, match="sensors `9`"):
        netobs.evaluate("chain3", [9], progress=False, **FAST)
    with pytest.raises(ValueError) as raised:
        netobs.rank("chain5", k=9, progress=False)
    assert str(raised.value) == cli_message("--graph", "chain5", "--k", "9")


def test_missing_settings_named_as_keywords() -> None:
    with pytest.raises(ValueError, match=r"^sensors is required \(e\.g\. sensors='1,15'\)$"):
        netobs.evaluate("chain3", progress=False)
    with pytest.raises(ValueError, match="graph is required"):
        netobs.evaluate(progress=False)
    with pytest.raises(ValueError, match=r"^k is required"):
        netobs.rank("chain3", progress=False)


def test_unknown_keyword_and_bad_type() -> None:
    with pytest.raises(TypeError, match="unexpected keyword argument 'partcles'"):
        netobs.evaluate("chain3", [1], partcles=10)
    with pytest.raises(ValueError, match="^particles: invalid type"):
        netobs.evaluate("chain3", [1], particles="many")


def test_missing_model_file() -> None:
    with pytest.raises(ValueError, match="model file `nope.toml` does not exist"):
        netobs.evaluate("chain3", [1], model="nope.toml")


def test_resume_without_journal(tmp_path) -> None:
    with pytest.raises(ValueError, match="nothing to resume"):
        netobs.evaluate("chain3", [1], resume=tmp_path, progress=False, **FAST)


def test_resume_refuses_another_graph_with_the_same_name(tmp_path) -> None:
    import networkx as nx

    netobs.evaluate(nx.path_graph(4), [0], out=tmp_path, progress=False, **FAST)
    with pytest.raises(ValueError, match="different settings: config.graph_fingerprint"):
        netobs.evaluate(nx.cycle_graph(4), [0], resume=tmp_path, progress=False, **FAST)
