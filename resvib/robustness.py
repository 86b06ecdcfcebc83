"""Robustness of a move to frequency error, in closed form, mode by mode.

After a rest-to-rest move the judged output's deviation from rest is a free decay,
``y(t) - y_rest = sum_k r_k eta_k e^{lambda_k (t - t_m)}``, with the state
eigenvalues lambda_k of the model, the output coefficients r_k (the output row on the
eigenvectors; times lambda_k^2 for the acceleration) and the modal deviation
``eta = V^-1 (x(t_m) - x_rest)`` that :class:`~resvib.solvers.modal.ModalSolver` computes
in closed form. Integrating the input by parts, ``eta_k = P_k J(lambda_k)``: a
participation ``P_k`` of the model times the profile's spectrum
``J(lambda) = int v(tau) e^{lambda (t_m - tau)} d tau`` (v the velocity of the input).
For a unit step, J = d0; so ``|J(lambda_k)| / |d0|`` is the *percentage residual
vibration* of mode k that the input-shaping literature uses (for a shaped step it is
the shaper's V(f), :meth:`resvib.shaping.Shaper.residual`).

A frequency error is a real machine whose modes are ``s = 1 + e`` times faster than the
model's, with the same damping ratios and shapes:

- **all modes** (``mode=None``): the model with ``M, s C, s^2 K`` (and the input's
  stiffness and damping loads scaled alike) under a profile equals the nominal model
  under the profile stretched ``s`` times in time, on a window ``s T``; the curve is
  exact for every model;
- **one mode j**: the eigenvalue pair of mode j becomes ``s lambda_j`` and its deviation
  that of the stretched profile, ``P_j J(s lambda_j)``; the other modes keep theirs.
  For classical (e.g. modal or Rayleigh) damping this is exactly the model whose mode j
  has its stiffness scaled by s^2 and its damping by s.

The window energy ``int_0^T |sum_k r_k eta_k e^{lambda_k t}|^2 dt`` is the quadratic form
of :func:`~resvib.solvers.modal.window_energy` with the scaled eigenvalues. No time
stepping anywhere: a 61-point curve of a 4-mode model costs about a millisecond.

This room of the design layer imports the motion, the solvers and :mod:`resvib.design`.
This module is long because the curve and the engine behind it document every quantity
with its unit and the result prints, plots and serialises itself.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import brentq

from .design import _solver, motion_setup
from .errors import ResvibError, check_positive
from .motion import MotionProfile, MotionSetup
from .notation import profile_from_notation
from .signals import PiecewiseBatch, PiecewisePolynomial
from .solvers.modal import phi
from .text import column, rate_unit

__all__ = ["ModalResidual", "RobustnessCurve", "as_profile", "check_errors", "robustness",
           "stretch"]

_BAND_GRID = np.geomspace(0.02, 10.0, 601)  # frequency ratios s searched for band edges
_WORST_POINTS = 41  # points of the +-delta band on which the worst residual is taken


def stretch(signal: PiecewisePolynomial, factor: float) -> PiecewisePolynomial:
    """The signal slowed down ``factor`` times: ``p(t / factor)``.

    Parameters
    ----------
    signal : PiecewisePolynomial
        A position (m or rad) of time (s).
    factor : float
        s > 0, dimensionless.

    Returns
    -------
    PiecewisePolynomial
        Breaks times s (s), coefficient k divided by s^k.
    """
    factor = check_positive("factor", factor)
    powers = factor ** -np.arange(signal.coefficients.shape[1])
    return PiecewisePolynomial(signal.breaks * factor, signal.coefficients * powers,
                               before=signal.before)


def _trimmed(signal: PiecewisePolynomial, end: float) -> PiecewisePolynomial:
    """The signal with one final hold piece from ``end`` (the end of the motion) on.

    A shaped profile carries breaks after its motion (the shifted nominal ends of the
    holds); the closed form's window starts at the last piece, so it must start at t_m.
    """
    tol = 1e-12 * max(1.0, abs(end))
    keep = int(np.searchsorted(signal.breaks, end - tol, side="left"))
    if keep < 1:
        raise ResvibError("the profile has no motion before its end")
    value = float(signal(end))
    hold = np.zeros((1, signal.coefficients.shape[1]))
    hold[0, 0] = value
    breaks = np.concatenate([signal.breaks[:keep], [end, end + max(end, 1.0)]])
    return PiecewisePolynomial(breaks, np.vstack([signal.coefficients[:keep], hold]),
                               before=signal.before)


def as_profile(profile, setup: MotionSetup, distance: float) -> MotionProfile:
    """A notation string as its trapezoid (of ``distance``), or a profile unchanged.

    Parameters
    ----------
    profile : str or motion profile
        The thesis notation (``"[*,0,2t1h,2]"``) or a profile with ``as_piecewise()``.
    setup : MotionSetup
        For the notation's half periods.
    distance : float
        Travel of the trapezoid built from a notation, m or rad.

    Returns
    -------
    motion profile
    """
    if isinstance(profile, str):
        return profile_from_notation(profile, distance, setup.half_periods)
    piecewise = getattr(profile, "as_piecewise", None)
    if not callable(piecewise) or piecewise() is None:
        raise ResvibError(f"profile = {profile!r}: must be a notation or a piecewise "
                          "polynomial motion profile")
    return profile


def check_errors(errors) -> np.ndarray:
    """Frequency errors e (fractions), checked: finite, each above -1 (s = 1 + e > 0).

    Parameters
    ----------
    errors : float or array_like
        Relative frequency errors, dimensionless (-0.1 is 10 % low).

    Returns
    -------
    ndarray
        Dimensionless, 1-D.

    Raises
    ------
    ResvibError
        Naming the first value that breaks the rule.
    """
    values = np.atleast_1d(np.asarray(errors, dtype=float)).ravel()
    if values.size == 0 or not np.all(np.isfinite(values)):
        raise ResvibError(f"errors = {errors!r}: must be finite numbers")
    bad = values <= -1.0
    if np.any(bad):
        raise ResvibError(f"frequency error = {values[bad][0]:g}: must be above -1 (-100 %, "
                          "a machine with no stiffness)")
    return values


class ModalResidual:
    """The residual vibration of one setup's judged output, factorised mode by mode.

    Parameters
    ----------
    setup : MotionSetup
        What is moved (see :func:`resvib.design.motion_setup`).
    travel : float or sequence of float
        Travel of every driven input, m or rad.
    t_res : float
        Residual window T after the move, s.

    Attributes
    ----------
    eigenvalues : ndarray of complex
        The state eigenvalues lambda_k, 1/s.
    mode_numbers : ndarray of int
        The mode (1-based, oscillating pairs by |lambda|) each eigenvalue belongs to.
    participation : ndarray of complex
        P_k with eta_k = P_k J(lambda_k), state units per (m or rad).
    output_coefficients : ndarray of complex
        r_k: the judged output's displacement per unit of modal coordinate k (output
        units per state unit).
    output_row : ndarray
        The judged output's row on the coordinates (dimensionless weights).
    weights : dict of str to float
        The travel of every driven input, m or rad.
    distance : float
        Travel of the profile fed to the solver, m or rad (1 where several inputs move:
        their travels are then in the solver's load mix).
    """

    def __init__(self, setup: MotionSetup, travel, t_res: float = 4.0) -> None:
        self.setup = setup
        self.t_res = check_positive("t_res", t_res)
        weights = self.weights = setup.weights(travel)
        self.solver, row = _solver(setup, weights)
        self.distance = next(iter(weights.values())) if len(weights) == 1 else 1.0
        lam, vec, vec_inv = self.solver.full
        n = setup.model.n_dof
        self.eigenvalues = lam
        self._vec_inv = vec_inv
        self.output_row = row
        self.output_coefficients = row @ vec[:n]  # r_k of the displacement
        upper = np.flatnonzero(lam.imag >= 0)
        order = upper[np.argsort(np.abs(lam[upper]), kind="stable")]
        numbers = np.zeros(lam.size, dtype=int)
        for number, k in enumerate(order, 1):
            numbers[k] = number
            if lam[k].imag > 0:
                partner = np.argmin(np.abs(lam - lam[k].conj()))
                numbers[partner] = number
        self.mode_numbers = numbers
        self._first = {int(numbers[k]): int(k) for k in order}
        modal_g = vec_inv @ self.solver.g
        self.participation = modal_g[:, 0] / lam + modal_g[:, 1] + modal_g[:, 2] * lam

    @property
    def n_modes(self) -> int:
        """Number of modes (oscillating pairs and real eigenvalues)."""
        return len(self._first)

    def first_index(self, mode: int) -> int:
        """Index of mode j's eigenvalue with Im >= 0 in :attr:`eigenvalues`.

        Parameters
        ----------
        mode : int
            1-based.

        Returns
        -------
        int
        """
        return self._first[self.check_modes([mode])[0]]

    def check_modes(self, modes: Sequence[int] | None) -> tuple[int, ...]:
        """The modes asked for, checked against those the model has.

        Parameters
        ----------
        modes : sequence of int, optional
            1-based mode numbers (default all).

        Returns
        -------
        tuple of int
        """
        if modes is None:
            return tuple(range(1, self.n_modes + 1))
        out = []
        for mode in modes:
            if isinstance(mode, bool) or not isinstance(mode, (int, np.integer)) or not (
                    1 <= mode <= self.n_modes):
                raise ResvibError(f"mode = {mode!r}: the model {self.setup.model.name!r} has "
                                  f"modes 1..{self.n_modes}")
            out.append(int(mode))
        return tuple(sorted(set(out)))

    def frequency_hz(self, mode: int) -> float:
        """Undamped natural frequency |lambda_j| / (2 pi) of mode j, Hz.

        Parameters
        ----------
        mode : int
            1-based.

        Returns
        -------
        float
            Hz.
        """
        return float(abs(self.eigenvalues[self._first[self.check_modes([mode])[0]]])
                     / (2 * math.pi))

    def damping_ratio(self, mode: int) -> float:
        """Damping ratio -Re(lambda_j)/|lambda_j| of mode j, dimensionless.

        Parameters
        ----------
        mode : int
            1-based.

        Returns
        -------
        float
            Dimensionless.
        """
        lam = self.eigenvalues[self._first[self.check_modes([mode])[0]]]
        return float(-lam.real / abs(lam))

    def signal(self, profile) -> tuple[MotionProfile, PiecewisePolynomial]:
        """The profile of the first driven input and the signal the solver is fed.

        Parameters
        ----------
        profile : str or motion profile
            See :func:`robustness`.

        Returns
        -------
        (profile, signal)
            The motion profile (travel of the first input, m or rad) and its position
            scaled to :attr:`distance` (m or rad).
        """
        first = next(iter(self.weights.values()))
        move = as_profile(profile, self.setup, first)
        if abs(move.distance - first) > 1e-9 * max(1.0, abs(first)):
            raise ResvibError(f"profile distance = {move.distance!r}: must be the travel of "
                              f"the first driven input ({first!r})")
        piecewise = _trimmed(move.as_piecewise(), float(move.start + move.t_move))
        factor = self.distance / first if first else 1.0
        return move, PiecewisePolynomial(piecewise.breaks, piecewise.coefficients * factor,
                                         before=piecewise.before * factor)

    def deviation(self, signal: PiecewisePolynomial, factors) -> np.ndarray:
        """Modal deviation eta = V^-1 (x(t_m) - x_rest) of the signal stretched by each
        factor (:func:`stretch`), shape (B, 2n).

        Parameters
        ----------
        signal : PiecewisePolynomial
            Position (m or rad) from rest, ending in a constant hold.
        factors : array_like, shape (B,)
            Time-stretch factors s > 0, dimensionless.

        Returns
        -------
        ndarray of complex
            State units (SI).
        """
        if np.any(signal.coefficients[-1, 1:]):
            raise ResvibError("the last piece of the profile must be a constant hold")
        s = np.atleast_1d(np.asarray(factors, dtype=float))
        powers = s[:, None] ** -np.arange(signal.coefficients.shape[1])
        batch = PiecewiseBatch(s[:, None] * signal.breaks,
                               signal.coefficients[None] * powers[:, None, :],
                               np.full(s.size, signal.before))
        state = self.solver.motion_end_state(batch) - self.solver.rest_state(
            batch.coefficients[:, -1, 0])
        return state @ self._vec_inv.T

    def energy(self, eta: np.ndarray, scales: np.ndarray, modes: Sequence[int] | None = None
               ) -> tuple[np.ndarray, np.ndarray]:
        """Window energies of displacement and acceleration for modal deviations.

        Parameters
        ----------
        eta : ndarray, shape (B, 2n)
            Modal deviations, SI.
        scales : ndarray, shape (B, 2n)
            Frequency factor s_k of every eigenvalue (lambda_k -> s_k lambda_k),
            dimensionless.
        modes : sequence of int, optional
            Keep only these modes (default all).

        Returns
        -------
        (displacement, acceleration) : ndarrays of shape (B,)
            int_0^T (y - y_rest)^2 dt and int_0^T y''^2 dt (output units squared times s,
            and per s^3).
        """
        keep = np.isin(self.mode_numbers, self.check_modes(modes))
        lam = scales * self.eigenvalues
        g = np.where(keep, eta * self.output_coefficients, 0.0)
        kernel = self.t_res * phi(1, (lam.conj()[:, :, None] + lam[:, None, :]) * self.t_res)
        out = []
        for factor in (1.0, lam**2):
            h = g * factor
            out.append(np.maximum(np.einsum("bi,bij,bj->b", h.conj(), kernel, h,
                                            optimize=True).real, 0.0))
        return out[0], out[1]

    def curve(self, signal: PiecewisePolynomial, errors, mode: int | None = None,
              modes: Sequence[int] | None = None, rms: bool = True) -> dict[str, np.ndarray]:
        """Residual RMS and residual vibration against frequency error.

        Parameters
        ----------
        signal : PiecewisePolynomial
            The position of the move (m or rad), from rest at t = 0, ending in a hold.
        errors : array_like
            Frequency errors e, s = 1 + e, dimensionless.
        mode : int, optional
            Scale only this mode (default all).
        modes : sequence of int, optional
            Modes whose residual counts (default all).
        rms : bool
            Compute the RMS (False: the residual vibration alone, which needs no window
            energy).

        Returns
        -------
        dict of ndarray
            ``rms_displacement`` (output units), ``rms_acceleration`` (output units per
            s^2) (where ``rms``) and ``residual_vibration`` (B, modes):
            |J(s lambda_k)| / |d0| of every mode at its (scaled or not) frequency,
            dimensionless.
        """
        s = 1.0 + check_errors(errors)
        eta = self.deviation(signal, s)
        scales = np.repeat(s[:, None], self.eigenvalues.size, axis=1)
        if mode is not None:
            target = self.mode_numbers == self.check_modes([mode])[0]
            nominal = self.deviation(signal, [1.0])
            eta = np.where(target, eta, nominal)
            scales = np.where(target, scales, 1.0)
        upper = [self._first[j] for j in range(1, self.n_modes + 1)]
        vibration = np.abs(eta[:, upper]) / (np.abs(self.participation[upper])
                                             * abs(self.distance))
        if not rms:
            return {"residual_vibration": vibration}
        energy_d, energy_a = self.energy(eta, scales, modes)
        return {"rms_displacement": np.sqrt(energy_d / self.t_res),
                "rms_acceleration": np.sqrt(energy_a / self.t_res),
                "residual_vibration": vibration}

    def band(self, signal: PiecewisePolynomial, tolerance: float, mode: int = 1,
             measure: str = "residual_vibration", modes: Sequence[int] | None = None
             ) -> tuple[float, float]:
        """Frequency errors (low, high) bounding the band around 0 where a measure stays
        at or below ``tolerance``.

        Parameters
        ----------
        signal : PiecewisePolynomial
            The move's position, m or rad.
        tolerance : float
            For ``residual_vibration`` a fraction in (0, 1) (dimensionless); for an RMS
            measure a value in the output's units (per s^2 for the acceleration).
        mode : int
            The mode whose residual vibration is measured (``residual_vibration``), or
            the mode scaled (an RMS measure scales all modes when ``mode`` is 0).
        measure : {"residual_vibration", "rms_displacement", "rms_acceleration"}
            What must stay within the tolerance.
        modes : sequence of int, optional
            Modes whose RMS counts (default all).

        Returns
        -------
        (low, high) : float
            Dimensionless frequency errors, ``-inf``/``inf`` where the band reaches the
            end of the searched ratios s = 0.02 ... 10 (open); (0, 0) where the measure
            exceeds the tolerance at the nominal frequency.
        """
        tolerance = check_positive("tolerance", tolerance)
        if measure == "residual_vibration" and tolerance >= 1.0:
            raise ResvibError(f"tolerance = {tolerance!r}: must be below 1 (a fraction of "
                              "the residual of a step)")
        if measure not in ("residual_vibration", "rms_displacement", "rms_acceleration"):
            raise ResvibError(f"measure = {measure!r}: must be residual_vibration, "
                              "rms_displacement or rms_acceleration")
        scaled = None if (measure != "residual_vibration" and mode == 0) else mode
        column = self.check_modes([mode])[0] - 1 if measure == "residual_vibration" else None

        def value(ratios: np.ndarray) -> np.ndarray:
            result = self.curve(signal, ratios - 1.0, scaled, modes,
                                rms=measure != "residual_vibration")[measure]
            return result[:, column] if column is not None else result

        grid = np.unique(np.concatenate([_BAND_GRID, [1.0]]))
        centre = int(np.searchsorted(grid, 1.0))
        values = value(grid) - tolerance
        if values[centre] > 0:
            return 0.0, 0.0

        def root(a: float, b: float) -> float:
            return brentq(lambda r: float(value(np.array([r]))[0] - tolerance), a, b,
                          xtol=1e-12, rtol=1e-10)

        above = np.flatnonzero(values[centre:] > 0)
        below = np.flatnonzero(values[:centre] > 0)
        high = math.inf if above.size == 0 else root(grid[centre + above[0] - 1],
                                                      grid[centre + above[0]]) - 1.0
        low = -math.inf if below.size == 0 else root(grid[below[-1]], grid[below[-1] + 1]) - 1.0
        return low, high


@dataclass(frozen=True, eq=False)
class RobustnessCurve:
    """Residual vibration of one move against the error of the model's frequencies.

    Attributes
    ----------
    label : str
        The move (its notation or method).
    errors : ndarray
        Frequency errors e (the machine's frequencies are 1 + e times the model's),
        dimensionless.
    rms_displacement, rms_acceleration : ndarray
        Residual window RMS of y - y_rest (output units: m or rad) and of y'' (per s^2).
    residual_vibration : ndarray, shape (errors, modes)
        |J(s lambda_k)| / |d0| of every mode, dimensionless (a fraction of a step's).
    mode : int or None
        The mode whose frequency is in error (None: all modes).
    t_move : float
        Duration of the move, s.
    tolerance : float
        V of :attr:`band`, dimensionless.
    band : tuple of float
        Frequency errors (low, high) between which mode ``band_mode``'s residual
        vibration stays at or below ``tolerance`` (dimensionless; +-inf where open).
    band_mode : int
        The mode of :attr:`band`.
    output : str
        The judged output.
    frequencies_hz : tuple of float
        Undamped natural frequencies of the modes, Hz.
    output_unit : str
        The judged output's unit (``m`` or ``rad``; ``""`` where not known).
    """

    label: str
    errors: np.ndarray
    rms_displacement: np.ndarray
    rms_acceleration: np.ndarray
    residual_vibration: np.ndarray
    mode: int | None
    t_move: float
    tolerance: float
    band: tuple[float, float]
    band_mode: int = 1
    output: str = ""
    frequencies_hz: tuple[float, ...] = field(default=(), repr=False)
    output_unit: str = ""

    @property
    def width(self) -> float:
        """float: Insensitivity width high - low of :attr:`band`, dimensionless (inf if open)."""
        return float(self.band[1] - self.band[0])

    def to_dict(self) -> dict:
        """The ``resvib robustness --json`` schema.

        Returns
        -------
        dict
            ``label``, ``errors`` (dimensionless), both RMS lists (output units, per s^2),
            ``residual_vibration`` (per mode, dimensionless), ``mode``, ``t_move`` (s),
            ``tolerance``, ``band`` and ``width`` (dimensionless; None where open).
        """
        def finite(value: float) -> float | None:
            return float(value) if math.isfinite(value) else None

        return {"label": self.label, "output": self.output, "mode": self.mode,
                "t_move": self.t_move, "frequencies_hz": list(self.frequencies_hz),
                "errors": self.errors.tolist(),
                "rms_displacement": self.rms_displacement.tolist(),
                "rms_acceleration": self.rms_acceleration.tolist(),
                "residual_vibration": self.residual_vibration.T.tolist(),
                "tolerance": self.tolerance, "band_mode": self.band_mode,
                "band": [finite(v) for v in self.band], "width": finite(self.width)}

    def table(self) -> tuple[list[str], list[list[float]]]:
        """(header, rows) of ``resvib robustness --csv``: one row per frequency error.

        Returns
        -------
        header : list of str
            ``error`` (a fraction, dimensionless), ``rms_displacement_m`` and
            ``rms_acceleration_m_s2`` (the output's unit, and per s^2).
        rows : list of list of float
            One row per error: the error (dimensionless), the RMS in the output's unit
            and in that unit per s^2.
        """
        unit = self.output_unit
        header = ["error", column("rms_displacement", unit),
                  column("rms_acceleration", rate_unit(unit, 2))]
        return header, [[float(e), float(d), float(a)] for e, d, a in zip(
            self.errors, self.rms_displacement, self.rms_acceleration, strict=True)]

    def plot(self, ax=None, path=None, label: str | None = None):
        """Residual RMS displacement against frequency error (%) on one axes.

        Parameters
        ----------
        ax : matplotlib axes, optional
            Where to draw (default a new figure); a file name here is taken as ``path``.
        path : str or Path, optional
            Write the figure there (the extension gives the format), atomically.
        label : str, optional
            Legend label (default :attr:`label`).

        Returns
        -------
        The axes.
        """
        from . import plot

        ax, path = plot.target(ax, path)
        created = ax is None
        if created:
            _, ax = plot.plt.subplots(figsize=(6.4, 4.2))
        ax.semilogy(100 * self.errors, np.maximum(self.rms_displacement, 1e-300),
                    label=label or self.label)
        ax.set_xlabel("frequency error (%)" + ("" if self.mode is None else
                                               f", mode {self.mode}"))
        ax.set_ylabel(f"residual RMS of {self.output}"
                      + (f" ({self.output_unit})" if self.output_unit else ""))
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
        return plot.finish(ax, path, created)

    def __str__(self) -> str:
        low, high = (f"{100 * v:+.1f} %" if math.isfinite(v) else "open" for v in self.band)
        head = (f"{self.label}: t_m {self.t_move:.6g} s; frequency error of "
                f"{'all modes' if self.mode is None else f'mode {self.mode}'}; mode "
                f"{self.band_mode} residual vibration <= {100 * self.tolerance:g} % from "
                f"{low} to {high}")
        lines = [head, f"{'error %':>9} {'rms_displacement':>18} {'rms_acceleration':>18} "
                       f"{'V mode ' + str(self.band_mode) + ' %':>14}"]
        for e, d, a, v in zip(self.errors, self.rms_displacement, self.rms_acceleration,
                              self.residual_vibration[:, self.band_mode - 1], strict=True):
            lines.append(f"{100 * e:>9.2f} {d:>18.6g} {a:>18.6g} {100 * v:>14.4g}")
        return "\n".join(lines)


def robustness(system, travel, profile, errors, *, mode: int | None = None,
               t_res: float = 4.0, tolerance: float = 0.05, band_mode: int = 1,
               label: str | None = None, input: str | None = None,
               output: str | None = None, timing_frequency: float | None = None,
               modes: int = 20) -> RobustnessCurve:
    """Residual vibration of a move against frequency error, in closed form.

    Parameters
    ----------
    system : LinearModel or a system
        See :func:`resvib.design.motion_setup`.
    travel : float or sequence of float
        Travel of the driven input(s), m or rad.
    profile : str or motion profile
        The thesis notation (``"[*,0,2t1h,2]"``) or a piecewise-polynomial profile (a
        trapezoid, an S-curve, a shaped profile), starting at t = 0 with the travel of the
        (first) driven input; several inputs move with its timing, scaled to their travels.
    errors : array_like
        Frequency errors e > -1 (dimensionless; -0.3 ... 0.3 for +-30 %).
    mode : int, optional
        Only this mode's frequency is in error (default: all modes, s = 1 + e each).
    t_res : float
        Residual window, s.
    tolerance : float
        V in (0, 1) of the insensitivity band, dimensionless.
    band_mode : int
        The mode whose residual vibration the band measures.
    label : str, optional
        Name of the move (default the notation, or the profile's class).
    input, output, timing_frequency, modes
        See :func:`resvib.design.motion_setup`.

    Returns
    -------
    RobustnessCurve

    Examples
    --------
    >>> from resvib.io import load_system
    >>> curve = robustness(load_system("thesis-chain"), 0.05, "[*,0,2t1h,2]", [-0.1, 0, 0.1])
    >>> [f"{v:.3g}" for v in curve.rms_displacement]
    ['0.000613', '0.000407', '0.000562']
    """
    setup = motion_setup(system, input=input, output=output,
                         timing_frequency=timing_frequency, modes=modes)
    engine = ModalResidual(setup, travel, t_res)
    move, signal = engine.signal(profile)
    errors = check_errors(errors)
    band_mode = engine.check_modes([band_mode])[0]
    if mode is not None:
        mode = engine.check_modes([mode])[0]
    values = engine.curve(signal, errors, mode)
    band = engine.band(signal, tolerance, band_mode)
    return RobustnessCurve(
        label or (profile if isinstance(profile, str) else type(profile).__name__), errors,
        values["rms_displacement"], values["rms_acceleration"], values["residual_vibration"],
        mode, float(move.t_move), float(tolerance), band, band_mode, setup.output,
        tuple(engine.frequency_hz(j) for j in range(1, engine.n_modes + 1)),
        setup.model.output_unit(setup.output))
