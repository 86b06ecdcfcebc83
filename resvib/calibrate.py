"""Calibration: one scalar parameter of a system to a measured natural frequency, or to
a published result that holds over an interval of the parameter.

:func:`calibrate` brackets and solves f_mode(value) = target for any ``build(value)``
returning a LinearModel; :func:`calibrate_parameter` does it for a named field of a
system dataclass (a Link's ``youngs_modulus`` or ``joint_stiffness``, a Beam's ...).
:func:`interval_where` finds the interval of a parameter around a start where a condition
holds (a published optimum reproduced, say): an outward scan on a grid and its two ends
bisected. This room imports the model and the errors; systems are used through their
fields, ``with_parameter`` (where a system marks the calibration) and ``bending_model``
(where only bending modes count).
"""

from __future__ import annotations

import dataclasses
import math
import warnings
from dataclasses import dataclass

import numpy as np

from .errors import ResvibError, ResvibWarning, check_positive
from .model import LinearModel

__all__ = ["Calibration", "ParameterInterval", "calibrate", "calibrate_parameter",
           "interval_where"]


@dataclass(frozen=True)
class Calibration:
    """Result of :func:`calibrate`.

    Attributes
    ----------
    value : float
        The calibrated parameter value (in the SI unit of the parameter).
    frequency_hz : float
        The model's natural frequency of the chosen mode at that value, Hz.
    target_hz : float
        The measured frequency it was calibrated to, Hz.
    evaluations : int
        Number of modal analyses used.
    parameter : str
        The parameter's name ("" where not named).
    mode : int
        The 1-based mode.
    """

    value: float
    frequency_hz: float
    target_hz: float
    evaluations: int
    parameter: str = ""
    mode: int = 1

    def to_dict(self) -> dict:
        """The ``resvib calibrate --json`` schema.

        Returns
        -------
        dict
            ``parameter``, ``value`` (SI unit of the parameter), ``frequency_hz`` and
            ``target_hz`` (Hz), ``mode``, ``evaluations``.
        """
        return {"parameter": self.parameter, "value": self.value,
                "frequency_hz": self.frequency_hz, "target_hz": self.target_hz,
                "mode": self.mode, "evaluations": self.evaluations}

    def __str__(self) -> str:
        return (f"{self.parameter or 'parameter'} = {self.value:.8g} gives f_{self.mode} = "
                f"{self.frequency_hz:.8g} Hz (target {self.target_hz:g} Hz, "
                f"{self.evaluations} modal analyses)")


def calibrate(build, initial: float, target_hz: float, mode: int = 1,
              rtol: float = 4 * np.finfo(float).eps) -> Calibration:
    """Find the value of one scalar parameter that gives a measured natural frequency.

    Parameters
    ----------
    build : callable
        ``build(value) -> LinearModel`` for a trial value of the parameter.
    initial : float
        A starting value (> 0), in the SI unit of the parameter; the search brackets it
        geometrically.
    target_hz : float
        Measured frequency of ``mode``, Hz.
    mode : int
        1-based mode number (in ascending undamped frequency).
    rtol : float
        Relative tolerance on log(parameter) (dimensionless); the default, the smallest
        Brent's method takes, solves to the round-off of the frequency itself, so that the
        result does not depend on where a looser search happened to stop.

    Returns
    -------
    Calibration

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
        model = build(float(np.exp(log_value)))
        modes = model.modes(mode) if model.is_sparse else model.modes()
        if mode > modes.natural_frequencies_hz.size:
            raise ResvibError(f"mode = {mode}: the model has {modes.natural_frequencies_hz.size}")
        return float(modes.natural_frequencies_hz[mode - 1]) - target_hz

    start = np.log(initial)
    lo = hi = start
    with warnings.catch_warnings():  # the trial values may be absurd; the result is judged
        warnings.simplefilter("ignore", ResvibWarning)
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
        root = scipy.optimize.brentq(frequency, lo, hi, xtol=1e-300, rtol=rtol, maxiter=200)
    value = float(np.exp(root))
    return Calibration(value, frequency(root) + target_hz, target_hz, count[0], mode=mode)


def calibrate_parameter(system, parameter: str, frequency_hz: float, mode: int = 1):
    """Calibrate one scalar parameter of a system so that mode ``mode`` has ``frequency_hz``.

    Works for any frozen-dataclass system with a ``linear_model()`` (a Link, a Beam,
    ...): the parameter is replaced by the system's ``with_parameter`` where it has one
    (a Link then marks its stiffness model calibrated), else :func:`dataclasses.replace`,
    and found by :func:`calibrate`. Where the system has a ``bending_model()`` (a Link)
    only its bending modes count.

    Parameters
    ----------
    system : dataclass with linear_model()
        The system.
    parameter : str
        Name of a numeric field, e.g. ``youngs_modulus``, ``joint_stiffness``.
    frequency_hz : float
        Measured frequency of ``mode``, Hz.
    mode : int
        1-based mode number.

    Returns
    -------
    (system, Calibration)
        The calibrated system and the calibration record.
    """
    if not dataclasses.is_dataclass(system) or not hasattr(system, "linear_model"):
        raise ResvibError(f"system = {type(system).__name__}: must be a dataclass system "
                          "with linear_model() (a Link or a Beam)")
    fields = {f.name for f in dataclasses.fields(system)}
    if parameter not in fields:
        raise ResvibError(f"parameter = {parameter!r}: not a parameter of "
                          f"{type(system).__name__} ({', '.join(sorted(fields))})")
    initial = getattr(system, parameter)
    if isinstance(initial, bool) or not isinstance(initial, (int, float)) or not (
            math.isfinite(initial) and initial > 0):
        raise ResvibError(f"parameter = {parameter!r}: is {initial!r}, not a positive number")

    marked = getattr(system, "with_parameter", None)
    if marked is not None and parameter not in getattr(system, "SCALAR_PARAMETERS", ()):
        marked = None

    def replace(value: float):
        if marked is not None:
            return marked(parameter, value)
        return dataclasses.replace(system, **{parameter: value})

    def build(value: float) -> LinearModel:
        trial = replace(value)
        model = getattr(trial, "bending_model", trial.linear_model)()
        # the undamped frequencies are wanted: drop C (and the inputs) for a cheap modes()
        return LinearModel(model.M, np.zeros_like(model.M), model.K)

    result = calibrate(build, float(initial), frequency_hz, mode)
    return replace(result.value), dataclasses.replace(result, parameter=parameter)


@dataclass(frozen=True)
class ParameterInterval:
    """Result of :func:`interval_where`: where a condition on one scalar parameter holds.

    Attributes
    ----------
    low, high : float
        The lowest and the highest value found where the condition holds (in the unit of
        the parameter).
    below, above : float or None
        The values next to ``low`` and ``high`` where it was found to fail (None where the
        search reached its bound still holding), in the unit of the parameter: each end
        lies between ``below`` and ``low`` (``high`` and ``above``), an interval no wider
        than ``tolerance``.
    start, step, tolerance : float
        Where the scan started, its grid step and the bisection tolerance of the ends, in
        the unit of the parameter.
    evaluations : int
        Times the condition was evaluated.
    parameter : str
        The parameter's name ("" where not named).
    """

    low: float
    high: float
    below: float | None
    above: float | None
    start: float
    step: float
    tolerance: float
    evaluations: int
    parameter: str = ""

    @property
    def midpoint(self) -> float:
        """(low + high)/2, in the unit of the parameter: the point farthest from both ends."""
        return 0.5 * (self.low + self.high)

    def to_dict(self) -> dict:
        """JSON-ready form.

        Returns
        -------
        dict
            The attributes and ``midpoint`` (in the unit of the parameter).
        """
        return {"parameter": self.parameter, "low": self.low, "high": self.high,
                "below": self.below, "above": self.above, "midpoint": self.midpoint,
                "start": self.start, "step": self.step, "tolerance": self.tolerance,
                "evaluations": self.evaluations}

    def __str__(self) -> str:
        return (f"{self.parameter or 'parameter'} in [{self.low:.6g}, {self.high:.6g}] "
                f"(fails at {self.below if self.below is None else f'{self.below:.6g}'} and "
                f"{self.above if self.above is None else f'{self.above:.6g}'}; "
                f"{self.evaluations} evaluations)")


def interval_where(holds, start: float, step: float, tolerance: float,
                   bounds: tuple[float, float] = (-math.inf, math.inf),
                   parameter: str = "", max_steps: int = 1000) -> ParameterInterval:
    """The interval around ``start`` where ``holds(value)`` is true.

    Scans outward on the grid ``start + k step`` (k = +-1, +-2, ...) until the condition
    fails or a bound is reached, then bisects each end between its last holding and first
    failing grid point until they are no more than ``tolerance`` apart.

    Parameters
    ----------
    holds : callable
        ``holds(value) -> bool``.
    start : float
        A value where the condition holds (in the unit of the parameter).
    step : float
        Grid step of the scan (> 0), in the unit of the parameter: the set where the
        condition holds must be one interval at this scale (a gap narrower than the step
        can be missed).
    tolerance : float
        Largest distance between an end's holding and failing values (0 < tolerance <=
        step), in the unit of the parameter.
    bounds : (float, float)
        The parameter's admissible range, in the unit of the parameter; the scan stops
        there.
    parameter : str
        The parameter's name, for the record and the messages.
    max_steps : int
        Grid steps scanned at most on either side.

    Returns
    -------
    ParameterInterval

    Raises
    ------
    ResvibError
        For a bad step, tolerance or bounds, when the condition fails at ``start``, or when
        it still holds ``max_steps`` steps away.
    """
    name = parameter or "parameter"
    step = check_positive("step", step)
    tolerance = check_positive("tolerance", tolerance)
    if tolerance > step:
        raise ResvibError(f"tolerance = {tolerance}: must not exceed step = {step}")
    lo_bound, hi_bound = (float(b) for b in bounds)
    if not lo_bound <= start <= hi_bound:
        raise ResvibError(f"start = {start}: outside bounds = {bounds}")
    count = 0

    def check(value: float) -> bool:
        nonlocal count
        count += 1
        return bool(holds(value))

    if not check(float(start)):
        raise ResvibError(f"{name} = {start}: the condition does not hold at the start")
    ends = []
    for side, bound in ((-1.0, lo_bound), (1.0, hi_bound)):
        inside, outside = float(start), None
        for k in range(1, int(max_steps) + 1):
            value = start + side * k * step
            if side * (value - bound) >= 0:
                value = bound
            if check(value):
                inside = value
                if value == bound:
                    break
            else:
                outside = value
                break
        else:
            raise ResvibError(f"{name}: the condition still holds {max_steps} steps of "
                              f"{step} from {start}")
        while outside is not None and abs(outside - inside) > tolerance:
            middle = 0.5 * (inside + outside)
            if check(middle):
                inside = middle
            else:
                outside = middle
        ends.append((inside, outside))
    (low, below), (high, above) = ends
    return ParameterInterval(low, high, below, above, float(start), step, tolerance, count,
                             parameter)
