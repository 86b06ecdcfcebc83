"""The continuous closed loop: one closed-loop state space for every actuator model.

A controller (a :class:`~resvib.control.pid.PID`) closes the loop around a LinearModel
plant through one of its inputs, the *actuator* z, on a *sensor* s. How the actuator
follows the controller output u decides the realisation:

``"position"`` (a displacement or force actuator, z = u; the chain's base, a beam force)
    The plant's proper realisation x = [p, r] (:meth:`LinearModel.state_space_matrices`)
    removes the input derivatives, so z may act through B0, B1 and B2; the sensor is a
    weighted sum of the coordinates, s = w . q; the full PID law (eq. 2.42, physically
    consistent: the actuator acts through all its input matrices in the loop too). The
    closed loop is written as expressions of the gains, so the same code yields a CasADi
    expression for the tuner (:mod:`resvib.control.tuning`).
``"velocity"``, ``"velocity_loop"``, ``"acceleration"`` (a motor driven in velocity mode)
    For an input that acts through inertia only (B0 = B1 = 0, B2 = -M r: a joint angle
    moving a flexible link, r its rigid rotation), on the plant's own coordinates
    [q, q'] (a modal model keeps the loop small): the motor speed follows the command
    (theta' = u), follows it through a first-order velocity loop of bandwidth f_v
    (theta'' = 2 pi f_v (u - theta')), or the motor accelerates in proportion to it
    (theta'' = k u). The sensor is a velocity, s = w . q' (``"relative"``) or the
    absolute w . q' + x-bar theta' with x-bar = w . r (``"absolute"``); the law is P.
    Switching an ideal velocity source on with a non-zero error makes the commanded
    speed jump: theta'' is an impulse, the elastic velocities jump by -r Delta theta'
    (the absolute ones do not), which :attr:`ClosedLoop.entry` carries exactly.

Both give a :class:`ClosedLoop`: its state matrix, output rows, poles, one
:class:`~resvib.control.stability.Stability`, python-control conversion and free
responses (step responses: :mod:`resvib.control.step`). This room imports the model, the
solvers' modal closed form, the PID and the stability verdict.
"""

from __future__ import annotations

import math
import sys
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from .. import names
from ..errors import ResvibError, check_finite, check_positive
from ..model import LinearModel
from ..response import TimeHistory
from .pid import PID, as_pid
from .stability import Stability, continuous_stability

__all__ = ["ACTUATORS", "SENSINGS", "ClosedLoop", "LoopParts", "closed_loop_expressions",
           "closed_loop_statespace", "inertial_loop", "loop_parts", "output_row", "pid_loop"]

#: How the actuator follows the controller output.
ACTUATORS = names.ACTUATORS
#: Readings of a velocity sensor on an inertially driven plant.
SENSINGS = names.SENSINGS


@dataclass(frozen=True, eq=False)
class ClosedLoop:
    """A continuous closed loop, x' = A x + b r, and its named outputs.

    Attributes
    ----------
    A : ndarray, shape (s, s)
        Closed-loop state matrix, 1/s.
    b : ndarray, shape (s,)
        Reference input column, SI (state units per unit of reference and s; zeros for
        a regulator).
    rows : dict of str to ndarray
        Output rows, y = row . x + feedthrough[name] r (SI).
    feedthrough : dict of str to float
        Direct terms of the reference (output units per unit of reference).
    states : tuple of str
        State names.
    entry : ndarray, shape (s, 2n)
        Maps the plant state [q, q'] at switch-on to the loop state (jumps included), SI
        (dimensionless where the loop state is the plant state).
    stability : Stability
        The verdict on the poles.
    law : PID
        The control law.
    actuator : str
        The actuator model (:data:`ACTUATORS`).
    """

    A: np.ndarray
    b: np.ndarray
    rows: dict
    feedthrough: dict
    states: tuple
    entry: np.ndarray
    stability: Stability
    law: PID
    actuator: str = "position"

    @property
    def poles(self) -> np.ndarray:
        """Closed-loop poles, 1/s."""
        return self.stability.eigenvalues

    def to_statespace(self, outputs: Sequence[str] | None = None, name: str = "closed_loop"):
        """The loop as a python-control ``StateSpace`` from the reference ``r``.

        Parameters
        ----------
        outputs : sequence of str, optional
            Which rows (default all).
        name : str
            The system's name.

        Returns
        -------
        control.StateSpace
            SI units; input ``r``.
        """
        import control

        names = list(self.rows) if outputs is None else list(outputs)
        c = np.vstack([self.rows[k] for k in names])
        d = np.array([[self.feedthrough.get(k, 0.0)] for k in names])
        return control.ss(self.A, self.b.reshape(-1, 1), c, d, inputs=["r"], outputs=names,
                          states=list(self.states), name=name)

    def free_response(self, plant_state, times,
                      outputs: Sequence[str] | None = None) -> TimeHistory:
        """Outputs of the regulator started from the plant state [q, q'] at t = 0 (s).

        Parameters
        ----------
        plant_state : array_like, shape (2n,)
            [q, q'] just before switch-on, SI (m or rad, and per s).
        times : array_like
            Times after switch-on, s.
        outputs : sequence of str, optional
            Which rows (default all).

        Returns
        -------
        TimeHistory
            The times (s) and each output's samples at them, in that output's units.
        """
        lam, vec = np.linalg.eig(self.A)
        eta = np.linalg.solve(vec, self.entry @ np.asarray(plant_state, float))
        times = np.asarray(times, float)
        decay = np.exp(np.outer(times, lam)) * eta
        names = list(self.rows) if outputs is None else list(outputs)
        return TimeHistory(times, {key: np.real(decay @ (self.rows[key] @ vec))
                                   for key in names},
                           title="free response of the closed loop")

    def window_energy(self, plant_states, output: str, window: float) -> np.ndarray:
        """int_0^T y(t)^2 dt of one output for a batch of plant states at switch-on.

        Parameters
        ----------
        plant_states : array_like, shape (B, 2n) or (2n,)
            [q, q'] at switch-on, SI (m or rad, and per s).
        output : str
            One of the rows.
        window : float
            T, s.

        Returns
        -------
        ndarray, shape (B,)
            The integrals, output units squared times s.
        """
        from ..solvers.modal import window_energy

        states = np.atleast_2d(np.asarray(plant_states, float)) @ self.entry.T
        return window_energy(self.A, states, self.rows[output][None, :], window)[0]


# ============================================================ position actuator (PID)
@dataclass(frozen=True)
class LoopParts:
    """Plant pieces of a PID loop on the proper realisation x = [p, r] of the model.

    Sensor s = Cs x + ds z, its rate s' = Cv x + dv z + dd z', judged output
    y = Co x + do z (z the actuator). All SI.

    Attributes
    ----------
    A : ndarray, shape (2n, 2n)
        State matrix of the realisation, SI (1/s and 1/s^2 blocks).
    b : ndarray, shape (2n,)
        Column of the actuator signal z, SI (state units per unit of z and s).
    Cs, Cv : ndarray, shape (2n,)
        Rows of the sensed signal and of its rate on x (dimensionless weights, and per s).
    ds, dv, dd : float
        Sensor feedthroughs of z, of z (in the rate) and of z' (W E2, which must be 0 for a
        D term); sensor units per unit of z (dv per s).
    Co : ndarray, shape (2n,)
        Row of the judged output on x (dimensionless weights).
    do : float
        Output feedthrough of z, output units per unit of z.
    model : LinearModel
        The plant (B1 and B2 of the actuator removed without input derivatives).
    output : str
        The judged output's name.
    """

    A: np.ndarray
    b: np.ndarray
    Cs: np.ndarray
    ds: float
    Cv: np.ndarray
    dv: float
    dd: float  # sensor feedthrough of z' (W E2): must be 0 for a D term
    Co: np.ndarray
    do: float
    model: LinearModel = field(repr=False)
    output: str = ""


def _actuator_column(model: LinearModel, actuator: str | None) -> int:
    if actuator is None:
        if model.n_inputs != 1:
            raise ResvibError(
                f"actuator = None: the model has {model.n_inputs} inputs "
                f"{list(model.input_names)}; name the one the controller drives"
            )
        return 0
    return model.input_index(actuator)


def without_input_derivatives(model: LinearModel, column: int) -> LinearModel:
    """A copy of the model in which input ``column`` acts through B0 only (thesis u)."""
    b1, b2 = np.array(model.B1), np.array(model.B2)
    b1[:, column] = 0.0
    b2[:, column] = 0.0
    return LinearModel(
        model.M, model.C, model.K, model.B0, b1, b2, model.input_names, model.output_matrix,
        model.output_names, model.coordinate_names, model.name,
    )


def output_row(model: LinearModel, output: str | None) -> tuple[np.ndarray, str]:
    """The weights of an output on q and its name (default: the model's last output).

    Parameters
    ----------
    model : LinearModel
    output : str, optional
        The output's name.

    Returns
    -------
    row : ndarray, shape (n,)
        Its weights on q (dimensionless for coordinate outputs).
    name : str
    """
    index = len(model.output_names) - 1 if output is None else model.output_index(output)
    return model.output_row(index), model.output_names[index]


def loop_parts(model: LinearModel, sensor: str | Sequence[float] = "average",
               actuator: str | None = None, output: str | None = None,
               input_derivatives: bool = True) -> LoopParts:
    """The plant pieces of a PID loop (see :class:`LoopParts`).

    Parameters
    ----------
    model : LinearModel
        The plant.
    sensor : str or sequence of float
        See :meth:`LinearModel.weights`.
    actuator : str, optional
        The driven input (default: the only one).
    output : str, optional
        The judged output (default: the model's last).
    input_derivatives : bool
        True: the actuator acts through all its input matrices. False: B0 only (the
        thesis' Newmark load u = [k1 z, 0, ...]).

    Returns
    -------
    LoopParts
    """
    column = _actuator_column(model, actuator)
    if not input_derivatives:
        model = without_input_derivatives(model, column)
    weights = model.weights(sensor)
    out_row, out_name = output_row(model, output)
    n = model.n_dof
    a, b, _, _ = model.state_space_matrices()
    e2 = np.linalg.solve(model.M, model.B2[:, column])
    e1 = np.linalg.solve(model.M, model.B1[:, column] - model.C @ e2)
    zeros = np.zeros(n)
    return LoopParts(
        A=a, b=b[:, column],
        Cs=np.concatenate([weights, zeros]), ds=float(weights @ e2),
        Cv=np.concatenate([zeros, weights]), dv=float(weights @ e1), dd=float(weights @ e2),
        Co=np.concatenate([out_row, zeros]), do=float(out_row @ e2), model=model,
        output=out_name,
    )


def closed_loop_expressions(parts: LoopParts, kp, ki, kd, integral: bool, derivative: str):
    """Closed-loop (A, B, C, D, Lz, lz, impulse) in the gains (numbers or CasADi SX).

    With X = [x, xi] (xi = int e dt, only if ``integral``) and the state shift
    X~ = X - G r that absorbs the derivative kick (G r' term), the realisation is
    X~' = A X~ + B r, [y; z_regular] = [C; Lz] X~ + [D; lz] r; ``impulse`` is the
    weight of the Dirac impulse r'(t) in z (kappa Kd for D on the error).

    Parameters
    ----------
    parts : LoopParts
        The plant pieces.
    kp, ki, kd : float or CasADi SX
        The gains, in the units of the loop.
    integral : bool
        Carry the integrator state xi.
    derivative : {"error", "measurement"}
        Where the D term acts.

    Returns
    -------
    tuple
        (A, B, C, D, Lz, lz, impulse) as ndarrays (or CasADi expressions for symbolic
        gains), SI; ``impulse`` in actuator units per unit of reference and s.

    Raises
    ------
    ResvibError
        For a D term the loop's direct terms make improper, or a singular algebraic loop.
    """
    ca = sys.modules.get("casadi")  # symbolic gains exist only once CasADi is loaded
    sx = ca is not None and any(isinstance(v, (ca.SX, ca.MX)) for v in (kp, ki, kd))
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


def pid_loop(model: LinearModel, law, *, sensor: str | Sequence[float] = "average",
             actuator: str | None = None, output: str | None = None,
             input_derivatives: bool = True, integral: bool | None = None) -> ClosedLoop:
    """The continuous PID loop through a ``"position"`` actuator (see the module notes).

    Parameters
    ----------
    model : LinearModel
        The plant.
    law : PID or (Kp, Ki, Kd)
        G1(s) = Kp + Ki/s + Kd s.
    sensor, actuator, output, input_derivatives
        See :func:`loop_parts`.
    integral : bool, optional
        Carry the integrator state xi = int e dt; default when Ki != 0 (with Ki = 0 the
        state is left out, as Chain.closed_loop cancels its s).

    Returns
    -------
    ClosedLoop
        Rows ``y`` (the judged output, named as in the model as well) and ``z`` (the
        actuator's regular part: with D on the error a step reference adds an impulse
        kappa Kd delta(t) to z, which a state space cannot carry). States are the
        model's proper realisation, then ``xi``; shifted by the derivative kick so that
        they start at rest for a step.
    """
    law = as_pid(law)
    parts = loop_parts(model, sensor, actuator, output, input_derivatives)
    integral = law.ki != 0.0 if integral is None else bool(integral)
    a, b, c, d, lz, lz_r, _ = closed_loop_expressions(parts, law.kp, law.ki, law.kd,
                                                      integral, law.derivative)
    states = [f"p_{q}" for q in parts.model.coordinate_names] + [
        f"r_{q}" for q in parts.model.coordinate_names]
    if integral:
        states.append("xi")
    n = model.n_dof
    entry = np.zeros((a.shape[0], 2 * n))
    entry[: 2 * n, : 2 * n] = np.eye(2 * n)
    rows = {parts.output: np.asarray(c).reshape(-1), "z": np.asarray(lz).reshape(-1)}
    feed = {parts.output: float(np.asarray(d).reshape(-1)[0]),
            "z": float(np.asarray(lz_r).reshape(-1)[0])}
    return ClosedLoop(np.asarray(a), np.asarray(b).reshape(-1), rows, feed, tuple(states),
                      entry, continuous_stability(np.linalg.eigvals(a)), law, "position")


def closed_loop_statespace(model: LinearModel, law, **options):
    """The continuous PID loop as a python-control ``StateSpace`` (see :func:`pid_loop`).

    Outputs: the judged output and ``z``; input ``r``.

    Parameters
    ----------
    model : LinearModel
        The plant.
    law : PID or (Kp, Ki, Kd)
        The gains.
    **options
        ``sensor``, ``actuator``, ``output``, ``input_derivatives`` and ``integral`` of
        :func:`pid_loop`; others raise TypeError.

    Returns
    -------
    control.StateSpace
    """
    return pid_loop(model, law, **options).to_statespace()


# ============================================================ inertial actuators (P)
def inertial_loop(model: LinearModel, gain: float, *, actuator: str, velocity_weights,
                  rigid, mean_radius: float, rows: dict[str, tuple[np.ndarray, float]],
                  kind: str = "velocity", sensing: str = "absolute",
                  bandwidth_hz: float = 100.0, acceleration_gain: float = 1.0) -> ClosedLoop:
    """The P loop through an inertially acting actuator (see the module notes).

    Parameters
    ----------
    model : LinearModel
        The plant on the coordinates of the loop (e.g. a modal model), its actuator
        input acting through B2 = -M r only.
    gain : float
        The signed gain g of u = g s (rad/s per m/s: -Kp for negative feedback).
    actuator : str
        The actuated input (e.g. ``"theta"``).
    velocity_weights : ndarray, shape (n,)
        w of the sensed velocity w . q' (SI: m/s of sensed velocity per unit of q').
    rigid : ndarray, shape (n,)
        r: the coordinates of a unit rigid motion of the actuator (M r = -B2 column),
        SI (units of q per rad of the joint).
    mean_radius : float
        x-bar = w . r of the absolute sensing (m per rad for a joint).
    rows : dict of str to (ndarray, float)
        Outputs wanted: name -> (weights c on q'' and the factor x of the actuator
        acceleration, y = c . q'' + x theta'') for ``"sensor"`` accelerations, and for the
        names ending in ``"_displacement"`` weights on q.
    kind : {"velocity", "velocity_loop", "acceleration"}
        The actuator model.
    sensing : {"absolute", "relative"}
        The sensed velocity.
    bandwidth_hz : float
        f_v of ``"velocity_loop"``, Hz.
    acceleration_gain : float
        k of ``"acceleration"``, 1/s.

    Returns
    -------
    ClosedLoop
        State [q, q'] (``"velocity"``) or [q, q', theta'] (the others); rows as asked
        plus ``speed`` (theta', rad/s); ``entry`` carries the switch-on jump. The verdict
        allows a neutral pole (the motor speed may settle at a non-zero value).
    """
    if kind not in ACTUATORS[1:]:
        raise ResvibError(f"actuator = {kind!r}: must be one of {', '.join(ACTUATORS[1:])}")
    if sensing not in SENSINGS:
        raise ResvibError(f"sensing = {sensing!r}: must be one of {', '.join(SENSINGS)}")
    column = model.input_index(actuator)
    if np.any(model.B0[:, column]) or np.any(model.B1[:, column]):
        raise ResvibError(f"actuator {actuator!r}: acts through B0 or B1; an inertial actuator "
                          "needs an input acting through B2 = -M r only")
    if not model.is_modal:
        raise ResvibError("inertial_loop: needs the plant in modal coordinates (M = I, K and "
                          "C diagonal): use LinearModel.modal()")
    g = check_finite("gain", gain)
    r, w = np.asarray(rigid, float), np.asarray(velocity_weights, float)
    m = model.n_dof
    omega2, damping = np.diag(model.K), np.diag(model.C)
    sigma = 1.0 if sensing == "absolute" else 0.0
    xbar = float(mean_radius)
    eye = np.eye(m)
    free = np.hstack([-np.diag(omega2), -np.diag(damping)])  # q'' without the joint term
    if kind == "velocity":
        # theta' = g (w^T q' + sigma xbar theta')  =>  theta' = kappa w^T q'
        denominator = 1.0 - g * sigma * xbar
        if abs(denominator) < 1e-12:
            raise ResvibError(f"gain = {abs(g)}: 1 + Kp x-bar = 0, singular loop")
        kappa = g / denominator
        # q'' = free - r theta'',  theta'' = kappa w^T q''  =>  (I + kappa r w^T) q'' = free
        lhs = eye + kappa * np.outer(r, w)
        if abs(1.0 + kappa * (w @ r)) < 1e-12:
            raise ResvibError(f"gain = {abs(g)}: the effective mass I + kappa r w^T "
                              "is singular")
        accel = np.linalg.solve(lhs, free)  # q'' = accel @ X
        a = np.zeros((2 * m, 2 * m))
        a[:m, m:] = eye
        a[m:] = accel
        theta_dd = kappa * (w @ accel)
        speed_row = np.concatenate([np.zeros(m), kappa * w])
        # switch-on jump: theta'+ = kappa w^T q'+,  q'+ = q'- - r theta'+
        jump = kappa / (1.0 + kappa * (w @ r))
        entry = np.eye(2 * m)
        entry[m:, m:] -= jump * np.outer(r, w)
        states = tuple(f"{q}" for q in model.coordinate_names) + tuple(
            f"{q}_dot" for q in model.coordinate_names)
        q_rows = (np.hstack([eye, np.zeros((m, m))]), accel)
    else:
        if kind == "acceleration":
            alpha, beta = check_finite("acceleration_gain", acceleration_gain), 0.0
        else:
            alpha = beta = 2.0 * math.pi * check_positive("bandwidth_hz", bandwidth_hz)
        # theta'' = alpha g (w^T q' + sigma xbar theta') - beta theta'
        theta_dd = np.concatenate([np.zeros(m), alpha * g * w,
                                   [alpha * g * sigma * xbar - beta]])
        a = np.zeros((2 * m + 1, 2 * m + 1))
        a[:m, m:2 * m] = eye
        a[m:2 * m, :2 * m] = free
        a[m:2 * m] -= np.outer(r, theta_dd)
        a[2 * m] = theta_dd
        speed_row = np.zeros(2 * m + 1)
        speed_row[-1] = 1.0
        entry = np.zeros((2 * m + 1, 2 * m))
        entry[:2 * m] = np.eye(2 * m)
        states = tuple(f"{q}" for q in model.coordinate_names) + tuple(
            f"{q}_dot" for q in model.coordinate_names) + (f"{actuator}_dot",)
        q_rows = (np.hstack([eye, np.zeros((m, m + 1))]), a[m:2 * m])
    out = {"speed": speed_row}
    for name, (weights, factor) in rows.items():
        weights = np.asarray(weights, float)
        if name.endswith("_displacement"):
            out[name] = weights @ q_rows[0]
        else:
            out[name] = weights @ q_rows[1] + factor * theta_dd
    law = PID(-g)
    verdict = continuous_stability(np.linalg.eigvals(a), allow_neutral=True)
    return ClosedLoop(a, np.zeros(a.shape[0]), out, {}, states, entry, verdict, law, kind)
