"""Active vibration control of a beam by a sampled PID, and the actuator placement.

The loop (thesis section 2.5.2, Figure 2.24; the library itself knows nothing of the
thesis): a transverse force pulse of ``impulse`` newtons acts at the beam tip for one
sample (the force sample at t = dt, zero at every other sample). A PID on the tip
displacement, reference 0, sets a transverse control force u at x = ``at``:

    e_m = 0 - y_tip(t_{m-1}),   u_m = Kp e_m + Ki sum_{j<=m} e_j dt + Kd (e_m - e_{m-1})/dt,

with Kp in N/m, Ki in N/(m s) and Kd in N s/m. The error uses the previous sample (a
one-sample delay) and u_m is the force at t_m: exactly the step of
:func:`resvib.feedback.pid_newmark` (D on the error, ``input_derivatives=False``) with
the pulse as a second, external input, which ``pid_newmark`` cannot express.

Methods
-------
``"newmark"``
    Newmark's method (eq. 2.36-2.38, decay factor ``gamma`` >= 0) as the thesis runs
    it. At a large step its algorithmic damping (gamma > 0) and period elongation are
    part of the result: the eigenvalues of the modes with omega dt >> 1 collect near
    z = -1 with modulus about 1 - 2 gamma, so those modes are damped by gamma alone.
``"exact"``
    The same sampled loads, linear between the samples (the load history Newmark's
    step assumes), integrated exactly mode by mode: the beam's true response to this
    digital controller, free of integration error.

Model
-----
The bending model of the beam (:meth:`~resvib.systems.beam.Beam.linear_model` with
``axial=False``: for a straight beam the axial DOFs decouple exactly from transverse
forces and the tip displacement) in mass-normalised modal coordinates, with the modal
damping of its C (which must be classical: C = 0 or Rayleigh) or a uniform modal
damping ratio. ``modes=None`` keeps every mode, which is the full FE model: Newmark's
recursion and the exact solution are both invariant under the modal transformation,
so the modal run equals the run in nodal coordinates to round-off. ``modes=k`` is the
named modal-truncation model of the k lowest bending modes.

A force position changes only the input row of the modal model, so a placement sweep
builds and decomposes the FE model once; each position costs one row of the mode-shape
matrix (the consistent nodal load of a point force, or the force at the nearest node),
and the runs of all positions are stepped together as arrays.

Stability
---------
After the pulse the loop is linear and time invariant, X_{n+1} = Phi X_n on the state
[modal displacements, modal velocities, previous control force, error sum, previous
error] (the error sum only when Ki != 0, the previous error only when Kd != 0). The
spectral radius rho of Phi decides: rho < 1 is asymptotic stability of what runs. It is
computed from the lowest ``stability_modes`` modes (default 32) with the quasi-static
tip response of the others to the control force added to the sensed signal (their
residual flexibility), and the others' own eigenvalues kept at their open-loop radius,
which bounds the result from below. With 32 modes this matches the dense eigenvalue
problem of the whole model (size 2n + 3) to 1e-8 or better (about 1e-11 for Newmark; the
tests compare them; without the residual term the error is about 1e-6), at a fraction
of its cost.

Metrics (``SettlingTime``, ``RMS``, ``PeakDisplacement``): the peak |y_tip| (m); the
RMS of y_tip over the whole run (m, samples from t = 0); the settling time as the last
exit from the band |y_tip| < ``band`` x peak, the first sample after the last one
outside (None if the loop is not asymptotically stable or the last sample is outside)
and, as ``SettlingTimeInterpolated``, the band crossing interpolated linearly between
those two samples.

Examples
--------
>>> from resvib.systems.beam import Beam
>>> beam = Beam(68e9, 2800, 0.504, 0.0254, 0.0008, elements=84)
>>> summary = impulse_summary(beam, (8.0, 0.5, 0.5), 0.168, modes=2, gamma=0.005)
>>> summary["stable"], round(summary["SettlingTime"], 2), round(summary["PeakDisplacement"], 4)
(True, 0.98, 0.1164)
"""

from __future__ import annotations

import csv
import functools
import io
import math
import time as _time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .design import parse_grid
from .errors import ResvibError, check_finite, check_nonnegative, check_positive
from .metrics import rms, settling_time
from .model import LinearModel
from .solvers.stepping import newmark_coefficients
from .systems.beam import Beam

__all__ = [
    "CSV_COLUMNS",
    "CRITERIA",
    "LOADS",
    "METHODS",
    "STABILITY_MODES",
    "ImpulseResponse",
    "ModalBeam",
    "PlacementOptimum",
    "PlacementSweep",
    "impulse_response",
    "impulse_summary",
    "loop_matrix",
    "modal_beam",
    "optimise_placement",
    "parse_range",
    "placement_sweep",
    "plot_impulse",
    "plot_placement",
]

#: Integration methods of the loop.
METHODS = ("newmark", "exact")
#: How a point force at x between nodes is put on the FE model.
LOADS = ("consistent", "node")
#: Placement criteria.
CRITERIA = ("settling", "rms")
#: Columns of :meth:`PlacementSweep.to_csv`.
CSV_COLUMNS = ("position", "applied_position", "SettlingTime", "SettlingTimeInterpolated",
               "RMS", "PeakDisplacement", "stable", "spectral_radius", "worst_mode")

#: Default number of modes in the eigenvalue problem of the stability check.
STABILITY_MODES = 32
_RADIUS_TOLERANCE = 1e-12


# ================================================================ the modal beam
def _coordinate_index(model: LinearModel, node: int, dof: str) -> int:
    name = f"n{node}_{dof}"
    return model.coordinate_names.index(name) if name in model.coordinate_names else -1


@dataclass(frozen=True, eq=False)
class ModalBeam:
    """The bending modes of a beam, computed once, with its tip sensor and load maps.

    Build with :func:`modal_beam` (cached) or :meth:`from_beam`.

    Attributes
    ----------
    beam : Beam
        The beam.
    model : LinearModel
        Its bending model (axial DOFs left out), n_dof coordinates.
    omega2 : ndarray, shape (k,)
        Squared natural frequencies omega_j^2 of the kept modes, rad^2/s^2, ascending.
    damping : ndarray, shape (k,)
        Modal damping c_j = 2 zeta_j omega_j, 1/s.
    shapes : ndarray, shape (n_dof, k)
        Mass-normalised mode shapes (phi^T M phi = I).
    sensor : ndarray, shape (k,)
        The tip displacement y_tip in modal coordinates (m per unit modal coordinate).
    disturbance : ndarray, shape (k,)
        The tip force ``F_tip`` in modal coordinates.
    nodes : ndarray
        x of the model's nodes, m, ascending.
    """

    beam: Beam
    model: LinearModel = field(repr=False)
    omega2: np.ndarray = field(repr=False)
    damping: np.ndarray = field(repr=False)
    shapes: np.ndarray = field(repr=False)
    sensor: np.ndarray = field(repr=False)
    disturbance: np.ndarray = field(repr=False)
    nodes: np.ndarray = field(repr=False)
    _y: np.ndarray = field(repr=False, default=None)
    _rz: np.ndarray = field(repr=False, default=None)

    @classmethod
    def from_beam(cls, beam: Beam, modes: int | None = None,
                  damping_ratio: float | None = None) -> ModalBeam:
        """Modal model of ``beam``.

        Parameters
        ----------
        beam : Beam
            The beam; its tip (x = L) must be free to move in y.
        modes : int, optional
            Keep the ``modes`` lowest bending modes (modal truncation); None keeps all.
        damping_ratio : float, optional
            Uniform modal damping ratio zeta >= 0 of every mode instead of the beam's
            C (which is then ignored).

        Returns
        -------
        ModalBeam

        Raises
        ------
        ResvibError
            For a beam without a free tip, a bad ``modes`` or ``damping_ratio``, or a
            non-classical damping matrix.
        """
        if not isinstance(beam, Beam):
            raise ResvibError(f"beam = {type(beam).__name__}: must be a Beam")
        zeta = None if damping_ratio is None else check_nonnegative("damping_ratio",
                                                                     damping_ratio)
        model = beam.linear_model(axial=False)
        if "F_tip" not in model.input_names or "tip_y" not in model.output_names:
            raise ResvibError(
                f"beam: end_support = {beam.end_support!r}: the pulse and the sensor act at "
                "the tip, whose y must be free"
            )
        n = model.n_dof
        if modes is not None:
            if isinstance(modes, bool) or not isinstance(modes, (int, np.integer)) \
                    or not 1 <= modes <= n:
                raise ResvibError(f"modes = {modes!r}: must be None (all) or 1 ... {n}")
            modes = int(modes)
        result = model.modes(modes) if modes is not None and modes < n - 1 else model.modes()
        count = n if modes is None else modes
        shapes = np.array(result.mode_shapes[:, :count])
        omega2 = (2.0 * np.pi * np.array(result.natural_frequencies_hz[:count])) ** 2
        if zeta is not None:
            damping = 2.0 * zeta * np.sqrt(np.maximum(omega2, 0.0))
        elif not np.any(model.C):
            damping = np.zeros(count)
        else:
            modal_c = shapes.T @ (model.C @ shapes)
            damping = np.diag(modal_c).copy()
            off = modal_c - np.diag(damping)
            if np.max(np.abs(off)) > 1e-8 * max(float(np.max(np.abs(damping))), 1e-300):
                raise ResvibError(
                    "beam: the damping matrix is not classical (phi^T C phi is not "
                    "diagonal); use Rayleigh damping or damping_ratio"
                )
        nodes = beam.node_positions()
        y_index = np.array([_coordinate_index(model, k, "y") for k in range(nodes.size)])
        rz_index = np.array([_coordinate_index(model, k, "rz") for k in range(nodes.size)])
        sensor = model.output_matrix[model.output_index("tip_y")] @ shapes
        disturbance = shapes.T @ model.B0[:, model.input_index("F_tip")]
        return cls(beam, model, omega2, damping, shapes, sensor, disturbance, nodes,
                   y_index, rz_index)

    @property
    def count(self) -> int:
        """Number of kept modes."""
        return int(self.omega2.size)

    @property
    def natural_frequencies_hz(self) -> np.ndarray:
        """f_j of the kept modes, Hz."""
        return np.sqrt(np.maximum(self.omega2, 0.0)) / (2.0 * np.pi)

    def truncated(self, modes: int) -> ModalBeam:
        """The modal-truncation model of the ``modes`` lowest of the kept modes."""
        if isinstance(modes, bool) or not isinstance(modes, (int, np.integer)) \
                or not 1 <= modes <= self.count:
            raise ResvibError(f"modes = {modes!r}: must be 1 ... {self.count} (modes kept)")
        k = int(modes)
        return ModalBeam(self.beam, self.model, self.omega2[:k], self.damping[:k],
                         self.shapes[:, :k], self.sensor[:k], self.disturbance[:k],
                         self.nodes, self._y, self._rz)

    def with_damping_ratio(self, damping_ratio: float) -> ModalBeam:
        """A copy with the uniform modal damping ratio zeta (dimensionless) on every mode."""
        zeta = check_nonnegative("damping_ratio", damping_ratio)
        return ModalBeam(self.beam, self.model, self.omega2,
                         2.0 * zeta * np.sqrt(np.maximum(self.omega2, 0.0)), self.shapes,
                         self.sensor, self.disturbance, self.nodes, self._y, self._rz)

    # ------------------------------------------------------------------ loads
    def _check_positions(self, positions, label: str) -> np.ndarray:
        try:
            x = np.array(positions, dtype=float).reshape(-1)
        except (TypeError, ValueError):
            raise ResvibError(f"{label} = {positions!r}: must be numbers (m)") from None
        length = self.beam.length
        tolerance = 1e-9 * length
        for i, value in enumerate(x):
            if not math.isfinite(value) or not -tolerance <= value <= length + tolerance:
                where = label if x.size == 1 else f"{label}[{i}]"
                raise ResvibError(
                    f"{where} = {float(value)!r}: the control force must act on the beam, "
                    f"0 < x <= L = {length} m"
                )
        return np.clip(x, 0.0, length)

    def applied_positions(self, positions, load: str = "consistent") -> np.ndarray:
        """Where the force acts: x itself (``consistent``) or the nearest node (``node``), m."""
        x = self._check_positions(positions, "positions")
        if _check_load(load) == "consistent":
            return x
        return self.nodes[np.argmin(np.abs(self.nodes[None, :] - x[:, None]), axis=1)]

    def load_vectors(self, positions, load: str = "consistent",
                     label: str = "positions") -> np.ndarray:
        """Nodal load vectors of a unit transverse force at each position.

        Parameters
        ----------
        positions : float or sequence of float
            x of the force, m (0 < x <= L).
        load : {'consistent', 'node'}
            ``consistent``: the work-equivalent nodal forces and moments of a point
            force inside its element (Hermite shape functions; exact nodal
            displacements for a static load); ``node``: a unit force on the y DOF of
            the nearest node.
        label : str
            Parameter name for error messages.

        Returns
        -------
        ndarray, shape (P, n_dof)
            In the bending model's coordinates (N, N m).

        Raises
        ------
        ResvibError
            For a position off the beam, or a force that acts only on fixed DOFs.
        """
        x = self._check_positions(positions, label)
        load = _check_load(load)
        n_dof = self.model.n_dof
        vectors = np.zeros((x.size, n_dof))
        nodes = self.nodes
        for p, xp in enumerate(x):
            if load == "node":
                k = int(np.argmin(np.abs(nodes - xp)))
                entries = [(self._y[k], 1.0)]
            else:
                i = int(np.clip(np.searchsorted(nodes, xp, side="right") - 1, 0,
                                nodes.size - 2))
                h = nodes[i + 1] - nodes[i]
                xi = (xp - nodes[i]) / h
                entries = [
                    (self._y[i], 1.0 - 3.0 * xi**2 + 2.0 * xi**3),
                    (self._rz[i], h * (xi - 2.0 * xi**2 + xi**3)),
                    (self._y[i + 1], 3.0 * xi**2 - 2.0 * xi**3),
                    (self._rz[i + 1], h * (xi**3 - xi**2)),
                ]
            for index, value in entries:
                if index >= 0:
                    vectors[p, index] += value
            if not np.any(np.abs(vectors[p]) > 1e-12):
                where = label if x.size == 1 else f"{label}[{p}]"
                raise ResvibError(
                    f"{where} = {float(xp)!r}: the force acts on a support where y is fixed; it "
                    f"must act on the beam, 0 < x <= L = {self.beam.length} m"
                )
        return vectors

    def input_rows(self, positions, load: str = "consistent",
                   label: str = "positions") -> np.ndarray:
        """Modal input rows phi^T f of a unit force at each position, shape (P, k)."""
        return self.load_vectors(positions, load, label) @ self.shapes


@functools.lru_cache(maxsize=16)
def _cached_modal_beam(beam: Beam, modes: int | None) -> ModalBeam:
    return ModalBeam.from_beam(beam, modes)


def modal_beam(beam: Beam | ModalBeam, modes: int | None = None,
               damping_ratio: float | None = None) -> ModalBeam:
    """The :class:`ModalBeam` of a beam (cached per beam and mode count).

    Parameters
    ----------
    beam : Beam or ModalBeam
        A ModalBeam is truncated to ``modes`` (if given) and returned.
    modes : int, optional
        Keep the lowest ``modes`` bending modes; None keeps all.
    damping_ratio : float, optional
        Uniform modal damping ratio instead of the beam's C.

    Returns
    -------
    ModalBeam
    """
    if isinstance(beam, ModalBeam):
        plant = beam if modes is None else beam.truncated(modes)
    elif isinstance(beam, Beam):
        if modes is not None and (isinstance(modes, bool)
                                  or not isinstance(modes, (int, np.integer))):
            raise ResvibError(f"modes = {modes!r}: must be None (all) or a whole number >= 1")
        plant = _cached_modal_beam(beam, None if modes is None else int(modes))
    else:
        raise ResvibError(f"beam = {type(beam).__name__}: must be a Beam or a ModalBeam")
    if damping_ratio is not None:
        plant = plant.with_damping_ratio(damping_ratio)
    return plant


# ================================================================ one-step maps
def _check_method(method: str) -> str:
    if method not in METHODS:
        raise ResvibError(f"method = {method!r}: must be one of {', '.join(METHODS)}")
    return method


def _check_load(load: str) -> str:
    if load not in LOADS:
        raise ResvibError(f"load = {load!r}: must be one of {', '.join(LOADS)}")
    return load


def _check_gains(gains) -> tuple[float, float, float]:
    if isinstance(gains, (str, bytes)) or not isinstance(gains, (Sequence, np.ndarray)) \
            or len(gains) != 3:
        raise ResvibError(f"gains = {gains!r}: must be three numbers (Kp, Ki, Kd)")
    return tuple(check_finite(name, g) for name, g in zip(("Kp", "Ki", "Kd"), gains,
                                                           strict=True))


def _newmark_maps(omega2, damping, dt: float, gamma: float):
    """(A, P, Q) of Newmark's step on each mode, x_{n+1} = A x_n + P f_n + Q f_{n+1}.

    x = (eta, eta'); the acceleration at step n is the equilibrium one,
    f_n - c eta'_n - k eta_n, which Newmark's step satisfies at every step end.
    """
    a0, a1, a2, a3, a4, a5, a6, a7 = newmark_coefficients(dt, gamma)
    k, c = np.asarray(omega2, dtype=float), np.asarray(damping, dtype=float)

    def step(eta, vel, f_n, f_m):
        acc = f_n - c * vel - k * eta
        eta_m = (f_m + a0 * eta + a2 * vel + a3 * acc + c * (a1 * eta + a4 * vel + a5 * acc)
                 ) / (a0 + a1 * c + k)
        acc_m = a0 * (eta_m - eta) - a2 * vel - a3 * acc
        return eta_m, vel + a6 * acc + a7 * acc_m

    one, zero = np.ones_like(k), np.zeros_like(k)
    a = np.empty((k.size, 2, 2))
    a[:, :, 0] = np.stack(step(one, zero, zero, zero), axis=-1)
    a[:, :, 1] = np.stack(step(zero, one, zero, zero), axis=-1)
    return a, np.stack(step(zero, zero, one, zero), -1), np.stack(step(zero, zero, zero, one), -1)


def _phi_functions(z: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """exp(z), b(z) = int_0^1 e^{zu} u du and c(z) = int_0^1 e^{zu} (1 - u) du (complex)."""
    z = np.asarray(z, dtype=complex)
    small = np.abs(z) < 0.2
    safe = np.where(small, 1.0, z)
    ez = np.exp(z)
    b = (np.exp(safe) * (safe - 1.0) + 1.0) / safe**2
    c = (np.exp(safe) - 1.0 - safe) / safe**2
    if np.any(small):
        zs = z[small]
        bs = np.zeros_like(zs)
        cs = np.zeros_like(zs)
        term = np.ones_like(zs)  # z^k / k!
        for order in range(12):
            bs += term / (order + 2)
            cs += term / ((order + 1) * (order + 2))
            term = term * zs / (order + 1)
        b[small], c[small] = bs, cs
    return ez, b, c


def _exact_maps(omega2, damping, dt: float):
    """(A, P, Q) of the exact solution of each mode over one step, loads linear in time.

    eta'' + c eta' + k eta = f(t), f linear from f_n to f_{n+1}: x_{n+1} = e^{F h} x_n +
    h b(F h) g f_n + h c(F h) g f_{n+1}, F = [[0, 1], [-k, -c]], g = [0, 1], by
    Lagrange interpolation on the two eigenvalues of F h (the closed form, exact to
    round-off at any omega h); modes with (nearly) coincident eigenvalues by the matrix
    exponential of the augmented matrix.
    """
    import scipy.linalg

    h = float(dt)
    k, c = np.asarray(omega2, dtype=float), np.asarray(damping, dtype=float)
    root = np.sqrt(c.astype(complex) ** 2 - 4.0 * k)
    mu1, mu2 = 0.5 * h * (-c + root), 0.5 * h * (-c - root)
    n = k.size
    x = np.zeros((n, 2, 2))
    x[:, 0, 1], x[:, 1, 0], x[:, 1, 1] = h, -k * h, -c * h
    eye = np.eye(2)
    e1, b1, c1 = _phi_functions(mu1)
    e2, b2, c2 = _phi_functions(mu2)
    delta = mu1 - mu2
    distinct = np.abs(delta) > 1e-4
    safe = np.where(distinct, delta, 1.0)

    def matrix(f1, f2):
        # f(X) = (f1 (X - mu2 I) - f2 (X - mu1 I)) / (mu1 - mu2)
        out = (f1[:, None, None] * (x - mu2[:, None, None] * eye)
               - f2[:, None, None] * (x - mu1[:, None, None] * eye)) / safe[:, None, None]
        return out.real

    a = matrix(e1, e2)
    p = h * matrix(b1, b2)[:, :, 1]
    q = h * matrix(c1, c2)[:, :, 1]
    for j in np.nonzero(~distinct)[0]:
        aug = np.zeros((4, 4))
        aug[:2, :2] = x[j]
        aug[1, 2] = h
        aug[2, 3] = 1.0
        big = scipy.linalg.expm(aug)
        a[j] = big[:2, :2]
        gamma0, gamma1 = big[:2, 2], big[:2, 3]  # constant and unit-ramp (tau/h) load
        p[j], q[j] = gamma0 - gamma1, gamma1
    return a, p, q


def _maps(plant: ModalBeam, method: str, dt: float, gamma: float):
    if method == "newmark":
        return _newmark_maps(plant.omega2, plant.damping, dt, gamma)
    return _exact_maps(plant.omega2, plant.damping, dt)


# ============================================================== the closed loop
def _simulate(plant: ModalBeam, maps, rows: np.ndarray, gains, dt: float, steps: int,
              impulse: float) -> tuple[np.ndarray, np.ndarray]:
    """y_tip (P, steps + 1) and the control force u (P, steps + 1) for P input rows."""
    a, p, q = maps
    kp, ki, kd = gains
    count = plant.count
    positions = rows.shape[0]
    eta = np.zeros((positions, count))
    vel = np.zeros((positions, count))
    f_prev = np.zeros((positions, count))
    y = np.zeros((positions, steps + 1))
    u = np.zeros((positions, steps + 1))
    integral = np.zeros(positions)
    e_prev = np.zeros(positions)
    a00, a01, a10, a11 = a[:, 0, 0], a[:, 0, 1], a[:, 1, 0], a[:, 1, 1]
    p0, p1, q0, q1 = p[:, 0], p[:, 1], q[:, 0], q[:, 1]
    pulse = impulse * plant.disturbance
    for n in range(steps):
        e = -y[:, n]
        integral = integral + e * dt
        z = kp * e + ki * integral + kd * (e - e_prev) / dt
        e_prev = e
        f = rows * z[:, None]
        if n == 0:
            f = f + pulse
        eta, vel = (a00 * eta + a01 * vel + p0 * f_prev + q0 * f,
                    a10 * eta + a11 * vel + p1 * f_prev + q1 * f)
        f_prev = f
        y[:, n + 1] = eta @ plant.sensor
        u[:, n + 1] = z
    return y, u


def _loop_matrices(maps, sensor: np.ndarray, rows: np.ndarray, gains, dt: float,
                   residual: np.ndarray | None = None) -> np.ndarray:
    """Phi of the closed loop for each input row, shape (P, m, m), active states only.

    ``residual`` (P,): the quasi-static tip response (m/N) of modes left out of the
    eigenvalue problem to the control force, sum_j sensor_j row_j / omega_j^2, added to
    the sensed tip displacement (a residual-flexibility correction).
    """
    a, p, q = maps
    kp, ki, kd = gains
    k = sensor.size
    count = rows.shape[0]
    size = 2 * k + 3
    iz, i_s, ie = 2 * k, 2 * k + 1, 2 * k + 2
    base = np.zeros((size, size))
    j = np.arange(k)
    base[j, j], base[j, k + j] = a[:, 0, 0], a[:, 0, 1]
    base[k + j, j], base[k + j, k + j] = a[:, 1, 0], a[:, 1, 1]
    # sensed y_n = sensor . eta_n (+ residual u_n); e_{n+1} = -y_n;
    # u_{n+1} = (Kp + Ki dt + Kd/dt) e_{n+1} + Ki S_n - Kd/dt e_n
    sense = np.zeros((count, size))
    sense[:, :k] = sensor
    if residual is not None:
        sense[:, iz] = residual
    lz = -(kp + ki * dt + kd / dt) * sense
    lz[:, i_s] += ki
    lz[:, ie] += -kd / dt
    base[i_s, i_s] = 1.0
    phi = np.repeat(base[None], count, axis=0)
    phi[:, iz, :] = lz
    phi[:, i_s, :] -= dt * sense
    phi[:, ie, :] = -sense
    column_q = np.concatenate([q[:, 0][None, :] * rows, q[:, 1][None, :] * rows], axis=1)
    column_p = np.concatenate([p[:, 0][None, :] * rows, p[:, 1][None, :] * rows], axis=1)
    phi[:, : 2 * k, :] += column_q[:, :, None] * lz[:, None, :]
    phi[:, : 2 * k, iz] += column_p
    keep = list(range(2 * k + 1)) + ([i_s] if ki != 0.0 else []) + ([ie] if kd != 0.0 else [])
    return phi[np.ix_(np.arange(rows.shape[0]), keep, keep)]


def _radii(maps, plant: ModalBeam, rows: np.ndarray, gains, dt: float,
           stability_modes: int | None):
    """Per row: spectral radius, eigenvalue of largest modulus and its mode; modes used.

    The mode (1-based) is the one whose open-loop eigenvalue lies nearest the worst
    closed-loop one, within 0.1; 0 where none does (a pole of the controller).
    """
    kept = plant.count if stability_modes is None else min(int(stability_modes), plant.count)
    a, p, q = maps
    sub = (a[:kept], p[:kept], q[:kept])
    open_loop = np.linalg.eigvals(a) if a.shape[0] else np.zeros((0, 2), dtype=complex)
    radii = np.max(np.abs(open_loop), axis=1) if a.shape[0] else np.zeros(0)
    residual = None
    if kept < plant.count:
        residual = rows[:, kept:] @ (plant.sensor[kept:] / plant.omega2[kept:])
    radius = np.empty(rows.shape[0])
    worst = np.empty(rows.shape[0], dtype=complex)
    mode = np.zeros(rows.shape[0], dtype=int)
    chunk = max(1, int(2e7 // (2 * kept + 3) ** 3))
    for start in range(0, rows.shape[0], chunk):
        block = rows[start: start + chunk, :kept]
        extra = None if residual is None else residual[start: start + chunk]
        eig = np.linalg.eigvals(_loop_matrices(sub, plant.sensor[:kept], block, gains, dt,
                                               extra))
        index = np.argmax(np.abs(eig), axis=1)
        chosen = eig[np.arange(eig.shape[0]), index]
        radius[start: start + chunk] = np.abs(chosen)
        worst[start: start + chunk] = chosen
        if kept:
            distance = np.min(np.abs(chosen[:, None, None] - open_loop[None, :kept]), axis=2)
            nearest = np.argmin(distance, axis=1)
            close = distance[np.arange(nearest.size), nearest] <= 0.1
            mode[start: start + chunk] = np.where(close, nearest + 1, 0)
    if kept < plant.count:
        j = kept + int(np.argmax(radii[kept:]))
        low = radius < radii[j]
        radius[low] = radii[j]
        worst[low] = open_loop[j][int(np.argmax(np.abs(open_loop[j])))]
        mode[low] = j + 1
    return radius, worst, mode, kept


def loop_matrix(
    beam: Beam | ModalBeam,
    gains: Sequence[float],
    at: float,
    *,
    method: str = "newmark",
    modes: int | None = None,
    dt: float = 0.02,
    gamma: float = 0.0,
    load: str = "consistent",
    damping_ratio: float | None = None,
) -> np.ndarray:
    """The closed-loop one-step matrix Phi after the pulse, X_{n+1} = Phi X_n.

    Parameters
    ----------
    beam : Beam or ModalBeam
        The beam.
    gains : (Kp, Ki, Kd)
        N/m, N/(m s), N s/m.
    at : float
        Position of the control force, m.
    method, modes, dt, gamma, load, damping_ratio
        See :func:`impulse_response`.

    Returns
    -------
    ndarray, shape (m, m)
        On [eta (k), eta' (k), previous force u_n, error sum S_n (if Ki != 0),
        previous error e_n (if Kd != 0)] of all kept modes (no truncation for the
        eigenvalue problem; a dense matrix of size about 2k + 3).
    """
    gains = _check_gains(gains)
    plant = modal_beam(beam, modes, damping_ratio)
    dt = check_positive("dt", dt)
    maps = _maps(plant, _check_method(method), dt, check_nonnegative("gamma", gamma))
    rows = plant.input_rows(at, load, "at")
    return _loop_matrices(maps, plant.sensor, rows, gains, dt)[0]


# ================================================================== metrics
def _settling(time: np.ndarray, y: np.ndarray, band: float) -> float | None:
    """Last exit from |y| < band * peak (first sample after the last one outside), s."""
    peak = float(np.max(np.abs(y)))
    if peak == 0.0 or not math.isfinite(peak):
        return None
    # feedback.settling_time on the envelope 1 + |y|/peak about the final value 1:
    # outside exactly where |y| >= band * peak
    return settling_time(time, 1.0 + np.abs(y) / peak, 1.0, band, "both")


def _settling_interpolated(time: np.ndarray, y: np.ndarray, band: float) -> float | None:
    """The band crossing after the last sample outside, interpolated linearly, s."""
    magnitude = np.abs(y)
    peak = float(np.max(magnitude))
    if peak == 0.0 or not math.isfinite(peak):
        return None
    limit = band * peak
    outside = np.nonzero(magnitude >= limit)[0]
    last = int(outside[-1])
    if last + 1 >= y.size:
        return None
    drop = magnitude[last] - magnitude[last + 1]
    fraction = (magnitude[last] - limit) / drop if drop > 0 else 1.0
    return float(time[last] + fraction * (time[last + 1] - time[last]))


@dataclass(frozen=True, eq=False)
class ImpulseResponse:
    """Tip response to the pulse with the PID loop closed.

    Attributes
    ----------
    time : ndarray, shape (N,)
        0, dt, ..., t_end, s.
    tip : ndarray, shape (N,)
        y_tip, m.
    control : ndarray, shape (N,)
        The control force u at the samples, N.
    position : float
        Requested position of the control force, m.
    applied_position : float
        Where it acts (the nearest node for ``load='node'``), m.
    gains : (Kp, Ki, Kd)
        N/m, N/(m s), N s/m.
    method : str
        ``newmark`` or ``exact``.
    modes : int
        Number of modes of the model (all modes of the FE model unless truncated).
    truncated : bool
        True for a modal-truncation model (fewer modes than DOFs).
    dt, gamma : float
        Step (s) and Newmark decay factor.
    band : float
        Settling band, fraction of the peak.
    spectral_radius : float
        Of the closed-loop one-step map.
    worst_eigenvalue : complex
        Its eigenvalue of largest modulus.
    worst_mode : int
        The bending mode (1-based) whose open-loop eigenvalue lies nearest
        ``worst_eigenvalue`` (within 0.1); 0 for a pole of the controller (e.g. the slow
        pole of the integral action).
    stability_modes : int
        Modes in the eigenvalue problem (the rest as residual flexibility, their own
        eigenvalues at their open-loop radius).
    """

    time: np.ndarray = field(repr=False)
    tip: np.ndarray = field(repr=False)
    control: np.ndarray = field(repr=False)
    position: float
    applied_position: float
    gains: tuple[float, float, float]
    method: str
    modes: int
    truncated: bool
    dt: float
    gamma: float
    band: float
    spectral_radius: float
    worst_eigenvalue: complex
    worst_mode: int
    stability_modes: int

    @property
    def stable(self) -> bool:
        """Spectral radius < 1: the loop is asymptotically stable."""
        return bool(self.spectral_radius < 1.0 - _RADIUS_TOLERANCE)

    @property
    def peak(self) -> float:
        """max |y_tip|, m."""
        return float(np.max(np.abs(self.tip)))

    @property
    def peak_time(self) -> float:
        """Time of the peak |y_tip|, s."""
        return float(self.time[int(np.argmax(np.abs(self.tip)))])

    @property
    def rms(self) -> float:
        """RMS of y_tip over the run, m."""
        return rms(self.tip)

    @property
    def settling_time(self) -> float | None:
        """Last exit from the band (None if not stable or not settled), s."""
        return _settling(self.time, self.tip, self.band) if self.stable else None

    @property
    def settling_time_interpolated(self) -> float | None:
        """The band crossing interpolated between samples (None if not stable), s."""
        return _settling_interpolated(self.time, self.tip, self.band) if self.stable else None

    @property
    def worst_pole(self) -> complex:
        """s-plane equivalent log(mu)/dt of the worst eigenvalue mu, 1/s (aliased)."""
        mu = self.worst_eigenvalue
        return complex(np.log(mu) / self.dt) if mu != 0 else complex(-np.inf, 0.0)

    def summary(self) -> dict:
        """``{"SettlingTime", "RMS", "PeakDisplacement", "stable", "spectral_radius"}``."""
        return {
            "SettlingTime": self.settling_time,
            "RMS": self.rms,
            "PeakDisplacement": self.peak,
            "stable": self.stable,
            "spectral_radius": float(self.spectral_radius),
        }

    def to_dict(self) -> dict:
        """The summary plus the interpolated settling time, peak time, worst pole and setup."""
        pole = self.worst_pole
        return dict(
            self.summary(),
            SettlingTimeInterpolated=self.settling_time_interpolated,
            PeakTime=self.peak_time,
            worst_pole=[float(pole.real), float(pole.imag)], worst_mode=self.worst_mode,
            position=self.position, applied_position=self.applied_position,
            gains=list(self.gains), method=self.method, modes=self.modes,
            truncated=self.truncated, dt=self.dt, gamma=self.gamma,
            stability_modes=self.stability_modes,
        )


def _setup(beam, gains, method, modes, dt, gamma, t_end, impulse, load, band, stability_modes,
           damping_ratio):
    gains = _check_gains(gains)
    method = _check_method(method)
    load = _check_load(load)
    dt = check_positive("dt", dt)
    gamma = check_nonnegative("gamma", gamma)
    t_end = check_positive("t_end", t_end)
    steps = int(math.floor(t_end / dt + 1e-9))
    if steps < 2:
        raise ResvibError(f"t_end = {t_end!r}: must be at least two steps of dt = {dt} s")
    impulse = check_finite("impulse", impulse)
    band = check_positive("band", band)
    if band >= 1.0:
        raise ResvibError(f"band = {band!r}: must be a fraction of the peak, 0 < band < 1")
    if stability_modes is not None and (
            isinstance(stability_modes, bool)
            or not isinstance(stability_modes, (int, np.integer)) or stability_modes < 1):
        raise ResvibError(
            f"stability_modes = {stability_modes!r}: must be None (all) or an integer >= 1")
    plant = modal_beam(beam, modes, damping_ratio)
    maps = _maps(plant, method, dt, gamma)
    return gains, method, load, dt, gamma, steps, impulse, band, plant, maps


def impulse_response(
    beam: Beam | ModalBeam,
    gains: Sequence[float],
    at: float,
    *,
    method: str = "newmark",
    modes: int | None = None,
    dt: float = 0.02,
    gamma: float = 0.0,
    t_end: float = 3.0,
    impulse: float = 1.0,
    load: str = "consistent",
    band: float = 0.02,
    stability_modes: int | None = STABILITY_MODES,
    damping_ratio: float | None = None,
) -> ImpulseResponse:
    """Tip response to a one-sample tip pulse with the PID force at ``at`` (Figure 2.24).

    Parameters
    ----------
    beam : Beam or ModalBeam
        The beam (its C as modal damping; the thesis' is undamped, C = 0).
    gains : (Kp, Ki, Kd)
        PID gains, N/m, N/(m s), N s/m. (0, 0, 0) is control off.
    at : float
        Position of the control force, m from the root, 0 < at <= L.
    method : {'newmark', 'exact'}
        Newmark's method, or the exact solution of the same sampled loop.
    modes : int, optional
        Modal truncation to the lowest ``modes`` bending modes; None (default) is the
        full FE model.
    dt : float
        Sample and integration step, s (default 0.02 s: a 50 Hz controller).
    gamma : float
        Newmark decay factor >= 0 (0: average acceleration, no algorithmic damping).
    t_end : float
        Length of the run, s.
    impulse : float
        The tip force sample at t = dt, N (zero at every other sample).
    load : {'consistent', 'node'}
        How the point force enters the FE model (see :meth:`ModalBeam.load_vectors`).
    band : float
        Settling band as a fraction of the peak |y_tip|.
    stability_modes : int, optional
        Modes in the eigenvalue problem of the stability check; None uses all.
    damping_ratio : float, optional
        Uniform modal damping ratio instead of the beam's C.

    Returns
    -------
    ImpulseResponse

    Raises
    ------
    ResvibError
        For bad gains, a position off the beam, an unknown method or load, or bad
        step, decay factor, run length, band or mode counts.
    """
    gains, method, load, dt, gamma, steps, impulse, band, plant, maps = _setup(
        beam, gains, method, modes, dt, gamma, t_end, impulse, load, band, stability_modes,
        damping_ratio)
    rows = plant.input_rows(at, load, "at")
    y, u = _simulate(plant, maps, rows, gains, dt, steps, impulse)
    radius, worst, mode, kept = _radii(maps, plant, rows, gains, dt, stability_modes)
    position = float(plant._check_positions(at, "at")[0])
    return ImpulseResponse(
        time=dt * np.arange(steps + 1), tip=y[0], control=u[0], position=position,
        applied_position=float(plant.applied_positions(position, load)[0]), gains=gains,
        method=method, modes=plant.count, truncated=plant.count < plant.model.n_dof, dt=dt,
        gamma=gamma, band=band, spectral_radius=float(radius[0]),
        worst_eigenvalue=complex(worst[0]), worst_mode=int(mode[0]), stability_modes=kept,
    )


def impulse_summary(
    beam: Beam | ModalBeam,
    gains: Sequence[float],
    at: float,
    method: str = "newmark",
    modes: int | None = None,
    **options,
) -> dict:
    """``resvib impulse --json``: the figures of :func:`impulse_response`.

    Parameters
    ----------
    beam, gains, at, method, modes
        See :func:`impulse_response`.
    **options
        ``dt``, ``gamma``, ``t_end``, ``impulse``, ``load``, ``band``,
        ``stability_modes``, ``damping_ratio`` of :func:`impulse_response`.

    Returns
    -------
    dict
        ``SettlingTime`` (s, None if not stable or not settled), ``RMS`` (m),
        ``PeakDisplacement`` (m), ``stable`` (bool), ``spectral_radius``.
    """
    return impulse_response(beam, gains, at, method=method, modes=modes, **options).summary()


# =================================================================== placement
@dataclass(frozen=True, eq=False)
class PlacementSweep:
    """Figures of the loop for every position of the control force.

    Attributes
    ----------
    positions, applied_positions : ndarray, shape (P,)
        Requested positions and where the force acts, m.
    settling_time, settling_time_interpolated : ndarray
        s; NaN where the loop is not stable or not settled.
    rms, peak : ndarray
        RMS and peak of y_tip, m.
    spectral_radius : ndarray
        Of the closed-loop one-step map.
    stable : ndarray of bool
        Spectral radius < 1.
    worst_mode : ndarray of int
        The mode of the eigenvalue of largest modulus (see :class:`ImpulseResponse`).
    gains : (Kp, Ki, Kd)
    method : str
    modes : int
        Modes of the model.
    truncated : bool
        Modal-truncation model.
    dt, gamma, t_end, band : float
    load : str
    stability_modes : int
    seconds : float
        Wall-clock time of the sweep, s.
    """

    positions: np.ndarray = field(repr=False)
    applied_positions: np.ndarray = field(repr=False)
    settling_time: np.ndarray = field(repr=False)
    settling_time_interpolated: np.ndarray = field(repr=False)
    rms: np.ndarray = field(repr=False)
    peak: np.ndarray = field(repr=False)
    spectral_radius: np.ndarray = field(repr=False)
    stable: np.ndarray = field(repr=False)
    worst_mode: np.ndarray = field(repr=False)
    gains: tuple[float, float, float]
    method: str
    modes: int
    truncated: bool
    dt: float
    gamma: float
    t_end: float
    band: float
    load: str
    stability_modes: int
    seconds: float

    def optimum(self, criterion: str = "settling") -> dict | None:
        """Best stable position for a criterion, None if no position qualifies.

        Parameters
        ----------
        criterion : {'settling', 'rms'}
            Smallest interpolated settling time (ties by RMS), or smallest RMS.

        Returns
        -------
        dict or None
            ``position``, ``applied_position`` (m), ``criterion``, ``value``,
            ``SettlingTime``, ``SettlingTimeInterpolated``, ``RMS``,
            ``PeakDisplacement``, ``spectral_radius`` and ``tied``: the positions (m)
            with the same grid settling time (for 'settling').
        """
        if criterion not in CRITERIA:
            raise ResvibError(f"criterion = {criterion!r}: must be one of {', '.join(CRITERIA)}")
        if criterion == "settling":
            key = np.where(self.stable, self.settling_time_interpolated, np.nan)
        else:
            key = np.where(self.stable, self.rms, np.nan)
        if not np.any(np.isfinite(key)):
            return None
        best = np.nanmin(key)
        candidates = np.nonzero(key == best)[0]
        i = int(candidates[np.argmin(self.rms[candidates])])
        tied = []
        if criterion == "settling":
            grid = self.settling_time[i]
            tied = [float(x) for x in self.positions[self.stable & (self.settling_time == grid)]]
        return {
            "position": float(self.positions[i]),
            "applied_position": float(self.applied_positions[i]),
            "criterion": criterion, "value": float(best),
            "SettlingTime": _none(self.settling_time[i]),
            "SettlingTimeInterpolated": _none(self.settling_time_interpolated[i]),
            "RMS": float(self.rms[i]), "PeakDisplacement": float(self.peak[i]),
            "spectral_radius": float(self.spectral_radius[i]), "tied": tied,
        }

    def stable_ranges(self) -> list[tuple[float, float]]:
        """Runs of consecutive stable positions as (first, last), m."""
        ranges, start = [], None
        for i, ok in enumerate(self.stable):
            if ok and start is None:
                start = i
            if start is not None and (not ok or i == self.stable.size - 1):
                end = i if ok else i - 1
                ranges.append((float(self.positions[start]), float(self.positions[end])))
                start = None
        return ranges

    def rows(self) -> list[dict]:
        """One dict per position with the :data:`CSV_COLUMNS` keys (None for NaN)."""
        return [
            {"position": float(self.positions[i]),
             "applied_position": float(self.applied_positions[i]),
             "SettlingTime": _none(self.settling_time[i]),
             "SettlingTimeInterpolated": _none(self.settling_time_interpolated[i]),
             "RMS": float(self.rms[i]), "PeakDisplacement": float(self.peak[i]),
             "stable": bool(self.stable[i]),
             "spectral_radius": float(self.spectral_radius[i]),
             "worst_mode": int(self.worst_mode[i])}
            for i in range(self.positions.size)
        ]

    def to_dict(self) -> dict:
        """``resvib place --json``: setup, optima, stable ranges and the rows."""
        return {
            "gains": list(self.gains), "method": self.method, "modes": self.modes,
            "truncated": self.truncated, "dt": self.dt, "gamma": self.gamma,
            "t_end": self.t_end, "band": self.band, "load": self.load,
            "stability_modes": self.stability_modes,
            "optimum_settling": self.optimum("settling"), "optimum_rms": self.optimum("rms"),
            "stable_ranges": [list(r) for r in self.stable_ranges()],
            "stable_count": int(np.count_nonzero(self.stable)),
            "rows": self.rows(), "seconds": self.seconds,
        }

    def to_csv(self, path: str | Path | None = None) -> str:
        """The rows as CSV text (:data:`CSV_COLUMNS`, empty cells for None); written to
        ``path`` if given."""
        buffer = io.StringIO()
        writer = csv.writer(buffer, lineterminator="\n")
        writer.writerow(CSV_COLUMNS)
        for row in self.rows():
            writer.writerow(["" if row[k] is None else row[k] for k in CSV_COLUMNS])
        text = buffer.getvalue()
        if path is not None:
            Path(path).write_text(text, encoding="utf-8")
        return text


def _none(value) -> float | None:
    return None if value is None or not math.isfinite(float(value)) else float(value)


def _figures(time, y, stable, band):
    """(grid t_s, interpolated t_s, RMS, peak) arrays for the rows of y."""
    count = y.shape[0]
    ts, tsi = np.full(count, np.nan), np.full(count, np.nan)
    for i in range(count):
        if stable[i]:
            a, b = _settling(time, y[i], band), _settling_interpolated(time, y[i], band)
            ts[i] = np.nan if a is None else a
            tsi[i] = np.nan if b is None else b
    return ts, tsi, np.sqrt(np.mean(y**2, axis=1)), np.max(np.abs(y), axis=1)


def placement_sweep(
    beam: Beam | ModalBeam,
    gains: Sequence[float],
    positions,
    *,
    method: str = "newmark",
    modes: int | None = None,
    dt: float = 0.02,
    gamma: float = 0.0,
    t_end: float = 3.0,
    impulse: float = 1.0,
    load: str = "consistent",
    band: float = 0.02,
    stability_modes: int | None = STABILITY_MODES,
    damping_ratio: float | None = None,
    chunk: int = 128,
) -> PlacementSweep:
    """Settling time, RMS, peak and stability for every position of the control force.

    The FE model is built and decomposed once; the positions are stepped together.

    Parameters
    ----------
    beam, gains, method, modes, dt, gamma, t_end, impulse, load, band, stability_modes,
    damping_ratio
        See :func:`impulse_response`.
    positions : sequence of float
        Positions of the control force, m (0 < x <= L); see :func:`parse_range`.
    chunk : int
        Positions stepped together (memory: about 5 chunk x modes floats).

    Returns
    -------
    PlacementSweep
    """
    started = _time.perf_counter()
    gains, method, load, dt, gamma, steps, impulse, band, plant, maps = _setup(
        beam, gains, method, modes, dt, gamma, t_end, impulse, load, band, stability_modes,
        damping_ratio)
    if isinstance(chunk, bool) or not isinstance(chunk, (int, np.integer)) or chunk < 1:
        raise ResvibError(f"chunk = {chunk!r}: must be an integer >= 1")
    x = plant._check_positions(positions, "positions")
    if x.size == 0:
        raise ResvibError("positions = []: give at least one position")
    rows = plant.input_rows(x, load, "positions")
    time = dt * np.arange(steps + 1)
    radius, _, worst_mode, kept = _radii(maps, plant, rows, gains, dt, stability_modes)
    stable = radius < 1.0 - _RADIUS_TOLERANCE
    parts = []
    for start in range(0, x.size, int(chunk)):
        y, _ = _simulate(plant, maps, rows[start: start + chunk], gains, dt, steps, impulse)
        parts.append(_figures(time, y, stable[start: start + chunk], band))
    ts, tsi, rms_values, peak = (np.concatenate([p[i] for p in parts]) for i in range(4))
    return PlacementSweep(
        positions=x, applied_positions=plant.applied_positions(x, load), settling_time=ts,
        settling_time_interpolated=tsi, rms=rms_values, peak=peak, spectral_radius=radius,
        stable=stable, worst_mode=worst_mode, gains=gains, method=method, modes=plant.count,
        truncated=plant.count < plant.model.n_dof, dt=dt, gamma=gamma, t_end=steps * dt, band=band,
        load=load, stability_modes=kept, seconds=_time.perf_counter() - started,
    )


def parse_range(text: str) -> np.ndarray:
    """Positions from ``"start:stop:count"`` (m), e.g. ``"0.001:0.504:504"``.

    Returns ``count`` equally spaced positions from start to stop inclusive.
    """
    return parse_grid(text, "range", "start:stop:count, e.g. 0.001:0.504:504",
                      increasing=True)


# ============================================================== optimisation
@dataclass(frozen=True)
class PlacementOptimum:
    """Result of :func:`optimise_placement`.

    Attributes
    ----------
    position : float
        Optimal position of the control force, m.
    gains : (Kp, Ki, Kd)
        The gains (optimised too if asked), N/m, N/(m s), N s/m.
    criterion : str
        ``settling`` (interpolated settling time, s) or ``rms`` (m).
    value : float
        The criterion at the optimum.
    figures : dict
        :meth:`ImpulseResponse.to_dict` at the optimum.
    grid_position, grid_value : float
        The best grid point that bracketed the search, m and criterion units.
    bracket : (float, float)
        Interval of the continuous search, m.
    evaluations : int
        Loop evaluations of the continuous search.
    seconds : float
        Wall-clock time, s.
    """

    position: float
    gains: tuple[float, float, float]
    criterion: str
    value: float
    figures: dict
    grid_position: float
    grid_value: float
    bracket: tuple[float, float]
    evaluations: int
    seconds: float

    def to_dict(self) -> dict:
        """JSON-ready form."""
        return {"position": self.position, "gains": list(self.gains),
                "criterion": self.criterion, "value": self.value, "figures": self.figures,
                "grid_position": self.grid_position, "grid_value": self.grid_value,
                "bracket": list(self.bracket), "evaluations": self.evaluations,
                "seconds": self.seconds}


def optimise_placement(
    beam: Beam | ModalBeam,
    gains: Sequence[float],
    *,
    criterion: str = "settling",
    bounds: tuple[float, float] | None = None,
    grid: int = 64,
    sweep: PlacementSweep | None = None,
    vary_gains: bool = False,
    gain_bounds: Sequence[tuple[float, float]] | None = None,
    tolerance: float = 1e-5,
    **options,
) -> PlacementOptimum:
    """Continuous optimisation of the control-force position (and optionally the gains).

    A grid (``sweep``, or ``grid`` equally spaced positions over ``bounds``) brackets the
    best stable position; ``scipy.optimize.minimize_scalar`` (bounded Brent) then refines
    it between the neighbouring grid points, with consistent nodal loads so that the
    criterion is continuous in x. With ``vary_gains`` Nelder-Mead then moves (x, Kp, Ki,
    Kd) together within ``bounds`` and ``gain_bounds``. Unstable or unsettled points are
    penalised above every feasible value, so the result is always stable; it is never
    worse than the best grid point.

    Parameters
    ----------
    beam : Beam or ModalBeam
        The beam.
    gains : (Kp, Ki, Kd)
        Gains (the start when ``vary_gains``), N/m, N/(m s), N s/m.
    criterion : {'settling', 'rms'}
        Interpolated settling time (s) or RMS of y_tip (m).
    bounds : (float, float), optional
        Search interval, m; default (L/grid, L).
    grid : int
        Grid points when no ``sweep`` is given (>= 3).
    sweep : PlacementSweep, optional
        A sweep to bracket from (its gains and setup should match ``options``).
    vary_gains : bool
        Optimise the gains too.
    gain_bounds : three (low, high) pairs, optional
        Gain box for ``vary_gains``; default (0, 4 |g| + 1) each.
    tolerance : float
        Position tolerance of the bounded search, m.
    **options
        ``method``, ``modes``, ``dt``, ``gamma``, ``t_end``, ``impulse``, ``band``,
        ``stability_modes``, ``damping_ratio`` of :func:`impulse_response` (``load`` is
        ``consistent``).

    Returns
    -------
    PlacementOptimum

    Raises
    ------
    ResvibError
        For a bad criterion, bounds or grid, or when no grid point is stable.
    """
    import scipy.optimize

    started = _time.perf_counter()
    if criterion not in CRITERIA:
        raise ResvibError(f"criterion = {criterion!r}: must be one of {', '.join(CRITERIA)}")
    if "load" in options:
        raise ResvibError("load: optimise_placement uses consistent loads (continuous in x)")
    gains = _check_gains(gains)
    modes = options.pop("modes", None)
    damping_ratio = options.pop("damping_ratio", None)
    plant = modal_beam(beam, modes, damping_ratio)
    length = plant.beam.length
    if isinstance(grid, bool) or not isinstance(grid, (int, np.integer)) or grid < 3:
        raise ResvibError(f"grid = {grid!r}: must be an integer >= 3")
    if bounds is None:
        bounds = (length / grid, length)
    try:
        lo, hi = (float(b) for b in bounds)
    except (TypeError, ValueError):
        raise ResvibError(f"bounds = {bounds!r}: must be (low, high) in m") from None
    if not (0.0 < lo < hi <= length * (1 + 1e-9)):
        raise ResvibError(f"bounds = {bounds!r}: must satisfy 0 < low < high <= L = {length} m")
    tolerance = check_positive("tolerance", tolerance)
    if sweep is None:
        sweep = placement_sweep(plant, gains, np.linspace(lo, hi, int(grid)), **options)
    key = sweep.settling_time_interpolated if criterion == "settling" else sweep.rms
    key = np.where(sweep.stable & (sweep.positions >= lo) & (sweep.positions <= hi), key, np.nan)
    if not np.any(np.isfinite(key)):
        raise ResvibError(
            f"bounds = ({lo}, {hi}): no grid position gives a stable, settled loop with "
            f"gains {list(gains)}"
        )
    i = int(np.nanargmin(key))
    penalty = 10.0 * float(np.nanmax(key)) + 1.0
    evaluations = 0

    def evaluate(x: float, g) -> tuple[float, ImpulseResponse]:
        nonlocal evaluations
        evaluations += 1
        response = impulse_response(plant, g, x, load="consistent", **options)
        value = (response.settling_time_interpolated if criterion == "settling"
                 else response.rms)
        if not response.stable or value is None:
            return penalty + response.spectral_radius, response
        return float(value), response

    left = float(sweep.positions[max(i - 1, 0)])
    right = float(sweep.positions[min(i + 1, sweep.positions.size - 1)])
    left, right = max(left, lo), min(right, hi)
    best_x, best_g = float(sweep.positions[i]), gains
    best_value, best_response = evaluate(best_x, gains)
    if right > left:
        found = scipy.optimize.minimize_scalar(
            lambda x: evaluate(float(x), gains)[0], bounds=(left, right), method="bounded",
            options={"xatol": tolerance})
        value, response = evaluate(float(found.x), gains)
        if value < best_value:
            best_x, best_value, best_response = float(found.x), value, response
    if vary_gains:
        if gain_bounds is None:
            gain_bounds = [(0.0, 4.0 * abs(g) + 1.0) for g in gains]
        box = [(lo, hi)] + [tuple(float(v) for v in pair) for pair in gain_bounds]
        if len(box) != 4 or any(len(pair) != 2 or pair[1] <= pair[0] for pair in box):
            raise ResvibError(f"gain_bounds = {gain_bounds!r}: must be three (low, high) pairs")
        start = np.array([best_x, *best_g], dtype=float)
        found = scipy.optimize.minimize(
            lambda v: evaluate(float(v[0]), tuple(v[1:]))[0], start, method="Nelder-Mead",
            bounds=box, options={"maxfev": 300, "xatol": tolerance, "fatol": 1e-6})
        value, response = evaluate(float(found.x[0]), tuple(found.x[1:]))
        if value < best_value:
            best_x, best_g, best_value, best_response = (
                float(found.x[0]), tuple(float(v) for v in found.x[1:]), value, response)
    if not best_response.stable:
        raise ResvibError("optimise_placement: no stable optimum found")
    return PlacementOptimum(
        position=best_x, gains=tuple(best_g), criterion=criterion, value=best_value,
        figures=best_response.to_dict(), grid_position=float(sweep.positions[i]),
        grid_value=float(key[i]), bracket=(left, right), evaluations=evaluations,
        seconds=_time.perf_counter() - started,
    )


# ====================================================================== plots
def plot_impulse(path: str | Path, responses: Sequence[ImpulseResponse],
                 labels: Sequence[str] | None = None, title: str = "") -> None:
    """Tip displacement of one or more impulse responses (as Figure 2.25), one PNG.

    Parameters
    ----------
    path : str or Path
        PNG file.
    responses : sequence of ImpulseResponse
        E.g. control off (gains 0) and control on.
    labels : sequence of str, optional
        Legend entries; default gains and verdict.
    title : str
        Figure title.
    """
    from . import plot  # selects the Agg backend

    plt = plot.plt
    if isinstance(responses, ImpulseResponse):
        responses = [responses]
    fig, ax = plt.subplots(figsize=(7.0, 4.0))
    for k, response in enumerate(responses):
        label = labels[k] if labels is not None else (
            f"Kp={response.gains[0]:g}, Ki={response.gains[1]:g}, Kd={response.gains[2]:g} "
            f"(rho={response.spectral_radius:.4f})")
        ax.plot(response.time, response.tip, label=label, lw=1.2)
    if responses:
        last = responses[-1]
        limit = last.band * last.peak
        ax.axhline(limit, color="0.5", lw=0.6, ls=":")
        ax.axhline(-limit, color="0.5", lw=0.6, ls=":")
    ax.set(xlabel="t (s)", ylabel="tip displacement y_tip (m)", title=title)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="upper right")
    plot._save(fig, path)


def plot_placement(path: str | Path, sweep: PlacementSweep, title: str = "") -> None:
    """Settling time, RMS and spectral radius against the control-force position, one PNG."""
    from . import plot  # selects the Agg backend

    plt = plot.plt
    x = 1e3 * sweep.positions
    fig, axes = plt.subplots(3, 1, figsize=(7.0, 7.2), sharex=True)
    axes[0].plot(x, sweep.settling_time, ".", ms=2, label="grid")
    axes[0].plot(x, sweep.settling_time_interpolated, lw=0.8, label="interpolated")
    best = sweep.optimum("settling")
    if best is not None:
        axes[0].plot(1e3 * best["position"], best["value"], "r*", ms=9,
                     label=f"optimum {1e3 * best['position']:.1f} mm, {best['value']:.3f} s")
    axes[0].set_ylabel("settling time (s)")
    axes[0].legend(fontsize=8)
    axes[1].semilogy(x, np.where(sweep.stable, sweep.rms, np.nan), lw=0.9, label="stable")
    axes[1].semilogy(x[~sweep.stable], sweep.rms[~sweep.stable], "x", color="0.6", ms=3,
                     label="not stable (run of t_end)")
    axes[1].set_ylabel("RMS of y_tip (m)")
    axes[1].legend(fontsize=8)
    axes[2].plot(x, sweep.spectral_radius, lw=0.9)
    axes[2].axhline(1.0, color="r", lw=0.6)
    axes[2].set_ylabel("spectral radius")
    axes[2].set_xlabel("position of the control force L_c (mm)")
    for ax in axes:
        ax.grid(alpha=0.3)
    axes[0].set_title(title or (
        f"{sweep.method}, {'modes=' + str(sweep.modes) if sweep.truncated else 'full model'}, "
        f"dt={sweep.dt:g} s, gamma={sweep.gamma:g}"))
    plot._save(fig, path)
