"""The native half of netobs: requests as JSON in, documents as JSON and numpy arrays out."""

from collections.abc import Callable
from typing import Any

import numpy as np
import numpy.typing as npt

__all__ = [
    "__version__",
    "benchmarks",
    "defaults",
    "deltao",
    "evaluate",
    "greedy",
    "intervention",
    "merge",
    "rank",
    "save",
    "simulate",
    "structure",
    "sweep",
    "tune",
]
__version__: str

_Callback = Callable[[int, int], Any] | None

def defaults(kind: str) -> str: ...
def evaluate(
    request_json: str,
    threads: int = 0,
    journal: str | None = None,
    resume: bool = False,
    progress: _Callback = None,
) -> tuple[str, list[str], npt.NDArray[np.float64]]: ...
def rank(
    request_json: str,
    threads: int = 0,
    journal: str | None = None,
    resume: bool = False,
    progress: _Callback = None,
) -> tuple[str, list[str], list[str]]: ...
def save(kind: str, document_json: str, dir: str, tuned_config: str | None = None) -> None: ...
def merge(
    shards: list[str],
    out: str,
    threads: int = 0,
    progress: _Callback = None,
) -> tuple[str, list[str], list[str]]: ...
def greedy(
    request_json: str,
    threads: int = 0,
    journal: str | None = None,
    resume: bool = False,
    progress: _Callback = None,
) -> tuple[str, list[str]]: ...
def deltao(request_json: str) -> tuple[str, list[str]]: ...
def structure(request_json: str) -> tuple[str, list[str]]: ...
def simulate(
    request_json: str,
    out: str | None = None,
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64], list[str], list[str] | None, list[str]]: ...
def benchmarks(
    request_json: str,
    threads: int = 0,
    progress: _Callback = None,
) -> tuple[str, list[str]]: ...
def tune(
    request_json: str,
    threads: int = 0,
    progress: _Callback = None,
) -> tuple[str, str, list[str]]: ...
def sweep(
    request_json: str,
    threads: int = 0,
    journal: str | None = None,
    resume: bool = False,
    progress: _Callback = None,
) -> tuple[str, list[str]]: ...
def intervention(
    request_json: str,
    threads: int = 0,
    journal: str | None = None,
    resume: bool = False,
    progress: _Callback = None,
) -> tuple[str, list[str]]: ...
