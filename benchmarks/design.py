"""Motion-design benchmarks (issue 11): speed targets and the comparison with Ruckig.

1. A robustness curve of 61 frequency errors for the 4-mode thesis chain in closed form
   (:func:`resvib.design.robustness`), against building the stiffened model and
   computing the move for every error. Target < 50 ms.
2. An optimal two-mode design (the shortest move with the residual RMS of modes 1 and 2
   <= epsilon within +-10 %, CasADi/IPOPT, multi-start) against a brute-force grid of
   trapezoids judged by the batched closed form. Target < 5 s.
3. Shaper coefficients: microseconds for the closed forms (ZV ... MZV); the damped EI
   family solves its design equations once (then cached).
4. Ruckig (the ``ruckig`` package, optional: ``pip install -e '.[bench]'``) time-optimal
   moves, alone and followed by ZV and ZVD, against ``resvib design`` (the thesis rule
   and the optimal design) on the thesis chain, the steel link and a composite link, at
   the limits of the design study: move time and residual RMS side by side.
5. Time-optimal moves in closed form (issue 20, item 0): the shortest trapezoid and
   seven-phase S-curve (times, then a profile object, then a profile evaluated), and the
   time-synchronised three-joint robot move, against a fresh Ruckig ``calculate``.
   Targets: the times within 5x of Ruckig's, a profile object under 20 us.
6. The multi-axis robot move (issue 20, item 4): the thesis robot frozen at its stop pose
   (80 modes), v 3, a 10, j 200, 0,-30,-30 -> 60,30,50 deg: Ruckig's time-synchronised
   trajectory (its own phases, read back and checked to 1e-9) against ``resvib design
   --sync time``'s optimal row of per-joint S-curves in the same time, worst residual over
   41 points in +-10 % (every mode scaled). Target: a tie on time, >= 1.2x quieter.

Run ``python -m benchmarks.design``. Timings are wall-clock on this machine.
"""

from __future__ import annotations

import math

import numpy as np

from resvib.design import (
    SHAPERS,
    Limits,
    ModalResidual,
    motion_setup,
    move,
    robustness,
    shaper,
    shortest_move,
)
from resvib.io import load_system
from resvib.model import LinearModel
from resvib.motion import trapezoidal_batch
from resvib.signals import PiecewiseBatch

from .timing import best_of, record

__all__ = ["main"]

_PROFILE = "[1.0403,0,0.9597,2]"


def bench_robustness() -> None:
    """61-point robustness curve of the thesis chain: closed form vs a model per point."""
    chain = load_system("thesis-chain")
    model = chain.linear_model()
    errors = np.linspace(-0.3, 0.3, 61)

    def per_point():
        out = []
        for e in errors:
            s = 1 + e
            scaled = LinearModel(model.M, s * model.C, s**2 * model.K, s**2 * model.B0,
                                 s * model.B1, model.B2, model.input_names, model.output_matrix,
                                 model.output_names)
            out.append(move(scaled, 0.05, _PROFILE).rms_displacement)
        return np.array(out)

    slow, reference = best_of(per_point, 3)
    fast, curve = best_of(lambda: robustness(chain, 0.05, _PROFILE, errors), 5)
    agree = np.max(np.abs(curve.rms_displacement / reference - 1))
    print(f"robustness curve, 61 errors, 4-mode chain (target < 50 ms)\n"
          f"  baseline  a stiffened model and a move per error   {slow * 1e3:10.3f} ms\n"
          f"  candidate closed form (time-stretched, batched)    {fast * 1e3:10.3f} ms   "
          f"speed-up {slow / fast:7.1f}x, agree to {agree:.1e}, "
          f"{'met' if fast < 0.05 else 'MISSED'}")


def bench_optimal() -> None:
    """Optimal two-mode design vs a brute-force grid of trapezoids (batched closed form)."""
    chain = load_system("thesis-chain")
    engine = ModalResidual(motion_setup(chain), 0.05)
    limits = Limits(0.05, 0.1)
    epsilon = 2e-4
    errors = np.linspace(-0.1, 0.1, 9)

    def optimal():
        return shortest_move(engine, limits, residual_modes=[1, 2], max_residual=epsilon,
                             robust=0.1)

    def grid():
        axis = np.linspace(0.3, 2.0, 35)
        ta, tc, td = (v.ravel() for v in np.meshgrid(axis, np.linspace(0, 1.0, 21), axis))
        vp = 0.05 / (0.5 * ta + tc + 0.5 * td)
        ok = (vp <= limits.v_max) & (vp / ta <= limits.a_max) & (vp / td <= limits.a_max)
        ta, tc, td = ta[ok], tc[ok], td[ok]
        worst = np.zeros(ta.size)
        batch = trapezoidal_batch(0.05, ta, tc, td)
        solver = engine.solver
        for e in errors:  # every mode scaled: the stretched batch, modes 1 and 2 counted
            s = 1 + e
            stretched = PiecewiseBatch(batch.breaks * s, batch.coefficients
                                       * s ** -np.arange(3), batch.before)
            state = solver.motion_end_state(stretched) - solver.rest_state(
                stretched.coefficients[:, -1, 0])
            eta = state @ np.linalg.inv(solver.full[1]).T
            energy, _ = engine.energy(eta, np.full(eta.shape, s), modes=[1, 2])
            worst = np.maximum(worst, np.sqrt(energy / engine.t_res))
        feasible = worst <= epsilon
        best = np.argmin(np.where(feasible, ta + tc + td, np.inf))
        return ta[best] + tc[best] + td[best]

    slow, t_grid = best_of(grid, 1)
    fast, profile = best_of(optimal, 2)
    print(f"optimal two-mode design, residual <= {epsilon:g} m within +-10 % (target < 5 s)\n"
          f"  baseline  grid of {35 * 21 * 35} trapezoids (0.05 s steps), batched "
          f"{slow:8.3f} s    shortest t_m {t_grid:.4f} s\n"
          f"  candidate CasADi/IPOPT, multi-start, trapezoids and S-curves   "
          f"{fast:8.3f} s    t_m {profile.t_move:.4f} s ({t_grid - profile.t_move:.3f} s "
          f"shorter), {'met' if fast < 5 else 'MISSED'}")


def bench_shapers() -> None:
    """Time to build each shaper (closed forms; EI family after its one design solve)."""
    print("shaper coefficients, f = 2 Hz, zeta = 0.05 (target: microseconds)")
    for name in SHAPERS:
        first, _ = best_of(lambda n=name: shaper(n, 2.0, 0.05), 1)
        calls = 2000
        later, _ = best_of(lambda n=name, c=calls: [shaper(n, 2.0, 0.05) for _ in range(c)],
                           3)
        print(f"  {name:<9} first call {first * 1e6:10.1f} us   then {later / calls * 1e6:8.1f} "
              "us per call")


def bench_ruckig() -> None:
    """Ruckig alone and shaped against resvib's rule and optimal design."""
    try:
        import ruckig  # noqa: F401
    except ImportError:
        print("Ruckig comparison skipped: the optional ruckig package is not installed "
              "(pip install -e '.[bench]')")
        return
    from resvib.design import design, ruckig_profile
    from resvib.thesis.design_results import STUDY_CASES

    print("Ruckig (time-optimal, no model of the structure) vs resvib design, same limits;"
          " RMS of the judged output (m or rad), worst within +-10 % frequency error")
    for name in ("chain", "steel link", "composite [0/90]"):
        model, _, travel, limits = STUDY_CASES[name]
        system = load_system(model)
        travel = math.radians(travel) if motion_setup(system).rotational else travel
        for jerk in (None, "jerk"):
            lim = limits if jerk is None else Limits(limits.v_max, limits.a_max,
                                                     10 * limits.a_max)
            table = design(system, travel, lim, methods=["rule", "optimal"])
            engine = ModalResidual(motion_setup(system), travel)
            errors = table.curves["errors"]
            base = ruckig_profile(travel, lim)
            f1, z1 = engine.frequency_hz(1), engine.damping_ratio(1)
            rows = [("ruckig", base)] + [(f"ruckig+{k}", shaper(k, f1, z1).shape(base))
                                         for k in ("zv", "zvd")]
            head = f"  {name}, v_max {lim.v_max:g}, a_max {lim.a_max:g}" + (
                f", jerk {lim.jerk:g}" if lim.jerk else "")
            print(head)
            worst = {}
            for method, profile in rows:
                _, signal = engine.signal(profile)
                values = engine.curve(signal, errors)["rms_displacement"]
                worst[method] = float(values.max())
                print(f"    {method:<22} t_m {profile.t_move:8.4f} s  RMS "
                      f"{values[errors.size // 2]:10.3e}  worst {values.max():10.3e}")
            for row in table.rows:
                label = "resvib " + ("rule" if row.method == "rule" else
                                     "optimal (as the rule)")
                print(f"    {label:<22} t_m {row.profile.t_move:8.4f} s  RMS "
                      f"{row.rms_displacement:10.3e}  worst {row.rms_worst:10.3e}")
            for method in ("ruckig+zv", "ruckig+zvd"):  # as quiet as Ruckig shaped, sooner
                row = design(system, travel, lim, methods=["optimal"],
                             max_residual=worst[method]).rows[0]
                print(f"    {'resvib <= ' + method:<22} t_m {row.profile.t_move:8.4f} s  RMS "
                      f"{row.rms_displacement:10.3e}  worst {row.rms_worst:10.3e}")


def bench_closed_form() -> None:
    """The closed-form time-optimal moves against a fresh Ruckig calculate."""
    from resvib.design import synchronised_move
    from resvib.motion import shortest_profile, shortest_times

    calls = 20000
    joints = [math.radians(v) for v in (60.0, 60.0, 80.0)]

    def per_call(function) -> float:
        best, _ = best_of(lambda: [function() for _ in range(calls)], 3)
        return best / calls

    print("time-optimal moves in closed form, d = 1.047 rad, v 3, a 10, j 200 "
          "(targets: within 5x of Ruckig, a profile under 20 us)")
    figures = {
        "trapezoid times": per_call(lambda: shortest_times(1.0471975511965976, 3.0, 10.0)),
        "S-curve times": per_call(lambda: shortest_times(1.0471975511965976, 3.0, 10.0,
                                                          200.0)),
        "S-curve profile": per_call(lambda: shortest_profile(1.0471975511965976, 3.0, 10.0,
                                                              200.0)),
        "S-curve profile evaluated": per_call(lambda: shortest_profile(
            1.0471975511965976, 3.0, 10.0, 200.0).position(0.3)),
        "robot, time-synchronised (3 joints)": per_call(lambda: synchronised_move(
            joints, 3.0, 10.0, 200.0)),
    }
    try:
        import ruckig
    except ImportError:
        ruckig = None
    if ruckig is not None:
        for label, dofs, target in (("Ruckig calculate (1 axis)", 1, [1.0471975511965976]),
                                    ("Ruckig calculate (robot, 3 joints)", 3, joints)):
            def plan(dofs=dofs, target=target):
                data = ruckig.InputParameter(dofs)
                data.current_position, data.target_position = [0.0] * dofs, target
                data.max_velocity, data.max_acceleration = [3.0] * dofs, [10.0] * dofs
                data.max_jerk = [200.0] * dofs
                trajectory = ruckig.Trajectory(dofs)
                ruckig.Ruckig(dofs).calculate(data, trajectory)
                return trajectory
            figures[label] = per_call(plan)
    for label, seconds in figures.items():
        print(f"  {label:<38} {seconds * 1e6:8.2f} us")
        record("closed-form moves", label, seconds=seconds)


def bench_multiaxis() -> None:
    """Ruckig's time-synchronised robot move against the optimal per-joint design."""
    import time

    from resvib.design import design, synchronised_move

    start, stop = np.radians([0.0, -30.0, -30.0]), np.radians([60.0, 30.0, 50.0])
    travel = stop - start
    setup = load_system("thesis-robot").motion_setup(pose=stop, modes=80)
    engine = ModalResidual(setup, travel)
    errors = np.linspace(-0.1, 0.1, 41)
    began = time.perf_counter()
    table = design(setup, travel, Limits(3.0, 10.0, 200.0), methods=["rigid", "optimal"],
                   synchronization="time", modes=80)
    seconds = time.perf_counter() - began
    rows = {row.method: row for row in table.rows}
    print("robot, v 3, a 10, j 200, Table 4.4 move, 80 modes; worst within +-10 % (41 points)")
    try:
        import ruckig
    except ImportError:
        ruckig = None
    if ruckig is not None:  # Ruckig's own trajectory, sampled against resvib's rigid row
        data = ruckig.InputParameter(3)
        data.current_position, data.target_position = [0.0] * 3, list(travel)
        data.max_velocity, data.max_acceleration, data.max_jerk = [3.0] * 3, [10.0] * 3, \
            [200.0] * 3
        trajectory = ruckig.Trajectory(3)
        ruckig.Ruckig(3).calculate(data, trajectory)
        times = np.linspace(0.0, trajectory.duration, 300)
        theirs = np.array([trajectory.at_time(float(t))[0] for t in times])
        ours = np.array([[p.position(t) for p in rows["rigid"].move.profiles] for t in times])
        print(f"  Ruckig duration {trajectory.duration:.6f} s; resvib rigid differs by "
              f"{np.max(np.abs(theirs - ours)):.1e} rad at most")
    ruckig_worst = float(engine.curve(synchronised_move(
        travel, 3.0, 10.0, 200.0, "time", setup.inputs).signals(), errors)[
        "rms_displacement"].max())
    for label, row in (("Ruckig (time-synchronised)", rows["rigid"]),
                       ("resvib optimal, per joint", rows["optimal"])):
        print(f"  {label:<28} t_m {row.move.t_move:.6f} s  RMS {row.rms_displacement:.4e}  "
              f"worst {row.rms_worst:.4e} m")
    ratio = ruckig_worst / rows["optimal"].rms_worst
    print(f"  quieter than Ruckig in the worst case: {ratio:.3f}x (target 1.2x), "
          f"design {seconds:.1f} s")
    record("multi-axis robot", "design --sync time (rigid, optimal)", seconds=seconds)


def main() -> None:
    """Run the design benchmarks."""
    bench_multiaxis()
    bench_closed_form()
    bench_robustness()
    bench_optimal()
    bench_shapers()
    bench_ruckig()


if __name__ == "__main__":
    main()
