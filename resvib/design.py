"""Motion design for any system: moves, batched moves, sweeps and response spectra.

One :func:`move` and one :func:`sweep` serve every system: a LinearModel, a Chain, a
Beam, a Link — anything whose :class:`~resvib.motion.MotionSetup` says which model a move
is computed on, which input it drives, which output is judged and which half periods
t_jh = 1/(2 f_jd) (eq. 2.31) the thesis notation ``[t_acc, t_con, t_dec, t_m]`` refers
to. A system may provide ``motion_setup(timing_frequency=None, modes=20)`` (a Link
does: its lowest bending modes, the joint angle, the sensor, the undamped f1); otherwise
the system's LinearModel, its first input, its last output and its damped half periods
are used.

The residual RMS of many moves is computed by the batched modal closed form of
:mod:`resvib.solvers.modal` (no time stepping and no Python loop per case), in chunks so
that memory stays bounded for 10^5 cases and more. This room imports the model,
motion, solvers and metrics; the systems only through their ``motion_setup``.

A setup may drive several inputs together (a robot's joint angles): one profile timing
from the notation, each input its own travel, and the closed form drives the combined
load column sum_j d_j B_j by a unit-distance profile (linearity), so a three-axis move
costs what a one-axis move does.

This module is long because the move and sweep result objects print, plot and serialise
themselves beside the functions that compute them, each documented with its units.
"""

from __future__ import annotations

import contextlib
import functools
import math
import time as _time
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from .errors import ResvibError, check_count, check_finite, check_memory, check_positive
from .metrics import residual_metrics
from .model import LinearModel, as_model
from .motion import MotionSetup, TrapezoidalProfile, peak_velocity, trapezoidal_batch
from .notation import profile_arrays, profile_from_notation
from .parallel import chunk_slices, map_chunks, worker_count
from .response import Response
from .solvers import METHODS, simulate
from .solvers.modal import ModalSolver, modal_solver
from .text import column, fields, rate_unit

__all__ = ["FrequencyMap", "MoveResult", "StreamedSweep", "SweepResult", "frequency_map",
           "half_period_multiple", "motion_setup", "move", "moves", "sweep", "sweep_columns",
           "sweep_histories", "sweep_to_file"]

_CHUNK = 20_000


def motion_setup(system, *, input: str | None = None, output: str | None = None,
                 timing_frequency: float | None = None, modes: int = 20) -> MotionSetup:
    """How ``system`` is driven by a motion (see the module notes).

    Parameters
    ----------
    system : LinearModel, a system or a MotionSetup
        A system with ``motion_setup`` supplies its own; otherwise its LinearModel; a
        MotionSetup is used as it is (without ``timing_frequency``).
    input, output : str, optional
        The driven input and the judged output (defaults: the setup's, or the first
        input and the last output).
    timing_frequency : float, optional
        f (Hz) whose half period stands for t_1h (default the model's first mode).
    modes : int
        Modes a system's own setup keeps (a Link's bending modes).

    Returns
    -------
    MotionSetup
    """
    own = getattr(system, "motion_setup", None)
    if isinstance(system, MotionSetup):
        if timing_frequency is not None:
            raise ResvibError("timing_frequency: a MotionSetup already has its half periods")
        setup = system
    elif own is not None:
        setup = own(timing_frequency=timing_frequency, modes=modes)
    else:
        model = as_model(system)
        if model.n_inputs == 0:
            raise ResvibError(f"model {model.name!r}: has no inputs to move")
        halves = np.array(model.half_periods(), dtype=float)
        if timing_frequency is not None:
            halves[0] = 0.5 / check_positive("timing_frequency", timing_frequency)
        setup = MotionSetup(model, model.input_names[0], model.output_names[-1], halves)
    if input is not None or output is not None:
        if input is not None:
            setup.model.input_index(input)
        if output is not None:
            setup.model.output_index(output)
        gain = setup.output_acceleration_gain
        if input is not None and len(setup.inputs) > 1:
            gain = setup.gains[setup.inputs.index(input)] if input in setup.inputs else 0.0
        setup = MotionSetup(setup.model, input or setup.input, output or setup.output,
                            setup.half_periods, setup.rotational, gain)
    return setup


def half_period_multiple(model: LinearModel, k: float = 2.0, mode: int = 1) -> float:
    """k t_jh = k/(2 f_jd) of eq. 2.31 (mode j is 1-based), s.

    The thesis' rule: a deceleration time of an even multiple of t_1h (whole
    periods of the first damped mode) cancels the residual vibration best.

    Parameters
    ----------
    model : LinearModel
    k : float
        The multiple (dimensionless).
    mode : int
        The mode j, 1-based.

    Returns
    -------
    float
        k t_jh, s.

    Raises
    ------
    ResvibError
        For a mode the model does not have.
    """
    halves = model.half_periods()
    if not 1 <= mode <= halves.size:
        raise ResvibError(f"mode = {mode}: the model has modes 1..{halves.size}")
    return float(k * halves[mode - 1])


# ====================================================================== moves
@dataclass(frozen=True, eq=False)
class MoveResult:
    """One move and the residual vibration of the judged output.

    Attributes
    ----------
    notation : str
        The thesis notation of the profile.
    profile : TrapezoidalProfile
        The profile of the driven input (m or rad, s); of the first one where several
        inputs move together (see :attr:`profiles`).
    setup : MotionSetup
        What was moved (model, input, output, half periods).
    t_res : float
        Residual window [t_m, t_m + t_res], s.
    rms_displacement, rms_acceleration : float
        Window RMS of y - y_rest (m or rad) and of the absolute acceleration of y.
    method : str
        ``exact`` (the continuous-time RMS in closed form) or the integrator whose
        sampled response was integrated by the trapezoidal rule.
    response : Response or None
        The time history on the grid, where computed.
    travels : tuple of float
        The travel of every driven input (m or rad), in ``setup.inputs`` order.
    """

    notation: str
    profile: TrapezoidalProfile
    setup: MotionSetup = field(repr=False)
    t_res: float
    rms_displacement: float
    rms_acceleration: float
    method: str = "exact"
    response: Response | None = field(default=None, repr=False)
    travels: tuple[float, ...] = ()

    @property
    def profiles(self) -> dict[str, TrapezoidalProfile]:
        """The profile of every driven input: one timing, each input's own travel."""
        return _profiles(self.setup, self.profile, self.travels or (self.profile.distance,))

    @property
    def timing_frequency(self) -> float:
        """f (Hz) whose half period timed the profile."""
        return self.setup.timing_frequency_hz

    @property
    def omega_max(self) -> float:
        """Peak speed of the driven input (rad/s for a joint, eq. 3.1)."""
        return float(self.profile.v_max)

    def output_acceleration(self) -> np.ndarray:
        """The judged output's absolute acceleration along the response (x_s theta'' added
        for a rotating link), per s^2.

        Returns
        -------
        ndarray, shape (N,)
            On the response's times; m/s^2 (rad/s^2 for an angle output).

        Raises
        ------
        ResvibError
            If no time history was kept (``history=False`` with the exact method).
        """
        if self.response is None:
            raise ResvibError("move: no time history was computed (history=True)")
        elastic = self.response.output_acceleration(self.setup.output)
        for gain, profile in zip(self.setup.gains, self.profiles.values(), strict=True):
            if gain:
                elastic = elastic + gain * np.asarray(profile.acceleration(self.response.time))
        return elastic

    def to_dict(self) -> dict:
        """The ``resvib move --json`` schema (SI; a joint's angle also in degrees).

        Returns
        -------
        dict
            Profile times (s), ``v_max`` (m/s) and ``distance`` (m), or ``omega_max``
            (rad/s) and ``angle_deg`` for a joint, or for an input of another unit (a
            force: N) ``rate_max`` (its unit per s), ``travel`` and ``input_unit``;
            ``timing_frequency_hz`` (Hz), ``t_1h`` (s), both RMS (output units), ``t_res``
            (s), ``output`` and ``method``.
        """
        p = self.profile
        out = {"t_acc": p.t_acc, "t_con": p.t_con, "t_dec": p.t_dec, "t_move": p.t_move}
        if self.setup.rotational:
            out |= {"omega_max": self.omega_max, "angle_deg": math.degrees(p.distance)}
        elif self.setup.input_unit == "m":
            out |= {"v_max": p.v_max, "distance": p.distance}
        else:  # a force, a moment or a signal of another unit: named as it is
            out |= {"rate_max": p.v_max, "travel": p.distance,
                    "input_unit": self.setup.input_unit}
        if len(self.setup.inputs) > 1:
            key = "angle_deg" if self.setup.rotational else "distance"
            out["joints"] = [
                {"input": name, key: math.degrees(q.distance) if self.setup.rotational
                 else q.distance, "omega_max" if self.setup.rotational else "v_max": q.v_max}
                for name, q in self.profiles.items()]
        out |= {"timing_frequency_hz": self.timing_frequency,
                "t_1h": float(self.setup.half_periods[0]),
                "rms_displacement": self.rms_displacement,
                "rms_acceleration": self.rms_acceleration, "t_res": self.t_res,
                "output": self.setup.output, "method": self.method}
        return out

    def history(self) -> tuple[list[str], list[list[float]]]:
        """(header, rows) of the time history: what ``resvib move --csv`` writes.

        Returns
        -------
        header : list of str
            ``t_s``, every output of the model with its unit (``x1_m`` ... ``x4_m``,
            ``root_rz_rad``; a link's outputs are elastic, relative to the moving joint),
            then the judged output's absolute acceleration (``x4_acc_m_s2``: the x_s
            theta'' of a rotating link added).
        rows : list of list of float
            One row per sample: t in s, the outputs in m or rad, the acceleration in
            m/s^2 or rad/s^2.

        Raises
        ------
        ResvibError
            If no time history was kept (``history=False`` with the exact method).
        """
        if self.response is None:
            raise ResvibError("move: no time history was computed (history=True)")
        model = self.response.model
        columns = {"t_s": self.response.time}
        for name in model.output_names:
            columns[column(name, model.output_unit(name))] = self.response.output(name)
        unit = model.output_unit(self.setup.output)
        columns[column(f"{self.setup.output}_acc", rate_unit(unit, 2))] = \
            self.output_acceleration()
        return list(columns), np.column_stack(list(columns.values())).tolist()

    def plot(self, ax=None, path=None):
        """The judged output's displacement and absolute acceleration over the run.

        The axes name the output and its unit; the dotted line (in the legend) marks the
        end of the move t_m, where the residual window starts.

        Parameters
        ----------
        ax : two matplotlib axes, optional
            Where to draw (default a new figure); a file name here is taken as ``path``.
        path : str or Path, optional
            Write the figure there (the extension gives the format), atomically.

        Returns
        -------
        The two axes.
        """
        from . import plot

        if self.response is None:
            raise ResvibError("move: no time history was computed (history=True)")
        axes, path = plot.target(ax, path)
        created = axes is None
        if created:
            _, axes = plot.plt.subplots(2, 1, figsize=(6.4, 5.4), sharex=True)
        name, unit = self.setup.output, self.setup.input_unit
        out = self.setup.model.output_unit(name) or "output unit"
        time = self.response.time
        method = f"{self.method} solution"
        axes[0].plot(time, self.response.output(name), lw=1, label=f"{name}, {method}")
        axes[1].plot(time, self.output_acceleration(), lw=1,
                     label=f"absolute acceleration of {name}, {method}")
        axes[0].set_ylabel(f"{name} ({out})")
        axes[1].set_ylabel(f"{name}'' ({out}/s²)")
        axes[1].set_xlabel("time (s)")
        travel = ", ".join(f"{q.distance:g}" for q in self.profiles.values()) + f" {unit}"
        axes[0].set_title(f"{self.notation}, travel {travel}")
        for one in axes:
            one.axvline(self.profile.t_move, color="grey", ls=":", lw=0.8,
                        label=f"end of the move t_m = {self.profile.t_move:.4g} s "
                              f"(residual window {self.t_res:g} s after it)")
            one.grid(True, alpha=0.3)
            one.legend(fontsize=7, loc="best")
        return plot.finish(axes, path, created)

    def __str__(self) -> str:
        p = self.profile
        rows = [("t_acc", p.t_acc, "s"), ("t_con", p.t_con, "s"), ("t_dec", p.t_dec, "s"),
                ("t_m", p.t_move, "s")]
        word, rate = self.setup.travel_names
        unit = self.setup.input_unit
        for name, q in self.profiles.items():
            label = "" if len(self.profiles) == 1 else f" {name}"
            if self.setup.rotational:
                rows += [(f"angle{label}", math.degrees(q.distance), "deg"),
                         (f"omega_max{label}", q.v_max, "rad/s")]
            else:
                rows += [(f"{word}{label}", q.distance, unit),
                         (f"{rate}{label}", q.v_max, rate_unit(unit))]
        out = self.setup.model.output_unit(self.setup.output)
        rows += [("t_1h", float(self.setup.half_periods[0]),
                  f"s (f1 {self.timing_frequency:.6g} Hz)"),
                 ("residual window", f"[{p.t_move:.6g}, {p.t_move + self.t_res:.6g}] s of "
                  f"{self.setup.output}"),
                 ("RMS displacement", self.rms_displacement, out),
                 ("RMS acceleration", self.rms_acceleration, rate_unit(out, 2).replace(
                     "^2", "²"))]
        return f"move {self.notation} of {self.setup.model.name} ({self.method})\n" + \
            fields(rows)


def _profiles(setup: MotionSetup, profile: TrapezoidalProfile,
              travels: Sequence[float]) -> dict[str, TrapezoidalProfile]:
    """One timing, each driven input's own travel."""
    if len(travels) == 1:
        return {setup.inputs[0]: profile}
    return {name: TrapezoidalProfile(d, profile.t_acc, profile.t_con, profile.t_dec,
                                     profile.start)
            for name, d in zip(setup.inputs, travels, strict=True)}


def _solver(setup: MotionSetup, weights: dict[str, float]) -> tuple[ModalSolver, np.ndarray]:
    """The closed-form solver driving every input by its travel times a unit profile."""
    model = setup.model
    drive = setup.input if len(weights) == 1 else weights
    return modal_solver(model, drive), model.output_matrix[model.output_index(setup.output)]


def _unit_batch(weights: dict[str, float], t_acc, t_con, t_dec):
    """The batch of profiles: the single input's own travel, or unit ones for several."""
    distance = next(iter(weights.values())) if len(weights) == 1 else 1.0
    return trapezoidal_batch(distance, t_acc, t_con, t_dec)


def _closed_form_rms(setup: MotionSetup, weights: dict[str, float], profiles, t_res: float):
    """Residual RMS of many trapezoids on the setup's model (batched closed form)."""
    solver, row = _solver(setup, weights)
    batch = _unit_batch(weights, [p.t_acc for p in profiles], [p.t_con for p in profiles],
                        [p.t_dec for p in profiles])
    return solver.residual_rms(batch, t_res, row)


def moves(system, travel, notations: Sequence[str], *, t_res: float = 4.0,
          input: str | None = None, output: str | None = None,
          timing_frequency: float | None = None, modes: int = 20) -> list[MoveResult]:
    """Residual RMS of many moves at once (batched modal closed form, no time stepping).

    Parameters
    ----------
    system : LinearModel or a system
        See :func:`motion_setup`.
    travel : float or sequence of float
        Travel d0 of the driven input (m, or rad for a joint); one per input where the
        setup drives several (a robot's joints).
    notations : sequence of str
        Thesis notations ``[t_acc, t_con, t_dec, t_m]`` (``*``, seconds, ``k t1h``).
    t_res : float
        Residual window, s.
    input, output, timing_frequency, modes
        See :func:`motion_setup`.

    Returns
    -------
    list of MoveResult
    """
    t_res = check_positive("t_res", t_res)
    setup = motion_setup(system, input=input, output=output,
                         timing_frequency=timing_frequency, modes=modes)
    weights = setup.weights(travel)
    first = next(iter(weights.values()))
    profiles = [profile_from_notation(text, first, setup.half_periods) for text in notations]
    rms_d, rms_a = _closed_form_rms(setup, weights, profiles, t_res)
    travels = tuple(weights.values())
    return [MoveResult(text, p, setup, t_res, float(d), float(a), travels=travels)
            for text, p, d, a in zip(notations, profiles, rms_d, rms_a, strict=True)]


def move(system, travel, notation: str, *, t_res: float = 4.0, method: str = "exact",
         dt: float = 1e-3, input: str | None = None, output: str | None = None,
         timing_frequency: float | None = None, modes: int = 20, history: bool = False,
         **options) -> MoveResult:
    """One move by the thesis notation and its residual vibration, for any system.

    Parameters
    ----------
    system : LinearModel or a system
        See :func:`motion_setup`.
    travel : float or sequence of float
        Travel d0 of the driven input (m, or rad for a joint); one per input where the
        setup drives several together (a robot's joints, one profile timing).
    notation : str
        The profile, e.g. ``"[*,0,2t1h,2]"``.
    t_res : float
        Residual window, s.
    method : {"exact", "rk4", "newmark", "cvodes"}
        ``exact``: the continuous-time window RMS in closed form (the modal engine; the
        sampled exact response where the modes are defective). Other methods integrate
        on the ``dt`` grid and the window RMS is the trapezoidal rule on their samples.
    dt : float
        Output or integration step, s (the history's grid).
    input, output, timing_frequency, modes
        See :func:`motion_setup`.
    history : bool
        Keep the time history on the grid (always kept for a time-stepping method).
    **options
        Method options (``gamma`` for Newmark, ``rtol``/``atol`` for CVODES).

    Returns
    -------
    MoveResult

    Examples
    --------
    >>> from resvib import Chain
    >>> chain = Chain([1, 1, 1, 1], [1.5, 1.2, 0.8, 0.8], [600, 400, 200, 200])
    >>> result = move(chain, 0.05, "[*,0,2t1h,2]")
    >>> round(result.profile.t_acc, 4), f"{result.rms_displacement:.3e}"
    (1.0403, '4.067e-04')
    """
    if method not in METHODS:
        raise ResvibError(f"method = {method!r}: must be one of {', '.join(METHODS)}")
    if method == "exact" and options:
        raise ResvibError(f"method 'exact' takes no options, got {sorted(options)}")
    t_res = check_positive("t_res", t_res)
    setup = motion_setup(system, input=input, output=output,
                         timing_frequency=timing_frequency, modes=modes)
    weights = setup.weights(travel)
    profile = profile_from_notation(notation, next(iter(weights.values())), setup.half_periods)
    signals = _profiles(setup, profile, tuple(weights.values()))
    response = None
    if method != "exact" or history:
        dt = check_positive("dt", dt)
        t_end = dt * math.ceil((profile.t_move + t_res) / dt - 1e-9)
        response = simulate(setup.model, signals, t_end, dt, method=method, **options)
    if method == "exact":
        try:
            rms_d, rms_a = _closed_form_rms(setup, weights, [profile], t_res)
            values = float(rms_d[0]), float(rms_a[0])
        except ResvibError:  # defective modes: the sampled exact response instead
            if response is None:
                t_end = dt * math.ceil((profile.t_move + t_res) / dt - 1e-9)
                response = simulate(setup.model, signals, t_end, dt)
            metrics = residual_metrics(response, profile.t_move, t_res, setup.output)
            values = metrics.rms_displacement, metrics.rms_acceleration
    else:
        metrics = residual_metrics(response, profile.t_move, t_res, setup.output)
        values = metrics.rms_displacement, metrics.rms_acceleration
    return MoveResult(notation, profile, setup, t_res, *values, method=method,
                      response=response, travels=tuple(weights.values()))


# ====================================================================== sweeps
@dataclass(frozen=True, eq=False)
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
        Maximum velocity of every case (m/s or rad/s; of the first input where several
        move together).
    rms_displacement, rms_acceleration : ndarray
        Window RMS of (y - y_rest) and of y'' (output units: m or rad, and per s^2).
    notation : str
        The notation with ``T`` for the varied time.
    setup : MotionSetup or None
        What was moved.
    """

    parameter: str
    values: np.ndarray
    times: dict
    v_max: np.ndarray
    rms_displacement: np.ndarray
    rms_acceleration: np.ndarray
    notation: str = ""
    setup: MotionSetup | None = field(default=None, repr=False)

    def to_dict(self) -> dict:
        """The ``resvib sweep --json`` schema.

        Returns
        -------
        dict
            ``parameter``, ``values`` (s), the four profile times of every case (s),
            ``v_max`` (m/s or rad/s) and both RMS lists (output units, and per s^2).
        """
        return {"parameter": self.parameter, "values": self.values.tolist(),
                **{key: np.asarray(self.times[key]).tolist()
                   for key in ("t_acc", "t_con", "t_dec", "t_move") if key in self.times},
                "v_max": self.v_max.tolist(),
                "rms_displacement": self.rms_displacement.tolist(),
                "rms_acceleration": self.rms_acceleration.tolist()}

    def rows(self) -> tuple[list[str], list[list[float]]]:
        """(header, rows) of the spectrum table: the varied time (s), v_max, both RMS.

        Returns
        -------
        header : list of str
            Column names with their units (:func:`sweep_columns`: ``t_dec_s``,
            ``v_max_m_s``, ``rms_displacement_m``, ``rms_acceleration_m_s2``).
        rows : list of list of float
            One row per case: the varied time (s), v_max (m/s or rad/s), RMS displacement
            (output units) and RMS acceleration (output units per s^2).
        """
        header = _header(self.parameter, self.setup)
        rows = [list(map(float, row)) for row in zip(
            self.values, self.v_max, self.rms_displacement, self.rms_acceleration,
            strict=True)]
        return header, rows

    def plot(self, ax=None, path=None, label: str | None = None):
        """RMS displacement and acceleration against the varied time on two axes.

        Parameters
        ----------
        ax : two matplotlib axes, optional
            Where to draw (default a new figure); a file name here is taken as ``path``.
        path : str or Path, optional
            Write the figure there (the extension gives the format), atomically.
        label : str, optional
            Legend label; default the notation.

        Returns
        -------
        The two axes.
        """
        from . import plot

        axes, path = plot.target(ax, path)
        created = axes is None
        if created:
            _, axes = plot.plt.subplots(2, 1, figsize=(6.4, 6), sharex=True)
        axes[0].plot(self.values, self.rms_displacement, label=label or self.notation)
        axes[1].plot(self.values, self.rms_acceleration, label=label or self.notation)
        name, unit = self.output_label()
        axes[0].set_ylabel(f"residual RMS of {name} - rest ({unit})")
        axes[1].set_ylabel(f"residual RMS of {name}'' ({unit}/s²)")
        axes[1].set_xlabel(f"{self.parameter} (s)")
        return plot.finish(axes, path, created)

    def output_label(self) -> tuple[str, str]:
        """(name, unit) of the judged output, for axis labels (``("x4", "m")``).

        Returns
        -------
        (str, str)
            The output's name (``"output"`` without a setup) and unit (``m`` or ``rad``).
        """
        if self.setup is None:
            return "output", "m"
        return self.setup.output, self.setup.model.output_unit(self.setup.output) or "m"

    def __str__(self) -> str:
        _, rows = self.rows()
        names = [f"{name} ({unit.replace('^2', '²')})"
                 for name, unit in sweep_columns(self.parameter, self.setup)]
        lines = ["".join(f"{h:>24}" for h in names)]
        lines += ["".join(f"{v:>24.6g}" for v in row) for row in rows]
        return "\n".join(lines)


def sweep(system, travel, notation: str, parameter: str, values, t_res: float = 4.0,
          output: str | None = None, input: str | None = None, *,
          timing_frequency: float | None = None, modes: int = 20,
          executor=None, chunk: int = _CHUNK) -> SweepResult:
    """Residual RMS versus one profile time (a response spectrum, e.g. Figure 2.12).

    Parameters
    ----------
    system : LinearModel or a system
        See :func:`motion_setup`.
    travel : float or sequence of float
        Travel d0, m (or rad); one per input where the setup drives several.
    notation : str
        Thesis notation with ``T`` for the varied time, e.g. ``"[*,t1h,T,4]"``.
    parameter : {'t_acc', 't_con', 't_dec', 't_move'}
        The varied time.
    values : array_like, Grid or str
        Values of the varied time, s; or ``"START:STOP:N"`` with ends in s or as
        multiples of the setup's half periods (``"0.5t1h:4t1h:50"``,
        :func:`~resvib.notation.parse_grid`).
    t_res : float
        Residual window, s.
    output, input, timing_frequency, modes
        See :func:`motion_setup`.
    executor : concurrent.futures.Executor, optional
        Where the chunks of cases are computed (None: here); the numbers are those of
        the serial run (see :func:`resvib.parallel.map_chunks`).
    chunk : int
        Cases per chunk (>= 1): the batch of the closed form. The last digit of a case
        can depend on the batch it is computed in (BLAS kernels), so runs to be
        compared bit for bit use the same chunk.

    Returns
    -------
    SweepResult

    See Also
    --------
    sweep_to_file : the same sweep streamed to a file, for more cases than memory holds.
    """
    from .notation import Grid

    setup = motion_setup(system, input=input, output=output,
                         timing_frequency=timing_frequency, modes=modes)
    values = _grid_values(values, setup)
    if isinstance(values, Grid):
        values = values.values()
    values = np.atleast_1d(np.asarray(values, dtype=float))
    # held per case: the value, four profile times, v_max and both RMS
    check_memory(8.0 * 8 * values.size, f"a sweep of {values.size} cases held in memory")
    if not np.all(np.isfinite(values)):
        raise ResvibError(f"values: the {parameter} values must be finite")
    t_res = check_positive("t_res", t_res)
    weights = setup.weights(travel)
    times = profile_arrays(notation, parameter, values, setup.half_periods)
    solver, row = _solver(setup, weights)
    rms_d = np.empty(values.size)
    rms_a = np.empty(values.size)
    slices = chunk_slices(values.size, check_count("chunk", chunk))
    work = functools.partial(_rms_chunk, solver, row, weights, t_res)
    chunks = ((times["t_acc"][sl], times["t_con"][sl], times["t_dec"][sl]) for sl in slices)
    for sl, (d, a) in zip(slices, map_chunks(work, chunks, executor=executor,
                                             total=len(slices), desc="cases (chunks)"),
                          strict=True):
        rms_d[sl], rms_a[sl] = d, a
    v_max = peak_velocity(next(iter(weights.values())), times["t_acc"], times["t_con"],
                          times["t_dec"])
    return SweepResult(parameter, values, times, v_max, rms_d, rms_a, notation, setup)


def _grid_values(values, setup: MotionSetup):
    """``values`` as given, or the :class:`~resvib.notation.Grid` of a ``"START:STOP:N"``
    text whose ends may be multiples of the setup's half periods."""
    if isinstance(values, str):
        from .notation import parse_grid_spec

        return parse_grid_spec(values, "values", minimum=1,
                               half_periods=np.asarray(setup.half_periods, dtype=float))
    return values


def _rms_chunk(solver: ModalSolver, row: np.ndarray, weights: dict[str, float], t_res: float,
               chunk: tuple[np.ndarray, np.ndarray, np.ndarray]
               ) -> tuple[np.ndarray, np.ndarray]:
    """Residual RMS of one chunk of trapezoids (t_acc, t_con, t_dec in s): the work of a
    sweep or a residual map, computed here or on an executor's worker."""
    batch = _unit_batch(weights, *chunk)
    return solver.residual_rms(batch, t_res, row)


def sweep_columns(parameter: str, setup: MotionSetup | None) -> list[tuple[str, str]]:
    """The quantities of a sweep's table and their units: (name, unit) per column.

    Parameters
    ----------
    parameter : str
        The varied time.
    setup : MotionSetup or None
        What is moved (its input's and output's units; None: m).

    Returns
    -------
    list of (str, str)
        The varied time (s), ``v_max`` (the input's unit per s: m/s, rad/s, N/s), and
        both RMS (the output's unit, and per s^2).
    """
    travel = "m" if setup is None else setup.input_unit
    out = "m" if setup is None else setup.model.output_unit(setup.output)
    return [(parameter, "s"), ("v_max", rate_unit(travel)), ("rms_displacement", out),
            ("rms_acceleration", rate_unit(out, 2))]


#: The columns of a sweep file, streamed or not (those of :meth:`SweepResult.rows`).
def _header(parameter: str, setup: MotionSetup | None) -> list[str]:
    return [column(name, unit) for name, unit in sweep_columns(parameter, setup)]


@dataclass(frozen=True)
class _Stream:
    """What every chunk of a streamed sweep needs (pickled to the workers)."""

    solver: ModalSolver
    row: np.ndarray
    weights: dict
    t_res: float
    notation: str
    parameter: str
    half_periods: np.ndarray
    form: str


def _stream_chunk(context: _Stream, values) -> tuple[object, float, float, float, float, int]:
    """One chunk of a streamed sweep: its rows (CSV text or columns) and the chunk's least
    RMS displacement and acceleration with the varied value where they occur."""
    if isinstance(values, tuple):  # (grid, lo, hi): the values computed here
        grid, lo, hi = values
        values = grid.values(lo, hi)
    times = profile_arrays(context.notation, context.parameter, values, context.half_periods)
    rms_d, rms_a = _rms_chunk(context.solver, context.row, context.weights, context.t_res,
                              (times["t_acc"], times["t_con"], times["t_dec"]))
    v_max = peak_velocity(next(iter(context.weights.values())), times["t_acc"],
                          times["t_con"], times["t_dec"])
    columns = (values, v_max, rms_d, rms_a)
    if context.form == "csv":
        rows = "".join([f"{a!r},{b!r},{c!r},{d!r}\n" for a, b, c, d in
                        zip(*(c.tolist() for c in columns), strict=True)])
    else:
        rows = columns
    i, j = _nanargmin(rms_d), _nanargmin(rms_a)
    return (rows, float(values[i]), float(rms_d[i]), float(values[j]), float(rms_a[j]),
            int(values.size))


def _nanargmin(values: np.ndarray) -> int:
    return 0 if np.all(np.isnan(values)) else int(np.nanargmin(values))


@dataclass(frozen=True)
class StreamedSweep:
    """A sweep written to a file by the chunk: where it went and its best cases.

    Attributes
    ----------
    path : str
        The file written (CSV or Parquet), the columns of :meth:`SweepResult.rows`.
    parameter : str
        The varied time.
    cases : int
        Rows written.
    chunks : int
        Chunks computed (each one step of the progress bar).
    best_displacement, best_acceleration : tuple of float
        (value of the varied time (s), least RMS displacement (output units)) and the same
        for the RMS acceleration (output units per s^2).
    seconds : float
        Wall time, s.
    """

    path: str
    parameter: str
    cases: int
    chunks: int
    best_displacement: tuple[float, float]
    best_acceleration: tuple[float, float]
    seconds: float

    def to_dict(self) -> dict:
        """The ``resvib sweep --csv FILE --stream --json`` schema.

        Returns
        -------
        dict
            ``file``, ``parameter``, ``cases``, ``chunks``, the best cases (s and output
            units) and ``seconds`` (s).
        """
        return {"file": self.path, "parameter": self.parameter, "cases": self.cases,
                "chunks": self.chunks,
                "best_displacement": {self.parameter: self.best_displacement[0],
                                      "rms_displacement": self.best_displacement[1]},
                "best_acceleration": {self.parameter: self.best_acceleration[0],
                                      "rms_acceleration": self.best_acceleration[1]},
                "seconds": self.seconds}

    def __str__(self) -> str:
        p = self.parameter
        return (f"sweep of {self.cases} cases ({self.chunks} chunks) written to {self.path}\n"
                + fields([("least RMS displacement", f"{self.best_displacement[1]:.6g} at "
                           f"{p} = {self.best_displacement[0]:.6g} s"),
                          ("least RMS acceleration", f"{self.best_acceleration[1]:.6g} at "
                           f"{p} = {self.best_acceleration[0]:.6g} s"),
                          ("wall time", self.seconds, "s")]))


def sweep_to_file(system, travel, notation: str, parameter: str, values, path,
                  t_res: float = 4.0, output: str | None = None, input: str | None = None, *,
                  timing_frequency: float | None = None, modes: int = 20,
                  executor=None, chunk: int = _CHUNK, format: str | None = None
                  ) -> StreamedSweep:
    """A sweep streamed to a file by the chunk: bounded memory for 10^7 cases and more.

    The same cases, numbers and columns as :func:`sweep` and :meth:`SweepResult.rows`
    (the CSV equals ``csv_text(*sweep(...).rows())`` byte for byte), but no chunk is
    held after it is written: memory is a few chunks (about 2 kB per case of a chunk
    in flight), whatever the number of cases. The file is written all or nothing (a
    temporary file beside ``path``, renamed when complete; an error or an interruption
    leaves no partial file).

    Parameters
    ----------
    system, travel, notation, parameter, t_res, output, input, timing_frequency, modes
        See :func:`sweep`.
    values : array_like, Grid or str
        The varied time's values, s; a :class:`~resvib.notation.Grid` (``START:STOP:N``,
        or its text as :func:`sweep` reads it) is computed by the chunk, never held
        whole.
    path : str or Path
        The file: ``.parquet`` writes Parquet (needs pyarrow), anything else CSV.
    executor : concurrent.futures.Executor, optional
        Where the chunks are computed (see :func:`resvib.parallel.map_chunks`); the
        rows are written in order as they arrive.
    chunk : int
        Cases per chunk (>= 1).
    format : {'csv', 'parquet'}, optional
        Default by the file's extension.

    Returns
    -------
    StreamedSweep
    """
    from .files import Outputs, os_error
    from .notation import Grid

    started = _time.perf_counter()
    chunk = check_count("chunk", chunk)
    form = format or ("parquet" if str(path).lower().endswith(".parquet") else "csv")
    if form not in ("csv", "parquet"):
        raise ResvibError(f"format = {format!r}: must be 'csv' or 'parquet'")
    if form == "parquet":
        try:
            import pyarrow  # noqa: F401
        except ImportError:
            raise ResvibError(f"path = {str(path)!r}: Parquet needs pyarrow "
                              "(pip install pyarrow), or write CSV") from None
    setup = motion_setup(system, input=input, output=output,
                         timing_frequency=timing_frequency, modes=modes)
    values = _grid_values(values, setup)
    if isinstance(values, Grid):
        count = len(values)
        ends = np.array([values.start, values.stop])
        grid = values
        chunks = ((grid, lo, min(lo + chunk, count)) for lo in range(0, count, chunk))
    else:
        values = np.atleast_1d(np.asarray(values, dtype=float))
        count = values.size
        ends = np.array([np.min(values), np.max(values)]) if count else values
        chunks = (values[sl] for sl in chunk_slices(count, chunk))
    total = -(-count // chunk)
    if count == 0 or not np.all(np.isfinite(ends)):
        raise ResvibError(f"values: the {parameter} values must be finite, at least one")
    # memory: per case of a chunk in flight, the profile batch, modal states and rows
    # (measured 2 kB a case, whatever the number of cases)
    check_memory(2048.0 * chunk * max(2, worker_count(executor)),
                 f"a streamed sweep in chunks of {chunk} cases")
    t_res = check_positive("t_res", t_res)
    weights = setup.weights(travel)
    profile_arrays(notation, parameter, ends, setup.half_periods)  # affine: the ends decide
    solver, row = _solver(setup, weights)
    context = _Stream(solver, row, weights, t_res, notation, parameter,
                      np.asarray(setup.half_periods, dtype=float), form)
    best_d, best_a = (math.nan, math.inf), (math.nan, math.inf)
    written = 0
    with Outputs() as outputs:
        temporary = outputs.stage(path)
        results = map_chunks(functools.partial(_stream_chunk, context), chunks,
                             executor=executor, total=total, desc="cases (chunks)")
        try:
            with _writer(temporary, form, _header(parameter, setup)) as write:
                for rows, vd, d, va, a, size in results:
                    write(rows)
                    written += size
                    if d < best_d[1]:
                        best_d = (vd, d)
                    if a < best_a[1]:
                        best_a = (va, a)
        except OSError as exc:
            raise os_error(exc, path) from None
    return StreamedSweep(str(path), parameter, written, total, best_d, best_a,
                         _time.perf_counter() - started)


@contextlib.contextmanager
def _writer(path, form: str, header: list[str]):
    """A function writing one chunk's rows to ``path`` (CSV text, or Parquet columns)."""
    if form == "csv":
        with open(path, "w", encoding="utf-8", newline="") as stream:
            stream.write(",".join(header) + "\n")
            yield stream.write
        return
    import pyarrow as pa
    import pyarrow.parquet as pq

    schema = pa.schema([(name, pa.float64()) for name in header])
    with pq.ParquetWriter(str(path), schema) as parquet:
        yield lambda columns: parquet.write_table(
            pa.table(dict(zip(header, columns, strict=True)), schema=schema))


def sweep_histories(system, travel, notation: str, parameter: str, values,
                    timepts: np.ndarray, output: str | None = None,
                    input: str | None = None, *, executor=None) -> np.ndarray:
    """Full output histories y(t) of every case of a sweep, shape (cases, len(timepts)).

    Same cases as :func:`sweep`; the exact modal solution on the given times (s),
    computed in chunks of cases. Only the output is kept (8 bytes per sample).

    Parameters
    ----------
    system : LinearModel or a system
        See :func:`motion_setup`.
    travel : float or sequence of float
        Travel d0 of the driven input (m, or rad for a joint); one per driven input.
    notation : str
        The profile with ``T`` for the varied time, e.g. ``"[*,0,T,2]"``.
    parameter : str
        The varied time (t_acc, t_con, t_dec or t_move).
    values : array_like
        Its values, s.
    timepts : ndarray
        Output times, s.
    output, input : str, optional
        See :func:`motion_setup`.
    executor : concurrent.futures.Executor, optional
        Where the chunks of cases are computed (None: here).

    Returns
    -------
    ndarray, shape (cases, len(timepts))
        y(t), output units (m or rad).
    """
    values = np.atleast_1d(np.asarray(values, dtype=float))
    setup = motion_setup(system, input=input, output=output)
    model = setup.model
    weights = setup.weights(travel)
    times = profile_arrays(notation, parameter, values, setup.half_periods)
    solver, row = _solver(setup, weights)
    timepts = np.asarray(timepts, dtype=float)
    check_memory(8.0 * values.size * timepts.size,
                 f"{values.size} histories of {timepts.size} samples")
    out = np.empty((values.size, timepts.size))
    chunk = max(1, 2_000_000 // max(1, timepts.size * model.n_dof))
    state_row = np.concatenate([row, np.zeros(model.n_dof)])  # y = row . q on x = [q, q']
    slices = chunk_slices(values.size, chunk)
    work = functools.partial(_history_chunk, solver, state_row, weights, timepts)
    chunks = ((times["t_acc"][sl], times["t_con"][sl], times["t_dec"][sl]) for sl in slices)
    for sl, part in zip(slices, map_chunks(work, chunks, executor=executor, total=len(slices),
                                           desc="histories (chunks)"), strict=True):
        out[sl] = part
    return out


def _history_chunk(solver: ModalSolver, state_row: np.ndarray, weights: dict[str, float],
                   timepts: np.ndarray,
                   chunk: tuple[np.ndarray, np.ndarray, np.ndarray]) -> np.ndarray:
    """The output histories of one chunk of trapezoids, shape (cases, len(timepts)), in
    the output's unit (m or rad): only the requested row is formed."""
    batch = _unit_batch(weights, *chunk)
    return solver.outputs(batch, timepts, state_row)[:, :, 0]


# ====================================================================== pose maps
@dataclass(frozen=True, eq=False)
class FrequencyMap:
    """Natural frequencies over a grid of poses (a workspace map of a posable system).

    Attributes
    ----------
    pose : ndarray
        The angles of the joints not varied, rad (one per joint).
    joints : tuple of int
        The varied joints, 0-based, in grid-axis order.
    values : tuple of ndarray
        The angles of each varied joint, rad.
    frequencies_hz : ndarray, shape (len(values[0]), ..., count)
        The ``count`` lowest undamped natural frequencies at every grid pose, Hz.
    name : str
        The system's name.
    """

    pose: np.ndarray
    joints: tuple[int, ...]
    values: tuple[np.ndarray, ...]
    frequencies_hz: np.ndarray
    name: str = ""

    @property
    def f1(self) -> np.ndarray:
        """The lowest frequency at every grid pose, Hz."""
        return self.frequencies_hz[..., 0]

    def rows(self) -> tuple[list[str], list[list[float]]]:
        """(header, rows): the varied angles (deg) and the frequencies (Hz), one row a pose.

        Returns
        -------
        header : list of str
            ``theta{j}_deg`` of the varied joints, then ``f1_hz`` ... ``f{count}_hz``.
        rows : list of list of float
            One row per grid pose (degrees and Hz).
        """
        count = self.frequencies_hz.shape[-1]
        header = [f"theta{j + 1}_deg" for j in self.joints] + [f"f{k + 1}_hz"
                                                                for k in range(count)]
        grids = np.meshgrid(*[np.degrees(v) for v in self.values], indexing="ij")
        flat = self.frequencies_hz.reshape(-1, count)
        rows = [[float(g.ravel()[i]) for g in grids] + flat[i].tolist()
                for i in range(flat.shape[0])]
        return header, rows

    def to_dict(self) -> dict:
        """The ``resvib map --json`` schema.

        Returns
        -------
        dict
            ``pose_deg`` (the fixed angles), ``joints`` (1-based), ``values_deg`` (one list
            per varied joint) and ``frequencies_hz`` (nested lists, grid shape x count).
        """
        return {"model": self.name, "pose_deg": np.degrees(self.pose).tolist(),
                "joints": [j + 1 for j in self.joints],
                "values_deg": [np.degrees(v).tolist() for v in self.values],
                "frequencies_hz": self.frequencies_hz.tolist()}

    def plot(self, ax=None, path=None):
        """f1 against the varied angle (one joint) or as a filled contour map (two).

        Parameters
        ----------
        ax : matplotlib axes, optional
            Where to draw (default a new figure); a file name here is taken as ``path``.
        path : str or Path, optional
            Write the figure there (the extension gives the format), atomically.

        Returns
        -------
        The axes.
        """
        from . import plot

        ax, path = plot.target(ax, path)
        created = ax is None
        ax = plot.axes(ax)
        names = [f"θ{j + 1} (deg)" for j in self.joints]
        if len(self.joints) == 1:
            ax.plot(np.degrees(self.values[0]), self.f1, marker=".")
            ax.set_xlabel(names[0])
            ax.set_ylabel("f1 (Hz)")
        else:
            x, y = (np.degrees(v) for v in self.values[:2])
            field = ax.contourf(x, y, self.f1.reshape(x.size, y.size, -1)[..., 0].T, levels=20)
            ax.figure.colorbar(field, ax=ax, label="f1 (Hz)")
            ax.set_xlabel(names[0])
            ax.set_ylabel(names[1])
        fixed = ", ".join(f"θ{j + 1} = {np.degrees(a):.4g}°" for j, a in enumerate(self.pose)
                          if j not in self.joints)
        ax.set_title(f"{self.name}: f1 over poses" + (f" ({fixed})" if fixed else ""))
        ax.grid(True, alpha=0.3)
        return plot.finish(ax, path, created)

    def __str__(self) -> str:
        header, rows = self.rows()
        lines = ["".join(f"{h:>14}" for h in header)]
        lines += ["".join(f"{v:>14.6g}" for v in row) for row in rows]
        return "\n".join(lines)


def frequency_map(system, pose: Sequence[float], joints: dict[int, Sequence[float]],
                  count: int = 1, *, executor=None) -> FrequencyMap:
    """The ``count`` lowest natural frequencies over a grid of poses.

    Parameters
    ----------
    system : a posable system
        Anything with ``natural_frequencies(count, angles)`` (a
        :class:`~resvib.systems.frame3d.Frame3D`).
    pose : sequence of float
        Angles of every joint, rad; the varied joints' entries are replaced by the grid.
    joints : dict of int to sequence of float
        0-based joint -> its angles, rad (one or two joints; the grid is their product).
    count : int
        Frequencies kept per pose.
    executor : concurrent.futures.Executor, optional
        Where the poses are computed, a few at a time (None: here); the system must
        pickle.

    Returns
    -------
    FrequencyMap

    Raises
    ------
    ResvibError
        For a system without poses, a joint it does not have, an empty grid or more than
        two varied joints.
    """
    if not hasattr(system, "joints") or not hasattr(system, "natural_frequencies"):
        raise ResvibError(f"{getattr(system, 'name', system)!r}: has no joints to pose")
    base = np.array([check_finite(f"pose[{j}]", a) for j, a in enumerate(pose)])
    if base.size != len(system.joints):
        raise ResvibError(f"pose = {tuple(pose)!r}: expected {len(system.joints)} angles")
    if not 1 <= len(joints) <= 2:
        raise ResvibError(f"joints = {sorted(joints)!r}: vary one or two joints")
    order = tuple(joints)
    values = []
    for j in order:
        if not 0 <= j < base.size:
            raise ResvibError(f"joint = {j + 1}: the system has joints 1..{base.size}")
        grid = np.atleast_1d(np.asarray(joints[j], dtype=float))
        if grid.size == 0 or not np.all(np.isfinite(grid)):
            raise ResvibError(f"joint {j + 1}: give finite angles")
        values.append(grid)
    shape = tuple(v.size for v in values)
    poses = np.repeat(base[None, :], int(np.prod(shape)), axis=0)
    for j, grid in zip(order, np.meshgrid(*values, indexing="ij"), strict=True):
        poses[:, j] = grid.ravel()
    slices = chunk_slices(poses.shape[0], _POSES)
    work = functools.partial(_pose_chunk, system, int(count))
    parts = map_chunks(work, (poses[sl] for sl in slices), executor=executor,
                       total=len(slices), desc=f"poses (chunks of {_POSES})")
    out = np.concatenate(list(parts)).reshape(shape + (count,))
    return FrequencyMap(base, order, tuple(values), out, getattr(system, "name", ""))


#: Poses per chunk of a frequency map (each pose is one eigenproblem).
_POSES = 8


def _pose_chunk(system, count: int, poses: np.ndarray) -> np.ndarray:
    """The ``count`` lowest frequencies (Hz) at each pose (rad) of one chunk."""
    return np.array([system.natural_frequencies(count, angles, cache=False)
                     for angles in poses]).reshape(len(poses), count)
