"""Benchmarks: each result is a ratio against a baseline measured in the same run.

Run with ``make bench`` (``python -m benchmarks.run``). Timings are best-of-N wall-clock
times on this machine (:func:`benchmarks.timing.best_of`); only the ratios are meant to
be compared between machines. Every baseline is what a user would write (a plain
right-hand side for ``solve_ivp``, ``control.forced_response``, a plain NumPy closed
form, the minimal NumPy/SciPy Newmark loop, OpenSeesPy with ``-factorOnce`` on the
identical problem), each pair's agreement is printed and required, and the figures with
the machine, the versions and the thread settings are written to
``benchmarks/results.json``. OpenSeesPy and ruckig come with the ``bench`` extra
(``pip install -e ".[bench]"``); without them those rows print a note and are skipped.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from resvib import Chain

from . import beam, cantilever, design, identify, link, passive, pose_updated, robot, scale, startup
from .timing import best_of, record, write_results

#: Where the figures are written.
RESULTS_PATH = Path(__file__).parent / "results.json"

__all__ = ["main"]


def measure(function, repeat: int = 5) -> float:
    """Best time of one call, s: :func:`best_of` over a batch long enough to time."""
    def batch(calls: int):
        return lambda: [function() for _ in range(calls)]

    calls = 1
    while best_of(batch(calls), 1)[0] < 0.05 and calls < 100_000:
        calls *= 4
    return best_of(batch(calls), repeat)[0] / calls


def _report(name: str, baseline: tuple[str, float], candidate: tuple[str, float],
            **fields) -> None:
    (bname, btime), (cname, ctime) = baseline, candidate
    print(f"{name}\n  baseline  {bname:<44} {btime * 1e3:10.3f} ms"
          f"\n  candidate {cname:<44} {ctime * 1e3:10.3f} ms   speed-up {btime / ctime:7.2f}x")
    record("misc", name, baseline=bname, candidate=cname, baseline_s=btime, candidate_s=ctime,
           ratio=btime / ctime, **fields)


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
    """Modal analysis of a 200-mass chain with non-proportional damping: what a user writes
    (``eigh(K, M)`` for the undamped modes and shapes, ``eig`` of the state matrix for the
    damped ones) against ``LinearModel.modes``, which computes both."""
    rng = np.random.default_rng(0)
    chain = Chain(rng.uniform(1, 2, 200), rng.uniform(0, 1, 200), rng.uniform(100, 900, 200))
    model = chain.linear_model()

    import scipy.linalg

    def plain():
        omega2, shapes = scipy.linalg.eigh(model.K, model.M)
        n = model.n_dof
        minv = np.linalg.inv(model.M)
        state = np.block([[np.zeros((n, n)), np.eye(n)], [-minv @ model.K, -minv @ model.C]])
        lam = scipy.linalg.eigvals(state)
        lam = lam[lam.imag > 0]
        lam = lam[np.argsort(np.abs(lam))]
        return np.sqrt(omega2) / (2 * np.pi), -lam.real / np.abs(lam), lam.imag / (2 * np.pi)

    def full():
        model._cache.clear()
        return model.modes()

    f_n, zeta, f_d = plain()
    result = full()
    agreement = max(float(np.max(np.abs(result.natural_frequencies_hz / f_n - 1))),
                    float(np.max(np.abs(result.damped_frequencies_hz / f_d - 1))),
                    float(np.max(np.abs(result.damping_ratios - zeta))))
    baseline = measure(plain, repeat=3)
    candidate = measure(full, repeat=3)
    _report("modes of a 200-mass chain",
            ("eigh(K, M) + eig of the state matrix", baseline),
            ("LinearModel.modes (the same, checked)", candidate), agreement=agreement)
    print(f"  agreement (f_n, f_d relative; zeta absolute) {agreement:.1e}")


def main() -> None:
    """Run every benchmark and write ``benchmarks/results.json``."""
    for variable in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS"):
        if os.environ.get(variable) != "1":
            print(f"note: {variable} is not 1; the figures are meant for one BLAS thread")
    for bench in (bench_transfer_functions, bench_modes):
        bench()
    passive.main()
    beam.main()
    cantilever.main()
    link.main()
    robot.main()
    pose_updated.main()
    design.main()
    scale.main()
    identify.main()
    startup.main()
    write_results(RESULTS_PATH)
    print(f"wrote {RESULTS_PATH}")


if __name__ == "__main__":
    main()
