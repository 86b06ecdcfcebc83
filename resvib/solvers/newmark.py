"""Newmark's method on a LinearModel, in incremental form, at the speed of its banded solve.

The scheme (thesis eq. 2.36-2.38, with the velocity update of eq. 2.37 corrected to
q'_{n+1} = q'_n + a6 q''_n + a7 q''_{n+1}; alpha = (1 + gamma)^2/4, delta = 1/2 + gamma)
is written for the displacement increment dq = q_{n+1} - q_n, as OpenSees does:

    (a0 M + a1 C + K) dq = u_{n+1} - K q_n + M w_n + C w'_n,
    w_n = a2 q'_n + a3 q''_n,  w'_n = a4 q'_n + a5 q''_n,                    (N1)
    q_{n+1} = q_n + dq,  q''_{n+1} = a0 dq - w_n,  q'_{n+1} = q'_n + a6 q''_n + a7 q''_{n+1}.

It is the same recursion as the total form (a0 M + a1 C + K) q_{n+1} = u_{n+1} +
M (a0 q_n + a2 q'_n + a3 q''_n) + C (a1 q_n + a4 q'_n + a5 q''_n), q''_{n+1} =
a0 (q_{n+1} - q_n) - ..., but that form recovers the acceleration from the difference of
two displacements multiplied by a0 = 1/(alpha h^2) (4e8 at h = 0.1 ms): on a fine beam mesh
(axial far stiffer than bending) its tip history drifted 8.9e-4 from the same scheme in
extended precision over 10,000 steps; (N1) needs no such difference.

Two round-off sources remain on such a mesh, both removed here at no extra product per
step (measured on a 1000-element cantilever, 3,000 DOF, 10,000 steps):

* the **factored matrix** is not a0 M + a1 C + K but R^T R = a0 M + a1 C + K + E, E the
  rounding of the sum and of the Cholesky factorisation; E dq acts as a spurious damping
  force every step (1.4e-6 drift). E is computed once in extended precision. Since
  dq = (w_n + q''_{n+1})/a0 exactly and |q''| << |w| ~ 4 |q'|/h for the low modes, E dq is
  E w_n / a0 to within h omega / 4, and the right-hand side of (N1) becomes

      u_{n+1} - f_n + (M + E/a0) w_n + C w'_n,                                  (N2)

  the defect riding on the mass product (the same sparsity, kept on the pattern of
  a0 M + a1 C + K);
* the **elastic force** K q_n of a smooth displacement is a difference of terms ~1e10
  times larger than itself; its float64 rounding is a fresh random force every step
  (1.7e-7). The force f_n = K q_n is carried with the state, f_{n+1} = f_n + K dq (the
  increment is small, so is its rounding), and re-evaluated in extended precision every
  :data:`ANCHOR_STEPS` steps.

Together: 9e-9 from the same scheme in extended precision (5e-12 at 300 DOF; both
corrections are zero in exact arithmetic, so the recursion is algebraically Newmark's).
Where ``np.longdouble`` is float64 (some platforms) neither correction can be computed
and the step is plain (N1).

Each step is then one sparse product into the right-hand side, one LAPACK banded
Cholesky solve (``dpbtrs``, in place), one sparse product for the force and one small
matrix product that advances every state row at once. Accelerations are not stored:
the response computes them on request (:class:`~resvib.solvers.common.Accelerations`).
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import scipy.linalg.lapack
import scipy.sparse

from ..errors import ResvibError, check_finite, check_positive
from ..model import LinearModel
from ..response import Response
from ..signals import input_signals
from .common import (
    EXTENDED,
    check_options,
    extended_product,
    factor_spd,
    initial_state_of,
    input_samples,
    lazy_accelerations,
    model_csr,
    uniform_grid,
)

try:  # y += A x for CSR A without a temporary (the public A @ x allocates and checks)
    from scipy.sparse._sparsetools import csr_matvec as _csr_matvec
except ImportError:  # pragma: no cover - a SciPy without the private kernel
    _csr_matvec = None

__all__ = ["ANCHOR_STEPS", "newmark", "newmark_coefficients", "newmark_update"]

#: Steps between evaluations of the carried elastic force K q in extended precision (a
#: power of two).
ANCHOR_STEPS = 16


def newmark_coefficients(h: float, gamma: float = 0.0) -> tuple[float, ...]:
    """Newmark constants a0 ... a7 of eq. 2.38 for step h (s) and decay factor gamma.

    Parameters
    ----------
    h : float
        Time step, s, > 0.
    gamma : float, optional
        Amplitude decay factor (dimensionless), >= 0; alpha = (1 + gamma)^2/4,
        delta = 1/2 + gamma.

    Returns
    -------
    tuple of 8 float
        a0 (1/s^2), a1 (1/s), a2 (1/s), a3 (-), a4 (-), a5 (s), a6 (s), a7 (s).

    Raises
    ------
    ResvibError
        If h is not positive or gamma is negative or not finite.
    """
    h = check_positive("dt", h)
    gamma = check_finite("gamma", gamma)
    if gamma < 0.0:
        raise ResvibError(
            f"gamma = {gamma!r}: must be >= 0; Newmark with delta = 1/2 + gamma and "
            "alpha = (1 + gamma)^2/4 is unconditionally stable only if delta >= 1/2 and "
            "alpha >= (delta + 1/2)^2/4, i.e. gamma >= 0 (gamma < 0 grows the amplitude)"
        )
    alpha = 0.25 * (1.0 + gamma) ** 2
    delta = 0.5 + gamma
    return (
        1.0 / (alpha * h * h),
        delta / (alpha * h),
        1.0 / (alpha * h),
        1.0 / (2.0 * alpha) - 1.0,
        delta / alpha - 1.0,
        0.5 * h * (delta / alpha - 2.0),
        h * (1.0 - delta),
        delta * h,
    )


def newmark_update(coefficients, solve, mass, damping, q, qd, qdd, u, *, stiffness=None):
    """One Newmark step (eq. 2.36-2.38, eq. 2.37 corrected): (q, q', q'') at t_{n+1}.

    Parameters
    ----------
    coefficients : tuple of 8 float
        a0 ... a7 from :func:`newmark_coefficients` (SI: powers of s).
    solve : callable
        b -> (a0 M + a1 C + K)^-1 b (e.g. from :func:`~resvib.solvers.common.factor_spd`).
    mass, damping : matrix-like or None
        Operators for the products M x and C x; ``damping = None`` for C = 0.
    q, qd, qdd : ndarray
        State at t_n, shape (n,) or (n, k) for k columns at once; SI (m or rad, per s
        and per s^2).
    u : ndarray
        Load u(t_{n+1}), same shape; SI (N or N m).
    stiffness : matrix-like, optional
        Operator for K x. With it the step is the incremental form (N1) of the module
        notes (solve for dq = q_{n+1} - q_n, well conditioned); without it the total
        form, which loses digits when a0 M dominates K (small steps, stiff meshes).

    Returns
    -------
    q, qd, qdd : ndarray
        The state at t_{n+1}, SI.
    """
    a0, a1, a2, a3, a4, a5, a6, a7 = coefficients
    if stiffness is None:
        rhs = u + mass @ (a0 * q + a2 * qd + a3 * qdd)
        if damping is not None:
            rhs = rhs + damping @ (a1 * q + a4 * qd + a5 * qdd)
        q_next = solve(rhs)
        qdd_next = a0 * (q_next - q) - a2 * qd - a3 * qdd
        return q_next, qd + a6 * qdd + a7 * qdd_next, qdd_next
    w = a2 * qd + a3 * qdd
    rhs = u - stiffness @ q + mass @ w
    if damping is not None:
        rhs = rhs + damping @ (a4 * qd + a5 * qdd)
    dq = solve(rhs)
    qdd_next = a0 * dq - w
    return q + dq, qd + a6 * qdd + a7 * qdd_next, qdd_next


# ---------------------------------------------------------------- the recursion
class _Recursion:
    """The recursion (N1) on one model and step, its operators built once."""

    def __init__(self, model: LinearModel, coefficients: tuple[float, ...]) -> None:
        a0, a1, a2, a3, a4, a5, a6, a7 = coefficients
        self.coefficients = coefficients
        n = model.n_dof
        mass, damping, stiffness, loads = model_csr(model)
        self.damped = damping.nnz > 0
        effective = (a0 * mass + a1 * damping + stiffness).tocsr()
        small = not model.is_sparse and n < 64
        self.factor = factor_spd(effective.toarray() if small else effective)
        banded = self.factor.kind == "banded"
        # small dense models: dense products (faster than sparse at a few DOFs)
        sparse = banded or not small
        self.perm = self.factor.perm
        if self.perm is not None:
            mass, damping, stiffness = (m[self.perm][:, self.perm].tocsr()
                                        for m in (mass, damping, stiffness))
            loads = loads[self.perm].tocsr()
        # the two corrections of the module notes need extended precision and R
        self.corrected = banded and EXTENDED
        self.mass_solve = factor_spd(mass if sparse else mass.toarray())
        self.stiffness_extended = stiffness.astype(np.longdouble) if EXTENDED else None
        rhs_mass = mass
        if self.corrected:
            exact = (a0 * mass.astype(np.longdouble) + a1 * damping.astype(np.longdouble)
                     + stiffness.astype(np.longdouble)).tocsr()
            # E dq = E (w_n + q''_{n+1}) / a0 exactly; with E w_n / a0 (the low modes have
            # |q''| << |w| ~ 4 |q'| / h) the defect rides on the mass product (N2)
            rhs_mass = (mass + self._defect(exact) / a0).tocsr()
        blocks = [rhs_mass] + ([damping] if self.damped else [])
        if sparse:
            self.rhs_operator = scipy.sparse.hstack(blocks, format="csr")
            self.rhs_operator.sort_indices()
            self.stiffness, self.loads = stiffness, loads
        else:
            self.rhs_operator = np.hstack([b.toarray() for b in blocks])
            self.stiffness, self.loads = stiffness.toarray(), loads.toarray()
        # row layout of the state block: the right-hand side rows first (contiguous)
        names = ["w"] + (["wc"] if self.damped else [])
        self.n_rhs = len(names)
        names += ["q", "v", "a", "r"]
        self.rows = {name: i for i, name in enumerate(names)}
        self.advance = self._advance_matrix()

    def _defect(self, effective: scipy.sparse.csr_matrix) -> scipy.sparse.csr_matrix:
        """E = R^T R - (a0 M + a1 C + K), computed in extended precision, as CSR."""
        factor = self.factor.data
        width, n = factor.shape[0] - 1, factor.shape[1]
        r = factor.astype(np.longdouble)  # r[width + k - j, j] = R[k, j] for k <= j
        diagonals = []
        for d in range(width + 1):
            values = np.zeros(n - d, dtype=np.longdouble)
            for s in range(width - d + 1):
                # (R^T R)[i, i + d] = sum over k = i - s >= 0 of R[k, i] R[k, i + d]
                values[s:] += r[width - s, s: n - d] * r[width - s - d, s + d:]
            values -= effective.diagonal(d)
            diagonals.append(np.asarray(values, dtype=float))
        offsets = list(range(width + 1)) + [-d for d in range(1, width + 1)]
        defect = scipy.sparse.diags(diagonals + diagonals[1:], offsets, format="csr")
        # kept on the pattern of a0 M + a1 C + K only: the fill-in entries of R^T R are as
        # small and cost as many products again (3,000-DOF beam: 1.20e-8 instead of
        # 1.16e-8 from the extended-precision history)
        pattern = effective.astype(float)
        pattern.data[:] = 1.0
        return defect.multiply(pattern).tocsr()

    def _advance_matrix(self) -> np.ndarray:
        """P with [state rows at n+1] = P @ [state rows at n, dq] (every row but r)."""
        a0, _, a2, a3, a4, a5, a6, a7 = self.coefficients
        rows, size = self.rows, len(self.rows)

        def unit(name):
            e = np.zeros(size)
            e[rows[name]] = 1.0
            return e

        acc = a0 * unit("r") - unit("w")                        # q''_{n+1} = a0 dq - w_n
        vel = unit("v") + a6 * unit("a") + a7 * acc             # eq. 2.37 corrected
        new = {"q": unit("q") + unit("r"), "v": vel, "a": acc, "w": a2 * vel + a3 * acc,
               "wc": a4 * vel + a5 * acc}
        out = np.zeros((size - 1, size))
        for name, index in rows.items():
            if name != "r":
                out[index] = new[name]
        return out

    def run(self, samples: np.ndarray, q0: np.ndarray, qd0: np.ndarray, q_out: np.ndarray,
            qd_out: np.ndarray) -> None:
        """Step from (q0, q'0), writing q and q' at every sample (SI).

        ``samples`` are [w, w', w''] at every sample (:func:`input_samples`); the load
        u(t_k) = L samples[k] is formed sparse inside the step.
        """
        a0, a1, a2, a3, a4, a5, a6, a7 = self.coefficients
        perm, rows, n = self.perm, self.rows, q0.size
        inverse = self.factor.inverse_perm
        if perm is not None:
            q0, qd0 = q0[perm], qd0[perm]
        block = np.zeros((len(rows), n))
        spare = np.zeros_like(block)
        i_q, i_v, i_a, i_r = rows["q"], rows["v"], rows["a"], rows["r"]
        force = (extended_product(self.stiffness_extended, q0) if EXTENDED
                 else self.stiffness @ q0)
        acc0 = self.loads @ samples[0] - force
        if self.damped:
            acc0 = acc0 - self.rhs_operator[:, n: 2 * n] @ qd0
        block[i_q], block[i_v], block[i_a] = q0, qd0, self.mass_solve(acc0)
        block[rows["w"]] = a2 * qd0 + a3 * block[i_a]
        if self.damped:
            block[rows["wc"]] = a4 * qd0 + a5 * block[i_a]
        q_out[0], qd_out[0] = (q0, qd0) if perm is None else (q0[inverse], qd0[inverse])

        stiffness, advance = self.stiffness, self.advance
        corrected = self.corrected
        solve = self.factor
        extended = self.stiffness_extended
        rhs_product = _product(self.rhs_operator)
        force_product = _product(stiffness)
        load_product = _product(self.loads)
        banded_factor = self.factor.data if self.factor.kind == "banded" else None
        pbtrs = scipy.linalg.lapack.dpbtrs
        # views of the two state blocks, which take turns
        views = []
        for this, other in ((block, spare), (spare, block)):
            views.append((this, this[i_r], this[: self.n_rhs].reshape(-1), other[:i_r],
                          other[i_q], other[i_v]))
        mask = ANCHOR_STEPS - 1
        turn = 0
        for k in range(1, samples.shape[0]):
            this, r, rhs_rows, target, q_next, v_next = views[turn]
            if not corrected:  # the elastic force afresh every step
                force = stiffness @ this[i_q]
            np.negative(force, out=r)
            load_product(samples[k], r)        # r = u_{n+1} - f_n
            rhs_product(rhs_rows, r)           # r += (M + E/a0) w + C w'
            if banded_factor is not None:
                pbtrs(banded_factor, r, overwrite_b=1)
            else:
                r[:] = solve(r)
            if corrected:
                force_product(r, force)        # f_{n+1} = f_n + K dq
            np.matmul(advance, this, out=target)
            turn ^= 1
            if corrected and not k & mask:
                force = extended_product(extended, q_next)
            if perm is None:
                q_out[k], qd_out[k] = q_next, v_next
            else:
                np.take(q_next, inverse, out=q_out[k])
                np.take(v_next, inverse, out=qd_out[k])


def _product(matrix):
    """The in-place product (x, y) -> y += matrix @ x, bound once for the time loop."""
    if scipy.sparse.issparse(matrix) and _csr_matvec is not None:
        matrix = matrix.tocsr()
        rows, cols = matrix.shape
        indptr, indices, data = matrix.indptr, matrix.indices, matrix.data

        def product(x, y):
            _csr_matvec(rows, cols, indptr, indices, data, x, y)
    else:
        def product(x, y):
            y += matrix @ x
    return product


def newmark(
    model: LinearModel,
    inputs: Mapping[str, object] | None,
    timepts,
    initial_state=None,
    *,
    gamma: float = 0.0,
    **options,
) -> Response:
    """Newmark's method on a uniform grid (thesis eq. 2.36-2.38, eq. 2.37 corrected).

    Parameters
    ----------
    model : LinearModel
        M q'' + C q' + K q = B0 w + B1 w' + B2 w'' (SI units), dense or sparse.
    inputs : mapping of input name to signal, or None
        Motion profiles, PiecewisePolynomials or constants; missing inputs are 0.
    timepts : array_like, shape (N,)
        Uniform increasing output times, s; the step is ``timepts[1] - timepts[0]``.
    initial_state : array_like, shape (2n,), optional
        [q, q'] at ``timepts[0]``, SI (m or rad, and per s); default zeros. The initial
        acceleration comes from the equation of motion at ``timepts[0]``.
    gamma : float, optional
        Amplitude decay factor (dimensionless), >= 0; default 0 (average
        acceleration, second order, no numerical damping).
    **options
        No others accepted.

    Returns
    -------
    Response
        ``method = "newmark"``; q and q' at every sample, q'' computed when first asked
        for (from the equation of motion, equal to the scheme's own accelerations to
        round-off).

    Raises
    ------
    ResvibError
        For gamma < 0 (only conditionally stable), an unknown option, a non-uniform
        grid, a bad initial state or an unknown input.

    Notes
    -----
    The incremental form (N1) of the module notes, with the effective stiffness
    a0 M + a1 C + K factored once (LAPACK banded Cholesky when the bandwidth is small,
    after a reverse Cuthill-McKee reordering if needed). The load u_{n+1} is
    u(t_{n+1}), formed sparse in the step from the input samples. Memory: q and q' of
    every sample (16 N n bytes); nothing of size n^2 for a banded or sparse model.
    """
    check_options("newmark", options, ("gamma",))
    times, h = uniform_grid(timepts)
    coefficients = newmark_coefficients(h, gamma)
    q0, qd0 = initial_state_of(model, initial_state)
    signals = input_signals(model, inputs)
    key = ("newmark", coefficients)
    if key not in model._cache:
        model._cache[key] = _Recursion(model, coefficients)
    recursion = model._cache[key]
    n_samples, n = times.size, model.n_dof
    q = np.empty((n_samples, n))
    qd = np.empty((n_samples, n))
    # fault the pages in in one pass: faulting them from inside the time loop measured
    # up to twice the loop's own time on a 3,000-DOF history (480 MB)
    q.fill(0.0)
    qd.fill(0.0)
    recursion.run(input_samples(signals, times), q0, qd0, q, qd)
    if signals:
        w = np.column_stack([s.derivative(0, times) for s in signals])
    else:
        w = np.zeros((times.size, 0))
    return Response(times, q, qd, lazy_accelerations(model, signals, times, q, qd), w, model,
                    "newmark")
