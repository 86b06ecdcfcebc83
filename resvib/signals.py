"""Signals: piecewise polynomials, batches of them, and the input signals of a model.

The lowest room of the solver layer (it imports only :mod:`resvib.errors`; the model is
used through its attributes). A :class:`PiecewisePolynomial` is the exact form of every
motion profile and of anything the exact solvers consume; a :class:`PiecewiseBatch`
stacks many of them for the batched modal closed form; an :class:`InputSignal` gives
w, w' and w'' of one model input at any time, and :func:`forcing` the generalised load
u(t) = B0 w + B1 w' + B2 w'' that every integrator sees. The uniform time grid
(:func:`time_grid`) and the end of a run that covers a move and its residual window
(:func:`run_end`, by :func:`ceil_to_grid`) have their one home here, and so have the
signals of a rotating link's move beyond its joint angle: theta'^2 of the centripetal load
(:func:`squared_velocity`) and the gravity components in the link's frame
(:class:`AngleSignal`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike

from .errors import ResvibError, check_finite, check_memory, check_positive

if TYPE_CHECKING:
    from .model import LinearModel

__all__ = ["GRAVITY", "AngleSignal", "InputSignal", "PiecewiseBatch", "PiecewisePolynomial",
           "as_times", "ceil_to_grid", "forcing", "input_signals", "run_end", "shaped_like",
           "squared_velocity", "time_grid"]


def as_times(t: ArrayLike, name: str = "t") -> np.ndarray:
    """Return ``t`` as a float ndarray, or raise if it holds non-finite values.

    Parameters
    ----------
    t : float or array_like
        Times, s.
    name : str
        The parameter's name, for the message.

    Returns
    -------
    ndarray
        The times, s (0-d for a scalar).
    """
    try:
        times = np.asarray(t, dtype=float)
    except (TypeError, ValueError):
        raise ResvibError(f"{name} = {t!r}: must be a number or an array of numbers") from None
    if not np.all(np.isfinite(times)):
        raise ResvibError(f"{name} = {t!r}: must be finite")
    return times


def shaped_like(values: np.ndarray, t: ArrayLike) -> float | np.ndarray:
    """Return a float for a scalar time ``t`` and an ndarray otherwise.

    Parameters
    ----------
    values : ndarray
        Values computed at ``t``, in any unit.
    t : float or array_like
        The times they were computed at, s.

    Returns
    -------
    float or ndarray
        ``values``, in the unit of ``values``.
    """
    if np.ndim(t) == 0:
        return float(values)
    return values


@dataclass(frozen=True, eq=False)
class PiecewisePolynomial:
    """A signal that is a polynomial of local time on each of P pieces.

    On piece ``p``, ``breaks[p] <= t < breaks[p + 1]``, the value is

        ``sum(coefficients[p, k] * tau**k for k in range(D + 1))``,
        ``tau = t - breaks[p]``,

    i.e. the coefficients are in ascending powers of the *local* time ``tau`` (s), so
    ``coefficients[p, 0]`` is the value at the start of piece ``p``. Pieces are
    right-continuous: at ``t = breaks[p]`` piece ``p`` is used.

    Outside ``[breaks[0], breaks[-1]]``:

    - for ``t < breaks[0]`` the value is the constant ``before``; by default
      ``coefficients[0, 0]``, i.e. the signal is held at rest at its starting value;
    - for ``t >= breaks[-1]`` the polynomial of the last piece is continued. The profile
      builders end with a piece of constant position, so holding after the motion is
      exact; its right end ``breaks[-1]`` is then nominal.

    :meth:`derivative` gives ``before = 0`` (the derivative of a held constant), so it is
    the derivative of the signal everywhere except at the breaks.

    Parameters
    ----------
    breaks : array_like, shape (P + 1,)
        Strictly increasing, finite break times (s); at least two.
    coefficients : array_like, shape (P, D + 1)
        Coefficients of each piece in ascending powers of local time; units of the
        signal per s**k for column ``k``.
    before : float or None, optional
        Constant value for ``t < breaks[0]``, in the unit of the signal; ``None``
        (default) means ``coefficients[0, 0]``.

    Attributes
    ----------
    breaks : ndarray, shape (P + 1,)
        Read-only copy of the break times (s).
    coefficients : ndarray, shape (P, D + 1)
        Read-only copy of the local coefficients (units of the signal per s**k).
    before : float
        The value held before ``breaks[0]``, in the unit of the signal (never ``None``
        after construction).

    Raises
    ------
    ResvibError
        If the breaks are not a strictly increasing finite 1-D array of length >= 2, or
        the coefficients are not finite with shape (len(breaks) - 1, D + 1), or
        ``before`` is not finite.

    Examples
    --------
    >>> ramp = PiecewisePolynomial([0.0, 1.0, 2.0], [[0.0, 1.0], [1.0, 0.0]])
    >>> ramp(0.5), ramp(5.0), ramp(-1.0)
    (0.5, 1.0, 0.0)
    >>> ramp.derivative()(0.5)
    1.0
    """

    breaks: np.ndarray
    coefficients: np.ndarray
    before: float | None = None

    def __post_init__(self) -> None:
        breaks = np.array(self.breaks, dtype=float)
        if breaks.ndim != 1 or breaks.size < 2:
            raise ResvibError(
                f"breaks = {self.breaks!r}: must be a 1-D array of at least two times"
            )
        if not np.all(np.isfinite(breaks)):
            raise ResvibError(f"breaks = {self.breaks!r}: must be finite")
        if not np.all(np.diff(breaks) > 0.0):
            raise ResvibError(f"breaks = {self.breaks!r}: must be strictly increasing")
        coefficients = np.array(self.coefficients, dtype=float)
        if coefficients.ndim != 2 or coefficients.shape[0] != breaks.size - 1:
            raise ResvibError(
                f"coefficients of shape {coefficients.shape}: must have shape "
                f"(len(breaks) - 1, degree + 1) = ({breaks.size - 1}, D + 1)"
            )
        if coefficients.shape[1] < 1:
            raise ResvibError("coefficients: must have at least one column (degree >= 0)")
        if not np.all(np.isfinite(coefficients)):
            raise ResvibError(f"coefficients = {self.coefficients!r}: must be finite")
        if self.before is None:
            before = float(coefficients[0, 0])
        else:
            before = check_finite("before", self.before)
        breaks.flags.writeable = False
        coefficients.flags.writeable = False
        object.__setattr__(self, "breaks", breaks)
        object.__setattr__(self, "coefficients", coefficients)
        object.__setattr__(self, "before", before)

    @property
    def degree(self) -> int:
        """int: Nominal polynomial degree D (number of coefficient columns minus one)."""
        return self.coefficients.shape[1] - 1

    @property
    def n_pieces(self) -> int:
        """int: Number of pieces P."""
        return self.coefficients.shape[0]

    def __call__(self, t: ArrayLike) -> float | np.ndarray:
        """Evaluate the signal at times ``t`` (s).

        Parameters
        ----------
        t : float or array_like
            Finite times (s), any shape.

        Returns
        -------
        float or ndarray
            The value(s), a float for a scalar ``t`` and an array of the shape of ``t``
            otherwise.
        """
        times = as_times(t)
        flat = times.ravel()
        index = np.searchsorted(self.breaks, flat, side="right") - 1
        index = np.clip(index, 0, self.n_pieces - 1)
        tau = flat - self.breaks[index]
        coefficients = self.coefficients[index]
        values = coefficients[:, -1].copy()
        for k in range(self.degree - 1, -1, -1):
            values = values * tau + coefficients[:, k]
        before = flat < self.breaks[0]
        values[before] = self.before
        return shaped_like(values.reshape(times.shape), t)

    def derivative(self, order: int = 1) -> PiecewisePolynomial:
        """Return the ``order``-th time derivative, piece by piece.

        Parameters
        ----------
        order : int, optional
            Derivative order >= 0 (default 1); 0 returns ``self``.

        Returns
        -------
        PiecewisePolynomial
            Same breaks; degree ``max(D - order, 0)``; units of the signal per s**order;
            ``before = 0``.

        Raises
        ------
        ResvibError
            If ``order`` is not an integer >= 0.
        """
        if isinstance(order, bool) or not isinstance(order, (int, np.integer)) or order < 0:
            raise ResvibError(f"order = {order!r}: must be an integer >= 0")
        if order == 0:
            return self
        coefficients = np.array(self.coefficients)
        for _ in range(order):
            if coefficients.shape[1] == 1:
                coefficients = np.zeros_like(coefficients)
                break
            powers = np.arange(1, coefficients.shape[1], dtype=float)
            coefficients = coefficients[:, 1:] * powers
        return PiecewisePolynomial(self.breaks, coefficients, before=0.0)


@dataclass(frozen=True)
class PiecewiseBatch:
    """A batch of B piecewise polynomials with the same number of pieces P.

    Attributes
    ----------
    breaks : ndarray, shape (B, P + 1)
        Non-decreasing break times of each case, s (zero-length pieces allowed).
    coefficients : ndarray, shape (B, P, D + 1)
        Ascending coefficients in the local time of each piece (units of the signal per
        s**k for column ``k``); the last piece continues after ``breaks[:, -1]``.
    before : ndarray, shape (B,)
        Value held before ``breaks[:, 0]``, in the unit of the signal.
    """

    breaks: np.ndarray
    coefficients: np.ndarray
    before: np.ndarray

    @classmethod
    def from_piecewise(cls, signals) -> PiecewiseBatch:
        """Stack PiecewisePolynomial objects that have the same number of pieces.

        Parameters
        ----------
        signals : iterable of PiecewisePolynomial
            The cases; lower degrees are padded with zero coefficients.

        Returns
        -------
        PiecewiseBatch

        Raises
        ------
        ResvibError
            If the piece counts differ.
        """
        signals = list(signals)
        pieces = {s.n_pieces for s in signals}
        if len(pieces) != 1:
            raise ResvibError(f"profiles have {sorted(pieces)} pieces: a batch needs one count")
        degree = max(s.degree for s in signals)
        coefficients = np.zeros((len(signals), pieces.pop(), degree + 1))
        for b, s in enumerate(signals):
            coefficients[b, :, : s.degree + 1] = s.coefficients
        return cls(np.array([s.breaks for s in signals]), coefficients,
                   np.array([s.before for s in signals]))

    @property
    def size(self) -> int:
        """Number of cases B."""
        return self.breaks.shape[0]


class InputSignal:
    """One input signal w(t) with its first two derivatives (SI units).

    Built from a motion profile (anything with ``position``, ``velocity`` and
    ``acceleration``), a :class:`PiecewisePolynomial`, or a constant.

    Parameters
    ----------
    source : motion profile, PiecewisePolynomial or float
        The signal; a number is a constant in the unit of the input (m, rad or N).

    Attributes
    ----------
    piecewise : PiecewisePolynomial or None
        The signal as a piecewise polynomial, or None (a cycloidal profile).
    breaks : ndarray
        Times where the signal's pieces meet, s.

    Raises
    ------
    ResvibError
        For any other ``source``.
    """

    def __init__(self, source) -> None:
        self.piecewise: PiecewisePolynomial | None = None
        if isinstance(source, PiecewisePolynomial):
            self.piecewise = source
            self._derivatives = [source, source.derivative(1), source.derivative(2)]
            self._functions = self._derivatives
        elif all(hasattr(source, a) for a in ("position", "velocity", "acceleration")):
            piecewise = source.as_piecewise() if hasattr(source, "as_piecewise") else None
            self.piecewise = piecewise
            self._functions = [source.position, source.velocity, source.acceleration]
        elif isinstance(source, (int, float, np.floating)):
            value = float(source)
            self.piecewise = PiecewisePolynomial([0.0, 1.0], [[value]])
            self._functions = [self.piecewise, lambda t: 0.0 * np.asarray(t, float),
                               lambda t: 0.0 * np.asarray(t, float)]
        else:
            raise ResvibError(
                f"input = {source!r}: must be a motion profile, a PiecewisePolynomial or a number"
            )
        self.breaks = (
            np.asarray(self.piecewise.breaks) if self.piecewise is not None
            else np.asarray(getattr(source, "breaks", []), dtype=float)
        )

    def derivative(self, order: int, t) -> np.ndarray:
        """w^(order)(t) for order 0, 1 or 2, as an array of the shape of ``t``.

        Parameters
        ----------
        order : int
            0 (the signal), 1 or 2.
        t : float or array_like
            Times, s.

        Returns
        -------
        ndarray
            In the unit of the signal per s^order.
        """
        return np.asarray(self._functions[order](np.asarray(t, dtype=float)), dtype=float)

    def chain(self, t: float, length: int) -> np.ndarray:
        """[w, w', ..., w^(length-1)] at t, right-continuous at breaks (piecewise only).

        Parameters
        ----------
        t : float
            Time, s.
        length : int
            Number of derivatives wanted, the signal itself included.

        Returns
        -------
        ndarray, shape (length,)
            Entry k in the unit of the signal per s^k.
        """
        assert self.piecewise is not None
        pp = self.piecewise
        out = np.zeros(length)
        if t < pp.breaks[0]:
            out[0] = pp.before
            return out
        p = min(int(np.searchsorted(pp.breaks, t, side="right")) - 1, pp.n_pieces - 1)
        tau = t - pp.breaks[p]
        coefficients = pp.coefficients[p]
        # derivative k of sum c_i tau^i at tau
        for k in range(min(length, coefficients.size)):
            total = 0.0
            for i in range(k, coefficients.size):
                falling = float(np.prod(np.arange(i - k + 1, i + 1))) if k else 1.0
                total += coefficients[i] * falling * tau ** (i - k)
            out[k] = total
        return out


def input_signals(model: LinearModel, inputs: Mapping[str, object] | None) -> list[InputSignal]:
    """One :class:`InputSignal` per model input (zero for inputs not given).

    Parameters
    ----------
    model : LinearModel
    inputs : mapping of input name to signal, or None
        Motion profiles, PiecewisePolynomials or constants.

    Returns
    -------
    list of InputSignal
        In the order of ``model.input_names``.

    Raises
    ------
    ResvibError
        For an input name the model does not have.
    """
    inputs = dict(inputs or {})
    for name in inputs:
        model.input_index(name)  # raises on an unknown name
    return [InputSignal(inputs.get(name, 0.0)) for name in model.input_names]


def forcing(model: LinearModel, signals: list[InputSignal], t) -> np.ndarray:
    """u(t) = B0 w + B1 w' + B2 w'' at times t, shape (len(t), n), N or N m.

    Parameters
    ----------
    model : LinearModel
    signals : list of InputSignal
        One per model input (:func:`input_signals`).
    t : float or array_like
        Times, s.

    Returns
    -------
    ndarray, shape (len(t), n)
        Generalised forces, N (or N m for a rotational coordinate).
    """
    times = np.atleast_1d(np.asarray(t, dtype=float))
    u = np.zeros((times.size, model.n_dof))
    for j, signal in enumerate(signals):
        for order, matrix in enumerate((model.B0, model.B1, model.B2)):
            column = matrix[:, j]
            if np.any(column):
                u += np.outer(signal.derivative(order, times), column)
    return u


def time_grid(t_end: float, dt: float, t_start: float = 0.0,
              bytes_per_sample: float = 8.0) -> np.ndarray:
    """Uniform sample times t_start, t_start + dt, ..., up to and including t_end (s).

    Parameters
    ----------
    t_end : float
        Last time, s (included where it falls on the grid, to 1e-9 of a step).
    dt : float
        Step, s.
    t_start : float
        First time, s.
    bytes_per_sample : float
        What the caller will hold per sample (the time itself, states, inputs), bytes:
        the grid is refused before it is allocated when the total exceeds the memory
        limit (:func:`resvib.errors.check_memory`).

    Returns
    -------
    ndarray
        The times, s.

    Raises
    ------
    ResvibError
        If dt is not positive or not smaller than ``t_end - t_start``, or the history
        would not fit in memory.
    """
    dt = check_positive("dt", dt)
    t_end = check_positive("t_end", t_end - t_start) + t_start
    count = np.floor((t_end - t_start) / dt + 1e-9)
    if count < 1:
        raise ResvibError(f"dt = {dt}: must be smaller than the simulated time {t_end - t_start}")
    check_memory((count + 1) * max(8.0, bytes_per_sample),
                 f"a time history of {count + 1:.4g} samples (t_end = {t_end:g} s, dt = {dt:g} s)")
    return t_start + dt * np.arange(int(count) + 1)


def ceil_to_grid(t: float, step: float) -> float:
    """``t`` rounded up to the grid of ``step``: step ceil(t / step), to 1e-9 of a step
    (a time that misses a grid point by rounding alone stays on it), s.

    Parameters
    ----------
    t : float
        A time, s.
    step : float
        The grid's step, s (> 0).

    Returns
    -------
    float
        The first grid time k step at or after t, s.
    """
    return step * math.ceil(t / step - 1e-9)


def run_end(t_move: float, t_res: float, dt: float) -> float:
    """The end of a run that covers a move and its residual window on the grid of ``dt``:
    t_end = dt ceil((t_m + t_res) / dt), the first grid time at or after t_m + t_res (to
    1e-9 of a step), s.

    The one home of this rule: a move's sampled history (:func:`resvib.design.move`),
    its verification (:func:`resvib.design.verify`) and a pose-updated move end there, on
    :func:`time_grid` ``(t_end, dt)``.

    Parameters
    ----------
    t_move : float
        Motion time t_m, s.
    t_res : float
        Residual window after it, s.
    dt : float
        Grid step, s (> 0).

    Returns
    -------
    float
        t_end, s.
    """
    return ceil_to_grid(t_move + t_res, dt)


#: Standard gravity for the gravity signals of a vertical motion plane, m/s^2.
GRAVITY = 9.81


def squared_velocity(profile) -> PiecewisePolynomial:
    """theta'^2 of a piecewise-polynomial profile: the signal of a centripetal load.

    Parameters
    ----------
    profile : motion profile
        theta(t), rad, with ``as_piecewise()`` (a trapezoid, a shaped profile...).

    Returns
    -------
    PiecewisePolynomial
        theta'(t)^2, rad^2/s^2.

    Raises
    ------
    ResvibError
        For a profile that is not piecewise polynomial.
    """
    pp = profile.as_piecewise() if hasattr(profile, "as_piecewise") else None
    if pp is None:
        raise ResvibError("omega_squared: needs a piecewise-polynomial profile")
    velocity = pp.derivative(1)
    coefficients = np.array([np.convolve(c, c)
                             for c in velocity.coefficients])
    return PiecewisePolynomial(velocity.breaks, coefficients, before=0.0)


class AngleSignal:
    """A gravity component in the link frame along a move: -g cos or -g sin of the angle.

    The absolute angle is phi(t) = theta_s + theta(t) from the horizontal; gravity -g Y
    has the components g_transverse = -g cos(phi) and g_axial = -g sin(phi), m/s^2.
    Offers position/velocity/acceleration (chain rule) for the time-stepping integrators;
    not piecewise polynomial (``as_piecewise`` returns None).

    Parameters
    ----------
    profile : motion profile
        The joint angle theta(t), rad.
    start_angle : float
        theta_s, rad from the horizontal.
    component : {"transverse", "axial"}
        Which component.
    g : float
        Gravitational acceleration, m/s^2.
    """

    def __init__(self, profile, start_angle: float, component: str, g: float = GRAVITY) -> None:
        self.profile = profile
        self.start = check_finite("start_angle", start_angle)
        if component not in ("transverse", "axial"):
            raise ResvibError(f"component = {component!r}: must be 'transverse' or 'axial'")
        self.component = component
        self.g = check_finite("g", g)
        self.breaks = np.asarray(getattr(profile, "breaks", []), dtype=float)

    def _f(self, phi, order: int):
        # derivatives of -g cos(phi) (transverse) or -g sin(phi) (axial) with respect to phi
        cos_like = self.component == "transverse"
        table = ([-np.cos, np.sin, np.cos] if cos_like else [-np.sin, lambda p: -np.cos(p),
                                                               np.sin])
        return self.g * table[order](phi)

    def position(self, t):
        """The gravity component at times t (s), m/s^2.

        Parameters
        ----------
        t : float or array_like
            Times, s.

        Returns
        -------
        float or ndarray
            m/s^2.
        """
        return self._f(self.start + np.asarray(self.profile.position(t)), 0)

    def velocity(self, t):
        """Its time derivative, m/s^3.

        Parameters
        ----------
        t : float or array_like
            Times, s.

        Returns
        -------
        float or ndarray
            m/s^3.
        """
        phi = self.start + np.asarray(self.profile.position(t))
        return self._f(phi, 1) * np.asarray(self.profile.velocity(t))

    def acceleration(self, t):
        """Its second time derivative, m/s^4.

        Parameters
        ----------
        t : float or array_like
            Times, s.

        Returns
        -------
        float or ndarray
            m/s^4.
        """
        phi = self.start + np.asarray(self.profile.position(t))
        w = np.asarray(self.profile.velocity(t))
        a = np.asarray(self.profile.acceleration(t))
        return self._f(phi, 2) * w**2 + self._f(phi, 1) * a

    def as_piecewise(self) -> None:
        """None: not a polynomial."""
        return None
