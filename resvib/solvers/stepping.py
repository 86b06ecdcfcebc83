"""Time-stepping integrators for a LinearModel: RK4, Newmark and CVODES.

Every integrator has the signature ``(model, inputs, timepts, initial_state=None,
**options) -> Response`` and is registered in :data:`INTEGRATORS`, from which
:func:`resvib.solvers.simulate` dispatches. ``timepts`` is a uniform, increasing grid
(s); the step is ``timepts[1] - timepts[0]``. ``initial_state`` is ``[q, q']`` at
``timepts[0]`` (default rest at q = 0). The returned :class:`~resvib.response.Response`
carries q, q', the accelerations q'' = M^-1 (u - C q' - K q) from the equation of
motion at every sample (u from :func:`resvib.signals.forcing`), computed when first asked for
(:class:`~resvib.solvers.common.Accelerations`), and the input signals w at the samples.

``rk4``
    Classical fourth-order Runge-Kutta (thesis eq. 2.32-2.33) on x = [q, q'],
    x' = A x + [0; M^-1 u(t)]. One step is a CasADi function of
    (x_n, u(t_n), u(t_n + h/2), u(t_{n+1})); the whole run is one call of its
    ``mapaccum``. The forcing is sampled at the three times of each step (the end of a
    step takes the left limit, so a jump of u at a grid point is seen by the step
    after it, as by the exact solution). Fourth order where u is smooth over each step.
``newmark``
    Newmark's method (thesis eq. 2.36-2.38, with the velocity update of eq. 2.37
    corrected to q'_{n+1} = q'_n + a6 q''_n + a7 q''_{n+1}) with amplitude decay factor
    ``gamma``: alpha = (1 + gamma)^2 / 4, delta = 1/2 + gamma. ``gamma = 0`` (the
    default) is the average-acceleration rule, second order and non-dissipative;
    ``gamma > 0`` damps the high frequencies and is first order. Solved for the
    displacement increment with the effective stiffness factored once (banded
    Cholesky), in :mod:`resvib.solvers.newmark`, which also explains its round-off.
``cvodes``
    SUNDIALS CVODES (BDF, through CasADi) with tight tolerances, the forcing an
    explicit CasADi expression of time built from the inputs' piecewise polynomials
    (or the cycloid formulas). The run is split at the input breaks so that no step
    straddles a discontinuity of the forcing or its derivatives.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import TYPE_CHECKING

import numpy as np

from ..errors import ResvibError, check_positive
from ..model import LinearModel
from ..motion import CycloidalProfile
from ..parallel import checkpoint, interruptible
from ..response import Response
from ..signals import InputSignal, PiecewisePolynomial, forcing, input_signals
from .common import (
    bandwidth,
    check_options,
    factor_spd,
    initial_state_of,
    lazy_accelerations,
    uniform_grid,
)
from .newmark import newmark, newmark_coefficients, newmark_update

if TYPE_CHECKING:  # CasADi is imported where it is used: the closed form never loads it
    import casadi as ca

__all__ = ["INTEGRATORS", "check_rk4_step", "cvodes", "factor_spd", "newmark",
           "newmark_coefficients", "rk4_amplification",
           "newmark_update", "rk4", "rk4_update"]

# --------------------------------------------------------------------------- helpers
_check_options = check_options
_uniform_grid = uniform_grid
_initial = initial_state_of
_bandwidth = bandwidth


def _response(
    model: LinearModel,
    signals: list[InputSignal],
    times: np.ndarray,
    q: np.ndarray,
    qd: np.ndarray,
    method: str,
) -> Response:
    """The Response, its accelerations computed when asked (sparse, extended K q)."""
    if signals:
        w = np.column_stack([s.derivative(0, times) for s in signals])
    else:
        w = np.zeros((times.size, 0))
    return Response(times, q, qd, lazy_accelerations(model, signals, times, q, qd), w, model,
                    method)


# ------------------------------------------------------------------------------ RK4
def rk4(
    model: LinearModel,
    inputs: Mapping[str, object] | None,
    timepts,
    initial_state=None,
    **options,
) -> Response:
    """Classical fourth-order Runge-Kutta on a uniform grid (thesis eq. 2.32-2.33).

    Parameters
    ----------
    model : LinearModel
        M q'' + C q' + K q = B0 w + B1 w' + B2 w'' (SI units).
    inputs : mapping of input name to signal, or None
        Motion profiles, PiecewisePolynomials or constants (m, rad, N ...); missing
        inputs are 0.
    timepts : array_like, shape (N,)
        Uniform increasing output times, s; the step is ``timepts[1] - timepts[0]``.
    initial_state : array_like, shape (2n,), optional
        [q, q'] at ``timepts[0]`` (m and m/s, or rad and rad/s); default zeros.
    **options
        None accepted.

    Returns
    -------
    Response
        ``method = "rk4"``.

    Raises
    ------
    ResvibError
        For an option, a non-uniform grid, a bad initial state or an unknown input.

    Notes
    -----
    x = [q, q'], x' = f(x, u) = A x + [0; M^-1 u]. With k1 = f(x_n, u(t_n)),
    k2 = f(x_n + h k1/2, u(t_n + h/2)), k3 = f(x_n + h k2/2, u(t_n + h/2)),
    k4 = f(x_n + h k3, u(t_{n+1})): x_{n+1} = x_n + h (k1 + 2 k2 + 2 k3 + k4)/6.
    """
    _check_options("rk4", options, ())
    times, h = _uniform_grid(timepts)
    check_rk4_step(model, h)
    q0, qd0 = _initial(model, initial_state)
    signals = input_signals(model, inputs)
    n = model.n_dof
    steps = times.size - 1

    u_start = forcing(model, signals, times)  # right-continuous: u(t_n^+), all samples
    u_mid = forcing(model, signals, times[:-1] + 0.5 * h)
    u_end = forcing(model, signals, np.nextafter(times[1:], -np.inf))  # u(t_{n+1}^-)

    step = _rk4_step(model, h)
    x0 = np.concatenate([q0, qd0])
    # blocks of _RK4_BLOCK steps, each one call of a mapaccum: the same steps in the same
    # order as one mapaccum of the whole run, but built in milliseconds (CasADi took
    # 10 s to build one of 3e6 steps, deaf to signals) and interruptible between blocks
    x = np.empty((steps + 1, 2 * n))
    x[0] = x0
    runs: dict[int, object] = {}
    with interruptible():  # CasADi turns a Ctrl-C in its loop into a RuntimeError
        for lo in range(0, steps, _RK4_BLOCK):
            hi = min(lo + _RK4_BLOCK, steps)
            if hi - lo not in runs:
                runs[hi - lo] = step.mapaccum(hi - lo)
            try:
                block = runs[hi - lo](x[lo], u_start[lo:hi].T, u_mid[lo:hi].T, u_end[lo:hi].T)
            except RuntimeError:
                checkpoint()  # a signal: raised as one (SIGTERM, SIGINT), not as an error
                raise
            x[lo + 1:hi + 1] = np.asarray(block).T
    return _response(model, signals, times, x[:, :n], x[:, n:], "rk4")


#: RK4 steps per CasADi call (dimensionless count).
_RK4_BLOCK = 2048


def rk4_amplification(z: np.ndarray) -> np.ndarray:
    """The amplification abs(R(z)) of classical Runge-Kutta, R = 1 + z + z^2/2 + z^3/6 + z^4/24.

    Parameters
    ----------
    z : array_like
        lambda h (complex), dimensionless.

    Returns
    -------
    ndarray
        abs(R(z)), dimensionless; above 1 the step amplifies that mode.
    """
    z = np.asarray(z, dtype=complex)
    return np.abs(1 + z * (1 + z * (1 / 2 + z * (1 / 6 + z / 24))))


def check_rk4_step(model: LinearModel, h: float) -> None:
    """Refuse an RK4 step outside the method's stability region for the model's modes.

    Every state eigenvalue lambda must give |R(lambda h)| <= 1 (for an undamped mode
    h omega <= 2 sqrt(2) = 2.83; for a real one h |lambda| <= 2.79).

    Parameters
    ----------
    model : LinearModel
    h : float
        Step, s.

    Raises
    ------
    ResvibError
        Naming the step, the fastest mode and the largest stable step.
    """
    lam = (_fastest_undamped(model) if model.is_sparse
           else np.linalg.eigvals(model.state_matrix()))
    lam = lam[np.abs(lam) > 0]
    if lam.size == 0:
        return
    growth = rk4_amplification(lam * h)
    if np.all(growth <= 1.0 + 1e-12):
        return
    worst = lam[int(np.argmax(growth))]
    # the largest stable step along the worst eigenvalue's ray (bisection on h)
    lo, hi = 0.0, h
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        ok = np.all(rk4_amplification(lam * mid) <= 1.0 + 1e-12)
        lo, hi = (mid, hi) if ok else (lo, mid)
    raise ResvibError(
        f"dt = {h:g} s: outside RK4's stability region for the mode at |lambda| = "
        f"{abs(worst):.4g} 1/s ({abs(worst) / (2 * np.pi):.4g} Hz; h |lambda| = "
        f"{h * abs(worst):.3g}, the bound is about 2.8): use dt <= {lo:.3g} s, or "
        "method newmark (unconditionally stable) or exact")


def _fastest_undamped(model: LinearModel) -> np.ndarray:
    """i omega_max of a sparse model (its fastest undamped mode), 1/s."""
    import scipy.sparse.linalg

    value = scipy.sparse.linalg.eigsh(model.K, k=1, M=model.M, which="LA",
                                      return_eigenvectors=False)
    return np.array([1j * np.sqrt(max(float(value[0]), 0.0))])


def _rk4_step(model: LinearModel, h: float) -> ca.Function:
    """CasADi function x_{n+1} = step(x_n, u_n, u_{n+1/2}, u_{n+1}) for step h (s)."""
    import casadi as ca

    n = model.n_dof
    a = ca.DM(model.state_matrix())
    minv = ca.DM(np.linalg.inv(model.dense_matrices()[0]))
    x = ca.SX.sym("x", 2 * n)
    u = ca.SX.sym("u", n)
    f = ca.Function("f", [x, u], [a @ x + ca.vertcat(ca.SX.zeros(n), minv @ u)])
    u0, um, u1 = ca.SX.sym("u0", n), ca.SX.sym("um", n), ca.SX.sym("u1", n)
    x_next = rk4_update(f, x, h, (u0, um, u1))
    return ca.Function("rk4_step", [x, u0, um, u1], [x_next], ["x", "u0", "um", "u1"], ["xf"])


def rk4_update(f, x, h: float, inputs=None):
    """One classical Runge-Kutta step (eq. 2.32-2.33), for numbers or CasADi symbols.

    Parameters
    ----------
    f : callable
        ``f(x)``, or ``f(x, u)`` when ``inputs`` is given: the state derivative.
    x : array or CasADi expression
        State at t, in the state's units (SI).
    h : float
        Step, s.
    inputs : (u0, u_half, u1), optional
        The input at t, t + h/2 and t + h.

    Returns
    -------
    x + h (k1 + 2 k2 + 2 k3 + k4) / 6
    """
    if inputs is None:
        def g(y, _):
            return f(y)
        u0 = um = u1 = None
    else:
        g, (u0, um, u1) = f, inputs
    k1 = g(x, u0)
    k2 = g(x + 0.5 * h * k1, um)
    k3 = g(x + 0.5 * h * k2, um)
    k4 = g(x + h * k3, u1)
    return x + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)


# --------------------------------------------------------------------------- CVODES
def _polynomial(coefficients: np.ndarray, tau: ca.SX) -> ca.SX:
    """sum_k c_k tau^k by Horner's rule."""
    import casadi as ca

    value = ca.SX(float(coefficients[-1]))
    for c in coefficients[-2::-1]:
        value = value * tau + float(c)
    return value


def _piecewise_chain(pp: PiecewisePolynomial, t: ca.SX, s: ca.SX) -> list[ca.SX]:
    """[w, w', w''](t) of a piecewise polynomial, the piece chosen by the time s.

    The piece is the one that holds at the selector time ``s`` (right-continuous), so
    with s fixed inside one interval between breaks the expression is a single smooth
    polynomial of t, also for t slightly beyond the interval.
    """
    import casadi as ca

    breaks = pp.breaks
    out = []
    for order in range(3):
        d = pp.derivative(order)
        value = ca.SX(d.before)  # s < breaks[0]
        for p in range(d.n_pieces):
            piece = _polynomial(d.coefficients[p], t - breaks[p])
            value = ca.if_else(s >= breaks[p], piece, value)  # later pieces override
        out.append(value)
    return out


def _cycloid_chain(profile: CycloidalProfile, t: ca.SX, s: ca.SX) -> list[ca.SX]:
    """[w, w', w''](t) of a cycloidal profile, the phase (before/during/after) from s."""
    import casadi as ca

    d0, period, start = profile.distance, profile.t_move, profile.start
    phase = (t - start) / period
    angle = 2.0 * np.pi * phase
    during = [
        d0 * (phase - ca.sin(angle) / (2.0 * np.pi)),
        d0 / period * (1.0 - ca.cos(angle)),
        profile.max_acceleration * ca.sin(angle),
    ]
    after = [ca.SX(d0), ca.SX(0.0), ca.SX(0.0)]
    inside = ca.logic_and(s > start, s < start + period)
    return [
        ca.if_else(s >= start + period, a, ca.if_else(inside, b, ca.SX(0.0)))
        for a, b in zip(after, during, strict=True)
    ]


def _forcing_expression(
    model: LinearModel, inputs: Mapping[str, object] | None, signals: list[InputSignal],
    t: ca.SX, s: ca.SX,
) -> tuple[ca.SX, np.ndarray]:
    """u(t) = B0 w + B1 w' + B2 w'' as a CasADi expression, and all input breaks (s)."""
    import casadi as ca

    sources = dict(inputs or {})
    u = ca.SX.zeros(model.n_dof)
    breaks = [np.zeros(0)]
    for j, (name, signal) in enumerate(zip(model.input_names, signals, strict=True)):
        source = sources.get(name, 0.0)
        if signal.piecewise is not None:
            chain = _piecewise_chain(signal.piecewise, t, s)
        elif isinstance(source, CycloidalProfile):
            chain = _cycloid_chain(source, t, s)
        else:
            raise ResvibError(
                f"input {name!r}: method 'cvodes' needs a piecewise-polynomial or cycloidal "
                f"input, got {type(source).__name__} (use rk4 or newmark)"
            )
        breaks.append(np.asarray(signal.breaks, dtype=float))
        for order, matrix in enumerate((model.B0, model.B1, model.B2)):
            column = matrix[:, j]
            if np.any(column):
                u += ca.DM(column) * chain[order]
    return u, np.unique(np.concatenate(breaks))


def cvodes(
    model: LinearModel,
    inputs: Mapping[str, object] | None,
    timepts,
    initial_state=None,
    *,
    rtol: float = 1e-10,
    atol: float = 1e-12,
    **options,
) -> Response:
    """Adaptive BDF integration with SUNDIALS CVODES (through CasADi).

    Parameters
    ----------
    model : LinearModel
        M q'' + C q' + K q = B0 w + B1 w' + B2 w'' (SI units).
    inputs : mapping of input name to signal, or None
        Piecewise-polynomial inputs (trapezoidal profiles, PiecewisePolynomials,
        constants) or cycloidal profiles; missing inputs are 0.
    timepts : array_like, shape (N,)
        Uniform increasing output times, s.
    initial_state : array_like, shape (2n,), optional
        [q, q'] at ``timepts[0]``, SI (m or rad, and per s); default zeros.
    rtol : float, optional
        Relative tolerance, dimensionless, > 0 (default 1e-10).
    atol : float, optional
        Absolute tolerance in the units of the state, > 0 (default 1e-12).
    **options
        No others accepted.

    Returns
    -------
    Response
        ``method = "cvodes"``.

    Raises
    ------
    ResvibError
        For an input that cannot be written as an expression of time, a bad
        tolerance, an unknown option, a non-uniform grid or a bad initial state.

    Notes
    -----
    The forcing u(t) is an explicit CasADi expression of t whose piece is chosen by a
    parameter, the midpoint of the current interval between input breaks; one
    integrator runs each interval, so discontinuities of u (or of its derivatives)
    fall on interval ends and CVODES never steps across them.
    """
    import casadi as ca

    _check_options("cvodes", options, ("rtol", "atol"))
    rtol = check_positive("rtol", rtol)
    atol = check_positive("atol", atol)
    times, _ = _uniform_grid(timepts)
    q0, qd0 = _initial(model, initial_state)
    signals = input_signals(model, inputs)
    n = model.n_dof

    t = ca.SX.sym("t")
    s = ca.SX.sym("s")  # piece selector: a time inside the current interval
    x = ca.SX.sym("x", 2 * n)
    u, breaks = _forcing_expression(model, inputs, signals, t, s)
    minv = ca.DM(np.linalg.inv(model.dense_matrices()[0]))
    ode = ca.DM(model.state_matrix()) @ x + ca.vertcat(ca.SX.zeros(n), minv @ u)
    dae = {"x": x, "t": t, "p": s, "ode": ode}
    opts = {"reltol": rtol, "abstol": atol, "max_num_steps": 100000}

    # interval ends: the grid ends and the breaks inside, a break within rounding of a
    # grid time taken at that grid time
    span = times[-1] - times[0]
    tolerance = 1e-12 * max(span, 1.0)
    inner = breaks[(breaks > times[0]) & (breaks < times[-1])]
    closest = np.abs(times[None, :] - inner[:, None]).argmin(axis=1).reshape(-1)
    snapped = np.where(np.abs(times[closest] - inner) <= tolerance, times[closest], inner)
    ends = np.union1d([times[0], times[-1]], snapped)

    states = np.empty((times.size, 2 * n))
    states[0] = np.concatenate([q0, qd0])
    with interruptible():  # CasADi turns a Ctrl-C inside CVODES into a RuntimeError
        _cvodes_pieces(dae, opts, times, ends, tolerance, states)
    return _response(model, signals, times, states[:, :n], states[:, n:], "cvodes")


def _cvodes_pieces(dae: dict, opts: dict, times: np.ndarray, ends: np.ndarray,
                   tolerance: float, states: np.ndarray) -> None:
    """One CVODES integrator per interval between ``ends`` (s), into ``states`` (SI)."""
    import casadi as ca

    n = states.shape[1] // 2
    state = states[0].copy()
    for a, b in zip(ends[:-1], ends[1:], strict=True):
        inside = np.nonzero((times > a + tolerance) & (times < b - tolerance))[0]
        grid = np.concatenate([times[inside], [b]])
        integrator = ca.integrator("cvodes_piece", "cvodes", dae, float(a), grid, opts)
        try:
            result = integrator(x0=state, p=0.5 * (a + b))
        except RuntimeError as error:
            checkpoint()  # a signal: raised as one (SIGTERM, SIGINT), not as a failure
            raise ResvibError(f"method 'cvodes' failed on [{a}, {b}] s: {error}") from None
        xf = np.asarray(result["xf"]).reshape(2 * n, -1)
        states[inside] = xf[:, :-1].T
        state = xf[:, -1]
        end_index = np.nonzero(np.abs(times - b) <= tolerance)[0]
        states[end_index] = state


#: The integrators by method name, each ``(model, inputs, timepts, initial_state=None,
#: **options) -> Response``.
INTEGRATORS: dict[str, Callable[..., Response]] = {"rk4": rk4, "newmark": newmark, "cvodes": cvodes}
