"""Linear second-order models M q'' + C q' + K q = B0 w + B1 w' + B2 w''.

Every system in resvib (chains, beams, links) becomes a :class:`LinearModel`.
Inputs ``w`` are named signals (a base displacement, a force, a joint angle);
the three input matrices let a signal act through springs (B0), dampers (B1)
and inertia (B2). Outputs are named linear combinations of the coordinates.

This module is long because its public functions and classes document every
parameter, return and unit (numpydoc), which the house rules in
``tests/test_docstrings.py`` require.
"""

from __future__ import annotations

import functools
import math
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg
import scipy.sparse

from .errors import ResvibError, check_finite
from .modes import (
    LARGE_MODEL_DOF,
    SPLICE_SPAN,
    SPLICED_MODES,
    ModalResult,
    check_rounding,
    classical_modal_damping,
    dense_modes,
    modal_from_classical,
    modal_from_state_eigenvalues,
    shift_invert_modes,
    state_eigenvalues_near_zero,
)

__all__ = [
    "CONDITION_WARNING", "DENSE_LIMIT", "POLYNOMIAL_TOLERANCE", "SPARSE_CHECK_DOF",
    "TRANSFER_BAND_HZ", "LinearModel", "PolynomialCondition", "PolynomialConditionWarning",
    "accurate_transfer_function", "as_model", "band_frequencies", "coordinate_weights",
    "evaluation_condition", "polynomial_condition", "resonances_hz",
]

#: Largest sparse model (DOFs) given a dense state space; beyond it project on modes.
DENSE_LIMIT = 2000
#: Dense models of at least this many DOFs, mostly zeros, get the sparse structural checks.
SPARSE_CHECK_DOF = 500


#: The frequency band, Hz, over which transfer-function polynomials are judged: their
#: evaluation condition (:func:`evaluation_condition`) and how well they reproduce the
#: direct solves (:meth:`LinearModel.to_transfer_function`).
TRANSFER_BAND_HZ = (0.01, 1.0e4)
#: Evaluation condition number κ (dimensionless) above which printed polynomials carry a
#: warning: evaluated in double precision they keep fewer than 9 of 16 digits there.
CONDITION_WARNING = 1e7
#: Largest relative error (dimensionless) with which polynomials, evaluated in double
#: precision, may reproduce a model's direct-solve frequency response over the band;
#: beyond it :meth:`LinearModel.to_transfer_function` refuses them as meaningless.
POLYNOMIAL_TOLERANCE = 1e-6
#: Points a decade of the band's logarithmic grid (resonances are added to it).
_BAND_POINTS_PER_DECADE = 100


class PolynomialConditionWarning(RuntimeWarning):
    """Polynomials that lose more than :data:`CONDITION_WARNING` in double evaluation."""


def band_frequencies(extra_hz: Sequence[float] | np.ndarray = ()) -> np.ndarray:
    """The grid on which polynomials are judged: the band, log-spaced, plus given points.

    Parameters
    ----------
    extra_hz : sequence of float
        Further frequencies, Hz (resonances); those outside :data:`TRANSFER_BAND_HZ` are
        dropped.

    Returns
    -------
    ndarray
        Ascending frequencies, Hz: 100 a decade over 0.01 Hz - 10 kHz and ``extra_hz``.
    """
    low, high = TRANSFER_BAND_HZ
    decades = math.log10(high / low)
    grid = np.logspace(math.log10(low), math.log10(high),
                       int(round(decades * _BAND_POINTS_PER_DECADE)) + 1)
    extra = np.asarray(extra_hz, dtype=float).reshape(-1)
    extra = extra[np.isfinite(extra) & (extra >= low) & (extra <= high)]
    return np.unique(np.concatenate([grid, extra]))


def evaluation_condition(coefficients: Sequence[float], frequencies_hz) -> np.ndarray:
    """κ(ω) = Σ_k |a_k| ω^k / |p(jω)|: the relative condition of evaluating p at s = jω.

    Horner's rule in double precision returns p(jω) with a relative error of up to about
    2 deg(p) u κ(ω) (u = 2^-53): where κ is 1e7, at most 9 of 16 digits survive. Here
    p(jω) is summed exactly (integer arithmetic on the double coefficients and on ω), so
    κ is right to the last digit even where it exceeds 1/u.

    Parameters
    ----------
    coefficients : sequence of float
        a_d ... a_0, descending powers of s (any units: κ is dimensionless).
    frequencies_hz : float or array of float
        f, Hz (ω = 2 π f).

    Returns
    -------
    ndarray
        κ at each frequency, dimensionless (``inf`` at an exact root).
    """
    a = np.asarray(coefficients, dtype=float).reshape(-1)[::-1]  # ascending
    if not np.all(np.isfinite(a)):
        raise ResvibError("coefficients: must be finite numbers")
    ratios = [float(v).as_integer_ratio() for v in a]
    mantissas = [n for n, _ in ratios]
    shifts = [d.bit_length() - 1 for _, d in ratios]  # a_k = n_k / 2^shift_k
    out = []
    for f in np.atleast_1d(np.asarray(frequencies_hz, dtype=float)).reshape(-1):
        w_num, w_den = float(2.0 * math.pi * f).as_integer_ratio()
        w_shift = w_den.bit_length() - 1
        top = max(shifts[k] + k * w_shift for k in range(len(a)))
        real = imag = total = 0
        power = 1
        for k, (n_k, shift) in enumerate(zip(mantissas, shifts, strict=True)):
            term = n_k * power << (top - shift - k * w_shift)  # a_k ω^k · 2^top, exact
            total += abs(term)
            sign = -1 if k % 4 in (2, 3) else 1  # j^k = 1, j, -1, -j
            if k % 2:
                imag += sign * term
            else:
                real += sign * term
            power *= w_num
        size = real * real + imag * imag
        out.append(math.inf if size == 0 else
                   (0.0 if total == 0 else math.exp(min(
                       math.log(total) - 0.5 * math.log(size), 709.0))))
    return np.asarray(out)


@dataclass(frozen=True)
class PolynomialCondition:
    """The largest evaluation condition of a transfer function's polynomials over the band.

    Attributes
    ----------
    num_max, den_max : float
        max κ(ω) of the numerator and of the denominator over :data:`TRANSFER_BAND_HZ`,
        dimensionless (:func:`evaluation_condition`).
    num_max_frequency_hz, den_max_frequency_hz : float
        Where on the band's grid each maximum lies, Hz.
    """

    num_max: float
    num_max_frequency_hz: float
    den_max: float
    den_max_frequency_hz: float

    @property
    def worst(self) -> tuple[float, float, str]:
        """(κ, frequency in Hz, "num" or "den") of the larger of the two maxima."""
        if self.num_max >= self.den_max:
            return self.num_max, self.num_max_frequency_hz, "num"
        return self.den_max, self.den_max_frequency_hz, "den"

    @property
    def warning(self) -> str | None:
        """One line when κ exceeds :data:`CONDITION_WARNING`, else None."""
        kappa, frequency, which = self.worst
        if not kappa > CONDITION_WARNING:
            return None
        digits = "all" if not math.isfinite(kappa) or kappa >= 2.0**53 else (
            f"up to {math.log10(kappa):.0f}")
        return (f"warning: κ = {kappa:.3g} > {CONDITION_WARNING:.0e} at "
                f"{frequency:.4g} Hz ({which}): evaluated there in double precision these "
                f"polynomials lose {digits} of 16 digits; take frequency responses from "
                "direct solves instead")

    def to_dict(self) -> dict:
        """The maxima and the band as plain numbers (JSON), κ dimensionless, frequencies Hz.

        Returns
        -------
        dict
            ``band_hz``, ``num_max``, ``num_max_frequency_hz``, ``den_max``,
            ``den_max_frequency_hz`` and ``warning`` (None or the one line).
        """
        return {"band_hz": list(TRANSFER_BAND_HZ), "num_max": self.num_max,
                "num_max_frequency_hz": self.num_max_frequency_hz,
                "den_max": self.den_max, "den_max_frequency_hz": self.den_max_frequency_hz,
                "warning": self.warning}

    def __str__(self) -> str:
        low, high = TRANSFER_BAND_HZ
        return (f"evaluation condition κ(ω) = Σ|a_k|ω^k/|p(jω)| over {low:g} Hz - {high:g} "
                f"Hz: num max {self.num_max:.3g} at {self.num_max_frequency_hz:.4g} Hz, "
                f"den max {self.den_max:.3g} at {self.den_max_frequency_hz:.4g} Hz")


def resonances_hz(roots: np.ndarray) -> np.ndarray:
    """|r|/(2π) of the damped roots r (|Re r| >= 1e-8 |r|), Hz: where |p(jω)| dips.

    Roots on the imaginary axis (undamped modes) are left out: at them p(jω) = 0 and
    every form of evaluation, polynomial or direct solve, has an infinite condition.

    Parameters
    ----------
    roots : array of complex
        Roots or poles, 1/s.

    Returns
    -------
    ndarray
        Frequencies, Hz.
    """
    roots = np.asarray(roots, dtype=complex).reshape(-1)
    roots = roots[np.isfinite(roots)]
    size = np.abs(roots)
    keep = (size > 0) & (np.abs(roots.real) >= 1e-8 * size)
    return size[keep] / (2 * np.pi)


def _root_frequencies_hz(coefficients) -> np.ndarray:
    """:func:`resonances_hz` of a polynomial's roots (np.roots), Hz."""
    a = np.trim_zeros(np.asarray(coefficients, dtype=float), "f")
    if a.size < 2:
        return np.zeros(0)
    with np.errstate(all="ignore"):
        return resonances_hz(np.roots(a))


def polynomial_condition(num: Sequence[float], den: Sequence[float],
                         extra_hz: Sequence[float] | np.ndarray = ()) -> PolynomialCondition:
    """Largest κ(ω) of num and den over the band (grid, roots and ``extra_hz``).

    Parameters
    ----------
    num, den : sequence of float
        Descending powers of s (any units).
    extra_hz : sequence of float
        Further frequencies to include, Hz (e.g. the model's damped natural frequencies).

    Returns
    -------
    PolynomialCondition
    """
    found = []
    for poly in (num, den):
        grid = band_frequencies(np.concatenate([
            np.asarray(extra_hz, dtype=float).reshape(-1), _root_frequencies_hz(poly)]))
        kappa = evaluation_condition(poly, grid)
        worst = int(np.argmax(kappa))
        found += [float(kappa[worst]), float(grid[worst])]
    return PolynomialCondition(*found)


@functools.cache
def _accurate_class():
    import control

    class AccurateTransferFunction(control.TransferFunction):
        """A python-control TransferFunction that holds a model's polynomials but is
        evaluated (``__call__``, ``frequency_response``, Bode plots) from direct solves of
        the model, not by Horner's rule on the polynomials. Objects that python-control
        derives from it (``feedback``, products, indexing) are plain TransferFunctions."""

        def horner(self, x, warn_infinite=True):
            evaluate = getattr(self, "_resvib_evaluate", None)
            if evaluate is None:
                return super().horner(x, warn_infinite=warn_infinite)
            values = np.atleast_1d(x).astype(complex, copy=False)
            if values.ndim > 1:
                raise ValueError("input list must be 1D")
            return np.asarray(evaluate(values), dtype=complex).reshape(
                self.noutputs, self.ninputs, values.size)

    AccurateTransferFunction.__module__ = __name__
    return AccurateTransferFunction


def accurate_transfer_function(num, den, evaluate: Callable[[np.ndarray], np.ndarray], *,
                               inputs: Sequence[str] | None = None,
                               outputs: Sequence[str] | None = None):
    """A ``control.TransferFunction`` of the given polynomials that evaluates by ``evaluate``.

    Parameters
    ----------
    num, den : array_like or nested lists
        The polynomials in descending powers of s, SISO (1-D) or MIMO (lists of lists of
        1-D), in the units of the transfer function.
    evaluate : callable
        ``evaluate(s)`` for a 1-D complex array s (1/s) returns the transfer matrix
        there, shape (outputs, inputs, len(s)), from a well-conditioned form (direct
        solves).
    inputs, outputs : sequence of str, optional
        Signal names.

    Returns
    -------
    control.TransferFunction
        Its ``num``/``den`` are the polynomials; calling it, ``frequency_response`` and
        ``bode_plot`` go through ``evaluate``.
    """
    kwargs = {key: list(value) for key, value in (("inputs", inputs), ("outputs", outputs))
              if value is not None}
    tf = _accurate_class()(num, den, **kwargs)
    tf._resvib_evaluate = evaluate
    return tf


def _even(poly_in_u: np.ndarray) -> np.ndarray:
    """p(u) with u = s^2 as a polynomial in s (descending powers, zeros between)."""
    out = np.zeros(2 * len(poly_in_u) - 1)
    out[::2] = poly_in_u
    return out


def _model_response(model: LinearModel, rows: list[int], cols: list[int],
                    s: np.ndarray) -> np.ndarray:
    """Rows/cols of the model's transfer matrix at s by direct solves, shape (p, m, len);
    inf where s is a pole (A(s) exactly singular)."""
    flat = np.asarray(s, dtype=complex).reshape(-1)
    values = np.empty((flat.size, len(rows), len(cols)), dtype=complex)
    for i, si in enumerate(flat):
        try:
            values[i] = model.frequency_response(si)[rows][:, cols]
        except np.linalg.LinAlgError:
            values[i] = complex(np.inf, np.nan)
    return np.moveaxis(values, 0, -1)


def _real_polynomial(roots: np.ndarray) -> np.ndarray:
    """Monic real polynomial from roots closed under conjugation (pairs as quadratics)."""
    roots = np.asarray(roots, dtype=complex)
    scale = np.maximum(np.abs(roots), np.finfo(float).tiny)
    real = roots[np.abs(roots.imag) <= 1e-12 * scale].real
    upper = roots[roots.imag > 1e-12 * scale]
    if real.size + 2 * upper.size != roots.size:  # not closed under conjugation
        return np.real(np.poly(roots)) if roots.size else np.ones(1)
    poly = np.ones(1)
    for r in real:
        poly = np.convolve(poly, [1.0, -r])
    for r in upper:
        poly = np.convolve(poly, [1.0, -2.0 * r.real, r.real * r.real + r.imag * r.imag])
    return poly


def _mostly_zero(*matrices: np.ndarray) -> bool:
    """True when every matrix has at most 5 % non-zero entries."""
    return all(np.count_nonzero(m) <= 0.05 * m.size for m in matrices)


def _as_matrix(name: str, value, shape: tuple[int, int]) -> np.ndarray:
    array = np.array(value, dtype=float)
    if array.ndim == 1 and shape[1] == 1:
        array = array.reshape(-1, 1)
    if array.shape != shape:
        raise ResvibError(f"{name} has shape {array.shape}: must be {shape}")
    if not np.all(np.isfinite(array)):
        raise ResvibError(f"{name} = {array.tolist()}: entries must be finite")
    array.setflags(write=False)
    return array


def _as_sparse(name: str, value, shape: tuple[int, int]) -> scipy.sparse.csr_matrix:
    """A finite sparse CSR matrix of the given shape (read-only use), or raise."""
    matrix = scipy.sparse.csr_matrix(value, dtype=float)
    if matrix.shape != shape:
        raise ResvibError(f"{name} has shape {matrix.shape}: must be {shape}")
    if not np.all(np.isfinite(matrix.data)):
        raise ResvibError(f"{name}: entries must be finite")
    matrix.eliminate_zeros()
    return matrix


def _check_sparse_structure(mass, damping, stiffness) -> None:
    """Symmetry of M, C, K and positive definiteness of M, without forming dense matrices.

    M is factored as L D L^T (sparse LU with symmetric, diagonal pivoting); by Sylvester's
    law its pivots are all positive exactly when M is positive definite. The column
    ordering is COLAMD: a minimum-degree ordering of A + A^T slows down on the few dense
    rows and columns of a model in coordinates relative to its joint frames (a 0.5 mm
    robot's M: 1.5 s against 0.2 s, the same fill to a factor of 2.5).
    """
    import scipy.sparse.linalg

    for label, matrix in (("M", mass), ("K", stiffness), ("C", damping)):
        scale = float(abs(matrix).max()) if matrix.nnz else 0.0
        if matrix.nnz and float(abs(matrix - matrix.T).max()) > 1e-10 * scale:
            raise ResvibError(
                f"{label} is not symmetric: M, C and K must equal their transposes")
    try:
        lu = scipy.sparse.linalg.splu(mass.tocsc(), permc_spec="COLAMD",
                                      diag_pivot_thresh=0.0, options={"SymmetricMode": True})
        pivots = lu.U.diagonal()
        positive = np.array_equal(lu.perm_r, lu.perm_c) and bool(np.all(pivots > 0))
    except RuntimeError:
        positive = False
    if not positive:
        raise ResvibError("M is not positive definite: every coordinate needs mass")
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


def coordinate_weights(spec: str | Sequence[float], n: int) -> tuple[float, ...]:
    """Weights w_i of a sensed signal sum_i w_i q_i over n coordinates.

    Parameters
    ----------
    spec : str or sequence of float
        ``"average"`` (1/n each, the thesis' Figure 2.13), ``"last"`` (the last
        coordinate), or n dimensionless weights (a sequence, or a comma-separated string
        such as ``"0,0,0.5,0.5"``).
    n : int
        Number of coordinates.

    Returns
    -------
    tuple of float
        Dimensionless weights.

    Raises
    ------
    ResvibError
        For an unknown name, a wrong number of weights or a weight that is not finite.
    """
    if isinstance(spec, str):
        key = spec.strip().lower()
        if key == "average":
            return tuple([1.0 / n] * n)
        if key == "last":
            return tuple([0.0] * (n - 1) + [1.0])
        try:
            values = [float(v) for v in key.split(",")]
        except ValueError:
            raise ResvibError(
                f"feedback = {spec!r}: must be 'average', 'last' or {n} comma-separated numbers"
            ) from None
    else:
        try:
            values = [float(v) for v in spec]
        except (TypeError, ValueError):
            raise ResvibError(f"feedback = {spec!r}: must be {n} numbers") from None
    if len(values) != n:
        raise ResvibError(
            f"feedback = {spec!r}: has {len(values)} weights, the model has {n} coordinates"
        )
    return tuple(check_finite(f"feedback[{i}]", v) for i, v in enumerate(values))


def as_model(system) -> LinearModel:
    """The LinearModel of a system: itself, or ``system.linear_model()`` (a Chain, a Beam...).

    Parameters
    ----------
    system : LinearModel or a system
        Anything with a ``linear_model()`` method.

    Returns
    -------
    LinearModel

    Raises
    ------
    ResvibError
        If ``system`` is neither.
    """
    if isinstance(system, LinearModel):
        return system
    build = getattr(system, "linear_model", None)
    if build is None:
        raise ResvibError(f"model = {type(system).__name__}: must be a LinearModel or a "
                          "system with linear_model()")
    return build()


@dataclass(frozen=True)
class LinearModel:
    """A linear time-invariant model M q'' + C q' + K q = B0 w + B1 w' + B2 w''.

    Parameters
    ----------
    M, C, K : array_like, shape (n, n)
        Mass (kg or kg m^2), damping (N s/m) and stiffness (N/m) matrices in SI units.
    B0, B1, B2 : array_like, shape (n, m)
        Input matrices through which the input signals w (and their first and second
        time derivatives) act, SI (generalised force per unit of the input, of its rate
        and of its second rate). Missing ones are zero.
    input_names : sequence of str
        One name per input signal, e.g. ``("z",)`` for a base displacement.
    output_matrix : array_like, shape (p, n), optional
        Named outputs y = output_matrix @ q; defaults to the identity (every coordinate).
        Dimensionless when the outputs are coordinates or their combinations.
    output_names : sequence of str, optional
        One name per output; defaults to the coordinate names.
    coordinate_names : sequence of str, optional
        Names of the generalised coordinates q; default ``q1 ... qn``.
    name : str
        A label for reports.
    output_units : sequence of str, optional
        The SI unit of each output (``"m"``, ``"rad"``); default read from the coordinate
        names (see :meth:`output_unit`). A modal projection keeps its parent's.
    input_units : sequence of str, optional
        The SI unit of each input signal w (``"m"`` for a base displacement, ``"rad"`` for
        a joint angle, ``"N"`` for a force); default unknown (``""``). A modal projection
        keeps its parent's.
    """

    M: np.ndarray
    C: np.ndarray
    K: np.ndarray
    B0: np.ndarray | None = None
    B1: np.ndarray | None = None
    B2: np.ndarray | None = None
    input_names: tuple[str, ...] = ()
    output_matrix: np.ndarray | None = None
    output_names: tuple[str, ...] = ()
    coordinate_names: tuple[str, ...] = ()
    name: str = "model"
    output_units: tuple[str, ...] = ()
    input_units: tuple[str, ...] = ()
    _cache: dict = field(default_factory=dict, init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        sparse = any(scipy.sparse.issparse(m) for m in (self.M, self.C, self.K))
        shape = np.shape(self.M) if not scipy.sparse.issparse(self.M) else self.M.shape
        if len(shape) != 2 or shape[0] != shape[1] or shape[0] == 0:
            raise ResvibError(f"M has shape {shape}: must be a non-empty square matrix")
        n = shape[0]
        set_ = object.__setattr__
        convert = _as_sparse if sparse else _as_matrix
        set_(self, "M", convert("M", self.M, (n, n)))
        set_(self, "C", convert("C", self.C, (n, n)))
        set_(self, "K", convert("K", self.K, (n, n)))
        m = len(self.input_names)
        for key in ("B0", "B1", "B2"):
            value = getattr(self, key)
            set_(self, key, np.zeros((n, m)) if value is None else _as_matrix(key, value, (n, m)))
            getattr(self, key).setflags(write=False)
        coordinates = tuple(self.coordinate_names) or tuple(f"q{i + 1}" for i in range(n))
        if len(coordinates) != n:
            raise ResvibError(f"coordinate_names has {len(coordinates)} names: must have {n}")
        set_(self, "coordinate_names", coordinates)
        if self.output_matrix is None:
            set_(self, "output_matrix", _as_matrix("output_matrix", np.eye(n), (n, n)))
            set_(self, "output_names", tuple(self.output_names) or coordinates)
        else:
            out = np.array(self.output_matrix, dtype=float)
            out = out.reshape(1, -1) if out.ndim == 1 else out
            set_(self, "output_matrix", _as_matrix("output_matrix", out, (out.shape[0], n)))
        if len(self.output_names) != self.output_matrix.shape[0]:
            raise ResvibError(
                f"output_names has {len(self.output_names)} names: "
                f"must have {self.output_matrix.shape[0]} (one per output row)"
            )
        set_(self, "input_names", tuple(self.input_names))
        set_(self, "output_names", tuple(self.output_names))
        set_(self, "output_units", tuple(str(u) for u in self.output_units))
        if self.output_units and len(self.output_units) != len(self.output_names):
            raise ResvibError(f"output_units has {len(self.output_units)} units: must have "
                              f"{len(self.output_names)} (one per output)")
        set_(self, "input_units", tuple(str(u) for u in self.input_units))
        if self.input_units and len(self.input_units) != m:
            raise ResvibError(f"input_units has {len(self.input_units)} units: must have "
                              f"{m} (one per input)")
        if sparse:
            _check_sparse_structure(self.M, self.C, self.K)
            return
        if n >= SPARSE_CHECK_DOF and _mostly_zero(self.M, self.K):
            # a large FE model stored dense: the same checks on its sparse pattern
            matrices = tuple(scipy.sparse.csr_matrix(m) for m in (self.M, self.C, self.K))
            _check_sparse_structure(*matrices)
            self._cache["sparse_mck"] = matrices
            return
        for label, matrix in (("M", self.M), ("K", self.K), ("C", self.C)):
            if not np.allclose(matrix, matrix.T, rtol=1e-10, atol=1e-12 * np.abs(matrix).max()):
                raise ResvibError(
                    f"{label} is not symmetric: M, C and K must equal their transposes"
                )
        try:
            np.linalg.cholesky(self.M)
        except np.linalg.LinAlgError:
            raise ResvibError("M is not positive definite: every coordinate needs mass") from None
        _check_dense_stability(self.M, self.K)

    def state_vector(self, initial_state=None) -> np.ndarray:
        """An initial state [q, q'] checked against the model (zeros for None).

        Parameters
        ----------
        initial_state : array_like, shape (2n,), optional
            [q, q'], SI (m or rad, and per s).

        Returns
        -------
        ndarray, shape (2n,)
            A copy, SI.

        Raises
        ------
        ResvibError
            For a wrong shape or a value that is not finite.
        """
        n = self.n_dof
        if initial_state is None:
            return np.zeros(2 * n)
        try:
            x = np.array(initial_state, dtype=float).reshape(-1)
        except (TypeError, ValueError):
            raise ResvibError(f"initial_state = {initial_state!r}: must be numbers") from None
        if x.shape != (2 * n,):
            raise ResvibError(f"initial_state has shape {np.shape(initial_state)}: must be "
                              f"({2 * n},) = [q, q']")
        if not np.all(np.isfinite(x)):
            raise ResvibError("initial_state: must be finite")
        return x

    # ------------------------------------------------------------------ sizes
    @property
    def n_dof(self) -> int:
        """Number of generalised coordinates n."""
        return self.M.shape[0]

    @property
    def n_inputs(self) -> int:
        """Number of input signals m."""
        return len(self.input_names)

    def input_index(self, name: str) -> int:
        """Index of the input called ``name``.

        Parameters
        ----------
        name : str
            One of ``input_names``.

        Returns
        -------
        int

        Raises
        ------
        ResvibError
            For an unknown name.
        """
        if name not in self.input_names:
            raise ResvibError(f"input = {name!r}: unknown; this model has {list(self.input_names)}")
        return self.input_names.index(name)

    def output_index(self, name: str) -> int:
        """Index of the output called ``name``.

        Parameters
        ----------
        name : str
            One of ``output_names``.

        Returns
        -------
        int

        Raises
        ------
        ResvibError
            For an unknown name.
        """
        if name not in self.output_names:
            raise ResvibError(
                f"output = {name!r}: unknown; this model has {list(self.output_names)}"
            )
        return self.output_names.index(name)

    def output_unit(self, name: str | None = None) -> str:
        """SI unit of an output: ``"m"`` or ``"rad"``.

        The model's ``output_units`` where given; otherwise read from the coordinates the
        output combines: resvib's builders name rotational coordinates ``..._rx``,
        ``..._ry`` and ``..._rz`` (``n3_rz``); every other coordinate is a translation in m
        (``x4``, ``n87_y``, ``nS_ux``). An output made of rotations only is in rad, one of
        translations only in m; a mixture has no single unit (``""``).

        Parameters
        ----------
        name : str, optional
            One of ``output_names``; default the last.

        Returns
        -------
        str
            ``"m"``, ``"rad"`` or ``""``.

        Examples
        --------
        >>> import resvib
        >>> model = resvib.Chain([1, 1], [0.5, 0.5], [100, 100]).linear_model()
        >>> model.output_unit("x2")
        'm'
        """
        index = len(self.output_names) - 1 if name is None else self.output_index(name)
        if self.output_units:
            return self.output_units[index]
        row = np.asarray(self.output_matrix[index])
        used = [self.coordinate_names[i] for i in np.flatnonzero(row.reshape(-1))]
        rotations = [c.rsplit("_", 1)[-1] in ("rx", "ry", "rz") for c in used]
        if rotations and all(rotations):
            return "rad"
        return "" if any(rotations) else "m"

    def input_unit(self, name: str | None = None) -> str:
        """SI unit of an input signal: the model's ``input_units`` entry, else ``""``.

        Parameters
        ----------
        name : str, optional
            One of ``input_names``; default the first.

        Returns
        -------
        str
            E.g. ``"m"`` (a base displacement), ``"rad"`` (a joint angle), ``"N"`` (a
            force); ``""`` where the model does not say.

        Examples
        --------
        >>> import resvib
        >>> resvib.Chain([1, 1], [0.5, 0.5], [100, 100]).linear_model().input_unit("z")
        'm'
        """
        index = 0 if name is None else self.input_index(name)
        return self.input_units[index] if self.input_units else ""

    # ----------------------------------------------------------- state space
    @property
    def is_sparse(self) -> bool:
        """True when M, C and K are stored sparse (large FE models)."""
        return scipy.sparse.issparse(self.M)

    def dense_matrices(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(M, C, K) as dense arrays (SI units), for the dense state-space operations.

        Returns
        -------
        (M, C, K) : ndarray, shape (n, n)
            Mass (kg), damping (N s/m) and stiffness (N/m) matrices.

        Raises
        ------
        ResvibError
            For a sparse model of more than :data:`DENSE_LIMIT` DOFs: project it on its
            lowest modes first (:meth:`modal`).
        """
        if not self.is_sparse:
            return self.M, self.C, self.K
        if self.n_dof > DENSE_LIMIT:
            raise ResvibError(
                f"{self.name}: {self.n_dof} DOFs are too many for a dense state space "
                f"(limit {DENSE_LIMIT}); project the model on its lowest modes with "
                "LinearModel.modal(count)")
        if "dense" not in self._cache:
            self._cache["dense"] = tuple(m.toarray() for m in (self.M, self.C, self.K))
        return self._cache["dense"]

    def state_matrix(self) -> np.ndarray:
        """A of x' = A x + ... with x = [q, q'], shape (2n, 2n), 1/s.

        Returns
        -------
        ndarray, shape (2n, 2n)
            [[0, I], [-M^-1 K, -M^-1 C]]; SI (blocks in 1/s^2 and 1/s). Cached: do not modify it.
        """
        if "A" not in self._cache:
            n = self.n_dof
            mass, damping, stiffness = self.dense_matrices()
            minv_k = np.linalg.solve(mass, stiffness)
            minv_c = np.linalg.solve(mass, damping)
            a = np.zeros((2 * n, 2 * n))
            a[:n, n:] = np.eye(n)
            a[n:, :n] = -minv_k
            a[n:, n:] = -minv_c
            self._cache["A"] = a
        return self._cache["A"]

    def state_space_matrices(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Proper state-space realisation (A, B, C, D) from the inputs w to the outputs y.

        The input derivatives are removed by the change of state p = q - E2 w,
        r = p' - E1 w with E2 = M^-1 B2 and E1 = M^-1 (B1 - C E2), so the state is
        x = [p, r] and y = output_matrix (p + E2 w).

        Returns
        -------
        A : ndarray, shape (2n, 2n)
            State matrix, SI (see :meth:`state_matrix`).
        B : ndarray, shape (2n, m)
            Input matrix, SI (state units per unit of input and second).
        C : ndarray, shape (p, 2n)
            Output matrix [output_matrix, 0], dimensionless for coordinate outputs.
        D : ndarray, shape (p, m)
            Feedthrough output_matrix E2, SI (output units per unit of input).
        """
        n = self.n_dof
        mass, damping, stiffness = self.dense_matrices()
        e2 = np.linalg.solve(mass, self.B2)
        e1 = np.linalg.solve(mass, self.B1 - damping @ e2)
        a = self.state_matrix()
        b = np.vstack([e1, np.linalg.solve(mass, self.B0 - stiffness @ e2 - damping @ e1)])
        c = np.hstack([self.output_matrix, np.zeros_like(self.output_matrix)])
        d = self.output_matrix @ e2
        assert a.shape == (2 * n, 2 * n)
        return a, b, c, d

    def frequency_response(self, s: complex | np.ndarray) -> np.ndarray:
        """Transfer matrix y(s)/w(s) = Cy (s^2 M + s C + K)^-1 (B0 + s B1 + s^2 B2).

        Parameters
        ----------
        s : complex or array of complex
            Laplace variable(s), 1/s.

        Returns
        -------
        ndarray, shape (..., p, m)
        """
        s_arr = np.asarray(s, dtype=complex)
        flat = s_arr.reshape(-1)
        out = np.empty((flat.size, self.output_matrix.shape[0], self.n_inputs), dtype=complex)
        for i, si in enumerate(flat):
            dynamic = si**2 * self.M + si * self.C + self.K
            load = self.B0 + si * self.B1 + si**2 * self.B2
            if self.is_sparse:
                import scipy.sparse.linalg

                solution = scipy.sparse.linalg.splu(dynamic.tocsc()).solve(
                    np.asarray(load, dtype=complex))
            else:
                solution = np.linalg.solve(dynamic, load)
            out[i] = self.output_matrix @ solution
        return out.reshape(s_arr.shape + out.shape[1:])

    def to_statespace(self):
        """The model as a python-control ``StateSpace`` with named inputs and outputs.

        Returns
        -------
        control.StateSpace
            The realisation of :meth:`state_space_matrices` (SI units); states ``q``,
            ``q_dot`` (or ``p_q``, ``r_q`` when inputs act through B1 or B2).
        """
        import control

        a, b, c, d = self.state_space_matrices()
        n = self.n_dof
        if np.any(self.B1) or np.any(self.B2):
            # the realisation's states are p = q - E2 w and r = p' - E1 w, not q and q'
            states = [f"p_{q}" for q in self.coordinate_names] + [
                f"r_{q}" for q in self.coordinate_names
            ]
        else:
            states = [f"{q}" for q in self.coordinate_names] + [
                f"{q}_dot" for q in self.coordinate_names
            ]
        assert len(states) == 2 * n
        return control.ss(
            a, b, c, d,
            inputs=list(self.input_names), outputs=list(self.output_names), states=states,
            name=self.name,
        )

    def set_exact_transfer(self, polynomials: Callable[[int, int], tuple]) -> None:
        """Give this model the exact polynomials of its transfer functions.

        A system that knows them in closed form (a :class:`~resvib.systems.chain.Chain`)
        registers them here, and :meth:`to_transfer_function` uses them instead of the
        system pencil. Models derived from this one (:meth:`with_damping`, :meth:`modal`)
        do not inherit them.

        Parameters
        ----------
        polynomials : callable
            ``polynomials(input_index, output_index)`` returns (num, den) in descending
            powers of s, den monic, SI (output units per unit of the input).
        """
        self._cache["exact_transfer"] = polynomials

    def to_transfer_function(self, input: str | None = None, output: str | None = None):
        """The model as a python-control ``TransferFunction``.

        Parameters
        ----------
        input, output : str, optional
            Restrict to one input and/or one output (by name). Without them the
            full MIMO transfer matrix is returned.

        Returns
        -------
        control.TransferFunction
            SISO for one input and one output, else the transfer matrix; s in rad/s.
            Calling it, its ``frequency_response`` and Bode plots evaluate the model by
            direct solves (:meth:`frequency_response`), not the polynomials.

        Raises
        ------
        ResvibError
            Where a polynomial would be meaningless: its coefficients are beyond double
            range, or evaluated in double precision they do not reproduce the direct
            solves to :data:`POLYNOMIAL_TOLERANCE` everywhere on :data:`TRANSFER_BAND_HZ`
            (checked on the band's grid and at the model's resonances).

        Warns
        -----
        PolynomialConditionWarning
            When a polynomial's evaluation condition κ (:func:`evaluation_condition`)
            exceeds :data:`CONDITION_WARNING` on the band: python-control objects derived
            from this one (``feedback``, products) evaluate the polynomials themselves.

        Notes
        -----
        The polynomials come from the system that built the model where it knows them
        (:meth:`set_exact_transfer`: a chain's continuants, each coefficient within
        1e-14 relative of exact arithmetic); otherwise from the system pencil: the poles
        are the eigenvalues of the state matrix, the zeros the finite generalized
        eigenvalues of the Rosenbrock pencil [[A, B], [C, D]] - s [[I, 0], [0, 0]], and
        the gain matches a direct solve; conjugate pairs are multiplied as real
        quadratics. Such coefficients are as accurate as the eigenvalues, and the
        reproduction check above is what decides whether they are returned: the thesis
        cantilever's 9-DOF beam passes it (its polynomials reproduce the solves to about
        1e-9), models of a hundred DOFs and more are refused (their coefficients span
        hundreds of decades or overflow).
        """
        inputs = range(self.n_inputs) if input is None else [self.input_index(input)]
        outputs = range(self.output_matrix.shape[0]) if output is None else [
            self.output_index(output)]
        inputs, outputs = list(inputs), list(outputs)
        exact = self._cache.get("exact_transfer")
        if exact is None:
            self._check_polynomial_range()
        poles = self._poles()
        resonances = resonances_hz(poles)
        grid = band_frequencies(resonances)
        response = self.frequency_response(2j * np.pi * grid)
        nums = [[None] * len(inputs) for _ in outputs]
        dens = [[None] * len(inputs) for _ in outputs]
        worst = None
        for i, row in enumerate(outputs):
            for j, col in enumerate(inputs):
                if exact is not None:
                    num, den = exact(col, row)
                else:
                    num, den = self._pencil_polynomials(col, row, poles)
                num = np.atleast_1d(np.asarray(num, dtype=float))
                den = np.atleast_1d(np.asarray(den, dtype=float))
                self._check_reproduction(num, den, grid, response[:, row, col], col, row)
                condition = polynomial_condition(num, den, resonances)
                if worst is None or condition.worst[0] > worst[0].worst[0]:
                    worst = (condition, row, col)
                nums[i][j], dens[i][j] = num, den
        names_in = [self.input_names[j] for j in inputs]
        names_out = [self.output_names[i] for i in outputs]
        if worst is not None and worst[0].warning is not None:
            condition, row, col = worst
            warnings.warn(f"{self.name}: {self.output_names[row]}/{self.input_names[col]} "
                          f"{condition.warning}", PolynomialConditionWarning, stacklevel=2)
        evaluate = functools.partial(_model_response, self, outputs, inputs)
        if len(outputs) == 1 and len(inputs) == 1:
            return accurate_transfer_function(nums[0][0], dens[0][0], evaluate,
                                              inputs=names_in, outputs=names_out)
        return accurate_transfer_function(nums, dens, evaluate, inputs=names_in,
                                          outputs=names_out)

    def _poles(self) -> np.ndarray:
        """Eigenvalues of the state matrix, 1/s (cached)."""
        if "poles" not in self._cache:
            self._cache["poles"] = scipy.linalg.eigvals(self.state_matrix())
        return self._cache["poles"]

    def _check_polynomial_range(self) -> None:
        """Refuse before any eigenvalue work when det K / det M (the denominator's constant
        coefficient) is beyond double range: a polynomial would be meaningless."""
        mass, _, stiffness = self.dense_matrices()
        sign_k, log_k = np.linalg.slogdet(stiffness)
        sign_m, log_m = np.linalg.slogdet(mass)
        if sign_k != 0 and sign_m != 0:
            decades = (log_k - log_m) / math.log(10.0)
            if abs(decades) > 300:
                raise ResvibError(
                    f"{self.name}: a polynomial transfer function of {self.n_dof} DOF would be "
                    f"meaningless (its denominator's constant coefficient det K/det M is "
                    f"1e{decades:.0f}, beyond double range); use to_statespace() or "
                    "frequency_response()")

    def _pencil_polynomials(self, col: int, row: int, poles: np.ndarray
                            ) -> tuple[np.ndarray, np.ndarray]:
        """(num, den) of output row / input col from poles, zeros and gain (the pencil).

        Undamped models (C = 0, B1 = 0) are rational in u = s^2: their poles come from
        the symmetric eigenproblem K v = lambda M v, their zeros from the pencil
        [[K, B0], [Cy, 0]] + u [[M, B2], [0, 0]], and both polynomials are even in s.
        Others use the state matrix's eigenvalues and the Rosenbrock pencil of the
        proper realisation.
        """
        mass, damping, stiffness = self.dense_matrices()
        undamped = not np.any(damping) and not np.any(self.B1[:, col])
        if undamped:
            eigen = scipy.linalg.eigh(stiffness, mass, eigvals_only=True)
            roots = -eigen.astype(complex)  # in u = s^2
            size = self.n_dof
            first = np.block([[stiffness, self.B0[:, [col]]],
                              [self.output_matrix[[row]], np.zeros((1, 1))]])
            second = np.zeros_like(first)
            second[:size, :size] = mass
            second[:size, size:] = self.B2[:, [col]]
            alpha, beta = scipy.linalg.eig(first, -second, right=False,
                                           homogeneous_eigvals=True)
        else:
            a, b, c, d = self.state_space_matrices()
            roots = poles
            size = a.shape[0]
            first = np.block([[a, b[:, [col]]], [c[[row]], d[[row]][:, [col]]]])
            second = np.zeros_like(first)
            second[:size, :size] = np.eye(size)
            alpha, beta = scipy.linalg.eig(first, second, right=False,
                                           homogeneous_eigvals=True)
        scale = max(1.0, float(np.max(np.abs(roots)))) if roots.size else 1.0
        finite = np.abs(alpha) < 1e8 * scale * np.abs(beta)
        zeros = alpha[finite] / beta[finite]
        # the gain from a direct solve at a point far from every pole and zero
        radius = math.sqrt(scale) if undamped else scale
        candidates = (radius * np.geomspace(1e-3, 1.0, 7)[:, None]
                      * np.exp(1j * np.array([0.3, 0.45, 0.6]))[None, :]).reshape(-1)
        variable = candidates**2 if undamped else candidates
        both = np.concatenate([roots, zeros])
        distance = (np.min(np.abs(variable[:, None] - both[None, :]), axis=1)
                    / np.abs(variable)) if both.size else np.ones(variable.size)
        best = int(np.argmax(distance))
        value = self.frequency_response(candidates[best])[row, col]
        den = _real_polynomial(roots)
        if value == 0:
            return np.zeros(1), _even(den) if undamped else den
        gain = np.exp(np.log(value) + np.sum(np.log(variable[best] - roots))
                      - np.sum(np.log(variable[best] - zeros)))
        num = gain.real * _real_polynomial(zeros)
        return (_even(num), _even(den)) if undamped else (num, den)

    def _check_reproduction(self, num, den, grid, response, col, row) -> None:
        """Refuse polynomials that do not reproduce the direct solves on the band."""
        label = f"{self.output_names[row]}/{self.input_names[col]}"
        if not (np.all(np.isfinite(num)) and np.all(np.isfinite(den))):
            raise ResvibError(
                f"{self.name}: the polynomial transfer function {label} would be "
                f"meaningless (degree {len(den) - 1}: its coefficients overflow double "
                "range); use to_statespace() or frequency_response()")
        s = 2j * np.pi * grid
        with np.errstate(all="ignore"):
            values = np.polyval(num, s) / np.polyval(den, s)
            size = np.abs(response)
            error = np.where(size > 0, np.abs(values - response) / size,
                             np.where(values == 0, 0.0, np.inf))
        error = np.where(np.isnan(error), np.inf, error)
        worst = int(np.argmax(error))
        if error[worst] > POLYNOMIAL_TOLERANCE:
            raise ResvibError(
                f"{self.name}: the polynomial transfer function {label} (degree "
                f"{len(den) - 1}) would be meaningless: evaluated in double precision it "
                f"reproduces the model's frequency response only to {error[worst]:.1e} "
                f"relative at {grid[worst]:.4g} Hz (allowed {POLYNOMIAL_TOLERANCE:g} over "
                f"{TRANSFER_BAND_HZ[0]:g} Hz - {TRANSFER_BAND_HZ[1]:g} Hz); use "
                "to_statespace() or frequency_response()")

    # -------------------------------------------------------------- modal
    def modes(self, count: int | None = None) -> ModalResult:
        """Undamped and damped modal analysis (eq. 2.26 and the state eigenvalues).

        Parameters
        ----------
        count : int, optional
            Number of lowest modes wanted (1 ... n). Without it every mode is returned.

        Returns
        -------
        ModalResult
            Frequencies in ascending order. Where the damping is classical
            (C phi_j = c_j M phi_j for every mode, e.g. C = 0 or Rayleigh
            C = a M + b K), zeta_j = phi_j^T C phi_j / (2 omega_j) and
            f_jd = f_j sqrt(1 - zeta_j^2), exact for classical damping; otherwise the
            damping ratios and damped frequencies come from the complex eigenvalues of
            the state matrix, which is exact for non-proportional damping as well.

        Notes
        -----
        Small models (n <= ``LARGE_MODEL_DOF``) without ``count`` use dense
        ``scipy.linalg.eigh``. With ``count``, the lowest modes come from
        ``scipy.sparse.linalg.eigsh`` in shift-invert mode about sigma = 0 (a small
        negative shift when K is singular), which stays accurate for ill-conditioned
        beam models with axial and bending DOFs and costs little at thousands of DOF.
        Large models without ``count`` get the whole spectrum from dense ``eigh``
        with its lowest modes replaced by the shift-invert ones. Non-classical
        damping with ``count`` uses sparse ``eigs`` on the state pencil about 0.
        """
        n = self.n_dof
        if count is not None:
            if isinstance(count, bool) or not isinstance(count, (int, np.integer)) or not (
                1 <= count <= n
            ):
                raise ResvibError(f"count = {count!r}: must be a whole number 1 ... {n}")
            count = int(count)
        key = "modes" if count is None else ("modes", count)
        if key in self._cache:
            return self._cache[key]
        if count is None and self.is_sparse and n > LARGE_MODEL_DOF:
            raise ResvibError(f"{self.name}: a sparse model of {n} DOFs: give the number of "
                              "modes wanted, modes(count)")
        if count is not None and count < n - 1:
            omega2, shapes = shift_invert_modes(self.K, self.M, count)
        else:
            omega2, shapes = dense_modes(self.dense_matrices()[2], self.dense_matrices()[0])
            elastic = omega2[omega2 > 0]
            low = min(n - 2, SPLICED_MODES)
            # dense eigh resolves omega^2 to ~eps max(omega^2): where the spectrum spans
            # more than SPLICE_SPAN the lowest modes come from shift-invert instead
            if low >= 1 and (n > LARGE_MODEL_DOF or (
                    elastic.size and elastic[-1] > SPLICE_SPAN * elastic[0])):
                omega2_low, shapes_low = shift_invert_modes(self.K, self.M, low)
                omega2[:low], shapes[:, :low] = omega2_low, shapes_low
            if count is not None:
                omega2, shapes = omega2[:count], shapes[:, :count]
        wanted = n if count is None else count
        errors = check_rounding(self.K, shapes, omega2, self.name or "the model")
        natural = np.sqrt(omega2) / (2 * np.pi)
        classical = classical_modal_damping(self.C, self.M, shapes)
        if classical is not None:
            lam, zeta, damped = modal_from_classical(omega2, classical)
        elif wanted == n or 2 * wanted + 2 >= 2 * n - 1:
            lam, zeta, damped = modal_from_state_eigenvalues(
                np.linalg.eigvals(self.state_matrix()), wanted
            )
        else:
            lam, zeta, damped = modal_from_state_eigenvalues(
                state_eigenvalues_near_zero(self.M, self.C, self.K, 2 * wanted + 2), wanted
            )
        result = ModalResult(
            natural_frequencies_hz=natural,
            mode_shapes=shapes,
            eigenvalues=lam,
            damping_ratios=zeta,
            damped_frequencies_hz=damped,
            modal_damping=classical,
            rounding_errors=errors,
        )
        self._cache[key] = result
        return result

    def modal(self, count: int | None = None) -> tuple[LinearModel, np.ndarray]:
        """The model projected on its ``count`` lowest modes, and the mode shapes.

        Parameters
        ----------
        count : int, optional
            Number of modes kept (1 ... n); without it every mode (the full model in
            modal coordinates).

        Returns
        -------
        (LinearModel, ndarray)
            The modal model, with mass-normalised coordinates ``mode1 ...``: M = I,
            K = diag(omega_j^2) (rad^2/s^2), C = diag(c_j) (1/s), inputs Phi^T B0, Phi^T B1,
            Phi^T B2 and outputs Cy Phi under the same names; and Phi, shape (n, count),
            with q = Phi eta. Cached per count.

        Raises
        ------
        ResvibError
            If the damping is not classical (C phi_j != c_j M phi_j): the modes would
            couple through C, and a diagonal modal model would misrepresent it.

        Notes
        -----
        The modes come from :meth:`modes` (shift-invert about 0 for a few modes of a
        large model, dense otherwise), so a truncated model keeps the lowest modes
        accurately even when the model's frequencies span many decades.
        """
        key = ("modal", count)
        if key in self._cache:
            return self._cache[key]
        result = self.modes(count)
        if result.modal_damping is None:
            raise ResvibError(
                f"{self.name}: the damping is not classical (C phi_j is not c_j M phi_j), "
                "so the model has no diagonal modal form; use Rayleigh damping C = a M + b K"
            )
        shapes = result.mode_shapes
        k = shapes.shape[1]
        omega2 = (2.0 * np.pi * result.natural_frequencies_hz) ** 2
        projected = LinearModel(
            np.eye(k), np.diag(result.modal_damping), np.diag(omega2),
            B0=shapes.T @ self.B0, B1=shapes.T @ self.B1, B2=shapes.T @ self.B2,
            input_names=self.input_names, output_matrix=self.output_matrix @ shapes,
            output_names=self.output_names,
            coordinate_names=tuple(f"mode{j + 1}" for j in range(k)),
            name=f"{self.name} ({k} modes)",
            output_units=tuple(self.output_unit(name) for name in self.output_names),
            input_units=self.input_units,
        )
        self._cache[key] = (projected, shapes)
        return projected, shapes

    @property
    def is_modal(self) -> bool:
        """True when M = I and C, K are diagonal (a model in modal coordinates)."""
        if "is_modal" not in self._cache and self.is_sparse:
            self._cache["is_modal"] = False
        if "is_modal" not in self._cache:
            n = self.n_dof
            diagonal = ~np.eye(n, dtype=bool)
            self._cache["is_modal"] = bool(
                np.array_equal(self.M, np.eye(n)) and not np.any(self.C[diagonal])
                and not np.any(self.K[diagonal]))
        return self._cache["is_modal"]

    def rest_output(self, inputs, output: str | None = None) -> float:
        """Static rest value of an output for constant inputs w (K q = B0 w).

        Parameters
        ----------
        inputs : array_like, shape (m,)
            The constant input values (their SI units).
        output : str, optional
            The output (default the last).

        Returns
        -------
        float
            y_rest in the output's units (m or rad).
        """
        row = self.output_matrix[-1 if output is None else self.output_index(output)]
        load = self.B0 @ np.atleast_1d(np.asarray(inputs, float))
        if self.is_sparse:
            import scipy.sparse.linalg

            q = scipy.sparse.linalg.spsolve(self.K.tocsc(), load)
        else:
            q = np.linalg.solve(self.K, load)
        return float(row @ q)

    def weights(self, sensor: str | Sequence[float] = "average") -> np.ndarray:
        """Weights w of a sensed signal s = w . q on this model's coordinates.

        Parameters
        ----------
        sensor : str or sequence of float
            The name of one of the model's outputs (its output row), or a
            :func:`coordinate_weights` specification (``"average"``, ``"last"``, n
            dimensionless weights).

        Returns
        -------
        ndarray, shape (n,)
            Dimensionless weights, not all zero.
        """
        if isinstance(sensor, str) and sensor in self.output_names:
            return np.array(self.output_matrix[self.output_index(sensor)], dtype=float)
        weights = np.array(coordinate_weights(sensor, self.n_dof), dtype=float)
        if not np.any(weights):
            raise ResvibError(f"sensor = {sensor!r}: the weights must not all be zero")
        return weights

    def half_periods(self) -> np.ndarray:
        """t_jh = 1/(2 f_jd) for every mode, ascending in frequency, s (eq. 2.31).

        Returns
        -------
        ndarray
            Half periods of the damped modes, s.
        """
        return self.modes().half_periods_s

    def with_damping(self, C: Sequence | np.ndarray) -> LinearModel:
        """A copy of this model with another damping matrix (e.g. C = 0).

        Parameters
        ----------
        C : array_like, shape (n, n)
            The new damping matrix, SI (N s/m, or N m s/rad for rotations).

        Returns
        -------
        LinearModel
        """
        return LinearModel(
            self.M, C, self.K, self.B0, self.B1, self.B2, self.input_names,
            self.output_matrix, self.output_names, self.coordinate_names, self.name,
            self.output_units, self.input_units,
        )
