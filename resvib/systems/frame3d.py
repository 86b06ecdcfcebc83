"""Spatial Euler-Bernoulli frames with revolute motor joints (thesis chapter 4).

A :class:`Frame3D` describes a serial robot's positioning axes the way chapter 4 meshes
them (members OA1A2A3A4, BC, D1D2D5 of beam elements, revolute motor joints with a
rotational spring K_m, lumped motor masses, Rayleigh damping eq. 4.1) and turns the
description into sparse matrices and a :class:`~resvib.model.LinearModel` at a pose,
nothing else. Its rooms, one idea each:

- :mod:`~resvib.systems.frame3d_members`: sections, members, joints, the elements at a
  pose and the finite rotation;
- :mod:`~resvib.systems.frame3d_mechanism`: the joints' tree, the rigid bodies and the
  poses (:class:`~resvib.systems.frame3d_mechanism.Frame3DPoses`);
- :mod:`~resvib.systems.frame3d_assembly`: the coordinates relative to the joint frames,
  the sparse matrices and the arrays of a path solver
  (:class:`~resvib.systems.frame3d_assembly.Frame3DAssembly`, with the notes on the
  coordinates, the joints and the mesh size);
- this module: the description (nodes, members, supports, masses, joints, outputs,
  damping) and the model at a pose, with its rigid rotations.

Conventions
-----------
Every node has six DOFs in the global axes: translations ``ux, uy, uz`` (m) and small
rotations ``rx, ry, rz`` (rad, a rotation vector); members are straight runs of equal
Euler-Bernoulli elements with a local triad (x from the start node to the end node, y the
normal part of ``orientation``, z = x cross y). Joints are exact constraints with one
coordinate ``joint{j}_phi`` carrying the spring K_m (K_m = inf welds, K_m = 0 is a free
hinge); supports remove global DOFs.

The model at a pose (:meth:`Frame3D.linear_model`, cached by pose) is driven by the
commanded joint angles ``theta1 ...`` through B2 = -T^T M_full u_j, and keeps the pose's
rigid rotations r_j with it: :meth:`Frame3D.motion_setup` adds the rigid part
(r_j . c) theta_j'' to the sensor's absolute acceleration from them, so a move at a pose
assembles the frame once.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence

import numpy as np

from ..errors import (
    ResvibError,
    check_count,
    check_finite,
    check_memory,
    check_nonnegative,
    check_positive,
)
from ..model import LinearModel
from ..modes import check_rounding, shift_invert_modes
from ..motion import MotionSetup
from .frame import rayleigh_coefficients
from .frame3d_assembly import Frame3DAssembly
from .frame3d_members import DOFS3D, Joint3D, Member3D, Section3D
from .frame_elements import member_stations

# Section3D, the section a member takes (Frame3D.add_member), is importable with the frame;
# it is defined in frame3d_members.
__all__ = ["Frame3D", "Section3D"]

_KINDS = ("translation", "rotation")
_PARALLEL = 1e-6  # sine of the angle below which a direction counts as parallel
_CACHED_POSES = 8  # models kept by linear_model (one pose's sparse matrices each)


def _vector(name: str, value, unit: bool = False) -> np.ndarray:
    try:
        v = np.array([check_finite(f"{name}[{i}]", x) for i, x in enumerate(value)])
    except TypeError:
        raise ResvibError(f"{name} = {value!r}: must be three numbers") from None
    if v.shape != (3,):
        raise ResvibError(f"{name} = {value!r}: must be three numbers (x, y, z)")
    if unit:
        norm = float(np.linalg.norm(v))
        if not norm > 0.0:
            raise ResvibError(f"{name} = {value!r}: must be a non-zero vector")
        v = v / norm
    return v


class Frame3D(Frame3DAssembly):
    """A spatial frame of Euler-Bernoulli members and revolute joints, assembled sparse.

    The description and the model at a pose are defined here; the frame poses itself
    with the methods of :class:`~resvib.systems.frame3d_mechanism.Frame3DPoses`
    (``posed``, ``joint_order``, ``with_joint_stiffness``) and assembles itself with those
    of :class:`~resvib.systems.frame3d_assembly.Frame3DAssembly` (``assemble``,
    ``elements``, ``mechanism``).

    Parameters
    ----------
    name : str
        A label for reports.

    Examples
    --------
    A cantilever on a motor joint about z (K_m = 28000 N m/rad):

    >>> s = Section3D("tube", 210e9, 81e9, 7850, 1e-3, 2e-7, 2e-7, 4e-7)
    >>> frame = Frame3D()
    >>> frame.add_node("ground", (0, 0, 0)); frame.add_node("O", (0, 0, 0))
    >>> frame.add_node("tip", (0.5, 0, 0))
    >>> _ = frame.add_member("O", "tip", s, elements=10)
    >>> frame.add_support("ground")
    >>> frame.add_joint("ground", "O", (0, 0, 1), 28000.0)
    0
    >>> parts = frame.assemble()
    >>> parts.n_dof, parts.coordinate_names[:2]
    (61, ('joint0_phi', 'ntip_ux'))
    """

    def __init__(self, name: str = "frame3d") -> None:
        self.name = str(name)
        self._names: list[str] = []
        self._index: dict[str, int] = {}
        self._xyz: list[tuple[float, float, float]] = []
        self._members: list[list] = []  # [start, end, section, node indices, y axis]
        self._supports: dict[int, set[int]] = {}
        self._masses: dict[int, list] = {}  # node -> [mass, 3x3 inertia tensor]
        self._joints: list[list] = []  # [base, moving, axis, stiffness]
        self._outputs: dict[str, list[tuple[int, np.ndarray, int, int]]] = {}  # node, d, kind,
        # the node whose rotation the direction follows
        self.rayleigh: tuple[float, float] = (0.0, 0.0)
        # by pose: the model and its rigid rotations r_j; cleared on change
        self._models: dict[tuple[float, ...], tuple[LinearModel, np.ndarray]] = {}
        self._shared: dict = {}  # what no pose changes (topology, layout); shared by poses
        self._assembled = None  # the coordinates at this pose (Frame3DAssembly._current)

    def _changed(self) -> None:
        """Forget what was derived from the description (it was just changed)."""
        self._models.clear()
        self._shared = {}
        self._assembled = None

    # ------------------------------------------------------------------ description
    @property
    def nodes(self) -> dict[str, tuple[float, float, float]]:
        """Node positions (m) by name, in the order added (current pose)."""
        return dict(zip(self._names, self._xyz, strict=True))

    @property
    def members(self) -> tuple[Member3D, ...]:
        """The members in the order added."""
        return tuple(Member3D(self._names[s], self._names[e], sec,
                              tuple(self._names[i] for i in nodes), tuple(y.tolist()))
                     for s, e, sec, nodes, y in self._members)

    @property
    def joints(self) -> tuple[Joint3D, ...]:
        """The joints in the order added (joint j of the angles and coordinate names)."""
        return tuple(Joint3D(self._names[b], self._names[m], tuple(a.tolist()), k)
                     for b, m, a, k in self._joints)

    @property
    def masses(self) -> dict[str, tuple[float, np.ndarray]]:
        """Lumped (mass kg, 3x3 inertia tensor kg m^2 in global axes) by node name."""
        return {self._names[i]: (m, t.copy()) for i, (m, t) in self._masses.items()}

    @property
    def outputs(self) -> dict[str, list[tuple[str, np.ndarray, str]]]:
        """Outputs: name -> [(node, unit direction in global axes, kind)].

        The directions are dimensionless unit vectors; the outputs are in m (translation)
        or rad (rotation).
        """
        return {name: [(self._names[i], d.copy(), _KINDS[k]) for i, d, k, _ in items]
                for name, items in self._outputs.items()}

    def _node(self, node, label: str = "node") -> int:
        try:
            return self._index[str(node)]
        except KeyError:
            raise ResvibError(f"{label} = {node!r}: no such node "
                              f"(the frame has {len(self._names)} nodes)") from None

    def add_node(self, name: str, xyz: Sequence[float]) -> None:
        """Add node ``name`` at ``xyz`` = (x, y, z), m (zero pose).

        Parameters
        ----------
        name : str
            The node's name.
        xyz : (float, float, float)
            Position, m.
        """
        self._changed()
        name = str(name)
        if not name or name in self._index:
            raise ResvibError(f"node = {name!r}: names must be non-empty and unique")
        self._index[name] = len(self._names)
        self._names.append(name)
        self._xyz.append(tuple(_vector("xyz", xyz).tolist()))

    def add_member(self, start: str, end: str, section: Section3D, elements: int | None = None,
                   element_size: float | None = None, orientation: Sequence[float] | None = None,
                   stations: Iterable[float] = ()) -> list[str]:
        """A straight member from node ``start`` to node ``end`` of equal elements.

        Parameters
        ----------
        start, end : str
            Existing nodes at different positions.
        section : Section3D
        elements : int, optional
            Number of equal elements (>= 1). Give exactly one of ``elements`` and
            ``element_size``.
        element_size : float, optional
            Largest element length, m: the member gets ceil(L / size) equal elements.
        orientation : (x, y, z), optional
            Direction of the local y axis (its part normal to the member is used);
            default global z, or global x for a member parallel to z.
        stations : iterable of float
            Distances from ``start`` (m) where a node is placed as well (masses, sensors).

        Returns
        -------
        list of str
            The member's nodes start to end; interior nodes are named ``"{start}-{end}#k"``.
        """
        self._changed()
        a, b = self._node(start, "start"), self._node(end, "end")
        if not isinstance(section, Section3D):
            raise ResvibError(f"section = {section!r}: must be a Section3D")
        p0, p1 = np.array(self._xyz[a]), np.array(self._xyz[b])
        length = float(np.linalg.norm(p1 - p0))
        if not length > 0.0:
            raise ResvibError(f"member {self._names[a]!r}-{self._names[b]!r}: the end nodes "
                              f"coincide at {tuple(p0.tolist())}; a member needs a length > 0")
        if (elements is None) == (element_size is None):
            raise ResvibError(f"elements = {elements!r}, element_size = {element_size!r}: "
                              "give exactly one of the two")
        if element_size is not None:
            count = max(1, math.ceil(length / check_positive("element_size", element_size)
                                     - 1e-9))
        else:
            count = check_count("elements", elements)
        total = count + sum(len(m[3]) - 1 for m in self._members)
        # per element: two 12 x 12 matrices, their global copies and the COO triplets
        check_memory(8.0e3 * total, f"member {self._names[a]!r}-{self._names[b]!r}: "
                     f"{total} elements in all")
        ex = (p1 - p0) / length
        explicit = orientation is not None
        o = _vector("orientation", orientation if explicit else (0, 0, 1), unit=True)
        if np.linalg.norm(np.cross(ex, o)) < _PARALLEL:
            if explicit:
                raise ResvibError(f"orientation = {tuple(orientation)!r}: is parallel to member "
                                  f"{self._names[a]!r}-{self._names[b]!r} (direction "
                                  f"{tuple(np.round(ex, 12).tolist())}); the local y axis "
                                  "needs a part normal to the member")
            o = np.array([1.0, 0.0, 0.0])
        y = o - (o @ ex) * ex
        points = member_stations(length, count, stations)
        # the interior nodes at once (add_node's checks per node took 34 us, 3.4 s for
        # 10^5 elements): the same positions, p0 + (p1 - p0) s / L
        names = [f"{self._names[a]}-{self._names[b]}#{k}" for k in range(1, points.size - 1)]
        taken = [name for name in names if name in self._index]
        if taken:
            raise ResvibError(f"node = {taken[0]!r}: names must be non-empty and unique (an "
                              "interior node of this member takes that name)")
        first = len(self._names)
        self._index.update({name: first + k for k, name in enumerate(names)})
        self._names.extend(names)
        self._xyz.extend(map(tuple, (p0 + (p1 - p0) * points[1:-1, None] / length).tolist()))
        nodes = [a, *range(first, first + len(names)), b]
        self._members.append([a, b, section, np.array(nodes), y / np.linalg.norm(y)])
        return [self._names[i] for i in nodes]

    def add_support(self, node: str, dofs: str | Iterable[str] = "all") -> None:
        """Fix DOFs of ``node`` in global axes: ``"all"`` (clamped) or a subset of DOFS3D.

        Parameters
        ----------
        node : str
            The node.
        dofs : str or iterable of str
            ``"all"`` or names of :data:`DOFS3D`.
        """
        self._changed()
        i = self._node(node)
        names = DOFS3D if dofs == "all" else ((dofs,) if isinstance(dofs, str) else tuple(dofs))
        for d in names:
            if d not in DOFS3D:
                raise ResvibError(f"dofs = {d!r}: must be 'all' or among {', '.join(DOFS3D)}")
            self._supports.setdefault(i, set()).add(DOFS3D.index(d))

    def add_mass(self, node: str, mass: float = 0.0, inertia=(0.0, 0.0, 0.0)) -> None:
        """Lump a mass (kg) and a rotary inertia (kg m^2) at ``node``; repeats add up.

        ``inertia`` is (Ixx, Iyy, Izz) about the global axes at the zero pose, or a
        symmetric positive semi-definite 3 x 3 tensor; it turns with the node under poses.

        Parameters
        ----------
        node : str
            The node.
        mass : float
            kg.
        inertia : (float, float, float) or array_like, shape (3, 3)
            kg m^2.
        """
        self._changed()
        i = self._node(node)
        m = check_nonnegative("mass", mass)
        tensor = np.asarray(inertia, dtype=float)
        if tensor.shape == (3,):
            tensor = np.diag([check_nonnegative(f"inertia[{k}]", v)
                              for k, v in enumerate(tensor.tolist())])
        if (tensor.shape != (3, 3) or not np.all(np.isfinite(tensor))
                or not np.allclose(tensor, tensor.T, rtol=1e-12, atol=0.0)
                or np.linalg.eigvalsh(tensor)[0] < -1e-12 * max(1.0, np.abs(tensor).max())):
            raise ResvibError(f"inertia = {inertia!r}: must be (Ixx, Iyy, Izz) >= 0 or a "
                              "symmetric positive semi-definite 3 x 3 tensor, kg m^2")
        entry = self._masses.setdefault(i, [0.0, np.zeros((3, 3))])
        entry[0] += m
        entry[1] = entry[1] + 0.5 * (tensor + tensor.T)

    def add_joint(self, base: str, moving: str, axis: Sequence[float],
                  stiffness: float = math.inf) -> int:
        """A revolute joint at coincident nodes ``base`` and ``moving``; returns its index j.

        Parameters
        ----------
        base, moving : str
            The nodes (the supports' side and the turning side); a node can be the moving
            node of one joint only.
        axis : (x, y, z)
            Joint axis (normalised), global axes at the zero pose.
        stiffness : float
            K_m >= 0 (N m/rad) on the relative rotation phi about the axis; inf welds.

        Returns
        -------
        int
            The joint's index j.
        """
        self._changed()
        b, m = self._node(base, "base"), self._node(moving, "moving")
        pb, pm = np.array(self._xyz[b]), np.array(self._xyz[m])
        if b == m or np.linalg.norm(pb - pm) > 1e-9 * max(1.0, np.abs(pb).max()):
            raise ResvibError(f"joint {self._names[b]!r}-{self._names[m]!r}: two different nodes "
                              f"at the same point needed, got {tuple(pb.tolist())} and "
                              f"{tuple(pm.tolist())}")
        a = _vector("axis", axis, unit=True)
        try:
            k = float(stiffness)
        except (TypeError, ValueError):
            k = math.nan
        if not (k == math.inf or (math.isfinite(k) and k >= 0.0)):
            raise ResvibError(f"stiffness = {stiffness!r}: must be >= 0 (N m/rad) or inf")
        for j, (_, other, _, _) in enumerate(self._joints):
            if other == m:
                raise ResvibError(f"moving = {moving!r}: is already the moving node of joint {j}")
        self._joints.append([b, m, a, k])
        return len(self._joints) - 1

    def add_output(self, name: str, node: str, direction: Sequence[float],
                   kind: str = "translation", turns_with: str | None = None) -> None:
        """Output ``name``: the ``direction`` component (m or rad) of ``node``'s displacement.

        ``direction`` is given at the zero pose in global axes, is fixed to the node's
        member (or to ``turns_with``'s) and turns with it under poses; ``kind`` is
        "translation" or "rotation". Repeating a name adds the terms.

        Parameters
        ----------
        name : str
            The output's name.
        node : str
            The node.
        direction : (float, float, float)
            Direction in global axes, dimensionless (normalised).
        kind : {"translation", "rotation"}
            Which displacement.
        turns_with : str, optional
            The node whose member the direction is fixed to (default ``node``): e.g. the
            thesis robot's a_R, normal to member BC, measured on member D1D2D5.
        """
        self._changed()
        i = self._node(node)
        frame = i if turns_with is None else self._node(turns_with, "turns_with")
        if kind not in _KINDS:
            raise ResvibError(f"kind = {kind!r}: must be 'translation' or 'rotation'")
        entry = (i, _vector("direction", direction, unit=True), _KINDS.index(kind), frame)
        self._outputs.setdefault(str(name), []).append(entry)

    def set_rayleigh(self, a: float, b: float) -> None:
        """Rayleigh damping C = a M + b K (eq. 4.1, eta = a in 1/s, beta = b in s).

        Parameters
        ----------
        a : float
            1/s.
        b : float
            s.
        """
        self._changed()
        self.rayleigh = (check_nonnegative("a", a), check_nonnegative("b", b))

    def set_damping_ratios(self, damping_ratios: Sequence[float],
                           frequencies_hz: Sequence[float]) -> tuple[float, float]:
        """Rayleigh damping with two target ratios at two frequencies (Hz); returns (a, b).

        Parameters
        ----------
        damping_ratios : sequence of float
            Two target ratios zeta, dimensionless.
        frequencies_hz : sequence of float
            The two frequencies, Hz.

        Returns
        -------
        a : float
            1/s.
        b : float
            s.
        """
        a, b = rayleigh_coefficients(damping_ratios, frequencies_hz)
        self._changed()  # a model cached before has the old damping
        self.rayleigh = (a, b)
        return a, b

    # ------------------------------------------------------------------ the system
    @property
    def input_names(self) -> tuple[str, ...]:
        """``theta1 ... thetaN``: the commanded joint angles (rad), in the order added."""
        return tuple(f"theta{j + 1}" for j in range(len(self._joints)))

    def linear_model(self, angles: Sequence[float] | None = None) -> LinearModel:
        """The frame at a pose as a sparse :class:`~resvib.model.LinearModel` (cached).

        Parameters
        ----------
        angles : sequence of float, optional
            Joint angles of the pose, rad (default the zero pose).

        Returns
        -------
        LinearModel
            Sparse M, C, K over the reduced coordinates (the elastic displacements in the
            frames the joints turn to the pose); inputs ``theta1 ...`` through
            B2 = -T^T M_full u_j (the inertia load of each commanded joint angle, N or N m
            per rad/s^2); outputs those of :meth:`add_output` (m or rad).
        """
        return self._posed_model(angles)[0]

    def _posed_model(self, angles) -> tuple[LinearModel, np.ndarray]:
        """The model at a pose and its rigid rotations r_j, cached together by pose."""
        theta = self._pose(angles)
        key = tuple(float(v) for v in theta)
        if key not in self._models:
            if len(self._models) >= _CACHED_POSES:
                self._models.pop(next(iter(self._models)))
            self._models[key] = self._model(theta)
        return self._models[key]

    def _pose(self, angles) -> np.ndarray:
        return np.zeros(len(self._joints)) if angles is None else self.joint_angles(angles)

    def _model(self, theta: np.ndarray) -> tuple[LinearModel, np.ndarray]:
        """The pose's LinearModel and its rigid rotations r_j (kept for motion_setup)."""
        parts = self.assemble(theta) if np.any(theta) else self.assemble()
        posed = bool(np.any(theta))
        return LinearModel(
            parts.M, parts.C, parts.K, B2=parts.B2, input_names=self.input_names,
            output_matrix=parts.output_matrix.toarray() if parts.output_names else None,
            output_names=parts.output_names, coordinate_names=parts.coordinate_names,
            output_units=self._output_units(),
            name=f"{self.name} at ({', '.join(f'{np.degrees(v):.6g}' for v in theta)}) deg"
            if posed else self.name), parts.rigid_rotations

    def _output_units(self) -> tuple[str, ...]:
        """m for an output of translations, rad for one of rotations, "" for a mixture (the
        model coordinates, relative to the joints' frames, mix both in every output)."""
        units = []
        for items in self._outputs.values():
            kinds = {kind for _, _, kind, _ in items}
            units.append({0: "m", 1: "rad"}[kinds.pop()] if len(kinds) == 1 else "")
        return tuple(units)

    def natural_frequencies(self, count: int = 3, angles: Sequence[float] | None = None,
                            cache: bool = True) -> np.ndarray:
        """The ``count`` lowest undamped natural frequencies at a pose, Hz.

        Parameters
        ----------
        count : int
            Number of modes (shift-invert about 0, the model stays sparse).
        angles : sequence of float, optional
            The pose, rad.
        cache : bool
            Keep the pose's model for later calls (a map over many poses does not).

        Returns
        -------
        ndarray
            Hz, ascending.
        """
        count = check_count("count", count)
        if cache:
            return self.linear_model(angles).modes(count).natural_frequencies_hz
        theta = self._pose(angles)
        parts = self.assemble(theta) if np.any(theta) else self.assemble()
        if count > parts.n_dof - 1:
            raise ResvibError(f"count = {count}: the frame has {parts.n_dof} degrees of "
                              f"freedom; at most {parts.n_dof - 1} frequencies are computed")
        omega2, shapes = shift_invert_modes(parts.K, parts.M, count)
        check_rounding(parts.K, shapes, omega2, self.name)
        return np.sqrt(omega2) / (2.0 * math.pi)

    def motion_setup(self, timing_frequency: float | None = None, modes: int = 20,
                     pose: Sequence[float] | None = None) -> MotionSetup:
        """How a simultaneous move of every joint drives the frame (for :mod:`resvib.design`).

        The move is computed on the ``modes`` lowest modes of the frame frozen at the
        *stop* pose ``pose`` (rad), driven by all commanded joint angles with one profile
        timing, judged at the output ``sensor`` (or the last output) whose absolute
        acceleration adds the rigid part (r_j . c) theta_j''; t_jh from the undamped
        frequencies at that pose (or ``timing_frequency`` for f1).

        Parameters
        ----------
        timing_frequency : float, optional
            f1 for t_1h, Hz.
        modes : int
            Modes kept.
        pose : sequence of float, optional
            The stop pose, rad (default the zero pose).

        Returns
        -------
        MotionSetup
        """
        model, rigid = self._posed_model(pose)
        if not model.output_names:
            raise ResvibError(f"{self.name}: add an output (the sensor) to judge the move")
        output = "sensor" if "sensor" in model.output_names else model.output_names[-1]
        count = min(check_count("modes", modes), model.n_dof - 1)
        modal, shapes = model.modal(count)
        frequencies = np.array(modal.modes().natural_frequencies_hz, dtype=float)
        if timing_frequency is not None:
            frequencies[0] = check_positive("timing_frequency", timing_frequency)
        with np.errstate(divide="ignore"):
            halves = np.where(frequencies > 0, 0.5 / frequencies, np.inf)
        row = model.output_row(output)
        gains = tuple(float(row @ rigid[:, j]) for j in range(rigid.shape[1]))
        return MotionSetup(modal, model.input_names, output, halves, rotational=True,
                           output_acceleration_gain=gains)
