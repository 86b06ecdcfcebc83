"""Moves by the thesis notation: one (:func:`move`) or many at once (:func:`moves`), with
their result (:class:`MoveResult`).

The residual RMS is the continuous-time window RMS of the engine's batched closed form
(:mod:`resvib.design.engine`); ``move`` also integrates on a grid by any method of
:func:`resvib.solvers.simulate` and keeps the time history. A setup may drive several
inputs together (a robot's joint angles): one profile timing from the notation, each
input its own travel, and the closed form drives the combined load column sum_j d_j B_j by
a unit-distance profile (linearity), so a three-axis move costs what a one-axis move
does. This room imports the metrics, the motion, the notation, the solvers and the
engine.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from ..errors import ResvibError, check_positive
from ..metrics import residual_metrics
from ..motion import MotionSetup, SCurveProfile, TrapezoidalProfile
from ..notation import profile_from_notation
from ..response import Response
from ..signals import run_end
from ..solvers import METHODS, check_resolution, simulate
from ..text import column, fields, rate_unit
from .engine import ModalResidual, as_profile, drive, unit_batch
from .setup import motion_setup

__all__ = ["MoveResult", "move", "moves"]


@dataclass(frozen=True, eq=False)
class MoveResult:
    """One move and the residual vibration of the judged output.

    Attributes
    ----------
    notation : str
        The thesis notation of the profile (or a label of a profile given as such).
    profile : TrapezoidalProfile, SCurveProfile or ShapedProfile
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
        p, base = self.profile, _base(self.profile)
        out = {"t_acc": base.t_acc, "t_con": base.t_con, "t_dec": base.t_dec,
               "t_move": p.t_move}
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
            theta'' of a rotating link added), then each driven input's commanded
            position, velocity and acceleration (``z_command_m``,
            ``z_command_velocity_m_s``, ``z_command_acceleration_m_s2``).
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
        travel = self.setup.input_unit
        time = self.response.time
        for name, profile in self.profiles.items():  # the commanded input beside them
            for word, order, values in (("command", 0, profile.position),
                                        ("command_velocity", 1, profile.velocity),
                                        ("command_acceleration", 2, profile.acceleration)):
                key = column(f"{name}_{word}", rate_unit(travel, order) if order else travel)
                columns[key] = np.asarray(values(time), dtype=float)
        return list(columns), np.column_stack(list(columns.values())).tolist()

    def to_pandas(self):
        """The time history as a pandas DataFrame: the columns of :meth:`history` (pandas
        optional).

        Returns
        -------
        pandas.DataFrame
            ``t_s``, every output and the judged output's acceleration, each with its unit
            (s, m or rad, m/s^2 or rad/s^2).
        """
        from ..interop import data_frame

        return data_frame(*self.history())

    def to_control(self):
        """The time history as python-control's ``TimeResponseData`` (imported there).

        Returns
        -------
        control.TimeResponseData
            Times in s; the columns of :meth:`history` as outputs, by name.
        """
        from ..interop import history_response

        return history_response(*self.history(), title=f"move, {self.setup.output}")

    def plot(self, ax=None, *, path=None):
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
        from .. import plot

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
        p, base = self.profile, _base(self.profile)
        rows = [("t_acc", base.t_acc, "s"), ("t_con", base.t_con, "s"),
                ("t_dec", base.t_dec, "s"), ("t_m", p.t_move, "s")]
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


def _profiles(setup: MotionSetup, profile, travels: Sequence[float]) -> dict[str, object]:
    """One timing, each driven input's own travel."""
    if len(travels) == 1:
        return {setup.inputs[0]: profile}
    return {name: _scaled(profile, d) for name, d in zip(setup.inputs, travels, strict=True)}


def _scaled(profile, distance: float):
    """The profile with another travel (same times; a shaped one's base rescaled)."""
    if _shaped(profile):
        return type(profile)(_scaled(profile.profile, distance), profile.shaper)
    return dataclasses.replace(profile, distance=distance)


def _shaped(profile) -> bool:
    """A ShapedProfile (told by its fields: the shapers' room loads SciPy's optimiser, which
    a closed-form move does not need)."""
    return hasattr(profile, "shaper") and hasattr(profile, "profile")


def _gamma(options: dict) -> float:
    """Newmark's ``gamma`` for the resolution check (0 where it is not a number yet: the
    integrator's own check names a bad one)."""
    value = options.get("gamma", 0.0)
    return float(value) if isinstance(value, (int, float)) and not isinstance(value, bool) \
        and math.isfinite(value) and value >= 0 else 0.0


def _base(profile):
    """The unshaped profile whose times (t_acc, t_con, t_dec) a move reports."""
    return profile.profile if _shaped(profile) else profile


def _label(profile) -> str:
    """A profile's name where no notation gave it (a profile file)."""
    base = _base(profile)
    kind = "S-curve" if isinstance(base, SCurveProfile) else "trapezoid"
    text = f"{kind} [{base.t_acc:.6g},{base.t_con:.6g},{base.t_dec:.6g},{base.t_move:.6g}]"
    if _shaped(profile):
        text += f" * {profile.shaper.name} ({profile.shaper.times.size} impulses)"
    return text


def _closed_form_rms(setup: MotionSetup, weights: dict[str, float], profiles, t_res: float):
    """Residual RMS of many trapezoids on the setup's model (batched closed form)."""
    solver, row = drive(setup, weights)
    batch = unit_batch(weights, [p.t_acc for p in profiles], [p.t_con for p in profiles],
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
    notation : str or motion profile
        The profile, e.g. ``"[*,0,2t1h,2]"``, or a piecewise-polynomial profile of the
        first input (a trapezoid, S-curve or shaped move, m or rad and s; e.g. from
        :func:`resvib.design.read_move`), judged by the design engine's closed form.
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
    first = next(iter(weights.values()))
    if isinstance(notation, str):
        profile = profile_from_notation(notation, first, setup.half_periods)
    else:  # a profile (resvib move --profile-file): the design engine judges it
        profile = as_profile(notation, setup, first)
        if abs(float(profile.distance) - first) > 1e-9 * max(1.0, abs(first)):
            raise ResvibError(f"profile distance = {profile.distance!r}: must be the travel "
                              f"of the first driven input ({first!r})")
        notation = _label(profile)
    signals = _profiles(setup, profile, tuple(weights.values()))
    response = None
    if method != "exact" or history:
        dt = check_positive("dt", dt)
        # the move's phases are those of the unshaped profile (a shaper's convolution
        # adds breaks close together that a step need not resolve one by one)
        check_resolution(method, dt, np.asarray(getattr(_base(profile), "breaks", ()),
                                                dtype=float).ravel(),
                         [setup.timing_frequency_hz], gamma=_gamma(options))
        response = simulate(setup.model, signals, run_end(profile.t_move, t_res, dt), dt,
                            method=method, **options)
    if method == "exact" and not isinstance(profile, TrapezoidalProfile):
        curve = ModalResidual(setup, travel, t_res).curve(
            ModalResidual(setup, travel, t_res).signal(profile)[1], [0.0])
        values = float(curve["rms_displacement"][0]), float(curve["rms_acceleration"][0])
    elif method == "exact":
        try:
            rms_d, rms_a = _closed_form_rms(setup, weights, [profile], t_res)
            values = float(rms_d[0]), float(rms_a[0])
        except ResvibError:  # defective modes: the sampled exact response instead
            if response is None:
                response = simulate(setup.model, signals, run_end(profile.t_move, t_res, dt),
                                    dt)
            metrics = residual_metrics(response, profile.t_move, t_res, setup.output)
            values = metrics.rms_displacement, metrics.rms_acceleration
    else:
        metrics = residual_metrics(response, profile.t_move, t_res, setup.output)
        values = metrics.rms_displacement, metrics.rms_acceleration
    return MoveResult(notation, profile, setup, t_res, *values, method=method,
                      response=response, travels=tuple(weights.values()))
