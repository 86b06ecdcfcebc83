"""The cycloidal profile: zero velocity and acceleration at both ends, not polynomial.
This room imports the signals and the errors.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from ..errors import check_finite, check_positive
from ..signals import PiecewisePolynomial, as_times, shaped_like

__all__ = ["CycloidalProfile", "cycloidal"]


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
