"""Shared pieces of the time-stepping integrators: checks, operators, factors, accelerations.

* the option, grid and initial-state checks every integrator runs;
* sparse and banded forms of M, C and K (:func:`bandwidth`, :func:`as_csr`) and a
  symmetric positive definite factor computed once (:func:`factor_spd`: LAPACK banded
  Cholesky ``pbtrf``/``pbtrs`` in the natural or reverse Cuthill-McKee order, dense
  Cholesky, or LU);
* :func:`extended_product`, a sparse product in extended precision (``np.longdouble``):
  on a fine FE mesh the elastic force K q of a smooth displacement is the difference of
  terms ~1e10 times larger than itself, and its float64 rounding is the largest
  round-off of a Newmark history (see :mod:`resvib.solvers.newmark`);
* :class:`Accelerations`, q'' = M^-1 (u - C q' - K q) computed only when asked, sparse,
  from the coordinates, velocities and inputs of a response.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence

import numpy as np
import scipy.linalg
import scipy.linalg.lapack
import scipy.sparse

from ..errors import ResvibError
from ..model import LinearModel
from ..signals import InputSignal

__all__ = ["EXTENDED", "Accelerations", "SPDFactor", "as_csr", "bandwidth", "extended_product",
           "factor_spd", "input_samples", "model_csr"]

#: True where ``np.longdouble`` carries more digits than float64 (x86: 64-bit mantissa).
EXTENDED = bool(np.finfo(np.longdouble).eps < np.finfo(float).eps)
#: Relative tolerance on the spacing of a "uniform" grid (times the step), dimensionless.
_UNIFORM_RTOL = 1e-9
#: Samples per block when accelerations are computed for a whole response.
_BLOCK = 512


# ------------------------------------------------------------------------- checks
def check_options(method: str, options: Mapping[str, object], allowed: Sequence[str]) -> None:
    """Raise for an option of ``method`` that is not among ``allowed``."""
    unknown = sorted(set(options) - set(allowed))
    if unknown:
        takes = f"takes {', '.join(allowed)}" if allowed else "takes no options"
        raise ResvibError(f"method {method!r}: unknown option(s) {', '.join(unknown)}; it {takes}")


def uniform_grid(timepts) -> tuple[np.ndarray, float]:
    """The times as a float array and the step h (s); raise unless uniform and increasing."""
    try:
        times = np.asarray(timepts, dtype=float)
    except (TypeError, ValueError):
        raise ResvibError(f"timepts = {timepts!r}: must be an array of times") from None
    if times.ndim != 1 or times.size < 2:
        raise ResvibError(
            f"timepts has shape {times.shape}: must be a 1-D array of at least two times"
        )
    if not np.all(np.isfinite(times)):
        raise ResvibError("timepts: must be finite")
    h = float(times[1] - times[0])
    if not h > 0.0:
        raise ResvibError(f"timepts: step timepts[1] - timepts[0] = {h!r} must be positive")
    # rounding of t0 + k h is ~eps |t|; allow that plus a relative slack on h
    slack = _UNIFORM_RTOL * h + 8.0 * np.finfo(float).eps * float(np.max(np.abs(times)))
    deviation = float(np.max(np.abs(np.diff(times) - h)))
    if deviation > slack:
        raise ResvibError(
            f"timepts: must be a uniform grid (spacing deviates from the step {h!r} s "
            f"by up to {deviation:.3g} s); fixed-step methods need a constant step"
        )
    return times, h


def initial_state_of(model: LinearModel, initial_state) -> tuple[np.ndarray, np.ndarray]:
    """(q0, q'0) from ``[q, q']`` (default rest), checked by the model; SI."""
    x0 = model.state_vector(initial_state)
    return x0[: model.n_dof].copy(), x0[model.n_dof:].copy()


# ---------------------------------------------------------------------- operators
def as_csr(matrix) -> scipy.sparse.csr_matrix:
    """A dense or sparse matrix as CSR without explicit zeros.

    Parameters
    ----------
    matrix : ndarray or sparse matrix, shape (n, k)
        In any unit.

    Returns
    -------
    scipy.sparse.csr_matrix
        The same matrix, same units.
    """
    out = scipy.sparse.csr_matrix(matrix, dtype=float, copy=True)
    out.eliminate_zeros()
    out.sort_indices()
    return out


def model_csr(model: LinearModel) -> tuple[scipy.sparse.csr_matrix, ...]:
    """(M, C, K, L) of a model as CSR, cached on the model; L = [B0, B1, B2].

    Parameters
    ----------
    model : LinearModel
        Dense or sparse (SI units).

    Returns
    -------
    tuple of scipy.sparse.csr_matrix
        M (kg), C (N s/m), K (N/m) and the load map L, shape (n, 3m), with
        u = L [w; w'; w''] (SI).
    """
    key = "_csr"
    if key not in model._cache:
        loads = np.hstack([np.asarray(model.B0), np.asarray(model.B1), np.asarray(model.B2)])
        structure = model._cache.get("sparse_mck", (model.M, model.C, model.K))
        model._cache[key] = tuple(as_csr(m) for m in (*structure, loads))
    return model._cache[key]


def input_samples(signals: list[InputSignal], times: np.ndarray) -> np.ndarray:
    """[w, w', w''] of every input at every time, shape (N, 3m), the columns of L.

    Parameters
    ----------
    signals : list of InputSignal
        One per model input (units of each input).
    times : ndarray, shape (N,)
        s.

    Returns
    -------
    ndarray, shape (N, 3m)
        w (input units), w' (per s) and w'' (per s^2), input by input within each order.
    """
    columns = [signal.derivative(order, times) for order in range(3) for signal in signals]
    if not columns:
        return np.zeros((times.size, 0))
    return np.ascontiguousarray(np.column_stack(columns), dtype=float)


def bandwidth(*matrices) -> int:
    """Largest |i - j| of a non-zero entry of any of the square matrices (dense or sparse).

    Parameters
    ----------
    *matrices : ndarray or sparse matrix, shape (n, n)
        In any unit.

    Returns
    -------
    int
    """
    widest = 0
    for matrix in matrices:
        if scipy.sparse.issparse(matrix):
            coo = scipy.sparse.coo_matrix(matrix)
            keep = coo.data != 0.0
            rows, cols = coo.row[keep], coo.col[keep]
        else:
            rows, cols = np.nonzero(np.asarray(matrix))
        if rows.size:
            widest = max(widest, int(np.max(np.abs(rows.astype(np.int64) - cols))))
    return widest


def _upper_band(matrix: scipy.sparse.csr_matrix, width: int, dtype=float) -> np.ndarray:
    """LAPACK upper banded storage: band[width + i - j, j] = A[i, j] for i <= j."""
    n = matrix.shape[0]
    band = np.zeros((width + 1, n), dtype=dtype)
    for k in range(width + 1):
        band[width - k, k:] = matrix.diagonal(k)
    return band


def extended_product(matrix: scipy.sparse.csr_matrix, x: np.ndarray) -> np.ndarray:
    """matrix @ x accumulated in ``np.longdouble``, returned as float64.

    Parameters
    ----------
    matrix : scipy.sparse.csr_matrix, shape (n, k)
        In any unit; pass one already cast with ``astype(np.longdouble)`` to save the
        cast on every call.
    x : ndarray, shape (k,) or (k, m)
        In any unit.

    Returns
    -------
    ndarray, shape (n,) or (n, m)
        The product, in the units of matrix times x. Where ``np.longdouble`` is
        float64 (:data:`EXTENDED` false) this is the ordinary product.
    """
    if matrix.dtype != np.longdouble:
        matrix = matrix.astype(np.longdouble)
    return np.asarray(matrix @ np.asarray(x, dtype=np.longdouble), dtype=float)


# ------------------------------------------------------------------------ factors
class SPDFactor:
    """x = A^-1 b for a symmetric matrix A factored once (see :func:`factor_spd`).

    Parameters
    ----------
    kind : {"banded", "dense", "lu", "splu"}
        The factorisation.
    data : object
        Its factors (LAPACK upper banded Cholesky R, a ``cho_factor`` pair, an
        ``lu_factor`` pair, or a SuperLU object).
    perm : ndarray of int or None
        The symmetric permutation of a banded factor: it factors A[perm][:, perm].
    """

    def __init__(self, kind: str, data, perm: np.ndarray | None = None) -> None:
        self.kind, self.data, self.perm = kind, data, perm
        self.inverse_perm = None if perm is None else np.argsort(perm)

    @property
    def width(self) -> int:
        """Half bandwidth of a banded factor (0 for the other kinds)."""
        return self.data.shape[0] - 1 if self.kind == "banded" else 0

    def solve_banded_inplace(self, b: np.ndarray) -> np.ndarray:
        """Overwrite a contiguous 1-D b (in the factor's order) with the solution.

        Parameters
        ----------
        b : ndarray, shape (n,)
            Right-hand side in the units of A x, permuted like the factor.

        Returns
        -------
        ndarray, shape (n,)
            ``b`` itself, now holding x (units of x).
        """
        _, info = scipy.linalg.lapack.dpbtrs(self.data, b, overwrite_b=1)
        if info != 0:  # pragma: no cover - LAPACK argument error
            raise ResvibError(f"banded Cholesky solve failed (info {info})")
        return b

    def __call__(self, b: np.ndarray) -> np.ndarray:
        """x = A^-1 b for b of shape (n,) or (n, k).

        Parameters
        ----------
        b : ndarray, shape (n,) or (n, k)
            Right-hand side, in the units of A x.

        Returns
        -------
        ndarray
            x, same shape, in the units of b divided by those of A.
        """
        b = np.asarray(b, dtype=float)
        if self.kind == "banded":
            rhs = b if self.perm is None else b[self.perm]
            x = scipy.linalg.cho_solve_banded((self.data, False), rhs, check_finite=False)
            return x if self.perm is None else x[self.inverse_perm]
        if self.kind == "dense":
            return scipy.linalg.cho_solve(self.data, b, check_finite=False)
        if self.kind == "lu":
            return scipy.linalg.lu_solve(self.data, b, check_finite=False)
        return self.data.solve(b)


def factor_spd(matrix) -> SPDFactor:
    """Factor a symmetric (positive definite) matrix once; the result solves.

    Banded Cholesky (LAPACK ``pbtrf``) when the bandwidth is small against the size, in
    the natural order or, if that is wide, in reverse Cuthill-McKee order; otherwise
    dense Cholesky for a dense matrix and sparse LU (SuperLU) for a sparse one; LU if
    the matrix is not positive definite.

    Parameters
    ----------
    matrix : ndarray or sparse matrix, shape (n, n)
        Symmetric, in any unit.

    Returns
    -------
    SPDFactor
        Callable: b -> matrix^-1 b.
    """
    n = matrix.shape[0]
    sparse = scipy.sparse.issparse(matrix)
    csr = as_csr(matrix) if (sparse or n >= 64) else None
    width = bandwidth(csr if csr is not None else matrix)
    perm = None
    if 4 * (width + 1) > n and csr is not None and n >= 64:
        from scipy.sparse.csgraph import reverse_cuthill_mckee

        order = np.asarray(reverse_cuthill_mckee(csr, symmetric_mode=True), dtype=np.int64)
        permuted = csr[order][:, order]
        narrow = bandwidth(permuted)
        if 4 * (narrow + 1) <= n:
            perm, csr, width = order, permuted, narrow
    if 4 * (width + 1) <= n and n >= 4:
        band = _upper_band(csr if csr is not None else as_csr(matrix), width)
        factor, info = scipy.linalg.lapack.dpbtrf(band)
        if info == 0:
            return SPDFactor("banded", factor, perm)
    if sparse:
        from scipy.sparse.linalg import splu

        return SPDFactor("splu", splu(as_csr(matrix).tocsc()))
    dense = np.asarray(matrix, dtype=float)
    try:
        return SPDFactor("dense", scipy.linalg.cho_factor(dense))
    except np.linalg.LinAlgError:
        return SPDFactor("lu", scipy.linalg.lu_factor(dense))


# ------------------------------------------------------------------ accelerations
class Accelerations:
    """q'' = M^-1 (u - C q' - K q) of a response, computed when asked.

    Parameters
    ----------
    model : LinearModel
        The simulated model (SI units).
    signals : list of InputSignal
        Its input signals (units of each input).
    times : ndarray, shape (N,)
        Sample times, s.
    q, qd : ndarray, shape (N, n)
        Coordinates and velocities at the samples, SI.

    Notes
    -----
    K q and C q' are accumulated in extended precision (:func:`extended_product`), in
    blocks of samples, and M is solved with its banded Cholesky factor: no dense
    product or solve over all samples. :meth:`along` gives one output's acceleration
    c^T q'' = z^T u - (C z)^T q' - (K z)^T q with z = M^-1 c (one solve) without
    forming q'' at all.
    """

    def __init__(self, model: LinearModel, signals: list[InputSignal], times: np.ndarray,
                 q: np.ndarray, qd: np.ndarray) -> None:
        self.model, self.signals, self.times, self.q, self.qd = model, signals, times, q, qd

    def _operators(self):
        m = self.model
        key = "_acceleration_operators"
        if key not in m._cache:
            mass, damping, stiffness, _ = model_csr(m)
            m._cache[key] = (factor_spd(mass if (m.is_sparse or m.n_dof >= 64) else m.M),
                             stiffness.astype(np.longdouble),
                             damping.astype(np.longdouble) if damping.nnz else None)
        return m._cache[key]

    def __call__(self) -> np.ndarray:
        """q'' at every sample, shape (N, n), SI (m/s^2 or rad/s^2).

        Returns
        -------
        ndarray, shape (N, n)
            The accelerations, SI.
        """
        solve, stiffness, damping = self._operators()
        loads = model_csr(self.model)[3]
        out = np.empty_like(self.q)
        for start in range(0, self.times.size, _BLOCK):
            block = slice(start, start + _BLOCK)
            samples = input_samples(self.signals, self.times[block])
            load = (loads @ samples.T).astype(np.longdouble)
            load -= stiffness @ self.q[block].T.astype(np.longdouble)
            if damping is not None:
                load -= damping @ self.qd[block].T.astype(np.longdouble)
            out[block] = solve(np.asarray(load, dtype=float)).T
        return out

    def along(self, row: np.ndarray) -> np.ndarray:
        """The acceleration of one output y = row . q at every sample, shape (N,).

        Parameters
        ----------
        row : ndarray, shape (n,)
            The output's weights on the coordinates (dimensionless for coordinate
            outputs).

        Returns
        -------
        ndarray, shape (N,)
            y'' in the output's unit per s^2.
        """
        solve, stiffness, damping = self._operators()
        m = self.model
        z = solve(np.asarray(row, dtype=float))
        total = np.zeros(self.times.size, dtype=np.longdouble)
        for order, matrix in enumerate((m.B0, m.B1, m.B2)):
            weights = np.asarray(matrix).T @ z
            for j, signal in enumerate(self.signals):
                if weights[j] != 0.0:
                    total += np.longdouble(weights[j]) * signal.derivative(order, self.times)
        kz = stiffness @ z.astype(np.longdouble)
        cz = None if damping is None else damping @ z.astype(np.longdouble)
        for start in range(0, self.times.size, _BLOCK):
            block = slice(start, start + _BLOCK)
            total[block] -= self.q[block].astype(np.longdouble) @ kz
            if cz is not None:
                total[block] -= self.qd[block].astype(np.longdouble) @ cz
        return np.asarray(total, dtype=float)


def lazy_accelerations(model: LinearModel, signals: list[InputSignal], times: np.ndarray,
                       q: np.ndarray, qd: np.ndarray) -> Callable[[], np.ndarray]:
    """The :class:`Accelerations` of a response (for ``Response(qdd=...)``)."""
    return Accelerations(model, signals, times, q, qd)
