"""The one timer the benchmarks share."""

from __future__ import annotations

import time
from collections.abc import Callable

__all__ = ["best_of"]


def best_of(function: Callable[[], object], repeat: int = 3) -> tuple[float, object]:
    """(best wall-clock time of ``repeat`` calls in s, the result of the last call)."""
    best, result = float("inf"), None
    for _ in range(repeat):
        start = time.perf_counter()
        result = function()
        best = min(best, time.perf_counter() - start)
    return best, result
