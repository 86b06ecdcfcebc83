"""A flexible single link on a motor joint, moved by the joint angle (thesis 2.6, chapter 3).

:class:`Link` is the ``[link]`` table of a model file: a straight rectangular link of
length L on a revolute joint at O, driven by a motor through a rotational spring K_m
(the joint flexibility of the servo and its gearbox, eq. 2.56), with payloads (lumped
mass and rotary inertia) and the sensor (an accelerometer, itself a lumped mass) at given
radii, and Rayleigh damping C = a M + b K (eq. 2.57). The link is an isotropic strip
(Young's modulus) or a laminate (:class:`~resvib.laminate.Laminate`, classical
lamination theory) whose effective modulus follows from a stiffness model, or is
calibrated to a measured first frequency.

Formulation
-----------
The finite elements live in the frame that rotates with the motor angle theta(t) (rad,
counter-clockwise about z). The model coordinates q are the elastic displacements of
the link in that frame (eq. 2.49-2.56): the root rotation relative to the motor (the
spring K_m) and the axial (x), transverse (y) displacements and rotations (rz) of the
nodes; the motor node is fixed. The absolute displacement of the link is
``r theta + q``, with ``r`` the rigid rotation of the undeformed link (y = x, rz = 1
at every node), so the linearised equations of motion are

    M q'' + C q' + K q = -M r theta''                                 (eq. 2.63-2.64)

i.e. the joint angle is the input ``theta`` and acts through ``B2 = -M r``: the
tangential inertia load -rho A x theta'' of every element, in its consistent nodal form,
plus -m_p x_p theta'' and -I_p theta'' at every payload. This is the corrected
eq. 2.63-2.64 (DESIGN.md section 5: the printed equations multiply by h twice and
repeat q2y for q3y); the thesis' element-midpoint load is the same load lumped at the
element centre and converges to it. Damping acts on the elastic velocities (material
damping), so B1 = 0, and the motor angle itself does not load the link (B0 = 0): a
link at rest has no elastic deflection whatever its angle.

The centripetal acceleration -x theta'^2 is radial. Its load -rho A x theta'^2 is
axial and linear in the signal theta'^2: with ``axial=True`` it is the second input
``omega_squared`` (rad^2/s^2, see :meth:`Link.inputs`), which strains the link
axially but does not move the sensor, because axial and transverse motion of a straight
beam decouple in this linear model. The products of theta' with the elastic
coordinates (centrifugal stiffening, the theta'^2 softening of the transverse
coordinate, Coriolis forces) are parametric and are neglected: they act only while the
link moves (theta' = 0 in the residual window) and shift the first frequency by the
fraction :meth:`Link.centrifugal_frequency_shift` (+0.25 % for the steel link at its
fastest, pi rad/s, and +0.1 to +0.16 % for the composite links at 2.09 rad/s; see its
docstring). Gravity enters only when the motion plane is
vertical (``gravity=True``: inputs ``gravity_axial`` and ``gravity_transverse``, the
components of g in the link frame, m/s^2); the thesis' plane is horizontal (2.6.5).

Signals
-------
The sensor signal (section 2.6.5) is the acceleration of the sensor point perpendicular
to the link, in absolute terms ``a_R = x_s theta'' + v_s''``. The model output
``sensor`` is v_s (m), so ``Response.output_acceleration("sensor")`` is the elastic
part; :func:`sensor_acceleration` adds x_s theta''. After the move theta'' = 0 and the
two are equal, so residual RMS values need no correction.

Model coordinates and names: ``n1_rz`` (root rotation relative to the motor, rad), then
node by node from the root ``n{k}_x`` (with ``axial=True``), ``n{k}_y`` (m), ``n{k}_rz``
(rad). Outputs: ``root_rz`` (joint deflection, rad), ``tip_y`` (m), ``sensor`` (m, last:
the default output of a response). Units are SI throughout; angles in degrees appear
only in :func:`move` and in model files' ply angles.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import scipy.linalg

from ..errors import ResvibError, check_count, check_finite, check_nonnegative, check_positive
from ..laminate import Laminate, Ply
from ..model import LinearModel
from ..motion import TrapezoidalProfile, profile_from_notation, trapezoidal_batch
from ..signals import PiecewisePolynomial
from .frame import PlanarFrame, Section, member_stations, rayleigh_coefficients

__all__ = [
    "BUILTIN_LINKS",
    "LINK_KEYS",
    "LAMINATE_KEYS",
    "PLY_KEYS",
    "Link",
    "LinkMove",
    "Payload",
    "STIFFNESS_MODELS",
    "AngleSignal",
    "calibrate_parameter",
    "laminate_from_document",
    "laminate_from_table",
    "laminate_summary",
    "link_from_table",
    "membrane_modulus",
    "move",
    "move_cases",
    "move_response",
    "residual_rms",
    "sensor_acceleration",
    "sweep_link",
    "timing_half_periods",
]

#: built-in link models -> file in resvib/models/ (for io.BUILTIN_MODELS)
BUILTIN_LINKS = {
    "thesis-steel-link": "thesis_steel_link.toml",
    "composite-0-90": "composite_0_90.toml",
    "composite-45-45": "composite_45_45.toml",
}

#: stiffness models of a laminate link: narrow beam b/d11, plate D11 b (both per CLT)
STIFFNESS_MODELS = ("narrow", "plate")

_G = 9.81  # m/s^2, used by the gravity option


@dataclass(frozen=True)
class Payload:
    """A lumped payload on the link.

    Parameters
    ----------
    position : float
        Radius from the joint axis O, m (0 < position <= L).
    mass : float
        Translational mass m_p >= 0, kg (acts in x and y).
    rotary_inertia : float
        Rotary inertia I_p >= 0 about its centre (z axis), kg m^2.
    """

    position: float
    mass: float = 0.0
    rotary_inertia: float = 0.0


def _payload(value, label: str) -> Payload:
    if isinstance(value, Payload):
        return value
    if isinstance(value, Mapping):
        unknown = sorted(set(value) - {"position", "mass", "rotary_inertia"})
        if unknown:
            raise ResvibError(
                f"{label}: unknown key {unknown[0]!r} (allowed: position, mass, rotary_inertia)"
            )
        if "position" not in value:
            raise ResvibError(f"{label}: is missing the key 'position'")
        return Payload(**value)
    raise ResvibError(f"{label} = {value!r}: must be a table with position, mass, rotary_inertia")


def membrane_modulus(laminate: Laminate) -> float:
    """In-plane (membrane) effective modulus E_x = 1/(h a11) of a laminate strip, Pa.

    ``a = A^-1`` (the in-plane compliance); this is the modulus of the link bending about
    its strong axis (out of the motion plane), where the laminate bends in its own plane.
    """
    a, _, _ = laminate.abd()
    return float(1.0 / (laminate.thickness * np.linalg.inv(a)[0, 0]))


@dataclass(frozen=True)
class Link:
    """A flexible link on a motor joint (the ``[link]`` table), moved by the joint angle.

    Parameters
    ----------
    length : float
        L > 0, m (joint axis O to the free end B).
    width : float
        b > 0, m: out of the motion plane.
    thickness : float
        h > 0, m: in the motion plane; A = b h, I = b h^3/12 (in-plane bending).
    density : float
        rho > 0, kg/m^3.
    youngs_modulus : float
        E > 0, Pa (for a laminate: the effective modulus, see :meth:`from_laminate`).
    elements : int
        Number of equal elements (>= 1); nodes are added at the payloads and the sensor
        where they are not division points.
    joint_stiffness : float
        K_m > 0, N m/rad, between the motor and the link root; ``inf`` clamps the root.
    payloads : sequence of Payload or mappings
        Lumped payloads (position m, mass kg, rotary_inertia kg m^2).
    sensor_position : float, optional
        Radius of the sensor (accelerometer), m; default the free end.
    sensor_mass : float
        Mass of the sensor, kg, lumped at ``sensor_position`` (default 0).
    rayleigh : (a, b)
        C = a M + b K: a in 1/s, b in s (the thesis' beta = b).
    axial : bool
        Keep the axial DOFs (True: the thesis' 3 ne + 1 DOFs, and the centripetal input
        ``omega_squared``) or leave them out (bending only; the sensor signal is the same).
    gravity : bool
        The motion plane is vertical: add the gravity inputs (default False: horizontal,
        as in the thesis).
    laminate : Laminate, optional
        The lay-up the link is cut from (informational once ``youngs_modulus`` is set;
        used by :meth:`out_of_plane_frequencies`).
    stiffness_model : str
        How ``youngs_modulus`` was obtained: ``"isotropic"``, ``"narrow"``, ``"plate"`` or
        ``"calibrated"`` (reports only).
    name : str
        Label for reports.

    Examples
    --------
    The steel link of Table 2.10 (payload 15 mm from the end, sensor 55 mm inboard):

    >>> link = Link(0.5, 0.02, 0.0032, 7800, 200e9, elements=100, joint_stiffness=16000,
    ...             payloads=[Payload(0.485, 0.62)], sensor_position=0.43,
    ...             sensor_mass=0.054, rayleigh=(0.0, 3.8e-4))
    >>> link.linear_model().n_dof
    301
    >>> [round(float(f), 3) for f in link.natural_frequencies(2)]
    [3.167, 48.26]
    """

    length: float
    width: float
    thickness: float
    density: float
    youngs_modulus: float
    elements: int = 20
    joint_stiffness: float = math.inf
    payloads: tuple[Payload, ...] = ()
    sensor_position: float | None = None
    sensor_mass: float = 0.0
    rayleigh: tuple[float, float] = (0.0, 0.0)
    axial: bool = True
    gravity: bool = False
    laminate: Laminate | None = None
    stiffness_model: str = "isotropic"
    name: str = "link"

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        for key in ("length", "width", "thickness", "density", "youngs_modulus"):
            set_(self, key, check_positive(key, getattr(self, key)))
        set_(self, "elements", check_count("elements", self.elements))
        k = self.joint_stiffness
        try:
            k = float(k)
        except (TypeError, ValueError):
            raise ResvibError(f"joint_stiffness = {k!r}: must be a number > 0 or inf") from None
        if not (k == math.inf or (math.isfinite(k) and k > 0.0)):
            raise ResvibError(f"joint_stiffness = {self.joint_stiffness!r}: must be > 0 or inf")
        set_(self, "joint_stiffness", k)
        payloads = tuple(_payload(p, f"payloads[{i}]") for i, p in enumerate(self.payloads))
        for i, p in enumerate(payloads):
            self._check_position(f"payloads[{i}].position", p.position, allow_root=False)
            check_nonnegative(f"payloads[{i}].mass", p.mass)
            check_nonnegative(f"payloads[{i}].rotary_inertia", p.rotary_inertia)
        set_(self, "payloads", payloads)
        sensor = self.length if self.sensor_position is None else self.sensor_position
        set_(self, "sensor_position",
             self._check_position("sensor_position", sensor, allow_root=False))
        set_(self, "sensor_mass", check_nonnegative("sensor_mass", self.sensor_mass))
        if len(self.rayleigh) != 2:
            raise ResvibError(f"rayleigh = {self.rayleigh!r}: must be (a, b)")
        set_(self, "rayleigh", (check_nonnegative("rayleigh[0]", self.rayleigh[0]),
                                check_nonnegative("rayleigh[1]", self.rayleigh[1])))
        set_(self, "axial", bool(self.axial))
        set_(self, "gravity", bool(self.gravity))
        if self.stiffness_model not in ("isotropic", "calibrated") + STIFFNESS_MODELS:
            raise ResvibError(f"stiffness_model = {self.stiffness_model!r}: must be isotropic, "
                              "narrow, plate or calibrated")
        if self.laminate is not None and not isinstance(self.laminate, Laminate):
            raise ResvibError(f"laminate = {self.laminate!r}: must be a Laminate")
        set_(self, "name", str(self.name))

    def _check_position(self, label: str, position, allow_root: bool = True) -> float:
        x = check_finite(label, position)
        tolerance = 1e-9 * self.length
        low = -tolerance if allow_root else tolerance
        if not low <= x <= self.length + tolerance:
            raise ResvibError(
                f"{label} = {position!r}: must lie on the link, 0 < x <= {self.length} m"
            )
        return min(max(x, 0.0), self.length)

    # -------------------------------------------------------------- constructors
    @classmethod
    def from_laminate(cls, laminate: Laminate, width: float, length: float,
                      stiffness: str = "narrow", density: float | None = None,
                      **options) -> Link:
        """A link cut from a laminate, E from classical lamination theory.

        Parameters
        ----------
        laminate : Laminate
            The stack (thickness h = total ply thickness).
        width, length : float
            b and L, m.
        stiffness : {"narrow", "plate"}
            EI/b = 1/d11 (narrow beam, the other curvatures free) or D11 (plate, the
            transverse curvature suppressed); E = 12 (EI/b)/h^3.
        density : float, optional
            kg/m^3; default the laminate's thickness-averaged ply density.
        **options
            Further :class:`Link` parameters (elements, joint_stiffness, payloads, ...).
        """
        if stiffness not in STIFFNESS_MODELS:
            raise ResvibError(
                f"stiffness = {stiffness!r}: must be one of {', '.join(STIFFNESS_MODELS)}"
            )
        rho = laminate.density if density is None else density
        if not rho > 0:
            raise ResvibError("density: give it, or ply densities > 0 in the laminate")
        return cls(length=length, width=width, thickness=laminate.thickness, density=rho,
                   youngs_modulus=laminate.effective_modulus(stiffness), laminate=laminate,
                   stiffness_model=stiffness, **options)

    def with_parameter(self, parameter: str, value: float) -> Link:
        """A copy with one scalar parameter replaced (e.g. ``youngs_modulus``).

        Setting ``youngs_modulus`` marks the stiffness model ``"calibrated"``.
        """
        if parameter not in _SCALAR_PARAMETERS:
            raise ResvibError(
                f"parameter = {parameter!r}: must be one of {', '.join(_SCALAR_PARAMETERS)}"
            )
        changes: dict[str, Any] = {parameter: value}
        if parameter == "youngs_modulus":
            changes["stiffness_model"] = "calibrated"
        return dataclasses.replace(self, **changes)

    # ------------------------------------------------------------------ geometry
    @property
    def area(self) -> float:
        """A = b h, m^2."""
        return self.width * self.thickness

    @property
    def second_moment(self) -> float:
        """I = b h^3/12 (bending in the motion plane), m^4."""
        return self.width * self.thickness**3 / 12.0

    @property
    def section(self) -> Section:
        """The element :class:`~resvib.systems.frame.Section`."""
        return Section(self.youngs_modulus, self.density, self.area, self.second_moment)

    def _lumps(self) -> list[Payload]:
        lumps = list(self.payloads)
        if self.sensor_mass > 0:
            lumps.append(Payload(self.sensor_position, self.sensor_mass, 0.0))
        return lumps

    def node_positions(self) -> np.ndarray:
        """Radius of every link node from the root, m (divisions plus payloads and sensor)."""
        stations = [p.position for p in self.payloads] + [self.sensor_position]
        return member_stations(self.length, self.elements, stations)

    def total_mass(self) -> float:
        """rho A L plus the payloads and the sensor, kg."""
        return self.density * self.area * self.length + sum(p.mass for p in self._lumps())

    def rigid_inertia(self) -> float:
        """Moment of inertia of the rigid link and its payloads about O, kg m^2."""
        rod = self.density * self.area * self.length**3 / 3.0
        return rod + sum(p.mass * p.position**2 + p.rotary_inertia for p in self._lumps())

    # ------------------------------------------------------------------ building
    def frame(self) -> tuple[PlanarFrame, list[int]]:
        """The :class:`PlanarFrame` in the rotating frame and the link's nodes root to end.

        Node 0 is the motor (fixed); node 1 (the root) shares its translations and is
        joined to it by the rotational spring K_m (a rigid joint for K_m = inf).
        """
        frame = PlanarFrame(self.name)
        motor = frame.add_node(0.0, 0.0)
        root = frame.add_node(0.0, 0.0)
        xs = self.node_positions()
        nodes = [root] + [frame.add_node(float(x), 0.0) for x in xs[1:]]
        section = self.section
        for a, b in zip(nodes[:-1], nodes[1:], strict=True):
            frame.add_element(a, b, section)
        frame.fix(motor)
        frame.add_joint(motor, root, self.joint_stiffness)
        if not self.axial:
            for node in nodes:
                frame.fix(node, "x")
        for p in self._lumps():
            frame.add_mass(nodes[self._index(p.position)], p.mass, p.rotary_inertia)
        if self.gravity:  # consistent loads of g (per m/s^2) on the rod and the masses
            rho_a = self.density * self.area
            components = [("gravity_transverse", 0.0, rho_a, "y")]
            if self.axial:
                components.append(("gravity_axial", rho_a, 0.0, "x"))
            for name, qx, qy, dof in components:
                frame.add_distributed_input(name, range(len(nodes) - 1), qx=qx, qy=qy)
                for p in self._lumps():
                    frame.add_force(name, nodes[self._index(p.position)], dof, p.mass)
        frame.add_output("root_rz", root, "rz")
        frame.add_output("tip_y", nodes[-1], "y")
        frame.add_output("sensor", nodes[self._index(self.sensor_position)], "y")
        frame.set_rayleigh(*self.rayleigh)
        return frame, nodes

    def _index(self, position: float) -> int:
        return int(np.argmin(np.abs(self.node_positions() - position)))

    def _parts(self) -> dict:
        """Assembled matrices and the vectors the inputs and the controller need (cached)."""
        cache = self.__dict__.get("_cache_parts")
        if cache is not None:
            return cache
        frame, nodes = self.frame()
        parts = frame.assemble()
        names = parts.coordinate_names
        n = len(names)
        radius = np.zeros(n)
        rigid = np.zeros(n)
        axial = np.zeros(n)
        transverse = np.zeros(n)
        average = np.zeros(n)
        for i, name in enumerate(names):
            node_text, dof = name[1:].split("_")
            x = frame.nodes[int(node_text)][0]
            radius[i] = x
            if dof == "y":
                rigid[i] = x
                transverse[i] = 1.0
                average[i] = 1.0 / len(nodes)
            elif dof == "rz":
                rigid[i] = 1.0
            else:
                axial[i] = 1.0
        mass = parts.M.toarray()
        cache = {
            "M": mass, "C": parts.C.toarray(), "K": parts.K.toarray(),
            "names": names, "outputs": parts.output_matrix.toarray(),
            "output_names": parts.output_names, "rigid": rigid, "radius": radius,
            "axial": axial, "transverse": transverse, "average": average,
            "B0": parts.B0.toarray(), "input_names": parts.input_names,
        }
        object.__setattr__(self, "_cache_parts", cache)
        return cache

    @property
    def input_names(self) -> tuple[str, ...]:
        """``theta`` (rad), then ``omega_squared`` (with axial DOFs) and the gravity inputs."""
        names = ["theta"]
        if self.axial:
            names.append("omega_squared")
        if self.gravity:
            names += ["gravity_transverse"] + (["gravity_axial"] if self.axial else [])
        return tuple(names)

    def linear_model(self) -> LinearModel:
        """The link as a :class:`LinearModel` in the rotating frame (see the module notes).

        Returns
        -------
        LinearModel
            Inputs: ``theta`` through B2 = -M r (N m per rad/s^2 ...), ``omega_squared``
            through B0 (the axial centripetal load M x per unit theta'^2), the gravity
            components through B0 (the consistent load of rho A g on every element and
            m_p g at the masses, per m/s^2). Outputs ``root_rz``, ``tip_y``, ``sensor``.
        """
        parts = self._parts()
        mass = parts["M"]
        names = self.input_names
        n = mass.shape[0]
        b0 = np.zeros((n, len(names)))
        b2 = np.zeros((n, len(names)))
        b2[:, 0] = -mass @ parts["rigid"]
        for j, name in enumerate(names):
            if name == "omega_squared":  # -rho A x (-theta'^2) along +x: outward
                b0[:, j] = mass @ (parts["radius"] * parts["axial"])
            elif name.startswith("gravity_"):
                b0[:, j] = parts["B0"][:, parts["input_names"].index(name)]
        return LinearModel(
            mass, parts["C"], parts["K"], B0=b0, B2=b2, input_names=names,
            output_matrix=parts["outputs"], output_names=parts["output_names"],
            coordinate_names=parts["names"], name=self.name,
        )

    def rigid_rotation(self) -> np.ndarray:
        """r: the model coordinates of a unit rigid rotation (y = x, rz = 1), m/rad, rad/rad."""
        return self._parts()["rigid"].copy()

    def average_weights(self) -> np.ndarray:
        """Weights of the average transverse displacement of all link nodes (root included)."""
        return self._parts()["average"].copy()

    @property
    def mean_radius(self) -> float:
        """x-bar = w^T r, the mean radius of the link nodes, m."""
        return float(self.average_weights() @ self.rigid_rotation())

    # ------------------------------------------------------------------ modal
    def natural_frequencies(self, count: int = 3) -> np.ndarray:
        """The ``count`` lowest in-plane (transverse) natural frequencies, Hz (eq. 2.65).

        Axial modes are left out (they decouple from bending and lie in the kHz range).
        """
        if isinstance(count, bool) or not isinstance(count, (int, np.integer)) or count < 1:
            raise ResvibError(f"count = {count!r}: must be a whole number >= 1")
        model = self.modal_model(max(int(count), 20))
        if count > model.n_dof:
            raise ResvibError(f"count = {count}: the link has {model.n_dof} bending modes")
        return np.sqrt(np.diag(model.K)[:count]) / (2 * np.pi)

    def modes(self, count: int | None = None):
        """Modal table of the in-plane bending model (axial DOFs left out), see LinearModel.modes.

        For ``resvib modes``: the axial modes of the full model lie in the kHz range and
        decouple; this lists the bending modes in ascending order with their damping.
        """
        return self.bending_only().linear_model().modes(count)

    def timing_frequency(self) -> float:
        """f1 (Hz), the undamped first natural frequency the thesis times motions with."""
        return float(self.natural_frequencies(1)[0])

    def modal_model(self, count: int = 20) -> LinearModel:
        """The link projected on its ``count`` lowest (bending) modes.

        The modes are mass-normalised, so M = I and K = diag(omega_j^2); Rayleigh damping
        stays diagonal, C = diag(2 zeta_j omega_j). Inputs and outputs are those of
        :meth:`linear_model` projected (B = Phi^T B, outputs Phi); axial DOFs (which
        decouple) and their inputs are left out. The residual RMS of the sensor converges
        fast: 3 modes agree with 20 to about 1e-6 for the thesis' steel link. Coordinates
        ``mode1`` ...; used by :func:`move_cases` and :mod:`resvib.link_control`.
        """
        return self.modal_basis(count)[0]

    def modal_basis(self, count: int = 20) -> tuple[LinearModel, np.ndarray]:
        """(:meth:`modal_model`, mode shapes Phi) with q = Phi eta in the bending coordinates.

        ``Phi`` has one column per kept mode over the coordinates of the bending-only
        model (``axial=False``); ``average_weights`` of that model times Phi gives the
        controller's sensor in modal coordinates.
        """
        if isinstance(count, bool) or not isinstance(count, (int, np.integer)) or count < 1:
            raise ResvibError(f"count = {count!r}: must be a whole number >= 1")
        cache = self.__dict__.setdefault("_cache_modal", {})
        if int(count) in cache:
            return cache[int(count)]
        link = self.bending_only()
        full = link.linear_model()
        count = min(int(count), full.n_dof)
        if count < full.n_dof - 1:
            # shift-invert about 0: accurate for the lowest modes even when a stiff joint
            # or fine elements put omega^2 over many decades (dense eigh is not)
            modes = full.modes(count)
            omega2 = (2 * np.pi * modes.natural_frequencies_hz) ** 2
            shapes = modes.mode_shapes
        else:
            omega2, shapes = scipy.linalg.eigh(full.K, full.M)
            omega2, shapes = omega2[:count], shapes[:, :count]
        damping = np.diag(np.diag(shapes.T @ full.C @ shapes))  # Rayleigh: diagonal
        model = LinearModel(
            np.eye(count), damping, np.diag(omega2), B0=shapes.T @ full.B0,
            B2=shapes.T @ full.B2, input_names=full.input_names,
            output_matrix=full.output_matrix @ shapes, output_names=full.output_names,
            coordinate_names=tuple(f"mode{j + 1}" for j in range(count)),
            name=f"{self.name} ({count} modes)",
        )
        cache[count] = (model, shapes)
        return model, shapes

    def bending_only(self) -> Link:
        """This link without axial DOFs (and without gravity): the in-plane bending model."""
        if not self.axial and not self.gravity:
            return self
        cached = self.__dict__.get("_cache_bending")
        if cached is None:
            cached = dataclasses.replace(self, axial=False, gravity=False)
            object.__setattr__(self, "_cache_bending", cached)
        return cached

    def out_of_plane_frequencies(self, count: int = 1) -> np.ndarray:
        """Bending frequencies out of the motion plane (about the strong axis), Hz.

        The thesis' FE (and this model) are planar; its experiments and ANSYS shell model
        also show the out-of-plane mode (Table 2.11 row 2, Table 3.2 row 2). This is a
        clamped Euler-Bernoulli estimate: I = h b^3/12, the joint rigid out of the plane
        (K_m is a torsional spring about z only), the payloads and sensor as masses, and
        for a laminate the membrane modulus :func:`membrane_modulus` (the laminate bends in
        its own plane); for a calibrated laminate link it is scaled by the calibration
        factor E / E_narrow.
        """
        from .beam import Beam, BeamMass

        modulus = self.youngs_modulus
        if self.laminate is not None:
            modulus = membrane_modulus(self.laminate)
            if self.stiffness_model == "calibrated":
                modulus *= self.youngs_modulus / self.laminate.effective_modulus("narrow")
        beam = Beam(modulus, self.density, self.length, self.thickness, self.width,
                    self.elements,
                    masses=tuple(BeamMass(p.position, p.mass) for p in self._lumps()))
        return beam.bending_frequencies(count)

    def centrifugal_frequency_shift(self, omega: float) -> float:
        """Relative change of f1 at a constant joint speed ``omega`` (rad/s), neglected.

        Rayleigh quotient with the first mode shape phi: the axial tension
        T(x) = omega^2 (int_x^L rho A s ds + sum m_p x_p [x_p > x]) stiffens by
        int T phi'^2 dx, and the rotating frame softens the transverse coordinate by
        omega^2 (phi^T M_y phi). Returns (f(omega) - f(0))/f(0), dimensionless.
        """
        omega = check_finite("omega", omega)
        link = self.bending_only()
        model = link.linear_model()
        omega2, shapes = scipy.linalg.eigh(model.K, model.M)
        phi = shapes[:, 0]
        parts = link._parts()
        xs = link.node_positions()
        names = parts["names"]
        y = np.zeros(xs.size)
        slope = np.zeros(xs.size)
        for i, name in enumerate(names):
            node_text, dof = name[1:].split("_")
            k = int(node_text) - 1  # link nodes start at frame node 1
            (y if dof == "y" else slope)[k] = phi[i]
        lumps = self._lumps()
        mids = 0.5 * (xs[:-1] + xs[1:])
        rho_a = self.density * self.area
        tension = rho_a * (self.length**2 - mids**2) / 2 + np.array(
            [sum(p.mass * p.position for p in lumps if p.position > x) for x in mids])
        dphi = np.diff(y) / np.diff(xs)  # mean slope on each element
        stiffening = float(np.sum(tension * dphi**2 * np.diff(xs)))
        transverse = parts["transverse"]
        softening = float(phi @ (model.M @ (phi * transverse)))
        ratio = 1.0 + omega**2 * (stiffening - softening) / omega2[0]
        return float(math.sqrt(ratio) - 1.0)

    # ------------------------------------------------------------------ inputs
    def inputs(self, profile, start_angle: float = 0.0) -> dict[str, object]:
        """The input signals of a move by ``profile`` (the joint angle, rad).

        Parameters
        ----------
        profile : motion profile
            theta(t) relative to the start, rad (e.g. from :func:`move`).
        start_angle : float
            theta_s, rad: matters only with gravity.

        Returns
        -------
        dict
            ``theta``; ``omega_squared`` = theta'^2 (a PiecewisePolynomial) with axial DOFs;
            the gravity components -g cos, -g sin of the absolute angle with gravity.
        """
        signals: dict[str, object] = {"theta": profile}
        if self.axial:
            signals["omega_squared"] = _squared_velocity(profile)
        if self.gravity:
            signals["gravity_transverse"] = AngleSignal(profile, start_angle, "transverse")
            if self.axial:
                signals["gravity_axial"] = AngleSignal(profile, start_angle, "axial")
        return signals


_SCALAR_PARAMETERS = ("youngs_modulus", "density", "length", "width", "thickness",
                      "joint_stiffness", "sensor_mass", "sensor_position")


def _squared_velocity(profile) -> PiecewisePolynomial:
    """theta'^2 of a piecewise-polynomial profile, as a PiecewisePolynomial."""
    pp = profile.as_piecewise() if hasattr(profile, "as_piecewise") else None
    if pp is None:
        raise ResvibError("omega_squared: needs a piecewise-polynomial profile")
    velocity = pp.derivative(1)
    coefficients = np.array([np.convolve(c, c)
                             for c in velocity.coefficients])
    return PiecewisePolynomial(velocity.breaks, coefficients, before=0.0)


class AngleSignal:
    """A gravity component in the link frame along a move: -g cos or -g sin of the angle.

    The absolute angle is phi(t) = theta_s + theta(t) from the horizontal; gravity -g Y
    has the components g_transverse = -g cos(phi) and g_axial = -g sin(phi), m/s^2.
    Offers position/velocity/acceleration (chain rule) for the time-stepping integrators;
    not piecewise polynomial (``as_piecewise`` returns None).
    """

    def __init__(self, profile, start_angle: float, component: str, g: float = _G) -> None:
        self.profile = profile
        self.start = check_finite("start_angle", start_angle)
        if component not in ("transverse", "axial"):
            raise ResvibError(f"component = {component!r}: must be 'transverse' or 'axial'")
        self.component = component
        self.g = check_finite("g", g)
        self.breaks = np.asarray(getattr(profile, "breaks", []), dtype=float)

    def _f(self, phi, order: int):
        # derivatives of -g cos(phi) (transverse) or -g sin(phi) (axial) with respect to phi
        cos_like = self.component == "transverse"
        table = ([-np.cos, np.sin, np.cos] if cos_like else [-np.sin, lambda p: -np.cos(p),
                                                               np.sin])
        return self.g * table[order](phi)

    def position(self, t):
        """The gravity component at times t (s), m/s^2."""
        return self._f(self.start + np.asarray(self.profile.position(t)), 0)

    def velocity(self, t):
        """Its time derivative, m/s^3."""
        phi = self.start + np.asarray(self.profile.position(t))
        return self._f(phi, 1) * np.asarray(self.profile.velocity(t))

    def acceleration(self, t):
        """Its second time derivative, m/s^4."""
        phi = self.start + np.asarray(self.profile.position(t))
        w = np.asarray(self.profile.velocity(t))
        a = np.asarray(self.profile.acceleration(t))
        return self._f(phi, 2) * w**2 + self._f(phi, 1) * a

    def as_piecewise(self) -> None:
        """None: not a polynomial."""
        return None


# ====================================================================== signals
def sensor_acceleration(link: Link, response, profile) -> np.ndarray:
    """Absolute sensor signal a_R = x_s theta'' + v_s'' along a response (m/s^2).

    Parameters
    ----------
    link : Link
    response : Response
        Of ``link.linear_model()`` or ``link.modal_model()`` (output ``sensor``).
    profile : motion profile
        The joint angle theta(t), rad.
    """
    elastic = response.output_acceleration("sensor")
    return elastic + link.sensor_position * np.asarray(profile.acceleration(response.time))


def residual_rms(model: LinearModel, batch, window: float,
                 output: str = "sensor") -> tuple[np.ndarray, np.ndarray]:
    """Window RMS of an output's displacement and acceleration after every move of a batch.

    :meth:`resvib.solvers.modal.ModalSolver.residual_rms` (continuous-time RMS over
    [t_m, t_m + window] of y - y_rest and of y'') for the named output, driven through
    the model's first input (``theta``); best on a :meth:`Link.modal_model`.

    Returns
    -------
    (rms_displacement, rms_acceleration) : ndarrays, shape (B,)
        m and m/s^2 for the sensor.
    """
    from ..solvers.modal import ModalSolver

    solver = ModalSolver(model, model.input_names[0])
    return solver.residual_rms(batch, window, model.output_matrix[model.output_index(output)])


# ====================================================================== moves
def timing_half_periods(link: Link, timing_frequency: float | None = None,
                        count: int = 3) -> np.ndarray:
    """Half periods t_jh = 1/(2 f_j) for the thesis notation, s.

    ``timing_frequency`` (Hz) replaces f1 (the thesis timed the composite simulations with
    the experimental f1, DESIGN.md section 5); the higher ones are the link's own.
    """
    frequencies = np.array(link.natural_frequencies(count), dtype=float)
    if timing_frequency is not None:
        frequencies[0] = check_positive("timing_frequency", timing_frequency)
    return 0.5 / frequencies


@dataclass(frozen=True)
class LinkMove:
    """One move of a link and its residual vibration at the sensor.

    Attributes
    ----------
    notation : str
        The thesis notation of the profile.
    angle : float
        theta_m, rad.
    profile : TrapezoidalProfile
        The joint-angle profile (rad, s).
    timing_frequency : float
        f (Hz) whose half period t_1h timed the profile.
    rms_displacement, rms_acceleration : float
        Window RMS over [t_m, t_m + t_res] of the sensor's transverse deflection (m) and
        of the sensor signal (m/s^2).
    t_res : float
        Window, s.
    """

    notation: str
    angle: float
    profile: TrapezoidalProfile
    timing_frequency: float
    rms_displacement: float
    rms_acceleration: float
    t_res: float

    @property
    def omega_max(self) -> float:
        """Peak joint speed, rad/s (eq. 3.1)."""
        return float(self.profile.v_max)

    def to_dict(self) -> dict:
        """The ``resvib move --json`` schema for a link (the chain's keys plus omega_max)."""
        p = self.profile
        return {
            "t_acc": p.t_acc, "t_con": p.t_con, "t_dec": p.t_dec, "t_move": p.t_move,
            "v_max": p.v_max, "omega_max": self.omega_max,
            "angle_deg": math.degrees(self.angle), "timing_frequency_hz":
            self.timing_frequency, "t_1h": 0.5 / self.timing_frequency,
            "rms_displacement": self.rms_displacement,
            "rms_acceleration": self.rms_acceleration, "t_res": self.t_res,
        }


def _profiles(link: Link, angle_deg: float, notations: Sequence[str],
              timing_frequency: float | None) -> tuple[list[TrapezoidalProfile], np.ndarray]:
    halves = timing_half_periods(link, timing_frequency)
    angle = math.radians(check_finite("angle", angle_deg))
    return [profile_from_notation(text, angle, halves) for text in notations], halves


def move_cases(link: Link, angle_deg: float, notations: Sequence[str],
               timing_frequency: float | None = None, t_res: float = 4.0,
               modes: int = 20) -> list[LinkMove]:
    """Residual RMS of many moves at once (batched modal closed form, no time stepping).

    Parameters
    ----------
    link : Link
    angle_deg : float
        theta_m, degrees (converted here, once).
    notations : sequence of str
        Thesis notations ``[t_acc, t_con, t_dec, t_m]`` (``*``, seconds, ``k t1h``).
    timing_frequency : float, optional
        f1 for ``t1h`` (Hz); default the link's own first frequency.
    t_res : float
        Residual window, s.
    modes : int
        Modes of :meth:`Link.modal_model`.

    Returns
    -------
    list of LinkMove
    """

    t_res = check_positive("t_res", t_res)
    profiles, halves = _profiles(link, angle_deg, notations, timing_frequency)
    model = link.modal_model(modes)
    batch = trapezoidal_batch([p.distance for p in profiles], [p.t_acc for p in profiles],
                              [p.t_con for p in profiles], [p.t_dec for p in profiles])
    rms_d, rms_a = residual_rms(model, batch, t_res)
    return [LinkMove(text, p.distance, p, 0.5 / halves[0], float(d), float(a), t_res)
            for text, p, d, a in zip(notations, profiles, rms_d, rms_a, strict=True)]


def move(link: Link, angle_deg: float, notation: str, timing_frequency: float | None = None,
         t_res: float = 4.0, modes: int = 20) -> LinkMove:
    """One move of ``angle_deg`` degrees by the thesis notation, and its residual RMS.

    See :func:`move_cases`; for a time history simulate ``link.linear_model()`` (or the
    faster ``link.modal_model()``) with ``link.inputs(result.profile)``.

    Examples
    --------
    >>> link = Link(0.4, 0.02, 0.002, 1780, 22.75e9, elements=40, joint_stiffness=16000,
    ...             sensor_position=0.32, sensor_mass=0.054, rayleigh=(0, 4e-4))
    >>> result = move(link, 90, "[*,2t1h,t1h,2]", timing_frequency=3.2386)
    >>> round(result.omega_max, 4)
    1.3607
    """
    return move_cases(link, angle_deg, [notation], timing_frequency, t_res, modes)[0]


def move_response(link: Link, result: LinkMove, dt: float = 1e-3, modes: int = 20):
    """Time history of a move: the exact response of the modal model on a dt grid.

    Parameters
    ----------
    link : Link
    result : LinkMove
        From :func:`move`.
    dt : float
        Output step, s; the run covers [0, t_m + t_res].
    modes : int
        Bending modes kept.

    Returns
    -------
    (Response, ndarray)
        The response of :meth:`Link.modal_model` (outputs ``root_rz``, ``tip_y``,
        ``sensor``) and the absolute sensor signal x_s theta'' + v_s'' (m/s^2).
    """
    from ..solvers import simulate

    dt = check_positive("dt", dt)
    model = link.modal_model(modes)
    t_end = dt * math.ceil((result.profile.t_move + result.t_res) / dt - 1e-9)
    response = simulate(model, {"theta": result.profile}, t_end, dt)
    return response, sensor_acceleration(link, response, result.profile)


def sweep_link(link: Link, angle_deg: float, notation: str, parameter: str, values,
               timing_frequency: float | None = None, t_res: float = 4.0, modes: int = 20):
    """Residual RMS versus one profile time (a response spectrum such as Figure 3.6).

    The link counterpart of :func:`resvib.design.sweep`: ``notation`` has ``T`` for the
    varied time (e.g. ``"[*,0,T,2]"``), ``values`` its values in s; one batched closed-form
    solve on :meth:`Link.modal_model`.

    Returns
    -------
    resvib.design.SweepResult
        ``rms_displacement`` is the sensor deflection (m), ``rms_acceleration`` the sensor
        signal (m/s^2), ``v_max`` the peak joint speed (rad/s).
    """
    from ..design import SweepResult, profile_arrays

    values = np.atleast_1d(np.asarray(values, dtype=float))
    angle = math.radians(check_finite("angle", angle_deg))
    times = profile_arrays(notation, parameter, values,
                           timing_half_periods(link, timing_frequency))
    batch = trapezoidal_batch(angle, times["t_acc"], times["t_con"], times["t_dec"])
    rms_d, rms_a = residual_rms(link.modal_model(modes), batch, check_positive("t_res", t_res))
    v_max = angle / (times["t_move"] - 0.5 * times["t_acc"] - 0.5 * times["t_dec"])
    return SweepResult(parameter, values, times, v_max, rms_d, rms_a)


def laminate_summary(laminate: Laminate) -> dict:
    """The ``resvib laminate --json`` schema: A, B, D and the beam stiffnesses (SI).

    Keys: ``thickness`` (m), ``density`` (kg/m^3), ``A`` (N/m), ``B`` (N), ``D`` (N m) as
    3x3 lists, ``EI_per_width`` {narrow, plate} (N m), ``effective_modulus`` {narrow,
    plate, membrane} (Pa), ``plies`` (angle in degrees and thickness in m, bottom to top).
    """
    a, b, d = laminate.abd()
    return {
        "thickness": laminate.thickness, "density": laminate.density,
        "A": a.tolist(), "B": b.tolist(), "D": d.tolist(),
        "EI_per_width": {m: laminate.bending_stiffness_per_width(m) for m in STIFFNESS_MODELS},
        "effective_modulus": {**{m: laminate.effective_modulus(m) for m in STIFFNESS_MODELS},
                              "membrane": membrane_modulus(laminate)},
        "plies": [{"angle": p.angle, "thickness": p.thickness} for p in laminate.plies],
    }


# ====================================================================== calibration
def calibrate_parameter(system, parameter: str, frequency_hz: float, mode: int = 1):
    """Calibrate one scalar parameter of a system so that mode ``mode`` has ``frequency_hz``.

    Works for any frozen-dataclass system with a ``linear_model()`` (a :class:`Link`, a
    :class:`~resvib.systems.beam.Beam`, ...): the parameter is replaced by
    :func:`dataclasses.replace` (or :meth:`Link.with_parameter`) and found by
    :func:`resvib.design.calibrate`. For a link only the in-plane bending modes count.

    Parameters
    ----------
    system : dataclass with linear_model()
    parameter : str
        Name of a numeric field, e.g. ``youngs_modulus``, ``joint_stiffness``.
    frequency_hz : float
        Measured frequency of ``mode``, Hz.
    mode : int
        1-based mode number.

    Returns
    -------
    (system, Calibration)
        The calibrated system and the calibration record.
    """
    from ..design import calibrate

    if not dataclasses.is_dataclass(system) or not hasattr(system, "linear_model"):
        raise ResvibError(f"system = {type(system).__name__}: must be a dataclass system "
                          "with linear_model() (a Link or a Beam)")
    fields = {f.name for f in dataclasses.fields(system)}
    if parameter not in fields:
        raise ResvibError(f"parameter = {parameter!r}: not a parameter of "
                          f"{type(system).__name__} ({', '.join(sorted(fields))})")
    initial = getattr(system, parameter)
    if isinstance(initial, bool) or not isinstance(initial, (int, float)) or not (
            math.isfinite(initial) and initial > 0):
        raise ResvibError(f"parameter = {parameter!r}: is {initial!r}, not a positive number")

    def build(value: float) -> LinearModel:
        if isinstance(system, Link):
            trial = system.with_parameter(parameter, value) if parameter in \
                _SCALAR_PARAMETERS else dataclasses.replace(system, **{parameter: value})
            model = trial.bending_only().linear_model()
        else:
            model = dataclasses.replace(system, **{parameter: value}).linear_model()
        # the undamped frequencies are wanted: drop C (and the inputs) for a cheap modes()
        return LinearModel(model.M, np.zeros_like(model.M), model.K)

    result = calibrate(build, float(initial), frequency_hz, mode)
    if isinstance(system, Link) and parameter in _SCALAR_PARAMETERS:
        return system.with_parameter(parameter, result.value), result
    return dataclasses.replace(system, **{parameter: result.value}), result


# ====================================================================== model files
#: keys of the [link] table
LINK_KEYS = {
    "name", "length", "width", "thickness", "density", "youngs_modulus", "elements",
    "joint_stiffness", "payloads", "sensor", "rayleigh", "damping", "axial", "gravity",
    "laminate", "calibrate_frequency",
}
#: keys of a [laminate] table (and of [link.laminate])
LAMINATE_KEYS = {"angles", "ply", "plies", "stiffness"}
#: keys of a ply table
PLY_KEYS = {"E1", "E2", "nu12", "G12", "thickness", "angle", "density"}


def _keys(table: Mapping, allowed: set[str], where: str, source: str) -> None:
    if not isinstance(table, Mapping):
        raise ResvibError(f"{source}: [{where}] must be a table, got {table!r}")
    for key in table:
        if key not in allowed:
            raise ResvibError(f"{source}: unknown key {key!r} in [{where}] "
                              f"(allowed: {', '.join(sorted(allowed))})")


def _ply(table: Mapping, where: str, source: str, angle: float | None = None) -> Ply:
    _keys(table, PLY_KEYS, where, source)
    for key in ("E1", "E2", "nu12", "G12", "thickness"):
        if key not in table:
            raise ResvibError(f"{source}: [{where}] is missing the key {key!r}")
    values = dict(table)
    if angle is not None:
        if "angle" in values:
            raise ResvibError(f"{source}: [{where}] give the angles either in 'angles' or "
                              "per ply, not both")
        values["angle"] = angle
    try:
        return Ply(**values)
    except ResvibError as exc:
        raise ResvibError(f"{source}: [{where}] {exc}") from None


def laminate_from_table(table: Mapping, source: str = "<string>") -> Laminate:
    """Build a :class:`~resvib.laminate.Laminate` from a ``[laminate]`` table.

    Either identical plies at given angles (degrees, bottom to top)::

        [laminate]
        angles = [0, 90, 0, 90, 90, 0, 90, 0]
        stiffness = "narrow"        # optional, used by [link.laminate]: narrow | plate
        [laminate.ply]
        E1 = 23.8e9                 # Pa
        E2 = 22.9e9                 # Pa
        nu12 = 0.16
        G12 = 3.4e9                 # Pa
        thickness = 0.25e-3         # m, per ply
        density = 1780              # kg/m^3 (optional)

    or every ply given, ``[[laminate.plies]]`` with the same keys plus ``angle``.

    Parameters
    ----------
    table : mapping
        The parsed table.
    source : str
        File name for error messages.
    """
    _keys(table, LAMINATE_KEYS, "laminate", source)
    if ("ply" in table) == ("plies" in table):
        raise ResvibError(f"{source}: [laminate] needs either [laminate.ply] with 'angles' "
                          "or [[laminate.plies]]")
    if "stiffness" in table and table["stiffness"] not in STIFFNESS_MODELS:
        raise ResvibError(f"{source}: [laminate] stiffness = {table['stiffness']!r}: must be "
                          f"one of {', '.join(STIFFNESS_MODELS)}")
    if "ply" in table:
        angles = table.get("angles")
        if not isinstance(angles, list) or not angles:
            raise ResvibError(f"{source}: [laminate] 'angles' must be a non-empty list of "
                              "degrees")
        plies = tuple(_ply(table["ply"], "laminate.ply", source, check_finite("angle", a))
                      for a in angles)
    else:
        if "angles" in table:
            raise ResvibError(f"{source}: [laminate] 'angles' goes with [laminate.ply], "
                              "not with [[laminate.plies]]")
        items = table["plies"]
        if not isinstance(items, list) or not items:
            raise ResvibError(f"{source}: 'laminate.plies' must be an array of tables")
        plies = tuple(_ply(p, f"laminate.plies #{i + 1}", source) for i, p in enumerate(items))
    return Laminate(plies)


def laminate_from_document(data: Mapping, source: str = "<string>") -> Laminate:
    """The laminate of a parsed TOML document: a top-level ``[laminate]`` or ``[link.laminate]``.

    For ``resvib laminate FILE``: a plies file, or a link model file cut from a laminate.
    """
    if "laminate" in data:
        return laminate_from_table(data["laminate"], source)
    link = data.get("link")
    if isinstance(link, Mapping) and "laminate" in link:
        return laminate_from_table(link["laminate"], f"{source}: [link.laminate]")
    raise ResvibError(f"{source}: has no [laminate] table (nor [link.laminate])")


def link_from_table(table: Mapping, source: str = "<string>") -> Link:
    """Build a :class:`Link` from a ``[link]`` table.

    ::

        [link]
        name = "thesis steel link"
        length = 0.5            # m, joint axis to the free end
        width = 0.02            # m, out of the motion plane
        thickness = 0.0032      # m, in the motion plane (omit with a laminate)
        density = 7800          # kg/m^3 (optional with a laminate: the ply density)
        youngs_modulus = 200e9  # Pa (or a [link.laminate] table instead)
        elements = 100
        joint_stiffness = 16000 # N m/rad (K_m); "inf" or omitted: a clamped root
        rayleigh = [0.0, 3.8e-4]    # C = a M + b K, a (1/s), b (s); or [link.damping]
        axial = true            # optional: keep the axial DOFs (default true)
        gravity = false         # optional: vertical motion plane
        calibrate_frequency = 3.2386  # optional: fit youngs_modulus to this f1 (Hz)

        [link.sensor]           # the accelerometer (optional: the free end, massless)
        position = 0.430        # m from O
        mass = 0.054            # kg

        [[link.payloads]]       # optional, repeatable
        position = 0.485        # m from O
        mass = 0.62             # kg
        rotary_inertia = 0.0    # kg m^2 (optional)

        [link.laminate]         # optional instead of youngs_modulus: see laminate_from_table
        angles = [45, -45, 45, -45, -45, 45, -45, 45]
        stiffness = "narrow"    # narrow (b/d11) or plate (D11 b)
        [link.laminate.ply]
        E1 = 23.8e9
        ...

    Parameters
    ----------
    table : mapping
        The parsed ``[link]`` table.
    source : str
        File name for error messages.
    """
    _keys(table, LINK_KEYS, "link", source)
    for key in ("length", "width", "elements"):
        if key not in table:
            raise ResvibError(f"{source}: [link] is missing the key {key!r}")
    has_laminate = "laminate" in table
    if has_laminate == ("youngs_modulus" in table):
        raise ResvibError(f"{source}: [link] needs exactly one of youngs_modulus and "
                          "[link.laminate]")
    try:
        payloads = table.get("payloads", [])
        if not isinstance(payloads, list) or not all(isinstance(p, dict) for p in payloads):
            raise ResvibError("'link.payloads' must be an array of tables [[link.payloads]]")
        for i, p in enumerate(payloads):
            _keys(p, {"position", "mass", "rotary_inertia"}, f"link.payloads #{i + 1}", source)
        sensor = table.get("sensor", {})
        _keys(sensor, {"position", "mass"}, "link.sensor", source)
        rayleigh = table.get("rayleigh", (0.0, 0.0))
        if "damping" in table:
            if "rayleigh" in table:
                raise ResvibError("give either rayleigh or [link.damping], not both")
            damping = table["damping"]
            _keys(damping, {"ratios", "frequencies"}, "link.damping", source)
            rayleigh = rayleigh_coefficients(damping.get("ratios", ()),
                                             damping.get("frequencies", ()))
        if not isinstance(rayleigh, (list, tuple)):
            raise ResvibError(f"rayleigh = {rayleigh!r}: must be [a, b]")
        stiffness = table.get("joint_stiffness", math.inf)
        if isinstance(stiffness, str):
            if stiffness.strip().lower() not in ("inf", "infinity", "rigid"):
                raise ResvibError(f"joint_stiffness = {stiffness!r}: must be a number or 'inf'")
            stiffness = math.inf
        options = dict(
            elements=table["elements"], joint_stiffness=stiffness,
            payloads=tuple(payloads), sensor_position=sensor.get("position"),
            sensor_mass=sensor.get("mass", 0.0), rayleigh=tuple(rayleigh),
            axial=table.get("axial", True), gravity=table.get("gravity", False),
            name=str(table.get("name", Path(source).stem)),
        )
        if has_laminate:
            laminate = laminate_from_table(table["laminate"], f"{source}: [link.laminate]")
            if "thickness" in table and not math.isclose(
                    check_positive("thickness", table["thickness"]), laminate.thickness,
                    rel_tol=1e-9):
                raise ResvibError(f"thickness = {table['thickness']!r} m differs from the "
                                  f"laminate's {laminate.thickness!r} m")
            link = Link.from_laminate(laminate, table["width"], table["length"],
                                      table["laminate"].get("stiffness", "narrow"),
                                      table.get("density"), **options)
        else:
            for key in ("thickness", "density"):
                if key not in table:
                    raise ResvibError(f"is missing the key {key!r}")
            link = Link(table["length"], table["width"], table["thickness"], table["density"],
                        table["youngs_modulus"], **options)
        if "calibrate_frequency" in table:
            link, _ = calibrate_parameter(link, "youngs_modulus",
                                          check_positive("calibrate_frequency",
                                                         table["calibrate_frequency"]))
        return link
    except ResvibError as exc:
        text = str(exc)
        raise ResvibError(text if text.startswith(source) else f"{source}: [link] {text}") \
            from None
    except TypeError as exc:
        raise ResvibError(f"{source}: [link] {exc}") from None
