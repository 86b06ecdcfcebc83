"""One sampled loop: a controller inside the time step of any LinearModel.

A :class:`SampledLoop` is a plant (a LinearModel), an actuator (one of its inputs, or a
load vector per case for many actuator positions at once), a sensor (weights on the
coordinates), a control law (:class:`~resvib.control.pid.PID`, or a state feedback
:class:`~resvib.control.pid.StateFeedback`), a sample time and a
scheme, plus optional disturbance inputs. Every sample m the controller reads the sensor
of the previous sample n = m - 1 (a one-sample delay, thesis Figure 2.13):

    e_m = r_m - s_n,   S_m = S_n + e_m dt,
    z_m = Kp e_m + Ki S_m + Kd (e_m - e_n)/dt + Kff r_m        (D on the error)

and the actuator load of the step n -> m is f_m = B0 z_m + B1 z'_m + B2 z''_m with the
derivatives by backward differences (``input_derivatives``; the thesis' chain runs with
B0 only), plus the disturbance loads. Schemes:

``"newmark"``
    Newmark's method (eq. 2.36-2.38, eq. 2.37 corrected) with decay factor ``gamma``,
    the load at the step end; the effective stiffness factored once. On a plant in
    modal coordinates the step is applied mode by mode.
``"exact"``
    The sampled loads held between samples — ``hold="linear"`` (the load history
    Newmark's step assumes, a first-order hold) or ``"zero"`` (a zero-order hold) — and
    the plant integrated exactly: mode by mode in closed form (phi-functions) for a modal
    plant, by the matrix exponential of the augmented plant otherwise (small models).

The scheme is linear, so one step is a linear map X_m = Phi X_n + Gamma r_m on the
loop state X = [plant state, S, d, z_n, z_{n-1}, z_{n-2}] (d the previous error, or
sensor value for D on the measurement); :meth:`SampledLoop.one_step_map` builds Phi from
the step itself and :meth:`SampledLoop.stability` its spectral radius: the stability of
what really runs. The chain PID (Tables 2.4-2.5), the cantilever's digital loop
(Tables 2.7-2.8, batched over actuator positions) and the link's thesis scheme are three
ways of constructing a SampledLoop. This room imports the model, signals, response and
the solvers' sampled-data steps (:mod:`resvib.solvers.sampled`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from ..errors import ResvibError, check_finite, check_nonnegative, check_positive
from ..model import LinearModel
from ..motion import step_pulse
from ..names import SAMPLED_SCHEMES
from ..response import Response
from ..signals import PiecewisePolynomial, time_grid
from ..solvers.sampled import HOLDS, MapSteps, discretise
from .pid import PID, StateFeedback, as_pid
from .stability import Stability, discrete_stability

__all__ = ["HOLDS", "PULSE_STEPS", "SCHEMES", "LoopResponse", "SampledLoop", "default_dt",
           "step_reference"]

#: Schemes of the loop.
SCHEMES = SAMPLED_SCHEMES
#: Number of steps of the unit-area velocity pulse that stands for a unit step.
PULSE_STEPS = 4
#: Loop states up to which a run uses the dense one-step map (the step itself beyond).
_DENSE_RUN_STATES = 200


def default_dt(model: LinearModel) -> float:
    """Default step: min(1 ms, 1/(20 f_max)) with f_max the highest f_n, s.

    Parameters
    ----------
    model : LinearModel

    Returns
    -------
    float
        The step, s.
    """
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


# ================================================================ the loop
@dataclass(frozen=True, eq=False)
class LoopResponse(Response):
    """Closed-loop time response: a :class:`~resvib.response.Response` plus the loop.

    Attributes
    ----------
    reference, error, actuator, sensor : ndarray, shape (N,)
        r(t_k), e_k = r_k - s_{k-1}, the actuator signal z_k (m for the chain's base, N
        for a force) and s_k, at the sample times.
    law : PID or StateFeedback
        The control law.
    dt : float
        Time step, s.
    """

    reference: np.ndarray = field(default=None, repr=False)
    error: np.ndarray = field(default=None, repr=False)
    actuator: np.ndarray = field(default=None, repr=False)
    sensor: np.ndarray = field(default=None, repr=False)
    law: PID = field(default=None)
    dt: float = 0.0

    @property
    def gains(self) -> tuple[float, float, float]:
        """(Kp, Ki, Kd), in the units of the loop (see :mod:`resvib.control.pid`)."""
        return self.law.gains

    def _signals(self):
        """The plant's outputs and the sensed signal; the reference and the plant's inputs
        (the actuator among them)."""
        outputs, inputs = super()._signals()
        return outputs | {"sensor": (self.sensor, "")}, {"reference": (self.reference, "")
                                                          } | inputs


@dataclass(frozen=True, eq=False)
class SampledLoop:
    """A controller sampled inside the time step of a LinearModel (see the module notes).

    Parameters
    ----------
    plant : LinearModel
        The plant (SI units); C = 0 is allowed.
    law : PID, StateFeedback or (Kp, Ki, Kd)
        The control law (a state feedback reads q and q' of the previous sample).
    dt : float, optional
        Sample and integration step, s; default :func:`default_dt`.
    actuator : str, optional
        The input the controller drives (default: the only input); ignored for the
        load vector when ``actuator_loads`` is given.
    actuator_loads : array_like, shape (n,) or (cases, n), optional
        The actuator's load vector B0 per unit signal (N per unit of the actuator
        signal), one row per case (many actuator positions at once; B1 = B2 = 0).
    sensor : str or sequence of float
        See :meth:`LinearModel.weights`; default ``"average"``.
    scheme : {"newmark", "exact"}
        See the module notes.
    gamma : float
        Newmark decay factor >= 0, dimensionless (0: average acceleration).
    hold : {"linear", "zero"}
        Load hold of the exact scheme.
    input_derivatives : bool
        The actuator acts through B0 z + B1 z' + B2 z'' (True) or B0 only.
    disturbance : str, optional
        A plant input driven by an external signal in :meth:`run` (e.g. a tip pulse).
    sensor_feedthrough : float or array_like, optional
        A static term added to the sensed signal per unit actuator signal of the
        previous sample (the residual flexibility of truncated modes, sensor units per
        unit of the actuator signal: m/N for a force), per case.
    """

    plant: LinearModel
    law: PID | StateFeedback
    dt: float | None = None
    actuator: str | None = None
    actuator_loads: np.ndarray | None = None
    sensor: str | Sequence[float] = "average"
    scheme: str = "newmark"
    gamma: float = 0.0
    hold: str = "linear"
    input_derivatives: bool = True
    disturbance: str | None = None
    sensor_feedthrough: float | np.ndarray = 0.0
    _cache: dict = field(default_factory=dict, init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        set_(self, "law", as_pid(self.law))
        set_(self, "dt", default_dt(self.plant) if self.dt is None
             else check_positive("dt", self.dt))
        set_(self, "gamma", check_nonnegative("gamma", self.gamma))
        if self.scheme not in SCHEMES:
            raise ResvibError(f"scheme = {self.scheme!r}: must be one of {', '.join(SCHEMES)}")
        if self.hold not in HOLDS:
            raise ResvibError(f"hold = {self.hold!r}: must be one of {', '.join(HOLDS)}")
        if self.scheme == "newmark" and self.hold != "linear":
            raise ResvibError("hold: only the exact scheme takes a hold (Newmark's load is "
                              "linear between samples)")
        plant, n = self.plant, self.plant.n_dof
        if self.actuator_loads is None:
            column = self._actuator_column()
            b = [np.array(m[:, column]) for m in (plant.B0, plant.B1, plant.B2)]
            if not self.input_derivatives:
                b[1], b[2] = np.zeros(n), np.zeros(n)
        else:
            loads = np.array(self.actuator_loads, dtype=float)
            if loads.ndim == 1:
                loads = loads[None, :]
            if loads.ndim != 2 or loads.shape[1] != n or not np.all(np.isfinite(loads)):
                raise ResvibError(f"actuator_loads has shape {loads.shape}: must be (cases, "
                                  f"{n}) finite loads")
            b = [loads.T if loads.shape[0] > 1 else loads[0], None, None]
            b[1] = np.zeros_like(b[0])
            b[2] = np.zeros_like(b[0])
        set_(self, "_b", tuple(b))
        set_(self, "_w", plant.weights(self.sensor))
        feed = np.asarray(self.sensor_feedthrough, dtype=float)
        if not np.all(np.isfinite(feed)):
            raise ResvibError("sensor_feedthrough: must be finite")
        set_(self, "_feed", feed)
        if self.disturbance is not None:
            set_(self, "_d", np.array(plant.B0[:, plant.input_index(self.disturbance)]))

    def _actuator_column(self) -> int:
        plant = self.plant
        if self.actuator is None:
            if plant.n_inputs != 1:
                raise ResvibError(
                    f"actuator = None: the model has {plant.n_inputs} inputs "
                    f"{list(plant.input_names)}; name the one the controller drives")
            return 0
        return plant.input_index(self.actuator)

    # ------------------------------------------------------------------ structure
    @property
    def cases(self) -> int:
        """Number of actuator cases (1 unless ``actuator_loads`` has several rows)."""
        return 1 if self._b[0].ndim == 1 else self._b[0].shape[1]

    @property
    def discretisation(self):
        """The plant step (cached): Newmark or the exact maps, mode by mode if modal."""
        if "plant" not in self._cache:
            self._cache["plant"] = discretise(self.plant, self.dt, self.scheme, self.gamma,
                                              self.hold)
        return self._cache["plant"]

    @property
    def size(self) -> int:
        """Length of the loop state [plant state, S, d, z_n, z_{n-1}, z_{n-2}]."""
        return self.discretisation.size + 5

    def active_states(self) -> np.ndarray:
        """Indices of the states that take part in the loop dynamics.

        S is left out when Ki = 0 (it accumulates but feeds nothing back: an
        eigenvalue 1 of a mode that no output sees), d when Kd = 0, and the actuator
        history beyond what the loads of the scheme use.

        Returns
        -------
        ndarray of int
        """
        plant = self.discretisation
        base = plant.size
        keep = list(range(base))
        b1, b2 = (np.any(v) for v in self._b[1:])
        if self.law.ki != 0.0:
            keep.append(base)
        if self.law.kd != 0.0:
            keep.append(base + 1)
        previous = plant.uses_previous_load
        if b1 or b2 or previous or np.any(self._feed):
            keep.append(base + 2)
        if b2 or (b1 and previous):
            keep.append(base + 3)
        if b2 and previous:
            keep.append(base + 4)
        return np.array(keep)

    # ------------------------------------------------------------------ the step
    def _load(self, z, z1, z2, b0, b1, b2):
        dt = self.dt

        def times(b, value):
            return np.multiply.outer(b, value) if b.ndim == 1 else b * value

        return times(b0, z) + times(b1, (z - z1) / dt) + times(b2, (z - 2.0 * z1 + z2) / dt**2)

    def _step(self, x, r_next, b, feed, dist_prev=None, dist_next=None, f_prev=None):
        """X_{n+1} from X_n and r(t_{n+1}); X may be (size,) or (size, k) columns.

        ``f_prev``: the load at t_n where the caller has it (the previous step's f_next:
        the same numbers, since X_n holds that step's z, z1 and z2), else computed."""
        plant = self.discretisation
        base = plant.size
        law, dt = self.law, self.dt
        inner = x[:base]
        integral0, d0, z1, z2, z3 = (x[base + i] for i in range(5))
        q, qd = plant.kinematics(inner)
        s_n = self._w @ q
        if np.any(feed):
            s_n = s_n + feed * z1
        e = r_next - s_n
        integral = integral0 + e * dt
        if law.derivative == "error":
            d_new = e
            rate = (e - d0) / dt
        else:
            d_new = s_n
            rate = -(s_n - d0) / dt
        z = law.command(e, integral, rate, r_next, q, qd)
        f_next = self._load(z, z1, z2, *b)
        if dist_next is not None:
            f_next = f_next + dist_next
        if not plant.uses_previous_load:
            f_prev = None
        elif f_prev is None:
            f_prev = self._load(z1, z2, z3, *b)
            if dist_prev is not None:
                f_prev = f_prev + dist_prev
        inner_next = plant.advance(inner, f_prev, f_next)

        def row(value):
            return np.reshape(value, (1,) + np.shape(value))

        return np.concatenate([inner_next, row(integral), row(d_new), row(z), row(z1),
                               row(z2)]), f_next

    def _case(self, index: int):
        """(b0, b1, b2) and the sensor feedthrough of one case."""
        b = tuple(v if v.ndim == 1 else v[:, index] for v in self._b)
        feed = self._feed if self._feed.ndim == 0 else self._feed[index]
        return b, feed

    def one_step_map(self, case: int = 0) -> tuple[np.ndarray, np.ndarray]:
        """(Phi, Gamma) of one case, X_{n+1} = Phi X_n + Gamma r_{n+1} (no disturbance).

        Parameters
        ----------
        case : int
            The actuator case (a row of ``actuator_loads``).

        Returns
        -------
        Phi : ndarray, shape (size, size)
            The one-step map, SI (dimensionless on like-unit entries).
        Gamma : ndarray, shape (size,)
            The reference's column, SI (state units per unit of reference).
            Both on the state [plant state, S, d, z_n, z_{n-1}, z_{n-2}], the plant state
            [q, q', q''] for Newmark on a general plant, [q, q'] otherwise.
        """
        b, feed = self._case(case)
        size = self.size
        phi, _ = self._step(np.eye(size), np.zeros(size), b, feed)
        gamma, _ = self._step(np.zeros(size), 1.0, b, feed)
        return phi, gamma

    def stability(self, modes: int | None = None) -> Stability | list[Stability]:
        """The spectral radius of the one-step map: stability of what runs.

        Parameters
        ----------
        modes : int, optional
            For a modal plant, solve the eigenvalue problem on the ``modes`` lowest modes
            only, with the quasi-static response of the others to the actuator added to
            the sensed signal (residual flexibility) and their own multipliers kept at
            their open-loop radius (a lower bound). With 32 modes this matches the full
            eigenvalue problem to 1e-8 or better for the cantilever, at a fraction of the
            cost. None solves the whole loop.

        Returns
        -------
        Stability or list of Stability
            One per case (a list when there are several). ``worst_mode`` is the mode
            (1-based) whose open-loop multiplier lies nearest the worst one (within 0.1), 0
            for a pole of the controller (modal plants only).
        """
        loop = self
        plant = self.discretisation
        floor = None
        if modes is not None and not isinstance(plant, MapSteps):
            raise ResvibError("modes: a truncated stability check needs a modal plant")
        modal = isinstance(plant, MapSteps) and plant.modal
        if modal:
            open_loop = plant.open_loop_eigenvalues()
            kept = plant.n if modes is None else min(int(modes), plant.n)
            if kept < plant.n:
                loop, floor = self._truncated(kept)
        results = []
        for case in range(self.cases):
            phi, _ = loop.one_step_map(case)
            keep = loop.active_states()
            eig = np.linalg.eigvals(phi[np.ix_(keep, keep)])
            index = int(np.argmax(np.abs(eig)))
            worst = complex(eig[index])
            mode = None
            if modal:
                distance = np.min(np.abs(worst - open_loop[:kept]), axis=1)
                nearest = int(np.argmin(distance))
                mode = nearest + 1 if distance[nearest] <= 0.1 else 0
                if floor is not None and abs(worst) < floor[0]:
                    worst, mode = floor[1], floor[2]
                    eig = np.append(eig, worst)
            results.append(discrete_stability(eig, self.dt, mode))
        return results[0] if self.cases == 1 else results

    def _truncated(self, kept: int):
        """The loop on the ``kept`` lowest modes with residual flexibility, and the floor
        (radius, multiplier, mode) of the modes left out."""
        plant = self.plant
        omega2 = np.diag(plant.K)
        b0 = self._b[0]
        rows = b0 if b0.ndim == 1 else b0.T
        residual = np.atleast_2d(rows)[:, kept:] @ (self._w[kept:] / omega2[kept:])
        sub = LinearModel(
            np.eye(kept), plant.C[:kept, :kept], plant.K[:kept, :kept], B0=plant.B0[:kept],
            input_names=plant.input_names, output_matrix=plant.output_matrix[:, :kept],
            output_names=plant.output_names, name=f"{plant.name} (first {kept})")
        loads = np.atleast_2d(rows)[:, :kept]
        loop = SampledLoop(sub, self.law, self.dt, actuator_loads=loads,
                           sensor=self._w[:kept], scheme=self.scheme, gamma=self.gamma,
                           hold=self.hold, input_derivatives=False,
                           sensor_feedthrough=residual if residual.size > 1 else residual[0])
        open_loop = self.discretisation.open_loop_eigenvalues()
        radii = np.max(np.abs(open_loop), axis=1)
        j = kept + int(np.argmax(radii[kept:]))
        worst = complex(open_loop[j][int(np.argmax(np.abs(open_loop[j])))])
        return loop, (float(radii[j]), worst, j + 1)

    # ------------------------------------------------------------------ runs
    def _grid(self, t_end: float) -> np.ndarray:
        n = self.plant.n_dof
        return time_grid(check_positive("t_end", t_end), self.dt,
                         bytes_per_sample=8.0 * (4 + 3 * n + self.plant.n_inputs))

    def _disturbance_loads(self, disturbance, times):
        if disturbance is None:
            return None
        if self.disturbance is None:
            raise ResvibError("disturbance: the loop has no disturbance input (give "
                              "disturbance=NAME when building it)")
        values = np.asarray(disturbance, dtype=float)
        if values.shape != times.shape or not np.all(np.isfinite(values)):
            raise ResvibError(f"disturbance: must give {times.size} finite samples on the "
                              f"time grid, got shape {values.shape}")
        return values

    def histories(self, t_end: float, *, output: str | None = None, reference=None,
                  disturbance=None, pulse_steps: int = PULSE_STEPS):
        """Output and actuator histories of every case at once, from rest.

        Parameters
        ----------
        t_end : float
            Run length, s (grid 0, dt, ..., t_end).
        output : str, optional
            The judged output (default the plant's last).
        reference, disturbance, pulse_steps
            See :meth:`run`.

        Returns
        -------
        (time, y, z) : ndarrays
            Times (N,), s; the output (cases, N) and the actuator signal (cases, N).
        """
        times = self._grid(t_end)
        r = _sample_reference(reference, times, self.dt, pulse_steps)
        w = self._disturbance_loads(disturbance, times)
        row = self.plant.output_row(output)
        plant = self.discretisation
        cases = self.cases
        n = self.plant.n_dof
        start = np.zeros(self.size)
        start[: plant.size] = plant.initial(np.zeros(n), np.zeros(n),
                                            np.zeros(n) if w is None else self._d * w[0])
        if self.law.derivative == "error":
            start[plant.size + 1] = r[0]
        x = np.repeat(start[:, None], cases, axis=1)
        y = np.zeros((cases, times.size))
        z = np.zeros((cases, times.size))
        feed = self._feed
        load = None  # the previous step's f_next: this step's f_prev
        for k in range(1, times.size):
            dist_prev = None if w is None else (self._d * w[k - 1])[:, None]
            dist_next = None if w is None else (self._d * w[k])[:, None]
            x, load = self._step(x, r[k], self._b, feed, dist_prev, dist_next, load)
            q, _ = plant.kinematics(x[: plant.size])
            y[:, k] = row @ q
            z[:, k] = x[plant.size + 2]
        return times, y, z

    def run(self, t_end: float, *, reference=None, disturbance=None,
            initial_state: Sequence[float] | None = None,
            pulse_steps: int = PULSE_STEPS) -> LoopResponse:
        """The closed-loop response of one case on the grid 0, dt, ..., t_end.

        Parameters
        ----------
        t_end : float
            Simulated time, s.
        reference : None, number, motion profile, PiecewisePolynomial, callable or array
            r(t), in the sensor's units (m for the chain). None: a unit step approximated
            by a unit-area trapezoidal velocity pulse ``pulse_steps`` steps long (Figure
            2.14); a number: that step height.
        disturbance : array_like, optional
            Samples of the disturbance input on the grid, in that input's unit (N for a
            force; its load acts through the plant's B0 column of that input, linear
            between samples).
        initial_state : array_like, shape (2n,), optional
            [q, q'] at t = 0, SI (m or rad, and per s); default rest.
        pulse_steps : int
            Length of the default step pulse, steps.

        Returns
        -------
        LoopResponse
            ``method`` names the scheme; ``inputs`` holds z in the actuator column.
        """
        if self.cases != 1:
            raise ResvibError(f"run: the loop has {self.cases} actuator cases; use "
                              "histories() for all of them")
        if isinstance(pulse_steps, bool) or not isinstance(pulse_steps, (int, np.integer)) \
                or pulse_steps < 1:
            raise ResvibError(f"pulse_steps = {pulse_steps!r}: must be an integer >= 1")
        times = self._grid(t_end)
        r = _sample_reference(reference, times, self.dt, int(pulse_steps))
        w = self._disturbance_loads(disturbance, times)
        plant, n = self.discretisation, self.plant.n_dof
        if initial_state is None:
            q0, qd0 = np.zeros(n), np.zeros(n)
        else:
            x0 = np.asarray(initial_state, dtype=float).reshape(-1)
            if x0.shape != (2 * n,) or not np.all(np.isfinite(x0)):
                raise ResvibError(f"initial_state: must be {2 * n} finite numbers [q, q']")
            q0, qd0 = x0[:n], x0[n:]
        b, feed = self._case(0)
        f0 = np.zeros(n) if w is None else self._d * w[0]
        states = np.empty((times.size, self.size))
        loads = np.empty((times.size, n))
        start = np.zeros(self.size)
        start[: plant.size] = plant.initial(q0, qd0, f0)
        s0 = self._w @ q0
        start[plant.size + 1] = (r[0] - s0) if self.law.derivative == "error" else s0
        states[0], loads[0] = start, f0
        if w is None and self.size <= _DENSE_RUN_STATES:
            phi, gam = self.one_step_map()
            x = states[0]
            for k in range(1, times.size):
                x = phi @ x + gam * r[k]
                states[k] = x
            z = states[:, plant.size + 2]
            loads[1:] = self._load(z[1:], z[:-1], np.concatenate([[0.0], z[:-2]]), *b).T
        else:
            x = states[0]
            for k in range(1, times.size):
                dist_prev = None if w is None else self._d * w[k - 1]
                dist_next = None if w is None else self._d * w[k]
                x, loads[k] = self._step(x, r[k], b, feed, dist_prev, dist_next,
                                         loads[k - 1] if k > 1 else None)
                states[k] = x
        inner = states[:, : plant.size].T
        q, qd = plant.kinematics(inner)
        qdd = plant.accelerations(inner, loads.T)
        z = states[:, plant.size + 2]
        s = q.T @ self._w
        e = np.empty_like(r)
        e[0] = r[0] - s[0]
        e[1:] = r[1:] - s[:-1]
        inputs = np.zeros((times.size, self.plant.n_inputs))
        if self.actuator_loads is None:
            inputs[:, self._actuator_column()] = z
        if w is not None:
            inputs[:, self.plant.input_index(self.disturbance)] = w
        method = f"{self.scheme}-{self.law.__class__.__name__.lower()}"
        return LoopResponse(times, q.T, qd.T, np.asarray(qdd).T, inputs, self.plant, method,
                            reference=r, error=e, actuator=z, sensor=s, law=self.law,
                            dt=self.dt)
