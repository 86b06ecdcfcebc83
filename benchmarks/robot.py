"""Six-axis robot benchmarks (thesis chapter 4): each a ratio against a baseline.

1. Modal analysis (10 modes) at the stop pose on the 25 mm mesh and the thesis' 1 mm mesh
   (about 12,000 DOF): the assembly, the model's checks, ``LinearModel.modes`` alone and
   end to end, each as a ratio to SciPy's ``eigsh(K, 10, M, sigma=0)`` on the same sparse
   matrices (what a user holding the matrices would call). Targets (issue 22): assembly
   <= 0.5x, modes <= 1.15x, end to end <= 1.8x (25 mm) and <= 3x (1 mm).
2. A 100-pose f1 map (theta2 x theta3, 10 x 10) on the model file's 25 mm mesh (converged
   to 1e-8 in f1, ``resvib reproduce robot-f1-map``): :func:`resvib.design.frequency_map`
   against a loop of assembly + ``eigsh`` per pose. Target < 60 s.
3. One frozen-pose move M1 with its residual RMS (exact closed form, 20 modes) against
   ``solve_ivp`` (LSODA for the stiff high modes, plain right-hand side on the same 20-mode
   model, piece by piece at the profile's breaks, rtol 1e-10) and the trapezoidal RMS of its
   dense output on a 0.1 ms grid. Target < 1 s.

Run ``python -m benchmarks.robot``.
"""

from __future__ import annotations

import math
import time

import numpy as np

from resvib import design
from resvib.io import frame_from_table
from resvib.thesis import robot_results as rr

from .timing import best_of, record

__all__ = ["main", "bench_modes_1mm", "bench_f1_map", "bench_frozen_move"]


def _frame(size: float):
    return frame_from_table(rr.robot_table(), "thesis_robot.toml", element_size=size)


#: Issue 22's targets for the modal analysis, as ratios to ``eigsh`` on the same matrices:
#: assembly, ``LinearModel.modes`` alone, and end to end per mesh (element size in m).
MODES_TARGETS = {"assembly": 0.5, "modes": 1.15, "end to end": {0.025: 1.8, 0.001: 3.0}}


def _modes_case(size: float) -> np.ndarray:
    """One mesh: eigsh, assembly, the model's checks, modes alone and end to end."""
    import scipy.sparse.linalg

    from resvib.model import LinearModel

    frame = _frame(size)
    parts = frame.assemble(rr.STOP)
    k, m = parts.K.tocsc(), parts.M.tocsc()

    def baseline():  # what a user holding the matrices calls (with the shapes, as modes)
        values, _ = scipy.sparse.linalg.eigsh(k, 10, m, sigma=0.0)
        return np.sort(np.sqrt(values)) / (2 * math.pi)

    def model():
        return LinearModel(parts.M, parts.C, parts.K, B2=parts.B2,
                           input_names=frame.input_names, output_matrix=parts.output_matrix,
                           output_names=parts.output_names,
                           coordinate_names=parts.coordinate_names)

    def modes_alone():  # a fresh model's first modes(10), timed alone
        fresh = model()
        start = time.perf_counter()
        result = fresh.modes(10).natural_frequencies_hz
        return time.perf_counter() - start, result

    def end_to_end():
        frame._models.clear()
        return frame.linear_model(rr.STOP).modes(10).natural_frequencies_hz

    # paired rounds: every part once per round, the best of each over the rounds (a load
    # spike on the shared machine then falls on one round of all, not on one part)
    parts_timed = {"eigsh": baseline, "assembly": lambda: frame.assemble(rr.STOP),
                   "model": model, "end to end": end_to_end}
    best = dict.fromkeys([*parts_timed, "modes"], float("inf"))
    results = {}
    for _ in range(7):
        for key, function in parts_timed.items():
            seconds, results[key] = best_of(function, 1)
            best[key] = min(best[key], seconds)
        seconds, results["modes"] = modes_alone()
        best["modes"] = min(best["modes"], seconds)
    t_eigsh, t_assembly, t_model, t_modes, t_total = (
        best[key] for key in ("eigsh", "assembly", "model", "modes", "end to end"))
    f_eigsh, f_modes, f_total = results["eigsh"], results["modes"], results["end to end"]
    agreement = float(max(np.max(np.abs(f_modes / f_eigsh - 1)),
                          np.max(np.abs(f_total / f_eigsh - 1))))
    print(f"robot modes, {size * 1e3:g} mm mesh, {parts.n_dof} DOF, 10 modes at the stop pose")
    print(f"  baseline  scipy eigsh(K, 10, M, sigma=0) (matrices given)   "
          f"{t_eigsh * 1e3:9.2f} ms")
    rows = [("assembly", "frame.assemble", t_assembly, MODES_TARGETS["assembly"]),
            ("model checks", "LinearModel(M, C, K, ...)", t_model, None),
            ("modes", "LinearModel.modes(10) alone", t_modes, MODES_TARGETS["modes"]),
            ("end to end", "assemble + LinearModel.modes(10)", t_total,
             MODES_TARGETS["end to end"][size])]
    for key, label, seconds, target in rows:
        ratio = seconds / t_eigsh
        verdict = "" if target is None else \
            f"   target <= {target:g}x: {'PASS' if ratio <= target else 'FAIL'}"
        print(f"  {label:<36} {seconds * 1e3:9.2f} ms   {ratio:5.2f}x eigsh{verdict}")
        record("robot", f"modes 10, {size * 1e3:g} mm mesh: {key} vs eigsh", baseline_s=t_eigsh,
               candidate_s=seconds, ratio=ratio, target_ratio=target, n_dof=parts.n_dof,
               agreement=agreement)
    print(f"  agreement: {agreement:.1e} relative (f1 {f_total[0]:.9f} Hz)")
    return f_total


def bench_modes_1mm() -> None:
    """10 modes of the robot at the stop pose, on the 25 mm and the thesis' 1 mm mesh: the
    time of each part as a ratio to ``eigsh`` on the same matrices (targets of issue 22)."""
    coarse = _modes_case(0.025)
    fine = _modes_case(0.001)
    print(f"  the meshes agree: f1 ... f3 of 1 mm and 25 mm within "
          f"{np.max(np.abs(fine[:3] / coarse[:3] - 1)):.1e}")


def bench_f1_map() -> None:
    """f1 over 100 poses on the converged 25 mm mesh."""
    import scipy.sparse.linalg

    frame = _frame(0.025)
    grid2 = np.radians(np.linspace(-30, 60, 10))
    grid3 = np.radians(np.linspace(-30, 80, 10))

    def candidate():
        return design.frequency_map(frame, rr.STOP, {1: grid2, 2: grid3}).f1

    t_map, f_map = best_of(candidate, 2)

    def baseline():
        out = np.empty((10, 10))
        for i, a in enumerate(grid2):
            for j, b in enumerate(grid3):
                parts = frame.assemble([rr.STOP[0], a, b])
                value = scipy.sparse.linalg.eigsh(parts.K.tocsc(), k=1, M=parts.M.tocsc(),
                                                  sigma=0.0, return_eigenvectors=False)
                out[i, j] = math.sqrt(value[0]) / (2 * math.pi)
        return out

    t_loop, f_loop = best_of(baseline, 2)
    print(f"robot f1 map, 100 poses, 25 mm mesh ({frame.linear_model(rr.STOP).n_dof} DOF)")
    print(f"  baseline  assemble + scipy eigsh per pose          {t_loop * 1e3:9.1f} ms")
    print(f"  candidate design.frequency_map                     {t_map * 1e3:9.1f} ms   "
          f"ratio {t_loop / t_map:5.2f}x   target < 60 s: {'PASS' if t_map < 60 else 'FAIL'}")
    print(f"  agreement: {np.max(np.abs(f_map / f_loop - 1)):.1e} relative; f1 "
          f"{f_map.min():.4f} ... {f_map.max():.4f} Hz")


def bench_frozen_move() -> None:
    """Motion M1 [*,0,2t1h,1.5] on the frame frozen at the stop pose, RMS over 1 s."""
    import scipy.integrate

    frame = _frame(0.025)
    notation = "[*,0,2t1h,1.5]"

    def candidate():
        frame._models.clear()
        return design.move(frame.posed(rr.STOP), rr.TRAVEL, notation, t_res=1.0)

    t_exact, result = best_of(candidate, 3)
    setup = result.setup
    model = setup.model
    m, c, k = (np.asarray(x) for x in (model.M, model.C, model.K))
    b2 = np.asarray(model.B2) @ rr.TRAVEL
    row = model.output_matrix[model.output_index("sensor")]
    p = result.profile
    accel = p.v_max / p.t_acc
    decel = p.v_max / p.t_dec
    n = m.shape[0]
    minv = np.linalg.inv(m)

    def rhs(t, x):  # the unit profile's theta'' times the combined load column
        a = accel if t < p.t_acc else (-decel if t < p.t_move else 0.0)
        q, v = x[:n], x[n:]
        return np.concatenate([v, minv @ (b2 * a / p.distance - c @ v - k @ q)])

    def baseline():
        start = time.perf_counter()
        x = np.zeros(2 * n)
        pieces = [(0.0, p.t_acc), (p.t_acc, p.t_move), (p.t_move, p.t_move + 1.0)]
        for lo, hi in pieces:
            sol = scipy.integrate.solve_ivp(rhs, (lo, hi), x, method="LSODA", rtol=1e-10,
                                            atol=1e-13, dense_output=True)
            x = sol.y[:, -1]
        grid = np.linspace(p.t_move, p.t_move + 1.0, 10001)
        states = sol.sol(grid)
        acceleration = row @ (minv @ (-c @ states[n:] - k @ states[:n]))
        rms = math.sqrt(np.trapezoid(acceleration**2, grid) / 1.0)
        return rms, time.perf_counter() - start

    t_ivp, (rms_ivp, _) = best_of(baseline, 2)
    print(f"robot frozen-pose move M1 {notation}, {n} modes, residual RMS over 1 s")
    print(f"  baseline  solve_ivp LSODA (plain rhs) + trapezoid  {t_ivp * 1e3:9.1f} ms")
    print(f"  candidate design.move (modes + closed form)        {t_exact * 1e3:9.1f} ms   "
          f"speed-up {t_ivp / t_exact:6.1f}x   target < 1 s: "
          f"{'PASS' if t_exact < 1 else 'FAIL'}")
    print(f"  agreement: RMS a_R {result.rms_acceleration:.6f} vs {rms_ivp:.6f} m/s^2 "
          f"({abs(result.rms_acceleration / rms_ivp - 1):.1e} relative)")


def main() -> None:
    """Run the robot benchmarks."""
    bench_modes_1mm()
    bench_f1_map()
    bench_frozen_move()


if __name__ == "__main__":
    main()
