"""Unit-step response of a PID loop, analytic or as the sampled scheme runs, as one result.

:func:`step_response` returns a :class:`StepResult`: the response samples, the step
figures (:class:`~resvib.metrics.StepMetrics`, python-control's ``step_info`` names, or
the thesis' conventions that reproduce Tables 2.4-2.5), the continuous verdict and, for
the sampled scheme, the discrete one. A loop that is not stable is a valid answer that
says so: it has no step figures (they would be garbage), and its response is kept up to
where it first leaves :data:`GROWTH_LIMIT` times the unit step (it is cut there), so that
it can be written and drawn. This room imports the continuous and sampled loops and the
metrics.
"""

from __future__ import annotations

import contextlib
import warnings
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from ..errors import ResvibError, check_positive
from ..interop import data_frame, history_response
from ..metrics import CONVENTIONS, Conventions, StepMetrics, step_metrics
from ..model import as_model
from ..names import STEP_METHODS
from ..signals import time_grid
from ..text import column, fields, number
from .continuous import output_row, pid_loop
from .loop import SampledLoop, default_dt
from .pid import PID, as_pid
from .stability import Stability, continuous_stability

__all__ = ["GROWTH_LIMIT", "METHODS", "STEP_INFO", "AnalyticStep", "StepResult",
           "analytic_step", "step_response"]

#: How the step response is computed.
METHODS = STEP_METHODS

#: python-control's ``step_info`` keys, in its order: every StepResult reports them all.
STEP_INFO = ("RiseTime", "SettlingTime", "SettlingMin", "SettlingMax", "Overshoot",
             "Undershoot", "Peak", "PeakTime", "SteadyStateValue")

#: The step figures of ``resvib step --json``: :data:`STEP_INFO`, then resvib's own.
_FIGURES = STEP_INFO + ("steady_state_error", "rms")

#: An unstable loop's response is kept up to its first sample beyond this many times the
#: unit step (or not finite), dimensionless: what grows past it shows nothing more.
GROWTH_LIMIT = 1e3


@dataclass(frozen=True)
class AnalyticStep:
    """Unit-step response of a continuous closed loop.

    Attributes
    ----------
    time : ndarray
        Sample times, s.
    output : ndarray
        The judged output (x4 for the chain), per unit step (output units per unit of
        reference).
    actuator : ndarray or None
        The regular part of the actuator signal z (without the derivative-kick
        impulse), in actuator units per unit of reference (m for the chain); None where
        computed from a transfer function.
    poles : ndarray
        Closed-loop poles, 1/s.
    dc_gain : float
        Final value of the output for a unit step, output units per unit of reference
        (nan if not stable).
    system : object
        The python-control TransferFunction or StateSpace used.
    """

    time: np.ndarray
    output: np.ndarray
    actuator: np.ndarray | None
    poles: np.ndarray
    dc_gain: float
    system: object = field(repr=False)


def analytic_step(system, law, *, t_end: float = 60.0, dt: float = 1e-3,
                  sensor: str | Sequence[float] = "average", actuator: str | None = None,
                  output: str | None = None, input_derivatives: bool = True) -> AnalyticStep:
    """Unit-step response of the continuous closed loop by python-control.

    Parameters
    ----------
    system : LinearModel or a system with linear_model()
        The plant. A system that derives its closed loop symbolically
        (``closed_loop_transfer_function``, the Chain's eq. 2.42) supplies the transfer
        function when D acts on the error and the actuator acts through all its input
        matrices; otherwise :func:`pid_loop` gives the state space.
    law : PID or (Kp, Ki, Kd)
        The gains.
    t_end, dt : float
        Grid 0, dt, ..., t_end, s.
    sensor, actuator, output, input_derivatives
        See :func:`loop_parts`.

    Returns
    -------
    AnalyticStep
    """
    import control

    law = as_pid(law)
    times = time_grid(check_positive("t_end", t_end), dt)
    model = as_model(system)
    symbolic = getattr(system, "closed_loop_transfer_function", None)
    tf = None
    if symbolic is not None and law.derivative == "error" and input_derivatives:
        weights = model.weights(sensor)
        tf = symbolic(law.gains, weights, output_row(model, output)[1])
    if tf is not None:
        with _growing():
            y = np.asarray(control.step_response(tf, times).outputs, dtype=float).reshape(-1)
        poles = np.roots(np.asarray(tf.den[0][0], dtype=float))
        system_used, actuator_signal = tf, None
        verdict = continuous_stability(poles)
    else:
        loop = pid_loop(model, law, sensor=sensor, actuator=actuator, output=output,
                        input_derivatives=input_derivatives)
        system_used = loop.to_statespace()
        with _growing():
            response = control.step_response(system_used, times)
        outputs = np.asarray(response.outputs, dtype=float).reshape(2, -1)
        y, actuator_signal = outputs[0], outputs[1]
        poles = loop.poles
        verdict = loop.stability
    dc = (float(np.real(np.atleast_1d(control.dcgain(system_used)).reshape(-1)[0]))
          if verdict.stable else np.nan)
    return AnalyticStep(times, y, actuator_signal, poles, dc, system_used)


@contextlib.contextmanager
def _growing():
    """An unstable loop's response overflows: computed quietly, cut by :func:`_cut`."""
    with warnings.catch_warnings(), np.errstate(over="ignore", invalid="ignore"):
        warnings.simplefilter("ignore", RuntimeWarning)
        yield


def _cut(time: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray, float | None]:
    """The samples before the first one beyond GROWTH_LIMIT (or not finite), and the time
    of that first sample (s; None when every sample stays within)."""
    beyond = np.flatnonzero(~(np.abs(y) <= GROWTH_LIMIT))
    if beyond.size == 0:
        return time, y, None
    end = max(int(beyond[0]), 2)
    return time[:end], y[:end], float(time[min(end, time.size - 1)])


def _pairs(values: np.ndarray) -> list[list[float]]:
    order = np.lexsort((values.imag, values.real))
    return [[float(values[i].real), float(values[i].imag)] for i in order]


@dataclass(frozen=True, eq=False)
class StepResult:
    """Unit-step response of a PID loop.

    Attributes
    ----------
    method : {"analytic", "newmark"}
        python-control step response of the continuous loop, or the sampled scheme.
    law : PID
        The control law.
    conventions : str
        Metric conventions (``python-control`` or ``thesis``).
    time, output : ndarray
        The response (s, output units). An unstable loop's is cut at its first sample
        beyond :data:`GROWTH_LIMIT` times the unit step (see ``cut_at``).
    metrics : StepMetrics or None
        The step figures; None when not stable.
    continuous : Stability
        Verdict on the continuous closed loop.
    discrete : Stability or None
        Verdict on the sampled scheme's one-step map (newmark).
    output_name : str
        The judged output.
    output_unit : str
        Its unit (``m`` or ``rad``; ``""`` where not known).
    cut_at : float or None
        Where an unstable loop's response left :data:`GROWTH_LIMIT` times the unit step
        and was cut, s; None when it was not cut.
    """

    method: str
    law: PID
    conventions: str
    time: np.ndarray | None = field(repr=False)
    output: np.ndarray | None = field(repr=False)
    metrics: StepMetrics | None
    continuous: Stability = field(repr=False)
    discrete: Stability | None = field(default=None, repr=False)
    output_name: str = ""
    output_unit: str = ""
    cut_at: float | None = None

    @property
    def stable(self) -> bool:
        """The continuous loop and, for the sampled scheme, its one-step map are stable."""
        return self.continuous.stable and (self.discrete is None or self.discrete.stable)

    def to_dict(self) -> dict:
        """The ``resvib step --json`` schema.

        python-control's nine ``step_info`` keys (:data:`STEP_INFO`: ``RiseTime``,
        ``SettlingTime``, ``SettlingMin``, ``SettlingMax``, ``Overshoot``, ``Undershoot``,
        ``Peak``, ``PeakTime``, ``SteadyStateValue``), then ``steady_state_error`` and
        ``rms`` (None where undefined, all None when not stable; the thesis' conventions
        differ as :class:`~resvib.metrics.StepMetrics` says), ``stable``, ``poles``
        ([[re, im], ...] of the continuous loop, 1/s), ``worst_pole`` ([re, im], 1/s: the
        continuous pole of largest real part; for Newmark the s-plane equivalent
        log(mu)/dt of the discrete map's eigenvalue mu of largest modulus, i.e. of what
        really runs) and, for Newmark, ``spectral_radius`` (|mu|).

        Returns
        -------
        dict
            The keys above; times in s, output figures in output units, Overshoot and
            Undershoot in %.
        """
        figures = self.metrics.to_dict() if self.metrics is not None else {}
        out = {key: figures.get(key) for key in _FIGURES}
        worst = self.continuous.worst if self.discrete is None else \
            self.discrete.equivalent_pole
        out |= {"stable": self.stable, "poles": _pairs(self.continuous.eigenvalues),
                "worst_pole": [float(worst.real), float(worst.imag)]}
        if self.discrete is not None:
            out["spectral_radius"] = self.discrete.margin
        return out

    @property
    def settled(self) -> bool:
        """The output settled in the band within the run (a settling time was found)."""
        return self.metrics is not None and self.metrics.SettlingTime is not None

    def _check_run(self) -> None:
        if self.time is None:
            raise ResvibError("step: no response was computed")

    def _threshold(self) -> float:
        """The settling band's half-width relative to the final value (0.02)."""
        conventions = self.conventions
        if not isinstance(conventions, Conventions):
            conventions = CONVENTIONS[conventions]
        return conventions.settling_threshold

    def band(self) -> tuple[float, float]:
        """The settling band about the final value, (lower, upper) in output units.

        Returns
        -------
        (float, float)
            SteadyStateValue (1 -+ the conventions' threshold, 2 %).

        Raises
        ------
        ResvibError
            If the loop is not stable (no final value).
        """
        if self.metrics is None or self.metrics.SteadyStateValue is None:
            raise ResvibError("step: the loop is not stable, so it has no final value")
        final = self.metrics.SteadyStateValue
        width = self._threshold() * abs(final)
        return final - width, final + width

    def time_limit(self) -> float:
        """End of the plotted time axis, s: the response's active part, not its flat tail.

        1.5 times the settling time (at least 1.5 times the peak time and 50 samples),
        capped at the run; the whole run when the output did not settle within it.

        Returns
        -------
        float
            s.
        """
        self._check_run()
        end = float(self.time[-1])
        if not self.settled:
            return end
        active = max(float(self.metrics.SettlingTime), float(self.metrics.PeakTime or 0.0))
        floor = 50 * float(self.time[1] - self.time[0]) if self.time.size > 1 else end
        return min(end, max(1.5 * active, floor))

    def history(self) -> tuple[list[str], list[list[float]]]:
        """(header, rows) of the response: what ``resvib step --csv`` writes.

        Returns
        -------
        header : list of str
            ``t_s`` and the output with its unit (``x4_m``), per unit step.
        rows : list of list of float
            One row per sample: t in s, the output in its unit (m or rad); an unstable
            loop's up to where it was cut (:attr:`cut_at`).
        """
        self._check_run()
        return (["t_s", column(self.output_name, self.output_unit)],
                np.column_stack([self.time, self.output]).tolist())

    def to_pandas(self):
        """The step response as a pandas DataFrame: the columns of :meth:`history`.

        Returns
        -------
        pandas.DataFrame
            ``t_s`` and the output with its unit (``x4_m``), per unit step.
        """
        return data_frame(*self.history())

    def to_control(self):
        """The step response as python-control's ``TimeResponseData`` (imported here).

        Returns
        -------
        control.TimeResponseData
            Times in s; the output by its column name (``x4_m``), per unit step.
        """
        return history_response(*self.history(), title=f"step response, PID {self.law.gains}")

    def plot(self, ax=None, *, path=None, label: str | None = None, title: str | None = None):
        """The step response zoomed to its active part, with the reference, the settling
        band and the settling time; returns ax.

        Every legend entry says what it is: the output (named, with its unit), the unit
        step reference, the +-2 % band about the final value and the settling time t_s,
        or "not settled within the ... s window" (also in the title) when the output
        never stays in the band; the time axis then shows the whole run. An unstable loop
        is drawn as it grows, up to where it was cut, and the title says "UNSTABLE".

        Parameters
        ----------
        ax : matplotlib Axes, optional
            Where to draw (default a new figure); a file name here is taken as ``path``.
        path : str or Path, optional
            Write the figure there (the extension gives the format), atomically.
        label : str, optional
            Legend label of the response; default the output, the method and the law.
        title : str, optional
            Title; default the law (and "not settled ..." where it applies).

        Returns
        -------
        matplotlib Axes
        """
        from ..plot import axes, finish, target

        ax, path = target(ax, path)
        created = ax is None
        ax = axes(ax)
        self._check_run()
        unit = f" ({self.output_unit})" if self.output_unit else ""
        ax.plot(self.time, self.output, lw=1, label=label or (
            f"{self.output_name}{unit}, {self.method} ({self.law.label()})"))
        ax.axhline(1.0, color="k", lw=0.6, ls="--", label=f"reference: unit step{unit}")
        ax.set(xlabel="time (s)", ylabel=f"{self.output_name}{unit}")
        ax.grid(True, alpha=0.3)
        if not self.stable:
            ax.plot([], [], " ", label=self._unstable_text())
            ax.set_xlim(0.0, float(self.time[-1]))
            ax.set_title(title or f"unit step, PID {self.law.label()}: UNSTABLE", fontsize=10)
            ax.legend(fontsize=8, loc="upper left")
            return finish(ax, path, created)
        low, high = self.band()
        percent = 100 * self._threshold()
        ax.axhspan(low, high, facecolor="tab:green", alpha=0.3, edgecolor="tab:green",
                   lw=0.6, label=f"±{percent:g} % band about the final value "
                                 f"{self.metrics.SteadyStateValue:.4g} {self.output_unit}")
        window = f"not settled within the {float(self.time[-1]):g} s window"
        if self.settled:
            t_s = float(self.metrics.SettlingTime)
            ax.axvline(t_s, color="tab:red", lw=0.8, ls=":",
                       label=f"settling time t_s = {t_s:.4g} s")
        else:
            ax.plot([], [], " ", label=window)
        ax.set_xlim(0.0, self.time_limit())
        ax.set_title(title or f"unit step, PID {self.law.label()}"
                     + ("" if self.settled else f": {window}"), fontsize=10)
        ax.legend(fontsize=8, loc="lower right")
        return finish(ax, path, created)

    def _unstable_text(self) -> str:
        """What an unstable loop's text and figure say: its worst pole and the cut."""
        worst = self.to_dict()["worst_pole"]
        text = f"UNSTABLE: worst pole {number(worst[0])} {'+-' if worst[1] else '+'} " \
               f"{number(abs(worst[1]))}j 1/s"
        if self.discrete is not None and not self.discrete.stable:
            text += f", discrete spectral radius {self.discrete.margin:.6g} > 1"
        if self.cut_at is not None:
            limit = f"{GROWTH_LIMIT:g} {self.output_unit}".strip()
            text += (f"; the response is cut at t = {self.cut_at:.6g} s, where "
                     f"|{self.output_name}| first exceeds {limit}")
        return text

    def __str__(self) -> str:
        lines = [f"unit step of the PID loop {self.law.label()} ({self.method}, "
                 f"{self.conventions} conventions)"]
        data = self.to_dict()
        out = self.output_unit
        units = {"RiseTime": "s", "SettlingTime": "s", "SettlingMin": out, "SettlingMax": out,
                 "Overshoot": "%", "Undershoot": "%", "Peak": out, "PeakTime": "s",
                 "SteadyStateValue": out, "steady_state_error": out, "rms": out,
                 "worst_pole": "1/s"}
        rows = [(key, value, units.get(key, "")) for key, value in data.items()
                if key != "poles"]
        poles = data["poles"]
        worst = max(poles, key=lambda p: p[0]) if poles else None
        rows.append(("poles", f"{len(poles)}, slowest {number(worst)} 1/s"))
        lines.append(fields(rows))
        if not self.stable:
            lines.append(f"  {self._unstable_text()}; no step metrics")
        return "\n".join(lines)


def step_response(system, law, *, method: str = "analytic", t_end: float = 60.0,
                  dt: float | None = None, sensor: str | Sequence[float] = "average",
                  actuator: str | None = None, output: str | None = None, gamma: float = 0.0,
                  input_derivatives: bool = True, conventions: str = "python-control"
                  ) -> StepResult:
    """Unit-step response and figures of the PID loop.

    Parameters
    ----------
    system : LinearModel or a system with linear_model()
        The plant (a Chain's symbolic closed loop is used by the analytic method).
    law : PID or (Kp, Ki, Kd)
        The gains.
    method : {"analytic", "newmark"}
        python-control step response of the continuous loop, or the sampled Newmark
        scheme (unit-area pulse of 4 steps as the step).
    t_end : float
        Run length, s.
    dt : float, optional
        Sample step (analytic, default 1 ms) or Newmark step (default
        :func:`~resvib.control.loop.default_dt`), s.
    sensor, actuator, output : str or sequence of float
        The sensed signal (an output name or dimensionless coordinate weights, see
        :meth:`resvib.LinearModel.weights`), the driven input and the judged output.
    gamma : float
        Newmark decay factor (dimensionless).
    input_derivatives : bool
        The actuator acts through all its input matrices (True) or B0 only.
    conventions : {"python-control", "thesis"}
        Metric definitions (:data:`resvib.metrics.CONVENTIONS`).

    Returns
    -------
    StepResult
    """
    law = as_pid(law)
    if method not in METHODS:
        raise ResvibError(f"method = {method!r}: must be one of {', '.join(METHODS)}")
    t_end = check_positive("t_end", t_end)
    model = as_model(system)
    loop = pid_loop(model, law, sensor=sensor, actuator=actuator, output=output,
                    input_derivatives=input_derivatives)
    discrete = None
    times = y = None
    if method == "analytic":
        step = analytic_step(system, law, t_end=t_end,
                             dt=1e-3 if dt is None else check_positive("dt", dt),
                             sensor=sensor, actuator=actuator, output=output,
                             input_derivatives=input_derivatives)
        times, y = step.time, step.output
    else:
        sampled = SampledLoop(model, law, default_dt(model) if dt is None else dt,
                              actuator=actuator, sensor=sensor, gamma=gamma,
                              input_derivatives=input_derivatives)
        discrete = sampled.stability()
        with _growing():
            response = sampled.run(t_end)
            times, y = response.time, response.output(output)
    metrics, cut_at = None, None
    if loop.stability.stable and (discrete is None or discrete.stable):
        import control

        final = float(np.real(np.asarray(control.dcgain(loop.to_statespace())).reshape(-1)[0]))
        metrics = step_metrics(times, y, conventions=conventions, final_value=final,
                               stable=True)
    else:  # a valid answer, "unstable": the growing response up to GROWTH_LIMIT
        times, y, cut_at = _cut(times, y)
    name = list(loop.rows)[0]
    unit = model.output_unit(name) if name in model.output_names else ""
    return StepResult(method, law, conventions, times, y, metrics, loop.stability, discrete,
                      name, unit, cut_at)
