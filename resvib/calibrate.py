"""Calibration: parameters of a model to its machine's measured modes, or one parameter to
a published result that holds over an interval of it.

:func:`calibrate_model` fits several parameters (any numeric key of a model file, read and
set by :func:`resvib.io.get_key`/:func:`~resvib.io.set_key`, inside arrays of tables too:
``frame.joints[1].stiffness``) to several measured frequencies, damped or undamped, and
mode shapes by MAC (:class:`ModeTarget`), by bounded least squares on log(parameters),
and reports the fit, its residuals and its conditioning (:class:`MultiCalibration`: the
singular values of the relative sensitivities, and the parameter combinations the data
cannot tell apart).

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
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from .errors import ResvibError, ResvibWarning, check_positive
from .model import LinearModel

__all__ = ["RANK_TOLERANCE", "Calibration", "ModeTarget", "MultiCalibration",
           "ParameterInterval", "calibrate", "calibrate_model", "calibrate_parameter",
           "interval_where", "mac"]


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
        reached = frequency(root) + target_hz
    value = float(np.exp(root))
    # Brent's method ends at a sign change, which is a root only where the frequency is
    # continuous in the parameter (a mode order that swaps, a mode that appears or leaves
    # makes it jump): the answer is judged against the target, never assumed
    if not abs(reached - target_hz) <= CALIBRATION_RTOL * target_hz:
        raise ResvibError(
            f"frequency = {target_hz:g} Hz: not reached; the search ended at {value:.6g} "
            f"(f_{mode} = {reached:.6g} Hz, {100 * (reached / target_hz - 1):+.3g} %), where "
            f"f_{mode} jumps across the target instead of passing through it (a mode that "
            "changes order or appears); the fit must agree to "
            f"{CALIBRATION_RTOL:g} (relative)")
    return Calibration(value, reached, target_hz, count[0], mode=mode)


#: The largest relative misfit |f - target| / target of an answer of :func:`calibrate`
#: (dimensionless): far above Brent's round-off, far below any measurement's error.
CALIBRATION_RTOL = 1e-6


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


# ====================================================================== several parameters
#: A singular value of the scaled Jacobian (relative residual per unit of log parameter,
#: dimensionless) below this carries no information: the parameter combination along it
#: is not determined by the data. A 0.1 % error of the measured frequencies would move
#: such a combination by more than a factor e (a frequency that goes as the square root of
#: a stiffness has sensitivity 0.5).
RANK_TOLERANCE = 1e-3

@dataclass(frozen=True)
class ModeTarget:
    """A measured mode to calibrate to.

    Parameters
    ----------
    mode : int
        1-based, in ascending frequency.
    frequency_hz : float
        Measured frequency, Hz.
    damped : bool
        The measurement is the damped frequency f_d (a ring-down's, the thesis' F1d),
        not the undamped f_n.
    shape : sequence of float, optional
        The measured mode shape at ``outputs`` (any scale and sign, units of the
        outputs): compared by MAC.
    outputs : sequence of str, optional
        The model outputs the shape is measured at (default every output).
    """

    mode: int
    frequency_hz: float
    damped: bool = False
    shape: tuple[float, ...] | None = None
    outputs: tuple[str, ...] | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "frequency_hz", check_positive("frequency", self.frequency_hz))
        if isinstance(self.mode, bool) or not isinstance(self.mode, int) or self.mode < 1:
            raise ResvibError(f"mode = {self.mode!r}: must be a mode number 1, 2, ...")
        if self.shape is not None:
            shape = tuple(float(v) for v in self.shape)
            if not all(math.isfinite(v) for v in shape) or not any(shape):
                raise ResvibError(f"shape = {self.shape!r}: must be finite, not all zero")
            object.__setattr__(self, "shape", shape)



def mac(a, b) -> float:
    """Modal assurance criterion |a.b|^2 / (|a|^2 |b|^2) of two real shapes.

    Parameters
    ----------
    a, b : array_like
        Mode shapes at the same points, in the units of the points (m or rad; any
        scale and sign).

    Returns
    -------
    float
        Dimensionless, in [0, 1]: 1 for the same shape.
    """
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return float((a @ b) ** 2 / ((a @ a) * (b @ b)))


@dataclass(frozen=True)
class MultiCalibration:
    """Result of :func:`calibrate_model`: several parameters fitted to several measured
    modes, with the fit's conditioning.

    Attributes
    ----------
    parameters : tuple of str
        The keys fitted.
    initial, values : ndarray
        Their values at the start and fitted, each in its key's SI unit.
    lower, upper : ndarray
        The bounds, each in its key's SI unit.
    targets : tuple of ModeTarget
        What was measured.
    frequencies_hz : ndarray
        The model's frequency of each target at the fit (damped or undamped as the
        target), Hz.
    macs : ndarray
        MAC of each target with a shape (NaN without), dimensionless.
    residuals : ndarray
        The least-squares residuals: (f - f_measured)/f_measured per target, then
        1 - MAC per shape target, dimensionless.
    singular_values : ndarray
        Of the Jacobian d residuals / d log(parameter) at the fit (relative
        sensitivities), descending, dimensionless; as many as parameters (zeros where
        there are fewer residuals).
    directions : ndarray
        Right singular vectors, one row per singular value: combinations of
        log(parameters) (dimensionless weights).
    evaluations : int
        Modal analyses used.
    status : str
        The optimiser's message.
    """

    parameters: tuple[str, ...]
    initial: np.ndarray
    values: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    targets: tuple[ModeTarget, ...]
    frequencies_hz: np.ndarray
    macs: np.ndarray
    residuals: np.ndarray
    singular_values: np.ndarray
    directions: np.ndarray
    evaluations: int
    status: str = ""

    @property
    def rank(self) -> int:
        """How many parameter combinations the data determine (singular values of at
        least :data:`RANK_TOLERANCE`)."""
        return int(np.sum(self.singular_values >= RANK_TOLERANCE))

    @property
    def determined(self) -> bool:
        """True when the data determine every parameter (rank = parameters)."""
        return self.rank == len(self.parameters)

    @property
    def condition(self) -> float:
        """s_max / s_min of the scaled Jacobian (inf when underdetermined),
        dimensionless."""
        s = self.singular_values
        return float(s[0] / s[-1]) if s[-1] > 0 else math.inf

    @property
    def reached(self) -> bool:
        """Whether every target is matched: the largest relative residual at most
        :data:`CALIBRATION_RTOL` (the fit judged against its targets, never assumed)."""
        return bool(np.max(np.abs(self.residuals), initial=0.0) <= CALIBRATION_RTOL)

    @property
    def at_bounds(self) -> tuple[str, ...]:
        """The parameters the fit left at a bound (relative 1e-6)."""
        close = (np.abs(np.log(self.values / self.lower)) < 1e-6) | (
            np.abs(np.log(self.upper / self.values)) < 1e-6)
        return tuple(p for p, c in zip(self.parameters, close, strict=True) if c)

    @property
    def resolution(self) -> np.ndarray:
        """How much of each parameter the data fix: the diagonal of the resolution matrix
        V_r V_r^T of the determined combinations (1: fixed, 0: unseen; dimensionless),
        one per parameter. Unlike a basis of the undetermined combinations it is unique."""
        rows = self.directions[:self.rank]
        return np.sum(rows**2, axis=0) if self.rank else np.zeros(len(self.parameters))

    def undetermined(self) -> list[dict[str, float]]:
        """The combinations of log(parameters) the data cannot tell apart: the right
        singular vectors beyond the rank, each as {parameter: weight} (dimensionless, unit
        norm, its largest weight positive; moving along it changes no residual to first
        order). Where more than one, they are a basis of those combinations, not unique.

        Returns
        -------
        list of dict
        """
        out = []
        for row in self.directions[self.rank:]:
            row = row if row[np.argmax(np.abs(row))] > 0 else -row
            out.append(dict(zip(self.parameters, (float(w) for w in row), strict=True)))
        return out

    def to_dict(self) -> dict:
        """The ``resvib calibrate --json`` schema of a fit of several parameters.

        Returns
        -------
        dict
            ``parameters`` (key, initial, value, lower, upper in its SI unit),
            ``targets`` (mode, damped, measured and model frequency in Hz, residual, MAC),
            ``singular_values``, ``rank``, ``determined``, ``condition``, ``resolution``
            (per parameter), ``undetermined`` (combinations of log parameters),
            ``at_bounds``,
            ``evaluations``, ``status`` (the optimiser's) and ``reached`` (every target
            matched to :data:`CALIBRATION_RTOL`: the fit is judged, not assumed).
        """
        targets = []
        for i, (t, f, m) in enumerate(zip(self.targets, self.frequencies_hz, self.macs,
                                          strict=True)):
            targets.append({"mode": t.mode, "damped": t.damped, "measured_hz": t.frequency_hz,
                            "model_hz": float(f), "residual": float(self.residuals[i]),
                            "mac": None if math.isnan(m) else float(m)})
        return {"parameters": [{"key": k, "initial": float(a), "value": float(v),
                                "lower": float(lo), "upper": float(hi)}
                               for k, a, v, lo, hi in zip(self.parameters, self.initial,
                                                          self.values, self.lower, self.upper,
                                                          strict=True)],
                "targets": targets, "singular_values": self.singular_values.tolist(),
                "rank": self.rank, "determined": self.determined,
                "condition": self.condition if math.isfinite(self.condition) else None,
                "resolution": self.resolution.tolist(),
                "undetermined": self.undetermined(), "at_bounds": list(self.at_bounds),
                "evaluations": self.evaluations, "status": self.status,
                "reached": self.reached}

    def __str__(self) -> str:
        width = max(len(p) for p in self.parameters)
        lines = [f"{'parameter':<{width}} {'initial':>12} {'fitted':>12} {'ratio':>8}   bounds"]
        for key, a, v, lo, hi in zip(self.parameters, self.initial, self.values, self.lower,
                                     self.upper, strict=True):
            lines.append(f"{key:<{width}} {a:>12.6g} {v:>12.6g} {v / a:>8.4g}"
                         f"   [{lo:.3g}, {hi:.3g}]")
        lines.append(f"{'target':<8} {'measured Hz':>12} {'model Hz':>12} {'residual':>10}"
                     f" {'MAC':>6}")
        for i, (t, f, m) in enumerate(zip(self.targets, self.frequencies_hz, self.macs,
                                          strict=True)):
            label = f"f_{t.mode}{'d' if t.damped else ''}"
            lines.append(f"{label:<8} {t.frequency_hz:>12.6g} {f:>12.6g} "
                         f"{self.residuals[i]:>+10.2e} {'' if math.isnan(m) else f'{m:.4f}':>6}")
        s = ", ".join(f"{v:.3g}" for v in self.singular_values)
        lines.append(f"conditioning: singular values of d(relative residuals)/d(log "
                     f"parameters) {s}; rank {self.rank} of {len(self.parameters)}"
                     + (f", condition {self.condition:.3g}" if self.determined else ""))
        if not self.determined:
            lines.append(f"UNDERDETERMINED: the data fix {self.rank} combination(s) of the "
                         f"{len(self.parameters)} parameters; the fitted values are one of a "
                         "family (where along the rest depends on the start)")
        lines.append("resolution (1: fixed by the data, 0: unseen): " + ", ".join(
            f"{k} {r:.3f}" for k, r in zip(self.parameters, self.resolution, strict=True)))
        worst = float(np.max(np.abs(self.residuals)))
        if not self.reached:
            lines.append(f"the largest residual is {worst:.3g}: with these parameters the "
                         "model cannot match every target")
        if self.at_bounds:
            lines.append("at a bound: " + ", ".join(self.at_bounds)
                         + " (the optimum may lie beyond it)")
        lines.append(f"{self.evaluations} modal analyses; {self.status}")
        return "\n".join(lines)


def _model_values(model: LinearModel, targets: Sequence[ModeTarget]
                  ) -> tuple[np.ndarray, np.ndarray]:
    """Each target's frequency (damped or not, Hz) and MAC (NaN without a shape)."""
    count = max(t.mode for t in targets)
    result = model.modes(count) if model.is_sparse else model.modes()
    available = result.natural_frequencies_hz.size
    if count > available:
        raise ResvibError(f"mode = {count}: the model has {available} modes")
    frequencies, macs = [], []
    for t in targets:
        source = result.damped_frequencies_hz if t.damped else result.natural_frequencies_hz
        frequencies.append(float(source[t.mode - 1]))
        if t.shape is None:
            macs.append(math.nan)
            continue
        names = t.outputs or model.output_names
        rows = np.array([model.output_row(n) for n in names])
        if len(t.shape) != rows.shape[0]:
            raise ResvibError(f"shape of mode {t.mode}: {len(t.shape)} values for "
                              f"{rows.shape[0]} outputs ({', '.join(names)})")
        macs.append(mac(t.shape, rows @ result.mode_shapes[:, t.mode - 1]))
    return np.array(frequencies), np.array(macs)


def calibrate_model(build, initial: dict[str, float], targets: Sequence[ModeTarget],
                    bounds: dict[str, tuple[float, float]] | None = None,
                    step: float = 1e-6) -> MultiCalibration:
    """Fit several positive parameters to several measured modes: bounded least squares
    on log(parameters) with sensitivities, and the fit's conditioning.

    The residuals are the relative frequency errors (f - f_measured)/f_measured of every
    target (damped or undamped, as measured) and 1 - MAC of every measured shape; they
    are minimised by :func:`scipy.optimize.least_squares` (trust-region reflective,
    bounds on log p). At the fit the Jacobian of the residuals with respect to log p
    (central differences of ``step``) is the matrix of relative sensitivities: its
    singular values say how many parameter combinations the data determine
    (those of at least :data:`RANK_TOLERANCE`), and its right singular vectors which
    ones they cannot tell apart (three joint stiffnesses against one frequency: rank 1 of 3).

    Parameters
    ----------
    build : callable
        ``build({key: value}) -> LinearModel`` (values in each key's SI unit); the
        model whose modes are compared (a link's bending model, a frame at its pose).
    initial : dict of str to float
        Starting value of every parameter (> 0, SI).
    targets : sequence of ModeTarget
        The measurements.
    bounds : dict of str to (float, float), optional
        (lower, upper) per parameter, SI, 0 < lower <= initial <= upper; default a factor
        1000 either way.
    step : float
        Relative step of the sensitivities at the fit (of log p), dimensionless.

    Returns
    -------
    MultiCalibration

    Raises
    ------
    ResvibError
        For no parameters or targets, bad bounds, a start outside them, or a model whose
        modes cannot be computed at the start.
    """
    import scipy.optimize

    if not initial:
        raise ResvibError("parameters: give at least one")
    targets = tuple(targets)
    if not targets:
        raise ResvibError("frequency: give at least one measured mode")
    keys = tuple(initial)
    start = np.array([check_positive(f"initial value of {k}", initial[k]) for k in keys])
    bounds = dict(bounds or {})
    unknown = sorted(set(bounds) - set(keys))
    if unknown:
        raise ResvibError(f"bounds: {unknown[0]!r} is not a fitted parameter")
    lower, upper = [], []
    for key, value in zip(keys, start, strict=True):
        lo, hi = bounds.get(key, (value / 1e3, value * 1e3))
        lo, hi = check_positive(f"lower bound of {key}", lo), check_positive(
            f"upper bound of {key}", hi)
        if not lo <= value <= hi:
            raise ResvibError(f"bounds of {key} = {lo:g}:{hi:g}: must hold its start "
                              f"{value:g} (LO <= start <= HI)")
        lower.append(lo)
        upper.append(hi)
    lower, upper = np.array(lower), np.array(upper)
    measured = np.array([t.frequency_hz for t in targets])
    shaped = np.array([t.shape is not None for t in targets])
    count = [0]

    def residuals(x: np.ndarray) -> np.ndarray:
        count[0] += 1
        values = np.exp(x)
        model = build(dict(zip(keys, values.tolist(), strict=True)))
        frequencies, macs = _model_values(model, targets)
        return np.concatenate([frequencies / measured - 1.0, 1.0 - macs[shaped]])

    x0 = np.log(start)
    lo, hi = np.log(lower), np.log(upper)
    with warnings.catch_warnings():  # the trial values may be absurd; the result is judged
        warnings.simplefilter("ignore", ResvibWarning)
        residuals(x0)  # a model that cannot be built at the start is the caller's error
        fixed = lo == hi
        if np.all(fixed):
            solution, status = x0, "every parameter fixed by its bounds"
        else:
            free = ~fixed

            def reduced(y: np.ndarray) -> np.ndarray:
                x = x0.copy()
                x[free] = y
                return residuals(x)

            fit = scipy.optimize.least_squares(
                reduced, np.clip(x0[free], lo[free], hi[free]), bounds=(lo[free], hi[free]),
                method="trf", x_scale=1.0, xtol=1e-12, ftol=1e-12, gtol=1e-12, max_nfev=200)
            solution = x0.copy()
            solution[free] = fit.x
            status = fit.message
        at_fit = residuals(solution)
        jacobian = np.empty((at_fit.size, len(keys)))
        for j in range(len(keys)):
            plus, minus = solution.copy(), solution.copy()
            plus[j] += step
            minus[j] -= step
            jacobian[:, j] = (residuals(plus) - residuals(minus)) / (2 * step)
    _, s, vt = np.linalg.svd(jacobian, full_matrices=True)
    singular = np.zeros(len(keys))
    singular[:s.size] = s
    values = np.exp(solution)
    frequencies, macs = _model_values(build(dict(zip(keys, values.tolist(), strict=True))),
                                      targets)
    return MultiCalibration(keys, start, values, lower, upper, targets, frequencies, macs,
                            at_fit, singular, vt, count[0] + 1, str(status))
