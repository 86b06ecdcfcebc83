"""Motion design: the t_jh rule, sweeps and residual-vibration response spectra.

A sweep varies one profile time over N values and returns the residual RMS of
every case. It is computed by the batched modal closed form of
:mod:`resvib.solvers.modal` (no time stepping and no Python loop per case), in chunks so
that memory stays bounded for 10^5 cases and more.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from .errors import ResvibError, check_positive
from .model import LinearModel
from .motion import parse_profile_times, trapezoidal_batch
from .solvers.modal import ModalSolver

__all__ = ["SweepResult", "PROFILE_TIMES", "half_period_multiple", "parse_range", "sweep",
           "profile_arrays", "sweep_histories", "calibrate", "Calibration", "parse_grid"]

#: names of the four entries of the thesis notation [t_acc, t_con, t_dec, t_m]
PROFILE_TIMES = ("t_acc", "t_con", "t_dec", "t_move")
_CHUNK = 20_000


def half_period_multiple(model: LinearModel, k: float = 2.0, mode: int = 1) -> float:
    """k t_jh = k/(2 f_jd) of eq. 2.31 (mode j is 1-based), s.

    The thesis' rule: a deceleration time of an even multiple of t_1h (whole
    periods of the first damped mode) cancels the residual vibration best.
    """
    halves = model.half_periods()
    if not 1 <= mode <= halves.size:
        raise ResvibError(f"mode = {mode}: the model has modes 1..{halves.size}")
    return float(k * halves[mode - 1])


def parse_grid(spec: str, label: str = "range", form: str = "START:STOP:N",
               minimum: int = 1, increasing: bool = False, shown: str | None = None
               ) -> np.ndarray:
    """``"START:STOP:N"`` -> N equally spaced values from START to STOP, both included.

    ``label``, ``form`` and ``shown`` (the text quoted, default ``spec``) shape the error
    messages; ``increasing`` rejects STOP < START.
    """
    shown = spec if shown is None else shown
    where = f"{label} = {shown!r}"
    parts = str(spec).split(":")
    if len(parts) != 3:
        raise ResvibError(f"{where}: must look like {form}")
    try:
        lo, hi = float(parts[0]), float(parts[1])
    except ValueError:
        raise ResvibError(f"{where}: START and STOP must be numbers") from None
    if not (np.isfinite(lo) and np.isfinite(hi)):
        raise ResvibError(f"{where}: START and STOP must be finite")
    try:
        n = int(parts[2])
    except ValueError:
        raise ResvibError(f"{where}: N = {parts[2]!r} must be a whole number") from None
    if n < minimum:
        raise ResvibError(f"{where}: N = {n} must be at least {minimum}")
    if increasing and hi < lo:
        raise ResvibError(f"{where}: STOP must not be below START")
    return np.linspace(lo, hi, n)


def parse_range(text: str) -> tuple[str, np.ndarray]:
    """``"t_dec=0.1:2:50"`` -> ("t_dec", 50 values from 0.1 to 2 including both ends)."""
    match = re.fullmatch(r"\s*(\w+)\s*=\s*(\S+)\s*", text)
    if not match:
        raise ResvibError(f"--vary = {text!r}: must look like t_dec=START:STOP:N")
    name, spec = match.groups()
    if name not in PROFILE_TIMES:
        raise ResvibError(f"--vary = {text!r}: {name!r} is not one of {', '.join(PROFILE_TIMES)}")
    return name, parse_grid(spec, "--vary", "t_dec=START:STOP:N", minimum=2, shown=text)


def profile_arrays(notation: str, parameter: str, values: np.ndarray,
                   half_periods: Sequence[float]) -> dict[str, np.ndarray]:
    """The four profile times for every value of the varied one, as arrays.

    ``notation`` is the thesis' ``[t_acc, t_con, t_dec, t_m]`` in which the varied
    entry is written ``T`` and (at most) one other entry is ``*``.
    """
    entries = notation.strip().strip("[]").split(",")
    if len(entries) != 4:
        raise ResvibError(f"--profile = {notation!r}: must have four entries")
    varied = [i for i, e in enumerate(entries) if e.strip() == "T"]
    if len(varied) != 1:
        raise ResvibError(f"--profile = {notation!r}: exactly one entry must be T (the varied)")
    index = varied[0]
    if PROFILE_TIMES[index] != parameter:
        raise ResvibError(
            f"--vary {parameter}: the T in --profile {notation!r} is {PROFILE_TIMES[index]}"
        )
    entries[index] = "0"
    fixed = parse_profile_times("[" + ",".join(entries) + "]", half_periods)
    times = {name: np.full(values.shape, np.nan if v is None else float(v))
             for name, v in zip(PROFILE_TIMES, fixed, strict=True)}
    times[parameter] = np.asarray(values, dtype=float)
    missing = [name for name, v in zip(PROFILE_TIMES, fixed, strict=True)
               if v is None and name != parameter]
    if missing:
        name = missing[0]
        others = [times[n] for n in PROFILE_TIMES[:3] if n != name]
        times[name] = (times["t_move"] - sum(others)) if name != "t_move" else sum(
            times[n] for n in PROFILE_TIMES[:3])
    total = times["t_acc"] + times["t_con"] + times["t_dec"]
    if np.any(np.abs(total - times["t_move"]) > 1e-9 * np.maximum(1, times["t_move"])):
        raise ResvibError(f"--profile = {notation!r}: the times do not add up to t_m")
    for name in PROFILE_TIMES:
        bad = times[name] < 0 if name == "t_con" else times[name] <= 0
        if np.any(bad):
            value = times[parameter][np.argmax(bad)]
            rule = "must not be negative" if name == "t_con" else "must be positive"
            raise ResvibError(f"{name} {rule}: it is {times[name][np.argmax(bad)]:.6g} s for "
                              f"{parameter} = {value:.6g} s")
    return times


@dataclass(frozen=True)
class SweepResult:
    """Residual RMS for every value of one varied profile time.

    Attributes
    ----------
    parameter : str
        The varied time (t_acc, t_con, t_dec or t_move).
    values : ndarray
        Its values, s.
    times : dict of ndarray
        All four profile times of every case, s.
    v_max : ndarray
        Maximum velocity of every case (m/s or rad/s).
    rms_displacement, rms_acceleration : ndarray
        Window RMS of (y - y_rest) and of y''.
    """

    parameter: str
    values: np.ndarray
    times: dict
    v_max: np.ndarray
    rms_displacement: np.ndarray
    rms_acceleration: np.ndarray

    def to_dict(self) -> dict:
        """The ``resvib sweep --json`` schema."""
        return {"parameter": self.parameter, "values": self.values.tolist(),
                "rms_displacement": self.rms_displacement.tolist(),
                "rms_acceleration": self.rms_acceleration.tolist()}


def sweep(
    model: LinearModel,
    distance: float,
    notation: str,
    parameter: str,
    values: np.ndarray,
    t_res: float = 4.0,
    output: str | None = None,
    input: str | None = None,
) -> SweepResult:
    """Residual RMS versus one profile time (a response spectrum, e.g. Figure 2.12).

    Parameters
    ----------
    model : LinearModel
    distance : float
        Travel d0, m (or rad).
    notation : str
        Thesis notation with ``T`` for the varied time, e.g. ``"[*,t1h,T,4]"``.
    parameter : {'t_acc', 't_con', 't_dec', 't_move'}
    values : array_like
        Values of the varied time, s.
    t_res : float
        Residual window, s.
    output, input : str, optional
        Output and driven input (defaults: the last output and the first input).
    """
    values = np.atleast_1d(np.asarray(values, dtype=float))
    t_res = check_positive("t_res", t_res)
    times = profile_arrays(notation, parameter, values, model.half_periods())
    solver = ModalSolver(model, input)
    row = model.output_matrix[-1 if output is None else model.output_index(output)]
    rms_d = np.empty(values.size)
    rms_a = np.empty(values.size)
    for lo in range(0, values.size, _CHUNK):
        sl = slice(lo, lo + _CHUNK)
        batch = trapezoidal_batch(distance, times["t_acc"][sl], times["t_con"][sl],
                                  times["t_dec"][sl])
        rms_d[sl], rms_a[sl] = solver.residual_rms(batch, t_res, row)
    v_max = distance / (times["t_move"] - 0.5 * times["t_acc"] - 0.5 * times["t_dec"])
    return SweepResult(parameter, values, times, v_max, rms_d, rms_a)


def sweep_histories(
    model: LinearModel,
    distance: float,
    notation: str,
    parameter: str,
    values: np.ndarray,
    timepts: np.ndarray,
    output: str | None = None,
    input: str | None = None,
) -> np.ndarray:
    """Full output histories y(t) of every case of a sweep, shape (cases, len(timepts)).

    Same cases as :func:`sweep`; the exact modal solution on the given times (s),
    computed in chunks of cases. Only the output is kept (8 bytes per sample).
    """
    values = np.atleast_1d(np.asarray(values, dtype=float))
    times = profile_arrays(notation, parameter, values, model.half_periods())
    solver = ModalSolver(model, input)
    row = model.output_matrix[-1 if output is None else model.output_index(output)]
    timepts = np.asarray(timepts, dtype=float)
    out = np.empty((values.size, timepts.size))
    chunk = max(1, 2_000_000 // max(1, timepts.size * model.n_dof))
    for lo in range(0, values.size, chunk):
        sl = slice(lo, lo + chunk)
        batch = trapezoidal_batch(distance, times["t_acc"][sl], times["t_con"][sl],
                                  times["t_dec"][sl])
        out[sl] = solver.states(batch, timepts)[:, :, : model.n_dof] @ row
    return out


@dataclass(frozen=True)
class Calibration:
    """Result of :func:`calibrate`.

    Attributes
    ----------
    value : float
        The calibrated parameter value (its own units).
    frequency_hz : float
        The model's natural frequency of the chosen mode at that value, Hz.
    target_hz : float
        The measured frequency it was calibrated to, Hz.
    evaluations : int
        Number of modal analyses used.
    """

    value: float
    frequency_hz: float
    target_hz: float
    evaluations: int


def calibrate(build, initial: float, target_hz: float, mode: int = 1,
              rtol: float = 1e-10) -> Calibration:
    """Find the value of one scalar parameter that gives a measured natural frequency.

    Parameters
    ----------
    build : callable
        ``build(value) -> LinearModel`` for a trial value of the parameter.
    initial : float
        A starting value (> 0); the search brackets it geometrically.
    target_hz : float
        Measured frequency of ``mode``, Hz.
    mode : int
        1-based mode number (in ascending undamped frequency).
    rtol : float
        Relative tolerance on the parameter.

    Notes
    -----
    The frequency must be monotonic in the parameter near the solution (a modulus,
    a stiffness, a mass); Brent's method is used on log(value) after bracketing.
    """
    import scipy.optimize

    initial = check_positive("initial", initial)
    target_hz = check_positive("frequency", target_hz)
    count = [0]

    def frequency(log_value: float) -> float:
        count[0] += 1
        modes = build(float(np.exp(log_value))).modes()
        if mode > modes.natural_frequencies_hz.size:
            raise ResvibError(f"mode = {mode}: the model has {modes.natural_frequencies_hz.size}")
        return float(modes.natural_frequencies_hz[mode - 1]) - target_hz

    start = np.log(initial)
    lo = hi = start
    f_lo = f_hi = frequency(start)
    for decades in range(1, 13):  # bracket within a factor of 1e12 either way
        if f_lo * f_hi <= 0:
            break
        lo, hi = start - decades * np.log(10), start + decades * np.log(10)
        try:
            f_lo, f_hi = frequency(lo), frequency(hi)
        except (ResvibError, np.linalg.LinAlgError, FloatingPointError):
            break
    if not f_lo * f_hi <= 0:
        raise ResvibError(
            f"frequency = {target_hz} Hz: cannot be reached by varying the parameter "
            f"within a factor of 1e12 of {initial:g}"
        )
    root = scipy.optimize.brentq(frequency, lo, hi, xtol=rtol, rtol=rtol)
    value = float(np.exp(root))
    return Calibration(value, frequency(root) + target_hz, target_hz, count[0])
