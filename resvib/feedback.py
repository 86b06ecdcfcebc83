"""Active control: PID inside the Newmark time stepping, the analytic closed loop,
stability, optimal PID gains and an LQR benchmark (thesis 2.4).

The loop (thesis Figure 2.13) closes around any :class:`~resvib.model.LinearModel`:
an *actuator* input (for the chain: the base displacement ``z``, m), a *sensor* that is
a weighted sum of the coordinates (``"average"``, ``"last"``, weights, or an output
name) and an *output* to judge (default: the model's last output, x4 for the chain).
The PID law is

    z = Kp e + Ki int(e) dt + Kd de/dt,   e = r - s,   s = sum_i w_i q_i,

with Kp (m/m), Ki (1/s) and Kd (s) for a displacement actuator and sensor.

``pid_newmark``
    Newmark's method (eq. 2.36-2.38, eq. 2.37 corrected) with the controller inside
    the step, as the thesis runs it: the error e_m = r(t_m) - s_n uses the sensor at
    the previous step, z_m = Kp e_m + Ki sum_j e_j dt + Kd (e_m - e_{m-1})/dt drives the
    load u_m = B0 z_m (+ B1 z'_m + B2 z''_m by backward differences) of the step n -> m.
    The effective stiffness is factored once. The scheme is linear, so one step is a
    linear map x_m = Phi x_n + Gamma r_m on an augmented state; :func:`newmark_pid_map`
    builds it from the step itself and its spectral radius is the stability of what
    really runs.
``closed_loop_statespace`` / ``analytic_step``
    The continuous closed loop (eq. 2.42, physically consistent: the actuator acts
    through all its input matrices in the loop too) as a python-control state space;
    for chains the step response comes from ``Chain.closed_loop`` (SymPy-generated).
``resvib.metrics.step_metrics``
    Step-response figures (python-control ``step_info`` names and conventions, or the
    thesis conventions that reproduce Tables 2.4-2.5) live in :mod:`resvib.metrics`.
``tune_pid`` / ``lqr_benchmark`` / ``compare_controllers``
    Optimal PID gains by CasADi/IPOPT on the closed-loop model (multi-start), and LQR
    state feedback with integral action as the benchmark.

Examples
--------
>>> from resvib.systems.chain import Chain
>>> chain = Chain([1, 1, 1, 1], [1.5, 1.2, 0.8, 0.8], [600, 400, 200, 200])
>>> summary = step_summary(chain, (0.5, 3.0, 0.2), "average", t_end=20.0)
>>> summary["stable"], round(summary["SettlingTime"], 2)
(True, 1.63)
"""

from __future__ import annotations

import math
import time as _time
from collections.abc import Sequence
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from .errors import ResvibError, check_finite, check_nonnegative, check_positive
from .metrics import (
    StepMetrics,
    itae,
    settling_time,
    step_metrics,
)
from .model import LinearModel
from .motion import step_pulse
from .response import Response
from .signals import PiecewisePolynomial, time_grid
from .solvers.stepping import factor_spd, newmark_coefficients, newmark_update
from .systems.chain import Chain, feedback_weights

__all__ = [
    "AnalyticStep",
    "LQRResult",
    "LoopResponse",
    "StabilityReport",
    "TuneResult",
    "analytic_step",
    "closed_loop_poles",
    "closed_loop_statespace",
    "closed_loop_transfer",
    "compare_controllers",
    "default_dt",
    "lqr_benchmark",
    "newmark_pid_map",
    "pid_newmark",
    "sensor_weights",
    "stability",
    "step_reference",
    "step_summary",
    "tune_pid",
    "tune_summary",
]

#: Number of Newmark steps of the unit-area velocity pulse that stands for a unit step.
PULSE_STEPS = 4

_DERIVATIVES = ("error", "measurement")


# ====================================================================== helpers
def _gains(gains) -> tuple[float, float, float]:
    """(Kp, Ki, Kd) as floats, or raise naming the parameter."""
    if isinstance(gains, (str, bytes)) or not isinstance(gains, (Sequence, np.ndarray)):
        raise ResvibError(f"gains = {gains!r}: must be three numbers (Kp, Ki, Kd)")
    if len(gains) != 3:
        raise ResvibError(f"gains = {list(gains)!r}: must be three numbers (Kp, Ki, Kd)")
    return tuple(check_finite(n, g) for n, g in zip(("Kp", "Ki", "Kd"), gains, strict=True))


def _resolve(model_or_chain) -> tuple[LinearModel, Chain | None]:
    """The LinearModel to simulate, and the Chain if one was given."""
    if isinstance(model_or_chain, Chain):
        return model_or_chain.linear_model(), model_or_chain
    if isinstance(model_or_chain, LinearModel):
        return model_or_chain, None
    raise ResvibError(
        f"model = {type(model_or_chain).__name__}: must be a LinearModel or a Chain"
    )


def _check_derivative(derivative: str) -> str:
    if derivative not in _DERIVATIVES:
        raise ResvibError(
            f"derivative = {derivative!r}: must be 'error' (D on e = r - s, the thesis) or "
            "'measurement' (D on -s, no derivative kick)"
        )
    return derivative


def sensor_weights(model: LinearModel, sensor: str | Sequence[float] = "average") -> np.ndarray:
    """Weights w of the sensed signal s = sum_i w_i q_i.

    Parameters
    ----------
    model : LinearModel
        The plant.
    sensor : str or sequence of float
        ``"average"`` (1/n each, thesis Figure 2.13), ``"last"`` (the last coordinate),
        the name of one of the model's outputs (its output row), n weights, or n
        comma-separated numbers.

    Returns
    -------
    ndarray, shape (n,)
        Dimensionless weights.

    Raises
    ------
    ResvibError
        For an unknown name or a wrong number of weights.
    """
    if isinstance(sensor, str) and sensor in model.output_names:
        return np.array(model.output_matrix[model.output_index(sensor)], dtype=float)
    weights = np.array(feedback_weights(sensor, model.n_dof), dtype=float)
    if not np.any(weights):
        raise ResvibError(f"sensor = {sensor!r}: the weights must not all be zero")
    return weights


def _output_row(model: LinearModel, output: str | None) -> tuple[np.ndarray, str]:
    """The output row (weights on q) and its name; default the last output."""
    if output is None:
        index = len(model.output_names) - 1
    else:
        index = model.output_index(output)
    return np.array(model.output_matrix[index], dtype=float), model.output_names[index]


def _actuator(model: LinearModel, actuator: str | None) -> int:
    if actuator is None:
        if model.n_inputs != 1:
            raise ResvibError(
                f"actuator = None: the model has {model.n_inputs} inputs "
                f"{list(model.input_names)}; name the one the controller drives"
            )
        return 0
    return model.input_index(actuator)


def _without_input_derivatives(model: LinearModel, column: int) -> LinearModel:
    """A copy of the model in which input ``column`` acts through B0 only (thesis u)."""
    b1, b2 = np.array(model.B1), np.array(model.B2)
    b1[:, column] = 0.0
    b2[:, column] = 0.0
    return LinearModel(
        model.M, model.C, model.K, model.B0, b1, b2, model.input_names, model.output_matrix,
        model.output_names, model.coordinate_names, model.name,
    )


def default_dt(model: LinearModel) -> float:
    """Default Newmark step: min(1 ms, 1/(20 f_max)) with f_max the highest f_n, s."""
    f_max = float(np.max(model.modes().natural_frequencies_hz))
    return 1e-3 if f_max <= 0 else min(1e-3, 1.0 / (20.0 * f_max))


def step_reference(dt: float, steps: int = PULSE_STEPS, start: float = 0.0):
    """Unit step approximated by a unit-area trapezoidal velocity pulse (Figure 2.14).

    Parameters
    ----------
    dt : float
        Time step, s; the pulse lasts ``steps * dt``.
    steps : int
        Pulse length in steps (>= 1); ramps of a quarter of it each.
    start : float
        Start of the pulse, s.

    Returns
    -------
    TrapezoidalProfile
        Position 0 -> 1 (dimensionless, or m for a displacement reference).
    """
    dt = check_positive("dt", dt)
    if isinstance(steps, bool) or not isinstance(steps, (int, np.integer)) or steps < 1:
        raise ResvibError(f"steps = {steps!r}: must be an integer >= 1")
    return step_pulse(steps * dt, start=start, ramp_fraction=0.25 if steps > 1 else 0.5)


def _sample_reference(reference, times: np.ndarray, dt: float, pulse_steps: int) -> np.ndarray:
    """Reference samples r(t_k) on the grid."""
    if reference is None:
        return step_reference(dt, pulse_steps, start=float(times[0])).position(times)
    if isinstance(reference, (int, float, np.floating)) and not isinstance(reference, bool):
        amplitude = check_finite("reference", reference)
        return amplitude * step_reference(dt, pulse_steps, start=float(times[0])).position(times)
    if isinstance(reference, PiecewisePolynomial):
        return np.asarray(reference(times), dtype=float)
    if hasattr(reference, "position"):
        return np.asarray(reference.position(times), dtype=float)
    if callable(reference):
        values = np.asarray(reference(times), dtype=float)
    else:
        values = np.asarray(reference, dtype=float)
    if values.shape != times.shape or not np.all(np.isfinite(values)):
        raise ResvibError(
            f"reference: must give {times.size} finite samples on the time grid, got shape "
            f"{values.shape}"
        )
    return values


# ============================================================ Newmark with PID
@dataclass(frozen=True, eq=False)
class LoopResponse(Response):
    """Closed-loop time response: a :class:`~resvib.simulate.Response` plus the loop.

    Attributes
    ----------
    reference, error, actuator, sensor : ndarray, shape (N,)
        r(t_k), e_k = r_k - s_{k-1}, the actuator signal z_k (m for the chain's base)
        and s_k, at the sample times. ``inputs[:, actuator_index]`` is ``actuator``.
    gains : tuple of float
        (Kp, Ki, Kd).
    dt : float
        Time step, s.
    """

    reference: np.ndarray = field(default=None, repr=False)
    error: np.ndarray = field(default=None, repr=False)
    actuator: np.ndarray = field(default=None, repr=False)
    sensor: np.ndarray = field(default=None, repr=False)
    gains: tuple[float, float, float] = (0.0, 0.0, 0.0)
    dt: float = 0.0


class _NewmarkPID:
    """The Newmark step with the PID inside, literal (eq. 2.36-2.38, Figure 2.13).

    State layout x_n = [q_n, q'_n, q''_n, S_n, d_n, z_n, z_{n-1}] with S the error
    sum times dt, d the previous error (D on error) or sensor value (D on measurement)
    and z the actuator history. ``step`` works on column stacks, so applying it to the
    identity gives the one-step matrices.
    """

    def __init__(self, model, column, weights, gains, dt, gamma, input_derivatives, derivative,
                 feedforward=0.0):
        self.model = model
        self.kff = feedforward
        self.n = model.n_dof
        self.w = np.asarray(weights, dtype=float)
        self.kp, self.ki, self.kd = gains
        self.dt = dt
        self.derivative = derivative
        self.a = newmark_coefficients(dt, gamma)
        a0, a1 = self.a[0], self.a[1]
        self.b0 = np.array(model.B0[:, column])
        self.b1 = np.array(model.B1[:, column]) if input_derivatives else np.zeros(self.n)
        self.b2 = np.array(model.B2[:, column]) if input_derivatives else np.zeros(self.n)
        self.solve = factor_spd(a0 * model.M + a1 * model.C + model.K)
        n = self.n
        self.iS, self.id, self.iz, self.iz2 = 3 * n, 3 * n + 1, 3 * n + 2, 3 * n + 3
        self.size = 3 * n + 4

    def initial(self, q0, qd0, r0: float) -> np.ndarray:
        x = np.zeros(self.size)
        x[: self.n], x[self.n: 2 * self.n] = q0, qd0
        x[2 * self.n: 3 * self.n] = np.linalg.solve(
            self.model.M, -self.model.C @ qd0 - self.model.K @ q0
        )
        s0 = self.w @ q0
        x[self.id] = (r0 - s0) if self.derivative == "error" else s0
        return x

    def control(self, x: np.ndarray, r_next) -> tuple:
        """(e_m, S_m, d_m, z_m) from the state at step n and r(t_m)."""
        n = self.n
        s_n = self.w @ x[:n]
        e = r_next - s_n
        integral = x[self.iS] + e * self.dt
        if self.derivative == "error":
            d_new = e
            rate = (e - x[self.id]) / self.dt
        else:
            d_new = s_n
            rate = -(s_n - x[self.id]) / self.dt
        z = self.kp * e + self.ki * integral + self.kd * rate + self.kff * r_next
        return e, integral, d_new, z

    def step(self, x: np.ndarray, r_next) -> np.ndarray:
        """x_{n+1} from x_n and r(t_{n+1}); x may be (size,) or (size, k)."""
        n = self.n
        q, qd, qdd = x[:n], x[n: 2 * n], x[2 * n: 3 * n]
        _, integral, d_new, z = self.control(x, r_next)
        z_prev, z_prev2 = x[self.iz], x[self.iz2]
        rate = (z - z_prev) / self.dt
        accel = (z - 2.0 * z_prev + z_prev2) / self.dt**2
        u = (np.multiply.outer(self.b0, z) + np.multiply.outer(self.b1, rate)
             + np.multiply.outer(self.b2, accel))
        q_next, qd_next, qdd_next = newmark_update(self.a, self.solve, self.model.M,
                                                   self.model.C, q, qd, qdd, u)

        def row(value):
            return np.reshape(value, (1,) + np.shape(value))

        return np.concatenate(
            [q_next, qd_next, qdd_next, row(integral), row(d_new), row(z), row(z_prev)]
        )

    def matrices(self) -> tuple[np.ndarray, np.ndarray]:
        """(Phi, Gamma) with x_{n+1} = Phi x_n + Gamma r_{n+1}, built from :meth:`step`."""
        phi = self.step(np.eye(self.size), np.zeros(self.size))
        gamma = self.step(np.zeros(self.size), 1.0)
        return phi, gamma

    def active_states(self) -> np.ndarray:
        """Indices of the states that take part in the loop dynamics.

        S is left out when Ki = 0 (it accumulates but feeds nothing back: an
        eigenvalue 1 of a mode that no output sees), d when Kd = 0, z_n when the
        actuator acts without derivatives, z_{n-1} unless B2 acts.
        """
        keep = list(range(3 * self.n))
        if self.ki != 0.0:
            keep.append(self.iS)
        if self.kd != 0.0:
            keep.append(self.id)
        if np.any(self.b1) or np.any(self.b2):
            keep.append(self.iz)
        if np.any(self.b2):
            keep.append(self.iz2)
        return np.array(keep)


def _scheme(model_or_chain, gains, sensor, actuator, dt, gamma, input_derivatives, derivative,
            feedforward=0.0):
    model, _ = _resolve(model_or_chain)
    gains = _gains(gains)
    column = _actuator(model, actuator)
    weights = sensor_weights(model, sensor)
    dt = default_dt(model) if dt is None else check_positive("dt", dt)
    gamma = check_nonnegative("gamma", gamma)
    return model, column, _NewmarkPID(
        model, column, weights, gains, dt, gamma, bool(input_derivatives),
        _check_derivative(derivative), check_finite("feedforward", feedforward),
    )


def newmark_pid_map(
    model_or_chain,
    gains: Sequence[float],
    *,
    sensor: str | Sequence[float] = "average",
    actuator: str | None = None,
    dt: float | None = None,
    gamma: float = 0.0,
    input_derivatives: bool = True,
    derivative: str = "error",
    feedforward: float = 0.0,
) -> tuple[np.ndarray, np.ndarray]:
    """The one-step map of the Newmark + PID scheme, x_{n+1} = Phi x_n + Gamma r_{n+1}.

    Parameters
    ----------
    model_or_chain : LinearModel or Chain
        The plant.
    gains : (Kp, Ki, Kd)
        PID gains (Kp dimensionless, Ki 1/s, Kd s for a displacement loop).
    sensor, actuator, dt, gamma, input_derivatives, derivative, feedforward
        As in :func:`pid_newmark`.

    Returns
    -------
    Phi : ndarray, shape (3n + 4, 3n + 4)
    Gamma : ndarray, shape (3n + 4,)
        On the state [q, q', q'', S, d, z_n, z_{n-1}] (see :func:`pid_newmark`).
    """
    _, _, scheme = _scheme(model_or_chain, gains, sensor, actuator, dt, gamma,
                           input_derivatives, derivative, feedforward)
    return scheme.matrices()


def pid_newmark(
    model_or_chain,
    gains: Sequence[float],
    *,
    t_end: float = 60.0,
    dt: float | None = None,
    reference=None,
    sensor: str | Sequence[float] = "average",
    actuator: str | None = None,
    gamma: float = 0.0,
    input_derivatives: bool = True,
    derivative: str = "error",
    pulse_steps: int = PULSE_STEPS,
    initial_state: Sequence[float] | None = None,
    feedforward: float = 0.0,
) -> LoopResponse:
    """Closed-loop response with the PID inside the Newmark stepping (Figure 2.13).

    Parameters
    ----------
    model_or_chain : LinearModel or Chain
        The plant (SI units); C = 0 is allowed (undamped).
    gains : (Kp, Ki, Kd)
        PID gains: z = Kp e + Ki sum(e) dt + Kd (e_m - e_{m-1})/dt; for a displacement
        actuator and sensor Kp is m/m, Ki 1/s and Kd s.
    t_end : float
        Simulated time, s (grid 0, dt, ..., t_end).
    dt : float, optional
        Time step, s; default :func:`default_dt` (1 ms for the thesis chain).
    reference : None, number, motion profile, PiecewisePolynomial, callable or array
        r(t). None: a unit step approximated by a unit-area trapezoidal velocity pulse
        ``pulse_steps`` steps long (Figure 2.14); a number: that step height.
    sensor : str or sequence of float
        See :func:`sensor_weights`; default ``"average"`` (mean of x1..x4).
    actuator : str, optional
        Name of the input the controller drives; default the only input (``z``).
    gamma : float
        Newmark amplitude decay factor >= 0 (eq. 2.38); 0 is average acceleration.
    input_derivatives : bool
        True (physical): the actuator acts through B0 z + B1 z' + B2 z'' with z', z''
        backward differences. False: u = B0 z only, as the thesis runs it
        (u = [k1 z, 0, 0, 0]; the chain's damper c1 then does not see z').
    derivative : {'error', 'measurement'}
        D on the error (thesis; a step gives a derivative kick) or on -s.
    pulse_steps : int
        Length of the default step pulse, steps.
    initial_state : array_like, shape (2n,), optional
        [q, q'] at t = 0; default rest.
    feedforward : float
        Reference feedforward: z_m gains a term feedforward * r(t_m). With gains 0
        and feedforward 1 the actuator follows the reference (control off, the
        thesis' uncontrolled rows) on the same grid and load as the closed loop.

    Returns
    -------
    LoopResponse
        ``method = "newmark-pid"``; ``inputs`` holds z in the actuator column.

    Raises
    ------
    ResvibError
        For bad gains, names, steps or reference samples.

    Notes
    -----
    The error at step m uses the sensor at the previous step n = m - 1, so the loop
    has a one-step delay; its stability is the spectral radius of
    :func:`newmark_pid_map`, reported by :func:`stability`. For small models the run
    uses that map (the same arithmetic, matrix by matrix); for n > 60 the literal
    step with the factored effective stiffness.
    """
    model, column, scheme = _scheme(model_or_chain, gains, sensor, actuator, dt, gamma,
                                    input_derivatives, derivative, feedforward)
    if isinstance(pulse_steps, bool) or not isinstance(pulse_steps, (int, np.integer)) \
            or pulse_steps < 1:
        raise ResvibError(f"pulse_steps = {pulse_steps!r}: must be an integer >= 1")
    t_end = check_positive("t_end", t_end)
    times = time_grid(t_end, scheme.dt)
    r = _sample_reference(reference, times, scheme.dt, int(pulse_steps))
    n = model.n_dof
    if initial_state is None:
        q0, qd0 = np.zeros(n), np.zeros(n)
    else:
        x0 = np.asarray(initial_state, dtype=float).reshape(-1)
        if x0.shape != (2 * n,) or not np.all(np.isfinite(x0)):
            raise ResvibError(f"initial_state: must be {2 * n} finite numbers [q, q']")
        q0, qd0 = x0[:n], x0[n:]
    states = np.empty((times.size, scheme.size))
    states[0] = scheme.initial(q0, qd0, float(r[0]))
    if n <= 60:
        phi, gam = scheme.matrices()
        x = states[0]
        for k in range(1, times.size):
            x = phi @ x + gam * r[k]
            states[k] = x
    else:
        x = states[0]
        for k in range(1, times.size):
            x = scheme.step(x, r[k])
            states[k] = x
    q, qd, qdd = states[:, :n], states[:, n: 2 * n], states[:, 2 * n: 3 * n]
    z = states[:, scheme.iz]
    s = q @ scheme.w
    e = np.empty_like(r)
    e[0] = r[0] - s[0]
    e[1:] = r[1:] - s[:-1]
    inputs = np.zeros((times.size, model.n_inputs))
    inputs[:, column] = z
    return LoopResponse(
        times, q, qd, qdd, inputs, model, "newmark-pid", reference=r, error=e, actuator=z,
        sensor=s, gains=(scheme.kp, scheme.ki, scheme.kd), dt=scheme.dt,
    )


# ========================================================= continuous closed loop
@dataclass(frozen=True)
class _LoopParts:
    """Plant pieces of the loop on the proper realisation x = [p, r] of the model."""

    A: np.ndarray
    b: np.ndarray
    Cs: np.ndarray
    ds: float
    Cv: np.ndarray
    dv: float
    dd: float  # sensor feedthrough of z' (W E2): must be 0 for a D term
    Co: np.ndarray
    do: float


def _loop_parts(model: LinearModel, column: int, weights: np.ndarray, out_row: np.ndarray):
    n = model.n_dof
    a, b, _, _ = model.state_space_matrices()
    e2 = np.linalg.solve(model.M, model.B2[:, column])
    e1 = np.linalg.solve(model.M, model.B1[:, column] - model.C @ e2)
    zeros = np.zeros(n)
    return _LoopParts(
        A=a, b=b[:, column],
        Cs=np.concatenate([weights, zeros]), ds=float(weights @ e2),
        Cv=np.concatenate([zeros, weights]), dv=float(weights @ e1), dd=float(weights @ e2),
        Co=np.concatenate([out_row, zeros]), do=float(out_row @ e2),
    )


def _closed_loop_expressions(parts: _LoopParts, kp, ki, kd, integral: bool, derivative: str):
    """Closed-loop (A, B, C, D, Lz, lz, impulse) in the gains (numbers or CasADi SX).

    With X = [x, xi] (xi = int e dt, only if ``integral``) and the state shift
    X~ = X - G r that absorbs the derivative kick (G r' term), the realisation is
    X~' = A X~ + B r, [y; z_regular] = [C; Lz] X~ + [D; lz] r; ``impulse`` is the
    weight of the Dirac impulse r'(t) in z (kappa Kd for D on the error).
    """
    sx = any(isinstance(v, (ca.SX, ca.MX)) for v in (kp, ki, kd))
    if parts.dd != 0.0 and (sx or kd != 0.0):
        raise ResvibError(
            "gains: Kd != 0 with a sensor that sees the actuator's B2 directly makes the "
            "loop improper; use Kd = 0 or another sensor"
        )
    loop_gain = 1.0 + kp * parts.ds + kd * parts.dv
    if not sx and abs(loop_gain) < 1e-12:
        raise ResvibError(
            f"gains = ({kp}, {ki}, {kd}): 1 + Kp W E2 + Kd W E1 = 0, the algebraic loop "
            "through the actuator's direct terms is singular"
        )
    kappa = 1.0 / loop_gain
    A, b, Cs, Cv, Co = parts.A, parts.b, parts.Cs, parts.Cv, parts.Co
    if sx:
        A, b, Cs, Cv, Co = (ca.DM(v) for v in (A, b.reshape(-1, 1), Cs.reshape(1, -1),
                                                Cv.reshape(1, -1), Co.reshape(1, -1)))
    else:
        b, Cs, Cv, Co = b.reshape(-1, 1), Cs.reshape(1, -1), Cv.reshape(1, -1), Co.reshape(1, -1)
    lx = -kappa * (kp * Cs + kd * Cv)  # z = lx x + lxi xi + lr r + lrd r'
    lxi = kappa * ki
    lr = kappa * kp
    lrd = kappa * kd if derivative == "error" else 0.0 * kd
    ds, do = parts.ds, parts.do
    if sx:
        horz, vert = ca.horzcat, ca.vertcat
    else:
        def horz(*blocks):
            return np.hstack([np.atleast_2d(x) for x in blocks])

        def vert(*blocks):
            return np.vstack([np.atleast_2d(x) for x in blocks])
    a_x = A + b @ lx
    if integral:
        a_cl = vert(horz(a_x, b * lxi), horz(-(Cs + ds * lx), -ds * lxi))
        b_cl = vert(b * lr, 1.0 - ds * lr)
        g_cl = vert(b * lrd, -ds * lrd)
        c_cl = horz(Co + do * lx, do * lxi)
        lz = horz(lx, lxi)
    else:
        a_cl, b_cl, g_cl = a_x, b * lr, b * lrd
        c_cl, lz = Co + do * lx, lx
    d_cl = do * lr
    if not sx and do != 0.0 and lrd != 0.0:
        raise ResvibError(
            "gains: Kd != 0 with an output that sees the actuator directly (B2) makes "
            "the step response contain an impulse; use derivative='measurement'"
        )
    b_t = a_cl @ g_cl + b_cl
    d_t = c_cl @ g_cl + d_cl
    lz_r = lz @ g_cl + lr
    return a_cl, b_t, c_cl, d_t, lz, lz_r, lrd


def _loop_setup(model_or_chain, sensor, actuator, output, input_derivatives):
    model, chain = _resolve(model_or_chain)
    column = _actuator(model, actuator)
    if not input_derivatives:
        model = _without_input_derivatives(model, column)
    weights = sensor_weights(model, sensor)
    out_row, out_name = _output_row(model, output)
    return model, chain, column, _loop_parts(model, column, weights, out_row), out_name


def closed_loop_statespace(
    model_or_chain,
    gains: Sequence[float],
    *,
    sensor: str | Sequence[float] = "average",
    actuator: str | None = None,
    output: str | None = None,
    derivative: str = "error",
    input_derivatives: bool = True,
):
    """The continuous PID closed loop as a python-control ``StateSpace``.

    Parameters
    ----------
    model_or_chain : LinearModel or Chain
        The plant.
    gains : (Kp, Ki, Kd)
        G1(s) = Kp + Ki/s + Kd s.
    sensor, actuator, output
        See :func:`pid_newmark`; ``output`` defaults to the model's last output.
    derivative : {'error', 'measurement'}
        D on the error (eq. 2.42, Chain.closed_loop) or on the measurement; the poles
        are the same, the zeros differ.
    input_derivatives : bool
        True: the actuator acts through all its input matrices, in the loop as well
        (physical eq. 2.42). False: through B0 only (the thesis' Newmark load).

    Returns
    -------
    control.StateSpace
        Input ``r``; outputs the chosen output and ``z`` (the actuator's regular part:
        with D on the error a step reference adds an impulse kappa Kd delta(t) to z,
        kappa = 1/(1 + Kd W M^-1 B1), which a state space cannot carry). States are the
        model's proper realisation, then ``xi`` = int e dt when Ki != 0, shifted by
        the derivative kick so that they start at rest for a step.
    """
    import control

    kp, ki, kd = _gains(gains)
    model, _, _, parts, out_name = _loop_setup(
        model_or_chain, sensor, actuator, output, input_derivatives
    )
    a, b, c, d, lz, lz_r, _ = _closed_loop_expressions(
        parts, kp, ki, kd, ki != 0.0, _check_derivative(derivative)
    )
    states = [f"p_{q}" for q in model.coordinate_names] + [
        f"r_{q}" for q in model.coordinate_names]
    if ki != 0.0:
        states.append("xi")
    return control.ss(
        a, b, np.vstack([c, lz]), np.vstack([np.atleast_2d(d), np.atleast_2d(lz_r)]),
        inputs=["r"], outputs=[out_name, "z"], states=states, name="closed_loop",
    )


def closed_loop_transfer(
    chain: Chain,
    gains: Sequence[float],
    *,
    feedback: str | Sequence[float] = "average",
    output: int | None = None,
    feedback_damping: bool = True,
):
    """X_j(s)/X_r(s) of a chain from ``Chain.closed_loop`` as a python-control TF.

    Parameters
    ----------
    chain : Chain
        The chain.
    gains : (Kp, Ki, Kd)
        PID gains.
    feedback : str or sequence of float
        Sensed signal (see :func:`resvib.systems.chain.feedback_weights`).
    output : int, optional
        1-based mass index (default the last).
    feedback_damping : bool
        True: physical eq. 2.42. False: the thesis variant with c1 in the numerator
        only (what its analytic columns of Tables 2.4-2.5 used).

    Returns
    -------
    control.TransferFunction
    """
    import control

    if not isinstance(chain, Chain):
        raise ResvibError(f"chain = {type(chain).__name__}: must be a Chain")
    gains = _gains(gains)
    if not any(gains):
        num, den = chain.receptance(output)
        return control.tf([0.0], den)
    num, den = chain.closed_loop(gains, feedback, output, feedback_damping=feedback_damping)
    return control.tf(num, den)


@dataclass(frozen=True)
class AnalyticStep:
    """Step response of the continuous closed loop.

    Attributes
    ----------
    time : ndarray
        Sample times, s.
    output : ndarray
        The judged output (x4 for the chain), per unit step.
    actuator : ndarray or None
        The regular part of the actuator signal z (without the derivative-kick
        impulse), None where computed from a transfer function.
    poles : ndarray
        Closed-loop poles, 1/s.
    dc_gain : float
        Final value of the output for a unit step (nan if not stable).
    system : object
        The python-control TransferFunction or StateSpace used.
    """

    time: np.ndarray
    output: np.ndarray
    actuator: np.ndarray | None
    poles: np.ndarray
    dc_gain: float
    system: object = field(repr=False)


def _chain_mass_index(chain: Chain, model: LinearModel, output: str | None) -> int | None:
    """1-based mass index of a chain output 'xj', None if the output is not a mass."""
    _, name = _output_row(model, output)
    if name.startswith("x") and name[1:].isdigit() and 1 <= int(name[1:]) <= chain.n:
        return int(name[1:])
    return None


def analytic_step(
    model_or_chain,
    gains: Sequence[float],
    *,
    t_end: float = 60.0,
    dt: float = 1e-3,
    sensor: str | Sequence[float] = "average",
    actuator: str | None = None,
    output: str | None = None,
    derivative: str = "error",
    input_derivatives: bool = True,
) -> AnalyticStep:
    """Unit-step response of the continuous closed loop by python-control.

    Parameters
    ----------
    model_or_chain : LinearModel or Chain
        For a Chain with D on the error and ``input_derivatives=True`` the transfer
        function comes from ``Chain.closed_loop`` (SymPy-generated eq. 2.42); otherwise
        from :func:`closed_loop_statespace`.
    gains : (Kp, Ki, Kd)
        PID gains.
    t_end, dt : float
        Grid 0, dt, ..., t_end, s.
    sensor, actuator, output, derivative, input_derivatives
        See :func:`closed_loop_statespace`.

    Returns
    -------
    AnalyticStep
    """
    import control

    kp, ki, kd = _gains(gains)
    times = time_grid(check_positive("t_end", t_end), dt)
    model, chain = _resolve(model_or_chain)
    mass = None
    if chain is not None and derivative == "error" and input_derivatives:
        mass = _chain_mass_index(chain, model, output)
    sensor_spec = sensor
    if isinstance(sensor, str) and sensor in model.output_names:
        sensor_spec = list(sensor_weights(model, sensor))
    if mass is not None:
        tf = closed_loop_transfer(chain, (kp, ki, kd), feedback=sensor_spec, output=mass)
        y = np.asarray(control.step_response(tf, times).outputs, dtype=float).reshape(-1)
        poles = np.roots(np.asarray(tf.den[0][0], dtype=float))
        system, actuator_signal = tf, None
    else:
        system = closed_loop_statespace(
            model, (kp, ki, kd), sensor=sensor, actuator=actuator, output=output,
            derivative=derivative, input_derivatives=input_derivatives,
        )
        response = control.step_response(system, times)
        outputs = np.asarray(response.outputs, dtype=float).reshape(2, -1)
        y, actuator_signal = outputs[0], outputs[1]
        poles = np.linalg.eigvals(system.A) if system.nstates else np.zeros(0)
    stable = bool(poles.size == 0 or np.max(poles.real) < _stability_tolerance(poles))
    dc = float(np.real(np.atleast_1d(control.dcgain(system)).reshape(-1)[0])) if stable else np.nan
    return AnalyticStep(times, y, actuator_signal, poles, dc, system)


# ================================================================== stability
def _stability_tolerance(poles: np.ndarray) -> float:
    """Poles with Re >= -tol count as not asymptotically stable (1/s)."""
    scale = max(1.0, float(np.max(np.abs(poles)))) if poles.size else 1.0
    return -1e-9 * scale


@dataclass(frozen=True)
class StabilityReport:
    """Closed-loop stability, continuous and as the Newmark + PID scheme runs.

    Attributes
    ----------
    stable : bool
        Continuous closed loop asymptotically stable (all Re p < 0); for a report
        with ``dt`` also the discrete scheme (spectral radius < 1).
    poles : ndarray
        Continuous closed-loop poles, 1/s.
    worst_pole : complex
        The pole with the largest real part, 1/s.
    spectral_abscissa : float
        max Re p, 1/s.
    spectral_radius : float or None
        Of the Newmark + PID one-step map at ``dt`` (None if not asked).
    worst_eigenvalue : complex or None
        Its eigenvalue of largest modulus; log(mu)/dt is the equivalent s-plane pole.
    dt : float or None
        Step of the discrete check, s.
    """

    stable: bool
    poles: np.ndarray
    worst_pole: complex
    spectral_abscissa: float
    spectral_radius: float | None = None
    worst_eigenvalue: complex | None = None
    dt: float | None = None

    @property
    def continuous_stable(self) -> bool:
        """All continuous poles in the open left half-plane."""
        return bool(self.spectral_abscissa < _stability_tolerance(self.poles))

    @property
    def discrete_stable(self) -> bool | None:
        """Spectral radius < 1 (None if not computed)."""
        if self.spectral_radius is None:
            return None
        return bool(self.spectral_radius < 1.0 - 1e-12)


def closed_loop_poles(
    model_or_chain,
    gains: Sequence[float],
    *,
    sensor: str | Sequence[float] = "average",
    actuator: str | None = None,
    input_derivatives: bool = True,
) -> np.ndarray:
    """Continuous closed-loop poles, eigenvalues of the closed-loop state matrix, 1/s.

    With Ki = 0 the integrator state is left out (Chain.closed_loop cancels its s);
    with all gains zero these are the open-loop poles.
    """
    kp, ki, kd = _gains(gains)
    _, _, _, parts, _ = _loop_setup(model_or_chain, sensor, actuator, None, input_derivatives)
    a, *_ = _closed_loop_expressions(parts, kp, ki, kd, ki != 0.0, "error")
    return np.linalg.eigvals(a)


def stability(
    model_or_chain,
    gains: Sequence[float],
    *,
    sensor: str | Sequence[float] = "average",
    actuator: str | None = None,
    dt: float | None = None,
    gamma: float = 0.0,
    input_derivatives: bool = True,
    derivative: str = "error",
) -> StabilityReport:
    """Stability of the PID loop: continuous poles and, with ``dt``, the Newmark scheme.

    Parameters
    ----------
    model_or_chain : LinearModel or Chain
        The plant.
    gains : (Kp, Ki, Kd)
        PID gains.
    sensor, actuator, input_derivatives
        See :func:`pid_newmark`.
    dt : float, optional
        If given, also the spectral radius of :func:`newmark_pid_map` at this step, s.
    gamma, derivative
        Newmark decay factor and D placement of the discrete scheme.

    Returns
    -------
    StabilityReport
    """
    poles = closed_loop_poles(model_or_chain, gains, sensor=sensor, actuator=actuator,
                              input_derivatives=input_derivatives)
    worst = complex(poles[int(np.argmax(poles.real))])
    abscissa = float(np.max(poles.real))
    stable = bool(abscissa < _stability_tolerance(poles))
    radius = mu = None
    if dt is not None:
        _, _, scheme = _scheme(model_or_chain, gains, sensor, actuator, dt, gamma,
                               input_derivatives, derivative)
        phi, _ = scheme.matrices()
        keep = scheme.active_states()
        eig = np.linalg.eigvals(phi[np.ix_(keep, keep)])
        index = int(np.argmax(np.abs(eig)))
        radius, mu = float(np.abs(eig[index])), complex(eig[index])
        stable = stable and radius < 1.0 - 1e-12
    return StabilityReport(stable, poles, worst, abscissa, radius, mu, dt)


# ================================================================ step summary
def _pairs(values: np.ndarray) -> list[list[float]]:
    order = np.lexsort((values.imag, values.real))
    return [[float(values[i].real), float(values[i].imag)] for i in order]


def step_summary(
    model_or_chain,
    gains: Sequence[float],
    feedback: str | Sequence[float] = "average",
    method: str = "analytic",
    t_end: float = 60.0,
    dt: float | None = None,
    thesis_conventions: bool = False,
    *,
    actuator: str | None = None,
    output: str | None = None,
    gamma: float = 0.0,
    input_derivatives: bool = True,
) -> dict:
    """Unit-step figures of the PID loop, for ``resvib step --json``.

    Parameters
    ----------
    model_or_chain : LinearModel or Chain
        The plant.
    gains : (Kp, Ki, Kd)
        PID gains.
    feedback : str or sequence of float
        The sensor (see :func:`sensor_weights`).
    method : {'analytic', 'newmark'}
        python-control step response of the continuous loop, or the Newmark + PID
        scheme (unit-area pulse of 4 steps as the step).
    t_end : float
        Run length, s.
    dt : float, optional
        Sample step (analytic, default 1 ms) or Newmark step (default
        :func:`default_dt`), s.
    thesis_conventions : bool
        Metric definitions of the thesis (:data:`CONVENTIONS` ``"thesis"``) instead
        of python-control's (overshoot relative to the final value, two-sided band).
    actuator, output, gamma, input_derivatives
        See :func:`pid_newmark`.

    Returns
    -------
    dict
        ``SettlingTime``, ``SteadyStateError``, ``RMS``, ``Overshoot``, ``RiseTime``,
        ``PeakTime`` (None where undefined, all None when not stable), ``stable``,
        ``poles`` ([[re, im], ...] of the continuous loop, 1/s), ``worst_pole``
        ([re, im], 1/s: the continuous pole of largest real part; for Newmark the
        s-plane equivalent log(mu)/dt of the discrete map's eigenvalue mu of largest
        modulus, i.e. of what really runs), ``SteadyStateValue`` and, for Newmark,
        ``spectral_radius`` (|mu|).
    """
    gains = _gains(gains)
    if method not in ("analytic", "newmark"):
        raise ResvibError(f"method = {method!r}: must be 'analytic' or 'newmark'")
    t_end = check_positive("t_end", t_end)
    model, _ = _resolve(model_or_chain)
    conventions = "thesis" if thesis_conventions else "python-control"
    if method == "analytic":
        step_dt = 1e-3 if dt is None else check_positive("dt", dt)
        result = analytic_step(model_or_chain, gains, t_end=t_end, dt=step_dt,
                               sensor=feedback, actuator=actuator, output=output,
                               input_derivatives=input_derivatives)
        report = stability(model_or_chain, gains, sensor=feedback, actuator=actuator,
                           input_derivatives=input_derivatives)
        times, y = result.time, result.output
    else:
        step_dt = default_dt(model) if dt is None else check_positive("dt", dt)
        report = stability(model_or_chain, gains, sensor=feedback, actuator=actuator,
                           dt=step_dt, gamma=gamma, input_derivatives=input_derivatives)
        times = y = None
        if report.stable:  # an unstable scheme is not run: its numbers would be garbage
            response = pid_newmark(model_or_chain, gains, t_end=t_end, dt=step_dt,
                                   sensor=feedback, actuator=actuator, gamma=gamma,
                                   input_derivatives=input_derivatives)
            times, y = response.time, response.output(output)
    if report.stable:
        import control

        system = closed_loop_statespace(model_or_chain, gains, sensor=feedback,
                                        actuator=actuator, output=output,
                                        input_derivatives=input_derivatives)
        final = float(np.real(np.asarray(control.dcgain(system)).reshape(-1)[0]))
        figures = step_metrics(times, y, conventions=conventions, final_value=final,
                               stable=True).to_dict()
    else:
        figures = dict.fromkeys(("SettlingTime", "SteadyStateError", "RMS", "Overshoot",
                                 "RiseTime", "PeakTime", "SteadyStateValue"))
    summary = {
        "SettlingTime": figures["SettlingTime"],
        "SteadyStateError": figures["SteadyStateError"],
        "RMS": figures["RMS"],
        "Overshoot": figures["Overshoot"],
        "RiseTime": figures["RiseTime"],
        "PeakTime": figures["PeakTime"],
        "stable": bool(report.stable),
        "poles": _pairs(report.poles),
        "worst_pole": [report.worst_pole.real, report.worst_pole.imag],
        "SteadyStateValue": figures["SteadyStateValue"],
    }
    if method == "newmark":
        mu = report.worst_eigenvalue
        equivalent = np.log(mu) / report.dt if mu != 0 else complex(-np.inf, 0.0)
        summary["worst_pole"] = [float(equivalent.real), float(equivalent.imag)]
        summary["spectral_radius"] = report.spectral_radius
    return summary


# ==================================================================== tuning
#: Default search box for tune_pid: (Kp, Ki, Kd) lower and upper bounds.
TUNE_BOUNDS = ((0.0, 10.0), (0.0, 20.0), (0.0, 2.0))


@dataclass(frozen=True)
class TuneResult:
    """Optimal PID gains.

    Attributes
    ----------
    Kp, Ki, Kd : float
        Gains (dimensionless, 1/s, s for a displacement loop).
    criterion : str
        'itae' or 'settling'.
    criterion_value : float
        ITAE (output units x s^2, over ``horizon``) or settling time (s) of the tuned
        loop, from the exact (python-control) step response.
    SettlingTime, Overshoot : float or None
        python-control conventions (s, percent of the final value).
    stable : bool
        Closed loop stable with the required margin.
    spectral_abscissa : float
        max Re p, 1/s.
    horizon : float
        Horizon of the criterion, s.
    starts : list of dict
        Every IPOPT start and Nelder-Mead polish: start gains, solution, solver status
        and the exact score of the solution (inf where it broke a limit or the margin).
    baseline : dict
        ``reference_gains`` (default the thesis' 0.5, 3, 0.2) and their ``itae``,
        ``settling`` (the search score), ``SettlingTime`` and ``Overshoot``.
    seconds : float
        Wall time of the tuning, s.
    """

    Kp: float
    Ki: float
    Kd: float
    criterion: str
    criterion_value: float
    SettlingTime: float | None
    Overshoot: float | None
    stable: bool
    spectral_abscissa: float
    horizon: float
    starts: list = field(default_factory=list, repr=False)
    baseline: dict = field(default_factory=dict, repr=False)
    seconds: float = 0.0

    @property
    def gains(self) -> tuple[float, float, float]:
        """(Kp, Ki, Kd)."""
        return (self.Kp, self.Ki, self.Kd)

    def to_dict(self) -> dict:
        """The ``resvib tune --json`` schema."""
        return {"Kp": self.Kp, "Ki": self.Ki, "Kd": self.Kd,
                "criterion_value": self.criterion_value, "SettlingTime": self.SettlingTime,
                "Overshoot": self.Overshoot}


def _expm_small(matrix: np.ndarray) -> np.ndarray:
    """exp(matrix) by scaling and squaring of a degree-12 Taylor polynomial.

    For the small closed-loop matrices of the tuner (|matrix|_1 scaled to <= 0.5, the
    truncation error 0.5^13/13! ~ 2e-14). Plain matrix products only: on a loaded
    2-core machine ``scipy.linalg.expm`` (threaded LAPACK inside) was measured 35 times
    slower for these 10 x 10 matrices.
    """
    norm = float(np.linalg.norm(matrix, 1))
    squarings = max(0, int(np.ceil(np.log2(norm / 0.5)))) if norm > 0.5 else 0
    scaled = matrix / 2.0**squarings
    result = np.eye(matrix.shape[0])
    term = np.eye(matrix.shape[0])
    for k in range(1, 13):
        term = term @ scaled / k
        result = result + term
    for _ in range(squarings):
        result = result @ result
    return result


class _Evaluator:
    """Exact step figures of the continuous loop for many gain sets (numpy, expm).

    The closed loop always carries the integrator state here (Ki may be a decision
    variable at 0); the response is the zero-order-hold-exact recursion of the
    constant unit input on the grid ``dt``.
    """

    def __init__(self, parts: _LoopParts, horizon: float, dt: float, derivative: str,
                 safety: float = 1.0):
        self.parts, self.horizon, self.dt, self.derivative = parts, horizon, dt, derivative
        self.safety = safety
        self.times = dt * np.arange(int(round(horizon / dt)) + 1)

    def abscissa(self, gains) -> float:
        kp, ki, kd = gains
        a, *_ = _closed_loop_expressions(self.parts, kp, ki, kd, ki != 0.0, self.derivative)
        return float(np.max(np.linalg.eigvals(a).real))

    def response(self, gains) -> tuple[np.ndarray, np.ndarray, float]:
        kp, ki, kd = gains
        a, b, c, d, *_ = _closed_loop_expressions(self.parts, kp, ki, kd, True, self.derivative)
        nx = a.shape[0]
        big = np.zeros((nx + 1, nx + 1))
        big[:nx, :nx], big[:nx, nx] = a * self.dt, b.reshape(-1) * self.dt
        propagator = _expm_small(big)
        ad, bd = propagator[:nx, :nx], propagator[:nx, nx]
        x = np.zeros(nx)
        states = np.empty((self.times.size, nx))
        for k in range(self.times.size):
            states[k] = x
            x = ad @ x + bd
        c, d = c.reshape(-1), float(np.asarray(d).reshape(-1)[0])
        final = d - float(c @ np.linalg.solve(a, b.reshape(-1)))
        return self.times, states @ c + d, final

    def figures(self, gains, max_overshoot) -> dict:
        gains = tuple(float(g) for g in gains)
        out = {"gains": list(gains), "itae": math.inf, "settling": math.inf,
               "SettlingTime": None, "Overshoot": None, "abscissa": self.abscissa(gains)}
        if out["abscissa"] >= 0.0 or gains[1] <= 0.0:
            return out
        t, y, final = self.response(gains)
        if not np.all(np.isfinite(y)):
            return out
        m = step_metrics(t, y, final_value=final)
        out.update(itae=itae(t, y), SettlingTime=m.SettlingTime, Overshoot=m.Overshoot)
        ok = max_overshoot is None or (m.Overshoot is not None and m.Overshoot <= max_overshoot)
        robust = settling_time(t, y, final, 0.02 * self.safety)
        out["robust_settling"] = robust
        out["settling"] = robust if (robust is not None and ok) else math.inf
        if not ok:
            out["itae"] = math.inf
        return out


def _itae_solver(parts, horizon, h, max_overshoot, derivative):
    """IPOPT on the ITAE of the RK4-discretised closed loop; gains are the variables.

    The closed-loop state space is a CasADi expression of (Kp, Ki, Kd); RK4 steps of
    ``h`` seconds are chained by ``mapaccum``; |e| is smoothed as sqrt(e^2 + 1e-8);
    an overshoot limit becomes the path constraints y_k <= 1 + limit/100.
    """
    p = ca.SX.sym("p", 3)
    a, b, c, d, *_ = _closed_loop_expressions(parts, p[0], p[1], p[2], True, derivative)
    nx = a.shape[0]
    x = ca.SX.sym("x", nx)
    tk = ca.SX.sym("t")

    def f(state):
        return a @ state + b

    k1 = f(x)
    k2 = f(x + 0.5 * h * k1)
    k3 = f(x + 0.5 * h * k2)
    k4 = f(x + h * k3)
    x_next = x + (h / 6.0) * (k1 + 2 * k2 + 2 * k3 + k4)
    y_next = c @ x_next + d
    e = 1.0 - y_next
    integrand = (tk + h) * ca.sqrt(e**2 + 1e-8) * h
    step = ca.Function("step", [ca.vertcat(x, tk), p],
                       [ca.vertcat(x_next, tk + h), integrand, y_next])
    steps = int(round(horizon / h))
    gains = ca.MX.sym("gains", 3)  # MX keeps the mapaccum a single call node
    out = step.mapaccum("run", steps)(ca.DM.zeros(nx + 1), ca.repmat(gains, 1, steps))
    nlp = {"x": gains, "f": ca.sum2(out[1])}
    bounds_g = None
    if max_overshoot is not None:
        nlp["g"] = out[2].T
        bounds_g = (-np.inf * np.ones(steps), (1.0 + max_overshoot / 100.0) * np.ones(steps))
    opts = {"ipopt.print_level": 0, "print_time": False, "ipopt.max_iter": 60,
            "ipopt.hessian_approximation": "limited-memory", "ipopt.tol": 1e-6,
            "ipopt.acceptable_tol": 1e-4, "ipopt.sb": "yes"}
    return ca.nlpsol("tune_itae", "ipopt", nlp, opts), bounds_g


def _axis(lo: float, hi: float, points: int, include_zero: bool) -> np.ndarray:
    """Geometric grid over [max(lo, hi/100), hi], with 0 in front where lo = 0."""
    low = max(lo, hi / 100.0)
    values = np.geomspace(low, hi, points - (1 if include_zero and lo == 0.0 else 0))
    return np.concatenate([[0.0], values]) if include_zero and lo == 0.0 else values


def tune_pid(
    chain_or_model,
    criterion: str = "itae",
    max_overshoot: float | None = None,
    feedback: str | Sequence[float] = "average",
    *,
    actuator: str | None = None,
    output: str | None = None,
    horizon: float = 10.0,
    bounds: Sequence[tuple[float, float]] = TUNE_BOUNDS,
    starts: int = 4,
    margin: float = 0.5,
    derivative: str = "error",
    input_derivatives: bool = True,
    reference_gains: Sequence[float] = (0.5, 3.0, 0.2),
    settling_safety: float = 0.9,
) -> TuneResult:
    """PID gains (Kp, Ki, Kd >= 0) minimising ITAE or settling time, by CasADi/IPOPT.

    Parameters
    ----------
    chain_or_model : Chain or LinearModel
        The plant.
    criterion : {'itae', 'settling'}
        'itae': the integral of t |1 - y| dt over ``horizon`` for a unit step (output
        units x s^2). 'settling': the settling time (python-control conventions, 2 %
        band), s.
    max_overshoot : float, optional
        Overshoot limit, percent of the final value (either criterion).
    feedback : str or sequence of float
        The sensor (see :func:`sensor_weights`).
    actuator, output
        See :func:`pid_newmark`.
    horizon : float
        Criterion horizon, s (> the settling times of interest).
    bounds : three (low, high)
        Search box of (Kp, Ki, Kd); lows >= 0.
    starts : int
        Number of IPOPT starts from the bracketing grid (6 x 6 x 6, geometric in each
        gain, 0 included for Kp and Kd): the best point of each Kd level, the best
        levels first (so that the starts lie in different basins), plus
        ``reference_gains``.
    margin : float
        Required stability margin: every pole Re p <= -margin, 1/s. The default 0.5
        (time constants <= 2 s) rejects designs whose zeros nearly cancel a slow,
        lightly damped pole: the reference then hardly excites it, so a finite-horizon
        ITAE looks excellent while any disturbance rings for tens of seconds.
    derivative, input_derivatives
        Loop structure (see :func:`closed_loop_statespace`).
    reference_gains : (Kp, Ki, Kd)
        Gains to beat (the thesis' hand-picked 0.5, 3, 0.2): one extra start, and the
        ``baseline`` of the result.
    settling_safety : float
        For 'settling': the search minimises the last exit from a band of
        settling_safety x 2 % (default 1.8 %), so that no later peak grazes the 2 %
        edge. Without it the optimum sits on a jump of the criterion, and the Newmark
        discretisation or a 0.1 % model change moves the last exit to a later peak
        (measured: 1.58 s exact, 1.68 s by Newmark at 0.5 ms). ``criterion_value`` and
        ``SettlingTime`` are the 2 % settling time of the result.

    Returns
    -------
    TuneResult
        The best candidate by the exact criterion (matrix-exponential step response
        on a 2 ms grid), stable with the margin.

    Raises
    ------
    ResvibError
        For bad parameters, or if no gain set in the box is stable with the margin
        (and meets the overshoot limit).

    Notes
    -----
    The NLP integrates the closed-loop state space, a CasADi expression of the gains,
    with RK4 at 10 ms (``mapaccum``) and minimises the smoothed ITAE, the overshoot
    limit as path constraints (tightened and re-solved if the 10 ms grid missed the
    true peak). Stability is checked outside by the poles of every candidate: an
    unstable loop, or one with a pole right of -margin, is never accepted. Settling
    time is piecewise smooth with jumps in the gains (the last band exit hops from
    one peak to another), so for 'settling' the IPOPT ITAE solutions are candidates
    only. Finally the exact criterion, with the margin and the overshoot limit as
    hard limits, is minimised locally by Nelder-Mead from the best two candidates.
    Every candidate (starts, IPOPT solutions, polished points) is scored by the exact
    criterion and the best wins, so the result is never worse than
    ``reference_gains`` when they lie in the box.
    """
    import scipy.optimize

    started = _time.perf_counter()
    if criterion not in ("itae", "settling"):
        raise ResvibError(f"criterion = {criterion!r}: must be 'itae' or 'settling'")
    if max_overshoot is not None:
        max_overshoot = check_positive("max_overshoot", max_overshoot)
    horizon = check_positive("horizon", horizon)
    margin = check_nonnegative("margin", margin)
    if isinstance(starts, bool) or not isinstance(starts, (int, np.integer)) or starts < 1:
        raise ResvibError(f"starts = {starts!r}: must be an integer >= 1")
    try:
        box = [tuple(float(v) for v in pair) for pair in bounds]
    except (TypeError, ValueError):
        raise ResvibError(f"bounds = {bounds!r}: must be three (low, high) pairs") from None
    if len(box) != 3 or any(len(pair) != 2 for pair in box):
        raise ResvibError(f"bounds = {bounds!r}: must be three (low, high) pairs")
    for name, (lo, hi) in zip(("Kp", "Ki", "Kd"), box, strict=True):
        if not (math.isfinite(lo) and math.isfinite(hi)) or lo < 0 or hi <= lo:
            raise ResvibError(
                f"bounds[{name}] = ({lo}, {hi}): must be finite with 0 <= low < high"
            )
    reference_gains = _gains(reference_gains)
    derivative = _check_derivative(derivative)
    _, _, _, parts, _ = _loop_setup(chain_or_model, feedback, actuator, output,
                                    input_derivatives)
    safety = check_positive("settling_safety", settling_safety)
    if safety > 1.0:
        raise ResvibError(f"settling_safety = {safety!r}: must be in (0, 1]")
    exact = _Evaluator(parts, horizon, 2e-3, derivative, safety)
    key = "itae" if criterion == "itae" else "settling"
    lbx = np.array([lo for lo, _ in box])
    ubx = np.array([hi for _, hi in box])

    def score(fig: dict) -> float:
        return fig[key] if fig["abscissa"] <= -margin else math.inf

    # bracketing pass: a coarse geometric grid over the box
    coarse = _Evaluator(parts, horizon, 1e-2, derivative, safety)
    axes = (_axis(*box[0], 6, True), _axis(*box[1], 6, False), _axis(*box[2], 6, True))
    grid = [coarse.figures((kp, ki, kd), max_overshoot)
            for kp in axes[0] for ki in axes[1] for kd in axes[2]]
    # diverse starts: the best grid point of each Kd level, the best levels first
    best_per_level: dict[float, dict] = {}
    for g in grid:
        level = g["gains"][2]
        if math.isfinite(score(g)) and (level not in best_per_level
                                        or score(g) < score(best_per_level[level])):
            best_per_level[level] = g
    chosen = sorted(best_per_level.values(), key=score)[: int(starts)]
    inside = bool(np.all(np.asarray(reference_gains) >= lbx)
                  and np.all(np.asarray(reference_gains) <= ubx))
    if inside:
        chosen.append(coarse.figures(reference_gains, max_overshoot))
    if not any(math.isfinite(score(g)) for g in chosen):
        raise ResvibError(
            f"bounds = {box}: no gain set on the search grid is stable with margin "
            f"{margin} 1/s" + ("" if max_overshoot is None
                               else f" and overshoot <= {max_overshoot} %")
        )
    solver, bounds_g = _itae_solver(parts, horizon, 1e-2, max_overshoot, derivative)
    candidates, record = [], []
    for start in chosen:
        x0, limit = start["gains"], max_overshoot
        for _ in range(4):  # re-solve with a tighter limit if the 10 ms grid missed the peak
            args = {"x0": x0, "lbx": lbx, "ubx": ubx}
            if bounds_g is not None:
                args.update(lbg=bounds_g[0], ubg=(1.0 + limit / 100.0) * np.ones_like(bounds_g[1]))
            try:
                solution = np.asarray(solver(**args)["x"], dtype=float).reshape(-1)
                status = solver.stats()["return_status"]
            except RuntimeError as error:  # IPOPT failure: keep the start
                solution, status = np.asarray(start["gains"], dtype=float), str(error)
            solution = np.clip(solution, lbx, ubx)
            fig_solution = exact.figures(solution, max_overshoot)
            if (max_overshoot is None or fig_solution["Overshoot"] is None
                    or fig_solution["Overshoot"] <= max_overshoot):
                break
            limit -= fig_solution["Overshoot"] - max_overshoot + 0.02
            x0 = solution
        fig_start = exact.figures(start["gains"], max_overshoot)
        candidates += [fig_start, fig_solution]
        record.append({"start": start["gains"], "solution": fig_solution["gains"],
                       "status": status, "exact": score(fig_solution)})
    def objective(g):
        value = score(exact.figures(np.clip(g, lbx, ubx), max_overshoot))
        return value if math.isfinite(value) else 1e3 * horizon

    # local polish of the exact criterion (stability margin and overshoot as hard
    # limits) from the two best candidates: settling time is not smooth enough for
    # IPOPT, and an IPOPT solution outside the margin is rejected, not repaired
    polished = []
    for candidate in sorted(candidates, key=score)[:2]:
        if not math.isfinite(score(candidate)):
            continue
        found = scipy.optimize.minimize(
            objective, candidate["gains"], method="Nelder-Mead",
            options={"maxfev": 120, "xatol": 1e-4, "fatol": 1e-4},
        )
        polished.append(exact.figures(np.clip(found.x, lbx, ubx), max_overshoot))
        record.append({"start": candidate["gains"], "solution": polished[-1]["gains"],
                       "status": "Nelder-Mead on the exact criterion",
                       "exact": score(polished[-1])})
    candidates += polished
    best = min(candidates, key=score)
    if not math.isfinite(score(best)):
        raise ResvibError("tune_pid: no candidate met the stability margin and the limits")
    baseline = exact.figures(reference_gains, max_overshoot)
    kp, ki, kd = best["gains"]
    value = best["itae"] if criterion == "itae" else best["SettlingTime"]
    return TuneResult(
        Kp=kp, Ki=ki, Kd=kd, criterion=criterion, criterion_value=float(value),
        SettlingTime=best["SettlingTime"], Overshoot=best["Overshoot"],
        stable=bool(best["abscissa"] <= -margin), spectral_abscissa=best["abscissa"],
        horizon=horizon, starts=record,
        baseline={"gains": list(reference_gains), "itae": baseline["itae"],
                  "settling": baseline["settling"],
                  "SettlingTime": baseline["SettlingTime"],
                  "Overshoot": baseline["Overshoot"]},
        seconds=_time.perf_counter() - started,
    )


def tune_summary(
    chain_or_model,
    criterion: str = "itae",
    max_overshoot: float | None = None,
    feedback: str | Sequence[float] = "average",
    **options,
) -> dict:
    """``resvib tune --json``: {"Kp", "Ki", "Kd", "criterion_value", "SettlingTime",
    "Overshoot"} of :func:`tune_pid` (same parameters)."""
    return tune_pid(chain_or_model, criterion, max_overshoot, feedback, **options).to_dict()


# ====================================================================== LQR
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
        Unit-step response of the output and the actuator z.
    metrics : StepMetrics
        python-control conventions.
    itae : float
        Over ``horizon`` (the first part of the run).
    peak_actuator : float
        max |z|, m for the chain.
    Q, R : ndarray
        The weights used.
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
    chain_or_model : Chain or LinearModel
        The plant (the physical model: the actuator acts through all its matrices).
    feedback : str or sequence of float
        The integrated error is r - s with this sensor (zero steady-state error on s).
    actuator, output
        See :func:`pid_newmark`.
    Q : ndarray, shape (2n + 1, 2n + 1), optional
        State weight on [x; xi]; default ``output_weight`` Co^T Co (output position) +
        ``integral_weight`` on xi + 1e-3 I.
    R : float or ndarray
        Actuator weight (1/m^2 for the chain).
    output_weight, integral_weight : float
        Defaults for Q.
    t_end, dt : float
        Step-response grid, s.
    horizon : float
        ITAE horizon, s.

    Returns
    -------
    LQRResult
    """
    import control

    _, _, _, parts, _ = _loop_setup(chain_or_model, feedback, actuator, output, True)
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
) -> list[dict]:
    """Thesis PID, tuned PID and LQR side by side on the same plant and step.

    Parameters
    ----------
    chain_or_model : Chain or LinearModel
        The (physical) plant.
    thesis_gains : (Kp, Ki, Kd)
        The thesis' hand-picked gains.
    tuned : TuneResult, optional
        Default: ``tune_pid(chain_or_model, 'itae')``.
    lqr : LQRResult, optional
        Default: :func:`lqr_benchmark` with its default weights.
    feedback : str or sequence of float
        The sensor.
    t_end, dt : float
        Run and Newmark step, s.
    horizon : float
        ITAE horizon, s.

    Returns
    -------
    list of dict
        One row per controller: ``controller``, ``gains``, ``ITAE``, ``SettlingTime``
        (s), ``Overshoot`` (% of final), ``RMS``, ``PeakActuator`` (max |z| in the
        Newmark + PID scheme with the thesis' 4-step pulse: includes the derivative
        kick Kd de/dt) and ``PeakActuatorNoKick`` (same gains, D on the measurement),
        m for the chain. PID rows are from the analytic response (metrics) and the
        Newmark scheme (actuator peaks); the LQR row from its analytic response.
    """
    if tuned is None:
        tuned = tune_pid(chain_or_model, "itae", feedback=feedback, horizon=horizon)
    if lqr is None:
        lqr = lqr_benchmark(chain_or_model, feedback=feedback, t_end=t_end, horizon=horizon)
    rows = []
    for label, gains in (("thesis PID", _gains(thesis_gains)), ("tuned PID", tuned.gains)):
        step = analytic_step(chain_or_model, gains, t_end=t_end, dt=dt, sensor=feedback)
        m = step_metrics(step.time, step.output, final_value=step.dc_gain,
                         stable=math.isfinite(step.dc_gain))
        window = step.time <= horizon
        kick = pid_newmark(chain_or_model, gains, t_end=min(t_end, 5.0), dt=dt,
                           sensor=feedback)
        smooth = pid_newmark(chain_or_model, gains, t_end=min(t_end, 5.0), dt=dt,
                             sensor=feedback, derivative="measurement")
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
    return rows
