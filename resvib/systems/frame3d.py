"""Spatial Euler-Bernoulli frames with revolute motor joints (thesis chapter 4).

A :class:`Frame3D` describes a serial robot's positioning axes the way chapter 4 meshes
them (members OA1A2A3A4, BC, D1D2D5 of beam elements, revolute motor joints with a
rotational spring K_m, lumped motor masses, Rayleigh damping eq. 4.1) and turns the
description into sparse matrices (:meth:`Frame3D.assemble`), nothing else.

Conventions
-----------
Every node has six DOFs in the global axes: translations ``ux, uy, uz`` (m) and small
rotations ``rx, ry, rz`` (rad, a rotation vector). Element matrices are the SymPy-derived
:func:`resvib.generated.beam.frame3d_matrices` in the member's local triad (x from the
start node to the end node, y the normal part of ``orientation``, z = x cross y), turned
to global axes by k_g = T^T k_l T with T = diag(L, L, L, L) and L the rows x, y, z.
They are built for all elements at once by broadcasting and assembled by one COO -> CSR.

Joints are exact constraints (no penalty): the moving node's translations and its
rotation components normal to the unit axis a are the base node's, and one coordinate
``joint{j}_phi`` (the rotation of the moving node relative to the base about a) carries
the spring K_m; the moving node's rotation is r_base + a phi. K_m = inf welds (no phi),
K_m = 0 is a free hinge. Supports remove global DOFs.

Coordinates (u_full = T q, :attr:`Frame3DMatrices.transformation`), chosen so that
round-off cannot put strain energy where the physics has none:

* relative to the joint frames: the nodes of the body a joint carries move with the
  joint's moving node rigidly (its displacement is the base node's plus a phi), and an
  end node's coordinates ``n{node}_{dof}`` are its displacement relative to that; on
  the ground they are the absolute displacements. A joint's rigid rotation is then
  ``joint{j}_phi`` alone, carrying exactly K_m, whatever the mesh;
* member interiors condensed onto their ends (:mod:`.segments`): every straight run of
  one section and orientation between nodes that carry a joint, a support or a
  junction is a segment, and its interior nodes' coordinates ``w{node}_{dof}`` are
  their displacements relative to the static (Hermite, linear) field of the segment's
  ends. The stiffness is then block-diagonal and written down: each body's ends carry
  one element of each segment's whole length, each interior the stiffness of its
  clamped mesh, each joint K_m; no cross terms are formed, so none can cancel.

M = T^T M_full T, C = a M + b K. Coordinates are numbered node by node in the order
the nodes were added (a joint's phi where its moving node comes).

Poses: joint angles theta_j (rad) move everything on the moving ("distal") side of
joint j, the nodes connected to its moving node without passing through the joint, by
the product of exponentials p' = exp(xi_1 theta_1) ... exp(xi_n theta_n) p of the
zero-pose screws (a rotation about the line through the joint along its axis), joints
ordered from the supports outward (:meth:`Frame3D.joint_order`). Member orientations,
lumped inertia tensors, distal joint axes and sensor directions turn with their nodes.

Commanded joint angles: ``rigid_rotations[:, j]`` is r_j, the coordinates of a unit
rigid rotation about joint j of its distal side (for a joint with a spring: phi_j = 1,
nothing else). In coordinates relative to the joint frames, M q'' + C q' + K q =
B2 theta'' with ``B2 = -T^T M_full u_j`` (u_j the full rigid field: translations
a x (p - p_j), rotations a), which equals -M r_j for a joint with finite K_m
(T r_j = u_j); a welded joint has no phi, T r_j differs from u_j at its moving node and
only ``B2`` is the consistent load. Gravity, centrifugal and Coriolis terms are not
modelled here (chapter 4 keeps gravity out of the vibration direction); the pose-updated
moves of :mod:`resvib.systems.frame3d_motion` add the rigid-motion terms, from the arrays
of :meth:`Frame3D.mechanism`.

Mesh size: in nodal coordinates, K of Euler-Bernoulli elements much shorter than their
section is ill-conditioned (12 E I / h^3 against the soft joint modes): chapter 4's 1 mm
elements put eps * 1e17 of round-off on a joint's 28,000 N m/rad and f1 6e-3 off. In the
coordinates above the thesis robot's f1 ... f3 agree from 25 mm to 0.5 mm to 1e-8 (the
interior blocks' own conditioning, (L/h)^4, reaches the low modes only through their
small share of the kinetic energy). What stays ill-conditioned is geometry itself: a
segment much shorter and stiffer than what sets a mode; :meth:`LinearModel.modes` then
warns (:func:`resvib.modes.check_rounding`).

This module is long because a third of it is docstrings and the description, the
mechanism's topology (distal sets, joint order, poses) and the constraint assembly share
the builder's private state, so they stay in one module as in :mod:`.frame`.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np
import scipy.sparse
from scipy.sparse.csgraph import breadth_first_order

from ..errors import (
    ResvibError,
    check_count,
    check_finite,
    check_memory,
    check_nonnegative,
    check_positive,
)
from ..generated import beam as generated
from ..model import LinearModel
from ..modes import check_rounding, shift_invert_modes
from ..motion import MotionSetup
from .frame import member_stations, rayleigh_coefficients
from .segments import Condensation, find_segments

__all__ = ["DOFS3D", "Section3D", "Member3D", "Joint3D", "Frame3D", "Frame3DElements",
           "Frame3DMatrices", "Frame3DMechanism", "rotation_matrix"]

#: DOF names of a node: translations (m) and rotations (rad) about the global axes.
DOFS3D = ("ux", "uy", "uz", "rx", "ry", "rz")
_KINDS = ("translation", "rotation")
_PARALLEL = 1e-6  # sine of the angle below which a direction counts as parallel
_CACHED_POSES = 8  # models kept by linear_model (one pose's sparse matrices each)


def rotation_matrix(axis: Sequence[float], angle: float) -> np.ndarray:
    """Rodrigues' rotation by ``angle`` (rad, right-handed) about the unit ``axis``.

    Parameters
    ----------
    axis : (float, float, float)
        The axis, dimensionless (normalised).
    angle : float
        rad.

    Returns
    -------
    ndarray, shape (3, 3)
        Dimensionless rotation.
    """
    a = np.asarray(axis, dtype=float)
    cross = np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])
    c, s = math.cos(angle), math.sin(angle)
    return c * np.eye(3) + s * cross + (1.0 - c) * np.outer(a, a)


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


@dataclass(frozen=True)
class Section3D:
    """Material and cross-section of a spatial member (SI units).

    Parameters
    ----------
    name : str
    youngs_modulus, shear_modulus : float
        E, G > 0, Pa.
    density : float
        rho > 0, kg/m^3 (may be tiny, e.g. the thesis' 1 kg/m^3 connector).
    area : float
        A > 0, m^2.
    iy, iz : float
        Second moments of area about the member's local y and z axes, m^4 (iz governs
        bending in the local x-y plane, iy in the x-z plane).
    torsion : float
        Torsion constant J > 0, m^4 (stiffness G J).
    polar : float, optional
        Ip > 0, m^4, for the torsional inertia rho Ip; default iy + iz.
    """

    name: str
    youngs_modulus: float
    shear_modulus: float
    density: float
    area: float
    iy: float
    iz: float
    torsion: float
    polar: float | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "name", str(self.name))
        keys = ("youngs_modulus", "shear_modulus", "density", "area", "iy", "iz", "torsion")
        for key in keys:
            object.__setattr__(self, key, check_positive(key, getattr(self, key)))
        polar = self.iy + self.iz if self.polar is None else self.polar
        object.__setattr__(self, "polar", check_positive("polar", polar))

    @property
    def mass_per_length(self) -> float:
        """rho A, kg/m."""
        return self.density * self.area

    @classmethod
    def tube(cls, name: str, youngs_modulus: float, shear_modulus: float, density: float,
             outer_radius: float, inner_radius: float) -> Section3D:
        """A circular tube: A = pi (R^2 - r^2), I = pi (R^4 - r^4)/4, J = Ip = 2 I.

        Parameters
        ----------
        name : str
        youngs_modulus, shear_modulus : float
            Pa.
        density : float
            kg/m^3.
        outer_radius, inner_radius : float
            R > r >= 0, m.

        Returns
        -------
        Section3D
        """
        big = check_positive("outer_radius", outer_radius)
        small = check_nonnegative("inner_radius", inner_radius)
        if not small < big:
            raise ResvibError(f"inner_radius = {inner_radius!r}: must be below outer_radius "
                              f"= {outer_radius!r} m")
        i = math.pi * (big**4 - small**4) / 4.0
        return cls(name, youngs_modulus, shear_modulus, density,
                   math.pi * (big**2 - small**2), i, i, 2.0 * i, 2.0 * i)

    @classmethod
    def rectangle(cls, name: str, youngs_modulus: float, shear_modulus: float,
                  density: float, width: float, height: float) -> Section3D:
        """A solid rectangle, ``width`` along the local y axis, ``height`` along z.

        iy = width height^3/12, iz = height width^3/12; the torsion constant is Roark's
        J = a b^3 (1/3 - 0.21 (b/a)(1 - b^4/(12 a^4))) with a >= b the sides (within 0.5 %).

        Parameters
        ----------
        name : str
        youngs_modulus, shear_modulus : float
            Pa.
        density : float
            kg/m^3.
        width, height : float
            m.

        Returns
        -------
        Section3D
        """
        b = check_positive("width", width)
        h = check_positive("height", height)
        long, short = max(b, h), min(b, h)
        torsion = long * short**3 * (1.0 / 3.0 - 0.21 * short / long
                                     * (1.0 - short**4 / (12.0 * long**4)))
        return cls(name, youngs_modulus, shear_modulus, density, b * h, b * h**3 / 12.0,
                   h * b**3 / 12.0, torsion)

    @classmethod
    def box(cls, name: str, youngs_modulus: float, shear_modulus: float, density: float,
            width: float, height: float, wall: float) -> Section3D:
        """A rectangular tube of outer ``width`` (local y) x ``height`` (local z), ``wall``.

        A and I are exact (outer minus inner rectangle); J is Bredt's thin-walled
        2 t (b - t)^2 (h - t)^2/(b + h - 2 t).

        Parameters
        ----------
        name : str
        youngs_modulus, shear_modulus : float
            Pa.
        density : float
            kg/m^3.
        width, height, wall : float
            m, with 2 wall < width and height.

        Returns
        -------
        Section3D
        """
        b, h = check_positive("width", width), check_positive("height", height)
        t = check_positive("wall", wall)
        if not 2.0 * t < min(b, h):
            raise ResvibError(f"wall = {wall!r}: must be below half the smaller side "
                              f"({min(b, h) / 2:.6g} m)")
        bi, hi = b - 2.0 * t, h - 2.0 * t
        torsion = 2.0 * t * (b - t) ** 2 * (h - t) ** 2 / (b + h - 2.0 * t)
        return cls(name, youngs_modulus, shear_modulus, density, b * h - bi * hi,
                   (b * h**3 - bi * hi**3) / 12.0, (h * b**3 - hi * bi**3) / 12.0, torsion)


@dataclass(frozen=True)
class Member3D:
    """A straight member: its nodes start to end and the unit local y axis (current pose).

    Parameters
    ----------
    start, end : str
        The end nodes.
    section : Section3D
        Its cross-section and material.
    nodes : tuple of str
        All its nodes, start to end.
    orientation : (float, float, float)
        Unit local y axis in global axes, dimensionless.
    """

    start: str
    end: str
    section: Section3D
    nodes: tuple[str, ...]
    orientation: tuple[float, float, float]


@dataclass(frozen=True)
class Joint3D:
    """A revolute joint: ``moving`` turns about the unit ``axis`` relative to ``base``.

    Parameters
    ----------
    base, moving : str
        The nodes (the supports' side and the turning side).
    axis : (float, float, float)
        Unit joint axis in global axes, dimensionless.
    stiffness : float
        K_m on the relative rotation, N m/rad (inf welds).
    """

    base: str
    moving: str
    axis: tuple[float, float, float]
    stiffness: float


@dataclass(frozen=True)
class Frame3DMatrices:
    """Sparse matrices of an assembled spatial frame (SI units).

    Attributes
    ----------
    M, C, K : scipy.sparse.csr_matrix, shape (n, n)
        Mass (kg, kg m, kg m^2), Rayleigh damping and stiffness (N/m, N, N m/rad).
    coordinate_names : tuple of str
        ``n{node}_{dof}`` (an end node, relative to its joint frame), ``w{node}_{dof}``
        (a member's interior node, relative to its segment's static field) and
        ``joint{j}_phi``.
    output_matrix : scipy.sparse.csr_matrix, shape (p, n)
        One row per output, in ``output_names`` order.
    output_names : tuple of str
    rigid_rotations : ndarray, shape (n, n_joints)
        Column j: r_j, the coordinates of a unit rigid rotation of joint j's distal side
        (m/rad and rad/rad): phi_j = 1 alone for a joint with a spring.
    B2 : ndarray, shape (n, n_joints)
        Inertia load of the commanded angles, -T^T M_full u_j (N per rad/s^2, N m per
        rad/s^2); equals -M r_j for joints with finite stiffness.
    transformation : scipy.sparse.csr_matrix, shape (6 nodes, n)
        T: q_full = T q, the six global DOFs of every node (node order, DOFS3D order),
        from the model coordinates (dimensionless and m/rad).
    node_names : tuple of str
    """

    M: scipy.sparse.csr_matrix
    C: scipy.sparse.csr_matrix
    K: scipy.sparse.csr_matrix
    coordinate_names: tuple[str, ...]
    output_matrix: scipy.sparse.csr_matrix
    output_names: tuple[str, ...]
    rigid_rotations: np.ndarray
    B2: np.ndarray
    transformation: scipy.sparse.csr_matrix
    node_names: tuple[str, ...]

    @property
    def n_dof(self) -> int:
        """Number of model coordinates."""
        return self.M.shape[0]


@dataclass(frozen=True, eq=False)
class Frame3DElements:
    """The elements of a frame at one pose (:meth:`Frame3D.elements`), SI units.

    Attributes
    ----------
    starts, ends : ndarray of int, shape (E,)
        Node indices (``node_names`` order of :class:`Frame3DMatrices`) of each element.
    triads : ndarray, shape (E, 3, 3)
        Rows: the element's local x (along it), y and z axes, in global axes
        (dimensionless direction cosines).
    lengths : ndarray, shape (E,)
        m.
    shear_modulus, area : ndarray, shape (E,)
        Pa and m^2.
    stiffness : ndarray, shape (E, 12, 12)
        The local element stiffness (N/m, N, N m), DOFs ``DOFS3D`` at the start node then
        at the end node.
    """

    starts: np.ndarray
    ends: np.ndarray
    triads: np.ndarray
    lengths: np.ndarray
    shear_modulus: np.ndarray
    area: np.ndarray
    stiffness: np.ndarray

    def end_forces(self, nodal: np.ndarray) -> np.ndarray:
        """Local end forces K_e u_e of every element for a nodal field.

        Parameters
        ----------
        nodal : ndarray, shape (6 nodes,) or (6 nodes, k)
            The six global DOFs of every node (SI: m, rad), as
            ``Frame3DMatrices.transformation`` gives them.

        Returns
        -------
        ndarray, shape (E, 12) or (E, 12, k)
            N and N m in the local axes, start node then end node.
        """
        field = np.asarray(nodal, dtype=float)
        single = field.ndim == 1
        field = field.reshape(-1, 6, 1) if single else field.reshape(-1, 6, field.shape[-1])
        ends = np.stack([field[self.starts], field[self.ends]], axis=1)  # (E, 2, 6, k)
        blocks = ends.reshape(len(self.starts), 4, 3, -1)
        local = np.einsum("eij,eajk->eaik", self.triads, blocks).reshape(
            len(self.starts), 12, -1)
        forces = np.einsum("eij,ejk->eik", self.stiffness, local)
        return forces[..., 0] if single else forces

    def shear_energy(self, nodal: np.ndarray, shear_coefficient: float) -> float:
        """Strain energy of the transverse shear forces of a nodal field if the elements
        were shear-flexible (Timoshenko): sum L (V_y^2 + V_z^2) / (2 kappa G A).

        Euler-Bernoulli elements carry no shear strain; this is the energy their shear
        forces would store with the shear coefficient ``kappa`` (a first-order estimate of
        what Timoshenko elements add).

        Parameters
        ----------
        nodal : ndarray, shape (6 nodes,)
            The six global DOFs of every node (SI: m, rad).
        shear_coefficient : float
            kappa, dimensionless (5/6 for a solid rectangle, about 0.5 for a thin tube).

        Returns
        -------
        float
            J per unit field amplitude squared.
        """
        kappa = check_positive("shear_coefficient", shear_coefficient)
        forces = self.end_forces(nodal)
        shear = forces[:, 1] ** 2 + forces[:, 2] ** 2  # constant along a Hermite element
        return float(np.sum(self.lengths * shear / (2 * kappa * self.shear_modulus
                                                     * self.area)))


@dataclass(frozen=True, eq=False)
class Frame3DMechanism:
    """A frame at its current pose as arrays, for solvers that move it along a path (SI).

    The frame is a tree of rigid *bodies* carried by its joints: body 0 is the ground
    (the supports' side of every joint), body b > 0 turns about joint ``body_joint[b]``
    relative to body ``body_parent[b]``; parents come before their children. Positions,
    axes and directions are those of the current pose, the reference of the bodies'
    frames (:meth:`Frame3D.mechanism`).

    Attributes
    ----------
    xyz : ndarray, shape (N, 3)
        Node positions, m.
    body : ndarray of int, shape (N,)
        The body each node rides on.
    body_parent, body_joint : ndarray of int, shape (B,)
        Parent body and carrying joint of every body (-1 for the ground).
    joint_base, joint_moving : ndarray of int, shape (J,)
        The joints' node indices.
    joint_axes : ndarray, shape (J, 3)
        Unit joint axes, dimensionless.
    joint_stiffness : ndarray, shape (J,)
        K_m, N m/rad (inf for a welded joint).
    element_nodes : ndarray of int, shape (E, 2)
        Start and end node of every element.
    element_axes : ndarray, shape (E, 3, 3)
        Rows: the local x, y, z axes of every element, dimensionless.
    element_length : ndarray, shape (E,)
        m.
    element_sections : dict of str to ndarray, shape (E,)
        Per element: ``youngs_modulus`` (Pa), ``density`` (kg/m^3), ``area`` (m^2), ``iy``,
        ``iz``, ``polar`` (m^4).
    lumped_mass : ndarray, shape (N,)
        kg.
    lumped_inertia : ndarray, shape (N, 3, 3)
        kg m^2, global axes.
    mass_full, stiffness_full : scipy.sparse.csr_matrix, shape (6N, 6N)
        M_full and K_full over the six global DOFs of every node (SI).
    transformation : scipy.sparse.csr_matrix, shape (6N, n)
        T: q_full = T q (see :class:`Frame3DMatrices`).
    coordinate_names : tuple of str
    source : ndarray of int, shape (n,)
        The node DOF of every coordinate (6 node + dof), -1 for a joint's phi.
    phi : dict of int to int
        Joint -> its ``joint{j}_phi`` coordinate (joints with finite K_m).
    outputs : dict of str to list
        Name -> [(node, unit direction (dimensionless, global axes), kind 0 translation
        or 1 rotation, node whose body the direction turns with)].
    rayleigh : (float, float)
        (a in 1/s, b in s) of C = a M + b K.
    placement : scipy.sparse.csr_matrix, shape (6N, n)
        T_c: the nodal DOFs each coordinate moves by itself (its own DOF and, for an
        interior node's w, nothing else); dimensionless.
    propagation : scipy.sparse.csr_matrix, shape (6N, 6J)
        B: the nodal DOFs that the displacement z_j of joint j's moving node (6 per joint,
        translations m and rotations rad) moves rigidly: the body joint j carries, through
        its end nodes and their members' static shapes (m/rad and dimensionless).
    references : scipy.sparse.csr_matrix, shape (6J, n)
        Z: z = Z q at this pose, z_j = (base node's displacement) + a_j phi_j; then
        T = T_c + B Z (dimensionless and m/rad).
    stiffness : scipy.sparse.csr_matrix, shape (n, n)
        The stiffness over the coordinates without the joint springs (SI), written down
        from the members' blocks: the same at every pose in the bodies' frames.
    """

    xyz: np.ndarray
    body: np.ndarray
    body_parent: np.ndarray
    body_joint: np.ndarray
    joint_base: np.ndarray
    joint_moving: np.ndarray
    joint_axes: np.ndarray
    joint_stiffness: np.ndarray
    element_nodes: np.ndarray
    element_axes: np.ndarray
    element_length: np.ndarray
    element_sections: dict
    lumped_mass: np.ndarray
    lumped_inertia: np.ndarray
    mass_full: scipy.sparse.csr_matrix
    stiffness_full: scipy.sparse.csr_matrix
    transformation: scipy.sparse.csr_matrix
    coordinate_names: tuple[str, ...]
    source: np.ndarray
    phi: dict
    outputs: dict
    rayleigh: tuple[float, float]
    placement: scipy.sparse.csr_matrix
    propagation: scipy.sparse.csr_matrix
    references: scipy.sparse.csr_matrix
    stiffness: scipy.sparse.csr_matrix


def _stack(nested, count: int) -> np.ndarray:
    """Nested lists of scalars and length-``count`` arrays -> array (count, 12, 12)."""
    out = np.empty((12, 12, count))
    for i, row in enumerate(nested):
        for j, value in enumerate(row):
            out[i, j] = value
    return np.moveaxis(out, 2, 0)


def _to_global(blocks: np.ndarray, lam: np.ndarray) -> np.ndarray:
    """Element matrices (E, 12, 12) from the local triads lam (E, 3, 3) to global axes."""
    count = len(blocks)
    g = np.einsum("eji,eajbk,ekl->eaibl", lam, blocks.reshape(count, 4, 3, 4, 3), lam,
                  optimize=True).reshape(count, 12, 12)
    return 0.5 * (g + g.transpose(0, 2, 1))


def _propagation(offsets: np.ndarray) -> np.ndarray:
    """(k, 6, 6) rigid maps of a reference displacement to points at ``offsets`` (k, 3).

    u = u_ref + psi_ref x d, psi = psi_ref: [[I, -[d]], [0, I]] for d = p - p_ref (m).
    """
    out = np.zeros((len(offsets), 6, 6))
    out[:, :3, :3] = out[:, 3:, 3:] = np.eye(3)
    d = np.asarray(offsets, dtype=float)
    out[:, 0, 4], out[:, 0, 5] = d[:, 2], -d[:, 1]
    out[:, 1, 3], out[:, 1, 5] = -d[:, 2], d[:, 0]
    out[:, 2, 3], out[:, 2, 4] = d[:, 1], -d[:, 0]
    return out


@dataclass(frozen=True, eq=False)
class _Structure:
    """A frame's elements at one pose: full K and M, segments, G and the condensed K."""

    stiffness_full: scipy.sparse.csr_matrix  # K over 6 DOFs per node (not used to solve)
    mass_full: scipy.sparse.csr_matrix
    expansion: scipy.sparse.csr_matrix  # G: u = G c
    condensed: scipy.sparse.csr_matrix  # the stiffness over c, written block by block


@dataclass(frozen=True, eq=False)
class _Layout:
    """What the assembly of a frame needs that no pose changes."""

    distal: np.ndarray  # (J, N) nodes each joint moves
    order: tuple  # joints from the supports outward
    starts: np.ndarray  # element end nodes
    ends: np.ndarray
    condensation: Condensation  # the segments (straight uniform runs) and their G
    names: tuple  # the coordinates
    source: np.ndarray  # the condensed DOF of every coordinate, -1 for a phi
    phi: dict  # joint -> its phi coordinate
    own: scipy.sparse.csr_matrix  # (6N, n): each coordinate's own condensed DOF
    carrier: np.ndarray  # (N,) the innermost joint carrying each node, -1 the ground
    bodies: list  # per joint: the end nodes of the body it carries
    element_dofs: np.ndarray  # (E, 12)


@dataclass(frozen=True, eq=False)
class _Coordinates:
    """The model coordinates q of a frame at one pose and what they map to."""

    layout: _Layout
    structure: _Structure
    own: scipy.sparse.csr_matrix  # (6N, n): each coordinate's own condensed DOF
    propagation: scipy.sparse.csr_matrix  # (6N, 6J): the joints' frames to their bodies
    references: scipy.sparse.csr_matrix  # (6J, n): Z, the joints' moving nodes
    local: scipy.sparse.csr_matrix  # (6N, n): c = (own + P Z) q
    transformation: scipy.sparse.csr_matrix  # (6N, n): u = G c = T q
    names: tuple
    source: np.ndarray  # the condensed DOF of every coordinate, -1 for a phi
    phi: dict
    stiffness: scipy.sparse.csr_matrix  # (n, n), written down, without the joint springs


class Frame3D:
    """A spatial frame of Euler-Bernoulli members and revolute joints, assembled sparse.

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
        self._models: dict[tuple[float, ...], LinearModel] = {}  # by pose; cleared on change
        self._shared: dict = {}  # what no pose changes (topology, layout); shared by poses

    def _changed(self) -> None:
        """Forget what was derived from the description (it was just changed)."""
        self._models.clear()
        self._shared = {}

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
        nodes = [a]
        for k, s in enumerate(points[1:-1], start=1):
            self.add_node(f"{self._names[a]}-{self._names[b]}#{k}", p0 + (p1 - p0) * s / length)
            nodes.append(len(self._names) - 1)
        nodes.append(b)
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
        if a < 0 or b < 0:
            raise ResvibError(f"damping_ratios = {tuple(damping_ratios)!r} at "
                              f"{tuple(frequencies_hz)!r} Hz: give a = {a:.4g}, b = {b:.4g}; "
                              "Rayleigh damping needs both >= 0")
        self._changed()  # a model cached before has the old damping
        self.rayleigh = (a, b)
        return a, b

    # ------------------------------------------------------------------ topology
    def _element_nodes(self) -> tuple[np.ndarray, np.ndarray]:
        if not self._members:
            return np.zeros(0, dtype=int), np.zeros(0, dtype=int)
        return (np.concatenate([m[3][:-1] for m in self._members]),
                np.concatenate([m[3][1:] for m in self._members]))

    def _topology(self) -> tuple[np.ndarray, tuple[int, ...]]:
        """Distal masks (n_joints, n_nodes) and the joints from the supports outward."""
        if "topology" not in self._shared:
            self._shared["topology"] = self._find_topology()
        return self._shared["topology"]

    def _find_topology(self) -> tuple[np.ndarray, tuple[int, ...]]:
        n, joints = len(self._names), self._joints
        distal = np.zeros((len(joints), n), dtype=bool)
        if not joints:
            return distal, ()
        if not self._supports:
            raise ResvibError(f"the frame has {len(joints)} joints but no supports: a mechanism "
                              "needs a support (the ground) to tell each joint's base side")
        starts, ends = self._element_nodes()
        bases = np.array([j[0] for j in joints])
        moving = np.array([j[1] for j in joints])
        for j, (b, m, _, _) in enumerate(joints):
            keep = np.arange(len(joints)) != j
            rows = np.concatenate([starts, bases[keep]])
            cols = np.concatenate([ends, moving[keep]])
            graph = scipy.sparse.csr_matrix((np.ones(len(rows)), (rows, cols)), shape=(n, n))
            distal[j, breadth_first_order(graph, m, directed=False,
                                          return_predecessors=False)] = True
            label = f"joint {j} (base {self._names[b]!r}, moving {self._names[m]!r})"
            if distal[j, b]:
                raise ResvibError(f"{label}: its moving side reaches the base node without "
                                  "passing through the joint (a closed loop)")
            grounded = [i for i in self._supports if distal[j, i]]
            if grounded:
                raise ResvibError(f"{label}: its moving side reaches the support at node "
                                  f"{self._names[grounded[0]]!r} (a closed loop through the "
                                  "ground; are base and moving swapped?)")
        parent = distal[:, bases]  # parent[i, j]: joint j sits on the distal side of joint i
        np.fill_diagonal(parent, False)
        order: list[int] = []
        remaining = set(range(len(joints)))
        while remaining:
            ready = [j for j in sorted(remaining) if not parent[list(remaining), j].any()]
            if not ready:
                raise ResvibError(f"joints {sorted(remaining)}: each lies distal of another "
                                  "(a closed loop)")
            order.append(ready[0])
            remaining.remove(ready[0])
        return distal, tuple(order)

    def joint_order(self) -> tuple[int, ...]:
        """Joint indices from the supports outward (ties in the order added).

        Returns
        -------
        tuple of int
        """
        return self._topology()[1]

    def _angles(self, angles) -> np.ndarray:
        values = np.atleast_1d(np.asarray(angles, dtype=float)).ravel()
        if values.size != len(self._joints):
            raise ResvibError(f"angles = {angles!r}: expected {len(self._joints)} joint angles "
                              f"(rad, one per joint in the order added), got {values.size}")
        for j, v in enumerate(values):
            check_finite(f"angles[{j}]", v)
        return values

    def posed(self, angles: Sequence[float]) -> Frame3D:
        """A copy of the frame with joint j turned by ``angles[j]`` (rad) about its axis.

        Product of exponentials of the current (zero-pose) screws, distal-first, joints in
        :meth:`joint_order`; the copy's own pose is its zero pose.

        Parameters
        ----------
        angles : sequence of float
            One angle per joint, rad.

        Returns
        -------
        Frame3D
        """
        theta = self._angles(angles)
        distal, order = self._topology()
        xyz = np.array(self._xyz, dtype=float).reshape(-1, 3)
        rot = np.tile(np.eye(3), (len(xyz), 1, 1))
        shift = np.zeros_like(xyz)
        patterns, inverse = np.unique(distal.T, axis=0, return_inverse=True)
        for g, pattern in enumerate(patterns):
            r, t = np.eye(3), np.zeros(3)
            for j in order:
                if pattern[j]:
                    rj = rotation_matrix(self._joints[j][2], theta[j])
                    pj = xyz[self._joints[j][0]]
                    t, r = r @ (pj - rj @ pj) + t, r @ rj
            rot[inverse.ravel() == g], shift[inverse.ravel() == g] = r, t
        new = self._copy(f"{self.name} at "
                         f"({', '.join(f'{np.degrees(v):.6g}' for v in theta)}) deg")
        new._xyz = [tuple(p) for p in (np.einsum("nij,nj->ni", rot, xyz) + shift).tolist()]
        new._members = [[s, e, sec, nodes, rot[s] @ y] for s, e, sec, nodes, y in self._members]
        new._masses = {i: [m, rot[i] @ t @ rot[i].T] for i, (m, t) in self._masses.items()}
        new._joints = [[b, m, rot[b] @ a, k] for b, m, a, k in self._joints]
        new._outputs = {name: [(i, rot[f] @ d, k, f) for i, d, k, f in items]
                        for name, items in self._outputs.items()}
        return new

    def _copy(self, name: str | None = None) -> Frame3D:
        new = Frame3D(self.name if name is None else name)
        new._names, new._index, new._xyz = list(self._names), dict(self._index), list(self._xyz)
        new._members = [list(m) for m in self._members]
        new._supports = {i: set(d) for i, d in self._supports.items()}
        new._masses = {i: [m, t.copy()] for i, (m, t) in self._masses.items()}
        new._joints = [list(j) for j in self._joints]
        new._outputs = {name: list(items) for name, items in self._outputs.items()}
        new.rayleigh = self.rayleigh
        new._shared = self._shared  # the same topology at every pose and joint stiffness
        return new

    def with_joint_stiffness(self, factor: float) -> Frame3D:
        """A copy with every finite joint stiffness K_m multiplied by ``factor``.

        The one-number calibration of the motors' compliance (see
        :func:`resvib.calibrate.calibrate`); welded and free joints stay as they are.

        Parameters
        ----------
        factor : float
            > 0, dimensionless.

        Returns
        -------
        Frame3D
        """
        factor = check_positive("factor", factor)
        new = self._copy()
        new._joints = [[b, m, a, k * factor if math.isfinite(k) else k]
                       for b, m, a, k in self._joints]
        return new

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
        theta = self._pose(angles)
        key = tuple(float(v) for v in theta)
        if key not in self._models:
            if len(self._models) >= _CACHED_POSES:
                self._models.pop(next(iter(self._models)))
            self._models[key] = self._model(theta)
        return self._models[key][0]

    def _pose(self, angles) -> np.ndarray:
        return np.zeros(len(self._joints)) if angles is None else self._angles(angles)

    def _model(self, theta: np.ndarray) -> tuple[LinearModel, np.ndarray]:
        """The pose's LinearModel and its rigid rotations r_j (kept for motion_setup)."""
        parts = self.assemble(theta) if len(self._joints) else self.assemble()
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
        parts = self.assemble(theta) if len(self._joints) else self.assemble()
        omega2, shapes = shift_invert_modes(parts.K, parts.M, min(count, parts.n_dof - 1))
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
        model = self.linear_model(pose)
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
        parts_rigid = self._models[tuple(float(v) for v in self._pose(pose))][1] \
            if len(self._joints) else np.zeros((model.n_dof, 0))
        row = model.output_matrix[model.output_index(output)]
        gains = tuple(float(row @ parts_rigid[:, j]) for j in range(parts_rigid.shape[1]))
        return MotionSetup(modal, model.input_names, output, halves, rotational=True,
                           output_acceleration_gain=gains)

    # ------------------------------------------------------------------ assembly
    def _layout(self) -> _Layout:
        """What the assembly needs that no pose changes (kept across :meth:`posed` copies)."""
        if "layout" in self._shared:
            return self._shared["layout"]
        distal, order = self._topology()
        xyz = np.array(self._xyz, dtype=float)
        starts, ends = self._element_nodes()
        keep = np.zeros(len(xyz), dtype=bool)
        keep[list(self._supports)] = True
        for base, moving, _, _ in self._joints:
            keep[[base, moving]] = True
        segments = find_segments(starts, ends, xyz, self._member_keys(xyz), keep)
        index = np.concatenate([6 * starts[:, None] + np.arange(6),
                                6 * ends[:, None] + np.arange(6)], axis=1)
        condensation = Condensation(segments, index, generated.frame3d_static_shape, len(xyz))
        interior = condensation.interior
        moving_of = {m: j for j, (_, m, _, _) in enumerate(self._joints)}
        names: list[str] = []
        source: list[int] = []
        phi: dict[int, int] = {}  # joint -> coordinate
        for p, name in enumerate(self._names):
            if p in moving_of:
                j = moving_of[p]
                if self._joints[j][3] != math.inf:
                    phi[j] = len(names)
                    names.append(f"joint{j}_phi")
                    source.append(-1)
                continue
            prefix = "w" if interior[p] else "n"
            for d in range(6):
                if d not in self._supports.get(p, ()):
                    names.append(f"{prefix}{name}_{DOFS3D[d]}")
                    source.append(6 * p + d)
        size = 6 * len(xyz)
        source_array = np.array(source, dtype=int)
        own_cols = np.flatnonzero(source_array >= 0)
        own = scipy.sparse.csr_matrix((np.ones(own_cols.size), (source_array[own_cols],
                                                                 own_cols)),
                                      shape=(size, len(names)))
        carrier = np.full(len(xyz), -1)
        for j in order:  # supports outward: a later joint is further out
            carrier[distal[j]] = j
        bodies = [np.flatnonzero((carrier == j) & ~interior) for j in range(len(self._joints))]
        layout = _Layout(distal, order, starts, ends, condensation, tuple(names),
                         source_array, phi, own, carrier, bodies, index)
        self._shared["layout"] = layout
        return layout

    def _member_keys(self, xyz: np.ndarray) -> np.ndarray:
        """Per element: members of equal section, direction and local y share a key."""
        keys: list[int] = []
        for i, (a, b, sec, _, y) in enumerate(self._members):
            ex = (xyz[b] - xyz[a]) / np.linalg.norm(xyz[b] - xyz[a])
            key = i
            for k in range(i):
                a2, b2, sec2, _, y2 = self._members[k]
                ex2 = (xyz[b2] - xyz[a2]) / np.linalg.norm(xyz[b2] - xyz[a2])
                if (sec2 == sec and np.linalg.norm(np.cross(ex, ex2)) < 1e-12
                        and np.linalg.norm(np.cross(y, y2)) < 1e-12):
                    key = keys[k]
                    break
            keys.append(key)
        counts = [len(m[3]) - 1 for m in self._members]
        return np.repeat(np.array(keys, dtype=int), counts)

    def _references(self, layout: _Layout, xyz: np.ndarray):
        """P (6N x 6J) and Z (6J x n) at ``xyz``: c = (own + P Z) q (see :meth:`_coordinates`)."""
        size, count, n = 6 * len(xyz), len(self._joints), len(layout.names)
        rows, cols, vals = [np.zeros(0, int)], [np.zeros(0, int)], [np.zeros(0)]
        for j, (_, m, _, _) in enumerate(self._joints):
            nodes = layout.bodies[j]
            rows.append(np.repeat(6 * nodes[:, None] + np.arange(6), 6, axis=1).ravel())
            cols.append(np.tile(6 * j + np.arange(6), 6 * nodes.size))
            vals.append(_propagation(xyz[nodes] - xyz[m]).ravel())
        prop = scipy.sparse.csr_matrix((np.concatenate(vals), (np.concatenate(rows),
                                                               np.concatenate(cols))),
                                       shape=(size, 6 * count))
        prop.eliminate_zeros()
        z = np.zeros((6 * count, n))
        for j in layout.order:  # parents first
            base, m, axis, _ = self._joints[j]
            rows_j = layout.own[6 * base:6 * base + 6].toarray()
            parent = layout.carrier[base]
            if parent >= 0:
                offset = _propagation((xyz[base] - xyz[self._joints[parent][1]])[None])[0]
                rows_j = rows_j + offset @ z[6 * parent:6 * parent + 6]
            if j in layout.phi:
                rows_j[3:, layout.phi[j]] += axis
            z[6 * j:6 * j + 6] = rows_j
        return prop, scipy.sparse.csr_matrix(z)

    def _element_geometry(self, xyz: np.ndarray):
        """Element end nodes, local triads (rows x, y, z), lengths and a section lookup."""
        starts, ends = self._element_nodes()
        counts = [len(m[3]) - 1 for m in self._members]
        sec = [m[2] for m in self._members]

        def per_element(key):
            return np.repeat([getattr(s, key) for s in sec], counts)

        d = xyz[ends] - xyz[starts]
        length = np.linalg.norm(d, axis=1)
        ex = d / length[:, None]
        y = np.repeat(np.array([m[4] for m in self._members]), counts, axis=0)
        ey = y - np.einsum("ei,ei->e", y, ex)[:, None] * ex
        ey /= np.linalg.norm(ey, axis=1)[:, None]
        lam = np.stack([ex, ey, np.cross(ex, ey)], axis=1)  # rows: local x, y, z
        return starts, ends, lam, length, per_element

    def elements(self) -> Frame3DElements:
        """The frame's elements at its current pose: end nodes, local triads, lengths,
        sections and local stiffness matrices (for element-level post-processing).

        Returns
        -------
        Frame3DElements
            SI units.

        Raises
        ------
        ResvibError
            For a frame without members.
        """
        if not self._members:
            raise ResvibError("the frame has no members")
        starts, ends, lam, length, per_element = self._element_geometry(
            np.array(self._xyz, dtype=float))
        sections = {key: per_element(key) for key in ("youngs_modulus", "shear_modulus",
                                                       "area", "iy", "iz", "torsion")}
        stiffness = generated.frame3d_stiffness(*sections.values(), length)
        return Frame3DElements(starts, ends, lam, length, sections["shear_modulus"],
                               sections["area"], _stack(stiffness, len(length)))

    def _structure(self, layout: _Layout, xyz: np.ndarray) -> _Structure:
        """Full M and K over 6 DOFs per node at ``xyz``, G and the condensed stiffness."""
        starts, ends, lam, length, per_element = self._element_geometry(xyz)
        sections = [per_element(key) for key in ("youngs_modulus", "shear_modulus", "area",
                                                  "iy", "iz", "torsion")]
        k_local, m_local = generated.frame3d_matrices(
            *sections, per_element("density"), per_element("polar"), length)
        ne, n_full, index = len(length), 6 * len(xyz), layout.element_dofs
        rows = np.repeat(index[:, :, None], 12, axis=2).ravel()
        cols = np.repeat(index[:, None, :], 12, axis=1).ravel()
        k_global, m_global = (_to_global(_stack(local, ne), lam) for local in (k_local, m_local))
        lumped_r, lumped_c, lumped_v = [], [], []
        for p, (m, tensor) in self._masses.items():
            lumped_r += [6 * p, 6 * p + 1, 6 * p + 2] + [6 * p + 3 + i for i in range(3)
                                                         for _ in range(3)]
            lumped_c += [6 * p, 6 * p + 1, 6 * p + 2] + [6 * p + 3 + k for _ in range(3)
                                                         for k in range(3)]
            lumped_v += [m, m, m] + tensor.ravel().tolist()
        stiffness = scipy.sparse.csr_matrix((k_global.ravel(), (rows, cols)),
                                            shape=(n_full,) * 2)
        mass = scipy.sparse.csr_matrix(
            (np.concatenate([m_global.ravel(), lumped_v]),
             (np.concatenate([rows, lumped_r]).astype(int),
              np.concatenate([cols, lumped_c]).astype(int))), shape=(n_full,) * 2)
        condensation = layout.condensation
        segments, long = condensation.segments, condensation.long
        first = np.array([seg.elements[0] for seg in segments], dtype=int)
        chord = np.array([xyz[seg.nodes[-1]] - xyz[seg.nodes[0]] for seg in segments])
        ex = chord / np.linalg.norm(chord, axis=1)[:, None]
        ey = lam[first, 1] - np.einsum("si,si->s", lam[first, 1], ex)[:, None] * ex
        ey /= np.linalg.norm(ey, axis=1)[:, None]
        triads = np.stack([ex, ey, np.cross(ex, ey)], axis=1)  # rows: the segment's x, y, z
        blocks = np.zeros((0, 12, 12))
        if long:
            lengths = np.array([segments[i].length for i in long])
            k_end = generated.frame3d_stiffness(*(x[first[long]] for x in sections), lengths)
            blocks = _to_global(_stack(k_end, len(long)), triads[long])
        rotations = np.zeros((len(segments), 6, 6))
        rotations[:, :3, :3] = rotations[:, 3:, 3:] = triads
        expand = condensation.expansion(rotations)
        condensed = condensation.stiffness(k_global, blocks)
        return _Structure(stiffness, mass, expand, condensed)

    def mechanism(self) -> Frame3DMechanism:
        """The frame at its current pose as arrays: bodies, elements, full matrices, T.

        For solvers that move the frame along a path of joint angles (the pose-updated
        moves of :mod:`resvib.systems.frame3d_motion`); :meth:`assemble` is the frame at
        one pose.

        Returns
        -------
        Frame3DMechanism
            SI units.
        """
        if not self._members:
            raise ResvibError("the frame has no members")
        distal, order = self._topology()
        xyz = np.array(self._xyz, dtype=float)
        patterns, inverse = np.unique(distal.T, axis=0, return_inverse=True)
        rank = {j: k for k, j in enumerate(order)}
        # bodies sorted by the number of joints that carry them: parents come first
        sort = sorted(range(len(patterns)), key=lambda g: (int(patterns[g].sum()),
                                                           tuple(patterns[g])))
        renumber = np.empty(len(patterns), dtype=int)
        renumber[sort] = np.arange(len(patterns))
        patterns = patterns[sort]
        keys = {tuple(p): b for b, p in enumerate(patterns)}
        parent = np.full(len(patterns), -1)
        joint = np.full(len(patterns), -1)
        for b, pattern in enumerate(patterns):
            if pattern.any():
                joint[b] = max(np.flatnonzero(pattern), key=lambda j: rank[j])
                up = pattern.copy()
                up[joint[b]] = False
                parent[b] = keys[tuple(up)]
        starts, ends, lam, length, per_element = self._element_geometry(xyz)
        sections = {key: per_element(key) for key in ("youngs_modulus", "density", "area",
                                                       "iy", "iz", "polar")}
        mass = np.zeros(len(xyz))
        inertia = np.zeros((len(xyz), 3, 3))
        for i, (m, tensor) in self._masses.items():
            mass[i], inertia[i] = m, tensor
        c = self._coordinates(xyz)
        g = c.structure.expansion
        return Frame3DMechanism(
            xyz, renumber[inverse.ravel()], parent, joint,
            np.array([j[0] for j in self._joints], dtype=int),
            np.array([j[1] for j in self._joints], dtype=int),
            np.array([j[2] for j in self._joints], dtype=float).reshape(-1, 3),
            np.array([j[3] for j in self._joints], dtype=float),
            np.stack([starts, ends], axis=1), lam, length, sections, mass, inertia,
            c.structure.mass_full, c.structure.stiffness_full, c.transformation, c.names,
            c.source, dict(c.phi),
            {name: [(i, d.copy(), k, f) for i, d, k, f in items]
             for name, items in self._outputs.items()}, self.rayleigh,
            (g @ c.own).tocsr(), (g @ c.propagation).tocsr(), c.references, c.stiffness)

    def _coordinates(self, xyz: np.ndarray) -> _Coordinates:
        """The structure at ``xyz``, the coordinates, T and the stiffness over them.

        c = (own + P Z) q: each coordinate's own condensed DOF (an end node's displacement
        relative to the frame of the joint that carries its body, an interior node's w),
        plus P z, the rigid motion of each body with z = Z q the displacement of its
        joint's moving node (the base node's plus a phi about the axis); u = G c = T q.
        The stiffness over q is written down: each body's blocks are strain energy
        relative to its joint frame, so a rigid rotation of a joint is phi alone.
        """
        layout = self._layout()
        names, source = layout.names, layout.source
        if not names:
            raise ResvibError("every DOF of the frame is fixed: nothing to analyse")
        structure = self._structure(layout, xyz)
        prop, z = self._references(layout, xyz)
        local = (layout.own + prop @ z).tocsr()  # the condensed DOFs c of the coordinates
        transformation = (structure.expansion @ local).tocsr()
        kept = np.flatnonzero(source >= 0)
        block = structure.condensed[source[kept]][:, source[kept]].tocoo()
        stiffness = scipy.sparse.csr_matrix((block.data, (kept[block.row], kept[block.col])),
                                            shape=(len(names),) * 2)
        return _Coordinates(layout, structure, layout.own, prop, z, local, transformation,
                            names, source, layout.phi, stiffness)

    def _coordinates_of(self, c: _Coordinates, field: np.ndarray) -> np.ndarray:
        """The coordinates q with T q = ``field`` (6N nodal DOFs) wherever q can hold it.

        A joint's moving node takes its base node's displacement plus, with a spring, the
        rotation phi = a . (psi_moving - psi_base) about the axis; the rest is exact.
        """
        u = np.array(field, dtype=float).reshape(-1, 6)
        angles, z = {}, np.zeros(6 * len(self._joints))
        for j in c.layout.order:
            base, moving, axis, _ = self._joints[j]
            value = u[base].copy()
            if j in c.phi:
                angles[j] = float(axis @ (u[moving, 3:] - u[base, 3:]))
                value[3:] += axis * angles[j]
            u[moving] = z[6 * j:6 * j + 6] = value
        flat = u.ravel()
        condensed = 2.0 * flat - c.structure.expansion @ flat - c.propagation @ z  # G^-1 = 2I - G
        q = np.zeros(len(c.names))
        kept = c.source >= 0
        q[kept] = condensed[c.source[kept]]
        for j, column in c.phi.items():
            q[column] = angles[j]
        return q

    def assemble(self, angles: Sequence[float] | None = None) -> Frame3DMatrices:
        """Sparse M, C, K, outputs, r_j and B2 at the current pose or at joint ``angles``.

        Parameters
        ----------
        angles : sequence of float, optional
            One angle per joint, rad (see :meth:`posed`); default the current pose.

        Returns
        -------
        Frame3DMatrices
            SI units.

        Raises
        ------
        ResvibError
            For a frame without members, an invalid mechanism (see :meth:`joint_order`), or
            a coordinate without mass (a node on no member).
        """
        if angles is not None:
            return self.posed(angles).assemble()
        if not self._members:
            raise ResvibError("the frame has no members")
        distal, order = self._topology()
        xyz = np.array(self._xyz, dtype=float)
        c = self._coordinates(xyz)
        names, t, phi = c.names, c.transformation, c.phi
        g = c.structure.expansion
        condensed_mass = (g.T @ c.structure.mass_full @ g).tocsr()
        mass = c.local.T @ condensed_mass @ c.local
        springs = np.zeros(len(names))
        for j, column in phi.items():
            springs[column] = self._joints[j][3]
        stiffness = c.stiffness + scipy.sparse.diags(springs)
        mass, stiffness = (((x + x.T) * 0.5).tocsr() for x in (mass, stiffness))
        empty = np.flatnonzero(mass.diagonal() <= 0.0)
        if empty.size:
            raise ResvibError(f"coordinate {names[empty[0]]!r}: has no mass (is its node on "
                              "a member?)")
        a, b = self.rayleigh
        damping = (a * mass + b * stiffness).tocsr()
        field = np.zeros((6 * len(xyz), len(self._joints)))
        for j, (base, _, axis, _) in enumerate(self._joints):
            nodes = np.flatnonzero(distal[j])
            field[6 * nodes[:, None] + np.arange(3), j] = np.cross(axis, xyz[nodes] - xyz[base])
            field[6 * nodes[:, None] + np.arange(3, 6), j] = axis
        rigid = np.zeros((len(names), len(self._joints)))
        for j in range(len(self._joints)):
            if j in phi:  # exactly: the rotation of the joint frame, nothing relative to it
                rigid[phi[j], j] = 1.0
            else:  # a welded joint: the field where the coordinates can hold it
                rigid[:, j] = self._coordinates_of(c, field[:, j])
        b2 = -(c.local.T @ (g.T @ (c.structure.mass_full @ field)))
        out_r, out_c, out_v = [], [], []
        for row, items in enumerate(self._outputs.values()):
            for p, direction, kind, _ in items:
                out_r += [row] * 3
                out_c += [6 * p + 3 * kind + i for i in range(3)]
                out_v += direction.tolist()
        out = scipy.sparse.csr_matrix((out_v, (out_r, out_c)),
                                      shape=(len(self._outputs), 6 * len(xyz))) @ t
        return Frame3DMatrices(mass, damping, stiffness, names, out.tocsr(),
                               tuple(self._outputs), rigid, np.asarray(b2), t,
                               tuple(self._names))
