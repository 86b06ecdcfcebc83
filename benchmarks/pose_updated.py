"""Benchmark and study: the pose-updated three-axis move of the thesis robot (chapter 4).

Benchmark (``make bench``): Figure 4.7's move, axes 1-3 from [0, -30, -30] to [60, 30, 50]
deg in t_m = 1.5 s, profile [*,0,2t1h,1.5], residual window 1 s, on the built-in
``thesis-robot`` with its converged mesh (0.025 m elements, 495 DOF), time-stepped at the
thesis' 2.5 ms. Candidate: the pose-updated solution (matrices and loads re-evaluated at
every step, every rigid-motion term); baseline, timed in the same run: the frozen-pose
Newmark of the same model on the same grid. Target < 60 s. Both residual RMS of a_R,
their difference and the frozen closed form are printed.

Study (``python -m benchmarks.pose_updated --study [--quick]``, about 20 minutes, or 5
with ``--quick``, the 2.5 ms step only): the table [*,0,k t1h,1.5], k = 1..6, frozen
(closed form and Newmark) against pose-updated at 2.5, 1.25 and 0.625 ms with the
Richardson extrapolation to dt -> 0, each rigid-motion term switched off in turn, the
pose change alone (every rate term off), centrifugal stiffening switched on, and the rate
operators evaluated every 2, 4 and 8 steps.
"""

from __future__ import annotations

import sys
import time

import numpy as np

from resvib.design import move
from resvib.design.pose_updated import path_history, pose_updated_move
from resvib.io import load_system
from resvib.notation import profile_from_notation
from resvib.systems.frame3d_path import TERMS, FramePath

__all__ = ["main", "study", "START", "STOP"]

START = np.radians([0.0, -30.0, -30.0])
STOP = np.radians([60.0, 30.0, 50.0])


def main() -> None:
    """Time the pose-updated thesis move against the frozen-pose Newmark."""
    frame = load_system("thesis-robot")
    started = time.perf_counter()
    result = pose_updated_move(frame, START, STOP, "[*,0,2t1h,1.5]", t_res=1.0, dt=0.0025)
    total = time.perf_counter() - started
    up, fr = result.updated, result.frozen
    n = up.response.q.shape[1]
    print(f"pose-updated thesis move [*,0,2t1h,1.5], thesis-robot 0.025 m mesh ({n} DOF), "
          f"dt = 2.5 ms ({up.time.size - 1} steps)")
    print(f"  baseline  frozen-pose Newmark (matrices factored once) {fr.elapsed:9.2f} s   "
          f"RMS a_R {fr.rms_acceleration:.5f} m/s^2")
    print(f"  candidate pose-updated (matrices every step, {up.response.factorizations} LU) "
          f"{up.elapsed:9.2f} s   RMS a_R {up.rms_acceleration:.5f} m/s^2   cost "
          f"{up.elapsed / fr.elapsed:5.1f}x   target < 60 s: "
          f"{'PASS' if up.elapsed < 60 else 'FAIL'}")
    print(f"  difference updated - frozen {result.difference:+.5f} m/s^2 "
          f"({100 * result.relative_difference:+.2f} %); frozen closed form "
          f"{result.frozen_exact[1]:.5f} m/s^2; whole call {total:.1f} s")


def study(ks=range(1, 7), dts=(0.0025, 0.00125, 0.000625)) -> None:
    """Print the k = 1..6 table, the time-step study and the term ablation."""
    frame = load_system("thesis-robot")
    posed = frame.posed(STOP)
    travels = STOP - START
    setup = posed.motion_setup()
    print(f"f1 at the stop pose {setup.timing_frequency_hz:.5f} Hz, t1h "
          f"{setup.half_periods[0]:.6f} s; travels {np.degrees(travels)} deg")
    paths = {"all": FramePath(posed, TERMS), "none": FramePath(posed, ()),
             "pose only": FramePath(posed, ())}
    for term in TERMS:
        paths[f"no {term}"] = FramePath(posed, tuple(t for t in TERMS if t != term))
    paths["all + stiffening"] = FramePath(posed, TERMS, stiffening=True)
    for k in ks:
        notation = f"[*,0,{k}t1h,1.5]"
        profile = profile_from_notation(notation, travels[0], setup.half_periods)
        exact = move(posed, travels, notation, t_res=1.0).rms_acceleration
        print(f"\n{notation}: t_acc {profile.t_acc:.5f} s, t_dec {profile.t_dec:.5f} s; "
              f"frozen closed form {exact:.5f} m/s^2")
        rows = {}
        for dt in dts:
            fr = path_history(paths["none"], travels, profile, dt=dt, frozen=True)
            up = path_history(paths["all"], travels, profile, dt=dt)
            rows[dt] = (fr.rms_acceleration, up.rms_acceleration)
            gap = up.rms_acceleration - fr.rms_acceleration
            print(f"  dt {dt * 1e3:6.3f} ms  frozen {fr.rms_acceleration:.5f}  updated "
                  f"{up.rms_acceleration:.5f}  diff {gap:+.5f}"
                  f" ({100 * gap / fr.rms_acceleration:+.2f} %)  time "
                  f"{fr.elapsed:.1f} / {up.elapsed:.1f} s")
        if len(dts) >= 2:  # second order: Richardson from the two finest steps
            (h1, (f1, u1)), (h2, (f2, u2)) = list(rows.items())[-2:]
            r = (h1 / h2) ** 2
            fr_x, up_x = (r * f2 - f1) / (r - 1), (r * u2 - u1) / (r - 1)
            print(f"  extrapolated dt -> 0: frozen {fr_x:.5f} (closed form {exact:.5f}), "
                  f"updated {up_x:.5f}, diff {up_x - fr_x:+.5f} "
                  f"({100 * (up_x / fr_x - 1):+.2f} %)")
        base = rows[dts[0]][1]
        for name, path in paths.items():
            if name in ("all", "none"):
                continue  # "pose only": the path's geometry with every rate term off
            variant = path_history(path, travels, profile, dt=dts[0])
            print(f"  {name:<18} {variant.rms_acceleration:.5f}  change "
                  f"{variant.rms_acceleration - base:+.5f} "
                  f"({100 * (variant.rms_acceleration / base - 1):+.3f} %)")
        for every in (2, 4, 8):
            held = path_history(paths["all"], travels, profile, dt=dts[0], update_every=every)
            print(f"  matrices every {every} steps {held.rms_acceleration:.5f}  change "
                  f"{100 * (held.rms_acceleration / base - 1):+.3f} %  time {held.elapsed:.1f} s "
                  f"({held.response.factorizations} LU)")
        sys.stdout.flush()


if __name__ == "__main__":
    if "--study" in sys.argv[1:]:
        study(dts=(0.0025,) if "--quick" in sys.argv[1:] else (0.0025, 0.00125, 0.000625))
    else:
        main()
