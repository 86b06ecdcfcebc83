"""The exact solution of a LinearModel under piecewise-polynomial inputs.

:func:`exact` uses the modal closed form (:mod:`resvib.solvers.modal`, superposed over
the inputs) and falls back to the matrix exponential of the model augmented with the
chain of input derivatives (w, w', ..., w^(L-1)), whose dynamics are a nilpotent shift
inside a piece: one exponential per distinct step length propagates the state without
error, and at every break of an input the derivative chain is reset to the new piece.
Output times and breaks need not line up. This is the reference for the other methods.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import scipy.linalg

from ..errors import ResvibError
from ..model import LinearModel
from ..response import Response
from ..signals import InputSignal, PiecewiseBatch, input_signals
from .common import lazy_accelerations
from .modal import modal_solver

__all__ = ["augmented_matrix", "exact"]


def augmented_matrix(model: LinearModel, length: int) -> np.ndarray:
    """State matrix of z = [q, q', w_1-chain, ..., w_m-chain], each chain of ``length``.

    Inside one polynomial piece of degree < ``length`` the input chain obeys
    d/dt [w, w', ..., w^(L-1)] = shift; the coordinates see u = B0 w + B1 w' + B2 w''.

    Parameters
    ----------
    model : LinearModel
    length : int
        Entries of each input chain (the piece degree + 1, at least 3 where B2 is used).

    Returns
    -------
    ndarray, shape (2n + m length, 2n + m length)
        SI (1/s for the chain shifts and the state matrix's blocks).

    Raises
    ------
    ResvibError
        If ``length`` cannot carry a derivative the model's input matrices use.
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
        Increasing output times, s; the solution starts at ``timepts[0]``.
    initial_state : array_like, shape (2n,), optional
        [q, q'] at ``timepts[0]``, SI (m or rad, and per s); default rest at q = 0.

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
    x = model.state_vector(initial_state)
    states = _modal_states(model, signals, times, x)
    if states is None:
        states = _expm_states(model, signals, times, x)
    q, qd = states[:, :n], states[:, n:]
    w = np.column_stack([s.derivative(0, times) for s in signals]) if m else np.zeros(
        (times.size, 0))
    return Response(times, q, qd, lazy_accelerations(model, signals, times, q, qd), w, model,
                    "exact")


def _modal_states(model, signals, times, x0) -> np.ndarray | None:
    """States by the modal closed form (superposed over inputs), or None if not applicable."""
    if model.n_inputs == 0:
        return None
    try:
        solver = modal_solver(model, model.input_names[0])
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
            solver = modal_solver(model, model.input_names[j])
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
