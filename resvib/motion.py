"""Motion profiles: trapezoidal, triangular, cycloidal and the smooth step pulse.

A motion profile moves an axis (or a base, or a joint) through a travel ``distance``
(m, or rad for a joint) in a motion time ``t_move`` (s), starting at rest at ``start``
(s) and ending at rest. Every profile offers

- ``position(t)``, ``velocity(t)`` and ``acceleration(t)``, vectorised and exact;
- the scalars ``distance``, ``start``, ``t_move``, ``v_max``, ``max_acceleration`` and
  ``max_deceleration``;
- ``breaks``, the times where the profile's pieces meet (where the acceleration, or for
  the cycloid the jerk, is discontinuous); an integrator on a fixed grid should split the
  grid cells that contain them;
- ``as_piecewise()``, the position as a :class:`PiecewisePolynomial` (exact integrators
  consume its ``breaks`` and local coefficients), or ``None`` if the profile is not
  piecewise polynomial.

The trapezoidal velocity profile follows thesis section 2.3, eq. 2.27-2.31:
``t_m = t_a + t_c + t_d`` and ``v_max = d0 / (t_m - 0.5 t_a - 0.5 t_d)``; the triangular
profile is the case ``t_c = 0``. The thesis notation ``[t_a, t_c, t_d, t_m]`` with ``*``
for the computed time and ``k t_jh`` for multiples of the half period
``t_jh = 1 / (2 f_jd)`` is read by :mod:`resvib.notation`. :class:`MotionSetup` says how a
system is driven by a motion (what :mod:`resvib.design` moves). This room imports the
signals and the errors.

This module is long because every profile documents its eight members (numpydoc, with
doctested examples); the code itself is about 250 lines.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike

from .errors import ResvibError, check_finite, check_nonnegative, check_positive
from .signals import PiecewiseBatch, PiecewisePolynomial, as_times, shaped_like

if TYPE_CHECKING:
    from .model import LinearModel

__all__ = [
    "CycloidalProfile",
    "MotionProfile",
    "MotionSetup",
    "PiecewiseMotion",
    "SCurveProfile",
    "TrapezoidalProfile",
    "cycloidal",
    "peak_velocity",
    "step_pulse",
    "trapezoidal",
    "trapezoidal_batch",
    "triangular",
]

#: Relative tolerance with which the four thesis times must add up, and below which a
#: computed time that comes out negative by rounding is taken as zero.
_SUM_TOLERANCE = 1e-9

_TIME_NAMES = ("t_acc", "t_con", "t_dec", "t_move")


def peak_velocity(distance: ArrayLike, t_acc: ArrayLike, t_con: ArrayLike,
                  t_dec: ArrayLike) -> float | np.ndarray:
    """v_max = d0 / (t_m - 0.5 t_acc - 0.5 t_dec) of a trapezoidal profile, eq. 2.27.

    Parameters
    ----------
    distance : float or array_like
        Travel d0 (m, or rad for a joint).
    t_acc, t_con, t_dec : float or array_like
        Acceleration, constant-velocity and deceleration times (s), broadcast together.

    Returns
    -------
    float or ndarray
        Peak velocity (m/s or rad/s), signed as ``distance``; for ``t_con = 0`` eq. 2.29.
    """
    return distance / (0.5 * t_acc + t_con + 0.5 * t_dec)


# ---------------------------------------------------------------------------------------
# Profiles
# ---------------------------------------------------------------------------------------


@runtime_checkable
class MotionProfile(Protocol):
    """What every motion profile offers; integrators and plots rely on nothing else.

    Attributes
    ----------
    distance : float
        Travel d0 (m, or rad for a joint); negative moves back.
    start : float
        Time at which the motion starts (s); before it the position is 0.
    t_move : float
        Motion time t_m (s); after ``start + t_move`` the position is ``distance``.
    breaks : ndarray
        Times (s) where the profile's pieces meet.
    v_max : float
        Peak velocity (m/s or rad/s), signed as ``distance``.
    max_acceleration : float
        Peak acceleration while speeding up (m/s**2 or rad/s**2), signed as ``distance``.
    max_deceleration : float
        Peak deceleration while slowing down (m/s**2 or rad/s**2), signed as
        ``distance``: the acceleration then is ``-max_deceleration``.
    """

    @property
    def distance(self) -> float:
        """Travel d0, m (rad for a joint)."""
        ...

    @property
    def start(self) -> float:
        """Start time of the motion, s."""
        ...

    @property
    def t_move(self) -> float:
        """Motion time t_m, s."""
        ...

    @property
    def breaks(self) -> np.ndarray:
        """Times where the profile's pieces meet, s."""
        ...

    @property
    def v_max(self) -> float:
        """Peak velocity, m/s (rad/s for a joint)."""
        ...

    @property
    def max_acceleration(self) -> float:
        """Peak acceleration, m/s^2 (rad/s^2 for a joint), signed as d0."""
        ...

    @property
    def max_deceleration(self) -> float:
        """Deceleration at the end of the motion, m/s^2 (rad/s^2 for a joint), signed as d0."""
        ...

    def position(self, t: ArrayLike) -> float | np.ndarray:
        """Position (m or rad) at times ``t`` (s).

        Parameters
        ----------
        t : float or array_like
            Finite times, s.

        Returns
        -------
        float or ndarray
            Float for scalar ``t``, else an array of the shape of ``t``; m, or rad for a joint.
        """
        ...

    def velocity(self, t: ArrayLike) -> float | np.ndarray:
        """Velocity (m/s or rad/s) at times ``t`` (s).

        Parameters
        ----------
        t : float or array_like
            Finite times, s.

        Returns
        -------
        float or ndarray
            Float for scalar ``t``, else an array of the shape of ``t``; m/s, or rad/s for a
            joint.
        """
        ...

    def acceleration(self, t: ArrayLike) -> float | np.ndarray:
        """Acceleration (m/s**2 or rad/s**2) at times ``t`` (s).

        Parameters
        ----------
        t : float or array_like
            Finite times, s.

        Returns
        -------
        float or ndarray
            Float for scalar ``t``, else an array of the shape of ``t``; m/s^2, or rad/s^2 for
            a joint.
        """
        ...

    def as_piecewise(self) -> PiecewisePolynomial | None:
        """The position as a PiecewisePolynomial, or None if it is not polynomial.

        Returns
        -------
        PiecewisePolynomial or None
        """
        ...


@dataclass(frozen=True, eq=False)
class MotionSetup:
    """How a system is driven by a motion profile (what :mod:`resvib.design` moves).

    Parameters
    ----------
    model : LinearModel
        The model a move is computed on (e.g. a link's lowest bending modes).
    input : str or tuple of str
        The driven input (a base displacement in m, a joint angle in rad), or the inputs
        driven together by one profile timing (a robot's joint angles), each with its own
        travel.
    output : str
        The judged output.
    half_periods : ndarray
        t_jh of the notation's ``k t<j>h`` entries, s, in mode order.
    rotational : bool
        The travel is an angle (rad; degrees only at the edges), not a distance (m).
    output_acceleration_gain : float or tuple of float
        The judged output's absolute acceleration adds this times the input's
        acceleration (a sensor at radius x_s on a rotating link: x_s theta''), m/rad;
        one gain per input where there are several.
    """

    model: LinearModel
    input: str | tuple[str, ...]
    output: str
    half_periods: np.ndarray
    rotational: bool = False
    output_acceleration_gain: float | tuple[float, ...] = 0.0

    def __post_init__(self) -> None:
        gains = np.atleast_1d(np.asarray(self.output_acceleration_gain, dtype=float))
        if gains.size not in (1, len(self.inputs)) or (gains.size == 1 and len(self.inputs) > 1
                                                       and gains[0] != 0.0):
            raise ResvibError(f"output_acceleration_gain = {self.output_acceleration_gain!r}: "
                              f"give one gain per input ({len(self.inputs)})")

    @property
    def inputs(self) -> tuple[str, ...]:
        """The driven inputs (one name for a single-input move)."""
        return (self.input,) if isinstance(self.input, str) else tuple(self.input)

    @property
    def gains(self) -> tuple[float, ...]:
        """``output_acceleration_gain`` per input (m/rad, or output units per input unit)."""
        gains = np.atleast_1d(np.asarray(self.output_acceleration_gain, dtype=float))
        if gains.size == 1:
            gains = np.full(len(self.inputs), gains[0])
        return tuple(float(g) for g in gains)

    def weights(self, travel) -> dict[str, float]:
        """The travel of every driven input, checked: {input: d} (m or rad).

        Parameters
        ----------
        travel : float or sequence of float
            One travel per input (a single number for a single input), m or rad.

        Returns
        -------
        dict of str to float
            m or rad.

        Raises
        ------
        ResvibError
            If the count differs from the inputs' or a travel is not finite.
        """
        try:
            values = np.atleast_1d(np.asarray(travel, dtype=float)).ravel()
        except (TypeError, ValueError):
            raise ResvibError(f"travel = {travel!r}: must be a number or one number per "
                              f"driven input ({', '.join(self.inputs)})") from None
        if values.size != len(self.inputs):
            raise ResvibError(f"travel = {travel!r}: expected {len(self.inputs)} value(s), one "
                              f"per driven input ({', '.join(self.inputs)})")
        return {name: check_finite(f"travel[{name}]" if values.size > 1 else "travel", v)
                for name, v in zip(self.inputs, values.tolist(), strict=True)}

    @property
    def timing_frequency_hz(self) -> float:
        """f of the first half period, 1/(2 t_1h), Hz."""
        return float(0.5 / self.half_periods[0])

    @property
    def input_unit(self) -> str:
        """The unit of the travel: ``rad`` for a rotation, else the model's input unit
        (``m`` for a base displacement, ``N`` for a force; ``""`` where not known)."""
        return "rad" if self.rotational else self.model.input_unit(self.inputs[0])

    @property
    def travel_names(self) -> tuple[str, str]:
        """The words of the travel and its peak rate, as results name them.

        ``("distance", "v_max")`` for a displacement (m), ``("angle", "omega_max")`` for
        a rotation (rad), ``("force", "rate_max")`` for a force (N), ``("moment",
        "rate_max")`` for a moment (N m) and ``("travel", "rate_max")`` otherwise.
        """
        if self.rotational:
            return "angle", "omega_max"
        return {"m": ("distance", "v_max"), "N": ("force", "rate_max"),
                "N m": ("moment", "rate_max")}.get(self.input_unit, ("travel", "rate_max"))


class PiecewiseMotion:
    """The kinematics of a profile whose position is a piecewise polynomial.

    A profile class stores its position in ``_piecewise`` and the derivatives in
    ``_velocity`` and ``_acceleration`` (:class:`~resvib.signals.PiecewisePolynomial`,
    built once); this base evaluates them. The units are the travel's: m (or rad for a
    joint), per s and per s^2.
    """

    _piecewise: PiecewisePolynomial
    _velocity: PiecewisePolynomial
    _acceleration: PiecewisePolynomial

    def as_piecewise(self) -> PiecewisePolynomial:
        """The position as a :class:`PiecewisePolynomial` (0 before ``start``, then the
        pieces of the motion and a final hold at ``distance``).

        Returns
        -------
        PiecewisePolynomial
        """
        return self._piecewise

    def position(self, t: ArrayLike) -> float | np.ndarray:
        """Position (m or rad) at times ``t`` (s); 0 before ``start``, d0 after the motion.

        Parameters
        ----------
        t : float or array_like
            Finite times, s.

        Returns
        -------
        float or ndarray
            Float for scalar ``t``, else an array of the shape of ``t``; m, or rad for a joint.
        """
        return self._piecewise(t)

    def velocity(self, t: ArrayLike) -> float | np.ndarray:
        """Velocity (m/s or rad/s) at times ``t`` (s); zero outside the motion.

        Parameters
        ----------
        t : float or array_like
            Finite times, s.

        Returns
        -------
        float or ndarray
            Float for scalar ``t``, else an array of the shape of ``t``; m/s, or rad/s for
            a joint.
        """
        return self._velocity(t)

    def acceleration(self, t: ArrayLike) -> float | np.ndarray:
        """Acceleration (m/s**2 or rad/s**2) at times ``t`` (s), right-continuous.

        Parameters
        ----------
        t : float or array_like
            Finite times, s.

        Returns
        -------
        float or ndarray
            Float for scalar ``t``, else an array of the shape of ``t``; m/s^2, or rad/s^2
            for a joint.
        """
        return self._acceleration(t)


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
    _piecewise: PiecewisePolynomial = field(init=False, repr=False, compare=False)
    _velocity: PiecewisePolynomial = field(init=False, repr=False, compare=False)
    _acceleration: PiecewisePolynomial = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "distance", check_finite("distance", self.distance))
        object.__setattr__(self, "t_acc", check_positive("t_acc", self.t_acc))
        object.__setattr__(self, "t_con", check_nonnegative("t_con", self.t_con))
        object.__setattr__(self, "t_dec", check_positive("t_dec", self.t_dec))
        object.__setattr__(self, "start", check_finite("start", self.start))
        piecewise = self._build_piecewise()
        object.__setattr__(self, "_piecewise", piecewise)
        object.__setattr__(self, "_velocity", piecewise.derivative(1))
        object.__setattr__(self, "_acceleration", piecewise.derivative(2))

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
        if not end_acc > self.start:
            raise ResvibError(
                f"t_acc = {self.t_acc!r}: too short to resolve at start = {self.start!r}"
            )
        if not end > end_con:
            raise ResvibError(
                f"t_dec = {self.t_dec!r}: too short to resolve at start + t_acc + t_con = "
                f"{end_con!r}"
            )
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


@dataclass(frozen=True)
class CycloidalProfile:
    """Cycloidal profile: d0 (t/T - sin(2 pi t/T) / (2 pi)) over the motion time T.

    Velocity and acceleration are zero at both ends; the jerk jumps there. Not a
    polynomial: :meth:`as_piecewise` returns ``None``.

    Parameters
    ----------
    distance : float
        Travel d0 (m, or rad for a joint); finite, may be negative.
    t_move : float
        Motion time T (s), > 0.
    start : float, optional
        Start time (s), default 0.

    Raises
    ------
    ResvibError
        If ``distance`` or ``start`` is not finite or ``t_move`` is not positive.

    Examples
    --------
    >>> p = CycloidalProfile(distance=2.0, t_move=1.0)
    >>> p.position(0.5), p.velocity(0.5), p.v_max
    (1.0, 4.0, 4.0)
    """

    distance: float
    t_move: float
    start: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "distance", check_finite("distance", self.distance))
        object.__setattr__(self, "t_move", check_positive("t_move", self.t_move))
        object.__setattr__(self, "start", check_finite("start", self.start))

    @property
    def v_max(self) -> float:
        """float: Peak velocity 2 d0 / T at mid-motion (m/s), signed."""
        return 2.0 * self.distance / self.t_move

    @property
    def max_acceleration(self) -> float:
        """float: Peak acceleration 2 pi d0 / T**2 at T/4 (m/s**2), signed."""
        return 2.0 * math.pi * self.distance / self.t_move**2

    @property
    def max_deceleration(self) -> float:
        """float: Peak deceleration 2 pi d0 / T**2 at 3T/4 (m/s**2), signed."""
        return self.max_acceleration

    @property
    def breaks(self) -> np.ndarray:
        """ndarray: ``[start, start + t_move]`` (s)."""
        return np.array([self.start, self.start + self.t_move])

    def _phase(self, t: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        """Return the clipped normalised time s in [0, 1] and a mask of t inside."""
        times = as_times(t)
        s = (times - self.start) / self.t_move
        inside = (s > 0.0) & (s < 1.0)
        return np.clip(s, 0.0, 1.0), inside

    def position(self, t: ArrayLike) -> float | np.ndarray:
        """Position (m) at times ``t`` (s); 0 before ``start``, d0 after the motion.

        Parameters
        ----------
        t : float or array_like
            Finite times, s.

        Returns
        -------
        float or ndarray
            Float for scalar ``t``, else an array of the shape of ``t``; m, or rad for a joint.
        """
        s, inside = self._phase(t)
        values = np.where(s >= 1.0, 1.0, s - np.sin(2.0 * np.pi * s) / (2.0 * np.pi))
        values = np.where(inside | (s >= 1.0), values, 0.0)
        return shaped_like(self.distance * values, t)

    def velocity(self, t: ArrayLike) -> float | np.ndarray:
        """Velocity (m/s) at times ``t`` (s); zero outside the motion.

        Parameters
        ----------
        t : float or array_like
            Finite times, s.

        Returns
        -------
        float or ndarray
            Float for scalar ``t``, else an array of the shape of ``t``; m/s, or rad/s for a
            joint.
        """
        s, inside = self._phase(t)
        values = np.where(inside, 1.0 - np.cos(2.0 * np.pi * s), 0.0)
        return shaped_like(self.distance / self.t_move * values, t)

    def acceleration(self, t: ArrayLike) -> float | np.ndarray:
        """Acceleration (m/s**2) at times ``t`` (s); zero outside the motion.

        Parameters
        ----------
        t : float or array_like
            Finite times, s.

        Returns
        -------
        float or ndarray
            Float for scalar ``t``, else an array of the shape of ``t``; m/s^2, or rad/s^2 for
            a joint.
        """
        s, inside = self._phase(t)
        values = np.where(inside, np.sin(2.0 * np.pi * s), 0.0)
        return shaped_like(self.max_acceleration * values, t)

    def as_piecewise(self) -> PiecewisePolynomial | None:
        """Return ``None``: the cycloid is not piecewise polynomial.

        Returns
        -------
        None
        """
        return None


def cycloidal(distance: float, t_move: float, start: float = 0.0) -> CycloidalProfile:
    """Build a :class:`CycloidalProfile` of travel ``distance`` (m) over ``t_move`` (s).

    Parameters
    ----------
    distance : float
        Travel d0, m (rad for a joint).
    t_move : float
        Motion time, s.
    start : float, optional
        Start time of the motion, s; default 0.

    Returns
    -------
    CycloidalProfile

    Examples
    --------
    >>> cycloidal(1.0, 2.0).v_max
    1.0
    """
    return CycloidalProfile(distance, t_move, start=start)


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
    _piecewise: PiecewisePolynomial = field(init=False, repr=False, compare=False)
    _velocity: PiecewisePolynomial = field(init=False, repr=False, compare=False)
    _acceleration: PiecewisePolynomial = field(init=False, repr=False, compare=False)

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
        piecewise = self._build()
        object.__setattr__(self, "_piecewise", piecewise)
        object.__setattr__(self, "_velocity", piecewise.derivative(1))
        object.__setattr__(self, "_acceleration", piecewise.derivative(2))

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

    def _build(self) -> PiecewisePolynomial:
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
