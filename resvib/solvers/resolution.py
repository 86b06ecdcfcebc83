"""Whether a time step resolves a move: the one check of every time-stepped answer.

A fixed-step integrator (RK4, Newmark, the pose-updated Newmark of
:mod:`resvib.design.pose_updated`) answers quietly wrong when its step ``dt`` cannot see the
move or the mode that carries the residual: at ``dt`` = 1.9 s on a 2 s move Newmark's window
RMS is 14.6 times the exact one, at ``dt`` = 2 s on a 1.5 s pose-updated move 96 times.
:func:`check_resolution` refuses such a step, naming it and the largest step the rules
accept:

phase rule
    ``dt <= PHASE_FRACTION * (the shortest phase between the profile's breaks)``: a phase
    (an acceleration, constant-speed or deceleration interval, s) is sampled by at least
    1 / PHASE_FRACTION = 4 steps (breaks closer than 1e-9 of the move apart are one break).
mode rule
    the scheme's relative period error for the highest mode that carries the residual is at
    most :data:`PERIOD_ERROR` (1 %): for the average-acceleration Newmark rule
    ``omega dt / (2 arctan(omega dt / 2)) - 1 <= 0.01``, i.e. ``dt f <= 0.055``; for RK4
    ``dt f <= 0.195``. The period error is computed from the scheme's own one-step
    amplification (Newmark with any ``gamma``; RK4's polynomial), not from a series. The
    callers pass the mode that times the move (f1, or the timing frequency): on the thesis
    chain, ``dt f1 = 0.052`` (just inside) gives the window RMS 2.8 % high, 0.104 gives
    11 %.

The rules are not error bounds of the answer (a step inside them can still be a few per
cent off; :func:`resvib.design.move` with ``method="exact"`` is the reference), only the
line beyond which the answer is not one.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ..errors import ResvibError

__all__ = ["PERIOD_ERROR", "PHASE_FRACTION", "check_resolution", "period_error"]

#: The largest step as a fraction of the shortest phase of the move (dimensionless).
PHASE_FRACTION = 0.25
#: The largest relative period error of the scheme for a mode that carries the residual
#: (dimensionless).
PERIOD_ERROR = 0.01


def period_error(method: str, omega_h: float, gamma: float = 0.0) -> float:
    """The relative period error of one undamped mode stepped by ``method``.

    Parameters
    ----------
    method : {"newmark", "rk4"}
        The scheme.
    omega_h : float
        omega dt, rad (omega the mode's angular frequency, rad/s; dt the step, s).
    gamma : float, optional
        Newmark's amplitude decay factor (dimensionless), alpha = (1 + gamma)^2 / 4,
        delta = 1/2 + gamma.

    Returns
    -------
    float
        T_numerical / T - 1, dimensionless (inf where the scheme's step turns the mode by
        half a period or more, or does not oscillate).
    """
    if omega_h <= 0.0:
        return 0.0
    if method == "rk4":
        z = 1j * omega_h
        turn = float(np.angle(1 + z * (1 + z * (1 / 2 + z * (1 / 6 + z / 24)))))
    else:
        alpha, delta = (1.0 + gamma) ** 2 / 4.0, 0.5 + gamma
        w2, h = omega_h**2, 1.0
        # state [q, h q', h^2 q''] of q'' = -omega^2 q: the step's amplification matrix
        lhs = np.array([[1.0, 0.0, -alpha], [0.0, 1.0, -delta], [w2, 0.0, 1.0]])
        rhs = np.array([[1.0, h, 0.5 - alpha], [0.0, 1.0, 1.0 - delta], [0.0, 0.0, 0.0]])
        values = np.linalg.eigvals(np.linalg.solve(lhs, rhs))
        values = values[np.abs(values) > 1e-6 * np.max(np.abs(values))]  # not the spurious 0
        turn = float(np.max(np.abs(np.angle(values))))
    if not turn > 0.0:
        return float("inf")
    return omega_h / turn - 1.0


def _largest_step(method: str, omega: float, gamma: float) -> float:
    """The largest dt (s) whose period error for ``omega`` (rad/s) is PERIOD_ERROR."""
    lo, hi = 0.0, 3.0 / omega  # omega h = 3 is beyond the bound of both schemes
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if period_error(method, omega * mid, gamma) <= PERIOD_ERROR \
            else (lo, mid)
    return lo


def check_resolution(method: str, dt: float, breaks: Sequence[float] = (),
                     frequencies_hz: Sequence[float] = (), *, gamma: float = 0.0,
                     option: str = "dt", exact: bool = True) -> None:
    """Refuse a step that cannot resolve the move's phases or its residual's modes.

    Parameters
    ----------
    method : {"newmark", "rk4", "cvodes", "exact"}
        The integrator; only the fixed-step ones (``newmark``, ``rk4``) are checked.
    dt : float
        The step, s.
    breaks : sequence of float
        The profile's breaks (s): where the move's phases start and end.
    frequencies_hz : sequence of float
        The modes that carry the residual, Hz (the highest decides).
    gamma : float, optional
        Newmark's amplitude decay factor (dimensionless).
    option : str, optional
        The step's name in the message (``--dt`` on the command line).
    exact : bool, optional
        Whether the message may point to ``method exact`` (the closed form needs no step).

    Raises
    ------
    ResvibError
        Naming the step, its value, the rule and the largest step it accepts.
    """
    if method not in ("newmark", "rk4"):
        return
    points = np.unique(np.asarray(breaks, dtype=float))
    if points.size >= 2:
        span = float(points[-1] - points[0])
        gaps = np.diff(points)
        gaps = gaps[gaps > 1e-9 * max(span, 1.0)]
        if gaps.size and dt > PHASE_FRACTION * float(gaps.min()) * (1 + 1e-12):
            shortest = float(gaps.min())
            raise ResvibError(
                f"{option} = {dt:g} s: cannot resolve the move, whose shortest phase lasts "
                f"{shortest:.4g} s (the step must be at most {PHASE_FRACTION:g} of it, "
                f"{option} <= {PHASE_FRACTION * shortest:.4g} s)")
    positive = [float(f) for f in frequencies_hz if np.isfinite(f) and f > 0.0]
    if positive:
        f = max(positive)
        omega = 2.0 * np.pi * f
        error = period_error(method, omega * dt, gamma)
        if error > PERIOD_ERROR:
            shown = "more than half a period" if not np.isfinite(error) else \
                f"{100 * error:.3g} %"
            raise ResvibError(
                f"{option} = {dt:g} s: {method} cannot resolve the mode at {f:.4g} Hz that "
                f"carries the residual (dt f = {dt * f:.3g}; its period error would be "
                f"{shown}, the bound is {100 * PERIOD_ERROR:g} %): use {option} <= "
                f"{_largest_step(method, omega, gamma):.4g} s"
                + (", or method exact" if exact else ""))
