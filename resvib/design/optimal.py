"""Moves designed against residual vibration: exact zeros, shortest moves under limits.

Every rest-to-rest profile of this room is a trapezoid (times ``t_acc, t_con, t_dec``) or
its jerk-limited S-curve (jerk ramps ``t_jerk_acc, t_jerk_dec``). Mode k's modal deviation
after the move is ``P_k J(lambda_k)`` with the profile's spectrum J
(:func:`~resvib.design.engine.spectrum`, one formula for NumPy and for CasADi symbols,
checked against :mod:`resvib.solvers.modal` by the tests), and the residual energy of
modes 1..m over the window, at a frequency factor s, is a fixed quadratic form in
``[Re J, Im J]`` at the scaled eigenvalues s lambda_k
(:func:`~resvib.design.engine.residual_energy`): the engine's CasADi form.

- :func:`zero_residual_move`: t_m fixed, t_acc and t_dec solved so that mode j's
  residual is exactly zero, with damping (the whole-period rule t_dec = 2k t_jh cancels
  only the deceleration phase, and only undamped; :func:`rule_residual_ratio` shows what
  it leaves against zeta and f t_m);
- :func:`shortest_move`: the shortest profile under v <= v_max, a <= a_max (jerk <= j_max
  for an S-curve) with optional conditions: t_dec fixed (the thesis rule), mode j's
  residual exactly zero, or the residual RMS of modes 1..m at most epsilon at the nominal
  frequencies and at s = 1 +- delta (robustness), solved by CasADi ``nlpsol``/IPOPT from
  several starts; no feasible design found is an error that says so;
- :func:`quietest_move`: the move of the smallest worst residual within +-delta under a
  time budget (the optimal row of :func:`resvib.design.design`).

The limits bind the peak speed, acceleration and jerk through the one home of the
trapezoid's kinematics (:func:`resvib.motion.full_speed_time`,
:func:`~resvib.motion.peak_velocity`, :func:`~resvib.motion.cruise_time`). CasADi is
imported by the NLPs only. This room imports the motion, the engine and the shapers.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares

from ..errors import ResvibError, check_positive
from ..motion import (
    SCurveProfile,
    TrapezoidalProfile,
    cruise_time,
    full_speed_time,
    peak_velocity,
    shortest_times,
)
from ..parallel import interruptible
from ..signals import ceil_to_grid
from ..solvers.nlp import InterruptibleNLP
from .engine import ModalResidual, residual_energy, spectrum, trapezoid_spectrum
from .shapers import ShapedProfile, Shaper
from .synchronised import axis_limits

__all__ = ["FEASIBLE", "MARGIN", "ROBUST_POINTS", "Limits", "constraint_violation",
           "limit_rows", "quietest_move", "rule_residual_ratio", "shortest_move",
           "zero_residual_move"]

#: Largest relative constraint violation of an accepted design.
#: Largest relative constraint violation of an accepted design (dimensionless).
FEASIBLE = 1e-6
#: Relative margin the NLPs keep from the limits and the time budget (dimensionless).
MARGIN = 1e-9
_ZERO = 1e-10  # |J| / d of an accepted zero-residual design
#: Fractions of delta at which the NLPs bound the residual (besides s = 1).
ROBUST_POINTS = (-1.0, -0.75, -0.5, -0.25, 0.25, 0.5, 0.75, 1.0)


@dataclass(frozen=True)
class Limits:
    """Drive limits of a move; every driven input must respect them.

    Each limit is one value for every input or one per input (a robot's joints in the
    order of its inputs, :func:`~resvib.design.synchronised.axis_limits`).

    Parameters
    ----------
    v_max : float or sequence of float
        Largest speed, m/s (rad/s for a joint), > 0.
    a_max : float or sequence of float
        Largest acceleration and deceleration, m/s^2 (rad/s^2), > 0.
    jerk : float, sequence of float or None
        Largest jerk, m/s^3 (rad/s^3), > 0; None: unlimited (trapezoids).
    """

    v_max: float | tuple[float, ...]
    a_max: float | tuple[float, ...]
    jerk: float | tuple[float, ...] | None = None

    def __post_init__(self) -> None:
        for name in ("v_max", "a_max", "jerk"):
            value = getattr(self, name)
            if value is None and name == "jerk":
                continue
            if isinstance(value, (list, tuple, np.ndarray)):
                if not len(value) or any(v is None for v in value):
                    raise ResvibError(f"{name} = {value!r}: give one positive number per "
                                      "input, or one for all")
                values = tuple(check_positive(name, float(v)) for v in value)
                object.__setattr__(self, name, values if len(values) > 1 else values[0])
            else:
                object.__setattr__(self, name, check_positive(name, value))

    @property
    def family(self) -> str:
        """``"scurve"`` with a jerk limit, else ``"trapezoid"``."""
        return "trapezoid" if self.jerk is None else "scurve"

    @property
    def per_axis(self) -> bool:
        """bool: Whether a limit is given per input (a tuple)."""
        return any(isinstance(v, tuple) for v in (self.v_max, self.a_max, self.jerk))

    def axes(self, count: int) -> tuple[Limits, ...]:
        """The limits of each of ``count`` inputs, one scalar Limits each.

        Parameters
        ----------
        count : int
            Number of driven inputs.

        Returns
        -------
        tuple of Limits
            SI units of the travels.

        Raises
        ------
        ResvibError
            If a per-input limit has another count (naming it and the count).
        """
        vs, accs, jerks = axis_limits(count, self.v_max, self.a_max, self.jerk)
        return tuple(Limits(*one) for one in zip(vs, accs, jerks, strict=True))

    def one_timing(self, travels: Sequence[float]) -> Limits:
        """Scalar limits of one timing for every input, on the largest travel.

        Every input follows one profile scaled to its travel d_i; the profile of the
        largest travel D keeps input i's limits when its speed, acceleration and jerk stay
        within min_i limit_i D / |d_i| (inputs that do not move bind nothing).

        Parameters
        ----------
        travels : sequence of float
            Travel of every driven input, m or rad.

        Returns
        -------
        Limits
            Scalar, SI units of the largest travel; equal to these limits where they are
            scalar.
        """
        if not self.per_axis:
            return self
        travels = [abs(float(d)) for d in travels]
        largest = max(travels)
        axes = self.axes(len(travels))
        moving = [(d, one) for d, one in zip(travels, axes, strict=True) if d > 0]
        if not moving:
            raise ResvibError(f"travels = {travels!r}: no input moves")
        jerk = None if self.jerk is None else min(one.jerk * largest / d for d, one in moving)
        return Limits(min(one.v_max * largest / d for d, one in moving),
                      min(one.a_max * largest / d for d, one in moving), jerk)


def _scalar(limits: Limits) -> Limits:
    if limits.per_axis:
        raise ResvibError(f"limits = {limits!r}: per-input limits; give scalar ones (for one "
                          "timing of every input: limits.one_timing(travels))")
    return limits


def _lambda(frequency_hz: float, zeta: float) -> complex:
    omega = 2 * math.pi * frequency_hz
    return complex(-zeta * omega, omega * math.sqrt(1 - zeta * zeta))


# ---------------------------------------------------------------- item 3: exact zeros
def rule_residual_ratio(damping_ratio, f_t_move, k: int = 1) -> np.ndarray:
    """What the rule t_dec = 2k t_1h leaves, as a fraction of the t_dec = t_1h residual.

    Both are triangular-free trapezoids with t_con = 0 and t_acc = t_m - t_dec of a mode
    of frequency f (Hz) and damping zeta, t_1h = 1/(2 f_d); the ratio
    ``|J(rule)| / |J(t_dec = t_1h)|`` depends only on zeta and f t_m. Undamped with
    f t_m = 2.25 it is 25 %: the acceleration phase's own residual.

    Parameters
    ----------
    damping_ratio : float or array_like
        zeta in [0, 1), dimensionless.
    f_t_move : float or array_like
        f t_m, dimensionless (the move in periods of the undamped mode).
    k : int
        The rule's multiple (t_dec = 2k t_1h).

    Returns
    -------
    ndarray
        Dimensionless, of the broadcast shape.
    """
    zeta, ft = np.broadcast_arrays(np.asarray(damping_ratio, float), np.asarray(f_t_move,
                                                                               float))
    out = np.empty(zeta.shape)
    for index in np.ndindex(zeta.shape):
        z = float(zeta[index])
        if not 0 <= z < 1:
            raise ResvibError(f"damping_ratio = {z!r}: must be in [0, 1)")
        lam = _lambda(1.0, z)
        half = 0.5 / math.sqrt(1 - z * z)
        if ft[index] <= 2 * k * half:
            raise ResvibError(f"f t_m = {ft[index]!r}: must exceed 2k f t_1h = "
                              f"{2 * k * half:.6g} (room for the deceleration)")
        rule = trapezoid_spectrum(lam, ft[index] - 2 * k * half, 0.0, 2 * k * half)
        worst = trapezoid_spectrum(lam, ft[index] - half, 0.0, half)
        out[index] = abs(rule) / abs(worst)
    return out


def zero_residual_move(frequency_hz: float, damping_ratio: float, distance: float,
                       t_move: float) -> TrapezoidalProfile | SCurveProfile:
    """A move of motion time t_m that leaves one (damped) mode exactly at rest.

    One mode's residual vanishes where its spectrum ``J(lambda)`` does, a complex
    condition (two real equations) that depends on the mode's eigenvalue only, not on the
    model around it. With t_m fixed:

    1. a trapezoid: t_acc and t_dec are solved (t_con = t_m - t_acc - t_dec >= 0) by
       ``scipy.optimize.least_squares`` from starts at whole and half damped periods; of
       the zeros found, the one nearest the thesis rule (t_dec one damped period) wins;
    2. where no trapezoid of this t_m has a zero (with damping the two zero curves need
       not cross inside t_acc + t_dec <= t_m), an asymmetric S-curve: t_acc, t_dec and the
       jerk ramps of each phase are solved, and the zero with the shortest ramps wins.

    Parameters
    ----------
    frequency_hz : float
        Undamped natural frequency f of the mode, Hz.
    damping_ratio : float
        zeta in [0, 1), dimensionless.
    distance : float
        Travel d0, m or rad.
    t_move : float
        Motion time t_m, s.

    Returns
    -------
    TrapezoidalProfile or SCurveProfile
        |J| / d0 below 1e-10 at the mode.

    Raises
    ------
    ResvibError
        If neither family has a zero for this t_m (say so, with the advice to free t_m:
        :func:`shortest_move` with ``zero_modes``).
    """
    frequency = check_positive("frequency_hz", frequency_hz)
    if not 0 <= damping_ratio < 1:
        raise ResvibError(f"damping_ratio = {damping_ratio!r}: must be in [0, 1)")
    t_move = check_positive("t_move", t_move)
    lam = _lambda(frequency, damping_ratio)
    period = 1.0 / (frequency * math.sqrt(1 - damping_ratio**2))
    rule = (max(t_move - period, 1e-6 * t_move), min(period, t_move * (1 - 1e-6)))
    grid = np.arange(0.5, t_move / period + 0.5, 0.5) * period
    starts = [rule] + [(a, b) for a in grid for b in grid if a + b < t_move]

    starts = [(a, b) for a, b in starts if min(a, b) > 0.01 * period]

    def equations(x, family):
        if family == "scurve" and min(x[0] - x[2], x[1] - x[3]) <= 0:
            return [1e3] * 5  # no constant-acceleration part is left: outside the family
        times = [x[0], t_move - x[0] - x[1], x[1], *x[2:]]
        re, im = spectrum([lam], times, family)
        out = [float(re[0]), float(im[0]), 10 * max(0.0, x[0] + x[1] - t_move)]
        if family == "scurve":
            out += [10 * max(0.0, 2 * x[2] - x[0]), 10 * max(0.0, 2 * x[3] - x[1])]
        return out

    lo, hi = 1e-6 * t_move, t_move * (1 - 1e-6)
    for family in ("trapezoid", "scurve"):
        found = []
        for start in starts:
            for fraction in ((None,) if family == "trapezoid" else (0.1, 0.3, 0.45)):
                x0 = list(start) if fraction is None else [start[0], start[1],
                                                           fraction * start[0],
                                                           fraction * start[1]]
                size = len(x0)
                upper = [hi] * 2 + [0.5 * hi] * (size - 2)
                x0 = np.clip(x0, lo * (1 + 1e-9), np.array(upper) * (1 - 1e-9))
                fit = least_squares(equations, x0, args=(family,), bounds=([lo] * size, upper),
                                    xtol=1e-15, ftol=1e-15, gtol=1e-15, max_nfev=200)
                x = fit.x
                feasible = x[0] + x[1] <= t_move * (1 + 1e-12) and (
                    family == "trapezoid" or (2 * x[2] <= x[0] and 2 * x[3] <= x[1]))
                if feasible and math.hypot(*equations(x, family)[:2]) < _ZERO:
                    key = (math.hypot(x[0] - rule[0], x[1] - rule[1]) if family == "trapezoid"
                           else x[2] + x[3])
                    found.append((key, list(x)))
        if found:
            x = min(found)[1]
            times = [x[0], max(t_move - x[0] - x[1], 0.0), x[1], *x[2:]]
            return _profile(times, family, distance)
    raise ResvibError(f"t_move = {t_move!r}: no trapezoid or S-curve of this motion time leaves "
                      f"the {frequency:g} Hz mode (zeta = {damping_ratio:g}) exactly at rest; "
                      "free the motion time (shortest_move with zero_modes) or try another")


@dataclass(frozen=True)
class _Problem:
    """What the shortest move must satisfy (see :func:`shortest_move`)."""

    limits: Limits
    scale: float
    t_dec: float | None = None
    zero_modes: tuple[int, ...] = ()
    residual_modes: tuple[int, ...] = ()
    max_residual: float | None = None
    robust: float | None = None


def _profile(x, family: str, distance: float) -> TrapezoidalProfile | SCurveProfile:
    """The profile of times x (3 for a trapezoid, 5 for an S-curve) and a travel."""
    if family == "trapezoid" or len(x) == 3:
        return TrapezoidalProfile(distance, x[0], max(x[1], 0.0), x[2])
    return SCurveProfile(distance, x[0], max(x[1], 0.0), x[2], min(x[3], 0.5 * x[0]),
                         min(x[4], 0.5 * x[2]))


def limit_rows(times, limits: Limits, scale: float):
    """Constraints lbg <= g <= ubg of the limits on profile times (trapezoid: 3, S-curve: 5).

    v_max (0.5 t_acc + t_con + 0.5 t_dec) >= |d|, a_max (t_phase - t_jerk) (...) >= |d|,
    j_max t_jerk (t_phase - t_jerk) (...) >= |d| with a jerk limit, t_phase >= 2 t_jerk;
    each scaled to be 1 at the limit.

    Parameters
    ----------
    times : sequence of casadi.MX or casadi.SX
        The profile's phase durations t_acc, t_con, t_dec (and the two jerk times of an
        S-curve), s.
    limits : Limits
        The drive's limits (SI).
    scale : float
        The travel |d| the scalar limits bind, m or rad.

    Returns
    -------
    g : list
        The constraint expressions (dimensionless, 1 at a limit).
    lbg, ubg : list of float
        Their lower and upper bounds (dimensionless).
    """
    import casadi as ca

    ta, tc, td = times[0], times[1], times[2]
    length = full_speed_time(ta, tc, td)
    one = 1.0 + MARGIN
    g, lbg = [limits.v_max * length / scale], [one]
    jerks = (0.0, 0.0) if len(times) == 3 else (times[3], times[4])
    for phase, jerk_time in zip((ta, td), jerks, strict=True):
        g.append(limits.a_max * (phase - jerk_time) * length / scale)
        lbg.append(one)
        if len(times) > 3:
            g.append(phase - 2 * jerk_time)
            lbg.append(0.0)
            if limits.jerk is not None:
                g.append(limits.jerk * jerk_time * (phase - jerk_time) * length / scale)
                lbg.append(one)
    return g, lbg, [ca.inf] * len(g)


def within_limits(x, limits: Limits, scale: float) -> list[float]:
    """Profile times x (s) stretched by the smallest factor >= 1 that puts the peak
    speed, acceleration and jerk within the limits (an NLP's last 1e-10 of excess)."""
    x = [float(v) for v in x]
    speed = peak_velocity(scale, x[0], x[1], x[2])
    jerks = (0.0, 0.0) if len(x) == 3 else (x[3], x[4])
    factor = max(1.0, speed / limits.v_max)
    for phase, jerk_time in zip((x[0], x[2]), jerks, strict=True):
        peak = speed / (phase - jerk_time)
        factor = max(factor, math.sqrt(peak / limits.a_max))
        if limits.jerk is not None and jerk_time > 0:
            factor = max(factor, (peak / jerk_time / limits.jerk) ** (1 / 3))
    return [v * factor for v in x]


def constraint_violation(values, lbg, ubg) -> float:
    """Largest relative violation of lbg <= values <= ubg.

    Parameters
    ----------
    values : array_like
        The constraint values g (dimensionless, as :func:`limit_rows` scales them).
    lbg, ubg : sequence of float
        Their lower and upper bounds (dimensionless, as the values).

    Returns
    -------
    float
        max over rows of the violation divided by max(1, |bound|); dimensionless, 0 if
        every row is met.
    """
    lo, hi = np.array(lbg, dtype=float), np.array(ubg, dtype=float)
    return float(np.max(np.concatenate([np.maximum(lo - values, 0.0) / np.maximum(1.0, np.abs(
        lo)), np.maximum(values - hi, 0.0) / np.maximum(1.0, np.abs(hi))]), initial=0.0))


def _rigid_trapezoid(limits: Limits, scale: float) -> list[float]:
    t_acc, t_con, _ = shortest_times(scale, limits.v_max, limits.a_max)
    return [t_acc, t_con, t_acc]


def _rule_trapezoid(limits: Limits, scale: float, t_dec: float) -> list[float]:
    """The shortest trapezoid with a given t_dec (closed form, see the module notes)."""
    a = limits.a_max
    # the positive root of vp^2/a + vp t_dec = 2 scale, in the form without cancellation
    # (-t/2 + sqrt(t^2/4 + 2s/a)) a loses every digit when 2s/a << t^2: 0 at a = 1e99)
    vp_flat = 2 * scale / (0.5 * t_dec + math.sqrt(0.25 * t_dec**2 + 2 * scale / a))
    vp = min(limits.v_max, a * t_dec, vp_flat)
    ta = vp / a
    return [ta, max(cruise_time(scale / vp, ta, t_dec), 0.0), t_dec]


@interruptible()
def shortest_move(engine: ModalResidual, limits: Limits, *, scale: float | None = None,
                  t_dec: float | None = None, zero_modes: Sequence[int] = (),
                  residual_modes: Sequence[int] = (), max_residual: float | None = None,
                  robust: float | None = None, starts: int = 8, shaper: Shaper | None = None
                  ) -> TrapezoidalProfile | SCurveProfile | ShapedProfile:
    """The shortest move under the limits that meets the given residual conditions.

    Minimises t_m = t_acc + t_con + t_dec over trapezoids (S-curves with a jerk limit)
    subject to, for the largest travel |d| of the driven inputs,

    - v_max(0.5 t_acc + t_con + 0.5 t_dec) >= |d| (peak speed), a_max t_a (0.5 t_acc +
      t_con + 0.5 t_dec) >= |d| with t_a = t_acc - t_jerk_acc (and likewise for the
      deceleration), jerk: j_max t_jerk (t_acc - t_jerk) (...) >= |d|; 2 t_jerk <= t_acc;
    - t_dec fixed (``t_dec``, the thesis rule);
    - Re J = Im J = 0 at each mode of ``zero_modes`` (its residual exactly zero);
    - residual RMS of the modes ``residual_modes`` at most ``max_residual`` at the model's
      frequencies and, with ``robust`` = delta, at s = 1 + f delta, f = +-1/4, +-1/2,
      +-3/4, +-1 (every mode scaled).

    Without residual conditions the move is a closed form: the time-optimal one
    (:func:`~resvib.motion.shortest_times`, the profile a time-optimal planner such as
    Ruckig gives), or with a fixed ``t_dec`` the shortest trapezoid of that deceleration.
    Otherwise CasADi ``nlpsol`` with IPOPT runs from ``starts`` starting points (the rigid
    time-optimal move, the rule, moves stretched by half periods); the shortest feasible
    result wins. The jump form of J is exact, so the design's residual is that of the
    closed form that :class:`~resvib.solvers.modal.ModalSolver` computes.

    Parameters
    ----------
    engine : ModalResidual
        The setup, travel and window.
    limits : Limits
        v_max (m/s or rad/s), a_max (per s^2) and the jerk limit (per s^3).
    scale : float, optional
        The travel the limits bind, m or rad (default the largest |travel|).
    t_dec : float, optional
        A fixed deceleration time, s.
    zero_modes : sequence of int
        Modes whose residual must vanish.
    residual_modes : sequence of int
        Modes whose residual RMS is bounded by ``max_residual``.
    max_residual : float, optional
        epsilon, in the output's units (m or rad).
    robust : float, optional
        delta, dimensionless (0.1 for +-10 %).
    starts : int
        Number of starting points.
    shaper : Shaper, optional
        Design the profile that this shaper then shapes (its spectrum multiplies J; the
        shaped move keeps the limits of the base since the amplitudes are positive and
        sum to 1); t_m then includes the shaper's duration (s).

    Returns
    -------
    TrapezoidalProfile or SCurveProfile or ShapedProfile
        Of the first input's travel (m or rad); shaped with ``shaper``.

    Raises
    ------
    ResvibError
        If no start converges to a feasible design (naming the conditions).
    """
    import casadi as ca

    limits = _scalar(limits)
    travels = np.array(list(engine.weights.values()))
    scale = float(np.max(np.abs(travels))) if scale is None else check_positive("scale",
                                                                               scale)
    family = limits.family
    problem = _Problem(limits, scale, t_dec, tuple(engine.check_modes(zero_modes)
                                                   if zero_modes else ()),
                       tuple(engine.check_modes(residual_modes) if residual_modes else ()),
                       max_residual, robust)
    if shaper is not None and (problem.zero_modes or not problem.residual_modes):
        raise ResvibError("shaper: only with a residual bound (residual_modes, max_residual)")
    if problem.residual_modes and problem.max_residual is None:
        raise ResvibError("max_residual: required with residual_modes (epsilon, output units)")
    if max_residual is not None and not check_positive("max_residual", max_residual) ** 2 \
            * engine.t_res > 1e-280:
        raise ResvibError(f"max_residual = {max_residual!r}: too small to bound (its square "
                          "underflows); no feasible design exists so near zero")
    if robust is not None and not 0 < robust < 1:
        raise ResvibError(f"robust = {robust!r}: must be in (0, 1) (a fraction, 0.1 = 10 %)")
    size = 3 if family == "trapezoid" else 5
    first = float(travels[0])
    if not (problem.zero_modes or problem.residual_modes) and (t_dec is None
                                                                 or family == "trapezoid"):
        if t_dec is None:  # the time-optimal move, closed form (limits bound |scale|)
            t_acc, t_con, t_jerk = shortest_times(scale, limits.v_max, limits.a_max,
                                                  limits.jerk)
            return _profile([t_acc, t_con, t_acc, t_jerk, t_jerk], family, first)
        return _profile(_rule_trapezoid(limits, scale, check_positive("t_dec", t_dec)),
                        family, first)  # closed form
    first_period = 1.0 / engine.frequency_hz(1)
    tiny = 1e-4 * first_period
    grid = np.linspace(-robust, robust, 41) if robust else np.zeros(1)
    best = None
    # the family of the limits; without a jerk limit S-curves compete too when a residual
    # bound asks for more shapes than a trapezoid has (jerk ramps are free smoothing)
    sizes = [size] + ([5] if size == 3 and (problem.residual_modes
                                           or len(problem.zero_modes) > 1) else [])
    for size in sizes:
        found = None
        if 2 * len(problem.zero_modes) > size - (t_dec is not None):
            continue  # more equations than times: no trapezoid zeroes two modes
        kind = "trapezoid" if size == 3 else "scurve"
        lbx = [tiny, 0.0, tiny] + [tiny, tiny][: size - 3]
        ubx = [ca.inf] * size
        if t_dec is not None:
            lbx[2] = ubx[2] = check_positive("t_dec", t_dec)
        factors = [1.0]
        if robust:
            factors += [1.0 + f * robust for f in ROBUST_POINTS]
        for _ in range(4):  # cutting planes: the worst error of the grid joins the points
            found = _solve_shortest(engine, limits, problem, kind, size, factors, lbx, ubx,
                                    _starts(limits, scale, t_dec, first_period, starts),
                                    shaper)
            if found is None or not problem.residual_modes:
                break
            _, signal = engine.signal(_shaped(_profile(found, kind, first), shaper))
            rms = engine.curve(signal, grid, modes=problem.residual_modes)["rms_displacement"]
            if rms.max() <= problem.max_residual * (1 + 1e-6):
                break
            factors.append(1.0 + float(grid[np.argmax(rms)]))
            found = None
        if found is not None and (best is None or sum(found[:3]) < sum(best[:3])):
            best = list(found)
    if best is None:
        wanted = [f"mode {j} residual zero" for j in problem.zero_modes]
        if problem.residual_modes:
            wanted.append(f"residual RMS of modes {list(problem.residual_modes)} <= "
                          f"{problem.max_residual:.3g}" + (f" within +-{100 * robust:g} %"
                                                           if robust else ""))
        raise ResvibError(f"no feasible design found from {starts} starts for v_max = "
                          f"{limits.v_max:g}, a_max = {limits.a_max:g}"
                          + (f", jerk = {limits.jerk:g}" if limits.jerk else "")
                          + (f", t_dec = {t_dec:g} s" if t_dec is not None else "")
                          + (": " + ", ".join(wanted) if wanted else ""))
    return _shaped(_profile(within_limits(best, limits, scale), "trapezoid" if len(best) == 3
                            else "scurve", first), shaper)


def _shaped(profile, shaper: Shaper | None):
    return profile if shaper is None else ShapedProfile(profile, shaper)


def _solve_shortest(engine, limits, problem, family, size, factors, lbx, ubx, starts,
                    shaper=None):
    """The shortest feasible x over the starts, or None (see :func:`shortest_move`)."""
    import casadi as ca

    x = ca.SX.sym("x", size)
    times = [x[i] for i in range(size)]
    g, lbg, ubg = limit_rows(times, limits, problem.scale)
    for mode in problem.zero_modes:
        lam = engine.eigenvalues[engine.first_index(mode)]
        re, im = spectrum([lam], times, family, ca)
        g += [re, im]
        lbg += [0.0, 0.0]
        ubg += [0.0, 0.0]
    if problem.residual_modes:
        bound = problem.max_residual**2 * engine.t_res
        for factor in factors:
            g.append(residual_energy(engine, times, family, problem.residual_modes, factor,
                                     ca, shaper) / bound)
            lbg.append(-ca.inf)
            ubg.append(1.0)
    options = {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes",
               "show_eval_warnings": False, "ipopt.max_iter": 300, "ipopt.tol": 1e-10,
               "ipopt.constr_viol_tol": 1e-10}
    solver = InterruptibleNLP(
        "shortest_move", {"x": x, "f": times[0] + times[1] + times[2], "g": ca.vertcat(*g)},
        options)
    check = ca.Function("check", [x], [ca.vertcat(*g)])
    best, tried = None, set()
    for start in starts:
        start = start[:size]
        start[0] = max(start[0], lbx[0])
        start[2] = lbx[2] if lbx[2] == ubx[2] else max(start[2], lbx[2])
        if tuple(start) in tried:  # the same start solves to the same point: once
            continue
        tried.add(tuple(start))
        result = solver(x0=start, lbx=lbx, ubx=ubx, lbg=lbg, ubg=ubg)
        xs = np.minimum(np.maximum(np.array(result["x"]).ravel(), lbx), ubx)
        if constraint_violation(np.array(check(xs)).ravel(), lbg, ubg) <= FEASIBLE and (
                best is None or xs[:3].sum() < best[:3].sum()):
            best = xs
    return best


def _starts(limits: Limits, scale: float, t_dec: float | None, period: float,
            count: int) -> list[list[float]]:
    """Starting points: the rigid move (or the rule), then phases of whole and half
    periods with the cruise the speed limit needs, and jerk ramps for S-curves."""
    rigid = _rigid_trapezoid(limits, scale) if t_dec is None else _rule_trapezoid(
        limits, scale, t_dec)
    jerk_time = 0.0 if limits.jerk is None else limits.a_max / limits.jerk
    out = [rigid]
    for k in (0.5, 1.0, 1.5, 2.0, 3.0, 0.75, 2.5, 4.0):
        ta = max(rigid[0], k * period)
        td = rigid[2] if t_dec is not None else max(rigid[2], k * period)
        tc = max(cruise_time(scale / limits.v_max, ta, td), 0.0)
        if k in (1.0, 2.0):  # phases of whole periods whose midpoints are whole periods
            spacing = ceil_to_grid(full_speed_time(ta, tc, td), period)
            out.append([ta, cruise_time(spacing, ta, td), td])
        out.append([ta, tc, td])
    result = []
    for ta, tc, td in out[:max(count, 1) + 2]:
        jt = min(max(jerk_time, 0.05 * ta), 0.45 * ta)
        jd = min(max(jerk_time, 0.05 * td), 0.45 * td)
        result.append([ta + 2 * jt, tc, td + 2 * jd if t_dec is None else td, jt, jd])
    return result


@interruptible()
def quietest_move(engine: ModalResidual, limits: Limits, modes: Sequence[int], robust: float,
                  max_time: float, seeds: Sequence, errors: np.ndarray,
                  shapers: Sequence[Shaper | None] = (None,)
                  ) -> TrapezoidalProfile | SCurveProfile | ShapedProfile:
    """The move of the smallest worst residual within +-robust with t_m <= max_time.

    The epigraph form: minimise r subject to E(s) / E_ref <= r at s = 1 and at
    1 + f delta (f = +-1/4, +-1/2, +-3/4, +-1), the limits (as :func:`shortest_move`) and
    t_m <= max_time, over trapezoids and S-curves (jerk ramps are free smoothing even
    without a jerk limit), each also followed by each of ``shapers`` (its duration then
    comes off the time), with CasADi ``nlpsol``/IPOPT from the seeds and the seeds given
    jerk ramps. Candidates, the seeds among them, are ranked by the worst residual RMS on
    ``errors`` (every mode scaled), so the result is never worse there than the best seed
    that fits the time.

    Parameters
    ----------
    engine : ModalResidual
        The setup, travel and window.
    limits : Limits
        v_max (m/s or rad/s), a_max (per s^2) and the jerk limit (per s^3).
    modes : sequence of int
        1-based modes whose residual counts.
    robust : float
        delta in (0, 1), dimensionless.
    max_time : float
        Longest t_m, s.
    seeds : sequence of TrapezoidalProfile or SCurveProfile
        Starting designs (e.g. the thesis rule and the rigid move), travel of the first
        input (m or rad).
    errors : ndarray
        Frequency errors of the ranking, dimensionless.
    shapers : sequence of Shaper or None
        Families to try: None for the plain profiles, a Shaper for the profiles it shapes
        (impulse times in s).

    Returns
    -------
    TrapezoidalProfile or SCurveProfile or ShapedProfile
        Of the first input's travel (m or rad).

    Raises
    ------
    ResvibError
        If no candidate meets the limits within ``max_time``.
    """
    import casadi as ca

    limits = _scalar(limits)
    max_time = check_positive("max_time", max_time)
    if not 0 < robust < 1:
        raise ResvibError(f"robust = {robust!r}: must be in (0, 1) (a fraction, 0.1 = 10 %)")
    modes = engine.check_modes(modes)
    factors = [1.0] + [1.0 + f * robust for f in ROBUST_POINTS]
    tiny = 1e-4 / engine.frequency_hz(1)
    first = next(iter(engine.weights.values()))
    scale = float(np.max(np.abs(list(engine.weights.values()))))
    rigid = _rigid_trapezoid(limits, scale)

    def params(p, size):
        out = [p.t_acc, p.t_con, p.t_dec]
        return out if size == 3 else out + [max(getattr(p, "t_jerk_acc", 0.0), tiny),
                                             max(getattr(p, "t_jerk_dec", 0.0), tiny)]

    def family(size):
        return "trapezoid" if size == 3 else "scurve"

    def worst(x, shaper=None):
        return max(residual_energy(engine, x, family(len(x)), modes, f, np, shaper)
                   for f in factors)

    def ranked(x, shaper) -> float:
        _, signal = engine.signal(_shaped(_profile(x, family(len(x)), first), shaper))
        return float(np.max(engine.curve(signal, errors, modes=modes)["rms_displacement"]))

    reference = max(worst(params(s, 3)) for s in seeds) or 1.0
    options = {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes",
               "show_eval_warnings": False, "ipopt.max_iter": 400, "ipopt.tol": 1e-12,
               "ipopt.constr_viol_tol": 1e-12, "ipopt.bound_push": 1e-9,
               "ipopt.bound_frac": 1e-9, "ipopt.mu_init": 1e-6}
    best, best_value, best_shaper = None, math.inf, None
    for s in seeds:  # a seed within the time competes as it is
        if s.t_move <= max_time * (1 + 1e-12) and ranked(params(s, 3), None) < best_value:
            best, best_value = params(s, 3), ranked(params(s, 3), None)
    for shaper in shapers:
        budget = max_time - (0.0 if shaper is None else shaper.duration)
        if budget <= sum(rigid) * (1 + 1e-9):
            continue  # the shaper leaves no time for a move within the limits
        for size in ((3, 5) if limits.jerk is None else (5,)):
            x = ca.SX.sym("x", size + 1)
            times = [x[i] for i in range(size)]
            g, lbg, ubg = limit_rows(times, limits, scale)
            g.append(times[0] + times[1] + times[2])
            lbg.append(0.0)
            ubg.append(budget * (1 - MARGIN))
            count = len(g)
            for f in factors:
                g.append(residual_energy(engine, times, family(size), modes, f, ca, shaper)
                         / reference - x[size])
                lbg.append(-ca.inf)
                ubg.append(0.0)
            solver = InterruptibleNLP("quietest_move",
                                      {"x": x, "f": x[size], "g": ca.vertcat(*g)}, options)
            check = ca.Function("check", [x], [ca.vertcat(*g[:count])])
            lbx = [tiny, 0.0, tiny] + [tiny] * (size - 3) + [0.0]
            bases = list(seeds) if shaper is None else [_profile(rigid, "trapezoid", first)]
            starts = [params(b, size) for b in bases]
            if size == 5:
                starts += [params(b, 3) + [f * b.t_acc, f * b.t_dec] for b in bases
                           for f in (0.1, 0.25, 0.45)]
            tried = set()
            for start in starts:
                start = [max(v, lo) for v, lo in zip(start, lbx, strict=False)]
                if tuple(start) in tried:  # the same start solves to the same point
                    continue
                tried.add(tuple(start))
                result = solver(x0=start + [worst(start, shaper) / reference], lbx=lbx,
                                ubx=[ca.inf] * (size + 1), lbg=lbg, ubg=ubg)
                xs = np.maximum(np.array(result["x"]).ravel(), lbx)[:size]
                if constraint_violation(np.array(check(np.append(xs, 0.0))).ravel(), lbg[:count],
                              ubg[:count]) <= FEASIBLE:
                    value = ranked(list(xs), shaper)
                    if value < best_value:
                        best, best_value, best_shaper = list(xs), value, shaper
    if best is None:
        raise ResvibError(f"no feasible design found with t_m <= {max_time:.6g} s under "
                          f"v_max = {limits.v_max:g}, a_max = {limits.a_max:g}"
                          + (f", jerk = {limits.jerk:g}" if limits.jerk else ""))
    if len(best) == 5 and limits.jerk is None:  # ramps at their lower bound are none
        best[3:] = [0.0 if v <= tiny * (1 + 1e-6) else v for v in best[3:]]
        if best[3] == best[4] == 0.0:
            best = best[:3]
    return _shaped(_profile(within_limits(best, limits, scale), family(len(best)), first),
                   best_shaper)

