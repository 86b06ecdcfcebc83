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
eq. 2.63-2.64 (docs/design.md section 5: the printed equations multiply by h twice and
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

The signals of a move beyond the joint angle, theta'^2 of the centripetal load and the
gravity components, are :func:`resvib.signals.squared_velocity` and
:class:`resvib.signals.AngleSignal` (:meth:`Link.inputs` hands them out).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np
import scipy.linalg

from ..errors import (
    ResvibError,
    check_count,
    check_finite,
    check_nonnegative,
    check_positive,
    check_record,
)
from ..model import LinearModel
from ..motion import MotionSetup
from ..signals import AngleSignal, squared_velocity
from .frame import PlanarFrame
from .frame_elements import Section, check_strip, member_stations
from .laminate import STIFFNESS_MODELS, Laminate

__all__ = ["BUILTIN_LINKS", "STIFFNESS_MODELS", "Link", "Payload"]

#: built-in link models -> file in resvib/models/ (for io.BUILTIN_MODELS)
BUILTIN_LINKS = {
    "thesis-steel-link": "thesis_steel_link.toml",
    "composite-0-90": "composite_0_90.toml",
    "composite-45-45": "composite_45_45.toml",
}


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

    #: the scalar parameters :meth:`with_parameter` replaces
    SCALAR_PARAMETERS: ClassVar[tuple[str, ...]] = (
        "youngs_modulus", "density", "length", "width", "thickness", "joint_stiffness",
        "sensor_mass", "sensor_position")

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
        check_strip(self, ("length", "width", "thickness", "density", "youngs_modulus"))
        k = self.joint_stiffness
        try:
            k = float(k)
        except (TypeError, ValueError):
            raise ResvibError(f"joint_stiffness = {k!r}: must be a number > 0 or inf") from None
        if not (k == math.inf or (math.isfinite(k) and k > 0.0)):
            raise ResvibError(f"joint_stiffness = {self.joint_stiffness!r}: must be > 0 or inf")
        set_(self, "joint_stiffness", k)
        payloads = tuple(check_record(Payload, p, f"payloads[{i}]")
                         for i, p in enumerate(self.payloads))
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
            Further :class:`Link` parameters (elements, joint_stiffness, payloads, ...);
            an unknown one raises TypeError.

        Returns
        -------
        Link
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

        Parameters
        ----------
        parameter : str
            One of ``SCALAR_PARAMETERS``.
        value : float
            The new value, in the parameter's SI unit.

        Returns
        -------
        Link

        Raises
        ------
        ResvibError
            For a name that is not a scalar parameter.
        """
        if parameter not in self.SCALAR_PARAMETERS:
            raise ResvibError(
                f"parameter = {parameter!r}: must be one of {', '.join(self.SCALAR_PARAMETERS)}"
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
        """The element :class:`~resvib.systems.frame_elements.Section`."""
        return Section(self.youngs_modulus, self.density, self.area, self.second_moment)

    def _lumps(self) -> list[Payload]:
        lumps = list(self.payloads)
        if self.sensor_mass > 0:
            lumps.append(Payload(self.sensor_position, self.sensor_mass, 0.0))
        return lumps

    def node_positions(self) -> np.ndarray:
        """Radius of every link node from the root, m (divisions plus payloads and sensor).

        Returns
        -------
        ndarray
            m.
        """
        stations = [p.position for p in self.payloads] + [self.sensor_position]
        return member_stations(self.length, self.elements, stations)

    def total_mass(self) -> float:
        """rho A L plus the payloads and the sensor, kg.

        Returns
        -------
        float
            kg.
        """
        return self.density * self.area * self.length + sum(p.mass for p in self._lumps())

    def rigid_inertia(self) -> float:
        """Moment of inertia of the rigid link and its payloads about O, kg m^2.

        Returns
        -------
        float
            kg m^2.
        """
        rod = self.density * self.area * self.length**3 / 3.0
        return rod + sum(p.mass * p.position**2 + p.rotary_inertia for p in self._lumps())

    # ------------------------------------------------------------------ building
    def frame(self) -> tuple[PlanarFrame, list[int]]:
        """The :class:`PlanarFrame` in the rotating frame and the link's nodes root to end.

        Node 0 is the motor (fixed); node 1 (the root) shares its translations and is
        joined to it by the rotational spring K_m (a rigid joint for K_m = inf).

        Returns
        -------
        frame : PlanarFrame
        nodes : list of int
            The link's nodes, root to end.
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
        units = {"theta": "rad", "omega_squared": "rad^2/s^2"}
        return LinearModel(
            mass, parts["C"], parts["K"], B0=b0, B2=b2, input_names=names,
            output_matrix=parts["outputs"], output_names=parts["output_names"],
            coordinate_names=parts["names"], name=self.name,
            input_units=tuple(units.get(name, "m/s^2") for name in names),
        )

    def rigid_rotation(self) -> np.ndarray:
        """r: the model coordinates of a unit rigid rotation (y = x, rz = 1), m/rad, rad/rad.

        Returns
        -------
        ndarray
            m/rad for the displacements, rad/rad (dimensionless) for the rotations.
        """
        return self._parts()["rigid"].copy()

    def average_weights(self) -> np.ndarray:
        """Weights of the average transverse displacement of all link nodes (root included).

        Returns
        -------
        ndarray
            Dimensionless weights on the model coordinates.
        """
        return self._parts()["average"].copy()

    @property
    def mean_radius(self) -> float:
        """x-bar = w^T r, the mean radius of the link nodes, m."""
        return float(self.average_weights() @ self.rigid_rotation())

    # ------------------------------------------------------------------ modal
    def bending_model(self) -> LinearModel:
        """The in-plane bending model: :meth:`linear_model` without axial DOFs and gravity.

        Axial and transverse motion of the straight link decouple in the linear model,
        so this carries the same sensor signal at a third of the size (cached).

        Returns
        -------
        LinearModel
        """
        cached = self.__dict__.get("_cache_bending_model")
        if cached is None:
            cached = self.bending_only().linear_model()
            object.__setattr__(self, "_cache_bending_model", cached)
        return cached

    def natural_frequencies(self, count: int = 3) -> np.ndarray:
        """The ``count`` lowest in-plane (transverse) natural frequencies, Hz (eq. 2.65).

        Axial modes are left out (they decouple from bending and lie in the kHz range).

        Parameters
        ----------
        count : int
            Number of modes.

        Returns
        -------
        ndarray, shape (count,)
            Hz.
        """
        if isinstance(count, bool) or not isinstance(count, (int, np.integer)) or count < 1:
            raise ResvibError(f"count = {count!r}: must be a whole number >= 1")
        model = self.bending_model()
        if count > model.n_dof:
            raise ResvibError(f"count = {count}: the link has {model.n_dof} bending modes")
        wanted = min(max(int(count), 20), model.n_dof)
        return model.modes(wanted).natural_frequencies_hz[:count]

    def modes(self, count: int | None = None):
        """Modal table of the in-plane bending model (axial DOFs left out), see LinearModel.modes.

        For ``resvib modes``: the axial modes of the full model lie in the kHz range and
        decouple; this lists the bending modes in ascending order with their damping.

        Parameters
        ----------
        count : int, optional
            Number of modes; None for all.

        Returns
        -------
        ModalResult
        """
        return self.bending_model().modes(count)

    def timing_frequency(self) -> float:
        """f1 (Hz), the undamped first natural frequency the thesis times motions with.

        Returns
        -------
        float
            Hz.
        """
        return float(self.natural_frequencies(1)[0])

    def timing_half_periods(self, timing_frequency: float | None = None,
                            count: int = 3) -> np.ndarray:
        """Half periods t_jh = 1/(2 f_j) of the undamped bending modes for the notation, s.

        ``timing_frequency`` (Hz) replaces f1 (the thesis timed the composite simulations
        with the experimental f1, docs/design.md section 5); the higher ones are the link's own.

        Parameters
        ----------
        timing_frequency : float, optional
            f1 to use instead of the link's own, Hz.
        count : int
            Number of modes.

        Returns
        -------
        ndarray, shape (count,)
            s.
        """
        frequencies = np.array(self.natural_frequencies(count), dtype=float)
        if timing_frequency is not None:
            frequencies[0] = check_positive("timing_frequency", timing_frequency)
        return 0.5 / frequencies

    def motion_setup(self, timing_frequency: float | None = None, modes: int = 20):
        """How a joint-angle move drives the link (for :mod:`resvib.design`).

        The move is computed on the ``modes`` lowest bending modes (the residual RMS of the
        sensor converges fast: 3 modes agree with 20 to about 1e-6 for the thesis' steel
        link), driven by ``theta`` (rad), judged at the ``sensor`` whose absolute
        acceleration adds x_s theta'', and timed with the undamped f1 (or
        ``timing_frequency``).

        Parameters
        ----------
        timing_frequency : float, optional
            f1 for the notation's ``t1h``, Hz; default the link's own.
        modes : int
            Bending modes kept.

        Returns
        -------
        MotionSetup
        """
        model = self.bending_model()
        modal, _ = model.modal(min(check_count("modes", modes), model.n_dof))
        return MotionSetup(modal, "theta", "sensor", self.timing_half_periods(timing_frequency),
                           rotational=True, output_acceleration_gain=self.sensor_position)

    def sensor_acceleration(self, response, profile) -> np.ndarray:
        """Absolute sensor signal a_R = x_s theta'' + v_s'' along a response (m/s^2).

        Parameters
        ----------
        response : Response
            Of :meth:`linear_model` or a model projected from :meth:`bending_model`
            (output ``sensor``).
        profile : motion profile
            The joint angle theta(t), rad.

        Returns
        -------
        ndarray
            a_R on the response's times, m/s^2.
        """
        elastic = response.output_acceleration("sensor")
        return elastic + self.sensor_position * np.asarray(profile.acceleration(response.time))

    def bending_only(self) -> Link:
        """This link without axial DOFs (and without gravity): the in-plane bending model.

        Returns
        -------
        Link
        """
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

        Parameters
        ----------
        count : int
            Number of modes.

        Returns
        -------
        ndarray, shape (count,)
            Hz.
        """
        from .beam import Beam, BeamMass

        modulus = self.youngs_modulus
        if self.laminate is not None:
            modulus = self.laminate.membrane_modulus()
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
        omega^2 (phi^T M_y phi).

        Parameters
        ----------
        omega : float
            Joint speed, rad/s.

        Returns
        -------
        float
            (f(omega) - f(0))/f(0), dimensionless.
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
            signals["omega_squared"] = squared_velocity(profile)
        if self.gravity:
            signals["gravity_transverse"] = AngleSignal(profile, start_angle, "transverse")
            if self.axial:
                signals["gravity_axial"] = AngleSignal(profile, start_angle, "axial")
        return signals
