"""Transfer functions of a linear model: its polynomials, how well they evaluate, and a
python-control ``TransferFunction`` that evaluates by direct solves.

Polynomials are kept only where they mean something: :func:`model_transfer_function`
takes them from the system that knows them exactly or from the system pencil (poles,
zeros and gain), refuses them when, evaluated in double precision, they do not reproduce
the model's direct solves on :data:`TRANSFER_BAND_HZ`, and warns when their evaluation
condition κ (:func:`evaluation_condition`) exceeds :data:`CONDITION_WARNING`. The object
it returns (:func:`accurate_transfer_function`) evaluates by the model's direct solves.

Below :mod:`resvib.model`: the model is passed in (its frequency response, matrices and
names), so nothing here imports it.
"""

from __future__ import annotations

import functools
import math
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
import scipy.linalg

from .errors import ResvibError

__all__ = [
    "CONDITION_WARNING", "POLYNOMIAL_TOLERANCE", "TRANSFER_BAND_HZ", "PolynomialCondition",
    "PolynomialConditionWarning", "accurate_transfer_function", "band_frequencies",
    "evaluation_condition", "model_transfer_function", "polynomial_condition",
    "resonances_hz",
]


#: The frequency band, Hz, over which transfer-function polynomials are judged: their
#: evaluation condition (:func:`evaluation_condition`) and how well they reproduce the
#: direct solves (:meth:`resvib.model.LinearModel.to_transfer_function`).
TRANSFER_BAND_HZ = (0.01, 1.0e4)
#: Evaluation condition number κ (dimensionless) above which printed polynomials carry a
#: warning: evaluated in double precision they keep fewer than 9 of 16 digits there.
CONDITION_WARNING = 1e7
#: Largest relative error (dimensionless) with which polynomials, evaluated in double
#: precision, may reproduce a model's direct-solve frequency response over the band;
#: beyond it :meth:`resvib.model.LinearModel.to_transfer_function` refuses them as meaningless.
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


def _model_response(model, rows: list[int], cols: list[int],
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


def model_transfer_function(model, input: str | None = None, output: str | None = None, *,
                            poles: Callable[[], np.ndarray],
                            exact: Callable[[int, int], tuple] | None = None):
    """A model's transfer function with checked polynomials (what
    :meth:`resvib.model.LinearModel.to_transfer_function` returns).

    Parameters
    ----------
    model : LinearModel
        The model (SI units).
    input, output : str, optional
        Restrict to one input and/or one output (by name).
    poles : callable
        ``poles()`` returns the eigenvalues of the model's state matrix, 1/s (called after
        the range check, so a hopeless model costs no eigenvalue work).
    exact : callable, optional
        ``exact(input_index, output_index)`` returns the exact (num, den) where the system
        knows them (:meth:`~resvib.model.LinearModel.set_exact_transfer`); None: the
        polynomials come from the system pencil.

    Returns
    -------
    control.TransferFunction
        SISO for one input and one output, else the transfer matrix, in the model's
        output units per unit of its inputs; s in rad/s. It evaluates by direct solves.

    Raises
    ------
    ResvibError
        Where a polynomial would be meaningless (see the model's method).

    Warns
    -----
    PolynomialConditionWarning
        When a polynomial's evaluation condition exceeds :data:`CONDITION_WARNING`.

    Notes
    -----
    Without ``exact`` the poles are the eigenvalues of the state matrix, the zeros the
    finite generalized eigenvalues of the Rosenbrock pencil [[A, B], [C, D]] - s [[I, 0],
    [0, 0]], and the gain matches a direct solve; conjugate pairs are multiplied as real
    quadratics. Such coefficients are as accurate as the eigenvalues, and the
    reproduction check is what decides whether they are returned.
    """
    inputs = range(model.n_inputs) if input is None else [model.input_index(input)]
    outputs = range(model.output_matrix.shape[0]) if output is None else [
        model.output_index(output)]
    inputs, outputs = list(inputs), list(outputs)
    if exact is None:
        _check_polynomial_range(model)
    roots = poles()
    resonances = resonances_hz(roots)
    grid = band_frequencies(resonances)
    response = model.frequency_response(2j * np.pi * grid)
    nums = [[None] * len(inputs) for _ in outputs]
    dens = [[None] * len(inputs) for _ in outputs]
    worst = None
    for i, row in enumerate(outputs):
        for j, col in enumerate(inputs):
            if exact is not None:
                num, den = exact(col, row)
            else:
                num, den = _pencil_polynomials(model, col, row, roots)
            num = np.atleast_1d(np.asarray(num, dtype=float))
            den = np.atleast_1d(np.asarray(den, dtype=float))
            _check_reproduction(model, num, den, grid, response[:, row, col], col, row)
            condition = polynomial_condition(num, den, resonances)
            if worst is None or condition.worst[0] > worst[0].worst[0]:
                worst = (condition, row, col)
            nums[i][j], dens[i][j] = num, den
    names_in = [model.input_names[j] for j in inputs]
    names_out = [model.output_names[i] for i in outputs]
    if worst is not None and worst[0].warning is not None:
        condition, row, col = worst
        # stacklevel 3: the warning names the caller of LinearModel.to_transfer_function
        warnings.warn(f"{model.name}: {model.output_names[row]}/{model.input_names[col]} "
                      f"{condition.warning}", PolynomialConditionWarning, stacklevel=3)
    evaluate = functools.partial(_model_response, model, outputs, inputs)
    if len(outputs) == 1 and len(inputs) == 1:
        return accurate_transfer_function(nums[0][0], dens[0][0], evaluate,
                                          inputs=names_in, outputs=names_out)
    return accurate_transfer_function(nums, dens, evaluate, inputs=names_in,
                                      outputs=names_out)


def _check_polynomial_range(model) -> None:
    """Refuse before any eigenvalue work when det K / det M (the denominator's constant
    coefficient) is beyond double range: a polynomial would be meaningless."""
    mass, _, stiffness = model.dense_matrices()
    sign_k, log_k = np.linalg.slogdet(stiffness)
    sign_m, log_m = np.linalg.slogdet(mass)
    if sign_k != 0 and sign_m != 0:
        decades = (log_k - log_m) / math.log(10.0)
        if abs(decades) > 300:
            raise ResvibError(
                f"{model.name}: a polynomial transfer function of {model.n_dof} DOF would be "
                f"meaningless (its denominator's constant coefficient det K/det M is "
                f"1e{decades:.0f}, beyond double range); use to_statespace() or "
                "frequency_response()")

def _pencil_polynomials(model, col: int, row: int, poles: np.ndarray
                        ) -> tuple[np.ndarray, np.ndarray]:
    """(num, den) of output row / input col from poles, zeros and gain (the pencil).

    Undamped models (C = 0, B1 = 0) are rational in u = s^2: their poles come from
    the symmetric eigenproblem K v = lambda M v, their zeros from the pencil
    [[K, B0], [Cy, 0]] + u [[M, B2], [0, 0]], and both polynomials are even in s.
    Others use the state matrix's eigenvalues and the Rosenbrock pencil of the
    proper realisation.
    """
    mass, damping, stiffness = model.dense_matrices()
    undamped = not np.any(damping) and not np.any(model.B1[:, col])
    if undamped:
        eigen = scipy.linalg.eigh(stiffness, mass, eigvals_only=True)
        roots = -eigen.astype(complex)  # in u = s^2
        size = model.n_dof
        first = np.block([[stiffness, model.B0[:, [col]]],
                          [model.output_row(row)[None, :], np.zeros((1, 1))]])
        second = np.zeros_like(first)
        second[:size, :size] = mass
        second[:size, size:] = model.B2[:, [col]]
        alpha, beta = scipy.linalg.eig(first, -second, right=False,
                                       homogeneous_eigvals=True)
    else:
        a, b, c, d = model.state_space_matrices()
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
    value = model.frequency_response(candidates[best])[row, col]
    den = _real_polynomial(roots)
    if value == 0:
        return np.zeros(1), _even(den) if undamped else den
    gain = np.exp(np.log(value) + np.sum(np.log(variable[best] - roots))
                  - np.sum(np.log(variable[best] - zeros)))
    num = gain.real * _real_polynomial(zeros)
    return (_even(num), _even(den)) if undamped else (num, den)

def _check_reproduction(model, num, den, grid, response, col, row) -> None:
    """Refuse polynomials that do not reproduce the direct solves on the band."""
    label = f"{model.output_names[row]}/{model.input_names[col]}"
    if not (np.all(np.isfinite(num)) and np.all(np.isfinite(den))):
        raise ResvibError(
            f"{model.name}: the polynomial transfer function {label} would be "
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
            f"{model.name}: the polynomial transfer function {label} (degree "
            f"{len(den) - 1}) would be meaningless: evaluated in double precision it "
            f"reproduces the model's frequency response only to {error[worst]:.1e} "
            f"relative at {grid[worst]:.4g} Hz (allowed {POLYNOMIAL_TOLERANCE:g} over "
            f"{TRANSFER_BAND_HZ[0]:g} Hz - {TRANSFER_BAND_HZ[1]:g} Hz); use "
            "to_statespace() or frequency_response()")
