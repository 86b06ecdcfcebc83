"""The modal-residual engine: one closed form for every move the design package judges.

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
the shaper's V(f), :meth:`resvib.design.shapers.Shaper.residual`).

For a trapezoid or its S-curve, J follows from integrating by parts: for a velocity
whose m-th derivative jumps by ``Delta_b`` at the breaks b,

    J(lambda) = sum_b Delta_b lambda^-(m+1) e^{lambda (t_m - b)}

(m = 1, acceleration jumps, for a trapezoid; m = 2, jerk jumps, for an S-curve). It is
smooth in the times, so :func:`spectrum` is written once for NumPy and for CasADi
symbols alike (the peak velocity by :func:`resvib.motion.peak_velocity`, whose operators
work on symbols).

The window energy ``int_0^T |sum_k r_k eta_k e^{lambda_k t}|^2 dt`` is g^H K g with the
one window kernel :func:`~resvib.solvers.modal.window_kernel`: batched over cases and
frequency factors in :meth:`ModalResidual.energy` (the NumPy form) and a fixed quadratic
form in ``[Re J, Im J]`` in :func:`residual_energy` (the form the CasADi NLPs of
:mod:`resvib.design.optimal` bound; CasADi is imported only by the caller that passes it
as the backend). The mode numbering (a conjugate pair is one mode) is
:func:`~resvib.solvers.modal.conjugate_modes`. No time stepping anywhere: a 61-point
robustness curve of a 4-mode model costs about a millisecond.

The engine's parts, and where the coming inputs enter:

- :func:`drive`, :func:`unit_batch`, :func:`trapezoid_rms` and :data:`CHUNK`: the batched
  residual RMS of many trapezoids, the work of every sweep and residual map;
- :class:`ModalResidual`: the modal data of one setup (eigenvalues, mode numbers,
  participations, output coefficients) and the deviation of a profile from the time-domain
  closed form. Everything after :meth:`ModalResidual.deviation` uses the modal data alone,
  so a model given only by poles and gains (the participations and output coefficients
  given, the deviation from J) and a pose-dependent basis (modal data per pose) replace the
  constructor only; several inputs each with its own profile superpose their deviations
  (linearity: one solver per input, the eta summed) before the same energies.

This room imports the motion, the notation, the signals and the modal solver.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING

import numpy as np

from ..errors import ResvibError, check_positive
from ..motion import MotionProfile, MotionSetup, peak_velocity, trapezoidal_batch
from ..notation import profile_from_notation
from ..signals import PiecewiseBatch, PiecewisePolynomial
from ..solvers.modal import ModalSolver, modal_solver, window_kernel

if TYPE_CHECKING:
    from .shapers import Shaper

__all__ = ["CHUNK", "ModalResidual", "as_profile", "check_errors", "drive", "residual_energy",
           "spectrum", "stretch", "trapezoid_rms", "trapezoid_spectrum", "unit_batch"]

#: Cases per chunk of a batched residual computation (a sweep's or a residual map's
#: default): the batch of the closed form, so runs compared bit for bit use the same one.
CHUNK = 20_000

_BAND_GRID = np.geomspace(0.02, 10.0, 601)  # frequency ratios s searched for band edges


# ---------------------------------------------------------------- batched trapezoids
def drive(setup: MotionSetup, weights: dict[str, float]) -> tuple[ModalSolver, np.ndarray]:
    """The closed-form solver driving every input by its travel times a unit profile.

    Parameters
    ----------
    setup : MotionSetup
        What is moved.
    weights : dict of str to float
        The travel of every driven input (:meth:`~resvib.motion.MotionSetup.weights`),
        m or rad.

    Returns
    -------
    solver : ModalSolver
        Of the setup's model, driving its input (one input) or the load mix
        sum_j d_j B_j (several), kept with the model.
    row : ndarray, shape (n,)
        The judged output's row on the coordinates (dimensionless weights).
    """
    model = setup.model
    mix = setup.input if len(weights) == 1 else weights
    return modal_solver(model, mix), model.output_row(setup.output)


def unit_batch(weights: dict[str, float], t_acc, t_con, t_dec) -> PiecewiseBatch:
    """The batch of trapezoids the :func:`drive` solver is fed: the single input's own
    travel, or unit ones where several inputs move (their travels are in the load mix).

    Parameters
    ----------
    weights : dict of str to float
        The travel of every driven input, m or rad.
    t_acc, t_con, t_dec : array_like
        The profile times of every case, s.

    Returns
    -------
    PiecewiseBatch
        Positions, m or rad (or a unit travel).
    """
    distance = next(iter(weights.values())) if len(weights) == 1 else 1.0
    return trapezoidal_batch(distance, t_acc, t_con, t_dec)


def trapezoid_rms(solver: ModalSolver, row: np.ndarray, weights: dict[str, float],
                  t_res: float, times: tuple[np.ndarray, np.ndarray, np.ndarray]
                  ) -> tuple[np.ndarray, np.ndarray]:
    """Residual RMS of one chunk of trapezoids: the work of a sweep or a residual map,
    computed here or on an executor's worker.

    Parameters
    ----------
    solver : ModalSolver
        From :func:`drive`.
    row : ndarray, shape (n,)
        The judged output's row on the coordinates, from :func:`drive` (dimensionless
        weights).
    weights : dict of str to float
        The travel of every driven input, m or rad.
    t_res : float
        Residual window, s.
    times : tuple of ndarray
        (t_acc, t_con, t_dec) of every case of the chunk, s.

    Returns
    -------
    (rms_displacement, rms_acceleration) : ndarrays
        Window RMS of y - y_rest and of y'' (output units, and per s^2).
    """
    return solver.residual_rms(unit_batch(weights, *times), t_res, row)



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
        self.solver, row = drive(setup, weights)
        self.distance = next(iter(weights.values())) if len(weights) == 1 else 1.0
        lam, vec, vec_inv = self.solver.full
        n = setup.model.n_dof
        self.eigenvalues = lam
        self._vec_inv = vec_inv
        self.output_row = row
        self.output_coefficients = row @ vec[:n]  # r_k of the displacement
        self.mode_numbers = self.solver.mode_numbers
        self._first = {number: int(k) for number, k in enumerate(self.solver.mode_order, 1)}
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
            See :func:`resvib.design.robustness`.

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
        signal : PiecewisePolynomial or mapping of str to PiecewisePolynomial
            Position (m or rad) from rest, ending in a constant hold; or one such
            position per driven input, each with its own travel and times (a
            :class:`~resvib.design.synchronised.MultiAxisMove`'s ``signals()``), whose
            deviations superpose.
        factors : array_like, shape (B,)
            Time-stretch factors s > 0, dimensionless.

        Returns
        -------
        ndarray of complex
            State units (SI).
        """
        s = np.atleast_1d(np.asarray(factors, dtype=float))
        if not isinstance(signal, Mapping):
            return self._end_state(self.solver, signal, s) @ self._vec_inv.T
        unknown = sorted(set(signal) - set(self.setup.inputs))
        if unknown or not signal:
            raise ResvibError(f"signals for {unknown or 'no input'}: give one per driven "
                              f"input of {', '.join(self.setup.inputs)}")
        # linearity: the deviations of the inputs, each with its own signal, add up (the
        # physical end states are summed, then projected once)
        state = sum(self._end_state(modal_solver(self.setup.model, {name: 1.0}), part, s)
                    for name, part in signal.items())
        return state @ self._vec_inv.T

    @staticmethod
    def _end_state(solver: ModalSolver, signal: PiecewisePolynomial, s: np.ndarray
                   ) -> np.ndarray:
        """x(t_m) - x_rest of one solver driven by the signal stretched by each s."""
        if np.any(signal.coefficients[-1, 1:]):
            raise ResvibError("the last piece of the profile must be a constant hold")
        powers = s[:, None] ** -np.arange(signal.coefficients.shape[1])
        batch = PiecewiseBatch(s[:, None] * signal.breaks,
                               signal.coefficients[None] * powers[:, None, :],
                               np.full(s.size, signal.before))
        return solver.motion_end_state(batch) - solver.rest_state(batch.coefficients[:, -1, 0])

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
        kernel = window_kernel(lam, self.t_res)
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
        from scipy.optimize import brentq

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


# ---------------------------------------------------------------- the spectrum J
def _jumps(x, family: str):
    """Order m, [(break, jump of v^(m))] and t_m of the unit-distance profile x."""
    if family == "trapezoid":
        ta, tc, td = x[0], x[1], x[2]
        vp = peak_velocity(1.0, ta, tc, td)
        a1, a2, tm = vp / ta, vp / td, ta + tc + td
        return 1, [(0.0, a1), (ta, -a1), (ta + tc, -a2), (tm, a2)], tm
    ta, tc, td, ja_t, jd_t = x[0], x[1], x[2], x[3], x[4]
    vp = peak_velocity(1.0, ta, tc, td)
    ja, jd = vp / (ta - ja_t) / ja_t, vp / (td - jd_t) / jd_t
    tm = ta + tc + td
    return 2, [(0.0, ja), (ja_t, -ja), (ta - ja_t, -ja), (ta, ja), (ta + tc, -jd),
               (ta + tc + jd_t, jd), (tm - jd_t, jd), (tm, -jd)], tm


def spectrum(lam, x, family: str = "trapezoid", backend=np):
    """Re and Im of J(lambda) / d0 of a unit-distance trapezoid or S-curve.

    Parameters
    ----------
    lam : array_like of complex
        Eigenvalues lambda, 1/s (numbers, never symbols).
    x : sequence
        ``[t_acc, t_con, t_dec]`` (trapezoid) or ``[t_acc, t_con, t_dec, t_jerk_acc,
        t_jerk_dec]`` (S-curve), s; numbers or CasADi symbols.
    family : {"trapezoid", "scurve"}
        The profile family.
    backend : module
        ``numpy`` or ``casadi`` (the functions exp, cos and sin).

    Returns
    -------
    (re, im)
        Arrays (or CasADi column vectors) of one entry per eigenvalue, s (J / d0 is the
        percentage residual vibration phasor, dimensionless, times nothing else: J has the
        unit of the travel).
    """
    lam = np.atleast_1d(np.asarray(lam, dtype=complex))
    order, jumps, tm = _jumps(x, family)
    coef = lam ** -(order + 1)
    if backend is np:
        def const(v):
            return v
    else:
        const = backend.DM
    a, b = const(lam.real), const(lam.imag)
    cr, ci = const(coef.real), const(coef.imag)
    re = im = 0.0
    for time, jump in jumps:
        tau = tm - time
        decay = backend.exp(a * tau)
        c, s = backend.cos(b * tau), backend.sin(b * tau)
        re = re + jump * decay * (cr * c - ci * s)
        im = im + jump * decay * (cr * s + ci * c)
    return re, im


def trapezoid_spectrum(lam, t_acc, t_con, t_dec) -> np.ndarray:
    """J(lambda) / d0 of trapezoids, complex: the residual vibration phasor of a mode.

    ``|J| / |d0|`` is the mode's residual relative to that of a step of the same travel
    (the percentage residual vibration); zero means the move leaves the mode at rest.

    Parameters
    ----------
    lam : complex
        The mode's eigenvalue -zeta w + i w sqrt(1 - zeta^2), 1/s.
    t_acc, t_con, t_dec : float or array_like
        Profile times, s (broadcast).

    Returns
    -------
    ndarray of complex
        Dimensionless.
    """
    ta, tc, td = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in (t_acc, t_con,
                                                                               t_dec)))
    re, im = spectrum(np.array([lam]), [ta[..., None], tc[..., None], td[..., None]])
    return (re + 1j * im)[..., 0]


# ---------------------------------------------------------------- the CasADi form
def _energy_form(engine: ModalResidual, modes: Sequence[int], factor: float,
                 shaper: Shaper | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Eigenvalues (scaled) of the modes and Q with E = z^T Q z, z = [Re J; Im J].

    A shaper multiplies the spectrum by sum_i A_i e^{lambda (t_N - t_i)}: a constant of
    each eigenvalue, folded into Q.
    """
    index = np.flatnonzero(np.isin(engine.mode_numbers, modes))
    lam = factor * engine.eigenvalues[index]
    w = engine.output_coefficients[index] * engine.participation[index] * engine.distance
    if shaper is not None:
        w = w * (np.exp(np.multiply.outer(lam, shaper.duration - shaper.times))
                 @ shaper.amplitudes)
    kernel = window_kernel(lam, engine.t_res)
    h = w.conj()[:, None] * kernel * w[None, :]
    return lam, np.block([[h.real, -h.imag], [h.imag, h.real]])


def residual_energy(engine: ModalResidual, x, family: str, modes: Sequence[int],
                    factor: float = 1.0, backend=np, shaper: Shaper | None = None):
    """Window energy int (y - y_rest)^2 dt of modes ``modes`` after profile x, at s.

    Parameters
    ----------
    engine : ModalResidual
        The setup, travel and window.
    x : sequence
        Profile times (see :func:`spectrum`), s; numbers or CasADi symbols.
    family : {"trapezoid", "scurve"}
        The profile family.
    modes : sequence of int
        1-based modes that count.
    factor : float
        Frequency factor s of every mode, dimensionless.
    backend : module
        ``numpy`` or ``casadi``.
    shaper : Shaper, optional
        The profile convolved with this shaper (its impulse times in s).

    Returns
    -------
    float or CasADi expression
        Output units squared times s.
    """
    lam, q = _energy_form(engine, modes, factor, shaper)
    re, im = spectrum(lam, x, family, backend)
    if backend is np:
        z = np.concatenate([re, im])
        return float(z @ q @ z)
    z = backend.vertcat(re, im)
    return backend.bilin(backend.DM(q), z, z)
