"""LQR state feedback with integral action as the benchmark, and a comparison table.

:func:`lqr_benchmark` designs LQI on the plant's proper realisation with
``control.lqr``; :func:`compare_controllers` puts the thesis' PID, a tuned PID and the
LQR side by side on the same plant and step. This room imports the continuous loop, the
sampled loop, the tuner and the metrics.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..errors import ResvibError, check_nonnegative, check_positive
from ..interop import data_frame, time_response
from ..metrics import StepMetrics, itae, step_metrics
from ..model import as_model
from ..signals import time_grid
from ..text import number
from .continuous import loop_parts
from .loop import SampledLoop
from .pid import PID, as_pid
from .step import analytic_step
from .tuning import TuneResult, tune_pid

__all__ = ["ControllerComparison", "LQRResult", "compare_controllers", "lqr_benchmark"]


@dataclass(frozen=True)
class LQRResult:
    """LQR state feedback with integral action (LQI) on the same plant.

    Attributes
    ----------
    K : ndarray, shape (1, 2n + 1)
        z = -K [x; xi], x the proper realisation of the model, xi = int (r - s) dt.
    poles : ndarray
        Closed-loop poles, 1/s.
    time, output, actuator : ndarray
        Unit-step response: times (s), the output and the actuator z (per unit of
        reference: m/m for the chain).
    metrics : StepMetrics
        python-control conventions.
    itae : float
        Over ``horizon`` (the first part of the run), output units x s^2.
    peak_actuator : float
        max |z|, m for the chain.
    Q, R : ndarray
        The weights used, SI (inverse squares of the weighted signals' units).
    """

    K: np.ndarray
    poles: np.ndarray
    time: np.ndarray
    output: np.ndarray
    actuator: np.ndarray
    metrics: StepMetrics
    itae: float
    peak_actuator: float
    Q: np.ndarray
    R: np.ndarray

    def to_dict(self) -> dict:
        """The gain, poles ([re, im], 1/s), step figures, ITAE and peak actuator signal.

        Returns
        -------
        dict
            ``K`` (SI), ``poles`` (1/s), ``metrics`` (:meth:`StepMetrics.to_dict`), ``itae``
            (output units x s^2) and ``peak_actuator`` (m for the chain).
        """
        return {"K": self.K.tolist(), "poles": [[p.real, p.imag] for p in self.poles],
                "metrics": self.metrics.to_dict(), "itae": self.itae,
                "peak_actuator": self.peak_actuator}

    def to_pandas(self):
        """The unit-step response as a pandas DataFrame (pandas is optional).

        Returns
        -------
        pandas.DataFrame
            ``t_s``, ``output`` and ``actuator``, one row a sample: s, and the output and
            the actuator z per unit of reference (m/m for the chain).
        """
        return data_frame(["t_s", "output", "actuator"],
                          np.column_stack([self.time, self.output, self.actuator]))

    def to_control(self):
        """The unit-step response as python-control's ``TimeResponseData`` (imported here).

        Returns
        -------
        control.TimeResponseData
            Times in s; ``output`` and ``actuator`` per unit of reference.
        """
        return time_response(self.time, {"output": self.output, "actuator": self.actuator},
                             title="LQR with integral action, unit step")

    def __str__(self) -> str:
        return (f"LQR with integral action: settling time "
                f"{self.metrics.SettlingTime:.4g} s, overshoot {self.metrics.Overshoot:.3g} %, "
                f"ITAE {self.itae:.4g}, peak actuator {self.peak_actuator:.4g}")


def lqr_benchmark(
    chain_or_model,
    *,
    feedback: str | Sequence[float] = "average",
    actuator: str | None = None,
    output: str | None = None,
    Q: np.ndarray | None = None,
    R: float | np.ndarray = 1.0,
    output_weight: float = 100.0,
    integral_weight: float = 1000.0,
    t_end: float = 20.0,
    dt: float = 1e-3,
    horizon: float = 10.0,
) -> LQRResult:
    """LQR with integral action (``control.lqr``) as the full-state benchmark.

    Parameters
    ----------
    chain_or_model : LinearModel or a system with linear_model()
        The plant (the physical model: the actuator acts through all its matrices).
    feedback : str or sequence of float
        The integrated error is r - s with this sensor (zero steady-state error on s): an
        output name or dimensionless coordinate weights.
    actuator, output
        See :func:`resvib.control.continuous.loop_parts`.
    Q : ndarray, shape (2n + 1, 2n + 1), optional
        State weight on [x; xi], SI (inverse squares of the state units); default
        ``output_weight`` Co^T Co (output position) + ``integral_weight`` on xi + 1e-3 I.
    R : float or ndarray
        Actuator weight (1/m^2 for the chain).
    output_weight, integral_weight : float
        Defaults for Q, SI (1/m^2 and 1/(m^2 s^2) for the chain).
    t_end, dt : float
        Step-response grid, s.
    horizon : float
        ITAE horizon, s.

    Returns
    -------
    LQRResult
    """
    import control

    parts = loop_parts(as_model(chain_or_model), feedback, actuator, output, True)
    nx = parts.A.shape[0]
    a_aug = np.zeros((nx + 1, nx + 1))
    a_aug[:nx, :nx] = parts.A
    a_aug[nx, :nx] = -parts.Cs
    b_aug = np.concatenate([parts.b, [-parts.ds]]).reshape(-1, 1)
    if Q is None:
        q = 1e-3 * np.eye(nx + 1)
        q[:nx, :nx] += check_nonnegative("output_weight", output_weight) * np.outer(
            parts.Co, parts.Co)
        q[nx, nx] += check_positive("integral_weight", integral_weight)
    else:
        q = np.asarray(Q, dtype=float)
        if q.shape != (nx + 1, nx + 1):
            raise ResvibError(f"Q has shape {q.shape}: must be ({nx + 1}, {nx + 1})")
    r = np.atleast_2d(np.asarray(R, dtype=float))
    if r.shape != (1, 1) or not r[0, 0] > 0:
        raise ResvibError(f"R = {R!r}: must be one positive number")
    gain, _, poles = control.lqr(a_aug, b_aug, q, r)
    gain = np.asarray(gain, dtype=float)
    a_cl = a_aug - b_aug @ gain
    b_cl = np.zeros((nx + 1, 1))
    b_cl[nx, 0] = 1.0
    c_y = np.concatenate([parts.Co, [0.0]]) - parts.do * gain.reshape(-1)
    c_z = -gain.reshape(-1)
    system = control.ss(a_cl, b_cl, np.vstack([c_y, c_z]), np.zeros((2, 1)))
    times = time_grid(check_positive("t_end", t_end), dt)
    response = control.step_response(system, times)
    outputs = np.asarray(response.outputs, dtype=float).reshape(2, -1)
    y, z = outputs[0], outputs[1]
    final = float(np.asarray(control.dcgain(system)).reshape(-1)[0])
    metrics = step_metrics(times, y, final_value=final,
                           stable=bool(np.max(np.real(poles)) < 0))
    window = times <= horizon
    return LQRResult(gain, np.asarray(poles), times, y, z, metrics,
                     itae(times[window], y[window]), float(np.max(np.abs(z))), q, r)


#: The figures of a controller comparison, in the order of its table, with their units
#: (``""``: per unit of reference or dimensionless).
_COMPARED = {"ITAE": "s^2", "SettlingTime": "s", "Overshoot": "%", "RMS": "",
             "PeakActuator": "", "PeakActuatorNoKick": ""}


@dataclass(frozen=True)
class ControllerComparison:
    """Controllers side by side on one plant and step (:func:`compare_controllers`).

    Attributes
    ----------
    rows : list of dict
        One per controller: ``controller`` (its label), ``gains`` ((Kp, Ki, Kd) in the
        units of the loop, None for the LQR), ``ITAE`` (output units x s^2, per unit step:
        s^2 for the chain), ``SettlingTime`` (s), ``Overshoot`` (% of the final value),
        ``RMS`` (output units), ``PeakActuator`` and ``PeakActuatorNoKick`` (max |z|, m for
        the chain); see :func:`compare_controllers`.
    """

    rows: list

    def to_dict(self) -> dict:
        """The rows under ``results``.

        Returns
        -------
        dict
            ``{"results": [row, ...]}``, each row with the keys of :attr:`rows` (units as
            there).
        """
        return {"results": [dict(row) for row in self.rows]}

    def table(self) -> tuple[list[str], list[list]]:
        """(header, rows) of the comparison, one row a controller.

        Returns
        -------
        header : list of str
            ``controller``, ``Kp``, ``Ki``, ``Kd`` and the figures with their units
            (``SettlingTime_s``, ``Overshoot_percent``, ...).
        rows : list of list
            The label, the gains (units of the loop; None for the LQR) and the figures.
        """
        from ..text import column

        header = ["controller", "Kp", "Ki", "Kd", *(column(k, u) for k, u in _COMPARED.items())]
        return header, [[row["controller"], *(row["gains"] or (None, None, None)),
                         *(row[k] for k in _COMPARED)] for row in self.rows]

    def to_pandas(self):
        """The comparison as a pandas DataFrame: the columns of :meth:`table`.

        Returns
        -------
        pandas.DataFrame
            One row a controller (units as in :meth:`table`; pandas is optional).
        """
        return data_frame(*self.table())

    def __str__(self) -> str:
        lines = []
        for row in self.rows:
            gains = "" if row["gains"] is None else f" {number(list(row['gains']))}"
            figures = ", ".join(f"{k} {number(row[k])}{' ' + u if u else ''}"
                                for k, u in _COMPARED.items())
            lines.append(f"{row['controller']}{gains}: {figures}")
        return "\n".join(lines)


def compare_controllers(
    chain_or_model,
    *,
    thesis_gains: Sequence[float] = (0.5, 3.0, 0.2),
    tuned: TuneResult | None = None,
    lqr: LQRResult | None = None,
    feedback: str | Sequence[float] = "average",
    t_end: float = 20.0,
    dt: float = 1e-3,
    horizon: float = 10.0,
) -> ControllerComparison:
    """Thesis PID, tuned PID and LQR side by side on the same plant and step.

    Parameters
    ----------
    chain_or_model : LinearModel or a system with linear_model()
        The (physical) plant.
    thesis_gains : (Kp, Ki, Kd)
        The thesis' hand-picked gains.
    tuned : TuneResult, optional
        Default: ``tune_pid(chain_or_model, 'itae')``.
    lqr : LQRResult, optional
        Default: :func:`lqr_benchmark` with its default weights.
    feedback : str or sequence of float
        The sensor: an output name or dimensionless coordinate weights.
    t_end, dt : float
        Run and Newmark step, s.
    horizon : float
        ITAE horizon, s.

    Returns
    -------
    ControllerComparison
        Its :attr:`~ControllerComparison.rows`, one per controller: ``controller``,
        ``gains``, ``ITAE``, ``SettlingTime``
        (s), ``Overshoot`` (% of final), ``RMS``, ``PeakActuator`` (max |z| in the
        Newmark + PID scheme (:class:`~resvib.control.loop.SampledLoop`) with the thesis'
        4-step pulse: includes the derivative kick Kd de/dt) and ``PeakActuatorNoKick``
        (same gains, D on the measurement), m for the chain. PID rows are from the
        analytic response (metrics) and the Newmark scheme (actuator peaks); the LQR row
        from its analytic response.
    """
    if tuned is None:
        tuned = tune_pid(chain_or_model, "itae", feedback=feedback, horizon=horizon)
    if lqr is None:
        lqr = lqr_benchmark(chain_or_model, feedback=feedback, t_end=t_end, horizon=horizon)
    rows = []
    model = as_model(chain_or_model)
    for label, gains in (("thesis PID", as_pid(thesis_gains).gains), ("tuned PID", tuned.gains)):
        step = analytic_step(chain_or_model, gains, t_end=t_end, dt=dt, sensor=feedback)
        m = step_metrics(step.time, step.output, final_value=step.dc_gain,
                         stable=math.isfinite(step.dc_gain))
        window = step.time <= horizon
        kick = SampledLoop(model, PID(*gains), dt, sensor=feedback).run(min(t_end, 5.0))
        smooth = SampledLoop(model, PID(*gains, derivative="measurement"), dt,
                             sensor=feedback).run(min(t_end, 5.0))
        rows.append({
            "controller": label, "gains": [float(g) for g in gains],
            "ITAE": itae(step.time[window], step.output[window]),
            "SettlingTime": m.SettlingTime, "Overshoot": m.Overshoot, "RMS": m.RMS,
            "PeakActuator": float(np.max(np.abs(kick.actuator))),
            "PeakActuatorNoKick": float(np.max(np.abs(smooth.actuator))),
        })
    rows.append({
        "controller": "LQR (LQI)", "gains": None, "ITAE": lqr.itae,
        "SettlingTime": lqr.metrics.SettlingTime, "Overshoot": lqr.metrics.Overshoot,
        "RMS": lqr.metrics.RMS, "PeakActuator": lqr.peak_actuator,
        "PeakActuatorNoKick": lqr.peak_actuator,
    })
    return ControllerComparison(rows)
