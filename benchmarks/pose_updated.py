"""Benchmark and study: the pose-updated three-axis move of the thesis robot (chapter 4).

Benchmark (``make bench``, or ``python -m benchmarks.pose_updated`` on its own, about 3
minutes, which replaces its rows of ``benchmarks/results.json``): the six moves
[*,0,k t1h,1.5], k = 1..6 (Table 4.4), axes 1-3 from [0, -30, -30] to [60, 30, 50] deg,
residual window 1 s, on the built-in ``thesis-robot`` (0.025 m elements, 495 DOF),
time-stepped at the thesis' 2.5 ms and at 1.25 ms. Candidate: the reduced pose-updated
solution (``solution="reduced"``, the CLI's ``--pose-model updated``); baseline, timed in
the same run on the same grid: the full pose-updated solution (every coordinate stepped,
matrices and loads re-evaluated at every step; ``--pose-model updated-full``); each
solution's own run time (``elapsed``), the reduced one the best of three runs, the full
one a single run (6 to 12 s, where a load spike weighs little). Printed
per row: both times and their ratio, both residual RMS of a_R, the relative error of the
reduced RMS and the RMS of the difference of the two a_R histories (relative), the
reduced solution's own convergence checks, and the targets: the reduced solution under
0.5 s at 2.5 ms, and within 1 % of the full solution at 1.25 ms.

Study (``python -m benchmarks.pose_updated --study [--quick]``, about 20 minutes, or 5
with ``--quick``, the 2.5 ms step only): the table [*,0,k t1h,1.5], k = 1..6, frozen
(closed form and Newmark) against pose-updated at 2.5, 1.25 and 0.625 ms with the
Richardson extrapolation to dt -> 0, each rigid-motion term switched off in turn, the
pose change alone (every rate term off), centrifugal stiffening switched on, and the rate
operators evaluated every 2, 4 and 8 steps (all on the full solution).
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from resvib.design import move
from resvib.design.pose_updated import path_history, pose_updated_move
from resvib.io import load_system
from resvib.metrics import window_rms
from resvib.notation import profile_from_notation
from resvib.systems.frame3d_path import TERMS, FramePath

from .timing import merge_section, record

__all__ = ["main", "study", "START", "STOP", "TARGET_AGREEMENT", "TARGET_S"]

START = np.radians([0.0, -30.0, -30.0])
STOP = np.radians([60.0, 30.0, 50.0])


#: The reduced solution's targets: its run time at 2.5 ms (s) and its RMS of a_R against
#: the full solution's at 1.25 ms (relative, dimensionless).
TARGET_S, TARGET_AGREEMENT = 0.5, 0.01


def main() -> None:
    """Time the reduced pose-updated thesis moves against the full solution."""
    frame = load_system("thesis-robot")
    fine: dict[int, float] = {}
    for dt in (0.0025, 0.00125):
        print(f"pose-updated thesis moves on thesis-robot (0.025 m mesh), dt = {dt * 1e3:g} ms:"
              " full (matrices every step) vs reduced (a basis over the path)")
        for k in range(1, 7):
            notation = f"[*,0,{k}t1h,1.5]"

            def run(solution, notation=notation, dt=dt):
                return pose_updated_move(frame, START, STOP, notation, t_res=1.0, dt=dt,
                                         solution=solution)

            full = run("full")
            reduced = min((run("reduced") for _ in range(3)), key=lambda r: r.updated.elapsed)
            f, r = full.updated, reduced.updated
            error = r.rms_acceleration / f.rms_acceleration - 1
            history = window_rms(r.time, r.acceleration - f.acceleration, 1.5, 1.0) \
                / f.rms_acceleration
            check = reduced.checks[0]
            line = (f"  k={k}: full {f.elapsed:6.2f} s, reduced {r.elapsed:5.3f} s "
                    f"({f.elapsed / r.elapsed:4.1f}x); RMS a_R {f.rms_acceleration:.6g} / "
                    f"{r.rms_acceleration:.6g} m/s^2, error {error:+.1e}, history {history:.1e};"
                    f" checks: basis {check.basis_change:.1e}, interpolation "
                    f"{check.anchor_change:.1e}")
            fields = {"baseline": "full pose-updated Newmark", "candidate": "reduced",
                      "baseline_s": f.elapsed, "candidate_s": r.elapsed,
                      "ratio": f.elapsed / r.elapsed,
                      "agreement": {"rms relative": error, "history rms relative": history},
                      "checks": check.to_dict(), "dt_s": dt}
            if dt == 0.0025:
                fine[k] = r.rms_acceleration
                met = r.elapsed < TARGET_S
                line += f"; < {TARGET_S:g} s: {'PASS' if met else 'FAIL'}"
                fields["bound"] = {"target_s": TARGET_S, "met": met}
            else:
                met = abs(error) < TARGET_AGREEMENT
                coarse = fine[k] / f.rms_acceleration - 1
                line += (f"; within {TARGET_AGREEMENT:.0%} of full: "
                         f"{'PASS' if met else 'FAIL'} (the reduced at 2.5 ms: {coarse:+.1e})")
                fields["bound"] = {"target_agreement": TARGET_AGREEMENT, "met": met,
                                   "reduced_2.5ms_vs_full": coarse}
            print(line)
            record("pose_updated", f"{notation} dt {dt * 1e3:g} ms", **fields)
            sys.stdout.flush()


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
            fr = path_history(paths["none"], travels, profile, dt=dt, frozen=True,
                              solution="full")
            up = path_history(paths["all"], travels, profile, dt=dt, solution="full")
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
            variant = path_history(path, travels, profile, dt=dts[0], solution="full")
            print(f"  {name:<18} {variant.rms_acceleration:.5f}  change "
                  f"{variant.rms_acceleration - base:+.5f} "
                  f"({100 * (variant.rms_acceleration / base - 1):+.3f} %)")
        for every in (2, 4, 8):
            held = path_history(paths["all"], travels, profile, dt=dts[0], update_every=every,
                                solution="full")
            print(f"  matrices every {every} steps {held.rms_acceleration:.5f}  change "
                  f"{100 * (held.rms_acceleration / base - 1):+.3f} %  time {held.elapsed:.1f} s "
                  f"({held.response.factorizations} LU)")
        sys.stdout.flush()


if __name__ == "__main__":
    if "--study" in sys.argv[1:]:
        study(dts=(0.0025,) if "--quick" in sys.argv[1:] else (0.0025, 0.00125, 0.000625))
    else:
        main()
        merge_section(Path(__file__).parent / "results.json", "pose_updated")
