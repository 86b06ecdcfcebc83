"""Sampled-data steps of a LinearModel: the plant between two samples of a digital loop.

Every step maps the plant state over one sample period dt given the generalised loads at
the two ends of the step, f_n and f_{n+1} (the load of a sampled controller):

:class:`NewmarkSteps`
    Newmark's method (eq. 2.36-2.38, eq. 2.37 corrected) with decay factor ``gamma`` in
    incremental form, the load at the step end, the effective stiffness factored once;
    the state [q, q', q''] carries the acceleration.
:class:`MapSteps`
    x_{n+1} = A x_n + P f_n + Q f_{n+1} on x = [q, q']: Newmark or the exact solution with
    the loads held linearly (first-order hold) or constant (zero-order hold) between
    samples — mode by mode in closed form for a model in modal coordinates
    (:func:`modal_newmark_maps`, :func:`modal_exact_maps`), by one augmented matrix
    exponential otherwise (:func:`general_exact_maps`, small models).

:func:`discretise` picks the step for a scheme. This room of the solver layer imports the
model, the phi-functions and the Newmark step; :mod:`resvib.control.loop` closes the
controller around it.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg

from ..errors import ResvibError
from ..model import LinearModel
from .phi_functions import phis
from .stepping import factor_spd, newmark_coefficients, newmark_update

__all__ = ["HOLDS", "MapSteps", "NewmarkSteps", "discretise", "general_exact_maps",
           "modal_exact_maps", "modal_newmark_maps"]

#: How the exact scheme holds the sampled loads between samples.
HOLDS = ("linear", "zero")
#: Plants with more DOFs than this are not given the dense augmented exponential.
_EXACT_GENERAL_DOF = 200


def _column(values: np.ndarray, like: np.ndarray) -> np.ndarray:
    """``values`` (k,) shaped to broadcast along the first axis of ``like``."""
    return values.reshape(values.shape + (1,) * (like.ndim - 1))


class _Diagonal:
    """A diagonal operator for :func:`newmark_update` on modal coordinates."""

    def __init__(self, values: np.ndarray) -> None:
        self.values = values

    def __matmul__(self, x: np.ndarray) -> np.ndarray:
        return _column(self.values, x) * x


class NewmarkSteps:
    """Newmark on M, C, K with the acceleration carried: state [q, q', q''] (3n).

    Parameters
    ----------
    model : LinearModel
        The plant (SI units).
    dt : float
        Step, s.
    gamma : float
        Newmark decay factor (dimensionless), >= 0.
    """

    uses_previous_load = False

    def __init__(self, model: LinearModel, dt: float, gamma: float) -> None:
        self.model, self.n = model, model.n_dof
        self.coefficients = newmark_coefficients(dt, gamma)
        a0, a1 = self.coefficients[:2]
        self.solve = factor_spd(a0 * model.M + a1 * model.C + model.K)
        self.size = 3 * self.n

    def initial(self, q0, qd0, f0) -> np.ndarray:
        """The loop state at the first sample: x = [q, q', q''] with q'' from the equation.

        Parameters
        ----------
        q0, qd0 : ndarray
            Initial coordinates and velocities, SI (m or rad, and per s).
        f0 : ndarray
            The load at the first sample, SI.

        Returns
        -------
        ndarray, shape (3n,)
            x, SI.
        """
        m = self.model
        qdd0 = np.linalg.solve(m.M, f0 - m.C @ qd0 - m.K @ q0)
        return np.concatenate([q0, qd0, qdd0])

    def advance(self, x, f_prev, f_next):
        """One Newmark step (:func:`~resvib.solvers.stepping.newmark_update`) to the load f_next.

        Parameters
        ----------
        x : ndarray
            The state [q, q', q''], SI.
        f_prev, f_next : ndarray
            Generalised loads at the step's two ends, SI (modal for a modal plant);
            ``f_prev`` is unused (the acceleration is carried).

        Returns
        -------
        ndarray
            The state one step later, SI.
        """
        n = self.n
        q_next, qd_next, qdd_next = newmark_update(
            self.coefficients, self.solve, self.model.M, self.model.C, x[:n], x[n: 2 * n],
            x[2 * n:], f_next, stiffness=self.model.K)
        return np.concatenate([q_next, qd_next, qdd_next])

    def kinematics(self, x) -> tuple[np.ndarray, np.ndarray]:
        """The coordinates and velocities of a state.

        Parameters
        ----------
        x : ndarray
            The state [q, q', q''], SI.

        Returns
        -------
        q, qd : ndarray
            SI (m or rad, and per s).
        """
        n = self.n
        return x[:n], x[n: 2 * n]

    def accelerations(self, x, loads) -> np.ndarray:
        """The carried accelerations q'' of a state.

        Parameters
        ----------
        x : ndarray
            The state [q, q', q''], SI.
        loads : ndarray
            The generalised loads, SI; unused (the acceleration is part of the state).

        Returns
        -------
        ndarray
            q'', SI (m/s^2 or rad/s^2).
        """
        return x[2 * self.n:]


class MapSteps:
    """x_{n+1} = A x_n + P f_n + Q f_{n+1} on x = [q, q'], mode by mode or dense.

    Parameters
    ----------
    model : LinearModel
        The plant (SI units).
    maps : (A, P, Q)
        The one-step maps: per mode (shapes (n, 2, 2), (n, 2), (n, 2)) or dense
        ((2n, 2n), (2n, n), (2n, n)); SI.
    modal : bool
        Whether the maps are per mode (a plant in modal coordinates).
    """

    uses_previous_load = True

    def __init__(self, model: LinearModel, maps, modal: bool) -> None:
        self.model, self.n, self.modal = model, model.n_dof, modal
        self.a, self.p, self.q = maps
        self.size = 2 * self.n

    def initial(self, q0, qd0, f0) -> np.ndarray:
        """The loop state at the first sample: x = [q, q'].

        Parameters
        ----------
        q0, qd0 : ndarray
            Initial coordinates and velocities, SI (m or rad, and per s).
        f0 : ndarray
            The load at the first sample, SI; unused by this scheme.

        Returns
        -------
        ndarray, shape (2n,) or (2n, ...)
            x, SI.
        """
        return np.concatenate([q0, qd0])

    def advance(self, x, f_prev, f_next):
        """One step: x_{n+1} = A x_n + P f_n + Q f_{n+1}.

        Parameters
        ----------
        x : ndarray
            The state [q, q'], SI.
        f_prev, f_next : ndarray
            Generalised loads at the step's two ends, SI (modal for a modal plant).

        Returns
        -------
        ndarray
            The state one step later, SI.
        """
        if not self.modal:
            return self.a @ x + self.p @ f_prev + self.q @ f_next
        n, a, p, q = self.n, self.a, self.p, self.q
        eta, vel = x[:n], x[n:]
        parts = [_column(v, eta) for v in (a[:, 0, 0], a[:, 0, 1], a[:, 1, 0], a[:, 1, 1],
                                           p[:, 0], p[:, 1], q[:, 0], q[:, 1])]
        a00, a01, a10, a11, p0, p1, q0, q1 = parts
        return np.concatenate([a00 * eta + a01 * vel + p0 * f_prev + q0 * f_next,
                               a10 * eta + a11 * vel + p1 * f_prev + q1 * f_next])

    def kinematics(self, x) -> tuple[np.ndarray, np.ndarray]:
        """The coordinates and velocities of a state.

        Parameters
        ----------
        x : ndarray
            The state [q, q'], SI.

        Returns
        -------
        q, qd : ndarray
            SI (m or rad, and per s).
        """
        return x[: self.n], x[self.n:]

    def accelerations(self, x, loads) -> np.ndarray:
        """q'' = M^-1 (loads - C q' - K q) of a state.

        Parameters
        ----------
        x : ndarray
            The state [q, q'], SI.
        loads : ndarray
            The generalised loads at that sample, SI (modal for a modal plant).

        Returns
        -------
        ndarray
            q'', SI (m/s^2 or rad/s^2).
        """
        m = self.model
        q, qd = x[: self.n], x[self.n:]
        if self.modal:
            return loads - _column(np.diag(m.C), qd) * qd - _column(np.diag(m.K), q) * q
        return np.linalg.solve(m.M, loads - m.C @ qd - m.K @ q)

    def open_loop_eigenvalues(self) -> np.ndarray:
        """Eigenvalues of each mode's 2 x 2 map, shape (n, 2) (modal plants).

        Returns
        -------
        ndarray of complex, shape (n, 2)
            Eigenvalues of the one-step map, dimensionless (|z| < 1 is stable).
        """
        return np.linalg.eigvals(self.a)


def modal_newmark_maps(omega2, damping, dt: float, gamma: float):
    """(A, P, Q) of Newmark's step on each mode, x_{n+1} = A x_n + P f_n + Q f_{n+1}.

    x = (eta, eta'); the acceleration at step n is the equilibrium one,
    f_n - c eta'_n - k eta_n, which Newmark's step satisfies at every step end.

    Parameters
    ----------
    omega2 : array_like, shape (n,)
        k = omega_j^2 of each mode, rad^2/s^2.
    damping : array_like, shape (n,)
        c = 2 zeta_j omega_j of each mode, 1/s.
    dt : float
        Step h, s.
    gamma : float
        Newmark decay factor (dimensionless).

    Returns
    -------
    A : ndarray, shape (n, 2, 2)
        Each mode's transition on (eta, eta'), SI.
    P, Q : ndarray, shape (n, 2)
        Weights of the modal loads at the step's start and end, SI.
    """
    coefficients = newmark_coefficients(dt, gamma)
    a0, a1 = coefficients[:2]
    k, c = np.asarray(omega2, dtype=float), np.asarray(damping, dtype=float)
    mass, damper, spring = _Diagonal(np.ones_like(k)), _Diagonal(c), _Diagonal(k)

    def solve(b):
        return b / (a0 + a1 * c + k)

    def step(eta, vel, f_n, f_m):
        acc = f_n - c * vel - k * eta
        eta_m, vel_m, _ = newmark_update(coefficients, solve, mass, damper, eta, vel, acc, f_m,
                                         stiffness=spring)
        return eta_m, vel_m

    one, zero = np.ones_like(k), np.zeros_like(k)
    a = np.empty((k.size, 2, 2))
    a[:, :, 0] = np.stack(step(one, zero, zero, zero), axis=-1)
    a[:, :, 1] = np.stack(step(zero, one, zero, zero), axis=-1)
    return a, np.stack(step(zero, zero, one, zero), -1), np.stack(step(zero, zero, zero, one), -1)


def modal_exact_maps(omega2, damping, dt: float, hold: str):
    """(A, P, Q) of the exact solution of each mode over one step, loads held by ``hold``.

    eta'' + c eta' + k eta = f(t): x_{n+1} = e^{F h} x_n + P f_n + Q f_{n+1} with
    F = [[0, 1], [-k, -c]], g = [0, 1]; a linear hold gives P = h (phi_1 - phi_2)(F h) g,
    Q = h phi_2(F h) g, a zero hold P = h phi_1(F h) g, Q = 0. The matrix functions by
    Lagrange interpolation on the two eigenvalues of F h (the closed form, exact to
    round-off at any omega h); modes with (nearly) coincident eigenvalues by the matrix
    exponential of the augmented matrix.

    Parameters
    ----------
    omega2 : array_like, shape (n,)
        k = omega_j^2 of each mode, rad^2/s^2.
    damping : array_like, shape (n,)
        c = 2 zeta_j omega_j of each mode, 1/s.
    dt : float
        Step h, s.
    hold : {"linear", "zero"}
        How the load is held between samples.

    Returns
    -------
    A : ndarray, shape (n, 2, 2)
        Each mode's transition on (eta, eta'), SI.
    P, Q : ndarray, shape (n, 2)
        Weights of the modal loads at the step's start and end, SI.
    """
    h = float(dt)
    k, c = np.asarray(omega2, dtype=float), np.asarray(damping, dtype=float)
    root = np.sqrt(c.astype(complex) ** 2 - 4.0 * k)
    mu1, mu2 = 0.5 * h * (-c + root), 0.5 * h * (-c - root)
    x = np.zeros((k.size, 2, 2))
    x[:, 0, 1], x[:, 1, 0], x[:, 1, 1] = h, -k * h, -c * h
    eye = np.eye(2)
    phi1_a, phi2_a = phis(2, mu1)
    phi1_b, phi2_b = phis(2, mu2)
    delta = mu1 - mu2
    distinct = np.abs(delta) > 1e-4
    safe = np.where(distinct, delta, 1.0)

    def matrix(f1, f2):
        # f(X) = (f1 (X - mu2 I) - f2 (X - mu1 I)) / (mu1 - mu2)
        out = (f1[:, None, None] * (x - mu2[:, None, None] * eye)
               - f2[:, None, None] * (x - mu1[:, None, None] * eye)) / safe[:, None, None]
        return out.real

    a = matrix(np.exp(mu1), np.exp(mu2))
    if hold == "linear":
        p = h * matrix(phi1_a - phi2_a, phi1_b - phi2_b)[:, :, 1]
        q = h * matrix(phi2_a, phi2_b)[:, :, 1]
    else:
        p = h * matrix(phi1_a, phi1_b)[:, :, 1]
        q = np.zeros_like(p)
    for j in np.nonzero(~distinct)[0]:
        aug = np.zeros((4, 4))
        aug[:2, :2] = x[j]
        aug[1, 2] = h
        aug[2, 3] = 1.0
        big = scipy.linalg.expm(aug)
        a[j] = big[:2, :2]
        gamma0, gamma1 = big[:2, 2], big[:2, 3]  # constant and unit-ramp (tau/h) load
        p[j], q[j] = (gamma0 - gamma1, gamma1) if hold == "linear" else (gamma0, 0.0)
    return a, p, q


def general_exact_maps(model: LinearModel, dt: float, hold: str):
    """(A, P, Q) of the exact step of a general plant by one augmented exponential.

    Parameters
    ----------
    model : LinearModel
        The plant (at most 200 DOFs), SI units.
    dt : float
        Step, s.
    hold : {"linear", "zero"}
        How the load is held between samples.

    Returns
    -------
    A : ndarray, shape (2n, 2n)
        State transition over one step, SI.
    P, Q : ndarray, shape (2n, n)
        Weights of the loads at the step's start and end, SI (state units per N); Q = 0
        for a zero hold.

    Raises
    ------
    ResvibError
        For a plant above 200 DOFs.
    """
    n = model.n_dof
    if n > _EXACT_GENERAL_DOF:
        raise ResvibError(
            f"scheme 'exact': a {n}-DOF plant not in modal coordinates; project it with "
            "LinearModel.modal() (or use scheme 'newmark')")
    s = 2 * n
    aug = np.zeros((s + 2 * n, s + 2 * n))
    aug[:s, :s] = model.state_matrix() * dt
    aug[n:s, s: s + n] = np.linalg.inv(model.M) * dt
    aug[s: s + n, s + n:] = np.eye(n)
    big = scipy.linalg.expm(aug)
    a, gamma0, gamma1 = big[:s, :s], big[:s, s: s + n], big[:s, s + n:]
    if hold == "linear":
        return a, gamma0 - gamma1, gamma1
    return a, gamma0, np.zeros_like(gamma0)


def discretise(plant: LinearModel, dt: float, scheme: str = "newmark", gamma: float = 0.0,
               hold: str = "linear"):
    """The step of ``plant`` over ``dt`` (s) for a scheme ("newmark" or "exact").

    Parameters
    ----------
    plant : LinearModel
        The plant; a model in modal coordinates (M = I, C and K diagonal) is stepped
        mode by mode.
    dt : float
        Sample period, s.
    scheme : {"newmark", "exact"}
        Newmark's method or the exact solution.
    gamma : float
        Newmark decay factor (dimensionless).
    hold : {"linear", "zero"}
        Load hold of the exact scheme.

    Returns
    -------
    NewmarkSteps or MapSteps
    """
    if scheme == "newmark" and not plant.is_modal:
        return NewmarkSteps(plant, dt, gamma)
    if plant.is_modal:
        omega2, damping = np.diag(plant.K), np.diag(plant.C)
        maps = (modal_newmark_maps(omega2, damping, dt, gamma) if scheme == "newmark"
                else modal_exact_maps(omega2, damping, dt, hold))
        return MapSteps(plant, maps, modal=True)
    return MapSteps(plant, general_exact_maps(plant, dt, hold), modal=False)
