"""What every motion profile offers (:class:`MotionProfile`) and the kinematics of the
piecewise-polynomial ones (:class:`PiecewiseMotion`). This room imports the signals only.
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike

from ..signals import PiecewisePolynomial

__all__ = ["MotionProfile", "PiecewiseMotion"]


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


class PiecewiseMotion:
    """The kinematics of a profile whose position is a piecewise polynomial.

    A profile class stores its position in ``_piecewise`` and the derivatives in
    ``_velocity`` and ``_acceleration`` (:class:`~resvib.signals.PiecewisePolynomial`,
    built once); this base evaluates them. A class that defines ``_build_piecewise()``
    instead builds them on first use (a profile then costs its scalar checks only, a few
    microseconds, until it is evaluated). The units are the travel's: m (or rad for a
    joint), per s and per s^2.
    """

    _piecewise: PiecewisePolynomial
    _velocity: PiecewisePolynomial
    _acceleration: PiecewisePolynomial

    def __getattr__(self, name: str):
        """Build the kinematics on first use (only called where the attribute is missing)."""
        if name in ("_piecewise", "_velocity", "_acceleration") and hasattr(
                type(self), "_build_piecewise"):
            self._keep(self._build_piecewise())
            return self.__dict__[name]
        raise AttributeError(f"{type(self).__name__!r} object has no attribute {name!r}")

    def _keep(self, piecewise: PiecewisePolynomial) -> None:
        """Store the position and its two derivatives (a frozen dataclass's fields)."""
        object.__setattr__(self, "_piecewise", piecewise)
        object.__setattr__(self, "_velocity", piecewise.derivative(1))
        object.__setattr__(self, "_acceleration", piecewise.derivative(2))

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
