"""Benchmarks: each result is a ratio against a baseline measured in the same run.

Run with ``make bench`` (``python -m benchmarks.run``). Timings are best-of-N wall-clock
times on this machine (:func:`benchmarks.timing.best_of`); only the ratios are meant to
be compared between machines.
"""

from __future__ import annotations

import numpy as np

from resvib import Chain

from . import beam, cantilever, design, link, passive, pose_updated, robot
from .timing import best_of

__all__ = ["main"]


def measure(function, repeat: int = 5) -> float:
    """Best time of one call, s: :func:`best_of` over a batch long enough to time."""
    def batch(calls: int):
        return lambda: [function() for _ in range(calls)]

    calls = 1
    while best_of(batch(calls), 1)[0] < 0.05 and calls < 100_000:
        calls *= 4
    return best_of(batch(calls), repeat)[0] / calls


def _report(name: str, baseline: tuple[str, float], candidate: tuple[str, float]) -> None:
    (bname, btime), (cname, ctime) = baseline, candidate
    print(f"{name}\n  baseline  {bname:<44} {btime * 1e3:10.3f} ms"
          f"\n  candidate {cname:<44} {ctime * 1e3:10.3f} ms   speed-up {btime / ctime:7.2f}x")


def bench_transfer_functions() -> None:
    """Generated closed-loop polynomials against the numeric (ss2tf) path."""
    chain = Chain([1, 1, 1, 1], [1.5, 1.2, 0.8, 0.8], [600, 400, 200, 200])
    weights = (0.25,) * 4
    numeric = measure(lambda: chain._numeric_closed_loop((0.5, 3, 0.2), weights, 4, True))
    generated = measure(lambda: chain.closed_loop((0.5, 3, 0.2)))
    _report("closed-loop X4/Xr of the thesis chain",
            ("numeric ss2tf + polynomial algebra", numeric),
            ("generated SymPy polynomials", generated))


def bench_modes() -> None:
    """Modal analysis of a 200-mass chain: state eigenvalues vs undamped eigh only."""
    rng = np.random.default_rng(0)
    chain = Chain(rng.uniform(1, 2, 200), rng.uniform(0, 1, 200), rng.uniform(100, 900, 200))
    model = chain.linear_model()

    def full():
        model._cache.clear()
        return model.modes()

    import scipy.linalg

    undamped = measure(lambda: scipy.linalg.eigh(model.K, model.M), repeat=3)
    damped = measure(full, repeat=3)
    _report("modes of a 200-mass chain",
            ("scipy eigh(K, M) (undamped only)", undamped),
            ("LinearModel.modes (adds state eigenvalues)", damped))


def main() -> None:
    """Run every benchmark."""
    for bench in (bench_transfer_functions, bench_modes):
        bench()
    passive.main()
    beam.main()
    cantilever.main()
    link.main()
    robot.main()
    pose_updated.main()
    design.main()


if __name__ == "__main__":
    main()
