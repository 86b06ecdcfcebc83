"""Input shapers: impulse sequences that cancel the residual vibration of a mode.

A shaper is a sequence of N impulses of amplitudes A_i (summing to 1) at times t_i (s,
``t_1 = 0``). Convolving a command with it, ``sum(A_i s(t - t_i))``, moves the same
distance and lengthens the move by the last time t_N. On a damped second-order mode of
undamped natural frequency f (Hz) and damping ratio zeta the residual vibration left by
the impulses, as a fraction of that left by one unit impulse, is

    ``V(f) = |sum(A_i exp(c w (t_i - t_N)))|``,  ``w = 2 pi f``,
    ``c = zeta + i sqrt(1 - zeta**2)``,

which is ``e^{-zeta w t_N} sqrt[(sum A_i e^{zeta w t_i} cos w_d t_i)**2 + (sum A_i
e^{zeta w t_i} sin w_d t_i)**2]`` with ``w_d = w sqrt(1 - zeta**2)``.

The constructors in :data:`SHAPERS` share the signature ``(frequency_hz, damping_ratio=0.0,
tolerance=0.05)``; ``frequency_hz`` is the undamped natural frequency f_n of the mode and
``tolerance`` the vibration tolerance V of the extra-insensitive (EI) family (checked but
unused by the zero-vibration shapers). :meth:`Shaper.shape` applies a shaper to a
:class:`~resvib.motion.PiecewisePolynomial` or a motion profile; the shaped command is
still piecewise polynomial, so ``simulate(method="exact")`` applies to it unchanged.

Examples
--------
>>> from resvib.shaping import shaper
>>> zvd = shaper("zvd", 2.0)
>>> zvd.times.tolist(), zvd.amplitudes.tolist()
([0.0, 0.25, 0.5], [0.25, 0.5, 0.25])
>>> zvd.residual(2.0) < 1e-15, round(zvd.insensitivity(), 3)
(True, 0.287)
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np
from numpy.typing import ArrayLike
from scipy.optimize import brentq, least_squares, minimize_scalar

from resvib.errors import ResvibError, check_nonnegative, check_positive
from resvib.motion import MotionProfile, PiecewisePolynomial

__all__ = [
    "SHAPERS",
    "ShapedProfile",
    "Shaper",
    "ei",
    "mzv",
    "shaper",
    "three_hump_ei",
    "two_hump_ei",
    "zv",
    "zvd",
    "zvdd",
]

#: How far the amplitudes of a shaper may sum away from 1.
_SUM_TOLERANCE = 1e-12
#: Times (impulses, breaks) closer than this times max(1 s, |t|) are merged into one.
_MERGE = 1e-12
#: Frequency grid of :meth:`Shaper.insensitivity`, as fractions of the design frequency.
_GRID_PER_UNIT = 10_000
_GRID_END = 10.0
#: Largest damping-ratio step of the continuation that solves the damped EI designs.
_CONTINUATION_STEP = 0.02
_SMALLEST_STEP = 1e-3
#: Largest equation residual accepted from the damped EI solver.
_SOLVER_TOLERANCE = 1e-12
_DEFAULT_TOLERANCE = 0.05


# ---------------------------------------------------------------------------------------
# Checks and the residual-vibration kernel
# ---------------------------------------------------------------------------------------


def _check_damping(value: float) -> float:
    zeta = check_nonnegative("damping_ratio", value)
    if zeta >= 1.0:
        raise ResvibError(f"damping_ratio = {value!r}: must be below 1 (an oscillating mode)")
    return zeta


def _check_tolerance(value: float) -> float:
    tolerance = check_positive("tolerance", value)
    if tolerance >= 1.0:
        raise ResvibError(
            f"tolerance = {value!r}: must be below 1 (a fraction of the unshaped vibration)"
        )
    return tolerance


def _vector(name: str, value: ArrayLike) -> np.ndarray:
    try:
        array = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise ResvibError(f"{name} = {value!r}: must be an array of numbers") from None
    if array.ndim != 1 or array.size < 1:
        raise ResvibError(f"{name} = {value!r}: must be a non-empty 1-D array")
    if not np.all(np.isfinite(array)):
        raise ResvibError(f"{name} = {value!r}: must be finite")
    return array


def _vibration(
    amplitudes: np.ndarray, times: np.ndarray, omega: np.ndarray, zeta: float
) -> tuple[np.ndarray, np.ndarray]:
    """``P(w) = sum(A_i exp(c w (t_i - t_N)))`` and ``dP/dw`` at angular frequencies ``w``.

    ``|P|`` is the residual vibration V; ``Re(conj(P) dP/dw)`` is half of ``d(V**2)/dw``.
    """
    c = complex(zeta, math.sqrt(1.0 - zeta * zeta))
    lag = times - times[-1]
    terms = amplitudes * np.exp(c * np.multiply.outer(omega, lag))
    return terms.sum(axis=-1), (terms * (c * lag)).sum(axis=-1)


def _merge(values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Sorted ``values`` with near-equal neighbours merged, and each value's group index."""
    order = np.argsort(values, kind="stable")
    ordered = values[order]
    gap = _MERGE * max(1.0, float(np.max(np.abs(values))))
    new = np.concatenate([[True], np.diff(ordered) > gap])
    groups = np.empty(values.size, dtype=int)
    groups[order] = np.cumsum(new) - 1
    return ordered[new], groups


def _taylor_shift(coefficients: np.ndarray, delta: np.ndarray) -> np.ndarray:
    """Ascending coefficients of ``p(tau + delta)`` in ``tau`` (exact re-expansion).

    ``coefficients`` has shape ``delta.shape + (D + 1,)``; the result has the same shape,
    with ``d_m = sum_{k >= m} C(k, m) delta**(k - m) c_k``.
    """
    degree = coefficients.shape[-1] - 1
    powers = delta[..., None] ** np.arange(degree + 1)
    shifted = np.empty_like(coefficients)
    for m in range(degree + 1):
        binomials = np.array([math.comb(k, m) for k in range(m, degree + 1)], dtype=float)
        shifted[..., m] = np.sum(
            coefficients[..., m:] * binomials * powers[..., : degree + 1 - m], axis=-1
        )
    return shifted


# ---------------------------------------------------------------------------------------
# Shaper
# ---------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class Shaper:
    """An input shaper: impulses of amplitudes A_i at times t_i, designed for one mode.

    Parameters
    ----------
    name : str
        Name, e.g. ``"zvd"`` or ``"zv*zvd"`` for a convolution.
    times : array_like, shape (N,)
        Impulse times t_i (s): finite, non-decreasing, ``times[0] = 0``.
    amplitudes : array_like, shape (N,)
        Impulse amplitudes A_i (dimensionless), finite, summing to 1 within 1e-12.
    frequency_hz : float
        Design frequency (Hz): the undamped natural frequency f_n of the mode, > 0.
    damping_ratio : float, optional
        Design damping ratio zeta of the mode, in [0, 1); default 0.
    tolerance : float or None, optional
        Vibration tolerance V of the EI family, in (0, 1); ``None`` (default) otherwise.

    Raises
    ------
    ResvibError
        If a parameter breaks the rules above; the message names it.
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
            raise ResvibError(
                f"amplitudes has {amplitudes.size} entries: must have one per time "
                f"({times.size})"
            )
        if times[0] != 0.0:
            raise ResvibError(f"times = {self.times!r}: must start at 0")
        if np.any(np.diff(times) < 0.0):
            raise ResvibError(f"times = {self.times!r}: must be non-decreasing")
        total = float(np.sum(amplitudes))
        if abs(total - 1.0) > _SUM_TOLERANCE:
            raise ResvibError(
                f"amplitudes = {self.amplitudes!r}: must sum to 1 within {_SUM_TOLERANCE:g} "
                f"(sum = {total!r})"
            )
        times.flags.writeable = False
        amplitudes.flags.writeable = False
        object.__setattr__(self, "times", times)
        object.__setattr__(self, "amplitudes", amplitudes)
        object.__setattr__(self, "frequency_hz", check_positive("frequency_hz", self.frequency_hz))
        object.__setattr__(self, "damping_ratio", _check_damping(self.damping_ratio))
        if self.tolerance is not None:
            object.__setattr__(self, "tolerance", _check_tolerance(self.tolerance))

    @property
    def duration(self) -> float:
        """float: The last impulse time t_N (s), the time the shaper adds to a move."""
        return float(self.times[-1])

    def residual(
        self, frequency_hz: ArrayLike, damping_ratio: float | None = None
    ) -> float | np.ndarray:
        """Residual vibration V of the impulses on a mode, as a fraction (1 = unshaped).

        Parameters
        ----------
        frequency_hz : float or array_like
            Undamped natural frequencies f of the mode (Hz), finite and >= 0, any shape.
        damping_ratio : float, optional
            Damping ratio of the mode, in [0, 1); default the design damping ratio.

        Returns
        -------
        float or ndarray
            V(f), a float for a scalar ``frequency_hz`` and an array of its shape otherwise.

        Raises
        ------
        ResvibError
            If a frequency is negative or not finite, or ``damping_ratio`` is outside [0, 1).
        """
        frequency = np.asarray(frequency_hz, dtype=float)
        if not np.all(np.isfinite(frequency)) or np.any(frequency < 0.0):
            raise ResvibError(f"frequency_hz = {frequency_hz!r}: must be finite and >= 0")
        zeta = self.damping_ratio if damping_ratio is None else _check_damping(damping_ratio)
        value = np.abs(_vibration(self.amplitudes, self.times, 2.0 * np.pi * frequency, zeta)[0])
        return float(value) if np.ndim(frequency_hz) == 0 else value

    def insensitivity(
        self, tolerance: float | None = None, damping_ratio: float | None = None
    ) -> float:
        """Width of the band around the design frequency where V <= ``tolerance``.

        The band is the contiguous interval [f_low, f_high] that contains the design
        frequency and in which ``V(f) <= tolerance``; a hump that touches the tolerance
        (within a relative 1e-9, as the EI designs do) stays inside. Its edges are found
        on a grid of 1e-4 of the design frequency and refined by ``brentq`` on
        ``V(f) - tolerance``.

        Parameters
        ----------
        tolerance : float, optional
            Vibration tolerance in (0, 1); default the shaper's ``tolerance``, or 0.05.
        damping_ratio : float, optional
            Damping ratio of the mode, in [0, 1); default the design damping ratio.

        Returns
        -------
        float
            ``(f_high - f_low) / frequency_hz`` (dimensionless); 0 if V exceeds the
            tolerance at the design frequency.

        Raises
        ------
        ResvibError
            If an argument is out of range, or V stays below the tolerance up to 10 times
            the design frequency (the band has no upper edge on the grid).
        """
        if tolerance is None:
            tolerance = _DEFAULT_TOLERANCE if self.tolerance is None else self.tolerance
        tolerance = _check_tolerance(tolerance)
        zeta = self.damping_ratio if damping_ratio is None else _check_damping(damping_ratio)

        def excess(ratio: float) -> float:
            return self.residual(ratio * self.frequency_hz, zeta) - tolerance

        ratios = np.arange(1, round(_GRID_END * _GRID_PER_UNIT) + 1) / _GRID_PER_UNIT
        centre = _GRID_PER_UNIT - 1  # ratios[centre] == 1.0 exactly
        inside = self.residual(ratios * self.frequency_hz, zeta) <= tolerance * (1.0 + 1e-9)
        if not inside[centre]:
            return 0.0
        outside = np.flatnonzero(~inside)
        below, above = outside[outside < centre], outside[outside > centre]

        def edge(inner: float, outer: float) -> float:
            if excess(inner) >= 0.0:  # a touching hump right at the grid point
                return inner
            return brentq(excess, min(inner, outer), max(inner, outer), xtol=1e-14,
                          rtol=4 * np.finfo(float).eps)

        # For f >= f_end, V <= sum |A_i| exp(-zeta w_end (t_N - t_i)), which decreases.
        omega_end = 2.0 * np.pi * _GRID_END * self.frequency_hz
        bound = np.sum(np.abs(self.amplitudes)
                       * np.exp(-zeta * omega_end * (self.duration - self.times)))
        if below.size == 0 or (above.size == 0 and bound > tolerance):
            raise ResvibError(
                f"tolerance = {tolerance!r}: V does not rise above it between {ratios[0]:g} "
                f"and {_GRID_END:g} times the design frequency; the band has no edge there"
            )
        low = edge(ratios[below[-1] + 1], ratios[below[-1]])
        if above.size == 0:
            return math.inf
        high = edge(ratios[above[0] - 1], ratios[above[0]])
        return float(high - low)

    def convolve(self, other: Shaper) -> Shaper:
        """Convolution of two impulse sequences (multi-mode shaping).

        The result has the impulses ``A_i B_j`` at ``t_i + s_j``, those at equal times
        merged; its residual at any mode is the product of the two residuals. It keeps
        the design data (frequency, damping ratio, tolerance) of ``self``; pass the other
        mode's frequency and damping explicitly to :meth:`residual`.

        Parameters
        ----------
        other : Shaper

        Returns
        -------
        Shaper
            Named ``"<self.name>*<other.name>"``, of duration ``self.duration +
            other.duration`` (s).
        """
        if not isinstance(other, Shaper):
            raise ResvibError(f"other = {other!r}: must be a Shaper")
        times, groups = _merge(np.add.outer(self.times, other.times).ravel())
        amplitudes = np.bincount(
            groups, weights=np.multiply.outer(self.amplitudes, other.amplitudes).ravel()
        )
        return Shaper(f"{self.name}*{other.name}", times, amplitudes, self.frequency_hz,
                      self.damping_ratio, self.tolerance)

    def shape(self, signal: PiecewisePolynomial | MotionProfile):
        """The command convolved with the impulses, ``sum(A_i s(t - t_i))``.

        Parameters
        ----------
        signal : PiecewisePolynomial or motion profile
            A piecewise polynomial, or a profile whose ``as_piecewise()`` is not ``None``
            (e.g. :class:`~resvib.motion.TrapezoidalProfile`).

        Returns
        -------
        PiecewisePolynomial or ShapedProfile
            For a PiecewisePolynomial, a PiecewisePolynomial whose breaks are the union of
            all shifted breaks ``b + t_i`` (near-equal ones merged) and whose pieces are
            the sums of the shifted pieces re-expanded exactly about their new breaks by a
            Taylor shift; ``before`` is kept. For a profile, a :class:`ShapedProfile`.

        Raises
        ------
        ResvibError
            If ``signal`` is neither (e.g. a cycloidal profile).
        """
        if isinstance(signal, PiecewisePolynomial):
            return self._shape_piecewise(signal)
        as_piecewise = getattr(signal, "as_piecewise", None)
        if callable(as_piecewise) and as_piecewise() is not None:
            return ShapedProfile(signal, self)
        raise ResvibError(
            f"signal = {signal!r}: must be a PiecewisePolynomial or a motion profile whose "
            "as_piecewise() is not None"
        )

    def _shape_piecewise(self, signal: PiecewisePolynomial) -> PiecewisePolynomial:
        breaks, coefficients = signal.breaks, signal.coefficients
        merged, _ = _merge(np.add.outer(self.times, breaks).ravel())
        starts = merged[:-1]
        # Which piece of copy i covers result piece j: probe the middle of the piece.
        local = 0.5 * (starts + merged[1:])[:, None] - self.times
        piece = np.searchsorted(breaks, local, side="right") - 1
        started = piece >= 0
        piece = np.clip(piece, 0, signal.n_pieces - 1)
        delta = starts[:, None] - self.times - breaks[piece]
        shifted = _taylor_shift(coefficients[piece], delta)
        shifted[~started] = 0.0
        shifted[~started, 0] = signal.before
        return PiecewisePolynomial(
            merged, np.einsum("i,jik->jk", self.amplitudes, shifted), before=signal.before
        )

    def to_dict(self) -> dict:
        """Plain data: name, times (s), amplitudes, frequency_hz, damping_ratio, tolerance."""
        return {
            "name": self.name,
            "times": [float(t) for t in self.times],
            "amplitudes": [float(a) for a in self.amplitudes],
            "frequency_hz": float(self.frequency_hz),
            "damping_ratio": float(self.damping_ratio),
            "tolerance": None if self.tolerance is None else float(self.tolerance),
        }

    def __str__(self) -> str:
        head = (f"{self.name} shaper: f_n = {self.frequency_hz:g} Hz, damping ratio "
                f"{self.damping_ratio:g}")
        if self.tolerance is not None:
            head += f", tolerance V = {self.tolerance:g}"
        lines = [head + f", duration {self.duration:.6g} s",
                 f"{'i':>4} {'t_i (s)':>14} {'A_i':>14}"]
        lines += [f"{i:>4} {t:>14.8f} {a:>14.8f}"
                  for i, (t, a) in enumerate(zip(self.times, self.amplitudes, strict=True), 1)]
        return "\n".join(lines)


# ---------------------------------------------------------------------------------------
# Shaped motion profile
# ---------------------------------------------------------------------------------------


def _peak(signal: PiecewisePolynomial, sign: float) -> float:
    """``max(sign * signal(t))`` over all t: piece ends, interior extrema and ``before``.

    The last piece is taken at its start only (a motion profile holds there).
    """
    values = [signal.before, signal.coefficients[-1, 0]]
    lengths = np.diff(signal.breaks)
    poly = np.polynomial.polynomial
    for c, length in zip(signal.coefficients[:-1], lengths[:-1], strict=True):
        taus = [0.0, float(length)]
        slope = np.trim_zeros(poly.polyder(c), "b")
        if slope.size > 1:
            roots = poly.polyroots(slope)
            taus += [r.real for r in roots if abs(r.imag) < 1e-12 and 0.0 < r.real < length]
        values.extend(poly.polyval(np.array(taus), c))
    return float(max(sign * v for v in values))


@dataclass(frozen=True, eq=False)
class ShapedProfile:
    """A motion profile convolved with a shaper; satisfies ``MotionProfile``.

    Position, velocity and acceleration are ``sum(A_i p(t - t_i))`` and its derivatives,
    exact; the motion lasts ``profile.t_move + shaper.duration`` (s).

    Parameters
    ----------
    profile : MotionProfile
        A profile whose ``as_piecewise()`` is a PiecewisePolynomial.
    shaper : Shaper

    Raises
    ------
    ResvibError
        If ``shaper`` is not a Shaper or the profile is not piecewise polynomial.
    """

    profile: MotionProfile
    shaper: Shaper
    _piecewise: PiecewisePolynomial = field(init=False, repr=False)
    _velocity: PiecewisePolynomial = field(init=False, repr=False)
    _acceleration: PiecewisePolynomial = field(init=False, repr=False)

    def __post_init__(self) -> None:
        if not isinstance(self.shaper, Shaper):
            raise ResvibError(f"shaper = {self.shaper!r}: must be a Shaper")
        as_piecewise = getattr(self.profile, "as_piecewise", None)
        original = as_piecewise() if callable(as_piecewise) else None
        if not isinstance(original, PiecewisePolynomial):
            raise ResvibError(
                f"profile = {self.profile!r}: must be piecewise polynomial "
                "(as_piecewise() returns a PiecewisePolynomial)"
            )
        piecewise = self.shaper.shape(original)
        object.__setattr__(self, "_piecewise", piecewise)
        object.__setattr__(self, "_velocity", piecewise.derivative(1))
        object.__setattr__(self, "_acceleration", piecewise.derivative(2))

    @property
    def distance(self) -> float:
        """float: Travel d0 of the original profile (m or rad)."""
        return float(self.profile.distance)

    @property
    def start(self) -> float:
        """float: Start time of the motion (s), that of the original profile."""
        return float(self.profile.start)

    @property
    def t_move(self) -> float:
        """float: Motion time (s): the original ``t_move`` plus the shaper's duration."""
        return float(self.profile.t_move) + self.shaper.duration

    @property
    def breaks(self) -> np.ndarray:
        """ndarray: Breaks of the shaped position up to ``start + t_move`` (s)."""
        end = self.start + self.t_move
        breaks = self._piecewise.breaks
        return breaks[breaks <= end + _MERGE * max(1.0, abs(end))].copy()

    @property
    def _sign(self) -> float:
        return -1.0 if self.distance < 0.0 else 1.0

    @property
    def v_max(self) -> float:
        """float: Peak of the shaped velocity (m/s or rad/s), signed as ``distance``."""
        return self._sign * _peak(self._velocity, self._sign)

    @property
    def max_acceleration(self) -> float:
        """float: Peak shaped acceleration (m/s**2 or rad/s**2), signed as ``distance``."""
        return self._sign * _peak(self._acceleration, self._sign)

    @property
    def max_deceleration(self) -> float:
        """float: Peak shaped deceleration (m/s**2 or rad/s**2), signed as ``distance``.

        The acceleration then is ``-max_deceleration``.
        """
        return self._sign * _peak(self._acceleration, -self._sign)

    def position(self, t: ArrayLike) -> float | np.ndarray:
        """Position (m or rad) at times ``t`` (s); float for scalar ``t``."""
        return self._piecewise(t)

    def velocity(self, t: ArrayLike) -> float | np.ndarray:
        """Velocity (m/s or rad/s) at times ``t`` (s); float for scalar ``t``."""
        return self._velocity(t)

    def acceleration(self, t: ArrayLike) -> float | np.ndarray:
        """Acceleration (m/s**2 or rad/s**2) at times ``t`` (s), right-continuous."""
        return self._acceleration(t)

    def as_piecewise(self) -> PiecewisePolynomial:
        """Return the shaped position as a :class:`PiecewisePolynomial`."""
        return self._piecewise


# ---------------------------------------------------------------------------------------
# Zero-vibration shapers (closed forms)
# ---------------------------------------------------------------------------------------


def _check_design(
    frequency_hz: float, damping_ratio: float, tolerance: float
) -> tuple[float, float, float, float]:
    """Checked f_n (Hz), zeta, V and the damped period T_d = 1 / f_d (s)."""
    frequency = check_positive("frequency_hz", frequency_hz)
    zeta = _check_damping(damping_ratio)
    return frequency, zeta, _check_tolerance(tolerance), 1.0 / (
        frequency * math.sqrt(1.0 - zeta * zeta)
    )


def _zv_power(name: str, power: int, frequency_hz, damping_ratio, tolerance) -> Shaper:
    """ZV convolved with itself ``power`` times: A_k = C(n, k) K**k / (1 + K)**n at k T_d/2."""
    frequency, zeta, _, period = _check_design(frequency_hz, damping_ratio, tolerance)
    k = np.arange(power + 1)
    big_k = math.exp(-zeta * math.pi / math.sqrt(1.0 - zeta * zeta))
    weights = np.array([math.comb(power, j) for j in k], dtype=float) * big_k**k
    return Shaper(name, 0.5 * period * k, weights / weights.sum(), frequency, zeta)


def zv(frequency_hz: float, damping_ratio: float = 0.0, tolerance: float = 0.05) -> Shaper:
    """Zero-vibration shaper: [1, K] / (1 + K) at [0, T_d/2], K = exp(-zeta pi/sqrt(1-zeta**2)).

    ``frequency_hz`` is the undamped natural frequency f_n (Hz) > 0, ``damping_ratio`` in
    [0, 1), T_d = 1 / (f_n sqrt(1 - zeta**2)) (s); ``tolerance`` is checked, unused.
    """
    return _zv_power("zv", 1, frequency_hz, damping_ratio, tolerance)


def zvd(frequency_hz: float, damping_ratio: float = 0.0, tolerance: float = 0.05) -> Shaper:
    """ZV-derivative shaper: [1, 2K, K**2] / (1 + K)**2 at [0, T_d/2, T_d]; see :func:`zv`."""
    return _zv_power("zvd", 2, frequency_hz, damping_ratio, tolerance)


def zvdd(frequency_hz: float, damping_ratio: float = 0.0, tolerance: float = 0.05) -> Shaper:
    """ZVDD shaper: [1, 3K, 3K**2, K**3] / (1 + K)**3 every T_d/2; see :func:`zv`."""
    return _zv_power("zvdd", 3, frequency_hz, damping_ratio, tolerance)


def mzv(frequency_hz: float, damping_ratio: float = 0.0, tolerance: float = 0.05) -> Shaper:
    """Singhose's modified ZV shaper: three impulses at [0, 0.375, 0.75] T_d.

    With ``K = exp(-0.75 zeta pi / sqrt(1 - zeta**2))`` the amplitudes are
    ``[1 - 1/sqrt(2), (sqrt(2) - 1) K, (1 - 1/sqrt(2)) K**2]``, normalised. This closed
    form is exact for every zeta: the damped phasors ``A_i e^{zeta w t_i}`` are
    ``a1 [1, e^{i 3pi/4} sqrt(2), e^{i 3pi/2}]`` and cancel. Units as :func:`zv`.
    """
    frequency, zeta, _, period = _check_design(frequency_hz, damping_ratio, tolerance)
    big_k = math.exp(-0.75 * zeta * math.pi / math.sqrt(1.0 - zeta * zeta))
    a1 = 1.0 - 1.0 / math.sqrt(2.0)
    weights = np.array([a1, (math.sqrt(2.0) - 1.0) * big_k, a1 * big_k**2])
    return Shaper("mzv", period * np.array([0.0, 0.375, 0.75]), weights / weights.sum(),
                  frequency, zeta)


# ---------------------------------------------------------------------------------------
# Extra-insensitive shapers (undamped closed forms, damped designs solved exactly)
# ---------------------------------------------------------------------------------------


def _ei_undamped(v: float) -> np.ndarray:
    return np.array([(1 + v) / 4, (1 - v) / 2, (1 + v) / 4])


def _two_hump_undamped(v: float) -> np.ndarray:
    x = (v * v * (math.sqrt(1 - v * v) + 1)) ** (1 / 3)
    a1 = (3 * x * x + 2 * x + 3 * v * v) / (16 * x)
    return np.array([a1, 0.5 - a1, 0.5 - a1, a1])


def _three_hump_undamped(v: float) -> np.ndarray:
    a1 = (1 + 3 * v + 2 * math.sqrt(2 * v * (v + 1))) / 16
    a2 = (1 - v) / 4
    return np.array([a1, a2, 1 - 2 * (a1 + a2), a2, a1])


#: name: (undamped amplitudes at every half period, is the design point a zero?)
_EI_FORMS: dict[str, tuple[Callable[[float], np.ndarray], bool]] = {
    "ei": (_ei_undamped, False),
    "2hump-ei": (_two_hump_undamped, True),
    "3hump-ei": (_three_hump_undamped, False),
}


def _undamped_features(amplitudes: np.ndarray, design_zero: bool) -> tuple[np.ndarray, ...]:
    """Zeros and side humps of an undamped half-period shaper, as ratios f / f_n.

    V(r) = |sum(A_k z**k)| with z = exp(i pi r): the zeros are the roots on the unit
    circle; a side hump is the maximum of V between two neighbouring zeros (the design
    point r = 1 among them when it is a zero) whose interval does not contain r = 1.
    """
    roots = np.roots(amplitudes[::-1])
    zeros = np.sort(np.mod(np.angle(roots[np.abs(np.abs(roots) - 1.0) < 1e-6]) / np.pi, 2.0))
    times = 0.5 * np.arange(amplitudes.size)
    humps = []
    for low, high in zip(zeros[:-1], zeros[1:], strict=True):
        if not (low < 1.0 - 1e-6 and high > 1.0 + 1e-6):  # skip the interval around r = 1
            peak = minimize_scalar(
                lambda r: -abs(_vibration(amplitudes, times, 2 * np.pi * r, 0.0)[0]),
                bounds=(low, high), method="bounded", options={"xatol": 1e-12})
            humps.append(peak.x)
    if design_zero:
        zeros = zeros[np.abs(zeros - 1.0) > 1e-6]
    return zeros, np.array(humps)


def _conditions(x: np.ndarray, n: int, n_zeros: int, design_zero: bool, zeta: float,
                tolerance: float) -> np.ndarray:
    """Residuals of the EI design equations for the unknowns ``x`` (see :func:`ei`)."""
    amplitudes = x[:n]
    times = np.concatenate([[0.0], x[n : 2 * n - 1]])
    ratios = np.concatenate([[1.0], x[2 * n - 1 :]])
    p, dp = _vibration(amplitudes, times, 2 * np.pi * ratios, zeta)
    slope = (np.conj(p) * dp).real
    if design_zero:
        design = [p[0].real, p[0].imag]
    else:
        design = [abs(p[0]) - tolerance, slope[0]]
    zeros, humps = p[1 : 1 + n_zeros], slice(1 + n_zeros, None)
    return np.concatenate([[amplitudes.sum() - 1.0], design, zeros.real, zeros.imag,
                           np.abs(p[humps]) - tolerance, slope[humps]])


@lru_cache(maxsize=128)
def _ei_design(name: str, zeta: float, tolerance: float) -> tuple[np.ndarray, np.ndarray]:
    """Times (in periods 1/f_n) and amplitudes of an EI-family shaper, exact for ``zeta``."""
    undamped, design_zero = _EI_FORMS[name]
    amplitudes = undamped(tolerance)
    n = amplitudes.size
    times = 0.5 * np.arange(n)
    if zeta == 0.0:
        return times, amplitudes
    zeros, humps = _undamped_features(amplitudes, design_zero)
    x = np.concatenate([amplitudes, times[1:], zeros, humps])
    reached, step = 0.0, _CONTINUATION_STEP
    while reached < zeta:
        target = min(zeta, reached + step)
        solution = least_squares(_conditions, x, args=(n, zeros.size, design_zero, target,
                                                       tolerance),
                                 xtol=1e-15, ftol=1e-15, gtol=1e-15, max_nfev=100)
        gaps = np.diff(np.concatenate([[0.0], solution.x[n : 2 * n - 1]]))
        frequencies = np.sort(np.concatenate([[1.0], solution.x[2 * n - 1 :]]))
        if (np.max(np.abs(solution.fun)) <= _SOLVER_TOLERANCE and np.all(solution.x[:n] > 0.0)
                and np.all(gaps > 0.0) and frequencies[0] > 0.0
                and np.all(np.diff(frequencies) > 1e-6)):
            x, reached, step = solution.x, target, min(2.0 * step, _CONTINUATION_STEP)
        elif step > _SMALLEST_STEP:
            step /= 2.0
        else:
            raise ResvibError(
                f"damping_ratio = {zeta!r}: no exact {name} shaper for tolerance = "
                f"{tolerance!r} (the design conditions lose their solution with positive "
                f"amplitudes and distinct zeros and humps after damping_ratio = {reached:.3g})"
            )
    return np.concatenate([[0.0], x[n : 2 * n - 1]]), x[:n] / x[:n].sum()


def _ei_family(name: str, frequency_hz, damping_ratio, tolerance) -> Shaper:
    frequency, zeta, v, _ = _check_design(frequency_hz, damping_ratio, tolerance)
    times, amplitudes = _ei_design(name, zeta, v)
    return Shaper(name, times / frequency, amplitudes, frequency, zeta, v)


def ei(frequency_hz: float, damping_ratio: float = 0.0, tolerance: float = 0.05) -> Shaper:
    """Extra-insensitive shaper: three impulses, one hump of height V at f_n.

    Undamped (Singhose): ``[(1 + V)/4, (1 - V)/2, (1 + V)/4]`` at ``[0, T/2, T]``,
    ``T = 1/f_n``. For ``zeta > 0`` no curve fit is used: with
    ``P(w) = sum(A_i exp(c w (t_i - t_N)))`` (V = |P|, see the module docstring) the
    unknowns A_1..A_N, t_2..t_N and the frequencies of the zeros and side humps solve

    - ``sum(A_i) = 1``;
    - at the design frequency w_n: ``|P| = V`` and ``d|P|**2/dw = 0`` (ei, 3hump-ei:
      a hump of height V there), or ``P = 0`` (2hump-ei);
    - at each zero w_z: ``Re P = Im P = 0`` (ei: one below and one above w_n; 2hump-ei:
      the two outer zeros; 3hump-ei: four);
    - at each side hump w_h: ``|P| = V`` and ``d|P|**2/dw = 0`` (2hump-ei: one between
      each outer zero and w_n; 3hump-ei: the two outer humps).

    These are as many equations as unknowns (7, 11 and 15); the undamped closed forms
    satisfy them, and ``scipy.optimize.least_squares`` follows the solution from
    zeta = 0 in damping steps of at most 0.02 (to residuals below 1e-12). The amplitudes
    come out positive; if they or the zeros and humps stop being distinct the design
    does not exist and a ResvibError says so.

    Parameters
    ----------
    frequency_hz : float
        Undamped natural frequency f_n of the mode (Hz), > 0.
    damping_ratio : float, optional
        Damping ratio zeta in [0, 1); default 0.
    tolerance : float, optional
        Vibration tolerance V in (0, 1); default 0.05.

    Returns
    -------
    Shaper
        Times in s; ``tolerance`` set to V.
    """
    return _ei_family("ei", frequency_hz, damping_ratio, tolerance)


def two_hump_ei(frequency_hz: float, damping_ratio: float = 0.0,
                tolerance: float = 0.05) -> Shaper:
    """Two-hump EI shaper: four impulses, zero at f_n, two humps of height V.

    Undamped (Singhose): ``X = (V**2 (sqrt(1 - V**2) + 1))**(1/3)``,
    ``A_1 = A_4 = (3X**2 + 2X + 3V**2) / (16X)``, ``A_2 = A_3 = 1/2 - A_1`` every T/2.
    Damped designs are solved exactly; conditions, parameters and units as :func:`ei`.
    """
    return _ei_family("2hump-ei", frequency_hz, damping_ratio, tolerance)


def three_hump_ei(frequency_hz: float, damping_ratio: float = 0.0,
                  tolerance: float = 0.05) -> Shaper:
    """Three-hump EI shaper: five impulses, three humps of height V (one at f_n).

    Undamped (Singhose): ``A_1 = A_5 = (1 + 3V + 2 sqrt(2V(V + 1))) / 16``,
    ``A_2 = A_4 = (1 - V)/4``, ``A_3 = 1 - 2(A_1 + A_2)`` every T/2. Damped designs are
    solved exactly; conditions, parameters and units as :func:`ei`.
    """
    return _ei_family("3hump-ei", frequency_hz, damping_ratio, tolerance)


# ---------------------------------------------------------------------------------------
# Registry
# ---------------------------------------------------------------------------------------

#: Shaper constructors by name, each ``(frequency_hz, damping_ratio=0.0, tolerance=0.05)``.
SHAPERS: dict[str, Callable[..., Shaper]] = {
    "zv": zv,
    "zvd": zvd,
    "zvdd": zvdd,
    "mzv": mzv,
    "ei": ei,
    "2hump-ei": two_hump_ei,
    "3hump-ei": three_hump_ei,
}


def shaper(name: str, frequency_hz: float, damping_ratio: float = 0.0,
           tolerance: float = 0.05) -> Shaper:
    """Build the shaper ``name`` of :data:`SHAPERS` for a mode.

    Parameters
    ----------
    name : str
        One of ``zv, zvd, zvdd, mzv, ei, 2hump-ei, 3hump-ei``.
    frequency_hz : float
        Undamped natural frequency f_n of the mode (Hz), > 0.
    damping_ratio : float, optional
        Damping ratio in [0, 1); default 0.
    tolerance : float, optional
        Vibration tolerance V in (0, 1) of the EI family; default 0.05.

    Returns
    -------
    Shaper

    Raises
    ------
    ResvibError
        For an unknown name (the message lists the known ones) or a bad parameter.
    """
    try:
        build = SHAPERS[name]
    except (KeyError, TypeError):
        raise ResvibError(
            f"name = {name!r}: unknown shaper; known: {', '.join(SHAPERS)}"
        ) from None
    return build(frequency_hz, damping_ratio, tolerance)
