"""Closed-form modal solution for piecewise-polynomial inputs, batched over cases.

With x = [q, q'] and A = V diag(lambda) V^-1, every mode obeys
eta' = lambda eta + beta(t). On a piece where the forcing is a polynomial
beta(tau) = sum_k beta_k tau^k of the local time tau,

    eta(tau) = e^(lambda tau) eta(0) + sum_k beta_k k! tau^(k+1) phi_(k+1)(lambda tau),

with the phi-functions phi_k(z) = sum_i z^i/(i+k)! evaluated stably for small z.
Everything is NumPy broadcasting over (cases, times, modes): a 1000-case sweep
with full histories, or 10^5 cases of metrics only, need no Python loop per case.

After the motion the input is constant, so the residual RMS over a window of
length T has the closed form sqrt(x~^T W x~ / T) with the finite-horizon Gramian
W = int_0^T e^(A^T tau) c^T c e^(A tau) d tau and x~ = x(t_m) - x_rest, evaluated in
modal coordinates (:func:`window_energy`).

This room of the solver layer imports the model and the signals only.

This engine needs a diagonalisable state matrix with a well-conditioned
eigenvector matrix (distinct modes, no rigid-body or critically damped mode);
:class:`ModalSolver` raises ResvibError otherwise, and :func:`resvib.solvers.exact`
then falls back to the augmented matrix exponential.
"""

from __future__ import annotations

from collections.abc import Mapping
from math import factorial

import numpy as np

from ..errors import ResvibError, check_positive
from ..model import LinearModel
from ..signals import PiecewiseBatch

__all__ = ["CONDITION_LIMIT", "ModalSolver", "modal_decomposition", "phi", "phis",
           "window_energy"]

_MAX_ELEMENTS = 4_000_000  # complex numbers per chunk of (cases, times, modes)

#: Largest condition number of the state matrix's eigenvector matrix that the modal closed
#: forms accept (beyond it the modes are nearly defective and the closed form loses digits;
#: :func:`resvib.solvers.exact` then falls back to the matrix exponential). The thesis
#: models stay below 5e5. Dimensionless.
CONDITION_LIMIT = 1e8


def phis(count: int, z: np.ndarray) -> list[np.ndarray]:
    """[phi_1(z), ..., phi_count(z)] with phi_k(z) = sum_{i>=0} z^i/(i+k)!, elementwise.

    For |z| >= 1 the recursion phi_k = (phi_{k-1} - 1/(k-1)!)/z from phi_0 = e^z is
    accurate; for |z| < 1 a Taylor series (24 terms) avoids its cancellation.

    Parameters
    ----------
    count : int
        The highest order.
    z : array_like
        Arguments (complex), dimensionless.

    Returns
    -------
    list of ndarray
        phi_1(z) ... phi_count(z), dimensionless, each of the shape of ``z``.
    """
    z = np.asarray(z, dtype=complex)
    small = np.abs(z) < 1.0
    safe = np.where(small, 1.0, z)
    value = np.exp(z)
    out = []
    for k in range(1, count + 1):
        value = (value - 1.0 / factorial(k - 1)) / safe
        out.append(value)
    if np.any(small):
        zs = z[small]
        for k in range(1, count + 1):
            total = np.full_like(zs, 1.0 / factorial(k + 24))
            for i in range(23, -1, -1):
                total = total * zs + 1.0 / factorial(k + i)
            out[k - 1] = out[k - 1].copy()
            out[k - 1][small] = total
    return out


def phi(k: int, z: np.ndarray) -> np.ndarray:
    """phi_k(z) = sum_{i>=0} z^i/(i+k)! (phi_0 = exp), elementwise, stable near z = 0.

    Parameters
    ----------
    k : int
        The order, >= 0.
    z : array_like
        Arguments (complex), dimensionless.

    Returns
    -------
    ndarray of complex
        phi_k(z), dimensionless.
    """
    if k == 0:
        return np.exp(np.asarray(z, dtype=complex))
    return phis(k, z)[k - 1]



def modal_decomposition(a: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Eigenvalues and eigenvectors of a state matrix, or raise if nearly defective.

    Parameters
    ----------
    a : ndarray, shape (s, s)
        State matrix, 1/s.

    Returns
    -------
    (lam, vec) : ndarray
        ``a = vec diag(lam) vec^-1``; lam in 1/s, vec in the state's units (SI).

    Raises
    ------
    ResvibError
        If the eigenvector matrix has a condition number above :data:`CONDITION_LIMIT`
        (repeated, defective or rigid-body modes).
    """
    lam, vec = np.linalg.eig(a)
    condition = np.linalg.cond(vec)
    if not np.isfinite(condition) or condition > CONDITION_LIMIT:
        raise ResvibError(
            f"state matrix eigenvectors have condition {condition:.3g} (limit "
            f"{CONDITION_LIMIT:.0e}): the modal closed form needs distinct, non-defective modes"
        )
    return lam, vec


def window_energy(a: np.ndarray, deviation: np.ndarray, rows: np.ndarray,
                  window: float) -> np.ndarray:
    """int_0^T (c e^(A t) x0)^2 dt for a batch of x0 and output rows c, in closed form.

    With A = V diag(lambda) V^-1 and g_j = (c v_j)(V^-1 x0)_j the integral is
    sum_ij conj(g_i) g_j T phi_1((conj(lambda_i) + lambda_j) T). It never forms
    e^(+lambda T), so it holds for undamped, well-damped and stiff models alike (a Van
    Loan block exponential overflows for the latter).

    Parameters
    ----------
    a : ndarray, shape (s, s)
        State matrix (diagonalisable), SI (1/s and 1/s^2 blocks).
    deviation : ndarray, shape (B, s)
        Initial states x0, SI.
    rows : ndarray, shape (p, s)
        Output rows c, SI (output units per unit of state).
    window : float
        T > 0, s.

    Returns
    -------
    ndarray, shape (p, B)
        The integrals (output units squared times s).
    """
    window = check_positive("window", window)
    lam, vec = modal_decomposition(a)
    eta = np.linalg.solve(vec, np.atleast_2d(deviation).T).T
    return _energy(lam, vec, eta, np.atleast_2d(rows), window)


def _energy(lam, vec, eta, rows, window, kernel=None) -> np.ndarray:
    if kernel is None:
        kernel = _window_kernel(lam, window)
    out = []
    for c in rows:
        g = eta * (c @ vec)
        out.append(np.einsum("bi,ij,bj->b", g.conj(), kernel, g, optimize=True).real)
    return np.maximum(np.array(out), 0.0)


def _window_kernel(lam: np.ndarray, window: float) -> np.ndarray:
    """K_ij = int_0^T e^((conj(l_i) + l_j) t) dt = T phi_1((conj(l_i) + l_j) T)."""
    return window * phi(1, (lam.conj()[:, None] + lam[None, :]) * window)


class ModalSolver:
    """Closed-form responses of one LinearModel to one driven input.

    Parameters
    ----------
    model : LinearModel
    input : str or mapping of str to float, optional
        The driven input (default: the first); other inputs are zero. A mapping
        {input: weight} drives several inputs by one signal, input j by weight_j times
        it (a robot's joints moved with one profile timing and their own travels).
    """

    def __init__(self, model: LinearModel, input: str | Mapping[str, float] | None = None
                 ) -> None:
        self.model = model
        if model.n_inputs == 0:
            raise ResvibError("the model has no inputs to drive")
        mix = np.zeros(model.n_inputs)
        if isinstance(input, Mapping):
            for name, weight in input.items():
                mix[model.input_index(name)] += float(weight)
        else:
            mix[0 if input is None else model.input_index(input)] = 1.0
        n = model.n_dof
        a = model.state_matrix()
        lam, vec = modal_decomposition(a)
        # A real system's modal states come in conjugate pairs: keep one of each
        # (weight 2) and every real eigenvalue (weight 1), so x = Re(V_kept eta_kept).
        self.full = (lam, vec, np.linalg.inv(vec))  # the whole eigensystem (window energies)
        keep = (lam.imag > 0) | (lam.imag == 0)
        weight = np.where(lam.imag > 0, 2.0, 1.0)[keep]
        self.a, self.lam = a, lam[keep]
        self.vec = vec[:, keep] * weight
        self.vec_inv = np.linalg.inv(vec)[keep]
        # b(t) = G [w, w', w''] on the state; g[:, k] is the column of w^(k)
        g = np.zeros((2 * n, 3))
        for k, matrix in enumerate((model.B0, model.B1, model.B2)):
            g[n:, k] = np.linalg.solve(model.M, matrix @ mix)
        self.g = g
        self.modal_g = self.vec_inv @ g  # (2n, 3)

    # ------------------------------------------------------------ forcing
    def _modal_forcing(self, coefficients: np.ndarray) -> np.ndarray:
        """Polynomial coefficients of beta on each piece: (B, P, K, 2n), K = D + 1.

        beta_k = sum_order (k+order)!/k! a_(k+order) V^-1 g_order, since the input
        enters as g0 w + g1 w' + g2 w'' and w = sum_j a_j tau^j.
        """
        width = coefficients.shape[-1]
        mixing = np.zeros((width, width, self.lam.size), dtype=complex)  # [j, k, mode]
        for k in range(width):
            for order in range(3):
                if k + order < width:
                    mixing[k + order, k] = factorial(k + order) / factorial(k) * \
                        self.modal_g[:, order]
        return np.einsum("bpj,jkm->bpkm", coefficients, mixing, optimize=True)

    def _advance(self, eta, beta, tau):
        """eta(tau) for start values eta (..., 2n) and piece forcing beta (..., K, 2n)."""
        tau = tau[..., None]
        z = self.lam * tau
        result = np.exp(z) * eta
        power = tau
        for k, value in enumerate(phis(beta.shape[-2], z)):
            result = result + (factorial(k) * beta[..., k, :]) * power * value
            power = power * tau
        return result

    def _segments(self, batch: PiecewiseBatch, initial: np.ndarray, t0: float):
        """Segments [t0, b_0), [b_0, b_1), ..., [b_{P-1}, inf) of every case.

        Returns the segment origins (B, P + 1), the modal state at each origin
        (B, P + 1, 2n) and the modal forcing polynomial of each segment
        (B, P + 1, K, 2n); segment 0 holds the input at its ``before`` value.
        """
        if np.any(batch.breaks[:, 0] < t0 - 1e-12):
            raise ResvibError("the profiles must start at or after the initial time")
        shape = batch.coefficients.shape
        coefficients = np.zeros((shape[0], shape[1] + 1, shape[2]))
        coefficients[:, 0, 0] = batch.before  # segment 0 holds the input before the motion
        coefficients[:, 1:] = batch.coefficients
        forcing = self._modal_forcing(coefficients)
        origins = np.concatenate([np.full((batch.size, 1), t0), batch.breaks[:, :-1]], axis=1)
        eta = np.broadcast_to(initial, (batch.size, self.lam.size)).astype(complex)
        starts = [eta]
        for p in range(origins.shape[1] - 1):
            duration = origins[:, p + 1] - origins[:, p]
            if np.any(duration):
                eta = self._advance(eta, forcing[:, p], duration)
            starts.append(eta)
        return origins, np.stack(starts, axis=1), forcing

    def _initial(self, initial_state) -> np.ndarray:
        if initial_state is None:
            return np.zeros(self.lam.size, dtype=complex)
        return self.vec_inv @ self.model.state_vector(initial_state)

    # ------------------------------------------------------------ results
    def states(self, batch: PiecewiseBatch, times: np.ndarray, initial_state=None,
               t0: float = 0.0) -> np.ndarray:
        """State x = [q, q'] of every case at the given times, shape (B, N, 2n).

        Parameters
        ----------
        batch : PiecewiseBatch
            The input signal of every case.
        times : ndarray, shape (N,) or (B, N)
            Output times, s (>= t0).
        initial_state : array_like, shape (2n,), optional
            State [q, q'] at t0, SI (m or rad, and per s); default rest at zero.
        t0 : float
            Initial time, s.

        Returns
        -------
        ndarray, shape (B, N, 2n)
            [q, q'] of every case at every time, SI.
        """
        origins, starts, forcing = self._segments(batch, self._initial(initial_state), t0)
        times = np.asarray(times, dtype=float)
        if np.any(times < t0 - 1e-12):
            raise ResvibError(f"times: must not be earlier than the initial time {t0}")
        shared = times.ndim == 1
        times = np.broadcast_to(times, (batch.size, times.shape[-1]))
        out = np.empty(times.shape + (self.vec.shape[0],))
        chunk = max(1, _MAX_ELEMENTS // max(1, times.shape[1] * self.lam.size))
        for lo in range(0, batch.size, chunk):
            sl = slice(lo, lo + chunk)
            if shared and self._hold_applies(forcing[sl], times[0, -1] - origins[sl, -1].min()):
                out[sl] = self._states_with_hold(origins[sl], starts[sl], forcing[sl], times[0])
            else:
                out[sl] = self._states_chunk(origins[sl], starts[sl], forcing[sl], times[sl])
        return out

    def _hold_applies(self, forcing, horizon: float) -> bool:
        """The last segment is a constant hold and e^(lambda t) separates without overflow."""
        return (not np.any(forcing[:, -1, 1:]) and bool(np.all(self.lam != 0))
                and float(np.max(-self.lam.real, initial=0.0)) * max(horizon, 0.0) < 500.0)

    def _states_with_hold(self, origins, starts, forcing, times):
        """General path before each case's hold, and the separable free decay after it.

        On the hold (constant forcing beta0 from t_h on) eta = eta_rest +
        e^(lambda (t - t_h)) (eta_h - eta_rest) with eta_rest = -beta0/lambda, so the
        states are one matrix product over the modes instead of phi-functions.
        """
        hold_start = origins[:, -1]
        first = int(np.searchsorted(times, hold_start.min(), side="left"))
        last = int(np.searchsorted(times, hold_start.max(), side="left"))
        out = np.empty((origins.shape[0], times.size, self.vec.shape[0]))
        if last > 0:
            early = np.broadcast_to(times[:last], (origins.shape[0], last))
            out[:, :last] = self._states_chunk(origins, starts, forcing, early)
        if first < times.size:
            late = times[first:]
            rest = -forcing[:, -1, 0, :] / self.lam  # (B, modes)
            shift = np.min(hold_start)
            amplitude = (starts[:, -1] - rest) * np.exp(-np.outer(hold_start - shift, self.lam))
            # x = Re(V eta): the rest part is constant, the decay separates in t and case
            decay = np.exp(np.outer(late - shift, self.lam))  # (N_late, modes)
            values = np.real(np.einsum("bj,tj,kj->btk", amplitude, decay, self.vec,
                                       optimize=True) + (rest @ self.vec.T)[:, None, :])
            in_hold = late[None, :] >= hold_start[:, None]
            out[:, first:] = np.where(in_hold[..., None], values, out[:, first:]
                                      if last > first else values)
        return out

    def _states_chunk(self, origins, starts, forcing, times):
        # segment of every (case, time): the last origin <= t (origins are non-decreasing)
        index = (times[:, :, None] >= origins[:, None, :]).sum(axis=2) - 1
        index = np.clip(index, 0, origins.shape[1] - 1)
        rows = np.arange(times.shape[0])[:, None]
        eta = self._advance(starts[rows, index], forcing[rows, index],
                            times - origins[rows, index])
        return np.real(eta @ self.vec.T)

    def rest_state(self, value: np.ndarray) -> np.ndarray:
        """Equilibrium state for a constant input value w, shape (B, 2n).

        Parameters
        ----------
        value : float or ndarray, shape (B,)
            The held input of each case, in the input's unit (m, rad or N).

        Returns
        -------
        ndarray, shape (B, 2n)
            [q, q'] at rest, SI (q' = 0).
        """
        value = np.atleast_1d(np.asarray(value, dtype=float))
        return -np.linalg.solve(self.a, np.outer(self.g[:, 0], value)).T

    def motion_end_state(self, batch: PiecewiseBatch, initial_state=None,
                         t0: float = 0.0) -> np.ndarray:
        """State at the start of every case's last piece (the end of the motion), (B, 2n).

        Parameters
        ----------
        batch : PiecewiseBatch
            The input signal of every case.
        initial_state : array_like, shape (2n,), optional
            State [q, q'] at t0, SI (m or rad, and per s); default rest at zero.
        t0 : float
            Initial time, s.

        Returns
        -------
        ndarray, shape (B, 2n)
            [q, q'] of every case, SI.
        """
        _, starts, _ = self._segments(batch, self._initial(initial_state), t0)
        return np.real(starts[:, -1] @ self.vec.T)

    def residual_rms(self, batch: PiecewiseBatch, window: float,
                     output_row: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Continuous-time RMS of (y - y_rest) and of y'' over the residual window.

        The window is [t_m, t_m + window] with t_m the start of each case's last
        piece, on which the input must be constant (the hold after the move).

        Parameters
        ----------
        batch : PiecewiseBatch
            Inputs of the cases, starting from rest at t = 0.
        window : float
            Residual window length t_res, s.
        output_row : ndarray, shape (n,)
            y = output_row @ q (dimensionless weights for a coordinate output).

        Returns
        -------
        (rms_displacement, rms_acceleration) : ndarrays of shape (B,)
            In the output's units and per s^2.
        """
        if np.any(batch.coefficients[:, -1, 1:]):
            raise ResvibError("the last piece of every profile must be a constant hold")
        n = self.model.n_dof
        deviation = self.motion_end_state(batch) - self.rest_state(batch.coefficients[:, -1, 0])
        rows = np.vstack([np.concatenate([output_row, np.zeros(n)]), output_row @ self.a[n:, :]])
        lam, vec, vec_inv = self.full
        cache = self.__dict__.setdefault("_kernels", {})
        if window not in cache:
            cache[window] = _window_kernel(lam, check_positive("window", window))
        energy = _energy(lam, vec, deviation @ vec_inv.T, rows, window, cache[window])
        rms = np.sqrt(energy / window)
        return rms[0], rms[1]
