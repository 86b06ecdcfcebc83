"""Input shapers: impulse sequences that cancel the residual vibration of a mode.

A shaper is N impulses A_i (sum 1) at times t_i (s, t_1 = 0); the shaped command
``sum(A_i s(t - t_i))`` lasts t_N longer. On a mode of undamped natural frequency f (Hz)
and damping ratio zeta it leaves, relative to one unit impulse, the residual vibration

    V(f) = e^{-zeta w t_N} |sum A_i e^{zeta w t_i} e^{i w_d t_i}| = |sum A_i e^{c w (t_i - t_N)}|

with w = 2 pi f, w_d = w sqrt(1 - zeta**2), c = zeta + i sqrt(1 - zeta**2). The
constructors in :data:`SHAPERS` take ``(frequency_hz, damping_ratio=0.0, tolerance=0.05)``:
f_n (Hz), zeta and the vibration tolerance V of the extra-insensitive (EI) family (checked,
unused by the others). Shaped commands stay piecewise polynomial, so
``simulate(method="exact")`` applies to them.

Examples
--------
>>> from resvib.design.shapers import shaper
>>> zvd = shaper("zvd", 2.0)
>>> zvd.times.tolist(), zvd.amplitudes.tolist()
([0.0, 0.25, 0.5], [0.25, 0.5, 0.25])
>>> zvd.residual(2.0) < 1e-15, round(zvd.insensitivity(), 3)
(True, 0.287)

The three EI shapers are designed exactly for a damped mode by solving their defining
equations (7, 11 and 15 unknowns), beside the closed forms and the convolution of
profiles. This room imports the motion and the signals.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np
from numpy.typing import ArrayLike
from scipy.optimize import brentq, least_squares, minimize_scalar

from ..errors import ResvibError, check_nonnegative, check_positive
from ..motion import MotionProfile, PiecewiseMotion
from ..names import SHAPER_ALIASES, SHAPER_NAMES
from ..signals import PiecewisePolynomial

__all__ = ["SHAPERS", "ShapedProfile", "Shaper", "ei", "mzv", "shaper", "shaper_name",
           "three_hump_ei", "two_hump_ei", "zv", "zvd", "zvdd"]

_SUM_TOLERANCE = 1e-12  # how far the amplitudes may sum away from 1
_MERGE = 1e-12  # times closer than this times max(1 s, |t|) are merged
_GRID_PER_UNIT, _GRID_END = 10_000, 10.0  # insensitivity grid: steps of f_n / 1e4 to 10 f_n
_CONTINUATION_STEP, _SMALLEST_STEP = 0.02, 1e-3  # damping steps of the damped EI designs
_SOLVER_TOLERANCE = 1e-12  # largest design-equation residual accepted
_DEFAULT_TOLERANCE = 0.05


# --- Checks and kernels ---------------------------------------------------------------------


def _check_damping(value: float) -> float:
    zeta = check_nonnegative("damping_ratio", value)
    if zeta >= 1.0:
        raise ResvibError(f"damping_ratio = {value!r}: must be below 1 (an oscillating mode)")
    return zeta


def _check_tolerance(value: float) -> float:
    tolerance = check_positive("tolerance", value)
    if tolerance >= 1.0:
        raise ResvibError(f"tolerance = {value!r}: must be below 1 (a fraction of the "
                          "unshaped vibration)")
    return tolerance


def _vector(name: str, value: ArrayLike) -> np.ndarray:
    try:
        array = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise ResvibError(f"{name} = {value!r}: must be an array of numbers") from None
    if array.ndim != 1 or array.size < 1 or not np.all(np.isfinite(array)):
        raise ResvibError(f"{name} = {value!r}: must be a non-empty, finite 1-D array")
    return array


def _vibration(amplitudes: np.ndarray, times: np.ndarray, omega: np.ndarray,
               zeta: float) -> tuple[np.ndarray, np.ndarray]:
    """``P(w) = sum(A_i exp(c w (t_i - t_N)))`` (V = |P|) and ``dP/dw`` at ``w`` (rad/s)."""
    c = complex(zeta, math.sqrt(1.0 - zeta * zeta))
    lag = times - times[-1]
    terms = amplitudes * np.exp(c * np.multiply.outer(omega, lag))
    return terms.sum(axis=-1), (terms * (c * lag)).sum(axis=-1)


def _merge(values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Sorted ``values`` with near-equal neighbours merged, and each value's group index."""
    order = np.argsort(values, kind="stable")
    ordered = values[order]
    new = np.concatenate([[True], np.diff(ordered) > _MERGE * max(1.0, np.max(np.abs(values)))])
    groups = np.empty(values.size, dtype=int)
    groups[order] = np.cumsum(new) - 1
    return ordered[new], groups


def _taylor_shift(coefficients: np.ndarray, delta: np.ndarray) -> np.ndarray:
    """Ascending coefficients of ``p(tau + delta)``: ``d_m = sum C(k, m) delta**(k-m) c_k``."""
    degree = coefficients.shape[-1] - 1
    powers = delta[..., None] ** np.arange(degree + 1)
    shifted = np.empty_like(coefficients)
    for m in range(degree + 1):
        binomials = np.array([math.comb(k, m) for k in range(m, degree + 1)], dtype=float)
        shifted[..., m] = np.sum(coefficients[..., m:] * binomials
                                 * powers[..., : degree + 1 - m], axis=-1)
    return shifted


def _peak(signal: PiecewisePolynomial, sign: float) -> float:
    """``max(sign * signal(t))``: piece ends, interior extrema, ``before``, last piece start."""
    poly = np.polynomial.polynomial
    values = [signal.before, signal.coefficients[-1, 0]]
    for c, length in zip(signal.coefficients[:-1], np.diff(signal.breaks)[:-1], strict=True):
        taus = [0.0, float(length)]
        slope = np.trim_zeros(poly.polyder(c), "b")
        if slope.size > 1:
            taus += [r.real for r in poly.polyroots(slope)
                     if abs(r.imag) < 1e-12 and 0.0 < r.real < length]
        values.extend(poly.polyval(np.array(taus), c))
    return float(max(sign * v for v in values))


# --- Shaper ---------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class Shaper:
    """An input shaper: impulses of amplitudes A_i at times t_i, designed for one mode.

    Parameters
    ----------
    name : str
        Non-empty, e.g. ``"zvd"``, or ``"zv*zvd"`` for a convolution.
    times, amplitudes : array_like, shape (N,)
        Times t_i (s), non-decreasing from 0; amplitudes A_i summing to 1 (within 1e-12).
    frequency_hz : float
        Design frequency (Hz) > 0: the undamped natural frequency f_n of the mode.
    damping_ratio : float, optional
        Design damping ratio zeta in [0, 1), dimensionless; default 0.
    tolerance : float or None, optional
        Vibration tolerance V in (0, 1) of the EI family, a fraction of the unshaped
        vibration (dimensionless); ``None`` (default) otherwise.

    Raises
    ------
    ResvibError
        For a value breaking these rules (or not finite), naming it.
    """

    name: str
    times: np.ndarray
    amplitudes: np.ndarray
    frequency_hz: float
    damping_ratio: float = 0.0
    tolerance: float | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name:
            raise ResvibError(f"name = {self.name!r}: must be a non-empty string")
        times = _vector("times", self.times)
        amplitudes = _vector("amplitudes", self.amplitudes)
        if amplitudes.size != times.size:
            raise ResvibError(f"amplitudes has {amplitudes.size} entries: must have one per "
                              f"time ({times.size})")
        if times[0] != 0.0 or np.any(np.diff(times) < 0.0):
            raise ResvibError(f"times = {self.times!r}: must be non-decreasing from 0")
        total = float(np.sum(amplitudes))
        if abs(total - 1.0) > _SUM_TOLERANCE:
            raise ResvibError(f"amplitudes = {self.amplitudes!r}: must sum to 1 within "
                              f"{_SUM_TOLERANCE:g} (sum = {total!r})")
        times.flags.writeable = amplitudes.flags.writeable = False
        checked = {"times": times, "amplitudes": amplitudes,
                   "frequency_hz": check_positive("frequency_hz", self.frequency_hz),
                   "damping_ratio": _check_damping(self.damping_ratio)}
        if self.tolerance is not None:
            checked["tolerance"] = _check_tolerance(self.tolerance)
        for key, value in checked.items():
            object.__setattr__(self, key, value)

    @property
    def duration(self) -> float:
        """float: The last impulse time t_N (s), the time the shaper adds to a move."""
        return float(self.times[-1])

    def residual(self, frequency_hz: ArrayLike,
                 damping_ratio: float | None = None) -> float | np.ndarray:
        """Residual vibration V(f) on a mode, a fraction (1 = unshaped).

        Parameters
        ----------
        frequency_hz : float or array_like
            Undamped natural frequencies f, Hz; finite, >= 0, any shape.
        damping_ratio : float, optional
            In [0, 1), dimensionless; default the design damping.

        Returns
        -------
        float or ndarray
            V, dimensionless; a float for a scalar ``frequency_hz``, else an array of its
            shape.
        """
        frequency = np.asarray(frequency_hz, dtype=float)
        if not np.all(np.isfinite(frequency)) or np.any(frequency < 0.0):
            raise ResvibError(f"frequency_hz = {frequency_hz!r}: must be finite and >= 0")
        zeta = self.damping_ratio if damping_ratio is None else _check_damping(damping_ratio)
        value = np.abs(_vibration(self.amplitudes, self.times, 2.0 * np.pi * frequency, zeta)[0])
        return float(value) if np.ndim(frequency_hz) == 0 else value

    def insensitivity(self, tolerance: float | None = None,
                      damping_ratio: float | None = None) -> float:
        """Width ``(f_high - f_low) / frequency_hz`` of the band where V <= ``tolerance``.

        The band is the contiguous interval around the design frequency where
        ``V(f) <= tolerance`` (humps touching it within a relative 1e-9, as the EI
        designs do, stay inside); its edges are bracketed on a grid of f_n / 1e4 up to
        10 f_n and refined by ``brentq`` on ``V(f) - tolerance``.

        Parameters
        ----------
        tolerance : float, optional
            V in (0, 1), dimensionless; default the shaper's, or 0.05.
        damping_ratio : float, optional
            In [0, 1), dimensionless; default the design damping.

        Returns
        -------
        float
            The width, dimensionless (a fraction of f_n); 0 if V exceeds the tolerance at
            f_n, ``inf`` if V provably stays below it above 10 f_n.

        Raises
        ------
        ResvibError
            If no edge lies on the grid.
        """
        if tolerance is None:
            tolerance = _DEFAULT_TOLERANCE if self.tolerance is None else self.tolerance
        tolerance = _check_tolerance(tolerance)
        zeta = self.damping_ratio if damping_ratio is None else _check_damping(damping_ratio)

        def excess(ratio: float) -> float:
            return self.residual(ratio * self.frequency_hz, zeta) - tolerance

        def edge(inner: float, outer: float) -> float:
            if excess(inner) >= 0.0:  # a touching hump right at the grid point
                return inner
            return brentq(excess, min(inner, outer), max(inner, outer), xtol=1e-14,
                          rtol=4 * np.finfo(float).eps)

        ratios = np.arange(1, round(_GRID_END * _GRID_PER_UNIT) + 1) / _GRID_PER_UNIT
        centre = _GRID_PER_UNIT - 1  # ratios[centre] == 1.0 exactly
        inside = self.residual(ratios * self.frequency_hz, zeta) <= tolerance * (1.0 + 1e-9)
        if not inside[centre]:
            return 0.0
        outside = np.flatnonzero(~inside)
        below, above = outside[outside < centre], outside[outside > centre]
        # Above 10 f_n, V <= sum |A_i| exp(-zeta w (t_N - t_i)), which decreases with w.
        lag = self.duration - self.times
        bound = np.sum(np.abs(self.amplitudes)
                       * np.exp(-zeta * 2.0 * np.pi * _GRID_END * self.frequency_hz * lag))
        if below.size == 0 or (above.size == 0 and bound > tolerance):
            raise ResvibError(f"tolerance = {tolerance!r}: V does not rise above it between "
                              f"{ratios[0]:g} and {_GRID_END:g} f_n; the band has no edge there")
        low = edge(ratios[below[-1] + 1], ratios[below[-1]])
        if above.size == 0:
            return math.inf
        return float(edge(ratios[above[0] - 1], ratios[above[0]]) - low)

    def convolve(self, other: Shaper) -> Shaper:
        """Convolution with ``other`` (multi-mode shaping): impulses A_i B_j at t_i + s_j.

        Impulses at equal times are merged; the residual at any mode is the product of
        the two residuals. The result, named ``"<self>*<other>"``, keeps the design data
        of ``self``: pass the other mode's frequency and damping to :meth:`residual`.

        Parameters
        ----------
        other : Shaper

        Returns
        -------
        Shaper
        """
        if not isinstance(other, Shaper):
            raise ResvibError(f"other = {other!r}: must be a Shaper")
        times, groups = _merge(np.add.outer(self.times, other.times).ravel())
        amplitudes = np.bincount(groups, np.multiply.outer(self.amplitudes,
                                                           other.amplitudes).ravel())
        return Shaper(f"{self.name}*{other.name}", times, amplitudes, self.frequency_hz,
                      self.damping_ratio, self.tolerance)

    def shape(self, signal: PiecewisePolynomial | MotionProfile
              ) -> PiecewisePolynomial | ShapedProfile:
        """The command convolved with the impulses, ``sum(A_i s(t - t_i))``.

        A PiecewisePolynomial gives a PiecewisePolynomial: breaks at the union of the
        shifted breaks ``b + t_i`` (near-equal ones merged), each piece the sum of the
        shifted pieces re-expanded exactly about its start (Taylor shift), ``before``
        kept. A motion profile whose ``as_piecewise()`` is not None gives a
        :class:`ShapedProfile`; anything else (e.g. a cycloid) raises ResvibError.

        Parameters
        ----------
        signal : PiecewisePolynomial or motion profile
            The command.

        Returns
        -------
        PiecewisePolynomial or ShapedProfile
        """
        if isinstance(signal, PiecewisePolynomial):
            return self._shape_piecewise(signal)
        as_piecewise = getattr(signal, "as_piecewise", None)
        if callable(as_piecewise) and as_piecewise() is not None:
            return ShapedProfile(signal, self)
        raise ResvibError(f"signal = {signal!r}: must be a PiecewisePolynomial or a motion "
                          "profile whose as_piecewise() is not None")

    def _shape_piecewise(self, signal: PiecewisePolynomial) -> PiecewisePolynomial:
        breaks = signal.breaks
        merged, _ = _merge(np.add.outer(self.times, breaks).ravel())
        starts = merged[:-1]
        # the piece of copy i over result piece j, found at the middle of piece j
        piece = np.searchsorted(breaks, 0.5 * (starts + merged[1:])[:, None] - self.times,
                                side="right") - 1
        started = piece >= 0
        piece = np.clip(piece, 0, signal.n_pieces - 1)
        shifted = _taylor_shift(signal.coefficients[piece],
                                starts[:, None] - self.times - breaks[piece])
        shifted[~started] = 0.0
        shifted[~started, 0] = signal.before
        return PiecewisePolynomial(merged, np.einsum("i,jik->jk", self.amplitudes, shifted),
                                   before=signal.before)

    def to_dict(self) -> dict:
        """Plain data: name, times (s), amplitudes, frequency_hz, damping_ratio, tolerance.

        Returns
        -------
        dict
            ``name``, ``times`` (s), ``amplitudes`` (dimensionless), ``frequency_hz`` (Hz),
            ``damping_ratio`` and ``tolerance`` (dimensionless, or None).
        """
        return {"name": self.name, "times": [float(t) for t in self.times],
                "amplitudes": [float(a) for a in self.amplitudes],
                "frequency_hz": float(self.frequency_hz),
                "damping_ratio": float(self.damping_ratio),
                "tolerance": None if self.tolerance is None else float(self.tolerance)}

    def __str__(self) -> str:
        head = f"{self.name} shaper: f_n = {self.frequency_hz:g} Hz, zeta = {self.damping_ratio:g}"
        if self.tolerance is not None:
            head += f", V = {self.tolerance:g}"
        rows = [f"{i:>4} {t:>14.8f} {a:>14.8f}"
                for i, (t, a) in enumerate(zip(self.times, self.amplitudes, strict=True), 1)]
        return "\n".join([f"{head}, duration {self.duration:.6g} s",
                          f"{'i':>4} {'t_i (s)':>14} {'A_i':>14}", *rows])


# --- Shaped motion profile ------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class ShapedProfile(PiecewiseMotion):
    """A motion profile convolved with a shaper; a ``MotionProfile``.

    Position, velocity and acceleration are ``sum(A_i p(t - t_i))`` and its derivatives,
    exact; ``profile`` needs an ``as_piecewise()`` (else ResvibError).

    Attributes
    ----------
    distance, start, t_move : float
        Those of ``profile`` (m or rad; s), ``t_move`` lengthened by ``shaper.duration``.
    profile : MotionProfile
        The shaped profile (it must have an ``as_piecewise()``).
    shaper : Shaper
        The shaper.
    breaks : ndarray
        Breaks of the shaped position up to ``start + t_move`` (s).
    v_max, max_acceleration, max_deceleration : float
        Peak shaped velocity (m/s or rad/s), acceleration and deceleration (m/s**2 or
        rad/s**2), signed as ``distance``; slowing down reaches ``-max_deceleration``.
    """

    profile: MotionProfile
    shaper: Shaper
    distance: float = field(init=False)
    start: float = field(init=False)
    t_move: float = field(init=False)
    breaks: np.ndarray = field(init=False, repr=False)
    v_max: float = field(init=False)
    max_acceleration: float = field(init=False)
    max_deceleration: float = field(init=False)
    _piecewise: PiecewisePolynomial = field(init=False, repr=False)
    _velocity: PiecewisePolynomial = field(init=False, repr=False)
    _acceleration: PiecewisePolynomial = field(init=False, repr=False)

    def __post_init__(self) -> None:
        if not isinstance(self.shaper, Shaper):
            raise ResvibError(f"shaper = {self.shaper!r}: must be a Shaper")
        as_piecewise = getattr(self.profile, "as_piecewise", None)
        original = as_piecewise() if callable(as_piecewise) else None
        if not isinstance(original, PiecewisePolynomial):
            raise ResvibError(f"profile = {self.profile!r}: must be piecewise polynomial "
                              "(as_piecewise() returns a PiecewisePolynomial)")
        piecewise = self.shaper.shape(original)
        velocity, acceleration = piecewise.derivative(1), piecewise.derivative(2)
        distance, start = float(self.profile.distance), float(self.profile.start)
        t_move = float(self.profile.t_move) + self.shaper.duration
        end = start + t_move
        sign = -1.0 if distance < 0.0 else 1.0
        breaks = piecewise.breaks[piecewise.breaks <= end + _MERGE * max(1.0, abs(end))]
        breaks.flags.writeable = False
        for key, value in {
            "distance": distance, "start": start, "t_move": t_move, "breaks": breaks,
            "v_max": sign * _peak(velocity, sign),
            "max_acceleration": sign * _peak(acceleration, sign),
            "max_deceleration": sign * _peak(acceleration, -sign),
            "_piecewise": piecewise, "_velocity": velocity, "_acceleration": acceleration,
        }.items():
            object.__setattr__(self, key, value)


# --- Zero-vibration shapers (closed forms) --------------------------------------------------


def _check_design(frequency_hz, damping_ratio, tolerance) -> tuple[float, float, float, float]:
    """Checked f_n (Hz), zeta, V and the damped period T_d = 1 / f_d (s)."""
    frequency = check_positive("frequency_hz", frequency_hz)
    zeta = _check_damping(damping_ratio)
    period = 1.0 / (frequency * math.sqrt(1.0 - zeta * zeta))
    return frequency, zeta, _check_tolerance(tolerance), period


def _zv_power(name: str, power: int, frequency_hz, damping_ratio, tolerance) -> Shaper:
    """ZV convolved ``power`` times: C(n, k) K**k / (1 + K)**n at k T_d / 2."""
    frequency, zeta, _, period = _check_design(frequency_hz, damping_ratio, tolerance)
    k = np.arange(power + 1)
    big_k = math.exp(-zeta * math.pi / math.sqrt(1.0 - zeta * zeta))
    weights = np.array([math.comb(power, j) for j in k], dtype=float) * big_k**k
    return Shaper(name, 0.5 * period * k, weights / weights.sum(), frequency, zeta)


def zv(frequency_hz: float, damping_ratio: float = 0.0, tolerance: float = 0.05) -> Shaper:
    """Zero vibration: [1, K] / (1 + K) at [0, T_d/2].

    ``K = exp(-zeta pi / sqrt(1 - zeta**2))``, ``T_d = 1 / (f_n sqrt(1 - zeta**2))`` (s).

    Parameters
    ----------
    frequency_hz : float
        The mode's undamped natural frequency f_n, Hz, > 0.
    damping_ratio : float
        zeta in [0, 1), dimensionless.
    tolerance : float
        Unused by this family (checked to lie in (0, 1), dimensionless).

    Returns
    -------
    Shaper
        Times in s.
    """
    return _zv_power("zv", 1, frequency_hz, damping_ratio, tolerance)


def zvd(frequency_hz: float, damping_ratio: float = 0.0, tolerance: float = 0.05) -> Shaper:
    """ZV and derivative: [1, 2K, K**2] / (1 + K)**2 at [0, T_d/2, T_d]; see :func:`zv`.

    Parameters
    ----------
    frequency_hz, damping_ratio, tolerance : float
        As for :func:`zv`.

    Returns
    -------
    Shaper
    """
    return _zv_power("zvd", 2, frequency_hz, damping_ratio, tolerance)


def zvdd(frequency_hz: float, damping_ratio: float = 0.0, tolerance: float = 0.05) -> Shaper:
    """ZVDD: [1, 3K, 3K**2, K**3] / (1 + K)**3 every T_d/2; see :func:`zv`.

    Parameters
    ----------
    frequency_hz, damping_ratio, tolerance : float
        As for :func:`zv`.

    Returns
    -------
    Shaper
    """
    return _zv_power("zvdd", 3, frequency_hz, damping_ratio, tolerance)


def mzv(frequency_hz: float, damping_ratio: float = 0.0, tolerance: float = 0.05) -> Shaper:
    """Singhose's modified ZV: three impulses at [0, 0.375, 0.75] T_d; see :func:`zv`.

    With ``K = exp(-0.75 zeta pi / sqrt(1 - zeta**2))`` the amplitudes are
    ``[1 - 1/sqrt(2), (sqrt(2) - 1) K, (1 - 1/sqrt(2)) K**2]``, normalised. Exact for
    every zeta: the phasors ``A_i e^{zeta w t_i}`` are ``a1 [1, sqrt(2) e^{i 3pi/4},
    e^{i 3pi/2}]`` and cancel.

    Parameters
    ----------
    frequency_hz, damping_ratio, tolerance : float
        As for :func:`zv`.

    Returns
    -------
    Shaper
    """
    frequency, zeta, _, period = _check_design(frequency_hz, damping_ratio, tolerance)
    big_k = math.exp(-0.75 * zeta * math.pi / math.sqrt(1.0 - zeta * zeta))
    a1 = 1.0 - 1.0 / math.sqrt(2.0)
    weights = np.array([a1, (math.sqrt(2.0) - 1.0) * big_k, a1 * big_k**2])
    return Shaper("mzv", period * np.array([0.0, 0.375, 0.75]), weights / weights.sum(),
                  frequency, zeta)


# --- Extra-insensitive shapers: undamped closed forms, damped designs solved exactly --------


def _undamped_ei(name: str, v: float) -> np.ndarray:
    """Singhose's undamped amplitudes, one impulse every half period."""
    if name == "ei":
        return np.array([(1 + v) / 4, (1 - v) / 2, (1 + v) / 4])
    if name == "2hump-ei":
        x = (v * v * (math.sqrt(1 - v * v) + 1)) ** (1 / 3)
        a1 = (3 * x * x + 2 * x + 3 * v * v) / (16 * x)
        return np.array([a1, 0.5 - a1, 0.5 - a1, a1])
    a1, a2 = (1 + 3 * v + 2 * math.sqrt(2 * v * (v + 1))) / 16, (1 - v) / 4
    return np.array([a1, a2, 1 - 2 * (a1 + a2), a2, a1])


def _undamped_features(amplitudes: np.ndarray, design_zero: bool) -> tuple[np.ndarray, ...]:
    """Zeros (roots of sum A_k z**k on |z| = 1, z = e^{i pi f/f_n}) and side humps (maxima
    between zeros not enclosing f_n) of an undamped half-period shaper, as f / f_n."""
    roots = np.roots(amplitudes[::-1])
    zeros = np.sort(np.mod(np.angle(roots[np.abs(np.abs(roots) - 1.0) < 1e-6]) / np.pi, 2.0))
    times, humps = 0.5 * np.arange(amplitudes.size), []
    for low, high in zip(zeros[:-1], zeros[1:], strict=True):
        if not (low < 1.0 - 1e-6 and high > 1.0 + 1e-6):
            humps.append(minimize_scalar(
                lambda r: -abs(_vibration(amplitudes, times, 2 * np.pi * r, 0.0)[0]),
                bounds=(low, high), method="bounded", options={"xatol": 1e-12}).x)
    return zeros[np.abs(zeros - 1.0) > 1e-6] if design_zero else zeros, np.array(humps)


def _conditions(x: np.ndarray, n: int, n_zeros: int, design_zero: bool, zeta: float,
                tolerance: float) -> np.ndarray:
    """Residuals of the EI design equations (see :func:`ei`) for the unknowns ``x``."""
    amplitudes, times = x[:n], np.concatenate([[0.0], x[n : 2 * n - 1]])
    p, dp = _vibration(amplitudes, times, 2 * np.pi * np.concatenate([[1.0], x[2 * n - 1 :]]),
                       zeta)
    slope = (np.conj(p) * dp).real
    design = [p[0].real, p[0].imag] if design_zero else [abs(p[0]) - tolerance, slope[0]]
    zeros, humps = p[1 : 1 + n_zeros], slice(1 + n_zeros, None)
    return np.concatenate([[amplitudes.sum() - 1.0], design, zeros.real, zeros.imag,
                           np.abs(p[humps]) - tolerance, slope[humps]])


@lru_cache(maxsize=128)
def _ei_design(name: str, zeta: float, tolerance: float) -> tuple[tuple[float, ...], ...]:
    """Times (in periods 1/f_n) and amplitudes of an EI-family shaper, exact for ``zeta``."""
    amplitudes, design_zero = _undamped_ei(name, tolerance), name == "2hump-ei"
    n = amplitudes.size
    zeros, humps = _undamped_features(amplitudes, design_zero)
    x = np.concatenate([amplitudes, 0.5 * np.arange(1, n), zeros, humps])
    reached, step = 0.0, _CONTINUATION_STEP
    while reached < zeta:
        target = min(zeta, reached + step)
        found = least_squares(_conditions, x, args=(n, zeros.size, design_zero, target,
                                                    tolerance),
                              xtol=1e-15, ftol=1e-15, gtol=1e-15, max_nfev=100)
        gaps = np.diff(np.concatenate([[0.0], found.x[n : 2 * n - 1]]))
        frequencies = np.sort(np.concatenate([[1.0], found.x[2 * n - 1 :]]))
        if (np.max(np.abs(found.fun)) <= _SOLVER_TOLERANCE and np.all(found.x[:n] > 0.0)
                and np.all(gaps > 0.0) and frequencies[0] > 0.0
                and np.all(np.diff(frequencies) > 1e-6)):
            x, reached, step = found.x, target, min(2.0 * step, _CONTINUATION_STEP)
        elif step > _SMALLEST_STEP:
            step /= 2.0
        else:
            raise ResvibError(
                f"damping_ratio = {zeta!r}: no exact {name} shaper for tolerance = "
                f"{tolerance!r} (the design conditions lose their solution with positive "
                f"amplitudes and distinct zeros and humps after damping_ratio = {reached:.3g})")
    times = np.concatenate([[0.0], x[n : 2 * n - 1]])
    return tuple(times), tuple(x[:n] / x[:n].sum())


def _ei_family(name: str, frequency_hz, damping_ratio, tolerance) -> Shaper:
    frequency, zeta, v, _ = _check_design(frequency_hz, damping_ratio, tolerance)
    times, amplitudes = _ei_design(name, zeta, v)
    return Shaper(name, np.array(times) / frequency, amplitudes, frequency, zeta, v)


def ei(frequency_hz: float, damping_ratio: float = 0.0, tolerance: float = 0.05) -> Shaper:
    """Extra-insensitive shaper: three impulses, a hump of height V at f_n.

    Undamped (Singhose): ``[(1 + V)/4, (1 - V)/2, (1 + V)/4]`` at ``[0, T/2, T]``,
    ``T = 1/f_n``. For ``zeta > 0`` this family uses no curve fit: with
    ``P(w) = sum(A_i exp(c w (t_i - t_N)))``, V = |P| (module docstring), the unknowns
    A_1..A_N, t_2..t_N and the frequencies of the zeros and side humps solve

    - ``sum(A_i) = 1``;
    - at the design frequency w_n: ``|P| = V`` and ``d|P|**2/dw = 0`` (ei, 3hump-ei: a
      hump of height V there), or ``Re P = Im P = 0`` (2hump-ei: a zero there);
    - at each zero w_z: ``Re P = Im P = 0`` (ei: one either side of w_n; 2hump-ei: the
      two outer zeros; 3hump-ei: four);
    - at each side hump w_h: ``|P| = V`` and ``d|P|**2/dw = 0`` (2hump-ei: between each
      outer zero and w_n; 3hump-ei: the two outer humps).

    That is as many equations as unknowns (7, 11, 15). The undamped closed forms solve
    them; ``scipy.optimize.least_squares`` follows the solution from zeta = 0 in damping
    steps of at most 0.02 (halved on failure) to residuals below 1e-12. Where no
    solution with positive amplitudes, increasing times and distinct zeros and humps
    exists (at large zeta an outer zero escapes to high frequency), ResvibError.

    Parameters
    ----------
    frequency_hz : float
        f_n, Hz, > 0.
    damping_ratio : float
        zeta in [0, 1), dimensionless.
    tolerance : float
        V in (0, 1), a fraction of the unshaped vibration (dimensionless).

    Returns
    -------
    Shaper
        Times in s.
    """
    return _ei_family("ei", frequency_hz, damping_ratio, tolerance)


def two_hump_ei(frequency_hz: float, damping_ratio: float = 0.0,
                tolerance: float = 0.05) -> Shaper:
    """Two-hump EI: four impulses, a zero at f_n between two humps of height V.

    Undamped (Singhose): ``X = (V**2 (sqrt(1 - V**2) + 1))**(1/3)``,
    ``A_1 = A_4 = (3X**2 + 2X + 3V**2) / (16X)``, ``A_2 = A_3 = 1/2 - A_1`` every T/2.
    Damped designs solved exactly; conditions as :func:`ei`.

    Parameters
    ----------
    frequency_hz, damping_ratio, tolerance : float
        As for :func:`ei`.

    Returns
    -------
    Shaper
    """
    return _ei_family("2hump-ei", frequency_hz, damping_ratio, tolerance)


def three_hump_ei(frequency_hz: float, damping_ratio: float = 0.0,
                  tolerance: float = 0.05) -> Shaper:
    """Three-hump EI: five impulses, three humps of height V (one at f_n).

    Undamped (Singhose): ``A_1 = A_5 = (1 + 3V + 2 sqrt(2V(V + 1))) / 16``,
    ``A_2 = A_4 = (1 - V)/4``, ``A_3 = 1 - 2(A_1 + A_2)`` every T/2. Damped designs
    solved exactly; conditions as :func:`ei`.

    Parameters
    ----------
    frequency_hz, damping_ratio, tolerance : float
        As for :func:`ei`.

    Returns
    -------
    Shaper
    """
    return _ei_family("3hump-ei", frequency_hz, damping_ratio, tolerance)


# --- Registry -------------------------------------------------------------------------------

def shaper_name(name: str) -> str:
    """The :data:`SHAPER_NAMES` entry of a shaper name, in any case or Klipper's spelling.

    Parameters
    ----------
    name : str
        ``"zvd"``, ``"MZV"``, ``"2hump_ei"``, ...

    Returns
    -------
    str
        An entry of :data:`SHAPER_NAMES`.

    Raises
    ------
    ResvibError
        For a name that is neither a key nor an alias (listing the known ones).

    Examples
    --------
    >>> shaper_name("MZV"), shaper_name("2hump_EI")
    ('mzv', '2hump-ei')
    """
    key = name.strip().lower() if isinstance(name, str) else name
    key = SHAPER_ALIASES.get(key, key)
    if key not in SHAPER_NAMES:
        raise ResvibError(f"name = {name!r}: unknown shaper; known: {', '.join(SHAPER_NAMES)} "
                          f"(also Klipper's {', '.join(SHAPER_ALIASES)}; any case)")
    return key


#: Shaper constructors by name (:data:`~resvib.names.SHAPER_NAMES`), each
#: ``(frequency_hz, damping_ratio=0.0, tolerance=0.05)``.
SHAPERS: dict[str, Callable[..., Shaper]] = dict(zip(SHAPER_NAMES, (
    zv, zvd, zvdd, mzv, ei, two_hump_ei, three_hump_ei), strict=True))

def shaper(name: str, frequency_hz: float, damping_ratio: float = 0.0,
           tolerance: float = 0.05) -> Shaper:
    """Build the shaper ``name`` (a key of :data:`SHAPERS`, any case, or an alias of
    :data:`~resvib.names.SHAPER_ALIASES`) for a mode.

    Parameters
    ----------
    name : str
        A key of :data:`SHAPERS` or an alias (see :func:`shaper_name`).
    frequency_hz : float
        The undamped natural frequency f_n, Hz, > 0.
    damping_ratio : float
        zeta in [0, 1), dimensionless.
    tolerance : float
        The EI family's V in (0, 1), dimensionless.

    Returns
    -------
    Shaper

    Raises
    ------
    ResvibError
        For an unknown name (listing the known ones).
    """
    return SHAPERS[shaper_name(name)](frequency_hz, damping_ratio, tolerance)
