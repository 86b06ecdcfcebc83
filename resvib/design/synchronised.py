"""Multi-axis moves: every driven input its own time-optimal profile, synchronised.

A move of several axes (a robot's joints) under per-axis limits, as a time-optimal
planner such as Ruckig plans it, in closed form (:func:`~resvib.motion.shortest_times`,
:func:`~resvib.motion.stretched_times`):

- ``"time"``: every axis ends when the slowest does; the others keep their acceleration
  and jerk limits and cruise slower (Ruckig's default);
- ``"phase"``: every axis follows the slowest one's profile scaled by its travel (a
  straight line in joint space); where a scaled profile would break an axis' limits,
  time synchronisation is used, as Ruckig does;
- ``"none"``: each axis its own shortest move.

:meth:`MultiAxisMove.signals` gives each input's position; the modal-residual engine
superposes their deviations (:meth:`resvib.design.engine.ModalResidual.deviation` takes
a mapping of input to signal). This room imports the motion, the errors and the signals.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ..errors import ResvibError
from ..motion import (
    SCurveProfile,
    TrapezoidalProfile,
    full_speed_time,
    shortest_times,
    stretched_times,
)
from ..signals import PiecewisePolynomial

if TYPE_CHECKING:
    from .optimal import Limits

__all__ = ["SYNCHRONIZATIONS", "MultiAxisMove", "axis_limits", "ruckig_profile",
           "synchronised_move"]

#: The synchronisations offered, as Ruckig names them (lower case).
SYNCHRONIZATIONS = ("time", "phase", "none")

_LIMIT_TOLERANCE = 1e-12  # relative excess of a scaled profile over an axis' limit


def axis_limits(count: int, v_max, a_max, jerk=None
                ) -> tuple[tuple[float, ...], tuple[float, ...], tuple[float | None, ...]]:
    """Per-axis limits from one value for all axes or one per axis.

    Parameters
    ----------
    count : int
        Number of axes.
    v_max, a_max : float or sequence of float
        Largest speed (m/s or rad/s) and acceleration (m/s^2 or rad/s^2), > 0.
    jerk : float, sequence of float or None
        Largest jerk (m/s^3 or rad/s^3), > 0; None: unlimited (trapezoids). Either
        every axis has a jerk limit or none.

    Returns
    -------
    tuple of tuple
        (v_max, a_max, jerk), one value per axis each (SI units as given).

    Raises
    ------
    ResvibError
        If a list has neither one nor ``count`` values, or a value is not positive.
    """
    out = []
    for name, value in (("v_max", v_max), ("a_max", a_max), ("jerk", jerk)):
        values = list(value) if isinstance(value, (list, tuple, np.ndarray)) else [value]
        if len(values) not in (1, count):
            raise ResvibError(f"{name} = {value!r}: give one value for all axes or one per "
                              f"axis ({count})")
        values = values * count if len(values) == 1 else values
        if name == "jerk" and any(v is None for v in values) and any(
                v is not None for v in values):
            raise ResvibError(f"jerk = {value!r}: every axis or none has a jerk limit")
        for v in values:
            if v is not None and not float(v) > 0:
                raise ResvibError(f"{name} = {value!r}: every value must be positive")
        out.append(tuple(None if v is None else float(v) for v in values))
    return out[0], out[1], out[2]


@dataclass(frozen=True)
class MultiAxisMove:
    """A rest-to-rest move of several axes, each with its own profile.

    Attributes
    ----------
    inputs : tuple of str
        The axes' names.
    profiles : tuple of TrapezoidalProfile or SCurveProfile
        One per axis, travel in m or rad, times in s.
    synchronization : str
        ``"time"``, ``"phase"`` or ``"none"``: what was planned (``"phase"`` asked for
        becomes ``"time"`` where a scaled profile would break a limit).
    """

    inputs: tuple[str, ...]
    profiles: tuple[TrapezoidalProfile | SCurveProfile, ...]
    synchronization: str

    @property
    def t_move(self) -> float:
        """float: The move's duration (the longest axis), s."""
        return max(p.t_move for p in self.profiles)

    @property
    def distances(self) -> tuple[float, ...]:
        """tuple of float: Each axis' travel, m or rad."""
        return tuple(p.distance for p in self.profiles)

    def profile(self, name: str) -> TrapezoidalProfile | SCurveProfile:
        """The profile of one axis.

        Parameters
        ----------
        name : str
            The axis.

        Returns
        -------
        TrapezoidalProfile or SCurveProfile
            m or rad, s.
        """
        if name not in self.inputs:
            raise ResvibError(f"name = {name!r}: the axes are {', '.join(self.inputs)}")
        return self.profiles[self.inputs.index(name)]

    def signals(self) -> dict[str, PiecewisePolynomial]:
        """Each axis' position from rest, ending in its hold (what the engine superposes).

        Returns
        -------
        dict of str to PiecewisePolynomial
            m or rad against s.
        """
        return {name: _held_until(p.as_piecewise(), self.t_move)
                for name, p in zip(self.inputs, self.profiles, strict=True)}


def _held_until(signal: PiecewisePolynomial, end: float) -> PiecewisePolynomial:
    """The signal with its last piece (the hold) starting at ``end`` (s) or later.

    The engine measures each input's deviation at the start of its last piece; an axis
    that arrives before the others holds still until the move's end, so that every
    input's deviation is taken at the same time and they superpose.
    """
    start = float(signal.breaks[-2])
    if start >= end * (1 - 1e-12):
        return signal
    hold = signal.coefficients[-1:]
    breaks = np.concatenate([signal.breaks[:-1], [end, end + max(end, 1.0)]])
    return PiecewisePolynomial(breaks, np.vstack([signal.coefficients, hold]),
                               before=signal.before)


def _profile(distance, times, jerk):
    t_acc, t_con, t_jerk = times
    if jerk is None:
        return TrapezoidalProfile(distance, t_acc, t_con, t_acc)
    return SCurveProfile(distance, t_acc, t_con, t_acc, t_jerk, t_jerk)


def _within(distance, times, v_max, a_max, jerk) -> bool:
    """Whether the profile of these times and this travel keeps the limits."""
    t_acc, t_con, t_jerk = times
    speed = abs(distance) / full_speed_time(t_acc, t_con, t_acc)
    acceleration = speed / (t_acc - t_jerk)
    ok = speed <= v_max * (1 + _LIMIT_TOLERANCE) and acceleration <= a_max * (
        1 + _LIMIT_TOLERANCE)
    if jerk is not None and t_jerk > 0:
        ok = ok and acceleration / t_jerk <= jerk * (1 + _LIMIT_TOLERANCE)
    return ok


def synchronised_move(distances: Sequence[float], v_max, a_max, jerk=None,
                      synchronization: str = "time",
                      inputs: Sequence[str] | None = None) -> MultiAxisMove:
    """The time-optimal multi-axis move under per-axis limits, in closed form.

    Each axis' shortest move is :func:`~resvib.motion.shortest_times`; the move takes the
    longest of them. With ``"time"`` every other axis gets the profile of that duration
    that keeps its acceleration and jerk at their limits
    (:func:`~resvib.motion.stretched_times`), Ruckig's time-synchronised trajectory; with
    ``"phase"`` the slowest axis' profile scaled by each travel where it keeps every
    axis' limits (else ``"time"``); with ``"none"`` each axis' own shortest move. An axis
    that does not move holds still (a profile of zero travel).

    Parameters
    ----------
    distances : sequence of float
        Each axis' travel, m or rad; not all zero.
    v_max, a_max : float or sequence of float
        Largest speed (m/s, rad/s) and acceleration (m/s^2, rad/s^2): one for all axes or
        one per axis.
    jerk : float, sequence of float or None
        Largest jerk, m/s^3 (rad/s^3); None: trapezoids.
    synchronization : {"time", "phase", "none"}
        How the axes are synchronised.
    inputs : sequence of str, optional
        The axes' names (default ``axis1``, ``axis2``, ...).

    Returns
    -------
    MultiAxisMove

    Raises
    ------
    ResvibError
        For an unknown synchronisation, limits of the wrong count, or no travel.

    Examples
    --------
    >>> move = synchronised_move([1.0, 0.5], 1.0, 2.0)
    >>> round(move.t_move, 12), [round(p.t_move, 12) for p in move.profiles]
    (1.5, [1.5, 1.5])
    """
    if synchronization not in SYNCHRONIZATIONS:
        raise ResvibError(f"synchronization = {synchronization!r}: must be one of "
                          f"{', '.join(SYNCHRONIZATIONS)}")
    distances = [float(d) for d in distances]
    count = len(distances)
    names = tuple(inputs) if inputs is not None else tuple(
        f"axis{i}" for i in range(1, count + 1))
    if len(names) != count:
        raise ResvibError(f"inputs = {inputs!r}: one name per travel ({count})")
    vs, accs, jerks = axis_limits(count, v_max, a_max, jerk)
    own = [shortest_times(d, v, a, j) if d else None
           for d, v, a, j in zip(distances, vs, accs, jerks, strict=True)]
    if all(t is None for t in own):
        raise ResvibError(f"distances = {distances!r}: no axis moves")
    durations = [-1.0 if t is None else 2 * t[0] + t[1] for t in own]
    slowest = max(range(count), key=durations.__getitem__)
    t_move = durations[slowest]
    times = [None] * count
    if synchronization == "phase":
        ratio = [d / distances[slowest] for d in distances]
        if all(_within(r * distances[slowest], own[slowest], v, a, j)
               for r, v, a, j in zip(ratio, vs, accs, jerks, strict=True)):
            times = [own[slowest]] * count
        else:
            synchronization = "time"
    for i, d in enumerate(distances):
        if times[i] is not None:
            continue
        if not d:  # holds still: the slowest axis' times with no travel
            times[i] = own[slowest]
        elif synchronization == "none" or i == slowest:
            times[i] = own[i]
        else:
            times[i] = stretched_times(d, t_move, vs[i], accs[i], jerks[i])
    profiles = tuple(_profile(d, t, j) for d, t, j in zip(distances, times, jerks,
                                                          strict=True))
    return MultiAxisMove(names, profiles, synchronization)


def ruckig_profile(travel: float, limits: Limits) -> SCurveProfile | TrapezoidalProfile:
    """Ruckig's time-optimal rest-to-rest move as a profile (needs ``ruckig``).

    Ruckig plans a seven-phase jerk-limited move (a trapezoid when the jerk is
    unlimited); its phase durations become an :class:`~resvib.motion.SCurveProfile`,
    checked against Ruckig's own positions at 200 times (to 1e-9 of the travel).

    Parameters
    ----------
    travel : float
        Travel, m or rad (nonzero).
    limits : Limits
        v_max, a_max and the jerk (infinite when None), SI units of the travel.

    Returns
    -------
    SCurveProfile or TrapezoidalProfile
        The latter without a jerk limit.

    Raises
    ------
    ResvibError
        If ruckig is not installed, or its trajectory is not of the seven-phase form.
    """
    try:
        from ruckig import InputParameter, Result, Ruckig, Trajectory
    except ImportError:
        raise ResvibError("ruckig is not installed (pip install ruckig, or the bench "
                          "extra: pip install -e '.[bench]')") from None
    if not travel:
        raise ResvibError("travel = 0: nothing to move")
    data = InputParameter(1)
    data.current_position, data.current_velocity, data.current_acceleration = [0.0], [0.0], \
        [0.0]
    data.target_position, data.target_velocity, data.target_acceleration = [float(travel)], \
        [0.0], [0.0]
    data.max_velocity, data.max_acceleration = [limits.v_max], [limits.a_max]
    data.max_jerk = [math.inf if limits.jerk is None else limits.jerk]
    trajectory = Trajectory(1)
    if Ruckig(1).calculate(data, trajectory) not in (Result.Working, Result.Finished):
        raise ResvibError("ruckig found no trajectory for these limits")
    phases = trajectory.profiles[0][0]
    t = list(phases.t)
    if not any(phases.j):  # unlimited jerk: Ruckig's second-order profile, three phases
        profile = TrapezoidalProfile(travel, t[0], t[1], t[2])
    else:
        profile = SCurveProfile(travel, t[0] + t[1] + t[2], t[3], t[4] + t[5] + t[6], t[0],
                                t[4])
    times = np.linspace(0.0, trajectory.duration, 200)
    theirs = np.array([trajectory.at_time(v)[0][0] for v in times])
    if np.max(np.abs(theirs - profile.position(times))) > 1e-9 * abs(travel):
        raise ResvibError("ruckig's trajectory is not a seven-phase S-curve here")
    return profile
