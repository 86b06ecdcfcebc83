"""Benchmark: the 504-point actuator-location sweep on the 504-element cantilever.

Candidate: :func:`resvib.control.placement.placement_sweep` — the FE model (1008 bending DOF) is
built and decomposed once, each L_c = 1, 2, ..., 504 mm costs one row of the mode-shape
matrix, all positions are stepped together (150 Newmark steps, every mode) and the
spectral radius of the closed loop is computed at every position (32 modes plus the
residual flexibility of the rest).

Baseline, timed in the same run: rebuilding per point — a beam with a node and a force
input at L_c, its FE assembly and modal analysis, then the same loop — on a subset of
positions, scaled to 504. The figures of both must agree (1e-9 relative), and the
truncated spectral radius is checked once against the dense eigenvalue problem of the
whole model (size 2019). Run ``python -m benchmarks.cantilever``.
"""

from __future__ import annotations

import os
import time

import numpy as np

from resvib import Beam
from resvib.control import impulse
from resvib.control import placement as cv

from .timing import record

__all__ = ["main", "rebuild_per_point", "BEAM", "GAINS", "POSITIONS", "SUBSET"]

BEAM = Beam(68e9, 2800, 0.504, 0.0254, 0.0008, 504, name="thesis cantilever, 504 elements")
GAINS = (8.0, 0.5, 0.5)
POSITIONS = np.arange(1, 505) * 1e-3  # m
SUBSET = (0.05, 0.168, 0.197, 0.3)
OPTIONS = {"method": "newmark", "dt": 0.02, "gamma": 0.0185, "t_end": 3.0, "load": "node"}


def rebuild_per_point(positions) -> tuple[list[impulse.ImpulseResponse], list[float]]:
    """The naive sweep: a new FE model (node and input at L_c) and its modes for each point.

    Returns the responses and the wall-clock time of each point, s.
    """
    out, seconds = [], []
    for x in positions:
        started = time.perf_counter()
        beam = Beam(BEAM.youngs_modulus, BEAM.density, BEAM.length, BEAM.width,
                    BEAM.thickness, BEAM.elements, forces={"F_c": float(x)})
        out.append(impulse.impulse_response(beam, GAINS, float(x), **OPTIONS))
        seconds.append(time.perf_counter() - started)
    return out, seconds


def main() -> None:
    """Time the sweep against the per-point rebuild and print the ratio."""
    cores = os.cpu_count()
    started = time.perf_counter()
    plant = impulse.beam_plant(BEAM)
    built = time.perf_counter() - started
    sweep = cv.placement_sweep(BEAM, GAINS, POSITIONS, **OPTIONS)
    total = time.perf_counter() - started

    naive, seconds = rebuild_per_point(SUBSET)
    per_point = min(seconds)  # the fastest point: a conservative baseline
    baseline = per_point * POSITIONS.size

    index = [int(np.argmin(np.abs(POSITIONS - x))) for x in SUBSET]
    worst = 0.0
    for i, run in zip(index, naive, strict=True):
        for a, b in ((sweep.rms[i], run.rms), (sweep.peak[i], run.peak),
                     (sweep.spectral_radius[i], run.spectral_radius)):
            worst = max(worst, abs(a / b - 1.0))
    checks = []
    for x in (0.197, 0.3):  # stable (integral pole) and unstable (closed-loop mode pair)
        started = time.perf_counter()
        dense = impulse.impulse_response(BEAM, GAINS, x, stability_modes=None, **OPTIONS)
        k = int(np.argmin(np.abs(POSITIONS - x)))
        checks.append((x, sweep.spectral_radius[k], dense.spectral_radius,
                       time.perf_counter() - started))
    best = sweep.optimum("settling")

    print(f"L_c sweep, {POSITIONS.size} positions, {BEAM.elements} elements "
          f"({BEAM.bending_model().n_dof} bending DOF, {plant.n_dof} modes), {cores} cores")
    print(f"  candidate build + modes once                     {built:10.3f} s")
    print(f"  candidate sweep (response + stability, all)      {sweep.seconds:10.3f} s")
    print(f"  candidate total                                  {total:10.3f} s")
    print(f"  baseline  rebuild per point ({len(SUBSET)} points, scaled)  {baseline:10.3f} s"
          f"   ({per_point:.3f} s/point, best of {len(SUBSET)})   "
          f"speed-up {baseline / total:7.1f}x")
    print(f"  agreement sweep vs rebuilt models (RMS, peak, rho): max rel. diff {worst:.1e}")
    for x, cut, dense, seconds in checks:
        print(f"  spectral radius at {1e3 * x:.0f} mm: 32 modes + residual {cut:.12f}, dense "
              f"{2 * plant.n_dof + 3}-state eigenproblem {dense:.12f} ({seconds:.2f} s)")
    print(f"  stable positions {int(np.count_nonzero(sweep.stable))}/{POSITIONS.size}, "
          f"optimum {1e3 * best.position:.0f} mm, t_s {best.SettlingTime:.2f} s "
          f"(interpolated {best.value:.4f} s)")
    record("cantilever", "L_c sweep vs rebuild per point", baseline_s=baseline,
           candidate_s=total, ratio=baseline / total, agreement={"sweep vs rebuilt": worst},
           spectral_radius_checks=[{"position_m": x, "truncated": cut, "dense": dense}
                                   for x, cut, dense, _ in checks])
    if total > 30.0:
        print("  WARNING: the sweep took more than 30 s")


if __name__ == "__main__":
    main()
