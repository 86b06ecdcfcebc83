"""Metrics: residual vibration after a move, and step-response figures.

Residual vibration: window RMS, reduction, and the thesis' sample reading. Step
response: settling time, overshoot, rise and peak time, steady-state value, RMS, ITAE,
with python-control ``step_info`` names and conventions, or the thesis' conventions
that reproduce Tables 2.4-2.5 (:data:`CONVENTIONS`).

The residual window is [t_m, t_m + t_res]. RMS is the continuous-time RMS,
(1/t_res int (y - y_rest)^2 dt)^(1/2), estimated by the trapezoidal rule on a
sampled response (and computed in closed form by :mod:`resvib.solvers.modal`); y_rest
is the output's static rest position for the final input.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from .errors import ResvibError, check_positive
from .response import Response

__all__ = ["JSON_NAMES", "ResidualMetrics", "residual_metrics", "reduction",
           "thesis_sample_reading", "window_rms", "CONVENTIONS", "Conventions",
           "StepMetrics", "itae", "overshoot", "peak_time", "rise_time", "rms",
           "settling_range", "settling_time", "steady_state_value", "step_metrics",
           "undershoot", "envelope_settling_time"]

#: JSON keys of the figures python-control's ``step_info`` does not define (those keep
#: python-control's names, for interop: RiseTime, SettlingTime, SettlingMin, SettlingMax,
#: Overshoot, Undershoot, Peak, PeakTime, SteadyStateValue)
JSON_NAMES = {"SteadyStateError": "steady_state_error", "RMS": "rms",
              "PeakDisplacement": "peak_displacement"}


@dataclass(frozen=True)
class ResidualMetrics:
    """Residual vibration of one output after a move.

    Attributes
    ----------
    rms_displacement : float
        RMS of y - y_rest over the window (output units, m or rad).
    rms_acceleration : float
        RMS of y'' over the window (units per s^2).
    t_move, t_res : float
        Window start and length, s.
    rest : float
        The rest position y_rest (output units, m or rad).
    """

    rms_displacement: float
    rms_acceleration: float
    t_move: float
    t_res: float
    rest: float

    def to_dict(self) -> dict:
        """``{"rms_displacement", "rms_acceleration", "t_move", "t_res", "rest"}`` (SI).

        Returns
        -------
        dict of str to float
            The fields, SI (output units, output units per s^2, s, s, output units).
        """
        return dataclasses.asdict(self)

    def __str__(self) -> str:
        return (f"residual window [{self.t_move:.6g}, {self.t_move + self.t_res:.6g}] s: RMS "
                f"displacement {self.rms_displacement:.6g}, RMS acceleration "
                f"{self.rms_acceleration:.6g} (rest {self.rest:.6g})")


def window_rms(time: np.ndarray, values: np.ndarray, start: float, length: float) -> float:
    """Continuous-time RMS of sampled ``values`` over [start, start + length] (trapezoid).

    The samples inside the window are integrated by the trapezoidal rule and divided
    by the span they cover; where the window ends fall between samples this is exact
    to O(dt).

    Parameters
    ----------
    time : ndarray
        Sample times, s.
    values : ndarray
        Samples, in any unit.
    start, length : float
        Window start and length, s.

    Returns
    -------
    float
        The RMS, in the unit of ``values``.

    Raises
    ------
    ResvibError
        If the window holds fewer than two samples or the samples end before it does.
    """
    length = check_positive("t_res", length)
    mask = (time >= start - 1e-9) & (time <= start + length + 1e-9)
    if mask.sum() < 2:
        raise ResvibError(
            f"t_res = {length}: the response has fewer than two samples in the residual window"
        )
    t, v = time[mask], values[mask]
    step = float(np.max(np.diff(t)))
    if t[-1] - t[0] < length - 2 * step * (1 + 1e-6):
        raise ResvibError(
            f"t_res = {length}: the response ends at {time[-1]:.6g} s, before t_m + t_res"
        )
    return float(np.sqrt(np.trapezoid(v**2, t) / (t[-1] - t[0])))


def residual_metrics(
    response: Response, t_move: float, t_res: float = 4.0, output: str | None = None
) -> ResidualMetrics:
    """Residual RMS of displacement and acceleration of one output after the move.

    Parameters
    ----------
    response : Response
        A response that covers [t_move, t_move + t_res].
    t_move : float
        End of the motion t_m, s.
    t_res : float
        Window length, s (the thesis uses 4 s).
    output : str, optional
        Output name (default: the model's last output, the end mass of a chain).

    Returns
    -------
    ResidualMetrics
    """
    rest = response.model.rest_output(response.inputs[-1], output)
    y = response.output(output) - rest
    a = response.output_acceleration(output)
    return ResidualMetrics(window_rms(response.time, y, t_move, t_res),
                           window_rms(response.time, a, t_move, t_res), t_move, t_res, rest)


def reduction(value, baseline):
    """Reduction in % of ``value`` against ``baseline``: 100 (1 - value/baseline).

    Parameters
    ----------
    value, baseline : float or array_like
        The reduced and the reference figure, in any unit (the same for both; broadcast
        together).

    Returns
    -------
    ndarray
        Reduction, % (0-d for scalars).
    """
    return 100.0 * (1.0 - np.asarray(value, dtype=float) / np.asarray(baseline, dtype=float))


def thesis_sample_reading(
    response: Response, t_move: float, output: str | None = None, delay: float = 1e-3
) -> tuple[float, float]:
    """The thesis' published "RMS": |y(t*) - y_rest| and |y''(t*)| at t* = t_m + delay.

    docs/design.md section 5: the RMS columns of Tables 2.1-2.3 are one sample taken 1 ms
    after the motion (an RMS of a one-element vector). ``response`` must contain t*.

    Parameters
    ----------
    response : Response
        Must have a sample at t* (to 1e-9 s).
    t_move : float
        End of the motion t_m, s.
    output : str, optional
        Output name (default: the model's last output).
    delay : float
        t* - t_m, s.

    Returns
    -------
    displacement : float
        abs(y(t*) - y_rest), output units (m or rad).
    acceleration : float
        abs(y''(t*)), output units per s^2.

    Raises
    ------
    ResvibError
        If the response has no sample at t*.
    """
    index = int(np.argmin(np.abs(response.time - (t_move + delay))))
    if abs(response.time[index] - (t_move + delay)) > 1e-9:
        raise ResvibError(f"the response has no sample at t_m + {delay} s = {t_move + delay}")
    rest = response.model.rest_output(response.inputs[-1], output)
    return (abs(float(response.output(output)[index]) - rest),
            abs(float(response.output_acceleration(output)[index])))


# ================================================================== metrics
@dataclass(frozen=True)
class Conventions:
    """How the step metrics are defined.

    Attributes
    ----------
    name : str
        Label.
    final_value : {'dcgain', 'last', 'window'}
        SteadyStateValue: the closed loop's DC gain where known (python-control's
        ``step_info`` on a system), the last sample (``step_info`` on data), or the mean
        over the last ``final_window`` seconds (thesis).
    final_window : float
        Window for ``'window'``, s.
    settling_threshold : float
        Band half-width relative to |final value| (dimensionless, 0.02).
    settling_side : {'both', 'below'}
        'both': the last exit from final*(1 +- threshold) (python-control). 'below':
        the last time the output is below final*(1 - threshold) (what reproduces the
        thesis' t_s; its "stays within 2 %" is not applied above the band).
    overshoot_relative_to : {'final', 'reference'}
        100 (max - final)/final (python-control) or 100 (max - final)/reference (thesis,
        reported only when the output exceeds the reference, else None).
    rise_time_limits : (float, float)
        Fractions of the final value between which RiseTime is measured (dimensionless).
    """

    name: str
    final_value: str = "dcgain"
    final_window: float = 5.0
    settling_threshold: float = 0.02
    settling_side: str = "both"
    overshoot_relative_to: str = "final"
    rise_time_limits: tuple[float, float] = (0.1, 0.9)


#: Named metric conventions: python-control ``step_info`` and the thesis (Tables 2.4-2.5).
CONVENTIONS: dict[str, Conventions] = {
    "python-control": Conventions("python-control"),
    "thesis": Conventions(
        "thesis", final_value="window", final_window=5.0, settling_side="below",
        overshoot_relative_to="reference",
    ),
}


def _conventions(conventions: str | Conventions) -> Conventions:
    if isinstance(conventions, Conventions):
        return conventions
    if conventions not in CONVENTIONS:
        raise ResvibError(
            f"conventions = {conventions!r}: must be one of {', '.join(CONVENTIONS)}"
        )
    return CONVENTIONS[conventions]


def _series(time, y) -> tuple[np.ndarray, np.ndarray]:
    t = np.asarray(time, dtype=float).reshape(-1)
    values = np.asarray(y, dtype=float).reshape(-1)
    if t.size != values.size or t.size < 2:
        raise ResvibError(
            f"time and output have {t.size} and {values.size} samples: must be equal and >= 2"
        )
    return t, values


def steady_state_value(time, y, window: float | None = None) -> float:
    """Final value: the mean of y over the last ``window`` seconds, or the last sample.

    Parameters
    ----------
    time, y : array_like
        Samples (s, output units).
    window : float, optional
        Averaging window, s; None takes the last sample.

    Returns
    -------
    float
        Output units.
    """
    t, values = _series(time, y)
    if window is None:
        return float(values[-1])
    window = check_positive("final_window", window)
    return float(np.mean(values[t >= t[-1] - window]))


def settling_time(time, y, final: float, threshold: float = 0.02,
                  side: str = "both") -> float | None:
    """Time after which y stays in the band around ``final`` (last exit), s.

    Parameters
    ----------
    time, y : array_like
        Samples (s, output units).
    final : float
        Final value (output units).
    threshold : float
        Band half-width relative to |final| (dimensionless).
    side : {'both', 'below'}
        'both': |y - final| < threshold |final|; 'below': y > (1 - threshold) final.

    Returns
    -------
    float or None
        The first sample time after the last one outside the band (python-control
        convention), s; 0 if never outside, None if not settled (or final not finite/0).
    """
    t, values = _series(time, y)
    if final is None or not math.isfinite(final) or final == 0.0:
        return None
    if side == "both":
        outside = np.abs(values / final - 1.0) >= threshold
    elif side == "below":
        outside = values / final < 1.0 - threshold
    else:
        raise ResvibError(f"side = {side!r}: must be 'both' or 'below'")
    index = np.nonzero(outside)[0]
    if index.size == 0:
        return 0.0
    settled = int(index[-1]) + 1
    if settled >= t.size:
        return None
    return float(t[settled])


def rise_time(time, y, final: float, limits: tuple[float, float] = (0.1, 0.9)) -> float | None:
    """Time from first reaching limits[0]*final to first reaching limits[1]*final, s.

    Parameters
    ----------
    time, y : array_like
        Samples (s, output units).
    final : float
        Final value (output units).
    limits : (float, float)
        Fractions of ``final`` (dimensionless).

    Returns
    -------
    float or None
        Rise time, s; None if ``final`` is 0 or not finite, or a limit is never reached.
    """
    t, values = _series(time, y)
    if final is None or not math.isfinite(final) or final == 0.0:
        return None
    sign = np.sign(final)
    lower = np.nonzero(sign * (values - limits[0] * final) >= 0)[0]
    upper = np.nonzero(sign * (values - limits[1] * final) >= 0)[0]
    if lower.size == 0 or upper.size == 0:
        return None
    return float(t[upper[0]] - t[lower[0]])


def peak_time(time, y) -> float:
    """Time of the peak |y|, s (python-control ``PeakTime``).

    Parameters
    ----------
    time, y : array_like
        Samples (s, output units).

    Returns
    -------
    float
        s.
    """
    t, values = _series(time, y)
    return float(t[int(np.argmax(np.abs(values)))])


def overshoot(y, final: float, reference: float | None = None) -> float | None:
    """Percent overshoot.

    Parameters
    ----------
    y : array_like
        Output samples (output units).
    final : float
        Final value (output units).
    reference : float, optional
        Step height (output units). None: 100 (max - final)/|final|, 0 if the output
        never exceeds the final value (python-control). A number: the thesis' 100 (max -
        final)/|reference|, None where the output never exceeds the reference (its "-"
        cells).

    Returns
    -------
    float or None
        Percent.
    """
    values = np.asarray(y, dtype=float).reshape(-1)
    if final is None or not math.isfinite(final):
        return None
    if reference is None:
        if final == 0.0:
            return None
        peak = float(np.max(np.sign(final) * values))
        excess = abs(peak) - abs(final)
        return float(abs(100.0 * excess / final)) if excess > 0 else 0.0
    if reference == 0.0:
        return None
    peak = float(np.max(np.sign(reference) * values)) * np.sign(reference)
    if abs(peak) <= abs(reference):
        return None
    return float(100.0 * (peak - final) / abs(reference))


def rms(y) -> float:
    """Root mean square of the samples (over the whole run), output units.

    Parameters
    ----------
    y : array_like
        Samples (output units).

    Returns
    -------
    float
        RMS, output units.
    """
    values = np.asarray(y, dtype=float).reshape(-1)
    return float(np.sqrt(np.mean(values**2)))


def itae(time, y, reference: float = 1.0) -> float:
    """Integral of t |r - y| dt by the trapezoidal rule, output units x s^2.

    Parameters
    ----------
    time, y : array_like
        Samples (s, output units).
    reference : float
        Step height r (output units).

    Returns
    -------
    float
        ITAE, output units x s^2.
    """
    t, values = _series(time, y)
    return float(np.trapezoid(t * np.abs(reference - values), t))


@dataclass(frozen=True)
class StepMetrics:
    """Step-response figures (python-control ``step_info`` key names).

    Attributes
    ----------
    SettlingTime : float or None
        s; None if not settled within the run or not stable.
    SteadyStateError : float or None
        reference - SteadyStateValue (output units).
    RMS : float or None
        RMS of the output over the run (output units).
    Overshoot : float or None
        Percent (see :class:`Conventions`).
    RiseTime, PeakTime : float or None
        s.
    SteadyStateValue : float or None
        Final value of the output (output units).
    Peak : float or None
        max |y| (output units).
    conventions : str
        Name of the conventions used.
    SettlingMin, SettlingMax : float or None
        The least and the largest output after the rise (from the first sample at the
        upper rise-time limit on), each bounded by SteadyStateValue as python-control
        bounds them (output units); None where the output never rises that far.
    Undershoot : float or None
        Percent of the final value by which the output goes the other way, 0 if it never
        does (python-control).

    Notes
    -----
    python-control's ``step_info`` gives these nine names (RiseTime, SettlingTime,
    SettlingMin, SettlingMax, Overshoot, Undershoot, Peak, PeakTime, SteadyStateValue);
    SteadyStateError and RMS are resvib's own. The thesis' conventions
    (:data:`CONVENTIONS` ``"thesis"``) differ in three: SteadyStateValue is the mean of the
    last 5 s (not the DC gain), Overshoot is relative to the unit step (not to the final
    value) and None where the output stays below the step, and SettlingTime is the last
    time below the band (the band above is not applied). The others are computed as
    python-control computes them, about that final value.
    """

    SettlingTime: float | None
    SteadyStateError: float | None
    RMS: float | None
    Overshoot: float | None
    RiseTime: float | None
    PeakTime: float | None
    SteadyStateValue: float | None
    Peak: float | None
    conventions: str
    SettlingMin: float | None = None
    SettlingMax: float | None = None
    Undershoot: float | None = None

    def to_dict(self) -> dict:
        """The metrics as a plain dict (python-control key names).

        Returns
        -------
        dict of str to float or None
            The figures in the units of :class:`StepMetrics` (s, output units, percent).
        """
        return {JSON_NAMES.get(k, k): getattr(self, k) for k in (
            "SettlingTime", "SteadyStateError", "RMS", "Overshoot", "RiseTime", "PeakTime",
            "SteadyStateValue", "Peak", "SettlingMin", "SettlingMax", "Undershoot")}

    def __str__(self) -> str:
        return "\n".join(f"  {key:<18} {'-' if value is None else f'{value:.6g}'}"
                         for key, value in self.to_dict().items())


def step_metrics(
    time,
    y,
    *,
    reference: float = 1.0,
    conventions: str | Conventions = "python-control",
    final_value: float | None = None,
    stable: bool = True,
) -> StepMetrics:
    """Step-response metrics of samples y(t).

    Parameters
    ----------
    time, y : array_like
        Samples (s, output units) from t = 0.
    reference : float
        Step height (output units).
    conventions : str or Conventions
        ``"python-control"`` or ``"thesis"`` (see :data:`CONVENTIONS`).
    final_value : float, optional
        The final value (output units) to use for ``final_value='dcgain'`` conventions
        (e.g. the DC gain of the closed loop); without it the last sample is used.
    stable : bool
        False for a loop that is not asymptotically stable (unstable, or marginal
        such as an undamped plant without D action): SettlingTime and
        SteadyStateError are None, never a number read from a signal that does not
        settle; the other figures describe the samples as they are.
        :func:`step_summary` reports no figure at all for such a loop.

    Returns
    -------
    StepMetrics
    """
    conv = _conventions(conventions)
    t, values = _series(time, y)
    if not np.all(np.isfinite(values)):
        return StepMetrics(None, None, None, None, None, None, None, None, conv.name)
    if conv.final_value == "window":
        final = steady_state_value(t, values, conv.final_window)
    elif conv.final_value == "dcgain" and final_value is not None:
        final = float(final_value)
    else:
        final = float(values[-1])
    ts = settling_time(t, values, final, conv.settling_threshold, conv.settling_side)
    if not stable:
        ts = None
    os_ = overshoot(values, final,
                    reference if conv.overshoot_relative_to == "reference" else None)
    low, high = settling_range(values, final, conv.rise_time_limits[1])
    return StepMetrics(
        SettlingTime=ts,
        SteadyStateError=float(reference - final) if stable else None,
        RMS=rms(values),
        Overshoot=os_,
        RiseTime=rise_time(t, values, final, conv.rise_time_limits),
        PeakTime=peak_time(t, values),
        SteadyStateValue=final,
        Peak=float(np.max(np.abs(values))),
        conventions=conv.name,
        SettlingMin=low,
        SettlingMax=high,
        Undershoot=undershoot(values, final),
    )


def settling_range(y, final: float, limit: float = 0.9) -> tuple[float | None, float | None]:
    """python-control's SettlingMin and SettlingMax: the output's range after the rise.

    Parameters
    ----------
    y : array_like
        Output samples (output units).
    final : float
        Final value (output units).
    limit : float
        The upper rise-time limit, a fraction of ``final`` (dimensionless, 0.9).

    Returns
    -------
    (float or None, float or None)
        min and max of y from the first sample at ``limit * final`` on, bounded by
        ``final`` (output units); (None, None) if ``final`` is 0 or not finite or the
        output never gets there.
    """
    values = np.asarray(y, dtype=float).reshape(-1)
    if final is None or not math.isfinite(final) or final == 0.0:
        return None, None
    reached = np.nonzero(np.sign(final) * (values - limit * final) >= 0)[0]
    if reached.size == 0:
        return None, None
    after = values[int(reached[0]):]
    return float(min(after.min(), final)), float(max(after.max(), final))


def undershoot(y, final: float) -> float | None:
    """Percent undershoot: how far the output goes against the final value (python-control).

    Parameters
    ----------
    y : array_like
        Output samples (output units).
    final : float
        Final value (output units).

    Returns
    -------
    float or None
        -100 y_us / final for the sample y_us of least sign(final) y when that is
        negative, else 0, percent; None if ``final`` is 0 or not finite.
    """
    values = np.asarray(y, dtype=float).reshape(-1)
    if final is None or not math.isfinite(final) or final == 0.0:
        return None
    lowest = float(values[int(np.argmin(np.sign(final) * values))])
    return float(-100.0 * lowest / final) if np.sign(final) * lowest < 0 else 0.0


def envelope_settling_time(time, y, band: float = 0.02,
                           interpolate: bool = False) -> float | None:
    """Last exit of a decaying response from the band |y| < band x max|y|, s.

    Parameters
    ----------
    time, y : array_like
        Samples (s, output units) of a response that should die out (an impulse
        response, reference 0).
    band : float
        Band half-width as a fraction of the peak |y| (dimensionless).
    interpolate : bool
        False: the first sample after the last one outside (python-control's
        convention, :func:`settling_time` on the envelope 1 + |y|/peak about 1); True:
        the band crossing interpolated linearly between those two samples (as MATLAB's
        ``lsiminfo`` reports it).

    Returns
    -------
    float or None
        Settling time, s; None if the peak is 0 or not finite, or the last sample is
        outside the band.
    """
    t, values = _series(time, y)
    magnitude = np.abs(values)
    peak = float(np.max(magnitude))
    if peak == 0.0 or not math.isfinite(peak):
        return None
    if not interpolate:
        return settling_time(t, 1.0 + magnitude / peak, 1.0, band, "both")
    limit = band * peak
    outside = np.nonzero(magnitude >= limit)[0]
    last = int(outside[-1])
    if last + 1 >= values.size:
        return None
    drop = magnitude[last] - magnitude[last + 1]
    fraction = (magnitude[last] - limit) / drop if drop > 0 else 1.0
    return float(t[last] + fraction * (t[last + 1] - t[last]))
