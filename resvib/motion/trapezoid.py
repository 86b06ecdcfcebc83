"""Trapezoidal velocity profiles and their jerk-limited S-curves (thesis eq. 2.27-2.31).

The one home of the trapezoid's kinematics: :func:`full_speed_time` (the time the travel
takes at the peak velocity, t_m - 0.5 t_acc - 0.5 t_dec), :func:`peak_velocity` (v_max =
d0 / it, eq. 2.27) and its inverse :func:`cruise_time`; their operators work on NumPy
arrays and on CasADi symbols alike, so the profiles, the batches of the closed form and
the design NLPs share them. This room imports the signals and the errors.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from ..errors import ResvibError, check_finite, check_nonnegative, check_positive
from ..signals import PiecewiseBatch, PiecewisePolynomial
from .base import PiecewiseMotion

__all__ = ["SCurveProfile", "TrapezoidalProfile", "cruise_time", "full_speed_time",
           "peak_velocity", "shortest_profile", "shortest_times", "step_pulse",
           "stretched_times", "trapezoidal", "trapezoidal_batch", "triangular"]

#: Relative tolerance with which the four thesis times must add up, and below which a
#: computed time that comes out negative by rounding is taken as zero (dimensionless).
_SUM_TOLERANCE = 1e-9

_TIME_NAMES = ("t_acc", "t_con", "t_dec", "t_move")


def full_speed_time(t_acc: ArrayLike, t_con: ArrayLike, t_dec: ArrayLike
                    ) -> float | np.ndarray:
    """0.5 t_acc + t_con + 0.5 t_dec = t_m - 0.5 t_acc - 0.5 t_dec, s: the time the travel
    takes at the peak velocity (d0 = v_max times it, eq. 2.27).

    It holds for a trapezoid and for an S-curve (each phase's acceleration is symmetric
    in time). Numbers, arrays (broadcast) or CasADi symbols.

    Parameters
    ----------
    t_acc, t_con, t_dec : float, array_like or CasADi symbol
        Acceleration, constant-velocity and deceleration times, s.

    Returns
    -------
    float, ndarray or CasADi expression
        s.
    """
    return 0.5 * t_acc + t_con + 0.5 * t_dec


def peak_velocity(distance: ArrayLike, t_acc: ArrayLike, t_con: ArrayLike,
                  t_dec: ArrayLike) -> float | np.ndarray:
    """v_max = d0 / (t_m - 0.5 t_acc - 0.5 t_dec) of a trapezoidal profile, eq. 2.27.

    Parameters
    ----------
    distance : float or array_like
        Travel d0 (m, or rad for a joint).
    t_acc, t_con, t_dec : float or array_like
        Acceleration, constant-velocity and deceleration times (s), broadcast together;
        CasADi symbols work too.

    Returns
    -------
    float or ndarray
        Peak velocity (m/s or rad/s), signed as ``distance``; for ``t_con = 0`` eq. 2.29.
    """
    return distance / full_speed_time(t_acc, t_con, t_dec)


def cruise_time(full_speed: ArrayLike, t_acc: ArrayLike, t_dec: ArrayLike
                ) -> float | np.ndarray:
    """The constant-velocity time t_con of a trapezoid whose :func:`full_speed_time` is
    ``full_speed`` (d0 / v_max), s: ``full_speed - 0.5 (t_acc + t_dec)``.

    Parameters
    ----------
    full_speed : float or array_like
        d0 / v_max, s.
    t_acc, t_dec : float or array_like
        Acceleration and deceleration times, s.

    Returns
    -------
    float or ndarray
        t_con, s (negative where the ramps alone travel farther).
    """
    return full_speed - 0.5 * (t_acc + t_dec)


@dataclass(frozen=True)
class TrapezoidalProfile(PiecewiseMotion):
    """Trapezoidal velocity profile (thesis eq. 2.27-2.30).

    The velocity rises linearly during ``t_acc``, stays at ``v_max`` during ``t_con``
    and falls linearly to zero during ``t_dec``; with ``t_con = 0`` it is the triangular
    profile. The position starts at 0 at ``start`` and ends at ``distance`` at
    ``start + t_move``, where it stays; :meth:`as_piecewise` gives it as pieces of degree
    2 (acceleration, constant velocity unless ``t_con = 0``, deceleration) and the hold.

    Parameters
    ----------
    distance : float
        Travel d0 (m, or rad for a joint); finite, negative moves back, zero allowed.
    t_acc : float
        Acceleration time t_a (s), > 0.
    t_con : float
        Constant-velocity time t_c (s), >= 0.
    t_dec : float
        Deceleration time t_d (s), > 0.
    start : float, optional
        Start time of the motion (s), default 0.

    Raises
    ------
    ResvibError
        If a parameter is not finite, ``t_con`` is negative, or ``t_acc`` or ``t_dec``
        is not positive: a zero ramp time is a velocity jump, i.e. an impulsive
        acceleration that a piecewise-polynomial position cannot carry. Also if
        ``t_acc`` or ``t_dec`` is too small to change ``start`` in floating point.

    Notes
    -----
    Velocity and acceleration are right-continuous at the breaks: at
    ``start + t_acc`` the acceleration is already that of the next piece.

    Examples
    --------
    >>> p = TrapezoidalProfile(distance=0.05, t_acc=0.5, t_con=1.0, t_dec=0.5)
    >>> p.t_move, p.v_max, p.max_acceleration
    (2.0, 0.03333333333333333, 0.06666666666666667)
    >>> p.position(2.0), p.velocity(1.0)
    (0.05, 0.03333333333333333)
    """

    distance: float
    t_acc: float
    t_con: float
    t_dec: float
    start: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "distance", check_finite("distance", self.distance))
        object.__setattr__(self, "t_acc", check_positive("t_acc", self.t_acc))
        object.__setattr__(self, "t_con", check_nonnegative("t_con", self.t_con))
        object.__setattr__(self, "t_dec", check_positive("t_dec", self.t_dec))
        object.__setattr__(self, "start", check_finite("start", self.start))
        end_acc = self.start + self.t_acc
        if not end_acc > self.start:
            raise ResvibError(
                f"t_acc = {self.t_acc!r}: too short to resolve at start = {self.start!r}"
            )
        end_con = end_acc + self.t_con
        if not end_con + self.t_dec > end_con:
            raise ResvibError(
                f"t_dec = {self.t_dec!r}: too short to resolve at start + t_acc + t_con = "
                f"{end_con!r}"
            )

    @property
    def t_move(self) -> float:
        """float: Motion time t_m = t_acc + t_con + t_dec (s), eq. 2.28."""
        return self.t_acc + self.t_con + self.t_dec

    @property
    def v_max(self) -> float:
        """float: Peak velocity d0 / (t_m - 0.5 t_acc - 0.5 t_dec), eq. 2.27 (m/s).

        Signed as ``distance``. For ``t_con = 0`` this is eq. 2.29.
        """
        return peak_velocity(self.distance, self.t_acc, self.t_con, self.t_dec)

    @property
    def max_acceleration(self) -> float:
        """float: Acceleration v_max / t_acc during the first ramp (m/s**2), signed."""
        return self.v_max / self.t_acc

    @property
    def max_deceleration(self) -> float:
        """float: Deceleration v_max / t_dec during the last ramp (m/s**2), signed.

        The acceleration during the last ramp is ``-max_deceleration``.
        """
        return self.v_max / self.t_dec

    @property
    def breaks(self) -> np.ndarray:
        """ndarray: Start, end of acceleration, start of deceleration, end (s).

        The start of deceleration is omitted when ``t_con = 0`` (it equals the end of
        acceleration), or when ``t_con`` is too small to separate the two in floating
        point.
        """
        return self._piecewise.breaks[:-1].copy()

    def _build_piecewise(self) -> PiecewisePolynomial:
        """Position as accel, constant (if t_con > 0), decel and hold pieces."""
        v = self.v_max
        x_acc = 0.5 * v * self.t_acc
        x_con = x_acc + v * self.t_con
        end_acc = self.start + self.t_acc
        end_con = end_acc + self.t_con
        end = self.start + self.t_move
        breaks = [self.start, end_acc]
        coefficients = [[0.0, 0.0, 0.5 * self.max_acceleration]]
        if end_con > end_acc:  # a constant-velocity piece that is resolvable in floats
            breaks.append(end_con)
            coefficients.append([x_acc, v, 0.0])
        breaks.append(end)
        coefficients.append([x_con, v, -0.5 * self.max_deceleration])
        # Final hold: exact constant position; its right end (one motion time later) is
        # nominal because the last piece is continued for ever.
        breaks.append(max(end + self.t_move, float(np.nextafter(end, np.inf))))
        coefficients.append([self.distance, 0.0, 0.0])
        return PiecewisePolynomial(np.array(breaks), np.array(coefficients), before=0.0)


def _resolve_time(name: str, value: float | None) -> float | None:
    return None if value is None else check_nonnegative(name, value)


def trapezoidal(
    distance: float,
    t_acc: float | None = None,
    t_con: float | None = None,
    t_dec: float | None = None,
    t_move: float | None = None,
    start: float = 0.0,
) -> TrapezoidalProfile:
    """Build a trapezoidal profile from the thesis times ``[t_acc, t_con, t_dec, t_move]``.

    At most one of the four times may be ``None``; it is computed from
    ``t_move = t_acc + t_con + t_dec`` (eq. 2.28). With none missing the four must add
    up within ``1e-9 * max(1, t_move)``.

    Parameters
    ----------
    distance : float
        Travel d0 (m, or rad for a joint); finite, may be negative.
    t_acc, t_con, t_dec, t_move : float or None
        Acceleration, constant-velocity, deceleration and motion times (s), >= 0.
    start : float, optional
        Start time of the motion (s), default 0.

    Returns
    -------
    TrapezoidalProfile

    Raises
    ------
    ResvibError
        If a time is negative or not finite, more than one is missing, the four do not
        add up, the computed time comes out negative, ``t_move`` is zero, ``t_acc`` or
        ``t_dec`` is zero, or ``distance`` is not finite.

    Examples
    --------
    >>> p = trapezoidal(0.05, t_acc=None, t_con=0.0, t_dec=0.5, t_move=2.0)
    >>> p.t_acc, p.v_max
    (1.5, 0.05)
    """
    distance = check_finite("distance", distance)
    given = {
        name: _resolve_time(name, value)
        for name, value in zip(_TIME_NAMES, (t_acc, t_con, t_dec, t_move), strict=True)
    }
    missing = [name for name, value in given.items() if value is None]
    if len(missing) > 1:
        raise ResvibError(
            f"{', '.join(missing)} = None: at most one of t_acc, t_con, t_dec, t_move "
            "may be missing (computed from t_move = t_acc + t_con + t_dec)"
        )
    if missing:
        name = missing[0]
        if name == "t_move":
            given["t_move"] = given["t_acc"] + given["t_con"] + given["t_dec"]
        else:
            others = sum(v for k, v in given.items() if k not in (name, "t_move"))
            computed = given["t_move"] - others
            tolerance = _SUM_TOLERANCE * max(1.0, given["t_move"])
            if computed < -tolerance:
                raise ResvibError(
                    f"{name} = {computed!r} (computed as t_move - the other times): "
                    "must not be negative"
                )
            given[name] = max(computed, 0.0)
    else:
        total = given["t_acc"] + given["t_con"] + given["t_dec"]
        if abs(total - given["t_move"]) > _SUM_TOLERANCE * max(1.0, given["t_move"]):
            raise ResvibError(
                f"t_move = {given['t_move']!r}: must equal t_acc + t_con + t_dec = {total!r}"
            )
    if given["t_move"] <= 0.0:
        raise ResvibError(f"t_move = {given['t_move']!r}: must be positive")
    return TrapezoidalProfile(distance, given["t_acc"], given["t_con"], given["t_dec"], start=start)


def triangular(
    distance: float,
    t_acc: float | None = None,
    t_dec: float | None = None,
    t_move: float | None = None,
    start: float = 0.0,
) -> TrapezoidalProfile:
    """Build a triangular profile (``t_con = 0``, eq. 2.29-2.30).

    At most one of ``t_acc``, ``t_dec``, ``t_move`` may be ``None``; see
    :func:`trapezoidal` for the errors.

    Parameters
    ----------
    distance : float
        Travel d0 (m, or rad for a joint); finite, may be negative.
    t_acc, t_dec, t_move : float or None
        Acceleration, deceleration and motion times (s), >= 0.
    start : float, optional
        Start time of the motion (s), default 0.

    Returns
    -------
    TrapezoidalProfile

    Examples
    --------
    >>> triangular(1.0, t_acc=0.5, t_move=1.0).v_max
    2.0
    """
    return trapezoidal(distance, t_acc=t_acc, t_con=0.0, t_dec=t_dec, t_move=t_move, start=start)


def trapezoidal_batch(distance: ArrayLike, t_acc: ArrayLike, t_con: ArrayLike, t_dec: ArrayLike,
                      start: ArrayLike = 0.0) -> PiecewiseBatch:
    """Trapezoidal position profiles (eq. 2.27-2.28) for arrays of times, vectorised.

    Parameters
    ----------
    distance, t_acc, t_con, t_dec, start : float or array_like
        Broadcast to one shape (B,): travel (m or rad) and times (s); t_acc, t_dec > 0.

    Returns
    -------
    PiecewiseBatch
        Pieces: acceleration, constant velocity (possibly of zero length),
        deceleration, hold.
    """
    # no broadcast copies: the arithmetic broadcasts, and the arrays written have the shape
    d, ta, tc, td, t0 = (np.asarray(v, dtype=float)
                         for v in (distance, t_acc, t_con, t_dec, start))
    shape = np.broadcast_shapes(d.shape, ta.shape, tc.shape, td.shape, t0.shape) or (1,)
    if (ta <= 0).any() or (td <= 0).any() or (tc < 0).any():
        raise ResvibError("t_acc and t_dec must be positive and t_con non-negative")
    v = peak_velocity(d, ta, tc, td)
    a, dec = v / ta, v / td
    w1 = 0.5 * a * ta**2
    w2 = w1 + v * tc
    coefficients = np.zeros(shape + (4, 3))  # filled column by column (no stacking)
    coefficients[..., 0, 2] = 0.5 * a
    coefficients[..., 1, 0], coefficients[..., 1, 1] = w1, v
    coefficients[..., 2, 0], coefficients[..., 2, 1] = w2, v
    coefficients[..., 2, 2] = -0.5 * dec
    coefficients[..., 3, 0] = d
    breaks = np.empty(shape + (5,))
    breaks[..., 0] = t0
    breaks[..., 1] = t0 + ta
    breaks[..., 2] = t0 + ta + tc
    breaks[..., 3] = t0 + ta + tc + td
    breaks[..., 4] = t0 + 2 * (ta + tc + td)
    return PiecewiseBatch(breaks, coefficients, np.zeros(shape))


def step_pulse(
    duration: float, start: float = 0.0, ramp_fraction: float = 0.25
) -> TrapezoidalProfile:
    """Smooth unit step: a reference going from 0 to 1 with a trapezoidal velocity pulse.

    The velocity is a trapezoidal pulse of unit area lasting ``duration`` seconds from
    ``start`` (thesis section 2.4, the step reference of Figure 2.14), with ramps of
    ``ramp_fraction * duration`` each.

    Parameters
    ----------
    duration : float
        Length of the pulse (s), > 0; e.g. a few integration steps.
    start : float, optional
        Start of the pulse (s), default 0.
    ramp_fraction : float, optional
        Fraction of ``duration`` taken by each ramp (dimensionless), in (0, 0.5]; default
        0.25, and 0.5 gives a triangular pulse.

    Returns
    -------
    TrapezoidalProfile
        Of distance 1 (dimensionless).

    Raises
    ------
    ResvibError
        If ``duration`` is not positive, ``start`` is not finite or ``ramp_fraction`` is
        outside (0, 0.5].

    Examples
    --------
    >>> pulse = step_pulse(0.004, start=0.001)
    >>> pulse.position(0.0), pulse.position(0.005)
    (0.0, 1.0)
    """
    duration = check_positive("duration", duration)
    start = check_finite("start", start)
    ramp_fraction = check_positive("ramp_fraction", ramp_fraction)
    if ramp_fraction > 0.5:
        raise ResvibError(f"ramp_fraction = {ramp_fraction!r}: must be at most 0.5")
    ramp = ramp_fraction * duration
    return TrapezoidalProfile(1.0, ramp, duration - 2.0 * ramp, ramp, start=start)


@dataclass(frozen=True)
class SCurveProfile(PiecewiseMotion):
    """Jerk-limited ("S-curve") velocity profile: a trapezoid with jerk ramps.

    The acceleration rises at constant jerk for ``t_jerk_acc``, stays at its peak, and
    falls back to zero over another ``t_jerk_acc`` within the acceleration phase
    ``t_acc``; the deceleration phase ``t_dec`` mirrors it with ``t_jerk_dec``. With both
    jerk times zero it is the :class:`TrapezoidalProfile` of the same times; it is the
    seven-phase profile of jerk-limited time-optimal planners (Ruckig) when the times are
    theirs. Because each phase's acceleration is symmetric in time, the peak velocity is
    that of the trapezoid, ``d0 / (0.5 t_acc + t_con + 0.5 t_dec)``.

    Parameters
    ----------
    distance : float
        Travel d0 (m, or rad for a joint); finite.
    t_acc, t_dec : float
        Acceleration and deceleration phases, s, > 0.
    t_con : float
        Constant-velocity time, s, >= 0.
    t_jerk_acc, t_jerk_dec : float
        Jerk ramp times, s, in [0, t_acc/2] and [0, t_dec/2].
    start : float, optional
        Start time of the motion, s (default 0).

    Raises
    ------
    ResvibError
        For a time outside these rules or not finite.

    Examples
    --------
    >>> p = SCurveProfile(1.0, 1.0, 0.0, 1.0, 0.25, 0.25)
    >>> p.v_max, p.max_acceleration, p.jerk, p.position(2.0)
    (1.0, 1.3333333333333333, 5.333333333333333, 1.0)
    """

    distance: float
    t_acc: float
    t_con: float
    t_dec: float
    t_jerk_acc: float = 0.0
    t_jerk_dec: float = 0.0
    start: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "distance", check_finite("distance", self.distance))
        for name in ("t_acc", "t_dec"):
            object.__setattr__(self, name, check_positive(name, getattr(self, name)))
        for name in ("t_con", "t_jerk_acc", "t_jerk_dec"):
            object.__setattr__(self, name, check_nonnegative(name, getattr(self, name)))
        object.__setattr__(self, "start", check_finite("start", self.start))
        for jerk, phase in (("t_jerk_acc", "t_acc"), ("t_jerk_dec", "t_dec")):
            if getattr(self, jerk) > 0.5 * getattr(self, phase) * (1 + _SUM_TOLERANCE):
                raise ResvibError(f"{jerk} = {getattr(self, jerk)!r}: must be at most "
                                  f"{phase}/2 = {0.5 * getattr(self, phase)!r}")

    @property
    def t_move(self) -> float:
        """float: Motion time t_acc + t_con + t_dec, s."""
        return self.t_acc + self.t_con + self.t_dec

    @property
    def v_max(self) -> float:
        """float: Peak velocity d0 / (0.5 t_acc + t_con + 0.5 t_dec), m/s (signed)."""
        return peak_velocity(self.distance, self.t_acc, self.t_con, self.t_dec)

    @property
    def max_acceleration(self) -> float:
        """float: Peak acceleration v_max / (t_acc - t_jerk_acc), m/s^2 (signed)."""
        return self.v_max / (self.t_acc - self.t_jerk_acc)

    @property
    def max_deceleration(self) -> float:
        """float: Peak deceleration v_max / (t_dec - t_jerk_dec), m/s^2 (signed)."""
        return self.v_max / (self.t_dec - self.t_jerk_dec)

    @property
    def jerk(self) -> float:
        """float: Largest |jerk| of the two phases, m/s^3 (inf for a zero jerk time)."""
        values = [abs(peak) / t if t > 0 else math.inf for peak, t in (
            (self.max_acceleration, self.t_jerk_acc), (self.max_deceleration, self.t_jerk_dec))]
        return max(values)

    @property
    def breaks(self) -> np.ndarray:
        """ndarray: Times where the jerk jumps (pieces of zero length dropped), s."""
        return self._piecewise.breaks[:-1].copy()

    def _build_piecewise(self) -> PiecewisePolynomial:
        """Position as up to seven cubic pieces and the final hold."""
        a, d = self.max_acceleration, self.max_deceleration
        ja = a / self.t_jerk_acc if self.t_jerk_acc > 0 else 0.0
        jd = d / self.t_jerk_dec if self.t_jerk_dec > 0 else 0.0
        phases = [(self.t_jerk_acc, ja, None), (self.t_acc - 2 * self.t_jerk_acc, 0.0, a),
                  (self.t_jerk_acc, -ja, None), (self.t_con, 0.0, 0.0),
                  (self.t_jerk_dec, -jd, None), (self.t_dec - 2 * self.t_jerk_dec, 0.0, -d),
                  (self.t_jerk_dec, jd, None)]
        t, p, v, acc = self.start, 0.0, 0.0, 0.0
        breaks, coefficients = [t], []
        for duration, jerk, level in phases:
            if level is not None:  # a ramp-free phase holds the acceleration exactly
                acc = level
            end = t + duration
            if not end > t:  # a phase too short to resolve in floating point
                continue
            coefficients.append([p, v, 0.5 * acc, jerk / 6.0])
            p += v * duration + 0.5 * acc * duration**2 + jerk * duration**3 / 6.0
            v += acc * duration + 0.5 * jerk * duration**2
            acc += jerk * duration
            t = end
            breaks.append(t)
        breaks.append(max(t + self.t_move, float(np.nextafter(t, np.inf))))
        coefficients.append([self.distance, 0.0, 0.0, 0.0])
        return PiecewisePolynomial(np.array(breaks), np.array(coefficients), before=0.0)


# ------------------------------------------------- time-optimal and stretched, closed form
def _check_limits(v_max: float, a_max: float, jerk: float | None
                  ) -> tuple[float, float, float | None]:
    """The limits checked: v_max, a_max > 0 and finite, the jerk > 0 or None (inf: None)."""
    v_max, a_max = check_positive("v_max", v_max), check_positive("a_max", a_max)
    if jerk is not None and not math.isinf(jerk):
        return v_max, a_max, check_positive("jerk", jerk)
    if jerk is not None and jerk < 0:
        raise ResvibError(f"jerk = {jerk!r}: must be positive (or None, unlimited)")
    return v_max, a_max, None


def shortest_times(distance: float, v_max: float, a_max: float, jerk: float | None = None
                   ) -> tuple[float, float, float]:
    """The phases of the shortest rest-to-rest move under speed, acceleration and jerk
    limits, in closed form: ``(t_acc, t_con, t_jerk)``, s.

    The time-optimal move is symmetric (t_dec = t_acc). Without a jerk limit it is the
    bang-coast-bang trapezoid: v_p = min(v_max, sqrt(a_max |d|)), t_acc = v_p / a_max,
    t_con = |d| / v_p - t_acc. With a jerk limit j it is the seven-phase S-curve
    (jerk +j, 0, -j, cruise, -j, 0, +j; the phase t_acc = 2 t_jerk + t_a, the peak
    acceleration j t_jerk, the peak speed j t_jerk (t_jerk + t_a)), with the four cases
    of which limits are reached:

    - v and a: t_jerk = a_max / j, t_acc = v_max / a_max + t_jerk (if v_max j >= a_max^2,
      else t_jerk = sqrt(v_max / j), t_acc = 2 t_jerk: v without a), and
      t_con = |d| / v_max - t_acc when that is >= 0;
    - a, not v (t_con = 0): t_jerk = a_max / j and t_acc the root of
      a_max t_acc (t_acc - t_jerk) = |d|, if t_acc >= 2 t_jerk;
    - neither: t_acc = 2 t_jerk, 2 j t_jerk^3 = |d|.

    These are the profiles of a time-optimal planner such as Ruckig for a rest-to-rest
    move (the tests compare them).

    Parameters
    ----------
    distance : float
        Travel d0, m (rad for a joint); its sign does not matter; not zero.
    v_max : float
        Largest speed, m/s (rad/s), > 0.
    a_max : float
        Largest acceleration, m/s^2 (rad/s^2), > 0.
    jerk : float or None
        Largest jerk, m/s^3 (rad/s^3), > 0; None (or inf): unlimited, a trapezoid.

    Returns
    -------
    tuple of float
        t_acc (= t_dec), t_con and the jerk ramp t_jerk (0 for a trapezoid), s.

    Raises
    ------
    ResvibError
        If a limit is not positive or the distance is zero or not finite.

    Examples
    --------
    >>> shortest_times(1.0, 1.0, 2.0)
    (0.5, 0.5, 0.0)
    """
    d = abs(check_finite("distance", distance))
    if d == 0.0:
        raise ResvibError("distance = 0.0: a rest-to-rest move needs a travel (none "
                          "takes no time)")
    v_max, a_max, jerk = _check_limits(v_max, a_max, jerk)
    if jerk is None:
        peak = min(v_max, math.sqrt(a_max * d))
        t_acc = peak / a_max
        return t_acc, max(cruise_time(d / peak, t_acc, t_acc), 0.0), 0.0
    t_jerk = a_max / jerk
    if v_max * jerk >= a_max * a_max:  # v_max is reached after a plateau of a_max
        t_acc = v_max / a_max + t_jerk
    else:  # v_max is reached before a_max
        t_jerk = math.sqrt(v_max / jerk)
        t_acc = 2.0 * t_jerk
    t_con = cruise_time(d / v_max, t_acc, t_acc)
    if t_con >= 0.0:
        return t_acc, t_con, t_jerk
    t_jerk = a_max / jerk
    t_acc = 0.5 * (t_jerk + math.sqrt(t_jerk * t_jerk + 4.0 * d / a_max))
    if t_acc >= 2.0 * t_jerk:  # a_max is reached, v_max not
        return t_acc, 0.0, t_jerk
    t_jerk = (0.5 * d / jerk) ** (1.0 / 3.0)  # neither is reached
    return 2.0 * t_jerk, 0.0, t_jerk


def stretched_times(distance: float, t_move: float, v_max: float, a_max: float,
                    jerk: float | None = None) -> tuple[float, float, float]:
    """The phases of a rest-to-rest move of a given motion time, at most as fast as
    the limits, in closed form: ``(t_acc, t_con, t_jerk)``, s (t_dec = t_acc).

    The profile that a time-synchronising planner (Ruckig) gives an axis that must take
    longer than its own shortest time: the acceleration and the jerk stay at their
    limits and the cruise speed drops. Without a jerk limit t_acc is the smaller root of
    a_max t_acc (t_m - t_acc) = |d|. With one, t_jerk = a_max / j and t_acc the smaller
    root of a_max (t_acc - t_jerk) (t_m - t_acc) = |d| while t_acc >= 2 t_jerk; beyond,
    the acceleration no longer reaches a_max: t_acc = 2 t_jerk and t_jerk the root in
    (0, t_m / 4] of j t_jerk^2 (t_m - 2 t_jerk) = |d| (a cubic, solved in closed form
    and polished by one Newton step).

    Parameters
    ----------
    distance : float
        Travel d0, m (rad); its sign does not matter; not zero.
    t_move : float
        Motion time t_m, s, at least the shortest (:func:`shortest_times`).
    v_max, a_max : float
        Largest speed (m/s, rad/s) and acceleration (m/s^2, rad/s^2), > 0.
    jerk : float or None
        Largest jerk, m/s^3 (rad/s^3), > 0; None: a trapezoid.

    Returns
    -------
    tuple of float
        t_acc (= t_dec), t_con and t_jerk, s.

    Raises
    ------
    ResvibError
        If ``t_move`` is shorter than the shortest move under the limits (by more than
        1e-9 relative), or a limit is not positive.
    """
    d = abs(check_finite("distance", distance))
    t_move = check_positive("t_move", t_move)
    shortest = shortest_times(d, v_max, a_max, jerk)
    t_min = 2.0 * shortest[0] + shortest[1]
    if t_move < t_min * (1.0 - _SUM_TOLERANCE):
        raise ResvibError(f"t_move = {t_move!r}: shorter than the shortest move under the "
                          f"limits, {t_min!r} s")
    if t_move <= t_min:
        return shortest
    _, a_max, jerk = _check_limits(v_max, a_max, jerk)
    t_jerk = 0.0 if jerk is None else a_max / jerk
    root = (t_move - t_jerk) ** 2 - 4.0 * d / a_max
    # the smaller root as product / larger root: no cancellation when t_acc << t_m
    t_acc = 2.0 * (t_jerk * t_move + d / a_max) / (t_move + t_jerk
                                                    + math.sqrt(max(root, 0.0)))
    if jerk is None or t_acc >= 2.0 * t_jerk:
        return t_acc, max(t_move - 2.0 * t_acc, 0.0), t_jerk
    # u^3 - (T/2) u^2 + d / (2 j) = 0, u = w + T/6: w^3 + p w + q = 0, three real roots;
    # the middle one is the root in (0, T/3) where j u^2 (T - 2u) increases
    p = -t_move * t_move / 12.0
    q = 0.5 * d / jerk - t_move**3 / 108.0
    radius = 2.0 * math.sqrt(-p / 3.0)
    angle = math.acos(max(-1.0, min(1.0, 3.0 * q / (p * radius))))
    u = radius * math.cos((angle - 2.0 * math.pi) / 3.0) + t_move / 6.0
    slope = jerk * u * (2.0 * t_move - 6.0 * u)
    if slope > 0.0:
        u -= (jerk * u * u * (t_move - 2.0 * u) - d) / slope
    return 2.0 * u, max(t_move - 4.0 * u, 0.0), u


def shortest_profile(distance: float, v_max: float, a_max: float, jerk: float | None = None,
                     start: float = 0.0, t_move: float | None = None
                     ) -> TrapezoidalProfile | SCurveProfile:
    """The shortest rest-to-rest move under the limits, or the one of motion time
    ``t_move`` (:func:`shortest_times`, :func:`stretched_times`), as a profile.

    Parameters
    ----------
    distance : float
        Travel d0, m (rad), signed; not zero.
    v_max, a_max : float
        Largest speed (m/s, rad/s) and acceleration (m/s^2, rad/s^2), > 0.
    jerk : float or None
        Largest jerk, m/s^3 (rad/s^3); None: a :class:`TrapezoidalProfile`, else an
        :class:`SCurveProfile`.
    start : float
        Start time, s.
    t_move : float or None
        A motion time at least the shortest, s; None: the shortest.

    Returns
    -------
    TrapezoidalProfile or SCurveProfile

    Examples
    --------
    >>> p = shortest_profile(1.0, 3.0, 10.0, 200.0)
    >>> round(p.t_move, 12), round(p.v_max, 12)  # Ruckig 0.19.4: 0.684428877022476 s
    (0.684428877022, 2.922144385112)
    """
    if t_move is None:
        t_acc, t_con, t_jerk = shortest_times(distance, v_max, a_max, jerk)
    else:
        t_acc, t_con, t_jerk = stretched_times(distance, t_move, v_max, a_max, jerk)
    if jerk is None or math.isinf(jerk):
        return TrapezoidalProfile(distance, t_acc, t_con, t_acc, start=start)
    return SCurveProfile(distance, t_acc, t_con, t_acc, t_jerk, t_jerk, start=start)
