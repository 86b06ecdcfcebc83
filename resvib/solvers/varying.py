"""Newmark's method for a linear system whose matrices change along the run.

M(t) q'' + C(t) q' + K(t) q = f(t), as a flexible machine moving along a commanded path
has it (:class:`resvib.systems.frame3d_path.FramePath`, stepped by
:func:`resvib.design.pose_updated.pose_updated_move`). The system is anything with
``n_dof``, ``matrices(time, side) -> (M, C, K)`` and ``load(time, side) -> f`` (sparse or
dense, SI); ``side`` is -1 for the left limit at ``time`` and +1 for the right limit,
which differ only at the breaks of the commanded motion (where an acceleration jumps).

:class:`ScheduledSystem` is such a system from callables of a schedule's state (a
:class:`ProfileSchedule`: the positions, velocities and accelerations of motion profiles
at the times of the run): an exact part evaluated at every call, a slowly varying part
evaluated at anchors and interpolated linearly in time between them, and the load. The
builder of a system supplies the callables and stays above the solvers
(:mod:`resvib.solvers.reduced` is the room kept for the reduced form).

Each step is the step of :func:`resvib.solvers.stepping.newmark_update` (thesis eq.
2.36-2.38) with the matrices and the load of its end time t_{n+1}: equilibrium at
every sample with the Newmark kinematics between them, i.e. the trapezoidal rule on the
first-order form, second order for smooth coefficients. The effective stiffness
a0 M + a1 C + K is LU-factored (SuperLU) whenever the matrices are re-evaluated.

``update_every = k`` evaluates the matrices every k steps and interpolates them
linearly in time in between (the load at every step), which saves the evaluations,
not the factorizations.

Breaks. With ``breaks=None`` the load and the matrices are sampled right-continuously on
the grid, the convention of :func:`resvib.solvers.stepping.newmark` (a jump of the
acceleration inside a step then costs first order). With ``breaks`` given, the grid is
split at every break inside the run (a break within 1e-9 steps of a grid time moves that
time onto the break), each step takes the left limits at its end, and at a break the
acceleration is re-equilibrated with the right limits (q and q' are continuous, q''
jumps): second order through the breaks.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Protocol

import numpy as np
import scipy.sparse
import scipy.sparse.linalg

from ..errors import ResvibError, check_count
from .stepping import newmark_coefficients, newmark_update

__all__ = ["ProfileSchedule", "ScheduledSystem", "SteppedResponse", "TimeVaryingSystem",
           "newmark_varying", "split_grid"]

#: A break closer than this many steps to a grid time moves that time onto the break.
_SNAP = 1e-9


class TimeVaryingSystem(Protocol):
    """What :func:`newmark_varying` steps: M(t) q'' + C(t) q' + K(t) q = f(t) (SI)."""

    n_dof: int

    def matrices(self, time: float, side: int):
        """(M, C, K) at ``time`` (s), the left (-1) or right (+1) limit.

        Parameters
        ----------
        time : float
            s.
        side : int
            -1 or +1.

        Returns
        -------
        (M, C, K)
            Sparse or dense (n, n) matrices, SI. Returning the very same objects as at
            the previous call tells the solver that nothing changed (no refactoring).
        """

    def load(self, time: float, side: int) -> np.ndarray:
        """f at ``time`` (s), the left (-1) or right (+1) limit.

        Parameters
        ----------
        time : float
            s.
        side : int
            -1 or +1.

        Returns
        -------
        ndarray, shape (n,)
            N or N m.
        """


@dataclass(frozen=True, eq=False)
class SteppedResponse:
    """The samples of a time-varying Newmark run.

    Attributes
    ----------
    time : ndarray, shape (N,)
        Sample times, s: the grid, plus the breaks where it was split.
    q, qd, qdd : ndarray, shape (N, n)
        Coordinates, velocities and accelerations (SI); at a break the right limit of q''.
    on_grid : ndarray of bool, shape (N,)
        The samples of the uniform grid (the others are inserted breaks).
    at_break : ndarray of bool, shape (N,)
        The samples that are breaks.
    factorizations : int
        How often the effective stiffness was factored.
    """

    time: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    on_grid: np.ndarray
    at_break: np.ndarray
    factorizations: int

    def to_dict(self) -> dict:
        """The samples as lists (SI).

        Returns
        -------
        dict
            ``time`` (s), ``q``, ``qd``, ``qdd`` (SI) and ``factorizations``.
        """
        return {"time": self.time.tolist(), "q": self.q.tolist(), "qd": self.qd.tolist(),
                "qdd": self.qdd.tolist(), "factorizations": self.factorizations}

    def to_pandas(self):
        """The samples as a pandas DataFrame (pandas is optional).

        Returns
        -------
        pandas.DataFrame
            ``t_s``, then the coordinates ``q1 ... qn`` (SI), one row a sample.
        """
        from ..interop import data_frame

        return data_frame(["t_s", *self._names()], np.column_stack([self.time, self.q]))

    def to_control(self):
        """The coordinates as python-control's ``TimeResponseData`` (imported there).

        Returns
        -------
        control.TimeResponseData
            Times in s; ``q1 ... qn`` as outputs (SI).
        """
        from ..interop import time_response

        return time_response(self.time, dict(zip(self._names(), self.q.T, strict=True)),
                             title="time-varying Newmark")

    def _names(self) -> list[str]:
        return [f"q{j + 1}" for j in range(self.q.shape[1])]

    def __str__(self) -> str:
        return (f"time-varying Newmark: {self.time.size} samples on [{self.time[0]:.6g}, "
                f"{self.time[-1]:.6g}] s, {self.q.shape[1]} coordinates, "
                f"{int(self.at_break.sum())} breaks, {self.factorizations} factorizations")


def split_grid(timepts, breaks: Sequence[float] | None
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The uniform grid with every break inside it added (or a grid time moved onto it).

    Parameters
    ----------
    timepts : array_like, shape (N,)
        Uniform increasing times, s.
    breaks : sequence of float or None
        Break times, s; those outside (t_0, t_end) are ignored.

    Returns
    -------
    times : ndarray
        s.
    on_grid, at_break : ndarray of bool
        Which samples are grid times and which are breaks.
    """
    times = np.asarray(timepts, dtype=float)
    if times.ndim != 1 or times.size < 2 or not np.all(np.isfinite(times)):
        raise ResvibError(f"timepts has shape {times.shape}: must be a finite 1-D grid of "
                          "at least two times")
    steps = np.diff(times)
    h = float(steps[0])
    if not h > 0.0 or np.max(np.abs(steps - h)) > 1e-9 * h + 8 * np.finfo(float).eps \
            * float(np.max(np.abs(times))):
        raise ResvibError("timepts: must be a uniform increasing grid")
    on_grid = np.ones(times.size, dtype=bool)
    at_break = np.zeros(times.size, dtype=bool)
    if breaks is None:
        return times, on_grid, at_break
    times = times.copy()
    extra = []
    for b in np.unique(np.asarray(breaks, dtype=float)):
        if not times[0] < b < times[-1] + _SNAP * h:
            continue
        k = int(np.argmin(np.abs(times - b)))
        if abs(times[k] - b) <= _SNAP * h:
            times[k], at_break[k] = b, True
        else:
            extra.append(b)
    if extra:
        times = np.concatenate([times, extra])
        on_grid = np.concatenate([on_grid, np.zeros(len(extra), dtype=bool)])
        at_break = np.concatenate([at_break, np.ones(len(extra), dtype=bool)])
        order = np.argsort(times, kind="stable")
        times, on_grid, at_break = times[order], on_grid[order], at_break[order]
    return times, on_grid, at_break


def _factor(matrix):
    """LU factors of a square (sparse or dense) matrix; the solve b -> matrix^-1 b."""
    lu = scipy.sparse.linalg.splu(scipy.sparse.csc_matrix(matrix))
    return lu.solve


def newmark_varying(system: TimeVaryingSystem, timepts, initial_state=None, *,
                    breaks: Sequence[float] | None = None, update_every: int = 1,
                    gamma: float = 0.0, observe: Callable | None = None) -> SteppedResponse:
    """Newmark's method on M(t) q'' + C(t) q' + K(t) q = f(t) (see the module notes).

    Parameters
    ----------
    system : TimeVaryingSystem
        ``n_dof``, ``matrices(time, side)`` and ``load(time, side)`` (SI).
    timepts : array_like, shape (N,)
        Uniform increasing times, s; the step is ``timepts[1] - timepts[0]``.
    initial_state : array_like, shape (2n,), optional
        [q, q'] at ``timepts[0]``, SI; default rest. The initial q'' comes from the
        equation of motion.
    breaks : sequence of float, optional
        Times where the load or the matrices jump (s): the grid is split there (see the
        module notes). ``None`` samples right-continuously on the grid.
    update_every : int
        Evaluate the matrices every this many steps (>= 1) and at every break, and
        interpolate them linearly in time in between (a matrix held for several steps
        and then changed at once makes the undamped stiff modes of the average
        acceleration rule ring in q''); the load is evaluated at every step and the
        effective stiffness is refactored whenever the matrices change.
    gamma : float
        Newmark's amplitude decay factor (dimensionless), >= 0; 0 is the average
        acceleration rule (second order, no numerical damping).
    observe : callable, optional
        ``observe(i, time, q, qd, qdd)``, called once per sample in order as soon as the
        sample is final (at a break after the re-equilibration), right after the
        system's ``load`` at that time (``matrices`` too, where they were evaluated
        there): a system that keeps what it computed at the last time serves an
        output of the sample without computing it again. The arrays are the
        response's rows (SI): read them, do not change them.

    Returns
    -------
    SteppedResponse
    """
    times, on_grid, at_break = split_grid(timepts, breaks)
    every = check_count("update_every", update_every)
    n = int(system.n_dof)
    if initial_state is None:
        q, qd = np.zeros(n), np.zeros(n)
    else:
        x0 = np.asarray(initial_state, dtype=float).reshape(-1)
        if x0.shape != (2 * n,) or not np.all(np.isfinite(x0)):
            raise ResvibError(f"initial_state has shape {np.shape(initial_state)}: must be "
                              f"({2 * n},) finite values [q, q']")
        q, qd = x0[:n].copy(), x0[n:].copy()
    split = breaks is not None
    side = -1 if split else 1

    def equilibrium(t, q, qd):
        matrices = system.matrices(t, 1)
        f = np.asarray(system.load(t, 1), dtype=float)
        return matrices, _factor(matrices[0])(f - matrices[1] @ qd - matrices[2] @ q)

    start, qdd = equilibrium(times[0], q, qd)
    out_q, out_qd, out_qdd = (np.empty((times.size, n)) for _ in range(3))
    out_q[0], out_qd[0], out_qdd[0] = q, qd, qdd
    if observe is not None:
        observe(0, float(times[0]), out_q[0], out_qd[0], out_qdd[0])
    current, solve, key, factorizations = None, None, None, 0
    coefficients = newmark_coefficients(float(times[1] - times[0]), gamma)
    ends = np.flatnonzero(at_break) if split else np.zeros(0, dtype=int)
    k = 1
    while k < times.size:  # one block of steps k ... last between two evaluations
        last = min(k - 1 + every, times.size - 1)
        later = ends[ends >= k]
        if later.size:
            last = min(last, int(later[0]))
        end = system.matrices(times[last], side)
        same = all(a is b for a, b in zip(start, end, strict=True))
        span = float(times[last] - times[k - 1])
        for i in range(k, last + 1):
            if i == last or same:
                matrices = end
            else:  # linear in time between the evaluations: no jumps every few steps
                w = float(times[i] - times[k - 1]) / span
                matrices = tuple((1.0 - w) * a + w * b for a, b in zip(start, end, strict=True))
            h = float(times[i] - times[i - 1])
            if current is None or any(a is not b for a, b in zip(matrices, current,
                                                                  strict=True)):
                current, key = matrices, None
            if key is None or abs(h - key) > _SNAP * key:  # new matrices or step length
                key = h
                coefficients = newmark_coefficients(h, gamma)
                solve = _factor(coefficients[0] * current[0] + coefficients[1] * current[1]
                                + current[2])
                factorizations += 1
            q, qd, qdd = newmark_update(coefficients, solve, current[0], current[1], q, qd,
                                        qdd, np.asarray(system.load(times[i], side),
                                                        dtype=float))
            out_q[i], out_qd[i], out_qdd[i] = q, qd, qdd
            if observe is not None and not (i == last and split and at_break[last]):
                observe(i, float(times[i]), out_q[i], out_qd[i], out_qdd[i])
        start = end
        if split and at_break[last]:  # q'' jumps: equilibrium with the right limits
            start, qdd = equilibrium(times[last], q, qd)
            out_qdd[last] = qdd
            if observe is not None:
                observe(last, float(times[last]), out_q[last], out_qd[last], out_qdd[last])
        k = last + 1
    return SteppedResponse(times, out_q, out_qd, out_qdd, on_grid, at_break, factorizations)


class ProfileSchedule:
    """Positions, velocities and accelerations of several motion profiles along a run.

    Each state is ``(positions, velocities, accelerations)`` at a time, arrays of one
    entry per profile; the left limit (side -1) takes the accelerations just before the
    time, which differ from the right limit (+1) only at a profile's break.

    Parameters
    ----------
    profiles : sequence of motion profiles
        Each with vectorised ``position``, ``velocity``, ``acceleration`` of t (s), in its
        unit (m or rad, and per s, per s^2).
    offsets : ndarray, shape (k,)
        Added to the positions (where each coordinate starts), in the units of the
        profiles (m or rad).
    hold : ndarray, shape (k,), optional
        Positions given in place of the profiles' (a geometry held fixed while the rates
        still come from the profiles), in the units of the profiles (m or rad).
    """

    def __init__(self, profiles: Sequence, offsets: np.ndarray,
                 hold: np.ndarray | None = None) -> None:
        self.profiles, self.offsets, self.hold = tuple(profiles), offsets, hold
        self._states: dict = {}

    def prepare(self, times: np.ndarray) -> None:
        """Evaluate the profiles at all ``times`` (s), both limits, at once.

        Parameters
        ----------
        times : ndarray
            s.
        """
        times = np.asarray(times, dtype=float)
        left = np.nextafter(times, -np.inf)
        angles = np.array([p.position(times) for p in self.profiles]).T + self.offsets
        rates = np.array([p.velocity(times) for p in self.profiles]).T
        for side, at in ((-1, left), (1, times)):
            acc = np.array([p.acceleration(at) for p in self.profiles]).T
            for k, t in enumerate(times.tolist()):
                self._states[t, side] = (angles[k], rates[k], acc[k])

    def state(self, time: float, side: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The state at ``time``: positions (or the held ones), velocities, accelerations.

        Parameters
        ----------
        time : float
            s.
        side : int
            -1 (left limit) or +1.

        Returns
        -------
        positions, velocities, accelerations : ndarray, shape (k,)
            In the profiles' units (m or rad, per s, per s^2).
        """
        if (time, side) not in self._states:
            self.prepare(np.array([time]))
        angles, rates, accelerations = self._states[time, side]
        return (angles if self.hold is None else self.hold), rates, accelerations


class ScheduledSystem:
    """A :class:`TimeVaryingSystem` from callables of a schedule's state.

    M, C, K = ``exact(s)`` (+ ``slow(s)`` added to C and K) and f = ``load(s)`` at the
    state s of ``schedule`` at each time. ``exact`` and ``load`` are evaluated at every
    call; ``slow`` at the anchors, every ``update_every``-th time of :meth:`prepare` and
    its breaks, and linearly interpolated in time between them (``update_every = 1``:
    at every call). With ``constant`` the matrices of the first call are kept. The
    callables are functions of the state alone: where the state repeats that of the
    previous call (a move after its end, at rest), the previous matrices and load are
    returned, the very same objects (so :func:`newmark_varying` does not refactor).

    Parameters
    ----------
    n_dof : int
        Number of coordinates.
    schedule : ProfileSchedule
        Anything with ``prepare(times)`` and ``state(time, side)``.
    exact : callable
        state -> (M, C, K), sparse or dense (n, n), SI.
    load : callable
        state -> f, shape (n,), N or N m.
    slow : callable, optional
        state -> (C_s, K_s) added to C and K (SI), or None where there is none.
    update_every : int
        Times between two evaluations of ``slow`` (>= 1).
    constant : bool
        The matrices do not change along the run: evaluate them once.
    """

    def __init__(self, n_dof: int, schedule, exact: Callable, load: Callable,
                 slow: Callable | None = None, update_every: int = 1,
                 constant: bool = False) -> None:
        self.n_dof = int(n_dof)
        self.schedule = schedule
        self._exact, self._load, self._slow = exact, load, slow
        self.update_every = check_count("update_every", update_every)
        self._constant = bool(constant)
        self._held = None
        self._anchors = np.zeros(0)
        self._rates: dict = {}
        self._last_matrices: tuple | None = None  # (state key, (M, C, K))
        self._last_load: tuple | None = None  # (state key, f)

    def prepare(self, times: np.ndarray, breaks: Sequence[float] = ()) -> None:
        """Evaluate the schedule at all ``times`` (s); set the anchors of ``slow``.

        Parameters
        ----------
        times : ndarray
            The times of the run, s (the grid split at the breaks).
        breaks : sequence of float
            Breaks of the run, s: anchors too.
        """
        times = np.asarray(times, dtype=float)
        self.schedule.prepare(times)
        if times.size > 1:
            marks = [times[::self.update_every], times[-1:]]
            inside = [b for b in breaks if times[0] <= b <= times[-1]]
            marks.append(times[np.isin(times, inside)])
            self._anchors = np.unique(np.concatenate(marks))

    def state(self, time: float, side: int):
        """The schedule's state at ``time`` (s), side -1 (left limit) or +1.

        Parameters
        ----------
        time : float
            s.
        side : int
            -1 or +1.

        Returns
        -------
        state
            What the schedule gives (a :class:`ProfileSchedule`: positions, velocities,
            accelerations, in the profiles' units).
        """
        return self.schedule.state(time, side)

    def _slow_at(self, time: float, side: int):
        key = (time, side)
        if key not in self._rates:
            if len(self._rates) > 4:
                self._rates.clear()
            self._rates[key] = None if self._slow is None else self._slow(
                self.state(time, side))
        return self._rates[key]

    def matrices(self, time: float, side: int):
        """(M, C, K) at ``time`` (s), the left (-1) or right (+1) limit.

        Parameters
        ----------
        time : float
            s.
        side : int
            -1 or +1.

        Returns
        -------
        (M, C, K)
            Sparse or dense (n, n), SI.
        """
        if self._constant:
            if self._held is None:
                state = self.state(time, side)
                mass, damping, stiffness = self._exact(state)
                rate = None if self._slow is None else self._slow(state)
                if rate is not None:
                    damping, stiffness = damping + rate[0], stiffness + rate[1]
                self._held = mass, damping, stiffness
            return self._held
        state = self.state(time, side)
        anchors = self._anchors
        evaluated = self.update_every == 1 or anchors.size == 0 or time in anchors
        key = _state_key(state) if evaluated else None
        if key is not None and self._last_matrices is not None \
                and self._last_matrices[0] == key:
            return self._last_matrices[1]
        mass, damping, stiffness = self._exact(state)
        if evaluated:
            rate = self._slow_at(time, side)
        else:  # between two anchors: linear in time
            i = int(np.searchsorted(anchors, time))
            t0, t1 = float(anchors[max(i - 1, 0)]), float(anchors[min(i, anchors.size - 1)])
            r0, r1 = self._slow_at(t0, 1), self._slow_at(t1, -1)
            w = (time - t0) / (t1 - t0) if t1 > t0 else 1.0
            rate = None if r0 is None else tuple((1 - w) * a + w * b for a, b in zip(r0, r1,
                                                                                  strict=True))
        if rate is not None:
            damping, stiffness = damping + rate[0], stiffness + rate[1]
        if key is not None:
            self._last_matrices = key, (mass, damping, stiffness)
        return mass, damping, stiffness

    def load(self, time: float, side: int) -> np.ndarray:
        """f at ``time`` (s), the left (-1) or right (+1) limit.

        Parameters
        ----------
        time : float
            s.
        side : int
            -1 or +1.

        Returns
        -------
        ndarray, shape (n,)
            N or N m.
        """
        state = self.state(time, side)
        key = _state_key(state)
        if self._last_load is None or self._last_load[0] != key:
            self._last_load = key, self._load(state)
        return self._last_load[1]


def _state_key(state) -> tuple:
    """A schedule's state as a hashable, exactly comparable key (its values)."""
    return tuple(tuple(np.ravel(part).tolist()) for part in state)
