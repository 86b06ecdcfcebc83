"""The quietest multi-axis move: every input its own S-curve within its own limits.

A move of several inputs (a robot's joints), each with its own profile (the larger
space that :func:`~resvib.design.synchronised.synchronised_move` opens: Ruckig's
time-synchronised trajectory is one point of it), designed for the smallest worst
residual within a frequency band in a given time, by CasADi/IPOPT on the superposed
closed form: mode k's deviation after the move is ``eta_k = sum_i P_ik d_i J_i(lambda_k)``
with input i's participation P_ik, travel d_i and unit spectrum J_i
(:func:`~resvib.design.engine.spectrum`), and its window energy a fixed quadratic form in
the stacked ``[Re J_i; Im J_i]``. The limits are the constraint rows of
:func:`~resvib.design.optimal.shortest_move`, one set per input.

A robot's frequencies change along its path (the thesis robot's f1 from 7.61 Hz at the
start of the Table 4.4 move to 5.48 Hz at its stop): :func:`path_band` gives f1 along the
straight joint-space path and the frequency-error band of the frozen stop-pose model that
covers it (``resvib design --band path``), :func:`pose_updated_check` steps a designed move
on the pose-updated frame (:mod:`resvib.design.pose_updated`) against the frozen one. This
room imports the motion, the modal solver, the systems' frame path, the engine and the
optimal, synchronised and pose-updated rooms.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..errors import ResvibError, check_positive
from ..motion import SCurveProfile, TrapezoidalProfile, shortest_times
from ..parallel import interruptible
from ..solvers.modal import window_kernel
from ..solvers.nlp import InterruptibleNLP
from .engine import ModalResidual, spectrum
from .optimal import (
    FEASIBLE,
    MARGIN,
    ROBUST_POINTS,
    Limits,
    constraint_violation,
    limit_rows,
    within_limits,
)
from .synchronised import MultiAxisMove

__all__ = ["PathBand", "path_band", "pose_updated_check", "quietest_multiaxis"]


# ---------------------------------------------------------------- several inputs
def _axes_weights(engine: ModalResidual, names: Sequence[str]
                  ) -> tuple[np.ndarray, np.ndarray]:
    """The eigenvalues (1/s) and, shape (inputs, eigenvalues), the weights r_k P_ik d_i of
    every input of ``names``, output units per unit spectrum.

    Input i drives eta_k = sum_i P_ik d_i J_i(lambda_k): its weights come from an engine
    of that input's travel alone (the modal data are the model's, so the eigenvalues
    agree).
    """
    rows = []
    for name in names:
        alone = [engine.weights[name] if other == name else 0.0 for other in engine.weights]
        part = ModalResidual(engine.setup, alone, engine.t_res)
        if not np.allclose(part.eigenvalues, engine.eigenvalues, rtol=1e-12, atol=0.0):
            raise ResvibError("the model's eigenvalues differ between its inputs' solvers")
        rows.append(part.output_coefficients * part.participation)
    return engine.eigenvalues, np.array(rows)


def _of_modes(engine: ModalResidual, weights, modes: Sequence[int]):
    """The weights of :func:`_axes_weights` restricted to the modes, stacked input by
    input (the order of :func:`_axes_energy`'s spectra)."""
    keep = np.isin(engine.mode_numbers, modes)
    return weights[0][keep], weights[1][:, keep].ravel()


def _relevant(engine: ModalResidual, weights, seed_times, factors) -> tuple[int, ...]:
    """The modes whose worst residual energy after the seed, on the factors, reaches 1e-8
    of the total's (1e-4 in RMS, as the one-timing optimal keeps)."""
    every = engine.check_modes(None)
    total = max(_axes_energy(_axes_form(engine, _of_modes(engine, weights, every), f),
                             seed_times) for f in factors)
    keep = [mode for mode in every if max(_axes_energy(_axes_form(
        engine, _of_modes(engine, weights, [mode]), f), seed_times) for f in factors)
        >= 1e-8 * total]
    return tuple(keep) or (1,)


def _axes_form(engine: ModalResidual, weights, factor: float
               ) -> tuple[np.ndarray, np.ndarray]:
    """Eigenvalues (scaled by ``factor``) and Q with E = z^T Q z, z = [Re J; Im J] of the
    unit spectra stacked as the weights (:func:`_axes_weights`)."""
    eigenvalues, w = weights
    lam = factor * eigenvalues
    count = w.size // lam.size
    kernel = np.tile(window_kernel(lam, engine.t_res), (count, count))
    h = w.conj()[:, None] * kernel * w[None, :]
    return lam, np.block([[h.real, -h.imag], [h.imag, h.real]])


def _axes_energy(form, xs, backend=np):
    """E = z^T Q z of the inputs' profile times xs (3 for a trapezoid, 5 for an S-curve),
    see :func:`_axes_form`."""
    lam, q = form
    parts = [spectrum(lam, x, "trapezoid" if len(x) == 3 else "scurve", backend) for x in xs]
    if backend is np:
        z = np.concatenate([p[0] for p in parts] + [p[1] for p in parts])
        return float(z @ q @ z)
    z = backend.vertcat(*[p[0] for p in parts], *[p[1] for p in parts])
    return backend.bilin(backend.DM(q), z, z)


def _axis_times(profile, tiny: float) -> list[float]:
    """[t_acc, t_con, t_dec] of a trapezoid, with [t_jerk_acc, t_jerk_dec] (at least tiny)
    of an S-curve, s."""
    times = [profile.t_acc, profile.t_con, profile.t_dec]
    if not isinstance(profile, SCurveProfile):
        return times
    return times + [max(profile.t_jerk_acc, tiny), max(profile.t_jerk_dec, tiny)]


def _start(times: list[float], tiny: float) -> list[float]:
    """Five S-curve times from a trapezoid's three (ramps tiny) or an S-curve's five."""
    return list(times) if len(times) == 5 else [times[0] + 2 * tiny, times[1],
                                                times[2] + 2 * tiny, tiny, tiny]


@interruptible()
def quietest_multiaxis(engine: ModalResidual, limits: Limits, modes: Sequence[int] | None,
                       robust: float, t_move: float, seeds: Sequence[MultiAxisMove],
                       errors: np.ndarray) -> MultiAxisMove:
    """The multi-axis move of the smallest worst residual within +-robust, in t_move.

    Every input has its own S-curve (t_acc, t_con, t_dec and two jerk ramps: five design
    variables per input, within that input's limits, :func:`shortest_move`'s constraint
    rows) and all end at t_move; an input whose own shortest move takes t_move (the
    slowest, when t_move is the time-optimal duration) keeps that move, the only one it
    has. The superposed residual energy of every input's spectrum is bounded at s = 1 and
    at 1 + f delta (f = +-1/4, ..., +-1; every mode scaled) in the epigraph form of
    :func:`quietest_move`, by CasADi ``nlpsol``/IPOPT from the seeds' profiles and from
    symmetric S-curves; candidates and the seeds are ranked by the worst residual RMS on
    ``errors`` (every mode), so the result is never louder there than the best seed.

    Parameters
    ----------
    engine : ModalResidual
        The setup, the travel of every input and the window.
    limits : Limits
        v_max, a_max and jerk of every input (one value for all or one per input), SI.
    modes : sequence of int or None
        1-based modes whose residual the NLP bounds; None: those whose worst residual
        RMS after the first seed reaches 1e-4 of its total within +-robust (9 points).
    robust : float
        delta in (0, 1), dimensionless.
    t_move : float
        The move's duration, s; at least the slowest input's shortest move.
    seeds : sequence of MultiAxisMove
        Starting moves (e.g. Ruckig's time-synchronised one), travels m or rad.
    errors : ndarray
        Frequency errors of the ranking, dimensionless.

    Returns
    -------
    MultiAxisMove
        Every input's profile, ``synchronization`` ``"time"`` (all end at t_move).

    Raises
    ------
    ResvibError
        If t_move is shorter than the slowest input's shortest move.
    """
    import casadi as ca

    if not 0 < robust < 1:
        raise ResvibError(f"robust = {robust!r}: must be in (0, 1) (a fraction, 0.1 = 10 %)")
    names, travels = list(engine.weights), list(engine.weights.values())
    axes = limits.axes(len(travels))
    own = [shortest_times(abs(d), a.v_max, a.a_max, a.jerk) if d else None
           for d, a in zip(travels, axes, strict=True)]
    slowest = max(2 * t[0] + t[1] for t in own if t is not None)
    t_move = check_positive("t_move", t_move)
    if t_move < slowest * (1 - 1e-9):
        raise ResvibError(f"t_move = {t_move!r}: shorter than the slowest input's shortest "
                          f"move ({slowest:.6g} s)")
    tiny = 1e-4 / engine.frequency_hz(1)
    fixed = {i: [t[0], t[1], t[0]] + ([t[2], t[2]] if axes[i].jerk is not None else [])
             for i, t in enumerate(own)
             if t is not None and 2 * t[0] + t[1] >= t_move * (1 - 1e-9)}
    held = {i for i, d in enumerate(travels) if not d}
    free = [i for i in range(len(travels)) if i not in fixed and i not in held]
    moving = [i for i in range(len(travels)) if i not in held]
    every = _axes_weights(engine, [names[i] for i in moving])
    if modes is None:
        seed = [_axis_times(seeds[0].profiles[i], tiny) for i in moving]
        modes = _relevant(engine, every, seed, 1.0 + robust * np.linspace(-1.0, 1.0, 9))
    modes = engine.check_modes(modes)
    weights = _of_modes(engine, every, modes)
    forms = [_axes_form(engine, weights, f) for f in [1.0] + [1.0 + f * robust
                                                             for f in ROBUST_POINTS]]

    def times_of(x):
        out = [fixed.get(i) for i in moving]
        for k, i in enumerate(free):
            out[moving.index(i)] = [x[5 * k + j] for j in range(5)]
        return out

    def energy(xs_moving, backend=np):
        values = [_axes_energy(form, xs_moving, backend) for form in forms]
        return max(values) if backend is np else values

    def move_of(xs_moving) -> MultiAxisMove:
        profiles = []
        for i, d in enumerate(travels):
            if i in held:
                x = [t_move / 2, 0.0, t_move / 2, tiny, tiny]
            else:
                x = within_limits(xs_moving[moving.index(i)], axes[i], abs(d))
                x[1] = max(x[1], 0.0)
            profiles.append(TrapezoidalProfile(d, *x) if len(x) == 3 else SCurveProfile(
                d, x[0], x[1], x[2], min(x[3], 0.5 * x[0]), min(x[4], 0.5 * x[2])))
        return MultiAxisMove(tuple(names), tuple(profiles), "time")

    grid = [_axes_form(engine, weights, 1.0 + e) for e in np.asarray(errors, float)]

    def ranked(move: MultiAxisMove) -> float:
        """Worst residual RMS on the errors (the modes of the NLP), output units."""
        if any(abs(move.profiles[i].t_move - t_move) > 1e-9 * t_move for i in moving):
            return float(np.max(engine.curve(move.signals(), errors,  # axes end apart
                                             modes=modes)["rms_displacement"]))
        xs = [_axis_times(move.profiles[i], 0.0) for i in moving]
        return math.sqrt(max(_axes_energy(form, xs) for form in grid) / engine.t_res)

    best, best_value = None, math.inf
    for seed in seeds:  # a seed within the time competes as it is
        if seed.t_move <= t_move * (1 + 1e-9) and ranked(seed) < best_value:
            best, best_value = seed, ranked(seed)
    if not free:
        return best if best is not None else move_of(times_of([]))
    seed_times = [[_axis_times(s.profiles[i], tiny) for i in moving] for s in seeds
                  if abs(s.t_move - t_move) <= 1e-9 * t_move]
    reference = max([energy(xs) for xs in seed_times] + [0.0]) or 1.0
    x = ca.SX.sym("x", 5 * len(free) + 1)
    symbolic = times_of(x)
    g, lbg, ubg = [], [], []
    for k, i in enumerate(free):
        times = [x[5 * k + j] for j in range(5)]
        rows, low, high = limit_rows(times, axes[i], abs(travels[i]))
        g += rows + [times[0] + times[1] + times[2]]
        lbg += low + [t_move * (1 - MARGIN)]
        ubg += high + [t_move * (1 - MARGIN)]
    count = len(g)
    for value in energy(symbolic, ca):
        g.append(value / reference - x[-1])
        lbg.append(-ca.inf)
        ubg.append(0.0)
    options = {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes",
               "show_eval_warnings": False, "ipopt.max_iter": 400, "ipopt.tol": 1e-12,
               "ipopt.constr_viol_tol": 1e-12, "ipopt.bound_push": 1e-9,
               "ipopt.bound_frac": 1e-9, "ipopt.mu_init": 1e-6}
    solver = InterruptibleNLP("quietest_multiaxis", {"x": x, "f": x[-1], "g": ca.vertcat(*g)},
                              options)
    check = ca.Function("check", [x], [ca.vertcat(*g[:count])])
    lbx = [tiny, 0.0, tiny, tiny, tiny] * len(free) + [0.0]
    starts = [sum((_start(xs[moving.index(i)], tiny) for i in free), []) for xs in seed_times]
    for share in (0.3, 0.4):  # symmetric S-curves of the move's time
        for ramp in (0.1, 0.25, 0.45):
            starts.append([share * t_move, (1 - 2 * share) * t_move, share * t_move,
                           ramp * share * t_move, ramp * share * t_move] * len(free))
    for start in starts:
        start = [max(v, lo) for v, lo in zip(start, lbx, strict=False)]
        result = solver(x0=start + [1.0], lbx=lbx, ubx=[ca.inf] * len(lbx), lbg=lbg,
                        ubg=ubg)
        xs = np.maximum(np.array(result["x"]).ravel(), lbx)
        if constraint_violation(np.array(check(xs)).ravel(), lbg[:count], ubg[:count]) > FEASIBLE:
            continue
        candidate = move_of(times_of(list(xs)))
        value = ranked(candidate)
        if value < best_value:
            best, best_value = candidate, value
    if best is None:
        raise ResvibError(f"no feasible multi-axis design found in t_move = {t_move:.6g} s")
    return best


# ---------------------------------------------------------------- along the path
@dataclass(frozen=True, eq=False)
class PathBand:
    """The first natural frequency along a straight joint-space move, and the band it spans.

    Attributes
    ----------
    poses : ndarray, shape (N, J)
        Joint angles from the start (first) to the stop pose (last), rad.
    f1 : ndarray, shape (N,)
        Undamped f1 at each pose, Hz.
    """

    poses: np.ndarray
    f1: np.ndarray

    @property
    def low(self) -> float:
        """float: Smallest f1 along the path over the stop pose's, minus 1 (dimensionless:
        the frequency error of the frozen stop-pose model it means)."""
        return float(self.f1.min() / self.f1[-1] - 1.0)

    @property
    def high(self) -> float:
        """float: Largest f1 along the path over the stop pose's, minus 1 (dimensionless)."""
        return float(self.f1.max() / self.f1[-1] - 1.0)

    @property
    def band(self) -> float:
        """float: The symmetric frequency-error band of the frozen stop-pose model that
        covers the path, max(|low|, |high|) (dimensionless; ``--band path``)."""
        return max(abs(self.low), abs(self.high))

    @property
    def spread(self) -> float:
        """float: Half the range of f1 about its midpoint, (max - min) / (max + min)
        (dimensionless)."""
        return float(np.ptp(self.f1) / (self.f1.max() + self.f1.min()))

    def to_dict(self) -> dict:
        """``f1_start_hz``, ``f1_stop_hz``, ``f1_min_hz``, ``f1_max_hz`` (Hz), ``low``,
        ``high``, ``band``, ``spread`` (dimensionless) and ``points``.

        Returns
        -------
        dict
        """
        return {"f1_start_hz": float(self.f1[0]), "f1_stop_hz": float(self.f1[-1]),
                "f1_min_hz": float(self.f1.min()), "f1_max_hz": float(self.f1.max()),
                "low": self.low, "high": self.high, "band": self.band,
                "spread": self.spread, "points": int(self.f1.size)}

    def __str__(self) -> str:
        return (f"f1 along the path: {self.f1[0]:.4g} Hz at the start, {self.f1[-1]:.4g} Hz "
                f"at the stop ({self.f1.min():.4g}..{self.f1.max():.4g} Hz over "
                f"{self.f1.size} poses): {100 * self.low:+.1f} to {100 * self.high:+.1f} % "
                f"of the frozen stop pose's, +-{100 * self.spread:.1f} % about the midpoint")


def path_band(system, start: Sequence[float], stop: Sequence[float], points: int = 21
              ) -> PathBand:
    """f1 along the straight joint-space path from ``start`` to ``stop``.

    Parameters
    ----------
    system : Frame3D
        Anything with ``natural_frequencies(count, angles)``.
    start, stop : sequence of float
        Joint angles, rad.
    points : int
        Poses, evenly spaced in the path parameter (>= 2).

    Returns
    -------
    PathBand
    """
    if not hasattr(system, "natural_frequencies"):
        raise ResvibError(f"system = {getattr(system, 'name', system)!r}: has no poses "
                          "(a [frame] model has)")
    if isinstance(points, bool) or not isinstance(points, int) or points < 2:
        raise ResvibError(f"points = {points!r}: must be a whole number >= 2")
    a, b = (np.asarray(v, dtype=float) for v in (start, stop))
    poses = a + np.linspace(0.0, 1.0, points)[:, None] * (b - a)
    f1 = np.array([system.natural_frequencies(1, pose, cache=False)[0] for pose in poses])
    return PathBand(poses, f1)


def pose_updated_check(frame, start: Sequence[float], stop: Sequence[float], move, *,
                       t_res: float = 4.0, dt: float = 0.0025,
                       solution: str = "reduced") -> dict:
    """A designed move on the frame carried along its path, against the frozen stop pose.

    The move (every joint's profile, or one profile every joint follows scaled) is
    stepped on the pose-updated frame (:func:`~resvib.design.pose_updated.path_history`,
    every rigid-motion term) and on the frozen stop pose on the same grid; a design for a
    pose-varying machine is so judged on the machine that moves. Under a second per move
    reduced (the default), seconds to a minute with ``solution="full"``.

    Parameters
    ----------
    frame : Frame3D
        At its zero pose.
    start, stop : sequence of float
        Joint angles, rad.
    move : MultiAxisMove or motion profile
        Per-joint profiles, or the first joint's profile (rad) that the others follow
        scaled to their travels.
    t_res : float
        Residual window, s.
    dt : float
        Time step, s.
    solution : str
        ``reduced`` or ``full`` (:func:`~resvib.design.pose_updated.path_history`).

    Returns
    -------
    dict
        ``pose_updated_rms`` and ``frozen_rms`` (residual RMS of the judged output, its
        unit), ``ratio`` (pose-updated over frozen, dimensionless), ``t_res`` and ``dt``
        (s), ``solution``.
    """
    from ..systems.frame3d_path import FramePath
    from .pose_updated import path_history

    a, b = frame.joint_angles(start), frame.joint_angles(stop)
    travels = b - a
    if isinstance(move, MultiAxisMove):
        profiles = list(move.profiles)
    else:
        scale = travels / travels[0]
        profiles = [_scaled(move, float(s)) for s in scale]
    posed = frame.posed(b)
    updated = path_history(FramePath(posed), travels, profiles, t_res=t_res, dt=dt,
                           solution=solution)
    frozen = path_history(FramePath(posed, ()), travels, profiles, t_res=t_res, dt=dt,
                          frozen=True, solution=solution)
    return {"pose_updated_rms": float(updated.rms_displacement),
            "frozen_rms": float(frozen.rms_displacement),
            "ratio": float(updated.rms_displacement / frozen.rms_displacement)
            if frozen.rms_displacement else math.inf, "t_res": t_res, "dt": dt,
            "solution": solution}


def _scaled(profile, factor: float):
    """A trapezoid or S-curve of the same times and ``factor`` times the travel."""
    if isinstance(profile, SCurveProfile):
        return SCurveProfile(factor * profile.distance, profile.t_acc, profile.t_con,
                             profile.t_dec, profile.t_jerk_acc, profile.t_jerk_dec)
    return TrapezoidalProfile(factor * profile.distance, profile.t_acc, profile.t_con,
                              profile.t_dec)
