"""Rotating-link benchmarks (thesis 2.6 and chapter 3): each a ratio against a baseline.

1. The thesis' 100-element steel link (301 DOF), 5 s of motion at dt = 5 ms: resvib's
   Newmark (effective stiffness factored once, banded Cholesky) on the full FE model,
   built from its model file, against the minimal NumPy/SciPy loop of the same recursion;
   and the exact modal solution (:func:`resvib.systems.link.move_response`). Target
   < 0.5 s.
2. The whole of Tables 3.4-3.8 (both lay-ups, all cases, the three move sets per row,
   calibrations included): the batched modal closed form against time stepping every
   move on the full FE model at the thesis' 1 ms (a sample of moves, scaled to the
   count). Target < 20 s on 2 cores.

Run ``python benchmarks/link.py``. Timings are wall-clock on this machine; the ratios
are what compares between machines. On a loaded 2-core machine multithreaded OpenBLAS
can slow small dense operations a lot; ``OPENBLAS_NUM_THREADS=1`` avoids that.
"""

from __future__ import annotations

import math

import numpy as np

from resvib.design import move
from resvib.io import load_system
from resvib.metrics import residual_metrics
from resvib.signals import forcing, input_signals
from resvib.solvers import simulate

from .beam import minimal_newmark
from .timing import best_of, record

__all__ = ["main", "bench_steel_link", "bench_composite_tables"]


def _steel_link():
    return load_system("thesis-steel-link")


def bench_steel_link() -> None:
    """Steel link, 100 elements, [*,0,0.1,1] + 4 s residual = 5 s at dt = 5 ms."""
    def candidate():
        link = _steel_link()
        result = move(link, math.radians(90.0), "[*,0,0.1,1]")
        response = simulate(link.linear_model(), link.inputs(result.profile), 5.0, 5e-3,
                            method="newmark", gamma=0.005)
        return link, result, response

    _steel_link()  # warm the imports
    t_newmark, (link, result, response) = best_of(candidate)
    model = link.linear_model()
    times = response.time
    inputs = link.inputs(result.profile)
    loads = forcing(model, input_signals(model, inputs), times)
    t_dense, (q_dense, _) = best_of(lambda: minimal_newmark(model, loads, times, gamma=0.005), 3)

    def newmark_only():  # the stepping alone, its factor and corrections set up afresh
        model._cache.clear()
        return simulate(model, inputs, 5.0, 5e-3, method="newmark", gamma=0.005)

    t_step, _ = best_of(newmark_only, 3)
    t_exact, _ = best_of(lambda: move(link, math.radians(90.0), "[*,0,0.1,1]", dt=5e-3,
                                      history=True))
    error = np.max(np.abs(q_dense - response.q)) / np.max(np.abs(response.q))
    rms = residual_metrics(response, 1.0, 4.0, "sensor").rms_acceleration
    print(f"steel link, {model.n_dof} DOF, 5 s at dt = 5 ms ({times.size - 1} Newmark steps)")
    print(f"  baseline  minimal NumPy/SciPy Newmark loop     {t_dense * 1e3:9.1f} ms")
    print(f"  candidate resvib newmark (with its set-up)     {t_step * 1e3:9.1f} ms   "
          f"speed-up {t_dense / t_step:6.1f}x")
    print(f"  candidate build + move + Newmark (gamma 0.005) {t_newmark * 1e3:9.1f} ms   "
          f"target < 500 ms: {'PASS' if t_newmark < 0.5 else 'FAIL'}")
    print(f"  candidate exact modal response (20 modes)      {t_exact * 1e3:9.1f} ms   "
          f"speed-up {t_dense / t_exact:6.1f}x")
    record("link", "steel link newmark vs minimal loop", baseline_s=t_dense,
           candidate_s=t_step, ratio=t_dense / t_step,
           agreement={"resvib vs minimal loop": float(error)})
    record("link", "steel link build + move + newmark", candidate_s=t_newmark,
           target="< 0.5 s")
    record("link", "steel link exact modal vs minimal Newmark loop", baseline_s=t_dense,
           candidate_s=t_exact, ratio=t_dense / t_exact)
    print(f"  agreement minimal loop vs resvib: {error:.1e} relative; window RMS of the sensor "
          f"{rms:.4f} m/s^2 (Newmark 5 ms) vs {result.rms_acceleration:.4f} (closed form)")


def bench_composite_tables() -> None:
    """Tables 3.4-3.8 by the closed form against time stepping each move (1 ms)."""
    from resvib.thesis import composite_results, published_link, reproduce

    def candidate():
        composite_results.composite_link.cache_clear()
        return [reproduce.run(f"table-3.{k}") for k in range(4, 9)]

    t_closed, reproductions = best_of(candidate, 2)
    cells = sum(len(r.cells) for r in reproductions)
    moves = 0
    sample = []
    for table_id, (case, layups) in published_link.MOTION_TABLES.items():
        angle = published_link.TABLE_3_3[case][0]
        for layup, rows in layups.items():
            moves += 3 * len(rows)  # own timing, experimental timing, measured-f1 model
            if table_id == "table-3.4":  # a triangular and a trapezoidal move per lay-up
                link = composite_results.composite_link(layup, "simulation")
                sample += [(link, angle, rows[0][0]), (link, angle, rows[7][0])]

    def stepping():
        for link, angle, notation in sample:
            result = move(link, math.radians(angle), notation)
            t_end = result.profile.t_move + 4.0
            response = simulate(link.linear_model(), link.inputs(result.profile), t_end,
                                1e-3, method="newmark")
            residual_metrics(response, result.profile.t_move, 4.0, "sensor")

    t_sample, _ = best_of(stepping, 1)
    t_stepping = t_sample / len(sample) * moves
    print(f"Tables 3.4-3.8: {moves} moves, {cells} cells, both lay-ups, calibrations included")
    print(f"  baseline  Newmark 1 ms on the full FE, per move  {t_stepping:9.2f} s "
          f"(measured on {len(sample)} moves, scaled)")
    print(f"  candidate batched modal closed form              {t_closed:9.2f} s   "
          f"speed-up {t_stepping / t_closed:6.1f}x   target < 20 s: "
          f"{'PASS' if t_closed < 20 else 'FAIL'}")
    record("link", "tables 3.4-3.8 closed form vs Newmark per move", baseline_s=t_stepping,
           candidate_s=t_closed, ratio=t_stepping / t_closed, target="< 20 s")


def main() -> None:
    """Run the link benchmarks."""
    bench_steel_link()
    bench_composite_tables()


if __name__ == "__main__":
    main()
