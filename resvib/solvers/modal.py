"""Closed-form modal solution for piecewise-polynomial inputs, batched over cases.

With x = [q, q'] and A = V diag(lambda) V^-1, every mode obeys
eta' = lambda eta + beta(t). On a piece where the forcing is a polynomial
beta(tau) = sum_k beta_k tau^k of the local time tau,

    eta(tau) = e^(lambda tau) eta(0) + sum_k beta_k k! tau^(k+1) phi_(k+1)(lambda tau),

with the phi-functions phi_k(z) = sum_i z^i/(i+k)! evaluated stably for small z
(:mod:`resvib.solvers.phi_functions`).
Everything is NumPy broadcasting over (cases, times, modes): a 1000-case sweep
with full histories, or 10^5 cases of metrics only, need no Python loop per case.

After the motion the input is constant, so the residual RMS over a window of
length T has the closed form sqrt(x~^T W x~ / T) with the finite-horizon Gramian
W = int_0^T e^(A^T tau) c^T c e^(A tau) d tau and x~ = x(t_m) - x_rest, evaluated in
modal coordinates (:func:`window_energy`).

Faster still, and what the solver does by default: on a piece the quasi-static
solution eta_p = sum_r p_r w^(r) (p_0 = -beta_0/lambda, p_r = (p_(r-1) - beta_r)/lambda)
follows the polynomial exactly, so eta = eta_p + e with a free decay e' = lambda e that
only jumps where a derivative of w jumps (by -sum_r p_r [w^(r)]). The deviation from
rest at the hold is then sum_k e^(lambda (t_h - s_k)) J_k (a few exponentials a case,
shared between cases where the break offsets repeat or step evenly,
:func:`~resvib.solvers.phi_functions.exp_table`),
and a history is eta_p plus one shared basis e^(lambda t) times a coefficient per piece.
This is the phi-function recursion written out, so it loses digits where the jumps are
large against the result (|lambda tau| << 1 with a large jump): every case is checked
(:data:`JUMP_LIMIT`) and such cases take the phi-function path above.

The window-energy kernel (:func:`window_kernel`) and the numbering of a real system's
modes with their conjugate pairs (:func:`conjugate_modes`) have their one home here; the
design engine (:mod:`resvib.design.engine`) builds on them. The two closed forms
(phi-functions and jumps) and the window energy share one eigensystem and must agree to
rounding: they live side by side. This room of the solver layer imports the model, the
signals and the phi-functions only.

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
from .phi_functions import EXP_RANGE, exp_table, phi, phis

__all__ = ["CONDITION_LIMIT", "JUMP_LIMIT", "ModalSolver", "conjugate_modes",
           "modal_decomposition", "modal_solver", "window_energy", "window_kernel"]

_MAX_ELEMENTS = 4_000_000  # complex numbers per chunk of (cases, times, modes)
#: Bytes of the advance terms of distinct segment durations kept while a batch's segments
#: are stepped (see ``ModalSolver._segments``); at least one set is always kept.
_KEPT_TERMS_BYTES = 32 << 20
_METRIC_CHUNK = 2048  # cases per block of the window-energy path (its arrays stay in cache)
_FACTORIALS = np.array([float(factorial(k)) for k in range(171)])  # 0! ... 170! (float max)

#: A case takes the phi-function path when, for some mode, the sum of the magnitudes of
#: its jumps exceeds this multiple of |free part| + |quasi-static part| at the start of
#: its last piece: the jump form would lose up to log10(JUMP_LIMIT) more digits there
#: than the phi-functions. Dimensionless.
JUMP_LIMIT = 32.0

#: Largest condition number of the state matrix's eigenvector matrix that the modal closed
#: forms accept (beyond it the modes are nearly defective and the closed form loses digits;
#: :func:`resvib.solvers.exact` then falls back to the matrix exponential). The thesis
#: models stay below 5e5. Dimensionless.
CONDITION_LIMIT = 1e8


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


def _energy(lam, vec, eta, rows, window) -> np.ndarray:
    kernel = window_kernel(lam, window)
    out = []
    for c in rows:
        g = eta * (c @ vec)
        out.append(np.einsum("bi,ij,bj->b", g.conj(), kernel, g, optimize=True).real)
    return np.maximum(np.array(out), 0.0)


def window_kernel(lam: np.ndarray, window: float) -> np.ndarray:
    """The window-energy kernel K_ij = int_0^T e^((conj(l_i) + l_j) t) dt = T phi_1((conj(l_i)
    + l_j) T), for one set of rates or a batch of them.

    The one home of the kernel: the window energy of a free decay sum_j g_j e^(l_j t) is
    g^H K g, in :func:`window_energy`, in :class:`ModalSolver`'s residual RMS, in the
    design engine's batched curves and in the quadratic form of its CasADi NLPs. It never
    forms e^(+l T), so it holds for undamped, well-damped and stiff models alike.

    Parameters
    ----------
    lam : ndarray of complex, shape (..., m)
        Rates l (eigenvalues), 1/s; leading axes are a batch.
    window : float
        T > 0, s.

    Returns
    -------
    ndarray of complex, shape (..., m, m)
        K, s.
    """
    return window * phi(1, (lam.conj()[..., :, None] + lam[..., None, :]) * window)


def conjugate_modes(lam: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The mode each eigenvalue of a real state matrix belongs to (conjugate pairs as one).

    The eigenvalues with Im >= 0 stand for the modes, numbered from 1 by |lambda| (ties in
    index order); the partner conj(lambda) of an oscillating one takes its number. The one
    home of the mode numbering of the closed forms (:class:`ModalSolver` keeps the
    representatives; the design engine numbers its modes by it).

    Parameters
    ----------
    lam : ndarray of complex, shape (s,)
        Eigenvalues of a real state matrix, 1/s.

    Returns
    -------
    numbers : ndarray of int, shape (s,)
        The 1-based mode of every eigenvalue.
    order : ndarray of int, shape (modes,)
        Index of each mode's eigenvalue with Im >= 0, mode 1 first.
    """
    upper = np.flatnonzero(lam.imag >= 0)
    order = upper[np.argsort(np.abs(lam[upper]), kind="stable")]
    numbers = np.zeros(lam.size, dtype=int)
    for number, k in enumerate(order, 1):
        numbers[k] = number
        if lam[k].imag > 0:
            numbers[np.argmin(np.abs(lam - lam[k].conj()))] = number
    return numbers, order


def modal_solver(model: LinearModel, input: str | Mapping[str, float] | None = None
                 ) -> ModalSolver:
    """The :class:`ModalSolver` of ``model`` and ``input``, built once and kept with the model.

    A LinearModel is immutable, so its eigensystem, quasi-static coefficients and window
    kernels are computed once for every sweep, move and history that drives it the same way.

    Parameters
    ----------
    model : LinearModel
    input : str or mapping of str to float, optional
        As for :class:`ModalSolver`.

    Returns
    -------
    ModalSolver

    Raises
    ------
    ResvibError
        As :class:`ModalSolver` does (no inputs, nearly defective modes).
    """
    drive = tuple(sorted((str(k), float(v)) for k, v in input.items())) \
        if isinstance(input, Mapping) else input
    key = ("modal_solver", drive)
    solver = model._cache.get(key)
    if solver is None:
        solver = model._cache[key] = ModalSolver(model, input)
    return solver


class ModalSolver:
    """Closed-form responses of one LinearModel to one driven input.

    Parameters
    ----------
    model : LinearModel
    input : str or mapping of str to float, optional
        The driven input (default: the first); other inputs are zero. A mapping
        {input: weight} drives several inputs by one signal, input j by weight_j times
        it (a robot's joints moved with one profile timing and their own travels).

    Notes
    -----
    The whole eigensystem is kept as ``full`` (eigenvalues, eigenvectors and their
    inverse) and its mode numbering as ``mode_numbers`` and ``mode_order``
    (:func:`conjugate_modes`); the closed forms run on one representative of each
    conjugate pair.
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
        self.mode_numbers, self.mode_order = conjugate_modes(lam)
        keep = np.zeros(lam.size, dtype=bool)
        keep[self.mode_order] = True
        weight = np.where(lam.imag > 0, 2.0, 1.0)[keep]
        self.a, self.lam = a, lam[keep]
        self.vec = vec[:, keep] * weight
        self.vec_inv = self.full[2][keep]
        # b(t) = G [w, w', w''] on the state; g[:, k] is the column of w^(k)
        g = np.zeros((2 * n, 3))
        for k, matrix in enumerate((model.B0, model.B1, model.B2)):
            g[n:, k] = np.linalg.solve(model.M, matrix @ mix)
        self.g = g
        self.modal_g = self.vec_inv @ g  # (2n, 3)
        self._pairs = self.lam.imag > 0  # kept modes that stand for a conjugate pair
        self._jumps_apply = bool(np.all(self.lam != 0))
        self._cached: dict = {}

    # ------------------------------------------------------------ phi-function path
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

    def _advance(self, eta, beta, tau, terms=None):
        """eta(tau) for start values eta (..., 2n) and piece forcing beta (..., K, 2n);
        ``terms`` are :meth:`_advance_terms` of this ``tau`` where already computed."""
        exp_z, powers, values = (self._advance_terms(beta.shape[-2], tau) if terms is None
                                 else terms)
        result = exp_z * eta
        for k, (power, value) in enumerate(zip(powers, values, strict=True)):
            result = result + (factorial(k) * beta[..., k, :]) * power * value
        return result

    def _advance_terms(self, order: int, tau):
        """e^(lambda tau), tau^(k+1) and phi_(k+1)(lambda tau), k < ``order``, of a
        duration ``tau`` (s): what :meth:`_advance` needs of it (shared by equal ones; the
        arithmetic of the sum stays as it was, bit for bit)."""
        tau = tau[..., None]
        z = self.lam * tau
        power, powers, values = tau, [], []
        for value in phis(order, z):
            powers.append(power)
            values.append(value)
            power = power * tau
        return np.exp(z), powers, values

    def _segments(self, batch: PiecewiseBatch, initial: np.ndarray, t0: float):
        """Segments [t0, b_0), [b_0, b_1), ..., [b_{P-1}, inf) of every case.

        Returns the segment origins (B, P + 1), the modal state at each origin
        (B, P + 1, 2n) and the modal forcing polynomial of each segment
        (B, P + 1, K, 2n); segment 0 holds the input at its ``before`` value.
        """
        shape = batch.coefficients.shape
        coefficients = np.zeros((shape[0], shape[1] + 1, shape[2]))
        coefficients[:, 0, 0] = batch.before  # segment 0 holds the input before the motion
        coefficients[:, 1:] = batch.coefficients
        forcing = self._modal_forcing(coefficients)
        origins = _origins(batch, t0)
        eta = np.broadcast_to(initial, (batch.size, self.lam.size)).astype(complex)
        starts = [eta]
        # the terms of the durations met, by exact value: a sampled move's spacings
        # k/rate - (k-1)/rate take a few values in the last bits (8,840 samples: 13)
        order = forcing.shape[-2]
        kept: dict[bytes, tuple] = {}
        room = max(1, _KEPT_TERMS_BYTES // (16 * eta.size * (2 * order + 1)))
        for p in range(origins.shape[1] - 1):
            duration = origins[:, p + 1] - origins[:, p]
            if np.any(duration):
                key = duration.tobytes()
                terms = kept.get(key)
                if terms is None:
                    if len(kept) >= room:
                        kept.clear()
                    terms = kept[key] = self._advance_terms(order, duration)
                eta = self._advance(eta, forcing[:, p], duration, terms)
            starts.append(eta)
        return origins, np.stack(starts, axis=1), forcing

    def _phi_states(self, batch, times, initial, t0):
        """States (B, N, 2n) on the phi-function path, in chunks of cases."""
        origins, starts, forcing = self._segments(batch, initial, t0)
        times = np.broadcast_to(times, (batch.size, times.shape[-1]))
        out = np.empty(times.shape + (self.vec.shape[0],))
        chunk = max(1, _MAX_ELEMENTS // max(1, times.shape[1] * self.lam.size))
        for lo in range(0, batch.size, chunk):
            sl = slice(lo, lo + chunk)
            out[sl] = self._states_chunk(origins[sl], starts[sl], forcing[sl], times[sl])
        return out

    def _states_chunk(self, origins, starts, forcing, times):
        # segment of every (case, time): the last origin <= t (origins are non-decreasing)
        index = (times[:, :, None] >= origins[:, None, :]).sum(axis=2) - 1
        index = np.clip(index, 0, origins.shape[1] - 1)
        rows = np.arange(times.shape[0])[:, None]
        eta = self._advance(starts[rows, index], forcing[rows, index],
                            times - origins[rows, index])
        return np.real(eta @ self.vec.T)

    def _initial(self, initial_state) -> np.ndarray:
        if initial_state is None:
            return np.zeros(self.lam.size, dtype=complex)
        return self.vec_inv @ self.model.state_vector(initial_state)

    # ------------------------------------------------------------ jump path
    def _quasi_static(self, orders: int) -> np.ndarray:
        """p_r of the quasi-static eta_p = sum_r p_r w^(r), shape (orders, m).

        p_0 = -beta_0/lambda and p_r = (p_(r-1) - beta_r)/lambda solve eta_p' = lambda
        eta_p + sum_r beta_r w^(r) on a piece whose polynomial has degree < ``orders``.
        """
        key = ("quasi", orders)
        if key not in self._cached:
            p = np.zeros((orders, self.lam.size), dtype=complex)
            previous = np.zeros(self.lam.size, dtype=complex)
            for r in range(orders):
                beta = self.modal_g[:, r] if r < 3 else 0.0
                previous = (previous - beta) / self.lam
                p[r] = previous
            self._cached[key] = p
        return self._cached[key]

    def _jump_constants(self, width: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """p (m, R), the real stack [-Re p; -Im p] (2m, R) and |p| (m, R), kept per width."""
        key = ("jump", width)
        kept = self._cached.get(key)
        if kept is None:
            p = self._quasi_static(width).T
            kept = self._cached[key] = (p, np.concatenate([-p.real, -p.imag]), np.abs(p))
        return kept

    def _free_decay(self, batch: PiecewiseBatch, initial: np.ndarray, t0: float):
        """The free part e of eta = eta_p + e at every segment origin, and the cases to redo.

        Returns the origins (P + 1, B) of the segments [t0, s_0), [s_0, s_1), ...,
        [s_(P-1), inf), e at each origin just after its jump (a list of P + 1 arrays
        (m, B): the modes along the first axis), eta_p at the last origin (m, B), and a
        mask (B,) of the cases whose jumps are too large against their result for this
        form (:data:`JUMP_LIMIT`).
        """
        width = batch.coefficients.shape[-1]
        cases = batch.size
        pieces = batch.breaks.shape[1] - 1
        origins = np.empty((pieces + 1, cases))
        origins[0] = float(t0)
        origins[1:] = batch.breaks[:, :-1].T
        m = self.lam.size
        if not self._jumps_apply:  # a zero eigenvalue has no quasi-static part
            free = [np.zeros((m, cases), dtype=complex)] * origins.shape[0]
            return origins, free, free[0], np.ones(cases, dtype=bool)
        p, stacked, modulus = self._jump_constants(width)
        durations = origins[1:] - origins[:-1]  # (P, B): piece k - 1 for k >= 1
        delta, last = _derivative_jumps(batch, durations[1:], _FACTORIALS[:width])
        # the jumps of e: J = -sum_r p_r [w^(r)], (m, P, B), one real product
        parts = stacked @ delta.reshape(width, -1)
        jumps = np.empty((m, pieces, cases), dtype=complex)
        jumps.real = parts[:m].reshape(m, pieces, -1)
        jumps.imag = parts[m:].reshape(m, pieces, -1)
        first = np.zeros((m, cases), dtype=complex)
        started = bool(initial.any())
        if started:
            first += initial[:, None] if initial.ndim == 1 else initial.T
        if batch.before.any():
            first -= p[:, :1] * batch.before
            started = True
        free = [first]
        moving = np.flatnonzero(durations.any(axis=1)).tolist()  # pieces of some length
        decay = exp_table(self.lam, durations[moving]) if moving else None  # (m, C, B)
        column = {k: i for i, k in enumerate(moving)}
        for k in range(pieces):
            if k in column:
                value = decay[:, column[k]] * free[k]
                value += jumps[:, k]
                free.append(value)
            else:  # a piece of zero length in every case: its jumps add
                free.append(free[k] + jumps[:, k])
        hold = not last[1:].any()  # the last piece is a constant in every case
        quasi_last = (p[:, :1] * last[0]) if hold else p @ last
        # sum_k |J_k| <= sum_r |p_r| (sum_k |[w^(r)]_k|), against |e| + |eta_p| at the end
        size = modulus @ np.abs(delta).sum(axis=1)
        if started:
            size += np.abs(first)
        held = modulus[:, :1] * np.abs(last[0]) if hold else np.abs(quasi_last)
        scale = np.abs(free[-1])
        scale += held
        scale *= JUMP_LIMIT
        redo = (size > scale).any(axis=0)
        return origins, free, quasi_last, redo

    def _end_deviation(self, batch: PiecewiseBatch, initial: np.ndarray, t0: float):
        """(eta - eta_p, eta_p) at the start of every case's last piece, modal (m, B) each."""
        _check_start(batch, t0)
        _, free, quasi_last, redo = self._free_decay(batch, initial, t0)
        deviation = free[-1]
        if redo.any():
            deviation = np.array(deviation)
            index = np.flatnonzero(redo)
            start = np.broadcast_to(initial, (batch.size, self.lam.size))[index]
            _, starts, _ = self._segments(_subset(batch, index), start, t0)
            deviation[:, index] = starts[:, -1].T - quasi_last[:, index]
        return deviation, quasi_last

    # ------------------------------------------------------------ results
    def outputs(self, batch: PiecewiseBatch, times: np.ndarray, rows: np.ndarray,
                initial_state=None, t0: float = 0.0, out: np.ndarray | None = None
                ) -> np.ndarray:
        """Outputs y = rows @ x of every case at the given times, shape (B, N, p).

        Only the requested outputs are formed. For one increasing time grid shared by
        the cases, y is the quasi-static part (a polynomial per piece) plus one shared
        basis e^(lambda t) times a coefficient per case and piece; cases that the jump
        form would not carry to rounding (:data:`JUMP_LIMIT`), and times given per case,
        take the phi-function path.

        Parameters
        ----------
        batch : PiecewiseBatch
            The input signal of every case.
        times : ndarray, shape (N,) or (B, N)
            Output times, s (>= t0).
        rows : ndarray, shape (p, 2n)
            Output rows on the state x = [q, q'] (SI: output units per unit of state).
        initial_state : array_like, shape (2n,), optional
            State [q, q'] at t0, SI (m or rad, and per s); default rest at zero.
        t0 : float
            Initial time, s.
        out : ndarray, shape (B, N, p), optional
            Where to write the outputs (SI: m, rad, or their rates), e.g. a view into
            a larger result (no copy).

        Returns
        -------
        ndarray, shape (B, N, p)
            The outputs of every case at every time, in their units (SI: m, rad, or
            their rates for rows on q'); ``out`` where given.
        """
        _check_start(batch, t0)
        rows = np.atleast_2d(np.asarray(rows, dtype=float))
        times = np.asarray(times, dtype=float)
        if np.any(times < t0 - 1e-12):
            raise ResvibError(f"times: must not be earlier than the initial time {t0}")
        initial = self._initial(initial_state)
        shared = times.ndim == 1 and bool(np.all(np.diff(times) >= 0))
        if out is None:
            out = np.empty((batch.size, times.shape[-1], rows.shape[0]))
        if not shared:
            out[:] = self._phi_states(batch, times, initial, t0) @ rows.T
            return out
        redo = self._jump_outputs(batch, times, rows, initial, t0, out)
        if np.any(redo):
            index = np.flatnonzero(redo)
            start = np.broadcast_to(initial, (batch.size, self.lam.size))[index]
            out[index] = self._phi_states(_subset(batch, index), times, start, t0) @ rows.T
        return out

    def _jump_outputs(self, batch, times, rows, initial, t0, out) -> np.ndarray:
        """Write the jump-form outputs into ``out``; return the mask of cases to redo."""
        origins, free, _, redo = self._free_decay(batch, initial, t0)
        if np.all(redo):
            return redo
        origins = origins.T  # (B, P + 1)
        free = np.stack(free).transpose(2, 0, 1)  # (B, P + 1, m)
        width = batch.coefficients.shape[-1]
        weights = rows @ self.vec  # (p, m): y = Re(weights eta)
        p = self._quasi_static(width)
        alpha = np.real(p @ weights.T)  # (R, p): y_p = sum_r alpha_r w^(r)
        # polynomial of y_p on every segment in its local time: Gamma_i = sum_r alpha_r
        # (i + r)!/i! a_(i + r), with segment 0 holding the value before the motion
        local = np.zeros((batch.size, origins.shape[1], width))
        local[:, 0, 0] = batch.before
        local[:, 1:] = batch.coefficients
        mixing = np.zeros((width, width, rows.shape[0]))
        for j in range(width):
            for i in range(j + 1):
                mixing[j, i] = factorial(j) / factorial(i) * alpha[j - i]
        gamma = np.einsum("bkj,jip->bkip", local, mixing)
        bounds = np.searchsorted(times, origins, side="left")
        bounds = np.concatenate([bounds, np.full((batch.size, 1), times.size)], axis=1)
        span = times[-1] - min(t0, times[0])
        separable = float(np.max(np.abs(self.lam.real))) * span < EXP_RANGE
        if separable:
            # e^(lambda (t - o)) e = [e^(lambda (t - t_ref))] [e^(-lambda (o - t_ref)) e]
            ref = times[0]
            basis = self._time_basis(times)
            shift = exp_table(-self.lam, np.minimum(origins.T, times[-1]) - ref)
            shift = shift.transpose(2, 1, 0)  # (B, K, m)
            coefficient = (shift * free)[:, :, None, :] * weights  # (B, K, p, m)
            coefficient = np.concatenate([coefficient.real, -coefficient.imag], axis=-1)
            coefficient = np.ascontiguousarray(np.swapaxes(coefficient, -1, -2))
        else:
            coefficient = free[:, :, :, None] * weights.T  # (B, K, m, p)
        segments = origins.shape[1]
        if separable and not np.any(gamma[:, -1, 1:]):
            # the last piece is a hold in every case: one product for all of them from the
            # earliest hold on; the loop below overwrites what precedes each case's hold
            first = int(bounds[:, -2].min())
            for r in range(rows.shape[0]):
                np.matmul(coefficient[:, -1, :, r], basis[first:].T, out=out[:, first:, r])
                out[:, first:, r] += gamma[:, -1, 0, r][:, None]
            segments -= 1
        single = rows.shape[0] == 1  # one output: 1-D slices throughout
        polynomial = np.any(gamma[:, :, 1:], axis=(2, 3)).tolist()
        starts, bounds = origins.tolist(), bounds.tolist()
        for b in np.flatnonzero(~redo).tolist():
            for k in range(segments):
                lo, hi = bounds[b][k], bounds[b][k + 1]
                if hi <= lo:
                    continue
                target = out[b, lo:hi, 0] if single else out[b, lo:hi]
                c, g = coefficient[b, k], gamma[b, k]
                if single:
                    c, g = c[:, 0], g[:, 0]
                if separable:
                    np.matmul(basis[lo:hi], c, out=target)
                else:
                    target[:] = np.real(np.exp(np.multiply.outer(times[lo:hi] - starts[b][k],
                                                                 self.lam)) @ c)
                if not polynomial[b][k]:
                    target += g[0]
                    continue
                tau = times[lo:hi] - starts[b][k]
                if not single:
                    tau = tau[:, None]
                value = g[-1] * tau
                for i in range(width - 2, 0, -1):
                    value += g[i]
                    value *= tau
                value += g[0]
                target += value
        return redo

    def _time_basis(self, times: np.ndarray) -> np.ndarray:
        """[Re, Im] of e^(lambda (t - t_0)) on a grid, (N, 2m); the last grid's is kept."""
        kept = self._cached.get("basis")
        if kept is None or kept[0].shape != times.shape or not np.array_equal(kept[0], times):
            table = exp_table(self.lam, times - times[0])
            kept = (times.copy(), np.ascontiguousarray(np.concatenate([table.real,
                                                                       table.imag]).T))
            self._cached["basis"] = kept
        return kept[1]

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
        return self.outputs(batch, times, np.eye(self.vec.shape[0]), initial_state, t0)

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
        deviation, quasi = self._end_deviation(batch, self._initial(initial_state), t0)
        return np.real(self.vec @ (deviation + quasi)).T

    def residual_rms(self, batch: PiecewiseBatch, window: float,
                     output_row: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Continuous-time RMS of (y - y_rest) and of y'' over the residual window.

        The window is [t_m, t_m + window] with t_m the start of each case's last
        piece, on which the input must be constant (the hold after the move). The
        deviation from rest there is the free part of the jump form (no state is formed),
        and its energy a quadratic form on its real and imaginary parts.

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
        if batch.coefficients[:, -1, 1:].any():
            raise ResvibError("the last piece of every profile must be a constant hold")
        if not self._jumps_apply:
            raise ResvibError("the state matrix has a zero eigenvalue: no rest to deviate from")
        window = check_positive("window", window)
        output_row = np.asarray(output_row, dtype=float)
        key = ("rms form", window, output_row.shape, output_row.tobytes())
        form = self._cached.get(key)
        if form is None:
            n = self.model.n_dof
            rows = np.vstack([np.concatenate([output_row, np.zeros(n)]),
                              output_row @ self.a[n:, :]])
            form = self._cached[key] = self._energy_form(window, rows)
        count = form.shape[0] // form.shape[1]  # the rows: displacement and acceleration
        energy = np.empty((count, batch.size))
        initial = self._initial(None)
        for lo in range(0, batch.size, _METRIC_CHUNK):
            index = slice(lo, lo + _METRIC_CHUNK)
            part = batch if batch.size <= _METRIC_CHUNK else _subset(batch, index)
            deviation, _ = self._end_deviation(part, initial, 0.0)
            parts = np.concatenate([deviation.real, deviation.imag])  # (2m, B)
            values = (form @ parts).reshape(count, parts.shape[0], -1)
            energy[:, index] = (values * parts).sum(axis=1)
        rms = np.sqrt(np.maximum(energy, 0.0) / window)
        return rms[0], rms[1]

    def _energy_form(self, window: float, rows: np.ndarray) -> np.ndarray:
        """Q (p 2m, 2m) with int_0^T (c_r e^(A t) x~)^2 dt = X^T Q_r X, X = [Re e; Im e].

        The kept modes stand for the whole eigensystem: a pair's partner carries the
        conjugate e, a real mode its real part, so eta = T X and Q_r = Re(T^H D_r^H K D_r T)
        with K the window kernel (:func:`window_kernel`) and D_r = diag(c_r V).
        """
        key = ("energy", window, rows.tobytes())
        if key in self._cached:
            return self._cached[key]
        pairs = np.flatnonzero(self._pairs)
        m = self.lam.size
        lam = np.concatenate([self.lam, self.lam[pairs].conj()])
        unit = self.vec / np.where(self._pairs, 2.0, 1.0)
        vec = np.concatenate([unit, unit[:, pairs].conj()], axis=1)
        t = np.zeros((lam.size, 2 * m), dtype=complex)
        t[np.arange(m), np.arange(m)] = 1.0
        t[pairs, m + pairs] = 1j
        t[m + np.arange(pairs.size), pairs] = 1.0
        t[m + np.arange(pairs.size), m + pairs] = -1j
        kernel = window_kernel(lam, window)
        forms = []
        for c in rows:
            g = c @ vec
            q = np.real(t.conj().T @ (g.conj()[:, None] * kernel * g[None, :]) @ t)
            forms.append(0.5 * (q + q.T))
        form = np.concatenate(forms, axis=0)
        self._cached[key] = form
        return form


def _modulus(z: np.ndarray) -> np.ndarray:
    """|Re z| + |Im z| of a complex array (..., m), real (..., m): within sqrt(2) of |z|."""
    parts = np.abs(np.ascontiguousarray(z).view(float))
    return parts[..., 0::2] + parts[..., 1::2]


def _origins(batch: PiecewiseBatch, t0: float) -> np.ndarray:
    """Segment origins t0, s_0, ..., s_(P-1) of every case, (B, P + 1), s."""
    return np.concatenate([np.full((batch.size, 1), float(t0)), batch.breaks[:, :-1]], axis=1)


def _check_start(batch: PiecewiseBatch, t0: float) -> None:
    if np.any(batch.breaks[:, 0] < t0 - 1e-12):
        raise ResvibError("the profiles must start at or after the initial time")


def _subset(batch: PiecewiseBatch, index) -> PiecewiseBatch:
    return PiecewiseBatch(batch.breaks[index], batch.coefficients[index], batch.before[index])


def _derivative_jumps(batch: PiecewiseBatch, tau: np.ndarray, fact: np.ndarray
                      ) -> tuple[np.ndarray, np.ndarray]:
    """[w^(r)] = w^(r)(s_k+) - w^(r)(s_k-) at every piece start s_k, shape (D + 1, P, B),
    and w^(r) at the start of the last piece, (D + 1, B); ``tau`` (P - 1, B) holds the
    lengths s_(k+1) - s_k of the pieces 0 .. P-2 (s)."""
    c = np.ascontiguousarray(np.transpose(batch.coefficients, (2, 1, 0)))  # (R, P, B)
    width = c.shape[0]
    delta = c * fact[:, None, None]
    last = delta[:, -1].copy()
    delta[0, 0] -= batch.before
    if c.shape[1] > 1:
        left = c[:, :-1]
        fl = fact.tolist()
        for r in range(width):  # w^(r) at the end of the previous piece, by Horner
            factor = fl[-1] / fl[width - 1 - r]
            value = left[-1] * factor if factor != 1.0 else left[-1]  # x * 1 is x
            for j in range(width - 2, r - 1, -1):
                value = value * tau  # a new array: ``left`` is never written
                factor = fl[j] / fl[j - r]
                value += left[j] * factor if factor != 1.0 else left[j]
            delta[r, 1:] -= value
    return delta, last
