"""P control of a flexible link after the move, acting on the motor (thesis 2.6.10).

The thesis switches a proportional controller on at the end of the move t_m: the error
is e = 0 - s with s the average transverse velocity of all nodes (Figure 2.29), and
the controller output u = Kp e (Kp in rad/s per m/s, i.e. rad/m) drives the servo
motor "in velocity mode". This module builds that loop around a
:class:`~resvib.systems.link.Link` for three actuator models, two readings of the
sensed velocity and either sign, and evaluates it exactly (continuous time, modal
closed form) or as the thesis ran it (Newmark with the controller inside the step,
through :mod:`resvib.feedback`).

Actuator models (``actuator``)
------------------------------
``"velocity"`` (the physical model of a servo in velocity mode, the default)
    The drive's velocity loop makes the motor speed follow the command: theta' = u.
    The link then feels the command only through theta'' = u' (the input matrix
    B2 = -M r), so feeding back a velocity acts like an inertia term, not a damper.
    When the loop is switched on with a non-zero error the commanded speed jumps, theta''
    is an impulse, and the elastic velocities jump by -r Delta theta' (the absolute
    velocities are continuous because K_m is finite); this is included exactly.
``"velocity_loop"``
    The same with the drive's velocity loop as a first-order lag of bandwidth f_v:
    theta'' = 2 pi f_v (u - theta'). For f_v -> inf it is ``"velocity"``; for
    f_v << f_1 it becomes an acceleration command with k = 2 pi f_v.
``"acceleration"``
    theta'' = k u: the motor accelerates in proportion to the controller output, with a
    gain k (1/s). This is not what a velocity-mode servo does; with a fitted k it is the
    reading that reproduces the thesis' Table 2.12 (DESIGN.md section 5), offered only
    as a labelled reproduction setting.

Sensed velocity (``sensing``)
    ``"absolute"``: the average absolute transverse velocity of the nodes,
    s = w^T q' + x-bar theta' (what an inertial sensor would give); ``"relative"``: the
    elastic velocities in the rotating frame, s = w^T q' (the Newmark velocities the
    thesis' FE code has). w averages the transverse DOFs of all link nodes; x-bar = w^T r
    is the nodes' mean radius (L/2 for equal elements).

Sign (``feedback``)
    ``"negative"``: u = -Kp s, the thesis' e = 0 - s with the transverse axis pointing
    in the direction of increasing theta; ``"positive"``: u = +Kp s (the same law with
    the transverse axis the other way).

Evaluation
----------
The loop acts on the link's lowest bending modes (:meth:`Link.modal_model`, 20 by
default: the residual RMS is converged to about 1e-6 with 3). The closed-loop state
matrix is eigen-decomposed once per gain; the window RMS of the absolute sensor signal
(x_s theta'' + v_s'') is the exact integral of :func:`~resvib.modal.window_energy`.
:func:`thesis_scheme` runs the loop as the thesis did, in Newmark's method with a
one-step delay (:func:`resvib.feedback.pid_newmark`), for the two models that are a PID
law on the average displacement: a velocity source with relative sensing is
theta = -Kp w^T q + const (P), an acceleration command theta' = -k Kp w^T q + const (I).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import scipy.optimize

from .errors import ResvibError, check_finite, check_nonnegative, check_positive
from .metrics import reduction
from .model import LinearModel
from .solvers.modal import window_energy
from .systems.link import Link, LinkMove, move_cases

__all__ = [
    "ACTUATORS",
    "SENSINGS",
    "ClosedLoop",
    "ControlledMove",
    "PControl",
    "ThesisSchemeResult",
    "closed_loop",
    "controlled_history",
    "exact_states",
    "controlled_moves",
    "fit_acceleration_gain",
    "gain_sweep",
    "stability",
    "thesis_scheme",
    "thesis_scheme_stability",
]

#: actuator models of the motor under the P controller
ACTUATORS = ("velocity", "velocity_loop", "acceleration")
#: readings of the sensed average transverse velocity
SENSINGS = ("absolute", "relative")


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
        if self.actuator not in ACTUATORS:
            raise ResvibError(f"actuator = {self.actuator!r}: must be one of "
                              f"{', '.join(ACTUATORS)}")
        if self.sensing not in SENSINGS:
            raise ResvibError(f"sensing = {self.sensing!r}: must be one of "
                              f"{', '.join(SENSINGS)}")
        if self.feedback not in ("negative", "positive"):
            raise ResvibError(f"feedback = {self.feedback!r}: must be 'negative' or 'positive'")
        object.__setattr__(self, "bandwidth_hz", check_positive("bandwidth_hz",
                                                                self.bandwidth_hz))
        object.__setattr__(self, "acceleration_gain",
                           check_finite("acceleration_gain", self.acceleration_gain))

    @property
    def signed_gain(self) -> float:
        """-Kp for negative feedback, +Kp for positive: u = signed_gain * s."""
        return -self.gain if self.feedback == "negative" else self.gain

    def label(self) -> str:
        """A short description for reports."""
        extra = {"velocity": "", "velocity_loop": f", f_v = {self.bandwidth_hz:g} Hz",
                 "acceleration": f", k = {self.acceleration_gain:.4g} 1/s"}[self.actuator]
        return (f"{self.actuator} actuator{extra}, {self.sensing} velocity, "
                f"{self.feedback} feedback, Kp = {self.gain:g} rad/m")


@dataclass(frozen=True)
class ClosedLoop:
    """The continuous closed loop after the move on the link's modal model.

    State X = [eta, eta'] (``"velocity"``) or [eta, eta', theta'] (the others), with eta
    the modal coordinates of :meth:`Link.modal_model`.

    Attributes
    ----------
    A : ndarray
        Closed-loop state matrix, 1/s.
    sensor_row, sensor_displacement_row, speed_row : ndarray
        Rows giving the absolute sensor signal (m/s^2), the sensor's elastic deflection
        (m) and the motor speed theta' (rad/s) from X.
    entry : ndarray, shape (s, 2m)
        Maps the open-loop modal state [eta, eta'] at t_m- to X at t_m+ (the velocity
        jump of an ideal velocity source).
    poles : ndarray
        Eigenvalues of A, 1/s.
    control : PControl
    model : LinearModel
        The modal model.
    """

    A: np.ndarray
    sensor_row: np.ndarray
    sensor_displacement_row: np.ndarray
    speed_row: np.ndarray
    entry: np.ndarray
    poles: np.ndarray
    control: PControl
    model: LinearModel

    @property
    def spectral_abscissa(self) -> float:
        """max Re(pole), 1/s."""
        return float(np.max(self.poles.real))

    @property
    def neutral(self) -> bool:
        """A pole at 0 (a free integrator: the motor speed can settle at a non-zero value)."""
        scale = max(1.0, float(np.max(np.abs(self.poles))))
        return bool(np.any(np.abs(self.poles) < 1e-10 * scale))

    @property
    def stable(self) -> bool:
        """Every pole except a neutral integrator in the open left half-plane."""
        scale = max(1.0, float(np.max(np.abs(self.poles))))
        moving = self.poles[np.abs(self.poles) >= 1e-10 * scale]
        return bool(moving.size == 0 or np.max(moving.real) < -1e-12 * scale)

    @property
    def worst_pole(self) -> complex:
        """The pole with the largest real part (ignoring a neutral one), 1/s."""
        scale = max(1.0, float(np.max(np.abs(self.poles))))
        moving = self.poles[np.abs(self.poles) >= 1e-10 * scale]
        return complex(moving[int(np.argmax(moving.real))]) if moving.size else 0j

    def response(self, states_at_move: np.ndarray, times: np.ndarray) -> dict:
        """Sensor signal, deflection and motor speed for t - t_m = ``times`` >= 0 (s).

        Parameters
        ----------
        states_at_move : ndarray, shape (2m,)
            Open-loop modal state [eta, eta'] at t_m.
        times : ndarray
            Times after t_m, s.

        Returns
        -------
        dict of ndarray
            ``sensor`` (m/s^2, absolute), ``deflection`` (m), ``speed`` (rad/s).
        """
        lam, vec = np.linalg.eig(self.A)
        eta = np.linalg.solve(vec, self.entry @ np.asarray(states_at_move, float))
        decay = np.exp(np.outer(np.asarray(times, float), lam)) * eta
        return {key: np.real(decay @ (row @ vec)) for key, row in (
            ("sensor", self.sensor_row), ("deflection", self.sensor_displacement_row),
            ("speed", self.speed_row))}

    def final_motion(self, states_at_move: np.ndarray) -> tuple[float, float]:
        """(angle change theta(inf) - theta(t_m) in rad, final motor speed in rad/s).

        With a neutral pole the speed settles at a non-zero value and the angle grows
        without bound (reported as inf with the sign of the speed).
        """
        lam, vec = np.linalg.eig(self.A)
        eta = np.linalg.solve(vec, self.entry @ np.asarray(states_at_move, float))
        weights = (self.speed_row @ vec) * eta
        scale = max(1.0, float(np.max(np.abs(lam))))
        zero = np.abs(lam) < 1e-10 * scale
        speed = float(np.real(np.sum(weights[zero])))
        if not self.stable:
            return math.nan, math.nan
        if abs(speed) > 1e-15:
            return math.copysign(math.inf, speed), speed
        return float(np.real(np.sum(-weights[~zero] / lam[~zero]))), 0.0


def _vectors(link: Link, modes: int) -> tuple[LinearModel, np.ndarray, np.ndarray, np.ndarray]:
    model, shapes = link.modal_basis(modes)
    rigid = -model.B2[:, model.input_index("theta")]  # M = I: q'' = ... - r theta''
    average = link.bending_only().average_weights() @ shapes
    sensor = model.output_matrix[model.output_index("sensor")]
    return model, rigid, average, sensor


def closed_loop(link: Link, control: PControl, modes: int = 20) -> ClosedLoop:
    """The continuous closed loop of ``control`` on ``link`` (see the module notes).

    Parameters
    ----------
    link : Link
    control : PControl
    modes : int
        Bending modes kept.

    Returns
    -------
    ClosedLoop
    """
    if not isinstance(control, PControl):
        raise ResvibError(f"control = {control!r}: must be a PControl")
    model, r, w, c = _vectors(link, modes)
    m = model.n_dof
    omega2, damping = np.diag(model.K), np.diag(model.C)
    x_s = link.sensor_position
    xbar = float(w @ r)  # mean radius seen by the truncated basis
    sigma = 1.0 if control.sensing == "absolute" else 0.0
    g = control.signed_gain  # u = g s
    eye = np.eye(m)
    free = np.hstack([-np.diag(omega2), -np.diag(damping)])  # q'' without the joint term
    if control.actuator == "velocity":
        # theta' = g (w^T q' + sigma xbar theta')  =>  theta' = kappa w^T q'
        denominator = 1.0 - g * sigma * xbar
        if abs(denominator) < 1e-12:
            raise ResvibError(f"gain = {control.gain}: 1 + Kp x-bar = 0, singular loop")
        kappa = g / denominator
        # q'' = free - r theta'',  theta'' = kappa w^T q''  =>  (I + kappa r w^T) q'' = free
        lhs = eye + kappa * np.outer(r, w)
        if abs(1.0 + kappa * (w @ r)) < 1e-12:
            raise ResvibError(f"gain = {control.gain}: the effective mass I + kappa r w^T "
                              "is singular")
        accel = np.linalg.solve(lhs, free)  # q'' = accel @ X
        a = np.zeros((2 * m, 2 * m))
        a[:m, m:] = eye
        a[m:] = accel
        theta_dd = kappa * (w @ accel)
        sensor_row = c @ accel + x_s * theta_dd
        speed_row = np.concatenate([np.zeros(m), kappa * w])
        # switch-on jump: theta'+ = kappa w^T q'+,  q'+ = q'- - r theta'+
        jump = kappa / (1.0 + kappa * (w @ r))
        entry = np.eye(2 * m)
        entry[m:, m:] -= jump * np.outer(r, w)
        displacement_row = np.concatenate([c, np.zeros(m)])
    else:
        if control.actuator == "acceleration":
            alpha, beta = control.acceleration_gain, 0.0
        else:
            alpha = beta = 2.0 * math.pi * control.bandwidth_hz
        # theta'' = alpha g (w^T q' + sigma xbar theta') - beta theta'
        theta_dd = np.concatenate([np.zeros(m), alpha * g * w,
                                   [alpha * g * sigma * xbar - beta]])
        a = np.zeros((2 * m + 1, 2 * m + 1))
        a[:m, m:2 * m] = eye
        a[m:2 * m, :2 * m] = free
        a[m:2 * m] -= np.outer(r, theta_dd)
        a[2 * m] = theta_dd
        sensor_row = c @ a[m:2 * m] + x_s * theta_dd
        speed_row = np.zeros(2 * m + 1)
        speed_row[-1] = 1.0
        entry = np.zeros((2 * m + 1, 2 * m))
        entry[:2 * m] = np.eye(2 * m)
        displacement_row = np.concatenate([c, np.zeros(m + 1)])
    poles = np.linalg.eigvals(a)
    return ClosedLoop(a, sensor_row, displacement_row, speed_row, entry, poles, control, model)


@dataclass(frozen=True)
class ControlledMove:
    """A move with the P controller switched on at t_m.

    Attributes
    ----------
    move : LinkMove
        The open-loop move (control off): its RMS values are the "Control-OFF" column.
    control : PControl
    rms_on : float
        Window RMS of the absolute sensor signal with the controller on, m/s^2 (inf for
        an unstable loop).
    reduction : float
        100 (1 - rms_on/rms_off), %.
    stable : bool
        The continuous loop is stable (a neutral motor-speed integrator allowed).
    spectral_abscissa : float
        max Re of the closed-loop poles, 1/s.
    angle_change : float
        theta(inf) - theta(t_m), rad: the positioning error the controller leaves (inf if
        the motor keeps turning).
    final_speed : float
        Motor speed theta'(inf), rad/s (non-zero only for a neutral loop).
    """

    move: LinkMove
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
        """JSON-ready summary (the ``resvib control --json`` schema)."""
        def finite(value):
            return value if math.isfinite(value) else None

        return {
            "profile": self.move.to_dict(), "control": self.control.label(),
            "gain": self.control.gain, "rms_off": self.rms_off,
            "rms_on": finite(self.rms_on), "reduction": finite(self.reduction),
            "stable": self.stable, "spectral_abscissa": self.spectral_abscissa,
            "angle_change_deg": finite(math.degrees(self.angle_change))
            if math.isfinite(self.angle_change) else None,
            "final_speed": finite(self.final_speed),
        }


def _open_loop_states(link: Link, moves: Sequence[LinkMove], modes: int) -> np.ndarray:
    """Modal state [eta, eta'] at t_m of every move, shape (B, 2m)."""
    from .motion import trapezoidal_batch
    from .solvers.modal import ModalSolver

    model = link.modal_model(modes)
    batch = trapezoidal_batch([mv.profile.distance for mv in moves],
                              [mv.profile.t_acc for mv in moves],
                              [mv.profile.t_con for mv in moves],
                              [mv.profile.t_dec for mv in moves])
    return ModalSolver(model, "theta").motion_end_state(batch)


def controlled_moves(link: Link, angle_deg: float, notations: Sequence[str],
                     controls: Sequence[PControl], timing_frequency: float | None = None,
                     t_res: float = 4.0, modes: int = 20) -> list[list[ControlledMove]]:
    """Every move of ``notations`` under every controller of ``controls``.

    Parameters
    ----------
    link : Link
    angle_deg : float
        theta_m, degrees.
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
    moves = move_cases(link, angle_deg, notations, timing_frequency, t_res, modes)
    states = _open_loop_states(link, moves, modes)
    out: list[list[ControlledMove]] = [[] for _ in moves]
    for control in controls:
        loop = closed_loop(link, control, modes)
        entry = states @ loop.entry.T
        energy = window_energy(loop.A, entry, loop.sensor_row[None, :], t_res)[0]
        rms_on = np.sqrt(energy / t_res)
        for i, mv in enumerate(moves):
            if loop.stable:
                angle, speed = loop.final_motion(states[i])
                value = float(rms_on[i])
            else:
                angle = speed = math.nan
                value = math.inf
            out[i].append(ControlledMove(
                mv, control, value, float(reduction(value, mv.rms_acceleration))
                if math.isfinite(value) else -math.inf, loop.stable,
                loop.spectral_abscissa, angle, speed))
    return out


def controlled_history(link: Link, move_result: LinkMove, control: PControl,
                       dt: float = 1e-3, modes: int = 20) -> dict:
    """Time history of a move with the controller switched on at t_m (exact, modal model).

    Parameters
    ----------
    link : Link
    move_result : LinkMove
        The move (from :func:`resvib.systems.link.move`).
    control : PControl
    dt : float
        Output step, s; the run covers [0, t_m + t_res].
    modes : int
        Bending modes kept.

    Returns
    -------
    dict of ndarray
        ``time`` (s), ``sensor`` (absolute sensor signal, m/s^2; before t_m the open-loop
        move), ``speed`` (motor speed theta', rad/s), ``deflection`` (sensor, m).
    """
    from .systems.link import sensor_acceleration

    dt = check_positive("dt", dt)
    profile = move_result.profile
    model = link.modal_model(modes)
    steps = max(1, int(round(profile.t_move / dt)))
    t_move = profile.t_move
    grid = np.linspace(0.0, t_move, steps + 1)
    before = exact_states(model, profile, grid)
    sensor_before = sensor_acceleration(link, before, profile)
    state = np.concatenate([before.q[-1], before.qd[-1]])
    after = np.arange(1, int(round(move_result.t_res / dt)) + 1) * dt
    loop = closed_loop(link, control, modes)
    out = loop.response(state, after)
    return {
        "time": np.concatenate([grid, t_move + after]),
        "sensor": np.concatenate([sensor_before, out["sensor"]]),
        "speed": np.concatenate([profile.velocity(grid), out["speed"]]),
        "deflection": np.concatenate([before.output("sensor"), out["deflection"]]),
    }


def exact_states(model: LinearModel, profile, times: np.ndarray):
    """Exact response of a (modal) link model to the joint angle ``profile`` at ``times``."""
    from .solvers import exact

    return exact(model, {"theta": profile}, np.asarray(times, dtype=float))


def gain_sweep(link: Link, angle_deg: float, notation: str, gains: Sequence[float],
               template: PControl | None = None, timing_frequency: float | None = None,
               t_res: float = 4.0, modes: int = 20) -> list[ControlledMove]:
    """RMS versus Kp for one move (Figures 2.32-2.33): one ControlledMove per gain.

    ``template`` fixes the actuator, sensing and sign (default: the physical
    velocity-source model with absolute sensing and negative feedback).
    """
    template = PControl(0.0) if template is None else template
    controls = [PControl(float(g), template.actuator, template.sensing, template.feedback,
                         template.bandwidth_hz, template.acceleration_gain) for g in gains]
    return controlled_moves(link, angle_deg, [notation], controls, timing_frequency, t_res,
                            modes)[0]


def stability(link: Link, control: PControl, modes: int = 20) -> dict:
    """Continuous closed-loop stability of ``control``: abscissa, worst pole and its frequency.

    Returns
    -------
    dict
        ``stable`` (bool), ``neutral`` (a free motor-speed integrator), ``spectral_abscissa``
        (1/s), ``worst_pole`` ([re, im], 1/s), ``worst_frequency_hz``.
    """
    loop = closed_loop(link, control, modes)
    worst = loop.worst_pole
    return {"stable": loop.stable, "neutral": loop.neutral,
            "spectral_abscissa": loop.spectral_abscissa,
            "worst_pole": [worst.real, worst.imag],
            "worst_frequency_hz": abs(worst.imag) / (2 * math.pi)}


def fit_acceleration_gain(link: Link, angle_deg: float, cases: Sequence[tuple[str, float, float]],
                          sensing: str = "relative", feedback: str = "positive",
                          bounds: tuple[float, float] = (1e-3, 10.0),
                          timing_frequency: float | None = None, t_res: float = 4.0,
                          modes: int = 20) -> tuple[float, float]:
    """Fit k of the ``"acceleration"`` reading to published reductions (least squares).

    Parameters
    ----------
    link : Link
    angle_deg : float
        theta_m, degrees.
    cases : sequence of (notation, Kp, published reduction %)
    sensing, feedback : str
        Of the reading (default: relative velocity, the sign that damps).
    bounds : (float, float)
        Search interval of k, 1/s.

    Returns
    -------
    (k, rms_error)
        The fitted k (1/s) and the RMS deviation of the reductions, percentage points.
        A fitted number, not a derived one.
    """
    notations = sorted({c[0] for c in cases})
    index = {text: i for i, text in enumerate(notations)}
    moves = move_cases(link, angle_deg, notations, timing_frequency, t_res, modes)
    states = _open_loop_states(link, moves, modes)
    baseline = np.array([mv.rms_acceleration for mv in moves])

    def error(log_k: float) -> float:
        k = float(np.exp(log_k))
        total = 0.0
        for text, kp, published in cases:
            loop = closed_loop(link, PControl(kp, "acceleration", sensing, feedback,
                                              acceleration_gain=k), modes)
            i = index[text]
            energy = window_energy(loop.A, (loop.entry @ states[i])[None, :],
                                   loop.sensor_row[None, :], t_res)[0, 0]
            value = math.sqrt(energy / t_res) if loop.stable else math.inf
            red = 100.0 * (1.0 - value / baseline[i])
            total += (red - published) ** 2 if math.isfinite(red) else 1e6
        return total

    lo, hi = np.log(bounds[0]), np.log(bounds[1])
    grid = np.linspace(lo, hi, 25)
    values = [error(v) for v in grid]
    best = int(np.argmin(values))
    a, b = grid[max(best - 1, 0)], grid[min(best + 1, grid.size - 1)]
    # xatol 1e-10 in log k: k is then fixed to round-off, so the cells computed with it
    # do not move when the objective changes by round-off (at 1e-6 they moved by 1e-7)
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
    spectral_radius : float
        Of the Newmark + controller one-step map (< 1: the scheme is stable).
    continuous_stable : bool
        The continuous loop of the same PID law (:func:`resvib.feedback.stability`).
    gains : tuple of float
        The (Kp, Ki, Kd) of the equivalent PID law on the average displacement.
    """

    time: np.ndarray
    sensor: np.ndarray
    rms: float
    spectral_radius: float
    continuous_stable: bool
    gains: tuple[float, float, float]


def _thesis_gains(control: PControl) -> tuple[float, float, float]:
    if control.sensing != "relative" or control.actuator == "velocity_loop":
        raise ResvibError(f"control = {control.label()}: the thesis scheme takes relative "
                          "sensing with a 'velocity' or 'acceleration' actuator")
    g = -control.signed_gain  # resvib.feedback: z = Kp (r - s)
    if control.actuator == "velocity":
        return (g, 0.0, 0.0)
    return (0.0, g * control.acceleration_gain, 0.0)


def thesis_scheme_stability(link: Link, control: PControl, dt: float = 5e-3,
                            gamma: float = 0.005, modes: int = 20):
    """Stability of the loop as the thesis ran it (:func:`resvib.feedback.stability`).

    Returns the :class:`resvib.feedback.StabilityReport` of the equivalent PID law on the
    average displacement (see :func:`thesis_scheme`) at step ``dt`` (s) with Newmark's
    ``gamma``: its ``spectral_radius`` (> 1: the scheme diverges) and continuous poles.
    """
    from .feedback import stability as pid_stability

    gains = _thesis_gains(control)
    model, _, w, _ = _vectors(link, modes)
    return pid_stability(model, gains, sensor=w, actuator="theta", dt=dt, gamma=gamma)


def thesis_scheme(link: Link, control: PControl, move_result: LinkMove, dt: float = 5e-3,
                  gamma: float = 0.005, modes: int = 20) -> ThesisSchemeResult:
    """Run the P loop as the thesis did (Newmark, dt, gamma) from the state at t_m.

    Only models that are a PID law on the average displacement are possible (relative
    sensing; ``"velocity"`` -> P with Kp, ``"acceleration"`` -> I with Ki = k Kp); the
    loop is :func:`resvib.feedback.pid_newmark` on the modal model with the actuator
    ``theta`` acting through B2 (z'' by backward differences), and its stability is
    :func:`thesis_scheme_stability` at the same step. A diverging run gives inf RMS.

    Parameters
    ----------
    link : Link
    control : PControl
    move_result : LinkMove
        The open-loop move (its state at t_m starts the loop).
    dt : float
        Step, s (thesis: 5 ms).
    gamma : float
        Newmark amplitude decay factor (thesis: 0.005).
    modes : int
        Bending modes kept.
    """
    from .feedback import pid_newmark
    from .metrics import window_rms

    gains = _thesis_gains(control)
    model, _, w, c = _vectors(link, modes)
    state = _open_loop_states(link, [move_result], modes)[0]
    m = model.n_dof
    reference = float(w @ state[:m])  # e(t_m) = 0: the controller starts from rest
    t_res = move_result.t_res
    with np.errstate(over="ignore", invalid="ignore"):
        run = pid_newmark(model, gains, t_end=t_res, dt=dt,
                          reference=lambda t: np.full_like(t, reference), sensor=w,
                          actuator="theta", gamma=gamma, initial_state=state,
                          input_derivatives=True)
        z = run.actuator
        theta_dd = np.zeros_like(z)
        theta_dd[2:] = (z[2:] - 2 * z[1:-1] + z[:-2]) / dt**2
        theta_dd[1] = (z[1] - 2 * z[0]) / dt**2
        sensor = run.qdd @ c + link.sensor_position * theta_dd
        finite = bool(np.all(np.isfinite(sensor))) and float(np.max(np.abs(sensor))) < 1e100
        rms = window_rms(run.time, sensor, 0.0, t_res) if finite else math.inf
    report = thesis_scheme_stability(link, control, dt, gamma, modes)
    return ThesisSchemeResult(run.time, sensor, rms, float(report.spectral_radius),
                              bool(report.continuous_stable), gains)
