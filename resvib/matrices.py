"""The matrices of a linear model as given: shapes, finite entries and their physics.

:func:`as_matrix` and :func:`as_sparse` take what a builder or a user hands
:class:`~resvib.model.LinearModel` (any array, dense or sparse) to a checked float matrix;
:func:`check_structure` checks the physics of M, C and K once, when the model is made:
symmetric matrices, M positive definite (every coordinate has mass), K positive
semi-definite (no static instability), on the sparse pattern where the model is large.
Below :mod:`resvib.model`, which calls it.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg
import scipy.sparse

from .errors import ResvibError

__all__ = ["SPARSE_CHECK_DOF", "as_compressed", "as_matrix", "as_sparse", "check_structure",
           "symmetric_factor"]

#: Dense models of at least this many DOFs, mostly zeros, get the sparse structural checks.
SPARSE_CHECK_DOF = 500


def _mostly_zero(*matrices: np.ndarray) -> bool:
    """True when every matrix has at most 5 % non-zero entries."""
    return all(np.count_nonzero(m) <= 0.05 * m.size for m in matrices)


def _check_real(name: str, value) -> None:
    """Refuse a complex matrix (its imaginary part would be dropped with a warning only).

    Parameters
    ----------
    name : str
        The matrix, for the message (``K``).
    value : array_like or sparse matrix
        Its entries, SI.
    """
    kind = getattr(getattr(value, "dtype", None), "kind", None)
    if kind is None and not isinstance(value, (int, float, str, bytes)):
        try:
            kind = np.asarray(value).dtype.kind
        except (TypeError, ValueError):
            return
    if kind == "c":
        raise ResvibError(f"{name}: has complex entries; the matrices of M q'' + C q' + K q = u "
                          "must be real (a structural damping loss factor is a damping "
                          "ratio, not an imaginary stiffness)")


def as_matrix(name: str, value, shape: tuple[int, int]) -> np.ndarray:
    """A finite, read-only float matrix of the given shape (a column for a 1-D value), or
    raise naming it.

    Parameters
    ----------
    name : str
        The matrix, for the message (``B0``).
    value : array_like
        Its entries, SI.
    shape : (int, int)
        The shape it must have.

    Returns
    -------
    ndarray
        Read-only, SI.
    """
    _check_real(name, value)
    array = np.array(value, dtype=float)
    if array.ndim == 1 and shape[1] == 1:
        array = array.reshape(-1, 1)
    if array.shape != shape:
        raise ResvibError(f"{name} has shape {array.shape}: must be {shape}")
    if not np.all(np.isfinite(array)):
        raise ResvibError(f"{name} = {array.tolist()}: entries must be finite")
    array.setflags(write=False)
    return array


def as_sparse(name: str, value, shape: tuple[int, int]) -> scipy.sparse.csr_matrix:
    """A finite sparse CSR matrix of the given shape (read-only use), or raise.

    Parameters
    ----------
    name : str
        The matrix, for the message (``K``).
    value : array_like or sparse matrix
        Its entries, SI.
    shape : (int, int)
        The shape it must have.

    Returns
    -------
    scipy.sparse.csr_matrix
        SI, explicit zeros removed.
    """
    _check_real(name, value)
    matrix = scipy.sparse.csr_matrix(value, dtype=float)
    if matrix.shape != shape:
        raise ResvibError(f"{name} has shape {matrix.shape}: must be {shape}")
    if not np.all(np.isfinite(matrix.data)):
        raise ResvibError(f"{name}: entries must be finite")
    matrix.eliminate_zeros()
    return matrix


def as_compressed(matrix):
    """A sparse CSR or CSC matrix with sorted indices as it is, anything else as CSC.

    Its products with vectors then sum each row's entries in column order whichever of
    the two it is, so they agree bit for bit with those of a CSC copy (not made).

    Parameters
    ----------
    matrix : array_like or sparse matrix, shape (n, n)
        SI.

    Returns
    -------
    scipy.sparse.csr_matrix or scipy.sparse.csc_matrix
        The same entries, SI.
    """
    if (scipy.sparse.issparse(matrix) and matrix.format in ("csr", "csc")
            and matrix.has_sorted_indices):
        return matrix
    return scipy.sparse.csc_matrix(matrix)


def symmetric_factor(matrix):
    """LU of a symmetric sparse matrix with symmetric (diagonal) pivoting, and its negative pivots.

    The ordering is a minimum degree on A + A^T (``MMD_AT_PLUS_A``); with a symmetric
    permutation the pivots are those of an L D L^T factorisation, so by Sylvester's law
    their signs count the negative eigenvalues. The one factorisation of K that both the
    model's stability check and the shift-invert modal analysis (about sigma = 0) use.

    Parameters
    ----------
    matrix : sparse matrix, shape (n, n)
        Symmetric, SI (K - sigma M).

    Returns
    -------
    lu : scipy.sparse.linalg.SuperLU
        The factorisation.
    negative : int or None
        The number of negative pivots; None if SuperLU's row pivots broke the symmetry.

    Raises
    ------
    RuntimeError
        If the matrix is exactly singular (SuperLU's error).
    """
    import scipy.sparse.linalg

    lu = scipy.sparse.linalg.splu(scipy.sparse.csc_matrix(matrix), permc_spec="MMD_AT_PLUS_A",
                                  diag_pivot_thresh=0.0, options={"SymmetricMode": True})
    negative = None
    if np.array_equal(lu.perm_r, lu.perm_c):
        negative = int(np.count_nonzero(lu.U.diagonal() < 0))
    return lu, negative


def _asymmetry(matrix) -> float:
    """max |A - A^T| of a sparse matrix: on the data where A^T has A's pattern."""
    csr = scipy.sparse.csr_matrix(matrix)
    csr = csr if csr.has_sorted_indices else csr.sorted_indices()
    transpose = csr.T.tocsr()  # sorted indices
    if (np.array_equal(csr.indptr, transpose.indptr)
            and np.array_equal(csr.indices, transpose.indices)):
        return float(np.max(np.abs(csr.data - transpose.data))) if csr.nnz else 0.0
    return float(abs(csr - transpose).max())


#: A row of M with more than this many times the median count of entries is a dense one
#: (a joint's coordinate, which moves a whole body): :func:`_positive_definite` sets at
#: most :data:`DENSE_ROWS` of them apart.
DENSE_ROW_FACTOR = 8
DENSE_ROWS = 200
#: Below this many rows a matrix is factored whole (setting rows apart costs more there:
#: the robot's M at 25 mm, 495 rows, 4.1 ms against 3.8 ms).
SCHUR_MIN_ROWS = 2000


def _positive_definite(matrix) -> bool:
    """Whether a symmetric sparse matrix is positive definite, by the signs of its pivots.

    The few dense rows and columns (see :data:`DENSE_ROW_FACTOR`) are set apart: with the
    sparse part A and the dense rows' block [B^T D], the matrix is positive definite
    exactly when A is (the pivots of its L D L^T, COLAMD ordering, all positive) and so
    is the Schur complement D - B^T A^-1 B (a dense Cholesky factor). The robot's M at
    1 mm (39 dense rows of 11,895) takes about half the time of factoring it whole.
    Without such rows, or below :data:`SCHUR_MIN_ROWS`, the matrix is factored whole
    (COLAMD, symmetric pivots).
    """
    import scipy.sparse.linalg

    def pivots_positive(a) -> tuple[bool, object]:
        try:
            lu = scipy.sparse.linalg.splu(a, permc_spec="COLAMD", diag_pivot_thresh=0.0,
                                          options={"SymmetricMode": True})
        except RuntimeError:
            return False, None
        return (np.array_equal(lu.perm_r, lu.perm_c)
                and bool(np.all(lu.U.diagonal() > 0))), lu

    if matrix.shape[0] < SCHUR_MIN_ROWS:
        return pivots_positive(scipy.sparse.csc_matrix(matrix))[0]
    csr = scipy.sparse.csr_matrix(matrix)
    counts = np.diff(csr.indptr)
    dense = np.flatnonzero(counts > DENSE_ROW_FACTOR * max(float(np.median(counts)), 1.0))
    if not 0 < dense.size <= min(DENSE_ROWS, csr.shape[0] // 2):
        return pivots_positive(csr.tocsc())[0]
    keep = np.setdiff1d(np.arange(csr.shape[0]), dense)
    rows = csr[keep]
    positive, lu = pivots_positive(rows[:, keep].tocsc())
    if not positive:
        return False
    coupling = rows[:, dense].toarray()
    schur = csr[dense][:, dense].toarray() - coupling.T @ lu.solve(coupling)
    try:
        np.linalg.cholesky(0.5 * (schur + schur.T))
    except np.linalg.LinAlgError:
        return False
    return True


def _check_sparse_structure(mass, damping, stiffness):
    """Symmetry of M, C, K and positive definiteness of M, without forming dense matrices.

    M is factored as L D L^T (sparse LU with symmetric, diagonal pivoting); by Sylvester's
    law its pivots are all positive exactly when M is positive definite. The column
    ordering is COLAMD: a minimum-degree ordering of A + A^T slows down on the few dense
    rows and columns of a model in coordinates relative to its joint frames (a 0.5 mm
    robot's M: 1.5 s against 0.2 s, the same fill to a factor of 2.5); those rows are set
    apart, their Schur complement checked dense (:func:`_positive_definite`). K is first factored
    as the modal analysis factors it (:func:`symmetric_factor`): positive pivots prove K
    positive definite, and that factorisation is returned for the analysis to reuse; only
    otherwise (a singular K, rigid-body modes) is K + sigma M factored for the check.
    """
    import scipy.sparse.linalg

    for label, matrix in (("M", mass), ("K", stiffness), ("C", damping)):
        scale = float(np.max(np.abs(matrix.data))) if matrix.nnz else 0.0
        if matrix.nnz and _asymmetry(matrix) > 1e-10 * scale:
            raise ResvibError(
                f"{label} is not symmetric: M, C and K must equal their transposes")
    if not _positive_definite(mass):
        raise ResvibError("M is not positive definite: every coordinate needs mass (or, on "
                          "a very fine mesh, M's factorisation lost its positive pivots to "
                          "round-off: use fewer, longer elements)")
    try:
        factor, negative = symmetric_factor(stiffness)
        if negative == 0 and bool(np.all(factor.U.diagonal() > 0)):
            return factor  # K positive definite, so K + sigma M is too
    except RuntimeError:
        pass
    shift = _stability_shift(stiffness.diagonal(), mass.diagonal())
    try:
        lu = scipy.sparse.linalg.splu((stiffness + shift * mass).tocsc(),
                                      permc_spec="COLAMD", diag_pivot_thresh=0.0,
                                      options={"SymmetricMode": True})
        negative = int(np.count_nonzero(lu.U.diagonal() < 0)) \
            if np.array_equal(lu.perm_r, lu.perm_c) else 0
    except RuntimeError:
        negative = 1
    if negative:
        raise ResvibError(f"K has {negative} negative eigenvalue(s): the model is statically "
                          "unstable (a negative spring, or a mechanism loaded into a buckled "
                          "state); resvib's models need K positive semi-definite")
    return None


def _stability_shift(diag_k: np.ndarray, diag_m: np.ndarray) -> float:
    """sigma > 0 below which an eigenvalue of (K, M) counts as rounding of zero, 1/s^2."""
    ratio = np.abs(diag_k) / np.where(diag_m > 0, diag_m, np.inf)
    return 1e-9 * max(float(np.max(ratio)) if ratio.size else 0.0, 1e-300)


def _check_dense_stability(mass: np.ndarray, stiffness: np.ndarray) -> None:
    """K positive semi-definite: K + sigma M has a Cholesky factor (sigma: rounding)."""
    shift = _stability_shift(np.diag(stiffness), np.diag(mass))
    try:
        np.linalg.cholesky(stiffness + shift * mass)
    except np.linalg.LinAlgError:
        value = float(scipy.linalg.eigh(stiffness, mass, eigvals_only=True)[0])
        raise ResvibError(f"K has a negative eigenvalue {value:.6g} (omega^2, 1/s^2): the "
                          "model is statically unstable (a negative spring, or a mechanism "
                          "loaded into a buckled state); resvib's models need K positive "
                          "semi-definite") from None


def check_structure(mass, damping, stiffness) -> tuple[tuple | None, object]:
    """The physics of M, C and K: symmetric, M positive definite, K positive semi-definite.

    Sparse matrices are checked on their pattern (:func:`_check_sparse_structure`); so is a
    dense model of at least :data:`SPARSE_CHECK_DOF` DOFs that is mostly zeros, whose
    sparse copies are returned for the solvers to reuse.

    Parameters
    ----------
    mass, damping, stiffness : ndarray or sparse matrix, shape (n, n)
        M (kg), C (N s/m) and K (N/m), or their generalized units (SI).

    Returns
    -------
    copies : tuple of scipy.sparse.csr_matrix or None
        (M, C, K) as sparse copies of a large, mostly zero dense model, else None.
    stiffness_factor : scipy.sparse.linalg.SuperLU or None
        :func:`symmetric_factor` of a sparse, positive definite K (for the modal
        analysis to reuse), else None.

    Raises
    ------
    ResvibError
        Naming the matrix and the rule it breaks.
    """
    if any(scipy.sparse.issparse(m) for m in (mass, damping, stiffness)):
        return None, _check_sparse_structure(mass, damping, stiffness)
    n = mass.shape[0]
    if n >= SPARSE_CHECK_DOF and _mostly_zero(mass, stiffness):
        # a large FE model stored dense: the same checks on its sparse pattern
        matrices = tuple(scipy.sparse.csr_matrix(m) for m in (mass, damping, stiffness))
        return matrices, _check_sparse_structure(*matrices)
    for label, matrix in (("M", mass), ("K", stiffness), ("C", damping)):
        if not np.allclose(matrix, matrix.T, rtol=1e-10, atol=1e-12 * np.abs(matrix).max()):
            raise ResvibError(
                f"{label} is not symmetric: M, C and K must equal their transposes"
            )
    try:
        np.linalg.cholesky(mass)
    except np.linalg.LinAlgError:
        raise ResvibError("M is not positive definite: every coordinate needs mass") from None
    _check_dense_stability(mass, stiffness)
    return None, None
