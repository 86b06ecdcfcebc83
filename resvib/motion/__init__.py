"""Motion profiles: trapezoidal, triangular, S-curve, cycloidal and the smooth step pulse.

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
system is driven by a motion (what :mod:`resvib.design` moves).

The rooms: :mod:`~resvib.motion.base` (the protocol every profile meets and the
piecewise-polynomial kinematics), :mod:`~resvib.motion.trapezoid` (trapezoids, S-curves,
their batches, the one home of v_max and the time-optimal moves in closed form),
:mod:`~resvib.motion.cycloid` and :mod:`~resvib.motion.setup` (:class:`MotionSetup`).
They import the signals and the errors only.
"""

from .base import MotionProfile, PiecewiseMotion
from .cycloid import CycloidalProfile, cycloidal
from .setup import MotionSetup
from .trapezoid import (
    SCurveProfile,
    TrapezoidalProfile,
    cruise_time,
    full_speed_time,
    peak_velocity,
    shortest_profile,
    shortest_times,
    step_pulse,
    stretched_times,
    trapezoidal,
    trapezoidal_batch,
    triangular,
)

__all__ = [
    "CycloidalProfile",
    "MotionProfile",
    "MotionSetup",
    "PiecewiseMotion",
    "SCurveProfile",
    "TrapezoidalProfile",
    "cruise_time",
    "cycloidal",
    "full_speed_time",
    "peak_velocity",
    "shortest_profile",
    "shortest_times",
    "step_pulse",
    "stretched_times",
    "trapezoidal",
    "trapezoidal_batch",
    "triangular",
]
