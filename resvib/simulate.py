"""Time responses of a LinearModel driven by its inputs, and the exact solver.

A response is a :class:`Response` (times, coordinates, velocities,
accelerations, inputs, output names), in the manner of python-control's
``TimeResponseData``. :func:`simulate` dispatches to one method:

``exact``
    piecewise-exact solution for piecewise-polynomial inputs: the model is
    augmented with the chain of input derivatives (w, w', ..., w^(L-1)) whose
    dynamics are a nilpotent shift inside a piece, so one matrix exponential per
    distinct step length propagates the state without error; at every break of
    an input the derivative chain is reset to the new piece. Output times and
    breaks need not line up. This is the reference for the other methods.
``rk4``, ``newmark``, ``cvodes``
    fixed-step and adaptive integrators (see :mod:`resvib.stepping`).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg

from .errors import ResvibError, check_positive
from .model import LinearModel
from .motion import PiecewisePolynomial

__all__ = [
    "Response",
    "InputSignal",
    "input_signals",
    "simulate",
    "exact",
    "time_grid",
    "augmented_matrix",
    "METHODS",
]

METHODS = ("exact", "rk4", "newmark", "cvodes")


class InputSignal:
    """One input signal w(t) with its first two derivatives (SI units).

    Built from a motion profile (anything with ``position``, ``velocity`` and
    ``acceleration``), a :class:`PiecewisePolynomial`, or a constant.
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
        """w^(order)(t) for order 0, 1 or 2, as an array of the shape of ``t``."""
        return np.asarray(self._functions[order](np.asarray(t, dtype=float)), dtype=float)

    def chain(self, t: float, length: int) -> np.ndarray:
        """[w, w', ..., w^(length-1)] at t, right-continuous at breaks (piecewise only)."""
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
    """One :class:`InputSignal` per model input (zero for inputs not given)."""
    inputs = dict(inputs or {})
    for name in inputs:
        model.input_index(name)  # raises on an unknown name
    return [InputSignal(inputs.get(name, 0.0)) for name in model.input_names]


def forcing(model: LinearModel, signals: list[InputSignal], t) -> np.ndarray:
    """u(t) = B0 w + B1 w' + B2 w'' at times t, shape (len(t), n), N or N m."""
    times = np.atleast_1d(np.asarray(t, dtype=float))
    u = np.zeros((times.size, model.n_dof))
    for j, signal in enumerate(signals):
        for order, matrix in enumerate((model.B0, model.B1, model.B2)):
            column = matrix[:, j]
            if np.any(column):
                u += np.outer(signal.derivative(order, times), column)
    return u


@dataclass(frozen=True)
class Response:
    """Time response of a LinearModel.

    Attributes
    ----------
    time : ndarray, shape (N,)
        Sample times, s.
    q, qd, qdd : ndarray, shape (N, n)
        Coordinates, their velocities and accelerations (SI units).
    inputs : ndarray, shape (N, m)
        Input signals w at the sample times.
    model : LinearModel
        The simulated model (names of inputs, outputs and coordinates).
    method : str
        The solution method.
    """

    time: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    inputs: np.ndarray
    model: LinearModel = field(repr=False)
    method: str = "exact"

    @property
    def output_names(self) -> tuple[str, ...]:
        """Names of the model's outputs."""
        return self.model.output_names

    def output(self, name: str | None = None) -> np.ndarray:
        """Output y(t) (default: the last output), shape (N,)."""
        return self.q @ self._row(name)

    def output_velocity(self, name: str | None = None) -> np.ndarray:
        """Time derivative of the output, shape (N,)."""
        return self.qd @ self._row(name)

    def output_acceleration(self, name: str | None = None) -> np.ndarray:
        """Second time derivative of the output, shape (N,)."""
        return self.qdd @ self._row(name)

    def _row(self, name: str | None) -> np.ndarray:
        index = len(self.output_names) - 1 if name is None else self.model.output_index(name)
        return self.model.output_matrix[index]


def time_grid(t_end: float, dt: float, t_start: float = 0.0) -> np.ndarray:
    """Uniform sample times t_start, t_start + dt, ..., up to and including t_end (s)."""
    dt = check_positive("dt", dt)
    t_end = check_positive("t_end", t_end - t_start) + t_start
    steps = int(np.floor((t_end - t_start) / dt + 1e-9))
    if steps < 1:
        raise ResvibError(f"dt = {dt}: must be smaller than the simulated time {t_end - t_start}")
    return t_start + dt * np.arange(steps + 1)


def augmented_matrix(model: LinearModel, length: int) -> np.ndarray:
    """State matrix of z = [q, q', w_1-chain, ..., w_m-chain], each chain of ``length``.

    Inside one polynomial piece of degree < ``length`` the input chain obeys
    d/dt [w, w', ..., w^(L-1)] = shift; the coordinates see u = B0 w + B1 w' + B2 w''.
    """
    n, m = model.n_dof, model.n_inputs
    size = 2 * n + m * length
    aug = np.zeros((size, size))
    aug[: 2 * n, : 2 * n] = model.state_matrix()
    for j in range(m):
        base = 2 * n + j * length
        for order, matrix in enumerate((model.B0, model.B1, model.B2)):
            if np.any(matrix[:, j]):
                if order >= length:
                    raise ResvibError(f"input chain length {length} cannot carry w^({order})")
                aug[n: 2 * n, base + order] = np.linalg.solve(model.M, matrix[:, j])
        for k in range(length - 1):
            aug[base + k, base + k + 1] = 1.0
    return aug


def _chain_length(model: LinearModel, signals: list[InputSignal]) -> int:
    degree = max(s.piecewise.degree for s in signals)
    needed = 3 if np.any(model.B2) else (2 if np.any(model.B1) else 1)
    return max(degree + 1, needed)


def exact(
    model: LinearModel,
    inputs: Mapping[str, object] | None,
    timepts: np.ndarray,
    initial_state: np.ndarray | None = None,
) -> Response:
    """Piecewise-exact response at the times ``timepts`` (s, increasing).

    Parameters
    ----------
    model : LinearModel
    inputs : mapping of input name to profile or PiecewisePolynomial
        Every input must be piecewise polynomial (e.g. a trapezoidal profile).
    timepts : array_like
        Increasing output times; the solution starts at ``timepts[0]``.
    initial_state : array_like, shape (2n,), optional
        [q, q'] at ``timepts[0]``; default rest at q = 0.

    Returns
    -------
    Response
    """
    signals = input_signals(model, inputs)
    for name, signal in zip(model.input_names, signals, strict=True):
        if signal.piecewise is None:
            raise ResvibError(
                f"input {name!r}: method 'exact' needs a piecewise-polynomial input "
                "(use rk4, newmark or cvodes for this profile)"
            )
    times = np.asarray(timepts, dtype=float)
    if times.ndim != 1 or times.size < 1 or np.any(np.diff(times) <= 0):
        raise ResvibError("timepts: must be a non-empty, strictly increasing 1-D array")
    n, m = model.n_dof, model.n_inputs
    x = np.zeros(2 * n) if initial_state is None else np.asarray(initial_state, float).copy()
    if x.shape != (2 * n,):
        raise ResvibError(f"initial_state has shape {x.shape}: must be ({2 * n},)")
    states = _modal_states(model, signals, times, x)
    if states is None:
        states = _expm_states(model, signals, times, x)
    q, qd = states[:, :n], states[:, n:]
    u = forcing(model, signals, times)
    qdd = np.linalg.solve(model.M, (u - qd @ model.C.T - q @ model.K.T).T).T
    w = np.column_stack([s.derivative(0, times) for s in signals]) if m else np.zeros(
        (times.size, 0))
    return Response(times, q, qd, qdd, w, model, "exact")


def _modal_states(model, signals, times, x0) -> np.ndarray | None:
    """States by the modal closed form (superposed over inputs), or None if not applicable."""
    from .modal import ModalSolver, PiecewiseBatch

    if model.n_inputs == 0:
        return None
    try:
        solver = ModalSolver(model, model.input_names[0])
    except ResvibError:
        return None
    total = np.zeros((times.size, 2 * model.n_dof))
    initial_used = False
    for j, signal in enumerate(signals):
        pp = signal.piecewise
        if not np.any(pp.coefficients) and pp.before == 0.0:
            continue  # an input that is identically zero contributes nothing
        if pp.breaks[0] < times[0]:
            return None  # the input started before the first output time
        if j > 0:
            solver = ModalSolver(model, model.input_names[j])
        batch = PiecewiseBatch.from_piecewise([pp])
        total += solver.states(batch, times, None if initial_used else x0, t0=times[0])[0]
        initial_used = True
    if not initial_used:
        return None
    return total


def _expm_states(model, signals, times, x0) -> np.ndarray:
    """States by the augmented matrix exponential (works for defective state matrices)."""
    n, m = model.n_dof, model.n_inputs
    length = _chain_length(model, signals) if m else 1
    aug = augmented_matrix(model, length)

    def chains(t: float) -> np.ndarray:
        return np.concatenate([s.chain(t, length) for s in signals]) if m else np.zeros(0)

    breaks = np.unique(np.concatenate([s.breaks for s in signals] + [np.zeros(0)]))
    breaks = breaks[(breaks > times[0]) & (breaks < times[-1])]
    events = np.union1d(times, breaks)
    is_output = np.isin(events, times)
    is_break = np.isin(events, breaks)
    cache: dict[float, np.ndarray] = {}
    z = np.concatenate([x0, chains(events[0])])
    states = np.empty((times.size, 2 * n))
    k = 0
    for i, t in enumerate(events):
        if i > 0:
            step = float(t - events[i - 1])
            key = round(step, 15)
            propagator = cache.get(key)
            if propagator is None:
                propagator = scipy.linalg.expm(aug * step)
                cache[key] = propagator
            z = propagator @ z
            if is_break[i]:
                z[2 * n:] = chains(t)  # right-continuous reset of the input chains
        if is_output[i]:
            states[k] = z[: 2 * n]
            k += 1
    return states


def simulate(
    model: LinearModel,
    inputs: Mapping[str, object] | None,
    t_end: float,
    dt: float,
    method: str = "exact",
    initial_state: np.ndarray | None = None,
    **options,
) -> Response:
    """Response of ``model`` to ``inputs`` on the grid 0, dt, ..., t_end.

    Parameters
    ----------
    model : LinearModel
    inputs : mapping of input name to signal
        Motion profiles, PiecewisePolynomials or constants; missing inputs are 0.
    t_end, dt : float
        End time and output step, s.
    method : {'exact', 'rk4', 'newmark', 'cvodes'}
    initial_state : array_like, shape (2n,), optional
        [q, q'] at t = 0; default rest at q = 0.
    **options
        Method options, e.g. ``gamma`` for Newmark (amplitude decay factor) or
        ``rtol``/``atol`` for CVODES. Unknown options are rejected.

    Returns
    -------
    Response
    """
    times = time_grid(t_end, dt)
    if method == "exact":
        if options:
            raise ResvibError(f"method 'exact' takes no options, got {sorted(options)}")
        return exact(model, inputs, times, initial_state)
    if method not in METHODS:
        raise ResvibError(f"method = {method!r}: must be one of {', '.join(METHODS)}")
    from . import stepping

    return stepping.INTEGRATORS[method](model, inputs, times, initial_state, **options)
