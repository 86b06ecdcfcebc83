"""Modal analysis of M q'' + C q' + K q = 0: the eigensolvers behind LinearModel.modes.

Dense ``eigh`` for small models, shift-invert ``eigsh`` about 0 (a small negative shift
for a singular K, Sylvester's law of inertia to catch a statically unstable one) for a
few modes of a large model, the classical-damping test C phi_j = c_j M phi_j and the
damping ratios and damped frequencies either from it or from the complex eigenvalues of
the state matrix (non-proportional damping). The result is a :class:`ModalResult`. This
room imports the errors only; :mod:`resvib.model` calls it.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np
import scipy.linalg
import scipy.sparse

from .errors import ResvibError, ResvibWarning
from .interop import data_frame
from .matrices import as_compressed, symmetric_factor

__all__ = ["LARGE_MODEL_DOF", "ROUNDING_WARNING", "SPLICED_MODES", "SPLICE_SPAN", "ModalResult",
           "check_rounding", "classical_modal_damping", "dense_modes", "modal_from_classical",
           "modal_from_state_eigenvalues", "model_modes", "rounding_errors",
           "shift_invert_modes", "state_eigenvalues_near_zero"]


@dataclass(frozen=True)
class ModalResult:
    """Modal properties of a :class:`LinearModel`, in ascending frequency.

    Attributes
    ----------
    natural_frequencies_hz : ndarray
        Undamped natural frequencies f_j from |K - omega^2 M| = 0 (eq. 2.26), Hz.
    mode_shapes : ndarray
        Mass-normalised undamped mode shapes (phi^T M phi = 1, so SI units of the
        coordinate per square root of its mass), one column per mode.
    eigenvalues : ndarray
        Complex eigenvalues lambda_j of the state matrix (one per mode, the one
        with non-negative imaginary part), 1/s.
    damping_ratios : ndarray
        zeta_j = -Re(lambda_j)/|lambda_j| (dimensionless; NaN for a rigid-body mode).
    damped_frequencies_hz : ndarray
        f_jd = Im(lambda_j)/(2 pi), Hz (0 for an overdamped mode).
    modal_damping : ndarray or None
        c_j = phi_j^T C phi_j (1/s) where the damping is classical (C phi_j = c_j M phi_j
        for every mode), None otherwise.
    rounding_errors : ndarray or None
        The estimated relative error of each f_j from the round-off of K
        (:func:`rounding_errors`, dimensionless; NaN for a rigid-body mode).
    """

    natural_frequencies_hz: np.ndarray
    mode_shapes: np.ndarray
    eigenvalues: np.ndarray
    damping_ratios: np.ndarray
    damped_frequencies_hz: np.ndarray
    modal_damping: np.ndarray | None = None
    rounding_errors: np.ndarray | None = None

    @property
    def half_periods_s(self) -> np.ndarray:
        """t_jh = 1/(2 f_jd) of eq. 2.31, s (inf for a mode that does not oscillate)."""
        with np.errstate(divide="ignore"):
            return np.where(
                self.damped_frequencies_hz > 0, 0.5 / self.damped_frequencies_hz, np.inf
            )

    def __str__(self) -> str:
        lines = [f"{'mode':>4} {'f_n (Hz)':>12} {'zeta':>10} {'f_d (Hz)':>12} {'t_h (s)':>12}"]
        for j, (fn, zeta, fd, th) in enumerate(
                zip(self.natural_frequencies_hz, self.damping_ratios,
                    self.damped_frequencies_hz, self.half_periods_s, strict=True), start=1):
            lines.append(f"{j:>4} {fn:>12.6g} {zeta:>10.4g} {fd:>12.6g} {th:>12.6g}")
        return "\n".join(lines)

    def to_dict(self) -> dict[str, list[float]]:
        """The modal table as plain lists (the ``resvib modes --json`` schema).

        Returns
        -------
        dict of str to list of float
            ``natural_frequencies_hz`` and ``damped_frequencies_hz`` (Hz), ``damping_ratios``
            (dimensionless) and ``half_periods`` (s).
        """
        return {
            "natural_frequencies_hz": self.natural_frequencies_hz.tolist(),
            "damping_ratios": self.damping_ratios.tolist(),
            "damped_frequencies_hz": self.damped_frequencies_hz.tolist(),
            "half_periods": self.half_periods_s.tolist(),
        }

    def table(self) -> tuple[list[str], list[list]]:
        """(header, rows) of the modal table, one row a mode.

        Returns
        -------
        header : list of str
            ``mode``, ``natural_frequency_hz``, ``damping_ratio``, ``damped_frequency_hz``,
            ``half_period_s``.
        rows : list of list
            The 1-based mode number, Hz, dimensionless, Hz and s.
        """
        return (["mode", "natural_frequency_hz", "damping_ratio", "damped_frequency_hz",
                 "half_period_s"],
                [[j, float(fn), float(zeta), float(fd), float(th)] for j, (fn, zeta, fd, th)
                 in enumerate(zip(self.natural_frequencies_hz, self.damping_ratios,
                                  self.damped_frequencies_hz, self.half_periods_s,
                                  strict=True), start=1)])

    def to_pandas(self):
        """The modal table as a pandas DataFrame: the columns of :meth:`table`.

        Returns
        -------
        pandas.DataFrame
            One row a mode: Hz, dimensionless, Hz and s (pandas is optional).
        """
        return data_frame(*self.table())

    def plot(self, ax=None, *, path=None):
        """The natural frequency of every mode, each marked with its damping ratio.

        Parameters
        ----------
        ax : matplotlib axes, optional
            Where to draw (default a new figure); a file name here is taken as ``path``.
        path : str or Path, optional
            Write the figure there (the extension gives the format), atomically.

        Returns
        -------
        The axes.
        """
        from . import plot

        ax, path = plot.target(ax, path)
        created = ax is None
        if created:
            _, ax = plot.plt.subplots(figsize=(6.4, 4.2))
        number = np.arange(1, self.natural_frequencies_hz.size + 1)
        ax.semilogy(number, self.natural_frequencies_hz, "o", label="f_n, undamped")
        ax.semilogy(number, np.where(self.damped_frequencies_hz > 0,
                                     self.damped_frequencies_hz, np.nan), "x",
                    label="f_d, damped")
        for j, fn, zeta in zip(number, self.natural_frequencies_hz, self.damping_ratios,
                               strict=True):
            if np.isfinite(zeta) and fn > 0:
                ax.annotate(f"ζ {zeta:.3g}", (j, fn), textcoords="offset points",
                            xytext=(6, 4), fontsize=7)
        ax.set_xlabel("mode")
        ax.set_ylabel("frequency (Hz)")
        ax.set_xticks(number)
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
        return plot.finish(ax, path, created)


def modal_from_state_eigenvalues(
    eigenvalues: np.ndarray, n_modes: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """One (eigenvalue, damping ratio, damped frequency) per mode, ascending in |lambda|.

    An oscillating mode is the upper eigenvalue of a conjugate pair, with
    zeta = -Re/|lambda| and f_d = Im/(2 pi). An overdamped mode has two real
    eigenvalues l_a, l_b; neighbours in the sorted real spectrum are paired, with
    omega = sqrt(l_a l_b), zeta = -(l_a + l_b)/(2 omega) >= 1 and f_d = 0; its
    representative eigenvalue is the slower root. A rigid-body mode (l = 0) has
    zeta = NaN.

    Parameters
    ----------
    eigenvalues : ndarray of complex
        Eigenvalues of the state matrix, 1/s.
    n_modes : int
        Number of modes to keep (the lowest in |lambda|).

    Returns
    -------
    eigenvalues : ndarray of complex, shape (n_modes,)
        One representative lambda_j per mode, 1/s.
    damping_ratios : ndarray, shape (n_modes,)
        zeta_j, dimensionless (NaN for a rigid-body mode).
    damped_frequencies_hz : ndarray, shape (n_modes,)
        f_jd, Hz.
    """
    scale = max(float(np.max(np.abs(eigenvalues))), 1.0)
    is_real = np.abs(eigenvalues.imag) <= 1e-9 * scale
    oscillatory = eigenvalues[~is_real & (eigenvalues.imag > 0)]
    rows = [(abs(lam), lam, -lam.real / abs(lam), lam.imag / (2 * np.pi)) for lam in oscillatory]
    real = np.sort(eigenvalues[is_real].real)[::-1]  # 0 first, then increasingly negative
    for a, b in zip(real[0::2], real[1::2], strict=False):
        omega = float(np.sqrt(max(a * b, 0.0)))
        zeta = -(a + b) / (2 * omega) if omega > 0 else np.nan
        rows.append((omega, complex(a, 0.0), zeta, 0.0))
    rows.sort(key=lambda row: row[0])
    rows = rows[:n_modes]
    return (
        np.array([r[1] for r in rows], dtype=complex),
        np.array([r[2] for r in rows], dtype=float),
        np.array([r[3] for r in rows], dtype=float),
    )



#: Models with more DOFs than this use the sparse (shift-invert) path in modes().
LARGE_MODEL_DOF = 400
#: Lowest modes recomputed by shift-invert when a large model's full spectrum is wanted.
SPLICED_MODES = 24
#: A small model's full spectrum also takes its lowest modes from shift-invert where
#: max(omega^2) / min(omega^2 > 0) exceeds this (dimensionless): dense eigh resolves omega^2
#: only to about
#: eps max(omega^2), i.e. 2e-10 of the lowest one at this span (on a 40-element composite
#: link, span 1e11: 3.4e-9 by dense eigh, 8e-11 by shift-invert, against 32 digits).
SPLICE_SPAN = 1e6
_EPS = float(np.finfo(float).eps)


def check_modal_damping(damping, shapes: np.ndarray, modal: np.ndarray, omega2: np.ndarray,
                        label: str) -> None:
    """Warn where a classical modal damping c_j = phi_j^T C phi_j is negative.

    A negative c_j beyond its round-off (eps (sum_ab (C_ab phi_a phi_b)^2)^(1/2), as
    :func:`rounding_errors` estimates for K) is a C that is not positive semidefinite: the
    mode gains energy. One within its round-off is a damping below what double precision
    resolves (Rayleigh damping beta K on elements much shorter than their section: the
    mode's beta omega^2 is a small difference of large terms), and its damping ratio is
    only known to be below that bound: either way a ``resvib: warning`` says so, never a
    quiet negative ratio.

    Parameters
    ----------
    damping : ndarray or sparse matrix, shape (n, n)
        C, SI.
    shapes : ndarray, shape (n, k)
        Mass-normalised mode shapes (SI).
    modal : ndarray, shape (k,)
        c_j, 1/s.
    omega2 : ndarray, shape (k,)
        rad^2/s^2.
    label : str
        The model's name, for the message.
    """
    negative = np.flatnonzero((modal < 0) & (omega2 > 0))
    if not negative.size:
        return
    squares = np.asarray(shapes[:, negative], dtype=float) ** 2
    c2 = damping.multiply(damping) if scipy.sparse.issparse(damping) else \
        np.asarray(damping, dtype=float) ** 2
    spread = _EPS * np.sqrt(np.maximum(np.einsum("ij,ij->j", squares, c2 @ squares), 0.0))
    j = int(negative[0])
    omega = float(np.sqrt(omega2[j]))
    zeta, bound = modal[j] / (2 * omega), spread[0] / (2 * omega)
    where = f"{label}: mode {j + 1} ({omega / (2 * np.pi):.6g} Hz)"
    if -modal[j] <= 10.0 * spread[0]:
        if bound <= DAMPING_RESOLVED:
            return  # zero to round-off, and resolved far below any measurement
        warnings.warn(f"{where} has the damping ratio {zeta:.3g} < 0, within its round-off "
                      f"(about {bound:.2g}): its damping is below the resolvable limit of "
                      f"double precision (|zeta| < {bound:.2g}; elements much shorter than "
                      "their section make the damping matrix ill-conditioned; a coarser mesh "
                      "resolves it)", ResvibWarning, stacklevel=4)
    else:
        warnings.warn(f"{where} has the damping ratio {zeta:.3g} < 0: C is not positive "
                      "semidefinite, the mode gains energy", ResvibWarning, stacklevel=4)


#: A damping ratio whose round-off bound is below this is resolved (dimensionless): far
#: below any measured damping; a negative value within such a bound is zero, not news.
DAMPING_RESOLVED = 1e-9


def _state_rounding(lam: np.ndarray) -> float:
    """The round-off of a state eigenvalue's real part, 1/s: 1e3 eps max|lambda|."""
    finite = np.abs(lam[np.isfinite(lam)])
    return 1e3 * _EPS * max(float(finite.max()) if finite.size else 0.0, 1.0)


def _unresolved_damping(spectrum: np.ndarray, natural_hz: np.ndarray, zeta: np.ndarray,
                        damped: np.ndarray, label: str) -> tuple[np.ndarray, np.ndarray]:
    """NaN (with a warning) for the damping of modes below the state eigenvalues' limit.

    The eigenvalues of the state matrix are resolved to about eps max|lambda|; a mode
    slower than 1e3 times that (masses 1e-12 beside 1e12) has no resolvable damping ratio
    or damped frequency from them: NaN, and a warning naming the mode, not a made-up one.
    """
    limit = 1e3 * _EPS * max(float(np.max(np.abs(spectrum))), 1.0)
    omega = 2 * np.pi * np.asarray(natural_hz[:zeta.size], dtype=float)
    unresolved = (omega > 0) & (omega < limit)
    if not np.any(unresolved):
        return zeta, damped
    zeta, damped = zeta.copy(), damped.copy()
    zeta[unresolved], damped[unresolved] = np.nan, np.nan
    j = int(np.flatnonzero(unresolved)[0])
    warnings.warn(f"{label}: mode {j + 1} ({natural_hz[j]:.6g} Hz) is below the resolvable "
                  f"limit of the state eigenvalues ({limit:.3g} 1/s, 1e3 eps times the fastest "
                  "mode's): its damping ratio and damped frequency are not known (NaN); the "
                  "model's masses or stiffnesses span too many decades", ResvibWarning,
                  stacklevel=4)
    return zeta, damped


def _negative_stiffness(value: float) -> ResvibError:
    return ResvibError(
        f"K has a negative eigenvalue {value:.6g}: the model is statically unstable"
    )


def dense_modes(stiffness: np.ndarray, mass: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """All (omega^2, mass-normalised shapes) by dense eigh; rigid-body noise set to 0.

    Parameters
    ----------
    stiffness, mass : ndarray, shape (n, n)
        K and M, SI units.

    Returns
    -------
    omega2 : ndarray, shape (n,)
        Squared undamped natural frequencies, ascending, rad^2/s^2.
    shapes : ndarray, shape (n, n)
        Mass-normalised mode shapes, one per column (SI, phi^T M phi = 1).

    Raises
    ------
    ResvibError
        If K has a negative eigenvalue (a statically unstable model).
    """
    omega2, shapes = scipy.linalg.eigh(stiffness, mass)
    # eigh resolves omega^2 to about eps * max|omega^2|: anything within 1e3 of that is 0
    tolerance = 1e3 * _EPS * max(float(np.abs(omega2).max()), 1.0)
    small = np.abs(omega2) < tolerance
    omega2 = np.where(small, 0.0, omega2)
    if np.any(omega2 < 0):
        raise _negative_stiffness(float(omega2.min()))
    if np.any(small) and _positive_definite(stiffness):
        omega2, shapes = _lowest_by_inverse(stiffness, mass, omega2, shapes, int(small.sum()))
    return omega2, shapes


def _positive_definite(matrix: np.ndarray) -> bool:
    """Whether a symmetric matrix is positive definite (it has a Cholesky factor)."""
    try:
        scipy.linalg.cholesky(matrix, lower=True, check_finite=False)
    except np.linalg.LinAlgError:
        return False
    return True


def _lowest_by_inverse(stiffness: np.ndarray, mass: np.ndarray, omega2: np.ndarray,
                       shapes: np.ndarray, count: int) -> tuple[np.ndarray, np.ndarray]:
    """The ``count`` lowest modes of a positive definite K from M phi = mu K phi.

    Where the spectrum spans more than 1/eps (masses 1e-12 beside 1e12), K phi = omega^2
    M phi resolves omega^2 only to eps max(omega^2) and the lowest modes come out as 0,
    which a positive definite K (no rigid-body motion) rules out. The inverse problem
    resolves mu = 1/omega^2 to eps max(mu): the lowest modes exactly where the direct one
    cannot. A mode neither resolves is refused, never reported as 0 Hz.
    """
    mu, vectors = scipy.linalg.eigh(mass, stiffness)  # ascending mu: the lowest omega last
    low_mu, low_vectors = mu[::-1][:count], vectors[:, ::-1][:, :count]
    if not np.all(low_mu > 1e3 * _EPS * float(np.abs(mu).max())):
        raise ResvibError(
            "K is positive definite (no rigid-body motion), yet its lowest mode is below the "
            "resolvable limit of double precision from either end of the spectrum (the "
            "masses or stiffnesses span more than 1e16): rescale the model")
    omega2, shapes = omega2.copy(), shapes.copy()
    omega2[:count] = 1.0 / low_mu
    shapes[:, :count] = low_vectors / np.sqrt(low_mu)  # phi^T K phi = 1 -> phi^T M phi = 1
    order = np.argsort(omega2, kind="stable")
    return omega2[order], shapes[:, order]


#: Estimated relative error of a natural frequency above which :func:`check_rounding`
#: warns (dimensionless): the sixth significant digit that resvib prints is then in doubt.
ROUNDING_WARNING = 1e-5


def rounding_errors(stiffness, shapes: np.ndarray, omega2: np.ndarray) -> np.ndarray:
    """The estimated relative error of each f_j caused by the round-off of K's entries.

    Every stored entry K_ab carries a rounding error of relative size eps; to first
    order it moves omega_j^2 by phi_j^T dK phi_j, whose size for independent errors is
    eps (sum_ab (K_ab phi_a phi_b)^2)^(1/2); relative to omega_j^2 and halved for f_j.
    This is large exactly when the mode's strain energy is a small difference of large
    terms: a joint's or a member's near-rigid motion through elements much stiffer than
    what sets the mode (elements much shorter than their section). Against models that
    resolve the same frequency it was between a third and 50 times the error: 2e-3 for
    f1 of the thesis robot on 1 mm elements in absolute coordinates (6e-3 off), 2e-4 on
    2 mm (1.4e-4 off), 1e-6 for a 504-element planar cantilever (1.3e-7 off), 1e-4 on
    2,000 elements (3e-6 off): an order of magnitude, not a bound.

    Parameters
    ----------
    stiffness : ndarray or sparse matrix, shape (n, n)
        K, SI.
    shapes : ndarray, shape (n, k)
        Mass-normalised mode shapes (SI).
    omega2 : ndarray, shape (k,)
        Their omega^2, rad^2/s^2.

    Returns
    -------
    ndarray, shape (k,)
        Dimensionless; NaN where omega = 0 (a rigid-body mode).
    """
    squares = np.asarray(shapes, dtype=float) ** 2
    k2 = stiffness.multiply(stiffness) if scipy.sparse.issparse(stiffness) else \
        np.asarray(stiffness, dtype=float) ** 2
    spread = np.sqrt(np.maximum(np.einsum("ij,ij->j", squares, k2 @ squares), 0.0))
    omega2 = np.asarray(omega2, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(omega2 > 0, 0.5 * _EPS * spread / omega2, np.nan)


def check_rounding(stiffness, shapes: np.ndarray, omega2: np.ndarray,
                   label: str) -> np.ndarray:
    """:func:`rounding_errors`, with a :class:`~resvib.errors.ResvibWarning` past the limit.

    Warns once when a frequency's estimated error exceeds :data:`ROUNDING_WARNING`,
    naming the lowest such mode of ``label`` (and the worst, if another).

    Parameters
    ----------
    stiffness : ndarray or sparse matrix, shape (n, n)
        K, SI.
    shapes : ndarray, shape (n, k)
        Mass-normalised mode shapes (SI).
    omega2 : ndarray, shape (k,)
        rad^2/s^2.
    label : str
        The model's name, for the message.

    Returns
    -------
    ndarray, shape (k,)
        The estimated relative errors, dimensionless.
    """
    errors = rounding_errors(stiffness, shapes, omega2)
    finite = np.where(np.isfinite(errors), errors, 0.0)
    over = np.flatnonzero(finite > ROUNDING_WARNING)
    if over.size:
        j, worst = int(over[0]), int(np.argmax(finite))  # the lowest mode past the limit
        frequency = float(np.sqrt(omega2[j]) / (2 * np.pi))
        also = f", f{worst + 1} by {finite[worst]:.1e}" if worst != j else ""
        warnings.warn(
            f"{label}: f{j + 1} = {frequency:.6g} Hz may be off by about "
            f"{finite[j]:.1e}{also} (relative; estimated from the round-off of K, "
            f"eps * |K_ab phi_a phi_b| / omega^2): its stiffness is ill-conditioned for "
            "double precision, as elements much shorter than their section make it; a "
            "coarser mesh resolves the frequency", ResvibWarning, stacklevel=3)
    return errors


def _rounding_level(stiffness, shapes: np.ndarray) -> np.ndarray:
    """|phi_j|^T |K| |phi_j|: the rounding scale of phi_j^T K phi_j, one per mode."""
    magnitude = np.abs(shapes)
    return np.einsum("ij,ij->j", magnitude, abs(stiffness) @ magnitude)


def shift_invert_modes(stiffness, mass, count: int,
                       stiffness_factor=None) -> tuple[np.ndarray, np.ndarray]:
    """The ``count`` lowest (omega^2, mass-normalised shapes) by shift-invert eigsh.

    The shift is sigma = 0 when K can be factored with positive pivots; for a
    singular K (rigid-body modes, a hinge) it is a small negative shift, -1e-9 times
    the largest diagonal ratio K_ii/M_ii, refined once to a tenth of the lowest
    elastic omega^2 found. The signs of the (symmetrically pivoted) LU pivots count
    the eigenvalues below the shift (Sylvester), so a statically unstable K is
    reported even when its negative eigenvalues are not among the ``count`` wanted.
    A computed omega^2 within 64 eps |phi|^T |K| |phi| of zero (its rounding level) and
    below 1e-8 of the largest omega^2 found is a rigid-body mode and set to 0.

    Parameters
    ----------
    stiffness, mass : array_like or sparse matrix, shape (n, n)
        K and M, SI units.
    count : int
        Number of modes wanted.
    stiffness_factor : scipy.sparse.linalg.SuperLU, optional
        :func:`resvib.matrices.symmetric_factor` of this K, already computed (the model's
        stability check): used for sigma = 0 instead of factoring K again.

    Returns
    -------
    omega2 : ndarray, shape (count,)
        Squared undamped natural frequencies, ascending, rad^2/s^2.
    shapes : ndarray, shape (n, count)
        Mass-normalised mode shapes, one per column (SI, phi^T M phi = 1).

    Raises
    ------
    ResvibError
        If K has a negative eigenvalue (a statically unstable model).
    """
    import scipy.sparse
    import scipy.sparse.linalg

    k_sparse, m_sparse = as_compressed(stiffness), as_compressed(mass)
    n = k_sparse.shape[0]
    diag_k, diag_m = k_sparse.diagonal(), m_sparse.diagonal()
    ratio_scale = float(np.max(np.abs(diag_k) / np.where(diag_m > 0, diag_m, np.inf)))
    ratio_scale = ratio_scale if ratio_scale > 0 else 1.0
    start = np.random.default_rng(0).standard_normal(n)

    def factor(sigma: float, given=None):
        """LU of K - sigma M with symmetric (diagonal) pivoting, and its negative pivots
        (:func:`resvib.matrices.symmetric_factor`: their signs count the eigenvalues below
        sigma); ``given``: that of K, already computed."""
        if given is not None:
            lu, negative = given, 0
        else:
            lu, negative = symmetric_factor(k_sparse if sigma == 0.0 else
                                            (k_sparse - sigma * m_sparse).tocsc())
        probe = lu.solve(m_sparse @ start)
        if not np.all(np.isfinite(probe)):
            raise RuntimeError("singular")
        return lu, negative

    # M x as ARPACK asks for it (twice per iteration): the product alone, without the
    # layers of a sparse matrix wrapped as an operator (the same sums, bit for bit)
    mass_operator = scipy.sparse.linalg.LinearOperator(
        (n, n), matvec=lambda x: m_sparse @ x, dtype=float)

    def solve(sigma: float, lu) -> tuple[np.ndarray, np.ndarray]:
        operator = scipy.sparse.linalg.LinearOperator((n, n), matvec=lu.solve, dtype=float)
        try:
            return scipy.sparse.linalg.eigsh(
                k_sparse, k=count, M=mass_operator, sigma=sigma, which="LM",
                OPinv=operator, v0=start)
        except (scipy.sparse.linalg.ArpackError, scipy.sparse.linalg.ArpackNoConvergence):
            raise ResvibError(
                "the modal analysis did not converge (ARPACK); check the model's values "
                "(lengths, moduli, masses) for absurd magnitudes") from None

    def unstable(negative: int, sigma: float) -> ResvibError:
        return ResvibError(
            f"K has {negative} negative eigenvalue(s) (below {sigma:.6g}): the model is "
            "statically unstable"
        )

    try:
        lu, negative = factor(0.0, stiffness_factor)
        if negative:
            raise RuntimeError("indefinite or singular at sigma = 0")
        values, vectors = solve(0.0, lu)
    except RuntimeError:
        shift = -1e-9 * ratio_scale
        try:
            lu, negative = factor(shift)
        except RuntimeError:
            raise ResvibError("K - sigma M is singular at sigma = 0 and at a small "
                              "negative shift: check the model") from None
        if negative:
            raise unstable(negative, shift) from None
        values, vectors = solve(shift, lu)
        elastic = values[values > 64 * _EPS * ratio_scale]
        if elastic.size and 0.1 * float(elastic.min()) < -shift:
            refined = -0.1 * float(elastic.min())
            values, vectors = solve(refined, factor(refined)[0])
    order = np.argsort(values)
    values, vectors = values[order], vectors[:, order]
    norms = np.sqrt(np.einsum("ij,ij->j", vectors, m_sparse @ vectors))
    vectors = vectors / norms
    # a rigid-body mode is within rounding of zero *and* negligible against the elastic
    # modes found: on an ill-conditioned fine mesh (cond K ~ 1e16) the rounding bound alone
    # would call real low modes rigid
    level = 64 * _EPS * _rounding_level(k_sparse, vectors)
    negligible = np.abs(values) <= 1e-8 * max(float(np.max(np.abs(values))), 0.0)
    values = np.where((np.abs(values) <= level) & negligible, 0.0, values)
    if np.any(values < 0):
        raise _negative_stiffness(float(values.min()))
    return values, vectors


def classical_modal_damping(damping, mass, shapes: np.ndarray) -> np.ndarray | None:
    """c_j = phi_j^T C phi_j if C phi_j = c_j M phi_j for every mode (classical), else None.

    The residual is compared with its rounding scale |C| |phi_j| + |c_j| |M| |phi_j|,
    relative tolerance 1e-8.

    Parameters
    ----------
    damping, mass : ndarray, shape (n, n)
        C and M, SI units.
    shapes : ndarray, shape (n, k)
        Mass-normalised mode shapes phi_j, one per column (SI, phi^T M phi = 1).

    Returns
    -------
    ndarray, shape (k,) or None
        c_j = 2 zeta_j omega_j, 1/s (zeros when C = 0); None if the damping is not
        classical.
    """
    if not np.any(damping.data if scipy.sparse.issparse(damping) else damping):
        return np.zeros(shapes.shape[1])
    c_phi = damping @ shapes
    m_phi = mass @ shapes
    modal = np.einsum("ij,ij->j", shapes, c_phi)
    residual = np.linalg.norm(c_phi - m_phi * modal, axis=0)
    # |C| |phi| >= |C phi| entry by entry: a residual within the tolerance of that lower
    # bound of the scale is within the scale's (the usual case; |C| and |M| not formed)
    lower = np.linalg.norm(c_phi, axis=0) + np.abs(modal) * np.linalg.norm(m_phi, axis=0)
    if np.all(residual <= 1e-8 * lower):
        return modal
    magnitude = np.abs(shapes)
    damping, mass = abs(damping), abs(mass)
    scale = np.linalg.norm(damping @ magnitude, axis=0) + np.abs(modal) * np.linalg.norm(
        mass @ magnitude, axis=0
    )
    if np.all(residual <= 1e-8 * scale):
        return modal
    return None


def modal_from_classical(
    omega2: np.ndarray, modal_damping: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(eigenvalue, zeta, f_d) of q_j'' + c_j q_j' + omega_j^2 q_j = 0, mode by mode.

    zeta_j = c_j / (2 omega_j); an underdamped mode has lambda = -zeta omega + i omega_d,
    f_d = omega sqrt(1 - zeta^2) / (2 pi); an overdamped or critical one the slower real
    root and f_d = 0; a rigid-body mode (omega = 0) lambda = 0 and zeta = NaN.

    Parameters
    ----------
    omega2 : ndarray, shape (k,)
        Squared undamped natural frequencies, rad^2/s^2.
    modal_damping : ndarray, shape (k,)
        c_j = phi_j^T C phi_j, 1/s.

    Returns
    -------
    eigenvalues : ndarray of complex, shape (k,)
        lambda_j, 1/s.
    damping_ratios : ndarray, shape (k,)
        zeta_j, dimensionless (NaN for a rigid-body mode).
    damped_frequencies_hz : ndarray, shape (k,)
        f_jd, Hz.
    """
    omega = np.sqrt(omega2)
    lam = np.zeros(omega.size, dtype=complex)
    zeta = np.full(omega.size, np.nan)
    damped = np.zeros(omega.size)
    for j, (w, c) in enumerate(zip(omega, modal_damping, strict=True)):
        if w == 0.0:
            continue
        z = c / (2.0 * w)
        zeta[j] = z
        if z < 1.0:
            wd = w * np.sqrt(1.0 - z * z)
            lam[j] = complex(-z * w, wd)
            damped[j] = wd / (2 * np.pi)
        else:
            lam[j] = complex(-z * w + w * np.sqrt(z * z - 1.0), 0.0)
    return lam, zeta, damped


def state_eigenvalues_near_zero(mass, damping, stiffness, k: int) -> np.ndarray:
    """About ``k`` eigenvalues of the state matrix nearest 0, by shift-invert eigs.

    The pencil [[0, I], [-K, -C]] x = lambda [[I, 0], [0, M]] x is used, so M^-1 K
    is never formed; the shift is a small negative number if the pencil is singular.

    Parameters
    ----------
    mass, damping, stiffness : array_like or sparse matrix, shape (n, n)
        M, C and K, SI units.
    k : int
        Number of eigenvalues wanted (< 2n - 1).

    Returns
    -------
    ndarray of complex, shape (k,)
        Eigenvalues lambda, 1/s, in the order eigs returns them.

    Raises
    ------
    ResvibError
        If the pencil cannot be factored at any shift tried.
    """
    import scipy.sparse
    import scipy.sparse.linalg

    n = mass.shape[0]
    eye = scipy.sparse.identity(n, format="csc")
    a = scipy.sparse.bmat(
        [[None, eye], [-scipy.sparse.csc_matrix(stiffness), -scipy.sparse.csc_matrix(damping)]],
        format="csc",
    )
    b = scipy.sparse.block_diag([eye, scipy.sparse.csc_matrix(mass)], format="csc")
    start = np.random.default_rng(0).standard_normal(2 * n)
    scale = float(np.max(np.abs(stiffness.diagonal()) / mass.diagonal())) ** 0.5 or 1.0
    for sigma in (0.0, -1e-6 * scale):
        try:
            factor = scipy.sparse.linalg.splu((a - sigma * b).tocsc())
        except RuntimeError:
            continue
        operator = scipy.sparse.linalg.LinearOperator(
            (2 * n, 2 * n), matvec=factor.solve, dtype=float
        )
        values = scipy.sparse.linalg.eigs(
            a, k=k, M=b, sigma=sigma, OPinv=operator, v0=start, return_eigenvectors=False
        )
        return np.asarray(values, dtype=complex)
    raise ResvibError("the state matrix is singular at every shift tried")


def model_modes(model, count: int | None = None, cache: dict | None = None) -> ModalResult:
    """The modal analysis of a linear model (what :meth:`resvib.model.LinearModel.modes`
    returns; see it for the method): the eigensolver each size and count calls for.

    Parameters
    ----------
    model : LinearModel
        The model (SI).
    count : int, optional
        Number of lowest modes wanted (1 ... n); None: every mode.
    cache : dict, optional
        Where results are kept per count (the model's own cache).

    Returns
    -------
    ModalResult
        Frequencies in Hz, ascending.
    """
    cache = {} if cache is None else cache
    n = model.n_dof
    if count is not None:
        if isinstance(count, bool) or not isinstance(count, (int, np.integer)) or not (
            1 <= count <= n
        ):
            raise ResvibError(f"count = {count!r}: must be a whole number 1 ... {n}")
        count = int(count)
    key = "modes" if count is None else ("modes", count)
    if key in cache:
        return cache[key]
    if count is None and model.is_sparse and n > LARGE_MODEL_DOF:
        raise ResvibError(f"{model.name}: a sparse model of {n} DOFs: give the number of "
                          "modes wanted, modes(count)")
    if count is not None and count < n - 1:
        omega2, shapes = shift_invert_modes(model.K, model.M, count,
                                            cache.pop("stiffness_factor", None))
    else:
        omega2, shapes = dense_modes(model.dense_matrices()[2], model.dense_matrices()[0])
        elastic = omega2[omega2 > 0]
        low = min(n - 2, SPLICED_MODES)
        # dense eigh resolves omega^2 to ~eps max(omega^2): where the spectrum spans
        # more than SPLICE_SPAN the lowest modes come from shift-invert instead
        if low >= 1 and (n > LARGE_MODEL_DOF or (
                elastic.size and elastic[-1] > SPLICE_SPAN * elastic[0])):
            omega2_low, shapes_low = shift_invert_modes(model.K, model.M, low)
            omega2[:low], shapes[:, :low] = omega2_low, shapes_low
        if count is not None:
            omega2, shapes = omega2[:count], shapes[:, :count]
    wanted = n if count is None else count
    errors = check_rounding(model.K, shapes, omega2, model.name or "the model")
    natural = np.sqrt(omega2) / (2 * np.pi)
    classical = classical_modal_damping(model.C, model.M, shapes)
    if classical is not None:
        lam, zeta, damped = modal_from_classical(omega2, classical)
    elif wanted == n or 2 * wanted + 2 >= 2 * n - 1:
        spectrum = np.linalg.eigvals(model.state_matrix())
        lam, zeta, damped = modal_from_state_eigenvalues(spectrum, wanted)
        zeta, damped = _unresolved_damping(spectrum, natural, zeta, damped,
                                           model.name or "the model")
    else:
        lam, zeta, damped = modal_from_state_eigenvalues(
            state_eigenvalues_near_zero(model.M, model.C, model.K, 2 * wanted + 2), wanted
        )
    if classical is not None:
        check_modal_damping(model.C, shapes, classical, omega2, model.name or "the model")
    elif np.any(np.where(np.isfinite(zeta), zeta, 0.0) * np.abs(lam) < -_state_rounding(lam)):
        # beyond the eigenvalues' round-off (a zeta of -3e-17 is an undamped mode's)
        j = int(np.flatnonzero(np.where(np.isfinite(zeta), zeta, 0.0) * np.abs(lam)
                               < -_state_rounding(lam))[0])
        warnings.warn(f"{model.name or 'the model'}: mode {j + 1} ({natural[j]:.6g} Hz) has the "
                      f"damping ratio {zeta[j]:.3g} < 0: its state eigenvalue has a positive "
                      "real part, the model gains energy (C is not positive semidefinite)",
                      ResvibWarning, stacklevel=3)
    result = ModalResult(
        natural_frequencies_hz=natural,
        mode_shapes=shapes,
        eigenvalues=lam,
        damping_ratios=zeta,
        damped_frequencies_hz=damped,
        modal_damping=classical,
        rounding_errors=errors,
    )
    cache[key] = result
    return result
