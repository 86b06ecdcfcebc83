"""The assembly of a spatial frame: the coordinates, the sparse matrices and the arrays.

:class:`Frame3DAssembly` is the part of :class:`~resvib.systems.frame3d.Frame3D` that
turns its description into sparse matrices at its current pose
(:meth:`Frame3DAssembly.assemble`, a :class:`Frame3DMatrices`), into the arrays a
path solver carries (:meth:`Frame3DAssembly.mechanism`) and into its elements
(:meth:`Frame3DAssembly.elements`). Element matrices are the SymPy-derived
:func:`resvib.generated.beam.frame3d_matrices` in the member's local triad, turned to
global axes by k_g = T^T k_l T with T = diag(L, L, L, L) and L the rows x, y, z; they are
built for all elements at once by broadcasting and assembled by one COO -> CSR. What no
pose changes (the segments, the coordinates' names and places) is found once per topology
and shared by the posed copies; the coordinates of the frame's own pose are assembled once
and kept until the description changes.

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

Commanded joint angles: ``rigid_rotations[:, j]`` is r_j, the coordinates of a unit
rigid rotation about joint j of its distal side (for a joint with a spring: phi_j = 1,
nothing else). In coordinates relative to the joint frames, M q'' + C q' + K q =
B2 theta'' with ``B2 = -T^T M_full u_j`` (u_j the full rigid field: translations
a x (p - p_j), rotations a), which equals -M r_j for a joint with finite K_m
(T r_j = u_j); a welded joint has no phi, T r_j differs from u_j at its moving node and
only ``B2`` is the consistent load. Gravity, centrifugal and Coriolis terms are not
modelled here (chapter 4 keeps gravity out of the vibration direction); the pose-updated
moves (:mod:`resvib.systems.frame3d_path`) add the rigid-motion terms, from the arrays of
:meth:`Frame3DAssembly.mechanism`.

Mesh size: in nodal coordinates, K of Euler-Bernoulli elements much shorter than their
section is ill-conditioned (12 E I / h^3 against the soft joint modes): chapter 4's 1 mm
elements put eps * 1e17 of round-off on a joint's 28,000 N m/rad and f1 6e-3 off. In the
coordinates above the thesis robot's f1 ... f3 agree from 25 mm to 0.5 mm to 1e-8 (the
interior blocks' own conditioning, (L/h)^4, reaches the low modes only through their
small share of the kinetic energy). What stays ill-conditioned is geometry itself: a
segment much shorter and stiffer than what sets a mode; :meth:`LinearModel.modes` then
warns (:func:`resvib.modes.check_rounding`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from functools import cached_property

import numpy as np
import scipy.sparse

from ..errors import ResvibError
from ..generated import beam as generated
from .frame3d_mechanism import Frame3DMechanism, Frame3DPoses, rigid_maps
from .frame3d_members import DOFS3D, Frame3DElements, stack_blocks
from .segments import Condensation, find_segments

__all__ = ["Frame3DAssembly", "Frame3DMatrices"]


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


def _to_global(blocks: np.ndarray, lam: np.ndarray) -> np.ndarray:
    """Element matrices (E, 12, 12) from the local triads lam (E, 3, 3) to global axes."""
    count = len(blocks)
    right = np.matmul(blocks.reshape(count, 48, 3), lam)  # each 3-column block times L
    g = np.matmul(lam.transpose(0, 2, 1)[:, None], right.reshape(count, 4, 3, 12))
    g = g.reshape(count, 12, 12)
    return 0.5 * (g + g.transpose(0, 2, 1))


def _symmetric_part(matrix: scipy.sparse.spmatrix) -> scipy.sparse.csr_matrix:
    """(A + A^T) / 2 as CSR: on the data alone where A's pattern is symmetric (as an
    assembled M's and K's is), else by a sparse sum."""
    csr = scipy.sparse.csr_matrix(matrix)
    transpose = csr.T.tocsr()  # sorted indices
    if not csr.has_sorted_indices:
        csr = transpose.T.tocsr()  # A itself, sorted (faster than sorting a product's rows)
    if (np.array_equal(csr.indptr, transpose.indptr)
            and np.array_equal(csr.indices, transpose.indices)):
        return scipy.sparse.csr_matrix(((csr.data + transpose.data) * 0.5, csr.indices.copy(),
                                        csr.indptr.copy()), shape=csr.shape)
    return ((csr + transpose) * 0.5).tocsr()


@dataclass(frozen=True, eq=False)
class _Structure:
    """A frame's elements at one pose: full K and M, segments, G and the condensed K."""

    element_stiffness: np.ndarray  # (E, 12, 12) in global axes
    element_dofs: np.ndarray  # (E, 12)
    mass_full: scipy.sparse.csr_matrix
    expansion: scipy.sparse.csr_matrix  # G: u = G c
    condensed: scipy.sparse.csr_matrix  # the stiffness over c, written block by block

    @cached_property
    def stiffness_full(self) -> scipy.sparse.csr_matrix:
        """K over 6 DOFs per node (for path solvers; not used to solve), on first use."""
        index = self.element_dofs
        rows = np.repeat(index[:, :, None], 12, axis=2).ravel()
        cols = np.repeat(index[:, None, :], 12, axis=1).ravel()
        return scipy.sparse.csr_matrix((self.element_stiffness.ravel(), (rows, cols)),
                                       shape=self.mass_full.shape)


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


class Frame3DAssembly(Frame3DPoses):
    """The assembly of a :class:`~resvib.systems.frame3d.Frame3D` at its current pose.

    The part of the frame that numbers its coordinates, builds its sparse matrices and
    hands its arrays to path solvers (see the module notes); it reads the frame's
    description (see :mod:`resvib.systems.frame3d`).
    """

    def _current(self) -> _Coordinates:
        """The coordinates at the frame's own pose, assembled once (until a change)."""
        if self._assembled is None:
            self._assembled = self._coordinates(np.array(self._xyz, dtype=float))
        return self._assembled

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
            vals.append(rigid_maps(xyz[nodes] - xyz[m]).ravel())
        prop = scipy.sparse.csr_matrix((np.concatenate(vals), (np.concatenate(rows),
                                                               np.concatenate(cols))),
                                       shape=(size, 6 * count))
        prop.eliminate_zeros()
        z = np.zeros((6 * count, n))
        for j in layout.order:  # parents first
            base, m, axis, _ = self._joints[j]
            rows_j = self._own_rows(layout, base)
            parent = layout.carrier[base]
            if parent >= 0:
                offset = rigid_maps((xyz[base] - xyz[self._joints[parent][1]])[None])[0]
                rows_j = rows_j + offset @ z[6 * parent:6 * parent + 6]
            if j in layout.phi:
                rows_j[3:, layout.phi[j]] += axis
            z[6 * j:6 * j + 6] = rows_j
        return prop, scipy.sparse.csr_matrix(z)

    def _own_rows(self, layout: _Layout, node: int) -> np.ndarray:
        """The six rows of ``layout.own`` of a node, dense (a new array; the same at every
        pose: kept with the layout)."""
        rows = self._shared.setdefault("own_rows", {})
        if node not in rows:
            rows[node] = layout.own[6 * node:6 * node + 6].toarray()
        return rows[node].copy()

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
                               sections["area"], stack_blocks(stiffness, len(length)))

    def _mass_pattern(self, layout: _Layout) -> tuple[np.ndarray, np.ndarray]:
        """The COO rows and columns of the full M: elements, then the lumped masses (the
        same at every pose: kept with the layout)."""
        if "mass_pattern" in self._shared:
            return self._shared["mass_pattern"]
        index = layout.element_dofs
        rows = np.repeat(index[:, :, None], 12, axis=2).ravel()
        cols = np.repeat(index[:, None, :], 12, axis=1).ravel()
        lumped_r, lumped_c = [], []
        for p in self._masses:
            lumped_r += [6 * p, 6 * p + 1, 6 * p + 2] + [6 * p + 3 + i for i in range(3)
                                                         for _ in range(3)]
            lumped_c += [6 * p, 6 * p + 1, 6 * p + 2] + [6 * p + 3 + k for _ in range(3)
                                                         for k in range(3)]
        pattern = (np.concatenate([rows, lumped_r]).astype(int),
                   np.concatenate([cols, lumped_c]).astype(int))
        self._shared["mass_pattern"] = pattern
        return pattern

    def _structure(self, layout: _Layout, xyz: np.ndarray) -> _Structure:
        """Full M and K over 6 DOFs per node at ``xyz``, G and the condensed stiffness."""
        starts, ends, lam, length, per_element = self._element_geometry(xyz)
        sections = [per_element(key) for key in ("youngs_modulus", "shear_modulus", "area",
                                                  "iy", "iz", "torsion")]
        k_local, m_local = generated.frame3d_matrices(
            *sections, per_element("density"), per_element("polar"), length)
        ne, n_full, index = len(length), 6 * len(xyz), layout.element_dofs
        k_global, m_global = (_to_global(stack_blocks(local, ne), lam)
                              for local in (k_local, m_local))
        lumped_v = []
        for m, tensor in self._masses.values():
            lumped_v += [m, m, m] + tensor.ravel().tolist()
        rows, cols = self._mass_pattern(layout)
        mass = scipy.sparse.csr_matrix((np.concatenate([m_global.ravel(), lumped_v]),
                                        (rows, cols)), shape=(n_full,) * 2)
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
            blocks = _to_global(stack_blocks(k_end, len(long)), triads[long])
        rotations = np.zeros((len(segments), 6, 6))
        rotations[:, :3, :3] = rotations[:, 3:, 3:] = triads
        expand = condensation.expansion(rotations)
        condensed = condensation.stiffness(k_global, blocks)
        return _Structure(k_global, index, mass, expand, condensed)

    def mechanism(self) -> Frame3DMechanism:
        """The frame at its current pose as arrays: bodies, elements, full matrices, T.

        For solvers that move the frame along a path of joint angles (the pose-updated
        moves, :class:`resvib.systems.frame3d_path.FramePath`); :meth:`assemble` is the
        frame at one pose.

        Returns
        -------
        Frame3DMechanism
            SI units.
        """
        if not self._members:
            raise ResvibError("the frame has no members")
        body, parent, joint = self._bodies()
        xyz = np.array(self._xyz, dtype=float)
        starts, ends, lam, length, per_element = self._element_geometry(xyz)
        sections = {key: per_element(key) for key in ("youngs_modulus", "density", "area",
                                                       "iy", "iz", "polar")}
        mass = np.zeros(len(xyz))
        inertia = np.zeros((len(xyz), 3, 3))
        for i, (m, tensor) in self._masses.items():
            mass[i], inertia[i] = m, tensor
        c = self._current()
        g = c.structure.expansion
        return Frame3DMechanism(
            xyz, body, parent, joint,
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
        c = self._current()
        names, t, phi = c.names, c.transformation, c.phi
        g, mass_full = c.structure.expansion, c.structure.mass_full
        condensed_mass = (g.T @ mass_full @ g).tocsr()
        mass = c.local.T @ condensed_mass @ c.local
        springs = np.zeros(len(names))
        for j, column in phi.items():
            springs[column] = self._joints[j][3]
        stiffness = c.stiffness + scipy.sparse.diags(springs)
        mass, stiffness = (_symmetric_part(x) for x in (mass, stiffness))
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
        b2 = -(c.local.T @ (g.T @ (mass_full @ field)))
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
