"""P control of a flexible link switched on after the move, acting on the motor (thesis 2.6.10).

The thesis switches a proportional controller on at the end of the move t_m: the error
is e = 0 - s with s the average transverse velocity of all nodes (Figure 2.29), and the
controller output u = Kp e (Kp in rad/s per m/s, i.e. rad/m) drives the servo motor "in
velocity mode". This room builds that loop around a link — any system with
``motion_setup``, ``bending_model``, ``bending_only().average_weights()`` and
``sensor_position`` (a :class:`~resvib.systems.link.Link`) — for three actuator models, two
readings of the sensed velocity and either sign, and evaluates it exactly (the continuous
loop of :func:`resvib.control.continuous.inertial_loop` on the link's lowest bending
modes, 20 by default) or as the thesis ran it (:func:`thesis_scheme`: a
:class:`~resvib.control.loop.SampledLoop`, Newmark with the controller inside the step).

Actuator models (``actuator``)
    ``"velocity"`` (the physical model of a servo in velocity mode, the default): the
    drive's velocity loop makes the motor speed follow the command, theta' = u, so the
    link feels the command only through theta'' = u' (feeding back a velocity acts like an
    inertia term, not a damper); ``"velocity_loop"``: the same with the drive's velocity
    loop as a first-order lag of bandwidth f_v; ``"acceleration"``: theta'' = k u with a
    gain k (1/s) — with a fitted k the reading that reproduces the thesis' Table 2.12
    (docs/design.md section 5), offered only as a labelled reproduction setting.
Sensed velocity (``sensing``)
    ``"absolute"``: the average absolute transverse velocity of the nodes,
    s = w^T q' + x-bar theta' (an inertial sensor); ``"relative"``: the elastic velocities
    in the rotating frame, s = w^T q' (the Newmark velocities the thesis' FE code has).
Sign (``feedback``)
    ``"negative"``: u = -Kp s; ``"positive"``: u = +Kp s.

The window RMS of the absolute sensor signal (x_s theta'' + v_s'') is the exact integral
of :meth:`ClosedLoop.window_energy`. Imports the design room (for the open-loop moves), the
continuous and sampled loops and the metrics.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import scipy.optimize

from ..design import MoveResult, moves
from ..errors import ResvibError, check_finite, check_nonnegative, check_positive
from ..metrics import reduction, window_rms
from ..names import FEEDBACK_SIGNS, MOTOR_ACTUATORS
from ..response import TimeHistory
from ..signals import time_grid
from ..solvers import exact
from ..solvers.modal import ModalSolver
from ..text import fields
from .continuous import SENSINGS, ClosedLoop, inertial_loop, pid_loop
from .loop import SampledLoop
from .pid import PID
from .stability import Stability

__all__ = ["ControlledMove", "PControl", "ThesisSchemeResult", "closed_loop",
           "controlled_history", "controlled_moves", "fit_acceleration_gain", "gain_sweep",
           "thesis_scheme", "thesis_scheme_stability"]


@dataclass(frozen=True)
class PControl:
    """A P controller after the move, on the average transverse velocity, acting on the motor.

    Parameters
    ----------
    gain : float
        Kp >= 0, rad/s of motor command per m/s of average velocity (rad/m).
    actuator : {"velocity", "velocity_loop", "acceleration"}
        How the motor responds to the command u (see the module notes).
    sensing : {"absolute", "relative"}
        The sensed velocity.
    feedback : {"negative", "positive"}
        u = -Kp s or u = +Kp s.
    bandwidth_hz : float
        f_v of the drive's velocity loop, Hz (``"velocity_loop"`` only).
    acceleration_gain : float
        k, 1/s: theta'' = k u (``"acceleration"`` only).
    """

    gain: float
    actuator: str = "velocity"
    sensing: str = "absolute"
    feedback: str = "negative"
    bandwidth_hz: float = 100.0
    acceleration_gain: float = 1.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "gain", check_nonnegative("gain", self.gain))
        if self.actuator not in MOTOR_ACTUATORS:
            raise ResvibError(f"actuator = {self.actuator!r}: must be one of "
                              f"{', '.join(MOTOR_ACTUATORS)}")
        if self.sensing not in SENSINGS:
            raise ResvibError(f"sensing = {self.sensing!r}: must be one of "
                              f"{', '.join(SENSINGS)}")
        if self.feedback not in FEEDBACK_SIGNS:
            raise ResvibError(f"feedback = {self.feedback!r}: must be 'negative' or 'positive'")
        object.__setattr__(self, "bandwidth_hz", check_positive("bandwidth_hz",
                                                                self.bandwidth_hz))
        object.__setattr__(self, "acceleration_gain",
                           check_finite("acceleration_gain", self.acceleration_gain))

    @property
    def signed_gain(self) -> float:
        """-Kp for negative feedback, +Kp for positive (rad/m): u = signed_gain * s."""
        return -self.gain if self.feedback == "negative" else self.gain

    def with_gain(self, gain: float) -> PControl:
        """The same controller with another Kp.

        Parameters
        ----------
        gain : float
            Kp >= 0, rad/m.

        Returns
        -------
        PControl
        """
        return PControl(gain, self.actuator, self.sensing, self.feedback, self.bandwidth_hz,
                        self.acceleration_gain)

    def label(self) -> str:
        """A short description for reports.

        Returns
        -------
        str
        """
        extra = {"velocity": "", "velocity_loop": f", f_v = {self.bandwidth_hz:g} Hz",
                 "acceleration": f", k = {self.acceleration_gain:.4g} 1/s"}[self.actuator]
        return (f"{self.actuator} actuator{extra}, {self.sensing} velocity, "
                f"{self.feedback} feedback, Kp = {self.gain:g} rad/m")


def _parts(link, modes: int):
    """The link's modal model, rigid rotation r, average weights w and sensor row c."""
    setup = link.motion_setup(modes=modes)
    model = setup.model
    _, shapes = link.bending_model().modal(model.n_dof)
    rigid = -model.B2[:, model.input_index("theta")]  # M = I: q'' = ... - r theta''
    average = link.bending_only().average_weights() @ shapes
    sensor = model.output_row("sensor")
    return model, rigid, average, sensor


def closed_loop(link, control: PControl, modes: int = 20) -> ClosedLoop:
    """The continuous closed loop of ``control`` on ``link`` (see the module notes).

    Parameters
    ----------
    link : Link
        The link.
    control : PControl
        The controller.
    modes : int
        Bending modes kept.

    Returns
    -------
    ClosedLoop
        Rows ``sensor`` (absolute sensor acceleration, m/s^2), ``sensor_displacement``
        (m) and ``speed`` (rad/s).
    """
    if not isinstance(control, PControl):
        raise ResvibError(f"control = {control!r}: must be a PControl")
    model, r, w, c = _parts(link, modes)
    return inertial_loop(
        model, control.signed_gain, actuator="theta", velocity_weights=w, rigid=r,
        mean_radius=float(w @ r),
        rows={"sensor": (c, link.sensor_position), "sensor_displacement": (c, 0.0)},
        kind=control.actuator, sensing=control.sensing, bandwidth_hz=control.bandwidth_hz,
        acceleration_gain=control.acceleration_gain)


def _final_motion(loop: ClosedLoop, state: np.ndarray) -> tuple[float, float]:
    """(angle change theta(inf) - theta(t_m) in rad, final motor speed in rad/s).

    With a neutral pole the speed settles at a non-zero value and the angle grows
    without bound (reported as inf with the sign of the speed).
    """
    lam, vec = np.linalg.eig(loop.A)
    eta = np.linalg.solve(vec, loop.entry @ np.asarray(state, float))
    weights = (loop.rows["speed"] @ vec) * eta
    scale = max(1.0, float(np.max(np.abs(lam))))
    zero = np.abs(lam) < 1e-10 * scale
    speed = float(np.real(np.sum(weights[zero])))
    if not loop.stability.stable:
        return math.nan, math.nan
    if abs(speed) > 1e-15:
        return math.copysign(math.inf, speed), speed
    return float(np.real(np.sum(-weights[~zero] / lam[~zero]))), 0.0


@dataclass(frozen=True)
class ControlledMove:
    """A move with the P controller switched on at t_m.

    Attributes
    ----------
    move : MoveResult
        The open-loop move (control off): its RMS values are the "Control-OFF" column.
    control : PControl
        The controller.
    rms_on : float
        Window RMS of the absolute sensor signal with the controller on, m/s^2 (inf for
        an unstable loop).
    reduction : float
        100 (1 - rms_on/rms_off), %.
    stable : bool
        The continuous loop is stable (a neutral motor-speed integrator allowed).
    spectral_abscissa : float
        max Re of the closed-loop poles (a neutral pole left out), 1/s.
    angle_change : float
        theta(inf) - theta(t_m), rad: the positioning error the controller leaves (inf if
        the motor keeps turning).
    final_speed : float
        Motor speed theta'(inf), rad/s (non-zero only for a neutral loop).
    """

    move: MoveResult
    control: PControl
    rms_on: float
    reduction: float
    stable: bool
    spectral_abscissa: float
    angle_change: float
    final_speed: float

    @property
    def rms_off(self) -> float:
        """Control-off window RMS of the sensor signal, m/s^2."""
        return self.move.rms_acceleration

    def to_dict(self) -> dict:
        """JSON-ready summary (the ``resvib control --json`` schema).

        Returns
        -------
        dict
            ``profile`` (:meth:`MoveResult.to_dict`), ``control``, ``gain`` (rad/m), the RMS
            with control off and on (m/s^2) and the reduction (%), ``stable``,
            ``spectral_abscissa`` (1/s), ``angle_change_deg`` (degrees) and
            ``final_speed`` (rad/s); None for what is not finite.
        """
        def finite(value):
            return value if math.isfinite(value) else None

        return {
            "profile": self.move.to_dict(), "control": self.control.label(),
            "gain": self.control.gain, "rms_off": self.rms_off,
            "rms_on": finite(self.rms_on), "reduction_percent": finite(self.reduction),
            "stable": self.stable, "spectral_abscissa": self.spectral_abscissa,
            "angle_change_deg": finite(math.degrees(self.angle_change))
            if math.isfinite(self.angle_change) else None,
            "final_speed": finite(self.final_speed),
        }

    def __str__(self) -> str:
        lines = [f"P control after the move: {self.control.label()}"]
        units = {"gain": "rad/m", "rms_off": "m/s²", "rms_on": "m/s²",
                 "reduction_percent": "%", "spectral_abscissa": "1/s", "angle_change_deg": "deg",
                 "final_speed": "rad/s"}
        lines.append(fields((key, value, units.get(key, "")) for key, value in
                            self.to_dict().items() if key not in ("profile", "control")))
        return "\n".join(lines)


def _open_loop_states(results: Sequence[MoveResult]) -> np.ndarray:
    """Modal state [eta, eta'] at t_m of every move, shape (B, 2m)."""
    from ..motion import trapezoidal_batch

    setup = results[0].setup
    batch = trapezoidal_batch([mv.profile.distance for mv in results],
                              [mv.profile.t_acc for mv in results],
                              [mv.profile.t_con for mv in results],
                              [mv.profile.t_dec for mv in results])
    return ModalSolver(setup.model, setup.input).motion_end_state(batch)


def controlled_moves(link, angle: float, notations: Sequence[str],
                     controls: Sequence[PControl], timing_frequency: float | None = None,
                     t_res: float = 4.0, modes: int = 20) -> list[list[ControlledMove]]:
    """Every move of ``notations`` under every controller of ``controls``.

    Parameters
    ----------
    link : Link
        The link.
    angle : float
        theta_m, rad.
    notations : sequence of str
        Thesis notations of the moves.
    controls : sequence of PControl
        The controllers (switched on at t_m).
    timing_frequency : float, optional
        f1 for ``t1h`` in the notations, Hz.
    t_res : float
        Residual window, s.
    modes : int
        Bending modes kept.

    Returns
    -------
    list (per notation) of list (per control) of ControlledMove
    """
    t_res = check_positive("t_res", t_res)
    results = moves(link, angle, notations, t_res=t_res, timing_frequency=timing_frequency,
                    modes=modes)
    states = _open_loop_states(results)
    out: list[list[ControlledMove]] = [[] for _ in results]
    for control in controls:
        loop = closed_loop(link, control, modes)
        rms_on = np.sqrt(loop.window_energy(states, "sensor", t_res) / t_res)
        for i, mv in enumerate(results):
            if loop.stability.stable:
                angle_change, speed = _final_motion(loop, states[i])
                value = float(rms_on[i])
            else:
                angle_change = speed = math.nan
                value = math.inf
            out[i].append(ControlledMove(
                mv, control, value, float(reduction(value, mv.rms_acceleration))
                if math.isfinite(value) else -math.inf, loop.stability.stable,
                loop.stability.margin, angle_change, speed))
    return out


def controlled_history(link, move_result: MoveResult, control: PControl,
                       dt: float = 1e-3, modes: int = 20) -> TimeHistory:
    """Time history of a move with the controller switched on at t_m (exact, modal model).

    Parameters
    ----------
    link : Link
        The link.
    move_result : MoveResult
        The move (from :func:`resvib.design.move` on the link).
    control : PControl
        The controller.
    dt : float
        Output step, s; the run covers [0, t_m + t_res].
    modes : int
        Bending modes kept.

    Returns
    -------
    TimeHistory
        ``time`` (s) and the signals ``sensor`` (absolute sensor signal, m/s^2; before t_m
        the open-loop move), ``speed`` (motor speed theta', rad/s) and ``deflection``
        (sensor, m).
    """
    dt = check_positive("dt", dt)
    profile = move_result.profile
    model = link.motion_setup(modes=modes).model
    steps = max(1, int(round(profile.t_move / dt)))
    t_move = profile.t_move
    grid = np.linspace(0.0, t_move, steps + 1)
    before = exact(model, {"theta": profile}, grid)
    sensor_before = link.sensor_acceleration(before, profile)
    state = np.concatenate([before.q[-1], before.qd[-1]])
    after = time_grid(move_result.t_res, dt)[1:]
    out = closed_loop(link, control, modes).free_response(state, after)
    return TimeHistory(
        np.concatenate([grid, t_move + after]),
        {"sensor": np.concatenate([sensor_before, out.output("sensor")]),
         "speed": np.concatenate([profile.velocity(grid), out.output("speed")]),
         "deflection": np.concatenate([before.output("sensor"),
                                       out.output("sensor_displacement")])},
        {"sensor": "m/s^2", "speed": "rad/s", "deflection": "m"},
        title=f"move and P control (Kp = {control.gain:g} rad/m) after t_m = {t_move:g} s")


def gain_sweep(link, angle: float, notation: str, gains: Sequence[float],
               template: PControl | None = None, timing_frequency: float | None = None,
               t_res: float = 4.0, modes: int = 20) -> list[ControlledMove]:
    """RMS versus Kp for one move (Figures 2.32-2.33): one ControlledMove per gain.

    Parameters
    ----------
    link : Link
        The link.
    angle : float
        theta_m, rad.
    notation : str
        Thesis notation of the move.
    gains : sequence of float
        Kp values, rad/m.
    template : PControl, optional
        Fixes the actuator, sensing and sign (default: the physical velocity-source model
        with absolute sensing and negative feedback).
    timing_frequency : float, optional
        f1 for ``t1h`` in the notation, Hz.
    t_res : float
        Residual window, s.
    modes : int
        Bending modes kept.

    Returns
    -------
    list of ControlledMove
        One per gain.
    """
    template = PControl(0.0) if template is None else template
    controls = [template.with_gain(float(g)) for g in gains]
    return controlled_moves(link, angle, [notation], controls, timing_frequency, t_res,
                            modes)[0]


def fit_acceleration_gain(link, angle: float, cases: Sequence[tuple[str, float, float]],
                          sensing: str = "relative", feedback: str = "positive",
                          bounds: tuple[float, float] = (1e-3, 10.0),
                          timing_frequency: float | None = None, t_res: float = 4.0,
                          modes: int = 20) -> tuple[float, float]:
    """Fit k of the ``"acceleration"`` reading to published reductions (least squares).

    Parameters
    ----------
    link : Link
        The link.
    angle : float
        theta_m, rad.
    cases : sequence of (notation, Kp, published reduction %)
        The published cells.
    sensing, feedback : str
        Of the reading (default: relative velocity, the sign that damps).
    bounds : (float, float)
        Search interval of k, 1/s.
    timing_frequency, t_res, modes
        See :func:`controlled_moves`.

    Returns
    -------
    (k, rms_error)
        The fitted k (1/s) and the RMS deviation of the reductions, percentage points.
        A fitted number, not a derived one.
    """
    notations = sorted({c[0] for c in cases})
    index = {text: i for i, text in enumerate(notations)}
    results = moves(link, angle, notations, t_res=t_res, timing_frequency=timing_frequency,
                    modes=modes)
    states = _open_loop_states(results)
    baseline = np.array([mv.rms_acceleration for mv in results])

    def error(log_k: float) -> float:
        k = float(np.exp(log_k))
        total = 0.0
        for text, kp, published in cases:
            loop = closed_loop(link, PControl(kp, "acceleration", sensing, feedback,
                                              acceleration_gain=k), modes)
            i = index[text]
            energy = loop.window_energy(states[i][None, :], "sensor", t_res)[0]
            value = math.sqrt(energy / t_res) if loop.stability.stable else math.inf
            red = 100.0 * (1.0 - value / baseline[i])
            total += (red - published) ** 2 if math.isfinite(red) else 1e6
        return total

    lo, hi = np.log(bounds[0]), np.log(bounds[1])
    grid = np.linspace(lo, hi, 25)
    values = [error(v) for v in grid]
    best = int(np.argmin(values))
    a, b = grid[max(best - 1, 0)], grid[min(best + 1, grid.size - 1)]
    # xatol 1e-10 in log k: the minimum of the misfit fixes k only to ~sqrt(eps) anyway
    result = scipy.optimize.minimize_scalar(error, bounds=(a, b), method="bounded",
                                            options={"xatol": 1e-10})
    return float(np.exp(result.x)), math.sqrt(float(result.fun) / len(cases))


# =================================================================== thesis scheme
@dataclass(frozen=True)
class ThesisSchemeResult:
    """The loop as the thesis ran it: Newmark, controller inside the step, one-step delay.

    Attributes
    ----------
    time : ndarray
        Times after t_m, s.
    sensor : ndarray
        Absolute sensor signal x_s theta'' + v_s'' (theta'' by second differences of the
        stepped angle), m/s^2.
    rms : float
        Its RMS over the window (trapezoidal rule), m/s^2.
    stability : Stability
        Of the Newmark + controller one-step map (radius < 1: the scheme is stable).
    continuous : Stability
        The continuous loop of the same PID law.
    gains : tuple of float
        The (Kp, Ki, Kd) of the equivalent PID law on the average displacement (rad/m,
        rad/(m s), rad s/m).
    """

    time: np.ndarray
    sensor: np.ndarray
    rms: float
    stability: Stability
    continuous: Stability
    gains: tuple[float, float, float]

    @property
    def spectral_radius(self) -> float:
        """Of the Newmark + controller one-step map, dimensionless."""
        return self.stability.margin

    def to_dict(self) -> dict:
        """``{"rms", "spectral_radius", "continuous_stable", "gains"}`` (rms in m/s^2, None
        for a diverging run).

        Returns
        -------
        dict
            rms (m/s^2), spectral_radius (dimensionless), continuous_stable, gains.
        """
        return {"rms": self.rms if math.isfinite(self.rms) else None,
                "spectral_radius": self.spectral_radius,
                "continuous_stable": self.continuous.stable, "gains": list(self.gains)}

    def __str__(self) -> str:
        return (f"thesis scheme, PID {self.gains}: RMS {self.rms:.6g} m/s^2, spectral radius "
                f"{self.spectral_radius:.6g}")


def _thesis_gains(control: PControl) -> tuple[float, float, float]:
    if control.sensing != "relative" or control.actuator == "velocity_loop":
        raise ResvibError(f"control = {control.label()}: the thesis scheme takes relative "
                          "sensing with a 'velocity' or 'acceleration' actuator")
    g = -control.signed_gain  # the PID law: z = Kp (r - s)
    if control.actuator == "velocity":
        return (g, 0.0, 0.0)
    return (0.0, g * control.acceleration_gain, 0.0)


def _thesis_loop(link, control: PControl, dt: float, gamma: float, modes: int):
    model, _, w, c = _parts(link, modes)
    law = PID(*_thesis_gains(control))
    return SampledLoop(model, law, dt, actuator="theta", sensor=w, gamma=gamma), model, w, c


def thesis_scheme_stability(link, control: PControl, dt: float = 5e-3,
                            gamma: float = 0.005, modes: int = 20) -> Stability:
    """Stability of the loop as the thesis ran it: the spectral radius of its one-step map.

    The equivalent PID law on the average displacement (see :func:`thesis_scheme`) at
    step ``dt`` (s) with Newmark's ``gamma``; radius > 1: the scheme diverges.

    Parameters
    ----------
    link : Link
        The link.
    control : PControl
        The controller.
    dt : float
        Step, s.
    gamma : float
        Newmark amplitude decay factor, dimensionless.
    modes : int
        Bending modes kept.

    Returns
    -------
    Stability
    """
    loop, *_ = _thesis_loop(link, control, dt, gamma, modes)
    return loop.stability()


def thesis_scheme(link, control: PControl, move_result: MoveResult, dt: float = 5e-3,
                  gamma: float = 0.005, modes: int = 20) -> ThesisSchemeResult:
    """Run the P loop as the thesis did (Newmark, dt, gamma) from the state at t_m.

    Only models that are a PID law on the average displacement are possible (relative
    sensing; ``"velocity"`` -> P with Kp, ``"acceleration"`` -> I with Ki = k Kp): a
    :class:`~resvib.control.loop.SampledLoop` on the modal model with the actuator
    ``theta`` acting through B2 (z'' by backward differences). A diverging run gives inf
    RMS.

    Parameters
    ----------
    link : Link
        The link.
    control : PControl
        The controller.
    move_result : MoveResult
        The open-loop move (its state at t_m starts the loop).
    dt : float
        Step, s (thesis: 5 ms).
    gamma : float
        Newmark amplitude decay factor, dimensionless (thesis: 0.005).
    modes : int
        Bending modes kept.

    Returns
    -------
    ThesisSchemeResult
    """
    loop, model, w, c = _thesis_loop(link, control, dt, gamma, modes)
    state = _open_loop_states([move_result])[0]
    m = model.n_dof
    reference = float(w @ state[:m])  # e(t_m) = 0: the controller starts from rest
    t_res = move_result.t_res
    with np.errstate(over="ignore", invalid="ignore"):
        run = loop.run(t_res, reference=lambda t: np.full_like(t, reference),
                       initial_state=state)
        z = run.actuator
        theta_dd = np.zeros_like(z)
        theta_dd[2:] = (z[2:] - 2 * z[1:-1] + z[:-2]) / dt**2
        theta_dd[1] = (z[1] - 2 * z[0]) / dt**2
        sensor = run.qdd @ c + link.sensor_position * theta_dd
        finite = bool(np.all(np.isfinite(sensor))) and float(np.max(np.abs(sensor))) < 1e100
        rms = window_rms(run.time, sensor, 0.0, t_res) if finite else math.inf
    continuous = pid_loop(model, loop.law, sensor=w, actuator="theta").stability
    return ThesisSchemeResult(run.time, sensor, rms, loop.stability(), continuous,
                              loop.law.gains)
