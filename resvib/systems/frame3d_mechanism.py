"""The mechanism of a spatial frame: its joints' tree, its rigid bodies and its poses.

Poses: joint angles theta_j (rad) move everything on the moving ("distal") side of
joint j, the nodes connected to its moving node without passing through the joint, by
the product of exponentials p' = exp(xi_1 theta_1) ... exp(xi_n theta_n) p of the
zero-pose screws (a rotation about the line through the joint along its axis), joints
ordered from the supports outward (:meth:`Frame3DPoses.joint_order`). Member
orientations, lumped inertia tensors, distal joint axes and sensor directions turn with
their nodes. A posed copy shares what no pose changes (the topology, the assembly's
layout) with the frame it came from.

Bodies: the nodes that the same joints carry form one rigid body; body 0 is the ground,
and every other body turns about one joint relative to its parent
(:class:`Frame3DMechanism`, the frame at a pose as arrays for the solvers that carry it
along a path, :mod:`resvib.systems.frame3d_path`). :func:`rigid_maps` moves a
displacement rigidly to other points.

:class:`Frame3DPoses` is the part of :class:`~resvib.systems.frame3d.Frame3D` that
finds the topology and poses the frame; it works on the frame's description (its nodes,
members, supports, masses, joints and outputs).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import scipy.sparse
from scipy.sparse.csgraph import breadth_first_order

from ..errors import ResvibError, check_finite, check_positive
from .frame3d_members import rotation_matrix

if TYPE_CHECKING:
    from .frame3d import Frame3D

__all__ = ["Frame3DMechanism", "Frame3DPoses", "rigid_maps"]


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


def rigid_maps(offsets: np.ndarray) -> np.ndarray:
    """(k, 6, 6) rigid maps of a reference displacement to points at ``offsets`` (k, 3).

    u = u_ref + psi_ref x d, psi = psi_ref: [[I, -[d]], [0, I]] for d = p - p_ref (m).

    Parameters
    ----------
    offsets : ndarray, shape (k, 3)
        d = p - p_ref, m.

    Returns
    -------
    ndarray, shape (k, 6, 6)
        The maps (dimensionless, and m/rad in the translation-by-rotation block).
    """
    out = np.zeros((len(offsets), 6, 6))
    out[:, :3, :3] = out[:, 3:, 3:] = np.eye(3)
    d = np.asarray(offsets, dtype=float)
    out[:, 0, 4], out[:, 0, 5] = d[:, 2], -d[:, 1]
    out[:, 1, 3], out[:, 1, 5] = -d[:, 2], d[:, 0]
    out[:, 2, 3], out[:, 2, 4] = d[:, 1], -d[:, 0]
    return out


class Frame3DPoses:
    """The joints' tree and the poses of a :class:`~resvib.systems.frame3d.Frame3D`.

    The part of the frame that finds which nodes each joint moves, orders the joints from
    the supports outward and turns the frame to joint angles; it reads the frame's
    description (see :mod:`resvib.systems.frame3d`).
    """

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

    def joint_angles(self, angles) -> np.ndarray:
        """Joint angles checked once: one finite angle per joint.

        Parameters
        ----------
        angles : sequence of float
            One angle per joint in the order added, rad.

        Returns
        -------
        ndarray
            The angles, rad.

        Raises
        ------
        ResvibError
            For a wrong count or an angle that is not finite.
        """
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
        theta = self.joint_angles(angles)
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
        new = type(self)(self.name if name is None else name)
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

    def _bodies(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The rigid bodies: the body of every node, each body's parent and its joint
        (-1 for the ground), parents before their children."""
        distal, order = self._topology()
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
        return renumber[inverse.ravel()], parent, joint
