"""Residual-vibration metrics: window RMS, reduction, and the thesis' sample reading.

The residual window is [t_m, t_m + t_res]. RMS is the continuous-time RMS,
(1/t_res int (y - y_rest)^2 dt)^(1/2), estimated by the trapezoidal rule on a
sampled response (and computed in closed form by :mod:`resvib.modal`); y_rest
is the output's static rest position for the final input.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .errors import ResvibError, check_positive
from .model import LinearModel
from .simulate import Response

__all__ = ["ResidualMetrics", "residual_metrics", "reduction", "rest_output",
           "thesis_sample_reading", "window_rms"]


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
        The rest position y_rest.
    """

    rms_displacement: float
    rms_acceleration: float
    t_move: float
    t_res: float
    rest: float


def rest_output(model: LinearModel, final_inputs: np.ndarray, output: str | None = None) -> float:
    """Static rest value of an output for constant inputs w (K q = B0 w)."""
    row = model.output_matrix[-1 if output is None else model.output_index(output)]
    q = np.linalg.solve(model.K, model.B0 @ np.atleast_1d(np.asarray(final_inputs, float)))
    return float(row @ q)


def window_rms(time: np.ndarray, values: np.ndarray, start: float, length: float) -> float:
    """Continuous-time RMS of sampled ``values`` over [start, start + length] (trapezoid).

    The samples inside the window are integrated by the trapezoidal rule and divided
    by the span they cover; where the window ends fall between samples this is exact
    to O(dt).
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
    """
    rest = rest_output(response.model, response.inputs[-1], output)
    y = response.output(output) - rest
    a = response.output_acceleration(output)
    return ResidualMetrics(window_rms(response.time, y, t_move, t_res),
                           window_rms(response.time, a, t_move, t_res), t_move, t_res, rest)


def reduction(value, baseline):
    """Reduction in % of ``value`` against ``baseline``: 100 (1 - value/baseline)."""
    return 100.0 * (1.0 - np.asarray(value, dtype=float) / np.asarray(baseline, dtype=float))


def thesis_sample_reading(
    response: Response, t_move: float, output: str | None = None, delay: float = 1e-3
) -> tuple[float, float]:
    """The thesis' published "RMS": |y(t*) - y_rest| and |y''(t*)| at t* = t_m + delay.

    DESIGN.md section 5: the RMS columns of Tables 2.1-2.3 are one sample taken 1 ms
    after the motion (an RMS of a one-element vector). ``response`` must contain t*.
    """
    index = int(np.argmin(np.abs(response.time - (t_move + delay))))
    if abs(response.time[index] - (t_move + delay)) > 1e-9:
        raise ResvibError(f"the response has no sample at t_m + {delay} s = {t_move + delay}")
    rest = rest_output(response.model, response.inputs[-1], output)
    return (abs(float(response.output(output)[index]) - rest),
            abs(float(response.output_acceleration(output)[index])))
