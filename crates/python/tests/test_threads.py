"""Calls from Python threads: the GIL is released, results do not depend on the caller."""

from __future__ import annotations

import threading
import time

import netobs
from conftest import FAST


def test_threaded_callers_get_the_main_threads_bits() -> None:
    expected = netobs.evaluate("ring5", [1, 3], progress=False, **FAST).eta
    results: dict[int, float | None] = {}

    def work(i: int) -> None:
        results[i] = netobs.evaluate("ring5", [1, 3], threads=1, progress=False, **FAST).eta

    threads = [threading.Thread(target=work, args=(i,)) for i in range(3)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert results == {0: expected, 1: expected, 2: expected}


def test_gil_released_during_a_call() -> None:
    ticks = 0
    stop = False

    def ticker() -> None:
        nonlocal ticks
        while not stop:
            ticks += 1
            time.sleep(0.001)

    t = threading.Thread(target=ticker)
    t.start()
    netobs.evaluate("chain6", [1], horizon=100.0, particles=200, runs=10, threads=1, progress=False)
    stop = True
    t.join()
    # The ticker ran while the engine worked (it would not with the GIL held).
    assert ticks > 20
